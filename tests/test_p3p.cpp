#include "lcec/pose/p3p.hpp"

#include <doctest/doctest.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <array>
#include <cmath>
#include <complex>
#include <limits>
#include <vector>

#include "lcec/core/random.hpp"
#include "test_helpers.hpp"

using lcec::test::tolerance;

namespace {

using Vec3d = Eigen::Vector3d;
using Mat3d = Eigen::Matrix3d;
constexpr double kPi = EIGEN_PI;
constexpr double kDeg = kPi / 180.0;

template <class S>
using Vec3 = Eigen::Matrix<S, 3, 1>;

using lcec::test::random_rotation;

/// A random unit vector within `half_angle` of the camera axis +z.
Vec3d random_ray_in_cone(lcec::Random& rng, double half_angle) {
  // uniform on the spherical cap: cos(theta) uniform in [cos(half_angle), 1]
  const double cos_theta = 1.0 - rng.uniform() * (1.0 - std::cos(half_angle));
  const double sin_theta = std::sqrt(std::max(0.0, 1.0 - cos_theta * cos_theta));
  const double phi = 2.0 * kPi * rng.uniform();
  return Vec3d(sin_theta * std::cos(phi), sin_theta * std::sin(phi), cos_theta);
}

/// One P3P instance with its ground truth (double).
struct P3pConfig {
  lcec::Isometry3d T_camera_world;
  std::array<Vec3d, 3> points_world;
  std::array<Vec3d, 3> bearings;  // unit
  Vec3d depths;                   // |p_camera| along each bearing
};

/// The well-posed generator: a camera anywhere (uniform rotation, centre in a +-10 m cube);
/// three points in front of it, rays in a 60 deg half-angle cone, depths uniform in
/// [2, 60] m, every pair of rays at least 2 deg apart (redrawn otherwise).
P3pConfig random_config(lcec::Random& rng) {
  P3pConfig config;
  config.T_camera_world = lcec::Isometry3d::Identity();
  config.T_camera_world.linear() = random_rotation(rng);
  // Braces: a braced list is evaluated in order, a call's arguments are not.
  const Vec3d camera_centre{rng.uniform(-10.0, 10.0), rng.uniform(-10.0, 10.0), rng.uniform(-10.0, 10.0)};
  config.T_camera_world.translation() = -(config.T_camera_world.linear() * camera_centre);
  const double min_separation = 2.0 * kDeg;
  for (;;) {
    for (auto& y : config.bearings) y = random_ray_in_cone(rng, 60.0 * kDeg);
    bool separated = true;
    for (int i = 0; i < 3; ++i) {
      for (int j = i + 1; j < 3; ++j) {
        separated = separated && std::acos(std::clamp(config.bearings[i].dot(config.bearings[j]), -1.0, 1.0)) >= min_separation;
      }
    }
    if (separated) break;
  }
  const lcec::Isometry3d T_world_camera = config.T_camera_world.inverse();
  for (int i = 0; i < 3; ++i) {
    config.depths(i) = rng.uniform(2.0, 60.0);
    config.points_world[i] = T_world_camera * (config.depths(i) * config.bearings[i]);
  }
  return config;
}

/// The conditioning measure of a configuration at its true solution, in [0, 1]: the smaller
/// of (1) the reciprocal condition number of the Jacobian of the three distance constraints
/// F_ij = l_i^2 + l_j^2 - 2 b_ij l_i l_j - a_ij with respect to the depths, made
/// dimensionless (row k divided by a_k, column i multiplied by l_i); it is 0 exactly when the
/// true solution is a multiple root (the camera on the "danger cylinder"); and (2) the
/// shape of the world triangle, 2 area / longest edge^2 (0 when collinear).
double conditioning(const P3pConfig& config) {
  const auto& x = config.points_world;
  const auto& y = config.bearings;
  const Vec3d& l = config.depths;
  const int pairs[3][2] = {{0, 1}, {0, 2}, {1, 2}};
  Mat3d J = Mat3d::Zero();
  for (int k = 0; k < 3; ++k) {
    const int i = pairs[k][0], j = pairs[k][1];
    const double b = y[i].dot(y[j]);
    const double a = (x[i] - x[j]).squaredNorm();
    J(k, i) = 2.0 * (l(i) - b * l(j)) * l(i) / a;
    J(k, j) = 2.0 * (l(j) - b * l(i)) * l(j) / a;
  }
  // singular values from the eigenvalues of J^T J (closed form for 3x3): ample accuracy
  // for ratios down to 1e-6
  Eigen::SelfAdjointEigenSolver<Mat3d> eigen;
  eigen.computeDirect(J.transpose() * J, Eigen::EigenvaluesOnly);
  const double kappa = std::sqrt(std::max(0.0, eigen.eigenvalues()(0)) / eigen.eigenvalues()(2));
  const double longest = std::max({(x[0] - x[1]).squaredNorm(), (x[0] - x[2]).squaredNorm(), (x[1] - x[2]).squaredNorm()});
  const double shape = (x[1] - x[0]).cross(x[2] - x[0]).norm() / longest;
  return std::min(kappa, shape);
}

/// Rotation angle (rad) and relative translation error of an estimate against the truth;
/// the translation error is relative to max(|t|, mean depth), so that a camera near the
/// world origin (t ~ 0) is not judged on a vanishing scale.
struct PoseError {
  double rotation = 0, translation = 0;
};

PoseError pose_error(const lcec::Isometry3d& estimate, const P3pConfig& config) {
  const Mat3d dR = estimate.linear() * config.T_camera_world.linear().transpose();
  const double scale = std::max(config.T_camera_world.translation().norm(), config.depths.mean());
  return {lcec::rotation_angle<double>(dR), (estimate.translation() - config.T_camera_world.translation()).norm() / scale};
}

template <class S>
std::array<Vec3<S>, 3> cast3(const std::array<Vec3d, 3>& v) {
  return {v[0].cast<S>(), v[1].cast<S>(), v[2].cast<S>()};
}

/// True when a transform is finite and its linear part a rotation (within `tol`).
template <class S>
bool is_finite_rigid(const lcec::Isometry3<S>& T, double tol) {
  if (!T.matrix().allFinite()) return false;
  const Eigen::Matrix3d R = T.linear().template cast<double>();
  return (R.transpose() * R - Mat3d::Identity()).cwiseAbs().maxCoeff() <= tol && std::abs(R.determinant() - 1.0) <= tol;
}

// ---------------------------------------------------------------------------------------
// The oracle: Grunert's formulation reduced to a quartic in v = s3 / s1 (Fischler–Bolles),
// solved by the eigenvalues of its companion matrix.

/// Product of two polynomials, coefficients in ascending order.
std::vector<double> poly_mul(const std::vector<double>& p, const std::vector<double>& q) {
  std::vector<double> r(p.size() + q.size() - 1, 0.0);
  for (std::size_t i = 0; i < p.size(); ++i) {
    for (std::size_t j = 0; j < q.size(); ++j) r[i + j] += p[i] * q[j];
  }
  return r;
}

std::vector<double> poly_add(std::vector<double> p, const std::vector<double>& q, double scale = 1.0) {
  if (p.size() < q.size()) p.resize(q.size(), 0.0);
  for (std::size_t i = 0; i < q.size(); ++i) p[i] += scale * q[i];
  return p;
}

struct OracleResult {
  std::vector<Vec3d> depths;  // positive solutions (s1, s2, s3)
  bool ambiguous = false;     // a root too close to call (near-real, near-double, or a pole)
};

/// Grunert: with s2 = u s1, s3 = v s1 and a = |x2 - x3|, b = |x1 - x3|, c = |x1 - x2|,
///   s1^2 (u^2 + v^2 - 2 u v cos(alpha)) = a^2,  s1^2 (1 + v^2 - 2 v cos(beta)) = b^2,
///   s1^2 (1 + u^2 - 2 u cos(gamma)) = c^2.
/// Dividing by the second and subtracting gives u = N(v) / D(v) with
///   N = v^2 - 1 + k (1 + v^2 - 2 v cos(beta)), k = (c^2 - a^2) / b^2,  D = 2 (v cos(alpha) - cos(gamma)),
/// and substituting into u^2 - 2 u v cos(alpha) + v^2 - (a^2/b^2)(1 + v^2 - 2 v cos(beta)) = 0
/// times D^2 gives the quartic N^2 - 2 cos(alpha) v N D + (v^2 - (a^2/b^2)(...)) D^2 = 0.
OracleResult grunert_oracle(const std::array<Vec3d, 3>& x, const std::array<Vec3d, 3>& y) {
  const double a2 = (x[1] - x[2]).squaredNorm(), b2 = (x[0] - x[2]).squaredNorm(), c2 = (x[0] - x[1]).squaredNorm();
  const double cos_alpha = y[1].dot(y[2]), cos_beta = y[0].dot(y[2]), cos_gamma = y[0].dot(y[1]);
  const double k = (c2 - a2) / b2;
  const std::vector<double> N = {-1.0 + k, -2.0 * k * cos_beta, 1.0 + k};
  const std::vector<double> D = {-2.0 * cos_gamma, 2.0 * cos_alpha};
  const std::vector<double> E = {-a2 / b2, 2.0 * (a2 / b2) * cos_beta, 1.0 - a2 / b2};
  std::vector<double> quartic = poly_mul(N, N);
  quartic = poly_add(quartic, poly_mul(poly_mul({0.0, 1.0}, N), D), -2.0 * cos_alpha);
  quartic = poly_add(quartic, poly_mul(E, poly_mul(D, D)));
  OracleResult result;
  const double lead = quartic[4];
  const double size = std::max({std::abs(quartic[0]), std::abs(quartic[1]), std::abs(quartic[2]), std::abs(quartic[3]), std::abs(lead)});
  if (std::abs(lead) < 1e-9 * size) {
    result.ambiguous = true;  // a root at infinity
    return result;
  }
  Eigen::Matrix4d companion = Eigen::Matrix4d::Zero();
  for (int i = 0; i < 3; ++i) companion(i + 1, i) = 1.0;
  for (int i = 0; i < 4; ++i) companion(i, 3) = -quartic[static_cast<std::size_t>(i)] / lead;
  const Eigen::EigenSolver<Eigen::Matrix4d> solver(companion, false);
  const Eigen::Vector4cd roots = solver.eigenvalues();
  for (int i = 0; i < 4; ++i) {
    const std::complex<double> v = roots(i);
    const double magnitude = 1.0 + std::abs(v);
    if (std::abs(v.imag()) > 1e-4 * magnitude) continue;  // clearly complex
    if (std::abs(v.imag()) > 1e-9 * magnitude) {
      result.ambiguous = true;  // a near-double real pair split into the complex plane by rounding
      continue;
    }
    for (int j = 0; j < 4; ++j) {
      if (j != i && std::abs(roots(j) - v) < 1e-5 * magnitude) result.ambiguous = true;  // near-double
    }
    const double vr = v.real();
    const double denominator = 2.0 * (vr * cos_alpha - cos_gamma);
    if (std::abs(denominator) < 1e-6) {
      result.ambiguous = true;  // u = N / D at a pole
      continue;
    }
    const double u = (vr * vr - 1.0 + k * (1.0 + vr * vr - 2.0 * vr * cos_beta)) / denominator;
    const double q = 1.0 + vr * vr - 2.0 * vr * cos_beta;
    if (!(q > 0.0)) continue;
    const double s1 = std::sqrt(b2 / q);
    if (!(u > 0.0) || !(vr > 0.0)) {
      if (std::abs(u) < 1e-6 || std::abs(vr) < 1e-6) result.ambiguous = true;  // a depth at 0
      continue;
    }
    result.depths.emplace_back(s1, u * s1, vr * s1);
  }
  return result;
}

/// Depths along the unit bearings of the three points under T.
Vec3d depths_under(const lcec::Isometry3d& T, const P3pConfig& config) {
  Vec3d d;
  for (int i = 0; i < 3; ++i) d(i) = config.bearings[i].dot(T * config.points_world[i]);
  return d;
}

}  // namespace

