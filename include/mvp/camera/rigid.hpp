#pragma once
// Rigid3<Scalar>: a rotation + translation, named b_from_a when it maps points of frame a into
// frame b (p_b = b_from_a * p_a; c_from_a = c_from_b * b_from_a). Built from a 4x4 matrix by a
// validating factory that rejects non-finite entries, a last row other than (0 0 0 1), and a
// 3x3 block that is not a rotation within Tolerance<Scalar>::rigid. The matrix is stored as
// given (not re-orthonormalized) so that projection uses exactly the caller's calibration.
#include <Eigen/Core>
#include <Eigen/LU>
#include <cmath>
#include <string_view>

#include "mvp/core/error.hpp"
#include "mvp/core/tolerance.hpp"
#include "mvp/core/types.hpp"

namespace mvp {

template <class Scalar>
class Rigid3 {
 public:
  using Mat3 = mvp::Mat3<Scalar>;
  using Vec3 = mvp::Vec3<Scalar>;
  using Mat4 = mvp::Mat4<Scalar>;

  // Identity.
  Rigid3() : rotation_(Mat3::Identity()), translation_(Vec3::Zero()) {}

  // Validating constructor from rotation and translation; `name` is used in error messages.
  Rigid3(const Mat3& rotation, const Vec3& translation, std::string_view name = "transform",
         Scalar tolerance = Tolerance<Scalar>::rigid)
      : rotation_(rotation), translation_(translation) {
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 3; ++c)
        if (!std::isfinite(rotation(r, c)))
          detail::fail(name, ": rotation(", r, ",", c, ") = ", rotation(r, c), " is not finite");
      if (!std::isfinite(translation(r)))
        detail::fail(name, ": translation(", r, ") = ", translation(r), " is not finite");
    }
    const Scalar ortho = (rotation.transpose() * rotation - Mat3::Identity()).cwiseAbs().maxCoeff();
    if (!(ortho <= tolerance))
      detail::fail(name, ": rotation is not orthonormal (max |R^T R - I| = ", ortho,
                   " > tolerance ", tolerance, "; scale or shear?)");
    const Scalar det = rotation.determinant();
    if (!(std::abs(det - Scalar(1)) <= tolerance))
      detail::fail(name, ": rotation has determinant ", det, " (need +1; a reflection?)");
  }

  // Validating factory from a homogeneous 4x4 matrix.
  static Rigid3 from_matrix(const Mat4& m, std::string_view name = "transform",
                            Scalar tolerance = Tolerance<Scalar>::rigid) {
    for (int r = 0; r < 4; ++r)
      for (int c = 0; c < 4; ++c)
        if (!std::isfinite(m(r, c)))
          detail::fail(name, ": element (", r, ",", c, ") = ", m(r, c), " is not finite");
    for (int c = 0; c < 4; ++c) {
      const Scalar want = c == 3 ? Scalar(1) : Scalar(0);
      if (m(3, c) != want)
        detail::fail(name, ": last row element (3,", c, ") = ", m(3, c), " (must be ", want, ")");
    }
    return Rigid3(m.template topLeftCorner<3, 3>(), m.template topRightCorner<3, 1>(), name,
                  tolerance);
  }

  const Mat3& rotation() const { return rotation_; }
  const Vec3& translation() const { return translation_; }

  Mat4 matrix() const {
    Mat4 m = Mat4::Identity();
    m.template topLeftCorner<3, 3>() = rotation_;
    m.template topRightCorner<3, 1>() = translation_;
    return m;
  }

  // The inverse: R^-1, -R^-1 t. R^-1 is the exact 3x3 inverse (cofactors), not R^T: a
  // calibration read from a file is orthonormal only to ~1e-7, and R^T would then move points
  // 50 m away by microns (to Tolerance::rigid x 50 m in the worst case accepted), where the
  // reference implementation inverts the matrix.
  Rigid3 inverse() const {
    Rigid3 out;
    out.rotation_ = rotation_.inverse();
    out.translation_ = -(out.rotation_ * translation_);
    return out;
  }

  // c_from_a = c_from_b * b_from_a.
  friend Rigid3 operator*(const Rigid3& c_from_b, const Rigid3& b_from_a) {
    Rigid3 out;
    out.rotation_ = c_from_b.rotation_ * b_from_a.rotation_;
    out.translation_ = c_from_b.rotation_ * b_from_a.translation_ + c_from_b.translation_;
    return out;
  }

  // p_b = b_from_a * p_a.
  template <class Derived>
  Vec3 operator*(const Eigen::MatrixBase<Derived>& p_a) const {
    const Vec3 p = p_a.template cast<Scalar>();
    return Vec3(apply_row(0, p), apply_row(1, p), apply_row(2, p));
  }
  // Row i of b_from_a * p_a. Batch code (project_points) computes the depth row alone first;
  // both go through this one expression so that they agree to the last bit.
  Scalar apply_row(int i, const Vec3& p_a) const {
    return rotation_.row(i).dot(p_a) + translation_(i);
  }

  template <class Scalar2>
  Rigid3<Scalar2> cast() const {
    return Rigid3<Scalar2>::unchecked(rotation_.template cast<Scalar2>(),
                                      translation_.template cast<Scalar2>());
  }

  // No validation: for values already known to be rigid (casts, products of rigid transforms).
  static Rigid3 unchecked(const Mat3& rotation, const Vec3& translation) {
    Rigid3 out;
    out.rotation_ = rotation;
    out.translation_ = translation;
    return out;
  }

 private:
  Mat3 rotation_;
  Vec3 translation_;
};

using Rigid3f = Rigid3<float>;
using Rigid3d = Rigid3<double>;

// The ego-motion-compensated lidar -> camera transform of a rolling rig (nuScenes, mmdet3d's
// lidar2cam): lidar -> ego(t_lidar) -> global -> ego(t_cam) -> camera. Compute it in double:
// global translations are ~1 km, where float keeps only ~0.1 mm.
template <class Scalar>
Rigid3<Scalar> motion_compensated_cam_from_lidar(const Rigid3<Scalar>& cam_from_ego,
                                                 const Rigid3<Scalar>& global_from_ego_at_cam,
                                                 const Rigid3<Scalar>& global_from_ego_at_lidar,
                                                 const Rigid3<Scalar>& ego_from_lidar) {
  return cam_from_ego * global_from_ego_at_cam.inverse() * global_from_ego_at_lidar *
         ego_from_lidar;
}

}  // namespace mvp
