// Every pooling policy against a brute-force reference written here: a std::map from the (z, y, x)
// voxel coordinate to the list of its points (input order), from which sums, means, caps and
// orders are recomputed in long double. Random clouds mix points exactly on voxel boundaries and
// on the range limits, negative coordinates, NaN/inf, out-of-range points and dense clusters;
// grids with representable (0.25 m) and non-representable (0.075 m) voxel sizes, half-open and
// closed; interleaved and column-major layouts; float and double.
#include <doctest/doctest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <map>
#include <optional>
#include <random>
#include <vector>

#include "mvp/pooling/dynamic.hpp"
#include "mvp/pooling/hard.hpp"
#include "mvp/pooling/mean.hpp"
#include "mvp/pooling/split.hpp"

namespace {

using Zyx = std::array<std::int64_t, 3>;
using Groups = std::map<Zyx, std::vector<std::uint32_t>>;  // voxel -> global point indices

struct GridSpec {
  std::array<double, 3> lo, hi, size;
  mvp::Boundary boundary;
};

const GridSpec grid_specs[] = {
    {{-2, -3, -1}, {2, 3, 1}, {0.25, 0.5, 0.25}, mvp::Boundary::half_open},
    {{-2, -3, -1}, {2, 3, 1}, {0.25, 0.5, 0.25}, mvp::Boundary::closed},
    {{-5.4, -3, -5}, {5.4, 4.5, 3}, {0.075, 0.075, 0.2}, mvp::Boundary::half_open},
};

template <class S>
mvp::VoxelGrid<S> make_grid(const GridSpec& g) {
  using V = mvp::Vec3<S>;
  return mvp::VoxelGrid<S>(V(S(g.lo[0]), S(g.lo[1]), S(g.lo[2])),
                           V(S(g.hi[0]), S(g.hi[1]), S(g.hi[2])),
                           V(S(g.size[0]), S(g.size[1]), S(g.size[2])), g.boundary);
}

struct Cloud {
  std::vector<float> data;
  std::size_t n = 0, f = 0;
  bool column_major = false;
  float& at(std::size_t i, std::size_t k) { return data[column_major ? k * n + i : i * f + k]; }
  float at(std::size_t i, std::size_t k) const {
    return data[column_major ? k * n + i : i * f + k];
  }
  mvp::PointCloudView view() const {
    return column_major ? mvp::PointCloudView(data.data(), n, f, 1, std::max<std::size_t>(n, 1))
                        : mvp::PointCloudView::interleaved(data.data(), n, f);
  }
};

// A quarter of the points in a few dense clusters (voxels with many points), the rest with
// each axis drawn from: uniform over the range widened by 10 % (out-of-range points), exactly
// on a voxel boundary, exactly on a range limit, or uniform inside. 2 % NaN, 2 % +-inf.
Cloud random_cloud(std::mt19937& rng, std::size_t n, std::size_t f, const GridSpec& g,
                   bool column_major) {
  Cloud c{std::vector<float>(n * f), n, f, column_major};
  std::uniform_real_distribution<double> u(0, 1);
  std::array<std::array<double, 3>, 5> centres{};
  for (auto& centre : centres)
    for (int a = 0; a < 3; ++a) centre[a] = g.lo[a] + (g.hi[a] - g.lo[a]) * u(rng);
  for (std::size_t i = 0; i < n; ++i) {
    const bool cluster = u(rng) < 0.25;
    const auto& centre = centres[std::size_t(u(rng) * 5) % 5];
    for (std::size_t a = 0; a < 3; ++a) {
      const double lo = g.lo[a], hi = g.hi[a], s = g.size[a], w = hi - lo;
      const double k = u(rng);
      double p;
      if (cluster)
        p = centre[a] + (u(rng) - 0.5) * 1.5 * s;
      else if (k < 0.35)
        p = lo - 0.1 * w + 1.2 * w * u(rng);
      else if (k < 0.7)
        p = lo + s * std::floor(u(rng) * (std::round(w / s) + 1));
      else if (k < 0.8)
        p = u(rng) < 0.5 ? lo : hi;
      else
        p = lo + w * u(rng);
      c.at(i, a) = float(p);
    }
    const double special = u(rng);
    const std::size_t axis = std::size_t(u(rng) * 3) % 3;
    if (special < 0.02)
      c.at(i, axis) = std::numeric_limits<float>::quiet_NaN();
    else if (special < 0.03)
      c.at(i, axis) = std::numeric_limits<float>::infinity();
    else if (special < 0.04)
      c.at(i, axis) = -std::numeric_limits<float>::infinity();
    for (std::size_t k = 3; k < f; ++k) c.at(i, k) = float(-10 + 20 * u(rng));
  }
  return c;
}

// The documented boundary rule, written independently of VoxelGrid::key_of.
template <class S>
std::optional<Zyx> oracle_zyx(const mvp::VoxelGrid<S>& grid, float x, float y, float z) {
  const float p[3] = {x, y, z};
  Zyx zyx{};
  for (int a = 0; a < 3; ++a) {
    const S v = S(p[a]), lo = grid.range_min()[a], hi = grid.range_max()[a];
    const bool closed = grid.boundary() == mvp::Boundary::closed;
    if (!std::isfinite(v) || v < lo || (closed ? v > hi : v >= hi)) return std::nullopt;
    const auto c = static_cast<std::int64_t>(std::floor((v - lo) / grid.voxel_size()[a]));
    const std::int64_t dims = grid.dims()[std::size_t(a)];
    zyx[std::size_t(2 - a)] = std::min(c, closed ? dims : dims - 1);
  }
  return zyx;
}

struct OracleCounts {
  std::size_t non_finite = 0, out_of_range = 0, inside = 0;
};

// Groups the points of clouds (global indices: cloud 0, then cloud 1) by voxel; keep(i) may
// refuse an inside point (counted apart by the caller).
template <class S, class Keep>
Groups oracle_groups(const mvp::VoxelGrid<S>& grid, const std::vector<const Cloud*>& clouds,
                     OracleCounts& counts, const Keep& keep) {
  Groups groups;
  std::uint32_t base = 0;
  for (const Cloud* c : clouds) {
    for (std::size_t i = 0; i < c->n; ++i) {
      const float x = c->at(i, 0), y = c->at(i, 1), z = c->at(i, 2);
      if (!std::isfinite(x) || !std::isfinite(y) || !std::isfinite(z)) {
        ++counts.non_finite;
        continue;
      }
      const auto zyx = oracle_zyx(grid, x, y, z);
      if (!zyx) {
        ++counts.out_of_range;
        continue;
      }
      const std::uint32_t g = base + std::uint32_t(i);
      if (!keep(g)) continue;
      ++counts.inside;
      groups[*zyx].push_back(g);
    }
    base += std::uint32_t(c->n);
  }
  return groups;
}

template <class S>
Groups oracle_groups(const mvp::VoxelGrid<S>& grid, const std::vector<const Cloud*>& clouds,
                     OracleCounts& counts) {
  return oracle_groups(grid, clouds, counts, [](std::uint32_t) { return true; });
}

// Mean of value(i) over points. The tolerance bounds the rounding of the documented
// accumulation: x, y, z relative to the voxel's minimum corner (shift = that corner), other
// channels as they are (shift = 0): eps * (|mean| + |shift| + sum |v_i - shift|), with margin.
template <class S, class Value>
void check_mean(S got, const std::vector<std::uint32_t>& points, const Value& value,
                long double shift = 0) {
  long double sum = 0, dev = 0;
  for (std::uint32_t i : points) {
    sum += value(i);
    dev += std::fabs(value(i) - shift);
  }
  const long double mean = sum / static_cast<long double>(points.size());
  const long double eps = std::numeric_limits<S>::epsilon();
  const long double tol = eps * (4 * std::fabs(mean) + 4 * std::fabs(shift) + 3 * dev) + 1e-30L;
  CHECK(std::fabs(static_cast<long double>(got) - mean) <= tol);
}

// The minimum corner of voxel zyx along channel k (0 x, 1 y, 2 z); 0 for other channels.
template <class S>
long double corner(const mvp::VoxelGrid<S>& grid, const Zyx& zyx, std::size_t k) {
  if (k > 2) return 0;
  return (long double)grid.range_min()[Eigen::Index(k)] +
         (long double)zyx[2 - k] * (long double)grid.voxel_size()[Eigen::Index(k)];
}

template <class Out>
void check_coords(const Out& out, std::size_t v, const Zyx& zyx) {
  CHECK(out.coords[3 * v + 0] == zyx[0]);
  CHECK(out.coords[3 * v + 1] == zyx[1]);
  CHECK(out.coords[3 * v + 2] == zyx[2]);
}

void check_counts(const mvp::VoxelStats& s, const OracleCounts& o, std::size_t num_points) {
  CHECK(s.num_points == num_points);
  CHECK(s.non_finite == o.non_finite);
  CHECK(s.out_of_range == o.out_of_range);
  CHECK(s.inside() == o.inside);
}

}  // namespace

