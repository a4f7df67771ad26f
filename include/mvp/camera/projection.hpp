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
#include <algorithm>
#include <concepts>
#include <cstddef>
#include <limits>
#include <memory>
#include <span>
#include <type_traits>
#include <vector>

#include "mvp/camera/any_model.hpp"
#include "mvp/camera/camera.hpp"
#include "mvp/camera/camera_model.hpp"
#include "mvp/camera/pixel_convention.hpp"
#include "mvp/core/compiler.hpp"
#include "mvp/core/error.hpp"
#include "mvp/core/lanes.hpp"
#include "mvp/core/point_cloud.hpp"
#include "mvp/core/types.hpp"

#if defined(MVP_AVX2_KERNELS) || defined(__AVX2__)
#include <immintrin.h>  // the AVX2 copy of project_block (projection_block.hpp)
#endif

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
  friend bool operator==(const CameraProjectionStats&, const CameraProjectionStats&) = default;
};

template <class Scalar>
class ProjectionBuffer;

namespace detail {
struct ProjectionAccess;

// The points of one stretch of the sweep, as x, y, z lanes (structure of arrays), read once and
// projected into every camera. Non-finite points are stored as NaN in all three coordinates, so
// that every camera's depth row gives NaN and rejects them; the lanes past the stretch's end
// are NaN too.
struct PointBlock {
  static constexpr std::size_t capacity = 256;  // 3 KB: stays in L1 while 6 cameras read it
  alignas(32) float x[capacity], y[capacity], z[capacity];
  std::size_t first = 0;  // index in the sweep of lane 0
  std::size_t lanes = 0;  // points, rounded up to whole blocks of Lanes::count
};

template <PixelConvention Convention, CameraModel M>
void project_block(const PointBlock& block, const M& model, const Rigid3<typename M::Scalar>& pose,
                   ImageSize size, ProjectionBuffer<typename M::Scalar>& buf);

// A model whose project() has a form for 8 lanes at once (Pinhole::project_lanes): projected
// without leaving the vector registers. Other models run their project() per lane, on the lanes
// in front of the camera.
template <class M>
concept LaneProjection = requires(const M& m, const typename Lanes<typename M::Scalar>::Vector& x,
                                  typename Lanes<typename M::Scalar>::Vector& u,
                                  typename Lanes<typename M::Scalar>::Mask& valid) {
  m.project_lanes(x, x, x, u, u, valid);
};

}  // namespace detail

template <class Scalar>
class ProjectionBuffer {
 public:
  ProjectionBuffer() = default;
  ProjectionBuffer(const ProjectionBuffer& o) { *this = o; }
  ProjectionBuffer(ProjectionBuffer&&) noexcept = default;
  ProjectionBuffer& operator=(ProjectionBuffer&&) noexcept = default;
  ProjectionBuffer& operator=(const ProjectionBuffer& o) {
    if (this == &o) return *this;
    storage_ = nullptr;
    capacity_ = count_ = 0;
    reserve_lanes(o.capacity_);
    std::copy(o.storage_.get(), o.storage_.get() + o.count_, storage_.get());
    count_ = o.count_;
    accepted_ = o.accepted_;
    stats_ = o.stats_;
    return *this;
  }

  std::span<const ProjectedPoint<Scalar>> points() const { return {storage_.get(), count_}; }
  std::size_t size() const { return count_; }
  bool empty() const { return count_ == 0; }
  const ProjectedPoint<Scalar>& operator[](std::size_t i) const { return storage_[i]; }
  const CameraProjectionStats& stats() const { return stats_; }
  std::size_t capacity() const { return capacity_; }
  // Pre-size for sweeps of up to num_points points, so that even the first sweep does not
  // allocate inside project_points. Keeps the projections held.
  void reserve(std::size_t num_points) {
    // Whole blocks of lanes: the last block appends (without keeping) past the sweep's end.
    reserve_lanes((num_points + Lanes<Scalar>::count - 1) / Lanes<Scalar>::count *
                  Lanes<Scalar>::count);
  }

 private:
  friend struct detail::ProjectionAccess;
  // The capacity is the worst case (every point in this camera), about 6x what a camera of a
  // surround rig keeps. Left uninitialised (new T[n] of a trivial T, not std::vector's
  // zero fill), so that a cold sweep only faults in the pages it writes: on a VM each page
  // fault costs microseconds, and zero-filling 6 x 555 KB cost a one-frame run of the tool
  // about 10 ms.
  void reserve_lanes(std::size_t lanes) {
    if (capacity_ >= lanes) return;
    std::unique_ptr<ProjectedPoint<Scalar>[]> grown(new ProjectedPoint<Scalar>[lanes]);
    if (count_ > 0) std::copy(storage_.get(), storage_.get() + count_, grown.get());
    storage_ = std::move(grown);
    capacity_ = lanes;
  }
  static_assert(std::is_trivially_default_constructible_v<ProjectedPoint<Scalar>>);

