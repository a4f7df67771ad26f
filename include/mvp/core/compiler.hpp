#pragma once
// Compiler hints used on hot paths, each with a measured reason at its use.

// Forces inlining where GCC's heuristics keep a small hot function out of line (which also
// forces its by-reference arguments, e.g. accumulators, out of registers).
#if defined(__GNUC__)
#define MVP_ALWAYS_INLINE __attribute__((always_inline))
#else
#define MVP_ALWAYS_INLINE
#endif

namespace mvp::detail {

// A hint that p will be read soon (no effect where the compiler has no such builtin).
inline void prefetch(const void* p) {
#if defined(__GNUC__)
  __builtin_prefetch(p);
#else
  (void)p;
#endif
}

}  // namespace mvp::detail