template struct mvp::MeanPooling<float>;
template struct mvp::MeanPooling<double>;
template struct mvp::SplitPooling<float>;
template struct mvp::SplitPooling<double>;
template struct mvp::CenterPointSplit<float>;
template struct mvp::CenterPointSplit<double>;
template struct mvp::HardPooling<float>;
template struct mvp::HardPooling<double>;
template struct mvp::DynamicPooling<float>;
template struct mvp::DynamicPooling<double>;

TEST_CASE_TEMPLATE("MeanPooling equals the brute-force oracle", S, float, double) {
  mvp::VoxelWorkspace ws;  // shared across cases: exercises reuse with changing sizes
  mvp::MeanVoxels<S> out;
  for (const GridSpec& spec : grid_specs)
    for (const unsigned seed : {1u, 2u, 3u})
      for (const bool column_major : {false, true}) {
        CAPTURE(seed);
        CAPTURE(column_major);
        std::mt19937 rng(seed);
        const auto grid = make_grid<S>(spec);
        const Cloud cloud = random_cloud(rng, 3000, 5, spec, column_major);
        const mvp::VoxelStats stats = mvp::MeanPooling<S>{}.pool(grid, cloud.view(), out, ws);
        OracleCounts counts;
        const Groups groups = oracle_groups(grid, {&cloud}, counts);
        check_counts(stats, counts, cloud.n);
        REQUIRE(out.num_voxels == groups.size());
        REQUIRE(out.num_channels == 5);
        CHECK(stats.num_voxels == groups.size());
        std::size_t v = 0;
        for (const auto& [zyx, points] : groups) {
          check_coords(out, v, zyx);
          CHECK(out.num_points[v] == std::int32_t(points.size()));
          for (std::size_t k = 0; k < 5; ++k)
            check_mean<S>(
                out.features[v * 5 + k], points,
                [&](std::uint32_t i) { return (long double)S(cloud.at(i, k)); },
                corner(grid, zyx, k));
          ++v;
        }
      }
}

