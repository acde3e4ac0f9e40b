// A small dense Cholesky factorisation and its solves, for the control loop: one or many right-hand sides.
#pragma once

#include "legstiff/spatial.hpp"

namespace legstiff {

// A = L L^T for a symmetric positive definite A of a dozen rows or so (A M^-1 A^T, C^T M C). It factors in about
// the instructions Eigen's LLT takes at these sizes; the gain is in the solves, the plain loops below, where
// Eigen's triangular solves set up dynamic blocks for a dozen entries (on B1+Z1, 1.7k instructions fewer per
// update for the two solves with A M^-1 A^T). Allocation-free after construction.
class SmallCholesky {
 public:
  explicit SmallCholesky(int n = 0) : factor_(MatrixX::Zero(n, n)) {}
  // Reads A's lower triangle. False when a pivot is not positive (A not positive definite) or not finite; the
  // factor is then not usable. A must have the size given at construction.
  bool compute(const MatrixX& a) noexcept;
  bool ok() const noexcept { return ok_; }
  Eigen::Index rows() const noexcept { return factor_.rows(); }
  // L in the lower triangle (as Eigen's LLT::matrixLLT()), L^T in the upper one.
  const MatrixX& matrixLLT() const noexcept { return factor_; }
  void solve_in_place(VectorX& x) const noexcept;  // x <- A^-1 x
  void solve_in_place(MatrixX& X) const noexcept;  // X <- A^-1 X, column by column (X: rows() rows)

 private:
  MatrixX factor_;
  bool ok_ = false;
};

// X <- (L L^T)^-1 X for a row-major X (n x k), L the lower triangle of `llt` (a SmallCholesky's or an Eigen::LLT's
// matrixLLT(), n x n).
// Each step of the two substitutions is one contiguous k-wide row update. Eigen's triangular solve of a few small
// right-hand sides is blocked for large ones, and column by column each step waits on a division; at the
// contact terms' sizes (12 x 19 on a quadruped) this runs about 1.3x faster than either, allocation-free.
void cholesky_solve_rows(const MatrixX& llt, Eigen::Ref<RowMatrixX> X) noexcept;

// x <- (L L^T)^-1 x for one right-hand side (n), by columns of L: each step a contiguous update or dot product,
// where Eigen's triangular solve sets up panels for a dozen entries.
void cholesky_solve_vector(const MatrixX& llt, VectorX& x) noexcept;

}  // namespace legstiff
