#include <gtest/gtest.h>

#include "alloc_counter.hpp"
#include "legstiff/constrained_dynamics.hpp"
#include "legstiff/controller.hpp"
#include "legstiff/dynamics.hpp"
#include "legstiff/error.hpp"
#include "legstiff/planner.hpp"
#include "legstiff/simulator.hpp"
#include "legstiff/task_space_reference.hpp"
#include "legstiff/urdf.hpp"
#include "test_support.hpp"

using namespace legstiff;
using namespace legstiff_test;

namespace {

struct ReferenceProblem {
  Model model;
  VectorX q0;
  Stance stance;
  CompliantPlane plane;
  std::string ee;
  Vector3 target;
  VectorX q_f;
};

ReferenceProblem paper_problem() {
  const PaperScene sc;
  const Vector3 target =
      sc.plane.point() + 0.05 * Vector3(-0.5, std::sqrt(3.0) / 2, 0.0) - 0.01 * sc.plane.normal();
  PlannerSettings s;
  s.stability_margin = 2 * 0.2 / 3;
  PlannerTarget t;
  t.position = target;
  const PlannerResult r = plan_final_configuration(sc.model, sc.stance, sc.plane, "D", t, sc.q0, s);
  EXPECT_EQ(r.status, PlannerStatus::Solved);
  return {sc.model, sc.q0, sc.stance, sc.plane, "D", target, r.q};
}

ReferenceProblem b1_problem() {
  const Model m = model_from_urdf(b1_z1_urdf(), FloatingBase::Spatial);
  const VectorX q0 = b1_stand_q(m);
  const Stance st = Stance::at_configuration(m, q0, {"FR_foot", "FL_foot", "RR_foot", "RL_foot"});
  Data d(m);
  forward_kinematics(m, d, q0);
  const Vector3 n = Vector3(-1.0, 0.2, 0.1).normalized();
  const Vector3 r0 = get_frame_placement(m, d, m.frame_id("gripperMover")).p;
  const CompliantPlane plane(m, "gripperMover", r0, n, 1000.0);
  const Vector3 slide = Vector3::UnitZ().cross(n).normalized() * 0.05;
  const Vector3 target = r0 + slide - 0.02 * n;  // 20 N
  PlannerSettings s;
  s.friction_ratio = 0.5;
  s.posture_weight = 1.0;
  PlannerTarget t;
  t.position = target;
  const PlannerResult r = plan_final_configuration(m, st, plane, "gripperMover", t, q0, s);
  EXPECT_EQ(r.status, PlannerStatus::Solved);
  return {m, q0, st, plane, "gripperMover", target, r.q};
}

// The stance terms at (q, v, a), computed independently of the reference by the constrained-dynamics code.
void expect_on_stance(const ReferenceProblem& p, const VectorX& q, const VectorX& v, const VectorX& a, double t) {
  Data d(p.model);
  ContactData cd(p.model, p.stance);
  compute_all_terms(p.model, d, q, v);
  compute_constraint_terms(p.model, d, p.stance, nullptr, cd);
  EXPECT_LE(cd.closure_residual.cwiseAbs().maxCoeff(), 1e-9) << p.model.name() << " foot drift at t = " << t;
  EXPECT_LE((cd.A * v).cwiseAbs().maxCoeff(), 1e-9) << p.model.name() << " A v at t = " << t;
  EXPECT_LE((cd.A * a + cd.contact_bias_acceleration).cwiseAbs().maxCoeff(), 1e-9) << p.model.name() << " A a + dA v at t = " << t;
}

}  // namespace

