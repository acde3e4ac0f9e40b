// Fixed-step RK4 simulation of the stance-constrained dynamics under a sampled, zero-order-held controller.
#pragma once

#include <functional>
#include <memory>
#include <optional>

#include "legstiff/constrained_dynamics.hpp"
#include "legstiff/torque_controller.hpp"

namespace legstiff {

struct SimulationSettings {
  double duration = 2.0;        // simulated time (s)
  double time_step = 1e-3;      // RK4 step (s); shrunk so a whole number of steps spans each control period
  double control_rate = 200.0;  // controller sampling rate (Hz); torques are held between samples
  Baumgarte baumgarte;          // foot-closure stabilisation
  bool stop_on_contact_loss = true;  // end with CONTACT_LOST once a foot pulls (N < 0) or slips (|f| > mu N)
};

// CONTACT_LOST: the point-foot model no longer holds (a foot would lift or slide), so the run stops there.
enum class SimulationStatus { Completed, Diverged, Singular, ControllerNonFinite, ContactLost };
const char* to_string(SimulationStatus s);

// One row per control sample k, at t_k = k / control_rate, including t = duration.
struct SimulationLog {
  VectorX t;                 // (K) s
  MatrixX q, v;              // (K, nq), (K, nv)
  MatrixX tau;               // (K, na) torques applied from t_k on
  MatrixX lambda;            // (K, d*s) world-frame foot reactions
  MatrixX normal_force;      // (K, s) N_i
  MatrixX tangential_force;  // (K, (d-1)*s) f_i
  MatrixX friction_ratio;    // (K, s) f_i/N_i (planar, signed) or |f_i|/N_i (3-D)
  MatrixX end_effector;      // (K, 3) r_D (m)
  VectorX penetration;       // (K) s = n^T (r_D - r*) (m)
  VectorX plane_force;       // (K) N
  VectorX closure_residual;  // (K) max |c1| (m)
  Eigen::VectorXi controller_status;  // (K) controller Status codes
  VectorX controller_time;   // (K) wall time of each controller call (s), 0 if not measured
  Eigen::MatrixXi lift_off;  // (K, s) 1 where N_i < 0
  Eigen::MatrixXi slip;      // (K, s) 1 where |f_i| > mu_i N_i
  // Over every RK4 step from t_k up to t_{k+1} (each step's start state), not only at the sample:
  MatrixX min_normal_force_step;     // (K, s) min N_i (N)
  MatrixX max_friction_ratio_step;   // (K, s) max |f_i|/N_i
  int samples = 0;           // rows filled (fewer than allocated if the run stopped early)
  SimulationStatus status = SimulationStatus::Completed;
  double stop_time = 0.0;    // simulated time reached (s)
  long steps = 0;            // RK4 steps taken
};

class Simulator {
 public:
  // Validates the settings (positive rate, step no larger than the control period, positive duration).
  Simulator(ModelPtr model, const Stance& stance, std::optional<CompliantPlane> plane,
            const SimulationSettings& settings = SimulationSettings());
  // The same on a copy of `model`; pass a ModelPtr to share one model.
  Simulator(const Model& model, const Stance& stance, std::optional<CompliantPlane> plane,
            const SimulationSettings& settings = SimulationSettings());

  // Runs from (q0, v0). The log is preallocated; the loop itself does not allocate. `progress`, if given, is
  // called with the fraction done about every 1% of the samples.
  const SimulationLog& run(const VectorX& q0, const VectorX& v0, TorqueController& controller,
                           const std::function<void(double)>& progress = nullptr);
  const SimulationLog& log() const { return log_; }

  // Stepping by hand, for a plant in a real-time loop: reset() sets the state (validated, throws on bad input);
  // advance() holds tau for one control period of RK4 steps, without logging or allocating.
  void reset(const VectorX& q0, const VectorX& v0);
  SimulationStatus advance(const VectorX& tau) noexcept;
  const VectorX& q() const { return q_; }  // current configuration (nq)
  const VectorX& v() const { return v_; }  // current velocity (nv)
  const ContactData& contact_data() const { return cd_; }  // constrained terms at the last evaluated stage
  const SimulationSettings& settings() const { return settings_; }
  // Control period split into this many RK4 steps.
  int substeps() const { return substeps_; }

 private:
  bool accelerations(const VectorX& q, const VectorX& v, const VectorX& tau, VectorX& a);
  void record(int k, double t, Status status, double compute_time);
  // Folds the forces of the last evaluated state into row k's step extremes; false when a foot pulls or slips.
  bool track_step_forces(int k) noexcept;
  // One control period from (q_, v_) under tau_; a1_ must hold the accelerations at (q_, v_). Returns the failure
  // and the substep it happened in.
  SimulationStatus integrate_period(int& failed_substep, int k = -1) noexcept;

  ModelPtr model_;
  Stance stance_;
  std::optional<CompliantPlane> plane_;
  SimulationSettings settings_;
  int substeps_ = 1;
  double h_ = 1e-3;
  Data data_;
  ContactData cd_;
  SimulationLog log_;
  VectorX q_, v_, tau_, a1_, a2_, a3_, a4_, qs_, vs_, vsum_, dq_;
};

}  // namespace legstiff
