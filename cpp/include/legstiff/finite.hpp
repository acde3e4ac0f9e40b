// Finiteness of a vector, as the loop checks its inputs and its stages' results.
#pragma once

#include <cmath>

#include <Eigen/Core>

namespace legstiff {

// Whether every entry of the vector x is finite. A plain loop: Eigen's allFinite() compares x - x with itself and
// reduces, which on the loop's vectors of 6 to 30 entries costs several times more.
template <typename Derived>
inline bool all_finite(const Eigen::DenseBase<Derived>& x) noexcept {
  static_assert(Derived::IsVectorAtCompileTime, "all_finite reads a vector");
  for (Eigen::Index i = 0; i < x.size(); ++i)
    if (!std::isfinite(x.derived().coeff(i))) return false;
  return true;
}

}  // namespace legstiff
