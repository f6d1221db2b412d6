// Corner matching (lcec/matching/corner_matching.hpp): each term of Eq. (6) on hand-computed
// corners, the k-d tree candidates against the brute-force twin (same pairs, costs to 1e-12),
// match_corners against mutual_minima of the dense matrix, the C3M mask restriction, the
// index-map trace and the input checks.

#include <Eigen/Core>
#include <cmath>
#include <cstdint>
#include <doctest/doctest.h>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

#include "lcec/core/error.hpp"
#include "lcec/core/image.hpp"
#include "lcec/core/random.hpp"
#include "lcec/matching/corner_matching.hpp"
#include "lcec/matching/mutual_minimum.hpp"
#include "lcec/segmentation/mask.hpp"
#include "lcec/segmentation/patch.hpp"
#include "test_helpers.hpp"

namespace {

using lcec::CornerFeature;
using lcec::CornerMatchOptions;
using lcec::MatchPair;
using lcec::test::contains;
using lcec::test::message_of;
using V2 = Eigen::Vector2f;
constexpr double kInf = std::numeric_limits<double>::infinity();

std::uint64_t seed_of(const char* name) {
  std::uint64_t h = 1469598103934665603ULL;
  for (const char* c = name; *c != '\0'; ++c) h = (h ^ static_cast<unsigned char>(*c)) * 1099511628211ULL;
  return h;
}

CornerFeature feature(V2 point, std::vector<V2> neighbours = {}, int mask = -1) {
  CornerFeature f;
  f.corner.point = point;
  f.corner.neighbours = std::move(neighbours);
  f.corner.mask = mask;
  return f;
}

/// Neighbours at `point + offsets[k]`.
std::vector<V2> around(V2 point, const std::vector<V2>& offsets) {
  std::vector<V2> out;
  for (const V2& o : offsets) out.push_back(point + o);
  return out;
}

lcec::Image<float> random_image(lcec::Random& rng, int w, int h) {
  lcec::Image<float> img(w, h);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) img(x, y) = static_cast<float>(rng.uniform(0.0, 255.0));
  return img;
}

/// Random corners in [0, w) x [0, h) with 4 neighbours each (some with none), masks in
/// [0, n_masks), patches from `image`.
std::vector<CornerFeature> random_features(lcec::Random& rng, int n, double w, double h, const lcec::Image<float>& image, int n_masks = 5) {
  std::vector<lcec::Corner> corners;
  for (int k = 0; k < n; ++k) {
    lcec::Corner c;
    c.point = V2(static_cast<float>(rng.uniform(0.0, w)), static_cast<float>(rng.uniform(0.0, h)));
    if (rng.below(8) != 0) {
      for (int e = 0; e < 4; ++e) {
        c.neighbours.push_back(c.point + V2(static_cast<float>(rng.uniform(-20.0, 20.0)), static_cast<float>(rng.uniform(-20.0, 20.0))));
      }
    }
    c.mask = static_cast<int>(rng.below(static_cast<std::uint32_t>(n_masks)));
    corners.push_back(c);
  }
  return lcec::corner_features(corners, image, 11);
}

/// The finite entries of the brute-force matrix, row-major: what corner_candidates must return.
std::vector<MatchPair> finite_entries(const Eigen::MatrixXd& m) {
  std::vector<MatchPair> out;
  for (int i = 0; i < m.rows(); ++i)
    for (int j = 0; j < m.cols(); ++j)
      if (m(i, j) != kInf) out.push_back(MatchPair{i, j, m(i, j)});
  return out;
}

std::string describe(const std::vector<MatchPair>& m) {
  std::ostringstream out;
  for (std::size_t k = 0; k < m.size() && k < 40; ++k) out << "(" << m[k].row << "," << m[k].col << "," << m[k].cost << ") ";
  if (m.size() > 40) out << "... (" << m.size() << " in all)";
  return out.str();
}

/// Same pairs in the same order, costs within `tol`.
bool same(const std::vector<MatchPair>& x, const std::vector<MatchPair>& y, double tol) {
  if (x.size() != y.size()) return false;
  for (std::size_t k = 0; k < x.size(); ++k) {
    if (x[k].row != y[k].row || x[k].col != y[k].col || !(std::abs(x[k].cost - y[k].cost) <= tol)) return false;
  }
  return true;
}

