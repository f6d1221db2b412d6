#pragma once
/// \file
/// Exact Euclidean distance transforms of binary images and their bilinear sampling
/// (ARCHITECTURE.md "Dense edge alignment").
///
/// squared_distance_transform: out(x, y) = min over feature pixels q (non-zero) of
/// |(x, y) - q|^2, exact (Felzenszwalb & Huttenlocher 2012, two 1D passes, linear time in the
/// pixels): first each column's distance to its nearest feature pixel (two integer scans,
/// all columns at once row by row), then per row the lower envelope of the parabolas
/// (x - q)^2 + d_col(q)^2. Values are integers computed in 64-bit and stored as float (exact
/// below 2^24, i.e. any image up to ~2900 x 2900). With no feature pixel every value is
/// +inf (std::numeric_limits<float>::infinity()). distance_transform is its sqrt.
///
/// oriented_distance_transforms(edges): one Euclidean DT per orientation bin b of the edge
/// pixels whose bin is b, b - 1 or b + 1 (mod B) (with B < 3 every bin accepts every edge).
/// A bin image is all +inf when no edge pixel is accepted. Distances are in the pixels of the
/// edge map (use DistanceField::scale for a pyramid level). With max_distance = C > 0 every
/// value is min(DT, C) instead (C where no edge pixel is accepted), computed by a windowed
/// minimum over fewer than C columns each side: several times faster for the small C a local
/// alignment needs.
///
/// DistanceField::sample at full-resolution coordinates (x, y): u = x / scale, v = y / scale
/// (downsample2 in image_edges.hpp makes level-L pixel u sit exactly on full-resolution pixel
/// u 2^L, so no half-pixel shift), value = scale * bilinear(distance, u, v), gradient =
/// d value / d(x, y) = gradient of the bilinear interpolant in (u, v) (the scale cancels).
/// The cell is [floor(u), floor(u) + 1] x [floor(v), floor(v) + 1], except on the last
/// column / row where the cell to the left / above is used, so that the gradient is defined at
/// every inside point (at integer coordinates it is the right / lower cell's). A 1-pixel-wide
/// (or tall) field has a zero gradient along that axis. Returns false, leaving the outputs
/// untouched, for NaN coordinates or outside [0, w - 1] x [0, h - 1] in (u, v) (so at level
/// L, full-resolution points beyond 2^L (w_L - 1) are outside). A field with no feature
/// pixel samples to +inf with a zero gradient.
///
/// Performance: O(w h) per transform, int32 column scans that vectorise, one envelope per
/// row in reused buffers; the workspace overloads reuse everything across calls and bins.

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "lcec/alignment/image_edges.hpp"
#include "lcec/core/error.hpp"
#include "lcec/core/image.hpp"

