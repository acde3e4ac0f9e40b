// Rows on one foot's reaction: out = G B_i, where B_i holds the d = 2 or 3 rows of a map (B1 of (15), or the
// reduced QP's response to z) that give the foot's reaction, and G holds the rows on that reaction (a normal, the
// tangents, the friction cone's facets).
#pragma once

#include <Eigen/Core>

namespace legstiff {

namespace detail {
// out(k, j) = sum over c < d of g(k, c) b(c, j), for k < p and j < n; each operand addressed as x(r, c) at
// x[r * row_stride + c * col_stride]. out shares no storage with g or b.
void foot_rows_kernel(const double* g, Eigen::Index g_rs, Eigen::Index g_cs, Eigen::Index p, Eigen::Index d,
                      const double* b, Eigen::Index b_rs, Eigen::Index b_cs, Eigen::Index n, double* out,
                      Eigen::Index out_rs, Eigen::Index out_cs) noexcept;
}  // namespace detail

// out = G B_i, for any layouts of the three. With so few rows, Eigen's dynamic-size product costs more than the
// arithmetic (on B1+Z1 the QP's friction rows took 13k instructions a tick that way); here two rows of out at a
// time, a column per step, which in the controller's column-major rows is one store. G: p x d, B_i: d x n, out:
// p x n; d is 2 or 3.
template <typename G, typename B, typename Out>
void foot_rows_product(const G& g, const B& b_i, Out&& out) {
  // A Stance has only 2-D and 3-D feet; checked in the builds with assertions (the sanitizer job's).
  eigen_assert((b_i.rows() == 2 || b_i.rows() == 3) && g.cols() == b_i.rows() && out.rows() == g.rows() &&
               out.cols() == b_i.cols());
  detail::foot_rows_kernel(g.data(), g.rowStride(), g.colStride(), g.rows(), g.cols(), b_i.data(), b_i.rowStride(),
                           b_i.colStride(), b_i.cols(), out.data(), out.rowStride(), out.colStride());
}

}  // namespace legstiff
