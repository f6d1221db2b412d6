#pragma once
/// \file
/// Where and how many virtual cameras: the front-facing orientation, the paper's placements
/// (centre, then +-X, +-Y, +-Z on shrinking radii), the count strategies (Eq. 4 and the
/// supplement's alternatives) and the field-of-view estimates they need.
///
/// Frames: every pose is a `T_virtual_lidar` (p_virtual = R p_lidar + t). A virtual camera
/// whose centre sits at c (LiDAR frame) with rotation R has t = -R c, so c = -R^T t.

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <cmath>
#include <iterator>
#include <limits>
#include <string>
#include <vector>

#include "lcec/core/camera.hpp"
#include "lcec/core/error.hpp"
#include "lcec/core/point_traits.hpp"
#include "lcec/core/finite.hpp"
#include "lcec/core/se3.hpp"
#include "lcec/discriminator/feature_density.hpp"

namespace lcec {

/// The default virtual-camera orientation (zero translation): LiDAR x (forward) -> camera z,
/// LiDAR -y (right) -> camera x, LiDAR -z (down) -> camera y.
template <class Scalar>
Isometry3<Scalar> front_facing_rotation() {
  Eigen::Matrix<Scalar, 3, 3> R;
  R << Scalar(0), Scalar(-1), Scalar(0),  //
      Scalar(0), Scalar(0), Scalar(-1),   //
      Scalar(1), Scalar(0), Scalar(0);
  Isometry3<Scalar> T_virtual_lidar = Isometry3<Scalar>::Identity();
  T_virtual_lidar.linear() = R;
  return T_virtual_lidar;
}

/// The camera centre (LiDAR frame) of a T_virtual_lidar: c = -R^T t. Written out: the Eigen
/// product expression costs ~80 ms of compile per scalar in every including unit.
template <class Scalar>
Eigen::Matrix<Scalar, 3, 1> camera_centre_in_lidar(const Isometry3<Scalar>& T_virtual_lidar) {
  const auto& M = T_virtual_lidar.matrix();
  Eigen::Matrix<Scalar, 3, 1> c;
  for (int k = 0; k < 3; ++k) c(k) = -(M(0, k) * M(0, 3) + M(1, k) * M(1, 3) + M(2, k) * M(2, 3));
  return c;
}

/// The pose with T's rotation whose camera centre sits at c_lidar: [R | -R c].
template <class Scalar>
Isometry3<Scalar> place_camera_centre(const Isometry3<Scalar>& T_virtual_lidar, const Eigen::Matrix<Scalar, 3, 1>& c_lidar) {
  Isometry3<Scalar> T = T_virtual_lidar;
  T.translation() = -(T_virtual_lidar.linear() * c_lidar);
  return T;
}

/// The paper's placements (Fig. "virtual camera generation"): pose 0 is `T_center_lidar`
/// (the front-facing pose, or an initial guess); then its camera centre displaced by
/// +X, -X, +Y, -Y, +Z, -Z of the *LiDAR* frame (in that order) at `radius` metres, then the
/// same six at radius / 2, radius / 4, ... until there are n poses. Orientation is kept.
/// Throws InvalidArgument for n < 1, a radius that is not finite and > 0, or a non-finite pose.
template <class Scalar>
std::vector<Isometry3<Scalar>> virtual_camera_poses(int n, const Isometry3<Scalar>& T_center_lidar, Scalar radius = Scalar(0.3)) {
  if (n < 1) throw InvalidArgument("virtual_camera_poses: n must be >= 1, got " + std::to_string(n));
  if (!std::isfinite(static_cast<double>(radius)) || !(radius > 0)) {
    throw InvalidArgument("virtual_camera_poses: radius must be finite and > 0, got " + std::to_string(static_cast<double>(radius)));
  }
  if (!all_finite(T_center_lidar.matrix())) throw InvalidArgument("virtual_camera_poses: T_center_lidar has a non-finite entry");
  using Vec3 = Eigen::Matrix<Scalar, 3, 1>;
  const std::array<Vec3, 6> directions = {Vec3::UnitX(), Vec3(-Vec3::UnitX()), Vec3::UnitY(),
                                          Vec3(-Vec3::UnitY()), Vec3::UnitZ(), Vec3(-Vec3::UnitZ())};
  const Vec3 centre = camera_centre_in_lidar(T_center_lidar);
  std::vector<Isometry3<Scalar>> poses;
  poses.reserve(static_cast<std::size_t>(n));
  poses.push_back(T_center_lidar);
  Scalar r = radius;
  while (static_cast<int>(poses.size()) < n) {
    for (const Vec3& d : directions) {
      if (static_cast<int>(poses.size()) == n) break;
      poses.push_back(place_camera_centre<Scalar>(T_center_lidar, Vec3(centre + r * d)));
    }
    r /= Scalar(2);
  }
  return poses;
}

/// n views with T_front's camera centre and orientation yawed about the LiDAR z axis
/// (positive yaw: counter-clockwise seen from +z, i.e. towards LiDAR +y), view 0 looking where
/// T_front looks. With span_deg >= 360 the yaws are 0, 360/n, 2*360/n, ... (all around the
/// scan); with a smaller span (a front-facing LiDAR's FoV) the n views tile
/// [-span/2, span/2] about T_front's direction, centred in equal sectors, ascending.
/// The camera centre stays where T_front has it: the views share one viewpoint.
template <class Scalar>
std::vector<Isometry3<Scalar>> yawed_views(int n, const Isometry3<Scalar>& T_front, double span_deg = 360.0) {
  if (n < 1) throw InvalidArgument("yawed_views: n must be >= 1, got " + std::to_string(n));
  if (!std::isfinite(span_deg) || !(span_deg > 0)) {
    throw InvalidArgument("yawed_views: span_deg must be finite and > 0, got " + std::to_string(span_deg));
  }
  if (!all_finite(T_front.matrix())) throw InvalidArgument("yawed_views: T_front has a non-finite entry");
  const double pi = 3.14159265358979323846;
  const Eigen::Matrix<Scalar, 3, 1> centre = camera_centre_in_lidar(T_front);
  std::vector<Isometry3<Scalar>> views;
  views.reserve(static_cast<std::size_t>(n));
  for (int k = 0; k < n; ++k) {
    const double yaw_deg = span_deg >= 360.0 ? 360.0 * k / n : -0.5 * span_deg + span_deg * (k + 0.5) / n;
    // A view yawed by psi looks along LiDAR (cos psi, sin psi, 0): rotate that direction back
    // onto LiDAR x by Rz(-psi), then apply the front-facing rotation.
    const Eigen::AngleAxis<Scalar> unyaw(static_cast<Scalar>(-yaw_deg * pi / 180.0), Eigen::Matrix<Scalar, 3, 1>::UnitZ());
    Isometry3<Scalar> T = Isometry3<Scalar>::Identity();
    T.linear() = T_front.linear() * unyaw.toRotationMatrix();
    views.push_back(place_camera_centre<Scalar>(T, centre));
  }
  return views;
}

/// How the number of virtual cameras is chosen.
enum class ViewCountStrategy {
  feature_density,      ///< Eq. (4): ceil(rho_camera / rho_virtual)
  fixed,                ///< the user's fixed_count
  fov_ratio,            ///< supplement: rho * ceil(FoV_lidar / FoV_cam)
  initial_translation,  ///< supplement: m * |t_init|
};

/// Options of view_count(). Every strategy's result is clamped to [1, n_max].
struct ViewCountOptions {
  ViewCountStrategy strategy = ViewCountStrategy::feature_density;
  /// Views for ViewCountStrategy::fixed.
  int fixed_count = 7;
  /// Upper bound on the count. 7 = the centre plus one full shell (+-X, +-Y, +-Z at r) of
  /// the paper's placement, and the paper reports "around 7" as what sparse KITTI scans need;
  /// denser scenes come out below it by Eq. (4).
  int n_max = 7;
  /// m of n = m |t_init|, views per metre of initial translation.
  double views_per_metre = 10;
  /// rho of n = rho ceil(FoV_lidar / FoV_cam): views per camera-FoV-wide sector.
  double fov_density = 1;

