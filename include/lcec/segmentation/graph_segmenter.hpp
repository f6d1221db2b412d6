#pragma once
/// \file
/// The classical default segmenter: graph-based segmentation after Felzenszwalb &
/// Huttenlocher, "Efficient Graph-Based Image Segmentation", IJCV 59(2), 2004.
///
/// Conventions (stated once here):
///  - Pixel values are image units in [0, 1]. The classic scale k assumes 0..255
///    intensities, so the edge weight is `255 * ||I(p) - I(q)||_2` (Euclidean over all
///    channels of the smoothed image); `scale` is then the familiar k (300 for RGB, ...).
///  - Graph: 8-connected grid; each pixel p = y * width + x owns up to four edges, in
///    direction order 0 = right (x+1, y), 1 = down (x, y+1), 2 = down-right (x+1, y+1),
///    3 = up-right (x+1, y-1). Edge id = 4 * p + direction.
///  - Sorting: a stable LSD radix sort (3 passes of 11 bits) on the IEEE bits of the
///    non-negative float weight, which order like the weights themselves. Ties keep edge-id
///    order, so the result is deterministic and the same on every platform with IEEE floats.
///  - Merge rule (paper Eq. (3)-(5)): components C1 != C2 joined by edge weight w merge when
///    `w <= min(Int(C1) + k/|C1|, Int(C2) + k/|C2|)`, Int(C) = the largest MST edge inside C
///    (the merging edge, because edges arrive in increasing order).
///  - Small components: afterwards, along the same sorted edges, any edge whose endpoints lie
///    in different components of which one has fewer than `min_size` pixels joins them.
///  - Labels are 0..n-1 in raster order of each component's first pixel.
///  - Buffers: each thread keeps its scratch buffers (blurred image, edges, sort buffer,
///    disjoint sets: about 110 bytes a pixel of the largest image it segmented) for its next
///    call. Fresh ones cost more than the segmentation: on a KITTI image the page faults and
///    zeroing of ~50 MB were about a third of the time.
///  - Non-finite pixels (NaN, inf) are bad input: InvalidArgument naming the pixel. Callers
///    that have holes (LiDAR views) fill them with a value (0) before segmenting; a hole
///    region then becomes its own large segment and is usually dropped by the area filter.

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <string>
#include <vector>

#include "lcec/core/error.hpp"
#include "lcec/core/image.hpp"
#include "lcec/detail/float_bits.hpp"
#include "lcec/segmentation/concepts.hpp"
#include "lcec/segmentation/mask.hpp"

namespace lcec {

/// Options of felzenszwalb_labels.
struct FelzenszwalbOptions {
  /// k of the paper, for weights in 0..255 units (see the file comment). Larger: larger segments.
  double scale = 300.0;
  /// Standard deviation (pixels) of the Gaussian smoothing applied per channel first; 0 = none.
  double sigma = 0.8;
  /// Components with fewer pixels are merged into a neighbour after segmentation; 0 or 1 = off.
  int min_size = 150;

