#pragma once
/// \file
/// Corner points: polygon vertices of a mask's outer contour (Douglas–Peucker) with their
/// neighbour vertices (for DPCM's structural term), and Shi–Tomasi corners of a grey image
/// (the camera-side candidates the classical prototype preferred, ARCHITECTURE.md "Measured choices").
///
/// Coordinates: image pixels, x right, y down, pixel (x, y) centred at (x, y).

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "lcec/core/error.hpp"
#include "lcec/core/image.hpp"
#include "lcec/segmentation/contour.hpp"
#include "lcec/segmentation/mask.hpp"

namespace lcec {

// ---------------------------------------------------------------------------------------
// Douglas–Peucker on a closed contour
// ---------------------------------------------------------------------------------------

/// Simplification tolerance of `polygon_corners`.
struct PolygonOptions {
  /// Largest distance (px) a dropped contour point may lie from the polygon. ARCHITECTURE.md "Measured choices":
  /// 3 px worked best with classical masks.
  double tolerance_px = 3.0;
  /// When > 0 it replaces `tolerance_px`: tolerance = relative_tolerance * perimeter(contour)
  /// (the paper's "tolerance relative to the perimeter"). 0 = use tolerance_px.
  double relative_tolerance = 0.0;

  void validate() const {
    if (!(tolerance_px >= 0.0) || !std::isfinite(tolerance_px)) {
      throw InvalidArgument("PolygonOptions::tolerance_px must be finite and >= 0, got " + std::to_string(tolerance_px));
    }
    if (!(relative_tolerance >= 0.0) || !(relative_tolerance < 1.0)) {
      throw InvalidArgument("PolygonOptions::relative_tolerance must be in [0, 1), got " + std::to_string(relative_tolerance));
    }
  }
};

namespace detail {

/// Squared distance from p to the segment [a, b] (to a itself when a == b).
inline double point_segment_distance2(const Eigen::Vector2i& p, const Eigen::Vector2i& a, const Eigen::Vector2i& b) {
  const double abx = b.x() - a.x(), aby = b.y() - a.y();
  const double apx = p.x() - a.x(), apy = p.y() - a.y();
  const double len2 = abx * abx + aby * aby;
  double t = len2 > 0.0 ? (apx * abx + apy * aby) / len2 : 0.0;
  t = std::clamp(t, 0.0, 1.0);
  const double dx = apx - t * abx, dy = apy - t * aby;
  return dx * dx + dy * dy;
}

/// Index of the first point of `contour` farthest from `from` (Euclidean).
inline std::size_t farthest_from(const std::vector<Eigen::Vector2i>& contour, const Eigen::Vector2i& from) {
  std::size_t best = 0;
  std::int64_t best_d2 = -1;
  for (std::size_t i = 0; i < contour.size(); ++i) {
    const std::int64_t dx = contour[i].x() - from.x(), dy = contour[i].y() - from.y();
    const std::int64_t d2 = dx * dx + dy * dy;
    if (d2 > best_d2) {
      best_d2 = d2;
      best = i;
    }
  }
  return best;
}

}  // namespace detail

/// Douglas–Peucker simplification of a closed contour (as `outer_contour` returns it).
///
/// The closed chain is split at two extreme points: A, the point farthest from contour[0],
/// and B, the point farthest from A (both lie on the convex hull, so the result does not
/// hinge on where tracing started). Each of the two chains A -> B and B -> A is simplified
/// recursively (iteratively here): the interior point farthest from the chord *segment*
/// is kept when its distance exceeds the tolerance. Ties go to the lower contour index.
///
/// Returns the kept vertices in contour order (same orientation as the contour), as integer
/// pixels of the contour. One point -> that point; two -> both; a 1-px-wide line -> its two
/// end points. Throws InvalidArgument for bad options.
inline std::vector<Eigen::Vector2i> polygon_corners(const std::vector<Eigen::Vector2i>& contour, const PolygonOptions& options) {
  options.validate();
  const std::size_t n = contour.size();
  if (n <= 2) return contour;
  const double tolerance = options.relative_tolerance > 0.0 ? options.relative_tolerance * perimeter(contour) : options.tolerance_px;
  const double tolerance2 = tolerance * tolerance;
  const std::size_t a = detail::farthest_from(contour, contour[0]);
  const std::size_t b = detail::farthest_from(contour, contour[a]);
  std::vector<char> keep(n, 0);
  keep[a] = keep[b] = 1;
  if (a == b) return {contour[a]};  // cannot happen for distinct pixels; kept for safety
  // Ranges are [i, j] in unwrapped indices (i < j <= i + n); point k lives at k % n.
  struct Range {
    std::size_t i, j;
  };
  const std::size_t lo = std::min(a, b), hi = std::max(a, b);
  std::vector<Range> stack{{lo, hi}, {hi, lo + n}};
  while (!stack.empty()) {
    const Range r = stack.back();
    stack.pop_back();
    if (r.j - r.i < 2) continue;
    const Eigen::Vector2i& p = contour[r.i % n];
    const Eigen::Vector2i& q = contour[r.j % n];
    std::size_t best = r.i;
    double best_d2 = -1.0;
    for (std::size_t k = r.i + 1; k < r.j; ++k) {
      const double d2 = detail::point_segment_distance2(contour[k % n], p, q);
      if (d2 > best_d2) {
        best_d2 = d2;
        best = k;
      }
    }
    if (best_d2 > tolerance2) {
      keep[best % n] = 1;
      stack.push_back({best, r.j});
      stack.push_back({r.i, best});
    }
  }
  std::vector<Eigen::Vector2i> polygon;
  for (std::size_t i = 0; i < n; ++i) {
    if (keep[i]) polygon.push_back(contour[i]);
  }
  return polygon;
}

/// `polygon_corners` with an absolute tolerance in pixels.
inline std::vector<Eigen::Vector2i> polygon_corners(const std::vector<Eigen::Vector2i>& contour, double tolerance_px) {
  PolygonOptions options;
  options.tolerance_px = tolerance_px;
  return polygon_corners(contour, options);
}

// ---------------------------------------------------------------------------------------
// Mask corners with neighbour vertices
// ---------------------------------------------------------------------------------------

/// Options of `mask_corners`.
struct CornerOptions {
  double tolerance_px = 3.0;        ///< Douglas–Peucker tolerance, px (ARCHITECTURE.md "Measured choices")
  double relative_tolerance = 0.0;  ///< when > 0, replaces tolerance_px (fraction of the perimeter)
  int K = 2;                        ///< neighbour vertices on *each* side (2K in all)
  int min_vertices = 3;             ///< polygons with fewer vertices (points, lines) give no corners

