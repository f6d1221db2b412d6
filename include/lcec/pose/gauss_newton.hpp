#pragma once
/// \file
/// Levenberg–Marquardt on SE(3) with analytic Jacobians and iteratively reweighted least
/// squares (IRLS), over residual terms given as a policy: the joint refinement of Eq. (10)
/// sums the reprojection terms of every scene, and other stages (dense edge alignment) add
/// their own terms to the same solve.
///
/// Conventions (lcec/core/se3.hpp): the refined transform maps points of the terms' source
/// frame into their target frame (T_camera_lidar for ReprojectionTerm); steps delta =
/// [omega; v] act on the left, T <- exp(delta) T, so Jacobians, J^T W J and the covariance
/// are in the target (camera) frame's tangent at the current T.
///
/// Term contract. A term is a copyable type with
///
///     // Adds its robust IRLS normal equations at T to the accumulators (never resets them):
///     //   JtWJ += sum_i w_i J_i^T J_i,  JtWr += sum_i w_i J_i^T r_i  (J_i = d r_i / d delta),
///     //   cost += sum_i rho_i(|r_i|),   count += number of scalar residuals (rows of J) used.
///     // w_i = rho_i'(|r_i|) / |r_i|, so JtWr is the gradient of the cost. Only the upper
///     // triangle of JtWJ is read; a term may leave its lower triangle untouched.
///     template <class S> void accumulate(const Isometry3<S>& T, Eigen::Matrix<S,6,6>& JtWJ,
///                                        Eigen::Matrix<S,6,1>& JtWr, S& cost, int& count) const;
///     // The same robust cost at T, without derivatives (used to test trial steps cheaply):
///     template <class S> S cost(const Isometry3<S>& T) const;
///
/// and optionally
///
///     // sum_i w_i |r_i|^2 at T, for the residual variance of the covariance. Without it the
///     // solver uses 2 cost(T), which is the same thing for plain least squares.
///     template <class S> S weighted_squared_error(const Isometry3<S>& T) const;
///
/// refine_pose() accepts a term, a std::vector of terms, a std::tuple of terms, a
/// std::reference_wrapper to any of these, or a SumOfTerms, nested freely; they are summed
/// in a fixed order (element order, tuple order), so results are reproducible bit for bit.
/// Terms must not throw from accumulate() or cost(); a residual that cannot be evaluated
/// should cost a fixed amount and add no gradient (as ReprojectionTerm does).

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <functional>
#include <limits>
#include <sstream>
#include <string>
#include <tuple>
#include <type_traits>
#include <utility>
#include <vector>

#include "lcec/core/camera.hpp"
#include "lcec/core/error.hpp"
#include "lcec/core/finite.hpp"
#include "lcec/core/se3.hpp"
#include "lcec/core/symmetric_eigen.hpp"
#include "lcec/pose/robust_cost.hpp"

namespace lcec {

namespace detail::lm {

/// A read-only view of contiguous data (C++17 has no std::span). Built from an lvalue
/// std::vector or from {pointer, size}; building it from a temporary vector does not compile,
/// so a term cannot be left pointing at freed memory by accident.
template <class T>
class ConstSpan {
 public:
  ConstSpan() = default;
  ConstSpan(const T* data, std::size_t size) noexcept : data_(data), size_(size) {}
  template <class Allocator>
  ConstSpan(const std::vector<T, Allocator>& values) noexcept : data_(values.data()), size_(values.size()) {}  // NOLINT: implicit on purpose
  template <class Allocator>
  ConstSpan(std::vector<T, Allocator>&&) = delete;  // would dangle

  const T* data() const noexcept { return data_; }
  std::size_t size() const noexcept { return size_; }
  bool empty() const noexcept { return size_ == 0; }
  const T& operator[](std::size_t i) const noexcept { return data_[i]; }

