// The mask samplers (sampling/uniform.hpp, stratified.hpp, given.hpp) against oracles built
// from full-image bitmaps: counts, distinctness, containment, padding, the pixel-centre offset,
// determinism per seed, exact outputs against an independent Python implementation, uniformity
// (chi-square), evenness of stratified sampling against uniform sampling, GivenSamples
// grouping and validation, and the MaskSampler concept. The properties every sampler shares run
// over every sampler of the list mvp::MaskSamplers (sampling/samplers.hpp), float and double.
//
// Exact expected samples were produced once by /usr/bin/python3 running the pure-Python
// reference in docs/SAMPLING.md ("Reproducing samples in Python") on the same masks, built there
// from the same integer formulas; chi-square critical values (p = 0.001) by the same Python.
#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <map>
#include <random>
#include <set>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include "mvp/sampling/given.hpp"
#include "mvp/sampling/sampler.hpp"
#include "mvp/sampling/samplers.hpp"
#include "support/list_cases.hpp"

// Every member of the class templates compiles for both scalars; the listed samplers' members
// are instantiated for both by the list-wide tests below.
template struct mvp::GivenSamples<float>;
template struct mvp::GivenSamples<double>;
template struct mvp::GivenSampler<float>;
template struct mvp::GivenSampler<double>;

