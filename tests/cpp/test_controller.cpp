#include <gtest/gtest.h>

#include <functional>
#include <map>
#include <optional>
#include "alloc_counter.hpp"
#include "legstiff/controller.hpp"
#include "legstiff/error.hpp"
#include "legstiff/simulator.hpp"
#include "legstiff/task_space_reference.hpp"
#include "legstiff/sample_models.hpp"
#include "legstiff/urdf.hpp"
#include "test_support.hpp"

using namespace legstiff;
using namespace legstiff_test;

namespace {

using Case = ControllerCase;

std::vector<Case> cases() { return controller_cases(); }

}  // namespace

TEST(Controller, UpdateMakesNoHeapAllocationOnEveryPath) {
  for (const Case& c : cases()) {
    ControllerSettings s;
    s.min_normal_force = 10.0;
    s.friction_ratio = 0.3;
    Controller ctrl(c.model, c.stance, c.plane, s);
    ControllerInput in(c.model);
    ControllerOutput out(c.model, c.stance);
    in.q = c.q0;
    in.q_des = c.q0;
    // Optimal, relaxed (a far target) and invalid-input paths, each warmed up once.
    VectorX far = c.q0;
    far.tail(2).array() += 1.0;
    const VectorX nan_q = VectorX::Constant(c.model.nq(), std::nan(""));
    auto run_all = [&](std::vector<Status>& got) {
      got.clear();
      in.q_des = c.q0;
      got.push_back(ctrl.update(in, out));
      in.q_des = far;
      in.a_des.setConstant(1e3);
      got.push_back(ctrl.update(in, out));
      in.a_des.setZero();
      in.q = nan_q;
      got.push_back(ctrl.update(in, out));
      in.q = c.q0;
    };
    std::vector<Status> warm, got;
    warm.reserve(3);
    got.reserve(3);
    run_all(warm);
    AllocationGuard guard;
    run_all(got);
    EXPECT_EQ(guard.count(), 0u) << c.model.name();
    EXPECT_EQ(got[0], Status::Optimal);
    EXPECT_EQ(got[1], Status::Relaxed);
    EXPECT_EQ(got[2], Status::InvalidInput);
    EXPECT_TRUE(out.tau.allFinite());
  }
}

// In and out of the feasible set, as a loop at its edge goes: RELAXED by the solvers, OPTIMAL with the certificate
// refused before (26) is posed, RELAXED certified by the multipliers of two ticks back. Warmed up once, then under
// the malloc guard; the route of the last tick is asserted.
TEST(Controller, NoHeapAllocationAtTheEdgeOfTheFeasibleSet) {
  for (const Case& c : cases()) {
    const double edge = contact_limited_acceleration(c.model, c.q0, c.stance, c.plane);
    ASSERT_GT(edge, 0.0) << c.model.name();
    Controller ctrl(c.model, c.stance, c.plane);
    ControllerInput in(c.model);
    ControllerOutput out(c.model, c.stance);
    in.q = c.q0;
    in.q_des = c.q0;
    std::vector<Status> got;
    got.reserve(8);
    auto run = [&] {
      for (int k = 0; k < 4; ++k) {
        in.a_des.tail(c.model.na()).setConstant(k % 2 ? edge : 0.0);
        got.push_back(ctrl.update(in, out));
      }
    };
    run();
    AllocationGuard guard;
    run();
    EXPECT_EQ(guard.count(), 0u) << c.model.name();
    const std::vector<Status> want{Status::Optimal, Status::Relaxed, Status::Optimal, Status::Relaxed};
    EXPECT_EQ(std::vector<Status>(got.begin() + 4, got.end()), want) << c.model.name();
    EXPECT_TRUE(out.diagnostics.certified_by_last_multipliers) << c.model.name();
  }
}

