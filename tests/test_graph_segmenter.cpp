// Tests of the graph-based (Felzenszwalb–Huttenlocher) segmenter: recovery of known regions,
// the min_size merge, multi-channel weights, a brute-force reference of the same algorithm,
// the GraphSegmenter's mask-area filter, channels() and option validation.

#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <limits>
#include <map>
#include <set>
#include <thread>
#include <utility>
#include <vector>

#include "lcec/core/random.hpp"
#include "lcec/segmentation/graph_segmenter.hpp"
#include "test_helpers.hpp"

namespace {

using lcec::FelzenszwalbOptions;
using lcec::GraphSegmenter;
using lcec::GraphSegmenterOptions;
using lcec::Image;
using lcec::ImageKind;

int label_count(const Image<std::int32_t>& labels) {
  std::int32_t max_label = -1;
  for (std::size_t i = 0; i < labels.size(); ++i) max_label = std::max(max_label, labels.data()[i]);
  return max_label + 1;
}

/// Four quadrants of distinct colours plus Gaussian noise of `noise` (image units).
Image<float> four_quadrants(int w, int h, double noise, std::uint64_t seed) {
  const float colours[4][3] = {{0.9f, 0.1f, 0.1f}, {0.1f, 0.8f, 0.2f}, {0.2f, 0.2f, 0.9f}, {0.9f, 0.9f, 0.2f}};
  lcec::Random rng(seed);
  Image<float> image(w, h, 3);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      const int q = (x >= w / 2 ? 1 : 0) + (y >= h / 2 ? 2 : 0);
      for (int c = 0; c < 3; ++c) image(x, y, c) = colours[q][c] + static_cast<float>(noise * rng.normal());
    }
  }
  return image;
}

/// Brute-force reference of the same algorithm: explicit edge list in id order, stable sort
/// by weight, components as a per-pixel label relabelled on every merge (O(E * N)).
Image<std::int32_t> reference_labels(const Image<float>& image, float k, int min_size) {
  const int w = image.width(), h = image.height(), ch = image.channels();
  const int n = w * h;
  struct Edge {
    int p, q;
    float weight;
  };
  auto weight = [&](int p, int q) {
    float d2 = 0.0f;
    for (int c = 0; c < ch; ++c) {
      const float d = image.data()[p * ch + c] - image.data()[q * ch + c];
      d2 += d * d;
    }
    return std::sqrt(d2) * 255.0f;
  };
  std::vector<Edge> edges;
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      const int p = y * w + x;
      if (x + 1 < w) edges.push_back({p, p + 1, weight(p, p + 1)});
      if (y + 1 < h) edges.push_back({p, p + w, weight(p, p + w)});
      if (x + 1 < w && y + 1 < h) edges.push_back({p, p + w + 1, weight(p, p + w + 1)});
      if (x + 1 < w && y > 0) edges.push_back({p, p - w + 1, weight(p, p - w + 1)});
    }
  }
  std::stable_sort(edges.begin(), edges.end(), [](const Edge& a, const Edge& b) { return a.weight < b.weight; });

  std::vector<int> comp(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) comp[static_cast<std::size_t>(i)] = i;
  std::vector<float> internal(static_cast<std::size_t>(n), 0.0f);
  auto size_of = [&](int c) { return static_cast<int>(std::count(comp.begin(), comp.end(), c)); };
  auto merge = [&](int into, int from) {
    for (int& c : comp) {
      if (c == from) c = into;
    }
  };
  for (const Edge& e : edges) {
    const int a = comp[static_cast<std::size_t>(e.p)], b = comp[static_cast<std::size_t>(e.q)];
    if (a == b) continue;
    const float ta = internal[static_cast<std::size_t>(a)] + k / static_cast<float>(size_of(a));
    const float tb = internal[static_cast<std::size_t>(b)] + k / static_cast<float>(size_of(b));
    if (e.weight <= ta && e.weight <= tb) {
      merge(a, b);
      internal[static_cast<std::size_t>(a)] = e.weight;  // the largest MST edge so far
    }
  }
  for (const Edge& e : edges) {
    const int a = comp[static_cast<std::size_t>(e.p)], b = comp[static_cast<std::size_t>(e.q)];
    if (a != b && (size_of(a) < min_size || size_of(b) < min_size)) merge(a, b);
  }
  Image<std::int32_t> labels(w, h, 1, -1);
  std::map<int, int> relabel;
  for (int p = 0; p < n; ++p) {
    auto it = relabel.find(comp[static_cast<std::size_t>(p)]);
    if (it == relabel.end()) it = relabel.emplace(comp[static_cast<std::size_t>(p)], static_cast<int>(relabel.size())).first;
    labels.data()[p] = it->second;
  }
  return labels;
}

