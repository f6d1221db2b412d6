#include "lcec/pose/pnp.hpp"

#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "lcec/core/metrics.hpp"
#include "lcec/core/random.hpp"
#include "test_helpers.hpp"

using lcec::test::contains;
using lcec::test::tolerance;

namespace {

using Vec2d = Eigen::Vector2d;
using Vec3d = Eigen::Vector3d;
using Mat3d = Eigen::Matrix3d;
constexpr double kPi = EIGEN_PI;

template <class S>
using Vec2 = Eigen::Matrix<S, 2, 1>;
template <class S>
using Vec3 = Eigen::Matrix<S, 3, 1>;

using lcec::test::random_rotation;

/// A camera anywhere: uniform rotation, centre in a +-10 m cube (plus `offset`).
lcec::Isometry3d random_camera(lcec::Random& rng, const Vec3d& offset = Vec3d::Zero()) {
  lcec::Isometry3d T = lcec::Isometry3d::Identity();
  T.linear() = random_rotation(rng);
  // Braces: a braced list is evaluated in order, a call's arguments are not.
  const Vec3d c = offset + Vec3d{rng.uniform(-10.0, 10.0), rng.uniform(-10.0, 10.0), rng.uniform(-10.0, 10.0)};
  T.translation() = -(T.linear() * c);
  return T;
}

/// Intrinsics of the noise test: f = 700 px on a 1280 x 720 image, principal point at the
/// centre, so normalised image coordinates lie in +-640/700 x +-360/700.
constexpr double kFocal = 700.0;
constexpr double kHalfWidth = 640.0 / kFocal, kHalfHeight = 360.0 / kFocal;

/// A correspondence set with its truth; points visible in the 1280 x 720 image.
struct PnpData {
  lcec::Isometry3d T_camera_world;
  std::vector<Vec3d> points_world;
  std::vector<Vec2d> normalized;  // noise-free unless noise was asked for
};

enum class Layout { general, plane, board };

/// n points in front of a random camera, rays uniform over the image, depths uniform in
/// [min_depth, max_depth]. Layout::plane: on a random plane in front of the camera (depth
/// range along the optical axis as given); Layout::board: a world plane z = 0 (a target).
/// `pixel_noise`: Gaussian noise, standard deviation in pixels of f = 700, per coordinate.
PnpData make_data(lcec::Random& rng, int n, Layout layout, double min_depth = 2.0, double max_depth = 40.0, double pixel_noise = 0.0,
                  const Vec3d& world_offset = Vec3d::Zero()) {
  const double noise = pixel_noise / kFocal;
  PnpData data;
  data.T_camera_world = random_camera(rng, world_offset);
  // a plane n . p = d in the camera frame, tilted up to ~35 deg from fronto-parallel
  Vec3d plane_normal{rng.uniform(-0.7, 0.7), rng.uniform(-0.7, 0.7), 1.0};
  plane_normal.normalize();
  const double plane_distance = 0.5 * (min_depth + max_depth) * plane_normal.z();
  if (layout == Layout::board) {
    // the world plane z = 0 seen from a camera on the +z side, centre at height 5..15 m
    const double tilt_x = rng.uniform(-0.5, 0.5);  // apart: the operands of * are unsequenced
    const double tilt_y = rng.uniform(-0.5, 0.5);
    const Mat3d R_world_camera = Eigen::AngleAxisd(tilt_x, Vec3d::UnitX()).toRotationMatrix() *
                                 Eigen::AngleAxisd(kPi + tilt_y, Vec3d::UnitY()).toRotationMatrix();
    const Vec3d centre = world_offset + Vec3d{rng.uniform(-3, 3), rng.uniform(-3, 3), rng.uniform(5, 15)};
    data.T_camera_world = lcec::Isometry3d::Identity();
    data.T_camera_world.linear() = R_world_camera.transpose();
    data.T_camera_world.translation() = -(R_world_camera.transpose() * centre);
  }
  const lcec::Isometry3d T_world_camera = data.T_camera_world.inverse();
  while (static_cast<int>(data.points_world.size()) < n) {
    const Vec3d ray{rng.uniform(-kHalfWidth, kHalfWidth), rng.uniform(-kHalfHeight, kHalfHeight), 1.0};
    Vec3d p_camera;
    if (layout == Layout::general) {
      p_camera = rng.uniform(min_depth, max_depth) * ray;
    } else if (layout == Layout::plane) {
      p_camera = (plane_distance / plane_normal.dot(ray)) * ray;
    } else {
      // intersect the ray with the world plane z = 0
      const Vec3d origin = T_world_camera.translation();
      const Vec3d direction = T_world_camera.linear() * ray;
      if (!(direction.z() < -1e-3)) continue;
      const double s = -(origin.z() - world_offset.z()) / direction.z();
      if (s <= 0.0 || s > 80.0) continue;
      p_camera = s * ray;
    }
    if (!(p_camera.z() > 0.5)) continue;
    data.points_world.push_back(T_world_camera * p_camera);
    data.normalized.push_back(Vec2d{p_camera.x() / p_camera.z() + noise * rng.normal(), p_camera.y() / p_camera.z() + noise * rng.normal()});
  }
  return data;
}

template <class S>
std::vector<Vec3<S>> cast_points(const std::vector<Vec3d>& v) {
  std::vector<Vec3<S>> out;
  for (const auto& p : v) out.push_back(p.cast<S>());
  return out;
}

template <class S>
std::vector<Vec2<S>> cast_points(const std::vector<Vec2d>& v) {
  std::vector<Vec2<S>> out;
  for (const auto& p : v) out.push_back(p.cast<S>());
  return out;
}

/// Geodesic rotation error (rad) and camera-centre error (m) of an estimate.
struct PoseError {
  double rotation = 0, centre = 0;
};

PoseError pose_error(const lcec::Isometry3d& estimate, const lcec::Isometry3d& truth) {
  const auto e = lcec::calibration_error<double>(estimate, truth);
  return {e.geodesic_deg * kPi / 180.0, e.translation_m};
}

/// The weighted least-squares reprojection estimate reached by Gauss–Newton from the truth:
/// the optimum solve_pnp should find when it finds the global minimum.
lcec::Isometry3d reprojection_optimum_from(lcec::Isometry3d T, const PnpData& data) {
  for (int iteration = 0; iteration < 50; ++iteration) {
    Eigen::Matrix<double, 6, 6> H = Eigen::Matrix<double, 6, 6>::Zero();
    lcec::Vector6d g = lcec::Vector6d::Zero();
    for (std::size_t i = 0; i < data.points_world.size(); ++i) {
      const Vec3d p = T * data.points_world[i];
      const Vec2d r = Vec2d(p.x() / p.z(), p.y() / p.z()) - data.normalized[i];
      const Eigen::Matrix<double, 2, 6> J = lcec::pinhole_projection_jacobian<double>(1.0, 1.0, p);
      H += J.transpose() * J;
      g += J.transpose() * r;
    }
    const lcec::Vector6d delta = -H.ldlt().solve(g);
    T = lcec::perturb_left<double>(T, delta);
    if (delta.norm() < 1e-14) break;
  }
  return T;
}

}  // namespace

