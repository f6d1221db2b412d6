#pragma once
/// \file
/// LiDAR edge points for the dense edge alignment (ARCHITECTURE.md "Dense edge alignment", "Measured choices"):
/// the foreground points of horizontal depth jumps of one scan, each with its 2D edge
/// direction and how straight the edge is around it.
///
/// lidar_edges(cloud, camera, T_view_lidar, options):
///  1. The view camera is `camera` enlarged by m = margin_px on every side:
///     PinholeCamera<Scalar>(fx, fy, cx + m, cy + m, width + 2m, height + 2m), no distortion
///     (the camera's own distortion, if any, is ignored: the view is an ideal pinhole). Edges a
///     little outside the real image thus count too, so a pose error cannot push them out.
///  2. render(cloud, view camera, T_view_lidar, options.render), then
///     lidar_edge_points(view, options.jumps) (projection/lidar_edges.hpp: densified depth,
///     horizontal jumps > max(0.1 z, 0.3 m), the foreground point, each point once, row-major).
///     With detection_scale s < 1 the view is rendered at s times its resolution for this step
///     (a scan without rows), and the pixels found are mapped back to the full view.
///  3. Each edge point's position in the view is its exact sub-pixel projection (not the
///     integer pixel it won). Its neighbours are the <= direction_neighbours nearest *other*
///     edge points with image distance <= direction_radius_px (ties: lower edge number first).
///     With >= 2 neighbours, a PCA of the point and its neighbours (covariance about their
///     mean, eigenvalues l1 >= l2 >= 0) gives the direction (the l1 eigenvector) and the
///     linearity 1 - l2 / l1 in [0, 1]. With exactly 1 neighbour the direction is the unit
///     vector towards it and the linearity 0; with none (or all coincident) the direction is
///     (0, 1) — vertical, what a horizontal-jump detector mostly finds — and the linearity 0.
///     Directions are unit tangents with the sign fixed so that y > 0, or y == 0 and x > 0.
///     Neighbours are searched among all edge points, before any filtering; with
///     direction_across_scan_lines only among those of the same kind of jump on other lines.
///  4. Filter: points with linearity >= min_linearity are kept. When min_points > 0 and that
///     keeps fewer than min_points, the threshold is lowered to the min_points-th largest
///     linearity (all points when there are fewer), so at least min(min_points, all) points
///     are kept — more when several points tie at the lowered threshold. Kept points stay in
///     the row-major order of step 2.
///  5. scan_line_gap_deg (with measure_scan_line_gap): detail::scan_line_spacing_deg of the
///     (detection) view's index map.
///
/// orientation_bin(tangent, bins): the bin of the edge NORMAL (tangent rotated by +90 deg,
/// (tx, ty) -> (-ty, tx)) with the convention of image_edges.hpp: a = atan2(ny, nx) in degrees
/// taken modulo 180 into [0, 180), bin = floor((a + 90 / B) / (180 / B)) mod B. A vertical
/// tangent (0, +-1) has a horizontal normal: bin 0, the bin of a horizontal image gradient.

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <iterator>
#include <limits>
#include <string>
#include <utility>
#include <vector>

#include "lcec/alignment/image_edges.hpp"
#include "lcec/core/camera.hpp"
#include "lcec/core/error.hpp"
#include "lcec/core/finite.hpp"
#include "lcec/core/point_traits.hpp"
#include "lcec/core/se3.hpp"
#include "lcec/projection/lidar_edges.hpp"
#include "lcec/projection/virtual_camera.hpp"