namespace lcec {

/// Buffers of the distance transforms, kept between calls.
struct DistanceTransformWorkspace {
  std::vector<std::int32_t> column;  // per-column distance to the nearest feature (w x h)
  std::vector<std::uint32_t> bits;   // oriented: 1 << bin at edge pixels, 0 elsewhere
  std::vector<int> v;                // envelope: parabola apexes
  std::vector<std::int64_t> c, num, den;  // envelope: d^2 + v^2, left boundaries num / den
  std::vector<std::int32_t> owner;   // per pixel of a row: its envelope parabola
  std::vector<float> row_squared;    // capped: a row's squared column distances, padded
};

namespace detail {

constexpr std::int32_t kDtInfinity = std::int32_t{1} << 29;

/// Per pixel, the distance to the nearest feature pixel of its column, into ws.column (w x h,
/// kDtInfinity where the column has none), for the feature set given pixel by pixel by
/// `is_feature(y)` (a callable returning, for row y, a callable x -> bool; inlined in the
/// vectorised column scans). False when there is no feature pixel at all (ws.column is then
/// only half done).
template <class IsFeature>
bool column_distances(int w, int h, IsFeature&& is_feature, DistanceTransformWorkspace& ws) {
  const std::size_t sw = static_cast<std::size_t>(w);
  ws.column.resize(sw * static_cast<std::size_t>(h));
  std::int32_t* col = ws.column.data();
  // Top-down: distance to the nearest feature above (or at) each pixel.
  for (int y = 0; y < h; ++y) {
    const auto feature = is_feature(y);
    std::int32_t* d = col + static_cast<std::size_t>(y) * sw;
    if (y == 0) {
      for (int x = 0; x < w; ++x) d[x] = feature(x) ? 0 : kDtInfinity;
    } else {
      const std::int32_t* above = d - sw;
      for (int x = 0; x < w; ++x) d[x] = feature(x) ? 0 : std::min(above[x] + 1, kDtInfinity);
    }
  }
  // Some feature exists iff some column of the last row saw one above.
  const std::int32_t* last = col + static_cast<std::size_t>(h - 1) * sw;
  std::int32_t nearest = kDtInfinity;
  for (int x = 0; x < w; ++x) nearest = std::min(nearest, last[x]);
  if (nearest >= kDtInfinity) return false;
  // Bottom-up: min with the nearest feature below.
  for (int y = h - 2; y >= 0; --y) {
    std::int32_t* d = col + static_cast<std::size_t>(y) * sw;
    const std::int32_t* below = d + sw;
    for (int x = 0; x < w; ++x) d[x] = std::min(d[x], below[x] + 1);
  }
  return true;
}

/// Squared (or, with take_sqrt, plain) EDT of the feature set `is_feature` (see
/// column_distances) into `out` (w x h floats).
template <class IsFeature>
void distance_transform_core(int w, int h, IsFeature&& is_feature, float* out, DistanceTransformWorkspace& ws, bool take_sqrt) {
  const std::size_t sw = static_cast<std::size_t>(w);
  if (!column_distances(w, h, is_feature, ws)) {
    std::fill(out, out + sw * static_cast<std::size_t>(h), std::numeric_limits<float>::infinity());
    return;
  }
  const std::int32_t* col = ws.column.data();
  // Rows: lower envelope of the parabolas (x - q)^2 + d(q)^2 over the finite d(q), in integer
  // arithmetic: parabola k has apex v[k] and c[k] = d(v)^2 + v^2; its left boundary is the
  // rational num[k] / den[k] (den > 0); the first parabola's boundary is -inf (never popped).
  ws.v.resize(sw + 1);
  ws.c.resize(sw + 1);
  ws.num.resize(sw + 1);
  ws.den.resize(sw + 1);
  ws.owner.resize(sw);
  int* v = ws.v.data();
  std::int64_t* c = ws.c.data();
  std::int64_t* num = ws.num.data();
  std::int64_t* den = ws.den.data();
  std::int32_t* owner = ws.owner.data();
  num[0] = 0;  // never read as a boundary (k > 0 guards it), but keeps the branch-free test defined
  den[0] = 1;
  for (int y = 0; y < h; ++y) {
    const std::int32_t* d = col + static_cast<std::size_t>(y) * sw;
    float* o = out + static_cast<std::size_t>(y) * sw;
    int k = -1;
    for (int q = 0; q < w; ++q) {
      const std::int32_t dq = d[q];
      if (dq >= kDtInfinity) continue;
      const std::int64_t cq = static_cast<std::int64_t>(dq) * dq + static_cast<std::int64_t>(q) * q;
      if (k < 0) {
        k = 0;
        v[0] = q;
        c[0] = cq;
        continue;
      }
      // Intersection with the top parabola: s = (cq - c[k]) / (2 (q - v[k])); pop while
      // s <= boundary[k]. The first pop is evaluated without a branch (its outcome is
      // data-dependent and mispredicts); further pops are rare and take the loop.
      std::int64_t sn = cq - c[k], sd = 2 * static_cast<std::int64_t>(q - v[k]);
      const int pop = static_cast<int>(k > 0) & static_cast<int>(sn * den[k] <= num[k] * sd);
      k -= pop;
      sn = cq - c[k];
      sd = 2 * static_cast<std::int64_t>(q - v[k]);
      while (k > 0 && sn * den[k] <= num[k] * sd) {
        --k;
        sn = cq - c[k];
        sd = 2 * static_cast<std::int64_t>(q - v[k]);
      }
      ++k;
      v[k] = q;
      c[k] = cq;
      num[k] = sn;
      den[k] = sd;
    }
    // k >= 0 here: some column has a feature, and then every row has a finite d there.
    // Parabola j is the minimum on the integer x in (b_j, b_{j+1}] (b_0 = -inf): mark each
    // parabola at its first pixel floor(b_j) + 1 (later ones overwrite earlier ones starting
    // at the same pixel, whose range is empty), then a running max gives every pixel's owner.
    // floor(num / den) in double is exact (integers < 2^53; a non-integer quotient is >= 1/den
    // from an integer). Values are integers < 2^24, exact in float.
    for (int x = 0; x < w; ++x) owner[x] = 0;
    for (int j = 1; j <= k; ++j) {
      const double start = std::floor(static_cast<double>(num[j]) / static_cast<double>(den[j])) + 1.0;
      if (start < w) owner[start > 0 ? static_cast<int>(start) : 0] = j;
    }
    std::int32_t current = 0;
    for (int x = 0; x < w; ++x) {
      current = std::max(current, owner[x]);
      const std::int64_t dx = x - v[current];
      o[x] = static_cast<float>(dx * dx + (c[current] - static_cast<std::int64_t>(v[current]) * v[current]));
    }
    if (take_sqrt) {
      for (int x = 0; x < w; ++x) o[x] = std::sqrt(o[x]);
    }
  }
}

/// min(EDT, cap) of the feature set `is_feature` into `out`, cap >= 1: per pixel the minimum
/// of dx^2 + min(column distance(x + dx), cap)^2 over |dx| < cap, clipped to cap. Exact:
/// where the EDT is < cap its nearest feature lies < cap columns away at a column distance
/// < cap, and every other candidate is >= the EDT; elsewhere every candidate is >= cap^2.
/// cap - 1 vectorised passes per row instead of the envelope: the cheaper one for small caps.
/// In float (small integers, exact), whose min and add vectorise on every x86-64.
template <class IsFeature>
void capped_distance_transform_core(int w, int h, IsFeature&& is_feature, int cap, float* out, DistanceTransformWorkspace& ws) {
  const std::size_t sw = static_cast<std::size_t>(w), pad = static_cast<std::size_t>(cap);
  const float cap_value = static_cast<float>(cap);
  if (!column_distances(w, h, is_feature, ws)) {
    std::fill(out, out + sw * static_cast<std::size_t>(h), cap_value);
    return;
  }
  // The row's squared column distances, with `cap` entries on either side at the cap.
  ws.row_squared.assign(sw + 2 * pad, cap_value * cap_value);
  float* squared = ws.row_squared.data() + pad;
  for (int y = 0; y < h; ++y) {
    const std::int32_t* d = ws.column.data() + static_cast<std::size_t>(y) * sw;
    float* o = out + static_cast<std::size_t>(y) * sw;
    for (int x = 0; x < w; ++x) {
      const float c = static_cast<float>(std::min(d[x], cap));
      squared[x] = c * c;
      o[x] = squared[x];
    }
    for (int dx = 1; dx < cap; ++dx) {
      const float offset = static_cast<float>(dx * dx);
      for (int x = 0; x < w; ++x) o[x] = std::min(o[x], std::min(squared[x - dx], squared[x + dx]) + offset);
    }
    for (int x = 0; x < w; ++x) o[x] = std::min(std::sqrt(o[x]), cap_value);
  }
}

inline void check_features(const Image<std::uint8_t>& features, const char* function) {
  if (features.empty()) throw InvalidArgument(std::string(function) + ": features image is empty");
  if (features.channels() != 1) {
    throw InvalidArgument(std::string(function) + ": features image must have 1 channel, got " + std::to_string(features.channels()));
  }
}

inline void ensure_size(Image<float>& image, int w, int h) {
  if (image.width() != w || image.height() != h || image.channels() != 1) image = Image<float>(w, h, 1);
}

inline void binary_distance_transform(const Image<std::uint8_t>& features, Image<float>& out, DistanceTransformWorkspace& ws, bool take_sqrt,
                                      const char* function) {
  check_features(features, function);
  const int w = features.width(), h = features.height();
  ensure_size(out, w, h);
  distance_transform_core(
      w, h,
      [&](int y) {
        const std::uint8_t* f = features.row(y);
        return [f](int x) { return f[x] != 0; };
      },
      out.data(), ws, take_sqrt);
}

}  // namespace detail

/// Exact squared Euclidean DT of the non-zero pixels (see the file comment), reusing `out`
/// and `workspace`. Throws InvalidArgument for an empty or multi-channel image.
inline void squared_distance_transform(const Image<std::uint8_t>& features, Image<float>& out, DistanceTransformWorkspace& workspace) {
  detail::binary_distance_transform(features, out, workspace, false, "squared_distance_transform");
}

/// Exact Euclidean DT (sqrt of the squared one), reusing `out` and `workspace`.
inline void distance_transform(const Image<std::uint8_t>& features, Image<float>& out, DistanceTransformWorkspace& workspace) {
  detail::binary_distance_transform(features, out, workspace, true, "distance_transform");
}

/// Exact squared Euclidean DT: out(x, y) = min over non-zero pixels q of |(x, y) - q|^2;
/// +inf everywhere when there is none.
inline Image<float> squared_distance_transform(const Image<std::uint8_t>& features) {
  DistanceTransformWorkspace workspace;
  Image<float> out;
  squared_distance_transform(features, out, workspace);
  return out;
}

/// Exact Euclidean DT: sqrt of squared_distance_transform.
inline Image<float> distance_transform(const Image<std::uint8_t>& features) {
  DistanceTransformWorkspace workspace;
  Image<float> out;
  distance_transform(features, out, workspace);
  return out;
}

/// One Euclidean DT per orientation bin (bins b - 1, b, b + 1 accepted), reusing `out`'s
/// images and `workspace`; with max_distance > 0, min(DT, max_distance) (see the file
/// comment). Throws InvalidArgument when the edge map's images are empty, of different sizes
/// or not 1-channel, bins is outside [1, 32], an edge pixel's bin >= bins, or max_distance < 0.
inline void oriented_distance_transforms(const EdgeMap& edges, std::vector<Image<float>>& out, DistanceTransformWorkspace& ws,
                                         int max_distance = 0) {
  const char* function = "oriented_distance_transforms";
  detail::check_features(edges.edges, function);
  const int w = edges.edges.width(), h = edges.edges.height(), bins = edges.bins;
  if (edges.orientation.width() != w || edges.orientation.height() != h || edges.orientation.channels() != 1) {
    throw InvalidArgument(std::string(function) + ": orientation image is " + std::to_string(edges.orientation.width()) + "x" +
                          std::to_string(edges.orientation.height()) + "x" + std::to_string(edges.orientation.channels()) + ", edges image " +
                          std::to_string(w) + "x" + std::to_string(h) + "x1");
  }
  if (bins < 1 || bins > 32) throw InvalidArgument(std::string(function) + ": bins must be in [1, 32], got " + std::to_string(bins));
  if (max_distance < 0) throw InvalidArgument(std::string(function) + ": max_distance must be >= 0 (0: none), got " + std::to_string(max_distance));
  const std::size_t n = edges.edges.size();
  ws.bits.resize(n);
  const std::uint8_t* e = edges.edges.data();
  const std::uint8_t* o = edges.orientation.data();
  std::uint8_t worst = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const std::uint8_t bin = e[i] != 0 ? o[i] : std::uint8_t{0};
    worst = std::max(worst, bin);
    ws.bits[i] = e[i] != 0 ? (std::uint32_t{1} << (bin & 31u)) : 0u;
  }
  if (worst >= bins) {
    throw InvalidArgument(std::string(function) + ": an edge pixel has orientation bin " + std::to_string(worst) + " >= bins (" +
                          std::to_string(bins) + ")");
  }
  out.resize(static_cast<std::size_t>(bins));
  const std::size_t sw = static_cast<std::size_t>(w);
  for (int b = 0; b < bins; ++b) {
    const auto bit = [bins](int k) { return std::uint32_t{1} << static_cast<unsigned>(((k % bins) + bins) % bins); };
    const std::uint32_t accept = bit(b - 1) | bit(b) | bit(b + 1);
    Image<float>& image = out[static_cast<std::size_t>(b)];
    detail::ensure_size(image, w, h);
    const std::uint32_t* bits = ws.bits.data();
    const auto is_feature = [&](int y) {
      const std::uint32_t* r = bits + static_cast<std::size_t>(y) * sw;
      return [r, accept](int x) { return (r[x] & accept) != 0; };
    };
    if (max_distance > 0) {
      detail::capped_distance_transform_core(w, h, is_feature, max_distance, image.data(), ws);
    } else {
      detail::distance_transform_core(w, h, is_feature, image.data(), ws, true);
    }
  }
}

