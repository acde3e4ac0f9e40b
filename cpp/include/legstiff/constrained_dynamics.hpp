// Stance-constrained dynamics, eqs. (11)-(15): M qdd + h_k = B tau + A^T lambda, A qdd + dA v = 0.
#pragma once

#include <vector>

#include "legstiff/cholesky_rows.hpp"
#include "legstiff/compliant_plane.hpp"
#include "legstiff/data.hpp"
#include "legstiff/kinematics.hpp"
#include "legstiff/mass_factorization.hpp"
#include "legstiff/stance.hpp"

namespace legstiff {

// Constraint stabilisation c'' + kd c' + kp c = 0 on the foot closure c1 (Baumgarte).
struct Baumgarte {
  bool enabled = true;  // false: the plain acceleration constraint A qdd + dA v = 0
  double kp = 400.0;    // position gain (1/s^2)
  double kd = 40.0;     // velocity gain (1/s)
};

// Workspaces for the constrained terms of one Model and Stance.
struct ContactData {
  // Throws Error when the stance was built for another model.
  ContactData(const Model& model, const Stance& stance);
  ModelTag model_tag;  // the model these workspaces are sized for

  MatrixX A;          // contact Jacobian d*s x nv, world rows of each foot, stacked in stance order
  VectorX contact_bias_acceleration;  // dA/dt v, the feet's acceleration at zero qdd (d*s)
  VectorX closure_residual;           // c1: foot positions - anchors (d*s), eq. (2)
  VectorX bias_with_plane;            // h_k: h plus the plane's contribution, eq. (12) (nv)
  Matrix3X J_D;       // end-effector translational Jacobian (3 x nv)
  Vector3 r_D = Vector3::Zero();  // end-effector position (m)
  double penetration = 0.0;       // s = n^T (r_D - r*) (m)
  double plane_force = 0.0;       // force on the plane (N)

  MassFactorization M_factor;      // tree-sparse M = L^T L
  RowMatrixX Y;                    // L^-T A^T (nv x d*s): A M^-1 A^T = Y^T Y; row-major for the tree solves
  RowMatrixX Minv_At;              // M^-1 A^T (nv x d*s), by contact_maps_from_factors
  MatrixX AMinvAt;                 // A M^-1 A^T (d*s x d*s)
  std::vector<int> foot_dof;       // each foot's deepest dof, -1 if none: its columns of A and Y end there (s)
  SmallCholesky AMinvAt_llt;
  RowMatrixX force_from_torque;    // B1 of lambda = B1 tau + B2, eq. (15) (d*s x na); row-major, a foot's rows together
  VectorX force_bias;              // B2 of eq. (15) (d*s)
  MatrixX normal_map;              // N = normal_map tau + normal_offset, eq. (25) (s x na)
  VectorX normal_offset;
  MatrixX tangent_map;             // f = tangent_map tau + tangent_offset ((d-1)*s x na), per foot stacked
  VectorX tangent_offset;

  VectorX lambda;     // world-frame foot reactions, stacked (d*s)
  VectorX ddq;        // accelerations from forward_dynamics (nv)
  VectorX normal_force;      // N: normal force per foot (s), N
  VectorX tangential_force;  // f: tangential force per foot, (d-1) entries each, N
  VectorX rhs;        // scratch (d*s)
  VectorX rhs_v;      // scratch (nv)
};

// After compute_all_terms: fills A, contact_bias_acceleration, closure_residual, J_D, r_D, penetration,
// plane_force and bias_with_plane. plane may be null.
void compute_constraint_terms(const Model& model, Data& data, const Stance& stance, const CompliantPlane* plane,
                              ContactData& cd);

// After compute_constraint_terms: factorises M = L^T L and A M^-1 A^T (M_factor, Y, AMinvAt, AMinvAt_llt). A foot's
// columns of Y are zero off its branch, so each block of Y^T Y sums only over the two feet's shared dofs.
// Returns false when M or A M^-1 A^T is not positive definite (feet at a kinematic singularity).
bool factorize_contact_constraints(const Data& data, ContactData& cd);
// After factorize_contact_constraints: Minv_At, force_from_torque, force_bias and the per-foot maps, eqs. (15) and
// (25).
void contact_maps_from_factors(const Model& model, const Stance& stance, ContactData& cd);
// Its two halves: Minv_At, force_from_torque and force_bias (15); then the per-foot maps from those (25).
void reaction_maps_from_factors(const Model& model, ContactData& cd);
// The first half in its two steps: Minv_At = M^-1 A^T (one row solve with L); then B1 and B2 from it, for a caller
// that needed Minv_At before the maps.
void inverse_inertia_constraint_map(ContactData& cd);
void reaction_maps_from_inverse_inertia_map(const Model& model, ContactData& cd);
void foot_maps_from_reaction_maps(const Stance& stance, ContactData& cd);
// After compute_constraint_terms: both of the above. Returns false when the factorisation fails.
bool compute_contact_maps(const Model& model, const Data& data, const Stance& stance, ContactData& cd);
// After factorize_contact_constraints: the reactions lambda, normal_force and tangential_force that torques tau (na)
// give, eq. (14), at the cost of one solve with M instead of the na columns of B1.
void contact_reactions(const Model& model, const Stance& stance, ContactData& cd, const VectorX& tau);

// After factorize_contact_constraints: B1^T w (na, into B1t_w) and, returned, w^T B2 for weights w (d*s) on the
// reactions, without forming the maps of (15): with B1 = -(A M^-1 A^T)^-1 A M^-1 B, one solve with A M^-1 A^T and
// one with M's factor, where forming B1 takes na. Uses cd.rhs and cd.rhs_v as scratch, as contact_reactions does.
double reaction_map_adjoint(const Model& model, ContactData& cd, const VectorX& w, VectorX& B1t_w);

// Splits stacked reactions into normal forces N and tangential forces f per foot.
void split_contact_forces(const Stance& stance, const VectorX& lambda, VectorX& N, VectorX& f);

// Forward dynamics from the KKT system of (13): fills cd.ddq and cd.lambda (and N, f) for torques tau (na).
// Runs compute_all_terms, the constraint terms and the factorisations. Returns false if singular.
bool forward_dynamics(const Model& model, Data& data, const Stance& stance, const CompliantPlane* plane,
                      ContactData& cd, ConstVectorRef q, ConstVectorRef v, ConstVectorRef tau,
                      const Baumgarte& baumgarte = Baumgarte());

namespace detail {
bool forward_dynamics_unchecked(const Model& model, Data& data, const Stance& stance, const CompliantPlane* plane,
                                ContactData& cd, const double* q, const double* v, const double* tau,
                                const Baumgarte& baumgarte);
}  // namespace detail

}  // namespace legstiff
