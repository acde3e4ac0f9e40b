#include "legstiff/controller.hpp"

#include <algorithm>
#include <cmath>

#include "legstiff/configuration.hpp"
#include "legstiff/dynamics.hpp"
#include "legstiff/error.hpp"
#include "legstiff/finite.hpp"
#include "legstiff/friction_cone.hpp"
#include "legstiff/small_product.hpp"
#include "legstiff/warm_start_qp.hpp"

namespace legstiff {

const char* constraint_family_name(int family) {
  switch (family) {
    case kNormalForce: return "normal_force";
    case kFriction: return "friction";
    case kTorqueLimit: return "torque_limit";
    default: return "none";
  }
}

ControllerInput::ControllerInput(const Model& model)
    : q(model.neutral()), v(VectorX::Zero(model.nv())), q_des(model.neutral()), v_des(VectorX::Zero(model.nv())),
      a_des(VectorX::Zero(model.nv())) {}

ControllerOutput::ControllerOutput(const Model& model, const Stance& stance)
    : tau(VectorX::Zero(model.na())), normal_force(VectorX::Zero(stance.size())),
      tangential_force(VectorX::Zero((stance.dim() - 1) * stance.size())), u(VectorX::Zero(model.nv())) {}

namespace {

VectorX per_item(const VectorX& given, double fallback, int n, const char* name, bool allow_zero) {
  const VectorX out = given.size() == 0 ? VectorX::Constant(n, fallback) : given;
  if (out.size() != n)
    throw Error(std::string(name) + " has size " + std::to_string(out.size()) + ", expected " + std::to_string(n));
  for (int i = 0; i < n; ++i) {
    const bool ok = std::isfinite(out[i]) && (allow_zero ? out[i] >= 0.0 : out[i] > 0.0);
    if (!ok)
      throw Error(std::string(name) + "[" + std::to_string(i) + "] = " + std::to_string(out[i]) + " must be " +
                  (allow_zero ? "finite and >= 0" : "finite and > 0"));
  }
  return out;
}

}  // namespace

Controller::Controller(const Model& model, const Stance& stance, std::optional<CompliantPlane> plane,
                       const ControllerSettings& settings, std::unique_ptr<DenseQPSolver> solver)
    : Controller(std::make_shared<const Model>(model), stance, std::move(plane), settings, std::move(solver)) {}

Controller::Controller(ModelPtr model, const Stance& stance, std::optional<CompliantPlane> plane,
                       const ControllerSettings& settings, std::unique_ptr<DenseQPSolver> solver)
    : model_(require_model(model, "Controller")), stance_(stance), plane_(std::move(plane)), settings_(settings),
      solver_(std::move(solver)), data_(*model_), cd_(*model_, stance_), projection_(*model_, stance_), in_(*model_),
      out_(*model_, stance_) {
  if (plane_) check_same_model(*model_, plane_->model_tag(), "the compliant plane");
  goal_plane_ = plane_;
  const int na = model_->na(), nv = model_->nv(), s = stance_.size(), d = stance_.dim();
  m_ = stance_.rows();
  dof_ = nv - m_;
  if (na == 0) throw Error("the model has no actuated joints");
  if (dof_ <= 0)
    throw Error("the stance removes every degree of freedom (" + std::to_string(m_) + " constraints on " +
                std::to_string(nv) + " velocities)");
  if (!solver_) throw Error("no QP solver given");
  if (settings.warm_start) solver_ = make_warm_started(std::move(solver_));
  kp_ = per_item(settings.kp_joint, settings.kp, na, settings.kp_joint.size() ? "kp_joint" : "kp", true);
  kd_ = per_item(settings.kd_joint, settings.kd, na, settings.kd_joint.size() ? "kd_joint" : "kd", true);
  n_min_ = per_item(settings.min_normal_force_foot, settings.min_normal_force, s,
                    settings.min_normal_force_foot.size() ? "min_normal_force_foot" : "min_normal_force", true);
  zeta_ = per_item(settings.friction_ratio_foot, settings.friction_ratio, s,
                   settings.friction_ratio_foot.size() ? "friction_ratio_foot" : "friction_ratio", false);
  weight_ = per_item(settings.torque_weight, 1.0, na, "torque_weight", false);
  weight_inv_ = weight_.cwiseInverse();
  ones_na_.setOnes(na);
  if (!(settings.closure_kp >= 0.0 && std::isfinite(settings.closure_kp)) ||
      !(settings.closure_kd >= 0.0 && std::isfinite(settings.closure_kd)))
    throw Error("closure_kp and closure_kd must be finite and >= 0, got " + std::to_string(settings.closure_kp) +
                " and " + std::to_string(settings.closure_kd));
  const bool corrected = settings.ee_position_gain > 0.0 || settings.ee_force_gain > 0.0;
  if ((corrected || settings.estimate_environment) && !plane_)
    throw Error("the end-effector corrections and the environment estimate need a compliant plane");
  if (plane_) {
    EndEffectorCorrectionSettings cs;
    cs.position_gain = settings.ee_position_gain;
    cs.force_gain = settings.ee_force_gain;
    cs.backoff_gain = settings.ee_force_gain > 0.0 ? settings.ee_backoff_gain : 0.0;
    cs.control_period = settings.control_period;
    cs.max_offset = settings.ee_max_offset;
    correction_.emplace(*model_, plane_->frame(), cs);
  }
  if (settings.estimate_environment) {
    if (!(plane_->stiffness() > 0.0))
      throw Error("estimate_environment needs a prior stiffness > 0 on the plane, got " +
                  std::to_string(plane_->stiffness()));
    estimator_.emplace(plane_->point(), plane_->normal(), plane_->stiffness());
  }
  q_des_corrected_.setZero(model_->nq());
  e_q_.setZero(model_->na());
  v_des_corrected_.setZero(model_->nv());
  if (!(settings.bound_margin >= 0.0 && settings.bound_margin < 1.0))
    throw Error("bound_margin must be in [0, 1), got " + std::to_string(settings.bound_margin));
  n_min_qp_ = (1.0 + settings.bound_margin) * n_min_;
  zeta_qp_ = (1.0 - settings.bound_margin) * zeta_;
  if (!(settings.slack_weight > 0.0) || !std::isfinite(settings.slack_weight))
    throw Error("slack_weight must be finite and > 0");
  if (settings.certificate_memory < 1)
    throw Error("certificate_memory must be >= 1 (ticks), got " + std::to_string(settings.certificate_memory));
  if (d == 3 && settings.friction_facets < 3)
    throw Error("friction_facets must be >= 3, got " + std::to_string(settings.friction_facets));
  const VectorX effort = model_->effort_limit().tail(na);
  tau_min_ = settings.tau_min.size() ? settings.tau_min : VectorX(-effort);
  tau_max_ = settings.tau_max.size() ? settings.tau_max : effort;
  if (tau_min_.size() != na) throw Error("tau_min has size " + std::to_string(tau_min_.size()) + ", expected " + std::to_string(na));
  if (tau_max_.size() != na) throw Error("tau_max has size " + std::to_string(tau_max_.size()) + ", expected " + std::to_string(na));
  const auto names = model_->actuated_joint_names();
  for (int j = 0; j < na; ++j) {
    if (std::isnan(tau_min_[j]) || std::isnan(tau_max_[j])) throw Error("torque limit of '" + names[j] + "' is NaN");
    if (tau_min_[j] > tau_max_[j])
      throw Error("tau_min > tau_max for joint '" + names[j] + "' (" + std::to_string(tau_min_[j]) + " > " +
                  std::to_string(tau_max_[j]) + ")");
  }

  n_normal_ = s;
  const int per = friction_rows_per_foot(d, settings.friction_facets);
  n_friction_ = per * s;
  friction_G_.setZero(n_friction_, d);
  friction_G_exact_.setZero(n_friction_, d);
  for (int i = 0; i < s; ++i) {
    friction_cone_rows(stance_.feet()[i], d, zeta_qp_[i], settings.friction_facets,
                       friction_G_.middleRows(per * i, per));
    friction_cone_rows(stance_.feet()[i], d, zeta_[i], settings.friction_facets,
                       friction_G_exact_.middleRows(per * i, per));
  }
  unbounded_.assign(na, 0);
  for (int j = 0; j < na; ++j) {
    if (std::isfinite(tau_min_[j])) torque_row_index_.push_back(j), torque_row_sign_.push_back(1.0);
    if (std::isfinite(tau_max_[j])) torque_row_index_.push_back(j), torque_row_sign_.push_back(-1.0);
    unbounded_[j] = !std::isfinite(tau_min_[j]) || !std::isfinite(tau_max_[j]);
  }
  n_torque_ = static_cast<int>(torque_row_index_.size());
  const int n_in = n_normal_ + n_friction_ + n_torque_;

  qp_.resize(na, dof_, n_in);
  qp_.H.diagonal() = weight_;
  // The relaxed QP, x = [tau; eta]: B^ tau - L eta = rhs, with K = C^T M C = L L^T, so that w |eta|^2 is
  // w eps^T K eps, eps the acceleration error in null(A). The diagonal Hessian is constant; L changes per tick.
  qp_relaxed_.resize(na + dof_, dof_, n_in);
  qp_relaxed_.ci_cols = na;  // its rows act on tau alone
  qp_relaxed_.H.diagonal().head(na) = weight_;
  qp_relaxed_.H.diagonal().tail(dof_).setConstant(settings.slack_weight);
  null_space_inertia_.setZero(dof_, dof_);
  tracking_residual_.setZero(dof_);
  null_space_inertia_llt_ = SmallCholesky(dof_);
  for (int r = 0; r < n_torque_; ++r) {
    const int j = torque_row_index_[r];
    const double sg = torque_row_sign_[r];
    const int row = n_normal_ + n_friction_ + r;
    qp_.CI(row, j) = sg;
    qp_.ci0[row] = sg > 0 ? -tau_min_[j] : tau_max_[j];
    qp_relaxed_.CI(row, j) = sg;
    qp_relaxed_.ci0[row] = qp_.ci0[row];
  }
  // The tracking equality is eliminated before the solver sees the QP: tau = tau_p + Z z, with tau_p the
  // least-effort solution of B^ tau = rhs and Z scaled so that the effort is |z|^2 plus a constant.
  n_free_torque_ = na - dof_;
  if (n_free_torque_ > 0) {
    qp_reduced_.resize(n_free_torque_, 0, n_in);
    qp_reduced_.H.setIdentity();
    Z_.setZero(na, n_free_torque_);
    dlambda_.setZero(m_, n_free_torque_);
    tau_p_.setZero(na);
    z_.setZero(n_free_torque_);
    solver_->reserve(n_free_torque_, 0, n_in);
  } else {
    solver_->reserve(na, dof_, n_in);
  }
  solver_relaxed_ = make_diagonal_dual_solver();
  if (settings.warm_start) solver_relaxed_ = make_warm_started(std::move(solver_relaxed_));
  solver_relaxed_->reserve(na + dof_, dof_, n_in);
  ineq_.setZero(n_in);
  box_min_.setZero(std::max(dof_, n_normal_ + n_friction_));
  box_max_.setZero(box_min_.size());
  box_scale_.setZero(box_min_.size());
  x_.setZero(na);
  x_relaxed_.setZero(na + dof_);
  certificate_.resize(dof_, n_normal_ + n_friction_, na);
  certificate_w_.setZero(m_);
  certificate_Ct_u_.setZero(na);

  const int np = model_->root_nv();
  passive_gram_.setZero(np, np);
  passive_gram_llt_ = SmallCholesky(np);
  rhs_o_.setZero(m_);
  u_o_.setZero(np);
}

void Controller::set_reference(std::shared_ptr<const Reference> reference) {
  if (reference) check_same_model(*model_, reference->model_tag(), "the reference");
  reference_.publish(std::move(reference));
}

void Controller::stage_desired_accelerations(const ControllerInput& in, VectorX& u) noexcept {
  const int na = model_->na(), np = model_->root_nv();
  bool passive_ok = true;
  if (np > 0) {
    const auto passive_jacobian = cd_.A.leftCols(np);  // A_o: contiguous in the column-major A, read in place
    passive_gram_.noalias() = passive_jacobian.transpose() * passive_jacobian;
    // Too few contacts to fix the base (one or two point feet, one planar foot): A_o is rank-deficient and the
    // passive accelerations are not determined. NaN marks it, and update() reports FAILED with the safe output.
    passive_ok = passive_gram_llt_.compute(passive_gram_);
    const auto L = passive_gram_llt_.matrixLLT().diagonal();
    passive_ok = passive_ok && L.minCoeff() > 1e-6 * std::max(1.0, L.maxCoeff());
  }
  const VectorX* q_des = &in.q_des;
  const VectorX* v_des = &in.v_des;
  if (correction_ && correction_->enabled() && passive_ok) {
    // Only the plane's normal component of the measured force counts (a frictionless plane's is all of it).
    const double force = all_finite(in.plane_force) ? plane_->normal().dot(in.plane_force) : in.plane_force[0];
    correction_->apply(*model_, cd_, passive_gram_llt_, *goal_plane_, plane_->normal(), in.q_des, in.v_des, in.a_des,
                       force, q_des_corrected_, v_des_corrected_);
    q_des = &q_des_corrected_;
    v_des = &v_des_corrected_;
  }
  // Eq. (23) on the actuated coordinates.
  detail::difference_joints(*model_, in.q.data(), q_des->data(), e_q_.data());  // q_des - q, a continuous joint's the
                                                                             // shortest angle
  u.tail(na) = in.a_des.tail(na) + kd_.cwiseProduct(v_des->tail(na) - in.v.tail(na)) + kp_.cwiseProduct(e_q_);
  if (np == 0) return;
  if (!passive_ok) {
    u.head(np).setConstant(std::numeric_limits<double>::quiet_NaN());
    return;
  }
  // Passive accelerations from A u = -dA v, least squares in the passive coordinates.
  rhs_o_ = -cd_.contact_bias_acceleration;
  small_product_vector(cd_.A.rightCols(na), u.tail(na), rhs_o_, ProductInto::Subtract);
  small_product_vector(cd_.A.leftCols(np).transpose(), rhs_o_, u_o_);
  passive_gram_llt_.solve_in_place(u_o_);
  u.head(np) = u_o_;
}

bool Controller::stage_projection(const VectorX& u) noexcept {
  if (!projection_.compute_basis(cd_.A)) return false;  // redundant or singular contacts
  projection_.project(data_.M, u, cd_.bias_with_plane);
  return all_finite(projection_.actuation()) && all_finite(projection_.rhs());
}

Status Controller::update(const ControllerInput& in, ControllerOutput& out) noexcept {
  const auto t0 = std::chrono::steady_clock::now();
  if (out.tau.size() != model_->na() || out.normal_force.size() != stance_.size() ||
      out.tangential_force.size() != (stance_.dim() - 1) * stance_.size() || out.u.size() != model_->nv()) {
    return out.status = Status::InvalidInput;  // cannot be written without allocating
  }
  out.diagnostics = ControllerDiagnostics();
  qp_posed_ = factors_valid_ = relaxed_equalities_posed_ = inverse_inertia_map_formed_ = false;
  auto finish = [&](Status s) {
    out.status = s;
    if (correction_) out.diagnostics.ee_offset = correction_->offset();
    if (plane_) {
      out.diagnostics.plane_stiffness = plane_->stiffness();
      out.diagnostics.plane_normal = plane_->normal();
    }
    out.diagnostics.solve_time = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return s;
  };
  const bool sizes_ok = in.q_des.size() == model_->nq() && in.v_des.size() == model_->nv() &&
                        in.a_des.size() == model_->nv();
  if (!sizes_ok || !is_valid_state(*model_, in.q, in.v) || !all_finite(in.q_des) || !all_finite(in.v_des) ||
      !all_finite(in.a_des)) {
    safe_output(out, false);
    out.u.setZero();
    return finish(Status::InvalidInput);
  }
  detail::compute_all_terms_unchecked(*model_, data_, in.q.data(), in.v.data(), false);
  if (estimator_ && all_finite(in.plane_force) &&
      estimator_->update(data_.oMf[plane_->frame()].p, in.plane_force) && estimator_->ready())
    plane_->set_geometry(estimator_->point(), estimator_->normal(), estimator_->stiffness());
  compute_constraint_terms(*model_, data_, stance_, plane_ ? &*plane_ : nullptr, cd_);
  if (settings_.closure_kd > 0.0 || settings_.closure_kp > 0.0) {
    // Closure feedback enters where dA v does, so stage 1 and the force maps (15) ask the same of the feet.
    cd_.contact_bias_acceleration.noalias() += settings_.closure_kd * (cd_.A * in.v);
    cd_.contact_bias_acceleration += settings_.closure_kp * cd_.closure_residual;
  }
  const bool factors_ok = factorize_contact_constraints(data_, cd_);
  stage_desired_accelerations(in, out.u);
  if (!factors_ok || !all_finite(out.u) || !stage_projection(out.u)) {
    safe_output(out, false);
    return finish(Status::Failed);
  }
  factors_valid_ = true;
  const Status s = stage_qp(out);
  if (s == Status::Failed) safe_output(out, true);
  return finish(s);
}

Status Controller::compute(double t, const VectorX& q, const VectorX& v, VectorX& tau) noexcept {
  if (q.size() != model_->nq() || v.size() != model_->nv() || tau.size() != model_->na()) return Status::InvalidInput;
  in_.q = q;
  in_.v = v;
  if (const Reference* reference = reference_.current()) {
    reference->sample(t, in_.q_des, in_.v_des, in_.a_des);
  } else {
    in_.q_des = q;
    in_.v_des.setZero();
    in_.a_des.setZero();
  }
  const Status s = update(in_, out_);
  tau = out_.tau;
  return s;
}

}  // namespace legstiff
