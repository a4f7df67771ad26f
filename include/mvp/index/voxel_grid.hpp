#pragma once
// VoxelGrid: a 3D uniform grid of voxels over an axis-aligned range, and the 64-bit keys that
// name its voxels. Nothing is stored per voxel: the grid is a handful of numbers, so its memory
// does not depend on its extent (a 1440 x 1440 x 40 grid costs the same as a 2 x 2 x 2 one).
//
// Frame and units: the lidar frame of the points, metres.
//
// Boundary rule, per axis a (x, y, z), computed in Scalar:
//   half_open (default)  a point is inside iff min_a <= p_a < max_a;
//   closed               iff min_a <= p_a <= max_a (the reference CenterPoint
//                        DynamicVoxelEncoder: a point exactly on max_a gets coordinate dims_a,
//                        one past the last voxel, exactly as the reference computes it).
// A point with any of x, y, z NaN or infinite is never inside. The voxel coordinate is
//   c_a = floor((p_a - min_a) / voxel_size_a),
// evaluated in Scalar with a true division (not a multiplication by the reciprocal), so that
// with Scalar = float it is bit-identical to the reference's float32 arithmetic. Where rounding
// of that expression reaches the upper end for a point that is inside (p_a < max_a but the
// quotient rounds to dims_a), c_a is clamped to the last voxel: a point inside the range always
// lands in a voxel. Points exactly on an interior voxel boundary belong to the upper voxel
// whenever the boundary is representable (e.g. voxel sizes that are powers of two).
//
// Keys: with extent e_a = dims_a (half_open) or dims_a + 1 (closed) and b_a the bits needed for
// e_a - 1 (0 for an axis of one voxel), a coordinate packs as
//   key = z << (b_x + b_y) | y << b_x | x,
// so that ordering keys is ordering coordinates lexicographically by (z, y, x): the order of
// torch.unique over (z, y, x) rows and of spconv's coordinate layout. Keys of different grids
// are not comparable. Valid range: every e_a <= 2^21 (so coordinates fit int32 and every key
// fits 63 bits); the constructor rejects larger grids. invalid_key (all ones) is never a key.
#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <concepts>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <optional>
#include <type_traits>

#include "mvp/core/error.hpp"
#include "mvp/core/types.hpp"

namespace mvp {

enum class Boundary { half_open, closed };

// Integer voxel coordinate, 0-based from the range minimum.
struct VoxelCoord {
  std::int32_t x = 0, y = 0, z = 0;
  friend bool operator==(const VoxelCoord&, const VoxelCoord&) = default;
};

template <class Scalar_>
class VoxelGrid {
 public:
  using Scalar = Scalar_;
  static_assert(std::is_floating_point_v<Scalar>);
  using Vec3 = mvp::Vec3<Scalar>;
  static constexpr std::int64_t max_extent = std::int64_t{1} << 21;
  static constexpr std::uint64_t invalid_key = ~std::uint64_t{0};

