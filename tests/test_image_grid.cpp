// ImageGrid: nearest / k-nearest / within-radius results equal a brute-force oracle exactly
// (indices, squared distances, order and tie-breaking) on many kinds of point sets, and
// rebuilding over no more points than before allocates nothing.
#include <doctest/doctest.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <new>
#include <random>
#include <span>
#include <sstream>
#include <string>
#include <vector>

#include "mvp/index/image_grid.hpp"
#include "support/allocation_counter.hpp"
#include "support/brute_index.hpp"

template class mvp::ImageGrid<float>;
template class mvp::ImageGrid<double>;

namespace {

template <class S>
using Points = std::vector<mvp::Vec2<S>>;

// ---- Point sets (fixed seeds). -----------------------------------------------------------

template <class S>
Points<S> uniform_set(std::size_t n, double w, double h, unsigned seed, double u0 = 0,
                      double v0 = 0) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> du(0, w), dv(0, h);
  Points<S> p;
  for (std::size_t i = 0; i < n; ++i) p.emplace_back(S(u0 + du(rng)), S(v0 + dv(rng)));
  return p;
}

// Integer pixel coordinates in a small box: many exact duplicates and distance ties (parity
// mode stores floor(u), floor(v)).
template <class S>
Points<S> integer_set(std::size_t n, int w, int h, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_int_distribution<int> du(0, w - 1), dv(0, h - 1);
  Points<S> p;
  for (std::size_t i = 0; i < n; ++i) p.emplace_back(S(du(rng)), S(dv(rng)));
  return p;
}

// n points drawn from only `distinct` locations.
template <class S>
Points<S> duplicate_set(std::size_t n, std::size_t distinct, unsigned seed) {
  const Points<S> base = uniform_set<S>(distinct, 40, 30, seed);
  std::mt19937 rng(seed + 1);
  std::uniform_int_distribution<std::size_t> pick(0, distinct - 1);
  Points<S> p;
  for (std::size_t i = 0; i < n; ++i) p.push_back(base[pick(rng)]);
  return p;
}

template <class S>
Points<S> clustered_set(std::size_t n, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> centre(0, 800);
  std::normal_distribution<double> spread(0, 0.7);
  std::vector<std::pair<double, double>> centres;
  for (int c = 0; c < 5; ++c) centres.emplace_back(centre(rng), centre(rng) * 0.5);
  Points<S> p;
  for (std::size_t i = 0; i < n; ++i) {
    const auto& c = centres[i % centres.size()];
    p.emplace_back(S(c.first + spread(rng)), S(c.second + spread(rng)));
  }
  return p;
}

// Collinear: horizontal (kind 0), vertical (1) or diagonal (2) line.
template <class S>
Points<S> line_set(std::size_t n, int kind, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> t(0, 1000);
  Points<S> p;
  for (std::size_t i = 0; i < n; ++i) {
    const double a = t(rng);
    if (kind == 0) p.emplace_back(S(a), S(321.5));
    if (kind == 1) p.emplace_back(S(17.25), S(a));
    if (kind == 2) p.emplace_back(S(a), S(a + 3));
  }
  return p;
}

// Projected-lidar-like: scan lines 12 px apart, points ~3 px apart along each, with noise.
template <class S>
Points<S> scan_set(std::size_t n, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> noise(0, 0.4);
  std::uniform_real_distribution<double> jitter(-1.5, 1.5);
  const std::size_t per_row = std::max<std::size_t>(1, n / 6);
  Points<S> p;
  for (std::size_t i = 0; i < n; ++i) {
    const double row = double(i / per_row), col = double(i % per_row);
    p.emplace_back(S(300 + 3 * col + jitter(rng)), S(200 + 12 * row + 0.01 * col + noise(rng)));
  }
  return p;
}

// Uniform points plus one far outlier (a degenerate bounding box).
template <class S>
Points<S> outlier_set(std::size_t n, unsigned seed) {
  Points<S> p = uniform_set<S>(n, 100, 100, seed);
  p.emplace_back(S(1e6), S(-3e5));
  std::swap(p[p.size() / 2], p.back());
  return p;
}

