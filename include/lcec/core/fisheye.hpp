#pragma once
/// \file
/// Kannala–Brandt fisheye camera (OpenCV's `cv::fisheye` model, ROS's "equidistant"): a ray
/// at angle theta from the optical axis is imaged at the normalised radius
///   theta_d = theta (1 + k1 theta^2 + k2 theta^4 + k3 theta^6 + k4 theta^8)
/// along its own azimuth, so u = fx theta_d x / r + cx, v = fy theta_d y / r + cy with
/// r = sqrt(x^2 + y^2). Unlike a pinhole it images rays at and beyond 90 degrees (a 190 degree
/// lens: theta up to 95 degrees), so unproject() returns unit rays, not rays with z = 1.
///
/// It satisfies the camera concept of core/camera.hpp. The Calibrator runs its image-side
/// stages on a pinhole view of it (projection/pinhole_view.hpp).

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "lcec/core/camera.hpp"
#include "lcec/core/error.hpp"
#include "lcec/core/finite.hpp"

namespace lcec {

/// The polynomial theta_d(theta) of the Kannala–Brandt model (OpenCV's k1..k4).
template <class Scalar>
struct KannalaBrandtCoefficients {
  Scalar k1 = 0, k2 = 0, k3 = 0, k4 = 0;

  /// 1 + k1 t^2 + k2 t^4 + k3 t^6 + k4 t^8, so that theta_d = theta g(theta).
  Scalar g(Scalar theta) const noexcept {
    const Scalar t2 = theta * theta;
    return Scalar(1) + t2 * (k1 + t2 * (k2 + t2 * (k3 + t2 * k4)));
  }
  Scalar theta_d(Scalar theta) const noexcept { return theta * g(theta); }
  /// d theta_d / d theta.
  Scalar slope(Scalar theta) const noexcept {
    const Scalar t2 = theta * theta;
    return Scalar(1) + t2 * (Scalar(3) * k1 + t2 * (Scalar(5) * k2 + t2 * (Scalar(7) * k3 + t2 * Scalar(9) * k4)));
  }
  /// g'(theta) / theta = 2 k1 + 4 k2 t^2 + 6 k3 t^4 + 8 k4 t^6 (finite at theta = 0).
  Scalar g_prime_over_theta(Scalar theta) const noexcept {
    const Scalar t2 = theta * theta;
    return Scalar(2) * k1 + t2 * (Scalar(4) * k2 + t2 * (Scalar(6) * k3 + t2 * Scalar(8) * k4));
  }
};

/// Kannala–Brandt fisheye camera; see the file comment.
template <class Scalar>
class KannalaBrandtCamera {
 public:
  using scalar = Scalar;
  using Vec2 = Eigen::Matrix<Scalar, 2, 1>;
  using Vec3 = Eigen::Matrix<Scalar, 3, 1>;
  using Mat23 = Eigen::Matrix<Scalar, 2, 3>;
  using Coefficients = KannalaBrandtCoefficients<Scalar>;

  /// Points closer than this to the camera centre (metres) are not imaged.
  static constexpr Scalar kMinRange = Scalar(1e-3);

  KannalaBrandtCamera() = default;

  /// Focal lengths and principal point in pixels, image size in pixels, the coefficients, and
  /// the largest angle between an imaged ray and the optical axis (degrees, < 180; a 190
  /// degree lens: 95). max_incidence_deg = 0 takes the angle of the image's farthest corner.
  /// Throws InvalidArgument naming the bad parameter, and when theta_d(theta) stops
  /// increasing before max_incidence_deg (or, for 0, before the image's farthest corner):
  /// such a model images two rays at one pixel.
  KannalaBrandtCamera(Scalar fx, Scalar fy, Scalar cx, Scalar cy, int width, int height, const Coefficients& coefficients = {},
                      Scalar max_incidence_deg = 0)
      : fx_(fx), fy_(fy), cx_(cx), cy_(cy), width_(width), height_(height), coefficients_(coefficients), max_incidence_deg_(max_incidence_deg) {
    validate_parameters();
    theta_max_ = incidence_limit();
    theta_d_max_ = coefficients_.theta_d(theta_max_);
  }

