#include "test_support.hpp"
#include <algorithm>

#include "legstiff/kinematics.hpp"
#include "legstiff/urdf.hpp"

namespace legstiff_test {

void random_state(const Model& model, std::mt19937& rng, const VectorX& q_ref, VectorX& q, VectorX& v,
                  double spread) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::normal_distribution<double> n(0.0, 1.0);
  q = q_ref;
  const int nq0 = model.root_nq();
  if (model.floating_base() == legstiff::FloatingBase::Spatial) {
    for (int k = 0; k < 3; ++k) q[k] = u(rng);
    Eigen::Vector4d quat(n(rng), n(rng), n(rng), n(rng));
    q.segment<4>(3) = quat.normalized();
  } else {
    for (int k = 0; k < nq0; ++k) q[k] += 0.5 * spread * u(rng);
  }
  // The joints moved on their manifold, so that a continuous joint's (cos, sin) stays unit.
  VectorX step(model.na());
  for (int k = 0; k < model.na(); ++k) step[k] = spread * u(rng);
  legstiff::detail::integrate_joints(model, q.data(), step.data(), q.data());
  v.resize(model.nv());
  for (int k = 0; k < model.nv(); ++k) v[k] = 2.0 * u(rng);
}

MatrixX finite_difference(const Model& model, const std::function<VectorX(const VectorX&)>& f, const VectorX& q,
                          double eps) {
  const VectorX f0 = f(q);
  MatrixX out(f0.size(), model.nv());
  VectorX dq = VectorX::Zero(model.nv()), qp(model.nq()), qm(model.nq());
  for (int k = 0; k < model.nv(); ++k) {
    dq.setZero();
    dq[k] = eps;
    legstiff::integrate(model, q, dq, qp);
    legstiff::integrate(model, q, -dq, qm);
    out.col(k) = (f(qp) - f(qm)) / (2.0 * eps);
  }
  return out;
}

legstiff::CompliantPlane paper_plane(const Model& model, const VectorX& q0, double depth) {
  legstiff::Data d(model);
  legstiff::forward_kinematics(model, d, q0);
  const legstiff::Vector3 n(-std::cos(M_PI / 6), -std::sin(M_PI / 6), 0.0);
  const legstiff::Vector3 D0 = legstiff::get_frame_placement(model, d, model.frame_id("D")).p;
  return legstiff::CompliantPlane(model, "D", D0 + depth * n, n, 1000.0);
}

std::string b1_z1_urdf() { return LEGSTIFF_B1_Z1_URDF; }

}  // namespace legstiff_test

namespace legstiff_test {

LargeRobot large_legged_manipulator(int arm_joints) {
  using namespace legstiff;
  auto box = [](double m, double a) { return Inertia(m, Vector3::Zero(), Vector3::Constant(m * a * a / 6.0).asDiagonal()); };
  auto at = [](double x, double y, double z) { return SE3(Matrix3::Identity(), Vector3(x, y, z)); };
  ModelBuilder b("large_legged_manipulator", FloatingBase::Spatial, "trunk", box(30.0, 0.5));
  JointLimits lim;
  lim.effort = 200.0;
  const char* legs[] = {"fr", "fl", "rr", "rl"};
  const double sx[] = {0.3, 0.3, -0.3, -0.3}, sy[] = {-0.15, 0.15, -0.15, 0.15};
  for (int i = 0; i < 4; ++i) {
    const std::string L = legs[i];
    b.add_joint(L + "_hip", JointType::Revolute, "trunk", at(sx[i], sy[i], 0), Vector3::UnitX(), L + "_hip_link",
                box(1.0, 0.1), lim);
    b.add_joint(L + "_thigh", JointType::Revolute, L + "_hip_link", at(0, 0, 0), Vector3::UnitY(), L + "_thigh_link",
                Inertia(1.0, Vector3(0, 0, -0.15), Vector3::Constant(0.01).asDiagonal()), lim);
    b.add_joint(L + "_calf", JointType::Revolute, L + "_thigh_link", at(0, 0, -0.3), Vector3::UnitY(),
                L + "_calf_link", Inertia(0.5, Vector3(0, 0, -0.15), Vector3::Constant(0.005).asDiagonal()), lim);
    b.add_frame(L + "_foot", L + "_calf_link", at(0, 0, -0.3));
    b.add_frame(L + "_foot_alias", L + "_calf_link", at(0, 0, -0.3));  // the same point, for singular stances
  }
  for (int side = 0; side < 2; ++side) {
    std::string parent = "trunk";
    SE3 place = at(0.2, side ? 0.1 : -0.1, 0.1);
    for (int j = 0; j < arm_joints; ++j) {
      const std::string name = (side ? "left_arm_" : "right_arm_") + std::to_string(j);
      const Vector3 axis = j % 3 == 0 ? Vector3::UnitZ() : j % 3 == 1 ? Vector3::UnitY() : Vector3::UnitX();
      b.add_joint(name, JointType::Revolute, parent, place, axis, name + "_link",
                  Inertia(0.1, Vector3(0.02, 0, 0), Vector3::Constant(1e-4).asDiagonal()), lim);
      parent = name + "_link";
      place = at(0.04, 0, 0);
    }
    b.add_frame(side ? "left_hand" : "right_hand", parent, at(0.04, 0, 0));
  }
  Model m = b.build();
  VectorX q = m.neutral();
  q[2] = 0.5;
  for (int i = 0; i < 4; ++i) q[7 + 3 * i + 1] = 0.6, q[7 + 3 * i + 2] = -1.2;
  for (int k = 7 + 12; k < m.nq(); ++k) q[k] = 0.05 * std::sin(k);
  Stance st = Stance::at_configuration(m, q, {"fr_foot", "fl_foot", "rr_foot", "rl_foot"});
  return {m, q, st};
}

}  // namespace legstiff_test

