#include "lcec/core/se3.hpp"

#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "lcec/core/camera.hpp"
#include "lcec/core/random.hpp"
#include "test_helpers.hpp"

using lcec::test::tolerance;

namespace {

using Vec3d = Eigen::Vector3d;
using Mat3d = Eigen::Matrix3d;
constexpr double kPi = EIGEN_PI;

template <class S>
using Vec3 = Eigen::Matrix<S, 3, 1>;
template <class S>
using Mat3 = Eigen::Matrix<S, 3, 3>;

// Several draws in one expression go in braces or apart: a braced list is evaluated in
// order, a call's arguments and the operands of * are not, and the data must not depend on
// the compiler.

Vec3d random_unit_vector(lcec::Random& rng) {
  Vec3d a;
  do {
    a = Vec3d{rng.normal(), rng.normal(), rng.normal()};
  } while (a.norm() < 1e-3);
  return a.normalized();
}

/// A rotation vector with a random axis and an angle uniform in [min_angle, max_angle].
Vec3d random_rotation_vector(lcec::Random& rng, double min_angle, double max_angle) {
  const double angle = rng.uniform(min_angle, max_angle);
  return angle * random_unit_vector(rng);
}

Vec3d random_vector(lcec::Random& rng, double half_range) {
  return Vec3d{rng.uniform(-half_range, half_range), rng.uniform(-half_range, half_range), rng.uniform(-half_range, half_range)};
}

lcec::Vector6d twist(const Vec3d& omega, const Vec3d& v) {
  lcec::Vector6d xi;
  xi << omega, v;
  return xi;
}

/// A random pose: rotation angle up to 3 rad, translation within +-2 m.
lcec::Isometry3d random_pose(lcec::Random& rng) {
  lcec::Isometry3d T = lcec::Isometry3d::Identity();
  T.linear() = Eigen::AngleAxisd{rng.uniform(0.0, 3.0), random_unit_vector(rng)}.toRotationMatrix();
  T.translation() = random_vector(rng, 2.0);
  return T;
}

/// The poses every Jacobian is checked at: identity, near identity, random.
std::vector<lcec::Isometry3d> test_poses(lcec::Random& rng) {
  std::vector<lcec::Isometry3d> poses{lcec::Isometry3d::Identity()};
  for (int i = 0; i < 3; ++i) {
    lcec::Isometry3d T = lcec::Isometry3d::Identity();
    T.linear() = Eigen::AngleAxisd(1e-7, random_unit_vector(rng)).toRotationMatrix();
    T.translation() = 1e-7 * random_unit_vector(rng);
    poses.push_back(T);
  }
  for (int i = 0; i < 10; ++i) poses.push_back(random_pose(rng));
  return poses;
}

/// Central differences of f: R^Cols -> R^Rows at 0, in double.
template <int Rows, int Cols, class F>
Eigen::Matrix<double, Rows, Cols> numeric_jacobian(const F& f, double h = 1e-6) {
  Eigen::Matrix<double, Rows, Cols> J;
  for (int k = 0; k < Cols; ++k) {
    Eigen::Matrix<double, Cols, 1> d = Eigen::Matrix<double, Cols, 1>::Zero();
    d[k] = h;
    const Eigen::Matrix<double, Rows, 1> plus = f(d);
    const Eigen::Matrix<double, Rows, 1> minus = f(Eigen::Matrix<double, Cols, 1>(-d));
    J.col(k) = (plus - minus) / (2 * h);
  }
  return J;
}

/// Matrix exponential of the 4x4 twist [hat(omega) v; 0 0] by scaling and squaring of a
/// 20-term Taylor series: an oracle for se3_exp independent of its closed form.
Eigen::Matrix4d twist_matrix_exponential(const lcec::Vector6d& xi) {
  Eigen::Matrix4d X = Eigen::Matrix4d::Zero();
  X.block<3, 3>(0, 0) << 0, -xi[2], xi[1], xi[2], 0, -xi[0], -xi[1], xi[0], 0;
  X.block<3, 1>(0, 3) = xi.tail<3>();
  int squarings = 0;
  while (X.cwiseAbs().maxCoeff() > 0.1) {
    X /= 2;
    ++squarings;
  }
  Eigen::Matrix4d sum = Eigen::Matrix4d::Identity(), term = Eigen::Matrix4d::Identity();
  for (int k = 1; k <= 20; ++k) {
    term = term * X / k;
    sum += term;
  }
  for (int i = 0; i < squarings; ++i) sum = sum * sum;
  return sum;
}

/// The message of the lcec::InvalidArgument that f throws, or "" when it throws nothing.
template <class F>
std::string invalid_argument_message(const F& f) {
  try {
    f();
  } catch (const lcec::InvalidArgument& e) {
    return e.what();
  }
  return {};
}

template <class S>
lcec::PinholeCamera<S> distorted_camera() {
  lcec::RadTanDistortion<S> d;
  d.k1 = S(-0.3);
  d.k2 = S(0.1);
  d.p1 = S(1e-3);
  d.p2 = S(-5e-4);
  d.k3 = S(0.02);
  return lcec::PinholeCamera<S>(S(700), S(690), S(640), S(360), 1280, 720, d);
}

/// A camera-frame point in front of the camera, inside a +-0.6 normalised field of view
/// (within the distortion's monotonic radius), 2..30 m deep.
Vec3d random_point_in_front(lcec::Random& rng) {
  const double z = rng.uniform(2.0, 30.0);
  return Vec3d{rng.uniform(-0.6, 0.6) * z, rng.uniform(-0.6, 0.6) * z, z};
}

}  // namespace