namespace lcec {

/// Options of lidar_edges(). Aggregate with defaults (ARCHITECTURE.md "Dense edge alignment", "Measured choices"); validate() throws
/// InvalidArgument naming the bad field.
struct LidarEdgeOptions {
  /// The view is the camera enlarged by this many pixels on every side (0..10000).
  int margin_px = 150;
  /// Depth-jump detection (relative 0.1, min 0.3 m, densified).
  EdgeOptions jumps{};
  /// Rendering of the view (z_min).
  RenderOptions render{};
  /// At most this many nearest other edge points (>= 2) enter a point's PCA ...
  int direction_neighbours = 6;
  /// ... and only those within this image distance, pixels (finite, > 0).
  double direction_radius_px = 12;
  /// Keep points whose linearity is >= this, in [0, 1]; 0 keeps all.
  double min_linearity = 0.0;
  /// When > 0 and the linearity filter keeps fewer, lower the threshold to keep this many (>= 0).
  int min_points = 0;
  /// Move each edge point to the column halfway to the background pixel across its jump when
  /// empty pixels separate them (where the silhouette is); off keeps the foreground point.
  bool centre_on_gap = true;
  /// The depth jumps are found in the view rendered at this fraction of its resolution, in
  /// (0, 1]; positions stay exact projections in the full-resolution view, and the PCA radius
  /// grows by 1 / detection_scale. A scan with no row structure (a rosette) puts its points
  /// several pixels apart in both directions: neither the row comparison nor the column
  /// densification then finds neighbours, and a coarser grid makes them adjacent.
  double detection_scale = 1.0;
  /// A point found by a row jump takes its PCA neighbours among the row-jump points of other
  /// rows only, one found by a column jump among the column-jump points of other columns:
  /// the other edge points of its own scan line are other crossings of that line (the far
  /// side of a pole, the next car), and a sparse scan, whose beams lie farther apart than
  /// direction_radius_px, otherwise gets collinear runs of them along each ring ("horizontal
  /// edges" with linearity 1 that the image does not have), or a car's side takes the
  /// direction of its roof.
  bool direction_across_scan_lines = false;
  /// Measure LidarEdges::scan_line_gap_deg (~2 ms a KITTI view); off leaves it NaN (the
  /// miscalibration monitor, which does not use it).
  bool measure_scan_line_gap = true;

  void validate() const {
    if (margin_px < 0 || margin_px > 10000) {
      throw InvalidArgument("LidarEdgeOptions::margin_px must be in [0, 10000], got " + std::to_string(margin_px));
    }
    jumps.validate();
    render.validate();
    if (direction_neighbours < 2) {
      throw InvalidArgument("LidarEdgeOptions::direction_neighbours must be >= 2, got " + std::to_string(direction_neighbours));
    }
    if (!std::isfinite(direction_radius_px) || !(direction_radius_px > 0)) {
      throw InvalidArgument("LidarEdgeOptions::direction_radius_px must be finite and > 0, got " + std::to_string(direction_radius_px));
    }
    if (!(min_linearity >= 0 && min_linearity <= 1)) {
      throw InvalidArgument("LidarEdgeOptions::min_linearity must be in [0, 1], got " + std::to_string(min_linearity));
    }
    if (min_points < 0) throw InvalidArgument("LidarEdgeOptions::min_points must be >= 0, got " + std::to_string(min_points));
    if (!(detection_scale > 0 && detection_scale <= 1)) {
      throw InvalidArgument("LidarEdgeOptions::detection_scale must be in (0, 1], got " + std::to_string(detection_scale));
    }
  }
};

/// The edge points of one scan (parallel arrays, one entry per point).
template <class Scalar>
struct LidarEdges {
  /// Metres, LiDAR frame.
  std::vector<Eigen::Matrix<Scalar, 3, 1>> points_lidar;
  /// Unit 2D edge tangent in the view image (sign: y > 0, or y == 0 and x > 0).
  std::vector<Eigen::Matrix<Scalar, 2, 1>> directions;
  /// In [0, 1]; 0 for points with < 2 neighbours.
  std::vector<Scalar> linearity;
  /// |p_lidar|, metres (for far-point selection).
  std::vector<Scalar> range;
  /// Addition: sub-pixel position in the enlarged view image (subtract margin_px for the
  /// camera's own pixel grid when T_view_lidar is the camera pose).
  std::vector<Eigen::Matrix<Scalar, 2, 1>> pixels;
  /// Addition: index of the point in the input cloud.
  std::vector<int> indices;
  /// Addition: edge points found before the linearity filter.
  std::size_t detected = 0;
  /// Addition: the angle between consecutive scan lines, degrees, from the elevations of the
  /// view's points down its columns (NaN when no column holds two).
  /// Evidence across the lines is known only to within this (~0.33 deg for a 64-beam scan's
  /// upper block, 1.33 / 2 deg for 32 / 16 beams); QualityReport turns it into a floor of the 1-sigma.
  double scan_line_gap_deg = std::numeric_limits<double>::quiet_NaN();

