#pragma once
// Rigid transforms from a unit quaternion and a translation, as nuScenes stores every pose and
// sensor mounting (calibrated_sensor, ego_pose: "rotation" [w, x, y, z], "translation"
// [x, y, z] metres, the rotation of the pose frame into the parent frame, so the result is
// parent_from_child: ego_from_sensor, global_from_ego).
//
// The quaternion is normalized first (as pyquaternion's rotation_matrix does), after checking
// that its norm is within `norm_tolerance` of 1: a quaternion of norm 0.5 is a broken record,
// not a rotation. The matrix is the standard one of the Hamilton convention,
//   R = [1-2(y^2+z^2)  2(xy-wz)      2(xz+wy)    ]
//       [2(xy+wz)      1-2(x^2+z^2)  2(yz-wx)    ]
//       [2(xz-wy)      2(yz+wx)      1-2(x^2+y^2)]
// (q and -q give the same R).
#include <cmath>
#include <string_view>

#include "mvp/camera/rigid.hpp"
#include "mvp/core/error.hpp"
#include "mvp/core/types.hpp"

namespace mvp {

template <class Scalar>
Rigid3<Scalar> rigid_from_quaternion(Scalar w, Scalar x, Scalar y, Scalar z,
                                     const Vec3<Scalar>& translation,
                                     std::string_view name = "transform",
                                     Scalar norm_tolerance = Scalar(1e-3)) {
  for (const Scalar v : {w, x, y, z})
    if (!std::isfinite(v))
      detail::fail(name, ": quaternion (", w, ", ", x, ", ", y, ", ", z, ") is not finite");
  const Scalar norm = std::sqrt(w * w + x * x + y * y + z * z);
  if (!(std::abs(norm - Scalar(1)) <= norm_tolerance))
    detail::fail(name, ": quaternion (w x y z) = (", w, ", ", x, ", ", y, ", ", z, ") has norm ",
                 norm, " (must be 1 within ", norm_tolerance, ")");
  w /= norm;
  x /= norm;
  y /= norm;
  z /= norm;
  Mat3<Scalar> r;
  r << 1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y),  //
      2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x),   //
      2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y);
  return Rigid3<Scalar>(r, translation, name);  // validates the translation's finiteness
}

}  // namespace mvp
