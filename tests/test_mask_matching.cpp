#include "lcec/matching/mask_matching.hpp"

#include <doctest/doctest.h>

#include <cmath>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "lcec/core/random.hpp"
#include "test_helpers.hpp"

namespace {

using lcec::Mask;
using lcec::MaskMatchOptions;
using lcec::test::contains;
using lcec::test::message_of;

constexpr double kInf = std::numeric_limits<double>::infinity();

/// A filled w x h rectangle at (x, y).
Mask rect(int x, int y, int w, int h) {
  Mask m;
  m.box = lcec::BoxI{x, y, w, h};
  m.bits.assign(static_cast<std::size_t>(w) * static_cast<std::size_t>(h), 1);
  m.area = w * h;
  return m;
}

/// A w x h box at (x, y) whose bits follow `in(c, r)` (box-relative).
template <class F>
Mask pattern(int x, int y, int w, int h, F in) {
  Mask m;
  m.box = lcec::BoxI{x, y, w, h};
  for (int r = 0; r < h; ++r) {
    for (int c = 0; c < w; ++c) {
      const bool on = in(c, r);
      m.bits.push_back(on ? 1 : 0);
      m.area += on;
    }
  }
  return m;
}

/// A random permutation of 0..n-1 (Fisher–Yates on lcec::Random, same on every platform).
std::vector<int> permutation(int n, lcec::Random& rng) {
  std::vector<int> p(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) p[static_cast<std::size_t>(i)] = i;
  for (int i = n - 1; i > 0; --i) std::swap(p[static_cast<std::size_t>(i)], p[rng.below(static_cast<std::uint32_t>(i + 1))]);
  return p;
}

/// `cols` x `rows` cells of `cell` px, one random rectangle (sides in [lo, hi]) per cell;
/// camera[perm[i]] is virtual[i] shifted by up to `shift` px in x and y.
struct Scene {
  std::vector<Mask> virtual_masks, camera_masks;
  std::vector<int> perm;
};
Scene grid_scene(int cols, int rows, int cell, int lo, int hi, int shift, std::uint64_t seed) {
  lcec::Random rng(seed);
  Scene s;
  const int n = cols * rows;
  s.perm = permutation(n, rng);
  s.camera_masks.resize(static_cast<std::size_t>(n));
  const auto draw = [&](int a, int b) { return a + static_cast<int>(rng.below(static_cast<std::uint32_t>(b - a + 1))); };
  for (int i = 0; i < n; ++i) {
    const int w = draw(lo, hi), h = draw(lo, hi);
    const int x = (i % cols) * cell + draw(shift, cell - w - shift), y = (i / cols) * cell + draw(shift, cell - h - shift);
    s.virtual_masks.push_back(rect(x, y, w, h));
    s.camera_masks[static_cast<std::size_t>(s.perm[static_cast<std::size_t>(i)])] = rect(x + draw(-shift, shift), y + draw(-shift, shift), w, h);
  }
  return s;
}

}  // namespace

TEST_CASE("mask_cost_terms: identical masks cost exactly 0") {
  const Mask disc = pattern(5, 7, 21, 21, [](int c, int r) { return (c - 10) * (c - 10) + (r - 10) * (r - 10) <= 100; });
  const auto t = lcec::mask_cost_terms(disc, disc);
  CHECK(t.centre == 0.0);
  CHECK(t.size == 0.0);
  CHECK(t.aspect == 0.0);
  CHECK(t.overlap == 0.0);
  CHECK(t.total == 0.0);
}

TEST_CASE("mask_cost_terms: centre and overlap terms of two shifted boxes match the hand formula") {
  // 10 x 20 boxes shifted by (3, 4): |d| = 5, both diagonals sqrt(500), sigma = 0.5 sqrt(500),
  // centre = 1 - exp(-25 / (2 * 125)); intersection 7 * 16 = 112, union 400 - 112 = 288.
  const auto t = lcec::mask_cost_terms(rect(0, 0, 10, 20), rect(3, 4, 10, 20));
  const double tol = 1e-12;
  CHECK(std::abs(t.centre - (1 - std::exp(-0.1))) <= tol);
  CHECK(t.size == 0.0);
  CHECK(t.aspect == 0.0);
  CHECK(std::abs(t.overlap - 176.0 / 288.0) <= tol);
  CHECK(std::abs(t.total - (t.centre + t.overlap)) <= tol);
  CHECK(lcec::mask_cost(rect(0, 0, 10, 20), rect(3, 4, 10, 20)) == t.total);
}

