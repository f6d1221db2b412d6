#pragma once
/// \file
/// Dense edge alignment, the coarse stage (ARCHITECTURE.md "Dense edge alignment"; not in the
/// paper): LiDAR depth-discontinuity points of every scene against the distance transforms
/// of the camera images' Canny edges, searched globally with multiple hypotheses, then
/// refined by Levenberg–Marquardt with a shrinking truncation.
///
///  - Cost at a pose T_camera_lidar: the mean over all edge points of all frames of
///    min(DT_b(pi(T p)), tau), b the point's orientation bin. A point that falls outside the
///    image or behind the camera costs its frame's *neutral* value, the mean of min(DT_b, tau)
///    over the image: charging tau instead rewards poses that push points out of view (one
///    prototype run drifted 2.9 m backwards).
///  - Search: (1) a rotation grid around the start (left rotations keep the camera centre),
///    scored at a coarse pyramid level with a wide tau, optionally with far points only
///    (where translation barely matters); (2) the best rotations, suppressed to differ by more
///    than a separation, each with a camera-centre grid, keeping the best few per rotation;
///    (3) each hypothesis refined by LM on the truncated squared residual with tau shrinking
///    20 -> 10 -> 5 -> 3 px, steps capped, the camera centre boxed around the start's;
///    (4) the hypothesis of lowest cost at the selection tau wins.
///  - Every grid cell and hypothesis is independent: they run in parallel and are merged in
///    index order, so the result is the same at any thread count. Grid cells are scored in
///    batches of 32 poses, frame by frame and point by point (detail::edge_costs), so each
///    frame's distance fields stay in cache; each cell's sum is added in the one-pose order.
///  - `EdgeAlignmentTerm` is the same residual for `refine_pose` (pose/gauss_newton.hpp), so
///    the joint refinement can add dense edge terms to the reprojection terms.

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <iterator>
#include <limits>
#include <string>
#include <utility>
#include <vector>

#include "lcec/alignment/distance_transform.hpp"
#include "lcec/alignment/image_edges.hpp"
#include "lcec/alignment/lidar_edges.hpp"
#include "lcec/core/camera.hpp"
#include "lcec/core/error.hpp"
#include "lcec/core/finite.hpp"
#include "lcec/core/image.hpp"
#include "lcec/core/se3.hpp"
#include "lcec/detail/parallel.hpp"
#include "lcec/projection/layout.hpp"

namespace lcec {

namespace detail {

/// Distances are histogrammed up to this for the neutral value, so no tau may exceed it.
inline constexpr double kNeutralMaxPx = 64.0;

/// Texture edges (hedges, trees, gravel) fill a plain Canny map and move the cost's minimum
/// off the truth (ARCHITECTURE.md "Measured choices"). A 5x5 median before Canny removes much of that texture.
inline CannyOptions alignment_canny_defaults() {
  CannyOptions options;
  options.median_size = 5;
  return options;
}

/// Only LiDAR edge points on locally straight runs (linearity >= 0.95): vegetation gives
/// scattered, non-collinear depth jumps. With both filters the truth became the minimum on
/// KITTI-360 (examples/align_edges.cpp); the plain objective prefers a pose 15 deg off there.
/// At least 40 points a frame are kept (the most linear), or a 32-beam nuScenes frame keeps
/// none of its ~66; 40 changes nothing on KITTI raw or KITTI-360 (60 broke KITTI-360).
inline LidarEdgeOptions alignment_lidar_edge_defaults() {
  LidarEdgeOptions options;
  // Horizontal edges too (column jumps): with row jumps only, the rotation about the optical
  // axis was the worst-determined axis everywhere (roll 0.13 of 0.16 deg on KITTI raw, a
  // 0.3 deg roll bias on the synthetic street). With them the 10-scene calibrations went:
  // KITTI raw 0.163 deg / 0.029 m -> 0.156 / 0.022, KITTI-360 0.089 / 0.094 -> 0.237 / 0.045,
  // synthetic street 0.291 / 0.051 -> 0.043 / 0.008 (bench_calibrator).
  options.jumps.vertical_jumps = true;
  options.min_linearity = 0.95;
  options.min_points = 40;
  return options;
}

}  // namespace detail

struct EdgeAlignmentOptions {
  CannyOptions canny = detail::alignment_canny_defaults();
  int levels = 2;  ///< image pyramid levels: 1, 1/2 (a third, 1/4, only if a grid is scored there)
  /// The image is halved this many times before the first level (0..4): level L is then at
  /// 1 / 2^(first_level + L) of full resolution (distances still in full-resolution pixels).
  /// The miscalibration monitor works at half resolution (1): a quarter of the image work.
  int first_level = 0;
  LidarEdgeOptions lidar = detail::alignment_lidar_edge_defaults();

  // (1) rotation grid. Scored at half resolution with tau = 10 px: with the first design's
  // 1/4 and 40 px, a rotation 10 deg off scored lower than the truth on KITTI-360 (the wide tau lets
  // points far from any true edge count through texture); at tau 10 the best grid rotation
  // was within 2.5 deg of the truth.
  double rotation_range_deg = 10.0;  ///< +- this about each camera axis
  double rotation_step_deg = 2.0;
  int rotation_level = 1;            ///< pyramid level the grid is scored at
  double rotation_tau_px = 10.0;
  /// When > 0, the rotation grid is scored with the points beyond this range only (at least
  /// `far_min_points` of them, else the farthest that many): translation barely moves them.
  double far_range_m = 0.0;
  int far_min_points = 100;
  int keep_rotations = 10;
  double rotation_separation_deg = 1.5;
  /// When > 0, the grid is scored again at this wider tau and its best rotation_wide_keep
  /// rotations (distinct from the first ones) are kept too. The grid is scored at the start's
  /// camera centre: with it 1 m off, tau 10 ranks rotations that trade yaw for the centre's
  /// error first, and tau 20 forgives the near points' misfit. Alone, tau 20 moved KITTI raw
  /// frames 0:5 from 10 deg / 1 m starts to a worse minimum (median 0.247 deg / 0.041 m against
  /// 0.116 / 0.027); as a second set it kept those medians and took the rear rig from 10 deg /
  /// 1 m starts from 7/10 to 9/10 (the tenth fails from the truth too). 3 rotations did that
  /// as well as 10, for +10-20 % of the coarse stage's time instead of +60-80 %.
  double rotation_wide_tau_px = 20.0;
  int rotation_wide_keep = 3;
  /// When > 0, the rotation grid is scored at the start's camera centre and at the six
  /// centres this far from it along the cloud's axes, and each rotation keeps its lowest
  /// cost. At one centre the grid ranks rotations that trade for the centre's error: on
  /// KITTI-360 (camera 0.86 m from the cloud's origin, ~100 edge points a frame) every
  /// rotation kept from the no-guess start was 11-17 deg off and the result 12 deg off. The
  /// Calibrator sets it to a third of the prior's centre_m (edge_options_for); 0: the start's
  /// centre only.
  double rotation_centre_offset_m = 0.0;

