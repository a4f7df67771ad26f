// Voxel pooling on a synthetic 10-sweep nuScenes-like cloud (340k real + 30k virtual/painted
// points, +-54 m, CenterPoint voxels 0.075 x 0.075 x 0.2 m): Split (the paper's split
// voxelization, two clouds and the reference 16-field layout), Mean, Hard (VoxelNet and
// PointPillars settings), Dynamic, and PCL's VoxelGrid centroid filter on the same points, in
// the same run. One thread.
//
// Why not uniform points: 370k points uniform in the 1440 x 1440 x 40 grid would occupy
// 370k voxels of one point each and never exercise averaging, caps or the sort's skipped
// passes. Real sweeps are rings on the ground, surfaces of cars, pedestrians, poles and
// buildings, and ten ego-motion-compensated sweeps sample the same surfaces again; the cloud
// (pooling_inputs.hpp) is ray-cast from a moving 32-beam sensor into such a scene.
//
// Counters: points/s (items_per_second), voxels produced, bytes = capacity held by the
// workspace and the output after the run (the policy's whole memory; the input is the
// caller's). BM_Inputs only builds the inputs, as a baseline for `/usr/bin/time -v` runs.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <random>
#include <vector>

#include "mvp/pooling/dynamic.hpp"
#include "mvp/pooling/hard.hpp"
#include "mvp/pooling/mean.hpp"
#include "mvp/pooling/split.hpp"
#include "pooling_inputs.hpp"

#if defined(MVP_HAVE_PCL)
#include <pcl/filters/voxel_grid.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>
#endif

namespace {

using pooling_bench::inputs;
using pooling_bench::num_real;
using pooling_bench::num_virtual;

mvp::PointCloudView real_view() {
  return mvp::PointCloudView::interleaved(inputs().real.data(), num_real, 5);
}
mvp::PointCloudView virtual_view() {
  return mvp::PointCloudView::interleaved(inputs().virt.data(), num_virtual, 16);
}
mvp::PointCloudView combined_view() {
  return mvp::PointCloudView::interleaved(inputs().combined.data(), num_real + num_virtual, 16);
}
mvp::PointCloudView single_view() {
  return mvp::PointCloudView::interleaved(inputs().single.data(), num_real + num_virtual, 5);
}

template <class Output>
void report(benchmark::State& state, std::size_t points, const mvp::VoxelStats& stats,
            const mvp::VoxelWorkspace& ws, const Output& out, std::size_t voxels) {
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations() * points));
  state.counters["voxels"] = double(voxels);
  state.counters["occupied"] = double(stats.num_voxels);
  state.counters["bytes"] = double(ws.capacity_bytes() + out.capacity_bytes());
}

// One body for every single-cloud policy.
template <mvp::CloudPooling Policy>
void run_cloud(benchmark::State& state, const Policy& policy,
               const mvp::VoxelGrid<typename Policy::Scalar>& grid,
               const mvp::PointCloudView& cloud) {
  mvp::VoxelWorkspace ws;
  typename Policy::Output out;
  mvp::VoxelStats stats = policy.pool(grid, cloud, out, ws);  // first call sizes the buffers
  for (auto _ : state) {
    stats = policy.pool(grid, cloud, out, ws);
    benchmark::DoNotOptimize(stats);
    benchmark::ClobberMemory();
  }
  report(state, cloud.size(), stats, ws, out, out.num_voxels);
}

template <class S>
mvp::VoxelGrid<S> grid() {
  return mvp::VoxelGrid<S>::centerpoint_nuscenes(mvp::Boundary::half_open);
}

void BM_Inputs(benchmark::State& state) {
  for (auto _ : state) benchmark::DoNotOptimize(inputs().real.data());
}

template <class S>
void BM_Split(benchmark::State& state) {
  const auto g = grid<S>();
  const auto real = real_view(), virt = virtual_view();
  mvp::VoxelWorkspace ws;
  mvp::SplitVoxels<S> out;
  const mvp::SplitPooling<S> policy;
  mvp::VoxelStats stats = policy.pool(g, real, virt, out, ws);
  for (auto _ : state) {
    stats = policy.pool(g, real, virt, out, ws);
    benchmark::DoNotOptimize(stats);
    benchmark::ClobberMemory();
  }
  report(state, real.size() + virt.size(), stats, ws, out, out.num_voxels);
}