TEST_CASE("mask_cost_terms: centre sigma uses the mean of the two box diagonals; disjoint boxes overlap 0") {
  // 6 x 8 (diagonal 10, centre (2.5, 3.5)) vs 12 x 16 (diagonal 20, centre (15.5, 17.5)):
  // d^2 = 169 + 196 = 365, sigma = 0.5 * 15; areas 48 / 192; both aspects 0.75; no common pixel.
  const auto t = lcec::mask_cost_terms(rect(0, 0, 6, 8), rect(10, 10, 12, 16));
  const double tol = 1e-12;
  CHECK(std::abs(t.centre - (1 - std::exp(-365.0 / (2 * 7.5 * 7.5)))) <= tol);
  CHECK(std::abs(t.size - 0.75) <= tol);
  CHECK(std::abs(t.aspect) <= tol);
  CHECK(t.overlap == 1.0);
}

TEST_CASE("mask_cost_terms: aspect term on 10 x 20 vs 20 x 10 at the same centre") {
  // Centres (4.5, 9.5) both; aspects 0.5 and 2 -> 1 - 0.25; areas equal; IoU 100 / 300.
  const auto t = lcec::mask_cost_terms(rect(0, 0, 10, 20), rect(-5, 5, 20, 10));
  const double tol = 1e-12;
  CHECK(t.centre == 0.0);
  CHECK(t.size == 0.0);
  CHECK(std::abs(t.aspect - 0.75) <= tol);
  CHECK(std::abs(t.overlap - 2.0 / 3.0) <= tol);
  CHECK(std::abs(t.total - (0.75 + 2.0 / 3.0)) <= tol);
}

TEST_CASE("mask_cost_terms: size term and weights on concentric 10 x 10 and 20 x 20 squares") {
  // Areas 100 / 400 -> size 0.75; IoU 100 / 400 -> overlap 0.75; centres both (4.5, 4.5).
  MaskMatchOptions options;
  options.w_centre = 3;
  options.w_size = 2;
  options.w_aspect = 5;
  options.w_overlap = 0.5;
  const auto t = lcec::mask_cost_terms(rect(0, 0, 10, 10), rect(-5, -5, 20, 20), options);
  const double tol = 1e-12;
  CHECK(t.centre == 0.0);
  CHECK(std::abs(t.size - 0.75) <= tol);  // terms are reported unweighted
  CHECK(t.aspect == 0.0);
  CHECK(std::abs(t.overlap - 0.75) <= tol);
  CHECK(std::abs(t.total - (2 * 0.75 + 0.5 * 0.75)) <= tol);
}

TEST_CASE("mask_cost_terms: overlap is the pixel IoU, not the box IoU; empty masks cost +inf") {
  // Same 4 x 4 box: full vs checkerboard (8 of 16 pixels) -> IoU 8 / 16; box terms 0.
  const Mask full = rect(2, 3, 4, 4);
  const Mask checker = pattern(2, 3, 4, 4, [](int c, int r) { return (c + r) % 2 == 0; });
  const auto t = lcec::mask_cost_terms(full, checker);
  CHECK(t.centre == 0.0);
  CHECK(t.size == 0.0);
  CHECK(t.aspect == 0.0);
  CHECK(std::abs(t.overlap - 0.5) <= 1e-15);

  const Mask empty;
  const Mask no_bits = pattern(0, 0, 3, 3, [](int, int) { return false; });
  CHECK(lcec::mask_cost(empty, full) == kInf);
  CHECK(lcec::mask_cost(full, no_bits) == kInf);
  CHECK(lcec::mask_cost_terms(empty, empty).overlap == kInf);
}

