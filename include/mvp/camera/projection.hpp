#pragma once
// Batch projection of a lidar sweep into the cameras of a rig.
//
// For each camera, every finite point p_lidar is mapped to p_cam = cam_from_lidar * p_lidar and
// through the camera model to a continuous pixel (u, v); it is kept when the model accepts it,
// its depth p_cam.z is > 0 and (u, v) is in the image under the pixel convention. The kept
// projections are written, in increasing point index, into a caller-owned ProjectionBuffer per
// camera, which keeps its storage between sweeps: once it has seen the largest sweep it never
// allocates again. Non-finite points (any of x, y, z NaN or inf) are skipped and counted once
// per sweep.
//
// Thread safety: project_points only reads the cloud and the cameras; separate buffers may be
// filled from separate threads.
#include <cstddef>
#include <span>
#include <vector>

#include "mvp/camera/any_model.hpp"
#include "mvp/camera/camera.hpp"
#include "mvp/camera/camera_model.hpp"
#include "mvp/camera/pixel_convention.hpp"
#include "mvp/core/error.hpp"
#include "mvp/core/point_cloud.hpp"
#include "mvp/core/types.hpp"

namespace mvp {

// One in-image projection: the input point's index, its continuous pixel coordinate and its
// camera-frame depth z in metres.
template <class Scalar>
struct ProjectedPoint {
  PointIndex index;
  Scalar u, v;
  Scalar depth;
};

// Per-camera counts of one projection call.
struct CameraProjectionStats {
  std::size_t in_image = 0;           // kept
  std::size_t rejected_by_model = 0;  // depth z <= 0, or outside the model's valid domain
  std::size_t outside_image = 0;      // projected, but outside the image
};

template <class Scalar>
class ProjectionBuffer;

namespace detail {
template <PixelConvention Convention, bool CheckFinite, CameraModel M>
void project_with_model(const PointCloudView& cloud, const M& model,
                        const Rigid3<typename M::Scalar>& cam_from_lidar, ImageSize size,
                        ProjectionBuffer<typename M::Scalar>& buf);
}  // namespace detail

template <class Scalar>
class ProjectionBuffer {
 public:
  std::span<const ProjectedPoint<Scalar>> points() const { return {storage_.data(), count_}; }
  std::size_t size() const { return count_; }
  bool empty() const { return count_ == 0; }
  const ProjectedPoint<Scalar>& operator[](std::size_t i) const { return storage_[i]; }
  const CameraProjectionStats& stats() const { return stats_; }
  std::size_t capacity() const { return storage_.size(); }
  // Pre-size for sweeps of up to num_points points, so that even the first sweep does not
  // allocate inside project_points.
  void reserve(std::size_t num_points) {
    if (storage_.size() < num_points) storage_.resize(num_points);
  }

