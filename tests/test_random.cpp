// SplitMix64 (core/random.hpp) against an independent implementation and against statistics.
//
// Every expected number below was produced once by /usr/bin/python3 running the pure-Python
// reference printed in docs/SAMPLING.md ("Reproducing samples in Python"), written from the
// published algorithms (Steele, Lea, Flood 2014 as in Vigna's splitmix64.c; Lemire 2019, "Fast
// Random Integer Generation in an Interval"), not from mvp's code. The first outputs for seeds
// 1234567 and 0x0123456789ABCDEF are also the published SplitMix64 vectors (Rosetta Code
// "Pseudo-random numbers/Splitmix64"; seed 0x0123456789ABCDEF in several public test suites).
// Chi-square critical values (p = 0.001) were computed with the same Python (regularized
// incomplete gamma, bisection) and agree with the printed tables.
#include <doctest/doctest.h>

#include <array>
#include <bit>
#include <cstdint>
#include <set>
#include <vector>

#include "mvp/core/random.hpp"

namespace {

using mvp::SplitMix64;

// Pearson's statistic of observed counts against equal expected counts.
double chi_square_equal(const std::vector<std::uint64_t>& counts) {
  std::uint64_t total = 0;
  for (auto c : counts) total += c;
  const double expected = double(total) / double(counts.size());
  double x2 = 0;
  for (auto c : counts) x2 += (double(c) - expected) * (double(c) - expected) / expected;
  return x2;
}

// Calls of next() consumed since `before` was copied from `after` (searched forward, bounded).
std::uint64_t calls_between(SplitMix64 before, SplitMix64 after, std::uint64_t limit) {
  const std::uint64_t marker = after.next();
  for (std::uint64_t calls = 0; calls < limit; ++calls)
    if (before.next() == marker) return calls;
  return limit;
}

}  // namespace

TEST_CASE("SplitMix64: first outputs equal an independent implementation") {
  struct Case {
    std::uint64_t seed;
    std::array<std::uint64_t, 5> out;
  };
  const Case cases[] = {
      {0x0000000000000000ull,
       {0xE220A8397B1DCDAFull, 0x6E789E6AA1B965F4ull, 0x06C45D188009454Full, 0xF88BB8A8724C81ECull,
        0x1B39896A51A8749Bull}},
      {0x0000000000000001ull,
       {0x910A2DEC89025CC1ull, 0xBEEB8DA1658EEC67ull, 0xF893A2EEFB32555Eull, 0x71C18690EE42C90Bull,
        0x71BB54D8D101B5B9ull}},
      // 1234567: 6457827717110365317, 3203168211198807973, ... (Rosetta Code).
      {1234567ull,
       {0x599ED017FB08FC85ull, 0x2C73F08458540FA5ull, 0x883EBCE5A3F27C77ull, 0x3FBEF740E9177B3Full,
        0xE3B8346708CB5ECDull}},
      {0x0123456789ABCDEFull,
       {0x157A3807A48FAA9Dull, 0xD573529B34A1D093ull, 0x2F90B72E996DCCBEull, 0xA2D419334C4667ECull,
        0x01404CE914938008ull}},
      {0xFFFFFFFFFFFFFFFFull,
       {0xE4D971771B652C20ull, 0xE99FF867DBF682C9ull, 0x382FF84CB27281E9ull, 0x6D1DB36CCBA982D2ull,
        0xB4A0472E578069AEull}},
  };
  for (const Case& c : cases) {
    CAPTURE(c.seed);
    SplitMix64 rng(c.seed);
    for (std::uint64_t expected : c.out) CHECK(rng.next() == expected);
  }
  SplitMix64 by_default;
  CHECK(by_default.next() == 0xE220A8397B1DCDAFull);  // default seed is 0

  // The output function alone (mix), and next() = mix(state after adding the golden gamma).
  CHECK(SplitMix64::mix(0) == 0);
  CHECK(SplitMix64::mix(1) == 0x5692161D100B05E5ull);
  CHECK(SplitMix64::mix(12345) == 0xF36CF1164265DD51ull);
  CHECK(SplitMix64::mix(0x9E3779B97F4A7C15ull) == 0xE220A8397B1DCDAFull);

  // Usable at compile time (constexpr), with the same values.
  static_assert([] {
    SplitMix64 rng(1234567);
    return rng.next() == 6457827717110365317ull && rng.next() == 3203168211198807973ull;
  }());
}