TEST_CASE("mask_cost_matrix equals mask_cost entry by entry, +inf rows/columns for empty masks") {
  Scene s = grid_scene(4, 3, 40, 8, 30, 3, 7);
  s.virtual_masks.push_back(rect(5, 5, 60, 50));  // overlaps several camera masks
  s.virtual_masks.push_back(Mask{});
  s.camera_masks.insert(s.camera_masks.begin() + 2, Mask{});
  MaskMatchOptions options;
  options.w_aspect = 0.3;
  options.centre_sigma = 0.8;
  const Eigen::MatrixXd m = lcec::mask_cost_matrix(s.virtual_masks, s.camera_masks, options);
  REQUIRE(m.rows() == static_cast<Eigen::Index>(s.virtual_masks.size()));
  REQUIRE(m.cols() == static_cast<Eigen::Index>(s.camera_masks.size()));
  int mismatches = 0;
  for (Eigen::Index i = 0; i < m.rows(); ++i) {
    for (Eigen::Index j = 0; j < m.cols(); ++j) {
      mismatches += m(i, j) != lcec::mask_cost(s.virtual_masks[static_cast<std::size_t>(i)], s.camera_masks[static_cast<std::size_t>(j)], options);
    }
  }
  CHECK(mismatches == 0);
  CHECK((m.row(m.rows() - 1).array() == kInf).all());
  CHECK((m.col(2).array() == kInf).all());
  CHECK(m.allFinite() == false);
}

TEST_CASE("match_masks recovers a known permutation of 20 rectangles shifted by up to 3 px") {
  const Scene s = grid_scene(5, 4, 100, 20, 60, 3, 42);
  const auto pairs = lcec::match_masks(s.virtual_masks, s.camera_masks);
  REQUIRE(pairs.size() == 20);
  for (std::size_t k = 0; k < pairs.size(); ++k) {
    CHECK(pairs[k].virtual_mask == static_cast<int>(k));  // sorted by virtual_mask
    CHECK(pairs[k].camera_mask == s.perm[k]);
    CHECK(pairs[k].cost == lcec::mask_cost(s.virtual_masks[k], s.camera_masks[static_cast<std::size_t>(s.perm[k])]));
    CHECK(pairs[k].cost <= 2.0);
    // Same-sized boxes: scale 1, translation = the shift, not a fallback.
    CHECK_FALSE(pairs[k].similarity.translation_only);
    CHECK(pairs[k].similarity_note.empty());
    CHECK(std::abs(pairs[k].similarity.scale - 1.0) <= 1e-12);
    const auto& bv = s.virtual_masks[k].box;
    const auto& bc = s.camera_masks[static_cast<std::size_t>(s.perm[k])].box;
    LCEC_CHECK_NEAR(pairs[k].similarity.translation, Eigen::Vector2d(bc.x - bv.x, bc.y - bv.y), 1e-9);
  }
}

TEST_CASE("match_masks rejects pairs over max_cost (inclusive bound)") {
  const std::vector<Mask> v{rect(0, 0, 10, 20)}, c{rect(3, 4, 10, 20)};
  const double cost = lcec::mask_cost(v[0], c[0]);
  MaskMatchOptions options;
  options.max_cost = cost;
  REQUIRE(lcec::match_masks(v, c, options).size() == 1);
  options.max_cost = std::nextafter(cost, 0.0);
  CHECK(lcec::match_masks(v, c, options).empty());
  // A far, differently shaped mask is no match under the default bound.
  const std::vector<Mask> far{rect(500, 500, 80, 5)};
  CHECK(lcec::mask_cost(v[0], far[0]) > 2.0);
  CHECK(lcec::match_masks(v, far).empty());
}

