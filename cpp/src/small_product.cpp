#include "legstiff/small_product.hpp"

#include "double_pair.hpp"

namespace legstiff {

namespace {

using detail::DoublePair;
using detail::load_pair;

// 2P rows of NC (1 or 2) adjacent columns of c (b and c at the first): the sums over the inner index held in
// registers, each load of a serving every column, stored once.
template <int P, int NC>
inline void row_block(const double* __restrict a, Eigen::Index lda, const double* __restrict b, Eigen::Index ldb,
                      Eigen::Index inner, double* __restrict c, Eigen::Index c_row_stride,
                      Eigen::Index c_col_stride) noexcept {
  DoublePair sum[NC][P] = {};
  for (Eigen::Index k = 0; k < inner; ++k) {
    const double* ak = a + k * lda;
    DoublePair bk[NC];
    for (int q = 0; q < NC; ++q) bk[q] = detail::broadcast_pair(b[k + q * ldb]);
    for (int p = 0; p < P; ++p) {
      const DoublePair x = load_pair(ak + 2 * p);
      for (int q = 0; q < NC; ++q) sum[q][p] += x * bk[q];
    }
  }
  for (int q = 0; q < NC; ++q)
    for (int p = 0; p < P; ++p)
      for (int r = 0; r < 2; ++r) c[(2 * p + r) * c_row_stride + q * c_col_stride] = sum[q][p][r];
}

inline void row_single(const double* __restrict a, Eigen::Index lda, const double* __restrict b, Eigen::Index inner,
                       double* __restrict c) noexcept {
  double sum = 0.0;
  for (Eigen::Index k = 0; k < inner; ++k) sum += a[k * lda] * b[k];
  *c = sum;
}

// All rows of NC adjacent columns: by 8, 4 and 2, an odd row by itself.
template <int NC>
inline void columns(const double* a, Eigen::Index lda, const double* b, Eigen::Index ldb, double* c, Eigen::Index rs,
                    Eigen::Index cs, Eigen::Index rows, Eigen::Index inner) noexcept {
  Eigen::Index i = 0;
  for (; i + 8 <= rows; i += 8) row_block<4, NC>(a + i, lda, b, ldb, inner, c + i * rs, rs, cs);
  if (i + 4 <= rows) row_block<2, NC>(a + i, lda, b, ldb, inner, c + i * rs, rs, cs), i += 4;
  if (i + 2 <= rows) row_block<1, NC>(a + i, lda, b, ldb, inner, c + i * rs, rs, cs), i += 2;
  if (i < rows)
    for (int q = 0; q < NC; ++q) row_single(a + i, lda, b + q * ldb, inner, c + i * rs + q * cs);
}

}  // namespace

void small_product(const double* a, Eigen::Index lda, const double* b, Eigen::Index ldb, double* c,
                   Eigen::Index c_row_stride, Eigen::Index c_col_stride, Eigen::Index rows, Eigen::Index inner,
                   Eigen::Index cols) noexcept {
  Eigen::Index j = 0;
  for (; j + 2 <= cols; j += 2)  // columns in pairs, the last of an odd number by itself
    columns<2>(a, lda, b + j * ldb, ldb, c + j * c_col_stride, c_row_stride, c_col_stride, rows, inner);
  if (j < cols) columns<1>(a, lda, b + j * ldb, ldb, c + j * c_col_stride, c_row_stride, c_col_stride, rows, inner);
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
