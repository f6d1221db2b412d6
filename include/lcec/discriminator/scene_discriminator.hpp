#pragma once
/// \file
/// The scene discriminator (Sect. III-A): segment the camera image, the camera depth (when a
/// DepthEstimator is given), and the LiDAR intensity and depth projections LIP_0 / LDP_0 of
/// the first virtual camera; measure each one's feature density (Eq. 2); derive how many
/// virtual cameras each pathway needs (Eq. 4, or another count strategy) and place them.

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <utility>
#include <vector>

#include "lcec/core/camera.hpp"
#include "lcec/core/error.hpp"
#include "lcec/core/image.hpp"
#include "lcec/core/point_traits.hpp"
#include "lcec/core/se3.hpp"
#include "lcec/discriminator/feature_density.hpp"
#include "lcec/projection/densify.hpp"
#include "lcec/projection/ground.hpp"
#include "lcec/projection/layout.hpp"
#include "lcec/projection/virtual_camera.hpp"
#include "lcec/segmentation/concepts.hpp"
#include "lcec/segmentation/corners.hpp"
#include "lcec/segmentation/graph_segmenter.hpp"

namespace lcec {

struct DiscriminatorOptions {
  ViewCountOptions counts{};
  /// Radius of the placement sphere (metres).
  double radius = 0.3;
  CornerOptions corners{};
  RenderOptions render{};
  DensifyOptions densify{};
  /// Remove the ground (RANSAC plane) before rendering the depth view, or cars join the
  /// road through their tyres (ARCHITECTURE.md "Measured choices").
  bool remove_ground_for_depth = true;
  GroundOptions ground{};

