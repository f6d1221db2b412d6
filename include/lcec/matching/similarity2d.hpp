#pragma once
/// \file
/// The 4-DoF 2D similarity `p -> s R p + t` that maps a matched virtual-image (LiDAR) mask
/// onto its camera-image mask (paper Eq. (LscLaw_final) and Eq. (correction); ARCHITECTURE.md
/// "Mask matching"), and its least-squares estimate from point pairs or from two boxes.
///
/// Units are pixels, points are image coordinates (x right, y down); `angle` is in radians
/// and turns +x towards +y (counter-clockwise in a y-up drawing, clockwise on screen).
///
/// When the rotation-scale part `s R` cannot be trusted the estimate falls back, as the
/// paper's supplement says, to `s R = I` and a translation only; `translation_only` then
/// says so and the optional `reason` says why.

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <string>
#include <type_traits>
#include <vector>

#include "lcec/core/error.hpp"
#include "lcec/core/finite.hpp"

namespace lcec {

namespace detail {
/// `T` in a non-deduced context, so `nullptr` can be passed for `const std::vector<Scalar>*`
/// (std::type_identity_t in C++20).
template <class T>
struct similarity_identity {
  using type = T;
};
}  // namespace detail

/// A 2D similarity `p -> scale * R(angle) * p + translation`, Eq. (correction).
template <class Scalar>
struct Similarity2 {
  using Vector2 = Eigen::Matrix<Scalar, 2, 1>;
  using Matrix2 = Eigen::Matrix<Scalar, 2, 2>;

  Scalar scale = 1;                          ///< s > 0, unitless
  Scalar angle = 0;                          ///< rotation of R, radians
  Vector2 translation = Vector2::Zero();     ///< t, pixels
  bool translation_only = false;             ///< true when s R = I was imposed (fallback)

  /// `s R` as a 2x2 matrix.
  Matrix2 sR() const {
    const Scalar c = std::cos(angle), s = std::sin(angle);
    Matrix2 m;
    m << c, -s, s, c;
    return scale * m;
  }

  /// `s R p + t` for a point p in pixels, Eq. (correction).
  Vector2 apply(const Vector2& p) const { return sR() * p + translation; }
};

using Similarity2d = Similarity2<double>;
using Similarity2f = Similarity2<float>;

/// Bounds that decide when the rotation-scale estimate is trusted.
struct SimilarityOptions {
  double min_scale = 0.5;      ///< smallest accepted s
  double max_scale = 2.0;      ///< largest accepted s
  double max_angle_deg = 30;   ///< largest accepted |angle|, degrees, in [0, 180]
  int min_points = 2;          ///< fewest points (of positive weight) for s R; >= 2
  /// Largest accepted (weighted) RMS residual of the similarity fit, pixels. Infinite by
  /// default, i.e. off: a poor similarity fit is usually still better than translation only,
  /// so the caller decides how strict to be.
  double max_rms_px = std::numeric_limits<double>::infinity();
  /// s R needs spread: when every source point lies within this distance (pixels) of the
  /// source centroid, the rotation is unobservable and the estimate falls back.
  double min_spread_px = 1.0;

