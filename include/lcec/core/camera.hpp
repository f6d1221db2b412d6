#pragma once
/// \file
/// Camera models. The stages are templated on the camera type, so another model
/// (KannalaBrandtCamera in core/fisheye.hpp, or one of yours) has to provide these members:
///
///   using scalar;                                   // float or double
///   int width() const; int height() const;          // image size in pixels
///   bool project(const Vec3& p_camera, Vec2& uv) const;                  // false: not imaged
///   bool project(const Vec3& p_camera, Vec2& uv, Mat23& J_uv_p) const;   // + Jacobian
///   Vec3 unproject(const Vec2& uv) const;           // a ray through pixel uv; NaN: none
///   bool in_image(const Vec2& uv) const;            // uv inside [-0.5, size - 0.5)
///
/// PinholeCamera's rays have z = 1; a model that images rays at or beyond 90 degrees from
/// its axis returns unit rays. `is_camera_model_v<C>` checks this at compile time. It is all
/// the Calibrator needs: a model other than PinholeCamera is calibrated through a pinhole view
/// of it (projection/pinhole_view.hpp). Of the single stages, the LiDAR edge extraction
/// (alignment/lidar_edges.hpp) and the edge alignment built on it need a PinholeCamera; the
/// others take any model. Optional:
///
///   C with_focal_scale(Scalar s) const;             // focal lengths times s, the rest kept
///
/// lets the quality verdict test the intrinsics (pipeline/quality.hpp); without it that
/// check is skipped.
///
/// The stages that run in parallel (num_threads != 1) call these const members from several
/// threads at once: a model must be safe to use concurrently through a const reference, as
/// PinholeCamera is (it only reads its parameters).
///
/// Pixel convention: pixel (u, v) = (0, 0) is the centre of the top-left pixel; the image
/// covers [-0.5, width - 0.5) x [-0.5, height - 0.5). Camera frame: x right, y down, z forward.

#include <Eigen/Core>
#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <type_traits>
#include <utility>

#include "lcec/core/error.hpp"
#include "lcec/core/finite.hpp"

namespace lcec {

/// OpenCV's radial-tangential ("plumb bob") distortion on normalised coordinates:
///   x_d = x (1 + k1 r^2 + k2 r^4 + k3 r^6) + 2 p1 x y + p2 (r^2 + 2 x^2)
///   y_d = y (1 + k1 r^2 + k2 r^4 + k3 r^6) + p1 (r^2 + 2 y^2) + 2 p2 x y
template <class Scalar>
struct RadTanDistortion {
  using Vec2 = Eigen::Matrix<Scalar, 2, 1>;
  using Mat22 = Eigen::Matrix<Scalar, 2, 2>;

  Scalar k1 = 0, k2 = 0, p1 = 0, p2 = 0, k3 = 0;

  bool is_identity() const noexcept { return k1 == 0 && k2 == 0 && p1 == 0 && p2 == 0 && k3 == 0; }

  Vec2 distort(const Vec2& n) const noexcept {
    const Scalar x = n.x(), y = n.y();
    const Scalar r2 = x * x + y * y;
    const Scalar radial = Scalar(1) + r2 * (k1 + r2 * (k2 + r2 * k3));
    return {x * radial + Scalar(2) * p1 * x * y + p2 * (r2 + Scalar(2) * x * x),
            y * radial + p1 * (r2 + Scalar(2) * y * y) + Scalar(2) * p2 * x * y};
  }

  /// d distort(n) / d n.
  Mat22 jacobian(const Vec2& n) const noexcept {
    const Scalar x = n.x(), y = n.y();
    const Scalar r2 = x * x + y * y;
    const Scalar radial = Scalar(1) + r2 * (k1 + r2 * (k2 + r2 * k3));
    const Scalar dradial_dr2 = k1 + r2 * (Scalar(2) * k2 + Scalar(3) * r2 * k3);
    Mat22 J;
    J(0, 0) = radial + Scalar(2) * x * x * dradial_dr2 + Scalar(2) * p1 * y + Scalar(6) * p2 * x;
    J(0, 1) = Scalar(2) * x * y * dradial_dr2 + Scalar(2) * p1 * x + Scalar(2) * p2 * y;
    J(1, 0) = Scalar(2) * x * y * dradial_dr2 + Scalar(2) * p1 * x + Scalar(2) * p2 * y;
    J(1, 1) = radial + Scalar(2) * y * y * dradial_dr2 + Scalar(6) * p1 * y + Scalar(2) * p2 * x;
    return J;
  }