  Scalar fx() const noexcept { return fx_; }
  Scalar fy() const noexcept { return fy_; }
  Scalar cx() const noexcept { return cx_; }
  Scalar cy() const noexcept { return cy_; }
  int width() const noexcept { return width_; }
  int height() const noexcept { return height_; }
  const Coefficients& coefficients() const noexcept { return coefficients_; }
  /// As given to the constructor (0: from the image).
  Scalar max_incidence_deg() const noexcept { return max_incidence_deg_; }
  /// The largest imaged angle from the optical axis, radians (max_incidence_deg, or the
  /// farthest image corner's angle).
  Scalar max_incidence() const noexcept { return theta_max_; }

  /// The same camera with fx and fy multiplied by s (the rest kept; the incidence limit
  /// is kept as given, so a derived one follows the new image corners).
  KannalaBrandtCamera with_focal_scale(Scalar s) const {
    return KannalaBrandtCamera(fx_ * s, fy_ * s, cx_, cy_, width_, height_, coefficients_, max_incidence_deg_);
  }

  /// The same camera for the image resampled to width x height (resize_area): each axis
  /// scaled by its own exact factor, pixel centres kept (u' + 0.5 = (u + 0.5) s).
  KannalaBrandtCamera resized(int width, int height) const {
    if (width < 1 || height < 1) throw InvalidArgument("KannalaBrandtCamera::resized: size must be positive");
    const Scalar sx = static_cast<Scalar>(width) / static_cast<Scalar>(width_), sy = static_cast<Scalar>(height) / static_cast<Scalar>(height_);
    return KannalaBrandtCamera(fx_ * sx, fy_ * sy, detail::resampled_coordinate(cx_, sx), detail::resampled_coordinate(cy_, sy), width, height,
                               coefficients_, max_incidence_deg_);
  }

  /// True when uv lies on the image (pixel centres 0..width-1 with half-pixel borders).
  bool in_image(const Vec2& uv) const noexcept { return detail::inside_image(uv, width_, height_); }

  /// Pixel of a camera-frame point. Returns false (uv untouched) when the point is not
  /// imaged: closer than kMinRange, or farther than max_incidence() from the optical axis.
  /// Does not check the image bounds: see in_image().
  bool project(const Vec3& p_camera, Vec2& uv) const noexcept {
    Radial radial;
    if (!radial_terms(p_camera, radial, false)) return false;
    uv = Vec2(fx_ * radial.s * p_camera.x() + cx_, fy_ * radial.s * p_camera.y() + cy_);
    return true;
  }

  /// As project(), also giving J_uv_p = d uv / d p_camera (2x3).
  bool project(const Vec3& p_camera, Vec2& uv, Mat23& J_uv_p) const noexcept {
    Radial radial;
    if (!radial_terms(p_camera, radial, true)) return false;
    const Scalar x = p_camera.x(), y = p_camera.y();
    uv = Vec2(fx_ * radial.s * x + cx_, fy_ * radial.s * y + cy_);
    // u = fx s x + cx with s = theta_d / r: du/dx = fx (s + x ds/dx), ds/dx = q x, ds/dy = q y.
    J_uv_p(0, 0) = fx_ * (radial.s + radial.q * x * x);
    J_uv_p(0, 1) = fx_ * radial.q * x * y;
    J_uv_p(0, 2) = fx_ * radial.ds_dz * x;
    J_uv_p(1, 0) = fy_ * radial.q * x * y;
    J_uv_p(1, 1) = fy_ * (radial.s + radial.q * y * y);
    J_uv_p(1, 2) = fy_ * radial.ds_dz * y;
    return true;
  }