TEST_CASE("real_roots_cubic: three, one, repeated and lower-degree roots") {
  double roots[3];
  auto sorted = [&](int n) {
    std::vector<double> r(roots, roots + n);
    std::sort(r.begin(), r.end());
    return r;
  };
  // (x - 1)(x - 2)(x - 3) = x^3 - 6x^2 + 11x - 6, scaled
  REQUIRE(lcec::detail::real_roots_cubic(2.0, -12.0, 22.0, -12.0, roots) == 3);
  auto r = sorted(3);
  CHECK(r[0] == doctest::Approx(1.0).epsilon(1e-14));
  CHECK(r[1] == doctest::Approx(2.0).epsilon(1e-14));
  CHECK(r[2] == doctest::Approx(3.0).epsilon(1e-14));
  // (x - 2)(x^2 + 1): one real root
  REQUIRE(lcec::detail::real_roots_cubic(1.0, -2.0, 1.0, -2.0, roots) == 1);
  CHECK(roots[0] == doctest::Approx(2.0).epsilon(1e-14));
  // (x + 1)^3: a triple root
  REQUIRE(lcec::detail::real_roots_cubic(1.0, 3.0, 3.0, 1.0, roots) >= 1);
  CHECK(roots[0] == doctest::Approx(-1.0).epsilon(1e-5));
  // widely spread roots 1e-3, 1, 1e3
  REQUIRE(lcec::detail::real_roots_cubic(1.0, -(1e-3 + 1.0 + 1e3), 1e-3 + 1e-3 * 1e3 + 1e3, -1.0, roots) == 3);
  r = sorted(3);
  CHECK(r[0] == doctest::Approx(1e-3).epsilon(1e-10));
  CHECK(r[1] == doctest::Approx(1.0).epsilon(1e-12));
  CHECK(r[2] == doctest::Approx(1e3).epsilon(1e-12));
  // leading zeros: a quadratic (x - 1)(x + 4), a linear, a constant
  REQUIRE(lcec::detail::real_roots_cubic(0.0, 1.0, 3.0, -4.0, roots) == 2);
  r = sorted(2);
  CHECK(r[0] == doctest::Approx(-4.0));
  CHECK(r[1] == doctest::Approx(1.0));
  REQUIRE(lcec::detail::real_roots_cubic(0.0, 0.0, 2.0, -1.0, roots) == 1);
  CHECK(roots[0] == doctest::Approx(0.5));
  CHECK(lcec::detail::real_roots_cubic(0.0, 0.0, 0.0, 1.0, roots) == 0);
  CHECK(lcec::detail::real_roots_cubic(0.0, 1.0, 0.0, 1.0, roots) == 0);  // x^2 + 1
}

