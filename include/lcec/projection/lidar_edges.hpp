#pragma once
/// \file
/// LiDAR edge points from a virtual view (ARCHITECTURE.md "Dense edge alignment").
///
/// On the (optionally densified) depth image, every pair of horizontally consecutive filled
/// pixels (x0, y), (x1, y) — at most `max_horizontal_gap_px` empty pixels between them, since a
/// scan's points are often 2–3 px apart along a row — whose depths differ by more than
/// max(relative_jump * z_fg, min_jump), z_fg the nearer (foreground) depth, marks an edge.
/// The foreground pixel's point is kept: its index from the index map; when the foreground
/// pixel was filled by densification (index -1), the nearest pixel of the same column within
/// densify.max_gap_px holding a point of depth compatible with it (relative difference <
/// densify.max_relative_jump) is used instead, and the edge is dropped when there is none.
/// Each point is reported once, in row-major order of its pixel, with the column of the
/// pixel across its jump: the true silhouette lies between the two pixels.

#include <Eigen/Core>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <string>
#include <utility>
#include <vector>

#include "lcec/core/error.hpp"
#include "lcec/core/image.hpp"
#include "lcec/projection/densify.hpp"
#include "lcec/projection/virtual_camera.hpp"

namespace lcec {

/// Options of lidar_edge_points.
struct EdgeOptions {
  /// Relative part of the jump threshold (times the foreground depth).
  double relative_jump = 0.1;
  /// Absolute lower bound of the jump threshold, metres.
  double min_jump = 0.3;
  /// Largest run of empty pixels between two filled pixels of a row that are still compared.
  /// On KITTI's front view, 0 finds ~110 edge points a frame, 2 the ~300-400 the edge alignment was designed for.
  /// -1 (the default) sets it from the view: 1.5 times the median run of empty pixels
  /// between consecutive points of a row in the index map, at least 2 — a 32-beam scan seen
  /// with fx = 1266 (nuScenes) has its points ~7 px apart, and a fixed 2 px finds nothing.
  int max_horizontal_gap_px = -1;
  /// Also look down the columns: consecutive filled pixels of a column (at most
  /// `max_vertical_gap_px` empty pixels apart; -1 = 1.5 x the median gap between beams,
  /// >= 2) whose depths differ by more than max(vertical_relative_jump * z_fg,
  /// vertical_min_jump) mark a horizontal edge (a car roof, the top of a wall). Row jumps
  /// only see near-vertical edges, which hardly constrain the rotation about the optical
  /// axis in a wide, short image. The relative threshold is much higher than the rows':
  /// consecutive beams on flat ground already differ by r * (beam step) / (sensor height)
  /// of their range (~12 % at 30 m for a 64-beam scan at 1.73 m), and at 0.15 KITTI raw's
  /// alignment failed (1.3 deg). 1.0 (the background at least twice as far) was the best of
  /// 0.3 / 0.45 / 0.6 / 1.0 over KITTI raw, KITTI-360 and the synthetic street together.
  bool vertical_jumps = false;
  int max_vertical_gap_px = -1;
  double vertical_relative_jump = 1.0;
  double vertical_min_jump = 0.5;
  /// Densify the depth image (densify_depth) before looking for jumps.
  bool densify = true;
  DensifyOptions densify_options{};

