// Distance transforms (lcec/alignment/distance_transform.hpp): the squared EDT against a
// brute-force oracle, exactly (integer squared distances stored as float), on random binary
// images of many shapes and densities incl. empty (+inf), one pixel, full, 1xN and Nx1; the
// oriented DTs against the same oracle on the accepted bins, and capped (max_distance) against
// min(exact, cap); DistanceField sampling (value, gradient vs central differences, scale,
// borders, outside) and bad input.

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <doctest/doctest.h>
#include <limits>
#include <string>
#include <utility>
#include <vector>

#include "lcec/alignment/distance_transform.hpp"
#include "lcec/alignment/image_edges.hpp"
#include "lcec/core/error.hpp"
#include "lcec/core/image.hpp"
#include "lcec/core/random.hpp"
#include "test_helpers.hpp"

namespace {

using lcec::Image;
using lcec::test::contains;
using lcec::test::message_of;
constexpr float kInf = std::numeric_limits<float>::infinity();

int uniform_int(lcec::Random& rng, int lo, int hi) { return lo + static_cast<int>(rng.below(static_cast<std::uint32_t>(hi - lo + 1))); }

/// Oracle: min over all feature pixels of the integer squared distance; +inf without any.
Image<float> brute_force(const Image<std::uint8_t>& features) {
  const int w = features.width(), h = features.height();
  std::vector<std::pair<int, int>> points;
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      if (features(x, y) != 0) points.emplace_back(x, y);
  Image<float> out(w, h, 1, kInf);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      long best = -1;
      for (const auto& [px, py] : points) {
        const long d = long(x - px) * (x - px) + long(y - py) * (y - py);
        if (best < 0 || d < best) best = d;
      }
      if (best >= 0) out(x, y) = static_cast<float>(best);
    }
  }
  return out;
}

Image<std::uint8_t> random_binary(lcec::Random& rng, int w, int h, double density) {
  Image<std::uint8_t> image(w, h, 1);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) image(x, y) = rng.uniform(0.0, 1.0) < density ? static_cast<std::uint8_t>(1 + (x + y) % 200) : 0;
  return image;
}

/// First pixel where a and b differ (bit-exact, inf == inf), or "" when equal.
std::string first_difference(const Image<float>& a, const Image<float>& b) {
  if (a.width() != b.width() || a.height() != b.height()) return "size differs";
  for (int y = 0; y < a.height(); ++y)
    for (int x = 0; x < a.width(); ++x)
      if (!(a(x, y) == b(x, y))) {
        return "pixel (" + std::to_string(x) + ", " + std::to_string(y) + "): " + std::to_string(a(x, y)) + " vs " + std::to_string(b(x, y));
      }
  return {};
}

}  // namespace

TEST_CASE("squared_distance_transform equals the brute force exactly on random binary images") {
  lcec::Random rng(61);
  const int sizes[][2] = {{1, 1}, {1, 17}, {23, 1}, {2, 2}, {7, 5}, {31, 29}, {64, 16}, {13, 57}, {100, 3}};
  const double densities[] = {0.0, 0.002, 0.02, 0.2, 0.7, 1.0};
  lcec::DistanceTransformWorkspace workspace;  // reused across every size: must not leak state
  Image<float> reused;
  int cases = 0;
  for (const auto& size : sizes) {
    for (const double density : densities) {
      for (int rep = 0; rep < 3; ++rep) {
        const Image<std::uint8_t> features = random_binary(rng, size[0], size[1], density);
        const Image<float> expected = brute_force(features);
        const Image<float> got = lcec::squared_distance_transform(features);
        INFO("size " << size[0] << "x" << size[1] << " density " << density << " rep " << rep);
        const std::string diff = first_difference(got, expected);
        CHECK_MESSAGE(diff.empty(), diff);
        lcec::squared_distance_transform(features, reused, workspace);
        CHECK(first_difference(reused, expected).empty());
        // The Euclidean DT is the float sqrt of the same values.
        const Image<float> euclid = lcec::distance_transform(features);
        Image<float> sqrt_expected = expected;
        for (std::size_t i = 0; i < sqrt_expected.size(); ++i) sqrt_expected.data()[i] = std::sqrt(sqrt_expected.data()[i]);
        CHECK(first_difference(euclid, sqrt_expected).empty());
        ++cases;
      }
    }
  }
  CHECK(cases == 9 * 6 * 3);
}

