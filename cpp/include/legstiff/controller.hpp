// The per-loop minimum-effort stiffness controller of the paper's section 3.1, eqs. (21)-(26).
//
// One update runs three separable stages:
//   1. desired accelerations: PD law (23) on the actuated coordinates, passive ones from A u = -dA v (4);
//   2. projection: C spans the null space of A (QR), M^ = C^T M, h^_k = C^T h_k, B^ = C^T B (16)-(20)
//      (null_space_projection.hpp: a QR over the dofs that move a foot only);
//   3. QP (26): min tau^T W tau s.t. B^ tau = M^ u + h^_k, N_i >= N_L, |f_i| <= zeta N_i, tau limits,
//      relaxed when infeasible, its tracking error priced in kinetic energy, w eps^T (C^T M C) eps (Gauss's least
//      constraint), so that it goes where it moves the least inertia. Or the unconstrained baseline (24).
//      First the W-weighted minimum-norm solution tau_p of B^ tau = rhs is tried, its rows checked on its
//      reactions alone: when it satisfies every inequality it is the QP's unique solution, with no active set and
//      no maps B1, B2 (most ticks). Otherwise the solver receives (26) with its equality eliminated,
//      tau = tau_p + Z z (B^ Z = 0, Z^T W Z = I), as min |z|^2 on na - (nv - m) variables.
//      last_qp() and last_qp_solution() still report (26) as posed (formed on request when it was not needed).
#pragma once

#include <chrono>
#include <memory>
#include <optional>

#include <Eigen/Cholesky>

#include "legstiff/constrained_dynamics.hpp"
#include "legstiff/diagonal_dual_solver.hpp"
#include "legstiff/end_effector_correction.hpp"
#include "legstiff/infeasibility_certificate.hpp"
#include "legstiff/null_space_projection.hpp"
#include "legstiff/plane_estimator.hpp"
#include "legstiff/qp_solver.hpp"
#include "legstiff/reference_mailbox.hpp"
#include "legstiff/torque_controller.hpp"
#include "legstiff/trajectory.hpp"

