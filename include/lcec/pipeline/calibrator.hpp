#pragma once
/// \file
/// The whole calibration (ARCHITECTURE.md "Data flow"): per scene the discriminator (feature densities, view
/// counts), the coarse dense edge alignment over all scenes, then rounds of DPCM at views
/// placed around the current estimate and the multi-view / multi-scene PnP with the joint
/// refinement of Eq. (10).

#include <Eigen/Core>
#include <chrono>
#include <cmath>
#include <functional>
#include <limits>
#include <memory>
#include <mutex>
#include <optional>
#include <type_traits>
#include <string>
#include <utility>
#include <vector>

#include "lcec/alignment/edge_alignment.hpp"
#include "lcec/core/camera.hpp"
#include "lcec/core/error.hpp"
#include "lcec/core/finite.hpp"
#include "lcec/core/image.hpp"
#include "lcec/core/point_traits.hpp"
#include "lcec/core/se3.hpp"
#include "lcec/detail/parallel.hpp"
#include "lcec/discriminator/scene_discriminator.hpp"
#include "lcec/matching/dpcm.hpp"
#include "lcec/pipeline/calibration_options.hpp"
#include "lcec/pipeline/prior.hpp"
#include "lcec/pipeline/quality.hpp"
#include "lcec/pose/multi_scene.hpp"
#include "lcec/projection/ground.hpp"
#include "lcec/projection/layout.hpp"
#include "lcec/projection/pinhole_view.hpp"
#include "lcec/segmentation/concepts.hpp"
#include "lcec/segmentation/graph_segmenter.hpp"

namespace lcec {

enum class CalibrationStatus {
  success,
  no_scenes,           ///< solve() before any add_scene()
  coarse_failed,       ///< the dense edge alignment found no registration (reason says why)
  no_correspondences,  ///< DPCM matched nothing in any scene
  pose_failed,         ///< the multi-scene PnP found no pose
  on_prior_boundary,   ///< the result is at or beyond the mounting prior's bounds (reason says where)
  unreliable,          ///< a pose, but the quality report does not vouch for it (reason says why)
};

inline const char* to_string(CalibrationStatus status) noexcept {
  switch (status) {
    case CalibrationStatus::success: return "success";
    case CalibrationStatus::no_scenes: return "no_scenes";
    case CalibrationStatus::coarse_failed: return "coarse_failed";
    case CalibrationStatus::no_correspondences: return "no_correspondences";
    case CalibrationStatus::pose_failed: return "pose_failed";
    case CalibrationStatus::on_prior_boundary: return "on_prior_boundary";
    case CalibrationStatus::unreliable: return "unreliable";
  }
  return "unknown";
}

/// What one scene gave. add_scene() fills the input fields; solve() the rest.
template <class Scalar>
struct SceneReport {
  int index = -1;
  std::size_t points = 0;
  bool initial_guess = false;
  /// Discriminator (Eq. 2 and 4).
  FeatureDensity<Scalar> camera_rgb, camera_depth, lidar_intensity, lidar_depth;
  int n_intensity = 0, n_depth = 0;
  int edge_points = 0;  ///< LiDAR edge points the coarse stage used
  /// Of the last matching round: correspondences per pathway and |S_t| (Eq. 9).
  int textural_correspondences = 0, spatial_correspondences = 0, reliable_correspondences = 0;
  /// The scene's own PnP failure or the discriminator's note (e.g. spatial pathway off).
  std::string note;
};

/// Wall-clock seconds per stage of solve().
struct StageTimings {
  double discriminator = 0, edge_preparation = 0, coarse_alignment = 0, matching = 0, pose = 0, quality = 0, total = 0;
};

template <class Scalar>
struct CalibrationResult {
  CalibrationStatus status = CalibrationStatus::no_scenes;
  std::string reason;
  Isometry3<Scalar> T_camera_lidar = Isometry3<Scalar>::Identity();
  /// Of the tangent [omega; v] (left perturbation) at T_camera_lidar, from the joint cost's
  /// curvature alone (for the depth-weighted G about 1.35x too small per axis on noise
  /// alone, and blind to bias: see LmResult::covariance); NaN when unknown.
  /// uncertainty() is the honest per-axis one.
  Eigen::Matrix<Scalar, 6, 6> covariance = Eigen::Matrix<Scalar, 6, 6>::Constant(std::numeric_limits<Scalar>::quiet_NaN());
  MountingPrior prior;                                          ///< the prior the search was sized by
  Isometry3<Scalar> T_start = Isometry3<Scalar>::Identity();   ///< where the search began (the prior's pose)
  Isometry3<Scalar> T_coarse = Isometry3<Scalar>::Identity();  ///< after the coarse stage
  double coarse_cost = std::numeric_limits<double>::quiet_NaN();  ///< mean truncated edge distance, px
  std::vector<SceneReport<Scalar>> scenes;
  /// Sums over scenes: virtual views per pathway and correspondences of the last round.
  int n_intensity = 0, n_depth = 0, correspondences = 0;
  int rounds = 0;  ///< matching rounds that gave a pose
  StageTimings timings;
  QualityReport quality;  ///< the truth-free verdict and per-axis 1-sigma (pipeline/quality.hpp)
  bool ok() const noexcept { return status == CalibrationStatus::success; }