  /// Unit ray in the camera frame through pixel uv. NaN when no imaged ray reaches uv
  /// (beyond the image circle of max_incidence()).
  Vec3 unproject(const Vec2& uv) const noexcept {
    const Scalar mx = (uv.x() - cx_) / fx_, my = (uv.y() - cy_) / fy_;
    const Scalar rho_d = std::sqrt(mx * mx + my * my);
    const Scalar nan = std::numeric_limits<Scalar>::quiet_NaN();
    if (!(rho_d <= theta_d_max_ * (Scalar(1) + Scalar(16) * std::numeric_limits<Scalar>::epsilon()))) return Vec3::Constant(nan);
    if (rho_d == Scalar(0)) return Vec3(0, 0, 1);
    const Scalar theta = invert_theta_d(std::min(rho_d, theta_d_max_));
    const Scalar along = std::sin(theta) / rho_d;
    return Vec3(mx * along, my * along, std::cos(theta));
  }

 private:
  struct Radial {
    Scalar s = 0;      // theta_d / r
    Scalar q = 0;      // (ds/dr) / r
    Scalar ds_dz = 0;  // ds/dz
  };

  /// s, and with `derivatives` q and ds/dz, in forms that stay exact as theta -> 0.
  bool radial_terms(const Vec3& p, Radial& out, bool derivatives) const noexcept {
    const Scalar r2 = p.x() * p.x() + p.y() * p.y();
    const Scalar rho2 = r2 + p.z() * p.z();
    if (!(rho2 > kMinRange * kMinRange) || !std::isfinite(static_cast<double>(rho2))) return false;
    const Scalar r = std::sqrt(r2);
    const Scalar theta = std::atan2(r, p.z());
    if (!(theta <= theta_max_)) return false;
    const Scalar g = coefficients_.g(theta);
    out.s = r > 0 ? g * theta / r : g / p.z();  // theta / r -> 1 / z on the axis (theta = 0 there: z > 0)
    if (!derivatives) return true;
    const Scalar rho = std::sqrt(rho2);
    const Scalar sin_theta = std::sin(theta), cos_theta = std::cos(theta);
    // theta / sin(theta), 1 at 0 (r = rho sin(theta)).
    const Scalar theta_over_sin = theta < Scalar(1e-4) ? Scalar(1) + theta * theta / Scalar(6) : theta / sin_theta;
    // ds/dr = (theta_d' z r / rho^2 - theta_d) / r^2, and z r / rho^2 = sin cos. Divided by
    // r^3 = (rho sin)^3, with (sin cos - theta) / theta^3 from its series near 0.
    const Scalar t2 = theta * theta;
    const Scalar cubic = theta < Scalar(0.1)
                             ? Scalar(-2) / Scalar(3) + t2 * (Scalar(2) / Scalar(15) + t2 * (Scalar(-4) / Scalar(315) + t2 * Scalar(2) / Scalar(2835)))
                             : (sin_theta * cos_theta - theta) / (t2 * theta);
    const Scalar sin_cos_over_theta = cos_theta / theta_over_sin;
    const Scalar numerator_over_theta3 = g * cubic + coefficients_.g_prime_over_theta(theta) * sin_cos_over_theta;
    out.q = numerator_over_theta3 * theta_over_sin * theta_over_sin * theta_over_sin / (rho2 * rho);
    out.ds_dz = -coefficients_.slope(theta) / rho2;  // d theta / dz = -r / rho^2; ds/dz = theta_d' (d theta / dz) / r
    return true;
  }