std::vector<std::int32_t> as_vector(const Image<std::int32_t>& labels) {
  return std::vector<std::int32_t>(labels.data(), labels.data() + labels.size());
}

}  // namespace

TEST_CASE("felzenszwalb_labels recovers four noisy coloured quadrants") {
  const int w = 160, h = 120;
  const Image<float> image = four_quadrants(w, h, 0.02, 11);
  const Image<std::int32_t> labels = lcec::felzenszwalb_labels(image, FelzenszwalbOptions{});
  std::set<std::int32_t> majority_labels;
  for (int q = 0; q < 4; ++q) {
    std::map<std::int32_t, int> votes;
    int total = 0;
    for (int y = 0; y < h; ++y) {
      for (int x = 0; x < w; ++x) {
        if ((x >= w / 2 ? 1 : 0) + (y >= h / 2 ? 2 : 0) != q) continue;
        ++votes[labels(x, y)];
        ++total;
      }
    }
    const auto best = std::max_element(votes.begin(), votes.end(), [](const auto& a, const auto& b) { return a.second < b.second; });
    CAPTURE(q);
    CHECK(best->second >= 0.95 * total);
    majority_labels.insert(best->first);
  }
  CHECK(majority_labels.size() == 4);
  // Labels are 0..n-1 in raster order of first appearance: pixel (0, 0) has label 0.
  CHECK(labels(0, 0) == 0);
  // Deterministic.
  CHECK(as_vector(lcec::felzenszwalb_labels(image, FelzenszwalbOptions{})) == as_vector(labels));
}

TEST_CASE("felzenszwalb_labels: labels are in raster order of first appearance") {
  const Image<std::int32_t> labels = lcec::felzenszwalb_labels(four_quadrants(64, 48, 0.0, 1), FelzenszwalbOptions{100.0, 0.0, 10});
  REQUIRE(label_count(labels) == 4);
  std::int32_t next = 0;
  for (std::size_t i = 0; i < labels.size(); ++i) {
    CHECK(labels.data()[i] <= next);
    if (labels.data()[i] == next) ++next;
  }
}

TEST_CASE("felzenszwalb_labels: min_size merges tiny specks") {
  Image<float> image(80, 60, 1, 0.3f);
  const int specks[][2] = {{10, 10}, {40, 20}, {60, 45}, {20, 50}};
  for (const auto& s : specks) {
    for (int dy = 0; dy < 3; ++dy) {
      for (int dx = 0; dx < 3; ++dx) image(s[0] + dx, s[1] + dy) = 0.95f;
    }
  }
  FelzenszwalbOptions options;
  options.sigma = 0.0;
  options.min_size = 0;
  CHECK(label_count(lcec::felzenszwalb_labels(image, options)) == 5);
  options.min_size = 150;
  CHECK(label_count(lcec::felzenszwalb_labels(image, options)) == 1);
  options.sigma = 0.8;  // blurred specks too
  CHECK(label_count(lcec::felzenszwalb_labels(image, options)) == 1);
}

TEST_CASE("felzenszwalb_labels: a 2-channel image segments by the second channel when the first is flat") {
  const int w = 60, h = 40;
  Image<float> image(w, h, 2);
  lcec::Random rng(7);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      image(x, y, 0) = 0.5f;
      image(x, y, 1) = (x < 25 ? 0.2f : 0.8f) + static_cast<float>(0.01 * rng.normal());
    }
  }
  const Image<std::int32_t> labels = lcec::felzenszwalb_labels(image, FelzenszwalbOptions{200.0, 0.8, 150});
  REQUIRE(label_count(labels) == 2);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) CHECK(labels(x, y) == (x < 25 ? 0 : 1));
  }
}