// Queries: uniform over the box grown by half its size on each side, integer pixels inside,
// the points themselves, and a few far away.
template <class S>
Points<S> queries_for(const Points<S>& pts, unsigned seed, std::size_t n = 40) {
  double u_min = 0, u_max = 100, v_min = 0, v_max = 100;
  if (!pts.empty()) {
    u_min = v_min = std::numeric_limits<double>::infinity();
    u_max = v_max = -u_min;
    for (const auto& p : pts) {
      u_min = std::min(u_min, double(p.x()));
      u_max = std::max(u_max, double(p.x()));
      v_min = std::min(v_min, double(p.y()));
      v_max = std::max(v_max, double(p.y()));
    }
  }
  const double w = u_max - u_min + 1, h = v_max - v_min + 1;
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> du(u_min - w / 2, u_max + w / 2),
      dv(v_min - h / 2, v_max + h / 2);
  Points<S> q;
  for (std::size_t i = 0; i < n; ++i) q.emplace_back(S(du(rng)), S(dv(rng)));
  for (std::size_t i = 0; i < n / 2; ++i)
    q.emplace_back(S(std::floor(du(rng) * 0.5 + (u_min + u_max) * 0.25)),
                   S(std::floor(dv(rng) * 0.5 + (v_min + v_max) * 0.25)));
  for (std::size_t i = 0; i < std::min<std::size_t>(pts.size(), n / 4); ++i)
    q.push_back(pts[(i * 7919) % pts.size()]);
  q.emplace_back(S(u_min - 1e4), S(v_min - 3e3));
  q.emplace_back(S(u_max + 5e3), S((v_min + v_max) / 2));
  q.emplace_back(S((u_min + u_max) / 2), S(v_max + 2e4));
  return q;
}

// ---- Comparison against the oracle. -------------------------------------------------------

template <class S>
std::string describe(const char* what, const mvp::Vec2<S>& q, std::size_t k, S limit) {
  std::ostringstream os;
  os.precision(10);
  os << what << " q = (" << q.x() << ", " << q.y() << ") k = " << k << " limit = " << limit;
  return os.str();
}

struct Mismatches {
  std::size_t count = 0;
  std::string first;
  void add(const std::string& what) {
    if (count++ == 0) first = what;
  }
};

// The first k of the sorted hits with sq_dist <= limit: what nearest (k = 1), knn and radius
// must return.
template <class S>
std::span<const mvp::Neighbor<S>> prefix(const std::vector<mvp::Neighbor<S>>& sorted, std::size_t k,
                                         S limit) {
  std::size_t n = 0;
  while (n < sorted.size() && n < k && sorted[n].sq_dist <= limit) ++n;
  return {sorted.data(), n};
}

template <class S>
bool same(std::span<const mvp::Neighbor<S>> expected, const mvp::Neighbor<S>* got, std::size_t n) {
  return expected.size() == n && std::equal(expected.begin(), expected.end(), got);
}