TEST_CASE_TEMPLATE("SplitPooling equals the brute-force oracle", S, float, double) {
  mvp::VoxelWorkspace ws;
  mvp::SplitVoxels<S> out;
  for (const GridSpec& spec : grid_specs)
    for (const unsigned seed : {4u, 5u, 6u})
      for (const std::size_t num_virtual : {std::size_t(0), std::size_t(400), std::size_t(2500)}) {
        CAPTURE(seed);
        CAPTURE(num_virtual);
        std::mt19937 rng(seed);
        const auto grid = make_grid<S>(spec);
        std::mt19937 rng_virtual(seed);  // the same cluster centres: voxels with both kinds
        const Cloud real = random_cloud(rng, 2000, 4, spec, false);
        const Cloud virt = random_cloud(rng_virtual, num_virtual, 6, spec, seed % 2 == 0);
        const mvp::VoxelStats stats =
            mvp::SplitPooling<S>{}.pool(grid, real.view(), virt.view(), out, ws);
        OracleCounts counts;
        const Groups groups = oracle_groups(grid, {&real, &virt}, counts);
        check_counts(stats, counts, real.n + virt.n);
        REQUIRE(out.num_voxels == groups.size());
        REQUIRE(out.real_channels == 4);
        REQUIRE(out.virtual_channels == 6);
        std::size_t v = 0, both = 0;
        for (const auto& [zyx, points] : groups) {
          check_coords(out, v, zyx);
          std::vector<std::uint32_t> r, w;
          for (std::uint32_t g : points) (g < real.n ? r : w).push_back(g);
          CHECK(out.num_real[v] == std::int32_t(r.size()));
          CHECK(out.num_virtual[v] == std::int32_t(w.size()));
          both += !r.empty() && !w.empty();
          const S* row = out.features.data() + v * 10;
          for (std::size_t k = 0; k < 4; ++k) {
            if (r.empty())
              CHECK(row[k] == S(0));
            else
              check_mean<S>(
                  row[k], r, [&](std::uint32_t i) { return (long double)S(real.at(i, k)); },
                  corner(grid, zyx, k));
          }
          for (std::size_t k = 0; k < 6; ++k) {
            if (w.empty())
              CHECK(row[4 + k] == S(0));
            else
              check_mean<S>(
                  row[4 + k], w,
                  [&](std::uint32_t i) { return (long double)S(virt.at(i - real.n, k)); },
                  corner(grid, zyx, k));
          }
          ++v;
        }
        if (num_virtual > 0) CHECK(both > 0);
      }
}

