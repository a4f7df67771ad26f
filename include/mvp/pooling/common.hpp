#pragma once
// What the voxel pooling policies (mean.hpp, split.hpp, hard.hpp, dynamic.hpp) share: the
// statistics they report, the reusable workspace, the concepts they satisfy, and the sort that
// groups the points of one or two clouds by voxel.
//
// Grouping: every point of the input clouds that is inside the grid (voxel_grid.hpp) gets its
// voxel key; the (key, point index) pairs are sorted by an LSD radix sort over the grid's key
// bits only (a 12-bit and a 16-bit pass for the 28 key bits of the 1440 x 1440 x 40 CenterPoint
// grid and 128 K points or more, RadixPlan; a pass whose digit is the same for every point is
// skipped).
// The sort is stable, so inside a voxel the points stay in input order, and voxels come out in
// increasing key order, i.e. sorted by (z, y, x). There is no per-voxel container, no hash map and
// no dense grid: the workspace holds O(points) and the outputs O(occupied voxels) values, whatever
// the grid's extent. The sort leaves the sorted items and the first item of each voxel's run
// in the workspace, and the policies read point indices and keys straight from the items
// (PackedItems, WideItems); the separate index array and per-voxel keys of the public
// accessors (sorted_points(), run_keys()) are only written when a caller asks for them.
//
// Point indices: with two clouds (SplitPooling), the points of the second follow those of the
// first (global index = first.size() + j).
//
// Allocation: VoxelWorkspace and the output structs keep their storage between calls; they only
// grow (std::vector::resize never gives capacity back), so once they have seen the largest cloud
// and the largest voxel count, later calls do not allocate. VoxelWorkspace::reserve pre-sizes
// the workspace for a point count.
//
// Thread safety: grids and policies are immutable values; give each thread its own workspace
// and outputs.
#include <Eigen/Core>
#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <concepts>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <span>
#include <string_view>
#include <type_traits>
#include <utility>
#include <vector>

#include "mvp/core/compiler.hpp"
#include "mvp/core/error.hpp"
#include "mvp/core/grow.hpp"
#include "mvp/core/point_cloud.hpp"
#include "mvp/index/voxel_grid.hpp"

namespace mvp {

// Counts of one pooling call. Every input point is counted in exactly one of non_finite,
// out_of_range, rejected, or inside() = the points that reached a voxel.
struct VoxelStats {
  std::size_t num_points = 0;      // input points, all clouds
  std::size_t non_finite = 0;      // skipped: x, y or z is NaN or infinite
  std::size_t out_of_range = 0;    // skipped: finite, outside the grid's range
  std::size_t rejected = 0;        // skipped by the policy (CenterPointSplit: bad indicator)
  std::size_t num_voxels = 0;      // occupied voxels, before any max_voxels cap
  std::size_t dropped_voxels = 0;  // HardPooling: occupied voxels beyond max_voxels
  std::size_t dropped_points = 0;  // HardPooling: inside points not stored in the output
  std::size_t inside() const { return num_points - non_finite - out_of_range - rejected; }
  friend bool operator==(const VoxelStats&, const VoxelStats&) = default;
};

namespace detail {

// A (key, point index) pair for grids whose key bits and index bits do not fit one word.
struct WideItem {
  std::uint64_t key;
  std::uint32_t index;
};

struct WorkspaceBuffers {
  std::vector<std::uint64_t> items, scratch;       // packed key << index_bits | index
  std::vector<WideItem> wide_items, wide_scratch;  // the same for very large grids
  std::vector<std::uint32_t> histogram;            // radix digit counts, all passes
  std::vector<std::uint32_t> run_start;            // voxel v: sorted items [run_start[v], [v+1])
  std::vector<std::uint32_t> order;                // sorted global point indices (materialize)
  std::vector<std::uint64_t> run_key;              // voxel v's key (materialize)
  std::vector<std::uint32_t> selected;             // HardPooling: voxels kept, output order
  std::vector<std::int32_t> point_voxel;           // HardPooling first_seen: voxel of a point
  std::vector<float> sums_float;                   // averaging.hpp: sums of planar or wide rows
  std::vector<double> sums_double;
  std::size_t num_sorted = 0;  // points in order
  std::size_t num_voxels = 0;  // runs
  // Where the last sort's result is: items or scratch (packed words of index_bits index bits),
  // or wide_items or wide_scratch (wide). A buffer, not a pointer: reserve() may move it.
  // order and run_key hold the result too once materialized is true.
  bool wide = false, in_scratch = false;
  int index_bits = 1;
  bool materialized = true;