// Checks every query kind against the brute-force index (the PixelIndex oracle of
// support/brute_index.hpp, itself checked by hand below): its every point sorted by (sq_dist,
// index) is queried once per query, and each result must be a prefix of it. Returns the
// mismatches.
template <class S>
Mismatches compare(const mvp::ImageGrid<S>& grid, const Points<S>& pts, const Points<S>& queries) {
  constexpr S inf = std::numeric_limits<S>::infinity();
  mvp::test::BruteForceIndex<S> brute;
  brute.build(pts);
  Mismatches bad;
  std::vector<mvp::Neighbor<S>> out(pts.size() + 16), radius_out, sorted;
  const std::size_t n = pts.size();
  const std::size_t ks[] = {1, 2, 3, 4, 8, 16, n, n + 3};
  for (const auto& q : queries) {
    brute.radius(q, inf, sorted);
    // Distance limits: none, +0 and -0, and the distances of a few ranks (so limits hit ties
    // exactly).
    std::vector<S> limits = {inf, S(0), -S(0), S(2.25)};
    for (std::size_t rank : {std::size_t{0}, std::size_t{3}, n / 2})
      if (rank < sorted.size()) limits.push_back(sorted[rank].sq_dist);

    for (S limit : limits) {
      const auto got = grid.nearest(q, limit);
      if (!(got ? same(prefix(sorted, 1, limit), &*got, 1) : prefix(sorted, 1, limit).empty()))
        bad.add(describe("nearest", q, 1, limit));
      for (std::size_t k : ks) {
        const std::size_t m = grid.knn(q, k, out, limit);
        if (!same(prefix(sorted, k, limit), out.data(), m)) bad.add(describe("knn", q, k, limit));
      }
    }
    for (S sq_radius : {S(0), S(1), S(6.25), S(100), S(2500), inf, limits.back()}) {
      grid.radius(q, sq_radius, radius_out);
      if (!same(prefix(sorted, sorted.size(), sq_radius), radius_out.data(), radius_out.size()))
        bad.add(describe("radius", q, 0, sq_radius));
    }
  }
  return bad;
}

template <class S>
void check_set(const char* name, const Points<S>& pts,
               std::initializer_list<S> cell_sizes = {S(0)}) {
  const Points<S> queries = queries_for(pts, static_cast<unsigned>(pts.size()) + 1);
  for (S cell : cell_sizes) {
    mvp::ImageGrid<S> grid;
    grid.build(pts, cell);
    const std::string set_name = name;
    CAPTURE(set_name);
    CAPTURE(pts.size());
    CAPTURE(cell);
    REQUIRE(grid.size() == pts.size());
    CHECK(grid.cols() * grid.rows() <= mvp::ImageGrid<S>::max_cells(pts.size()));
    const Mismatches bad = compare(grid, pts, queries);
    INFO("first mismatch: " << bad.first);
    CHECK(bad.count == 0);
  }
}

}  // namespace

TEST_CASE_TEMPLATE("the brute-force oracle gives the results worked out by hand", S, float,
                   double) {
  // Distances from (0, 0): 0 (index 3), 25 (indices 0, 1, 4: a duplicate and a tie), 2 (2).
  const Points<S> pts = {{S(3), S(4)}, {S(0), S(5)}, {S(1), S(1)}, {S(0), S(0)}, {S(3), S(4)}};
  mvp::test::BruteForceIndex<S> brute;
  brute.build(pts);
  using N = mvp::Neighbor<S>;
  const mvp::Vec2<S> origin(0, 0);
  CHECK(brute.nearest(origin, S(1e9)) == N{3, S(0)});
  CHECK(brute.nearest(mvp::Vec2<S>(3, 4), S(0)) == N{0, S(0)});  // the duplicate's lower index
  CHECK_FALSE(brute.nearest(mvp::Vec2<S>(S(0.5), S(9)), S(0.2)).has_value());
  std::vector<N> out(5);
  REQUIRE(brute.knn(origin, 4, out, S(25)) == 4);
  CHECK(std::vector<N>(out.begin(), out.begin() + 4) ==
        std::vector<N>{{3, S(0)}, {2, S(2)}, {0, S(25)}, {1, S(25)}});
  CHECK(brute.knn(origin, 5, out, S(24.9)) == 2);
  std::vector<N> all;
  brute.radius(origin, S(25), all);
  CHECK(all == std::vector<N>{{3, S(0)}, {2, S(2)}, {0, S(25)}, {1, S(25)}, {4, S(25)}});
  brute.radius(mvp::Vec2<S>(std::numeric_limits<S>::quiet_NaN(), 0), S(100), all);
  CHECK(all.empty());
  CHECK_FALSE(brute.nearest(origin, S(-1)).has_value());
}

