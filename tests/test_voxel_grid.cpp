// VoxelGrid: validation, dimensions, key packing and order, and the boundary rule against an
// independent per-axis oracle.
#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <optional>
#include <random>
#include <string>
#include <tuple>
#include <vector>

#include "mvp/index/voxel_grid.hpp"

namespace {

template <class S>
std::string grid_error(const mvp::Vec3<S>& lo, const mvp::Vec3<S>& hi, const mvp::Vec3<S>& size) {
  try {
    (void)mvp::VoxelGrid<S>(lo, hi, size);
  } catch (const mvp::Error& e) {
    return e.what();
  }
  return "";
}

// The documented rule, one axis at a time: inside iff lo <= p < hi (half-open) or
// lo <= p <= hi (closed), c = floor((p - lo) / size) in S, clamped to the last coordinate.
template <class S>
std::optional<std::int64_t> oracle_axis(float p_in, S lo, S hi, S size, std::int64_t dims,
                                        bool closed) {
  const S p = S(p_in);
  if (!std::isfinite(p) || p < lo) return std::nullopt;
  if (closed ? p > hi : p >= hi) return std::nullopt;
  const S q = (p - lo) / size;
  const auto c = static_cast<std::int64_t>(std::floor(q));
  return std::min(c, closed ? dims : dims - 1);
}

}  // namespace

template class mvp::VoxelGrid<float>;
template class mvp::VoxelGrid<double>;

TEST_CASE_TEMPLATE("VoxelGrid rejects bad configurations, naming the field", S, float, double) {
  using V = mvp::Vec3<S>;
  const V lo(-1, -1, -1), hi(1, 1, 1), size(S(0.5), S(0.5), S(0.5));
  CHECK(grid_error<S>(lo, hi, size).empty());
  CHECK(grid_error<S>(lo, hi, V(S(0.5), 0, S(0.5))).find("voxel_size.y") != std::string::npos);
  CHECK(grid_error<S>(lo, hi, V(S(-0.5), S(0.5), S(0.5))).find("voxel_size.x") !=
        std::string::npos);
  CHECK(grid_error<S>(lo, hi, V(S(0.5), S(0.5), std::numeric_limits<S>::quiet_NaN()))
            .find("voxel_size.z") != std::string::npos);
  CHECK(grid_error<S>(lo, V(1, -1, 1), size).find("range_max.y") != std::string::npos);
  CHECK(
      grid_error<S>(V(std::numeric_limits<S>::infinity(), -1, -1), hi, size).find("range_min.x") !=
      std::string::npos);
  CHECK(grid_error<S>(lo, hi, V(S(0.3), S(0.5), S(0.5))).find("whole number") != std::string::npos);
  // 2^22 voxels along x do not fit the 21-bit coordinate range.
  CHECK(grid_error<S>(V(0, 0, 0), V(S(4194304), 1, 1), V(1, 1, 1)).find("along x") !=
        std::string::npos);
  CHECK(grid_error<S>(V(0, 0, 0), V(S(2097152), 1, 1), V(1, 1, 1)).empty());
  // 32-bit batch keys need key_bits() <= 31: 21 + 11 bits do not fit, and the call says why.
  const mvp::VoxelGrid<S> big(V(0, 0, 0), V(S(2097152), S(2048), 1), V(1, 1, 1));
  REQUIRE(big.key_bits() == 32);
  const S x = 1, y = 1, z = S(0.5);
  std::uint32_t key = 0;
  try {
    big.template keys_of<std::uint32_t>(&x, &y, &z, 1, &key);
    FAIL("keys_of<uint32_t> accepted a 32-bit grid");
  } catch (const mvp::Error& e) {
    CHECK(std::string(e.what()).find("key_bits() = 32") != std::string::npos);
  }
}