TEST_CASE("SplitMix64::uniform_below: exact values of Lemire's method") {
  // Seed 42, n over this list twice; 21 calls of next() for these 20 draws (one rejection).
  const std::uint32_t ns[] = {1u,       2u,         3u, 7u, 10u, 1000u, 1u << 31, (1u << 31) + 1,
                              3u << 30, 0xFFFFFFFFu};
  const std::uint32_t expected[] = {
      0, 0, 0, 2, 0, 868, 469021582, 1719343863, 1094994521, 2656360247,
      0, 0, 1, 3, 6, 203, 222423977, 1064075265, 2219251603, 4111680586};
  SplitMix64 rng(42);
  const SplitMix64 start = rng;
  std::size_t k = 0;
  for (int pass = 0; pass < 2; ++pass)
    for (std::uint32_t n : ns) {
      CAPTURE(n);
      CAPTURE(k);
      CHECK(rng.uniform_below(n) == expected[k++]);
    }
  CHECK(calls_between(start, rng, 1000) == 21);
  CHECK(rng.next() == 0x12B3A6DD261F6E99ull);

  // n = 2^31 + 1 rejects almost half of the raw draws: 16 draws use 31 calls of next().
  const std::uint32_t heavy[] = {
      36052587,   1934368832, 1251833272, 1004921424, 704539432, 222393293, 1871170706, 1888956032,
      1329551367, 1626336573, 1448621004, 739685259,  164671744, 874120408, 891273180,  2085498213};
  SplitMix64 rng7(7);
  const SplitMix64 start7 = rng7;
  for (std::uint32_t e : heavy) CHECK(rng7.uniform_below((1u << 31) + 1) == e);
  CHECK(calls_between(start7, rng7, 1000) == 31);
  CHECK(rng7.next() == 0x0DE2B0AB6B89F8ACull);
}

TEST_CASE("SplitMix64::uniform_below: in range for n = 1, 2, 3, 2^31, 2^32-1") {
  for (std::uint32_t n : {1u, 2u, 3u, 1u << 31, (1u << 31) + 1, 3u << 30, 0xFFFFFFFFu}) {
    CAPTURE(n);
    SplitMix64 rng(0xC0FFEE ^ n);
    std::uint32_t lo = 0xFFFFFFFFu, hi = 0;
    bool in_range = true;
    for (int i = 0; i < 100000; ++i) {
      const std::uint32_t r = rng.uniform_below(n);
      in_range = in_range && r < n;
      lo = std::min(lo, r);
      hi = std::max(hi, r);
    }
    CHECK(in_range);
    // Both ends are reached: the smallest and largest of 100000 draws lie within 0.1% of n
    // of the ends (failure probability about 2 e^-100 for the large n).
    if (n <= 3) {
      CHECK(lo == 0);
      CHECK(hi == n - 1);
    } else {
      CHECK(double(lo) < 0.001 * double(n));
      CHECK(double(hi) > 0.999 * double(n));
    }
  }
}