  void validate() const {
    if (!(tolerance_px >= 0.0) || !std::isfinite(tolerance_px)) {
      throw InvalidArgument("CornerOptions::tolerance_px must be finite and >= 0, got " + std::to_string(tolerance_px));
    }
    if (!(relative_tolerance >= 0.0) || !(relative_tolerance < 1.0)) {
      throw InvalidArgument("CornerOptions::relative_tolerance must be in [0, 1), got " + std::to_string(relative_tolerance));
    }
    if (K < 1) throw InvalidArgument("CornerOptions::K must be >= 1, got " + std::to_string(K));
    if (min_vertices < 1) throw InvalidArgument("CornerOptions::min_vertices must be >= 1, got " + std::to_string(min_vertices));
  }
};

/// One polygon vertex of a mask.
///
/// `neighbours` holds 2K polygon vertices in polygon order with the corner itself left out:
///
///     neighbours = [ v(-K), v(-K+1), ..., v(-1), v(+1), ..., v(+K) ]
///
/// where v(-j) is the j-th vertex before the corner and v(+j) the j-th after, along the
/// contour's (clockwise-on-screen) orientation. Hence, 1-based, e_k and e_{2K-k+1} are
/// mirror images (both the (K-k+1)-th vertex away, on opposite sides), which is the
/// pairing of the paper's H(e_k, e_{K'-k+1}) with K' = 2K neighbours in all; 0-based, the
/// mirror of index i is 2K-1-i. Indices wrap around the polygon, so with fewer than 2K+1
/// vertices a vertex can appear on both sides (a triangle with K = 2: v(-2) = v(+1)).
struct Corner {
  Eigen::Vector2f point = Eigen::Vector2f::Zero();  ///< vertex, image pixels
  std::vector<Eigen::Vector2f> neighbours;          ///< 2K vertices, order above
  int mask = -1;                                    ///< index of the mask it came from
  BoxI box;                                         ///< that mask's bounding box
};

/// Polygon vertices of the outer contour of `mask`'s largest component, each with its 2K
/// neighbour vertices, `mask_index` and the mask's box. Empty for empty masks and for
/// polygons with fewer than `options.min_vertices` vertices.
inline std::vector<Corner> mask_corners(const Mask& mask, int mask_index, const CornerOptions& options = {}) {
  options.validate();
  std::vector<Corner> corners;
  const std::vector<Eigen::Vector2i> contour = outer_contour(mask);
  if (contour.empty()) return corners;
  const std::vector<Eigen::Vector2i> polygon = polygon_corners(contour, PolygonOptions{options.tolerance_px, options.relative_tolerance});
  const std::size_t m = polygon.size();
  if (m < static_cast<std::size_t>(options.min_vertices)) return corners;
  const std::size_t K = static_cast<std::size_t>(options.K);
  const auto vertex = [&](std::size_t i, std::ptrdiff_t step) {
    const auto mm = static_cast<std::ptrdiff_t>(m);
    std::ptrdiff_t j = (static_cast<std::ptrdiff_t>(i) + step) % mm;
    if (j < 0) j += mm;
    return Eigen::Vector2f(polygon[static_cast<std::size_t>(j)].cast<float>());
  };
  corners.reserve(m);
  for (std::size_t i = 0; i < m; ++i) {
    Corner c;
    c.point = polygon[i].cast<float>();
    c.neighbours.reserve(2 * K);
    for (std::size_t j = K; j >= 1; --j) c.neighbours.push_back(vertex(i, -static_cast<std::ptrdiff_t>(j)));
    for (std::size_t j = 1; j <= K; ++j) c.neighbours.push_back(vertex(i, static_cast<std::ptrdiff_t>(j)));
    c.mask = mask_index;
    c.box = mask.box;
    corners.push_back(std::move(c));
  }
  return corners;
}

// ---------------------------------------------------------------------------------------
// Shi–Tomasi corners
// ---------------------------------------------------------------------------------------

/// Options of `shi_tomasi_corners`.
struct ShiTomasiOptions {
  int max_corners = 1000;      ///< strongest corners kept; 0 = no limit
  double quality_level = 0.01; ///< keep responses > quality_level * best response, in (0, 1]
  double min_distance = 5.0;   ///< px; accepted corners are at least this far apart (>= 0)
  int block_size = 3;          ///< structure-tensor window, odd >= 3

