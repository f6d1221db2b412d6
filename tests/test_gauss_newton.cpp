#include "lcec/pose/gauss_newton.hpp"

#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <functional>
#include <limits>
#include <string>
#include <tuple>
#include <type_traits>
#include <vector>

#include "lcec/core/camera.hpp"
#include "lcec/core/random.hpp"
#include "lcec/core/se3.hpp"
#include "lcec/pose/robust_cost.hpp"
#include "test_helpers.hpp"

using lcec::test::contains;
using lcec::test::message_of;
using lcec::test::tolerance;

namespace {

constexpr double kPi = EIGEN_PI;
constexpr double kDeg = kPi / 180.0;

template <class S>
using Vec2 = Eigen::Matrix<S, 2, 1>;
template <class S>
using Vec3 = Eigen::Matrix<S, 3, 1>;
template <class S>
using Mat6 = Eigen::Matrix<S, 6, 6>;
template <class S>
using Vec6 = Eigen::Matrix<S, 6, 1>;

/// A KITTI-like camera, optionally with a strong barrel distortion.
template <class S>
lcec::PinholeCamera<S> make_camera(bool distorted) {
  lcec::RadTanDistortion<S> d;
  if (distorted) {
    d.k1 = S(-0.12);
    d.k2 = S(0.03);
    d.p1 = S(1e-3);
    d.p2 = S(-5e-4);
  }
  return lcec::PinholeCamera<S>(S(721.5), S(718.9), S(640.3), S(361.7), 1280, 720, d);
}

/// The front-facing T_camera_lidar (LiDAR x forward -> camera z, -y -> x, -z -> y) with a
/// small extra rotation and a lever arm.
lcec::Isometry3d truth_pose() {
  Eigen::Matrix3d axes;
  axes << 0, -1, 0,  //
      0, 0, -1,      //
      1, 0, 0;
  lcec::Isometry3d T = lcec::Isometry3d::Identity();
  T.linear() = lcec::so3_exp(Eigen::Vector3d(0.01, -0.02, 0.015)) * axes;
  T.translation() = Eigen::Vector3d(0.06, -0.08, -0.27);
  return T;
}

Eigen::Vector3d random_unit(lcec::Random& rng) {
  Eigen::Vector3d a;
  do {
    // one draw per statement: the order of evaluation of function arguments is unspecified
    // (GCC and Clang differ), and the data must not depend on the compiler
    a.x() = rng.normal();
    a.y() = rng.normal();
    a.z() = rng.normal();
  } while (a.norm() < 1e-3);
  return a.normalized();
}

/// The truth rotated by `angle` (radians) about a random axis and shifted by `distance`
/// (metres) in a random direction, both in the camera frame.
lcec::Isometry3d perturbed(const lcec::Isometry3d& T, lcec::Random& rng, double angle, double distance) {
  lcec::Isometry3d out = T;
  out.linear() = lcec::so3_exp(Eigen::Vector3d(angle * random_unit(rng))) * T.linear();
  out.translation() = T.translation() + distance * random_unit(rng);
  return out;
}

/// Rotation (radians) and translation (metres) differences.
template <class S>
std::pair<double, double> pose_error(const lcec::Isometry3<S>& a, const lcec::Isometry3d& b) {
  const lcec::Isometry3d ad = a.template cast<double>();
  const Eigen::Matrix3d dR = ad.linear() * b.linear().transpose();
  return {lcec::rotation_angle(dR), (ad.translation() - b.translation()).norm()};
}

struct Scene {
  std::vector<Eigen::Vector3d> points_lidar;
  std::vector<Eigen::Vector2d> pixels;
  std::vector<double> depths;     ///< depth of each point in the camera (metres)
  std::vector<char> is_outlier;
};

/// `n` points seen by `camera` at random pixels and depths 4..40 m, measured with Gaussian
/// pixel noise (sigma `noise_px` per axis); a fraction `outliers` of the measurements are
/// replaced by pixels uniform in the image.
Scene make_scene(lcec::Random& rng, const lcec::PinholeCamerad& camera, const lcec::Isometry3d& T_camera_lidar, int n, double noise_px,
                 double outliers = 0.0) {
  const lcec::Isometry3d T_lidar_camera = T_camera_lidar.inverse();
  Scene scene;
  while (static_cast<int>(scene.points_lidar.size()) < n) {
    Eigen::Vector2d uv;
    uv.x() = rng.uniform(10.0, camera.width() - 10.0);
    uv.y() = rng.uniform(10.0, camera.height() - 10.0);
    const Eigen::Vector3d p_camera = rng.uniform(4.0, 40.0) * camera.unproject(uv);
    Eigen::Vector2d seen;
    if (!camera.project(p_camera, seen)) continue;
    if (noise_px > 0) {
      seen.x() += noise_px * rng.normal();
      seen.y() += noise_px * rng.normal();
    }
    const bool outlier = rng.uniform() < outliers;
    if (outlier) {
      seen.x() = rng.uniform(-0.5, camera.width() - 0.5);
      seen.y() = rng.uniform(-0.5, camera.height() - 0.5);
    }
    scene.points_lidar.push_back(T_lidar_camera * p_camera);
    scene.pixels.push_back(seen);
    scene.depths.push_back(p_camera.z());
    scene.is_outlier.push_back(outlier ? 1 : 0);
  }
  return scene;
}

template <class S>
struct CastScene {
  std::vector<Vec3<S>> points_lidar;
  std::vector<Vec2<S>> pixels;
};

template <class S>
CastScene<S> cast_scene(const Scene& scene) {
  CastScene<S> out;
  for (const auto& p : scene.points_lidar) out.points_lidar.push_back(p.cast<S>());
  for (const auto& p : scene.pixels) out.pixels.push_back(p.cast<S>());
  return out;
}

/// Normal equations of the reprojection residuals built from numeric central-difference
/// Jacobians through perturb_left, in double, with the loss's IRLS weights.
template <class Loss>
void numeric_normal_equations(const lcec::PinholeCamerad& camera, const lcec::Isometry3d& T, const std::vector<Eigen::Vector3d>& points,
                              const std::vector<Eigen::Vector2d>& pixels, const std::vector<double>& factors, const Loss& loss,
                              Mat6<double>& JtWJ, Vec6<double>& JtWr, double& cost, int& count) {
  JtWJ.setZero();
  JtWr.setZero();
  cost = 0;
  count = 0;
  const double h = 1e-6;
  for (std::size_t i = 0; i < points.size(); ++i) {
    const double f = factors.empty() ? 1.0 : factors[i];
    Eigen::Vector2d uv0;
    if (!camera.project(Eigen::Vector3d(T * points[i]), uv0)) continue;
    const Eigen::Vector2d r = uv0 - pixels[i];
    Eigen::Matrix<double, 2, 6> J;
    for (int k = 0; k < 6; ++k) {
      Vec6<double> d = Vec6<double>::Zero();
      d(k) = h;
      Eigen::Vector2d plus, minus;
      REQUIRE(camera.project(Eigen::Vector3d(lcec::perturb_left(T, d) * points[i]), plus));
      REQUIRE(camera.project(Eigen::Vector3d(lcec::perturb_left(T, Vec6<double>(-d)) * points[i]), minus));
      J.col(k) = (plus - minus) / (2 * h);
    }
    const double w = f * loss.weight(r.norm());
    JtWJ += w * J.transpose() * J;
    JtWr += w * J.transpose() * r;
    cost += f * loss.rho(r.norm());
    count += 2;
  }
}

/// max |a - b| / max |b| (0 when both are 0)
template <class A, class B>
double relative_difference(const Eigen::MatrixBase<A>& a, const Eigen::MatrixBase<B>& b) {
  const double scale = std::max(b.template cast<double>().cwiseAbs().maxCoeff(), std::numeric_limits<double>::min());
  return (a.template cast<double>() - b.template cast<double>()).cwiseAbs().maxCoeff() / scale;
}

template <class S, class Terms>
lcec::LmResult<S> refine(const lcec::Isometry3d& T_initial, const Terms& terms, const lcec::LmOptions& options = {}) {
  lcec::LmResult<S> result;
  CHECK_NOTHROW(result = lcec::refine_pose(lcec::Isometry3<S>(T_initial.cast<S>()), terms, options));
  return result;
}

}  // namespace

