#include "lcec/pipeline/online_calibrator.hpp"

#include <doctest/doctest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstring>
#include <limits>
#include <memory>
#include <mutex>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "lcec/core/metrics.hpp"
#include "lcec/sim/street.hpp"
#include "test_helpers.hpp"

namespace {

using lcec::test::contains;
using lcec::test::message_of;

/// test_calibrator's street: ten scenes 7 m apart, 64 beams, seed 0, one camera ray per pixel.
const lcec::sim::StreetSequence& street() {
  static const lcec::sim::StreetSequence sequence = [] {
    lcec::sim::StreetOptions options;
    options.scenes = 10;
    options.supersample = 1;
    return lcec::sim::make_street_sequence(options);
  }();
  return sequence;
}

/// The rig knocked by 1 deg and 5 cm (within the monitor's reach: a 2 deg knock left its window's mean
/// offset at 0.5-0.7 deg +- 0.4, its per-frame alignments do not reach that far): clouds are moved by it, the truth becomes truth * bump^-1.
lcec::Isometry3d bump() {
  lcec::Isometry3d T = lcec::Isometry3d::Identity();
  T.linear() = Eigen::AngleAxisd(1.0 * EIGEN_PI / 180.0, Eigen::Vector3d(0.3, 1.0, 0.2).normalized()).toRotationMatrix();
  T.translation() = Eigen::Vector3d(0.03, -0.02, 0.03);
  return T;
}

std::vector<lcec::PointXYZI> moved(const std::vector<lcec::PointXYZI>& cloud, const lcec::Isometry3d& T) {
  std::vector<lcec::PointXYZI> out = cloud;
  for (lcec::PointXYZI& p : out) {
    const Eigen::Vector3d q = T * Eigen::Vector3d(p.x, p.y, p.z);
    p.x = static_cast<float>(q.x());
    p.y = static_cast<float>(q.y());
    p.z = static_cast<float>(q.z());
  }
  return out;
}

bool same_bits(const lcec::Isometry3d& a, const lcec::Isometry3d& b) { return std::memcmp(a.matrix().data(), b.matrix().data(), 16 * sizeof(double)) == 0; }

lcec::OnlineOptions quiet_options() {
  lcec::OnlineOptions options;
  options.monitor = false;
  return options;
}

}  // namespace

TEST_CASE("OnlineCalibrator: a rejected frame names itself and changes nothing") {
  const lcec::sim::StreetSequence& sequence = street();
  lcec::OnlineCalibrator<double> online(sequence.camera, {}, quiet_options());
  const auto& scene = sequence.scenes[0];
  REQUIRE(online.push(scene.cloud, scene.image, 1.0, scene.T_world_lidar).action == lcec::PushAction::candidate);

  const std::vector<lcec::PointXYZI> empty;
  CHECK(contains(message_of<lcec::InvalidArgument>([&] { online.push(empty, scene.image, 2.0); }), "frame 1 (t = 2.000000 s): the cloud is empty"));
  std::vector<lcec::PointXYZI> with_nan = scene.cloud;
  with_nan[11].z = std::numeric_limits<float>::quiet_NaN();
  CHECK(contains(message_of<lcec::InvalidArgument>([&] { online.push(with_nan, scene.image, 2.0); }), "frame 1 (t = 2.000000 s): cloud point 11 has a non-finite"));
  CHECK(contains(message_of<lcec::InvalidArgument>([&] { online.push(scene.cloud, lcec::Image<lcec::Rgb8>(64, 32), 2.0); }), "frame 1 (t = 2.000000 s): the image is 64x32"));
  CHECK(contains(message_of<lcec::InvalidArgument>([&] { online.push(scene.cloud, scene.image, 1.0); }), "not after the previous frame's (1.000000 s)"));
  CHECK(contains(message_of<lcec::InvalidArgument>([&] { online.push(scene.cloud, scene.image, 0.5); }), "not after the previous frame's"));
  CHECK(contains(message_of<lcec::InvalidArgument>([&] { online.push(scene.cloud, scene.image, std::numeric_limits<double>::quiet_NaN()); }),
                 "timestamp is not finite"));
  lcec::Isometry3d nan_pose = scene.T_world_lidar;
  nan_pose.translation().y() = std::numeric_limits<double>::quiet_NaN();
  CHECK(contains(message_of<lcec::InvalidArgument>([&] { online.push(scene.cloud, scene.image, 2.0, nan_pose); }), "T_world_lidar must be finite"));
  lcec::Isometry3d sheared = scene.T_world_lidar;
  sheared.linear()(0, 1) += 0.1;
  CHECK_THROWS_AS(online.push(scene.cloud, scene.image, 2.0, sheared), lcec::InvalidArgument);

  const lcec::OnlineStatus status = online.status();
  CHECK(status.frames == 1);
  CHECK(status.candidates == 1);
  // The next good frame is frame 1, compared with frame 0 only.
  const lcec::PushReport next = online.push(scene.cloud, scene.image, 2.0, scene.T_world_lidar);
  CHECK(next.frame == 1);
  CHECK(next.action == lcec::PushAction::skipped);
  CHECK(contains(next.reason, "from frame 0"));
  CHECK(online.estimate().status == lcec::CalibrationStatus::no_scenes);
  CHECK(contains(online.estimate().reason, "3 needed"));
}

