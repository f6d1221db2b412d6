#include "lcec/pipeline/calibrator.hpp"

#include <doctest/doctest.h>

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <string>
#include <vector>

#include "lcec/core/camera.hpp"
#include "lcec/core/error.hpp"
#include "lcec/core/fisheye.hpp"
#include "lcec/core/metrics.hpp"
#include "lcec/core/point_traits.hpp"
#include "lcec/core/random.hpp"
#include "lcec/sim/street.hpp"
#include "test_helpers.hpp"

#if LCEC_TEST_HAVE_IO
#include "lcec/io.hpp"
#include "test_data.hpp"
#endif

namespace {

using lcec::test::contains;
using lcec::test::message_of;

/// The built-in sequence of lcec-calibrate (10 street scenes, 64 beams, seed 0), rendered
/// with one camera ray per pixel.
const lcec::sim::StreetSequence& street_64() {
  static const lcec::sim::StreetSequence sequence = [] {
    lcec::sim::StreetOptions options;
    options.scenes = 10;
    options.supersample = 1;  // 4x cheaper to render (the suite also runs under ASan); edges are not anti-aliased
    return lcec::sim::make_street_sequence(options);
  }();
  return sequence;
}

lcec::CalibrationResult<double> calibrate(const lcec::sim::StreetSequence& sequence, std::size_t scenes, int threads) {
  lcec::CalibrationOptions options;
  options.num_threads = threads;
  lcec::Calibrator<double> calibrator(sequence.camera, options);
  for (std::size_t t = 0; t < scenes && t < sequence.scenes.size(); ++t) {
    calibrator.add_scene(sequence.scenes[t].cloud, sequence.scenes[t].image);
  }
  return calibrator.solve();
}

bool same_bits(const lcec::Isometry3d& a, const lcec::Isometry3d& b) {
  for (int i = 0; i < 16; ++i) {
    if (std::memcmp(&a.matrix().data()[i], &b.matrix().data()[i], sizeof(double)) != 0) return false;
  }
  return true;
}

}  // namespace

TEST_CASE("Calibrator: synthetic 64-beam street, 10 scenes, no initial guess") {
  const lcec::sim::StreetSequence& sequence = street_64();
  const lcec::CalibrationResult<double> result = calibrate(sequence, 10, 0);
  REQUIRE_MESSAGE(result.ok(), std::string(lcec::to_string(result.status)) << ": " << result.reason);
  const lcec::CalibrationError start = lcec::calibration_error(result.T_start, sequence.T_camera_lidar);
  const lcec::CalibrationError coarse = lcec::calibration_error(result.T_coarse, sequence.T_camera_lidar);
  const lcec::CalibrationError error = lcec::calibration_error(result.T_camera_lidar, sequence.T_camera_lidar);
  MESSAGE("start " << start.rotation_deg << " deg / " << start.translation_m << " m; coarse " << coarse.rotation_deg << " / "
                   << coarse.translation_m << "; final " << error.rotation_deg << " / " << error.translation_m << ", "
                   << result.correspondences << " correspondences");
  // The goal. Measured: coarse 0.039 deg / 0.006 m, final 0.043 deg / 0.008 m (with
  // row jumps only as LiDAR edges it was 0.29 deg / 0.051 m: a roll bias).
  CHECK(error.rotation_deg <= 0.1);
  CHECK(error.translation_m <= 0.02);
  CHECK(error.rotation_deg < start.rotation_deg);
  CHECK(error.translation_m < start.translation_m);
  // Every scene took part and its report is filled in.
  REQUIRE(result.scenes.size() == 10);
  for (const auto& scene : result.scenes) {
    CHECK(scene.points > 50000);
    CHECK(scene.n_intensity >= 1);
    CHECK(scene.edge_points > 0);
    CHECK(scene.textural_correspondences > 0);
    CHECK(scene.spatial_correspondences == 0);  // no depth estimator
  }
  CHECK(result.n_depth == 0);
  // A covariance that is finite and symmetric positive definite.
  CHECK(result.covariance.allFinite());
  CHECK(result.covariance.isApprox(result.covariance.transpose(), 1e-9));
  CHECK(Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, 6, 6>>(result.covariance).eigenvalues().minCoeff() > 0);
  CHECK(result.timings.total >= result.timings.coarse_alignment);
  // The verdict vouches for it, and the independent estimates' sigma covers the real error
  // on every axis within 3 sigma.
  CHECK(result.quality.verdict == lcec::Verdict::reliable);
  CHECK(result.quality.independent_estimates == 10);
  const lcec::PoseOffset real = lcec::pose_offset(result.T_camera_lidar, sequence.T_camera_lidar);
  for (int axis = 0; axis < 3; ++axis) {
    CHECK(std::abs(real.rotation_deg(axis)) <= 3 * result.quality.sigma_rotation_deg(axis));
    CHECK(std::abs(real.centre_m(axis)) <= 3 * result.quality.sigma_centre_m(axis));
  }
  // A success's uncertainty is the independent estimates' spread.
  const auto uncertainty = result.uncertainty();
  CHECK_FALSE(uncertainty.from_prior);
  CHECK(uncertainty.rotation_deg == result.quality.sigma_rotation_deg);
  CHECK(uncertainty.centre_m == result.quality.sigma_centre_m);
}

