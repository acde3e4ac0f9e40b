#include "legstiff/infeasibility_certificate.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "legstiff/small_product.hpp"

namespace legstiff {

void InfeasibilityCertificate::resize(int equations, int inequalities, int variables) {
  y_.setZero(equations);
  u_.setZero(inequalities);
  u_rows_.clear();
  u_rows_.reserve(inequalities);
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
  small_product_vector(B, tau, y_, ProductInto::Subtract);
  if (metric) metric->solve_in_place(y_);
  u_.setZero();
  u_rows_.clear();
  for (int k = 0; k < solver.active_set_size() - n_eq; ++k) {
    const int row = solver.active_inequality(k);
    if (row < 0 || row >= u_.size() || u_[row] != 0.0) continue;  // a row reported twice counts once
    u_[row] = std::max(0.0, solver.active_multiplier(k)) / w;
    if (u_[row] != 0.0) u_rows_.push_back(row);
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
  small_product_vector(B.transpose(), y_, g_);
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
  // u is zero off u_rows_, so its sums run over those rows alone.
  double scale = y_.cwiseAbs().sum() + y_.cwiseAbs().dot(r.cwiseAbs());
  for (int i : u_rows_) scale += u_[i] * (1.0 + std::abs(c[i]));
  for (Eigen::Index j = 0; j < g_.size(); ++j) {
    if (g_[j] == 0.0) continue;
    const double bound = g_[j] > 0.0 ? hi[j] : lo[j];
    double column = B.col(j).cwiseAbs().dot(y_.cwiseAbs());
    for (int i : u_rows_) column += std::abs(C(i, j)) * u_[i];
    scale += column * std::abs(bound);
  }
  threshold_ = rel_tol * scale;
  return value_ < -threshold_;  // false on NaN, and on +inf from an unbounded joint that g enters
}

}  // namespace legstiff