TEST_CASE_TEMPLATE("hat is the cross product and vee inverts it", S, float, double) {
  lcec::Random rng(101);
  for (int i = 0; i < 50; ++i) {
    const Vec3<S> w = random_vector(rng, 3.0).cast<S>();
    const Vec3<S> p = random_vector(rng, 10.0).cast<S>();
    const Mat3<S> W = lcec::hat(w);
    LCEC_CHECK_NEAR(W * p, w.cross(p), tolerance<S>(1e-5, 1e-13));
    LCEC_CHECK_NEAR(Mat3<S>(W + W.transpose()), Mat3<S>::Zero(), 0.0);
    LCEC_CHECK_NEAR(lcec::vee(W), w, 0.0);
    // vee keeps the antisymmetric part of a matrix that is not skew-symmetric
    const Mat3<S> symmetric = (Mat3<S>() << 1, 2, 3, 2, 4, 5, 3, 5, 6).finished();
    LCEC_CHECK_NEAR(lcec::vee(Mat3<S>(W + symmetric)), w, tolerance<S>(3e-6, 1e-14));
  }
  CHECK(lcec::hat(Vec3<S>(1, 2, 3)) == (Mat3<S>() << 0, -3, 2, 3, 0, -1, -2, 1, 0).finished());
}

TEST_CASE_TEMPLATE("so3_exp and so3_log at the identity", S, float, double) {
  const Vec3<S> zero = Vec3<S>::Zero();
  const Mat3<S> identity = Mat3<S>::Identity();
  CHECK(lcec::so3_exp(zero) == identity);
  CHECK(lcec::so3_log(identity) == zero);
  CHECK(lcec::rotation_angle(identity) == S(0));
  CHECK(lcec::so3_left_jacobian(zero) == identity);
  CHECK(lcec::so3_left_jacobian_inverse(zero) == identity);
}

TEST_CASE_TEMPLATE("so3_exp agrees with Eigen's AngleAxis from 1e-8 to 3 rad, so3_log inverts it", S, float, double) {
  // The sweep crosses the Taylor/closed-form switch of both scalars (1.9e-2 and 1.2e-4 rad).
  lcec::Random rng(202);
  for (double decade = 1e-8; decade < 5; decade *= 10) {
    for (double mantissa : {1.0, 1.9, 3.0}) {
      const double angle = decade * mantissa;
      if (angle > 3.0) continue;
      const Vec3d axis = random_unit_vector(rng);
      const Vec3<S> omega = (angle * axis).cast<S>();
      const Mat3d R_reference = Eigen::AngleAxisd(omega.template cast<double>().norm(), omega.template cast<double>().normalized()).toRotationMatrix();
      CAPTURE(angle);
      const Mat3<S> R = lcec::so3_exp(omega);
      LCEC_CHECK_NEAR(R, R_reference, tolerance<S>(5e-6, 1e-13));
      LCEC_CHECK_NEAR(Mat3<S>(R.transpose() * R), Mat3<S>::Identity(), tolerance<S>(5e-6, 1e-13));
      // relative to the angle, so that 1e-8 rad is checked as strictly as 1 rad
      const Vec3<S> omega_back = lcec::so3_log(R);
      LCEC_CHECK_NEAR(omega_back, omega, tolerance<S>(3e-6, 1e-13) * std::max(angle, 1e-8) + tolerance<S>(5e-6, 1e-13));
      LCEC_CHECK_NEAR(lcec::so3_log(Mat3<S>(R_reference.cast<S>())), omega, tolerance<S>(3e-6, 1e-13) * std::max(angle, 1e-8) + tolerance<S>(5e-6, 1e-13));
      CHECK(std::abs(static_cast<double>(lcec::rotation_angle(R)) - angle) <= tolerance<S>(3e-6, 1e-13) * angle + tolerance<S>(5e-6, 1e-13));
    }
  }
}

