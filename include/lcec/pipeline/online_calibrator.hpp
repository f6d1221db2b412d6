#pragma once
/// \file
/// Streaming calibration for SLAM and fusion hosts (issue 15): frames are pushed as they
/// arrive, a few of them are kept as scenes, and the current estimate is there at any time.
///
///   OnlineCalibrator<double> online(camera);
///   // the host's loop:             // a thread of the host's (or the same loop when idle):
///   online.push(cloud, image, t);    while (running) if (!online.work().did_something()) online.wait_for_work(50ms);
///   online.estimate();               // the latest CalibrationResult, with its quality verdict
///
/// push() only checks and copies the frame and decides on cheap grounds whether it is new
/// enough to be a candidate scene: a pose (the host's odometry, T_world_lidar) at least
/// min_travel_m or min_turn_deg from every kept scene, or without poses an image that
/// differs from theirs (a thumbnail's correlation), so a car waiting at a red light does not
/// fill the buffer with copies. work() does the rest, one unit per call: the miscalibration
/// monitor on the latest frame, the scene discriminator on a candidate (its feature density,
/// Eq. 2, ranks the scenes: at most max_scenes are kept, the least dense dropped), or a solve
/// over the kept scenes. Once max_scenes are kept and a solve says `success`, the monitor
/// watches the stream (frames new against the last one it saw: a car standing still adds the
/// same evidence again); when it reports drift, the scenes (taken with the old mounting) are
/// dropped and the calibration starts over from the frames that follow, its prior centred on
/// the last `success`. Not before the buffer is full: on KITTI raw a 3-scene `success` 0.45 deg
/// off was `drifted` to the monitor (0.65 deg), which judges the estimate as much as the mounting.
///
/// Threads. No thread is started here. push(), estimate(), status() and wait_for_work() may
/// be called from any thread, concurrently with work(); they hold an internal lock only for
/// copies, never during work()'s stages. work() runs on the thread that calls it; calls must
/// not overlap (one that would returns WorkKind::busy at once). The segmenter, the depth
/// estimator and the camera model are called only inside work(), from its thread and, unless
/// CalibrationOptions::num_threads = 1, from the worker threads of the solve it runs (see
/// Calibrator): they must then be safe to call concurrently. When work() is called until it
/// is idle after every push (work_until_idle()), the results depend only on the frames and
/// the options; with a worker of its own pace, which frames a busy worker skips
/// (`superseded`) depends on timing.

#include <Eigen/Core>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <deque>
#include <limits>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "lcec/core/error.hpp"
#include "lcec/core/finite.hpp"
#include "lcec/core/image.hpp"
#include "lcec/core/se3.hpp"
#include "lcec/pipeline/calibrator.hpp"
#include "lcec/pipeline/monitor.hpp"

namespace lcec {

struct OnlineOptions {
  /// Scenes kept for the calibration (memory bound: each holds its cloud and working image).
  int max_scenes = 10;
  /// Scenes needed before the first solve.
  int min_scenes = 3;
  /// With poses: a frame is a candidate when it is at least this far from every kept scene
  /// and pending candidate in travel or in heading.
  double min_travel_m = 2.0;
  double min_turn_deg = 10.0;
  /// Without poses: a frame is a candidate when its thumbnail's correlation with every kept
  /// scene's and pending candidate's is below this (1 = the same picture). Measured: a
  /// simulated standing car 1.000; the shared KITTI raw drive (slow traffic, frames 0.4 s
  /// apart) 0.91-0.98 between neighbours, KITTI-360 (0.5 s) 0.55-0.90. At 0.9 the online
  /// calibrator kept every other KITTI raw frame and ended 0.61 deg off.
  double max_image_correlation = 0.97;
  /// Width of the grey thumbnails compared (their height follows the image's aspect).
  int thumbnail_width = 48;
  /// Candidates waiting for work(); a newer one supersedes the oldest when full.
  int max_pending = 2;
  /// Watch the stream with the miscalibration monitor after a `success` with max_scenes kept,
  /// and start over when it reports drift.
  bool monitor = true;
  bool recalibrate_on_drift = true;
  MonitorOptions monitor_options{};

