// The final-configuration NLP (27) that both planner backends solve: variables, bounds, objective, constraints
// and their derivatives. Private to legstiff::planning.
#pragma once

#include <algorithm>
#include <limits>
#include <string>
#include <vector>

#include "legstiff/center_of_mass.hpp"
#include "legstiff/constrained_dynamics.hpp"
#include "legstiff/dynamics.hpp"
#include "legstiff/error.hpp"
#include "legstiff/friction_cone.hpp"
#include "legstiff/planner.hpp"
#include "legstiff/support_polygon.hpp"

namespace legstiff::planning_detail {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kFdStep = 1e-6;

// Scales each of the model's unit-norm blocks of q to unit norm; a zero block is left as it is (the norm constraint
// keeps the solver off it), where legstiff::normalize would throw.
inline void normalize_unit_blocks(const Model& model, double* q) {
  for (const UnitNormBlock& u : model.unit_norm_blocks()) {
    Eigen::Map<VectorX> x(q + u.begin, u.size);
    const double n = x.norm();
    if (n > 0.0) x /= n;
  }
}

// The evaluator both backends share. x = [q (nq), tau (na), lambda (d*s)].
class Problem {
 public:
  struct Family {
    std::string name;
    int begin, size;
  };

  Problem(const Model& model, const Stance& stance, const CompliantPlane* plane, int ee, int ori_frame,
          const PlannerTarget& target, const VectorX& q_init, const PlannerSettings& s)
      : model_(model), stance_(stance), plane_(plane), ee_(ee), ori_(ori_frame), target_(target), settings_(s),
        data_(model) {
    nq_ = model.nq();
    nv_ = model.nv();
    na_ = model.na();
    d_ = stance.dim();
    ns_ = stance.size();
    m_ = stance.rows();
    nx_ = nq_ + na_ + m_;
    const auto per_foot = [&](const VectorX& given, double fallback) {
      return given.size() ? given : VectorX(VectorX::Constant(ns_, fallback));
    };
    n_min_ = per_foot(s.min_normal_force_foot, s.min_normal_force);
    zeta_ = per_foot(s.friction_ratio_foot, s.friction_ratio);
    W_ = s.torque_weight.size() ? s.torque_weight : VectorX(VectorX::Ones(na_));
    q_ref_ = s.posture_reference.size() ? s.posture_reference : q_init;
    per_ = friction_rows_per_foot(d_, s.friction_facets);
    G_.setZero(per_ * ns_, d_);
    for (int i = 0; i < ns_; ++i) friction_cone_rows(stance.feet()[i], d_, zeta_[i], s.friction_facets, G_.middleRows(per_ * i, per_));
    if (s.static_stability) support_ = support_polygon(model, stance, s.stability_margin);

    const int ee_rows = end_effector_rows();
    int row = 0;
    auto add = [&](const std::string& name, int size, double lo, double hi) {
      families_.push_back({name, row, size});
      lo_.conservativeResize(row + size);
      hi_.conservativeResize(row + size);
      lo_.segment(row, size).setConstant(lo);
      hi_.segment(row, size).setConstant(hi);
      row += size;
    };
    add("equilibrium", nv_, 0.0, 0.0);
    add("foot_closure", m_, 0.0, 0.0);
    add("end_effector_position", ee_rows, 0.0, 0.0);
    if (target.orientation) add("end_effector_orientation", 3, 0.0, 0.0);
    if (model.floating_base() == FloatingBase::Spatial) add("quaternion_norm", 1, 0.0, 0.0);
    const int n_continuous = static_cast<int>(
        std::count_if(model.unit_norm_blocks().begin(), model.unit_norm_blocks().end(),
                      [](const UnitNormBlock& u) { return u.kind == UnitNormKind::CosSin; }));
    if (n_continuous > 0) add("continuous_joint_norm", n_continuous, 0.0, 0.0);
    n_equalities_ = row;
    add("normal_force", ns_, 0.0, kInf);
    add("friction", per_ * ns_, 0.0, kInf);
    if (support_.normals.rows()) add("static_stability", static_cast<int>(support_.normals.rows()), 0.0, kInf);
    nc_ = row;

    xlo_.setConstant(nx_, -kInf);
    xhi_.setConstant(nx_, kInf);
    xlo_.head(nq_) = s.q_min.size() ? s.q_min : model.lower_position_limit();
    xhi_.head(nq_) = s.q_max.size() ? s.q_max : model.upper_position_limit();
    // Unit-norm coordinates (a quaternion, a continuous joint's cos and sin) are bounded just beyond the sphere.
    for (const UnitNormBlock& u : model_.unit_norm_blocks()) {
      xlo_.segment(u.begin, u.size).setConstant(-1.01);
      xhi_.segment(u.begin, u.size).setConstant(1.01);
    }
    const VectorX effort = model.effort_limit().tail(na_);
    xlo_.segment(nq_, na_) = s.tau_min.size() ? s.tau_min : VectorX(-effort);
    xhi_.segment(nq_, na_) = s.tau_max.size() ? s.tau_max : effort;

    qn_.setZero(nq_);
    gen_.setZero(nv_);
    gp_.setZero(nv_);
    gm_.setZero(nv_);
    T_.setZero(nv_, nq_);
    qwork_.setZero(nq_);
  }