#define CHECK_SAME(x, y, tol) CHECK_MESSAGE(same((x), (y), (tol)), describe(x) << "\nvs\n" << describe(y))

void check_candidates_vs_brute(const std::vector<CornerFeature>& v, const std::vector<CornerFeature>& c, double L,
                               const CornerMatchOptions& o, const std::vector<int>* map = nullptr) {
  CAPTURE(v.size());
  CAPTURE(c.size());
  CAPTURE(o.search_radius_px);
  const auto fast = lcec::corner_candidates(v, c, L, o, map);
  const Eigen::MatrixXd dense = lcec::corner_cost_matrix_brute_force(v, c, L, o, map);
  CHECK(dense.rows() == static_cast<Eigen::Index>(v.size()));
  CHECK(dense.cols() == static_cast<Eigen::Index>(c.size()));
  CHECK_SAME(fast, finite_entries(dense), 1e-12);
  // match_corners = mutual minima of the dense twin (tie rule included), exactly.
  CHECK_SAME(lcec::match_corners(v, c, L, o, map), lcec::mutual_minima(dense, o.max_cost), 0.0);
}

/// Integer-grid corners (no neighbours, no patches): costs depend on the distance only, so
/// exact-radius distances and equal costs abound.
std::vector<CornerFeature> grid_features(int x0, int y0, int nx, int ny, int step) {
  std::vector<CornerFeature> out;
  for (int y = 0; y < ny; ++y)
    for (int x = 0; x < nx; ++x) out.push_back(feature(V2(static_cast<float>(x0 + x * step), static_cast<float>(y0 + y * step))));
  return out;
}

}  // namespace

TEST_CASE("Pathway names and option defaults") {
  CHECK(std::string(lcec::to_string(lcec::Pathway::textural)) == "textural");
  CHECK(std::string(lcec::to_string(lcec::Pathway::spatial)) == "spatial");
  const CornerMatchOptions o;
  CHECK_NOTHROW(o.validate());
  CHECK(o.beta_s == 1.0);
  CHECK(o.beta_t == 0.5);
  CHECK(o.patch_size == 11);
  CHECK(o.search_radius_px == 12.0);
  CHECK(o.max_cost == kInf);
  CHECK(o.neighbouring_masks);
}

TEST_CASE("distance term: 1 - exp(-d^2 / L) (minus sign), no neighbours, missing patches") {
  CornerMatchOptions o;
  // |c_hat - c| = 5, L = 50: 1 - exp(-0.5) = 0.3934693402873666.
  const auto t = lcec::corner_cost_terms(feature(V2(0, 0)), feature(V2(3, 4)), 50.0, o);
  CHECK(t.distance == doctest::Approx(0.3934693402873666).epsilon(1e-14));
  CHECK(t.neighbours == 0.0);
  CHECK(t.structural == doctest::Approx(0.3934693402873666).epsilon(1e-14));
  CHECK(t.textural == 1.0);  // missing_patch_cost
  CHECK(t.total == doctest::Approx(0.3934693402873666 + 0.5).epsilon(1e-14));
  // Same point: 0; far apart: -> 1 (bounded, unlike the printed exp(+...)).
  CHECK(lcec::corner_cost_terms(feature(V2(7, 7)), feature(V2(7, 7)), 10.0, o).distance == 0.0);
  const double far = lcec::corner_cost_terms(feature(V2(0, 0)), feature(V2(1000, 0)), 10.0, o).distance;
  CHECK(far <= 1.0);
  CHECK(far > 0.999999);
  // beta weights.
  o.beta_s = 2.0;
  o.beta_t = 0.25;
  o.missing_patch_cost = 0.8;
  const auto u = lcec::corner_cost_terms(feature(V2(0, 0)), feature(V2(3, 4)), 50.0, o);
  CHECK(u.textural == 0.8);
  CHECK(u.total == doctest::Approx(2.0 * 0.3934693402873666 + 0.25 * 0.8).epsilon(1e-14));
}

