// Canny edges and the pyramid downsample (lcec/alignment/image_edges.hpp): synthetic vertical
// and horizontal steps and an anti-aliased disc give single-pixel edges within 1 px of the
// analytic boundary (one per row / column / ray: no double edges) with the right orientation
// bins; hysteresis keeps weak pixels only when connected to strong ones; the median removes
// impulses; orientation-bin convention; downsample2 against the documented formula; bad input.

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <doctest/doctest.h>
#include <limits>
#include <string>
#include <vector>

#include "lcec/alignment/image_edges.hpp"
#include "lcec/core/error.hpp"
#include "lcec/core/image.hpp"
#include "lcec/core/random.hpp"
#include "test_helpers.hpp"

namespace {

using lcec::Image;
using lcec::test::contains;
using lcec::test::message_of;

/// Vertical step: pixels x < split have `left`, the others `right` (boundary at x = split - 0.5).
Image<float> vertical_step(int w, int h, int split, float left, float right) {
  Image<float> image(w, h, 1);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) image(x, y) = x < split ? left : right;
  return image;
}

Image<float> transpose(const Image<float>& in) {
  Image<float> out(in.height(), in.width(), 1);
  for (int y = 0; y < in.height(); ++y)
    for (int x = 0; x < in.width(); ++x) out(y, x) = in(x, y);
  return out;
}

/// Disc of radius r centred at (cx, cy), anti-aliased by 8x8 supersampling.
Image<float> disc(int w, int h, double cx, double cy, double r, float inside, float outside) {
  Image<float> image(w, h, 1);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      int in = 0;
      for (int j = 0; j < 8; ++j)
        for (int i = 0; i < 8; ++i) {
          const double px = x - 0.5 + (i + 0.5) / 8, py = y - 0.5 + (j + 0.5) / 8;
          in += (px - cx) * (px - cx) + (py - cy) * (py - cy) < r * r ? 1 : 0;
        }
      image(x, y) = static_cast<float>(outside + (inside - outside) * in / 64.0);
    }
  }
  return image;
}

int circular_bin_distance(int a, int b, int bins) {
  const int d = ((a - b) % bins + bins) % bins;
  return std::min(d, bins - d);
}

}  // namespace

TEST_CASE("gradient_orientation_bin: the documented convention") {
  CHECK(lcec::gradient_orientation_bin(1, 0, 8) == 0);
  CHECK(lcec::gradient_orientation_bin(-1, 0, 8) == 0);
  CHECK(lcec::gradient_orientation_bin(0, 1, 8) == 4);
  CHECK(lcec::gradient_orientation_bin(0, -1, 8) == 4);
  CHECK(lcec::gradient_orientation_bin(1, 1, 8) == 2);
  CHECK(lcec::gradient_orientation_bin(-1, -1, 8) == 2);
  CHECK(lcec::gradient_orientation_bin(-1, 1, 8) == 6);
  CHECK(lcec::gradient_orientation_bin(0, 0, 8) == 0);
  const auto at = [](double degrees, int bins) {
    const double a = degrees * M_PI / 180;
    return lcec::gradient_orientation_bin(std::cos(a), std::sin(a), bins);
  };
  CHECK(at(11.2, 8) == 0);
  CHECK(at(11.3, 8) == 1);
  CHECK(at(168.7, 8) == 7);
  CHECK(at(168.8, 8) == 0);
  CHECK(at(-11.2, 8) == 0);
  CHECK(at(-11.3, 8) == 7);
  CHECK(at(192, 8) == 1);  // 12 deg mod 180
  CHECK(at(190, 8) == 0);
  for (int k = 0; k < 12; ++k) CHECK(at(k * 15.0 + 0.01, 12) == k);
  CHECK(at(89, 1) == 0);
  CHECK(at(46, 2) == 1);
  CHECK(at(44, 2) == 0);
}