TEST_CASE_TEMPLATE("ImageGrid equals brute force on uniform sets of many sizes", S, float, double) {
  unsigned seed = 10;
  for (std::size_t n : {0, 1, 2, 3, 5, 10, 17, 64, 100, 333, 1000, 2500}) {
    check_set<S>("uniform", uniform_set<S>(n, 300, 120, ++seed), {S(0), S(0.7), S(25)});
    check_set<S>("uniform far from the origin", uniform_set<S>(n, 3, 2, ++seed, 1e4, -5e3));
  }
}

TEST_CASE_TEMPLATE("ImageGrid equals brute force with duplicates and exact ties", S, float,
                   double) {
  unsigned seed = 100;
  for (std::size_t n : {1, 2, 7, 50, 400, 2000}) {
    check_set<S>("integer", integer_set<S>(n, 20, 15, ++seed), {S(0), S(1), S(2), S(4)});
    check_set<S>("integer wide", integer_set<S>(n, 400, 90, ++seed), {S(0), S(1)});
    check_set<S>("duplicates", duplicate_set<S>(n, 5, ++seed));
    check_set<S>("one distinct point", duplicate_set<S>(n, 1, ++seed), {S(0), S(3)});
  }
}

TEST_CASE_TEMPLATE("ImageGrid equals brute force on clustered, collinear and outlier sets", S,
                   float, double) {
  unsigned seed = 200;
  for (std::size_t n : {2, 9, 120, 1500}) {
    check_set<S>("clustered", clustered_set<S>(n, ++seed));
    check_set<S>("scan lines", scan_set<S>(n, ++seed), {S(0), S(2)});
    for (int kind = 0; kind < 3; ++kind)
      check_set<S>("collinear", line_set<S>(n, kind, ++seed), {S(0), S(1e-3)});
    check_set<S>("far outlier", outlier_set<S>(n, ++seed), {S(0), S(0.5)});
  }
}

TEST_CASE_TEMPLATE("ImageGrid is exact for ties across cell boundaries", S, float, double) {
  // Integer lattices queried at half-integers: every query is equidistant from several points,
  // and with cell sizes that are not binary fractions points land on or next to cell edges
  // after rounding. Indices run against u (and against v), so a tie is won by a point on the
  // far side of the query: a search that stopped at a rounded cell edge would return the other.
  for (double base : {0.0, 1000.0, -4096.0}) {
    for (bool reversed : {false, true}) {
      Points<S> pts;
      for (int y = 0; y < 5; ++y)
        for (int x = 0; x < 24; ++x) pts.emplace_back(S(base + x), S(base / 2 + 3 * y));
      if (reversed) std::reverse(pts.begin(), pts.end());
      Points<S> queries;
      for (int y = -2; y < 29; ++y)
        for (int x = -4; x < 51; ++x)
          queries.emplace_back(S(base + 0.5 * x), S(base / 2 + 0.5 * y));
      for (S cell : {S(0.1), S(1) / S(3), S(0.7), S(2.9), S(0)}) {
        mvp::ImageGrid<S> grid;
        grid.build(pts, cell);
        CAPTURE(base);
        CAPTURE(reversed);
        CAPTURE(cell);
        const Mismatches bad = compare(grid, pts, queries);
        INFO("first mismatch: " << bad.first);
        CHECK(bad.count == 0);
      }
    }
  }
}

TEST_CASE_TEMPLATE("ImageGrid does not stop at a cell edge that rounding moved past a point", S,
                   float, double) {
  // Search for a cell size s and a half-integer u whose computed cell c = floor(u * (1 / s))
  // has a nominal left edge c * s > u (float rounding does this about once in 10^6). Then put
  // a tie across that edge: B at u (index 0), its mirror M at u - 2 delta (index 1), the query
  // between them, for several delta. A search that trusted the nominal edge could stop once
  // M's cell is done, since B's cell looks farther than delta, and return M.
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> cell_dist(0.1, 3.0);
  int cases = 0;
  std::size_t wrong = 0;
  for (int t = 0; t < 40000 && cases < 20; ++t) {
    const S s = S(cell_dist(rng)), inv = S(1) / s;
    for (int d = 16; d < 600; ++d) {
      const S u = S(d) * S(0.5);
      const auto c = static_cast<long>(u * inv);
      if (!(S(c) * s > u)) continue;
      ++cases;
      for (S delta : {S(0.5), S(1), S(1.5), S(2), S(3), S(4)}) {
        const Points<S> pts = {{u, S(0)}, {u - 2 * delta, S(0)}, {S(0), S(0)}};
        mvp::ImageGrid<S> grid;
        grid.build(pts, s);
        const mvp::Vec2<S> q(u - delta, S(0));
        const auto got = grid.nearest(q);
        wrong += !got || got->index != 0 || got->sq_dist != delta * delta;
        wrong += compare(grid, pts, Points<S>{q}).count;
      }
    }
  }
  CAPTURE(cases);
  CHECK(wrong == 0);
  if (std::is_same_v<S, float>) CHECK(cases > 0);
}

