#pragma once
/// \file
/// Multi-view and multi-scene pose estimation (Sect. III-C of the paper):
///  - multi-view, Eq. (7): the correspondences of all n_I + n_D views of a scene enter one
///    robust PnP; several RANSAC hypotheses T_{t,k} (with inlier subsets V_k) are drawn and
///    ranked by the scene's total depth-weighted cost G (Eq. 8);
///  - reliable subsets, Eq. (9): scene t contributes S_t, the union of its best s_t subsets,
///    s_t = min(Q_max q_t / sum_j q_j, s_max);
///  - joint refinement, Eq. (10): one LM over the S_t of all scenes with the cost G, to which
///    other stages can add their own residual terms (the term contract of
///    lcec/pose/gauss_newton.hpp).
/// Scenes are solved in parallel; results do not depend on the thread count.

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <string>
#include <tuple>
#include <vector>

#include "lcec/core/camera.hpp"
#include "lcec/core/error.hpp"
#include "lcec/core/se3.hpp"
#include "lcec/detail/parallel.hpp"
#include "lcec/pose/gauss_newton.hpp"
#include "lcec/pose/pnp_ransac.hpp"
#include "lcec/pose/robust_cost.hpp"

namespace lcec {

/// The 3D–2D correspondences of one scene, from all its views and pathways.
template <class Scalar>
struct SceneCorrespondences {
  std::vector<Eigen::Matrix<Scalar, 3, 1>> points_lidar;  ///< metres, LiDAR frame
  std::vector<Eigen::Matrix<Scalar, 2, 1>> pixels;        ///< camera image, as measured
  /// Depth (metres) of each point in the virtual view it was matched in.
  std::vector<Scalar> depths;
  /// Index of that view, into view_depth_ranges.
  std::vector<int> views;
  /// Per view, the depth range [d_min, d_max] of all its rendered points (Eq. 16's
  /// normalisation).
  std::vector<std::pair<Scalar, Scalar>> view_depth_ranges;

  std::size_t size() const noexcept { return points_lidar.size(); }

  /// Throws InvalidArgument naming the field whose size disagrees or whose view index is out
  /// of range.
  void validate(const std::string& name) const {
    const auto check = [&](std::size_t n, const char* field) {
      if (n != points_lidar.size()) {
        throw InvalidArgument(name + "." + field + " has " + std::to_string(n) + " entries, points_lidar has " +
                              std::to_string(points_lidar.size()));
      }
    };
    check(pixels.size(), "pixels");
    check(depths.size(), "depths");
    check(views.size(), "views");
    for (std::size_t i = 0; i < views.size(); ++i) {
      if (views[i] < 0 || static_cast<std::size_t>(views[i]) >= view_depth_ranges.size()) {
        throw InvalidArgument(name + ".views[" + std::to_string(i) + "] = " + std::to_string(views[i]) + " is not one of the " +
                              std::to_string(view_depth_ranges.size()) + " views");
      }
    }
  }
};

struct MultiSceneOptions {
  /// Robust PnP of each hypothesis; its threshold (pixels) also truncates the G scores of
  /// RANSAC.
  PnpRansacOptions pnp{};
  /// Hypotheses V_k drawn per scene (RANSAC runs with seeds seed, seed + 1, ...).
  int hypotheses_per_scene = 5;
  /// Eq. (9): Q_max, in subsets, and s_max. With Q_max = 2 N (N scenes) a scene with the
  /// mean number of correspondences contributes 2 subsets.
  double q_max_per_scene = 2.0;
  int s_max = 5;
  /// Eq. (8).
  DepthWeightedLoss loss{};
  DepthFactorOptions depth_factors{};
  LmOptions lm{};
  /// Threads over scenes; 0: hardware concurrency. Except at 1, the camera model is called
  /// from several threads at once; at 1 only from the calling thread.
  int num_threads = 0;