TEST_CASE("felzenszwalb_labels on a hand-checkable 6x5 image") {
  // Left three columns black, right three columns grey 0.5: weight 0 inside each half,
  // 127.5 across. With k = 10 a half of 15 pixels has threshold 0 + 10/15 < 127.5, so the
  // halves stay apart; with k = 10000 the threshold 10000/15 exceeds 127.5 and they merge.
  Image<float> image(6, 5, 1, 0.0f);
  for (int y = 0; y < 5; ++y) {
    for (int x = 3; x < 6; ++x) image(x, y) = 0.5f;
  }
  const Image<std::int32_t> split = lcec::felzenszwalb_labels(image, FelzenszwalbOptions{10.0, 0.0, 0});
  for (int y = 0; y < 5; ++y) {
    for (int x = 0; x < 6; ++x) CHECK(split(x, y) == (x < 3 ? 0 : 1));
  }
  CHECK(label_count(lcec::felzenszwalb_labels(image, FelzenszwalbOptions{10000.0, 0.0, 0})) == 1);
  // min_size 16 > 15 forces the merge even with k = 10.
  CHECK(label_count(lcec::felzenszwalb_labels(image, FelzenszwalbOptions{10.0, 0.0, 16})) == 1);
  CHECK(as_vector(split) == as_vector(reference_labels(image, 10.0f, 0)));
}

TEST_CASE("felzenszwalb_labels matches a brute-force reference on tiny images with ties") {
  // Values on a coarse grid (multiples of 1/4) make many equal edge weights, so the tie
  // order (edge id) matters and is checked too.
  const float ks[] = {0.0f, 20.0f, 150.0f, 600.0f};
  const int min_sizes[] = {0, 3, 8};
  int cases = 0;
  for (std::uint64_t seed = 0; seed < 12; ++seed) {
    lcec::Random rng(100 + seed);
    const int w = 5 + static_cast<int>(rng.below(4)), h = 4 + static_cast<int>(rng.below(4));
    const int ch = 1 + static_cast<int>(rng.below(3));
    Image<float> image(w, h, ch);
    for (std::size_t i = 0; i < image.size(); ++i) image.data()[i] = static_cast<float>(rng.below(5)) * 0.25f;
    for (const float k : ks) {
      for (const int min_size : min_sizes) {
        CAPTURE(seed);
        CAPTURE(k);
        CAPTURE(min_size);
        const Image<std::int32_t> fast = lcec::felzenszwalb_labels(image, FelzenszwalbOptions{k, 0.0, min_size});
        CHECK(as_vector(fast) == as_vector(reference_labels(image, k, min_size)));
        ++cases;
      }
    }
  }
  CHECK(cases == 144);
}

TEST_CASE("felzenszwalb_labels: single pixel, single row and constant images") {
  CHECK(label_count(lcec::felzenszwalb_labels(Image<float>(1, 1, 1, 0.5f))) == 1);
  CHECK(label_count(lcec::felzenszwalb_labels(Image<float>(50, 1, 3, 0.5f))) == 1);
  CHECK(label_count(lcec::felzenszwalb_labels(Image<float>(30, 20, 4, 0.1f))) == 1);
}

TEST_CASE("felzenszwalb_labels: bad input") {
  using lcec::InvalidArgument;
  using lcec::test::contains;
  using lcec::test::message_of;
  CHECK(contains(message_of<InvalidArgument>([] { lcec::felzenszwalb_labels(Image<float>{}); }), "empty"));
  Image<float> image(5, 4, 2, 0.5f);
  image(2, 1, 1) = std::numeric_limits<float>::quiet_NaN();
  CHECK(contains(message_of<InvalidArgument>([&] { lcec::felzenszwalb_labels(image); }), "pixel (2, 1) channel 1"));
  image(2, 1, 1) = std::numeric_limits<float>::infinity();
  CHECK(contains(message_of<InvalidArgument>([&] { lcec::felzenszwalb_labels(image); }), "not finite"));
  const Image<float> ok(5, 4, 1, 0.5f);
  CHECK(contains(message_of<InvalidArgument>([&] { lcec::felzenszwalb_labels(ok, FelzenszwalbOptions{-1.0, 0.8, 150}); }), "scale"));
  CHECK(contains(message_of<InvalidArgument>([&] {
                   lcec::felzenszwalb_labels(ok, FelzenszwalbOptions{300.0, std::nan(""), 150});
                 }),
                 "sigma"));
  CHECK(contains(message_of<InvalidArgument>([&] { lcec::felzenszwalb_labels(ok, FelzenszwalbOptions{300.0, 0.8, -1}); }), "min_size"));
}