TEST_CASE_TEMPLATE("CenterPointSplit equals the brute-force oracle of the reference layout", S,
                   float, double) {
  mvp::VoxelWorkspace ws;
  mvp::SplitVoxels<S> out;
  for (const GridSpec& spec : grid_specs)
    for (const unsigned seed : {7u, 8u}) {
      CAPTURE(seed);
      std::mt19937 rng(seed);
      const auto grid = make_grid<S>(spec);
      Cloud cloud = random_cloud(rng, 3000, 16, spec, seed % 2 == 1);
      std::uniform_int_distribution<int> kind(0, 9);
      for (std::size_t i = 0; i < cloud.n; ++i) {
        const int k = kind(rng);  // 1 real, 0 painted, -1 virtual, or a bad indicator
        cloud.at(i, 14) = k < 5 ? 1.f : k < 7 ? 0.f : k < 9 ? -1.f : 0.5f;
      }
      const mvp::VoxelStats stats = mvp::CenterPointSplit<S>{}.pool(grid, cloud.view(), out, ws);
      const auto indicator = [&](std::uint32_t i) { return cloud.at(i, 14); };
      OracleCounts counts;
      std::size_t bad = 0;
      const Groups groups = oracle_groups(grid, {&cloud}, counts, [&](std::uint32_t i) {
        const float k = indicator(i);
        const bool ok = k == 1.f || k == 0.f || k == -1.f;
        bad += !ok;
        return ok;
      });
      CHECK(stats.rejected == bad);
      CHECK(bad > 0);
      check_counts(stats, counts, cloud.n);
      REQUIRE(out.num_voxels == groups.size());
      REQUIRE(out.num_channels == 21);
      // The reference (voxelization_virtual): real rows contribute [x, y, z, intensity, time];
      // painted and virtual rows [x, y, z, one-hot(10), score, time, painted?].
      const std::size_t real_fields[5] = {0, 1, 2, 3, 15};
      std::size_t v = 0;
      for (const auto& [zyx, points] : groups) {
        check_coords(out, v, zyx);
        std::vector<std::uint32_t> r, w;
        for (std::uint32_t g : points) (indicator(g) == 1.f ? r : w).push_back(g);
        CHECK(out.num_real[v] == std::int32_t(r.size()));
        CHECK(out.num_virtual[v] == std::int32_t(w.size()));
        const S* row = out.features.data() + v * 21;
        for (std::size_t k = 0; k < 5; ++k) {
          if (r.empty())
            CHECK(row[k] == S(0));
          else
            check_mean<S>(
                row[k], r,
                [&](std::uint32_t i) { return (long double)S(cloud.at(i, real_fields[k])); },
                corner(grid, zyx, k));
        }
        for (std::size_t k = 0; k < 16; ++k) {
          if (w.empty()) {
            CHECK(row[5 + k] == S(0));
            continue;
          }
          check_mean<S>(
              row[5 + k], w,
              [&](std::uint32_t i) -> long double {
                if (k < 14) return S(cloud.at(i, k));
                if (k == 14) return S(cloud.at(i, 15));
                return indicator(i) == 0.f ? 1 : 0;
              },
              corner(grid, zyx, k));
        }
        ++v;
      }
    }
}

