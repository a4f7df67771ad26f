#pragma once
// ImageGrid: a uniform-grid spatial hash over 2D pixel coordinates (u, v), the index behind
// every depth-completion strategy. Built once per frustum (the projected lidar points inside one
// instance mask), then queried for the nearest, the k nearest or all points within a radius of
// sampled pixels.
//
// Layout (counting sort, no per-cell containers, no hash map): square cells of side cell_size()
// pixels tile the points' bounding box, cols() x rows() of them, numbered row-major. The points
// are stored sorted by cell, stably, so within a cell the input indices ascend; cell c owns the
// sorted positions [cell_start[c], cell_start[c + 1]). Consecutive cells of one grid row are
// therefore one contiguous run of points, which is what the queries scan.
//
// Exactness: distances are squared Euclidean, computed in Scalar as du * du + dv * dv (the same
// expression a brute-force loop uses). A query visits the 3 x 3 cells around the query's cell,
// then rings of cells further out, and stops only when a lower bound on the distance to every
// unvisited cell is larger than the current k-th best (so an equally close point with a lower
// index is never missed). The bounds
// are padded by a few ulps of the coordinates, so floating-point rounding of the cell
// assignment cannot make a search stop early. Results equal brute force exactly, ordered by
// (sq_dist, index): ties, duplicated points included, go to the lowest input index.
//
// Queries may lie anywhere, inside or outside the bounding box. A non-finite query, a negative
// or NaN distance limit, or an empty grid give no result.
//
// Cell size: 0 (the default) chooses it from the point count and the bounding box so that
// there are about auto_points_per_cell points per cell; a given size is used as is, except that
// the number of cells is capped at max_cells(n) = 4 n + 64 (the size is enlarged until it
// fits), so memory is O(points) even for degenerate boxes (collinear points, a far outlier).
//
// Input points must be finite with |u|, |v| <= max_coord (1e15 px, which keeps squared
// distances finite in float); build() throws mvp::Error naming the first offending index. The
// generator filters non-finite points before projection, so this never fires on real data.
//
// Allocation: build() allocates only when the point count exceeds every earlier build's
// (capacity()); radius() appends to a caller-owned vector and so allocates only until that
// vector has enough capacity; nearest() and knn() never allocate. Thread safety: the queries
// are const and touch no shared mutable state, so any number of threads may query one grid;
// build() must not run concurrently with anything else on the same grid.
#include <algorithm>
#include <bit>
#include <cmath>
#include <concepts>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <optional>
#include <span>
#include <type_traits>
#include <vector>

#include "mvp/core/compiler.hpp"
#include "mvp/core/error.hpp"
#include "mvp/core/types.hpp"
#include "mvp/index/neighbor.hpp"
#include "mvp/index/pixel_index.hpp"

// The per-row and per-column visitors of the ring search are MVP_ALWAYS_INLINE (measured:
// 10-15% on nearest queries); GCC otherwise keeps them out of line.

namespace mvp {
namespace detail {

// (sq_dist, index) packed into one unsigned integer ordered like the result order (the bits of
// a non-negative IEEE-754 number increase with its value), so that keeping the best of a cell's
// points is one branch-free integer min per point. sq_dist must be >= +0 (not -0, not NaN).
template <class Scalar>
struct RankKey;

template <>
struct RankKey<float> {
  using Type = std::uint64_t;
  static Type make(float sq_dist, std::uint32_t index) {
    return (Type{std::bit_cast<std::uint32_t>(sq_dist)} << 32) | index;
  }
  static float sq_dist(Type key) {
    return std::bit_cast<float>(static_cast<std::uint32_t>(key >> 32));
  }
  static std::uint32_t index(Type key) { return static_cast<std::uint32_t>(key); }
};

template <>
struct RankKey<double> {
  __extension__ using Type = unsigned __int128;  // GCC and Clang; 64 + 32 bits are needed
  static Type make(double sq_dist, std::uint32_t index) {
    return (Type{std::bit_cast<std::uint64_t>(sq_dist)} << 32) | index;
  }
  static double sq_dist(Type key) {
    return std::bit_cast<double>(static_cast<std::uint64_t>(key >> 32));
  }
  static std::uint32_t index(Type key) { return static_cast<std::uint32_t>(key); }
};

}  // namespace detail

template <class Scalar>
class ImageGrid {
  static_assert(std::is_floating_point_v<Scalar>, "ImageGrid: Scalar must be float or double");