  // (2) camera-centre grid per kept rotation
  double translation_range_m = 1.0;
  double translation_step_m = 0.25;
  int translation_level = 1;
  double translation_tau_px = 10.0;
  // 4, not 2: the camera-centre grid ranks cells poorly when near points dominate (the
  // synthetic vehicle rig from 5 deg / 0.5 m starts: 7/10 with 2, 9/10 with 4; KITTI raw
  // frames 0-4 stayed 10/10 at 5 deg / 0.5 m and 10 deg / 1 m).
  int keep_per_rotation = 4;

  // (3) refinement
  std::vector<double> tau_schedule_px{20.0, 10.0, 5.0, 3.0};
  /// The schedule's taus are pixels of a camera with this focal length (KITTI's, where they
  /// were chosen): for a pinhole camera with a shorter one, refine_edge_alignment scales them
  /// by its focal length / this (schedule_scale), so that each tau is the same angle. At the
  /// pixel taus a wide tau of a short focal length let edges degrees away pull: a 190 deg
  /// fisheye's 318 px view went from the truth to 2.8 deg of roll (street 4), a rear camera at
  /// 546 px to 2.6 deg (street 4). Longer focal lengths keep the pixel taus (not measured:
  /// the shared sets with one have single frames, which fail either way). 0: pixels as given.
  double schedule_focal_px = 721.5377;
  int iterations_per_tau = 30;
  double max_step_deg = 2.0;
  double max_step_m = 0.2;
  double centre_box_m = 1.2;  ///< camera centre within +- this (per axis) of the start's

  // (4) selection
  double selection_tau_px = 3.0;

  /// The heading lattice of the LiDAR edge view (levelled_edge_view) the Calibrator extracts
  /// edges from, degrees; 0 = the guess's own heading. 22.5: the usual mountings (forward,
  /// sideways, backwards) lie on the lattice, guesses within 11.25 deg of one give the same
  /// edges, and the 150 px view margin about covers a camera that far from its view at
  /// KITTI's focal length. (With 20, a camera looking sideways sat half-way between the 80
  /// and 100 deg views, and 5 deg starts picked either: 4/5 and 2/5 from 5 and 10 deg.)
  double view_heading_step_deg = 22.5;

  /// false: no grids, only the refinement from the start (a local alignment).
  bool global_search = true;
  /// 0: exact distance transforms. > 0: every distance field is min(DT, this), full-resolution
  /// pixels, computed several times faster (oriented_distance_transforms' max_distance). It
  /// must be >= largest_tau_px() + 2 pixels of the coarsest level (validate() checks): where
  /// the cap changes a bilinear sample, the sample is then beyond every tau both ways, so
  /// costs, gradients, neutral values and alignments are exactly those of the exact DTs.
  double distance_cap_px = 0.0;
  /// 0 = hardware concurrency. Except at 1, the camera model is called from several threads
  /// at once (prepare_edge_frames, align_edges); at 1 only from the calling thread.
  int num_threads = 0;

  /// The largest tau the alignment evaluates with these options (the grids' only with global_search).
  double largest_tau_px() const {
    double largest = selection_tau_px;
    for (const double tau : tau_schedule_px) largest = std::max(largest, tau);
    if (global_search) largest = std::max({largest, rotation_tau_px, rotation_wide_tau_px, translation_tau_px});
    return largest;
  }
  /// The factor refine_edge_alignment applies to tau_schedule_px for `camera`: min(1, f /
  /// schedule_focal_px), f = sqrt(fx fy); 1 when schedule_focal_px is 0 or the camera is not
  /// a PinholeCamera.
  template <class Camera>
  double schedule_scale(const Camera& camera) const {
    if constexpr (detail::is_pinhole_camera<Camera>::value) {
      if (schedule_focal_px > 0) {
        const double focal = std::sqrt(static_cast<double>(camera.fx()) * static_cast<double>(camera.fy()));
        return std::min(1.0, focal / schedule_focal_px);
      }
    }
    (void)camera;
    return 1.0;
  }
  /// The scale of the coarsest pyramid level (full-resolution pixels per level pixel).
  double coarsest_scale() const { return std::ldexp(1.0, first_level + levels - 1); }