TEST_CASE("GraphSegmenter drops masks below min_area and above max_area_fraction") {
  // 100x100 = 10000 px; 25 % = 2500. A 15x15 square (225 px < 300) is dropped, a 40x40
  // square (1600 px) is kept, the background (8175 px > 2500) is dropped.
  Image<float> image(100, 100, 3, 0.1f);
  for (int y = 10; y < 25; ++y) {
    for (int x = 10; x < 25; ++x) image(x, y, 0) = 0.9f;
  }
  for (int y = 50; y < 90; ++y) {
    for (int x = 40; x < 80; ++x) image(x, y, 1) = 0.9f;
  }
  GraphSegmenter segmenter;
  segmenter.options.sigma = 0.0;
  const std::vector<lcec::Mask> masks = segmenter(image, ImageKind::camera_rgb);
  REQUIRE(masks.size() == 1);
  CHECK(masks[0].area == 1600);
  CHECK(masks[0].box == lcec::BoxI{40, 50, 40, 40});
  masks[0].validate("masks[0]");

  // With min_area 0 and max_area_fraction 1 all three come back.
  segmenter.options.min_area = 0;
  segmenter.options.max_area_fraction = 1.0;
  CHECK(segmenter(image, ImageKind::camera_rgb).size() == 3);

  // Default sigma 0.8: the blur turns each sharp step into a ramp 2-3 px wide, which becomes
  // its own thin ring segment (as in the original algorithm); every kept mask still obeys the
  // area filter and the square's interior is one of them.
  GraphSegmenter defaults;
  const std::vector<lcec::Mask> blurred = defaults(image, ImageKind::camera_rgb);
  REQUIRE(!blurred.empty());
  for (const lcec::Mask& m : blurred) {
    CHECK(m.area >= 300);
    CHECK(m.area <= 2500);
  }
  CHECK(std::any_of(blurred.begin(), blurred.end(), [](const lcec::Mask& m) { return m.contains(60, 70) && m.area >= 1000; }));
}

TEST_CASE("GraphSegmenter: per-kind scale, channels() and validation") {
  const GraphSegmenter segmenter;
  CHECK(segmenter.channels(ImageKind::camera_rgb) == 3);
  CHECK(segmenter.channels(ImageKind::camera_depth) == 1);
  CHECK(segmenter.channels(ImageKind::lidar_intensity) == 2);
  CHECK(segmenter.channels(ImageKind::lidar_depth) == 2);
  CHECK(segmenter.options.felzenszwalb(ImageKind::camera_rgb).scale == 300.0);
  CHECK(segmenter.options.felzenszwalb(ImageKind::lidar_depth).scale == 200.0);
  CHECK(segmenter.options.felzenszwalb(ImageKind::lidar_intensity).scale == 200.0);
  CHECK(segmenter.options.felzenszwalb(ImageKind::camera_depth).scale == 200.0);
  CHECK(segmenter.options.felzenszwalb(ImageKind::camera_rgb).min_size == 150);
  CHECK(segmenter.options.felzenszwalb(ImageKind::camera_rgb).sigma == 0.8);

  using lcec::InvalidArgument;
  using lcec::test::contains;
  using lcec::test::message_of;
  const Image<float> image(10, 10, 1, 0.5f);
  auto error_for = [&](auto&& edit) {
    GraphSegmenter s;
    edit(s.options);
    return message_of<InvalidArgument>([&] { s(image, ImageKind::lidar_depth); });
  };
  CHECK(contains(error_for([](GraphSegmenterOptions& o) { o.scale_camera_rgb = -1.0; }), "scale_camera_rgb"));
  CHECK(contains(error_for([](GraphSegmenterOptions& o) { o.scale_lidar = std::nan(""); }), "scale_lidar"));
  CHECK(contains(error_for([](GraphSegmenterOptions& o) { o.scale_camera_depth = -2.0; }), "scale_camera_depth"));
  CHECK(contains(error_for([](GraphSegmenterOptions& o) { o.sigma = -0.1; }), "sigma"));
  CHECK(contains(error_for([](GraphSegmenterOptions& o) { o.min_size = -5; }), "min_size"));
  CHECK(contains(error_for([](GraphSegmenterOptions& o) { o.min_area = -1; }), "min_area"));
  CHECK(contains(error_for([](GraphSegmenterOptions& o) { o.max_area_fraction = 0.0; }), "max_area_fraction"));
  CHECK(contains(error_for([](GraphSegmenterOptions& o) { o.max_area_fraction = 1.5; }), "max_area_fraction"));
  CHECK(contains(error_for([](GraphSegmenterOptions& o) { o.lidar_downsample = 0; }), "lidar_downsample"));
  CHECK(contains(error_for([](GraphSegmenterOptions& o) { o.lidar_downsample = 9; }), "lidar_downsample"));
  CHECK(contains(message_of<InvalidArgument>([&] { segmenter(Image<float>{}, ImageKind::camera_rgb); }), "empty"));
}

