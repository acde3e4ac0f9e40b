#include <gtest/gtest.h>

#include <random>
#include <vector>

#include "alloc_counter.hpp"
#include "legstiff/householder.hpp"

using namespace legstiff;

// Against Eigen's own HouseholderQR, on sizes past its 48-reflector block.
TEST(Householder, MatchesEigenQrWithoutAllocating) {
  std::mt19937 rng(5);
  std::normal_distribution<double> g;
  // 6 x 4: every reflector shorter than the length from which two columns share a pass (8); the others take the
  // pairs and, with an odd count of columns left, one column alone.
  for (const auto& [rows, cols] : {std::pair<int, int>{6, 4}, {12, 5}, {70, 56}, {120, 100}}) {
    MatrixX a = MatrixX::NullaryExpr(rows, cols, [&] { return g(rng); });
    MatrixX qr = a, q = MatrixX::Identity(rows, rows);
    VectorX coeffs(cols);
    legstiff_test::AllocationGuard guard;
    householder_qr_in_place(qr, coeffs);
    apply_householder_q(qr, coeffs, q);
    EXPECT_EQ(guard.count(), 0u) << rows << "x" << cols;
    const Eigen::HouseholderQR<MatrixX> ref(a);
    const MatrixX q_ref = ref.householderQ();
    EXPECT_LT((q - q_ref).norm(), 1e-10 * rows);
    const MatrixX r = qr.topRows(cols).triangularView<Eigen::Upper>();
    EXPECT_LT((q.leftCols(cols) * r - a).norm(), 1e-10 * a.norm());
    EXPECT_LT((q.transpose() * q - MatrixX::Identity(rows, rows)).norm(), 1e-10 * rows);
    EXPECT_TRUE(householder_full_rank(qr, cols, 1e-10));
    MatrixX formed(rows, rows);
    {
      legstiff_test::AllocationGuard formed_guard;
      form_householder_q(qr, coeffs, formed);
      EXPECT_EQ(formed_guard.count(), 0u);
    }
    EXPECT_LT((formed - q).norm(), 1e-13 * rows) << rows << "x" << cols;  // the same reflections, fewer columns
    a.col(cols - 1) = a.col(0);  // dependent columns are seen
    qr = a;
    householder_qr_in_place(qr, coeffs);
    EXPECT_FALSE(householder_full_rank(qr, cols, 1e-10));
  }
}

