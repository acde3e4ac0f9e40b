// The nlopt backend on its own: handed the problem (27), it converges to a point the problem itself finds feasible,
// and it stops on its iteration limit saying so.
#include <gtest/gtest.h>

#include "planner_backend_case.hpp"

using namespace legstiff;
using legstiff_test::BackendCase;

TEST(PlannerNlopt, ConvergesToAPointTheProblemFindsFeasible) {
  BackendCase c(PlannerBackend::NloptSlsqp);
  VectorX x = c.start();
  ASSERT_GT(c.violation(x), 1.0);  // the start is far from feasible: zero forces cannot hold the robot
  std::vector<double> history;
  const planning_detail::BackendOutcome out = planning_detail::solve_with_nlopt(c.problem, x, c.settings, history);
  EXPECT_TRUE(out.converged) << out.message;
  EXPECT_FALSE(out.hit_limit);
  EXPECT_GT(out.iterations, 0);
  EXPECT_LE(c.violation(x), 1e-8);
  ASSERT_GE(history.size(), 2u);
  EXPECT_NEAR(history.back(), c.problem.objective(x.data()), 1e-6 * (1.0 + history.back()));
}

TEST(PlannerNlopt, StopsOnItsIterationLimitAndSaysSo) {
  BackendCase c(PlannerBackend::NloptSlsqp);
  c.settings.max_iterations = 2;
  VectorX x = c.start();
  std::vector<double> history;
  const planning_detail::BackendOutcome out = planning_detail::solve_with_nlopt(c.problem, x, c.settings, history);
  EXPECT_FALSE(out.converged);
  EXPECT_TRUE(out.hit_limit) << out.message;
  EXPECT_FALSE(out.message.empty());
  EXPECT_TRUE(x.allFinite());
}
