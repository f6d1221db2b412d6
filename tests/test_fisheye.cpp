#include "lcec/core/fisheye.hpp"

#include <doctest/doctest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <limits>
#include <vector>

#include "lcec/core/camera.hpp"
#include "lcec/core/image.hpp"
#include "lcec/core/random.hpp"
#include "lcec/pose/pnp_ransac.hpp"
#include "lcec/projection/layout.hpp"
#include "lcec/projection/pinhole_view.hpp"
#include "test_helpers.hpp"

using lcec::test::contains;
using lcec::test::message_of;
using lcec::test::tolerance;

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = kPi / 180.0;

template <class S>
lcec::KannalaBrandtCoefficients<S> lens_coefficients() {
  lcec::KannalaBrandtCoefficients<S> k;
  k.k1 = S(-0.02);
  k.k2 = S(0.003);
  k.k3 = S(-0.0004);
  k.k4 = S(0.00002);
  return k;
}

// A 190 degree lens on a 1280x1024 sensor: its image circle (~538 px) is cut off at the top
// and bottom, not at the sides.
template <class S>
lcec::KannalaBrandtCamera<S> fisheye_190(S fx = S(340), S fy = S(338)) {
  return lcec::KannalaBrandtCamera<S>(fx, fy, S(639.2), S(511.7), 1280, 1024, lens_coefficients<S>(), S(95));
}

lcec::PinholeCamerad distorted_pinhole() {
  lcec::RadTanDistortion<double> d;
  d.k1 = -0.12;
  d.k2 = 0.03;
  d.p1 = 4e-4;
  d.p2 = -3e-4;
  return lcec::PinholeCamerad(1060, 1060, 962.3, 641.7, 1920, 1280, d);
}

// The camera-frame point at `range` metres whose ray is `theta` from the optical axis, at azimuth phi.
Eigen::Vector3d point_at(double theta, double phi, double range) {
  return range * Eigen::Vector3d(std::sin(theta) * std::cos(phi), std::sin(theta) * std::sin(phi), std::cos(theta));
}

