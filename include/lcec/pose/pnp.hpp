#pragma once
/// \file
/// Non-minimal absolute pose (PnP) from n >= 4 world points and their undistorted,
/// normalised image points (x/z, y/z), for refits inside RANSAC and for a first pose before
/// the SE(3) refinement.
///
/// Method: SQPnP (G. Terzakis, M. Lourakis, "A Consistently Fast and Globally Optimal
/// Solution to the Perspective-n-Point Problem", ECCV 2020), then a Gauss–Newton polish of
/// the reprojection error. Why SQPnP and not EPnP:
///  - one code path for every configuration: planar and non-planar points, n = 4 included.
///    EPnP needs a separate planar branch (three control points) and its null-space
///    dimension N = 4, which n = 4..5 produce, has no closed-form beta estimate;
///  - it searches every region of SO(3) that can hold the global minimum of its cost, so it
///    does not depend on an approximate linearisation being near the answer;
///  - per-correspondence weights (the IRLS weights of the robust cost) enter the cost
///    directly, as they must for a refit;
///  - its cost after one O(n) pass is fixed-size 9x9 work, independent of n.
///
/// The cost (object-space error, the squared distance of each point from its line of
/// sight): with unit rays b_i and Q_i = I - b_i b_i^T,
///   E(R, t) = sum_i w_i |Q_i (R X_i + t)|^2.
/// For fixed R the optimal t is linear in r = vec(R) (column-major): t = P r with
/// P = -(sum w_i Q_i)^-1 sum w_i Q_i A_i, A_i = [X_i.x I, X_i.y I, X_i.z I], so that
/// E = r^T Omega r, Omega = sum w_i (A_i + P)^T Q_i (A_i + P) (9x9, PSD), the paper's Omega.
/// The minimum over SO(3) is sought from the nearest rotations to +-sqrt(3) e_k of all nine
/// eigenvectors e_k of Omega (the paper's regions; 18 starts), each refined on the
/// manifold: minimise the quadratic model of E over the tangent space of SO(3) (at a
/// feasible point this is the paper's SQP step) plus the curvature of SO(3) while that keeps
/// the model convex, then retract with exp so the iterate stays a rotation (the paper
/// re-projects onto SO(3) instead). Among the local minima the one with the most points in
/// front of the camera, then the lowest E, wins (the object-space error cannot see the side
/// of the camera; a planar scene always has a mirrored twin). The search stops early once a
/// minimum has every point in front and E at rounding level (noise-free data).
///
/// Then Gauss–Newton on the weighted squared reprojection error on the z = 1 plane, with
/// lcec's left perturbation (core/se3.hpp), accepting steps that lower it (and steps below
/// sqrt(eps), where the change is below the cost's own rounding): the result is the weighted
/// least-squares reprojection estimate, what a RANSAC score compares.
///
/// Measured (x86-64, GCC 12 -O3, double): n = 4: ~12 us, n = 100: ~20 us noise-free and
/// ~85 us with 1 px noise (no early stop), n = 1000: ~120 us.
///
/// Precision: the world points are centred and scaled to unit RMS radius first. When
/// Scalar is float, Omega is accumulated, decomposed (symmetric_eigen, 9x9) and
/// minimised in double: in float its near-null eigenvalues would be resolved only to
/// eps * lambda_max ~ 1e-7 lambda_max, not far below the ~1e-6 that one pixel of noise at
/// f = 700 gives, and the sums over n points lose digits. The final reprojection polish,
/// which fixes the answer's accuracy, runs in Scalar.
///
/// Failures never throw (this runs inside RANSAC): the result has ok = false and a reason
/// that starts with "solve_pnp: " and names the problem. No heap allocation except the
/// reason string on failure.

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>
#include <string>
#include <type_traits>
#include <vector>

#include "lcec/core/finite.hpp"
#include "lcec/core/se3.hpp"
#include "lcec/core/symmetric_eigen.hpp"

