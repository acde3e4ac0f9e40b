// Two doubles as one value, for the loops the compiler does not vectorise on its own (sums across rows, dot
// products, whose order it may not change): GCC's and Clang's vector extension, a register on SSE2 and NEON,
// plain scalars elsewhere. Private to the library's sources.
#pragma once

#include <cstring>

namespace legstiff::detail {

typedef double DoublePair __attribute__((vector_size(16)));

inline DoublePair load_pair(const double* p) noexcept {
  DoublePair v;
  std::memcpy(&v, p, sizeof v);  // unaligned
  return v;
}

inline DoublePair broadcast_pair(double x) noexcept { return DoublePair{x, x}; }

inline void store_pair(double* p, DoublePair v) noexcept { std::memcpy(p, &v, sizeof v); }

// sum of a[i] b[i] over [0, n) in two lanes, the even and the odd entries, then the odd one out: the compiler keeps
// a scalar sum in order, one entry at a time.
inline double dot_pairs(const double* __restrict a, const double* __restrict b, long n) noexcept {
  DoublePair acc = {0.0, 0.0};
  long i = 0;
  for (; i + 2 <= n; i += 2) acc += load_pair(a + i) * load_pair(b + i);
  double s = acc[0] + acc[1];
  if (i < n) s += a[i] * b[i];
  return s;
}

// W doubles summed in registers, as W / 2 lane pairs and an odd last one: one row's update in the triangular
// solves and tree products, stored once. As plain doubles in a loop the compiler kept some of those updates scalar.
template <int W>
struct RowAccumulator {
  static constexpr int kPairs = W / 2;
  DoublePair pair[kPairs > 0 ? kPairs : 1];
  double last;

  void load(const double* x) noexcept {
    for (int p = 0; p < kPairs; ++p) pair[p] = load_pair(x + 2 * p);
    if constexpr (W % 2 == 1) last = x[W - 1];
  }
  void set_scaled(double l, const double* x) noexcept {  // l x
    const DoublePair lp = broadcast_pair(l);
    for (int p = 0; p < kPairs; ++p) pair[p] = lp * load_pair(x + 2 * p);
    if constexpr (W % 2 == 1) last = l * x[W - 1];
  }
  void add(double l, const double* x) noexcept {  // += l x
    const DoublePair lp = broadcast_pair(l);
    for (int p = 0; p < kPairs; ++p) pair[p] += lp * load_pair(x + 2 * p);
    if constexpr (W % 2 == 1) last += l * x[W - 1];
  }
  void subtract(double l, const double* x) noexcept {  // -= l x
    const DoublePair lp = broadcast_pair(l);
    for (int p = 0; p < kPairs; ++p) pair[p] -= lp * load_pair(x + 2 * p);
    if constexpr (W % 2 == 1) last -= l * x[W - 1];
  }
  void store_scaled(double r, double* x) const noexcept {  // x = r acc
    const DoublePair rp = broadcast_pair(r);
    for (int p = 0; p < kPairs; ++p) store_pair(x + 2 * p, pair[p] * rp);
    if constexpr (W % 2 == 1) x[W - 1] = last * r;
  }
  void store_strided(double* x, long stride) const noexcept {  // x[c * stride] = acc[c]
    // Lane by constant index: GCC 12 with -fsanitize=undefined read pair[p][c % 2] at a run-time c as lane 0.
    for (int p = 0; p < kPairs; ++p) {
      x[(2 * p) * stride] = pair[p][0];
      x[(2 * p + 1) * stride] = pair[p][1];
    }
    if constexpr (W % 2 == 1) x[(W - 1) * stride] = last;
  }
};

}  // namespace legstiff::detail
