// ImageGrid against brute force and nanoflann's k-d tree, in the generator's use: build an index
// over one frustum (the projected points inside one mask), then answer a batch of queries at
// sampled mask pixels. Every timed iteration is build + all queries; BM_Build times the build
// alone. Arguments: n = frustum points, q = queries, dist = point distribution
// (0 projected-lidar scan lines, 1 uniform, 2 scan lines at integer pixels as in parity mode).
//
// Before timing, each benchmark checks its first queries against brute force (the grid must
// agree exactly, nanoflann on the distances, since it breaks ties differently) and reports an
// error instead of a time if they disagree.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <map>
#include <random>
#include <span>
#include <tuple>
#include <vector>

#include "mvp/index/image_grid.hpp"

#if MVP_HAVE_NANOFLANN
#include <nanoflann.hpp>
#endif

namespace {

using Vec2 = mvp::Vec2f;
using Hit = mvp::Neighbor<float>;
constexpr std::size_t kK = 8;  // k of the k-NN benchmarks (IDW completion uses 4..16)

struct Frustum {
  std::vector<Vec2> points;
  std::vector<Vec2> queries;
  float sq_radius = 0;  // radius that holds about kK points on average, pixels^2
};

// A mask-sized box (2:1, at most 1600 px wide) holding n points. Scan lines: rows 4x further
// apart than the points along a row (a spinning lidar seen by a camera: ~28 px between beams,
// ~7 px between firings at nuScenes resolution; denser for large frustums so the box fits the
// image), slightly sloped, with noise. Queries are integer pixels in the box, like sampled mask
// pixels.
Frustum make_frustum(std::size_t n, std::size_t num_queries, int dist) {
  const double nd = double(n);
  const double du = std::min(7.0, 1600.0 / std::sqrt(8.0 * nd)), dv = 4 * du;
  const double width = du * std::sqrt(8.0 * nd), height = width / 2;
  const double u0 = 100, v0 = 50;
  std::mt19937 rng(static_cast<unsigned>(n * 31 + num_queries * 7 + std::size_t(dist)));
  Frustum f;
  if (dist == 1) {
    std::uniform_real_distribution<double> uu(u0, u0 + width), uv(v0, v0 + height);
    for (std::size_t i = 0; i < n; ++i) f.points.emplace_back(float(uu(rng)), float(uv(rng)));
  } else {
    const auto rows = std::max<std::size_t>(1, std::size_t(std::lround(height / dv)));
    const std::size_t per_row = (n + rows - 1) / rows;
    std::uniform_real_distribution<double> jitter(-0.3 * du, 0.3 * du);
    std::normal_distribution<double> noise(0, 0.1 * dv);
    for (std::size_t i = 0; i < n; ++i) {
      const double col = double(i % per_row), row = double(i / per_row);
      const double u = u0 + (col + 0.5) * width / double(per_row) + jitter(rng);
      const double v = v0 + (row + 0.5) * dv + 0.02 * (u - u0) + noise(rng);
      f.points.emplace_back(float(u), float(v));
      if (dist == 2) f.points.back() = f.points.back().array().floor().matrix();
    }
  }
  std::uniform_int_distribution<int> qu(int(u0), int(u0 + width)), qv(int(v0), int(v0 + height));
  for (std::size_t i = 0; i < num_queries; ++i)
    f.queries.emplace_back(float(qu(rng)), float(qv(rng)));
  f.sq_radius = float(double(kK) * width * height / (3.14159265 * nd));
  return f;
}

const Frustum& frustum(const benchmark::State& state) {
  static std::map<std::tuple<std::int64_t, std::int64_t, std::int64_t>, Frustum> cache;
  const auto key = std::make_tuple(state.range(0), state.range(1), state.range(2));
  auto it = cache.find(key);
  if (it == cache.end())
    it = cache
             .emplace(key, make_frustum(std::size_t(state.range(0)), std::size_t(state.range(1)),
                                        int(state.range(2))))
             .first;
  return it->second;
}

float sq_dist(const Vec2& a, const Vec2& b) {
  const float du = a.x() - b.x(), dv = a.y() - b.y();
  return du * du + dv * dv;
}

// ---- The three methods, one interface. --------------------------------------------------

struct Grid {
  static constexpr bool kExactTies = true;
  mvp::ImageGrid<float> grid;
  void build(const std::vector<Vec2>& pts) { grid.build(pts); }
  Hit nearest(const Vec2& q) const { return *grid.nearest(q); }
  std::size_t knn(const Vec2& q, std::span<Hit> out) const { return grid.knn(q, kK, out); }
  std::size_t radius(const Vec2& q, float sq_radius, std::vector<Hit>& out) const {
    grid.radius(q, sq_radius, out);
    return out.size();
  }
};

struct Brute {
  static constexpr bool kExactTies = true;
  const std::vector<Vec2>* pts = nullptr;
  void build(const std::vector<Vec2>& p) { pts = &p; }
  Hit nearest(const Vec2& q) const {
    Hit best{0, sq_dist((*pts)[0], q)};
    for (std::size_t i = 1; i < pts->size(); ++i) {
      const float d = sq_dist((*pts)[i], q);
      if (d < best.sq_dist) best = {std::uint32_t(i), d};
    }
    return best;
  }
  std::size_t knn(const Vec2& q, std::span<Hit> out) const {
    const std::size_t k = std::min(kK, pts->size());
    std::size_t count = 0;
    for (std::size_t i = 0; i < pts->size(); ++i) {
      const Hit cand{std::uint32_t(i), sq_dist((*pts)[i], q)};
      std::size_t j = 0;
      if (count < k) {
        j = count++;
      } else if (cand < out[k - 1]) {
        j = k - 1;
      } else {
        continue;
      }
      for (; j > 0 && cand < out[j - 1]; --j) out[j] = out[j - 1];
      out[j] = cand;
    }
    return count;
  }
  std::size_t radius(const Vec2& q, float sq_radius, std::vector<Hit>& out) const {
    out.clear();
    for (std::size_t i = 0; i < pts->size(); ++i) {
      const float d = sq_dist((*pts)[i], q);
      if (d <= sq_radius) out.push_back({std::uint32_t(i), d});
    }
    std::sort(out.begin(), out.end());
    return out.size();
  }
};

#if MVP_HAVE_NANOFLANN
struct CloudAdaptor {
  const std::vector<Vec2>* pts = nullptr;
  std::size_t kdtree_get_point_count() const { return pts ? pts->size() : 0; }
  float kdtree_get_pt(std::size_t i, std::size_t dim) const { return (*pts)[i][long(dim)]; }
  template <class Box>
  bool kdtree_get_bbox(Box&) const {
    return false;
  }
};
using KdTree =
    nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<float, CloudAdaptor>,
                                        CloudAdaptor, 2, std::uint32_t>;

// nanoflann's defaults (leaf size 10, exact search); the tree object is kept and rebuilt, as
// the grid is.
struct Nanoflann {
  static constexpr bool kExactTies = false;
  CloudAdaptor cloud;
  KdTree tree{2, cloud,
              nanoflann::KDTreeSingleIndexAdaptorParams(
                  10, nanoflann::KDTreeSingleIndexAdaptorFlags::SkipInitialBuildIndex)};
  mutable std::vector<std::pair<std::uint32_t, float>> matches;
  void build(const std::vector<Vec2>& pts) {
    cloud.pts = &pts;
    tree.buildIndex();
  }
  Hit nearest(const Vec2& q) const {
    Hit h{0, 0};
    nanoflann::KNNResultSet<float, std::uint32_t> result(1);
    result.init(&h.index, &h.sq_dist);
    tree.findNeighbors(result, q.data(), nanoflann::SearchParams());
    return h;
  }
  std::size_t knn(const Vec2& q, std::span<Hit> out) const {
    std::uint32_t idx[kK];
    float d[kK];
    const std::size_t m = tree.knnSearch(q.data(), kK, idx, d);
    for (std::size_t i = 0; i < m; ++i) out[i] = {idx[i], d[i]};
    return m;
  }
  std::size_t radius(const Vec2& q, float sq_radius, std::vector<Hit>&) const {
    return tree.radiusSearch(q.data(), sq_radius, matches, nanoflann::SearchParams());
  }
};
#endif

// ---- Bodies. ----------------------------------------------------------------------------

// Compares the first queries against brute force; false (and an error on state) on mismatch.
template <class Method>
bool agrees_with_brute(benchmark::State& state, const Frustum& f, const Method& m) {
  Brute brute;
  brute.build(f.points);
  std::vector<Hit> a(kK), b(kK), ra, rb;
  for (std::size_t i = 0; i < std::min<std::size_t>(f.queries.size(), 100); ++i) {
    const Vec2& q = f.queries[i];
    const Hit x = m.nearest(q), y = brute.nearest(q);
    const std::size_t na = m.knn(q, a), nb = brute.knn(q, b);
    bool ok = x.sq_dist == y.sq_dist && na == nb && a[na - 1].sq_dist == b[nb - 1].sq_dist &&
              m.radius(q, f.sq_radius, ra) == brute.radius(q, f.sq_radius, rb);
    if (Method::kExactTies)
      ok = ok && x == y && std::equal(a.begin(), a.begin() + long(na), b.begin()) && ra == rb;
    if (!ok) {
      state.SkipWithError("result differs from brute force");
      return false;
    }
  }
  return true;
}

void finish(benchmark::State& state, const Frustum& f) {
  state.SetItemsProcessed(std::int64_t(state.iterations()) * std::int64_t(f.queries.size()));
}

// Times build + query(m, q, f) for every query of the frustum, after checking m against brute
// force.
template <class Method, class Query>
void time_frustum(benchmark::State& state, Query&& query) {
  const Frustum& f = frustum(state);
  Method m;
  m.build(f.points);
  if (!agrees_with_brute(state, f, m)) return;
  for (auto _ : state) {
    m.build(f.points);
    std::uint64_t sum = 0;
    for (const Vec2& q : f.queries) sum += query(m, q, f);
    benchmark::DoNotOptimize(sum);
  }
  finish(state, f);
}

template <class Method>
void BM_Nearest(benchmark::State& state) {
  time_frustum<Method>(
      state, [](const Method& m, const Vec2& q, const Frustum&) { return m.nearest(q).index; });
}

template <class Method>
void BM_Knn(benchmark::State& state) {
  std::vector<Hit> out(kK);
  time_frustum<Method>(state, [&out](const Method& m, const Vec2& q, const Frustum&) {
    return m.knn(q, out) + out[0].index;
  });
}

template <class Method>
void BM_Radius(benchmark::State& state) {
  std::vector<Hit> out;
  out.reserve(std::size_t(state.range(0)));
  time_frustum<Method>(state, [&out](const Method& m, const Vec2& q, const Frustum& f) {
    return m.radius(q, f.sq_radius, out);
  });
}

template <class Method>
void BM_Build(benchmark::State& state) {
  const Frustum& f = frustum(state);
  Method m;
  m.build(f.points);
  for (auto _ : state) {
    m.build(f.points);
    benchmark::ClobberMemory();
  }
  state.SetItemsProcessed(std::int64_t(state.iterations()) * std::int64_t(f.points.size()));
}

// One sweep's worth of frustums: 80 masks with log-uniform sizes in [10, 5000] points
// (scan-line distribution), 50 sampled pixels each, nearest (kind 0) or k-NN (kind 1) queries.
// The generator's per-sweep index cost.
template <class Method>
void BM_Sweep(benchmark::State& state) {
  static const std::vector<Frustum> frustums = [] {
    std::mt19937 rng(2024);
    std::uniform_real_distribution<double> log_n(std::log(10.0), std::log(5000.0));
    std::vector<Frustum> fs;
    for (int i = 0; i < 80; ++i)
      fs.push_back(make_frustum(std::size_t(std::exp(log_n(rng))), 50, 0));
    return fs;
  }();
  Method m;
  std::vector<Hit> out(kK);
  std::size_t points = 0;
  for (const Frustum& f : frustums) {
    m.build(f.points);
    if (!agrees_with_brute(state, f, m)) return;
    points += f.points.size();
  }
  for (auto _ : state) {
    std::uint64_t sum = 0;
    for (const Frustum& f : frustums) {
      m.build(f.points);
      for (const Vec2& q : f.queries)
        sum += state.range(0) == 0 ? m.nearest(q).index : m.knn(q, out);
    }
    benchmark::DoNotOptimize(sum);
  }
  state.counters["points"] = double(points);
  state.SetItemsProcessed(std::int64_t(state.iterations()) * 80 * 50);
}

// Cell-size study: the grid at an explicit cell size of sqrt(box area * ppc / n), ppc = the
// fourth argument / 10 points per cell, answering q nearest (kind 0) or k-NN (kind 1) queries.
void BM_GridCellSize(benchmark::State& state) {
  const Frustum& f = frustum(state);
  float u_min = 1e30f, u_max = -1e30f, v_min = 1e30f, v_max = -1e30f;
  for (const Vec2& p : f.points) {
    u_min = std::min(u_min, p.x()), u_max = std::max(u_max, p.x());
    v_min = std::min(v_min, p.y()), v_max = std::max(v_max, p.y());
  }
  const double ppc = double(state.range(3)) / 10;
  const auto cell = float(
      std::sqrt(double(u_max - u_min) * double(v_max - v_min) * ppc / double(f.points.size())));
  mvp::ImageGrid<float> grid;
  std::vector<Hit> out(kK);
  for (auto _ : state) {
    grid.build(f.points, cell);
    std::uint64_t sum = 0;
    for (const Vec2& q : f.queries)
      sum += state.range(4) == 0 ? grid.nearest(q)->index : grid.knn(q, kK, out);
    benchmark::DoNotOptimize(sum);
  }
  finish(state, f);
}

// ---- Registration. ----------------------------------------------------------------------

constexpr std::int64_t kSizes[] = {10, 100, 1000, 10000, 100000};
constexpr std::int64_t kQueries[] = {50, 1000, 10000};

// All (n, q, dist) for dist in [0, num_dists); brute force only up to n * q = 1e8.
template <int num_dists, bool brute>
void frustum_args(benchmark::internal::Benchmark* b) {
  b->ArgNames({"n", "q", "dist"});
  for (int dist = 0; dist < num_dists; ++dist)
    for (std::int64_t n : kSizes)
      for (std::int64_t q : kQueries)
        if (!brute || n * q <= 100000000) b->Args({n, q, dist});
}

void build_args(benchmark::internal::Benchmark* b) {
  b->ArgNames({"n", "q", "dist"});
  for (int dist = 0; dist < 2; ++dist)
    for (std::int64_t n : kSizes) b->Args({n, 50, dist});
}

void cell_size_args(benchmark::internal::Benchmark* b) {
  b->ArgNames({"n", "q", "dist", "ppc10", "kind"});
  for (int kind = 0; kind < 2; ++kind)
    for (std::int64_t n : {100, 1000, 10000})
      for (int dist = 0; dist < 2; ++dist)
        for (std::int64_t ppc10 : {5, 10, 15, 20, 30, 50, 80})
          b->Args({n, 10000, dist, ppc10, kind});
}

}  // namespace

