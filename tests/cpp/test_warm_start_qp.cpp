// The warm start (warm_start_qp.cpp) against a fresh eiquadprog on each problem: over sequences of slowly moving
// random QPs it must give the cold solver's answer, whether the guessed active set was kept or refused.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>

#include "alloc_counter.hpp"
#include "legstiff/warm_start_qp.hpp"

using namespace legstiff;
using legstiff_test::AllocationGuard;

namespace {

// A strictly convex QP with equalities and inequalities, feasible at x0 by construction.
struct MovingQP {
  DenseQP qp;
  MatrixX H0, CE0, CI0;
  VectorX g0, x0;
  // diagonal: H as the controller's QPs have it (the solver's scaling path), else dense (its LLT path).
  // box: 2n rows more, a lower and an upper bound on each variable (one nonzero each, scaled), as torque limits.
  // zero_tail: CI's last columns zero, and the QP says so (ci_cols), as the controller's relaxed QP does.
  MovingQP(int n, int n_eq, int n_in, std::mt19937& rng, bool diagonal = false, bool box = false, int zero_tail = 0) {
    std::normal_distribution<double> u(0.0, 1.0);
    auto rnd = [&](int r, int c) { return MatrixX(MatrixX::NullaryExpr(r, c, [&] { return u(rng); })); };
    const MatrixX R = rnd(n, n);
    H0 = R * R.transpose() + MatrixX::Identity(n, n);
    if (diagonal) H0 = MatrixX(H0.diagonal().asDiagonal());
    CE0 = rnd(n_eq, n);
    CI0 = rnd(n_in, n);
    if (box) {
      CI0.conservativeResize(n_in + 2 * n, n);
      CI0.bottomRows(2 * n).setZero();
      for (int j = 0; j < n; ++j) CI0(n_in + 2 * j, j) = 0.5 + std::abs(u(rng)), CI0(n_in + 2 * j + 1, j) = -2.0;
    }
    CI0.rightCols(zero_tail).setZero();
    g0 = 3.0 * rnd(n, 1);
    x0 = rnd(n, 1);
    qp.resize(n, n_eq, static_cast<int>(CI0.rows()));
    if (zero_tail > 0) qp.ci_cols = n - zero_tail;
  }
  // Tick t: the data drift slowly, as a control loop's do; the rows stay satisfiable at x0 + 0.3 sin(t).
  void at(double t) {
    qp.H = H0;
    qp.g = g0 * std::cos(0.1 * t);
    qp.CE = CE0;
    qp.CI = CI0;
    qp.CI.row(0) *= 1.0 + 0.2 * std::sin(0.07 * t);
    const VectorX xf = x0 * (1.0 + 0.3 * std::sin(0.05 * t));
    qp.ce0 = -qp.CE * xf;
    qp.ci0 = -qp.CI * xf + VectorX::Constant(qp.n_in(), 0.5);  // 0.5 of slack at xf: the interior is not empty
  }
};

// One tick of `m`, solved by both: the warm solver must give the cold one's x, active set and multipliers, in any
// order. Returns how many active rows are at or past first_counted (-1 when a solve failed).
int expect_cold_answer(MovingQP& m, double t, WarmStartQPSolver& solver, DenseQPSolver& cold, int first_counted) {
  const int n = m.qp.n(), n_eq = m.qp.n_eq();
  VectorX x(n), x_cold(n);
  m.at(t);
  if (cold.solve(m.qp, x_cold) != QPStatus::Optimal || solver.solve(m.qp, x) != QPStatus::Optimal) {
    ADD_FAILURE() << "a solve failed at n = " << n << ", t = " << t;
    return -1;
  }
  EXPECT_LT((x - x_cold).lpNorm<Eigen::Infinity>(), 1e-8 * (1.0 + x_cold.lpNorm<Eigen::Infinity>()))
      << n << " " << t << (solver.warm_started() ? " warm" : " cold");
  EXPECT_EQ(solver.active_set_size(), cold.active_set_size()) << n << " " << t;
  int counted = 0;
  for (int k = 0; k < solver.active_set_size() - n_eq; ++k) {
    bool found = false;
    for (int j = 0; j < cold.active_set_size() - n_eq; ++j)
      if (cold.active_inequality(j) == solver.active_inequality(k)) {
        found = true;
        EXPECT_NEAR(solver.active_multiplier(k), cold.active_multiplier(j),
                    1e-7 * (1.0 + std::abs(cold.active_multiplier(j))))
            << "row " << solver.active_inequality(k) << " at " << n << " " << t;
      }
    EXPECT_TRUE(found) << "row " << solver.active_inequality(k) << " at " << n << " " << t;
    counted += solver.active_inequality(k) >= first_counted;
  }
  EXPECT_EQ(solver.iterations() == 0, solver.warm_started());
  return counted;
}

}  // namespace

