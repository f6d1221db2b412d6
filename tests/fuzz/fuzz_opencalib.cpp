// libFuzzer harness for the OpenCalib JSON readers: the input is read both as an intrinsics
// file and as a LiDAR -> camera extrinsics file.

#include <cstddef>
#include <cstdint>
#include <string>

#include "fuzz_input.hpp"
#include "lcec/io/opencalib.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string path = lcec::fuzz::write_scratch("opencalib.json", data, size);
  lcec::fuzz::read_or_refuse([&] { lcec::read_opencalib_intrinsics(path); });
  lcec::fuzz::read_or_refuse([&] { lcec::read_opencalib_extrinsics(path); });
  return 0;
}