 private:
  const T* data_ = nullptr;
  std::size_t size_ = 0;
};

template <class S>
using Mat6 = Eigen::Matrix<S, 6, 6>;

// ---- compile-time check of the term contract ---------------------------------------------

template <class Term, class S, class = void>
struct has_term_members : std::false_type {};
template <class Term, class S>
struct has_term_members<Term, S,
                        std::void_t<decltype(std::declval<const Term&>().accumulate(
                                        std::declval<const Isometry3<S>&>(), std::declval<Mat6<S>&>(), std::declval<Vector6<S>&>(),
                                        std::declval<S&>(), std::declval<int&>())),
                                    decltype(std::declval<const Term&>().cost(std::declval<const Isometry3<S>&>()))>>
    : std::is_convertible<decltype(std::declval<const Term&>().cost(std::declval<const Isometry3<S>&>())), S> {};

template <class Term, class S, class = void>
struct has_weighted_squared_error : std::false_type {};
template <class Term, class S>
struct has_weighted_squared_error<Term, S,
                                  std::void_t<decltype(std::declval<const Term&>().weighted_squared_error(
                                      std::declval<const Isometry3<S>&>()))>> : std::true_type {};

template <class Loss, class S, class = void>
struct is_loss : std::false_type {};
template <class Loss, class S>
struct is_loss<Loss, S,
               std::void_t<decltype(std::declval<const Loss&>().rho(std::declval<S>())),
                           decltype(std::declval<const Loss&>().weight(std::declval<S>())), decltype(std::declval<const Loss&>().validate())>>
    : std::bool_constant<std::is_convertible_v<decltype(std::declval<const Loss&>().rho(std::declval<S>())), S> &&
                         std::is_convertible_v<decltype(std::declval<const Loss&>().weight(std::declval<S>())), S>> {};

template <class Loss, class S, class = void>
struct has_from_squared_norm : std::false_type {};
template <class Loss, class S>
struct has_from_squared_norm<Loss, S,
                             std::void_t<decltype(std::declval<const Loss&>().from_squared_norm(std::declval<S>(), std::declval<S&>(),
                                                                                                 std::declval<S&>()))>> : std::true_type {};

/// rho and IRLS weight of a loss at the squared residual norm eps2, through the loss's
/// optional from_squared_norm fast path when it has one.
template <class Loss, class S>
inline void evaluate_loss(const Loss& loss, S eps2, S& rho, S& weight) {
  if constexpr (has_from_squared_norm<Loss, S>::value) {
    loss.from_squared_norm(eps2, rho, weight);
  } else {
    const S eps = std::sqrt(eps2);
    rho = static_cast<S>(loss.rho(eps));
    weight = static_cast<S>(loss.weight(eps));
  }
}

template <class Term, class S>
struct is_term : has_term_members<Term, S> {};
template <class Term, class Allocator, class S>
struct is_term<std::vector<Term, Allocator>, S> : is_term<Term, S> {};
template <class... Terms, class S>
struct is_term<std::tuple<Terms...>, S> : std::conjunction<is_term<std::remove_cv_t<std::remove_reference_t<Terms>>, S>...> {};  // make_tuple(std::cref(x)) holds references
template <class Term, class S>
struct is_term<std::reference_wrapper<Term>, S> : is_term<std::remove_const_t<Term>, S> {};

// ---- summing collections of terms ---------------------------------------------------------
// Declarations first: the overloads call each other for nested collections.

template <class Term, class S>
void accumulate_term(const Term& term, const Isometry3<S>& T, Mat6<S>& JtWJ, Vector6<S>& JtWr, S& cost, int& count);
template <class Term, class Allocator, class S>
void accumulate_term(const std::vector<Term, Allocator>& terms, const Isometry3<S>& T, Mat6<S>& JtWJ, Vector6<S>& JtWr, S& cost, int& count);
template <class... Terms, class S>
void accumulate_term(const std::tuple<Terms...>& terms, const Isometry3<S>& T, Mat6<S>& JtWJ, Vector6<S>& JtWr, S& cost, int& count);
template <class Term, class S>
void accumulate_term(const std::reference_wrapper<Term>& term, const Isometry3<S>& T, Mat6<S>& JtWJ, Vector6<S>& JtWr, S& cost, int& count);

template <class Term, class S>
S term_cost(const Term& term, const Isometry3<S>& T);
template <class Term, class Allocator, class S>
S term_cost(const std::vector<Term, Allocator>& terms, const Isometry3<S>& T);
template <class... Terms, class S>
S term_cost(const std::tuple<Terms...>& terms, const Isometry3<S>& T);
template <class Term, class S>
S term_cost(const std::reference_wrapper<Term>& term, const Isometry3<S>& T);

template <class Term, class S>
S term_weighted_squared_error(const Term& term, const Isometry3<S>& T);
template <class Term, class Allocator, class S>
S term_weighted_squared_error(const std::vector<Term, Allocator>& terms, const Isometry3<S>& T);
template <class... Terms, class S>
S term_weighted_squared_error(const std::tuple<Terms...>& terms, const Isometry3<S>& T);
template <class Term, class S>
S term_weighted_squared_error(const std::reference_wrapper<Term>& term, const Isometry3<S>& T);

template <class Term, class S>
void accumulate_term(const Term& term, const Isometry3<S>& T, Mat6<S>& JtWJ, Vector6<S>& JtWr, S& cost, int& count) {
  term.accumulate(T, JtWJ, JtWr, cost, count);
}
template <class Term, class Allocator, class S>
void accumulate_term(const std::vector<Term, Allocator>& terms, const Isometry3<S>& T, Mat6<S>& JtWJ, Vector6<S>& JtWr, S& cost, int& count) {
  for (const Term& term : terms) accumulate_term(term, T, JtWJ, JtWr, cost, count);
}
template <class... Terms, class S>
void accumulate_term(const std::tuple<Terms...>& terms, const Isometry3<S>& T, Mat6<S>& JtWJ, Vector6<S>& JtWr, S& cost, int& count) {
  std::apply([&](const auto&... term) { (accumulate_term(term, T, JtWJ, JtWr, cost, count), ...); }, terms);
}
template <class Term, class S>
void accumulate_term(const std::reference_wrapper<Term>& term, const Isometry3<S>& T, Mat6<S>& JtWJ, Vector6<S>& JtWr, S& cost, int& count) {
  accumulate_term(term.get(), T, JtWJ, JtWr, cost, count);
}

template <class Term, class S>
S term_cost(const Term& term, const Isometry3<S>& T) {
  return static_cast<S>(term.cost(T));
}
template <class Term, class Allocator, class S>
S term_cost(const std::vector<Term, Allocator>& terms, const Isometry3<S>& T) {
  S sum = 0;
  for (const Term& term : terms) sum += term_cost(term, T);
  return sum;
}
template <class... Terms, class S>
S term_cost(const std::tuple<Terms...>& terms, const Isometry3<S>& T) {
  S sum = 0;
  std::apply([&](const auto&... term) { ((sum += term_cost(term, T)), ...); }, terms);
  return sum;
}
template <class Term, class S>
S term_cost(const std::reference_wrapper<Term>& term, const Isometry3<S>& T) {
  return term_cost(term.get(), T);
}

template <class Term, class S>
S term_weighted_squared_error(const Term& term, const Isometry3<S>& T) {
  if constexpr (has_weighted_squared_error<Term, S>::value) {
    return static_cast<S>(term.weighted_squared_error(T));
  } else {
    return S(2) * term_cost(term, T);  // exact for rho = |r|^2 / 2
  }
}
template <class Term, class Allocator, class S>
S term_weighted_squared_error(const std::vector<Term, Allocator>& terms, const Isometry3<S>& T) {
  S sum = 0;
  for (const Term& term : terms) sum += term_weighted_squared_error(term, T);
  return sum;
}
template <class... Terms, class S>
S term_weighted_squared_error(const std::tuple<Terms...>& terms, const Isometry3<S>& T) {
  S sum = 0;
  std::apply([&](const auto&... term) { ((sum += term_weighted_squared_error(term, T)), ...); }, terms);
  return sum;
}
template <class Term, class S>
S term_weighted_squared_error(const std::reference_wrapper<Term>& term, const Isometry3<S>& T) {
  return term_weighted_squared_error(term.get(), T);
}

}  // namespace detail::lm

/// True when Term (or a vector / tuple / reference_wrapper of terms) satisfies the term
/// contract at the top of this header for scalar S.
template <class Term, class S>
inline constexpr bool is_lm_term_v = detail::lm::is_term<Term, S>::value;

/// The sum of several terms of possibly different types (each may itself be a std::vector of
/// terms): e.g. the reprojection terms of all scenes plus a dense edge term. It satisfies
/// the term contract, so sums nest. Terms are held by value (wrap a large collection in
/// std::cref to hold a reference) and summed in argument order.
template <class... Terms>
class SumOfTerms {
 public:
  explicit SumOfTerms(Terms... terms) : terms_(std::move(terms)...) {}

  template <class S>
  void accumulate(const Isometry3<S>& T, Eigen::Matrix<S, 6, 6>& JtWJ, Eigen::Matrix<S, 6, 1>& JtWr, S& cost, int& count) const {
    detail::lm::accumulate_term(terms_, T, JtWJ, JtWr, cost, count);
  }
  template <class S>
  S cost(const Isometry3<S>& T) const {
    return detail::lm::term_cost(terms_, T);
  }
  template <class S>
  S weighted_squared_error(const Isometry3<S>& T) const {
    return detail::lm::term_weighted_squared_error(terms_, T);
  }

  const std::tuple<Terms...>& terms() const noexcept { return terms_; }