  void validate() const {
    canny.validate();
    lidar.validate();
    const auto positive = [](double v, const char* name) {
      if (!(v > 0) || !std::isfinite(v)) throw InvalidArgument(std::string("EdgeAlignmentOptions::") + name + " must be finite and > 0");
    };
    const auto non_negative = [](double v, const char* name) {
      if (!(v >= 0) || !std::isfinite(v)) throw InvalidArgument(std::string("EdgeAlignmentOptions::") + name + " must be finite and >= 0");
    };
    if (levels < 1 || levels > 6) throw InvalidArgument("EdgeAlignmentOptions::levels must be in [1, 6], got " + std::to_string(levels));
    if (first_level < 0 || first_level > 4) throw InvalidArgument("EdgeAlignmentOptions::first_level must be in [0, 4], got " + std::to_string(first_level));
    non_negative(rotation_range_deg, "rotation_range_deg");
    positive(rotation_step_deg, "rotation_step_deg");
    positive(rotation_tau_px, "rotation_tau_px");
    non_negative(far_range_m, "far_range_m");
    non_negative(translation_range_m, "translation_range_m");
    positive(translation_step_m, "translation_step_m");
    positive(translation_tau_px, "translation_tau_px");
    positive(max_step_deg, "max_step_deg");
    positive(max_step_m, "max_step_m");
    positive(centre_box_m, "centre_box_m");
    positive(selection_tau_px, "selection_tau_px");
    non_negative(view_heading_step_deg, "view_heading_step_deg");
    non_negative(rotation_wide_tau_px, "rotation_wide_tau_px");
    non_negative(rotation_centre_offset_m, "rotation_centre_offset_m");
    for (const double tau : {rotation_tau_px, rotation_wide_tau_px, translation_tau_px, selection_tau_px}) {
      if (tau > detail::kNeutralMaxPx) {
        throw InvalidArgument("EdgeAlignmentOptions: a tau above " + std::to_string(detail::kNeutralMaxPx) + " px (the neutral value's range)");
      }
    }
    non_negative(rotation_separation_deg, "rotation_separation_deg");
    if (rotation_level < 0 || rotation_level >= levels) throw InvalidArgument("EdgeAlignmentOptions::rotation_level must be in [0, levels)");
    if (translation_level < 0 || translation_level >= levels) {
      throw InvalidArgument("EdgeAlignmentOptions::translation_level must be in [0, levels)");
    }
    if (keep_rotations < 1) throw InvalidArgument("EdgeAlignmentOptions::keep_rotations must be >= 1");
    if (keep_per_rotation < 1) throw InvalidArgument("EdgeAlignmentOptions::keep_per_rotation must be >= 1");
    if (rotation_wide_keep < 0) throw InvalidArgument("EdgeAlignmentOptions::rotation_wide_keep must be >= 0");
    if (far_min_points < 1) throw InvalidArgument("EdgeAlignmentOptions::far_min_points must be >= 1");
    if (iterations_per_tau < 0) throw InvalidArgument("EdgeAlignmentOptions::iterations_per_tau must be >= 0");
    if (!(schedule_focal_px >= 0) || !std::isfinite(schedule_focal_px)) {
      throw InvalidArgument("EdgeAlignmentOptions::schedule_focal_px must be finite and >= 0");
    }
    if (tau_schedule_px.empty()) throw InvalidArgument("EdgeAlignmentOptions::tau_schedule_px must not be empty");
    for (const double tau : tau_schedule_px) {
      positive(tau, "tau_schedule_px[]");
      if (tau > detail::kNeutralMaxPx) throw InvalidArgument("EdgeAlignmentOptions::tau_schedule_px: a tau above 64 px");
    }
    if (rotation_range_deg / rotation_step_deg > 50 || translation_range_m / translation_step_m > 50) {
      throw InvalidArgument("EdgeAlignmentOptions: a grid has more than 101 steps per axis (range / step > 50)");
    }
    if (num_threads < 0) throw InvalidArgument("EdgeAlignmentOptions::num_threads must be >= 0");
    non_negative(distance_cap_px, "distance_cap_px");
    if (distance_cap_px > 0 && distance_cap_px < largest_tau_px() + 2 * coarsest_scale()) {
      throw InvalidArgument("EdgeAlignmentOptions::distance_cap_px = " + std::to_string(distance_cap_px) + " must be 0 or >= the largest tau (" +
                            std::to_string(largest_tau_px()) + " px) + 2 pixels of the coarsest level (" + std::to_string(2 * coarsest_scale()) +
                            " px)");
    }
  }
};

/// The camera side of one frame: per pyramid level and orientation bin, the distance field
/// of the edges (sampled in full-resolution pixels), and the distribution of its values that
/// gives the frame's neutral value for any tau in O(1).
struct ImageEdgePyramid {
  int width = 0, height = 0, bins = 0;
  std::vector<std::vector<DistanceField>> fields;  ///< [level][bin]
  std::vector<int> edge_pixels;                    ///< per level
  static constexpr double kNeutralBinPx = 0.25;
  static constexpr double kNeutralMax = detail::kNeutralMaxPx;
  static constexpr std::size_t kNeutralBins = 256;  // kNeutralMax / kNeutralBinPx

  /// Prefix sums over the DT values of one (level, bin), in kNeutralBinPx-wide bins of
  /// min(DT, kNeutralMax): count, sum of d and sum of d^2 below each bin edge.
  struct Distribution {
    std::array<double, kNeutralBins + 1> count{}, sum{}, sum2{};
  };
  std::vector<std::vector<Distribution>> distributions;  ///< [level][bin]

