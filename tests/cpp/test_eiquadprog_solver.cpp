// The DenseQPSolver backends, eiquadprog and the controller's diagonal dual solver, against closed forms: a
// separable QP with bounds (x = clip(-g/h)), a least-norm point on a hyperplane, and an infeasible pair of bounds;
// their active sets and multipliers are the KKT ones.
#include <gtest/gtest.h>

#include <functional>
#include <random>

#include "legstiff/diagonal_dual_solver.hpp"
#include "legstiff/qp_solver.hpp"

using namespace legstiff;

namespace {
const std::function<std::unique_ptr<DenseQPSolver>()> kBackends[] = {make_eiquadprog_solver, make_diagonal_dual_solver};
}

TEST(QPSolverBackends, SeparableBoxQPsMatchTheirClosedFormWithTheirActiveSet) {
  for (const auto& make : kBackends) {
    std::mt19937 rng(20261217);
    std::uniform_real_distribution<double> u(-2.0, 2.0), pos(0.5, 3.0);
    const int n = 6;
    auto solver = make();
    solver->reserve(n, 0, 2 * n);
    int clipped_total = 0;
    for (int trial = 0; trial < 50; ++trial) {
      DenseQP qp;
      qp.resize(n, 0, 2 * n);
      VectorX h(n), lo(n), hi(n);
      for (int i = 0; i < n; ++i) {
        h[i] = pos(rng);
        qp.g[i] = u(rng);
        lo[i] = -0.5 * pos(rng);
        hi[i] = 0.5 * pos(rng);
      }
      qp.H = h.asDiagonal();
      qp.CI.topRows(n).setIdentity();  // x - lo >= 0
      qp.ci0.head(n) = -lo;
      qp.CI.bottomRows(n) = -MatrixX::Identity(n, n);  // hi - x >= 0
      qp.ci0.tail(n) = hi;
      VectorX x(n);
      ASSERT_EQ(solver->solve(qp, x), QPStatus::Optimal) << solver->name();
      const VectorX expected = (-qp.g.cwiseQuotient(h)).cwiseMax(lo).cwiseMin(hi);
      EXPECT_LT((x - expected).lpNorm<Eigen::Infinity>(), 1e-12);
      // Active: exactly the clipped coordinates, each with the multiplier |h x + g| of its bound.
      int clipped = 0;
      for (int i = 0; i < n; ++i) clipped += expected[i] != -qp.g[i] / h[i];
      ASSERT_EQ(solver->active_set_size(), clipped);
      for (int k = 0; k < clipped; ++k) {
        const int row = solver->active_inequality(k), i = row % n;
        EXPECT_NE(expected[i], -qp.g[i] / h[i]);
        EXPECT_NEAR(solver->active_multiplier(k), std::abs(h[i] * x[i] + qp.g[i]), 1e-12);
      }
      clipped_total += clipped;
    }
    EXPECT_GT(clipped_total, 20);  // the bounds bound often enough that the active set was tested
  }
}

TEST(QPSolverBackends, LeastNormPointOnAHyperplane) {
  // min |x|^2 / 2 subject to a^T x = b: x = a b / |a|^2.
  for (const auto& make : kBackends) {
    DenseQP qp;
    qp.resize(3, 1, 0);
    qp.H.setIdentity();
    const Vector3 a(1.0, -2.0, 0.5);
    qp.CE.row(0) = a.transpose();
    qp.ce0[0] = -4.0;  // a^T x - 4 = 0
    auto solver = make();
    solver->reserve(3, 1, 0);
    VectorX x(3);
    ASSERT_EQ(solver->solve(qp, x), QPStatus::Optimal) << solver->name();
    EXPECT_LT((x - a * 4.0 / a.squaredNorm()).norm(), 1e-14) << solver->name();
  }
}

TEST(QPSolverBackends, IncompatibleBoundsAreInfeasible) {
  const char* names[] = {"eiquadprog-fast", "diagonal-dual"};
  for (int b = 0; b < 2; ++b) {
    DenseQP qp;
    qp.resize(1, 0, 2);
    qp.H(0, 0) = 1.0;
    qp.CI << 1.0, -1.0;  // x >= 1 and -x >= 1
    qp.ci0 << -1.0, -1.0;
    auto solver = kBackends[b]();
    solver->reserve(1, 0, 2);
    VectorX x(1);
    EXPECT_EQ(solver->solve(qp, x), QPStatus::Infeasible);
    EXPECT_STREQ(to_string(QPStatus::Infeasible), "infeasible");
    EXPECT_STREQ(solver->name(), names[b]);
  }
}