// Its own ctest entry (test_calibrator_float), so that ctest -j runs it beside the rest.
TEST_CASE("Calibrator<float>: synthetic 64-beam street, 10 scenes, no initial guess") {
  const lcec::sim::StreetSequence& sequence = street_64();
  lcec::Calibrator<float> calibrator(sequence.camera.cast<float>());
  for (const auto& scene : sequence.scenes) calibrator.add_scene(scene.cloud, scene.image);
  const lcec::CalibrationResult<float> result = calibrator.solve();
  REQUIRE_MESSAGE(result.ok(), std::string(lcec::to_string(result.status)) << ": " << result.reason);
  const lcec::Isometry3f truth = sequence.T_camera_lidar.cast<float>();
  const lcec::CalibrationError<float> error = lcec::calibration_error(result.T_camera_lidar, truth);
  MESSAGE("float: " << error.rotation_deg << " deg / " << error.translation_m << " m, " << result.correspondences << " correspondences");
  // The double case's goal. Measured: 0.048 deg / 0.009 m (the double case: 0.043 / 0.008).
  CHECK(error.rotation_deg <= 0.1f);
  CHECK(error.translation_m <= 0.02f);
  REQUIRE(result.scenes.size() == 10);
  for (const auto& scene : result.scenes) CHECK(scene.textural_correspondences > 0);
  CHECK(result.covariance.allFinite());
  CHECK(result.quality.verdict == lcec::Verdict::reliable);
  const lcec::PoseOffset real = lcec::pose_offset(result.T_camera_lidar, truth);
  for (int axis = 0; axis < 3; ++axis) {
    CHECK(std::abs(real.rotation_deg(axis)) <= 3 * result.quality.sigma_rotation_deg(axis));
    CHECK(std::abs(real.centre_m(axis)) <= 3 * result.quality.sigma_centre_m(axis));
  }
}

TEST_CASE("Calibrator: a camera type of its own is calibrated through its pinhole view, as the pinhole itself") {
  // Three scenes around a guess 1 deg / 0.1 m off, as the working-resolution case below.
  const lcec::sim::StreetSequence& sequence = street_64();
  lcec::Random random(5);
  lcec::CalibrationOptions options;
  options.prior = lcec::MountingPrior{lcec::perturbed_pose(sequence.T_camera_lidar, 1.0, 0.1, random), 3.0, 0.3};
  lcec::Calibrator<double> pinhole(sequence.camera, options);
  lcec::Calibrator<double, lcec::GraphSegmenter, lcec::NoDepthEstimator, lcec::test::OwnCamera> own(lcec::test::OwnCamera{sequence.camera}, options);
  // The view of an undistorted pinhole is the pinhole (to rounding).
  const lcec::PinholeCamerad& view = own.working_camera();
  REQUIRE(view.width() == sequence.camera.width());
  REQUIRE(view.height() == sequence.camera.height());
  CHECK(view.fx() == doctest::Approx(sequence.camera.fx()).epsilon(1e-12));
  CHECK(view.cx() == doctest::Approx(sequence.camera.cx()).epsilon(1e-9));
  CHECK(view.cy() == doctest::Approx(sequence.camera.cy()).epsilon(1e-9));
  for (int t = 0; t < 3; ++t) {
    pinhole.add_scene(sequence.scenes[t].cloud, sequence.scenes[t].image);
    own.add_scene(sequence.scenes[t].cloud, sequence.scenes[t].image);
  }
  const lcec::CalibrationResult<double> a = pinhole.solve(), b = own.solve();
  REQUIRE_MESSAGE(a.ok(), std::string(lcec::to_string(a.status)) << ": " << a.reason);
  REQUIRE_MESSAGE(b.ok(), std::string(lcec::to_string(b.status)) << ": " << b.reason);
  const lcec::CalibrationError between = lcec::calibration_error(b.T_camera_lidar, a.T_camera_lidar);
  const lcec::CalibrationError error = lcec::calibration_error(b.T_camera_lidar, sequence.T_camera_lidar);
  MESSAGE("own camera: " << error.rotation_deg << " deg / " << error.translation_m << " m; " << between.rotation_deg << " deg / "
                         << between.translation_m << " m from the pinhole's result");
  CHECK(between.rotation_deg <= 1e-3);
  CHECK(between.translation_m <= 1e-4);
  CHECK(error.rotation_deg <= 0.15);
  CHECK(error.translation_m <= 0.04);
}