BENCHMARK_TEMPLATE(BM_Nearest, Grid)->Apply(frustum_args<3, false>);
BENCHMARK_TEMPLATE(BM_Nearest, Brute)->Apply(frustum_args<3, true>);
BENCHMARK_TEMPLATE(BM_Knn, Grid)->Apply(frustum_args<2, false>);
BENCHMARK_TEMPLATE(BM_Knn, Brute)->Apply(frustum_args<2, true>);
BENCHMARK_TEMPLATE(BM_Radius, Grid)->Apply(frustum_args<2, false>);
BENCHMARK_TEMPLATE(BM_Radius, Brute)->Apply(frustum_args<2, true>);
BENCHMARK_TEMPLATE(BM_Build, Grid)->Apply(build_args);
BENCHMARK_TEMPLATE(BM_Sweep, Grid)->ArgName("kind")->DenseRange(0, 1);
BENCHMARK_TEMPLATE(BM_Sweep, Brute)->ArgName("kind")->DenseRange(0, 1);
#if MVP_HAVE_NANOFLANN
BENCHMARK_TEMPLATE(BM_Nearest, Nanoflann)->Apply(frustum_args<3, false>);
BENCHMARK_TEMPLATE(BM_Knn, Nanoflann)->Apply(frustum_args<2, false>);
BENCHMARK_TEMPLATE(BM_Radius, Nanoflann)->Apply(frustum_args<2, false>);
BENCHMARK_TEMPLATE(BM_Build, Nanoflann)->Apply(build_args);
BENCHMARK_TEMPLATE(BM_Sweep, Nanoflann)->ArgName("kind")->DenseRange(0, 1);
#endif
BENCHMARK(BM_GridCellSize)->Apply(cell_size_args);

BENCHMARK_MAIN();
