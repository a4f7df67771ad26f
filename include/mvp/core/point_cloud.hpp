#pragma once
// PointCloudView: a non-owning view of N points with F float32 fields each, in whatever layout
// the caller already has. Field f of point i lives at data[i * point_stride + f * field_stride]
// (strides in floats), so row-major N x F (point_stride = F, field_stride = 1), column-major
// N x F (point_stride = 1, field_stride = N) and padded records (point_stride > F) all work
// without a copy. Fields 0, 1, 2 are x, y, z in metres in the sensor (lidar) frame.
#include <Eigen/Core>
#include <cstddef>
#include <limits>
#include <type_traits>

#include "mvp/core/error.hpp"
#include "mvp/core/types.hpp"

namespace mvp {

class PointCloudView {
 public:
  PointCloudView() = default;

  // Raw buffer with explicit strides (in floats, not bytes).
  PointCloudView(const float* data, std::size_t num_points, std::size_t num_fields,
                 std::size_t point_stride, std::size_t field_stride = 1)
      : data_(data),
        num_points_(num_points),
        num_fields_(num_fields),
        point_stride_(point_stride),
        field_stride_(field_stride) {
    if (num_fields < 3) detail::fail("PointCloudView: num_fields = ", num_fields, " (need >= 3)");
    if (num_points > 0 && data == nullptr)
      detail::fail("PointCloudView: data is null for num_points = ", num_points);
    if (num_points > static_cast<std::size_t>(std::numeric_limits<PointIndex>::max()))
      detail::fail("PointCloudView: num_points = ", num_points, " exceeds the 32-bit index range");
    if (field_stride == 0) detail::fail("PointCloudView: field_stride = 0");
    if (num_points > 1 && point_stride == 0) detail::fail("PointCloudView: point_stride = 0");
    if (field_stride == 1 && point_stride < num_fields && num_points > 1)
      detail::fail("PointCloudView: point_stride = ", point_stride, " < num_fields = ", num_fields,
                   " for interleaved points");
  }

  // Interleaved (row-major) N x F buffer, the layout of a lidar .bin file.
  static PointCloudView interleaved(const float* data, std::size_t num_points,
                                    std::size_t num_fields) {
    return PointCloudView(data, num_points, num_fields, num_fields, 1);
  }

  // Any Eigen float matrix or map with one point per row (N x F), row- or column-major.
  template <class Derived>
  static PointCloudView from_rows(const Eigen::DenseBase<Derived>& m) {
    static_assert(std::is_same_v<typename Derived::Scalar, float>, "point clouds are float32");
    const auto& d = m.derived();
    return strided(d.data(), d.rows(), d.cols(), d.rowStride(), d.colStride());
  }

  // Any Eigen float matrix or map with one point per column (F x N), e.g. Matrix3Xf.
  template <class Derived>
  static PointCloudView from_cols(const Eigen::DenseBase<Derived>& m) {
    static_assert(std::is_same_v<typename Derived::Scalar, float>, "point clouds are float32");
    const auto& d = m.derived();
    return strided(d.data(), d.cols(), d.rows(), d.colStride(), d.rowStride());
  }

  std::size_t size() const { return num_points_; }
  bool empty() const { return num_points_ == 0; }
  std::size_t num_fields() const { return num_fields_; }
  std::size_t point_stride() const { return point_stride_; }
  std::size_t field_stride() const { return field_stride_; }
  const float* data() const { return data_; }

  float field(std::size_t i, std::size_t f) const {
    return data_[i * point_stride_ + f * field_stride_];
  }
  Vec3f xyz(std::size_t i) const {
    const float* p = data_ + i * point_stride_;
    return {p[0], p[field_stride_], p[2 * field_stride_]};
  }

 private:
  // An Eigen matrix's view. With no points an Eigen stride can be 0 (a column-major N x F
  // matrix with N = 0 has column stride 0), which means nothing then: the view is empty.
  static PointCloudView strided(const float* data, Eigen::Index points, Eigen::Index fields,
                                Eigen::Index point_stride, Eigen::Index field_stride) {
    const auto f = static_cast<std::size_t>(fields);
    if (points == 0) return PointCloudView(nullptr, 0, f, f, 1);
    return PointCloudView(data, static_cast<std::size_t>(points), f,
                          static_cast<std::size_t>(point_stride),
                          static_cast<std::size_t>(field_stride));
  }

  const float* data_ = nullptr;
  std::size_t num_points_ = 0;
  std::size_t num_fields_ = 3;
  std::size_t point_stride_ = 3;
  std::size_t field_stride_ = 1;
};

}  // namespace mvp
