#pragma once
// DynamicPooling: the inputs of a scatter-based ("dynamic voxelization") encoder. For every
// input point, the index of its voxel (-1 when the point was skipped: non-finite or outside
// the grid); for every occupied voxel, its (z, y, x) coordinate and point count. Voxels are in
// sorted (z, y, x) order, so point_voxel and coords are exactly what
//   coords.unique(dim=0, return_inverse=True, return_counts=True)
// gives for the points' (z, y, x) rows in PyTorch (DynamicVoxelEncoder of CenterPoint,
// mmdet3d's dynamic voxelization followed by torch.unique).
//
// Allocation: none once out and ws have seen the largest cloud.
#include <algorithm>
#include <cstdint>
#include <span>
#include <string_view>
#include <vector>

#include "mvp/core/point_cloud.hpp"
#include "mvp/index/voxel_grid.hpp"
#include "mvp/pooling/common.hpp"

namespace mvp {

struct DynamicVoxels {
  std::size_t num_voxels = 0;
  std::vector<std::int32_t> point_voxel;  // one per input point: voxel index or -1
  std::vector<std::int32_t> coords;       // num_voxels x 3, (z, y, x)
  std::vector<std::int32_t> num_points;   // num_voxels

  VoxelCoord coord(std::size_t v) const { return detail::coord_from_zyx(coords.data() + 3 * v); }
  std::size_t capacity_bytes() const {
    return detail::capacity_bytes(point_voxel, coords, num_points);
  }
};

template <class Scalar_>
struct DynamicPooling {
  using Scalar = Scalar_;  // precision of the coordinate computation
  using Output = DynamicVoxels;
  static constexpr std::string_view name = "dynamic";

  VoxelStats pool(const VoxelGrid<Scalar>& grid, const PointCloudView& cloud, Output& out,
                  VoxelWorkspace& ws) const {
    VoxelStats stats;
    detail::sort_points(grid, std::span<const PointCloudView>(&cloud, 1), ws, stats);
    const detail::WorkspaceBuffers& b = detail::WorkspaceAccess::of(ws);
    const std::uint32_t* start = b.run_start.data();
    const std::size_t m = b.num_voxels;
    out.num_voxels = m;
    out.point_voxel.resize(cloud.size());
    out.coords.resize(3 * m);
    out.num_points.resize(m);
    std::fill(out.point_voxel.begin(), out.point_voxel.end(), -1);
    detail::with_items(b, [&](const auto& items) {
      for (std::size_t v = 0; v < m; ++v) {
        for (std::size_t k = start[v]; k < start[v + 1]; ++k)
          out.point_voxel[items.index(k)] = static_cast<std::int32_t>(v);
        out.num_points[v] = static_cast<std::int32_t>(start[v + 1] - start[v]);
        detail::write_zyx(grid, items.key(start[v]), out.coords.data() + 3 * v);
      }
    });
    return stats;
  }
};

static_assert(CloudPooling<DynamicPooling<float>>);
static_assert(CloudPooling<DynamicPooling<double>>);

}  // namespace mvp
