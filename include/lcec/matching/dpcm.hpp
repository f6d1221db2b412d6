#pragma once
/// \file
/// Dual-path correspondence matching, DPCM (Sect. III-B, Algorithm 1): per virtual view and
/// pathway — textural (LIP <-> camera grey) and spatial (LDP <-> camera depth, only with an
/// injected DepthEstimator) — segment the view, match its masks to the camera masks (C3M),
/// match corners with the cost of Eq. (6) over radius candidates from every nearby camera mask
/// (and Shi–Tomasi corners as an option), keep mutual minima, and trace each virtual corner to
/// the LiDAR point behind it. The output feeds `solve_scene_pose` (pose/multi_scene.hpp).
///
/// The camera side is prepared once per image (`prepare_camera_side`) and shared by all
/// views; views are matched in parallel and merged in view order, so results do not depend on
/// the thread count. The segmenter is called from several threads at once: it must be safe
/// to call concurrently through a const reference (the default GraphSegmenter is).

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <initializer_list>
#include <iterator>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include "lcec/core/camera.hpp"
#include "lcec/core/error.hpp"
#include "lcec/core/finite.hpp"
#include "lcec/core/image.hpp"
#include "lcec/core/point_traits.hpp"
#include "lcec/core/se3.hpp"
#include "lcec/detail/parallel.hpp"
#include "lcec/discriminator/scene_discriminator.hpp"
#include "lcec/matching/corner_matching.hpp"
#include "lcec/matching/mask_matching.hpp"
#include "lcec/pose/multi_scene.hpp"
#include "lcec/projection/densify.hpp"
#include "lcec/projection/ground.hpp"
#include "lcec/projection/virtual_camera.hpp"
#include "lcec/segmentation/concepts.hpp"
#include "lcec/segmentation/corners.hpp"
#include "lcec/segmentation/graph_segmenter.hpp"

namespace lcec {

/// Corner matching as measured best with the default classical segmenter on KITTI raw
/// (examples/dpcm_kitti.cpp, frames 0, 8, 16, 24): the neighbour-vertex term H and the patch
/// term of Eq. (6) only added noise there (at the true view: 17 % correct with the paper's
/// w = 1, beta_t = 0.5 against 60 % with both off; ARCHITECTURE.md "Measured choices" saw the same for the patch
/// term), and an 8 px radius with tracing within 3 px gave the most correct matches for views
/// within a few pixels of the truth. With segmenters that give the same objects in both
/// modalities (e.g. SAM), `CornerMatchOptions{}` is the paper's full cost.
inline CornerMatchOptions classical_corner_match_options() {
  CornerMatchOptions options;
  options.w = 0.0;
  options.beta_t = 0.0;
  options.search_radius_px = 8.0;
  options.trace_radius_px = 3.0;
  return options;
}

struct DpcmOptions {
  MaskMatchOptions masks{};
  CornerMatchOptions corners = classical_corner_match_options();
  /// Polygon corners of every mask, both sides. A tolerance of 1.5 px (finer than the
  /// discriminator's 3 px) samples the contours densely: 60 % correct vs 45 % at 3 px.
  CornerOptions corner_extraction{1.5};
  /// Also offer the Shi–Tomasi corners of the camera grey image as textural candidates: with
  /// classical masks they beat the camera polygon vertices (44 % vs 30 % correct, ARCHITECTURE.md "Measured choices").
  bool shi_tomasi_candidates = true;
  ShiTomasiOptions shi_tomasi{};
  RenderOptions render{};
  DensifyOptions densify{};
  /// Spatial pathway: render the depth views without the ground plane, or cars join the road
  /// through their tyres (ARCHITECTURE.md "Measured choices").
  bool remove_ground_for_depth = true;
  GroundOptions ground{};
  /// Views matched in parallel; 0 = hardware concurrency. Results are the same at any count.
  /// Except at 1, the segmenter and the camera model are called from several threads at once.
  int num_threads = 0;