namespace lcec {

/// Result of solve_pnp: T_camera_world maps world points into the camera frame
/// (p_camera = R p_world + t). When ok is false, T_camera_world is the identity and reason
/// says why; when ok is true, reason is empty.
template <class Scalar>
struct PnpSolution {
  Isometry3<Scalar> T_camera_world = Isometry3<Scalar>::Identity();
  bool ok = false;
  std::string reason;
};

namespace detail {

/// The Scalar of the 9x9 stage: double for float, Scalar otherwise.
template <class Scalar>
using pnp_work_scalar = std::conditional_t<std::is_same_v<Scalar, float>, double, Scalar>;

/// Keeps a parameter out of template argument deduction (std::type_identity is C++20).
template <class T>
struct non_deduced {
  using type = T;
};

template <class Scalar>
PnpSolution<Scalar> pnp_failure(std::string reason) {
  PnpSolution<Scalar> solution;
  solution.reason = "solve_pnp: " + std::move(reason);
  return solution;
}

/// The rotation nearest to M in the Frobenius norm: U diag(1, 1, det(U V^T)) V^T.
template <class W>
Eigen::Matrix<W, 3, 3> nearest_rotation(const Eigen::Matrix<W, 3, 3>& M) {
  const Eigen::JacobiSVD<Eigen::Matrix<W, 3, 3>> svd(M, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix<W, 3, 3> U = svd.matrixU();
  const Eigen::Matrix<W, 3, 3> V = svd.matrixV();
  if ((U * V.transpose()).determinant() < W(0)) U.col(2) = -U.col(2);
  return U * V.transpose();
}

/// E(R) = r^T Omega r for r = vec(R), column-major.
template <class W>
W pnp_rotation_cost(const Eigen::Matrix<W, 9, 9>& Omega, const Eigen::Matrix<W, 3, 3>& R) {
  const Eigen::Map<const Eigen::Matrix<W, 9, 1>> r(R.data());
  return r.dot(Omega * r);
}

/// Local minimum of r^T Omega r over SO(3) from R: a Newton step on the tangent space (the
/// SQP step at a feasible point, plus the curvature of SO(3)), R <- exp(omega) R, step
/// halving when the cost rises.
template <class W>
Eigen::Matrix<W, 3, 3> pnp_minimise_rotation(const Eigen::Matrix<W, 9, 9>& Omega, Eigen::Matrix<W, 3, 3> R, W& cost) {
  using Vec3 = Eigen::Matrix<W, 3, 1>;
  using Mat3 = Eigen::Matrix<W, 3, 3>;
  cost = pnp_rotation_cost(Omega, R);
  // Newton converges quadratically: below this step the next one is at rounding level
  const W step_tolerance = std::sqrt(std::numeric_limits<W>::epsilon());
  for (int iteration = 0; iteration < 30; ++iteration) {
    // J = d vec(exp(omega) R) / d omega at 0: columns vec(hat(e_k) R)
    Eigen::Matrix<W, 9, 3> J;
    for (int k = 0; k < 3; ++k) {
      const Mat3 dR = hat<W>(Vec3::Unit(k)) * R;
      J.col(k) = Eigen::Map<const Eigen::Matrix<W, 9, 1>>(dR.data());
    }
    const Eigen::Map<const Eigen::Matrix<W, 9, 1>> r(R.data());
    const Eigen::Matrix<W, 9, 3> OJ = Omega * J;
    const Eigen::Matrix<W, 9, 1> Or = Omega * r;
    Mat3 H = J.transpose() * OJ;
    const Vec3 g = J.transpose() * Or;
    // a whisker of damping keeps H invertible where the minimum is not isolated
    H.diagonal().array() += W(1e-12) * H.trace() + std::numeric_limits<W>::min();
    // Newton: exp(omega) = I + hat(omega) + hat(omega)^2 / 2 + ... adds the curvature term
    // (Omega r) . vec(hat(omega)^2 R) = omega^T (sym(G R^T) - tr(G R^T) I) omega, G = mat(Omega r),
    // which vanishes at a zero-residual minimum; used while the Hessian stays positive
    // definite, else the Gauss–Newton H alone.
    const Mat3 GRt = Eigen::Map<const Mat3>(Or.data()) * R.transpose();
    const Mat3 H_newton = H + W(0.5) * (GRt + GRt.transpose()) - GRt.trace() * Mat3::Identity();
    Vec3 omega;
    const Eigen::LLT<Mat3> llt_newton(H_newton);
    if (llt_newton.info() == Eigen::Success) {
      omega = -llt_newton.solve(g);
    } else {
      const Eigen::LDLT<Mat3> ldlt(H);
      if (ldlt.info() != Eigen::Success) break;
      omega = -ldlt.solve(g);
    }
    if (!all_finite(omega)) break;
    bool improved = false;
    for (int halving = 0; halving < 8; ++halving) {
      const Mat3 R_new = so3_exp<W>(omega) * R;
      const W cost_new = pnp_rotation_cost(Omega, R_new);
      if (cost_new <= cost) {
        R = R_new;
        cost = cost_new;
        improved = true;
        break;
      }
      omega /= W(2);
    }
    if (!improved || omega.norm() < step_tolerance) break;
  }
  return R;
}

/// The solver behind both solve_pnp overloads; `index_of(k)` is the index into the input
/// vectors of the k-th of `count` correspondences used.
template <class Scalar, class IndexOf>
PnpSolution<Scalar> solve_pnp_impl(const std::vector<Eigen::Matrix<Scalar, 3, 1>>& points_world,
                                   const std::vector<Eigen::Matrix<Scalar, 2, 1>>& normalized, std::size_t count,
                                   const IndexOf& index_of, const std::vector<Scalar>* weights) {
  static_assert(std::is_floating_point_v<Scalar>, "solve_pnp: Scalar must be float or double");
  using W = pnp_work_scalar<Scalar>;
  using Vec3w = Eigen::Matrix<W, 3, 1>;
  using Mat3w = Eigen::Matrix<W, 3, 3>;
  using Vec3 = Eigen::Matrix<Scalar, 3, 1>;
  using Vec2 = Eigen::Matrix<Scalar, 2, 1>;
  const Scalar eps = std::numeric_limits<Scalar>::epsilon();

  // --- input checks
  if (points_world.size() != normalized.size()) {
    return pnp_failure<Scalar>("points_world has " + std::to_string(points_world.size()) + " entries but normalized has " +
                               std::to_string(normalized.size()));
  }
  if (weights != nullptr && weights->size() != points_world.size()) {
    return pnp_failure<Scalar>("weights has " + std::to_string(weights->size()) + " entries but points_world has " +
                               std::to_string(points_world.size()));
  }
  if (count < 4) return pnp_failure<Scalar>("needs at least 4 correspondences, got " + std::to_string(count));
  const auto weight_of = [&](std::size_t i) { return weights == nullptr ? W(1) : W((*weights)[i]); };

  // pass 1: finiteness, weights, weighted centroids of the world and image points
  W total_weight = 0;
  std::size_t positive = 0;
  Vec3w centroid = Vec3w::Zero();
  Eigen::Matrix<W, 2, 1> image_centroid = Eigen::Matrix<W, 2, 1>::Zero();
  W coordinate_size = 0;
  for (std::size_t k = 0; k < count; ++k) {
    const std::size_t i = index_of(k);
    if (!all_finite(points_world[i])) return pnp_failure<Scalar>("points_world[" + std::to_string(i) + "] is not finite");
    if (!all_finite(normalized[i])) return pnp_failure<Scalar>("normalized[" + std::to_string(i) + "] is not finite");
    const W w = weight_of(i);
    if (!(w >= W(0)) || !std::isfinite(w)) {
      return pnp_failure<Scalar>("weights[" + std::to_string(i) + "] is negative or not finite");
    }
    if (w == W(0)) continue;
    ++positive;
    total_weight += w;
    centroid += w * points_world[i].template cast<W>();
    image_centroid += w * normalized[i].template cast<W>();
    coordinate_size = std::max(coordinate_size, W(points_world[i].cwiseAbs().maxCoeff()));
  }
  if (positive < 4) {
    return pnp_failure<Scalar>("needs at least 4 correspondences with a positive weight, got " + std::to_string(positive));
  }
  centroid /= total_weight;
  image_centroid /= total_weight;

  // pass 2: spread of the world points (identical, collinear) and of the image points
  Mat3w scatter = Mat3w::Zero();
  W image_spread = 0;
  for (std::size_t k = 0; k < count; ++k) {
    const std::size_t i = index_of(k);
    const W w = weight_of(i);
    if (w == W(0)) continue;
    const Vec3w d = points_world[i].template cast<W>() - centroid;
    scatter += w * d * d.transpose();
    image_spread += w * (normalized[i].template cast<W>() - image_centroid).squaredNorm();
  }
  scatter /= total_weight;
  image_spread /= total_weight;
  const Vec3w spread2 = symmetric_eigen(scatter).values.cwiseMax(W(0));  // ascending
  // rounding-level spread (1000 eps of the coordinates' size) means one repeated point
  const W rounding = W(1000) * W(eps) * std::max(coordinate_size, W(std::numeric_limits<Scalar>::min()));
  if (!(std::sqrt(spread2(2)) > rounding)) return pnp_failure<Scalar>("all world points are identical");
  if (!(std::sqrt(spread2(1) / spread2(2)) > W(std::sqrt(eps)))) {
    return pnp_failure<Scalar>("the world points are collinear (the rotation about their line is not observable)");
  }
  if (!(std::sqrt(image_spread) > W(1000) * W(eps) * (W(1) + image_centroid.norm()))) {
    return pnp_failure<Scalar>("all image points coincide");
  }
  const W scale = std::sqrt(spread2.sum());  // RMS distance from the centroid

  // pass 3: Omega for the centred, scaled points X = (p - centroid) / scale
  Mat3w sum_Q = Mat3w::Zero();
  Eigen::Matrix<W, 3, 9> sum_QA = Eigen::Matrix<W, 3, 9>::Zero();
  Eigen::Matrix<W, 9, 9> Omega = Eigen::Matrix<W, 9, 9>::Zero();
  for (std::size_t k = 0; k < count; ++k) {
    const std::size_t i = index_of(k);
    const W w = weight_of(i);
    if (w == W(0)) continue;
    const Vec3w X = (points_world[i].template cast<W>() - centroid) / scale;
    const Vec3w b = Vec3w(W(normalized[i].x()), W(normalized[i].y()), W(1)).normalized();
    const Mat3w wQ = w * (Mat3w::Identity() - b * b.transpose());
    sum_Q += wQ;
    for (int c = 0; c < 3; ++c) {
      sum_QA.template block<3, 3>(0, 3 * c) += X(c) * wQ;
      // A^T Q A = (X X^T) (x) Q: blocks (c, d) = X_c X_d Q; upper block triangle here
      for (int d = c; d < 3; ++d) Omega.template block<3, 3>(3 * c, 3 * d) += (X(c) * X(d)) * wQ;
    }
  }
  for (int c = 0; c < 3; ++c) {
    for (int d = 0; d < c; ++d) Omega.template block<3, 3>(3 * c, 3 * d) = Omega.template block<3, 3>(3 * d, 3 * c).transpose();
  }
  const Eigen::LLT<Mat3w> sum_Q_llt(sum_Q);
  if (sum_Q_llt.info() != Eigen::Success) return pnp_failure<Scalar>("all image points coincide");
  const Eigen::Matrix<W, 3, 9> P = -sum_Q_llt.solve(sum_QA);  // t = P vec(R)
  // Omega = sum A^T Q A + 2 sum_QA^T P + P^T sum_Q P = sum A^T Q A + sum_QA^T P
  Omega += sum_QA.transpose() * P;
  Omega = (W(0.5) * (Omega + Omega.transpose())).eval();
  if (!all_finite(Omega)) return pnp_failure<Scalar>("the cost matrix is not finite");

  // --- regional minima from +-sqrt(3) e_k of every eigenvector of Omega
  const SymmetricEigen<W, 9> omega_eigen = symmetric_eigen(Omega);
  if (!omega_eigen.ok) return pnp_failure<Scalar>("the eigen decomposition of the cost matrix failed");
  Mat3w best_R = Mat3w::Identity();
  W best_cost = std::numeric_limits<W>::infinity();
  std::size_t best_in_front = 0;
  bool have_best = false;
  Mat3w minima[18];
  int minima_count = 0;
  // a cost at rounding level of Omega's scale cannot be beaten: stop there
  const W negligible_cost = W(1e3) * std::numeric_limits<W>::epsilon() * omega_eigen.values.cwiseAbs().maxCoeff();
  for (int e = 0; e < 9; ++e) {
    for (int sign = -1; sign <= 1; sign += 2) {
      const Eigen::Matrix<W, 9, 1> v = (W(sign) * std::sqrt(W(3))) * omega_eigen.vectors.col(e);
      const Mat3w R0 = nearest_rotation<W>(Eigen::Map<const Mat3w>(v.data()));
      W cost = 0;
      const Mat3w R = pnp_minimise_rotation<W>(Omega, R0, cost);
      if (!all_finite(R) || !std::isfinite(cost)) continue;
      bool seen = false;
      for (int j = 0; j < minima_count && !seen; ++j) seen = (minima[j] - R).norm() < W(1e-9);
      if (seen) continue;
      minima[minima_count++] = R;
      // cheirality: how many points lie in front of the camera along their rays
      const Eigen::Map<const Eigen::Matrix<W, 9, 1>> r(R.data());
      const Vec3w t = P * r;
      std::size_t in_front = 0;
      for (std::size_t k = 0; k < count; ++k) {
        const std::size_t i = index_of(k);
        if (weight_of(i) == W(0)) continue;
        const Vec3w X = (points_world[i].template cast<W>() - centroid) / scale;
        const Vec3w ray(W(normalized[i].x()), W(normalized[i].y()), W(1));
        if (ray.dot(R * X + t) > W(0)) ++in_front;
      }
      if (!have_best || in_front > best_in_front || (in_front == best_in_front && cost < best_cost)) {
        have_best = true;
        best_R = R;
        best_cost = cost;
        best_in_front = in_front;
      }
    }
    if (have_best && best_in_front == positive && best_cost <= negligible_cost) break;
  }
  if (!have_best) return pnp_failure<Scalar>("no local minimum of the cost was found");
  if (best_in_front == 0) return pnp_failure<Scalar>("no pose puts the points in front of the camera");

  // back to world units: p_camera = scale (R X + t_scaled) = R p_world + (scale t_scaled - R centroid)
  const Eigen::Map<const Eigen::Matrix<W, 9, 1>> best_r(best_R.data());
  const Vec3w best_t = scale * (P * best_r) - best_R * centroid;
  Isometry3<Scalar> T = Isometry3<Scalar>::Identity();
  T.linear() = best_R.template cast<Scalar>();
  T.translation() = best_t.template cast<Scalar>();

  // --- Gauss–Newton on the weighted reprojection error, in Scalar, left perturbation
  const auto reprojection_cost = [&](const Isometry3<Scalar>& T_test) {
    Scalar sum = 0;
    for (std::size_t k = 0; k < count; ++k) {
      const std::size_t i = index_of(k);
      const Scalar w = Scalar(weight_of(i));
      if (w == Scalar(0)) continue;
      const Vec3 p = T_test * points_world[i];
      if (!(p.z() > Scalar(0))) continue;  // behind the camera: left out of the polish
      sum += w * (Vec2(p.x() / p.z(), p.y() / p.z()) - normalized[i]).squaredNorm();
    }
    return sum;
  };
  Scalar cost = reprojection_cost(T);
  for (int iteration = 0; iteration < 10 && cost > Scalar(0); ++iteration) {
    Eigen::Matrix<Scalar, 6, 6> H = Eigen::Matrix<Scalar, 6, 6>::Zero();
    Vector6<Scalar> g = Vector6<Scalar>::Zero();
    for (std::size_t k = 0; k < count; ++k) {
      const std::size_t i = index_of(k);
      const Scalar w = Scalar(weight_of(i));
      if (w == Scalar(0)) continue;
      const Vec3 p = T * points_world[i];
      if (!(p.z() > Scalar(0))) continue;
      const Vec2 residual = Vec2(p.x() / p.z(), p.y() / p.z()) - normalized[i];
      const Eigen::Matrix<Scalar, 2, 6> J = pinhole_projection_jacobian<Scalar>(Scalar(1), Scalar(1), p);
      H.noalias() += w * J.transpose() * J;
      g.noalias() += w * J.transpose() * residual;
    }
    const Eigen::LDLT<Eigen::Matrix<Scalar, 6, 6>> ldlt(H);
    if (ldlt.info() != Eigen::Success) break;
    const Vector6<Scalar> delta = -ldlt.solve(g);
    if (!all_finite(delta)) break;
    const Isometry3<Scalar> T_new = perturb_left<Scalar>(T, delta);
    const Scalar cost_new = reprojection_cost(T_new);
    // A step must lower the cost, except a small one (|delta| <= sqrt(eps), rad and m): near
    // the optimum the decrease is below the rounding of the cost itself (each residual is a
    // difference of nearly equal coordinates: ~1000 eps relative), and Gauss–Newton there is
    // in its quadratic regime.
    const Scalar step = delta.norm();
    if (!(cost_new < cost) && !(step <= std::sqrt(eps))) break;
    T = T_new;
    cost = cost_new;
    // once the step is below sqrt(eps)/100 the next one changes nothing that matters
    if (step <= Scalar(0.01) * std::sqrt(eps)) break;
  }
  if (!all_finite(T.matrix())) return pnp_failure<Scalar>("the solver produced a non-finite pose");

  PnpSolution<Scalar> solution;
  solution.T_camera_world = T;
  solution.ok = true;
  return solution;
}

}  // namespace detail

/// T_camera_world from n >= 4 correspondences: world points and their normalised image
/// points (x/z, y/z) on the z = 1 plane, undistorted. `weights` (optional, one per
/// correspondence, >= 0) multiply each squared residual; zero-weight correspondences are
/// ignored. Planar and non-planar points alike, n = 4 included.
///
/// ok = false with a reason, never an exception, for: fewer than 4 (positively weighted)
/// correspondences, sizes that differ, a non-finite point or weight, a negative weight, all
/// world points identical or collinear, all image points coinciding, and no pose that puts
/// any point in front of the camera.
template <class Scalar>
PnpSolution<Scalar> solve_pnp(const std::vector<Eigen::Matrix<Scalar, 3, 1>>& points_world,
                              const std::vector<Eigen::Matrix<Scalar, 2, 1>>& normalized,
                              const std::vector<typename detail::non_deduced<Scalar>::type>* weights = nullptr) {
  return detail::solve_pnp_impl<Scalar>(points_world, normalized, points_world.size(), [](std::size_t k) { return k; }, weights);
}

/// As above on the correspondences `subset` (indices into points_world / normalized), so
/// that RANSAC refits on its inliers without copying. `weights`, when given, is indexed like
/// points_world (weights[subset[k]]), not like subset. An index outside [0, n) gives
/// ok = false; a repeated index counts twice.
template <class Scalar>
PnpSolution<Scalar> solve_pnp(const std::vector<Eigen::Matrix<Scalar, 3, 1>>& points_world,
                              const std::vector<Eigen::Matrix<Scalar, 2, 1>>& normalized, const std::vector<int>& subset,
                              const std::vector<typename detail::non_deduced<Scalar>::type>* weights = nullptr) {
  // sizes that differ are reported by the solver before it reads any index
  const std::size_t n = points_world.size();
  for (std::size_t k = 0; k < subset.size() && normalized.size() == n; ++k) {
    if (subset[k] < 0 || static_cast<std::size_t>(subset[k]) >= n) {
      return detail::pnp_failure<Scalar>("subset[" + std::to_string(k) + "] = " + std::to_string(subset[k]) +
                                         " is outside [0, " + std::to_string(n) + ")");
    }
  }
  return detail::solve_pnp_impl<Scalar>(points_world, normalized, subset.size(),
                                        [&subset](std::size_t k) { return static_cast<std::size_t>(subset[k]); }, weights);
}

}  // namespace lcec