TEST_CASE_TEMPLATE("solve_p3p: the truth is among the solutions on 10,000 random well-posed configurations", S, float, double) {
  lcec::Random rng(20180908);  // the same configurations for both scalars
  // The near-degenerate set: conditioning() < 1e-5 (the camera within ~1e-5 of the danger
  // cylinder, or a sliver triangle). Outside it:
  //  - double: the truth within 1e-6 rad and 1e-6 relative translation;
  //  - float: the inputs carry 6e-8 relative rounding, which moves the true pose of the
  //    rounded problem by up to ~eps / conditioning (measured: <= 10 eps / conditioning), so
  //    the truth within max(1e-5, 100 eps / conditioning).
  const double degenerate_below = 1e-5;
  const double eps = std::numeric_limits<S>::epsilon();
  const int total = 10000;
  int failures = 0, near_degenerate = 0, near_degenerate_failures = 0, solution_count = 0, invalid = 0;
  double worst_rotation = 0, worst_translation = 0, worst_ratio = 0;
  std::array<lcec::Isometry3<S>, 4> solutions;
  for (int trial = 0; trial < total; ++trial) {
    const P3pConfig config = random_config(rng);
    const double kappa = conditioning(config);
    const bool degenerate = kappa < degenerate_below;
    near_degenerate += degenerate ? 1 : 0;
    const double tol = std::is_same_v<S, double> ? 1e-6 : std::max(1e-5, 100.0 * eps / kappa);
    const int n = lcec::solve_p3p<S>(cast3<S>(config.points_world), cast3<S>(config.bearings), solutions);
    REQUIRE(n >= 0);
    REQUIRE(n <= 4);
    solution_count += n;
    double best_rotation = std::numeric_limits<double>::infinity(), best_translation = best_rotation;
    for (int k = 0; k < n; ++k) {
      if (!is_finite_rigid(solutions[static_cast<std::size_t>(k)], tolerance<S>(1e-5, 1e-12))) ++invalid;
      const PoseError e = pose_error(solutions[static_cast<std::size_t>(k)].template cast<double>(), config);
      if (std::max(e.rotation, e.translation) < std::max(best_rotation, best_translation)) {
        best_rotation = e.rotation;
        best_translation = e.translation;
      }
    }
    const bool found = best_rotation <= tol && best_translation <= tol;
    if (found) {
      worst_rotation = std::max(worst_rotation, best_rotation);
      worst_translation = std::max(worst_translation, best_translation);
      worst_ratio = std::max(worst_ratio, std::max(best_rotation, best_translation) * kappa / eps);
    } else if (degenerate) {
      ++near_degenerate_failures;
    } else {
      ++failures;
      if (failures <= 5) {
        MESSAGE("trial " << trial << ": " << n << " solutions, best rotation error " << best_rotation << " rad, translation "
                         << best_translation << ", conditioning " << kappa);
      }
    }
  }
  MESSAGE(std::string(std::is_same_v<S, float> ? "float" : "double")
          << ": " << failures << " failures in " << total << " configurations outside the near-degenerate set; " << near_degenerate
          << " near-degenerate (conditioning < " << degenerate_below << "), of which " << near_degenerate_failures
          << " missed the truth; worst error when found " << worst_rotation << " rad, " << worst_translation
          << " relative; worst error x conditioning / eps " << worst_ratio << "; " << solution_count << " solutions in all");
  CHECK(failures == 0);
  CHECK(invalid == 0);
  CHECK(near_degenerate < total / 1000);  // < 0.1 %
}