  /// Throws InvalidArgument naming the bad field.
  void validate() const {
    if (!std::isfinite(scale) || scale < 0.0) {
      throw InvalidArgument("FelzenszwalbOptions::scale must be finite and >= 0, got " + std::to_string(scale));
    }
    if (!std::isfinite(sigma) || sigma < 0.0 || sigma > 100.0) {
      throw InvalidArgument("FelzenszwalbOptions::sigma must be in [0, 100] pixels, got " + std::to_string(sigma));
    }
    if (min_size < 0) throw InvalidArgument("FelzenszwalbOptions::min_size must be >= 0, got " + std::to_string(min_size));
  }
};

namespace detail {

/// Separable Gaussian blur of every channel into `out` (the image's samples, row-major),
/// borders replicated, `tmp` its scratch; sigma <= 0 copies.
inline void gaussian_blur(const Image<float>& image, double sigma, std::vector<float>& tmp, std::vector<float>& out) {
  out.resize(image.size());
  if (!(sigma > 0.0)) {
    std::copy(image.data(), image.data() + image.size(), out.begin());
    return;
  }
  const int radius = static_cast<int>(std::ceil(4.0 * sigma));
  std::vector<float> kernel(static_cast<std::size_t>(2 * radius + 1));
  double total = 0.0;
  for (int i = -radius; i <= radius; ++i) {
    const double v = std::exp(-0.5 * (i / sigma) * (i / sigma));
    kernel[static_cast<std::size_t>(i + radius)] = static_cast<float>(v);
    total += v;
  }
  for (float& v : kernel) v = static_cast<float>(v / total);

  const int w = image.width(), h = image.height(), ch = image.channels();
  const std::size_t row_len = static_cast<std::size_t>(w) * static_cast<std::size_t>(ch);
  tmp.resize(image.size());
  // Horizontal pass.
  for (int y = 0; y < h; ++y) {
    const float* src = image.row(y);
    float* dst = tmp.data() + static_cast<std::size_t>(y) * row_len;
    for (int x = 0; x < w; ++x) {
      for (int c = 0; c < ch; ++c) {
        float acc = 0.0f;
        for (int i = -radius; i <= radius; ++i) {
          const int xx = std::clamp(x + i, 0, w - 1);
          acc += kernel[static_cast<std::size_t>(i + radius)] * src[static_cast<std::size_t>(xx) * static_cast<std::size_t>(ch) + static_cast<std::size_t>(c)];
        }
        dst[static_cast<std::size_t>(x) * static_cast<std::size_t>(ch) + static_cast<std::size_t>(c)] = acc;
      }
    }
  }
  // Vertical pass, row by row so memory is read contiguously.
  for (int y = 0; y < h; ++y) {
    float* dst = out.data() + static_cast<std::size_t>(y) * row_len;
    std::fill(dst, dst + row_len, 0.0f);
    for (int i = -radius; i <= radius; ++i) {
      const float kv = kernel[static_cast<std::size_t>(i + radius)];
      const float* src = tmp.data() + static_cast<std::size_t>(std::clamp(y + i, 0, h - 1)) * row_len;
      for (std::size_t j = 0; j < row_len; ++j) dst[j] += kv * src[j];
    }
  }
}

/// Disjoint sets with union by size, path halving, component sizes and the merge threshold
/// Int(C) + k/|C| of each root, in one 12-byte node per pixel. Which root a join keeps does
/// not change the partition (the caller sets the threshold of the joined root), so the
/// labels do not depend on the union rule; the nodes live in the caller's storage.
class DisjointSets {
 public:
  struct Node {
    std::int32_t parent;
    std::int32_t size;
    float threshold;
  };

  DisjointSets(std::vector<Node>& storage, std::size_t n, float k) : nodes_(storage) {
    nodes_.resize(n);
    for (std::size_t i = 0; i < n; ++i) nodes_[i] = Node{static_cast<std::int32_t>(i), 1, k};
  }

  std::int32_t find(std::int32_t x) noexcept {
    while (node(x).parent != x) {
      const std::int32_t grand = node(node(x).parent).parent;
      node(x).parent = grand;
      x = grand;
    }
    return x;
  }

  /// Joins two distinct roots; returns the new root (the larger component's).
  std::int32_t join(std::int32_t a, std::int32_t b) noexcept {
    if (node(a).size < node(b).size) std::swap(a, b);
    node(b).parent = a;
    node(a).size += node(b).size;
    return a;
  }

  /// The component's size at a root; at a node joined under another, its size when joined.
  std::int32_t size(std::int32_t root) const noexcept { return nodes_[static_cast<std::size_t>(root)].size; }
  float threshold(std::int32_t root) const noexcept { return nodes_[static_cast<std::size_t>(root)].threshold; }
  void set_threshold(std::int32_t root, float t) noexcept { node(root).threshold = t; }

