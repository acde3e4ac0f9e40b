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
                                                const SmallCholesky* metric) noexcept {
  valid_ = false;
  if (B.rows() != y_.size() || B.cols() != g_.size() || r.size() != y_.size() || tau.size() != g_.size() ||
      (metric && metric->rows() != y_.size()))
    return false;
  y_ = r;
  y_.noalias() -= B * tau;
  if (metric) metric->solve_in_place(y_);
  u_.setZero();
  for (int k = 0; k < solver.active_set_size() - n_eq; ++k) {
    const int row = solver.active_inequality(k);
    if (row >= 0 && row < u_.size()) u_[row] = std::max(0.0, solver.active_multiplier(k)) / w;
  }
  valid_ = w > 0.0 && y_.allFinite() && u_.allFinite();
  return valid_;
}

bool InfeasibilityCertificate::sizes_match(const MatrixX& B, const VectorX& r, const VectorX& lo,
                                           const VectorX& hi) const noexcept {
  const Eigen::Index n = g_.size();
  return B.rows() == y_.size() && r.size() == y_.size() && B.cols() == n && lo.size() == n && hi.size() == n;
}

double InfeasibilityCertificate::value_of_g(double u_dot_c, const VectorX& r, const VectorX& lo,
                                            const VectorX& hi) const noexcept {
  double value = u_dot_c - y_.dot(r);
  for (Eigen::Index j = 0; j < g_.size(); ++j) {
    if (g_[j] == 0.0) continue;  // also where a bound is infinite: 0 x inf is not taken
    value += g_[j] * (g_[j] > 0.0 ? hi[j] : lo[j]);  // only the bound g_j pushes toward enters
  }
  return value;
}

bool InfeasibilityCertificate::proves_empty(const MatrixX& B, const VectorX& r, Eigen::Ref<const MatrixX> C,
                                            Eigen::Ref<const VectorX> c, const VectorX& lo, const VectorX& hi,
                                            double rel_tol) noexcept {
  value_ = std::numeric_limits<double>::infinity();
  threshold_ = 0.0;
  if (!valid_ || !sizes_match(B, r, lo, hi) || C.rows() != u_.size() || c.size() != u_.size() || C.cols() != g_.size())
    return false;
  for (Eigen::Index j = 0; j < g_.size(); ++j) g_[j] = B.col(j).dot(y_) + C.col(j).dot(u_);  // no temporaries
  value_ = value_of_g(u_.dot(c), r, lo, hi);
  return value_clears_threshold(B, r, C, c, lo, hi, rel_tol);
}

double InfeasibilityCertificate::value_from_combined(const MatrixX& B, const VectorX& r, const VectorX& Ct_u,
                                                     double u_dot_c, const VectorX& lo, const VectorX& hi) noexcept {
  value_ = std::numeric_limits<double>::infinity();
  threshold_ = 0.0;
  if (!valid_ || !sizes_match(B, r, lo, hi) || Ct_u.size() != g_.size()) return value_;
  g_.noalias() = B.transpose() * y_;
  g_ += Ct_u;
  value_ = value_of_g(u_dot_c, r, lo, hi);
  return value_;
}

bool InfeasibilityCertificate::value_clears_threshold(const MatrixX& B, const VectorX& r, Eigen::Ref<const MatrixX> C,
                                                      Eigen::Ref<const VectorX> c, const VectorX& lo, const VectorX& hi,
                                                      double rel_tol) noexcept {
  threshold_ = 0.0;
  if (!valid_ || !sizes_match(B, r, lo, hi) || C.rows() != u_.size() || c.size() != u_.size() || C.cols() != g_.size())
    return false;
  // The scale: each term of V at its largest, so that rounding in rows of any magnitude stays below the threshold.
  double scale = u_.sum() + u_.dot(c.cwiseAbs()) + y_.cwiseAbs().sum() + y_.cwiseAbs().dot(r.cwiseAbs());
  for (Eigen::Index j = 0; j < g_.size(); ++j) {
    if (g_[j] == 0.0) continue;
    const double bound = g_[j] > 0.0 ? hi[j] : lo[j];
    scale += (B.col(j).cwiseAbs().dot(y_.cwiseAbs()) + C.col(j).cwiseAbs().dot(u_)) * std::abs(bound);
  }
  threshold_ = rel_tol * scale;
  return value_ < -threshold_;  // false on NaN, and on +inf from an unbounded joint that g enters
}

}  // namespace legstiff
