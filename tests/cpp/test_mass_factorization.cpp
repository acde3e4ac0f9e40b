#include <gtest/gtest.h>

#include <Eigen/Cholesky>

#include "alloc_counter.hpp"
#include "legstiff/dynamics.hpp"
#include "legstiff/mass_factorization.hpp"
#include "legstiff/sample_models.hpp"
#include "legstiff/urdf.hpp"
#include "test_support.hpp"

using namespace legstiff;
using namespace legstiff_test;

TEST(MassFactorization, SolvesLikeDenseCholeskyWithoutAllocating) {
  std::vector<std::pair<Model, VectorX>> robots{{paper_quadruped(), paper_quadruped_q0()}};
  {  // B1+Z1 is always part of the suite (the test build requires example-robot-data)
    const Model b1 = model_from_urdf(b1_z1_urdf(), FloatingBase::Spatial);
    robots.emplace_back(b1, b1.neutral());
  }
  std::mt19937 rng(11);
  for (const auto& [model, q_ref] : robots) {
    Data d(model);
    MassFactorization f(model);
    VectorX q, v;
    for (int i = 0; i < 10; ++i) {
      random_state(model, rng, q_ref, q, v);
      const MatrixX M = crba(model, d, q);
      // Every width the row solves dispatch to a fixed-size kernel (1, 2, 3, 4, 6, 12), and two that run the
      // dynamic one (5, 7).
      for (const int width : {1, 2, 3, 4, 5, 6, 7, 12}) {
        MatrixX X = MatrixX::Random(model.nv(), width);
        // The last dofs' rows zero: the end of a chain, whose rows solve_lt_rows leaves unread (both models end
        // in a chain of three). Row 6, the first joint past the base, zero too: its descendants' are not, so it
        // must not be skipped.
        X.bottomRows(3).setZero();
        X.row(6).setZero();
        const MatrixX ref = M.llt().solve(X);
        RowMatrixX Xr = X;
        AllocationGuard guard;
        ASSERT_TRUE(f.compute(M));
        f.solve_in_place(X);
        // The row-wise solves on a row-major block, the form the contact terms use: M^-1 = L^-1 L^-T.
        f.solve_lt_rows(Xr);
        f.solve_l_rows(Xr);
        EXPECT_EQ(guard.count(), 0u);
        EXPECT_LT((MatrixX(Xr) - ref).norm(), 1e-10 * std::max(1.0, ref.norm())) << model.name() << " " << width;
        EXPECT_LT((X - ref).norm(), 1e-10 * std::max(1.0, ref.norm())) << model.name() << " " << width;
      }
      const MatrixX L = MatrixX(f.factor()).triangularView<Eigen::Lower>();
      EXPECT_LT((L.transpose() * L - M).norm(), 1e-10 * M.norm());
    }
  }
}

TEST(MassFactorization, MultipliesByTheFactorAndItsTransposeLikeTheDenseFactorWithoutAllocating) {
  const Model b1 = model_from_urdf(b1_z1_urdf(), FloatingBase::Spatial);
  std::vector<std::pair<Model, VectorX>> robots{{paper_quadruped(), paper_quadruped_q0()}, {b1, b1.neutral()}};
  std::mt19937 rng(12);
  int cases = 0;
  for (const auto& [model, q_ref] : robots) {
    Data d(model);
    MassFactorization f(model);
    VectorX q, v;
    random_state(model, rng, q_ref, q, v);
    const MatrixX M = crba(model, d, q);
    ASSERT_TRUE(f.compute(M));
    const MatrixX L = MatrixX(f.factor()).triangularView<Eigen::Lower>();
    // Dofs from the root to a leaf, out of order: every row of L^T X sums over a dof's descendants.
    const std::vector<int> dofs{model.nv() - 1, 0, model.nv() / 2, 6};
    // The fixed widths (1, 2, 3, 4, 6, 12: the odd lanes and the pairs) and two that take the run-time loop.
    for (const int width : {1, 2, 3, 4, 5, 6, 7, 12}) {
      const RowMatrixX X = MatrixX::Random(model.nv(), width);
      MatrixX Y_store = MatrixX::Constant(model.nv() + 2, width, 7.0), T_store = MatrixX::Constant(6, width, 7.0);
      {
        AllocationGuard guard;
        f.multiply_l(X, Y_store.topRows(model.nv()));
        f.multiply_lt_rows(dofs, Y_store.topRows(model.nv()), T_store.bottomRows(4));
        EXPECT_EQ(guard.count(), 0u);
      }
      const MatrixX Y = L * MatrixX(X);
      EXPECT_LT((Y_store.topRows(model.nv()) - Y).norm(), 1e-13 * (1.0 + Y.norm())) << model.name() << " " << width;
      const MatrixX LtY = L.transpose() * Y;  // = M X
      for (int r = 0; r < 4; ++r)
        EXPECT_LT((T_store.row(2 + r) - LtY.row(dofs[r])).norm(), 1e-12 * (1.0 + LtY.norm())) << width << " " << r;
      EXPECT_LT((LtY - M * MatrixX(X)).norm(), 1e-10 * (1.0 + LtY.norm()));
      EXPECT_TRUE((Y_store.bottomRows(2).array() == 7.0).all() && (T_store.topRows(2).array() == 7.0).all());
      ++cases;
    }
  }
  EXPECT_EQ(cases, 2 * 8);
}

TEST(MassFactorization, RejectsIndefinite) {
  const Model m = paper_quadruped();
  MassFactorization f(m);
  EXPECT_FALSE(f.compute(-MatrixX::Identity(m.nv(), m.nv())));
}