  /// The per-axis 1-sigma to use with T_camera_lidar.
  struct Uncertainty {
    Eigen::Vector3d rotation_deg;  ///< about the camera's x y z
    Eigen::Vector3d centre_m;      ///< of the camera centre, in the cloud's frame
    bool from_prior = true;        ///< from the prior (the status is not success), not the independent estimates'
  };
  /// For a success, quality.sigma_* (the spread of independent estimates). For any other
  /// status, what the prior alone guarantees: the truth lies within its bounds of its pose,
  /// the result at a distance d from that pose, so every per-axis error is at most bound + d;
  /// sigma = (bound + d) / 3 per axis (rotation: geodesic degrees; centre: metres), or
  /// quality.sigma_* where larger. A result the verdict does not vouch for is known only as
  /// well as the prior: on the labelled runs of issue 13 the scenes of a wrong result often
  /// agreed with each other, and their spread covered its error on few axes.
  Uncertainty uncertainty() const {
    Uncertainty u;
    if (ok()) {
      u.rotation_deg = quality.sigma_rotation_deg;
      u.centre_m = quality.sigma_centre_m;
      u.from_prior = false;
      return u;
    }
    const auto at_least = [](const Eigen::Vector3d& measured, double floor) {
      Eigen::Vector3d out = Eigen::Vector3d::Constant(floor);
      for (int axis = 0; axis < 3; ++axis) {
        if (measured(axis) > floor) out(axis) = measured(axis);  // NaN: the floor
      }
      return out;
    };
    const auto [angle, offset] = prior.distance(T_camera_lidar);
    u.rotation_deg = at_least(quality.sigma_rotation_deg, (prior.rotation_deg + angle) / 3.0);
    u.centre_m = at_least(quality.sigma_centre_m, (prior.centre_m + offset) / 3.0);
    return u;
  }
};

/// One LiDAR sweep of a scene, for add_scene's sweep accumulation: its points and the pose
/// that maps them into the scene's frame, p_scene = T_scene_sweep * p_sweep (from the host's
/// odometry or SLAM; identity for the sweep taken with the image, and for every sweep of a
/// static rig). The scene's frame is the one the extrinsic is calibrated from. `cloud` is a
/// reference, so that a host's buffers are not copied twice: it must stay alive while
/// add_scene runs, which copies the points it keeps; nothing refers to it afterwards.
template <class Cloud>
struct Sweep {
  const Cloud& cloud;
  Isometry3d T_scene_sweep = Isometry3d::Identity();
};

/// One progress message of solve(): `scene` is -1 for a message about all scenes.
struct CalibrationProgress {
  std::string stage;
  int scene = -1;
  std::string message;
};

namespace detail {

/// A scene as Calibrator stores it: the cloud as PointXYZI, the image at the working
/// resolution, and the discriminator's result when Calibrator::discriminate_scene() ran it
/// (solve() reuses it when its views were centred where solve() centres them).
template <class Scalar>
struct CalibrationScene {
  std::vector<PointXYZI> cloud;
  Image<Rgb8> image;
  std::optional<Isometry3<Scalar>> initial_guess;
  std::shared_ptr<const SceneDiscrimination<Scalar>> discrimination;
  Isometry3<Scalar> discrimination_centre = Isometry3<Scalar>::Identity();
};

/// The prior the search is sized by: the options', else the first scene's guess with the
/// default uncertainty, else the default.
template <class Scalar>
MountingPrior search_prior(const std::vector<CalibrationScene<Scalar>>& scenes, const CalibrationOptions& options) {
  MountingPrior prior;
  if (options.prior) return *options.prior;
  for (const CalibrationScene<Scalar>& scene : scenes) {
    if (scene.initial_guess) {
      prior.T_camera_lidar = scene.initial_guess->template cast<double>();
      break;
    }
  }
  return prior;
}

/// Where scene t's discriminator views are centred: its own guess, else the prior's pose.
template <class Scalar>
Isometry3<Scalar> discriminator_centre(const CalibrationScene<Scalar>& scene, const MountingPrior& prior) {
  return scene.initial_guess ? *scene.initial_guess : prior.T_camera_lidar.template cast<Scalar>();
}

/// Appends `cloud`'s points, moved by T (none: as they are), to `points`; `what` names the
/// cloud in errors (a non-finite coordinate is an InvalidArgument).
template <class Cloud>
void append_cloud(const Cloud& cloud, const std::optional<Isometry3d>& T, const std::string& what, std::vector<PointXYZI>& points) {
  std::size_t i = 0;
  for (const auto& p : cloud) {
    Eigen::Vector3f xyz = point_xyz<float>(p);
    if (!all_finite(xyz)) throw InvalidArgument(what + " point " + std::to_string(i) + " has a non-finite coordinate");
    if (T) xyz = (*T * xyz.cast<double>()).template cast<float>();
    points.push_back(PointXYZI{xyz.x(), xyz.y(), xyz.z(), point_intensity<float>(p)});
    ++i;
  }
}

/// Forwards solve()'s progress to the user's callback, one call at a time.
struct ProgressSink {
  const std::function<void(const CalibrationProgress&)>* callback = nullptr;
  std::mutex* mutex = nullptr;
  void operator()(const std::string& stage, int scene, const std::string& message) const {
    if (callback == nullptr || !*callback) return;
    const std::lock_guard<std::mutex> lock(*mutex);
    (*callback)(CalibrationProgress{stage, scene, message});
  }
};

/// Calibrator::solve()'s work. It sees the segmenter and the depth estimator only through
/// type-erased references, so one instantiation per (Scalar, Camera) serves every segmenter,
/// and lcec::compiled can hold it ready-made (see the end of this file).
template <class Scalar, class Camera>
CalibrationResult<Scalar> solve_calibration(const std::vector<CalibrationScene<Scalar>>& scenes, const Camera& camera,
                                            const CalibrationOptions& options, const SegmenterRef& segmenter,
                                            const DepthEstimatorRef& depth_estimator, const ProgressSink& report);

}  // namespace detail

/// Calibrates T_camera_lidar of one camera from scenes added one by one.
///   Calibrator<double> calibrator(camera);
///   for (...) calibrator.add_scene(cloud, image);
///   const CalibrationResult<double> result = calibrator.solve();
/// `Segmenter` and `DepthEstimator` follow segmentation/concepts.hpp; without a depth
/// estimator the spatial pathway is off. `Camera` is any model of core/camera.hpp: a
/// PinholeCamera is used as it is (its distortion modelled in every stage), any other model
/// (KannalaBrandtCamera, a model of your own) through a pinhole view of it
/// (CalibrationOptions::pinhole_view), with the same optical centre and axes, so the result is
/// the camera's own extrinsic either way. solve() calls the segmenter, the depth estimator and
/// the camera model from worker threads, several at once (scenes and views run in parallel):
/// they must be safe to call concurrently. With CalibrationOptions::num_threads = 1 they are
/// called from the thread calling solve() only.
template <class Scalar = double, class Segmenter = GraphSegmenter, class DepthEstimator = NoDepthEstimator,
          class Camera = PinholeCamera<Scalar>>
class Calibrator {
  static_assert(std::is_same_v<typename Camera::scalar, Scalar>, "Calibrator: Camera::scalar must be the Calibrator's Scalar");
  static constexpr bool kPinhole = std::is_same_v<Camera, PinholeCamera<Scalar>>;

