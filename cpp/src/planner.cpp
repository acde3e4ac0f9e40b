#include "legstiff/planner.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>

#include <Eigen/QR>
#include <IpIpoptApplication.hpp>
#include <IpTNLP.hpp>
#include <nlopt.hpp>

#include "legstiff/center_of_mass.hpp"
#include "legstiff/constrained_dynamics.hpp"
#include "legstiff/dynamics.hpp"
#include "legstiff/error.hpp"
#include "legstiff/friction_cone.hpp"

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

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kFdStep = 1e-6;

Vector3 log3(const Matrix3& R) {
  const Eigen::AngleAxisd aa(R);
  return aa.angle() * aa.axis();
}

// d log3(R) = Jr^-1(phi) w_local.
Matrix3 right_jacobian_inverse(const Vector3& phi) {
  const double t = phi.norm();
  const Matrix3 P = skew(phi);
  const double c = t < 1e-6 ? 1.0 / 12.0 : 1.0 / (t * t) - (1.0 + std::cos(t)) / (2.0 * t * std::sin(t));
  return Matrix3::Identity() + 0.5 * P + c * P * P;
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
    if (s.static_stability) build_support(s.stability_margin);

    const int dee = d_ == 2 ? 2 : 3;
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
    add("end_effector_position", dee, 0.0, 0.0);
    if (target.orientation) add("end_effector_orientation", 3, 0.0, 0.0);
    if (model.floating_base() == FloatingBase::Spatial) add("quaternion_norm", 1, 0.0, 0.0);
    n_equalities_ = row;
    add("normal_force", ns_, 0.0, kInf);
    add("friction", per_ * ns_, 0.0, kInf);
    if (stab_a_.rows()) add("static_stability", static_cast<int>(stab_a_.rows()), 0.0, kInf);
    nc_ = row;

    xlo_.setConstant(nx_, -kInf);
    xhi_.setConstant(nx_, kInf);
    xlo_.head(nq_) = s.q_min.size() ? s.q_min : model.lower_position_limit();
    xhi_.head(nq_) = s.q_max.size() ? s.q_max : model.upper_position_limit();
    if (model.floating_base() == FloatingBase::Spatial) {
      xlo_.segment<4>(3).setConstant(-1.01);
      xhi_.segment<4>(3).setConstant(1.01);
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
    const int dee = d_ == 2 ? 2 : 3;
    c.segment(row, dee) = (get_frame_placement(model_, data_, ee_).p - target_.position).head(dee);
    row += dee;
    if (target_.orientation) {
      c.segment<3>(row) = log3(target_.orientation->transpose() * get_frame_placement(model_, data_, ori_).R);
      row += 3;
    }
    if (model_.floating_base() == FloatingBase::Spatial) c[row++] = Eigen::Map<const VectorX>(x + 3, 4).squaredNorm() - 1.0;
    for (int i = 0; i < ns_; ++i) {
      c[row + i] = stance_.feet()[i].normal.head(d_).dot(lambda.segment(d_ * i, d_)) - n_min_[i];
    }
    row += ns_;
    for (int i = 0; i < ns_; ++i) c.segment(row + per_ * i, per_) = G_.middleRows(per_ * i, per_) * lambda.segment(d_ * i, d_);
    row += per_ * ns_;
    if (stab_a_.rows()) {
      const Vector3 com = center_of_mass_now();
      c.segment(row, stab_a_.rows()) = stab_b_ - stab_a_ * com;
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
    const int dee = d_ == 2 ? 2 : 3;
    J.block(row, 0, dee, nq_) = get_frame_jacobian(model_, data_, ee_).topRows(dee) * T_;
    row += dee;
    if (target_.orientation) {
      const Vector3 e = log3(target_.orientation->transpose() * get_frame_placement(model_, data_, ori_).R);
      J.block(row, 0, 3, nq_) =
          right_jacobian_inverse(e) * get_frame_jacobian(model_, data_, ori_, ReferenceFrame::Local).bottomRows<3>() * T_;
      row += 3;
    }
    if (model_.floating_base() == FloatingBase::Spatial) {
      J.block(row, 3, 1, 4) = 2.0 * Eigen::Map<const VectorX>(x + 3, 4).transpose();
      ++row;
    }
    for (int i = 0; i < ns_; ++i) J.block(row + i, nq_ + na_ + d_ * i, 1, d_) = stance_.feet()[i].normal.head(d_).transpose();
    row += ns_;
    for (int i = 0; i < ns_; ++i) J.block(row + per_ * i, nq_ + na_ + d_ * i, per_, d_) = G_.middleRows(per_ * i, per_);
    row += per_ * ns_;
    if (stab_a_.rows()) {
      detail::composite_inertia_pass(model_, data_);
      detail::com_pass(model_, data_);
      J.block(row, 0, stab_a_.rows(), nq_) = -(stab_a_ * data_.Jcom) * T_;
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
    if (model_.floating_base() == FloatingBase::Spatial) {
      const double n = qn_.segment<4>(3).norm();
      if (n > 0.0) qn_.segment<4>(3) /= n;
    }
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
  // dv/dq at qn_: identity but for the free-flyer's quaternion (with its normalisation) and local linear velocity.
  void tangent_map() {
    T_.setZero();
    const int off_q = model_.root_nq(), off_v = model_.root_nv();
    T_.block(off_v, off_q, nv_ - off_v, nq_ - off_q).setIdentity();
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

  void build_support(double margin) {
    const Vector3 g = model_.gravity().norm() > 0 ? Vector3(model_.gravity().normalized()) : Vector3(-default_up(model_));
    if (d_ == 2) {
      const Vector3 e1(-g.y(), g.x(), 0.0);
      double lo = kInf, hi = -kInf;
      for (const auto& f : stance_.feet()) {
        lo = std::min(lo, e1.dot(f.anchor));
        hi = std::max(hi, e1.dot(f.anchor));
      }
      stab_a_.resize(2, 3);
      stab_a_.row(0) = e1.transpose();
      stab_a_.row(1) = -e1.transpose();
      stab_b_.resize(2);
      stab_b_ << hi - margin, -lo - margin;
      return;
    }
    // Convex hull of the anchors projected on the ground plane (Andrew's monotone chain).
    Eigen::Index k;
    g.cwiseAbs().minCoeff(&k);
    const Vector3 e1 = g.cross(Vector3::Unit(k)).normalized(), e2 = g.cross(e1);
    std::vector<Eigen::Vector2d> p;
    for (const auto& f : stance_.feet()) p.emplace_back(e1.dot(f.anchor), e2.dot(f.anchor));
    std::sort(p.begin(), p.end(), [](const auto& a, const auto& b) { return a.x() < b.x() || (a.x() == b.x() && a.y() < b.y()); });
    auto cross = [](const Eigen::Vector2d& o, const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
      return (a - o).x() * (b - o).y() - (a - o).y() * (b - o).x();
    };
    std::vector<Eigen::Vector2d> hull(2 * p.size());
    std::size_t h = 0;
    for (std::size_t i = 0; i < p.size(); ++i) {
      while (h >= 2 && cross(hull[h - 2], hull[h - 1], p[i]) <= 1e-12) --h;
      hull[h++] = p[i];
    }
    for (std::size_t i = p.size() - 1, t = h + 1; i-- > 0;) {
      while (h >= t && cross(hull[h - 2], hull[h - 1], p[i]) <= 1e-12) --h;
      hull[h++] = p[i];
    }
    hull.resize(h > 0 ? h - 1 : 0);
    if (hull.size() < 3)
      throw Error("static stability needs at least three feet that are not collinear; set static_stability = false");
    // The hull runs counter-clockwise in (e1, e2); the outward normal of edge a -> b is (dy, -dx).
    stab_a_.resize(static_cast<int>(hull.size()), 3);
    stab_b_.resize(static_cast<int>(hull.size()));
    for (std::size_t i = 0; i < hull.size(); ++i) {
      const Eigen::Vector2d a = hull[i], b = hull[(i + 1) % hull.size()];
      Eigen::Vector2d nrm(b.y() - a.y(), a.x() - b.x());
      nrm.normalize();
      stab_a_.row(i) = (nrm.x() * e1 + nrm.y() * e2).transpose();
      stab_b_[i] = nrm.dot(a) - margin;
    }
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
  MatrixX stab_a_;
  VectorX stab_b_;
  std::vector<Family> families_;
  VectorX lo_, hi_, xlo_, xhi_;
  VectorX qn_, gen_, gp_, gm_, qwork_;
  MatrixX T_;
};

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

class IpoptProblem : public Ipopt::TNLP {
 public:
  IpoptProblem(Problem& p, VectorX& x, std::vector<double>& history) : p_(p), x_(x), history_(history) {}

  bool get_nlp_info(Ipopt::Index& n, Ipopt::Index& m, Ipopt::Index& nnz_jac, Ipopt::Index& nnz_h,
                    IndexStyleEnum& style) override {
    n = p_.nx();
    m = p_.nc();
    nnz_jac = n * m;
    nnz_h = 0;
    style = C_STYLE;
    return true;
  }
  bool get_bounds_info(Ipopt::Index n, Ipopt::Number* xl, Ipopt::Number* xu, Ipopt::Index m, Ipopt::Number* gl,
                       Ipopt::Number* gu) override {
    const double big = 1e19;  // Ipopt's "no bound"
    for (int i = 0; i < n; ++i) {
      xl[i] = std::isfinite(p_.xlo()[i]) ? p_.xlo()[i] : -big;
      xu[i] = std::isfinite(p_.xhi()[i]) ? p_.xhi()[i] : big;
    }
    for (int i = 0; i < m; ++i) {
      gl[i] = std::isfinite(p_.lo()[i]) ? p_.lo()[i] : -big;
      gu[i] = std::isfinite(p_.hi()[i]) ? p_.hi()[i] : big;
    }
    return true;
  }
  bool get_starting_point(Ipopt::Index n, bool, Ipopt::Number* x, bool, Ipopt::Number*, Ipopt::Number*,
                          Ipopt::Index, bool, Ipopt::Number*) override {
    for (int i = 0; i < n; ++i) x[i] = x_[i];
    return true;
  }
  bool eval_f(Ipopt::Index, const Ipopt::Number* x, bool, Ipopt::Number& f) override {
    f = p_.objective(x);
    return true;
  }
  bool eval_grad_f(Ipopt::Index, const Ipopt::Number* x, bool, Ipopt::Number* g) override {
    p_.gradient(x, g);
    return true;
  }
  bool eval_g(Ipopt::Index, const Ipopt::Number* x, bool, Ipopt::Index, Ipopt::Number* g) override {
    p_.constraints(x, g);
    return true;
  }
  bool eval_jac_g(Ipopt::Index n, const Ipopt::Number* x, bool, Ipopt::Index m, Ipopt::Index, Ipopt::Index* iRow,
                  Ipopt::Index* jCol, Ipopt::Number* values) override {
    if (!values) {
      int k = 0;
      for (int i = 0; i < m; ++i)
        for (int j = 0; j < n; ++j) iRow[k] = i, jCol[k] = j, ++k;
      return true;
    }
    p_.jacobian(x, J_);
    int k = 0;
    for (int i = 0; i < m; ++i)
      for (int j = 0; j < n; ++j) values[k++] = J_(i, j);
    return true;
  }
  bool intermediate_callback(Ipopt::AlgorithmMode, Ipopt::Index, Ipopt::Number obj, Ipopt::Number, Ipopt::Number,
                             Ipopt::Number, Ipopt::Number, Ipopt::Number, Ipopt::Number, Ipopt::Number, Ipopt::Index,
                             const Ipopt::IpoptData*, Ipopt::IpoptCalculatedQuantities*) override {
    history_.push_back(obj);
    return true;
  }
  void finalize_solution(Ipopt::SolverReturn, Ipopt::Index n, const Ipopt::Number* x, const Ipopt::Number*,
                         const Ipopt::Number*, Ipopt::Index, const Ipopt::Number*, const Ipopt::Number*, Ipopt::Number,
                         const Ipopt::IpoptData*, Ipopt::IpoptCalculatedQuantities*) override {
    for (int i = 0; i < n; ++i) x_[i] = x[i];
  }

 private:
  Problem& p_;
  VectorX& x_;
  std::vector<double>& history_;
  MatrixX J_;
};

struct NloptContext {
  Problem* p;
  std::vector<double>* history;
  MatrixX J;
  VectorX c;
};

double nlopt_objective(unsigned n, const double* x, double* grad, void* data) {
  auto* ctx = static_cast<NloptContext*>(data);
  const double f = ctx->p->objective(x);
  if (grad) {
    ctx->p->gradient(x, grad);
    ctx->history->push_back(f);
  }
  (void)n;
  return f;
}

// Equalities c = lo (as c - lo = 0) and inequalities lo <= c (as lo - c <= 0) from the shared layout.
void nlopt_constraints(unsigned m, double* result, unsigned n, const double* x, double* grad, void* data, bool eq) {
  auto* ctx = static_cast<NloptContext*>(data);
  Problem& p = *ctx->p;
  ctx->c.resize(p.nc());
  p.constraints(x, ctx->c.data());
  const int begin = eq ? 0 : p.n_equalities();
  for (unsigned i = 0; i < m; ++i) result[i] = eq ? ctx->c[begin + i] - p.lo()[begin + i] : p.lo()[begin + i] - ctx->c[begin + i];
  if (grad) {
    p.jacobian(x, ctx->J);
    for (unsigned i = 0; i < m; ++i)
      for (unsigned j = 0; j < n; ++j) grad[i * n + j] = (eq ? 1.0 : -1.0) * ctx->J(begin + i, j);
  }
}

void nlopt_eq(unsigned m, double* r, unsigned n, const double* x, double* g, void* d) { nlopt_constraints(m, r, n, x, g, d, true); }
void nlopt_in(unsigned m, double* r, unsigned n, const double* x, double* g, void* d) { nlopt_constraints(m, r, n, x, g, d, false); }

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
    if (qlo[i] > qhi[i]) throw Error("planner: joint limits have min > max at q[" + std::to_string(i) + "]");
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
    const VectorX y = K.completeOrthogonalDecomposition().solve(cd.h_k);
    x.segment(nq, na) = y.head(na).cwiseMax(tlo).cwiseMin(thi);
    x.tail(stance.rows()) = y.tail(stance.rows());
  }

  PlannerResult r;
  const auto t0 = std::chrono::steady_clock::now();
  bool backend_ok = false, hit_limit = false;
  if (s.backend == PlannerBackend::Ipopt) {
    Ipopt::SmartPtr<Ipopt::IpoptApplication> app = IpoptApplicationFactory();
    app->Options()->SetIntegerValue("print_level", 0);
    app->Options()->SetStringValue("sb", "yes");
    app->Options()->SetStringValue("hessian_approximation", "limited-memory");
    app->Options()->SetNumericValue("tol", s.tolerance);
    app->Options()->SetNumericValue("constr_viol_tol", 1e-10);
    app->Options()->SetNumericValue("acceptable_tol", 1e-8);
    app->Options()->SetNumericValue("acceptable_constr_viol_tol", 1e-10);
    app->Options()->SetIntegerValue("max_iter", s.max_iterations);
    app->Options()->SetStringValue("mu_strategy", "adaptive");
    app->Options()->SetNumericValue("bound_relax_factor", 0.0);
    if (app->Initialize() != Ipopt::Solve_Succeeded) throw Error("planner: Ipopt failed to initialise");
    Ipopt::SmartPtr<IpoptProblem> nlp = new IpoptProblem(p, x, r.cost_history);
    const Ipopt::ApplicationReturnStatus st = app->OptimizeTNLP(Ipopt::SmartPtr<Ipopt::TNLP>(GetRawPtr(nlp)));
    backend_ok = st == Ipopt::Solve_Succeeded || st == Ipopt::Solved_To_Acceptable_Level;
    hit_limit = st == Ipopt::Maximum_Iterations_Exceeded;
    r.iterations = static_cast<int>(r.cost_history.size()) - 1;
    switch (st) {
      case Ipopt::Solve_Succeeded: r.message = "ipopt: solve succeeded"; break;
      case Ipopt::Solved_To_Acceptable_Level: r.message = "ipopt: solved to acceptable level"; break;
      case Ipopt::Infeasible_Problem_Detected: r.message = "ipopt: infeasible problem detected"; break;
      case Ipopt::Maximum_Iterations_Exceeded: r.message = "ipopt: maximum iterations exceeded"; break;
      default: r.message = "ipopt: return status " + std::to_string(static_cast<int>(st)); break;
    }
  } else {
    nlopt::opt opt(nlopt::LD_SLSQP, static_cast<unsigned>(p.nx()));
    NloptContext ctx{&p, &r.cost_history, MatrixX(), VectorX()};
    std::vector<double> lb(p.nx()), ub(p.nx());
    for (int i = 0; i < p.nx(); ++i) lb[i] = p.xlo()[i], ub[i] = p.xhi()[i];
    opt.set_lower_bounds(lb);
    opt.set_upper_bounds(ub);
    opt.set_min_objective(nlopt_objective, &ctx);
    opt.add_equality_mconstraint(nlopt_eq, &ctx, std::vector<double>(p.n_equalities(), 1e-12));
    opt.add_inequality_mconstraint(nlopt_in, &ctx, std::vector<double>(p.nc() - p.n_equalities(), 1e-12));
    opt.set_ftol_rel(1e-14);
    opt.set_xtol_rel(1e-14);
    opt.set_maxeval(20 * s.max_iterations);
    std::vector<double> xv(x.data(), x.data() + x.size());
    double f = 0.0;
    try {
      const nlopt::result res = opt.optimize(xv, f);
      // Only a convergence test is a solution; the evaluation or time limit is not, whatever the residuals say.
      backend_ok = res == nlopt::SUCCESS || res == nlopt::FTOL_REACHED || res == nlopt::XTOL_REACHED;
      hit_limit = res == nlopt::MAXEVAL_REACHED || res == nlopt::MAXTIME_REACHED;
      r.message = "nlopt slsqp: result " + std::to_string(static_cast<int>(res));
    } catch (const nlopt::roundoff_limited&) {
      // SLSQP stopped on round-off before its tests held: not a certified optimum, so not SOLVED.
      r.message = "nlopt slsqp: roundoff limited";
    } catch (const std::exception& e) {
      r.message = std::string("nlopt slsqp: ") + e.what();
    }
    x = Eigen::Map<VectorX>(xv.data(), p.nx());
    r.iterations = static_cast<int>(r.cost_history.size());
  }
  r.solve_time = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();

  if (model.floating_base() == FloatingBase::Spatial) x.segment<4>(3).normalize();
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
  else if (backend_ok)
    r.status = PlannerStatus::Solved;
  else if (hit_limit)
    r.status = PlannerStatus::MaxIterations;
  else
    r.status = PlannerStatus::Failed;
  return r;
}

}  // namespace legstiff