  /// Throws InvalidArgument naming the first bad field.
  void validate() const {
    if (!(min_scale > 0) || !std::isfinite(min_scale)) throw InvalidArgument("SimilarityOptions::min_scale must be finite and > 0");
    if (!(max_scale >= min_scale) || !std::isfinite(max_scale)) {
      throw InvalidArgument("SimilarityOptions::max_scale must be finite and >= min_scale");
    }
    if (!(max_angle_deg >= 0 && max_angle_deg <= 180)) throw InvalidArgument("SimilarityOptions::max_angle_deg must be in [0, 180]");
    if (min_points < 2) throw InvalidArgument("SimilarityOptions::min_points must be >= 2");
    if (!(max_rms_px > 0)) throw InvalidArgument("SimilarityOptions::max_rms_px must be > 0 (infinity disables it)");
    if (!(min_spread_px >= 0) || !std::isfinite(min_spread_px)) {
      throw InvalidArgument("SimilarityOptions::min_spread_px must be finite and >= 0");
    }
  }
};

/// Least-squares 4-DoF similarity mapping src[i] -> dst[i], optionally weighted: minimises
/// `sum_i w_i |dst_i - (s R src_i + t)|^2` (Umeyama in 2D, in closed form with complex
/// numbers; accumulated in double whatever `Scalar` is).
///
/// When the rotation-scale estimate is unstable — fewer than `min_points` points of positive
/// weight, all source points within `min_spread_px` of their centroid, scale or angle outside
/// the bounds, RMS residual above `max_rms_px`, or a non-finite estimate — it falls back to
/// `s R = I`, `t = mean(dst - src)` (weighted mean when weights are given; the supplement's
/// translation-only form), sets `translation_only` and writes the cause to `*reason`
/// (cleared otherwise).
///
/// Throws InvalidArgument when src is empty, when dst or weights differ in size from src, on
/// a non-finite coordinate, on a negative or non-finite weight, when the weights sum to zero,
/// or on bad options.
template <class Scalar>
Similarity2<Scalar> estimate_similarity(const std::vector<Eigen::Matrix<Scalar, 2, 1>>& src,
                                        const std::vector<Eigen::Matrix<Scalar, 2, 1>>& dst,
                                        const SimilarityOptions& options = {},
                                        const std::vector<typename detail::similarity_identity<Scalar>::type>* weights = nullptr,
                                        std::string* reason = nullptr) {
  static_assert(std::is_floating_point_v<Scalar>, "lcec: estimate_similarity needs a floating-point Scalar (float or double)");
  options.validate();
  const std::size_t n = src.size();
  if (n == 0) throw InvalidArgument("estimate_similarity: src is empty");
  if (dst.size() != n) {
    throw InvalidArgument("estimate_similarity: dst has " + std::to_string(dst.size()) + " points but src has " + std::to_string(n));
  }
  if (weights != nullptr && weights->size() != n) {
    throw InvalidArgument("estimate_similarity: weights has " + std::to_string(weights->size()) + " entries but src has " +
                          std::to_string(n) + " points");
  }

  using V2 = Eigen::Vector2d;
  const auto weight = [&](std::size_t i) { return weights == nullptr ? 1.0 : static_cast<double>((*weights)[i]); };

  // Weighted centroids and the number of points that count.
  double total = 0;
  int used = 0;
  V2 mean_src = V2::Zero(), mean_dst = V2::Zero();
  for (std::size_t i = 0; i < n; ++i) {
    const V2 a = src[i].template cast<double>(), b = dst[i].template cast<double>();
    if (!all_finite(a)) throw InvalidArgument("estimate_similarity: src[" + std::to_string(i) + "] is not finite");
    if (!all_finite(b)) throw InvalidArgument("estimate_similarity: dst[" + std::to_string(i) + "] is not finite");
    const double w = weight(i);
    if (!(w >= 0) || !std::isfinite(w)) {
      throw InvalidArgument("estimate_similarity: weights[" + std::to_string(i) + "] must be finite and >= 0");
    }
    total += w;
    used += w > 0;
    mean_src += w * a;
    mean_dst += w * b;
  }
  if (!(total > 0)) throw InvalidArgument("estimate_similarity: weights sum to zero");
  mean_src /= total;
  mean_dst /= total;

  Similarity2<Scalar> fallback;
  fallback.translation_only = true;
  fallback.translation = (mean_dst - mean_src).template cast<Scalar>();  // mean(dst - src)
  const auto fall_back = [&](const std::string& why) {
    if (reason != nullptr) *reason = why;
    return fallback;
  };

  if (used < options.min_points) {
    return fall_back("translation only: " + std::to_string(used) + " point(s) of positive weight, s R needs " +
                     std::to_string(options.min_points));
  }

  // With a_i = src_i - mean_src and b_i = dst_i - mean_dst as complex numbers, the
  // minimiser of sum w |b - z a|^2 is z = sum w conj(a) b / sum w |a|^2, and z = s e^{i angle}.
  // (This is Umeyama's solution: in 2D his trace(D S) / sigma_src^2 equals |z|.)
  double spread = 0, max_radius2 = 0, re = 0, im = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const double w = weight(i);
    if (w == 0) continue;
    const V2 a = src[i].template cast<double>() - mean_src, b = dst[i].template cast<double>() - mean_dst;
    spread += w * a.squaredNorm();
    max_radius2 = std::max(max_radius2, a.squaredNorm());
    re += w * (a.x() * b.x() + a.y() * b.y());
    im += w * (a.x() * b.y() - a.y() * b.x());
  }
  if (!(max_radius2 > options.min_spread_px * options.min_spread_px) || !(spread > 0)) {
    std::ostringstream why;
    why << "translation only: all source points lie within " << std::sqrt(max_radius2) << " px of their centroid (min_spread_px "
        << options.min_spread_px << ")";
    return fall_back(why.str());
  }
  const double zr = re / spread, zi = im / spread;
  const double scale = std::hypot(zr, zi);
  const double angle = std::atan2(zi, zr);
  if (!std::isfinite(scale) || !std::isfinite(angle) || !(scale > 0)) return fall_back("translation only: non-finite rotation-scale estimate");
  constexpr double kDegPerRad = 57.29577951308232;
  if (scale < options.min_scale || scale > options.max_scale) {
    std::ostringstream why;
    why << "translation only: scale " << scale << " outside [" << options.min_scale << ", " << options.max_scale << "]";
    return fall_back(why.str());
  }
  if (std::abs(angle) * kDegPerRad > options.max_angle_deg) {
    std::ostringstream why;
    why << "translation only: |angle| " << std::abs(angle) * kDegPerRad << " deg above max_angle_deg " << options.max_angle_deg;
    return fall_back(why.str());
  }

