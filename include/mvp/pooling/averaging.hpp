#pragma once
// The averaging kernel of MeanPooling, SplitPooling and CenterPointSplit: per occupied voxel of
// the last grouping (common.hpp), the mean of each channel group's fields over the voxel's
// points of that group.
//
// A group is a cloud's row layout (ChannelGroup): per point, the raw fields row[0 .. width)
// are summed (x, y, z relative to the voxel's minimum corner), then each output channel is one
// raw sum divided by the group's point count. A Source maps a global point index to its group
// and its row.
//
// Speed (docs/BENCHMARKS.md, pooling): a voxel holds 3 to 4 points on average, so the
// per-point work must be a few instructions. For rows with unit field stride and at most 16
// raw fields, the sums are FixedSums<W> (W = 4, 8 or 16, the smallest that holds the fields), a
// compile-time width whose packs (GCC/Clang vector types) stay in SIMD registers, and a row is
// read a pack at a time: in float, as whole packs with the lanes past the row's width masked
// where the cloud goes on that far (never a float past the cloud's last one), else (and in
// double) with its last fields as a partial pack, never a float past the row. Other
// layouts (planar clouds, more than 16 fields) sum field by field (DynamicSums). Both give the
// same sums, in the same order, bit for bit. The points are visited in voxel order, i.e. at
// random places of the input, so the rows 32 points ahead are prefetched.
//
// Precision: x, y, z are accumulated relative to the voxel's minimum corner (every summand is
// in [0, voxel size]), so float sums of points 50 m away keep float resolution whatever the
// count; the other fields (intensity, time, labels, scores: small magnitudes) are summed as
// they are, a relative error of at most count * epsilon.
#include <Eigen/Core>
#include <algorithm>
#include <array>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <limits>
#include <span>
#include <type_traits>
#include <vector>

#include "mvp/core/compiler.hpp"
#include "mvp/core/point_cloud.hpp"
#include "mvp/index/voxel_grid.hpp"
#include "mvp/pooling/common.hpp"

#if !defined(__GNUC__)
#error "mvp/pooling/averaging.hpp needs GCC or Clang (vector extensions, see Pack below)"
#endif

namespace mvp::detail {

// Where one channel group's points live and what becomes of their fields.
struct ChannelGroup {
  static constexpr std::size_t none = std::numeric_limits<std::size_t>::max();

  std::size_t field_stride = 1;
  std::size_t width = 3;     // raw fields summed per point: field f < width (x, y, z first)
  std::size_t channels = 3;  // output channels, at offset .. offset + channels of a row
  std::size_t offset = 0;
  // Output channel c is the mean of raw field raw[c] (raw[c] = c for c < 3); empty: c.
  std::span<const std::uint32_t> raw;
  // An output channel whose raw field is stored as value - 1 (CenterPointSplit's indicator, 0
  // or -1, for painted 1 or 0): the point count is added to its sum before the division.
  std::size_t count_channel = none;
  // The address one past the last float of the group's cloud (0: unknown). FixedSums reads a
  // row whose W floats end there or before as whole packs, past the row's own fields.
  std::uintptr_t end = 0;

  // The group of a whole cloud: all its fields, in order.
  static ChannelGroup of(const PointCloudView& cloud, std::size_t offset) {
    ChannelGroup g;
    g.field_stride = cloud.field_stride();
    g.width = g.channels = cloud.num_fields();
    g.offset = offset;
    if (cloud.size() > 0 && cloud.num_fields() > 0) {
      const std::size_t last = (cloud.size() - 1) * cloud.point_stride() +
                               (cloud.num_fields() - 1) * cloud.field_stride();
      g.end = reinterpret_cast<std::uintptr_t>(cloud.data() + last + 1);
    }
    return g;
  }
};

// 16 bytes of Scalar lanes: GCC and Clang keep such values in SIMD registers and compile their
// arithmetic to packed instructions. (GCC vectorizes neither the same loop over a std::array,
// which it sums lane by lane and spills, nor Eigen's fixed-size arrays, which it keeps in
// memory.)
template <class Scalar>
struct Pack {
  static constexpr std::size_t lanes = 16 / sizeof(Scalar);
  using Vector [[gnu::vector_size(16)]] = Scalar;
  using Bits [[gnu::vector_size(16)]] =
      std::conditional_t<sizeof(Scalar) == 4, std::int32_t, std::int64_t>;
  using Floats [[gnu::vector_size(lanes * sizeof(float))]] = float;
  // lanes floats at p (any alignment), as Scalar.
  static Vector load(const float* p) {
    Floats f;
    std::memcpy(&f, p, sizeof f);
    if constexpr (std::is_same_v<Scalar, float>)
      return f;
    else
      return __builtin_convertvector(f, Vector);
  }
  // The r floats at p (0 < r < lanes) as Scalar, the other lanes zero, built in registers (a
  // partial copy into a vector in memory would stall its load on store forwarding).
  static Vector load_first(const float* p, std::size_t r) {
    const Scalar zero(0);
    if constexpr (lanes == 4) {
      if (r == 1) return Vector{p[0], zero, zero, zero};
      if (r == 2) return Vector{p[0], p[1], zero, zero};
      return Vector{p[0], p[1], p[2], zero};
    } else {
      return Vector{Scalar(p[0]), zero};
    }
  }
  static void store(Scalar* p, Vector v) { std::memcpy(p, &v, sizeof v); }
  // v where mask is all ones, +0 where it is zero (bitwise).
  static Vector keep(Vector v, Bits mask) { return (Vector)((Bits)v & mask); }
};

// A voxel's minimum corner, subtracted from a point's x, y, z: as scalars, and as the first
// packs of a row (x, y, z, then zeros), built in registers (packs loaded from scalars just
// stored would stall on store forwarding, once per voxel).
template <class Scalar>
struct Corner {
  using Vector = typename Pack<Scalar>::Vector;
  std::array<Scalar, 3> xyz;
  std::array<Vector, 2> packs;  // the row's fields 0 .. 3 (float: packs[0] only)

