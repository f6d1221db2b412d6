#pragma once
/// \file
/// A finiteness check of a dense Eigen matrix that is cheap to compile.
///
/// Eigen's `allFinite()` is written as the expression `!((x - x).hasNaN())`; instantiating it
/// costs 30-45 ms of compile time per matrix type, and lcec's headers check dozens of types.
/// This scans the storage instead.

#include <Eigen/Core>
#include <cmath>

namespace lcec {

/// True when every coefficient of `m` is finite (neither NaN nor infinite).
template <class Derived>
bool all_finite(const Eigen::PlainObjectBase<Derived>& m) {
  const auto* data = m.data();
  for (Eigen::Index i = 0, n = m.size(); i < n; ++i) {
    if (!std::isfinite(data[i])) return false;
  }
  return true;
}

}  // namespace lcec
