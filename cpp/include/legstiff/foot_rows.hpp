// Rows on one foot's reaction: out = G B_i, where B_i holds the d = 2 or 3 rows of a map (B1 of (15), or the
// reduced QP's response to z) that give the foot's reaction, and G holds the rows on that reaction (a normal, the
// tangents, the friction cone's facets).
#pragma once

#include <Eigen/Core>

namespace legstiff {

// out.row(k) = G.row(k) B_i, as a sum of B_i's d rows. With so few rows, Eigen's dynamic-size product costs more
// than the arithmetic (on B1+Z1 the QP's friction rows took 13k instructions a tick that way, 5k this way); B_i's
// rows are contiguous when B is row-major, as the controller's maps are. G: p x d, B_i: d x n, out: p x n; d is 2
// or 3.
template <typename G, typename B, typename Out>
void foot_rows_product(const G& g, const B& b_i, Out&& out) {
  // A Stance has only 2-D and 3-D feet; checked in the builds with assertions (the sanitizer job's).
  eigen_assert((b_i.rows() == 2 || b_i.rows() == 3) && g.cols() == b_i.rows() && out.rows() == g.rows() &&
               out.cols() == b_i.cols());
  for (Eigen::Index k = 0; k < g.rows(); ++k) {
    if (b_i.rows() == 3)
      out.row(k) = g(k, 0) * b_i.row(0) + g(k, 1) * b_i.row(1) + g(k, 2) * b_i.row(2);
    else
      out.row(k) = g(k, 0) * b_i.row(0) + g(k, 1) * b_i.row(1);
  }
}

}  // namespace legstiff
