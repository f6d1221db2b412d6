#pragma once
/// \file
/// Virtual camera: renders a LiDAR cloud into a LiDAR intensity projection (LIP), a LiDAR
/// depth projection (LDP), a metric depth image and an index map (ARCHITECTURE.md "Projection").
///
/// Rules, written once:
///  - p_virtual = T_virtual_lidar * p_lidar (metres; camera frame x right, y down, z forward).
///  - Points with z <= RenderOptions::z_min (default 0.1 m) are culled first; then points
///    outside the image (camera.in_image: [-0.5, w - 0.5) x [-0.5, h - 0.5)) are culled; only
///    the survivors enter the z-buffer.
///  - Pixel of uv: (floor(u + 0.5), floor(v + 0.5)) — the pixel whose centre is nearest, with
///    the pixel-centre convention of camera.hpp (u = -0.5 belongs to pixel 0; u = w - 0.5 is
///    outside). A point whose u is within rounding of w - 0.5 so that floor(u + 0.5) == w is
///    dropped too.
///  - Nearest point wins per pixel. Depth is compared at float precision (the z-buffer key is
///    (float(z) bits << 32) | hit number, hits numbered in point order); on equal float depth
///    the lower point index wins.
///  - lip = max(intensity, 0) / (max intensity over the points that won a pixel), in [0, 1];
///    0 everywhere when that maximum is <= 0. 0 where empty.
///  - ldp = (z - depth_min) / (depth_max - depth_min) over the winning points, in [0, 1]
///    (0 when all have the same depth); 0 where empty, so the nearest point also reads 0:
///    the index map (-1 = empty), not ldp, says which pixels hold a point.
///  - depth = metric z (float) of the winner, 0 where empty.
///
/// Speed: one pass over the points computing z first (cull), a conservative frustum test
/// before the division, the pinhole arithmetic inline when the camera is an undistorted
/// `PinholeCamera` (the generic `camera.project` otherwise, same result), recording the hits
/// in compact lists; then the 64-bit packed z-buffer over the hits only (with prefetching,
/// since its cache misses dominate), and a `Renderer` that keeps its buffers and only resets
/// the pixels it wrote last time.

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <iterator>
#include <limits>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include "lcec/core/camera.hpp"
#include "lcec/core/error.hpp"
#include "lcec/core/finite.hpp"
#include "lcec/core/image.hpp"
#include "lcec/detail/float_bits.hpp"
#include "lcec/core/point_traits.hpp"
#include "lcec/core/se3.hpp"

namespace lcec {

/// Options of render(). Aggregate with defaults; validate() throws naming the bad field.
struct RenderOptions {
  /// Points with camera-frame z <= z_min (metres) are not imaged. Must be finite and > 0.
  double z_min = 0.1;

  void validate() const {
    if (!std::isfinite(z_min) || !(z_min > 0)) {
      throw InvalidArgument("RenderOptions::z_min must be finite and > 0, got " + std::to_string(z_min));
    }
  }
};

/// What a virtual camera sees. All images are camera-sized, one channel.
template <class Scalar>
struct VirtualView {
  /// Normalised intensity in [0, 1] (see the file comment); 0 where empty.
  Image<float> lip;
  /// Normalised depth in [0, 1] over [depth_min, depth_max]; 0 where empty.
  Image<float> ldp;
  /// Metric camera-frame z in metres; 0 where empty.
  Image<float> depth;
  /// Index (in cloud order) of the point that won the pixel; -1 where empty.
  Image<std::int32_t> index;
  /// Depth range (metres) of the points that won a pixel; 0 when none did.
  Scalar depth_min = 0, depth_max = 0;
  /// Points in front of the camera (z > z_min) that fell inside the image, before the z-buffer.
  int points_imaged = 0;
  /// Pixels that hold a point (number of z-buffer winners).
  int pixels_filled = 0;

  int width() const noexcept { return index.width(); }
  int height() const noexcept { return index.height(); }
};

using VirtualViewd = VirtualView<double>;
using VirtualViewf = VirtualView<float>;

namespace detail {

// A hint only: no effect on results.
template <class T>
inline void prefetch_write(T* address) noexcept {
#if defined(__GNUC__) || defined(__clang__)
  __builtin_prefetch(address, 1);
#else
  (void)address;
#endif
}
}  // namespace detail

/// Renders clouds into virtual views, reusing its buffers between calls: after the first
/// render of a given image size, a render touches only the pixels of the previous view and
/// of the new one (no whole-image clears). Not thread-safe; use one Renderer per thread.
template <class Scalar>
class Renderer {
 public:
  using Vec3 = Eigen::Matrix<Scalar, 3, 1>;
  using Vec2 = Eigen::Matrix<Scalar, 2, 1>;

  Renderer() = default;

