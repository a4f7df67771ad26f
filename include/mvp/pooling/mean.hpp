#pragma once
// MeanPooling: per occupied voxel, the mean of every field of the points inside it, and their
// count. The pooled channels are all F fields of the cloud (x, y, z first, then whatever the
// cloud carries: intensity, time, labels); pass a view with fewer fields to pool fewer.
//
// Output order: voxels sorted by key, i.e. by (z, y, x): the rows torch.unique(coords, dim=0)
// returns. Points outside the grid or with a non-finite x, y or z are skipped and counted;
// other fields are averaged as they are (a NaN intensity makes that voxel's intensity NaN).
// Accumulation in Scalar; x, y, z relative to the voxel's corner (see detail::average_groups).
//
// Allocation: none once out and ws have seen the largest cloud (common.hpp).
#include <array>
#include <cstdint>
#include <span>
#include <string_view>
#include <vector>

#include "mvp/core/point_cloud.hpp"
#include "mvp/index/voxel_grid.hpp"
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
    const auto average = [&](const auto& src) {
      detail::average_groups<1>(grid, ws, src, {f}, {0}, f, out.features.data(),
                                {out.num_points.data()});
    };
    // Interleaved rows (the usual layout) get a compile-time field stride.
    if (cloud.field_stride() == 1)
      average(Source<true>{cloud.data(), cloud.point_stride(), 1});
    else
      average(Source<false>{cloud.data(), cloud.point_stride(), cloud.field_stride()});
    const auto keys = ws.run_keys();
    for (std::size_t v = 0; v < m; ++v) detail::write_zyx(grid, keys[v], out.coords.data() + 3 * v);
    return stats;
  }

 private:
  template <bool UnitStride>
  struct Source {
    const float* data;
    std::size_t point_stride, field_stride;
    std::size_t group(std::uint32_t) const { return 0; }
    const float* row(std::uint32_t i) const { return data + std::size_t{i} * point_stride; }
    Scalar value(const float* p, std::size_t, std::size_t c) const {
      return Scalar(p[UnitStride ? c : c * field_stride]);
    }
  };
};

static_assert(CloudPooling<MeanPooling<float>>);
static_assert(CloudPooling<MeanPooling<double>>);

}  // namespace mvp