// Columns that end in exact zeros, as the relaxed QP's rows [B^ -L]^T do (L's triangle below a dense block), then
// an upper triangle, all zero below the diagonal: each reflector spans only to its column's last nonzero, and the
// factors are still Eigen's, with the reflectors' essential parts zero past that row.
TEST(Householder, ColumnsEndingInZerosAreFactorisedAsEigenDoes) {
  std::mt19937 rng(7);
  std::normal_distribution<double> g;
  const int top = 18, tri = 12, extra = 5, rows = top + tri, cols = tri + extra;
  MatrixX a = MatrixX::Zero(rows, cols);
  for (int j = 0; j < tri; ++j) {
    for (int i = 0; i < top; ++i) a(i, j) = g(rng);
    for (int i = 0; i <= j; ++i) a(top + i, j) = g(rng);  // column j ends at row top + j
  }
  for (int j = tri; j < cols; ++j) a(j - tri, j) = 1.0 + std::abs(g(rng));  // one entry each, as a torque row
  MatrixX qr = a, q = MatrixX::Identity(rows, rows);
  VectorX coeffs(cols);
  {
    legstiff_test::AllocationGuard guard;
    householder_qr_in_place(qr, coeffs);
    apply_householder_q(qr, coeffs, q);
    EXPECT_EQ(guard.count(), 0u);
  }
  for (int j = 0; j < tri; ++j)
    EXPECT_TRUE((qr.col(j).tail(rows - top - j - 1).array() == 0.0).all()) << "column " << j;
  const Eigen::HouseholderQR<MatrixX> ref(a);
  EXPECT_LT((q - MatrixX(ref.householderQ())).norm(), 1e-12 * rows);
  const MatrixX r = qr.topRows(cols).triangularView<Eigen::Upper>();
  const MatrixX r_ref = ref.matrixQR().topRows(cols).triangularView<Eigen::Upper>();
  EXPECT_LT((r - r_ref).norm(), 1e-12 * a.norm());
  EXPECT_LT((q.leftCols(cols) * r - a).norm(), 1e-12 * a.norm());
  VectorX x = VectorX::NullaryExpr(rows, [&] { return g(rng); }), y = x;
  apply_householder_qt(qr, coeffs, y);
  EXPECT_LT((y - q.transpose() * x).norm(), 1e-12 * x.norm());
  // The reflectors' lengths, as the vector products take them: column j < tri starts at row j and ends at
  // top + j. The products over those lengths are the full-length ones, less products with zero.
  std::vector<Eigen::Index> lengths(cols, -1);
  MatrixX qr2 = a;
  householder_qr_in_place(qr2, coeffs, lengths.data());
  EXPECT_EQ(qr2, qr);
  for (int j = 0; j < cols; ++j) {
    if (j < tri) EXPECT_EQ(lengths[j], top + 1) << "column " << j;
    EXPECT_GE(lengths[j], 1);
    EXPECT_LE(lengths[j], rows - j);
    EXPECT_TRUE((qr.col(j).tail(rows - j - lengths[j]).array() == 0.0).all()) << "column " << j;
  }
  VectorX yl = x, zl = x, z = x;
  {
    legstiff_test::AllocationGuard guard;
    apply_householder_qt(qr, coeffs, yl, lengths.data());
    apply_householder_q(qr, coeffs, zl, lengths.data());
    EXPECT_EQ(guard.count(), 0u);
  }
  apply_householder_q(qr, coeffs, z);
  EXPECT_LT((yl - y).norm(), 1e-14 * x.norm());
  EXPECT_LT((zl - z).norm(), 1e-14 * x.norm());
  EXPECT_LT((zl - q * x).norm(), 1e-12 * x.norm());
}

TEST(Householder, AnUpperTriangleIsLeftAsItIs) {
  MatrixX a = MatrixX::Zero(6, 4);
  for (int j = 0; j < 4; ++j)
    for (int i = 0; i <= j; ++i) a(i, j) = 1.0 + i + 4 * j;
  MatrixX qr = a;
  VectorX coeffs(4);
  householder_qr_in_place(qr, coeffs);
  EXPECT_TRUE((coeffs.array() == 0.0).all());
  EXPECT_EQ(qr, a);
}

// The substitutions with R on a factorised block (R's columns further apart than its rows), against Eigen's
// triangular solves: every size from one entry, both parities of the dot products' lanes.
TEST(Householder, SolvesWithRAndItsTransposeLikeEigenWithoutAllocating) {
  std::mt19937 rng(7);
  std::normal_distribution<double> g;
  int sizes = 0;
  for (int k = 1; k <= 21; ++k) {
    MatrixX store = MatrixX::NullaryExpr(k + 5, k + 1, [&] { return g(rng); });
    VectorX coeffs(k);
    auto qr = store.block(1, 1, k + 3, k);
    householder_qr_in_place(qr, coeffs);
    const MatrixX R = MatrixX(qr.topRows(k)).triangularView<Eigen::Upper>();
    const VectorX b = VectorX::NullaryExpr(k, [&] { return g(rng); });
    VectorX x = b, y = b;
    {
      legstiff_test::AllocationGuard guard;
      solve_r_transpose(qr, x);
      solve_r(qr, y);
      EXPECT_EQ(guard.count(), 0u);
    }
    const VectorX x_ref = R.transpose().triangularView<Eigen::Lower>().solve(b);
    const VectorX y_ref = R.triangularView<Eigen::Upper>().solve(b);
    EXPECT_LT((x - x_ref).norm(), 1e-11 * (1.0 + x_ref.norm())) << k;
    EXPECT_LT((y - y_ref).norm(), 1e-11 * (1.0 + y_ref.norm())) << k;
    EXPECT_LT((R.transpose() * x - b).norm(), 1e-11 * (1.0 + b.norm())) << k;
    EXPECT_LT((R * y - b).norm(), 1e-11 * (1.0 + b.norm())) << k;
    ++sizes;
  }
  EXPECT_EQ(sizes, 21);
}