TEST_CASE_TEMPLATE("ReprojectionTerm: normal equations equal those of numeric Jacobians", S, float, double) {
  lcec::Random rng(1001);
  const lcec::Isometry3d T_true = truth_pose();
  for (const bool distorted : {false, true}) {
    CAPTURE(distorted);
    const lcec::PinholeCamerad camera_d = make_camera<double>(distorted);
    const lcec::PinholeCamera<S> camera = camera_d.cast<S>();
    Scene scene = make_scene(rng, camera_d, T_true, 40, 2.0, 0.2);
    // one point behind the camera: a fixed cost, no gradient, not counted
    scene.points_lidar.push_back(T_true.inverse() * Eigen::Vector3d(0.5, 0.2, -3.0));
    scene.pixels.emplace_back(600.0, 300.0);
    std::vector<double> factors_d;
    for (std::size_t i = 0; i < scene.points_lidar.size(); ++i) factors_d.push_back(rng.uniform(1.7, 2.7));
    std::vector<S> factors;
    for (double f : factors_d) factors.push_back(static_cast<S>(f));
    const CastScene<S> data = cast_scene<S>(scene);
    // evaluate away from the truth, so that residuals are large and the robust weights vary
    const lcec::Isometry3d T_d = perturbed(T_true, rng, 1.5 * kDeg, 0.2);
    const lcec::Isometry3<S> T = T_d.cast<S>();
    const double tol = tolerance<S>(2e-4, 2e-7);

    const auto check_term = [&](const auto& term, const auto& loss, const std::vector<double>& fs) {
      Mat6<S> JtWJ = Mat6<S>::Zero();
      Vec6<S> JtWr = Vec6<S>::Zero();
      S cost = 0;
      int count = 0;
      term.accumulate(T, JtWJ, JtWr, cost, count);
      Mat6<double> JtWJ_n;
      Vec6<double> JtWr_n;
      double cost_n;
      int count_n;
      numeric_normal_equations(camera_d, T_d, scene.points_lidar, scene.pixels, fs, loss, JtWJ_n, JtWr_n, cost_n, count_n);
      const Mat6<S> full = JtWJ.template selfadjointView<Eigen::Upper>();
      CHECK(relative_difference(full, JtWJ_n) <= tol);
      CHECK(relative_difference(JtWr, JtWr_n) <= tol);
      CHECK(count == count_n);
      CHECK(count == 2 * (static_cast<int>(scene.points_lidar.size()) - 1));
      CHECK(term.num_not_imaged(T) == 1);
      // the fixed cost of the point behind the camera: its factor times rho(image diagonal)
      const double not_imaged = (fs.empty() ? 1.0 : fs.back()) * loss.rho(std::hypot(1280.0, 720.0));
      CHECK(std::abs(static_cast<double>(cost) - (cost_n + not_imaged)) <= tol * (cost_n + not_imaged));
      // cost() is the cost accumulate() reports
      CHECK(std::abs(static_cast<double>(term.cost(T) - cost)) <= tol * std::abs(static_cast<double>(cost)));
    };
    SUBCASE("squared loss, no factors") {
      const lcec::ReprojectionTerm<S> term(camera, data.points_lidar, data.pixels);
      check_term(term, lcec::SquaredLoss{}, {});
    }
    SUBCASE("Cauchy with per-point factors") {
      const lcec::CauchyLoss loss{3.0};
      const lcec::ReprojectionTerm term(camera, data.points_lidar, data.pixels, loss, factors);
      check_term(term, loss, factors_d);
    }
    SUBCASE("depth-weighted G with per-point factors") {
      const lcec::DepthWeightedLoss loss{10.0, 1.0};
      const lcec::ReprojectionTerm term(camera, data.points_lidar, data.pixels, loss, factors);
      check_term(term, loss, factors_d);
    }
  }
}