 private:
  template <PixelConvention, bool, CameraModel M>
  friend void detail::project_with_model(const PointCloudView&, const M&,
                                         const Rigid3<typename M::Scalar>&, ImageSize,
                                         ProjectionBuffer<typename M::Scalar>&);
  std::vector<ProjectedPoint<Scalar>> storage_;
  std::size_t count_ = 0;
  CameraProjectionStats stats_;
};

namespace detail {

// x * 0 is NaN exactly when x is NaN or inf, and +-0 otherwise: a branch-free finiteness test
// that is not fooled by x + y + z overflowing.
inline bool all_finite(float x, float y, float z) {
  return (x * 0.f + y * 0.f + z * 0.f) == 0.f;
}

// The in-image projections of `cloud` into `buf` for a camera of model `model`, pose
// cam_from_lidar and image `size`. With CheckFinite, non-finite points are skipped first (and
// left out of the camera's statistics); without it the cloud must hold none (project_points
// counts them beforehand).
template <PixelConvention Convention, bool CheckFinite, CameraModel M>
void project_with_model(const PointCloudView& cloud, const M& model,
                        const Rigid3<typename M::Scalar>& cam_from_lidar_in, ImageSize size,
                        ProjectionBuffer<typename M::Scalar>& buf) {
  using Scalar = typename M::Scalar;
  const std::size_t n = cloud.size();
  const std::size_t ps = cloud.point_stride(), fs = cloud.field_stride();
  const float* base = cloud.data();
  buf.reserve(n);
  ProjectedPoint<Scalar>* dst = buf.storage_.data();
  // A local copy: stores into dst could otherwise alias the transform and force reloads.
  const Rigid3<Scalar> cam_from_lidar = cam_from_lidar_in;
  std::size_t count = 0, rejected = 0, bad = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const float* p = base + i * ps;
    const float x = p[0], y = p[fs], z = p[2 * fs];
    if constexpr (CheckFinite) {
      if (!all_finite(x, y, z)) {
        ++bad;
        continue;
      }
    }
    const Vec3<Scalar> p_lidar{Scalar(x), Scalar(y), Scalar(z)};
    // Every convention needs depth z > 0: computing and testing it before x and y spares the
    // half of the sweep behind each camera the rest of the transform and the model (for the
    // fisheye, an atan2).
    const Scalar depth = cam_from_lidar.apply_row(2, p_lidar);
    if (!(depth > 0)) {
      ++rejected;
      continue;
    }
    const Vec3<Scalar> p_cam(cam_from_lidar.apply_row(0, p_lidar),
                             cam_from_lidar.apply_row(1, p_lidar), depth);
    const auto uv = model.project(p_cam);
    if (!uv) {
      ++rejected;
      continue;
    }
    const Scalar u = uv->x(), v = uv->y();
    // Branch-free append: always write, advance only when kept (capacity n suffices).
    dst[count] = ProjectedPoint<Scalar>{static_cast<PointIndex>(i), u, v, p_cam.z()};
    count += static_cast<std::size_t>(in_image<Convention>(u, v, size));
  }
  buf.count_ = count;
  buf.stats_.in_image = count;
  buf.stats_.rejected_by_model = rejected;
  buf.stats_.outside_image = n - bad - rejected - count;
}

// Camera `cam`'s projections. A camera of AnyModel dispatches once, here, and then runs the held
// model's own loop: a mixed rig projects as fast as single-model rigs.
template <PixelConvention Convention, bool CheckFinite, CameraModel M>
void project_camera(const PointCloudView& cloud, const Camera<M>& cam,
                    ProjectionBuffer<typename M::Scalar>& buf) {
  if constexpr (is_any_model_v<M>) {
    cam.model.visit([&](const auto& model) {
      project_with_model<Convention, CheckFinite>(cloud, model, cam.cam_from_lidar, cam.size, buf);
    });
  } else {
    project_with_model<Convention, CheckFinite>(cloud, cam.model, cam.cam_from_lidar, cam.size,
                                                buf);
  }
}

}  // namespace detail

// Projects `cloud` into every camera; out[c] receives camera c's in-image projections.
// Returns the number of non-finite points skipped. Throws mvp::Error if out.size() differs from
// cameras.size().
template <PixelConvention Convention = StandardPixels, CameraModel M>
std::size_t project_points(const PointCloudView& cloud, std::span<const Camera<M>> cameras,
                           std::span<ProjectionBuffer<typename M::Scalar>> out) {
  if (out.size() != cameras.size())
    detail::fail("project_points: ", out.size(), " output buffers for ", cameras.size(),
                 " cameras");
  const std::size_t n = cloud.size();
  const std::size_t ps = cloud.point_stride(), fs = cloud.field_stride();
  const float* base = cloud.data();
  // One pass counts the non-finite points; the common case of a clean sweep then runs a loop
  // without the per-camera finiteness test.
  std::size_t non_finite = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const float* p = base + i * ps;
    non_finite += !detail::all_finite(p[0], p[fs], p[2 * fs]);
  }
  for (std::size_t c = 0; c < cameras.size(); ++c) {
    if (non_finite == 0)
      detail::project_camera<Convention, false>(cloud, cameras[c], out[c]);
    else
      detail::project_camera<Convention, true>(cloud, cameras[c], out[c]);
  }
  return non_finite;
}

// Convenience overload for a std::vector of cameras / buffers.
template <PixelConvention Convention = StandardPixels, CameraModel M>
std::size_t project_points(const PointCloudView& cloud, const std::vector<Camera<M>>& cameras,
                           std::vector<ProjectionBuffer<typename M::Scalar>>& out) {
  out.resize(cameras.size());
  return project_points<Convention, M>(cloud, std::span<const Camera<M>>(cameras),
                                       std::span<ProjectionBuffer<typename M::Scalar>>(out));
}

}  // namespace mvp
