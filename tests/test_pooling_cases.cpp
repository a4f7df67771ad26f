// Hand-computed pooling cases: Split with voxels holding only real, only virtual and both kinds;
// the CenterPoint preset's 21 channels; Hard's point and voxel caps in every order; the pillar
// preset; float accuracy far from the origin; errors; empty input; and the memory contract
// (no allocation in steady state, memory independent of the grid's extent).
#include <doctest/doctest.h>

#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "mvp/pooling/dynamic.hpp"
#include "mvp/pooling/hard.hpp"
#include "mvp/pooling/mean.hpp"
#include "mvp/pooling/split.hpp"

namespace {

template <class S>
void check_row(std::span<const S> got, const std::vector<double>& expected, double tol) {
  REQUIRE(got.size() == expected.size());
  for (std::size_t c = 0; c < expected.size(); ++c) {
    CAPTURE(c);
    CHECK(std::abs(double(got[c]) - expected[c]) <= tol * (1 + std::abs(expected[c])));
  }
}

template <class Out>
void check_zyx(const Out& out, std::size_t v, std::int32_t z, std::int32_t y, std::int32_t x) {
  CHECK(out.coords[3 * v + 0] == z);
  CHECK(out.coords[3 * v + 1] == y);
  CHECK(out.coords[3 * v + 2] == x);
}

// One reference-layout row: x, y, z, fields 3..13, indicator, time.
std::array<float, 16> reference_row(float x, float y, float z, float indicator, float time,
                                    float intensity_or_class, float score) {
  std::array<float, 16> r{};
  r[0] = x;
  r[1] = y;
  r[2] = z;
  if (indicator == 1.f) {  // real: intensity, then ten ones (the loader's padding)
    r[3] = intensity_or_class;
    for (std::size_t k = 4; k < 14; ++k) r[k] = 1.f;
  } else {  // painted / virtual: one-hot class, score
    r[3 + std::size_t(intensity_or_class)] = 1.f;
    r[13] = score;
  }
  r[14] = indicator;
  r[15] = time;
  return r;
}

// Inputs are float32 (0.7f is not 0.7): double results are exact means of those, within 1e-7.
template <class S>
double tol_of() {
  return std::is_same_v<S, float> ? 2e-6 : 2e-7;
}

}  // namespace

TEST_CASE_TEMPLATE("SplitPooling: voxels with only real, only virtual and both kinds", S, float,
                   double) {
  using V = mvp::Vec3<S>;
  const mvp::VoxelGrid<S> grid(V(0, 0, 0), V(4, 4, 4), V(1, 1, 1));
  // Real: x, y, z, intensity. Virtual: x, y, z, a, b.
  const std::vector<float> real = {0.5f, 0.5f, 0.5f, 10,  //
                                   0.7f, 0.1f, 0.3f, 20,  //
                                   2.5f, 0.5f, 0.5f, 5};
  const std::vector<float> virt = {2.1f, 0.2f, 0.9f, 1, 0,  //
                                   1.5f, 3.5f, 0.5f, 0, 1,  //
                                   1.9f, 3.1f, 0.1f, 1, 1};
  mvp::VoxelWorkspace ws;
  mvp::SplitVoxels<S> out;
  const mvp::VoxelStats stats =
      mvp::SplitPooling<S>{}.pool(grid, mvp::PointCloudView::interleaved(real.data(), 3, 4),
                                  mvp::PointCloudView::interleaved(virt.data(), 3, 5), out, ws);
  CHECK(stats.num_points == 6);
  CHECK(stats.inside() == 6);
  REQUIRE(out.num_voxels == 3);
  REQUIRE(out.num_channels == 9);
  const double tol = tol_of<S>();
  // (z, y, x) = (0, 0, 0): real only.
  check_zyx(out, 0, 0, 0, 0);
  CHECK(out.num_real[0] == 2);
  CHECK(out.num_virtual[0] == 0);
  check_row<S>(out.feature(0), {0.6, 0.3, 0.4, 15, 0, 0, 0, 0, 0}, tol);
  // (0, 0, 2): one of each.
  check_zyx(out, 1, 0, 0, 2);
  CHECK(out.num_real[1] == 1);
  CHECK(out.num_virtual[1] == 1);
  check_row<S>(out.feature(1), {2.5, 0.5, 0.5, 5, 2.1, 0.2, 0.9, 1, 0}, tol);
  // (0, 3, 1): virtual only.
  check_zyx(out, 2, 0, 3, 1);
  CHECK(out.num_real[2] == 0);
  CHECK(out.num_virtual[2] == 2);
  check_row<S>(out.feature(2), {0, 0, 0, 0, 1.7, 3.3, 0.3, 0.5, 1}, tol);
  CHECK(out.features_matrix()(2, 4) == out.feature(2)[4]);
}