TEST_CASE("S and H on hand-picked neighbour vertices (supplement Eq. 13-14)") {
  SUBCASE("2 neighbours: the mirror pairing wins for e_0, the same side for e_1") {
    // Virtual offsets a0 = (0,-10), a1 = (10,0); camera offsets b0 = (10,0), b1 = (0,-5).
    // H0 = min(S(a0,b0) = |(-10,-10)|/10 = 1.414, S(a0,b1) = |(0,-5)|/10 = 0.5) = 0.5
    // H1 = min(S(a1,b1) = |(10,5)|/10 = 1.118, S(a1,b0) = 0) = 0.
    const V2 cv(10, 10), cc(0, 0);
    const auto v = feature(cv, around(cv, {V2(0, -10), V2(10, 0)}));
    const auto c = feature(cc, around(cc, {V2(10, 0), V2(0, -5)}));
    CHECK(lcec::detail::struct_similarity(v.corner.neighbours[0], cv, c.corner.neighbours[0], cc, 1.0) ==
          doctest::Approx(std::sqrt(2.0)).epsilon(1e-14));
    CHECK(lcec::detail::struct_similarity(v.corner.neighbours[0], cv, c.corner.neighbours[1], cc, 1.0) ==
          doctest::Approx(0.5).epsilon(1e-14));
    CHECK(lcec::detail::struct_similarity(v.corner.neighbours[1], cv, c.corner.neighbours[1], cc, 1.0) ==
          doctest::Approx(std::sqrt(125.0) / 10.0).epsilon(1e-14));
    CornerMatchOptions o;
    CHECK(lcec::corner_cost_terms(v, c, 100.0, o).neighbours == doctest::Approx(0.5).epsilon(1e-14));
    o.w = 2.0;  // S scales with w
    const auto t = lcec::corner_cost_terms(v, c, 100.0, o);
    CHECK(t.neighbours == doctest::Approx(1.0).epsilon(1e-14));
    CHECK(t.structural == doctest::Approx(t.distance + 1.0).epsilon(1e-14));
  }
  SUBCASE("4 neighbours: only e_k and e_{2K-1-k} are compared") {
    const V2 cv(50, 50), cc(52, 49);
    const std::vector<V2> a{V2(1, 0), V2(0, 1), V2(-1, 0), V2(0, -1)};
    const auto v = feature(cv, around(cv, a));
    const CornerMatchOptions o;
    // Identical offsets: 0 (same side); reversed offsets: 0 (mirror).
    CHECK(lcec::corner_cost_terms(v, feature(cc, around(cc, a)), 10.0, o).neighbours == doctest::Approx(0.0).epsilon(1e-14));
    const std::vector<V2> reversed{a[3], a[2], a[1], a[0]};
    CHECK(lcec::corner_cost_terms(v, feature(cc, around(cc, reversed)), 10.0, o).neighbours == doctest::Approx(0.0).epsilon(1e-14));
    // b0 = 2 a0: H0 = min(|(-1,0)|/2, |(1,0)-(0,-1)|/1) = 0.5, the other H_k = 0.
    CHECK(lcec::corner_cost_terms(v, feature(cc, around(cc, {V2(2, 0), a[1], a[2], a[3]})), 10.0, o).neighbours ==
          doctest::Approx(0.5).epsilon(1e-14));
    // Rotated by one: b1 = a0 would give 0 but is not compared with a0; every
    // H_k = min(sqrt(2), 2) = sqrt(2), sum 4 sqrt(2).
    const std::vector<V2> rotated{V2(0, 1), V2(1, 0), V2(0, -1), V2(-1, 0)};
    CHECK(lcec::corner_cost_terms(v, feature(cc, around(cc, rotated)), 10.0, o).neighbours ==
          doctest::Approx(4.0 * std::sqrt(2.0)).epsilon(1e-14));
  }
  SUBCASE("S is 0 when both offsets are 0") {
    const V2 cv(5, 5), cc(8, 8);
    CHECK(lcec::detail::struct_similarity(cv, cv, cc, cc, 1.0) == 0.0);
    const auto t = lcec::corner_cost_terms(feature(cv, {cv, cv}), feature(cc, {cc, cc}), 10.0, CornerMatchOptions{});
    CHECK(t.neighbours == 0.0);
    // One zero offset, one not: |a| / |a| = 1 (times w).
    CHECK(lcec::detail::struct_similarity(cv + V2(3, 4), cv, cc, cc, 1.0) == doctest::Approx(1.0).epsilon(1e-14));
  }
}

