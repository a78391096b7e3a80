// Counts malloc/calloc/realloc calls while enabled (test executables only). Replacing the C allocator (glibc
// forwards to __libc_*) catches both operator new (libstdc++ calls malloc) and Eigen's aligned_malloc.
#include "alloc_counter.hpp"

#include <atomic>
#include <cstddef>

extern "C" {
void* __libc_malloc(std::size_t);
void* __libc_calloc(std::size_t, std::size_t);
void* __libc_realloc(void*, std::size_t);
}

namespace {
std::atomic<bool> g_counting{false};
std::atomic<std::size_t> g_count{0};
}  // namespace

extern "C" {
void* malloc(std::size_t size) {
  if (g_counting.load(std::memory_order_relaxed)) g_count.fetch_add(1, std::memory_order_relaxed);
  return __libc_malloc(size);
}
void* calloc(std::size_t n, std::size_t size) {
  if (g_counting.load(std::memory_order_relaxed)) g_count.fetch_add(1, std::memory_order_relaxed);
  return __libc_calloc(n, size);
}
void* realloc(void* p, std::size_t size) {
  if (g_counting.load(std::memory_order_relaxed)) g_count.fetch_add(1, std::memory_order_relaxed);
  return __libc_realloc(p, size);
}
}

namespace alma::estimator::testing {
void StartCountingAllocations() {
  g_count = 0;
  g_counting = true;
}
std::size_t StopCountingAllocations() {
  g_counting = false;
  return g_count.load();
}
}  // namespace alma::estimator::testing
