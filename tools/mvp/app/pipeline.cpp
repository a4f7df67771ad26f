#include "app/pipeline.hpp"

#include <chrono>

#include "mvp/completion/bilinear.hpp"
#include "mvp/completion/foreground.hpp"
#include "mvp/completion/knn_idw.hpp"
#include "mvp/completion/nearest.hpp"
#include "mvp/core/error.hpp"
#include "mvp/generator/generator.hpp"
#include "mvp/generator/parity.hpp"
#include "mvp/sampling/stratified.hpp"
#include "mvp/sampling/uniform.hpp"

namespace mvp::tools {
namespace {

using Model = Pinhole<float>;

template <class F>
void with_completion(const PipelineOptions& o, F&& f) {
  const double d = o.max_pixel_distance;
  if (o.depth == "nearest") return f(NearestDepth(d));
  if (o.depth == "knn_idw") return f(KnnInverseDistance(4, 2, true, d));
  if (o.depth == "bilinear") return f(BilinearDepth(16, d));
  if (o.depth == "foreground") return f(ForegroundNearest({}, NearestDepth(d)));
  if (o.depth == "foreground_bilinear") return f(ForegroundBilinear({}, BilinearDepth(16, d)));
  detail::fail("--depth: unknown strategy '", o.depth,
               "' (nearest, knn_idw, bilinear, foreground, foreground_bilinear)");
}

template <class Generator>
void run(const Generator& gen, const PointCloudView& cloud, std::span<const Camera<Model>> cams,
         std::span<const Detection> dets, std::uint64_t sweep, PipelineResult& r) {
  GeneratorWorkspace<float> ws;
  const auto t0 = std::chrono::steady_clock::now();
  gen.generate(cloud, cams, dets, ws, r.out, sweep);
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  r.depth = std::string(std::decay_t<decltype(gen.completion())>::name);
  r.sampler = std::string(std::decay_t<decltype(gen.sampler())>::name);
}

}  // namespace

void validate(const PipelineOptions& o) {
  with_completion(o, [](auto) {});
  if (o.sampler != "uniform" && o.sampler != "stratified")
    detail::fail("--sampler: unknown sampler '", o.sampler, "' (uniform, stratified)");
  if (o.points_per_mask < 1 || o.points_per_mask > 1000000)
    detail::fail("--points-per-mask: ", o.points_per_mask, " (must be 1..1000000)");
  if (o.parity && o.depth != "nearest")
    detail::fail("--parity reproduces the reference, which uses nearest depth; got --depth ",
                 o.depth);
}

void run_pipeline(const PipelineOptions& o, const PointCloudView& cloud,
                  std::span<const Camera<Model>> cams, std::span<const Detection> dets,
                  const GivenSamples<float>* given, PipelineResult& r) {
  validate(o);
  GeneratorConfig config;
  config.seed = o.seed;
  config.num_classes = o.num_classes;
  if (o.parity) {
    config = parity_config(o.seed);
    config.num_classes = o.num_classes;
    r.frustum = std::string(FirstOwner::name);
    r.convention = std::string(ReferencePixels::name);
    if (given) {
      run(ParityGenerator<Model, GivenSampler<float>>(GivenSampler<float>(*given),
                                                      NearestDepth(o.max_pixel_distance), config),
          cloud, cams, dets, o.sweep, r);
    } else {
      run(ParityGenerator<Model, UniformSampler>(UniformSampler(o.points_per_mask, true),
                                                 NearestDepth(o.max_pixel_distance), config),
          cloud, cams, dets, o.sweep, r);
    }
    return;
  }
  r.frustum = std::string(AllMasks::name);
  r.convention = std::string(StandardPixels::name);
  with_completion(o, [&](auto completion) {
    using C = decltype(completion);
    if (given) {
      run(VirtualPointGenerator<Model, GivenSampler<float>, C>(GivenSampler<float>(*given),
                                                               completion, config),
          cloud, cams, dets, o.sweep, r);
    } else if (o.sampler == "stratified") {
      run(VirtualPointGenerator<Model, StratifiedSampler, C>(
              StratifiedSampler(o.points_per_mask, o.pad), completion, config),
          cloud, cams, dets, o.sweep, r);
    } else {
      run(VirtualPointGenerator<Model, UniformSampler, C>(UniformSampler(o.points_per_mask, o.pad),
                                                          completion, config),
          cloud, cams, dets, o.sweep, r);
    }
  });
}

}  // namespace mvp::tools