TEST_CASE("canny: vertical and horizontal steps give one edge pixel per line at the boundary") {
  const int w = 40, h = 30;
  for (const bool rising : {true, false}) {
    const float a = rising ? 0.2f : 0.8f, b = rising ? 0.8f : 0.2f;
    INFO("rising " << rising);
    SUBCASE("vertical step: bin 0") {
      const lcec::EdgeMap e = lcec::canny(vertical_step(w, h, 20, a, b));
      CHECK(e.bins == 8);
      CHECK(e.count == h);
      for (int y = 0; y < h; ++y) {
        int in_row = 0;
        for (int x = 0; x < w; ++x) {
          if (e.edges(x, y) == 0) {
            CHECK(e.orientation(x, y) == 0);
            continue;
          }
          CHECK(e.edges(x, y) == 1);
          ++in_row;
          CHECK(std::abs(x - 19.5) <= 1.0);  // within 1 px of the analytic boundary
          CHECK(e.orientation(x, y) == 0);
        }
        CHECK(in_row == 1);  // no double edge
      }
    }
    SUBCASE("horizontal step: bin 4") {
      const lcec::EdgeMap e = lcec::canny(transpose(vertical_step(h, w, 13, a, b)));  // w x h, boundary at y = 12.5
      REQUIRE(e.edges.width() == w);
      REQUIRE(e.edges.height() == h);
      CHECK(e.count == w);
      for (int x = 0; x < w; ++x) {
        int in_column = 0;
        for (int y = 0; y < h; ++y) {
          if (e.edges(x, y) == 0) continue;
          ++in_column;
          CHECK(std::abs(y - 12.5) <= 1.0);
          CHECK(e.orientation(x, y) == 4);
        }
        CHECK(in_column == 1);
      }
    }
  }
}

TEST_CASE("canny: an anti-aliased disc gives a thin closed edge on the circle with radial bins") {
  const double cx = 32.3, cy = 30.7, r = 14.0;
  const lcec::EdgeMap e = lcec::canny(disc(64, 62, cx, cy, r, 0.85f, 0.15f));
  std::vector<Eigen::Vector2d> pixels;
  for (int y = 0; y < 62; ++y) {
    for (int x = 0; x < 64; ++x) {
      if (e.edges(x, y) == 0) continue;
      pixels.emplace_back(x, y);
      const Eigen::Vector2d radial(x - cx, y - cy);
      CHECK(std::abs(radial.norm() - r) <= 1.0);
      CHECK(circular_bin_distance(e.orientation(x, y), lcec::gradient_orientation_bin(radial.x(), radial.y(), 8), 8) <= 1);
    }
  }
  CHECK(e.count == static_cast<int>(pixels.size()));
  // Closed: every direction has an edge pixel within 1 px of its boundary point.
  for (int k = 0; k < 360; ++k) {
    const double a = k * M_PI / 180;
    const Eigen::Vector2d boundary(cx + r * std::cos(a), cy + r * std::sin(a));
    double nearest = 1e9;
    for (const auto& p : pixels) nearest = std::min(nearest, (p - boundary).norm());
    CHECK(nearest <= 1.0);
  }
  // Thin: a 4-connected digital circle has ~8 r pixels, an 8-connected one ~5.7 r; a double
  // edge would have ~twice as many. And no 2x2 block is all edge.
  CHECK(e.count >= static_cast<int>(5.0 * r));
  CHECK(e.count <= static_cast<int>(8.5 * r));
  for (int y = 0; y + 1 < 62; ++y)
    for (int x = 0; x + 1 < 64; ++x) CHECK(e.edges(x, y) + e.edges(x + 1, y) + e.edges(x, y + 1) + e.edges(x + 1, y + 1) < 4);
}