 public:
  static constexpr Scalar inf = std::numeric_limits<Scalar>::infinity();
  // Largest accepted |u| or |v| of a built point, in pixels.
  static constexpr Scalar max_coord = Scalar(1e15);
  // Mean points per cell aimed at by the automatic cell size. Measured (bench_image_grid, A/B
  // of the whole build + query loop): 1 is 15-30% faster than 2 for nearest queries and 5-10%
  // slower for 8-NN; nearest is the default depth strategy. For k-NN-heavy use, an explicit
  // cell size of about sqrt(2 * box area / n) pixels (2 points per cell) is slightly faster.
  static constexpr double auto_points_per_cell = 1.0;
  // Up to this many points the automatic grid is one cell: scanning them all is cheaper than
  // walking cells.
  static constexpr std::size_t one_cell_max = 24;
  // Most cells a grid over n points may have.
  static constexpr std::size_t max_cells(std::size_t n) {
    return std::min<std::size_t>(4 * n + 64, std::size_t{1} << 31);
  }

  // Builds over points_uv (pixels); result indices are positions in points_uv. cell_size in
  // pixels, 0 = automatic. The grid copies what it needs: points_uv may change afterwards.
  void build(std::span<const Vec2<Scalar>> points_uv, Scalar cell_size = 0) {
    build(
        points_uv.size(),
        [points_uv](std::size_t i) -> const Vec2<Scalar>& { return points_uv[i]; }, cell_size);
  }

  // Builds over num_points points whose pixel coordinates are uv_of(i), i < num_points, without
  // an intermediate array (e.g. uv_of = [&](std::size_t i) { return Vec2f(proj[ids[i]].u,
  // proj[ids[i]].v); }). uv_of is called three times per point and must return the same value
  // each time; result indices are the i.
  template <class UvOf>
  requires std::invocable<UvOf&, std::size_t>
  void build(std::size_t num_points, UvOf&& uv_of, Scalar cell_size = 0);

  std::size_t size() const { return size_; }
  bool empty() const { return size_ == 0; }
  // Points this grid can be rebuilt over without allocating.
  std::size_t capacity() const { return capacity_; }
  Scalar cell_size() const { return cell_; }
  std::size_t cols() const { return cols_; }
  std::size_t rows() const { return rows_; }

  // The nearest point with sq_dist <= max_sq_dist (pixels^2); ties to the lowest index.
  std::optional<Neighbor<Scalar>> nearest(const Vec2<Scalar>& q_uv, Scalar max_sq_dist = inf) const;

  // The min(k, size()) nearest points with sq_dist <= max_sq_dist, written to out[0, n) sorted by
  // (sq_dist, index); returns n. Throws mvp::Error if out.size() < k.
  std::size_t knn(const Vec2<Scalar>& q_uv, std::size_t k, std::span<Neighbor<Scalar>> out,
                  Scalar max_sq_dist = inf) const;

  // All points with sq_dist <= sq_radius (pixels^2), sorted by (sq_dist, index), replacing the
  // contents of out.
  void radius(const Vec2<Scalar>& q_uv, Scalar sq_radius, std::vector<Neighbor<Scalar>>& out) const;

 private:
  struct Uv {
    Scalar u, v;
  };
  static constexpr std::uint32_t no_index = std::numeric_limits<std::uint32_t>::max();
  static constexpr Scalar eps = std::numeric_limits<Scalar>::epsilon();
  static constexpr std::ptrdiff_t first_ring = 1;

  // One expression for point distances and for cell lower bounds, so that both round alike.
  static Scalar sq_norm(Scalar du, Scalar dv) { return du * du + dv * dv; }
  static bool finite(const Vec2<Scalar>& q) {
    return std::abs(q.x()) <= std::numeric_limits<Scalar>::max() &&
           std::abs(q.y()) <= std::numeric_limits<Scalar>::max();
  }