TEST_CASE("solve_p3p: a camera on or next to the danger cylinder still gets its pose (no gross misses)") {
  // World points on a circle of radius r in the plane z = 0; the camera centre at distance
  // r (1 + offset) from the circle's axis, 3..33 m above or below the plane, looking at the
  // triangle. On the cylinder (offset 0) the true pose is a double root: it is determined
  // only to ~sqrt(eps) relative, so only gross misses (error > 1e-2) are counted. A near-
  // tangent line/conic intersection whose discriminant rounds negative is what loses such
  // roots; with the mirrored-root fallback ~0.1 % remain (without it, ~20 % on the cylinder).
  lcec::Random rng(3);
  std::array<lcec::Isometry3d, 4> solutions;
  for (const double offset : {0.0, 1e-6, 1e-3}) {
    const int total = 2000;
    int gross = 0;
    for (int trial = 0; trial < total;) {
      const double r = 5.0 + 10.0 * rng.uniform();
      P3pConfig config;
      for (auto& x : config.points_world) {
        const double angle = 2.0 * kPi * rng.uniform();
        x = Vec3d(r * std::cos(angle), r * std::sin(angle), 0.0);
      }
      const double phi = 2.0 * kPi * rng.uniform();
      const double side = rng.uniform() < 0.5 ? -1.0 : 1.0;  // apart: the operands of * are unsequenced
      const double height = side * (3.0 + 30.0 * rng.uniform());
      const Vec3d centre(r * (1.0 + offset) * std::cos(phi), r * (1.0 + offset) * std::sin(phi), height);
      const Vec3d target = (config.points_world[0] + config.points_world[1] + config.points_world[2]) / 3.0;
      const Vec3d z = (target - centre).normalized();
      const Vec3d x = z.unitOrthogonal();
      Mat3d R;
      R.row(0) = x.transpose();
      R.row(1) = z.cross(x).transpose();
      R.row(2) = z.transpose();
      config.T_camera_world = lcec::Isometry3d::Identity();
      config.T_camera_world.linear() = R;
      config.T_camera_world.translation() = -(R * centre);
      bool visible = true;
      for (int i = 0; i < 3; ++i) {
        const Vec3d p = config.T_camera_world * config.points_world[i];
        visible = visible && p.z() > 0.1;
        config.bearings[i] = p.normalized();
        config.depths(i) = p.norm();
      }
      if (!visible) continue;
      ++trial;
      const int n = lcec::solve_p3p<double>(config.points_world, config.bearings, solutions);
      double best = std::numeric_limits<double>::infinity();
      for (int k = 0; k < n; ++k) {
        const PoseError e = pose_error(solutions[static_cast<std::size_t>(k)], config);
        best = std::min(best, std::max(e.rotation, e.translation));
      }
      if (!(best <= 1e-2)) ++gross;
    }
    MESSAGE("danger cylinder, offset " << offset << ": " << gross << " gross misses in " << total);
    CHECK(gross <= total / 100);
  }
}

