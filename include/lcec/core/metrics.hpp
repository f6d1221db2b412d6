#pragma once
/// \file
/// Calibration error metrics of the paper (supplement Eq. 17): the Euler-angle rotation
/// error e_r with its yaw / pitch / roll parts, the camera-centre error e_t with its X / Y / Z
/// parts, and the geodesic rotation angle.

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cmath>
#include <iomanip>
#include <ostream>
#include <sstream>
#include <string>

#include "lcec/core/error.hpp"
#include "lcec/core/finite.hpp"
#include "lcec/core/random.hpp"
#include "lcec/core/se3.hpp"

namespace lcec {

/// Error of an estimated T_camera_lidar against the ground truth. Every field is >= 0.
/// Rotation parts are in degrees about the LiDAR axes (x forward, y left, z up); translation
/// parts in metres along the LiDAR axes.
template <class Scalar>
struct CalibrationError {
  Scalar rotation_deg = 0;     ///< e_r: norm of (yaw, pitch, roll) of the error rotation, degrees
  Scalar yaw_deg = 0;          ///< |angle about LiDAR z|, degrees
  Scalar pitch_deg = 0;        ///< |angle about LiDAR y|, degrees
  Scalar roll_deg = 0;         ///< |angle about LiDAR x|, degrees
  Scalar translation_m = 0;    ///< e_t: distance between the two camera centres, metres
  Scalar x_m = 0;              ///< |camera-centre difference along LiDAR x|, metres
  Scalar y_m = 0;              ///< |camera-centre difference along LiDAR y|, metres
  Scalar z_m = 0;              ///< |camera-centre difference along LiDAR z|, metres
  Scalar geodesic_deg = 0;     ///< angle of the error rotation, degrees (= rotation_deg to first order)
};

/// Eq. (17) (supplement) for an estimate T_camera_lidar_estimate = (R*, t*) against the truth
/// T_camera_lidar_truth = (R, t), both mapping LiDAR points into the camera frame.
/// Throws InvalidArgument naming the argument when either has a non-finite entry.
template <class Scalar>
CalibrationError<Scalar> calibration_error(const Isometry3<Scalar>& T_camera_lidar_estimate, const Isometry3<Scalar>& T_camera_lidar_truth) {
  using Mat3 = Eigen::Matrix<Scalar, 3, 3>;
  using Vec3 = Eigen::Matrix<Scalar, 3, 1>;
  if (!all_finite(T_camera_lidar_estimate.matrix())) {
    throw InvalidArgument("calibration_error: T_camera_lidar_estimate has a non-finite entry");
  }
  if (!all_finite(T_camera_lidar_truth.matrix())) {
    throw InvalidArgument("calibration_error: T_camera_lidar_truth has a non-finite entry");
  }
  const Mat3 R_estimate = T_camera_lidar_estimate.linear();
  const Mat3 R_truth = T_camera_lidar_truth.linear();

  // Eq. (17) (supplement): e_r = |r* - r|, the difference of the Euler-angle vectors of the
  // estimated and true rotations. T_camera_lidar rotates by +-90 deg (LiDAR x forward -> camera
  // z), where the Euler angles of R itself sit at gimbal lock and their difference is
  // meaningless. We take instead the Euler angles of the error rotation
  //   dR = R_truth^T R_estimate   (R_estimate = R_truth dR),
  // which acts in the LiDAR frame (x forward, y left, z up), in the ZYX convention
  // dR = Rz(yaw) Ry(pitch) Rx(roll). To first order in the error they equal r* - r of any
  // LiDAR-frame Euler parametrisation away from its singularity.
  const Mat3 dR = R_truth.transpose() * R_estimate;
  const Scalar yaw = std::atan2(dR(1, 0), dR(0, 0));
  const Scalar pitch = std::atan2(-dR(2, 0), std::hypot(dR(2, 1), dR(2, 2)));
  const Scalar roll = std::atan2(dR(2, 1), dR(2, 2));
  const Scalar to_deg = Scalar(180) / Scalar(EIGEN_PI);

  // Eq. (17) (supplement): e_t = |-R*^T t* + R^T t|, the distance between the camera centres
  // c = -R^T t expressed in the LiDAR frame.
  const Vec3 centre_estimate = -(R_estimate.transpose() * T_camera_lidar_estimate.translation());
  const Vec3 centre_truth = -(R_truth.transpose() * T_camera_lidar_truth.translation());
  const Vec3 centre_difference = centre_estimate - centre_truth;

  CalibrationError<Scalar> e;
  e.yaw_deg = std::abs(yaw) * to_deg;
  e.pitch_deg = std::abs(pitch) * to_deg;
  e.roll_deg = std::abs(roll) * to_deg;
  e.rotation_deg = Vec3(e.yaw_deg, e.pitch_deg, e.roll_deg).norm();
  e.x_m = std::abs(centre_difference.x());
  e.y_m = std::abs(centre_difference.y());
  e.z_m = std::abs(centre_difference.z());
  e.translation_m = centre_difference.norm();
  e.geodesic_deg = rotation_angle(dR) * to_deg;
  return e;
}

/// A start at a given distance from the truth, for accuracy-vs-start experiments: T_true's
/// rotation turned (on the left) by exactly `angle_deg` about a random axis and its camera
/// centre moved by exactly `distance_m` in a random direction, so that the geodesic angle and
/// e_t of calibration_error(result, T_true) are angle_deg and distance_m. Draws six normal
/// deviates from `random` (axis, then direction).
template <class Scalar>
Isometry3<Scalar> perturbed_pose(const Isometry3<Scalar>& T_true, double angle_deg, double distance_m, Random& random) {
  using Vec3 = Eigen::Matrix<Scalar, 3, 1>;
  const auto unit = [&random] {
    for (;;) {
      const Eigen::Vector3d v(random.normal(), random.normal(), random.normal());
      if (v.norm() > 1e-9) return Eigen::Vector3d(v.normalized());
    }
  };
  const Eigen::Vector3d axis = unit();
  const Eigen::Vector3d direction = unit();
  const Eigen::Matrix<Scalar, 3, 3> R =
      Eigen::AngleAxis<Scalar>(static_cast<Scalar>(angle_deg * 3.14159265358979323846 / 180.0), axis.cast<Scalar>()).toRotationMatrix() *
      T_true.linear();
  const Vec3 centre = -(T_true.linear().transpose() * T_true.translation()) + static_cast<Scalar>(distance_m) * direction.cast<Scalar>();
  Isometry3<Scalar> T = Isometry3<Scalar>::Identity();
  T.linear() = R;
  T.translation() = -(R * centre);
  return T;
}

/// "e_r 0.123 deg (yaw 0.100, pitch 0.050, roll 0.050), e_t 0.0123 m (x 0.0100, y 0.0050,
/// z 0.0050)": degrees with 3 decimals, metres with 4.
template <class Scalar>
std::string to_string(const CalibrationError<Scalar>& e) {
  std::ostringstream out;
  out << std::fixed << std::setprecision(3) << "e_r " << static_cast<double>(e.rotation_deg) << " deg (yaw "
      << static_cast<double>(e.yaw_deg) << ", pitch " << static_cast<double>(e.pitch_deg) << ", roll "
      << static_cast<double>(e.roll_deg) << "), " << std::setprecision(4) << "e_t " << static_cast<double>(e.translation_m)
      << " m (x " << static_cast<double>(e.x_m) << ", y " << static_cast<double>(e.y_m) << ", z " << static_cast<double>(e.z_m)
      << ")";
  return out.str();
}

/// Writes to_string(e); leaves the stream's formatting flags as they were.
template <class Scalar>
std::ostream& operator<<(std::ostream& out, const CalibrationError<Scalar>& e) {
  return out << to_string(e);
}

}  // namespace lcec