  /// Throws InvalidArgument naming the bad field.
  void validate() const {
    if (n_max < 1) throw InvalidArgument("ViewCountOptions::n_max must be >= 1, got " + std::to_string(n_max));
    if (fixed_count < 1) throw InvalidArgument("ViewCountOptions::fixed_count must be >= 1, got " + std::to_string(fixed_count));
    if (!std::isfinite(views_per_metre) || !(views_per_metre > 0)) {
      throw InvalidArgument("ViewCountOptions::views_per_metre must be finite and > 0, got " + std::to_string(views_per_metre));
    }
    if (!std::isfinite(fov_density) || !(fov_density > 0)) {
      throw InvalidArgument("ViewCountOptions::fov_density must be finite and > 0, got " + std::to_string(fov_density));
    }
    switch (strategy) {
      case ViewCountStrategy::feature_density:
      case ViewCountStrategy::fixed:
      case ViewCountStrategy::fov_ratio:
      case ViewCountStrategy::initial_translation:
        return;
    }
    throw InvalidArgument("ViewCountOptions::strategy is not a ViewCountStrategy value");
  }
};

/// What the strategies read; only the fields of the chosen strategy need values.
struct ViewCountInputs {
  double rho_camera = 0;                ///< feature_density: rho of the camera image (Eq. 2)
  double rho_virtual = 0;               ///< feature_density: rho of the first virtual view
  double lidar_fov_deg = 0;             ///< fov_ratio: e.g. estimate_lidar_horizontal_fov_deg()
  double camera_fov_deg = 0;            ///< fov_ratio: e.g. camera_horizontal_fov_deg()
  double initial_translation_norm = 0;  ///< initial_translation: |t_init| in metres
};

namespace detail {
/// ceil(x) clamped to [1, n_max]; x must not be NaN. Compared in double so that a huge x
/// cannot overflow int.
inline int ceil_clamped(double x, int n_max) {
  const double n = std::ceil(x);
  if (!(n < static_cast<double>(n_max))) return n_max;
  return n < 1.0 ? 1 : static_cast<int>(n);
}
}  // namespace detail

/// The number of virtual cameras by options.strategy, in [1, n_max]. Throws InvalidArgument
/// for bad options or for the strategy's inputs being out of range (named).
inline int view_count(const ViewCountOptions& options, const ViewCountInputs& inputs) {
  options.validate();
  switch (options.strategy) {
    case ViewCountStrategy::feature_density:
      return virtual_camera_count<double>(inputs.rho_camera, inputs.rho_virtual, options.n_max);
    case ViewCountStrategy::fixed:
      return std::min(options.fixed_count, options.n_max);
    case ViewCountStrategy::fov_ratio: {
      if (!std::isfinite(inputs.lidar_fov_deg) || !(inputs.lidar_fov_deg > 0) || inputs.lidar_fov_deg > 360.0) {
        throw InvalidArgument("view_count: lidar_fov_deg must be in (0, 360], got " + std::to_string(inputs.lidar_fov_deg));
      }
      if (!std::isfinite(inputs.camera_fov_deg) || !(inputs.camera_fov_deg > 0) || !(inputs.camera_fov_deg < 180.0)) {
        throw InvalidArgument("view_count: camera_fov_deg must be in (0, 180), got " + std::to_string(inputs.camera_fov_deg));
      }
      // n = rho * ceil(FoV_lidar / FoV_cam) (supplement). The inner ceil forgives 1e-9 of
      // relative rounding so that 360 / 90 gives 4, not 5; the outer ceil makes a
      // fractional rho an integer count.
      const double sectors = std::ceil(inputs.lidar_fov_deg / inputs.camera_fov_deg * (1.0 - 1e-9));
      return detail::ceil_clamped(options.fov_density * sectors, options.n_max);
    }
    case ViewCountStrategy::initial_translation: {
      if (!std::isfinite(inputs.initial_translation_norm) || inputs.initial_translation_norm < 0) {
        throw InvalidArgument("view_count: initial_translation_norm must be finite and >= 0, got " +
                              std::to_string(inputs.initial_translation_norm));
      }
      return detail::ceil_clamped(options.views_per_metre * inputs.initial_translation_norm, options.n_max);  // n = m |t_init|
    }
  }
  throw InvalidArgument("view_count: unknown ViewCountStrategy");
}

/// Horizontal field of view (degrees) of a camera. PinholeCamera: 2 atan(width / (2 fx)).
/// Other models: the angle between the rays through the left and right image borders on the
/// row of the principal point (a fisheye's can exceed 180). Throws InvalidArgument when the
/// model does not image its axis or a border ray.
template <class Camera>
double camera_horizontal_fov_deg(const Camera& camera) {
  check_camera_model<Camera>();
  constexpr double kDegrees = 180.0 / 3.14159265358979323846;
  if constexpr (detail::is_pinhole_camera<Camera>::value) {
    const double fx = static_cast<double>(camera.fx());
    if (!std::isfinite(fx) || !(fx > 0)) throw InvalidArgument("camera_horizontal_fov_deg: fx must be finite and > 0");
    return 2.0 * std::atan(static_cast<double>(camera.width()) / (2.0 * fx)) * kDegrees;
  } else {
    using Scalar = typename Camera::scalar;
    using Vec2 = Eigen::Matrix<Scalar, 2, 1>;
    Vec2 centre;
    if (!camera.project(Eigen::Matrix<Scalar, 3, 1>(0, 0, 1), centre)) {
      throw InvalidArgument("camera_horizontal_fov_deg: the camera model does not image its optical axis");
    }
    const auto azimuth = [&](double u) {
      const Eigen::Matrix<Scalar, 3, 1> ray = camera.unproject(Vec2(static_cast<Scalar>(u), centre.y()));
      if (!all_finite(ray)) throw InvalidArgument("camera_horizontal_fov_deg: the camera model images no ray at the image border");
      return std::atan2(static_cast<double>(ray.x()), static_cast<double>(ray.z()));
    };
    return (azimuth(camera.width() - 0.5) - azimuth(-0.5)) * kDegrees;
  }
}

/// Horizontal (azimuth) coverage of a cloud in degrees, in (0, 360]: about 360 for a spinning
/// LiDAR, the sensor's FoV (70-120) for a front-facing solid-state one.
///
/// The supplement's max(theta) - min(theta) breaks when the covered sector straddles +-180
/// degrees and on a single stray point behind the sensor, so instead: azimuths atan2(y, x)
/// go into 360 one-degree bins; a bin counts as covered when it holds at least
/// max(2, 5 % of the mean count per bin) points (isolated returns do not); the FoV is 360
/// minus the largest circular run of uncovered bins, measured between the actual extreme
/// azimuths of the covered bins on either side of it (so there is no 1-degree quantisation).
/// No bin reaching the threshold (a very small cloud): every non-empty bin counts.
/// Points that are not finite or lie on the z axis are skipped; throws InvalidArgument when
/// none is left.
template <class Cloud>
double estimate_lidar_horizontal_fov_deg(const Cloud& cloud) {
  check_point_type<cloud_point_t<Cloud>>();
  constexpr int kBins = 360;
  const double rad_to_deg = 180.0 / 3.14159265358979323846;
  std::array<long long, kBins> count{};
  std::array<double, kBins> lo{}, hi{};  // extreme azimuths (degrees, [0, 360)) seen in each bin
  long long total = 0;
  for (const auto& p : cloud) {
    if (!point_is_finite(p)) continue;
    const Eigen::Vector3d xyz = point_xyz<double>(p);
    if (xyz.x() == 0 && xyz.y() == 0) continue;
    double az = std::atan2(xyz.y(), xyz.x()) * rad_to_deg;  // (-180, 180]
    if (az < 0) az += 360.0;
    if (!(az < 360.0)) az = 0;  // -0 or rounding up to 360
    const int bin = std::min(kBins - 1, static_cast<int>(az));
    if (count[static_cast<std::size_t>(bin)] == 0) {
      lo[static_cast<std::size_t>(bin)] = hi[static_cast<std::size_t>(bin)] = az;
    } else {
      lo[static_cast<std::size_t>(bin)] = std::min(lo[static_cast<std::size_t>(bin)], az);
      hi[static_cast<std::size_t>(bin)] = std::max(hi[static_cast<std::size_t>(bin)], az);
    }
    ++count[static_cast<std::size_t>(bin)];
    ++total;
  }
  if (total == 0) throw InvalidArgument("estimate_lidar_horizontal_fov_deg: the cloud has no finite point off the z axis");

  long long threshold = std::max<long long>(2, static_cast<long long>(std::ceil(0.05 * static_cast<double>(total) / kBins)));
  if (std::none_of(count.begin(), count.end(), [threshold](long long c) { return c >= threshold; })) threshold = 1;
  std::array<bool, kBins> covered{};
  for (int b = 0; b < kBins; ++b) covered[static_cast<std::size_t>(b)] = count[static_cast<std::size_t>(b)] >= threshold;
  if (std::all_of(covered.begin(), covered.end(), [](bool c) { return c; })) return 360.0;

  // Largest circular run of uncovered bins: start after a covered bin, walk once around.
  int start = 0;
  while (!covered[static_cast<std::size_t>(start)]) ++start;
  double largest_gap = 0;
  int last_covered = start;
  for (int step = 1; step <= kBins; ++step) {
    const int b = (start + step) % kBins;
    if (!covered[static_cast<std::size_t>(b)]) continue;
    if (b != (last_covered + 1) % kBins || step == kBins) {
      // Gap between the last point of bin last_covered and the first point of bin b.
      double gap = lo[static_cast<std::size_t>(b)] - hi[static_cast<std::size_t>(last_covered)];
      if (gap <= 0) gap += 360.0;
      if (b == (last_covered + 1) % kBins) gap = 0;  // step == kBins with no gap at the seam
      largest_gap = std::max(largest_gap, gap);
    }
    last_covered = b;
  }
  return std::min(360.0, std::max(0.0, 360.0 - largest_gap));
}

}  // namespace lcec