TEST_CASE("radix_sort_upper32 orders packed keys exactly like std::sort") {
  lcec::Random rng(5);
  std::vector<std::uint64_t> buffer;  // reused from size to size, as the segmenter's workspace is
  for (const std::size_t n : {std::size_t{0}, std::size_t{1}, std::size_t{2}, std::size_t{50000}, std::size_t{1000}}) {
    std::vector<std::uint64_t> keys(n);
    for (std::size_t i = 0; i < n; ++i) {
      // Few distinct weights (many ties), random magnitudes, and ids increasing like the
      // edge builder emits them.
      const float weight = (i % 3 == 0) ? static_cast<float>(rng.below(8)) : static_cast<float>(rng.uniform(0.0, 442.0));
      keys[i] = (static_cast<std::uint64_t>(lcec::detail::float_bits(weight)) << 32) | static_cast<std::uint64_t>(i);
    }
    std::vector<std::uint64_t> expected = keys;
    std::sort(expected.begin(), expected.end());
    lcec::detail::radix_sort_upper32(keys, buffer);
    CAPTURE(n);
    CHECK(keys == expected);
  }
  // All keys in one bin of every pass (identical weights): order kept.
  std::vector<std::uint64_t> same{(std::uint64_t{7} << 32) | 3, (std::uint64_t{7} << 32) | 1};
  lcec::detail::radix_sort_upper32(same, buffer);
  CHECK(same[0] == ((std::uint64_t{7} << 32) | 3));
}

namespace {

/// gaussian_blur into an image of the input's shape.
Image<float> blurred(const Image<float>& image, double sigma) {
  std::vector<float> scratch, samples;
  lcec::detail::gaussian_blur(image, sigma, scratch, samples);
  Image<float> out(image.width(), image.height(), image.channels());
  std::copy(samples.begin(), samples.end(), out.data());
  return out;
}

}  // namespace

TEST_CASE("gaussian_blur keeps constants, preserves the mean of an impulse and is symmetric") {
  Image<float> constant(9, 7, 2, 0.25f);
  const Image<float> blurred_constant = blurred(constant, 0.8);
  for (std::size_t i = 0; i < blurred_constant.size(); ++i) CHECK(blurred_constant.data()[i] == doctest::Approx(0.25f).epsilon(1e-6));
  Image<float> impulse(15, 15, 1, 0.0f);
  impulse(7, 7) = 1.0f;
  const Image<float> spread = blurred(impulse, 1.5);
  double total = 0.0;
  for (std::size_t i = 0; i < spread.size(); ++i) total += spread.data()[i];
  CHECK(total == doctest::Approx(1.0).epsilon(1e-5));
  CHECK(spread(6, 7) == doctest::Approx(spread(8, 7)));
  CHECK(spread(7, 6) == doctest::Approx(spread(7, 8)));
  CHECK(spread(6, 7) == doctest::Approx(spread(7, 6)));
  CHECK(spread(7, 7) > spread(6, 7));
  CHECK(blurred(impulse, 0.0)(7, 7) == 1.0f);
}

