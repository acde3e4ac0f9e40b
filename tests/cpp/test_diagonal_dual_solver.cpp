// The diagonal-H dual solver (diagonal_dual_solver.cpp) against eiquadprog on random QPs, feasible, infeasible
// and degenerate, and on its refusals; it allocates nothing once reserved. The closed forms both backends must
// meet are in test_eiquadprog_solver.cpp.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "alloc_counter.hpp"
#include "legstiff/diagonal_dual_solver.hpp"

using namespace legstiff;
using legstiff_test::AllocationGuard;

namespace {

struct Counts {
  int optimal = 0, infeasible = 0, active = 0;
};

// Random diagonal QP: n_in rows through random points, so that some bind; `tight` moves the rows' offsets so that
// many problems have no point at all. `dependent` rows copy or combine earlier rows (friction facets meeting a
// normal row), `unit` rows bound single variables (torque limits), and the last `zero_tail` columns of CI are
// zero, as the QP says (ci_cols).
DenseQP random_qp(std::mt19937& rng, int n, int n_eq, int n_in, double tight, int dependent, int unit, int zero_tail) {
  std::normal_distribution<double> u(0.0, 1.0);
  std::uniform_real_distribution<double> pos(0.1, 10.0);
  DenseQP qp;
  qp.resize(n, n_eq, n_in + dependent + 2 * unit);
  for (int i = 0; i < n; ++i) qp.H(i, i) = pos(rng), qp.g[i] = 3.0 * u(rng);
  VectorX x0(n);
  for (int i = 0; i < n; ++i) x0[i] = u(rng);
  for (int e = 0; e < n_eq; ++e) {
    for (int j = 0; j < n; ++j) qp.CE(e, j) = u(rng);
    qp.ce0[e] = -qp.CE.row(e).dot(x0);
  }
  const int width = n - zero_tail;
  for (int i = 0; i < n_in; ++i) {
    for (int j = 0; j < width; ++j) qp.CI(i, j) = u(rng);
    qp.ci0[i] = -qp.CI.row(i).dot(x0) + 0.5 - tight * std::abs(u(rng));
  }
  for (int k = 0; k < dependent; ++k) {  // a copy of a row, or a sum of two, with a nearby offset
    const int a = static_cast<int>(rng() % n_in), b = static_cast<int>(rng() % n_in), row = n_in + k;
    qp.CI.row(row) = qp.CI.row(a);
    if (k % 2) qp.CI.row(row) += qp.CI.row(b);
    qp.ci0[row] = qp.ci0[a] + (k % 2 ? qp.ci0[b] : 0.0) + 0.1 * u(rng);
  }
  for (int k = 0; k < unit; ++k) {  // lo <= x_j <= hi, scaled
    const int j = static_cast<int>(rng() % width), row = n_in + dependent + 2 * k;
    const double scale = 0.5 + std::abs(u(rng));
    qp.CI(row, j) = scale;
    qp.ci0[row] = -scale * (x0[j] - 1.0 - std::abs(u(rng)));
    qp.CI(row + 1, j) = -1.0;
    qp.ci0[row + 1] = x0[j] + 1.0 + std::abs(u(rng));
  }
  if (zero_tail > 0) qp.ci_cols = width;
  return qp;
}

// Both solvers on one QP: the same status, and when optimal the same x, active set and multipliers.
void expect_same_answer(const DenseQP& qp, DenseQPSolver& ours, DenseQPSolver& reference, Counts& counts) {
  const int n = qp.n(), n_eq = qp.n_eq();
  VectorX x(n), x_ref(n);
  const QPStatus st_ref = reference.solve(qp, x_ref);
  ASSERT_TRUE(st_ref == QPStatus::Optimal || st_ref == QPStatus::Infeasible) << to_string(st_ref);
  AllocationGuard guard;
  const QPStatus st = ours.solve(qp, x);
  EXPECT_EQ(guard.count(), 0u);
  ASSERT_EQ(st, st_ref) << "n " << n << " n_eq " << n_eq << " n_in " << qp.n_in();
  if (st != QPStatus::Optimal) {
    ++counts.infeasible;
    return;
  }
  ++counts.optimal;
  EXPECT_LT((x - x_ref).lpNorm<Eigen::Infinity>(), 1e-8 * (1.0 + x_ref.lpNorm<Eigen::Infinity>())) << n;
  // The KKT conditions on their own: rows, stationarity H x + g = CE^T mu_E + CI_A^T mu_A, mu_A >= 0.
  EXPECT_LT((qp.CE * x + qp.ce0).lpNorm<Eigen::Infinity>(), 1e-9 * (1.0 + qp.ce0.lpNorm<Eigen::Infinity>()));
  EXPECT_GT((qp.CI * x + qp.ci0).minCoeff(), -1e-9 * (1.0 + qp.ci0.lpNorm<Eigen::Infinity>()));
  ASSERT_EQ(ours.active_set_size(), reference.active_set_size()) << n;
  VectorX stationarity = qp.H * x + qp.g;
  double scale = 1.0 + stationarity.lpNorm<Eigen::Infinity>();  // the sum's terms, for its rounding
  for (int k = 0; k < ours.active_set_size() - n_eq; ++k) {
    const int row = ours.active_inequality(k);
    const double mu = ours.active_multiplier(k);
    EXPECT_GE(mu, -1e-12);
    stationarity -= mu * qp.CI.row(row).transpose();
    scale += std::abs(mu) * qp.CI.row(row).lpNorm<Eigen::Infinity>();
    bool found = false;
    for (int j = 0; j < reference.active_set_size() - n_eq; ++j)
      if (reference.active_inequality(j) == row) {
        found = true;
        EXPECT_NEAR(mu, reference.active_multiplier(j), 1e-7 * (1.0 + std::abs(mu))) << "row " << row;
      }
    EXPECT_TRUE(found) << "row " << row;
    ++counts.active;
  }
  // The equalities' multipliers are what stationarity leaves: a least-squares fit of the residual on CE's rows.
  if (n_eq > 0) {
    const VectorX mu_e = qp.CE.transpose().colPivHouseholderQr().solve(stationarity);
    stationarity -= qp.CE.transpose() * mu_e;
  }
  EXPECT_LT(stationarity.lpNorm<Eigen::Infinity>(), 1e-9 * scale);
}

}  // namespace

