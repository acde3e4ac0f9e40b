// Small dense products for the control loop: C = A B and the symmetric C = A^T B, on column-major storage.
#pragma once

#include "legstiff/spatial.hpp"

#include <type_traits>

namespace legstiff {

// c = a b: a is rows x inner and b inner x cols, column-major with the given column strides; c is rows x cols, entry
// (i, j) at c[i * c_row_stride + j * c_col_stride] (so either layout), and shares no storage with a or b. Eigen's
// blocked product packs both operands before it multiplies, which at the controller's sizes (a dozen to a few
// dozen rows) costs about as much as the product: here each block of 8, 4 or 2 rows of a pair of columns of c is
// summed in registers over the inner index and stored once (an odd row or column by itself).
void small_product(const double* a, Eigen::Index lda, const double* b, Eigen::Index ldb, double* c,
                   Eigen::Index c_row_stride, Eigen::Index c_col_stride, Eigen::Index rows, Eigen::Index inner,
                   Eigen::Index cols) noexcept;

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

template <typename A, typename B, typename C>
void symmetric_transpose_product(const A& a, const B& b, C&& c) noexcept {
  detail::require_column_major<A>(), detail::require_column_major<B>(), detail::require_column_major<C>();
  eigen_assert(a.rows() == b.rows() && a.cols() == b.cols() && c.rows() == a.cols() && c.cols() == a.cols());
  eigen_assert(a.innerStride() == 1 && b.innerStride() == 1 && c.innerStride() == 1);
  symmetric_transpose_product(a.data(), a.outerStride(), b.data(), b.outerStride(), c.data(), c.outerStride(),
                              a.rows(), a.cols());
}

}  // namespace legstiff
