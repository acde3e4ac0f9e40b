#include <gtest/gtest.h>

#include <random>

#include <Eigen/Cholesky>

#include "alloc_counter.hpp"
#include "legstiff/cholesky_rows.hpp"

using namespace legstiff;
using namespace legstiff_test;

TEST(CholeskyRows, SolvesLikeEigensLltOnWholeMatricesAndColumnBlocksWithoutAllocating) {
  std::mt19937 rng(5);
  std::normal_distribution<double> normal;
  for (int n : {1, 4, 12, 25}) {
    for (int k : {1, 2, 3, 4, 6, 8, 13, 14, 16, 18, 19, 31}) {  // every block width, alone and together
      MatrixX A(n, n + 3);
      for (Eigen::Index i = 0; i < A.size(); ++i) A.data()[i] = normal(rng);
      const MatrixX S = A * A.transpose() + 1e-3 * MatrixX::Identity(n, n);
      const Eigen::LLT<MatrixX> llt(S);
      RowMatrixX X(n, k + 2);  // a column block of it has an outer stride wider than its k columns
      for (Eigen::Index i = 0; i < X.size(); ++i) X.data()[i] = normal(rng);
      const MatrixX ref = llt.solve(MatrixX(X.leftCols(k)));
      const RowMatrixX untouched = X.rightCols(2);
      RowMatrixX whole = X.leftCols(k);
      {
        AllocationGuard guard;
        cholesky_solve_rows(llt.matrixLLT(), X.leftCols(k));
        cholesky_solve_rows(llt.matrixLLT(), whole);
        EXPECT_EQ(guard.count(), 0u);
      }
      const double tol = 1e-10 * (1.0 + ref.norm()) * (1.0 + S.norm() * llt.solve(MatrixX::Identity(n, n)).norm());
      EXPECT_LT((MatrixX(X.leftCols(k)) - ref).norm(), tol) << n << " x " << k;
      EXPECT_LT((MatrixX(whole) - ref).norm(), tol) << n << " x " << k;
      EXPECT_EQ(X.rightCols(2), untouched) << "the columns outside the block";
    }
  }
}

TEST(CholeskyRows, SolvesOneVectorLikeEigensLltWithoutAllocating) {
  std::mt19937 rng(6);
  std::normal_distribution<double> normal;
  for (int n : {1, 2, 5, 12, 25}) {
    MatrixX A(n, n + 3);
    for (Eigen::Index i = 0; i < A.size(); ++i) A.data()[i] = normal(rng);
    const MatrixX S = A * A.transpose() + 1e-3 * MatrixX::Identity(n, n);
    const Eigen::LLT<MatrixX> llt(S);
    VectorX x(n);
    for (Eigen::Index i = 0; i < n; ++i) x[i] = normal(rng);
    const VectorX ref = llt.solve(x);
    {
      AllocationGuard guard;
      cholesky_solve_vector(llt.matrixLLT(), x);
      EXPECT_EQ(guard.count(), 0u);
    }
    const double tol = 1e-10 * (1.0 + ref.norm()) * (1.0 + S.norm() * llt.solve(MatrixX::Identity(n, n)).norm());
    EXPECT_LT((x - ref).norm(), tol) << n;
  }
}

// SmallCholesky against Eigen's LLT: the same lower triangle, and the same solves, on SPD matrices of 1 to 25 rows;
// and no factor for a matrix that is not positive definite (an indefinite one, a zero pivot, a NaN) or of another
// size. compute() allocates nothing.
TEST(CholeskyRows, SmallCholeskyFactorsLikeEigensLltAndRefusesWhatItCannotFactor) {
  std::mt19937 rng(7);
  std::normal_distribution<double> normal;
  for (int n : {1, 2, 6, 12, 13, 25}) {
    MatrixX A(n, n + 3);
    for (Eigen::Index i = 0; i < A.size(); ++i) A.data()[i] = normal(rng);
    const MatrixX S = A * A.transpose() + 1e-3 * MatrixX::Identity(n, n);
    const Eigen::LLT<MatrixX> llt(S);
    SmallCholesky small(n);
    {
      AllocationGuard guard;
      ASSERT_TRUE(small.compute(S)) << n;
      EXPECT_EQ(guard.count(), 0u);
    }
    EXPECT_TRUE(small.ok());
    const MatrixX L = small.matrixLLT().triangularView<Eigen::Lower>(), L_ref = llt.matrixL();
    EXPECT_LT((L - L_ref).norm(), 1e-12 * L_ref.norm()) << n;
    VectorX x = VectorX::NullaryExpr(n, [&] { return normal(rng); });
    const VectorX ref = llt.solve(x);
    small.solve_in_place(x);
    EXPECT_LT((x - ref).norm(), 1e-9 * (1.0 + ref.norm())) << n;

    MatrixX indefinite = S;
    indefinite(n - 1, n - 1) = -1.0;  // the last pivot goes negative
    EXPECT_FALSE(small.compute(indefinite)) << n;
    EXPECT_FALSE(small.ok());
    MatrixX zero_pivot = S;
    zero_pivot.row(0).setZero();
    zero_pivot.col(0).setZero();
    EXPECT_FALSE(small.compute(zero_pivot)) << n;
    MatrixX with_nan = S;
    with_nan(n - 1, 0) = std::nan("");
    EXPECT_FALSE(small.compute(with_nan)) << n;  // reaches the last pivot
    EXPECT_FALSE(small.compute(MatrixX::Identity(n + 1, n + 1))) << n;
  }
}