  Corner(Scalar x, Scalar y, Scalar z) : xyz{x, y, z} {
    if constexpr (Pack<Scalar>::lanes == 4)
      packs = {Vector{x, y, z, Scalar(0)}, Vector{}};
    else
      packs = {Vector{x, y}, Vector{z, Scalar(0)}};
  }
};

// Writes the means of a group with raw sums s[0 .. width) over n > 0 points to out (see
// ChannelGroup).
template <class Scalar>
void write_means(const ChannelGroup& g, const Scalar* s, std::int32_t n,
                 const Corner<Scalar>& corner, Scalar* out) {
  const Scalar inv = Scalar(1) / Scalar(n);
  const auto field = [&](std::size_t c) { return g.raw.empty() ? c : std::size_t{g.raw[c]}; };
  for (std::size_t c = 0; c < 3; ++c) out[c] = corner.xyz[c] + s[c] * inv;
  for (std::size_t c = 3; c < g.channels; ++c) out[c] = s[field(c)] * inv;
  if (g.count_channel != ChannelGroup::none)
    out[g.count_channel] = (s[field(g.count_channel)] + Scalar(n)) * inv;
}

// Sums of W raw fields (W a multiple of 4, width <= W, unit field stride), held in registers.
template <class Scalar, std::size_t W>
struct FixedSums {
  using P = Pack<Scalar>;
  static constexpr std::size_t packs = W / P::lanes;
  std::array<typename P::Vector, packs> s;
  std::array<typename P::Bits, packs> mask;  // all ones in the lanes of fields below the width

