#include "lcec/core/camera.hpp"

#include <doctest/doctest.h>

#include "lcec/core/random.hpp"
#include "test_helpers.hpp"

using lcec::test::tolerance;

namespace {

template <class S>
lcec::PinholeCamera<S> kitti_like_camera() {
  return lcec::PinholeCamera<S>(S(721.5377), S(721.5377), S(609.5593), S(172.854), 1242, 375);
}

// The unrectified KITTI cam-2 lens (calib_cam_to_cam.txt D_02): strong barrel distortion.
template <class S>
lcec::PinholeCamera<S> distorted_camera() {
  lcec::RadTanDistortion<S> d;
  d.k1 = S(-0.3691481);
  d.k2 = S(0.1968681);
  d.p1 = S(1.353473e-3);
  d.p2 = S(5.677587e-4);
  d.k3 = S(-0.06770705);
  return lcec::PinholeCamera<S>(S(959.791), S(956.9251), S(696.0217), S(224.1806), 1392, 512, d);
}

}  // namespace

TEST_CASE_TEMPLATE("pinhole projection of hand-computed points", S, float, double) {
  const auto camera = kitti_like_camera<S>();
  using Vec2 = Eigen::Matrix<S, 2, 1>;
  using Vec3 = Eigen::Matrix<S, 3, 1>;
  Vec2 uv = Vec2::Zero();
  REQUIRE(camera.project(Vec3(0, 0, 10), uv));
  LCEC_CHECK_NEAR(uv, Vec2(S(609.5593), S(172.854)), tolerance<S>(1e-4, 1e-10));
  REQUIRE(camera.project(Vec3(1, -0.5, 10), uv));
  LCEC_CHECK_NEAR(uv, Vec2(S(609.5593 + 72.15377), S(172.854 - 36.076885)), tolerance<S>(1e-3, 1e-9));
  // behind and at the camera centre: not imaged, uv untouched
  uv = Vec2(-7, -7);
  CHECK_FALSE(camera.project(Vec3(1, 1, -5), uv));
  CHECK_FALSE(camera.project(Vec3(1, 1, 0), uv));
  CHECK(uv == Vec2(-7, -7));
  // half-pixel borders
  CHECK(camera.in_image(Vec2(S(-0.5), S(-0.5))));
  CHECK_FALSE(camera.in_image(Vec2(S(-0.51), S(0))));
  CHECK(camera.in_image(Vec2(S(1241.49), S(374.49))));
  CHECK_FALSE(camera.in_image(Vec2(S(1241.5), S(10))));
}

TEST_CASE_TEMPLATE("unproject inverts project, with and without distortion", S, float, double) {
  using Vec2 = Eigen::Matrix<S, 2, 1>;
  using Vec3 = Eigen::Matrix<S, 3, 1>;
  for (const auto& camera : {kitti_like_camera<S>(), distorted_camera<S>()}) {
    lcec::Random rng(42);
    double worst = 0;
    for (int i = 0; i < 2000; ++i) {
      // Braces: a braced list is evaluated in order, a call's arguments are not.
      const Vec2 uv{static_cast<S>(rng.uniform(0, camera.width() - 1)), static_cast<S>(rng.uniform(0, camera.height() - 1))};
      const Vec3 ray = camera.unproject(uv);
      REQUIRE(ray.allFinite());
      CHECK(ray.z() == S(1));
      Vec2 back = Vec2::Zero();
      REQUIRE(camera.project(S(7.5) * ray, back));
      worst = std::max(worst, static_cast<double>((back - uv).norm()));
    }
    // float: ~1e-4 px relative precision on 1000 px coordinates
    CHECK(worst < tolerance<S>(2e-3, 1e-8));
  }
}

