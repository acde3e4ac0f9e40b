// NLopt backend of the planner: SLSQP on the same NLP, equalities and inequalities as two vector constraints.
#include <nlopt.hpp>

#include "planner_problem.hpp"

namespace legstiff::planning_detail {
namespace {

struct NloptContext {
  Problem* p;
  std::vector<double>* history;
  MatrixX J;
  VectorX c;
};

double nlopt_objective(unsigned n, const double* x, double* grad, void* data) {
  auto* ctx = static_cast<NloptContext*>(data);
  const double f = ctx->p->objective(x);
  if (grad) {
    ctx->p->gradient(x, grad);
    ctx->history->push_back(f);
  }
  (void)n;
  return f;
}

// Equalities c = lo (as c - lo = 0) and inequalities lo <= c (as lo - c <= 0) from the shared layout.
void nlopt_constraints(unsigned m, double* result, unsigned n, const double* x, double* grad, void* data, bool eq) {
  auto* ctx = static_cast<NloptContext*>(data);
  Problem& p = *ctx->p;
  ctx->c.resize(p.nc());
  p.constraints(x, ctx->c.data());
  const int begin = eq ? 0 : p.n_equalities();
  for (unsigned i = 0; i < m; ++i) result[i] = eq ? ctx->c[begin + i] - p.lo()[begin + i] : p.lo()[begin + i] - ctx->c[begin + i];
  if (grad) {
    p.jacobian(x, ctx->J);
    for (unsigned i = 0; i < m; ++i)
      for (unsigned j = 0; j < n; ++j) grad[i * n + j] = (eq ? 1.0 : -1.0) * ctx->J(begin + i, j);
  }
}

void nlopt_eq(unsigned m, double* r, unsigned n, const double* x, double* g, void* d) { nlopt_constraints(m, r, n, x, g, d, true); }
void nlopt_in(unsigned m, double* r, unsigned n, const double* x, double* g, void* d) { nlopt_constraints(m, r, n, x, g, d, false); }

}  // namespace

BackendOutcome solve_with_nlopt(Problem& p, VectorX& x, const PlannerSettings& s, std::vector<double>& cost_history) {
  BackendOutcome r;
    nlopt::opt opt(nlopt::LD_SLSQP, static_cast<unsigned>(p.nx()));
    NloptContext ctx{&p, &cost_history, MatrixX(), VectorX()};
    std::vector<double> lb(p.nx()), ub(p.nx());
    for (int i = 0; i < p.nx(); ++i) lb[i] = p.xlo()[i], ub[i] = p.xhi()[i];
    opt.set_lower_bounds(lb);
    opt.set_upper_bounds(ub);
    opt.set_min_objective(nlopt_objective, &ctx);
    opt.add_equality_mconstraint(nlopt_eq, &ctx, std::vector<double>(p.n_equalities(), 1e-12));
    opt.add_inequality_mconstraint(nlopt_in, &ctx, std::vector<double>(p.nc() - p.n_equalities(), 1e-12));
    opt.set_ftol_rel(1e-14);
    opt.set_xtol_rel(1e-14);
    opt.set_maxeval(20 * s.max_iterations);
    std::vector<double> xv(x.data(), x.data() + x.size());
    double f = 0.0;
    try {
      const nlopt::result res = opt.optimize(xv, f);
      // Only a convergence test is a solution; the evaluation or time limit is not, whatever the residuals say.
      r.converged = res == nlopt::SUCCESS || res == nlopt::FTOL_REACHED || res == nlopt::XTOL_REACHED;
      r.hit_limit = res == nlopt::MAXEVAL_REACHED || res == nlopt::MAXTIME_REACHED;
      r.message = "nlopt slsqp: result " + std::to_string(static_cast<int>(res));
    } catch (const nlopt::roundoff_limited&) {
      // SLSQP stopped on round-off before its tests held: not a certified optimum, so not SOLVED.
      r.message = "nlopt slsqp: roundoff limited";
    } catch (const std::exception& e) {
      r.message = std::string("nlopt slsqp: ") + e.what();
    }
    x = Eigen::Map<VectorX>(xv.data(), p.nx());
    r.iterations = static_cast<int>(cost_history.size());
  return r;
}

}  // namespace legstiff::planning_detail
