#pragma once
// The random number generator of mvp, specified bit for bit so that the same seed gives the same
// virtual points on every platform and standard library (std::uniform_int_distribution is not
// specified and differs between libstdc++, libc++ and MSVC).
//
//   SplitMix64 (Steele, Lea, Flood 2014; the seeding generator of xoshiro):
//     state += 0x9E3779B97F4A7C15
//     z = state; z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9; z = (z ^ (z >> 27)) * 0x94D049BB133111EB
//     return z ^ (z >> 31)
//   uniform_below(n), an integer in [0, n) for 0 < n < 2^32: Lemire's multiply-shift with
//   rejection (exactly unbiased): x = next() >> 32; m = x * n; l = m mod 2^32; if l < n, redraw
//   while l < (2^32 - n) mod n; return m >> 32.
//   stream(seed, a, b): the generator for sub-stream (a, b) of a seed, so that each detection
//   draws from its own stream and results do not depend on processing order or threads:
//     SplitMix64(mix(seed ^ mix(a + 1) ^ mix(mix(b + 1) + 0x5851F42D4C957F2D)))
//   where mix is the SplitMix64 output function applied to its argument.
//   sweep_id(token): the 64-bit identity of a sweep named by a dataset (a nuScenes sample_data
//     token, a KITTI frame id), for the `sweep` argument of the generator, so that a sweep's
//     samples depend only on the seed and the sweep, never on the order or the shard of a run:
//     FNV-1a 64 of the token's bytes, h = 0xCBF29CE484222325; for each byte c:
//     h = (h ^ c) * 0x100000001B3 (mod 2^64).
#include <cstdint>
#include <string_view>

namespace mvp {

class SplitMix64 {
 public:
  explicit constexpr SplitMix64(std::uint64_t seed = 0) : state_(seed) {}

  constexpr std::uint64_t next() {
    state_ += 0x9E3779B97F4A7C15ull;
    return mix(state_);
  }

  // Unbiased integer in [0, n); n must be in [1, 2^32).
  constexpr std::uint32_t uniform_below(std::uint32_t n) {
    std::uint64_t m = (next() >> 32) * std::uint64_t{n};
    auto low = static_cast<std::uint32_t>(m);
    if (low < n) {
      const std::uint32_t threshold = static_cast<std::uint32_t>(-n) % n;  // 2^32 mod n
      while (low < threshold) {
        m = (next() >> 32) * std::uint64_t{n};
        low = static_cast<std::uint32_t>(m);
      }
    }
    return static_cast<std::uint32_t>(m >> 32);
  }

  // Uniform double in [0, 1) with 53 random bits.
  constexpr double uniform01() { return static_cast<double>(next() >> 11) * 0x1.0p-53; }

  // The finalizer of SplitMix64, a bijective 64-bit mixer.
  static constexpr std::uint64_t mix(std::uint64_t z) {
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
  }

  // Independent sub-stream (a, b) of `seed` (mvp uses a = detection index, b = purpose).
  static constexpr SplitMix64 stream(std::uint64_t seed, std::uint64_t a, std::uint64_t b = 0) {
    return SplitMix64(mix(seed ^ mix(a + 1) ^ mix(mix(b + 1) + 0x5851F42D4C957F2Dull)));
  }

 private:
  std::uint64_t state_;
};

// FNV-1a 64 of `token` (see above). In Python:
//   h = 0xCBF29CE484222325
//   for c in token.encode(): h = ((h ^ c) * 0x100000001B3) % 2**64
constexpr std::uint64_t sweep_id(std::string_view token) {
  std::uint64_t h = 0xCBF29CE484222325ull;
  for (const char c : token) h = (h ^ static_cast<unsigned char>(c)) * 0x100000001B3ull;
  return h;
}

}  // namespace mvp
