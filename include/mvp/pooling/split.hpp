#pragma once
// Split voxelization (the paper's Sec. 4, "split voxelization"): real and virtual points are
// averaged separately inside each voxel and the two means are concatenated, so that a few
// real returns are not drowned by many virtual points (or the reverse).
//
//   SplitPooling      two clouds: real points with F fields and virtual (or painted) points
//                     with G fields. Per voxel: mean of the F real fields || mean of the G
//                     virtual fields (F + G channels; zeros for a group with no point in the
//                     voxel), plus both counts.
//   CenterPointSplit  the reference preset: one cloud in the reference's 16-field point
//                     layout (CenterPointLayout below) in, exactly the 21 channels of CenterPoint's
//                     DynamicVoxelEncoder(virtual=True) out. Use it with
//                     VoxelGrid<Scalar>::centerpoint_nuscenes().
//
// Output order: voxels sorted by (z, y, x), as torch.unique. Non-finite or outside points are
// skipped and counted. Accumulation in Scalar; x, y, z relative to the voxel's corner
// (averaging.hpp). Allocation: none once out and ws have seen the largest input.
#include <array>
#include <cstdint>
#include <span>
#include <string_view>
#include <vector>

#include "mvp/core/error.hpp"
#include "mvp/core/point_cloud.hpp"
#include "mvp/index/voxel_grid.hpp"
#include "mvp/pooling/averaging.hpp"
#include "mvp/pooling/common.hpp"

namespace mvp {

// Channels [0, real_channels) are the real mean, [real_channels, num_channels) the virtual one.
template <class Scalar>
struct SplitVoxels : VoxelFeatures<Scalar> {
  std::size_t real_channels = 0;          // F
  std::size_t virtual_channels = 0;       // G (num_channels = F + G)
  std::vector<std::int32_t> num_real;     // num_voxels
  std::vector<std::int32_t> num_virtual;  // num_voxels

  std::size_t capacity_bytes() const {
    return detail::capacity_bytes(this->features, this->coords, num_real, num_virtual);
  }
};

namespace detail {

template <class Scalar, class Source>
void split_pool(const VoxelGrid<Scalar>& grid, const Source& src,
                const std::array<ChannelGroup, 2>& groups, SplitVoxels<Scalar>& out,
                VoxelWorkspace& ws) {
  const std::size_t m = ws.num_voxels(), c = groups[0].channels + groups[1].channels;
  out.num_voxels = m;
  out.num_channels = c;
  out.real_channels = groups[0].channels;
  out.virtual_channels = groups[1].channels;
  out.features.resize(m * c);
  out.coords.resize(3 * m);
  out.num_real.resize(m);
  out.num_virtual.resize(m);
  average_groups<2>(grid, ws, src, groups, c, out.features.data(),
                    {out.num_real.data(), out.num_virtual.data()}, out.coords.data());
}

}  // namespace detail

template <class Scalar_>
struct SplitPooling {
  using Scalar = Scalar_;
  using Output = SplitVoxels<Scalar>;
  static constexpr std::string_view name = "split";

  // Pools all fields of both clouds: real.num_fields() real channels, then
  // virtual_points.num_fields() virtual channels. Either cloud may be empty.
  VoxelStats pool(const VoxelGrid<Scalar>& grid, const PointCloudView& real,
                  const PointCloudView& virtual_points, Output& out, VoxelWorkspace& ws) const {
    const std::array<PointCloudView, 2> clouds{real, virtual_points};
    VoxelStats stats;
    detail::sort_points(grid, std::span<const PointCloudView>(clouds), ws, stats);
    const Source src{{real.data(), virtual_points.data()},
                     {real.point_stride(), virtual_points.point_stride()},
                     static_cast<std::uint32_t>(real.size())};
    detail::split_pool(grid, src,
                       {detail::ChannelGroup::of(real, 0),
                        detail::ChannelGroup::of(virtual_points, real.num_fields())},
                       out, ws);
    return stats;
  }

