#pragma once
/// \file
/// SE(3) conventions of lcec, stated once:
///  - a transform `T_b_a` maps points of frame a into frame b: p_b = R p_a + t;
///  - at the API it is `Eigen::Transform<Scalar, 3, Eigen::Isometry>`;
///  - tangent vectors are ordered [omega; v] (rotation first, radians then metres);
///  - perturbations act on the left: T <- exp(delta) * T.
///
/// Consequences used throughout: a Jacobian `J_x_xi` is d x(exp(delta) * T) / d delta at
/// delta = 0, so it acts in the *target* frame of T (the camera frame for T_camera_lidar);
/// after a Gauss–Newton step delta, the update is `T = perturb_left(T, delta)`.
///
/// Functions take fixed-size `Eigen::Matrix` arguments so that Scalar is deduced; pass an
/// expression through its evaluated type (`hat<double>(a - b)` or `hat(Vector3d(a - b))`).

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "lcec/core/camera.hpp"
#include "lcec/core/error.hpp"
#include "lcec/core/finite.hpp"

namespace lcec {

template <class Scalar>
using Isometry3 = Eigen::Transform<Scalar, 3, Eigen::Isometry>;
using Isometry3d = Isometry3<double>;
using Isometry3f = Isometry3<float>;

/// A tangent vector of SE(3), [omega (rad); v (m)], or any other 6-vector (a gradient).
template <class Scalar>
using Vector6 = Eigen::Matrix<Scalar, 6, 1>;
using Vector6d = Vector6<double>;
using Vector6f = Vector6<float>;

/// max_ij |(R^T R - I)_ij|: how far the columns of R are from orthonormal (NaN when R is not
/// finite). Written out: the Eigen product expression costs ~0.1 s of compile per scalar
/// type in every translation unit that includes this header.
template <class Scalar>
Scalar orthogonality_error(const Eigen::Matrix<Scalar, 3, 3>& R) {
  if (!all_finite(R)) return std::numeric_limits<Scalar>::quiet_NaN();
  Scalar error = 0;
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) {
      const Scalar dot = R(0, i) * R(0, j) + R(1, i) * R(1, j) + R(2, i) * R(2, j);
      error = std::max(error, std::abs(dot - Scalar(i == j ? 1 : 0)));
    }
  }
  return error;
}

/// det R of a 3x3 matrix, by cofactors along the first row.
template <class Scalar>
Scalar determinant3(const Eigen::Matrix<Scalar, 3, 3>& R) {
  return R(0, 0) * (R(1, 1) * R(2, 2) - R(1, 2) * R(2, 1)) - R(0, 1) * (R(1, 0) * R(2, 2) - R(1, 2) * R(2, 0)) +
         R(0, 2) * (R(1, 0) * R(2, 1) - R(1, 1) * R(2, 0));
}

/// True when R is finite, orthonormal to within `tolerance` (orthogonality_error) and proper
/// (det R > 0).
template <class Scalar>
bool is_rotation(const Eigen::Matrix<Scalar, 3, 3>& R, Scalar tolerance) {
  return orthogonality_error(R) <= tolerance && determinant3(R) > Scalar(0);
}