namespace {

using mvp::ImageSize;
using mvp::InstanceMask;
using mvp::SplitMix64;
using Pixel = std::pair<int, int>;  // (x, y)

// ---- concept checks --------------------------------------------------------------------------

struct NoName {
  template <class Scalar>
  void sample(const InstanceMask&, std::size_t, Scalar, SplitMix64&, mvp::SamplerScratch&,
              std::vector<mvp::Vec2<Scalar>>&) const {}
};
struct NoSample {
  static constexpr std::string_view name = "no-sample";
};
// (The listed samplers are checked against the concept in sampling/samplers.hpp.)
static_assert(mvp::MaskSampler<mvp::GivenSampler<float>, float>);
static_assert(mvp::MaskSampler<mvp::GivenSampler<double>, double>);
static_assert(!mvp::MaskSampler<mvp::GivenSampler<float>, double>);  // wrong output type
static_assert(!mvp::MaskSampler<NoName, float>);
static_assert(!mvp::MaskSampler<NoSample, float>);
static_assert(!mvp::MaskSampler<int, double>);
// GivenSampler keeps a pointer to its samples: binding it to a temporary would dangle.
static_assert(std::is_constructible_v<mvp::GivenSampler<float>, const mvp::GivenSamples<float>&>);
static_assert(!std::is_constructible_v<mvp::GivenSampler<float>, mvp::GivenSamples<float>>);
static_assert(!std::is_constructible_v<mvp::GivenSampler<double>, const mvp::GivenSamples<double>>);

// ---- oracle masks ----------------------------------------------------------------------------

// A full-image bitmap, the oracle; the InstanceMask is built from it, and its pixels listed in
// row-major order (by y, then x) by a plain scan.
struct MaskCase {
  std::string name;
  ImageSize size;
  std::vector<std::uint8_t> bits;
  InstanceMask mask;
  std::vector<Pixel> pixels;
  bool at(int x, int y) const {
    return x >= 0 && y >= 0 && x < size.width && y < size.height &&
           bits[static_cast<std::size_t>(y) * static_cast<std::size_t>(size.width) +
                static_cast<std::size_t>(x)] != 0;
  }
};

template <class Inside>
MaskCase paint(std::string name, ImageSize size, Inside inside) {
  MaskCase c{std::move(name), size, {}, {}, {}};
  c.bits.assign(static_cast<std::size_t>(size.width) * static_cast<std::size_t>(size.height), 0);
  for (int y = 0; y < size.height; ++y)
    for (int x = 0; x < size.width; ++x)
      if (inside(x, y)) {
        c.bits[static_cast<std::size_t>(y * size.width + x)] = 1;
        c.pixels.emplace_back(x, y);
      }
  c.mask = InstanceMask::from_binary(c.bits.data(), size, static_cast<std::size_t>(size.width));
  return c;
}

MaskCase rect(std::string name, ImageSize size, int x0, int y0, int x1, int y1) {
  return paint(std::move(name), size,
               [=](int x, int y) { return x >= x0 && x < x1 && y >= y0 && y < y1; });
}

// Pixel centres inside the ellipse with centre (cx, cy) and semi-axes rx, ry, in integers.
MaskCase ellipse(std::string name, ImageSize size, int cx, int cy, int rx, int ry) {
  return paint(std::move(name), size, [=](int x, int y) {
    const long dx = 2 * x + 1 - 2 * cx, dy = 2 * y + 1 - 2 * cy;
    return dx * dx * ry * ry + dy * dy * rx * rx <= 4L * rx * rx * ry * ry;
  });
}

// Pixel centres at distance [r_in, r_out] from (cx, cy).
MaskCase ring(std::string name, ImageSize size, int cx, int cy, int r_in, int r_out) {
  return paint(std::move(name), size, [=](int x, int y) {
    const long dx = 2 * x + 1 - 2 * cx, dy = 2 * y + 1 - 2 * cy, d2 = dx * dx + dy * dy;
    return d2 >= 4L * r_in * r_in && d2 <= 4L * r_out * r_out;
  });
}

// The L of the golden tests: a vertical bar [5, 13) x [4, 34) and a foot [13, 45) x [26, 34).
MaskCase l_shape() {
  return paint("L", {50, 40}, [](int x, int y) {
    return (x >= 5 && x < 13 && y >= 4 && y < 34) || (x >= 13 && x < 45 && y >= 26 && y < 34);
  });
}

// Independent pixels with probability percent / 100 (std::mt19937's raw output is specified).
MaskCase sparse(std::string name, ImageSize size, unsigned percent, std::uint32_t seed) {
  std::mt19937 rng(seed);
  std::vector<std::uint8_t> coin(static_cast<std::size_t>(size.width * size.height));
  for (auto& c : coin) c = rng() % 100 < percent ? 1 : 0;
  return paint(std::move(name), size, [&](int x, int y) {
    return coin[static_cast<std::size_t>(y * size.width + x)] != 0;
  });
}

std::vector<MaskCase> all_cases() {
  const ImageSize img{64, 48};
  std::vector<MaskCase> c;
  c.push_back(rect("rectangle", img, 10, 5, 40, 30));
  c.push_back(rect("golden rectangle", {20, 10}, 3, 2, 10, 7));
  c.push_back(ellipse("ellipse", img, 30, 20, 17, 11));
  c.push_back(ring("ring", img, 32, 24, 12, 20));
  c.push_back(l_shape());
  c.push_back(sparse("sparse 5%", img, 5, 11));
  c.push_back(sparse("sparse 40%", img, 40, 12));
  c.push_back(paint("checkerboard", img, [](int x, int y) {
    return x >= 8 && x < 24 && y >= 4 && y < 20 && (x + y) % 2 == 0;
  }));
  c.push_back(paint("two blobs", img, [](int x, int y) {
    return (x >= 2 && x < 9 && y >= 3 && y < 9) || (x >= 40 && x < 60 && y >= 30 && y < 33);
  }));
  c.push_back(rect("1 pixel", img, 20, 20, 21, 21));
  c.push_back(rect("1 pixel top-left", img, 0, 0, 1, 1));
  c.push_back(rect("1 pixel bottom-right", img, 63, 47, 64, 48));
  c.push_back(rect("empty", img, 0, 0, 0, 0));
  c.push_back(rect("top-left corner", img, 0, 0, 13, 9));
  c.push_back(rect("bottom-right corner", img, 50, 40, 64, 48));
  c.push_back(rect("whole image", img, 0, 0, 64, 48));
  c.push_back(rect("one row", img, 3, 17, 61, 18));
  c.push_back(rect("one column", img, 33, 0, 34, 48));
  c.push_back(rect("four pixels", img, 62, 10, 64, 12));  // at the right border
  return c;
}

// ---- helpers ---------------------------------------------------------------------------------

// The integer pixels of samples out[from..], checking that each is (x + centre, y + centre).
template <class Scalar>
std::vector<Pixel> as_pixels(const std::vector<mvp::Vec2<Scalar>>& out, std::size_t from,
                             Scalar centre, bool& integral) {
  std::vector<Pixel> px;
  integral = true;
  for (std::size_t i = from; i < out.size(); ++i) {
    const Scalar x = out[i].x() - centre, y = out[i].y() - centre;
    integral = integral && x == std::floor(x) && y == std::floor(y);
    px.emplace_back(static_cast<int>(std::lround(x)), static_cast<int>(std::lround(y)));
  }
  return px;
}

bool all_inside(const MaskCase& c, const std::vector<Pixel>& px) {
  return std::all_of(px.begin(), px.end(), [&](const Pixel& p) { return c.at(p.first, p.second); });
}

bool all_distinct(std::vector<Pixel> px) {
  std::sort(px.begin(), px.end());
  return std::adjacent_find(px.begin(), px.end()) == px.end();
}

// The message of the mvp::Error thrown by f ("" if none was thrown).
template <class F>
std::string error_of(F&& f) {
  try {
    f();
  } catch (const mvp::Error& e) {
    return e.what();
  }
  return "";
}

bool has(const std::string& s, const std::string& part) {
  return s.find(part) != s.npos;
}

// Pearson's statistic of observed counts against equal expected counts: chi2(cells - 1) for
// multinomial counts (subsets, permutations).
double chi_square_equal(const std::vector<std::uint64_t>& counts) {
  std::uint64_t total = 0;
  for (auto c : counts) total += c;
  const double expected = double(total) / double(counts.size());
  double x2 = 0;
  for (auto c : counts) x2 += (double(c) - expected) * (double(c) - expected) / expected;
  return x2;
}

// Per-pixel counts of k-of-n sampling without replacement over T trials are not multinomial:
// each has variance T p (1 - p), p = k / n, and their covariance is a scaled rank n - 1
// projection, so Pearson's statistic times (n - 1) / (n - k) is chi2(n - 1) under the null.
double chi_square_without_replacement(const std::vector<std::uint64_t>& counts, std::size_t k) {
  const std::size_t n = counts.size();
  return chi_square_equal(counts) * double(n - 1) / double(n - k);
}

template <class Sampler, class Scalar>
std::vector<Pixel> draw(const Sampler& s, const MaskCase& c, SplitMix64 rng, Scalar centre = 0.5) {
  mvp::SamplerScratch scratch;
  std::vector<mvp::Vec2<Scalar>> out;
  s.sample(c.mask, 0, centre, rng, scratch, out);
  bool integral = false;
  auto px = as_pixels(out, 0, centre, integral);
  REQUIRE(integral);
  return px;
}

// Largest distance (pixels) from a mask pixel to its nearest sample: the largest empty disc
// centred on the mask, brute force.
double covering_radius(const MaskCase& c, const std::vector<Pixel>& samples) {
  long worst = 0;
  for (const Pixel& p : c.pixels) {
    long best = std::numeric_limits<long>::max();
    for (const Pixel& s : samples) {
      const long dx = p.first - s.first, dy = p.second - s.second;
      best = std::min(best, dx * dx + dy * dy);
    }
    worst = std::max(worst, best);
  }
  return std::sqrt(double(worst));
}

// The properties every pixel sampler has, over every oracle mask, several counts (and n - 1,
// n, n + 1), pad on and off, both pixel centres and three seeds; one scratch is shared across
// all calls on purpose (reuse must not leak state). Samples are appended after what `out` held;
// each is (x + centre, y + centre) for an integer mask pixel (x, y). n > count: count distinct
// pixels. n <= count: the n pixels once each (in row-major order if `row_major_when_small`,
// else in any order), then, with pad, count - n copies of the first sample.
template <class Sampler, class Scalar>
void check_counts_and_padding(std::vector<int> base_counts, bool row_major_when_small) {
  mvp::SamplerScratch scratch;
  const mvp::Vec2<Scalar> sentinel(Scalar(-7), Scalar(-9));
  for (const MaskCase& c : all_cases()) {
    const std::size_t n = c.pixels.size();
    REQUIRE(c.mask.num_pixels() == n);
    std::vector<Pixel> sorted_pixels = c.pixels;
    std::sort(sorted_pixels.begin(), sorted_pixels.end());
    std::vector<int> counts = base_counts;
    if (n > 1) counts.insert(counts.end(), {int(n) - 1, int(n), int(n) + 1});
    for (int count : counts)
      for (bool pad : {true, false})
        for (Scalar centre : {Scalar(0.5), Scalar(0)})
          for (std::uint64_t seed : {1u, 2u, 3u}) {
            CAPTURE(c.name);
            CAPTURE(count);
            CAPTURE(pad);
            CAPTURE(centre);
            CAPTURE(seed);
            const Sampler sampler(count, pad);
            SplitMix64 rng = SplitMix64::stream(seed, 0);
            std::vector<mvp::Vec2<Scalar>> out{sentinel};
            sampler.sample(c.mask, 0, centre, rng, scratch, out);
            REQUIRE(out.size() >= 1);
            CHECK(out[0] == sentinel);
            bool integral = false;
            const auto px = as_pixels(out, 1, centre, integral);
            CHECK(integral);
            CHECK(all_inside(c, px));
            const auto k = static_cast<std::size_t>(count);
            if (n == 0) {
              CHECK(px.empty());
            } else if (n > k) {
              CHECK(px.size() == k);
              CHECK(all_distinct(px));
            } else {
              REQUIRE(px.size() == (pad ? k : n));
              std::vector<Pixel> head(px.begin(), px.begin() + static_cast<long>(n));
              if (row_major_when_small) {
                CHECK(head == c.pixels);
              } else {
                std::sort(head.begin(), head.end());
                CHECK(head == sorted_pixels);
              }
              bool copies = true;
              for (std::size_t i = n; i < px.size(); ++i) copies = copies && px[i] == px[0];
              CHECK(copies);
            }
          }
  }
}

const MaskCase& find_case(const std::vector<MaskCase>& cases, const std::string& name) {
  for (const MaskCase& c : cases)
    if (c.name == name) return c;
  FAIL("no mask case " << name);
  return cases.front();
}

// What the list-wide tests must know of each sampler of mvp::MaskSamplers that its type does
// not say. The primary template is undefined: a sampler added to the list without an entry
// here is a compile error naming it.
template <class Sampler>
struct SamplerFacts;
template <>
struct SamplerFacts<mvp::UniformSampler> {
  static constexpr std::string_view type_name = "UniformSampler";  // as its errors name it
  static constexpr bool row_major_when_small = false;  // n <= count: a random permutation
};
template <>
struct SamplerFacts<mvp::StratifiedSampler> {
  static constexpr std::string_view type_name = "StratifiedSampler";
  static constexpr bool row_major_when_small = true;  // n <= count: no draw, row-major
};

template <class Sampler>
using SamplerCases = mvp::test::BothScalars<Sampler>;
using ListedSamplers = mvp::test::ListCases<SamplerCases, mvp::MaskSamplers>;
static_assert(std::tuple_size_v<ListedSamplers> == 2 * mvp::MaskSamplers::size);

}  // namespace