  void validate() const {
    masks.validate();
    corners.validate();
    corner_extraction.validate();
    shi_tomasi.validate();
    render.validate();
    densify.validate();
    ground.validate();
    if (num_threads < 0) throw InvalidArgument("DpcmOptions::num_threads must be >= 0, got " + std::to_string(num_threads));
  }
};

/// The camera image of one pathway, segmented, with its corner features.
struct CameraSide {
  Pathway pathway = Pathway::textural;
  /// The image patches are cut from: grey in [0, 1] (textural) or normalised depth (spatial).
  Image<float> patch_image;
  std::vector<Mask> masks;
  /// Polygon vertices of every mask first, then the Shi–Tomasi corners (no neighbours; `mask`
  /// is the first camera mask holding the pixel, -1 for none).
  std::vector<CornerFeature> corners;
  int polygon_corners = 0;
};

/// One 3D–2D correspondence.
template <class Scalar>
struct Correspondence {
  Eigen::Matrix<Scalar, 3, 1> point_lidar = Eigen::Matrix<Scalar, 3, 1>::Zero();  ///< metres, LiDAR frame
  Eigen::Matrix<Scalar, 2, 1> pixel = Eigen::Matrix<Scalar, 2, 1>::Zero();        ///< camera corner, pixels
  Eigen::Vector2f virtual_pixel = Eigen::Vector2f::Zero();                         ///< its virtual corner, pixels
  Scalar depth = 0;       ///< camera-frame z of the point in its virtual view, metres
  double cost = 0;        ///< Eq. (6)
  int point_index = -1;   ///< index of the point in the cloud
  int view = -1;          ///< index into DpcmResult::views
  Pathway pathway = Pathway::textural;
};

/// What one virtual view gave.
template <class Scalar>
struct ViewMatches {
  Pathway pathway = Pathway::textural;
  Isometry3<Scalar> T_virtual_lidar = Isometry3<Scalar>::Identity();
  std::pair<Scalar, Scalar> depth_range{0, 0};  ///< of every point the view imaged
  int virtual_masks = 0, camera_masks = 0;
  std::vector<MaskPair> mask_pairs;
  double length_scale = 0;   ///< L(A) of Eq. (6), pixels
  int virtual_corners = 0;   ///< polygon vertices of the virtual masks
  int untraced_corners = 0;  ///< of those, with no LiDAR point within trace_radius_px in their mask
  int correspondences = 0;
  /// Why the view gave nothing (empty view, no masks, ...); empty otherwise.
  std::string note;
};

template <class Scalar>
struct DpcmResult {
  std::vector<Correspondence<Scalar>> correspondences;
  std::vector<ViewMatches<Scalar>> views;  ///< textural views first, then spatial views
  bool spatial_pathway = false;
  std::string note;  ///< e.g. that the spatial pathway is off

