// Ipopt backend of the planner: the NLP as an Ipopt TNLP, with a dense Jacobian and a limited-memory Hessian.
#include <IpIpoptApplication.hpp>
#include <IpTNLP.hpp>

#include "planner_problem.hpp"

namespace legstiff::planning_detail {
namespace {

class IpoptProblem : public Ipopt::TNLP {
 public:
  IpoptProblem(Problem& p, VectorX& x, std::vector<double>& history) : p_(p), x_(x), history_(history) {}

  bool get_nlp_info(Ipopt::Index& n, Ipopt::Index& m, Ipopt::Index& nnz_jac, Ipopt::Index& nnz_h,
                    IndexStyleEnum& style) override {
    n = p_.nx();
    m = p_.nc();
    nnz_jac = n * m;
    nnz_h = 0;
    style = C_STYLE;
    return true;
  }
  bool get_bounds_info(Ipopt::Index n, Ipopt::Number* xl, Ipopt::Number* xu, Ipopt::Index m, Ipopt::Number* gl,
                       Ipopt::Number* gu) override {
    const double big = 1e19;  // Ipopt's "no bound"
    for (int i = 0; i < n; ++i) {
      xl[i] = std::isfinite(p_.xlo()[i]) ? p_.xlo()[i] : -big;
      xu[i] = std::isfinite(p_.xhi()[i]) ? p_.xhi()[i] : big;
    }
    for (int i = 0; i < m; ++i) {
      gl[i] = std::isfinite(p_.lo()[i]) ? p_.lo()[i] : -big;
      gu[i] = std::isfinite(p_.hi()[i]) ? p_.hi()[i] : big;
    }
    return true;
  }
  bool get_starting_point(Ipopt::Index n, bool, Ipopt::Number* x, bool, Ipopt::Number*, Ipopt::Number*,
                          Ipopt::Index, bool, Ipopt::Number*) override {
    for (int i = 0; i < n; ++i) x[i] = x_[i];
    return true;
  }
  bool eval_f(Ipopt::Index, const Ipopt::Number* x, bool, Ipopt::Number& f) override {
    f = p_.objective(x);
    return true;
  }
  bool eval_grad_f(Ipopt::Index, const Ipopt::Number* x, bool, Ipopt::Number* g) override {
    p_.gradient(x, g);
    return true;
  }
  bool eval_g(Ipopt::Index, const Ipopt::Number* x, bool, Ipopt::Index, Ipopt::Number* g) override {
    p_.constraints(x, g);
    return true;
  }
  bool eval_jac_g(Ipopt::Index n, const Ipopt::Number* x, bool, Ipopt::Index m, Ipopt::Index, Ipopt::Index* iRow,
                  Ipopt::Index* jCol, Ipopt::Number* values) override {
    if (!values) {
      int k = 0;
      for (int i = 0; i < m; ++i)
        for (int j = 0; j < n; ++j) iRow[k] = i, jCol[k] = j, ++k;
      return true;
    }
    p_.jacobian(x, J_);
    int k = 0;
    for (int i = 0; i < m; ++i)
      for (int j = 0; j < n; ++j) values[k++] = J_(i, j);
    return true;
  }
  bool intermediate_callback(Ipopt::AlgorithmMode, Ipopt::Index, Ipopt::Number obj, Ipopt::Number, Ipopt::Number,
                             Ipopt::Number, Ipopt::Number, Ipopt::Number, Ipopt::Number, Ipopt::Number, Ipopt::Index,
                             const Ipopt::IpoptData*, Ipopt::IpoptCalculatedQuantities*) override {
    history_.push_back(obj);
    return true;
  }
  void finalize_solution(Ipopt::SolverReturn, Ipopt::Index n, const Ipopt::Number* x, const Ipopt::Number*,
                         const Ipopt::Number*, Ipopt::Index, const Ipopt::Number*, const Ipopt::Number*, Ipopt::Number,
                         const Ipopt::IpoptData*, Ipopt::IpoptCalculatedQuantities*) override {
    for (int i = 0; i < n; ++i) x_[i] = x[i];
  }

 private:
  Problem& p_;
  VectorX& x_;
  std::vector<double>& history_;
  MatrixX J_;
};

}  // namespace

BackendOutcome solve_with_ipopt(Problem& p, VectorX& x, const PlannerSettings& s, std::vector<double>& cost_history) {
  BackendOutcome r;
    Ipopt::SmartPtr<Ipopt::IpoptApplication> app = IpoptApplicationFactory();
    app->Options()->SetIntegerValue("print_level", 0);
    app->Options()->SetStringValue("sb", "yes");
    app->Options()->SetStringValue("hessian_approximation", "limited-memory");
    app->Options()->SetNumericValue("tol", s.tolerance);
    app->Options()->SetNumericValue("constr_viol_tol", 1e-10);
    app->Options()->SetNumericValue("acceptable_tol", 1e-8);
    app->Options()->SetNumericValue("acceptable_constr_viol_tol", 1e-10);
    app->Options()->SetIntegerValue("max_iter", s.max_iterations);
    app->Options()->SetStringValue("mu_strategy", "adaptive");
    app->Options()->SetNumericValue("bound_relax_factor", 0.0);
    if (app->Initialize() != Ipopt::Solve_Succeeded) throw Error("planner: Ipopt failed to initialise");
    Ipopt::SmartPtr<IpoptProblem> nlp = new IpoptProblem(p, x, cost_history);
    const Ipopt::ApplicationReturnStatus st = app->OptimizeTNLP(Ipopt::SmartPtr<Ipopt::TNLP>(GetRawPtr(nlp)));
    r.converged = st == Ipopt::Solve_Succeeded || st == Ipopt::Solved_To_Acceptable_Level;
    r.hit_limit = st == Ipopt::Maximum_Iterations_Exceeded;
    r.iterations = static_cast<int>(cost_history.size()) - 1;
    switch (st) {
      case Ipopt::Solve_Succeeded: r.message = "ipopt: solve succeeded"; break;
      case Ipopt::Solved_To_Acceptable_Level: r.message = "ipopt: solved to acceptable level"; break;
      case Ipopt::Infeasible_Problem_Detected: r.message = "ipopt: infeasible problem detected"; break;
      case Ipopt::Maximum_Iterations_Exceeded: r.message = "ipopt: maximum iterations exceeded"; break;
      default: r.message = "ipopt: return status " + std::to_string(static_cast<int>(st)); break;
    }
  return r;
}

}  // namespace legstiff::planning_detail
