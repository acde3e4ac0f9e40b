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

TEST(MassFactorization, RejectsIndefinite) {
  const Model m = paper_quadruped();
  MassFactorization f(m);
  EXPECT_FALSE(f.compute(-MatrixX::Identity(m.nv(), m.nv())));
}