  std::unique_ptr<ProjectedPoint<Scalar>[]> storage_;
  std::size_t capacity_ = 0;
  std::size_t count_ = 0;
  std::size_t accepted_ = 0;  // during a sweep: points in front of the camera, valid for its model
  CameraProjectionStats stats_;
};

namespace detail {

// project_points' access to a buffer's storage and sweep counters.
struct ProjectionAccess {
  template <class Scalar>
  static void begin_sweep(ProjectionBuffer<Scalar>& b, std::size_t num_points) {
    b.reserve(num_points);
    b.count_ = 0;
    b.accepted_ = 0;
  }
  template <class Scalar>
  static void end_sweep(ProjectionBuffer<Scalar>& b, std::size_t num_points,
                        std::size_t non_finite) {
    b.stats_.in_image = b.count_;
    b.stats_.rejected_by_model = num_points - non_finite - b.accepted_;
    b.stats_.outside_image = b.accepted_ - b.count_;
  }
  template <class Scalar>
  static ProjectedPoint<Scalar>* data(ProjectionBuffer<Scalar>& b) {
    return b.storage_.get();
  }
  template <class Scalar>
  static std::size_t& count(ProjectionBuffer<Scalar>& b) {
    return b.count_;
  }
  template <class Scalar>
  static std::size_t& accepted(ProjectionBuffer<Scalar>& b) {
    return b.accepted_;
  }
};

// x * 0 is NaN exactly when x is NaN or inf, and +-0 otherwise: a branch-free finiteness test
// that is not fooled by x + y + z overflowing.
inline bool all_finite(float x, float y, float z) {
  return (x * 0.f + y * 0.f + z * 0.f) == 0.f;
}

// Reads m points (point stride ps, field stride fs, in floats) into block's x, y, z lanes, a
// non-finite point as NaN in all three; returns how many were non-finite. Out of line with
// clones: the AVX2 copy of this loop made the whole projection 1.07x faster (docs/
// BENCHMARKS.md); strides fixed at compile time (5, nuScenes) made it 1.12x slower, and plain
// copies followed by a finiteness test per 8 lanes 1.05x slower.
MVP_CLONES inline std::size_t gather_stretch(const float* p, std::size_t m, std::size_t ps,
                                             std::size_t fs, PointBlock& block) {
  const float nan = std::numeric_limits<float>::quiet_NaN();
  std::size_t non_finite = 0;
  for (std::size_t k = 0; k < m; ++k) {
    const float x = p[k * ps], y = p[k * ps + fs], z = p[k * ps + 2 * fs];
    const bool finite = all_finite(x, y, z);
    non_finite += !finite;
    block.x[k] = finite ? x : nan;
    block.y[k] = finite ? y : nan;
    block.z[k] = finite ? z : nan;
  }
  return non_finite;
}

// Row i of pose * (x, y, z) on 8 lanes: Rigid3::apply_row's expression, Eigen's unrolled dot
// r0 x + (r1 y + r2 z), then + t, so that each lane has the bits of the scalar path.
template <class Scalar, class V = typename Lanes<Scalar>::Vector>
MVP_ALWAYS_INLINE inline void apply_row_lanes(const Rigid3<Scalar>& pose, int i, const V& x,
                                              const V& y, const V& z, V& out) {
  const auto& r = pose.rotation();
  out = r(i, 0) * x + (r(i, 1) * y + r(i, 2) * z) + pose.translation()(i);
}

// Appends lanes [index + l, u[l], v[l], depth[l]] to dst[count...], in lane order, advancing
// count over the lanes set in keep. Every lane is written (the buffer has room for whole
// blocks); a lane not kept is overwritten by the next. Bit-identical to the per-lane loop.
template <class Scalar, class V = typename Lanes<Scalar>::Vector, class Mask>
MVP_ALWAYS_INLINE inline void append_lanes(ProjectedPoint<Scalar>* dst, std::size_t& count,
                                           PointIndex index, const V& u, const V& v, const V& depth,
                                           const Mask& keep) {
  constexpr int lanes = Lanes<Scalar>::count;
  if constexpr (std::is_same_v<Scalar, float> && sizeof(ProjectedPoint<float>) == 16 &&
                lanes == 8) {
    // A record is 4 floats (the index's bits, u, v, depth): two 4 x 4 transposes, one per
    // 128-bit half, give records l and l + 4 in the halves of r[l], written as 16-byte stores.
    // GCC's code for the loop below takes about 5 instructions per lane to pick the elements
    // out; this takes 2, and made the projection of the nuScenes sweep 1.08x faster.
    using I = decltype(keep + keep);
    const I iota = {0, 1, 2, 3, 4, 5, 6, 7};
    V idx;
    const I indices = iota + index;
    std::memcpy(&idx, &indices, sizeof idx);
    const V t0 = __builtin_shufflevector(idx, u, 0, 8, 1, 9, 4, 12, 5, 13);
    const V t1 = __builtin_shufflevector(idx, u, 2, 10, 3, 11, 6, 14, 7, 15);
    const V t2 = __builtin_shufflevector(v, depth, 0, 8, 1, 9, 4, 12, 5, 13);
    const V t3 = __builtin_shufflevector(v, depth, 2, 10, 3, 11, 6, 14, 7, 15);
    const V r[4] = {__builtin_shufflevector(t0, t2, 0, 1, 8, 9, 4, 5, 12, 13),
                    __builtin_shufflevector(t0, t2, 2, 3, 10, 11, 6, 7, 14, 15),
                    __builtin_shufflevector(t1, t3, 0, 1, 8, 9, 4, 5, 12, 13),
                    __builtin_shufflevector(t1, t3, 2, 3, 10, 11, 6, 7, 14, 15)};
    for (int half = 0; half < 2; ++half)
      for (int l = 0; l < 4; ++l) {
        std::memcpy(dst + count, reinterpret_cast<const float*>(&r[l]) + 4 * half, 16);
        count += static_cast<std::size_t>(keep[4 * half + l] & 1);
      }
  } else {
    for (int l = 0; l < lanes; ++l) {
      dst[count] = ProjectedPoint<Scalar>{index + l, u[l], v[l], depth[l]};
      count += static_cast<std::size_t>(keep[l] & 1);
    }
  }
}

}  // namespace detail
}  // namespace mvp