TEST_CASE_TEMPLATE("ImageGrid caps the number of cells for degenerate boxes", S, float, double) {
  const std::size_t n = 500;
  mvp::ImageGrid<S> grid;
  for (S cell : {S(0), S(1e-6), S(1e-3), S(1)}) {
    CAPTURE(cell);
    grid.build(outlier_set<S>(n, 1), cell);
    CHECK(grid.cols() * grid.rows() <= mvp::ImageGrid<S>::max_cells(n + 1));
    grid.build(line_set<S>(n, 2, 2), cell);
    CHECK(grid.cols() * grid.rows() <= mvp::ImageGrid<S>::max_cells(n));
  }
  // The automatic size aims at auto_points_per_cell points per cell on a uniform set, and at one
  // cell for a handful of points.
  grid.build(uniform_set<S>(10000, 400, 100, 3));
  const double per_cell = 10000.0 / double(grid.cols() * grid.rows());
  CHECK(per_cell >= 0.75 * mvp::ImageGrid<S>::auto_points_per_cell);
  CHECK(per_cell <= 1.5 * mvp::ImageGrid<S>::auto_points_per_cell);
  grid.build(uniform_set<S>(mvp::ImageGrid<S>::one_cell_max, 400, 100, 3));
  CHECK(grid.cols() * grid.rows() == 1);
  grid.build(uniform_set<S>(mvp::ImageGrid<S>::one_cell_max + 1, 400, 100, 3));
  CHECK(grid.cols() * grid.rows() > 1);
  // An explicit size is used as given when it fits the cap.
  grid.build(uniform_set<S>(1000, 100, 50, 4), S(10));
  CHECK(grid.cell_size() == S(10));
  CHECK(grid.cols() == 10);
  CHECK(grid.rows() == 5);
}

TEST_CASE_TEMPLATE("ImageGrid builds from an accessor exactly as from a span", S, float, double) {
  const Points<S> pts = integer_set<S>(700, 60, 40, 5);
  std::vector<std::uint32_t> order(pts.size());
  for (std::size_t i = 0; i < order.size(); ++i)
    order[i] = static_cast<std::uint32_t>((i * 337) % pts.size());
  Points<S> gathered;
  for (std::uint32_t i : order) gathered.push_back(pts[i]);

  mvp::ImageGrid<S> from_span, from_accessor;
  from_span.build(gathered);
  from_accessor.build(order.size(), [&](std::size_t i) { return pts[order[i]]; });
  std::size_t differences = 0;
  std::vector<mvp::Neighbor<S>> a(8), b(8);
  for (const auto& q : queries_for(gathered, 6)) {
    differences += from_span.nearest(q) != from_accessor.nearest(q);
    const std::size_t na = from_span.knn(q, 8, a), nb = from_accessor.knn(q, 8, b);
    differences += na != nb || !std::equal(a.begin(), a.begin() + long(na), b.begin());
  }
  CHECK(differences == 0);
  const Mismatches bad = compare(from_accessor, gathered, queries_for(gathered, 7));
  INFO("first mismatch: " << bad.first);
  CHECK(bad.count == 0);
}

