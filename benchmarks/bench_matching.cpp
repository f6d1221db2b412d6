/// \file
/// bench_matching: mutual nearest neighbours within a gate, lcec::mutual_nearest_within (a
/// uniform grid over b) against the brute force (the full distance matrix + the dense
/// lcec::mutual_minima), on corner sets shaped like DPCM's (ARCHITECTURE.md "Corner matching").
///
/// Data: n random corners a in a 1242 x 375 image; b = a + uniform noise in [-1, 1) px per
/// axis, plus 0.2 n random corners, shuffled; gate 10 px; n = 500, 2000, 5000; seed 0.
/// Times: std::chrono::steady_clock around the call alone, median over the repeats after one warm-up, single thread.
/// Columns: "brute" = build the full distance matrix + dense mutual_minima; "stored" = dense
/// mutual_minima on a prebuilt matrix; "k-d tree" = the nanoflann peer of the grid (build a
/// tree over b, one radius search per a, sparse mutual_minima on the candidates); "grid" =
/// mutual_nearest_within; ratios = brute / grid and k-d tree / grid (the grid is kept over
/// nanoflann only while that ratio is above 1).
/// Quality: number of matches, and whether both results are identical (pairs and costs).
///
/// Second section: DPCM corner matching (Eq. 6 cost + mutual minima, lcec/matching/corner_matching.hpp),
/// lcec::match_corners (one nanoflann k-d tree over the camera corners, sparse mutual minima)
/// against the brute force (lcec::corner_cost_matrix_brute_force + dense lcec::mutual_minima).
/// Data: n camera corners uniform in 1242 x 375, each with 2K = 4 polygon-like neighbour
/// vertices (angles sorted around the corner, 8-40 px away) and an 11x11 patch of a uniform
/// random grey image; n virtual corners = the camera corners (and their neighbours) moved by
/// U[-2, 2) px, shuffled, with their own patches from the same image; default options
/// (12 px radius), L(A) = 200 px; n = 500, 2000, 5000 per side; seed 0. Features are built
/// before timing. Columns: "brute" and "k-d tree" times, ratio = brute / k-d tree, matches
/// of each, and whether both results are identical (pairs and costs).
///
/// Exit status 1 when results differ or the grid misses its goal (<= 0.6 ms at n = 2000),
/// after printing everything.

#include <Eigen/Core>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <vector>

#include "lcec/core/image.hpp"
#include "lcec/core/random.hpp"
#include "lcec/detail/nanoflann_compat.hpp"
#include "lcec/matching/corner_matching.hpp"
#include "lcec/matching/mutual_minimum.hpp"

#include "bench_timing.hpp"