namespace legstiff {

enum class ControllerMode {
  Qp,        // eq. (26) with contact, friction and torque limits
  Baseline,  // eq. (24) alone: tau = B^+ (M^ u + h^_k), the paper's unconstrained comparison
};

// What the controller returns when it cannot solve: it never returns NaN or last-loop torques.
enum class Fallback {
  StaticHold,  // B^+ h^_k at the measured state (hold still, ignoring contact limits), clipped to the torque
               // limits; zero torques when the state is invalid or the contacts are singular (no projection)
  Zero,        // zero torques
};

// Constraint families, as bits, for naming what binds.
enum ConstraintFamily : int { kNoFamily = 0, kNormalForce = 1, kFriction = 2, kTorqueLimit = 4 };
const char* constraint_family_name(int family);

struct ControllerSettings {
  double kp = 300.0;                 // PD position gain of eq. (23) on every actuated coordinate (1/s^2)
  double kd = 120.0;                 // PD velocity gain of eq. (23) (1/s)
  VectorX kp_joint;                  // per-joint kp (na); empty means kp everywhere
  VectorX kd_joint;                  // per-joint kd (na); empty means kd everywhere
  double min_normal_force = 10.0;    // N_L for every foot (N)
  VectorX min_normal_force_foot;     // per-foot N_L (s); empty means min_normal_force
  double friction_ratio = 0.2;       // zeta for every foot, |f| <= zeta N
  VectorX friction_ratio_foot;       // per-foot zeta (s); empty means friction_ratio
  int friction_facets = 4;           // 3-D: facets of the inscribed pyramid (>= 3); never outside the true cone
  double bound_margin = 0.02;        // the QP asks N >= (1 + m) N_L and |f| <= (1 - m) zeta N, so that N_L and zeta
                                     // still hold between samples, under zero-order hold (in [0, 1))
  double closure_kp = 0.0;           // stage 1 feedback on foot drift: the contact accelerations asked are
                                     // A u = -dA v - closure_kd A v - closure_kp c (1/s^2); 0 is the paper's
  double closure_kd = 0.0;           // its velocity gain (1/s): damps the feet of a compliant contact
  double ee_position_gain = 0.0;     // 1/s: integral re-targeting toward r_D(q_des) once the reference is at rest
                                     // (end_effector_correction.hpp); 0 is off, as in the paper
  double ee_force_gain = 0.0;        // 1/s: integral loop on the measured plane force along the normal; 0 is off
  double ee_backoff_gain = 50.0;     // 1/s: the force loop backs off this fast, during the move (where it only
                                     // backs off) and at rest (needs ee_force_gain > 0)
  double ee_max_offset = 0.05;       // m: bound on the end-effector offset the two loops may build up
  double control_period = 0.0;       // s: the period of update(), for the integral loops (> 0 when they are on)
  bool estimate_environment = false;  // estimate k and n online from the measured force (plane_estimator.hpp)
                                      // and use the estimate in place of the given plane
  VectorX tau_min;                   // per-actuator lower torque bound (na); empty means -effort limit of the model
  VectorX tau_max;                   // per-actuator upper torque bound (na); empty means +effort limit
  VectorX torque_weight;             // diagonal W of the effort cost (na, > 0); empty means identity
  double slack_weight = 1e6;         // w of the relaxed QP's error cost w eps^T (C^T M C) eps (relative to W)
  ControllerMode mode = ControllerMode::Qp;  // QP (26) or the unconstrained baseline (24)
  Fallback fallback = Fallback::StaticHold;  // safe output on FAILED or INVALID_INPUT
  bool warm_start = true;            // try the last tick's active set first, verified by its KKT conditions
                                     // (warm_start_qp.hpp); the answer is the same, found faster
  bool reuse_certificate = true;     // after a RELAXED tick, check its multipliers on the next ticks' rows before
                                     // the solvers (a Farkas certificate); the answer is the same, found faster
  int certificate_memory = 10;       // ticks after a RELAXED one that its multipliers are checked (>= 1): on the
                                     // next tick first, on later ones when the least-effort torque fails a row
};

struct ControllerInput {
  VectorX q;      // measured configuration (nq)
  VectorX v;      // measured velocity (nv)
  VectorX q_des;  // desired configuration (nq); only the actuated coordinates are tracked
  VectorX v_des;  // desired velocity (nv)
  VectorX a_des;  // desired acceleration (nv)
  Vector3 plane_force = Vector3::Constant(std::numeric_limits<double>::quiet_NaN());  // force of the plane on
                                                 // the end-effector (N, world); NaN without a force sensor
  explicit ControllerInput(const Model& model);
};

struct ControllerDiagnostics {
  int qp_iterations = 0;       // active-set iterations of the update's QP solves, added up
  int active_set_size = 0;     // active constraints at the solution, equalities included
  double solve_time = 0.0;     // wall time of the whole update (s)
  double slack_norm = 0.0;     // ||sigma|| of the relaxed QP (0 when OPTIMAL)
  int binding_family = kNoFamily;   // family with the largest multiplier when RELAXED
  int active_families = kNoFamily;  // bit set of the families with an active constraint
  bool margins_dropped = false;     // RELAXED only once bound_margin was dropped
  bool warm_started = false;        // the last QP solved was answered by the last tick's active set (or a
                                    // correction of it: WarmStartQPSolver)
  bool certified_infeasible = false;  // bound propagation over the torque box showed, with no solver, (26)
                                      // infeasible (a row of B^ tau = rhs out of reach) or the relaxed QP
                                      // (a contact row)
  bool certified_by_last_multipliers = false;  // a recent RELAXED tick's relaxed-QP multipliers, checked on this
                                               // tick's rows, showed (26) infeasible (a Farkas certificate), no
                                               // solver (ControllerSettings::certificate_memory)
  Vector3 ee_offset = Vector3::Zero();  // the end-effector offset of the integral loops (m, world)
  double plane_stiffness = 0.0;     // k of the plane model in use (the estimate when estimating), N/m
  Vector3 plane_normal = Vector3::Zero();  // its normal
};

struct ControllerOutput {
  VectorX tau;               // joint torques (na), N m or N
  VectorX normal_force;      // predicted N_i (s), N
  VectorX tangential_force;  // predicted f_i ((d-1)*s), N
  VectorX u;                 // the assembled desired acceleration (nv)
  Status status = Status::Failed;
  ControllerDiagnostics diagnostics;
  explicit ControllerOutput(const Model& model, const Stance& stance);
};

class Controller : public TorqueController {
 public:
  // Validates the settings (sizes, signs, tau_min <= tau_max, facets >= 3) and allocates everything.
  Controller(ModelPtr model, const Stance& stance, std::optional<CompliantPlane> plane,
             const ControllerSettings& settings = ControllerSettings(),
             std::unique_ptr<DenseQPSolver> solver = make_diagonal_dual_solver());
  // The same on a copy of `model`; pass a ModelPtr to share one model.
  Controller(const Model& model, const Stance& stance, std::optional<CompliantPlane> plane,
             const ControllerSettings& settings = ControllerSettings(),
             std::unique_ptr<DenseQPSolver> solver = make_diagonal_dual_solver());

