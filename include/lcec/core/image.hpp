#pragma once
/// \file
/// A minimal owning image: row-major, interleaved channels, no padding.
///
/// `Image<float>` with 1–3 channels is what segmenters receive (values in [0, 1]);
/// `Image<Rgb8>` holds camera frames; `Image<std::uint8_t>` grey frames and masks.

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "lcec/core/error.hpp"

namespace lcec {

/// One 8-bit RGB pixel.
struct Rgb8 {
  std::uint8_t r = 0;
  std::uint8_t g = 0;
  std::uint8_t b = 0;
  friend bool operator==(const Rgb8& lhs, const Rgb8& rhs) { return lhs.r == rhs.r && lhs.g == rhs.g && lhs.b == rhs.b; }
  friend bool operator!=(const Rgb8& lhs, const Rgb8& rhs) { return !(lhs == rhs); }
};

/// Row-major image of `width x height` pixels with `channels` interleaved values of type T
/// each. Pixel (x, y) channel c lives at `data()[(y * width + x) * channels + c]`.
template <class T>
class Image {
 public:
  using value_type = T;

  Image() = default;

  /// Throws InvalidArgument for negative sizes or a channel count outside [1, 4].
  Image(int width, int height, int channels = 1, const T& fill = T{}) : width_(width), height_(height), channels_(channels) {
    if (width < 0 || height < 0) {
      throw InvalidArgument("Image: negative size " + std::to_string(width) + "x" + std::to_string(height));
    }
    if (channels < 1 || channels > 4) {
      throw InvalidArgument("Image: channels must be in [1, 4], got " + std::to_string(channels));
    }
    data_.assign(static_cast<std::size_t>(width) * static_cast<std::size_t>(height) * static_cast<std::size_t>(channels), fill);
  }

  int width() const noexcept { return width_; }
  int height() const noexcept { return height_; }
  int channels() const noexcept { return channels_; }
  bool empty() const noexcept { return data_.empty(); }
  std::size_t size() const noexcept { return data_.size(); }

  /// True when (x, y) is a pixel of the image.
  bool contains(int x, int y) const noexcept { return x >= 0 && y >= 0 && x < width_ && y < height_; }

  T& operator()(int x, int y, int c = 0) noexcept { return data_[index(x, y, c)]; }
  const T& operator()(int x, int y, int c = 0) const noexcept { return data_[index(x, y, c)]; }

  /// Bounds-checked access; throws InvalidArgument naming the pixel.
  const T& at(int x, int y, int c = 0) const {
    if (!contains(x, y) || c < 0 || c >= channels_) {
      throw InvalidArgument("Image::at: pixel (" + std::to_string(x) + ", " + std::to_string(y) + ", " + std::to_string(c) +
                            ") outside " + std::to_string(width_) + "x" + std::to_string(height_) + "x" +
                            std::to_string(channels_));
    }
    return data_[index(x, y, c)];
  }

  T* data() noexcept { return data_.data(); }
  const T* data() const noexcept { return data_.data(); }
  T* row(int y) noexcept { return data_.data() + static_cast<std::size_t>(y) * static_cast<std::size_t>(width_) * static_cast<std::size_t>(channels_); }
  const T* row(int y) const noexcept {
    return data_.data() + static_cast<std::size_t>(y) * static_cast<std::size_t>(width_) * static_cast<std::size_t>(channels_);
  }

  void fill(const T& value) { data_.assign(data_.size(), value); }

 private:
  std::size_t index(int x, int y, int c) const noexcept {
    return (static_cast<std::size_t>(y) * static_cast<std::size_t>(width_) + static_cast<std::size_t>(x)) * static_cast<std::size_t>(channels_) +
           static_cast<std::size_t>(c);
  }