  void validate() const {
    pnp.validate();
    if (hypotheses_per_scene < 1) throw InvalidArgument("MultiSceneOptions::hypotheses_per_scene must be >= 1");
    if (!(q_max_per_scene > 0)) throw InvalidArgument("MultiSceneOptions::q_max_per_scene must be > 0");
    if (s_max < 1) throw InvalidArgument("MultiSceneOptions::s_max must be >= 1");
    loss.validate();
    depth_factors.validate();
    lm.validate();
    if (num_threads < 0) throw InvalidArgument("MultiSceneOptions::num_threads must be >= 0");
  }
};

/// One RANSAC hypothesis of a scene.
template <class Scalar>
struct PoseHypothesis {
  Isometry3<Scalar> T_camera_lidar = Isometry3<Scalar>::Identity();
  /// Eq. (7): sum of G over all the scene's correspondences.
  Scalar total_cost = std::numeric_limits<Scalar>::infinity();
  std::vector<int> inliers;  ///< V_k
};

/// The multi-view result of one scene.
template <class Scalar>
struct ScenePose {
  bool success = false;
  Isometry3<Scalar> T_camera_lidar = Isometry3<Scalar>::Identity();  ///< best hypothesis, refined
  std::vector<PoseHypothesis<Scalar>> hypotheses;                    ///< distinct, best first
  std::vector<Scalar> depth_factors;                                 ///< e - K_j per correspondence
  std::string reason;
  bool ok() const noexcept { return success; }
};

template <class Scalar>
struct MultiSceneResult {
  bool success = false;
  Isometry3<Scalar> T_camera_lidar = Isometry3<Scalar>::Identity();
  Eigen::Matrix<Scalar, 6, 6> covariance = Eigen::Matrix<Scalar, 6, 6>::Constant(std::numeric_limits<Scalar>::quiet_NaN());
  std::vector<ScenePose<Scalar>> scenes;
  /// Per scene: q_t, s_t and |S_t| (Eq. 9).
  std::vector<int> correspondences, subsets_used, reliable_correspondences;
  LmResult<Scalar> refinement{};
  std::string reason;
  bool ok() const noexcept { return success; }
};

namespace detail {

/// RANSAC scorer of Eq. (7): the depth factor times G's shape at the truncated residual.
template <class Scalar>
struct DepthWeightedScorer {
  const std::vector<Scalar>* factors;
  DepthWeightedLoss loss;
  double operator()(int i, double truncated_error) const noexcept {
    return static_cast<double>((*factors)[static_cast<std::size_t>(i)]) * loss.rho(truncated_error);
  }
};

template <class Scalar>
std::vector<Scalar> scene_depth_factors(const SceneCorrespondences<Scalar>& scene, const DepthFactorOptions& options) {
  std::vector<Scalar> factors(scene.size());
  for (std::size_t view = 0; view < scene.view_depth_ranges.size(); ++view) {
    std::vector<Scalar> depths;
    std::vector<std::size_t> members;
    for (std::size_t i = 0; i < scene.size(); ++i) {
      if (static_cast<std::size_t>(scene.views[i]) != view) continue;
      depths.push_back(scene.depths[i]);
      members.push_back(i);
    }
    if (members.empty()) continue;
    const auto& range = scene.view_depth_ranges[view];
    const std::vector<Scalar> view_factors = depth_weight_factors(depths, range.first, range.second, options);
    for (std::size_t k = 0; k < members.size(); ++k) factors[members[k]] = view_factors[k];
  }
  return factors;
}

}  // namespace detail

/// Eq. (7) for one scene. Never throws for bad data (reported in `reason`); throws
/// InvalidArgument for inconsistent sizes (see SceneCorrespondences::validate).
template <class Camera>
ScenePose<typename Camera::scalar> solve_scene_pose(const SceneCorrespondences<typename Camera::scalar>& scene, const Camera& camera,
                                                    const MultiSceneOptions& options = {}) {
  using S = typename Camera::scalar;
  options.validate();
  scene.validate("scene");
  ScenePose<S> result;
  result.depth_factors = detail::scene_depth_factors(scene, options.depth_factors);
  const ReprojectionTerm<S, Camera, DepthWeightedLoss> all(camera, scene.points_lidar, scene.pixels, options.loss, result.depth_factors);
  const detail::DepthWeightedScorer<S> scorer{&result.depth_factors, options.loss};

  std::string last_failure;
  for (int k = 0; k < options.hypotheses_per_scene; ++k) {
    PnpRansacOptions pnp = options.pnp;
    pnp.ransac.seed = options.pnp.ransac.seed + static_cast<std::uint64_t>(k);
    const PnpRansacResult<S> found = solve_pnp_ransac(scene.points_lidar, scene.pixels, camera, pnp, scorer);
    if (!found.ok()) {
      last_failure = found.reason;
      continue;
    }
    PoseHypothesis<S> hypothesis;
    hypothesis.T_camera_lidar = found.T_camera_lidar;
    hypothesis.total_cost = all.cost(found.T_camera_lidar);
    for (std::size_t i = 0; i < found.inlier_mask.size(); ++i) {
      if (found.inlier_mask[i]) hypothesis.inliers.push_back(static_cast<int>(i));
    }
    const bool seen = std::any_of(result.hypotheses.begin(), result.hypotheses.end(),
                                  [&](const PoseHypothesis<S>& other) { return other.inliers == hypothesis.inliers; });
    if (!seen) result.hypotheses.push_back(std::move(hypothesis));
  }
  if (result.hypotheses.empty()) {
    result.reason = "no hypothesis: " + last_failure;
    return result;
  }
  // Stable: equal costs keep the seed order, so the ranking is reproducible.
  std::stable_sort(result.hypotheses.begin(), result.hypotheses.end(),
                   [](const PoseHypothesis<S>& a, const PoseHypothesis<S>& b) { return a.total_cost < b.total_cost; });
  result.T_camera_lidar = result.hypotheses.front().T_camera_lidar;
  const LmResult<S> refined = refine_pose(result.T_camera_lidar, all, options.lm);
  if (refined.ok() && refined.final_cost <= result.hypotheses.front().total_cost) result.T_camera_lidar = refined.T_refined;
  result.success = true;
  return result;
}

/// Eq. (9)–(10) over all scenes, plus `extra_terms` (any term of the gauss_newton.hpp
/// contract, e.g. dense edge terms) in the joint refinement. `extra_terms` is called from
/// the calling thread only (the joint refinement is serial); `camera` from
/// `options.num_threads` threads at once.
template <class Camera, class ExtraTerms>
MultiSceneResult<typename Camera::scalar> solve_multi_scene(const std::vector<SceneCorrespondences<typename Camera::scalar>>& scenes,
                                                            const Camera& camera, const MultiSceneOptions& options,
                                                            const ExtraTerms& extra_terms) {
  using S = typename Camera::scalar;
  options.validate();
  for (std::size_t t = 0; t < scenes.size(); ++t) scenes[t].validate("scenes[" + std::to_string(t) + "]");
  MultiSceneResult<S> result;
  if (scenes.empty()) {
    result.reason = "no scenes";
    return result;
  }
  result.scenes.resize(scenes.size());
  detail::parallel_for(scenes.size(), options.num_threads, [&](std::size_t t) {
    MultiSceneOptions scene_options = options;
    scene_options.num_threads = 1;
    result.scenes[t] = solve_scene_pose(scenes[t], camera, scene_options);
  });

  // Eq. (9): s_t = min(Q_max q_t / sum_j q_j, s_max), rounded up, for the scenes that have hypotheses.
  std::size_t total = 0;
  for (const auto& scene : scenes) total += scene.size();
  const double q_max = options.q_max_per_scene * static_cast<double>(scenes.size());
  std::vector<ReprojectionTerm<S, Camera, DepthWeightedLoss>> terms;
  std::vector<std::vector<Eigen::Matrix<S, 3, 1>>> subset_points(scenes.size());
  std::vector<std::vector<Eigen::Matrix<S, 2, 1>>> subset_pixels(scenes.size());
  std::vector<std::vector<S>> subset_factors(scenes.size());
  std::string failures;
  for (std::size_t t = 0; t < scenes.size(); ++t) {
    const ScenePose<S>& pose = result.scenes[t];
    result.correspondences.push_back(static_cast<int>(scenes[t].size()));
    if (!pose.ok()) {
      result.subsets_used.push_back(0);
      result.reliable_correspondences.push_back(0);
      failures += " scene " + std::to_string(t) + ": " + pose.reason + ";";
      continue;
    }
    const double share = q_max * static_cast<double>(scenes[t].size()) / static_cast<double>(total);
    const int s_t = std::min(std::max(1, static_cast<int>(std::ceil(share))), std::min(options.s_max, static_cast<int>(pose.hypotheses.size())));
    std::vector<char> chosen(scenes[t].size(), 0);
    for (int k = 0; k < s_t; ++k) {
      for (int i : pose.hypotheses[static_cast<std::size_t>(k)].inliers) chosen[static_cast<std::size_t>(i)] = 1;
    }
    for (std::size_t i = 0; i < chosen.size(); ++i) {
      if (!chosen[i]) continue;
      subset_points[t].push_back(scenes[t].points_lidar[i]);
      subset_pixels[t].push_back(scenes[t].pixels[i]);
      subset_factors[t].push_back(pose.depth_factors[i]);
    }
    result.subsets_used.push_back(s_t);
    result.reliable_correspondences.push_back(static_cast<int>(subset_points[t].size()));
  }
  for (std::size_t t = 0; t < scenes.size(); ++t) {
    if (subset_points[t].empty()) continue;
    terms.emplace_back(camera, subset_points[t], subset_pixels[t], options.loss, subset_factors[t]);
  }
  if (terms.empty()) {
    result.reason = "no scene gave a pose:" + failures;
    return result;
  }

  // Eq. (10), started from the scene estimate that the joint cost prefers.
  const auto joint = std::make_tuple(std::cref(terms), std::cref(extra_terms));
  Isometry3<S> start = Isometry3<S>::Identity();
  S best_cost = std::numeric_limits<S>::infinity();
  for (const ScenePose<S>& pose : result.scenes) {
    if (!pose.ok()) continue;
    const S cost = detail::lm::term_cost(joint, pose.T_camera_lidar);
    if (cost < best_cost) {
      best_cost = cost;
      start = pose.T_camera_lidar;
    }
  }
  result.refinement = refine_pose(start, joint, options.lm);
  if (!result.refinement.ok()) {
    result.T_camera_lidar = start;
    result.reason = std::string("joint refinement failed (") + to_string(result.refinement.status) + "): " + result.refinement.reason;
    return result;
  }
  result.T_camera_lidar = result.refinement.T_refined;
  result.covariance = result.refinement.covariance;
  result.success = true;
  return result;
}

/// Tag for a joint refinement without extra terms.
struct NoExtraTerms {
  template <class S>
  void accumulate(const Isometry3<S>&, Eigen::Matrix<S, 6, 6>&, Eigen::Matrix<S, 6, 1>&, S&, int&) const noexcept {}
  template <class S>
  S cost(const Isometry3<S>&) const noexcept {
    return S(0);
  }
};

template <class Camera>
MultiSceneResult<typename Camera::scalar> solve_multi_scene(const std::vector<SceneCorrespondences<typename Camera::scalar>>& scenes,
                                                            const Camera& camera, const MultiSceneOptions& options = {}) {
  return solve_multi_scene(scenes, camera, options, NoExtraTerms{});
}

}  // namespace lcec
