// End-to-end virtual point generation for one sweep (projection, frustums, painting, grids,
// sampling, depth completion, unprojection), for every depth strategy, on
//   * the nuScenes frame of data/ (34,688 points, 6 cameras, its derived masks),
//   * the built-in synthetic scene (include/mvp/sim: ~28k points, 6 cameras, ~80 masks),
// tau = 50 samples per mask, float, one thread, warm workspace. The counter allocs/sweep counts
// every operator new during the timed sweeps (it must be 0).
//
// BM_<strategy>_any_model runs the same sweep with the same pinhole cameras held as
// mvp::AnyModel<float> (the variant camera model of mixed rigs): its time over BM_<strategy>'s
// in the same run is the variant's cost.
//
// BM_reference_dense is the reference implementation's algorithm written in C++: the dense
// distance matrix between every virtual sample and every valid projection of all cameras (what
// costs the PyTorch code ~1 s and 1.5 GB on a CPU), to compare with in the same run.
#include <benchmark/benchmark.h>

#include <atomic>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <new>
#include <type_traits>
#include <utility>
#include <vector>

#include "app/demo_scene.hpp"
#include "app/frame.hpp"
#include "mvp/camera/any_model.hpp"
#include "mvp/completion/strategies.hpp"
#include "mvp/core/type_list.hpp"
#include "mvp/generator/generator.hpp"
#include "mvp/generator/parity.hpp"
#include "mvp/sampling/samplers.hpp"
#include "support/allocation_counter.hpp"

