#pragma once
/// \file
/// Procedural street scenes, ray-cast into a spinning or rosette LiDAR and a camera: the
/// synthetic sequences of the calibrator's tests and of `lcec-calibrate` without arguments.
///
/// The world (metres; x along the street, y left, z up, ground z = 0) is made of
/// axis-aligned boxes, vertical cylinders, the ground plane and two sidewalk slabs: asphalt
/// with value-noise texture and lane markings, kerbs, buildings with window grids, poles,
/// parked and driving cars, bins. Object silhouettes are depth discontinuities in the LiDAR
/// and intensity edges in the image; windows and lane markings are texture edges without
/// depth edges. Everything is deterministic from the seeds (integer hashing and
/// lcec::Random only), so scenes are the same bytes on every machine.
///
/// Ray casting walks a uniform 2D grid over x-y (Amanatides-Woo DDA); `cast_ray_brute_force`
/// tests every primitive and gives exactly the same hits (the tests check it).

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "lcec/core/camera.hpp"
#include "lcec/core/fisheye.hpp"
#include "lcec/core/error.hpp"
#include "lcec/core/finite.hpp"
#include "lcec/core/image.hpp"
#include "lcec/core/point_traits.hpp"
#include "lcec/core/random.hpp"
#include "lcec/core/se3.hpp"
#include "lcec/projection/layout.hpp"

namespace lcec::sim {

/// A non-repetitive Risley-prism scan (Livox-like): two prisms turning in opposite senses at
/// f1 and f2 deflect each laser by half_angle * (e^{i 2 pi f1 t} + e^{-i 2 pi f2 t}) / 2 from the
/// sensor's x axis, a rosette whose petals turn at (f1 - f2) / 2, so the pattern never repeats
/// and coverage grows with integration time. Laser j runs the same rosette with the first
/// prism's phase advanced by 2 pi j / lasers. Points are sampled evenly in time.
struct RosettePattern {
  double fov_deg = 70.4;              ///< full cone angle of the field of view, in (0, 180)
  int lasers = 6;                     ///< >= 1
  double points_per_second = 240000;  ///< all lasers together, > 0
  double integration_s = 0.1;         ///< one sweep's duration, > 0
  double prism1_hz = 125.3;
  double prism2_hz = 78.9;  ///< both > 0, f1 != f2
};

/// A LiDAR: a spinning multi-beam one (one ray per beam elevation and azimuth step over a full
/// turn), or, when `rosette` is set, a non-repetitive one (elevations and azimuth steps unused).
struct LidarModel {
  std::vector<double> elevations_deg;
  int azimuth_steps = 0;
  std::optional<RosettePattern> rosette;
  double min_range_m = 0.0;
  double max_range_m = 0.0;
  double range_noise_m = 0.0;    // standard deviation of the range noise
  double intensity_noise = 0.0;  // standard deviation of the intensity noise (intensity in [0, 1])

  /// HDL-64E-like: an upper block of 32 beams over -8.33..+2 deg and a lower block of 32
  /// over -24.8..-8.87 deg, 0.1728 deg azimuth steps, 120 m range.
  static LidarModel hdl64() {
    LidarModel model;
    for (int i = 0; i < 32; ++i) model.elevations_deg.push_back(-24.8 + (24.8 - 8.87) * i / 31.0);
    for (int i = 0; i < 32; ++i) model.elevations_deg.push_back(-8.33 + (8.33 + 2.0) * i / 31.0);
    model.azimuth_steps = 2083;
    model.min_range_m = 0.9;
    model.max_range_m = 120.0;
    model.range_noise_m = 0.02;
    model.intensity_noise = 0.02;
    return model;
  }

  /// HDL-32E-like: 32 beams -30.67..+10.67 deg in 1.333 deg steps, 0.16 deg azimuth steps.
  static LidarModel hdl32() {
    LidarModel model;
    for (int i = 0; i < 32; ++i) model.elevations_deg.push_back(-30.67 + (30.67 + 10.67) * i / 31.0);
    model.azimuth_steps = 2250;
    model.min_range_m = 1.0;
    model.max_range_m = 100.0;
    model.range_noise_m = 0.02;
    model.intensity_noise = 0.02;
    return model;
  }

  /// VLP-16-like: 16 beams -15..+15 deg in 2 deg steps, 0.2 deg azimuth steps.
  static LidarModel vlp16() {
    LidarModel model;
    for (int i = 0; i < 16; ++i) model.elevations_deg.push_back(-15.0 + 2.0 * i);
    model.azimuth_steps = 1800;
    model.min_range_m = 0.9;
    model.max_range_m = 100.0;
    model.range_noise_m = 0.03;
    model.intensity_noise = 0.02;
    return model;
  }

  /// OS1-128-like: 128 beams -22.5..+22.5 deg evenly (0.354 deg apart), 2048 azimuth steps
  /// (0.176 deg), 0.3-120 m.
  static LidarModel os128() {
    LidarModel model;
    for (int i = 0; i < 128; ++i) model.elevations_deg.push_back(-22.5 + 45.0 * i / 127.0);
    model.azimuth_steps = 2048;
    model.min_range_m = 0.3;
    model.max_range_m = 120.0;
    model.range_noise_m = 0.02;
    model.intensity_noise = 0.02;
    return model;
  }

  /// Livox-Avia-like: six lasers on a rosette over a 70.4 deg cone, 240k points/s, 0.1 s a
  /// sweep (24k points), 1-190 m.
  static LidarModel livox_rosette() {
    LidarModel model;
    model.rosette = RosettePattern{};
    model.min_range_m = 1.0;
    model.max_range_m = 190.0;
    model.range_noise_m = 0.02;
    model.intensity_noise = 0.02;
    return model;
  }

  /// Rays of one sweep in the LiDAR frame, in firing order: a spinning model's beam by beam
  /// (azimuth k * 360 / steps deg), a rosette's laser by laser from time start_s on. ring[k] is
  /// the beam or laser of ray k.
  void rays(double start_s, std::vector<Eigen::Vector3d>& directions, std::vector<std::uint16_t>& ring) const {
    directions.clear();
    ring.clear();
    const double pi = double(EIGEN_PI), deg = pi / 180.0;
    if (rosette) {
      const RosettePattern& r = *rosette;
      const long per_laser = std::lround(r.points_per_second * r.integration_s / r.lasers);
      const double dt = r.integration_s / static_cast<double>(per_laser), half = 0.5 * r.fov_deg * deg;
      for (int laser = 0; laser < r.lasers; ++laser) {
        const double phase = 2.0 * pi * laser / r.lasers;
        for (long k = 0; k < per_laser; ++k) {
          const double t = start_s + static_cast<double>(k) * dt;
          const double a1 = 2.0 * pi * r.prism1_hz * t + phase, a2 = -2.0 * pi * r.prism2_hz * t;
          const double u = 0.5 * half * (std::cos(a1) + std::cos(a2)), v = 0.5 * half * (std::sin(a1) + std::sin(a2));
          const double angle = std::hypot(u, v), azimuth = std::atan2(v, u);
          directions.emplace_back(std::cos(angle), std::sin(angle) * std::cos(azimuth), std::sin(angle) * std::sin(azimuth));
          ring.push_back(static_cast<std::uint16_t>(laser));
        }
      }
      return;
    }
    for (std::size_t beam = 0; beam < elevations_deg.size(); ++beam) {
      const double el = elevations_deg[beam] * deg, ce = std::cos(el), se = std::sin(el);
      for (int k = 0; k < azimuth_steps; ++k) {
        const double az = 2.0 * pi * k / azimuth_steps;
        directions.emplace_back(ce * std::cos(az), ce * std::sin(az), se);
        ring.push_back(static_cast<std::uint16_t>(beam));
      }
    }
  }