TEST_CASE("missing-neighbour rule") {
  CornerMatchOptions o;
  o.missing_neighbour_cost = 0.5;
  o.w = 3.0;
  const V2 p(10, 10);
  const auto with4 = feature(p, around(p, {V2(1, 0), V2(0, 1), V2(-1, 0), V2(0, -1)}));
  const auto none = feature(p);
  // 2K = 4 neighbours on the side that has them: 4 * 0.5 * 3 = 6.
  CHECK(lcec::corner_cost_terms(with4, none, 10.0, o).neighbours == doctest::Approx(6.0).epsilon(1e-14));
  CHECK(lcec::corner_cost_terms(none, with4, 10.0, o).neighbours == doctest::Approx(6.0).epsilon(1e-14));
  CHECK(lcec::corner_cost_terms(none, none, 10.0, o).neighbours == 0.0);
  // Different non-zero counts: an error naming the inputs.
  const auto with2 = feature(p, around(p, {V2(1, 0), V2(0, 1)}));
  const std::string m = message_of<lcec::InvalidArgument>([&] { lcec::corner_cost_terms(with4, with2, 10.0, o); });
  CHECK(contains(m, "camera_corner"));
  CHECK(contains(m, "neighbour"));
}

TEST_CASE("textural term = patch_mad of the normalised patches; missing / flat patch rule") {
  lcec::Random rng(seed_of("textural"));
  const lcec::Image<float> img = random_image(rng, 60, 40);
  lcec::Corner a, b, border;
  a.point = V2(20.2f, 15.0f);
  b.point = V2(33.0f, 21.7f);
  border.point = V2(3.0f, 20.0f);  // an 11x11 patch leaves the image
  const auto f = lcec::corner_features({a, b, border}, img, 11);
  REQUIRE(f.size() == 3);
  REQUIRE(f[0].patch.size() == 121);
  REQUIRE(f[1].patch.size() == 121);
  CHECK(f[2].patch.empty());
  std::vector<float> expected;
  REQUIRE(lcec::normalised_patch(img, a.point, 11, expected));
  CHECK(f[0].patch == expected);
  CornerMatchOptions o;
  const auto t = lcec::corner_cost_terms(f[0], f[1], 30.0, o);
  CHECK(t.textural == static_cast<double>(lcec::patch_mad(f[0].patch, f[1].patch)));
  CHECK(t.textural > 0.1);
  CHECK(t.total == doctest::Approx(o.beta_s * t.structural + o.beta_t * t.textural).epsilon(1e-14));
  CHECK(lcec::corner_cost_terms(f[0], f[0], 30.0, o).textural == 0.0);
  o.missing_patch_cost = 0.7;
  CHECK(lcec::corner_cost_terms(f[0], f[2], 30.0, o).textural == 0.7);
  CHECK(lcec::corner_cost_terms(f[2], f[1], 30.0, o).textural == 0.7);
  // Flat image: the patch exists but has no texture -> none.
  const lcec::Image<float> flat(60, 40, 1, 5.0f);
  const auto g = lcec::corner_features({a}, flat, 11);
  CHECK(g[0].patch.empty());
  CHECK(lcec::corner_cost_terms(g[0], f[1], 30.0, o).textural == 0.7);
}