TEST_CASE_TEMPLATE("solve_p3p: every solution it returns sees the three points along their rays", S, float, double) {
  lcec::Random rng(7);
  const double angle_tol = tolerance<S>(1e-3, 1e-8);
  std::array<lcec::Isometry3<S>, 4> solutions;
  int checked = 0;
  for (int trial = 0; trial < 1000; ++trial) {
    const P3pConfig config = random_config(rng);
    if (conditioning(config) < tolerance<S>(1e-2, 1e-4)) continue;
    const int n = lcec::solve_p3p<S>(cast3<S>(config.points_world), cast3<S>(config.bearings), solutions);
    for (int k = 0; k < n; ++k) {
      const lcec::Isometry3d T = solutions[static_cast<std::size_t>(k)].template cast<double>();
      for (int i = 0; i < 3; ++i) {
        const Vec3d p = T * config.points_world[i];
        CHECK(p.dot(config.bearings[i]) > 0.0);  // in front, along the ray
        const double angle = std::atan2(p.cross(config.bearings[i]).norm(), p.dot(config.bearings[i]));
        CHECK(angle <= angle_tol);
      }
      ++checked;
    }
  }
  CHECK(checked > 1000);
}

TEST_CASE("solve_p3p: the same solution set as the Grunert quartic solved by a companion matrix") {
  lcec::Random rng(1841);  // Grunert's year
  const int total = 400;
  int compared = 0, ambiguous = 0, mismatches = 0;
  int count_histogram[5] = {0, 0, 0, 0, 0};
  std::array<lcec::Isometry3d, 4> solutions;
  for (int trial = 0; trial < total; ++trial) {
    const P3pConfig config = random_config(rng);
    const OracleResult oracle = grunert_oracle(config.points_world, config.bearings);
    if (oracle.ambiguous || conditioning(config) < 1e-4) {
      ++ambiguous;
      continue;
    }
    const int n = lcec::solve_p3p<double>(config.points_world, config.bearings, solutions);
    ++compared;
    ++count_histogram[n];
    std::vector<Vec3d> ours;
    for (int k = 0; k < n; ++k) ours.push_back(depths_under(solutions[static_cast<std::size_t>(k)], config));
    // same count, and a one-to-one match within 1e-6 relative (the companion matrix roots
    // are good to ~1e-10 here; ours to rounding)
    bool same = ours.size() == oracle.depths.size();
    for (const Vec3d& d : oracle.depths) {
      bool matched = false;
      for (const Vec3d& e : ours) matched = matched || (d - e).norm() <= 1e-6 * d.norm();
      same = same && matched;
    }
    for (const Vec3d& e : ours) {
      bool matched = false;
      for (const Vec3d& d : oracle.depths) matched = matched || (d - e).norm() <= 1e-6 * d.norm();
      same = same && matched;
    }
    if (!same) {
      ++mismatches;
      MESSAGE("trial " << trial << ": " << ours.size() << " solutions, oracle " << oracle.depths.size());
    }
  }
  MESSAGE("Grunert oracle: " << compared << " compared, " << ambiguous << " left out as ambiguous for the oracle, " << mismatches
                             << " mismatches; solution counts 0..4: " << count_histogram[0] << " " << count_histogram[1] << " "
                             << count_histogram[2] << " " << count_histogram[3] << " " << count_histogram[4]);
  CHECK(mismatches == 0);
  CHECK(compared >= total - total / 50);  // the oracle's ambiguous set stays small
  CHECK(count_histogram[4] > 0);          // the comparison did see four-solution cases
}