  int nx() const { return nx_; }
  int nc() const { return nc_; }
  int n_equalities() const { return n_equalities_; }
  const VectorX& lo() const { return lo_; }
  const VectorX& hi() const { return hi_; }
  const VectorX& xlo() const { return xlo_; }
  const VectorX& xhi() const { return xhi_; }
  const std::vector<Family>& families() const { return families_; }

  double objective(const double* x) const {
    const Eigen::Map<const VectorX> tau(x + nq_, na_);
    double f = tau.dot(W_.cwiseProduct(tau));
    if (settings_.posture_weight > 0.0)
      f += settings_.posture_weight * (Eigen::Map<const VectorX>(x, nq_) - q_ref_).squaredNorm();
    return f;
  }

  void gradient(const double* x, double* g) const {
    Eigen::Map<VectorX> grad(g, nx_);
    grad.setZero();
    const Eigen::Map<const VectorX> tau(x + nq_, na_);
    grad.segment(nq_, na_) = 2.0 * W_.cwiseProduct(tau);
    if (settings_.posture_weight > 0.0)
      grad.head(nq_) = 2.0 * settings_.posture_weight * (Eigen::Map<const VectorX>(x, nq_) - q_ref_);
  }

  void constraints(const double* x, double* c_out) {
    Eigen::Map<VectorX> c(c_out, nc_);
    const Eigen::Map<const VectorX> tau(x + nq_, na_), lambda(x + nq_ + na_, m_);
    generalized_force(x, lambda, gen_);  // also leaves the kinematics of q in data_
    c.head(nv_) = gen_;
    c.segment(nv_ - na_, na_) += tau;
    int row = nv_;
    for (int i = 0; i < ns_; ++i) {
      const StanceFoot& foot = stance_.feet()[i];
      c.segment(row + d_ * i, d_) = (data_.oMf[foot.frame].p - foot.anchor).head(d_);
    }
    row += m_;
    const int ee_rows = end_effector_rows();
    c.segment(row, ee_rows) = (get_frame_placement(model_, data_, ee_).p - target_.position).head(ee_rows);
    row += ee_rows;
    if (target_.orientation) {
      c.segment<3>(row) = log3(target_.orientation->transpose() * get_frame_placement(model_, data_, ori_).R);
      row += 3;
    }
    for (const UnitNormBlock& u : model_.unit_norm_blocks())
      c[row++] = Eigen::Map<const VectorX>(x + u.begin, u.size).squaredNorm() - 1.0;
    for (int i = 0; i < ns_; ++i) {
      c[row + i] = stance_.feet()[i].normal.head(d_).dot(lambda.segment(d_ * i, d_)) - n_min_[i];
    }
    row += ns_;
    for (int i = 0; i < ns_; ++i) c.segment(row + per_ * i, per_) = G_.middleRows(per_ * i, per_) * lambda.segment(d_ * i, d_);
    row += per_ * ns_;
    if (support_.normals.rows()) {
      const Vector3 com = center_of_mass_now();
      c.segment(row, support_.normals.rows()) = support_.offsets - support_.normals * com;
    }
  }