TEST_CASE("SplitMix64::uniform_below: unbiased (chi-square, p = 0.001)") {
  SUBCASE("n = 7, 700000 draws") {
    SplitMix64 rng(2021);
    std::vector<std::uint64_t> counts(7, 0);
    for (int i = 0; i < 700000; ++i) counts[rng.uniform_below(7)]++;
    CHECK(chi_square_equal(counts) < 22.458);  // chi2(6) quantile 0.999
  }
  SUBCASE("n = 3 * 2^30: the reductions' typical biases are absent") {
    // For this n a multiply-shift without rejection gives r = floor(3x/4): outputs r = 0 mod 3
    // have two preimages, P(r mod 3 = 0) = 1/2. Modulo reduction x mod n gives P(r < 2^30) = 1/2.
    // Unbiased: 1/3 each. Both statistics below are chi2(2) under the null.
    const std::uint32_t n = 3u << 30;
    const int draws = 300000;
    auto run = [&](auto&& draw) {
      SplitMix64 rng(99);
      std::vector<std::uint64_t> by_residue(3, 0), by_third(3, 0);
      for (int i = 0; i < draws; ++i) {
        const std::uint32_t r = draw(rng);
        by_residue[r % 3]++;
        by_third[r >> 30]++;
      }
      return std::array<double, 2>{chi_square_equal(by_residue), chi_square_equal(by_third)};
    };
    const auto ours = run([&](SplitMix64& g) { return g.uniform_below(n); });
    CHECK(ours[0] < 13.816);  // chi2(2) quantile 0.999
    CHECK(ours[1] < 13.816);
    // The same statistics detect the biased reductions easily (the test has power).
    const auto no_rejection = run([&](SplitMix64& g) {
      return static_cast<std::uint32_t>(((g.next() >> 32) * std::uint64_t{n}) >> 32);
    });
    const auto modulo =
        run([&](SplitMix64& g) { return static_cast<std::uint32_t>((g.next() >> 32) % n); });
    CHECK(no_rejection[0] > 1000);
    CHECK(modulo[1] > 1000);
  }
  SUBCASE("rejection rate is (2^32 mod n) / 2^32") {
    // n = 3 * 2^30: 2^32 mod n = 2^30, so a quarter of the raw draws is rejected and 30000
    // draws use 40000 calls of next() on average (standard deviation about 115).
    SplitMix64 rng(5);
    const SplitMix64 start = rng;
    for (int i = 0; i < 30000; ++i) rng.uniform_below(3u << 30);
    const auto calls = static_cast<double>(calls_between(start, rng, 100000));
    CHECK(calls > 40000 - 600);
    CHECK(calls < 40000 + 600);
    // A power of two never rejects.
    SplitMix64 pow2(5);
    const SplitMix64 start2 = pow2;
    for (int i = 0; i < 1000; ++i) pow2.uniform_below(1u << 20);
    CHECK(calls_between(start2, pow2, 10000) == 1000);
  }
}

TEST_CASE("SplitMix64::uniform01: 53-bit doubles in [0, 1)") {
  SplitMix64 rng(5);
  CHECK(rng.uniform01() == 0x1.8c0cec328e270p-2);
  CHECK(rng.uniform01() == 0x1.812e629b272e6p-1);
  CHECK(rng.uniform01() == 0x1.dc969f80835e0p-3);
  double sum = 0;
  bool in_range = true;
  for (int i = 0; i < 100000; ++i) {
    const double x = rng.uniform01();
    in_range = in_range && x >= 0.0 && x < 1.0;
    sum += x;
  }
  CHECK(in_range);
  CHECK(sum / 100000 == doctest::Approx(0.5).epsilon(0.01));  // sd of the mean ~0.001
}