  /// Renders `cloud` (any range of points, see point_traits.hpp) seen by `camera` placed at
  /// T_virtual_lidar. The returned view stays valid until the next call.
  /// Throws InvalidArgument for an empty cloud, a non-finite point (naming its index; a
  /// non-finite x, y or z makes the camera z non-finite and is caught by the cull's compares,
  /// the intensity costs one compare), a non-finite transform or bad options. After a throw
  /// the Renderer is still usable.
  template <class Cloud, class Camera>
  const VirtualView<Scalar>& render(const Cloud& cloud, const Camera& camera, const Isometry3<Scalar>& T_virtual_lidar,
                                    const RenderOptions& options = {}) {
    return render_impl<false>(cloud, camera, T_virtual_lidar, options, nullptr);
  }

  /// As render(), skipping the points whose `exclude[i]` is non-zero (e.g. the ground plane's
  /// inlier mask): indices in the view stay those of `cloud`. `exclude` must have one entry per
  /// point.
  template <class Cloud, class Camera>
  const VirtualView<Scalar>& render(const Cloud& cloud, const Camera& camera, const Isometry3<Scalar>& T_virtual_lidar,
                                    const RenderOptions& options, const std::vector<char>& exclude) {
    return render_impl<true>(cloud, camera, T_virtual_lidar, options, &exclude);
  }

  /// The last view rendered.
  const VirtualView<Scalar>& view() const noexcept { return view_; }

  /// Moves the last view out; the next render reallocates.
  VirtualView<Scalar> release() {
    VirtualView<Scalar> out = std::move(view_);
    view_ = VirtualView<Scalar>{};
    zbuffer_.clear();
    touched_.clear();
    return out;
  }

 private:
  static constexpr std::uint64_t kEmpty = ~std::uint64_t(0);

  void prepare(int width, int height) {
    const std::size_t n = static_cast<std::size_t>(width) * static_cast<std::size_t>(height);
    if (view_.index.width() != width || view_.index.height() != height || zbuffer_.size() != n) {
      view_.lip = Image<float>(width, height, 1, 0.0f);
      view_.ldp = Image<float>(width, height, 1, 0.0f);
      view_.depth = Image<float>(width, height, 1, 0.0f);
      view_.index = Image<std::int32_t>(width, height, 1, -1);
      zbuffer_.assign(n, kEmpty);
      touched_.clear();
      return;
    }
    float* lip = view_.lip.data();
    float* ldp = view_.ldp.data();
    float* depth = view_.depth.data();
    std::int32_t* index = view_.index.data();
    const std::size_t m = touched_.size();
    for (std::size_t k = 0; k < m; ++k) {
      if (k + kPrefetch < m) {
        const std::int32_t q = touched_[k + kPrefetch];
        detail::prefetch_write(lip + q);
        detail::prefetch_write(ldp + q);
        detail::prefetch_write(depth + q);
        detail::prefetch_write(index + q);
      }
      const std::int32_t p = touched_[k];
      lip[p] = 0.0f;
      ldp[p] = 0.0f;
      depth[p] = 0.0f;
      index[p] = -1;
    }
    touched_.clear();
  }

  // Leaves the buffers consistent (z-buffer empty, images cleared) before throwing.
  [[noreturn]] void abort_render(const std::string& message) {
    // Phase 1 writes only the hit lists; the images were reset by prepare().
    view_.depth_min = view_.depth_max = 0;
    view_.points_imaged = view_.pixels_filled = 0;
    throw InvalidArgument(message);
  }

  // Phase 1 records a hit in the compact lists (sequential writes only).
  void insert(int px, int py, int width, std::size_t i, Scalar z, float intensity, std::size_t& hits) {
    hit_pixel_[hits] = py * width + px;
    hit_depth_[hits] = static_cast<float>(z);
    hit_index_[hits] = static_cast<std::int32_t>(i);
    hit_intensity_[hits] = intensity;
    ++hits;
  }

