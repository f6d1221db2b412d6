#pragma once
/// \file
/// Robust PnP: P3P (Lambda Twist) inside LO-RANSAC, SQPnP + Levenberg–Marquardt refits on
/// the inliers, and a final LM on all inliers through the real (distorted) camera.
///
///   auto result = lcec::solve_pnp_ransac(points_lidar, pixels, camera, lcec::RansacOptions{});
///   if (result.ok()) use(result.T_camera_lidar);
///
/// Residuals are reprojection errors in pixels. RANSAC measures them on undistorted pixels
/// with the camera's K (exact for a distortion-free camera, and within the distortion's
/// local scale change otherwise); the final refinement uses the camera model itself.

#include <Eigen/Core>
#include <array>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "lcec/core/camera.hpp"
#include "lcec/core/error.hpp"
#include "lcec/core/finite.hpp"
#include "lcec/core/se3.hpp"
#include "lcec/pose/gauss_newton.hpp"
#include "lcec/pose/p3p.hpp"
#include "lcec/pose/pnp.hpp"
#include "lcec/pose/ransac.hpp"
#include "lcec/pose/robust_cost.hpp"

namespace lcec {

struct PnpRansacOptions {
  /// Sampling, threshold (pixels), confidence, seed. The default threshold of 8 px matches
  /// OpenCV's solvePnPRansac; tighten it for clean data.
  RansacOptions ransac = default_ransac();
  /// Iterations of each local-optimisation LM on the inliers.
  int local_refit_iterations = 8;
  /// Fewer inliers than this is "no consensus": three random matches always agree on some
  /// pose, so a handful of inliers is no evidence.
  int min_inliers = 10;
  /// Final LM on the inliers (plain least squares: the ML estimate for Gaussian pixel noise).
  bool refine = true;
  LmOptions final_lm{};

  void validate() const {
    ransac.validate();
    if (local_refit_iterations < 0) throw InvalidArgument("PnpRansacOptions::local_refit_iterations must be >= 0");
    if (min_inliers < 4) throw InvalidArgument("PnpRansacOptions::min_inliers must be >= 4");
    final_lm.validate();
  }

  static RansacOptions default_ransac() {
    RansacOptions options;
    options.max_error = 8.0;
    return options;
  }
};

template <class Scalar>
struct PnpRansacResult {
  bool success = false;
  Isometry3<Scalar> T_camera_lidar = Isometry3<Scalar>::Identity();
  std::vector<char> inlier_mask;
  int num_inliers = 0;
  int iterations = 0;
  /// RMS reprojection error of the inliers at T_camera_lidar (pixels).
  Scalar inlier_rms_px = std::numeric_limits<Scalar>::quiet_NaN();
  /// Tangent [omega; v] covariance of the final refinement (NaN when not refined).
  Eigen::Matrix<Scalar, 6, 6> covariance = Eigen::Matrix<Scalar, 6, 6>::Constant(std::numeric_limits<Scalar>::quiet_NaN());
  std::string reason;
  bool ok() const noexcept { return success; }
};

namespace detail {

/// The RANSAC estimator of PnP (contract in lcec/pose/ransac.hpp). Holds the data in the
/// undistorted pinhole form that P3P and SQPnP need.
template <class Scalar>
class PnpEstimator {
 public:
  using Model = Isometry3<Scalar>;
  using Vec2 = Eigen::Matrix<Scalar, 2, 1>;
  using Vec3 = Eigen::Matrix<Scalar, 3, 1>;
  static constexpr int kSampleSize = 3;
  static constexpr int kMaxModels = 4;

  PnpEstimator(const std::vector<Vec3>& points, std::vector<Vec2> normalized, Scalar fx, Scalar fy, int local_refit_iterations)
      : points_(points),
        normalized_(std::move(normalized)),
        fx_(fx),
        fy_(fy),
        ideal_camera_(fx, fy, 0, 0, 1, 1),
        local_refit_iterations_(local_refit_iterations) {
    bearings_.reserve(points_.size());
    for (const Vec2& n : normalized_) bearings_.push_back(Vec3(n.x(), n.y(), Scalar(1)).normalized());
    // LM residuals in pixels of an ideal camera with principal point 0: fx x/z, fy y/z.
    ideal_pixels_.reserve(points_.size());
    for (const Vec2& n : normalized_) ideal_pixels_.push_back(Vec2(fx_ * n.x(), fy_ * n.y()));
  }

  int num_data() const { return static_cast<int>(points_.size()); }