TEST_CASE("felzenszwalb_labels: the same labels with the thread's buffers reused from other sizes and channel counts") {
  // The brute-force twin is a first call on a fresh thread: its buffers are empty.
  lcec::Random rng(9);
  const auto noise = [&](int w, int h, int ch) {
    Image<float> image(w, h, ch);
    for (std::size_t i = 0; i < image.size(); ++i) image.data()[i] = static_cast<float>(rng.uniform(0.0, 1.0));
    return image;
  };
  const Image<float> large = noise(120, 90, 3), small = noise(37, 21, 1), medium = noise(80, 60, 2);
  std::vector<Image<std::int32_t>> fresh;
  for (const Image<float>* image : {&large, &small, &medium}) {
    std::thread([&] { fresh.push_back(lcec::felzenszwalb_labels(*image)); }).join();
  }
  // On this thread, in an order that shrinks and regrows every buffer, twice.
  for (int pass = 0; pass < 2; ++pass) {
    const Image<std::int32_t> a = lcec::felzenszwalb_labels(large), b = lcec::felzenszwalb_labels(small), c = lcec::felzenszwalb_labels(medium);
    REQUIRE((a.size() == fresh[0].size() && b.size() == fresh[1].size() && c.size() == fresh[2].size()));
    CHECK(std::equal(a.data(), a.data() + a.size(), fresh[0].data()));
    CHECK(std::equal(b.data(), b.data() + b.size(), fresh[1].data()));
    CHECK(std::equal(c.data(), c.data() + c.size(), fresh[2].data()));
  }
}

namespace {

/// The label image whose pixel (x, y) takes the label of its block (x / factor, y / factor).
Image<std::int32_t> upsampled_labels(const Image<std::int32_t>& small, int factor, int width, int height) {
  Image<std::int32_t> labels(width, height, 1);
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x) labels(x, y) = small(x / factor, y / factor);
  }
  return labels;
}

}  // namespace

TEST_CASE("box_downsample averages each block, partial blocks over the pixels they have") {
  lcec::Random rng(5);
  for (const int factor : {2, 3}) {
    for (const auto& [w, h] : std::vector<std::pair<int, int>>{{7, 5}, {8, 6}, {1, 1}, {5, 1}}) {
      CAPTURE(factor);
      CAPTURE(w);
      CAPTURE(h);
      Image<float> image(w, h, 2);
      for (std::size_t i = 0; i < image.size(); ++i) image.data()[i] = static_cast<float>(rng.uniform());
      const Image<float> small = lcec::detail::box_downsample(image, factor);
      REQUIRE(small.width() == (w + factor - 1) / factor);
      REQUIRE(small.height() == (h + factor - 1) / factor);
      for (int y = 0; y < small.height(); ++y) {
        for (int x = 0; x < small.width(); ++x) {
          for (int c = 0; c < 2; ++c) {
            double sum = 0;
            int count = 0;
            for (int yy = y * factor; yy < std::min(h, (y + 1) * factor); ++yy) {
              for (int xx = x * factor; xx < std::min(w, (x + 1) * factor); ++xx, ++count) sum += image(xx, yy, c);
            }
            CHECK(small(x, y, c) == doctest::Approx(sum / count).epsilon(1e-6));
          }
        }
      }
    }
  }
}

TEST_CASE("block_upsample of the masks of small labels: the masks of the labels brought to full size, in the same order") {
  lcec::Random rng(6);
  int compared = 0;
  for (const int factor : {2, 3}) {
    for (const auto& [w, h] : std::vector<std::pair<int, int>>{{37, 23}, {36, 24}, {1, 1}, {5, 1}, {2, 7}}) {
      for (int trial = 0; trial < 20; ++trial) {
        CAPTURE(factor);
        CAPTURE(w);
        CAPTURE(h);
        CAPTURE(trial);
        const int sw = (w + factor - 1) / factor, sh = (h + factor - 1) / factor;
        // Few labels, so that masks span several blocks and reach the cut edges.
        Image<std::int32_t> small(sw, sh, 1);
        const std::uint32_t labels = 1 + rng.below(4);
        for (std::size_t i = 0; i < small.size(); ++i) small.data()[i] = static_cast<std::int32_t>(rng.below(labels));
        const std::vector<lcec::Mask> expected = lcec::masks_from_labels(upsampled_labels(small, factor, w, h));
        const std::vector<lcec::Mask> from_small = lcec::masks_from_labels(small);
        REQUIRE(from_small.size() == expected.size());
        for (std::size_t m = 0; m < expected.size(); ++m) {
          const lcec::Mask up = lcec::detail::block_upsample(from_small[m], factor, w, h);
          CHECK(up.box == expected[m].box);
          CHECK(up.bits == expected[m].bits);
          CHECK(up.area == expected[m].area);
          CHECK(lcec::detail::block_upsampled_area(from_small[m], factor, w, h) == expected[m].area);
          ++compared;
        }
      }
    }
  }
  CHECK(compared > 300);
}