 private:
  Node& node(std::int32_t i) noexcept { return nodes_[static_cast<std::size_t>(i)]; }
  std::vector<Node>& nodes_;
};

/// Stable LSD radix sort of packed keys (float weight bits << 32 | edge id) on the upper
/// 32 bits, `buffer` its scratch; passes whose digit is the same for every key are skipped.
/// Byte digits: a pass's 256 write positions stay in cache (11-bit digits, one pass fewer,
/// were ~3 ms slower on a KITTI image's 1.9 M edges).
inline void radix_sort_upper32(std::vector<std::uint64_t>& keys, std::vector<std::uint64_t>& buffer) {
  constexpr int kBits = 8;
  constexpr std::size_t kBins = std::size_t{1} << kBits;
  buffer.resize(keys.size());
  std::vector<std::size_t> count(kBins);
  for (int shift = 32; shift < 64; shift += kBits) {
    std::fill(count.begin(), count.end(), std::size_t{0});
    for (const std::uint64_t key : keys) ++count[(key >> shift) & (kBins - 1)];
    if (std::find(count.begin(), count.end(), keys.size()) != count.end()) continue;  // one bin only
    std::size_t offset = 0;
    for (std::size_t& c : count) {
      const std::size_t n = c;
      c = offset;
      offset += n;
    }
    for (const std::uint64_t key : keys) buffer[count[(key >> shift) & (kBins - 1)]++] = key;
    keys.swap(buffer);
  }
}

/// felzenszwalb_labels' scratch, one per thread (see "Buffers" above).
struct FelzenszwalbWorkspace {
  std::vector<float> blur_scratch, smooth;
  std::vector<std::uint64_t> keys, sort_buffer;
  std::vector<DisjointSets::Node> nodes;
  std::vector<std::int32_t> label_of_root, first_root;
};

inline FelzenszwalbWorkspace& felzenszwalb_workspace() {
  thread_local FelzenszwalbWorkspace workspace;
  return workspace;
}

}  // namespace detail

/// Graph-based segmentation (Felzenszwalb–Huttenlocher) of a float image of any channel
/// count with values in [0, 1]. Returns a 1-channel label image, labels 0..n-1 in raster
/// order of first appearance. Throws InvalidArgument for an empty image, a non-finite pixel
/// (named) or bad options (field named). O(N) graph building and sorting, near-linear union–find.
inline Image<std::int32_t> felzenszwalb_labels(const Image<float>& image, const FelzenszwalbOptions& options = {}) {
  options.validate();
  if (image.empty()) throw InvalidArgument("felzenszwalb_labels: image is empty");
  const int w = image.width(), h = image.height(), ch = image.channels();
  const std::size_t n = static_cast<std::size_t>(w) * static_cast<std::size_t>(h);
  if (n > (std::size_t{1} << 29)) throw InvalidArgument("felzenszwalb_labels: image has more than 2^29 pixels");
  for (int y = 0; y < h; ++y) {
    const float* row = image.row(y);
    for (int x = 0; x < w; ++x) {
      for (int c = 0; c < ch; ++c) {
        if (!std::isfinite(row[static_cast<std::size_t>(x) * static_cast<std::size_t>(ch) + static_cast<std::size_t>(c)])) {
          throw InvalidArgument("felzenszwalb_labels: pixel (" + std::to_string(x) + ", " + std::to_string(y) + ") channel " +
                                std::to_string(c) + " is not finite");
        }
      }
    }
  }

  detail::FelzenszwalbWorkspace& workspace = detail::felzenszwalb_workspace();
  detail::gaussian_blur(image, options.sigma, workspace.blur_scratch, workspace.smooth);
  const float* data = workspace.smooth.data();
  const auto uch = static_cast<std::size_t>(ch);
  auto weight = [&](std::size_t p, std::size_t q) {
    float d2 = 0.0f;
    for (std::size_t c = 0; c < uch; ++c) {
      const float d = data[p * uch + c] - data[q * uch + c];
      d2 += d * d;
    }
    return std::sqrt(d2) * 255.0f;
  };

  // Build the edges as packed keys (weight bits << 32 | edge id).
  const auto uw = static_cast<std::size_t>(w), uh = static_cast<std::size_t>(h);
  std::vector<std::uint64_t>& keys = workspace.keys;
  keys.resize((uw - 1) * uh + uw * (uh - 1) + 2 * (uw - 1) * (uh - 1));
  std::uint64_t* next_key = keys.data();
  auto push = [&](std::size_t p, std::size_t q, std::uint32_t dir) {
    const std::uint64_t id = static_cast<std::uint64_t>(p) * 4u + dir;
    *next_key++ = (static_cast<std::uint64_t>(detail::float_bits(weight(p, q))) << 32) | id;
  };
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      const std::size_t p = static_cast<std::size_t>(y) * uw + static_cast<std::size_t>(x);
      if (x + 1 < w) push(p, p + 1, 0);
      if (y + 1 < h) push(p, p + uw, 1);
      if (x + 1 < w && y + 1 < h) push(p, p + uw + 1, 2);
      if (x + 1 < w && y > 0) push(p, p - uw + 1, 3);
    }
  }
  detail::radix_sort_upper32(keys, workspace.sort_buffer);

  const std::array<std::ptrdiff_t, 4> step{1, static_cast<std::ptrdiff_t>(w), static_cast<std::ptrdiff_t>(w) + 1,
                                           1 - static_cast<std::ptrdiff_t>(w)};
  auto endpoints = [&](std::uint64_t key) {
    const auto id = static_cast<std::uint32_t>(key & 0xffffffffu);
    const auto p = static_cast<std::ptrdiff_t>(id >> 2);
    return std::pair<std::int32_t, std::int32_t>{static_cast<std::int32_t>(p), static_cast<std::int32_t>(p + step[id & 3u])};
  };

  const auto k = static_cast<float>(options.scale);
  detail::DisjointSets sets(workspace.nodes, n, k);
  for (const std::uint64_t key : keys) {
    const auto [p, q] = endpoints(key);
    const std::int32_t a = sets.find(p), b = sets.find(q);
    if (a == b) continue;
    const float wgt = detail::float_from_bits(static_cast<std::uint32_t>(key >> 32));
    if (wgt <= sets.threshold(a) && wgt <= sets.threshold(b)) {
      const std::int32_t root = sets.join(a, b);
      sets.set_threshold(root, wgt + k / static_cast<float>(sets.size(root)));
    }
  }
  if (options.min_size > 1) {
    // Components only grow, and a node's size never exceeds its root's: an edge inside one
    // component of the first pass, or between two that had min_size pixels, cannot join, so
    // only the other edges are looked up (the same joins in the same order).
    std::vector<std::int32_t>& first_root = workspace.first_root;
    first_root.resize(n);
    for (std::size_t p = 0; p < n; ++p) first_root[p] = sets.find(static_cast<std::int32_t>(p));
    for (const std::uint64_t key : keys) {
      const auto [p, q] = endpoints(key);
      const std::int32_t first_a = first_root[static_cast<std::size_t>(p)], first_b = first_root[static_cast<std::size_t>(q)];
      if (first_a == first_b || (sets.size(first_a) >= options.min_size && sets.size(first_b) >= options.min_size)) continue;
      const std::int32_t a = sets.find(p), b = sets.find(q);
      if (a != b && (sets.size(a) < options.min_size || sets.size(b) < options.min_size)) sets.join(a, b);
    }
  }

  Image<std::int32_t> labels(w, h, 1, -1);
  std::vector<std::int32_t>& label_of_root = workspace.label_of_root;
  label_of_root.assign(n, -1);
  std::int32_t next = 0;
  for (std::size_t p = 0; p < n; ++p) {
    const auto root = static_cast<std::size_t>(sets.find(static_cast<std::int32_t>(p)));
    if (label_of_root[root] < 0) label_of_root[root] = next++;
    labels.data()[p] = label_of_root[root];
  }
  return labels;
}

