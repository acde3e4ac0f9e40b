#include "legstiff/simulator.hpp"

#include <algorithm>
#include <cmath>

#include "legstiff/configuration.hpp"
#include "legstiff/error.hpp"

namespace legstiff {

const char* to_string(SimulationStatus s) {
  switch (s) {
    case SimulationStatus::Completed: return "COMPLETED";
    case SimulationStatus::Diverged: return "DIVERGED";
    case SimulationStatus::Singular: return "SINGULAR";
    case SimulationStatus::ControllerNonFinite: return "CONTROLLER_NON_FINITE";
    case SimulationStatus::ContactLost: return "CONTACT_LOST";
  }
  return "UNKNOWN";
}

Simulator::Simulator(const Model& model, const Stance& stance, std::optional<CompliantPlane> plane,
                     const SimulationSettings& settings)
    : Simulator(std::make_shared<const Model>(model), stance, std::move(plane), settings) {}

Simulator::Simulator(ModelPtr model, const Stance& stance, std::optional<CompliantPlane> plane,
                     const SimulationSettings& settings)
    : model_(require_model(model, "Simulator")), stance_(stance), plane_(std::move(plane)), settings_(settings),
      data_(*model_), cd_(*model_, stance_) {
  if (plane_) check_same_model(*model_, plane_->model_tag(), "the compliant plane");
  if (!(settings.control_rate > 0.0) || !std::isfinite(settings.control_rate))
    throw Error("control_rate must be positive and finite, got " + std::to_string(settings.control_rate) + " Hz");
  if (!(settings.duration > 0.0) || !std::isfinite(settings.duration))
    throw Error("duration must be positive and finite, got " + std::to_string(settings.duration) + " s");
  const double period = 1.0 / settings.control_rate;
  if (!(settings.time_step > 0.0))
    throw Error("time_step must be positive, got " + std::to_string(settings.time_step) + " s");
  if (settings.time_step > period * (1.0 + 1e-12))
    throw Error("time_step " + std::to_string(settings.time_step) + " s is larger than the control period " +
                std::to_string(period) + " s");
  if (settings.baumgarte.enabled && (!(settings.baumgarte.kp >= 0.0) || !(settings.baumgarte.kd >= 0.0)))
    throw Error("Baumgarte gains must be non-negative");
  substeps_ = static_cast<int>(std::ceil(period / settings.time_step - 1e-9));
  h_ = period / substeps_;

  const int K = static_cast<int>(std::floor(settings.duration * settings.control_rate + 1e-9)) + 1;
  const int nq = model_->nq(), nv = model_->nv(), na = model_->na(), s = stance_.size(), d = stance_.dim();
  log_.t = VectorX::Zero(K);
  log_.q = MatrixX::Zero(K, nq);
  log_.v = MatrixX::Zero(K, nv);
  log_.tau = MatrixX::Zero(K, na);
  log_.lambda = MatrixX::Zero(K, d * s);
  log_.normal_force = MatrixX::Zero(K, s);
  log_.tangential_force = MatrixX::Zero(K, (d - 1) * s);
  log_.friction_ratio = MatrixX::Zero(K, s);
  log_.end_effector = MatrixX::Zero(K, 3);
  log_.penetration = VectorX::Zero(K);
  log_.plane_force = VectorX::Zero(K);
  log_.closure_residual = VectorX::Zero(K);
  log_.controller_status = Eigen::VectorXi::Zero(K);
  log_.controller_time = VectorX::Zero(K);
  log_.lift_off = Eigen::MatrixXi::Zero(K, s);
  log_.slip = Eigen::MatrixXi::Zero(K, s);
  log_.min_normal_force_step = MatrixX::Zero(K, s);
  log_.max_friction_ratio_step = MatrixX::Zero(K, s);
  for (VectorX* x : {&q_, &qs_}) x->setZero(nq);
  for (VectorX* x : {&v_, &a1_, &a2_, &a3_, &a4_, &vs_, &vsum_, &dq_}) x->setZero(nv);
  tau_.setZero(na);
}

bool Simulator::accelerations(const VectorX& q, const VectorX& v, const VectorX& tau, VectorX& a) {
  if (!detail::forward_dynamics_unchecked(*model_, data_, stance_, plane_ ? &*plane_ : nullptr, cd_, q.data(),
                                          v.data(), tau.data(), settings_.baumgarte))
    return false;
  a = cd_.ddq;
  return true;
}

void Simulator::record(int k, double t, Status status, double compute_time) {
  SimulationLog& L = log_;
  const int s = stance_.size(), d = stance_.dim();
  L.t[k] = t;
  L.q.row(k) = q_.transpose();
  L.v.row(k) = v_.transpose();
  L.tau.row(k) = tau_.transpose();
  L.lambda.row(k) = cd_.lambda.transpose();
  L.normal_force.row(k) = cd_.normal_force.transpose();
  L.tangential_force.row(k) = cd_.tangential_force.transpose();
  for (int i = 0; i < s; ++i) {
    const double N = cd_.normal_force[i];
    const auto fi = cd_.tangential_force.segment((d - 1) * i, d - 1);
    const double ft = d == 2 ? fi[0] : fi.norm();
    L.friction_ratio(k, i) = N != 0.0 ? ft / N : std::copysign(INFINITY, ft);
    L.lift_off(k, i) = N < 0.0;
    L.slip(k, i) = std::abs(ft) > stance_.feet()[i].friction_coefficient * N;
    L.min_normal_force_step(k, i) = N;
    L.max_friction_ratio_step(k, i) = std::abs(L.friction_ratio(k, i));
  }
  L.end_effector.row(k) = cd_.r_D.transpose();
  L.penetration[k] = cd_.penetration;
  L.plane_force[k] = cd_.plane_force;
  L.closure_residual[k] = cd_.closure_residual.cwiseAbs().maxCoeff();
  L.controller_status[k] = static_cast<int>(status);
  L.controller_time[k] = compute_time;
  L.samples = k + 1;
  L.stop_time = t;
}

const SimulationLog& Simulator::run(const VectorX& q0, const VectorX& v0, TorqueController& controller,
                                    const std::function<void(double)>& progress) {
  reset(q0, v0);
  log_.samples = 0;
  log_.steps = 0;
  log_.status = SimulationStatus::Completed;
  const int K = static_cast<int>(log_.t.size());
  const double period = 1.0 / settings_.control_rate;
  for (int k = 0; k < K; ++k) {
    const double t = k * period;
    const Status st = controller.compute(t, q_, v_, tau_);
    if (!tau_.allFinite() || tau_.size() != model_->na()) {
      log_.status = SimulationStatus::ControllerNonFinite;
      log_.stop_time = t;
      return log_;
    }
    if (!accelerations(q_, v_, tau_, a1_)) {
      log_.status = SimulationStatus::Singular;
      return log_;
    }
    record(k, t, st, controller.last_compute_seconds());
    if (settings_.stop_on_contact_loss && (log_.lift_off.row(k).any() || log_.slip.row(k).any())) {
      log_.status = SimulationStatus::ContactLost;
      return log_;
    }
    if (progress && (k % std::max(1, K / 100) == 0 || k == K - 1)) progress(static_cast<double>(k + 1) / K);
    if (k == K - 1) break;
    int sub = 0;
    const SimulationStatus period_status = integrate_period(sub, k);
    log_.steps += sub;
    if (period_status != SimulationStatus::Completed) {
      log_.status = period_status;
      log_.stop_time = t + sub * h_;
      return log_;
    }
  }
  return log_;
}

bool Simulator::track_step_forces(int k) noexcept {
  const int s = stance_.size(), d = stance_.dim();
  bool held = true;
  for (int i = 0; i < s; ++i) {
    const double N = cd_.normal_force[i];
    const auto fi = cd_.tangential_force.segment((d - 1) * i, d - 1);
    const double ft = d == 2 ? std::abs(fi[0]) : fi.norm();
    const double ratio = N > 0.0 ? ft / N : INFINITY;
    log_.min_normal_force_step(k, i) = std::min(log_.min_normal_force_step(k, i), N);
    log_.max_friction_ratio_step(k, i) = std::max(log_.max_friction_ratio_step(k, i), ratio);
    held = held && N >= 0.0 && ft <= stance_.feet()[i].friction_coefficient * N;
  }
  return held;
}

SimulationStatus Simulator::integrate_period(int& sub, int k) noexcept {
  for (sub = 0; sub < substeps_; ++sub) {
    const double h = h_;
    // The sample's own evaluation serves as the first stage of the first step.
    bool ok = sub == 0 || accelerations(q_, v_, tau_, a1_);
    if (ok && sub > 0 && k >= 0 && !track_step_forces(k) && settings_.stop_on_contact_loss)
      return SimulationStatus::ContactLost;
    vs_ = v_ + 0.5 * h * a1_;
    detail::integrate_unchecked(*model_, q_.data(), (dq_ = 0.5 * h * v_).data(), qs_.data());
    vsum_ = v_;
    ok = ok && accelerations(qs_, vs_, tau_, a2_);
    vsum_ += 2.0 * vs_;
    detail::integrate_unchecked(*model_, q_.data(), (dq_ = 0.5 * h * vs_).data(), qs_.data());
    vs_ = v_ + 0.5 * h * a2_;
    ok = ok && accelerations(qs_, vs_, tau_, a3_);
    vsum_ += 2.0 * vs_;
    detail::integrate_unchecked(*model_, q_.data(), (dq_ = h * vs_).data(), qs_.data());
    vs_ = v_ + h * a3_;
    ok = ok && accelerations(qs_, vs_, tau_, a4_);
    vsum_ += vs_;
    if (!ok) {
      // A stage state that overflowed is divergence; a finite one that cannot be solved is a singular stance.
      const bool finite = qs_.allFinite() && vs_.allFinite() && a1_.allFinite() && a2_.allFinite() && a3_.allFinite();
      return finite ? SimulationStatus::Singular : SimulationStatus::Diverged;
    }
    detail::integrate_unchecked(*model_, q_.data(), (dq_ = (h / 6.0) * vsum_).data(), q_.data());
    v_ += (h / 6.0) * (a1_ + 2.0 * a2_ + 2.0 * a3_ + a4_);
    if (!q_.allFinite() || !v_.allFinite()) {
      ++sub;
      return SimulationStatus::Diverged;
    }
    if (model_->floating_base() == FloatingBase::Spatial) q_.segment<4>(3).normalize();
  }
  return SimulationStatus::Completed;
}

void Simulator::reset(const VectorX& q0, const VectorX& v0) {
  check_configuration(*model_, q0, "q0");
  check_velocity(*model_, v0, "v0");
  q_ = q0;
  v_ = v0;
}

SimulationStatus Simulator::advance(const VectorX& tau) noexcept {
  if (tau.size() != model_->na() || !tau.allFinite()) return SimulationStatus::ControllerNonFinite;
  tau_ = tau;
  if (!accelerations(q_, v_, tau_, a1_)) return SimulationStatus::Singular;
  int sub = 0;
  return integrate_period(sub);
}

}  // namespace legstiff
