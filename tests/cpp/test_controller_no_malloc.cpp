// Built into its own executable with EIGEN_RUNTIME_NO_MALLOC and assertions on, over its own build of the control
// sources: with Eigen's allocations forbidden around each update(), any allocation inside Eigen aborts the test.
// A second witness beside the malloc-counting guard of test_controller.cpp.
#include <gtest/gtest.h>

#include <cmath>

#include "legstiff/controller.hpp"
#include "legstiff/urdf.hpp"
#include "legstiff/warm_start_qp.hpp"
#include "test_support.hpp"

using namespace legstiff;
using namespace legstiff_test;

namespace {

struct Forbid {
  Forbid() { Eigen::internal::set_is_malloc_allowed(false); }
  ~Forbid() { Eigen::internal::set_is_malloc_allowed(true); }
};

// The end-effector loops and the online plane estimate, once the estimate is ready and moves the plane.
void corrections_and_estimate(const Model& model, const VectorX& q0, const Stance& stance, const CompliantPlane& plane) {
  ControllerSettings s;
  s.ee_position_gain = 5.0;
  s.ee_force_gain = 5.0;
  s.control_period = 1e-3;
  s.estimate_environment = true;
  Controller c(model, stance, plane, s);
  ControllerInput in(model);
  ControllerOutput out(model, stance);
  in.q_des = q0;
  int solved = 0;
  {
    Forbid forbid;
    for (int i = 0; i < 300; ++i) {
      in.q = q0;
      in.q.tail(2).array() += 0.05 * std::sin(0.05 * i);  // moves the end-effector across the plane's normal
      in.plane_force = plane.normal() * (10.0 + 5.0 * std::sin(0.05 * i));
      const Status st = c.update(in, out);
      solved += st == Status::Optimal || st == Status::Relaxed;
    }
  }
  EXPECT_EQ(solved, 300) << model.name();
  EXPECT_NE(out.diagnostics.ee_offset.norm(), 0.0) << "the loops integrated";
  EXPECT_NE(out.diagnostics.plane_stiffness, plane.stiffness()) << "the estimate replaced the plane";
}

void every_path(const Model& model, const VectorX& q0, const Stance& stance, const std::optional<CompliantPlane>& plane) {
  ControllerSettings impossible;
  impossible.min_normal_force = 1000.0;
  impossible.tau_min = VectorX::Constant(model.na(), -1e-3);
  impossible.tau_max = VectorX::Constant(model.na(), 1e-3);
  ControllerSettings baseline;
  baseline.mode = ControllerMode::Baseline;
  ControllerSettings heavy_feet;  // N_L beyond the weight's share: contact rows that only the solvers find infeasible
  heavy_feet.min_normal_force = 1.2 * model.total_mass() * 9.81 / stance.size();
  Controller qp(model, stance, plane), failed(model, stance, plane, impossible), base(model, stance, plane, baseline);
  Controller heavy(model, stance, plane, heavy_feet);
  VectorX qf = q0;
  qf.tail(2).array() += 0.02;
  qp.set_reference(std::make_shared<PolynomialTrajectory>(model, q0, qf, 0.5));
  ControllerInput in(model);
  ControllerOutput out(model, stance);
  in.q = q0;
  in.q_des = q0;
  VectorX tau(model.na());
  const VectorX v = VectorX::Zero(model.nv());
  // A loop at the edge of the feasible set: an acceleration that only the contact rows refuse, and none.
  const double edge = contact_limited_acceleration(model, q0, stance, plane);
  ASSERT_GT(edge, 0.0) << model.name() << ": no acceleration that only the contact rows refuse";
  Controller at_edge(model, stance, plane);
  std::vector<Status> seen, seen_edge;
  seen.reserve(10);
  seen_edge.reserve(4);
  bool back_certified = false;
  bool warm_relaxed = false, certified_relaxed = false, solver_relaxed = false, multiplier_relaxed = false;
  {
    Forbid forbid;
    seen.push_back(qp.update(in, out));
    in.a_des.setConstant(1e4);
    seen.push_back(qp.update(in, out));
    seen.push_back(qp.update(in, out));  // again: the warm start's guess is tried, and kept
    warm_relaxed = out.diagnostics.warm_started;
    certified_relaxed = out.diagnostics.certified_infeasible;
    in.a_des.setZero();
    seen.push_back(heavy.update(in, out));  // the least-effort candidate, the reduced QP, then the relaxed one
    solver_relaxed = !out.diagnostics.certified_infeasible && !out.diagnostics.certified_by_last_multipliers;
    seen.push_back(heavy.update(in, out));  // again: the last tick's multipliers certify, then the relaxed QP
    multiplier_relaxed = out.diagnostics.certified_by_last_multipliers;
    // In and out of the feasible set: RELAXED by the solvers, OPTIMAL with the certificate refused unposed, then
    // RELAXED certified by the multipliers of two ticks back.
    for (int k = 0; k < 4; ++k) {
      in.a_des.tail(model.na()).setConstant(k % 2 ? edge : 0.0);
      seen_edge.push_back(at_edge.update(in, out));
    }
    back_certified = out.diagnostics.certified_by_last_multipliers;
    in.a_des.setZero();
    seen.push_back(failed.update(in, out));
    seen.push_back(failed.update(in, out));  // again: the exact rows first, and FAILED after one solve
    seen.push_back(base.update(in, out));
    in.q[0] = std::nan("");
    seen.push_back(qp.update(in, out));
    in.q = q0;
    seen.push_back(qp.compute(0.1, q0, v, tau));
  }
  const std::vector<Status> expected{Status::Optimal,       Status::Relaxed,      Status::Relaxed, Status::Relaxed,
                                     Status::Relaxed,       Status::Failed,       Status::Failed,
                                     Status::Unconstrained, Status::InvalidInput, Status::Optimal};
  EXPECT_EQ(seen, expected) << model.name();
  EXPECT_TRUE(warm_relaxed) << model.name();
  EXPECT_TRUE(certified_relaxed) << model.name() << ": the tracking rows out of the limits, certified";
  EXPECT_TRUE(solver_relaxed) << model.name() << ": RELAXED found by the solvers";
  EXPECT_TRUE(multiplier_relaxed) << model.name() << ": RELAXED certified by the last tick's multipliers";
  const std::vector<Status> edge_expected{Status::Optimal, Status::Relaxed, Status::Optimal, Status::Relaxed};
  EXPECT_EQ(seen_edge, edge_expected) << model.name();
  EXPECT_TRUE(back_certified) << model.name() << ": RELAXED after OPTIMAL, certified by a recent RELAXED tick";
  if (plane) corrections_and_estimate(model, q0, stance, *plane);
}

}  // namespace