TEST_CASE_TEMPLATE("so3 exp/log round trip at random rotations", S, float, double) {
  lcec::Random rng(303);
  for (int i = 0; i < 200; ++i) {
    const Vec3<S> omega = random_rotation_vector(rng, 0.0, kPi - 1e-3).cast<S>();
    const Mat3<S> R = lcec::so3_exp(omega);
    LCEC_CHECK_NEAR(lcec::so3_log(R), omega, tolerance<S>(5e-6, 1e-13));
    LCEC_CHECK_NEAR(lcec::so3_exp(lcec::so3_log(R)), R, tolerance<S>(3e-6, 1e-14));
    CHECK(std::abs(lcec::rotation_angle(R) - omega.norm()) <= tolerance<S>(3e-6, 1e-13));
  }
}

TEST_CASE_TEMPLATE("so3 exp/log round trip near identity (|omega| ~ 1e-7)", S, float, double) {
  lcec::Random rng(404);
  for (int i = 0; i < 50; ++i) {
    const Vec3<S> omega = random_rotation_vector(rng, 0.5e-7, 2e-7).cast<S>();
    const Mat3<S> R = lcec::so3_exp(omega);
    const Mat3<S> W = lcec::hat(omega);
    LCEC_CHECK_NEAR(R, Mat3<S>(Mat3<S>::Identity() + W + W * W / S(2)), tolerance<S>(2e-7, 1e-15));
    const double relative = (lcec::so3_log(R) - omega).norm() / omega.norm();
    CHECK(relative <= tolerance<S>(1e-6, 1e-12));
    const double angle_relative = std::abs(lcec::rotation_angle(R) - omega.norm()) / omega.norm();
    CHECK(angle_relative <= tolerance<S>(1e-6, 1e-12));
  }
}

TEST_CASE_TEMPLATE("so3_log near pi takes the axis from the symmetric part", S, float, double) {
  lcec::Random rng(505);
  SUBCASE("angle pi - 1e-6") {
    for (int i = 0; i < 100; ++i) {
      const Vec3<S> omega = (S(kPi - 1e-6) * random_unit_vector(rng).cast<S>());
      const Mat3<S> R = lcec::so3_exp(omega);
      // the antisymmetric part is only sin(pi - 1e-6) = 1e-6 here: from it alone a float
      // axis would be off by ~5 %
      LCEC_CHECK_NEAR(lcec::so3_log(R), omega, tolerance<S>(5e-6, 1e-13));
      LCEC_CHECK_NEAR(lcec::so3_exp(lcec::so3_log(R)), R, tolerance<S>(3e-6, 1e-14));
      CHECK(std::abs(lcec::rotation_angle(R) - omega.norm()) <= tolerance<S>(1e-6, 1e-13));
    }
  }
  SUBCASE("angle exactly pi: omega or -omega") {
    for (int i = 0; i < 100; ++i) {
      const Vec3<S> omega = S(kPi) * random_unit_vector(rng).cast<S>();
      const Mat3<S> R = lcec::so3_exp(omega);
      const Vec3<S> omega_back = lcec::so3_log(R);
      const double error = std::min((omega_back - omega).norm(), (omega_back + omega).norm());
      CHECK(error <= tolerance<S>(5e-6, 1e-13));
      CHECK(omega_back.norm() <= S(kPi) * (S(1) + tolerance<S>(5e-7, 1e-14)));
      LCEC_CHECK_NEAR(lcec::so3_exp(omega_back), R, tolerance<S>(1e-5, 1e-14));
      CHECK(std::abs(lcec::rotation_angle(R) - S(kPi)) <= tolerance<S>(3e-6, 1e-13));
    }
  }
  SUBCASE("hand-made half turns") {
    const Mat3<S> half_turn_x = Vec3<S>(1, -1, -1).asDiagonal();
    const Vec3<S> log_x = lcec::so3_log(half_turn_x);
    LCEC_CHECK_NEAR(log_x.cwiseAbs(), Vec3<S>(S(kPi), 0, 0), tolerance<S>(3e-6, 1e-14));
    const Mat3<S> half_turn_xy = (Mat3<S>() << 0, 1, 0, 1, 0, 0, 0, 0, -1).finished();  // about (1, 1, 0)/sqrt(2)
    const Vec3<S> log_xy = lcec::so3_log(half_turn_xy);
    const S c = S(kPi / std::sqrt(2.0));
    CHECK(std::min((log_xy - Vec3<S>(c, c, 0)).norm(), (log_xy + Vec3<S>(c, c, 0)).norm()) <= tolerance<S>(3e-6, 1e-13));
  }
}

