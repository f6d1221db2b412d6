#pragma once
/// \file
/// Online miscalibration monitor (issue 13; after Levinson & Thrun, RSS 2013, who detect a
/// drifted extrinsic from the edge objective). The evidence is where the dense edge alignment
/// goes from the current extrinsic: of the last `window` frames together (the window's
/// offset), and of each frame alone. The decision tests the window's offset: it must be both
/// large (the practical thresholds) and significant against the single frames' scatter (z
/// standard errors of their information-weighted mean, detail::weighted_offsets). Once the
/// window is full, its newer half is tested the same way too, and either test says drifted:
/// after a knock mid-stream the older, calibrated frames hold the whole window's alignment
/// until about half of them are gone (bench_monitor, 1 deg knocks: 5-6 frames' delay with the
/// whole window alone, ~3 with both; the false alarms at the truth were the same).
/// Why a joint alignment, and the single frames only as the yardstick: a single frame pins the
/// roll about the optical axis poorly. From 1 deg off, the street's frames went back about
/// half of the time and doubled the roll the other half, so the mean of single frames came
/// back only ~0.3 of a drift; the joint alignment of 10 frames comes back 0.8-1.1 of it on
/// KITTI raw and the street (10th-90th percentiles over bench_monitor's 1 deg trials). The
/// single frames' scatter is wide where they disagree, which keeps a window of a few frames
/// from alarming on its joint minimum's own bias.

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <iterator>
#include <optional>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include "lcec/alignment/edge_alignment.hpp"
#include "lcec/core/camera.hpp"
#include "lcec/core/error.hpp"
#include "lcec/core/finite.hpp"
#include "lcec/core/image.hpp"
#include "lcec/core/point_traits.hpp"
#include "lcec/core/se3.hpp"
#include "lcec/pipeline/quality.hpp"
#include "lcec/projection/pinhole_view.hpp"

namespace lcec {

enum class MonitorDecision {
  calibrated,           ///< the recent frames agree with the extrinsic
  drifted,              ///< they consistently prefer another one (reason says by how much)
  not_enough_evidence,  ///< too few usable frames in the window (reason says why)
};

inline const char* to_string(MonitorDecision decision) noexcept {
  switch (decision) {
    case MonitorDecision::calibrated: return "calibrated";
    case MonitorDecision::drifted: return "drifted";
    case MonitorDecision::not_enough_evidence: return "not_enough_evidence";
  }
  return "unknown";
}

struct MonitorOptions {
  /// Frames the test looks back over (and, once full, its newer window / 2 as well). They are
  /// kept for their joint alignment: each holds its distance fields (8 bins at half
  /// resolution, ~3.8 MB a KITTI frame, ~38 MB for 10).
  int window = 10;
  int min_frames = 3;  ///< usable frames in the window needed for a decision
  /// Drifted when the window's offset exceeds one of these (practical size)...
  double drift_rotation_deg = 0.3;
  double drift_centre_m = 0.15;
  /// ...by more than `z` standard errors of the single frames' scatter (significance).
  double z = 3.0;
  /// Frames with fewer LiDAR edge points are skipped (note says so). KITTI frames keep
  /// 90-150 after the linearity filter.
  int min_edge_points = 50;
  /// The per-frame alignment: one pyramid level, taus that see a 1 deg drift (~13 px at
  /// KITTI's focal length) and end fine. The image side at half resolution without the
  /// median filter (bench_monitor 20, KITTI raw / KITTI-360 / street): edge preparation
  /// 89-100 ms a frame instead of 190-215 (35-48 ms since with the Renderer reused), false
  /// alarms 0.7 / 0.7 / 0 % instead of 2.1 / 7.2 / 0 %, detection about the same. (Half resolution with the median: 76-87 %
  /// false alarms: a 5x5 median there spans 10x10 full-resolution pixels and moves edges.)
  EdgeAlignmentOptions edges = [] {
    EdgeAlignmentOptions o;
    o.first_level = 1;
    o.canny.median_size = 0;
    o.levels = 1;
    o.rotation_level = o.translation_level = 0;
    o.global_search = false;
    o.tau_schedule_px = {10.0, 5.0, 3.0};
    // Pixels for every camera: scaled to KITTI-360's focal length (552 px) the false alarms
    // there rose from 4.0 to 8.7 % (bench_monitor 20); KITTI's is the reference anyway.
    o.schedule_focal_px = 0;
    o.iterations_per_tau = 15;
    o.distance_cap_px = o.largest_tau_px() + 2 * o.coarsest_scale();  // the smallest exact cap: 10 + 2 half-resolution pixels
    o.lidar.measure_scan_line_gap = false;  // a calibration's quality report uses it, not the monitor
    return o;
  }();
  /// Where the LiDAR sits in the cloud's frame (MountingPrior::lidar_origin).
  Eigen::Vector3d lidar_origin = Eigen::Vector3d::Zero();
  /// For camera models other than PinholeCamera (a fisheye), the frames are watched through
  /// this pinhole view of the camera, as the Calibrator calibrates them.
  PinholeViewOptions pinhole_view{};