  // range_min, range_max and voxel_size in metres, per axis (x, y, z). Throws mvp::Error if a
  // value is not finite, voxel_size <= 0, range_max <= range_min, (max - min) / voxel_size is
  // not a whole number of voxels (within 1e-3 voxel), or an axis has more than 2^21 voxels.
  VoxelGrid(const Vec3& range_min, const Vec3& range_max, const Vec3& voxel_size,
            Boundary boundary = Boundary::half_open)
      : min_(range_min), max_(range_max), size_(voxel_size), boundary_(boundary) {
    static constexpr const char* axis[3] = {"x", "y", "z"};
    int shift = 0;
    for (int a = 0; a < 3; ++a) {
      const Scalar lo = min_[a], hi = max_[a], s = size_[a];
      if (!std::isfinite(lo)) detail::fail("VoxelGrid: range_min.", axis[a], " = ", lo);
      if (!std::isfinite(hi)) detail::fail("VoxelGrid: range_max.", axis[a], " = ", hi);
      if (!(std::isfinite(s) && s > 0))
        detail::fail("VoxelGrid: voxel_size.", axis[a], " = ", s, " (must be finite and > 0)");
      if (!(hi > lo))
        detail::fail("VoxelGrid: range_max.", axis[a], " = ", hi, " <= range_min.", axis[a], " = ",
                     lo);
      const double ratio = (double(hi) - double(lo)) / double(s);
      const double whole = std::round(ratio);
      if (!(std::abs(ratio - whole) <= 1e-3) || whole < 1)
        detail::fail("VoxelGrid: (range_max.", axis[a], " - range_min.", axis[a], ") / voxel_size.",
                     axis[a], " = ", ratio, " is not a whole number of voxels");
      const double extent = whole + (boundary == Boundary::closed ? 1 : 0);
      if (extent > double(max_extent))
        detail::fail("VoxelGrid: ", whole, " voxels along ", axis[a], " (at most ",
                     max_extent - (boundary == Boundary::closed ? 1 : 0), ")");
      dims_[a] = static_cast<std::int32_t>(whole);
      extent_[a] = static_cast<std::int32_t>(extent);
      bits_[a] = int(std::bit_width(static_cast<std::uint32_t>(extent_[a] - 1)));
      shift_[a] = shift;
      shift += bits_[a];
      last_[a] = Scalar(extent_[a] - 1);  // exact: extent <= 2^21
      // p < upper_ is the inside test of both rules: for closed, upper_ is the next Scalar
      // above max, so p < upper_ <=> p <= max exactly.
      upper_[a] = boundary == Boundary::closed
                      ? std::nextafter(hi, std::numeric_limits<Scalar>::infinity())
                      : hi;
    }
    key_bits_ = shift;
  }

  // The reference CenterPoint nuScenes grid (DynamicVoxelEncoder, MVP configs): range
  // [-54, -54, -5] .. [54, 54, 3] m, voxel 0.075 x 0.075 x 0.2 m, 1440 x 1440 x 40 voxels. The
  // default boundary is the reference's closed range (parity); pass half_open for the rule of
  // every other grid.
  static VoxelGrid centerpoint_nuscenes(Boundary boundary = Boundary::closed) {
    return VoxelGrid(Vec3(Scalar(-54), Scalar(-54), Scalar(-5)),
                     Vec3(Scalar(54), Scalar(54), Scalar(3)),
                     Vec3(Scalar(0.075), Scalar(0.075), Scalar(0.2)), boundary);
  }
  // The PointPillars nuScenes grid of the reference MVP configs: range [-51.2, -51.2, -5] ..
  // [51.2, 51.2, 3] m, pillars 0.2 x 0.2 x 8 m (512 x 512 x 1). Half-open, like the
  // mmcv/det3d hard voxelizer that consumes it (floor, then 0 <= c < dims).
  static VoxelGrid pointpillars_nuscenes() {
    return VoxelGrid(Vec3(Scalar(-51.2), Scalar(-51.2), Scalar(-5)),
                     Vec3(Scalar(51.2), Scalar(51.2), Scalar(3)),
                     Vec3(Scalar(0.2), Scalar(0.2), Scalar(8)), Boundary::half_open);
  }

  const Vec3& range_min() const { return min_; }
  const Vec3& range_max() const { return max_; }
  const Vec3& voxel_size() const { return size_; }
  Boundary boundary() const { return boundary_; }
  // Voxels per axis (x, y, z): the sparse tensor shape, as the reference's round(range / size).
  const std::array<std::int32_t, 3>& dims() const { return dims_; }
  // Coordinates per axis that keys can hold: dims, plus one for the closed rule.
  const std::array<std::int32_t, 3>& extent() const { return extent_; }
  // Number of significant key bits (b_x + b_y + b_z <= 63).
  int key_bits() const { return key_bits_; }

  std::uint64_t key(const VoxelCoord& c) const {
    return (std::uint64_t(std::uint32_t(c.z)) << shift_[2]) |
           (std::uint64_t(std::uint32_t(c.y)) << shift_[1]) | std::uint64_t(std::uint32_t(c.x));
  }
  VoxelCoord coord(std::uint64_t key) const {
    return {static_cast<std::int32_t>(key & mask(0)),
            static_cast<std::int32_t>((key >> shift_[1]) & mask(1)),
            static_cast<std::int32_t>(key >> shift_[2])};
  }