TEST_CASE("canny: thresholds and hysteresis") {
  // A sharp step of height D (0..255) gives an L1 Sobel peak of ~2.344 D after the 5x5 Gaussian.
  SUBCASE("a weak step (between low and high) alone gives no edge; a strong one does") {
    CHECK(lcec::canny(vertical_step(30, 20, 15, 0.3f, 0.45f)).count == 0);   // peak ~90
    CHECK(lcec::canny(vertical_step(30, 20, 15, 0.3f, 0.32f)).count == 0);   // peak ~12
    CHECK(lcec::canny(vertical_step(30, 20, 15, 0.3f, 0.6f)).count == 20);   // peak ~179
    CHECK(lcec::canny(Image<float>(30, 20, 1, 0.5f)).count == 0);
    lcec::CannyOptions low_high;
    low_high.low = 20;
    low_high.high = 80;
    CHECK(lcec::canny(vertical_step(30, 20, 15, 0.3f, 0.45f), low_high).count == 20);
  }
  SUBCASE("weak pixels connected to a strong run are kept") {
    Image<float> image(30, 40, 1, 0.3f);
    for (int y = 0; y < 40; ++y)
      for (int x = 15; x < 30; ++x) image(x, y) = y < 20 ? 0.45f : 0.6f;  // weak upper half, strong lower half
    const lcec::EdgeMap e = lcec::canny(image);
    for (int y = 0; y < 40; ++y) {
      int in_row = 0;
      for (int x = 13; x <= 16; ++x) in_row += e.edges(x, y);
      CHECK_MESSAGE(in_row >= 1, "row " << y);
    }
  }
  SUBCASE("L2 magnitude option") {
    lcec::CannyOptions l2;
    l2.l2_gradient = true;
    CHECK(lcec::canny(vertical_step(30, 20, 15, 0.3f, 0.6f), l2).count == 20);  // same peak for an axis-aligned step
  }
}

TEST_CASE("canny: median filter removes impulses, keeps steps") {
  Image<float> image = vertical_step(40, 30, 20, 0.2f, 0.8f);
  for (int k = 0; k < 4; ++k) {
    image(8 + k % 2, 10 + k / 2) = 1.0f;   // 2x2 salt in the dark half
    image(30 + k % 2, 20 + k / 2) = 0.0f;  // 2x2 pepper in the bright half
  }
  const lcec::EdgeMap plain = lcec::canny(image);
  int near_impulse = 0;
  for (int y = 7; y <= 13; ++y)
    for (int x = 5; x <= 11; ++x) near_impulse += plain.edges(x, y);
  CHECK(near_impulse > 0);
  for (const int size : {3, 5}) {
    lcec::CannyOptions options;
    options.median_size = size;
    const lcec::EdgeMap filtered = lcec::canny(image, options);
    const lcec::EdgeMap clean = lcec::canny(vertical_step(40, 30, 20, 0.2f, 0.8f), options);
    CHECK(filtered.count == 30);
    for (std::size_t i = 0; i < filtered.edges.size(); ++i) CHECK(filtered.edges.data()[i] == clean.edges.data()[i]);
  }
}

TEST_CASE("canny: workspace reuse, determinism, tiny images") {
  lcec::Random rng(71);
  Image<float> noise(57, 33, 1);
  for (std::size_t i = 0; i < noise.size(); ++i) noise.data()[i] = static_cast<float>(rng.uniform(0.0, 1.0));
  const lcec::EdgeMap once = lcec::canny(noise);
  CHECK(once.count > 0);
  lcec::CannyWorkspace workspace;
  lcec::EdgeMap reused;
  lcec::canny(disc(20, 18, 9, 9, 5, 1, 0), {}, reused, workspace);  // another size first
  lcec::canny(noise, {}, reused, workspace);
  CHECK(reused.count == once.count);
  int differ = 0;
  for (std::size_t i = 0; i < once.edges.size(); ++i) {
    differ += once.edges.data()[i] != reused.edges.data()[i] ? 1 : 0;
    differ += once.orientation.data()[i] != reused.orientation.data()[i] ? 1 : 0;
  }
  CHECK(differ == 0);
  for (const auto& size : {std::pair<int, int>{1, 1}, {1, 7}, {7, 1}, {2, 2}, {3, 4}}) {
    Image<float> tiny(size.first, size.second, 1);
    for (std::size_t i = 0; i < tiny.size(); ++i) tiny.data()[i] = static_cast<float>(i % 2);
    lcec::CannyOptions options;
    options.median_size = 5;
    CHECK_NOTHROW((void)lcec::canny(tiny, options));
    CHECK_NOTHROW((void)lcec::downsample2(tiny));
  }
}

