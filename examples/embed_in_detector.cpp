// embed_in_detector: mvp inside the preprocessing loop of an online lidar detector. Per sweep:
//
//   generate   the generator projects the sweep into the six cameras and makes the virtual
//              points (mvp's fast path: Camera<Pinhole<float>>, Foreground<NearestDepth>, the
//              tool's default until `object` (ObjectNearest, about 1.5x its time) took over,
//              50 uniform samples per mask); one workspace and one
//              output, reused from sweep to sweep
//   stack      real, painted and virtual points in the 16-field point layout of CenterPoint's
//              MVP models (mvp::CenterPointLayout), real rows first
//   voxelize   hard voxelization (mvp::HardPooling, mmcv's first-seen order) on the VoxelNet
//              nuScenes grid (0.075 x 0.075 x 0.2 m) into the tuple that a sparse-convolution
//              backbone (spconv, mmcv) takes:
//                voxels      [M, P, C] float32, P = 10 points per voxel, C = 16 fields
//                coords      [M, 4] int32 (batch, z, y, x)
//                num_points  [M] int32
//
// Real and virtual points are voxelized split: they share the voxels but stay apart in their
// channels (field 14 is 1 for a real, 0 for a painted and -1 for a virtual point; the network's
// encoder averages the groups separately, the paper's split voxelization), and real rows come
// first, so a voxel's P slots take its real returns before any virtual point.
//
// The sweeps are a synthetic stream: the demo scene (mvp::sim; about 28k lidar points and 73
// exact masks in six 1600x900 cameras) with the ego driving straight through it at 10 m/s, a
// sweep every 50 ms. The K distinct sweeps are ray-cast and rendered up front (about 0.3 s each)
// and the stream cycles through them, sweep s drawing its samples from stream (seed, d, s).
// One pass over the K sweeps warms the workspaces; then the measured sweeps run and the program
// prints per-stage latency percentiles and the heap allocations made by them, which must be 0:
// nothing in the loop allocates once warm (exit status 1 otherwise).
//
//   build/examples/embed_in_detector [--sweeps N] [--distinct K]      (defaults 1000 and 10)
#include <mvp/mvp.hpp>
#include <mvp/sim/scene.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string_view>
#include <vector>

#include "support/allocation_counter.hpp"  // counts operator new (replaced for this program)

