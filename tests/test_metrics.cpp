#include "lcec/core/metrics.hpp"

#include <doctest/doctest.h>

#include <cmath>
#include <iomanip>
#include <limits>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "test_helpers.hpp"

using lcec::test::tolerance;

namespace {

constexpr double kPi = EIGEN_PI;
constexpr double kDeg = kPi / 180.0;

Eigen::Matrix3d rot_x(double deg) { return Eigen::AngleAxisd(deg * kDeg, Eigen::Vector3d::UnitX()).toRotationMatrix(); }
Eigen::Matrix3d rot_y(double deg) { return Eigen::AngleAxisd(deg * kDeg, Eigen::Vector3d::UnitY()).toRotationMatrix(); }
Eigen::Matrix3d rot_z(double deg) { return Eigen::AngleAxisd(deg * kDeg, Eigen::Vector3d::UnitZ()).toRotationMatrix(); }

/// LiDAR (x forward, y left, z up) -> camera (x right, y down, z forward), as in KITTI. Its
/// ZYX Euler pitch is -90 deg: gimbal lock.
Eigen::Matrix3d kitti_like_rotation() { return (Eigen::Matrix3d() << 0, -1, 0, 0, 0, -1, 1, 0, 0).finished(); }

/// A camera-centre position in the LiDAR frame close to KITTI's (metres).
const Eigen::Vector3d kCentreTruth(0.27, -0.01, -0.08);

/// T_camera_lidar from its rotation and the camera centre c in the LiDAR frame: t = -R c.
template <class S>
lcec::Isometry3<S> camera_lidar(const Eigen::Matrix3d& R_camera_lidar, const Eigen::Vector3d& centre_lidar) {
  lcec::Isometry3d T = lcec::Isometry3d::Identity();
  T.linear() = R_camera_lidar;
  T.translation() = -(R_camera_lidar * centre_lidar);
  return T.cast<S>();
}

/// The truths every hand-computed case runs against: KITTI-like, identity, and a generic rotation.
std::vector<Eigen::Matrix3d> truth_rotations() {
  return {kitti_like_rotation(), Eigen::Matrix3d::Identity(), rot_z(37.0) * rot_y(-62.0) * rot_x(115.0)};
}

/// Angle tolerance in degrees and translation tolerance in metres for a scalar.
template <class S>
double angle_tol() {
  return tolerance<S>(1e-4, 1e-9);
}
template <class S>
double metre_tol() {
  return tolerance<S>(1e-6, 1e-12);
}

/// All fields of `e` against the expected values, with the stated tolerances.
template <class S>
void check_error(const lcec::CalibrationError<S>& e, double yaw, double pitch, double roll, const Eigen::Vector3d& xyz) {
  CHECK(std::abs(e.yaw_deg - yaw) <= angle_tol<S>());
  CHECK(std::abs(e.pitch_deg - pitch) <= angle_tol<S>());
  CHECK(std::abs(e.roll_deg - roll) <= angle_tol<S>());
  CHECK(std::abs(e.rotation_deg - std::sqrt(yaw * yaw + pitch * pitch + roll * roll)) <= angle_tol<S>());
  CHECK(std::abs(e.x_m - xyz.x()) <= metre_tol<S>());
  CHECK(std::abs(e.y_m - xyz.y()) <= metre_tol<S>());
  CHECK(std::abs(e.z_m - xyz.z()) <= metre_tol<S>());
  CHECK(std::abs(e.translation_m - xyz.norm()) <= metre_tol<S>());
}

}  // namespace

TEST_CASE_TEMPLATE("identical transforms have zero error", S, float, double) {
  for (const Eigen::Matrix3d& R : truth_rotations()) {
    const lcec::Isometry3<S> T = camera_lidar<S>(R, kCentreTruth);
    const lcec::CalibrationError<S> e = lcec::calibration_error(T, T);
    check_error(e, 0, 0, 0, Eigen::Vector3d::Zero());
    CHECK(std::abs(e.geodesic_deg) <= angle_tol<S>());
  }
  // exact for a rotation with 0 / +-1 entries
  const lcec::Isometry3<S> T = camera_lidar<S>(kitti_like_rotation(), kCentreTruth);
  const lcec::CalibrationError<S> e = lcec::calibration_error(T, T);
  CHECK(e.rotation_deg == S(0));
  CHECK(e.geodesic_deg == S(0));
  CHECK(e.translation_m == S(0));
}