  /// Inverse of distort() by Gauss–Newton from n = d. Returns false when it does not
  /// converge (far outside the model's valid region).
  bool undistort(const Vec2& d, Vec2& n) const noexcept {
    n = d;
    if (is_identity()) return true;
    const Scalar tolerance = std::is_same_v<Scalar, float> ? Scalar(1e-7) : Scalar(1e-14);
    for (int iteration = 0; iteration < 50; ++iteration) {
      const Vec2 residual = distort(n) - d;
      if (residual.squaredNorm() <= tolerance * tolerance * (Scalar(1) + d.squaredNorm())) return true;
      const Mat22 J = jacobian(n);
      const Scalar det = J.determinant();
      if (!(std::abs(det) > Scalar(1e-12))) return false;
      n -= J.inverse() * residual;
      if (!all_finite(n)) return false;
    }
    return (distort(n) - d).norm() <= Scalar(10) * tolerance * (Scalar(1) + d.norm());
  }

  /// Largest normalised radius up to which the radial factor r (1 + k1 r^2 + k2 r^4 + k3 r^6)
  /// still grows. Beyond it the polynomial folds back and would image points from far
  /// outside the field of view inside the frame, so `PinholeCamera::project` rejects them.
  Scalar monotonic_radius() const noexcept {
    constexpr Scalar kSearchLimit = Scalar(10);  // tan(84 deg): wider than any pinhole lens
    constexpr int kSteps = 10000;
    for (int i = 1; i <= kSteps; ++i) {
      const Scalar r = kSearchLimit * Scalar(i) / Scalar(kSteps);
      const Scalar r2 = r * r;
      const Scalar slope = Scalar(1) + r2 * (Scalar(3) * k1 + r2 * (Scalar(5) * k2 + r2 * Scalar(7) * k3));
      if (slope <= Scalar(0)) return kSearchLimit * Scalar(i - 1) / Scalar(kSteps);
    }
    return kSearchLimit;
  }
};

namespace detail {

/// uv inside [-0.5, width - 0.5) x [-0.5, height - 0.5): on the image (see the top).
template <class Scalar>
bool inside_image(const Eigen::Matrix<Scalar, 2, 1>& uv, int width, int height) noexcept {
  return uv.x() >= Scalar(-0.5) && uv.y() >= Scalar(-0.5) && uv.x() < Scalar(width) - Scalar(0.5) && uv.y() < Scalar(height) - Scalar(0.5);
}

/// A principal-point coordinate after resampling its axis by `scale`, pixel centres kept
/// (c' + 0.5 = (c + 0.5) scale).
template <class Scalar>
Scalar resampled_coordinate(Scalar c, Scalar scale) noexcept {
  return (c + Scalar(0.5)) * scale - Scalar(0.5);
}

/// Throws InvalidArgument, prefixed by `model`, naming the first bad one of the intrinsics
/// every model shares: focal lengths finite and > 0, principal point finite, size positive.
template <class Scalar>
void validate_intrinsics(const char* model, Scalar fx, Scalar fy, Scalar cx, Scalar cy, int width, int height) {
  const auto finite = [](Scalar v) { return std::isfinite(static_cast<double>(v)); };
  const std::string prefix = std::string(model) + ": ";
  if (!finite(fx) || !(fx > 0)) throw InvalidArgument(prefix + "fx must be finite and > 0, got " + std::to_string(fx));
  if (!finite(fy) || !(fy > 0)) throw InvalidArgument(prefix + "fy must be finite and > 0, got " + std::to_string(fy));
  if (!finite(cx)) throw InvalidArgument(prefix + "cx must be finite");
  if (!finite(cy)) throw InvalidArgument(prefix + "cy must be finite");
  if (width <= 0 || height <= 0) {
    throw InvalidArgument(prefix + "image size must be positive, got " + std::to_string(width) + "x" + std::to_string(height));
  }
}

}  // namespace detail

/// Pinhole camera with optional radial-tangential distortion (all zero: none).
template <class Scalar>
class PinholeCamera {
 public:
  using scalar = Scalar;
  using Vec2 = Eigen::Matrix<Scalar, 2, 1>;
  using Vec3 = Eigen::Matrix<Scalar, 3, 1>;
  using Mat3 = Eigen::Matrix<Scalar, 3, 3>;
  using Mat23 = Eigen::Matrix<Scalar, 2, 3>;
  using Distortion = RadTanDistortion<Scalar>;