TEST_CASE_TEMPLATE("solve_p3p: degenerate inputs give 0 solutions and write no NaN", S, float, double) {
  using V = Vec3<S>;
  const std::array<V, 3> good_points = {V(0, 0, 10), V(1, 0, 10), V(0, 1, 12)};
  std::array<V, 3> good_bearings;
  for (int i = 0; i < 3; ++i) good_bearings[static_cast<std::size_t>(i)] = good_points[static_cast<std::size_t>(i)].normalized();
  std::array<lcec::Isometry3<S>, 4> solutions;
  // sanity: the good configuration has the identity among its solutions
  {
    const int n = lcec::solve_p3p<S>(good_points, good_bearings, solutions);
    REQUIRE(n >= 1);
    double best = 1e9;
    for (int k = 0; k < n; ++k) {
      best = std::min(best, static_cast<double>((solutions[static_cast<std::size_t>(k)].matrix() - Eigen::Matrix<S, 4, 4>::Identity()).norm()));
    }
    CHECK(best < tolerance<S>(1e-3, 1e-9));
  }
  const S nan = std::numeric_limits<S>::quiet_NaN();
  const S inf = std::numeric_limits<S>::infinity();
  auto expect_none = [&](const std::array<V, 3>& points, const std::array<V, 3>& bearings, const char* what) {
    for (auto& T : solutions) T.matrix().setConstant(S(7));  // sentinel: must stay untouched
    const int n = lcec::solve_p3p<S>(points, bearings, solutions);
    CHECK_MESSAGE(n == 0, what);
    for (const auto& T : solutions) CHECK_MESSAGE((T.matrix().array() == S(7)).all(), what);
  };
  expect_none({V(0, 0, 10), V(1, 0, 10), V(2, 0, 10)}, good_bearings, "collinear world points");
  expect_none({V(0, 0, 10), V(1, 1, 11), V(3, 3, 13)}, good_bearings, "collinear world points (diagonal)");
  expect_none({V(0, 0, 10), V(0, 0, 10), V(0, 1, 12)}, good_bearings, "two identical points");
  expect_none({V(0, 0, 10), V(0, 0, 10), V(0, 0, 10)}, good_bearings, "three identical points");
  expect_none(good_points, {V(0, 0, 0), good_bearings[1], good_bearings[2]}, "a zero bearing");
  expect_none(good_points, {good_bearings[0], good_bearings[0], good_bearings[2]}, "two identical bearings");
  expect_none(good_points, {good_bearings[0], -good_bearings[0], good_bearings[2]}, "two opposite bearings");
  expect_none({V(nan, 0, 10), good_points[1], good_points[2]}, good_bearings, "a NaN world point");
  expect_none({V(inf, 0, 10), good_points[1], good_points[2]}, good_bearings, "an infinite world point");
  expect_none(good_points, {good_bearings[0], V(nan, 0, 1), good_bearings[2]}, "a NaN bearing");
}

