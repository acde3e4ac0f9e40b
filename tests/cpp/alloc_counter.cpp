#include "alloc_counter.hpp"

#include <cstdlib>

namespace {
// Per thread, as the header promises: a test's guard must not count another thread's allocations. The counter
// lives in the executable's static TLS, which needs no allocation to reach (so malloc can use it).
thread_local std::size_t g_count = 0;
}

namespace legstiff_test {
std::size_t allocation_count() { return g_count; }
}  // namespace legstiff_test

#if defined(__has_feature)
#if __has_feature(address_sanitizer)
#define LEGSTIFF_ASAN 1
#endif
#endif
#if defined(__SANITIZE_ADDRESS__) || defined(LEGSTIFF_ASAN)
// Under AddressSanitizer the allocator is the sanitizer's: count through its hooks instead of interposing malloc.
// Declared as in <sanitizer/allocator_interface.h>, which not every compiler installs.
extern "C" int __sanitizer_install_malloc_and_free_hooks(void (*malloc_hook)(const volatile void*, std::size_t),
                                                         void (*free_hook)(const volatile void*));

namespace {
void on_malloc(const volatile void*, std::size_t) { ++g_count; }
void on_free(const volatile void*) {}
const int g_hooks = __sanitizer_install_malloc_and_free_hooks(on_malloc, on_free);
}  // namespace

#else

extern "C" {
void* __libc_malloc(std::size_t);
void* __libc_calloc(std::size_t, std::size_t);
void* __libc_realloc(void*, std::size_t);
void* __libc_memalign(std::size_t, std::size_t);
}

extern "C" {
void* malloc(std::size_t n) {
  ++g_count;
  return __libc_malloc(n);
}
void* calloc(std::size_t a, std::size_t b) {
  ++g_count;
  return __libc_calloc(a, b);
}
void* realloc(void* p, std::size_t n) {
  ++g_count;
  return __libc_realloc(p, n);
}
int posix_memalign(void** out, std::size_t align, std::size_t n) {
  ++g_count;
  void* p = __libc_memalign(align, n);
  if (!p) return 12;  // ENOMEM
  *out = p;
  return 0;
}
void* aligned_alloc(std::size_t align, std::size_t n) {
  ++g_count;
  return __libc_memalign(align, n);
}
}

#endif
