#include "legstiff/mass_factorization.hpp"

#include <cmath>
#include <type_traits>

#include "double_pair.hpp"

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
  ancestor_begin_.assign(n_ + 1, 0);
  for (int i = 0; i < n_; ++i) {
    ancestor_begin_[i] = static_cast<int>(ancestor_list_.size());
    for (int j = parent_[i]; j >= 0; j = parent_[j]) ancestor_list_.push_back(j);
  }
  ancestor_begin_[n_] = static_cast<int>(ancestor_list_.size());
  descendant_begin_.assign(n_ + 1, 0);
  for (int j : ancestor_list_) ++descendant_begin_[j + 1];
  for (int j = 0; j < n_; ++j) descendant_begin_[j + 1] += descendant_begin_[j];
  descendant_list_.resize(ancestor_list_.size());
  std::vector<int> next(descendant_begin_.begin(), descendant_begin_.end() - 1);
  for (int i = 0; i < n_; ++i)
    for (const int* a = ancestors(i); a != ancestors(i + 1); ++a) descendant_list_[next[*a]++] = i;
}

bool MassFactorization::compute(const MatrixX& M) noexcept {
  // On raw rows: with a model's few dofs per chain, Eigen's index arithmetic per entry outweighs the flops.
  const int n = n_;
  double* L = L_.data();
  const int* list = ancestor_list_.data();
  const int* begin = ancestor_begin_.data();
  for (int i = 0; i < n; ++i) {
    double* Li = L + i * n;
    const double* Mi = M.data() + static_cast<Eigen::Index>(i) * M.outerStride();  // column i of M: M(a, i) = M(i, a)
    Li[i] = Mi[i];
    for (const int* a = list + begin[i]; a != list + begin[i + 1]; ++a) Li[*a] = Mi[*a];
  }
  // From the leaves up: L_kk = sqrt(H_kk), L_ki = H_ki / L_kk, then remove row k from its ancestors.
  for (int k = n - 1; k >= 0; --k) {
    double* Lk = L + k * n;
    if (!(Lk[k] > 0.0) || !std::isfinite(Lk[k])) return false;
    const double a = std::sqrt(Lk[k]);
    Lk[k] = a;
    const int *first = list + begin[k], *last = list + begin[k + 1];
    for (const int* p = first; p != last; ++p) Lk[*p] /= a;
    for (const int* p = first; p != last; ++p) {  // i = *p; its ancestors are the rest of k's
      double* Li = L + *p * n;
      const double lki = Lk[*p];
      Li[*p] -= lki * lki;
      for (const int* q = p + 1; q != last; ++q) Li[*q] -= lki * Lk[*q];
    }
  }
  return true;
}

template <int Cols>
void MassFactorization::lt_kernel(double* X, Eigen::Index k_run, Eigen::Index stride) const noexcept {
  const Eigen::Index k = Cols > 0 ? Cols : k_run;
  if constexpr (Cols > 1) {
    // By rows, x_j = (b_j - sum over descendants i of L_ij x_i) / L_jj, summed in registers and stored once: the
    // update by ancestors below loads and stores the ancestor's row at every pair. A row whose b_j and
    // descendants' rows are all zero stays zero, unread (live[]; past kLive dofs every row counts as live).
    constexpr int kLive = 256;
    bool live[kLive] = {};
    for (int j = n_ - 1; j >= 0; --j) {
      double* xj = X + j * stride;
      bool any = false;
      for (int c = 0; c < Cols; ++c) any = any || xj[c] != 0.0;
      detail::RowAccumulator<Cols> acc;
      acc.load(xj);
      for (const int* d = descendants(j); d != descendants(j + 1); ++d) {
        if (*d < kLive && !live[*d]) continue;
        acc.subtract(L_(*d, j), X + *d * stride);
        any = true;
      }
      if (j < kLive) live[j] = any;
      if (!any) continue;
      acc.store_scaled(1.0 / L_(j, j), xj);
    }
    return;
  }
  for (int i = n_ - 1; i >= 0; --i) {
    double* xi = X + i * stride;
    bool zero = true;
    for (Eigen::Index c = 0; c < k && zero; ++c) zero = xi[c] == 0.0;
    if (zero) continue;
    const double lii = L_(i, i);
    for (Eigen::Index c = 0; c < k; ++c) xi[c] /= lii;
    for (const int* a = ancestors(i); a != ancestors(i + 1); ++a) {
      double* xj = X + *a * stride;
      const double l = L_(i, *a);
      for (Eigen::Index c = 0; c < k; ++c) xj[c] -= l * xi[c];
    }
  }
}

template <int Cols>
void MassFactorization::l_kernel(double* X, Eigen::Index k_run, Eigen::Index stride) const noexcept {
  const Eigen::Index k = Cols > 0 ? Cols : k_run;
  for (int i = 0; i < n_; ++i) {
    double* xi = X + i * stride;
    if constexpr (Cols == 1) {  // a dot product: through xi itself each step would store and reload it
      const double* Li = L_.data() + static_cast<Eigen::Index>(i) * n_;
      double s = xi[0];
      for (const int* a = ancestors(i); a != ancestors(i + 1); ++a) s -= Li[*a] * X[*a * stride];
      xi[0] = s / Li[i];
      continue;
    }
    if constexpr (Cols > 1) {  // the row's update summed in registers and stored once
      detail::RowAccumulator<Cols> acc;
      acc.load(xi);
      for (const int* a = ancestors(i); a != ancestors(i + 1); ++a) acc.subtract(L_(i, *a), X + *a * stride);
      acc.store_scaled(1.0 / L_(i, i), xi);
      continue;
    }
    for (const int* a = ancestors(i); a != ancestors(i + 1); ++a) {
      const double* xj = X + *a * stride;
      const double l = L_(i, *a);
      for (Eigen::Index c = 0; c < k; ++c) xi[c] -= l * xj[c];
    }
    const double lii = L_(i, i);
    for (Eigen::Index c = 0; c < k; ++c) xi[c] /= lii;
  }
}