  void validate() const {
    if (window < 2) throw InvalidArgument("MonitorOptions::window must be >= 2, got " + std::to_string(window));
    if (min_frames < 2 || min_frames > window) throw InvalidArgument("MonitorOptions::min_frames must be in [2, window], got " + std::to_string(min_frames));
    const auto positive = [](double value, const char* name) {
      if (!(value > 0) || !std::isfinite(value)) throw InvalidArgument(std::string("MonitorOptions::") + name + " must be finite and > 0, got " + std::to_string(value));
    };
    positive(drift_rotation_deg, "drift_rotation_deg");
    positive(drift_centre_m, "drift_centre_m");
    positive(z, "z");
    if (min_edge_points < 6) throw InvalidArgument("MonitorOptions::min_edge_points must be >= 6");
    edges.validate();
    if (!all_finite(lidar_origin)) throw InvalidArgument("MonitorOptions::lidar_origin must be finite");
    pinhole_view.validate();
  }
};

/// What the monitor made of one frame, and its decision after it.
struct MonitorReport {
  bool used = false;           ///< the frame entered the window
  std::string note;            ///< why it did not
  PoseOffset offset;           ///< where the frame's edges put the extrinsic, from the current one
  int frames_in_window = 0;    ///< usable frames the decision rests on
  PoseOffset window_offset;    ///< where their joint edge alignment puts the extrinsic, from the current one
  PoseOffset recent_offset;    ///< the same for the window's newer half, once the window is full (NaN before)
  MonitorDecision decision = MonitorDecision::not_enough_evidence;
  std::string reason;
};

/// Watches a stream of frames for a drifted T_camera_lidar. Not thread-safe: one caller.
///   MiscalibrationMonitor<double> monitor(camera, T_camera_lidar);
///   for (each frame) if (monitor.push(cloud, image).decision == MonitorDecision::drifted) ...
/// `Camera` is any camera model; one other than PinholeCamera is watched through its pinhole
/// view (MonitorOptions::pinhole_view), each image resampled into it.
template <class Scalar = double, class Camera = PinholeCamera<Scalar>>
class MiscalibrationMonitor {
 public:
  /// Throws InvalidArgument for a non-finite or non-rigid T_camera_lidar or bad options.
  MiscalibrationMonitor(const Camera& camera, const Isometry3<Scalar>& T_camera_lidar, const MonitorOptions& options = {})
      : camera_(camera), options_(options), edge_camera_(edge_camera_of(camera, options)) {
    check_camera_model<Camera>();
    set_extrinsic(T_camera_lidar);
  }

  /// A new extrinsic to watch (e.g. after a re-calibration): the window starts empty.
  void set_extrinsic(const Isometry3<Scalar>& T_camera_lidar) {
    if (!all_finite(T_camera_lidar.matrix()) || !is_rotation(Eigen::Matrix<Scalar, 3, 3>(T_camera_lidar.linear()), Scalar(1e-4))) {
      throw InvalidArgument("MiscalibrationMonitor: T_camera_lidar must be finite with a rotation part");
    }
    T_ = T_camera_lidar;
    view_ = levelled_edge_view(T_, options_.edges.view_heading_step_deg, Eigen::Matrix<Scalar, 3, 1>(options_.lidar_origin.template cast<Scalar>()));
    frames_.clear();
    offsets_.clear();
    information_.clear();
    window_offset_ = recent_offset_ = PoseOffset{};
  }
  const Isometry3<Scalar>& extrinsic() const noexcept { return T_; }