// ---- Every listed sampler --------------------------------------------------------------------

TEST_CASE_TEMPLATE_DEFINE(
    "every listed sampler: counts, distinct pixels inside the mask, "
    "padding, centre",
    C, counts_and_padding) {
  using Sampler = typename C::Type;
  check_counts_and_padding<Sampler, typename C::Scalar>(
      {1, 2, 3, 5, 12, 50, 137}, SamplerFacts<Sampler>::row_major_when_small);
}
TEST_CASE_TEMPLATE_APPLY(counts_and_padding, ListedSamplers);

TEST_CASE_TEMPLATE_DEFINE(
    "every listed sampler: same seed identical, another seed or "
    "detection different, float equal to double",
    C, determinism) {
  using Sampler = typename C::Type;
  using Scalar = typename C::Scalar;
  using Other = std::conditional_t<std::is_same_v<Scalar, float>, double, float>;
  for (const MaskCase& c : all_cases()) {
    if (c.pixels.size() < 100) continue;
    CAPTURE(c.name);
    const auto sampler = mvp::make_sampler<Sampler>({.count = 10, .pad = false});
    for (std::uint64_t seed = 0; seed < 5; ++seed) {
      const auto a = draw<Sampler, Scalar>(sampler, c, SplitMix64::stream(seed, 4));
      CHECK(a == draw<Sampler, Scalar>(sampler, c, SplitMix64::stream(seed, 4)));
      // The scalar changes the coordinates' type, not the pixels.
      CHECK(a == draw<Sampler, Other>(sampler, c, SplitMix64::stream(seed, 4)));
      // Another seed or another detection: another ordered sample. Uniform: equal with
      // probability below 100^-10; stratified: ten strata of >= 10 pixels, all ten coincide
      // with probability <= 10^-10.
      CHECK(a != draw<Sampler, Scalar>(sampler, c, SplitMix64::stream(seed + 1, 4)));
      CHECK(a != draw<Sampler, Scalar>(sampler, c, SplitMix64::stream(seed, 5)));
    }
  }
}
TEST_CASE_TEMPLATE_APPLY(determinism, ListedSamplers);

