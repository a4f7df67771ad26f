#pragma once
// PointCloudAdaptor (core/cloud_adaptor.hpp) for Eigen containers of points (after small_gicp's
// points/eigen.hpp):
//
//   std::vector<Eigen::Matrix<S, F, 1>, Alloc>   one fixed-size vector per point (Vector3f,
//                                                Vector4d, ...), F >= 3 fields
//   Eigen::Matrix<S, F, Dynamic>                 one point per column (Matrix3Xf, Matrix4Xd)
//   Eigen::Matrix<S, Dynamic, F>                 one point per row (MatrixX3f, N x 4 row-major)
//
// float (S = float) is shown in place, any other arithmetic S (double) is copied and rounded to
// float32 by as_point_cloud(cloud, buffer). A matrix with both extents dynamic (MatrixXf) or
// both fixed does not say which are the points: pass it through PointCloudView::from_rows or
// from_cols, which do (and take maps and blocks, too).
#include <Eigen/Core>
#include <cstddef>
#include <type_traits>
#include <vector>

#include "mvp/core/cloud_adaptor.hpp"
#include "mvp/core/point_cloud.hpp"

namespace mvp {

template <class S, int F, int Options, int MaxRows, class Alloc>
requires(F >= 3 && std::is_arithmetic_v<S>) struct PointCloudAdaptor<
    std::vector<Eigen::Matrix<S, F, 1, Options, MaxRows, 1>, Alloc>> {
  using Point = Eigen::Matrix<S, F, 1, Options, MaxRows, 1>;
  using Cloud = std::vector<Point, Alloc>;
  static constexpr std::size_t num_fields = F;

  static std::size_t size(const Cloud& cloud) { return cloud.size(); }
  // Eigen stores a fixed-size vector as its F coefficients without padding, so the points are
  // float rows F floats apart.
  static PointCloudView view(const Cloud& cloud) requires std::is_same_v<S, float> {
    static_assert(sizeof(Point) == F * sizeof(float));
    return PointCloudView::interleaved(cloud.empty() ? nullptr : cloud.front().data(), cloud.size(),
                                       F);
  }
  static void copy_point(const Cloud& cloud, std::size_t i, float* row) {
    for (int f = 0; f < F; ++f) row[f] = static_cast<float>(cloud[i][f]);
  }
};

// A matrix whose points are its columns (F fixed rows) or its rows (F fixed columns).
template <class S, int Rows, int Cols, int Options, int MaxRows, int MaxCols>
requires((Rows == Eigen::Dynamic) != (Cols == Eigen::Dynamic) &&
         (Cols == Eigen::Dynamic ? Rows : Cols) >= 3 &&
         std::is_arithmetic_v<
             S>) struct PointCloudAdaptor<Eigen::Matrix<S, Rows, Cols, Options, MaxRows, MaxCols>> {
  using Cloud = Eigen::Matrix<S, Rows, Cols, Options, MaxRows, MaxCols>;
  static constexpr bool points_are_columns = Cols == Eigen::Dynamic;
  static constexpr std::size_t num_fields = points_are_columns ? Rows : Cols;

  static std::size_t size(const Cloud& cloud) {
    return static_cast<std::size_t>(points_are_columns ? cloud.cols() : cloud.rows());
  }
  static PointCloudView view(const Cloud& cloud) requires std::is_same_v<S, float> {
    if constexpr (points_are_columns)
      return PointCloudView::from_cols(cloud);
    else
      return PointCloudView::from_rows(cloud);
  }
  static void copy_point(const Cloud& cloud, std::size_t i, float* row) {
    const auto p = static_cast<Eigen::Index>(i);
    for (std::size_t f = 0; f < num_fields; ++f) {
      const auto k = static_cast<Eigen::Index>(f);
      row[f] = static_cast<float>(points_are_columns ? cloud(k, p) : cloud(p, k));
    }
  }
};

static_assert(InPlaceCloud<std::vector<Eigen::Vector3f>>);
static_assert(AdaptedCloud<std::vector<Eigen::Vector3d>> &&
              !InPlaceCloud<std::vector<Eigen::Vector3d>>);
static_assert(InPlaceCloud<Eigen::Matrix3Xf> && InPlaceCloud<Eigen::MatrixX3f>);
static_assert(AdaptedCloud<Eigen::Matrix4Xd> && !InPlaceCloud<Eigen::Matrix4Xd>);
static_assert(!AdaptedCloud<Eigen::MatrixXf> && !AdaptedCloud<Eigen::Matrix2Xf>);
static_assert(!AdaptedCloud<std::vector<Eigen::Vector2f>>);

}  // namespace mvp