TEST(ControllerNoMalloc, EveryPathUnderEigenRuntimeNoMalloc) {
  ASSERT_FALSE([] {
    Forbid forbid;
    return Eigen::internal::is_malloc_allowed();
  }()) << "EIGEN_RUNTIME_NO_MALLOC must be on in this build";
  // ... and an Eigen allocation while forbidden must abort, or this test could not fail.
  EXPECT_DEATH(
      {
        Forbid forbid;
        MatrixX m(40, 40);
        m.setZero();
      },
      "");
  const PaperScene paper;
  every_path(paper.model, paper.q0, paper.stance, paper_plane(paper.model, paper.q0, 0.01));
  const Model b1 = model_from_urdf(b1_z1_urdf(), FloatingBase::Spatial);
  const VectorX q = b1_stand_q(b1);
  every_path(b1, q, Stance::at_configuration(b1, q, {"FR_foot", "FL_foot", "RR_foot", "RL_foot"}), std::nullopt);
  const LargeRobot big = large_legged_manipulator(25);
  every_path(big.model, big.q0, big.stance, std::nullopt);
}

// The warm start's corrected sets (warm_start_qp.hpp) along a moving box-bounded QP: the last set, corrected sets
// and the cold solver all run with Eigen's allocations forbidden. Asserted reached: some answers took corrections.
TEST(ControllerNoMalloc, WarmStartCorrectionsUnderEigenRuntimeNoMalloc) {
  const int n = 6;
  DenseQP qp;
  qp.resize(n, 1, 2 * n + 1);
  qp.H = VectorX::LinSpaced(n, 1.0, 6.0).asDiagonal();
  qp.CE.setOnes();  // sum x = 0.5
  qp.ce0[0] = -0.5;
  for (int j = 0; j < n; ++j) {
    qp.CI(2 * j, j) = -1.0, qp.ci0[2 * j] = 1.0;     // x_j <= 1
    qp.CI(2 * j + 1, j) = 1.0, qp.ci0[2 * j + 1] = 1.0;  // x_j >= -1
  }
  qp.CI.row(2 * n).head(2) << -1.0, 1.0;  // x_0 - x_1 <= 1.5: a general row
  qp.ci0[2 * n] = 1.5;
  WarmStartQPSolver solver(make_eiquadprog_solver());
  solver.reserve(n, 1, 2 * n + 1);
  auto cold = make_eiquadprog_solver();
  cold->reserve(n, 1, 2 * n + 1);
  VectorX x(n), x_cold(n);
  int corrected = 0, held = 0;
  for (int t = 0; t < 300; ++t) {
    for (int j = 0; j < n; ++j) qp.g[j] = -8.0 * std::sin(0.05 * t + j);
    {
      Forbid forbid;
      ASSERT_EQ(solver.solve(qp, x), QPStatus::Optimal) << t;
    }
    corrected += solver.warm_started() && solver.corrections() > 0;
    held += solver.warm_started() && solver.corrections() == 0;
    ASSERT_EQ(cold->solve(qp, x_cold), QPStatus::Optimal);
    EXPECT_LT((x - x_cold).lpNorm<Eigen::Infinity>(), 1e-9) << t;
  }
  std::printf("%d answers held the last set, %d a corrected one (the first went cold)\n", held, corrected);
  EXPECT_GT(corrected, 10);
  EXPECT_GT(held, 10);
}