TEST(DiagonalDualSolver, GivesEiquadprogsAnswerOnRandomDiagonalQPs) {
  std::mt19937 rng(20261224);
  Counts counts;
  // The controller's shapes among them: the reduced QP (6 x 58), the relaxed one (32 variables, 13 equalities,
  // rows on the first 19), the paper model's (11 x 5 x 18).
  for (auto [n, n_eq, n_in, dependent, unit, zero_tail] :
       {std::tuple{1, 0, 2, 0, 1, 0}, {3, 1, 6, 0, 0, 0}, {6, 0, 20, 4, 19, 0}, {11, 5, 8, 2, 5, 4},
        {12, 4, 30, 6, 6, 0},
        {32, 13, 20, 6, 19, 13}, {24, 0, 60, 0, 0, 0}}) {
    auto ours = make_diagonal_dual_solver(), reference = make_eiquadprog_solver();
    const DenseQP shape = random_qp(rng, n, n_eq, n_in, 0.0, dependent, unit, zero_tail);
    ours->reserve(n, n_eq, shape.n_in());
    reference->reserve(n, n_eq, shape.n_in());
    for (int trial = 0; trial < 60; ++trial) {
      const double tight = trial % 3 == 0 ? 0.0 : trial % 3 == 1 ? 0.5 : 2.0;
      const DenseQP qp = random_qp(rng, n, n_eq, n_in, tight, dependent, unit, zero_tail);
      expect_same_answer(qp, *ours, *reference, counts);
      if (HasFatalFailure()) return;
    }
  }
  std::printf("diagonal dual: %d optimal (%d active rows), %d infeasible\n", counts.optimal, counts.active,
              counts.infeasible);
  EXPECT_GT(counts.optimal, 150);   // optimal problems with rows that bind,
  EXPECT_GT(counts.active, 600);
  EXPECT_GT(counts.infeasible, 40);  // and problems without a point, were both reached
}