  // One control loop. Never allocates, never throws; NaN never reaches out.tau.
  Status update(const ControllerInput& in, ControllerOutput& out) noexcept;

  // The simulator's hook: samples the reference at t, then update().
  Status compute(double t, const VectorX& q, const VectorX& v, VectorX& tau) noexcept override;
  double last_compute_seconds() const noexcept override { return out_.diagnostics.solve_time; }
  // Without a reference, compute() holds the measured configuration at rest. Thread-safe against a running
  // compute(), which takes the new reference on its next call; throws Error for another model's reference.
  void set_reference(std::shared_ptr<const Reference> reference);
  const ControllerOutput& last_output() const { return out_; }
  // Clears the end-effector offset of the integral loops.
  void reset_corrections() noexcept { if (correction_) correction_->reset(); }
  // The plane model in use: the given one, or the online estimate.
  const std::optional<CompliantPlane>& plane() const { return plane_; }

  // The QP of the last update (the relaxed one when RELAXED), in DenseQP form: x = tau or [tau; eta].
  // When the update decided OPTIMAL at the least-effort candidate, no QP was needed: this call poses it then.
  const DenseQP& last_qp() const {
    pose_qp();
    return last_relaxed_ ? qp_relaxed_ : qp_;
  }
  bool last_qp_relaxed() const { return last_relaxed_; }
  // The solver's x for last_qp(): tau, or [tau; eta] when relaxed, B^ tau - rhs = L eta the tracking slack in the
  // metric of K = C^T M C = L L^T, so that |eta|^2 = eps^T K eps for the acceleration error eps in null(A).
  const VectorX& last_qp_solution() const { return last_relaxed_ ? x_relaxed_ : x_; }
  // Inequality row ranges of the QP: normal [0, s), friction [s, s + nf), torque limits after.
  int num_normal_rows() const { return n_normal_; }
  int num_friction_rows() const { return n_friction_; }
  int num_torque_rows() const { return n_torque_; }

  // Stage outputs of the last update, for inspection and for later stages' extensions.
  const MatrixX& null_space_basis() const { return projection_.basis(); }       // C (nv x nv-m)
  const MatrixX& projected_actuation() const { return projection_.actuation(); }  // B^ (nv-m x na)
  const VectorX& projected_rhs() const { return projection_.rhs(); }             // M^ u + h^_k (nv-m)
  // The constrained terms of the last update, with the maps B1, B2 of (15) and the per-foot ones of (25) (formed
  // here as the update needs only some).
  const ContactData& contact_data() const {
    pose_qp();
    if (qp_posed_) foot_maps_from_reaction_maps(stance_, cd_);
    return cd_;
  }
  const Model& model() const { return *model_; }
  const ModelPtr& shared_model() const { return model_; }  // the model, shared with whatever else holds it
  const Stance& stance() const { return stance_; }
  const ControllerSettings& settings() const { return settings_; }
  const VectorX& tau_min() const { return tau_min_; }
  const VectorX& tau_max() const { return tau_max_; }
  const VectorX& min_normal_force() const { return n_min_; }  // N_L per foot, as set
  const VectorX& friction_ratio() const { return zeta_; }     // zeta per foot, as set
  // What the QP enforces: N_L and zeta with bound_margin applied.
  const VectorX& qp_min_normal_force() const { return n_min_qp_; }
  const VectorX& qp_friction_ratio() const { return zeta_qp_; }