TEST_CASE("SplitMix64::stream: specified, reproducible, distinct per (seed, a, b)") {
  struct Case {
    std::uint64_t seed, a, b;
    std::uint64_t first, second;
  };
  const Case cases[] = {
      {0, 0, 0, 0x5F11C6E60B112EECull, 0xD4A0F51EE9D96B25ull},
      {0, 1, 0, 0x1B1B7093C6E2B349ull, 0x7B6BE874AFD1246Eull},
      {0, 0, 1, 0x6EBD44399382C891ull, 0xE050EBA8C9AF47F3ull},
      {42, 3, 7, 0x5132467CC74B7957ull, 0x0250C33E084ED0AEull},
      {0xFFFFFFFFFFFFFFFFull, 0xFFFFFFFFFFFFFFFEull, 5, 0xECC804EFE131DE29ull,
       0xDB849B8B06BB2353ull},
  };
  for (const Case& c : cases) {
    CAPTURE(c.seed);
    CAPTURE(c.a);
    CAPTURE(c.b);
    SplitMix64 rng = SplitMix64::stream(c.seed, c.a, c.b);
    CHECK(rng.next() == c.first);
    CHECK(rng.next() == c.second);
  }
  // The stream's starting state is the documented expression (first output = mix(state + gamma)).
  const std::uint64_t state = 0xD03692F2DEE8A777ull;  // stream(42, 3, 7), from the Python
  CHECK(SplitMix64::stream(42, 3, 7).next() == SplitMix64(state).next());
  static_assert(SplitMix64::stream(42, 3, 7).next() == 0x5132467CC74B7957ull);
  // b defaults to 0.
  CHECK(SplitMix64::stream(9, 4).next() == SplitMix64::stream(9, 4, 0).next());

  SUBCASE("reproducible") {
    SplitMix64 x = SplitMix64::stream(123, 45, 6), y = SplitMix64::stream(123, 45, 6);
    bool same = true;
    for (int i = 0; i < 1000; ++i) same = same && x.next() == y.next();
    CHECK(same);
  }
  SUBCASE("different (seed, a, b) give different streams") {
    std::set<std::uint64_t> first_outputs;
    std::size_t made = 0;
    for (std::uint64_t seed : {0ull, 1ull, 42ull, 0xFFFFFFFFFFFFFFFFull})
      for (std::uint64_t a = 0; a < 1000; ++a)
        for (std::uint64_t b = 0; b < 4; ++b) {
          first_outputs.insert(SplitMix64::stream(seed, a, b).next());
          ++made;
        }
    CHECK(first_outputs.size() == made);  // no two of 16000 streams start alike
    for (std::uint64_t a = 0; a < 50; ++a)
      for (std::uint64_t b = 0; b < 50; ++b)
        if (a != b) CHECK(SplitMix64::stream(7, a, b).next() != SplitMix64::stream(7, b, a).next());
    // A stream is not the plain generator of the same seed.
    CHECK(SplitMix64::stream(7, 0, 0).next() != SplitMix64(7).next());
  }
  SUBCASE("neighbouring detections are uncorrelated") {
    // First outputs of streams a and a + 1 differ in 32 of 64 bits on average (sd of the mean
    // over 2000 pairs: 4 / sqrt(2000) ~ 0.09).
    double bits = 0;
    for (std::uint64_t a = 0; a < 2000; ++a)
      bits += std::popcount(SplitMix64::stream(2024, a).next() ^
                            SplitMix64::stream(2024, a + 1).next());
    CHECK(bits / 2000 > 31.5);
    CHECK(bits / 2000 < 32.5);
  }
}

TEST_CASE("sweep_id: FNV-1a 64, the published test vectors and a nuScenes token") {
  // Vectors of the FNV reference test suite (Noll), and the Python formula of random.hpp.
  static_assert(mvp::sweep_id("") == 0xcbf29ce484222325ull);
  CHECK(mvp::sweep_id("a") == 0xaf63dc4c8601ec8cull);
  CHECK(mvp::sweep_id("foobar") == 0x85944171f73967e8ull);
  CHECK(mvp::sweep_id("ca9a282c9e77460f8360f564131a8af5") == 0x95c6ea6e1b0d5c82ull);
  CHECK(mvp::sweep_id("000008") == 0xe3097e9efd2367a5ull);
  CHECK(mvp::sweep_id("000008") != mvp::sweep_id("000009"));
}