 public:
  using Progress = std::function<void(const CalibrationProgress&)>;
  /// The model of the image-side stages (see working_camera()).
  using WorkingCamera = PinholeCamera<Scalar>;

  explicit Calibrator(const Camera& camera, const CalibrationOptions& options = {}, Segmenter segmenter = {},
                      DepthEstimator depth_estimator = {})
      : camera_(camera), options_(options), segmenter_(std::move(segmenter)), depth_estimator_(std::move(depth_estimator)) {
    check_camera_model<Camera>();
    check_segmenter<Segmenter>();
    check_depth_estimator<DepthEstimator>();
    options_.validate();
    if constexpr (kPinhole) {
      working_camera_ = camera;
    } else {
      view_ = make_pinhole_view(camera, options_.pinhole_view);
      working_camera_ = view_->camera;
    }
    const WorkingSize working = working_size(working_camera_.width(), working_camera_.height(), options_);
    if (working.width != working_camera_.width() || working.height != working_camera_.height()) {
      working_camera_ = working_camera_.resized(working.width, working.height);
    }
  }

  /// Called during solve() with each stage's news, from solve()'s thread and from worker
  /// threads but one call at a time (solve() serialises them), so it need not be thread-safe
  /// itself; what it shares with other threads of yours it must guard. With
  /// CalibrationOptions::num_threads = 1 every call comes from solve()'s thread.
  void set_progress(Progress progress) { progress_ = std::move(progress); }

