#include "legstiff/householder.hpp"

#include <limits>

#include "double_pair.hpp"

namespace legstiff {

namespace {

using detail::DoublePair;
using detail::load_pair;

// sum of v[i] x[i] over [1, len), as detail::dot_pairs sums (two lanes), but written out: through dot_pairs the
// reflections cost B1+Z1's RELAXED-feet-solve update 1.25k instructions more, from the code GCC made of the call.
inline double tail_dot(const double* __restrict v, Eigen::Index len, const double* __restrict x) noexcept {
  DoublePair acc = {0.0, 0.0};
  Eigen::Index i = 1;
  for (; i + 2 <= len; i += 2) acc += load_pair(v + i) * load_pair(x + i);
  double s = acc[0] + acc[1];
  if (i < len) s += v[i] * x[i];
  return s;
}

// x[i] -= s v[i] over [1, len), by pairs (each entry's own operation, so the same result in any grouping).
inline void tail_axpy(const double* __restrict v, Eigen::Index len, double s, double* __restrict x) noexcept {
  const DoublePair sp = detail::broadcast_pair(s);
  Eigen::Index i = 1;
  for (; i + 2 <= len; i += 2) detail::store_pair(x + i, load_pair(x + i) - sp * load_pair(v + i));
  if (i < len) x[i] -= s * v[i];
}

// x <- (I - tau v v^T) x over len entries, v = [1; v[1..len)]. v and x never overlap (distinct columns, or x
// outside the factor), and saying so lets the compiler vectorise the update without an overlap test.
inline void reflect(const double* __restrict v, Eigen::Index len, double tau, double* __restrict x) noexcept {
  const double s = tau * (x[0] + tail_dot(v, len, x));
  x[0] -= s;
  tail_axpy(v, len, s, x);
}

// reflect() on two columns at once: one pass over v for both. On reflectors shorter than kPairLength the pairing
// costs more than the shared loads save.
constexpr Eigen::Index kPairLength = 8;
inline void reflect_pair(const double* __restrict v, Eigen::Index len, double tau, double* __restrict x,
                         double* __restrict y) noexcept {
  DoublePair ax = {0.0, 0.0}, ay = {0.0, 0.0};
  Eigen::Index i = 1;
  for (; i + 2 <= len; i += 2) {
    const DoublePair vi = load_pair(v + i);
    ax += vi * load_pair(x + i);
    ay += vi * load_pair(y + i);
  }
  double sx = ax[0] + ax[1], sy = ay[0] + ay[1];
  if (i < len) sx += v[i] * x[i], sy += v[i] * y[i];
  sx = tau * (x[0] + sx);
  sy = tau * (y[0] + sy);
  x[0] -= sx;
  y[0] -= sy;
  const DoublePair px = detail::broadcast_pair(sx), py = detail::broadcast_pair(sy);
  i = 1;
  for (; i + 2 <= len; i += 2) {
    const DoublePair vi = load_pair(v + i);
    detail::store_pair(x + i, load_pair(x + i) - px * vi);
    detail::store_pair(y + i, load_pair(y + i) - py * vi);
  }
  if (i < len) x[i] -= sx * v[i], y[i] -= sy * v[i];
}

// The reflector on `count` columns that start `stride` apart at x: two to a pass from kPairLength entries on.
inline void reflect_columns(const double* v, Eigen::Index len, double tau, double* x, Eigen::Index stride,
                            Eigen::Index count) noexcept {
  Eigen::Index j = 0;
  for (; len >= kPairLength && j + 1 < count; j += 2) reflect_pair(v, len, tau, x + j * stride, x + (j + 1) * stride);
  for (; j < count; ++j) reflect(v, len, tau, x + j * stride);
}

// len, less v's trailing exact zeros (v[0] always counts): a reflector is zero there, so it leaves those rows alone
// and need not span them. The same arithmetic, less the products with zero.
inline Eigen::Index nonzero_length(const double* v, Eigen::Index len) noexcept {
  while (len > 1 && v[len - 1] == 0.0) --len;
  return len;
}

// The factorisation, with the lengths recorded or not: a test in the column loop cost the OPTIMAL update about
// 500 instructions, from the code the compiler then made of the loop.
template <bool kRecordLengths>
void qr_in_place(Eigen::Ref<MatrixX>& a, Eigen::Ref<VectorX>& coeffs, Eigen::Index* lengths) noexcept {
  const Eigen::Index rows = a.rows(), cols = a.cols();
  for (Eigen::Index k = 0; k < cols; ++k) {
    double* v = a.col(k).data() + k;  // v[0] = c0, v[1..] the tail
    // The column as it stands now (the relaxed QP's rows [B^ -L] end in L's triangle).
    const Eigen::Index len = nonzero_length(v, rows - k);
    if constexpr (kRecordLengths) lengths[k] = len;
    double tail = 0.0;
    for (Eigen::Index i = 1; i < len; ++i) tail += v[i] * v[i];
    const double c0 = v[0];
    double tau = 0.0, beta = c0;
    // As Eigen's makeHouseholder: beta = -sign(c0) |v|, essential = tail / (c0 - beta), tau = (beta - c0) / beta.
    if (tail > std::numeric_limits<double>::min()) {
      beta = std::sqrt(c0 * c0 + tail);
      if (c0 >= 0.0) beta = -beta;
      const double inv = 1.0 / (c0 - beta);
      for (Eigen::Index i = 1; i < len; ++i) v[i] *= inv;
      tau = (beta - c0) / beta;
    } else {
      for (Eigen::Index i = 1; i < len; ++i) v[i] = 0.0;
    }
    v[0] = beta;
    coeffs[k] = tau;
    if (tau == 0.0) continue;
    if (k + 1 < cols) reflect_columns(v, len, tau, a.col(k + 1).data() + k, a.outerStride(), cols - k - 1);
  }
}

}  // namespace

void householder_qr_in_place(Eigen::Ref<MatrixX> a, Eigen::Ref<VectorX> coeffs, Eigen::Index* lengths) noexcept {
  if (lengths)
    qr_in_place<true>(a, coeffs, lengths);
  else
    qr_in_place<false>(a, coeffs, nullptr);
}

void apply_householder_q(const Eigen::Ref<const MatrixX>& qr, const Eigen::Ref<const VectorX>& coeffs,
                         MatrixX& x) noexcept {
  const Eigen::Index rows = qr.rows();
  for (Eigen::Index k = coeffs.size() - 1; k >= 0; --k) {
    const double tau = coeffs[k];
    if (tau == 0.0) continue;
    const double* v = qr.col(k).data() + k;
    const Eigen::Index len = nonzero_length(v, rows - k);  // once for all of x's columns
    reflect_columns(v, len, tau, x.data() + k, x.outerStride(), x.cols());
  }
}

void apply_householder_q(const Eigen::Ref<const MatrixX>& qr, const Eigen::Ref<const VectorX>& coeffs,
                         Eigen::Ref<VectorX> x, const Eigen::Index* lengths) noexcept {
  const Eigen::Index rows = qr.rows();
  for (Eigen::Index k = coeffs.size() - 1; k >= 0; --k)
    if (coeffs[k] != 0.0) reflect(qr.col(k).data() + k, lengths ? lengths[k] : rows - k, coeffs[k], x.data() + k);
}

void form_householder_q(const Eigen::Ref<const MatrixX>& qr, const Eigen::Ref<const VectorX>& coeffs,
                        MatrixX& q) noexcept {
  const Eigen::Index rows = qr.rows();
  q.setIdentity();
  for (Eigen::Index k = coeffs.size() - 1; k >= 0; --k) {
    const double tau = coeffs[k];
    if (tau == 0.0) continue;
    const double* v = qr.col(k).data() + k;
    reflect_columns(v, nonzero_length(v, rows - k), tau, q.data() + k + k * q.outerStride(), q.outerStride(),
                    rows - k);
  }
}

void apply_householder_qt(const Eigen::Ref<const MatrixX>& qr, const Eigen::Ref<const VectorX>& coeffs,
                          Eigen::Ref<VectorX> x, const Eigen::Index* lengths) noexcept {
  // Each reflector is its own inverse and transpose: Q^T = H_{k-1} ... H_0.
  const Eigen::Index rows = qr.rows();
  for (Eigen::Index k = 0; k < coeffs.size(); ++k)
    if (coeffs[k] != 0.0) reflect(qr.col(k).data() + k, lengths ? lengths[k] : rows - k, coeffs[k], x.data() + k);
}

void solve_r_transpose(const Eigen::Ref<const MatrixX>& qr, Eigen::Ref<VectorX> x) noexcept {
  // R^T x = b, forward: x_i = (b_i - R(0..i, i) . x(0..i)) / R(i, i), a dot over column i.
  const Eigen::Index k = x.size(), ld = qr.outerStride();
  const double* r = qr.data();
  double* v = x.data();
  for (Eigen::Index i = 0; i < k; ++i) {
    const double* ri = r + i * ld;
    v[i] = (v[i] - detail::dot_pairs(ri, v, i)) / ri[i];
  }
}

void solve_r(const Eigen::Ref<const MatrixX>& qr, Eigen::Ref<VectorX> x) noexcept {
  // R x = b, backward by columns: x_j = b_j / R(j, j), then b(0..j) -= x_j R(0..j, j).
  const Eigen::Index k = x.size(), ld = qr.outerStride();
  const double* r = qr.data();
  double* __restrict v = x.data();
  for (Eigen::Index j = k - 1; j >= 0; --j) {
    const double* __restrict rj = r + j * ld;
    const double xj = v[j] / rj[j];
    v[j] = xj;
    for (Eigen::Index i = 0; i < j; ++i) v[i] -= xj * rj[i];
  }
}

}  // namespace legstiff
