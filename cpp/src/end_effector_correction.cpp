#include "legstiff/end_effector_correction.hpp"

#include <algorithm>
#include <cmath>

#include "legstiff/configuration.hpp"
#include "legstiff/error.hpp"
#include "legstiff/kinematics.hpp"

namespace legstiff {

EndEffectorCorrection::EndEffectorCorrection(const Model& model, int end_effector_frame,
                                             const EndEffectorCorrectionSettings& settings)
    : settings_(settings), frame_(end_effector_frame), data_des_(model) {
  const auto& s = settings;
  if (!(s.position_gain >= 0.0 && std::isfinite(s.position_gain)) || !(s.force_gain >= 0.0 && std::isfinite(s.force_gain)))
    throw Error("ee_position_gain and ee_force_gain must be finite and >= 0, got " + std::to_string(s.position_gain) +
                " and " + std::to_string(s.force_gain));
  if (enabled() && !(s.control_period > 0.0 && std::isfinite(s.control_period)))
    throw Error("control_period must be > 0 (s) when an end-effector correction gain is set, got " +
                std::to_string(s.control_period));
  if (!(s.backoff_gain >= 0.0 && std::isfinite(s.backoff_gain)))
    throw Error("ee_backoff_gain must be finite and >= 0, got " + std::to_string(s.backoff_gain));
  if (!(s.max_offset > 0.0) || !(s.damping > 0.0))
    throw Error("ee_max_offset and the correction damping must be > 0");
  const int np = model.root_nv(), na = model.na();
  AoTAa_.setZero(np, na);
  J_eff_.setZero(3, na);
  dq_.setZero(na);
  dv_.setZero(na);
}

void EndEffectorCorrection::apply(const Model& model, const ContactData& cd, const SmallCholesky& AoTAo,
                                  const CompliantPlane& goal, const Vector3& n, const VectorX& q_des, const VectorX& v_des,
                                  const VectorX& a_des, double measured_force, VectorX& q_des_corrected,
                                  VectorX& v_des_corrected) noexcept {
  q_des_corrected = q_des;
  v_des_corrected = v_des;
  const Vector3 r_des = frame_placement(model, data_des_, q_des, frame_).p;
  desired_force_ = goal.force(r_des);
  const int np = model.root_nv(), na = model.na();
  const bool at_rest = v_des.lpNorm<Eigen::Infinity>() == 0.0 && a_des.lpNorm<Eigen::Infinity>() == 0.0;
  const bool sensed = std::isfinite(measured_force) && settings_.force_gain > 0.0 && goal.stiffness() > 0.0;
  // Along the plane (all axes without a force sensor) the position decides, at rest only. Along n the force
  // decides: pressing too hard moves the target out (+n) at the fast back-off rate, during the move and at
  // rest, so that the force never passes what the reference asks, whatever the true stiffness; pressing too
  // little moves it in at the slow force rate, at rest only.
  rate_.setZero();
  if (at_rest) rate_ = settings_.position_gain * (r_des - cd.r_D);
  if (sensed) {
    const double excess = (measured_force - desired_force_) / goal.stiffness();
    rate_ -= n * n.dot(rate_);
    // Pressing too hard is undone at the back-off rate at rest as well: after the move the arm still settles
    // into the wall, and the slow two-way loop alone let that settling overshoot.
    const double gain = excess > 0.0 ? std::max(settings_.force_gain, settings_.backoff_gain) : settings_.force_gain;
    if (at_rest || excess > 0.0) rate_ += n * (gain * excess);
  }
  offset_ += settings_.control_period * rate_;
  const double len = offset_.norm();
  if (len > settings_.max_offset) {
    offset_ *= settings_.max_offset / len;
    rate_.setZero();
  }
  if (offset_.isZero(0.0)) return;
  // J_eff = J_a - J_o (A_o^T A_o)^-1 A_o^T A_a: the end-effector's motion when the base follows the stance.
  J_eff_ = cd.J_D.rightCols(na);
  if (np > 0) {
    AoTAa_.noalias() = cd.A.leftCols(np).transpose() * cd.A.rightCols(na);
    AoTAo.solve_in_place(AoTAa_);
    J_eff_.noalias() -= cd.J_D.leftCols(np) * AoTAa_;
  }
  Matrix3 JJt;
  JJt.noalias() = J_eff_ * J_eff_.transpose();
  JJt.diagonal().array() += settings_.damping * settings_.damping;
  const Eigen::LDLT<Matrix3> JJt_ldlt(JJt);
  dq_.noalias() = J_eff_.transpose() * JJt_ldlt.solve(offset_);
  // The offset's rate enters v_des too, so that the PD law follows a moving target without lag.
  dv_.noalias() = J_eff_.transpose() * JJt_ldlt.solve(rate_);
  if (dq_.allFinite() && dv_.allFinite()) {
    detail::integrate_joints(model, q_des_corrected.data(), dq_.data(), q_des_corrected.data());
    v_des_corrected.tail(na) += dv_;
  }
}

}  // namespace legstiff
