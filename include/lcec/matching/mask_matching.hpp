#pragma once
/// \file
/// Cross-modal mask matching (C3M of MIAS-LCEC; ARCHITECTURE.md "Mask matching"): a cost between
/// every virtual-image (LiDAR) mask and every camera-image mask from their boxes and pixels,
/// mutual minima under a rejection threshold, and per matched pair the 4-DoF box similarity
/// that guides corner matching (Eq. (5), supplement Eq. (11)-(12)).
///
/// Conventions:
///  - The box centre of `BoxI{x, y, w, h}` is (x + (w - 1) / 2, y + (h - 1) / 2) in pixels
///    (pixel (x, y) is the unit square centred at (x, y)); sizes are w and h in pixels.
///  - `MaskCostTerms` holds the *unweighted* terms, each in [0, 1]; `total` is their weighted
///    sum, the value that is matched and compared with `max_cost`.
///  - A mask with area 0 (empty box or no bit set) has no box or pixels to compare: every term
///    and the total are +inf, so it never matches (the "empty masks -> +inf" of the matrix,
///    kept the same in `mask_cost_terms` so that the matrix equals `mask_cost` entrywise).

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "lcec/core/error.hpp"
#include "lcec/matching/mutual_minimum.hpp"
#include "lcec/matching/similarity2d.hpp"
#include "lcec/segmentation/contour.hpp"
#include "lcec/segmentation/mask.hpp"

namespace lcec {

/// Weights and bounds of the mask cost
///   total = w_centre  * (1 - exp(-|o_v - o_c|^2 / (2 sigma^2))), sigma = centre_sigma * mean box diagonal
///         + w_size    * (1 - min(A_v, A_c) / max(A_v, A_c)),      A = box area w * h
///         + w_aspect  * (1 - min(r_v, r_c) / max(r_v, r_c)),      r = w / h
///         + w_overlap * (1 - IoU of the masks' pixels).
/// The Gaussian is relative to the boxes' size so that the same offset counts more for small
/// masks; each term is in [0, 1] so the weights alone set their balance.
struct MaskMatchOptions {
  double centre_sigma = 0.5;  ///< sigma of the centre term, in units of the mean box diagonal
  double w_centre = 1;        ///< weight of the centre-distance term
  double w_size = 1;          ///< weight of the box-area term
  double w_aspect = 1;        ///< weight of the aspect-ratio term
  double w_overlap = 1;       ///< weight of the pixel-IoU term
  double max_cost = 2.0;      ///< pairs with total > max_cost are rejected (inclusive bound; +inf = off)
  /// Whether DPCM moves virtual corners by the pair's similarity (ARCHITECTURE.md "Measured choices": off with
  /// classical masks, whose boxes are too unstable to trust the scale). Not used here.
  bool move_virtual_corners = false;
  SimilarityOptions similarity{};  ///< scale bounds of the per-pair box similarity

