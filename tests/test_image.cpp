#include "lcec/core/image.hpp"

#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <utility>
#include <vector>

TEST_CASE("image layout is row-major with interleaved channels") {
  lcec::Image<float> image(4, 3, 2, 0.25f);
  CHECK(image.width() == 4);
  CHECK(image.height() == 3);
  CHECK(image.channels() == 2);
  CHECK(image.size() == 24);
  CHECK(image(3, 2, 1) == 0.25f);
  image(2, 1, 1) = 9.0f;
  CHECK(image.data()[(1 * 4 + 2) * 2 + 1] == 9.0f);
  CHECK(image.row(1)[2 * 2 + 1] == 9.0f);
  CHECK(image.contains(3, 2));
  CHECK_FALSE(image.contains(4, 0));
  CHECK_FALSE(image.contains(0, -1));
  CHECK_THROWS_WITH_AS(image.at(4, 0), doctest::Contains("(4, 0, 0) outside 4x3x2"), lcec::InvalidArgument);
  CHECK_THROWS_AS(image.at(0, 0, 2), lcec::InvalidArgument);
  CHECK(lcec::Image<int>().empty());
}

TEST_CASE("bad image sizes are rejected with the size in the message") {
  CHECK_THROWS_WITH_AS(lcec::Image<float>(-1, 3), doctest::Contains("-1x3"), lcec::InvalidArgument);
  CHECK_THROWS_WITH_AS(lcec::Image<float>(2, 3, 5), doctest::Contains("channels"), lcec::InvalidArgument);
  CHECK_THROWS_AS(lcec::Image<float>(2, 3, 0), lcec::InvalidArgument);
}

TEST_CASE("grey and float conversions") {
  lcec::Image<lcec::Rgb8> rgb(3, 1);
  rgb(0, 0) = {255, 255, 255};
  rgb(1, 0) = {255, 0, 0};
  rgb(2, 0) = {10, 20, 30};
  const lcec::Image<float> grey = lcec::to_grey(rgb);
  REQUIRE(grey.channels() == 1);
  CHECK(grey(0, 0) == doctest::Approx(1.0f).epsilon(1e-6));
  CHECK(grey(1, 0) == doctest::Approx(0.299f).epsilon(1e-6));
  CHECK(grey(2, 0) == doctest::Approx((0.299f * 10 + 0.587f * 20 + 0.114f * 30) / 255.0f).epsilon(1e-6));

  const lcec::Image<float> colour = lcec::to_float(rgb);
  REQUIRE(colour.channels() == 3);
  CHECK(colour(1, 0, 0) == 1.0f);
  CHECK(colour(1, 0, 1) == 0.0f);
  CHECK(colour(2, 0, 2) == doctest::Approx(30.0f / 255.0f));

  lcec::Image<std::uint8_t> grey8(2, 2, 1, 51);
  CHECK(lcec::to_grey(grey8)(1, 1) == doctest::Approx(0.2f));
  CHECK_THROWS_WITH_AS(lcec::to_grey(lcec::Image<std::uint8_t>(2, 2, 3)), doctest::Contains("3 channels"), lcec::InvalidArgument);
}

namespace {

/// Brute-force twin of resize_area: each output pixel integrates the input over its
/// footprint [x W/w, (x+1) W/w) x [y H/h, (y+1) H/h), overlap computed pixel by pixel.
std::vector<double> area_mean_brute_force(const lcec::Image<lcec::Rgb8>& in, int w, int h, int x, int y) {
  const double sx = static_cast<double>(in.width()) / w, sy = static_cast<double>(in.height()) / h;
  std::vector<double> sum(3, 0.0);
  for (int v = 0; v < in.height(); ++v) {
    const double oy = std::max(0.0, std::min((y + 1) * sy, v + 1.0) - std::max(y * sy, static_cast<double>(v)));
    for (int u = 0; u < in.width(); ++u) {
      const double ox = std::max(0.0, std::min((x + 1) * sx, u + 1.0) - std::max(x * sx, static_cast<double>(u)));
      const lcec::Rgb8 p = in(u, v);
      sum[0] += ox * oy * p.r;
      sum[1] += ox * oy * p.g;
      sum[2] += ox * oy * p.b;
    }
  }
  for (double& s : sum) s /= sx * sy;
  return sum;
}

}  // namespace

TEST_CASE("resize_area equals its brute-force twin on non-integer factors") {
  lcec::Image<lcec::Rgb8> in(37, 23);
  for (int y = 0; y < in.height(); ++y) {
    for (int x = 0; x < in.width(); ++x) {
      in(x, y) = lcec::Rgb8{static_cast<std::uint8_t>((x * 37 + y * 11) % 256), static_cast<std::uint8_t>((x * y * 7) % 256),
                            static_cast<std::uint8_t>(x % 2 == 0 ? 255 : 0)};
    }
  }
  for (const auto& [w, h] : std::vector<std::pair<int, int>>{{37, 23}, {25, 16}, {12, 7}, {1, 1}, {36, 22}}) {
    const lcec::Image<lcec::Rgb8> out = lcec::resize_area(in, w, h);
    REQUIRE(out.width() == w);
    REQUIRE(out.height() == h);
    for (int y = 0; y < h; ++y) {
      for (int x = 0; x < w; ++x) {
        const std::vector<double> expected = area_mean_brute_force(in, w, h, x, y);
        CAPTURE(w);
        CAPTURE(x);
        CAPTURE(y);
        // rounding to the nearest byte, float accumulation
        CHECK(std::abs(out(x, y).r - expected[0]) <= 0.51);
        CHECK(std::abs(out(x, y).g - expected[1]) <= 0.51);
        CHECK(std::abs(out(x, y).b - expected[2]) <= 0.51);
      }
    }
  }
  // the same size is the identity; a factor of 2 is the mean of each 2x2 block
  const lcec::Image<lcec::Rgb8> same = lcec::resize_area(in, 37, 23);
  CHECK(same(5, 7) == in(5, 7));
  lcec::Image<lcec::Rgb8> blocks(4, 2);
  blocks(0, 0) = {0, 0, 0};
  blocks(1, 0) = {100, 0, 0};
  blocks(0, 1) = {100, 0, 0};
  blocks(1, 1) = {200, 0, 0};
  CHECK(lcec::resize_area(blocks, 2, 1)(0, 0).r == 100);
}

TEST_CASE("resize_area rejects empty inputs and sizes it cannot average to") {
  CHECK_THROWS_WITH_AS(lcec::resize_area(lcec::Image<lcec::Rgb8>(), 1, 1), doctest::Contains("empty"), lcec::InvalidArgument);
  const lcec::Image<lcec::Rgb8> in(10, 10);
  CHECK_THROWS_WITH_AS(lcec::resize_area(in, 11, 5), doctest::Contains("10x10"), lcec::InvalidArgument);
  CHECK_THROWS_AS(lcec::resize_area(in, 0, 5), lcec::InvalidArgument);
}
