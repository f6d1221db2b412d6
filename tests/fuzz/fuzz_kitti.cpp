// libFuzzer harness for the KITTI-family calibration readers. The first input byte picks the
// reader (bits 0-1: raw, KITTI-360, object, odometry) and the camera index (bits 2-3). The
// two-file readers get the rest split at its first NUL byte: raw calib_cam_to_cam.txt before
// it and calib_velo_to_cam.txt after, KITTI-360 perspective.txt and calib_cam_to_velo.txt;
// the one-file readers get all of the rest.

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <string>

#include "fuzz_input.hpp"
#include "lcec/io/kitti.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  const int reader = data[0] & 3;
  const int camera_index = (data[0] >> 2) & 3;
  const std::uint8_t* rest = data + 1;
  const std::uint8_t* end = data + size;
  const std::uint8_t* nul = std::find(rest, end, std::uint8_t{0});
  const std::uint8_t* second = nul == end ? end : nul + 1;
  const std::string first_file = lcec::fuzz::write_scratch("calib_a.txt", rest, static_cast<std::size_t>(nul - rest));
  const std::string second_file = lcec::fuzz::write_scratch("calib_b.txt", second, static_cast<std::size_t>(end - second));
  const std::string whole_file = lcec::fuzz::write_scratch("calib.txt", rest, size - 1);
  // No size image: a calibration without S_rect must be refused, not send the reader to an image.
  lcec::fuzz::read_or_refuse([&] {
    switch (reader) {
      case 0:
        lcec::read_kitti_raw_calibration(first_file, second_file, camera_index);
        break;
      case 1:
        lcec::read_kitti360_calibration(first_file, second_file);
        break;
      case 2:
        lcec::read_kitti_object_calibration(whole_file, 1242, 375, camera_index);
        break;
      default:
        lcec::read_kitti_odometry_calibration(whole_file, 1241, 376, camera_index);
        break;
    }
  });
  return 0;
}