 private:
  std::tuple<Terms...> terms_;
};

template <class... Terms>
SumOfTerms(Terms...) -> SumOfTerms<Terms...>;

/// sum_of_terms(a, b, ...) == SumOfTerms<A, B, ...>(a, b, ...).
template <class... Terms>
SumOfTerms<std::decay_t<Terms>...> sum_of_terms(Terms&&... terms) {
  return SumOfTerms<std::decay_t<Terms>...>(std::forward<Terms>(terms)...);
}

/// Sparse reprojection residuals r_i = pi(T_camera_lidar p_i) - u_i (pixels) of 3D-2D
/// correspondences (LiDAR point p_i in metres, measured pixel u_i), under a robust Loss
/// (lcec/pose/robust_cost.hpp) with optional per-correspondence factors f_i > 0:
/// cost_i = f_i rho(|r_i|), IRLS weight f_i rho'(|r_i|) / |r_i|. With DepthWeightedLoss and
/// f_i = depth_weight_factors(...)[i] this is Eq. (8)'s G summed as in Eq. (7) / (10).
///
/// A point the camera does not image at T (behind it, or beyond the lens model's valid
/// radius; camera.project returns false) contributes a fixed cost f_i rho(not_imaged_residual)
/// and no gradient, and is not counted in `count`; num_not_imaged(T) counts them. Points
/// that project outside the image bounds are ordinary residuals.
///
/// The term is a non-owning view: points, pixels and factors must outlive it. The camera and
/// the loss are held by value. Each correspondence adds 2 to `count`.
template <class Scalar, class Camera = PinholeCamera<Scalar>, class Loss = SquaredLoss>
class ReprojectionTerm {
  static_assert(std::is_floating_point_v<Scalar>, "lcec::ReprojectionTerm: Scalar must be float or double");
  static_assert(is_camera_model_v<Camera>,
                "lcec::ReprojectionTerm: Camera is not a camera model (see the member list in lcec/core/camera.hpp)");
  static_assert(std::is_same_v<typename Camera::scalar, Scalar>,
                "lcec::ReprojectionTerm: Camera::scalar must be the term's Scalar; use camera.template cast<Scalar>()");
  static_assert(detail::lm::is_loss<Loss, Scalar>::value,
                "lcec::ReprojectionTerm: Loss needs `template <class S> S rho(S eps) const` and "
                "`template <class S> S weight(S eps) const` and `void validate() const` (see lcec/pose/robust_cost.hpp)");

 public:
  using Vec2 = Eigen::Matrix<Scalar, 2, 1>;
  using Vec3 = Eigen::Matrix<Scalar, 3, 1>;
  using Mat6 = Eigen::Matrix<Scalar, 6, 6>;
  using Vec6 = Eigen::Matrix<Scalar, 6, 1>;
  template <class T>
  using Span = detail::lm::ConstSpan<T>;

  /// `points_lidar[i]` (metres, LiDAR frame) is seen at `pixels[i]`; `loss_factors` is empty
  /// (all 1) or holds one factor per point. Throws InvalidArgument naming the argument when
  /// the sizes disagree or the loss's parameters are bad. NaN coordinates are not checked
  /// here (that would cost a pass per construction): they make the cost NaN, which
  /// refine_pose reports as invalid_input.
  ReprojectionTerm(const Camera& camera, Span<Vec3> points_lidar, Span<Vec2> pixels, const Loss& loss = Loss{},
                   Span<Scalar> loss_factors = {})
      : camera_(camera), points_(points_lidar), pixels_(pixels), factors_(loss_factors), loss_(loss) {
    if (points_.size() != pixels_.size()) {
      throw InvalidArgument("ReprojectionTerm: points_lidar has " + std::to_string(points_.size()) + " entries but pixels has " +
                            std::to_string(pixels_.size()));
    }
    if (!factors_.empty() && factors_.size() != points_.size()) {
      throw InvalidArgument("ReprojectionTerm: loss_factors has " + std::to_string(factors_.size()) + " entries, expected 0 or " +
                            std::to_string(points_.size()));
    }
    if (points_.size() > static_cast<std::size_t>(std::numeric_limits<int>::max() / 2)) {
      throw InvalidArgument("ReprojectionTerm: too many points for an int residual count");
    }
    loss_.validate();
    // default: the image diagonal, the largest error of a point that is seen at all
    set_not_imaged_residual(static_cast<Scalar>(std::hypot(static_cast<double>(camera_.width()), static_cast<double>(camera_.height()))));
  }

  /// The residual norm (pixels) charged to a point that does not project; default the image
  /// diagonal. Throws InvalidArgument unless finite and >= 0.
  void set_not_imaged_residual(Scalar pixels) {
    if (!std::isfinite(pixels) || pixels < 0) {
      throw InvalidArgument("ReprojectionTerm::set_not_imaged_residual: pixels must be finite and >= 0, got " + std::to_string(pixels));
    }
    not_imaged_residual_ = pixels;
    not_imaged_cost_ = loss_.rho(pixels);
  }
  Scalar not_imaged_residual() const noexcept { return not_imaged_residual_; }

  std::size_t size() const noexcept { return points_.size(); }
  const Camera& camera() const noexcept { return camera_; }
  const Loss& loss() const noexcept { return loss_; }

  /// Term contract (see the top of this header).
  template <class S>
  void accumulate(const Isometry3<S>& T_camera_lidar, Eigen::Matrix<S, 6, 6>& JtWJ, Eigen::Matrix<S, 6, 1>& JtWr, S& cost,
                  int& count) const {
    static_assert(std::is_same_v<S, Scalar>, "lcec::ReprojectionTerm: the pose's scalar must be the term's Scalar");
    if constexpr (std::is_same_v<Camera, PinholeCamera<Scalar>>) {
      if (!camera_.has_distortion()) {
        if (factors_.empty()) {
          accumulate_pinhole<false>(T_camera_lidar, JtWJ, JtWr, cost, count);
        } else {
          accumulate_pinhole<true>(T_camera_lidar, JtWJ, JtWr, cost, count);
        }
        return;
      }
    }
    if (factors_.empty()) {
      accumulate_generic<false>(T_camera_lidar, JtWJ, JtWr, cost, count);
    } else {
      accumulate_generic<true>(T_camera_lidar, JtWJ, JtWr, cost, count);
    }
  }

  /// Term contract: sum_i f_i rho(|r_i|) at T_camera_lidar.
  template <class S>
  S cost(const Isometry3<S>& T_camera_lidar) const {
    static_assert(std::is_same_v<S, Scalar>, "lcec::ReprojectionTerm: the pose's scalar must be the term's Scalar");
    Scalar sum = 0;
    visit(
        T_camera_lidar,
        [&](std::size_t i, Scalar eps2) {
          Scalar rho, weight;
          detail::lm::evaluate_loss(loss_, eps2, rho, weight);
          sum += factor(i) * rho;
        },
        [&](std::size_t i) { sum += factor(i) * not_imaged_cost_; });
    return sum;
  }