TEST_CASE_TEMPLATE("solve_p3p: near-degenerate and extreme inputs never give a NaN or a non-rotation", S, float, double) {
  lcec::Random rng(99);
  std::array<lcec::Isometry3<S>, 4> solutions;
  int returned = 0;
  const auto unit = [&rng] { return rng.uniform(-1.0, 1.0); };
  for (int trial = 0; trial < 2000; ++trial) {
    P3pConfig config = random_config(rng);
    const double tiny = std::pow(10.0, -1.0 - 11.0 * (0.5 + 0.5 * unit()));  // 1e-1 .. 1e-12
    switch (rng.below(5)) {
      case 0:  // world points nearly collinear
        config.points_world[2] = config.points_world[0] + 0.7 * (config.points_world[1] - config.points_world[0]) +
                                 tiny * Vec3d{unit(), unit(), unit()};
        break;
      case 1:  // two rays nearly coincident
        config.bearings[1] = (config.bearings[0] + tiny * Vec3d{unit(), unit(), unit()}).normalized();
        break;
      case 2:  // inconsistent: a random ray
        config.bearings[2] = Vec3d{unit(), unit(), unit()}.normalized();
        break;
      case 3:  // huge and tiny scales
        for (auto& x : config.points_world) x *= (unit() > 0 ? 1e6 : 1e-6);
        break;
      default:  // non-unit bearings
        for (auto& y : config.bearings) y *= std::pow(10.0, 3.0 * unit());
        break;
    }
    const int n = lcec::solve_p3p<S>(cast3<S>(config.points_world), cast3<S>(config.bearings), solutions);
    REQUIRE(n >= 0);
    REQUIRE(n <= 4);
    for (int k = 0; k < n; ++k) CHECK(is_finite_rigid(solutions[static_cast<std::size_t>(k)], tolerance<S>(1e-4, 1e-10)));
    returned += n;
  }
  CHECK(returned > 0);
}