TEST_CASE("Calibrator<KannalaBrandtCamera>: the 190 deg fisheye rig, calibrated through its pinhole view") {
  lcec::sim::StreetOptions street;
  street.scenes = 3;
  street.supersample = 1;
  lcec::sim::fisheye_rig().apply(street);
  const lcec::sim::StreetSequence sequence = lcec::sim::make_street_sequence(street);
  REQUIRE(sequence.fisheye);
  lcec::Random random(7);
  lcec::CalibrationOptions options;
  options.prior = lcec::MountingPrior{lcec::perturbed_pose(sequence.T_camera_lidar, 1.0, 0.1, random), 3.0, 0.3};
  lcec::Calibrator<double, lcec::GraphSegmenter, lcec::NoDepthEstimator, lcec::KannalaBrandtCamerad> calibrator(*sequence.fisheye, options);
  // The default 100 deg view at the fisheye's own focal length on the axis.
  const lcec::PinholeCamerad& view = calibrator.working_camera();
  CHECK(view.fx() == doctest::Approx(sequence.fisheye->fx()));
  CHECK(view.width() == static_cast<int>(2 * std::tan(50.0 * EIGEN_PI / 180.0) * sequence.fisheye->fx()));
  CHECK_FALSE(view.has_distortion());
  CHECK_THROWS_WITH_AS(calibrator.add_scene(sequence.scenes[0].cloud, lcec::Image<lcec::Rgb8>(1280, 720)),
                       doctest::Contains("scene 0: image is 1280x720 but the camera is 1280x960"), lcec::InvalidArgument);
  for (const auto& scene : sequence.scenes) calibrator.add_scene(scene.cloud, scene.image);
  const lcec::CalibrationResult<double> result = calibrator.solve();
  REQUIRE_MESSAGE(result.ok(), std::string(lcec::to_string(result.status)) << ": " << result.reason);
  const lcec::CalibrationError error = lcec::calibration_error(result.T_camera_lidar, sequence.T_camera_lidar);
  MESSAGE("fisheye, 3 scenes: " << error.rotation_deg << " deg / " << error.translation_m << " m");
  // Measured 0.37 deg / 0.058 m: three scenes of a camera with 44 % of KITTI's focal length.
  // The bound is the labelled runs' "right" (issue 13); a wrong view mapping costs degrees.
  // With 10 scenes from no guess (lcec-calibrate --rig fisheye, seeds 3-7) all five end
  // 0.078-0.118 deg / 0.028-0.045 m off, as a pinhole rendered at the view directly does
  // (0.094-0.142 deg / 0.028-0.059 m).
  CHECK(error.rotation_deg <= 0.5);
  CHECK(error.translation_m <= 0.1);
}

TEST_CASE("Calibrator: bit-identical at 1 and 2 threads") {
  const lcec::sim::StreetSequence& sequence = street_64();
  const lcec::CalibrationResult<double> one = calibrate(sequence, 3, 1);
  const lcec::CalibrationResult<double> two = calibrate(sequence, 3, 2);
  REQUIRE(one.ok());
  REQUIRE(two.ok());
  CHECK(same_bits(one.T_coarse, two.T_coarse));
  CHECK(same_bits(one.T_camera_lidar, two.T_camera_lidar));
  CHECK(one.correspondences == two.correspondences);
  CHECK(one.quality.verdict == two.quality.verdict);
  CHECK(one.quality.sigma_rotation_deg == two.quality.sigma_rotation_deg);
  CHECK(one.quality.sigma_centre_m == two.quality.sigma_centre_m);
}