TEST_CASE_TEMPLATE("CenterPointSplit reproduces the reference's 21 channels by hand", S, float,
                   double) {
  // Voxel coordinates on the CenterPoint grid, c = floor((p - min) / size):
  //   A: x 0.03..0.05 -> 720, y -0.1..-0.08 -> 718, z 0.1..0.14 -> 25
  //   B: x 10.0, 10.01 -> 853, y 10.0, 10.02 -> 853, z -0.9, -0.85 -> 20
  //   C: (54, 54, 3), the range maximum: (1440, 1440, 40) under the reference's closed rule.
  std::vector<std::array<float, 16>> rows = {
      reference_row(0.03f, -0.1f, 0.1f, 1, 0.0f, 20, 0),         // A real
      reference_row(10.0f, 10.0f, -0.9f, -1, 0.1f, 7, 0.5f),     // B virtual, class 7
      reference_row(0.04f, -0.09f, 0.12f, 1, 0.05f, 40, 0),      // A real
      reference_row(0.03f, -0.1f, 0.1f, 0, 0.0f, 0, 0.9f),       // A painted, class 0
      reference_row(54.f, 54.f, 3.f, 1, 0.2f, 7, 0),             // C real
      reference_row(0.05f, -0.08f, 0.14f, -1, 0.0f, 0, 0.7f),    // A virtual, class 0
      reference_row(10.01f, 10.02f, -0.85f, -1, 0.1f, 7, 0.3f),  // B virtual, class 7
      reference_row(1.f, 1.f, 1.f, 2, 0.f, 0, 0),                // bad indicator
      reference_row(60.f, 1.f, 1.f, 1, 0.f, 0, 0),               // out of range
      reference_row(std::numeric_limits<float>::quiet_NaN(), 1.f, 1.f, 1, 0.f, 0, 0),
  };
  const auto cloud = mvp::PointCloudView::interleaved(rows[0].data(), rows.size(), 16);
  mvp::VoxelWorkspace ws;
  mvp::SplitVoxels<S> out;
  const mvp::VoxelStats stats =
      mvp::CenterPointSplit<S>{}.pool(mvp::VoxelGrid<S>::centerpoint_nuscenes(), cloud, out, ws);
  CHECK(stats.num_points == 10);
  CHECK(stats.rejected == 1);
  CHECK(stats.out_of_range == 1);
  CHECK(stats.non_finite == 1);
  CHECK(stats.num_voxels == 3);
  REQUIRE(out.num_voxels == 3);
  REQUIRE(out.real_channels == 5);
  REQUIRE(out.virtual_channels == 16);
  const double tol = tol_of<S>();
  const auto one_hot = [](int k) {
    std::vector<double> h(10, 0.0);
    h[std::size_t(k)] = 1;
    return h;
  };
  auto row = [](std::vector<double> real, std::vector<double> xyz, std::vector<double> hot,
                double score, double time, double painted) {
    real.insert(real.end(), xyz.begin(), xyz.end());
    real.insert(real.end(), hot.begin(), hot.end());
    real.insert(real.end(), {score, time, painted});
    return real;
  };
  // Sorted by z first: B (z 20), A (z 25), C (z 40).
  check_zyx(out, 0, 20, 853, 853);
  CHECK(out.num_real[0] == 0);
  CHECK(out.num_virtual[0] == 2);
  check_row<S>(out.feature(0),
               row({0, 0, 0, 0, 0}, {10.005, 10.01, -0.875}, one_hot(7), 0.4, 0.1, 0), tol);
  check_zyx(out, 1, 25, 718, 720);
  CHECK(out.num_real[1] == 2);
  CHECK(out.num_virtual[1] == 2);
  check_row<S>(out.feature(1),
               row({0.035, -0.095, 0.11, 30, 0.025}, {0.04, -0.09, 0.12}, one_hot(0), 0.8, 0, 0.5),
               tol);
  check_zyx(out, 2, 40, 1440, 1440);
  CHECK(out.num_real[2] == 1);
  CHECK(out.num_virtual[2] == 0);
  check_row<S>(out.feature(2),
               row({54, 54, 3, 7, 0.2}, {0, 0, 0}, std::vector<double>(10, 0.0), 0, 0, 0), tol);

  // Under the half-open rule the range maximum is outside.
  const mvp::VoxelStats half = mvp::CenterPointSplit<S>{}.pool(
      mvp::VoxelGrid<S>::centerpoint_nuscenes(mvp::Boundary::half_open), cloud, out, ws);
  CHECK(half.out_of_range == 2);
  CHECK(out.num_voxels == 2);
}

