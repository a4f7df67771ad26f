// Synthetic scene: make_scene, lidar scan, rendering (culled vs brute force per pixel).
#include <benchmark/benchmark.h>

#include <vector>

#include "mvp/sim/scene.hpp"

namespace {

template <class S>
void BM_MakeScene(benchmark::State& state) {
  const mvp::sim::SceneConfig config;
  for (auto _ : state) {
    auto scene = mvp::sim::make_scene<S>(config);
    benchmark::DoNotOptimize(scene.lidar.points.data());
  }
}
BENCHMARK_TEMPLATE(BM_MakeScene, float)->Unit(benchmark::kMillisecond);
BENCHMARK_TEMPLATE(BM_MakeScene, double)->Unit(benchmark::kMillisecond);

template <class S>
void BM_ScanLidar(benchmark::State& state) {
  const mvp::sim::SceneConfig config;
  const auto scene = mvp::sim::make_scene<S>(config);
  const auto solids = scene.layout.solids();
  const mvp::sim::SensorRays<S> rays(solids, scene.ego_from_lidar);
  const std::vector<double> reflectivity(solids.size(), 0.2);
  for (auto _ : state) {
    auto scan = mvp::sim::scan_lidar(rays, config.lidar, reflectivity, config.seed);
    benchmark::DoNotOptimize(scan.points.data());
  }
}
BENCHMARK_TEMPLATE(BM_ScanLidar, float)->Unit(benchmark::kMillisecond);
BENCHMARK_TEMPLATE(BM_ScanLidar, double)->Unit(benchmark::kMillisecond);

template <class S>
void BM_RenderSixCameras(benchmark::State& state) {
  const auto scene = mvp::sim::make_scene<S>(mvp::sim::SceneConfig{});
  mvp::sim::CameraImages images;
  std::vector<S> workspace;
  for (auto _ : state) {
    for (std::size_t c = 0; c < scene.cameras.size(); ++c)
      mvp::sim::render_camera(scene.cameras[c], scene.camera_rays[c], scene.num_objects(), images,
                              workspace);
    benchmark::DoNotOptimize(images.depth.pixels.data());
  }
}
BENCHMARK_TEMPLATE(BM_RenderSixCameras, float)->Unit(benchmark::kMillisecond);
BENCHMARK_TEMPLATE(BM_RenderSixCameras, double)->Unit(benchmark::kMillisecond);

// One camera (CAM_FRONT): the culled renderer vs casting every pixel against
// every solid.
template <class S>
void BM_RenderFront_Culled(benchmark::State& state) {
  const auto scene = mvp::sim::make_scene<S>(mvp::sim::SceneConfig{});
  mvp::sim::CameraImages images;
  std::vector<S> workspace;
  for (auto _ : state) {
    mvp::sim::render_camera(scene.cameras[0], scene.camera_rays[0], scene.num_objects(), images,
                            workspace);
    benchmark::DoNotOptimize(images.depth.pixels.data());
  }
}
BENCHMARK_TEMPLATE(BM_RenderFront_Culled, float)->Unit(benchmark::kMillisecond);

template <class S>
void BM_RenderFront_BruteForce(benchmark::State& state) {
  const auto scene = mvp::sim::make_scene<S>(mvp::sim::SceneConfig{});
  const mvp::ImageSize size = scene.cameras[0].size;
  std::vector<float> depth(static_cast<std::size_t>(size.width * size.height));
  for (auto _ : state) {
    for (int y = 0; y < size.height; ++y)
      for (int x = 0; x < size.width; ++x)
        depth[static_cast<std::size_t>(y * size.width + x)] =
            float(scene.depth_at(0, S(x) + S(0.5), S(y) + S(0.5)));
    benchmark::DoNotOptimize(depth.data());
  }
}
BENCHMARK_TEMPLATE(BM_RenderFront_BruteForce, float)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