TEST_CASE_TEMPLATE("HardPooling equals the brute-force oracle in every order", S, float, double) {
  mvp::VoxelWorkspace ws;
  mvp::HardVoxels<S> out;
  for (const GridSpec& spec : grid_specs)
    for (const unsigned seed : {9u, 10u})
      for (const mvp::VoxelOrder order : {mvp::VoxelOrder::sorted, mvp::VoxelOrder::first_seen,
                                          mvp::VoxelOrder::first_seen_det3d})
        for (const auto& [max_points, max_voxels] :
             {std::pair<std::size_t, std::size_t>{4, 60}, {3, 100000}, {1000, 100000}}) {
          CAPTURE(seed);
          CAPTURE(int(order));
          CAPTURE(max_points);
          CAPTURE(max_voxels);
          std::mt19937 rng(seed);
          const auto grid = make_grid<S>(spec);
          const Cloud cloud = random_cloud(rng, 3000, 5, spec, seed % 2 == 0);
          const mvp::HardPooling<S> policy{max_points, max_voxels, order};
          const mvp::VoxelStats stats = policy.pool(grid, cloud.view(), out, ws);
          OracleCounts counts;
          const Groups groups = oracle_groups(grid, {&cloud}, counts);
          check_counts(stats, counts, cloud.n);
          CHECK(stats.num_voxels == groups.size());

          // Voxel list in output order.
          std::vector<std::pair<Zyx, std::vector<std::uint32_t>>> voxels(groups.begin(),
                                                                         groups.end());
          if (order != mvp::VoxelOrder::sorted)
            std::sort(voxels.begin(), voxels.end(),
                      [](const auto& a, const auto& b) { return a.second[0] < b.second[0]; });
          std::uint32_t stop = std::numeric_limits<std::uint32_t>::max();
          if (order == mvp::VoxelOrder::first_seen_det3d && voxels.size() > max_voxels)
            stop = voxels[max_voxels].second[0];
          const std::size_t m = std::min(voxels.size(), max_voxels);
          REQUIRE(out.num_voxels == m);
          REQUIRE(out.max_points == max_points);
          REQUIRE(out.num_channels == 5);
          REQUIRE(out.voxels.size() == m * max_points * 5);
          std::size_t stored = 0;
          for (std::size_t v = 0; v < m; ++v) {
            check_coords(out, v, voxels[v].first);
            std::vector<std::uint32_t> kept;
            for (std::uint32_t i : voxels[v].second)
              if (i < stop && kept.size() < max_points) kept.push_back(i);
            REQUIRE(out.num_points[v] == std::int32_t(kept.size()));
            stored += kept.size();
            for (std::size_t j = 0; j < max_points; ++j)
              for (std::size_t k = 0; k < 5; ++k) {
                const S got = out.voxels[(v * max_points + j) * 5 + k];
                CHECK(got == (j < kept.size() ? S(cloud.at(kept[j], k)) : S(0)));
              }
          }
          CHECK(stats.dropped_voxels == voxels.size() - m);
          CHECK(stats.dropped_points == counts.inside - stored);
          if (max_voxels == 60) CHECK(stats.dropped_voxels > 0);  // the cap is exercised
          if (max_points == 3) CHECK(stats.dropped_points > 0);
        }
}

TEST_CASE_TEMPLATE("DynamicPooling equals torch.unique(return_inverse) by brute force", S, float,
                   double) {
  mvp::VoxelWorkspace ws;
  mvp::DynamicVoxels out;
  for (const GridSpec& spec : grid_specs)
    for (const unsigned seed : {11u, 12u}) {
      std::mt19937 rng(seed);
      const auto grid = make_grid<S>(spec);
      const Cloud cloud = random_cloud(rng, 3000, 3, spec, seed % 2 == 0);
      const mvp::VoxelStats stats = mvp::DynamicPooling<S>{}.pool(grid, cloud.view(), out, ws);
      OracleCounts counts;
      const Groups groups = oracle_groups(grid, {&cloud}, counts);
      check_counts(stats, counts, cloud.n);
      REQUIRE(out.num_voxels == groups.size());
      REQUIRE(out.point_voxel.size() == cloud.n);
      std::vector<std::int32_t> expected(cloud.n, -1);
      std::size_t v = 0;
      for (const auto& [zyx, points] : groups) {
        check_coords(out, v, zyx);
        CHECK(out.num_points[v] == std::int32_t(points.size()));
        for (std::uint32_t i : points) expected[i] = std::int32_t(v);
        ++v;
      }
      CHECK(out.point_voxel == expected);
    }
}