// Every other status path and mode, each warmed up once, then run under the malloc guard.
TEST(Controller, NoHeapAllocationOnFailedBaselineSingularAndReferencePaths) {
  for (const Case& c : cases()) {
    ControllerInput in(c.model);
    ControllerOutput out(c.model, c.stance);
    in.q = c.q0;
    in.q_des = c.q0;
    auto twice = [&](Controller& ctrl, Status expected, const char* what) {
      const Status warm = ctrl.update(in, out);
      AllocationGuard guard;
      const Status s = ctrl.update(in, out);
      EXPECT_EQ(guard.count(), 0u) << c.model.name() << ": " << what;
      EXPECT_EQ(warm, expected) << c.model.name() << ": " << what;
      EXPECT_EQ(s, expected) << c.model.name() << ": " << what;
      EXPECT_TRUE(out.tau.allFinite());
    };
    ControllerSettings base;
    base.mode = ControllerMode::Baseline;
    Controller baseline(c.model, c.stance, c.plane, base);
    twice(baseline, Status::Unconstrained, "baseline");

    // No torque within +-1e-3 can give every foot 1 kN: even the relaxed QP is infeasible.
    ControllerSettings impossible;
    impossible.min_normal_force = 1000.0;
    impossible.tau_min = VectorX::Constant(c.model.na(), -1e-3);
    impossible.tau_max = VectorX::Constant(c.model.na(), 1e-3);
    Controller failed(c.model, c.stance, c.plane, impossible);
    twice(failed, Status::Failed, "failed");

    // compute() through a reference, as the simulator and a real-time loop call it.
    Controller tracking(c.model, c.stance, c.plane);
    VectorX qf = c.q0;
    qf.tail(2).array() += 0.02;
    tracking.set_reference(std::make_shared<PolynomialTrajectory>(c.model, c.q0, qf, 0.5));
    VectorX tau(c.model.na());
    const VectorX v = VectorX::Zero(c.model.nv());
    tracking.compute(0.0, c.q0, v, tau);
    AllocationGuard guard;
    Status s = Status::Optimal;
    for (int k = 1; k <= 10; ++k) s = std::max(s, tracking.compute(0.05 * k, c.q0, v, tau));
    EXPECT_EQ(guard.count(), 0u) << c.model.name() << ": compute() with a reference";
    EXPECT_EQ(s, Status::Optimal);
  }
}

// The end-effector loops and the online plane estimate (on, with a force measurement, the estimate in use).
TEST(Controller, NoHeapAllocationWithTheEndEffectorLoopsAndTheEstimate) {
  for (const Case& c : cases()) {
    ControllerSettings s;
    s.ee_position_gain = 5.0;
    s.ee_force_gain = 5.0;
    s.control_period = 1e-3;
    s.estimate_environment = true;
    Controller ctrl(c.model, c.stance, c.plane, s);
    ControllerInput in(c.model);
    ControllerOutput out(c.model, c.stance);
    in.q_des = c.q0;
    auto tick = [&](int i) {
      in.q = c.q0;
      in.q.tail(2).array() += 0.05 * std::sin(0.05 * i);
      in.plane_force = c.plane.normal() * (10.0 + 5.0 * std::sin(0.05 * i));
      return ctrl.update(in, out);
    };
    for (int i = 0; i < 250; ++i) tick(i);  // the estimate becomes ready
    ASSERT_NE(out.diagnostics.plane_stiffness, c.plane.stiffness()) << c.model.name();
    AllocationGuard guard;
    int solved = 0, invalid = 0;
    for (int i = 250; i < 300; ++i) {
      const Status st = tick(i);
      solved += st == Status::Optimal || st == Status::Relaxed;
      invalid += st == Status::InvalidInput;
    }
    EXPECT_EQ(guard.count(), 0u) << c.model.name();
    EXPECT_GT(solved, 0) << c.model.name();
    EXPECT_EQ(invalid, 0) << c.model.name();
    EXPECT_NE(out.diagnostics.ee_offset.norm(), 0.0);
  }
}

// Found by fuzzing (tests/fuzz/corpus/controller/relaxed_torque_past_limit*.bin): with a joint 1e9 rad or more
// from its reference the relaxed QP's arithmetic lost the torque rows, and RELAXED came back with torques past
// their limits. The solution is now checked; whatever the status, no torque leaves its limits.
TEST(Controller, AbsurdTrackingErrorNeverGivesTorquesPastTheLimits) {
  const PaperScene s;
  Controller c(s.model, s.stance, paper_plane(s.model, s.q0, 0.01));
  ControllerInput in(s.model);
  ControllerOutput out(s.model, s.stance);
  for (const double far : {3.3e9, 2.3e15, -1e12}) {
    for (int j = 3; j < s.model.nq(); ++j) {
      in.q = s.q0;
      in.q[j] = far;
      in.q_des.setZero();
      const Status st = c.update(in, out);
      ASSERT_TRUE(out.tau.allFinite());
      const double tol = 1e-6 * (1.0 + c.tau_max().cwiseAbs().maxCoeff());
      EXPECT_LE((out.tau - c.tau_max()).maxCoeff(), tol) << to_string(st) << " q[" << j << "] = " << far;
      EXPECT_LE((c.tau_min() - out.tau).maxCoeff(), tol) << to_string(st) << " q[" << j << "] = " << far;
    }
  }
}