TEST(DiagonalDualSolver, RefusesWhatItCannotSolveWithAnError) {
  DenseQP qp;
  qp.resize(3, 2, 2);
  qp.H.setIdentity();
  qp.CE << 1.0, 1.0, 0.0, 2.0, 2.0, 0.0;  // the same row twice
  qp.ce0 << -1.0, -2.0;
  auto solver = make_diagonal_dual_solver();
  solver->reserve(3, 2, 2);
  VectorX x(3);
  EXPECT_EQ(solver->solve(qp, x), QPStatus::Error);  // dependent equalities
  qp.CE(1, 2) = 1.0;
  ASSERT_EQ(solver->solve(qp, x), QPStatus::Optimal);
  DenseQP bad = qp;
  bad.H(0, 1) = 0.1;  // not diagonal
  EXPECT_EQ(solver->solve(bad, x), QPStatus::Error);
  bad = qp;
  bad.H(2, 2) = 0.0;  // not positive
  EXPECT_EQ(solver->solve(bad, x), QPStatus::Error);
  bad.H(2, 2) = std::nan("");
  EXPECT_EQ(solver->solve(bad, x), QPStatus::Error);
  VectorX wrong(4);
  EXPECT_EQ(solver->solve(qp, wrong), QPStatus::Error);  // not the reserved shape
  DenseQP other;
  other.resize(3, 2, 3);
  other.H.setIdentity();
  EXPECT_EQ(solver->solve(other, x), QPStatus::Error);
  // After the refusals the solver still answers, H compared anew.
  EXPECT_EQ(solver->solve(qp, x), QPStatus::Optimal);
  EXPECT_LT((qp.CE * x + qp.ce0).norm(), 1e-14);
}

// Found by fuzz_qp. An inequality that repeats the equality row: after the equality's step from the unconstrained
// minimum (1e6 away, H spanning 2^-17 to 2^17) it reads -1e-9, and it lies in the active rows' span, so no step can
// move it. Its value there is implied by the equality's (b_p - r b_e = 0): it is passed over, not taken for a proof
// that the set is empty.
TEST(DiagonalDualSolver, ARowImpliedByTheActiveOnesIsNotAProofOfInfeasibility) {
  DenseQP qp;
  qp.resize(3, 1, 2);
  qp.H.diagonal() << std::ldexp(1.0, -17), 0.25, std::ldexp(1.0, 17);
  qp.g << 7.75, 0.8125, -8.0;
  qp.CE << -8.0, -8.0, -8.0;
  qp.ce0 << -8.0;
  qp.CI << -8.0, -8.0, -8.0, -8.0, -8.0, -8.0;
  qp.ci0 << -8.0, -8.0;
  auto solver = make_diagonal_dual_solver(), reference = make_eiquadprog_solver();
  solver->reserve(3, 1, 2);
  reference->reserve(3, 1, 2);
  VectorX x(3), x_ref(3);
  ASSERT_EQ(reference->solve(qp, x_ref), QPStatus::Optimal);
  ASSERT_EQ(solver->solve(qp, x), QPStatus::Optimal);
  EXPECT_LT((x - x_ref).lpNorm<Eigen::Infinity>(), 1e-8 * (1.0 + x_ref.lpNorm<Eigen::Infinity>()));
}

// Found by fuzz_qp. Rows 6 and 7 are opposite (a x <= -7.875 and a x >= 8): no point. On the way there a bound on
// x_0 lies in the active rows' span, up to 5e-12 of its norm after the rotations (rows scaled a thousandfold apart);
// taken as independent, the step along it was 1e26 long and the answer "optimal" at x = 1e16.
TEST(DiagonalDualSolver, ANearlyDependentRowTakesNoStep) {
  DenseQP qp;
  qp.resize(8, 0, 12);
  qp.H.diagonal() << 1024.0, VectorX::Constant(7, 1.0 / 1024.0);
  qp.H(2, 2) = 1.0;
  qp.g << VectorX::Constant(7, -8.0), 1.8125;
  qp.CI << 1.6875, -1.5, -8, -8, -8, -8, -8, -8,  //
      -8, -8, -8, -8, -8, -8, -5.5625, -8,          //
      -7.8125, -8, -8, -8, -8, -8, -8, -8,          //
      -7.8125, -8, -8, -8, -8, -8, -8, -8,          //
      -8, 0, 0, 0, 0, 0, 0, 0,                      //
      -8, -8, -8, -5.75, -8, -8, -6.8125, -8,       //
      -8, -7.8125, -8, -8, -8, -8, -8, -7.9375,     //
      8, 7.8125, 8, 8, 8, 8, 8, 7.9375,             //
      -8, -8, -8, -8, -2.3125, 1.75, 1.6875, -1.5,  //
      -8, -8, 1.9375, -3.625, -7.8125, -8, -8, -8,  //
      -8, -7, -8, 4.5625, -8, -8, -8, 4.5625,       //
      0, 0, 0, 0, 0, 0, 0, 7.9375;
  qp.ci0 << -8, -8, -8, -8, -8, -8, -7.875, -8, -8, -4, -8, -7.5625;
  auto solver = make_diagonal_dual_solver();
  solver->reserve(8, 0, 12);
  VectorX x(8);
  EXPECT_EQ(solver->solve(qp, x), QPStatus::Infeasible);
}