TEST_CASE_TEMPLATE("solve_pnp: exact pose from noise-free points, n = 4 .. 1000", S, float, double) {
  lcec::Random rng(2020);
  const double rotation_tol = tolerance<S>(2e-5, 1e-8);  // rad
  const double centre_tol = tolerance<S>(2e-4, 1e-8);    // m, at 2..40 m depths
  for (const int n : {4, 5, 6, 10, 100, 1000}) {
    const int trials = n >= 1000 ? 5 : 40;
    double worst_rotation = 0, worst_centre = 0;
    for (int trial = 0; trial < trials; ++trial) {
      const PnpData data = make_data(rng, n, Layout::general);
      const auto solution = lcec::solve_pnp<S>(cast_points<S>(data.points_world), cast_points<S>(data.normalized));
      REQUIRE_MESSAGE(solution.ok, solution.reason);
      CHECK(solution.reason.empty());
      const PoseError e = pose_error(solution.T_camera_world.template cast<double>(), data.T_camera_world);
      worst_rotation = std::max(worst_rotation, e.rotation);
      worst_centre = std::max(worst_centre, e.centre);
    }
    MESSAGE("n = " << n << ": worst rotation error " << worst_rotation << " rad, camera centre " << worst_centre << " m");
    CHECK(worst_rotation <= rotation_tol);
    CHECK(worst_centre <= centre_tol);
  }
}

