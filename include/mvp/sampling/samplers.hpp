#pragma once
// The mask samplers that the tool and the Python module choose by name, listed once
// (core/type_list.hpp); GivenSampler is not listed, as it needs the caller's samples. A new
// sampler is its header plus one entry here (docs/DESIGN.md, "How to add").
// make_sampler<S>(options) builds a listed sampler from the options every sampler shares.
#include "mvp/core/type_list.hpp"
#include "mvp/sampling/sampler.hpp"
#include "mvp/sampling/stratified.hpp"
#include "mvp/sampling/uniform.hpp"

namespace mvp {

using MaskSamplers = TypeList<UniformSampler, StratifiedSampler>;

struct SamplerOptions {
  int count = 50;    // tau, samples per mask
  bool pad = false;  // pad masks with fewer pixels than count (the reference does)
};

template <class S>
S make_sampler(const SamplerOptions& options) {
  return S(options.count, options.pad);
}

namespace detail {
template <class... Ss>
constexpr bool all_samplers(TypeList<Ss...>) {
  return ((MaskSampler<Ss, float> && MaskSampler<Ss, double>)&&...);
}
}  // namespace detail
static_assert(detail::all_samplers(MaskSamplers{}));

}  // namespace mvp