namespace {

using Model = mvp::Pinholef;

struct Input {
  std::vector<float> cloud;
  std::size_t fields = 0;
  std::vector<mvp::Camera<Model>> cameras;
  std::vector<mvp::Camera<mvp::AnyModelf>> any_cameras;  // the same cameras, as AnyModel
  std::vector<mvp::Detection> detections;
  void set_cameras(std::vector<mvp::Camera<Model>> pinholes) {
    cameras = std::move(pinholes);
    for (const auto& c : cameras) any_cameras.emplace_back(c.model, c.cam_from_lidar, c.size);
  }
  mvp::PointCloudView view() const {
    return mvp::PointCloudView::interleaved(cloud.data(), cloud.size() / fields, fields);
  }
};

const Input& nuscenes() {
  static const Input in = [] {
    const char* env = std::getenv("MVP_DATA_DIR");
    const std::filesystem::path dir = std::filesystem::path(env ? env : MVP_DATA_DIR) / "nuscenes" /
                                      "ca9a282c9e77460f8360f564131a8af5";
    const auto frame = mvp::tools::load_frame(dir);
    Input i;
    i.cloud = frame.cloud.data;
    i.fields = frame.cloud.num_fields;
    i.set_cameras(mvp::tools::pinhole_cameras<float>(frame.calib));
    i.detections = mvp::tools::load_derived_masks(frame, mvp::ClassList()).detections;
    return i;
  }();
  return in;
}

const Input& synthetic() {
  static const Input in = [] {
    const auto demo = mvp::tools::make_demo_scene({});
    Input i;
    const auto v = demo.cloud_view();
    i.fields = v.num_fields();
    for (std::size_t p = 0; p < v.size(); ++p)
      for (std::size_t f = 0; f < i.fields; ++f) i.cloud.push_back(v.field(p, f));
    i.set_cameras(demo.scene.cameras);
    i.detections = demo.detections;
    return i;
  }();
  return in;
}

template <class Generator>
void run(benchmark::State& state, const Input& in, const Generator& gen) {
  mvp::GeneratorWorkspace<float> ws;
  mvp::GeneratorOutput<float> out;
  const auto cloud = in.view();
  const auto& cameras = [&]() -> const auto& {
    if constexpr (std::is_same_v<typename Generator::CameraType, mvp::Camera<Model>>)
      return in.cameras;
    else
      return in.any_cameras;
  }
  ();
  gen.generate(cloud, cameras, in.detections, ws, out);  // warm-up
  const std::size_t allocs_before = mvp::test::allocations();
  std::size_t sweeps = 0;
  for (auto _ : state) {
    gen.generate(cloud, cameras, in.detections, ws, out);
    benchmark::DoNotOptimize(out.virtual_points.data());
    ++sweeps;
  }
  state.counters["allocs/sweep"] =
      double(mvp::test::allocations() - allocs_before) / double(std::max<std::size_t>(sweeps, 1));
  state.counters["virtual"] = double(out.virtual_points.size());
  state.counters["masks"] = double(in.detections.size());
  state.counters["points"] = double(cloud.size());
  state.SetItemsProcessed(std::int64_t(sweeps) * std::int64_t(out.totals.samples));
}

template <class Completion, class M = Model>
void BM_generate(benchmark::State& state, const Input& (*input)()) {
  const mvp::VirtualPointGenerator<M, mvp::UniformSampler, Completion> gen(
      mvp::UniformSampler(50, false), Completion{}, {});
  run(state, input(), gen);
}

void BM_generate_parity(benchmark::State& state, const Input& (*input)()) {
  run(state, input(), mvp::make_parity_generator<Model>(0, 50));
}

// Latency with GeneratorConfig::threads = state.range(0) (wall time: the helpers' work is not
// in the caller's CPU time). Registered for 1 and 2 threads, so the ratio is in one run.
template <class Completion>
void BM_threads(benchmark::State& state, const Input& (*input)()) {
  mvp::GeneratorConfig config;
  config.threads = static_cast<unsigned>(state.range(0));
  const mvp::VirtualPointGenerator<Model, mvp::UniformSampler, Completion> gen(
      mvp::UniformSampler(50, false), Completion{}, config);
  run(state, input(), gen);
}

void BM_threads_parity(benchmark::State& state, const Input& (*input)()) {
  mvp::GeneratorConfig config = mvp::parity_config(0);
  config.threads = static_cast<unsigned>(state.range(0));
  run(state, input(),
      mvp::ParityGenerator<Model>(mvp::UniformSampler(50, true), mvp::NearestDepth{}, config));
}

// Nearest with each sampler of the list (50 samples, no padding).
template <class Sampler>
void BM_sampler(benchmark::State& state, const Input& (*input)()) {
  const mvp::VirtualPointGenerator<Model, Sampler, mvp::NearestDepth> gen(
      mvp::make_sampler<Sampler>({.count = 50, .pad = false}), {}, {});
  run(state, input(), gen);
}

// The reference algorithm (virtual_gen.py add_virtual_mask) on the same inputs, brute force:
// every sample against every valid projection of all cameras, instance-offset coordinates.
void BM_reference_dense(benchmark::State& state, const Input& (*input)()) {
  const Input& in = input();
  const auto cloud = in.view();
  std::vector<mvp::ProjectionBuffer<float>> proj;
  mvp::project_points<mvp::ReferencePixels>(cloud, in.cameras, proj);
  // Real points: (floor u, floor v, instance * 1e4) of owned projections; samples likewise.
  struct P3 {
    float x, y, id;
    std::int32_t index;
  };
  std::vector<P3> real, virt;
  for (std::size_t c = 0; c < in.cameras.size(); ++c)
    for (const auto& p : proj[c].points()) {
      const int x = int(std::floor(p.u)), y = int(std::floor(p.v));
      for (std::size_t d = 0; d < in.detections.size(); ++d)
        if (in.detections[d].camera == int(c) && in.detections[d].mask.contains(x, y)) {
          real.push_back({float(x), float(y), float(d + 1) * 1e4f, p.index});
          break;
        }
    }
  mvp::SplitMix64 rng(1);
  for (std::size_t d = 0; d < in.detections.size(); ++d) {
    const auto& m = in.detections[d].mask;
    for (int k = 0; k < 50; ++k) {
      const auto [x, y] = m.pixel(rng.uniform_below(std::uint32_t(m.num_pixels())));
      virt.push_back({float(x), float(y), float(d + 1) * 1e4f, -1});
    }
  }
  std::vector<float> dist(virt.size() * real.size());  // the dense tensor
  std::vector<std::int32_t> nearest(virt.size());
  for (auto _ : state) {
    for (std::size_t i = 0; i < virt.size(); ++i)
      for (std::size_t j = 0; j < real.size(); ++j) {
        const float dx = virt[i].x - real[j].x, dy = virt[i].y - real[j].y,
                    dz = virt[i].id - real[j].id;
        dist[i * real.size() + j] = std::sqrt(dx * dx + dy * dy + dz * dz);
      }
    for (std::size_t i = 0; i < virt.size(); ++i) {
      const float* row = dist.data() + i * real.size();
      std::size_t best = 0;
      for (std::size_t j = 1; j < real.size(); ++j)
        if (row[j] < row[best]) best = j;
      nearest[i] = real.size() && row[best] < 3000 ? real[best].index : -1;
    }
    benchmark::DoNotOptimize(nearest.data());
  }
  state.counters["samples"] = double(virt.size());
  state.counters["real"] = double(real.size());
  state.counters["tensor_MB"] = double(dist.size() * sizeof(float)) / 1e6;
}

}  // namespace

