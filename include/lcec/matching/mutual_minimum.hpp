#pragma once
/// \file
/// Mutual-minimum matching (ARCHITECTURE.md "Corner matching"): keep (i, j) only when its cost
/// is the minimum of row i **and** of column j, and under a cost bound.
///
/// Three entry points share one rule:
///   - `mutual_minima(dense cost matrix, max_cost)`;
///   - `mutual_minima(sparse candidates, n_rows, n_cols, max_cost)`;
///   - `mutual_nearest_within(points a, points b, radius)`: cost = Euclidean distance, only
///     pairs within the radius are candidates (a uniform grid over the points).
///
/// The rule, written once:
///   - NaN and +inf costs never match; they mean "no candidate" (so a sparse list is the dense
///     matrix with every missing entry = +inf).
///   - Ties: among equal costs the lower index wins, in rows (lower column) and in columns
///     (lower row). A pair matches when row i's winner is j and column j's winner is i.
///   - The bound is inclusive: a mutual minimum is kept when cost <= max_cost.
///   - Results are sorted by row (each row and each column appears at most once).

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <string>
#include <type_traits>
#include <vector>

#include "lcec/core/error.hpp"

namespace lcec {

/// One match: row index, column index and its cost (for `mutual_nearest_within`: the row
/// indexes `a`, the column indexes `b`, the cost is the distance in the points' unit).
struct MatchPair {
  int row;
  int col;
  double cost;
};

namespace detail {

inline void check_max_cost(double max_cost) {
  if (std::isnan(max_cost)) throw InvalidArgument("mutual_minima: max_cost is NaN");
}

/// True when `cost` can be a candidate at all (not NaN, not +inf).
inline bool is_candidate_cost(double cost) { return !std::isnan(cost) && cost != std::numeric_limits<double>::infinity(); }

/// Per-row and per-column winners with the tie rule; `best_*_index == -1` means "none".
struct Winners {
  std::vector<double> row_cost, col_cost;
  std::vector<int> row_index, col_index;
  Winners(int n_rows, int n_cols)
      : row_cost(static_cast<std::size_t>(n_rows), std::numeric_limits<double>::infinity()),
        col_cost(static_cast<std::size_t>(n_cols), std::numeric_limits<double>::infinity()),
        row_index(static_cast<std::size_t>(n_rows), -1),
        col_index(static_cast<std::size_t>(n_cols), -1) {}

  /// Offer candidate (i, j) with a cost that `is_candidate_cost`; any order of offers works.
  void offer(int i, int j, double cost) {
    const auto si = static_cast<std::size_t>(i), sj = static_cast<std::size_t>(j);
    if (row_index[si] < 0 || cost < row_cost[si] || (cost == row_cost[si] && j < row_index[si])) {
      row_cost[si] = cost;
      row_index[si] = j;
    }
    if (col_index[sj] < 0 || cost < col_cost[sj] || (cost == col_cost[sj] && i < col_index[sj])) {
      col_cost[sj] = cost;
      col_index[sj] = i;
    }
  }

