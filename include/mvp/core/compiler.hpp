#pragma once
// Compiler hints used on hot paths, each with a measured reason at its use.

// Forces inlining where GCC's heuristics keep a small hot function out of line (which also
// forces its by-reference arguments, e.g. accumulators, out of registers).
#if defined(__GNUC__)
#define MVP_ALWAYS_INLINE __attribute__((always_inline))
#else
#define MVP_ALWAYS_INLINE
#endif

// MVP_STAGE: marks a stage of the generator (frustums, occlusion z-buffer, painting, the
// per-mask loop). Empty, so that GCC inlines them as it likes; with MVP_PROFILE_STAGES defined
// they are kept out of line, so that a profiler's report gives each stage its own line
// (docs/BENCHMARKS.md, "Where the time goes").
#if defined(__GNUC__) && defined(MVP_PROFILE_STAGES)
#define MVP_STAGE __attribute__((noinline))
#else
#define MVP_STAGE
#endif

// MVP_CLONES: the function is compiled twice, for AVX2 and for the build's own target, and the
// dynamic loader picks one per process from the CPU (GCC's target_clones, a glibc ifunc). On
// the voxel pooling loops (common.hpp, averaging.hpp) the AVX2 copies were 1.5 to 8 % faster
// for Split by the median repetition of alternating runs, more by the fastest (docs/
// BENCHMARKS.md), while the default build still runs on any x86-64. "avx2" does not include
// FMA, so no a * b + c is contracted differently: both copies give the same bits, and
// translation units built with and without clones may be mixed. Empty where it cannot help or
// work: a build that already targets AVX2, other architectures, C libraries without ifunc
// (musl), Clang (no target_clones on templates as of Clang 14), or with MVP_NO_CLONES defined
// (the sanitizer CI job does, to test the baseline copies).
#include <cstddef>  // defines __GLIBC__ on glibc systems

#if defined(__GNUC__) && !defined(__clang__) && defined(__x86_64__) && defined(__ELF__) && \
    defined(__GLIBC__) && !defined(__AVX2__) && !defined(MVP_NO_CLONES)
#define MVP_CLONES __attribute__((target_clones("avx2", "default")))
// MVP_AVX2_KERNELS, defined under the same conditions: a few inner loops that need an AVX2
// instruction GCC's vector extensions do not give (movemask) are compiled twice, for the
// build's target and under #pragma GCC target("avx2"), and cpu_has_avx2() below picks one at
// run time (camera/projection_block.hpp says why). A build that targets AVX2 has one copy,
// with the instruction.
#define MVP_AVX2_KERNELS 1
#else
#define MVP_CLONES
#endif

namespace mvp::detail {

#if defined(MVP_AVX2_KERNELS)
// Whether this CPU runs AVX2 (read once).
inline bool cpu_has_avx2() {
  static const bool has = [] {
    __builtin_cpu_init();
    return __builtin_cpu_supports("avx2") != 0;
  }();
  return has;
}
#endif

// A hint that p will be read soon (no effect where the compiler has no such builtin).
inline void prefetch(const void* p) {
#if defined(__GNUC__)
  __builtin_prefetch(p);
#else
  (void)p;
#endif
}

}  // namespace mvp::detail