  /// Optional contract member: sum_i f_i w(|r_i|) |r_i|^2 over the imaged points.
  template <class S>
  S weighted_squared_error(const Isometry3<S>& T_camera_lidar) const {
    static_assert(std::is_same_v<S, Scalar>, "lcec::ReprojectionTerm: the pose's scalar must be the term's Scalar");
    Scalar sum = 0;
    visit(
        T_camera_lidar,
        [&](std::size_t i, Scalar eps2) {
          Scalar rho, weight;
          detail::lm::evaluate_loss(loss_, eps2, rho, weight);
          sum += factor(i) * weight * eps2;
        },
        [](std::size_t) {});
    return sum;
  }

  /// How many points the camera does not image at T_camera_lidar.
  int num_not_imaged(const Isometry3<Scalar>& T_camera_lidar) const {
    int n = 0;
    visit(T_camera_lidar, [](std::size_t, Scalar) {}, [&](std::size_t) { ++n; });
    return n;
  }

  /// Reprojection-error norm |r_i| (pixels) of every point at T_camera_lidar; +infinity for a
  /// point that is not imaged. Allocates: for reports, not for inner loops.
  std::vector<Scalar> residual_norms(const Isometry3<Scalar>& T_camera_lidar) const {
    std::vector<Scalar> norms(points_.size(), std::numeric_limits<Scalar>::infinity());
    visit(T_camera_lidar, [&](std::size_t i, Scalar eps2) { norms[i] = std::sqrt(eps2); }, [](std::size_t) {});
    return norms;
  }

 private:
  Scalar factor(std::size_t i) const noexcept { return factors_.empty() ? Scalar(1) : factors_[i]; }

  // imaged(i, squared residual norm) or not_imaged(i) for every point
  template <class Imaged, class NotImaged>
  void visit(const Isometry3<Scalar>& T_camera_lidar, Imaged&& imaged, NotImaged&& not_imaged) const {
    const Eigen::Matrix<Scalar, 3, 3> R = T_camera_lidar.linear();
    const Vec3 t = T_camera_lidar.translation();
    for (std::size_t i = 0; i < points_.size(); ++i) {
      const Vec3 p_camera = R * points_[i] + t;
      Vec2 uv;
      if (camera_.project(p_camera, uv)) {
        imaged(i, (uv - pixels_[i]).squaredNorm());
      } else if (!all_finite(p_camera)) {
        imaged(i, std::numeric_limits<Scalar>::quiet_NaN());  // a NaN point poisons the cost instead of passing as "not imaged"
      } else {
        not_imaged(i);
      }
    }
  }

  // Any camera model: J_uv_xi from project_with_jacobian, the upper triangle of J^T W J
  // only, local accumulators (so one term's sums do not depend on what the caller has
  // accumulated before).
  template <bool kHasFactors>
  void accumulate_generic(const Isometry3<Scalar>& T_camera_lidar, Mat6& JtWJ, Vec6& JtWr, Scalar& cost, int& count) const {
    const Eigen::Matrix<Scalar, 3, 3> R = T_camera_lidar.linear();
    const Vec3 t = T_camera_lidar.translation();
    Mat6 H = Mat6::Zero();
    Vec6 g = Vec6::Zero();
    Scalar c = 0;
    int n = 0;
    for (std::size_t i = 0; i < points_.size(); ++i) {
      const Scalar f = kHasFactors ? factors_[i] : Scalar(1);
      const Vec3 p_camera = R * points_[i] + t;
      Vec2 uv;
      Eigen::Matrix<Scalar, 2, 6> J_uv_xi;
      if (!project_with_jacobian(camera_, p_camera, uv, J_uv_xi)) {
        // project() rejects NaN as "not imaged"; make it poison the cost so that refine_pose
        // reports invalid_input (checked only on this rare branch)
        c += all_finite(p_camera) ? f * not_imaged_cost_ : std::numeric_limits<Scalar>::quiet_NaN();
        continue;
      }
      const Vec2 r = uv - pixels_[i];
      Scalar rho, w;
      detail::lm::evaluate_loss(loss_, r.squaredNorm(), rho, w);
      c += f * rho;
      w *= f;
      n += 2;
      const Eigen::Matrix<Scalar, 2, 6> Jw = w * J_uv_xi;
      g.noalias() += Jw.transpose() * r;
      add_upper(H, Jw, J_uv_xi, std::make_index_sequence<6>{});
    }
    JtWJ.template triangularView<Eigen::Upper>() += H;
    JtWr += g;
    cost += c;
    count += n;
  }

  // The distortion-free PinholeCamera, written out in scalars. PinholeCamera::project (with
  // its distortion branch) is too large for GCC to inline at -O2, and inside a large loop even
  // Eigen's expression templates stop being inlined; the call and the spills cost half the
  // time. Same acceptance rule (z > kMinDepth) and arithmetic as project(), and the Jacobian
  // of pinhole_projection_jacobian (lcec/core/se3.hpp):
  //   J_u = [-fx x'y', fx (1 + x'^2), -fx y', fx/z, 0, -fx x'/z]
  //   J_v = [-fy (1 + y'^2), fy x'y', fy x', 0, fy/z, -fy y'/z]     (x' = x/z, y' = y/z)
  // whose zeros (J_u[4], J_v[3]) make J^T W J (3, 4) identically 0 and drop a product from
  // nine other entries.
  //
  // Two passes over blocks of kBlock points. Pass 1 projects each point and evaluates the
  // loss (a square root and divisions whose latency a long per-point chain could not hide;
  // short independent iterations let the processor overlap them). Pass 2 builds J and adds
  // w J^T J, J^T w r for two points at a time, each quantity a 2-lane array and every lane
  // loop of length 2, which compilers turn into SSE2 / NEON packed arithmetic without
  // -march=native. A point that is not imaged enters pass 2 with w = 0 and zero geometry
  // (an exact zero contribution). The lanes are summed at the end in a fixed order, so the
  // result is deterministic; it differs from a one-at-a-time sum only by rounding.
  static constexpr int kBlock = 64;
  struct PinholeBlock {
    Scalar xn[kBlock], yn[kBlock], inv_z[kBlock], ru[kBlock], rv[kBlock], w[kBlock];
  };
  struct PinholeLanes {
    Scalar h[21][2] = {};  // upper triangle of J^T W J, row by row: (0,0) (0,1) .. (0,5) (1,1) ..
    Scalar g[6][2] = {};
  };