  /// Mean over the image of min(DT, tau)^power (power 1 or 2) at `level` for `bin`: the cost
  /// of a point that cannot be seen. Values are taken at their bin's centre, so it is exact to
  /// kNeutralBinPx / 2.
  double neutral(int level, int bin, double tau, int power) const {
    const Distribution& d = distributions[static_cast<std::size_t>(level)][static_cast<std::size_t>(bin)];
    const double n = d.count[kNeutralBins];
    if (!(n > 0)) return power == 2 ? tau * tau : tau;
    const auto k = static_cast<std::size_t>(std::clamp(tau / kNeutralBinPx, 0.0, static_cast<double>(kNeutralBins)));
    const double below = power == 2 ? d.sum2[k] : d.sum[k];
    const double above = (n - d.count[k]) * (power == 2 ? tau * tau : tau);
    return (below + above) / n;
  }
};

/// Canny edges, oriented distance transforms and neutral-value histograms of `grey` (values
/// in [0, 1]) at every pyramid level. Throws InvalidArgument for an empty image or bad options.
inline ImageEdgePyramid image_edge_pyramid(const Image<float>& grey, const EdgeAlignmentOptions& options = {}) {
  options.validate();
  if (grey.empty() || grey.channels() != 1) throw InvalidArgument("image_edge_pyramid: the grey image must be non-empty with 1 channel");
  ImageEdgePyramid pyramid;
  pyramid.width = grey.width();
  pyramid.height = grey.height();
  pyramid.bins = options.canny.orientation_bins;
  Image<float> level_image = grey;
  for (int halving = 0; halving < options.first_level; ++halving) level_image = downsample2(level_image);
  for (int level = 0; level < options.levels; ++level) {
    if (level > 0) level_image = downsample2(level_image);
    const EdgeMap edges = canny(level_image, options.canny);
    pyramid.edge_pixels.push_back(edges.count);
    const double scale = std::ldexp(1.0, options.first_level + level);
    const int cap = static_cast<int>(std::ceil(options.distance_cap_px / scale));  // level pixels; 0 = exact
    std::vector<Image<float>> dts = oriented_distance_transforms(edges, cap);
    std::vector<DistanceField> fields;
    std::vector<ImageEdgePyramid::Distribution> distributions;
    // Bin k holds full-resolution distances in [k, k + 1) * kNeutralBinPx; kNeutralMax and
    // beyond (and +inf) go to the last bin. scale / kNeutralBinPx is a power of two, so the
    // float product is exact. Four interleaved integer histograms: neighbouring pixels mostly
    // fall in the same bin, and one counter would make every increment wait for the last.
    const float to_bin = static_cast<float>(scale / ImageEdgePyramid::kNeutralBinPx);
    constexpr float last_bin = static_cast<float>(ImageEdgePyramid::kNeutralBins - 1);
    for (Image<float>& dt : dts) {
      std::array<std::array<std::uint32_t, ImageEdgePyramid::kNeutralBins>, 4> counts{};
      const float* values = dt.data();
      for (std::size_t i = 0; i < dt.size(); ++i) {
        const float bin = std::min(values[i] * to_bin, last_bin);
        ++counts[i & 3u][static_cast<std::size_t>(bin)];
      }
      ImageEdgePyramid::Distribution distribution;
      for (std::size_t k = 0; k < ImageEdgePyramid::kNeutralBins; ++k) {
        const double count = static_cast<double>(counts[0][k]) + counts[1][k] + counts[2][k] + counts[3][k];
        const double centre = (static_cast<double>(k) + 0.5) * ImageEdgePyramid::kNeutralBinPx;
        distribution.count[k + 1] = distribution.count[k] + count;
        distribution.sum[k + 1] = distribution.sum[k] + count * centre;
        distribution.sum2[k + 1] = distribution.sum2[k] + count * centre * centre;
      }
      distributions.push_back(distribution);
      fields.push_back(DistanceField{std::move(dt), scale});
    }
    pyramid.fields.push_back(std::move(fields));
    pyramid.distributions.push_back(std::move(distributions));
  }
  return pyramid;
}

/// One scene prepared for alignment.
template <class Scalar>
struct EdgeFrame {
  LidarEdges<Scalar> lidar;
  std::vector<int> bins;  ///< per edge point, the orientation bin of its edge normal
  ImageEdgePyramid image;
  std::size_t size() const noexcept { return bins.size(); }
};

/// The view to extract LiDAR edges from for a camera near `T_camera_lidar`: the
/// front-facing rotation turned about LiDAR z to the camera's heading, at the LiDAR origin,
/// with neither pitch nor roll. Its image rows follow the scan lines, which the row and
/// column jump tests assume: with a view rolled like a 2 deg / 0.2 m guess, KITTI raw's
/// calibration ended 1.25 deg off from one guess, 0.17 deg from the same guess with this view.
/// With `heading_step_deg` > 0 the heading is rounded to a multiple of it, so that guesses
/// a few degrees apart extract the same edges: the edge set, and with it the objective's
/// minimum, moved with the guess's exact heading (KITTI raw frames 0-4, refinement from the
/// truth ended 0.23-0.52 deg off for headings within 5 deg of it, and 10 random starts at
/// 5 deg / 0.5 m ended at 0.39-0.60 deg; with one heading all 10 ended where the no-guess
/// start does, 0.096 deg).
/// `lidar_origin` is where the sensor sits in the cloud's frame (zero for a cloud in the
/// LiDAR's own frame): the view is placed there, where the scan lines are straight rows.
template <class Scalar>
Isometry3<Scalar> levelled_edge_view(const Isometry3<Scalar>& T_camera_lidar, double heading_step_deg = 0.0,
                                     const Eigen::Matrix<Scalar, 3, 1>& lidar_origin = Eigen::Matrix<Scalar, 3, 1>::Zero()) {
  const Eigen::Matrix<Scalar, 3, 1> axis = T_camera_lidar.linear().transpose().col(2);  // optical axis, LiDAR frame
  Scalar heading = std::atan2(axis.y(), axis.x());
  if (heading_step_deg > 0) {
    const double step = heading_step_deg * 3.14159265358979323846 / 180.0;
    heading = static_cast<Scalar>(std::round(static_cast<double>(heading) / step) * step);
  }
  Isometry3<Scalar> view = front_facing_rotation<Scalar>();
  view.linear() = view.linear() * Eigen::AngleAxis<Scalar>(-heading, Eigen::Matrix<Scalar, 3, 1>::UnitZ()).toRotationMatrix();
  view.translation() = -view.linear() * lidar_origin;
  return view;
}

/// LiDAR edges of `cloud` seen from T_view_lidar (the front-facing pose or an initial guess)
/// and the edge pyramid of `image`. Throws InvalidArgument for an image that is not the
/// camera's size, an empty or non-finite cloud, or bad options.
/// `renderer` renders the LiDAR view; reused across calls it spares a stream of frames the
/// allocation of a view per frame.
template <class Cloud, class Camera>
EdgeFrame<typename Camera::scalar> prepare_edge_frame(const Cloud& cloud, const Image<Rgb8>& image, const Camera& camera,
                                                      const Isometry3<typename Camera::scalar>& T_view_lidar, const EdgeAlignmentOptions& options,
                                                      Renderer<typename Camera::scalar>& renderer) {
  check_camera_model<Camera>();
  options.validate();
  if (image.width() != camera.width() || image.height() != camera.height()) {
    throw InvalidArgument("prepare_edge_frame: image is " + std::to_string(image.width()) + "x" + std::to_string(image.height()) +
                          " but the camera is " + std::to_string(camera.width()) + "x" + std::to_string(camera.height()));
  }
  EdgeFrame<typename Camera::scalar> frame;
  frame.lidar = lidar_edges(cloud, camera, T_view_lidar, options.lidar, renderer);
  for (const auto& direction : frame.lidar.directions) {
    frame.bins.push_back(orientation_bin(direction.template cast<double>(), options.canny.orientation_bins));
  }
  frame.image = image_edge_pyramid(to_grey(image), options);
  return frame;
}

/// prepare_edge_frame with a Renderer of its own.
template <class Cloud, class Camera>
EdgeFrame<typename Camera::scalar> prepare_edge_frame(const Cloud& cloud, const Image<Rgb8>& image, const Camera& camera,
                                                      const Isometry3<typename Camera::scalar>& T_view_lidar,
                                                      const EdgeAlignmentOptions& options = {}) {
  Renderer<typename Camera::scalar> renderer;
  return prepare_edge_frame(cloud, image, camera, T_view_lidar, options, renderer);
}

/// prepare_edge_frame for every scene, in parallel (`options.num_threads`), in input order.
/// `clouds` and `images` are random-access ranges of the same length.
template <class Clouds, class Images, class Camera>
std::vector<EdgeFrame<typename Camera::scalar>> prepare_edge_frames(const Clouds& clouds, const Images& images, const Camera& camera,
                                                                    const Isometry3<typename Camera::scalar>& T_view_lidar,
                                                                    const EdgeAlignmentOptions& options = {}) {
  options.validate();
  if (std::size(clouds) != std::size(images)) {
    throw InvalidArgument("prepare_edge_frames: " + std::to_string(std::size(clouds)) + " clouds but " + std::to_string(std::size(images)) +
                          " images");
  }
  std::vector<EdgeFrame<typename Camera::scalar>> frames(std::size(clouds));
  detail::parallel_for(frames.size(), options.num_threads, [&](std::size_t f) {
    frames[f] = prepare_edge_frame(clouds[f], images[f], camera, T_view_lidar, options);
  });
  return frames;
}

namespace detail {

/// Which points of each frame take part (all when `use` is empty for that frame).
using PointSubsets = std::vector<std::vector<int>>;

/// edge_cost at several poses and taus: costs[p * taus.size() + k] is the cost of poses[p]
/// at taus[k]. Frame by frame (each frame's distance fields stay in cache while every pose
/// samples them: the grids' samples over all frames' fields, ~37 MB at KITTI's size, missed
/// the cache), each pose's sum added in the same order as one pose alone.
template <class Scalar, class Camera>
std::vector<double> edge_costs(const std::vector<EdgeFrame<Scalar>>& frames, const Camera& camera, const std::vector<Isometry3<Scalar>>& poses,
                               int level, const std::vector<double>& taus, int power, const PointSubsets* subsets = nullptr) {
  const std::size_t nt = taus.size();
  std::vector<double> sums(poses.size() * nt, 0.0);
  std::size_t n = 0;
  std::vector<Eigen::Matrix<Scalar, 3, 3>> rotations(poses.size());
  std::vector<Eigen::Matrix<Scalar, 3, 1>> translations(poses.size());
  for (std::size_t p = 0; p < poses.size(); ++p) {
    rotations[p] = poses[p].linear();
    translations[p] = poses[p].translation();
  }
  std::vector<double> neutral(32 * nt);
  for (std::size_t f = 0; f < frames.size(); ++f) {
    const EdgeFrame<Scalar>& frame = frames[f];
    const std::vector<DistanceField>& fields = frame.image.fields[static_cast<std::size_t>(level)];
    std::fill(neutral.begin(), neutral.end(), -1.0);
    const std::vector<int>* chosen = subsets != nullptr && !(*subsets)[f].empty() ? &(*subsets)[f] : nullptr;
    const std::size_t count = chosen != nullptr ? chosen->size() : frame.size();
    n += count;
    for (std::size_t j = 0; j < count; ++j) {
      const std::size_t i = chosen != nullptr ? static_cast<std::size_t>((*chosen)[j]) : j;
      const int bin = frame.bins[i];
      for (std::size_t p = 0; p < poses.size(); ++p) {
        double* sum = sums.data() + p * nt;
        const Eigen::Matrix<Scalar, 3, 1> point = rotations[p] * frame.lidar.points_lidar[i] + translations[p];
        Eigen::Matrix<Scalar, 2, 1> uv;
        double d = 0;
        if (camera.project(point, uv) &&
            fields[static_cast<std::size_t>(bin)].sample(static_cast<double>(uv.x()), static_cast<double>(uv.y()), d)) {
          for (std::size_t k = 0; k < nt; ++k) {
            const double capped = std::min(d, taus[k]);
            sum[k] += power == 2 ? capped * capped : capped;
          }
        } else {
          for (std::size_t k = 0; k < nt; ++k) {
            double& value = neutral[k * 32 + static_cast<std::size_t>(bin)];
            if (value < 0) value = frame.image.neutral(level, bin, taus[k], power);
            sum[k] += value;
          }
        }
      }
    }
  }
  for (double& sum : sums) sum = n > 0 ? sum / static_cast<double>(n) : std::numeric_limits<double>::infinity();
  return sums;
}

/// Mean of min(DT, tau)^power over the chosen points of all frames at T (neutral value for
/// points that cannot be seen), at pyramid `level`.
template <class Scalar, class Camera>
double edge_cost(const std::vector<EdgeFrame<Scalar>>& frames, const Camera& camera, const Isometry3<Scalar>& T_camera_lidar, int level,
                 double tau, int power, const PointSubsets* subsets = nullptr) {
  return edge_costs(frames, camera, std::vector<Isometry3<Scalar>>{T_camera_lidar}, level, {tau}, power, subsets).front();
}

/// Scores poses(k) for k < count at `taus` in batches of frame-major edge_costs spread over
/// threads: costs[k * taus.size() + j] is pose k's cost at taus[j].
template <class Scalar, class Camera, class PoseOf>
std::vector<double> grid_costs(const std::vector<EdgeFrame<Scalar>>& frames, const Camera& camera, std::size_t count, const PoseOf& pose_of, int level,
                               const std::vector<double>& taus, const PointSubsets* subsets, int num_threads) {
  constexpr std::size_t kBatch = 32;
  std::vector<double> costs(count * taus.size());
  parallel_for((count + kBatch - 1) / kBatch, num_threads, [&](std::size_t batch) {
    const std::size_t begin = batch * kBatch, end = std::min(count, begin + kBatch);
    std::vector<Isometry3<Scalar>> poses;
    poses.reserve(end - begin);
    for (std::size_t k = begin; k < end; ++k) poses.push_back(pose_of(k));
    const std::vector<double> batch_costs = edge_costs(frames, camera, poses, level, taus, 1, subsets);
    std::copy(batch_costs.begin(), batch_costs.end(), costs.begin() + static_cast<std::ptrdiff_t>(begin * taus.size()));
  });
  return costs;
}

/// Geodesic angle (deg) between two rotations: acos((tr(a^T b) - 1) / 2), with tr(a^T b)
/// summed entrywise (the Eigen product expression costs ~0.1 s of compile per unit).
inline double rotation_angle_deg(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b) {
  double trace = 0;
  for (int k = 0; k < 9; ++k) trace += a.data()[k] * b.data()[k];
  const double c = std::clamp((trace - 1.0) / 2.0, -1.0, 1.0);
  return std::acos(c) * 180.0 / 3.14159265358979323846;
}

/// T with rotation R and camera centre C: t = -R C.
template <class Scalar>
Isometry3<Scalar> with_centre(const Eigen::Matrix<Scalar, 3, 3>& R, const Eigen::Matrix<Scalar, 3, 1>& C) {
  Isometry3<Scalar> T = Isometry3<Scalar>::Identity();
  T.linear() = R;
  T.translation() = -R * C;
  return T;
}

template <class Scalar>
Eigen::Matrix<Scalar, 3, 1> camera_centre(const Isometry3<Scalar>& T) {
  return -T.linear().transpose() * T.translation();
}

inline std::vector<double> grid_steps(double range, double step) {
  std::vector<double> steps;
  const int n = static_cast<int>(std::floor(range / step + 1e-9));
  for (int k = -n; k <= n; ++k) steps.push_back(k * step);
  return steps;
}

}  // namespace detail

/// The truncated edge residual of every point of every frame as a refine_pose term
/// (pose/gauss_newton.hpp): r_i = min(DT_b(pi(T p_i)), tau) at full resolution, squared
/// loss, gradient from the bilinear DT through the projection Jacobian, zero at or past tau;
/// a point that cannot be seen costs the frame's neutral value of min(DT, tau)^2 and adds no
/// gradient. (An in-image point at or past tau costs tau^2, more than the neutral mean: a
/// step can still gain a little by pushing such points out of view; the centre box of
/// refine_edge_alignment bounds where that can lead.) `weight` scales every residual.
/// Holds pointers: `frames` and `camera` must outlive the term.
template <class Scalar, class Camera>
class EdgeAlignmentTerm {
 public:
  EdgeAlignmentTerm(const std::vector<EdgeFrame<Scalar>>& frames, const Camera& camera, double tau_px, double weight = 1.0)
      : frames_(&frames), camera_(&camera), tau_(tau_px), weight_(weight) {
    if (!(tau_px > 0) || !std::isfinite(tau_px)) throw InvalidArgument("EdgeAlignmentTerm: tau_px must be finite and > 0");
    if (!(weight > 0) || !std::isfinite(weight)) throw InvalidArgument("EdgeAlignmentTerm: weight must be finite and > 0");
  }

