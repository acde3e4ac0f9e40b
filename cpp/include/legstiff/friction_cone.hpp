// Linear friction constraints shared by the controller and the planner.
#pragma once

#include "legstiff/stance.hpp"

namespace legstiff {

// Rows per foot: 2 in the plane (|f| <= zeta N as two half-planes), `facets` in 3-D.
inline int friction_rows_per_foot(int dim, int facets) { return dim == 2 ? 2 : facets; }

// Fills G (rows x dim) so that G lambda_i >= 0 holds exactly when the foot reaction lambda_i (world frame) lies in
// the friction cone's linearisation: in the plane the exact cone; in 3-D the pyramid inscribed in the Coulomb cone
// (its edges lie on the cone, so no accepted force leaves it; TSID-style outer pyramids admit sqrt(2) zeta).
template <typename Out>
void friction_cone_rows(const StanceFoot& foot, int dim, double zeta, int facets, Out&& G) {
  const auto n = foot.normal.head(dim);
  if (dim == 2) {
    const auto t = foot.tangents.col(0).head(2);
    G.row(0) = (zeta * n - t).transpose();
    G.row(1) = (zeta * n + t).transpose();
    return;
  }
  const double zc = zeta * std::cos(M_PI / facets);
  for (int k = 0; k < facets; ++k) {
    const double th = 2.0 * M_PI * k / facets;
    G.row(k) = (zc * foot.normal - std::cos(th) * foot.tangents.col(0) - std::sin(th) * foot.tangents.col(1)).transpose();
  }
}

}  // namespace legstiff