TEST_CASE("downsample2: [1 2 1]^2 / 16 centred on (2x, 2y), reflect-101, size rounded down") {
  const auto reflect = [](int i, int n) {
    if (n == 1) return 0;
    if (i < 0) return -i;
    if (i >= n) return 2 * (n - 1) - i;
    return i;
  };
  lcec::Random rng(72);
  for (const auto& size : {std::pair<int, int>{8, 6}, {7, 5}, {2, 3}, {1, 4}, {5, 1}, {1, 1}}) {
    const int w = size.first, h = size.second;
    Image<float> in(w, h, 1);
    for (std::size_t i = 0; i < in.size(); ++i) in.data()[i] = static_cast<float>(rng.uniform(0.0, 1.0));
    const Image<float> out = lcec::downsample2(in);
    REQUIRE(out.width() == std::max(w / 2, 1));
    REQUIRE(out.height() == std::max(h / 2, 1));
    for (int y = 0; y < out.height(); ++y) {
      for (int x = 0; x < out.width(); ++x) {
        double expected = 0;
        const double k[3] = {1, 2, 1};
        for (int j = -1; j <= 1; ++j)
          for (int i = -1; i <= 1; ++i) expected += k[i + 1] * k[j + 1] * in(reflect(2 * x + i, w), reflect(2 * y + j, h));
        CHECK(out(x, y) == doctest::Approx(expected / 16).epsilon(1e-6));
      }
    }
  }
  SUBCASE("known values: a plane is sampled at (2x, 2y) in the interior; constant stays constant") {
    Image<float> plane(9, 7, 1), flat(9, 7, 1, 0.25f);
    for (int y = 0; y < 7; ++y)
      for (int x = 0; x < 9; ++x) plane(x, y) = 0.01f * x + 0.03f * y + 0.1f;
    const Image<float> p = lcec::downsample2(plane), f = lcec::downsample2(flat);
    CHECK(p.width() == 4);
    CHECK(p.height() == 3);
    for (int y = 1; y < 3; ++y)
      for (int x = 1; x < 4; ++x) CHECK(p(x, y) == doctest::Approx(plane(2 * x, 2 * y)).epsilon(1e-6));
    CHECK(p(0, 0) == doctest::Approx(0.1 + (0.5 * 0.01 + 0.5 * 0.03)).epsilon(1e-6));  // reflect-101: mean of 0 and 1
    for (std::size_t i = 0; i < f.size(); ++i) CHECK(f.data()[i] == doctest::Approx(0.25));
    const Image<float> big = lcec::downsample2(Image<float>(1242, 375, 1));
    CHECK(big.width() == 621);
    CHECK(big.height() == 187);
  }
}

TEST_CASE("canny / downsample2: bad input names the input") {
  CHECK(contains(message_of<lcec::InvalidArgument>([] { (void)lcec::canny(Image<float>()); }), "canny: grey image is empty"));
  CHECK(contains(message_of<lcec::InvalidArgument>([] { (void)lcec::canny(Image<float>(4, 4, 3)); }), "must have 1 channel, got 3"));
  Image<float> nan_image(5, 5, 1, 0.5f);
  nan_image(2, 3) = std::numeric_limits<float>::quiet_NaN();
  CHECK(contains(message_of<lcec::InvalidArgument>([&] { (void)lcec::canny(nan_image); }), "NaN or infinite"));
  nan_image(2, 3) = std::numeric_limits<float>::infinity();
  CHECK(contains(message_of<lcec::InvalidArgument>([&] { (void)lcec::downsample2(nan_image); }), "downsample2: grey image contains NaN"));
  CHECK(contains(message_of<lcec::InvalidArgument>([] { (void)lcec::downsample2(Image<float>()); }), "downsample2: grey image is empty"));
  const Image<float> ok(5, 5, 1, 0.5f);
  const auto with = [&](auto change) {
    lcec::CannyOptions options;
    change(options);
    return message_of<lcec::InvalidArgument>([&] { (void)lcec::canny(ok, options); });
  };
  CHECK(contains(with([](lcec::CannyOptions& o) { o.gaussian_sigma = 0; }), "CannyOptions::gaussian_sigma"));
  CHECK(contains(with([](lcec::CannyOptions& o) { o.gaussian_sigma = std::nan(""); }), "CannyOptions::gaussian_sigma"));
  CHECK(contains(with([](lcec::CannyOptions& o) { o.gaussian_size = 4; }), "CannyOptions::gaussian_size"));
  CHECK(contains(with([](lcec::CannyOptions& o) { o.low = -1; }), "CannyOptions::low"));
  CHECK(contains(with([](lcec::CannyOptions& o) { o.high = 10; }), "CannyOptions::high"));
  CHECK(contains(with([](lcec::CannyOptions& o) { o.median_size = 4; }), "CannyOptions::median_size"));
  CHECK(contains(with([](lcec::CannyOptions& o) { o.orientation_bins = 0; }), "CannyOptions::orientation_bins"));
  CHECK(contains(with([](lcec::CannyOptions& o) { o.orientation_bins = 33; }), "CannyOptions::orientation_bins"));
  CHECK(contains(message_of<lcec::InvalidArgument>([] { (void)lcec::gradient_orientation_bin(1, 0, 0); }), "bins must be in [1, 32]"));
}

