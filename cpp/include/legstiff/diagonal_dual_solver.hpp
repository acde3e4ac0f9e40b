// Goldfarb-Idnani's dual active-set method for QPs with a diagonal H, the controller's cold solver.
//
// Every QP the controller poses has a diagonal H (the effort weights, the relaxed QP's slack weight, the reduced
// QP's identity). With x = D^-1 y, D = diag(sqrt(H_ii)), the problem is min |y|^2 / 2 + (D^-1 g)^T y, so the
// method's J starts as the identity and never needs a factor of H. eiquadprog-fast factors H and inverts the
// factor on every call (through Eigen's dynamic LLT and blocked triangular solve), which on the controller's
// sizes (6 to 32 variables) cost as much as the iterations; its way round that, a provided inverse, allocates.
#pragma once

#include <memory>

#include "legstiff/qp_solver.hpp"

namespace legstiff {

// A DenseQPSolver for diagonal, positive H: solve() returns QPStatus::Error when H has an off-diagonal entry or a
// diagonal one that is not positive and finite, when the QP's shape is not the reserved one, or when the equality
// rows are linearly dependent; Infeasible with a proof (a violated row that no step can satisfy, Farkas); the
// same optimum, active set and multipliers as eiquadprog (H x + g = CE^T mu_E + CI_A^T mu_A, mu_A >= 0).
std::unique_ptr<DenseQPSolver> make_diagonal_dual_solver();

}  // namespace legstiff
