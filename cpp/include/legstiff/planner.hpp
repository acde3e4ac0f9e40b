// The offline final-configuration problem (27): find q_f and tau_f that minimise effort while the feet stay
// put, the end-effector sits at its target (inside the compliant plane), the robot is statically stable and
// every contact and actuator limit holds.
//
// Formulation: variables x = [q_f (nq), tau_f (na), lambda (d*s)] with the full static equilibrium
// B tau + A(q)^T lambda = h_k(q, 0) instead of the projected form of (27); lambda then gives N and f linearly.
//
// Derivatives: the cost, the closure, end-effector, orientation, centre-of-mass and contact-force constraints
// use the dynamics core's analytic Jacobians. The equilibrium's derivative in q (second-order kinematics:
// d(A^T lambda)/dq, dg/dq and the plane's stiffness term) is taken by central differences (step 1e-6) of the
// analytic generalised forces; tests check it against Pinocchio's analytic gravity derivatives.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "legstiff/compliant_plane.hpp"
#include "legstiff/stance.hpp"

namespace legstiff {

enum class PlannerBackend {
  Ipopt,        // interior point (Ipopt, limited-memory Hessian), the analogue of the paper's fmincon
  NloptSlsqp,   // sequential quadratic programming (NLopt SLSQP)
};

enum class PlannerStatus { Solved, Infeasible, MaxIterations, Failed };
const char* to_string(PlannerStatus s);

struct PlannerTarget {
  Vector3 position = Vector3::Zero();        // r_Df, world (m); planar models use x and y
  std::optional<Matrix3> orientation;        // desired world orientation of orientation_frame, if any
  std::string orientation_frame;             // frame whose orientation is constrained (required with orientation)
};

struct PlannerSettings {
  double min_normal_force = 10.0;     // N_L for every foot (N)
  VectorX min_normal_force_foot;      // per-foot N_L (s); empty means min_normal_force
  double friction_ratio = 0.2;        // zeta for every foot
  VectorX friction_ratio_foot;        // per-foot zeta (s); empty means friction_ratio
  int friction_facets = 4;            // 3-D inscribed pyramid facets, as in the controller
  VectorX tau_min;                    // (na); empty means -model effort limits
  VectorX tau_max;                    // (na); empty means +model effort limits
  VectorX q_min;                      // (nq); empty means the model's position limits (base unbounded)
  VectorX q_max;                      // (nq); empty means the model's position limits
  bool static_stability = true;       // keep the ground projection of the CoM in the shrunk support polygon
  double stability_margin = 0.0;      // shrink of the support polygon (or interval, planar) (m)
  VectorX torque_weight;              // diagonal W of tau^T W tau (na); empty means identity
  double posture_weight = 0.0;        // weight of ||q - posture_reference||^2
  VectorX posture_reference;          // (nq); empty means the initial guess
  PlannerBackend backend = PlannerBackend::Ipopt;  // NLP solver
  int max_iterations = 500;           // iteration cap
  double tolerance = 1e-6;            // optimality tolerance passed to the solver (constraints are held to 1e-10)
  double feasibility_tolerance = 1e-8;  // a constraint family violated by more than this is reported
};

struct PlannerResult {
  PlannerStatus status = PlannerStatus::Failed;
  VectorX q;                          // q_f (nq)
  VectorX tau;                        // tau_f (na), N m
  VectorX lambda;                     // foot reactions, world frame (d*s), N
  VectorX normal_force;               // N_i (s), N
  VectorX tangential_force;           // f_i ((d-1)*s), N
  double cost = 0.0;                  // objective at q_f
  std::vector<double> cost_history;   // objective per solver iteration
  int iterations = 0;
  double solve_time = 0.0;            // s
  std::vector<std::pair<std::string, double>> residuals;  // max violation per constraint family
  std::vector<std::string> violated;  // families above feasibility_tolerance
  std::string message;                // the backend's own word
  Vector3 end_effector = Vector3::Zero();  // r_D at q_f
  Vector3 center_of_mass = Vector3::Zero();
};

// Validates every input (finite target, limits with min <= max, sizes, an orientation frame when an orientation
// is given) and throws Error before solving. An unreachable or infeasible target is a result, not an exception.
PlannerResult plan_final_configuration(const Model& model, const Stance& stance, const std::optional<CompliantPlane>& plane,
                                       const std::string& end_effector, const PlannerTarget& target,
                                       const VectorX& q_initial, const PlannerSettings& settings = PlannerSettings());

// d(A(q)^T lambda - h_k(q, 0)) / dq in the raw coordinates of q (nv x nq), as the planner computes it.
MatrixX static_force_jacobian(const Model& model, const Stance& stance, const std::optional<CompliantPlane>& plane,
                              const VectorX& q, const VectorX& lambda);

}  // namespace legstiff