TEST_CASE_TEMPLATE("solve_pnp: planar points (a tilted plane, a z = 0 target) give the correct pose", S, float, double) {
  lcec::Random rng(4242);
  const double rotation_tol = tolerance<S>(5e-5, 1e-8);
  const double centre_tol = tolerance<S>(5e-4, 1e-8);
  for (const Layout layout : {Layout::plane, Layout::board}) {
    for (const int n : {4, 5, 6, 20, 100}) {
      double worst_rotation = 0, worst_centre = 0;
      for (int trial = 0; trial < 30; ++trial) {
        const PnpData data = make_data(rng, n, layout);
        const auto solution = lcec::solve_pnp<S>(cast_points<S>(data.points_world), cast_points<S>(data.normalized));
        REQUIRE_MESSAGE(solution.ok, solution.reason);
        const PoseError e = pose_error(solution.T_camera_world.template cast<double>(), data.T_camera_world);
        worst_rotation = std::max(worst_rotation, e.rotation);
        worst_centre = std::max(worst_centre, e.centre);
      }
      MESSAGE((layout == Layout::plane ? "tilted plane" : "z = 0 target") << ", n = " << n << ": worst rotation error "
                                                                         << worst_rotation << " rad, camera centre " << worst_centre << " m");
      CHECK(worst_rotation <= rotation_tol);
      CHECK(worst_centre <= centre_tol);
    }
  }
}

TEST_CASE("solve_pnp: world coordinates far from the origin (UTM-like, 1e5 m) keep double precision") {
  lcec::Random rng(5);
  const Vec3d offset(4.5e5, 5.3e6, 120.0);
  for (int trial = 0; trial < 20; ++trial) {
    const PnpData data = make_data(rng, 30, trial % 2 == 0 ? Layout::general : Layout::board, 2.0, 40.0, 0.0, offset);
    const auto solution = lcec::solve_pnp<double>(data.points_world, data.normalized);
    REQUIRE_MESSAGE(solution.ok, solution.reason);
    const PoseError e = pose_error(solution.T_camera_world, data.T_camera_world);
    CHECK(e.rotation <= 1e-8);
    CHECK(e.centre <= 1e-6);  // 1e-12 relative to the coordinates
  }
}