  // floor(t) clamped to [0, n): the cell along one axis of a coordinate scaled to cell units.
  // Monotone in t, which is all the queries rely on.
  static std::ptrdiff_t clamp_cell(Scalar t, std::size_t n) {
    const auto last = static_cast<std::ptrdiff_t>(n) - 1;
    if (!(t > 0)) return 0;  // also NaN
    if (!(t < Scalar(std::int64_t{1} << 62))) return last;
    return std::min(static_cast<std::ptrdiff_t>(t), last);
  }
  std::ptrdiff_t col_of(Scalar u) const { return clamp_cell((u - u0_) * inv_cell_, cols_); }
  std::ptrdiff_t row_of(Scalar v) const { return clamp_cell((v - v0_) * inv_cell_, rows_); }

  // Every point in a column >= c has u >= col_lo(c); every point in a column <= c has
  // u <= col_hi(c) (margin_ absorbs the rounding of the cell assignment). Same for rows.
  Scalar col_lo(std::ptrdiff_t c) const { return u0_ + Scalar(c) * cell_ - margin_; }
  Scalar col_hi(std::ptrdiff_t c) const { return u0_ + Scalar(c + 1) * cell_ + margin_; }
  Scalar row_lo(std::ptrdiff_t r) const { return v0_ + Scalar(r) * cell_ - margin_; }
  Scalar row_hi(std::ptrdiff_t r) const { return v0_ + Scalar(r + 1) * cell_ + margin_; }
  // Lower bounds (>= 0) of |u - q_u| over a column and of |v - q_v| over a row.
  Scalar col_gap(std::ptrdiff_t c, Scalar qu) const {
    return std::max({Scalar(0), col_lo(c) - qu, qu - col_hi(c)});
  }
  Scalar row_gap(std::ptrdiff_t r, Scalar qv) const {
    return std::max({Scalar(0), row_lo(r) - qv, qv - row_hi(r)});
  }

  std::size_t cell_begin(std::ptrdiff_t row, std::ptrdiff_t col) const {
    return cell_start_[static_cast<std::size_t>(row) * cols_ + static_cast<std::size_t>(col)];
  }

  template <class Visit, class Bound>
  void ring_search(Scalar qu, Scalar qv, Visit&& visit, Bound&& bound) const;