TEST_CASE("OnlineOptions: a bad field is named") {
  const auto fails = [](auto change, const char* field) {
    lcec::OnlineOptions options;
    change(options);
    CHECK(contains(message_of<lcec::InvalidArgument>([&] { options.validate(); }), field));
  };
  fails([](lcec::OnlineOptions& o) { o.max_scenes = 0; }, "max_scenes");
  fails([](lcec::OnlineOptions& o) { o.min_scenes = 11; }, "min_scenes");
  fails([](lcec::OnlineOptions& o) { o.min_travel_m = -1; }, "min_travel_m");
  fails([](lcec::OnlineOptions& o) { o.min_turn_deg = std::numeric_limits<double>::infinity(); }, "min_turn_deg");
  fails([](lcec::OnlineOptions& o) { o.max_image_correlation = 1.5; }, "max_image_correlation");
  fails([](lcec::OnlineOptions& o) { o.thumbnail_width = 2; }, "thumbnail_width");
  fails([](lcec::OnlineOptions& o) { o.max_pending = 0; }, "max_pending");
  fails([](lcec::OnlineOptions& o) { o.monitor_options.window = 1; }, "window");
  lcec::OnlineOptions bad;
  bad.max_scenes = 0;
  CHECK_THROWS_AS(lcec::OnlineCalibrator<double>(street().camera, {}, bad), lcec::InvalidArgument);
}

TEST_CASE("OnlineCalibrator: a car waiting at a red light adds no candidates; driving on does") {
  const lcec::sim::StreetSequence& sequence = street();
  lcec::OnlineCalibrator<double> online(sequence.camera, {}, quiet_options());
  const auto& scene = sequence.scenes[0];
  CHECK(online.push(scene.cloud, scene.image, 0.0, scene.T_world_lidar).action == lcec::PushAction::candidate);
  lcec::Isometry3d waiting = scene.T_world_lidar;
  for (int k = 1; k <= 5; ++k) {
    waiting.translation().x() += 0.01;  // creeping forward, 1 cm a frame
    const lcec::PushReport report = online.push(scene.cloud, scene.image, 0.1 * k, waiting);
    CHECK(report.action == lcec::PushAction::skipped);
    CHECK(contains(report.reason, "like a pending candidate"));
  }
  // Turning on the spot by more than min_turn_deg is new.
  lcec::Isometry3d turned = waiting;
  turned.linear() = Eigen::AngleAxisd(12.0 * EIGEN_PI / 180.0, Eigen::Vector3d::UnitZ()).toRotationMatrix() * turned.linear();
  CHECK(online.push(scene.cloud, scene.image, 0.6, turned).action == lcec::PushAction::candidate);
  // 2.5 m on is new, also against the kept scene once the first candidate is ranked.
  const auto& next = sequence.scenes[1];
  const std::vector<lcec::WorkReport> reports = online.work_until_idle();
  REQUIRE(reports.size() == 2);
  CHECK(reports[0].kind == lcec::WorkKind::assessed);
  CHECK(reports[0].frame == 0);
  CHECK(contains(reports[0].message, "kept"));
  lcec::Isometry3d moved_on = scene.T_world_lidar;
  moved_on.translation().x() += 1.0;
  CHECK(contains(online.push(next.cloud, next.image, 0.7, moved_on).reason, "like kept scene"));
  moved_on.translation().x() += 1.5;
  CHECK(online.push(next.cloud, next.image, 0.8, moved_on).action == lcec::PushAction::candidate);
  const lcec::OnlineStatus status = online.status();
  CHECK(status.frames == 9);
  CHECK(status.candidates == 3);
  CHECK(status.scenes == 2);
  CHECK(status.pending);
}

