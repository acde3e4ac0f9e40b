// Finiteness of a vector or a matrix, as the loop checks its inputs and its stages' results.
#pragma once

#include <cmath>

#include <Eigen/Core>

namespace legstiff {

// Whether every entry is finite, by a plain early-exit loop: Eigen's allFinite() compares x - x with itself and
// reduces, which on the loop's vectors of 6 to 30 entries and its small matrices costs several times more.
// A plain matrix or vector: its entries are contiguous.
template <typename Derived>
inline bool all_finite(const Eigen::PlainObjectBase<Derived>& x) noexcept {
  const auto* p = x.data();
  for (Eigen::Index i = 0; i < x.size(); ++i)
    if (!std::isfinite(p[i])) return false;
  return true;
}
// Any other vector (a Ref, a segment), entry by entry.
template <typename Derived>
inline bool all_finite(const Eigen::DenseBase<Derived>& x) noexcept {
  static_assert(Derived::IsVectorAtCompileTime, "all_finite reads a plain matrix or a vector");
  for (Eigen::Index i = 0; i < x.size(); ++i)
    if (!std::isfinite(x.derived().coeff(i))) return false;
  return true;
}

}  // namespace legstiff