  /// theta in [0, theta_max_] with theta_d(theta) = rho_d (monotonic there: Newton, kept in
  /// a shrinking bracket).
  Scalar invert_theta_d(Scalar rho_d) const noexcept {
    Scalar lo = 0, hi = theta_max_;
    Scalar theta = std::min(rho_d, theta_max_);
    for (int iteration = 0; iteration < 60; ++iteration) {
      const Scalar f = coefficients_.theta_d(theta) - rho_d;
      if (f > 0) hi = theta; else lo = theta;
      const Scalar step = f / coefficients_.slope(theta);
      // Quadratic convergence: a step this small leaves theta exact to rounding (2-3 steps).
      if (std::abs(step) <= Scalar(4) * std::numeric_limits<Scalar>::epsilon() * (Scalar(1) + theta)) return theta - step;
      const Scalar next = theta - step;
      theta = next >= lo && next <= hi ? next : Scalar(0.5) * (lo + hi);
    }
    return theta;
  }

  void validate_parameters() const {
    detail::validate_intrinsics("KannalaBrandtCamera", fx_, fy_, cx_, cy_, width_, height_);
    const auto finite = [](Scalar v) { return std::isfinite(static_cast<double>(v)); };
    const Scalar k[] = {coefficients_.k1, coefficients_.k2, coefficients_.k3, coefficients_.k4};
    for (int i = 0; i < 4; ++i) {
      if (!finite(k[i])) throw InvalidArgument("KannalaBrandtCamera: k" + std::to_string(i + 1) + " must be finite");
    }
    if (!finite(max_incidence_deg_) || max_incidence_deg_ < 0 || !(max_incidence_deg_ < 180)) {
      throw InvalidArgument("KannalaBrandtCamera: max_incidence_deg must be 0 (from the image) or in (0, 180), got " +
                            std::to_string(max_incidence_deg_));
    }
  }

  /// theta_max: the given incidence, or the farthest image corner's; theta_d must increase
  /// up to it. Scanned in steps of 0.05 deg: a fold narrower than that would image two rays
  /// less than a step apart at one pixel, which no lens does.
  Scalar incidence_limit() const {
    constexpr double kPi = 3.14159265358979323846;
    const double step = 0.05 * kPi / 180.0;
    const double given = static_cast<double>(max_incidence_deg_) * kPi / 180.0;
    double corner = 0;  // normalised radius of the farthest image corner
    for (const double u : {-0.5, width_ - 0.5}) {
      for (const double v : {-0.5, height_ - 0.5}) {
        corner = std::max(corner, std::hypot((u - static_cast<double>(cx_)) / static_cast<double>(fx_),
                                             (v - static_cast<double>(cy_)) / static_cast<double>(fy_)));
      }
    }
    const double limit = given > 0 ? given : 179.9 * kPi / 180.0;
    for (double theta = 0;; theta = std::min(limit, theta + step)) {
      const Scalar t = static_cast<Scalar>(theta);
      if (!(coefficients_.slope(t) > 0)) {
        const double radius_px = static_cast<double>(coefficients_.theta_d(t)) * static_cast<double>(std::min(fx_, fy_));
        throw InvalidArgument("KannalaBrandtCamera: theta_d(theta) stops increasing at theta = " + std::to_string(theta * 180.0 / kPi) +
                              " deg (" + std::to_string(radius_px) + " px from the principal point), inside " +
                              (given > 0 ? std::string("max_incidence_deg") : std::string("the image")) +
                              ": the coefficients image two rays at one pixel; give a smaller max_incidence_deg");
      }
      if (given == 0 && static_cast<double>(coefficients_.theta_d(t)) >= corner) {
        return t;  // the farthest corner is reached; the bisection-free step error is < 0.05 deg
      }
      if (theta >= limit) return static_cast<Scalar>(limit);
    }
  }

  Scalar fx_ = 1, fy_ = 1, cx_ = 0, cy_ = 0;
  int width_ = 1, height_ = 1;
  Coefficients coefficients_{};
  Scalar max_incidence_deg_ = 0;
  Scalar theta_max_ = 0, theta_d_max_ = 0;
};

using KannalaBrandtCamerad = KannalaBrandtCamera<double>;
using KannalaBrandtCameraf = KannalaBrandtCamera<float>;

}  // namespace lcec