  template <class S>
  void accumulate(const Isometry3<S>& T, Eigen::Matrix<S, 6, 6>& JtWJ, Eigen::Matrix<S, 6, 1>& JtWr, S& cost, int& count) const {
    visit(T, [&](double r, const Eigen::Matrix<double, 1, 6>* J) {
      cost += static_cast<S>(0.5 * r * r);
      if (J == nullptr) return;
      JtWJ += (J->transpose() * *J).template cast<S>();
      JtWr += (J->transpose() * r).template cast<S>();
      ++count;
    });
  }

  template <class S>
  S cost(const Isometry3<S>& T) const {
    double total = 0;
    visit(T, [&](double r, const Eigen::Matrix<double, 1, 6>*) { total += 0.5 * r * r; }, false);
    return static_cast<S>(total);
  }

  /// Sum of the squared residuals that carry a gradient (those `count` counts), so that
  /// refine_pose's residual variance is not inflated by the constant truncated and unseen ones.
  template <class S>
  S weighted_squared_error(const Isometry3<S>& T) const {
    double total = 0;
    visit(T, [&](double r, const Eigen::Matrix<double, 1, 6>* J) {
      if (J != nullptr) total += r * r;
    });
    return static_cast<S>(total);
  }

 private:
  template <class S, class Visit>
  void visit(const Isometry3<S>& T, const Visit& use, bool jacobians = true) const {
    const Isometry3<Scalar> T_s = T.template cast<Scalar>();
    for (const EdgeFrame<Scalar>& frame : *frames_) {
      for (std::size_t i = 0; i < frame.size(); ++i) {
        const int bin = frame.bins[i];
        const Eigen::Matrix<Scalar, 3, 1> p = T_s * frame.lidar.points_lidar[i];
        Eigen::Matrix<Scalar, 2, 1> uv;
        Eigen::Matrix<Scalar, 2, 6> J_uv;
        const DistanceField& field = frame.image.fields[0][static_cast<std::size_t>(bin)];
        double d = 0;
        Eigen::Vector2d gradient;
        const bool seen = jacobians ? project_with_jacobian(*camera_, p, uv, J_uv) : camera_->project(p, uv);
        if (!seen || !field.sample(static_cast<double>(uv.x()), static_cast<double>(uv.y()), d, gradient)) {
          use(weight_ * std::sqrt(frame.image.neutral(0, bin, tau_, 2)), nullptr);
          continue;
        }
        if (d >= tau_) {
          use(weight_ * tau_, nullptr);
          continue;
        }
        if (!jacobians) {
          use(weight_ * d, nullptr);
          continue;
        }
        const Eigen::Matrix<double, 1, 6> J = weight_ * gradient.transpose() * J_uv.template cast<double>();
        use(weight_ * d, &J);
      }
    }
  }

