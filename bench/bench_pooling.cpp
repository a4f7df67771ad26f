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
// below is ray-cast from a moving 32-beam sensor into such a scene.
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

#if defined(MVP_HAVE_PCL)
#include <pcl/filters/voxel_grid.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>
#endif

namespace {

constexpr std::size_t num_real = 340000, num_virtual = 30000, num_painted = 5000;
constexpr float ground_z = -1.84f;  // lidar height above the road, metres

struct Box {
  std::array<float, 3> lo, hi;
  int label;  // -1 background, else class id (0 car, 7 pedestrian)
};

// Ray-box intersection (slab method): smallest t > 0 or +inf.
float hit_box(const std::array<float, 3>& o, const std::array<float, 3>& d, const Box& b) {
  float t0 = 0.f, t1 = 1e9f;
  for (int a = 0; a < 3; ++a) {
    const float inv = 1.f / d[a];
    float ta = (b.lo[a] - o[a]) * inv, tb = (b.hi[a] - o[a]) * inv;
    if (ta > tb) std::swap(ta, tb);
    t0 = std::max(t0, ta);
    t1 = std::min(t1, tb);
  }
  return t0 <= t1 && t0 > 0.f ? t0 : INFINITY;
}

bool in_range(float x, float y, float z) {
  return x >= -54.f && x < 54.f && y >= -54.f && y < 54.f && z >= -5.f && z < 3.f;
}

struct Inputs {
  std::vector<float> real;      // num_real x 5: x, y, z, intensity, time
  std::vector<float> virt;      // num_virtual x 16: x, y, z, one-hot(10), score, time, painted
  std::vector<float> combined;  // (num_real + num_virtual) x 16, CenterPointLayout
  std::vector<float> single;    // (num_real + num_virtual) x 5: x, y, z, intensity|score, time
};

const Inputs& inputs() {
  static const Inputs in = [] {
    Inputs r;
    std::mt19937 rng(20240601);
    std::uniform_real_distribution<float> u(0.f, 1.f);
    std::normal_distribution<float> noise(0.f, 0.02f);
    // The scene, in the frame of the latest sweep.
    std::vector<Box> boxes;
    auto place = [&](float rmin, float rmax, float w, float l, float h, int label) {
      const float rad = rmin + (rmax - rmin) * u(rng), phi = 6.2831853f * u(rng);
      const float cx = rad * std::cos(phi), cy = rad * std::sin(phi);
      const bool turn = u(rng) < 0.5f;
      const float hx = 0.5f * (turn ? w : l), hy = 0.5f * (turn ? l : w);
      boxes.push_back({{cx - hx, cy - hy, ground_z}, {cx + hx, cy + hy, ground_z + h}, label});
    };
    for (int i = 0; i < 40; ++i) place(5, 45, 1.9f, 4.5f, 1.6f, 0);   // cars
    for (int i = 0; i < 25; ++i) place(4, 30, 0.6f, 0.6f, 1.75f, 7);  // pedestrians
    for (int i = 0; i < 30; ++i) place(6, 50, 0.3f, 0.3f, 4.f, -1);   // poles, trunks
    for (int i = 0; i < 12; ++i) place(30, 48, 8.f, 25.f, 10.f, -1);  // buildings
    std::vector<std::array<float, 5>> real_points;
    std::vector<std::array<float, 5>> object_hits;  // x, y, z, label, box index
    real_points.reserve(num_real + 20000);
    for (int sweep = 0; sweep < 10 && real_points.size() < num_real; ++sweep) {
      // Sweeps are compensated into the latest frame: the sensor was 0.5 m behind per sweep.
      const std::array<float, 3> o{-0.5f * float(sweep), 0.f, 0.f};
      const float t = 0.05f * float(sweep), az0 = u(rng) * 0.006f;
      for (int beam = 0; beam < 32; ++beam) {
        const float e = (-30.67f + 1.333f * float(beam)) * 0.01745329f;
        for (int k = 0; k < 1090; ++k) {
          const float phi = az0 + 6.2831853f * float(k) / 1090.f;
          const std::array<float, 3> d{std::cos(e) * std::cos(phi), std::cos(e) * std::sin(phi),
                                       std::sin(e)};
          float best = d[2] < 0 ? (ground_z - o[2]) / d[2] : INFINITY;
          int hit = -1;
          for (std::size_t b = 0; b < boxes.size(); ++b) {
            const float tb = hit_box(o, d, boxes[b]);
            if (tb < best) best = tb, hit = int(b);
          }
          if (!(best < 70.f)) continue;  // no return
          const float x = o[0] + best * d[0] + noise(rng), y = o[1] + best * d[1] + noise(rng),
                      z = o[2] + best * d[2] + noise(rng);
          if (!in_range(x, y, z)) continue;
          real_points.push_back({x, y, z, 100.f * u(rng), t});
          if (hit >= 0 && boxes[std::size_t(hit)].label >= 0 && sweep == 0)
            object_hits.push_back({x, y, z, float(boxes[std::size_t(hit)].label), float(hit)});
        }
      }
    }
    real_points.resize(num_real);
    // Virtual points: dense samples on the visible side of each object (depth completion
    // copies the depth of a nearby lidar hit), plus painted copies of real object hits.
    std::vector<std::array<float, 16>> virt_rows;
    for (std::size_t i = 0; virt_rows.size() < num_virtual - num_painted; ++i) {
      const auto& h = object_hits[i % object_hits.size()];
      const Box& b = boxes[std::size_t(h[4])];
      std::array<float, 16> row{};
      for (int a = 0; a < 3; ++a) {
        const float span = b.hi[std::size_t(a)] - b.lo[std::size_t(a)];
        row[std::size_t(a)] = std::clamp(h[std::size_t(a)] + span * (u(rng) - 0.5f) * 0.5f,
                                         b.lo[std::size_t(a)], b.hi[std::size_t(a)]);
      }
      row[3 + std::size_t(h[3])] = 1.f;
      row[13] = 0.3f + 0.65f * u(rng);  // score
      virt_rows.push_back(row);         // time 0, painted 0
    }
    for (std::size_t i = 0; i < num_painted; ++i) {
      const auto& h = object_hits[(i * 7) % object_hits.size()];
      std::array<float, 16> row{h[0], h[1], h[2]};
      row[3 + std::size_t(h[3])] = 1.f;
      row[13] = 0.3f + 0.65f * u(rng);
      row[15] = 1.f;  // painted
      virt_rows.push_back(row);
    }
    // Exact sizes: no growth doubling, so that the inputs' own peak stays near their size and
    // `/usr/bin/time -v` shows what a policy adds on top.
    r.real.reserve(num_real * 5);
    r.virt.reserve(num_virtual * 16);
    r.combined.reserve((num_real + num_virtual) * 16);
    r.single.reserve((num_real + num_virtual) * 5);
    for (const auto& p : real_points) r.real.insert(r.real.end(), p.begin(), p.end());
    for (const auto& v : virt_rows) r.virt.insert(r.virt.end(), v.begin(), v.end());
    // Reference layout: real rows [x, y, z, i, 1 x 10, 1, t], then painted and virtual rows
    // [x, y, z, one-hot, score, 0 | -1, t].
    for (const auto& p : real_points) {
      std::array<float, 16> row{p[0], p[1], p[2], p[3]};
      for (std::size_t k = 4; k < 15; ++k) row[k] = 1.f;
      row[15] = p[4];
      r.combined.insert(r.combined.end(), row.begin(), row.end());
      r.single.insert(r.single.end(), p.begin(), p.end());
    }
    for (const auto& v : virt_rows) {
      std::array<float, 16> row = v;
      row[14] = v[15] == 1.f ? 0.f : -1.f;
      row[15] = v[14];
      r.combined.insert(r.combined.end(), row.begin(), row.end());
      r.single.insert(r.single.end(), {v[0], v[1], v[2], v[13], v[14]});
    }
    return r;
  }();
  return in;
}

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