TEST_CASE_TEMPLATE("so3_log of KITTI-like +-90 deg frame changes", S, float, double) {
  // LiDAR (x forward, y left, z up) -> camera (x right, y down, z forward): 120 deg about (1, -1, 1)
  const Mat3<S> R_camera_lidar = (Mat3<S>() << 0, -1, 0, 0, 0, -1, 1, 0, 0).finished();
  const Vec3<S> omega = lcec::so3_log(R_camera_lidar);
  LCEC_CHECK_NEAR(omega, Vec3<S>(Vec3<S>(1, -1, 1).normalized() * S(2 * kPi / 3)), tolerance<S>(3e-6, 1e-13));
  LCEC_CHECK_NEAR(lcec::so3_exp(omega), R_camera_lidar, tolerance<S>(3e-6, 1e-14));
  const Mat3<S> R_quarter = (Mat3<S>() << 1, 0, 0, 0, 0, -1, 0, 1, 0).finished();  // 90 deg about x
  LCEC_CHECK_NEAR(lcec::so3_log(R_quarter), Vec3<S>(S(kPi / 2), 0, 0), tolerance<S>(3e-6, 1e-14));
}

TEST_CASE_TEMPLATE("so3 left Jacobian against central differences, and its inverse", S, float, double) {
  lcec::Random rng(606);
  // both sides of the Taylor/closed-form switch of each scalar, then random angles
  std::vector<Vec3d> omegas{Vec3d::Zero(), (kPi - 1e-3) * random_unit_vector(rng)};
  for (double angle : {1e-8, 1e-6, 1e-4, 2e-4, 1e-3, 1.5e-2, 2.5e-2, 0.1, 1.0}) omegas.push_back(angle * random_unit_vector(rng));
  for (int i = 0; i < 20; ++i) omegas.push_back(random_rotation_vector(rng, 0.0, 3.0));
  for (const Vec3d& omega_d : omegas) {
    const Vec3<S> omega = omega_d.cast<S>();
    const Vec3d omega_ref = omega.template cast<double>();
    CAPTURE(omega_ref.transpose());
    const Mat3d R0_inverse = lcec::so3_exp(omega_ref).transpose();
    // exp(omega + d) = exp(J_l d) exp(omega)  =>  J_l = d log(exp(omega + d) exp(omega)^T) / d d
    const Mat3d J_numeric = numeric_jacobian<3, 3>([&](const Vec3d& d) -> Vec3d { return lcec::so3_log(Mat3d(lcec::so3_exp(Vec3d(omega_ref + d)) * R0_inverse)); });
    const Mat3<S> J_l = lcec::so3_left_jacobian(omega);
    LCEC_CHECK_NEAR(J_l, J_numeric, tolerance<S>(2e-6, 1e-8));
    LCEC_CHECK_NEAR(Mat3<S>(J_l * lcec::so3_left_jacobian_inverse(omega)), Mat3<S>::Identity(), tolerance<S>(2e-6, 1e-13));
    LCEC_CHECK_NEAR(Vec3<S>(J_l * omega), omega, tolerance<S>(3e-6, 1e-13));
  }
  // the inverse stays finite at pi (the log's largest angle)
  const Vec3<S> half_turn = S(kPi) * Vec3<S>(0, 0, 1);
  const Mat3<S> J_inverse = lcec::so3_left_jacobian_inverse(half_turn);
  CHECK(J_inverse.allFinite());
  LCEC_CHECK_NEAR(Mat3<S>(lcec::so3_left_jacobian(half_turn) * J_inverse), Mat3<S>::Identity(), tolerance<S>(2e-6, 1e-13));
}

TEST_CASE_TEMPLATE("se3_exp agrees with the 4x4 matrix exponential", S, float, double) {
  lcec::Random rng(707);
  std::vector<lcec::Vector6d> twists{lcec::Vector6d::Zero()};
  const Vec3d tiny = 1e-7 * random_unit_vector(rng);
  twists.push_back(twist(tiny, 1e-7 * random_unit_vector(rng)));
  const Vec3d small = 1e-3 * random_unit_vector(rng);
  twists.push_back(twist(small, random_vector(rng, 1.0)));
  const Vec3d near_pi = (kPi - 1e-6) * random_unit_vector(rng);
  twists.push_back(twist(near_pi, random_vector(rng, 2.0)));
  for (int i = 0; i < 30; ++i) {
    const Vec3d omega = random_rotation_vector(rng, 0.0, 3.0);
    twists.push_back(twist(omega, random_vector(rng, 2.0)));
  }
  for (const lcec::Vector6d& xi_d : twists) {
    const lcec::Vector6<S> xi = xi_d.cast<S>();
    CAPTURE(xi_d.transpose());
    const Eigen::Matrix4d expected = twist_matrix_exponential(xi.template cast<double>());
    const lcec::Isometry3<S> T = lcec::se3_exp(xi);
    LCEC_CHECK_NEAR(T.matrix(), expected, tolerance<S>(2e-6, 1e-12));
    // translation = J_l(omega) v
    LCEC_CHECK_NEAR(T.translation(), Vec3<S>(lcec::so3_left_jacobian(Vec3<S>(xi.template head<3>())) * xi.template tail<3>()), tolerance<S>(3e-6, 1e-13));
  }
}

