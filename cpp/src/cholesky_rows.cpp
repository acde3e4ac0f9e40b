#include "legstiff/cholesky_rows.hpp"

namespace legstiff {

namespace {

// xi -= l xj on k entries of two distinct rows: restrict lets the compiler vectorise without an overlap test.
inline void row_update(double* __restrict xi, const double* __restrict xj, double l, Eigen::Index k) noexcept {
  for (Eigen::Index c = 0; c < k; ++c) xi[c] -= l * xj[c];
}

}  // namespace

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

void cholesky_solve_vector(const MatrixX& llt, VectorX& x) noexcept {
  const Eigen::Index n = llt.rows();
  double* v = x.data();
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

}  // namespace legstiff
