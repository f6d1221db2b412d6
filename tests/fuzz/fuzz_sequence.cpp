// libFuzzer harness for read_sequence_list: the input is a list in either of its forms, plain
// text or JSON (the reader does not open the files it names).

#include <cstddef>
#include <cstdint>
#include <string>

#include "fuzz_input.hpp"
#include "lcec/io/sequence.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string path = lcec::fuzz::write_scratch("frames.txt", data, size);
  lcec::fuzz::read_or_refuse([&] { lcec::read_sequence_list(path); });
  return 0;
}