TEST_CASE("distance transform special cases: empty, one pixel, full, lines") {
  SUBCASE("no feature pixel: +inf everywhere") {
    const Image<std::uint8_t> none(9, 4, 1, 0);
    const Image<float> d = lcec::distance_transform(none);
    for (std::size_t i = 0; i < d.size(); ++i) CHECK(d.data()[i] == kInf);
    const Image<float> d2 = lcec::squared_distance_transform(Image<std::uint8_t>(1, 1, 1, 0));
    CHECK(d2(0, 0) == kInf);
  }
  SUBCASE("one pixel: the analytic distance") {
    Image<std::uint8_t> one(15, 11, 1, 0);
    one(4, 7) = 255;
    const Image<float> d = lcec::squared_distance_transform(one);
    for (int y = 0; y < 11; ++y)
      for (int x = 0; x < 15; ++x) CHECK(d(x, y) == static_cast<float>((x - 4) * (x - 4) + (y - 7) * (y - 7)));
  }
  SUBCASE("full: zero everywhere") {
    const Image<float> d = lcec::distance_transform(Image<std::uint8_t>(6, 5, 1, 1));
    for (std::size_t i = 0; i < d.size(); ++i) CHECK(d.data()[i] == 0.0f);
  }
  SUBCASE("1xN and Nx1") {
    Image<std::uint8_t> row(10, 1, 1, 0), col(1, 10, 1, 0);
    row(2, 0) = 1;
    row(8, 0) = 1;
    col(0, 0) = 1;
    const Image<float> dr = lcec::distance_transform(row), dc = lcec::squared_distance_transform(col);
    const float expected_row[] = {2, 1, 0, 1, 2, 3, 2, 1, 0, 1};
    for (int x = 0; x < 10; ++x) CHECK(dr(x, 0) == expected_row[x]);
    for (int y = 0; y < 10; ++y) CHECK(dc(0, y) == static_cast<float>(y * y));
  }
}

TEST_CASE("oriented_distance_transforms: bin b sees the edges of bins b-1, b, b+1") {
  lcec::Random rng(62);
  for (const int bins : {8, 4, 3, 2, 1}) {
    lcec::EdgeMap edges;
    edges.bins = bins;
    edges.edges = Image<std::uint8_t>(37, 23, 1, 0);
    edges.orientation = Image<std::uint8_t>(37, 23, 1, 0);
    for (int y = 0; y < 23; ++y) {
      for (int x = 0; x < 37; ++x) {
        if (rng.uniform(0.0, 1.0) < 0.04) {
          edges.edges(x, y) = 1;
          edges.orientation(x, y) = static_cast<std::uint8_t>(uniform_int(rng, 0, bins - 1));
          ++edges.count;
        } else if (rng.uniform(0.0, 1.0) < 0.1) {
          edges.orientation(x, y) = static_cast<std::uint8_t>(uniform_int(rng, 0, 200));  // ignored off edges
        }
      }
    }
    lcec::DistanceTransformWorkspace workspace;
    std::vector<Image<float>> reused(2);  // wrong count and sizes: resized
    lcec::oriented_distance_transforms(edges, reused, workspace);
    const std::vector<Image<float>> dts = lcec::oriented_distance_transforms(edges);
    REQUIRE(dts.size() == static_cast<std::size_t>(bins));
    REQUIRE(reused.size() == static_cast<std::size_t>(bins));
    for (int b = 0; b < bins; ++b) {
      Image<std::uint8_t> accepted(37, 23, 1, 0);
      for (int y = 0; y < 23; ++y) {
        for (int x = 0; x < 37; ++x) {
          const int o = edges.orientation(x, y);
          const int delta = ((o - b) % bins + bins) % bins;
          if (edges.edges(x, y) != 0 && (delta == 0 || delta == 1 || delta == bins - 1)) accepted(x, y) = 1;
        }
      }
      Image<float> expected = brute_force(accepted);
      for (std::size_t i = 0; i < expected.size(); ++i) expected.data()[i] = std::sqrt(expected.data()[i]);
      INFO("bins " << bins << " bin " << b);
      const std::string diff = first_difference(dts[static_cast<std::size_t>(b)], expected);
      CHECK_MESSAGE(diff.empty(), diff);
      CHECK(first_difference(reused[static_cast<std::size_t>(b)], expected).empty());
    }
  }
  SUBCASE("no edge of a bin's three bins: +inf") {
    lcec::EdgeMap edges;
    edges.edges = Image<std::uint8_t>(5, 5, 1, 0);
    edges.orientation = Image<std::uint8_t>(5, 5, 1, 0);
    edges.edges(2, 2) = 1;
    edges.orientation(2, 2) = 0;  // seen by bins 7, 0, 1 only
    const std::vector<Image<float>> dts = lcec::oriented_distance_transforms(edges);
    CHECK(dts[0](0, 0) == doctest::Approx(std::sqrt(8.0)));
    CHECK(dts[1](2, 2) == 0.0f);
    CHECK(dts[7](4, 4) == doctest::Approx(std::sqrt(8.0)));
    for (int b = 2; b <= 6; ++b) CHECK(dts[static_cast<std::size_t>(b)](2, 2) == kInf);
  }
}