  /// One frame (the image at the camera's size). Throws InvalidArgument naming the input for
  /// an empty or non-finite cloud or a wrong-size image.
  template <class Cloud>
  MonitorReport push(const Cloud& cloud, const Image<Rgb8>& image) {
    std::size_t count = 0;
    for (const auto& p : cloud) {
      if (!all_finite(point_xyz<float>(p))) throw InvalidArgument("MiscalibrationMonitor::push: cloud point " + std::to_string(count) + " has a non-finite coordinate");
      ++count;
    }
    if (count == 0) throw InvalidArgument("MiscalibrationMonitor::push: the cloud is empty");
    if (image.width() != camera_.width() || image.height() != camera_.height()) {
      throw InvalidArgument("MiscalibrationMonitor::push: the image is " + std::to_string(image.width()) + "x" + std::to_string(image.height()) +
                            ", the camera " + std::to_string(camera_.width()) + "x" + std::to_string(camera_.height()));
    }
    if (pinhole_view_) return push(prepare_edge_frame(cloud, resample(image, *pinhole_view_), edge_camera_, view_, options_.edges, renderer_));
    return push(prepare_edge_frame(cloud, image, edge_camera_, view_, options_.edges, renderer_));
  }

  /// A frame already prepared with prepare_edge_frame(cloud, image, edge_camera(), view(), options().edges).
  MonitorReport push(EdgeFrame<Scalar> frame) {
    MonitorReport report;
    if (static_cast<int>(frame.size()) < options_.min_edge_points) {
      report.note = std::to_string(frame.size()) + " LiDAR edge points, fewer than MonitorOptions::min_edge_points = " + std::to_string(options_.min_edge_points);
    } else {
      std::vector<EdgeFrame<Scalar>> one;
      one.push_back(std::move(frame));
      const Isometry3<Scalar> aligned = refine_edge_alignment(one, edge_camera_, T_, detail::camera_centre(T_), options_.edges);
      report.offset = pose_offset(aligned, T_);
      const double last_tau = options_.edges.tau_schedule_px.back() * options_.edges.schedule_scale(edge_camera_);
      const detail::Matrix6d information = detail::edge_information(one, edge_camera_, aligned, last_tau);
      report.used = report.offset.finite() && all_finite(information);
      if (!report.used) report.note = "the frame's alignment is not finite";
      if (report.used) {
        frames_.push_back(std::move(one.front()));
        offsets_.push_back(report.offset);
        information_.push_back(information);
        if (static_cast<int>(frames_.size()) > options_.window) {
          frames_.erase(frames_.begin());
          offsets_.erase(offsets_.begin());
          information_.erase(information_.begin());
        }
        align_windows();
      }
    }
    decide(report);
    return report;
  }

  /// The decision on the current window (not_enough_evidence before min_frames usable frames).
  MonitorReport decision() const {
    MonitorReport report;
    decide(report);
    return report;
  }

  /// The LiDAR edge view frames are prepared for.
  const Isometry3<Scalar>& view() const noexcept { return view_; }
  /// The pinhole camera the edges are compared in: the camera itself, or its pinhole view.
  const PinholeCamera<Scalar>& edge_camera() const noexcept { return edge_camera_; }
  const MonitorOptions& options() const noexcept { return options_; }

 private:
  // Validates the options first: the view needs valid ones.
  PinholeCamera<Scalar> edge_camera_of(const Camera& camera, const MonitorOptions& options) {
    options.validate();
    if constexpr (detail::is_pinhole_camera<Camera>::value) {
      return camera.template cast<Scalar>();
    } else {
      static_assert(std::is_same<typename Camera::scalar, Scalar>::value, "MiscalibrationMonitor: a camera model other than PinholeCamera must have the monitor's Scalar");
      pinhole_view_ = make_pinhole_view(camera, options.pinhole_view);
      return pinhole_view_->camera;
    }
  }

  // The joint alignments the decision tests: of the whole window (from min_frames frames on)
  // and, once the window is full, of its newer half (when that has min_frames frames).
  void align_windows() {
    const std::size_t k = frames_.size(), half = k / 2;
    window_offset_ = static_cast<int>(k) >= options_.min_frames ? joint_offset(frames_) : PoseOffset{};
    recent_offset_ = PoseOffset{};
    if (static_cast<int>(k) < options_.window || static_cast<int>(half) < options_.min_frames) return;
    // The newer half moves into a vector of its own for the call and back after it (the
    // frames' buffers move, no pixel is copied).
    std::vector<EdgeFrame<Scalar>> recent(std::make_move_iterator(frames_.end() - static_cast<std::ptrdiff_t>(half)), std::make_move_iterator(frames_.end()));
    const auto put_back = [&] { std::move(recent.begin(), recent.end(), frames_.end() - static_cast<std::ptrdiff_t>(half)); };
    try {
      recent_offset_ = joint_offset(recent);
    } catch (...) {
      put_back();
      throw;
    }
    put_back();
  }

