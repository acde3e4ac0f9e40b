// The two-step tolerance test of the solution checks (warm_start_qp.cpp, controller_qp.cpp).
#pragma once

namespace legstiff {

// Whether `shortfall` (a residual, or a row's deficit -value) is at most `tol`, or failing that at most
// tol + terms(), a widening from the terms the row sums. The tight test comes first because it passes almost
// every row and its terms cost a pass over the row: terms() is called only for a shortfall it refuses. NaN is
// never within.
template <typename Terms>
inline bool within_tolerance(double shortfall, double tol, Terms&& terms) noexcept {
  return shortfall <= tol || shortfall <= tol + terms();
}

}  // namespace legstiff