TEST_CASE("oriented_distance_transforms with max_distance: min(exact DT, cap), bit for bit") {
  // Random edge maps of several shapes (1-pixel wide and tall too) and densities, caps from 1
  // to beyond the image: the windowed minimum must give exactly min(exact DT, cap), also where
  // a bin has no edge at all (cap everywhere).
  lcec::Random rng(63);
  for (const auto& [w, h] : {std::pair{37, 23}, std::pair{1, 19}, std::pair{17, 1}, std::pair{64, 48}, std::pair{5, 5}}) {
    for (const double density : {0.0, 0.003, 0.03, 0.3}) {
      lcec::EdgeMap edges;
      edges.edges = Image<std::uint8_t>(w, h, 1, 0);
      edges.orientation = Image<std::uint8_t>(w, h, 1, 0);
      for (int y = 0; y < h; ++y) {
        for (int x = 0; x < w; ++x) {
          if (rng.uniform(0.0, 1.0) >= density) continue;
          edges.edges(x, y) = 1;
          edges.orientation(x, y) = static_cast<std::uint8_t>(uniform_int(rng, 0, 7));
          ++edges.count;
        }
      }
      const std::vector<Image<float>> exact = lcec::oriented_distance_transforms(edges);
      lcec::DistanceTransformWorkspace workspace;  // shared across caps: buffers resized as needed
      for (const int cap : {1, 2, 3, 7, 12, 100}) {
        std::vector<Image<float>> capped;
        lcec::oriented_distance_transforms(edges, capped, workspace, cap);
        REQUIRE(capped.size() == exact.size());
        for (std::size_t b = 0; b < exact.size(); ++b) {
          Image<float> expected = exact[b];
          for (std::size_t i = 0; i < expected.size(); ++i) expected.data()[i] = std::min(expected.data()[i], static_cast<float>(cap));
          INFO(w << "x" << h << " density " << density << " cap " << cap << " bin " << b);
          const std::string diff = first_difference(capped[b], expected);
          CHECK_MESSAGE(diff.empty(), diff);
        }
      }
    }
  }
  CHECK(contains(message_of<lcec::InvalidArgument>([] {
                   lcec::EdgeMap edges;
                   edges.edges = Image<std::uint8_t>(4, 4, 1, 0);
                   edges.orientation = Image<std::uint8_t>(4, 4, 1, 0);
                   (void)lcec::oriented_distance_transforms(edges, -1);
                 }),
                 "max_distance must be >= 0"));
}