  /// Throws InvalidArgument naming the bad field.
  void validate() const {
    if (max_scenes < 1) throw InvalidArgument("OnlineOptions::max_scenes must be >= 1, got " + std::to_string(max_scenes));
    if (min_scenes < 1 || min_scenes > max_scenes) {
      throw InvalidArgument("OnlineOptions::min_scenes must be in [1, max_scenes], got " + std::to_string(min_scenes));
    }
    const auto non_negative = [](double value, const char* name) {
      if (!(value >= 0) || !std::isfinite(value)) throw InvalidArgument(std::string("OnlineOptions::") + name + " must be finite and >= 0, got " + std::to_string(value));
    };
    non_negative(min_travel_m, "min_travel_m");
    non_negative(min_turn_deg, "min_turn_deg");
    if (!(max_image_correlation > -1 && max_image_correlation <= 1)) {
      throw InvalidArgument("OnlineOptions::max_image_correlation must be in (-1, 1], got " + std::to_string(max_image_correlation));
    }
    if (thumbnail_width < 4) throw InvalidArgument("OnlineOptions::thumbnail_width must be >= 4, got " + std::to_string(thumbnail_width));
    if (max_pending < 1) throw InvalidArgument("OnlineOptions::max_pending must be >= 1, got " + std::to_string(max_pending));
    monitor_options.validate();
  }
};

/// What push() did with a frame.
enum class PushAction {
  candidate,  ///< queued for work() to rank as a scene
  skipped,    ///< not new enough (reason says like what); the monitor still sees it
};

inline const char* to_string(PushAction action) noexcept { return action == PushAction::candidate ? "candidate" : "skipped"; }

struct PushReport {
  int frame = -1;  ///< index of the frame in the stream (0 = the first accepted push)
  PushAction action = PushAction::skipped;
  std::string reason;
};

enum class WorkKind {
  idle,       ///< nothing to do
  busy,       ///< another thread is in work()
  monitored,  ///< the monitor took the latest frame
  assessed,   ///< a candidate was ranked: kept as a scene or not (message says which)
  solved,     ///< a calibration over the kept scenes
};

inline const char* to_string(WorkKind kind) noexcept {
  switch (kind) {
    case WorkKind::idle: return "idle";
    case WorkKind::busy: return "busy";
    case WorkKind::monitored: return "monitored";
    case WorkKind::assessed: return "assessed";
    case WorkKind::solved: return "solved";
  }
  return "unknown";
}

struct WorkReport {
  WorkKind kind = WorkKind::idle;
  int frame = -1;  ///< the frame it concerned (-1 for a solve)
  std::string message;
  double seconds = 0;
  bool did_something() const noexcept { return kind != WorkKind::idle && kind != WorkKind::busy; }
};

/// Counters and the monitor's last word, for a host's log.
struct OnlineStatus {
  int frames = 0;          ///< accepted pushes
  int candidates = 0;      ///< frames that passed push()'s novelty test
  int superseded = 0;      ///< candidates dropped unranked because newer ones queued behind them
  int scenes = 0;          ///< kept now
  std::vector<int> kept_frames;  ///< the frames (push indices) kept as scenes, in the calibration's scene order
  int solves = 0;
  int recalibrations = 0;  ///< drift reports that started the calibration over
  bool pending = false;    ///< work() has something to do
  bool working = false;    ///< a work() call is in progress
  MonitorReport monitor;   ///< of the last monitored frame (not_enough_evidence before any)
};

namespace detail {

/// A zero-mean, unit-norm grey thumbnail of `image`, `width` wide (area averages).
inline std::vector<float> image_thumbnail(const Image<Rgb8>& image, int width) {
  const int height = std::max(1, static_cast<int>(std::lround(static_cast<double>(width) * image.height() / image.width())));
  std::vector<double> sum(static_cast<std::size_t>(width) * static_cast<std::size_t>(height), 0.0);
  std::vector<int> count(sum.size(), 0);
  for (int v = 0; v < image.height(); ++v) {
    const std::size_t row = static_cast<std::size_t>(static_cast<long long>(v) * height / image.height()) * static_cast<std::size_t>(width);
    for (int u = 0; u < image.width(); ++u) {
      const std::size_t cell = row + static_cast<std::size_t>(static_cast<long long>(u) * width / image.width());
      const Rgb8 p = image(u, v);
      sum[cell] += 0.299 * p.r + 0.587 * p.g + 0.114 * p.b;
      ++count[cell];
    }
  }
  double mean = 0;
  for (std::size_t k = 0; k < sum.size(); ++k) {
    sum[k] /= std::max(1, count[k]);
    mean += sum[k];
  }
  mean /= static_cast<double>(sum.size());
  double norm = 0;
  for (double& value : sum) {
    value -= mean;
    norm += value * value;
  }
  norm = std::sqrt(norm);
  std::vector<float> thumbnail(sum.size(), 0.0f);
  if (norm > 0) {
    for (std::size_t k = 0; k < sum.size(); ++k) thumbnail[k] = static_cast<float>(sum[k] / norm);
  }
  return thumbnail;
}

/// Correlation of two thumbnails of image_thumbnail (1 = the same picture up to brightness).
inline double thumbnail_correlation(const std::vector<float>& a, const std::vector<float>& b) {
  double dot = 0;
  for (std::size_t k = 0; k < a.size() && k < b.size(); ++k) dot += static_cast<double>(a[k]) * b[k];
  return dot;
}

}  // namespace detail

/// Calibrates T_camera_lidar from a stream of frames (see the file comment). Template
/// parameters and options as Calibrator's; OnlineOptions add the stream's.
template <class Scalar = double, class Segmenter = GraphSegmenter, class DepthEstimator = NoDepthEstimator,
          class Camera = PinholeCamera<Scalar>>
class OnlineCalibrator {
 public:
  using BatchCalibrator = Calibrator<Scalar, Segmenter, DepthEstimator, Camera>;

