#pragma once
/// \file
/// Minimal absolute pose (P3P): every camera pose that sees three known world points along
/// three given rays, by Lambda Twist (M. Persson, K. Nordberg, "Lambda Twist: An Accurate
/// Fast Robust Perspective Three Point (P3P) Solver", ECCV 2018).
///
/// The unknowns are the depths Lambda = (l1, l2, l3) along the unit rays y_i, with
/// l_i y_i = R x_i + t. Rigidity gives three quadrics in Lambda
///   Lambda^T M_ij Lambda = a_ij,   a_ij = |x_i - x_j|^2,   b_ij = y_i . y_j,
///   M_12 = [1 -b12 0; -b12 1 0; 0 0 0], and alike for 13 and 23.
/// Eliminating the right-hand sides gives two homogeneous conics D1 = a23 M12 - a12 M23 and
/// D2 = a23 M13 - a13 M23. Their pencil D1 + gamma D2 holds a degenerate member
/// (det = 0, a cubic in gamma) that factors into two lines (planes through the
/// origin in Lambda space); each line meets the conic D1 (or D2) in at most two points, so
/// all (<= 4) solutions come from two quadratics and no quartic is ever formed. Each root is
/// then refined by Newton (Gauss–Newton on a square system) on the three distance
/// constraints, and the pose is read off the two congruent triangles.
///
/// Choices made here (not in the paper):
///  - all real roots of the cubic are computed in closed form (Cardano / trigonometric)
///    and polished by Newton; among them the member whose two non-zero eigenvalues have
///    opposite signs (a real line pair) and the best ratio |sigma_small| / |sigma_large| is
///    used: the most robust split into lines. Any real line pair holds every real solution
///    (the four base points of the pencil lie on each member), so the choice only affects
///    accuracy, never the solution count;
///  - the line/conic intersection is a homogeneous quadratic solved without division by a
///    leading coefficient, so lines parallel to a coordinate axis need no special case;
///  - the rotation is taken from orthonormal frames of the two triangles (exactly a
///    rotation up to rounding) rather than Y X^-1;
///  - a slightly negative discriminant of a line/conic intersection (a near-tangency, where
///    the rounding of the cubic's root decides the sign) is tried as two close roots;
///  - every solution is checked: positive depths, distance constraints met to a relative
///    tolerance, finite pose; roots equal to rounding are reported once.
///
/// Cost: no heap allocation, fixed-size Eigen only; ~0.55 us a call (x86-64, GCC 12 -O3),
/// float and double alike.

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <type_traits>

#include "lcec/core/finite.hpp"
#include "lcec/core/se3.hpp"