  /// Points closer than this along the optical axis (metres) are not imaged.
  static constexpr Scalar kMinDepth = Scalar(1e-3);

  PinholeCamera() = default;

  /// Focal lengths and principal point in pixels, image size in pixels. Throws
  /// InvalidArgument naming the bad parameter.
  PinholeCamera(Scalar fx, Scalar fy, Scalar cx, Scalar cy, int width, int height, const Distortion& distortion = {})
      : fx_(fx), fy_(fy), cx_(cx), cy_(cy), width_(width), height_(height), distortion_(distortion) {
    validate();
    max_radius2_ = distortion_.is_identity() ? Scalar(-1) : distortion_.monotonic_radius() * distortion_.monotonic_radius();
  }

  /// From a 3x3 intrinsic matrix K = [fx s cx; 0 fy cy; 0 0 1] (skew must be zero).
  static PinholeCamera from_matrix(const Mat3& K, int width, int height, const Distortion& distortion = {}) {
    if (!all_finite(K)) throw InvalidArgument("PinholeCamera::from_matrix: K has a non-finite entry");
    if (std::abs(K(0, 1)) > Scalar(1e-9) * std::abs(K(0, 0)) || K(1, 0) != 0 || K(2, 0) != 0 || K(2, 1) != 0 ||
        std::abs(K(2, 2) - Scalar(1)) > Scalar(1e-6)) {
      throw InvalidArgument("PinholeCamera::from_matrix: K must be [fx 0 cx; 0 fy cy; 0 0 1]");
    }
    return PinholeCamera(K(0, 0), K(1, 1), K(0, 2), K(1, 2), width, height, distortion);
  }

  Scalar fx() const noexcept { return fx_; }
  Scalar fy() const noexcept { return fy_; }
  Scalar cx() const noexcept { return cx_; }
  Scalar cy() const noexcept { return cy_; }
  int width() const noexcept { return width_; }
  int height() const noexcept { return height_; }
  const Distortion& distortion() const noexcept { return distortion_; }
  bool has_distortion() const noexcept { return !distortion_.is_identity(); }

  /// The same camera with fx and fy multiplied by s (principal point, size, distortion kept).
  PinholeCamera with_focal_scale(Scalar s) const { return PinholeCamera(fx_ * s, fy_ * s, cx_, cy_, width_, height_, distortion_); }

  Mat3 K() const noexcept {
    Mat3 K = Mat3::Identity();
    K(0, 0) = fx_;
    K(1, 1) = fy_;
    K(0, 2) = cx_;
    K(1, 2) = cy_;
    return K;
  }

  /// The same camera for an image resampled by `factor` (0.5: half size), keeping the
  /// pixel-centre convention. Distortion acts on normalised coordinates and is kept.
  PinholeCamera scaled(Scalar factor) const {
    if (!(factor > 0)) throw InvalidArgument("PinholeCamera::scaled: factor must be > 0");
    const auto scale_size = [factor](int n) { return std::max(1, static_cast<int>(std::lround(static_cast<double>(n * factor)))); };
    return PinholeCamera(fx_ * factor, fy_ * factor, detail::resampled_coordinate(cx_, factor), detail::resampled_coordinate(cy_, factor),
                         scale_size(width_), scale_size(height_), distortion_);
  }

  /// The same camera for the image resampled to width x height (resize_area): each axis
  /// scaled by its own exact factor, pixel centres kept (u' + 0.5 = (u + 0.5) s).
  PinholeCamera resized(int width, int height) const {
    if (width < 1 || height < 1) throw InvalidArgument("PinholeCamera::resized: size must be positive");
    const Scalar sx = static_cast<Scalar>(width) / static_cast<Scalar>(width_), sy = static_cast<Scalar>(height) / static_cast<Scalar>(height_);
    return PinholeCamera(fx_ * sx, fy_ * sy, detail::resampled_coordinate(cx_, sx), detail::resampled_coordinate(cy_, sy), width, height,
                         distortion_);
  }

