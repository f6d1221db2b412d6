// The whole calibration on the 10 KITTI raw frames of ../shared/data, with no initial guess.
// Measured 0.156 deg / 0.022 m (bench_calibrator); the bound is the goal,
// 0.25 deg / 0.05 m.

#include "lcec/pipeline/calibrator.hpp"

#include <doctest/doctest.h>

#include <string>
#include <vector>

#include "lcec/core/metrics.hpp"
#include "lcec/io.hpp"
#include "test_data.hpp"

TEST_CASE("Calibrator: KITTI raw, 10 frames, no initial guess") {
  LCEC_REQUIRE_DATA("kitti_raw_2011_09_26");
  const lcec::FrameSequence drive = lcec::open_kitti_raw(data_path);
  REQUIRE(drive.size() >= 10);
  lcec::Calibrator<double> calibrator(drive.calibration.camera);
  for (std::size_t f = 0; f < 10; ++f) {
    calibrator.add_scene(lcec::read_velodyne_bin(drive.lidar_files[f]), lcec::read_image_rgb(drive.image_files[f]));
  }
  const lcec::CalibrationResult<double> result = calibrator.solve();
  REQUIRE_MESSAGE(result.ok(), std::string(lcec::to_string(result.status)) << ": " << result.reason);
  const lcec::CalibrationError coarse = lcec::calibration_error(result.T_coarse, drive.calibration.T_camera_lidar);
  const lcec::CalibrationError error = lcec::calibration_error(result.T_camera_lidar, drive.calibration.T_camera_lidar);
  MESSAGE("coarse " << coarse.rotation_deg << " deg / " << coarse.translation_m << " m; final " << error.rotation_deg << " deg / "
                    << error.translation_m << " m; " << result.correspondences << " correspondences, " << result.timings.total << " s");
  CHECK(error.rotation_deg <= 0.25);
  CHECK(error.translation_m <= 0.05);
  CHECK(result.correspondences > 1000);
}