  explicit FixedSums(std::size_t width) {
    for (std::size_t k = 0; k < packs; ++k)
      for (std::size_t l = 0; l < P::lanes; ++l) mask[k][l] = k * P::lanes + l < width ? -1 : 0;
  }
  void clear() {
    for (auto& x : s) x = typename P::Vector{};
  }
  MVP_ALWAYS_INLINE void add(const float* p, const ChannelGroup& g, const Corner<Scalar>& corner) {
    // Only the packs that hold x, y or z (the first, or the first two for double) subtract the
    // corner. Float: where the cloud goes on for W floats from p (every row but the last few),
    // the row is read as whole packs and the lanes past its width are masked to +0, the same
    // sums as the partial packs below with fewer branches (Split float 2 to 4 % faster, docs/
    // BENCHMARKS.md). Double keeps the partial packs: there the masked reads measured 2 to 3 %
    // slower.
    if constexpr (std::is_same_v<Scalar, float>) {
      if (reinterpret_cast<std::uintptr_t>(p) + W * sizeof(float) <= g.end) {
        for (std::size_t k = 0; k < packs; ++k) {
          const std::size_t f = k * P::lanes;
          if (f >= g.width) break;
          typename P::Vector x = P::keep(P::load(p + f), mask[k]);
          if (f < 3) x -= corner.packs[k];
          s[k] += x;
        }
        return;
      }
    }
    // Whole packs, then the row's last fields (a partial pack): never a float past the row.
    // The branches depend on the group's width only, so they are always predicted.
    for (std::size_t k = 0; k < packs; ++k) {
      const std::size_t f = k * P::lanes;
      typename P::Vector x;
      if (f + P::lanes <= g.width)
        x = P::load(p + f);
      else if (f < g.width)
        x = P::load_first(p + f, g.width - f);
      else
        break;
      if (f < 3) x -= corner.packs[k];
      s[k] += x;
    }
  }
  MVP_ALWAYS_INLINE void finish(const ChannelGroup& g, std::int32_t n, const Corner<Scalar>& corner,
                                Scalar* out) const {
    if (g.raw.empty() && g.count_channel == ChannelGroup::none) {
      const Scalar inv = Scalar(1) / Scalar(n);
      std::array<typename P::Vector, packs> m;
      for (std::size_t k = 0; k < packs; ++k)
        m[k] = k * P::lanes < 3 ? corner.packs[k] + s[k] * inv : s[k] * inv;
      write_first(m, g.channels, out);
    } else {
      alignas(16) std::array<Scalar, W> m;  // indexed at run time, so that s stays in registers
      for (std::size_t k = 0; k < packs; ++k) P::store(m.data() + k * P::lanes, s[k]);
      write_means(g, m.data(), n, corner, out);
    }
  }
  // out[0 .. count) = the first count lanes of v, count <= W (whole packs, then lane by lane:
  // GCC turns a plain copy loop into a memmove call, 13% of the time here).
  MVP_ALWAYS_INLINE static void write_first(const std::array<typename P::Vector, packs>& v,
                                            std::size_t count, Scalar* out) {
    std::size_t k = 0;
    for (; k < packs && (k + 1) * P::lanes <= count; ++k) P::store(out + k * P::lanes, v[k]);
    if (k == packs) return;
    for (std::size_t l = 0; l + 1 < P::lanes; ++l)
      if (k * P::lanes + l < count) out[k * P::lanes + l] = v[k][l];
  }
};

// Sums of any number of raw fields at any field stride, in a buffer of the workspace.
template <class Scalar>
struct DynamicSums {
  Scalar* s;
  std::size_t width;