namespace lcec {

namespace detail {

/// Real roots of c3 x^3 + c2 x^2 + c1 x + c0, degree dropping when leading coefficients are
/// exactly zero; returns their count (0..3). Closed form (Cardano for one real root, the
/// trigonometric form for three), then two Newton steps each on the original polynomial.
template <class Scalar>
int real_roots_cubic(Scalar c3, Scalar c2, Scalar c1, Scalar c0, Scalar* roots) {
  if (c3 == Scalar(0)) {
    if (c2 == Scalar(0)) {
      if (c1 == Scalar(0)) return 0;
      roots[0] = -c0 / c1;
      return 1;
    }
    const Scalar disc = c1 * c1 - Scalar(4) * c2 * c0;
    if (disc < Scalar(0)) return 0;
    // q = -(c1 + sign(c1) sqrt(disc)) / 2 avoids cancellation; roots q / c2 and c0 / q
    const Scalar q = -(c1 + std::copysign(std::sqrt(disc), c1)) / Scalar(2);
    if (q == Scalar(0)) {
      roots[0] = Scalar(0);
      return 1;
    }
    roots[0] = q / c2;
    roots[1] = c0 / q;
    return 2;
  }
  const Scalar a = c2 / c3, b = c1 / c3, c = c0 / c3;
  // x = y - a/3: y^3 + p y + q = 0
  const Scalar a_third = a / Scalar(3);
  const Scalar p = b - a * a_third;
  const Scalar q = Scalar(2) * a_third * a_third * a_third - a_third * b + c;
  const Scalar half_q = q / Scalar(2), third_p = p / Scalar(3);
  const Scalar disc = half_q * half_q + third_p * third_p * third_p;
  int count = 0;
  if (disc > Scalar(0)) {
    // one real root: y = u - p / (3u), with u the larger-magnitude cube root
    const Scalar u = std::cbrt(-half_q - std::copysign(std::sqrt(disc), half_q));
    roots[count++] = (u == Scalar(0) ? Scalar(0) : u - third_p / u) - a_third;
  } else if (third_p == Scalar(0)) {
    roots[count++] = -a_third;  // triple root (disc <= 0 and p = 0 imply q = 0)
  } else {
    // three real roots: y = m cos(phi), m = 2 sqrt(-p/3), cos(3 phi) = (q/2) / (-p/3)^(3/2)
    const Scalar r = std::sqrt(-third_p);
    const Scalar cos_3phi = std::clamp(-half_q / (r * r * r), Scalar(-1), Scalar(1));
    const Scalar phi = std::acos(cos_3phi) / Scalar(3);
    const Scalar m = Scalar(2) * r;
    const Scalar two_pi_third = Scalar(2) * Scalar(EIGEN_PI) / Scalar(3);
    for (int k = 0; k < 3; ++k) roots[count++] = m * std::cos(phi - Scalar(k) * two_pi_third) - a_third;
  }
  for (int k = 0; k < count; ++k) {
    Scalar x = roots[k];
    Scalar f = ((c3 * x + c2) * x + c1) * x + c0;
    for (int iteration = 0; iteration < 2; ++iteration) {
      const Scalar df = (Scalar(3) * c3 * x + Scalar(2) * c2) * x + c1;
      if (df == Scalar(0)) break;
      const Scalar x_new = x - f / df;
      const Scalar f_new = ((c3 * x_new + c2) * x_new + c1) * x_new + c0;
      if (!(std::abs(f_new) < std::abs(f))) break;
      x = x_new;
      f = f_new;
    }
    roots[k] = x;
  }
  return count;
}

/// A unit vector spanning the null space of a rank-2 3x3 matrix: the largest cross product
/// of two of its rows.
template <class Scalar>
Eigen::Matrix<Scalar, 3, 1> null_vector_rank2(const Eigen::Matrix<Scalar, 3, 3>& A) {
  using Vec3 = Eigen::Matrix<Scalar, 3, 1>;
  const Vec3 r0 = A.row(0).transpose(), r1 = A.row(1).transpose(), r2 = A.row(2).transpose();
  const Vec3 c01 = r0.cross(r1), c02 = r0.cross(r2), c12 = r1.cross(r2);
  const Scalar n01 = c01.squaredNorm(), n02 = c02.squaredNorm(), n12 = c12.squaredNorm();
  const Vec3& best = (n01 >= n02 && n01 >= n12) ? c01 : (n02 >= n12 ? c02 : c12);
  const Scalar norm = std::sqrt(std::max(n01, std::max(n02, n12)));
  if (!(norm > Scalar(0))) return Vec3::Zero();
  return best / norm;
}

/// Residual of the three distance constraints: F_k = Lambda^T M_k Lambda - a_k for
/// the pairs k = (12, 13, 23).
template <class Scalar>
Eigen::Matrix<Scalar, 3, 1> p3p_residual(const Eigen::Matrix<Scalar, 3, 1>& L, const Eigen::Matrix<Scalar, 3, 1>& a,
                                         const Eigen::Matrix<Scalar, 3, 1>& b) {
  return {L(0) * L(0) + L(1) * L(1) - Scalar(2) * b(0) * L(0) * L(1) - a(0),
          L(0) * L(0) + L(2) * L(2) - Scalar(2) * b(1) * L(0) * L(2) - a(1),
          L(1) * L(1) + L(2) * L(2) - Scalar(2) * b(2) * L(1) * L(2) - a(2)};
}

/// Newton on F(Lambda) = 0 (three equations, three unknowns), keeping only steps that lower
/// |F|: the paper's Gauss–Newton refinement of the depths. A few steps reach rounding level
/// from the closed-form root; a (near-)singular Jacobian, on the danger cylinder, stops it.
template <class Scalar>
void refine_p3p_depths(Eigen::Matrix<Scalar, 3, 1>& L, const Eigen::Matrix<Scalar, 3, 1>& a, const Eigen::Matrix<Scalar, 3, 1>& b) {
  using Vec3 = Eigen::Matrix<Scalar, 3, 1>;
  const Scalar eps = std::numeric_limits<Scalar>::epsilon();
  Vec3 F = p3p_residual(L, a, b);
  Scalar cost = F.squaredNorm();
  for (int iteration = 0; iteration < 5; ++iteration) {
    // stop at rounding level: F_k rounds at about eps (l_i^2 + l_j^2)
    const Vec3 L2 = L.cwiseAbs2();
    if (std::abs(F(0)) <= eps * (L2(0) + L2(1)) && std::abs(F(1)) <= eps * (L2(0) + L2(2)) &&
        std::abs(F(2)) <= eps * (L2(1) + L2(2))) {
      return;
    }
    Eigen::Matrix<Scalar, 3, 3> J;
    J << L(0) - b(0) * L(1), L(1) - b(0) * L(0), Scalar(0),  //
        L(0) - b(1) * L(2), Scalar(0), L(2) - b(1) * L(0),    //
        Scalar(0), L(1) - b(2) * L(2), L(2) - b(2) * L(1);
    J *= Scalar(2);
    // 3x3 inverse by the adjugate (rows of the inverse transposed = cross products of columns)
    const Vec3 c0 = J.col(0), c1 = J.col(1), c2 = J.col(2);
    const Vec3 x0 = c1.cross(c2), x1 = c2.cross(c0), x2 = c0.cross(c1);
    const Scalar det = c0.dot(x0);
    if (!(std::abs(det) > std::numeric_limits<Scalar>::min()) || !std::isfinite(det)) return;
    const Vec3 step(x0.dot(F) / det, x1.dot(F) / det, x2.dot(F) / det);
    const Vec3 L_new = L - step;
    const Vec3 F_new = p3p_residual(L_new, a, b);
    const Scalar cost_new = F_new.squaredNorm();
    if (!(cost_new < cost)) return;
    L = L_new;
    F = F_new;
    cost = cost_new;
  }
}

/// Orthonormal frame of a triangle (columns: first edge, in-plane normal to it, plane
/// normal); false when the triangle is degenerate.
template <class Scalar>
bool triangle_frame(const Eigen::Matrix<Scalar, 3, 1>& p1, const Eigen::Matrix<Scalar, 3, 1>& p2, const Eigen::Matrix<Scalar, 3, 1>& p3,
                    Eigen::Matrix<Scalar, 3, 3>& frame) {
  using Vec3 = Eigen::Matrix<Scalar, 3, 1>;
  const Vec3 e1 = p2 - p1;
  const Vec3 n = e1.cross(p3 - p1);
  const Scalar e1_norm = e1.norm(), n_norm = n.norm();
  if (!(e1_norm > Scalar(0)) || !(n_norm > Scalar(0))) return false;
  frame.col(0) = e1 / e1_norm;
  frame.col(2) = n / n_norm;
  frame.col(1) = frame.col(2).cross(frame.col(0));
  return true;
}

/// The solver in working precision W; `input_eps` is the epsilon of the caller's Scalar,
/// which sets the degeneracy thresholds (the inputs carry only that many digits).
template <class W>
int solve_p3p_work(const std::array<Eigen::Matrix<W, 3, 1>, 3>& points_world, const std::array<Eigen::Matrix<W, 3, 1>, 3>& bearings,
                   W input_eps, std::array<Isometry3<W>, 4>& T_camera_world) {
  using Scalar = W;
  using Vec3 = Eigen::Matrix<Scalar, 3, 1>;
  using Mat3 = Eigen::Matrix<Scalar, 3, 3>;
  const Scalar eps = std::numeric_limits<Scalar>::epsilon();
  const Scalar sqrt_eps = std::sqrt(eps);
  const Scalar sqrt_input_eps = std::sqrt(input_eps);

  // --- input checks
  std::array<Vec3, 3> y;
  for (int i = 0; i < 3; ++i) {
    if (!all_finite(points_world[i]) || !all_finite(bearings[i])) return 0;
    const Scalar norm = bearings[i].norm();
    if (!(norm > std::sqrt(std::numeric_limits<Scalar>::min()))) return 0;
    y[i] = bearings[i] / norm;
  }
  const Vec3& x1 = points_world[0];
  const Vec3& x2 = points_world[1];
  const Vec3& x3 = points_world[2];
  // pairs k = 0, 1, 2 are (12), (13), (23)
  Vec3 a((x1 - x2).squaredNorm(), (x1 - x3).squaredNorm(), (x2 - x3).squaredNorm());
  const Scalar a_max = a.maxCoeff();
  if (!(a_max > Scalar(0)) || !std::isfinite(a_max)) return 0;
  if (!((x2 - x1).cross(x3 - x1).norm() > sqrt_input_eps * a_max)) return 0;  // collinear world points
  if (!(y[0].cross(y[1]).norm() > sqrt_input_eps) || !(y[0].cross(y[2]).norm() > sqrt_input_eps) ||
      !(y[1].cross(y[2]).norm() > sqrt_input_eps)) {
    return 0;  // coincident bearings
  }
  Mat3 frame_world;
  if (!detail::triangle_frame(x1, x2, x3, frame_world)) return 0;

  // Work at unit scale (longest edge 1): depths come out divided by sqrt(a_max).
  a /= a_max;
  const Scalar depth_scale = std::sqrt(a_max);
  const Vec3 b(y[0].dot(y[1]), y[0].dot(y[2]), y[1].dot(y[2]));

  // --- the two homogeneous conics D1 = a23 M12 - a12 M23, D2 = a23 M13 - a13 M23
  Mat3 D1, D2;
  D1 << a(2), -a(2) * b(0), Scalar(0),  //
      -a(2) * b(0), a(2) - a(0), a(0) * b(2),  //
      Scalar(0), a(0) * b(2), -a(0);
  D2 << a(2), Scalar(0), -a(2) * b(1),  //
      Scalar(0), -a(1), a(1) * b(2),     //
      -a(2) * b(1), a(1) * b(2), a(2) - a(1);

  // --- the cubic det(D1 + gamma D2) = c3 gamma^3 + c2 gamma^2 + c1 gamma + c0, from
  // multilinearity of the determinant in the columns: det[u v w] = u . (v x w).
  const Vec3 p0 = D1.col(0), p1 = D1.col(1), p2 = D1.col(2);
  const Vec3 q0 = D2.col(0), q1 = D2.col(1), q2 = D2.col(2);
  const Scalar c0 = p0.dot(p1.cross(p2));
  const Scalar c1 = q0.dot(p1.cross(p2)) + p0.dot(q1.cross(p2)) + p0.dot(p1.cross(q2));
  const Scalar c2 = p0.dot(q1.cross(q2)) + q0.dot(p1.cross(q2)) + q0.dot(q1.cross(p2));
  const Scalar c3 = q0.dot(q1.cross(q2));

  // Solve in gamma when |c3| >= |c0|, else in 1/gamma (members gamma' D1 + D2): the leading
  // coefficient is then the larger end one, and a singular D2 (gamma = infinity) is
  // reached as gamma' = 0 instead of being lost.
  const bool reversed = std::abs(c3) < std::abs(c0);
  Scalar roots[3];
  const int root_count = reversed ? detail::real_roots_cubic(c0, c1, c2, c3, roots) : detail::real_roots_cubic(c3, c2, c1, c0, roots);

  // --- pick the degenerate member that is the best-conditioned real line pair
  Mat3 D0 = Mat3::Zero();
  Scalar best_quality = Scalar(0);
  Scalar sigma_large = Scalar(0), sigma_small = Scalar(0);
  for (int k = 0; k < root_count; ++k) {
    if (!std::isfinite(roots[k])) continue;
    const Mat3 C = reversed ? Mat3(roots[k] * D1 + D2) : Mat3(D1 + roots[k] * D2);
    // with det(C) = 0 the non-zero eigenvalues solve s^2 - tr s + m = 0, m = sum of the
    // principal 2x2 minors; a real line pair needs them of opposite signs (m < 0)
    const Scalar tr = C.trace();
    const Scalar m = C(0, 0) * C(1, 1) - C(0, 1) * C(1, 0) + C(0, 0) * C(2, 2) - C(0, 2) * C(2, 0) + C(1, 1) * C(2, 2) -
                     C(1, 2) * C(2, 1);
    if (!(m < Scalar(0))) continue;
    const Scalar root_disc = std::sqrt(tr * tr - Scalar(4) * m);
    // the two roots, the larger-magnitude one first and the other from the product m
    const Scalar s_large = tr >= Scalar(0) ? (tr + root_disc) / Scalar(2) : (tr - root_disc) / Scalar(2);
    const Scalar s_small = m / s_large;
    const Scalar quality = std::abs(s_small) / std::abs(s_large);
    if (quality > best_quality) {
      best_quality = quality;
      D0 = C;
      sigma_large = s_large;
      sigma_small = s_small;
    }
  }
  if (!(best_quality > Scalar(0))) return 0;

  // --- the line pair: D0 = s_large e1 e1^T + s_small e2 e2^T, so Lambda^T D0 Lambda = 0 is
  // (e1 . L)^2 = s^2 (e2 . L)^2, s = sqrt(-s_small / s_large): the planes (e1 -+ s e2) . L = 0.
  const Vec3 e1 = detail::null_vector_rank2<Scalar>(D0 - sigma_large * Mat3::Identity());
  const Vec3 n0 = detail::null_vector_rank2<Scalar>(D0);
  Vec3 e2 = e1.cross(n0);
  const Scalar e2_norm = e2.norm();
  if (!(e2_norm > Scalar(0)) || !(e1.squaredNorm() > Scalar(0))) return 0;
  e2 /= e2_norm;
  const Scalar s = std::sqrt(-sigma_small / sigma_large);

  const Scalar accept_tolerance = Scalar(10) * sqrt_eps;  // relative residual of the constraints
  const Scalar near_tangent = Scalar(2) * std::cbrt(eps);  // relative discriminant, see below
  std::array<Vec3, 4> found;
  int count = 0;
  for (int sign = -1; sign <= 1; sign += 2) {
    const Vec3 normal = e1 + Scalar(sign) * s * e2;
    // orthonormal basis (u, v) of the plane normal . L = 0
    Eigen::Index axis = 0;
    normal.cwiseAbs().minCoeff(&axis);
    Vec3 u = normal.cross(Vec3::Unit(axis));
    const Scalar u_norm = u.norm();
    if (!(u_norm > Scalar(0))) continue;
    u /= u_norm;
    Vec3 v = normal.cross(u);
    const Scalar v_norm = v.norm();
    if (!(v_norm > Scalar(0))) continue;
    v /= v_norm;
    // Restricted to the plane, D1 and D2 are proportional (D0 vanishes there): use the one
    // with the larger restriction. L = alpha u + beta v:
    // g00 alpha^2 + 2 g01 alpha beta + g11 beta^2 = 0.
    Scalar g[2][3];
    for (int which = 0; which < 2; ++which) {
      const Mat3& D = which == 0 ? D1 : D2;
      g[which][0] = u.dot(D * u);
      g[which][1] = u.dot(D * v);
      g[which][2] = v.dot(D * v);
    }
    const auto size_of = [](const Scalar* h) { return h[0] * h[0] + Scalar(2) * h[1] * h[1] + h[2] * h[2]; };
    const Scalar* h = size_of(g[0]) >= size_of(g[1]) ? g[0] : g[1];
    const Scalar g00 = h[0], g01 = h[1], g11 = h[2];
    Scalar disc = g01 * g01 - g00 * g11;
    if (disc < Scalar(0)) {
      // Near a tangency (two close roots, the camera near the danger cylinder) the sign of
      // the discriminant is not trustworthy: D0 is degenerate only to the accuracy of the
      // cubic's root, ~eps^(1/3) at worst (a near-triple root). Within that, try the two
      // mirrored points sqrt(|disc|) either side of the tangent point: Newton takes them to
      // the true roots when there are any, and the residual check below rejects them when
      // there are none. (On the danger cylinder this cuts gross misses ~150-fold.)
      if (disc < -near_tangent * (g01 * g01 + std::abs(g00 * g11))) continue;
      disc = -disc;
    }
    // roots alpha/beta = q/g00 and g11/q as directions (q, g00), (g11, q): no division
    const Scalar q = -(g01 + std::copysign(std::sqrt(disc), g01));
    const Scalar directions[2][2] = {{q, g00}, {g11, q}};
    for (const auto& ab : directions) {
      Vec3 d = ab[0] * u + ab[1] * v;
      const Scalar d_norm = d.norm();
      if (!(d_norm > Scalar(0))) continue;
      d /= d_norm;
      if (d.sum() < Scalar(0)) d = -d;
      if (!(d.minCoeff() > Scalar(0))) continue;  // a point behind the camera
      // scale from the best-conditioned distance constraint: l^2 d^T M_k d = a_k
      const Vec3 md(d(0) * d(0) + d(1) * d(1) - Scalar(2) * b(0) * d(0) * d(1),
                    d(0) * d(0) + d(2) * d(2) - Scalar(2) * b(1) * d(0) * d(2),
                    d(1) * d(1) + d(2) * d(2) - Scalar(2) * b(2) * d(1) * d(2));
      Eigen::Index k = 0;
      const Scalar md_max = md.maxCoeff(&k);
      if (!(md_max > Scalar(0))) continue;
      Vec3 L = std::sqrt(a(k) / md_max) * d;
      detail::refine_p3p_depths(L, a, b);
      if (!all_finite(L) || !(L.minCoeff() > Scalar(0))) continue;
      const Vec3 F = detail::p3p_residual(L, a, b);
      // F_k = l_i^2 + l_j^2 - 2 b_ij l_i l_j - a_ij rounds at eps (l_i^2 + l_j^2): compare with that
      const Vec3 L2 = L.cwiseAbs2();
      const Vec3 term_size(L2(0) + L2(1), L2(0) + L2(2), L2(1) + L2(2));
      if (!((F.cwiseAbs().array() <= accept_tolerance * term_size.array()).all())) continue;
      bool duplicate = false;
      for (int j = 0; j < count; ++j) duplicate = duplicate || (found[j] - L).norm() <= Scalar(100) * eps * L.norm();
      if (duplicate) continue;
      found[count++] = L;
    }
  }

  // --- pose from the two congruent triangles: R maps the world frame onto the camera one
  const Vec3 centroid_world = (x1 + x2 + x3) / Scalar(3);
  int solutions = 0;
  for (int j = 0; j < count; ++j) {
    const Vec3 P1 = (depth_scale * found[j](0)) * y[0];
    const Vec3 P2 = (depth_scale * found[j](1)) * y[1];
    const Vec3 P3 = (depth_scale * found[j](2)) * y[2];
    Mat3 frame_camera;
    if (!detail::triangle_frame(P1, P2, P3, frame_camera)) continue;
    const Mat3 R = frame_camera * frame_world.transpose();
    const Vec3 t = (P1 + P2 + P3) / Scalar(3) - R * centroid_world;
    if (!all_finite(R) || !all_finite(t)) continue;
    Isometry3<Scalar> T = Isometry3<Scalar>::Identity();
    T.linear() = R;
    T.translation() = t;
    T_camera_world[static_cast<std::size_t>(solutions++)] = T;
  }
  return solutions;
}

}  // namespace detail

/// Every pose T_camera_world (p_camera = R p_world + t) under which the three world points
/// lie on the three camera rays, in front of the camera. Returns the number of solutions
/// written to T_camera_world[0..n), 0..4.
///
/// `bearings` are rays in the camera frame (unit length expected; any non-zero length is
/// normalised). Returns 0, writing nothing, for a non-finite input, a zero bearing, two
/// bearings closer than sqrt(eps) rad, and collinear or coincident world points (triangle
/// area below sqrt(eps) times the longest edge squared), eps that of Scalar. Every returned
/// transform is finite, its depths positive and its distance constraints met to
/// 10 sqrt(eps) relative to their terms (l_i^2 + l_j^2), eps that of the working precision.
///
/// Precision: float inputs are solved in double. The root of the cubic is ill-conditioned
/// near a triple root (its error grows like eps^(1/3), 5e-3 in float), and float arithmetic
/// there loses real solutions; in scalar code double costs the same. The result is then
/// limited only by the rounding of the float inputs.
/// No heap allocation; does not throw.
template <class Scalar>
int solve_p3p(const std::array<Eigen::Matrix<Scalar, 3, 1>, 3>& points_world, const std::array<Eigen::Matrix<Scalar, 3, 1>, 3>& bearings,
              std::array<Isometry3<Scalar>, 4>& T_camera_world) {
  static_assert(std::is_floating_point_v<Scalar>, "solve_p3p: Scalar must be float or double");
  using W = std::conditional_t<std::is_same_v<Scalar, float>, double, Scalar>;
  const W input_eps = W(std::numeric_limits<Scalar>::epsilon());
  if constexpr (std::is_same_v<W, Scalar>) {
    return detail::solve_p3p_work<W>(points_world, bearings, input_eps, T_camera_world);
  } else {
    const std::array<Eigen::Matrix<W, 3, 1>, 3> points_w = {points_world[0].template cast<W>(), points_world[1].template cast<W>(),
                                                           points_world[2].template cast<W>()};
    const std::array<Eigen::Matrix<W, 3, 1>, 3> bearings_w = {bearings[0].template cast<W>(), bearings[1].template cast<W>(),
                                                             bearings[2].template cast<W>()};
    std::array<Isometry3<W>, 4> solutions_w;
    const int count = detail::solve_p3p_work<W>(points_w, bearings_w, input_eps, solutions_w);
    int written = 0;
    for (int k = 0; k < count; ++k) {
      const Isometry3<Scalar> T = solutions_w[static_cast<std::size_t>(k)].template cast<Scalar>();
      if (all_finite(T.matrix())) T_camera_world[static_cast<std::size_t>(written++)] = T;  // overflow in float
    }
    return written;
  }
}

}  // namespace lcec
