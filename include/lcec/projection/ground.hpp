#pragma once
/// \file
/// Ground plane of a LiDAR scan: RANSAC on 3-point samples (lcec::Random, seeded from the
/// options), optionally restricted to planes whose normal is within max_tilt_deg of +z
/// (LiDAR frame, z up), then least-squares refits (centroid + smallest principal axis of the
/// inliers) until the inlier set stops changing (at most refit_iterations). Used to remove the
/// ground before rendering the depth view (Renderer::render with an exclude mask), so that
/// cars do not join the road through their tyres (ARCHITECTURE.md "Measured choices").
///
/// Plane: normal . p + offset = 0, |normal| = 1, normal.z >= 0 (pointing up). Inlier:
/// |normal . p + offset| <= distance. All arithmetic in double.

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "lcec/core/error.hpp"
#include "lcec/core/finite.hpp"
#include "lcec/core/point_traits.hpp"
#include "lcec/core/random.hpp"
#include "lcec/core/symmetric_eigen.hpp"

namespace lcec {

/// Options of fit_ground_plane.
struct GroundOptions {
  /// Inlier distance to the plane, metres.
  double distance = 0.15;
  /// RANSAC samples.
  int iterations = 200;
  /// Seed of the sampler.
  std::uint64_t seed = 0;
  /// Accept only planes whose normal is within max_tilt_deg of +z.
  bool up_prior = true;
  double max_tilt_deg = 20.0;
  /// Least-squares refits after RANSAC (each on the inliers of the previous plane).
  int refit_iterations = 3;

  void validate() const {
    if (!std::isfinite(distance) || !(distance > 0)) throw InvalidArgument("GroundOptions::distance must be finite and > 0, got " + std::to_string(distance));
    if (iterations < 1) throw InvalidArgument("GroundOptions::iterations must be >= 1, got " + std::to_string(iterations));
    if (!std::isfinite(max_tilt_deg) || !(max_tilt_deg >= 0) || !(max_tilt_deg <= 90)) {
      throw InvalidArgument("GroundOptions::max_tilt_deg must be in [0, 90], got " + std::to_string(max_tilt_deg));
    }
    if (refit_iterations < 0) throw InvalidArgument("GroundOptions::refit_iterations must be >= 0, got " + std::to_string(refit_iterations));
  }
};

/// Result of fit_ground_plane.
template <class Scalar>
struct GroundPlane {
  /// Unit normal (z >= 0) and offset: normal . p + offset = 0.
  Eigen::Matrix<Scalar, 3, 1> normal = Eigen::Matrix<Scalar, 3, 1>::UnitZ();
  Scalar offset = 0;
  /// One entry per point: 1 for a ground point.
  std::vector<char> inlier_mask;
  int num_inliers = 0;
  bool success = false;
  /// Why the fit failed; empty on success.
  std::string reason;

  bool ok() const noexcept { return success; }
  /// Signed distance of p to the plane (positive above).
  Scalar distance(const Eigen::Matrix<Scalar, 3, 1>& p) const noexcept { return normal.dot(p) + offset; }
};

/// RANSAC ground plane of `cloud` (any range of points); see the file comment. Throws
/// InvalidArgument for an empty cloud, a non-finite point (naming its index) or bad options;
/// reports too few points or no plane through `success` / `reason`.
template <class Scalar = double, class Cloud>
GroundPlane<Scalar> fit_ground_plane(const Cloud& cloud, const GroundOptions& options = {}) {
  using Point = cloud_point_t<Cloud>;
  check_point_type<Point>();
  options.validate();
  std::vector<Eigen::Vector3d> points;
  {
    std::size_t i = 0;
    for (const Point& p : cloud) {
      const Eigen::Vector3d q = point_xyz<double>(p);
      if (!all_finite(q)) throw InvalidArgument("fit_ground_plane: point " + std::to_string(i) + " has a non-finite coordinate");
      points.push_back(q);
      ++i;
    }
  }
  if (points.empty()) throw InvalidArgument("fit_ground_plane: the cloud is empty");
  GroundPlane<Scalar> result;
  const std::size_t n = points.size();
  result.inlier_mask.assign(n, 0);
  if (n < 3) {
    result.reason = "fit_ground_plane needs at least 3 points, got " + std::to_string(n);
    return result;
  }
  if (n > 0xffffffffu) throw InvalidArgument("fit_ground_plane: too many points");

  const double cos_tilt = std::cos(options.max_tilt_deg * 3.14159265358979323846 / 180.0);
  const auto count = [&](const Eigen::Vector3d& normal, double offset) {
    int c = 0;
    for (const Eigen::Vector3d& p : points) c += std::abs(normal.dot(p) + offset) <= options.distance ? 1 : 0;
    return c;
  };

  Random random(options.seed);
  int best = 0;
  Eigen::Vector3d best_normal = Eigen::Vector3d::UnitZ();
  double best_offset = 0;
  const auto m = static_cast<std::uint32_t>(n);
  for (int iteration = 0; iteration < options.iterations; ++iteration) {
    const std::uint32_t a = random.below(m), b = random.below(m), c = random.below(m);
    if (a == b || b == c || a == c) continue;
    Eigen::Vector3d normal = (points[b] - points[a]).cross(points[c] - points[a]);
    const double norm = normal.norm();
    if (!(norm > 1e-12)) continue;
    normal /= norm;
    if (normal.z() < 0) normal = -normal;
    if (options.up_prior && normal.z() < cos_tilt) continue;
    const double offset = -normal.dot(points[a]);
    const int inliers = count(normal, offset);
    if (inliers > best) {
      best = inliers;
      best_normal = normal;
      best_offset = offset;
    }
  }
  if (best < 3) {
    result.reason = "no plane" + std::string(options.up_prior ? " within max_tilt_deg of +z" : "") + " with 3 or more inliers in " +
                    std::to_string(options.iterations) + " samples";
    return result;
  }

  // Least-squares refits: the plane through the inliers' centroid, normal along the
  // smallest principal axis.
  for (int refit = 0; refit < options.refit_iterations; ++refit) {
    Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
    int k = 0;
    for (const Eigen::Vector3d& p : points) {
      if (std::abs(best_normal.dot(p) + best_offset) <= options.distance) {
        centroid += p;
        ++k;
      }
    }
    centroid /= k;
    Eigen::Matrix3d covariance = Eigen::Matrix3d::Zero();
    for (const Eigen::Vector3d& p : points) {
      if (std::abs(best_normal.dot(p) + best_offset) <= options.distance) covariance += (p - centroid) * (p - centroid).transpose();
    }
    Eigen::Vector3d normal = symmetric_eigen(covariance).vectors.col(0);
    if (normal.z() < 0) normal = -normal;
    const double offset = -normal.dot(centroid);
    const int inliers = count(normal, offset);
    if (inliers < 3) break;
    const bool same = (normal - best_normal).norm() < 1e-12 && std::abs(offset - best_offset) < 1e-12;
    best_normal = normal;
    best_offset = offset;
    best = inliers;
    if (same) break;
  }

  for (std::size_t i = 0; i < n; ++i) result.inlier_mask[i] = std::abs(best_normal.dot(points[i]) + best_offset) <= options.distance ? 1 : 0;
  result.normal = best_normal.cast<Scalar>();
  result.offset = static_cast<Scalar>(best_offset);
  result.num_inliers = best;
  result.success = true;
  return result;
}

}  // namespace lcec
