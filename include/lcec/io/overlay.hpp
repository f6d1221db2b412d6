#pragma once
/// \file
/// A LiDAR cloud drawn over a camera image, coloured by depth: the picture one looks at
/// to judge an extrinsic (edges of cars, poles and walls should line up).
///
/// Each point p_lidar goes to the camera frame as p_camera = T_camera_lidar * p_lidar, is
/// projected with the camera model, and is drawn as a filled disc coloured by its depth
/// (camera-frame z, metres). Far points are drawn first, so the nearest point is on top
/// wherever discs overlap.

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <iterator>
#include <sstream>
#include <string>
#include <vector>

#include "lcec/core/camera.hpp"
#include "lcec/core/error.hpp"
#include "lcec/core/finite.hpp"
#include "lcec/core/image.hpp"
#include "lcec/core/point_traits.hpp"
#include "lcec/core/se3.hpp"
#include "lcec/io/image_io.hpp"

namespace lcec {

/// How draw_projected_points colours and sizes the points.
struct OverlayOptions {
  /// Depth (camera-frame z, metres) mapped to the near and far ends of depth_colour();
  /// nearer and farther points take the end colours. Both 0 (the default): the 2nd and
  /// 98th percentiles of the depths of the points that are drawn.
  double min_depth = 0;
  double max_depth = 0;
  /// Disc radius in pixels: the pixels within `radius` of the point's pixel (0: one pixel).
  int radius = 1;
  /// Points farther than this from the camera centre (Euclidean, metres) are not drawn;
  /// may be infinity.
  double max_range = 80;

  /// Throws InvalidArgument naming the bad field.
  void validate() const {
    if (!std::isfinite(min_depth) || !std::isfinite(max_depth)) {
      throw InvalidArgument("OverlayOptions: min_depth and max_depth must be finite, got " + std::to_string(min_depth) + " and " +
                            std::to_string(max_depth));
    }
    const bool automatic = min_depth == 0 && max_depth == 0;
    if (!automatic && !(min_depth >= 0 && min_depth < max_depth)) {
      throw InvalidArgument("OverlayOptions: min_depth must be >= 0 and < max_depth (or both 0 for an automatic range), got min_depth = " +
                            std::to_string(min_depth) + ", max_depth = " + std::to_string(max_depth));
    }
    if (radius < 0 || radius > kMaxRadius) {
      throw InvalidArgument("OverlayOptions: radius must be in [0, " + std::to_string(kMaxRadius) + "] pixels, got " + std::to_string(radius));
    }
    if (!(max_range > 0)) throw InvalidArgument("OverlayOptions: max_range must be > 0 metres, got " + std::to_string(max_range));
  }