namespace {

// The kernel for X's width: fixed where a stance's row count (or the reduced QP's) commonly lands.
template <typename Kernel>
void by_width(Eigen::Index k, Kernel&& kernel) noexcept {
  switch (k) {
    case 1: kernel(std::integral_constant<int, 1>()); break;
    case 2: kernel(std::integral_constant<int, 2>()); break;
    case 3: kernel(std::integral_constant<int, 3>()); break;
    case 4: kernel(std::integral_constant<int, 4>()); break;
    case 6: kernel(std::integral_constant<int, 6>()); break;
    case 12: kernel(std::integral_constant<int, 12>()); break;
    default: kernel(std::integral_constant<int, 0>()); break;
  }
}

}  // namespace

template void MassFactorization::lt_kernel<1>(double*, Eigen::Index, Eigen::Index) const noexcept;  // the vectors'
template void MassFactorization::l_kernel<1>(double*, Eigen::Index, Eigen::Index) const noexcept;

void MassFactorization::solve_lt_rows(Eigen::Ref<RowMatrixX> X) const noexcept {
  by_width(X.cols(), [&](auto w) { lt_kernel<decltype(w)::value>(X.data(), X.cols(), X.outerStride()); });
}

void MassFactorization::solve_l_rows(Eigen::Ref<RowMatrixX> X) const noexcept {
  by_width(X.cols(), [&](auto w) { l_kernel<decltype(w)::value>(X.data(), X.cols(), X.outerStride()); });
}

template <int Cols>
void MassFactorization::l_product_kernel(const double* X, Eigen::Index ldx, double* Y, Eigen::Index ldy,
                                         Eigen::Index k_run) const noexcept {
  for (int i = 0; i < n_; ++i) {
    const double* Li = L_.data() + static_cast<Eigen::Index>(i) * n_;
    const double* xi = X + i * ldx;
    if constexpr (Cols > 0) {  // row i in registers, over i and its ancestors; stored once
      detail::RowAccumulator<Cols> acc;
      acc.set_scaled(Li[i], xi);
      for (const int* a = ancestors(i); a != ancestors(i + 1); ++a) acc.add(Li[*a], X + *a * ldx);
      acc.store_strided(Y + i, ldy);
    } else {
      for (Eigen::Index c = 0; c < k_run; ++c) {
        double s = Li[i] * xi[c];
        for (const int* a = ancestors(i); a != ancestors(i + 1); ++a) s += Li[*a] * X[*a * ldx + c];
        Y[i + c * ldy] = s;
      }
    }
  }
}

template <int Cols>
void MassFactorization::lt_product_kernel(const std::vector<int>& dofs, const double* X, Eigen::Index ldx,
                                          double* Y, Eigen::Index ldy, Eigen::Index k_run) const noexcept {
  const Eigen::Index k = Cols > 0 ? Cols : k_run;
  const double* L = L_.data();
  for (std::size_t r = 0; r < dofs.size(); ++r) {
    const int j = dofs[r];
    // Row r in registers (k sums), over j and its descendants d: L_dj X_d, X's rows strided (column-major).
    double acc[Cols > 0 ? Cols : 1];
    auto add_row = [&](int d, bool first) {
      const double l = L[static_cast<Eigen::Index>(d) * n_ + j];
      for (Eigen::Index c = 0; c < k; ++c) {
        const double t = l * X[d + c * ldx];
        if constexpr (Cols > 0) acc[c] = first ? t : acc[c] + t;
        else Y[static_cast<Eigen::Index>(r) + c * ldy] = first ? t : Y[static_cast<Eigen::Index>(r) + c * ldy] + t;
      }
    };
    add_row(j, true);
    for (const int* d = descendants(j); d != descendants(j + 1); ++d) add_row(*d, false);
    if constexpr (Cols > 0)
      for (int c = 0; c < Cols; ++c) Y[static_cast<Eigen::Index>(r) + c * ldy] = acc[c];
  }
}

void MassFactorization::multiply_l(Eigen::Ref<const RowMatrixX> X, Eigen::Ref<MatrixX> Y) const noexcept {
  by_width(X.cols(), [&](auto w) {
    l_product_kernel<decltype(w)::value>(X.data(), X.outerStride(), Y.data(), Y.outerStride(), X.cols());
  });
}

void MassFactorization::multiply_lt_rows(const std::vector<int>& dofs, Eigen::Ref<const MatrixX> X,
                                         Eigen::Ref<MatrixX> Y) const noexcept {
  by_width(X.cols(), [&](auto w) {
    lt_product_kernel<decltype(w)::value>(dofs, X.data(), X.outerStride(), Y.data(), Y.outerStride(), X.cols());
  });
}

}  // namespace legstiff