namespace detail {

/// The `factor` x `factor` box average of every channel; the blocks of the last row and
/// column average the pixels they have.
inline Image<float> box_downsample(const Image<float>& image, int factor) {
  const int w = image.width(), h = image.height(), ch = image.channels();
  const int sw = (w + factor - 1) / factor, sh = (h + factor - 1) / factor;
  Image<float> small(sw, sh, ch, 0.0f);
  const auto uch = static_cast<std::size_t>(ch);
  for (int y = 0; y < h; ++y) {
    const float* src = image.row(y);
    float* dst = small.row(y / factor);
    for (int x = 0; x < w; ++x) {
      for (std::size_t c = 0; c < uch; ++c) dst[static_cast<std::size_t>(x / factor) * uch + c] += src[static_cast<std::size_t>(x) * uch + c];
    }
  }
  for (int y = 0; y < sh; ++y) {
    const int rows = std::min(factor, h - y * factor);
    float* dst = small.row(y);
    for (int x = 0; x < sw; ++x) {
      const float inverse_count = 1.0f / static_cast<float>(rows * std::min(factor, w - x * factor));
      for (std::size_t c = 0; c < uch; ++c) dst[static_cast<std::size_t>(x) * uch + c] *= inverse_count;
    }
  }
  return small;
}

/// The area of block_upsample(small, factor, width, height) without building it.
inline int block_upsampled_area(const Mask& small, int factor, int width, int height) {
  int area = 0;
  for (int r = 0; r < small.box.height; ++r) {
    const int y = small.box.y + r, rows = std::min(factor, height - y * factor);
    for (int c = 0; c < small.box.width; ++c) {
      if (small.bits[static_cast<std::size_t>(r) * static_cast<std::size_t>(small.box.width) + static_cast<std::size_t>(c)] == 0) continue;
      area += rows * std::min(factor, width - (small.box.x + c) * factor);
    }
  }
  return area;
}

/// The mask of a `width` x `height` image holding the pixels (x, y) whose block (x / factor,
/// y / factor) is in `small`, a mask of an image box_downsample'd by `factor`; the box covers
/// the blocks, cut at the image's edge. The masks of a small label image brought up this way
/// are those of the label image whose every pixel takes its block's label, in the same order.
inline Mask block_upsample(const Mask& small, int factor, int width, int height) {
  Mask mask;
  mask.box.x = small.box.x * factor;
  mask.box.y = small.box.y * factor;
  mask.box.width = std::min((small.box.x + small.box.width) * factor, width) - mask.box.x;
  mask.box.height = std::min((small.box.y + small.box.height) * factor, height) - mask.box.y;
  const auto bw = static_cast<std::size_t>(mask.box.width);
  mask.bits.resize(bw * static_cast<std::size_t>(mask.box.height));
  for (int r = 0; r < mask.box.height; ++r) {
    const std::uint8_t* src = small.bits.data() + static_cast<std::size_t>(r / factor) * static_cast<std::size_t>(small.box.width);
    std::uint8_t* dst = mask.bits.data() + static_cast<std::size_t>(r) * bw;
    for (int c = 0; c < mask.box.width; ++c) dst[c] = src[c / factor];
  }
  mask.area = block_upsampled_area(small, factor, width, height);
  return mask;
}

}  // namespace detail

