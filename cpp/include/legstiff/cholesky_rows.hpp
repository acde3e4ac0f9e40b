// Solves with a small dense Cholesky factor for many right-hand sides at once, for the control loop.
#pragma once

#include "legstiff/spatial.hpp"

namespace legstiff {

// X <- (L L^T)^-1 X for a row-major X (n x k), L the lower triangle of `llt` (an Eigen::LLT's matrixLLT(), n x n).
// Each step of the two substitutions is one contiguous k-wide row update. Eigen's triangular solve of a few small
// right-hand sides is blocked for large ones, and column by column each step waits on a division; at the
// contact terms' sizes (12 x 19 on a quadruped) this runs about 1.3x faster than either, allocation-free.
void cholesky_solve_rows(const MatrixX& llt, Eigen::Ref<RowMatrixX> X) noexcept;

// x <- (L L^T)^-1 x for one right-hand side (n), by columns of L: each step a contiguous update or dot product,
// where Eigen's triangular solve sets up panels for a dozen entries.
void cholesky_solve_vector(const MatrixX& llt, VectorX& x) noexcept;

}  // namespace legstiff
