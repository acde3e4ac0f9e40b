#include "legstiff/small_product.hpp"

#include "double_pair.hpp"

namespace legstiff {

namespace {

using detail::DoublePair;
using detail::load_pair;

// 2P rows of columns j and j + 1 of c (b and c at column j): the sums over the inner index held in registers, each
// load of a serving both columns, stored once.
template <int P>
inline void column_pair_block(const double* __restrict a, Eigen::Index lda, const double* __restrict b,
                              Eigen::Index ldb, Eigen::Index inner, double* __restrict c, Eigen::Index c_row_stride,
                              Eigen::Index c_col_stride) noexcept {
  DoublePair s0[P] = {}, s1[P] = {};
  for (Eigen::Index k = 0; k < inner; ++k) {
    const double* ak = a + k * lda;
    const DoublePair b0 = detail::broadcast_pair(b[k]), b1 = detail::broadcast_pair(b[k + ldb]);
    for (int p = 0; p < P; ++p) {
      const DoublePair x = load_pair(ak + 2 * p);
      s0[p] += x * b0;
      s1[p] += x * b1;
    }
  }
  for (int p = 0; p < P; ++p)
    for (int r = 0; r < 2; ++r) {
      c[(2 * p + r) * c_row_stride] = s0[p][r];
      c[(2 * p + r) * c_row_stride + c_col_stride] = s1[p][r];
    }
}

// 2P rows of one column of c.
template <int P>
inline void column_block(const double* __restrict a, Eigen::Index lda, const double* __restrict b, Eigen::Index inner,
                         double* __restrict c, Eigen::Index c_row_stride) noexcept {
  DoublePair sum[P] = {};
  for (Eigen::Index k = 0; k < inner; ++k) {
    const double* ak = a + k * lda;
    const DoublePair bk = detail::broadcast_pair(b[k]);
    for (int p = 0; p < P; ++p) sum[p] += load_pair(ak + 2 * p) * bk;
  }
  for (int p = 0; p < P; ++p)
    for (int r = 0; r < 2; ++r) c[(2 * p + r) * c_row_stride] = sum[p][r];
}

inline void column_single(const double* __restrict a, Eigen::Index lda, const double* __restrict b, Eigen::Index inner,
                          double* __restrict c) noexcept {
  double sum = 0.0;
  for (Eigen::Index k = 0; k < inner; ++k) sum += a[k * lda] * b[k];
  *c = sum;
}

}  // namespace

void small_product(const double* a, Eigen::Index lda, const double* b, Eigen::Index ldb, double* c,
                   Eigen::Index c_row_stride, Eigen::Index c_col_stride, Eigen::Index rows, Eigen::Index inner,
                   Eigen::Index cols) noexcept {
  const Eigen::Index rs = c_row_stride, cs = c_col_stride;
  Eigen::Index j = 0;
  for (; j + 2 <= cols; j += 2) {  // columns in pairs, rows by 8, 4 and 2; an odd row by itself
    const double* bj = b + j * ldb;
    double* cj = c + j * cs;
    Eigen::Index i = 0;
    for (; i + 8 <= rows; i += 8) column_pair_block<4>(a + i, lda, bj, ldb, inner, cj + i * rs, rs, cs);
    if (i + 4 <= rows) column_pair_block<2>(a + i, lda, bj, ldb, inner, cj + i * rs, rs, cs), i += 4;
    if (i + 2 <= rows) column_pair_block<1>(a + i, lda, bj, ldb, inner, cj + i * rs, rs, cs), i += 2;
    if (i < rows) {
      column_single(a + i, lda, bj, inner, cj + i * rs);
      column_single(a + i, lda, bj + ldb, inner, cj + i * rs + cs);
    }
  }
  if (j < cols) {  // the last of an odd number of columns
    const double* bj = b + j * ldb;
    double* cj = c + j * cs;
    Eigen::Index i = 0;
    for (; i + 8 <= rows; i += 8) column_block<4>(a + i, lda, bj, inner, cj + i * rs, rs);
    if (i + 4 <= rows) column_block<2>(a + i, lda, bj, inner, cj + i * rs, rs), i += 4;
    if (i + 2 <= rows) column_block<1>(a + i, lda, bj, inner, cj + i * rs, rs), i += 2;
    if (i < rows) column_single(a + i, lda, bj, inner, cj + i * rs);
  }
}

void symmetric_transpose_product(const double* a, Eigen::Index lda, const double* b, Eigen::Index ldb, double* c,
                                 Eigen::Index ldc, Eigen::Index inner, Eigen::Index n) noexcept {
  for (Eigen::Index j = 0; j < n; ++j) {
    const double* bj = b + j * ldb;
    for (Eigen::Index i = 0; i <= j; ++i) {
      const double* ai = a + i * lda;
      double s = 0.0;
      for (Eigen::Index k = 0; k < inner; ++k) s += ai[k] * bj[k];
      c[i + j * ldc] = s;
      c[j + i * ldc] = s;
    }
  }
}

}  // namespace legstiff