  int solve_minimal(const int* sample, Model* models) const {
    const std::array<Vec3, 3> world{points_[static_cast<std::size_t>(sample[0])], points_[static_cast<std::size_t>(sample[1])],
                                    points_[static_cast<std::size_t>(sample[2])]};
    const std::array<Vec3, 3> rays{bearings_[static_cast<std::size_t>(sample[0])], bearings_[static_cast<std::size_t>(sample[1])],
                                   bearings_[static_cast<std::size_t>(sample[2])]};
    std::array<Isometry3<Scalar>, 4> solutions;
    const int count = solve_p3p(world, rays, solutions);
    for (int k = 0; k < count; ++k) models[k] = solutions[static_cast<std::size_t>(k)];
    return count;
  }

  double error(const Model& T, int i) const {
    const Vec3 p = T * points_[static_cast<std::size_t>(i)];
    if (!(p.z() > PinholeCamera<Scalar>::kMinDepth)) return std::numeric_limits<double>::infinity();
    const Scalar inv_z = Scalar(1) / p.z();
    const Vec2& n = normalized_[static_cast<std::size_t>(i)];
    const Scalar du = fx_ * (p.x() * inv_z - n.x()), dv = fy_ * (p.y() * inv_z - n.y());
    return std::sqrt(static_cast<double>(du * du + dv * dv));
  }

  /// A few LM iterations on the inliers from `model`; SQPnP (global, non-minimal) only when
  /// that fails. LM from the hypothesis is as accurate and ~4x cheaper than SQPnP on every
  /// refit (bench_pose: 1000 points / 30 % outliers, 1.14 -> ~0.4 ms per RANSAC).
  bool refit(const std::vector<int>& inliers, Model& model) const {
    if (inliers.size() < 6) return false;
    subset_points_.clear();
    subset_pixels_.clear();
    for (int i : inliers) {
      subset_points_.push_back(points_[static_cast<std::size_t>(i)]);
      subset_pixels_.push_back(ideal_pixels_[static_cast<std::size_t>(i)]);
    }
    const ReprojectionTerm<Scalar> term(ideal_camera_, subset_points_, subset_pixels_);
    LmOptions lm;
    lm.max_iterations = local_refit_iterations_;
    LmResult<Scalar> refined = refine_pose(model, term, lm);
    if (!refined.ok()) {
      const PnpSolution<Scalar> global = solve_pnp(points_, normalized_, inliers);
      if (!global.ok) return false;
      refined = refine_pose(global.T_camera_world, term, lm);
      if (!refined.ok()) return false;
    }
    model = refined.T_refined;
    return true;
  }