TEST_CASE_TEMPLATE("distortion round trip on normalised coordinates and the valid radius", S, float, double) {
  using Vec2 = Eigen::Matrix<S, 2, 1>;
  const auto camera = distorted_camera<S>();
  const auto& d = camera.distortion();
  lcec::Random rng(7);
  for (int i = 0; i < 2000; ++i) {
    const Vec2 n{static_cast<S>(rng.uniform(-0.8, 0.8)), static_cast<S>(rng.uniform(-0.8, 0.8) * 0.4)};
    Vec2 recovered;
    REQUIRE(d.undistort(d.distort(n), recovered));
    LCEC_CHECK_NEAR(recovered, n, tolerance<S>(1e-5, 1e-12));
  }
  // k1 < 0 dominates: r (1 + k1 r^2 + ...) peaks, and beyond the peak points are rejected
  // instead of folding back into the image.
  const S r_max = d.monotonic_radius();
  CHECK(r_max > S(0.9));
  CHECK(r_max < S(10));
  Eigen::Matrix<S, 3, 1> beyond(S(1.2) * r_max, 0, 1);
  Vec2 uv = Vec2::Zero();
  CHECK_FALSE(camera.project(beyond, uv));
  Eigen::Matrix<S, 3, 1> inside(S(0.5) * r_max, 0, 1);
  CHECK(camera.project(inside, uv));
}

TEST_CASE_TEMPLATE("distortion Jacobian and projection Jacobian against central differences", S, float, double) {
  // Differences in double against the double model; the float model's analytic values must agree.
  const auto camera_d = distorted_camera<double>();
  const auto camera = distorted_camera<S>();
  lcec::Random rng(3);
  for (int i = 0; i < 200; ++i) {
    const double depth = rng.uniform(2, 40);
    const Eigen::Vector3d p{rng.uniform(-0.8, 0.8) * depth, 0.4 * rng.uniform(-0.8, 0.8) * depth, depth};
    Eigen::Vector2d uv = Eigen::Vector2d::Zero();
    Eigen::Matrix<double, 2, 3> J_numeric;
    const double h = 1e-6;
    bool ok = true;
    for (int k = 0; k < 3; ++k) {
      Eigen::Vector3d plus = p, minus = p;
      plus[k] += h;
      minus[k] -= h;
      Eigen::Vector2d up = Eigen::Vector2d::Zero(), um = Eigen::Vector2d::Zero();
      ok = ok && camera_d.project(plus, up) && camera_d.project(minus, um);
      J_numeric.col(k) = (up - um) / (2 * h);
    }
    REQUIRE(ok);
    Eigen::Matrix<S, 2, 1> uv_s = Eigen::Matrix<S, 2, 1>::Zero();
    Eigen::Matrix<S, 2, 3> J = Eigen::Matrix<S, 2, 3>::Zero();
    REQUIRE(camera.project(p.cast<S>(), uv_s, J));
    REQUIRE(camera_d.project(p, uv));
    LCEC_CHECK_NEAR(uv_s.template cast<double>(), uv, tolerance<S>(1e-2, 1e-9));
    const double scale = J_numeric.cwiseAbs().maxCoeff();
    LCEC_CHECK_NEAR(J.template cast<double>() / scale, J_numeric / scale, tolerance<S>(1e-4, 1e-6));
  }
}

TEST_CASE_TEMPLATE("undistort_pixel removes lens distortion", S, float, double) {
  using Vec2 = Eigen::Matrix<S, 2, 1>;
  using Vec3 = Eigen::Matrix<S, 3, 1>;
  const auto camera = distorted_camera<S>();
  const Vec3 p(S(5), S(-1.5), S(9));
  Vec2 distorted = Vec2::Zero();
  REQUIRE(camera.project(p, distorted));
  const Vec2 ideal(camera.fx() * p.x() / p.z() + camera.cx(), camera.fy() * p.y() / p.z() + camera.cy());
  CHECK((distorted - ideal).norm() > S(5));  // the lens moves this pixel visibly
  LCEC_CHECK_NEAR(camera.undistort_pixel(distorted), ideal, tolerance<S>(2e-3, 1e-8));
}

TEST_CASE("scaled camera keeps the pixel-centre convention") {
  const auto camera = kitti_like_camera<double>();
  const auto half = camera.scaled(0.5);
  CHECK(half.width() == 621);
  CHECK(half.height() == 188);
  const Eigen::Vector3d p(3, -1, 12);
  Eigen::Vector2d full_uv = Eigen::Vector2d::Zero(), half_uv = Eigen::Vector2d::Zero();
  REQUIRE(camera.project(p, full_uv));
  REQUIRE(half.project(p, half_uv));
  // the full-resolution pixel centre x maps to (x + 0.5) / 2 - 0.5 at half resolution
  LCEC_CHECK_NEAR(half_uv, Eigen::Vector2d((full_uv.array() + 0.5) * 0.5 - 0.5), 1e-9);
  CHECK_THROWS_AS(camera.scaled(0), lcec::InvalidArgument);
}