namespace {

constexpr double speed_m_s = 10, sweep_period_s = 0.05;

// The demo scene's layout seen from the ego after it drove `distance` metres along its x.
// Objects in the ego's way over the whole drive are left out (the ego would drive into them).
mvp::sim::Layout<double> layout_after(const mvp::sim::Layout<double>& world, double distance) {
  mvp::sim::Layout<double> out = world;
  for (auto& o : out.objects) o.box.centre.x() -= distance;
  for (auto& w : out.walls) w.centre.x() -= distance;
  return out;
}

std::vector<mvp::sim::Scene<float>> make_stream(int distinct) {
  const mvp::sim::SceneConfig config;
  mvp::sim::Layout<double> world =
      mvp::sim::make_layout(config.layout, config.seed, config.lidar.position_ego);
  const double drive = speed_m_s * sweep_period_s * (distinct - 1);
  mvp::sim::OrientedBox<double> corridor = config.layout.ego_box;  // ego frame at sweep 0
  corridor.centre.x() += drive / 2;
  corridor.length += drive;
  std::erase_if(world.objects, [&](const auto& o) {
    return mvp::sim::footprints_overlap(o.box, corridor, config.layout.min_gap);
  });
  std::vector<mvp::sim::Scene<float>> sweeps;
  for (int k = 0; k < distinct; ++k)
    sweeps.push_back(
        mvp::sim::make_scene<float>(config, layout_after(world, speed_m_s * sweep_period_s * k)));
  return sweeps;
}

// Rows in CenterPointLayout: real x y z intensity 1 ... 1 (indicator 1) time; painted and
// virtual x y z one-hot(10) score, indicator 0 or -1, time. One sweep: time 0.
template <class Scalar>
void stack_points(const mvp::PointCloudView& cloud, const mvp::GeneratorOutput<Scalar>& out,
                  std::vector<float>& rows) {
  using L = mvp::CenterPointLayout;
  constexpr std::size_t F = L::num_fields;
  const std::size_t K1 = out.feature_size();  // 11: one-hot(10) || score
  const std::size_t n = cloud.size(), p = out.painted_index.size(), v = out.virtual_points.size();
  rows.resize((n + p + v) * F);
  float* r = rows.data();
  for (std::size_t i = 0; i < n; ++i, r += F) {
    std::fill(r, r + F, 1.f);
    for (std::size_t f = 0; f < 4; ++f) r[f] = cloud.field(i, f);
    r[L::indicator] = L::real;
    r[L::time] = 0;
  }
  auto labelled = [&](const auto& xyz, std::span<const float> feature, float indicator) {
    for (std::size_t f = 0; f < 3; ++f) r[f] = float(xyz[Eigen::Index(f)]);
    std::copy_n(feature.data(), K1, r + 3);
    r[L::indicator] = indicator;
    r[L::time] = 0;
    r += F;
  };
  for (std::size_t i = 0; i < p; ++i)
    labelled(cloud.xyz(std::size_t(out.painted_index[i])), out.painted_feature(i), L::painted);
  for (std::size_t i = 0; i < v; ++i)
    labelled(out.virtual_points[i].p_lidar, out.virtual_feature(i), L::virtual_point);
}

// The backbone's index tensor: (batch, z, y, x) per voxel.
void batch_coords(const mvp::HardVoxels<float>& voxels, int batch,
                  std::vector<std::int32_t>& coords) {
  coords.resize(voxels.num_voxels * 4);
  for (std::size_t m = 0; m < voxels.num_voxels; ++m) {
    coords[4 * m] = batch;
    std::copy_n(voxels.coords.data() + 3 * m, 3, coords.data() + 4 * m + 1);
  }
}

// Nearest-rank percentile q in [0, 1] of the values (sorted in place).
double percentile(std::vector<double>& ms, double q) {
  std::sort(ms.begin(), ms.end());
  const auto rank = std::size_t(std::ceil(q * double(ms.size())));
  return ms[std::clamp<std::size_t>(rank, 1, ms.size()) - 1];
}

[[noreturn]] void usage(const char* program) {
  std::fprintf(stderr, "usage: %s [--sweeps N] [--distinct K]   (N, K >= 1)\n", program);
  std::exit(2);
}

// The positive integer after argv[i] (i is moved onto it).
int positive_option(int argc, char** argv, int& i) {
  const int value = i + 1 < argc ? std::atoi(argv[++i]) : 0;
  if (value < 1) usage(argv[0]);
  return value;
}

}  // namespace