  // Pass 2 for the block's points j, j + 1.
  static void pinhole_pair(Scalar fx, Scalar fy, const PinholeBlock& b, int j, PinholeLanes& acc) noexcept {
    constexpr int L = 2;
    // every input is copied into a local first: with `b` and `acc` both behind references the
    // compiler would have to assume they alias and keep the accumulation loop scalar
    Scalar a0[L], a1[L], a2[L], a3[L], a5[L], b0[L], b1[L], b2[L], b4[L], b5[L], w[L], ru[L], rv[L];
    for (int l = 0; l < L; ++l) {
      w[l] = b.w[j + l];
      ru[l] = b.ru[j + l];
      rv[l] = b.rv[j + l];
    }
    for (int l = 0; l < L; ++l) {
      const Scalar xn = b.xn[j + l], yn = b.yn[j + l], inv_z = b.inv_z[j + l];
      a0[l] = -fx * xn * yn;
      a1[l] = fx * (Scalar(1) + xn * xn);
      a2[l] = -fx * yn;
      a3[l] = fx * inv_z;
      a5[l] = -a3[l] * xn;
      b0[l] = -fy * (Scalar(1) + yn * yn);
      b1[l] = fy * xn * yn;
      b2[l] = fy * xn;
      b4[l] = fy * inv_z;
      b5[l] = -b4[l] * yn;
    }
    for (int l = 0; l < L; ++l) {
      const Scalar wa0 = w[l] * a0[l], wa1 = w[l] * a1[l], wa2 = w[l] * a2[l], wa3 = w[l] * a3[l], wa5 = w[l] * a5[l];
      const Scalar wb0 = w[l] * b0[l], wb1 = w[l] * b1[l], wb2 = w[l] * b2[l], wb4 = w[l] * b4[l], wb5 = w[l] * b5[l];
      acc.g[0][l] += wa0 * ru[l] + wb0 * rv[l];
      acc.g[1][l] += wa1 * ru[l] + wb1 * rv[l];
      acc.g[2][l] += wa2 * ru[l] + wb2 * rv[l];
      acc.g[3][l] += wa3 * ru[l];
      acc.g[4][l] += wb4 * rv[l];
      acc.g[5][l] += wa5 * ru[l] + wb5 * rv[l];
      acc.h[0][l] += wa0 * a0[l] + wb0 * b0[l];  // (0, 0)
      acc.h[1][l] += wa0 * a1[l] + wb0 * b1[l];
      acc.h[2][l] += wa0 * a2[l] + wb0 * b2[l];
      acc.h[3][l] += wa0 * a3[l];
      acc.h[4][l] += wb0 * b4[l];
      acc.h[5][l] += wa0 * a5[l] + wb0 * b5[l];
      acc.h[6][l] += wa1 * a1[l] + wb1 * b1[l];  // (1, 1)
      acc.h[7][l] += wa1 * a2[l] + wb1 * b2[l];
      acc.h[8][l] += wa1 * a3[l];
      acc.h[9][l] += wb1 * b4[l];
      acc.h[10][l] += wa1 * a5[l] + wb1 * b5[l];
      acc.h[11][l] += wa2 * a2[l] + wb2 * b2[l];  // (2, 2)
      acc.h[12][l] += wa2 * a3[l];
      acc.h[13][l] += wb2 * b4[l];
      acc.h[14][l] += wa2 * a5[l] + wb2 * b5[l];
      acc.h[15][l] += wa3 * a3[l];  // (3, 3); h[16] = (3, 4) stays 0
      acc.h[17][l] += wa3 * a5[l];
      acc.h[18][l] += wb4 * b4[l];  // (4, 4)
      acc.h[19][l] += wb4 * b5[l];
      acc.h[20][l] += wa5 * a5[l] + wb5 * b5[l];  // (5, 5)
    }
  }

  template <bool kHasFactors>
  void accumulate_pinhole(const Isometry3<Scalar>& T_camera_lidar, Mat6& JtWJ, Vec6& JtWr, Scalar& cost, int& count) const {
    constexpr Scalar kMinDepth = PinholeCamera<Scalar>::kMinDepth;
    const Eigen::Matrix<Scalar, 3, 3> R = T_camera_lidar.linear();
    const Scalar r00 = R(0, 0), r01 = R(0, 1), r02 = R(0, 2), r10 = R(1, 0), r11 = R(1, 1), r12 = R(1, 2), r20 = R(2, 0), r21 = R(2, 1),
                 r22 = R(2, 2);
    const Scalar t0 = T_camera_lidar.translation()(0), t1 = T_camera_lidar.translation()(1), t2 = T_camera_lidar.translation()(2);
    const Scalar fx = camera_.fx(), fy = camera_.fy(), cx = camera_.cx(), cy = camera_.cy();
    PinholeLanes acc;
    PinholeBlock block;
    Scalar c = 0;
    int n = 0;
    const std::size_t size = points_.size();
    for (std::size_t start = 0; start < size; start += kBlock) {
      const int m = static_cast<int>(std::min<std::size_t>(kBlock, size - start));
      for (int j = 0; j < m; ++j) {  // pass 1
        const std::size_t i = start + static_cast<std::size_t>(j);
        const Scalar f = kHasFactors ? factors_[i] : Scalar(1);
        const Scalar* p = points_[i].data();
        const Scalar x = r00 * p[0] + r01 * p[1] + r02 * p[2] + t0;
        const Scalar y = r10 * p[0] + r11 * p[1] + r12 * p[2] + t1;
        const Scalar z = r20 * p[0] + r21 * p[1] + r22 * p[2] + t2;
        if (!(z > kMinDepth)) {
          // not imaged: a fixed cost, no gradient. NaN poisons the cost instead (project()
          // would call a NaN point "not imaged") so that refine_pose reports invalid_input.
          const bool finite = std::isfinite(x) && std::isfinite(y) && std::isfinite(z) && std::isfinite(f);
          c += finite ? f * not_imaged_cost_ : std::numeric_limits<Scalar>::quiet_NaN();
          block.xn[j] = block.yn[j] = block.inv_z[j] = block.ru[j] = block.rv[j] = block.w[j] = 0;
          continue;
        }
        const Scalar* uv = pixels_[i].data();
        const Scalar inv_z = Scalar(1) / z;
        const Scalar xn = x * inv_z, yn = y * inv_z;
        const Scalar ru = fx * xn + cx - uv[0], rv = fy * yn + cy - uv[1];
        Scalar rho, w;
        detail::lm::evaluate_loss(loss_, ru * ru + rv * rv, rho, w);
        c += f * rho;
        n += 2;
        block.xn[j] = xn;
        block.yn[j] = yn;
        block.inv_z[j] = inv_z;
        block.ru[j] = ru;
        block.rv[j] = rv;
        block.w[j] = f * w;
      }
      if (m % 2 != 0) {  // pad the pair
        block.xn[m] = block.yn[m] = block.inv_z[m] = block.ru[m] = block.rv[m] = block.w[m] = 0;
      }
      for (int j = 0; j < m; j += 2) pinhole_pair(fx, fy, block, j, acc);  // pass 2
    }
    int e = 0;
    for (int row = 0; row < 6; ++row) {
      for (int col = row; col < 6; ++col, ++e) JtWJ(row, col) += acc.h[e][0] + acc.h[e][1];
      JtWr(row) += acc.g[row][0] + acc.g[row][1];
    }
    cost += c;
    count += n;
  }