TEST(WarmStartQP, GivesTheColdSolversAnswerAlongMovingProblems) {
  std::mt19937 rng(20261217);
  int warm = 0, corrected = 0, refused = 0, active = 0;
  for (auto [n, n_eq, n_in, diagonal] :
       {std::tuple{6, 0, 12, false}, {10, 3, 20, false}, {30, 12, 60, false}, {10, 3, 20, true}, {30, 12, 60, true}}) {
    MovingQP m(n, n_eq, n_in, rng, diagonal);
    WarmStartQPSolver solver(make_eiquadprog_solver());
    solver.reserve(n, n_eq, n_in);
    auto cold = make_eiquadprog_solver();
    cold->reserve(n, n_eq, n_in);
    for (int t = 0; t < 200; ++t) {
      const int rows = expect_cold_answer(m, t, solver, *cold, 0);
      ASSERT_GE(rows, 0);
      active += rows;
      if (t == 0) continue;
      if (!solver.warm_started())
        ++refused;
      else
        (solver.corrections() == 0 ? warm : corrected)++;
    }
  }
  std::printf("moving QPs: %d ticks held the last set, %d a corrected one, %d went cold\n", warm, corrected, refused);
  // Both warm branches were exercised, on problems whose rows bind: the last set, and a corrected set (checked above
  // against the cold solver like the rest). The cold solver after a refused guess: the tests below.
  EXPECT_GT(warm, 500);
  EXPECT_GT(corrected, 20);
  EXPECT_GT(active, 1000);
}

// Rows of CI on its leading columns only, and the QP says so (ci_cols): the warm solver skips the rest. It must
// give the cold solver's answer (which reads every column), and take the warm route on the same ticks as a warm
// solver not told (a wrong skip would be refused by the checks, and show only as ticks gone cold). W's columns are
// reused between the guessed rows and CE's, so an entry left from the last solve would show here.
TEST(WarmStartQP, RowsOnLeadingColumnsGiveTheColdSolversAnswer) {
  std::mt19937 rng(20261223);
  int warm = 0, active = 0;
  for (auto [n, n_eq, n_in, diagonal] : {std::tuple{32, 13, 56, true}, {20, 6, 30, false}}) {
    MovingQP m(n, n_eq, n_in, rng, diagonal, false, n / 3);
    ASSERT_EQ(m.qp.ci_width(), n - n / 3);
    WarmStartQPSolver told(make_eiquadprog_solver()), not_told(make_eiquadprog_solver());
    told.reserve(n, n_eq, n_in);
    not_told.reserve(n, n_eq, n_in);
    auto cold = make_eiquadprog_solver();
    cold->reserve(n, n_eq, n_in);
    VectorX x(n);
    for (int t = 0; t < 200; ++t) {
      const int rows = expect_cold_answer(m, t, told, *cold, 0);
      ASSERT_GE(rows, 0);
      DenseQP unmarked = m.qp;
      unmarked.ci_cols = -1;
      ASSERT_EQ(not_told.solve(unmarked, x), QPStatus::Optimal);
      EXPECT_EQ(told.warm_started(), not_told.warm_started()) << n << " " << t;
      active += rows;
      warm += t > 0 && told.warm_started();
    }
  }
  std::printf("rows on leading columns: %d ticks answered warm, %d active rows in all\n", warm, active);
  EXPECT_GT(warm, 200);
  EXPECT_GT(active, 500);
}