TEST_CASE("GraphSegmenter: LiDAR views at lidar_downsample keep the full-size masks of blocky regions; camera images ignore it") {
  // A 2-channel view with four rectangles (40-80 px a side) whose sides fall on and off the
  // 2- and 3-pixel blocks, plus noise: every full-size mask has a reduced-size twin whose
  // sides lie within one block of its own (plus the 1-px ring the full-size blur adds), so
  // IoU >= 0.8, and the masks come back in full-size coordinates.
  lcec::Random rng(11);
  Image<float> view(240, 120, 2);
  const int rects[4][4] = {{10, 10, 61, 50}, {80, 15, 143, 70}, {150, 60, 231, 111}, {20, 70, 100, 113}};
  for (int y = 0; y < view.height(); ++y) {
    for (int x = 0; x < view.width(); ++x) {
      float intensity = 0.2f, inverse_depth = 0.1f;
      for (int r = 0; r < 4; ++r) {
        if (x >= rects[r][0] && x < rects[r][2] && y >= rects[r][1] && y < rects[r][3]) {
          intensity = 0.3f + 0.15f * static_cast<float>(r);
          inverse_depth = 0.8f - 0.15f * static_cast<float>(r);
        }
      }
      view(x, y, 0) = intensity + static_cast<float>(0.02 * rng.normal());
      view(x, y, 1) = inverse_depth + static_cast<float>(0.01 * rng.normal());
    }
  }
  GraphSegmenter full_size;
  full_size.options.lidar_downsample = 1;
  const std::vector<lcec::Mask> reference = full_size(view, ImageKind::lidar_depth);
  REQUIRE(reference.size() >= 4);
  const auto iou = [&](const lcec::Mask& a, const lcec::Mask& b) {
    int inter = 0;
    for (int y = a.box.y; y < a.box.y + a.box.height; ++y) {
      for (int x = a.box.x; x < a.box.x + a.box.width; ++x) inter += a.contains(x, y) && b.contains(x, y) ? 1 : 0;
    }
    return static_cast<double>(inter) / static_cast<double>(a.area + b.area - inter);
  };
  for (const int factor : {2, 3}) {
    CAPTURE(factor);
    GraphSegmenter reduced;
    reduced.options.lidar_downsample = factor;
    const std::vector<lcec::Mask> masks = reduced(view, ImageKind::lidar_intensity);
    for (const lcec::Mask& m : masks) {
      m.validate("reduced mask");
      CHECK(m.box.x + m.box.width <= view.width());
      CHECK(m.box.y + m.box.height <= view.height());
    }
    for (const lcec::Mask& r : reference) {
      double best = 0;
      const lcec::Mask* twin = nullptr;
      for (const lcec::Mask& m : masks) {
        if (iou(r, m) > best) {
          best = iou(r, m);
          twin = &m;
        }
      }
      REQUIRE(twin != nullptr);
      CHECK(best >= 0.8);
      CHECK(std::abs(twin->box.x - r.box.x) <= factor + 1);
      CHECK(std::abs(twin->box.y - r.box.y) <= factor + 1);
      CHECK(std::abs((twin->box.x + twin->box.width) - (r.box.x + r.box.width)) <= factor + 1);
      CHECK(std::abs((twin->box.y + twin->box.height) - (r.box.y + r.box.height)) <= factor + 1);
    }
    // The camera image of the same content is segmented at full size whatever the factor.
    Image<float> grey(view.width(), view.height(), 1);
    for (int y = 0; y < view.height(); ++y) {
      for (int x = 0; x < view.width(); ++x) grey(x, y) = view(x, y, 0);
    }
    const std::vector<lcec::Mask> camera = reduced(grey, ImageKind::camera_depth);
    const std::vector<lcec::Mask> camera_full = full_size(grey, ImageKind::camera_depth);
    REQUIRE(camera.size() == camera_full.size());
    for (std::size_t i = 0; i < camera.size(); ++i) CHECK(camera[i].bits == camera_full[i].bits);
  }
}
