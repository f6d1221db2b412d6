#pragma once
/// \file
/// Image side of the dense edge alignment (ARCHITECTURE.md "Dense edge alignment", "Measured choices"): Canny
/// edges with gradient-orientation bins, and a 2x downsample for the pyramid.
///
/// canny(grey) on a 1-channel float image with values in [0, 1]:
///   1. optional median filter (median_size 3 or 5; border: replicate);
///   2. gaussian_size x gaussian_size Gaussian (sigma gaussian_sigma, separable, weights
///      normalised to sum 1; border: reflect-101 as OpenCV's GaussianBlur default);
///      the image is scaled by 255 here, so thresholds are on the 0..255 scale;
///   3. 3x3 Sobel gx, gy (border: replicate, as cv::Canny);
///   4. magnitude: **L1** |gx| + |gy| by default (OpenCV's default), L2 sqrt(gx^2 + gy^2)
///      with l2_gradient = true;
///   5. standard 4-direction non-maximum suppression, written as cv::Canny does it (pixels
///      outside the image have magnitude 0): with t = tan 22.5 deg, |gy| < t |gx| compares left
///      and right, |gy| > |gx| / t up and down, otherwise the diagonal along the gradient;
///      a pixel survives when m > low, m > (first neighbour) and m >= (second neighbour)
///      (both > on diagonals);
///   6. hysteresis: strong pixels (m > high) seed an 8-connected growth through surviving
///      pixels (m > low). Deterministic (no threads, no randomness).
///
/// Orientation convention (shared with alignment/lidar_edges.hpp): image coordinates, x right,
/// y DOWN; theta = atan2(gy, gx) taken modulo 180 deg in [0, 180); bin k of B covers
/// [k 180/B - 90/B, k 180/B + 90/B) (mod 180). A vertical step (horizontal gradient) is bin 0;
/// a horizontal step (vertical gradient) is bin B/2; the gradient (1, 1) (an edge running from
/// the upper right to the lower left on screen) is bin B/4. gradient_orientation_bin() gives the
/// bin of any vector (for a LiDAR edge tangent t, pass the normal (-t.y, t.x)).
///
/// downsample2(grey): out(x, y) = [1 2 1] x [1 2 1] / 16 binomial filter centred on input
/// pixel (2x, 2y) (border: reflect-101; a 1-pixel-wide dimension is replicated). Size
/// (width / 2, height / 2) rounded down, at least 1 for a non-empty input dimension of 1.
/// Because output pixel x sits exactly on input pixel 2x, a level-L coordinate is the
/// full-resolution one divided by 2^L with no half-pixel shift: that is what
/// DistanceField::scale (distance_transform.hpp) assumes.
///
/// Performance: float throughout, row pointers, separable filters with interior loops the
/// compiler vectorises, O(1) allocation per call (none per pixel); the CannyWorkspace
/// overload reuses every buffer across calls (pyramids, many frames).

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "lcec/core/error.hpp"
#include "lcec/core/image.hpp"
#include "lcec/detail/float_bits.hpp"

namespace lcec {

/// Options of canny() (the first design's values: Gaussian 5x5 sigma 1.2, Canny 50/150, 8 bins).
struct CannyOptions {
  /// Gaussian before Sobel: standard deviation (pixels) and kernel size (odd; 1 = no blur).
  double gaussian_sigma = 1.2;
  int gaussian_size = 5;
  /// Hysteresis thresholds on the Sobel magnitude of the image scaled to 0..255 (L1
  /// |gx| + |gy| unless l2_gradient). Surviving pixels need m > low, seeds m > high.
  double low = 50, high = 150;
  /// Use sqrt(gx^2 + gy^2) instead of |gx| + |gy| (addition to the spec; OpenCV's L2gradient).
  bool l2_gradient = false;
  /// Median filter before the Gaussian: 0 = off, 3 or 5 (ARCHITECTURE.md "Measured choices": 5x5 helps against texture).
  int median_size = 0;
  /// Gradient orientation bins modulo 180 deg, in [1, 32] (see the file comment).
  int orientation_bins = 8;

