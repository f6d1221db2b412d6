// Virtual-camera layout: front-facing orientation, placements, count strategies, FoV estimates.

#include <cmath>
#include <limits>
#include <vector>

#include "lcec/core/camera.hpp"
#include "lcec/projection/layout.hpp"
#include "test_helpers.hpp"

namespace {

constexpr double kPi = 3.14159265358979323846;

// Points on a ring of the given radius, azimuths from start_deg over span_deg (inclusive
// ends), at several heights like the beams of a scan.
std::vector<Eigen::Vector3f> sector(double start_deg, double span_deg, int count, double range = 10.0) {
  std::vector<Eigen::Vector3f> cloud;
  for (int i = 0; i < count; ++i) {
    const double az = (start_deg + span_deg * i / (count - 1)) * kPi / 180.0;
    const double z = -1.5 + 0.25 * (i % 8);
    cloud.emplace_back(static_cast<float>(range * std::cos(az)), static_cast<float>(range * std::sin(az)), static_cast<float>(z));
  }
  return cloud;
}

}  // namespace

TEST_CASE_TEMPLATE("front_facing_rotation maps LiDAR axes onto the camera's", S, float, double) {
  using Vec3 = Eigen::Matrix<S, 3, 1>;
  const lcec::Isometry3<S> T = lcec::front_facing_rotation<S>();
  const double tol = lcec::test::tolerance<S>(1e-6, 1e-14);
  LCEC_CHECK_NEAR(T * Vec3(1, 0, 0), Vec3(0, 0, 1), tol);   // forward -> optical axis
  LCEC_CHECK_NEAR(T * Vec3(0, -1, 0), Vec3(1, 0, 0), tol);  // right -> image x
  LCEC_CHECK_NEAR(T * Vec3(0, 0, -1), Vec3(0, 1, 0), tol);  // down -> image y
  LCEC_CHECK_NEAR(T.translation(), Vec3::Zero(), 0.0);
  const Eigen::Matrix<S, 3, 3> R = T.linear();
  LCEC_CHECK_NEAR(R.transpose() * R, (Eigen::Matrix<S, 3, 3>::Identity()), tol);
  CHECK(static_cast<double>(R.determinant()) == doctest::Approx(1.0));
}

TEST_CASE_TEMPLATE("virtual_camera_poses: centre, then +-X +-Y +-Z of the LiDAR frame at r, r/2", S, float, double) {
  using Vec3 = Eigen::Matrix<S, 3, 1>;
  const double tol = lcec::test::tolerance<S>(1e-5, 1e-12);
  // An initial guess with a rotation that is not the front-facing one and a translation, so
  // that frames are not confused: displacements must be along the LiDAR axes.
  lcec::Isometry3<S> T_guess = lcec::front_facing_rotation<S>();
  T_guess.linear() = T_guess.linear() * Eigen::AngleAxis<S>(S(0.3), Vec3(S(0.2), S(0.1), S(1)).normalized()).toRotationMatrix();
  T_guess.translation() = Vec3(S(0.1), S(-0.2), S(0.5));
  const Vec3 c0 = lcec::camera_centre_in_lidar(T_guess);

  const auto one = lcec::virtual_camera_poses<S>(1, T_guess);
  REQUIRE(one.size() == 1);
  LCEC_CHECK_NEAR(one[0].matrix(), T_guess.matrix(), 0.0);

  const S r = S(0.3);
  const std::vector<Vec3> offsets = {Vec3(r, 0, 0), Vec3(-r, 0, 0), Vec3(0, r, 0), Vec3(0, -r, 0), Vec3(0, 0, r), Vec3(0, 0, -r)};
  const auto thirteen = lcec::virtual_camera_poses<S>(13, T_guess, r);
  REQUIRE(thirteen.size() == 13);
  const auto seven = lcec::virtual_camera_poses<S>(7, T_guess);  // default radius 0.3
  REQUIRE(seven.size() == 7);
  for (std::size_t i = 0; i < thirteen.size(); ++i) {
    CAPTURE(i);
    const Vec3 expected = i == 0 ? c0 : Vec3(c0 + (i <= 6 ? offsets[i - 1] : Vec3(offsets[i - 7] / S(2))));
    const Vec3 centre = -(thirteen[i].linear().transpose() * thirteen[i].translation());
    LCEC_CHECK_NEAR(centre, expected, tol);
    LCEC_CHECK_NEAR(thirteen[i].linear(), T_guess.linear(), 0.0);
    if (i < 7) LCEC_CHECK_NEAR(seven[i].matrix(), thirteen[i].matrix(), 0.0);
  }
  // Pose 7 (first of the r/2 shell) is 0.15 m from the centre, +X of the LiDAR.
  CHECK(static_cast<double>((lcec::camera_centre_in_lidar(thirteen[7]) - c0).norm()) == doctest::Approx(0.15).epsilon(1e-5));

  CHECK_THROWS_AS(lcec::virtual_camera_poses<S>(0, T_guess), lcec::InvalidArgument);
  CHECK_THROWS_AS(lcec::virtual_camera_poses<S>(3, T_guess, S(0)), lcec::InvalidArgument);
  CHECK_THROWS_AS(lcec::virtual_camera_poses<S>(3, T_guess, std::numeric_limits<S>::quiet_NaN()), lcec::InvalidArgument);
}

