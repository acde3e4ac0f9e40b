// Sparse factorisation M = L^T L of the joint-space inertia matrix along the kinematic tree (Featherstone's LTL):
// L_ij is non-zero only where dof j is an ancestor of dof i, so separate legs and arms never fill each other in.
#pragma once

#include <vector>

#include "legstiff/model.hpp"

namespace legstiff {

class MassFactorization {
 public:
  explicit MassFactorization(const Model& model);

  // Factorises M (symmetric; only ancestor pairs are read). False when M is not positive definite.
  bool compute(const MatrixX& M) noexcept;

  // x <- L^-T x. A column that is zero outside the ancestors of some dofs stays so: leaves are skipped cheaply.
  template <typename Vec>
  void solve_lt(Vec&& x) const noexcept {
    for (int i = n_ - 1; i >= 0; --i) {
      if (x[i] == 0.0) continue;
      x[i] /= L_(i, i);
      const double xi = x[i];
      for (int j = parent_[i]; j >= 0; j = parent_[j]) x[j] -= L_(i, j) * xi;
    }
  }
  // x <- L^-1 x.
  template <typename Vec>
  void solve_l(Vec&& x) const noexcept {
    for (int i = 0; i < n_; ++i) {
      double xi = x[i];
      for (int j = parent_[i]; j >= 0; j = parent_[j]) xi -= L_(i, j) * x[j];
      x[i] = xi / L_(i, i);
    }
  }
  // X <- L^-T X on all k columns of a row-major X (nv x k) at once. Column by column, each update of the chain
  // waits on the last; here each ancestor pair is one k-wide row update. Rows that are zero are skipped.
  void solve_lt_rows(Eigen::Ref<RowMatrixX> X) const noexcept;
  // X <- L^-1 X, likewise.
  void solve_l_rows(Eigen::Ref<RowMatrixX> X) const noexcept;
  // X <- M^-1 X, column by column.
  template <typename Derived>
  void solve_in_place(Eigen::MatrixBase<Derived>& X) const noexcept {
    for (Eigen::Index c = 0; c < X.cols(); ++c) {
      solve_lt(X.col(c));
      solve_l(X.col(c));
    }
  }

  const std::vector<int>& parents() const { return parent_; }  // parent dof of each dof, -1 at a root
  // L, row-major so that a dof's ancestors sit in one row.
  const RowMatrixX& factor() const { return L_; }

 private:
  int n_;
  std::vector<int> parent_;
  RowMatrixX L_;
};

}  // namespace legstiff