TEST_CASE_TEMPLATE_DEFINE("every listed sampler: count <= 0 is an mvp::Error naming count", C,
                          bad_count) {
  using Sampler = typename C::Type;
  for (int count : {0, -1, -50}) {
    CAPTURE(count);
    for (bool pad : {false, true}) {
      const std::string e = error_of([&] { (void)mvp::make_sampler<Sampler>({count, pad}); });
      CHECK(has(e, std::string(SamplerFacts<Sampler>::type_name)));
      CHECK(has(e, "count = " + std::to_string(count)));
    }
  }
  CHECK(error_of([] { (void)mvp::make_sampler<Sampler>({1, false}); }).empty());
}
TEST_CASE_TEMPLATE_APPLY(bad_count, ListedSamplers);

TEST_CASE_TEMPLATE_DEFINE("every listed sampler reuses its scratch: no allocation once warm", C,
                          reuse) {
  using Sampler = typename C::Type;
  using Scalar = typename C::Scalar;
  const auto cases = all_cases();
  for (const mvp::SamplerOptions options :
       {mvp::SamplerOptions{50, false}, mvp::SamplerOptions{50, true},
        mvp::SamplerOptions{137, false}, mvp::SamplerOptions{20, true}}) {
    CAPTURE(options.count);
    CAPTURE(options.pad);
    const auto sampler = mvp::make_sampler<Sampler>(options);
    mvp::SamplerScratch scratch;
    std::vector<mvp::Vec2<Scalar>> out;
    out.reserve(256);
    auto pass = [&](std::uint64_t seed) {
      for (std::size_t d = 0; d < cases.size(); ++d) {
        out.clear();
        SplitMix64 rng = SplitMix64::stream(seed, d);
        sampler.sample(cases[d].mask, d, Scalar(0.5), rng, scratch, out);
      }
    };
    pass(1);  // warm-up over every mask
    const auto* indices = scratch.indices.data();
    const auto* table = scratch.table.data();
    const auto* samples = out.data();
    for (std::uint64_t seed = 2; seed < 6; ++seed) pass(seed);
    CHECK(scratch.indices.data() == indices);
    CHECK(scratch.table.data() == table);
    CHECK(out.data() == samples);
  }
}
TEST_CASE_TEMPLATE_APPLY(reuse, ListedSamplers);

