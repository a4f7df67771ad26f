#pragma once
// The MaskSampler concept: a policy that picks the pixels of one instance mask at which virtual
// points are made.
//
//   s.sample(mask, detection, centre, rng, scratch, out)
//     appends the chosen sample coordinates (continuous (u, v) pixels, Vec2<Scalar>) to `out`.
//     A sampler that picks integer pixels (i, j) appends (i + centre, j + centre), where centre
//     is the pixel convention's offset (0.5 standard, 0 reference; pixel_convention.hpp).
//     `detection` is the detection's index in the caller's list; `rng` is that detection's own
//     stream (SplitMix64::stream(seed, detection)), so results do not depend on the order in
//     which detections are processed. `scratch` is reusable memory: no allocation once warm.
#include <concepts>
#include <cstdint>
#include <string_view>
#include <utility>
#include <vector>

#include "mvp/core/mask.hpp"
#include "mvp/core/random.hpp"
#include "mvp/core/types.hpp"

namespace mvp {

struct SamplerScratch {
  std::vector<std::uint32_t> indices;  // sampler-defined use
  std::vector<std::uint32_t> table;    // sampler-defined use
};

template <class S, class Scalar>
concept MaskSampler = requires(const S& s, const InstanceMask& mask, std::size_t detection,
                               Scalar centre, SplitMix64& rng, SamplerScratch& scratch,
                               std::vector<Vec2<Scalar>>& out) {
  { S::name } -> std::convertible_to<std::string_view>;
  s.sample(mask, detection, centre, rng, scratch, out);
};

namespace detail {
template <class Scalar>
void append_pixel(std::vector<Vec2<Scalar>>& out, std::pair<int, int> px, Scalar centre) {
  out.emplace_back(Scalar(px.first) + centre, Scalar(px.second) + centre);
}
}  // namespace detail

}  // namespace mvp