TEST_CASE("Calibrator: scans paired with other scenes' images give a pose it does not vouch for") {
  const lcec::sim::StreetSequence& sequence = street_64();
  lcec::CalibrationOptions options;
  lcec::Calibrator<double> calibrator(sequence.camera, options);
  for (std::size_t t = 0; t < 4; ++t) calibrator.add_scene(sequence.scenes[t].cloud, sequence.scenes[(t + 1) % 4].image);
  const lcec::CalibrationResult<double> result = calibrator.solve();
  const lcec::CalibrationError error = lcec::calibration_error(result.T_camera_lidar, sequence.T_camera_lidar);
  MESSAGE(std::string(lcec::to_string(result.status)) << " (" << result.reason << "): " << error.rotation_deg << " deg / " << error.translation_m << " m");
  CHECK_FALSE(result.ok());
  // Not vouched for: its uncertainty is what the prior guarantees (3 sigma = the prior's
  // 15 deg / 1.5 m plus the result's distance from its pose), or the scenes' spread where
  // larger, and it covers the real error.
  const auto uncertainty = result.uncertainty();
  CHECK(uncertainty.from_prior);
  const lcec::PoseOffset real = lcec::pose_offset(result.T_camera_lidar, sequence.T_camera_lidar);
  for (int axis = 0; axis < 3; ++axis) {
    CHECK(uncertainty.rotation_deg(axis) >= 5.0);
    CHECK(uncertainty.centre_m(axis) >= 0.5);
    if (std::isfinite(result.quality.sigma_rotation_deg(axis))) CHECK(uncertainty.rotation_deg(axis) >= result.quality.sigma_rotation_deg(axis));
    if (std::isfinite(result.quality.sigma_centre_m(axis))) CHECK(uncertainty.centre_m(axis) >= result.quality.sigma_centre_m(axis));
    CHECK(std::abs(real.rotation_deg(axis)) <= 3 * uncertainty.rotation_deg(axis));
    CHECK(std::abs(real.centre_m(axis)) <= 3 * uncertainty.centre_m(axis));
  }
}

TEST_CASE("Calibrator: without the coarse stage, a start 3 deg off is not reported success") {
  // DPCM + PnP keep the pose their views were placed at (measured: 3.02 deg / 0.30 m from a
  // start 3 deg / 0.3 m off, every per-scene pose agreeing), so the verdict rests on the edges.
  const lcec::sim::StreetSequence& sequence = street_64();
  lcec::Random random(11);
  const lcec::Isometry3d start = lcec::perturbed_pose(sequence.T_camera_lidar, 3.0, 0.3, random);
  lcec::CalibrationOptions options;
  options.coarse = lcec::CoarseStage::none;
  lcec::Calibrator<double> calibrator(sequence.camera, options);
  for (std::size_t t = 0; t < 4; ++t) calibrator.add_scene(sequence.scenes[t].cloud, sequence.scenes[t].image, start);
  const lcec::CalibrationResult<double> result = calibrator.solve();
  const lcec::CalibrationError error = lcec::calibration_error(result.T_camera_lidar, sequence.T_camera_lidar);
  MESSAGE(std::string(lcec::to_string(result.status)) << " (" << result.reason << "): " << error.rotation_deg << " deg / " << error.translation_m << " m");
  CHECK(error.rotation_deg > 1.0);  // the premise: nothing moved it
  CHECK(result.status == lcec::CalibrationStatus::unreliable);
}