TEST_CASE("OnlineCalibrator: without poses, a frame like a kept one by its image is skipped") {
  const lcec::sim::StreetSequence& sequence = street();
  const auto& scene = sequence.scenes[0];
  // The same picture brighter and with other noise correlates ~1; the next scene's does not.
  lcec::Image<lcec::Rgb8> brighter = scene.image;
  for (int v = 0; v < brighter.height(); ++v) {
    for (int u = 0; u < brighter.width(); ++u) {
      lcec::Rgb8& p = brighter(u, v);
      const auto lift = [&](std::uint8_t c) { return static_cast<std::uint8_t>(std::min(255, c * 9 / 10 + 20 + (u * 7 + v * 3) % 5)); };
      p = lcec::Rgb8{lift(p.r), lift(p.g), lift(p.b)};
    }
  }
  const std::vector<float> a = lcec::detail::image_thumbnail(scene.image, 48);
  CHECK(a.size() == static_cast<std::size_t>(48 * 14));  // 48 x round(48 * 375 / 1242)
  CHECK(lcec::detail::thumbnail_correlation(a, a) == doctest::Approx(1.0).epsilon(1e-6));
  const double same_picture = lcec::detail::thumbnail_correlation(a, lcec::detail::image_thumbnail(brighter, 48));
  const double next_scene = lcec::detail::thumbnail_correlation(a, lcec::detail::image_thumbnail(sequence.scenes[1].image, 48));
  MESSAGE("correlation: brighter copy " << same_picture << ", next scene " << next_scene);
  CHECK(same_picture > 0.99);
  CHECK(next_scene < 0.9);

  lcec::OnlineCalibrator<double> online(sequence.camera, {}, quiet_options());
  CHECK(online.push(scene.cloud, scene.image, 0.0).action == lcec::PushAction::candidate);
  const lcec::PushReport copy = online.push(scene.cloud, brighter, 0.1);
  CHECK(copy.action == lcec::PushAction::skipped);
  CHECK(contains(copy.reason, "correlates"));
  CHECK(online.push(sequence.scenes[1].cloud, sequence.scenes[1].image, 0.2).action == lcec::PushAction::candidate);
}

TEST_CASE("OnlineCalibrator: at most max_scenes are kept, the densest by the discriminator") {
  const lcec::sim::StreetSequence& sequence = street();
  lcec::OnlineOptions options = quiet_options();
  options.max_scenes = options.min_scenes = 2;
  options.max_pending = 4;
  lcec::OnlineCalibrator<double> online(sequence.camera, {}, options);
  for (int t = 0; t < 4; ++t) {
    const auto& scene = sequence.scenes[static_cast<std::size_t>(t)];
    REQUIRE(online.push(scene.cloud, scene.image, t, scene.T_world_lidar).action == lcec::PushAction::candidate);
  }
  // Ranking comes before solving: four assessments, then the solve would be next.
  for (int k = 0; k < 4; ++k) {
    const lcec::WorkReport report = online.work();
    CHECK(report.kind == lcec::WorkKind::assessed);
    CHECK(report.frame == k);
    MESSAGE(report.message);
  }
  CHECK(online.status().scenes == 2);

  // Brute force: the discriminator on every scene, the two densest.
  lcec::Calibrator<double> batch(sequence.camera);
  std::vector<std::pair<double, int>> density;
  for (int t = 0; t < 4; ++t) {
    batch.add_scene(sequence.scenes[static_cast<std::size_t>(t)].cloud, sequence.scenes[static_cast<std::size_t>(t)].image);
    const lcec::SceneDiscrimination<double>& d = batch.discriminate_scene(static_cast<std::size_t>(t));
    density.emplace_back(std::sqrt(d.camera_rgb.rho * d.lidar_intensity.rho), t);
  }
  std::sort(density.rbegin(), density.rend());
  std::vector<int> kept = online.status().kept_frames, densest = {density[0].second, density[1].second};
  std::sort(kept.begin(), kept.end());
  std::sort(densest.begin(), densest.end());
  CHECK(kept == densest);
  CHECK(density[1].first > density[2].first);  // the premise: no tie at the cut
}