  /// Throws InvalidArgument naming the first bad field.
  void validate() const {
    if (!(centre_sigma > 0) || !std::isfinite(centre_sigma)) {
      throw InvalidArgument("MaskMatchOptions::centre_sigma must be finite and > 0");
    }
    const auto check_weight = [](double w, const char* name) {
      if (!(w >= 0) || !std::isfinite(w)) throw InvalidArgument(std::string("MaskMatchOptions::") + name + " must be finite and >= 0");
    };
    check_weight(w_centre, "w_centre");
    check_weight(w_size, "w_size");
    check_weight(w_aspect, "w_aspect");
    check_weight(w_overlap, "w_overlap");
    if (!(max_cost >= 0)) throw InvalidArgument("MaskMatchOptions::max_cost must be >= 0 (not NaN; +inf disables it)");
    try {
      similarity.validate();
    } catch (const InvalidArgument& e) {
      std::string why = e.what();
      const std::string prefix = "lcec: ";
      if (why.compare(0, prefix.size(), prefix) == 0) why.erase(0, prefix.size());
      throw InvalidArgument("MaskMatchOptions::similarity: " + why);
    }
  }
};

/// The four unweighted terms (each in [0, 1]) and their weighted sum.
struct MaskCostTerms {
  double centre = 0, size = 0, aspect = 0, overlap = 0, total = 0;
};

/// One matched pair: indices into the virtual and camera mask lists, its cost, and the
/// virtual -> camera similarity from the two boxes.
struct MaskPair {
  int virtual_mask = -1;
  int camera_mask = -1;
  double cost = 0;
  Similarity2d similarity;      ///< from similarity_from_boxes on the two boxes
  std::string similarity_note;  ///< why it fell back to translation only; empty otherwise
};

namespace detail {

/// What the cost needs of one mask, computed once per mask for the matrix.
struct MaskGeometry {
  const Mask* mask = nullptr;
  bool empty = true;
  Eigen::Vector2d centre = Eigen::Vector2d::Zero();
  double width = 0, height = 0, area = 0, aspect = 0, diagonal = 0;
};

inline Eigen::Vector2d box_centre(const BoxI& box) {
  return {box.x + (box.width - 1) / 2.0, box.y + (box.height - 1) / 2.0};
}

inline MaskGeometry mask_geometry(const Mask& mask) {
  MaskGeometry g;
  g.mask = &mask;
  g.empty = mask.box.empty() || mask.area <= 0;
  if (g.empty) return g;
  g.centre = box_centre(mask.box);
  g.width = mask.box.width;
  g.height = mask.box.height;
  g.area = g.width * g.height;
  g.aspect = g.width / g.height;
  g.diagonal = std::sqrt(g.width * g.width + g.height * g.height);
  return g;
}

/// Pixel IoU; counts bits only over the two boxes' intersection (0 when they do not meet).
inline double mask_iou(const Mask& a, const Mask& b) {
  const int x0 = std::max(a.box.x, b.box.x), y0 = std::max(a.box.y, b.box.y);
  const int x1 = std::min(a.box.x + a.box.width, b.box.x + b.box.width);
  const int y1 = std::min(a.box.y + a.box.height, b.box.y + b.box.height);
  std::int64_t inter = 0;
  if (x0 < x1 && y0 < y1) {
    const auto aw = static_cast<std::size_t>(a.box.width), bw = static_cast<std::size_t>(b.box.width);
    const std::size_t n = static_cast<std::size_t>(x1 - x0);
    for (int y = y0; y < y1; ++y) {
      const std::uint8_t* pa = a.bits.data() + static_cast<std::size_t>(y - a.box.y) * aw + static_cast<std::size_t>(x0 - a.box.x);
      const std::uint8_t* pb = b.bits.data() + static_cast<std::size_t>(y - b.box.y) * bw + static_cast<std::size_t>(x0 - b.box.x);
      for (std::size_t k = 0; k < n; ++k) inter += (pa[k] != 0) & (pb[k] != 0);
    }
  }
  const double uni = static_cast<double>(a.area) + static_cast<double>(b.area) - static_cast<double>(inter);
  return uni > 0 ? static_cast<double>(inter) / uni : 0.0;
}

inline double min_max_ratio(double a, double b) { return std::min(a, b) / std::max(a, b); }

/// The cost of two validated masks; the single formula behind mask_cost_terms and the matrix.
inline MaskCostTerms mask_cost_terms_unchecked(const MaskGeometry& v, const MaskGeometry& c, const MaskMatchOptions& options) {
  if (v.empty || c.empty) {
    const double inf = std::numeric_limits<double>::infinity();
    return MaskCostTerms{inf, inf, inf, inf, inf};
  }
  MaskCostTerms t;
  const double sigma = options.centre_sigma * 0.5 * (v.diagonal + c.diagonal);
  t.centre = 1.0 - std::exp(-(v.centre - c.centre).squaredNorm() / (2.0 * sigma * sigma));
  t.size = 1.0 - min_max_ratio(v.area, c.area);
  t.aspect = 1.0 - min_max_ratio(v.aspect, c.aspect);
  t.overlap = 1.0 - mask_iou(*v.mask, *c.mask);
  t.total = options.w_centre * t.centre + options.w_size * t.size + options.w_aspect * t.aspect + options.w_overlap * t.overlap;
  return t;
}

inline std::vector<MaskGeometry> validated_geometry(const std::vector<Mask>& masks, const std::string& what) {
  std::vector<MaskGeometry> out;
  out.reserve(masks.size());
  for (std::size_t i = 0; i < masks.size(); ++i) {
    masks[i].validate(what + "[" + std::to_string(i) + "]");
    out.push_back(mask_geometry(masks[i]));
  }
  return out;
}

inline Eigen::MatrixXd mask_cost_matrix_of(const std::vector<MaskGeometry>& v, const std::vector<MaskGeometry>& c,
                                           const MaskMatchOptions& options) {
  const auto rows = static_cast<Eigen::Index>(v.size()), cols = static_cast<Eigen::Index>(c.size());
  Eigen::MatrixXd cost(rows, cols);
  for (Eigen::Index j = 0; j < cols; ++j) {
    for (Eigen::Index i = 0; i < rows; ++i) {
      cost(i, j) = mask_cost_terms_unchecked(v[static_cast<std::size_t>(i)], c[static_cast<std::size_t>(j)], options).total;
    }
  }
  return cost;
}

}  // namespace detail

/// The cost terms of one virtual/camera pair (see MaskMatchOptions). All +inf when either
/// mask is empty. Throws InvalidArgument on an inconsistent mask or bad options.
inline MaskCostTerms mask_cost_terms(const Mask& virtual_mask, const Mask& camera_mask, const MaskMatchOptions& options = {}) {
  options.validate();
  virtual_mask.validate("mask_cost_terms: virtual_mask");
  camera_mask.validate("mask_cost_terms: camera_mask");
  return detail::mask_cost_terms_unchecked(detail::mask_geometry(virtual_mask), detail::mask_geometry(camera_mask), options);
}

/// `mask_cost_terms(...).total`.
inline double mask_cost(const Mask& virtual_mask, const Mask& camera_mask, const MaskMatchOptions& options = {}) {
  return mask_cost_terms(virtual_mask, camera_mask, options).total;
}

/// Cost matrix, rows = virtual masks, columns = camera masks, entry (i, j) =
/// mask_cost(virtual_masks[i], camera_masks[j]) (+inf for empty masks). Masks are validated
/// once each; pixels are read only where two boxes intersect, so sparse scenes stay cheap.
/// Throws InvalidArgument naming "virtual_masks[i]" / "camera_masks[j]" or the option field.
inline Eigen::MatrixXd mask_cost_matrix(const std::vector<Mask>& virtual_masks, const std::vector<Mask>& camera_masks,
                                        const MaskMatchOptions& options = {}) {
  options.validate();
  const auto v = detail::validated_geometry(virtual_masks, "mask_cost_matrix: virtual_masks");
  const auto c = detail::validated_geometry(camera_masks, "mask_cost_matrix: camera_masks");
  return detail::mask_cost_matrix_of(v, c, options);
}

/// Mutual minima of the cost matrix with cost <= options.max_cost (tie rule of
/// mutual_minimum.hpp: the lower index wins), sorted by virtual_mask, each with the box
/// similarity virtual -> camera (translation only, with the reason in similarity_note, when
/// the box scale is outside options.similarity's bounds).
inline std::vector<MaskPair> match_masks(const std::vector<Mask>& virtual_masks, const std::vector<Mask>& camera_masks,
                                         const MaskMatchOptions& options = {}) {
  options.validate();
  const auto v = detail::validated_geometry(virtual_masks, "match_masks: virtual_masks");
  const auto c = detail::validated_geometry(camera_masks, "match_masks: camera_masks");
  const Eigen::MatrixXd cost = detail::mask_cost_matrix_of(v, c, options);
  std::vector<MaskPair> pairs;
  for (const MatchPair& m : mutual_minima(cost, options.max_cost)) {
    const auto& gv = v[static_cast<std::size_t>(m.row)];
    const auto& gc = c[static_cast<std::size_t>(m.col)];
    MaskPair pair;
    pair.virtual_mask = m.row;
    pair.camera_mask = m.col;
    pair.cost = m.cost;
    pair.similarity =
        similarity_from_boxes<double>(gv.centre, gv.width, gv.height, gc.centre, gc.width, gc.height, options.similarity, &pair.similarity_note);
    pairs.push_back(std::move(pair));
  }
  return pairs;
}

/// L(A) of Eq. (6), the length scale of DPCM's distance term: the mean over pairs of
/// (perimeter(outer_contour(virtual)) + perimeter(outer_contour(camera))) / 2, in pixels; 0
/// when there are no pairs. Throws InvalidArgument when a pair's index is out of range or a
/// referenced mask is inconsistent.
inline double mean_matched_perimeter(const std::vector<MaskPair>& pairs, const std::vector<Mask>& virtual_masks,
                                     const std::vector<Mask>& camera_masks) {
  if (pairs.empty()) return 0.0;
  const auto mask_at = [](const std::vector<Mask>& masks, int index, std::size_t k, const char* field, const char* list) -> const Mask& {
    if (index < 0 || static_cast<std::size_t>(index) >= masks.size()) {
      throw InvalidArgument("mean_matched_perimeter: pairs[" + std::to_string(k) + "]." + field + " = " + std::to_string(index) +
                            " is outside [0, " + list + ".size() = " + std::to_string(masks.size()) + ")");
    }
    const Mask& mask = masks[static_cast<std::size_t>(index)];
    mask.validate(std::string("mean_matched_perimeter: ") + list + "[" + std::to_string(index) + "]");
    return mask;
  };
  double sum = 0;
  for (std::size_t k = 0; k < pairs.size(); ++k) {
    const Mask& mv = mask_at(virtual_masks, pairs[k].virtual_mask, k, "virtual_mask", "virtual_masks");
    const Mask& mc = mask_at(camera_masks, pairs[k].camera_mask, k, "camera_mask", "camera_masks");
    sum += 0.5 * (perimeter(outer_contour(mv)) + perimeter(outer_contour(mc)));
  }
  return sum / static_cast<double>(pairs.size());
}

}  // namespace lcec