TEST_CASE("match_masks on empty lists and empty masks") {
  const std::vector<Mask> none, some{rect(0, 0, 5, 5), rect(20, 0, 5, 5)};
  CHECK(lcec::match_masks(none, some).empty());
  CHECK(lcec::match_masks(some, none).empty());
  CHECK(lcec::match_masks(none, none).empty());
  CHECK(lcec::mask_cost_matrix(none, some).rows() == 0);
  CHECK(lcec::mask_cost_matrix(none, some).cols() == 2);
  CHECK(lcec::mask_cost_matrix(some, none).rows() == 2);
  CHECK(lcec::mask_cost_matrix(some, none).cols() == 0);
  // An empty mask never matches, even with no bound; the others still do.
  MaskMatchOptions options;
  options.max_cost = kInf;
  const auto pairs = lcec::match_masks({Mask{}, rect(20, 0, 5, 5)}, {rect(20, 1, 5, 5), Mask{}}, options);
  REQUIRE(pairs.size() == 1);
  CHECK(pairs[0].virtual_mask == 1);
  CHECK(pairs[0].camera_mask == 0);
}

TEST_CASE("match_masks ties: the lower index wins in rows and columns") {
  const Mask a = rect(10, 10, 8, 6);
  {
    const auto pairs = lcec::match_masks({a}, {a, a});
    REQUIRE(pairs.size() == 1);
    CHECK(pairs[0].camera_mask == 0);
  }
  {
    const auto pairs = lcec::match_masks({a, a}, {a});
    REQUIRE(pairs.size() == 1);
    CHECK(pairs[0].virtual_mask == 0);
  }
  {
    // Both rows pick column 0, both columns pick row 0: only (0, 0) is mutual.
    const auto pairs = lcec::match_masks({a, a}, {a, a});
    REQUIRE(pairs.size() == 1);
    CHECK(pairs[0].virtual_mask == 0);
    CHECK(pairs[0].camera_mask == 0);
    CHECK(pairs[0].cost == 0.0);
  }
}

TEST_CASE("match_masks similarity: a box scaled by 1.5 about a point gives s = 1.5 and maps centre to centre") {
  // Virtual 20 x 10 at (10, 20): centre (19.5, 24.5). Camera 30 x 15 at (10, 20): centre
  // (24.5, 27) = p + 1.5 (o_v - p) for p = 3 o_v - 2 o_c = (9.5, 19.5).
  const std::vector<Mask> v{rect(10, 20, 20, 10)}, c{rect(10, 20, 30, 15)};
  const auto pairs = lcec::match_masks(v, c);
  REQUIRE(pairs.size() == 1);
  const auto& sim = pairs[0].similarity;
  const double tol = 1e-12;
  CHECK_FALSE(sim.translation_only);
  CHECK(pairs[0].similarity_note.empty());
  CHECK(std::abs(sim.scale - 1.5) <= tol);
  CHECK(sim.angle == 0.0);
  LCEC_CHECK_NEAR(sim.apply(Eigen::Vector2d(19.5, 24.5)), Eigen::Vector2d(24.5, 27.0), tol);
  LCEC_CHECK_NEAR(sim.apply(Eigen::Vector2d(9.5, 19.5)), Eigen::Vector2d(9.5, 19.5), tol);  // the fixed point
}

TEST_CASE("match_masks similarity falls back to translation only when the box scale is out of bounds") {
  // Camera box 3x the virtual one (scale 3 > max_scale 2): t = o_c - o_v, s R = I.
  const std::vector<Mask> v{rect(10, 20, 20, 10)}, c{rect(0, 0, 60, 30)};
  MaskMatchOptions options;
  options.max_cost = kInf;
  const auto pairs = lcec::match_masks(v, c, options);
  REQUIRE(pairs.size() == 1);
  const auto& sim = pairs[0].similarity;
  CHECK(sim.translation_only);
  CHECK_FALSE(pairs[0].similarity_note.empty());
  CHECK(contains(pairs[0].similarity_note, "scale"));
  CHECK(sim.scale == 1.0);
  LCEC_CHECK_NEAR(sim.translation, Eigen::Vector2d(29.5 - 19.5, 14.5 - 24.5), 1e-12);
  // A wider bound accepts the same pair with s = 3.
  options.similarity.max_scale = 4;
  const auto wide = lcec::match_masks(v, c, options);
  REQUIRE(wide.size() == 1);
  CHECK_FALSE(wide[0].similarity.translation_only);
  CHECK(std::abs(wide[0].similarity.scale - 3.0) <= 1e-12);
}