  /// True when uv lies on the image (pixel centres 0..width-1 with half-pixel borders).
  bool in_image(const Vec2& uv) const noexcept { return detail::inside_image(uv, width_, height_); }

  /// Pixel of a camera-frame point. Returns false (uv untouched) when the point is not
  /// imaged: behind or too close to the camera, or beyond the distortion's valid radius.
  /// Does not check the image bounds: see in_image().
  bool project(const Vec3& p_camera, Vec2& uv) const noexcept {
    if (!(p_camera.z() > kMinDepth)) return false;
    const Scalar inv_z = Scalar(1) / p_camera.z();
    Vec2 n(p_camera.x() * inv_z, p_camera.y() * inv_z);
    if (has_distortion()) {
      if (n.squaredNorm() > max_radius2_) return false;
      n = distortion_.distort(n);
    }
    uv = Vec2(fx_ * n.x() + cx_, fy_ * n.y() + cy_);
    return true;
  }

  /// As project(), also giving J_uv_p = d uv / d p_camera (2x3).
  bool project(const Vec3& p_camera, Vec2& uv, Mat23& J_uv_p) const noexcept {
    if (!(p_camera.z() > kMinDepth)) return false;
    const Scalar inv_z = Scalar(1) / p_camera.z();
    const Vec2 n(p_camera.x() * inv_z, p_camera.y() * inv_z);
    Mat23 J_n_p;
    J_n_p << inv_z, Scalar(0), -n.x() * inv_z, Scalar(0), inv_z, -n.y() * inv_z;
    Vec2 d = n;
    if (has_distortion()) {
      if (n.squaredNorm() > max_radius2_) return false;
      d = distortion_.distort(n);
      J_n_p = distortion_.jacobian(n) * J_n_p;
    }
    uv = Vec2(fx_ * d.x() + cx_, fy_ * d.y() + cy_);
    J_uv_p.row(0) = fx_ * J_n_p.row(0);
    J_uv_p.row(1) = fy_ * J_n_p.row(1);
    return true;
  }

  /// Ray (x, y, 1) in the camera frame through pixel uv, distortion removed. NaN when the
  /// pixel cannot be undistorted (far outside the model's valid region).
  Vec3 unproject(const Vec2& uv) const noexcept {
    const Vec2 d((uv.x() - cx_) / fx_, (uv.y() - cy_) / fy_);
    Vec2 n;
    if (!distortion_.undistort(d, n)) return Vec3::Constant(std::numeric_limits<Scalar>::quiet_NaN());
    return Vec3(n.x(), n.y(), Scalar(1));
  }

  /// The pixel an ideal (distortion-free) camera with the same K would see: removes
  /// lens distortion from a measured pixel, like cv::undistortPoints with P = K.
  Vec2 undistort_pixel(const Vec2& uv) const noexcept {
    const Vec3 ray = unproject(uv);
    return Vec2(fx_ * ray.x() + cx_, fy_ * ray.y() + cy_);
  }

  /// Throws InvalidArgument naming the first bad parameter.
  void validate() const {
    detail::validate_intrinsics("PinholeCamera", fx_, fy_, cx_, cy_, width_, height_);
    const Scalar coefficients[] = {distortion_.k1, distortion_.k2, distortion_.p1, distortion_.p2, distortion_.k3};
    for (Scalar c : coefficients) {
      if (!std::isfinite(static_cast<double>(c))) throw InvalidArgument("PinholeCamera: distortion coefficients must be finite");
    }
  }

  /// The same camera in another scalar type.
  template <class Other>
  PinholeCamera<Other> cast() const {
    RadTanDistortion<Other> d;
    d.k1 = static_cast<Other>(distortion_.k1);
    d.k2 = static_cast<Other>(distortion_.k2);
    d.p1 = static_cast<Other>(distortion_.p1);
    d.p2 = static_cast<Other>(distortion_.p2);
    d.k3 = static_cast<Other>(distortion_.k3);
    return PinholeCamera<Other>(static_cast<Other>(fx_), static_cast<Other>(fy_), static_cast<Other>(cx_), static_cast<Other>(cy_), width_,
                                height_, d);
  }