TEST_CASE_TEMPLATE("yawed_views: evenly spaced in yaw about LiDAR z, one viewpoint", S, float, double) {
  using Vec3 = Eigen::Matrix<S, 3, 1>;
  const double tol = lcec::test::tolerance<S>(1e-5, 1e-12);
  lcec::Isometry3<S> T_front = lcec::front_facing_rotation<S>();
  T_front = lcec::place_camera_centre<S>(T_front, Vec3(S(0.2), S(0.1), S(-0.3)));
  const Vec3 c = lcec::camera_centre_in_lidar(T_front);

  const auto views = lcec::yawed_views<S>(4, T_front);
  REQUIRE(views.size() == 4);
  // View k looks along LiDAR (cos 90k, sin 90k, 0): its optical axis in the LiDAR frame is
  // R^T (0, 0, 1).
  const std::vector<Vec3> axes = {Vec3(1, 0, 0), Vec3(0, 1, 0), Vec3(-1, 0, 0), Vec3(0, -1, 0)};
  for (std::size_t k = 0; k < views.size(); ++k) {
    CAPTURE(k);
    LCEC_CHECK_NEAR(Vec3(views[k].linear().transpose() * Vec3::UnitZ()), axes[k], tol);
    LCEC_CHECK_NEAR(lcec::camera_centre_in_lidar(views[k]), c, tol);
    // LiDAR up stays image up (camera -y) in every view: pure yaw.
    LCEC_CHECK_NEAR(Vec3(views[k].linear() * Vec3::UnitZ()), Vec3(0, -1, 0), tol);
  }
  LCEC_CHECK_NEAR(views[0].matrix(), T_front.matrix(), tol);

  // A 90-degree front-facing span with two views: yaws -22.5 and +22.5 degrees.
  const auto tiled = lcec::yawed_views<S>(2, T_front, 90.0);
  REQUIRE(tiled.size() == 2);
  const double a = 22.5 * kPi / 180.0;
  LCEC_CHECK_NEAR(Vec3(tiled[0].linear().transpose() * Vec3::UnitZ()), Vec3(S(std::cos(a)), S(-std::sin(a)), S(0)), tol);
  LCEC_CHECK_NEAR(Vec3(tiled[1].linear().transpose() * Vec3::UnitZ()), Vec3(S(std::cos(a)), S(std::sin(a)), S(0)), tol);

  CHECK_THROWS_AS(lcec::yawed_views<S>(0, T_front), lcec::InvalidArgument);
  CHECK_THROWS_AS(lcec::yawed_views<S>(2, T_front, 0.0), lcec::InvalidArgument);
}

TEST_CASE("view_count: every strategy on hand values") {
  lcec::ViewCountOptions options;
  CHECK(options.strategy == lcec::ViewCountStrategy::feature_density);
  CHECK(options.n_max == 7);
  lcec::ViewCountInputs in;

  SUBCASE("feature_density (Eq. 4)") {
    in.rho_camera = 10;
    in.rho_virtual = 3;
    CHECK(lcec::view_count(options, in) == 4);
    in.rho_virtual = 0;
    CHECK(lcec::view_count(options, in) == 7);
    in.rho_camera = 0;
    CHECK(lcec::view_count(options, in) == 1);
  }
  SUBCASE("fixed") {
    options.strategy = lcec::ViewCountStrategy::fixed;
    CHECK(lcec::view_count(options, in) == 7);
    options.fixed_count = 3;
    CHECK(lcec::view_count(options, in) == 3);
    options.fixed_count = 20;
    CHECK(lcec::view_count(options, in) == 7);
    options.fixed_count = 0;
    CHECK(lcec::test::contains(lcec::test::message_of<lcec::InvalidArgument>([&] { lcec::view_count(options, in); }), "fixed_count"));
  }
  SUBCASE("fov_ratio: n = rho ceil(FoV_lidar / FoV_cam)") {
    options.strategy = lcec::ViewCountStrategy::fov_ratio;
    in.lidar_fov_deg = 360;
    in.camera_fov_deg = 81.4;  // KITTI: ceil(4.42) = 5
    CHECK(lcec::view_count(options, in) == 5);
    in.camera_fov_deg = 90;  // exactly 4, not 5
    CHECK(lcec::view_count(options, in) == 4);
    in.lidar_fov_deg = 70;  // solid-state narrower than the camera
    CHECK(lcec::view_count(options, in) == 1);
    in.lidar_fov_deg = 120;
    options.fov_density = 1.5;  // 1.5 * 2 = 3
    CHECK(lcec::view_count(options, in) == 3);
    in.lidar_fov_deg = 360;
    options.fov_density = 2;  // 2 * 4 = 8 -> clamped
    CHECK(lcec::view_count(options, in) == 7);
    // 91.2 / 30.4 = 3.0000000000000004 in double: rounding must not add a fourth view.
    options.fov_density = 1;
    in.lidar_fov_deg = 91.2;
    in.camera_fov_deg = 30.4;
    CHECK(lcec::view_count(options, in) == 3);
    in.camera_fov_deg = 0;
    CHECK(lcec::test::contains(lcec::test::message_of<lcec::InvalidArgument>([&] { lcec::view_count(options, in); }), "camera_fov_deg"));
    in.camera_fov_deg = 90;
    in.lidar_fov_deg = 400;
    CHECK(lcec::test::contains(lcec::test::message_of<lcec::InvalidArgument>([&] { lcec::view_count(options, in); }), "lidar_fov_deg"));
  }
  SUBCASE("initial_translation: n = ceil(m |t_init|)") {
    options.strategy = lcec::ViewCountStrategy::initial_translation;
    in.initial_translation_norm = 0.27;  // 10 * 0.27 = 2.7 -> 3
    CHECK(lcec::view_count(options, in) == 3);
    in.initial_translation_norm = 0;  // at least one view
    CHECK(lcec::view_count(options, in) == 1);
    in.initial_translation_norm = 2;  // 20 -> clamped
    CHECK(lcec::view_count(options, in) == 7);
    options.views_per_metre = 4;
    in.initial_translation_norm = 1.1;  // 4.4 -> 5
    CHECK(lcec::view_count(options, in) == 5);
    in.initial_translation_norm = -1;
    CHECK_THROWS_AS(lcec::view_count(options, in), lcec::InvalidArgument);
  }
  SUBCASE("bad options are named") {
    options.n_max = 0;
    CHECK(lcec::test::contains(lcec::test::message_of<lcec::InvalidArgument>([&] { lcec::view_count(options, in); }), "n_max"));
    options.n_max = 7;
    options.views_per_metre = -1;
    CHECK(lcec::test::contains(lcec::test::message_of<lcec::InvalidArgument>([&] { options.validate(); }), "views_per_metre"));
    options.views_per_metre = 10;
    options.fov_density = std::numeric_limits<double>::quiet_NaN();
    CHECK(lcec::test::contains(lcec::test::message_of<lcec::InvalidArgument>([&] { options.validate(); }), "fov_density"));
  }
}