 private:
  struct Source {
    std::array<const float*, 2> data;
    std::array<std::size_t, 2> point_stride;
    std::uint32_t num_real;
    std::size_t group(std::uint32_t i) const { return i < num_real ? 0 : 1; }
    const float* row(std::uint32_t i) const {
      return i < num_real ? data[0] + std::size_t{i} * point_stride[0]
                          : data[1] + std::size_t{i - num_real} * point_stride[1];
    }
  };
};

// The reference's per-point layout: CenterPoint's MVP loader (det3d/datasets/pipelines/
// loading.py, read_file(virtual=True), then the sweep time column appended) stacks three kinds
// of rows, 16 float32 fields each:
//   real     x, y, z, intensity, 1 x 11 (fields 4..14, field 14 = indicator 1), time
//   painted  x, y, z, one-hot(10), score, indicator 0, time  (a real foreground point again,
//            with its 2D label instead of its intensity)
//   virtual  x, y, z, one-hot(10), score, indicator -1, time
struct CenterPointLayout {
  static constexpr std::size_t num_fields = 16;
  static constexpr std::size_t indicator = 14;  // 1 real, 0 painted, -1 virtual
  static constexpr std::size_t time = 15;       // sweep time lag, seconds
  static constexpr float real = 1.f, painted = 0.f, virtual_point = -1.f;
  // The 21 output channels: real mean [x, y, z, intensity, time] (5), then the mean over
  // painted and virtual points [x, y, z, one-hot(10), score, time, painted] (16), where
  // "painted" is 1 for a painted point and 0 for a virtual one (its mean: the painted fraction).
  static constexpr std::size_t real_channels = 5;
  static constexpr std::size_t virtual_channels = 16;
};

template <class Scalar_>
struct CenterPointSplit {
  using Scalar = Scalar_;
  using Output = SplitVoxels<Scalar>;
  static constexpr std::string_view name = "split_centerpoint";

  // `points` must have at least 16 fields (CenterPointLayout; fields beyond 16 are ignored).
  // A point whose indicator is not exactly 1, 0 or -1 is skipped and counted in rejected.
  VoxelStats pool(const VoxelGrid<Scalar>& grid, const PointCloudView& points, Output& out,
                  VoxelWorkspace& ws) const {
    using L = CenterPointLayout;
    if (points.num_fields() < L::num_fields)
      detail::fail("CenterPointSplit: points.num_fields() = ", points.num_fields(), " (need ",
                   L::num_fields, ": x, y, z, 11 features, indicator, time)");
    const std::size_t fs = points.field_stride();
    const std::size_t ind = L::indicator * fs;
    VoxelStats stats;
    detail::sort_points(grid, std::span<const PointCloudView>(&points, 1), ws, stats,
                        [ind](std::size_t, const float* p) {
                          const float k = p[ind];
                          return k == L::real || k == L::painted || k == L::virtual_point;
                        });
    // Both groups sum the whole 16-field row; the real mean takes x, y, z, intensity and time
    // of it, the virtual mean x, y, z, one-hot, score, time and the painted fraction (the
    // indicator, 0 painted or -1 virtual, plus one).
    detail::ChannelGroup real = detail::ChannelGroup::of(points, 0);
    real.width = L::num_fields;
    real.channels = L::real_channels;
    real.raw = real_fields;
    detail::ChannelGroup virt = real;
    virt.channels = L::virtual_channels;
    virt.offset = L::real_channels;
    virt.raw = virtual_fields;
    virt.count_channel = L::virtual_channels - 1;
    detail::split_pool(grid, Source{points.data(), points.point_stride(), ind}, {real, virt}, out,
                       ws);
    return stats;
  }

 private:
  static constexpr std::array<std::uint32_t, 5> real_fields{0, 1, 2, 3, 15};
  static constexpr std::array<std::uint32_t, 16> virtual_fields{0, 1, 2,  3,  4,  5,  6,  7,
                                                                8, 9, 10, 11, 12, 13, 15, 14};
  struct Source {
    const float* data;
    std::size_t point_stride;
    std::size_t indicator_offset;
    std::size_t group(std::uint32_t i) const {
      return row(i)[indicator_offset] == CenterPointLayout::real ? 0 : 1;
    }
    const float* row(std::uint32_t i) const { return data + std::size_t{i} * point_stride; }
  };
};

static_assert(TwoCloudPooling<SplitPooling<float>>);
static_assert(TwoCloudPooling<SplitPooling<double>>);
static_assert(CloudPooling<CenterPointSplit<float>>);
static_assert(CloudPooling<CenterPointSplit<double>>);

}  // namespace mvp