 private:
  const std::vector<Vec3>& points_;
  std::vector<Vec2> normalized_;
  std::vector<Vec3> bearings_;
  std::vector<Vec2> ideal_pixels_;
  Scalar fx_, fy_;
  PinholeCamera<Scalar> ideal_camera_;
  int local_refit_iterations_;
  // Scratch buffers of refit(), reused across calls (RANSAC is single-threaded).
  mutable std::vector<Vec3> subset_points_;
  mutable std::vector<Vec2> subset_pixels_;
};

}  // namespace detail

/// Estimates T_camera_lidar from 3D LiDAR points and the pixels (distorted, as measured)
/// where `camera` sees them. Hypotheses are scored by `scorer` (MSAC by default; see the
/// Scorer contract in lcec/pose/ransac.hpp). Throws InvalidArgument when the two sizes
/// differ; every other failure (too few points, NaN, degenerate geometry, no consensus, a
/// pixel whose ray is at or beyond 90 degrees from the axis) is reported in the result's
/// `reason`. Residuals, thresholds and inlier_rms_px are measured on the normalised plane
/// z = 1 scaled by the camera's focal lengths on its axis: the camera's own pixels for
/// PinholeCamera up to its distortion, but for a fisheye the pixels of its pinhole view,
/// which stretch the periphery (about 36x radially at 80 degrees for a 190 degree lens), so
/// far-off-axis correspondences there need a wider inlier threshold.
template <class Camera, class Scorer = MsacScorer>
PnpRansacResult<typename Camera::scalar> solve_pnp_ransac(const std::vector<Eigen::Matrix<typename Camera::scalar, 3, 1>>& points_lidar,
                                                          const std::vector<Eigen::Matrix<typename Camera::scalar, 2, 1>>& pixels,
                                                          const Camera& camera, const PnpRansacOptions& options = {},
                                                          const Scorer& scorer = {}) {
  check_camera_model<Camera>();
  options.validate();
  using S = typename Camera::scalar;
  using Vec2 = Eigen::Matrix<S, 2, 1>;
  PnpRansacResult<S> result;
  if (points_lidar.size() != pixels.size()) {
    throw InvalidArgument("solve_pnp_ransac: points_lidar has " + std::to_string(points_lidar.size()) + " entries but pixels has " +
                          std::to_string(pixels.size()));
  }
  if (points_lidar.size() < 4) {
    result.reason = "PnP needs at least 4 correspondences, got " + std::to_string(points_lidar.size());
    return result;
  }
  std::vector<Vec2> normalized;
  normalized.reserve(pixels.size());
  for (std::size_t i = 0; i < pixels.size(); ++i) {
    if (!all_finite(points_lidar[i]) || !all_finite(pixels[i])) {
      result.reason = "correspondence " + std::to_string(i) + " has a non-finite coordinate";
      return result;
    }
    const Eigen::Matrix<S, 3, 1> ray = camera.unproject(pixels[i]);
    if (!all_finite(ray)) {
      result.reason = "pixel " + std::to_string(i) + " cannot be undistorted by the camera model";
      return result;
    }
    if (!(ray.z() > 0)) {  // the estimator works on the normalised plane z = 1
      result.reason = "pixel " + std::to_string(i) + " sees a ray at or beyond 90 degrees from the optical axis";
      return result;
    }
    normalized.emplace_back(ray.x() / ray.z(), ray.y() / ray.z());
  }

  // Pixel thresholds become normalised ones through the focal lengths on the axis.
  Vec2 focal;
  if (!detail::try_axis_focal_lengths(camera, focal)) {
    result.reason = "the camera model's Jacobian on its optical axis is not a positive diagonal";
    return result;
  }
  const detail::PnpEstimator<S> estimator(points_lidar, std::move(normalized), focal.x(), focal.y(), options.local_refit_iterations);
  const RansacReport<Isometry3<S>> report = ransac(estimator, options.ransac, scorer);
  result.iterations = report.iterations;
  if (!report.ok()) {
    result.reason = report.reason;
    return result;
  }
  result.T_camera_lidar = report.model;
  result.inlier_mask = report.inlier_mask;
  result.num_inliers = report.num_inliers;

  if (options.refine && report.num_inliers >= 6) {
    std::vector<Eigen::Matrix<S, 3, 1>> inlier_points;
    std::vector<Vec2> inlier_pixels;
    for (std::size_t i = 0; i < pixels.size(); ++i) {
      if (!report.inlier_mask[i]) continue;
      inlier_points.push_back(points_lidar[i]);
      inlier_pixels.push_back(pixels[i]);
    }
    const ReprojectionTerm<S, Camera> term(camera, inlier_points, inlier_pixels);
    const LmResult<S> refined = refine_pose(report.model, term, options.final_lm);
    if (refined.ok()) {
      result.T_camera_lidar = refined.T_refined;
      result.covariance = refined.covariance;
    }
  }
  // Inliers and their RMS at the final pose.
  double sum_squared = 0;
  result.num_inliers = 0;
  for (std::size_t i = 0; i < pixels.size(); ++i) {
    const double e = estimator.error(result.T_camera_lidar, static_cast<int>(i));
    result.inlier_mask[i] = e < options.ransac.max_error ? 1 : 0;
    if (result.inlier_mask[i]) {
      ++result.num_inliers;
      sum_squared += e * e;
    }
  }
  if (result.num_inliers < options.min_inliers) {
    result.reason = "no consensus: the best pose has " + std::to_string(result.num_inliers) + " inliers, fewer than min_inliers (" +
                    std::to_string(options.min_inliers) + ")";
    return result;
  }
  result.inlier_rms_px = static_cast<S>(std::sqrt(sum_squared / result.num_inliers));
  result.success = true;
  return result;
}

/// As above with only the RANSAC options given.
template <class Camera>
PnpRansacResult<typename Camera::scalar> solve_pnp_ransac(const std::vector<Eigen::Matrix<typename Camera::scalar, 3, 1>>& points_lidar,
                                                          const std::vector<Eigen::Matrix<typename Camera::scalar, 2, 1>>& pixels,
                                                          const Camera& camera, const RansacOptions& ransac_options) {
  PnpRansacOptions options;
  options.ransac = ransac_options;
  return solve_pnp_ransac(points_lidar, pixels, camera, options);
}

}  // namespace lcec