TEST_CASE_TEMPLATE("VoxelGrid presets have the reference dimensions", S, float, double) {
  const auto cp = mvp::VoxelGrid<S>::centerpoint_nuscenes();
  CHECK(cp.dims() == std::array<std::int32_t, 3>{1440, 1440, 40});
  CHECK(cp.boundary() == mvp::Boundary::closed);
  CHECK(cp.extent() == std::array<std::int32_t, 3>{1441, 1441, 41});
  CHECK(cp.key_bits() == 11 + 11 + 6);
  const auto half = mvp::VoxelGrid<S>::centerpoint_nuscenes(mvp::Boundary::half_open);
  CHECK(half.extent() == std::array<std::int32_t, 3>{1440, 1440, 40});
  const auto pp = mvp::VoxelGrid<S>::pointpillars_nuscenes();
  CHECK(pp.dims() == std::array<std::int32_t, 3>{512, 512, 1});
  CHECK(pp.key_bits() == 9 + 9 + 0);
  // The grid stores a few numbers, not cells: its size does not depend on the extent.
  CHECK(sizeof(mvp::VoxelGrid<S>) < 256);
}

TEST_CASE("VoxelGrid keys round-trip and order like (z, y, x)") {
  const mvp::VoxelGridd grid(mvp::Vec3d(-54, -54, -5), mvp::Vec3d(54, 54, 3),
                             mvp::Vec3d(0.075, 0.075, 0.2), mvp::Boundary::closed);
  std::mt19937 rng(11);
  std::uniform_int_distribution<std::int32_t> ux(0, 1440), uz(0, 40);
  for (int t = 0; t < 2000; ++t) {
    const mvp::VoxelCoord a{ux(rng), ux(rng), uz(rng)}, b{ux(rng), ux(rng), uz(rng)};
    CHECK(grid.coord(grid.key(a)) == a);
    CHECK(grid.key(a) < (std::uint64_t{1} << grid.key_bits()));
    const bool key_less = grid.key(a) < grid.key(b);
    const bool zyx_less = std::tie(a.z, a.y, a.x) < std::tie(b.z, b.y, b.x);
    CHECK(key_less == zyx_less);
  }
  const mvp::VoxelCoord corner{1440, 1440, 40};
  CHECK(grid.coord(grid.key(corner)) == corner);
  CHECK(grid.key(corner) != mvp::VoxelGridd::invalid_key);
}

TEST_CASE_TEMPLATE("VoxelGrid boundary rule: half-open and closed, hand-checked points", S, float,
                   double) {
  using V = mvp::Vec3<S>;
  // Representable boundaries: every k * 0.25 is exact.
  const mvp::VoxelGrid<S> open(V(-2, -3, -1), V(2, 3, 1), V(S(0.25), S(0.5), S(0.25)));
  const mvp::VoxelGrid<S> closed(V(-2, -3, -1), V(2, 3, 1), V(S(0.25), S(0.5), S(0.25)),
                                 mvp::Boundary::closed);
  CHECK(open.dims() == std::array<std::int32_t, 3>{16, 12, 8});
  auto c = open.coord_of(V(-2, -3, -1));  // the minimum corner is inside
  REQUIRE(c);
  CHECK(*c == mvp::VoxelCoord{0, 0, 0});
  CHECK(!open.coord_of(V(2, 0, 0)));  // max excluded
  CHECK(!open.coord_of(V(0, 3, 0)));
  CHECK(!open.coord_of(V(0, 0, 1)));
  c = closed.coord_of(V(2, 3, 1));  // closed: max included, one past the last voxel
  REQUIRE(c);
  CHECK(*c == mvp::VoxelCoord{16, 12, 8});
  // An interior boundary belongs to the upper voxel; negative side too.
  c = open.coord_of(V(S(-0.25), S(-0.5), 0));
  REQUIRE(c);
  CHECK(*c == mvp::VoxelCoord{7, 5, 4});
  c = open.coord_of(V(S(-1.9), S(2.9), S(0.99)));
  REQUIRE(c);
  CHECK(*c == mvp::VoxelCoord{0, 11, 7});
  // Just below max: inside, in the last voxel.
  c = open.coord_of(V(std::nextafter(S(2), S(0)), 0, 0));
  REQUIRE(c);
  CHECK(c->x == 15);
  CHECK(!open.coord_of(V(std::nextafter(S(-2), S(-3)), 0, 0)));
  CHECK(!closed.coord_of(V(std::nextafter(S(2), S(3)), 0, 0)));
  const S nan = std::numeric_limits<S>::quiet_NaN(), inf = std::numeric_limits<S>::infinity();
  CHECK(!open.coord_of(V(nan, 0, 0)));
  CHECK(!open.coord_of(V(0, inf, 0)));
  CHECK(!closed.coord_of(V(0, 0, -inf)));
  CHECK(!closed.coord_of(V(0, 0, nan)));
}