/// Per orientation bin b: Euclidean DT of the edge pixels whose bin is b, b - 1 or b + 1
/// (capped at max_distance when > 0).
inline std::vector<Image<float>> oriented_distance_transforms(const EdgeMap& edges, int max_distance = 0) {
  DistanceTransformWorkspace workspace;
  std::vector<Image<float>> out;
  oriented_distance_transforms(edges, out, workspace, max_distance);
  return out;
}

/// A distance image sampled at sub-pixel full-resolution positions (see the file comment).
struct DistanceField {
  Image<float> distance;
  /// 2^L for a DT computed at pyramid level L: coordinates are divided by it, distances multiplied.
  double scale = 1.0;

  /// Bilinear value at full-resolution (x, y); false (value untouched) outside.
  bool sample(double x, double y, double& value) const {
    Eigen::Vector2d unused;
    return sample_impl(x, y, value, unused, false);
  }

  /// Bilinear value and its gradient d value / d(x, y); false (outputs untouched) outside.
  bool sample(double x, double y, double& value, Eigen::Vector2d& gradient) const { return sample_impl(x, y, value, gradient, true); }

 private:
  bool sample_impl(double x, double y, double& value, Eigen::Vector2d& gradient, bool want_gradient) const {
    const int w = distance.width(), h = distance.height();
    const double inv = 1.0 / scale;
    const double u = x * inv, v = y * inv;
    if (!(u >= 0.0 && v >= 0.0 && u <= w - 1 && v <= h - 1)) return false;  // also NaN and an empty image
    int x0 = static_cast<int>(u), y0 = static_cast<int>(v);
    if (x0 > w - 2) x0 = std::max(w - 2, 0);
    if (y0 > h - 2) y0 = std::max(h - 2, 0);
    const int x1 = std::min(x0 + 1, w - 1), y1 = std::min(y0 + 1, h - 1);
    const double fx = u - x0, fy = v - y0;
    const float* r0 = distance.row(y0);
    const float* r1 = distance.row(y1);
    const double d00 = r0[x0], d10 = r0[x1], d01 = r1[x0], d11 = r1[x1];
    if (d00 == std::numeric_limits<double>::infinity()) {  // no feature pixel: the whole field is +inf
      value = std::numeric_limits<double>::infinity();
      if (want_gradient) gradient.setZero();
      return true;
    }
    const double top = d00 + fx * (d10 - d00), bottom = d01 + fx * (d11 - d01);
    value = scale * (top + fy * (bottom - top));
    if (want_gradient) {
      // d/du and d/dv of the bilinear interpolant; times scale (distance) / scale (coordinate) = 1.
      gradient.x() = (x1 > x0) ? (1.0 - fy) * (d10 - d00) + fy * (d11 - d01) : 0.0;
      gradient.y() = (y1 > y0) ? bottom - top : 0.0;
    }
    return true;
  }
};

}  // namespace lcec