  template <class Scalar>
  std::vector<Scalar>& sums() {
    if constexpr (std::is_same_v<Scalar, float>)
      return sums_float;
    else
      return sums_double;
  }
};

struct WorkspaceAccess;

inline VoxelCoord coord_from_zyx(const std::int32_t* zyx) {
  return {zyx[2], zyx[1], zyx[0]};
}
inline void write_zyx(const VoxelCoord& c, std::int32_t* zyx) {
  zyx[0] = c.z;
  zyx[1] = c.y;
  zyx[2] = c.x;
}

template <class... V>
std::size_t capacity_bytes(const V&... v) {
  return ((v.capacity() * sizeof(typename V::value_type)) + ... + std::size_t{0});
}

// Digit layout of an LSD radix sort of n items over key_bits bits. A pass costs a read and a
// scattered write of every item; a bucket costs a counter to clear and sum. Small inputs (fewer
// than `large` items) take equal digits of at most 11 bits, whose counters stay in L1 and cost
// little to clear next to few items. Large inputs take as few passes as digits of at most 14
// bits, except the last of at most 16, allow, and the earlier digits as narrow as that pass
// count allows: the CenterPoint grid's 28 key bits as 12 + 16 (4 K and 64 K counters). The
// first pass's digit (x's low bits) spreads over all its buckets, so a narrow digit keeps their
// counters and cursor lines in cache; the last digit is the top of the key (z, then y), where
// lidar points crowd into few buckets, so a wide one costs little. Measured on 370 K points
// against 14 + 14 (with the histograms of radix_sort): the sort 6 to 16 % faster, Dynamic 2 to
// 12 %, Hard on the 18-bit PointPillars grid (2 + 16 bits) 7 to 13 %, Split 0 to 4 %
// (docs/BENCHMARKS.md).
struct RadixPlan {
  static constexpr int max_passes = 6;  // 63 key bits in 11-bit digits
  static constexpr int max_width_small = 11, max_width_large = 14, max_width_last = 16;
  static constexpr std::size_t large = std::size_t{1} << 17;  // items

  int passes = 0;
  std::array<int, max_passes> shift{};  // pass p sorts by key bits [shift[p], shift[p] + width)
  std::array<int, max_passes> width{};
  std::array<std::size_t, max_passes + 1> offset{};  // pass p's counters: [offset[p], [p + 1])