TEST_CASE_TEMPLATE("VoxelGrid::key_of equals the per-axis oracle on boundary-heavy clouds", S,
                   float, double) {
  using V = mvp::Vec3<S>;
  for (const bool closed : {false, true}) {
    for (const unsigned seed : {1u, 2u, 3u}) {
      std::mt19937 rng(seed);
      // The CenterPoint voxel size (not representable) over a smaller, off-centre range.
      const V lo(S(-5.4), S(-3.0), S(-5)), hi(S(5.4), S(4.5), S(3)),
          size(S(0.075), S(0.075), S(0.2));
      const mvp::VoxelGrid<S> grid(lo, hi, size,
                                   closed ? mvp::Boundary::closed : mvp::Boundary::half_open);
      std::uniform_real_distribution<double> u(-1.1, 1.1);
      std::uniform_int_distribution<int> kind(0, 9);
      std::size_t inside = 0;
      std::vector<S> xs, ys, zs;  // every point, for the batch (vectorized) keys_of below
      std::vector<std::uint64_t> expected;
      for (int t = 0; t < 20000; ++t) {
        float p[3];
        for (int a = 0; a < 3; ++a) {
          const double l = double(lo[a]), h = double(hi[a]), s = double(size[a]);
          const int k = kind(rng);
          const double mid = 0.5 * (l + h), half = 0.5 * (h - l);
          if (k < 5) {
            p[a] = float(mid + half * u(rng));
          } else if (k < 8) {  // on a voxel boundary (as near as float gets)
            const int dims = int(std::round((h - l) / s));
            p[a] = float(l + s * std::uniform_int_distribution<int>(0, dims)(rng));
          } else if (k == 8) {
            p[a] = float(u(rng) < 0 ? lo[a] : hi[a]);  // the limits themselves
          } else {
            p[a] = std::nextafter(float(u(rng) < 0 ? lo[a] : hi[a]), u(rng) < 0 ? -1e9f : 1e9f);
          }
        }
        if (t % 97 == 0) p[t % 3] = std::numeric_limits<float>::quiet_NaN();
        if (t % 89 == 0) p[(t + 1) % 3] = -std::numeric_limits<float>::infinity();
        std::optional<std::int64_t> c[3];
        for (int a = 0; a < 3; ++a)
          c[a] = oracle_axis<S>(p[a], lo[a], hi[a], size[a], grid.dims()[std::size_t(a)], closed);
        const std::uint64_t key = grid.key_of(S(p[0]), S(p[1]), S(p[2]));
        xs.push_back(S(p[0]));
        ys.push_back(S(p[1]));
        zs.push_back(S(p[2]));
        expected.push_back(key);
        if (c[0] && c[1] && c[2]) {
          ++inside;
          REQUIRE(key != mvp::VoxelGrid<S>::invalid_key);
          const mvp::VoxelCoord got = grid.coord(key);
          CHECK(got.x == *c[0]);
          CHECK(got.y == *c[1]);
          CHECK(got.z == *c[2]);
        } else {
          CHECK(key == mvp::VoxelGrid<S>::invalid_key);
        }
      }
      CHECK(inside > 5000);  // the mix really exercises both outcomes
      CHECK(inside < 19000);
      // The batch forms, 64- and 32-bit keys (this grid has 21 key bits), give the same keys;
      // the 32-bit invalid marker is all ones too.
      REQUIRE(grid.key_bits() <= 31);
      std::vector<std::uint64_t> k64(xs.size());
      std::vector<std::uint32_t> k32(xs.size());
      grid.keys_of(xs.data(), ys.data(), zs.data(), xs.size(), k64.data());
      grid.template keys_of<std::uint32_t>(xs.data(), ys.data(), zs.data(), xs.size(), k32.data());
      CHECK(k64 == expected);
      std::size_t mismatches = 0;
      for (std::size_t j = 0; j < xs.size(); ++j)
        mismatches += expected[j] == mvp::VoxelGrid<S>::invalid_key ? k32[j] != ~std::uint32_t{0}
                                                                    : k32[j] != expected[j];
      CHECK(mismatches == 0);
    }
  }
}