  // H(0..B, B) += Jw(:, 0..B)^T J(:, B): column B of the upper triangle, fixed sizes throughout
  template <std::size_t B>
  static EIGEN_STRONG_INLINE void add_upper_column(Mat6& H, const Eigen::Matrix<Scalar, 2, 6>& Jw, const Eigen::Matrix<Scalar, 2, 6>& J) {
    for (int a = 0; a <= static_cast<int>(B); ++a) H(a, B) += Jw(0, a) * J(0, B) + Jw(1, a) * J(1, B);
  }
  template <std::size_t... B>
  static EIGEN_STRONG_INLINE void add_upper(Mat6& H, const Eigen::Matrix<Scalar, 2, 6>& Jw, const Eigen::Matrix<Scalar, 2, 6>& J,
                                            std::index_sequence<B...>) {
    (add_upper_column<B>(H, Jw, J), ...);
  }

  Camera camera_;
  Span<Vec3> points_;
  Span<Vec2> pixels_;
  Span<Scalar> factors_;
  Loss loss_;
  Scalar not_imaged_residual_ = 0;
  Scalar not_imaged_cost_ = 0;
};

template <class Camera, class A1, class A2>
ReprojectionTerm(const Camera&, const std::vector<Eigen::Matrix<typename Camera::scalar, 3, 1>, A1>&,
                 const std::vector<Eigen::Matrix<typename Camera::scalar, 2, 1>, A2>&)
    -> ReprojectionTerm<typename Camera::scalar, Camera, SquaredLoss>;
template <class Camera, class A1, class A2, class Loss>
ReprojectionTerm(const Camera&, const std::vector<Eigen::Matrix<typename Camera::scalar, 3, 1>, A1>&,
                 const std::vector<Eigen::Matrix<typename Camera::scalar, 2, 1>, A2>&, const Loss&)
    -> ReprojectionTerm<typename Camera::scalar, Camera, Loss>;
template <class Camera, class A1, class A2, class Loss, class A3>
ReprojectionTerm(const Camera&, const std::vector<Eigen::Matrix<typename Camera::scalar, 3, 1>, A1>&,
                 const std::vector<Eigen::Matrix<typename Camera::scalar, 2, 1>, A2>&, const Loss&,
                 const std::vector<typename Camera::scalar, A3>&) -> ReprojectionTerm<typename Camera::scalar, Camera, Loss>;

/// Why refine_pose stopped.
enum class LmStatus {
  converged,       ///< a tolerance of LmOptions was met
  max_iterations,  ///< LmOptions::max_iterations passed without meeting a tolerance
  diverged,        ///< a non-finite step, or too many residuals lost (points pushed out of view)
  degenerate,      ///< J^T W J is rank-deficient: the residuals do not fix the 6 DoF
  invalid_input,   ///< a non-finite initial pose or initial cost
};

inline const char* to_string(LmStatus status) noexcept {
  switch (status) {
    case LmStatus::converged: return "converged";
    case LmStatus::max_iterations: return "max_iterations";
    case LmStatus::diverged: return "diverged";
    case LmStatus::degenerate: return "degenerate";
    case LmStatus::invalid_input: return "invalid_input";
  }
  return "unknown";
}

/// Options of refine_pose. Tolerances are relative; for float they are raised to at least
/// 10 epsilon(float) where float rounding would otherwise never meet them.
struct LmOptions {
  /// Most LM iterations (each solves one damped 6x6 system; rejected steps count too).
  int max_iterations = 50;
  /// Converged when an accepted step lowers the cost by less than this fraction of it, or
  /// when the next step (after an accepted one) is predicted by the quadratic model to lower
  /// it by less (so a converged problem stops without trial steps lost to rounding).
  double function_tolerance = 1e-10;
  /// Converged when the step's norm |delta| (rad and m mixed) <= step_tolerance (1 + |t|).
  double step_tolerance = 1e-10;
  /// Converged when max_k |JtWr_k| / sqrt(JtWJ_kk) <= gradient_tolerance sqrt(2 cost): the
  /// Jacobi-scaled gradient is negligible against the residuals.
  double gradient_tolerance = 1e-10;
  /// Initial damping mu: the system solved is (J^T W J + mu diag(J^T W J)) delta = -J^T W r
  /// (Marquardt's scaling, invariant to the units of rotation and translation).
  double initial_damping = 1e-4;
  /// Degenerate when the smallest eigenvalue of the Jacobi-scaled J^T W J (unit diagonal,
  /// eigenvalues in [0, 6]) is below this (raised to 100 epsilon(Scalar)).
  double degeneracy_threshold = 1e-10;
  /// Diverged when the scalar residuals used fall below (1 - max_lost_fraction) of those
  /// used at the start (a step pushed points behind the camera).
  double max_lost_fraction = 0.5;

  /// Throws InvalidArgument naming the first bad field.
  void validate() const {
    if (max_iterations < 0) throw InvalidArgument("LmOptions::max_iterations must be >= 0, got " + std::to_string(max_iterations));
    const auto check = [](double value, const char* name) {
      if (!(value >= 0) || !std::isfinite(value)) {
        throw InvalidArgument(std::string("LmOptions::") + name + " must be finite and >= 0, got " + std::to_string(value));
      }
    };
    check(function_tolerance, "function_tolerance");
    check(step_tolerance, "step_tolerance");
    check(gradient_tolerance, "gradient_tolerance");
    if (!(initial_damping > 0) || !std::isfinite(initial_damping)) {
      throw InvalidArgument("LmOptions::initial_damping must be finite and > 0, got " + std::to_string(initial_damping));
    }
    if (!(degeneracy_threshold > 0) || !(degeneracy_threshold < 1)) {
      throw InvalidArgument("LmOptions::degeneracy_threshold must be in (0, 1), got " + std::to_string(degeneracy_threshold));
    }
    if (!(max_lost_fraction >= 0 && max_lost_fraction <= 1)) {
      throw InvalidArgument("LmOptions::max_lost_fraction must be in [0, 1], got " + std::to_string(max_lost_fraction));
    }
  }
};

/// What refine_pose found.
template <class Scalar>
struct LmResult {
  using Status = LmStatus;

  /// The refined transform (T_camera_lidar for reprojection terms); T_initial when the
  /// input was invalid or degenerate at the start.
  Isometry3<Scalar> T_refined = Isometry3<Scalar>::Identity();
  int iterations = 0;
  Scalar initial_cost = std::numeric_limits<Scalar>::quiet_NaN();
  Scalar final_cost = std::numeric_limits<Scalar>::quiet_NaN();
  /// Covariance of the tangent [omega (rad); v (m)] of a left perturbation at the solution:
  /// sigma^2 (J^T W J)^-1 with sigma^2 = sum_i w_i |r_i|^2 / (count - 6), the residual
  /// variance estimate. NaN when J^T W J is singular or count <= 6. Checked against the
  /// spread over 200 noise seeds (test_gauss_newton): least squares and Cauchy (with 20 %
  /// outliers) within 10 %; the depth-weighted G of Eq. (8), whose weights fall across the
  /// noise itself, 1.3-1.4x too small per axis (J^T W J overstates its curvature). Take it as
  /// a lower bound for G; CalibrationResult::quality's sigmas come from independent estimates.
  Eigen::Matrix<Scalar, 6, 6> covariance = Eigen::Matrix<Scalar, 6, 6>::Constant(std::numeric_limits<Scalar>::quiet_NaN());
  /// Scalar residuals (rows of J) at the solution: 2 per imaged reprojection point.
  int residuals_used = 0;
  Status status = Status::invalid_input;
  /// What happened, in words (also on success: which tolerance stopped it).
  std::string reason;

