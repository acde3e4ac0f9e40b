#include "legstiff/small_product.hpp"

#include "double_pair.hpp"

namespace legstiff {

namespace {

using detail::DoublePair;
using detail::load_pair;

inline void put(double& c, double sum, ProductInto into) noexcept {
  if (into == ProductInto::Assign)
    c = sum;
  else if (into == ProductInto::Add)
    c += sum;
  else
    c -= sum;
}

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
    for (int p = 0; p < P; ++p) {  // each lane by a constant index (see RowAccumulator::store_strided)
      c[(2 * p) * c_row_stride + q * c_col_stride] = sum[q][p][0];
      c[(2 * p + 1) * c_row_stride + q * c_col_stride] = sum[q][p][1];
    }
}

inline void row_single(const double* __restrict a, Eigen::Index lda, const double* __restrict b, Eigen::Index inner,
                       double* __restrict c, ProductInto into) noexcept {
  double sum = 0.0;
  for (Eigen::Index k = 0; k < inner; ++k) sum += a[k * lda] * b[k];
  put(*c, sum, into);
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
    for (int q = 0; q < NC; ++q) row_single(a + i, lda, b + q * ldb, inner, c + i * rs + q * cs, ProductInto::Assign);
}

// y[0, 2P) (into)= a x over 2P rows of a column-major a: the sums in registers, then one load and store of y per pair.
template <int P>
inline void vector_rows(const double* __restrict a, Eigen::Index lda, const double* __restrict x, Eigen::Index inner,
                        double* __restrict y, ProductInto into) noexcept {
  DoublePair sum[P] = {};
  for (Eigen::Index k = 0; k < inner; ++k) {
    const DoublePair xk = detail::broadcast_pair(x[k]);
    for (int p = 0; p < P; ++p) sum[p] += load_pair(a + k * lda + 2 * p) * xk;
  }
  if (into == ProductInto::Assign)
    for (int p = 0; p < P; ++p) detail::store_pair(y + 2 * p, sum[p]);
  else if (into == ProductInto::Add)
    for (int p = 0; p < P; ++p) detail::store_pair(y + 2 * p, load_pair(y + 2 * p) + sum[p]);
  else
    for (int p = 0; p < P; ++p) detail::store_pair(y + 2 * p, load_pair(y + 2 * p) - sum[p]);
}

// R (1, 2 or 4) contiguous rows of a dotted with x, in two lanes each: one load of x serves every row.
template <int R>
inline void row_dots(const double* __restrict a, Eigen::Index row_stride, const double* __restrict x,
                     Eigen::Index inner, double* __restrict y, ProductInto into) noexcept {
  DoublePair acc[R] = {};
  Eigen::Index k = 0;
  for (; k + 2 <= inner; k += 2) {
    const DoublePair xk = load_pair(x + k);
    for (int r = 0; r < R; ++r) acc[r] += load_pair(a + r * row_stride + k) * xk;
  }
  for (int r = 0; r < R; ++r) {
    double sum = acc[r][0] + acc[r][1];
    if (k < inner) sum += a[r * row_stride + k] * x[k];
    put(y[r], sum, into);
  }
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

void small_column_product(const double* a, Eigen::Index lda, const double* x, double* y, Eigen::Index rows,
                          Eigen::Index inner, ProductInto into) noexcept {
  // By 16 rows (8 sums, a load and x's entry fill half the SSE registers), then 8, 4 and 2, an odd row by itself.
  Eigen::Index i = 0;
  for (; i + 16 <= rows; i += 16) vector_rows<8>(a + i, lda, x, inner, y + i, into);
  if (i + 8 <= rows) vector_rows<4>(a + i, lda, x, inner, y + i, into), i += 8;
  if (i + 4 <= rows) vector_rows<2>(a + i, lda, x, inner, y + i, into), i += 4;
  if (i + 2 <= rows) vector_rows<1>(a + i, lda, x, inner, y + i, into), i += 2;
  if (i < rows) row_single(a + i, lda, x, inner, y + i, into);
}

void small_row_dots(const double* a, Eigen::Index row_stride, const double* x, double* y, Eigen::Index rows,
                    Eigen::Index inner, ProductInto into) noexcept {
  Eigen::Index r = 0;
  for (; r + 4 <= rows; r += 4) row_dots<4>(a + r * row_stride, row_stride, x, inner, y + r, into);
  if (r + 2 <= rows) row_dots<2>(a + r * row_stride, row_stride, x, inner, y + r, into), r += 2;
  if (r < rows) row_dots<1>(a + r * row_stride, row_stride, x, inner, y + r, into);
}

void symmetric_transpose_product(const double* a, Eigen::Index lda, const double* b, Eigen::Index ldb, double* c,
                                 Eigen::Index ldc, Eigen::Index inner, Eigen::Index n) noexcept {
  for (Eigen::Index j = 0; j < n; ++j) {
    const double* bj = b + j * ldb;
    for (Eigen::Index i = 0; i <= j; ++i) {
      const double s = detail::dot_pairs(a + i * lda, bj, inner);
      c[i + j * ldc] = s;
      c[j + i * ldc] = s;
    }
  }
}

}  // namespace legstiff