  int width_ = 0;
  int height_ = 0;
  int channels_ = 1;
  std::vector<T> data_;
};

/// ITU-R BT.601 luma of an RGB pixel, in [0, 255].
inline float luma(const Rgb8& p) noexcept { return 0.299f * p.r + 0.587f * p.g + 0.114f * p.b; }

/// Grey image in [0, 1] from an RGB frame (BT.601 weights).
inline Image<float> to_grey(const Image<Rgb8>& rgb) {
  Image<float> grey(rgb.width(), rgb.height(), 1);
  const Rgb8* src = rgb.data();
  float* dst = grey.data();
  for (std::size_t i = 0, n = grey.size(); i < n; ++i) dst[i] = luma(src[i]) * (1.0f / 255.0f);
  return grey;
}

/// Grey image in [0, 1] from an 8-bit grey frame.
inline Image<float> to_grey(const Image<std::uint8_t>& grey8) {
  if (grey8.channels() != 1) {
    throw InvalidArgument("to_grey: expected a 1-channel 8-bit image, got " + std::to_string(grey8.channels()) + " channels");
  }
  Image<float> grey(grey8.width(), grey8.height(), 1);
  for (std::size_t i = 0, n = grey.size(); i < n; ++i) grey.data()[i] = grey8.data()[i] * (1.0f / 255.0f);
  return grey;
}

/// Three-channel float image in [0, 1] (r, g, b interleaved), the form segmenters receive.
inline Image<float> to_float(const Image<Rgb8>& rgb) {
  Image<float> out(rgb.width(), rgb.height(), 3);
  const Rgb8* src = rgb.data();
  float* dst = out.data();
  for (std::size_t i = 0, n = rgb.size(); i < n; ++i) {
    dst[3 * i + 0] = src[i].r * (1.0f / 255.0f);
    dst[3 * i + 1] = src[i].g * (1.0f / 255.0f);
    dst[3 * i + 2] = src[i].b * (1.0f / 255.0f);
  }
  return out;
}

namespace detail {

/// Source pixels and weights of each output pixel when n input pixels are averaged down to
/// m (m <= n): output k covers the input interval [k n/m, (k+1) n/m), each input pixel
/// weighted by its overlap; the weights of one output sum to 1.
struct AreaTaps {
  std::vector<int> first, count;
  std::vector<float> weights;  // concatenated, count[k] per output
  std::vector<std::size_t> offset;
};

inline AreaTaps area_taps(int n, int m) {
  AreaTaps taps;
  const double scale = static_cast<double>(n) / static_cast<double>(m);
  for (int k = 0; k < m; ++k) {
    const double lo = k * scale, hi = (k + 1) * scale;
    const int first = static_cast<int>(lo), last = std::min(n - 1, static_cast<int>(std::ceil(hi)) - 1);
    taps.first.push_back(first);
    taps.count.push_back(last - first + 1);
    taps.offset.push_back(taps.weights.size());
    for (int i = first; i <= last; ++i) {
      const double overlap = std::min(hi, i + 1.0) - std::max(lo, static_cast<double>(i));
      taps.weights.push_back(static_cast<float>(overlap / scale));
    }
  }
  return taps;
}

}  // namespace detail

/// `rgb` averaged down to width x height (each at most the input's): every output pixel is
/// the area-weighted mean of the input pixels it covers, so pixel centres map as
/// x_out + 0.5 = (x_in + 0.5) * width / rgb.width(), which PinholeCamera::resized matches.
/// Throws InvalidArgument for an empty input or a size that is not in [1, input size].
inline Image<Rgb8> resize_area(const Image<Rgb8>& rgb, int width, int height) {
  if (rgb.empty()) throw InvalidArgument("resize_area: the image is empty");
  if (width < 1 || height < 1 || width > rgb.width() || height > rgb.height()) {
    throw InvalidArgument("resize_area: cannot average " + std::to_string(rgb.width()) + "x" + std::to_string(rgb.height()) + " down to " +
                          std::to_string(width) + "x" + std::to_string(height));
  }
  const detail::AreaTaps tx = detail::area_taps(rgb.width(), width), ty = detail::area_taps(rgb.height(), height);
  // Horizontal pass into floats (r, g, b), then vertical.
  std::vector<float> rows(static_cast<std::size_t>(width) * static_cast<std::size_t>(rgb.height()) * 3);
  for (int y = 0; y < rgb.height(); ++y) {
    const Rgb8* src = rgb.row(y);
    float* dst = rows.data() + static_cast<std::size_t>(y) * static_cast<std::size_t>(width) * 3;
    for (int x = 0; x < width; ++x) {
      float r = 0, g = 0, b = 0;
      const float* w = tx.weights.data() + tx.offset[static_cast<std::size_t>(x)];
      for (int i = 0; i < tx.count[static_cast<std::size_t>(x)]; ++i) {
        const Rgb8& p = src[tx.first[static_cast<std::size_t>(x)] + i];
        r += w[i] * p.r;
        g += w[i] * p.g;
        b += w[i] * p.b;
      }
      dst[3 * x] = r;
      dst[3 * x + 1] = g;
      dst[3 * x + 2] = b;
    }
  }
  Image<Rgb8> out(width, height);
  const auto to_byte = [](float v) { return static_cast<std::uint8_t>(std::clamp(std::lround(v), 0L, 255L)); };
  for (int y = 0; y < height; ++y) {
    Rgb8* dst = out.row(y);
    const float* w = ty.weights.data() + ty.offset[static_cast<std::size_t>(y)];
    for (int x = 0; x < width; ++x) {
      float r = 0, g = 0, b = 0;
      for (int i = 0; i < ty.count[static_cast<std::size_t>(y)]; ++i) {
        const float* p = rows.data() + (static_cast<std::size_t>(ty.first[static_cast<std::size_t>(y)] + i) * static_cast<std::size_t>(width) + static_cast<std::size_t>(x)) * 3;
        r += w[i] * p[0];
        g += w[i] * p[1];
        b += w[i] * p[2];
      }
      dst[x] = Rgb8{to_byte(r), to_byte(g), to_byte(b)};
    }
  }
  return out;
}

}  // namespace lcec