// A robot whose QRs exceed 48 reflectors, where Eigen's HouseholderQR would switch to its allocating blocked path.
TEST(Controller, NoHeapAllocationOnALargeRobot) {
  const LargeRobot r = large_legged_manipulator(25);
  Controller ctrl(r.model, r.stance, std::nullopt);
  ControllerSettings heavy_feet;  // N_L past the weight's share: RELAXED through the reduced QP and its QR
  heavy_feet.min_normal_force = 1.2 * r.model.total_mass() * 9.81 / r.stance.size();
  Controller heavy_reused(r.model, r.stance, std::nullopt, heavy_feet);  // its second tick: the last multipliers
  heavy_feet.reuse_certificate = false;  // every tick through the solvers
  Controller heavy(r.model, r.stance, std::nullopt, heavy_feet);
  const int dof = r.model.nv() - r.stance.rows();
  ASSERT_GT(std::min(r.model.na(), dof), 48) << "the case must reach Eigen's blocked Householder path";
  ControllerInput in(r.model);
  ControllerOutput out(r.model, r.stance);
  in.q = r.q0;
  VectorX far = r.q0;
  far.tail(r.model.na() - 12).array() += 1.0;
  bool certified = false, by_solvers = false, by_multipliers = false;
  auto run_all = [&](std::vector<Status>& got) {
    got.clear();
    in.q_des = r.q0;
    in.a_des.setZero();
    got.push_back(ctrl.update(in, out));
    in.q_des = far;
    in.a_des.setConstant(1e4);
    got.push_back(ctrl.update(in, out));
    certified = out.diagnostics.certified_infeasible;
    in.a_des.setZero();
    in.q_des = r.q0;
    got.push_back(heavy.update(in, out));
    by_solvers = !out.diagnostics.certified_infeasible && !out.diagnostics.certified_by_last_multipliers;
    got.push_back(heavy_reused.update(in, out));
    by_multipliers = out.diagnostics.certified_by_last_multipliers;
    in.q[0] = std::nan("");
    got.push_back(ctrl.update(in, out));
    in.q = r.q0;
  };
  std::vector<Status> warm, got;
  warm.reserve(5), got.reserve(5);
  run_all(warm);
  AllocationGuard guard;
  run_all(got);
  EXPECT_EQ(guard.count(), 0u);
  EXPECT_EQ(got[0], Status::Optimal);
  EXPECT_EQ(got[1], Status::Relaxed) << "the tracking rows out of the limits";
  EXPECT_TRUE(certified) << "that RELAXED is certified by the torque box";
  EXPECT_EQ(got[2], Status::Relaxed) << "contact rows that bind";
  EXPECT_TRUE(by_solvers) << "that RELAXED is found by the reduced QP's solve, then the relaxed one";
  EXPECT_EQ(got[3], Status::Relaxed);
  EXPECT_TRUE(by_multipliers) << "on its second tick, certified by the first tick's multipliers";
  EXPECT_EQ(got[4], Status::InvalidInput);

  // Two frames at one point as two feet: A M^-1 A^T is singular, reported as FAILED with zero torques.
  const Stance doubled = Stance::at_configuration(r.model, r.q0, {"fr_foot", "fr_foot_alias", "rr_foot", "rl_foot"});
  Controller singular(r.model, doubled, std::nullopt);
  ControllerOutput out2(r.model, doubled);
  in.q_des = r.q0;
  singular.update(in, out2);
  AllocationGuard guard2;
  const Status s = singular.update(in, out2);
  EXPECT_EQ(guard2.count(), 0u) << "singular contacts";
  EXPECT_EQ(s, Status::Failed);
  EXPECT_TRUE(out2.tau.isZero(0.0));
}

TEST(Controller, RejectsBadConfiguration) {
  const Case c = cases()[0];
  auto make = [&](const ControllerSettings& s) { Controller(c.model, c.stance, c.plane, s); };
  ControllerSettings s;
  s.kp_joint = VectorX::Ones(3);
  EXPECT_THROW(make(s), Error);
  s = ControllerSettings();
  s.min_normal_force = -1.0;
  EXPECT_THROW(make(s), Error);
  s = ControllerSettings();
  s.friction_ratio = 0.0;
  EXPECT_THROW(make(s), Error);
  s = ControllerSettings();
  s.tau_min = VectorX::Constant(6, 1.0);
  s.tau_max = VectorX::Constant(6, -1.0);
  EXPECT_THROW(make(s), Error);
}