  /// Largest accepted radius: a bigger disc hides the image it is meant to be judged on.
  static constexpr int kMaxRadius = 64;
};

/// Colour of a normalised depth t in [0, 1], near (0) to far (1); t outside is clamped and
/// NaN taken as 0. A rainbow of fully saturated colours, linear between the anchors
///   t = 0 red (255,0,0), 0.25 yellow (255,255,0), 0.5 green (0,255,0),
///   0.75 cyan (0,255,255), 1 blue (0,0,255),
/// so the hue rises steadily from 0 deg (near) to 240 deg (far) and b - r never decreases
/// with t (it climbs from -255 to 255 between t = 0.25 and 0.75).
inline Rgb8 depth_colour(double t) {
  if (!(t > 0.0)) t = 0.0;  // also NaN
  if (t > 1.0) t = 1.0;
  constexpr int kSegments = 4;
  constexpr double kAnchors[kSegments + 1][3] = {{255, 0, 0}, {255, 255, 0}, {0, 255, 0}, {0, 255, 255}, {0, 0, 255}};
  const double x = t * kSegments;
  const int k = std::min(static_cast<int>(x), kSegments - 1);
  const double f = x - k;
  const auto channel = [&](int c) {
    const double value = kAnchors[k][c] + (kAnchors[k + 1][c] - kAnchors[k][c]) * f;
    return static_cast<std::uint8_t>(std::lround(value));
  };
  return Rgb8{channel(0), channel(1), channel(2)};
}

namespace detail {

/// One projected point: its pixel, depth and position in the cloud.
struct OverlayDot {
  double depth;
  std::size_t index;
  int u;
  int v;
};

/// The q-quantile (0..1) of the dots' depths, linear between order statistics; `dots` is
/// sorted by depth, farthest first.
inline double depth_quantile(const std::vector<OverlayDot>& dots, double q) {
  const std::size_t n = dots.size();
  const double position = q * static_cast<double>(n - 1);
  const auto below = static_cast<std::size_t>(std::floor(position));
  const std::size_t above = std::min(below + 1, n - 1);
  const double fraction = position - static_cast<double>(below);
  const double a = dots[n - 1 - below].depth;  // ascending order statistic `below`
  const double b = dots[n - 1 - above].depth;
  return a + (b - a) * fraction;
}

}  // namespace detail

/// A copy of `image` with the points of `cloud` (any range of points, LiDAR frame) drawn on
/// it as discs coloured by depth (see OverlayOptions, depth_colour()). A point is drawn
/// when it is in front of the camera, within options.max_range, and projects inside the
/// image; `*points_drawn` (when given) receives how many were, counting those later
/// covered by nearer ones.
///
/// Throws InvalidArgument when the image size differs from camera.width() x height(), the
/// image holds more than one Rgb8 per pixel, the cloud is empty, a point has a non-finite
/// x, y or z (the message gives its index), T_camera_lidar is not finite, or an option is
/// out of range.
template <class Cloud, class Camera, class Scalar>
Image<Rgb8> draw_projected_points(const Image<Rgb8>& image, const Cloud& cloud, const Camera& camera,
                                  const Isometry3<Scalar>& T_camera_lidar, const OverlayOptions& options = {},
                                  std::size_t* points_drawn = nullptr) {
  check_camera_model<Camera>();
  check_point_type<cloud_point_t<Cloud>>();
  using CameraScalar = typename Camera::scalar;
  using Vec3 = Eigen::Matrix<Scalar, 3, 1>;
  using CameraVec2 = Eigen::Matrix<CameraScalar, 2, 1>;

  options.validate();
  if (image.width() != camera.width() || image.height() != camera.height()) {
    throw InvalidArgument("draw_projected_points: the image is " + std::to_string(image.width()) + "x" + std::to_string(image.height()) +
                          " but the camera is " + std::to_string(camera.width()) + "x" + std::to_string(camera.height()));
  }
  if (image.channels() != 1) {
    throw InvalidArgument("draw_projected_points: the image must hold one Rgb8 per pixel (channels() == 1), got " +
                          std::to_string(image.channels()));
  }
  if (!all_finite(T_camera_lidar.matrix())) throw InvalidArgument("draw_projected_points: T_camera_lidar has a non-finite entry");
  const auto begin = std::begin(cloud);
  const auto end = std::end(cloud);
  if (begin == end) throw InvalidArgument("draw_projected_points: the cloud is empty");

  std::vector<detail::OverlayDot> dots;
  std::size_t index = 0;
  for (auto it = begin; it != end; ++it, ++index) {
    const Vec3 p_lidar = point_xyz<Scalar>(*it);
    if (!all_finite(p_lidar)) {
      std::ostringstream message;
      message << "draw_projected_points: point " << index << " of the cloud has a non-finite coordinate (x y z = "
              << p_lidar.transpose() << ")";
      throw InvalidArgument(message.str());
    }
    const Vec3 p_camera = T_camera_lidar * p_lidar;
    if (!(static_cast<double>(p_camera.norm()) <= options.max_range)) continue;
    CameraVec2 uv;
    if (!camera.project(p_camera.template cast<CameraScalar>(), uv) || !camera.in_image(uv)) continue;
    // Nearest pixel centre; computed in double and clamped because u + 0.5 can round up to
    // `width` in float when u sits just below the image edge at width - 0.5.
    const int u = std::clamp(static_cast<int>(std::floor(static_cast<double>(uv.x()) + 0.5)), 0, image.width() - 1);
    const int v = std::clamp(static_cast<int>(std::floor(static_cast<double>(uv.y()) + 0.5)), 0, image.height() - 1);
    dots.push_back({static_cast<double>(p_camera.z()), index, u, v});
  }
  if (points_drawn != nullptr) *points_drawn = dots.size();

  Image<Rgb8> out = image;
  if (dots.empty()) return out;

  // Farthest first; equal depths in cloud order, so the result does not depend on the sort.
  std::sort(dots.begin(), dots.end(), [](const detail::OverlayDot& a, const detail::OverlayDot& b) {
    return a.depth != b.depth ? a.depth > b.depth : a.index < b.index;
  });

  double depth_near = options.min_depth, depth_far = options.max_depth;
  if (depth_near == 0 && depth_far == 0) {
    depth_near = detail::depth_quantile(dots, 0.02);
    depth_far = detail::depth_quantile(dots, 0.98);
  }
  const double span = depth_far - depth_near;

  const int r = options.radius;
  for (const detail::OverlayDot& dot : dots) {
    const Rgb8 colour = depth_colour(span > 0 ? (dot.depth - depth_near) / span : 0.0);
    for (int dy = -r; dy <= r; ++dy) {
      for (int dx = -r; dx <= r; ++dx) {
        if (dx * dx + dy * dy > r * r || !out.contains(dot.u + dx, dot.v + dy)) continue;
        out(dot.u + dx, dot.v + dy) = colour;
      }
    }
  }
  return out;
}

/// draw_projected_points written as a PNG to `path`; errors as it and write_png.
template <class Cloud, class Camera, class Scalar>
void save_overlay_png(const std::string& path, const Image<Rgb8>& image, const Cloud& cloud, const Camera& camera,
                      const Isometry3<Scalar>& T_camera_lidar, const OverlayOptions& options = {}, std::size_t* points_drawn = nullptr) {
  write_png(path, draw_projected_points(image, cloud, camera, T_camera_lidar, options, points_drawn));
}

}  // namespace lcec
