#pragma once
// Counts every heap allocation of the executable that includes this header, to prove that a
// steady-state call allocates nothing. Replaces the global operator new/delete, so include it in
// exactly one translation unit per executable (a test or a benchmark source).
//
// Every form that a sanitizer runtime would otherwise provide is replaced too (nothrow, used by
// std::stable_sort's temporary buffer, and the array forms): under AddressSanitizer a form left
// out allocates through ASan's own operator while the delete here frees with free(), an
// alloc-dealloc mismatch, and its allocations would go uncounted.
//
// GCC flags free() on memory from a replaced operator new once both are inlined, although this
// pair is the matching one; hence the pragma.
#include <atomic>
#include <cstddef>
#include <cstdlib>
#include <new>

namespace mvp::test {
inline std::atomic<std::size_t>& allocation_count() {
  static std::atomic<std::size_t> n{0};
  return n;
}
// Heap allocations made so far by this executable.
inline std::size_t allocations() {
  return allocation_count().load(std::memory_order_relaxed);
}
}  // namespace mvp::test

#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"
void* operator new(std::size_t n) {
  mvp::test::allocation_count().fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(n == 0 ? 1 : n)) return p;
  throw std::bad_alloc();
}
void* operator new(std::size_t n, const std::nothrow_t&) noexcept {
  mvp::test::allocation_count().fetch_add(1, std::memory_order_relaxed);
  return std::malloc(n == 0 ? 1 : n);
}
void* operator new[](std::size_t n) {
  return ::operator new(n);
}
void* operator new[](std::size_t n, const std::nothrow_t& tag) noexcept {
  return ::operator new(n, tag);
}
void operator delete(void* p) noexcept {
  std::free(p);
}
void operator delete(void* p, std::size_t) noexcept {
  std::free(p);
}
void operator delete(void* p, const std::nothrow_t&) noexcept {
  std::free(p);
}
void operator delete[](void* p) noexcept {
  std::free(p);
}
void operator delete[](void* p, std::size_t) noexcept {
  std::free(p);
}
void operator delete[](void* p, const std::nothrow_t&) noexcept {
  std::free(p);
}
#pragma GCC diagnostic pop