TEST_CASE("Pooling is deterministic and independent of workspace history and layout") {
  const GridSpec& spec = grid_specs[2];
  const auto grid = make_grid<float>(spec);
  std::mt19937 rng(13);
  const Cloud a = random_cloud(rng, 5000, 5, spec, false);
  Cloud b = a;  // the same points, column-major
  b.column_major = true;
  for (std::size_t i = 0; i < a.n; ++i)
    for (std::size_t k = 0; k < a.f; ++k) b.data[k * a.n + i] = a.at(i, k);
  const Cloud other = random_cloud(rng, 9000, 5, spec, false);

  mvp::VoxelWorkspace fresh, used;
  mvp::MeanVoxels<float> m1, m2;
  mvp::HardVoxels<float> h1, h2;
  const mvp::HardPooling<float> hard{5, 300, mvp::VoxelOrder::first_seen};
  (void)mvp::MeanPooling<float>{}.pool(grid, other.view(), m2, used);
  (void)hard.pool(grid, other.view(), h2, used);
  CHECK(mvp::MeanPooling<float>{}.pool(grid, a.view(), m1, fresh) ==
        mvp::MeanPooling<float>{}.pool(grid, b.view(), m2, used));
  CHECK(m1.features == m2.features);
  CHECK(m1.coords == m2.coords);
  CHECK(m1.num_points == m2.num_points);
  CHECK(hard.pool(grid, a.view(), h1, fresh) == hard.pool(grid, b.view(), h2, used));
  CHECK(h1.voxels == h2.voxels);
  CHECK(h1.coords == h2.coords);
}

// The averaging kernel reads rows of up to 16 fields as SIMD packs, the last fields as a partial
// pack, and other layouts field by field (mvp/pooling/averaging.hpp): every field count gives
// the oracle's means, and compact, padded (NaN padding that must not leak) and column-major
// copies of a cloud give them bit for bit.
TEST_CASE_TEMPLATE("Every field count and layout averages alike, bit for bit", S, float, double) {
  const GridSpec& spec = grid_specs[2];
  const auto grid = make_grid<S>(spec);
  mvp::VoxelWorkspace ws;
  for (const std::size_t f : {3, 4, 5, 6, 7, 8, 9, 10, 13, 14, 16, 17, 24}) {
    CAPTURE(f);
    std::mt19937 rng(unsigned(100 + f));
    const Cloud compact = random_cloud(rng, 1500, f, spec, false);
    // Padded rows, the buffer ending exactly at the last point's last field (so that a read
    // past it is a heap overflow for the sanitizer build).
    const std::size_t stride = f + 3;
    std::vector<float> padded((compact.n - 1) * stride + f,
                              std::numeric_limits<float>::quiet_NaN());
    Cloud planar = compact;
    planar.column_major = true;
    for (std::size_t i = 0; i < compact.n; ++i)
      for (std::size_t k = 0; k < f; ++k) {
        padded[i * stride + k] = compact.at(i, k);
        planar.at(i, k) = compact.at(i, k);
      }
    const mvp::PointCloudView padded_view(padded.data(), compact.n, f, stride);

    mvp::MeanVoxels<S> a, b, c;
    const mvp::MeanPooling<S> mean;
    const mvp::VoxelStats stats = mean.pool(grid, compact.view(), a, ws);
    CHECK(mean.pool(grid, padded_view, b, ws) == stats);
    CHECK(mean.pool(grid, planar.view(), c, ws) == stats);
    CHECK(a.features == b.features);
    CHECK(a.features == c.features);
    CHECK(a.coords == c.coords);
    OracleCounts counts;
    const Groups groups = oracle_groups(grid, {&compact}, counts);
    REQUIRE(a.num_voxels == groups.size());
    std::size_t v = 0;
    for (const auto& [zyx, points] : groups) {
      for (std::size_t k = 0; k < f; ++k)
        check_mean<S>(
            a.features[v * f + k], points,
            [&](std::uint32_t i) { return (long double)S(compact.at(i, k)); },
            corner(grid, zyx, k));
      ++v;
    }

    // Split with this cloud as the virtual group after a 5-field real cloud, in either layout.
    const Cloud real = random_cloud(rng, 800, 5, spec, false);
    mvp::SplitVoxels<S> sa, sb, sc;
    const mvp::SplitPooling<S> split;
    const mvp::VoxelStats split_stats = split.pool(grid, real.view(), compact.view(), sa, ws);
    CHECK(split.pool(grid, real.view(), padded_view, sb, ws) == split_stats);
    CHECK(split.pool(grid, real.view(), planar.view(), sc, ws) == split_stats);
    CHECK(sa.features == sb.features);
    CHECK(sa.features == sc.features);
    CHECK(sa.num_virtual == sc.num_virtual);
  }
}