TEST_CASE_TEMPLATE("se3 exp/log round trips", S, float, double) {
  lcec::Random rng(808);
  SUBCASE("identity") {
    CHECK(lcec::se3_exp(lcec::Vector6<S>(lcec::Vector6<S>::Zero())).matrix() == lcec::Isometry3<S>::Identity().matrix());
    CHECK(lcec::se3_log(lcec::Isometry3<S>::Identity()) == lcec::Vector6<S>::Zero());
  }
  SUBCASE("near identity, |xi| ~ 1e-7") {
    for (int i = 0; i < 50; ++i) {
      const Vec3d omega = random_rotation_vector(rng, 0.5e-7, 2e-7);
      const lcec::Vector6<S> xi = twist(omega, 1e-7 * random_unit_vector(rng)).cast<S>();
      const lcec::Vector6<S> back = lcec::se3_log(lcec::se3_exp(xi));
      CHECK((back - xi).norm() / xi.norm() <= tolerance<S>(1e-6, 1e-12));
    }
  }
  SUBCASE("random") {
    for (int i = 0; i < 200; ++i) {
      const Vec3d omega = random_rotation_vector(rng, 0.0, kPi - 1e-3);
      const lcec::Vector6<S> xi = twist(omega, random_vector(rng, 3.0)).cast<S>();
      const lcec::Isometry3<S> T = lcec::se3_exp(xi);
      LCEC_CHECK_NEAR(lcec::se3_log(T), xi, tolerance<S>(1e-5, 1e-12));
      LCEC_CHECK_NEAR(lcec::se3_exp(lcec::se3_log(T)).matrix(), T.matrix(), tolerance<S>(5e-6, 1e-13));
    }
  }
  SUBCASE("rotation angle pi - 1e-6") {
    for (int i = 0; i < 50; ++i) {
      const Vec3d omega = (kPi - 1e-6) * random_unit_vector(rng);
      const lcec::Vector6<S> xi = twist(omega, random_vector(rng, 3.0)).cast<S>();
      const lcec::Isometry3<S> T = lcec::se3_exp(xi);
      LCEC_CHECK_NEAR(lcec::se3_log(T), xi, tolerance<S>(1e-5, 1e-11));
      LCEC_CHECK_NEAR(lcec::se3_exp(lcec::se3_log(T)).matrix(), T.matrix(), tolerance<S>(5e-6, 1e-13));
    }
  }
  SUBCASE("rotation angle exactly pi: the transform comes back") {
    for (int i = 0; i < 50; ++i) {
      const Vec3d omega = kPi * random_unit_vector(rng);
      const lcec::Vector6<S> xi = twist(omega, random_vector(rng, 3.0)).cast<S>();
      const lcec::Isometry3<S> T = lcec::se3_exp(xi);
      const lcec::Vector6<S> back = lcec::se3_log(T);
      CHECK(back.template head<3>().norm() <= S(kPi) * (S(1) + tolerance<S>(5e-7, 1e-14)));
      LCEC_CHECK_NEAR(lcec::se3_exp(back).matrix(), T.matrix(), tolerance<S>(3e-6, 1e-13));
    }
  }
}

TEST_CASE_TEMPLATE("perturb_left multiplies on the left and -delta undoes it", S, float, double) {
  lcec::Random rng(909);
  for (int i = 0; i < 20; ++i) {
    const lcec::Isometry3<S> T = random_pose(rng).cast<S>();
    const Vec3d omega = random_rotation_vector(rng, 0.0, 0.5);
    const lcec::Vector6<S> delta = twist(omega, random_vector(rng, 0.5)).cast<S>();
    const Vec3<S> p = random_vector(rng, 10.0).cast<S>();
    LCEC_CHECK_NEAR(Vec3<S>(lcec::perturb_left(T, delta) * p), Vec3<S>(lcec::se3_exp(delta) * (T * p)), tolerance<S>(1e-5, 1e-13));
    LCEC_CHECK_NEAR(lcec::perturb_left(lcec::perturb_left(T, delta), lcec::Vector6<S>(-delta)).matrix(), T.matrix(), tolerance<S>(5e-6, 1e-13));
  }
}

