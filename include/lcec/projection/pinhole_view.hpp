#pragma once
/// \file
/// A distortion-free pinhole view of any camera model (a fisheye, a distorted pinhole, a
/// user's own model): the same optical centre and axes, so an extrinsic found in the view is
/// the camera's own. The Calibrator runs its image-side stages (segmentation, Canny,
/// distance transforms, DPCM) on such a view for camera types other than PinholeCamera.
///
/// The view keeps the source's resolution on the optical axis (its focal lengths are the
/// source's d uv / d(x/z, y/z) there) and covers the largest axis-aligned rectangle of the
/// normalised plane that the source images, up to PinholeViewOptions::max_fov_deg along each
/// axis. A fisheye's periphery beyond that (a pinhole cannot show 180 degrees) is not used.

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "lcec/core/camera.hpp"
#include "lcec/core/error.hpp"
#include "lcec/core/image.hpp"

namespace lcec {

struct PinholeViewOptions {
  /// Largest field of view of the view along each image axis, degrees, in (0, 170]. Wide
  /// views stretch the periphery (a pinhole's magnification grows as 1 / cos^2 of the angle)
  /// and, at a fixed working pixel budget, lower the resolution on the axis. Measured on the
  /// simulator's 190 degree rig (seeds 0-2, 10 scenes): 100 deg 0.08-0.095 deg / 0.02-0.026 m;
  /// 120 deg 0.21-0.27 deg (its view is downscaled to the budget); 80 deg one failure
  /// (flagged unreliable); 140 deg 0.43 deg.
  double max_fov_deg = 100;