namespace {

/// A camera model that is not PinholeCamera (so the term takes its generic path through
/// project_with_jacobian) but images exactly like the wrapped one.
template <class S>
struct WrappedCamera {
  using scalar = S;
  lcec::PinholeCamera<S> inner;
  int width() const { return inner.width(); }
  int height() const { return inner.height(); }
  bool project(const Vec3<S>& p, Vec2<S>& uv) const { return inner.project(p, uv); }
  bool project(const Vec3<S>& p, Vec2<S>& uv, Eigen::Matrix<S, 2, 3>& J) const { return inner.project(p, uv, J); }
  Vec3<S> unproject(const Vec2<S>& uv) const { return inner.unproject(uv); }
  bool in_image(const Vec2<S>& uv) const { return inner.in_image(uv); }
};
static_assert(lcec::is_camera_model_v<WrappedCamera<double>>);

using TermD = lcec::ReprojectionTerm<double>;
static_assert(!std::is_constructible_v<TermD::Span<Eigen::Vector3d>, std::vector<Eigen::Vector3d>&&>,
              "a term must not be built over a temporary vector");
static_assert(std::is_constructible_v<TermD::Span<Eigen::Vector3d>, const std::vector<Eigen::Vector3d>&>);
static_assert(lcec::is_lm_term_v<TermD, double>);
static_assert(lcec::is_lm_term_v<std::vector<TermD>, double>);
static_assert(lcec::is_lm_term_v<std::tuple<TermD, std::vector<TermD>>, double>);
static_assert(!lcec::is_lm_term_v<int, double>);
static_assert(!lcec::is_lm_term_v<std::vector<int>, double>);

}  // namespace