/// Options of GraphSegmenter: a Felzenszwalb scale per image kind (ARCHITECTURE.md "Measured choices": ~300 on RGB,
/// ~200 on LiDAR [LIP, inverse depth]), shared sigma and min_size, and the mask area filter.
struct GraphSegmenterOptions {
  double scale_camera_rgb = 300.0;   ///< k for ImageKind::camera_rgb
  double scale_camera_depth = 200.0; ///< k for ImageKind::camera_depth
  double scale_lidar = 200.0;        ///< k for ImageKind::lidar_intensity and lidar_depth
  double sigma = 0.8;                ///< Gaussian smoothing, pixels
  int min_size = 150;                ///< components below this many pixels are merged
  int min_area = 300;                ///< masks with fewer pixels are dropped
  double max_area_fraction = 0.25;   ///< masks covering more than this fraction of the image are dropped
  /// LiDAR views (ImageKind::lidar_intensity / lidar_depth) are segmented at 1/n of their size
  /// per axis (box-averaged, with k and min_size divided by n^2 and sigma by n, so a region
  /// merges as it would at full size) and the labels brought back to full size; 1 = full size.
  /// A view's detail is its scan: on KITTI's 64 beams about one line per 5 px rows, so at n = 2
  /// the masks keep their shapes at a quarter of the cost (ARCHITECTURE.md "Measured choices").
  /// Camera images are always segmented at full size: their corners are the 2D side of the
  /// correspondences.
  int lidar_downsample = 2;

