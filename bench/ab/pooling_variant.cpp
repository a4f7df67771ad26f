// One library version's pooling benchmarks, for scripts/bench-pooling-ab.sh: this file is
// compiled once per version, each time with that version's include directory and its namespace
// renamed (-Dmvp=mvp_base, -Dmvp=mvp_work), and both objects are linked into one binary, so
// that Google Benchmark's random interleaving alternates the two versions' repetitions inside
// one process. Comparing two separately built binaries does not work on the shared benchmark
// host: there the same binary's Split time moved between 5.3 and 8.2 ms from one process to the
// next (docs/BENCHMARKS.md). MVP_AB_TAG names the version in the benchmark names.
#include <benchmark/benchmark.h>

#include <array>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "mvp/pooling/dynamic.hpp"
#include "mvp/pooling/hard.hpp"
#include "mvp/pooling/mean.hpp"
#include "mvp/pooling/split.hpp"
#include "pooling_inputs.hpp"

#ifndef MVP_AB_TAG
#error "define MVP_AB_TAG, the version's name in the benchmark names"
#endif

namespace {

using pooling_bench::inputs;
using pooling_bench::num_real;
using pooling_bench::num_virtual;

template <class S>
mvp::VoxelGrid<S> grid() {
  return mvp::VoxelGrid<S>::centerpoint_nuscenes(mvp::Boundary::half_open);
}
mvp::PointCloudView view(const std::vector<float>& v, std::size_t n, std::size_t fields) {
  return mvp::PointCloudView::interleaved(v.data(), n, fields);
}

// Each benchmark keeps its workspace and output between repetitions, as a user's loop would.
template <class F>
void run(benchmark::State& state, const F& pool) {
  pool();  // sizes the buffers
  for (auto _ : state) {
    pool();
    benchmark::ClobberMemory();
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations() * (num_real + num_virtual)));
}

template <class S>
void split(benchmark::State& state) {
  const auto g = grid<S>();
  const auto real = view(inputs().real, num_real, 5), virt = view(inputs().virt, num_virtual, 16);
  mvp::VoxelWorkspace ws;
  mvp::SplitVoxels<S> out;
  run(state,
      [&] { benchmark::DoNotOptimize(mvp::SplitPooling<S>{}.pool(g, real, virt, out, ws)); });
}

template <class Policy>
void single(benchmark::State& state, const Policy& policy,
            const mvp::VoxelGrid<typename Policy::Scalar>& g) {
  const auto cloud = view(inputs().single, num_real + num_virtual, 5);
  mvp::VoxelWorkspace ws;
  typename Policy::Output out;
  run(state, [&] { benchmark::DoNotOptimize(policy.pool(g, cloud, out, ws)); });
}

// The grouping alone: the sort of Split's two clouds.
void sort_only(benchmark::State& state) {
  const auto g = grid<float>();
  const std::array<mvp::PointCloudView, 2> clouds{view(inputs().real, num_real, 5),
                                                  view(inputs().virt, num_virtual, 16)};
  mvp::VoxelWorkspace ws;
  mvp::VoxelStats stats;
  run(state, [&] {
    mvp::detail::sort_points(g, std::span<const mvp::PointCloudView>(clouds), ws, stats);
    benchmark::DoNotOptimize(stats);
  });
}

const bool registered = [] {
  const auto add = [](const char* name, auto&& f) {
    benchmark::RegisterBenchmark((std::string(name) + "/" MVP_AB_TAG).c_str(), f)
        ->Unit(benchmark::kMillisecond);
  };
  add("Split<float>", split<float>);
  add("Split<double>", split<double>);
  add("Mean<float>",
      [](benchmark::State& s) { single(s, mvp::MeanPooling<float>{}, grid<float>()); });
  add("HardVoxelNet<float>", [](benchmark::State& s) {
    single(s, mvp::HardPooling<float>{10, 120000}, grid<float>());
  });
  add("HardPillars<float>", [](benchmark::State& s) {
    single(s, mvp::HardPooling<float>::pointpillars_nuscenes(30000),
           mvp::VoxelGrid<float>::pointpillars_nuscenes());
  });
  add("Dynamic<float>",
      [](benchmark::State& s) { single(s, mvp::DynamicPooling<float>{}, grid<float>()); });
  add("SortOnly", sort_only);
  return true;
}();

}  // namespace
