#include "legstiff/planner.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>

#include <Eigen/QR>

#include "planner_problem.hpp"

namespace legstiff {

const char* to_string(PlannerStatus s) {
  switch (s) {
    case PlannerStatus::Solved: return "SOLVED";
    case PlannerStatus::Infeasible: return "INFEASIBLE";
    case PlannerStatus::MaxIterations: return "MAX_ITERATIONS";
    case PlannerStatus::Failed: return "FAILED";
  }
  return "UNKNOWN";
}

using namespace planning_detail;

namespace {

// The joint whose coordinate q[i] is, for messages: "joint 'name'", or "the floating base" (its coordinates lead q).
std::string coordinate_owner(const Model& model, int i) {
  if (i < model.root_nq()) return "the floating base";
  for (const Body& b : model.bodies())
    if (b.nq > 0 && i >= b.idx_q && i < b.idx_q + b.nq) return "joint '" + b.joint_name + "'";
  return "no joint";
}

// Max violation of each family at x.
void assess(Problem& p, const VectorX& x, const PlannerSettings& s, const Model& model, PlannerResult& r) {
  VectorX c(p.nc());
  p.constraints(x.data(), c.data());
  r.residuals.clear();
  r.violated.clear();
  auto report = [&](const std::string& name, double v) {
    r.residuals.emplace_back(name, v);
    if (!(v <= s.feasibility_tolerance)) r.violated.push_back(name);
  };
  for (const auto& f : p.families()) {
    double v = 0.0;
    for (int i = f.begin; i < f.begin + f.size; ++i)
      v = std::max({v, p.lo()[i] - c[i], c[i] - p.hi()[i]});
    report(f.name, v);
  }
  const int nq = model.nq(), na = model.na();
  double vt = 0.0, vq = 0.0;
  for (int i = 0; i < na; ++i)
    vt = std::max({vt, p.xlo()[nq + i] - x[nq + i], x[nq + i] - p.xhi()[nq + i]});
  for (int i = 0; i < nq; ++i) vq = std::max({vq, p.xlo()[i] - x[i], x[i] - p.xhi()[i]});
  report("torque_limit", vt);
  report("joint_limit", vq);
}

}  // namespace

MatrixX static_force_jacobian(const Model& model, const Stance& stance, const std::optional<CompliantPlane>& plane,
                              const VectorX& q, const VectorX& lambda) {
  check_configuration(model, q);
  check_vector(lambda, stance.rows(), "lambda");
  PlannerSettings s;
  s.static_stability = false;
  const PlannerTarget target;
  Problem p(model, stance, plane ? &*plane : nullptr, 0, -1, target, q, s);
  VectorX x = VectorX::Zero(p.nx());
  x.head(model.nq()) = q;
  x.tail(stance.rows()) = lambda;
  MatrixX J;
  p.jacobian(x.data(), J);
  return J.topLeftCorner(model.nv(), model.nq());
}

PlannerResult plan_final_configuration(const Model& model, const Stance& stance,
                                       const std::optional<CompliantPlane>& plane, const std::string& end_effector,
                                       const PlannerTarget& target, const VectorX& q_initial,
                                       const PlannerSettings& s) {
  // Input validation: every problem here is the caller's and is named.
  if (stance.size() == 0) throw Error("planner: the stance has no feet");
  check_same_model(model, stance.model_tag(), "planner: the stance");
  if (plane) check_same_model(model, plane->model_tag(), "planner: the compliant plane");
  if (!model.has_frame(end_effector)) throw Error("planner: end-effector frame '" + end_effector + "' is not in the model");
  if (!target.position.allFinite()) throw Error("planner: target position contains NaN or inf");
  check_configuration(model, q_initial, "q_initial");
  int ori = -1;
  if (target.orientation) {
    if (target.orientation_frame.empty())
      throw Error("planner: an orientation target needs orientation_frame (the frame whose orientation it sets)");
    if (!model.has_frame(target.orientation_frame))
      throw Error("planner: orientation frame '" + target.orientation_frame + "' is not in the model");
    const Matrix3& R = *target.orientation;
    if (!R.allFinite() || (R.transpose() * R - Matrix3::Identity()).norm() > 1e-6 || R.determinant() < 0)
      throw Error("planner: target orientation is not a rotation matrix");
    ori = model.frame_id(target.orientation_frame);
  }
  const int nq = model.nq(), na = model.na(), ns = stance.size();
  auto check_size = [](const VectorX& v, int n, const char* name) {
    if (v.size() && v.size() != n)
      throw Error(std::string("planner: ") + name + " has size " + std::to_string(v.size()) + ", expected " + std::to_string(n));
  };
  check_size(s.q_min, nq, "q_min");
  check_size(s.q_max, nq, "q_max");
  check_size(s.tau_min, na, "tau_min");
  check_size(s.tau_max, na, "tau_max");
  check_size(s.torque_weight, na, "torque_weight");
  check_size(s.posture_reference, nq, "posture_reference");
  check_size(s.min_normal_force_foot, ns, "min_normal_force_foot");
  check_size(s.friction_ratio_foot, ns, "friction_ratio_foot");
  const VectorX qlo = s.q_min.size() ? s.q_min : model.lower_position_limit();
  const VectorX qhi = s.q_max.size() ? s.q_max : model.upper_position_limit();
  for (int i = 0; i < nq; ++i)
    if (qlo[i] > qhi[i])
      throw Error("planner: joint limits have min > max at q[" + std::to_string(i) + "] (" + coordinate_owner(model, i) +
                  "): q_min " + std::to_string(qlo[i]) + " > q_max " + std::to_string(qhi[i]));
  const VectorX effort = model.effort_limit().tail(na);
  const VectorX tlo = s.tau_min.size() ? s.tau_min : VectorX(-effort), thi = s.tau_max.size() ? s.tau_max : effort;
  for (int i = 0; i < na; ++i)
    if (tlo[i] > thi[i]) throw Error("planner: tau_min > tau_max for joint '" + model.actuated_joint_names()[i] + "'");
  if (s.min_normal_force < 0.0 || (s.min_normal_force_foot.size() && s.min_normal_force_foot.minCoeff() < 0.0))
    throw Error("planner: min_normal_force must be >= 0");
  if (!(s.friction_ratio > 0.0) || (s.friction_ratio_foot.size() && !(s.friction_ratio_foot.minCoeff() > 0.0)))
    throw Error("planner: friction_ratio must be > 0");
  if (stance.dim() == 3 && s.friction_facets < 3) throw Error("planner: friction_facets must be >= 3");
  if (!(s.stability_margin >= 0.0)) throw Error("planner: stability_margin must be >= 0");
  if (s.max_iterations <= 0) throw Error("planner: max_iterations must be positive");

  const CompliantPlane* pl = plane ? &*plane : nullptr;
  Problem p(model, stance, pl, model.frame_id(end_effector), ori, target, q_initial, s);

  // Initial guess: q_initial with the least-norm (tau, lambda) balancing it.
  VectorX x = VectorX::Zero(p.nx());
  x.head(nq) = q_initial;
  {
    Data d(model);
    ContactData cd(model, stance);
    compute_all_terms(model, d, q_initial, VectorX::Zero(model.nv()));
    compute_constraint_terms(model, d, stance, pl, cd);
    MatrixX K(model.nv(), na + stance.rows());
    K.setZero();
    K.bottomLeftCorner(na, na).setIdentity();
    K.rightCols(stance.rows()) = cd.A.transpose();
    const VectorX y = K.completeOrthogonalDecomposition().solve(cd.bias_with_plane);
    x.segment(nq, na) = y.head(na).cwiseMax(tlo).cwiseMin(thi);
    x.tail(stance.rows()) = y.tail(stance.rows());
  }

  PlannerResult r;
  const auto t0 = std::chrono::steady_clock::now();
  const BackendOutcome out = s.backend == PlannerBackend::Ipopt ? solve_with_ipopt(p, x, s, r.cost_history)
                                                                 : solve_with_nlopt(p, x, s, r.cost_history);
  r.iterations = out.iterations;
  r.message = out.message;
  r.solve_time = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();

  normalize_unit_blocks(model, x.data());
  assess(p, x, s, model, r);
  r.q = x.head(nq);
  r.tau = x.segment(nq, na);
  r.lambda = x.tail(stance.rows());
  r.normal_force.resize(ns);
  r.tangential_force.resize((stance.dim() - 1) * ns);
  split_contact_forces(stance, r.lambda, r.normal_force, r.tangential_force);
  r.cost = p.objective(x.data());
  {
    Data d(model);
    forward_kinematics(model, d, r.q);
    r.end_effector = get_frame_placement(model, d, model.frame_id(end_effector)).p;
  }
  {
    Data d(model);
    r.center_of_mass = center_of_mass(model, d, r.q);
  }
  if (!r.violated.empty())
    r.status = PlannerStatus::Infeasible;
  else if (out.converged)
    r.status = PlannerStatus::Solved;
  else if (out.hit_limit)
    r.status = PlannerStatus::MaxIterations;
  else
    r.status = PlannerStatus::Failed;
  return r;
}

}  // namespace legstiff
