// The null-space projection of eqs. (16)-(20): an orthonormal basis C of null(A) and the projected dynamics
// B^ tau = C^T (M u + h_k), with B^ = (S C)^T; and the torques that satisfy them, at least effort or all of them.
//
// The tree decides most of C. A dof that moves no foot (an arm's joint) has a zero column in A, so it is its own
// null-space direction, and its torque is fixed by the projected dynamics: tau_j = (M u + h_k)_j. Only the dofs
// that support a foot (the base and the legs) need a QR, and only their actuated part is left to optimise. This is
// exact: C differs from a QR of the whole A^T by an orthogonal change of basis of null(A), which leaves the set
// B^ tau = rhs, and the norm of its residual, unchanged.
#pragma once

#include <vector>

#include "legstiff/mass_factorization.hpp"
#include "legstiff/model.hpp"
#include "legstiff/stance.hpp"

namespace legstiff {

class NullSpaceProjection {
 public:
  // Partitions the dofs by the stance's feet. Throws Error when the stance was built for another model.
  NullSpaceProjection(const Model& model, const Stance& stance);

  // C and B^ from the contact Jacobian A (m x nv). False when A lost rank (redundant or singular contacts).
  bool compute_basis(const MatrixX& A) noexcept;
  // rhs = C^T (M u + h_k), eq. (20), after compute_basis; bias_with_plane is h_k (nv), ContactData's.
  void project(const MatrixX& M, const VectorX& u, const VectorX& bias_with_plane) noexcept;
  // rhs = C^T h_k: the projected dynamics of holding still (u = 0).
  void project_bias(const VectorX& bias_with_plane) noexcept;

  // tau with B^ tau = rhs() of least tau^T W tau, W = diag(1 / w_inv) (na); least squares in B^ tau = rhs when
  // there are more equations than actuators. False when B^ lost rank or the result is not finite.
  bool min_norm(const VectorX& w_inv, VectorX& tau) noexcept;
  // After min_norm(w_inv) returned true with as many equations as actuators or fewer: every solution of
  // B^ tau = rhs is tau_min_norm + Z z, with Z = W^-1/2 Q (na x nz) and Q orthonormal, so that
  // tau^T W tau = |W^1/2 tau_min_norm|^2 + |z|^2. Rows of Z on dofs that move no foot are zero.
  void equality_null_space(const VectorX& w_inv, MatrixX& Z) noexcept;
  // K = C^T M C (nv-m square): the inertia of null(A), after compute_basis, as (L C)^T (L C) from M's tree
  // factor M = L^T L (factor, computed from M), whose rows are zero off each dof's ancestors: only C_K, on the
  // dofs that move a foot, is dense; on the others C is the identity, and K's block there is M's own (M: nv x nv,
  // both triangles).
  void null_space_inertia(const MassFactorization& factor, const MatrixX& M, MatrixX& K) noexcept;

  int equations_on_feet() const { return dk_; }  // dk: rows of B^ tau = rhs on the dofs that move a foot, first
  const std::vector<int>& free_actuators() const { return free_actuated_; }  // actuators that move no foot, in
                                                                            // the order of the last rows of B^
  int rows() const { return m_; }             // m, rows of A
  int dof() const { return dk_ + nf_; }       // nv - m: columns of C, rows of B^
  int free_directions() const { return nz_; }  // nz = na - (nv - m): directions of tau that B^ tau = rhs leaves
  const MatrixX& basis() const { return C_; }         // C (nv x nv-m), orthonormal, A C = 0
  const MatrixX& actuation() const { return Bhat_; }  // B^ = (S C)^T (nv-m x na)
  const VectorX& rhs() const { return rhs_; }         // C^T (M u + h_k) (nv-m)

 private:
  int nv_, np_, na_, m_, nk_, dk_, nf_, ka_, nz_;
  std::vector<int> constrained_;       // dofs that move some foot, ascending (the base first)
  std::vector<int> free_actuated_;     // actuator index of each dof that moves no foot
  std::vector<int> ka_row_, ka_actuator_;  // per actuated constrained dof: its row in constrained_, its actuator
  MatrixX AtK_;      // the constrained rows of A^T (nk x m), factorised in place
  VectorX a_coeffs_;
  MatrixX CK_;       // C on the constrained dofs (nk x dk)
  std::vector<int> free_dofs_;     // the dofs that move no foot, in the order of free_actuated_
  RowMatrixX CK_rows_;  // for null_space_inertia: C's first dk columns by dof (nv x dk), zero off the constrained
  MatrixX LCK_;         // L C on those columns (nv x dk)
  MatrixX LtLCK_;       // rows of L^T L C_K = M C_K on the free dofs (nf x dk): K's coupling block
  MatrixX C_, Bhat_;
  VectorX Mu_, rhs_;
  MatrixX BkT_;      // W^-1/2 B^_K^T (ka x dk), factorised in place by min_norm
  VectorX b_coeffs_, y_, t_;
  MatrixX Q2_;       // the last nz columns of the Q of BkT_ (ka x nz)
  MatrixX BtB_;      // B^_K^T B^_K, for more equations than actuators (ka x ka)
  Eigen::LLT<MatrixX> BtB_llt_;
  bool factored_ = false;  // BkT_ holds the QR of the last min_norm
};

}  // namespace legstiff