TEST_CASE("Grids too large for one packed word use the wide sort and stay exact") {
  // 2^21 x 2^21 x 2^16 voxels: 58 key bits, which with the index bits exceed 64.
  const mvp::VoxelGridd grid(mvp::Vec3d(-1048576, -1048576, -32768),
                             mvp::Vec3d(1048576, 1048576, 32768), mvp::Vec3d(1, 1, 1));
  REQUIRE(grid.key_bits() == 58);
  const GridSpec spec{
      {-1048576, -1048576, -32768}, {1048576, 1048576, 32768}, {1, 1, 1}, mvp::Boundary::half_open};
  std::mt19937 rng(14);
  Cloud cloud = random_cloud(rng, 4000, 4, spec, false);
  // Dense in a corner too, so that voxels hold several points.
  for (std::size_t i = 0; i < 1000; ++i)
    for (std::size_t a = 0; a < 3; ++a) cloud.at(i, a) = float(-3 + int(i % 5) + 0.5 * (a == 0));
  mvp::VoxelWorkspace ws;
  mvp::MeanVoxels<double> out;
  (void)mvp::MeanPooling<double>{}.pool(grid, cloud.view(), out, ws);
  OracleCounts counts;
  const Groups groups = oracle_groups(grid, {&cloud}, counts);
  REQUIRE(out.num_voxels == groups.size());
  std::size_t v = 0;
  for (const auto& [zyx, points] : groups) {
    check_coords(out, v, zyx);
    CHECK(out.num_points[v] == std::int32_t(points.size()));
    check_mean<double>(out.features[v * 4 + 3], points,
                       [&](std::uint32_t i) { return (long double)cloud.at(i, 3); });
    ++v;
  }
}

// The workspace's view of the last grouping (sorted_points, run_starts, run_keys) equals the
// oracle's groups after every policy: Mean and Split do not write it while pooling, and the
// accessors fill it on first use; the others write it themselves. Packed and wide sorts.
namespace {
void check_grouping(const mvp::VoxelGrid<double>& grid, const mvp::VoxelWorkspace& ws,
                    const Groups& groups) {
  const auto order = ws.sorted_points();
  const auto start = ws.run_starts();
  const auto keys = ws.run_keys();
  REQUIRE(ws.num_voxels() == groups.size());
  REQUIRE(start.size() == groups.size() + 1);
  REQUIRE(keys.size() == groups.size());
  std::size_t v = 0, k = 0;
  for (const auto& [zyx, points] : groups) {
    CHECK(start[v] == k);
    const mvp::VoxelCoord c{std::int32_t(zyx[2]), std::int32_t(zyx[1]), std::int32_t(zyx[0])};
    CHECK(keys[v] == grid.key(c));
    for (const std::uint32_t i : points) CHECK(order[k++] == i);
    ++v;
  }
  CHECK(start[v] == k);
  CHECK(order.size() == k);
}
}  // namespace

TEST_CASE("The workspace's grouping equals the oracle after every policy") {
  const GridSpec wide{
      {-1048576, -1048576, -32768}, {1048576, 1048576, 32768}, {1, 1, 1}, mvp::Boundary::half_open};
  for (const GridSpec& spec : {grid_specs[0], grid_specs[2], wide}) {
    const auto grid = make_grid<double>(spec);
    std::mt19937 rng(15);
    Cloud real = random_cloud(rng, 3000, 5, spec, false);
    Cloud virt = random_cloud(rng, 1000, 16, spec, false);
    for (std::size_t i = 0; i < 300; ++i)  // shared voxels, also on the wide grid
      for (std::size_t a = 0; a < 3; ++a) real.at(i, a) = virt.at(i, a) = float(i % 7) + 0.5f;
    for (std::size_t i = 0; i < virt.n; ++i) virt.at(i, 14) = -1.f;  // virtual points only
    OracleCounts counts;
    const Groups one = oracle_groups(grid, {&real}, counts);
    const Groups two = oracle_groups(grid, {&real, &virt}, counts);
    const Groups cps = oracle_groups(grid, {&virt}, counts);
    mvp::VoxelWorkspace ws;
    mvp::MeanVoxels<double> mean;
    mvp::SplitVoxels<double> split;
    mvp::HardVoxels<double> hard;
    mvp::DynamicVoxels dynamic;
    (void)mvp::MeanPooling<double>{}.pool(grid, real.view(), mean, ws);
    ws.reserve(200000);  // moves the sorted items before the accessors first read them
    check_grouping(grid, ws, one);
    (void)mvp::SplitPooling<double>{}.pool(grid, real.view(), virt.view(), split, ws);
    {
      // A copy holds its own grouping: the original pooling again changes nothing in it.
      const mvp::VoxelWorkspace copy = ws;
      (void)mvp::MeanPooling<double>{}.pool(grid, virt.view(), mean, ws);
      check_grouping(grid, copy, two);
    }
    (void)mvp::SplitPooling<double>{}.pool(grid, real.view(), virt.view(), split, ws);
    check_grouping(grid, ws, two);
    (void)mvp::CenterPointSplit<double>{}.pool(grid, virt.view(), split, ws);
    check_grouping(grid, ws, cps);
    (void)mvp::HardPooling<double>{4, 100}.pool(grid, real.view(), hard, ws);
    check_grouping(grid, ws, one);
    (void)mvp::DynamicPooling<double>{}.pool(grid, virt.view(), dynamic, ws);
    check_grouping(grid, ws, cps);
  }
}