// Guessed rows that bound one variable each fix it, and with a diagonal H the KKT solve runs over the other
// variables and rows only. Against eiquadprog on every tick: the same x, active set and multipliers (the bounds'
// from stationarity on their own variable). Ticks answered warm with bounds in the set are counted: that path ran.
TEST(WarmStartQP, BoundsInTheGuessAreFixedAndGiveTheColdSolversAnswer) {
  std::mt19937 rng(20261218);
  int warm_with_bounds = 0, warm_without = 0;
  for (auto [n, n_eq, n_in, diagonal] : {std::tuple{8, 2, 4, true}, {25, 7, 20, true}, {12, 3, 6, false}}) {
    MovingQP m(n, n_eq, n_in, rng, diagonal, true);
    WarmStartQPSolver solver(make_eiquadprog_solver());
    solver.reserve(n, n_eq, m.qp.n_in());
    auto cold = make_eiquadprog_solver();
    cold->reserve(n, n_eq, m.qp.n_in());
    for (int t = 0; t < 200; ++t) {
      const int bounds = expect_cold_answer(m, t, solver, *cold, n_in);  // the box rows come after the n_in
      ASSERT_GE(bounds, 0);
      if (t > 0 && solver.warm_started() && diagonal) (bounds > 0 ? warm_with_bounds : warm_without)++;
    }
  }
  std::printf("diagonal H: %d ticks answered warm with bounds fixed, %d without a bound in the set\n",
              warm_with_bounds, warm_without);
  EXPECT_GT(warm_with_bounds, 100);
}

TEST(WarmStartQP, AnInfeasibleProblemIsReportedAndTheLastOptimalSetStaysTheGuess) {
  DenseQP qp;
  qp.resize(2, 0, 2);
  qp.H.setIdentity();
  qp.CI << 1.0, 0.0, -1.0, 0.0;  // x0 >= 1 and x0 <= 2
  qp.ci0 << -1.0, 2.0;
  WarmStartQPSolver solver(make_eiquadprog_solver());
  solver.reserve(2, 0, 2);
  VectorX x(2);
  ASSERT_EQ(solver.solve(qp, x), QPStatus::Optimal);
  EXPECT_NEAR(x[0], 1.0, 1e-12);
  qp.ci0[1] = 0.5;  // x0 <= 0.5: no point; the guess {x0 >= 1} gives x0 = 1, which breaks the second row
  EXPECT_EQ(solver.solve(qp, x), QPStatus::Infeasible);
  EXPECT_FALSE(solver.warm_started());
  EXPECT_EQ(solver.active_set_size(), 0) << "no solution, so no active set is reported";
  // A control loop's infeasible ticks come in runs between feasible ones: the set from before the run answers the
  // first feasible problem after it, as a fresh guess would.
  qp.ci0[1] = 2.0;
  ASSERT_EQ(solver.solve(qp, x), QPStatus::Optimal);
  EXPECT_TRUE(solver.warm_started()) << "the set from before the infeasible solve";
  EXPECT_NEAR(x[0], 1.0, 1e-12);
  EXPECT_NEAR(x[1], 0.0, 1e-12);
  ASSERT_EQ(solver.active_set_size(), 1);
  EXPECT_EQ(solver.active_inequality(0), 0);
  EXPECT_NEAR(solver.active_multiplier(0), 1.0, 1e-12);  // d/dx0 of x0^2 / 2 at x0 = 1
}

