// symmetric_eigen (cyclic Jacobi) on matrices Q diag(lambda) Q^T of known spectrum, on the sizes
// lcec uses (3, 6, 9) in float and double. (No Eigen solver as the twin: instantiating it for
// six sizes would cost this test a minute of compile time, which is why the header exists.)
#include "lcec/core/symmetric_eigen.hpp"

#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>

#include "lcec/core/random.hpp"

namespace {

template <class S, int N>
using Mat = Eigen::Matrix<S, N, N>;

/// A random orthogonal matrix: Gram-Schmidt (twice, for orthogonality to rounding) on
/// Gaussian columns.
template <int N>
Mat<double, N> random_orthogonal(lcec::Random& rng) {
  Mat<double, N> Q;
  for (int i = 0; i < N * N; ++i) Q.data()[i] = rng.normal();
  for (int pass = 0; pass < 2; ++pass) {
    for (int j = 0; j < N; ++j) {
      for (int k = 0; k < j; ++k) Q.col(j) -= Q.col(k).dot(Q.col(j)) * Q.col(k);
      Q.col(j).normalize();
    }
  }
  return Q;
}

/// Q diag(values) Q^T: a symmetric matrix with known eigenvalues.
template <class S, int N>
Mat<S, N> with_spectrum(const Eigen::Matrix<double, N, 1>& values, lcec::Random& rng) {
  const Mat<double, N> Q = random_orthogonal<N>(rng);
  const Mat<double, N> A = Q * values.asDiagonal() * Q.transpose();
  return (0.5 * (A + A.transpose())).template cast<S>();
}

/// Checks the decomposition against its definition: ascending values, orthonormal vectors,
/// A v = lambda v to rounding level of |A|, and the spectrum A was built with.
template <class S, int N>
void check_decomposition(const Mat<S, N>& A, Eigen::Matrix<double, N, 1> spectrum) {
  const lcec::SymmetricEigen<S, N> mine = lcec::symmetric_eigen(A);
  REQUIRE(mine.ok);
  const S eps = std::numeric_limits<S>::epsilon();
  const S size = A.cwiseAbs().maxCoeff();
  for (int k = 0; k + 1 < N; ++k) CHECK(mine.values(k) <= mine.values(k + 1));
  CHECK((mine.vectors.transpose() * mine.vectors - Mat<S, N>::Identity()).cwiseAbs().maxCoeff() <= S(20) * eps);
  const Mat<S, N> residual = A * mine.vectors - mine.vectors * mine.values.asDiagonal();
  CHECK(residual.cwiseAbs().maxCoeff() <= S(20) * eps * size);
  // A is Q diag(spectrum) Q^T rounded to S: by Weyl its eigenvalues are within |dA|_2, a few
  // N eps |A|, of the spectrum; Jacobi adds ~14 eps |A| at 9x9 (Eigen's solver ~32, measured
  // in long double).
  std::sort(spectrum.data(), spectrum.data() + N);
  CHECK((mine.values.template cast<double>() - spectrum).cwiseAbs().maxCoeff() <= 6.0 * N * double(eps) * double(size));
}

template <class S, int N>
void random_cases(std::uint64_t seed) {
  lcec::Random rng(seed);
  for (int trial = 0; trial < 200; ++trial) {
    Eigen::Matrix<double, N, 1> values;
    for (int k = 0; k < N; ++k) values(k) = rng.normal() * std::pow(10.0, trial % 4);
    check_decomposition<S, N>(with_spectrum<S, N>(values, rng), values);
  }
}

}  // namespace

TEST_CASE_TEMPLATE("symmetric_eigen agrees with Eigen's solver on random symmetric matrices", S, float, double) {
  random_cases<S, 3>(1);
  random_cases<S, 6>(2);
  random_cases<S, 9>(3);
}

TEST_CASE_TEMPLATE("symmetric_eigen: repeated, zero and widely spread eigenvalues", S, float, double) {
  lcec::Random rng(4);
  // PnP's cost matrix has a (near) null space; the LM normal matrix can be rank-deficient.
  const Eigen::Matrix<double, 9, 1> repeated = (Eigen::Matrix<double, 9, 1>() << 0, 0, 1, 1, 1, 2, 5, 5, 9).finished();
  check_decomposition<S, 9>(with_spectrum<S, 9>(repeated, rng), repeated);
  const Eigen::Matrix<double, 6, 1> spread = (Eigen::Matrix<double, 6, 1>() << 1e-6, 1, 1e2, 1e3, 1e4, 1e6).finished();
  check_decomposition<S, 6>(with_spectrum<S, 6>(spread, rng), spread);
  check_decomposition<S, 3>(with_spectrum<S, 3>(Eigen::Vector3d(-2, -2, -2), rng), Eigen::Vector3d(-2, -2, -2));
  // A diagonal input is returned sorted, with a permutation of the identity as vectors.
  const lcec::SymmetricEigen<S, 3> diagonal = lcec::symmetric_eigen(Mat<S, 3>(Eigen::Matrix<S, 3, 1>(S(3), S(-1), S(2)).asDiagonal()));
  CHECK(diagonal.values == Eigen::Matrix<S, 3, 1>(S(-1), S(2), S(3)));
  CHECK(diagonal.vectors.col(0) == Eigen::Matrix<S, 3, 1>(0, 1, 0));
  // The zero matrix: zeros and the identity.
  const lcec::SymmetricEigen<S, 6> zero = lcec::symmetric_eigen(Mat<S, 6>(Mat<S, 6>::Zero()));
  CHECK(zero.ok);
  CHECK(zero.values.isZero());
  CHECK(zero.vectors.isIdentity());
}

TEST_CASE("symmetric_eigen: entries near the ends of double's range") {
  lcec::Random rng(5);
  const Eigen::Matrix<double, 6, 1> spectrum = (Eigen::Matrix<double, 6, 1>() << -3, 0, 1, 2, 4, 8).finished();
  for (const double size : {1e-150, 1e150}) {
    check_decomposition<double, 6>(size * with_spectrum<double, 6>(spectrum, rng), size * spectrum);
  }
}

TEST_CASE("symmetric_eigen reads the lower triangle only and refuses non-finite input") {
  lcec::Random rng(6);
  const Mat<double, 3> A = with_spectrum<double, 3>(Eigen::Vector3d(1, 2, 3), rng);
  Mat<double, 3> lower_only = A;
  lower_only(0, 1) = lower_only(0, 2) = lower_only(1, 2) = 1e9;  // garbage above the diagonal
  const lcec::SymmetricEigen<double, 3> from_lower = lcec::symmetric_eigen(lower_only);
  CHECK((from_lower.values - Eigen::Vector3d(1, 2, 3)).cwiseAbs().maxCoeff() < 1e-14);
  Mat<double, 3> bad = A;
  bad(2, 1) = std::numeric_limits<double>::quiet_NaN();
  CHECK_FALSE(lcec::symmetric_eigen(bad).ok);
  bad(2, 1) = std::numeric_limits<double>::infinity();
  CHECK_FALSE(lcec::symmetric_eigen(bad).ok);
}
