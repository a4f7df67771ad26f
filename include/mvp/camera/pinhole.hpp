#pragma once
// Pinhole camera, parameters (fx, fy, cx, cy) in pixels, no distortion:
//   u = fx * x / z + cx,  v = fy * y / z + cy.
#include <array>
#include <cmath>
#include <limits>
#include <optional>
#include <span>
#include <type_traits>

#include "mvp/camera/camera_model.hpp"
#include "mvp/core/compiler.hpp"
#include "mvp/core/error.hpp"
#include "mvp/core/lanes.hpp"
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
    Scalar u, v;
    bool valid;
    project_lanes(p_cam.x(), p_cam.y(), p_cam.z(), u, v, valid);
    if (!valid) return std::nullopt;
    return Vec2(u, v);
  }

  // project() written once for a Scalar T and for T = Lanes<Scalar>::Vector (8 points at once,
  // camera/projection.hpp): (u, v) of the camera-frame point (x, y, z), and whether it is
  // valid in `valid` (a bool, or a lane mask). u and v are computed, meaningless, for an invalid
  // point.
  template <class T>
  MVP_ALWAYS_INLINE void project_lanes(const T& x, const T& y, const T& z, T& u, T& v,
                                       lane_bool_t<T>& valid) const {
    const Scalar inf = std::numeric_limits<Scalar>::infinity();
    const T inv_z = Scalar(1) / z;
    u = fx_ * x * inv_z + cx_;
    v = fy_ * y * inv_z + cy_;
    // z = +inf would otherwise land on (cx, cy) with infinite depth. u * 0 + v * 0 is NaN
    // exactly when u or v is NaN or inf: one test instead of two isfinite branches.
    valid = (z > Scalar(0)) & (z < inf) & (u * Scalar(0) + v * Scalar(0) == Scalar(0));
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
