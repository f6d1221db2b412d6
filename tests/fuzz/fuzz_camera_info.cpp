// libFuzzer harness for read_camera_intrinsics: the input is an OpenCalib JSON, a ROS
// CameraInfo YAML or a plain-text K (the reader tells them apart by content).

#include <cstddef>
#include <cstdint>
#include <string>

#include "fuzz_input.hpp"
#include "lcec/io/camera_info.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string path = lcec::fuzz::write_scratch("camera.yaml", data, size);
  // Without a size from the caller, as for files that state it, and with one, which plain
  // text needs and a stated size must agree with.
  lcec::fuzz::read_or_refuse([&] { lcec::read_camera_intrinsics(path); });
  lcec::fuzz::read_or_refuse([&] { lcec::read_camera_intrinsics(path, 1242, 375); });
  return 0;
}