TEST_CASE("Calibrator: a depth estimator turns the spatial pathway on") {
  const lcec::sim::StreetSequence& sequence = street_64();
  // The simulator's own depth maps, found by the image's pixels (the Calibrator keeps its own
  // copy of each image): a perfect monocular depth network.
  const auto depth_of = [&sequence](const lcec::Image<lcec::Rgb8>& image) {
    for (const auto& scene : sequence.scenes) {
      if (std::equal(scene.image.data(), scene.image.data() + scene.image.size(), image.data())) return scene.depth;
    }
    throw lcec::InvalidArgument("depth_of: an image that is not the sequence's");
  };
  // From the truth without the coarse stage: the spatial correspondences must agree with it.
  lcec::CalibrationOptions options;
  options.coarse = lcec::CoarseStage::none;
  lcec::Calibrator<double, lcec::GraphSegmenter, decltype(depth_of)> calibrator(sequence.camera, options, {}, depth_of);
  for (std::size_t t = 0; t < 3; ++t) calibrator.add_scene(sequence.scenes[t].cloud, sequence.scenes[t].image, sequence.T_camera_lidar);
  const lcec::CalibrationResult<double> result = calibrator.solve();
  // Three scenes are little evidence for the verdict: one scene whose edges pin the roll
  // best ends 0.35 deg off in its own alignment and sets the 1-sigma just above its limit.
  // The pose is returned either way, and that is what this test is about.
  REQUIRE_MESSAGE((result.ok() || result.status == lcec::CalibrationStatus::unreliable), result.reason);
  CHECK(result.n_depth >= 3);
  int spatial = 0;
  for (const auto& scene : result.scenes) spatial += scene.spatial_correspondences;
  CHECK(spatial > 100);
  const lcec::CalibrationError error = lcec::calibration_error(result.T_camera_lidar, sequence.T_camera_lidar);
  MESSAGE("3 scenes, both pathways, from the truth: " << error.rotation_deg << " deg / " << error.translation_m << " m, " << spatial
                                                     << " spatial correspondences");
  CHECK(error.rotation_deg <= 0.1);
  CHECK(error.translation_m <= 0.02);
}

TEST_CASE("Calibrator: bad input names the scene and the fault") {
  const lcec::sim::StreetSequence& sequence = street_64();
  lcec::Calibrator<double> calibrator(sequence.camera);
  const lcec::Image<lcec::Rgb8>& image = sequence.scenes[0].image;

  const std::vector<lcec::PointXYZI> empty;
  CHECK(contains(message_of<lcec::InvalidArgument>([&] { calibrator.add_scene(empty, image); }), "scene 0: the cloud is empty"));

  std::vector<lcec::PointXYZI> with_nan = sequence.scenes[0].cloud;
  with_nan[7].y = std::numeric_limits<float>::quiet_NaN();
  CHECK(contains(message_of<lcec::InvalidArgument>([&] { calibrator.add_scene(with_nan, image); }), "cloud point 7 has a non-finite coordinate"));

  const lcec::Image<lcec::Rgb8> small(100, 50);
  CHECK(contains(message_of<lcec::InvalidArgument>([&] { calibrator.add_scene(sequence.scenes[0].cloud, small); }), "image is 100x50 but the camera is"));

  lcec::Isometry3d guess = lcec::Isometry3d::Identity();
  guess.translation().x() = std::numeric_limits<double>::infinity();
  CHECK(contains(message_of<lcec::InvalidArgument>([&] { calibrator.add_scene(sequence.scenes[0].cloud, image, guess); }), "initial guess has a non-finite"));
  CHECK(calibrator.size() == 0);  // nothing was stored
  CHECK(contains(message_of<lcec::InvalidArgument>([&] { calibrator.remove_scene(0); }), "remove_scene: scene 0 does not exist (0 scenes)"));
  CHECK(contains(message_of<lcec::InvalidArgument>([&] { calibrator.discriminate_scene(3); }), "discriminate_scene: scene 3 does not exist"));

  const lcec::CalibrationResult<double> none = calibrator.solve();
  CHECK(none.status == lcec::CalibrationStatus::no_scenes);
  CHECK(contains(none.reason, "add_scene"));

  lcec::CalibrationOptions options;
  options.matching_rounds = 0;
  CHECK(contains(message_of<lcec::InvalidArgument>([&] { lcec::Calibrator<double> bad(sequence.camera, options); }), "matching_rounds"));
  options = {};
  options.edges.rotation_step_deg = -1;
  CHECK_THROWS_AS(lcec::Calibrator<double>(sequence.camera, options), lcec::InvalidArgument);
}