int main(int argc, char** argv) {
  int num_sweeps = 1000, distinct = 10;
  for (int i = 1; i < argc; ++i) {
    const std::string_view arg = argv[i];
    if (arg == "--sweeps")
      num_sweeps = positive_option(argc, argv, i);
    else if (arg == "--distinct")
      distinct = positive_option(argc, argv, i);
    else
      usage(argv[0]);
  }
  const std::vector<mvp::sim::Scene<float>> stream = make_stream(distinct);

  // The detector's state, built once: policies, grid, workspaces and outputs.
  const mvp::VirtualPointGenerator<mvp::Pinholef, mvp::UniformSampler, mvp::ForegroundNearest>
      generator(mvp::UniformSampler(50), mvp::ForegroundNearest{}, mvp::GeneratorConfig{.seed = 1});
  const auto grid = mvp::VoxelGridf::centerpoint_nuscenes(mvp::Boundary::half_open);
  const mvp::HardPooling<float> voxelizer{10, 120000, mvp::VoxelOrder::first_seen};
  mvp::GeneratorWorkspace<float> workspace;
  mvp::GeneratorOutput<float> generated;
  std::vector<float> rows;
  mvp::VoxelWorkspace voxel_workspace;
  mvp::HardVoxels<float> voxels;
  std::vector<std::int32_t> coords;

  struct Stage {
    const char* name;
    std::vector<double> ms;
  };
  std::vector<Stage> stages = {{"generate", {}}, {"stack", {}}, {"voxelize", {}}, {"total", {}}};
  for (Stage& s : stages) s.ms.reserve(std::size_t(num_sweeps));
  std::size_t largest = 0;  // stacked points of the largest sweep

  auto sweep = [&](std::size_t s, bool timed) {
    const auto& scene = stream[s % stream.size()];
    const mvp::PointCloudView cloud = scene.cloud();
    const auto t0 = std::chrono::steady_clock::now();
    generator.generate(cloud, scene.cameras, scene.detections, workspace, generated, s);
    const auto t1 = std::chrono::steady_clock::now();
    stack_points(cloud, generated, rows);
    const auto stacked = mvp::PointCloudView::interleaved(
        rows.data(), rows.size() / mvp::CenterPointLayout::num_fields,
        mvp::CenterPointLayout::num_fields);
    const auto t2 = std::chrono::steady_clock::now();
    voxelizer.pool(grid, stacked, voxels, voxel_workspace);
    batch_coords(voxels, 0, coords);
    const auto t3 = std::chrono::steady_clock::now();
    largest = std::max(largest, stacked.size());
    if (!timed) return;
    const auto ms = [](auto a, auto b) {
      return std::chrono::duration<double, std::milli>(b - a).count();
    };
    stages[0].ms.push_back(ms(t0, t1));
    stages[1].ms.push_back(ms(t1, t2));
    stages[2].ms.push_back(ms(t2, t3));
    stages[3].ms.push_back(ms(t0, t3));
  };

  // Warm-up: every distinct sweep once. Then the outputs whose size varies with the samples
  // are sized for the worst case, as GPU voxelizers are: M <= min(max_voxels, points).
  for (std::size_t s = 0; s < stream.size(); ++s) sweep(s, false);
  const std::size_t max_voxels = std::min(voxelizer.max_voxels, largest);
  voxel_workspace.reserve(largest);
  voxels.voxels.reserve(max_voxels * voxelizer.max_points * mvp::CenterPointLayout::num_fields);
  voxels.coords.reserve(3 * max_voxels);
  voxels.num_points.reserve(max_voxels);
  coords.reserve(4 * max_voxels);

  const std::size_t allocations_before = mvp::test::allocations();
  for (int s = 0; s < num_sweeps; ++s) sweep(stream.size() + std::size_t(s), true);
  const std::size_t allocations = mvp::test::allocations() - allocations_before;

  std::size_t min_points = SIZE_MAX, max_points = 0, min_masks = SIZE_MAX, max_masks = 0;
  for (const auto& scene : stream) {
    min_points = std::min(min_points, scene.cloud().size());
    max_points = std::max(max_points, scene.cloud().size());
    min_masks = std::min(min_masks, scene.detections.size());
    max_masks = std::max(max_masks, scene.detections.size());
  }
  std::printf(
      "embed_in_detector: %d sweeps of a stream of %d (ego at %.0f m/s, a sweep every %.0f "
      "ms): %zu to %zu lidar points and %zu to %zu masks in %zu cameras per sweep\n",
      num_sweeps, distinct, speed_m_s, 1000 * sweep_period_s, min_points, max_points, min_masks,
      max_masks, stream.front().cameras.size());
  std::printf(
      "last sweep: %zu virtual, %zu painted points -> voxels [%zu, %zu, %zu], coords [%zu, "
      "4] (batch, z, y, x), num_points [%zu]\n\n",
      generated.virtual_points.size(), generated.painted_index.size(), voxels.num_voxels,
      voxels.max_points, voxels.num_channels, voxels.num_voxels, voxels.num_voxels);
  std::printf("%-10s %9s %9s\n", "stage", "p50 ms", "p99 ms");
  for (Stage& s : stages)
    std::printf("%-10s %9.3f %9.3f\n", s.name, percentile(s.ms, 0.5), percentile(s.ms, 0.99));
  std::printf("\nheap allocations after warm-up: %zu\n", allocations);
  return allocations == 0 ? 0 : 1;
}