  /// Throws InvalidArgument naming the bad field.
  void validate() const {
    auto check_scale = [](double v, const char* name) {
      if (!std::isfinite(v) || v < 0.0) {
        throw InvalidArgument(std::string("GraphSegmenterOptions::") + name + " must be finite and >= 0, got " + std::to_string(v));
      }
    };
    check_scale(scale_camera_rgb, "scale_camera_rgb");
    check_scale(scale_camera_depth, "scale_camera_depth");
    check_scale(scale_lidar, "scale_lidar");
    if (!std::isfinite(sigma) || sigma < 0.0 || sigma > 100.0) {
      throw InvalidArgument("GraphSegmenterOptions::sigma must be in [0, 100] pixels, got " + std::to_string(sigma));
    }
    if (min_size < 0) throw InvalidArgument("GraphSegmenterOptions::min_size must be >= 0, got " + std::to_string(min_size));
    if (min_area < 0) throw InvalidArgument("GraphSegmenterOptions::min_area must be >= 0, got " + std::to_string(min_area));
    if (!(max_area_fraction > 0.0 && max_area_fraction <= 1.0)) {
      throw InvalidArgument("GraphSegmenterOptions::max_area_fraction must be in (0, 1], got " + std::to_string(max_area_fraction));
    }
    if (lidar_downsample < 1 || lidar_downsample > 8) {
      throw InvalidArgument("GraphSegmenterOptions::lidar_downsample must be in [1, 8], got " + std::to_string(lidar_downsample));
    }
  }

  /// The factor images of `kind` are segmented at (lidar_downsample for LiDAR views, else 1).
  int downsample(ImageKind kind) const noexcept {
    return kind == ImageKind::lidar_intensity || kind == ImageKind::lidar_depth ? lidar_downsample : 1;
  }

  /// The Felzenszwalb options used for images of `kind`.
  FelzenszwalbOptions felzenszwalb(ImageKind kind) const noexcept {
    FelzenszwalbOptions f;
    f.sigma = sigma;
    f.min_size = min_size;
    switch (kind) {
      case ImageKind::camera_rgb: f.scale = scale_camera_rgb; break;
      case ImageKind::camera_depth: f.scale = scale_camera_depth; break;
      case ImageKind::lidar_intensity:
      case ImageKind::lidar_depth: f.scale = scale_lidar; break;
    }
    return f;
  }
};

/// The classical default Segmenter: Felzenszwalb labels -> masks, keeping masks whose area
/// lies in [min_area, max_area_fraction * width * height].
struct GraphSegmenter {
  GraphSegmenterOptions options;

  std::vector<Mask> operator()(const Image<float>& image, ImageKind kind) const {
    options.validate();
    if (image.empty()) throw InvalidArgument("GraphSegmenter: image is empty");
    const int factor = options.downsample(kind);
    FelzenszwalbOptions felzenszwalb = options.felzenszwalb(kind);
    const double max_area = options.max_area_fraction * static_cast<double>(image.width()) * static_cast<double>(image.height());
    const auto kept = [&](int area) { return area >= options.min_area && static_cast<double>(area) <= max_area; };
    std::vector<Mask> masks;
    if (factor == 1) {
      masks = masks_from_labels(felzenszwalb_labels(image, felzenszwalb));
      masks.erase(std::remove_if(masks.begin(), masks.end(), [&](const Mask& m) { return !kept(m.area); }), masks.end());
      return masks;
    }
    const double block_area = static_cast<double>(factor) * static_cast<double>(factor);
    felzenszwalb.scale /= block_area;
    felzenszwalb.sigma /= factor;
    felzenszwalb.min_size = static_cast<int>(std::lround(felzenszwalb.min_size / block_area));
    // The masks of the small labels, brought to full size: those of the labels brought to
    // full size (block_upsample), built only for the masks the area filter keeps.
    for (const Mask& small : masks_from_labels(felzenszwalb_labels(detail::box_downsample(image, factor), felzenszwalb))) {
      if (kept(detail::block_upsampled_area(small, factor, image.width(), image.height()))) {
        masks.push_back(detail::block_upsample(small, factor, image.width(), image.height()));
      }
    }
    return masks;
  }

  /// Channels wanted per kind: 2 for LiDAR views ([LIP, inverse depth]), 3 for camera RGB,
  /// 1 for camera depth.
  int channels(ImageKind kind) const noexcept {
    switch (kind) {
      case ImageKind::camera_rgb: return 3;
      case ImageKind::camera_depth: return 1;
      case ImageKind::lidar_intensity:
      case ImageKind::lidar_depth: return 2;
    }
    return 1;
  }
};

}  // namespace lcec