  void clear() const { std::fill(s, s + width, Scalar(0)); }
  void add(const float* p, const ChannelGroup& g, const Corner<Scalar>& corner) const {
    for (std::size_t f = 0; f < 3; ++f) s[f] += Scalar(p[f * g.field_stride]) - corner.xyz[f];
    for (std::size_t f = 3; f < width; ++f) s[f] += Scalar(p[f * g.field_stride]);
  }
  void finish(const ChannelGroup& g, std::int32_t n, const Corner<Scalar>& corner,
              Scalar* out) const {
    write_means(g, s, n, corner, out);
  }
};

// The second group of a one-group pooling: never added to, nothing written.
template <class Scalar>
struct NoSums {
  void clear() {}
  void add(const float*, const ChannelGroup&, const Corner<Scalar>&) {}
  void finish(const ChannelGroup&, std::int32_t, const Corner<Scalar>&, Scalar*) const {}
};

// Writes a group's means (zeros when it has no point in the voxel) and its count.
template <class Scalar, class Sums>
MVP_ALWAYS_INLINE inline void finish_group(const Sums& sums, const ChannelGroup& g, std::int32_t n,
                                           const Corner<Scalar>& corner, Scalar* row,
                                           std::int32_t* count) {
  if constexpr (!std::is_same_v<Sums, NoSums<Scalar>>) {
    *count = n;
    if (n != 0)
      sums.finish(g, n, corner, row + g.offset);
    else if constexpr (requires { Sums::packs; })
      Sums::write_first({}, g.channels, row + g.offset);  // zeros, without a memset call
    else
      std::fill_n(row + g.offset, g.channels, Scalar(0));
  }
}

// The loop over voxels, for one choice of sums per group (S1 = NoSums: one group). Items: the
// sorted items (common.hpp, PackedItems or WideItems). Source: group(i) in {0, 1} and row(i)
// (the point's first float) for a global point index i. The sums and counts are locals, one
// branch per group, so that they stay in registers.
template <class Scalar, class S0, class S1, class Source, class Items>
MVP_CLONES void average_runs(const VoxelGrid<Scalar>& grid, const WorkspaceBuffers& b,
                             const Items& items, const Source& src,
                             const std::array<ChannelGroup, 2>& groups, std::size_t row_stride,
                             Scalar* features, const std::array<std::int32_t*, 2>& counts,
                             std::int32_t* coords, S0 s0, S1 s1) {
  const std::uint32_t* start = b.run_start.data();
  const std::size_t num_sorted = b.num_sorted;
  const ChannelGroup g0 = groups[0], g1 = groups[1];
  // Points are visited in voxel order, i.e. at random places of the input: fetch ahead. 32
  // points ahead: on the benchmark sweep faster than 8 and 16 (by 6 to 10 %), as fast as 48
  // and 64.
  constexpr std::size_t lookahead = 32;
  for (std::size_t v = 0; v < b.num_voxels; ++v) {
    const VoxelCoord c = grid.coord(items.key(start[v]));
    write_zyx(c, coords + 3 * v);
    const auto min = grid.voxel_min(c);
    const Corner<Scalar> corner(min.x(), min.y(), min.z());
    s0.clear();
    s1.clear();
    std::int32_t n0 = 0, n1 = 0;
    for (std::size_t k = start[v]; k < start[v + 1]; ++k) {
      if (k + lookahead < num_sorted) {
        // Both lines a row of up to 16 fields may straddle (for a shorter row the second is the
        // first or the next row's: harmless). An address, not a pointer past the cloud:
        // prefetching never faults.
        const auto ahead = reinterpret_cast<std::uintptr_t>(src.row(items.index(k + lookahead)));
        prefetch(reinterpret_cast<const void*>(ahead));
        prefetch(reinterpret_cast<const void*>(ahead + 15 * sizeof(float)));
      }
      const std::uint32_t i = items.index(k);
      const float* p = src.row(i);
      if (src.group(i) == 0) {
        ++n0;
        s0.add(p, g0, corner);
      } else {
        ++n1;
        s1.add(p, g1, corner);
      }
    }
    Scalar* row = features + v * row_stride;
    finish_group(s0, g0, n0, corner, row, counts[0] + v);
    finish_group(s1, g1, n1, corner, row, counts[1] + v);
  }
}

// Whether FixedSums can read g's rows: unit field stride, at most 16 raw fields.
inline bool fits_fixed_sums(const ChannelGroup& g) {
  return g.field_stride == 1 && g.width <= 16;
}

// Calls f(FixedSums<Scalar, W>{}) with the smallest W in {4, 8, 16} that holds g's raw fields,
// or f(DynamicSums) for a group the fixed sums cannot read, or for every group when Fixed is
// false (wide items: grids too large for packed items are rare, and DynamicSums gives the
// same sums, so they are not worth 16 more instantiations of the loop).
template <bool Fixed, class Scalar, class F>
void with_sums(const ChannelGroup& g, Scalar* buffer, const F& f) {
  if constexpr (!Fixed) {
    return f(DynamicSums<Scalar>{buffer, g.width});
  } else {
    if (!fits_fixed_sums(g)) return f(DynamicSums<Scalar>{buffer, g.width});
    if (g.width <= 4) return f(FixedSums<Scalar, 4>{g.width});
    if (g.width <= 8) return f(FixedSums<Scalar, 8>{g.width});
    return f(FixedSums<Scalar, 16>{g.width});
  }
}

// Per-voxel means of the G channel groups over the last grouping in ws (see the top of this
// file), with the voxels' (z, y, x) coordinates. G = 1 or 2.
template <std::size_t G, class Scalar, class Source>
void average_groups(const VoxelGrid<Scalar>& grid, VoxelWorkspace& ws, const Source& src,
                    const std::array<ChannelGroup, G>& groups, std::size_t row_stride,
                    Scalar* features, const std::array<std::int32_t*, G>& counts,
                    std::int32_t* coords) {
  static_assert(G == 1 || G == 2);
  WorkspaceBuffers& b = WorkspaceAccess::of(ws);
  // The buffer of DynamicSums, sized only where one is used (so that VoxelWorkspace::reserve
  // covers the common layouts).
  std::vector<Scalar>& buffer = b.sums<Scalar>();
  std::size_t total = 0;
  bool dynamic = b.wide;
  for (const ChannelGroup& g : groups) {
    total += g.width;
    dynamic = dynamic || !fits_fixed_sums(g);
  }
  if (dynamic) grow(buffer, total);
  Scalar* const sums0 = dynamic ? buffer.data() : nullptr;
  Scalar* const sums1 = dynamic ? buffer.data() + groups[0].width : nullptr;
  const std::array<ChannelGroup, 2> both{groups[0], groups[G - 1]};
  const std::array<std::int32_t*, 2> both_counts{counts[0], counts[G - 1]};
  with_items(b, [&](const auto& items) {
    constexpr bool fixed = std::is_same_v<std::decay_t<decltype(items)>, PackedItems>;
    with_sums<fixed>(groups[0], sums0, [&](auto s0) {
      if constexpr (G == 1) {
        average_runs(grid, b, items, src, both, row_stride, features, both_counts, coords, s0,
                     NoSums<Scalar>{});
      } else {
        with_sums<fixed>(groups[1], sums1, [&](auto s1) {
          average_runs(grid, b, items, src, both, row_stride, features, both_counts, coords, s0,
                       s1);
        });
      }
    });
  });
}

}  // namespace mvp::detail