  void validate() const {
    if (!(max_fov_deg > 0) || !(max_fov_deg <= 170)) {
      throw InvalidArgument("PinholeViewOptions::max_fov_deg must be in (0, 170], got " + std::to_string(max_fov_deg));
    }
  }
};

/// Where each pixel of the view samples its source image (NaN: nowhere).
struct SourcePixel {
  float u = std::numeric_limits<float>::quiet_NaN(), v = std::numeric_limits<float>::quiet_NaN();
};

template <class Scalar>
struct PinholeView {
  PinholeCamera<Scalar> camera;  ///< the view's camera (no distortion)
  int source_width = 0, source_height = 0;
  Image<SourcePixel> source_pixel;  ///< camera.width() x camera.height()
};

/// The pinhole view of `source` (see the file comment). Throws InvalidArgument when the
/// source does not image its own optical axis inside its image.
template <class Camera>
PinholeView<typename Camera::scalar> make_pinhole_view(const Camera& source, const PinholeViewOptions& options = {}) {
  check_camera_model<Camera>();
  options.validate();
  using Scalar = typename Camera::scalar;
  using Vec2 = Eigen::Matrix<Scalar, 2, 1>;
  using Vec3 = Eigen::Matrix<Scalar, 3, 1>;
  Vec2 centre;
  if (!source.project(Vec3(0, 0, 1), centre) || !source.in_image(centre)) {
    throw InvalidArgument("make_pinhole_view: the camera does not image its optical axis inside its image");
  }
  const Vec2 focal = detail::axis_focal_lengths(source, "make_pinhole_view");
  const double fx = static_cast<double>(focal.x()), fy = static_cast<double>(focal.y());
  const auto imaged = [&](double x, double y) {
    Vec2 uv;
    return source.project(Vec3(static_cast<Scalar>(x), static_cast<Scalar>(y), Scalar(1)), uv) && source.in_image(uv);
  };
  // Along each half-axis, the farthest imaged point (the source's image of a ray from the
  // axis outwards leaves the image once), capped by the field of view.
  const double cap = std::tan(options.max_fov_deg * 0.5 * 3.14159265358979323846 / 180.0);
  const auto reach = [&](double dx, double dy) {
    if (imaged(cap * dx, cap * dy)) return cap;
    double inside = 0, outside = cap;
    for (int i = 0; i < 60; ++i) {
      const double mid = 0.5 * (inside + outside);
      (imaged(mid * dx, mid * dy) ? inside : outside) = mid;
    }
    return inside;
  };
  double left = reach(-1, 0), right = reach(1, 0), top = reach(0, -1), bottom = reach(0, 1);
  // The rectangle's corners lie farther out than its half-axes: shrink it about the axis
  // until its whole boundary is imaged.
  const auto boundary_imaged = [&](double s) {
    constexpr int kSamples = 64;
    for (int i = 0; i <= kSamples; ++i) {
      const double a = static_cast<double>(i) / kSamples;
      const double x = s * (-left + a * (left + right)), y = s * (-top + a * (top + bottom));
      if (!imaged(x, -s * top) || !imaged(x, s * bottom) || !imaged(-s * left, y) || !imaged(s * right, y)) return false;
    }
    return true;
  };
  if (!boundary_imaged(1)) {
    double inside = 0, outside = 1;
    for (int i = 0; i < 40; ++i) {
      const double mid = 0.5 * (inside + outside);
      (boundary_imaged(mid) ? inside : outside) = mid;
    }
    left *= inside, right *= inside, top *= inside, bottom *= inside;
  }
  // The bisections stop just inside the border: a view of a pinhole of the same size keeps
  // every pixel (1e-6 px of slack).
  const int width = static_cast<int>(std::floor((left + right) * fx + 1e-6));
  const int height = static_cast<int>(std::floor((top + bottom) * fy + 1e-6));
  if (width < 8 || height < 8) throw InvalidArgument("make_pinhole_view: the camera images less than 8x8 pixels of a pinhole view");

  // Pixel u covers x in [(u - 0.5 - cx) / fx, ...): u = -0.5 at x = -left.
  PinholeView<Scalar> view{PinholeCamera<Scalar>(static_cast<Scalar>(fx), static_cast<Scalar>(fy), static_cast<Scalar>(left * fx - 0.5),
                                                 static_cast<Scalar>(top * fy - 0.5), width, height),
                           source.width(), source.height(), Image<SourcePixel>(width, height)};
  for (int v = 0; v < height; ++v) {
    SourcePixel* row = view.source_pixel.row(v);
    for (int u = 0; u < width; ++u) {
      const Vec3 ray = view.camera.unproject(Vec2(static_cast<Scalar>(u), static_cast<Scalar>(v)));
      Vec2 uv;
      if (source.project(ray, uv) && source.in_image(uv)) row[u] = SourcePixel{static_cast<float>(uv.x()), static_cast<float>(uv.y())};
    }
  }
  return view;
}

/// The view's image of `source_image` (the source camera's image), bilinear; pixels that see
/// nothing of the source are black. Throws InvalidArgument when the size is not the source's.
template <class Scalar>
Image<Rgb8> resample(const Image<Rgb8>& source_image, const PinholeView<Scalar>& view) {
  if (source_image.channels() != 1) {
    throw InvalidArgument("resample: the image has " + std::to_string(source_image.channels()) + " channels of Rgb8; expected 1");
  }
  if (source_image.width() != view.source_width || source_image.height() != view.source_height) {
    throw InvalidArgument("resample: the image is " + std::to_string(source_image.width()) + "x" + std::to_string(source_image.height()) +
                          " but the view's source camera is " + std::to_string(view.source_width) + "x" + std::to_string(view.source_height));
  }
  const int w = view.camera.width(), h = view.camera.height();
  const int max_x = view.source_width - 1, max_y = view.source_height - 1;
  Image<Rgb8> out(w, h);
  for (int v = 0; v < h; ++v) {
    const SourcePixel* map = view.source_pixel.row(v);
    Rgb8* row = out.row(v);
    for (int u = 0; u < w; ++u) {
      if (!(map[u].u == map[u].u)) continue;  // NaN: outside the source
      // in_image allows [-0.5, size - 0.5): clamp the taps to the border pixels.
      const float x = std::clamp(map[u].u, 0.0f, static_cast<float>(max_x)), y = std::clamp(map[u].v, 0.0f, static_cast<float>(max_y));
      const int x0 = std::min(static_cast<int>(x), std::max(0, max_x - 1)), y0 = std::min(static_cast<int>(y), std::max(0, max_y - 1));
      const int x1 = std::min(x0 + 1, max_x), y1 = std::min(y0 + 1, max_y);
      const float ax = x - static_cast<float>(x0), ay = y - static_cast<float>(y0);
      const Rgb8 &p00 = source_image(x0, y0), &p10 = source_image(x1, y0), &p01 = source_image(x0, y1), &p11 = source_image(x1, y1);
      const auto mix = [&](std::uint8_t a, std::uint8_t b, std::uint8_t c, std::uint8_t d) {
        const float top_row = static_cast<float>(a) + ax * (static_cast<float>(b) - static_cast<float>(a));
        const float bottom_row = static_cast<float>(c) + ax * (static_cast<float>(d) - static_cast<float>(c));
        return static_cast<std::uint8_t>(std::lround(top_row + ay * (bottom_row - top_row)));
      };
      row[u] = Rgb8{mix(p00.r, p10.r, p01.r, p11.r), mix(p00.g, p10.g, p01.g, p11.g), mix(p00.b, p10.b, p01.b, p11.b)};
    }
  }
  return out;
}

}  // namespace lcec
