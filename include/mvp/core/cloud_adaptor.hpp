#pragma once
// PointCloudAdaptor<T>: the customisation point through which a foreign point cloud type T (a
// PCL cloud, a std::vector<Eigen::Vector3d>, a detector's own point struct) enters mvp, after
// small_gicp's points/traits.hpp and the adaptor contract nanoflann writes above
// KDTreeSingleIndexAdaptor. The generator and the voxel pooling see only PointCloudView
// (core/point_cloud.hpp: float32 fields at fixed strides); an adaptor either shows T's storage
// in place as such a view, or writes T's points into a float buffer that the caller owns.
//
// Contract. Specialise mvp::PointCloudAdaptor for T (fully or partially) with
//
//   static constexpr std::size_t num_fields;   F >= 3: what a point of T is to mvp: x, y, z
//                                              (metres, the sensor's frame: the frame that the
//                                              cameras' cam_from_lidar maps from), then any
//                                              others in order (intensity, time, ring, ...)
//   static std::size_t size(const T& cloud);   N, the number of points
//
// and one or both of
//
//   static PointCloudView view(const T& cloud);
//       the points in place, no copy: T's x y z (and maybe more fields) are float32 at fixed
//       strides. The view may show fewer than F fields (never fewer than 3) when the others are
//       not adjacent in memory or not float32 (PCL's PointXYZI keeps intensity after a padding
//       float). It stays valid while `cloud` is alive and unchanged.
//   static void copy_point(const T& cloud, std::size_t i, float* row);
//       writes point i's F fields as float32 to row[0, F), for i < N. It may be called for the
//       points in any order; it may not throw or allocate.
//
// Both must give the same values for the fields they share (a double x is rounded to float as
// static_cast<float> does). All functions are static and safe to call concurrently on a const
// cloud. Non-finite coordinates are passed on as they are: the generator and the pooling skip
// and count them.
//
// Use: as_point_cloud(cloud) is the in-place view (T must have view()): what the generator
// needs, as it reads only x y z. as_point_cloud(cloud, buffer) has all F fields (what the
// pooling averages): the in-place view when it shows them all, else a copy into `buffer`,
// which only grows, so a buffer reused across sweeps allocates nothing once it has seen the
// largest cloud.
//
// Adaptors shipped: PointCloudView itself (here), Eigen matrices and std::vectors of Eigen
// vectors (adaptors/eigen.hpp, in mvp.hpp), PCL clouds (adaptors/pcl.hpp, optional: it needs
// PCL's headers).
#include <concepts>
#include <cstddef>
#include <vector>

#include "mvp/core/error.hpp"
#include "mvp/core/point_cloud.hpp"

namespace mvp {

// Unspecialised: T is not a point cloud that mvp knows.
template <class T>
struct PointCloudAdaptor;

// A type with an adaptor that meets the contract above.
template <class T>
concept AdaptedCloud = requires(const T& cloud, std::size_t i, float* row) {
  { PointCloudAdaptor<T>::num_fields } -> std::convertible_to<std::size_t>;
  requires PointCloudAdaptor<T>::num_fields >= 3;
  { PointCloudAdaptor<T>::size(cloud) } -> std::convertible_to<std::size_t>;
}
&&(
    requires(const T& cloud) {
      { PointCloudAdaptor<T>::view(cloud) } -> std::same_as<PointCloudView>;
    } ||
    requires(const T& cloud, std::size_t i, float* row) {
      PointCloudAdaptor<T>::copy_point(cloud, i, row);
    });

// An adapted type whose points can be seen in place.
template <class T>
concept InPlaceCloud = AdaptedCloud<T> && requires(const T& cloud) {
  { PointCloudAdaptor<T>::view(cloud) } -> std::same_as<PointCloudView>;
};

// The points of `cloud` in place: x y z at least, no copy, no allocation.
template <InPlaceCloud T>
PointCloudView as_point_cloud(const T& cloud) {
  return PointCloudAdaptor<T>::view(cloud);
}

// The points of `cloud` with all their PointCloudAdaptor<T>::num_fields fields: in place when
// the adaptor's view shows them all, else copied into `buffer` (N x F interleaved float32; it
// is resized, never shrunk, and the view points into it).
template <AdaptedCloud T>
PointCloudView as_point_cloud(const T& cloud, std::vector<float>& buffer) {
  using A = PointCloudAdaptor<T>;
  constexpr std::size_t fields = A::num_fields;
  if constexpr (InPlaceCloud<T>) {
    const PointCloudView v = A::view(cloud);
    if (v.num_fields() >= fields) return v;
  }
  if constexpr (requires(float* row) { A::copy_point(cloud, std::size_t{0}, row); }) {
    const std::size_t n = A::size(cloud);
    buffer.resize(n * fields);
    for (std::size_t i = 0; i < n; ++i) A::copy_point(cloud, i, buffer.data() + i * fields);
    return PointCloudView::interleaved(buffer.data(), n, fields);
  } else {
    detail::fail("as_point_cloud: the adaptor's view shows fewer than its ", fields,
                 " fields and it has no copy_point");
  }
}

// PointCloudView is its own adaptor, so that generic code may take any adapted cloud.
template <>
struct PointCloudAdaptor<PointCloudView> {
  static constexpr std::size_t num_fields = 3;  // at least; view() shows all it has
  static std::size_t size(const PointCloudView& cloud) { return cloud.size(); }
  static PointCloudView view(const PointCloudView& cloud) { return cloud; }
};
static_assert(InPlaceCloud<PointCloudView>);

}  // namespace mvp
