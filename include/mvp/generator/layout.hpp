#pragma once
// Flat row-major float32 arrays in the reference's layouts, ready for a .npy file:
//   virtual_rows: [M, 3 + K + 1]  x y z (lidar frame) || one-hot(K) || score
//                 (K = 10: the reference's 14 columns)
//   painted_rows: [P, F + K + 1]  the input point's first F fields || one-hot(K) || score
//                 (F = 4 x y z intensity, K = 10: the reference's 15 columns)
//   virtual_meta_rows: int32 [M, 3]  camera, detection, index of the depth's source point
// `dst` (a std::vector with any allocator) is resized (never shrunk below its capacity) and
// overwritten.
#include <cstddef>
#include <cstdint>
#include <vector>

#include "mvp/core/error.hpp"
#include "mvp/core/point_cloud.hpp"
#include "mvp/generator/output.hpp"

namespace mvp {

template <class Scalar, class Alloc>
std::size_t virtual_rows(const GeneratorOutput<Scalar>& out, std::vector<float, Alloc>& dst) {
  const std::size_t K1 = out.feature_size(), cols = 3 + K1;
  dst.resize(out.virtual_points.size() * cols);
  for (std::size_t i = 0; i < out.virtual_points.size(); ++i) {
    float* row = dst.data() + i * cols;
    const auto& p = out.virtual_points[i].p_lidar;
    row[0] = float(p.x());
    row[1] = float(p.y());
    row[2] = float(p.z());
    const auto f = out.virtual_feature(i);
    for (std::size_t k = 0; k < K1; ++k) row[3 + k] = f[k];
  }
  return cols;
}

template <class Scalar, class Alloc>
std::size_t virtual_meta_rows(const GeneratorOutput<Scalar>& out,
                              std::vector<std::int32_t, Alloc>& dst) {
  dst.resize(3 * out.virtual_points.size());
  for (std::size_t i = 0; i < out.virtual_points.size(); ++i) {
    const auto& vp = out.virtual_points[i];
    dst[3 * i] = vp.camera;
    dst[3 * i + 1] = vp.detection;
    dst[3 * i + 2] = vp.source;
  }
  return 3;
}

template <class Scalar, class Alloc>
std::size_t painted_rows(const GeneratorOutput<Scalar>& out, const PointCloudView& cloud,
                         std::size_t fields, std::vector<float, Alloc>& dst) {
  if (fields > cloud.num_fields())
    detail::fail("painted_rows: ", fields, " fields requested, the cloud has ", cloud.num_fields());
  const std::size_t K1 = out.feature_size(), cols = fields + K1;
  dst.resize(out.painted_index.size() * cols);
  for (std::size_t i = 0; i < out.painted_index.size(); ++i) {
    float* row = dst.data() + i * cols;
    const auto p = static_cast<std::size_t>(out.painted_index[i]);
    if (p >= cloud.size())
      detail::fail("painted_rows: painted index ", p, " outside the cloud of ", cloud.size());
    for (std::size_t f = 0; f < fields; ++f) row[f] = cloud.field(p, f);
    const auto feat = out.painted_feature(i);
    for (std::size_t k = 0; k < K1; ++k) row[fields + k] = feat[k];
  }
  return cols;
}

}  // namespace mvp