  /// os128(), hdl64(), hdl32() or vlp16() for 128, 64, 32 or 16 beams.
  static LidarModel with_beams(int beams) {
    if (beams == 128) return os128();
    if (beams == 64) return hdl64();
    if (beams == 32) return hdl32();
    if (beams == 16) return vlp16();
    throw InvalidArgument("LidarModel::with_beams: beams must be 16, 32, 64 or 128, got " + std::to_string(beams));
  }

  /// Throws InvalidArgument naming the bad field.
  void validate() const {
    if (rosette) {
      const RosettePattern& r = *rosette;
      if (!std::isfinite(r.fov_deg) || !(r.fov_deg > 0 && r.fov_deg < 180)) throw InvalidArgument("LidarModel::rosette.fov_deg must be in (0, 180)");
      if (r.lasers < 1 || r.lasers > 64) throw InvalidArgument("LidarModel::rosette.lasers must be in [1, 64], got " + std::to_string(r.lasers));
      if (!std::isfinite(r.points_per_second) || !std::isfinite(r.integration_s) || !(r.integration_s > 0) ||
          !(r.points_per_second * r.integration_s >= r.lasers && r.points_per_second * r.integration_s <= 1e7)) {
        throw InvalidArgument("LidarModel::rosette: points_per_second * integration_s must give 1..1e7 points a sweep and at least one a laser");
      }
      if (!std::isfinite(r.prism1_hz) || !std::isfinite(r.prism2_hz) || !(r.prism1_hz > 0) || !(r.prism2_hz > 0) || r.prism1_hz == r.prism2_hz) {
        throw InvalidArgument("LidarModel::rosette: prism1_hz and prism2_hz must be finite, > 0 and different");
      }
    } else {
      if (elevations_deg.empty()) throw InvalidArgument("LidarModel::elevations_deg must not be empty");
      for (const double e : elevations_deg) {
        if (!std::isfinite(e) || !(e > -90.0 && e < 90.0)) {
          throw InvalidArgument("LidarModel::elevations_deg: every angle must be finite and in (-90, 90), got " + std::to_string(e));
        }
      }
      if (azimuth_steps < 1) throw InvalidArgument("LidarModel::azimuth_steps must be >= 1, got " + std::to_string(azimuth_steps));
    }
    if (!std::isfinite(min_range_m) || !(min_range_m >= 0)) throw InvalidArgument("LidarModel::min_range_m must be finite and >= 0");
    if (!std::isfinite(max_range_m) || !(max_range_m > min_range_m)) {
      throw InvalidArgument("LidarModel::max_range_m must be finite and > min_range_m");
    }
    if (!std::isfinite(range_noise_m) || !(range_noise_m >= 0)) throw InvalidArgument("LidarModel::range_noise_m must be finite and >= 0");
    if (!std::isfinite(intensity_noise) || !(intensity_noise >= 0)) {
      throw InvalidArgument("LidarModel::intensity_noise must be finite and >= 0");
    }
  }
};

/// KITTI-like camera: 1242x375, fx = fy = 721.5377, cx = 609.5593, cy = 172.854, no distortion.
inline PinholeCamerad kitti_like_camera() { return PinholeCamerad(721.5377, 721.5377, 609.5593, 172.854, 1242, 375); }

/// KITTI-like ground truth: a 0.8 deg rotation about a fixed generic axis and the camera
/// 0.27 m ahead of the LiDAR, after the front-facing rotation.
inline Isometry3d default_T_camera_lidar() {
  Isometry3d offset = Isometry3d::Identity();
  offset.linear() = Eigen::AngleAxisd(0.8 * double(EIGEN_PI) / 180.0, Eigen::Vector3d(0.7, 1.0, -0.6).normalized()).toRotationMatrix();
  offset.translation() = Eigen::Vector3d(0.06, -0.08, -0.27);
  return offset * front_facing_rotation<double>();
}

/// What a surface is; per LiDAR point in SimScene::labels.
enum class SurfaceKind : std::uint8_t { ground = 0, sidewalk = 1, building = 2, pole = 3, car = 4, object = 5 };

/// How a surface's albedo varies over it.
enum class Texture : std::uint8_t { plain, paving, windows };

/// One primitive: an axis-aligned box [lo, hi], or a vertical cylinder (centre lo.xy, radius
/// `radius`, z in [lo.z, hi.z]; hi.xy = centre too).
struct Primitive {
  enum class Shape : std::uint8_t { box, cylinder };
  Shape shape = Shape::box;
  Eigen::Vector3d lo = Eigen::Vector3d::Zero();
  Eigen::Vector3d hi = Eigen::Vector3d::Zero();
  double radius = 0.0;
  double albedo = 0.5;
  Eigen::Vector3d tint = Eigen::Vector3d::Ones();  // per channel, in (0, 1]
  Texture texture = Texture::plain;
  SurfaceKind kind = SurfaceKind::object;
  std::uint32_t texture_seed = 0;
  double floor_height = 3.0;    // windows: storey height
  double window_spacing = 2.5;  // windows: horizontal period
};

/// The nearest hit of a ray o + t d (t > 0). primitive = -1: the ground plane; -2: nothing.
struct Hit {
  double t = std::numeric_limits<double>::infinity();
  int primitive = -2;
  int face = 0;  // box and ground: 2 axis + (1 when the normal is +axis); cylinder: 0 side, 1 top cap
  bool found() const noexcept { return primitive != -2; }
};

/// The static geometry of a street: primitives and the x-y grid that accelerates ray casts.
struct StreetWorld {
  std::vector<Primitive> primitives;
  std::uint64_t seed = 0;
  double x_min = 0, x_max = 0;   // extent of the street along x
  double y_half = 40.0;          // ground and sidewalks cover |y| <= y_half
  double road_half_width = 6.5;  // the kerb is at |y| = road_half_width
  double z_max = 0;              // highest point of any primitive
  // Grid: nx x ny cells of `cell` metres from (grid_x0, grid_y0), covering every primitive
  // and the ground; cell c holds cell_items[cell_start[c] .. cell_start[c + 1]).
  // Primitives [0, global_count) (the sidewalk slabs) are tested on every ray instead.
  double cell = 2.0;
  double grid_x0 = 0, grid_y0 = 0;
  int nx = 0, ny = 0;
  std::size_t global_count = 0;
  std::vector<std::uint32_t> cell_start;
  std::vector<std::uint32_t> cell_items;
};

namespace detail {

inline std::uint32_t hash32(std::uint32_t x) noexcept {
  x ^= x >> 16;
  x *= 0x7feb352dU;
  x ^= x >> 15;
  x *= 0x846ca68bU;
  x ^= x >> 16;
  return x;
}

inline std::uint32_t hash_cell(std::int64_t i, std::int64_t j, std::uint32_t seed) noexcept {
  return hash32(static_cast<std::uint32_t>(i) * 0x9E3779B1U ^ hash32(static_cast<std::uint32_t>(j) * 0x85EBCA77U ^ seed));
}

/// Hash to [0, 1).
inline double unit(std::uint32_t h) noexcept { return static_cast<double>(h >> 8) * (1.0 / 16777216.0); }

/// Smooth value noise in [0, 1): bilinear with smoothstep over hashed lattice values, cell 1.
inline double value_noise(double x, double y, std::uint32_t seed) noexcept {
  const double fx = std::floor(x), fy = std::floor(y);
  const auto i = static_cast<std::int64_t>(fx), j = static_cast<std::int64_t>(fy);
  const double u = x - fx, v = y - fy;
  const double su = u * u * (3 - 2 * u), sv = v * v * (3 - 2 * v);
  const double a = unit(hash_cell(i, j, seed)), b = unit(hash_cell(i + 1, j, seed));
  const double c = unit(hash_cell(i, j + 1, seed)), d = unit(hash_cell(i + 1, j + 1, seed));
  return (a + (b - a) * su) + ((c + (d - c) * su) - (a + (b - a) * su)) * sv;
}

inline std::uint64_t mix_seed(std::uint64_t seed, std::uint64_t salt) noexcept {
  std::uint64_t z = seed + 0x9e3779b97f4a7c15ULL * (salt + 1);
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

/// Slab test; entry t > 0 only (rays starting inside a box do not hit it).
inline bool intersect_box(const Primitive& p, const Eigen::Vector3d& o, const Eigen::Vector3d& inv_d, double& t, int& face) noexcept {
  double t_near = -std::numeric_limits<double>::infinity(), t_far = std::numeric_limits<double>::infinity();
  int axis_near = 0;
  for (int a = 0; a < 3; ++a) {
    double t0 = (p.lo[a] - o[a]) * inv_d[a], t1 = (p.hi[a] - o[a]) * inv_d[a];
    if (std::isnan(t0) || std::isnan(t1)) {
      // d[a] == 0 with the origin on a slab plane: treat the ray as inside the slab.
      if (o[a] < p.lo[a] || o[a] > p.hi[a]) return false;
      continue;
    }
    if (t0 > t1) std::swap(t0, t1);
    if (t0 > t_near) {
      t_near = t0;
      axis_near = a;
    }
    t_far = std::min(t_far, t1);
  }
  if (!(t_near <= t_far) || !(t_near > 0)) return false;
  t = t_near;
  face = 2 * axis_near + (inv_d[axis_near] < 0 ? 1 : 0);  // entering against d: normal = -sign(d)
  return true;
}

inline bool intersect_cylinder(const Primitive& p, const Eigen::Vector3d& o, const Eigen::Vector3d& d, double& t, int& face) noexcept {
  bool hit = false;
  const double ox = o.x() - p.lo.x(), oy = o.y() - p.lo.y();
  const double a = d.x() * d.x() + d.y() * d.y();
  const double b = ox * d.x() + oy * d.y();
  const double c = ox * ox + oy * oy - p.radius * p.radius;
  if (a > 0 && c > 0) {  // origin outside the infinite cylinder
    const double disc = b * b - a * c;
    if (disc >= 0) {
      const double s = (-b - std::sqrt(disc)) / a;
      const double z = o.z() + s * d.z();
      if (s > 0 && z >= p.lo.z() && z <= p.hi.z()) {
        t = s;
        face = 0;
        hit = true;
      }
    }
  }
  if (d.z() < 0 && o.z() > p.hi.z()) {
    const double s = (p.hi.z() - o.z()) / d.z();
    const double x = ox + s * d.x(), y = oy + s * d.y();
    if (x * x + y * y <= p.radius * p.radius && (!hit || s < t)) {
      t = s;
      face = 1;
      hit = true;
    }
  }
  return hit;
}

inline bool intersect(const Primitive& p, const Eigen::Vector3d& o, const Eigen::Vector3d& d, const Eigen::Vector3d& inv_d, double& t,
                      int& face) noexcept {
  return p.shape == Primitive::Shape::box ? intersect_box(p, o, inv_d, t, face) : intersect_cylinder(p, o, d, t, face);
}

/// Nearer of two hits; ties go to the lower primitive index so every traversal order agrees.
inline void keep_nearer(Hit& best, double t, int primitive, int face) noexcept {
  if (t < best.t || (t == best.t && primitive < best.primitive)) {
    best.t = t;
    best.primitive = primitive;
    best.face = face;
  }
}

inline void cast_ground(const StreetWorld& world, const Eigen::Vector3d& o, const Eigen::Vector3d& d, Hit& best) noexcept {
  if (!(d.z() < 0) || !(o.z() > 0)) return;
  const double t = -o.z() / d.z();
  const double x = o.x() + t * d.x(), y = o.y() + t * d.y();
  if (x >= world.x_min && x <= world.x_max && std::abs(y) <= world.y_half) keep_nearer(best, t, -1, 5);
}

inline Eigen::Vector3d reciprocal(const Eigen::Vector3d& d) noexcept { return Eigen::Vector3d(1.0 / d.x(), 1.0 / d.y(), 1.0 / d.z()); }

}  // namespace detail

/// Nearest hit of o + t d, 0 < t <= t_max, testing every primitive: the reference for cast_ray.
inline Hit cast_ray_brute_force(const StreetWorld& world, const Eigen::Vector3d& o, const Eigen::Vector3d& d,
                                double t_max = std::numeric_limits<double>::infinity()) {
  Hit best;
  const Eigen::Vector3d inv_d = detail::reciprocal(d);
  detail::cast_ground(world, o, d, best);
  for (std::size_t i = 0; i < world.primitives.size(); ++i) {
    double t = 0;
    int face = 0;
    if (detail::intersect(world.primitives[i], o, d, inv_d, t, face)) detail::keep_nearer(best, t, static_cast<int>(i), face);
  }
  if (best.t > t_max) best = Hit{};
  return best;
}

/// Nearest hit of o + t d, 0 < t <= t_max (d need not be unit: t is the ray parameter).
/// Walks the x-y grid cells the ray crosses until the next cell starts beyond the best hit.
inline Hit cast_ray(const StreetWorld& world, const Eigen::Vector3d& o, const Eigen::Vector3d& d,
                    double t_max = std::numeric_limits<double>::infinity()) {
  Hit best;
  if (!all_finite(o) || !all_finite(d)) return best;
  const Eigen::Vector3d inv_d = detail::reciprocal(d);
  detail::cast_ground(world, o, d, best);
  for (std::size_t i = 0; i < world.global_count; ++i) {
    double t = 0;
    int face = 0;
    if (detail::intersect(world.primitives[i], o, d, inv_d, t, face)) detail::keep_nearer(best, t, static_cast<int>(i), face);
  }
  // Walk only where the ray is inside the grid, below the highest primitive and before t_max.
  const double gx0 = world.grid_x0, gy0 = world.grid_y0;
  const double gx1 = gx0 + world.nx * world.cell, gy1 = gy0 + world.ny * world.cell;
  double t_enter = 0, t_exit = t_max;
  const double los[2] = {gx0, gy0}, his[2] = {gx1, gy1};
  for (int a = 0; a < 2; ++a) {
    if (d[a] == 0) {
      if (o[a] < los[a] || o[a] >= his[a]) t_exit = -1;
      continue;
    }
    double t0 = (los[a] - o[a]) * inv_d[a], t1 = (his[a] - o[a]) * inv_d[a];
    if (t0 > t1) std::swap(t0, t1);
    t_enter = std::max(t_enter, t0);
    t_exit = std::min(t_exit, t1);
  }
  if (d.z() > 0) t_exit = std::min(t_exit, (world.z_max - o.z()) * inv_d.z());
  if (d.z() < 0) t_exit = std::min(t_exit, -o.z() * inv_d.z());  // nothing is below the ground
  if (t_enter < t_exit) {
    const double px = o.x() + t_enter * d.x() - gx0, py = o.y() + t_enter * d.y() - gy0;
    int ix = std::clamp(static_cast<int>(std::floor(px / world.cell)), 0, world.nx - 1);
    int iy = std::clamp(static_cast<int>(std::floor(py / world.cell)), 0, world.ny - 1);
    const int step_x = d.x() > 0 ? 1 : -1, step_y = d.y() > 0 ? 1 : -1;
    const double inf = std::numeric_limits<double>::infinity();
    const double delta_x = d.x() != 0 ? world.cell * std::abs(inv_d.x()) : inf;
    const double delta_y = d.y() != 0 ? world.cell * std::abs(inv_d.y()) : inf;
    double next_x = d.x() != 0 ? (gx0 + (ix + (step_x > 0 ? 1 : 0)) * world.cell - o.x()) * inv_d.x() : inf;
    double next_y = d.y() != 0 ? (gy0 + (iy + (step_y > 0 ? 1 : 0)) * world.cell - o.y()) * inv_d.y() : inf;
    double t_cell = t_enter;
    while (t_cell <= best.t && t_cell <= t_exit) {
      const std::size_t c = static_cast<std::size_t>(iy) * static_cast<std::size_t>(world.nx) + static_cast<std::size_t>(ix);
      for (std::uint32_t k = world.cell_start[c]; k < world.cell_start[c + 1]; ++k) {
        const std::uint32_t i = world.cell_items[k];
        double t = 0;
        int face = 0;
        if (detail::intersect(world.primitives[i], o, d, inv_d, t, face)) detail::keep_nearer(best, t, static_cast<int>(i), face);
      }
      if (next_x < next_y) {
        t_cell = next_x;
        next_x += delta_x;
        ix += step_x;
        if (ix < 0 || ix >= world.nx) break;
      } else {
        t_cell = next_y;
        next_y += delta_y;
        iy += step_y;
        if (iy < 0 || iy >= world.ny) break;
      }
    }
  }
  if (best.t > t_max) best = Hit{};
  return best;
}

/// Outward unit normal at a hit.
inline Eigen::Vector3d hit_normal(const StreetWorld& world, const Hit& hit, const Eigen::Vector3d& point) {
  if (hit.primitive == -1) return Eigen::Vector3d::UnitZ();
  const Primitive& p = world.primitives[static_cast<std::size_t>(hit.primitive)];
  if (p.shape == Primitive::Shape::cylinder) {
    if (hit.face == 1) return Eigen::Vector3d::UnitZ();
    return Eigen::Vector3d(point.x() - p.lo.x(), point.y() - p.lo.y(), 0.0).normalized();
  }
  Eigen::Vector3d n = Eigen::Vector3d::Zero();
  n[hit.face / 2] = (hit.face % 2 == 1) ? 1.0 : -1.0;
  return n;
}

/// Albedo (in [0, 1]) at a hit point: the primitive's albedo times its texture.
inline double surface_albedo(const StreetWorld& world, const Hit& hit, const Eigen::Vector3d& point) {
  const auto seed = static_cast<std::uint32_t>(world.seed);
  if (hit.primitive == -1) {
    // Asphalt: two octaves of value noise, then white lane markings.
    const double noise = 0.65 * detail::value_noise(point.x() * 0.7, point.y() * 0.7, seed ^ 0x1234U) +
                         0.35 * detail::value_noise(point.x() * 3.1, point.y() * 3.1, seed ^ 0x5678U);
    double albedo = 0.15 + 0.1 * noise;
    const double ay = std::abs(point.y());
    const double lane_edge = 3.5;  // solid lines at the outer edges of the two driving lanes
    const bool edge_line = std::abs(ay - lane_edge) < 0.075;
    const double dash = point.x() - 6.0 * std::floor(point.x() / 6.0);  // 3 m dash, 3 m gap
    const bool centre_dash = ay < 0.075 && dash < 3.0;
    if (edge_line || centre_dash) albedo = 0.8 + 0.05 * noise;
    return albedo;
  }
  const Primitive& p = world.primitives[static_cast<std::size_t>(hit.primitive)];
  switch (p.texture) {
    case Texture::plain:
      return p.albedo;
    case Texture::paving: {
      // Concrete slabs 1.5 m square with thin darker joints; the kerb face is plain concrete.
      if (hit.face / 2 != 2) return p.albedo * 0.9;
      const double sx = point.x() / 1.5 - std::floor(point.x() / 1.5), sy = point.y() / 1.5 - std::floor(point.y() / 1.5);
      const double joint = (sx < 0.03 || sy < 0.03) ? 0.7 : 1.0;
      return p.albedo * joint * (0.9 + 0.2 * detail::value_noise(point.x() * 1.3, point.y() * 1.3, p.texture_seed));
    }
    case Texture::windows: {
      const int axis = hit.face / 2;
      if (axis == 2) return p.albedo * 0.8;  // roof
      // Face coordinate: along x on the facades (normal +-y), along y on the side walls.
      const double u = axis == 1 ? point.x() - p.lo.x() : point.y() - p.lo.y();
      const double length = axis == 1 ? p.hi.x() - p.lo.x() : p.hi.y() - p.lo.y();
      const double z = point.z();
      const double in_floor = z - p.floor_height * std::floor(z / p.floor_height);
      const double in_bay = u - p.window_spacing * std::floor(u / p.window_spacing);
      const bool window = u > 0.6 && u < length - 0.6 && z > 0.8 && z < p.hi.z() - 0.8 && in_floor > 0.9 && in_floor < 2.3 &&
                          in_bay > 0.25 * p.window_spacing && in_bay < 0.75 * p.window_spacing;
      if (!window) return p.albedo;
      // Dark glass, a few windows lit.
      const auto bay = static_cast<std::int64_t>(std::floor(u / p.window_spacing));
      const auto storey = static_cast<std::int64_t>(std::floor(z / p.floor_height));
      const double pick = detail::unit(detail::hash_cell(bay + 1000 * axis, storey, p.texture_seed));
      return pick < 0.1 ? std::min(1.0, p.albedo * 1.4) : p.albedo * 0.3;
    }
  }
  return p.albedo;
}

/// Colour tint of a hit (per channel, in (0, 1]).
inline Eigen::Vector3d surface_tint(const StreetWorld& world, const Hit& hit) {
  if (hit.primitive == -1) return Eigen::Vector3d(0.97, 0.97, 1.0);
  return world.primitives[static_cast<std::size_t>(hit.primitive)].tint;
}

/// What the hit surface is.
inline SurfaceKind surface_kind(const StreetWorld& world, const Hit& hit) {
  if (hit.primitive == -1) return SurfaceKind::ground;
  return world.primitives[static_cast<std::size_t>(hit.primitive)].kind;
}

namespace detail {

inline Primitive make_box(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi, double albedo, const Eigen::Vector3d& tint, SurfaceKind kind,
                          Texture texture = Texture::plain) {
  Primitive p;
  p.shape = Primitive::Shape::box;
  p.lo = lo;
  p.hi = hi;
  p.albedo = albedo;
  p.tint = tint;
  p.kind = kind;
  p.texture = texture;
  return p;
}

/// A saturated-or-grey car colour.
inline Eigen::Vector3d car_tint(Random& rng) {
  const Eigen::Vector3d palette[] = {{1.0, 1.0, 1.0},  {1.0, 0.25, 0.2}, {0.25, 0.35, 1.0}, {0.9, 0.9, 0.85},
                                     {0.3, 0.8, 0.35}, {1.0, 0.85, 0.3}, {0.6, 0.6, 0.65}};
  return palette[rng.below(7)];
}

/// A car: body and glass cabin, centred at (x, y), length along x.
inline void add_car(std::vector<Primitive>& out, Random& rng, double x, double y, double length) {
  const double width = rng.uniform(1.7, 1.9), clearance = 0.25, body_top = rng.uniform(0.95, 1.1);
  const double cabin_top = body_top + rng.uniform(0.4, 0.55);
  const double albedo = rng.uniform(0.15, 0.8);
  const Eigen::Vector3d tint = car_tint(rng);
  out.push_back(
      make_box({x - 0.5 * length, y - 0.5 * width, clearance}, {x + 0.5 * length, y + 0.5 * width, body_top}, albedo, tint, SurfaceKind::car));
  const double cabin_length = 0.5 * length, cabin_shift = -0.05 * length;
  out.push_back(make_box({x + cabin_shift - 0.5 * cabin_length, y - 0.45 * width, body_top},
                         {x + cabin_shift + 0.5 * cabin_length, y + 0.45 * width, cabin_top}, 0.1, Eigen::Vector3d(0.9, 0.95, 1.0),
                         SurfaceKind::car));
}

/// Registers primitives [global_count, size) in the grid cells their x-y bounds overlap
/// (grown by 1 cm so that rounding in the walk never misses one).
inline void build_grid(StreetWorld& world) {
  const double margin = 0.01;
  const auto radius = [](const Primitive& p) { return p.shape == Primitive::Shape::cylinder ? p.radius : 0.0; };
  double x0 = world.x_min, x1 = world.x_max, y0 = -world.y_half, y1 = world.y_half;
  for (const Primitive& p : world.primitives) {
    x0 = std::min(x0, p.lo.x() - radius(p));
    x1 = std::max(x1, p.hi.x() + radius(p));
    y0 = std::min(y0, p.lo.y() - radius(p));
    y1 = std::max(y1, p.hi.y() + radius(p));
  }
  world.grid_x0 = x0 - margin;
  world.grid_y0 = y0 - margin;
  world.nx = static_cast<int>(std::ceil((x1 + margin - world.grid_x0) / world.cell));
  world.ny = static_cast<int>(std::ceil((y1 + margin - world.grid_y0) / world.cell));
  const std::size_t cells = static_cast<std::size_t>(world.nx) * static_cast<std::size_t>(world.ny);
  std::vector<std::vector<std::uint32_t>> lists(cells);
  const auto cell_of = [&](double value, double origin, int count) {
    return std::clamp(static_cast<int>(std::floor((value - origin) / world.cell)), 0, count - 1);
  };
  for (std::size_t i = world.global_count; i < world.primitives.size(); ++i) {
    const Primitive& p = world.primitives[i];
    const int ix0 = cell_of(p.lo.x() - radius(p) - margin, world.grid_x0, world.nx);
    const int ix1 = cell_of(p.hi.x() + radius(p) + margin, world.grid_x0, world.nx);
    const int iy0 = cell_of(p.lo.y() - radius(p) - margin, world.grid_y0, world.ny);
    const int iy1 = cell_of(p.hi.y() + radius(p) + margin, world.grid_y0, world.ny);
    for (int iy = iy0; iy <= iy1; ++iy)
      for (int ix = ix0; ix <= ix1; ++ix)
        lists[static_cast<std::size_t>(iy) * static_cast<std::size_t>(world.nx) + static_cast<std::size_t>(ix)].push_back(
            static_cast<std::uint32_t>(i));
  }
  world.cell_start.assign(cells + 1, 0);
  world.cell_items.clear();
  for (std::size_t c = 0; c < cells; ++c) {
    world.cell_items.insert(world.cell_items.end(), lists[c].begin(), lists[c].end());
    world.cell_start[c + 1] = static_cast<std::uint32_t>(world.cell_items.size());
  }
}

}  // namespace detail

/// Extent behind x = 0 that every street has: the first scene (x = 0) sees as far back as forward.
inline constexpr double kStreetMarginM = 80.0;

/// A street over x in [-kStreetMarginM, length_m] from a seed. The driving lane of the
/// trajectory, y in [-3.5, 0], is kept free; cars drive only in the other lane.
inline StreetWorld make_street_world(double length_m, std::uint64_t seed) {
  if (!std::isfinite(length_m) || !(length_m > 0)) throw InvalidArgument("make_street_world: length_m must be finite and > 0");
  StreetWorld world;
  world.seed = seed;
  world.x_min = -kStreetMarginM;
  world.x_max = length_m;
  Random rng(detail::mix_seed(seed, 1));
  auto& prims = world.primitives;
  const double kerb_height = 0.15, road = world.road_half_width;

  // Sidewalks: slabs raised by the kerb, from the kerb to the back of the street.
  for (const double side : {1.0, -1.0}) {
    const double y0 = side > 0 ? road : -world.y_half, y1 = side > 0 ? world.y_half : -road;
    Primitive slab = detail::make_box({world.x_min, y0, 0.0}, {world.x_max, y1, kerb_height}, 0.38, Eigen::Vector3d(1.0, 0.97, 0.92),
                                      SurfaceKind::sidewalk, Texture::paving);
    slab.texture_seed = detail::hash32(static_cast<std::uint32_t>(seed) ^ (side > 0 ? 0xA1U : 0xB2U));
    prims.push_back(slab);
  }
  world.global_count = prims.size();

  for (const double side : {1.0, -1.0}) {
    // Buildings: facades at |y| in [9, 14], 6-25 m wide, 5-20 m high, some gaps (cross streets, yards).
    for (double x = world.x_min + rng.uniform(0.0, 5.0); x < world.x_max;) {
      const double width = rng.uniform(6.0, 25.0);
      if (rng.uniform() < 0.15) {
        x += rng.uniform(8.0, 16.0);
        continue;
      }
      const double facade = rng.uniform(9.0, 14.0), depth = rng.uniform(8.0, 15.0), height = rng.uniform(5.0, 20.0);
      const double y_near = side * facade, y_far = side * std::min(facade + depth, world.y_half);
      Primitive b = detail::make_box({x, std::min(y_near, y_far), 0.0}, {std::min(x + width, world.x_max), std::max(y_near, y_far), height},
                                     rng.uniform(0.3, 0.75), Eigen::Vector3d(rng.uniform(0.8, 1.0), rng.uniform(0.75, 1.0), rng.uniform(0.7, 1.0)),
                                     SurfaceKind::building, Texture::windows);
      b.texture_seed = static_cast<std::uint32_t>(rng.next());
      b.floor_height = rng.uniform(2.8, 3.6);
      b.window_spacing = rng.uniform(2.0, 3.2);
      prims.push_back(b);
      x += width + (rng.uniform() < 0.3 ? rng.uniform(0.5, 4.0) : 0.0);
    }
    // Poles along the kerb every 12-25 m.
    for (double x = world.x_min + rng.uniform(0.0, 12.0); x < world.x_max; x += rng.uniform(12.0, 25.0)) {
      Primitive pole;
      pole.shape = Primitive::Shape::cylinder;
      pole.radius = rng.uniform(0.08, 0.2);
      pole.lo = Eigen::Vector3d(x, side * (road + 0.5), kerb_height);
      pole.hi = Eigen::Vector3d(x, side * (road + 0.5), kerb_height + rng.uniform(3.0, 8.0));
      pole.albedo = rng.uniform(0.3, 0.6);
      pole.tint = Eigen::Vector3d(0.95, 0.97, 1.0);
      pole.kind = SurfaceKind::pole;
      prims.push_back(pole);
    }
    // Parked cars along the kerb with random gaps.
    for (double x = world.x_min + rng.uniform(0.0, 6.0); x < world.x_max - 5.0;) {
      const double length = rng.uniform(3.8, 4.8);
      if (rng.uniform() < 0.75) detail::add_car(prims, rng, x + 0.5 * length, side * (road - 1.15), length);
      x += length + rng.uniform(0.8, 6.0);
    }
    // Bins on the sidewalk.
    for (double x = world.x_min + rng.uniform(0.0, 20.0); x < world.x_max; x += rng.uniform(15.0, 40.0)) {
      const double y = side * (road + rng.uniform(1.0, 2.0));
      prims.push_back(detail::make_box({x, y - 0.3, kerb_height}, {x + 0.6, y + 0.3, kerb_height + rng.uniform(0.9, 1.2)}, rng.uniform(0.1, 0.5),
                                       Eigen::Vector3d(0.4, 0.7, 0.45), SurfaceKind::object));
    }
  }
  // A few cars in the oncoming lane (y in [0, 3.5]).
  for (double x = world.x_min + rng.uniform(10.0, 40.0); x < world.x_max - 5.0; x += rng.uniform(25.0, 60.0)) {
    detail::add_car(prims, rng, x, 1.75 + rng.uniform(-0.3, 0.3), rng.uniform(3.9, 4.8));
  }
  for (const Primitive& p : prims) world.z_max = std::max(world.z_max, p.hi.z());
  detail::build_grid(world);
  return world;
}

/// Options of make_street_sequence (and of render_scene: lidar, camera, T_camera_lidar,
/// image_noise, supersample).
struct StreetOptions {
  int scenes = 10;
  std::uint64_t seed = 0;
  LidarModel lidar = LidarModel::hdl64();
  PinholeCamerad camera = kitti_like_camera();
  /// When set, the images are rendered through this fisheye instead of `camera`.
  std::optional<KannalaBrandtCamerad> fisheye;
  Isometry3d T_camera_lidar = default_T_camera_lidar();
  /// The frame the clouds are given in: points are written as T_cloud_lidar * p_lidar, and the
  /// sequence's truth is then T_camera_lidar * T_cloud_lidar^-1 (identity: the LiDAR's own
  /// frame; a vehicle frame puts the sensor metres from the cloud's origin).
  Isometry3d T_cloud_lidar = Isometry3d::Identity();
  double scene_spacing_m = 7.0;
  /// LiDAR sweeps per scene (sweep accumulation): sweep k > 0 is taken k * sweep_spacing_m
  /// behind the scene's pose along its heading (earlier on the drive: 1 m is 10 Hz at
  /// 36 km/h; 0 m: a static rig) and, for a rosette, k sweep durations earlier, so its
  /// pattern goes on; SimScene::extra_sweeps holds them with their poses.
  int sweeps = 1;
  double sweep_spacing_m = 1.0;
  /// Odometry noise on the sweeps' poses: a rotation of this many degrees about a random axis
  /// and a shift of this many metres in a random direction, per sweep k > 0.
  double sweep_pose_noise_deg = 0.0;
  double sweep_pose_noise_m = 0.0;
  double lidar_height_m = 1.73;
  double image_noise = 2.0;  // standard deviation of the pixel noise, 8-bit units
  // Camera rays per pixel and axis: n x n rays average into the colour (anti-aliased
  // boundaries); the depth is the centre ray's. 2 keeps a 64-beam scene under 0.5 s.
  int supersample = 2;