  /// Mutual winners with cost <= max_cost, sorted by row.
  std::vector<MatchPair> matches(double max_cost) const {
    std::vector<MatchPair> out;
    for (std::size_t i = 0; i < row_index.size(); ++i) {
      const int j = row_index[i];
      if (j < 0 || col_index[static_cast<std::size_t>(j)] != static_cast<int>(i)) continue;
      if (!(row_cost[i] <= max_cost)) continue;
      out.push_back(MatchPair{static_cast<int>(i), j, row_cost[i]});
    }
    return out;
  }
};

inline int checked_int_size(Eigen::Index n, const char* what) {
  if (n > static_cast<Eigen::Index>(std::numeric_limits<int>::max())) {
    throw InvalidArgument(std::string("mutual_minima: ") + what + " = " + std::to_string(n) + " does not fit in int");
  }
  return static_cast<int>(n);
}

template <class Derived>
std::vector<MatchPair> mutual_minima_dense(const Eigen::DenseBase<Derived>& cost, double max_cost) {
  static_assert(std::is_arithmetic_v<typename Derived::Scalar>,
                "mutual_minima: the cost matrix needs a real scalar (float, double or an integer type)");
  check_max_cost(max_cost);
  const int n_rows = checked_int_size(cost.rows(), "cost.rows()");
  const int n_cols = checked_int_size(cost.cols(), "cost.cols()");
  Winners winners(n_rows, n_cols);
  // Column-major walk (Eigen's default storage) with indices ascending, so a strict `<` keeps
  // the lower index on ties; starting from +inf, `<` also skips NaN and +inf entries. This is
  // `Winners::offer` without its tie tests (same winners, ~3x faster).
  double* const row_cost = winners.row_cost.data();
  int* const row_index = winners.row_index.data();
  for (int j = 0; j < n_cols; ++j) {
    double col_best = std::numeric_limits<double>::infinity();
    int col_arg = -1;
    for (int i = 0; i < n_rows; ++i) {
      const double c = static_cast<double>(cost.coeff(i, j));
      if (c < row_cost[i]) {
        row_cost[i] = c;
        row_index[i] = j;
      }
      if (c < col_best) {
        col_best = c;
        col_arg = i;
      }
    }
    winners.col_cost[static_cast<std::size_t>(j)] = col_best;
    winners.col_index[static_cast<std::size_t>(j)] = col_arg;
  }
  return winners.matches(max_cost);
}

}  // namespace detail

/// Dense mutual minima of a rows x cols cost matrix: (i, j) is kept when cost(i, j) is the
/// minimum of row i and of column j (ties: the lower index wins) and cost(i, j) <= max_cost.
/// NaN and +inf entries never match. O(rows * cols) time, O(rows + cols) extra memory.
/// Throws lcec::InvalidArgument when max_cost is NaN.
inline std::vector<MatchPair> mutual_minima(const Eigen::Ref<const Eigen::MatrixXd>& cost,
                                            double max_cost = std::numeric_limits<double>::infinity()) {
  return detail::mutual_minima_dense(cost, max_cost);
}

/// Same as above for any Eigen dense expression of a real scalar (float matrices, blocks,
/// `a.transpose()`, ...), read in place without a copy; entries are compared as double.
template <class Derived>
std::vector<MatchPair> mutual_minima(const Eigen::MatrixBase<Derived>& cost,
                                     double max_cost = std::numeric_limits<double>::infinity()) {
  return detail::mutual_minima_dense(cost, max_cost);
}

/// Sparse mutual minima: `candidates` are (row, col, cost) in any order of an n_rows x n_cols
/// matrix whose missing entries are +inf; same rule as the dense overload. A (row, col) given
/// twice counts with its lower cost. O(n_candidates + n_rows + n_cols).
/// Throws lcec::InvalidArgument when n_rows or n_cols is negative, a candidate index is out of
/// range, or max_cost is NaN.
inline std::vector<MatchPair> mutual_minima(const std::vector<MatchPair>& candidates, int n_rows, int n_cols,
                                            double max_cost = std::numeric_limits<double>::infinity()) {
  if (n_rows < 0) throw InvalidArgument("mutual_minima: n_rows = " + std::to_string(n_rows) + " is negative");
  if (n_cols < 0) throw InvalidArgument("mutual_minima: n_cols = " + std::to_string(n_cols) + " is negative");
  detail::check_max_cost(max_cost);
  detail::Winners winners(n_rows, n_cols);
  for (std::size_t k = 0; k < candidates.size(); ++k) {
    const MatchPair& c = candidates[k];
    if (c.row < 0 || c.row >= n_rows) {
      throw InvalidArgument("mutual_minima: candidates[" + std::to_string(k) + "].row = " + std::to_string(c.row) +
                            " is outside [0, n_rows = " + std::to_string(n_rows) + ")");
    }
    if (c.col < 0 || c.col >= n_cols) {
      throw InvalidArgument("mutual_minima: candidates[" + std::to_string(k) + "].col = " + std::to_string(c.col) +
                            " is outside [0, n_cols = " + std::to_string(n_cols) + ")");
    }
    if (detail::is_candidate_cost(c.cost)) winners.offer(c.row, c.col, c.cost);
  }
  return winners.matches(max_cost);
}

namespace detail {

/// The cost `mutual_nearest_within` uses, written once: the distance computed in double from
/// the float coordinates. A brute-force oracle must use the same expression to agree on ties.
inline double point_distance(const Eigen::Vector2f& p, const Eigen::Vector2f& q) {
  const double dx = static_cast<double>(p.x()) - static_cast<double>(q.x());
  const double dy = static_cast<double>(p.y()) - static_cast<double>(q.y());
  return std::sqrt(dx * dx + dy * dy);
}

}  // namespace detail

/// Mutual nearest neighbours within `radius`: rows are the points `a`, columns the points `b`,
/// cost = `detail::point_distance` (Euclidean, in double), and only pairs with distance <=
/// radius are candidates. The result equals `mutual_minima(D, radius)` for the full distance
/// matrix D (ties included: the lower index wins). Points with a NaN or infinite coordinate
/// never match.
///
/// Implementation: a uniform grid over `b` of cell size slightly above `radius`, so every pair
/// within the radius lies in the 3 x 3 cells around a query even after rounding; one pass over
/// `a` offers every candidate to both the row and the column winners. Cells are counted in a
/// dense array when the grid is small (O(|a| + |b| + n_candidates)), else looked up in `b` sorted
/// by 64-bit cell key (O(log |b|) per query); coordinates far apart (e.g. ±1e6 with a tiny
/// radius) coarsen the cells so that cell indices stay below 2^30 and exact in double.
/// Throws lcec::InvalidArgument when radius <= 0 or NaN.
inline std::vector<MatchPair> mutual_nearest_within(const std::vector<Eigen::Vector2f>& a,
                                                    const std::vector<Eigen::Vector2f>& b, float radius) {
  if (!(radius > 0.0f)) {
    throw InvalidArgument("mutual_nearest_within: radius = " + std::to_string(radius) + " must be > 0 (and not NaN)");
  }
  const int n_a = detail::checked_int_size(static_cast<Eigen::Index>(a.size()), "a.size()");
  const int n_b = detail::checked_int_size(static_cast<Eigen::Index>(b.size()), "b.size()");
  if (n_a == 0 || n_b == 0) return {};
  const double r = static_cast<double>(radius);
  const auto finite = [](const Eigen::Vector2f& p) { return std::isfinite(p.x()) && std::isfinite(p.y()); };

  // Bounding box of every finite point of a and b; cell indices count from its corner.
  double x_min = std::numeric_limits<double>::infinity(), y_min = x_min;
  double x_max = -x_min, y_max = -x_min;
  for (const auto* set : {&a, &b}) {
    for (const auto& p : *set) {
      if (!finite(p)) continue;
      x_min = std::min(x_min, static_cast<double>(p.x()));
      x_max = std::max(x_max, static_cast<double>(p.x()));
      y_min = std::min(y_min, static_cast<double>(p.y()));
      y_max = std::max(y_max, static_cast<double>(p.y()));
    }
  }
  if (!(x_min <= x_max)) return {};  // no finite point at all

  // Cell size: radius * (1 + 2^-16) so that |dx| <= r gives cell indices at most 1 apart
  // despite the rounding of (x - x_min) / cell (relative error ~2^-52 on values < 2^30);
  // coarser when the box would need more than 2^30 cells along an axis.
  constexpr double max_cells = 1073741824.0;  // 2^30
  const double span = std::max(x_max - x_min, y_max - y_min);
  const double cell = std::max(r * (1.0 + 0x1.0p-16), span / max_cells);
  const auto cell_of = [&](double v, double v_min) {
    const double u = std::floor((v - v_min) / cell);  // in [0, 2^30] (0 when cell is +inf)
    return static_cast<std::int64_t>(std::min(std::max(u, 0.0), max_cells));
  };
  const std::int64_t nx = cell_of(x_max, x_min) + 1, ny = cell_of(y_max, y_min) + 1;

  // b sorted by cell: `order` lists b's finite points cell by cell.
  std::vector<std::int64_t> key_of_b(static_cast<std::size_t>(n_b), -1);
  std::vector<int> order;
  order.reserve(static_cast<std::size_t>(n_b));
  for (int j = 0; j < n_b; ++j) {
    const auto& p = b[static_cast<std::size_t>(j)];
    if (!finite(p)) continue;
    key_of_b[static_cast<std::size_t>(j)] = cell_of(p.y(), y_min) * nx + cell_of(p.x(), x_min);  // < 2^61
    order.push_back(j);
  }

  // Dense grid (counting sort into cell_start) when it is small, else sorted keys.
  const bool dense_grid = nx * ny <= 4 * static_cast<std::int64_t>(n_b) + 4096;
  std::vector<int> cell_start;    // dense: points of cell k are order[cell_start[k] .. cell_start[k+1])
  std::vector<std::int64_t> sorted_keys;  // sparse: key of order[t]
  if (dense_grid) {
    cell_start.assign(static_cast<std::size_t>(nx * ny + 1), 0);
    for (const int j : order) ++cell_start[static_cast<std::size_t>(key_of_b[static_cast<std::size_t>(j)] + 1)];
    for (std::size_t k = 1; k < cell_start.size(); ++k) cell_start[k] += cell_start[k - 1];
    std::vector<int> fill(cell_start.begin(), cell_start.end() - 1);
    std::vector<int> by_cell(order.size());
    for (const int j : order) by_cell[static_cast<std::size_t>(fill[static_cast<std::size_t>(key_of_b[static_cast<std::size_t>(j)])]++)] = j;
    order.swap(by_cell);
  } else {
    std::sort(order.begin(), order.end(), [&](int p, int q) {
      const auto kp = key_of_b[static_cast<std::size_t>(p)], kq = key_of_b[static_cast<std::size_t>(q)];
      return kp < kq || (kp == kq && p < q);
    });
    sorted_keys.reserve(order.size());
    for (const int j : order) sorted_keys.push_back(key_of_b[static_cast<std::size_t>(j)]);
  }

  detail::Winners winners(n_a, n_b);
  for (int i = 0; i < n_a; ++i) {
    const auto& p = a[static_cast<std::size_t>(i)];
    if (!finite(p)) continue;
    const std::int64_t cx = cell_of(p.x(), x_min), cy = cell_of(p.y(), y_min);
    const std::int64_t x_lo = std::max<std::int64_t>(cx - 1, 0), x_hi = std::min<std::int64_t>(cx + 1, nx - 1);
    for (std::int64_t y = std::max<std::int64_t>(cy - 1, 0); y <= std::min<std::int64_t>(cy + 1, ny - 1); ++y) {
      // Cells (x_lo..x_hi, y) are consecutive keys, hence one contiguous run of `order`.
      std::size_t first = 0, last = 0;
      if (dense_grid) {
        first = static_cast<std::size_t>(cell_start[static_cast<std::size_t>(y * nx + x_lo)]);
        last = static_cast<std::size_t>(cell_start[static_cast<std::size_t>(y * nx + x_hi + 1)]);
      } else {
        first = static_cast<std::size_t>(std::lower_bound(sorted_keys.begin(), sorted_keys.end(), y * nx + x_lo) -
                                         sorted_keys.begin());
        last = static_cast<std::size_t>(std::upper_bound(sorted_keys.begin() + static_cast<std::ptrdiff_t>(first),
                                                         sorted_keys.end(), y * nx + x_hi) -
                                        sorted_keys.begin());
      }
      for (std::size_t t = first; t < last; ++t) {
        const int j = order[t];
        const double d = detail::point_distance(p, b[static_cast<std::size_t>(j)]);
        if (d <= r) winners.offer(i, j, d);
      }
    }
  }
  return winners.matches(r);
}

}  // namespace lcec