namespace legstiff_test {

VectorX b1_stand_q(const Model& b1) { return legstiff::b1_z1_standing_configuration(b1); }

std::vector<ControllerCase> controller_cases() {
  using namespace legstiff;
  std::vector<ControllerCase> out;
  PaperScene p;
  out.push_back({p.model, p.q0, p.stance, paper_plane(p.model, p.q0, 0.01)});
  const Model b1 = model_from_urdf(b1_z1_urdf(), FloatingBase::Spatial);  // the suite requires example-robot-data
  const VectorX q = b1_stand_q(b1);
  Data d(b1);
  forward_kinematics(b1, d, q);
  const Vector3 n = Vector3(-1.0, 0.2, 0.1).normalized();
  out.push_back({b1, q, Stance::at_configuration(b1, q, {"FR_foot", "FL_foot", "RR_foot", "RL_foot"}),
                 CompliantPlane(b1, "gripperMover", get_frame_placement(b1, d, b1.frame_id("gripperMover")).p + 0.02 * n,
                                n, 1000.0)});
  return out;
}

}  // namespace legstiff_test

namespace legstiff_test {

Model rebuilt_with(const Model& model, const std::vector<std::string>& joints, legstiff::JointType type) {
  using namespace legstiff;
  const auto& bodies = model.bodies();
  ModelBuilder b(model.name() + "_twin", model.floating_base(), bodies[0].name, bodies[0].inertia);
  b.set_gravity(model.gravity());
  for (int i = 1; i < model.nbodies(); ++i) {
    const Body& body = bodies[i];
    const bool change = std::find(joints.begin(), joints.end(), body.joint_name) != joints.end();
    JointLimits lim;
    lim.velocity = model.velocity_limit()[body.idx_v];
    lim.effort = model.effort_limit()[body.idx_v];
    if (!change && body.joint_type != JointType::Continuous) {
      lim.lower = model.lower_position_limit()[body.idx_q];
      lim.upper = model.upper_position_limit()[body.idx_q];
    }
    b.add_joint(body.joint_name, change ? type : body.joint_type, bodies[body.parent].name, body.placement, body.axis,
                body.name, body.inertia, lim);
  }
  for (const Frame& f : model.frames())
    if (f.name != bodies[f.body].name) b.add_frame(f.name, bodies[f.body].name, f.placement);
  return b.build();
}

std::vector<std::string> b1_arm_joints() { return {"joint1", "joint2", "joint3", "joint4", "joint5", "joint6"}; }

VectorX continuous_q(const Model& revolute, const Model& continuous, const VectorX& q) {
  VectorX out(continuous.nq());
  out.head(revolute.root_nq()) = q.head(revolute.root_nq());
  for (int i = 1; i < revolute.nbodies(); ++i) {
    const int from = revolute.bodies()[i].idx_q, to = continuous.bodies()[i].idx_q;
    if (continuous.bodies()[i].joint_type == legstiff::JointType::Continuous) {
      out[to] = std::cos(q[from]);
      out[to + 1] = std::sin(q[from]);
    } else {
      out[to] = q[from];
    }
  }
  return out;
}

}  // namespace legstiff_test

namespace legstiff_test {

double contact_limited_acceleration(const Model& model, const VectorX& q0, const legstiff::Stance& stance,
                                    const std::optional<legstiff::CompliantPlane>& plane) {
  using namespace legstiff;
  Controller probe(model, stance, plane);
  ControllerInput in(model);
  ControllerOutput out(model, stance);
  in.q = q0;
  in.q_des = q0;
  for (double a = 1.0; a < 1e4; a *= 2.0) {
    in.a_des.tail(model.na()).setConstant(a);
    if (probe.update(in, out) == Status::Relaxed && !out.diagnostics.certified_infeasible) return a;
  }
  return 0.0;
}

bool exact_qp_feasible(const legstiff::Controller& ctrl) {
  using namespace legstiff;
  const int na = ctrl.model().na();
  const DenseQP& posed = ctrl.last_qp();  // its rows on tau are (26)'s contact and torque rows
  DenseQP qp;
  qp.resize(na, static_cast<int>(ctrl.projected_actuation().rows()), posed.n_in());
  qp.H.setIdentity();
  qp.CE = ctrl.projected_actuation();
  qp.ce0 = -ctrl.projected_rhs();
  qp.CI = posed.CI.leftCols(na);
  qp.ci0 = posed.ci0;
  auto cold = make_eiquadprog_solver();
  cold->reserve(qp.n(), qp.n_eq(), qp.n_in());
  VectorX x = VectorX::Zero(na);
  return cold->solve(qp, x) == QPStatus::Optimal;
}

}  // namespace legstiff_test
