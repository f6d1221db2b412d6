#pragma once
// A synthetic scene for the matching and alignment tests: axis-aligned rectangles of uniform
// albedo in front of a background plane, ray-cast into a scanning LiDAR at the origin and
// into a pinhole camera at T_camera_lidar. Every parameter has the value tests/test_dpcm.cpp
// was written against as its default.

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

#include "lcec/core/camera.hpp"
#include "lcec/core/image.hpp"
#include "lcec/core/point_traits.hpp"
#include "lcec/core/se3.hpp"
#include "lcec/projection/layout.hpp"

namespace lcec::test {

/// A fronto-parallel rectangle of the LiDAR frame: the plane x = `x`, y in [y0, y1], z in
/// [z0, z1], of uniform albedo. With fold > 0 it is folded along its vertical centre line
/// like a book opened towards the LiDAR: x(y) = x - fold |y - (y0 + y1) / 2|, so its two
/// vertical sides are nearer than its middle (the outermost points of a side are the nearest).
struct Rectangle {
  double x, y0, y1, z0, z1;
  double albedo;
  Rgb8 tint;          // a mild per-rectangle colour, scaled by the albedo
  double fold = 0.0;  // depth slope of the two halves (m per m), >= 0
};

/// The rectangles of test_dpcm. Laid out so that no two overlap in the camera or the LiDAR
/// view, and all keep > 20 px from where the LiDAR's elevation range ends in the image
/// (v ~ 120 and ~ 320): pixel boxes at the default pose, roughly A u 123-235 v 171-284,
/// B u 263-357 v 162-237, C u 454-544 v 207-290, D u 407-494 v 155-185, E u 38-106 v 159-211,
/// F u 287-352 v 257-296.
inline std::vector<Rectangle> default_rectangles() {
  return {
      {8.0, 1.5, 3.5, -1.5, 0.5, 0.80, {255, 235, 225}},     // A
      {12.0, -1.0, 1.5, -1.0, 1.0, 0.50, {230, 250, 255}},   // B
      {6.0, -3.0, -1.8, -1.2, -0.1, 0.90, {255, 255, 235}},  // C
      {18.0, -7.0, -3.5, 0.6, 1.8, 0.30, {240, 255, 240}},   // D
      {20.0, 9.5, 12.5, -0.5, 1.8, 0.65, {255, 240, 255}},   // E
      {14.0, -1.0, 1.0, -3.0, -1.8, 0.20, {250, 250, 250}},  // F
  };
}

/// Ground truth of test_dpcm: a small offset and a 0.5 deg rotation after the front-facing
/// rotation (the camera 0.27 m ahead of the LiDAR).
inline Isometry3<double> default_true_pose() {
  Isometry3<double> offset = Isometry3<double>::Identity();
  offset.linear() = Eigen::AngleAxisd(0.5 * EIGEN_PI / 180.0, Eigen::Vector3d(1.0, -2.0, 0.5).normalized()).toRotationMatrix();
  offset.translation() = Eigen::Vector3d(0.06, -0.08, -0.27);
  return offset * front_facing_rotation<double>();
}

/// A scanning LiDAR at the origin: rays at azimuth azimuth_min_deg + a azimuth_step_deg,
/// a = 0..azimuth_steps, and elevation elevation_min_deg + e elevation_step_deg,
/// e = 0..elevation_steps (elevation outer, azimuth inner). The default: azimuth -45..45 deg
/// in 0.08 deg steps, elevation -15..10 deg in 0.1 deg steps (~283k rays).
struct LidarScan {
  double azimuth_min_deg = -45.0;
  double azimuth_step_deg = 0.08;
  int azimuth_steps = 1125;
  double elevation_min_deg = -15.0;
  double elevation_step_deg = 0.1;
  int elevation_steps = 250;
};

struct Hit {
  double s = std::numeric_limits<double>::infinity();  // ray parameter
  double albedo = 0;
  int rectangle = -1;  // -1: background, -2: nothing
};

/// The camera's view of the scene: colour = albedo (mildly tinted) and the camera-frame depth.
struct CameraRender {
  Image<Rgb8> image;
  Image<float> depth;
};

struct SyntheticScene {
  std::vector<Rectangle> rectangles = default_rectangles();
  /// The background plane x = background_x. With the camera ahead of the LiDAR the camera
  /// sees some of it that the LiDAR does not (its shadow beside the near rectangles): the
  /// virtual view has holes there, as real ones do.
  double background_x = 30.0;
  double background_albedo = 0.05;
  LidarScan lidar{};
  PinholeCamerad camera{450.0, 450.0, 319.5, 199.5, 640, 400};
  Isometry3<double> T_camera_lidar = default_true_pose();
  /// Camera rays per pixel and axis. 1: one ray through the pixel centre. n > 1: the colour
  /// is the mean of n x n rays on a regular grid over the pixel (an area-integrating
  /// sensor, so boundaries are anti-aliased); the depth is always the centre ray's.
  int supersample = 1;