  // The key of the voxel holding (x, y, z), or invalid_key if the point is outside the range or
  // not finite.
  std::uint64_t key_of(Scalar x, Scalar y, Scalar z) const {
    std::uint64_t key;
    keys_of(&x, &y, &z, 1, &key);
    return key;
  }
  // keys[j] = key_of(x[j], y[j], z[j]) for j < n: the hot path of every pooling policy, written
  // branch-free so that compilers vectorize it. Key = std::uint32_t computes the same keys in
  // 32-bit lanes (twice as many per SIMD instruction; about 10 % of the pooling sort on the
  // benchmark sweep) for grids with key_bits() <= 31, where the all-ones word, ~Key{0}, still
  // never is a key and marks the invalid points; it throws for larger grids.
  template <class Key = std::uint64_t>
  requires std::same_as<Key, std::uint64_t> || std::same_as<Key, std::uint32_t>
  void keys_of(const Scalar* x, const Scalar* y, const Scalar* z, std::size_t n, Key* keys) const {
    if constexpr (std::same_as<Key, std::uint32_t>) {
      if (key_bits_ > 31)
        detail::fail("VoxelGrid::keys_of<uint32_t>: key_bits() = ", key_bits_,
                     " (32-bit keys need at most 31)");
    }
    const Scalar lo_x = min_[0], lo_y = min_[1], lo_z = min_[2];
    const Scalar up_x = upper_[0], up_y = upper_[1], up_z = upper_[2];
    const Scalar s_x = size_[0], s_y = size_[1], s_z = size_[2];
    const Scalar last_x = last_[0], last_y = last_[1], last_z = last_[2];
    const int sh_y = shift_[1], sh_z = shift_[2];
    for (std::size_t j = 0; j < n; ++j) {
      // 1 inside, 0 outside; every comparison with NaN is false. Integer masks rather than
      // bools and a select: this is the form the vectorizer accepts.
      const auto inside = Key((x[j] >= lo_x) & (x[j] < up_x)) &
                          Key((y[j] >= lo_y) & (y[j] < up_y)) & Key((z[j] >= lo_z) & (z[j] < up_z));
      const Key key = (Key(index(z[j], lo_z, s_z, last_z)) << sh_z) |
                      (Key(index(y[j], lo_y, s_y, last_y)) << sh_y) |
                      Key(index(x[j], lo_x, s_x, last_x));
      keys[j] = key | (inside - 1);  // outside: all ones, invalid_key
    }
  }
  std::optional<VoxelCoord> coord_of(const Vec3& p) const {
    const std::uint64_t k = key_of(p.x(), p.y(), p.z());
    if (k == invalid_key) return std::nullopt;
    return coord(k);
  }
  // The minimum corner of voxel c, in metres.
  Vec3 voxel_min(const VoxelCoord& c) const {
    return Vec3(min_[0] + Scalar(c.x) * size_[0], min_[1] + Scalar(c.y) * size_[1],
                min_[2] + Scalar(c.z) * size_[2]);
  }

 private:
  std::uint64_t mask(int a) const { return (std::uint64_t{1} << bits_[a]) - 1; }
  // floor((p - min) / size) clamped to [0, last] for an inside p (the quotient is >= 0 there,
  // so truncation is floor). Clamping in Scalar before the conversion also keeps the conversion
  // defined for the outside points whose result is discarded (NaN compares false and maps to 0).
  static std::uint32_t index(Scalar p, Scalar lo, Scalar size, Scalar last) {
    Scalar q = (p - lo) / size;
    q = q >= Scalar(0) ? q : Scalar(0);
    q = q <= last ? q : last;
    return static_cast<std::uint32_t>(static_cast<std::int32_t>(q));
  }

  Vec3 min_, max_, size_;
  Boundary boundary_;
  std::array<Scalar, 3> upper_{}, last_{};
  std::array<std::int32_t, 3> dims_{}, extent_{};
  std::array<int, 3> bits_{}, shift_{};
  int key_bits_ = 0;
};

using VoxelGridf = VoxelGrid<float>;
using VoxelGridd = VoxelGrid<double>;

}  // namespace mvp