// A robot whose arm joints are continuous is the same robot: along random states and targets, the controller gives
// its revolute twin's status and torques (position errors wrapped the shortest way, which the targets stay within).
TEST(Controller, ContinuousArmJointsGiveTheRevoluteTwinsTorques) {
  std::map<Status, int> seen;
  for (const Case& c : cases()) {
    const std::vector<std::string> arm =
        c.model.nq() == 9 ? std::vector<std::string>{"shoulder", "elbow"} : b1_arm_joints();
    const Model rev = rebuilt_with(c.model, arm, JointType::Revolute);
    const Model con = rebuilt_with(c.model, arm, JointType::Continuous);
    ASSERT_EQ(con.nq(), rev.nq() + static_cast<int>(arm.size()));
    const std::string ee = c.model.frames()[c.plane.frame()].name;
    std::vector<std::string> feet;
    for (const auto& f : c.stance.feet()) feet.push_back(c.model.frames()[f.frame].name);
    const VectorX q0c = continuous_q(rev, con, c.q0);
    ControllerSettings s;
    s.min_normal_force = 1.0;
    Controller cr(rev, Stance::at_configuration(rev, c.q0, feet),
                  CompliantPlane(rev, ee, c.plane.point(), c.plane.normal(), c.plane.stiffness()), s);
    Controller cc(con, Stance::at_configuration(con, q0c, feet),
                  CompliantPlane(con, ee, c.plane.point(), c.plane.normal(), c.plane.stiffness()), s);
    ControllerInput ir(rev), ic(con);
    ControllerOutput outr(rev, cr.stance()), outc(con, cc.stance());
    std::mt19937 rng(31);
    for (int trial = 0; trial < 40; ++trial) {
      VectorX q, v, q_des, v_des;
      random_state(rev, rng, c.q0, q, v, 0.05);
      random_state(rev, rng, c.q0, q_des, v_des, trial % 2 ? 0.3 : 0.05);
      ir.q = q, ir.v = v * 0.1, ir.q_des = q_des;
      ic.q = continuous_q(rev, con, q), ic.v = ir.v, ic.q_des = continuous_q(rev, con, q_des);
      const Status sr = cr.update(ir, outr), sc = cc.update(ic, outc);
      ASSERT_EQ(sr, sc) << c.model.name() << " trial " << trial;
      ++seen[sr];
      EXPECT_LT((outr.tau - outc.tau).cwiseAbs().maxCoeff(), 1e-6 * std::max(1.0, outr.tau.cwiseAbs().maxCoeff()))
          << c.model.name() << " trial " << trial << " " << to_string(sr);
    }
  }
  EXPECT_GT(seen[Status::Optimal], 0);  // both paths reached
  EXPECT_GT(seen[Status::Relaxed] + seen[Status::Failed], 0);
}

// A ModelPtr is shared, not copied: the controller, simulator and reference built on it hold that one object, keep
// it alive after the caller lets go, and run exactly as objects built on copies do.
TEST(Controller, SharesOneModelWithTheSimulatorAndTheReferenceAndKeepsItAlive) {
  const PaperScene s;
  const CompliantPlane plane = paper_plane(s.model, s.q0, 0.005);
  VectorX qf = s.q0;
  qf.tail(2).array() += 0.05;
  SimulationSettings ss;
  ss.duration = 0.1;
  const VectorX v0 = VectorX::Zero(s.model.nv());

  Controller copied(s.model, s.stance, plane);
  EXPECT_NE(&copied.model(), &s.model);  // built on a reference: its own copy
  copied.set_reference(std::make_shared<PolynomialTrajectory>(s.model, s.q0, qf, 0.1));
  Simulator copied_sim(s.model, s.stance, plane, ss);
  const MatrixX tau_copied = copied_sim.run(s.q0, v0, copied).tau;

  ModelPtr model = std::make_shared<const Model>(s.model);
  const std::weak_ptr<const Model> watch = model;
  std::optional<Controller> c(std::in_place, model, s.stance, plane);
  std::optional<Simulator> sim(std::in_place, model, s.stance, plane, ss);
  auto ref = std::make_shared<PolynomialTrajectory>(model, s.q0, qf, 0.1);
  EXPECT_EQ(&c->model(), model.get());
  EXPECT_EQ(c->shared_model(), model);
  EXPECT_EQ(model.use_count(), 4);  // the caller, the controller, the simulator, the trajectory
  c->set_reference(ref);
  model.reset();
  ASSERT_FALSE(watch.expired());
  const SimulationLog& log = sim->run(s.q0, v0, *c);
  ASSERT_EQ(log.status, SimulationStatus::Completed);
  EXPECT_EQ(log.tau, tau_copied);  // bit for bit
  c.reset();
  sim.reset();
  EXPECT_FALSE(watch.expired());  // the trajectory still holds it
  ref.reset();
  EXPECT_TRUE(watch.expired());
}

TEST(Controller, ANullModelIsRejectedByName) {
  const PaperScene s;
  const ModelPtr none;
  const auto message = [](const std::function<void()>& f) {
    try {
      f();
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_EQ(message([&] { Controller(none, s.stance, s.plane); }), "Controller: the model is null");
  EXPECT_EQ(message([&] { Simulator(none, s.stance, s.plane); }), "Simulator: the model is null");
  EXPECT_EQ(message([&] { PolynomialTrajectory(none, s.q0, s.q0, 1.0); }), "PolynomialTrajectory: the model is null");
  EXPECT_EQ(message([&] {
              TaskSpaceReference(none, s.stance, "D", s.q0, s.q0, Vector3::Zero(), Vector3::UnitX());
            }),
            "TaskSpaceReference: the model is null");
}