  void validate() const {
    if (!std::isfinite(gaussian_sigma) || !(gaussian_sigma > 0)) {
      throw InvalidArgument("CannyOptions::gaussian_sigma must be finite and > 0, got " + std::to_string(gaussian_sigma));
    }
    if (gaussian_size < 1 || gaussian_size > 31 || gaussian_size % 2 == 0) {
      throw InvalidArgument("CannyOptions::gaussian_size must be odd in [1, 31], got " + std::to_string(gaussian_size));
    }
    if (!std::isfinite(low) || !(low >= 0)) throw InvalidArgument("CannyOptions::low must be finite and >= 0, got " + std::to_string(low));
    if (!std::isfinite(high) || !(high >= low)) {
      throw InvalidArgument("CannyOptions::high must be finite and >= low (" + std::to_string(low) + "), got " + std::to_string(high));
    }
    if (median_size != 0 && median_size != 3 && median_size != 5) {
      throw InvalidArgument("CannyOptions::median_size must be 0 (off), 3 or 5, got " + std::to_string(median_size));
    }
    if (orientation_bins < 1 || orientation_bins > 32) {
      throw InvalidArgument("CannyOptions::orientation_bins must be in [1, 32], got " + std::to_string(orientation_bins));
    }
  }
};

/// Result of canny().
struct EdgeMap {
  Image<std::uint8_t> edges;        ///< 1 on an edge pixel, 0 elsewhere
  Image<std::uint8_t> orientation;  ///< bin of the gradient direction at edge pixels (0..bins-1), 0 elsewhere
  int bins = 8;
  int count = 0;  ///< number of edge pixels
};

namespace detail {

/// Reflect-101 index (…, 2, 1 | 0, 1, 2, …, n-1 | n-2, …) for any i; n >= 1.
inline int reflect101(int i, int n) noexcept {
  if (n == 1) return 0;
  const int period = 2 * (n - 1);
  i %= period;
  if (i < 0) i += period;
  return i < n ? i : period - i;
}

/// Orientation bin boundaries (k + 1/2) 180/B as unit vectors, k = 0..B-1.
struct OrientationBinner {
  int bins = 8;
  std::array<double, 32> c{}, s{};
  explicit OrientationBinner(int b) : bins(b) {
    for (int k = 0; k < b; ++k) {
      const double phi = (k + 0.5) * M_PI / b;
      c[static_cast<std::size_t>(k)] = std::cos(phi);
      s[static_cast<std::size_t>(k)] = std::sin(phi);
    }
  }
  /// Bin of the direction (gx, gy) modulo 180 deg; (0, 0) gives bin 0.
  int operator()(double gx, double gy) const noexcept {
    if (gy < 0 || (gy == 0 && gx < 0)) {
      gx = -gx;
      gy = -gy;
    }
    // theta in [0, 180): count the boundaries phi_k <= theta (cross product >= 0 in the upper half plane).
    int count = 0;
    for (int k = 0; k < bins; ++k) count += (c[static_cast<std::size_t>(k)] * gy - s[static_cast<std::size_t>(k)] * gx >= 0) ? 1 : 0;
    return count == bins ? 0 : count;
  }
};

}  // namespace detail

/// Orientation bin (0..bins-1) of the direction (gx, gy) taken modulo 180 deg, with the
/// convention of the file comment (y down; bin 0 = horizontal gradient). (0, 0) gives 0.
inline int gradient_orientation_bin(double gx, double gy, int bins) {
  if (bins < 1 || bins > 32) throw InvalidArgument("gradient_orientation_bin: bins must be in [1, 32], got " + std::to_string(bins));
  if (!std::isfinite(gx) || !std::isfinite(gy)) throw InvalidArgument("gradient_orientation_bin: direction is not finite");
  return detail::OrientationBinner(bins)(gx, gy);
}

/// Buffers of canny(), kept between calls to avoid reallocating them.
struct CannyWorkspace {
  std::vector<float> filtered, padded, tmp, blurred, gx, gy, magnitude;  // magnitude: (w + 2) x (h + 2), zero border
  std::vector<std::uint8_t> state;                               // (w + 2) x (h + 2): 0 none, 1 candidate, 2 edge
  std::vector<std::int32_t> stack;
};

namespace detail {

inline void check_grey_input(const Image<float>& grey, const char* function) {
  if (grey.empty()) throw InvalidArgument(std::string(function) + ": grey image is empty");
  if (grey.channels() != 1) {
    throw InvalidArgument(std::string(function) + ": grey image must have 1 channel, got " + std::to_string(grey.channels()));
  }
  // Integer OR-reduction over the exponent bits (vectorises): NaN and +-inf have all ones.
  const float* p = grey.data();
  std::uint32_t bad = 0;
  for (std::size_t i = 0, n = grey.size(); i < n; ++i) bad |= static_cast<std::uint32_t>((float_bits(p[i]) & 0x7f800000u) == 0x7f800000u);
  if (bad != 0) throw InvalidArgument(std::string(function) + ": grey image contains NaN or infinite values");
}

/// Comparator network selecting the median of `inputs` values (min to the first slot, max to
/// the second): Batcher's odd-even merge sort on the next power of two, the padding wires
/// taken as +inf (their comparators removed or turned into relabelling), then pruned
/// backwards to the comparators the middle output depends on (9 inputs: 24 comparators,
/// 25 inputs: 113). Built once; correct for all inputs by the 0-1 principle (tested
/// exhaustively on binary inputs).
struct MedianNetwork {
  std::vector<std::pair<int, int>> comparators;
  int inputs = 0;
  int output = 0;
};

inline MedianNetwork make_median_network(int inputs) {
  int n = 1;
  while (n < inputs) n *= 2;
  std::vector<std::pair<int, int>> batcher;
  for (int p = 1; p < n; p *= 2)
    for (int k = p; k >= 1; k /= 2)
      for (int j = k % p; j + k < n; j += 2 * k)
        for (int i = 0; i < std::min(k, n - j - k); ++i)
          if ((i + j) / (2 * p) == (i + j + k) / (2 * p)) batcher.emplace_back(i + j, i + j + k);
  std::vector<int> slot(static_cast<std::size_t>(n));
  std::vector<char> infinite(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) {
    slot[static_cast<std::size_t>(i)] = i;
    infinite[static_cast<std::size_t>(i)] = i >= inputs ? 1 : 0;
  }
  std::vector<std::pair<int, int>> forward;
  for (const auto& [a, b] : batcher) {
    const std::size_t ua = static_cast<std::size_t>(a), ub = static_cast<std::size_t>(b);
    if (infinite[ub]) continue;  // the max is already at b
    if (infinite[ua]) {          // a takes b's value, b becomes +inf: relabel
      std::swap(slot[ua], slot[ub]);
      std::swap(infinite[ua], infinite[ub]);
      continue;
    }
    forward.emplace_back(slot[ua], slot[ub]);
  }
  MedianNetwork network;
  network.inputs = inputs;
  network.output = slot[static_cast<std::size_t>(inputs / 2)];
  std::vector<char> needed(static_cast<std::size_t>(n), 0);
  needed[static_cast<std::size_t>(network.output)] = 1;
  for (auto it = forward.rbegin(); it != forward.rend(); ++it) {
    const std::size_t ua = static_cast<std::size_t>(it->first), ub = static_cast<std::size_t>(it->second);
    if (needed[ua] || needed[ub]) {
      needed[ua] = needed[ub] = 1;
      network.comparators.push_back(*it);
    }
  }
  std::reverse(network.comparators.begin(), network.comparators.end());
  return network;
}

inline const MedianNetwork& median_network(int size) {
  static const MedianNetwork three = make_median_network(9), five = make_median_network(25);
  return size == 3 ? three : five;
}

/// Median of the size x size window (replicate border), size 3 or 5: the selection network
/// applied to blocks of 64 pixels at once (vectorised min / max), no per-pixel allocation.
inline void median_filter(const float* src, float* dst, int w, int h, int size, std::vector<float>& padded) {
  const int r = size / 2, pw = w + 2 * r;
  const std::size_t spw = static_cast<std::size_t>(pw);
  padded.resize(spw * static_cast<std::size_t>(h + 2 * r));
  for (int y = 0; y < h + 2 * r; ++y) {
    const float* in = src + static_cast<std::size_t>(std::clamp(y - r, 0, h - 1)) * static_cast<std::size_t>(w);
    float* out = padded.data() + static_cast<std::size_t>(y) * spw;
    for (int x = 0; x < r; ++x) {
      out[x] = in[0];
      out[w + r + x] = in[w - 1];
    }
    std::copy(in, in + w, out + r);
  }
  const MedianNetwork& network = median_network(size);
  constexpr int kBlock = 64;
  const int n = size * size;
  std::vector<float> block(static_cast<std::size_t>(n * kBlock), 0.0f);
  for (int y = 0; y < h; ++y) {
    float* out = dst + static_cast<std::size_t>(y) * static_cast<std::size_t>(w);
    for (int x0 = 0; x0 < w; x0 += kBlock) {
      const int count = std::min(kBlock, w - x0);
      for (int k = 0; k < n; ++k) {
        const float* in = padded.data() + static_cast<std::size_t>(y + k / size) * spw + static_cast<std::size_t>(x0 + k % size);
        float* b = block.data() + static_cast<std::size_t>(k * kBlock);
        for (int i = 0; i < count; ++i) b[i] = in[i];
      }
      for (const auto& [ca, cb] : network.comparators) {
        float* a = block.data() + static_cast<std::size_t>(ca * kBlock);
        float* b = block.data() + static_cast<std::size_t>(cb * kBlock);
        for (int i = 0; i < kBlock; ++i) {
          const float lo = std::min(a[i], b[i]), hi = std::max(a[i], b[i]);
          a[i] = lo;
          b[i] = hi;
        }
      }
      const float* m = block.data() + static_cast<std::size_t>(network.output * kBlock);
      std::copy(m, m + count, out + x0);
    }
  }
}

/// Separable Gaussian of size `size` with `gain` folded into the weights; reflect-101 border.
inline void gaussian_blur(const float* src, float* tmp, float* dst, int w, int h, int size, double sigma, float gain) {
  const int r = size / 2;
  std::vector<float> kernel(static_cast<std::size_t>(size));
  double sum = 0;
  for (int i = 0; i < size; ++i) sum += std::exp(-0.5 * (i - r) * (i - r) / (sigma * sigma));
  for (int i = 0; i < size; ++i) kernel[static_cast<std::size_t>(i)] = static_cast<float>(std::exp(-0.5 * (i - r) * (i - r) / (sigma * sigma)) / sum);
  const std::size_t sw = static_cast<std::size_t>(w);
  // Horizontal pass into tmp (unscaled), interior vectorised, borders by reflection.
  const int x_begin = std::min(r, w), x_end = std::max(w - r, x_begin);
  for (int y = 0; y < h; ++y) {
    const float* in = src + static_cast<std::size_t>(y) * sw;
    float* out = tmp + static_cast<std::size_t>(y) * sw;
    for (int x = x_begin; x < x_end; ++x) out[x] = 0.0f;
    for (int k = 0; k < size; ++k) {
      const float kw = kernel[static_cast<std::size_t>(k)];
      const int shift = k - r;
      for (int x = x_begin; x < x_end; ++x) out[x] += kw * in[x + shift];
    }
    const auto border = [&](int x) {
      float acc = 0.0f;
      for (int k = 0; k < size; ++k) acc += kernel[static_cast<std::size_t>(k)] * in[reflect101(x + k - r, w)];
      out[x] = acc;
    };
    for (int x = 0; x < x_begin; ++x) border(x);
    for (int x = x_end; x < w; ++x) border(x);
  }
  // Vertical pass into dst, with the gain.
  for (int k = 0; k < size; ++k) kernel[static_cast<std::size_t>(k)] *= gain;
  std::vector<const float*> rows(static_cast<std::size_t>(size));
  for (int y = 0; y < h; ++y) {
    for (int k = 0; k < size; ++k) rows[static_cast<std::size_t>(k)] = tmp + static_cast<std::size_t>(reflect101(y + k - r, h)) * sw;
    float* out = dst + static_cast<std::size_t>(y) * sw;
    const float* r0 = rows[0];
    const float k0 = kernel[0];
    for (int x = 0; x < w; ++x) out[x] = k0 * r0[x];
    for (int k = 1; k < size; ++k) {
      const float* rk = rows[static_cast<std::size_t>(k)];
      const float kw = kernel[static_cast<std::size_t>(k)];
      for (int x = 0; x < w; ++x) out[x] += kw * rk[x];
    }
  }
}

}  // namespace detail

/// Canny edges of a 1-channel image in [0, 1] (see the file comment), reusing `workspace`
/// and `out`'s images when their sizes already match. Throws InvalidArgument for an empty or
/// multi-channel image, NaN / infinite pixels, or bad options.
inline void canny(const Image<float>& grey, const CannyOptions& options, EdgeMap& out, CannyWorkspace& ws) {
  options.validate();
  detail::check_grey_input(grey, "canny");
  const int w = grey.width(), h = grey.height();
  const std::size_t n = grey.size(), sw = static_cast<std::size_t>(w);
  const int pw = w + 2;
  const std::size_t np = static_cast<std::size_t>(pw) * static_cast<std::size_t>(h + 2);
  ws.tmp.resize(n);
  ws.blurred.resize(n);
  ws.gx.resize(n);
  ws.gy.resize(n);
  ws.magnitude.assign(np, 0.0f);
  ws.state.assign(np, 0);

  // 1-2. Median, Gaussian (with the 255 gain folded in).
  const float* source = grey.data();
  if (options.median_size > 0) {
    ws.filtered.resize(n);
    detail::median_filter(source, ws.filtered.data(), w, h, options.median_size, ws.padded);
    source = ws.filtered.data();
  }
  if (options.gaussian_size > 1) {
    detail::gaussian_blur(source, ws.tmp.data(), ws.blurred.data(), w, h, options.gaussian_size, options.gaussian_sigma, 255.0f);
  } else {
    for (std::size_t i = 0; i < n; ++i) ws.blurred[i] = 255.0f * source[i];
  }

  // 3-4. Sobel (replicate border) and magnitude into the zero-bordered buffer.
  for (int y = 0; y < h; ++y) {
    const float* rm = ws.blurred.data() + static_cast<std::size_t>(std::max(y - 1, 0)) * sw;
    const float* r0 = ws.blurred.data() + static_cast<std::size_t>(y) * sw;
    const float* rp = ws.blurred.data() + static_cast<std::size_t>(std::min(y + 1, h - 1)) * sw;
    float* gx = ws.gx.data() + static_cast<std::size_t>(y) * sw;
    float* gy = ws.gy.data() + static_cast<std::size_t>(y) * sw;
    float* mag = ws.magnitude.data() + static_cast<std::size_t>(y + 1) * static_cast<std::size_t>(pw) + 1;
    const auto at = [&](int x) {
      const int xm = std::max(x - 1, 0), xp = std::min(x + 1, w - 1);
      gx[x] = (rm[xp] - rm[xm]) + 2.0f * (r0[xp] - r0[xm]) + (rp[xp] - rp[xm]);
      gy[x] = (rp[xm] + 2.0f * rp[x] + rp[xp]) - (rm[xm] + 2.0f * rm[x] + rm[xp]);
    };
    at(0);
    for (int x = 1; x < w - 1; ++x) {
      gx[x] = (rm[x + 1] - rm[x - 1]) + 2.0f * (r0[x + 1] - r0[x - 1]) + (rp[x + 1] - rp[x - 1]);
      gy[x] = (rp[x - 1] + 2.0f * rp[x] + rp[x + 1]) - (rm[x - 1] + 2.0f * rm[x] + rm[x + 1]);
    }
    if (w > 1) at(w - 1);
    if (options.l2_gradient) {
      for (int x = 0; x < w; ++x) mag[x] = std::sqrt(gx[x] * gx[x] + gy[x] * gy[x]);
    } else {
      for (int x = 0; x < w; ++x) mag[x] = std::abs(gx[x]) + std::abs(gy[x]);
    }
  }

  // 5. Non-maximum suppression; strong survivors go on the stack.
  const float low = static_cast<float>(options.low), high = static_cast<float>(options.high);
  constexpr float kTan22 = 0.41421356237309503f, kTan67 = 2.4142135623730949f;
  ws.stack.clear();
  for (int y = 0; y < h; ++y) {
    const std::size_t row = static_cast<std::size_t>(y + 1) * static_cast<std::size_t>(pw) + 1;
    const float* mag = ws.magnitude.data() + row;
    const float* up = mag - pw;
    const float* down = mag + pw;
    const float* gx = ws.gx.data() + static_cast<std::size_t>(y) * sw;
    const float* gy = ws.gy.data() + static_cast<std::size_t>(y) * sw;
    std::uint8_t* state = ws.state.data() + row;
    for (int x = 0; x < w; ++x) {
      const float m = mag[x];
      if (!(m > low)) continue;
      const float ax = std::abs(gx[x]), ay = std::abs(gy[x]);
      bool keep;
      if (ay < kTan22 * ax) {
        keep = m > mag[x - 1] && m >= mag[x + 1];
      } else if (ay > kTan67 * ax) {
        keep = m > up[x] && m >= down[x];
      } else {
        const int s = ((gx[x] < 0) != (gy[x] < 0)) ? -1 : 1;
        keep = m > up[x - s] && m > down[x + s];
      }
      if (!keep) continue;
      if (m > high) {
        state[x] = 2;
        ws.stack.push_back(static_cast<std::int32_t>(row + static_cast<std::size_t>(x)));
      } else {
        state[x] = 1;
      }
    }
  }

  // 6. Hysteresis: 8-connected growth from the strong pixels (the zero border stops it).
  const std::ptrdiff_t offsets[8] = {-pw - 1, -pw, -pw + 1, -1, 1, pw - 1, pw, pw + 1};
  std::uint8_t* state = ws.state.data();
  while (!ws.stack.empty()) {
    const std::int32_t p = ws.stack.back();
    ws.stack.pop_back();
    for (const std::ptrdiff_t o : offsets) {
      const std::ptrdiff_t q = p + o;
      if (state[q] == 1) {
        state[q] = 2;
        ws.stack.push_back(static_cast<std::int32_t>(q));
      }
    }
  }

  // Output: edges, orientation bins, count.
  if (out.edges.width() != w || out.edges.height() != h || out.edges.channels() != 1) out.edges = Image<std::uint8_t>(w, h, 1);
  if (out.orientation.width() != w || out.orientation.height() != h || out.orientation.channels() != 1) {
    out.orientation = Image<std::uint8_t>(w, h, 1);
  }
  out.bins = options.orientation_bins;
  const detail::OrientationBinner binner(options.orientation_bins);
  int count = 0;
  for (int y = 0; y < h; ++y) {
    const std::uint8_t* st = ws.state.data() + static_cast<std::size_t>(y + 1) * static_cast<std::size_t>(pw) + 1;
    const float* gx = ws.gx.data() + static_cast<std::size_t>(y) * sw;
    const float* gy = ws.gy.data() + static_cast<std::size_t>(y) * sw;
    std::uint8_t* e = out.edges.row(y);
    std::uint8_t* o = out.orientation.row(y);
    for (int x = 0; x < w; ++x) {
      if (st[x] == 2) {
        e[x] = 1;
        o[x] = static_cast<std::uint8_t>(binner(gx[x], gy[x]));
        ++count;
      } else {
        e[x] = 0;
        o[x] = 0;
      }
    }
  }
  out.count = count;
}

/// Canny edges of a 1-channel image in [0, 1] (see the file comment).
inline EdgeMap canny(const Image<float>& grey, const CannyOptions& options = {}) {
  CannyWorkspace workspace;
  EdgeMap out;
  canny(grey, options, out, workspace);
  return out;
}

/// Median filter of a 1-channel image, size 3 or 5 (replicate border), as canny's median_size
/// step (addition to the spec). Throws InvalidArgument for a bad size or image.
inline Image<float> median_filter(const Image<float>& grey, int size) {
  detail::check_grey_input(grey, "median_filter");
  if (size != 3 && size != 5) throw InvalidArgument("median_filter: size must be 3 or 5, got " + std::to_string(size));
  Image<float> out(grey.width(), grey.height(), 1);
  std::vector<float> padded;
  detail::median_filter(grey.data(), out.data(), grey.width(), grey.height(), size, padded);
  return out;
}

/// Half-resolution image for pyramids (see the file comment: [1 2 1]^2 / 16 centred on input
/// pixel (2x, 2y), size rounded down). Throws InvalidArgument for an empty or multi-channel
/// image or NaN / infinite pixels.
inline Image<float> downsample2(const Image<float>& grey) {
  detail::check_grey_input(grey, "downsample2");
  const int w = grey.width(), h = grey.height();
  const int ow = std::max(w / 2, 1), oh = std::max(h / 2, 1);
  const std::size_t sw = static_cast<std::size_t>(w);
  Image<float> out(ow, oh, 1);
  // Vertical [1 2 1] at the even rows into one row buffer, then horizontal [1 2 1] at even columns.
  std::vector<float> row(sw);
  for (int y = 0; y < oh; ++y) {
    const int yc = 2 * y;
    const float* a = grey.data() + static_cast<std::size_t>(detail::reflect101(yc - 1, h)) * sw;
    const float* b = grey.data() + static_cast<std::size_t>(std::min(yc, h - 1)) * sw;
    const float* c = grey.data() + static_cast<std::size_t>(detail::reflect101(yc + 1, h)) * sw;
    for (int x = 0; x < w; ++x) row[static_cast<std::size_t>(x)] = a[x] + 2.0f * b[x] + c[x];
    float* o = out.row(y);
    const int x_end = (w - 2) / 2;  // last x with 2x + 1 <= w - 1 (both neighbours inside)
    int x = 0;
    if (w >= 3) {
      o[0] = (2.0f * row[1] + 2.0f * row[0]) * (1.0f / 16.0f);
      x = 1;
      for (; x <= x_end && x < ow; ++x) {
        const std::size_t k = static_cast<std::size_t>(2 * x);
        o[x] = (row[k - 1] + 2.0f * row[k] + row[k + 1]) * (1.0f / 16.0f);
      }
    }
    for (; x < ow; ++x) {
      const int k = std::min(2 * x, w - 1);
      o[x] = (row[static_cast<std::size_t>(detail::reflect101(k - 1, w))] + 2.0f * row[static_cast<std::size_t>(k)] +
              row[static_cast<std::size_t>(detail::reflect101(k + 1, w))]) *
             (1.0f / 16.0f);
    }
  }
  return out;
}

}  // namespace lcec