TEST_CASE_TEMPLATE("HardPooling caps points per voxel and voxels, in each documented order", S,
                   float, double) {
  using V = mvp::Vec3<S>;
  const mvp::VoxelGrid<S> grid(V(0, 0, 0), V(4, 1, 1), V(1, 1, 1));  // 4 voxels along x
  // x, y, z, id. Voxels by x: x0 {1, 5}, x1 {6}, x2 {0, 2, 4, 7}, x3 {3}.
  const float xs[8] = {2.5f, 0.5f, 2.6f, 3.5f, 2.7f, 0.6f, 1.5f, 2.8f};
  std::vector<float> pts;
  for (int i = 0; i < 8; ++i) pts.insert(pts.end(), {xs[i], 0.5f, 0.5f, float(i)});
  const auto cloud = mvp::PointCloudView::interleaved(pts.data(), 8, 4);
  mvp::VoxelWorkspace ws;
  mvp::HardVoxels<S> out;
  // Expected (x coordinate, ids) per output voxel.
  struct Expected {
    mvp::VoxelOrder order;
    std::vector<std::pair<int, std::vector<int>>> voxels;
    std::size_t dropped_points;
  };
  const Expected cases[] = {
      {mvp::VoxelOrder::sorted, {{0, {1, 5}}, {1, {6}}}, 5},
      {mvp::VoxelOrder::first_seen, {{2, {0, 2}}, {0, {1, 5}}}, 4},
      // det3d stops at point 3, the first point of a third voxel: point 5 is never read.
      {mvp::VoxelOrder::first_seen_det3d, {{2, {0, 2}}, {0, {1}}}, 5},
  };
  for (const Expected& e : cases) {
    CAPTURE(int(e.order));
    const mvp::VoxelStats stats = mvp::HardPooling<S>{2, 2, e.order}.pool(grid, cloud, out, ws);
    CHECK(stats.num_voxels == 4);
    CHECK(stats.dropped_voxels == 2);
    CHECK(stats.dropped_points == e.dropped_points);
    REQUIRE(out.num_voxels == 2);
    REQUIRE(out.voxels.size() == 2 * 2 * 4);
    for (std::size_t v = 0; v < 2; ++v) {
      const auto& [x, ids] = e.voxels[v];
      check_zyx(out, v, 0, 0, x);
      REQUIRE(out.num_points[v] == std::int32_t(ids.size()));
      for (std::size_t j = 0; j < 2; ++j) {
        const auto p = out.point(v, j);
        if (j < ids.size()) {
          CHECK(p[3] == S(ids[j]));
          CHECK(p[0] == S(xs[ids[j]]));
        } else {
          for (S value : p) CHECK(value == S(0));  // zero padding
        }
      }
    }
  }
}