// theta with theta_d(theta) = rho_d on [0, hi], by plain bisection: independent of the
// model's own Newton inversion.
double theta_of(const lcec::KannalaBrandtCoefficients<double>& k, double rho_d, double hi) {
  double lo = 0;
  for (int i = 0; i < 200; ++i) {
    const double mid = 0.5 * (lo + hi);
    (k.theta_d(mid) < rho_d ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

// d uv / d p of the double model by central differences with step h (metres).
Eigen::Matrix<double, 2, 3> numeric_jacobian(const lcec::KannalaBrandtCamerad& camera, const Eigen::Vector3d& p, double h) {
  Eigen::Matrix<double, 2, 3> J = Eigen::Matrix<double, 2, 3>::Zero();
  for (int k = 0; k < 3; ++k) {
    Eigen::Vector3d plus = p, minus = p;
    plus[k] += h;
    minus[k] -= h;
    Eigen::Vector2d up = Eigen::Vector2d::Zero(), um = Eigen::Vector2d::Zero();
    REQUIRE(camera.project(plus, up));
    REQUIRE(camera.project(minus, um));
    J.col(k) = (up - um) / (2 * h);
  }
  return J;
}

// Checks every pixel of the view against its brute-force twin source.project(view ray) and
// the view's geometry; returns the view for case-specific checks.
template <class Camera>
lcec::PinholeView<double> checked_view(const Camera& source, const lcec::PinholeViewOptions& options) {
  const lcec::PinholeView<double> view = lcec::make_pinhole_view(source, options);
  const auto& camera = view.camera;
  CHECK_FALSE(camera.has_distortion());
  CHECK(view.source_width == source.width());
  CHECK(view.source_height == source.height());
  REQUIRE(view.source_pixel.width() == camera.width());
  REQUIRE(view.source_pixel.height() == camera.height());
  // The view keeps the source's resolution on the axis.
  const Eigen::Vector2d focal = lcec::detail::axis_focal_lengths(source, "test");
  CHECK(camera.fx() == focal.x());
  CHECK(camera.fy() == focal.y());
  // No border ray is farther than max_fov_deg / 2 from the axis.
  const double half_fov = 0.5 * options.max_fov_deg * kDeg + 1e-12;
  CHECK(std::atan((camera.cx() + 0.5) / camera.fx()) <= half_fov);
  CHECK(std::atan((camera.width() - 0.5 - camera.cx()) / camera.fx()) <= half_fov);
  CHECK(std::atan((camera.cy() + 0.5) / camera.fy()) <= half_fov);
  CHECK(std::atan((camera.height() - 0.5 - camera.cy()) / camera.fy()) <= half_fov);
  CHECK(lcec::camera_horizontal_fov_deg(camera) <= options.max_fov_deg + 1e-9);

  // The stored pixel is a float: equal to the twin to float precision (~1e-4 px at 2000 px).
  double worst = 0;
  int unmapped = 0, disagreements = 0, outside = 0;
  for (int v = 0; v < camera.height(); ++v) {
    for (int u = 0; u < camera.width(); ++u) {
      const lcec::SourcePixel stored = view.source_pixel(u, v);
      Eigen::Vector2d twin = Eigen::Vector2d::Zero();
      const Eigen::Vector3d ray = camera.unproject(Eigen::Vector2d(static_cast<double>(u), static_cast<double>(v)));
      const bool imaged = source.project(ray, twin) && source.in_image(twin);
      if (!imaged) {
        ++unmapped;
        if (!std::isnan(stored.u) || !std::isnan(stored.v)) ++disagreements;
        continue;
      }
      if (std::isnan(stored.u) || std::isnan(stored.v)) {
        ++disagreements;
        continue;
      }
      worst = std::max(worst, (Eigen::Vector2d(stored.u, stored.v) - twin).norm());
      if (!(stored.u >= -0.5f && stored.v >= -0.5f && stored.u <= static_cast<float>(source.width()) - 0.5f &&
            stored.v <= static_cast<float>(source.height()) - 0.5f)) {
        ++outside;
      }
    }
  }
  CHECK(disagreements == 0);
  CHECK(outside == 0);
  CHECK(worst < 1e-3);
  // The view is the largest rectangle the source images: every one of its pixels sees the source.
  CHECK(unmapped == 0);
  return view;
}

}  // namespace

TEST_CASE_TEMPLATE("Kannala-Brandt Jacobian against central differences: near the axis, across the field, beyond 90 degrees", S, float,
                   double) {
  // Differences of the double model; the analytic Jacobian of the S model must agree.
  const auto camera_d = fisheye_190<double>();
  const auto camera = fisheye_190<S>();
  lcec::Random rng(11);
  struct Band {
    double lo, hi;  // theta, radians
    bool log_uniform;
  };
  // 1e-6..1e-2 rad and up to 0.1 rad (the series branches), the field to 80 deg, and 80..94.9
  // deg (z <= 0 past 90 deg; the steps stay inside the 95 deg limit).
  const Band bands[] = {{1e-6, 1e-2, true}, {1e-2, 0.1, false}, {0, 80 * kDeg, false}, {80 * kDeg, 94.9 * kDeg, false}};
  double worst = 0;
  for (const Band& band : bands) {
    for (int i = 0; i < 300; ++i) {
      const double theta = band.log_uniform ? std::exp(rng.uniform(std::log(band.lo), std::log(band.hi))) : rng.uniform(band.lo, band.hi);
      const double phi = rng.uniform(-kPi, kPi);
      const double range = rng.uniform(0.5, 20);
      const Eigen::Vector3d p = point_at(theta, phi, range);
      const Eigen::Matrix<double, 2, 3> J_numeric = numeric_jacobian(camera_d, p, 1e-6 * range);
      using Vec2 = Eigen::Matrix<S, 2, 1>;
      Vec2 uv = Vec2::Zero(), uv_plain = Vec2::Zero();
      Eigen::Matrix<S, 2, 3> J = Eigen::Matrix<S, 2, 3>::Zero();
      REQUIRE(camera.project(p.cast<S>(), uv, J));
      REQUIRE(camera.project(p.cast<S>(), uv_plain));
      CHECK(uv == uv_plain);  // both overloads compute the pixel the same way
      Eigen::Vector2d uv_d = Eigen::Vector2d::Zero();
      REQUIRE(camera_d.project(p, uv_d));
      LCEC_CHECK_NEAR(uv.template cast<double>(), uv_d, tolerance<S>(2e-3, 1e-9));
      const double scale = J_numeric.cwiseAbs().maxCoeff();
      const double error = (J.template cast<double>() - J_numeric).cwiseAbs().maxCoeff() / scale;
      CAPTURE(theta);
      CHECK(error < tolerance<S>(1e-5, 1e-8));
      worst = std::max(worst, error);
    }
  }
  // On the axis itself: d uv / dp = [fx / z, 0, 0; 0, fy / z, 0].
  Eigen::Matrix<S, 2, 1> uv = Eigen::Matrix<S, 2, 1>::Zero();
  Eigen::Matrix<S, 2, 3> J = Eigen::Matrix<S, 2, 3>::Zero();
  REQUIRE(camera.project(Eigen::Matrix<S, 3, 1>(0, 0, 2), uv, J));
  Eigen::Matrix<double, 2, 3> J_axis;
  J_axis << 170, 0, 0, 0, 169, 0;
  LCEC_CHECK_NEAR(J.template cast<double>(), J_axis, tolerance<S>(1e-4, 1e-12));
  MESSAGE("worst relative Jacobian error: " << worst);
}

TEST_CASE("Kannala-Brandt unproject inverts project over a 190 degree field; the image circle's limits") {
  const auto camera = fisheye_190<double>();
  CHECK(camera.max_incidence() == doctest::Approx(95 * kDeg).epsilon(1e-15));
  lcec::Random rng(5);
  double worst_ray = 0, worst_pixel = 0;
  for (int i = 0; i < 5000; ++i) {
    // i = 0: the axis, i = 1: the limit itself.
    const double theta = i == 0 ? 0.0 : i == 1 ? camera.max_incidence() : rng.uniform(0, 95) * kDeg;
    const Eigen::Vector3d p = point_at(theta, rng.uniform(-kPi, kPi), rng.uniform(0.01, 50));
    Eigen::Vector2d uv = Eigen::Vector2d::Zero();
    REQUIRE(camera.project(p, uv));
    const Eigen::Vector3d ray = camera.unproject(uv);
    REQUIRE(ray.allFinite());
    worst_ray = std::max(worst_ray, (ray - p.normalized()).norm());
    // and back: the ray's pixel is uv
    Eigen::Vector2d back = Eigen::Vector2d::Zero();
    REQUIRE(camera.project(ray, back));
    worst_pixel = std::max(worst_pixel, (back - uv).norm());
  }
  CHECK(worst_ray < 1e-12);
  CHECK(worst_pixel < 1e-9);

  CHECK(camera.unproject(Eigen::Vector2d(camera.cx(), camera.cy())) == Eigen::Vector3d(0, 0, 1));
  // The image circle of 95 deg: radius theta_d(95 deg) in normalised units.
  const double rho_max = lens_coefficients<double>().theta_d(95 * kDeg);
  const Eigen::Vector3d on_circle = camera.unproject(Eigen::Vector2d(camera.cx() + camera.fx() * rho_max * (1 - 1e-12), camera.cy()));
  REQUIRE(on_circle.allFinite());
  CHECK(std::atan2(on_circle.x(), on_circle.z()) == doctest::Approx(95 * kDeg).epsilon(1e-9));
  CHECK(camera.unproject(Eigen::Vector2d(camera.cx() + camera.fx() * rho_max * (1 + 1e-9), camera.cy())).array().isNaN().all());
  CHECK(camera.unproject(Eigen::Vector2d(camera.cx(), camera.cy() + camera.fy() * rho_max * (1 + 1e-9))).array().isNaN().all());
  CHECK(camera.unproject(Eigen::Vector2d(0, 0)).array().isNaN().all());  // the corners lie outside the circle

  // Not imaged: beyond 95 deg, straight behind, at the centre, closer than kMinRange. uv untouched.
  const Eigen::Vector3d not_imaged[] = {point_at(95.01 * kDeg, 0.3, 2), Eigen::Vector3d(0, 0, -1), Eigen::Vector3d::Zero(),
                                        Eigen::Vector3d(0, 0, 5e-4)};
  for (const Eigen::Vector3d& p : not_imaged) {
    Eigen::Vector2d uv(-7, -7);
    Eigen::Matrix<double, 2, 3> J = Eigen::Matrix<double, 2, 3>::Zero();
    CHECK_FALSE(camera.project(p, uv));
    CHECK_FALSE(camera.project(p, uv, J));
    CHECK(uv == Eigen::Vector2d(-7, -7));
  }
}

TEST_CASE("with k = 0 the model is the equidistant projection r = f theta, and a pinhole to first order on the axis") {
  const lcec::KannalaBrandtCamerad camera(400, 380, 639.2, 511.7, 1280, 1024, {}, 179);
  for (const double theta_deg : {1e-4, 10.0, 45.0, 89.9, 90.0, 120.0, 170.0}) {
    for (const double phi : {0.0, 0.7, 2.0, -2.9}) {
      const double theta = theta_deg * kDeg;
      Eigen::Vector2d uv = Eigen::Vector2d::Zero();
      REQUIRE(camera.project(point_at(theta, phi, 3), uv));
      CAPTURE(theta_deg);
      LCEC_CHECK_NEAR(uv, Eigen::Vector2d(639.2 + 400 * theta * std::cos(phi), 511.7 + 380 * theta * std::sin(phi)), 1e-9);
    }
  }
  // Near the axis a pinhole with the same K: equal Jacobians on it, pixels apart by
  // f (tan theta - theta) ~ f theta^3 / 3 off it.
  const lcec::PinholeCamerad pinhole(400, 380, 639.2, 511.7, 1280, 1024);
  for (const double z : {0.5, 1.0, 7.0}) {
    Eigen::Vector2d uv_kb = Eigen::Vector2d::Zero(), uv_pinhole = Eigen::Vector2d::Zero();
    Eigen::Matrix<double, 2, 3> J_kb = Eigen::Matrix<double, 2, 3>::Zero(), J_pinhole = Eigen::Matrix<double, 2, 3>::Zero();
    REQUIRE(camera.project(Eigen::Vector3d(0, 0, z), uv_kb, J_kb));
    REQUIRE(pinhole.project(Eigen::Vector3d(0, 0, z), uv_pinhole, J_pinhole));
    CHECK(uv_kb == uv_pinhole);
    LCEC_CHECK_NEAR(J_kb, J_pinhole, 1e-12);
  }
  const double theta = 1e-3;
  Eigen::Vector2d uv_kb = Eigen::Vector2d::Zero(), uv_pinhole = Eigen::Vector2d::Zero();
  REQUIRE(camera.project(point_at(theta, 0, 5), uv_kb));
  REQUIRE(pinhole.project(point_at(theta, 0, 5), uv_pinhole));
  CHECK((uv_pinhole - uv_kb).norm() == doctest::Approx(400 * (std::tan(theta) - theta)).epsilon(1e-4));
}

TEST_CASE("Kannala-Brandt bad parameters throw InvalidArgument naming the problem") {
  using Camera = lcec::KannalaBrandtCamerad;
  const auto k = lens_coefficients<double>();
  const double nan = std::numeric_limits<double>::quiet_NaN(), inf = std::numeric_limits<double>::infinity();
  CHECK_THROWS_WITH_AS(Camera(0, 338, 639.2, 511.7, 1280, 1024, k, 95), doctest::Contains("fx must be"), lcec::InvalidArgument);
  CHECK_THROWS_WITH_AS(Camera(nan, 338, 639.2, 511.7, 1280, 1024, k, 95), doctest::Contains("fx must be"), lcec::InvalidArgument);
  CHECK_THROWS_WITH_AS(Camera(340, -1, 639.2, 511.7, 1280, 1024, k, 95), doctest::Contains("fy must be"), lcec::InvalidArgument);
  CHECK_THROWS_WITH_AS(Camera(340, 338, inf, 511.7, 1280, 1024, k, 95), doctest::Contains("cx must be"), lcec::InvalidArgument);
  CHECK_THROWS_WITH_AS(Camera(340, 338, 639.2, 511.7, 1280, 0, k, 95), doctest::Contains("image size"), lcec::InvalidArgument);
  auto bad = k;
  bad.k1 = nan;
  CHECK_THROWS_WITH_AS(Camera(340, 338, 639.2, 511.7, 1280, 1024, bad, 95), doctest::Contains("k1 must be finite"), lcec::InvalidArgument);
  bad = k;
  bad.k4 = inf;
  CHECK_THROWS_WITH_AS(Camera(340, 338, 639.2, 511.7, 1280, 1024, bad, 95), doctest::Contains("k4 must be finite"), lcec::InvalidArgument);
  for (const double max_incidence_deg : {180.0, 200.0, -1.0, nan, inf}) {
    CAPTURE(max_incidence_deg);
    CHECK_THROWS_WITH_AS(Camera(340, 338, 639.2, 511.7, 1280, 1024, k, max_incidence_deg), doctest::Contains("max_incidence_deg"),
                         lcec::InvalidArgument);
  }
  CHECK(Camera(340, 338, 639.2, 511.7, 1280, 1024, k, 179.9).max_incidence() == doctest::Approx(179.9 * kDeg));

  // k1 = -0.3: theta_d = theta (1 - 0.3 theta^2) peaks at theta = 1 / sqrt(0.9) = 60.39 deg.
  lcec::KannalaBrandtCoefficients<double> folding;
  folding.k1 = -0.3;
  const std::string inside_limit = message_of<lcec::InvalidArgument>([&] { Camera(340, 338, 639.2, 511.7, 1280, 1024, folding, 95); });
  CHECK(contains(inside_limit, "stops increasing at theta = 60.4"));
  CHECK(contains(inside_limit, "inside max_incidence_deg"));
  // Without a limit the image's corners (2.4 rad of theta_d) lie beyond the fold.
  const std::string inside_image = message_of<lcec::InvalidArgument>([&] { Camera(340, 338, 639.2, 511.7, 1280, 1024, folding, 0); });
  CHECK(contains(inside_image, "stops increasing"));
  CHECK(contains(inside_image, "inside the image"));
  // A limit short of the fold is a valid lens.
  CHECK(Camera(340, 338, 639.2, 511.7, 1280, 1024, folding, 60).max_incidence() == doctest::Approx(60 * kDeg));

  CHECK_THROWS_WITH_AS(fisheye_190<double>().resized(0, 10), doctest::Contains("size must be positive"), lcec::InvalidArgument);
}

TEST_CASE("Kannala-Brandt resized and with_focal_scale keep the pixel-centre convention; the limit from the image corners") {
  const auto camera = fisheye_190<double>();
  const auto half = camera.resized(640, 512);
  CHECK(half.width() == 640);
  CHECK(half.height() == 512);
  CHECK(half.max_incidence() == camera.max_incidence());
  const auto odd = camera.resized(1000, 700);  // unequal factors per axis
  const auto longer = camera.with_focal_scale(1.1);
  CHECK(longer.fx() == doctest::Approx(374));
  CHECK(longer.fy() == doctest::Approx(371.8));
  CHECK(longer.cx() == camera.cx());
  CHECK(longer.cy() == camera.cy());
  CHECK(longer.max_incidence_deg() == 95);
  lcec::Random rng(9);
  for (int i = 0; i < 200; ++i) {
    const Eigen::Vector3d p = point_at(rng.uniform(0, 94) * kDeg, rng.uniform(-kPi, kPi), rng.uniform(1, 30));
    Eigen::Vector2d uv = Eigen::Vector2d::Zero(), uv_half = uv, uv_odd = uv, uv_longer = uv;
    REQUIRE(camera.project(p, uv));
    REQUIRE(half.project(p, uv_half));
    REQUIRE(odd.project(p, uv_odd));
    REQUIRE(longer.project(p, uv_longer));
    // resize_area's pixel centres: u' + 0.5 = (u + 0.5) s
    LCEC_CHECK_NEAR(uv_half, Eigen::Vector2d((uv.array() + 0.5) * 0.5 - 0.5), 1e-9);
    LCEC_CHECK_NEAR(uv_odd, Eigen::Vector2d((uv.x() + 0.5) * 1000.0 / 1280.0 - 0.5, (uv.y() + 0.5) * 700.0 / 1024.0 - 0.5), 1e-9);
    const Eigen::Vector2d centre(camera.cx(), camera.cy());
    LCEC_CHECK_NEAR(uv_longer, Eigen::Vector2d(centre + 1.1 * (uv - centre)), 1e-9);
  }

  // max_incidence_deg = 0: the farthest corner's angle, found in 0.05 deg steps (never short of it).
  const lcec::KannalaBrandtCamerad derived(500, 498, 639.2, 511.7, 1280, 1024, lens_coefficients<double>(), 0);
  const auto corner_theta = [](const lcec::KannalaBrandtCamerad& c) {
    double rho_d = 0;
    for (const double u : {-0.5, c.width() - 0.5}) {
      for (const double v : {-0.5, c.height() - 0.5}) rho_d = std::max(rho_d, std::hypot((u - c.cx()) / c.fx(), (v - c.cy()) / c.fy()));
    }
    return theta_of(c.coefficients(), rho_d, kPi);
  };
  CHECK(derived.max_incidence() >= corner_theta(derived));
  CHECK(derived.max_incidence() < corner_theta(derived) + 0.05 * kDeg);
  CHECK(derived.unproject(Eigen::Vector2d(1279.5, -0.5)).allFinite());  // the farthest corner
  // It follows the new corners when the focal length changes.
  const auto derived_longer = derived.with_focal_scale(1.25);
  CHECK(derived_longer.max_incidence() < derived.max_incidence());
  CHECK(derived_longer.max_incidence() >= corner_theta(derived_longer));
  CHECK(derived_longer.max_incidence() < corner_theta(derived_longer) + 0.05 * kDeg);
}

TEST_CASE("camera model traits, and the focal lengths on the optical axis") {
  static_assert(lcec::is_camera_model_v<lcec::KannalaBrandtCamerad>);
  static_assert(lcec::is_camera_model_v<lcec::KannalaBrandtCameraf>);
  static_assert(lcec::has_focal_scale_v<lcec::KannalaBrandtCamerad>);
  static_assert(lcec::has_focal_scale_v<lcec::KannalaBrandtCameraf>);
  static_assert(lcec::has_focal_scale_v<lcec::PinholeCamerad>);
  static_assert(!lcec::has_focal_scale_v<int>);
  static_assert(lcec::detail::is_pinhole_camera<lcec::PinholeCameraf>::value);
  static_assert(!lcec::detail::is_pinhole_camera<lcec::KannalaBrandtCamerad>::value);

  CHECK(lcec::detail::axis_focal_lengths(distorted_pinhole(), "test") == Eigen::Vector2d(1060, 1060));
  lcec::RadTanDistortion<double> d;
  d.k1 = -0.3;
  d.p1 = 2e-3;  // tangential terms vanish on the axis too
  d.p2 = -1e-3;
  d.k3 = 0.1;
  CHECK(lcec::detail::axis_focal_lengths(lcec::PinholeCamerad(700, 710, 600, 170, 1242, 375, d), "test") == Eigen::Vector2d(700, 710));
  CHECK(lcec::detail::axis_focal_lengths(fisheye_190<double>(), "test") == Eigen::Vector2d(340, 338));
  CHECK(lcec::detail::axis_focal_lengths(fisheye_190<float>(), "test") == Eigen::Vector2f(340, 338));
}

TEST_CASE("pinhole view: every pixel samples where the source camera sees its ray") {
  lcec::PinholeViewOptions options;
  options.max_fov_deg = 120;
  SUBCASE("fisheye, the view capped by max_fov_deg") {
    const auto view = checked_view(fisheye_190<double>(), options);
    // 60 deg either way of the axis fits inside the image: the view is the full 120 x 120 deg.
    CHECK(view.camera.width() == static_cast<int>(std::floor(2 * std::tan(60 * kDeg) * 340)));
    CHECK(view.camera.height() == static_cast<int>(std::floor(2 * std::tan(60 * kDeg) * 338)));
  }
  SUBCASE("fisheye, the view limited by the image") {
    // f = 600: the image's top and bottom are ~50 deg off the axis, short of the 60 deg cap.
    const auto view = checked_view(fisheye_190<double>(600, 598), options);
    CHECK(std::atan((view.camera.cy() + 0.5) / view.camera.fy()) < 52 * kDeg);
    CHECK(view.camera.height() < view.camera.width());
  }
  SUBCASE("fisheye, a narrow view") {
    options.max_fov_deg = 40;
    checked_view(fisheye_190<double>(), options);
  }
  SUBCASE("distorted pinhole") {
    const auto source = distorted_pinhole();
    const auto view = checked_view(source, options);
    // Barrel distortion (k1 < 0): the undistorted image is wider than the sensor.
    CHECK(view.camera.width() > source.width());
  }
  SUBCASE("pincushion pinhole: the rectangle shrinks until its corners are imaged") {
    // k1 > 0 pushes the corners of the half-axes' rectangle out of the image.
    lcec::RadTanDistortion<double> d;
    d.k1 = 0.15;
    const lcec::PinholeCamerad source(1000, 1000, 640, 400, 1280, 800, d);
    const auto view = checked_view(source, options);
    Eigen::Vector2d corner = Eigen::Vector2d::Zero();
    REQUIRE(source.project(view.camera.unproject(Eigen::Vector2d(-0.5, -0.5)), corner));
    CHECK(source.in_image(corner));
    CHECK(view.camera.width() < source.width());
  }
  SUBCASE("undistorted pinhole: the view is the image itself") {
    const lcec::PinholeCamerad source(1060, 1060, 962.3, 641.7, 1920, 1280);
    const auto view = checked_view(source, options);
    CHECK(view.camera.width() >= 1919);
    CHECK(view.camera.width() <= 1920);
    CHECK(view.camera.height() >= 1279);
    CHECK(view.camera.height() <= 1280);
    CHECK(view.camera.cx() == doctest::Approx(962.3).epsilon(1e-9));
    CHECK(view.camera.cy() == doctest::Approx(641.7).epsilon(1e-9));
    double worst = 0;
    for (int v = 0; v < view.camera.height(); v += 7) {
      for (int u = 0; u < view.camera.width(); u += 7) {
        const lcec::SourcePixel s = view.source_pixel(u, v);
        worst = std::max(worst, std::hypot(static_cast<double>(s.u) - u, static_cast<double>(s.v) - v));
      }
    }
    CHECK(worst < 1e-3);  // the identity map, to float precision
  }
}

TEST_CASE("pinhole view options and sources without a view") {
  for (const double fov : {0.0, -5.0, 170.5, 180.0, std::numeric_limits<double>::quiet_NaN()}) {
    CAPTURE(fov);
    lcec::PinholeViewOptions options;
    options.max_fov_deg = fov;
    CHECK_THROWS_WITH_AS(options.validate(), doctest::Contains("max_fov_deg must be in (0, 170]"), lcec::InvalidArgument);
    CHECK_THROWS_WITH_AS(lcec::make_pinhole_view(fisheye_190<double>(), options), doctest::Contains("max_fov_deg"), lcec::InvalidArgument);
  }
  lcec::PinholeViewOptions widest;
  widest.max_fov_deg = 170;
  CHECK_NOTHROW(widest.validate());

  // The optical axis is imaged left of the image.
  const lcec::KannalaBrandtCamerad off_image(340, 338, -50, 511.7, 1280, 1024, lens_coefficients<double>(), 95);
  CHECK_THROWS_WITH_AS(lcec::make_pinhole_view(off_image), doctest::Contains("does not image its optical axis inside its image"),
                       lcec::InvalidArgument);
  lcec::PinholeViewOptions tiny;
  tiny.max_fov_deg = 0.5;  // 2 tan(0.25 deg) 340 = 3 px
  CHECK_THROWS_WITH_AS(lcec::make_pinhole_view(fisheye_190<double>(), tiny), doctest::Contains("less than 8x8"), lcec::InvalidArgument);
}

TEST_CASE("resample is bilinear: exact for a source image affine in (u, v)") {
  const auto source = fisheye_190<double>();
  const auto view = lcec::make_pinhole_view(source);
  // r and g: sawtooths of 16 grey levels per pixel (affine within each 16 px period), steep
  // enough that a wrong interpolation weight shows; b = (u + 2 v) / 15, affine over the whole
  // image.
  const auto colour = [](double u, double v) { return Eigen::Vector3d(16 * std::fmod(u, 16), 16 * std::fmod(v, 16), (u + 2 * v) / 15); };
  lcec::Image<lcec::Rgb8> image(source.width(), source.height());
  for (int v = 0; v < image.height(); ++v) {
    for (int u = 0; u < image.width(); ++u) {
      const Eigen::Vector3d c = colour(u, v);
      image(u, v) = lcec::Rgb8{static_cast<std::uint8_t>(std::lround(c.x())), static_cast<std::uint8_t>(std::lround(c.y())),
                               static_cast<std::uint8_t>(std::lround(c.z()))};
    }
  }
  const lcec::Image<lcec::Rgb8> out = lcec::resample(image, view);
  REQUIRE(out.width() == view.camera.width());
  REQUIRE(out.height() == view.camera.height());
  double worst_steep = 0, worst_b = 0;
  int steep_samples = 0;
  for (int v = 0; v < out.height(); ++v) {
    for (int u = 0; u < out.width(); ++u) {
      const lcec::SourcePixel s = view.source_pixel(u, v);
      REQUIRE_FALSE(std::isnan(s.u));
      // Source pixels in the half-pixel border are sampled at the border pixel.
      const double x = std::clamp(static_cast<double>(s.u), 0.0, source.width() - 1.0);
      const double y = std::clamp(static_cast<double>(s.v), 0.0, source.height() - 1.0);
      const Eigen::Vector3d expected = colour(x, y);
      const lcec::Rgb8 p = out(u, v);
      worst_b = std::max(worst_b, std::abs(p.b - expected.z()));
      // Only where the taps floor(x) and floor(x) + 1 lie in one period of the sawtooth.
      if (static_cast<int>(x) % 16 <= 14) {
        worst_steep = std::max(worst_steep, std::abs(p.r - expected.x()));
        ++steep_samples;
      }
      if (static_cast<int>(y) % 16 <= 14) {
        worst_steep = std::max(worst_steep, std::abs(p.g - expected.y()));
        ++steep_samples;
      }
    }
  }
  CHECK(steep_samples > out.width() * out.height());  // of 2 per pixel, ~15 / 16 sampled
  // The sawtooth's taps are exact integers: only the output's rounding (1/2) and float arithmetic.
  CHECK(worst_steep <= 0.501);
  // b's taps are rounded by at most 7/15 (u + 2 v is an integer), the output by 1/2.
  CHECK(worst_b <= 1.0);

  const lcec::Image<lcec::Rgb8> small(640, 512);
  const std::string message = message_of<lcec::InvalidArgument>([&] { lcec::resample(small, view); });
  CHECK(contains(message, "the image is 640x512"));
  CHECK(contains(message, "source camera is 1280x1024"));
}

TEST_CASE("horizontal field of view: beyond 180 degrees for a fisheye, 2 atan(w / 2 fx) for a pinhole") {
  // f = 410: the left and right borders (639.7 and 640.3 px from cx) are ~93 deg off the
  // axis, inside the 95 deg image circle.
  const auto wide = fisheye_190<double>(410, 408);
  const auto k = lens_coefficients<double>();
  const double analytic = (theta_of(k, 639.7 / 410, kPi) + theta_of(k, 640.3 / 410, kPi)) / kDeg;
  CHECK(analytic > 180);
  CHECK(std::abs(lcec::camera_horizontal_fov_deg(wide) - analytic) < 1e-6);
  // f = 340: the borders lie outside the image circle, so no ray sees them.
  CHECK_THROWS_WITH_AS(lcec::camera_horizontal_fov_deg(fisheye_190<double>()), doctest::Contains("no ray at the image border"),
                       lcec::InvalidArgument);

  for (const auto& pinhole : {lcec::PinholeCamerad(1060, 1060, 962.3, 641.7, 1920, 1280), distorted_pinhole()}) {
    CHECK(lcec::camera_horizontal_fov_deg(pinhole) == doctest::Approx(2 * std::atan(1920.0 / 2120.0) / kDeg).epsilon(1e-12));
  }
}

TEST_CASE("PnP RANSAC through a fisheye: the pose from rays up to 80 degrees off the axis") {
  const auto camera = fisheye_190<double>();
  lcec::Isometry3d T = lcec::Isometry3d::Identity();
  T.linear() << 0, -1, 0, 0, 0, -1, 1, 0, 0;  // LiDAR x forward -> camera z
  T.linear() = T.linear() * Eigen::AngleAxisd(0.2, Eigen::Vector3d(0.3, -0.5, 1).normalized()).toRotationMatrix();
  T.translation() = Eigen::Vector3d(0.1, -0.2, 0.3);
  lcec::Random rng(21);
  std::vector<Eigen::Vector3d> points;
  std::vector<Eigen::Vector2d> pixels;
  std::vector<char> is_inlier;
  for (int i = 0; i < 300; ++i) {
    const Eigen::Vector3d p = point_at(rng.uniform(0, 80) * kDeg, rng.uniform(-kPi, kPi), rng.uniform(2, 40));
    Eigen::Vector2d uv = Eigen::Vector2d::Zero();
    REQUIRE(camera.project(p, uv));
    REQUIRE(camera.in_image(uv));
    // Every fourth an outlier: the pixel of another ray at least 30 px away (>= 30 px on the
    // normalised plane too, which the fisheye only compresses), far beyond the 8 px threshold.
    const bool inlier = i % 4 != 0;
    if (!inlier) {
      Eigen::Vector2d other = uv;
      while ((other - uv).norm() < 30) REQUIRE(camera.project(point_at(rng.uniform(0, 80) * kDeg, rng.uniform(-kPi, kPi), 1), other));
      uv = other;
    }
    points.push_back(T.inverse() * p);
    pixels.push_back(uv);
    is_inlier.push_back(inlier ? 1 : 0);
  }
  const auto result = lcec::solve_pnp_ransac(points, pixels, camera);
  REQUIRE_MESSAGE(result.ok(), result.reason);
  CHECK(result.inlier_mask == is_inlier);
  CHECK(result.num_inliers == 225);
  // Noise-free data: the pose to rounding.
  const double rotation_error = Eigen::AngleAxisd(result.T_camera_lidar.linear().transpose() * T.linear()).angle();
  CHECK(rotation_error < 1e-9);
  CHECK((result.T_camera_lidar.translation() - T.translation()).norm() < 1e-9);
  CHECK(result.inlier_rms_px < 1e-6);

  // A pixel 92 deg off the axis has no point on the plane z = 1.
  REQUIRE(camera.project(point_at(92 * kDeg, 0.1, 5), pixels[5]));
  REQUIRE(camera.in_image(pixels[5]));
  const auto beyond = lcec::solve_pnp_ransac(points, pixels, camera);
  CHECK_FALSE(beyond.ok());
  CHECK(contains(beyond.reason, "pixel 5"));
  CHECK(contains(beyond.reason, "90 degrees"));
}
