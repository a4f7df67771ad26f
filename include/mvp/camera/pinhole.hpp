#pragma once
// Pinhole camera, parameters (fx, fy, cx, cy) in pixels, no distortion:
//   u = fx * x / z + cx,  v = fy * y / z + cy.
#include <array>
#include <cmath>
#include <limits>
#include <optional>
#include <span>

#include "mvp/camera/camera_model.hpp"
#include "mvp/core/error.hpp"
#include "mvp/core/types.hpp"

namespace mvp {

namespace detail {
template <class Scalar>
void check_intrinsics(const char* model, Scalar fx, Scalar fy, Scalar cx, Scalar cy) {
  if (!(std::isfinite(fx) && fx > 0)) fail(model, ": fx = ", fx, " (must be finite and > 0)");
  if (!(std::isfinite(fy) && fy > 0)) fail(model, ": fy = ", fy, " (must be finite and > 0)");
  if (!std::isfinite(cx)) fail(model, ": cx = ", cx, " is not finite");
  if (!std::isfinite(cy)) fail(model, ": cy = ", cy, " is not finite");
}
}  // namespace detail

template <class Scalar_>
class Pinhole {
 public:
  using Scalar = Scalar_;
  using Vec2 = mvp::Vec2<Scalar>;
  using Vec3 = mvp::Vec3<Scalar>;
  static constexpr std::string_view name = "pinhole";
  static constexpr int num_params = 4;

  Pinhole(Scalar fx, Scalar fy, Scalar cx, Scalar cy) : fx_(fx), fy_(fy), cx_(cx), cy_(cy) {
    detail::check_intrinsics("Pinhole", fx, fy, cx, cy);
  }
  // The constructor every named model has (camera_model.hpp); a pinhole takes no coefficients.
  Pinhole(Scalar fx, Scalar fy, Scalar cx, Scalar cy, std::span<const Scalar> distortion)
      : Pinhole(fx, fy, cx, cy) {
    if (!distortion.empty())
      detail::fail("Pinhole: ", distortion.size(),
                   " distortion coefficients (a pinhole takes none; use opencv or fisheye)");
  }
  // From a 3x3 intrinsic matrix K (zero skew, last row 0 0 1).
  static Pinhole from_K(const Mat3<Scalar>& K) {
    if (K(0, 1) != 0 || K(1, 0) != 0 || K(2, 0) != 0 || K(2, 1) != 0 || K(2, 2) != 1)
      detail::fail("Pinhole: K must be [fx 0 cx; 0 fy cy; 0 0 1], got K(0,1) = ", K(0, 1),
                   ", K(1,0) = ", K(1, 0), ", last row (", K(2, 0), " ", K(2, 1), " ", K(2, 2),
                   ")");
    return Pinhole(K(0, 0), K(1, 1), K(0, 2), K(1, 2));
  }

  std::optional<Vec2> project(const Vec3& p_cam) const {
    // z = +inf would otherwise land on (cx, cy) with infinite depth.
    if (!(p_cam.z() > 0 && p_cam.z() < std::numeric_limits<Scalar>::infinity()))
      return std::nullopt;
    const Scalar inv_z = Scalar(1) / p_cam.z();
    const Vec2 uv(fx_ * p_cam.x() * inv_z + cx_, fy_ * p_cam.y() * inv_z + cy_);
    // u * 0 + v * 0 is NaN exactly when u or v is NaN or inf: one test instead of two
    // isfinite branches in the hot loop of project_points.
    if (!(uv.x() * Scalar(0) + uv.y() * Scalar(0) == Scalar(0))) return std::nullopt;
    return uv;
  }

  std::optional<Vec3> unproject(const Vec2& uv, Scalar depth) const {
    if (!(depth > 0) || !std::isfinite(depth) || !std::isfinite(uv.x()) || !std::isfinite(uv.y()))
      return std::nullopt;
    return Vec3((uv.x() - cx_) / fx_ * depth, (uv.y() - cy_) / fy_ * depth, depth);
  }

  Scalar fx() const { return fx_; }
  Scalar fy() const { return fy_; }
  Scalar cx() const { return cx_; }
  Scalar cy() const { return cy_; }
  std::array<Scalar, num_params> params() const { return {fx_, fy_, cx_, cy_}; }

  template <class Scalar2>
  Pinhole<Scalar2> cast() const {
    return Pinhole<Scalar2>(Scalar2(fx_), Scalar2(fy_), Scalar2(cx_), Scalar2(cy_));
  }

 private:
  Scalar fx_, fy_, cx_, cy_;
};

using Pinholef = Pinhole<float>;
using Pinholed = Pinhole<double>;
static_assert(CameraModel<Pinholef>);
static_assert(CameraModel<Pinholed>);

}  // namespace mvp