TEST_CASE("OnlineCalibrator: the estimate is the batch calibration of the kept scenes; a bumped rig is caught and re-calibrated") {
  const lcec::sim::StreetSequence& sequence = street();
  lcec::OnlineOptions options;
  options.max_scenes = options.min_scenes = 3;
  lcec::OnlineCalibrator<double> online(sequence.camera, {}, options);
  double time = 0;
  for (std::size_t t = 0; t < 3; ++t) {
    online.push(sequence.scenes[t].cloud, sequence.scenes[t].image, time += 0.1, sequence.scenes[t].T_world_lidar);
    online.work_until_idle();
  }
  const lcec::CalibrationResult<double> estimate = online.estimate();
  REQUIRE_MESSAGE(estimate.ok(), std::string(lcec::to_string(estimate.status)) << ": " << estimate.reason);
  CHECK(online.status().solves == 1);

  // Its twin: the batch Calibrator on the same scenes (it runs the discriminator itself;
  // the online one reused the ranking's).
  lcec::Calibrator<double> batch(sequence.camera);
  for (std::size_t t = 0; t < 3; ++t) batch.add_scene(sequence.scenes[t].cloud, sequence.scenes[t].image);
  const lcec::CalibrationResult<double> twin = batch.solve();
  CHECK(same_bits(estimate.T_camera_lidar, twin.T_camera_lidar));
  CHECK(estimate.quality.verdict == twin.quality.verdict);
  const lcec::CalibrationError error = lcec::calibration_error(estimate.T_camera_lidar, sequence.T_camera_lidar);
  MESSAGE("3 scenes: " << error.rotation_deg << " deg / " << error.translation_m << " m");
  CHECK(error.rotation_deg < 0.3);
  CHECK(error.translation_m < 0.05);

  // Still calibrated: the same drive again is watched, not re-ranked.
  for (std::size_t t = 0; t < 3; ++t) {
    CHECK(online.push(sequence.scenes[t].cloud, sequence.scenes[t].image, time += 0.1, sequence.scenes[t].T_world_lidar).action ==
          lcec::PushAction::skipped);
    online.work_until_idle();
  }
  CHECK(online.status().monitor.decision == lcec::MonitorDecision::calibrated);
  // Standing still adds no evidence: a frame like the last monitored one is not monitored.
  CHECK(online.push(sequence.scenes[2].cloud, sequence.scenes[2].image, time += 0.1, sequence.scenes[2].T_world_lidar).action ==
        lcec::PushAction::skipped);
  CHECK(online.work_until_idle().empty());

  // Knocked: the monitor reports drift within its window and the calibration starts over.
  const lcec::Isometry3d knock = bump();
  const lcec::Isometry3d bumped_truth = sequence.T_camera_lidar * knock.inverse();
  int frames_to_detect = 0;
  for (int k = 0; k < 10 && online.status().recalibrations == 0; ++k) {
    const auto& scene = sequence.scenes[static_cast<std::size_t>(k % 3)];
    online.push(moved(scene.cloud, knock), scene.image, time += 0.1, scene.T_world_lidar);
    online.work_until_idle();
    frames_to_detect = k + 1;
  }
  MESSAGE("drift detected after " << frames_to_detect << " frames");
  REQUIRE(online.status().recalibrations == 1);
  CHECK(frames_to_detect <= 10);  // the goal; measured 9 (the window starts with 3 frames from before the knock)
  CHECK(online.status().scenes == 0);
  const lcec::CalibrationResult<double> stale = online.estimate();
  CHECK(stale.status == lcec::CalibrationStatus::unreliable);
  CHECK(contains(stale.reason, "drift detected"));
  CHECK(same_bits(stale.T_camera_lidar, estimate.T_camera_lidar));

  // The next three scenes of the drive calibrate the knocked rig.
  const int first_after = online.status().frames;
  for (std::size_t t = 3; t < 6; ++t) {
    online.push(moved(sequence.scenes[t].cloud, knock), sequence.scenes[t].image, time += 0.1, sequence.scenes[t].T_world_lidar);
    online.work_until_idle();
  }
  const lcec::CalibrationResult<double> recovered = online.estimate();
  REQUIRE_MESSAGE(recovered.ok(), std::string(lcec::to_string(recovered.status)) << ": " << recovered.reason);
  const lcec::CalibrationError after = lcec::calibration_error(recovered.T_camera_lidar, bumped_truth);
  MESSAGE("after the knock: " << after.rotation_deg << " deg / " << after.translation_m << " m");
  CHECK(after.rotation_deg < 0.3);
  CHECK(after.translation_m < 0.05);
  CHECK(online.status().kept_frames == std::vector<int>{first_after, first_after + 1, first_after + 2});
}