// project_block, the inner loop: compiled for AVX2 in namespace avx2 (a build that targets
// AVX2 has only this copy) and, where the CPU is chosen at run time (compiler.hpp,
// MVP_AVX2_KERNELS), also for the build's target in namespace build_target. A copy's namespace
// names its instruction set, so translation units built with and without -mavx2 may be mixed.
#if defined(__AVX2__) || defined(MVP_AVX2_KERNELS)
#if !defined(__AVX2__)
#pragma GCC push_options
#pragma GCC target("avx2")
#endif
#define MVP_PROJECTION_BLOCK_AVX2 1
#define MVP_PROJECTION_BLOCK_NAMESPACE avx2
#include "mvp/camera/projection_block.hpp"
#undef MVP_PROJECTION_BLOCK_NAMESPACE
#undef MVP_PROJECTION_BLOCK_AVX2
#if !defined(__AVX2__)
#pragma GCC pop_options
#endif
#endif
#if !defined(__AVX2__)
#define MVP_PROJECTION_BLOCK_AVX2 0
#define MVP_PROJECTION_BLOCK_NAMESPACE build_target
#include "mvp/camera/projection_block.hpp"
#undef MVP_PROJECTION_BLOCK_NAMESPACE
#undef MVP_PROJECTION_BLOCK_AVX2
#endif

namespace mvp {
namespace detail {

// Camera `cam`'s projections of one block. A camera of AnyModel dispatches here, once per
// block, and then runs the held model's own loop.
template <PixelConvention Convention, CameraModel M>
void project_camera_block(const PointBlock& block, const Camera<M>& cam,
                          ProjectionBuffer<typename M::Scalar>& buf) {
  const auto run = [&](const auto& model) {
#if defined(__AVX2__)
    avx2::project_block<Convention>(block, model, cam.cam_from_lidar, cam.size, buf);
#else
#if defined(MVP_AVX2_KERNELS)
    if (cpu_has_avx2()) {
      avx2::project_block<Convention>(block, model, cam.cam_from_lidar, cam.size, buf);
      return;
    }
#endif
    build_target::project_block<Convention>(block, model, cam.cam_from_lidar, cam.size, buf);
#endif
  };
  if constexpr (is_any_model_v<M>)
    cam.model.visit(run);
  else
    run(cam.model);
}

static_assert(LaneProjection<Pinhole<float>>);
static_assert(LaneProjection<Pinhole<double>>);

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
  for (ProjectionBuffer<typename M::Scalar>& buf : out)
    detail::ProjectionAccess::begin_sweep(buf, n);
  // One pass over the sweep for all cameras: each stretch of PointBlock::capacity points is
  // gathered once into x, y, z lanes (whatever the view's layout), then projected into every
  // camera while it is in L1.
  const float nan = std::numeric_limits<float>::quiet_NaN();
  detail::PointBlock block;
  std::size_t non_finite = 0;
  for (std::size_t first = 0; first < n; first += detail::PointBlock::capacity) {
    const std::size_t m = std::min(detail::PointBlock::capacity, n - first);
    non_finite += detail::gather_stretch(base + first * ps, m, ps, fs, block);
    block.first = first;
    constexpr std::size_t lanes = Lanes<typename M::Scalar>::count;
    block.lanes = (m + lanes - 1) / lanes * lanes;
    for (std::size_t k = m; k < block.lanes; ++k) block.x[k] = block.y[k] = block.z[k] = nan;
    for (std::size_t c = 0; c < cameras.size(); ++c)
      detail::project_camera_block<Convention>(block, cameras[c], out[c]);
  }
  for (ProjectionBuffer<typename M::Scalar>& buf : out)
    detail::ProjectionAccess::end_sweep(buf, n, non_finite);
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
