#include "legstiff/task_space_reference.hpp"

#include <cmath>

#include "legstiff/configuration.hpp"
#include "legstiff/error.hpp"

namespace legstiff {

namespace {

// Quintic rest-to-rest profile of x in [0, 1]: monotone, so a press along it never passes its final depth.
void quintic(double x, double& s, double& ds, double& dds) noexcept { PolynomialTrajectory::profile(TrajectoryKind::Quintic, x, s, ds, dds); }

}  // namespace

void PressSlidePath::sample(double t, Vector3& p, Vector3& dp, Vector3& ddp) const noexcept {
  const bool slides = slide.squaredNorm() > 0.0;
  const double t_press = slides ? press_end * duration : duration;
  double s, ds, dds;
  quintic(t / t_press, s, ds, dds);
  p = start + s * press;
  dp = (ds / t_press) * press;
  ddp = (dds / (t_press * t_press)) * press;
  if (!slides) return;
  const double t0 = slide_start * duration, t_slide = duration - t0;
  quintic((t - t0) / t_slide, s, ds, dds);
  p += s * slide;
  dp += (ds / t_slide) * slide;
  ddp += (dds / (t_slide * t_slide)) * slide;
}

TaskSpaceReference::TaskSpaceReference(const Model& model, const Stance& stance, const std::string& end_effector,
                                       const VectorX& q0, const VectorX& q_f, const Vector3& target,
                                       const Vector3& normal, const TaskSpaceReferenceSettings& s)
    : TaskSpaceReference(std::make_shared<const Model>(model), stance, end_effector, q0, q_f, target, normal, s) {}

TaskSpaceReference::TaskSpaceReference(ModelPtr model, const Stance& stance, const std::string& end_effector,
                                       const VectorX& q0, const VectorX& q_f, const Vector3& target,
                                       const Vector3& normal, const TaskSpaceReferenceSettings& s)
    : Reference(*require_model(model, "TaskSpaceReference")), model_(std::move(model)), stance_(stance), settings_(s),
      data_(*model_) {
  check_same_model(*model_, stance_.model_tag(), "the stance");
  check_configuration(*model_, q0, "q0");
  check_configuration(*model_, q_f, "q_f");
  if (!model_->has_frame(end_effector))
    throw Error("end-effector frame '" + end_effector + "' is not in model '" + model_->name() + "'");
  ee_ = model_->frame_id(end_effector);
  if (!target.allFinite()) throw Error("task-space reference: target is not finite");
  const Vector3 n = unit_direction(*model_, normal, "task-space reference: normal");
  if (!(s.duration > 0.0) || !std::isfinite(s.duration))
    throw Error("task-space reference: duration must be positive, got " + std::to_string(s.duration) + " s");
  if (!(s.press_end > 0.0 && s.press_end <= 1.0))
    throw Error("task-space reference: press_end must be in (0, 1], got " + std::to_string(s.press_end));
  if (!(s.slide_start >= 0.0 && s.slide_start < 1.0))
    throw Error("task-space reference: slide_start must be in [0, 1), got " + std::to_string(s.slide_start));
  if (!(s.time_step > 0.0) || s.time_step > s.duration)
    throw Error("task-space reference: time_step must be in (0, duration], got " + std::to_string(s.time_step));
  for (double g : {s.task_kp, s.task_kd, s.posture_kp, s.posture_kd})
    if (!(g >= 0.0) || !std::isfinite(g)) throw Error("task-space reference: gains must be finite and >= 0");

  const int nq = model_->nq(), nv = model_->nv(), m = stance_.rows(), d = stance_.dim();
  J_.setZero(m, nv);
  c_.setZero(m);
  dJv_.setZero(m);
  JJt_.setZero(m, m);
  JJt_llt_.compute(MatrixX::Identity(m, m));  // sizes it; LLT(size) would leave its info unset
  y_.setZero(m);
  step_.setZero(nv);
  dq_.setZero(nv);

  const int K = std::max(1, static_cast<int>(std::lround(s.duration / s.time_step)));
  h_ = s.duration / K;
  t_.resize(K + 1);
  Q_.setZero(nq, K + 1);
  V_.setZero(nv, K + 1);
  A_.setZero(nv, K + 1);

  VectorX q = q0, v = VectorX::Zero(nv), a = VectorX::Zero(nv);
  double drift = 0.0;
  project(q, v, a, &drift, nullptr, nullptr);
  if (drift > 1e-9)
    throw Error("task-space reference: q0 cannot be brought onto the stance (feet " + std::to_string(drift) +
                " m from their anchors)");
  forward_kinematics(*model_, data_, q);
  path_.start = get_frame_placement(*model_, data_, ee_).p;
  const Vector3 delta = target - path_.start;
  path_.press = n.dot(delta) * n;
  path_.slide = delta - path_.press;
  path_.duration = s.duration;
  path_.press_end = s.press_end;
  path_.slide_start = s.slide_start;
  const PolynomialTrajectory posture(model_, q, q_f, s.duration, TrajectoryKind::Quintic);

  const int rows = m + d;
  MatrixX E(rows, nv), EEt(rows, rows);
  VectorX b(rows), a_post(nv), q_ref(nq), v_ref(nv), a_ref(nv), e_q(nv), w(rows);
  Eigen::LLT<MatrixX> EEt_llt(rows);
  Vector3 pd, dpd, ddpd;
  for (int k = 0; k <= K; ++k) {
    const double t = k * h_;
    foot_terms(q, &v);
    E.topRows(m) = J_;
    b.head(m) = -dJv_;
    E.bottomRows(d) = get_frame_jacobian(*model_, data_, ee_).topRows(d);
    const Vector3 p = get_frame_placement(*model_, data_, ee_).p;
    const auto dJv_D = get_frame_bias_acceleration(*model_, data_, ee_).head(d);
    path_.sample(t, pd, dpd, ddpd);
    b.tail(d) = (ddpd - s.task_kp * (p - pd)).head(d) - dJv_D + s.task_kd * (dpd.head(d) - E.bottomRows(d) * v);
    posture.sample(t, q_ref, v_ref, a_ref);
    difference(*model_, q, q_ref, e_q);
    a_post = a_ref + s.posture_kd * (v_ref - v) + s.posture_kp * e_q;
    // Closest acceleration to the posture's that meets the stance and the path (a tiny damping keeps it defined
    // near a singular arm; the stance rows are then made exact below).
    EEt.noalias() = E * E.transpose();
    EEt.diagonal().array() += 1e-12 * std::max(1.0, EEt.diagonal().maxCoeff());
    EEt_llt.compute(EEt);
    w = b;
    w.noalias() -= E * a_post;
    EEt_llt.solveInPlace(w);
    a = a_post;
    a.noalias() += E.transpose() * w;
    double cv = 0.0, ca = 0.0;
    project(q, v, a, &drift, &cv, &ca);
    if (!q.allFinite() || !v.allFinite() || !a.allFinite())
      throw Error("task-space reference: the differential IK diverged at t = " + std::to_string(t) + " s");
    t_[k] = t;
    Q_.col(k) = q;
    V_.col(k) = v;
    A_.col(k) = a;
    max_drift_ = std::max(max_drift_, drift);
    max_closure_v_ = std::max(max_closure_v_, cv);
    max_closure_a_ = std::max(max_closure_a_, ca);
    forward_kinematics(*model_, data_, q);
    const Vector3 path_error = get_frame_placement(*model_, data_, ee_).p - pd;
    // Fixed-size heads: GCC 12 misreads a dynamic head of a 3-vector as out of bounds (-Warray-bounds).
    max_path_error_ = std::max(max_path_error_, d == 2 ? path_error.head<2>().norm() : path_error.norm());
    if (k == K) break;
    // Semi-implicit step, then back onto the stance.
    dq_ = h_ * v + (0.5 * h_ * h_) * a;
    detail::integrate_unchecked(*model_, q.data(), dq_.data(), q.data());
    v += h_ * a;
  }
}

void TaskSpaceReference::foot_terms(const VectorX& q, const VectorX* v) const noexcept {
  const int d = stance_.dim();
  detail::kinematics_pass(*model_, data_, q.data(), v ? v->data() : nullptr, nullptr);
  detail::joint_jacobians_pass(*model_, data_);
  for (int i = 0; i < stance_.size(); ++i) {
    const StanceFoot& f = stance_.feet()[i];
    J_.middleRows(d * i, d) = get_frame_jacobian(*model_, data_, f.frame).topRows(d);
    c_.segment(d * i, d) = (get_frame_placement(*model_, data_, f.frame).p - f.anchor).head(d);
    if (v) dJv_.segment(d * i, d) = get_frame_bias_acceleration(*model_, data_, f.frame).head(d);
  }
}

void TaskSpaceReference::project(VectorX& q, VectorX& v, VectorX& a, double* drift, double* cv,
                                 double* ca) const noexcept {
  // Closure by Gauss-Newton on the foot positions: q <- q (+) -J^T (J J^T)^-1 c.
  for (int it = 0;; ++it) {
    foot_terms(q, nullptr);
    JJt_.noalias() = J_ * J_.transpose();
    JJt_llt_.compute(JJt_);
    if (c_.cwiseAbs().maxCoeff() < 1e-14 || it == 5 || JJt_llt_.info() != Eigen::Success) break;
    y_ = c_;
    JJt_llt_.solveInPlace(y_);
    step_.noalias() = -J_.transpose() * y_;
    detail::integrate_unchecked(*model_, q.data(), step_.data(), q.data());
  }
  if (drift) *drift = c_.cwiseAbs().maxCoeff();
  // Least change of v and a that makes A v = 0 and A a + dA v = 0.
  y_.noalias() = J_ * v;
  JJt_llt_.solveInPlace(y_);
  v.noalias() -= J_.transpose() * y_;
  foot_terms(q, &v);
  y_ = dJv_;
  y_.noalias() += J_ * a;
  JJt_llt_.solveInPlace(y_);
  a.noalias() -= J_.transpose() * y_;
  if (cv) *cv = (J_ * v).norm();
  if (ca) *ca = (J_ * a + dJv_).norm();
}

void TaskSpaceReference::sample(double t, VectorX& q, VectorX& v, VectorX& a) const noexcept {
  const int K = static_cast<int>(t_.size()) - 1;
  if (!(t > 0.0) || t >= settings_.duration) {
    q = Q_.col(t >= settings_.duration ? K : 0);  // held at rest before the start and after the end
    v.setZero();
    a.setZero();
    return;
  }
  const double x = t / h_;
  const double k_near = std::round(x);
  if (std::abs(x - k_near) < 1e-7) {  // a grid time, as at every control sample when h divides the period
    const int k = static_cast<int>(k_near);
    q = Q_.col(k);
    v = V_.col(k);
    a = A_.col(k);
    return;
  }
  // Second-order Taylor step from the sample before, then back onto the stance.
  const int k = static_cast<int>(std::floor(x));
  const double tau = t - k * h_;
  dq_ = tau * V_.col(k) + (0.5 * tau * tau) * A_.col(k);
  detail::integrate_unchecked(*model_, Q_.col(k).data(), dq_.data(), q.data());
  v = V_.col(k) + tau * A_.col(k);
  a = A_.col(k) + (tau / h_) * (A_.col(k + 1) - A_.col(k));
  project(q, v, a, nullptr, nullptr, nullptr);
}

}  // namespace legstiff
