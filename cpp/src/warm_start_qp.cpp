#include "legstiff/warm_start_qp.hpp"

#include "legstiff/finite.hpp"
#include "legstiff/householder.hpp"
#include "legstiff/small_product.hpp"
#include "legstiff/tolerance.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>

namespace legstiff {

WarmStartQPSolver::WarmStartQPSolver(std::unique_ptr<DenseQPSolver> cold) : cold_(std::move(cold)) {}

void WarmStartQPSolver::reserve(int n, int n_eq, int n_in) {
  cold_->reserve(n, n_eq, n_in);
  n_eq_ = n_eq;
  const int capacity = n_eq + n_in;
  active_.clear();
  active_.reserve(n_in);
  guess_.clear();
  guess_.reserve(n_in);
  multiplier_.setZero(n_in);
  H_.setZero(n, n);
  // Sized by a factorisation, not by LLT(n), which leaves its info uninitialised (UBSan: an invalid enum).
  H_factor_.compute(MatrixX::Identity(n, n));
  H_valid_ = false;
  inv_sqrt_h_.setZero(n);
  W_.setZero(n, capacity);
  coeffs_.setZero(capacity);
  reflector_lengths_.assign(capacity, 0);
  gt_.setZero(n);
  y_.setZero(n);
  t_.setZero(capacity);
  mu_.setZero(capacity);
  ineq_.setZero(n_in);
  ce_residual_.setZero(n_eq);
  bound_.clear(), bound_col_.clear(), general_.clear(), free_.clear();
  bound_.reserve(n_in), bound_col_.reserve(n_in), general_.reserve(n_in), free_.reserve(n);
  fixed_.assign(n, 0);
  row_in_guess_.assign(n_in, 0);
  violated_.assign(n_in, 0);
  mu_reduced_.setZero(capacity);
  xr_.setZero(n);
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

bool WarmStartQPSolver::shape_fits(const DenseQP& qp, const VectorX& x) const noexcept {
  const int n = qp.n();
  return n == H_.rows() && qp.H.cols() == n && qp.n_eq() == n_eq_ && qp.n_in() == ineq_.size() && x.size() == n;
}

bool WarmStartQPSolver::solve_guess(const DenseQP& qp, VectorX& x) noexcept {
  const int ne = qp.n_eq(), m = ne + static_cast<int>(active_.size());
  if (m > qp.n()) return false;
  // H rarely changes between solves; a bytewise compare says it did not, at memcpy speed.
  const bool same_h = H_valid_ && std::memcmp(H_.data(), qp.H.data(), sizeof(double) * H_.size()) == 0;
  if (!same_h && !factor_hessian(qp.H)) return false;
  auto mu = mu_.head(m);
  if (H_diagonal_ && split_bounds(qp, x) > 0) {
    if (!solve_with_bounds_fixed(qp, x, mu)) return false;
  } else if (!solve_range_space(qp, x, mu)) {
    return false;
  }
  return all_finite(x);
}

bool WarmStartQPSolver::correct_guess(const DenseQP& qp) noexcept {
  // One primal-dual active-set step: the guessed rows with a negative multiplier leave, and the rows the guessed
  // x violates join (violated_ and mu_ hold the last check's values). False when nothing would change.
  const int ne = qp.n_eq(), na = static_cast<int>(active_.size());
  int kept = 0;
  for (int k = 0; k < na; ++k) {
    if (mu_[ne + k] < 0.0) continue;
    active_[kept++] = active_[k];
  }
  const bool dropped = kept < na;
  active_.resize(kept);
  kept_ = kept;
  row_in_guess_.assign(row_in_guess_.size(), 0);
  for (int row : active_) row_in_guess_[row] = 1;
  for (int i = 0; i < qp.n_in(); ++i) {
    if (row_in_guess_[i] || !violated_[i]) continue;
    active_.push_back(i);  // within capacity: at most n_in distinct rows
  }
  return dropped || static_cast<int>(active_.size()) > kept;
}

bool WarmStartQPSolver::narrow_correction() noexcept {
  // Rows joining together can be dependent with each other and the rest (a foot's friction facets where they
  // meet its normal row), which the KKT solve refuses: then only the most violated joins, as a primal step would.
  if (static_cast<int>(active_.size()) <= kept_ + 1 || most_violated_ < 0 || row_in_guess_[most_violated_])
    return false;
  active_.resize(kept_);
  active_.push_back(most_violated_);
  return true;
}

WarmStartQPSolver::GuessCheck WarmStartQPSolver::check_guess(const DenseQP& qp, const VectorX& x) noexcept {
  const int ne = qp.n_eq(), na = static_cast<int>(active_.size());
  const auto mu = mu_.head(ne + na);
  // Verify every KKT condition, each row to 1e-9 of the terms it sums (so that a large entry of x elsewhere, such
  // as a relaxed QP's slack, loosens no row it does not enter): dual signs, rows, then stationarity, which the
  // construction gives only as exactly as R is conditioned. Each check first takes the tolerance without the
  // terms, which is tighter: passing it passes the full one, and the terms are summed only for a row it fails.
  // The dual signs and the rows are all checked, so that a failed guess leaves what correct_guess() needs.
  bool holds = true;
  most_violated_ = -1;
  double worst = 0.0;  // the most violated row's value over 1 + |ci0|
  const double mu_tol = 1e-9 * (1.0 + (na > 0 ? mu.tail(na).lpNorm<Eigen::Infinity>() : 0.0));
  for (int k = 0; k < na; ++k)
    if (!(mu[ne + k] >= -mu_tol)) holds = false;
  if (ne > 0) small_product_vector(qp.CE, x, ce_residual_);  // one product over CE's columns: its rows are strided
  for (int j = 0; j < ne; ++j) {
    const double residual = std::abs(ce_residual_[j] + qp.ce0[j]), tol = 1e-9 * (1.0 + std::abs(qp.ce0[j]));
    if (!within_tolerance(residual, tol, [&] { return 1e-9 * qp.CE.row(j).cwiseAbs().dot(x.cwiseAbs()); }))
      return GuessCheck::Refused;
  }
  const int c = qp.ci_width();
  small_product_vector(qp.CI.leftCols(c), x.head(c), ineq_);
  for (int i = 0; i < qp.n_in(); ++i) {
    const double value = ineq_[i] + qp.ci0[i], tol = 1e-9 * (1.0 + std::abs(qp.ci0[i]));
    const bool violated = !within_tolerance(
        -value, tol, [&] { return 1e-9 * qp.CI.row(i).head(c).cwiseAbs().dot(x.head(c).cwiseAbs()); });
    violated_[i] = violated;
    if (!violated) continue;
    holds = false;
    const double relative = value / (1.0 + std::abs(qp.ci0[i]));
    if (most_violated_ < 0 || relative < worst) most_violated_ = i, worst = relative;
  }
  if (!holds) return GuessCheck::SignsOrRows;
  // H x + g - A^T mu = 0. The controller's H is diagonal, and then H x is a scaling.
  if (H_diagonal_)
    gt_ = qp.H.diagonal().cwiseProduct(x);
  else
    gt_.noalias() = qp.H * x;
  const double scale = gt_.lpNorm<Eigen::Infinity>() + qp.g.lpNorm<Eigen::Infinity>();
  gt_ += qp.g;
  small_product_vector(qp.CE.transpose(), mu.head(ne), gt_, ProductInto::Subtract);
  for (int k = 0; k < na; ++k) gt_.head(c).noalias() -= mu[ne + k] * qp.CI.row(active_[k]).head(c).transpose();
  const auto rows_terms = [&] {  // what the multipliers' rows add to the sum
    double rows_scale = 0.0;
    for (int j = 0; j < ne; ++j) rows_scale += std::abs(mu[j]) * qp.CE.row(j).lpNorm<Eigen::Infinity>();
    for (int k = 0; k < na; ++k)
      rows_scale += std::abs(mu[ne + k]) * qp.CI.row(active_[k]).head(c).lpNorm<Eigen::Infinity>();
    return 1e-9 * rows_scale;
  };
  if (!within_tolerance(gt_.lpNorm<Eigen::Infinity>(), 1e-9 * (1.0 + scale), rows_terms)) return GuessCheck::Refused;
  multiplier_.head(na) = mu.tail(na);
  return GuessCheck::Holds;
}

bool WarmStartQPSolver::range_space_core(Eigen::Ref<MatrixX> W, Eigen::Ref<VectorX> t, Eigen::Ref<VectorX> gt,
                                         Eigen::Ref<VectorX> mu, Eigen::Ref<VectorX> x) noexcept {
  // W = L^-1 A^T = Q [R; 0] for the rows A x + b = 0 (t holds b), gt = L^-1 g and y = Q^T gt:
  // R^T t = b, R mu = y_head - t, and L^T x = -Q [t; y_tail]. x is returned as L^T x; W and t are overwritten.
  const Eigen::Index n = W.rows(), m = W.cols();
  if (m == 0) {
    x = -gt;
    return true;
  }
  householder_qr_in_place(W, coeffs_.head(m), reflector_lengths_.data());
  // Nearly dependent rows (relative to the largest pivot, whatever the rows' scale): the multipliers would be
  // noise, so the cold solver decides.
  const auto pivots = W.topRows(m).diagonal().cwiseAbs();
  if (!(pivots.minCoeff() > 1e-10 * pivots.maxCoeff())) return false;
  auto y = y_.head(n);
  y = gt;
  apply_householder_qt(W, coeffs_.head(m), y, reflector_lengths_.data());
  solve_r_transpose(W, t);
  mu = y.head(m) - t;
  solve_r(W, mu);
  x.head(m) = -t;
  x.tail(n - m) = -y.tail(n - m);
  apply_householder_q(W, coeffs_.head(m), x, reflector_lengths_.data());
  return true;
}

bool WarmStartQPSolver::solve_range_space(const DenseQP& qp, VectorX& x, Eigen::Ref<VectorX> mu) noexcept {
  // The guessed rows first, then CE: the relaxed QP's rows on tau alone end in zeros over its slack, and factored
  // first their reflectors stop there (householder_qr_in_place), and no slack row fills in before CE's own
  // reflectors, which then span fewer rows. Any order gives the same solution, up to rounding.
  const int ne = qp.n_eq(), na = static_cast<int>(active_.size()), m = ne + na;
  auto W = W_.leftCols(m);
  if (H_diagonal_) {  // L^-1 is a scaling: applied as the rows are gathered, not in a second pass
    const int n = qp.n(), c = qp.ci_width();
    for (int k = 0; k < na; ++k) {
      for (int i = 0; i < c; ++i) W(i, k) = qp.CI(active_[k], i) * inv_sqrt_h_[i];
      for (int i = c; i < n; ++i) W(i, k) = 0.0;
    }
    for (int j = 0; j < ne; ++j)
      for (int i = 0; i < n; ++i) W(i, na + j) = qp.CE(j, i) * inv_sqrt_h_[i];
  } else {
    for (int k = 0; k < na; ++k) W.col(k) = qp.CI.row(active_[k]).transpose();
    for (int j = 0; j < ne; ++j) W.col(na + j) = qp.CE.row(j).transpose();
    solve_l(W);
  }
  gt_ = qp.g;
  solve_l(gt_);
  auto t = t_.head(m);
  for (int k = 0; k < na; ++k) t[k] = qp.ci0[active_[k]];
  for (int j = 0; j < ne; ++j) t[na + j] = qp.ce0[j];
  auto mu_w = mu_reduced_.head(m);  // in W's order
  if (!range_space_core(W, t, gt_, mu_w, x)) return false;
  mu.head(ne) = mu_w.tail(ne);
  mu.tail(na) = mu_w.head(na);
  solve_lt(x);
  return true;
}

int WarmStartQPSolver::split_bounds(const DenseQP& qp, VectorX& x) noexcept {
  const int n = qp.n();
  std::fill(fixed_.begin(), fixed_.end(), 0);
  bound_.clear();
  bound_col_.clear();
  general_.clear();
  free_.clear();
  for (int k = 0; k < static_cast<int>(active_.size()); ++k) {
    const int row = active_[k];
    int col = -1, nonzeros = 0;
    for (int j = 0; j < qp.ci_width() && nonzeros < 2; ++j)
      if (qp.CI(row, j) != 0.0) col = j, ++nonzeros;
    if (nonzeros == 1 && !fixed_[col]) {  // a second bound on the same variable stays a general row
      fixed_[col] = 1;
      bound_.push_back(k);
      bound_col_.push_back(col);
      x[col] = -qp.ci0[row] / qp.CI(row, col);
    } else {
      general_.push_back(k);
    }
  }
  for (int j = 0; j < n; ++j)
    if (!fixed_[j]) free_.push_back(j);
  return static_cast<int>(bound_.size());
}

bool WarmStartQPSolver::solve_with_bounds_fixed(const DenseQP& qp, VectorX& x, Eigen::Ref<VectorX> mu) noexcept {
  // The fixed variables leave the problem (H is diagonal, so they do not couple to the rest through it): the
  // range-space solve of the free variables on CE and the general rows, their right-hand sides moved by the fixed
  // values; then each bound row's multiplier from stationarity on its own variable. The general rows come first,
  // as in solve_range_space.
  const int ne = qp.n_eq(), nf = static_cast<int>(free_.size()), ng = static_cast<int>(general_.size());
  const int mr = ne + ng;
  if (mr > nf) return false;
  auto W = W_.topLeftCorner(nf, mr);
  for (int i = 0; i < nf; ++i) {
    const int j = free_[i];
    for (int c = 0; c < ng; ++c) W(i, c) = qp.CI(active_[general_[c]], j) * inv_sqrt_h_[j];
    for (int e = 0; e < ne; ++e) W(i, ng + e) = qp.CE(e, j) * inv_sqrt_h_[j];
    gt_[i] = qp.g[j] * inv_sqrt_h_[j];
  }
  auto t = t_.head(mr);
  for (int c = 0; c < ng; ++c) t[c] = qp.ci0[active_[general_[c]]];
  for (int e = 0; e < ne; ++e) t[ng + e] = qp.ce0[e];
  for (std::size_t b = 0; b < bound_.size(); ++b) {
    const int j = bound_col_[b];
    for (int c = 0; c < ng; ++c) t[c] += qp.CI(active_[general_[c]], j) * x[j];
    for (int e = 0; e < ne; ++e) t[ng + e] += qp.CE(e, j) * x[j];
  }
  auto mur = mu_reduced_.head(mr);
  if (!range_space_core(W, t, gt_.head(nf), mur, xr_.head(nf))) return false;
  for (int i = 0; i < nf; ++i) x[free_[i]] = inv_sqrt_h_[free_[i]] * xr_[i];
  for (int e = 0; e < ne; ++e) mu[e] = mur[ng + e];
  for (int c = 0; c < ng; ++c) mu[ne + general_[c]] = mur[c];
  for (std::size_t b = 0; b < bound_.size(); ++b) {  // on the bound's variable j:
    const int k = bound_[b], j = bound_col_[b];       // H_jj x_j + g_j - CE_j^T mu_E - CI_Gj^T mu_G - a mu_k = 0
    double r = qp.H(j, j) * x[j] + qp.g[j];
    for (int e = 0; e < ne; ++e) r -= mu[e] * qp.CE(e, j);
    for (int c = 0; c < ng; ++c) r -= mu[ne + general_[c]] * qp.CI(active_[general_[c]], j);
    mu[ne + k] = r / qp.CI(active_[k], j);
  }
  return true;
}

QPStatus WarmStartQPSolver::solve(const DenseQP& qp, VectorX& x) noexcept {
  warm_ = false;
  corrections_ = 0;
  if (have_guess_ && shape_fits(qp, x)) {
    // The last optimal set first; when it fails on signs or rows only, a few corrected sets before the cold solver
    // (a changed set in a control loop is mostly the last one with a row or two in or out).
    active_ = guess_;  // within the reserved capacity
    while (true) {
      if (!solve_guess(qp, x)) {
        if (corrections_ > 0 && narrow_correction()) continue;  // the same step with one row joining, not all
        break;
      }
      const GuessCheck check = check_guess(qp, x);
      if (check == GuessCheck::Holds) {
        warm_ = true;
        guess_ = active_;
        return QPStatus::Optimal;
      }
      if (check == GuessCheck::Refused || corrections_ == kMaxCorrections || !correct_guess(qp)) break;
      ++corrections_;
    }
  }
  const QPStatus st = cold_->solve(qp, x);
  active_.clear();
  if (st != QPStatus::Optimal) return st;  // no set to report; the last optimal one stays the guess
  have_guess_ = true;
  const int n_active = std::min(cold_->active_set_size() - n_eq_, static_cast<int>(active_.capacity()));
  for (int k = 0; k < n_active; ++k) {
    active_.push_back(cold_->active_inequality(k));
    multiplier_[k] = cold_->active_multiplier(k);
  }
  guess_ = active_;
  return st;
}

std::unique_ptr<DenseQPSolver> make_warm_started(std::unique_ptr<DenseQPSolver> cold) {
  return std::make_unique<WarmStartQPSolver>(std::move(cold));
}

}  // namespace legstiff