TEST(WarmStartQP, ADependentGuessIsRefusedAndAWrongSignCorrected) {
  // min |x - (2, 2)|^2 / 2 with x0 <= 1 and x1 <= 1: both rows active.
  DenseQP qp;
  qp.resize(2, 0, 3);
  qp.H.setIdentity();
  qp.g << -2.0, -2.0;
  qp.CI << -1.0, 0.0, 0.0, -1.0, -1.0, -1.0;
  qp.ci0 << 1.0, 1.0, 10.0;
  WarmStartQPSolver solver(make_eiquadprog_solver());
  solver.reserve(2, 0, 3);
  VectorX x(2);
  ASSERT_EQ(solver.solve(qp, x), QPStatus::Optimal);
  ASSERT_EQ(solver.active_set_size(), 2);
  // Row 1 becomes row 0 again: the guessed rows are dependent, and the answer is x = (1, 2) with one row active.
  qp.CI.row(1) = qp.CI.row(0);
  ASSERT_EQ(solver.solve(qp, x), QPStatus::Optimal);
  EXPECT_FALSE(solver.warm_started());
  EXPECT_LT((x - Eigen::Vector2d(1.0, 2.0)).norm(), 1e-12);
  // The target moves inside x0 <= 1: the guessed row's multiplier is negative, so one correction drops it.
  qp.g << 0.0, -2.0;
  ASSERT_EQ(solver.solve(qp, x), QPStatus::Optimal);
  EXPECT_TRUE(solver.warm_started());
  EXPECT_EQ(solver.corrections(), 1);
  EXPECT_EQ(solver.active_set_size(), 0);
  EXPECT_LT((x - Eigen::Vector2d(0.0, 2.0)).norm(), 1e-12);
  // Back past both rows: the empty set's x violates rows 0 and 1, and one correction adds both.
  qp.g << -2.0, -3.0;
  qp.CI.row(1) << 0.0, -1.0;
  ASSERT_EQ(solver.solve(qp, x), QPStatus::Optimal);
  EXPECT_TRUE(solver.warm_started());
  EXPECT_EQ(solver.corrections(), 1);
  EXPECT_EQ(solver.active_set_size(), 2);
  EXPECT_LT((x - Eigen::Vector2d(1.0, 1.0)).norm(), 1e-12);
}

// Two rows that join in one correction but are the same row: the KKT solve refuses the pair, and the step is taken
// again with only the most violated joining.
TEST(WarmStartQP, RowsThatJoinDependentAreNarrowedToTheMostViolated) {
  DenseQP qp;
  qp.resize(2, 0, 3);
  qp.H.setIdentity();
  qp.g.setZero();
  qp.CI << -1.0, 0.0, -2.0, 0.0, 0.0, -1.0;  // x0 <= 1, the same row scaled by 2, x1 <= 1
  qp.ci0 << 1.0, 2.0, 1.0;
  WarmStartQPSolver solver(make_eiquadprog_solver());
  solver.reserve(2, 0, 3);
  VectorX x(2);
  ASSERT_EQ(solver.solve(qp, x), QPStatus::Optimal);  // x = 0, nothing active: the guess is the empty set
  ASSERT_EQ(solver.active_set_size(), 0);
  qp.g << -2.0, 0.0;  // the empty set's x = (2, 0) violates rows 0 and 1
  {
    AllocationGuard guard;
    ASSERT_EQ(solver.solve(qp, x), QPStatus::Optimal);
    EXPECT_EQ(guard.count(), 0u);
  }
  EXPECT_TRUE(solver.warm_started());
  EXPECT_EQ(solver.corrections(), 1);
  ASSERT_EQ(solver.active_set_size(), 1);
  EXPECT_LT((x - Eigen::Vector2d(1.0, 0.0)).norm(), 1e-12);
}

