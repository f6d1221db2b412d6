#pragma once
/// \file
/// Corner matching of DPCM (ARCHITECTURE.md "Corner matching"; paper Eq. 6, supplement
/// Eq. 13-14): the cost of pairing a (moved) virtual corner c_hat^V_i with a camera corner
/// c^C_j, the candidate pairs within a search radius found with one nanoflann k-d tree over
/// the camera corners, their mutual minima, and the trace of a virtual corner back to the
/// LiDAR point behind it through the virtual camera's index map.
///
/// Conventions and choices (where the spec leaves room):
///   - Virtual corners are passed already moved by their mask pair's similarity (Eq. 5), so
///     `virtual_corners[i].corner.point` is c_hat^V_i and its neighbours are e_hat^V_ik.
///   - The neighbour sum runs over all 2K neighbour vertices (the paper prints k = 1..K but
///     its H pairs e_k with e_{K-k+1} over the K' = 2K neighbours, see corners.hpp).
///     Neighbours are 0-based, mirror(i) = n-1-i for a list of n = 2K vertices.
///   - Every non-empty neighbour list of both corner sets must have the same length, and
///     every non-empty patch the same size: checked once per call up front (not only for the
///     pairs inside the radius), so the k-d tree path and the brute force throw alike.
///   - C3M restriction (neighbouring_masks == false with camera_mask_of): a virtual corner
///     whose mask is < 0, or whose mask maps to -1, has no candidates; a mask index
///     >= camera_mask_of->size() throws.
///   - Candidate test, written once (`detail::point_distance(c_hat, c) <= radius`, double
///     from the float coordinates); the tree gathers with a slightly larger squared radius
///     and this test filters, so the tree and the brute force give identical sets.
///
/// Coordinates: image pixels, x right, y down, pixel (x, y) centred at (x, y).

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <string>
#include <utility>
#include <vector>

#include "lcec/core/error.hpp"
#include "lcec/core/image.hpp"
#include "lcec/detail/nanoflann_compat.hpp"
#include "lcec/matching/mutual_minimum.hpp"
#include "lcec/segmentation/corners.hpp"
#include "lcec/segmentation/mask.hpp"
#include "lcec/segmentation/patch.hpp"

namespace lcec {

/// DPCM's two pathways (ARCHITECTURE.md "Corner matching"): LiDAR intensity vs RGB ("textural") and LiDAR
/// depth vs camera depth ("spatial").
enum class Pathway { textural, spatial };

/// "textural" / "spatial" ("unknown" for a value outside the enum).
inline const char* to_string(Pathway pathway) {
  switch (pathway) {
    case Pathway::textural:
      return "textural";
    case Pathway::spatial:
      return "spatial";
  }
  return "unknown";
}

/// Options of the corner cost (Eq. 6) and of the candidate search.
struct CornerMatchOptions {
  double beta_s = 1.0;            ///< weight of structural consistency, Eq. (6)
  double beta_t = 0.5;            ///< weight of textural consistency, Eq. (6)
  double w = 1.0;                 ///< S's scale, supplement Eq. (14)
  int patch_size = 11;            ///< b, odd >= 3
  double search_radius_px = 12.0; ///< candidates: camera corners within this radius of c_hat^V_i
  double max_cost = std::numeric_limits<double>::infinity();  ///< inclusive bound on the kept mutual minima
  bool neighbouring_masks = true; ///< DPCM: every camera corner within the radius; false = C3M: only corners of the matched camera mask
  double missing_neighbour_cost = 0.5;  ///< H per neighbour pair, times w, when either side has no neighbour vertices (e.g. Shi–Tomasi candidates)
  double missing_patch_cost = 1.0;      ///< textural term when either patch is missing/flat (out of image)
  double trace_radius_px = 2.0;         ///< index-map search radius when tracing a virtual corner to its LiDAR point

