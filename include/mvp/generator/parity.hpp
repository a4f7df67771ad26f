#pragma once
// The parity preset: the configuration that reproduces the reference implementation
// (tianweiy/MVP virtual_gen.py) exactly, given the same samples:
//   - ReferencePixels: pixel = (floor(u), floor(v)), kept iff 1 <= u < W, 1 <= v < H, z > 0;
//   - FirstOwner: inside one camera the first detection in list order owns a projection
//     (list detections by descending score per camera, as detectron2 does);
//   - UniformSampler(tau, pad = true): tau distinct pixels, masks with fewer pixels padded with
//     copies of the first sample (our generator is seeded; the reference's randperm is not, so
//     only the distribution matches; use GivenSampler for sample-exact comparisons);
//   - NearestDepth on pixel-snapped projections (integer pixel distances), ties to the lowest
//     point index; a mask owning no projection yields no virtual point;
//   - virtual points unprojected at the integer pixel (i, j); painted features merged by
//     element-wise max across cameras;
//   - outputs in the 14-column (virtual) and 15-column (painted, with x y z intensity) layouts of
//     generator/layout.hpp, camera-major order, painted indices ascending.
#include <cstdint>

#include "mvp/camera/pinhole.hpp"
#include "mvp/completion/nearest.hpp"
#include "mvp/generator/frustum.hpp"
#include "mvp/generator/generator.hpp"
#include "mvp/sampling/uniform.hpp"

namespace mvp {

template <CameraModel Model = Pinhole<float>, class Sampler = UniformSampler>
using ParityGenerator =
    VirtualPointGenerator<Model, Sampler, NearestDepth, FirstOwner, ReferencePixels>;

inline GeneratorConfig parity_config(std::uint64_t seed = 0) {
  GeneratorConfig config;
  config.seed = seed;
  config.num_classes = 10;
  config.paint_merge = PaintMerge::max;
  config.snap_to_pixels = true;
  return config;
}

// The reference generator with tau samples per mask (padded) and the given seed.
template <CameraModel Model = Pinhole<float>>
ParityGenerator<Model> make_parity_generator(std::uint64_t seed = 0, int points_per_mask = 50) {
  return ParityGenerator<Model>(UniformSampler(points_per_mask, true), NearestDepth{},
                                parity_config(seed));
}

// The reference rules with caller-chosen samples (GivenSampler), for exact comparisons.
template <CameraModel Model, class Sampler>
ParityGenerator<Model, Sampler> make_parity_generator_with(Sampler sampler,
                                                           std::uint64_t seed = 0) {
  return ParityGenerator<Model, Sampler>(std::move(sampler), NearestDepth{}, parity_config(seed));
}

}  // namespace mvp