TEST_CASE_TEMPLATE("ReprojectionTerm: the inlined pinhole path equals the generic project_with_jacobian path", S, float, double) {
  lcec::Random rng(1003);
  const lcec::Isometry3d T_true = truth_pose();
  const lcec::PinholeCamerad camera_d = make_camera<double>(false);
  const lcec::PinholeCamera<S> camera = camera_d.cast<S>();
  const WrappedCamera<S> wrapped{camera};
  const lcec::Isometry3<S> T = perturbed(T_true, rng, 1.0 * kDeg, 0.1).cast<S>();
  const double tol = tolerance<S>(1e-5, 1e-12);
  // sizes around the block of 64 and the pairs, with points behind the camera at even and
  // odd positions (alone in a pair and next to an imaged one)
  for (const int n : {1, 2, 3, 63, 64, 65, 131}) {
    CAPTURE(n);
    Scene scene = make_scene(rng, camera_d, T_true, n, 1.0, 0.2);
    for (int i = 0; i < n; i += 7) scene.points_lidar[static_cast<std::size_t>(i)] = T_true.inverse() * Eigen::Vector3d(0.3, 0.1, -2.0 - i);
    const CastScene<S> data = cast_scene<S>(scene);
    std::vector<S> factors;
    for (int i = 0; i < n; ++i) factors.push_back(static_cast<S>(rng.uniform(1.7, 2.7)));
    const lcec::DepthWeightedLoss loss{};
    const lcec::ReprojectionTerm fast(camera, data.points_lidar, data.pixels, loss, factors);
    const lcec::ReprojectionTerm<S, WrappedCamera<S>, lcec::DepthWeightedLoss> generic(wrapped, data.points_lidar, data.pixels, loss,
                                                                                        factors);
    Mat6<S> H_fast = Mat6<S>::Zero(), H_generic = Mat6<S>::Zero();
    Vec6<S> g_fast = Vec6<S>::Zero(), g_generic = Vec6<S>::Zero();
    S c_fast = 0, c_generic = 0;
    int n_fast = 0, n_generic = 0;
    fast.accumulate(T, H_fast, g_fast, c_fast, n_fast);
    generic.accumulate(T, H_generic, g_generic, c_generic, n_generic);
    const Mat6<S> full_fast = H_fast.template selfadjointView<Eigen::Upper>(), full_generic = H_generic.template selfadjointView<Eigen::Upper>();
    CHECK(relative_difference(full_fast, full_generic) <= tol);
    CHECK(relative_difference(g_fast, g_generic) <= tol);
    CHECK(std::abs(static_cast<double>(c_fast - c_generic)) <= tol * std::abs(static_cast<double>(c_generic)));
    CHECK(n_fast == n_generic);
    CHECK(n_fast == 2 * (n - fast.num_not_imaged(T)));
    CHECK(fast.num_not_imaged(T) == (n + 6) / 7);
  }
}

TEST_CASE("ReprojectionTerm: J^T W r is the gradient of cost() through perturb_left") {
  lcec::Random rng(1002);
  const lcec::Isometry3d T_true = truth_pose();
  const lcec::PinholeCamerad camera = make_camera<double>(true);
  const Scene scene = make_scene(rng, camera, T_true, 60, 1.0, 0.2);
  const std::vector<double> factors = lcec::depth_weight_factors(scene.depths, 4.0, 40.0);
  const lcec::DepthWeightedLoss loss{};
  const lcec::ReprojectionTerm term(camera, scene.points_lidar, scene.pixels, loss, factors);
  const lcec::Isometry3d T = perturbed(T_true, rng, 1.0 * kDeg, 0.1);
  Mat6<double> JtWJ = Mat6<double>::Zero();
  Vec6<double> JtWr = Vec6<double>::Zero();
  double cost = 0;
  int count = 0;
  term.accumulate(T, JtWJ, JtWr, cost, count);
  Vec6<double> numeric;
  const double h = 1e-6;
  for (int k = 0; k < 6; ++k) {
    Vec6<double> d = Vec6<double>::Zero();
    d(k) = h;
    numeric(k) = (term.cost(lcec::perturb_left(T, d)) - term.cost(lcec::perturb_left(T, Vec6<double>(-d)))) / (2 * h);
  }
  CHECK(relative_difference(JtWr, numeric) <= 1e-6);
}

TEST_CASE_TEMPLATE("refine_pose: converges on noise-free data from 2 deg / 10 cm and 10 deg / 1 m", S, float, double) {
  lcec::Random rng(2001);
  const lcec::Isometry3d T_true = truth_pose();
  // double: to 1e-9 rad / 1e-9 m; float: to its rounding (pixels ~1e3 carry ~6e-5 px)
  const double rotation_tol = tolerance<S>(2e-5, 1e-9), translation_tol = tolerance<S>(5e-4, 1e-9);
  for (const bool distorted : {false, true}) {
    const lcec::PinholeCamerad camera_d = make_camera<double>(distorted);
    const lcec::PinholeCamera<S> camera = camera_d.cast<S>();
    const Scene scene = make_scene(rng, camera_d, T_true, 200, 0.0);
    const CastScene<S> data = cast_scene<S>(scene);
    const lcec::ReprojectionTerm<S> term(camera, data.points_lidar, data.pixels);
    for (const std::pair<double, double>& start : {std::pair<double, double>{2.0, 0.1}, std::pair<double, double>{10.0, 1.0}}) {
      const double angle_deg = start.first, distance = start.second;
      for (int trial = 0; trial < 5; ++trial) {
        CAPTURE(distorted);
        CAPTURE(angle_deg);
        CAPTURE(trial);
        const lcec::Isometry3d T_initial = perturbed(T_true, rng, angle_deg * kDeg, distance);
        const lcec::LmResult<S> result = refine<S>(T_initial, term);
        CAPTURE(result.reason);
        CHECK(result.status == lcec::LmStatus::converged);
        CHECK(result.ok());
        const auto [rotation_error, translation_error] = pose_error(result.T_refined, T_true);
        CHECK(rotation_error <= rotation_tol);
        CHECK(translation_error <= translation_tol);
        CHECK(result.final_cost <= result.initial_cost);
        CHECK(result.residuals_used == 400);
        CHECK(result.iterations <= 20);
      }
    }
  }
}