namespace {

using Points = std::vector<Eigen::Vector2f>;

using lcec::bench::median_ms;

Eigen::MatrixXd distance_matrix(const Points& a, const Points& b) {
  Eigen::MatrixXd d(static_cast<Eigen::Index>(a.size()), static_cast<Eigen::Index>(b.size()));
  for (std::size_t j = 0; j < b.size(); ++j)
    for (std::size_t i = 0; i < a.size(); ++i)
      d(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(j)) = lcec::detail::point_distance(a[i], b[j]);
  return d;
}

std::vector<lcec::MatchPair> brute_force(const Points& a, const Points& b, float radius) {
  return lcec::mutual_minima(distance_matrix(a, b), static_cast<double>(radius));
}

/// nanoflann dataset adaptor over 2-D float points.
struct PointCloud2f {
  const Points* points;
  std::size_t kdtree_get_point_count() const { return points->size(); }
  float kdtree_get_pt(std::size_t idx, std::size_t dim) const { return (*points)[idx][static_cast<Eigen::Index>(dim)]; }
  template <class BBox>
  bool kdtree_get_bbox(BBox&) const {
    return false;
  }
};

/// The k-d tree peer of mutual_nearest_within: the candidates within the radius from one
/// nanoflann tree over b (built per call, as the grid is), then the same mutual-minimum rule.
std::vector<lcec::MatchPair> kd_tree(const Points& a, const Points& b, float radius) {
  const PointCloud2f cloud{&b};
  const lcec::detail::KdTree2f<PointCloud2f> tree(2, cloud, nanoflann::KDTreeSingleIndexAdaptorParams(10));
  // Squared radius, widened past float rounding; the exact distance test below decides.
  const double gather = static_cast<double>(radius) * static_cast<double>(radius) * (1.0 + 1e-4);
  const auto params = lcec::detail::unsorted_radius_search();
  lcec::detail::RadiusHits found;
  std::vector<lcec::MatchPair> candidates;
  for (std::size_t i = 0; i < a.size(); ++i) {
    tree.radiusSearch(a[i].data(), gather, found, params);
    for (const auto& hit : found) {
      const double d = lcec::detail::point_distance(a[i], b[hit.first]);
      if (d <= static_cast<double>(radius)) candidates.push_back({static_cast<int>(i), static_cast<int>(hit.first), d});
    }
  }
  return lcec::mutual_minima(candidates, static_cast<int>(a.size()), static_cast<int>(b.size()), static_cast<double>(radius));
}

bool same(const std::vector<lcec::MatchPair>& x, const std::vector<lcec::MatchPair>& y) {
  if (x.size() != y.size()) return false;
  for (std::size_t k = 0; k < x.size(); ++k)
    if (x[k].row != y[k].row || x[k].col != y[k].col || x[k].cost != y[k].cost) return false;
  return true;
}

/// Corner cost + mutual minima: k-d tree path vs dense brute force. Returns true when every
/// size gives identical results.
bool bench_corner_matching() {
  constexpr int kWidth = 1242, kHeight = 375;
  constexpr double kLengthScale = 200.0;
  const lcec::CornerMatchOptions options;  // 12 px radius, 11x11 patches
  lcec::Random image_rng(0);
  lcec::Image<float> image(kWidth, kHeight);
  for (int y = 0; y < kHeight; ++y)
    for (int x = 0; x < kWidth; ++x) image(x, y) = static_cast<float>(image_rng.uniform(0.0, 255.0));

  std::printf("\nbench_matching: corner cost (Eq. 6) + mutual minima, %dx%d, 2K = 4 neighbours, %dx%d patches, radius %g px\n", kWidth,
              kHeight, options.patch_size, options.patch_size, options.search_radius_px);
  std::printf("%6s | %11s %13s | %7s | %8s %8s %6s | %10s\n", "n", "brute [ms]", "k-d tree [ms]", "ratio", "matches", "(brute)", "equal",
              "candidates");
  bool all_equal = true;
  for (const int n : {500, 2000, 5000}) {
    lcec::Random rng(0);
    std::vector<lcec::Corner> camera, virt;
    for (int k = 0; k < n; ++k) {
      lcec::Corner c;
      c.point = Eigen::Vector2f(static_cast<float>(rng.uniform(0.0, kWidth)), static_cast<float>(rng.uniform(0.0, kHeight)));
      double angles[4];
      for (double& a : angles) a = rng.uniform(0.0, 6.283185307179586);
      std::sort(angles, angles + 4);
      for (const double a : angles) {
        const double r = rng.uniform(8.0, 40.0);
        c.neighbours.push_back(c.point + Eigen::Vector2f(static_cast<float>(r * std::cos(a)), static_cast<float>(r * std::sin(a))));
      }
      c.mask = k / 8;
      camera.push_back(c);
    }
    const auto jitter = [&] { return Eigen::Vector2f(static_cast<float>(rng.uniform(-2.0, 2.0)), static_cast<float>(rng.uniform(-2.0, 2.0))); };
    for (const lcec::Corner& c : camera) {
      lcec::Corner v = c;
      v.point += jitter();
      for (auto& e : v.neighbours) e += jitter();
      virt.push_back(v);
    }
    for (std::size_t k = virt.size(); k > 1; --k) std::swap(virt[k - 1], virt[rng.below(static_cast<std::uint32_t>(k))]);
    const auto camera_f = lcec::corner_features(camera, image, options.patch_size);
    const auto virtual_f = lcec::corner_features(virt, image, options.patch_size);

    std::vector<lcec::MatchPair> slow, fast;
    const int slow_repeats = n <= 2000 ? 11 : 5;
    const double t_slow = median_ms(slow_repeats, [&] {
      slow = lcec::mutual_minima(lcec::corner_cost_matrix_brute_force(virtual_f, camera_f, kLengthScale, options), options.max_cost);
    });
    const double t_fast = median_ms(51, [&] { fast = lcec::match_corners(virtual_f, camera_f, kLengthScale, options); });
    const std::size_t n_candidates = lcec::corner_candidates(virtual_f, camera_f, kLengthScale, options).size();
    const bool equal = same(slow, fast);
    all_equal = all_equal && equal;
    std::printf("%6d | %11.3f %13.3f | %6.1fx | %8zu %8zu %6s | %10zu\n", n, t_slow, t_fast, t_slow / t_fast, fast.size(), slow.size(),
                equal ? "yes" : "NO", n_candidates);
  }
  return all_equal;
}

}  // namespace

