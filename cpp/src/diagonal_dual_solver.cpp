// Goldfarb and Idnani, "A numerically stable dual method for solving strictly convex quadratic programs" (1983),
// on the scaled problem min |y|^2 / 2 + gt^T y, y = D x, gt = D^-1 g, D = diag(sqrt(H_ii)): each row a becomes
// D^-1 a. The active rows' normals N (in y) are kept as N = J [R; 0], J orthogonal (it starts as the identity),
// R upper triangular; the primal step is z = J_2 J_2^T n and the dual one r = R^-1 J_1^T n for a row n.
#include "legstiff/diagonal_dual_solver.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <vector>

#include "legstiff/householder.hpp"
#include "legstiff/small_product.hpp"

namespace legstiff {
namespace {

class DiagonalDualSolver final : public DenseQPSolver {
 public:
  void reserve(int n, int n_eq, int n_in) override {
    n_ = n, n_eq_ = n_eq, n_in_ = n_in;
    H_seen_.setZero(n, n);
    H_valid_ = false;
    inv_d_.setZero(n);
    J_.setZero(n, n);
    R_.setZero(n, n);
    y_.setZero(n), x_.setZero(n), z_.setZero(n), d_.setZero(n), np_.setZero(n), r_.setZero(n), u_.setZero(n);
    active_.assign(n, 0);
    E_.setZero(n, n_eq);
    eq_coeffs_.setZero(n_eq), eq_norms_.setZero(n_eq), t_.setZero(n);
    eq_lengths_.assign(n_eq, 0);
    s_.setZero(n_in);
    state_.assign(n_in, kInactive);
  }

  QPStatus solve(const DenseQP& qp, VectorX& x) noexcept override;
  int iterations() const noexcept override { return iterations_; }
  int active_set_size() const noexcept override { return q_; }
  int active_inequality(int k) const noexcept override { return active_[n_eq_ + k]; }
  double active_multiplier(int k) const noexcept override { return u_[n_eq_ + k]; }
  const char* name() const noexcept override { return "diagonal-dual"; }

 private:
  // kExcluded: in the active rows' span and implied by them (to rounding), until the active set changes.
  enum : char { kInactive, kActive, kExcluded };
  // A row n (in y) counts as in the span of the active ones when what is left of it outside, |J_2^T n|, is below
  // this fraction of |n|: then no primal step can move along it (R would get a pivot of that size). The rotations
  // leave an exactly dependent row up to a few 1e-12 outside on rows scaled a thousandfold apart (found by
  // fuzz_qp), and a step of s / |J_2^T n|^2 along that would be 1e20 long.
  static constexpr double kDependent = 1e-9;
  static constexpr double kViolated = 1e-12;  // a row is violated below -kViolated (1 + |ci0| + |CI x|)
  static constexpr double kImplied = 1e-9;    // a dependent row's implied value, relative to its terms

  bool scale_from(const MatrixX& H) noexcept;     // inv_d_ from a diagonal positive H; false otherwise
  void step_direction() noexcept;                 // d = J^T np, z = J_2 d_2, r = R^-1 d_1 (np from gather_row)
  double outside_norm() const noexcept;           // |d_2|: np's part outside the active rows' span
  void add_active(int row, double multiplier) noexcept;  // R and J for np joining, from d
  void drop_active(int k) noexcept;               // the active row at position k leaves
  // The rotation (c, s) taking (a, b) to (h, 0); returns h. Both updates of J [R; 0] = N use it.
  static double givens(double a, double b, double& c, double& s) noexcept;
  void rotate_j_columns(int j, double c, double s) noexcept;  // (J_j, J_j+1) <- (c J_j + s J_j+1, c J_j+1 - s J_j)
  // np = D^-1 A.row(row)^T, whose entries from `width` on are zero; also notes np's nonzeros for step_direction.
  void gather_row(const MatrixX& A, int row, int width) noexcept;
  double active_offset(const DenseQP& qp, int k) const noexcept;  // b of the active row at position k
  void clear_exclusions() noexcept;
  bool join_equalities(const DenseQP& qp) noexcept;  // J, R, y and u with every equality active; false if dependent

