#include "legstiff/cholesky_rows.hpp"

#include <cmath>

namespace legstiff {

namespace {

// xi -= l xj on k entries of two distinct rows (or columns): restrict lets the compiler vectorise without an
// overlap test.
inline void row_update(double* __restrict xi, const double* __restrict xj, double l, Eigen::Index k) noexcept {
  for (Eigen::Index c = 0; c < k; ++c) xi[c] -= l * xj[c];
}

}  // namespace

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

void cholesky_solve_rows(const MatrixX& llt, Eigen::Ref<RowMatrixX> X) noexcept {
  const Eigen::Index n = llt.rows(), k = X.cols(), stride = X.outerStride();
  double* x = X.data();
  for (Eigen::Index j = 0; j < n; ++j) {  // L Y = X, forward
    double* xj = x + j * stride;
    const double r = 1.0 / llt(j, j);
    for (Eigen::Index c = 0; c < k; ++c) xj[c] *= r;
    for (Eigen::Index i = j + 1; i < n; ++i) {
      row_update(x + i * stride, xj, llt(i, j), k);
    }
  }
  for (Eigen::Index j = n - 1; j >= 0; --j) {  // L^T X = Y, backward
    double* xj = x + j * stride;
    const double r = 1.0 / llt(j, j);
    for (Eigen::Index c = 0; c < k; ++c) xj[c] *= r;
    for (Eigen::Index i = 0; i < j; ++i) {
      row_update(x + i * stride, xj, llt(j, i), k);
    }
  }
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