template <class S>
void BM_SplitCenterPoint(benchmark::State& state) {
  run_cloud(state, mvp::CenterPointSplit<S>{}, mvp::VoxelGrid<S>::centerpoint_nuscenes(),
            combined_view());
}

template <class S>
void BM_Mean(benchmark::State& state) {
  run_cloud(state, mvp::MeanPooling<S>{}, grid<S>(), single_view());
}

// CenterPoint VoxelNet's hard voxelization on nuScenes: 10 points per voxel, 120000 voxels.
template <class S>
void BM_HardVoxelNet(benchmark::State& state) {
  const auto order = static_cast<mvp::VoxelOrder>(state.range(0));
  run_cloud(state, mvp::HardPooling<S>{10, 120000, order}, grid<S>(), single_view());
}

template <class S>
void BM_HardPillars(benchmark::State& state) {
  run_cloud(state, mvp::HardPooling<S>::pointpillars_nuscenes(30000),
            mvp::VoxelGrid<S>::pointpillars_nuscenes(), single_view());
}

template <class S>
void BM_Dynamic(benchmark::State& state) {
  run_cloud(state, mvp::DynamicPooling<S>{}, grid<S>(), single_view());
}

#if defined(MVP_HAVE_PCL)
// pcl::VoxelGrid centroid filter (x, y, z, intensity averaged per leaf) on the same 370k points.
// Its leaves are aligned to multiples of the leaf size from the origin, as the CenterPoint grid
// (-54 = -720 x 0.075, -5 = -25 x 0.2), so it finds the same voxels.
void BM_PclVoxelGrid(benchmark::State& state) {
  const auto view = single_view();
  pcl::PointCloud<pcl::PointXYZI>::Ptr cloud(new pcl::PointCloud<pcl::PointXYZI>);
  cloud->resize(view.size());
  for (std::size_t i = 0; i < view.size(); ++i) {
    pcl::PointXYZI& p = (*cloud)[i];
    p.x = view.field(i, 0);
    p.y = view.field(i, 1);
    p.z = view.field(i, 2);
    p.intensity = view.field(i, 3);
  }
  pcl::VoxelGrid<pcl::PointXYZI> filter;
  filter.setInputCloud(cloud);
  filter.setLeafSize(0.075f, 0.075f, 0.2f);
  pcl::PointCloud<pcl::PointXYZI> out;
  filter.filter(out);
  for (auto _ : state) {
    filter.filter(out);
    benchmark::DoNotOptimize(out.data());
    benchmark::ClobberMemory();
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations() * view.size()));
  state.counters["voxels"] = double(out.size());
}
BENCHMARK(BM_PclVoxelGrid)->Unit(benchmark::kMillisecond);
#endif

}  // namespace

BENCHMARK(BM_Inputs)->Iterations(1)->Unit(benchmark::kMillisecond);
BENCHMARK_TEMPLATE(BM_Split, float)->Unit(benchmark::kMillisecond);
BENCHMARK_TEMPLATE(BM_Split, double)->Unit(benchmark::kMillisecond);
BENCHMARK_TEMPLATE(BM_SplitCenterPoint, float)->Unit(benchmark::kMillisecond);
BENCHMARK_TEMPLATE(BM_Mean, float)->Unit(benchmark::kMillisecond);
BENCHMARK_TEMPLATE(BM_Mean, double)->Unit(benchmark::kMillisecond);
BENCHMARK_TEMPLATE(BM_HardVoxelNet, float)
    ->Arg(int(mvp::VoxelOrder::sorted))
    ->Arg(int(mvp::VoxelOrder::first_seen))
    ->Unit(benchmark::kMillisecond);
BENCHMARK_TEMPLATE(BM_HardPillars, float)->Unit(benchmark::kMillisecond);
BENCHMARK_TEMPLATE(BM_Dynamic, float)->Unit(benchmark::kMillisecond);

BENCHMARK_MAIN();