TEST_CASE("median selection networks: exhaustive 0-1 principle check") {
  for (const int n : {9, 25}) {
    const lcec::detail::MedianNetwork& network = lcec::detail::median_network(n == 9 ? 3 : 5);
    REQUIRE(network.inputs == n);
    // 64 binary input vectors per word: bit b of word[i] is input i of vector (base + b).
    const std::uint64_t total = std::uint64_t{1} << n;
    long bad = 0;
    for (std::uint64_t base = 0; base < total; base += 64) {
      std::uint64_t wire[25] = {};
      for (int i = 0; i < n; ++i) {
        std::uint64_t word = 0;
        for (int b = 0; b < 64 && base + static_cast<std::uint64_t>(b) < total; ++b) word |= (((base + static_cast<std::uint64_t>(b)) >> i) & 1u) << b;
        wire[i] = word;
      }
      for (const auto& [a, b] : network.comparators) {
        const std::uint64_t lo = wire[a] & wire[b], hi = wire[a] | wire[b];
        wire[a] = lo;
        wire[b] = hi;
      }
      for (int b = 0; b < 64 && base + static_cast<std::uint64_t>(b) < total; ++b) {
        const int ones = __builtin_popcountll(base + static_cast<std::uint64_t>(b));
        const std::uint64_t expected = ones > n / 2 ? 1u : 0u;  // median of n binary values
        bad += ((wire[network.output] >> b) & 1u) != expected ? 1 : 0;
      }
    }
    CHECK_MESSAGE(bad == 0, n << " inputs: " << bad << " wrong medians");
  }
}

TEST_CASE("median_filter equals a brute-force median with replicate border") {
  lcec::Random rng(73);
  for (const auto& size : {std::pair<int, int>{70, 9}, {3, 2}, {1, 5}, {129, 3}}) {
    Image<float> image(size.first, size.second, 1);
    for (std::size_t i = 0; i < image.size(); ++i) image.data()[i] = static_cast<float>(std::floor(rng.uniform(0.0, 8.0)) / 8);  // ties
    for (const int k : {3, 5}) {
      const Image<float> got = lcec::median_filter(image, k);
      for (int y = 0; y < image.height(); ++y) {
        for (int x = 0; x < image.width(); ++x) {
          std::vector<float> window;
          for (int j = -k / 2; j <= k / 2; ++j)
            for (int i = -k / 2; i <= k / 2; ++i)
              window.push_back(image(std::clamp(x + i, 0, image.width() - 1), std::clamp(y + j, 0, image.height() - 1)));
          std::nth_element(window.begin(), window.begin() + static_cast<long>(window.size() / 2), window.end());
          CHECK(got(x, y) == window[window.size() / 2]);
        }
      }
    }
  }
  CHECK(contains(message_of<lcec::InvalidArgument>([] { (void)lcec::median_filter(Image<float>(3, 3, 1), 4); }), "size must be 3 or 5"));
}