/// A rigid transform from a rotation matrix and a translation as read from a file or a
/// user: throws InvalidArgument naming `what` when R is not a rotation (non-finite,
/// determinant far from +1, or columns far from orthonormal), and projects R onto SO(3)
/// otherwise (calibration files carry ~1e-6 rounding).
template <class Scalar>
Isometry3<Scalar> isometry_from_rt(const Eigen::Matrix<Scalar, 3, 3>& R, const Eigen::Matrix<Scalar, 3, 1>& t, const std::string& what) {
  if (!all_finite(R) || !all_finite(t)) throw InvalidArgument(what + ": rotation or translation has a non-finite entry");
  const Scalar orthogonality = orthogonality_error(R);
  const Scalar det = determinant3(R);
  if (orthogonality > Scalar(1e-2) || det < Scalar(0.5)) {
    throw InvalidArgument(what + ": the 3x3 rotation part is not a rotation matrix (R^T R - I up to " +
                          std::to_string(static_cast<double>(orthogonality)) + ", det " + std::to_string(static_cast<double>(det)) + ")");
  }
  const Eigen::JacobiSVD<Eigen::Matrix<Scalar, 3, 3>> svd(R, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Isometry3<Scalar> T = Isometry3<Scalar>::Identity();
  T.linear() = svd.matrixU() * svd.matrixV().transpose();
  T.translation() = t;
  return T;
}

/// As isometry_from_rt, from a 4x4 (last row must be 0 0 0 1) or 3x4 matrix.
template <class Derived>
Isometry3<typename Derived::Scalar> isometry_from_matrix(const Eigen::MatrixBase<Derived>& M, const std::string& what) {
  using Scalar = typename Derived::Scalar;
  if (!((M.rows() == 4 || M.rows() == 3) && M.cols() == 4)) {
    throw InvalidArgument(what + ": expected a 4x4 or 3x4 matrix, got " + std::to_string(M.rows()) + "x" + std::to_string(M.cols()));
  }
  if (M.rows() == 4) {
    const Eigen::Matrix<Scalar, 1, 4> last = M.row(3);
    if ((last - Eigen::Matrix<Scalar, 1, 4>(0, 0, 0, 1)).cwiseAbs().maxCoeff() > Scalar(1e-6)) {
      throw InvalidArgument(what + ": last row of the 4x4 transform must be 0 0 0 1");
    }
  }
  const Eigen::Matrix<Scalar, 3, 3> R = M.template block<3, 3>(0, 0);
  const Eigen::Matrix<Scalar, 3, 1> t = M.template block<3, 1>(0, 3);
  return isometry_from_rt<Scalar>(R, t, what);
}

namespace detail {

/// Below this rotation angle (radians) the closed-form coefficients of exp, log and the
/// Jacobians are replaced by their Taylor series: eps^(1/4) (1.2e-4 for double, 1.9e-2 for
/// float), where the series truncated after the theta^2 term is exact to rounding and the
/// closed forms, which subtract nearly equal numbers, are not yet needed.
template <class Scalar>
Scalar small_angle() {
  return std::sqrt(std::sqrt(std::numeric_limits<Scalar>::epsilon()));
}

/// Coefficients of R = I + a hat(w) + b hat(w)^2 and J_l = I + b hat(w) + c hat(w)^2 for a
/// rotation angle theta = |w|: a = sin(theta)/theta, b = (1 - cos theta)/theta^2,
/// c = (theta - sin theta)/theta^3.
template <class Scalar>
struct So3Coefficients {
  Scalar a, b, c;
};

template <class Scalar>
So3Coefficients<Scalar> so3_coefficients(Scalar theta) {
  const Scalar theta2 = theta * theta;
  if (theta < small_angle<Scalar>()) {
    return {Scalar(1) - theta2 / Scalar(6), Scalar(0.5) - theta2 / Scalar(24), Scalar(1) / Scalar(6) - theta2 / Scalar(120)};
  }
  const Scalar sin_theta = std::sin(theta);
  const Scalar half_sinc = std::sin(theta / Scalar(2)) / (theta / Scalar(2));
  // 1 - cos(theta) written as 2 sin^2(theta/2): no cancellation at small theta
  return {sin_theta / theta, Scalar(0.5) * half_sinc * half_sinc, (theta - sin_theta) / (theta2 * theta)};
}

}  // namespace detail

/// The skew-symmetric matrix of omega: hat(omega) p = omega x p.
template <class Scalar>
Eigen::Matrix<Scalar, 3, 3> hat(const Eigen::Matrix<Scalar, 3, 1>& omega) {
  Eigen::Matrix<Scalar, 3, 3> Omega;
  Omega << Scalar(0), -omega.z(), omega.y(),  //
      omega.z(), Scalar(0), -omega.x(),       //
      -omega.y(), omega.x(), Scalar(0);
  return Omega;
}

/// Inverse of hat(): the vector of a skew-symmetric matrix. For a matrix that is not exactly
/// skew-symmetric it returns the vector of its antisymmetric part, (Omega - Omega^T) / 2.
template <class Scalar>
Eigen::Matrix<Scalar, 3, 1> vee(const Eigen::Matrix<Scalar, 3, 3>& Omega) {
  return Eigen::Matrix<Scalar, 3, 1>(Omega(2, 1) - Omega(1, 2), Omega(0, 2) - Omega(2, 0), Omega(1, 0) - Omega(0, 1)) / Scalar(2);
}

/// Geodesic angle of a rotation matrix, in radians, in [0, pi]: atan2(|vee(R)|, (tr R - 1)/2),
/// accurate at both ends (acos of the trace loses half the digits near 0 and near pi).
template <class Scalar>
Scalar rotation_angle(const Eigen::Matrix<Scalar, 3, 3>& R) {
  const Scalar sin_theta = vee(R).norm();
  const Scalar cos_theta = (R.trace() - Scalar(1)) / Scalar(2);
  return std::atan2(sin_theta, cos_theta);
}

/// Rotation matrix exp(hat(omega)) of a rotation vector omega (axis times angle, radians).
template <class Scalar>
Eigen::Matrix<Scalar, 3, 3> so3_exp(const Eigen::Matrix<Scalar, 3, 1>& omega) {
  const auto k = detail::so3_coefficients(omega.norm());
  const Eigen::Matrix<Scalar, 3, 3> Omega = hat(omega);
  return Eigen::Matrix<Scalar, 3, 3>::Identity() + k.a * Omega + k.b * Omega * Omega;
}

/// Rotation vector of a rotation matrix (inverse of so3_exp), with angle |omega| in [0, pi].
/// Near the identity it uses the antisymmetric part of R with a Taylor factor; for angles
/// beyond pi/2 it takes the axis from the symmetric part, R + R^T = 2 cos(theta) I +
/// 2 (1 - cos theta) a a^T, because the antisymmetric part vanishes as sin(theta) -> 0.
/// At exactly pi, omega and -omega are the same rotation; either may be returned.
template <class Scalar>
Eigen::Matrix<Scalar, 3, 1> so3_log(const Eigen::Matrix<Scalar, 3, 3>& R) {
  using Vec3 = Eigen::Matrix<Scalar, 3, 1>;
  const Vec3 w = vee(R);  // sin(theta) * axis
  const Scalar sin_theta = w.norm();
  const Scalar cos_theta = (R.trace() - Scalar(1)) / Scalar(2);
  const Scalar theta = std::atan2(sin_theta, cos_theta);
  if (cos_theta >= Scalar(0)) {
    // theta <= pi/2: sin(theta) >= theta * 2/pi, so theta / sin(theta) is well conditioned
    const Scalar theta_over_sin =
        theta < detail::small_angle<Scalar>() ? Scalar(1) + theta * theta / Scalar(6) : theta / sin_theta;
    return theta_over_sin * w;
  }
  // theta > pi/2: (R + R^T)/2 - cos(theta) I = (1 - cos theta) a a^T; its column with the
  // largest diagonal entry (>= 1/3 of the trace) is a well-conditioned multiple of a.
  const Eigen::Matrix<Scalar, 3, 3> M =
      (R + R.transpose()) / Scalar(2) - cos_theta * Eigen::Matrix<Scalar, 3, 3>::Identity();
  Eigen::Index i = 0;
  M.diagonal().maxCoeff(&i);
  Vec3 axis = M.col(i);
  const Scalar axis_norm = axis.norm();
  if (!(axis_norm > Scalar(0))) return Vec3::Zero();  // only for a matrix that is not a rotation
  axis /= axis_norm;
  if (axis.dot(w) < Scalar(0)) axis = -axis;  // the antisymmetric part fixes the sign (free at pi)
  return theta * axis;
}

/// Left Jacobian of SO(3): exp(omega + d) = exp(J_l(omega) d) exp(omega) to first order in d.
/// J_l = I + (1 - cos theta)/theta^2 hat(omega) + (theta - sin theta)/theta^3 hat(omega)^2.
/// It also maps v to the translation of se3_exp([omega; v]).
template <class Scalar>
Eigen::Matrix<Scalar, 3, 3> so3_left_jacobian(const Eigen::Matrix<Scalar, 3, 1>& omega) {
  const auto k = detail::so3_coefficients(omega.norm());
  const Eigen::Matrix<Scalar, 3, 3> Omega = hat(omega);
  return Eigen::Matrix<Scalar, 3, 3>::Identity() + k.b * Omega + k.c * Omega * Omega;
}

/// Inverse of so3_left_jacobian, in closed form:
/// J_l^-1 = I - hat(omega)/2 + (1 - (theta/2) cot(theta/2))/theta^2 hat(omega)^2.
/// Finite for |omega| < 2 pi (so for every output of so3_log), singular at 2 pi.
template <class Scalar>
Eigen::Matrix<Scalar, 3, 3> so3_left_jacobian_inverse(const Eigen::Matrix<Scalar, 3, 1>& omega) {
  const Scalar theta = omega.norm();
  Scalar d;
  if (theta < detail::small_angle<Scalar>()) {
    d = Scalar(1) / Scalar(12) + theta * theta / Scalar(720);
  } else {
    const Scalar half = theta / Scalar(2);
    // cot written as cos/sin: at theta = pi it is exactly 0 instead of 0/0
    d = (Scalar(1) - half * std::cos(half) / std::sin(half)) / (theta * theta);
  }
  const Eigen::Matrix<Scalar, 3, 3> Omega = hat(omega);
  return Eigen::Matrix<Scalar, 3, 3>::Identity() - Omega / Scalar(2) + d * Omega * Omega;
}

/// Exponential of a twist xi = [omega (rad); v (m)]: rotation so3_exp(omega), translation
/// so3_left_jacobian(omega) v.
template <class Scalar>
Isometry3<Scalar> se3_exp(const Vector6<Scalar>& xi) {
  const Eigen::Matrix<Scalar, 3, 1> omega = xi.template head<3>();
  const Eigen::Matrix<Scalar, 3, 1> v = xi.template tail<3>();
  const auto k = detail::so3_coefficients(omega.norm());
  const Eigen::Matrix<Scalar, 3, 3> Omega = hat(omega);
  const Eigen::Matrix<Scalar, 3, 3> Omega2 = Omega * Omega;
  Isometry3<Scalar> T = Isometry3<Scalar>::Identity();
  T.linear() = Eigen::Matrix<Scalar, 3, 3>::Identity() + k.a * Omega + k.b * Omega2;
  T.translation() = v + k.b * (Omega * v) + k.c * (Omega2 * v);
  return T;
}

/// Logarithm of a rigid transform (inverse of se3_exp): [omega; v] with omega = so3_log(R)
/// and v = so3_left_jacobian_inverse(omega) t. At a rotation of exactly pi the sign of omega
/// is free, and v follows the choice made.
template <class Scalar>
Vector6<Scalar> se3_log(const Isometry3<Scalar>& T) {
  const Eigen::Matrix<Scalar, 3, 3> R = T.linear();
  const Eigen::Matrix<Scalar, 3, 1> t = T.translation();
  const Eigen::Matrix<Scalar, 3, 1> omega = so3_log(R);
  Vector6<Scalar> xi;
  xi.template head<3>() = omega;
  xi.template tail<3>() = so3_left_jacobian_inverse(omega) * t;
  return xi;
}

/// The left retraction of lcec: exp(delta) * T_b_a, delta = [omega; v] expressed in frame b.
template <class Scalar>
Isometry3<Scalar> perturb_left(const Isometry3<Scalar>& T_b_a, const Vector6<Scalar>& delta) {
  return se3_exp(delta) * T_b_a;
}

/// J_p_xi = d (exp(delta) p) / d delta at delta = 0 (3x6) for a point p already expressed in
/// the target frame of the perturbed transform (p = T_b_a p_a): [-hat(p) | I].
template <class Scalar>
Eigen::Matrix<Scalar, 3, 6> point_jacobian(const Eigen::Matrix<Scalar, 3, 1>& p) {
  Eigen::Matrix<Scalar, 3, 6> J_p_xi;
  J_p_xi.template leftCols<3>() = -hat(p);
  J_p_xi.template rightCols<3>().setIdentity();
  return J_p_xi;
}

/// J_uv_xi = d pi(exp(delta) T_camera_lidar p_lidar) / d delta at delta = 0 (2x6, pixels per
/// radian and per metre) for the distortion-free pinhole u = fx x/z + cx, v = fy y/z + cy,
/// given p_camera = T_camera_lidar p_lidar = (x, y, z). Requires z != 0; callers cull points
/// at or behind the camera first. With distortion, use project_with_jacobian().
template <class Scalar>
Eigen::Matrix<Scalar, 2, 6> pinhole_projection_jacobian(Scalar fx, Scalar fy, const Eigen::Matrix<Scalar, 3, 1>& p_camera) {
  const Scalar inv_z = Scalar(1) / p_camera.z();
  const Scalar xn = p_camera.x() * inv_z, yn = p_camera.y() * inv_z;  // normalised coordinates
  Eigen::Matrix<Scalar, 2, 6> J_uv_xi;
  // = [fx/z 0 -fx x/z^2; 0 fy/z -fy y/z^2] * [-hat(p_camera) | I], multiplied out
  J_uv_xi << -fx * xn * yn, fx * (Scalar(1) + xn * xn), -fx * yn, fx * inv_z, Scalar(0), -fx * xn * inv_z,  //
      -fy * (Scalar(1) + yn * yn), fy * xn * yn, fy * xn, Scalar(0), fy * inv_z, -fy * yn * inv_z;
  return J_uv_xi;
}

/// Pixel of a camera-frame point and J_uv_xi = d uv(exp(delta) p_camera) / d delta at
/// delta = 0 (2x6) for any camera model (lcec/core/camera.hpp), lens distortion included:
/// camera.project's J_uv_p times point_jacobian(p_camera). Returns false, leaving uv and
/// J_uv_xi untouched, when the camera does not image the point.
template <class Camera>
bool project_with_jacobian(const Camera& camera, const Eigen::Matrix<typename Camera::scalar, 3, 1>& p_camera,
                           Eigen::Matrix<typename Camera::scalar, 2, 1>& uv, Eigen::Matrix<typename Camera::scalar, 2, 6>& J_uv_xi) {
  check_camera_model<Camera>();
  using Scalar = typename Camera::scalar;
  Eigen::Matrix<Scalar, 2, 3> J_uv_p;
  Eigen::Matrix<Scalar, 2, 1> projected;
  if (!camera.project(p_camera, projected, J_uv_p)) return false;
  uv = projected;
  J_uv_xi = J_uv_p * point_jacobian(p_camera);
  return true;
}

}  // namespace lcec