  // Dense Jacobian of constraints() (nc x nx).
  void jacobian(const double* x, MatrixX& J) {
    J.setZero(nc_, nx_);
    const Eigen::Map<const VectorX> lambda(x + nq_ + na_, m_);
    // Equilibrium: d/dq by central differences of the analytic generalised force; tau and lambda exactly.
    qwork_ = Eigen::Map<const VectorX>(x, nq_);
    std::vector<double> xp(x, x + nx_);
    for (int k = 0; k < nq_; ++k) {
      xp[k] = x[k] + kFdStep;
      generalized_force(xp.data(), lambda, gp_);
      xp[k] = x[k] - kFdStep;
      generalized_force(xp.data(), lambda, gm_);
      xp[k] = x[k];
      J.block(0, k, nv_, 1) = (gp_ - gm_) / (2.0 * kFdStep);
    }
    J.block(nv_ - na_, nq_, na_, na_).setIdentity();
    // Analytic first-order terms at q.
    generalized_force(x, lambda, gen_);
    tangent_map();
    MatrixX A(m_, nv_);
    for (int i = 0; i < ns_; ++i)
      A.middleRows(d_ * i, d_) = get_frame_jacobian(model_, data_, stance_.feet()[i].frame).topRows(d_);
    J.block(0, nq_ + na_, nv_, m_) = A.transpose();
    int row = nv_;
    J.block(row, 0, m_, nq_) = A * T_;
    row += m_;
    const int ee_rows = end_effector_rows();
    J.block(row, 0, ee_rows, nq_) = get_frame_jacobian(model_, data_, ee_).topRows(ee_rows) * T_;
    row += ee_rows;
    if (target_.orientation) {
      const Vector3 e = log3(target_.orientation->transpose() * get_frame_placement(model_, data_, ori_).R);
      J.block(row, 0, 3, nq_) =
          right_jacobian_inverse(e) * get_frame_jacobian(model_, data_, ori_, ReferenceFrame::Local).bottomRows<3>() * T_;
      row += 3;
    }
    for (const UnitNormBlock& u : model_.unit_norm_blocks()) {
      J.block(row, u.begin, 1, u.size) = 2.0 * Eigen::Map<const VectorX>(x + u.begin, u.size).transpose();
      ++row;
    }
    for (int i = 0; i < ns_; ++i) J.block(row + i, nq_ + na_ + d_ * i, 1, d_) = stance_.feet()[i].normal.head(d_).transpose();
    row += ns_;
    for (int i = 0; i < ns_; ++i) J.block(row + per_ * i, nq_ + na_ + d_ * i, per_, d_) = G_.middleRows(per_ * i, per_);
    row += per_ * ns_;
    if (support_.normals.rows()) {
      detail::composite_inertia_pass(model_, data_);
      detail::com_pass(model_, data_);
      J.block(row, 0, support_.normals.rows(), nq_) = -(support_.normals * data_.Jcom) * T_;
    }
  }

  // Centre of mass at the q of the last generalized_force() call.
  Vector3 center_of_mass_now() const {
    Vector3 c = Vector3::Zero();
    for (int i = 0; i < model_.nbodies(); ++i) {
      const Inertia& I = model_.bodies()[i].inertia;
      c += I.mass * (data_.oMi[i].R * I.com + data_.oMi[i].p);
    }
    return model_.total_mass() > 0.0 ? Vector3(c / model_.total_mass()) : c;
  }