  constexpr RadixPlan(int key_bits, std::size_t n) {
    if (key_bits <= 0) return;
    if (n < large) {  // equal digits
      passes = (key_bits + max_width_small - 1) / max_width_small;
      for (int p = 0; p < passes; ++p) width[p] = key_bits / passes + (p < key_bits % passes);
    } else {  // the last digit up to 16 bits, the others as even as their pass count allows
      const int last = std::min(key_bits, max_width_last);
      const int rest = key_bits - last;  // bits of the passes before the last
      const int before = (rest + max_width_large - 1) / max_width_large;
      passes = before + 1;
      for (int p = 0; p < before; ++p) width[p] = rest / before + (p < rest % before ? 1 : 0);
      width[before] = last;
    }
    for (int p = 0; p < passes; ++p) {
      shift[p] = p == 0 ? 0 : shift[p - 1] + width[p - 1];
      offset[p + 1] = offset[p] + (std::size_t{1} << width[p]);
    }
  }
  constexpr std::size_t buckets(int p) const { return offset[p + 1] - offset[p]; }
  constexpr std::uint64_t mask(int p) const { return buckets(p) - 1; }
  // Histogram counters of the sort: one histogram per pass.
  constexpr std::size_t counters() const { return offset[passes]; }
  // The most counters any grid (at most 63 key bits) needs: 14 + 14 + 14 + 16 bits (58 key
  // bits, large inputs).
  static constexpr std::size_t max_counters() {
    std::size_t m = 0;
    for (int bits = 0; bits <= 63; ++bits)
      for (const std::size_t n : {std::size_t{0}, large})
        m = std::max(m, RadixPlan(bits, n).counters());
    return m;
  }
};

// Views of the sorted items: item k's global point index and voxel key.
struct PackedItems {
  const std::uint64_t* items;
  int index_bits;
  std::uint32_t index(std::size_t k) const {
    return static_cast<std::uint32_t>(items[k] & ((std::uint64_t{1} << index_bits) - 1));
  }
  std::uint64_t key(std::size_t k) const { return items[k] >> index_bits; }
};
struct WideItems {
  const WideItem* items;
  std::uint32_t index(std::size_t k) const { return items[k].index; }
  std::uint64_t key(std::size_t k) const { return items[k].key; }
};

// f(PackedItems) or f(WideItems) for the last sort of b.
template <class F>
decltype(auto) with_items(const WorkspaceBuffers& b, const F& f) {
  if (b.wide) return f(WideItems{(b.in_scratch ? b.wide_scratch : b.wide_items).data()});
  return f(PackedItems{(b.in_scratch ? b.scratch : b.items).data(), b.index_bits});
}

// Writes order and run_key of the last sort, once.
inline void materialize(WorkspaceBuffers& b) {
  if (b.materialized) return;
  grow(b.order, b.num_sorted);
  grow(b.run_key, b.num_voxels);
  with_items(b, [&](const auto& items) {
    for (std::size_t k = 0; k < b.num_sorted; ++k) b.order[k] = items.index(k);
    for (std::size_t v = 0; v < b.num_voxels; ++v) b.run_key[v] = items.key(b.run_start[v]);
  });
  b.materialized = true;
}

}  // namespace detail

class VoxelWorkspace {
 public:
  // Pre-sizes the workspace for clouds of up to num_points points in total, so that no later
  // call allocates in it. (Grids whose key bits and index bits together exceed 64, e.g. 2^21 x
  // 2^21 x 2^16 voxels, sort wide items in buffers that this does not size.)
  void reserve(std::size_t num_points) {
    detail::WorkspaceBuffers& b = b_;
    detail::grow(b.items, num_points);
    detail::grow(b.scratch, num_points);
    detail::grow(b.order, num_points);
    detail::grow(b.run_start, num_points + 1);
    detail::grow(b.run_key, num_points);
    detail::grow(b.selected, num_points);
    detail::grow(b.point_voxel, num_points);
    detail::grow(b.histogram, detail::RadixPlan::max_counters());
  }
  // Bytes held (capacity, not size) by the workspace.
  std::size_t capacity_bytes() const {
    const detail::WorkspaceBuffers& b = b_;
    return detail::capacity_bytes(b.items, b.scratch, b.wide_items, b.wide_scratch, b.histogram,
                                  b.order, b.run_start, b.run_key, b.selected, b.point_voxel,
                                  b.sums_float, b.sums_double);
  }
  // The last grouping: global point indices sorted by (voxel key, index), and per occupied
  // voxel v (in key order) its key and its points sorted_points()[run_starts()[v] ..
  // run_starts()[v + 1]). The first call of sorted_points() or run_keys() after a policy
  // writes them from the sort's items (O(points); the policies themselves do not need them), so
  // these const accessors are no more thread-safe than the other uses of a workspace.
  std::span<const std::uint32_t> sorted_points() const {
    detail::materialize(b_);
    return {b_.order.data(), b_.num_sorted};
  }
  std::size_t num_voxels() const { return b_.num_voxels; }
  std::span<const std::uint32_t> run_starts() const {
    return {b_.run_start.data(), b_.num_sorted == 0 ? 0 : b_.num_voxels + 1};
  }
  std::span<const std::uint64_t> run_keys() const {
    detail::materialize(b_);
    return {b_.run_key.data(), b_.num_voxels};
  }