namespace {

/// The reported covariance against the spread of 200 noise seeds: one geometry of `n`
/// points, each seed with fresh 1 px noise and a fresh `outliers` fraction of pixels
/// uniform in the image, refined with the term `make_term(camera, scene, depth_factors)`
/// builds (the factors of Eq. (8) for the scene's depths, for the depth-weighted G).
struct CovarianceCheck {
  Vec6<double> sigma_ratio;  ///< empirical / predicted 1-sigma per tangent axis [omega; v]
  double mean_mahalanobis2 = 0;  ///< 6 for a calibrated covariance
};

template <class MakeTerm>
CovarianceCheck check_covariance(int n, double outliers, const MakeTerm& make_term) {
  lcec::Random geometry_rng(3001);
  const lcec::Isometry3d T_true = truth_pose();
  const lcec::PinholeCamerad camera = make_camera<double>(false);
  const Scene clean = make_scene(geometry_rng, camera, T_true, n, 0.0);
  constexpr int kSeeds = 200;
  Mat6<double> empirical = Mat6<double>::Zero(), predicted = Mat6<double>::Zero();
  double mahalanobis = 0;
  for (int seed = 0; seed < kSeeds; ++seed) {
    lcec::Random rng(static_cast<std::uint64_t>(3100 + seed));
    Scene scene = clean;
    for (auto& p : scene.pixels) {
      p.x() += rng.normal();
      p.y() += rng.normal();
      if (rng.uniform() < outliers) {
        p.x() = rng.uniform(-0.5, camera.width() - 0.5);
        p.y() = rng.uniform(-0.5, camera.height() - 0.5);
      }
    }
    const auto [d_min, d_max] = std::minmax_element(scene.depths.begin(), scene.depths.end());
    const std::vector<double> factors = lcec::depth_weight_factors(scene.depths, *d_min, *d_max);
    const auto term = make_term(camera, scene, factors);
    const lcec::LmResult<double> result = refine<double>(perturbed(T_true, rng, 2 * kDeg, 0.1), term);
    REQUIRE(result.status == lcec::LmStatus::converged);
    REQUIRE(lcec::all_finite(result.covariance));
    // error as a left perturbation at the truth: T_est = exp(delta) T_true
    const Vec6<double> delta = lcec::se3_log(lcec::Isometry3d(result.T_refined * T_true.inverse()));
    empirical += delta * delta.transpose();
    predicted += result.covariance;
    mahalanobis += delta.dot(result.covariance.ldlt().solve(delta));
  }
  CovarianceCheck check;
  check.sigma_ratio = (empirical.diagonal().cwiseQuotient(predicted.diagonal())).cwiseSqrt();
  check.mean_mahalanobis2 = mahalanobis / kSeeds;
  MESSAGE("empirical / predicted 1-sigma per tangent axis [omega; v]: " << check.sigma_ratio.transpose() << "; mean Mahalanobis^2 "
                                                                         << check.mean_mahalanobis2 << " (6 expected)");
  return check;
}

/// Every axis's ratio in (ratio_low, ratio_high) and the mean Mahalanobis^2 in
/// 6 x (mahalanobis_low, mahalanobis_high).
void check_spread(const CovarianceCheck& check, double ratio_low, double ratio_high, double mahalanobis_low, double mahalanobis_high) {
  for (int k = 0; k < 6; ++k) {
    CAPTURE(k);
    CHECK(check.sigma_ratio(k) > ratio_low);
    CHECK(check.sigma_ratio(k) < ratio_high);
  }
  CHECK(check.mean_mahalanobis2 > 6 * mahalanobis_low);
  CHECK(check.mean_mahalanobis2 < 6 * mahalanobis_high);
}

}  // namespace

TEST_CASE("refine_pose: the covariance's 1-sigma matches the spread over 200 noise seeds (1 px)") {
  const CovarianceCheck check = check_covariance(60, 0.0, [](const lcec::PinholeCamerad& camera, const Scene& scene, const std::vector<double>&) {
    return lcec::ReprojectionTerm(camera, scene.points_lidar, scene.pixels);
  });
  check_spread(check, 0.7, 1.3, 0.7, 1.3);
}