  PoseOffset joint_offset(const std::vector<EdgeFrame<Scalar>>& frames) const {
    return pose_offset(refine_edge_alignment(frames, edge_camera_, T_, detail::camera_centre(T_), options_.edges), T_);
  }

  // The test of one joint offset against the single frames from `first` on.
  struct WindowTest {
    bool ok = false, drifted = false;
    std::string reason;
  };
  WindowTest test_window(std::size_t first, const PoseOffset& joint) const {
    WindowTest test;
    const auto from = static_cast<std::ptrdiff_t>(first);
    const detail::WeightedOffsets weighted = detail::weighted_offsets(std::vector<PoseOffset>(offsets_.begin() + from, offsets_.end()),
                                                                      std::vector<detail::Matrix6d>(information_.begin() + from, information_.end()), true);
    if (!weighted.ok || !joint.finite()) {
      test.reason = !weighted.ok ? "the window's frames do not pin every axis together (singular information)" : "the window's joint alignment is not finite";
      return test;
    }
    const Eigen::Vector3d r = joint.rotation_deg, c = joint.centre_m;
    // The single frames' standard errors along the joint offset's own direction.
    const Eigen::Vector3d dir_r = r.normalized(), dir_c = c.normalized();
    const double se_r = std::sqrt(std::max(0.0, dir_r.dot(weighted.covariance.topLeftCorner<3, 3>() * dir_r)));
    const double se_c = std::sqrt(std::max(0.0, dir_c.dot(weighted.covariance.bottomRightCorner<3, 3>() * dir_c)));
    test.ok = true;
    test.drifted = (r.norm() > options_.drift_rotation_deg && r.norm() > options_.z * se_r) || (c.norm() > options_.drift_centre_m && c.norm() > options_.z * se_c);
    test.reason = "offset of the joint alignment of " + std::to_string(offsets_.size() - first) + " frames: " + std::to_string(r.norm()) + " deg (+- " +
                  std::to_string(se_r) + "), " + std::to_string(c.norm()) + " m (+- " + std::to_string(se_c) + ")";
    return test;
  }

  void decide(MonitorReport& report) const {
    const int k = static_cast<int>(frames_.size());
    report.frames_in_window = k;
    if (k < options_.min_frames) {
      report.decision = MonitorDecision::not_enough_evidence;
      report.reason = std::to_string(k) + " usable frame(s) in the window, a decision needs " + std::to_string(options_.min_frames);
      return;
    }
    const WindowTest whole = test_window(0, window_offset_);
    if (!whole.ok) {
      report.decision = MonitorDecision::not_enough_evidence;
      report.reason = whole.reason;
      return;
    }
    report.window_offset = window_offset_;
    report.recent_offset = recent_offset_;
    report.reason = whole.reason;
    bool drifted = whole.drifted;
    if (recent_offset_.finite()) {
      const WindowTest recent = test_window(offsets_.size() - offsets_.size() / 2, recent_offset_);
      if (recent.ok) {
        drifted = drifted || recent.drifted;
        report.reason += "; newer half: " + recent.reason;
      }
    }
    report.decision = drifted ? MonitorDecision::drifted : MonitorDecision::calibrated;
  }

  Camera camera_;
  MonitorOptions options_;
  std::optional<PinholeView<Scalar>> pinhole_view_;  // models other than PinholeCamera
  PinholeCamera<Scalar> edge_camera_;
  Isometry3<Scalar> T_ = Isometry3<Scalar>::Identity();
  Isometry3<Scalar> view_ = Isometry3<Scalar>::Identity();
  // The window's usable frames, oldest first, with each one's own offset and its information
  // there; the three stay in step.
  std::vector<EdgeFrame<Scalar>> frames_;
  std::vector<PoseOffset> offsets_;
  std::vector<detail::Matrix6d> information_;
  PoseOffset window_offset_;  // of frames_' joint alignment; NaN below min_frames
  PoseOffset recent_offset_;  // of the newer half's, once the window is full; NaN before
  Renderer<Scalar> renderer_;  // the LiDAR edge view's buffers, reused frame to frame
};

}  // namespace lcec
