#include <eiquadprog/eiquadprog-fast.hpp>

#include "legstiff/qp_solver.hpp"

namespace legstiff {

void DenseQP::resize(int n, int n_eq, int n_in) {
  H = MatrixX::Zero(n, n);
  g = VectorX::Zero(n);
  CE = MatrixX::Zero(n_eq, n);
  ce0 = VectorX::Zero(n_eq);
  CI = MatrixX::Zero(n_in, n);
  ci0 = VectorX::Zero(n_in);
}

const char* to_string(QPStatus s) {
  switch (s) {
    case QPStatus::Optimal: return "optimal";
    case QPStatus::Infeasible: return "infeasible";
    case QPStatus::MaxIterations: return "max-iterations";
    case QPStatus::Error: return "error";
  }
  return "unknown";
}

namespace {

class EiquadprogSolver final : public DenseQPSolver {
 public:
  void reserve(int n, int n_eq, int n_in) override {
    solver_.reset(n, n_eq, n_in);
    n_eq_ = n_eq;
  }
  QPStatus solve(const DenseQP& qp, VectorX& x) noexcept override {
    using eiquadprog::solvers::EiquadprogFast_status;
    const EiquadprogFast_status st = solver_.solve_quadprog(qp.H, qp.g, qp.CE, qp.ce0, qp.CI, qp.ci0, x);
    switch (st) {
      case eiquadprog::solvers::EIQUADPROG_FAST_OPTIMAL: return QPStatus::Optimal;
      // H is positive definite, so the primal is never unbounded: UNBOUNDED is eiquadprog's unbounded dual step,
      // i.e. no point meets the rows (x >= 1 with -x >= 1 gives it).
      case eiquadprog::solvers::EIQUADPROG_FAST_INFEASIBLE:
      case eiquadprog::solvers::EIQUADPROG_FAST_UNBOUNDED: return QPStatus::Infeasible;
      case eiquadprog::solvers::EIQUADPROG_FAST_MAX_ITER_REACHED: return QPStatus::MaxIterations;
      default: return QPStatus::Error;
    }
  }
  int iterations() const noexcept override { return solver_.getIteratios(); }
  int active_set_size() const noexcept override { return static_cast<int>(solver_.getActiveSetSize()); }
  // eiquadprog lists the equalities first in its active set, then inequality indices.
  int active_inequality(int k) const noexcept override { return solver_.getActiveSet()[n_eq_ + k]; }
  double active_multiplier(int k) const noexcept override { return solver_.getLagrangeMultipliers()[n_eq_ + k]; }
  const char* name() const noexcept override { return "eiquadprog-fast"; }

 private:
  eiquadprog::solvers::EiquadprogFast solver_;
  int n_eq_ = 0;
};

}  // namespace

std::unique_ptr<DenseQPSolver> make_eiquadprog_solver() { return std::make_unique<EiquadprogSolver>(); }

}  // namespace legstiff