TEST_CASE_TEMPLATE("a pure 1 deg yaw error about the LiDAR z axis", S, float, double) {
  for (const Eigen::Matrix3d& R_truth : truth_rotations()) {
    for (double yaw : {1.0, -1.0}) {
      // R_estimate = R_truth Rz: the error acts in the LiDAR frame; same camera centre
      const lcec::Isometry3<S> truth = camera_lidar<S>(R_truth, kCentreTruth);
      const lcec::Isometry3<S> estimate = camera_lidar<S>(R_truth * rot_z(yaw), kCentreTruth);
      // the translations differ: comparing t directly would report an error that is not there
      REQUIRE((estimate.translation() - truth.translation()).norm() > S(1e-3));
      const lcec::CalibrationError<S> e = lcec::calibration_error(estimate, truth);
      check_error(e, 1.0, 0, 0, Eigen::Vector3d::Zero());
      CHECK(std::abs(e.geodesic_deg - 1.0) <= angle_tol<S>());
    }
  }
}

TEST_CASE_TEMPLATE("a 30 deg yaw error is read exactly, not to first order", S, float, double) {
  const lcec::Isometry3<S> truth = camera_lidar<S>(kitti_like_rotation(), kCentreTruth);
  const lcec::Isometry3<S> estimate = camera_lidar<S>(kitti_like_rotation() * rot_z(30.0), kCentreTruth);
  const lcec::CalibrationError<S> e = lcec::calibration_error(estimate, truth);
  check_error(e, 30.0, 0, 0, Eigen::Vector3d::Zero());
  CHECK(std::abs(e.geodesic_deg - 30.0) <= angle_tol<S>());
}

TEST_CASE_TEMPLATE("a 0.1 m camera-centre offset along LiDAR x", S, float, double) {
  for (const Eigen::Matrix3d& R_truth : truth_rotations()) {
    const lcec::Isometry3<S> truth = camera_lidar<S>(R_truth, kCentreTruth);
    const lcec::Isometry3<S> estimate = camera_lidar<S>(R_truth, kCentreTruth + Eigen::Vector3d(0.1, 0, 0));
    const lcec::CalibrationError<S> e = lcec::calibration_error(estimate, truth);
    check_error(e, 0, 0, 0, Eigen::Vector3d(0.1, 0, 0));
    CHECK(std::abs(e.geodesic_deg) <= angle_tol<S>());
  }
}

TEST_CASE_TEMPLATE("combined rotation and translation error, ZYX order", S, float, double) {
  // dR = Rz(10) Ry(-5) Rx(3) is read back as yaw 10, pitch 5, roll 3 only in the ZYX order:
  // another order would differ by ~0.1-0.5 deg at these angles.
  const Eigen::Matrix3d dR = rot_z(10.0) * rot_y(-5.0) * rot_x(3.0);
  const Eigen::Vector3d offset(0.03, -0.04, 0.12);
  const double geodesic = Eigen::AngleAxisd(dR).angle() / kDeg;
  for (const Eigen::Matrix3d& R_truth : truth_rotations()) {
    const lcec::Isometry3<S> truth = camera_lidar<S>(R_truth, kCentreTruth);
    const lcec::Isometry3<S> estimate = camera_lidar<S>(R_truth * dR, kCentreTruth + offset);
    const lcec::CalibrationError<S> e = lcec::calibration_error(estimate, truth);
    check_error(e, 10.0, 5.0, 3.0, offset.cwiseAbs());
    CHECK(std::abs(e.rotation_deg - std::sqrt(134.0)) <= angle_tol<S>());
    CHECK(std::abs(e.translation_m - 0.13) <= metre_tol<S>());
    CHECK(std::abs(e.geodesic_deg - geodesic) <= angle_tol<S>());
  }
}