// A row of large coefficients that cancel, met with a small margin: rounding leaves its value below
// -1e-9 (1 + |ci0|), the tolerance without the row's terms, yet within 1e-9 of the terms it sums. The guess is
// judged on those terms and kept. Asserted reached: some answers land past the term-free tolerance.
TEST(WarmStartQP, ARowRoundedPastItsOffsetIsJudgedOnItsTerms) {
  std::mt19937 rng(17);
  std::uniform_real_distribution<double> target(5.0, 50.0);
  DenseQP qp;
  qp.resize(2, 0, 1);
  qp.H.setIdentity();
  WarmStartQPSolver solver(make_eiquadprog_solver());
  solver.reserve(2, 0, 1);
  auto cold = make_eiquadprog_solver();
  cold->reserve(2, 0, 1);
  int past_offset = 0;
  for (int trial = 0; trial < 200; ++trial) {
    // min |x - p|^2 / 2 with 1e9 (x0 - x1) + 0.3 >= 0, and p1 - p0 = 0.5: the row is active.
    const double p0 = target(rng);
    qp.g << -p0, -(p0 + 0.5);
    qp.CI << 1e9, -1e9;
    qp.ci0 << 0.3;
    VectorX x(2), x_cold(2);
    ASSERT_EQ(solver.solve(qp, x), QPStatus::Optimal);  // the guess: the last trial's active set
    ASSERT_EQ(cold->solve(qp, x_cold), QPStatus::Optimal);
    ASSERT_EQ(solver.solve(qp, x), QPStatus::Optimal);  // the same problem: its own set, which must be kept
    EXPECT_TRUE(solver.warm_started()) << trial;
    EXPECT_LT((x - x_cold).lpNorm<Eigen::Infinity>(), 1e-9 * (1.0 + x_cold.lpNorm<Eigen::Infinity>())) << trial;
    past_offset += qp.CI.row(0).dot(x) + qp.ci0[0] < -1e-9 * (1.0 + std::abs(qp.ci0[0]));
  }
  std::printf("%d of 200 answers past the row's term-free tolerance\n", past_offset);
  EXPECT_GT(past_offset, 0);
}

TEST(WarmStartQP, EveryBranchAllocatesNothing) {
  std::mt19937 rng(5);
  for (bool diagonal : {false, true}) {
  MovingQP m(10, 3, 20, rng, diagonal, diagonal);  // the diagonal one with bounds: the path that fixes them
  WarmStartQPSolver solver(make_eiquadprog_solver());
  solver.reserve(10, 3, m.qp.n_in());
  VectorX x(10);
  m.at(0.0);
  ASSERT_EQ(solver.solve(m.qp, x), QPStatus::Optimal);
  // The last set held, a corrected set held, and corrections gave up for the cold solver.
  bool saw_warm = false, saw_corrected = false, saw_cold_after_corrections = false;
  for (int t = 1; t < 200; ++t) {
    m.at(t < 100 ? 10.0 * t : 1000.0 + 40.0 * t);  // large steps, then larger: the guess is refused often
    AllocationGuard guard;
    solver.solve(m.qp, x);
    EXPECT_EQ(guard.count(), 0u) << t;
    if (solver.warm_started())
      (solver.corrections() == 0 ? saw_warm : saw_corrected) = true;
    else if (solver.corrections() > 0)
      saw_cold_after_corrections = true;
  }
  EXPECT_TRUE(saw_warm && saw_corrected && saw_cold_after_corrections) << diagonal;
  // An infeasible solve (a row and its negation, both asking 1), then the last feasible problem again: the guess
  // kept across the failure answers it.
  m.at(1000.0 + 40.0 * 199);
  const DenseQP feasible = m.qp;
  m.qp.CI.row(1) = -m.qp.CI.row(0);
  m.qp.ci0[0] = m.qp.ci0[1] = -1.0;
  {
    AllocationGuard guard;
    EXPECT_NE(solver.solve(m.qp, x), QPStatus::Optimal);
    EXPECT_EQ(solver.solve(feasible, x), QPStatus::Optimal);
    EXPECT_EQ(guard.count(), 0u) << diagonal;
  }
  EXPECT_TRUE(solver.warm_started()) << diagonal;
  }
}