 private:
  friend struct detail::WorkspaceAccess;
  mutable detail::WorkspaceBuffers b_;  // mutable: the accessors above materialize
};

// The per-voxel part shared by the averaging outputs (MeanVoxels, SplitVoxels): one row of
// num_channels values and one (z, y, x) coordinate per occupied voxel, in sorted key order.
template <class Scalar>
struct VoxelFeatures {
  using RowMatrix = Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

  std::size_t num_voxels = 0;
  std::size_t num_channels = 0;
  std::vector<Scalar> features;      // num_voxels x num_channels, row-major
  std::vector<std::int32_t> coords;  // num_voxels x 3, (z, y, x)

  std::span<const Scalar> feature(std::size_t v) const {
    return {features.data() + v * num_channels, num_channels};
  }
  VoxelCoord coord(std::size_t v) const { return detail::coord_from_zyx(coords.data() + 3 * v); }
  Eigen::Map<const RowMatrix> features_matrix() const {
    return {features.data(), Eigen::Index(num_voxels), Eigen::Index(num_channels)};
  }
};

// A policy that pools one cloud into its Output.
template <class P>
concept CloudPooling = requires(const P& p, const VoxelGrid<typename P::Scalar>& grid,
                                const PointCloudView& cloud, typename P::Output& out,
                                VoxelWorkspace& ws) {
  requires std::floating_point<typename P::Scalar>;
  { P::name } -> std::convertible_to<std::string_view>;
  { p.pool(grid, cloud, out, ws) } -> std::same_as<VoxelStats>;
};

// A policy that pools two clouds (real, virtual) into its Output.
template <class P>
concept TwoCloudPooling = requires(const P& p, const VoxelGrid<typename P::Scalar>& grid,
                                   const PointCloudView& cloud, typename P::Output& out,
                                   VoxelWorkspace& ws) {
  requires std::floating_point<typename P::Scalar>;
  { P::name } -> std::convertible_to<std::string_view>;
  { p.pool(grid, cloud, cloud, out, ws) } -> std::same_as<VoxelStats>;
};

namespace detail {

struct WorkspaceAccess {
  static WorkspaceBuffers& of(VoxelWorkspace& ws) { return ws.b_; }
  static const WorkspaceBuffers& of(const VoxelWorkspace& ws) { return ws.b_; }
};

// Stable LSD radix sort of the n items of a (b holds n more) by the digits of plan, where
// digit(item, shift, mask) is (key >> shift) & mask. hist holds plan.counters() counters, zero
// but for the first pass's histogram, which the caller counted while producing the items; each
// pass counts the next pass's histogram while it scatters (one read of the items fewer than
// counting all of them up front, and the counts of a 16-bit digit out of the key pass's
// cache). A pass whose digit is the same for every item is skipped. Returns the array that
// holds the result (a or b).
template <class Item, class Digit>
MVP_CLONES Item* radix_sort(Item* a, Item* b, std::size_t n, const RadixPlan& plan,
                            std::uint32_t* hist, const Digit& digit) {
  if (n < 2) return a;
  for (int p = 0; p < plan.passes; ++p) {
    std::uint32_t* const h = hist + plan.offset[p];
    const int shift = plan.shift[p];
    const std::uint64_t mask = plan.mask(p);
    const bool last = p + 1 == plan.passes;
    std::uint32_t* const next = hist + plan.offset[p + 1];
    const int next_shift = last ? 0 : plan.shift[p + 1];
    const std::uint64_t next_mask = last ? 0 : plan.mask(p + 1);
    if (h[digit(a[0], shift, mask)] == n) {  // one digit value: already in order
      if (!last)
        for (std::size_t i = 0; i < n; ++i) ++next[digit(a[i], next_shift, next_mask)];
      continue;
    }
    std::uint32_t sum = 0;
    for (std::size_t d = 0; d < plan.buckets(p); ++d) sum += std::exchange(h[d], sum);
    if (last) {
      for (std::size_t i = 0; i < n; ++i) b[h[digit(a[i], shift, mask)]++] = a[i];
    } else {
      for (std::size_t i = 0; i < n; ++i) {
        const Item item = a[i];
        b[h[digit(item, shift, mask)]++] = item;
        ++next[digit(item, next_shift, next_mask)];
      }
    }
    std::swap(a, b);
  }
  return a;
}

// The key pass of sort_points: the items of the inside, accepted points in increasing global
// index (so that the stable sort orders by (key, index)), with the first radix pass's histogram
// counted on the way (if Count: a grid of one voxel has no pass); returns their number and fills
// the skip counts of stats. Keys are computed a block at a time so that VoxelGrid::keys_of
// vectorizes, in Key = 32-bit lanes where the grid allows it.
template <bool Count, class Key, class Scalar, class Accept>
MVP_CLONES std::size_t collect_items(const VoxelGrid<Scalar>& grid,
                                     std::span<const PointCloudView> clouds, const RadixPlan& plan,
                                     int index_bits, bool packed, WorkspaceBuffers& b,
                                     std::uint32_t* hist, VoxelStats& stats, const Accept& accept) {
  constexpr std::size_t block = 256;
  constexpr Key invalid = ~Key{0};
  std::array<Scalar, block> xs, ys, zs;
  std::array<Key, block> keys;
  // Locals, not b's or stats' members: the item stores could alias those.
  std::uint64_t* items = b.items.data();
  WideItem* wide = b.wide_items.data();
  const std::uint64_t mask = plan.mask(0);
  std::size_t count = 0, non_finite = 0, out_of_range = 0, rejected = 0;
  std::uint32_t base = 0;
  for (std::size_t c = 0; c < clouds.size(); ++c) {
    const PointCloudView& cloud = clouds[c];
    const float* data = cloud.data();
    const std::size_t n = cloud.size(), ps = cloud.point_stride(), fs = cloud.field_stride();
    for (std::size_t i0 = 0; i0 < n; i0 += block) {
      const std::size_t m = std::min(block, n - i0);
      for (std::size_t j = 0; j < m; ++j) {
        const float* p = data + (i0 + j) * ps;
        xs[j] = Scalar(p[0]);
        ys[j] = Scalar(p[fs]);
        zs[j] = Scalar(p[2 * fs]);
      }
      grid.keys_of(xs.data(), ys.data(), zs.data(), m, keys.data());
      for (std::size_t j = 0; j < m; ++j) {
        if (keys[j] == invalid) {
          if (std::isfinite(xs[j]) && std::isfinite(ys[j]) && std::isfinite(zs[j]))
            ++out_of_range;
          else
            ++non_finite;
          continue;
        }
        if (!accept(c, data + (i0 + j) * ps)) {
          ++rejected;
          continue;
        }
        const std::uint64_t key = keys[j];
        const std::uint32_t index = base + static_cast<std::uint32_t>(i0 + j);
        if (packed)
          items[count++] = (key << index_bits) | index;
        else
          wide[count++] = WideItem{key, index};
        if constexpr (Count) ++hist[key & mask];
      }
    }
    base += static_cast<std::uint32_t>(n);
  }
  stats.non_finite = non_finite;
  stats.out_of_range = out_of_range;
  stats.rejected = rejected;
  return count;
}

// Fills run_start[0 .. runs] with the first item of each run of equal keys (and n at the end);
// returns runs. Branch-free: always write, advance when the key changes (n + 1 entries suffice).
template <class Items>
MVP_CLONES std::size_t find_runs(const Items& items, std::size_t n, std::uint32_t* run_start) {
  std::size_t runs = 0;
  std::uint64_t previous = ~std::uint64_t{0};  // never a key
  for (std::size_t k = 0; k < n; ++k) {
    const std::uint64_t key = items.key(k);
    run_start[runs] = static_cast<std::uint32_t>(k);
    runs += static_cast<std::size_t>(key != previous);
    previous = key;
  }
  run_start[runs] = static_cast<std::uint32_t>(n);
  return runs;
}

// Groups the points of `clouds` by voxel into ws (the sorted items and run_start; order and
// run_key on materialize) and fills the point counts of stats (everything else zero).
// accept(cloud_index, row) is asked for every inside point; a point it refuses is counted in
// stats.rejected and left out.
template <class Scalar, class Accept>
void sort_points(const VoxelGrid<Scalar>& grid, std::span<const PointCloudView> clouds,
                 VoxelWorkspace& ws, VoxelStats& stats, const Accept& accept) {
  WorkspaceBuffers& b = WorkspaceAccess::of(ws);
  std::size_t total = 0;
  for (const PointCloudView& c : clouds) total += c.size();
  if (total > std::numeric_limits<std::uint32_t>::max())
    fail("voxel pooling: ", total, " points in total exceed the 32-bit index range");
  stats = VoxelStats{};
  stats.num_points = total;
  // The previous grouping is gone from here on (also if this call throws).
  b.num_sorted = b.num_voxels = 0;
  b.materialized = true;

  const int key_bits = grid.key_bits();
  const int index_bits = std::max(1, int(std::bit_width(total)));
  const bool packed = key_bits + index_bits <= 64;
  if (packed) {
    grow(b.items, total);
    grow(b.scratch, total);
  } else {
    grow(b.wide_items, total);
    grow(b.wide_scratch, total);
  }
  const RadixPlan plan(key_bits, total);
  const std::size_t hist_size = plan.counters();
  grow(b.histogram, hist_size);
  std::uint32_t* hist = b.histogram.data();
  std::fill(hist, hist + hist_size, 0u);

  // 32-bit keys for grids of at most 31 key bits (VoxelGrid::keys_of).
  std::size_t count = 0;
  const auto collect = [&]<bool Count, class Key>() {
    count =
        collect_items<Count, Key>(grid, clouds, plan, index_bits, packed, b, hist, stats, accept);
  };
  if (plan.passes == 0)
    collect.template operator()<false, std::uint32_t>();
  else if (key_bits <= 31)
    collect.template operator()<true, std::uint32_t>();
  else
    collect.template operator()<true, std::uint64_t>();

  b.wide = !packed;
  b.index_bits = index_bits;
  if (packed) {
    b.in_scratch =
        radix_sort(b.items.data(), b.scratch.data(), count, plan, hist,
                   [index_bits](std::uint64_t item, int shift, std::uint64_t mask) {
                     return static_cast<std::size_t>((item >> (index_bits + shift)) & mask);
                   }) != b.items.data();
  } else {
    b.in_scratch = radix_sort(b.wide_items.data(), b.wide_scratch.data(), count, plan, hist,
                              [](const WideItem& item, int shift, std::uint64_t mask) {
                                return static_cast<std::size_t>((item.key >> shift) & mask);
                              }) != b.wide_items.data();
  }
  grow(b.run_start, count + 1);
  b.num_sorted = count;
  b.num_voxels =
      with_items(b, [&](const auto& items) { return find_runs(items, count, b.run_start.data()); });
  b.materialized = false;
  stats.num_voxels = b.num_voxels;
}

template <class Scalar>
void sort_points(const VoxelGrid<Scalar>& grid, std::span<const PointCloudView> clouds,
                 VoxelWorkspace& ws, VoxelStats& stats) {
  sort_points(grid, clouds, ws, stats, [](std::size_t, const float*) { return true; });
}

// Writes the (z, y, x) coordinate of `key` to zyx[0..3).
template <class Scalar>
void write_zyx(const VoxelGrid<Scalar>& grid, std::uint64_t key, std::int32_t* zyx) {
  write_zyx(grid.coord(key), zyx);
}

}  // namespace detail
}  // namespace mvp
