#pragma once
/// \file
/// Densification of a virtual view for segmentation (ARCHITECTURE.md "Measured choices"). A separate step: it
/// reads a VirtualView and returns new images, the view (and its index map) is never changed.
///
/// densify_depth: down each column, between two vertically adjacent valid pixels (index >= 0)
/// y0 < y1 with 1 <= y1 - y0 - 1 <= max_gap_px empty pixels in between and a relative depth
/// jump |d1 - d0| / min(d0, d1) < max_relative_jump, the empty pixels get the depth whose
/// *inverse* is linear in y: 1/d = (1 - s)/d0 + s/d1, s = (y - y0)/(y1 - y0) (a plane seen
/// by a pinhole camera has inverse depth affine in the pixel). Then, when horizontal_fill is
/// set, a 1-px horizontal fill: a still-empty pixel whose left and right neighbours are filled
/// and pass the same jump test gets the inverse-depth mean of the two. Nearest or box fills
/// make false depth steps at every beam; this does not.
///
/// densify_intensity: the same pixels are filled (the same depth-based tests decide), with the
/// LIP value interpolated linearly in y (or the mean of left and right).
///
/// dilate: the simple alternative — each empty (0) pixel takes the max (or the smallest
/// non-zero value) of its (2 radius + 1)^2 window; non-empty pixels are kept.

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "lcec/core/error.hpp"
#include "lcec/core/image.hpp"
#include "lcec/projection/virtual_camera.hpp"

namespace lcec {

/// Options of densify_depth / densify_intensity.
struct DensifyOptions {
  /// Largest run of empty pixels (in a column) that is filled.
  int max_gap_px = 8;
  /// Largest relative depth jump |d1 - d0| / min(d0, d1) (exclusive) across which a gap is filled.
  double max_relative_jump = 0.15;
  /// Also fill single empty pixels between two filled horizontal neighbours.
  bool horizontal_fill = true;