TEST_CASE("Calibrator: sweeps are merged into the scene's frame by their poses, as a merged cloud would be") {
  // Scene 0's scan split in two sweeps, the second given in a frame 1.3 m back and turned
  // 2 deg: merged by the Calibrator it must calibrate bit for bit as merged by hand.
  const lcec::sim::StreetSequence& sequence = street_64();
  const std::vector<lcec::PointXYZI>& cloud = sequence.scenes[0].cloud;
  lcec::Isometry3d T_scene_sweep = lcec::Isometry3d::Identity();
  T_scene_sweep.linear() = Eigen::AngleAxisd(2.0 * EIGEN_PI / 180.0, Eigen::Vector3d(0.2, 0.3, 1.0).normalized()).toRotationMatrix();
  T_scene_sweep.translation() = Eigen::Vector3d(-1.3, 0.1, 0.02);
  std::vector<lcec::PointXYZI> first, second, merged;
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    lcec::PointXYZI p = cloud[i];
    if (i % 2 == 1) {
      const Eigen::Vector3f q = (T_scene_sweep.inverse() * Eigen::Vector3d(p.x, p.y, p.z)).cast<float>();
      p = {q.x(), q.y(), q.z(), p.intensity};
      second.push_back(p);
    } else {
      first.push_back(p);
    }
  }
  merged = first;
  for (const lcec::PointXYZI& p : second) {
    const Eigen::Vector3f q = (T_scene_sweep * Eigen::Vector3d(p.x, p.y, p.z)).cast<float>();
    merged.push_back({q.x(), q.y(), q.z(), p.intensity});
  }
  lcec::CalibrationOptions options;
  options.coarse = lcec::CoarseStage::none;  // the merge is what is tested: DPCM and PnP from a guess suffice
  options.matching_rounds = 1;
  lcec::Random random(11);
  const lcec::Isometry3d guess = lcec::perturbed_pose(sequence.T_camera_lidar, 0.5, 0.05, random);
  lcec::Calibrator<double> by_sweeps(sequence.camera, options), by_hand(sequence.camera, options);
  using Sweep = lcec::Sweep<std::vector<lcec::PointXYZI>>;
  const lcec::SceneReport<double> report = by_sweeps.add_scene(std::vector<Sweep>{{first, lcec::Isometry3d::Identity()}, {second, T_scene_sweep}},
                                                               sequence.scenes[0].image, guess);
  CHECK(report.points == cloud.size());
  by_hand.add_scene(merged, sequence.scenes[0].image, guess);
  const lcec::CalibrationResult<double> a = by_sweeps.solve(), b = by_hand.solve();
  CHECK(a.status == b.status);
  CHECK(a.correspondences == b.correspondences);
  CHECK(same_bits(a.T_camera_lidar, b.T_camera_lidar));

  // Bad sweeps are named.
  const lcec::Image<lcec::Rgb8>& image = sequence.scenes[0].image;
  CHECK(contains(message_of<lcec::InvalidArgument>([&] { by_sweeps.add_scene(std::vector<Sweep>{}, image); }), "scene 1: no sweeps"));
  lcec::Isometry3d nan_pose = T_scene_sweep;
  nan_pose.translation().y() = std::numeric_limits<double>::quiet_NaN();
  CHECK(contains(message_of<lcec::InvalidArgument>([&] { by_sweeps.add_scene(std::vector<Sweep>{{first, lcec::Isometry3d::Identity()}, {second, nan_pose}}, image); }),
                 "scene 1: sweep 1: T_scene_sweep has a non-finite entry"));
  lcec::Isometry3d scaled = T_scene_sweep;
  scaled.linear() *= 1.01;
  CHECK(contains(message_of<lcec::InvalidArgument>([&] { by_sweeps.add_scene(std::vector<Sweep>{{first, scaled}}, image); }),
                 "sweep 0: T_scene_sweep's rotation part is not a rotation"));
  std::vector<lcec::PointXYZI> with_nan = second;
  with_nan[3].z = std::numeric_limits<float>::infinity();
  CHECK(contains(message_of<lcec::InvalidArgument>([&] { by_sweeps.add_scene(std::vector<Sweep>{{first, lcec::Isometry3d::Identity()}, {with_nan, T_scene_sweep}}, image); }),
                 "sweep 1: cloud point 3 has a non-finite coordinate"));
  CHECK(by_sweeps.size() == 1);  // the refused scenes were not stored
}

TEST_CASE("Calibrator: a scene without structure fails with a reason, not garbage") {
  // A flat ground plane and a uniform image: no depth edges, nothing to match.
  const lcec::sim::StreetSequence& sequence = street_64();
  std::vector<lcec::PointXYZI> ground;
  for (int i = 0; i < 200; ++i) {
    for (int j = -100; j < 100; ++j) ground.push_back({static_cast<float>(2 + 0.2 * i), static_cast<float>(0.2 * j), -1.73f, 0.3f});
  }
  const lcec::Image<lcec::Rgb8> grey(sequence.camera.width(), sequence.camera.height(), 1, lcec::Rgb8{128, 128, 128});
  lcec::Calibrator<double> calibrator(sequence.camera);
  calibrator.add_scene(ground, grey);
  const lcec::CalibrationResult<double> result = calibrator.solve();
  CHECK_FALSE(result.ok());
  CHECK(result.status == lcec::CalibrationStatus::coarse_failed);
  CHECK_FALSE(result.reason.empty());
  MESSAGE(std::string(lcec::to_string(result.status)) << ": " << result.reason);
}