// ---- UniformSampler --------------------------------------------------------------------------

TEST_CASE_TEMPLATE("UniformSampler: exact samples of an independent Python implementation", Scalar,
                   float, double) {
  const auto cases = all_cases();
  auto find = [&](const std::string& name) -> const MaskCase& { return find_case(cases, name); };
  const MaskCase& golden_rect = find("golden rectangle");  // [3, 10) x [2, 7) in 20 x 10
  const MaskCase& golden_ellipse = find("ellipse");        // centre (30, 20), axes 17, 11
  REQUIRE(golden_rect.pixels.size() == 35);
  REQUIRE(golden_ellipse.pixels.size() == 596);

  SUBCASE("Floyd: 10 of 35, stream(2024, 3), centre 0.5") {
    const std::vector<Pixel> expected = {{3, 5}, {4, 5}, {7, 2}, {3, 6}, {8, 3},
                                         {7, 5}, {6, 6}, {4, 4}, {3, 2}, {4, 2}};
    CHECK(draw<mvp::UniformSampler, Scalar>(mvp::UniformSampler(10), golden_rect,
                                            SplitMix64::stream(2024, 3)) == expected);
  }
  SUBCASE("Fisher-Yates and padding: 40 of 35, stream(2024, 4), centre 0") {
    const std::vector<Pixel> expected = {
        {4, 5}, {5, 5}, {8, 5}, {7, 2}, {5, 4}, {5, 3}, {6, 2}, {3, 2}, {4, 3}, {3, 5},
        {8, 6}, {5, 6}, {3, 3}, {8, 4}, {4, 6}, {3, 6}, {4, 2}, {9, 5}, {6, 3}, {9, 6},
        {8, 2}, {7, 5}, {9, 3}, {7, 6}, {4, 4}, {6, 5}, {7, 3}, {6, 6}, {9, 2}, {7, 4},
        {5, 2}, {6, 4}, {3, 4}, {8, 3}, {9, 4}, {4, 5}, {4, 5}, {4, 5}, {4, 5}, {4, 5}};
    CHECK(draw<mvp::UniformSampler, Scalar>(mvp::UniformSampler(40, true), golden_rect,
                                            SplitMix64::stream(2024, 4), Scalar(0)) == expected);
  }
  SUBCASE("Floyd: 12 of 596 (ellipse), stream(7, 0)") {
    const std::vector<Pixel> expected = {{24, 17}, {44, 18}, {35, 24}, {25, 20},
                                         {21, 24}, {22, 25}, {36, 21}, {13, 19},
                                         {22, 21}, {23, 11}, {16, 14}, {31, 28}};
    CHECK(draw<mvp::UniformSampler, Scalar>(mvp::UniformSampler(12), golden_ellipse,
                                            SplitMix64::stream(7, 0)) == expected);
  }
}

TEST_CASE("UniformSampler: each pixel is chosen with probability count / n (chi-square)") {
  // A 30-pixel mask of diagonal stripes, 5 samples, 60000 seeds: expected 10000 per pixel.
  const MaskCase c =
      paint("stripes", {10, 10}, [](int x, int y) { return (7 * x + 3 * y) % 10 < 3; });
  REQUIRE(c.pixels.size() == 30);
  const int count = 5;
  const mvp::UniformSampler sampler(count);
  std::map<Pixel, std::size_t> index;
  for (const Pixel& p : c.pixels) index.emplace(p, index.size());
  std::vector<std::uint64_t> hits(c.pixels.size(), 0);
  for (std::uint64_t t = 0; t < 60000; ++t)
    for (const Pixel& p : draw<mvp::UniformSampler, float>(sampler, c, SplitMix64::stream(31, t)))
      hits[index.at(p)]++;
  CHECK(chi_square_without_replacement(hits, count) < 49.588);  // chi2(29) quantile 0.999
}

