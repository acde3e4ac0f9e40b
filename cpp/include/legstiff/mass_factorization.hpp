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
      for (const int* a = ancestors(i); a != ancestors(i + 1); ++a) x[*a] -= L_(i, *a) * xi;
    }
  }
  // x <- L^-1 x.
  template <typename Vec>
  void solve_l(Vec&& x) const noexcept {
    for (int i = 0; i < n_; ++i) {
      double xi = x[i];
      for (const int* a = ancestors(i); a != ancestors(i + 1); ++a) xi -= L_(i, *a) * x[*a];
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
  // The ancestors of dof i, nearest first, are ancestors(i) .. ancestors(i + 1): a flat list, so that the loops
  // over them do not wait on each parent's load (those of an ancestor are the tail of its descendant's).
  const int* ancestors(int i) const noexcept { return ancestor_list_.data() + ancestor_begin_[i]; }

  int n_;
  std::vector<int> parent_;
  std::vector<int> ancestor_list_, ancestor_begin_;  // (sum of depths), (n + 1)
  RowMatrixX L_;
};

}  // namespace legstiff
