#include <gtest/gtest.h>

#include <random>

#include "alloc_counter.hpp"
#include "legstiff/small_product.hpp"

using namespace legstiff;
using namespace legstiff_test;

namespace {

MatrixX random_matrix(std::mt19937& rng, Eigen::Index rows, Eigen::Index cols) {
  std::normal_distribution<double> normal;
  MatrixX m(rows, cols);
  for (Eigen::Index i = 0; i < m.size(); ++i) m.data()[i] = normal(rng);
  return m;
}

}  // namespace

TEST(SmallProduct, MultipliesLikeEigenOnBlocksOfEitherLayoutWithoutAllocating) {
  std::mt19937 rng(11);
  int cases = 0;
  // Rows reach every block (8, 4, 2 and the odd row) alone and together; columns the pairs and the odd one.
  for (int rows : {1, 2, 3, 4, 5, 7, 8, 9, 12, 15, 24}) {
    for (int inner : {1, 3, 18}) {
      for (int cols : {1, 2, 3, 6, 7}) {
        // a and b are blocks of larger matrices (column strides wider than their rows); c is a block of a
        // column-major and of a row-major matrix, whose entries outside it must stay as they were.
        const MatrixX a_store = random_matrix(rng, rows + 3, inner + 1), b_store = random_matrix(rng, inner + 2, cols);
        const auto a = a_store.block(1, 1, rows, inner);
        const auto b = b_store.bottomRows(inner);
        const MatrixX ref = a * b;
        MatrixX c_store = random_matrix(rng, rows + 2, cols + 1);
        RowMatrixX c_row_store = random_matrix(rng, rows + 1, cols + 2);
        const MatrixX c_before = c_store;
        const RowMatrixX c_row_before = c_row_store;
        {
          AllocationGuard guard;
          small_product(a, b, c_store.block(1, 0, rows, cols));
          small_product(a, b, c_row_store.block(0, 2, rows, cols));
          EXPECT_EQ(guard.count(), 0u);
        }
        const double tol = 1e-13 * (1.0 + a.norm() * b.norm());
        EXPECT_LT((c_store.block(1, 0, rows, cols) - ref).norm(), tol) << rows << " x " << inner << " x " << cols;
        EXPECT_LT((MatrixX(c_row_store.block(0, 2, rows, cols)) - ref).norm(), tol) << rows << " x " << cols;
        c_store.block(1, 0, rows, cols) = c_before.block(1, 0, rows, cols);
        c_row_store.block(0, 2, rows, cols) = c_row_before.block(0, 2, rows, cols);
        EXPECT_EQ(c_store, c_before) << "entries outside the column-major block";
        EXPECT_EQ(c_row_store, c_row_before) << "entries outside the row-major block";
        ++cases;
      }
    }
  }
  EXPECT_EQ(cases, 11 * 3 * 5);
}

TEST(SmallProduct, TakesTheTransposeOfARowMajorBlockAsItsLeftFactor) {
  // The reduced QP's rows: (M^-1 A^T)_tau^T Z, M^-1 A^T row-major.
  std::mt19937 rng(12);
  const RowMatrixX minv_at = random_matrix(rng, 24, 12);
  const MatrixX z = random_matrix(rng, 18, 6);
  RowMatrixX c(12, 6);
  {
    AllocationGuard guard;
    small_product(minv_at.bottomRows(18).transpose(), z, c);
    EXPECT_EQ(guard.count(), 0u);
  }
  const MatrixX ref = minv_at.bottomRows(18).transpose() * z;
  EXPECT_LT((MatrixX(c) - ref).norm(), 1e-13 * (1.0 + ref.norm()));
}