  /// Throws InvalidArgument naming the bad field.
  void validate() const {
    if (scenes < 1) throw InvalidArgument("StreetOptions::scenes must be >= 1, got " + std::to_string(scenes));
    try {
      lidar.validate();
    } catch (const InvalidArgument& e) {
      throw InvalidArgument(std::string("StreetOptions::lidar: ") + (e.what() + 6));  // drop the inner "lcec: "
    }
    try {
      camera.validate();
    } catch (const InvalidArgument& e) {
      throw InvalidArgument(std::string("StreetOptions::camera: ") + (e.what() + 6));
    }
    if (!all_finite(T_camera_lidar.matrix()) || !is_rotation(Eigen::Matrix3d(T_camera_lidar.linear()), 1e-9)) {
      throw InvalidArgument("StreetOptions::T_camera_lidar must be finite with a rotation part");
    }
    if (!all_finite(T_cloud_lidar.matrix()) || !is_rotation(Eigen::Matrix3d(T_cloud_lidar.linear()), 1e-9)) {
      throw InvalidArgument("StreetOptions::T_cloud_lidar must be finite with a rotation part");
    }
    if (!std::isfinite(scene_spacing_m) || !(scene_spacing_m > 0)) throw InvalidArgument("StreetOptions::scene_spacing_m must be finite and > 0");
    if (sweeps < 1 || sweeps > 50) throw InvalidArgument("StreetOptions::sweeps must be in [1, 50], got " + std::to_string(sweeps));
    if (!std::isfinite(sweep_spacing_m) || !(sweep_spacing_m >= 0)) throw InvalidArgument("StreetOptions::sweep_spacing_m must be finite and >= 0");
    if (!std::isfinite(sweep_pose_noise_deg) || !(sweep_pose_noise_deg >= 0) || !std::isfinite(sweep_pose_noise_m) || !(sweep_pose_noise_m >= 0)) {
      throw InvalidArgument("StreetOptions::sweep_pose_noise_deg and sweep_pose_noise_m must be finite and >= 0");
    }
    if (!std::isfinite(lidar_height_m) || !(lidar_height_m > 0.2 && lidar_height_m < 5.0)) {
      throw InvalidArgument("StreetOptions::lidar_height_m must be in (0.2, 5) m");
    }
    if (!std::isfinite(image_noise) || !(image_noise >= 0)) throw InvalidArgument("StreetOptions::image_noise must be finite and >= 0");
    if (supersample < 1 || supersample > 8) throw InvalidArgument("StreetOptions::supersample must be in [1, 8], got " + std::to_string(supersample));
  }
};

/// One scene: the LiDAR scan (LiDAR frame), the camera image and its camera-frame depth z
/// (0 where the sky is seen, and for a fisheye's rays at or beyond 90 degrees), the pose. labels[k] and rings[k] are the surface and the beam
/// (a rosette's laser) of cloud[k].
struct SimScene {
  std::vector<PointXYZI> cloud;
  std::vector<SurfaceKind> labels;
  std::vector<std::uint16_t> rings;
  Image<Rgb8> image;
  Image<float> depth;
  Isometry3d T_world_lidar = Isometry3d::Identity();
  /// With StreetOptions::sweeps > 1: the further sweeps (in the clouds' frame, each its own)
  /// and T_scene_sweeps[k], the pose (with the options' noise) that maps extra_sweeps[k] into
  /// this scene's clouds' frame; `cloud` is the sweep taken with the image.
  std::vector<std::vector<PointXYZI>> extra_sweeps;
  std::vector<Isometry3d> T_scene_sweeps;
};

struct StreetSequence {
  PinholeCamerad camera;
  std::optional<KannalaBrandtCamerad> fisheye;  ///< the images' camera when set (StreetOptions::fisheye)
  /// The truth a calibration of these clouds must find: camera from the clouds' frame
  /// (StreetOptions::T_camera_lidar * T_cloud_lidar^-1).
  Isometry3d T_camera_lidar = Isometry3d::Identity();
  std::vector<SimScene> scenes;
};

/// Fixed sun direction (towards the sun, world frame) for the Lambertian shading.
inline Eigen::Vector3d sun_direction() { return Eigen::Vector3d(-0.35, 0.5, 0.8).normalized(); }

/// The LiDAR sweep at T_world_lidar starting at time start_s (a rosette's pattern depends on
/// it; a spinning LiDAR's does not): LidarModel::rays in their order, misses and returns
/// closer than min_range_m dropped. Intensity = albedo * (0.7 + 0.3 |cos incidence|) + noise,
/// clamped to [0, 1].
inline void scan_lidar(const StreetWorld& world, const Isometry3d& T_world_lidar, const LidarModel& lidar, std::uint64_t noise_seed,
                       SimScene& scene, double start_s = 0.0) {
  Random rng(detail::mix_seed(noise_seed, 11));
  const Eigen::Matrix3d R = T_world_lidar.linear();
  const Eigen::Vector3d o = T_world_lidar.translation();
  std::vector<Eigen::Vector3d> directions;
  std::vector<std::uint16_t> ring;
  lidar.rays(start_s, directions, ring);
  scene.cloud.clear();
  scene.labels.clear();
  scene.rings.clear();
  for (std::size_t k = 0; k < directions.size(); ++k) {
    const Eigen::Vector3d& dir_lidar = directions[k];
    const Eigen::Vector3d d = R * dir_lidar;
    const Hit hit = cast_ray(world, o, d, lidar.max_range_m);
    if (!hit.found() || hit.t < lidar.min_range_m) continue;
    const Eigen::Vector3d p_world = o + hit.t * d;
    const double cos_incidence = std::abs(hit_normal(world, hit, p_world).dot(d));
    double intensity = surface_albedo(world, hit, p_world) * (0.7 + 0.3 * cos_incidence);
    double range = hit.t;
    if (lidar.range_noise_m > 0) range += lidar.range_noise_m * rng.normal();
    if (lidar.intensity_noise > 0) intensity += lidar.intensity_noise * rng.normal();
    const Eigen::Vector3d p = range * dir_lidar;
    scene.cloud.push_back(
        {static_cast<float>(p.x()), static_cast<float>(p.y()), static_cast<float>(p.z()), static_cast<float>(std::clamp(intensity, 0.0, 1.0))});
    scene.labels.push_back(surface_kind(world, hit));
    scene.rings.push_back(ring[k]);
  }
}

namespace detail {

/// render_camera through `camera` (any model of core/camera.hpp). Pixels that see no ray (a
/// fisheye's corners beyond its image circle) are black.
template <class Camera>
void render_camera_through(const Camera& camera, const StreetWorld& world, const Isometry3d& T_world_lidar, const StreetOptions& options,
                           std::uint64_t noise_seed, SimScene& scene) {
  const Isometry3d T_world_camera = T_world_lidar * options.T_camera_lidar.inverse();
  const Eigen::Matrix3d R = T_world_camera.linear();
  const Eigen::Vector3d o = T_world_camera.translation();
  const Eigen::Vector3d sun = sun_direction();
  const int w = camera.width(), h = camera.height(), n = options.supersample;
  scene.image = Image<Rgb8>(w, h);
  scene.depth = Image<float>(w, h);
  Random rng(detail::mix_seed(noise_seed, 12));
  // Linear colour (0..255 per channel) of the ray o + t d.
  const auto shade = [&](const Eigen::Vector3d& d, Hit& hit) {
    hit = cast_ray(world, o, d);
    if (!hit.found()) {
      const double up = std::clamp(d.z() / d.norm(), 0.0, 1.0);  // sky: brighter and bluer upwards
      return Eigen::Vector3d(205.0 + 40.0 * up, 215.0 + 35.0 * up, 230.0 + 25.0 * up);
    }
    const Eigen::Vector3d p = o + hit.t * d;
    const double lambert = std::max(0.0, hit_normal(world, hit, p).dot(sun));
    const double light = 0.45 + 0.75 * lambert;
    return Eigen::Vector3d(255.0 * surface_albedo(world, hit, p) * light * surface_tint(world, hit));
  };
  for (int v = 0; v < h; ++v) {
    for (int u = 0; u < w; ++u) {
      const Eigen::Vector3d ray = camera.unproject(Eigen::Vector2d(u, v));
      if (!all_finite(ray)) continue;  // outside the image circle: black, no depth
      Hit centre;
      Eigen::Vector3d colour = shade(R * ray, centre);
      if (n > 1) {
        Eigen::Vector3d sum = Eigen::Vector3d::Zero();
        Hit sub;
        int rays = 0;
        for (int j = 0; j < n; ++j) {
          for (int i = 0; i < n; ++i) {
            const Eigen::Vector3d sub_ray = camera.unproject(Eigen::Vector2d(u + (i + 0.5) / n - 0.5, v + (j + 0.5) / n - 0.5));
            if (!all_finite(sub_ray)) continue;  // on a fisheye's image circle
            sum += shade(R * sub_ray, sub);
            ++rays;
          }
        }
        if (rays > 0) colour = sum / rays;
      }
      // The hit is at t * ray in the camera frame (ray: z = 1 for a pinhole, unit for a fisheye).
      scene.depth(u, v) = centre.found() && ray.z() > 0 ? static_cast<float>(centre.t * ray.z()) : 0.0f;
      if (options.image_noise > 0) {
        for (int c = 0; c < 3; ++c) colour[c] += options.image_noise * rng.normal();
      }
      const auto channel = [](double value) { return static_cast<std::uint8_t>(std::lround(std::clamp(value, 0.0, 255.0))); };
      scene.image(u, v) = Rgb8{channel(colour[0]), channel(colour[1]), channel(colour[2])};
    }
  }
}

}  // namespace detail

/// The camera image and depth at T_world_camera = T_world_lidar * T_camera_lidar^-1, through
/// options.fisheye when set, else options.camera. Colour = albedo * tint * (ambient +
/// Lambertian sun) + Gaussian noise; a bright vertical gradient where the sky is seen.
inline void render_camera(const StreetWorld& world, const Isometry3d& T_world_lidar, const StreetOptions& options, std::uint64_t noise_seed,
                          SimScene& scene) {
  if (options.fisheye) {
    detail::render_camera_through(*options.fisheye, world, T_world_lidar, options, noise_seed, scene);
  } else {
    detail::render_camera_through(options.camera, world, T_world_lidar, options, noise_seed, scene);
  }
}

/// One scene of `world` seen from T_world_lidar: LiDAR scan and camera image, noise from noise_seed.
inline SimScene render_scene(const StreetWorld& world, const Isometry3d& T_world_lidar, const StreetOptions& options, std::uint64_t noise_seed) {
  options.validate();
  SimScene scene;
  scene.T_world_lidar = T_world_lidar;
  scan_lidar(world, T_world_lidar, options.lidar, noise_seed, scene);
  render_camera(world, T_world_lidar, options, noise_seed, scene);
  return scene;
}

/// Street length that holds `options.scenes` scenes plus 80 m beyond the last one.
inline double street_length(const StreetOptions& options) { return (options.scenes - 1) * options.scene_spacing_m + kStreetMarginM; }

/// Pose of scene i: x = i * spacing, in the driving lane (y = -1.75 +- 0.4 m), yaw +- 3 deg,
/// at lidar_height_m; the jitter from options.seed.
inline std::vector<Isometry3d> street_trajectory(const StreetOptions& options) {
  Random rng(detail::mix_seed(options.seed, 2));
  std::vector<Isometry3d> poses;
  for (int i = 0; i < options.scenes; ++i) {
    Isometry3d T = Isometry3d::Identity();
    const double y = -1.75 + rng.uniform(-0.4, 0.4), yaw = rng.uniform(-3.0, 3.0) * double(EIGEN_PI) / 180.0;
    T.linear() = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    T.translation() = Eigen::Vector3d(i * options.scene_spacing_m, y, options.lidar_height_m);
    poses.push_back(T);
  }
  return poses;
}

/// N scenes along one street, all from options.seed.
inline StreetSequence make_street_sequence(const StreetOptions& options = {}) {
  options.validate();
  const StreetWorld world = make_street_world(street_length(options), options.seed);
  StreetSequence sequence;
  sequence.camera = options.camera;
  sequence.fisheye = options.fisheye;
  sequence.T_camera_lidar = options.T_camera_lidar * options.T_cloud_lidar.inverse();
  const std::vector<Isometry3d> poses = street_trajectory(options);
  const bool moved = !options.T_cloud_lidar.isApprox(Isometry3d::Identity(), 0.0);
  const auto to_cloud_frame = [&](std::vector<PointXYZI>& cloud) {
    if (!moved) return;
    const Eigen::Matrix3f R = options.T_cloud_lidar.linear().cast<float>();
    const Eigen::Vector3f t = options.T_cloud_lidar.translation().cast<float>();
    for (PointXYZI& p : cloud) {
      const Eigen::Vector3f q = R * Eigen::Vector3f(p.x, p.y, p.z) + t;
      p.x = q.x();
      p.y = q.y();
      p.z = q.z();
    }
  };
  for (std::size_t i = 0; i < poses.size(); ++i) {
    SimScene scene = render_scene(world, poses[i], options, detail::mix_seed(options.seed, 100 + i));
    to_cloud_frame(scene.cloud);
    Random pose_noise(detail::mix_seed(options.seed, 300 + i));
    for (int k = 1; k < options.sweeps; ++k) {
      Isometry3d T_lidar_sweep = Isometry3d::Identity();  // the sweep's LiDAR pose in the scene's LiDAR frame
      T_lidar_sweep.translation() = Eigen::Vector3d(-k * options.sweep_spacing_m, 0, 0);
      SimScene sweep;
      const double start_s = options.lidar.rosette ? -k * options.lidar.rosette->integration_s : 0.0;
      scan_lidar(world, poses[i] * T_lidar_sweep, options.lidar, detail::mix_seed(options.seed, 1000 * (i + 1) + static_cast<std::size_t>(k)), sweep,
                 start_s);
      to_cloud_frame(sweep.cloud);
      Isometry3d T_scene_sweep = options.T_cloud_lidar * T_lidar_sweep * options.T_cloud_lidar.inverse();
      if (options.sweep_pose_noise_deg > 0 || options.sweep_pose_noise_m > 0) {
        const auto direction = [&] { return Eigen::Vector3d(pose_noise.normal(), pose_noise.normal(), pose_noise.normal()).normalized(); };
        Isometry3d noise = Isometry3d::Identity();
        noise.linear() = Eigen::AngleAxisd(options.sweep_pose_noise_deg * double(EIGEN_PI) / 180.0, direction()).toRotationMatrix();
        noise.translation() = options.sweep_pose_noise_m * direction();
        T_scene_sweep = noise * T_scene_sweep;
      }
      scene.extra_sweeps.push_back(std::move(sweep.cloud));
      scene.T_scene_sweeps.push_back(T_scene_sweep);
    }
    sequence.scenes.push_back(std::move(scene));
  }
  return sequence;
}

/// A camera-LiDAR rig as users have them: the camera, the mounting (truth), the frame the
/// clouds come in, and the nominal mounting a user would state as the prior's pose
/// (camera from the clouds' frame; the truth differs from it by a few degrees and centimetres).
struct Rig {
  std::string name;
  PinholeCamerad camera = kitti_like_camera();
  std::optional<KannalaBrandtCamerad> fisheye;  ///< the images' camera when set
  Isometry3d T_camera_lidar = default_T_camera_lidar();
  Isometry3d T_cloud_lidar = Isometry3d::Identity();
  Isometry3d nominal_T_camera_cloud = front_facing_rotation<double>();
  /// Where the LiDAR nominally sits in the clouds' frame (MountingPrior::lidar_origin).
  Eigen::Vector3d nominal_lidar_origin = Eigen::Vector3d::Zero();