 private:
  Scalar fx_ = 1, fy_ = 1, cx_ = 0, cy_ = 0;
  int width_ = 1, height_ = 1;
  Distortion distortion_{};
  Scalar max_radius2_ = -1;  // squared monotonic radius; unused without distortion
};

using PinholeCamerad = PinholeCamera<double>;
using PinholeCameraf = PinholeCamera<float>;

namespace detail {
template <class C, class = void>
struct is_camera_model : std::false_type {};
template <class C>
struct is_camera_model<
    C, std::void_t<typename C::scalar, decltype(std::declval<const C&>().width()), decltype(std::declval<const C&>().height()),
                   decltype(std::declval<const C&>().in_image(std::declval<const Eigen::Matrix<typename C::scalar, 2, 1>&>())),
                   decltype(std::declval<const C&>().unproject(std::declval<const Eigen::Matrix<typename C::scalar, 2, 1>&>()))>>
    : std::bool_constant<
          std::is_same_v<bool, decltype(std::declval<const C&>().project(std::declval<const Eigen::Matrix<typename C::scalar, 3, 1>&>(),
                                                                           std::declval<Eigen::Matrix<typename C::scalar, 2, 1>&>()))> &&
          std::is_same_v<bool, decltype(std::declval<const C&>().project(std::declval<const Eigen::Matrix<typename C::scalar, 3, 1>&>(),
                                                                           std::declval<Eigen::Matrix<typename C::scalar, 2, 1>&>(),
                                                                           std::declval<Eigen::Matrix<typename C::scalar, 2, 3>&>()))>> {};

template <class C>
struct is_pinhole_camera : std::false_type {};
template <class S>
struct is_pinhole_camera<PinholeCamera<S>> : std::true_type {};

/// d uv / d(x / z, y / z) on the optical axis: a model's focal lengths in pixels (fx, fy
/// exactly for PinholeCamera, with or without distortion). False when the model does not
/// image its axis or its Jacobian there is not a positive diagonal.
template <class Camera>
bool try_axis_focal_lengths(const Camera& camera, Eigen::Matrix<typename Camera::scalar, 2, 1>& focal) {
  using Scalar = typename Camera::scalar;
  Eigen::Matrix<Scalar, 2, 1> uv;
  Eigen::Matrix<Scalar, 2, 3> J;
  if (!camera.project(Eigen::Matrix<Scalar, 3, 1>(0, 0, 1), uv, J) || !(J(0, 0) > 0) || !(J(1, 1) > 0) ||
      !std::isfinite(static_cast<double>(J(0, 0))) || !std::isfinite(static_cast<double>(J(1, 1)))) {
    return false;
  }
  focal = {J(0, 0), J(1, 1)};
  return true;
}

/// try_axis_focal_lengths, throwing InvalidArgument naming `caller` where it is false.
template <class Camera>
Eigen::Matrix<typename Camera::scalar, 2, 1> axis_focal_lengths(const Camera& camera, const char* caller) {
  Eigen::Matrix<typename Camera::scalar, 2, 1> focal;
  if (!try_axis_focal_lengths(camera, focal)) {
    throw InvalidArgument(std::string(caller) + ": the camera model's Jacobian on its optical axis is not a positive diagonal");
  }
  return focal;
}

template <class C, class = void>
struct has_focal_scale : std::false_type {};
template <class C>
struct has_focal_scale<C, std::void_t<decltype(std::declval<const C&>().with_focal_scale(typename C::scalar(1)))>>
    : std::is_same<C, decltype(std::declval<const C&>().with_focal_scale(typename C::scalar(1)))> {};
}  // namespace detail

/// True when C provides the optional `C with_focal_scale(Scalar) const`.
template <class C>
inline constexpr bool has_focal_scale_v = detail::has_focal_scale<C>::value;

/// True when C provides the camera-model members listed at the top of this header.
template <class C>
inline constexpr bool is_camera_model_v = detail::is_camera_model<C>::value;

/// Compile-time check used at every stage boundary that takes a camera.
template <class C>
constexpr void check_camera_model() {
  static_assert(is_camera_model_v<C>,
                "lcec: unsupported camera type. A camera model needs `using scalar`, width(), height(), "
                "bool project(const Vec3&, Vec2&), bool project(const Vec3&, Vec2&, Mat23& J_uv_p), "
                "Vec3 unproject(const Vec2&) and bool in_image(const Vec2&); see lcec/core/camera.hpp.");
}

}  // namespace lcec
