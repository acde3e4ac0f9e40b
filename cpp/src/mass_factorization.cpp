#include "legstiff/mass_factorization.hpp"

#include <cmath>

namespace legstiff {

MassFactorization::MassFactorization(const Model& model) : n_(model.nv()), parent_(model.nv(), -1) {
  L_.setZero(model.nv(), model.nv());
  // A joint's dofs form a chain; its first dof hangs below the last dof of the nearest moving ancestor.
  std::vector<int> last_dof(model.nbodies(), -1);
  for (int b = 0; b < model.nbodies(); ++b) {
    const Body& body = model.bodies()[b];
    int above = body.parent >= 0 ? last_dof[body.parent] : -1;
    for (int k = body.idx_v; k < body.idx_v + body.nv; ++k) {
      parent_[k] = above;
      above = k;
    }
    last_dof[b] = above;
  }
}

bool MassFactorization::compute(const MatrixX& M) noexcept {
  for (int i = 0; i < n_; ++i) {
    L_(i, i) = M(i, i);
    for (int j = parent_[i]; j >= 0; j = parent_[j]) L_(i, j) = M(i, j);
  }
  // From the leaves up: L_kk = sqrt(H_kk), L_ki = H_ki / L_kk, then remove row k from its ancestors.
  for (int k = n_ - 1; k >= 0; --k) {
    if (!(L_(k, k) > 0.0) || !std::isfinite(L_(k, k))) return false;
    const double a = std::sqrt(L_(k, k));
    L_(k, k) = a;
    for (int i = parent_[k]; i >= 0; i = parent_[i]) L_(k, i) /= a;
    for (int i = parent_[k]; i >= 0; i = parent_[i]) {
      const double lki = L_(k, i);
      for (int j = i; j >= 0; j = parent_[j]) L_(i, j) -= lki * L_(k, j);
    }
  }
  return true;
}

void MassFactorization::solve_lt_rows(Eigen::Ref<RowMatrixX> X) const noexcept {
  const Eigen::Index k = X.cols(), stride = X.outerStride();
  for (int i = n_ - 1; i >= 0; --i) {
    double* xi = X.data() + i * stride;
    bool zero = true;
    for (Eigen::Index c = 0; c < k && zero; ++c) zero = xi[c] == 0.0;
    if (zero) continue;
    const double lii = L_(i, i);
    for (Eigen::Index c = 0; c < k; ++c) xi[c] /= lii;
    for (int j = parent_[i]; j >= 0; j = parent_[j]) {
      double* xj = X.data() + j * stride;
      const double l = L_(i, j);
      for (Eigen::Index c = 0; c < k; ++c) xj[c] -= l * xi[c];
    }
  }
}

void MassFactorization::solve_l_rows(Eigen::Ref<RowMatrixX> X) const noexcept {
  const Eigen::Index k = X.cols(), stride = X.outerStride();
  for (int i = 0; i < n_; ++i) {
    double* xi = X.data() + i * stride;
    for (int j = parent_[i]; j >= 0; j = parent_[j]) {
      const double* xj = X.data() + j * stride;
      const double l = L_(i, j);
      for (Eigen::Index c = 0; c < k; ++c) xi[c] -= l * xj[c];
    }
    const double lii = L_(i, i);
    for (Eigen::Index c = 0; c < k; ++c) xi[c] /= lii;
  }
}

}  // namespace legstiff
