// Householder QR that never allocates, for the control loop. Eigen's HouseholderQR switches to a blocked
// algorithm past 48 reflectors, and applying a long Householder sequence is blocked too; both allocate.
#pragma once

#include <algorithm>
#include <cmath>

#include "legstiff/spatial.hpp"

namespace legstiff {

// Factorises a (rows x cols, rows >= cols) in place: R in the upper triangle, the reflectors' essential parts
// below it, their coefficients in `coeffs` (cols). The same reflectors as Eigen's HouseholderQR, in plain loops
// over contiguous columns, which at these sizes run several times faster than Eigen's dynamic-block kernels.
// Blocks of a matrix (leading columns, say) are factorised in place too. Each reflector stops at its column's
// last nonzero; `lengths`, when given (cols entries), receives each one's length, its first entry included, for
// the vector products below.
void householder_qr_in_place(Eigen::Ref<MatrixX> a, Eigen::Ref<VectorX> coeffs,
                             Eigen::Index* lengths = nullptr) noexcept;

// x <- Q x, with Q = H_0 H_1 ... H_{k-1} from householder_qr_in_place, k = coeffs.size(). Here and in
// apply_householder_qt, x must not share storage with qr (the reflections are compiled as if it cannot).
void apply_householder_q(const Eigen::Ref<const MatrixX>& qr, const Eigen::Ref<const VectorX>& coeffs,
                         MatrixX& x) noexcept;
// On a vector: with the factorisation's `lengths`, each reflection spans only its reflector's nonzeros.
void apply_householder_q(const Eigen::Ref<const MatrixX>& qr, const Eigen::Ref<const VectorX>& coeffs,
                         Eigen::Ref<VectorX> x, const Eigen::Index* lengths = nullptr) noexcept;
// q <- Q, explicitly (q: rows x rows, allocated by the caller). Applied to the identity from the last reflector
// back, H_k meets only columns k on, where the product so far differs from the identity; apply_householder_q on
// an identity spans every column.
void form_householder_q(const Eigen::Ref<const MatrixX>& qr, const Eigen::Ref<const VectorX>& coeffs,
                        MatrixX& q) noexcept;
// x <- Q^T x.
void apply_householder_qt(const Eigen::Ref<const MatrixX>& qr, const Eigen::Ref<const VectorX>& coeffs,
                          Eigen::Ref<VectorX> x, const Eigen::Index* lengths = nullptr) noexcept;

// x <- R^-T x and x <- R^-1 x, R the upper triangle of qr's first k rows and columns (k = x.size()): the two
// substitutions of a least-squares or range-space solve, by R's contiguous columns (a dot product per entry of
// R^-T x, an update per entry of R^-1 x), where Eigen's triangular solve sets up blocks for a dozen entries.
void solve_r_transpose(const Eigen::Ref<const MatrixX>& qr, Eigen::Ref<VectorX> x) noexcept;
void solve_r(const Eigen::Ref<const MatrixX>& qr, Eigen::Ref<VectorX> x) noexcept;

// Whether every diagonal entry of R is above tol times the largest: full column rank.
inline bool householder_full_rank(const Eigen::Ref<const MatrixX>& qr, Eigen::Index k, double tol) noexcept {
  const double scale = std::max(1.0, qr.diagonal().head(k).cwiseAbs().maxCoeff());
  for (Eigen::Index i = 0; i < k; ++i)
    if (!(std::abs(qr(i, i)) > tol * scale)) return false;
  return true;
}

}  // namespace legstiff
