// libFuzzer harness for read_nuscenes_sample: the input is a sample's calibration.json (the
// reader does not open the files it names).

#include <cstddef>
#include <cstdint>
#include <string>

#include "fuzz_input.hpp"
#include "lcec/io/nuscenes.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string path = lcec::fuzz::write_scratch("calibration.json", data, size);
  lcec::fuzz::read_or_refuse([&] { lcec::read_nuscenes_sample(path); });
  return 0;
}
