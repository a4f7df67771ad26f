#pragma once
// OpenCV radial-tangential ("plumb bob" / rational) camera. Parameters in OpenCV's order:
// fx, fy, cx, cy, then k1, k2, p1, p2 [, k3 [, k4, k5, k6]] (4, 5 or 8 coefficients; absent
// ones are zero). With x' = x/z, y' = y/z, r^2 = x'^2 + y'^2:
//   radial = (1 + k1 r^2 + k2 r^4 + k3 r^6) / (1 + k4 r^2 + k5 r^4 + k6 r^6)
//   x'' = x' radial + 2 p1 x' y' + p2 (r^2 + 2 x'^2)
//   y'' = y' radial + p1 (r^2 + 2 y'^2) + 2 p2 x' y'
//   u = fx x'' + cx,  v = fy y'' + cy
// A distortion polynomial folds back beyond some radius, where points far outside the field of
// view would land inside the image. The constructor finds the first radius where the radial
// mapping r -> r * radial(r^2) stops increasing (or the denominator reaches zero), scanning
// r in (0, 20]; project() rejects points beyond it and unproject() rejects solutions beyond it.
// Unprojection is Newton's method on the 2x2 distortion Jacobian; it returns nullopt if it does
// not converge to Tolerance<Scalar>::undistort, never an unconverged guess.
#include <array>
#include <cmath>
#include <initializer_list>
#include <limits>
#include <optional>
#include <span>

#include "mvp/camera/camera_model.hpp"
#include "mvp/camera/pinhole.hpp"
#include "mvp/core/error.hpp"
#include "mvp/core/tolerance.hpp"
#include "mvp/core/types.hpp"

namespace mvp {

template <class Scalar_>
class OpenCvRadTan {
 public:
  using Scalar = Scalar_;
  using Vec2 = mvp::Vec2<Scalar>;
  using Vec3 = mvp::Vec3<Scalar>;
  static constexpr std::string_view name = "opencv";
  static constexpr int num_params = 12;  // fx fy cx cy k1 k2 p1 p2 k3 k4 k5 k6
  static constexpr int max_iterations = 50;

  OpenCvRadTan(Scalar fx, Scalar fy, Scalar cx, Scalar cy, std::span<const Scalar> coeffs)
      : fx_(fx), fy_(fy), cx_(cx), cy_(cy) {
    detail::check_intrinsics("OpenCvRadTan", fx, fy, cx, cy);
    if (coeffs.size() != 4 && coeffs.size() != 5 && coeffs.size() != 8)
      detail::fail("OpenCvRadTan: ", coeffs.size(),
                   " distortion coefficients (need 4: k1 k2 p1 p2, 5: + k3, or 8: + k4 k5 k6)");
    d_.fill(Scalar(0));
    for (std::size_t i = 0; i < coeffs.size(); ++i) {
      if (!std::isfinite(coeffs[i]))
        detail::fail("OpenCvRadTan: distortion coefficient ", coeff_name(i), " = ", coeffs[i],
                     " is not finite");
      d_[i] = coeffs[i];
    }
    num_coeffs_ = static_cast<int>(coeffs.size());
    max_r2_ = find_max_r2();
    if (!(max_r2_ >= Scalar(0.01)))
      detail::fail("OpenCvRadTan: the distortion folds at r = ", std::sqrt(max_r2_),
                   " (normalized radius), within 6 degrees of the optical axis");
  }
  OpenCvRadTan(Scalar fx, Scalar fy, Scalar cx, Scalar cy, std::initializer_list<Scalar> coeffs)
      : OpenCvRadTan(fx, fy, cx, cy, std::span<const Scalar>(coeffs.begin(), coeffs.size())) {}

  std::optional<Vec2> project(const Vec3& p_cam) const {
    // z = +inf would otherwise land on (cx, cy) with infinite depth.
    if (!(p_cam.z() > 0 && p_cam.z() < std::numeric_limits<Scalar>::infinity()))
      return std::nullopt;
    const Scalar x = p_cam.x() / p_cam.z(), y = p_cam.y() / p_cam.z();
    const Scalar r2 = x * x + y * y;
    if (!(r2 <= max_r2_)) return std::nullopt;  // also rejects NaN
    const Vec2 d = distort(x, y);
    const Vec2 uv(fx_ * d.x() + cx_, fy_ * d.y() + cy_);
    if (!std::isfinite(uv.x()) || !std::isfinite(uv.y())) return std::nullopt;
    return uv;
  }

  std::optional<Vec3> unproject(const Vec2& uv, Scalar depth) const {
    if (!(depth > 0) || !std::isfinite(depth)) return std::nullopt;
    const auto n = undistort(Vec2((uv.x() - cx_) / fx_, (uv.y() - cy_) / fy_));
    if (!n) return std::nullopt;
    return Vec3(n->x() * depth, n->y() * depth, depth);
  }

  // Normalized distorted coordinates (x'', y'') of normalized undistorted ones (x', y').
  Vec2 distort(Scalar x, Scalar y) const {
    const Scalar r2 = x * x + y * y;
    const Scalar radial = radial_factor(r2);
    const Scalar p1 = d_[2], p2 = d_[3];
    return Vec2(x * radial + 2 * p1 * x * y + p2 * (r2 + 2 * x * x),
                y * radial + p1 * (r2 + 2 * y * y) + 2 * p2 * x * y);
  }