TEST_CASE_TEMPLATE("The PointPillars preset: 512 x 512 pillars, 20 points each", S, float, double) {
  const auto grid = mvp::VoxelGrid<S>::pointpillars_nuscenes();
  const auto policy = mvp::HardPooling<S>::pointpillars_nuscenes();
  CHECK(policy.max_points == 20);
  CHECK(policy.max_voxels == 30000);
  CHECK(mvp::HardPooling<S>::pointpillars_nuscenes(60000).max_voxels == 60000);
  CHECK(policy.order == mvp::VoxelOrder::first_seen_det3d);
  // 25 points in the pillar at x = y = 0.05 m (coordinate (51.2 + 0.05) / 0.2 = 256.25 -> 256)
  // over the full height, one more in a neighbour.
  std::vector<float> pts;
  for (int i = 0; i < 25; ++i) pts.insert(pts.end(), {0.05f, 0.05f, -4.9f + 0.3f * float(i), 1});
  pts.insert(pts.end(), {-0.1f, 0.05f, 0.f, 2});
  mvp::VoxelWorkspace ws;
  mvp::HardVoxels<S> out;
  const mvp::VoxelStats stats =
      policy.pool(grid, mvp::PointCloudView::interleaved(pts.data(), 26, 4), out, ws);
  REQUIRE(out.num_voxels == 2);
  check_zyx(out, 0, 0, 256, 256);  // first seen
  check_zyx(out, 1, 0, 256, 255);
  CHECK(out.num_points[0] == 20);
  CHECK(out.num_points[1] == 1);
  CHECK(stats.dropped_points == 5);
  CHECK(out.point(0, 19)[2] == S(-4.9f + 0.3f * 19.f));
}

TEST_CASE("Float mean pooling stays accurate far from the origin") {
  // 1000 points (ten "sweeps") in one CenterPoint voxel next to x = 54 m: a naive float sum of
  // x reaches 5.4e4, whose rounding step (4e-3 m) would wreck the mean; the documented
  // accumulation relative to the first point keeps it at float resolution.
  const auto grid = mvp::VoxelGridf::centerpoint_nuscenes();
  std::vector<float> pts;
  long double sx = 0, sy = 0, st = 0;
  for (int i = 0; i < 1000; ++i) {
    const float x = 53.93f + 0.00007f * float(i % 97), y = -53.99f + 0.00006f * float(i % 89);
    const float t = 0.05f * float(i % 10);
    pts.insert(pts.end(), {x, y, 2.95f, t});
    sx += x;
    sy += y;
    st += t;
  }
  mvp::VoxelWorkspace ws;
  mvp::MeanVoxels<float> out;
  (void)mvp::MeanPooling<float>{}.pool(grid, mvp::PointCloudView::interleaved(pts.data(), 1000, 4),
                                       out, ws);
  REQUIRE(out.num_voxels == 1);
  CHECK(out.num_points[0] == 1000);
  CHECK(std::abs((long double)out.features[0] - sx / 1000) < 1e-5L);
  CHECK(std::abs((long double)out.features[1] - sy / 1000) < 1e-5L);
  CHECK(std::abs((long double)out.features[3] - st / 1000) < 1e-6L);
}

TEST_CASE("Bad configuration and layouts throw mvp::Error naming the field") {
  const auto grid = mvp::VoxelGridf::centerpoint_nuscenes();
  const std::vector<float> pts(5 * 4, 0.f);
  const auto five = mvp::PointCloudView::interleaved(pts.data(), 4, 5);
  mvp::VoxelWorkspace ws;
  mvp::SplitVoxels<float> split;
  mvp::HardVoxels<float> hard;
  auto message = [](auto&& f) -> std::string {
    try {
      f();
    } catch (const mvp::Error& e) {
      return e.what();
    }
    return "";
  };
  CHECK(message([&] {
          (void)mvp::CenterPointSplit<float>{}.pool(grid, five, split, ws);
        }).find("num_fields() = 5") != std::string::npos);
  CHECK(message([&] {
          (void)mvp::HardPooling<float>{0, 10}.pool(grid, five, hard, ws);
        }).find("max_points = 0") != std::string::npos);
  CHECK(message([&] {
          (void)mvp::HardPooling<float>{5, 0}.pool(grid, five, hard, ws);
        }).find("max_voxels = 0") != std::string::npos);
}

