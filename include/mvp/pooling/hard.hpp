#pragma once
// HardPooling: the spconv/mmcv "hard voxelization" tuple that VoxelNet/PointPillars encoders
// consume:
//   voxels      [M, P, C] Scalar: up to P raw points per voxel (all C = F fields of the cloud),
//               slots past num_points[v] are zero
//   coords      [M, 3] int32, (z, y, x)
//   num_points  [M] int32, points stored in each voxel (<= P)
// with M <= max_voxels.
//
// What is kept (deterministic, for every order): inside a voxel, its first P points in input
// order. Which voxels survive max_voxels and in which order they come, by `order`:
//   sorted            (default) voxels in increasing key order, i.e. by (z, y, x); the first
//                     max_voxels of them are kept.
//   first_seen        voxels in the order their first point appears in the input; the first
//                     max_voxels of them are kept, each with its first P points. This is mmcv's
//                     hard_voxelize / mmdet3d's VoxelGenerator (a point of a new voxel past the
//                     cap is skipped, later points still fill kept voxels).
//   first_seen_det3d  as first_seen, but input points after the first one that would open
//                     voxel max_voxels + 1 are ignored altogether, kept voxels included: the
//                     `break` of det3d's / SECOND's points_to_voxel, which the reference
//                     CenterPoint/MVP PointPillars pipeline uses.
// The orders differ only in the voxel order and, when the cap is reached, in which voxels and
// points remain. Dropped points and voxels are counted (VoxelStats).
//
// Allocation: none once out and ws have seen the largest cloud. The output is O(M P C) by
// definition of the format (it is zero-filled on every call).
#include <algorithm>
#include <cstdint>
#include <limits>
#include <span>
#include <string_view>
#include <vector>

#include "mvp/core/error.hpp"
#include "mvp/core/point_cloud.hpp"
#include "mvp/index/voxel_grid.hpp"
#include "mvp/pooling/common.hpp"

namespace mvp {

enum class VoxelOrder { sorted, first_seen, first_seen_det3d };

template <class Scalar>
struct HardVoxels {
  std::size_t num_voxels = 0;            // M
  std::size_t max_points = 0;            // P
  std::size_t num_channels = 0;          // C
  std::vector<Scalar> voxels;            // M x P x C, row-major
  std::vector<std::int32_t> coords;      // M x 3, (z, y, x)
  std::vector<std::int32_t> num_points;  // M

  // Point j (< num_points[v]) of voxel v: C values.
  std::span<const Scalar> point(std::size_t v, std::size_t j) const {
    return {voxels.data() + (v * max_points + j) * num_channels, num_channels};
  }
  VoxelCoord coord(std::size_t v) const { return detail::coord_from_zyx(coords.data() + 3 * v); }
  std::size_t capacity_bytes() const { return detail::capacity_bytes(voxels, coords, num_points); }
};

template <class Scalar_>
struct HardPooling {
  using Scalar = Scalar_;
  using Output = HardVoxels<Scalar>;
  static constexpr std::string_view name = "hard";

  std::size_t max_points = 35;     // P, points per voxel (mmcv's default)
  std::size_t max_voxels = 20000;  // mmcv's default
  VoxelOrder order = VoxelOrder::sorted;

  // PointPillars on nuScenes as the reference MVP config: 20 points per pillar, 30000 pillars
  // for training (60000 for testing), det3d's first-seen order. Use it with
  // VoxelGrid<Scalar>::pointpillars_nuscenes().
  static HardPooling pointpillars_nuscenes(std::size_t max_pillars = 30000) {
    return HardPooling{20, max_pillars, VoxelOrder::first_seen_det3d};
  }

  VoxelStats pool(const VoxelGrid<Scalar>& grid, const PointCloudView& cloud, Output& out,
                  VoxelWorkspace& ws) const {
    if (max_points == 0) detail::fail("HardPooling: max_points = 0 (must be >= 1)");
    if (max_voxels == 0) detail::fail("HardPooling: max_voxels = 0 (must be >= 1)");
    VoxelStats stats;
    detail::sort_points(grid, std::span<const PointCloudView>(&cloud, 1), ws, stats);
    detail::WorkspaceBuffers& b = detail::WorkspaceAccess::of(ws);
    detail::with_items(b, [&](const auto& items) { fill(grid, cloud, items, b, out, stats); });
    return stats;
  }

 private:
  // The output of the grouping in b, whose sorted items are `items` (common.hpp).
  template <class Items>
  void fill(const VoxelGrid<Scalar>& grid, const PointCloudView& cloud, const Items& items,
            detail::WorkspaceBuffers& b, Output& out, VoxelStats& stats) const {
    const std::size_t all = b.num_voxels, m = std::min(all, max_voxels);
    const std::uint32_t* start = b.run_start.data();

    // selected[j] = the run (voxel of the sort) that becomes output voxel j.
    std::uint32_t stop = std::numeric_limits<std::uint32_t>::max();  // first ignored index
    const std::uint32_t* selected = nullptr;
    if (order != VoxelOrder::sorted) {
      // First-seen rank: mark each voxel at its first point (the smallest index of its run),
      // then read the marks in input order. O(points + voxels), no second sort.
      const std::size_t n = cloud.size();
      detail::grow(b.point_voxel, n);
      std::fill(b.point_voxel.begin(), b.point_voxel.begin() + std::ptrdiff_t(n), -1);
      for (std::size_t r = 0; r < all; ++r)
        b.point_voxel[items.index(start[r])] = static_cast<std::int32_t>(r);
      detail::grow(b.selected, all);
      std::size_t j = 0;
      for (std::size_t i = 0; i < n && j < all; ++i)
        if (b.point_voxel[i] >= 0) b.selected[j++] = static_cast<std::uint32_t>(b.point_voxel[i]);
      if (order == VoxelOrder::first_seen_det3d && all > max_voxels)
        stop = items.index(start[b.selected[max_voxels]]);
      selected = b.selected.data();
    }

    const std::size_t p_max = max_points, c = cloud.num_fields();
    out.num_voxels = m;
    out.max_points = p_max;
    out.num_channels = c;
    out.voxels.resize(m * p_max * c);
    out.coords.resize(3 * m);
    out.num_points.resize(m);
    const float* data = cloud.data();
    const std::size_t ps = cloud.point_stride(), fs = cloud.field_stride();
    std::size_t stored = 0;
    for (std::size_t v = 0; v < m; ++v) {
      const std::size_t r = selected ? selected[v] : v;
      Scalar* dst = out.voxels.data() + v * p_max * c;
      std::size_t j = 0;
      for (std::size_t k = start[r]; k < start[r + 1] && j < p_max; ++k) {
        const std::uint32_t i = items.index(k);
        if (i >= stop) break;  // indices grow along a run
        const float* p = data + std::size_t{i} * ps;
        for (std::size_t f = 0; f < c; ++f) dst[j * c + f] = Scalar(p[f * fs]);
        ++j;
      }
      std::fill(dst + j * c, dst + p_max * c, Scalar(0));
      out.num_points[v] = static_cast<std::int32_t>(j);
      stored += j;
      detail::write_zyx(grid, items.key(start[r]), out.coords.data() + 3 * v);
    }
    stats.dropped_voxels = all - m;
    stats.dropped_points = b.num_sorted - stored;
  }
};

static_assert(CloudPooling<HardPooling<float>>);
static_assert(CloudPooling<HardPooling<double>>);

}  // namespace mvp