  Eigen::Matrix2d sR;
  sR << zr, -zi, zi, zr;
  const V2 t = mean_dst - sR * mean_src;  // Eq. (LscLaw_final): dst = s R src + t
  if (!all_finite(t)) return fall_back("translation only: non-finite translation estimate");

  if (std::isfinite(options.max_rms_px)) {
    double sum = 0;
    for (std::size_t i = 0; i < n; ++i) {
      sum += weight(i) * (dst[i].template cast<double>() - (sR * src[i].template cast<double>() + t)).squaredNorm();
    }
    const double rms = std::sqrt(sum / total);
    if (!(rms <= options.max_rms_px)) {
      std::ostringstream why;
      why << "translation only: similarity RMS residual " << rms << " px above max_rms_px " << options.max_rms_px;
      return fall_back(why.str());
    }
  }

  Similarity2<Scalar> result;
  result.scale = static_cast<Scalar>(scale);
  result.angle = static_cast<Scalar>(angle);
  result.translation = t.template cast<Scalar>();
  if (reason != nullptr) reason->clear();
  return result;
}

/// The cheap estimate from two matched masks' bounding boxes only (centre and size, pixels):
/// scale = sqrt((dst_w / src_w) * (dst_h / src_h)) (geometric mean of the width and height
/// ratios), angle 0, and t mapping the source centre onto the target centre. A scale
/// outside the option bounds falls back to translation only, `t = dst_centre - src_centre`,
/// with `translation_only` set and the cause in `*reason` (cleared otherwise).
///
/// Throws InvalidArgument on a non-finite centre, a size that is not finite and > 0, or bad
/// options.
template <class Scalar>
Similarity2<Scalar> similarity_from_boxes(Eigen::Matrix<Scalar, 2, 1> src_centre, Scalar src_w, Scalar src_h,
                                          Eigen::Matrix<Scalar, 2, 1> dst_centre, Scalar dst_w, Scalar dst_h,
                                          const SimilarityOptions& options = {}, std::string* reason = nullptr) {
  static_assert(std::is_floating_point_v<Scalar>, "lcec: similarity_from_boxes needs a floating-point Scalar (float or double)");
  options.validate();
  if (!all_finite(src_centre)) throw InvalidArgument("similarity_from_boxes: src_centre is not finite");
  if (!all_finite(dst_centre)) throw InvalidArgument("similarity_from_boxes: dst_centre is not finite");
  const auto check_size = [](Scalar v, const char* name) {
    if (!(v > 0) || !std::isfinite(v)) throw InvalidArgument(std::string("similarity_from_boxes: ") + name + " must be finite and > 0");
  };
  check_size(src_w, "src_w");
  check_size(src_h, "src_h");
  check_size(dst_w, "dst_w");
  check_size(dst_h, "dst_h");

  const double scale = std::sqrt((static_cast<double>(dst_w) / static_cast<double>(src_w)) *
                                 (static_cast<double>(dst_h) / static_cast<double>(src_h)));
  Similarity2<Scalar> result;
  if (!(scale >= options.min_scale && scale <= options.max_scale)) {
    result.translation_only = true;
    result.translation = dst_centre - src_centre;
    if (reason != nullptr) {
      std::ostringstream why;
      why << "translation only: box scale " << scale << " outside [" << options.min_scale << ", " << options.max_scale << "]";
      *reason = why.str();
    }
    return result;
  }
  result.scale = static_cast<Scalar>(scale);
  result.translation = (dst_centre.template cast<double>() - scale * src_centre.template cast<double>()).template cast<Scalar>();
  if (reason != nullptr) reason->clear();
  return result;
}

}  // namespace lcec