TEST_CASE("DistanceField: bilinear value, gradient vs central differences, scale, borders") {
  lcec::Random rng(63);
  const Image<std::uint8_t> features = random_binary(rng, 41, 27, 0.01);
  const Image<float> dt = lcec::distance_transform(features);
  for (const double scale : {1.0, 2.0, 4.0}) {
    const lcec::DistanceField field{dt, scale};
    INFO("scale " << scale);
    // At integer level coordinates the value is the DT times the scale.
    for (int k = 0; k < 50; ++k) {
      const int u = uniform_int(rng, 0, 40), v = uniform_int(rng, 0, 26);
      double value = -1;
      REQUIRE(field.sample(u * scale, v * scale, value));
      CHECK(value == doctest::Approx(scale * dt(u, v)).epsilon(1e-12));
    }
    // Gradient = central differences of the sampled value in full-resolution coordinates,
    // inside a cell (fractional parts away from 0 and 1 by more than the step).
    const double step = 1e-4 * scale;
    for (int k = 0; k < 300; ++k) {
      const double u = uniform_int(rng, 0, 39) + rng.uniform(0.05, 0.95), v = uniform_int(rng, 0, 25) + rng.uniform(0.05, 0.95);
      const double x = u * scale, y = v * scale;
      double value = 0, vxp = 0, vxm = 0, vyp = 0, vym = 0;
      Eigen::Vector2d gradient;
      REQUIRE(field.sample(x, y, value, gradient));
      REQUIRE(field.sample(x + step, y, vxp));
      REQUIRE(field.sample(x - step, y, vxm));
      REQUIRE(field.sample(x, y + step, vyp));
      REQUIRE(field.sample(x, y - step, vym));
      const Eigen::Vector2d numeric((vxp - vxm) / (2 * step), (vyp - vym) / (2 * step));
      LCEC_CHECK_NEAR(gradient, numeric, 1e-6);
      double value_only = 0;
      REQUIRE(field.sample(x, y, value_only));
      CHECK(value_only == value);
    }
  }
  SUBCASE("integer coordinates use the right / lower cell; the last column / row the one before") {
    Image<float> d(3, 2, 1);
    d(0, 0) = 0;
    d(1, 0) = 1;
    d(2, 0) = 5;
    d(0, 1) = 2;
    d(1, 1) = 4;
    d(2, 1) = 3;
    const lcec::DistanceField field{d, 1.0};
    double value = 0;
    Eigen::Vector2d g;
    REQUIRE(field.sample(1.0, 0.0, value, g));
    CHECK(value == 1.0);
    CHECK(g.x() == doctest::Approx(4.0));  // cell [1, 2]: 5 - 1
    CHECK(g.y() == doctest::Approx(3.0));  // 4 - 1
    REQUIRE(field.sample(2.0, 1.0, value, g));  // corner: cell [1, 2] x [0, 1]
    CHECK(value == 3.0);
    CHECK(g.x() == doctest::Approx(-1.0));  // 3 - 4 on the lower row
    CHECK(g.y() == doctest::Approx(-2.0));  // 3 - 5
    REQUIRE(field.sample(0.5, 0.5, value, g));
    CHECK(value == doctest::Approx((0 + 1 + 2 + 4) / 4.0));
  }
  SUBCASE("outside, NaN and empty: false, outputs untouched") {
    const lcec::DistanceField field{dt, 2.0};
    double value = 123;
    Eigen::Vector2d g(7, 8);
    CHECK_FALSE(field.sample(-1e-9, 3, value, g));
    CHECK_FALSE(field.sample(3, -0.5, value));
    CHECK_FALSE(field.sample(2.0 * 40 + 1e-6, 3, value, g));
    CHECK_FALSE(field.sample(3, 2.0 * 26 + 0.1, value, g));
    CHECK_FALSE(field.sample(std::nan(""), 3, value, g));
    CHECK_FALSE(field.sample(3, std::nan(""), value));
    CHECK(value == 123);
    CHECK(g == Eigen::Vector2d(7, 8));
    CHECK(field.sample(2.0 * 40, 2.0 * 26, value, g));  // the far corner is inside
    const lcec::DistanceField empty{};
    CHECK_FALSE(empty.sample(0, 0, value));
  }
  SUBCASE("a field without features samples to +inf with a zero gradient") {
    const lcec::DistanceField field{lcec::distance_transform(Image<std::uint8_t>(4, 4, 1, 0)), 1.0};
    double value = 0;
    Eigen::Vector2d g(1, 1);
    REQUIRE(field.sample(1.5, 2.25, value, g));
    CHECK(value == std::numeric_limits<double>::infinity());
    CHECK(g == Eigen::Vector2d::Zero());
  }
  SUBCASE("1-pixel-wide field: zero gradient along that axis") {
    Image<float> d(1, 3, 1);
    d(0, 0) = 1;
    d(0, 1) = 2;
    d(0, 2) = 4;
    const lcec::DistanceField field{d, 1.0};
    double value = 0;
    Eigen::Vector2d g;
    REQUIRE(field.sample(0.0, 1.5, value, g));
    CHECK(value == doctest::Approx(3.0));
    CHECK(g.x() == 0.0);
    CHECK(g.y() == doctest::Approx(2.0));
    CHECK_FALSE(field.sample(0.1, 1.5, value, g));
  }
}

TEST_CASE("distance transforms: bad input names the input") {
  CHECK(contains(message_of<lcec::InvalidArgument>([] { (void)lcec::distance_transform(Image<std::uint8_t>()); }), "features image is empty"));
  CHECK(contains(message_of<lcec::InvalidArgument>([] { (void)lcec::squared_distance_transform(Image<std::uint8_t>(3, 3, 2)); }),
                 "must have 1 channel"));
  lcec::EdgeMap edges;
  CHECK(contains(message_of<lcec::InvalidArgument>([&] { (void)lcec::oriented_distance_transforms(edges); }), "features image is empty"));
  edges.edges = Image<std::uint8_t>(4, 4, 1, 0);
  edges.orientation = Image<std::uint8_t>(4, 3, 1, 0);
  CHECK(contains(message_of<lcec::InvalidArgument>([&] { (void)lcec::oriented_distance_transforms(edges); }), "orientation image is 4x3"));
  edges.orientation = Image<std::uint8_t>(4, 4, 1, 0);
  edges.edges(1, 1) = 1;
  edges.orientation(1, 1) = 8;
  CHECK(contains(message_of<lcec::InvalidArgument>([&] { (void)lcec::oriented_distance_transforms(edges); }), "orientation bin 8 >= bins (8)"));
  edges.orientation(1, 1) = 0;
  edges.bins = 0;
  CHECK(contains(message_of<lcec::InvalidArgument>([&] { (void)lcec::oriented_distance_transforms(edges); }), "bins must be in [1, 32]"));
}