int main() {
  constexpr float kGate = 10.0f;
  constexpr double kWidth = 1242.0, kHeight = 375.0;
  std::printf("bench_matching: mutual nearest neighbours, %gx%g image, b = a + U[-1,1) px + 20%% random, gate %g px\n",
              kWidth, kHeight, static_cast<double>(kGate));
  std::printf("%6s %6s | %11s %11s %13s %11s | %8s %8s %6s | %7s %9s\n", "n_a", "n_b", "brute [ms]", "stored [ms]", "k-d tree [ms]",
              "grid [ms]", "matches", "(brute)", "equal", "ratio", "tree/grid");
  bool all_equal = true;
  double t_goal = 0;  // the grid at n = 2000 (b: 2400 points)
  for (const int n : {500, 2000, 5000}) {
    lcec::Random rng(0);
    Points a, b;
    for (int k = 0; k < n; ++k)
      a.emplace_back(static_cast<float>(rng.uniform(0.0, kWidth)), static_cast<float>(rng.uniform(0.0, kHeight)));
    for (const auto& p : a)
      b.emplace_back(p + Eigen::Vector2f(static_cast<float>(rng.uniform(-1.0, 1.0)), static_cast<float>(rng.uniform(-1.0, 1.0))));
    for (int k = 0; k < n / 5; ++k)
      b.emplace_back(static_cast<float>(rng.uniform(0.0, kWidth)), static_cast<float>(rng.uniform(0.0, kHeight)));
    for (std::size_t k = b.size(); k > 1; --k) std::swap(b[k - 1], b[rng.below(static_cast<std::uint32_t>(k))]);

    std::vector<lcec::MatchPair> slow, fast;
    const int slow_repeats = n <= 2000 ? 21 : 5;
    const double t_slow = median_ms(slow_repeats, [&] { slow = brute_force(a, b, kGate); });
    const Eigen::MatrixXd stored = distance_matrix(a, b);
    std::vector<lcec::MatchPair> from_stored;
    const double t_stored =
        median_ms(slow_repeats, [&] { from_stored = lcec::mutual_minima(stored, static_cast<double>(kGate)); });
    std::vector<lcec::MatchPair> from_tree;
    const double t_tree = median_ms(201, [&] { from_tree = kd_tree(a, b, kGate); });
    const double t_fast = median_ms(201, [&] { fast = lcec::mutual_nearest_within(a, b, kGate); });
    const bool equal = same(slow, fast) && same(from_stored, fast) && same(from_tree, fast);
    all_equal = all_equal && equal;
    if (n == 2000) t_goal = t_fast;
    std::printf("%6d %6zu | %11.3f %11.3f %13.3f %11.3f | %8zu %8zu %6s | %6.1fx %8.1fx\n", n, b.size(), t_slow, t_stored, t_tree, t_fast,
                fast.size(), slow.size(), equal ? "yes" : "NO", t_slow / t_fast, t_tree / t_fast);
  }
  const bool goal_met = t_goal <= 0.6;
  std::printf("goal: grid <= 0.6 ms at 2000 x 2400 (issue: stored matrix 6.6 ms, nanoflann 0.6 ms, grid 0.2 ms): %s (%.3f ms)\n",
              goal_met ? "MET" : "NOT MET", t_goal);
  const bool corners_equal = bench_corner_matching();
  if (!all_equal || !corners_equal) std::printf("FAILED: a fast path and its brute force differ\n");
  if (!goal_met) std::printf("missed goal: grid <= 0.6 ms at 2000 x 2400\n");
  return all_equal && corners_equal && goal_met ? 0 : 1;
}
