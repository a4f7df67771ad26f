#pragma once
// MeanPooling: per occupied voxel, the mean of every field of the points inside it, and their
// count. The pooled channels are all F fields of the cloud (x, y, z first, then whatever the
// cloud carries: intensity, time, labels); pass a view with fewer fields to pool fewer.
//
// Output order: voxels sorted by key, i.e. by (z, y, x): the rows torch.unique(coords, dim=0)
// returns. Points outside the grid or with a non-finite x, y or z are skipped and counted;
// other fields are averaged as they are (a NaN intensity makes that voxel's intensity NaN).
// Accumulation in Scalar; x, y, z relative to the voxel's corner (see averaging.hpp).
//
// Allocation: none once out and ws have seen the largest cloud (common.hpp).
#include <array>
#include <cstdint>
#include <span>
#include <string_view>
#include <vector>

#include "mvp/core/point_cloud.hpp"
#include "mvp/index/voxel_grid.hpp"
#include "mvp/pooling/averaging.hpp"
#include "mvp/pooling/common.hpp"

namespace mvp {

template <class Scalar>
struct MeanVoxels : VoxelFeatures<Scalar> {
  std::vector<std::int32_t> num_points;  // num_voxels

  std::size_t capacity_bytes() const {
    return detail::capacity_bytes(this->features, this->coords, num_points);
  }
};

template <class Scalar_>
struct MeanPooling {
  using Scalar = Scalar_;
  using Output = MeanVoxels<Scalar>;
  static constexpr std::string_view name = "mean";

  VoxelStats pool(const VoxelGrid<Scalar>& grid, const PointCloudView& cloud, Output& out,
                  VoxelWorkspace& ws) const {
    VoxelStats stats;
    detail::sort_points(grid, std::span<const PointCloudView>(&cloud, 1), ws, stats);
    const std::size_t m = ws.num_voxels(), f = cloud.num_fields();
    out.num_voxels = m;
    out.num_channels = f;
    out.features.resize(m * f);
    out.coords.resize(3 * m);
    out.num_points.resize(m);
    detail::average_groups<1>(grid, ws, Source{cloud.data(), cloud.point_stride()},
                              {detail::ChannelGroup::of(cloud, 0)}, f, out.features.data(),
                              {out.num_points.data()}, out.coords.data());
    return stats;
  }

 private:
  struct Source {
    const float* data;
    std::size_t point_stride;
    std::size_t group(std::uint32_t) const { return 0; }
    const float* row(std::uint32_t i) const { return data + std::size_t{i} * point_stride; }
  };
};

static_assert(CloudPooling<MeanPooling<float>>);
static_assert(CloudPooling<MeanPooling<double>>);

}  // namespace mvp