  std::size_t size() const noexcept { return points_lidar.size(); }
};

namespace detail {

// Direction and linearity from the PCA of `self` and its neighbours (see the file comment).
inline void edge_pca(const std::vector<Eigen::Vector2d>& uv, std::size_t self, const std::vector<std::size_t>& neighbours,
                     Eigen::Vector2d& direction, double& linearity) {
  direction = Eigen::Vector2d(0, 1);
  linearity = 0;
  if (neighbours.size() == 1) {
    const Eigen::Vector2d d = uv[neighbours[0]] - uv[self];
    if (d.norm() > 0) direction = d.normalized();
  } else if (neighbours.size() >= 2) {
    Eigen::Vector2d mean = uv[self];
    for (const std::size_t j : neighbours) mean += uv[j];
    const double n = static_cast<double>(neighbours.size() + 1);
    mean /= n;
    double a = 0, b = 0, c = 0;  // covariance [a b; b c]
    const auto add = [&](const Eigen::Vector2d& p) {
      const Eigen::Vector2d d = p - mean;
      a += d.x() * d.x();
      b += d.x() * d.y();
      c += d.y() * d.y();
    };
    add(uv[self]);
    for (const std::size_t j : neighbours) add(uv[j]);
    a /= n;
    b /= n;
    c /= n;
    const double half_trace = 0.5 * (a + c);
    const double root = std::sqrt(0.25 * (a - c) * (a - c) + b * b);
    const double l1 = half_trace + root, l2 = std::max(half_trace - root, 0.0);
    if (l1 > 0) {
      // Eigenvector of l1: (b, l1 - a) or (l1 - c, b), whichever is longer (stable).
      const Eigen::Vector2d v1(b, l1 - a), v2(l1 - c, b);
      const Eigen::Vector2d v = v1.squaredNorm() >= v2.squaredNorm() ? v1 : v2;
      if (v.norm() > 0) direction = v.normalized();
      linearity = std::clamp(1.0 - l2 / l1, 0.0, 1.0);
    }
  }
  if (direction.y() < 0 || (direction.y() == 0 && direction.x() < 0)) direction = -direction;
}

}  // namespace detail

/// lidar_edges below, rendering with `renderer`: its buffers are reused across calls, so a
/// stream of frames skips allocating and clearing a view per frame.
template <class Cloud, class Camera>
LidarEdges<typename Camera::scalar> lidar_edges(const Cloud& cloud, const Camera& camera, const Isometry3<typename Camera::scalar>& T_view_lidar,
                                                const LidarEdgeOptions& options, Renderer<typename Camera::scalar>& renderer) {
  static_assert(detail::is_pinhole_camera<Camera>::value,
                "lidar_edges renders the scan in the camera enlarged by a margin, which needs a PinholeCamera; for another model "
                "use the pinhole view of projection/pinhole_view.hpp (as the Calibrator does)");
  using Scalar = typename Camera::scalar;
  using Vec2 = Eigen::Matrix<Scalar, 2, 1>;
  using Vec3 = Eigen::Matrix<Scalar, 3, 1>;
  options.validate();
  const int m = options.margin_px;
  const Scalar ms = static_cast<Scalar>(m);
  const PinholeCamera<Scalar> view_camera(camera.fx(), camera.fy(), camera.cx() + ms, camera.cy() + ms, camera.width() + 2 * m,
                                          camera.height() + 2 * m);
  const bool coarse = options.detection_scale < 1;
  const PinholeCamera<Scalar> detection_camera = coarse ? view_camera.scaled(static_cast<Scalar>(options.detection_scale)) : view_camera;
  const VirtualView<Scalar>& view = renderer.render(cloud, detection_camera, T_view_lidar, options.render);
  std::vector<EdgePoint<Scalar>> found = lidar_edge_points(view, options.jumps);
  const double scan_line_gap_deg =
      options.measure_scan_line_gap
          ? detail::scan_line_spacing_deg(view.index, detection_camera.fx(), detection_camera.fy(), detection_camera.cx(), detection_camera.cy())
          : std::numeric_limits<double>::quiet_NaN();
  const std::size_t n = found.size();
  if (coarse) {  // detection pixels -> full-resolution view pixels (pixel centres kept)
    const Scalar sx = view_camera.fx() / detection_camera.fx(), sy = view_camera.fy() / detection_camera.fy();
    const auto up = [](Scalar v, Scalar factor) { return (v + Scalar(0.5)) * factor - Scalar(0.5); };
    for (EdgePoint<Scalar>& e : found) {
      e.pixel = Vec2(up(e.pixel.x(), sx), up(e.pixel.y(), sy));
      e.background_x = up(e.background_x, sx);
      e.background_y = up(e.background_y, sy);
    }
  }

  // The LiDAR points of the edges, in one pass over the cloud (any range).
  std::vector<std::size_t> by_index(n);
  for (std::size_t k = 0; k < n; ++k) by_index[k] = k;
  std::sort(by_index.begin(), by_index.end(), [&](std::size_t a, std::size_t b) { return found[a].index < found[b].index; });
  std::vector<Vec3> points(n);
  {
    auto it = std::begin(cloud);
    int position = 0;
    for (const std::size_t k : by_index) {
      std::advance(it, found[k].index - position);
      position = found[k].index;
      points[k] = point_xyz<Scalar>(*it);
    }
  }
  if (options.centre_on_gap) {
    // The silhouette lies between the foreground pixel and the background pixel across the
    // jump: when empty pixels separate them (the scan is sparser than the pixels: 1-2 px on
    // KITTI, ~7 on nuScenes), keeping the foreground point biases every edge inward by up to
    // the scan's azimuth step. Move the point, at its depth, to the column halfway between the
    // two. Adjacent pixels (a scan denser than the pixels) leave the silhouette inside the
    // foreground pixel: no move.
    const Isometry3<Scalar> T_lidar_view = T_view_lidar.inverse();
    const Scalar adjacent = Scalar(1) / static_cast<Scalar>(options.detection_scale) + Scalar(1e-3);  // one detection pixel
    for (std::size_t k = 0; k < n; ++k) {
      const bool column_gap = std::abs(found[k].background_x - found[k].pixel.x()) > adjacent;
      const bool row_gap = std::abs(found[k].background_y - found[k].pixel.y()) > adjacent;
      if (!column_gap && !row_gap) continue;
      const Vec3 pv = T_view_lidar * points[k];
      Vec2 q;
      if (!view_camera.project(pv, q)) continue;
      if (column_gap) q.x() = (found[k].pixel.x() + found[k].background_x) / Scalar(2);
      if (row_gap) q.y() = (found[k].pixel.y() + found[k].background_y) / Scalar(2);
      points[k] = T_lidar_view * (view_camera.unproject(q) * pv.z());
    }
  }

  // Sub-pixel positions in the view (every edge point won a pixel, so it projects).
  std::vector<Eigen::Vector2d> uv(n);
  for (std::size_t k = 0; k < n; ++k) {
    const Vec3 pv = T_view_lidar * points[k];
    Vec2 q = found[k].pixel;
    view_camera.project(pv, q);
    uv[k] = q.template cast<double>();
  }

  // Neighbours through a grid of radius-sized cells over the view.
  const double radius = options.direction_radius_px / options.detection_scale, r2 = radius * radius;
  const int gw = std::max(1, static_cast<int>(std::ceil(view_camera.width() / radius)));
  const int gh = std::max(1, static_cast<int>(std::ceil(view_camera.height() / radius)));
  const auto cell_of = [&](double v, int cells) {
    return std::clamp(static_cast<int>(std::floor((v + 0.5) / radius)), 0, cells - 1);
  };
  std::vector<std::vector<std::size_t>> grid(static_cast<std::size_t>(gw) * static_cast<std::size_t>(gh));
  for (std::size_t k = 0; k < n; ++k) {
    grid[static_cast<std::size_t>(cell_of(uv[k].y(), gh) * gw + cell_of(uv[k].x(), gw))].push_back(k);
  }

  // Detection pixels are 1 / detection_scale view pixels apart: half of that separates lines.
  const Scalar half_line = Scalar(0.5) / static_cast<Scalar>(options.detection_scale);
  const auto is_row_jump = [&](std::size_t k) { return found[k].background_y == found[k].pixel.y() && found[k].background_x != found[k].pixel.x(); };
  // Another kind of jump, or the same scan line: not a neighbour along this point's edge.
  const auto off_its_edge = [&](std::size_t k, std::size_t j) {
    const bool row_jump = is_row_jump(k);
    if (row_jump != is_row_jump(j)) return true;
    return row_jump ? std::abs(found[j].pixel.y() - found[k].pixel.y()) < half_line : std::abs(found[j].pixel.x() - found[k].pixel.x()) < half_line;
  };
  std::vector<Eigen::Vector2d> direction(n);
  std::vector<double> linearity(n);
  std::vector<std::pair<double, std::size_t>> candidates;
  std::vector<std::size_t> neighbours;
  const std::size_t k_max = static_cast<std::size_t>(options.direction_neighbours);
  for (std::size_t k = 0; k < n; ++k) {
    candidates.clear();
    const int cx = cell_of(uv[k].x(), gw), cy = cell_of(uv[k].y(), gh);
    for (int y = std::max(cy - 1, 0); y <= std::min(cy + 1, gh - 1); ++y) {
      for (int x = std::max(cx - 1, 0); x <= std::min(cx + 1, gw - 1); ++x) {
        for (const std::size_t j : grid[static_cast<std::size_t>(y * gw + x)]) {
          if (j == k || (options.direction_across_scan_lines && off_its_edge(k, j))) continue;
          const double d2 = (uv[j] - uv[k]).squaredNorm();
          if (d2 <= r2) candidates.emplace_back(d2, j);
        }
      }
    }
    const std::size_t keep = std::min(k_max, candidates.size());
    std::partial_sort(candidates.begin(), candidates.begin() + static_cast<std::ptrdiff_t>(keep), candidates.end());
    neighbours.clear();
    for (std::size_t i = 0; i < keep; ++i) neighbours.push_back(candidates[i].second);
    detail::edge_pca(uv, k, neighbours, direction[k], linearity[k]);
  }

  // Linearity filter, lowered to keep min_points.
  double threshold = options.min_linearity;
  if (options.min_points > 0) {
    const std::size_t passing =
        static_cast<std::size_t>(std::count_if(linearity.begin(), linearity.end(), [&](double l) { return l >= threshold; }));
    if (passing < static_cast<std::size_t>(options.min_points)) {
      if (n <= static_cast<std::size_t>(options.min_points)) {
        threshold = 0;
      } else {
        std::vector<double> sorted = linearity;
        const auto nth = sorted.begin() + (options.min_points - 1);
        std::nth_element(sorted.begin(), nth, sorted.end(), [](double a, double b) { return a > b; });
        threshold = std::min(threshold, *nth);
      }
    }
  }

  LidarEdges<Scalar> out;
  out.detected = n;
  out.scan_line_gap_deg = scan_line_gap_deg;
  for (std::size_t k = 0; k < n; ++k) {
    if (!(linearity[k] >= threshold)) continue;
    out.points_lidar.push_back(points[k]);
    out.directions.push_back(direction[k].template cast<Scalar>());
    out.linearity.push_back(static_cast<Scalar>(linearity[k]));
    out.range.push_back(points[k].norm());
    out.pixels.push_back(uv[k].template cast<Scalar>());
    out.indices.push_back(found[k].index);
  }
  return out;
}

/// Edge points of one scan seen from T_view_lidar (the front-facing rotation, or an initial
/// guess) with `camera` (a PinholeCamera) enlarged by margin_px; see the file comment. Throws InvalidArgument for bad
/// options, an empty cloud, a non-finite point or transform (from render()).
template <class Cloud, class Camera>
LidarEdges<typename Camera::scalar> lidar_edges(const Cloud& cloud, const Camera& camera, const Isometry3<typename Camera::scalar>& T_view_lidar,
                                                const LidarEdgeOptions& options = {}) {
  Renderer<typename Camera::scalar> renderer;
  return lidar_edges(cloud, camera, T_view_lidar, options, renderer);
}

/// The orientation bin (0..bins-1) of the edge NORMAL of a tangent direction, with
/// image_edges' convention (see the file comment). Throws InvalidArgument for bins < 1 or a
/// zero or non-finite tangent.
inline int orientation_bin(const Eigen::Vector2d& tangent, int bins) {
  if (!all_finite(tangent) || tangent.squaredNorm() == 0) {
    throw InvalidArgument("orientation_bin: tangent must be finite and non-zero");
  }
  return gradient_orientation_bin(-tangent.y(), tangent.x(), bins);  // the normal (-ty, tx)
}

}  // namespace lcec