/// A segmenter that holds work() inside it until released, and finds nothing.
struct GateSegmenter {
  struct Gate {
    std::mutex mutex;
    std::condition_variable changed;
    bool entered = false, released = false;
  };
  std::shared_ptr<Gate> gate = std::make_shared<Gate>();
  std::vector<lcec::Mask> operator()(const lcec::Image<float>&, lcec::ImageKind) const {
    std::unique_lock<std::mutex> lock(gate->mutex);
    gate->entered = true;
    gate->changed.notify_all();
    gate->changed.wait(lock, [&] { return gate->released; });
    return {};
  }
};

TEST_CASE("OnlineCalibrator: while work() runs on another thread, push(), estimate() and status() answer and a second work() is busy") {
  const lcec::sim::StreetSequence& sequence = street();
  const GateSegmenter segmenter;
  lcec::OnlineCalibrator<double, GateSegmenter> online(sequence.camera, {}, quiet_options(), segmenter);
  CHECK(online.work().kind == lcec::WorkKind::idle);
  CHECK_FALSE(online.wait_for_work(std::chrono::milliseconds(1)));
  online.push(sequence.scenes[0].cloud, sequence.scenes[0].image, 0.0);
  CHECK(online.wait_for_work(std::chrono::milliseconds(1)));

  lcec::WorkReport ranked;
  std::thread worker([&] { ranked = online.work(); });
  {
    std::unique_lock<std::mutex> lock(segmenter.gate->mutex);
    segmenter.gate->changed.wait(lock, [&] { return segmenter.gate->entered; });
  }
  // The worker is inside the segmenter now.
  CHECK(online.status().working);
  CHECK(online.work().kind == lcec::WorkKind::busy);
  CHECK(contains(online.push(sequence.scenes[0].cloud, sequence.scenes[0].image, 0.05).reason, "like the candidate being ranked"));
  CHECK(online.push(sequence.scenes[1].cloud, sequence.scenes[1].image, 0.1).action == lcec::PushAction::candidate);
  CHECK(online.status().frames == 3);
  CHECK(online.estimate().status == lcec::CalibrationStatus::no_scenes);
  {
    const std::lock_guard<std::mutex> lock(segmenter.gate->mutex);
    segmenter.gate->released = true;
  }
  segmenter.gate->changed.notify_all();
  worker.join();
  CHECK_FALSE(online.status().working);
  CHECK(ranked.kind == lcec::WorkKind::assessed);
  CHECK(contains(ranked.message, "not kept: no features"));
  CHECK(online.status().scenes == 0);
}

/// A segmenter that fails.
struct ThrowingSegmenter {
  std::vector<lcec::Mask> operator()(const lcec::Image<float>&, lcec::ImageKind) const { throw std::runtime_error("segmenter down"); }
};

TEST_CASE("OnlineCalibrator: a callable that throws in work() leaves the kept scenes as they were") {
  const lcec::sim::StreetSequence& sequence = street();
  lcec::OnlineCalibrator<double, ThrowingSegmenter> online(sequence.camera, {}, quiet_options());
  online.push(sequence.scenes[0].cloud, sequence.scenes[0].image, 0.0);
  CHECK_THROWS_WITH_AS(online.work(), "segmenter down", std::runtime_error);
  const lcec::OnlineStatus status = online.status();
  CHECK(status.scenes == 0);
  CHECK_FALSE(status.working);
  CHECK_FALSE(status.pending);
  // The dropped candidate no longer shadows its copies.
  CHECK(online.push(sequence.scenes[0].cloud, sequence.scenes[0].image, 0.1).action == lcec::PushAction::candidate);
}