TEST_CASE("mean_matched_perimeter on squares by hand") {
  // Outer contour of a filled n x n square: 4 (n - 1) unit steps -> 16 (5x5), 32 (9x9), 8 (3x3).
  const std::vector<Mask> v{rect(0, 0, 5, 5), rect(50, 50, 3, 3)}, c{rect(1, 1, 9, 9), rect(52, 50, 3, 3)};
  std::vector<lcec::MaskPair> pairs(2);
  pairs[0].virtual_mask = 0;
  pairs[0].camera_mask = 0;
  pairs[1].virtual_mask = 1;
  pairs[1].camera_mask = 1;
  CHECK(std::abs(lcec::mean_matched_perimeter({pairs[0]}, v, c) - 24.0) <= 1e-12);
  CHECK(std::abs(lcec::mean_matched_perimeter(pairs, v, c) - 16.0) <= 1e-12);  // (24 + 8) / 2
  CHECK(lcec::mean_matched_perimeter({}, v, c) == 0.0);
  pairs[1].camera_mask = 2;
  const std::string msg = message_of<lcec::InvalidArgument>([&] { lcec::mean_matched_perimeter(pairs, v, c); });
  CHECK(contains(msg, "pairs[1].camera_mask"));
}

TEST_CASE("bad input throws InvalidArgument naming the input") {
  std::vector<Mask> good{rect(0, 0, 4, 4), rect(10, 0, 4, 4)};
  std::vector<Mask> bad = good;
  bad[1].area = 3;  // 16 bits set
  using lcec::InvalidArgument;
  CHECK(contains(message_of<InvalidArgument>([&] { lcec::mask_cost_matrix(bad, good); }), "virtual_masks[1]"));
  CHECK(contains(message_of<InvalidArgument>([&] { lcec::match_masks(good, bad); }), "camera_masks[1]"));
  CHECK(contains(message_of<InvalidArgument>([&] { lcec::mask_cost(good[0], bad[1]); }), "camera_mask"));
  Mask short_bits = good[0];
  short_bits.bits.pop_back();
  CHECK(contains(message_of<InvalidArgument>([&] { lcec::mask_cost(short_bits, good[0]); }), "virtual_mask"));

  const auto option_message = [&](auto mutate) {
    MaskMatchOptions options;
    mutate(options);
    return message_of<InvalidArgument>([&] { lcec::match_masks(good, good, options); });
  };
  CHECK(contains(option_message([](MaskMatchOptions& o) { o.centre_sigma = std::nan(""); }), "centre_sigma"));
  CHECK(contains(option_message([](MaskMatchOptions& o) { o.centre_sigma = 0; }), "centre_sigma"));
  CHECK(contains(option_message([](MaskMatchOptions& o) { o.w_size = -1; }), "w_size"));
  CHECK(contains(option_message([](MaskMatchOptions& o) { o.w_centre = kInf; }), "w_centre"));
  CHECK(contains(option_message([](MaskMatchOptions& o) { o.w_aspect = std::nan(""); }), "w_aspect"));
  CHECK(contains(option_message([](MaskMatchOptions& o) { o.w_overlap = -0.5; }), "w_overlap"));
  CHECK(contains(option_message([](MaskMatchOptions& o) { o.max_cost = std::nan(""); }), "max_cost"));
  const std::string sim = option_message([](MaskMatchOptions& o) { o.similarity.min_scale = 0; });
  CHECK(contains(sim, "similarity"));
  CHECK(contains(sim, "min_scale"));
  CHECK_NOTHROW(MaskMatchOptions{}.validate());
}

TEST_CASE("match_masks on 200 x 200 masks of ~1000 px recovers the permutation") {
  // 20 x 10 cells of 64 px, squares of 30..34 px sides, shifted by up to 2 px.
  const Scene s = grid_scene(20, 10, 64, 30, 34, 2, 3);
  REQUIRE(s.virtual_masks.size() == 200);
  const auto pairs = lcec::match_masks(s.virtual_masks, s.camera_masks);
  REQUIRE(pairs.size() == 200);
  int wrong = 0;
  for (std::size_t k = 0; k < pairs.size(); ++k) wrong += pairs[k].camera_mask != s.perm[k];
  CHECK(wrong == 0);
}