TEST_CASE("refine_pose: with 20 % outliers, Cauchy's covariance matches 200 seeds; the depth-weighted G's is 1.3-1.4x too small") {
  SUBCASE("Cauchy") {
    const CovarianceCheck check = check_covariance(150, 0.2, [](const lcec::PinholeCamerad& camera, const Scene& scene, const std::vector<double>&) {
      return lcec::ReprojectionTerm(camera, scene.points_lidar, scene.pixels, lcec::CauchyLoss{2.0});
    });
    // Measured: 0.89-1.03 per axis, Mahalanobis^2 5.7: as calibrated as least squares.
    check_spread(check, 0.7, 1.3, 0.7, 1.3);
  }
  SUBCASE("the depth-weighted G of the pipeline") {
    const CovarianceCheck check = check_covariance(150, 0.2, [](const lcec::PinholeCamerad& camera, const Scene& scene, const std::vector<double>& factors) {
      return lcec::ReprojectionTerm(camera, scene.points_lidar, scene.pixels, lcec::DepthWeightedLoss{}, factors);
    });
    // G's IRLS weight falls by 4x across the noise itself (|r| 0..3 px), so the Gauss-Newton
    // curvature overstates the information: measured 1.26-1.45x more spread than reported
    // per axis, Mahalanobis^2 11.2. LmResult::covariance documents this; these bounds keep
    // the documented figure honest.
    check_spread(check, 1.1, 1.7, 1.3, 2.5);
  }
}

TEST_CASE("refine_pose: with 20 % gross outliers, Cauchy and the depth-weighted G beat least squares") {
  const lcec::Isometry3d T_true = truth_pose();
  const lcec::PinholeCamerad camera = make_camera<double>(false);
  double worst_robust_deg = 0, worst_robust_m = 0, best_squared_deg = 1e9, best_squared_m = 1e9;
  for (int seed = 0; seed < 10; ++seed) {
    lcec::Random rng(static_cast<std::uint64_t>(4001 + seed));
    const Scene scene = make_scene(rng, camera, T_true, 300, 1.0, 0.2);
    const auto [d_min, d_max] = std::minmax_element(scene.depths.begin(), scene.depths.end());
    const std::vector<double> factors = lcec::depth_weight_factors(scene.depths, *d_min, *d_max);
    const lcec::Isometry3d T_initial = perturbed(T_true, rng, 2 * kDeg, 0.1);

    const lcec::ReprojectionTerm squared(camera, scene.points_lidar, scene.pixels);
    const lcec::ReprojectionTerm cauchy(camera, scene.points_lidar, scene.pixels, lcec::CauchyLoss{2.0});
    const lcec::ReprojectionTerm g(camera, scene.points_lidar, scene.pixels, lcec::DepthWeightedLoss{}, factors);
    const auto r_squared = refine<double>(T_initial, squared);
    const auto r_cauchy = refine<double>(T_initial, cauchy);
    const auto r_g = refine<double>(T_initial, g);
    CHECK(r_squared.ok());
    CHECK(r_cauchy.status == lcec::LmStatus::converged);
    CHECK(r_g.status == lcec::LmStatus::converged);
    const auto e_squared = pose_error(r_squared.T_refined, T_true);
    const auto e_cauchy = pose_error(r_cauchy.T_refined, T_true);
    const auto e_g = pose_error(r_g.T_refined, T_true);
    INFO("seed " << seed << ": least squares " << e_squared.first / kDeg << " deg / " << e_squared.second << " m, Cauchy "
                    << e_cauchy.first / kDeg << " deg / " << e_cauchy.second << " m, G " << e_g.first / kDeg << " deg / " << e_g.second
                    << " m");
    worst_robust_deg = std::max({worst_robust_deg, e_cauchy.first / kDeg, e_g.first / kDeg});
    worst_robust_m = std::max({worst_robust_m, e_cauchy.second, e_g.second});
    best_squared_deg = std::min(best_squared_deg, e_squared.first / kDeg);
    best_squared_m = std::min(best_squared_m, e_squared.second);
    // the planted inliers fit the robust solution to the noise (sigma 1 px per axis)
    const std::vector<double> norms = g.residual_norms(r_g.T_refined);
    double worst_inlier = 0;
    for (std::size_t i = 0; i < norms.size(); ++i) {
      if (!scene.is_outlier[i]) worst_inlier = std::max(worst_inlier, norms[i]);
    }
    CHECK(worst_inlier < 5.5);
  }
  MESSAGE("worst robust error " << worst_robust_deg << " deg / " << worst_robust_m << " m; best least-squares error " << best_squared_deg
                                << " deg / " << best_squared_m << " m");
  CHECK(worst_robust_deg < 0.05);
  CHECK(worst_robust_m < 0.05);
  CHECK(worst_robust_deg * 5 < best_squared_deg);
  CHECK(worst_robust_m * 5 < best_squared_m);
}

