#pragma once
// Stratified sampling: `count` mask pixels spread evenly over the mask's area (a jittered grid
// that follows the mask's shape), instead of the clumps and holes of uniform sampling.
//
// The mask is cut into B horizontal bands of whole rows with about equal pixel counts, where
// B = clamp(round(sqrt(count * box_height / box_width)), 1, min(count, box_height)) makes the
// cells roughly square. Band b gets floor(count * P(b) / n) - floor(count * P(b - 1) / n)
// samples, P(b) = pixels in bands 0..b (cumulative rounding down: each band within one sample
// of its share count * pixels(b) / n, exactly count in all). Inside a band the pixels are
// ordered column-major (by u, then v) and cut into as many strata of equal pixel count as the
// band has samples; one pixel is drawn uniformly (SplitMix64::uniform_below) inside each
// stratum. Every sample is a distinct pixel.
// Masks with n <= count pixels yield all their pixels (row-major), padded like UniformSampler
// when `pad` is set.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <string_view>
#include <vector>

#include "mvp/core/error.hpp"
#include "mvp/sampling/sampler.hpp"

namespace mvp {

struct StratifiedSampler {
  static constexpr std::string_view name = "stratified";
  int count = 50;
  bool pad = false;

  StratifiedSampler() = default;
  explicit StratifiedSampler(int count_, bool pad_ = false) : count(count_), pad(pad_) {
    if (count <= 0) detail::fail("StratifiedSampler: count = ", count, " (must be > 0)");
  }

  template <class Scalar>
  void sample(const InstanceMask& mask, std::size_t /*detection*/, Scalar centre, SplitMix64& rng,
              SamplerScratch& scratch, std::vector<Vec2<Scalar>>& out) const {
    const std::size_t n = mask.num_pixels();
    const auto tau = static_cast<std::size_t>(count);
    if (n == 0) return;
    if (n <= tau) {
      mask.for_each_pixel([&](int x, int y) { detail::append_pixel(out, {x, y}, centre); });
      if (pad) {
        const auto first = mask.pixel(0);
        for (std::size_t i = n; i < tau; ++i) detail::append_pixel(out, first, centre);
      }
      return;
    }
    const PixelBox box = mask.box();
    const double aspect = double(box.height()) / double(box.width());
    const auto bands = static_cast<std::size_t>(std::clamp<long>(
        std::lround(std::sqrt(double(tau) * aspect)), 1L,
        static_cast<long>(std::min<std::size_t>(tau, static_cast<std::size_t>(box.height())))));

    // Band row boundaries: band b ends at the first row whose prefix count reaches
    // (b + 1) * n / bands (a band is at least one row).
    std::size_t assigned = 0;
    int row = box.y0;
    for (std::size_t b = 0; b < bands && row < box.y1; ++b) {
      const std::size_t target = (b + 1) * n / bands;
      int end = row + 1;
      while (end < box.y1 && mask.pixels_before_row(end) < target) ++end;
      if (b + 1 == bands) end = box.y1;
      const std::size_t begin_px = mask.pixels_before_row(row),
                        end_px = mask.pixels_before_row(end);
      // Samples of this band: cumulative rounding keeps the total exactly tau.
      const std::size_t upto = (end_px * tau) / n;
      const std::size_t here = upto - assigned;
      assigned = upto;
      if (here > 0) sample_band(mask, row, end, end_px - begin_px, here, centre, rng, scratch, out);
      row = end;
    }
  }

 private:
  // `k` samples from rows [y0, y1) holding `pixels` mask pixels, stratified column-major.
  template <class Scalar>
  static void sample_band(const InstanceMask& mask, int y0, int y1, std::size_t pixels,
                          std::size_t k, Scalar centre, SplitMix64& rng, SamplerScratch& scratch,
                          std::vector<Vec2<Scalar>>& out) {
    const PixelBox box = mask.box();
    const auto w = static_cast<std::size_t>(box.width());
    // column_start[c] = band pixels in columns before box.x0 + c (difference array of runs).
    auto& col = scratch.indices;
    col.assign(w + 1, 0);
    for (int y = y0; y < y1; ++y)
      for (const PixelRun& r : mask.row_runs(y)) {
        col[static_cast<std::size_t>(r.x_begin - box.x0)] += 1;
        col[static_cast<std::size_t>(r.x_end - box.x0)] -= 1;  // wraps; undone by the sums
      }
    std::uint32_t running = 0, total = 0;
    for (std::size_t c = 0; c <= w; ++c) {  // column counts, then exclusive prefix sums
      running += col[c];
      const std::uint32_t count_c = running;
      col[c] = total;
      total += count_c;
    }
    for (std::size_t s = 0; s < k; ++s) {
      const std::size_t lo = s * pixels / k, hi = (s + 1) * pixels / k;
      const std::size_t idx = lo + rng.uniform_below(static_cast<std::uint32_t>(hi - lo));
      // Column: last c with col[c] <= idx.
      const auto it = std::upper_bound(col.begin(), col.begin() + static_cast<long>(w) + 1,
                                       static_cast<std::uint32_t>(idx));
      const auto c = static_cast<std::size_t>(it - col.begin()) - 1;
      std::size_t rest = idx - col[c];
      const int x = box.x0 + static_cast<int>(c);
      for (int y = y0; y < y1; ++y) {
        if (!mask.contains(x, y)) continue;
        if (rest == 0) {
          detail::append_pixel(out, {x, y}, centre);
          break;
        }
        --rest;
      }
    }
  }
};
static_assert(MaskSampler<StratifiedSampler, float>);
static_assert(MaskSampler<StratifiedSampler, double>);

}  // namespace mvp
