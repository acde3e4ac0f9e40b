// Stage 3 of Controller::update: QP (26), from the least-effort candidate to the relaxed problem, and the safe
// output. Stages 1 and 2, construction and update() itself are in controller.cpp.
#include <algorithm>
#include <cmath>
#include <limits>

#include "legstiff/cholesky_rows.hpp"
#include "legstiff/controller.hpp"
#include "legstiff/finite.hpp"
#include "legstiff/foot_rows.hpp"
#include "legstiff/friction_cone.hpp"
#include "legstiff/small_product.hpp"
#include "legstiff/tolerance.hpp"

namespace legstiff {

void Controller::fill_inequalities(DenseQP& qp, bool with_margins) const noexcept {
  // Normal rows n_i^T lambda_i - N_L >= 0 on lambda_i = B1_i tau + B2_i: the maps of (25), formed here only for
  // the normals (the tangent maps are for inspection, contact_data()).
  const int na = model_->na(), d = stance_.dim();
  for (int i = 0; i < stance_.size(); ++i) {
    const auto n = stance_.feet()[i].normal.head(d);
    foot_rows_product(n.transpose(), cd_.force_from_torque.middleRows(d * i, d), qp.CI.row(i).head(na));
    qp.ci0[i] = n.dot(cd_.force_bias.segment(d * i, d)) - (with_margins ? n_min_qp_[i] : n_min_[i]);
  }
  // Friction rows G lambda_i >= 0 with lambda_i = B1_i tau + B2_i.
  int row = n_normal_;
  const int per = friction_rows_per_foot(d, settings_.friction_facets);
  for (int i = 0; i < stance_.size(); ++i) {
    const auto G = (with_margins ? friction_G_ : friction_G_exact_).middleRows(row - n_normal_, per);
    foot_rows_product(G, cd_.force_from_torque.middleRows(d * i, d), qp.CI.block(row, 0, per, na));
    small_product_vector(G, cd_.force_bias.segment(d * i, d), qp.ci0.segment(row, per));
    row += per;
  }
}

void Controller::form_inverse_inertia_map() const noexcept {
  if (!inverse_inertia_map_formed_) inverse_inertia_constraint_map(cd_);
  inverse_inertia_map_formed_ = true;
}

void Controller::pose_qp() const noexcept {
  if (qp_posed_ || !factors_valid_) return;  // posed already, or the update stopped before (26)
  form_inverse_inertia_map();
  reaction_maps_from_inverse_inertia_map(*model_, cd_);
  qp_.CE = projection_.actuation();
  qp_.ce0 = -projection_.rhs();
  fill_inequalities(qp_);
  qp_posed_ = true;
}

int Controller::families_of_active(const DenseQPSolver& s, int n_eq, int* binding) const noexcept {
  double weight[3] = {0.0, 0.0, 0.0};
  int families = kNoFamily;
  const int n_active = s.active_set_size() - n_eq;
  for (int k = 0; k < n_active; ++k) {
    const int idx = s.active_inequality(k);
    const double mult = std::abs(s.active_multiplier(k));
    const int f = idx < n_normal_ ? 0 : idx < n_normal_ + n_friction_ ? 1 : 2;
    weight[f] += mult;
    families |= 1 << f;
  }
  if (binding) {
    int best = -1;
    for (int f = 0; f < 3; ++f)
      if (weight[f] > 0.0 && (best < 0 || weight[f] > weight[best])) best = f;
    *binding = best < 0 ? kNoFamily : 1 << best;
  }
  return families;
}

void Controller::predict_forces(const VectorX& tau, ControllerOutput& out) noexcept {
  if (qp_posed_) {
    // The maps of (15) are formed: lambda = B1 tau + B2, one product in place of a solve with M.
    cd_.lambda = cd_.force_bias;
    small_product_vector(cd_.force_from_torque, tau, cd_.lambda, ProductInto::Add);
    split_contact_forces(stance_, cd_.lambda, cd_.normal_force, cd_.tangential_force);
  } else {
    contact_reactions(*model_, stance_, cd_, tau);
  }
  out.normal_force = cd_.normal_force;
  out.tangential_force = cd_.tangential_force;
}

void Controller::safe_output(ControllerOutput& out, bool state_valid) noexcept {
  out.tau.setZero();
  if (state_valid && settings_.fallback == Fallback::StaticHold) {
    // Static hold: B^ tau = C^T h_k, clipped to the limits.
    projection_.project_bias(cd_.bias_with_plane);
    if (!projection_.min_norm(ones_na_, out.tau)) out.tau.setZero();
    out.tau = out.tau.cwiseMax(tau_min_).cwiseMin(tau_max_);
    if (!out.tau.allFinite()) out.tau.setZero();
  }
  if (state_valid) {
    predict_forces(out.tau, out);
  } else {
    out.normal_force.setZero();
    out.tangential_force.setZero();
  }
}

bool Controller::least_effort_candidate() noexcept {
  return dof_ <= model_->na() && projection_.min_norm(weight_inv_, x_);
}

bool Controller::within_torque_box(const VectorX& tau) const noexcept {
  for (int j = 0; j < model_->na(); ++j)
    if (!(tau[j] >= tau_min_[j] && tau[j] <= tau_max_[j])) return false;
  return true;
}

bool Controller::meets_rows(const VectorX& tau, double rel_tol) const noexcept {
  return meets_torque_rows(tau, rel_tol) && meets_contact_rows(rel_tol);
}

bool Controller::meets_torque_rows(const VectorX& tau, double rel_tol) const noexcept {
  // Each to rel_tol of its own magnitude.
  for (int r = 0; r < n_torque_; ++r) {
    const int j = torque_row_index_[r];
    const double bound = qp_.ci0[n_normal_ + n_friction_ + r];  // -tau_min or tau_max, constant
    if (!(torque_row_sign_[r] * tau[j] + bound >= -rel_tol * (1.0 + std::abs(bound) + std::abs(tau[j])))) return false;
  }
  return true;
}

bool Controller::meets_contact_rows(double rel_tol) const noexcept {
  // On raw entries: with d = 2 or 3, Eigen's dynamic-size blocks and dots cost more than the arithmetic.
  const int d = stance_.dim(), per = friction_rows_per_foot(d, settings_.friction_facets);
  const Eigen::Index ld = friction_G_.rows();  // friction_G_ is column-major: row r's entries are ld apart
  for (int i = 0; i < stance_.size(); ++i) {
    const double* lambda = cd_.lambda.data() + d * i;
    double norm2 = 0.0;
    for (int c = 0; c < d; ++c) norm2 += lambda[c] * lambda[c];
    const double tol = rel_tol * (1.0 + n_min_qp_[i] + std::sqrt(norm2));
    if (!(cd_.normal_force[i] - n_min_qp_[i] >= -tol)) return false;
    for (int k = 0; k < per; ++k) {
      const double* g = friction_G_.data() + per * i + k;
      double row = 0.0;
      for (int c = 0; c < d; ++c) row += g[c * ld] * lambda[c];
      if (!(row >= -tol)) return false;
    }
  }
  return true;
}

void Controller::reduce_rows() noexcept {
  // With tau = tau_p + Z z the reactions are lambda_p + L_z z, L_z = -(A M^-1 A^T)^-1 A M^-1 B Z = B1 Z: from
  // M^-1 A^T (kept for the maps of (15) should the tick go on to pose (26)), with nz solves by A M^-1 A^T where
  // B1 would take na. cd_.lambda holds lambda_p.
  const int na = model_->na(), d = stance_.dim(), per = friction_rows_per_foot(d, settings_.friction_facets);
  form_inverse_inertia_map();
  small_product(cd_.Minv_At.bottomRows(na).transpose(), Z_, dlambda_);  // A M^-1 B Z
  dlambda_ = -dlambda_;
  cholesky_solve_rows(cd_.AMinvAt_llt.matrixLLT(), dlambda_);
  DenseQP& qp = qp_reduced_;
  for (int i = 0; i < stance_.size(); ++i) {
    const auto n = stance_.feet()[i].normal.head(d);
    const auto dlambda_foot = dlambda_.middleRows(d * i, d);
    foot_rows_product(n.transpose(), dlambda_foot, qp.CI.row(i));
    qp.ci0[i] = cd_.normal_force[i] - n_min_qp_[i];
    const auto G = friction_G_.middleRows(per * i, per);
    foot_rows_product(G, dlambda_foot, qp.CI.middleRows(n_normal_ + per * i, per));
    small_product_vector(G, cd_.lambda.segment(d * i, d), qp.ci0.segment(n_normal_ + per * i, per));
  }
  // The torque rows +-(tau_p + Z z)_j: by columns, each a contiguous run of CI's rows gathered from a column of Z.
  const int first = n_normal_ + n_friction_;
  for (Eigen::Index c = 0; c < qp.CI.cols(); ++c) {
    double* ci = qp.CI.data() + c * qp.CI.outerStride() + first;
    const double* zc = Z_.data() + c * Z_.outerStride();
    for (int r = 0; r < n_torque_; ++r) ci[r] = torque_row_sign_[r] * zc[torque_row_index_[r]];
  }
  for (int r = 0; r < n_torque_; ++r) {
    const int row = first + r, j = torque_row_index_[r];
    qp.ci0[row] = torque_row_sign_[r] * tau_p_[j] + qp_.ci0[row];
  }
}

bool Controller::satisfies_inequalities(const DenseQP& qp, const VectorX& x) noexcept {
  // The solver's answer is checked, not trusted: with extreme inputs (a joint 1e9 rad off its reference) its
  // arithmetic loses the constraints, and a torque past its limit must not reach the robot.
  const int na = model_->na(), contact_rows = n_normal_ + n_friction_;
  // The rows act on tau alone (over the relaxed QP's slack, CI is zero). A torque row is +-e_j: its product is
  // the signed entry itself, exactly.
  small_product_vector(qp.CI.topLeftCorner(contact_rows, na), x.head(na), ineq_.head(contact_rows));
  for (int r = 0; r < n_torque_; ++r) ineq_[contact_rows + r] = torque_row_sign_[r] * x[torque_row_index_[r]];
  const double scale = 1.0 + x.head(na).lpNorm<Eigen::Infinity>();
  // Each row's largest coefficient scales its tolerance; the torque rows are +-e_j, so theirs is 1. A contact
  // row's is found only when the row fails the tolerance without it (it only widens the tolerance).
  for (int i = 0; i < ineq_.size(); ++i) {
    const double value = ineq_[i] + qp.ci0[i], tol = 1e-7 * (1.0 + std::abs(qp.ci0[i]));
    if (i >= contact_rows) {
      if (!(value >= -tol - 1e-7 * scale)) return false;
    } else if (!within_tolerance(-value, tol,
                                 [&] { return 1e-7 * qp.CI.row(i).head(na).lpNorm<Eigen::Infinity>() * scale; })) {
      return false;
    }
  }
  return true;
}

bool Controller::still_failed(ControllerDiagnostics& dg, bool& exact_solved) noexcept {
  // The last tick failed even without the margins. The relaxed rows without them first: every problem the update
  // tries (the least-effort candidate, the reduced QP, the relaxed QP with margins) asks at least those rows, so if
  // they still cannot be met FAILED costs one infeasible solve instead of three. The answer is the same.
  pose_qp();
  fill_inequalities(qp_, false);
  last_failed_ = !solve_relaxed_qp(dg, true);
  if (last_failed_) return true;
  // Feasible: the rest of the update answers. Without margins this solve is the relaxed QP that update would pose
  // last, so it is kept for it (the solver's active set is still this solve's).
  exact_solved = settings_.bound_margin == 0.0;
  last_relaxed_ = false;
  fill_inequalities(qp_, true);
  return false;
}

Status Controller::solve_relaxed(ControllerOutput& out, bool exact_solved) noexcept {
  ControllerDiagnostics& dg = out.diagnostics;
  const bool margins = settings_.bound_margin > 0.0;
  // With margins the certificate would rarely answer; it is kept for the rows FAILED is judged on.
  bool solved = exact_solved || solve_relaxed_qp(dg, !margins);
  if (!solved && margins) {
    // FAILED is kept for when no torque within the limits can hold the stance: retry without the margin, which
    // only guards the time between samples.
    fill_inequalities(qp_, false);
    solved = dg.margins_dropped = solve_relaxed_qp(dg, true);
  }
  last_relaxed_ = true;
  last_failed_ = !solved;
  if (!solved) return Status::Failed;
  out.tau = x_relaxed_.head(model_->na());
  // Kept for the next tick: y = K^-1 (rhs - B^ tau), the slack's dual on the rows of B^, and the contact rows'
  // multipliers (the relaxed QP's equalities are its nv - m rows).
  const bool kept = settings_.reuse_certificate &&
                    certificate_.set_from_relaxed(projection_.actuation(), projection_.rhs(), out.tau,
                                                  *solver_relaxed_, dof_, settings_.slack_weight,
                                                  &null_space_inertia_llt_);
  certificate_age_ = kept ? 1 : 0;
  last_binding_contact_ = !dg.certified_infeasible && (relaxed_.binding_family & (kNormalForce | kFriction)) != 0;
  dg.slack_norm = relaxed_.slack_norm;
  dg.active_families = relaxed_.active_families;
  dg.binding_family = relaxed_.binding_family;
  dg.active_set_size = relaxed_.active_set_size;
  dg.warm_started = relaxed_.warm_started;
  predict_forces(out.tau, out);
  return Status::Relaxed;
}

void Controller::ranges_over_torque_box(const Eigen::Ref<const MatrixX>& A) noexcept {
  // Column by column (A is column-major, and every tick pays for the tracking rows' check).
  const Eigen::Index rows = A.rows();
  auto lo = box_min_.head(rows), hi = box_max_.head(rows), scale = box_scale_.head(rows);
  lo.setZero();
  hi.setZero();
  scale.setOnes();
  for (int j = 0; j < model_->na(); ++j) {
    const auto c = A.col(j);
    if (!unbounded_[j]) {
      lo += (c * tau_min_[j]).cwiseMin(c * tau_max_[j]);
      hi += (c * tau_min_[j]).cwiseMax(c * tau_max_[j]);
      scale += c.cwiseAbs() * std::max(std::abs(tau_min_[j]), std::abs(tau_max_[j]));
      continue;
    }
    for (Eigen::Index i = 0; i < rows; ++i) {
      if (c[i] == 0.0) continue;  // an unbounded joint that does not enter the row
      lo[i] += std::min(c[i] * tau_min_[j], c[i] * tau_max_[j]);  // -inf
      hi[i] += std::max(c[i] * tau_min_[j], c[i] * tau_max_[j]);  // +inf
      scale[i] = std::numeric_limits<double>::infinity();
    }
  }
}

// Both certificates below are bound propagation over the torque box: a row that no tau within the limits meets
// makes its problem infeasible, so no QP need be solved to say so. They are certificates (the converse is the
// solver's to find), and their tolerance, 1e-6 of the row's terms, is wider than the one a solver's answer is
// accepted with, so they never overrule a solver that would have found a point.
bool Controller::contact_rows_unreachable(const DenseQP& qp) noexcept {
  const int rows = n_normal_ + n_friction_;
  ranges_over_torque_box(qp.CI.topLeftCorner(rows, model_->na()));
  for (int i = 0; i < rows; ++i)
    if (qp.ci0[i] + box_max_[i] < -1e-6 * (box_scale_[i] + std::abs(qp.ci0[i]))) return true;
  return false;
}

bool Controller::tracking_unreachable() noexcept {
  const VectorX& rhs = projection_.rhs();
  ranges_over_torque_box(projection_.actuation());
  for (Eigen::Index i = 0; i < rhs.size(); ++i) {
    const double tol = 1e-6 * (box_scale_[i] + std::abs(rhs[i]));
    if (rhs[i] > box_max_[i] + tol || rhs[i] < box_min_[i] - tol) return true;
  }
  return false;
}

bool Controller::kept_certificate_proves_empty() noexcept {
  // The contact rows of (26) are P lambda(tau) - N_L on the reactions lambda = B1 tau + B2 of (15), P each foot's
  // n_i^T and friction rows. So C^T u = B1^T w and u^T c = w^T B2 - u^T N_L with w = P^T u: two solves, where
  // posing the rows forms B1. V >= 0 fails the check whatever its threshold, and so the tick that follows a
  // RELAXED one back into the feasible set poses nothing; the threshold needs the rows' entries.
  if (!factors_valid_) return false;
  const int d = stance_.dim(), per = friction_rows_per_foot(d, settings_.friction_facets);
  const Eigen::Index ld = friction_G_.rows();  // column-major: a row's d entries are ld apart
  const VectorX& u = certificate_.inequality_weights();
  double u_dot_c = 0.0;
  for (int i = 0; i < stance_.size(); ++i) {
    double* w = certificate_w_.data() + d * i;
    const double* n = stance_.feet()[i].normal.data();
    for (int c = 0; c < d; ++c) w[c] = u[i] * n[c];
    for (int k = 0; k < per; ++k) {
      const double uk = u[n_normal_ + per * i + k];
      const double* g = friction_G_.data() + per * i + k;
      for (int c = 0; c < d; ++c) w[c] += uk * g[c * ld];
    }
    u_dot_c -= u[i] * n_min_qp_[i];
  }
  u_dot_c += reaction_map_adjoint(*model_, cd_, certificate_w_, certificate_Ct_u_);
  const MatrixX& B = projection_.actuation();
  const VectorX& r = projection_.rhs();
  if (!(certificate_.value_from_combined(B, r, certificate_Ct_u_, u_dot_c, tau_min_, tau_max_) < 0.0)) return false;
  pose_qp();  // the relaxed QP needs (26)'s rows whatever the threshold says
  const int rows = n_normal_ + n_friction_;
  return qp_posed_ &&
         certificate_.value_clears_threshold(B, r, qp_.CI.topRows(rows), qp_.ci0.head(rows), tau_min_, tau_max_, 1e-6);
}

bool Controller::solve_relaxed_qp(ControllerDiagnostics& dg, bool certify) noexcept {
  // Relaxed: B^ tau - sigma = rhs, with the contact and torque rows unchanged. sigma = K eps, eps the acceleration
  // error in null(A) and K = C^T M C, and the slack is priced as w eps^T K eps (Gauss's least constraint): the
  // error goes where it moves the least inertia. Priced as w |sigma|^2 instead, a torque-sized error on a light arm
  // or leg is a large acceleration, and when the plane's push outgrows the friction the legs and arm took the
  // error and the stance was lost. With K = L L^T and sigma = L eta, |eta|^2 = eps^T K eps, and the Hessian stays
  // diagonal.
  const int na = model_->na();
  last_relaxed_ = true;  // last_qp() reports the relaxed QP, solved or not
  // Once a tick: only the inequalities differ between its relaxed solves. Posed before the certificate below
  // answers, so that last_qp() reports this tick's relaxed QP either way.
  if (!relaxed_equalities_posed_) {
    projection_.null_space_inertia(cd_.M_factor, data_.M, null_space_inertia_);
    if (!null_space_inertia_llt_.compute(null_space_inertia_)) return false;
    // B^ tau - L eta = rhs: the rows as they are, and L's lower triangle beside them (its upper one stays zero).
    const MatrixX& factor = null_space_inertia_llt_.matrixLLT();
    qp_relaxed_.CE.leftCols(na) = projection_.actuation();
    for (int j = 0; j < dof_; ++j)
      for (int i = j; i < dof_; ++i) qp_relaxed_.CE(i, na + j) = -factor(i, j);
    qp_relaxed_.ce0 = -projection_.rhs();
    relaxed_equalities_posed_ = true;
  }
  qp_relaxed_.CI.topRows(n_normal_ + n_friction_).leftCols(na) = qp_.CI.topRows(n_normal_ + n_friction_);
  qp_relaxed_.ci0.head(n_normal_ + n_friction_) = qp_.ci0.head(n_normal_ + n_friction_);
  if (certify && contact_rows_unreachable(qp_relaxed_)) {
    dg.certified_infeasible = true;
    return false;
  }
  const QPStatus st = solver_relaxed_->solve(qp_relaxed_, x_relaxed_);
  dg.qp_iterations += solver_relaxed_->iterations();
  relaxed_.warm_started = solver_relaxed_->warm_started();
  relaxed_.active_set_size = solver_relaxed_->active_set_size();
  if (st != QPStatus::Optimal || !all_finite(x_relaxed_) || !satisfies_inequalities(qp_relaxed_, x_relaxed_))
    return false;
  small_product_vector(projection_.actuation(), x_relaxed_.head(na), tracking_residual_);
  tracking_residual_ -= projection_.rhs();
  relaxed_.slack_norm = tracking_residual_.norm();
  relaxed_.active_families = families_of_active(*solver_relaxed_, dof_, &relaxed_.binding_family);
  return true;
}

Status Controller::stage_qp(ControllerOutput& out) noexcept {
  ControllerDiagnostics& dg = out.diagnostics;
  last_relaxed_ = false;
  // The certificate of the RELAXED tick just before is checked first; one from a few ticks back only once the
  // least-effort torque fails a row, so that a loop back inside the feasible set pays nothing for it.
  const bool from_last_tick = certificate_age_ == 1;
  const bool recent_certificate = certificate_age_ > 1;  // the age never passes certificate_memory
  if (certificate_age_ > 0) certificate_age_ = certificate_age_ < settings_.certificate_memory ? certificate_age_ + 1 : 0;
  if (settings_.mode == ControllerMode::Baseline) {
    last_failed_ = false;
    if (!projection_.min_norm(ones_na_, out.tau)) return Status::Failed;
    predict_forces(out.tau, out);
    return Status::Unconstrained;
  }
  bool exact_relaxed_solved = false;
  // The kept multipliers show (26) infeasible on this tick's rows too: straight to the relaxed QP.
  auto certified_by_multipliers = [&] {
    dg.certified_by_last_multipliers = true;
    return solve_relaxed(out, exact_relaxed_solved);
  };
  if (last_failed_ && still_failed(dg, exact_relaxed_solved)) return Status::Failed;
  last_failed_ = false;
  // The least-effort solution of the tracking equality alone, tau_p: (26)'s answer when no row binds there
  // (strictly convex, every multiplier zero). After a RELAXED tick the next is likely infeasible too, and the
  // certificates below answer without it; otherwise it comes first, because within the torque box it is itself a
  // point of the tracking rows there, and the box check over them (a pass over B^) cannot answer.
  // Of the two certificates, the one less likely to answer comes second: the torque box's pass over B^ is the
  // cheaper, and it is first unless the last tick's rows that bound hardest were contact rows, which it cannot
  // refuse (then the multipliers, which carry those rows, come first).
  bool have_tau_p = !from_last_tick && least_effort_candidate();
  const bool tau_p_in_box = have_tau_p && within_torque_box(x_);
  // A certificate from a few ticks back is tried before the box pass too once tau_p is outside the box (then tau_p
  // cannot be the answer), when contact rows bound that tick hardest: a loop at the edge of the feasible set.
  const bool multipliers_first =
      last_binding_contact_ && (from_last_tick || (recent_certificate && have_tau_p && !tau_p_in_box));
  bool certificate_tried = false;
  auto certificate_proves_empty = [&] {
    certificate_tried = true;
    return kept_certificate_proves_empty();
  };
  if (multipliers_first && certificate_proves_empty()) return certified_by_multipliers();
  if (!tau_p_in_box && tracking_unreachable()) {
    // (26) is infeasible whatever the contacts, so the relaxed QP answers with no candidate and no reduced QP.
    dg.certified_infeasible = true;
    pose_qp();
    return solve_relaxed(out, exact_relaxed_solved);
  }
  if (from_last_tick && !certificate_tried && certificate_proves_empty()) return certified_by_multipliers();
  if (from_last_tick) have_tau_p = least_effort_candidate();
  // tau_p's rows are checked on its reactions alone, without the maps; the torque rows first, which need none.
  bool have_reactions_p = false;
  if (have_tau_p && meets_torque_rows(x_, 0.0)) {
    contact_reactions(*model_, stance_, cd_, x_);
    have_reactions_p = true;
    if (meets_contact_rows(0.0)) {
      dg.active_set_size = dof_;
      out.tau = x_;
      out.normal_force = cd_.normal_force;
      out.tangential_force = cd_.tangential_force;
      return Status::Optimal;
    }
  }
  // A loop at the edge of the feasible set goes in and out of it: the certificate's two solves stand in for the
  // reduced QP's failing ones, the cold one among them.
  if (recent_certificate && !certificate_tried && certificate_proves_empty()) return certified_by_multipliers();
  QPStatus st = QPStatus::Error;
  bool checked = false;
  if (n_free_torque_ > 0 && have_tau_p) {
    // tau = tau_p + Z z: (26) becomes min |z|^2 over the contact and torque rows alone.
    tau_p_ = x_;
    if (!have_reactions_p) contact_reactions(*model_, stance_, cd_, x_);  // lambda_p, for reduce_rows()
    projection_.equality_null_space(weight_inv_, Z_);
    reduce_rows();
    if (all_finite(qp_reduced_.CI) && all_finite(qp_reduced_.ci0)) {
      st = solver_->solve(qp_reduced_, z_);
      x_ = tau_p_;
      small_product_vector(Z_, z_, x_, ProductInto::Add);
      // The solver's answer is checked, not trusted: with extreme inputs its arithmetic loses the rows.
      small_product_vector(dlambda_, z_, cd_.lambda, ProductInto::Add);
      split_contact_forces(stance_, cd_.lambda, cd_.normal_force, cd_.tangential_force);
      checked = st == QPStatus::Optimal && all_finite(x_) && meets_rows(x_, 1e-7);
    }
    dg.active_set_size = solver_->active_set_size() + dof_;
  } else if (n_free_torque_ <= 0) {
    pose_qp();
    st = solver_->solve(qp_, x_);
    checked = st == QPStatus::Optimal && all_finite(x_) && satisfies_inequalities(qp_, x_);
    if (checked) contact_reactions(*model_, stance_, cd_, x_);
    dg.active_set_size = solver_->active_set_size();
  }
  dg.qp_iterations += solver_->iterations();
  dg.warm_started = solver_->warm_started();
  if (checked) {
    out.tau = x_;
    dg.active_families = families_of_active(*solver_, n_free_torque_ > 0 ? 0 : dof_, nullptr);
    out.normal_force = cd_.normal_force;
    out.tangential_force = cd_.tangential_force;
    return Status::Optimal;
  }
  pose_qp();
  return solve_relaxed(out, exact_relaxed_solved);
}

}  // namespace legstiff
