// Small dense products for the control loop: C = A B, the symmetric C = A^T B and y = A x.
#pragma once

#include "legstiff/spatial.hpp"

#include <type_traits>

namespace legstiff {

// How a product meets its destination: c = a b, c += a b or c -= a b.
enum class ProductInto { Assign, Add, Subtract };

// c = a b: a is rows x inner and b inner x cols, column-major with the given column strides; c is rows x cols, entry
// (i, j) at c[i * c_row_stride + j * c_col_stride] (so either layout), and shares no storage with a or b. Eigen's
// blocked product packs both operands before it multiplies, which at the controller's sizes (a dozen to a few
// dozen rows) costs about as much as the product: here each block of 8, 4 or 2 rows of a pair of columns of c is
// summed in registers over the inner index and stored once (an odd row or column by itself).
void small_product(const double* a, Eigen::Index lda, const double* b, Eigen::Index ldb, double* c,
                   Eigen::Index c_row_stride, Eigen::Index c_col_stride, Eigen::Index rows, Eigen::Index inner,
                   Eigen::Index cols) noexcept;

// y = a x (or +=, -=) for a column-major a (rows x inner, columns lda apart) and contiguous x and y: blocks of up
// to 16 rows summed in registers over the columns, y loaded and stored once per pair.
void small_column_product(const double* a, Eigen::Index lda, const double* x, double* y, Eigen::Index rows,
                          Eigen::Index inner, ProductInto into = ProductInto::Assign) noexcept;

// y = a x (or +=, -=) on rows that are contiguous: row r of a (rows x inner) at a + r * row_stride, x and y
// contiguous. Each entry is a dot product summed in two lanes, four rows to a pass over x; this is the row-major
// matrix-vector product, and a column-major matrix's transpose times a vector.
void small_row_dots(const double* a, Eigen::Index row_stride, const double* x, double* y, Eigen::Index rows,
                    Eigen::Index inner, ProductInto into = ProductInto::Assign) noexcept;

// c = a^T b for a product known to be symmetric (a^T S a with b = S a, S symmetric): a and b are inner x n, c is
// n x n. Only c's upper triangle is summed, each entry a dot product of two columns, and it is mirrored to the
// lower, so c is exactly symmetric.
void symmetric_transpose_product(const double* a, Eigen::Index lda, const double* b, Eigen::Index ldb, double* c,
                                 Eigen::Index ldc, Eigen::Index inner, Eigen::Index n) noexcept;

namespace detail {
template <typename T>
constexpr void require_column_major() {
  static_assert(!(std::decay_t<T>::Flags & Eigen::RowMajorBit), "small_product takes column-major operands");
}
}  // namespace detail

// The same on Eigen blocks, views and transposes of row-major blocks (a and b column-major with direct access, c of
// either layout); nothing is copied, so nothing allocates. Sizes are the caller's to match (asserted in debug
// builds).
template <typename A, typename B, typename C>
void small_product(const A& a, const B& b, C&& c) noexcept {
  detail::require_column_major<A>(), detail::require_column_major<B>();
  eigen_assert(a.cols() == b.rows() && c.rows() == a.rows() && c.cols() == b.cols());
  eigen_assert(a.innerStride() == 1 && b.innerStride() == 1 && c.innerStride() == 1);
  constexpr bool c_row_major = std::decay_t<C>::Flags & Eigen::RowMajorBit;
  small_product(a.data(), a.outerStride(), b.data(), b.outerStride(), c.data(), c_row_major ? c.outerStride() : 1,
                c_row_major ? 1 : c.outerStride(), a.rows(), a.cols(), b.cols());
}

// y = a x (or +=, -=) for contiguous vectors x and y, a of either layout with direct access (a transpose of a
// column-major block is row-major): Eigen's matrix-vector kernel costs a few hundred instructions of set-up, as
// much as the arithmetic on the controller's 2 to 30 rows. A row-major a is summed by rows (small_row_dots), a
// column-major one by blocks of rows (small_column_product).
template <typename A, typename X, typename Y>
void small_product_vector(const A& a, const X& x, Y&& y, ProductInto into = ProductInto::Assign) noexcept {
  eigen_assert(a.cols() == x.size() && y.size() == a.rows());
  eigen_assert(a.innerStride() == 1 && x.innerStride() == 1 && y.innerStride() == 1);
  if constexpr (static_cast<bool>(std::decay_t<A>::Flags & Eigen::RowMajorBit))
    small_row_dots(a.data(), a.outerStride(), x.data(), y.data(), a.rows(), a.cols(), into);
  else
    small_column_product(a.data(), a.outerStride(), x.data(), y.data(), a.rows(), a.cols(), into);
}

template <typename A, typename B, typename C>
void symmetric_transpose_product(const A& a, const B& b, C&& c) noexcept {
  detail::require_column_major<A>(), detail::require_column_major<B>(), detail::require_column_major<C>();
  eigen_assert(a.rows() == b.rows() && a.cols() == b.cols() && c.rows() == a.cols() && c.cols() == a.cols());
  eigen_assert(a.innerStride() == 1 && b.innerStride() == 1 && c.innerStride() == 1);
  symmetric_transpose_product(a.data(), a.outerStride(), b.data(), b.outerStride(), c.data(), c.outerStride(),
                              a.rows(), a.cols());
}

}  // namespace legstiff