TEST_CASE_TEMPLATE("point_jacobian against central differences through perturb_left", S, float, double) {
  lcec::Random rng(1010);
  for (const lcec::Isometry3d& pose : test_poses(rng)) {
    const lcec::Isometry3<S> T_b_a = pose.cast<S>();
    const lcec::Isometry3d T_ref = T_b_a.template cast<double>();
    for (int i = 0; i < 5; ++i) {
      const Vec3<S> p_a = random_vector(rng, 10.0).cast<S>();
      const Vec3d p_ref = p_a.template cast<double>();
      const Eigen::Matrix<double, 3, 6> J_numeric =
          numeric_jacobian<3, 6>([&](const lcec::Vector6d& d) -> Vec3d { return lcec::perturb_left(T_ref, d) * p_ref; });
      const Eigen::Matrix<S, 3, 6> J_p_xi = lcec::point_jacobian(Vec3<S>(T_b_a * p_a));
      LCEC_CHECK_NEAR(J_p_xi, J_numeric, tolerance<S>(1e-5, 1e-7));
    }
  }
}

TEST_CASE_TEMPLATE("pinhole_projection_jacobian against central differences through perturb_left", S, float, double) {
  lcec::Random rng(1111);
  const double fx = 721.5377, fy = 719.25;
  const double cx = 609.5, cy = 172.8;
  const auto project = [&](const Vec3d& p) -> Eigen::Vector2d { return {fx * p.x() / p.z() + cx, fy * p.y() / p.z() + cy}; };
  for (const lcec::Isometry3d& pose : test_poses(rng)) {
    const lcec::Isometry3<S> T_camera_lidar = pose.cast<S>();
    const lcec::Isometry3d T_ref = T_camera_lidar.template cast<double>();
    for (int i = 0; i < 5; ++i) {
      const Vec3<S> p_lidar = (T_ref.inverse() * random_point_in_front(rng)).cast<S>();
      const Vec3d p_ref = p_lidar.template cast<double>();
      const Eigen::Matrix<double, 2, 6> J_numeric =
          numeric_jacobian<2, 6>([&](const lcec::Vector6d& d) -> Eigen::Vector2d { return project(lcec::perturb_left(T_ref, d) * p_ref); });
      const Eigen::Matrix<S, 2, 6> J_uv_xi = lcec::pinhole_projection_jacobian(S(fx), S(fy), Vec3<S>(T_camera_lidar * p_lidar));
      const double scale = J_numeric.cwiseAbs().maxCoeff();
      CAPTURE(scale);
      LCEC_CHECK_NEAR(J_uv_xi, J_numeric, tolerance<S>(2e-5, 1e-8) * scale);
    }
  }
}

TEST_CASE_TEMPLATE("project_with_jacobian with lens distortion against central differences", S, float, double) {
  lcec::Random rng(1212);
  const lcec::PinholeCamera<S> camera = distorted_camera<S>();
  const lcec::PinholeCamera<double> camera_ref = distorted_camera<double>();
  for (const lcec::Isometry3d& pose : test_poses(rng)) {
    const lcec::Isometry3<S> T_camera_lidar = pose.cast<S>();
    const lcec::Isometry3d T_ref = T_camera_lidar.template cast<double>();
    for (int i = 0; i < 5; ++i) {
      const Vec3<S> p_lidar = (T_ref.inverse() * random_point_in_front(rng)).cast<S>();
      const Vec3d p_ref = p_lidar.template cast<double>();
      const Vec3<S> p_camera = T_camera_lidar * p_lidar;
      Eigen::Matrix<S, 2, 1> uv;
      Eigen::Matrix<S, 2, 6> J_uv_xi;
      REQUIRE(lcec::project_with_jacobian(camera, p_camera, uv, J_uv_xi));
      Eigen::Matrix<S, 2, 1> uv_plain;
      REQUIRE(camera.project(p_camera, uv_plain));
      CHECK(uv == uv_plain);
      const Eigen::Matrix<double, 2, 6> J_numeric = numeric_jacobian<2, 6>([&](const lcec::Vector6d& d) -> Eigen::Vector2d {
        Eigen::Vector2d uv_d(0, 0);
        REQUIRE(camera_ref.project(Vec3d(lcec::perturb_left(T_ref, d) * p_ref), uv_d));
        return uv_d;
      });
      const double scale = J_numeric.cwiseAbs().maxCoeff();
      CAPTURE(scale);
      LCEC_CHECK_NEAR(J_uv_xi, J_numeric, tolerance<S>(2e-5, 1e-8) * scale);
    }
  }
}