TEST_CASE_TEMPLATE("solve_pnp: 1 px noise (f = 700), n = 100 at 10-30 m: within 0.2 deg and ~2 cm, at the reprojection optimum", S, float,
                   double) {
  // Points uniform over a 1280 x 720 image with f = 700 (+-42 x +-27 deg), depths uniform in
  // [10, 30] m, independent Gaussian noise of 1 px per coordinate; a random camera per trial.
  // The camera-centre error is that of the least-squares optimum itself, i.e. of the noise:
  // over 1000 such trials (double) its median is 0.95 cm, 95th percentile 1.9 cm, 99th
  // 2.2 cm, max 2.9 cm; the rotation error's max is 0.09 deg. So: every trial within 0.2 deg,
  // at most 10 % of the trials beyond 2 cm and none beyond 4 cm, and every result equal to the
  // optimum that Gauss–Newton reaches from the truth (the solver adds nothing to the noise).
  lcec::Random rng(700);
  double worst_rotation_deg = 0, worst_centre = 0, sum_rotation_deg = 0, sum_centre = 0, worst_from_optimum = 0;
  int beyond_2cm = 0;
  const int trials = 30;
  for (int trial = 0; trial < trials; ++trial) {
    const PnpData data = make_data(rng, 100, Layout::general, 10.0, 30.0, 1.0);
    const auto solution = lcec::solve_pnp<S>(cast_points<S>(data.points_world), cast_points<S>(data.normalized));
    REQUIRE_MESSAGE(solution.ok, solution.reason);
    const lcec::Isometry3d T = solution.T_camera_world.template cast<double>();
    const PoseError e = pose_error(T, data.T_camera_world);
    worst_rotation_deg = std::max(worst_rotation_deg, e.rotation * 180.0 / kPi);
    worst_centre = std::max(worst_centre, e.centre);
    sum_rotation_deg += e.rotation * 180.0 / kPi;
    sum_centre += e.centre;
    beyond_2cm += e.centre > 0.02 ? 1 : 0;
    const lcec::Isometry3d optimum = reprojection_optimum_from(data.T_camera_world, data);
    const PoseError d = pose_error(T, optimum);
    worst_from_optimum = std::max(worst_from_optimum, d.rotation + d.centre);
  }
  MESSAGE("1 px noise: rotation mean " << sum_rotation_deg / trials << " deg, worst " << worst_rotation_deg << " deg; camera centre mean "
                                       << sum_centre / trials << " m, worst " << worst_centre << " m, " << beyond_2cm << " of " << trials
                                       << " beyond 2 cm; worst distance from the reprojection optimum " << worst_from_optimum);
  CHECK(worst_rotation_deg <= 0.2);
  CHECK(beyond_2cm <= trials / 10);
  CHECK(worst_centre <= 0.04);
  CHECK(worst_from_optimum <= tolerance<S>(1e-4, 1e-9));
}

TEST_CASE("solve_pnp: weights: zero ignores a correspondence, 2 equals a duplicate") {
  lcec::Random rng(11);
  PnpData data = make_data(rng, 12, Layout::general, 5.0, 25.0, 1.0);
  // a gross outlier at index 3, weight 0: the result is the fit of the other 11
  std::vector<double> weights(data.points_world.size(), 1.0);
  PnpData rest = data;
  rest.points_world.erase(rest.points_world.begin() + 3);
  rest.normalized.erase(rest.normalized.begin() + 3);
  data.normalized[3] += Vec2d(0.3, -0.2);
  weights[3] = 0.0;
  const auto weighted = lcec::solve_pnp<double>(data.points_world, data.normalized, &weights);
  const auto without = lcec::solve_pnp<double>(rest.points_world, rest.normalized);
  REQUIRE_MESSAGE(weighted.ok, weighted.reason);
  REQUIRE(without.ok);
  LCEC_CHECK_NEAR(weighted.T_camera_world.matrix(), without.T_camera_world.matrix(), 1e-9);
  const auto unweighted = lcec::solve_pnp<double>(data.points_world, data.normalized);
  REQUIRE(unweighted.ok);
  CHECK((unweighted.T_camera_world.matrix() - without.T_camera_world.matrix()).norm() > 1e-4);  // the outlier matters unweighted

  // weight 2 on index 5 == index 5 twice
  std::vector<double> twos(rest.points_world.size(), 1.0);
  twos[5] = 2.0;
  PnpData duplicated = rest;
  duplicated.points_world.push_back(rest.points_world[5]);
  duplicated.normalized.push_back(rest.normalized[5]);
  const auto weighted_two = lcec::solve_pnp<double>(rest.points_world, rest.normalized, &twos);
  const auto with_duplicate = lcec::solve_pnp<double>(duplicated.points_world, duplicated.normalized);
  REQUIRE(weighted_two.ok);
  REQUIRE(with_duplicate.ok);
  LCEC_CHECK_NEAR(weighted_two.T_camera_world.matrix(), with_duplicate.T_camera_world.matrix(), 1e-9);
  CHECK((weighted_two.T_camera_world.matrix() - without.T_camera_world.matrix()).norm() > 1e-7);  // the weight matters

  // nullptr spelled out compiles and means "no weights"
  const auto explicit_null = lcec::solve_pnp<double>(rest.points_world, rest.normalized, nullptr);
  LCEC_CHECK_NEAR(explicit_null.T_camera_world.matrix(), without.T_camera_world.matrix(), 0.0);
  const auto deduced = lcec::solve_pnp(rest.points_world, rest.normalized, nullptr);
  CHECK(deduced.ok);
}