  // Stages 1-3, exposed so that each can be tested and extended on its own.
  void stage_desired_accelerations(const ControllerInput& in, VectorX& u) noexcept;
  bool stage_projection(const VectorX& u) noexcept;
  Status stage_qp(ControllerOutput& out) noexcept;

 private:
  // The contact rows of (26); with_margins: N_L and zeta with bound_margin.
  void fill_inequalities(DenseQP& qp, bool with_margins = true) const noexcept;
  // The relaxed QP on qp_'s contact rows as they stand: posed, solved into x_relaxed_ and checked, its figures kept
  // in relaxed_. certify: the torque-box certificate first. Writes no output; adds its iterations to dg.
  bool solve_relaxed_qp(ControllerDiagnostics& dg, bool certify) noexcept;
  // CI x + ci0 >= 0 to a relative tolerance, for a solution the solver reported optimal.
  bool satisfies_inequalities(const DenseQP& qp, const VectorX& x) noexcept;
  // The maps of (15) and the rows of (26) with the tracking equality, once per update and only when needed.
  void pose_qp() const noexcept;
  // cd_.Minv_At = M^-1 A^T, once an update: the reduced QP's rows and the maps of (15) both start from it.
  void form_inverse_inertia_map() const noexcept;
  void safe_output(ControllerOutput& out, bool state_valid) noexcept;
  // The reactions and the per-foot forces that tau gives: from the maps of (15) once posed, else one solve with M.
  void predict_forces(const VectorX& tau, ControllerOutput& out) noexcept;
  int families_of_active(const DenseQPSolver& s, int n_eq, int* binding) const noexcept;
  // Whether tau, with the reactions cd_.lambda it gives, satisfies every row of (26) to rel_tol.
  bool meets_rows(const VectorX& tau, double rel_tol) const noexcept;
  bool meets_torque_rows(const VectorX& tau, double rel_tol) const noexcept;  // its torque rows alone
  bool meets_contact_rows(double rel_tol) const noexcept;  // its contact rows alone, on cd_.lambda
  // tau_p into x_: the least-effort torque of the tracking equality alone; false when there is none.
  bool least_effort_candidate() noexcept;
  // Whether tau_min <= tau <= tau_max, exactly.
  bool within_torque_box(const VectorX& tau) const noexcept;
  // The reduced QP's rows in z, from tau_p_, Z_ and the reactions of tau_p in cd_.
  void reduce_rows() noexcept;
  // The relaxed QP with the margins, then without them when it is infeasible; writes the output when RELAXED and
  // sets last_failed_. exact_solved: still_failed() has solved it already (no margins), into x_relaxed_.
  Status solve_relaxed(ControllerOutput& out, bool exact_solved) noexcept;
  // Whether a contact row of qp (on tau, its first na columns) is below zero for every tau within the limits.
  bool contact_rows_unreachable(const DenseQP& qp) noexcept;
  // Whether a row of B^ tau = rhs misses rhs for every tau within the limits: then (26) is infeasible.
  bool tracking_unreachable() noexcept;
  // Each row of A tau over the torque box, [box_min_, box_max_], and the row's scale, box_scale_ (A: na columns).
  void ranges_over_torque_box(const Eigen::Ref<const MatrixX>& A) noexcept;
  // Whether the certificate kept from a recent RELAXED tick (certificate_memory) shows this tick's (26) infeasible.
  // Poses (26) only when the certificate's value, found without the rows, does not already rule it out.
  bool kept_certificate_proves_empty() noexcept;
  // After a FAILED tick: whether the relaxed rows without margins still cannot be met (then FAILED is the answer).
  // exact_solved: that solve is the relaxed QP the update would pose last (bound_margin is 0), kept in x_relaxed_.
  bool still_failed(ControllerDiagnostics& dg, bool& exact_solved) noexcept;