TEST_CASE_TEMPLATE("project_with_jacobian without distortion equals pinhole_projection_jacobian", S, float, double) {
  lcec::Random rng(1313);
  const lcec::PinholeCamera<S> camera(S(721.5377), S(719.25), S(609.5), S(172.8), 1242, 375);
  for (int i = 0; i < 20; ++i) {
    const Vec3<S> p_camera = random_point_in_front(rng).cast<S>();
    Eigen::Matrix<S, 2, 1> uv;
    Eigen::Matrix<S, 2, 6> J_uv_xi;
    REQUIRE(lcec::project_with_jacobian(camera, p_camera, uv, J_uv_xi));
    const Eigen::Matrix<S, 2, 6> J_pinhole = lcec::pinhole_projection_jacobian(camera.fx(), camera.fy(), p_camera);
    LCEC_CHECK_NEAR(J_uv_xi, J_pinhole, tolerance<S>(2e-6, 1e-13) * J_pinhole.cwiseAbs().maxCoeff());
  }
}

TEST_CASE_TEMPLATE("project_with_jacobian leaves its outputs untouched for a point it does not image", S, float, double) {
  const lcec::PinholeCamera<S> camera = distorted_camera<S>();
  Eigen::Matrix<S, 2, 1> uv(-7, -7);
  Eigen::Matrix<S, 2, 6> J_uv_xi = Eigen::Matrix<S, 2, 6>::Constant(S(3));
  CHECK_FALSE(lcec::project_with_jacobian(camera, Vec3<S>(1, 2, -5), uv, J_uv_xi));  // behind
  CHECK_FALSE(lcec::project_with_jacobian(camera, Vec3<S>(1, 2, 0), uv, J_uv_xi));   // at the centre plane
  CHECK_FALSE(lcec::project_with_jacobian(camera, Vec3<S>(50, 0, 1), uv, J_uv_xi));  // past the lens model
  CHECK(uv == Eigen::Matrix<S, 2, 1>(-7, -7));
  CHECK(J_uv_xi == Eigen::Matrix<S, 2, 6>::Constant(S(3)));
}

TEST_CASE_TEMPLATE("isometry_from_rt rejects non-rotations and NaN, and cleans rounding", S, float, double) {
  const std::string what = "calib_velo_to_cam.txt: R";
  const Vec3<S> t(S(0.27), S(-0.08), S(-0.06));
  SUBCASE("a scaled matrix") {
    const Mat3<S> R = S(2) * Mat3<S>::Identity();
    const std::string message = invalid_argument_message([&] { lcec::isometry_from_rt<S>(R, t, what); });
    CHECK(message.find(what) != std::string::npos);
    CHECK(message.find("not a rotation") != std::string::npos);
  }
  SUBCASE("a reflection") {
    const Mat3<S> R = Vec3<S>(1, 1, -1).asDiagonal();
    CHECK(invalid_argument_message([&] { lcec::isometry_from_rt<S>(R, t, what); }).find(what) != std::string::npos);
  }
  SUBCASE("NaN in R or t") {
    Mat3<S> R = Mat3<S>::Identity();
    R(1, 2) = std::numeric_limits<S>::quiet_NaN();
    const std::string message = invalid_argument_message([&] { lcec::isometry_from_rt<S>(R, t, what); });
    CHECK(message.find(what) != std::string::npos);
    CHECK(message.find("non-finite") != std::string::npos);
    const Vec3<S> t_nan(0, std::numeric_limits<S>::quiet_NaN(), 0);
    CHECK(invalid_argument_message([&] { lcec::isometry_from_rt<S>(Mat3<S>::Identity(), t_nan, what); }).find(what) != std::string::npos);
  }
  SUBCASE("a slightly non-orthogonal R is projected onto SO(3)") {
    lcec::Random rng(1414);
    const Mat3d R_true = lcec::so3_exp(random_rotation_vector(rng, 0.5, 3.0));
    Mat3d noise;
    for (int k = 0; k < 9; ++k) noise(k) = rng.uniform(-1e-4, 1e-4);
    const Mat3<S> R_noisy = (R_true + noise).cast<S>();
    REQUIRE((R_noisy.transpose() * R_noisy - Mat3<S>::Identity()).cwiseAbs().maxCoeff() > S(1e-5));
    const lcec::Isometry3<S> T = lcec::isometry_from_rt<S>(R_noisy, t, what);
    const Mat3<S> R = T.linear();
    LCEC_CHECK_NEAR(Mat3<S>(R.transpose() * R), Mat3<S>::Identity(), tolerance<S>(5e-6, 1e-13));
    CHECK(std::abs(R.determinant() - S(1)) <= tolerance<S>(3e-6, 1e-13));
    LCEC_CHECK_NEAR(R, R_true, 5e-4);
    CHECK(T.translation() == t);
  }
  SUBCASE("isometry_from_matrix: 4x4 and 3x4, bad last row, bad size") {
    Eigen::Matrix<S, 4, 4> M = Eigen::Matrix<S, 4, 4>::Identity();
    M.template block<3, 3>(0, 0) = (Mat3<S>() << 0, -1, 0, 0, 0, -1, 1, 0, 0).finished();
    M.template block<3, 1>(0, 3) = t;
    const lcec::Isometry3<S> T = lcec::isometry_from_matrix(M, what);
    LCEC_CHECK_NEAR(T.matrix(), M, tolerance<S>(3e-6, 1e-14));
    const Eigen::Matrix<S, 3, 4> M34 = M.template topRows<3>();
    LCEC_CHECK_NEAR(lcec::isometry_from_matrix(M34, what).matrix(), M, tolerance<S>(3e-6, 1e-14));
    M(3, 0) = S(1);
    CHECK(invalid_argument_message([&] { lcec::isometry_from_matrix(M, what); }).find("last row") != std::string::npos);
    const Eigen::Matrix<S, Eigen::Dynamic, Eigen::Dynamic> M33 = Mat3<S>::Identity();
    CHECK(invalid_argument_message([&] { lcec::isometry_from_matrix(M33, what); }).find(what) != std::string::npos);
  }
}

