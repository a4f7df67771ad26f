#pragma once
// GivenSampler: the caller supplies the sample coordinates of every detection (evaluation,
// parity checks, a user's own sampling). Samples are continuous pixel coordinates used exactly
// as given (no pixel-centre offset is added, no mask test is made); the samples of detection d
// are uv[offsets[d] .. offsets[d + 1]). Build one from (detection, u, v) rows with
// GivenSamples::from_rows.
#include <cmath>
#include <span>
#include <string_view>
#include <vector>

#include "mvp/core/error.hpp"
#include "mvp/sampling/sampler.hpp"

namespace mvp {

template <class Scalar>
struct GivenSamples {
  std::vector<std::size_t> offsets{0};  // size = detections + 1
  std::vector<Vec2<Scalar>> uv;

  std::size_t num_detections() const { return offsets.size() - 1; }

  // Groups rows (detection index, u, v) by detection, keeping their order within a detection.
  // Throws mvp::Error for a detection index outside [0, num_detections) or non-finite u, v.
  static GivenSamples from_rows(std::span<const int> detection, std::span<const Scalar> u,
                                std::span<const Scalar> v, std::size_t num_detections) {
    if (u.size() != detection.size() || v.size() != detection.size())
      detail::fail("GivenSamples: ", detection.size(), " detection indices but ", u.size(),
                   " u and ", v.size(), " v values");
    GivenSamples g;
    g.offsets.assign(num_detections + 1, 0);
    for (std::size_t i = 0; i < detection.size(); ++i) {
      if (detection[i] < 0 || static_cast<std::size_t>(detection[i]) >= num_detections)
        detail::fail("GivenSamples: row ", i, ": detection index ", detection[i], " outside [0, ",
                     num_detections, ")");
      if (!std::isfinite(u[i]) || !std::isfinite(v[i]))
        detail::fail("GivenSamples: row ", i, ": pixel (", u[i], ", ", v[i], ") is not finite");
      g.offsets[static_cast<std::size_t>(detection[i]) + 1]++;
    }
    for (std::size_t d = 0; d < num_detections; ++d) g.offsets[d + 1] += g.offsets[d];
    g.uv.resize(detection.size());
    std::vector<std::size_t> next(g.offsets.begin(), g.offsets.end() - 1);
    for (std::size_t i = 0; i < detection.size(); ++i)
      g.uv[next[static_cast<std::size_t>(detection[i])]++] = Vec2<Scalar>(u[i], v[i]);
    return g;
  }
};

template <class Scalar>
struct GivenSampler {
  static constexpr std::string_view name = "given";
  const GivenSamples<Scalar>* samples = nullptr;

  explicit GivenSampler(const GivenSamples<Scalar>& s) : samples(&s) {}
  // The samples are referenced, not copied: a temporary would dangle.
  explicit GivenSampler(const GivenSamples<Scalar>&&) = delete;

  void sample(const InstanceMask& /*mask*/, std::size_t detection, Scalar /*centre*/,
              SplitMix64& /*rng*/, SamplerScratch& /*scratch*/,
              std::vector<Vec2<Scalar>>& out) const {
    if (detection >= samples->num_detections())
      detail::fail("GivenSampler: detection ", detection, " has no sample list (",
                   samples->num_detections(), " given)");
    for (std::size_t i = samples->offsets[detection]; i < samples->offsets[detection + 1]; ++i)
      out.push_back(samples->uv[i]);
  }
};
static_assert(MaskSampler<GivenSampler<float>, float>);
static_assert(MaskSampler<GivenSampler<double>, double>);

}  // namespace mvp
