// Feature density (Eq. 2) on hand-computed mask sets and a brute-force union oracle, and
// the virtual-camera count of Eq. (4).

#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

#include "lcec/core/random.hpp"
#include "lcec/discriminator/feature_density.hpp"
#include "test_helpers.hpp"

namespace {

lcec::Mask rectangle(int x, int y, int width, int height) {
  lcec::Mask m;
  m.box = lcec::BoxI{x, y, width, height};
  m.bits.assign(static_cast<std::size_t>(width) * static_cast<std::size_t>(height), 1);
  m.area = width * height;
  return m;
}

// A 4x4 checkerboard (8 pixels set) with its top-left pixel set.
lcec::Mask checkerboard(int x, int y) {
  lcec::Mask m;
  m.box = lcec::BoxI{x, y, 4, 4};
  for (int r = 0; r < 4; ++r) {
    for (int c = 0; c < 4; ++c) m.bits.push_back(static_cast<std::uint8_t>((r + c) % 2 == 0 ? 1 : 0));
  }
  m.area = 8;
  return m;
}

}  // namespace

TEST_CASE_TEMPLATE("feature_density: two disjoint 10x10 masks with 4 corners each", S, float, double) {
  const std::vector<lcec::Mask> masks = {rectangle(0, 0, 10, 10), rectangle(30, 40, 10, 10)};
  const auto d = lcec::feature_density<S>(masks, {4, 4});
  const double tol = lcec::test::tolerance<S>(1e-5, 1e-12);
  CHECK(d.mask_count == 2);
  CHECK(d.union_area == 200);
  CHECK(std::abs(static_cast<double>(d.rho_t) - std::log(64.0)) <= tol);
  CHECK(std::abs(static_cast<double>(d.rho_s) - 2.0 * std::log(200.0 / 100.0)) <= tol);
  CHECK(std::abs(static_cast<double>(d.rho) - std::log(64.0) * 2.0 * std::log(2.0)) <= tol * 10);
}

TEST_CASE_TEMPLATE("feature_density: overlapping and non-rectangular masks, union by hand", S, float, double) {
  // A = [0,10)^2 (100 px), B = [5,15)^2 (100 px, 25 shared with A), C = a 4x4 checkerboard
  // at (20, 0) (8 px, disjoint), D = [2,5)^2 inside A (9 px). Union = 100 + 75 + 8 = 183.
  const std::vector<lcec::Mask> masks = {rectangle(0, 0, 10, 10), rectangle(5, 5, 10, 10), checkerboard(20, 0), rectangle(2, 2, 3, 3)};
  const auto d = lcec::feature_density<S>(masks, {4, 6, 3, 2});
  const double tol = lcec::test::tolerance<S>(1e-5, 1e-12);
  CHECK(d.union_area == 183);
  const double rho_t = std::log(15.0 * 15.0);
  const double rho_s = 2.0 * std::log(183.0 / 100.0) + std::log(183.0 / 8.0) + std::log(183.0 / 9.0);
  CHECK(std::abs(static_cast<double>(d.rho_t) - rho_t) <= tol);
  CHECK(std::abs(static_cast<double>(d.rho_s) - rho_s) <= tol);
  CHECK(std::abs(static_cast<double>(d.rho) - rho_t * rho_s) <= tol * 10);

  // Negative box coordinates are fine (masks cropped from a shifted view).
  const std::vector<lcec::Mask> shifted = {rectangle(-7, -3, 10, 10), rectangle(-2, 2, 10, 10)};
  CHECK(lcec::feature_density<S>(shifted, {1, 1}).union_area == 175);
}

TEST_CASE("feature_density: union matches a brute-force count on random overlapping masks") {
  lcec::Random rng(7);
  const auto coordinate = [&rng] { return -20 + static_cast<int>(rng.below(61)); };  // [-20, 40]
  const auto size = [&rng] { return 1 + static_cast<int>(rng.below(25)); };          // [1, 25]
  for (int trial = 0; trial < 20; ++trial) {
    std::vector<lcec::Mask> masks;
    std::vector<int> corners;
    const int count = 2 + trial % 6;
    for (int i = 0; i < count; ++i) {
      lcec::Mask m;
      m.box = lcec::BoxI{coordinate(), coordinate(), size(), size()};
      for (int k = 0; k < m.box.width * m.box.height; ++k) m.bits.push_back(static_cast<std::uint8_t>(rng.below(3) != 0 ? 1 : 0));
      m.bits[0] = 1;  // never empty
      m.area = 0;
      for (std::uint8_t b : m.bits) m.area += b;
      masks.push_back(m);
      corners.push_back(3 + i);
    }
    long long brute_union = 0;
    for (int y = -20; y < 70; ++y) {
      for (int x = -20; x < 70; ++x) {
        bool any = false;
        for (const auto& m : masks) any = any || m.contains(x, y);
        brute_union += any ? 1 : 0;
      }
    }
    double rho_s = 0;
    int corner_sum = 0;
    for (std::size_t i = 0; i < masks.size(); ++i) {
      rho_s += std::log(static_cast<double>(brute_union) / masks[i].area);
      corner_sum += corners[i];
    }
    const auto d = lcec::feature_density<double>(masks, corners);
    CAPTURE(trial);
    CHECK(d.union_area == brute_union);
    CHECK(d.rho_s == doctest::Approx(rho_s).epsilon(1e-12));
    CHECK(d.rho == doctest::Approx(2.0 * std::log(corner_sum) * rho_s).epsilon(1e-12));
  }
}