  /// The correspondences in the form `solve_scene_pose` takes (one view per DPCM view).
  SceneCorrespondences<Scalar> scene_correspondences() const {
    SceneCorrespondences<Scalar> scene;
    for (const auto& view : views) scene.view_depth_ranges.push_back(view.depth_range);
    for (const auto& c : correspondences) {
      scene.points_lidar.push_back(c.point_lidar);
      scene.pixels.push_back(c.pixel);
      scene.depths.push_back(c.depth);
      scene.views.push_back(c.view);
    }
    return scene;
  }
};

namespace detail {

inline std::vector<CornerFeature> polygon_corner_features(const std::vector<Mask>& masks, const Image<float>& patch_image,
                                                          const DpcmOptions& options) {
  std::vector<Corner> corners;
  for (std::size_t m = 0; m < masks.size(); ++m) {
    std::vector<Corner> of_mask = mask_corners(masks[m], static_cast<int>(m), options.corner_extraction);
    corners.insert(corners.end(), of_mask.begin(), of_mask.end());
  }
  return corner_features(corners, patch_image, options.corners.patch_size);
}

inline int first_mask_holding(const std::vector<Mask>& masks, int x, int y) {
  for (std::size_t m = 0; m < masks.size(); ++m) {
    if (masks[m].contains(x, y)) return static_cast<int>(m);
  }
  return -1;
}

/// Checks that a user's segmenter kept to the image: masks outside it would index pixels
/// that do not exist.
inline void check_masks_inside(const std::vector<Mask>& masks, int width, int height, const char* what) {
  for (std::size_t m = 0; m < masks.size(); ++m) {
    masks[m].validate(std::string(what) + " mask " + std::to_string(m));
    const BoxI& b = masks[m].box;
    if (b.empty()) continue;
    if (b.x < 0 || b.y < 0 || b.x + b.width > width || b.y + b.height > height) {
      throw InvalidArgument(std::string(what) + " mask " + std::to_string(m) + " (box " + std::to_string(b.x) + "," +
                            std::to_string(b.y) + " " + std::to_string(b.width) + "x" + std::to_string(b.height) +
                            ") leaves the " + std::to_string(width) + "x" + std::to_string(height) + " image");
    }
  }
}

}  // namespace detail

/// Segments one camera image of a pathway and extracts its corner features: `segmenter_input`
/// is what the segmenter sees (RGB or grey for the textural pathway, normalised depth for the
/// spatial one), `patch_image` (1 channel, same size) what the textural term compares.
/// Throws InvalidArgument for images of different sizes, bad options, or a segmenter mask that
/// is inconsistent or leaves the image.
/// The camera side of a pathway from masks already segmented (e.g. the scene
/// discriminator's, so the image is not segmented twice).
inline CameraSide camera_side_from_masks(Pathway pathway, std::vector<Mask> masks, const Image<float>& patch_image,
                                         const DpcmOptions& options = {}) {
  options.validate();
  if (patch_image.empty() || patch_image.channels() != 1) {
    throw InvalidArgument("camera_side_from_masks: the patch image must be non-empty with 1 channel");
  }
  CameraSide side;
  side.pathway = pathway;
  side.patch_image = patch_image;
  side.masks = std::move(masks);
  detail::check_masks_inside(side.masks, patch_image.width(), patch_image.height(), "the segmenter's camera");
  side.corners = detail::polygon_corner_features(side.masks, patch_image, options);
  side.polygon_corners = static_cast<int>(side.corners.size());
  if (pathway == Pathway::textural && options.shi_tomasi_candidates) {
    std::vector<Corner> extra;
    for (const Eigen::Vector2f& p : shi_tomasi_corners(patch_image, options.shi_tomasi)) {
      Corner c;
      c.point = p;
      c.mask = detail::first_mask_holding(side.masks, static_cast<int>(std::lround(p.x())), static_cast<int>(std::lround(p.y())));
      if (c.mask >= 0) c.box = side.masks[static_cast<std::size_t>(c.mask)].box;
      extra.push_back(std::move(c));
    }
    std::vector<CornerFeature> features = corner_features(extra, patch_image, options.corners.patch_size);
    side.corners.insert(side.corners.end(), features.begin(), features.end());
  }
  return side;
}

template <class Segmenter>
CameraSide prepare_camera_side(Pathway pathway, const Image<float>& segmenter_input, const Image<float>& patch_image,
                               const Segmenter& segmenter, const DpcmOptions& options = {}) {
  check_segmenter<Segmenter>();
  options.validate();
  if (segmenter_input.width() != patch_image.width() || segmenter_input.height() != patch_image.height() || patch_image.channels() != 1) {
    throw InvalidArgument("prepare_camera_side: the segmenter input is " + std::to_string(segmenter_input.width()) + "x" +
                          std::to_string(segmenter_input.height()) + " but the patch image is " + std::to_string(patch_image.width()) +
                          "x" + std::to_string(patch_image.height()) + "x" + std::to_string(patch_image.channels()) +
                          " (needs the same size, 1 channel)");
  }
  return camera_side_from_masks(pathway, segmenter(segmenter_input, pathway == Pathway::textural ? ImageKind::camera_rgb : ImageKind::camera_depth),
                                patch_image, options);
}

/// One virtual view of a pathway, segmented, with the corner features of its masks that trace
/// back to a LiDAR point. Matching needs nothing else, so it can be repeated (other options,
/// other camera images) without rendering or segmenting again.
template <class Scalar>
struct VirtualSide {
  Pathway pathway = Pathway::textural;
  Isometry3<Scalar> T_virtual_lidar = Isometry3<Scalar>::Identity();
  std::pair<Scalar, Scalar> depth_range{0, 0};  ///< of every point the view imaged
  std::vector<Mask> masks;
  /// Traced corners only (as seen in the view: not moved by any similarity).
  std::vector<CornerFeature> corners;
  std::vector<int> point_index;          ///< per corner, its LiDAR point (index into the cloud)
  std::vector<Eigen::Matrix<Scalar, 3, 1>> points_lidar;  ///< per corner, that point
  int polygon_corners = 0;   ///< polygon vertices of all masks, traced or not
  int untraced_corners = 0;  ///< of those, with no LiDAR point within trace_radius_px in their mask
  std::string note;          ///< why the view has no corner (empty view, no mask); empty otherwise
};

/// Renders and segments the virtual view at T_virtual_lidar (same intrinsics as `camera`)
/// for `pathway`, and traces every polygon vertex of its masks to the LiDAR point behind it
/// (trace_to_lidar_point inside the vertex's own mask, which keeps the foreground at
/// silhouettes, ARCHITECTURE.md "Measured choices"). A vertex with no point cannot give a correspondence, so it is
/// dropped here rather than allowed to take a camera corner from one that can. `exclude`
/// (optional, one entry per point) leaves points out of the rendering (the ground plane).
template <class Cloud, class Camera, class Segmenter>
VirtualSide<typename Camera::scalar> prepare_virtual_side(const Cloud& cloud, const Camera& camera, Pathway pathway,
                                                          const Isometry3<typename Camera::scalar>& T_virtual_lidar,
                                                          const Segmenter& segmenter, const DpcmOptions& options = {},
                                                          const std::vector<char>* exclude = nullptr) {
  using S = typename Camera::scalar;
  check_segmenter<Segmenter>();
  VirtualSide<S> side;
  side.pathway = pathway;
  side.T_virtual_lidar = T_virtual_lidar;
  Renderer<S> renderer;
  const VirtualView<S>& view = exclude != nullptr ? renderer.render(cloud, camera, T_virtual_lidar, options.render, *exclude)
                                                  : renderer.render(cloud, camera, T_virtual_lidar, options.render);
  side.depth_range = {view.depth_min, view.depth_max};
  if (view.pixels_filled == 0) {
    side.note = "the view images no point";
    return side;
  }
  const Image<float> intensity = densify_intensity(view, options.densify);
  const Image<float> depth = densify_depth(view, options.densify);
  const ImageKind kind = pathway == Pathway::textural ? ImageKind::lidar_intensity : ImageKind::lidar_depth;
  side.masks = segmenter(detail::lidar_segmenter_input(intensity, depth, kind, segmenter_channels(segmenter, kind)), kind);
  detail::check_masks_inside(side.masks, camera.width(), camera.height(), "the segmenter's virtual-view");
  if (side.masks.empty()) {
    side.note = "the segmenter found no mask in the view";
    return side;
  }
  // Patches from the pathway's own modality: LIP for the textural pathway, depth for the
  // spatial one (patch normalisation makes the depth's unit irrelevant).
  std::vector<CornerFeature> all = detail::polygon_corner_features(side.masks, pathway == Pathway::textural ? intensity : depth, options);
  side.polygon_corners = static_cast<int>(all.size());
  for (CornerFeature& feature : all) {
    const Mask& mask = side.masks[static_cast<std::size_t>(feature.corner.mask)];
    const int point = trace_to_lidar_point(view.index, feature.corner.point, options.corners.trace_radius_px, &mask);
    if (point < 0) {
      ++side.untraced_corners;
      continue;
    }
    side.point_index.push_back(point);
    side.points_lidar.push_back(point_xyz<S>(*std::next(std::begin(cloud), point)));
    side.corners.push_back(std::move(feature));
  }
  return side;
}

/// Matches a virtual side against the camera side of the same pathway: masks (C3M), then
/// corners (Eq. 6) with mutual minima; appends the correspondences to `out` with `view_id`.
template <class Scalar>
ViewMatches<Scalar> match_sides(const VirtualSide<Scalar>& virtual_side, const CameraSide& camera_side, const DpcmOptions& options,
                                int view_id, std::vector<Correspondence<Scalar>>& out) {
  if (virtual_side.pathway != camera_side.pathway) {
    throw InvalidArgument(std::string("match_sides: the virtual side is ") + to_string(virtual_side.pathway) + " but the camera side is " +
                          to_string(camera_side.pathway));
  }
  ViewMatches<Scalar> result;
  result.pathway = virtual_side.pathway;
  result.T_virtual_lidar = virtual_side.T_virtual_lidar;
  result.depth_range = virtual_side.depth_range;
  result.virtual_masks = static_cast<int>(virtual_side.masks.size());
  result.camera_masks = static_cast<int>(camera_side.masks.size());
  result.virtual_corners = virtual_side.polygon_corners;
  result.untraced_corners = virtual_side.untraced_corners;
  result.note = virtual_side.note;
  if (virtual_side.masks.empty()) return result;

  const std::vector<Mask>& virtual_masks = virtual_side.masks;
  result.mask_pairs = match_masks(virtual_masks, camera_side.masks, options.masks);
  result.length_scale = mean_matched_perimeter(result.mask_pairs, virtual_masks, camera_side.masks);
  if (!(result.length_scale > 0)) {
    // No mask pair: L(A) falls back to the mean perimeter of all masks of both sides, so
    // that the proximity term keeps a sensible width.
    double sum = 0;
    int n = 0;
    for (const std::vector<Mask>* set : std::initializer_list<const std::vector<Mask>*>{&virtual_masks, &camera_side.masks}) {
      for (const Mask& m : *set) {
        const std::vector<Eigen::Vector2i> contour = outer_contour(m);
        if (contour.empty()) continue;
        sum += perimeter(contour);
        ++n;
      }
    }
    result.length_scale = n > 0 ? sum / n : 1.0;
  }

  std::vector<int> camera_mask_of(virtual_masks.size(), -1);
  std::vector<const Similarity2d*> similarity_of(virtual_masks.size(), nullptr);
  for (const MaskPair& pair : result.mask_pairs) {
    camera_mask_of[static_cast<std::size_t>(pair.virtual_mask)] = pair.camera_mask;
    similarity_of[static_cast<std::size_t>(pair.virtual_mask)] = &pair.similarity;
  }
  std::vector<CornerFeature> moved = virtual_side.corners;
  if (options.masks.move_virtual_corners) {
    for (CornerFeature& feature : moved) {
      const Similarity2d* by = similarity_of[static_cast<std::size_t>(feature.corner.mask)];
      if (by == nullptr) continue;
      // Eq. (5): c_hat = s R^A c + t^A, for the corner and its neighbour vertices alike.
      const auto move = [by](const Eigen::Vector2f& p) -> Eigen::Vector2f { return by->apply(p.cast<double>()).cast<float>(); };
      feature.corner.point = move(feature.corner.point);
      for (Eigen::Vector2f& e : feature.corner.neighbours) e = move(e);
    }
  }

  const std::vector<MatchPair> matches = match_corners(moved, camera_side.corners, result.length_scale, options.corners, &camera_mask_of);
  for (const MatchPair& match : matches) {
    const auto row = static_cast<std::size_t>(match.row);
    Correspondence<Scalar> c;
    c.point_index = virtual_side.point_index[row];
    c.point_lidar = virtual_side.points_lidar[row];
    c.depth = (virtual_side.T_virtual_lidar * c.point_lidar).z();
    c.pixel = camera_side.corners[static_cast<std::size_t>(match.col)].corner.point.template cast<Scalar>();
    c.virtual_pixel = virtual_side.corners[row].corner.point;
    c.cost = match.cost;
    c.view = view_id;
    c.pathway = virtual_side.pathway;
    out.push_back(c);
  }
  result.correspondences = static_cast<int>(matches.size());
  if (matches.empty() && result.note.empty()) result.note = "no corner pair passed the mutual-minimum test";
  return result;
}

/// prepare_virtual_side + match_sides for one view.
template <class Cloud, class Camera, class Segmenter>
ViewMatches<typename Camera::scalar> match_view(const Cloud& cloud, const Camera& camera,
                                               const Isometry3<typename Camera::scalar>& T_virtual_lidar, const CameraSide& camera_side,
                                               const Segmenter& segmenter, const DpcmOptions& options, int view_id,
                                               std::vector<Correspondence<typename Camera::scalar>>& out,
                                               const std::vector<char>* exclude = nullptr) {
  return match_sides(prepare_virtual_side(cloud, camera, camera_side.pathway, T_virtual_lidar, segmenter, options, exclude), camera_side,
                     options, view_id, out);
}

/// DPCM on one scene: the textural pathway at every pose of `intensity_views`, the spatial
/// pathway at every pose of `depth_views` when a DepthEstimator is given (with
/// NoDepthEstimator it is off, and `note` says so). Poses are T_virtual_lidar, e.g. from the
/// scene discriminator or placed around a registered estimate.
/// Throws InvalidArgument for an empty or non-finite cloud, an image that is not the camera's
/// size, a depth map of the wrong size, a bad mask from the segmenter, or bad options.
/// `segmenter` and `camera` are called from `options.num_threads` threads at once, so must be
/// safe to call concurrently (from the calling thread only when num_threads = 1);
/// `depth_estimator` is called once, from the calling thread.
template <class Cloud, class Camera, class Segmenter = GraphSegmenter, class DepthEstimator = NoDepthEstimator>
DpcmResult<typename Camera::scalar> dual_path_matching(const Cloud& cloud, const Image<Rgb8>& image, const Camera& camera,
                                                       const std::vector<Isometry3<typename Camera::scalar>>& intensity_views,
                                                       const std::vector<Isometry3<typename Camera::scalar>>& depth_views,
                                                       const Segmenter& segmenter = {}, const DepthEstimator& depth_estimator = {},
                                                       const DpcmOptions& options = {}) {
  check_camera_model<Camera>();
  check_segmenter<Segmenter>();
  check_depth_estimator<DepthEstimator>();
  options.validate();
  using S = typename Camera::scalar;
  detail::check_image_size(image, camera, "dual_path_matching");
  if (std::begin(cloud) == std::end(cloud)) throw InvalidArgument("dual_path_matching: the cloud is empty");
  std::size_t point = 0;
  for (const auto& p : cloud) {
    if (!all_finite(point_xyz<S>(p))) {
      throw InvalidArgument("dual_path_matching: cloud point " + std::to_string(point) + " has a non-finite coordinate");
    }
    ++point;
  }

  DpcmResult<S> result;
  std::vector<CameraSide> sides;
  std::vector<std::pair<std::size_t, Isometry3<S>>> jobs;  // (side, pose)
  const Image<float> grey = to_grey(image);
  sides.push_back(prepare_camera_side(Pathway::textural, segmenter_channels(segmenter, ImageKind::camera_rgb) == 1 ? grey : to_float(image),
                                      grey, segmenter, options));
  for (const auto& pose : intensity_views) jobs.emplace_back(0, pose);

  std::vector<char> ground_points;
  const bool estimates_depth = gives_depth(depth_estimator);
  if constexpr (!std::is_same_v<DepthEstimator, NoDepthEstimator>) {
    if (estimates_depth) {
      const Image<float> estimated = detail::estimate_depth(depth_estimator, image, "dual_path_matching");
      const Image<float> normalised = detail::normalise_depth_map(estimated);
      sides.push_back(prepare_camera_side(Pathway::spatial, normalised, normalised, segmenter, options));
      for (const auto& pose : depth_views) jobs.emplace_back(1, pose);
      result.spatial_pathway = true;
      if (options.remove_ground_for_depth && !depth_views.empty()) {
        GroundPlane<double> ground = fit_ground_plane(cloud, options.ground);
        if (ground.ok()) ground_points = std::move(ground.inlier_mask);
      }
    }
  }
  if (!estimates_depth) result.note = "no depth estimator: the spatial pathway (LDP <-> camera depth) is off";

  std::vector<ViewMatches<S>> views(jobs.size());
  std::vector<std::vector<Correspondence<S>>> found(jobs.size());
  detail::parallel_for(jobs.size(), options.num_threads, [&](std::size_t k) {
    const CameraSide& side = sides[jobs[k].first];
    const std::vector<char>* exclude = side.pathway == Pathway::spatial && !ground_points.empty() ? &ground_points : nullptr;
    views[k] = match_view(cloud, camera, jobs[k].second, side, segmenter, options, static_cast<int>(k), found[k], exclude);
  });
  result.views = std::move(views);
  for (auto& list : found) result.correspondences.insert(result.correspondences.end(), list.begin(), list.end());
  return result;
}

}  // namespace lcec