TEST_CASE_TEMPLATE("refine_pose: degenerate and invalid inputs give a status and a reason, never a throw", S, float, double) {
  const lcec::Isometry3d T_true = truth_pose();
  const lcec::PinholeCamerad camera_d = make_camera<double>(false);
  const lcec::PinholeCamera<S> camera = camera_d.cast<S>();
  lcec::Random rng(5001);
  const lcec::Isometry3d T_initial = perturbed(T_true, rng, 2 * kDeg, 0.1);
  const lcec::Isometry3d T_lidar_camera = T_true.inverse();

  SUBCASE("two points") {
    const Scene scene = make_scene(rng, camera_d, T_true, 2, 0.0);
    const CastScene<S> data = cast_scene<S>(scene);
    const lcec::ReprojectionTerm<S> term(camera, data.points_lidar, data.pixels);
    const auto result = refine<S>(T_initial, term);
    CHECK(result.status == lcec::LmStatus::degenerate);
    CHECK_FALSE(result.ok());
    CHECK(contains(result.reason, "only 4 scalar residuals"));
  }
  SUBCASE("collinear points") {
    Scene scene;
    for (int i = 0; i < 30; ++i) {
      const Eigen::Vector3d p_camera = Eigen::Vector3d(-2.0, 1.0, 6.0) + 0.5 * i * Eigen::Vector3d(0.3, -0.1, 1.0);
      Eigen::Vector2d uv;
      REQUIRE(camera_d.project(p_camera, uv));
      scene.points_lidar.push_back(T_lidar_camera * p_camera);
      scene.pixels.push_back(uv);
    }
    const CastScene<S> data = cast_scene<S>(scene);
    const lcec::ReprojectionTerm<S> term(camera, data.points_lidar, data.pixels);
    const auto result = refine<S>(T_initial, term);
    CHECK(result.status == lcec::LmStatus::degenerate);
    CHECK(contains(result.reason, "rank-deficient"));
  }
  SUBCASE("every point behind the camera") {
    Scene scene;
    for (int i = 0; i < 30; ++i) {
      scene.points_lidar.push_back(T_lidar_camera * Eigen::Vector3d(0.1 * i - 1.5, 0.05 * i, -5.0 - i));
      scene.pixels.emplace_back(600.0, 350.0);
    }
    const CastScene<S> data = cast_scene<S>(scene);
    const lcec::ReprojectionTerm<S> term(camera, data.points_lidar, data.pixels);
    const auto result = refine<S>(T_initial, term);
    CHECK(result.status == lcec::LmStatus::degenerate);
    CHECK(contains(result.reason, "behind the camera"));
    CHECK(result.residuals_used == 0);
  }
  SUBCASE("NaN in the initial pose") {
    const Scene scene = make_scene(rng, camera_d, T_true, 30, 0.0);
    const CastScene<S> data = cast_scene<S>(scene);
    const lcec::ReprojectionTerm<S> term(camera, data.points_lidar, data.pixels);
    lcec::Isometry3d T_nan = T_initial;
    T_nan.translation().x() = std::numeric_limits<double>::quiet_NaN();
    const auto result = refine<S>(T_nan, term);
    CHECK(result.status == lcec::LmStatus::invalid_input);
    CHECK(contains(result.reason, "T_initial"));
  }
  SUBCASE("NaN in a point, a pixel or a factor, with and without distortion") {
    for (const bool distorted : {false, true}) {
      for (const int where : {0, 1, 2}) {
        CAPTURE(distorted);
        CAPTURE(where);
        const lcec::PinholeCamera<S> cam = make_camera<S>(distorted);
        Scene scene = make_scene(rng, camera_d, T_true, 30, 0.0);
        std::vector<S> factors(30, S(2));
        const double nan = std::numeric_limits<double>::quiet_NaN();
        if (where == 0) scene.points_lidar[7].y() = nan;
        if (where == 1) scene.pixels[8].x() = nan;
        if (where == 2) factors[9] = static_cast<S>(nan);
        const CastScene<S> data = cast_scene<S>(scene);
        const lcec::ReprojectionTerm term(cam, data.points_lidar, data.pixels, lcec::CauchyLoss{}, factors);
        const auto result = refine<S>(T_initial, term);
        CHECK(result.status == lcec::LmStatus::invalid_input);
        CHECK(contains(result.reason, "not finite"));
      }
    }
  }
}

TEST_CASE("ReprojectionTerm and LmOptions: bad arguments are named") {
  const lcec::PinholeCamerad camera = make_camera<double>(false);
  const std::vector<Eigen::Vector3d> points(3, Eigen::Vector3d(0, 0, 5));
  const std::vector<Eigen::Vector2d> pixels(2, Eigen::Vector2d(1, 1));
  const std::vector<double> factors(2, 1.0);
  CHECK(contains(message_of<lcec::InvalidArgument>([&] { lcec::ReprojectionTerm term(camera, points, pixels); }), "pixels has 2"));
  const std::vector<Eigen::Vector2d> pixels3(3, Eigen::Vector2d(1, 1));
  CHECK(contains(message_of<lcec::InvalidArgument>(
                     [&] { lcec::ReprojectionTerm term(camera, points, pixels3, lcec::SquaredLoss{}, factors); }),
                 "loss_factors"));
  CHECK(contains(message_of<lcec::InvalidArgument>(
                     [&] { lcec::ReprojectionTerm term(camera, points, pixels3, lcec::CauchyLoss{0.0}); }),
                 "CauchyLoss::c"));
  const lcec::ReprojectionTerm term(camera, points, pixels3);
  CHECK(contains(message_of<lcec::InvalidArgument>([&] {
                   lcec::LmOptions options;
                   options.initial_damping = 0;
                   lcec::refine_pose(lcec::Isometry3d::Identity(), term, options);
                 }),
                 "LmOptions::initial_damping"));
  CHECK(contains(message_of<lcec::InvalidArgument>([] {
                   lcec::LmOptions options;
                   options.max_iterations = -1;
                   options.validate();
                 }),
                 "LmOptions::max_iterations"));
}

