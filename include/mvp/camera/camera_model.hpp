#pragma once
// The CameraModel concept: the contract every camera model (intrinsics + distortion) meets.
//
//   typename M::Scalar                      float or double
//   M::name                                 short identifier ("pinhole", "opencv", "fisheye")
//   m.project(p_cam) -> optional<Vec2>      pixel uv of a camera-frame point (x right, y down,
//                                           z forward, metres); nullopt when the point is outside
//                                           the model's valid domain (behind the camera for
//                                           perspective models, beyond the monotonic range of a
//                                           distortion polynomial) or not finite
//   m.unproject(uv, depth) -> optional<Vec3>
//                                           the camera-frame point on the ray through uv whose z
//                                           equals depth; nullopt when uv is not finite, the
//                                           ray has no point at that depth, or an iterative
//                                           inversion does not converge
//   m.template cast<S2>()                   the same model in another precision
//
// A model that mvp can build by name (camera/models.hpp: calib.json's "model", the tool, the
// Python module) also has the constructor M(fx, fy, cx, cy, std::span<const Scalar>
// distortion), coefficients in the model's documented order, which throws mvp::Error for a
// count the model does not take.
//
// Pixel coordinates are continuous; which integer pixel a coordinate belongs to is decided by a
// PixelConvention (pixel_convention.hpp), not by the model. Models are small value types: copy
// them freely, share them between threads (all members are const).
#include <concepts>
#include <optional>
#include <string_view>

#include "mvp/core/types.hpp"

namespace mvp {

template <class M>
concept CameraModel = requires(const M& m, const Vec3<typename M::Scalar>& p_cam,
                               const Vec2<typename M::Scalar>& uv, typename M::Scalar depth) {
  requires std::floating_point<typename M::Scalar>;
  { M::name } -> std::convertible_to<std::string_view>;
  { m.project(p_cam) } -> std::same_as<std::optional<Vec2<typename M::Scalar>>>;
  { m.unproject(uv, depth) } -> std::same_as<std::optional<Vec3<typename M::Scalar>>>;
  m.template cast<float>();
  m.template cast<double>();
};

}  // namespace mvp