  const std::vector<EdgeFrame<Scalar>>* frames_;
  const Camera* camera_;
  double tau_;
  double weight_;
};

template <class Scalar>
struct EdgeHypothesis {
  Isometry3<Scalar> T_start = Isometry3<Scalar>::Identity();    ///< from the grids
  Isometry3<Scalar> T_refined = Isometry3<Scalar>::Identity();  ///< after the tau schedule
  double grid_cost = 0;  ///< mean min(DT, tau) in the translation grid
  double cost = 0;       ///< mean min(DT, selection tau) at T_refined
};

template <class Scalar>
struct EdgeAlignmentResult {
  bool success = false;
  Isometry3<Scalar> T_camera_lidar = Isometry3<Scalar>::Identity();
  double cost = std::numeric_limits<double>::quiet_NaN();  ///< mean min(DT, selection tau) at the result
  std::vector<EdgeHypothesis<Scalar>> hypotheses;          ///< in search order; the result is the lowest cost
  int points = 0;                                          ///< LiDAR edge points of all frames
  double seconds_grids = 0, seconds_refinement = 0;
  std::string reason;
  bool on_centre_box = false;  ///< failed because the winner ended on the camera-centre box
  bool ok() const noexcept { return success; }
};

/// Refines T by LM on the truncated squared edge residual at full resolution with tau
/// following `options.tau_schedule_px` times options.schedule_scale(camera), steps capped at
/// max_step_deg / max_step_m and the camera centre kept within centre_box_m (per axis) of
/// `centre_anchor`.
template <class Scalar, class Camera>
Isometry3<Scalar> refine_edge_alignment(const std::vector<EdgeFrame<Scalar>>& frames, const Camera& camera, const Isometry3<Scalar>& T_start,
                                        const Eigen::Matrix<Scalar, 3, 1>& centre_anchor, const EdgeAlignmentOptions& options) {
  using Vec6 = Eigen::Matrix<double, 6, 1>;
  using Mat6 = Eigen::Matrix<double, 6, 6>;
  const double max_angle = options.max_step_deg * 3.14159265358979323846 / 180.0;
  Isometry3<Scalar> T = T_start;
  const auto boxed = [&](const Isometry3<Scalar>& candidate) {
    const Eigen::Matrix<Scalar, 3, 1> C = detail::camera_centre(candidate);
    const Eigen::Matrix<Scalar, 3, 1> box = Eigen::Matrix<Scalar, 3, 1>::Constant(static_cast<Scalar>(options.centre_box_m));
    const Eigen::Matrix<Scalar, 3, 1> clamped = C.cwiseMax(centre_anchor - box).cwiseMin(centre_anchor + box);
    return detail::with_centre<Scalar>(candidate.linear(), clamped);
  };
  const double tau_scale = options.schedule_scale(camera);
  for (const double tau_at_schedule_focal : options.tau_schedule_px) {
    const EdgeAlignmentTerm<Scalar, Camera> term(frames, camera, tau_at_schedule_focal * tau_scale);
    double mu = 1e-3;
    double current = static_cast<double>(term.template cost<double>(T.template cast<double>()));
    for (int iteration = 0; iteration < options.iterations_per_tau; ++iteration) {
      Mat6 JtWJ = Mat6::Zero();
      Vec6 JtWr = Vec6::Zero();
      double cost = 0;
      int count = 0;
      term.accumulate(T.template cast<double>(), JtWJ, JtWr, cost, count);
      if (count < 6) break;
      bool accepted = false;
      for (int attempt = 0; attempt < 8 && !accepted; ++attempt) {
        Mat6 A = JtWJ;
        A.diagonal() += mu * JtWJ.diagonal().cwiseMax(1e-9);
        Vec6 delta = A.ldlt().solve(-JtWr);
        if (!all_finite(delta)) break;
        // Caps: scale the whole step so neither part exceeds its bound.
        const double scale = std::min({1.0, max_angle / std::max(delta.head<3>().norm(), 1e-300),
                                       options.max_step_m / std::max(delta.tail<3>().norm(), 1e-300)});
        delta *= scale;
        const Isometry3<Scalar> candidate = boxed(perturb_left<Scalar>(T, delta.cast<Scalar>()));
        const double trial = static_cast<double>(term.template cost<double>(candidate.template cast<double>()));
        if (trial < current) {
          const double gain = current - trial;
          T = candidate;
          accepted = true;
          mu = std::max(mu / 3.0, 1e-9);
          if (gain < 1e-9 * current) iteration = options.iterations_per_tau;  // converged at this tau
          current = trial;
        } else {
          mu *= 4.0;
        }
      }
      if (!accepted) break;
    }
  }
  return T;
}

/// The whole search of ARCHITECTURE.md "Dense edge alignment" (or only the refinement with `global_search = false`) over
/// prepared frames, starting from T_start (the front-facing LiDAR-origin pose or an initial
/// guess). Never throws for data it cannot align (too few edge points: `reason`); throws
/// InvalidArgument for bad options or frames whose image size is not the camera's.
template <class Scalar, class Camera>
EdgeAlignmentResult<Scalar> align_edges(const std::vector<EdgeFrame<Scalar>>& frames, const Camera& camera, const Isometry3<Scalar>& T_start,
                                        const EdgeAlignmentOptions& options = {}) {
  check_camera_model<Camera>();
  options.validate();
  EdgeAlignmentResult<Scalar> result;
  for (std::size_t f = 0; f < frames.size(); ++f) {
    if (frames[f].image.width != camera.width() || frames[f].image.height != camera.height() ||
        frames[f].image.fields.size() < static_cast<std::size_t>(options.levels)) {
      throw InvalidArgument("align_edges: frames[" + std::to_string(f) + "] was prepared for another image size or fewer pyramid levels");
    }
    result.points += static_cast<int>(frames[f].size());
  }
  if (result.points < 6) {
    result.reason = "only " + std::to_string(result.points) + " LiDAR edge points in all frames; the edge alignment needs at least 6";
    result.T_camera_lidar = T_start;
    return result;
  }
  using Mat3 = Eigen::Matrix<Scalar, 3, 3>;
  using Vec3 = Eigen::Matrix<Scalar, 3, 1>;
  const Vec3 centre_start = detail::camera_centre(T_start);
  const double deg = 3.14159265358979323846 / 180.0;
  const auto t0 = std::chrono::steady_clock::now();

  std::vector<Isometry3<Scalar>> starts;
  std::vector<double> start_costs;
  if (!options.global_search) {
    starts.push_back(T_start);
    start_costs.push_back(0.0);
  } else {
    // The start itself is a hypothesis too: the grids' costs are flat at their coarse level
    // when near points dominate (the synthetic vehicle rig: the 20 grid hypotheses refined to
    // 1.4 deg or worse, while the LM from the 1.5 deg nominal start reached 0.05 deg).
    starts.push_back(T_start);
    start_costs.push_back(detail::edge_cost(frames, camera, T_start, options.translation_level, options.translation_tau_px, 1));
    // (1) Rotation grid, left rotations about the camera centre, scored with far points when asked.
    detail::PointSubsets far;
    if (options.far_range_m > 0) {
      far.resize(frames.size());
      for (std::size_t f = 0; f < frames.size(); ++f) {
        std::vector<int> order(frames[f].size());
        for (std::size_t i = 0; i < order.size(); ++i) order[i] = static_cast<int>(i);
        const auto& range = frames[f].lidar.range;
        std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return range[static_cast<std::size_t>(a)] > range[static_cast<std::size_t>(b)]; });
        for (const int i : order) {
          if (static_cast<double>(range[static_cast<std::size_t>(i)]) > options.far_range_m ||
              static_cast<int>(far[f].size()) < options.far_min_points) {
            far[f].push_back(i);
          }
        }
        std::sort(far[f].begin(), far[f].end());
      }
    }
    const std::vector<double> angles = detail::grid_steps(options.rotation_range_deg, options.rotation_step_deg);
    const std::size_t na = angles.size();
    std::vector<Mat3> rotations;
    for (std::size_t a = 0; a < na; ++a) {
      for (std::size_t b = 0; b < na; ++b) {
        for (std::size_t c = 0; c < na; ++c) {
          const Vec3 omega(static_cast<Scalar>(angles[a] * deg), static_cast<Scalar>(angles[b] * deg), static_cast<Scalar>(angles[c] * deg));
          rotations.push_back(so3_exp<Scalar>(omega) * T_start.linear());
        }
      }
    }
    // The grid is scored once at both taus (the samples are shared), at every centre.
    std::vector<double> taus{options.rotation_tau_px};
    if (options.rotation_wide_tau_px > 0) taus.push_back(options.rotation_wide_tau_px);
    std::vector<Vec3> rotation_centres{centre_start};
    if (options.rotation_centre_offset_m > 0) {
      for (int axis = 0; axis < 3; ++axis) {
        for (const Scalar sign : {Scalar(-1), Scalar(1)}) {
          Vec3 centre = centre_start;
          centre[axis] += sign * static_cast<Scalar>(options.rotation_centre_offset_m);
          rotation_centres.push_back(centre);
        }
      }
    }
    const std::size_t nc = rotation_centres.size();
    const std::vector<double> costs_per_centre = detail::grid_costs(
        frames, camera, rotations.size() * nc, [&](std::size_t k) { return detail::with_centre<Scalar>(rotations[k / nc], rotation_centres[k % nc]); },
        options.rotation_level, taus, far.empty() ? nullptr : &far, options.num_threads);
    std::vector<double> rotation_costs(rotations.size() * taus.size(), std::numeric_limits<double>::infinity());
    for (std::size_t k = 0; k < rotations.size(); ++k) {
      for (std::size_t c = 0; c < nc; ++c) {
        for (std::size_t j = 0; j < taus.size(); ++j) {
          double& lowest = rotation_costs[k * taus.size() + j];
          lowest = std::min(lowest, costs_per_centre[(k * nc + c) * taus.size() + j]);
        }
      }
    }
    std::vector<Mat3> kept;
    // Keeps the best `count` rotations at taus[tau_index], distinct from each other and from
    // those kept before.
    const auto keep_best_at = [&](std::size_t tau_index, int count) {
      std::vector<double> rotation_cost(rotations.size());
      for (std::size_t k = 0; k < rotations.size(); ++k) rotation_cost[k] = rotation_costs[k * taus.size() + tau_index];
      std::vector<std::size_t> order(rotations.size());
      for (std::size_t k = 0; k < order.size(); ++k) order[k] = k;
      std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return rotation_cost[a] < rotation_cost[b]; });
      const std::size_t limit = kept.size() + static_cast<std::size_t>(count);
      for (const std::size_t k : order) {
        bool distinct = true;
        for (const Mat3& R : kept) {
          if (detail::rotation_angle_deg(R.template cast<double>(), rotations[k].template cast<double>()) <= options.rotation_separation_deg) {
            distinct = false;
            break;
          }
        }
        if (distinct) kept.push_back(rotations[k]);
        if (kept.size() == limit) break;
      }
    };
    keep_best_at(0, options.keep_rotations);
    if (taus.size() > 1) keep_best_at(1, options.rotation_wide_keep);

    // (2) Camera-centre grid per kept rotation.
    const std::vector<double> offsets = detail::grid_steps(options.translation_range_m, options.translation_step_m);
    std::vector<Vec3> centres;
    for (const double x : offsets) {
      for (const double y : offsets) {
        for (const double z : offsets) centres.push_back(centre_start + Vec3(static_cast<Scalar>(x), static_cast<Scalar>(y), static_cast<Scalar>(z)));
      }
    }
    const std::vector<double> grid = detail::grid_costs(
        frames, camera, kept.size() * centres.size(),
        [&](std::size_t k) { return detail::with_centre<Scalar>(kept[k / centres.size()], centres[k % centres.size()]); }, options.translation_level,
        {options.translation_tau_px}, nullptr, options.num_threads);
    for (std::size_t r = 0; r < kept.size(); ++r) {
      std::vector<std::size_t> cells(centres.size());
      for (std::size_t k = 0; k < cells.size(); ++k) cells[k] = k;
      const auto cost_of = [&](std::size_t k) { return grid[r * centres.size() + k]; };
      std::stable_sort(cells.begin(), cells.end(), [&](std::size_t a, std::size_t b) { return cost_of(a) < cost_of(b); });
      for (int k = 0; k < options.keep_per_rotation && k < static_cast<int>(cells.size()); ++k) {
        starts.push_back(detail::with_centre<Scalar>(kept[r], centres[cells[static_cast<std::size_t>(k)]]));
        start_costs.push_back(cost_of(cells[static_cast<std::size_t>(k)]));
      }
    }
  }
  const auto t1 = std::chrono::steady_clock::now();

  // (3) Refine every hypothesis; (4) select at the selection tau.
  result.hypotheses.resize(starts.size());
  detail::parallel_for(starts.size(), options.num_threads, [&](std::size_t k) {
    EdgeHypothesis<Scalar>& h = result.hypotheses[k];
    h.T_start = starts[k];
    h.grid_cost = start_costs[k];
    h.T_refined = refine_edge_alignment(frames, camera, starts[k], centre_start, options);
    h.cost = detail::edge_cost(frames, camera, h.T_refined, 0, options.selection_tau_px, 1);
  });
  std::size_t best = 0;
  for (std::size_t k = 1; k < result.hypotheses.size(); ++k) {
    if (result.hypotheses[k].cost < result.hypotheses[best].cost) best = k;
  }
  result.T_camera_lidar = result.hypotheses[best].T_refined;
  result.cost = result.hypotheses[best].cost;
  result.success = std::isfinite(result.cost);
  if (!result.success) {
    result.reason = "the edge cost is not finite at any hypothesis";
  } else {
    // A winner pinned to the centre box means the objective prefers a pose outside the
    // searched region (texture pulling the camera away): not an answer.
    const Vec3 offset = detail::camera_centre(result.T_camera_lidar) - centre_start;
    if ((offset.cwiseAbs().array() >= static_cast<Scalar>(options.centre_box_m - 1e-6)).any()) {
      result.success = false;
      result.on_centre_box = true;
      result.reason = "the best hypothesis ended on the camera-centre box (centre_box_m = " + std::to_string(options.centre_box_m) +
                      " m): the edge cost prefers a pose outside the searched region";
    }
  }
  const auto t2 = std::chrono::steady_clock::now();
  result.seconds_grids = std::chrono::duration<double>(t1 - t0).count();
  result.seconds_refinement = std::chrono::duration<double>(t2 - t1).count();
  return result;
}

}  // namespace lcec
