// The end-effector loops: their integration laws in closed form, and the joint offset they write moving the
// end-effector by the offset, checked against forward kinematics with the base following the stance.
#include <gtest/gtest.h>

#include "legstiff/configuration.hpp"
#include "legstiff/constrained_dynamics.hpp"
#include "legstiff/dynamics.hpp"
#include "legstiff/end_effector_correction.hpp"
#include "legstiff/error.hpp"
#include "legstiff/kinematics.hpp"
#include "test_support.hpp"

using namespace legstiff;
using namespace legstiff_test;

namespace {

struct Fixture {
  PaperScene scene;
  CompliantPlane plane = paper_plane(scene.model, scene.q0, 0.01);
  Data data{scene.model};
  ContactData cd{scene.model, scene.stance};
  SmallCholesky AoTAo{3};
  VectorX q_des, v_des, a_des, q_out, v_out;

  explicit Fixture(const VectorX& q) {
    const Model& m = scene.model;
    compute_all_terms(m, data, q, VectorX::Zero(m.nv()));
    compute_constraint_terms(m, data, scene.stance, &plane, cd);
    const MatrixX Ao = cd.A.leftCols(m.root_nv());
    AoTAo.compute(Ao.transpose() * Ao);
    q_des = q;
    v_des = VectorX::Zero(m.nv());
    a_des = VectorX::Zero(m.nv());
  }
  void apply(EndEffectorCorrection& c, double force) {
    c.apply(scene.model, cd, AoTAo, plane, plane.normal(), q_des, v_des, a_des, force, q_out, v_out);
  }
};

EndEffectorCorrectionSettings gains(double position, double force) {
  EndEffectorCorrectionSettings s;
  s.position_gain = position;
  s.force_gain = force;
  s.control_period = 1e-3;
  return s;
}

}  // namespace

TEST(EndEffectorCorrection, PositionLoopIntegratesTheErrorAtRestOnly) {
  Fixture f(PaperScene().q0);
  const Model& m = f.scene.model;
  f.q_des.tail(2).array() += 0.01;  // the reference asks for the end-effector elsewhere
  const Vector3 r_des = frame_placement(m, f.data, f.q_des, f.plane.frame()).p;
  EndEffectorCorrection c(m, f.plane.frame(), gains(5.0, 0.0));
  f.v_des[m.nv() - 1] = 0.1;  // moving: nothing integrates
  f.apply(c, std::nan(""));
  EXPECT_EQ(c.offset(), Vector3::Zero());
  EXPECT_EQ(f.q_out, f.q_des);
  f.v_des.setZero();
  for (int i = 0; i < 10; ++i) f.apply(c, std::nan(""));
  ASSERT_GT((r_des - f.cd.r_D).norm(), 1e-4);
  EXPECT_LT((c.offset() - 10 * 1e-3 * 5.0 * (r_des - f.cd.r_D)).norm(), 1e-15);
}

TEST(EndEffectorCorrection, ForceLoopBacksOffFastAndPressesInAtRestOnly) {
  Fixture f(PaperScene().q0);
  const Model& m = f.scene.model;
  EndEffectorCorrection c(m, f.plane.frame(), gains(0.0, 4.0));
  f.v_des[m.nv() - 1] = 0.1;
  f.apply(c, 1.0);  // pressing less than asked, while moving: no change
  EXPECT_EQ(c.offset(), Vector3::Zero());
  const double F_des = c.desired_force();
  ASSERT_GT(F_des, 0.0);
  f.apply(c, F_des + 3.0);  // too hard while moving: out of the plane, at backoff_gain (3 / k) per second
  const Vector3 expect = f.plane.normal() * (1e-3 * 50.0 * 3.0 / f.plane.stiffness());
  EXPECT_LT((c.offset() - expect).norm(), 1e-15);
  f.v_des.setZero();
  for (int i = 0; i < 50 / 4; ++i) f.apply(c, F_des - 3.0);  // at rest, too soft: back in at force_gain
  const Vector3 at_rest = f.plane.normal() * (1e-3 * (50.0 - 12 * 4.0) * 3.0 / f.plane.stiffness());
  EXPECT_LT((c.offset() - at_rest).norm(), 1e-15);
  // At rest, too hard: out again at backoff_gain, not force_gain (the arm settling into the wall is undone fast).
  f.apply(c, F_des + 3.0);
  EXPECT_LT((c.offset() - at_rest - f.plane.normal() * (1e-3 * 50.0 * 3.0 / f.plane.stiffness())).norm(), 1e-15);
}

TEST(EndEffectorCorrection, JointOffsetMovesTheEndEffectorByTheOffsetWithTheBaseOnTheStance) {
  Fixture f(PaperScene().q0);
  const Model& m = f.scene.model;
  EndEffectorCorrection c(m, f.plane.frame(), gains(50.0, 0.0));
  const VectorX q = f.q_des;  // the measured state the Jacobians are taken at
  f.q_des.tail(2).array() += 2e-3;
  for (int i = 0; i < 3; ++i) f.apply(c, std::nan(""));
  const Vector3 delta = c.offset();
  ASSERT_GT(delta.norm(), 1e-6);
  // Forward kinematics at q (+) [dq_o; dq_a], dq_o the base motion that keeps the feet (least squares).
  const int np = m.root_nv(), na = m.na();
  const VectorX dq_a = f.q_out.tail(na) - f.q_des.tail(na);
  const MatrixX Ao = f.cd.A.leftCols(np);
  VectorX dq(m.nv());
  dq.tail(na) = dq_a;
  dq.head(np) = -(Ao.transpose() * Ao).ldlt().solve(Ao.transpose() * (f.cd.A.rightCols(na) * dq_a));
  VectorX q_moved(m.nq());
  integrate(m, q, dq, q_moved);
  Data d2(m);
  const Vector3 moved = frame_placement(m, d2, q_moved, f.plane.frame()).p - f.cd.r_D;
  // First order in |delta|, and the pseudo-inverse's damping (1e-4 m) against the Jacobian's scale.
  EXPECT_LT((moved - delta).norm(), 2e-2 * delta.norm());
}

TEST(EndEffectorCorrection, RejectsGainsWithoutAPeriod) {
  const PaperScene s;
  EndEffectorCorrectionSettings bad;
  bad.position_gain = 1.0;
  EXPECT_THROW(EndEffectorCorrection(s.model, s.model.frame_id("D"), bad), Error);
  bad.control_period = 1e-3;
  bad.force_gain = -1.0;
  EXPECT_THROW(EndEffectorCorrection(s.model, s.model.frame_id("D"), bad), Error);
}