  /// Throws InvalidArgument for bad options (naming the field) or a bad camera.
  explicit OnlineCalibrator(const Camera& camera, const CalibrationOptions& options = {}, const OnlineOptions& online = {},
                            Segmenter segmenter = {}, DepthEstimator depth_estimator = {})
      : camera_(camera), options_(options), online_(online), segmenter_(std::move(segmenter)), depth_estimator_(std::move(depth_estimator)) {
    online_.validate();
    start_over(options_.prior);
    result_.reason = "no scenes yet: " + std::to_string(online_.min_scenes) + " needed before the first solve";
    counters_.monitor.reason = "no frame monitored yet";
  }

  /// One frame: its cloud (any point type), its image at the camera's size, its time (s,
  /// increasing). Returns at once (the frame is copied). Throws InvalidArgument naming the
  /// frame for an empty or non-finite cloud, a wrong-size image, or a timestamp that is not
  /// finite or not after the previous frame's; a rejected frame changes nothing.
  template <class Cloud>
  PushReport push(const Cloud& cloud, const Image<Rgb8>& image, double timestamp) {
    return push_frame(cloud, image, timestamp, std::nullopt);
  }
  /// With the frame's LiDAR pose in the host's world frame (odometry or SLAM), which decides
  /// novelty instead of the image. Also throws for a pose that is not finite and rigid.
  template <class Cloud>
  PushReport push(const Cloud& cloud, const Image<Rgb8>& image, double timestamp, const Isometry3d& T_world_lidar) {
    return push_frame(cloud, image, timestamp, T_world_lidar);
  }

  /// One unit of the pending work (see the file comment), on the calling thread.
  WorkReport work() {
    std::unique_lock<std::mutex> working(work_mutex_, std::try_to_lock);
    if (!working.owns_lock()) return WorkReport{WorkKind::busy, -1, "another thread is in work()", 0};
    const auto start = std::chrono::steady_clock::now();
    set_working(true);
    struct Done {
      OnlineCalibrator* self;
      ~Done() { self->set_working(false); }
    } done{this};
    WorkReport report = monitor_step();
    if (report.kind == WorkKind::idle) report = assess_step();
    if (report.kind == WorkKind::idle) report = solve_step();
    report.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    return report;
  }

  /// work() until it is idle; returns the reports in order.
  std::vector<WorkReport> work_until_idle() {
    std::vector<WorkReport> reports;
    for (WorkReport report = work(); report.did_something(); report = work()) reports.push_back(std::move(report));
    return reports;
  }

  /// Waits until work() has something to do or `timeout` passes; true when it has.
  template <class Rep, class Period>
  bool wait_for_work(const std::chrono::duration<Rep, Period>& timeout) {
    std::unique_lock<std::mutex> lock(mutex_);
    return pending_.wait_for(lock, timeout, [&] { return has_work_locked(); });
  }

  /// The latest calibration (status no_scenes, with the reason, before the first solve).
  CalibrationResult<Scalar> estimate() const {
    const std::lock_guard<std::mutex> lock(mutex_);
    return result_;
  }

