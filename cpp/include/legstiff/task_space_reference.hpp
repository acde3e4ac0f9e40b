// A reference on the stance manifold, planned in task space: the feet stay on their anchors at every instant,
// the end-effector follows a Cartesian press-then-slide path whose penetration never exceeds the target's, and the
// remaining redundancy follows the joint-space path toward the planned posture q_f.
//
// Built offline by second-order differential IK: at each fine step the accelerations solve
//   A a = -dA v                                    (feet fixed, exactly)
//   J_D a = p''_d - dJ_D v + kd (p'_d - J_D v) + kp (p_d - p_D)   (end-effector path)
// closest to the posture acceleration a_post = a_ref + kd_p (v_ref - v) + kp_p (q_ref (-) q), where q_ref is the
// quintic q0 (+) s(t/T) (q_f (-) q0). Each state is projected back onto A-closure, A v = 0 and A a + dA v = 0, and
// stored; sample() returns the stored triple at grid times and a projected interpolation between them.
#pragma once

#include <Eigen/Cholesky>
#include <string>
#include <vector>

#include "legstiff/data.hpp"
#include "legstiff/stance.hpp"
#include "legstiff/trajectory.hpp"

namespace legstiff {

struct TaskSpaceReferenceSettings {
  double duration = 0.6;          // T: the end-effector reaches its target at T and holds (s)
  double press_end = 0.6;         // the press reaches full depth at press_end T (0, 1]
  double slide_start = 0.3;       // the slide starts at slide_start T and ends at T; [0, 1), may precede press_end
  double time_step = 2.5e-4;      // integration and storage step (s); a divisor of the control period is exact
  double task_kp = 400.0;         // end-effector path feedback (1/s^2)
  double task_kd = 40.0;          // (1/s)
  double posture_kp = 100.0;      // feedback toward the joint-space path to q_f (1/s^2)
  double posture_kd = 20.0;       // (1/s)
};

// The end-effector's planned path: p(t) = p0 + s_n(t) delta_n + s_t(t) delta_t, with delta_n along the press
// normal and delta_t in the plane, each a quintic (rest to rest, monotone) over its phase: the press over
// [0, press_end T], the slide over [slide_start T, T].
struct PressSlidePath {
  Vector3 start = Vector3::Zero();   // p0 (m)
  Vector3 press = Vector3::Zero();   // delta_n: start to full depth, along the normal (m)
  Vector3 slide = Vector3::Zero();   // delta_t: in the plane (m)
  double duration = 0.6;             // T (s)
  double press_end = 0.5;            // fraction of T at which the press is complete (T when there is no slide)
  double slide_start = 0.5;          // fraction of T at which the slide starts
  void sample(double t, Vector3& p, Vector3& dp, Vector3& ddp) const noexcept;
};

class TaskSpaceReference final : public Reference {
 public:
  // `target`: r_Df; `normal`: the plane's outward normal, along which the press is measured. q0 must satisfy
  // the stance (it is projected onto it), and q_f is the planned posture. Throws Error on bad input or when the
  // differential IK diverges (names the time).
  TaskSpaceReference(ModelPtr model, const Stance& stance, const std::string& end_effector, const VectorX& q0,
                     const VectorX& q_f, const Vector3& target, const Vector3& normal,
                     const TaskSpaceReferenceSettings& settings = TaskSpaceReferenceSettings());
  // The same on a copy of `model`; pass a ModelPtr to share one model.
  TaskSpaceReference(const Model& model, const Stance& stance, const std::string& end_effector, const VectorX& q0,
                     const VectorX& q_f, const Vector3& target, const Vector3& normal,
                     const TaskSpaceReferenceSettings& settings = TaskSpaceReferenceSettings());

  // Not safe to call from two threads at once on one object: interpolation uses an internal workspace.
  void sample(double t, VectorX& q, VectorX& v, VectorX& a) const noexcept override;

  double duration() const { return settings_.duration; }
  const PressSlidePath& path() const { return path_; }
  int samples() const { return static_cast<int>(t_.size()); }
  double time_step() const { return h_; }
  // Over the stored samples: max foot distance from its anchor (m), max |A v| (m/s), max |A a + dA v| (m/s^2),
  // and the max end-effector distance from the planned path (m).
  double max_foot_drift() const { return max_drift_; }
  double max_closure_velocity() const { return max_closure_v_; }
  double max_closure_acceleration() const { return max_closure_a_; }
  double max_path_error() const { return max_path_error_; }

 private:
  // Moves (q, v, a) onto the stance: closure by Gauss-Newton, then A v = 0 and A a + dA v = 0 by least change.
  // Returns the residuals' norms through the outputs when given.
  void project(VectorX& q, VectorX& v, VectorX& a, double* drift, double* cv, double* ca) const noexcept;
  void foot_terms(const VectorX& q, const VectorX* v) const noexcept;

  ModelPtr model_;
  Stance stance_;
  int ee_ = 0;
  TaskSpaceReferenceSettings settings_;
  PressSlidePath path_;
  double h_ = 0.0;
  std::vector<double> t_;
  MatrixX Q_, V_, A_;  // stored samples, one column each
  double max_drift_ = 0.0, max_closure_v_ = 0.0, max_closure_a_ = 0.0, max_path_error_ = 0.0;

  // Workspaces of project() and sample().
  mutable Data data_;
  mutable MatrixX J_;        // contact Jacobian (d*s x nv)
  mutable VectorX c_, dJv_;  // closure residual and dA v (d*s)
  mutable MatrixX JJt_;
  mutable Eigen::LLT<MatrixX> JJt_llt_;
  mutable VectorX y_, step_, dq_;
};

}  // namespace legstiff