  void validate() const {
    if (max_corners < 0) throw InvalidArgument("ShiTomasiOptions::max_corners must be >= 0, got " + std::to_string(max_corners));
    if (!(quality_level > 0.0 && quality_level <= 1.0)) {
      throw InvalidArgument("ShiTomasiOptions::quality_level must be in (0, 1], got " + std::to_string(quality_level));
    }
    if (!(min_distance >= 0.0) || !std::isfinite(min_distance)) {
      throw InvalidArgument("ShiTomasiOptions::min_distance must be finite and >= 0, got " + std::to_string(min_distance));
    }
    if (block_size < 3 || block_size % 2 == 0) {
      throw InvalidArgument("ShiTomasiOptions::block_size must be odd and >= 3, got " + std::to_string(block_size));
    }
  }
};

/// Shi–Tomasi response: the smaller eigenvalue of the structure tensor
/// `sum_w [gx^2, gx gy; gx gy, gy^2]` over a block_size x block_size window centred on each
/// pixel (window truncated at the image border), with 3x3 Sobel gradients (border pixels
/// replicated). Same size as `grey`; >= 0. `grey` must have 1 channel.
inline Image<double> shi_tomasi_response(const Image<float>& grey, int block_size = 3) {
  if (grey.channels() != 1) {
    throw InvalidArgument("shi_tomasi_response: grey must have 1 channel, got " + std::to_string(grey.channels()));
  }
  if (block_size < 1 || block_size % 2 == 0) {
    throw InvalidArgument("shi_tomasi_response: block_size must be odd and >= 1, got " + std::to_string(block_size));
  }
  const int w = grey.width(), h = grey.height();
  Image<double> response(w, h, 1, 0.0);
  if (w == 0 || h == 0) return response;
  const auto px = [&](int x, int y) { return static_cast<double>(grey(std::clamp(x, 0, w - 1), std::clamp(y, 0, h - 1))); };
  // Structure-tensor products, 3 interleaved channels: gx^2, gx gy, gy^2.
  Image<double> products(w, h, 3, 0.0);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      const double gx = (px(x + 1, y - 1) + 2.0 * px(x + 1, y) + px(x + 1, y + 1)) - (px(x - 1, y - 1) + 2.0 * px(x - 1, y) + px(x - 1, y + 1));
      const double gy = (px(x - 1, y + 1) + 2.0 * px(x, y + 1) + px(x + 1, y + 1)) - (px(x - 1, y - 1) + 2.0 * px(x, y - 1) + px(x + 1, y - 1));
      products(x, y, 0) = gx * gx;
      products(x, y, 1) = gx * gy;
      products(x, y, 2) = gy * gy;
    }
  }
  // Separable box sum over the (truncated) window: rows, then columns.
  const int r = block_size / 2;
  Image<double> rows(w, h, 3, 0.0);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      for (int c = 0; c < 3; ++c) {
        double s = 0.0;
        for (int u = std::max(0, x - r); u <= std::min(w - 1, x + r); ++u) s += products(u, y, c);
        rows(x, y, c) = s;
      }
    }
  }
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      double s[3] = {0.0, 0.0, 0.0};
      for (int v = std::max(0, y - r); v <= std::min(h - 1, y + r); ++v) {
        for (int c = 0; c < 3; ++c) s[c] += rows(x, v, c);
      }
      const double half_trace = 0.5 * (s[0] + s[2]);
      const double half_diff = 0.5 * (s[0] - s[2]);
      const double lambda_min = half_trace - std::sqrt(half_diff * half_diff + s[1] * s[1]);
      response(x, y) = std::max(0.0, lambda_min);
    }
  }
  return response;
}

