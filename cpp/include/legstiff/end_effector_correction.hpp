// Stage-1 extensions beyond the paper: an integral re-targeting of the reference so that the end-effector reaches
// its reference point, and an integral loop on the measured plane force.
//
// Why: the controller tracks the actuated joints, and the base follows from the stance. When the feet give (a
// compliant contact, which every real robot has) or the model is off, the base ends elsewhere and the end-effector
// with it; with a stiff environment a millimetre is a few percent of the force. Both loops integrate an offset
// delta (m, world) of the end-effector target and map it to the actuated joints through the stance-consistent
// end-effector Jacobian J_eff = J_a - J_o A_o^+ A_a (the base moving as the stance requires), by a damped
// pseudo-inverse. The position loop integrates only while the reference is at rest: during the move the error is
// mostly the PD law's tracking lag, and winding up on it pushed the tip off the plate. During the move the force
// loop may only back off, so that the force never passes what the reference asks.
#pragma once

#include <Eigen/Cholesky>

#include "legstiff/cholesky_rows.hpp"
#include "legstiff/compliant_plane.hpp"
#include "legstiff/constrained_dynamics.hpp"
#include "legstiff/data.hpp"

namespace legstiff {

struct EndEffectorCorrectionSettings {
  double position_gain = 0.0;  // 1/s: delta' = gain (r_des - r_D) along the plane (all axes without a force
                               // measurement); 0 is off (the paper)
  double force_gain = 0.0;     // 1/s: delta' = gain (F - F_des) / k along the normal, with the measured force F
  double backoff_gain = 50.0;  // 1/s: the same law while F > F_des (backing off), during the move and at rest,
                               // where the slow force_gain then acts only while F < F_des; fast, so that soft
                               // feet sinking under the press do not push the force over its target
  double control_period = 0.0; // s: the period of update(); needed when a gain is > 0
  double max_offset = 0.05;    // m: bound on |delta|, so that a lost contact cannot wind it up without limit
  double damping = 1e-4;       // m: damping of the pseudo-inverse, J^T (J J^T + damping^2 I)^-1
};

class EndEffectorCorrection {
 public:
  // Throws Error for negative gains or a missing control period.
  EndEffectorCorrection(const Model& model, int end_effector_frame, const EndEffectorCorrectionSettings& settings);

  bool enabled() const { return settings_.position_gain > 0.0 || settings_.force_gain > 0.0; }
  void reset() noexcept { offset_.setZero(); }

  // Integrates delta (when the reference is at rest) and writes the corrected desired configuration. `cd` holds the
  // constraint terms at the measured state, `AoTAo` the factorised normal matrix of the passive columns of A
  // (unused on a fixed base). `goal` is the plane as given, whose force at r_D(q_des) is the force asked for;
  // `normal` the plane normal in use (an estimate, maybe). `measured_force` is the plane's force along it (N), NaN
  // when there is no sensor.
  void apply(const Model& model, const ContactData& cd, const SmallCholesky& AoTAo, const CompliantPlane& goal,
             const Vector3& normal,
             const VectorX& q_des, const VectorX& v_des, const VectorX& a_des, double measured_force,
             VectorX& q_des_corrected, VectorX& v_des_corrected) noexcept;

  const Vector3& offset() const { return offset_; }  // delta (m, world)
  double desired_force() const { return desired_force_; }  // F_des = k s(r_D(q_des)) of the last apply (N)

 private:
  EndEffectorCorrectionSettings settings_;
  int frame_;
  Data data_des_;       // kinematics at q_des
  Vector3 offset_ = Vector3::Zero();
  double desired_force_ = 0.0;
  MatrixX AoTAa_;       // A_o^T A_a, then (A_o^T A_o)^-1 A_o^T A_a (np x na)
  Matrix3X J_eff_;      // stance-consistent end-effector Jacobian (3 x na)
  Vector3 rate_ = Vector3::Zero();  // d delta / dt of the last apply (m/s)
  VectorX dq_, dv_;     // actuated offsets of q_des and v_des (na)
};

}  // namespace legstiff