TEST_CASE("corner_candidates equals the brute-force radius set on random corners") {
  lcec::Random rng(seed_of("candidates random"));
  const lcec::Image<float> img = random_image(rng, 200, 120);
  CornerMatchOptions o;
  for (const int n_v : {0, 1, 50, 2000}) {
    for (const int n_c : {0, 1, 50, 2000}) {
      const auto v = random_features(rng, n_v, 200.0, 120.0, img);
      const auto c = random_features(rng, n_c, 200.0, 120.0, img);
      check_candidates_vs_brute(v, c, 150.0, o);
    }
  }
  // Another radius and large coordinates (float spacing ~1e-3 px at 1e4).
  o.search_radius_px = 3.5;
  const auto v = random_features(rng, 500, 100.0, 100.0, img);
  auto c = random_features(rng, 500, 100.0, 100.0, img);
  check_candidates_vs_brute(v, c, 150.0, o);
  auto vb = v, cb = c;
  for (auto& f : vb) f.corner.point += V2(10000.0f, 10000.0f);
  for (auto& f : cb) f.corner.point += V2(10000.0f, 10000.0f);
  check_candidates_vs_brute(vb, cb, 150.0, o);
}

TEST_CASE("corner_candidates equals the brute force on integer grids with exact-radius distances") {
  CornerMatchOptions o;
  for (const double radius : {5.0, 12.0, 13.0, 1.0}) {
    o.search_radius_px = radius;
    // Offset grids: 3-4-5 and 5-12-13 triangles put many pairs exactly on the radius.
    const auto v = grid_features(0, 0, 25, 20, 1);
    const auto c = grid_features(3, 4, 12, 10, 2);
    check_candidates_vs_brute(v, c, 40.0, o);
    // Exactly-on-the-radius pairs are kept (inclusive bound).
    const auto cand = lcec::corner_candidates(v, c, 40.0, o);
    bool on_radius = false;
    for (const auto& p : cand) {
      const double d = (v[static_cast<std::size_t>(p.row)].corner.point - c[static_cast<std::size_t>(p.col)].corner.point).cast<double>().norm();
      CHECK(d <= radius);
      on_radius = on_radius || d == radius;
    }
    CHECK(on_radius);
    // Far from the origin, where float distances round.
    check_candidates_vs_brute(grid_features(20000, 30000, 25, 20, 1), grid_features(20003, 30004, 12, 10, 2), 40.0, o);
  }
}

TEST_CASE("match_corners equals mutual_minima of the brute-force matrix (random, tie-heavy, max_cost)") {
  lcec::Random rng(seed_of("match_corners"));
  const lcec::Image<float> img = random_image(rng, 300, 200);
  CornerMatchOptions o;
  for (int trial = 0; trial < 20; ++trial) {
    const auto v = random_features(rng, 1 + static_cast<int>(rng.below(300)), 300.0, 200.0, img);
    const auto c = random_features(rng, 1 + static_cast<int>(rng.below(300)), 300.0, 200.0, img);
    o.max_cost = trial % 2 == 0 ? kInf : 1.2;
    check_candidates_vs_brute(v, c, 200.0, o);
    if (o.max_cost == kInf) CHECK(!lcec::match_corners(v, c, 200.0, o).empty());
  }
  // Tie-heavy: costs depend on integer-grid distances only, so equal costs abound.
  o.max_cost = kInf;
  o.search_radius_px = 3.0;
  const auto v = grid_features(0, 0, 15, 15, 1);
  const auto c = grid_features(0, 0, 8, 8, 2);
  check_candidates_vs_brute(v, c, 10.0, o);
  auto shifted = grid_features(1, 1, 8, 8, 2);  // every virtual corner off the grid ties 4 ways
  check_candidates_vs_brute(v, shifted, 10.0, o);
  const auto m = lcec::match_corners(v, c, 10.0, o);
  CHECK(m.size() == c.size());  // each camera grid point wins its coincident virtual point (cost 0 + missing patch)
  o.max_cost = 0.5;             // inclusive: total = 0 + 0.5 * missing_patch_cost = 0.5
  CHECK(lcec::match_corners(v, c, 10.0, o).size() == c.size());
  o.max_cost = 0.4999;
  CHECK(lcec::match_corners(v, c, 10.0, o).empty());
}