/// Shi–Tomasi ("good features to track") corners of a 1-channel grey image, at integer
/// pixel positions: the response of `shi_tomasi_response`, kept where it is a 3x3 local
/// maximum (>= its 8 neighbours) and > quality_level * the best response; then, by
/// descending response (ties: row-major order, y then x), greedily accepted unless within
/// min_distance of an already accepted corner; at most max_corners (0 = all). Returned in
/// acceptance order (strongest first). Empty for an empty or flat image.
inline std::vector<Eigen::Vector2f> shi_tomasi_corners(const Image<float>& grey, const ShiTomasiOptions& options = {}) {
  options.validate();
  const Image<double> response = shi_tomasi_response(grey, options.block_size);
  const int w = response.width(), h = response.height();
  std::vector<Eigen::Vector2f> corners;
  if (w == 0 || h == 0) return corners;
  double best = 0.0;
  for (std::size_t i = 0; i < response.size(); ++i) best = std::max(best, response.data()[i]);
  if (!(best > 0.0)) return corners;
  const double threshold = options.quality_level * best;
  struct Candidate {
    double value;
    int x, y;
  };
  std::vector<Candidate> candidates;
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      const double v = response(x, y);
      if (!(v > threshold)) continue;
      bool is_max = true;
      for (int dy = -1; dy <= 1 && is_max; ++dy) {
        for (int dx = -1; dx <= 1; ++dx) {
          if ((dx == 0 && dy == 0) || !response.contains(x + dx, y + dy)) continue;
          if (response(x + dx, y + dy) > v) {
            is_max = false;
            break;
          }
        }
      }
      if (is_max) candidates.push_back({v, x, y});
    }
  }
  // Collected in row-major order; a stable sort keeps it among equal responses.
  std::stable_sort(candidates.begin(), candidates.end(), [](const Candidate& a, const Candidate& b) { return a.value > b.value; });
  // Greedy min-distance selection with a uniform grid of cells of side >= min_distance, so
  // only the 3x3 cells around a candidate can hold a conflicting corner.
  const double min_d = options.min_distance;
  const double min_d2 = min_d * min_d;
  const int cell = std::max(1, static_cast<int>(std::ceil(min_d)));
  const int gw = (w + cell - 1) / cell, gh = (h + cell - 1) / cell;
  std::vector<std::vector<Eigen::Vector2i>> grid(static_cast<std::size_t>(gw) * static_cast<std::size_t>(gh));
  const std::size_t limit = options.max_corners > 0 ? static_cast<std::size_t>(options.max_corners) : candidates.size();
  for (const Candidate& c : candidates) {
    if (corners.size() >= limit) break;
    const int cx = c.x / cell, cy = c.y / cell;
    bool free = true;
    if (min_d > 0.0) {
      for (int gy = std::max(0, cy - 1); gy <= std::min(gh - 1, cy + 1) && free; ++gy) {
        for (int gx = std::max(0, cx - 1); gx <= std::min(gw - 1, cx + 1) && free; ++gx) {
          for (const Eigen::Vector2i& q : grid[static_cast<std::size_t>(gy) * static_cast<std::size_t>(gw) + static_cast<std::size_t>(gx)]) {
            const double dx = q.x() - c.x, dy = q.y() - c.y;
            if (dx * dx + dy * dy < min_d2) {
              free = false;
              break;
            }
          }
        }
      }
    }
    if (!free) continue;
    grid[static_cast<std::size_t>(cy) * static_cast<std::size_t>(gw) + static_cast<std::size_t>(cx)].emplace_back(c.x, c.y);
    corners.emplace_back(static_cast<float>(c.x), static_cast<float>(c.y));
  }
  return corners;
}

}  // namespace lcec