  void validate() const {
    if (!std::isfinite(relative_jump) || !(relative_jump >= 0)) {
      throw InvalidArgument("EdgeOptions::relative_jump must be finite and >= 0, got " + std::to_string(relative_jump));
    }
    if (!std::isfinite(min_jump) || !(min_jump >= 0)) {
      throw InvalidArgument("EdgeOptions::min_jump must be finite and >= 0, got " + std::to_string(min_jump));
    }
    if (max_vertical_gap_px < -1) {
      throw InvalidArgument("EdgeOptions::max_vertical_gap_px must be >= 0, or -1 (automatic), got " + std::to_string(max_vertical_gap_px));
    }
    if (!std::isfinite(vertical_relative_jump) || !(vertical_relative_jump >= 0)) {
      throw InvalidArgument("EdgeOptions::vertical_relative_jump must be finite and >= 0, got " + std::to_string(vertical_relative_jump));
    }
    if (!std::isfinite(vertical_min_jump) || !(vertical_min_jump >= 0)) {
      throw InvalidArgument("EdgeOptions::vertical_min_jump must be finite and >= 0, got " + std::to_string(vertical_min_jump));
    }
    if (max_horizontal_gap_px < -1) {
      throw InvalidArgument("EdgeOptions::max_horizontal_gap_px must be >= 0, or -1 (automatic), got " +
                            std::to_string(max_horizontal_gap_px));
    }
    densify_options.validate();
  }
};

/// A LiDAR point on a depth discontinuity.
template <class Scalar>
struct EdgePoint {
  /// Index of the point in the rendered cloud.
  int index = -1;
  /// Column of the background pixel across the jump (of the first jump found for this point,
  /// in row-major order); the same row as `pixel`.
  Scalar background_x = 0;
  /// Row of the background pixel across a column jump (the same column as `pixel`); equal
  /// to pixel.y() for a row jump.
  Scalar background_y = 0;
  /// Its pixel (integer pixel centre of the index map).
  Eigen::Matrix<Scalar, 2, 1> pixel = Eigen::Matrix<Scalar, 2, 1>::Zero();
  /// Its camera-frame depth, metres.
  Scalar depth = 0;
};

namespace detail {

/// The value of rank total / 2 of a histogram (counts[v] of value v), -1 when it is empty.
inline int histogram_median(const std::size_t* counts, std::size_t total) {
  if (total == 0) return -1;
  std::size_t below = 0;
  int value = 0;
  while (below + counts[value] <= total / 2) below += counts[value++];
  return value;
}

/// The angle between consecutive scan lines of the index map of a pinhole view (fx, fy, cx,
/// cy), degrees: down each column, the elevation differences between consecutive occupied
/// pixels (elevation e = atan(v / sqrt(1 + u^2)) of the pixel's ray (u, v, 1), so that a line
/// spaced evenly in elevation measures the same across the image, although its pixel spacing
/// grows with 1 / cos of the azimuth), in every other column, a pixel being occupied when its
/// row holds a point within one azimuth step to its right (the median run of empty pixels of
/// every 8th row plus one; otherwise a column that falls between two azimuth samples of a line
/// skips it). The result is the mean of the differences within 25 % (and one pixel's
/// rounding) of the most common one (0.02 deg bins up to 5 deg: a line without a return, the
/// sky above a roof, doubles a difference without changing the most common). NaN when no
/// column has two occupied pixels.
inline double scan_line_spacing_deg(const Image<std::int32_t>& index, double fx, double fy, double cx, double cy) {
  constexpr double bin_deg = 0.02, deg = 180.0 / 3.14159265358979323846;
  constexpr std::size_t bins = 250;
  const int w = index.width(), h = index.height();
  // The azimuth step: the median run of empty pixels along every 8th row, plus one.
  int step = 1;
  {
    std::array<std::size_t, 64> runs{};
    std::size_t count = 0;
    for (int y = 0; y < h; y += 8) {
      const std::int32_t* row = index.row(y);
      int left = -1;
      for (int x = 0; x < w; ++x) {
        if (row[x] < 0) continue;
        if (left >= 0 && x - left - 1 < 64) {
          ++runs[static_cast<std::size_t>(x - left - 1)];
          ++count;
        }
        left = x;
      }
    }
    step = std::max(histogram_median(runs.data(), count), 0) + 1;
  }
  std::vector<double> s2(static_cast<std::size_t>(w)), s(static_cast<std::size_t>(w));  // 1 + u^2 and its root per column
  for (int x = 0; x < w; ++x) {
    s2[static_cast<std::size_t>(x)] = 1.0 + ((x - cx) / fx) * ((x - cx) / fx);
    s[static_cast<std::size_t>(x)] = std::sqrt(s2[static_cast<std::size_t>(x)]);
  }
  // atan(v1 / s) - atan(v0 / s) = atan(s (v1 - v0) / (s^2 + v0 v1)), with atan(t) ~ t - t^3 / 3
  // (t < 0.1 rad for the differences kept: relative error < 2e-5).
  const auto elevation_difference = [&](int x, int y0, int y1) {
    const double v0 = (y0 - cy) / fy, v1 = (y1 - cy) / fy;
    const double t = s[static_cast<std::size_t>(x)] * (v1 - v0) / (s2[static_cast<std::size_t>(x)] + v0 * v1);
    return (t - t * t * t / 3.0) * deg;
  };
  std::vector<std::size_t> counts(bins, 0);
  std::vector<double> sums(bins, 0.0);
  std::vector<int> above(static_cast<std::size_t>(w), -1);  // each column's last occupied row
  for (int y = 0; y < h; ++y) {
    const std::int32_t* row = index.row(y);
    int done = -1;  // the columns up to here are this row's already
    for (int x = 0; x < w; ++x) {
      if (row[x] < 0) continue;
      // The point occupies the step columns ending at it; every other one is enough samples.
      for (int c = std::max(done + 1, x - step + 1); c <= x; ++c) {
        if (c % 2 != 0) continue;
        int& last = above[static_cast<std::size_t>(c)];
        if (last >= 0) {
          const double difference = elevation_difference(c, last, y);
          const std::size_t bin = static_cast<std::size_t>(difference / bin_deg);
          if (bin < bins) {
            ++counts[bin];
            sums[bin] += difference;
          }
        }
        last = y;
      }
      done = x;
    }
  }
  const std::size_t mode = static_cast<std::size_t>(std::max_element(counts.begin(), counts.end()) - counts.begin());
  if (counts[mode] == 0) return std::numeric_limits<double>::quiet_NaN();
  const double centre = (static_cast<double>(mode) + 0.5) * bin_deg;
  const double window = 0.25 * centre + std::atan(1.0 / fy) * deg;  // 25 % and a pixel's rounding
  double sum = 0, count = 0;
  for (std::size_t k = 0; k < bins; ++k) {
    const double at = (static_cast<double>(k) + 0.5) * bin_deg;
    if (std::abs(at - centre) > window) continue;
    sum += sums[k];
    count += static_cast<double>(counts[k]);
  }
  return count > 0 ? sum / count : centre;
}

/// The automatic max_horizontal_gap_px (first) and max_vertical_gap_px (second): 1.5 x the
/// median run of empty pixels between consecutive points of a row (column) of the index map
/// — the scan's azimuth (beam) step in pixels —, >= 2. Both from one pass over the map, row
/// by row (the order it is stored in).
inline std::pair<int, int> automatic_gaps(const Image<std::int32_t>& index) {
  // Each median (of the runs < 64) from a histogram.
  std::array<std::size_t, 64> row_runs{}, column_runs{};
  std::size_t row_count = 0, column_count = 0;
  const int w = index.width(), h = index.height();
  std::vector<int> above(static_cast<std::size_t>(w), -1);  // each column's last filled row
  for (int y = 0; y < h; ++y) {
    const std::int32_t* row = index.row(y);
    int left = -1;  // this row's last filled column
    for (int x = 0; x < w; ++x) {
      if (row[x] < 0) continue;
      if (left >= 0 && x - left - 1 < 64) {
        ++row_runs[static_cast<std::size_t>(x - left - 1)];
        ++row_count;
      }
      left = x;
      int& last = above[static_cast<std::size_t>(x)];
      if (last >= 0 && y - last - 1 < 64) {
        ++column_runs[static_cast<std::size_t>(y - last - 1)];
        ++column_count;
      }
      last = y;
    }
  }
  const auto gap = [](int median) { return median < 0 ? 2 : std::max(2, static_cast<int>(std::ceil(1.5 * median))); };
  return {gap(histogram_median(row_runs.data(), row_count)), gap(histogram_median(column_runs.data(), column_count))};
}

}  // namespace detail

/// Foreground points of horizontal depth jumps in `view`; see the file comment.
template <class Scalar>
std::vector<EdgePoint<Scalar>> lidar_edge_points(const VirtualView<Scalar>& view, const EdgeOptions& options = {}) {
  options.validate();
  const Image<float> depth = options.densify ? densify_depth(view, options.densify_options) : view.depth;
  const int w = depth.width(), h = depth.height();
  // Every jump found: the foreground point's pixel and the pixel across the jump. A pixel
  // found twice keeps its first jump (sparse: a few hundred jumps in a million pixels).
  struct Jump {
    int pixel, background_x, background_y;
  };
  std::vector<Jump> jumps;
  const bool automatic = options.max_horizontal_gap_px < 0 || (options.vertical_jumps && options.max_vertical_gap_px < 0);
  const std::pair<int, int> gaps = automatic ? detail::automatic_gaps(view.index) : std::pair<int, int>{2, 2};
  const int max_gap = options.max_horizontal_gap_px >= 0 ? options.max_horizontal_gap_px : gaps.first;

  // The pixel holding the point for foreground pixel (x, y), or -1.
  const auto source_pixel = [&](int x, int y) -> int {
    if (view.index(x, y) >= 0) return y * w + x;
    const float d = depth(x, y);
    for (int k = 1; k <= options.densify_options.max_gap_px; ++k) {
      for (const int yy : {y - k, y + k}) {
        if (yy < 0 || yy >= h || view.index(x, yy) < 0) continue;
        if (detail::depth_compatible(d, view.depth(x, yy), options.densify_options.max_relative_jump)) return yy * w + x;
      }
    }
    return -1;
  };

  for (int y = 0; y < h; ++y) {
    int previous = -1;  // last filled column of this row
    for (int x = 0; x < w; ++x) {
      const float b = depth(x, y);
      if (!(b > 0)) continue;
      if (previous >= 0 && x - previous - 1 <= max_gap) {
        const float a = depth(previous, y);
        const float fg = std::min(a, b);
        const double threshold = std::max(options.relative_jump * fg, options.min_jump);
        if (std::abs(static_cast<double>(a) - static_cast<double>(b)) > threshold) {
          const int p = source_pixel(a < b ? previous : x, y);
          if (p >= 0) jumps.push_back({p, a < b ? x : previous, p / w});
        }
      }
      previous = x;
    }
  }
  if (options.vertical_jumps) {
    const int max_vertical_gap = options.max_vertical_gap_px >= 0 ? options.max_vertical_gap_px : gaps.second;
    // Every column at once, row by row (as automatic_gaps). Each column's
    // jumps come in the same order as from its own walk, which is all the stable sort below
    // needs: a pixel's jumps are all of its own column.
    std::vector<int> previous(static_cast<std::size_t>(w), -1);  // last filled row of each column
    for (int y = 0; y < h; ++y) {
      for (int x = 0; x < w; ++x) {
        const float b = depth(x, y);
        if (!(b > 0)) continue;
        int& above = previous[static_cast<std::size_t>(x)];
        if (above >= 0 && y - above - 1 <= max_vertical_gap) {
          const float a = depth(x, above);
          const double threshold = std::max(options.vertical_relative_jump * std::min(a, b), options.vertical_min_jump);
          if (std::abs(static_cast<double>(a) - static_cast<double>(b)) > threshold) {
            const int p = source_pixel(x, a < b ? above : y);
            if (p >= 0) jumps.push_back({p, x, a < b ? y : above});
          }
        }
        above = y;
      }
    }
  }

  // Row-major, each pixel once with its first jump (the sort is stable).
  std::stable_sort(jumps.begin(), jumps.end(), [](const Jump& a, const Jump& b) { return a.pixel < b.pixel; });
  std::vector<EdgePoint<Scalar>> edges;
  for (std::size_t k = 0; k < jumps.size(); ++k) {
    if (k > 0 && jumps[k].pixel == jumps[k - 1].pixel) continue;
    EdgePoint<Scalar> e;
    const int p = jumps[k].pixel, x = p % w, y = p / w;
    e.index = view.index(x, y);
    e.background_x = static_cast<Scalar>(jumps[k].background_x);
    e.background_y = static_cast<Scalar>(jumps[k].background_y);
    e.pixel = Eigen::Matrix<Scalar, 2, 1>(static_cast<Scalar>(x), static_cast<Scalar>(y));
    e.depth = static_cast<Scalar>(view.depth(x, y));
    edges.push_back(e);
  }
  return edges;
}

}  // namespace lcec