TEST_CASE("estimate_lidar_horizontal_fov_deg: ring, sectors, strays, wrap-around") {
  // A spinning LiDAR: a full ring.
  const double ring = lcec::estimate_lidar_horizontal_fov_deg(sector(-180.0, 359.9, 20000));
  CHECK(ring == doctest::Approx(360.0).epsilon(2.0 / 360.0));
  CHECK(ring >= 358.0);

  // A front-facing 90-degree sector.
  const auto front = sector(-45.0, 90.0, 5000);
  CHECK(std::abs(lcec::estimate_lidar_horizontal_fov_deg(front) - 90.0) <= 2.0);

  // The same plus 3 stray returns behind and to the side.
  auto strays = front;
  strays.emplace_back(-5.0f, 0.1f, 0.0f);
  strays.emplace_back(0.5f, 8.0f, 1.0f);
  strays.emplace_back(-3.0f, -4.0f, -1.0f);
  CHECK(std::abs(lcec::estimate_lidar_horizontal_fov_deg(strays) - 90.0) <= 2.0);

  // A sector straddling +-180 degrees (a LiDAR mounted backwards): max - min would say ~360.
  CHECK(std::abs(lcec::estimate_lidar_horizontal_fov_deg(sector(150.0, 70.0, 4000)) - 70.0) <= 2.0);

  // A 120-degree sector, and non-finite points are skipped.
  auto wide = sector(-30.0, 120.0, 6000);
  wide.emplace_back(std::numeric_limits<float>::quiet_NaN(), 1.0f, 0.0f);
  CHECK(std::abs(lcec::estimate_lidar_horizontal_fov_deg(wide) - 120.0) <= 2.0);

  // A struct point type works too; nothing usable throws.
  struct P {
    double x, y, z;
  };
  const std::vector<P> on_axis = {{0, 0, 1}, {0, 0, -2}};
  CHECK_THROWS_AS(lcec::estimate_lidar_horizontal_fov_deg(on_axis), lcec::InvalidArgument);
  CHECK_THROWS_AS(lcec::estimate_lidar_horizontal_fov_deg(std::vector<Eigen::Vector3d>{}), lcec::InvalidArgument);
}

TEST_CASE_TEMPLATE("camera_horizontal_fov_deg: 2 atan(w / 2 fx)", S, float, double) {
  const lcec::PinholeCamera<S> kitti(S(721.5377), S(721.5377), S(609.5593), S(172.854), 1242, 375);
  CHECK(lcec::camera_horizontal_fov_deg(kitti) == doctest::Approx(81.4).epsilon(0.05 / 81.4));
  const lcec::PinholeCamera<S> square(S(500), S(500), S(499.5), S(499.5), 1000, 1000);  // w = 2 fx -> 90 deg
  CHECK(lcec::camera_horizontal_fov_deg(square) == doctest::Approx(90.0).epsilon(1e-6));
}