TEST_CASE("solve_p3p: the same pose for float and double on a well-conditioned configuration") {
  // a camera at the origin looking down +z at a large triangle: one clean solution family
  const std::array<Vec3d, 3> points = {Vec3d(-3, -2, 10), Vec3d(4, -1, 12), Vec3d(0.5, 3, 9)};
  std::array<Vec3d, 3> bearings;
  for (int i = 0; i < 3; ++i) bearings[static_cast<std::size_t>(i)] = points[static_cast<std::size_t>(i)].normalized();
  std::array<lcec::Isometry3d, 4> solutions_d;
  std::array<lcec::Isometry3f, 4> solutions_f;
  const int nd = lcec::solve_p3p<double>(points, bearings, solutions_d);
  const int nf = lcec::solve_p3p<float>(cast3<float>(points), cast3<float>(bearings), solutions_f);
  REQUIRE(nd >= 1);
  CHECK(nf == nd);
  for (int k = 0; k < std::min(nd, nf); ++k) {
    double best = 1e9;
    for (int j = 0; j < nf; ++j) {
      best = std::min(best, (solutions_f[static_cast<std::size_t>(j)].matrix().cast<double>() - solutions_d[static_cast<std::size_t>(k)].matrix()).norm());
    }
    CHECK(best < 1e-3);
  }
}