  /// Stores a copy of the scene (the image at the working resolution). Throws InvalidArgument
  /// (naming the scene) for an empty or non-finite cloud, an image that is not the camera's
  /// size, or a non-finite guess.
  template <class Cloud>
  SceneReport<Scalar> add_scene(const Cloud& cloud, const Image<Rgb8>& image) {
    return store(cloud, image, std::nullopt);
  }
  /// With an initial guess of T_camera_lidar: the discriminator's views of this scene are
  /// centred on it, the edge stage looks along its heading (levelled_edge_view, on a heading lattice), and the first
  /// guess given is where the search starts.
  template <class Cloud>
  SceneReport<Scalar> add_scene(const Cloud& cloud, const Image<Rgb8>& image, const Isometry3<Scalar>& initial_guess) {
    return store(cloud, image, initial_guess);
  }

  /// A scene whose scan is several sweeps merged into the scene's frame (see Sweep): a sparse
  /// LiDAR's sweeps along a trajectory, or a static rig's, fill the scan lines' gaps.
  /// Throws InvalidArgument (naming the scene and the sweep) for no sweeps, a pose that is not
  /// finite or not rigid, and what the one-cloud add_scene refuses.
  template <class Cloud>
  SceneReport<Scalar> add_scene(const std::vector<Sweep<Cloud>>& sweeps, const Image<Rgb8>& image) {
    return store_sweeps(sweeps, image, std::nullopt);
  }
  template <class Cloud>
  SceneReport<Scalar> add_scene(const std::vector<Sweep<Cloud>>& sweeps, const Image<Rgb8>& image, const Isometry3<Scalar>& initial_guess) {
    return store_sweeps(sweeps, image, initial_guess);
  }

  std::size_t size() const noexcept { return scenes_.size(); }

  /// Drops scene `index` (the later scenes' indices move down by one). Throws InvalidArgument
  /// for an index out of range.
  void remove_scene(std::size_t index) {
    check_index(index, "remove_scene");
    scenes_.erase(scenes_.begin() + static_cast<std::ptrdiff_t>(index));
  }

  /// The scene discriminator (Sect. III-A) on scene `index`, as solve() runs it: the working
  /// image, its views centred on the scene's guess or the prior's pose. The result is kept,
  /// and solve() uses it instead of running the discriminator again while that centre holds
  /// (OnlineCalibrator ranks scenes by it). Throws InvalidArgument for an index out of range.
  const SceneDiscrimination<Scalar>& discriminate_scene(std::size_t index) {
    check_index(index, "discriminate_scene");
    Scene& scene = scenes_[index];
    const Isometry3<Scalar> centre = detail::discriminator_centre(scene, detail::search_prior(scenes_, options_));
    if (!scene.discrimination || !(scene.discrimination_centre.matrix() == centre.matrix())) {
      scene.discrimination = std::make_shared<const SceneDiscrimination<Scalar>>(scene_discriminator(
          scene.cloud, scene.image, working_camera_, SegmenterRef(segmenter_), DepthEstimatorRef(depth_estimator_), options_.discriminator, &centre));
      scene.discrimination_centre = centre;
    }
    return *scene.discrimination;
  }
  const CalibrationOptions& options() const noexcept { return options_; }
  const Camera& camera() const noexcept { return camera_; }
  /// The camera of the image-side stages: camera() (or, for other models than PinholeCamera,
  /// its pinhole view) resized to working_size() of the options.
  const WorkingCamera& working_camera() const noexcept { return working_camera_; }

  /// Runs every stage over the scenes added so far. Never throws for data it cannot
  /// calibrate: the status and reason say which stage gave up and why.
  CalibrationResult<Scalar> solve() const {
    return detail::solve_calibration(scenes_, working_camera_, options_, SegmenterRef(segmenter_), DepthEstimatorRef(depth_estimator_),
                                     detail::ProgressSink{&progress_, &progress_mutex_});
  }

