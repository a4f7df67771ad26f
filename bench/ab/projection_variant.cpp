// One library version's projection benchmarks, for scripts/bench-pooling-ab.sh with
// MVP_AB_VARIANT=projection: compiled once per version with that version's include directory
// and its namespace renamed, both linked into one binary (see pooling_variant.cpp for why).
// The nuScenes frame of data/ (MVP_DATA_DIR) into its 6 cameras, per model and precision.
#include <benchmark/benchmark.h>

#include <string>
#include <type_traits>
#include <vector>

#include "mvp/camera/camera.hpp"
#include "mvp/camera/models.hpp"
#include "mvp/camera/projection.hpp"
#include "nuscenes_input.hpp"

#ifndef MVP_AB_TAG
#error "define MVP_AB_TAG, the version's name in the benchmark names"
#endif

namespace {

using ab_input::Frame;
using ab_input::frame;

template <class Model, class Convention>
void project(benchmark::State& state) {
  using S = typename Model::Scalar;
  const Frame& f = frame();
  std::vector<mvp::Camera<Model>> cams;
  for (const auto& c : f.calib.cameras) {
    const S fx = S(c.K(0, 0)), fy = S(c.K(1, 1)), cx = S(c.K(0, 2)), cy = S(c.K(1, 2));
    // The distorted model with bench_projection's mild coefficients; the others as pinholes.
    const std::vector<S> k = {S(-0.12), S(0.03), S(0.0005), S(-0.0004), S(0.002)};
    if constexpr (std::is_same_v<Model, mvp::OpenCvRadTan<S>>)
      cams.emplace_back(Model(fx, fy, cx, cy, k), c.cam_from_lidar.template cast<S>(), c.size);
    else
      cams.emplace_back(Model(mvp::Pinhole<S>(fx, fy, cx, cy)), c.cam_from_lidar.template cast<S>(),
                        c.size);
  }
  const auto view = mvp::PointCloudView::interleaved(f.xyzir.data(), f.n, f.fields);
  std::vector<mvp::ProjectionBuffer<S>> bufs(cams.size());
  mvp::project_points<Convention>(view, cams, bufs);
  for (auto _ : state) {
    benchmark::DoNotOptimize(mvp::project_points<Convention>(view, cams, bufs));
    benchmark::ClobberMemory();
  }
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(f.n * cams.size()));
}

const int registered = [] {
  const std::string tag = std::string("/") + MVP_AB_TAG;
  benchmark::RegisterBenchmark(("project/pinhole/float" + tag).c_str(),
                               project<mvp::Pinhole<float>, mvp::StandardPixels>)
      ->Unit(benchmark::kMicrosecond);
  benchmark::RegisterBenchmark(("project/pinhole/float/ref" + tag).c_str(),
                               project<mvp::Pinhole<float>, mvp::ReferencePixels>)
      ->Unit(benchmark::kMicrosecond);
  benchmark::RegisterBenchmark(("project/pinhole/double" + tag).c_str(),
                               project<mvp::Pinhole<double>, mvp::StandardPixels>)
      ->Unit(benchmark::kMicrosecond);
  benchmark::RegisterBenchmark(("project/opencv/float" + tag).c_str(),
                               project<mvp::OpenCvRadTan<float>, mvp::StandardPixels>)
      ->Unit(benchmark::kMicrosecond);
  benchmark::RegisterBenchmark(("project/any_model/float" + tag).c_str(),
                               project<mvp::AnyModel<float>, mvp::StandardPixels>)
      ->Unit(benchmark::kMicrosecond);
  return 0;
}();

}  // namespace
