// A warm start for any DenseQPSolver: the active set of the last optimal solve is tried first, as one KKT solve,
// and kept only if the KKT conditions verify it; otherwise the wrapped (cold) solver solves. A control loop's
// consecutive problems differ little, so their active sets mostly repeat (qpOASES' "hot start" does the same).
#pragma once

#include <memory>
#include <vector>

#include <Eigen/Cholesky>

#include "legstiff/qp_solver.hpp"

namespace legstiff {

class WarmStartQPSolver final : public DenseQPSolver {
 public:
  explicit WarmStartQPSolver(std::unique_ptr<DenseQPSolver> cold);

  void reserve(int n, int n_eq, int n_in) override;
  // Guessed set first: x from the equality-constrained QP on CE and the guessed rows of CI, accepted only if every
  // row of CI holds, CE holds, the guessed rows' multipliers are >= 0 and x is stationary (all to a relative
  // 1e-9). Convexity makes that the optimum. When signs or rows fail, up to kMaxCorrections primal-dual active-set
  // steps correct the set, each verified alike. Else the cold solver, whose active set becomes the next guess.
  // The KKT solve is Goldfarb-Idnani's range-space one: a QR of L^-1 A^T, never the squared A H^-1 A^T, and x
  // from the QR alone, not through the multipliers, which a relaxed QP's 1e6 slack weight makes huge. With a
  // diagonal H, guessed rows that bound a single variable fix it first, and the QR spans the rest only.
  QPStatus solve(const DenseQP& qp, VectorX& x) noexcept override;
  int iterations() const noexcept override { return warm_ ? 0 : cold_->iterations(); }
  int active_set_size() const noexcept override { return n_eq_ + static_cast<int>(active_.size()); }
  int active_inequality(int k) const noexcept override { return active_[k]; }
  double active_multiplier(int k) const noexcept override { return multiplier_[k]; }
  const char* name() const noexcept override { return "warm-started"; }

  bool warm_started() const noexcept override { return warm_; }  // the last answer came from the guessed set
  // How many corrected sets the last solve tried after the last set; with warm_started(), the one that held.
  int corrections() const noexcept { return corrections_; }
  static constexpr int kMaxCorrections = 3;  // then the cold solver: past a few rows the set has moved too far

 private:
  bool shape_fits(const DenseQP& qp, const VectorX& x) const noexcept;  // the reserved shape; else cold only
  bool solve_guess(const DenseQP& qp, VectorX& x) noexcept;  // the KKT solve of active_: x, and mu_ of [CE; CI_active]
  // Holds: x and mu_ meet every KKT condition. SignsOrRows: only the multipliers' signs or the rows fail, and
  // violated_ marks the rows that do (a correction can follow). Refused: CE or stationarity fails.
  enum class GuessCheck { Holds, SignsOrRows, Refused };
  GuessCheck check_guess(const DenseQP& qp, const VectorX& x) noexcept;
  // One primal-dual active-set step on active_ from a SignsOrRows check; false when the set would not change.
  bool correct_guess(const DenseQP& qp) noexcept;
  // After a step whose joining rows the KKT solve refused: the step again with only the most violated joining.
  // False when at most one row joined.
  bool narrow_correction() noexcept;
  // Goldfarb-Idnani's range-space KKT solve on W = L^-1 A^T (n x m), t = b of the rows A x + b = 0 and gt = L^-1 g:
  // the multipliers mu (m) and L^T x (n). False when the rows are nearly dependent. Both solves below end here.
  bool range_space_core(Eigen::Ref<MatrixX> W, Eigen::Ref<VectorX> t, Eigen::Ref<VectorX> gt, Eigen::Ref<VectorX> mu,
                        Eigen::Ref<VectorX> x) noexcept;
  // The KKT solve of the guessed set: x, and the multipliers mu of [CE; CI_active] in that order.
  bool solve_range_space(const DenseQP& qp, VectorX& x, Eigen::Ref<VectorX> mu) noexcept;
  // Guessed rows with one nonzero coefficient, each on its own variable, are bounds: they fix that variable in x.
  // Returns how many; bound_, bound_col_, general_ and free_ hold the split.
  int split_bounds(const DenseQP& qp, VectorX& x) noexcept;
  // The KKT solve with the bounds' variables fixed (diagonal H): a QR over the free variables and the other rows
  // only. A relaxed QP against its torque limits has most of its active rows of that kind.
  bool solve_with_bounds_fixed(const DenseQP& qp, VectorX& x, Eigen::Ref<VectorX> mu) noexcept;
  bool factor_hessian(const MatrixX& H) noexcept;
  template <typename T>
  void solve_l(T&& x) const noexcept;   // x <- L^-1 x
  void solve_lt(VectorX& x) const noexcept;  // x <- L^-T x

  std::unique_ptr<DenseQPSolver> cold_;
  int n_eq_ = 0;
  std::vector<int> active_;     // the set being tried; after a solve, the solution's active rows (into CI)
  std::vector<int> guess_;      // the last optimal solve's active rows, kept across infeasible solves
  bool have_guess_ = false;     // some solve was optimal, so guess_ is worth trying
  VectorX multiplier_;          // the multipliers of active_ (the cold solver's, or the KKT solve's)
  MatrixX H_;                   // the H that H_factor_ factors; refactored only when H changes
  Eigen::LLT<MatrixX> H_factor_;
  bool H_valid_ = false;
  bool H_diagonal_ = false;     // then L = diag(sqrt(H_ii)) and its solves are scalings (the controller's QPs)
  VectorX inv_sqrt_h_;          // 1 / sqrt(H_ii) when diagonal
  MatrixX W_;                   // L^-1 A^T for the rows A = [CE; CI_active] (n x capacity), then its QR
  VectorX coeffs_;              // the QR's reflector coefficients (capacity)
  std::vector<Eigen::Index> reflector_lengths_;  // each reflector's nonzero length (capacity), for the vector products
  VectorX gt_, y_;              // L^-1 g, Q^T L^-1 g (n); gt_ is then the stationarity residual
  VectorX t_, mu_;              // R^-T b, the multipliers (capacity)
  VectorX ineq_;                // CI x + ci0 (n_in)
  VectorX ce_residual_;         // CE x (n_eq)
  std::vector<int> bound_, bound_col_;  // the guessed rows that are bounds (indices into active_), and their variable
  std::vector<int> general_;            // the other guessed rows (indices into active_)
  std::vector<int> free_;               // the variables no bound fixes
  std::vector<char> fixed_;             // per variable: whether a guessed bound fixes it (n)
  VectorX mu_reduced_;          // the KKT solves' multipliers in their W's column order, guessed rows first (capacity)
  VectorX xr_;                  // that solve's x over the free variables, before the scaling by L^-T (n)
  std::vector<char> row_in_guess_;     // per row of CI: in active_ (n_in)
  std::vector<char> violated_;         // per row of CI: violated by the last checked x (n_in)
  bool warm_ = false;
  int corrections_ = 0;
  int most_violated_ = -1;             // the last check's most violated row (relative to 1 + |ci0|), or -1
  int kept_ = 0;                       // the last correction's rows kept from the set before it
};

// The controller's default: eiquadprog, warm-started.
std::unique_ptr<DenseQPSolver> make_warm_started(std::unique_ptr<DenseQPSolver> cold);

}  // namespace legstiff
