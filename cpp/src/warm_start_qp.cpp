#include "legstiff/warm_start_qp.hpp"

#include "legstiff/householder.hpp"

#include <algorithm>
#include <cmath>

namespace legstiff {

WarmStartQPSolver::WarmStartQPSolver(std::unique_ptr<DenseQPSolver> cold) : cold_(std::move(cold)) {}

void WarmStartQPSolver::reserve(int n, int n_eq, int n_in) {
  cold_->reserve(n, n_eq, n_in);
  n_eq_ = n_eq;
  const int capacity = n_eq + n_in;
  active_.clear();
  active_.reserve(n_in);
  multiplier_.setZero(n_in);
  H_.setZero(n, n);
  // Sized by a factorisation, not by LLT(n), which leaves its info uninitialised (UBSan: an invalid enum).
  H_factor_.compute(MatrixX::Identity(n, n));
  H_valid_ = false;
  inv_sqrt_h_.setZero(n);
  W_.setZero(n, capacity);
  coeffs_.setZero(capacity);
  gt_.setZero(n);
  y_.setZero(n);
  t_.setZero(capacity);
  mu_.setZero(capacity);
  ineq_.setZero(n_in);
  have_guess_ = false;
  warm_ = false;
}

bool WarmStartQPSolver::factor_hessian(const MatrixX& H) noexcept {
  H_ = H;
  const int n = static_cast<int>(H.rows());
  H_diagonal_ = true;
  for (int j = 0; j < n && H_diagonal_; ++j)
    for (int i = 0; i < n; ++i)
      if (i != j && H(i, j) != 0.0) {
        H_diagonal_ = false;
        break;
      }
  if (H_diagonal_) {
    H_valid_ = (H.diagonal().array() > 0.0).all();
    if (H_valid_) inv_sqrt_h_ = H.diagonal().cwiseSqrt().cwiseInverse();
  } else {
    H_factor_.compute(H_);
    H_valid_ = H_factor_.info() == Eigen::Success;
  }
  return H_valid_;
}

template <typename T>
void WarmStartQPSolver::solve_l(T&& x) const noexcept {
  if (H_diagonal_)
    x = inv_sqrt_h_.asDiagonal() * x;
  else
    H_factor_.matrixL().solveInPlace(x);
}

void WarmStartQPSolver::solve_lt(VectorX& x) const noexcept {
  if (H_diagonal_)
    x = inv_sqrt_h_.asDiagonal() * x;
  else
    H_factor_.matrixU().solveInPlace(x);
}

bool WarmStartQPSolver::try_guess(const DenseQP& qp, VectorX& x) noexcept {
  const int n = qp.n(), ne = qp.n_eq(), na = static_cast<int>(active_.size()), m = ne + na;
  // The guess is for the reserved shape only; the cold solver handles anything else.
  if (n != H_.rows() || ne != n_eq_ || qp.n_in() != ineq_.size() || x.size() != n || m > n) return false;
  if ((!H_valid_ || H_ != qp.H) && !factor_hessian(qp.H)) return false;
  // With H = L L^T, W = L^-1 A^T = Q [R; 0] for the guessed rows A x + b = 0, and y = Q^T L^-1 g:
  // R^T t = b, R mu = y_head - t, and L^T x = -Q [t; y_tail].
  auto W = W_.leftCols(m);
  for (int j = 0; j < ne; ++j) W.col(j) = qp.CE.row(j).transpose();
  for (int k = 0; k < na; ++k) W.col(ne + k) = qp.CI.row(active_[k]).transpose();
  solve_l(W);
  gt_ = qp.g;
  solve_l(gt_);
  auto mu = mu_.head(m);
  if (m > 0) {
    householder_qr_in_place(W, coeffs_.head(m));
    // Nearly dependent rows (relative to the largest pivot, whatever the rows' scale): the multipliers would be
    // noise, so the cold solver decides.
    const auto pivots = W.topRows(m).diagonal().cwiseAbs();
    if (!(pivots.minCoeff() > 1e-10 * pivots.maxCoeff())) return false;
    const auto R = W.topRows(m).triangularView<Eigen::Upper>();
    y_ = gt_;
    apply_householder_qt(W, coeffs_.head(m), y_);
    auto t = t_.head(m);
    for (int j = 0; j < ne; ++j) t[j] = qp.ce0[j];
    for (int k = 0; k < na; ++k) t[ne + k] = qp.ci0[active_[k]];
    R.transpose().solveInPlace(t);
    mu = y_.head(m) - t;
    R.solveInPlace(mu);
    x.head(m) = -t;
    x.tail(n - m) = -y_.tail(n - m);
    apply_householder_q(W, coeffs_.head(m), x);
  } else {
    x = -gt_;
  }
  solve_lt(x);
  if (!x.allFinite()) return false;
  // Verify every KKT condition, each row to 1e-9 of the terms it sums (so that a large entry of x elsewhere, such
  // as a relaxed QP's slack, loosens no row it does not enter): dual signs, rows, then stationarity, which the
  // construction gives only as exactly as R is conditioned.
  const double mu_tol = 1e-9 * (1.0 + (na > 0 ? mu.tail(na).lpNorm<Eigen::Infinity>() : 0.0));
  for (int k = 0; k < na; ++k)
    if (!(mu[ne + k] >= -mu_tol)) return false;
  for (int j = 0; j < ne; ++j) {
    const double tol = 1e-9 * (1.0 + std::abs(qp.ce0[j]) + qp.CE.row(j).cwiseAbs().dot(x.cwiseAbs()));
    if (!(std::abs(qp.CE.row(j).dot(x) + qp.ce0[j]) <= tol)) return false;
  }
  ineq_.noalias() = qp.CI * x;
  for (int i = 0; i < qp.n_in(); ++i) {
    const double tol = 1e-9 * (1.0 + std::abs(qp.ci0[i]) + qp.CI.row(i).cwiseAbs().dot(x.cwiseAbs()));
    if (!(ineq_[i] + qp.ci0[i] >= -tol)) return false;
  }
  gt_.noalias() = qp.H * x;  // H x + g - A^T mu = 0
  double scale = gt_.lpNorm<Eigen::Infinity>() + qp.g.lpNorm<Eigen::Infinity>();
  gt_ += qp.g;
  for (int j = 0; j < ne; ++j) {
    gt_.noalias() -= mu[j] * qp.CE.row(j).transpose();
    scale += std::abs(mu[j]) * qp.CE.row(j).lpNorm<Eigen::Infinity>();
  }
  for (int k = 0; k < na; ++k) {
    gt_.noalias() -= mu[ne + k] * qp.CI.row(active_[k]).transpose();
    scale += std::abs(mu[ne + k]) * qp.CI.row(active_[k]).lpNorm<Eigen::Infinity>();
  }
  if (!(gt_.lpNorm<Eigen::Infinity>() <= 1e-9 * (1.0 + scale))) return false;
  multiplier_.head(na) = mu.tail(na);
  return true;
}

QPStatus WarmStartQPSolver::solve(const DenseQP& qp, VectorX& x) noexcept {
  warm_ = have_guess_ && try_guess(qp, x);
  if (warm_) return QPStatus::Optimal;
  const QPStatus st = cold_->solve(qp, x);
  have_guess_ = st == QPStatus::Optimal;
  active_.clear();
  if (have_guess_) {
    const int n_active = std::min(cold_->active_set_size() - n_eq_, static_cast<int>(active_.capacity()));
    for (int k = 0; k < n_active; ++k) {
      active_.push_back(cold_->active_inequality(k));
      multiplier_[k] = cold_->active_multiplier(k);
    }
  }
  return st;
}

std::unique_ptr<DenseQPSolver> make_warm_started(std::unique_ptr<DenseQPSolver> cold) {
  return std::make_unique<WarmStartQPSolver>(std::move(cold));
}

}  // namespace legstiff
