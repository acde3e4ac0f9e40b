#include <gtest/gtest.h>

#include <random>

#include "alloc_counter.hpp"
#include "legstiff/householder.hpp"

using namespace legstiff;

// Against Eigen's own HouseholderQR, on sizes past its 48-reflector block.
TEST(Householder, MatchesEigenQrWithoutAllocating) {
  std::mt19937 rng(5);
  std::normal_distribution<double> g;
  for (const auto& [rows, cols] : {std::pair<int, int>{12, 5}, {70, 56}, {120, 100}}) {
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
    a.col(cols - 1) = a.col(0);  // dependent columns are seen
    qr = a;
    householder_qr_in_place(qr, coeffs);
    EXPECT_FALSE(householder_full_rank(qr, cols, 1e-10));
  }
}
