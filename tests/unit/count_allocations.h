#pragma once

// Counts every heap allocation of the test binary: it interposes glibc's malloc, calloc and
// realloc, which operator new, protobuf, the containers and Eigen's aligned_malloc all go
// through. Include it in exactly one source file of a binary. Sanitizers interpose the allocator
// themselves, so under them QUAD_TEST_COUNTS_ALLOCATIONS is 0 and nothing is interposed.

#include <atomic>
#include <cstddef>

#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
#define QUAD_TEST_COUNTS_ALLOCATIONS 0
#else
#define QUAD_TEST_COUNTS_ALLOCATIONS 1
#endif

namespace quad::test {
/// Heap allocations so far (0 forever when not counting).
inline std::atomic<long> g_allocations{0};
inline long allocations() {
  return g_allocations.load(std::memory_order_relaxed);
}
}  // namespace quad::test

#if QUAD_TEST_COUNTS_ALLOCATIONS
extern "C" {
void* __libc_malloc(std::size_t size);
void* __libc_calloc(std::size_t n, std::size_t size);
void* __libc_realloc(void* p, std::size_t size);
void* malloc(std::size_t size) {
  quad::test::g_allocations.fetch_add(1, std::memory_order_relaxed);
  return __libc_malloc(size);
}
void* calloc(std::size_t n, std::size_t size) {
  quad::test::g_allocations.fetch_add(1, std::memory_order_relaxed);
  return __libc_calloc(n, size);
}
void* realloc(void* p, std::size_t size) {
  quad::test::g_allocations.fetch_add(1, std::memory_order_relaxed);
  return __libc_realloc(p, size);
}
}
#endif