// Every strategy of the list (BM_<name>/<input>), the variant camera model, every sampler of the
// list (BM_nearest_sampler_<name>/<input>), then the parity and reference runs.
int main(int argc, char** argv) {
  using Inputs = std::pair<const char*, const Input& (*)()>;
  for (const auto& [input_name, input] :
       {Inputs{"nuscenes", &nuscenes}, Inputs{"synthetic", &synthetic}}) {
    const std::string suffix = std::string("/") + input_name;
    mvp::for_each_type<mvp::DepthStrategies>([&]<class C>() {
      benchmark::RegisterBenchmark(("BM_" + std::string(C::name) + suffix).c_str(), BM_generate<C>,
                                   input)
          ->Unit(benchmark::kMicrosecond);
    });
    // The variant camera model's cost: nearest and the tool's default, foreground.
    for (const auto& [name, bm] :
         {std::pair{"BM_nearest_any_model", &BM_generate<mvp::NearestDepth, mvp::AnyModelf>},
          std::pair{"BM_foreground_any_model",
                    &BM_generate<mvp::ForegroundNearest, mvp::AnyModelf>}})
      benchmark::RegisterBenchmark((name + suffix).c_str(), bm, input)
          ->Unit(benchmark::kMicrosecond);
    mvp::for_each_type<mvp::MaskSamplers>([&]<class S>() {
      benchmark::RegisterBenchmark(("BM_nearest_sampler_" + std::string(S::name) + suffix).c_str(),
                                   BM_sampler<S>, input)
          ->Unit(benchmark::kMicrosecond);
    });
    benchmark::RegisterBenchmark(("BM_generate_parity" + suffix).c_str(), BM_generate_parity, input)
        ->Unit(benchmark::kMicrosecond);
    for (const auto& [name, bm] : {std::pair{"BM_threads_nearest", &BM_threads<mvp::NearestDepth>},
                                   std::pair{"BM_threads_object", &BM_threads<mvp::ObjectNearest>},
                                   std::pair{"BM_threads_parity", &BM_threads_parity}})
      benchmark::RegisterBenchmark((name + suffix).c_str(), bm, input)
          ->Arg(1)
          ->Arg(2)
          ->UseRealTime()
          ->Unit(benchmark::kMicrosecond);
    benchmark::RegisterBenchmark(("BM_reference_dense" + suffix).c_str(), BM_reference_dense, input)
        ->Unit(benchmark::kMillisecond);
  }
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
