#pragma once
/// \file
/// The truth-free verdict on a calibration (issue 13): independent estimates of the same
/// extrinsic — one multi-view PnP per scene (DPCM's correspondences, Eq. 7) and one dense
/// edge alignment per scene — are compared with the joint result. Their spread about it (for
/// the edge estimates also weighted by the information each scene carries) gives
/// a per-axis 1-sigma that includes their disagreement, not only the curvature of the joint
/// cost ((J^T W J)^-1 of Eq. 10 is ~100x too confident: it sees neither the correspondences'
/// outliers nor the edge objective's bias); the joint edge alignment restarted from the
/// result says whether the dense and the sparse evidence agree, and the same alignment with the
/// focal lengths scaled a little either way whether the intrinsics fit (a wrong focal length
/// biases every scene alike, which no spread shows). Nor can the spread show how far apart
/// the LiDAR's scan lines are, which limits every estimate alike: a floor from that gap.

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <limits>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "lcec/alignment/edge_alignment.hpp"
#include "lcec/core/camera.hpp"
#include "lcec/core/error.hpp"
#include "lcec/core/finite.hpp"
#include "lcec/core/se3.hpp"
#include "lcec/detail/parallel.hpp"
#include "lcec/projection/layout.hpp"

namespace lcec {

enum class Verdict {
  reliable,             ///< the independent estimates agree with the result within the thresholds
  unreliable,           ///< they do not (reason says which signal failed)
  not_enough_evidence,  ///< too few independent estimates to judge (reason says why)
};

inline const char* to_string(Verdict verdict) noexcept {
  switch (verdict) {
    case Verdict::reliable: return "reliable";
    case Verdict::unreliable: return "unreliable";
    case Verdict::not_enough_evidence: return "not_enough_evidence";
  }
  return "unknown";
}

/// An estimate's offset from the result: the rotation vector of R_estimate R_result^T
/// (degrees, about the camera's x y z) and the camera-centre difference (metres, in the
/// cloud's frame). These are also the axes of QualityReport's sigmas.
struct PoseOffset {
  Eigen::Vector3d rotation_deg = Eigen::Vector3d::Constant(std::numeric_limits<double>::quiet_NaN());
  Eigen::Vector3d centre_m = Eigen::Vector3d::Constant(std::numeric_limits<double>::quiet_NaN());
  bool finite() const { return all_finite(rotation_deg) && all_finite(centre_m); }
};

template <class Scalar>
PoseOffset pose_offset(const Isometry3<Scalar>& estimate, const Isometry3<Scalar>& reference) {
  const Isometry3<double> E = estimate.template cast<double>(), R = reference.template cast<double>();
  PoseOffset offset;
  offset.rotation_deg = so3_log<double>(E.linear() * R.linear().transpose()) * (180.0 / 3.14159265358979323846);
  offset.centre_m = camera_centre_in_lidar(E) - camera_centre_in_lidar(R);
  return offset;
}

struct QualityOptions {
  bool enabled = true;
  /// Scenes with their own PnP pose needed for a verdict (one scene has nothing to agree with).
  int min_independent_estimates = 2;
  // The thresholds were read off the labelled runs of scripts/quality-protocol.sh on the
  // tuning halves (KITTI raw and KITTI-360 frames 0:5, the 64-beam street; before the edge
  // spread was weighted by information, which changed none of their verdicts): right runs
  // (<= 0.5 deg / 0.1 m) had sigmas <= 0.095 deg / 0.028 m and edge shifts <= 0.07 deg /
  // 0.024 m; the wrong ones that reached a verdict had a sigma >= 0.19 deg or 0.07 m.
  /// A result is reliable when every per-axis 1-sigma is at most these...
  double max_sigma_rotation_deg = 0.2;
  double max_sigma_centre_m = 0.05;
  /// ...and the joint edge alignment restarted from it stays within these.
  double max_edge_shift_rotation_deg = 0.3;
  double max_edge_shift_centre_m = 0.06;
  /// Added in quadrature to every sigma: the bias both kinds of estimate share, which their
  /// spread cannot show.
  double sigma_floor_rotation_deg = 0.05;
  double sigma_floor_centre_m = 0.01;
  /// Also in quadrature, from the scan itself: the LiDAR evidence lies on its scan lines, so a
  /// feature's position across them is known only to within the line gap g
  /// (LidarEdges::scan_line_gap_deg); every scene shares that geometry, so the spread cannot
  /// show it. The rotation about the level axis across the optical axis (the camera's x for a
  /// level camera) gets g / sqrt(12) (the 1-sigma of an offset uniform over the gap) and the
  /// camera centre's height (the cloud's z) the same angle times the edge points' median
  /// distance from the camera. At 16 beams (g = 2 deg) the synthetic streets 1-2 ended
  /// 1.1-1.4 deg off about that axis, every estimate agreeing, one of them with 1-sigma 0.09 deg
  /// and `success`; a 64-beam scan (0.33 deg where the camera looks) gets 0.1 deg.
  bool scan_line_floor = true;
  /// The edge alignments from the result (the joint one and one per scene): fine taus only,
  /// a local check. With the coarse stage's 20-10-5-3 the joint one moved right results on
  /// KITTI raw frames 0:5 by 0.38-0.43 deg (another local minimum); with 5-3 by <= 0.06 deg,
  /// and a result 1.5 deg off on the synthetic street still by 0.46 deg.
  std::vector<double> edge_tau_schedule_px{5.0, 3.0};
  /// The intrinsics check (cameras with `with_focal_scale`): the joint edge alignment is
  /// refined from the result with the focal lengths scaled by 1 - probe and 1 + probe, and
  /// the lower of their costs must exceed the cost with the camera's own by this fraction.
  /// Read off scripts/quality-protocol.sh -n 3 (a focal length 5 % off biases the pose alike
  /// in every scene, so the spread of the per-scene estimates cannot show it): on the right
  /// runs of KITTI raw frames 0:5 and of the 64-beam streets (kitti, vehicle and side rigs) the
  /// rise was >= 3.9 %; on their focal-1.05 runs <= 0.26 %. It held elsewhere: KITTI raw
  /// frames 5:10 right >= 3.2 %, focal-1.05 -0.26 %; and it failed on 32 of the 34 wrong
  /// multi-scene runs that reached a verdict (alone on 6).
  double focal_probe_scale = 0.02;
  double min_focal_contrast = 0.01;
  /// The depth check: the joint edge alignment refined from the result with each scene's
  /// nearer half of the edge points (by distance from the camera) and with the farther half;
  /// their camera centres must lie within this (m). A focal length off, or a camera centre
  /// traded for one, fits one depth and not the other. Read off scripts/quality-protocol.sh
  /// -n 3: KITTI-360 frames 5:10 with the focal length 5 % off ended 0.79 deg / 1.04 m off
  /// with every other signal passed (focal contrast 0.018: KITTI-360's right runs have
  /// 0.003-0.008, so that check cannot be tightened there), and the halves 0.35 m apart; the
  /// right runs of KITTI raw, KITTI-360 and the synthetic street had them 0.03-0.13 m apart.
  /// 0: no depth check.
  double max_depth_split_centre_m = 0.25;
  /// The per-scene edge alignments (each scene refined alone from the result) must scatter
  /// about the result: their mean rotation offset at most this (deg). The side rig from
  /// 10 deg / 1 m (seed 4) ended 2.70 deg / 0.28 m off with every other check passed (its tilt
  /// against its height: the information-weighted spread hid it), and its ten scenes all moved
  /// back toward the truth, 0.5-4.6 deg, mean 2.2; on scripts/quality-protocol.sh -n 3 the right
  /// runs' means were at most 0.68 deg (KITTI-360), the wrong runs' up to 2.18.
  double max_scene_edge_mean_deg = 1.0;