  /// Nearest hit of the ray o + s d (LiDAR frame, s > 0) with the rectangles and the background.
  Hit cast(const Eigen::Vector3d& o, const Eigen::Vector3d& d) const {
    Hit hit;
    hit.rectangle = -2;
    if (!(d.x() > 1e-9)) return hit;
    for (std::size_t i = 0; i < rectangles.size(); ++i) {
      const Rectangle& r = rectangles[i];
      if (r.fold == 0) {
        const double s = (r.x - o.x()) / d.x();
        if (!(s > 0) || s >= hit.s) continue;
        const Eigen::Vector3d p = o + s * d;
        if (p.y() < r.y0 || p.y() > r.y1 || p.z() < r.z0 || p.z() > r.z1) continue;
        hit.s = s;
        hit.albedo = r.albedo;
        hit.rectangle = static_cast<int>(i);
        continue;
      }
      // Each half: the plane x + sigma fold (y - y_mid) = r.x, sigma = +1 on the y >= y_mid half.
      const double y_mid = 0.5 * (r.y0 + r.y1);
      for (const double sigma : {1.0, -1.0}) {
        const double denominator = d.x() + sigma * r.fold * d.y();
        if (!(std::abs(denominator) > 1e-12)) continue;
        const double s = (r.x - o.x() - sigma * r.fold * (o.y() - y_mid)) / denominator;
        if (!(s > 0) || s >= hit.s) continue;
        const Eigen::Vector3d p = o + s * d;
        if (sigma * (p.y() - y_mid) < 0 || p.y() < r.y0 || p.y() > r.y1 || p.z() < r.z0 || p.z() > r.z1) continue;
        hit.s = s;
        hit.albedo = r.albedo;
        hit.rectangle = static_cast<int>(i);
      }
    }
    if (hit.rectangle == -2) {
      hit.s = (background_x - o.x()) / d.x();
      hit.albedo = background_albedo;
      hit.rectangle = -1;
    }
    return hit;
  }

  /// The LiDAR scan: nearest hit per ray, intensity = albedo; rays that hit nothing give no point.
  std::vector<PointXYZI> lidar_cloud() const {
    std::vector<PointXYZI> points;
    const double deg = EIGEN_PI / 180.0;
    for (int e = 0; e <= lidar.elevation_steps; ++e) {
      const double elevation = (lidar.elevation_min_deg + lidar.elevation_step_deg * e) * deg;
      for (int a = 0; a <= lidar.azimuth_steps; ++a) {
        const double azimuth = (lidar.azimuth_min_deg + lidar.azimuth_step_deg * a) * deg;
        const Eigen::Vector3d d(std::cos(elevation) * std::cos(azimuth), std::cos(elevation) * std::sin(azimuth), std::sin(elevation));
        const Hit hit = cast(Eigen::Vector3d::Zero(), d);
        if (hit.rectangle == -2) continue;
        const Eigen::Vector3d p = hit.s * d;
        points.push_back({static_cast<float>(p.x()), static_cast<float>(p.y()), static_cast<float>(p.z()), static_cast<float>(hit.albedo)});
      }
    }
    return points;
  }

  /// The camera image and depth at T_camera_lidar (depth 100 m where nothing is hit).
  CameraRender render_camera() const {
    CameraRender out{Image<Rgb8>(camera.width(), camera.height()), Image<float>(camera.width(), camera.height())};
    const Eigen::Matrix3d R_lidar_camera = T_camera_lidar.linear().transpose();
    const Eigen::Vector3d centre = -(R_lidar_camera * T_camera_lidar.translation());
    const int n = std::max(supersample, 1);
    const auto tint_of = [&](const Hit& hit) {
      return hit.rectangle >= 0 ? rectangles[static_cast<std::size_t>(hit.rectangle)].tint : Rgb8{255, 255, 255};
    };
    for (int v = 0; v < camera.height(); ++v) {
      for (int u = 0; u < camera.width(); ++u) {
        const Eigen::Vector3d ray_camera = camera.unproject(Eigen::Vector2d(u, v));  // z = 1
        const Hit hit = cast(centre, R_lidar_camera * ray_camera);
        float depth = 100.0f;  // nothing hit: far
        if (hit.rectangle != -2) depth = static_cast<float>(hit.s * ray_camera.z());
        // Sum of albedo * tint per channel over the rays of the pixel.
        double sum[3] = {0, 0, 0};
        int rays = 0;
        const auto add = [&](const Hit& h) {
          ++rays;
          if (h.rectangle == -2) return;
          const Rgb8 tint = tint_of(h);
          sum[0] += h.albedo * tint.r;
          sum[1] += h.albedo * tint.g;
          sum[2] += h.albedo * tint.b;
        };
        if (n == 1) {
          add(hit);
        } else {
          for (int j = 0; j < n; ++j) {
            for (int i = 0; i < n; ++i) {
              const Eigen::Vector2d uv(u + (i + 0.5) / n - 0.5, v + (j + 0.5) / n - 0.5);
              add(cast(centre, R_lidar_camera * camera.unproject(uv)));
            }
          }
        }
        const auto channel = [&](double value) {
          return static_cast<std::uint8_t>(std::lround(std::clamp(value / rays, 0.0, 255.0)));
        };
        out.image(u, v) = Rgb8{channel(sum[0]), channel(sum[1]), channel(sum[2])};
        out.depth(u, v) = depth;
      }
    }
    return out;
  }
};

}  // namespace lcec::test
