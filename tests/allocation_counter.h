// Counts heap allocations, to check that code allocates nothing per call: malloc, calloc and
// realloc are interposed (glibc), so Eigen's aligned_malloc and operator new are both counted in
// the thread-local g_allocations. Include in exactly one source file of a test binary.
// Under AddressSanitizer, which owns malloc, nothing is interposed and ECOTRAJ_ALLOCATIONS_COUNTED
// is 0: the allocation tests skip there (they run in the normal build).
#pragma once

#include <cstddef>

#if defined(__has_feature)
#if __has_feature(address_sanitizer)  // clang's spelling of gcc's __SANITIZE_ADDRESS__
#define ECOTRAJ_UNDER_ASAN 1
#endif
#endif
#if defined(__SANITIZE_ADDRESS__) || defined(ECOTRAJ_UNDER_ASAN)
#define ECOTRAJ_ALLOCATIONS_COUNTED 0
namespace {
thread_local long g_allocations = 0;
}
#else
#define ECOTRAJ_ALLOCATIONS_COUNTED 1

extern "C" {
void* __libc_malloc(std::size_t);
void* __libc_calloc(std::size_t, std::size_t);
void* __libc_realloc(void*, std::size_t);
}
namespace {
thread_local long g_allocations = 0;
}
extern "C" void* malloc(std::size_t size) {
  ++g_allocations;
  return __libc_malloc(size);
}
extern "C" void* calloc(std::size_t count, std::size_t size) {
  ++g_allocations;
  return __libc_calloc(count, size);
}
extern "C" void* realloc(void* p, std::size_t size) {
  ++g_allocations;
  return __libc_realloc(p, size);
}
#endif  // AddressSanitizer