TEST_CASE_TEMPLATE("feature_density: zero or one mask, no corners, empty masks give 0", S, float, double) {
  const auto none = lcec::feature_density<S>({}, {});
  CHECK(none.rho == S(0));
  CHECK(none.rho_t == S(0));
  CHECK(none.rho_s == S(0));
  CHECK(none.mask_count == 0);

  const auto one = lcec::feature_density<S>({rectangle(0, 0, 10, 10)}, {12});
  CHECK(one.rho == S(0));
  CHECK(one.mask_count == 1);

  // Two masks but no corners: log 0 is undefined, the image has no features.
  const auto no_corners = lcec::feature_density<S>({rectangle(0, 0, 10, 10), rectangle(20, 0, 5, 5)}, {0, 0});
  CHECK(no_corners.rho == S(0));

  // An empty mask is skipped (with its corners): one non-empty mask is left, so 0 ...
  const lcec::Mask empty;
  CHECK(lcec::feature_density<S>({rectangle(0, 0, 10, 10), empty}, {4, 4}).rho == S(0));
  // ... and with two non-empty masks the empty one changes nothing.
  const auto with_empty = lcec::feature_density<S>({rectangle(0, 0, 10, 10), empty, rectangle(30, 40, 10, 10)}, {4, 9, 4});
  CHECK(with_empty.mask_count == 2);
  CHECK(std::abs(static_cast<double>(with_empty.rho_t) - std::log(64.0)) <= lcec::test::tolerance<S>(1e-5, 1e-12));
  CHECK(std::isfinite(static_cast<double>(with_empty.rho)));
}

TEST_CASE("feature_density: bad input is named") {
  const std::vector<lcec::Mask> masks = {rectangle(0, 0, 2, 2), rectangle(5, 5, 2, 2)};
  const std::string sizes = lcec::test::message_of<lcec::InvalidArgument>([&] { lcec::feature_density<double>(masks, {1}); });
  CHECK(lcec::test::contains(sizes, "masks has 2"));
  CHECK(lcec::test::contains(sizes, "corner_counts has 1"));

  const std::string negative = lcec::test::message_of<lcec::InvalidArgument>([&] { lcec::feature_density<double>(masks, {1, -2}); });
  CHECK(lcec::test::contains(negative, "corner_counts[1]"));

  std::vector<lcec::Mask> bad = masks;
  bad[1].area = 3;  // 4 bits set
  const std::string inconsistent = lcec::test::message_of<lcec::InvalidArgument>([&] { lcec::feature_density<double>(bad, {1, 1}); });
  CHECK(lcec::test::contains(inconsistent, "masks[1]"));
}

TEST_CASE_TEMPLATE("virtual_camera_count: Eq. (4) ceil and clamps", S, float, double) {
  CHECK(lcec::virtual_camera_count<S>(S(10), S(3), 7) == 4);      // ceil(3.33)
  CHECK(lcec::virtual_camera_count<S>(S(10), S(5), 7) == 2);      // exact ratio: no extra view
  CHECK(lcec::virtual_camera_count<S>(S(6.5), S(1), 7) == 7);     // ceil(6.5) = 7
  CHECK(lcec::virtual_camera_count<S>(S(100), S(1), 7) == 7);     // clamped to n_max
  CHECK(lcec::virtual_camera_count<S>(S(100), S(1), 12) == 12);
  CHECK(lcec::virtual_camera_count<S>(S(0.5), S(10), 7) == 1);    // ceil(0.05) = 1
  CHECK(lcec::virtual_camera_count<S>(S(1), S(1e-30), 7) == 7);   // huge ratio, no overflow
  CHECK(lcec::virtual_camera_count<S>(std::numeric_limits<S>::infinity(), S(1), 7) == 7);
  // rho_virtual = 0: no structure in the first view -> the whole budget, unless the camera
  // has nothing either.
  CHECK(lcec::virtual_camera_count<S>(S(5), S(0), 7) == 7);
  CHECK(lcec::virtual_camera_count<S>(S(5), S(-1), 4) == 4);
  CHECK(lcec::virtual_camera_count<S>(S(0), S(0), 7) == 1);
  CHECK(lcec::virtual_camera_count<S>(S(0), S(3), 7) == 1);
  CHECK(lcec::virtual_camera_count<S>(S(-2), S(3), 7) == 1);
  CHECK(lcec::virtual_camera_count<S>(S(5), S(1), 1) == 1);

  CHECK(lcec::test::contains(lcec::test::message_of<lcec::InvalidArgument>([] { lcec::virtual_camera_count<S>(S(1), S(1), 0); }),
                             "n_max"));
  CHECK_THROWS_AS(lcec::virtual_camera_count<S>(std::numeric_limits<S>::quiet_NaN(), S(1), 7), lcec::InvalidArgument);
  CHECK_THROWS_AS(lcec::virtual_camera_count<S>(S(1), std::numeric_limits<S>::quiet_NaN(), 7), lcec::InvalidArgument);
}