TEST_CASE("C3M restriction keeps only candidates of the matched camera mask") {
  lcec::Random rng(seed_of("C3M"));
  const lcec::Image<float> img = random_image(rng, 120, 80);
  const auto v = random_features(rng, 300, 120.0, 80.0, img, 4);
  const auto c = random_features(rng, 300, 120.0, 80.0, img, 5);
  const std::vector<int> camera_mask_of{2, -1, 0, 4};
  CornerMatchOptions o;
  o.neighbouring_masks = false;
  const auto all = lcec::corner_candidates(v, c, 100.0, CornerMatchOptions{});
  const auto restricted = lcec::corner_candidates(v, c, 100.0, o, &camera_mask_of);
  REQUIRE(!restricted.empty());
  std::size_t expected = 0;
  for (const auto& p : all) {
    if (camera_mask_of[static_cast<std::size_t>(v[static_cast<std::size_t>(p.row)].corner.mask)] ==
        c[static_cast<std::size_t>(p.col)].corner.mask)
      ++expected;
  }
  CHECK(restricted.size() == expected);
  std::size_t k = 0;
  for (const auto& p : restricted) {
    const int vm = v[static_cast<std::size_t>(p.row)].corner.mask;
    CHECK(vm != 1);  // maps to -1: no candidates
    CHECK(c[static_cast<std::size_t>(p.col)].corner.mask == camera_mask_of[static_cast<std::size_t>(vm)]);
    while (k < all.size() && (all[k].row != p.row || all[k].col != p.col)) ++k;  // a subsequence of the unrestricted set
    REQUIRE(k < all.size());
    CHECK(all[k].cost == p.cost);
  }
  check_candidates_vs_brute(v, c, 100.0, o, &camera_mask_of);
  // DPCM (neighbouring_masks = true) ignores the map; so does C3M without one.
  CHECK_SAME(lcec::corner_candidates(v, c, 100.0, CornerMatchOptions{}, &camera_mask_of), all, 0.0);
  CHECK_SAME(lcec::corner_candidates(v, c, 100.0, o, nullptr), all, 0.0);
  // A virtual corner without a mask has no candidates under C3M; a mask beyond the map throws.
  auto v2 = v;
  v2[0].corner.mask = -1;
  for (const auto& p : lcec::corner_candidates(v2, c, 100.0, o, &camera_mask_of)) CHECK(p.row != 0);
  v2[0].corner.mask = 4;
  const std::string m = message_of<lcec::InvalidArgument>([&] { lcec::corner_candidates(v2, c, 100.0, o, &camera_mask_of); });
  CHECK(contains(m, "virtual_corners[0].corner.mask"));
  CHECK(contains(m, "camera_mask_of"));
}