  OnlineStatus status() const {
    const std::lock_guard<std::mutex> lock(mutex_);
    OnlineStatus status = counters_;
    status.pending = has_work_locked();
    status.working = working_;
    for (const KeptScene& scene : kept_) status.kept_frames.push_back(scene.signature.frame);
    return status;
  }

  const OnlineOptions& online_options() const noexcept { return online_; }
  const CalibrationOptions& options() const noexcept { return options_; }

 private:
  /// What push() compares frames by: the pose when given, else the image's thumbnail.
  struct Signature {
    int frame = -1;
    std::optional<Isometry3d> T_world_lidar;
    std::vector<float> thumbnail;
  };
  struct Frame {
    Signature signature;
    std::vector<PointXYZI> cloud;
    Image<Rgb8> image;
  };
  using FramePtr = std::shared_ptr<const Frame>;
  struct KeptScene {
    Signature signature;
    double usefulness = 0;  // sqrt(rho camera * rho LiDAR intensity), Eq. (2)
  };

  template <class Cloud>
  PushReport push_frame(const Cloud& cloud, const Image<Rgb8>& image, double timestamp, const std::optional<Isometry3d>& pose) {
    int index = 0;
    double previous = 0;
    bool has_previous = false;
    {
      const std::lock_guard<std::mutex> lock(mutex_);
      index = counters_.frames;
      previous = last_timestamp_;
      has_previous = index > 0;
    }
    const std::string name = "OnlineCalibrator::push: frame " + std::to_string(index) + " (t = " + std::to_string(timestamp) + " s)";
    if (!std::isfinite(timestamp)) throw InvalidArgument(name + ": the timestamp is not finite");
    if (has_previous && !(timestamp > previous)) {
      throw InvalidArgument(name + ": the timestamp is not after the previous frame's (" + std::to_string(previous) + " s)");
    }
    if (pose && (!all_finite(pose->matrix()) || !is_rotation(Eigen::Matrix3d(pose->linear()), 1e-6))) {
      throw InvalidArgument(name + ": T_world_lidar must be finite with a rotation part");
    }
    if (image.width() != camera_.width() || image.height() != camera_.height()) {
      throw InvalidArgument(name + ": the image is " + std::to_string(image.width()) + "x" + std::to_string(image.height()) + ", the camera " +
                            std::to_string(camera_.width()) + "x" + std::to_string(camera_.height()));
    }
    auto frame = std::make_shared<Frame>();
    detail::append_cloud(cloud, std::nullopt, name + ": cloud", frame->cloud);
    if (frame->cloud.empty()) throw InvalidArgument(name + ": the cloud is empty");
    frame->image = image;
    frame->signature = Signature{index, pose, pose ? std::vector<float>{} : detail::image_thumbnail(image, online_.thumbnail_width)};

    PushReport report;
    report.frame = index;
    {
      const std::lock_guard<std::mutex> lock(mutex_);
      if (counters_.frames != index) throw InvalidArgument(name + ": another push() took this frame's place (push from one thread at a time)");
      ++counters_.frames;
      last_timestamp_ = timestamp;
      report.reason = novelty_locked(frame->signature);
      if (report.reason.empty()) {
        report.action = PushAction::candidate;
        report.reason = "queued for ranking";
        ++counters_.candidates;
        if (static_cast<int>(candidates_.size()) >= online_.max_pending) {
          ++counters_.superseded;
          candidates_.pop_front();
        }
        candidates_.push_back(frame);
      }
      if (monitoring_ && (!last_monitored_ || likeness(frame->signature, *last_monitored_).empty())) {
        latest_ = frame;
        last_monitored_ = frame->signature;
      }
    }
    pending_.notify_all();
    return report;
  }

  /// Why `frame` is like `other` (too near by pose, or by image without poses); empty when it is new.
  std::string likeness(const Signature& frame, const Signature& other) const {
    if (frame.T_world_lidar && other.T_world_lidar) {
      const double travel = (frame.T_world_lidar->translation() - other.T_world_lidar->translation()).norm();
      const double turn = detail::rotation_angle_deg(frame.T_world_lidar->linear(), other.T_world_lidar->linear());
      if (travel < online_.min_travel_m && turn < online_.min_turn_deg) {
        return std::to_string(travel) + " m and " + std::to_string(turn) + " deg from frame " + std::to_string(other.frame);
      }
      return {};
    }
    if (!frame.thumbnail.empty() && !other.thumbnail.empty()) {
      const double correlation = detail::thumbnail_correlation(frame.thumbnail, other.thumbnail);
      if (correlation >= online_.max_image_correlation) {
        return "the image correlates " + std::to_string(correlation) + " with frame " + std::to_string(other.frame) + "'s";
      }
    }
    return {};
  }

