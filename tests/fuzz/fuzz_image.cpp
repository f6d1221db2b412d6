// libFuzzer harness for the image readers: the input is an image file of any format
// stb_image decodes, read by each of read_image_info, read_image_rgb, read_image_grey and
// read_image_u16. stb is compiled into this harness (stb_impl.cpp) rather than taken from
// Debian's uninstrumented libstb, so that the sanitizers see inside the decoders.

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string>

#include "fuzz_input.hpp"
#include "lcec/io/image_io.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string path = lcec::fuzz::write_scratch("image", data, size);
  lcec::fuzz::read_or_refuse([&] { lcec::read_image_info(path); });
  lcec::fuzz::read_or_refuse([&] {
    const lcec::Image<lcec::Rgb8> image = lcec::read_image_rgb(path);
    // Small images also go through write_png and back, which must give the same pixels
    // (larger ones would make the PNG encoder most of each run).
    if (image.size() > 64 * 64) return;
    const std::string png = lcec::fuzz::fresh_scratch_path("round_trip.png");
    lcec::write_png(png, image);
    const lcec::Image<lcec::Rgb8> back = lcec::read_image_rgb(png);
    if (back.width() != image.width() || back.height() != image.height()) std::abort();
    if (!std::equal(image.data(), image.data() + image.size(), back.data())) std::abort();
  });
  lcec::fuzz::read_or_refuse([&] { lcec::read_image_grey(path); });
  lcec::fuzz::read_or_refuse([&] { lcec::read_image_u16(path); });
  return 0;
}
