// The nlopt backend on its own (planner_nlopt.cpp), handed the problem (27) directly.
#include "planner_backend_case.hpp"

using namespace legstiff;

TEST(PlannerNlopt, ConvergesToAPointTheProblemFindsFeasible) {
  legstiff_test::expect_converges_to_a_feasible_point(PlannerBackend::NloptSlsqp, planning_detail::solve_with_nlopt);
}

TEST(PlannerNlopt, StopsOnItsIterationLimitAndSaysSo) {
  legstiff_test::expect_stops_on_its_iteration_limit(PlannerBackend::NloptSlsqp, planning_detail::solve_with_nlopt);
}