  // A^T lambda - h_k(q, 0) at the q held in x (kinematics left in data_).
  void generalized_force(const double* x, const Eigen::Map<const VectorX>& lambda, VectorX& out) {
    qn_ = Eigen::Map<const VectorX>(x, nq_);
    normalize_unit_blocks(model_, qn_.data());
    detail::kinematics_pass(model_, data_, qn_.data(), nullptr, nullptr);
    detail::joint_jacobians_pass(model_, data_);
    detail::rnea_pass(model_, data_, false, data_.g);
    out = -data_.g;
    for (int i = 0; i < ns_; ++i) {
      const StanceFoot& foot = stance_.feet()[i];
      out.noalias() += get_frame_jacobian(model_, data_, foot.frame).topRows(d_).transpose() * lambda.segment(d_ * i, d_);
    }
    if (plane_) {
      const Vector3 r = get_frame_placement(model_, data_, plane_->frame()).p;
      const double s = plane_->penetration(r);
      if (s < 0.0)
        out.noalias() -= (plane_->stiffness() * s) *
                         (get_frame_jacobian(model_, data_, plane_->frame()).topRows<3>().transpose() * plane_->normal());
    }
  }

 private:
  // The end-effector target's position rows: the stance's dimension (2 in the plane).
  int end_effector_rows() const { return d_; }
  // dv/dq at qn_: identity but for the free-flyer's quaternion (with its normalisation) and local linear velocity,
  // and a continuous joint's angle, d atan2(s, c) = (-s dc + c ds) / (c^2 + s^2) of its raw (cos, sin).
  void tangent_map() {
    T_.setZero();
    for (int i = 1; i < model_.nbodies(); ++i) {
      const Body& b = model_.bodies()[i];
      if (b.joint_type == JointType::Continuous) {
        const double c = qwork_[b.idx_q], s = qwork_[b.idx_q + 1], n2 = c * c + s * s;
        T_(b.idx_v, b.idx_q) = -s / n2;
        T_(b.idx_v, b.idx_q + 1) = c / n2;
      } else {
        T_(b.idx_v, b.idx_q) = 1.0;
      }
    }
    if (model_.floating_base() == FloatingBase::Planar) T_.topLeftCorner<3, 3>().setIdentity();
    if (model_.floating_base() != FloatingBase::Spatial) return;
    const Eigen::Vector4d raw(qwork_.segment<4>(3));
    const double n = raw.norm();
    const Eigen::Vector4d u = raw / n;
    const Eigen::Quaterniond quat(u[3], u[0], u[1], u[2]);
    T_.topLeftCorner<3, 3>() = quat.toRotationMatrix().transpose();
    Eigen::Matrix<double, 3, 4> Gq;
    const Vector3 vv = u.head<3>();
    Gq.leftCols<3>() = 2.0 * (u[3] * Matrix3::Identity() - skew(vv));
    Gq.col(3) = -2.0 * vv;
    T_.block<3, 4>(3, 3) = Gq * (Eigen::Matrix4d::Identity() - u * u.transpose()) / n;
  }

  const Model& model_;
  const Stance& stance_;
  const CompliantPlane* plane_;
  int ee_, ori_;
  PlannerTarget target_;
  PlannerSettings settings_;
  Data data_;
  int nq_, nv_, na_, d_, ns_, m_, nx_, nc_ = 0, n_equalities_ = 0, per_ = 2;
  VectorX n_min_, zeta_, W_, q_ref_;
  MatrixX G_;
  SupportPolygon support_;  // static stability: a^T c <= b for the centre of mass c
  std::vector<Family> families_;
  VectorX lo_, hi_, xlo_, xhi_;
  VectorX qn_, gen_, gp_, gm_, qwork_;
  MatrixX T_;
};

// What a backend reports back; the planner assesses the point itself.
struct BackendOutcome {
  bool converged = false;   // the backend's own convergence test held
  bool hit_limit = false;   // it stopped on its iteration, evaluation or time limit
  int iterations = 0;
  std::string message;
};

// Each runs from x and leaves its last point in x; cost_history gets the objective per iteration.
BackendOutcome solve_with_ipopt(Problem& p, VectorX& x, const PlannerSettings& s, std::vector<double>& cost_history);
BackendOutcome solve_with_nlopt(Problem& p, VectorX& x, const PlannerSettings& s, std::vector<double>& cost_history);

}  // namespace legstiff::planning_detail