 private:
  using Scene = detail::CalibrationScene<Scalar>;

  std::string scene_name() const { return "Calibrator::add_scene: scene " + std::to_string(scenes_.size()); }

  void check_index(std::size_t index, const char* function) const {
    if (index >= scenes_.size()) {
      throw InvalidArgument(std::string("Calibrator::") + function + ": scene " + std::to_string(index) + " does not exist (" +
                            std::to_string(scenes_.size()) + " scenes)");
    }
  }

  template <class Cloud>
  SceneReport<Scalar> store_sweeps(const std::vector<Sweep<Cloud>>& sweeps, const Image<Rgb8>& image,
                                   const std::optional<Isometry3<Scalar>>& guess) {
    const std::string name = scene_name();
    if (sweeps.empty()) throw InvalidArgument(name + ": no sweeps");
    std::vector<PointXYZI> points;
    for (std::size_t k = 0; k < sweeps.size(); ++k) {
      const std::string sweep = name + ": sweep " + std::to_string(k);
      const Isometry3d& T = sweeps[k].T_scene_sweep;
      if (!all_finite(T.matrix())) throw InvalidArgument(sweep + ": T_scene_sweep has a non-finite entry");
      if (!is_rotation(Eigen::Matrix3d(T.linear()), 1e-6)) throw InvalidArgument(sweep + ": T_scene_sweep's rotation part is not a rotation");
      detail::append_cloud(sweeps[k].cloud, T.isApprox(Isometry3d::Identity(), 0.0) ? std::nullopt : std::optional<Isometry3d>(T), sweep + ": cloud", points);
    }
    return store_points(std::move(points), image, guess, name);
  }

  template <class Cloud>
  SceneReport<Scalar> store(const Cloud& cloud, const Image<Rgb8>& image, const std::optional<Isometry3<Scalar>>& guess) {
    const std::string name = scene_name();
    std::vector<PointXYZI> points;
    detail::append_cloud(cloud, std::nullopt, name + ": cloud", points);
    return store_points(std::move(points), image, guess, name);
  }

  SceneReport<Scalar> store_points(std::vector<PointXYZI> points, const Image<Rgb8>& image, const std::optional<Isometry3<Scalar>>& guess,
                                   const std::string& name) {
    Scene scene;
    scene.cloud = std::move(points);
    if (scene.cloud.empty()) throw InvalidArgument(name + ": the cloud is empty");
    detail::check_image_size(image, camera_, name.c_str());
    if (guess && !all_finite(guess->matrix())) throw InvalidArgument(name + ": the initial guess has a non-finite entry");
    // One copy at most: a larger pinhole image is resized from the caller's directly.
    const Image<Rgb8>* source = &image;
    if (view_) {
      scene.image = resample(image, *view_);
      source = &scene.image;
    }
    if (source->width() != working_camera_.width() || source->height() != working_camera_.height()) {
      scene.image = resize_area(*source, working_camera_.width(), working_camera_.height());
    } else if (!view_) {
      scene.image = image;
    }
    scene.initial_guess = guess;
    scenes_.push_back(std::move(scene));
    SceneReport<Scalar> report;
    report.index = static_cast<int>(scenes_.size()) - 1;
    report.points = scenes_.back().cloud.size();
    report.initial_guess = guess.has_value();
    return report;
  }

