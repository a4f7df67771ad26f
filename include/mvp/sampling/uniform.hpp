#pragma once
// Uniform sampling without replacement: `count` distinct mask pixels, each subset equally
// likely (the paper's Sample_tau; the reference's randperm(n)[:tau]).
//
// n > count: Floyd's algorithm, drawing j in [0, i] for i = n - count .. n - 1 with
//   SplitMix64::uniform_below and keeping j, or i if j was already kept; O(count) with an
//   open-addressing set in scratch. Samples are emitted in the order they were kept.
// n <= count: all n pixels in random order (Fisher-Yates: for i = n-1 .. 1 swap i with
//   uniform_below(i + 1)); if `pad`, followed by count - n copies of the first one, as the
//   reference does (so every mask yields exactly `count` samples); otherwise only n.
// Pixels are indexed in the mask's row-major order (InstanceMask::pixel).
#include <cstdint>
#include <string_view>
#include <vector>

#include "mvp/core/error.hpp"
#include "mvp/sampling/sampler.hpp"

namespace mvp {

struct UniformSampler {
  static constexpr std::string_view name = "uniform";
  int count = 50;   // tau, samples per mask
  bool pad = true;  // pad masks with fewer than `count` pixels like the reference

  UniformSampler() = default;
  explicit UniformSampler(int count_, bool pad_ = true) : count(count_), pad(pad_) {
    if (count <= 0) detail::fail("UniformSampler: count = ", count, " (must be > 0)");
  }

  template <class Scalar>
  void sample(const InstanceMask& mask, std::size_t /*detection*/, Scalar centre, SplitMix64& rng,
              SamplerScratch& scratch, std::vector<Vec2<Scalar>>& out) const {
    const std::size_t n = mask.num_pixels();
    const auto tau = static_cast<std::size_t>(count);
    if (n == 0) return;
    if (n > std::size_t{0xFFFFFFFFu} - 1)
      detail::fail("UniformSampler: mask with ", n, " pixels exceeds 2^32");
    if (n <= tau) {
      auto& perm = scratch.indices;
      perm.resize(n);
      for (std::size_t i = 0; i < n; ++i) perm[i] = static_cast<std::uint32_t>(i);
      for (std::size_t i = n - 1; i > 0; --i)
        std::swap(perm[i], perm[rng.uniform_below(static_cast<std::uint32_t>(i + 1))]);
      for (std::size_t i = 0; i < n; ++i) detail::append_pixel(out, mask.pixel(perm[i]), centre);
      if (pad)
        for (std::size_t i = n; i < tau; ++i)
          detail::append_pixel(out, mask.pixel(perm[0]), centre);
      return;
    }
    // Floyd's algorithm with an open-addressing set of kept indices (stored + 1; 0 = empty).
    std::size_t slots = 16;
    while (slots < 2 * tau) slots *= 2;
    auto& table = scratch.table;
    table.assign(slots, 0);
    const std::size_t mask_bits = slots - 1;
    auto insert = [&](std::uint32_t v) {  // true if v was not yet in the set
      std::size_t h = static_cast<std::size_t>(SplitMix64::mix(v)) & mask_bits;
      while (table[h] != 0) {
        if (table[h] == v + 1) return false;
        h = (h + 1) & mask_bits;
      }
      table[h] = v + 1;
      return true;
    };
    for (std::size_t i = n - tau; i < n; ++i) {
      const std::uint32_t j = rng.uniform_below(static_cast<std::uint32_t>(i + 1));
      const std::uint32_t kept = insert(j) ? j : static_cast<std::uint32_t>(i);
      if (kept != j) insert(kept);
      detail::append_pixel(out, mask.pixel(kept), centre);
    }
  }
};
static_assert(MaskSampler<UniformSampler, float>);
static_assert(MaskSampler<UniformSampler, double>);

}  // namespace mvp