  /// True when T is usable: converged, or stopped at max_iterations after only cost-lowering
  /// steps (check `status` to tell them apart).
  bool ok() const noexcept { return status == Status::converged || status == Status::max_iterations; }
};

namespace detail::lm {

template <class S>
struct NormalEquations {
  Mat6<S> JtWJ;
  Vector6<S> JtWr;
  S cost;
  int count;
};

template <class Terms, class S>
void evaluate(const Terms& terms, const Isometry3<S>& T, NormalEquations<S>& out) {
  out.JtWJ.setZero();
  out.JtWr.setZero();
  out.cost = 0;
  out.count = 0;
  accumulate_term(terms, T, out.JtWJ, out.JtWr, out.cost, out.count);
  out.JtWJ.template triangularView<Eigen::StrictlyLower>() = out.JtWJ.transpose();  // symmetrise from the upper triangle
}

/// Eigen-decomposition of the Jacobi-scaled normal matrix D^-1/2 A D^-1/2 (D = diag A), which
/// tells rank deficiency apart from mere bad units. Returns false when a diagonal entry is
/// not positive (a direction no residual sees).
template <class S>
bool scaled_eigen(const Mat6<S>& A, Vector6<S>& inv_sqrt_diag, SymmetricEigen<S, 6>& decomposition) {
  for (int k = 0; k < 6; ++k) {
    if (!(A(k, k) > 0)) return false;
    inv_sqrt_diag(k) = S(1) / std::sqrt(A(k, k));
  }
  const Mat6<S> scaled = inv_sqrt_diag.asDiagonal() * A * inv_sqrt_diag.asDiagonal();
  decomposition = symmetric_eigen(scaled);
  return decomposition.ok;
}

template <class S>
std::string format_number(S value) {
  std::ostringstream out;
  out << static_cast<double>(value);
  return out.str();
}

}  // namespace detail::lm

/// Levenberg–Marquardt with IRLS on SE(3): minimises the terms' total robust cost over T,
/// starting from T_initial, with steps T <- exp(delta) T.
///
/// Each iteration solves (J^T W J + mu diag(J^T W J)) delta = -J^T W r (6x6 Cholesky) with
/// the weights of the current T, and accepts the step only when the cost decreases; mu
/// follows Nielsen's schedule (accept: mu *= max(1/3, 1 - (2 gain - 1)^3); reject:
/// mu *= nu, nu *= 2). After an accepted step the next trial point is evaluated with the
/// full normal equations in one pass (they are needed there if it is accepted); after a
/// rejection, trial points are first tested with the cheaper cost(). Stops (converged) on
/// the first of: Jacobi-scaled gradient, step norm, actual or predicted relative cost
/// decrease below their LmOptions tolerances; else at max_iterations. IRLS on a concave loss
/// (DepthWeightedLoss, Cauchy far out) converges linearly, so those take more iterations
/// (~10 from 2 deg / 10 cm with 1 px noise) than plain least squares (~4).
///
/// Never throws on bad data: a non-finite T_initial or initial cost gives invalid_input,
/// too few residuals or a rank-deficient J^T W J (fewer than 3 points, collinear points,
/// every point behind the camera) gives degenerate, each with a reason. Throws
/// InvalidArgument for bad options. Single-threaded; no heap allocation per iteration
/// (terms that follow the contract allocate nothing either), so the result is the same at
/// any thread count of the caller.
template <class Scalar, class Terms>
LmResult<Scalar> refine_pose(const Isometry3<Scalar>& T_initial, const Terms& terms, const LmOptions& options = {}) {
  static_assert(std::is_floating_point_v<Scalar>, "lcec::refine_pose: Scalar must be float or double");
  static_assert(is_lm_term_v<Terms, Scalar>,
                "lcec::refine_pose: `terms` must provide `void accumulate(const Isometry3<S>&, Matrix<S,6,6>& JtWJ, "
                "Matrix<S,6,1>& JtWr, S& cost, int& count) const` and `S cost(const Isometry3<S>&) const` (or be a "
                "std::vector / std::tuple / SumOfTerms of such terms); see lcec/pose/gauss_newton.hpp");
  options.validate();
  using Mat6 = Eigen::Matrix<Scalar, 6, 6>;
  using Vec6 = Eigen::Matrix<Scalar, 6, 1>;
  using detail::lm::format_number;
  constexpr Scalar kEpsilon = std::numeric_limits<Scalar>::epsilon();
  const Scalar function_tolerance = std::max(static_cast<Scalar>(options.function_tolerance), Scalar(10) * kEpsilon);
  const Scalar step_tolerance = std::max(static_cast<Scalar>(options.step_tolerance), Scalar(10) * kEpsilon);
  const Scalar gradient_tolerance = std::max(static_cast<Scalar>(options.gradient_tolerance), Scalar(10) * kEpsilon);
  const Scalar degeneracy_threshold = std::max(static_cast<Scalar>(options.degeneracy_threshold), Scalar(100) * kEpsilon);
  constexpr Scalar kMaxDamping = Scalar(1e30);
  constexpr Scalar kMinDamping = Scalar(1e-20);

  LmResult<Scalar> result;
  result.T_refined = T_initial;
  if (!all_finite(T_initial.matrix())) {
    result.status = LmStatus::invalid_input;
    result.reason = "T_initial has a non-finite entry";
    return result;
  }

  detail::lm::NormalEquations<Scalar> current, trial;
  detail::lm::evaluate(terms, T_initial, current);
  result.initial_cost = result.final_cost = current.cost;
  result.residuals_used = current.count;
  if (!std::isfinite(current.cost) || !all_finite(current.JtWJ) || !all_finite(current.JtWr)) {
    result.status = LmStatus::invalid_input;
    result.reason = "the cost at T_initial is not finite (" + format_number(current.cost) + "): NaN or infinite input data";
    return result;
  }
  if (current.count == 0) {
    result.status = LmStatus::degenerate;
    result.reason = "no residual at T_initial: every point failed to project (behind the camera or outside the lens model)";
    return result;
  }
  if (current.count < 6) {
    result.status = LmStatus::degenerate;
    result.reason = "only " + std::to_string(current.count) +
                    " scalar residuals at T_initial; 6 degrees of freedom need at least 6 (3 reprojection points)";
    return result;
  }
  const auto rank_problem = [&](const Mat6& A, const char* where) -> std::string {
    Vec6 inv_sqrt_diag;
    SymmetricEigen<Scalar, 6> eigen;
    if (!detail::lm::scaled_eigen(A, inv_sqrt_diag, eigen)) {
      return std::string("J^T W J has a zero diagonal entry ") + where + ": a pose direction no residual constrains";
    }
    const Scalar smallest = eigen.values(0);
    if (!(smallest > degeneracy_threshold)) {
      return std::string("J^T W J is rank-deficient ") + where + " (smallest eigenvalue of the scaled normal matrix " +
             format_number(smallest) + " <= " + format_number(degeneracy_threshold) +
             "): the residuals do not fix all 6 degrees of freedom (collinear points, or too few)";
    }
    return {};
  };
  if (std::string problem = rank_problem(current.JtWJ, "at T_initial"); !problem.empty()) {
    result.status = LmStatus::degenerate;
    result.reason = std::move(problem);
    return result;
  }

  const int initial_count = current.count;
  Isometry3<Scalar> T = T_initial;
  Scalar mu = static_cast<Scalar>(options.initial_damping);
  Scalar nu = 2;
  bool probe_first = false;  // after a rejection, test trial points with cost() first
  LmStatus status = LmStatus::max_iterations;
  std::string reason;
  int iterations = 0;
  for (;;) {
    const Vec6 diag = current.JtWJ.diagonal();
    {
      Scalar scaled_gradient = 0;
      for (int k = 0; k < 6; ++k) {
        if (diag(k) > 0) scaled_gradient = std::max(scaled_gradient, std::abs(current.JtWr(k)) / std::sqrt(diag(k)));
      }
      if (scaled_gradient <= gradient_tolerance * std::sqrt(Scalar(2) * std::max(current.cost, Scalar(0)))) {
        status = LmStatus::converged;
        reason = "gradient below gradient_tolerance";
        break;
      }
    }
    if (iterations >= options.max_iterations) {
      status = LmStatus::max_iterations;
      reason = "max_iterations (" + std::to_string(options.max_iterations) + ") reached";
      break;
    }
    ++iterations;

    // Marquardt scaling, floored so that a weakly seen direction is still damped
    const Scalar diag_floor = diag.maxCoeff() * kEpsilon;
    Vec6 damping;
    for (int k = 0; k < 6; ++k) damping(k) = mu * std::max(diag(k), diag_floor);
    Mat6 A = current.JtWJ;
    A.diagonal() += damping;
    const Eigen::LLT<Mat6> llt(A);
    if (llt.info() != Eigen::Success) {  // only when rounding breaks positive definiteness
      mu *= nu;
      nu *= 2;
      probe_first = true;
      if (mu > kMaxDamping) {
        status = LmStatus::degenerate;
        reason = "the damped normal equations stay indefinite";
        break;
      }
      continue;
    }
    const Vec6 delta = -llt.solve(current.JtWr);
    if (!all_finite(delta)) {
      status = LmStatus::diverged;
      reason = "non-finite step";
      break;
    }
    if (delta.norm() <= step_tolerance * (Scalar(1) + T.translation().norm())) {
      status = LmStatus::converged;
      reason = "step below step_tolerance";
      break;
    }
    const Isometry3<Scalar> T_trial = perturb_left(T, delta);
    // decrease predicted by the damped quadratic model: -(g^T d + d^T A d / 2) = (d^T M d - g^T d) / 2
    const Scalar predicted = (delta.dot(damping.cwiseProduct(delta)) - delta.dot(current.JtWr)) / Scalar(2);

    if (!probe_first && predicted <= function_tolerance * current.cost) {
      // the model, at the damping of an accepted step, promises less than the tolerance
      status = LmStatus::converged;
      reason = "predicted cost decrease below function_tolerance";
      break;
    }

    bool evaluated = false;
    Scalar trial_cost;
    if (probe_first) {
      trial_cost = detail::lm::term_cost(terms, T_trial);
    } else {
      detail::lm::evaluate(terms, T_trial, trial);
      trial_cost = trial.cost;
      evaluated = true;
    }
    const Scalar actual = current.cost - trial_cost;
    if (std::isfinite(trial_cost) && actual > 0) {
      if (!evaluated) detail::lm::evaluate(terms, T_trial, trial);
      if (!all_finite(trial.JtWJ) || !all_finite(trial.JtWr)) {
        status = LmStatus::diverged;
        reason = "non-finite normal equations after a step";
        break;
      }
      const Scalar previous_cost = current.cost;
      T = T_trial;
      std::swap(current, trial);
      const Scalar gain = predicted > 0 ? actual / predicted : Scalar(1);
      const Scalar x = Scalar(2) * gain - Scalar(1);
      const Scalar shrink = Scalar(1) - x * x * x;
      mu = std::max(mu * std::max(Scalar(1) / Scalar(3), shrink), kMinDamping);
      nu = 2;
      probe_first = false;
      if (static_cast<double>(current.count) < (1.0 - options.max_lost_fraction) * static_cast<double>(initial_count)) {
        status = LmStatus::diverged;
        reason = "residuals used fell from " + std::to_string(initial_count) + " to " + std::to_string(current.count) +
                 ": the pose moved points out of the camera's view";
        break;
      }
      if (actual <= function_tolerance * previous_cost) {
        status = LmStatus::converged;
        reason = "relative cost decrease below function_tolerance";
        break;
      }
    } else {
      mu *= nu;
      nu *= 2;
      probe_first = true;
      if (mu > kMaxDamping) {
        status = LmStatus::converged;
        reason = "no cost decrease at maximal damping (a minimum to rounding)";
        break;
      }
    }
  }

  result.T_refined = T;
  result.iterations = iterations;
  result.final_cost = current.cost;
  result.residuals_used = current.count;
  result.status = status;
  result.reason = reason;
  if (status == LmStatus::diverged) return result;

  if (std::string problem = rank_problem(current.JtWJ, "at the solution"); !problem.empty()) {
    result.status = LmStatus::degenerate;
    result.reason = std::move(problem);
    return result;
  }
  if (current.count > 6) {
    Vec6 inv_sqrt_diag;
    SymmetricEigen<Scalar, 6> eigen;
    detail::lm::scaled_eigen(current.JtWJ, inv_sqrt_diag, eigen);  // succeeded in rank_problem
    const Scalar sigma2 = detail::lm::term_weighted_squared_error(terms, T) / static_cast<Scalar>(current.count - 6);
    const Mat6 scaled_inverse = eigen.vectors * eigen.values.cwiseInverse().asDiagonal() * eigen.vectors.transpose();
    result.covariance = sigma2 * (inv_sqrt_diag.asDiagonal() * scaled_inverse * inv_sqrt_diag.asDiagonal());
  }
  return result;
}

}  // namespace lcec
