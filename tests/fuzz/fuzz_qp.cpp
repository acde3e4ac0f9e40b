// libFuzzer target: the bytes become a small QP with a diagonal H (sizes, H, g, the rows, their offsets, on a grid
// of sixteenths, so that duplicated, opposed and dependent rows are common), solved by the diagonal dual solver and
// by eiquadprog. Findings: a crash or sanitizer report; an Optimal answer that is not finite, misses a row or is
// not a KKT point with the solver's own active set and multipliers; Infeasible where eiquadprog finds a point that
// meets every row. (Objectives are not compared: a point of eiquadprog's within a row's rounding of it gains the
// row's multiplier times that, which at 3e7 is more than any tolerance.)
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>

#include "legstiff/diagonal_dual_solver.hpp"

namespace {

struct Bytes {
  const uint8_t* p;
  size_t n;
  int next() {  // 0 once the bytes run out
    if (n == 0) return 0;
    --n;
    return *p++;
  }
  double entry() { return (static_cast<int>(next()) - 128) / 16.0; }  // -8 to 7.9375 by sixteenths
};

// Every row met to `rel` of its terms at x, and with `from_start` at the unconstrained minimum -H^-1 g too, where a
// dual method starts (its steps from there round in proportion); false otherwise.
bool meets_rows(const legstiff::DenseQP& qp, const legstiff::VectorX& x, double rel, bool from_start) {
  legstiff::VectorX reach = x.cwiseAbs();
  if (from_start) reach += qp.g.cwiseQuotient(qp.H.diagonal()).cwiseAbs();
  for (int i = 0; i < qp.n_eq(); ++i) {
    const double scale = 1.0 + std::abs(qp.ce0[i]) + qp.CE.row(i).cwiseAbs().dot(reach);
    if (!(std::abs(qp.CE.row(i).dot(x) + qp.ce0[i]) <= rel * scale)) return false;
  }
  for (int i = 0; i < qp.n_in(); ++i) {
    const double scale = 1.0 + std::abs(qp.ci0[i]) + qp.CI.row(i).cwiseAbs().dot(reach);
    if (!(qp.CI.row(i).dot(x) + qp.ci0[i] >= -rel * scale)) return false;
  }
  return true;
}

// The KKT conditions of an optimal answer, to 1e-8 of their terms (those at the start -H^-1 g included): each active
// row tight, its multiplier >= 0, and H x + g - CI_A^T mu_A in the span of CE's rows (the equalities' multipliers
// are not reported: a least-squares fit takes them).
bool kkt_holds(const legstiff::DenseQP& qp, const legstiff::VectorX& x, const legstiff::DenseQPSolver& s) {
  using legstiff::VectorX;
  const VectorX start = qp.g.cwiseQuotient(qp.H.diagonal()).cwiseAbs();
  VectorX residual = qp.H * x + qp.g;
  double terms = 1.0 + qp.g.lpNorm<Eigen::Infinity>() +
                 qp.H.diagonal().cwiseProduct(x.cwiseAbs() + start).lpNorm<Eigen::Infinity>();
  for (int k = 0; k < s.active_set_size() - qp.n_eq(); ++k) {
    const int row = s.active_inequality(k);
    const double mu = s.active_multiplier(k), row_terms = 1.0 + std::abs(qp.ci0[row]) +
                                                           qp.CI.row(row).cwiseAbs().dot(x.cwiseAbs() + start);
    if (!(mu >= -1e-8 * (1.0 + std::abs(mu)))) return false;
    if (!(std::abs(qp.CI.row(row).dot(x) + qp.ci0[row]) <= 1e-8 * row_terms)) return false;
    residual -= mu * qp.CI.row(row).transpose();
    terms += std::abs(mu) * qp.CI.row(row).lpNorm<Eigen::Infinity>();
  }
  if (qp.n_eq() > 0) {
    const VectorX mu_e = qp.CE.transpose().colPivHouseholderQr().solve(residual);
    for (int e = 0; e < qp.n_eq(); ++e) terms += std::abs(mu_e[e]) * qp.CE.row(e).lpNorm<Eigen::Infinity>();
    residual -= qp.CE.transpose() * mu_e;
  }
  return residual.lpNorm<Eigen::Infinity>() <= 1e-8 * terms;
}

[[noreturn]] void finding(const char* what) {
  std::fprintf(stderr, "%s\n", what);
  std::abort();
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace legstiff;
  Bytes b{data, size};
  const int n = 1 + b.next() % 8, n_eq = b.next() % 4 % n, n_in = b.next() % 13;
  DenseQP qp;
  qp.resize(n, n_eq, n_in);
  // 2^-10 to 2^10: conditioned up to 1e6, as the relaxed QP's slack weight makes it.
  for (int i = 0; i < n; ++i) qp.H(i, i) = std::ldexp(1.0, b.next() % 21 - 10);
  for (int i = 0; i < n; ++i) qp.g[i] = b.entry();
  for (int i = 0; i < n_eq; ++i) {
    for (int j = 0; j < n; ++j) qp.CE(i, j) = b.entry();
    qp.ce0[i] = b.entry();
  }
  for (int i = 0; i < n_in; ++i) {
    const int kind = b.next() % 4;  // a fresh row, a copy of the last, its opposite, or a bound
    if (i > 0 && kind == 1) qp.CI.row(i) = qp.CI.row(i - 1);
    else if (i > 0 && kind == 2) qp.CI.row(i) = -qp.CI.row(i - 1);
    else if (kind == 3) qp.CI(i, b.next() % n) = b.entry();
    else
      for (int j = 0; j < n; ++j) qp.CI(i, j) = b.entry();
    qp.ci0[i] = b.entry();
  }
  auto ours = make_diagonal_dual_solver(), reference = make_eiquadprog_solver();
  ours->reserve(n, n_eq, n_in);
  reference->reserve(n, n_eq, n_in);
  VectorX x = VectorX::Zero(n), x_ref = VectorX::Zero(n);
  const QPStatus st = ours->solve(qp, x);
  if (st == QPStatus::Optimal) {
    if (!(x.allFinite() && meets_rows(qp, x, 1e-8, true))) finding("optimal but misses a row");
    if (!kkt_holds(qp, x, *ours)) finding("optimal but not a KKT point");
  }
  // eiquadprog's answer counts only where it meets every row, strictly (its own stop is looser than ours), and is of
  // a sane size: on an empty set eiquadprog can return a point of 1e16 whose rows cancel to within their terms'
  // rounding.
  const bool ref_point = reference->solve(qp, x_ref) == QPStatus::Optimal && x_ref.allFinite() &&
                         x_ref.lpNorm<Eigen::Infinity>() < 1e9 && meets_rows(qp, x_ref, 1e-10, false);
  if (!ref_point) return 0;
  if (st == QPStatus::Infeasible) finding("infeasible, but eiquadprog found a point");
  return 0;
}
