// The paper's planning problem (27) handed to one backend directly, and how far a point is from feasible: shared by
// test_planner_ipopt.cpp and test_planner_nlopt.cpp.
#pragma once

#include <gtest/gtest.h>

#include <algorithm>
#include <vector>

#include "../../cpp/src/planner_problem.hpp"
#include "test_support.hpp"

namespace legstiff_test {

struct BackendCase : PaperScene {
  legstiff::PlannerTarget target;
  legstiff::PlannerSettings settings;
  legstiff::planning_detail::Problem problem;

  explicit BackendCase(legstiff::PlannerBackend backend)
      : problem(model, stance, &plane, model.frame_id("D"), -1, make_target(plane), q0, make_settings(backend)) {
    target = make_target(plane);
    settings = make_settings(backend);
  }

  // q0 with zero torques and forces: the backend has to find the balance itself.
  legstiff::VectorX start() const {
    legstiff::VectorX x = legstiff::VectorX::Zero(problem.nx());
    x.head(model.nq()) = q0;
    return x;
  }

  // The largest violation of the variable bounds and the constraint rows at x, by the problem's own evaluation.
  double violation(const legstiff::VectorX& x) {
    legstiff::VectorX c(problem.nc());
    problem.constraints(x.data(), c.data());
    double v = 0.0;
    for (int i = 0; i < problem.nc(); ++i) v = std::max({v, problem.lo()[i] - c[i], c[i] - problem.hi()[i]});
    for (int i = 0; i < problem.nx(); ++i) v = std::max({v, problem.xlo()[i] - x[i], x[i] - problem.xhi()[i]});
    return v;
  }

 private:
  static legstiff::PlannerTarget make_target(const legstiff::CompliantPlane& plane) {
    // docs/paper_example.md: 5 cm up the plane along t = (-0.5, 0.866), 0.01 m into it.
    legstiff::PlannerTarget t;
    t.position = plane.point() + 0.05 * legstiff::Vector3(-0.5, std::sqrt(3.0) / 2, 0.0) - 0.01 * plane.normal();
    return t;
  }
  static legstiff::PlannerSettings make_settings(legstiff::PlannerBackend backend) {
    legstiff::PlannerSettings s;
    s.stability_margin = 2 * 0.2 / 3;
    s.backend = backend;
    return s;
  }
};

using BackendSolve = legstiff::planning_detail::BackendOutcome (*)(legstiff::planning_detail::Problem&,
                                                                    legstiff::VectorX&, const legstiff::PlannerSettings&,
                                                                    std::vector<double>&);

// Handed (27) from a start far from feasible, the backend converges to a point the problem itself finds feasible,
// and its cost history ends at that point's objective.
inline void expect_converges_to_a_feasible_point(legstiff::PlannerBackend backend, BackendSolve solve) {
  BackendCase c(backend);
  legstiff::VectorX x = c.start();
  ASSERT_GT(c.violation(x), 1.0);  // zero forces cannot hold the robot
  std::vector<double> history;
  const auto out = solve(c.problem, x, c.settings, history);
  EXPECT_TRUE(out.converged) << out.message;
  EXPECT_FALSE(out.hit_limit);
  EXPECT_GT(out.iterations, 0);
  EXPECT_LE(c.violation(x), 1e-8);
  ASSERT_GE(history.size(), 2u);
  EXPECT_NEAR(history.back(), c.problem.objective(x.data()), 1e-6 * (1.0 + history.back()));
}

// With two iterations allowed, it stops there, says so, and leaves a finite point.
inline void expect_stops_on_its_iteration_limit(legstiff::PlannerBackend backend, BackendSolve solve) {
  BackendCase c(backend);
  c.settings.max_iterations = 2;
  legstiff::VectorX x = c.start();
  std::vector<double> history;
  const auto out = solve(c.problem, x, c.settings, history);
  EXPECT_FALSE(out.converged);
  EXPECT_TRUE(out.hit_limit) << out.message;
  EXPECT_FALSE(out.message.empty());
  EXPECT_TRUE(x.allFinite());
}

}  // namespace legstiff_test
