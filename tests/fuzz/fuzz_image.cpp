// libFuzzer harness for the image readers: the input is an image file of any format
// (lcec refuses all but PNG, JPEG and PGM / PPM before decoding), read by each of read_image_info, read_image_rgb, read_image_grey and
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
  // At most 2^20 pixels: the limit's code is the default's, and the fuzzer spends its runs
  // on decoder paths instead of on instrumented decodes of 100 MB of zeros.
  lcec::ImageLimits limits;
  limits.max_pixels = std::int64_t{1} << 20;
  const std::string path = lcec::fuzz::write_scratch("image", data, size);
  lcec::fuzz::read_or_refuse([&] { lcec::read_image_info(path); });
  lcec::fuzz::read_or_refuse([&] {
    const lcec::Image<lcec::Rgb8> image = lcec::read_image_rgb(path, limits);
    // Small images also go through write_png and back, which must give the same pixels
    // (larger ones would make the PNG encoder most of each run).
    if (image.size() > 64 * 64) return;
    const std::string png = lcec::fuzz::fresh_scratch_path("round_trip.png");
    lcec::write_png(png, image);
    const lcec::Image<lcec::Rgb8> back = lcec::read_image_rgb(png);
    if (back.width() != image.width() || back.height() != image.height()) std::abort();
    if (!std::equal(image.data(), image.data() + image.size(), back.data())) std::abort();
  });
  lcec::fuzz::read_or_refuse([&] { lcec::read_image_grey(path, limits); });
  lcec::fuzz::read_or_refuse([&] { lcec::read_image_u16(path, limits); });
  return 0;
}
