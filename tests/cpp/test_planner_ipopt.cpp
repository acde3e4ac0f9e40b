// The ipopt backend on its own (planner_ipopt.cpp), handed the problem (27) directly.
#include "planner_backend_case.hpp"

using namespace legstiff;

TEST(PlannerIpopt, ConvergesToAPointTheProblemFindsFeasible) {
  legstiff_test::expect_converges_to_a_feasible_point(PlannerBackend::Ipopt, planning_detail::solve_with_ipopt);
}

TEST(PlannerIpopt, StopsOnItsIterationLimitAndSaysSo) {
  legstiff_test::expect_stops_on_its_iteration_limit(PlannerBackend::Ipopt, planning_detail::solve_with_ipopt);
}
