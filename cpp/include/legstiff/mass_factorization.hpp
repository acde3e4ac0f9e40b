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

  // x <- L^-T x. Entries that are zero are skipped, so a column that is zero outside the ancestors of some dofs
  // costs little: leaves are skipped cheaply.
  void solve_lt(Eigen::Ref<VectorX> x) const noexcept { lt_kernel<1>(x.data(), 1, 1); }
  // x <- L^-1 x.
  void solve_l(Eigen::Ref<VectorX> x) const noexcept { l_kernel<1>(x.data(), 1, 1); }
  // X <- L^-T X on all k columns of a row-major X (nv x k) at once. Column by column, each update of the chain
  // waits on the last; here each ancestor pair is one k-wide row update (at the fixed widths, summed in registers
  // by descendants). Rows that stay zero are skipped.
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

  // Y = L X (nv x k; X row-major, Y column-major, not overlapping): row i of Y sums L_ij X_j over dof i and its
  // ancestors j, in registers at the fixed widths. With a basis C as X, (L C)^T (L C) = C^T M C.
  void multiply_l(Eigen::Ref<const RowMatrixX> X, Eigen::Ref<MatrixX> Y) const noexcept;
  // Row r of Y (dofs.size() x k) = row dofs[r] of L^T X (X: nv x k): L_ij X_i over dof j = dofs[r] and its
  // descendants i.
  void multiply_lt_rows(const std::vector<int>& dofs, Eigen::Ref<const MatrixX> X, Eigen::Ref<MatrixX> Y) const noexcept;

  const std::vector<int>& parents() const { return parent_; }  // parent dof of each dof, -1 at a root
  // L, row-major so that a dof's ancestors sit in one row.
  const RowMatrixX& factor() const { return L_; }

 private:
  // The ancestors of dof i, nearest first, are ancestors(i) .. ancestors(i + 1): a flat list, so that the loops
  // over them do not wait on each parent's load (those of an ancestor are the tail of its descendant's).
  const int* ancestors(int i) const noexcept { return ancestor_list_.data() + ancestor_begin_[i]; }
  // The dofs that have dof j among their ancestors: descendants(j) .. descendants(j + 1).
  const int* descendants(int j) const noexcept { return descendant_list_.data() + descendant_begin_[j]; }
  // The one recurrence behind each pair of solves, on rows of k entries `stride` apart. Cols > 0 fixes k = Cols at
  // compile time, so the inner loop unrolls (the row solves dispatch the widths a stance gives: 2 or 3 per foot);
  // Cols = 0 takes k at run time.
  template <int Cols>
  void lt_kernel(double* X, Eigen::Index k, Eigen::Index stride) const noexcept;
  template <int Cols>
  void l_kernel(double* X, Eigen::Index k, Eigen::Index stride) const noexcept;

  template <int Cols>
  void l_product_kernel(const double* X, Eigen::Index ldx, double* Y, Eigen::Index ldy, Eigen::Index k) const noexcept;
  template <int Cols>
  void lt_product_kernel(const std::vector<int>& dofs, const double* X, Eigen::Index ldx, double* Y,
                         Eigen::Index ldy, Eigen::Index k) const noexcept;

  int n_;
  std::vector<int> parent_;
  std::vector<int> ancestor_list_, ancestor_begin_;  // (sum of depths), (n + 1)
  std::vector<int> descendant_list_, descendant_begin_;  // the same pairs by ancestor, (n + 1)
  RowMatrixX L_;
};

}  // namespace legstiff