  ModelPtr model_;
  Stance stance_;
  std::optional<CompliantPlane> plane_;  // the model in use: as given, or the online estimate
  std::optional<CompliantPlane> goal_plane_;  // as given: the force asked for
  ControllerSettings settings_;
  std::unique_ptr<DenseQPSolver> solver_, solver_relaxed_;
  ReferenceMailbox reference_;

  std::optional<EndEffectorCorrection> correction_;
  std::optional<PlaneEstimator> estimator_;
  VectorX q_des_corrected_, v_des_corrected_;
  VectorX e_q_;  // q_des - q on the actuated joints (size na), the PD law's position error

  Data data_;
  mutable ContactData cd_;  // mutable: the maps of (15) are formed on demand (pose_qp)
  VectorX kp_, kd_, n_min_, zeta_, n_min_qp_, zeta_qp_, tau_min_, tau_max_, weight_;
  VectorX weight_inv_, ones_na_;  // W^-1 of the effort cost, and the identity's diagonal for (24) and the hold
  int m_ = 0, dof_ = 0, n_normal_ = 0, n_friction_ = 0, n_torque_ = 0;
  MatrixX friction_G_;        // friction rows acting on each foot's reaction, stacked per foot (zeta with margin)
  MatrixX friction_G_exact_;  // the same rows at zeta itself
  std::vector<int> torque_row_index_;  // actuator of each torque row
  std::vector<char> unbounded_;        // per actuator: whether a torque limit is infinite
  std::vector<double> torque_row_sign_;

  // Stage workspaces.
  MatrixX passive_gram_;                  // A_o^T A_o
  SmallCholesky passive_gram_llt_;  // its factor, for the least-squares passive accelerations of (23)
  VectorX rhs_o_, u_o_;
  NullSpaceProjection projection_;  // C, B^ and the projected dynamics, eqs. (16)-(20)
  mutable DenseQP qp_;  // (26) as posed, filled by pose_qp
  DenseQP qp_relaxed_, qp_reduced_;
  VectorX ineq_;   // CI x of a solution being checked
  VectorX box_min_, box_max_, box_scale_;  // ranges_over_torque_box's answer, for B^ or the contact rows
  int n_free_torque_ = 0;  // nz = na - (nv - m): directions of tau left free by B^ tau = rhs
  MatrixX Z_;   // tau = tau_p + Z z (na x nz)
  RowMatrixX dlambda_;    // the reactions' response to z (m x nz), row-major for the Cholesky solve
  VectorX tau_p_, z_;
  VectorX x_, x_relaxed_;
  // The relaxed QP's metric: K = C^T M C (nv-m square), the inertia of null(A), and its Cholesky factor L; and
  // B^ tau - rhs of its answer.
  MatrixX null_space_inertia_;
  SmallCholesky null_space_inertia_llt_;
  VectorX tracking_residual_;
  bool last_relaxed_ = false;
  bool last_failed_ = false;  // the last tick was FAILED even without the margins: try those rows first
  // From the last RELAXED tick's relaxed QP, for (26) on the next tick: B^ tau = rhs, the contact rows, the box.
  InfeasibilityCertificate certificate_;
  int certificate_age_ = 0;  // ticks since a RELAXED tick left a finite certificate; 0: none is held
  bool last_binding_contact_ = false;  // that tick's relaxed QP bound hardest on contact rows (not the box's pick)
  VectorX certificate_w_, certificate_Ct_u_;  // its weights on the reactions (d*s), and C^T u (na)
  struct RelaxedAnswer {  // the figures of the last relaxed QP solved, read from its solver right after the solve
    double slack_norm = 0.0;
    int active_families = kNoFamily, binding_family = kNoFamily, active_set_size = 0;
    bool warm_started = false;
  } relaxed_;
  mutable bool qp_posed_ = false;  // qp_ holds (26) of the last update
  mutable bool inverse_inertia_map_formed_ = false;  // cd_.Minv_At holds this update's M^-1 A^T
  bool relaxed_equalities_posed_ = false;  // qp_relaxed_'s equalities and K's factor hold this update's
  bool factors_valid_ = false;     // the last update reached (26): its factorisations and projection hold

  ControllerInput in_;
  ControllerOutput out_;
};

}  // namespace legstiff
