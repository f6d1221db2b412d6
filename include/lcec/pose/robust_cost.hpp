#pragma once
/// \file
/// Robust losses on a reprojection-error norm, as small policy structs for the pose solvers
/// (lcec/pose/gauss_newton.hpp) and for scoring (RANSAC), and the depth factors of the
/// paper's depth-weighted cost G (Eq. 8, supplement Eq. 15-16).
///
/// Loss contract. A loss is a copyable struct with
///
///     template <class S> S rho(S eps) const;     // cost of a residual norm eps >= 0 (pixels)
///     template <class S> S weight(S eps) const;  // IRLS weight rho'(eps) / eps, finite at 0
///
/// With an IRLS weight w = rho'(eps)/eps, the gradient of sum_j rho(|r_j|) is
/// sum_j w_j J_j^T r_j, so a Gauss-Newton step on the weighted normal equations J^T W J,
/// J^T W r moves along the true gradient of the robust cost. A solver may also give every
/// correspondence j a positive factor f_j: its cost is then f_j rho(eps_j) and its weight
/// f_j weight(eps_j). This is how the depth term (e - K_j) of Eq. (8) enters, and it turns
/// any loss into a weighted one. Losses hold their parameters as double (so the aggregates
/// read `HuberLoss{2.0}`) and evaluate in the residual's scalar type.
///
/// Optional fast path, used by the solvers' inner loops when present:
///
///     template <class S> void from_squared_norm(S eps2, S& rho, S& weight) const;
///
/// rho and weight at once from eps2 = eps^2, which saves the square root of the norm
/// (SquaredLoss and CauchyLoss need none at all) and lets shared subexpressions be computed
/// once. It must agree with rho(sqrt(eps2)) and weight(sqrt(eps2)).

#include <cmath>
#include <cstddef>
#include <limits>
#include <string>
#include <vector>

#include "lcec/core/error.hpp"

namespace lcec {

/// Plain least squares: rho = eps^2 / 2, weight 1. The zero-cost default.
struct SquaredLoss {
  template <class S>
  S rho(S eps) const noexcept {
    return eps * eps / S(2);
  }
  template <class S>
  S weight(S /*eps*/) const noexcept {
    return S(1);
  }
  template <class S>
  void from_squared_norm(S eps2, S& rho_out, S& weight_out) const noexcept {
    rho_out = eps2 / S(2);
    weight_out = S(1);
  }
  void validate() const noexcept {}
};

/// Huber: quadratic up to `delta` pixels, linear beyond.
///   rho = eps^2 / 2                    for eps <= delta
///       = delta (eps - delta / 2)      for eps >  delta
///   weight = 1 for eps <= delta, delta / eps beyond.
struct HuberLoss {
  double delta = 1.0;  ///< pixels; residuals beyond it have a constant influence

  template <class S>
  S rho(S eps) const noexcept {
    const S d = static_cast<S>(delta);
    return eps <= d ? eps * eps / S(2) : d * (eps - d / S(2));
  }
  template <class S>
  S weight(S eps) const noexcept {
    const S d = static_cast<S>(delta);
    return eps <= d ? S(1) : d / eps;
  }
  template <class S>
  void from_squared_norm(S eps2, S& rho_out, S& weight_out) const noexcept {
    const S d = static_cast<S>(delta);
    if (eps2 <= d * d) {
      rho_out = eps2 / S(2);
      weight_out = S(1);
    } else {
      const S eps = std::sqrt(eps2);
      rho_out = d * (eps - d / S(2));
      weight_out = d / eps;
    }
  }
  void validate() const {
    if (!(delta > 0) || !std::isfinite(delta)) throw InvalidArgument("HuberLoss::delta must be finite and > 0, got " + std::to_string(delta));
  }
};

/// Cauchy (Lorentzian): rho = c^2 / 2 log(1 + (eps / c)^2), weight = 1 / (1 + (eps / c)^2).
/// Redescending influence: a residual of 10 c pulls 50x less than one of c.
struct CauchyLoss {
  double c = 2.0;  ///< pixels; the residual at which the weight has halved