  /// Empty when `frame` is new enough to be a candidate, else why not.
  std::string novelty_locked(const Signature& frame) const {
    for (const KeptScene& scene : kept_) {
      const std::string reason = likeness(frame, scene.signature);
      if (!reason.empty()) return "like kept scene: " + reason;
    }
    if (ranking_) {
      const std::string reason = likeness(frame, *ranking_);
      if (!reason.empty()) return "like the candidate being ranked: " + reason;
    }
    for (const FramePtr& candidate : candidates_) {
      const std::string reason = likeness(frame, candidate->signature);
      if (!reason.empty()) return "like a pending candidate: " + reason;
    }
    return {};
  }

  void set_working(bool working) {
    const std::lock_guard<std::mutex> lock(mutex_);
    working_ = working;
  }

  bool has_work_locked() const { return latest_ != nullptr || !candidates_.empty() || (changed_ && static_cast<int>(kept_.size()) >= online_.min_scenes); }

  /// The monitor on the latest frame; on drift, the calibration starts over.
  WorkReport monitor_step() {
    FramePtr frame;
    {
      const std::lock_guard<std::mutex> lock(mutex_);
      frame = std::move(latest_);
      latest_ = nullptr;
    }
    if (!frame || !monitor_) return {};
    const MonitorReport decision = monitor_->push(frame->cloud, frame->image);
    WorkReport report{WorkKind::monitored, frame->signature.frame, std::string(to_string(decision.decision)) + ": " + decision.reason, 0};
    const bool restart = decision.decision == MonitorDecision::drifted && online_.recalibrate_on_drift;
    {
      // The kept state goes first, so that a frame pushed from here on is judged against nothing.
      const std::lock_guard<std::mutex> lock(mutex_);
      counters_.monitor = decision;
      if (restart) {
        ++counters_.recalibrations;
        kept_.clear();
        candidates_.clear();
        latest_ = nullptr;
        last_monitored_.reset();
        monitoring_ = false;
        changed_ = false;
        counters_.scenes = 0;
        result_.status = CalibrationStatus::unreliable;
        result_.reason = "drift detected at frame " + std::to_string(frame->signature.frame) + " (" + decision.reason +
                         "): re-calibrating from the next frames; this result predates the drift (its quality report is as it was then)";
      }
    }
    if (restart) {
      MountingPrior prior = options_.prior.value_or(MountingPrior{});
      prior.T_camera_lidar = monitor_->extrinsic().template cast<double>();
      start_over(prior);
      report.message += "; the calibration starts over from the next frames";
    }
    return report;
  }

  /// Ranks the oldest candidate by the discriminator's feature density; keeps it when there
  /// is room or it beats the least dense kept scene.
  WorkReport assess_step() {
    FramePtr frame;
    {
      const std::lock_guard<std::mutex> lock(mutex_);
      if (candidates_.empty()) return {};
      frame = candidates_.front();
      candidates_.pop_front();
      ranking_ = frame->signature;
    }
    WorkReport report{WorkKind::assessed, frame->signature.frame, {}, 0};
    calibrator_->add_scene(frame->cloud, frame->image);
    const std::size_t added = calibrator_->size() - 1;
    double usefulness = 0;
    try {
      const SceneDiscrimination<Scalar>& d = calibrator_->discriminate_scene(added);
      usefulness = std::sqrt(std::max(0.0, static_cast<double>(d.camera_rgb.rho)) * std::max(0.0, static_cast<double>(d.lidar_intensity.rho)));
    } catch (...) {  // a throwing segmenter: the candidate is dropped, the kept scenes stay as they were
      calibrator_->remove_scene(added);
      const std::lock_guard<std::mutex> lock(mutex_);
      ranking_.reset();
      throw;
    }
    const std::string density = "feature density " + std::to_string(usefulness);
    std::lock_guard<std::mutex> lock(mutex_);
    ranking_.reset();
    if (!(usefulness > 0)) {
      calibrator_->remove_scene(added);
      report.message = "not kept: no features (" + density + ")";
      return report;
    }
    if (static_cast<int>(kept_.size()) >= online_.max_scenes) {
      const auto least = std::min_element(kept_.begin(), kept_.end(), [](const KeptScene& a, const KeptScene& b) { return a.usefulness < b.usefulness; });
      if (!(usefulness > least->usefulness)) {
        calibrator_->remove_scene(added);
        report.message = "not kept: " + density + " is below every kept scene's (least " + std::to_string(least->usefulness) + ")";
        return report;
      }
      const auto dropped = static_cast<std::size_t>(least - kept_.begin());
      report.message = "kept (" + density + "), dropping frame " + std::to_string(least->signature.frame) + "'s scene (" +
                       std::to_string(least->usefulness) + ")";
      kept_.erase(least);
      calibrator_->remove_scene(dropped);
    } else {
      report.message = "kept (" + density + ")";
    }
    kept_.push_back(KeptScene{frame->signature, usefulness});
    counters_.scenes = static_cast<int>(kept_.size());
    changed_ = true;
    return report;
  }