TEST_CASE("Calibrator: a prior that excludes the truth gives on_prior_boundary, never success") {
  const lcec::sim::StreetSequence& sequence = street_64();
  // The prior's camera centre 0.35 m to the left of the truth's along the camera x axis,
  // believed within 0.3 m: the edge stage's centre box stops the camera 0.05 m short of the
  // truth, on the prior's bound.
  lcec::MountingPrior prior;
  prior.T_camera_lidar = sequence.T_camera_lidar;
  prior.T_camera_lidar.translation() += Eigen::Vector3d(0.35, 0.0, 0.0);
  prior.centre_m = 0.3;
  prior.rotation_deg = 5.0;
  lcec::CalibrationOptions options;
  options.prior = prior;
  lcec::Calibrator<double> calibrator(sequence.camera, options);
  for (std::size_t t = 0; t < 3; ++t) calibrator.add_scene(sequence.scenes[t].cloud, sequence.scenes[t].image);
  const lcec::CalibrationResult<double> result = calibrator.solve();
  MESSAGE(std::string(lcec::to_string(result.status)) << ": " << result.reason);
  CHECK(result.status == lcec::CalibrationStatus::on_prior_boundary);
  CHECK(contains(result.reason, "prior"));
  CHECK(result.prior.centre_m == 0.3);
  CHECK(result.T_start.isApprox(prior.T_camera_lidar));
}

TEST_CASE("Calibrator: a bad prior or working size names the field") {
  const lcec::sim::StreetSequence& sequence = street_64();
  lcec::CalibrationOptions options;
  options.prior = lcec::MountingPrior{};
  options.prior->rotation_deg = 0;
  CHECK(contains(message_of<lcec::InvalidArgument>([&] { lcec::Calibrator<double> bad(sequence.camera, options); }), "MountingPrior::rotation_deg"));
  options.prior->rotation_deg = 10;
  options.prior->centre_m = std::numeric_limits<double>::quiet_NaN();
  CHECK(contains(message_of<lcec::InvalidArgument>([&] { lcec::Calibrator<double> bad(sequence.camera, options); }), "MountingPrior::centre_m"));
  options = {};
  options.working_max_side = 10;
  CHECK(contains(message_of<lcec::InvalidArgument>([&] { lcec::Calibrator<double> bad(sequence.camera, options); }), "working_max_side"));
  options = {};
  options.working_max_pixels = 100;
  CHECK(contains(message_of<lcec::InvalidArgument>([&] { lcec::Calibrator<double> bad(sequence.camera, options); }), "working_max_pixels"));
}

TEST_CASE("working_size: within both limits, the aspect ratio kept, as large as they allow") {
  lcec::CalibrationOptions options;  // 1280 px a side, 600000 px
  const auto size_of = [&](int w, int h) { return lcec::working_size(w, h, options); };
  // KITTI's 1242x375 is within both: unchanged.
  CHECK(size_of(1242, 375).width == 1242);
  CHECK(size_of(1242, 375).height == 375);
  // A wide image is held by the side: 2484x750 -> 1280x386 (386.47 rounded).
  CHECK(size_of(2484, 750).width == 1280);
  CHECK(size_of(2484, 750).height == 386);
  // 3:2 and 16:10 images are held by the area: 1920x1280 (2.46 Mpx) -> 949x632 at scale 0.494.
  for (const auto& [w, h] : std::vector<std::pair<int, int>>{{1920, 1280}, {1920, 1200}, {1440, 1080}, {4000, 3000}, {1281, 1281}, {640, 4000}}) {
    CAPTURE(w);
    CAPTURE(h);
    const lcec::WorkingSize s = size_of(w, h);
    CHECK(std::max(s.width, s.height) <= 1280);
    CHECK(static_cast<long>(s.width) * s.height <= 600000);
    // One scale for both sides, to within a pixel's rounding.
    CHECK(std::abs(static_cast<double>(s.width) / w - static_cast<double>(s.height) / h) <= 1.0 / std::min(w, h));
    // As large as the limits allow: one more pixel on each side breaks one of them.
    CHECK((std::max(s.width, s.height) + 1 > 1280 || static_cast<long>(s.width + 1) * (s.height + 1) > 600000));
  }
  CHECK(size_of(1920, 1280).width == 949);
  CHECK(size_of(1920, 1280).height == 632);
  // 0 lifts a limit.
  options.working_max_pixels = 0;
  CHECK(size_of(1920, 1280).width == 1280);
  CHECK(size_of(1920, 1280).height == 853);
  options.working_max_side = 0;
  CHECK(size_of(1920, 1280).width == 1920);
  CHECK(size_of(1920, 1280).height == 1280);
}