  template <class S>
  S rho(S eps) const noexcept {
    const S cs = static_cast<S>(c);
    const S q = eps / cs;
    return cs * cs / S(2) * std::log(S(1) + q * q);  // log, not log1p: glibc's log1p is 2x slower and q^2 < 1e-8 never matters here
  }
  template <class S>
  S weight(S eps) const noexcept {
    const S q = eps / static_cast<S>(c);
    return S(1) / (S(1) + q * q);
  }
  template <class S>
  void from_squared_norm(S eps2, S& rho_out, S& weight_out) const noexcept {
    const S cs = static_cast<S>(c);
    const S q2 = eps2 / (cs * cs);
    rho_out = cs * cs / S(2) * std::log(S(1) + q2);
    weight_out = S(1) / (S(1) + q2);
  }
  void validate() const {
    if (!(c > 0) || !std::isfinite(c)) throw InvalidArgument("CauchyLoss::c must be finite and > 0, got " + std::to_string(c));
  }
};

/// The depth-weighted reprojection cost of the paper, Eq. (8):
///   G(eps_j) = eps_j (e - K_j) / (H + eps_j),
/// split into the per-correspondence factor f_j = e - K_j (depth_weight_factors() below, once
/// per correspondence; pass it to the solver as the per-point loss factor) and the shape
///   rho(eps) = eps_s / (H + eps_s) - guard / (H + guard),   eps_s = sqrt(eps^2 + guard^2),
/// so that f_j rho(eps_j) = G(eps_j) up to the guard and a constant.
///
/// The guard. eps / (H + eps) is concave with a kink at 0 (L1-like): its IRLS weight
/// rho'(eps)/eps = H / (eps (H + eps)^2) is infinite at eps = 0, so a residual that happens
/// to be ~0 would swamp the normal equations. The smooth surrogate eps_s rounds the kink
/// off over |eps| < guard (there the loss is quadratic, ~ eps^2 / (2 guard H)), which keeps
/// the weight finite, H / ((H + guard)^2 guard) at 0, and leaves G unchanged to
/// O(guard^2 / eps) for eps >> guard:
///   rho'(eps)    = H eps / (eps_s (H + eps_s)^2),
///   weight(eps)  = H / (eps_s (H + eps_s)^2).
/// The default guard of 1 px is the scale of pixel-measurement noise: below it the cost is
/// quadratic, i.e. the maximum-likelihood shape for Gaussian noise, and above it G's own
/// shape takes over.
///
/// The constant. eps_s / (H + eps_s) is guard / (H + guard) at eps = 0, not 0. We subtract it
/// so that rho(0) = 0 like every other loss: a solver's relative tolerances then measure
/// what is left to gain (with the constant, a noise-free problem never looks converged in
/// relative terms: 20k points carry a floor of ~3e3 in cost). Differences of the cost, and
/// hence every minimiser and every ranking of poses on the same correspondences, are those
/// of Eq. (8); to compare absolute values with the paper's G, add f_j guard / (H + guard).
///
/// H (pixels) sets where G saturates: G reaches half its bound (e - K_j) at eps = H, and
/// beyond a few H a correspondence's influence rho'(eps) ~ H / eps^2 is negligible. The
/// paper gives no value. The default of 10 px sits above the few-pixel error of a
/// registered correspondence (ARCHITECTURE.md "Data flow": the coarse stage brings the estimate within a few
/// px) and well below the tens to hundreds of pixels of a wrong match, so good matches are
/// in G's steep part and wrong ones in its flat part.
struct DepthWeightedLoss {
  double H = 10.0;     ///< pixels; Eq. (8)'s H
  double guard = 1.0;  ///< pixels; smoothing radius of the kink at eps = 0 (must be > 0)

  template <class S>
  S rho(S eps) const noexcept {
    const S eps_s = smoothed(eps);
    return eps_s / (static_cast<S>(H) + eps_s) - offset<S>();
  }
  template <class S>
  S weight(S eps) const noexcept {
    const S eps_s = smoothed(eps);
    const S h_plus = static_cast<S>(H) + eps_s;
    return static_cast<S>(H) / (eps_s * h_plus * h_plus);
  }
  /// One square root and one division: with inv = 1 / (eps_s (H + eps_s)),
  /// eps_s / (H + eps_s) = eps_s^2 inv and H / (eps_s (H + eps_s)^2) = H eps_s inv^2.
  template <class S>
  void from_squared_norm(S eps2, S& rho_out, S& weight_out) const noexcept {
    const S g = static_cast<S>(guard);
    const S eps_s = std::sqrt(eps2 + g * g);
    const S inv = S(1) / (eps_s * (static_cast<S>(H) + eps_s));
    rho_out = eps_s * eps_s * inv - offset<S>();
    weight_out = static_cast<S>(H) * eps_s * inv * inv;
  }
  /// G(eps) of Eq. (8) for a correspondence with depth factor (e - K_j), with the guard, less
  /// the constant depth_factor guard / (H + guard).
  template <class S>
  S G(S eps, S depth_factor) const noexcept {
    return depth_factor * rho(eps);
  }
  void validate() const {
    if (!(H > 0) || !std::isfinite(H)) throw InvalidArgument("DepthWeightedLoss::H must be finite and > 0, got " + std::to_string(H));
    if (!(guard > 0) || !std::isfinite(guard)) {
      throw InvalidArgument("DepthWeightedLoss::guard must be finite and > 0, got " + std::to_string(guard));
    }
  }

