// libFuzzer harness for read_camera_intrinsics and read_camera_model: the input is an
// OpenCalib JSON, an OpenCV YAML, a ROS CameraInfo YAML or a plain-text K (the readers tell
// them apart by content), for a pinhole or a fisheye camera.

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
  // The reader that also returns a fisheye, whose incidence limit comes from the image
  // corners or from the caller.
  lcec::fuzz::read_or_refuse([&] { lcec::read_camera_model(path); });
  lcec::fuzz::read_or_refuse([&] { lcec::read_camera_model(path, 1242, 375, 95.0); });
  return 0;
}