  void validate() const {
    if (max_gap_px < 0) throw InvalidArgument("DensifyOptions::max_gap_px must be >= 0, got " + std::to_string(max_gap_px));
    if (!std::isfinite(max_relative_jump) || !(max_relative_jump >= 0)) {
      throw InvalidArgument("DensifyOptions::max_relative_jump must be finite and >= 0, got " + std::to_string(max_relative_jump));
    }
  }
};

namespace detail {

inline bool depth_compatible(float d0, float d1, double max_relative_jump) noexcept {
  const double lo = std::min(d0, d1), hi = std::max(d0, d1);
  return lo > 0 && (hi - lo) < max_relative_jump * lo;
}

// Fills `depth` (0 = empty) and optionally `value` (same pixels) in place. `valid` marks the
// original points; interpolation runs only between them (filled pixels are not sources for
// the column pass).
inline void densify_in_place(Image<float>& depth, Image<float>* value, const Image<std::int32_t>& index, const DensifyOptions& options) {
  options.validate();
  const int w = depth.width(), h = depth.height();
  const double jump = options.max_relative_jump;
  // Down every column at once, row by row (the order the images are stored in): last[x] is
  // column x's latest valid row. A fill writes only between two valid pixels, so each
  // column's result is that of its own top-down walk.
  std::vector<int> last(static_cast<std::size_t>(w), -1);
  for (int y = 0; y < h; ++y) {
    const std::int32_t* valid = index.row(y);
    for (int x = 0; x < w; ++x) {
      if (valid[x] < 0) continue;
      int& above = last[static_cast<std::size_t>(x)];
      const int gap = y - above - 1;
      if (above >= 0 && gap >= 1 && gap <= options.max_gap_px) {
        const float d0 = depth(x, above), d1 = depth(x, y);
        if (depth_compatible(d0, d1, jump)) {
          const double inv0 = 1.0 / d0, inv1 = 1.0 / d1;
          const double span = static_cast<double>(y - above);
          for (int k = above + 1; k < y; ++k) {
            const double s = static_cast<double>(k - above) / span;
            depth(x, k) = static_cast<float>(1.0 / ((1.0 - s) * inv0 + s * inv1));
            if (value != nullptr) {
              (*value)(x, k) = static_cast<float>((1.0 - s) * (*value)(x, above) + s * (*value)(x, y));
            }
          }
        }
      }
      above = y;
    }
  }
  if (!options.horizontal_fill || w < 3) return;
  // Decide all horizontal fills from the column-filled image, then write them (so a fill
  // never feeds the next one in the same row).
  std::vector<std::int32_t> fills;
  for (int y = 0; y < h; ++y) {
    for (int x = 1; x + 1 < w; ++x) {
      if (depth(x, y) > 0) continue;
      const float dl = depth(x - 1, y), dr = depth(x + 1, y);
      if (depth_compatible(dl, dr, jump)) fills.push_back(y * w + x);
    }
  }
  for (const std::int32_t p : fills) {
    const int x = p % w, y = p / w;
    const double dl = depth(x - 1, y), dr = depth(x + 1, y);
    const float d = static_cast<float>(2.0 / (1.0 / dl + 1.0 / dr));
    if (value != nullptr) (*value)(x, y) = 0.5f * ((*value)(x - 1, y) + (*value)(x + 1, y));
    depth(x, y) = d;
  }
}

}  // namespace detail

/// Metric depth (metres, 0 = empty) of `view`, densified as the file comment says.
template <class Scalar>
Image<float> densify_depth(const VirtualView<Scalar>& view, const DensifyOptions& options = {}) {
  Image<float> depth = view.depth;
  detail::densify_in_place(depth, nullptr, view.index, options);
  return depth;
}

/// LIP of `view` densified at the same pixels as densify_depth (linear in y / mean of
/// neighbours).
template <class Scalar>
Image<float> densify_intensity(const VirtualView<Scalar>& view, const DensifyOptions& options = {}) {
  Image<float> depth = view.depth;
  Image<float> lip = view.lip;
  detail::densify_in_place(depth, &lip, view.index, options);
  return lip;
}

/// How dilate() fills an empty pixel.
enum class DilateMode {
  max,          ///< the largest value of the window (intensity)
  min_nonzero,  ///< the smallest non-zero value of the window (depth: the foreground)
};

/// Fills each empty (== 0) pixel of a 1-channel image with the max (or smallest non-zero
/// value) of its (2 radius + 1)^2 window; other pixels are kept. Separable, O(radius) a pixel.
inline Image<float> dilate(const Image<float>& image, int radius, DilateMode mode = DilateMode::max) {
  if (image.channels() != 1) throw InvalidArgument("dilate: expected a 1-channel image, got " + std::to_string(image.channels()) + " channels");
  if (radius < 0) throw InvalidArgument("dilate: radius must be >= 0, got " + std::to_string(radius));
  const int w = image.width(), h = image.height();
  const bool use_max = mode == DilateMode::max;
  const float none = use_max ? -std::numeric_limits<float>::infinity() : std::numeric_limits<float>::infinity();
  const auto better = [use_max](float a, float b) { return use_max ? std::max(a, b) : std::min(a, b); };
  const auto source = [use_max, none](float v) { return (!use_max && v == 0.0f) ? none : v; };
  Image<float> rows(w, h, 1, none);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      float best = none;
      for (int k = std::max(0, x - radius); k <= std::min(w - 1, x + radius); ++k) best = better(best, source(image(k, y)));
      rows(x, y) = best;
    }
  }
  Image<float> out = image;
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      if (image(x, y) != 0.0f) continue;
      float best = none;
      for (int k = std::max(0, y - radius); k <= std::min(h - 1, y + radius); ++k) best = better(best, rows(x, k));
      out(x, y) = std::isfinite(best) ? best : 0.0f;
    }
  }
  return out;
}

}  // namespace lcec