  /// A calibration over the kept scenes when they changed since the last one.
  WorkReport solve_step() {
    {
      const std::lock_guard<std::mutex> lock(mutex_);
      if (!changed_ || static_cast<int>(kept_.size()) < online_.min_scenes) return {};
      changed_ = false;
    }
    CalibrationResult<Scalar> result = calibrator_->solve();
    WorkReport report{WorkKind::solved, -1, std::to_string(result.scenes.size()) + " scenes: " + to_string(result.status), 0};
    if (!result.reason.empty()) report.message += " (" + result.reason + ")";
    const bool full = static_cast<int>(calibrator_->size()) == online_.max_scenes;
    if (online_.monitor && full && result.ok() && !watches(result.T_camera_lidar)) {
      MonitorOptions monitor_options = online_.monitor_options;
      monitor_options.lidar_origin = result.prior.lidar_origin;
      monitor_options.pinhole_view = options_.pinhole_view;
      monitor_options.edges.num_threads = options_.num_threads;
      monitor_ = std::make_unique<MiscalibrationMonitor<Scalar, Camera>>(camera_, result.T_camera_lidar, monitor_options);
      report.message += "; the monitor watches it";
    }
    const std::lock_guard<std::mutex> lock(mutex_);
    ++counters_.solves;
    monitoring_ = monitor_ != nullptr;
    result_ = std::move(result);
    return report;
  }

  /// True when the monitor watches an extrinsic within a third of its drift thresholds of T:
  /// it keeps its window (a new one after every re-solve would seldom fill while scenes are
  /// replaced).
  bool watches(const Isometry3<Scalar>& T) const {
    if (!monitor_) return false;
    const PoseOffset offset = pose_offset(T, monitor_->extrinsic());
    return offset.rotation_deg.norm() < online_.monitor_options.drift_rotation_deg / 3 && offset.centre_m.norm() < online_.monitor_options.drift_centre_m / 3;
  }

  /// A fresh batch calibrator (no scenes) with `prior`, and no monitor.
  void start_over(const std::optional<MountingPrior>& prior) {
    CalibrationOptions options = options_;
    options.prior = prior;
    calibrator_ = std::make_unique<BatchCalibrator>(camera_, options, segmenter_, depth_estimator_);
    monitor_.reset();
  }

  Camera camera_;
  CalibrationOptions options_;
  OnlineOptions online_;
  Segmenter segmenter_;
  DepthEstimator depth_estimator_;
  // work()'s own state, touched only under work_mutex_.
  std::unique_ptr<BatchCalibrator> calibrator_;
  std::unique_ptr<MiscalibrationMonitor<Scalar, Camera>> monitor_;
  std::mutex work_mutex_;
  // Shared with push() and the readers, under mutex_.
  mutable std::mutex mutex_;
  std::condition_variable pending_;
  std::deque<FramePtr> candidates_;
  FramePtr latest_;          // for the monitor
  bool monitoring_ = false;  // work() has a monitor (push() keeps the latest frame for it)
  std::optional<Signature> last_monitored_;  // the last frame handed to the monitor
  std::optional<Signature> ranking_;         // the candidate assess_step() is ranking
  bool working_ = false;
  std::vector<KeptScene> kept_;  // in the calibrator's scene order
  bool changed_ = false;         // kept_ changed since the last solve
  double last_timestamp_ = 0;
  OnlineStatus counters_;
  CalibrationResult<Scalar> result_;
};

}  // namespace lcec
