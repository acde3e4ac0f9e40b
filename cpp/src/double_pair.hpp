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

}  // namespace legstiff::detail
