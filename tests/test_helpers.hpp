#pragma once
// Shared test helpers: a near-equality check for Eigen objects that prints the failing
// element, and per-scalar tolerances.

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cmath>
#include <doctest/doctest.h>
#include <exception>
#include <fstream>
#include <sstream>
#include <string>
#include <type_traits>

#include "lcec/core/camera.hpp"
#include "lcec/core/random.hpp"

namespace lcec::test {

/// A camera type of the tests' own: the concept's members only, forwarding to a pinhole, so
/// that the library takes it as "another model" (through its pinhole view).
struct OwnCamera {
  using scalar = double;
  lcec::PinholeCamerad inner;
  int width() const { return inner.width(); }
  int height() const { return inner.height(); }
  bool project(const Eigen::Vector3d& p, Eigen::Vector2d& uv) const { return inner.project(p, uv); }
  bool project(const Eigen::Vector3d& p, Eigen::Vector2d& uv, Eigen::Matrix<double, 2, 3>& J) const { return inner.project(p, uv, J); }
  Eigen::Vector3d unproject(const Eigen::Vector2d& uv) const { return inner.unproject(uv); }
  bool in_image(const Eigen::Vector2d& uv) const { return inner.in_image(uv); }
};

/// A rotation uniform on SO(3): a normalised Gaussian quaternion.
inline Eigen::Matrix3d random_rotation(lcec::Random& rng) {
  Eigen::Quaterniond q;
  do {
    // Braces: a braced list is evaluated in order, a call's arguments are not.
    q = Eigen::Quaterniond{rng.normal(), rng.normal(), rng.normal(), rng.normal()};
  } while (q.norm() < 1e-3);
  return q.normalized().toRotationMatrix();
}

/// Writes `text` to the file `path` (binary, truncating it); fails the test case when it cannot.
inline void write_text(const std::string& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out << text;
  out.close();
  REQUIRE_MESSAGE(out.good(), "cannot write " << path);
}

/// True when `text` contains `part`.
inline bool contains(const std::string& text, const std::string& part) { return text.find(part) != std::string::npos; }

/// The message of the exception of type E that `call` throws; fails the test case when it
/// throws nothing or another type.
template <class E, class F>
std::string message_of(F&& call) {
  try {
    call();
  } catch (const E& e) {
    return e.what();
  } catch (const std::exception& e) {
    FAIL("threw the wrong exception type: " << e.what());
    return {};
  }
  FAIL("threw nothing");
  return {};
}

/// Tolerance that follows the scalar: `tolerance<float>(1e-4, 1e-10)`.
template <class Scalar>
constexpr Scalar tolerance(double for_float, double for_double) {
  return static_cast<Scalar>(std::is_same_v<Scalar, float> ? for_float : for_double);
}

/// Empty string when |a - b| <= tol element-wise, else a description of the first bad element.
template <class A, class B>
std::string mismatch(const Eigen::MatrixBase<A>& a, const Eigen::MatrixBase<B>& b, double tol) {
  std::ostringstream out;
  if (a.rows() != b.rows() || a.cols() != b.cols()) {
    out << "size " << a.rows() << "x" << a.cols() << " vs " << b.rows() << "x" << b.cols();
    return out.str();
  }
  for (Eigen::Index r = 0; r < a.rows(); ++r) {
    for (Eigen::Index c = 0; c < a.cols(); ++c) {
      const double x = static_cast<double>(a(r, c)), y = static_cast<double>(b(r, c));
      if (!(std::abs(x - y) <= tol)) {
        out << "element (" << r << ", " << c << "): " << x << " vs " << y << " (|diff| " << std::abs(x - y) << " > " << tol
            << ")\nfirst:\n"
            << a << "\nsecond:\n"
            << b;
        return out.str();
      }
    }
  }
  return {};
}

}  // namespace lcec::test

/// CHECK that two Eigen objects agree within `tol`, printing the first bad element.
#define LCEC_CHECK_NEAR(a, b, tol)                                     \
  do {                                                                 \
    const std::string lcec_mismatch_ = ::lcec::test::mismatch((a), (b), (tol)); \
    CHECK_MESSAGE(lcec_mismatch_.empty(), lcec_mismatch_);             \
  } while (0)