TEST_CASE("Calibrator: images larger than the working resolution are calibrated at it") {
  // The street at twice KITTI's resolution (2484x750): the image-side stages run at 1280 px.
  // Three scenes are too few for the default prior (from no guess they end 2.4 deg / 1.5 m
  // off at either resolution), so the prior is 3 deg / 0.3 m around a guess 1 deg / 0.1 m off.
  lcec::sim::StreetOptions street;
  street.scenes = 3;
  street.supersample = 1;
  street.camera = lcec::sim::kitti_like_camera().scaled(2.0);
  const lcec::sim::StreetSequence sequence = lcec::sim::make_street_sequence(street);
  lcec::Random random(3);
  lcec::CalibrationOptions options;
  options.prior = lcec::MountingPrior{lcec::perturbed_pose(sequence.T_camera_lidar, 1.0, 0.1, random), 3.0, 0.3};
  lcec::Calibrator<double> calibrator(sequence.camera, options);
  CHECK(calibrator.working_camera().width() == 1280);
  CHECK(calibrator.working_camera().height() == 386);
  CHECK(calibrator.working_camera().fx() == doctest::Approx(sequence.camera.fx() * 1280.0 / 2484.0));
  for (const auto& scene : sequence.scenes) calibrator.add_scene(scene.cloud, scene.image);
  const lcec::CalibrationResult<double> result = calibrator.solve();
  REQUIRE_MESSAGE(result.ok(), std::string(lcec::to_string(result.status)) << ": " << result.reason);
  const lcec::CalibrationError error = lcec::calibration_error(result.T_camera_lidar, sequence.T_camera_lidar);
  // Measured: 0.078 deg / 0.025 m in 2.2 s; at full resolution (working_max_side = 0)
  // 0.167 deg / 0.016 m in 23 s (Release, 2 threads).
  MESSAGE("2484x750 at 1280x386: " << error.rotation_deg << " deg / " << error.translation_m << " m in " << result.timings.total << " s");
  CHECK(error.rotation_deg <= 0.15);
  CHECK(error.translation_m <= 0.04);
}

#if LCEC_TEST_HAVE_IO
// The whole calibration on the 10 KITTI raw frames of ../shared/data, with no initial guess.
// Measured 0.156 deg / 0.022 m (bench_calibrator); the bound is issue 7's goal, 0.25 deg / 0.05 m.
TEST_CASE("Calibrator: KITTI raw, 10 frames, no initial guess" * LCEC_REAL_DATA) {
  LCEC_REQUIRE_DATA("kitti_raw_2011_09_26");
  const lcec::FrameSequence drive = lcec::open_kitti_raw(data_path);
  REQUIRE(drive.size() >= 10);
  lcec::Calibrator<double> calibrator(drive.calibration.camera);
  for (std::size_t f = 0; f < 10; ++f) {
    calibrator.add_scene(lcec::read_velodyne_bin(drive.lidar_files[f]), lcec::read_image_rgb(drive.image_files[f]));
  }
  const lcec::CalibrationResult<double> result = calibrator.solve();
  REQUIRE_MESSAGE(result.ok(), std::string(lcec::to_string(result.status)) << ": " << result.reason);
  const lcec::CalibrationError coarse = lcec::calibration_error(result.T_coarse, drive.calibration.T_camera_lidar);
  const lcec::CalibrationError error = lcec::calibration_error(result.T_camera_lidar, drive.calibration.T_camera_lidar);
  MESSAGE("coarse " << coarse.rotation_deg << " deg / " << coarse.translation_m << " m; final " << error.rotation_deg << " deg / "
                    << error.translation_m << " m; " << result.correspondences << " correspondences, " << result.timings.total << " s");
  CHECK(error.rotation_deg <= 0.25);
  CHECK(error.translation_m <= 0.05);
  CHECK(result.correspondences > 1000);
}
#endif