// Clouds of 2^17 points or more take the large-input radix plans (RadixPlan): one 16-bit pass,
// narrow digits and then a 16-bit one, the histogram of each pass counted while the previous one
// scatters (and by a read of its own after a pass that is skipped because all points share its
// digit), packed and wide items.
TEST_CASE("Large clouds sort by the large-input radix plans and group like the oracle") {
  struct Case {
    GridSpec spec;
    int key_bits;
    std::vector<int> widths;  // the plan's digits, first pass first
    bool one_first_digit;     // every point in voxel column x = 5, even y: pass 0 is skipped
  };
  const GridSpec centerpoint{
      {-54, -54, -5}, {54, 54, 3}, {0.075, 0.075, 0.2}, mvp::Boundary::half_open};
  const Case cases[] = {
      {{{-8, -8, -1}, {8, 8, 1}, {0.0625, 0.0625, 2}, mvp::Boundary::half_open}, 16, {16}, false},
      {grid_specs[2], 21, {5, 16}, false},
      {centerpoint, 28, {12, 16}, false},
      {centerpoint, 28, {12, 16}, true},
      {{{0, 0, 0}, {16384, 16384, 65536}, {1, 1, 1}, mvp::Boundary::half_open},
       44,
       {14, 14, 16},
       false},
      {{{-1048576, -1048576, -32768},
        {1048576, 1048576, 32768},
        {1, 1, 1},
        mvp::Boundary::half_open},
       58,
       {14, 14, 14, 16},
       false},  // 58 + 18 index bits: wide items
  };
  const std::size_t n = 140000;
  for (const Case& c : cases) {
    CAPTURE(c.key_bits);
    CAPTURE(c.one_first_digit);
    const auto grid = make_grid<double>(c.spec);
    REQUIRE(grid.key_bits() == c.key_bits);
    const mvp::detail::RadixPlan plan(grid.key_bits(), n);
    REQUIRE(plan.passes == int(c.widths.size()));
    for (int p = 0; p < plan.passes; ++p)
      CHECK(plan.width[std::size_t(p)] == c.widths[std::size_t(p)]);
    std::mt19937 rng(16 + std::uint32_t(c.key_bits));
    Cloud cloud = random_cloud(rng, n, 4, c.spec, false);
    if (c.one_first_digit)
      for (std::size_t i = 0; i < n; ++i) {
        cloud.at(i, 0) = float(-54 + 0.075 * 5.5);
        cloud.at(i, 1) = float(-54 + 0.075 * (2 * double(i % 700) + 0.5));
      }
    OracleCounts counts;
    const Groups groups = oracle_groups(grid, {&cloud}, counts);
    REQUIRE(groups.size() > 1000);
    mvp::VoxelWorkspace ws;
    mvp::DynamicVoxels dynamic;
    const mvp::VoxelStats stats =
        mvp::DynamicPooling<double>{}.pool(grid, cloud.view(), dynamic, ws);
    CHECK(stats.inside() == counts.inside);
    check_grouping(grid, ws, groups);
    mvp::MeanVoxels<double> mean;
    (void)mvp::MeanPooling<double>{}.pool(grid, cloud.view(), mean, ws);
    check_grouping(grid, ws, groups);
  }
}