TEST_CASE("UniformSampler: every subset equally likely; pairs not correlated") {
  // 3 of 7 pixels (Floyd's path): 35 subsets, 70000 seeds, 2000 expected per subset.
  const MaskCase c = paint("seven", {4, 4}, [](int x, int y) {
    return (y == 0 && x < 3) || (x == 0 && y > 0) || (y == 3 && x == 2);
  });
  REQUIRE(c.pixels.size() == 7);
  std::map<Pixel, std::size_t> index;
  for (const Pixel& p : c.pixels) index.emplace(p, index.size());
  std::map<unsigned, std::uint64_t> subsets;  // bit set of pixel indices -> count
  std::vector<std::uint64_t> pairs(49, 0);
  const mvp::UniformSampler sampler(3);
  const std::uint64_t trials = 70000;
  for (std::uint64_t t = 0; t < trials; ++t) {
    const auto px = draw<mvp::UniformSampler, double>(sampler, c, SplitMix64::stream(77, t));
    unsigned bits = 0;
    for (const Pixel& p : px) bits |= 1u << index.at(p);
    subsets[bits]++;
    for (std::size_t i = 0; i < px.size(); ++i)
      for (std::size_t j = i + 1; j < px.size(); ++j) {
        const auto a = index.at(px[i]), b = index.at(px[j]);
        pairs[std::min(a, b) * 7 + std::max(a, b)]++;
      }
  }
  REQUIRE(subsets.size() == 35);
  std::vector<std::uint64_t> subset_counts;
  for (const auto& [bits, n] : subsets) subset_counts.push_back(n);
  CHECK(chi_square_equal(subset_counts) < 65.247);  // chi2(34) quantile 0.999
  // Each of the 21 pairs in k(k - 1) / (n(n - 1)) = 1/7 of the trials (10000, sd ~ 93).
  for (std::size_t a = 0; a < 7; ++a)
    for (std::size_t b = a + 1; b < 7; ++b) {
      CAPTURE(a);
      CAPTURE(b);
      CHECK(double(pairs[a * 7 + b]) == doctest::Approx(10000).epsilon(0.05));
    }
}

TEST_CASE("UniformSampler: masks with n <= count come in uniformly random order") {
  // 4 pixels, count 6 (Fisher-Yates and padding): the first 4 samples are one of 24
  // permutations, each with probability 1/24 (48000 seeds, 2000 expected each).
  const MaskCase c = rect("four", {8, 8}, 2, 3, 4, 5);
  std::map<std::vector<Pixel>, std::uint64_t> perms;
  for (std::uint64_t t = 0; t < 48000; ++t) {
    auto px =
        draw<mvp::UniformSampler, float>(mvp::UniformSampler(6, true), c, SplitMix64::stream(4, t));
    REQUIRE(px.size() == 6);
    px.resize(4);
    perms[px]++;
  }
  REQUIRE(perms.size() == 24);
  std::vector<std::uint64_t> counts;
  for (const auto& [p, n] : perms) counts.push_back(n);
  CHECK(chi_square_equal(counts) < 49.728);  // chi2(23) quantile 0.999
}

TEST_CASE("UniformSampler and StratifiedSampler defaults: tau = 50; uniform pads, stratified not") {
  const mvp::UniformSampler defaults;
  CHECK(defaults.count == 50);  // tau of the paper
  CHECK(defaults.pad);          // like the reference
  const mvp::StratifiedSampler stratified_defaults;
  CHECK(stratified_defaults.count == 50);
  CHECK(!stratified_defaults.pad);
}

// ---- StratifiedSampler -----------------------------------------------------------------------

TEST_CASE_TEMPLATE("StratifiedSampler: exact samples of an independent Python implementation",
                   Scalar, float, double) {
  const auto cases = all_cases();
  auto find = [&](const std::string& name) -> const MaskCase& { return find_case(cases, name); };
  SUBCASE("ellipse, 12 samples, stream(7, 0)") {
    const std::vector<Pixel> expected = {{18, 14}, {26, 12}, {34, 17}, {40, 14},
                                         {19, 19}, {28, 19}, {35, 18}, {42, 19},
                                         {20, 27}, {24, 23}, {31, 23}, {44, 24}};
    CHECK(draw<mvp::StratifiedSampler, Scalar>(mvp::StratifiedSampler(12), find("ellipse"),
                                               SplitMix64::stream(7, 0)) == expected);
  }
  SUBCASE("L, 20 samples, stream(99, 5)") {
    const std::vector<Pixel> expected = {{5, 15},  {6, 15},  {9, 11},  {9, 18},  {12, 12},
                                         {6, 23},  {8, 21},  {14, 27}, {21, 27}, {32, 27},
                                         {12, 29}, {15, 29}, {24, 29}, {36, 30}, {41, 29},
                                         {11, 33}, {17, 33}, {26, 33}, {31, 33}, {41, 31}};
    CHECK(draw<mvp::StratifiedSampler, Scalar>(mvp::StratifiedSampler(20), find("L"),
                                               SplitMix64::stream(99, 5)) == expected);
  }
  SUBCASE("rectangle 7 x 5, 10 samples, SplitMix64(1)") {
    const std::vector<Pixel> expected = {{3, 3}, {5, 3}, {7, 3}, {8, 3}, {3, 5},
                                         {6, 4}, {7, 5}, {9, 4}, {3, 6}, {9, 6}};
    CHECK(draw<mvp::StratifiedSampler, Scalar>(mvp::StratifiedSampler(10), find("golden rectangle"),
                                               SplitMix64(1)) == expected);
  }
}