TEST(SmallProduct, SymmetricTransposeProductIsExactlySymmetricAndMatchesEigen) {
  std::mt19937 rng(13);
  for (int n : {1, 2, 5, 6, 12}) {
    for (int inner : {1, 6, 18, 24}) {
      const MatrixX s_half = random_matrix(rng, inner, inner);
      const MatrixX s = s_half + s_half.transpose();
      const MatrixX a_store = random_matrix(rng, inner + 2, n);
      const auto a = a_store.bottomRows(inner);
      const MatrixX b = s * a;
      MatrixX c_store = MatrixX::Constant(n + 1, n + 1, 7.0);
      {
        AllocationGuard guard;
        symmetric_transpose_product(a, b, c_store.topLeftCorner(n, n));
        EXPECT_EQ(guard.count(), 0u);
      }
      const MatrixX c = c_store.topLeftCorner(n, n), ref = a.transpose() * b;
      EXPECT_EQ(c, c.transpose()) << n << " x " << inner;
      EXPECT_LT((c - ref).norm(), 1e-12 * (1.0 + a.norm() * b.norm())) << n << " x " << inner;
      EXPECT_TRUE((c_store.rightCols(1).array() == 7.0).all() && (c_store.bottomRows(1).array() == 7.0).all());
    }
  }
}

TEST(SmallProduct, MatrixTimesVectorOfEitherLayoutAssignsAddsAndSubtractsLikeEigenWithoutAllocating) {
  std::mt19937 rng(14);
  int cases = 0;
  // Rows reach the column-major blocks (16, 8, 4, 2 and the odd row) and the row-major passes (4, 2 and the odd
  // row) alone and together; inner lengths both parities of the two-lane dots.
  for (int rows : {1, 2, 3, 5, 7, 9, 12, 16, 18, 24, 31}) {
    for (int inner : {1, 2, 5, 12, 24}) {
      const MatrixX a_store = random_matrix(rng, rows + 3, inner + 2);
      const RowMatrixX a_row_store = random_matrix(rng, rows + 2, inner + 3);
      const auto a = a_store.block(1, 2, rows, inner);          // column-major, columns wider apart than its rows
      const auto a_row = a_row_store.block(2, 1, rows, inner);  // row-major block
      const MatrixX a_t_store = random_matrix(rng, inner + 3, rows + 2);
      const auto a_t = a_t_store.block(2, 1, inner, rows).transpose();  // a column-major block's transpose
      const VectorX x_store = random_matrix(rng, inner + 2, 1);
      const auto x = x_store.segment(1, inner);
      const VectorX y0 = random_matrix(rng, rows + 2, 1);
      const MatrixX a_t_plain = a_t;
      for (ProductInto into : {ProductInto::Assign, ProductInto::Add, ProductInto::Subtract}) {
        const double sign = into == ProductInto::Subtract ? -1.0 : 1.0;
        const VectorX base = into == ProductInto::Assign ? VectorX::Zero(rows) : VectorX(y0.segment(1, rows));
        VectorX y_col = y0, y_row = y0, y_t = y0;
        {
          AllocationGuard guard;
          small_product_vector(a, x, y_col.segment(1, rows), into);
          small_product_vector(a_row, x, y_row.segment(1, rows), into);
          small_product_vector(a_t, x, y_t.segment(1, rows), into);
          EXPECT_EQ(guard.count(), 0u);
        }
        const double tol =
            1e-13 * (1.0 + y0.norm() + (a_store.norm() + a_row_store.norm() + a_t_store.norm()) * x.norm());
        EXPECT_LT((y_col.segment(1, rows) - (base + sign * (a * x))).norm(), tol) << rows << " x " << inner;
        EXPECT_LT((y_row.segment(1, rows) - (base + sign * (a_row * x))).norm(), tol) << rows << " x " << inner;
        EXPECT_LT((y_t.segment(1, rows) - (base + sign * (a_t_plain * x))).norm(), tol) << rows << " x " << inner;
        for (const VectorX* y : {&y_col, &y_row, &y_t}) {  // the entries around y's segment stay as they were
          EXPECT_EQ((*y)[0], y0[0]);
          EXPECT_EQ((*y)[rows + 1], y0[rows + 1]);
        }
        ++cases;
      }
    }
  }
  EXPECT_EQ(cases, 11 * 5 * 3);
}