 private:
  template <class S>
  S offset() const noexcept {
    return static_cast<S>(guard / (H + guard));
  }
  template <class S>
  S smoothed(S eps) const noexcept {
    const S g = static_cast<S>(guard);
    return std::sqrt(eps * eps + g * g);
  }
};

/// How depth_weight_factors() chooses the kernel width d_g.
struct DepthFactorOptions {
  /// false (the paper, supplement Eq. 15): d_g = the mean *metric* depth of the
  /// correspondences. true: d_g = the mean *normalised* depth d_bar', so that the kernel's
  /// width is on the same [0, 1] scale as its argument.
  bool normalise_dg = false;

  void validate() const noexcept {}
};

/// The per-correspondence factors f_j = e - K(d'_j, d_bar') of Eq. (8), with (supplement
/// Eq. 15-16)
///   d'_j   = (d_j - d_min) / (d_max - d_min)       normalised depth, [0, 1] inside the view
///   d_bar' = mean_j d'_j                          over the correspondences
///   K_j    = exp(-(d'_j - d_bar')^2 / (2 d_g^2)),  d_g = mean_j d_j (metres), or d_bar'
///                                                  with options.normalise_dg.
/// `depths`: depth (metres, > 0) of each correspondence's LiDAR point in the view;
/// `view_depth_min`, `view_depth_max`: the depth range of all the view's points (the paper's
/// d_min, d_max "of the input point cloud in the virtual camera perspective"). Depths
/// outside the range are not clamped. When d_max == d_min every d' is 0. Each factor lies
/// in [e - 1, e] (1.718 .. 2.718): 1.718 at the mean depth, more away from it, so a
/// correspondence at an unusual depth costs (and pulls) up to e / (e - 1) = 1.58x more.
///
/// As printed, the paper divides a squared *normalised* difference (<= 1) by a *metric*
/// 2 d_g^2: with d_g = 15 m, K >= exp(-1 / 450) = 0.998 for every point, so every factor is
/// within 0.2 % of e - 1 and G reduces to a uniform (e - 1) eps / (H + eps): the depth
/// weighting has no effect. normalise_dg = true makes it act (d_g ~ 0.3: a point 0.3 away
/// from the mean normalised depth gets K = exp(-1/2)). The default follows the paper.
///
/// Throws InvalidArgument naming the argument for a non-finite or non-positive depth or a
/// range with d_max < d_min. An empty `depths` gives an empty result.
template <class Scalar>
std::vector<Scalar> depth_weight_factors(const std::vector<Scalar>& depths, Scalar view_depth_min, Scalar view_depth_max,
                                         const DepthFactorOptions& options = {}) {
  options.validate();
  if (!std::isfinite(view_depth_min) || !std::isfinite(view_depth_max) || !(view_depth_min > 0)) {
    throw InvalidArgument("depth_weight_factors: view_depth_min and view_depth_max must be finite and > 0");
  }
  if (view_depth_max < view_depth_min) {
    throw InvalidArgument("depth_weight_factors: view_depth_max (" + std::to_string(view_depth_max) + ") is below view_depth_min (" +
                          std::to_string(view_depth_min) + ")");
  }
  std::vector<Scalar> factors(depths.size());
  if (depths.empty()) return factors;
  const Scalar range = view_depth_max - view_depth_min;
  double sum_depth = 0, sum_normalised = 0;  // sums in double: views hold up to ~1e5 points
  for (std::size_t j = 0; j < depths.size(); ++j) {
    const Scalar d = depths[j];
    if (!std::isfinite(d) || !(d > 0)) {
      throw InvalidArgument("depth_weight_factors: depths[" + std::to_string(j) + "] must be finite and > 0, got " + std::to_string(d));
    }
    const Scalar normalised = range > 0 ? (d - view_depth_min) / range : Scalar(0);  // supplement Eq. (16)
    factors[j] = normalised;                                                         // d'_j for now
    sum_depth += static_cast<double>(d);
    sum_normalised += static_cast<double>(normalised);
  }
  const double n = static_cast<double>(depths.size());
  const Scalar mean_normalised = static_cast<Scalar>(sum_normalised / n);
  const Scalar d_g = options.normalise_dg ? mean_normalised : static_cast<Scalar>(sum_depth / n);
  const Scalar two_dg2 = Scalar(2) * d_g * d_g;
  const Scalar e = static_cast<Scalar>(2.718281828459045235360287471352662498);
  for (Scalar& f : factors) {
    const Scalar diff = f - mean_normalised;
    // supplement Eq. (15). A zero width (every d' at d_min with normalise_dg) is the limit of
    // a narrow kernel: 1 at the mean, 0 elsewhere.
    const Scalar K = two_dg2 > 0 ? std::exp(-diff * diff / two_dg2) : (diff == 0 ? Scalar(1) : Scalar(0));
    f = e - K;  // Eq. (8)'s factor
  }
  return factors;
}

}  // namespace lcec
