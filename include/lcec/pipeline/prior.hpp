#pragma once
/// \file
/// The mounting prior (ARCHITECTURE.md "The mounting prior"): where the camera is believed to sit and how far from
/// there the truth may be. Every search range of the coarse stage follows from it, centred on
/// the prior's own camera centre (not the cloud's origin), so a rig whose cloud is in a
/// vehicle frame, or whose camera looks sideways, is searched where its camera is.

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <string>

#include "lcec/alignment/edge_alignment.hpp"
#include "lcec/core/error.hpp"
#include "lcec/core/finite.hpp"
#include "lcec/core/se3.hpp"
#include "lcec/projection/layout.hpp"

namespace lcec {

/// A pose of T_camera_lidar and its uncertainty: the truth is taken to lie within
/// `rotation_deg` (geodesic angle) of the prior's rotation and with its camera centre within
/// `centre_m` (Euclidean) of the prior's camera centre. The defaults are the "no guess" prior
/// of a forward camera: the front-facing rotation, 15 deg, within 1.5 m of the cloud's origin.
struct MountingPrior {
  Isometry3<double> T_camera_lidar = front_facing_rotation<double>();
  double rotation_deg = 15.0;
  double centre_m = 1.5;
  /// Where the LiDAR sensor sits in the cloud's frame: zero for clouds in the LiDAR's own
  /// frame, its mounting position for clouds in a vehicle frame. The LiDAR edges are
  /// extracted from a view placed there, where the scan lines are the view's rows (from the
  /// cloud's origin of a vehicle frame the synthetic vehicle rig kept a quarter of its edge
  /// points and ended on the prior's boundary).
  Eigen::Vector3d lidar_origin = Eigen::Vector3d::Zero();

  /// Throws InvalidArgument naming the field for a non-finite, zero or negative uncertainty
  /// or a pose that is not a rigid transform.
  void validate() const {
    if (!(rotation_deg > 0) || !std::isfinite(rotation_deg) || rotation_deg > 90) {
      throw InvalidArgument("MountingPrior::rotation_deg must be finite and in (0, 90], got " + std::to_string(rotation_deg));
    }
    if (!(centre_m > 0) || !std::isfinite(centre_m) || centre_m > 50) {
      throw InvalidArgument("MountingPrior::centre_m must be finite and in (0, 50], got " + std::to_string(centre_m));
    }
    if (!all_finite(T_camera_lidar.matrix()) || !is_rotation(Eigen::Matrix3d(T_camera_lidar.linear()), 1e-6)) {
      throw InvalidArgument("MountingPrior::T_camera_lidar must be finite with a rotation part");
    }
    if (!all_finite(lidar_origin)) throw InvalidArgument("MountingPrior::lidar_origin must be finite");
  }

  Eigen::Vector3d camera_centre() const { return camera_centre_in_lidar(T_camera_lidar); }

  /// Geodesic angle (deg) and camera-centre distance (m) of T from the prior's pose.
  template <class Scalar>
  std::pair<double, double> distance(const Isometry3<Scalar>& T) const {
    const Isometry3<double> Td = T.template cast<double>();
    return {detail::rotation_angle_deg(T_camera_lidar.linear(), Td.linear()), (camera_centre_in_lidar(Td) - camera_centre()).norm()};
  }

  /// Empty when T lies strictly inside the prior, else why not (for a status reason). The
  /// searches cannot leave the prior by more than their step, so a result there is pinned to
  /// the boundary: the data prefer a pose the prior excludes.
  template <class Scalar>
  std::string boundary_reason(const Isometry3<Scalar>& T) const {
    const auto [angle, offset] = distance(T);
    // A small margin: a result that touches the bound (the LM's centre box) is on it.
    if (angle < rotation_deg * 0.98 && offset < centre_m * 0.98) return {};
    return "the result is " + std::to_string(angle) + " deg / " + std::to_string(offset) + " m from the prior's pose, at or beyond its bounds of " +
           std::to_string(rotation_deg) + " deg / " + std::to_string(centre_m) + " m";
  }
};

/// The coarse stage's search ranges sized by the prior: the rotation grid spans
/// +-rotation_deg about each axis (a cube holding the prior's ball of rotations), the
/// camera-centre grid +-centre_m about each axis and the LM's centre box the same cube, all
/// around the prior's camera centre; the rotation grid is scored at that centre and a third of
/// centre_m from it along each axis. Steps, taus and counts are kept from `options`.
inline EdgeAlignmentOptions edge_options_for(const MountingPrior& prior, EdgeAlignmentOptions options) {
  prior.validate();
  options.rotation_range_deg = prior.rotation_deg;
  options.translation_range_m = prior.centre_m;
  options.centre_box_m = prior.centre_m;
  options.rotation_centre_offset_m = prior.centre_m / 3;
  // Keep the grids within the options' step-count bound (range / step <= 50).
  options.rotation_step_deg = std::max(options.rotation_step_deg, prior.rotation_deg / 50.0);
  options.translation_step_m = std::max(options.translation_step_m, prior.centre_m / 50.0);
  return options;
}

}  // namespace lcec
