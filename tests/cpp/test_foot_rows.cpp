#include <gtest/gtest.h>

#include <random>

#include "alloc_counter.hpp"
#include "legstiff/foot_rows.hpp"
#include "legstiff/spatial.hpp"

using namespace legstiff;
using namespace legstiff_test;

// foot_rows_product against Eigen's own product, on the operand shapes the controller passes: a foot's rows of a
// row-major map, G as a block, a transposed vector or a transposed block, written into a block of a wider
// column-major matrix, whose other entries stay as they were; and into a row-major one. p reaches the pairs of
// rows alone (2, 8), the odd row alone (1) and both (3).
TEST(FootRows, EqualsEigensProductOnRowMajorAndColumnMajorMapsWithoutAllocating) {
  std::mt19937 rng(11);
  std::normal_distribution<double> normal;
  int cases = 0;
  for (int d : {2, 3}) {
    for (int p : {1, 2, 3, 8}) {
      for (int n : {1, 7, 19}) {
        MatrixX G_all(3 * p, d);
        RowMatrixX B_row(4 * d, n);
        MatrixX B_col(4 * d, n);
        for (Eigen::Index i = 0; i < G_all.size(); ++i) G_all.data()[i] = normal(rng);
        for (Eigen::Index i = 0; i < B_row.size(); ++i) B_row.data()[i] = normal(rng);
        B_col = B_row;
        const auto G = G_all.middleRows(p, p);  // a block, as the controller's friction_G_.middleRows
        const MatrixX ref = G * B_row.middleRows(2 * d, d);
        MatrixX out_row = MatrixX::Constant(p + 3, n + 2, 7.0), out_col = out_row;
        {
          AllocationGuard guard;
          foot_rows_product(G, B_row.middleRows(2 * d, d), out_row.block(1, 2, p, n));
          foot_rows_product(G, B_col.middleRows(2 * d, d), out_col.block(1, 2, p, n));
          EXPECT_EQ(guard.count(), 0u);
        }
        EXPECT_LE((out_row.block(1, 2, p, n) - ref).cwiseAbs().maxCoeff(), 1e-14 * (1.0 + ref.cwiseAbs().maxCoeff()));
        EXPECT_EQ(out_row, out_col);  // the same sums in the same order, whatever B's layout
        MatrixX untouched = out_row;
        untouched.block(1, 2, p, n).setConstant(7.0);
        EXPECT_TRUE((untouched.array() == 7.0).all()) << "an entry outside the block was written";
        // Into a row-major block, where a pair of rows is two stores; and G as a transposed block, as the tangents.
        RowMatrixX out_rm = RowMatrixX::Constant(p + 2, n + 1, 7.0);
        const MatrixX Gt_all = G_all.transpose();
        foot_rows_product(Gt_all.middleCols(p, p).transpose(), B_row.middleRows(2 * d, d), out_rm.block(2, 1, p, n));
        EXPECT_EQ(MatrixX(out_rm.block(2, 1, p, n)), MatrixX(out_row.block(1, 2, p, n)));
        out_rm.block(2, 1, p, n).setConstant(7.0);
        EXPECT_TRUE((out_rm.array() == 7.0).all()) << "an entry outside the row-major block was written";
        // A single row from a transposed vector, as the normal rows are formed.
        const Vector3 v(normal(rng), normal(rng), normal(rng));
        Eigen::RowVectorXd row = Eigen::RowVectorXd::Zero(n);
        foot_rows_product(v.head(d).transpose(), B_row.middleRows(d, d), row);
        const Eigen::RowVectorXd row_ref = v.head(d).transpose() * B_row.middleRows(d, d);
        EXPECT_LE((row - row_ref).cwiseAbs().maxCoeff(), 1e-14 * (1.0 + row_ref.cwiseAbs().maxCoeff()));
        ++cases;
      }
    }
  }
  EXPECT_EQ(cases, 24);
}