TEST_CASE("trace_to_lidar_point") {
  lcec::Image<std::int32_t> index(10, 10, 1, -1);
  SUBCASE("exact pixel, rounded") {
    index(4, 5) = 7;
    index(5, 5) = 8;
    CHECK(lcec::trace_to_lidar_point(index, V2(4.2f, 4.8f), 2.0) == 7);
    CHECK(lcec::trace_to_lidar_point(index, V2(4.5f, 5.0f), 2.0) == 8);  // 4.5 rounds up
    CHECK(lcec::trace_to_lidar_point(index, V2(4.0f, 5.0f), 0.0) == 7);  // radius 0: the pixel only
  }
  SUBCASE("nearest within the radius, inclusive") {
    index(7, 5) = 3;  // distance 3 from (4, 5)
    index(4, 9) = 4;  // distance 4
    CHECK(lcec::trace_to_lidar_point(index, V2(4, 5), 2.9) == -1);
    CHECK(lcec::trace_to_lidar_point(index, V2(4, 5), 3.0) == 3);
    index(5, 6) = 12;  // distance sqrt(2)
    CHECK(lcec::trace_to_lidar_point(index, V2(4, 5), 3.0) == 12);
    CHECK(lcec::trace_to_lidar_point(index, V2(4, 5), 1.4) == -1);
  }
  SUBCASE("ties: lower row, then lower column") {
    index(6, 5) = 3;   // (+2, 0)
    index(4, 7) = 9;   // (0, +2)
    CHECK(lcec::trace_to_lidar_point(index, V2(4, 5), 2.0) == 3);   // row 5 < row 7
    index(2, 5) = 11;  // (-2, 0): same row, lower column
    CHECK(lcec::trace_to_lidar_point(index, V2(4, 5), 2.0) == 11);
    index(4, 3) = 13;  // (0, -2): lowest row
    CHECK(lcec::trace_to_lidar_point(index, V2(4, 5), 2.0) == 13);
  }
  SUBCASE("mask restriction") {
    index(5, 5) = 1;  // nearer, outside the mask
    index(6, 5) = 2;  // inside the mask
    index(4, 5) = 0;  // the pixel itself, outside the mask
    const lcec::Mask mask = lcec::mask_from_predicate(10, 10, [](int x, int y) { return x >= 6 && y >= 4 && y <= 6; });
    CHECK(lcec::trace_to_lidar_point(index, V2(4, 5), 2.0) == 0);
    CHECK(lcec::trace_to_lidar_point(index, V2(4, 5), 2.0, &mask) == 2);
    CHECK(lcec::trace_to_lidar_point(index, V2(4, 5), 1.5, &mask) == -1);
    // Mask with a hole: its box contains (7, 5) but that bit is 0.
    const lcec::Mask holed = lcec::mask_from_predicate(10, 10, [](int x, int y) { return x >= 6 && x <= 8 && y == 5 && x != 7; });
    index(7, 5) = 5;
    CHECK(lcec::trace_to_lidar_point(index, V2(7, 5), 1.0) == 5);
    CHECK(lcec::trace_to_lidar_point(index, V2(7, 5), 1.0, &holed) == 2);
  }
  SUBCASE("nothing within the radius, outside the image, non-finite") {
    CHECK(lcec::trace_to_lidar_point(index, V2(4, 5), 2.0) == -1);
    index(0, 0) = 6;
    CHECK(lcec::trace_to_lidar_point(index, V2(-1.0f, 0.0f), 1.0) == 6);  // off the image, a valid pixel within reach
    CHECK(lcec::trace_to_lidar_point(index, V2(-5.0f, 0.0f), 2.0) == -1);
    CHECK(lcec::trace_to_lidar_point(index, V2(1e30f, 0.0f), 2.0) == -1);
    const float nan = std::numeric_limits<float>::quiet_NaN(), inf = std::numeric_limits<float>::infinity();
    CHECK(lcec::trace_to_lidar_point(index, V2(nan, 0.0f), 2.0) == -1);
    CHECK(lcec::trace_to_lidar_point(index, V2(0.0f, inf), 2.0) == -1);
    CHECK(contains(message_of<lcec::InvalidArgument>([&] { lcec::trace_to_lidar_point(index, V2(0, 0), std::nan("")); }), "radius"));
    CHECK(contains(message_of<lcec::InvalidArgument>([&] { lcec::trace_to_lidar_point(index, V2(0, 0), -1.0); }), "radius"));
  }
}