TEST_CASE("StratifiedSampler: one sample per stratum on thin masks") {
  // One row of n pixels: a single band, strata [floor(s n / k), floor((s + 1) n / k)). One
  // column of 200 pixels with k = 50: 50 bands of 4 rows, one sample each.
  struct Thin {
    MaskCase c;
    bool row;
    int k;
  };
  const Thin thins[] = {
      {rect("row 200", {256, 4}, 20, 2, 220, 3), true, 50},
      {rect("row 203", {256, 4}, 0, 3, 203, 4), true, 50},
      {rect("row 64", {64, 1}, 0, 0, 64, 1), true, 7},
      {rect("column 200", {4, 256}, 1, 30, 2, 230), false, 50},
  };
  for (const Thin& t : thins) {
    CAPTURE(t.c.name);
    const auto n = static_cast<int>(t.c.pixels.size());
    const int origin = t.row ? t.c.pixels.front().first : t.c.pixels.front().second;
    for (std::uint64_t seed = 0; seed < 20; ++seed) {
      const auto px = draw<mvp::StratifiedSampler, float>(mvp::StratifiedSampler(t.k), t.c,
                                                          SplitMix64::stream(seed, 0));
      REQUIRE(px.size() == static_cast<std::size_t>(t.k));
      std::vector<int> pos;
      for (const Pixel& p : px) pos.push_back((t.row ? p.first : p.second) - origin);
      std::sort(pos.begin(), pos.end());
      bool one_each = true;
      for (int s = 0; s < t.k; ++s)
        one_each = one_each && pos[static_cast<std::size_t>(s)] >= s * n / t.k &&
                   pos[static_cast<std::size_t>(s)] < (s + 1) * n / t.k;
      CHECK(one_each);
    }
  }
}

TEST_CASE("StratifiedSampler: covers compact masks more evenly than UniformSampler") {
  // Covering radius (largest distance from a mask pixel to its nearest sample, pixels) of 50
  // samples, mean over 40 seeds. Measured (float and double alike, the pixels do not depend on
  // the scalar):
  //   mask                   uniform mean / max   stratified mean / max   ratio of means
  //   rectangle 120 x 80     24.4 / 35.1          15.5 / 18.4             0.64
  //   ellipse 60 x 40        20.3 / 31.4          14.6 / 17.2             0.72
  //   ring r 14..30          11.4 / 14.6           8.1 /  9.4             0.71
  //   L (bars 8 px wide)      5.1 /  6.4           4.2 /  6.1             0.83
  //   one column of 300      13.0 / 26             5.0 /  5               0.38
  // The L gains least: its bands follow the bounding box's aspect, so in the 8-pixel-wide bar a
  // stratum is a column strip about 10 rows tall.
  struct Even {
    MaskCase c;
    double max_ratio;          // stratified mean / uniform mean must stay below
    bool worst_below_uniform;  // stratified's worst seed below uniform's mean
  };
  const Even masks[] = {
      {rect("rectangle 120 x 80", {160, 120}, 20, 20, 140, 100), 0.75, true},
      {ellipse("ellipse 60 x 40", {160, 120}, 80, 60, 60, 40), 0.82, true},
      {ring("ring", {64, 64}, 32, 32, 14, 30), 0.82, true},
      {l_shape(), 0.92, false},
      {rect("one column 300", {2, 320}, 1, 10, 2, 310), 0.5, true},
  };
  for (const Even& e : masks) {
    const MaskCase& c = e.c;
    CAPTURE(c.name);
    double uniform = 0, stratified = 0, stratified_worst = 0;
    const int seeds = 40;
    for (int seed = 0; seed < seeds; ++seed) {
      const auto rng = SplitMix64::stream(100 + std::uint64_t(seed), 0);
      const double u =
          covering_radius(c, draw<mvp::UniformSampler, float>(mvp::UniformSampler(50), c, rng));
      const double s = covering_radius(
          c, draw<mvp::StratifiedSampler, float>(mvp::StratifiedSampler(50), c, rng));
      uniform += u / seeds;
      stratified += s / seeds;
      stratified_worst = std::max(stratified_worst, s);
    }
    CAPTURE(uniform);
    CAPTURE(stratified);
    CAPTURE(stratified_worst);
    CHECK(stratified < e.max_ratio * uniform);
    if (e.worst_below_uniform) CHECK(stratified_worst < uniform);
  }
}

// ---- GivenSampler ----------------------------------------------------------------------------