  void validate() const {
    counts.validate();
    if (!(radius > 0) || !std::isfinite(radius)) throw InvalidArgument("DiscriminatorOptions::radius must be finite and > 0");
    corners.validate();
    render.validate();
    densify.validate();
    ground.validate();
  }
};

/// Masks of one image and the corner count of each (Eq. 2's m_i).
struct SegmentedImage {
  std::vector<Mask> masks;
  std::vector<int> corner_counts;
};

template <class Scalar>
struct SceneDiscrimination {
  FeatureDensity<Scalar> camera_rgb, camera_depth, lidar_intensity, lidar_depth;
  SegmentedImage camera_rgb_segments, camera_depth_segments, lidar_intensity_segments, lidar_depth_segments;
  /// The depth estimator's map normalised to [0, 1] (what camera_depth_segments segmented);
  /// empty without a DepthEstimator. Kept so that later stages need not run the estimator again.
  Image<float> camera_depth_map;
  /// Virtual cameras per pathway (n_I, n_D) and their poses T_virtual_lidar.
  int n_intensity = 0, n_depth = 0;
  std::vector<Isometry3<Scalar>> intensity_views, depth_views;
  /// False without a DepthEstimator: the spatial pathway is off (`note` says so).
  bool depth_pathway = false;
  std::string note;
};

namespace detail {

template <class Segmenter>
SegmentedImage segment_with_corners(const Segmenter& segmenter, const Image<float>& image, ImageKind kind, const CornerOptions& options) {
  SegmentedImage out;
  out.masks = segmenter(image, kind);
  for (std::size_t i = 0; i < out.masks.size(); ++i) {
    out.masks[i].validate("the segmenter's mask " + std::to_string(i));
    out.corner_counts.push_back(static_cast<int>(mask_corners(out.masks[i], static_cast<int>(i), options).size()));
  }
  return out;
}

/// [LIP, inverse depth] (2 channels) or the view's own modality (1 channel) for a segmenter,
/// from densified images; inverse depth is normalised to [0, 1] over the view, 0 where empty.
inline Image<float> lidar_segmenter_input(const Image<float>& intensity, const Image<float>& depth, ImageKind kind, int channels) {
  float inv_lo = std::numeric_limits<float>::infinity(), inv_hi = 0;
  for (std::size_t i = 0; i < depth.size(); ++i) {
    const float d = depth.data()[i];
    if (!(d > 0)) continue;
    inv_lo = std::min(inv_lo, 1.0f / d);
    inv_hi = std::max(inv_hi, 1.0f / d);
  }
  const float inv_range = inv_hi > inv_lo ? inv_hi - inv_lo : 1.0f;
  const auto inverse_depth = [&](std::size_t i) {
    const float d = depth.data()[i];
    return d > 0 ? (1.0f / d - inv_lo) / inv_range : 0.0f;
  };
  Image<float> out(depth.width(), depth.height(), channels == 2 ? 2 : 1);
  for (std::size_t i = 0; i < depth.size(); ++i) {
    if (channels == 2) {
      out.data()[2 * i] = intensity.data()[i];
      out.data()[2 * i + 1] = inverse_depth(i);
    } else {
      out.data()[i] = kind == ImageKind::lidar_intensity ? intensity.data()[i] : inverse_depth(i);
    }
  }
  return out;
}

/// A relative depth map normalised to [0, 1] over its finite values (non-finite -> 0).
inline Image<float> normalise_depth_map(const Image<float>& depth) {
  float lo = std::numeric_limits<float>::infinity(), hi = -std::numeric_limits<float>::infinity();
  for (std::size_t i = 0; i < depth.size(); ++i) {
    const float d = depth.data()[i];
    if (!std::isfinite(d)) continue;
    lo = std::min(lo, d);
    hi = std::max(hi, d);
  }
  Image<float> out(depth.width(), depth.height(), 1);
  const float range = hi > lo ? hi - lo : 1.0f;
  for (std::size_t i = 0; i < depth.size(); ++i) {
    const float d = depth.data()[i];
    out.data()[i] = std::isfinite(d) ? (d - lo) / range : 0.0f;
  }
  return out;
}

/// Throws InvalidArgument naming `caller` when `image` is not the camera's size.
template <class Camera>
void check_image_size(const Image<Rgb8>& image, const Camera& camera, const char* caller) {
  if (image.width() != camera.width() || image.height() != camera.height()) {
    throw InvalidArgument(std::string(caller) + ": image is " + std::to_string(image.width()) + "x" + std::to_string(image.height()) +
                          " but the camera is " + std::to_string(camera.width()) + "x" + std::to_string(camera.height()));
  }
}

/// The depth estimator's answer for `image`, checked to be one channel of the image's size.
template <class DepthEstimator>
Image<float> estimate_depth(const DepthEstimator& depth_estimator, const Image<Rgb8>& image, const char* caller) {
  Image<float> estimated = depth_estimator(image);
  if (estimated.width() != image.width() || estimated.height() != image.height() || estimated.channels() != 1) {
    throw InvalidArgument(std::string(caller) + ": the depth estimator returned a " + std::to_string(estimated.width()) + "x" +
                          std::to_string(estimated.height()) + "x" + std::to_string(estimated.channels()) + " image, expected " +
                          std::to_string(image.width()) + "x" + std::to_string(image.height()) + "x1");
  }
  return estimated;
}

template <class Scalar>
std::vector<Isometry3<Scalar>> place_views(int n, const Isometry3<Scalar>& T_center_lidar, const DiscriminatorOptions& options) {
  if (options.counts.strategy == ViewCountStrategy::fov_ratio) return yawed_views(n, T_center_lidar);
  return virtual_camera_poses(n, T_center_lidar, static_cast<Scalar>(options.radius));
}

}  // namespace detail

/// Runs the discriminator on one scene. `T_initial_camera_lidar` (optional) centres the
/// virtual cameras on an initial guess instead of the front-facing LiDAR-origin pose.
/// Throws InvalidArgument for bad input (empty or NaN cloud, image size not the camera's,
/// a segmenter mask whose bits disagree with its box, a depth map of the wrong size).
template <class Cloud, class Camera, class Segmenter = GraphSegmenter, class DepthEstimator = NoDepthEstimator>
SceneDiscrimination<typename Camera::scalar> scene_discriminator(const Cloud& cloud, const Image<Rgb8>& image, const Camera& camera,
                                                                 const Segmenter& segmenter = {}, const DepthEstimator& depth_estimator = {},
                                                                 const DiscriminatorOptions& options = {},
                                                                 const Isometry3<typename Camera::scalar>* T_initial_camera_lidar = nullptr) {
  check_camera_model<Camera>();
  check_segmenter<Segmenter>();
  check_depth_estimator<DepthEstimator>();
  options.validate();
  using S = typename Camera::scalar;
  detail::check_image_size(image, camera, "scene_discriminator");
  SceneDiscrimination<S> result;

  // Camera side.
  const Image<float> rgb = segmenter_channels(segmenter, ImageKind::camera_rgb) == 1 ? to_grey(image) : to_float(image);
  result.camera_rgb_segments = detail::segment_with_corners(segmenter, rgb, ImageKind::camera_rgb, options.corners);
  result.camera_rgb = feature_density<S>(result.camera_rgb_segments.masks, result.camera_rgb_segments.corner_counts);
  const bool estimates_depth = gives_depth(depth_estimator);
  if constexpr (!std::is_same_v<DepthEstimator, NoDepthEstimator>) {
    if (estimates_depth) {
      result.camera_depth_map = detail::normalise_depth_map(detail::estimate_depth(depth_estimator, image, "scene_discriminator"));
      result.camera_depth_segments = detail::segment_with_corners(segmenter, result.camera_depth_map, ImageKind::camera_depth, options.corners);
      result.camera_depth = feature_density<S>(result.camera_depth_segments.masks, result.camera_depth_segments.corner_counts);
      result.depth_pathway = true;
    }
  }
  if (!estimates_depth) result.note = "no depth estimator: the spatial pathway (LDP <-> camera depth) is off";

  // LiDAR side: LIP_0 and LDP_0 of the first virtual camera.
  const Isometry3<S> T_center = T_initial_camera_lidar != nullptr ? *T_initial_camera_lidar : front_facing_rotation<S>();
  const VirtualView<S> view = render(cloud, camera, T_center, options.render);
  const Image<float> lip = densify_intensity(view, options.densify);
  const Image<float> depth = densify_depth(view, options.densify);
  result.lidar_intensity_segments = detail::segment_with_corners(
      segmenter, detail::lidar_segmenter_input(lip, depth, ImageKind::lidar_intensity, segmenter_channels(segmenter, ImageKind::lidar_intensity)),
      ImageKind::lidar_intensity, options.corners);
  result.lidar_intensity = feature_density<S>(result.lidar_intensity_segments.masks, result.lidar_intensity_segments.corner_counts);

  ViewCountInputs inputs;
  inputs.lidar_fov_deg = estimate_lidar_horizontal_fov_deg(cloud);
  inputs.camera_fov_deg = camera_horizontal_fov_deg(camera);
  inputs.initial_translation_norm = T_initial_camera_lidar != nullptr ? static_cast<double>(T_initial_camera_lidar->translation().norm()) : 0.0;
  inputs.rho_camera = static_cast<double>(result.camera_rgb.rho);
  inputs.rho_virtual = static_cast<double>(result.lidar_intensity.rho);
  result.n_intensity = view_count(options.counts, inputs);
  result.intensity_views = detail::place_views(result.n_intensity, T_center, options);

  if (result.depth_pathway) {
    VirtualView<S> depth_view;
    if (options.remove_ground_for_depth) {
      const GroundPlane<double> ground = fit_ground_plane(cloud, options.ground);
      std::vector<PointXYZI> above;
      std::size_t i = 0;
      for (const auto& p : cloud) {
        if (!ground.ok() || !ground.inlier_mask[i]) {
          const Eigen::Vector3f xyz = point_xyz<float>(p);
          above.push_back(PointXYZI{xyz.x(), xyz.y(), xyz.z(), point_intensity<float>(p)});
        }
        ++i;
      }
      depth_view = render(above, camera, T_center, options.render);
    } else {
      depth_view = view;
    }
    const Image<float> ground_free_depth = densify_depth(depth_view, options.densify);
    const Image<float> ground_free_lip = densify_intensity(depth_view, options.densify);
    result.lidar_depth_segments = detail::segment_with_corners(
        segmenter,
        detail::lidar_segmenter_input(ground_free_lip, ground_free_depth, ImageKind::lidar_depth,
                                      segmenter_channels(segmenter, ImageKind::lidar_depth)),
        ImageKind::lidar_depth, options.corners);
    result.lidar_depth = feature_density<S>(result.lidar_depth_segments.masks, result.lidar_depth_segments.corner_counts);
    inputs.rho_camera = static_cast<double>(result.camera_depth.rho);
    inputs.rho_virtual = static_cast<double>(result.lidar_depth.rho);
    result.n_depth = view_count(options.counts, inputs);
    result.depth_views = detail::place_views(result.n_depth, T_center, options);
  }
  return result;
}

}  // namespace lcec