TEST_CASE("Empty clouds give empty outputs") {
  const auto grid = mvp::VoxelGridf::centerpoint_nuscenes();
  const mvp::PointCloudView empty(nullptr, 0, 5, 5);
  mvp::VoxelWorkspace ws;
  mvp::MeanVoxels<float> mean;
  mvp::SplitVoxels<float> split;
  mvp::HardVoxels<float> hard;
  mvp::DynamicVoxels dynamic;
  CHECK(mvp::MeanPooling<float>{}.pool(grid, empty, mean, ws).num_voxels == 0);
  CHECK(mean.num_voxels == 0);
  CHECK(mean.features.empty());
  CHECK(mvp::SplitPooling<float>{}.pool(grid, empty, empty, split, ws).num_points == 0);
  CHECK(split.num_voxels == 0);
  CHECK(mvp::HardPooling<float>{}.pool(grid, empty, hard, ws).num_voxels == 0);
  CHECK(hard.voxels.empty());
  for (auto order : {mvp::VoxelOrder::first_seen, mvp::VoxelOrder::first_seen_det3d})
    CHECK(mvp::HardPooling<float>{4, 4, order}.pool(grid, empty, hard, ws).num_voxels == 0);
  (void)mvp::DynamicPooling<float>{}.pool(grid, empty, dynamic, ws);
  CHECK(dynamic.num_voxels == 0);
  CHECK(dynamic.point_voxel.empty());
}

TEST_CASE("Memory follows the occupied voxels, and steady state does not allocate") {
  const auto grid = mvp::VoxelGridf::centerpoint_nuscenes(mvp::Boundary::half_open);
  // Two points on a 1440 x 1440 x 40 grid: a dense index would be 331 MB.
  const std::vector<float> two = {1.f, 2.f, 0.f, 0.5f, -20.f, 30.f, 1.f, 0.7f};
  mvp::VoxelWorkspace ws;
  mvp::MeanVoxels<float> mean;
  (void)mvp::MeanPooling<float>{}.pool(grid, mvp::PointCloudView::interleaved(two.data(), 2, 4),
                                       mean, ws);
  CHECK(mean.num_voxels == 2);
  CHECK(ws.capacity_bytes() + mean.capacity_bytes() < 64 * 1024);

  // A big cloud, then a smaller one, then the big one again: no buffer moves or grows.
  std::vector<float> big, small;
  for (int i = 0; i < 40000; ++i) {
    const float a = 0.001f * float(i);
    big.insert(big.end(),
               {40.f * std::cos(a), 40.f * std::sin(a), -1.f + 0.0001f * float(i), float(i % 7),
                0.f, 0.f, 0.f, 0.f, 0.f, 0.f, 0.f, 0.f, 0.f, 0.f, float(i % 3) - 1.f, 0.1f});
  }
  small.assign(big.begin(), big.begin() + 16 * 5000);
  const auto big_view = mvp::PointCloudView::interleaved(big.data(), 40000, 16);
  const auto small_view = mvp::PointCloudView::interleaved(small.data(), 5000, 16);
  const auto four = [](const std::vector<float>& v, std::size_t n) {
    return mvp::PointCloudView(v.data(), n, 4, 16);
  };
  mvp::SplitVoxels<float> split, cps;
  mvp::HardVoxels<float> hard;
  mvp::DynamicVoxels dynamic;
  const mvp::HardPooling<float> hard_policy{10, 100000, mvp::VoxelOrder::first_seen};
  auto run = [&](const mvp::PointCloudView& view, const mvp::PointCloudView& view4) {
    (void)mvp::MeanPooling<float>{}.pool(grid, view4, mean, ws);
    (void)mvp::SplitPooling<float>{}.pool(grid, view4, view, split, ws);
    (void)mvp::CenterPointSplit<float>{}.pool(grid, view, cps, ws);
    (void)hard_policy.pool(grid, view4, hard, ws);
    (void)mvp::DynamicPooling<float>{}.pool(grid, view4, dynamic, ws);
  };
  run(big_view, four(big, 40000));
  // The first use of the workspace's accessors writes its index array (common.hpp): part of
  // the warm-up, taken before the capacity is measured.
  const void* pointers[] = {ws.sorted_points().data(), mean.features.data(),
                            split.features.data(),     cps.features.data(),
                            hard.voxels.data(),        dynamic.point_voxel.data()};
  const std::size_t bytes = ws.capacity_bytes() + mean.capacity_bytes() + split.capacity_bytes() +
                            cps.capacity_bytes() + hard.capacity_bytes() + dynamic.capacity_bytes();
  run(small_view, four(small, 5000));
  run(big_view, four(big, 40000));
  CHECK(ws.capacity_bytes() + mean.capacity_bytes() + split.capacity_bytes() +
            cps.capacity_bytes() + hard.capacity_bytes() + dynamic.capacity_bytes() ==
        bytes);
  const void* after[] = {ws.sorted_points().data(), mean.features.data(),
                         split.features.data(),     cps.features.data(),
                         hard.voxels.data(),        dynamic.point_voxel.data()};
  for (std::size_t k = 0; k < 6; ++k) CHECK(after[k] == pointers[k]);
  // The workspace is O(points): at most 40 bytes per point of the largest call (Split's two
  // clouds, 80000 points) plus the radix histograms, whatever the grid.
  CHECK(ws.capacity_bytes() <= 40 * 80000 + 16 * 1024);
}

