// Counts heap allocations made by the calling thread, by interposing malloc and friends.
// Eigen allocates through malloc, so operator new alone would miss it.
#pragma once

#include <cstddef>

namespace legstiff_test {

// Number of malloc/calloc/realloc/aligned allocations since the process started.
std::size_t allocation_count();

// Counts allocations over a scope: `AllocationGuard g; ...; EXPECT_EQ(g.count(), 0u);`
class AllocationGuard {
 public:
  AllocationGuard() : start_(allocation_count()) {}
  std::size_t count() const { return allocation_count() - start_; }

 private:
  std::size_t start_;
};

}  // namespace legstiff_test