TEST_CASE_TEMPLATE("GivenSamples::from_rows groups by detection and keeps the order", Scalar, float,
                   double) {
  const std::vector<int> det = {2, 0, 2, 1, 0, 2};
  const std::vector<Scalar> u = {Scalar(0.25), Scalar(1),  Scalar(2.5),
                                 Scalar(3),    Scalar(-4), Scalar(1e4)};
  const std::vector<Scalar> v = {Scalar(10), Scalar(11), Scalar(12.75),
                                 Scalar(13), Scalar(14), Scalar(15)};
  const auto g = mvp::GivenSamples<Scalar>::from_rows(det, u, v, 4);
  REQUIRE(g.num_detections() == 4);
  CHECK(g.offsets == std::vector<std::size_t>{0, 2, 3, 6, 6});
  REQUIRE(g.uv.size() == 6);
  // Detection 0: rows 1, 4; detection 1: row 3; detection 2: rows 0, 2, 5; detection 3: none.
  const std::size_t rows_in_order[] = {1, 4, 3, 0, 2, 5};
  for (std::size_t i = 0; i < 6; ++i) {
    CAPTURE(i);
    CHECK(g.uv[i].x() == u[rows_in_order[i]]);
    CHECK(g.uv[i].y() == v[rows_in_order[i]]);
  }

  const auto none = mvp::GivenSamples<Scalar>::from_rows({}, {}, {}, 3);
  CHECK(none.num_detections() == 3);
  CHECK(none.offsets == std::vector<std::size_t>{0, 0, 0, 0});
  CHECK(mvp::GivenSamples<Scalar>{}.num_detections() == 0);
}

TEST_CASE_TEMPLATE("GivenSamples::from_rows: bad rows are mvp::Error naming the row", Scalar, float,
                   double) {
  const Scalar nan = std::numeric_limits<Scalar>::quiet_NaN();
  const Scalar inf = std::numeric_limits<Scalar>::infinity();
  const std::vector<Scalar> u = {1, 2, 3, 4}, v = {5, 6, 7, 8};
  auto rows = [&](std::vector<int> det, std::vector<Scalar> uu, std::vector<Scalar> vv) {
    return error_of([&] { mvp::GivenSamples<Scalar>::from_rows(det, uu, vv, 3); });
  };
  const std::string negative = rows({0, 1, 2, -1}, u, v);
  CHECK(has(negative, "row 3"));
  CHECK(has(negative, "detection index -1"));
  const std::string too_big = rows({0, 3, 2, 1}, u, v);
  CHECK(has(too_big, "row 1"));
  CHECK(has(too_big, "detection index 3"));
  CHECK(has(rows({0, 1, 2, 0}, {1, 2, nan, 4}, v), "row 2"));
  CHECK(has(rows({0, 1, 2, 0}, u, {5, inf, 7, 8}), "row 1"));
  CHECK(has(rows({0, 1, 2, 0}, {-inf, 2, 3, 4}, v), "row 0"));
  CHECK(has(rows({0, 1, 2, 0}, u, {5, 6, 7, nan}), "not finite"));
  const std::string sizes = rows({0, 1, 2}, u, v);
  CHECK(has(sizes, "3 detection indices"));
  CHECK(has(sizes, "4 u"));
  CHECK(has(rows({0, 1, 2, 0}, u, {5, 6, 7}), "3 v"));
  CHECK(rows({0, 1, 2, 0}, u, v).empty());
}

TEST_CASE_TEMPLATE("GivenSampler: samples used exactly as given", Scalar, float, double) {
  const std::vector<int> det = {1, 0, 1};
  const std::vector<Scalar> u = {Scalar(10.3), Scalar(-2), Scalar(7.7)};
  const std::vector<Scalar> v = {Scalar(0.1), Scalar(5e3), Scalar(8)};
  const auto g = mvp::GivenSamples<Scalar>::from_rows(det, u, v, 2);
  const mvp::GivenSampler<Scalar> sampler(g);
  const MaskCase c = rect("r", {16, 16}, 2, 2, 6, 6);
  const InstanceMask empty;
  mvp::SamplerScratch scratch;
  for (const InstanceMask* mask : {&c.mask, &empty}) {  // the mask is not consulted
    SplitMix64 rng(3);
    const SplitMix64 before = rng;
    std::vector<mvp::Vec2<Scalar>> out{mvp::Vec2<Scalar>(Scalar(-1), Scalar(-1))};
    sampler.sample(*mask, 1, Scalar(0.5), rng, scratch, out);  // no centre offset
    REQUIRE(out.size() == 3);
    CHECK(out[0] == mvp::Vec2<Scalar>(Scalar(-1), Scalar(-1)));
    CHECK(out[1] == mvp::Vec2<Scalar>(u[0], v[0]));
    CHECK(out[2] == mvp::Vec2<Scalar>(u[2], v[2]));
    sampler.sample(*mask, 0, Scalar(0), rng, scratch, out);
    REQUIRE(out.size() == 4);
    CHECK(out[3] == mvp::Vec2<Scalar>(u[1], v[1]));
    CHECK(SplitMix64(before).next() == rng.next());  // draws nothing
  }
  std::vector<mvp::Vec2<Scalar>> out;
  SplitMix64 rng(0);
  const std::string e =
      error_of([&] { sampler.sample(c.mask, 2, Scalar(0.5), rng, scratch, out); });
  CHECK(has(e, "detection 2"));
  CHECK(has(e, "2 given"));
}
