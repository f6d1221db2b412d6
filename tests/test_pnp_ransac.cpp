#include "lcec/pose/pnp_ransac.hpp"

#include <doctest/doctest.h>

#include <vector>

#include "lcec/core/metrics.hpp"
#include "lcec/sim/correspondences.hpp"

namespace {

lcec::PinholeCamerad kitti_camera() { return lcec::PinholeCamerad(721.5377, 721.5377, 609.5593, 172.854, 1242, 375); }

lcec::Isometry3d kitti_like_T_camera_lidar(double yaw_offset = 0) {
  lcec::Isometry3d T = lcec::Isometry3d::Identity();
  T.linear() << 0, -1, 0, 0, 0, -1, 1, 0, 0;  // LiDAR x forward -> camera z
  T.linear() = T.linear() * Eigen::AngleAxisd(yaw_offset, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  T.translation() = Eigen::Vector3d(0.06, -0.08, -0.27);
  return T;
}

/// 1000 correspondences of the KITTI-like mount turned by 0.01 seed rad, 1 px noise, 50 %
/// outliers, depths 4-60 m.
lcec::sim::CorrespondenceSet<double> noisy_half_outliers(const lcec::PinholeCamerad& camera, std::uint64_t seed) {
  lcec::sim::CorrespondenceOptions data;
  data.count = 1000;
  data.outlier_ratio = 0.5;
  data.noise_px = 1.0;
  data.seed = seed;
  return lcec::sim::make_correspondences(camera, kitti_like_T_camera_lidar(0.01 * static_cast<double>(seed)), data);
}

}  // namespace

TEST_CASE("noise-free data with planted outliers: exact pose and exact inlier mask") {
  const auto camera = kitti_camera();
  lcec::sim::CorrespondenceOptions data;
  data.count = 500;
  data.outlier_ratio = 0.4;
  data.noise_px = 0;
  data.seed = 17;
  const auto set = lcec::sim::make_correspondences(camera, kitti_like_T_camera_lidar(0.1), data);
  lcec::RansacOptions ransac;
  ransac.max_error = 1.0;  // outliers land >= 10 px away
  const auto result = lcec::solve_pnp_ransac(set.points_lidar, set.pixels, camera, ransac);
  REQUIRE(result.ok());
  CHECK(result.inlier_mask == set.is_inlier);
  CHECK(result.num_inliers == 300);
  const auto error = lcec::calibration_error(result.T_camera_lidar, set.T_camera_lidar);
  CHECK(error.rotation_deg < 1e-7);
  CHECK(error.translation_m < 1e-8);
  CHECK(result.inlier_rms_px < 1e-6);
}

TEST_CASE("1 px noise, N = 1000, 50 % outliers, depths 4-60 m: every one of 100 seeds within 0.1 deg and 2 cm") {
  const auto camera = kitti_camera();
  double worst_rotation = 0, worst_translation = 0;
  int failures = 0;
  for (std::uint64_t seed = 0; seed < 100; ++seed) {
    const auto set = noisy_half_outliers(camera, seed);
    lcec::PnpRansacOptions options;
    options.ransac.max_error = 4.0;  // ~2.8 sigma of the 2D error norm
    options.ransac.seed = seed;
    const auto result = lcec::solve_pnp_ransac(set.points_lidar, set.pixels, camera, options);
    if (!result.ok()) {
      ++failures;
      continue;
    }
    const auto error = lcec::calibration_error(result.T_camera_lidar, set.T_camera_lidar);
    worst_rotation = std::max(worst_rotation, error.rotation_deg);
    worst_translation = std::max(worst_translation, error.translation_m);
  }
  MESSAGE("worst of 100: " << worst_rotation << " deg, " << worst_translation << " m");
  CHECK(failures == 0);
  CHECK(worst_rotation < 0.1);
  CHECK(worst_translation < 0.02);
}

TEST_CASE("the same seed gives bit-identical results") {
  const auto camera = kitti_camera();
  lcec::sim::CorrespondenceOptions data;
  data.count = 400;
  data.outlier_ratio = 0.6;
  data.noise_px = 2.0;
  data.seed = 4;
  const auto set = lcec::sim::make_correspondences(camera, kitti_like_T_camera_lidar(), data);
  const auto a = lcec::solve_pnp_ransac(set.points_lidar, set.pixels, camera);
  const auto b = lcec::solve_pnp_ransac(set.points_lidar, set.pixels, camera);
  REQUIRE(a.ok());
  CHECK(a.T_camera_lidar.matrix() == b.T_camera_lidar.matrix());
  CHECK(a.inlier_mask == b.inlier_mask);
  CHECK(a.iterations == b.iterations);
}

TEST_CASE("lens distortion: pixels measured through a distorted camera give the pose") {
  lcec::RadTanDistortion<double> distortion;
  distortion.k1 = -0.1;
  distortion.k2 = -0.04;
  distortion.p1 = 6e-4;
  distortion.p2 = -4e-3;
  distortion.k3 = 0.43;  // the PJLab lens
  const lcec::PinholeCamerad camera(2117.31, 2113.29, 924.681, 656.457, 1920, 1200, distortion);
  lcec::sim::CorrespondenceOptions data;
  data.count = 600;
  data.outlier_ratio = 0.3;
  data.noise_px = 0.5;
  data.seed = 8;
  const auto set = lcec::sim::make_correspondences(camera, kitti_like_T_camera_lidar(-0.05), data);
  const auto result = lcec::solve_pnp_ransac(set.points_lidar, set.pixels, camera);
  REQUIRE(result.ok());
  const auto error = lcec::calibration_error(result.T_camera_lidar, set.T_camera_lidar);
  CHECK(error.rotation_deg < 0.02);
  CHECK(error.translation_m < 0.01);
  CHECK(result.num_inliers >= 410);  // 420 inliers; a few noisy ones may sit on the threshold
}

TEST_CASE("degenerate input: a status and a reason, never a throw") {
  const auto camera = kitti_camera();
  std::vector<Eigen::Vector3d> points{{10, 0, 0}, {10, 1, 0}, {10, 0, 1}};
  std::vector<Eigen::Vector2d> pixels{{600, 170}, {500, 170}, {600, 100}};
  auto few = lcec::solve_pnp_ransac(points, pixels, camera);
  CHECK_FALSE(few.ok());
  CHECK(few.reason.find("at least 4") != std::string::npos);

  // collinear LiDAR points: every minimal sample is degenerate
  points.clear();
  pixels.clear();
  for (int i = 0; i < 20; ++i) {
    points.emplace_back(5.0 + i, 0.5 * i, 0.1 * i);
    pixels.emplace_back(600.0 - 5 * i, 170.0 + i);
  }
  const auto collinear = lcec::solve_pnp_ransac(points, pixels, camera);
  CHECK_FALSE(collinear.ok());
  CHECK_FALSE(collinear.reason.empty());

  pixels[3].x() = std::numeric_limits<double>::quiet_NaN();
  const auto nan = lcec::solve_pnp_ransac(points, pixels, camera);
  CHECK_FALSE(nan.ok());
  CHECK(nan.reason.find("correspondence 3") != std::string::npos);

  pixels.pop_back();
  CHECK_THROWS_WITH_AS(lcec::solve_pnp_ransac(points, pixels, camera), doctest::Contains("pixels has 19"), lcec::InvalidArgument);
}

TEST_CASE("all outliers: no consensus is reported, not a wrong pose") {
  const auto camera = kitti_camera();
  lcec::sim::CorrespondenceOptions data;
  data.count = 200;
  data.outlier_ratio = 1.0;
  data.seed = 3;
  const auto set = lcec::sim::make_correspondences(camera, kitti_like_T_camera_lidar(), data);
  lcec::RansacOptions ransac;
  ransac.max_error = 1.0;
  ransac.max_iterations = 2000;
  const auto result = lcec::solve_pnp_ransac(set.points_lidar, set.pixels, camera, ransac);
  // Random pixels admit poses with a handful of chance inliers (the sample itself), fewer
  // than min_inliers.
  CHECK_FALSE(result.ok());
  CHECK(result.reason.find("no consensus") != std::string::npos);
}

TEST_CASE("float: 20 seeds of 1 px noise and 50 % outliers give the double result and the truth") {
  const auto camera = kitti_camera();
  const lcec::PinholeCamera<float> camera_f = camera.cast<float>();
  double worst_from_truth = 0, worst_from_double = 0;
  for (std::uint64_t seed = 0; seed < 20; ++seed) {
    const auto set = noisy_half_outliers(camera, seed);
    std::vector<Eigen::Vector3f> points;
    std::vector<Eigen::Vector2f> pixels;
    for (const auto& p : set.points_lidar) points.push_back(p.cast<float>());
    for (const auto& q : set.pixels) pixels.push_back(q.cast<float>());
    lcec::PnpRansacOptions options;
    options.ransac.max_error = 4.0;
    options.ransac.seed = seed;
    const auto in_float = lcec::solve_pnp_ransac(points, pixels, camera_f, options);
    const auto in_double = lcec::solve_pnp_ransac(set.points_lidar, set.pixels, camera, options);
    CAPTURE(seed);
    REQUIRE(in_float.ok());
    REQUIRE(in_double.ok());
    const auto error = lcec::calibration_error(in_float.T_camera_lidar.cast<double>(), set.T_camera_lidar);
    const auto apart = lcec::calibration_error(in_float.T_camera_lidar.cast<double>(), in_double.T_camera_lidar);
    worst_from_truth = std::max(worst_from_truth, error.rotation_deg + 10 * error.translation_m);
    worst_from_double = std::max(worst_from_double, apart.rotation_deg + 10 * apart.translation_m);
    CHECK(error.rotation_deg < 0.1);
    CHECK(error.translation_m < 0.02);
    // Float rounding may move an inlier across the threshold: a few pixels' worth, no more.
    CHECK(std::abs(in_float.num_inliers - in_double.num_inliers) <= 10);
  }
  MESSAGE("worst of 20 (deg + 10 x m): " << worst_from_truth << " from the truth, " << worst_from_double << " from double");
  CHECK(worst_from_double < 0.02);
}