TEST_CASE("resized camera scales each axis exactly and keeps distortion") {
  lcec::RadTanDistortion<double> d;
  d.k1 = -0.2;
  d.k2 = 0.05;
  d.p1 = 1e-3;
  const lcec::PinholeCamerad camera(1000, 990, 955, 601, 1920, 1200, d);
  const lcec::PinholeCamerad small = camera.resized(1280, 800);
  CHECK(small.width() == 1280);
  CHECK(small.height() == 800);
  CHECK(small.has_distortion());
  const Eigen::Vector3d p(1.5, -0.7, 6);
  Eigen::Vector2d full_uv = Eigen::Vector2d::Zero(), small_uv = Eigen::Vector2d::Zero();
  REQUIRE(camera.project(p, full_uv));
  REQUIRE(small.project(p, small_uv));
  // resize_area's pixel-centre mapping: u' + 0.5 = (u + 0.5) * 1280 / 1920, v likewise with 800 / 1200
  LCEC_CHECK_NEAR(small_uv, Eigen::Vector2d((full_uv.x() + 0.5) * 1280.0 / 1920.0 - 0.5, (full_uv.y() + 0.5) * 800.0 / 1200.0 - 0.5), 1e-9);
  // unequal factors: 1242x375 -> 1000x302 scales x by 1000/1242 and y by 302/375
  const auto kitti = kitti_like_camera<double>();
  const auto odd = kitti.resized(1000, 302);
  CHECK(odd.fx() == doctest::Approx(kitti.fx() * 1000.0 / 1242.0));
  CHECK(odd.fy() == doctest::Approx(kitti.fy() * 302.0 / 375.0));
  CHECK_THROWS_AS(kitti.resized(0, 10), lcec::InvalidArgument);
}

TEST_CASE("bad intrinsics name the parameter") {
  CHECK_THROWS_WITH_AS(lcec::PinholeCamerad(0, 700, 600, 170, 1242, 375), doctest::Contains("fx"), lcec::InvalidArgument);
  CHECK_THROWS_WITH_AS(lcec::PinholeCamerad(700, std::nan(""), 600, 170, 1242, 375), doctest::Contains("fy"), lcec::InvalidArgument);
  CHECK_THROWS_WITH_AS(lcec::PinholeCamerad(700, 700, 600, 170, 0, 375), doctest::Contains("image size"), lcec::InvalidArgument);
  lcec::RadTanDistortion<double> d;
  d.k2 = std::numeric_limits<double>::infinity();
  CHECK_THROWS_WITH_AS(lcec::PinholeCamerad(700, 700, 600, 170, 1242, 375, d), doctest::Contains("distortion"), lcec::InvalidArgument);
  Eigen::Matrix3d K = lcec::PinholeCamerad(700, 710, 600, 170, 1242, 375).K();
  CHECK(lcec::PinholeCamerad::from_matrix(K, 1242, 375).fy() == 710);
  K(0, 1) = 3;  // skew is not supported
  CHECK_THROWS_WITH_AS(lcec::PinholeCamerad::from_matrix(K, 1242, 375), doctest::Contains("K must be"), lcec::InvalidArgument);
}

TEST_CASE("camera model check and scalar cast") {
  static_assert(lcec::is_camera_model_v<lcec::PinholeCamerad>);
  static_assert(lcec::is_camera_model_v<lcec::PinholeCameraf>);
  static_assert(!lcec::is_camera_model_v<int>);
  static_assert(!lcec::is_camera_model_v<Eigen::Matrix3d>);
  const auto camera = distorted_camera<double>().cast<float>();
  CHECK(camera.fx() == doctest::Approx(959.791f));
  CHECK(camera.distortion().k1 == doctest::Approx(-0.3691481f));
  CHECK(camera.width() == 1392);
}
