// A small interface to dense QP solvers, so that backends can be swapped without touching the controller.
#pragma once

#include <memory>

#include "legstiff/spatial.hpp"

namespace legstiff {

// min 1/2 x^T H x + g^T x  s.t.  CE x + ce0 = 0,  CI x + ci0 >= 0.  H must be positive definite.
struct DenseQP {
  MatrixX H;
  VectorX g;
  MatrixX CE;
  VectorX ce0;
  MatrixX CI;
  VectorX ci0;

  // CI's columns from ci_cols on are all zero, and a solver may skip them (the controller's relaxed QP: its
  // inequalities act on tau alone, not on the slack beside it); -1 when nothing is known.
  int ci_cols = -1;

  void resize(int n, int n_eq, int n_in);
  int n() const { return static_cast<int>(H.rows()); }
  int ci_width() const { return ci_cols < 0 ? n() : ci_cols; }  // the columns of CI that may be nonzero
  int n_eq() const { return static_cast<int>(CE.rows()); }
  int n_in() const { return static_cast<int>(CI.rows()); }
};

enum class QPStatus { Optimal, Infeasible, MaxIterations, Error };
const char* to_string(QPStatus s);

class DenseQPSolver {
 public:
  virtual ~DenseQPSolver() = default;
  // Allocates for problems of this shape; solve() then allocates nothing.
  virtual void reserve(int n, int n_eq, int n_in) = 0;
  virtual QPStatus solve(const DenseQP& qp, VectorX& x) noexcept = 0;
  virtual int iterations() const noexcept = 0;
  // Number of active constraints at the solution, equalities included.
  virtual int active_set_size() const noexcept = 0;
  // Active inequality indices (0-based, into CI) and their multipliers, valid after an optimal solve.
  virtual int active_inequality(int k) const noexcept = 0;
  virtual double active_multiplier(int k) const noexcept = 0;
  virtual const char* name() const noexcept = 0;
  // The last answer came from a verified guess rather than from iterating (warm_start_qp.hpp).
  virtual bool warm_started() const noexcept { return false; }
};

// Goldfarb-Idnani dual active set (eiquadprog-fast).
std::unique_ptr<DenseQPSolver> make_eiquadprog_solver();

}  // namespace legstiff