  Camera camera_;
  std::optional<PinholeView<Scalar>> view_;  // models other than PinholeCamera
  WorkingCamera working_camera_;
  CalibrationOptions options_;
  Segmenter segmenter_;
  DepthEstimator depth_estimator_;
  std::vector<Scene> scenes_;
  Progress progress_;
  mutable std::mutex progress_mutex_;
};

namespace detail {

inline double seconds_since(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

}  // namespace detail

template <class Scalar, class Camera>
CalibrationResult<Scalar> detail::solve_calibration(const std::vector<CalibrationScene<Scalar>>& scenes, const Camera& camera,
                                                    const CalibrationOptions& options, const SegmenterRef& segmenter,
                                                    const DepthEstimatorRef& depth_estimator, const ProgressSink& report) {
  using Clock = std::chrono::steady_clock;
  using Scene = CalibrationScene<Scalar>;
  const bool spatial = static_cast<bool>(depth_estimator);
  const auto t_total = Clock::now();
  CalibrationResult<Scalar> result;
  const std::size_t n = scenes.size();
  if (n == 0) {
    result.reason = "no scenes: call add_scene() first";
    return result;
  }
  const int threads = options.num_threads;
  result.prior = search_prior(scenes, options);
  result.T_start = result.prior.T_camera_lidar.template cast<Scalar>();
  const auto centre_of = [&](std::size_t t) -> const Isometry3<Scalar>& {
    return scenes[t].initial_guess ? *scenes[t].initial_guess : result.T_start;
  };
  result.scenes.resize(n);
  for (std::size_t t = 0; t < n; ++t) {
    result.scenes[t].index = static_cast<int>(t);
    result.scenes[t].points = scenes[t].cloud.size();
    result.scenes[t].initial_guess = scenes[t].initial_guess.has_value();
  }

  // 1. Discriminator: densities and view counts; its camera masks are reused by DPCM. A
  // result discriminate_scene() kept is used when its views sit where these would.
  auto t_stage = Clock::now();
  std::vector<SceneDiscrimination<Scalar>> discrimination(n);
  detail::parallel_for(n, threads, [&](std::size_t t) {
    const Scene& stored = scenes[t];
    if (stored.discrimination && stored.discrimination_centre.matrix() == centre_of(t).matrix()) {
      discrimination[t] = *stored.discrimination;
    } else {
      discrimination[t] = scene_discriminator(stored.cloud, stored.image, camera, segmenter, depth_estimator, options.discriminator, &centre_of(t));
    }
    SceneReport<Scalar>& scene = result.scenes[t];
    const SceneDiscrimination<Scalar>& d = discrimination[t];
    scene.camera_rgb = d.camera_rgb;
    scene.camera_depth = d.camera_depth;
    scene.lidar_intensity = d.lidar_intensity;
    scene.lidar_depth = d.lidar_depth;
    scene.n_intensity = d.n_intensity;
    scene.n_depth = d.n_depth;
    scene.note = d.note;
    report("discriminator", static_cast<int>(t),
           "rho camera " + std::to_string(static_cast<double>(d.camera_rgb.rho)) + ", LiDAR " +
               std::to_string(static_cast<double>(d.lidar_intensity.rho)) + ": n_I = " + std::to_string(d.n_intensity) +
               ", n_D = " + std::to_string(d.n_depth));
  });
  result.timings.discriminator = detail::seconds_since(t_stage);

  // 2. Coarse dense edge alignment over all scenes. The edge frames are prepared without it
  // too when the quality report needs them: DPCM + PnP confirm the views they are matched at
  // (from 3 deg off they end where they began), so only the edges can tell a wrong start.
  std::vector<EdgeFrame<Scalar>> frames;
  Isometry3<Scalar> T = result.T_start;
  EdgeAlignmentOptions edge_options = edge_options_for(result.prior, options.edges);
  if (options.coarse != CoarseStage::none || options.edge_term_weight > 0 || options.quality.enabled) {
    t_stage = Clock::now();
    const Eigen::Matrix<Scalar, 3, 1> lidar_origin = result.prior.lidar_origin.template cast<Scalar>();
    edge_options.num_threads = threads;
    edge_options.global_search = options.coarse == CoarseStage::global_search;
    frames.resize(n);
    detail::parallel_for(n, threads, [&](std::size_t t) {
      frames[t] = prepare_edge_frame(scenes[t].cloud, scenes[t].image, camera, levelled_edge_view(centre_of(t), edge_options.view_heading_step_deg, lidar_origin), edge_options);
      result.scenes[t].edge_points = static_cast<int>(frames[t].size());
      report("edges", static_cast<int>(t), std::to_string(frames[t].size()) + " LiDAR edge points");
    });
    result.timings.edge_preparation = detail::seconds_since(t_stage);
    if (options.coarse != CoarseStage::none) {
      t_stage = Clock::now();
      const EdgeAlignmentResult<Scalar> coarse = align_edges(frames, camera, result.T_start, edge_options);
      result.timings.coarse_alignment = detail::seconds_since(t_stage);
      result.coarse_cost = coarse.cost;
      if (!coarse.ok()) {
        result.status = coarse.on_centre_box ? CalibrationStatus::on_prior_boundary : CalibrationStatus::coarse_failed;
        result.reason = coarse.on_centre_box ? "coarse edge alignment ended on the mounting prior's camera-centre bound (" +
                                                   std::to_string(result.prior.centre_m) + " m per axis): the data prefer a pose the prior excludes"
                                             : "coarse edge alignment: " + coarse.reason;
        result.T_camera_lidar = result.T_coarse = result.T_start;
        result.timings.total = detail::seconds_since(t_total);
        return result;
      }
      T = coarse.T_camera_lidar;
      report("coarse", -1, "mean edge distance " + std::to_string(coarse.cost) + " px over " + std::to_string(coarse.points) + " points; grids " +
                              std::to_string(coarse.seconds_grids) + " s, " + std::to_string(coarse.hypotheses.size()) + " hypotheses refined in " +
                              std::to_string(coarse.seconds_refinement) + " s");
    }
  }
  result.T_coarse = T;

  // 3. Camera sides once per scene (from the discriminator's masks), ground points for the
  // spatial pathway's views.
  t_stage = Clock::now();
  DpcmOptions dpcm = options.matching;
  dpcm.num_threads = 1;
  std::vector<CameraSide> textural_sides(n), spatial_sides(spatial ? n : 0);
  std::vector<std::vector<char>> ground(spatial ? n : 0);
  detail::parallel_for(n, threads, [&](std::size_t t) {
    textural_sides[t] = camera_side_from_masks(Pathway::textural, discrimination[t].camera_rgb_segments.masks, to_grey(scenes[t].image), dpcm);
    if (spatial) {
      spatial_sides[t] = camera_side_from_masks(Pathway::spatial, discrimination[t].camera_depth_segments.masks,
                                                discrimination[t].camera_depth_map, dpcm);
      if (dpcm.remove_ground_for_depth) {
        GroundPlane<double> plane = fit_ground_plane(scenes[t].cloud, dpcm.ground);
        if (plane.ok()) ground[t] = std::move(plane.inlier_mask);
      }
    }
  });
  result.timings.matching += detail::seconds_since(t_stage);

  // 4. Rounds of DPCM at views around the estimate, then the multi-scene PnP.
  MultiSceneOptions pose_options = options.pose;
  pose_options.num_threads = threads;
  std::vector<std::pair<bool, Isometry3<Scalar>>> scene_poses;  // of the last round that gave a pose
  for (int round = 0; round < options.matching_rounds; ++round) {
    t_stage = Clock::now();
    struct Job {
      std::size_t scene;
      Pathway pathway;
      Isometry3<Scalar> pose;
    };
    std::vector<Job> jobs;
    for (std::size_t t = 0; t < n; ++t) {
      for (const auto& pose : detail::place_views(discrimination[t].n_intensity, T, options.discriminator)) {
        jobs.push_back({t, Pathway::textural, pose});
      }
      if (spatial) {
        for (const auto& pose : detail::place_views(discrimination[t].n_depth, T, options.discriminator)) {
          jobs.push_back({t, Pathway::spatial, pose});
        }
      }
    }
    std::vector<ViewMatches<Scalar>> views(jobs.size());
    std::vector<std::vector<Correspondence<Scalar>>> found(jobs.size());
    detail::parallel_for(jobs.size(), threads, [&](std::size_t k) {
      const Job& job = jobs[k];
      const bool is_spatial = job.pathway == Pathway::spatial;
      const CameraSide& side = is_spatial ? spatial_sides[job.scene] : textural_sides[job.scene];
      const std::vector<char>* exclude = is_spatial && !ground[job.scene].empty() ? &ground[job.scene] : nullptr;
      views[k] = match_view(scenes[job.scene].cloud, camera, job.pose, side, segmenter, dpcm, 0, found[k], exclude);
    });
    // Per scene, views in job order: view indices are local to the scene.
    std::vector<SceneCorrespondences<Scalar>> correspondences(n);
    result.n_intensity = result.n_depth = result.correspondences = 0;
    for (std::size_t t = 0; t < n; ++t) result.scenes[t].textural_correspondences = result.scenes[t].spatial_correspondences = 0;
    for (std::size_t k = 0; k < jobs.size(); ++k) {
      SceneCorrespondences<Scalar>& scene = correspondences[jobs[k].scene];
      SceneReport<Scalar>& scene_report = result.scenes[jobs[k].scene];
      const int view = static_cast<int>(scene.view_depth_ranges.size());
      scene.view_depth_ranges.push_back(views[k].depth_range);
      for (const Correspondence<Scalar>& c : found[k]) {
        scene.points_lidar.push_back(c.point_lidar);
        scene.pixels.push_back(c.pixel);
        scene.depths.push_back(c.depth);
        scene.views.push_back(view);
      }
      const int count = static_cast<int>(found[k].size());
      (jobs[k].pathway == Pathway::spatial ? scene_report.spatial_correspondences : scene_report.textural_correspondences) += count;
      (jobs[k].pathway == Pathway::spatial ? result.n_depth : result.n_intensity) += 1;
      result.correspondences += count;
    }
    result.timings.matching += detail::seconds_since(t_stage);
    report("matching", -1, "round " + std::to_string(round + 1) + ": " + std::to_string(result.correspondences) + " correspondences from " +
                               std::to_string(jobs.size()) + " views");
    if (result.correspondences == 0) {
      if (round == 0) {
        result.status = CalibrationStatus::no_correspondences;
        result.reason = "DPCM matched no corner in any scene at the coarse estimate";
        result.T_camera_lidar = T;
        result.timings.total = detail::seconds_since(t_total);
        return result;
      }
      break;
    }

    t_stage = Clock::now();
    MultiSceneResult<Scalar> pose;
    if (options.edge_term_weight > 0) {
      const EdgeAlignmentTerm<Scalar, Camera> edge_term(frames, camera, options.edge_term_tau_px, options.edge_term_weight);
      pose = solve_multi_scene(correspondences, camera, pose_options, edge_term);
    } else {
      pose = solve_multi_scene(correspondences, camera, pose_options);
    }
    result.timings.pose += detail::seconds_since(t_stage);
    for (std::size_t t = 0; t < n && t < pose.scenes.size(); ++t) {
      result.scenes[t].reliable_correspondences = t < pose.reliable_correspondences.size() ? pose.reliable_correspondences[t] : 0;
      if (!pose.scenes[t].ok()) result.scenes[t].note = pose.scenes[t].reason;
    }
    if (!pose.ok()) {
      if (round == 0) {
        result.status = CalibrationStatus::pose_failed;
        result.reason = "multi-scene PnP: " + pose.reason;
        result.T_camera_lidar = T;
        result.timings.total = detail::seconds_since(t_total);
        return result;
      }
      result.reason = "round " + std::to_string(round + 1) + " gave no pose (" + pose.reason + "); kept round " + std::to_string(round) + "'s";
      break;
    }
    T = pose.T_camera_lidar;
    result.covariance = pose.covariance;
    scene_poses.clear();
    for (const ScenePose<Scalar>& scene : pose.scenes) scene_poses.emplace_back(scene.ok(), scene.T_camera_lidar);
    result.rounds = round + 1;
    report("pose", -1, "round " + std::to_string(round + 1) + ": " + std::to_string(pose.refinement.iterations) + " LM iterations");
  }
  result.T_camera_lidar = T;
  if (options.quality.enabled) {
    t_stage = Clock::now();
    result.quality = assess_quality(T, result.T_coarse, scene_poses, std::move(frames), camera, edge_options, options.quality, threads);
    result.timings.quality = detail::seconds_since(t_stage);
  } else {
    result.quality.reason = "CalibrationOptions::quality.enabled is false";
  }
  const std::string outside = result.prior.boundary_reason(T);
  if (!outside.empty()) {
    result.status = CalibrationStatus::on_prior_boundary;
    result.reason = outside + ": the data prefer a pose the prior excludes (widen the prior, or check the inputs)";
  } else if (options.quality.enabled && result.quality.verdict != Verdict::reliable) {
    result.status = CalibrationStatus::unreliable;
    result.reason = std::string("quality ") + to_string(result.quality.verdict) + ": " + result.quality.reason;
  } else {
    result.status = CalibrationStatus::success;
  }
  result.timings.total = detail::seconds_since(t_total);
  return result;
}

// lcec::compiled (CMake target) holds solve_calibration ready-made for PinholeCamera<double>
// and <float>, with every segmenter and depth estimator (they are type-erased). It defines
// LCEC_COMPILED for its users, whose translation units then see the definition above but do
// not instantiate it. The macro also writes the library's own instantiations.
#define LCEC_INSTANTIATE_SOLVE_CALIBRATION(PREFIX, S)                                                                              \
  PREFIX template CalibrationResult<S> detail::solve_calibration<S, PinholeCamera<S>>(                                             \
      const std::vector<detail::CalibrationScene<S>>&, const PinholeCamera<S>&, const CalibrationOptions&, const SegmenterRef&, \
      const DepthEstimatorRef&, const detail::ProgressSink&);
#ifdef LCEC_COMPILED
LCEC_INSTANTIATE_SOLVE_CALIBRATION(extern, double)
LCEC_INSTANTIATE_SOLVE_CALIBRATION(extern, float)
#endif

}  // namespace lcec
