#pragma once
/// \file
/// Outer contour of a mask by border following (Moore-neighbour tracing with Jacob's
/// stopping criterion, which is the outer-border step of Suzuki & Abe 1985).
///
/// Conventions (shared with corners.hpp):
///  - Points are integer pixel positions in *image* coordinates (x right, y down); pixel
///    (x, y) is the unit square centred at (x, y).
///  - Foreground is 8-connected, background 4-connected (the usual pairing).
///  - Only the largest 8-connected component of the mask is traced; holes are ignored.
///  - The chain starts at the component's top-left-most pixel (smallest y, then smallest x)
///    and runs **clockwise as seen on screen** (first along the top edge towards +x), i.e.
///    its shoelace sum `sum x_i y_{i+1} - x_{i+1} y_i` is positive in image coordinates.
///  - The chain is closed implicitly: the last point is an 8-neighbour of the first, and the
///    first point is not repeated at the end. A pixel where the border touches itself (a
///    1-px-wide line, a cut vertex) appears once per visit, so a 1-px line of n pixels gives
///    the 2n - 2 points "there and back".

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "lcec/segmentation/mask.hpp"

namespace lcec {

namespace detail {

/// The 8 neighbour offsets, clockwise on screen (y down) starting east:
/// E, SE, S, SW, W, NW, N, NE.
inline constexpr int kContourDx[8] = {1, 1, 0, -1, -1, -1, 0, 1};
inline constexpr int kContourDy[8] = {0, 1, 1, 1, 0, -1, -1, -1};

/// Largest 8-connected component of the mask's bits, as a (width + 2) x (height + 2) grid
/// with a one-pixel background frame (so the tracer never leaves the grid). Ties go to the
/// component whose first pixel in row-major order comes first. Returns false for an empty
/// mask. Labels runs of set bits, not pixels: a run joins the runs of the row above that it
/// touches (8-connected: their x ranges overlap when widened by one), and a component's root
/// is its first run. The union-find then sees a few runs per row instead of every pixel.
inline bool largest_component_padded(const Mask& mask, std::vector<std::uint8_t>& grid, int& grid_width) {
  const int w = mask.box.width, h = mask.box.height;
  grid_width = w + 2;
  if (w <= 0 || h <= 0) return false;
  const std::size_t n = static_cast<std::size_t>(w) * static_cast<std::size_t>(h);
  if (mask.bits.size() != n) mask.validate("outer_contour: mask");  // throws with a clear message
  struct Run {
    int y, x0, x1;
  };
  std::vector<Run> runs;
  std::vector<std::size_t> parent;
  const auto find = [&](std::size_t r) {
    while (parent[r] != r) {
      parent[r] = parent[parent[r]];
      r = parent[r];
    }
    return r;
  };
  std::size_t above_begin = 0, above_end = 0;  // the previous row's runs
  for (int y = 0; y < h; ++y) {
    const std::uint8_t* row = mask.bits.data() + static_cast<std::size_t>(y) * static_cast<std::size_t>(w);
    const std::size_t row_begin = runs.size();
    std::size_t above = above_begin;
    for (int x = 0; x < w;) {
      if (row[x] == 0) {
        ++x;
        continue;
      }
      const int x0 = x;
      while (x < w && row[x] != 0) ++x;
      const std::size_t r = runs.size();
      runs.push_back(Run{y, x0, x - 1});
      parent.push_back(r);
      while (above < above_end && runs[above].x1 < x0 - 1) ++above;
      for (std::size_t a = above; a < above_end && runs[a].x0 <= x; ++a) {
        const std::size_t root_a = find(a), root_r = find(r);
        // The smaller index becomes the root, so a root is its component's first run.
        if (root_a != root_r) parent[std::max(root_a, root_r)] = std::min(root_a, root_r);
      }
    }
    above_begin = row_begin;
    above_end = runs.size();
  }
  if (runs.empty()) return false;
  // Links and halving only ever point a run at a smaller index, so in index order each run's
  // parent is already its root's run and one step flattens it.
  std::vector<std::size_t> size(runs.size(), 0);
  for (std::size_t r = 0; r < runs.size(); ++r) {
    parent[r] = parent[parent[r]];
    size[parent[r]] += static_cast<std::size_t>(runs[r].x1 - runs[r].x0 + 1);
  }
  std::size_t best = 0;
  for (std::size_t r = 1; r < runs.size(); ++r) {
    if (size[r] > size[best]) best = r;  // strict: earlier components win ties
  }
  grid.assign(static_cast<std::size_t>(w + 2) * static_cast<std::size_t>(h + 2), 0);
  for (std::size_t r = 0; r < runs.size(); ++r) {
    if (parent[r] != best) continue;
    std::uint8_t* cells = grid.data() + static_cast<std::size_t>(runs[r].y + 1) * static_cast<std::size_t>(w + 2);
    std::fill(cells + runs[r].x0 + 1, cells + runs[r].x1 + 2, std::uint8_t{1});
  }
  return true;
}

}  // namespace detail

/// Outer border of the largest 8-connected component of `mask`, in image coordinates (see
/// the file comment for start, orientation and closure). Empty for an empty mask; one point
/// for a one-pixel component. Masks whose box touches or crosses the image border are fine:
/// pixels outside the box count as background. O(box area).
inline std::vector<Eigen::Vector2i> outer_contour(const Mask& mask) {
  std::vector<Eigen::Vector2i> contour;
  std::vector<std::uint8_t> grid;
  int gw = 0;
  if (!detail::largest_component_padded(mask, grid, gw)) return contour;
  const auto at = [&](int x, int y) {
    return grid[static_cast<std::size_t>(y) * static_cast<std::size_t>(gw) + static_cast<std::size_t>(x)] != 0;
  };
  // Start: first component pixel in row-major order. Its W, NW, N and NE neighbours are
  // background, so the clockwise search may start at W.
  std::size_t first = 0;
  while (grid[first] == 0) ++first;
  const int sx = static_cast<int>(first % static_cast<std::size_t>(gw)), sy = static_cast<int>(first / static_cast<std::size_t>(gw));
  // Clockwise search around (x, y) from direction `from`; -1 when the pixel is isolated.
  const auto search = [&](int x, int y, int from) {
    for (int k = 0; k < 8; ++k) {
      const int d = (from + k) & 7;
      if (at(x + detail::kContourDx[d], y + detail::kContourDy[d])) return d;
    }
    return -1;
  };
  const Eigen::Vector2i offset(mask.box.x - 1, mask.box.y - 1);  // grid -> image coordinates
  contour.emplace_back(Eigen::Vector2i(sx, sy) + offset);
  const int d0 = search(sx, sy, 4);
  if (d0 < 0) return contour;
  int x = sx, y = sy, d = d0;
  for (;;) {
    x += detail::kContourDx[d];
    y += detail::kContourDy[d];
    // Arrived by direction d: the pixel at d - 2 (axis moves) or d - 3 (diagonal moves) from
    // here is the last background pixel examined, so the clockwise search starts at d - 2.
    const int next = search(x, y, (d + 6) & 7);
    if (x == sx && y == sy && next == d0) break;  // Jacob's criterion: the first move again
    contour.emplace_back(Eigen::Vector2i(x, y) + offset);
    d = next;
  }
  return contour;
}

/// Length in pixels of a closed chain: the sum of Euclidean distances between consecutive
/// points, including the closing segment from the last point back to the first (0 for
/// fewer than two points). Works for `Eigen::Vector2i`, `Vector2f`, `Vector2d` points.
template <class Scalar>
double perimeter(const std::vector<Eigen::Matrix<Scalar, 2, 1>>& contour) {
  const std::size_t n = contour.size();
  if (n < 2) return 0.0;
  double length = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    const auto& a = contour[i];
    const auto& b = contour[(i + 1) % n];
    const double dx = static_cast<double>(b.x()) - static_cast<double>(a.x());
    const double dy = static_cast<double>(b.y()) - static_cast<double>(a.y());
    length += std::sqrt(dx * dx + dy * dy);
  }
  return length;
}

}  // namespace lcec
