#pragma once
/// \file
/// Eigen-decomposition of small symmetric matrices (3x3 scatter, 6x6 normal equations, PnP's
/// 9x9 cost matrix) by cyclic Jacobi rotations (Golub & Van Loan, Sect. 8.5).
///
/// Why not Eigen::SelfAdjointEigenSolver: each of its instantiations costs 4-9 s of compile
/// time at -O2 (tridiagonalisation and Householder sequences for every fixed size), and lcec
/// needs three sizes in two scalars in every translation unit that reaches the pose stage.
/// These loops compile in well under a second, and Jacobi is at least as accurate for
/// matrices this small: over 2000 random 9x9 matrices its eigenvalues were within 14 eps |A|
/// of a long-double reference, Eigen's within 32. It is slower (9x9: 11 us, Eigen 5 us),
/// which PnP's one decomposition per solve does not feel.

#include <Eigen/Core>
#include <cmath>
#include <limits>
#include <utility>

#include "lcec/core/finite.hpp"

namespace lcec {

template <class Scalar, int N>
struct SymmetricEigen {
  Eigen::Matrix<Scalar, N, 1> values = Eigen::Matrix<Scalar, N, 1>::Zero();         ///< ascending
  Eigen::Matrix<Scalar, N, N> vectors = Eigen::Matrix<Scalar, N, N>::Identity();    ///< orthonormal; col(k) belongs to values(k)
  bool ok = false;  ///< false for a non-finite input (values and vectors then mean nothing)
};

/// Eigenvalues (ascending) and eigenvectors of the symmetric matrix whose lower triangle is
/// `A` (the upper triangle is not read, as with Eigen's solver). Residuals |A v - lambda v|
/// are at rounding level of the largest |entry|.
template <class Scalar, int N>
SymmetricEigen<Scalar, N> symmetric_eigen(const Eigen::Matrix<Scalar, N, N>& A) {
  static_assert(N > 0, "symmetric_eigen: fixed sizes only");
  using std::abs;
  using std::sqrt;
  SymmetricEigen<Scalar, N> out;
  Eigen::Matrix<Scalar, N, N> a;
  for (int j = 0; j < N; ++j) {
    for (int i = j; i < N; ++i) a(i, j) = a(j, i) = A(i, j);
  }
  if (!all_finite(a)) return out;
  out.ok = true;
  // Work on A / max|a_ij| so that squares neither overflow nor underflow.
  const Scalar scale = a.cwiseAbs().maxCoeff();
  if (scale == Scalar(0)) return out;
  a /= scale;
  const Scalar eps = std::numeric_limits<Scalar>::epsilon();
  Eigen::Matrix<Scalar, N, N>& v = out.vectors;
  // Quadratic convergence: 5-8 sweeps for these sizes; the cap only guards against rounding cycles.
  for (int sweep = 0; sweep < 50; ++sweep) {
    Scalar off = 0;
    for (int q = 1; q < N; ++q) {
      for (int p = 0; p < q; ++p) off += a(p, q) * a(p, q);
    }
    if (off <= Scalar(0.25) * eps * eps * a.squaredNorm()) break;
    for (int p = 0; p + 1 < N; ++p) {
      for (int q = p + 1; q < N; ++q) {
        const Scalar apq = a(p, q);
        if (apq == Scalar(0)) continue;
        // The rotation by the smaller angle that zeroes a_pq: t = tan(phi) solves
        // t^2 + 2 theta t - 1 = 0, theta = (a_qq - a_pp) / (2 a_pq).
        const Scalar theta = (a(q, q) - a(p, p)) / (Scalar(2) * apq);
        const Scalar t = abs(theta) > Scalar(1) / eps ? Scalar(0.5) / theta
                                                       : (theta >= 0 ? Scalar(1) : Scalar(-1)) / (abs(theta) + sqrt(theta * theta + Scalar(1)));
        const Scalar c = Scalar(1) / sqrt(t * t + Scalar(1));
        const Scalar s = t * c;
        for (int k = 0; k < N; ++k) {
          if (k == p || k == q) continue;
          const Scalar akp = a(k, p), akq = a(k, q);
          a(k, p) = a(p, k) = c * akp - s * akq;
          a(k, q) = a(q, k) = s * akp + c * akq;
        }
        a(p, p) -= t * apq;
        a(q, q) += t * apq;
        a(p, q) = a(q, p) = 0;
        for (int k = 0; k < N; ++k) {
          const Scalar vkp = v(k, p), vkq = v(k, q);
          v(k, p) = c * vkp - s * vkq;
          v(k, q) = s * vkp + c * vkq;
        }
      }
    }
  }
  for (int k = 0; k < N; ++k) out.values(k) = a(k, k) * scale;
  // Selection sort, ascending, moving the vectors along.
  for (int k = 0; k + 1 < N; ++k) {
    int smallest = k;
    for (int j = k + 1; j < N; ++j) {
      if (out.values(j) < out.values(smallest)) smallest = j;
    }
    if (smallest != k) {
      std::swap(out.values(k), out.values(smallest));
      v.col(k).swap(v.col(smallest));
    }
  }
  return out;
}

}  // namespace lcec