TEST_CASE("refine_pose: max_iterations stops early with a usable, cost-lowering result") {
  lcec::Random rng(6001);
  const lcec::Isometry3d T_true = truth_pose();
  const lcec::PinholeCamerad camera = make_camera<double>(false);
  const Scene scene = make_scene(rng, camera, T_true, 100, 0.5);
  const lcec::ReprojectionTerm term(camera, scene.points_lidar, scene.pixels);
  lcec::LmOptions options;
  options.max_iterations = 1;
  const auto result = refine<double>(perturbed(T_true, rng, 10 * kDeg, 1.0), term, options);
  CHECK(result.status == lcec::LmStatus::max_iterations);
  CHECK(result.ok());
  CHECK(result.iterations == 1);
  CHECK(result.final_cost < result.initial_cost);
}

TEST_CASE("refine_pose: the joint solve over several terms equals the solve over one term holding all points") {
  lcec::Random rng(7001);
  const lcec::Isometry3d T_true = truth_pose();
  const lcec::PinholeCamerad camera = make_camera<double>(true);
  std::vector<Scene> scenes;
  Scene all;
  for (int s = 0; s < 5; ++s) {
    scenes.push_back(make_scene(rng, camera, T_true, 80, 1.0, 0.1));
    all.points_lidar.insert(all.points_lidar.end(), scenes.back().points_lidar.begin(), scenes.back().points_lidar.end());
    all.pixels.insert(all.pixels.end(), scenes.back().pixels.begin(), scenes.back().pixels.end());
  }
  const lcec::Isometry3d T_initial = perturbed(T_true, rng, 2 * kDeg, 0.1);
  const lcec::CauchyLoss loss{2.0};
  using Term = lcec::ReprojectionTerm<double, lcec::PinholeCamerad, lcec::CauchyLoss>;
  std::vector<Term> per_scene;
  for (const Scene& scene : scenes) per_scene.emplace_back(camera, scene.points_lidar, scene.pixels, loss);
  const Term joint(camera, all.points_lidar, all.pixels, loss);

  const auto r_vector = refine<double>(T_initial, per_scene);
  const auto r_joint = refine<double>(T_initial, joint);
  REQUIRE(r_vector.status == lcec::LmStatus::converged);
  REQUIRE(r_joint.status == lcec::LmStatus::converged);
  const auto [rotation_difference, translation_difference] = pose_error(r_vector.T_refined, r_joint.T_refined.cast<double>());
  CHECK(rotation_difference <= 1e-9);
  CHECK(translation_difference <= 1e-9);
  CHECK(std::abs(r_vector.final_cost - r_joint.final_cost) <= 1e-9 * r_joint.final_cost);
  CHECK(r_vector.residuals_used == r_joint.residuals_used);
  CHECK(relative_difference(r_vector.covariance, r_joint.covariance) <= 1e-6);
  const auto [rotation_error, translation_error] = pose_error(r_joint.T_refined, T_true);
  CHECK(rotation_error < 0.05 * kDeg);
  CHECK(translation_error < 0.02);

  SUBCASE("a tuple of different term types sums each term in order") {
    const lcec::ReprojectionTerm extra(camera, scenes[0].points_lidar, scenes[0].pixels);  // squared loss
    const auto sum = lcec::sum_of_terms(std::cref(per_scene), extra);
    Mat6<double> JtWJ = Mat6<double>::Zero(), JtWJ_parts = Mat6<double>::Zero();
    Vec6<double> JtWr = Vec6<double>::Zero(), JtWr_parts = Vec6<double>::Zero();
    double cost = 0, cost_parts = 0;
    int count = 0, count_parts = 0;
    sum.accumulate(T_initial, JtWJ, JtWr, cost, count);
    for (const Term& term : per_scene) term.accumulate(T_initial, JtWJ_parts, JtWr_parts, cost_parts, count_parts);
    extra.accumulate(T_initial, JtWJ_parts, JtWr_parts, cost_parts, count_parts);
    CHECK(JtWJ == JtWJ_parts);  // same order of additions: bit-identical
    CHECK(JtWr == JtWr_parts);
    CHECK(cost == cost_parts);
    CHECK(count == count_parts);
    CHECK(sum.cost(T_initial) == doctest::Approx(cost).epsilon(1e-12));
    // a std::tuple works as well as SumOfTerms, with the same result
    const auto r_sum = refine<double>(T_initial, sum);
    const auto r_tuple = refine<double>(T_initial, std::make_tuple(std::cref(per_scene), extra));
    CHECK(r_sum.status == lcec::LmStatus::converged);
    CHECK(r_sum.T_refined.matrix() == r_tuple.T_refined.matrix());
    CHECK(r_sum.residuals_used == r_joint.residuals_used + 160);
  }
}
