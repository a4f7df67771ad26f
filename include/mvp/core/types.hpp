#pragma once
// Scalar-templated Eigen aliases and the index types used across mvp.
#include <Eigen/Core>
#include <cstdint>

namespace mvp {

template <class Scalar>
using Vec2 = Eigen::Matrix<Scalar, 2, 1>;
template <class Scalar>
using Vec3 = Eigen::Matrix<Scalar, 3, 1>;
template <class Scalar>
using Vec4 = Eigen::Matrix<Scalar, 4, 1>;
template <class Scalar>
using Mat3 = Eigen::Matrix<Scalar, 3, 3>;
template <class Scalar>
using Mat4 = Eigen::Matrix<Scalar, 4, 4>;
template <class Scalar>
using Mat34 = Eigen::Matrix<Scalar, 3, 4>;

using Vec2f = Vec2<float>;
using Vec2d = Vec2<double>;
using Vec3f = Vec3<float>;
using Vec3d = Vec3<double>;
using Mat3f = Mat3<float>;
using Mat3d = Mat3<double>;
using Mat4f = Mat4<float>;
using Mat4d = Mat4<double>;

// Index of a point in an input cloud. 32 bits: a sweep (or ten aggregated sweeps) is far below
// 2^31 points, and halving the index width halves the traffic of every per-point buffer.
using PointIndex = std::int32_t;

// Image size in pixels.
struct ImageSize {
  int width = 0;
  int height = 0;
  friend bool operator==(const ImageSize&, const ImageSize&) = default;
};

}  // namespace mvp