TEST_CASE_TEMPLATE("solve_pnp: the subset overload equals a refit on the copied subset and ignores the rest", S, float, double) {
  lcec::Random rng(13);
  PnpData data = make_data(rng, 60, Layout::general, 5.0, 25.0, 0.5);
  // outliers everywhere outside the subset
  std::vector<int> subset;
  for (int i = 0; i < 60; ++i) {
    if (i % 3 == 0) {
      data.normalized[static_cast<std::size_t>(i)] += Vec2d(0.5, 0.5);
    } else {
      subset.push_back(i);
    }
  }
  const auto points = cast_points<S>(data.points_world);
  const auto image = cast_points<S>(data.normalized);
  std::vector<Vec3<S>> points_copy;
  std::vector<Vec2<S>> image_copy;
  std::vector<S> weights(points.size(), S(1)), weights_copy;
  for (const int i : subset) {
    points_copy.push_back(points[static_cast<std::size_t>(i)]);
    image_copy.push_back(image[static_cast<std::size_t>(i)]);
    weights[static_cast<std::size_t>(i)] = S(1 + i % 4);
    weights_copy.push_back(weights[static_cast<std::size_t>(i)]);
  }
  const auto by_index = lcec::solve_pnp<S>(points, image, subset);
  const auto by_copy = lcec::solve_pnp<S>(points_copy, image_copy);
  REQUIRE_MESSAGE(by_index.ok, by_index.reason);
  REQUIRE(by_copy.ok);
  LCEC_CHECK_NEAR(by_index.T_camera_world.matrix(), by_copy.T_camera_world.matrix(), 0.0);  // same arithmetic, same order
  const auto by_index_weighted = lcec::solve_pnp<S>(points, image, subset, &weights);  // indexed like points
  const auto by_copy_weighted = lcec::solve_pnp<S>(points_copy, image_copy, &weights_copy);
  REQUIRE(by_index_weighted.ok);
  LCEC_CHECK_NEAR(by_index_weighted.T_camera_world.matrix(), by_copy_weighted.T_camera_world.matrix(), 0.0);
  const PoseError e = pose_error(by_index.T_camera_world.template cast<double>(), data.T_camera_world);
  CHECK(e.rotation < 2e-3);
  CHECK(e.centre < 0.05);
}

