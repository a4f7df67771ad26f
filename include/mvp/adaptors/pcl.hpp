#pragma once
// PointCloudAdaptor (core/cloud_adaptor.hpp) for pcl::PointCloud<PointT>, for every PCL point
// type with x, y and z (after small_gicp's pcl/pcl_point_traits.hpp). Optional: include it only
// where PCL's headers are found; nothing else in mvp needs PCL.
//
//   fields      x, y, z, then intensity if PointT has that field (PointXYZI, PointXYZINormal,
//               a registered type of the user's): 3 or 4; any other field is not carried
//   in place    x y z, when PointT stores them as three adjacent floats (every PCL type does:
//               PCL_ADD_POINT4D), one point sizeof(PointT) bytes after the other
//   copied      all fields, by as_point_cloud(cloud, buffer) (intensity is never adjacent to z:
//               PCL pads x y z to four floats), converted to float32
//
// Offsets and types come from PCL's registration (pcl::traits::offset, datatype), so the field
// names of POINT_CLOUD_REGISTER_POINT_STRUCT count, not the C++ member names. PCL's NaN points
// (is_dense == false) are passed on: the generator and the pooling skip and count them.
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>
#include <cstddef>
#include <cstring>
#include <type_traits>

#include "mvp/core/cloud_adaptor.hpp"
#include "mvp/core/point_cloud.hpp"

namespace mvp {

namespace detail {
// Field Tag of a PCL point, converted to float.
template <class PointT, class Tag>
float pcl_field(const PointT& p) {
  using T = typename pcl::traits::datatype<PointT, Tag>::type;
  static_assert(std::is_arithmetic_v<T>, "a scalar field");
  T value;
  std::memcpy(&value, reinterpret_cast<const char*>(&p) + pcl::traits::offset<PointT, Tag>::value,
              sizeof(T));
  return static_cast<float>(value);
}

template <class PointT, class Tag>
inline constexpr bool pcl_float_field =
    std::is_same_v<typename pcl::traits::datatype<PointT, Tag>::type, float>;

// x, y, z stored as three adjacent floats, and points a whole number of floats apart.
template <class PointT>
inline constexpr bool pcl_xyz_in_place =
    pcl_float_field<PointT, pcl::fields::x>&& pcl_float_field<PointT, pcl::fields::y>&&
                pcl_float_field<PointT, pcl::fields::z>&&
                    pcl::traits::offset<PointT, pcl::fields::x>::value %
            sizeof(float) ==
        0 &&
    pcl::traits::offset<PointT, pcl::fields::y>::value
        == pcl::traits::offset<PointT, pcl::fields::x>::value + sizeof(float) &&
    pcl::traits::offset<PointT, pcl::fields::z>::value
        == pcl::traits::offset<PointT, pcl::fields::x>::value + 2 * sizeof(float) &&
    sizeof(PointT) % sizeof(float) == 0;
}  // namespace detail

template <class PointT>
requires pcl::traits::has_xyz_v<PointT>
struct PointCloudAdaptor<pcl::PointCloud<PointT>> {
  using Cloud = pcl::PointCloud<PointT>;
  static constexpr bool has_intensity = pcl::traits::has_intensity_v<PointT>;
  static constexpr std::size_t num_fields = has_intensity ? 4 : 3;

  static std::size_t size(const Cloud& cloud) { return cloud.size(); }
  // x y z in place: 3 fields, sizeof(PointT) / 4 floats from one point to the next.
  static PointCloudView view(const Cloud& cloud) requires detail::pcl_xyz_in_place<PointT> {
    constexpr std::size_t stride = sizeof(PointT) / sizeof(float);
    if (cloud.empty()) return PointCloudView(nullptr, 0, 3, stride);
    const auto* x =
        reinterpret_cast<const float*>(reinterpret_cast<const char*>(cloud.points.data()) +
                                       pcl::traits::offset<PointT, pcl::fields::x>::value);
    return PointCloudView(x, cloud.size(), 3, stride);
  }
  static void copy_point(const Cloud& cloud, std::size_t i, float* row) {
    const PointT& p = cloud[i];
    row[0] = detail::pcl_field<PointT, pcl::fields::x>(p);
    row[1] = detail::pcl_field<PointT, pcl::fields::y>(p);
    row[2] = detail::pcl_field<PointT, pcl::fields::z>(p);
    if constexpr (has_intensity) row[3] = detail::pcl_field<PointT, pcl::fields::intensity>(p);
  }
};

static_assert(InPlaceCloud<pcl::PointCloud<pcl::PointXYZ>>);
static_assert(InPlaceCloud<pcl::PointCloud<pcl::PointXYZI>>);
static_assert(PointCloudAdaptor<pcl::PointCloud<pcl::PointXYZI>>::num_fields == 4);
static_assert(!AdaptedCloud<pcl::PointCloud<pcl::Normal>>);

}  // namespace mvp
