#include "legstiff/foot_rows.hpp"

#include "double_pair.hpp"

namespace legstiff::detail {

namespace {

template <int D>
void rows(const double* g, Eigen::Index g_rs, Eigen::Index g_cs, Eigen::Index p, const double* b, Eigen::Index b_rs,
          Eigen::Index b_cs, Eigen::Index n, double* out, Eigen::Index out_rs, Eigen::Index out_cs) noexcept {
  Eigen::Index k = 0;
  for (; k + 2 <= p; k += 2) {  // rows k and k + 1: their g entries held in registers over all columns
    DoublePair gk[D];
    for (int c = 0; c < D; ++c) gk[c] = DoublePair{g[k * g_rs + c * g_cs], g[(k + 1) * g_rs + c * g_cs]};
    double* o = out + k * out_rs;
    for (Eigen::Index j = 0; j < n; ++j) {
      const double* bj = b + j * b_cs;
      DoublePair s = gk[0] * broadcast_pair(bj[0]);
      for (int c = 1; c < D; ++c) s += gk[c] * broadcast_pair(bj[c * b_rs]);
      if (out_rs == 1) {
        store_pair(o + j * out_cs, s);
      } else {
        o[j * out_cs] = s[0];
        o[j * out_cs + out_rs] = s[1];
      }
    }
  }
  if (k < p) {  // an odd row: a normal's, or a cone's last facet
    double gk[D];
    for (int c = 0; c < D; ++c) gk[c] = g[k * g_rs + c * g_cs];
    double* o = out + k * out_rs;
    Eigen::Index j = 0;
    if (b_cs == 1) {  // a row-major map, as the controller's: two columns per step
      DoublePair gp[D];
      for (int c = 0; c < D; ++c) gp[c] = broadcast_pair(gk[c]);
      for (; j + 2 <= n; j += 2) {
        DoublePair s = gp[0] * load_pair(b + j);
        for (int c = 1; c < D; ++c) s += gp[c] * load_pair(b + c * b_rs + j);
        o[j * out_cs] = s[0];
        o[(j + 1) * out_cs] = s[1];
      }
    }
    for (; j < n; ++j) {
      const double* bj = b + j * b_cs;
      double s = gk[0] * bj[0];
      for (int c = 1; c < D; ++c) s += gk[c] * bj[c * b_rs];
      o[j * out_cs] = s;
    }
  }
}

}  // namespace

void foot_rows_kernel(const double* g, Eigen::Index g_rs, Eigen::Index g_cs, Eigen::Index p, Eigen::Index d,
                      const double* b, Eigen::Index b_rs, Eigen::Index b_cs, Eigen::Index n, double* out,
                      Eigen::Index out_rs, Eigen::Index out_cs) noexcept {
  if (d == 3)
    rows<3>(g, g_rs, g_cs, p, b, b_rs, b_cs, n, out, out_rs, out_cs);
  else
    rows<2>(g, g_rs, g_cs, p, b, b_rs, b_cs, n, out, out_rs, out_cs);
}

}  // namespace legstiff::detail