TEST_CASE("VoxelWorkspace::reserve sizes the sort for every grid that packs its items") {
  // 44 key bits (2^14 x 2^14 x 2^16 voxels) and 140,000 points (18 index bits, 62 in all): 14 +
  // 14 + 16-bit radix passes, the most histogram counters of any packed grid.
  const mvp::VoxelGridf grid(mvp::Vec3f(0, 0, 0), mvp::Vec3f(16384, 16384, 65536),
                             mvp::Vec3f(1, 1, 1));
  REQUIRE(grid.key_bits() == 44);
  const std::size_t n = 140000;
  std::vector<float> points;
  for (std::size_t i = 0; i < n; ++i) {
    const float t = float(i);
    points.insert(points.end(), {std::fmod(t * 7.31f, 16384.f), std::fmod(t * 3.17f, 16384.f),
                                 std::fmod(t * 0.47f, 65536.f), 1.f});
  }
  mvp::VoxelWorkspace ws;
  ws.reserve(n);
  const std::size_t reserved = ws.capacity_bytes();
  mvp::MeanVoxels<float> mean;
  const mvp::VoxelStats stats = mvp::MeanPooling<float>{}.pool(
      grid, mvp::PointCloudView::interleaved(points.data(), n, 4), mean, ws);
  CHECK(stats.inside() == n);
  CHECK(ws.capacity_bytes() == reserved);
}

// The digit layouts of the sort (common.hpp): every key bit in exactly one digit, within the
// documented widths, never more passes than equal digits of the widest allowed width, and
// within the counters VoxelWorkspace::reserve provides.
TEST_CASE("RadixPlan covers every key width with the documented digits") {
  using Plan = mvp::detail::RadixPlan;
  const std::size_t sizes[] = {0, 1, 1000, Plan::large - 1, Plan::large, 5000000};
  for (int bits = 0; bits <= 63; ++bits)
    for (const std::size_t n : sizes) {
      CAPTURE(bits);
      CAPTURE(n);
      const Plan plan(bits, n);
      const bool large = n >= Plan::large;
      const int most = large ? Plan::max_width_large : Plan::max_width_small;
      REQUIRE(plan.passes <= Plan::max_passes);
      CHECK(plan.passes <= (bits + most - 1) / most);
      int next = 0;
      for (int p = 0; p < plan.passes; ++p) {
        const auto q = std::size_t(p);
        CHECK(plan.shift[q] == next);
        CHECK(plan.width[q] >= 1);
        const bool last = p + 1 == plan.passes;
        CHECK(plan.width[q] <= (large && last ? Plan::max_width_last : most));
        CHECK(plan.buckets(p) == std::size_t{1} << plan.width[q]);
        next += plan.width[q];
      }
      CHECK(next == bits);
      CHECK(plan.counters() <= Plan::max_counters());
    }
  // The benchmark's CenterPoint grid (28 bits) and the PointPillars grid (18 bits).
  const Plan centerpoint(28, 370000), pillars(18, 370000), small(28, 5000);
  CHECK(centerpoint.passes == 2);
  CHECK(centerpoint.width[0] == 12);
  CHECK(centerpoint.width[1] == 16);
  CHECK(pillars.passes == 2);
  CHECK(pillars.width[0] == 2);
  CHECK(small.passes == 3);
  CHECK(small.width[0] + small.width[1] + small.width[2] == 28);
  CHECK(Plan::max_counters() == 3 * (std::size_t{1} << 14) + (std::size_t{1} << 16));
}
