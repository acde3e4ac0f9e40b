#include "legstiff/null_space_projection.hpp"

#include <cmath>

#include "legstiff/finite.hpp"
#include "legstiff/householder.hpp"
#include "legstiff/small_product.hpp"

namespace legstiff {

NullSpaceProjection::NullSpaceProjection(const Model& model, const Stance& stance)
    : nv_(model.nv()), np_(model.root_nv()), na_(model.na()), m_(stance.rows()) {
  check_same_model(model, stance.model_tag(), "the stance");
  // A foot's Jacobian has non-zero columns only on the dofs of the bodies between it and the root.
  std::vector<bool> moves_foot(nv_, false);
  for (const StanceFoot& foot : stance.feet())
    for (int b = model.frames()[foot.frame].body; b >= 0; b = model.bodies()[b].parent)
      for (int k = 0; k < model.bodies()[b].nv; ++k) moves_foot[model.bodies()[b].idx_v + k] = true;
  for (int j = 0; j < nv_; ++j) {
    if (moves_foot[j]) {
      if (j >= np_) ka_row_.push_back(static_cast<int>(constrained_.size())), ka_actuator_.push_back(j - np_);
      constrained_.push_back(j);
    } else if (j >= np_) {
      free_actuated_.push_back(j - np_);
    } else {
      constrained_.push_back(j);  // a root dof that moves no foot (no feet at all): kept in the QR
    }
  }
  nk_ = static_cast<int>(constrained_.size());
  nf_ = static_cast<int>(free_actuated_.size());
  for (int j : free_actuated_) free_dofs_.push_back(np_ + j);
  ka_ = static_cast<int>(ka_row_.size());
  dk_ = std::max(nk_ - m_, 0);
  nz_ = ka_ - dk_;
  AtK_.setZero(nk_, m_);
  a_coeffs_.setZero(m_);
  CK_.setZero(nk_, dk_);
  CK_rows_.setZero(nv_, dk_);
  LCK_.setZero(nv_, dk_);
  LtLCK_.setZero(nf_, dk_);
  C_.setZero(nv_, dk_ + nf_);
  Bhat_.setZero(dk_ + nf_, na_);
  for (int j = 0; j < nf_; ++j) {  // a dof that moves no foot is its own direction
    C_(free_dofs_[j], dk_ + j) = 1.0;
    Bhat_(dk_ + j, free_actuated_[j]) = 1.0;
  }
  Mu_.setZero(nv_);
  rhs_.setZero(dk_ + nf_);
  BkT_.setZero(ka_, dk_);
  b_coeffs_.setZero(dk_);
  y_.setZero(dk_);
  t_.setZero(ka_);
  Q2_.setZero(ka_, std::max(nz_, 0));
  BtB_.setZero(ka_, ka_);
  BtB_llt_.compute(MatrixX::Identity(ka_, ka_));  // sizes it; LLT(size) would leave its info unset
}

bool NullSpaceProjection::compute_basis(const MatrixX& A) noexcept {
  factored_ = false;
  if (nk_ < m_) return false;  // more contact rows than the dofs that move the feet: A cannot have full rank
  for (int c = 0; c < m_; ++c)
    for (int r = 0; r < nk_; ++r) AtK_(r, c) = A(c, constrained_[r]);
  householder_qr_in_place(AtK_, a_coeffs_);
  if (!householder_full_rank(AtK_, m_, 1e-10)) return false;
  // C_K = Q [0; I]: the last nk - m columns of Q span the null space of A on the constrained dofs.
  CK_.setZero();
  CK_.bottomRows(dk_).setIdentity();
  apply_householder_q(AtK_, a_coeffs_, CK_);
  // Only C_K's entries change: C's and B^'s unit entries on the free dofs, and their zeros, are set once.
  for (int r = 0; r < nk_; ++r) C_.row(constrained_[r]).head(dk_) = CK_.row(r);
  for (int i = 0; i < ka_; ++i) Bhat_.col(ka_actuator_[i]).head(dk_) = CK_.row(ka_row_[i]).transpose();
  return all_finite(CK_);
}

void NullSpaceProjection::null_space_inertia(const MassFactorization& factor, const MatrixX& M, MatrixX& K) noexcept {
  // With G = L C_K (C's rows on the dofs that move no foot are zero there), K's block on the feet's dofs is G^T G,
  // and its coupling to a free dof f is row f of L^T G = M C_K. L's rows reach only their dof's ancestors, so G
  // costs a pass over those pairs, where M C_K is a dense product.
  for (int r = 0; r < nk_; ++r)
    for (int c = 0; c < dk_; ++c) CK_rows_(constrained_[r], c) = CK_(r, c);
  factor.multiply_l(CK_rows_, LCK_);
  symmetric_transpose_product(LCK_, LCK_, K.topLeftCorner(dk_, dk_));
  factor.multiply_lt_rows(free_dofs_, LCK_, LtLCK_);
  for (int j = 0; j < nf_; ++j)
    for (int c = 0; c < dk_; ++c) K(dk_ + j, c) = K(c, dk_ + j) = LtLCK_(j, c);
  for (int j = 0; j < nf_; ++j)
    for (int i = 0; i < nf_; ++i) K(dk_ + i, dk_ + j) = M(free_dofs_[i], free_dofs_[j]);
}

void NullSpaceProjection::project(const MatrixX& M, const VectorX& u, const VectorX& bias_with_plane) noexcept {
  Mu_ = bias_with_plane;
  small_product_vector(M, u, Mu_, ProductInto::Add);
  project_bias(Mu_);
}

void NullSpaceProjection::project_bias(const VectorX& bias_with_plane) noexcept {
  for (int c = 0; c < dk_; ++c) {
    double s = 0.0;
    for (int r = 0; r < nk_; ++r) s += CK_(r, c) * bias_with_plane[constrained_[r]];
    rhs_[c] = s;
  }
  for (int j = 0; j < nf_; ++j) rhs_[dk_ + j] = bias_with_plane[free_dofs_[j]];
}

bool NullSpaceProjection::min_norm(const VectorX& w_inv, VectorX& tau) noexcept {
  factored_ = false;
  // A dof that moves no foot has its own row of B^ tau = rhs: its torque is fixed.
  for (int j = 0; j < nf_; ++j) tau[free_actuated_[j]] = rhs_[dk_ + j];
  if (dk_ <= ka_) {
    // With W^-1/2 B^_K^T = Q [R; 0]: tau_K = W^-1/2 Q [R^-T rhs_K; 0], the least-norm solution in W^1/2 tau.
    for (int i = 0; i < ka_; ++i)
      BkT_.row(i) = std::sqrt(w_inv[ka_actuator_[i]]) * CK_.row(ka_row_[i]);
    householder_qr_in_place(BkT_, b_coeffs_);
    if (dk_ > 0 && !householder_full_rank(BkT_, dk_, 1e-10)) return false;
    y_ = rhs_.head(dk_);
    solve_r_transpose(BkT_, y_);
    t_.setZero();
    t_.head(dk_) = y_;
    apply_householder_q(BkT_, b_coeffs_, t_);
    for (int i = 0; i < ka_; ++i) tau[ka_actuator_[i]] = std::sqrt(w_inv[ka_actuator_[i]]) * t_[i];
    factored_ = true;
  } else {
    // More equations than actuators: least squares, B^_K^T B^_K tau_K = B^_K^T rhs_K.
    for (int i = 0; i < ka_; ++i) BkT_.row(i) = CK_.row(ka_row_[i]);
    BtB_.noalias() = BkT_ * BkT_.transpose();
    BtB_llt_.compute(BtB_);
    if (BtB_llt_.info() != Eigen::Success) return false;
    t_.noalias() = BkT_ * rhs_.head(dk_);
    BtB_llt_.solveInPlace(t_);
    for (int i = 0; i < ka_; ++i) tau[ka_actuator_[i]] = t_[i];
  }
  return all_finite(tau);
}

void NullSpaceProjection::equality_null_space(const VectorX& w_inv, MatrixX& Z) noexcept {
  Z.setZero();
  if (!factored_ || nz_ <= 0) return;
  Q2_.setZero();
  Q2_.bottomRows(nz_).setIdentity();
  apply_householder_q(BkT_, b_coeffs_, Q2_);
  for (int i = 0; i < ka_; ++i) Z.row(ka_actuator_[i]) = std::sqrt(w_inv[ka_actuator_[i]]) * Q2_.row(i);
}

}  // namespace legstiff