  std::size_t size_ = 0;
  std::size_t capacity_ = 0;
  std::size_t cols_ = 0, rows_ = 0;
  Scalar u0_ = 0, v0_ = 0;  // bounding-box minimum, pixels: the corner of cell (0, 0)
  Scalar cell_ = 1, inv_cell_ = 1;
  Scalar margin_ = 0;                      // pixels, see col_lo
  std::vector<Uv> uv_;                     // points sorted by cell, stably
  std::vector<std::uint32_t> index_;       // index_[p]: input index of uv_[p]
  std::vector<std::uint32_t> cell_of_;     // build scratch: cell of input point i
  std::vector<std::uint32_t> cell_start_;  // cells + 2 entries, see the layout above
};

template <class Scalar>
template <class UvOf>
requires std::invocable<UvOf&, std::size_t>
void ImageGrid<Scalar>::build(std::size_t num_points, UvOf&& uv_of, Scalar cell_size) {
  size_ = 0;
  cols_ = rows_ = 0;
  if (!(cell_size >= 0 && cell_size < inf))
    detail::fail("ImageGrid::build: cell_size = ", cell_size,
                 " px (must be finite and >= 0; 0 = automatic)");
  if (num_points >= no_index)
    detail::fail("ImageGrid::build: num_points = ", num_points, " exceeds the 32-bit index range");
  if (num_points == 0) return;
  const std::size_t n = num_points;

  // Pass 1: bounding box and input check. min / max pass over NaN, so NaN is looked for
  // separately; infinities and huge values show in the box.
  Scalar u_min = inf, u_max = -inf, v_min = inf, v_max = -inf;
  bool nan = false;
  for (std::size_t i = 0; i < n; ++i) {
    const auto& p = uv_of(i);
    const Scalar u = p.x(), v = p.y();
    nan |= (u != u) | (v != v);
    u_min = std::min(u_min, u);
    u_max = std::max(u_max, u);
    v_min = std::min(v_min, v);
    v_max = std::max(v_max, v);
  }
  const bool ok = !nan && u_min >= -max_coord && u_max <= max_coord && v_min >= -max_coord &&
                  v_max <= max_coord;
  if (!ok) {
    for (std::size_t i = 0; i < n; ++i) {
      const auto& p = uv_of(i);
      if (!(std::abs(p.x()) <= max_coord && std::abs(p.y()) <= max_coord))
        detail::fail("ImageGrid::build: point ", i, " = (", p.x(), ", ", p.y(),
                     ") px is not finite or exceeds |", max_coord, "|");
    }
  }

  // Cell size. The automatic one is the smallest s with (w / s + 1) (h / s + 1) <= n / ppc
  // cells, i.e. x = 1 / s solving w h x^2 + (w + h) x + 1 = cells (stable root form), which
  // also handles collinear boxes (w h = 0). Cells are never smaller than a few ulps of the
  // coordinates: finer cells could not separate points anyway.
  const double w = double(u_max) - double(u_min), h = double(v_max) - double(v_min);
  const auto size_for_cells = [w, h](double cells) {
    const double c = cells - 1;
    if (!(c > 0) || w + h == 0) return std::max(w, h) + 1;  // one cell
    return ((w + h) + std::sqrt((w + h) * (w + h) + 4 * w * h * c)) / (2 * c);
  };
  const double cap = double(max_cells(n));
  const Scalar coord_mag =
      std::max({std::abs(u_min), std::abs(u_max), std::abs(v_min), std::abs(v_max), Scalar(1)});
  const Scalar min_cell = 4 * eps * coord_mag;
  const double auto_cells = n <= one_cell_max ? 1.0 : double(n) / auto_points_per_cell;
  double s = cell_size > 0 ? double(cell_size) : size_for_cells(auto_cells);
  Scalar t_u = 0, t_v = 0;  // bounding-box maximum in cell units
  for (bool first = true;; first = false) {
    cell_ = std::max(Scalar(s), min_cell);
    inv_cell_ = Scalar(1) / cell_;
    t_u = (u_max - u_min) * inv_cell_;
    t_v = (v_max - v_min) * inv_cell_;
    if ((std::floor(double(t_u)) + 1) * (std::floor(double(t_v)) + 1) <= cap) break;
    s = first ? std::max(s, size_for_cells(cap)) : s * 1.25;
  }
  u0_ = u_min;
  v0_ = v_min;
  cols_ = static_cast<std::size_t>(t_u) + 1;
  rows_ = static_cast<std::size_t>(t_v) + 1;
  const std::size_t num_cells = cols_ * rows_;
  margin_ = 8 * eps * (coord_mag + Scalar(std::max(cols_, rows_) + 1) * cell_);

  if (n > capacity_) {
    uv_.resize(n);
    index_.resize(n);
    cell_of_.resize(n);
    cell_start_.resize(max_cells(n) + 2);
    capacity_ = n;
  }

  // Pass 2: cell of every point and per-cell counts, kept at cell_start_[c + 2] so that the
  // prefix sum leaves cell_start_[c + 1] = first position of cell c, the scatter's cursor.
  std::fill_n(cell_start_.begin(), num_cells + 2, std::uint32_t{0});
  const Scalar u0 = u0_, v0 = v0_, inv_cell = inv_cell_;
  const std::size_t cols = cols_;
  std::uint32_t* const cell_of = cell_of_.data();
  std::uint32_t* const start = cell_start_.data();
  for (std::size_t i = 0; i < n; ++i) {
    const auto& p = uv_of(i);
    // In-box points give t in [0, t_u] (< 2^31), so the truncation is floor, needs no clamp,
    // and the signed conversion is a single instruction.
    const auto cx = static_cast<std::size_t>(static_cast<std::int64_t>((p.x() - u0) * inv_cell));
    const auto cy = static_cast<std::size_t>(static_cast<std::int64_t>((p.y() - v0) * inv_cell));
    const auto c = static_cast<std::uint32_t>(cy * cols + cx);
    cell_of[i] = c;
    ++start[c + 2];
  }
  for (std::size_t c = 2; c < num_cells + 2; ++c) start[c] += start[c - 1];

  // Pass 3: stable scatter in input order. Afterwards cell_start_[c + 1] is the end of cell c,
  // i.e. cell c owns [cell_start_[c], cell_start_[c + 1]).
  Uv* const uv = uv_.data();
  std::uint32_t* const index = index_.data();
  for (std::size_t i = 0; i < n; ++i) {
    const auto& p = uv_of(i);
    const std::uint32_t pos = start[cell_of[i] + 1]++;
    uv[pos] = Uv{p.x(), p.y()};
    index[pos] = static_cast<std::uint32_t>(i);
  }
  size_ = n;
}

// Visits the cells around the query's (clamped) cell, calling visit(begin, end) on runs of
// sorted positions: first the 3 x 3 block (rings 0 and 1) as three row runs, unconditionally,
// then ring after ring at Chebyshev distance 2, 3, ... (measured: starting with the block is
// 10-15% faster than ring 0 alone, as fewer, longer runs and fewer skip tests mispredict less
// often). bound() is the current acceptance limit (a candidate needs sq_dist <= bound()); it
// only decreases. A row run or side column of a later ring whose lower bound exceeds it is
// skipped, and the search ends when the lower bound of every unvisited cell does, or when the
// grid is exhausted. A one-cell grid is scanned directly.
template <class Scalar>
template <class Visit, class Bound>
void ImageGrid<Scalar>::ring_search(Scalar qu, Scalar qv, Visit&& visit, Bound&& bound) const {
  using I = std::ptrdiff_t;
  const I cols = static_cast<I>(cols_), rows = static_cast<I>(rows_);
  if (cols == 1 && rows == 1) return visit(std::size_t{0}, size_);  // small sets: scan all
  const I qx = col_of(qu), qy = row_of(qv);
  const auto visit_row = [&](I y, I x_lo, I x_hi) MVP_ALWAYS_INLINE {
    const Scalar gy = row_gap(y, qv);
    if (gy * gy > bound()) return;
    visit(cell_begin(y, x_lo), cell_begin(y, x_hi + 1));
  };
  const auto visit_column = [&](I x, I y_lo, I y_hi) MVP_ALWAYS_INLINE {
    const Scalar gx = col_gap(x, qu);
    if (gx * gx > bound()) return;
    for (I y = y_lo; y <= y_hi; ++y) {
      const Scalar gy = row_gap(y, qv);
      if (sq_norm(gx, gy) > bound()) continue;
      visit(cell_begin(y, x), cell_begin(y, x + 1));
    }
  };
  // Rings 0 to first_ring as row runs.
  {
    const I x_lo = std::max<I>(qx - first_ring, 0), x_hi = std::min<I>(qx + first_ring, cols - 1);
    const I y_hi = std::min<I>(qy + first_ring, rows - 1);
    for (I y = std::max<I>(qy - first_ring, 0); y <= y_hi; ++y)
      visit(cell_begin(y, x_lo), cell_begin(y, x_hi + 1));
  }
  for (I r = first_ring;; ++r) {
    const I x_lo = std::max<I>(qx - r, 0), x_hi = std::min<I>(qx + r, cols - 1);
    const I y_lo = std::max<I>(qy - r, 0), y_hi = std::min<I>(qy + r, rows - 1);
    // Lower bound on |u - q_u| or |v - q_v| over every cell outside the visited rectangle.
    Scalar gap = inf;
    bool more = false;
    const auto side = [&](bool exists, Scalar side_gap) {
      if (!exists) return;
      more = true;
      gap = std::min(gap, side_gap);
    };
    side(x_lo > 0, qu - col_hi(x_lo - 1));
    side(x_hi < cols - 1, col_lo(x_hi + 1) - qu);
    side(y_lo > 0, qv - row_hi(y_lo - 1));
    side(y_hi < rows - 1, row_lo(y_hi + 1) - qv);
    if (!more) return;
    if (gap > 0 && gap * gap > bound()) return;
    // Ring r + 1: top and bottom rows as one contiguous run each, then the side columns.
    const I next = r + 1;
    const I xn_lo = std::max<I>(qx - next, 0), xn_hi = std::min<I>(qx + next, cols - 1);
    if (qy - next >= 0) visit_row(qy - next, xn_lo, xn_hi);
    if (qy + next < rows) visit_row(qy + next, xn_lo, xn_hi);
    const I y0 = std::max<I>(qy - next + 1, 0), y1 = std::min<I>(qy + next - 1, rows - 1);
    if (qx - next >= 0) visit_column(qx - next, y0, y1);
    if (qx + next < cols) visit_column(qx + next, y0, y1);
  }
}

template <class Scalar>
std::optional<Neighbor<Scalar>> ImageGrid<Scalar>::nearest(const Vec2<Scalar>& q_uv,
                                                           Scalar max_sq_dist) const {
  if (size_ == 0 || !finite(q_uv) || !(max_sq_dist >= 0)) return std::nullopt;
  const Scalar qu = q_uv.x(), qv = q_uv.y();
  using Key = detail::RankKey<Scalar>;
  // + 0 turns a limit of -0 into +0, whose bits order correctly.
  typename Key::Type best = Key::make(max_sq_dist + Scalar(0), no_index);
  ring_search(
      qu, qv,
      [&best, this, qu, qv](std::size_t begin, std::size_t end) {
        // A local, so that the compiler need not assume the stores alias the points.
        typename Key::Type b = best;
        for (std::size_t p = begin; p < end; ++p)
          b = std::min(b, Key::make(sq_norm(uv_[p].u - qu, uv_[p].v - qv), index_[p]));
        best = b;
      },
      [&best] { return Key::sq_dist(best); });
  if (Key::index(best) == no_index) return std::nullopt;
  return Neighbor<Scalar>{Key::index(best), Key::sq_dist(best)};
}

template <class Scalar>
std::size_t ImageGrid<Scalar>::knn(const Vec2<Scalar>& q_uv, std::size_t k,
                                   std::span<Neighbor<Scalar>> out, Scalar max_sq_dist) const {
  if (out.size() < k)
    detail::fail("ImageGrid::knn: out.size() = ", out.size(), " is smaller than k = ", k);
  k = std::min(k, size_);
  if (k == 0 || !finite(q_uv) || !(max_sq_dist >= 0)) return 0;
  const Scalar qu = q_uv.x(), qv = q_uv.y();
  Neighbor<Scalar>* best = out.data();  // sorted by (sq_dist, index)
  std::size_t count = 0;
  // The bar a candidate must beat: best[k - 1] once k are kept, before that max_sq_dist with an
  // index no point has (so sq_dist == max_sq_dist passes).
  Neighbor<Scalar> worst{no_index, max_sq_dist};
  ring_search(
      qu, qv,
      [&worst, &count, best, k, this, qu, qv](std::size_t begin, std::size_t end) {
        Neighbor<Scalar> bar = worst;
        std::size_t m = count;
        for (std::size_t p = begin; p < end; ++p) {
          const Neighbor<Scalar> cand{index_[p], sq_norm(uv_[p].u - qu, uv_[p].v - qv)};
          if (!(cand < bar)) continue;
          std::size_t j = m < k ? m++ : k - 1;
          for (; j > 0 && cand < best[j - 1]; --j) best[j] = best[j - 1];
          best[j] = cand;
          if (m == k) bar = best[k - 1];
        }
        worst = bar;
        count = m;
      },
      [&worst] { return worst.sq_dist; });
  return count;
}

template <class Scalar>
void ImageGrid<Scalar>::radius(const Vec2<Scalar>& q_uv, Scalar sq_radius,
                               std::vector<Neighbor<Scalar>>& out) const {
  out.clear();
  if (size_ == 0 || !finite(q_uv) || !(sq_radius >= 0)) return;
  const Scalar qu = q_uv.x(), qv = q_uv.y();
  // Pad the radius so that rounding of sqrt and of q -+ r cannot exclude a cell that holds a
  // point with sq_dist <= sq_radius; the per-point test below is exact.
  const Scalar r =
      std::sqrt(sq_radius) * (1 + 8 * eps) + margin_ + 8 * eps * (std::abs(qu) + std::abs(qv));
  const std::ptrdiff_t x_lo = col_of(qu - r), x_hi = col_of(qu + r);
  const std::ptrdiff_t y_lo = row_of(qv - r), y_hi = row_of(qv + r);
  for (std::ptrdiff_t y = y_lo; y <= y_hi; ++y) {
    const std::size_t end = cell_begin(y, x_hi + 1);
    for (std::size_t p = cell_begin(y, x_lo); p < end; ++p) {
      const Scalar sq_dist = sq_norm(uv_[p].u - qu, uv_[p].v - qv);
      if (sq_dist <= sq_radius) out.push_back(Neighbor<Scalar>{index_[p], sq_dist});
    }
  }
  std::sort(out.begin(), out.end());
}

using ImageGridf = ImageGrid<float>;
using ImageGridd = ImageGrid<double>;
static_assert(PixelIndex<ImageGridf, float>);
static_assert(PixelIndex<ImageGridd, double>);

}  // namespace mvp