  /// Applies the rig to street options (camera, mounting, cloud frame).
  void apply(StreetOptions& options) const {
    options.camera = camera;
    options.fisheye = fisheye;
    options.T_camera_lidar = T_camera_lidar;
    options.T_cloud_lidar = T_cloud_lidar;
  }
};

namespace detail {

/// T_camera_frame of a camera at `centre` (frame coordinates) looking along the heading
/// `yaw_deg` about the frame's z axis, level, then turned by `tilt` (a small mounting error,
/// left-multiplied in the camera frame).
inline Isometry3d camera_at(const Eigen::Vector3d& centre, double yaw_deg, const Eigen::Matrix3d& tilt = Eigen::Matrix3d::Identity()) {
  const Eigen::Matrix3d R =
      tilt * front_facing_rotation<double>().linear() * Eigen::AngleAxisd(-yaw_deg * double(EIGEN_PI) / 180.0, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  Isometry3d T = Isometry3d::Identity();
  T.linear() = R;
  T.translation() = -R * centre;
  return T;
}

inline Eigen::Matrix3d small_tilt(double angle_deg, const Eigen::Vector3d& axis) {
  return Eigen::AngleAxisd(angle_deg * double(EIGEN_PI) / 180.0, axis.normalized()).toRotationMatrix();
}

}  // namespace detail

/// KITTI's: 1242x375 pinhole, the camera 0.27 m ahead of the LiDAR, clouds in the LiDAR frame.
inline Rig kitti_rig() {
  Rig rig;
  rig.name = "kitti";
  return rig;
}

/// Clouds in a vehicle frame (origin on the ground below the rear axle, x forward): the
/// LiDAR 1.0 m ahead of it at 1.73 m, a 1920x1280 camera with lens distortion 2.2 m ahead of
/// it at 1.5 m, 2.66 m from the clouds' origin, mounted 1.5 deg off its nominal pose.
inline Rig vehicle_frame_rig() {
  Rig rig;
  rig.name = "vehicle";
  RadTanDistortion<double> distortion;
  distortion.k1 = -0.12;
  distortion.k2 = 0.03;
  distortion.p1 = 4e-4;
  distortion.p2 = -3e-4;
  rig.camera = PinholeCamerad(1060, 1060, 962.3, 641.7, 1920, 1280, distortion);
  rig.T_cloud_lidar.translation() = Eigen::Vector3d(1.0, 0.0, 1.73);
  const Eigen::Vector3d camera_in_vehicle(2.23, 0.04, 1.48);
  const Isometry3d T_camera_vehicle = detail::camera_at(camera_in_vehicle, 0.0, detail::small_tilt(1.5, Eigen::Vector3d(0.4, 1.0, -0.3)));
  rig.T_camera_lidar = T_camera_vehicle * rig.T_cloud_lidar;
  rig.nominal_T_camera_cloud = detail::camera_at(Eigen::Vector3d(2.2, 0.0, 1.5), 0.0);
  rig.nominal_lidar_origin = Eigen::Vector3d(1.0, 0.0, 1.7);
  return rig;
}

/// A camera looking left (yaw 90 deg), 1920x1200 with lens distortion, 0.4 m left of the
/// LiDAR and 0.2 m below it, mounted 2 deg off its nominal pose; clouds in the LiDAR frame.
inline Rig side_camera_rig() {
  Rig rig;
  rig.name = "side";
  RadTanDistortion<double> distortion;
  distortion.k1 = -0.08;
  distortion.k2 = 0.01;
  rig.camera = PinholeCamerad(1000, 1000, 958.6, 601.2, 1920, 1200, distortion);
  rig.T_camera_lidar = detail::camera_at(Eigen::Vector3d(0.05, 0.42, -0.2), 90.0, detail::small_tilt(2.0, Eigen::Vector3d(-0.5, 0.8, 0.3)));
  rig.nominal_T_camera_cloud = detail::camera_at(Eigen::Vector3d(0.0, 0.4, -0.2), 90.0);
  return rig;
}

/// A camera looking backwards (yaw 180 deg), 1440x1080 with lens distortion, 1.1 m behind the
/// LiDAR and 0.35 m below it, mounted 1.8 deg off its nominal pose; clouds in the LiDAR frame.
inline Rig rear_camera_rig() {
  Rig rig;
  rig.name = "rear";
  RadTanDistortion<double> distortion;
  distortion.k1 = -0.1;
  distortion.k2 = 0.02;
  distortion.p1 = -2e-4;
  rig.camera = PinholeCamerad(880, 880, 721.4, 538.9, 1440, 1080, distortion);
  rig.T_camera_lidar = detail::camera_at(Eigen::Vector3d(-1.12, -0.03, -0.36), 180.0, detail::small_tilt(1.8, Eigen::Vector3d(0.6, -0.3, 0.7)));
  rig.nominal_T_camera_cloud = detail::camera_at(Eigen::Vector3d(-1.1, 0.0, -0.35), 180.0);
  return rig;
}

/// A front camera with a 190 degree fisheye lens (Kannala–Brandt, 1280x960, image circle
/// clipped at the top and bottom), 0.35 m ahead of the LiDAR and 0.25 m below it, mounted 1.2 deg
/// off its nominal pose; clouds in the LiDAR frame.
inline Rig fisheye_rig() {
  Rig rig;
  rig.name = "fisheye";
  KannalaBrandtCoefficients<double> k;
  k.k1 = 0.012;
  k.k2 = -0.004;
  k.k3 = 0.0006;
  k.k4 = -0.00005;
  rig.fisheye = KannalaBrandtCamerad(318.5, 318.1, 641.3, 479.6, 1280, 960, k, 95.0);
  rig.T_camera_lidar = detail::camera_at(Eigen::Vector3d(0.35, 0.02, -0.25), 0.0, detail::small_tilt(1.2, Eigen::Vector3d(0.3, -0.9, 0.4)));
  rig.nominal_T_camera_cloud = detail::camera_at(Eigen::Vector3d(0.35, 0.0, -0.25), 0.0);
  return rig;
}

}  // namespace lcec::sim