TEST_CASE_TEMPLATE("ImageGrid rebuilds and queries without allocating", S, float, double) {
  mvp::ImageGrid<S> grid;
  grid.build(uniform_set<S>(2000, 500, 200, 8));
  REQUIRE(grid.capacity() == 2000);

  // Smaller sets, other boxes, explicit tiny cells (the capped path), then queries.
  const Points<S> sets[] = {uniform_set<S>(1999, 50, 900, 9),
                            line_set<S>(1500, 0, 10),
                            integer_set<S>(700, 30, 30, 11),
                            outlier_set<S>(1000, 12),
                            Points<S>{},
                            scan_set<S>(2000, 13)};
  const S cells[] = {S(0), S(1e-4), S(0), S(0.25), S(0), S(0)};
  std::vector<mvp::Neighbor<S>> knn_out(16), radius_out;
  radius_out.reserve(2000);
  for (std::size_t s = 0; s < std::size(sets); ++s) {
    CAPTURE(s);
    const Points<S> queries = queries_for(sets[s], unsigned(20 + s));
    const std::size_t before = mvp::test::allocations();
    grid.build(sets[s], cells[s]);
    std::size_t found = 0;
    for (const auto& q : queries) {
      found += grid.nearest(q).has_value();
      found += grid.knn(q, 16, knn_out);
      grid.radius(q, S(400), radius_out);
      found += radius_out.size();
    }
    const std::size_t allocations = mvp::test::allocations() - before;
    CHECK(allocations == 0);
    CHECK(grid.capacity() == 2000);
    CHECK((found > 0) == !sets[s].empty());
    // The rebuilt grid holds nothing of the previous points.
    const Mismatches bad = compare(grid, sets[s], queries);
    INFO("first mismatch: " << bad.first);
    CHECK(bad.count == 0);
  }
}

TEST_CASE_TEMPLATE("ImageGrid rejects bad input and ignores non-finite queries", S, float, double) {
  constexpr S nan = std::numeric_limits<S>::quiet_NaN();
  constexpr S inf = std::numeric_limits<S>::infinity();
  mvp::ImageGrid<S> grid;
  const auto message_of = [&](const Points<S>& pts, S cell) -> std::string {
    try {
      grid.build(pts, cell);
    } catch (const mvp::Error& e) {
      return e.what();
    }
    return "";
  };
  Points<S> pts = uniform_set<S>(20, 10, 10, 30);
  pts[7].y() = nan;
  CHECK(message_of(pts, 0).find("point 7") != std::string::npos);
  CHECK(grid.empty());  // a failed build leaves an empty grid, not a stale one
  pts[7].y() = 1;
  pts[3].x() = -inf;
  CHECK(message_of(pts, 0).find("point 3") != std::string::npos);
  pts[3].x() = S(2e15);
  CHECK(message_of(pts, 0).find("point 3") != std::string::npos);
  pts[3].x() = 1;
  CHECK(message_of(pts, S(-1)).find("cell_size = -1") != std::string::npos);
  CHECK(message_of(pts, inf).find("cell_size") != std::string::npos);
  CHECK(message_of(pts, 0).empty());

  std::vector<mvp::Neighbor<S>> out(3);
  CHECK_THROWS_AS((void)grid.knn(mvp::Vec2<S>(1, 1), 4, out), mvp::Error);
  CHECK(grid.knn(mvp::Vec2<S>(1, 1), 3, out) == 3);

  for (const mvp::Vec2<S>& q : {mvp::Vec2<S>(nan, 1), mvp::Vec2<S>(1, inf)}) {
    CHECK_FALSE(grid.nearest(q).has_value());
    CHECK(grid.knn(q, 3, out) == 0);
    std::vector<mvp::Neighbor<S>> r = {{0, S(0)}};
    grid.radius(q, inf, r);
    CHECK(r.empty());
  }
  CHECK_FALSE(grid.nearest(mvp::Vec2<S>(1, 1), S(-1)).has_value());
  CHECK_FALSE(grid.nearest(mvp::Vec2<S>(1, 1), nan).has_value());
}
