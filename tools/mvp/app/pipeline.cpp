#include "app/pipeline.hpp"

#include <algorithm>
#include <chrono>
#include <optional>

#include "mvp/completion/strategies.hpp"
#include "mvp/core/error.hpp"
#include "mvp/core/type_list.hpp"
#include "mvp/generator/generator.hpp"
#include "mvp/generator/parity.hpp"
#include "mvp/sampling/samplers.hpp"

namespace mvp::tools {
namespace {

using Model = AnyModel<float>;

// f(strategy) for the strategy named o.depth, built with the shared options.
template <class F>
void with_completion(const PipelineOptions& o, F&& f) {
  const StrategyOptions so{o.max_pixel_distance, o.mask_border_px};
  if (!visit_by_name<DepthStrategies>(o.depth, [&]<class C>() { f(make_depth_strategy<C>(so)); }))
    detail::fail("--depth: unknown strategy '", o.depth, "' (", depth_strategy_list(), ")");
}

template <class F>
void with_sampler(const PipelineOptions& o, F&& f) {
  const SamplerOptions so{o.points_per_mask, o.pad};
  if (!visit_by_name<MaskSamplers>(o.sampler, [&]<class S>() { f(make_sampler<S>(so)); }))
    detail::fail("--sampler: unknown sampler '", o.sampler, "' (", sampler_list(), ")");
}

template <class M, class S, class C, class Frustum, class Convention>
PolicyNames names_of(const VirtualPointGenerator<M, S, C, Frustum, Convention>&) {
  return {std::string(C::name), std::string(S::name), std::string(Frustum::name),
          std::string(Convention::name)};
}

// f(generator) for the generator the options select; `given` (may be null) replaces the
// sampler.
template <class F>
void with_generator(const PipelineOptions& o, const GivenSamples<float>* given, F&& f) {
  validate(o);
  GeneratorConfig config;
  config.seed = o.seed;
  config.num_classes = o.num_classes;
  config.threads = o.threads;
  if (o.parity) {
    config = parity_config(o.seed);
    config.num_classes = o.num_classes;
    config.threads = o.threads;
    if (given)
      f(ParityGenerator<Model, GivenSampler<float>>(GivenSampler<float>(*given),
                                                    NearestDepth(o.max_pixel_distance), config));
    else
      f(ParityGenerator<Model, UniformSampler>(UniformSampler(o.points_per_mask, true),
                                               NearestDepth(o.max_pixel_distance), config));
    return;
  }
  with_completion(o, [&](auto completion) {
    using C = decltype(completion);
    if (given) {
      f(VirtualPointGenerator<Model, GivenSampler<float>, C>(GivenSampler<float>(*given),
                                                             completion, config));
      return;
    }
    with_sampler(o, [&](auto sampler) {
      f(VirtualPointGenerator<Model, decltype(sampler), C>(sampler, completion, config));
    });
  });
}

}  // namespace

struct PipelineWorkspace::Impl {
  GeneratorWorkspace<float> generator;
};
PipelineWorkspace::PipelineWorkspace() : impl_(std::make_unique<Impl>()) {}
PipelineWorkspace::~PipelineWorkspace() = default;
PipelineWorkspace::PipelineWorkspace(PipelineWorkspace&&) noexcept = default;
PipelineWorkspace& PipelineWorkspace::operator=(PipelineWorkspace&&) noexcept = default;

const std::vector<std::string>& depth_strategy_names() {
  static const std::vector<std::string> names = [] {
    std::vector<std::string> v;
    for (const std::string_view n : type_names<DepthStrategies>()) v.emplace_back(n);
    return v;
  }();
  return names;
}

std::string depth_strategy_list() {
  return joined_names<DepthStrategies>();
}

std::string sampler_list() {
  return joined_names<MaskSamplers>();
}

void validate(const PipelineOptions& o) {
  if (o.points_per_mask < 1 || o.points_per_mask > 1000000)
    detail::fail("--points-per-mask: ", o.points_per_mask, " (must be 1..1000000)");
  if (o.threads < 1 || o.threads > 256) detail::fail("--threads: ", o.threads, " (must be 1..256)");
  with_completion(o, [](auto) {});
  with_sampler(o, [](auto) {});
  if (o.parity && o.depth != NearestDepth::name)
    detail::fail("--parity reproduces the reference, which uses nearest depth; got --depth ",
                 o.depth);
}

std::size_t painted_fields(const PipelineOptions& o, std::size_t cloud_fields) {
  return o.parity ? std::min<std::size_t>(4, cloud_fields) : cloud_fields;
}

GivenSamples<float> given_samples_from_rows(const PipelineOptions& o,
                                            std::span<const std::int32_t> rows,
                                            std::span<const Detection> detections,
                                            std::span<const RigCamera> cameras) {
  const float centre = o.parity ? float(ReferencePixels::centre) : float(StandardPixels::centre);
  const std::size_t s = rows.size() / 3;
  std::vector<int> det(s);
  std::vector<float> u(s), v(s);
  for (std::size_t i = 0; i < s; ++i) {
    det[i] = rows[3 * i];
    u[i] = float(rows[3 * i + 1]) + centre;
    v[i] = float(rows[3 * i + 2]) + centre;
  }
  GivenSamples<float> given = GivenSamples<float>::from_rows(det, u, v, detections.size());
  for (std::size_t i = 0; i < s; ++i) {  // detection indices are valid here
    const auto camera = detections[std::size_t(det[i])].camera;
    if (camera < 0 || std::size_t(camera) >= cameras.size()) continue;  // the generator says so
    const auto& cam = cameras[std::size_t(camera)];
    const std::int32_t pu = rows[3 * i + 1], pv = rows[3 * i + 2];
    if (pu < 0 || pu >= cam.size.width || pv < 0 || pv >= cam.size.height)
      detail::fail("row ", i, ": pixel (", pu, ", ", pv, ") is outside the image of detection ",
                   det[i], " (", cam.size.width, "x", cam.size.height, ")");
  }
  return given;
}

void run_pipeline(const PipelineOptions& o, const PointCloudView& cloud,
                  std::span<const RigCamera> cams, std::span<const Detection> dets,
                  const GivenSamples<float>* given, PipelineResult& r,
                  PipelineWorkspace* workspace) {
  std::optional<PipelineWorkspace> local;
  if (!workspace) workspace = &local.emplace();
  GeneratorWorkspace<float>& ws = workspace->impl_->generator;
  with_generator(o, given, [&](const auto& gen) {
    const auto t0 = std::chrono::steady_clock::now();
    gen.generate(cloud, cams, dets, ws, r.out, o.sweep);
    r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const PolicyNames n = names_of(gen);
    r.depth = n.depth;
    r.sampler = n.sampler;
    r.frustum = n.frustum;
    r.convention = n.convention;
  });
}

SweepGenerator::SweepGenerator(const PipelineOptions& o) {
  with_generator(o, nullptr, [&](const auto& gen) {
    names_ = names_of(gen);
    run_ = [gen](const PointCloudView& cloud, std::span<const RigCamera> cams,
                 std::span<const Detection> dets, std::uint64_t sweep, PipelineWorkspace& ws,
                 GeneratorOutput<float>& out) {
      gen.generate(cloud, cams, dets, ws.impl_->generator, out, sweep);
    };
  });
}

void SweepGenerator::generate(const PointCloudView& cloud, std::span<const RigCamera> cameras,
                              std::span<const Detection> detections, std::uint64_t sweep,
                              PipelineWorkspace& workspace, GeneratorOutput<float>& out) const {
  run_(cloud, cameras, detections, sweep, workspace, out);
}

}  // namespace mvp::tools
