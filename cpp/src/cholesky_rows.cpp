#include "legstiff/cholesky_rows.hpp"

namespace legstiff {

void cholesky_solve_rows(const MatrixX& llt, Eigen::Ref<RowMatrixX> X) noexcept {
  const Eigen::Index n = llt.rows(), k = X.cols(), stride = X.outerStride();
  double* x = X.data();
  for (Eigen::Index j = 0; j < n; ++j) {  // L Y = X, forward
    double* xj = x + j * stride;
    const double r = 1.0 / llt(j, j);
    for (Eigen::Index c = 0; c < k; ++c) xj[c] *= r;
    for (Eigen::Index i = j + 1; i < n; ++i) {
      double* xi = x + i * stride;
      const double l = llt(i, j);
      for (Eigen::Index c = 0; c < k; ++c) xi[c] -= l * xj[c];
    }
  }
  for (Eigen::Index j = n - 1; j >= 0; --j) {  // L^T X = Y, backward
    double* xj = x + j * stride;
    const double r = 1.0 / llt(j, j);
    for (Eigen::Index c = 0; c < k; ++c) xj[c] *= r;
    for (Eigen::Index i = 0; i < j; ++i) {
      double* xi = x + i * stride;
      const double l = llt(j, i);
      for (Eigen::Index c = 0; c < k; ++c) xi[c] -= l * xj[c];
    }
  }
}

}  // namespace legstiff