  // Inverse of distort() by Newton's method; nullopt if it does not converge or the solution
  // lies beyond the monotonic radius.
  std::optional<Vec2> undistort(const Vec2& target) const {
    if (!std::isfinite(target.x()) || !std::isfinite(target.y())) return std::nullopt;
    const Scalar p1 = d_[2], p2 = d_[3];
    const Scalar tol = Tolerance<Scalar>::undistort;
    Vec2 x = target;
    for (int it = 0; it < max_iterations; ++it) {
      const Scalar r2 = x.squaredNorm();
      if (!(r2 <= max_r2_)) return std::nullopt;
      const Vec2 residual = distort(x.x(), x.y()) - target;
      if (residual.cwiseAbs().maxCoeff() <= tol * (Scalar(1) + target.cwiseAbs().maxCoeff()))
        return x;
      const Scalar f = radial_factor(r2), df = radial_derivative(r2);
      const Scalar a = f + 2 * x.x() * x.x() * df + 2 * p1 * x.y() + 6 * p2 * x.x();
      const Scalar b = 2 * x.x() * x.y() * df + 2 * p1 * x.x() + 2 * p2 * x.y();
      const Scalar d = f + 2 * x.y() * x.y() * df + 6 * p1 * x.y() + 2 * p2 * x.x();
      const Scalar det = a * d - b * b;
      if (!(std::abs(det) > std::numeric_limits<Scalar>::min())) return std::nullopt;
      const Vec2 step((d * residual.x() - b * residual.y()) / det,
                      (a * residual.y() - b * residual.x()) / det);
      x -= step;
      if (!std::isfinite(x.x()) || !std::isfinite(x.y())) return std::nullopt;
    }
    return std::nullopt;
  }

  // The largest accepted r^2 = (x/z)^2 + (y/z)^2; +inf when the mapping never folds.
  Scalar max_r2() const { return max_r2_; }
  int num_coeffs() const { return num_coeffs_; }
  Scalar fx() const { return fx_; }
  Scalar fy() const { return fy_; }
  Scalar cx() const { return cx_; }
  Scalar cy() const { return cy_; }
  // k1 k2 p1 p2 k3 k4 k5 k6 (zeros for coefficients not given).
  const std::array<Scalar, 8>& coeffs() const { return d_; }

  template <class Scalar2>
  OpenCvRadTan<Scalar2> cast() const {
    std::array<Scalar2, 8> c;
    for (int i = 0; i < 8; ++i)
      c[static_cast<std::size_t>(i)] = Scalar2(d_[static_cast<std::size_t>(i)]);
    return OpenCvRadTan<Scalar2>(
        Scalar2(fx_), Scalar2(fy_), Scalar2(cx_), Scalar2(cy_),
        std::span<const Scalar2>(c.data(), static_cast<std::size_t>(num_coeffs_)));
  }

 private:
  static const char* coeff_name(std::size_t i) {
    static constexpr const char* names[] = {"k1", "k2", "p1", "p2", "k3", "k4", "k5", "k6"};
    return names[i];
  }
  Scalar numerator(Scalar s) const { return 1 + s * (d_[0] + s * (d_[1] + s * d_[4])); }
  Scalar denominator(Scalar s) const { return 1 + s * (d_[5] + s * (d_[6] + s * d_[7])); }
  Scalar radial_factor(Scalar r2) const { return numerator(r2) / denominator(r2); }
  // d radial / d(r^2).
  Scalar radial_derivative(Scalar s) const {
    const Scalar n = numerator(s), dn = d_[0] + s * (2 * d_[1] + 3 * s * d_[4]);
    const Scalar m = denominator(s), dm = d_[5] + s * (2 * d_[6] + 3 * s * d_[7]);
    return (dn * m - n * dm) / (m * m);
  }

  Scalar find_max_r2() const {
    // d/dr [r f(r^2)] = f + 2 r^2 f'(r^2); scanned in double to place the fold reliably.
    constexpr int steps = 20000;
    constexpr double r_end = 20.0;
    for (int i = 1; i <= steps; ++i) {
      const double r = r_end * i / steps, s = r * r;
      const double m = 1 + s * (double(d_[5]) + s * (double(d_[6]) + s * double(d_[7])));
      const double n = 1 + s * (double(d_[0]) + s * (double(d_[1]) + s * double(d_[4])));
      const double dn = double(d_[0]) + s * (2 * double(d_[1]) + 3 * s * double(d_[4]));
      const double dm = double(d_[5]) + s * (2 * double(d_[6]) + 3 * s * double(d_[7]));
      const double slope = n / m + 2 * s * (dn * m - n * dm) / (m * m);
      if (!(m > 0) || !(n / m > 0) || !(slope > 0)) {
        const double r_prev = r_end * (i - 1) / steps;
        return Scalar(r_prev * r_prev);
      }
    }
    return std::numeric_limits<Scalar>::infinity();
  }

  Scalar fx_, fy_, cx_, cy_;
  std::array<Scalar, 8> d_{};
  int num_coeffs_ = 4;
  Scalar max_r2_ = std::numeric_limits<Scalar>::infinity();
};

using OpenCvRadTanf = OpenCvRadTan<float>;
using OpenCvRadTand = OpenCvRadTan<double>;
static_assert(CameraModel<OpenCvRadTanf>);
static_assert(CameraModel<OpenCvRadTand>);

}  // namespace mvp