  /// Throws InvalidArgument naming the bad field.
  void validate() const {
    const auto non_negative = [](double v, const char* name) {
      if (!(v >= 0.0) || !std::isfinite(v)) {
        throw InvalidArgument(std::string("CornerMatchOptions::") + name + " must be finite and >= 0, got " + std::to_string(v));
      }
    };
    non_negative(beta_s, "beta_s");
    non_negative(beta_t, "beta_t");
    non_negative(w, "w");
    non_negative(missing_neighbour_cost, "missing_neighbour_cost");
    non_negative(missing_patch_cost, "missing_patch_cost");
    non_negative(trace_radius_px, "trace_radius_px");
    if (patch_size < 3 || patch_size % 2 == 0) {
      throw InvalidArgument("CornerMatchOptions::patch_size must be odd and >= 3, got " + std::to_string(patch_size));
    }
    if (!(search_radius_px > 0.0) || !std::isfinite(search_radius_px)) {
      throw InvalidArgument("CornerMatchOptions::search_radius_px must be finite and > 0, got " + std::to_string(search_radius_px));
    }
    if (std::isnan(max_cost)) throw InvalidArgument("CornerMatchOptions::max_cost is NaN");
  }
};

/// A corner plus its normalised patch (computed once per corner; empty = none).
struct CornerFeature {
  Corner corner;
  std::vector<float> patch;  ///< patch_size^2 values (normalised_patch), or empty when out of image / flat
};

/// One CornerFeature per corner: the normalised patch_size x patch_size patch of channel 0 of
/// `image` around corner.point (`normalised_patch`); left empty when the patch leaves the
/// image or is flat (both cost `missing_patch_cost`). Throws InvalidArgument when
/// patch_size is not odd >= 3 or a corner point is not finite ("corners[i]").
inline std::vector<CornerFeature> corner_features(const std::vector<Corner>& corners, const Image<float>& image, int patch_size) {
  if (patch_size < 3 || patch_size % 2 == 0) {
    throw InvalidArgument("corner_features: patch_size must be odd and >= 3, got " + std::to_string(patch_size));
  }
  std::vector<CornerFeature> features;
  features.reserve(corners.size());
  for (std::size_t i = 0; i < corners.size(); ++i) {
    const Corner& c = corners[i];
    if (!std::isfinite(c.point.x()) || !std::isfinite(c.point.y())) {
      throw InvalidArgument("corner_features: corners[" + std::to_string(i) + "].point is not finite");
    }
    CornerFeature f;
    f.corner = c;
    if (!normalised_patch(image, c.point, patch_size, f.patch)) f.patch.clear();  // flat -> none
    features.push_back(std::move(f));
  }
  return features;
}

/// The terms of Eq. (6) for one pair.
struct CornerCostTerms {
  double distance;    ///< 1 - exp(-|c_hat - c|^2 / L)
  double neighbours;  ///< sum_k H_k (supplement Eq. 13-14), or the missing-neighbour cost
  double structural;  ///< distance + neighbours
  double textural;    ///< patch_mad, or missing_patch_cost
  double total;       ///< beta_s * structural + beta_t * textural
};

namespace detail {

inline double vec_norm(double x, double y) { return std::sqrt(x * x + y * y); }

/// S(a, b) of supplement Eq. (14): w |(a - c_hat) - (b - c)| / max(|a - c_hat|, |b - c|),
/// 0 when both offsets are zero (then the numerator is zero too).
inline double struct_similarity(const Eigen::Vector2f& a, const Eigen::Vector2f& c_hat, const Eigen::Vector2f& b,
                                const Eigen::Vector2f& c, double w) {
  const double ax = static_cast<double>(a.x()) - static_cast<double>(c_hat.x());
  const double ay = static_cast<double>(a.y()) - static_cast<double>(c_hat.y());
  const double bx = static_cast<double>(b.x()) - static_cast<double>(c.x());
  const double by = static_cast<double>(b.y()) - static_cast<double>(c.y());
  const double denominator = std::max(vec_norm(ax, ay), vec_norm(bx, by));
  if (denominator == 0.0) return 0.0;
  return w * vec_norm(ax - bx, ay - by) / denominator;
}

/// Eq. (6) for one pair without input checks (the callers validated everything). With
/// `total_only`, terms of weight 0 are not computed (left 0): the total is the same, and the
/// candidate search saves the patch and neighbour loops that the classical defaults switch off.
inline CornerCostTerms corner_cost_terms_unchecked(const CornerFeature& v, const CornerFeature& c, double length_scale,
                                                   const CornerMatchOptions& options, bool total_only = false) {
  CornerCostTerms t{};
  const Eigen::Vector2f& c_hat = v.corner.point;
  const Eigen::Vector2f& cc = c.corner.point;
  const double dx = static_cast<double>(c_hat.x()) - static_cast<double>(cc.x());
  const double dy = static_cast<double>(c_hat.y()) - static_cast<double>(cc.y());
  // Eq. (6): the paper prints 1 - exp(+|c_hat - c|^2 / L), which is negative and unbounded
  // below (it would reward distant pairs); the intended Gaussian form has the minus sign,
  // giving a term in [0, 1) that grows with the distance.
  t.distance = 1.0 - std::exp(-(dx * dx + dy * dy) / length_scale);

  const auto& ev = v.corner.neighbours;
  const auto& ec = c.corner.neighbours;
  if (total_only && options.w == 0.0) {
    t.neighbours = 0.0;  // every S and the missing-neighbour cost carry the factor w
  } else if (!ev.empty() && !ec.empty()) {
    // Supplement Eq. (13): H_k = min(S(e_hat_k, e_k), S(e_hat_k, e_mirror(k))), summed over all n = 2K.
    const std::size_t n = ev.size();
    double sum = 0.0;
    for (std::size_t k = 0; k < n; ++k) {
      const double same_side = struct_similarity(ev[k], c_hat, ec[k], cc, options.w);
      const double mirrored = struct_similarity(ev[k], c_hat, ec[n - 1 - k], cc, options.w);
      sum += std::min(same_side, mirrored);
    }
    t.neighbours = sum;
  } else {
    // One side has no neighbour vertices (e.g. Shi–Tomasi corners): a fixed cost per
    // neighbour of the side that has them (0 when neither has any).
    const std::size_t n = std::max(ev.size(), ec.size());
    t.neighbours = static_cast<double>(n) * options.missing_neighbour_cost * options.w;
  }
  t.structural = t.distance + t.neighbours;

  // Eq. (6), textural consistency: mean absolute difference of the normalised b x b patches.
  if (!(total_only && options.beta_t == 0.0)) {
    t.textural = (v.patch.empty() || c.patch.empty()) ? options.missing_patch_cost : static_cast<double>(patch_mad(v.patch, c.patch));
  }
  t.total = options.beta_s * t.structural + options.beta_t * t.textural;
  return t;
}

inline void check_length_scale(double length_scale, const char* where) {
  if (!(length_scale > 0.0) || !std::isfinite(length_scale)) {
    throw InvalidArgument(std::string(where) + ": length_scale (L(A)) must be finite and > 0, got " + std::to_string(length_scale));
  }
}

/// Shared shape of the neighbour lists and patches of a set of features: the first non-empty
/// size seen (0 = none yet).
struct FeatureShape {
  std::size_t neighbours = 0, patch = 0;
  const char* neighbours_from = nullptr;
  const char* patch_from = nullptr;
  std::size_t neighbours_index = 0, patch_index = 0;
};

constexpr std::size_t kNoIndex = static_cast<std::size_t>(-1);

/// Finite coordinates, and a non-empty neighbour list / patch of the same size as the first
/// one seen (across both sets). `name`/`i` name the offending input.
inline void check_feature(const CornerFeature& f, const char* name, std::size_t i, const char* where, FeatureShape& shape) {
  // i == kNoIndex: a single feature, named without an index.
  const auto indexed = [](const char* from, std::size_t index) {
    return index == kNoIndex ? std::string(from) : std::string(from) + "[" + std::to_string(index) + "]";
  };
  const auto label = [&] { return std::string(where) + ": " + indexed(name, i); };
  const auto& first = indexed;
  if (!std::isfinite(f.corner.point.x()) || !std::isfinite(f.corner.point.y())) {
    throw InvalidArgument(label() + ".corner.point is not finite");
  }
  const auto& e = f.corner.neighbours;
  for (std::size_t k = 0; k < e.size(); ++k) {
    if (!std::isfinite(e[k].x()) || !std::isfinite(e[k].y())) {
      throw InvalidArgument(label() + ".corner.neighbours[" + std::to_string(k) + "] is not finite");
    }
  }
  if (!e.empty()) {
    if (shape.neighbours == 0) {
      shape.neighbours = e.size();
      shape.neighbours_from = name;
      shape.neighbours_index = i;
    } else if (e.size() != shape.neighbours) {
      throw InvalidArgument(label() + " has " + std::to_string(e.size()) + " neighbour vertices but " +
                            first(shape.neighbours_from, shape.neighbours_index) + " has " + std::to_string(shape.neighbours) +
                            " (neighbour counts must match)");
    }
  }
  if (!f.patch.empty()) {
    if (shape.patch == 0) {
      shape.patch = f.patch.size();
      shape.patch_from = name;
      shape.patch_index = i;
    } else if (f.patch.size() != shape.patch) {
      throw InvalidArgument(label() + " has a patch of " + std::to_string(f.patch.size()) + " values but " +
                            first(shape.patch_from, shape.patch_index) + " has " + std::to_string(shape.patch) +
                            " (patch sizes must match)");
    }
  }
}

inline void check_features(const std::vector<CornerFeature>& features, const char* name, const char* where, FeatureShape& shape) {
  for (std::size_t i = 0; i < features.size(); ++i) check_feature(features[i], name, i, where, shape);
}

/// Validation shared by corner_candidates, its brute-force twin and match_corners.
inline void check_corner_inputs(const std::vector<CornerFeature>& virtual_corners, const std::vector<CornerFeature>& camera_corners,
                                double length_scale, const CornerMatchOptions& options, const std::vector<int>* camera_mask_of,
                                const char* where) {
  options.validate();
  check_length_scale(length_scale, where);
  checked_int_size(static_cast<Eigen::Index>(virtual_corners.size()), "virtual_corners.size()");
  checked_int_size(static_cast<Eigen::Index>(camera_corners.size()), "camera_corners.size()");
  FeatureShape shape;
  check_features(virtual_corners, "virtual_corners", where, shape);
  check_features(camera_corners, "camera_corners", where, shape);
  if (!options.neighbouring_masks && camera_mask_of != nullptr) {
    for (std::size_t i = 0; i < virtual_corners.size(); ++i) {
      const int m = virtual_corners[i].corner.mask;
      if (m >= 0 && static_cast<std::size_t>(m) >= camera_mask_of->size()) {
        throw InvalidArgument(std::string(where) + ": virtual_corners[" + std::to_string(i) + "].corner.mask = " + std::to_string(m) +
                              " is outside camera_mask_of (size " + std::to_string(camera_mask_of->size()) + ")");
      }
    }
  }
}

/// The camera mask a virtual corner may match under the C3M restriction: -2 = any (no
/// restriction), -1 = none, else that camera mask.
inline int allowed_camera_mask(const CornerFeature& v, const CornerMatchOptions& options, const std::vector<int>* camera_mask_of) {
  if (options.neighbouring_masks || camera_mask_of == nullptr) return -2;
  const int m = v.corner.mask;
  if (m < 0) return -1;
  const int c = (*camera_mask_of)[static_cast<std::size_t>(m)];
  return c < 0 ? -1 : c;
}

inline bool mask_allowed(int allowed, const CornerFeature& c) { return allowed == -2 || (allowed >= 0 && c.corner.mask == allowed); }

/// nanoflann dataset adaptor over the camera corners' float points.
struct CornerCloud {
  const std::vector<CornerFeature>* corners;
  std::size_t kdtree_get_point_count() const { return corners->size(); }
  float kdtree_get_pt(std::size_t idx, std::size_t dim) const { return (*corners)[idx].corner.point[static_cast<Eigen::Index>(dim)]; }
  template <class BBox>
  bool kdtree_get_bbox(BBox&) const {
    return false;
  }
};

}  // namespace detail

/// Eq. (6) terms of one pair (see the file comment); `length_scale` = L(A) (> 0).
///   structural = 1 - exp(-|c_hat - c|^2 / L) + sum_{k=0..2K-1} H_k,
///     H_k = min(S(e_hat_k, e_k), S(e_hat_k, e_{2K-1-k})),
///     S(a, b) = w |(a - c_hat) - (b - c)| / max(|a - c_hat|, |b - c|)   (0 when both are 0)
///     (supplement Eq. 13-14); when either side has no neighbours: n * missing_neighbour_cost * w
///     with n the other side's count (0 if neither).
///   textural = patch_mad(patch_v, patch_c), or missing_patch_cost when either patch is empty.
///   total = beta_s * structural + beta_t * textural.
/// Throws InvalidArgument for bad options, length_scale <= 0 / NaN / inf, non-finite corner
/// coordinates, neighbour lists of different non-zero counts or patches of different sizes.
inline CornerCostTerms corner_cost_terms(const CornerFeature& virtual_corner, const CornerFeature& camera_corner, double length_scale,
                                         const CornerMatchOptions& options) {
  options.validate();
  detail::check_length_scale(length_scale, "corner_cost_terms");
  detail::FeatureShape shape;
  detail::check_feature(virtual_corner, "virtual_corner", detail::kNoIndex, "corner_cost_terms", shape);
  detail::check_feature(camera_corner, "camera_corner", detail::kNoIndex, "corner_cost_terms", shape);
  return detail::corner_cost_terms_unchecked(virtual_corner, camera_corner, length_scale, options);
}

/// Candidate pairs (virtual i, camera j) with |c_hat_i - c_j| <= search_radius_px (as
/// `detail::point_distance`, in double), found by one nanoflann k-d tree over the camera
/// corners. With neighbouring_masks == false and camera_mask_of given (index = virtual mask,
/// value = camera mask or -1), only j whose corner.mask == camera_mask_of[virtual corner's
/// mask]. Returns MatchPair{row = i, col = j, cost = Eq. (6) total}, sorted by (row, col).
/// Throws InvalidArgument for bad options, length_scale or corners (see the file comment).
inline std::vector<MatchPair> corner_candidates(const std::vector<CornerFeature>& virtual_corners,
                                                const std::vector<CornerFeature>& camera_corners, double length_scale,
                                                const CornerMatchOptions& options, const std::vector<int>* camera_mask_of = nullptr) {
  detail::check_corner_inputs(virtual_corners, camera_corners, length_scale, options, camera_mask_of, "corner_candidates");
  std::vector<MatchPair> out;
  if (virtual_corners.empty() || camera_corners.empty()) return out;

  const detail::CornerCloud cloud{&camera_corners};
  const detail::KdTree2f<detail::CornerCloud> tree(2, cloud, nanoflann::KDTreeSingleIndexAdaptorParams(10));

  const double radius = options.search_radius_px;
  // nanoflann's radius is the SQUARED distance for L2_Simple_Adaptor, tested with '<' on
  // float differences; gathering with (1 + 1e-4) r^2 keeps every pair the exact test below
  // accepts (float rounding is ~1e-7 relative), the test then drops the extra ones.
  const double gather_radius2 = radius * radius * (1.0 + 1e-4);
  const auto params = detail::unsorted_radius_search();
  detail::RadiusHits found;
  std::vector<int> cols;
  for (std::size_t i = 0; i < virtual_corners.size(); ++i) {
    const CornerFeature& v = virtual_corners[i];
    const int allowed = detail::allowed_camera_mask(v, options, camera_mask_of);
    if (allowed == -1) continue;
    const float query[2] = {v.corner.point.x(), v.corner.point.y()};
    found.clear();
    tree.radiusSearch(query, gather_radius2, found, params);
    cols.clear();
    for (const auto& [j, d2] : found) {
      (void)d2;
      const CornerFeature& c = camera_corners[j];
      if (!(detail::point_distance(v.corner.point, c.corner.point) <= radius)) continue;  // the brute force's test
      if (!detail::mask_allowed(allowed, c)) continue;
      cols.push_back(static_cast<int>(j));
    }
    std::sort(cols.begin(), cols.end());
    for (const int j : cols) {
      const double cost = detail::corner_cost_terms_unchecked(v, camera_corners[static_cast<std::size_t>(j)], length_scale, options, true).total;
      out.push_back(MatchPair{static_cast<int>(i), j, cost});
    }
  }
  return out;
}

/// The brute-force twin of `corner_candidates`: the full n_v x n_c cost matrix (rows virtual,
/// cols camera), +inf outside the radius / mask restriction; for tests and the benchmark.
inline Eigen::MatrixXd corner_cost_matrix_brute_force(const std::vector<CornerFeature>& virtual_corners,
                                                      const std::vector<CornerFeature>& camera_corners, double length_scale,
                                                      const CornerMatchOptions& options,
                                                      const std::vector<int>* camera_mask_of = nullptr) {
  detail::check_corner_inputs(virtual_corners, camera_corners, length_scale, options, camera_mask_of, "corner_cost_matrix_brute_force");
  const auto n_v = static_cast<Eigen::Index>(virtual_corners.size()), n_c = static_cast<Eigen::Index>(camera_corners.size());
  Eigen::MatrixXd cost = Eigen::MatrixXd::Constant(n_v, n_c, std::numeric_limits<double>::infinity());
  const double radius = options.search_radius_px;
  for (Eigen::Index i = 0; i < n_v; ++i) {
    const CornerFeature& v = virtual_corners[static_cast<std::size_t>(i)];
    const int allowed = detail::allowed_camera_mask(v, options, camera_mask_of);
    if (allowed == -1) continue;
    for (Eigen::Index j = 0; j < n_c; ++j) {
      const CornerFeature& c = camera_corners[static_cast<std::size_t>(j)];
      if (!(detail::point_distance(v.corner.point, c.corner.point) <= radius) || !detail::mask_allowed(allowed, c)) continue;
      cost(i, j) = detail::corner_cost_terms_unchecked(v, c, length_scale, options, true).total;
    }
  }
  return cost;
}

/// Corner matches: mutual_minima(corner_candidates(...), n_v, n_c, options.max_cost) —
/// (i, j) kept when its cost is the minimum of row i and of column j (ties: lower index),
/// cost <= max_cost; sorted by row.
inline std::vector<MatchPair> match_corners(const std::vector<CornerFeature>& virtual_corners,
                                            const std::vector<CornerFeature>& camera_corners, double length_scale,
                                            const CornerMatchOptions& options, const std::vector<int>* camera_mask_of = nullptr) {
  const std::vector<MatchPair> candidates = corner_candidates(virtual_corners, camera_corners, length_scale, options, camera_mask_of);
  return mutual_minima(candidates, static_cast<int>(virtual_corners.size()), static_cast<int>(camera_corners.size()), options.max_cost);
}

/// Index of the LiDAR point behind virtual pixel `pixel`: with (cx, cy) the nearest pixel
/// (floor(x + 0.5), as normalised_patch), the pixel (x, y) of `index` with index >= 0 — and,
/// when `mask` is given, mask->contains(x, y) — that minimises (x - cx)^2 + (y - cy)^2 subject
/// to that being <= radius^2 (so (cx, cy) itself when valid); ties -> lower row, then lower
/// column. -1 when there is none, or when `pixel` is not finite.
/// Throws InvalidArgument when radius is negative or NaN, `index` has more than 1 channel, or
/// `mask`'s bits disagree with its box.
inline int trace_to_lidar_point(const Image<std::int32_t>& index, const Eigen::Vector2f& pixel, double radius, const Mask* mask = nullptr) {
  if (!(radius >= 0.0)) throw InvalidArgument("trace_to_lidar_point: radius must be >= 0, got " + std::to_string(radius));
  if (index.channels() != 1) {
    throw InvalidArgument("trace_to_lidar_point: index must have 1 channel, got " + std::to_string(index.channels()));
  }
  if (mask != nullptr && (mask->box.width < 0 || mask->box.height < 0 ||
                          mask->bits.size() != static_cast<std::size_t>(mask->box.width) * static_cast<std::size_t>(mask->box.height))) {
    throw InvalidArgument("trace_to_lidar_point: mask bits (" + std::to_string(mask->bits.size()) + ") disagree with its box " +
                          std::to_string(mask->box.width) + "x" + std::to_string(mask->box.height));
  }
  if (!std::isfinite(pixel.x()) || !std::isfinite(pixel.y())) return -1;
  const double cx = std::floor(static_cast<double>(pixel.x()) + 0.5), cy = std::floor(static_cast<double>(pixel.y()) + 0.5);
  // Search window, clipped in double (no int overflow) to the image and to the mask's box.
  const double reach = std::floor(std::min(radius, 1e9));
  double x_lo = std::max(cx - reach, 0.0), x_hi = std::min(cx + reach, static_cast<double>(index.width() - 1));
  double y_lo = std::max(cy - reach, 0.0), y_hi = std::min(cy + reach, static_cast<double>(index.height() - 1));
  if (mask != nullptr) {
    x_lo = std::max(x_lo, static_cast<double>(mask->box.x));
    y_lo = std::max(y_lo, static_cast<double>(mask->box.y));
    x_hi = std::min(x_hi, static_cast<double>(mask->box.x) + mask->box.width - 1);
    y_hi = std::min(y_hi, static_cast<double>(mask->box.y) + mask->box.height - 1);
  }
  if (x_lo > x_hi || y_lo > y_hi) return -1;
  const double radius2 = radius * radius;
  double best_d2 = std::numeric_limits<double>::infinity();
  int best = -1;
  // Rows then columns ascending with a strict '<': the first of equally near pixels wins.
  for (int y = static_cast<int>(y_lo); y <= static_cast<int>(y_hi); ++y) {
    const double ddy = y - cy;
    const std::int32_t* row = index.row(y);
    for (int x = static_cast<int>(x_lo); x <= static_cast<int>(x_hi); ++x) {
      const double ddx = x - cx;
      const double d2 = ddx * ddx + ddy * ddy;
      if (!(d2 <= radius2) || !(d2 < best_d2) || row[x] < 0) continue;
      if (mask != nullptr && !mask->contains(x, y)) continue;
      best_d2 = d2;
      best = row[x];
    }
  }
  return best;
}

}  // namespace lcec