  int n_ = 0, n_eq_ = 0, n_in_ = 0, q_ = 0, iterations_ = 0;
  int np_width_ = 0, np_single_ = -1;  // np is zero from np_width_ on; np_single_: its only nonzero, else -1
  MatrixX H_seen_;  // the H inv_d_ was taken from: a repeated H is compared, not scanned
  bool H_valid_ = false;
  VectorX inv_d_, y_, x_, z_, d_, np_, r_, u_, s_;
  MatrixX J_, R_;
  std::vector<int> active_;  // positions [0, n_eq) hold the equalities, then the active rows of CI
  MatrixX E_;                // the equalities' normals D^-1 CE^T (n x n_eq), then their Householder QR
  VectorX eq_coeffs_, eq_norms_, t_;
  std::vector<Eigen::Index> eq_lengths_;
  std::vector<char> state_;
  int excluded_ = 0;  // rows marked kExcluded
};

bool DiagonalDualSolver::scale_from(const MatrixX& H) noexcept {
  const std::size_t bytes = sizeof(double) * static_cast<std::size_t>(n_) * n_;
  if (H_valid_ && std::memcmp(H.data(), H_seen_.data(), bytes) == 0) return true;
  H_valid_ = false;
  for (int j = 0; j < n_; ++j)
    for (int i = 0; i < n_; ++i) {
      const double h = H(i, j);
      if (i != j && h != 0.0) return false;
      if (i == j && !(h > 0.0 && h < std::numeric_limits<double>::infinity())) return false;
    }
  for (int i = 0; i < n_; ++i) inv_d_[i] = 1.0 / std::sqrt(H(i, i));
  H_seen_ = H;
  H_valid_ = true;
  return true;
}

void DiagonalDualSolver::gather_row(const MatrixX& A, int row, int width) noexcept {
  int nonzeros = 0;
  for (int j = 0; j < width; ++j) {
    np_[j] = A(row, j) * inv_d_[j];
    if (np_[j] != 0.0) ++nonzeros, np_single_ = j;
  }
  for (int j = width; j < n_; ++j) np_[j] = 0.0;
  np_width_ = width;
  if (nonzeros != 1) np_single_ = -1;
}

void DiagonalDualSolver::step_direction() noexcept {
  // J's columns are contiguous: J^T np is one dot per column over np's leading nonzero part, z a combination of
  // the last n - q columns. A bound (torque limit) has one nonzero: d is then that row of J, scaled.
  if (np_single_ >= 0) {
    const double a = np_[np_single_];
    for (int c = 0; c < n_; ++c) d_[c] = a * J_(np_single_, c);
  } else {
    small_row_dots(J_.data(), n_, np_.data(), d_.data(), n_, np_width_);
  }
  if (q_ < n_)
    small_column_product(J_.data() + static_cast<Eigen::Index>(q_) * n_, n_, d_.data() + q_, z_.data(), n_, n_ - q_);
  else
    z_.setZero();
  r_.head(q_) = d_.head(q_);  // R r = d_1
  solve_r(R_, r_.head(q_));
}

double DiagonalDualSolver::outside_norm() const noexcept {
  double s = 0.0;
  for (int i = q_; i < n_; ++i) s += d_[i] * d_[i];
  return std::sqrt(s);
}

double DiagonalDualSolver::givens(double a, double b, double& c, double& s) noexcept {
  const double h = std::sqrt(a * a + b * b);  // no overflow at these scales
  c = a / h, s = b / h;
  return h;
}

void DiagonalDualSolver::rotate_j_columns(int j, double c, double s) noexcept {
  double* p = J_.data() + static_cast<Eigen::Index>(j) * n_;
  double* q = p + n_;
  for (int k = 0; k < n_; ++k) {
    const double t1 = p[k], t2 = q[k];
    p[k] = c * t1 + s * t2;
    q[k] = c * t2 - s * t1;
  }
}

void DiagonalDualSolver::add_active(int row, double multiplier) noexcept {
  // Rotations of J's columns from the last to q's zero d below position q, so that J_1^T np fills R's new column.
  for (int j = n_ - 1; j > q_; --j) {
    if (d_[j] == 0.0) continue;
    double c, s;
    d_[j - 1] = givens(d_[j - 1], d_[j], c, s);
    d_[j] = 0.0;
    rotate_j_columns(j - 1, c, s);
  }
  for (int i = 0; i <= q_; ++i) R_(i, q_) = d_[i];
  active_[q_] = row;
  u_[q_] = multiplier;
  ++q_;
}

void DiagonalDualSolver::drop_active(int k) noexcept {
  // R without its column k is upper Hessenberg from k on; rotations of rows j, j + 1 (and of J's columns j, j + 1,
  // which keeps J [R; 0] = N) restore the triangle.
  for (int i = k; i + 1 < q_; ++i) {
    active_[i] = active_[i + 1];
    u_[i] = u_[i + 1];
    for (int r = 0; r <= i + 1; ++r) R_(r, i) = R_(r, i + 1);
  }
  --q_;
  for (int j = k; j < q_; ++j) {
    if (R_(j + 1, j) == 0.0) continue;
    double c, s;
    R_(j, j) = givens(R_(j, j), R_(j + 1, j), c, s);
    R_(j + 1, j) = 0.0;
    for (int l = j + 1; l < q_; ++l) {
      const double t1 = R_(j, l), t2 = R_(j + 1, l);
      R_(j, l) = c * t1 + s * t2;
      R_(j + 1, l) = c * t2 - s * t1;
    }
    rotate_j_columns(j, c, s);
  }
}

QPStatus DiagonalDualSolver::solve(const DenseQP& qp, VectorX& x) noexcept {
  iterations_ = 0;
  q_ = 0;
  if (qp.n() != n_ || qp.H.cols() != n_ || qp.g.size() != n_ || qp.n_eq() != n_eq_ || qp.ce0.size() != n_eq_ ||
      qp.CE.cols() != n_ || qp.n_in() != n_in_ || qp.ci0.size() != n_in_ || qp.CI.cols() != n_ || x.size() != n_ ||
      !scale_from(qp.H))
    return QPStatus::Error;
  const int width = qp.ci_width();
  const int max_steps = 10 * (n_ + n_eq_ + n_in_) + 10;
  if (!join_equalities(qp)) return QPStatus::Error;  // dependent equality rows
  std::fill(state_.begin(), state_.end(), kInactive);
  excluded_ = 0;
  while (true) {
    // Step 1: the most violated inactive row; none, and y is the optimum.
    for (int i = 0; i < n_; ++i) x_[i] = y_[i] * inv_d_[i];
    s_ = qp.ci0;
    small_column_product(qp.CI.data(), qp.CI.outerStride(), x_.data(), s_.data(), n_in_, width, ProductInto::Add);
  pick:
    int p = -1;
    double worst = 0.0;
    for (int i = 0; i < n_in_; ++i) {
      if (!(s_[i] < worst) || state_[i] != kInactive) continue;  // most rows hold: one comparison each
      const double tol = kViolated * (1.0 + std::abs(qp.ci0[i]) + std::abs(s_[i] - qp.ci0[i]));
      if (s_[i] < -tol) worst = s_[i], p = i;
    }
    if (p < 0) {
      x = x_;
      return QPStatus::Optimal;
    }
    gather_row(qp.CI, p, width);
    double s_p = s_[p], u_p = 0.0;  // the joining row's value and its multiplier as it grows
    // Step 2: along z and r until row p holds (it joins) or an active row's multiplier reaches zero (it leaves).
    while (true) {
      if (++iterations_ > max_steps) return QPStatus::MaxIterations;
      step_direction();
      const double outside = outside_norm();
      const bool primal = outside > kDependent * np_.norm();
      if (!primal && u_p == 0.0) {
        // Row p is a combination sum_k r_k n_k of the active rows, which hold with equality: its value there is
        // b_p - sum_k r_k b_k whatever y. When that is not negative, its violation is the rounding of the steps
        // so far (a row repeated, or an equality's copy), and it is passed over until the active set changes.
        double implied = qp.ci0[p], terms = 1.0 + std::abs(qp.ci0[p]);
        for (int k = 0; k < q_; ++k) {
          const double rb = r_[k] * active_offset(qp, k);
          implied -= rb, terms += std::abs(rb);
        }
        if (implied >= -kImplied * terms) {
          state_[p] = kExcluded;
          ++excluded_;
          goto pick;
        }
      }
      int leave = -1;
      double t1 = std::numeric_limits<double>::infinity();
      for (int k = n_eq_; k < q_; ++k)
        if (r_[k] > 0.0 && u_[k] / r_[k] < t1) t1 = u_[k] / r_[k], leave = k;
      const double t2 = primal ? -s_p / (outside * outside) : std::numeric_limits<double>::infinity();
      const double t = std::min(t1, t2);
      // No step in either space: row p and the active rows that oppose it admit no point (Farkas).
      if (!(t < std::numeric_limits<double>::infinity())) return QPStatus::Infeasible;
      if (primal) y_ += t * z_;
      for (int k = 0; k < q_; ++k) u_[k] -= t * r_[k];
      u_p += t;
      clear_exclusions();  // the active set changes below
      if (primal && t == t2) {
        add_active(p, u_p);
        state_[p] = kActive;
        break;
      }
      state_[active_[leave]] = kInactive;
      drop_active(leave);
      if (primal) {  // a partial step: row p is still violated, by less
        for (int i = 0; i < n_; ++i) x_[i] = y_[i] * inv_d_[i];
        s_p = qp.ci0[p];
        for (int j = 0; j < width; ++j) s_p += qp.CI(p, j) * x_[j];
      }
    }
  }
}

bool DiagonalDualSolver::join_equalities(const DenseQP& qp) noexcept {
  // All at once rather than a row at a time: the normals' QR, N = Q [R; 0], gives J = Q and R, where a Givens
  // sweep per row costs twice as much on the relaxed QP's 13 rows. With gt = D^-1 g and v = R^-T b, the point is
  // y = -Q [v; Q_2^T gt] (N^T y = -b, and y + gt in the span of N), and R u = Q_1^T gt - v.
  for (int i = 0; i < n_; ++i) y_[i] = -qp.g[i] * inv_d_[i];  // the unconstrained minimum
  J_.setIdentity();
  if (n_eq_ == 0) return true;
  if (n_eq_ > n_) return false;
  auto N = E_.leftCols(n_eq_);
  for (int e = 0; e < n_eq_; ++e) {
    for (int i = 0; i < n_; ++i) N(i, e) = qp.CE(e, i) * inv_d_[i];
    eq_norms_[e] = N.col(e).norm();
  }
  householder_qr_in_place(N, eq_coeffs_, eq_lengths_.data());
  for (int e = 0; e < n_eq_; ++e)  // a pivot that small: the row is (nearly) a combination of the ones before
    if (!(std::abs(N(e, e)) > kDependent * eq_norms_[e])) return false;
  form_householder_q(N, eq_coeffs_, J_);
  for (int j = 0; j < n_eq_; ++j)
    for (int i = 0; i <= j; ++i) R_(i, j) = N(i, j);
  t_ = -y_;  // gt
  apply_householder_qt(N, eq_coeffs_, t_, eq_lengths_.data());
  auto v = r_.head(n_eq_);
  v = qp.ce0;
  solve_r_transpose(N, v);
  auto u = u_.head(n_eq_);
  u = t_.head(n_eq_) - v;
  solve_r(N, u);
  t_.head(n_eq_) = v;
  t_ *= -1.0;
  y_ = t_;
  apply_householder_q(N, eq_coeffs_, y_, eq_lengths_.data());
  for (int e = 0; e < n_eq_; ++e) active_[e] = -1 - e;
  q_ = n_eq_;
  return true;
}

double DiagonalDualSolver::active_offset(const DenseQP& qp, int k) const noexcept {
  const int row = active_[k];
  return row < 0 ? qp.ce0[-1 - row] : qp.ci0[row];
}

void DiagonalDualSolver::clear_exclusions() noexcept {
  if (excluded_ == 0) return;
  for (char& st : state_)
    if (st == kExcluded) st = kInactive;
  excluded_ = 0;
}

}  // namespace

std::unique_ptr<DenseQPSolver> make_diagonal_dual_solver() { return std::make_unique<DiagonalDualSolver>(); }

}  // namespace legstiff
