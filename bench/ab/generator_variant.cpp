// One library version's virtual point generation, for scripts/bench-pooling-ab.sh with
// MVP_AB_VARIANT=generator: compiled once per version with that version's include directory
// and its namespace renamed, both linked into one binary (see pooling_variant.cpp for why).
// As bench_generator's BM_<strategy>/nuscenes: the nuScenes frame of data/, its 78 derived
// masks (bench/ab/nuscenes_input.hpp), 6 pinhole cameras, tau = 50 uniform samples per mask
// without padding, float, one thread, warm workspace; the parity preset as the reference.
// sample/uniform: the sampler alone, 50 samples from each of the 78 masks.
#include <benchmark/benchmark.h>

#include <string>
#include <vector>

#include "mvp/completion/strategies.hpp"
#include "mvp/generator/generator.hpp"
#include "mvp/generator/parity.hpp"
#include "mvp/sampling/samplers.hpp"
#include "nuscenes_input.hpp"

#ifndef MVP_AB_TAG
#error "define MVP_AB_TAG, the version's name in the benchmark names"
#endif

namespace {

using Model = mvp::Pinhole<float>;

struct Input {
  std::vector<mvp::Camera<Model>> cameras;
  std::vector<mvp::Detection> detections;
};

const Input& input() {
  static const Input in = [] {
    Input i;
    i.cameras = ab_input::pinhole_cameras<float>();
    mvp::io::CocoRleScratch scratch;
    for (const auto& m : ab_input::masks()) {
      mvp::Detection d;
      d.camera = m.camera;
      d.class_id = m.class_id;
      d.score = 1.f;
      d.mask = mvp::io::coco_rle_decode(m.rle, "bench", scratch);
      i.detections.push_back(std::move(d));
    }
    return i;
  }();
  return in;
}

template <class Generator>
void run(benchmark::State& state, const Generator& gen) {
  const ab_input::Frame& f = ab_input::frame();
  const Input& in = input();
  const auto cloud = mvp::PointCloudView::interleaved(f.xyzir.data(), f.n, f.fields);
  mvp::GeneratorWorkspace<float> ws;
  mvp::GeneratorOutput<float> out;
  gen.generate(cloud, in.cameras, in.detections, ws, out);  // warm-up
  for (auto _ : state) {
    gen.generate(cloud, in.cameras, in.detections, ws, out);
    benchmark::DoNotOptimize(out.virtual_points.data());
  }
  state.counters["virtual"] = double(out.virtual_points.size());
}

template <class Completion>
void generate(benchmark::State& state) {
  run(state, mvp::VirtualPointGenerator<Model, mvp::UniformSampler, Completion>(
                 mvp::UniformSampler(50, false), Completion{}, {}));
}

void generate_parity(benchmark::State& state) {
  run(state, mvp::make_parity_generator<Model>(0, 50));
}

void sample_uniform(benchmark::State& state) {
  const Input& in = input();
  const mvp::UniformSampler sampler(50, false);
  mvp::SamplerScratch scratch;
  std::vector<mvp::Vec2<float>> out;
  for (auto _ : state) {
    mvp::SplitMix64 rng(1);
    out.clear();
    for (std::size_t d = 0; d < in.detections.size(); ++d)
      sampler.sample(in.detections[d].mask, d, 0.5f, rng, scratch, out);
    benchmark::DoNotOptimize(out.data());
  }
  state.counters["samples"] = double(out.size());
}

const int registered = [] {
  const std::string tag = std::string("/") + MVP_AB_TAG;
  auto add = [&](const std::string& name, void (*f)(benchmark::State&)) {
    benchmark::RegisterBenchmark((name + tag).c_str(), f)->Unit(benchmark::kMicrosecond);
  };
  add("generate/nearest", generate<mvp::NearestDepth>);
  add("generate/foreground", generate<mvp::ForegroundNearest>);
  add("generate/object", generate<mvp::ObjectNearest>);
  add("generate/parity", generate_parity);
  add("sample/uniform", sample_uniform);
  return 0;
}();

}  // namespace