TEST_CASE_TEMPLATE("solve_pnp: bad input gives ok = false and a reason naming the problem, never an exception", S, float, double) {
  using V3 = Vec3<S>;
  using V2 = Vec2<S>;
  lcec::Random rng(17);
  const PnpData data = make_data(rng, 8, Layout::general);
  const std::vector<V3> points = cast_points<S>(data.points_world);
  const std::vector<V2> image = cast_points<S>(data.normalized);
  const S nan = std::numeric_limits<S>::quiet_NaN();

  auto expect_failure = [](const lcec::PnpSolution<S>& solution, const std::string& part) {
    CHECK_FALSE(solution.ok);
    CHECK_MESSAGE(contains(solution.reason, part), "reason: '" << solution.reason << "' should contain '" << part << "'");
    CHECK_MESSAGE(contains(solution.reason, "solve_pnp: "), solution.reason);
    CHECK(solution.T_camera_world.matrix().allFinite());
  };
  REQUIRE(lcec::solve_pnp<S>(points, image).ok);  // the base case is good

  // too few
  expect_failure(lcec::solve_pnp<S>(std::vector<V3>(points.begin(), points.begin() + 3), std::vector<V2>(image.begin(), image.begin() + 3)),
                 "at least 4 correspondences, got 3");
  expect_failure(lcec::solve_pnp<S>(std::vector<V3>{}, std::vector<V2>{}), "got 0");
  // sizes
  expect_failure(lcec::solve_pnp<S>(points, std::vector<V2>(image.begin(), image.end() - 1)), "points_world has 8 entries but normalized has 7");
  // NaN
  {
    auto bad = points;
    bad[2].y() = nan;
    expect_failure(lcec::solve_pnp<S>(bad, image), "points_world[2] is not finite");
    auto bad_image = image;
    bad_image[5].x() = std::numeric_limits<S>::infinity();
    expect_failure(lcec::solve_pnp<S>(points, bad_image), "normalized[5] is not finite");
  }
  // identical and collinear world points
  expect_failure(lcec::solve_pnp<S>(std::vector<V3>(8, V3(1, 2, 3)), image), "identical");
  {
    std::vector<V3> line;
    for (int i = 0; i < 8; ++i) line.push_back(V3(1, 2, 3) + S(i) * V3(0.5, -0.25, 2));
    expect_failure(lcec::solve_pnp<S>(line, image), "collinear");
  }
  // image points all the same
  expect_failure(lcec::solve_pnp<S>(points, std::vector<V2>(8, V2(S(0.1), S(-0.2)))), "all image points coincide");
  // weights
  {
    std::vector<S> short_weights(7, S(1));
    expect_failure(lcec::solve_pnp<S>(points, image, &short_weights), "weights has 7 entries but points_world has 8");
    std::vector<S> negative(8, S(1));
    negative[4] = S(-1);
    expect_failure(lcec::solve_pnp<S>(points, image, &negative), "weights[4] is negative or not finite");
    std::vector<S> nan_weight(8, S(1));
    nan_weight[1] = nan;
    expect_failure(lcec::solve_pnp<S>(points, image, &nan_weight), "weights[1]");
    std::vector<S> mostly_zero(8, S(0));
    mostly_zero[0] = mostly_zero[1] = mostly_zero[2] = S(1);
    expect_failure(lcec::solve_pnp<S>(points, image, &mostly_zero), "positive weight, got 3");
  }
  // subsets
  expect_failure(lcec::solve_pnp<S>(points, image, std::vector<int>{0, 1, 2, 8}), "subset[3] = 8 is outside [0, 8)");
  expect_failure(lcec::solve_pnp<S>(points, image, std::vector<int>{0, -1, 2, 3}), "subset[1] = -1");
  expect_failure(lcec::solve_pnp<S>(points, image, std::vector<int>{0, 1, 2}), "at least 4 correspondences, got 3");
  expect_failure(lcec::solve_pnp<S>(points, std::vector<V2>(image.begin(), image.end() - 2), std::vector<int>{0, 1, 2, 7}),
                 "normalized has 6");
  expect_failure(lcec::solve_pnp<S>(points, image, std::vector<int>{1, 1, 1, 1}), "identical");
  // a valid subset of the same data works
  CHECK(lcec::solve_pnp<S>(points, image, std::vector<int>{0, 2, 4, 6, 7}).ok);
}

TEST_CASE("solve_pnp: random garbage never throws and never returns a non-finite ok pose") {
  lcec::Random rng(23);
  const auto u = [&rng] { return rng.uniform(-1.0, 1.0); };
  int ok = 0;
  for (int trial = 0; trial < 300; ++trial) {
    const int n = 4 + static_cast<int>(rng.below(9));  // 4..12
    std::vector<Vec3d> points;
    std::vector<Vec2d> image;
    const double scale = std::pow(10.0, 4.0 * u());
    for (int i = 0; i < n; ++i) {
      points.push_back(scale * Vec3d{u(), u(), u()});
      image.push_back(Vec2d{u(), u()} * (trial % 3 == 0 ? 1e-9 : 2.0));
    }
    lcec::PnpSolution<double> solution;
    CHECK_NOTHROW(solution = lcec::solve_pnp<double>(points, image));
    if (solution.ok) {
      ++ok;
      CHECK(solution.T_camera_world.matrix().allFinite());
    } else {
      CHECK_FALSE(solution.reason.empty());
    }
  }
  CHECK(ok > 0);
}