  void validate() const {
    if (min_independent_estimates < 2) {
      throw InvalidArgument("QualityOptions::min_independent_estimates must be >= 2, got " + std::to_string(min_independent_estimates));
    }
    const auto positive = [](double value, const char* name) {
      if (!(value > 0) || !std::isfinite(value)) throw InvalidArgument(std::string("QualityOptions::") + name + " must be finite and > 0, got " + std::to_string(value));
    };
    positive(max_sigma_rotation_deg, "max_sigma_rotation_deg");
    positive(max_sigma_centre_m, "max_sigma_centre_m");
    positive(max_edge_shift_rotation_deg, "max_edge_shift_rotation_deg");
    positive(max_edge_shift_centre_m, "max_edge_shift_centre_m");
    positive(max_scene_edge_mean_deg, "max_scene_edge_mean_deg");
    if (!(sigma_floor_rotation_deg >= 0) || !std::isfinite(sigma_floor_rotation_deg)) {
      throw InvalidArgument("QualityOptions::sigma_floor_rotation_deg must be finite and >= 0");
    }
    if (!(sigma_floor_centre_m >= 0) || !std::isfinite(sigma_floor_centre_m)) throw InvalidArgument("QualityOptions::sigma_floor_centre_m must be finite and >= 0");
    if (edge_tau_schedule_px.empty()) throw InvalidArgument("QualityOptions::edge_tau_schedule_px must not be empty");
    for (const double tau : edge_tau_schedule_px) positive(tau, "edge_tau_schedule_px[]");
    if (!(focal_probe_scale > 0 && focal_probe_scale < 0.5)) throw InvalidArgument("QualityOptions::focal_probe_scale must be in (0, 0.5), got " + std::to_string(focal_probe_scale));
    if (!std::isfinite(min_focal_contrast)) throw InvalidArgument("QualityOptions::min_focal_contrast must be finite");
    if (!(max_depth_split_centre_m >= 0) || !std::isfinite(max_depth_split_centre_m)) {
      throw InvalidArgument("QualityOptions::max_depth_split_centre_m must be finite and >= 0, got " + std::to_string(max_depth_split_centre_m));
    }
  }
};

struct QualityReport {
  Verdict verdict = Verdict::not_enough_evidence;
  std::string reason;
  /// Per-axis 1-sigma of the result (axes of PoseOffset), per kind of estimate, the larger
  /// of the two kinds, with the floor in quadrature. NaN without evidence. PnP: 1.4826 times
  /// the median absolute offset of the per-scene poses over sqrt(scenes). Edges: per axis the
  /// smaller of the same spread and the spread with each scene weighted by the information its
  /// edges carry at its own alignment (detail::information_weighted_error).
  Eigen::Vector3d sigma_rotation_deg = Eigen::Vector3d::Constant(std::numeric_limits<double>::quiet_NaN());
  Eigen::Vector3d sigma_centre_m = Eigen::Vector3d::Constant(std::numeric_limits<double>::quiet_NaN());
  /// The independent estimates: per scene, its PnP pose and its own edge alignment (NaN
  /// where the scene has none).
  std::vector<PoseOffset> scene_pnp, scene_edges;
  int independent_estimates = 0;  ///< scenes with a PnP pose
  PoseOffset edge_shift;          ///< the joint edge alignment restarted from the result
  /// min(cost(1 - probe), cost(1 + probe)) / cost(1) - 1: how much worse the edges fit with
  /// the focal lengths scaled by 1 - and 1 + focal_probe_scale (each refined from the result) than
  /// with the camera's own; NaN when the camera model cannot be scaled or there are no frames.
  double focal_contrast = std::numeric_limits<double>::quiet_NaN();
  PoseOffset coarse_offset;       ///< the coarse stage's pose
  /// The far-half edge alignment's pose relative to the near-half one's (the depth check;
  /// NaN when it was off or a half had fewer than 6 points).
  PoseOffset depth_split;
  /// The plain mean of the finite scene_edges (NaN with none).
  PoseOffset scene_edge_mean;
  /// The median of the scenes' LidarEdges::scan_line_gap_deg (NaN without edge frames).
  double scan_line_gap_deg = std::numeric_limits<double>::quiet_NaN();
};

namespace detail {

/// The element of rank size / 2 (NaN for none).
inline double median_of(std::vector<double> values) {
  if (values.empty()) return std::numeric_limits<double>::quiet_NaN();
  const auto middle = values.begin() + static_cast<std::ptrdiff_t>(values.size() / 2);
  std::nth_element(values.begin(), middle, values.end());
  return *middle;
}

/// Root-mean-square of the finite offsets per axis, over sqrt(count): the standard error of a
/// mean of that many estimates scattered like them about the result.
inline std::pair<Eigen::Vector3d, Eigen::Vector3d> standard_error(const std::vector<PoseOffset>& offsets, int& count) {
  Eigen::Vector3d rotation = Eigen::Vector3d::Zero(), centre = Eigen::Vector3d::Zero();
  count = 0;
  for (const PoseOffset& o : offsets) {
    if (!o.finite()) continue;
    rotation += o.rotation_deg.cwiseAbs2();
    centre += o.centre_m.cwiseAbs2();
    ++count;
  }
  if (count == 0) return {Eigen::Vector3d::Constant(std::numeric_limits<double>::quiet_NaN()), Eigen::Vector3d::Constant(std::numeric_limits<double>::quiet_NaN())};
  const double n = static_cast<double>(count);
  return {(rotation / n).cwiseSqrt() / std::sqrt(n), (centre / n).cwiseSqrt() / std::sqrt(n)};
}

/// As standard_error, with the root-mean-square taken robustly: 1.4826 times the median
/// absolute offset per axis (the RMS for normal scatter), so that one scene whose own estimate
/// failed does not set the sigma of a result that does not follow it.
inline std::pair<Eigen::Vector3d, Eigen::Vector3d> robust_standard_error(const std::vector<PoseOffset>& offsets, int& count) {
  std::array<std::vector<double>, 6> magnitudes;
  count = 0;
  for (const PoseOffset& o : offsets) {
    if (!o.finite()) continue;
    for (int axis = 0; axis < 3; ++axis) {
      magnitudes[static_cast<std::size_t>(axis)].push_back(std::abs(o.rotation_deg(axis)));
      magnitudes[static_cast<std::size_t>(axis) + 3].push_back(std::abs(o.centre_m(axis)));
    }
    ++count;
  }
  if (count == 0) return {Eigen::Vector3d::Constant(std::numeric_limits<double>::quiet_NaN()), Eigen::Vector3d::Constant(std::numeric_limits<double>::quiet_NaN())};
  const double scale = 1.4826 / std::sqrt(static_cast<double>(count));
  Eigen::Vector3d rotation, centre;
  for (int axis = 0; axis < 3; ++axis) {
    rotation(axis) = scale * median_of(magnitudes[static_cast<std::size_t>(axis)]);
    centre(axis) = scale * median_of(magnitudes[static_cast<std::size_t>(axis) + 3]);
  }
  return {rotation, centre};
}

/// The depth check of QualityOptions::max_depth_split_centre_m: the edge alignment refined
/// from T with each frame's points nearer than its median distance from `anchor`, and with
/// the rest; the far pose relative to the near one (NaN when a half has < 6 points). The
/// frames lend their distance fields to the halves and get them back.
template <class Scalar, class Camera>
PoseOffset depth_split_offset(std::vector<EdgeFrame<Scalar>>& frames, const Camera& camera, const Isometry3<Scalar>& T,
                              const Eigen::Matrix<Scalar, 3, 1>& anchor, const EdgeAlignmentOptions& options) {
  std::array<std::vector<EdgeFrame<Scalar>>, 2> halves;  // near, far
  std::array<std::size_t, 2> points{};
  for (const EdgeFrame<Scalar>& frame : frames) {
    std::vector<double> distances;
    for (const auto& p : frame.lidar.points_lidar) distances.push_back(static_cast<double>((p - anchor).norm()));
    const double median = median_of(distances);
    for (std::vector<EdgeFrame<Scalar>>& half : halves) half.emplace_back();
    for (std::size_t i = 0; i < distances.size(); ++i) {
      const std::size_t h = distances[i] < median ? 0 : 1;
      halves[h].back().lidar.points_lidar.push_back(frame.lidar.points_lidar[i]);
      halves[h].back().bins.push_back(frame.bins[i]);
      ++points[h];
    }
  }
  if (points[0] < 6 || points[1] < 6) return PoseOffset{};
  std::array<Isometry3<Scalar>, 2> aligned;
  for (std::size_t h = 0; h < 2; ++h) {
    for (std::size_t f = 0; f < frames.size(); ++f) std::swap(halves[h][f].image, frames[f].image);
    aligned[h] = refine_edge_alignment(halves[h], camera, T, anchor, options);
    for (std::size_t f = 0; f < frames.size(); ++f) std::swap(halves[h][f].image, frames[f].image);
  }
  return pose_offset(aligned[1], aligned[0]);
}

using Matrix6d = Eigen::Matrix<double, 6, 6>;
using Vector6d = Eigen::Matrix<double, 6, 1>;

/// The information-weighted mean of offsets d_t whose precision differs by estimate and by
/// axis, m = H^-1 sum_t H_t d_t with H = sum_t H_t (H_t: the Gauss-Newton information of
/// estimate t, in PoseOffset's axes), and the covariance of the reference the offsets are
/// taken from, H^-1 (sum_t H_t e_t e_t^T H_t) H^-1 (a sandwich over estimates). An estimate
/// that pins an axis (or a coupled pair, such as a sideways camera's tilt and height) only
/// weakly wanders along it alone without moving the joint result, and counts as little as it
/// constrains it. `centred`: e_t = d_t - m and the covariance scaled by k / (k - 1) (the
/// spread about the estimates' own mean); otherwise e_t = d_t (about the reference itself,
/// which includes its disagreement with them). With equal H_t the mean is the plain mean and
/// the variances are the RMS of e_t over sqrt(k). Estimates with a non-finite offset or
/// information are skipped; `count` is how many were used.
struct WeightedOffsets {
  bool ok = false;  ///< false: no estimate, or singular summed information
  int count = 0;
  Vector6d mean = Vector6d::Zero();
  Matrix6d covariance = Matrix6d::Zero();
};

inline WeightedOffsets weighted_offsets(const std::vector<PoseOffset>& offsets, const std::vector<Matrix6d>& information, bool centred) {
  WeightedOffsets result;
  Matrix6d H = Matrix6d::Zero();
  Vector6d sum = Vector6d::Zero();
  std::vector<std::size_t> used;
  for (std::size_t t = 0; t < offsets.size() && t < information.size(); ++t) {
    if (!offsets[t].finite() || !all_finite(information[t])) continue;
    Vector6d d;
    d << offsets[t].rotation_deg, offsets[t].centre_m;
    H += information[t];
    sum += information[t] * d;
    used.push_back(t);
  }
  result.count = static_cast<int>(used.size());
  if (used.empty() || (centred && used.size() < 2)) return result;
  const Eigen::LDLT<Matrix6d> solver(H);
  if (solver.info() != Eigen::Success || !(solver.vectorD().minCoeff() > 1e-12 * solver.vectorD().maxCoeff())) return result;
  const Matrix6d H_inverse = solver.solve(Matrix6d::Identity());
  result.mean = H_inverse * sum;
  Matrix6d meat = Matrix6d::Zero();
  for (const std::size_t t : used) {
    Vector6d e;
    e << offsets[t].rotation_deg, offsets[t].centre_m;
    if (centred) e -= result.mean;
    const Vector6d score = information[t] * e;
    meat += score * score.transpose();
  }
  const double k = static_cast<double>(used.size());
  result.covariance = H_inverse * meat * H_inverse * (centred ? k / (k - 1.0) : 1.0);
  result.ok = all_finite(result.covariance);
  return result;
}

/// Per-axis standard error of the result from the per-scene estimates, each weighted by its
/// information (weighted_offsets about the result). NaN when it cannot be formed.
inline std::pair<Eigen::Vector3d, Eigen::Vector3d> information_weighted_error(const std::vector<PoseOffset>& offsets, const std::vector<Matrix6d>& information) {
  const WeightedOffsets weighted = weighted_offsets(offsets, information, false);
  if (!weighted.ok) {
    const Eigen::Vector3d none = Eigen::Vector3d::Constant(std::numeric_limits<double>::quiet_NaN());
    return {none, none};
  }
  const Vector6d variance = weighted.covariance.diagonal().cwiseMax(0.0);
  return {variance.head<3>().cwiseSqrt(), variance.tail<3>().cwiseSqrt()};
}

/// The left perturbation [omega, v] of T (perturb_left(T, delta)) that moves PoseOffset by a
/// small d, to first order: omega = d_rotation in radians, v = -R d_centre (the camera centre
/// -R^T t moves by -R^T v).
template <class Scalar>
Matrix6d tangent_from_offset(const Isometry3<Scalar>& T) {
  Matrix6d M = Matrix6d::Zero();
  M.topLeftCorner<3, 3>() = Eigen::Matrix3d::Identity() * (3.14159265358979323846 / 180.0);
  M.bottomRightCorner<3, 3>() = -T.linear().template cast<double>();
  return M;
}

/// Gauss-Newton information of `frames`' edge residuals (truncated at tau) at T, in
/// PoseOffset's axes (rotation in degrees, camera centre in metres).
template <class Scalar, class Camera>
Matrix6d edge_information(const std::vector<EdgeFrame<Scalar>>& frames, const Camera& camera, const Isometry3<Scalar>& T, double tau_px) {
  Matrix6d JtJ = Matrix6d::Zero();
  Eigen::Matrix<double, 6, 1> JtWr = Eigen::Matrix<double, 6, 1>::Zero();
  double cost = 0;
  int count = 0;
  EdgeAlignmentTerm<Scalar, Camera>(frames, camera, tau_px).accumulate(T.template cast<double>(), JtJ, JtWr, cost, count);
  const Matrix6d M = tangent_from_offset(T);
  return M.transpose() * JtJ * M;
}

}  // namespace detail

/// Judges T (the joint result) against the independent estimates: `scene_pnp[t]` is scene
/// t's own PnP pose (first = false: it has none), `frames` the scenes' edge frames (may be
/// empty: no edge signals). Never throws for data it cannot judge: the
/// verdict is `not_enough_evidence` with the reason. `camera` (and its with_focal_scale
/// copies) is called from `num_threads` threads at once (0: hardware concurrency; 1: the
/// calling thread only).
template <class Scalar, class Camera>
QualityReport assess_quality(const Isometry3<Scalar>& T, const Isometry3<Scalar>& T_coarse, const std::vector<std::pair<bool, Isometry3<Scalar>>>& scene_pnp,
                             std::vector<EdgeFrame<Scalar>> frames, const Camera& camera, const EdgeAlignmentOptions& edge_options,
                             const QualityOptions& options, int num_threads) {
  QualityReport report;
  report.coarse_offset = pose_offset(T_coarse, T);
  for (const auto& [ok, pose] : scene_pnp) report.scene_pnp.push_back(ok ? pose_offset(pose, T) : PoseOffset{});

  EdgeAlignmentOptions local = edge_options;
  local.global_search = false;
  // Pixels as given, for every camera: the focal probes below then refine and compare their
  // costs at the same taus, and the thresholds were chosen at these (at the calibration's
  // scaled taus a fisheye's 318 px view lost the focal contrast: 3 scenes, -0.0003 against
  // the 0.01 threshold).
  local.tau_schedule_px = options.edge_tau_schedule_px;
  local.schedule_focal_px = 0;
  const Eigen::Matrix<Scalar, 3, 1> anchor = detail::camera_centre(T);
  std::vector<detail::Matrix6d> scene_information;
  double scan_line_distance = 0;  // median distance of the edge points from the camera, metres
  if (!frames.empty()) {
    // The camera's own focal lengths, then scaled by 1 - probe and 1 + probe (when it can be).
    const int variants = has_focal_scale_v<Camera> ? 3 : 1;
    std::array<double, 3> cost{};
    detail::parallel_for(static_cast<std::size_t>(variants), num_threads, [&](std::size_t k) {
      const auto refine = [&](const Camera& c) {
        const Isometry3<Scalar> refined = refine_edge_alignment(frames, c, T, anchor, local);
        cost[k] = detail::edge_cost(frames, c, refined, 0, local.tau_schedule_px.back(), 2);
        return refined;
      };
      if (k == 0) {
        report.edge_shift = pose_offset(refine(camera), T);
      } else if constexpr (has_focal_scale_v<Camera>) {
        refine(camera.with_focal_scale(static_cast<Scalar>(k == 1 ? 1.0 - options.focal_probe_scale : 1.0 + options.focal_probe_scale)));
      }
    });
    if (variants == 3 && cost[0] > 0) report.focal_contrast = std::min(cost[1], cost[2]) / cost[0] - 1.0;
    std::vector<double> gaps, distances;
    for (const EdgeFrame<Scalar>& frame : frames) {
      if (std::isfinite(frame.lidar.scan_line_gap_deg)) gaps.push_back(frame.lidar.scan_line_gap_deg);
      for (const auto& p : frame.lidar.points_lidar) distances.push_back(static_cast<double>((p - anchor).norm()));
    }
    report.scan_line_gap_deg = detail::median_of(std::move(gaps));
    if (!distances.empty()) scan_line_distance = detail::median_of(std::move(distances));
    if (options.max_depth_split_centre_m > 0) report.depth_split = detail::depth_split_offset(frames, camera, T, anchor, local);
    // One frame per alignment: moved, not copied (a frame holds its distance fields).
    std::vector<std::vector<EdgeFrame<Scalar>>> singles(frames.size());
    for (std::size_t t = 0; t < frames.size(); ++t) singles[t].push_back(std::move(frames[t]));
    report.scene_edges.resize(frames.size());
    scene_information.assign(frames.size(), detail::Matrix6d::Constant(std::numeric_limits<double>::quiet_NaN()));
    detail::parallel_for(frames.size(), num_threads, [&](std::size_t t) {
      if (singles[t].front().size() < 6) return;
      const Isometry3<Scalar> aligned = refine_edge_alignment(singles[t], camera, T, anchor, local);
      report.scene_edges[t] = pose_offset(aligned, T);
      scene_information[t] = detail::edge_information(singles[t], camera, aligned, local.tau_schedule_px.back());
    });
  }

  int pnp_count = 0, edge_count = 0;
  {
    PoseOffset sum{Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()};
    int finite = 0;
    for (const PoseOffset& o : report.scene_edges) {
      if (!o.finite()) continue;
      sum.rotation_deg += o.rotation_deg;
      sum.centre_m += o.centre_m;
      ++finite;
    }
    if (finite > 0) report.scene_edge_mean = PoseOffset{sum.rotation_deg / static_cast<double>(finite), sum.centre_m / static_cast<double>(finite)};
  }
  // The PnP estimates' spread robustly. They follow the views DPCM matched at, so their spread
  // is small on wrong results too (at most 0.044 deg on the labelled runs; on every run whose
  // sigma failed but two the edges' spread was the larger), and one whose PnP failed is an
  // outlier, not evidence: on KITTI raw one scene's PnP 0.28 m off along the optical axis,
  // the other four within 6 mm, made a 0.17 deg / 0.03 m result's camera-centre sigma
  // 0.056 m (unreliable) where its edges' spread was 0.014 m.
  const auto [pnp_rotation, pnp_centre] = detail::robust_standard_error(report.scene_pnp, pnp_count);
  // The edge estimates' spread two ways, per axis the smaller. The plain one overstates an
  // axis that single scenes pin only weakly (they wander along it alone: a sideways camera's
  // tilt against its height, 0.35 deg for a 0.11 deg error); the information-weighted one an
  // axis that a scene pins strongly but with its own bias (street scenes 0.8 deg off in the
  // roll they pin best: 0.23 deg for a 0.06 deg error).
  const auto [weighted_rotation, weighted_centre] = detail::information_weighted_error(report.scene_edges, scene_information);
  const auto [plain_rotation, plain_centre] = detail::standard_error(report.scene_edges, edge_count);
  const auto smaller = [](const Eigen::Vector3d& weighted, const Eigen::Vector3d& plain) {
    return all_finite(weighted) ? weighted.cwiseMin(plain).eval() : plain;
  };
  const Eigen::Vector3d edge_rotation = smaller(weighted_rotation, plain_rotation), edge_centre = smaller(weighted_centre, plain_centre);
  report.independent_estimates = pnp_count;
  if (pnp_count < options.min_independent_estimates) {
    report.reason = std::to_string(pnp_count) + " scene(s) gave their own PnP pose; a verdict needs " + std::to_string(options.min_independent_estimates) +
                    " independent estimates to compare (add scenes)";
    return report;
  }
  const auto combine = [](const Eigen::Vector3d& a, const Eigen::Vector3d& b, double floor) {
    const Eigen::Vector3d larger = all_finite(b) ? a.cwiseMax(b) : a;
    return (larger.cwiseAbs2() + Eigen::Vector3d::Constant(floor * floor)).cwiseSqrt().eval();
  };
  report.sigma_rotation_deg = combine(pnp_rotation, edge_rotation, options.sigma_floor_rotation_deg);
  report.sigma_centre_m = combine(pnp_centre, edge_centre, options.sigma_floor_centre_m);
  if (options.scan_line_floor && std::isfinite(report.scan_line_gap_deg)) {
    // The lines run level in the cloud's frame (levelled_edge_view): the elevation is what
    // they leave uncertain, a rotation about the level axis across the optical axis and the
    // camera centre's height (the cloud's z).
    const double rotation_floor = report.scan_line_gap_deg / std::sqrt(12.0);
    const double centre_floor = scan_line_distance * std::tan(rotation_floor * (3.14159265358979323846 / 180.0));
    const Eigen::Matrix3d R = T.linear().template cast<double>();
    const Eigen::Vector3d across = Eigen::Vector3d::UnitZ().cross(R.row(2).transpose());  // level, across the optical axis
    if (across.norm() > 1e-9) {
      const Eigen::Vector3d floors = (R * across.normalized()).cwiseAbs() * rotation_floor;  // about the camera's x y z
      report.sigma_rotation_deg = (report.sigma_rotation_deg.cwiseAbs2() + floors.cwiseAbs2()).cwiseSqrt().eval();
    }
    report.sigma_centre_m.z() = std::hypot(report.sigma_centre_m.z(), centre_floor);
  }

  std::string failed;
  const auto check = [&](double value, double limit, const std::string& what) {
    if (!(value <= limit)) failed += (failed.empty() ? "" : "; ") + what + " " + std::to_string(value) + " > " + std::to_string(limit);
  };
  check(report.sigma_rotation_deg.maxCoeff(), options.max_sigma_rotation_deg, "rotation 1-sigma (deg)");
  check(report.sigma_centre_m.maxCoeff(), options.max_sigma_centre_m, "camera-centre 1-sigma (m)");
  if (report.edge_shift.finite()) {
    check(report.edge_shift.rotation_deg.norm(), options.max_edge_shift_rotation_deg, "edge alignment from the result moved (deg)");
    check(report.edge_shift.centre_m.norm(), options.max_edge_shift_centre_m, "edge alignment from the result moved (m)");
  }
  if (report.depth_split.finite()) {
    check(report.depth_split.centre_m.norm(), options.max_depth_split_centre_m, "the near and far edges' camera centres differ (m)");
  }
  if (report.scene_edge_mean.finite()) {
    check(report.scene_edge_mean.rotation_deg.norm(), options.max_scene_edge_mean_deg, "the scenes' own edge alignments moved from the result on average (deg)");
  }
  if (std::isfinite(report.focal_contrast) && !(report.focal_contrast >= options.min_focal_contrast)) {
    std::ostringstream what;
    what << "the edges fit focal lengths " << 100.0 * options.focal_probe_scale << " % off about as well (contrast " << report.focal_contrast << " < "
         << options.min_focal_contrast << "): the intrinsics or the pose are wrong";
    failed += (failed.empty() ? "" : "; ") + what.str();
  }
  report.verdict = failed.empty() ? Verdict::reliable : Verdict::unreliable;
  report.reason = failed;
  return report;
}

}  // namespace lcec
