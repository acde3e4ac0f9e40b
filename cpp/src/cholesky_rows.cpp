#include "legstiff/cholesky_rows.hpp"

#include <cmath>

#include "double_pair.hpp"

namespace legstiff {

bool SmallCholesky::compute(const MatrixX& a) noexcept {
  // Left-looking in the upper triangle, A = U^T U: each entry of U is one dot product of two contiguous columns
  // (column-major). L = U^T is then copied into the lower triangle, where the solves read it.
  ok_ = false;
  const Eigen::Index n = factor_.rows();
  if (a.rows() != n || a.cols() != n) return false;
  double* u = factor_.data();
  const double* src = a.data();
  for (Eigen::Index j = 0; j < n; ++j) {
    double* uj = u + j * n;  // column j: U(0..j, j)
    for (Eigen::Index i = 0; i <= j; ++i) uj[i] = src[i * n + j];  // A(j, i): A's lower triangle
    for (Eigen::Index i = 0; i < j; ++i) {
      const double* ui = u + i * n;
      double s = uj[i];
      for (Eigen::Index k = 0; k < i; ++k) s -= ui[k] * uj[k];
      uj[i] = s / ui[i];
    }
    double d = uj[j];
    for (Eigen::Index k = 0; k < j; ++k) d -= uj[k] * uj[k];
    if (!(d > 0.0) || !std::isfinite(d)) return false;  // also NaN
    uj[j] = std::sqrt(d);
  }
  for (Eigen::Index j = 0; j < n; ++j)
    for (Eigen::Index i = j + 1; i < n; ++i) u[j * n + i] = u[i * n + j];  // L(i, j) = U(j, i)
  ok_ = true;
  return true;
}

namespace {

// The two substitutions on W contiguous columns of X, each row's update summed in registers (acc) and stored
// once, where a row-by-row update would load and store the row being updated at every step.
template <int W>
void solve_columns(const double* llt, Eigen::Index n, double* x, Eigen::Index stride) noexcept {
  detail::RowAccumulator<W> acc;
  for (Eigen::Index i = 0; i < n; ++i) {  // L Y = X, forward: y_i = (x_i - sum_j<i L(i, j) y_j) / L(i, i)
    double* xi = x + i * stride;
    acc.load(xi);
    for (Eigen::Index j = 0; j < i; ++j) acc.subtract(llt[j * n + i], x + j * stride);
    acc.store_scaled(1.0 / llt[i * n + i], xi);
  }
  for (Eigen::Index j = n - 1; j >= 0; --j) {  // L^T X = Y, backward: x_j = (y_j - sum_i>j L(i, j) x_i) / L(j, j)
    double* xj = x + j * stride;
    const double* lj = llt + j * n;  // column j of L
    acc.load(xj);
    for (Eigen::Index i = j + 1; i < n; ++i) acc.subtract(lj[i], x + i * stride);
    acc.store_scaled(1.0 / lj[j], xj);
  }
}

}  // namespace

void cholesky_solve_rows(const MatrixX& llt, Eigen::Ref<RowMatrixX> X) noexcept {
  // In blocks of 16, 8, 6, 4, 2 and 1 columns: wide enough to fill the registers, narrow enough to stay in them.
  // The 16 and the 6 serve B1's na columns and the reduced QP's nz (18 and 6 on B1+Z1), whose remainders after
  // blocks of 8 ran at a third of the rate.
  const Eigen::Index n = llt.rows(), k = X.cols(), stride = X.outerStride();
  double* x = X.data();
  Eigen::Index c = 0;
  for (; c + 16 <= k; c += 16) solve_columns<16>(llt.data(), n, x + c, stride);
  if (c + 8 <= k) solve_columns<8>(llt.data(), n, x + c, stride), c += 8;
  if (c + 6 <= k) solve_columns<6>(llt.data(), n, x + c, stride), c += 6;
  if (c + 4 <= k) solve_columns<4>(llt.data(), n, x + c, stride), c += 4;
  if (c + 2 <= k) solve_columns<2>(llt.data(), n, x + c, stride), c += 2;
  if (c < k) solve_columns<1>(llt.data(), n, x + c, stride);
}

namespace {

void solve_column(const MatrixX& llt, double* v) noexcept {
  const Eigen::Index n = llt.rows();
  for (Eigen::Index j = 0; j < n; ++j) {  // L y = x, forward
    const double* lj = llt.data() + j * n;  // column j: L(i, j) at lj[i]
    const double vj = v[j] / lj[j];
    v[j] = vj;
    for (Eigen::Index i = j + 1; i < n; ++i) v[i] -= lj[i] * vj;
  }
  for (Eigen::Index j = n - 1; j >= 0; --j) {  // L^T x = y, backward
    const double* lj = llt.data() + j * n;
    double s = v[j];
    for (Eigen::Index i = j + 1; i < n; ++i) s -= lj[i] * v[i];
    v[j] = s / lj[j];
  }
}

}  // namespace

void cholesky_solve_vector(const MatrixX& llt, VectorX& x) noexcept { solve_column(llt, x.data()); }

void SmallCholesky::solve_in_place(VectorX& x) const noexcept { solve_column(factor_, x.data()); }

void SmallCholesky::solve_in_place(MatrixX& X) const noexcept {
  for (Eigen::Index c = 0; c < X.cols(); ++c) solve_column(factor_, X.col(c).data());
}

}  // namespace legstiff