TEST_CASE("bad input throws InvalidArgument naming it") {
  const std::vector<CornerFeature> v{feature(V2(1, 1)), feature(V2(2, 2))};
  const std::vector<CornerFeature> c{feature(V2(1, 2))};
  const CornerMatchOptions o;
  const float nan = std::numeric_limits<float>::quiet_NaN();
  auto bad_v = v;
  bad_v[1].corner.point.x() = nan;
  for (const auto& m : {message_of<lcec::InvalidArgument>([&] { lcec::corner_candidates(bad_v, c, 10.0, o); }),
                        message_of<lcec::InvalidArgument>([&] { lcec::corner_cost_matrix_brute_force(bad_v, c, 10.0, o); }),
                        message_of<lcec::InvalidArgument>([&] { lcec::match_corners(bad_v, c, 10.0, o); })}) {
    CHECK(contains(m, "virtual_corners[1]"));
  }
  auto bad_c = c;
  bad_c[0].corner.point.y() = std::numeric_limits<float>::infinity();
  CHECK(contains(message_of<lcec::InvalidArgument>([&] { lcec::corner_candidates(v, bad_c, 10.0, o); }), "camera_corners[0]"));
  bad_c = c;
  bad_c[0].corner.neighbours = {V2(0, 0), V2(nan, 0)};
  CHECK(contains(message_of<lcec::InvalidArgument>([&] { lcec::corner_candidates(v, bad_c, 10.0, o); }),
                 "camera_corners[0].corner.neighbours[1]"));
  CHECK(contains(message_of<lcec::InvalidArgument>([&] { lcec::corner_cost_terms(bad_v[1], c[0], 10.0, o); }), "virtual_corner"));
  CHECK(contains(message_of<lcec::InvalidArgument>([&] { lcec::corner_features({bad_v[1].corner}, lcec::Image<float>(5, 5), 3); }),
                 "corners[0]"));
  // length_scale
  for (const double L : {0.0, -1.0, std::nan(""), kInf}) {
    CAPTURE(L);
    CHECK(contains(message_of<lcec::InvalidArgument>([&] { lcec::corner_candidates(v, c, L, o); }), "length_scale"));
    CHECK(contains(message_of<lcec::InvalidArgument>([&] { lcec::corner_cost_terms(v[0], c[0], L, o); }), "length_scale"));
  }
  // patch_size and other options
  CornerMatchOptions even;
  even.patch_size = 10;
  CHECK(contains(message_of<lcec::InvalidArgument>([&] { even.validate(); }), "patch_size"));
  CHECK(contains(message_of<lcec::InvalidArgument>([&] { lcec::match_corners(v, c, 10.0, even); }), "patch_size"));
  CHECK(contains(message_of<lcec::InvalidArgument>([&] { lcec::corner_features({}, lcec::Image<float>(5, 5), 4); }), "patch_size"));
  CHECK(contains(message_of<lcec::InvalidArgument>([&] { lcec::corner_features({}, lcec::Image<float>(5, 5), 1); }), "patch_size"));
  const auto field = [](auto&& set) {
    CornerMatchOptions x;
    set(x);
    return message_of<lcec::InvalidArgument>([&] { x.validate(); });
  };
  CHECK(contains(field([](CornerMatchOptions& x) { x.search_radius_px = 0.0; }), "search_radius_px"));
  CHECK(contains(field([](CornerMatchOptions& x) { x.beta_s = -1.0; }), "beta_s"));
  CHECK(contains(field([](CornerMatchOptions& x) { x.beta_t = std::nan(""); }), "beta_t"));
  CHECK(contains(field([](CornerMatchOptions& x) { x.w = kInf; }), "w"));
  CHECK(contains(field([](CornerMatchOptions& x) { x.max_cost = std::nan(""); }), "max_cost"));
  CHECK(contains(field([](CornerMatchOptions& x) { x.missing_neighbour_cost = -0.1; }), "missing_neighbour_cost"));
  CHECK(contains(field([](CornerMatchOptions& x) { x.missing_patch_cost = -0.1; }), "missing_patch_cost"));
  CHECK(contains(field([](CornerMatchOptions& x) { x.trace_radius_px = -2.0; }), "trace_radius_px"));
  // Mismatched neighbour counts are found up front, even for pairs outside the radius.
  const std::vector<CornerFeature> v4{feature(V2(1, 1), {V2(0, 0), V2(1, 0), V2(2, 0), V2(3, 0)})};
  const std::vector<CornerFeature> c2{feature(V2(500, 500), {V2(0, 0), V2(1, 0)})};
  for (const auto& m : {message_of<lcec::InvalidArgument>([&] { lcec::corner_candidates(v4, c2, 10.0, o); }),
                        message_of<lcec::InvalidArgument>([&] { lcec::corner_cost_matrix_brute_force(v4, c2, 10.0, o); })}) {
    CHECK(contains(m, "camera_corners[0]"));
    CHECK(contains(m, "virtual_corners[0]"));
    CHECK(contains(m, "neighbour counts must match"));
  }
  // Patches of different sizes.
  auto p1 = v4;
  p1[0].patch.assign(9, 0.5f);
  auto p2 = c;
  p2[0].patch.assign(25, 0.5f);
  CHECK(contains(message_of<lcec::InvalidArgument>([&] { lcec::corner_candidates(p1, p2, 10.0, o); }), "patch sizes must match"));
}
