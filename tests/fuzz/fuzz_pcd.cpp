// libFuzzer harness for read_pcd: the input is a whole PCD file (header and data, in any of
// the ascii, binary and binary_compressed encodings).

#include <cstddef>
#include <cstdint>
#include <string>

#include "fuzz_input.hpp"
#include "lcec/io/pcd.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string path = lcec::fuzz::write_scratch("cloud.pcd", data, size);
  lcec::fuzz::read_or_refuse([&] { lcec::read_pcd(path); });
  return 0;
}
