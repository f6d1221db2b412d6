#include "lcec/pipeline/prior.hpp"

#include <doctest/doctest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <limits>

#include "lcec/core/se3.hpp"

namespace {

constexpr double kDeg = 3.14159265358979323846 / 180.0;

/// The prior's pose turned by `angle_deg` about `axis` (left, about the camera centre) and
/// its camera centre moved by `offset` (LiDAR frame).
lcec::Isometry3d moved(const lcec::MountingPrior& prior, const Eigen::Vector3d& axis, double angle_deg, const Eigen::Vector3d& offset) {
  const Eigen::Matrix3d R = Eigen::AngleAxisd(angle_deg * kDeg, axis.normalized()).toRotationMatrix() * prior.T_camera_lidar.linear();
  lcec::Isometry3d T = lcec::Isometry3d::Identity();
  T.linear() = R;
  T.translation() = -R * (prior.camera_centre() + offset);
  return T;
}

}  // namespace

TEST_CASE("MountingPrior: the no-guess default is the front-facing pose, 15 deg, 1.5 m") {
  const lcec::MountingPrior prior;
  CHECK(prior.T_camera_lidar.isApprox(lcec::front_facing_rotation<double>()));
  CHECK(prior.rotation_deg == 15.0);
  CHECK(prior.centre_m == 1.5);
  CHECK(prior.camera_centre().norm() < 1e-12);
  CHECK_NOTHROW(prior.validate());
}

TEST_CASE("MountingPrior: distance is the geodesic angle and the camera-centre distance") {
  lcec::MountingPrior prior;
  prior.T_camera_lidar.translation() = Eigen::Vector3d(0.1, -1.2, -2.4);  // a camera metres from the cloud's origin
  const lcec::Isometry3d T = moved(prior, Eigen::Vector3d(0.3, -1.0, 0.4), 7.0, Eigen::Vector3d(0.24, 0.0, -0.32));
  const auto [angle, offset] = prior.distance(T);
  CHECK(angle == doctest::Approx(7.0).epsilon(1e-9));
  CHECK(offset == doctest::Approx(0.4).epsilon(1e-9));
  const auto [zero_angle, zero_offset] = prior.distance(prior.T_camera_lidar);
  CHECK(zero_angle < 1e-6);
  CHECK(zero_offset < 1e-12);
}

TEST_CASE("MountingPrior: a result inside is fine, one at or past either bound is on the boundary") {
  lcec::MountingPrior prior;
  prior.rotation_deg = 10.0;
  prior.centre_m = 1.0;
  CHECK(prior.boundary_reason(moved(prior, Eigen::Vector3d::UnitY(), 9.0, Eigen::Vector3d(0.5, 0.5, 0.5))).empty());
  const std::string rotation = prior.boundary_reason(moved(prior, Eigen::Vector3d::UnitY(), 10.0, Eigen::Vector3d::Zero()));
  CHECK(rotation.find("10.000000 deg") != std::string::npos);
  // The LM's centre box pins one axis at centre_m: 1.0 m from the prior's centre.
  CHECK_FALSE(prior.boundary_reason(moved(prior, Eigen::Vector3d::UnitX(), 1.0, Eigen::Vector3d(0, 0, 1.0))).empty());
  CHECK_FALSE(prior.boundary_reason(moved(prior, Eigen::Vector3d::UnitX(), 1.0, Eigen::Vector3d(0.8, 0.8, 0.0))).empty());
  // float results are judged the same way
  CHECK(prior.boundary_reason(moved(prior, Eigen::Vector3d::UnitZ(), 3.0, Eigen::Vector3d(0.1, 0, 0)).cast<float>()).empty());
}

TEST_CASE("MountingPrior: bad uncertainties and poses name the field") {
  const double nan = std::numeric_limits<double>::quiet_NaN(), inf = std::numeric_limits<double>::infinity();
  for (const double bad : {0.0, -1.0, nan, inf, 120.0}) {
    lcec::MountingPrior prior;
    prior.rotation_deg = bad;
    CAPTURE(bad);
    CHECK_THROWS_WITH_AS(prior.validate(), doctest::Contains("MountingPrior::rotation_deg"), lcec::InvalidArgument);
  }
  for (const double bad : {0.0, -0.5, nan, inf}) {
    lcec::MountingPrior prior;
    prior.centre_m = bad;
    CAPTURE(bad);
    CHECK_THROWS_WITH_AS(prior.validate(), doctest::Contains("MountingPrior::centre_m"), lcec::InvalidArgument);
  }
  lcec::MountingPrior prior;
  prior.T_camera_lidar.matrix()(0, 3) = nan;
  CHECK_THROWS_WITH_AS(prior.validate(), doctest::Contains("MountingPrior::T_camera_lidar"), lcec::InvalidArgument);
  prior = lcec::MountingPrior{};
  prior.T_camera_lidar.linear() *= 2.0;  // not a rotation
  CHECK_THROWS_WITH_AS(prior.validate(), doctest::Contains("MountingPrior::T_camera_lidar"), lcec::InvalidArgument);
  prior = lcec::MountingPrior{};
  prior.centre_m = -1;
  CHECK_THROWS_WITH_AS(lcec::edge_options_for(prior, {}), doctest::Contains("MountingPrior::centre_m"), lcec::InvalidArgument);
}

TEST_CASE("edge_options_for: the grids and the centre box follow the prior") {
  lcec::MountingPrior prior;
  prior.rotation_deg = 12.0;
  prior.centre_m = 2.5;
  lcec::EdgeAlignmentOptions base;
  base.keep_rotations = 7;
  const lcec::EdgeAlignmentOptions sized = lcec::edge_options_for(prior, base);
  CHECK(sized.rotation_range_deg == 12.0);
  CHECK(sized.translation_range_m == 2.5);
  CHECK(sized.centre_box_m == 2.5);
  CHECK(sized.rotation_centre_offset_m == doctest::Approx(2.5 / 3));
  CHECK(sized.rotation_step_deg == base.rotation_step_deg);
  CHECK(sized.translation_step_m == base.translation_step_m);
  CHECK(sized.keep_rotations == 7);
  CHECK_NOTHROW(sized.validate());
  // A wide prior coarsens the steps rather than exceed the grids' 101 steps per axis.
  prior.rotation_deg = 90.0;
  prior.centre_m = 20.0;
  base.rotation_step_deg = 1.0;
  const lcec::EdgeAlignmentOptions wide = lcec::edge_options_for(prior, base);
  CHECK(wide.rotation_step_deg == doctest::Approx(90.0 / 50.0));
  CHECK(wide.translation_step_m == doctest::Approx(20.0 / 50.0));
  CHECK_NOTHROW(wide.validate());
}