  template <bool kMasked, class Cloud, class Camera>
  const VirtualView<Scalar>& render_impl(const Cloud& cloud, const Camera& camera, const Isometry3<Scalar>& T_virtual_lidar,
                                         const RenderOptions& options, const std::vector<char>* exclude) {
    check_camera_model<Camera>();
    using Point = cloud_point_t<Cloud>;
    check_point_type<Point>();
    using Traits = point_traits<Point>;
    static_assert(std::is_same_v<typename Camera::scalar, Scalar>,
                  "lcec: Renderer<Scalar> needs a camera with the same scalar (Camera::scalar == Scalar)");
    options.validate();
    if (!all_finite(T_virtual_lidar.matrix())) throw InvalidArgument("render: T_virtual_lidar has a non-finite entry");
    const std::size_t n = static_cast<std::size_t>(std::distance(std::begin(cloud), std::end(cloud)));
    if (n == 0) throw InvalidArgument("render: the cloud is empty");
    if (n > static_cast<std::size_t>(std::numeric_limits<std::int32_t>::max())) {
      throw InvalidArgument("render: the cloud has more than 2^31 - 1 points");
    }
    if constexpr (kMasked) {
      if (exclude->size() != n) {
        throw InvalidArgument("render: exclude mask has " + std::to_string(exclude->size()) + " entries for " + std::to_string(n) + " points");
      }
    }
    const int width = camera.width(), height = camera.height();
    prepare(width, height);

    const Eigen::Matrix<Scalar, 3, 3> R = T_virtual_lidar.linear();
    const Vec3 t = T_virtual_lidar.translation();
    const Scalar r00 = R(0, 0), r01 = R(0, 1), r02 = R(0, 2), r10 = R(1, 0), r11 = R(1, 1), r12 = R(1, 2), r20 = R(2, 0), r21 = R(2, 1),
                 r22 = R(2, 2), t0 = t.x(), t1 = t.y(), t2 = t.z();
    const Scalar inf = std::numeric_limits<Scalar>::infinity();
    const float inf_f = std::numeric_limits<float>::infinity();
    Scalar z_min = static_cast<Scalar>(options.z_min);
    std::size_t hits = 0;
    if (hit_pixel_.size() < n) {
      hit_pixel_.resize(n);
      hit_depth_.resize(n);
      hit_index_.resize(n);
      hit_intensity_.resize(n);
    }

    const auto bad_point = [&](std::size_t i) {
      abort_render("render: point " + std::to_string(i) + " has a non-finite coordinate or intensity");
    };

    bool fast = false;
    Scalar fx = 0, fy = 0, cx = 0, cy = 0;
    if constexpr (detail::is_pinhole_camera<Camera>::value) {
      fast = !camera.has_distortion();
      fx = camera.fx();
      fy = camera.fy();
      cx = camera.cx();
      cy = camera.cy();
      z_min = std::max(z_min, Camera::kMinDepth);  // the same rule as camera.project
    }

    if (fast) {
      // Conservative frustum (a margin of 1e-3 in normalised coordinates, far above any
      // rounding) so that most out-of-view points skip the division; the exact in_image test
      // follows it.
      const Scalar margin = Scalar(1e-3);
      const Scalar a_lo = (Scalar(-0.5) - cx) / fx - margin, a_hi = (Scalar(width) - Scalar(0.5) - cx) / fx + margin;
      const Scalar b_lo = (Scalar(-0.5) - cy) / fy - margin, b_hi = (Scalar(height) - Scalar(0.5) - cy) / fy + margin;
      const Scalar u_max = Scalar(width) - Scalar(0.5), v_max = Scalar(height) - Scalar(0.5);
      std::size_t i = 0;
      for (const Point& point : cloud) {
        const Scalar x = static_cast<Scalar>(Traits::x(point)), y = static_cast<Scalar>(Traits::y(point)),
                     zl = static_cast<Scalar>(Traits::z(point));
        const float intensity = static_cast<float>(Traits::intensity(point));
        const Scalar z = r20 * x + r21 * y + r22 * zl + t2;
        // A non-finite x, y or z makes z non-finite (NaN, or +-inf): caught by the compares of
        // the cull below at almost no cost; the intensity has its own compare.
        if (!(std::abs(intensity) < inf_f)) bad_point(i);
        if constexpr (kMasked) {
          if ((*exclude)[i]) {
            if (!(std::abs(z) < inf)) bad_point(i);
            ++i;
            continue;
          }
        }
        if (!(z > z_min)) {
          if (!(z > -inf)) bad_point(i);  // NaN or -inf
        } else if (!(z < inf)) {
          bad_point(i);
        } else {
          const Scalar xc = r00 * x + r01 * y + r02 * zl + t0;
          if (xc >= a_lo * z && xc <= a_hi * z) {
            const Scalar yc = r10 * x + r11 * y + r12 * zl + t1;
            if (yc >= b_lo * z && yc <= b_hi * z) {
              // Same arithmetic as PinholeCamera::project.
              const Scalar inv_z = Scalar(1) / z;
              const Scalar u = fx * (xc * inv_z) + cx, v = fy * (yc * inv_z) + cy;
              if (u >= Scalar(-0.5) && v >= Scalar(-0.5) && u < u_max && v < v_max) {
                const int px = static_cast<int>(u + Scalar(0.5)), py = static_cast<int>(v + Scalar(0.5));
                if (px < width && py < height) insert(px, py, width, i, z, intensity, hits);
              }
            }
          }
        }
        ++i;
      }
    } else {
      std::size_t i = 0;
      Vec2 uv;
      for (const Point& point : cloud) {
        const Vec3 p_lidar(static_cast<Scalar>(Traits::x(point)), static_cast<Scalar>(Traits::y(point)), static_cast<Scalar>(Traits::z(point)));
        const float intensity = static_cast<float>(Traits::intensity(point));
        const Scalar z = r20 * p_lidar.x() + r21 * p_lidar.y() + r22 * p_lidar.z() + t2;
        if (!(std::abs(z) < inf) || !(std::abs(intensity) < inf_f)) bad_point(i);
        if constexpr (kMasked) {
          if ((*exclude)[i]) {
            ++i;
            continue;
          }
        }
        if (z > z_min) {
          const Vec3 p_camera = R * p_lidar + t;
          if (camera.project(p_camera, uv) && camera.in_image(uv)) {
            const int px = static_cast<int>(std::floor(uv.x() + Scalar(0.5))), py = static_cast<int>(std::floor(uv.y() + Scalar(0.5)));
            if (px >= 0 && py >= 0 && px < width && py < height) insert(px, py, width, i, z, intensity, hits);
          }
        }
        ++i;
      }
    }

    // Phase 2: z-buffer over the hits. The key is (float depth bits << 32) | hit number;
    // hits are in point order, so the lower hit number is the lower point index.
    std::uint64_t* zbuffer = zbuffer_.data();
    for (std::size_t j = 0; j < hits; ++j) {
      if (j + kPrefetch < hits) detail::prefetch_write(zbuffer + hit_pixel_[j + kPrefetch]);
      const std::uint64_t key = (static_cast<std::uint64_t>(detail::float_bits(hit_depth_[j])) << 32) | static_cast<std::uint64_t>(j);
      std::uint64_t& slot = zbuffer[hit_pixel_[j]];
      if (key < slot) {
        if (slot == kEmpty) touched_.push_back(hit_pixel_[j]);
        slot = key;
      }
    }

    // Phase 3: winners -> images (ranges first), resetting the z-buffer.
    float d_min = std::numeric_limits<float>::infinity(), d_max = 0.0f, i_max = 0.0f;
    for (const std::int32_t p : touched_) {
      const std::size_t j = static_cast<std::size_t>(zbuffer[p] & 0xffffffffu);
      d_min = std::min(d_min, hit_depth_[j]);
      d_max = std::max(d_max, hit_depth_[j]);
      i_max = std::max(i_max, hit_intensity_[j]);
    }
    if (touched_.empty()) d_min = 0.0f;
    const float range = d_max - d_min;
    const float inv_range = range > 0.0f ? 1.0f / range : 0.0f;
    const float inv_i = i_max > 0.0f ? 1.0f / i_max : 0.0f;
    float* lip = view_.lip.data();
    float* ldp = view_.ldp.data();
    float* depth = view_.depth.data();
    std::int32_t* index = view_.index.data();
    const std::size_t m = touched_.size();
    for (std::size_t k = 0; k < m; ++k) {
      if (k + kPrefetch < m) {
        const std::int32_t q = touched_[k + kPrefetch];
        detail::prefetch_write(lip + q);
        detail::prefetch_write(ldp + q);
        detail::prefetch_write(depth + q);
        detail::prefetch_write(index + q);
      }
      const std::int32_t p = touched_[k];
      std::uint64_t& slot = zbuffer[p];
      const std::size_t j = static_cast<std::size_t>(slot & 0xffffffffu);
      const float d = hit_depth_[j];
      index[p] = hit_index_[j];
      depth[p] = d;
      ldp[p] = (d - d_min) * inv_range;
      lip[p] = std::min(1.0f, std::max(0.0f, hit_intensity_[j]) * inv_i);
      slot = kEmpty;
    }
    view_.depth_min = static_cast<Scalar>(d_min);
    view_.depth_max = static_cast<Scalar>(d_max);
    view_.points_imaged = static_cast<int>(hits);
    view_.pixels_filled = static_cast<int>(touched_.size());
    return view_;
  }

  static constexpr std::size_t kPrefetch = 16;  // hits / pixels ahead

  VirtualView<Scalar> view_;
  std::vector<std::uint64_t> zbuffer_;  // kEmpty between calls
  std::vector<std::int32_t> touched_;   // pixels written by the last render
  // Phase-1 hits (points in front and inside the image), in point order.
  std::vector<std::int32_t> hit_pixel_, hit_index_;
  std::vector<float> hit_depth_, hit_intensity_;
};

/// Renders a cloud through a fresh Renderer (convenience; use a Renderer to reuse buffers).
/// See Renderer::render for the rules and errors.
template <class Cloud, class Camera>
VirtualView<typename Camera::scalar> render(const Cloud& cloud, const Camera& camera, const Isometry3<typename Camera::scalar>& T_virtual_lidar,
                                            const RenderOptions& options = {}) {
  Renderer<typename Camera::scalar> renderer;
  renderer.render(cloud, camera, T_virtual_lidar, options);
  return renderer.release();
}

}  // namespace lcec