TEST(TaskSpaceReference, StaysOnTheStanceAndNeverPressesPastTheTarget) {
  for (const ReferenceProblem& p : {paper_problem(), b1_problem()}) {
    TaskSpaceReferenceSettings s;
    const TaskSpaceReference ref(p.model, p.stance, p.ee, p.q0, p.q_f, p.target, p.plane.normal(), s);
    EXPECT_LE(ref.max_foot_drift(), 1e-9);
    EXPECT_LE(ref.max_path_error(), 1e-4) << p.model.name();
    VectorX q(p.model.nq()), v(p.model.nv()), a(p.model.nv());
    Data d(p.model);
    const double depth = -p.plane.penetration(p.target);
    double max_depth = 0.0, last_depth = 0.0;
    int between = 0;
    for (double t = 0.0; t <= s.duration + 0.1; t += 0.00137) {  // mostly between grid times
      ref.sample(t, q, v, a);
      between += std::abs(t / ref.time_step() - std::round(t / ref.time_step())) > 1e-3;
      expect_on_stance(p, q, v, a, t);
      forward_kinematics(p.model, d, q);
      const double depth_t = -p.plane.penetration(get_frame_placement(p.model, d, p.model.frame_id(p.ee)).p);
      EXPECT_GE(depth_t, last_depth - 1e-6) << "the press recedes at t = " << t;
      last_depth = depth_t;
      max_depth = std::max(max_depth, depth_t);
    }
    ASSERT_GT(between, 100) << "samples between grid times must be reached";
    EXPECT_LE(max_depth, depth * 1.001 + 1e-6) << p.model.name();
    EXPECT_NEAR(max_depth, depth, 1e-4) << p.model.name();
    // Ends at the target, in the planned posture.
    ref.sample(s.duration, q, v, a);
    forward_kinematics(p.model, d, q);
    EXPECT_LT((get_frame_placement(p.model, d, p.model.frame_id(p.ee)).p - p.target).norm(), 1e-4);
    EXPECT_TRUE(v.isZero(0.0));
  }
}

TEST(TaskSpaceReference, SamplingMakesNoHeapAllocation) {
  const ReferenceProblem p = paper_problem();
  const TaskSpaceReference ref(p.model, p.stance, p.ee, p.q0, p.q_f, p.target, p.plane.normal());
  VectorX q(p.model.nq()), v(p.model.nv()), a(p.model.nv());
  ref.sample(0.1234, q, v, a);
  AllocationGuard guard;
  for (double t = 0.0; t < 0.7; t += 0.0111) ref.sample(t, q, v, a);
  EXPECT_EQ(guard.count(), 0u);
}

TEST(TaskSpaceReference, RejectsBadInput) {
  const ReferenceProblem p = paper_problem();
  TaskSpaceReferenceSettings s;
  s.press_end = 0.0;
  EXPECT_THROW(TaskSpaceReference(p.model, p.stance, p.ee, p.q0, p.q_f, p.target, p.plane.normal(), s), Error);
  EXPECT_THROW(TaskSpaceReference(p.model, p.stance, "nope", p.q0, p.q_f, p.target, p.plane.normal()), Error);
  EXPECT_THROW(TaskSpaceReference(p.model, p.stance, p.ee, p.q0, p.q_f, p.target, Vector3::Zero()), Error);
}

// Closed loop on the paper's example: the plane force follows the reference's monotone press, never above 5% over
// the target, and every sample is OPTIMAL.
TEST(TaskSpaceReference, ClosedLoopForceNeverOvershoots) {
  const ReferenceProblem p = paper_problem();
  auto ref = std::make_shared<TaskSpaceReference>(p.model, p.stance, p.ee, p.q0, p.q_f, p.target, p.plane.normal());
  Controller ctrl(p.model, p.stance, p.plane);
  ctrl.set_reference(ref);
  Simulator sim(p.model, p.stance, p.plane);
  const SimulationLog& log = sim.run(p.q0, VectorX::Zero(p.model.nv()), ctrl);
  ASSERT_EQ(log.status, SimulationStatus::Completed);
  const double target_force = 1000.0 * 0.01;
  EXPECT_LE(log.plane_force.head(log.samples).maxCoeff(), 1.05 * target_force);
  EXPECT_NEAR(log.plane_force[log.samples - 1], target_force, 0.02 * target_force);
  EXPECT_EQ((log.controller_status.head(log.samples).array() == 0).count(), log.samples);
}