TEST_CASE_TEMPLATE("all_finite agrees with Eigen's allFinite, entry by entry", S, float, double) {
  const S bad[] = {std::numeric_limits<S>::quiet_NaN(), std::numeric_limits<S>::infinity(), -std::numeric_limits<S>::infinity()};
  Eigen::Matrix<S, 4, 4> M = Eigen::Matrix<S, 4, 4>::Constant(S(1));
  CHECK(lcec::all_finite(M));
  for (int k = 0; k < 16; ++k) {
    for (const S b : bad) {
      Eigen::Matrix<S, 4, 4> with_bad = M;
      with_bad(k) = b;
      CHECK_FALSE(lcec::all_finite(with_bad));
      CHECK(lcec::all_finite(with_bad) == with_bad.allFinite());
    }
  }
  // Dynamic sizes and arrays, empty included.
  Eigen::Matrix<S, Eigen::Dynamic, Eigen::Dynamic> D(3, 5);
  D.setConstant(S(-2));
  CHECK(lcec::all_finite(D));
  D(2, 4) = bad[0];
  CHECK_FALSE(lcec::all_finite(D));
  CHECK(lcec::all_finite(Eigen::Matrix<S, Eigen::Dynamic, 1>()));
  Eigen::Array<S, 2, 1> a(S(1), std::numeric_limits<S>::max());
  CHECK(lcec::all_finite(a));
}

TEST_CASE_TEMPLATE("orthogonality_error, determinant3 and is_rotation against Eigen's expressions", S, float, double) {
  lcec::Random rng(2718);
  for (int trial = 0; trial < 200; ++trial) {
    Mat3<S> A;
    for (int k = 0; k < 9; ++k) A(k) = S(rng.uniform(-2.0, 2.0));
    const S brute = (A.transpose() * A - Mat3<S>::Identity()).cwiseAbs().maxCoeff();
    CHECK(std::abs(lcec::orthogonality_error(A) - brute) <= tolerance<S>(1e-5, 1e-13) * (S(1) + brute));
    CHECK(std::abs(lcec::determinant3(A) - A.determinant()) <= tolerance<S>(1e-5, 1e-13) * (S(1) + std::abs(A.determinant())));
  }
  const Mat3<S> R = lcec::so3_exp(random_rotation_vector(rng, 0.5, 3.0)).cast<S>();
  CHECK(lcec::orthogonality_error(R) <= tolerance<S>(1e-6, 1e-15));
  CHECK(lcec::is_rotation(R, S(1e-4)));
  // A scaled rotation: R^T R = 1.21 I, so the error is 0.21.
  CHECK(std::abs(lcec::orthogonality_error(Mat3<S>(S(1.1) * R)) - S(0.21)) <= tolerance<S>(1e-5, 1e-13));
  CHECK_FALSE(lcec::is_rotation(Mat3<S>(S(1.1) * R), S(0.2)));
  CHECK(lcec::is_rotation(Mat3<S>(S(1.1) * R), S(0.22)));
  // A reflection is orthonormal but not proper.
  const Mat3<S> reflection = R * Vec3<S>(1, 1, -1).asDiagonal();
  CHECK(lcec::orthogonality_error(reflection) <= tolerance<S>(1e-6, 1e-15));
  CHECK_FALSE(lcec::is_rotation(reflection, S(1e-4)));
  // Non-finite: NaN error, never a rotation.
  Mat3<S> with_nan = R;
  with_nan(2, 1) = std::numeric_limits<S>::quiet_NaN();
  CHECK(std::isnan(lcec::orthogonality_error(with_nan)));
  CHECK_FALSE(lcec::is_rotation(with_nan, S(1)));
}