TEST_CASE_TEMPLATE("KITTI-like +-90 deg truth with a 0.5 deg pitch error", S, float, double) {
  // The Euler angles of R_truth itself are at gimbal lock (pitch -90 deg), so differencing
  // them is ill-posed; the error rotation R_truth^T R_estimate = Ry(0.5 deg) is not. Read in
  // the camera frame instead (R_estimate R_truth^T), the same error would be a rotation about
  // camera -x and show up as roll.
  const lcec::Isometry3<S> truth = camera_lidar<S>(kitti_like_rotation(), kCentreTruth);
  const lcec::Isometry3<S> estimate = camera_lidar<S>(kitti_like_rotation() * rot_y(0.5), kCentreTruth);
  const lcec::CalibrationError<S> e = lcec::calibration_error(estimate, truth);
  check_error(e, 0, 0.5, 0, Eigen::Vector3d::Zero());
  CHECK(std::abs(e.geodesic_deg - 0.5) <= angle_tol<S>());
}

TEST_CASE_TEMPLATE("to_string and operator<<", S, float, double) {
  const lcec::Isometry3<S> truth = camera_lidar<S>(kitti_like_rotation(), kCentreTruth);
  const lcec::Isometry3<S> estimate = camera_lidar<S>(kitti_like_rotation() * rot_z(1.0), kCentreTruth + Eigen::Vector3d(0.1, 0, 0));
  const lcec::CalibrationError<S> e = lcec::calibration_error(estimate, truth);
  const std::string expected = "e_r 1.000 deg (yaw 1.000, pitch 0.000, roll 0.000), e_t 0.1000 m (x 0.1000, y 0.0000, z 0.0000)";
  CHECK(lcec::to_string(e) == expected);
  std::ostringstream out;
  out << std::setprecision(2) << e << ' ' << 0.123456;
  CHECK(out.str() == expected + " 0.12");  // the caller's precision is left alone
}

TEST_CASE_TEMPLATE("calibration_error rejects a non-finite transform, naming it", S, float, double) {
  const lcec::Isometry3<S> truth = camera_lidar<S>(kitti_like_rotation(), kCentreTruth);
  lcec::Isometry3<S> bad = truth;
  bad.translation().y() = std::numeric_limits<S>::quiet_NaN();
  const auto message = [](const auto& f) -> std::string {
    try {
      f();
    } catch (const lcec::InvalidArgument& error) {
      return error.what();
    }
    return {};
  };
  CHECK(message([&] { lcec::calibration_error(bad, truth); }).find("T_camera_lidar_estimate") != std::string::npos);
  CHECK(message([&] { lcec::calibration_error(truth, bad); }).find("T_camera_lidar_truth") != std::string::npos);
}

TEST_CASE("perturbed_pose: exactly the asked geodesic angle and camera-centre distance, seeded") {
  lcec::Isometry3d truth = lcec::Isometry3d::Identity();
  truth.linear() << 0, -1, 0, 0, 0, -1, 1, 0, 0;  // front-facing
  truth.translation() = Eigen::Vector3d(0.06, -0.08, -0.27);
  lcec::Random random(7);
  for (const auto& [deg, m] : {std::pair{2.0, 0.2}, std::pair{10.0, 1.0}, std::pair{0.0, 0.0}}) {
    const lcec::CalibrationError<double> e = lcec::calibration_error(lcec::perturbed_pose(truth, deg, m, random), truth);
    CHECK(e.geodesic_deg == doctest::Approx(deg).epsilon(1e-9));
    CHECK(e.translation_m == doctest::Approx(m).epsilon(1e-9));
  }
  lcec::Random first(3), second(3), other(4);
  const lcec::Isometry3d a = lcec::perturbed_pose(truth, 2.0, 0.2, first);
  CHECK(a.isApprox(lcec::perturbed_pose(truth, 2.0, 0.2, second), 0.0));
  CHECK_FALSE(a.isApprox(lcec::perturbed_pose(truth, 2.0, 0.2, other), 1e-6));
}
