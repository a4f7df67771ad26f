// project_block, the projection's inner loop: included by camera/projection.hpp only, once per
// instruction set it is compiled for (no include guard on purpose). The includer defines
//   MVP_PROJECTION_BLOCK_NAMESPACE  the namespace inside mvp::detail: avx2 or build_target, and
//   MVP_PROJECTION_BLOCK_AVX2       1 in the avx2 copy (compiled under #pragma GCC
//                                   target("avx2") unless the build targets AVX2), which then
//                                   tests lane masks with one movemask.
// Why copies of our own instead of MVP_CLONES: a target_clones function is one body compiled
// for every target, so it cannot call an AVX2 intrinsic. GCC's portable lowering of the lane
// tests ("is any lane in front of the camera / kept", Lanes::any) takes 7 instructions and
// movemask 2, which made the projection of the nuScenes sweep 1.15x faster (docs/
// BENCHMARKS.md). Both copies compute the same bits: "avx2" includes no FMA, so nothing is
// contracted differently.

namespace mvp::detail::MVP_PROJECTION_BLOCK_NAMESPACE {

// True when any lane of the comparison result m is set. Double masks (64 bytes) keep the
// portable form: two movemasks over them made the double projection 1.79x slower (GCC moved
// the halves through the stack).
template <class Scalar>
MVP_ALWAYS_INLINE inline bool any_lane(const typename Lanes<Scalar>::Mask& m) {
#if MVP_PROJECTION_BLOCK_AVX2
  if constexpr (sizeof(m) == 32) {  // 8 lanes of 32 bits (float)
    __m256 f;
    std::memcpy(&f, &m, sizeof f);
    return _mm256_movemask_ps(f) != 0;
  }
#endif
  return Lanes<Scalar>::any(m);
}

// The projections of one PointBlock into one camera, appended to buf (in lane order, so in
// increasing point index). Per block of 8 lanes the depth row comes first: a block wholly
// behind the camera (about half of them for each camera of a surround rig) costs 3 products.
// The append is branch-free inside a block: every lane is written, the count advances over the
// kept ones (the capacity is whole blocks, ProjectionBuffer::reserve).
template <PixelConvention Convention, CameraModel M>
void project_block(const PointBlock& block, const M& model,
                   const Rigid3<typename M::Scalar>& pose_in, ImageSize size,
                   ProjectionBuffer<typename M::Scalar>& buf) {
  using Scalar = typename M::Scalar;
  using L = Lanes<Scalar>;
  using V = typename L::Vector;
  constexpr int lanes = L::count;
  // Local copies: stores into dst could otherwise alias them and force reloads.
  const Rigid3<Scalar> pose = pose_in;
  const M m = model;
  const Scalar width = Scalar(size.width), height = Scalar(size.height);
  ProjectedPoint<Scalar>* dst = ProjectionAccess::data(buf);
  std::size_t count = ProjectionAccess::count(buf), accepted = ProjectionAccess::accepted(buf);
  typename L::Mask accepted_lanes{};  // per lane, the valid points of LaneProjection models
  for (std::size_t i = 0; i < block.lanes; i += lanes) {
    V x, y, z, depth, x_cam, y_cam;
    L::load(block.x + i, x);
    L::load(block.y + i, y);
    L::load(block.z + i, z);
    apply_row_lanes(pose, 2, x, y, z, depth);
    // Every convention needs depth > 0.
    if (!any_lane<Scalar>(depth > Scalar(0))) continue;
    apply_row_lanes(pose, 0, x, y, z, x_cam);
    apply_row_lanes(pose, 1, x, y, z, y_cam);
    const auto index = static_cast<PointIndex>(block.first + i);
    if constexpr (LaneProjection<M>) {
      V u, v;
      typename L::Mask valid, in;
      m.project_lanes(x_cam, y_cam, depth, u, v, valid);
      in_image_into<Convention>(u, v, width, height, in);
      accepted_lanes -= valid;  // + 1 per valid lane
      const typename L::Mask keep = valid & in;
      // Most blocks in front of a camera are still outside its image: no append at all.
      if (!any_lane<Scalar>(keep)) continue;
      append_lanes(dst, count, index, u, v, depth, keep);
    } else {
      for (int l = 0; l < lanes; ++l) {
        if (!(depth[l] > 0)) continue;
        const auto uv = m.project(Vec3<Scalar>(x_cam[l], y_cam[l], depth[l]));
        if (!uv) continue;
        ++accepted;
        const Scalar u = uv->x(), v = uv->y();
        dst[count] = ProjectedPoint<Scalar>{index + l, u, v, depth[l]};
        count += static_cast<std::size_t>(in_image<Convention>(u, v, size));
      }
    }
  }
  for (int l = 0; l < lanes; ++l) accepted += static_cast<std::size_t>(accepted_lanes[l]);
  ProjectionAccess::count(buf) = count;
  ProjectionAccess::accepted(buf) = accepted;
}

}  // namespace mvp::detail::MVP_PROJECTION_BLOCK_NAMESPACE
