#include "legstiff/infeasibility_certificate.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace legstiff {

void InfeasibilityCertificate::resize(int equations, int inequalities, int variables) {
  y_.setZero(equations);
  u_.setZero(inequalities);
  g_.setZero(variables);
  valid_ = false;
}

bool InfeasibilityCertificate::set_from_relaxed(const MatrixX& B, const VectorX& r, Eigen::Ref<const VectorX> tau,
                                                const DenseQPSolver& solver, int n_eq, double w,
                                                const Eigen::LLT<MatrixX>* metric) noexcept {
  valid_ = false;
  if (B.rows() != y_.size() || B.cols() != g_.size() || r.size() != y_.size() || tau.size() != g_.size() ||
      (metric && metric->rows() != y_.size()))
    return false;
  y_ = r;
  y_.noalias() -= B * tau;
  if (metric) metric->solveInPlace(y_);
  u_.setZero();
  for (int k = 0; k < solver.active_set_size() - n_eq; ++k) {
    const int row = solver.active_inequality(k);
    if (row >= 0 && row < u_.size()) u_[row] = std::max(0.0, solver.active_multiplier(k)) / w;
  }
  valid_ = w > 0.0 && y_.allFinite() && u_.allFinite();
  return valid_;
}

bool InfeasibilityCertificate::proves_empty(const MatrixX& B, const VectorX& r, Eigen::Ref<const MatrixX> C,
                                            Eigen::Ref<const VectorX> c, const VectorX& lo, const VectorX& hi,
                                            double rel_tol) noexcept {
  value_ = std::numeric_limits<double>::infinity();
  threshold_ = 0.0;
  const Eigen::Index n = g_.size();
  if (!valid_ || B.rows() != y_.size() || r.size() != y_.size() || C.rows() != u_.size() || c.size() != u_.size() ||
      B.cols() != n || C.cols() != n || lo.size() != n || hi.size() != n)
    return false;
  // Column by column, with no temporaries: g_j, and the scale, each term of V at its largest, so that rounding in
  // rows of any magnitude stays below the threshold.
  double value = u_.dot(c) - y_.dot(r);
  double scale = u_.sum() + u_.dot(c.cwiseAbs()) + y_.cwiseAbs().sum() + y_.cwiseAbs().dot(r.cwiseAbs());
  for (Eigen::Index j = 0; j < n; ++j) {
    g_[j] = B.col(j).dot(y_) + C.col(j).dot(u_);
    if (g_[j] == 0.0) continue;  // also where a bound is infinite: 0 x inf is not taken
    // Only the bound g_j pushes toward enters, so the other may be infinite.
    const double bound = g_[j] > 0.0 ? hi[j] : lo[j];
    value += g_[j] * bound;
    const double terms = B.col(j).cwiseAbs().dot(y_.cwiseAbs()) + C.col(j).cwiseAbs().dot(u_);
    scale += terms * std::abs(bound);
  }
  value_ = value;
  threshold_ = rel_tol * scale;
  return value < -threshold_;  // false on NaN, and on +inf from an unbounded joint that g enters
}

}  // namespace legstiff
