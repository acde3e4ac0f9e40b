// A Farkas certificate that the rows of (26) admit no torque: kept from one tick's relaxed QP and checked on the
// next tick's rows, so that a run of infeasible ticks skips the solves that would only find it so again.
#pragma once

#include <vector>

#include "legstiff/cholesky_rows.hpp"

#include "legstiff/qp_solver.hpp"
#include "legstiff/spatial.hpp"

namespace legstiff {

// The set {tau : B tau = r, C tau + c >= 0, lo <= tau <= hi} is empty if some y (one per row of B) and u >= 0 (one
// per row of C) make
//   V = max over the box of g^T tau + u^T c - y^T r < 0,  g = B^T y + C^T u,
// because every tau in the set gives g^T tau + u^T c - y^T r = u^T (C tau + c) >= 0. The box enters whole, so g
// need not vanish, and the certificate is sound on whatever rows it is checked against, wherever y and u came from.
class InfeasibilityCertificate {
 public:
  // Sizes for B (equations x variables) and C (inequalities x variables); allocates nothing afterwards.
  void resize(int equations, int inequalities, int variables);

  // From the optimum tau of the relaxed problem min effort + w/2 |B tau - r|^2 over the rows of C and the box, as
  // `solver` left it (n_eq equalities first in its active set): y = r - B tau and u = multiplier / w on its active
  // rows of C give g = (W tau) / w, so V is about -|B tau - r|^2 once the slack outweighs the effort. Active rows
  // past C's (the box's) are skipped: the box enters V whole. False on a size mismatch or a value not finite.
  // metric: when the slack was priced as w/2 (B tau - r)^T K^-1 (B tau - r) instead, K's factor: y = K^-1 (r - B tau),
  // the dual of that problem's rows of B.
  bool set_from_relaxed(const MatrixX& B, const VectorX& r, Eigen::Ref<const VectorX> tau,
                        const DenseQPSolver& solver, int n_eq, double w,
                        const SmallCholesky* metric = nullptr) noexcept;

  // Whether V < -rel_tol times the magnitude of its terms (so a point within about rel_tol of every row still
  // gives V above the threshold). A bound of the box that is infinite where g is not zero gives no certificate.
  bool proves_empty(const MatrixX& B, const VectorX& r, Eigen::Ref<const MatrixX> C, Eigen::Ref<const VectorX> c,
                    const VectorX& lo, const VectorX& hi, double rel_tol) noexcept;

  // The same check in two steps, for a caller that can combine the rows of C by u without forming them (C^T u and
  // u^T c by adjoint products): V first, which alone can rule the certificate out (the check asks V < -threshold
  // <= 0), then the threshold, which needs C's entries. +inf on a size mismatch or an invalid certificate, and
  // where an infinite bound meets a nonzero g.
  double value_from_combined(const MatrixX& B, const VectorX& r, const VectorX& Ct_u, double u_dot_c,
                             const VectorX& lo, const VectorX& hi) noexcept;
  // After value_from_combined on these rows: whether its V clears the threshold that proves_empty would set.
  bool value_clears_threshold(const MatrixX& B, const VectorX& r, Eigen::Ref<const MatrixX> C,
                              Eigen::Ref<const VectorX> c, const VectorX& lo, const VectorX& hi,
                              double rel_tol) noexcept;

  bool valid() const noexcept { return valid_; }
  const VectorX& equation_weights() const { return y_; }    // y (equations)
  const VectorX& inequality_weights() const { return u_; }  // u >= 0 (inequalities)
  double last_value() const { return value_; }               // V of the last check
  double last_threshold() const { return threshold_; }       // the margin V had to clear, >= 0

 private:
  // V = u^T c - y^T r + the box's term, from g (B^T y + C^T u, in g_); +inf where an infinite bound meets g.
  double value_of_g(double u_dot_c, const VectorX& r, const VectorX& lo, const VectorX& hi) const noexcept;
  bool sizes_match(const MatrixX& B, const VectorX& r, const VectorX& lo, const VectorX& hi) const noexcept;

  VectorX y_, u_, g_;  // g = B^T y + C^T u of the last check
  std::vector<int> u_rows_;  // the rows where u is not zero: the relaxed QP's active ones, a few of its rows
  double value_ = 0.0, threshold_ = 0.0;
  bool valid_ = false;
};

}  // namespace legstiff
