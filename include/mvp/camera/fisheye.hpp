#pragma once
// Equidistant fisheye camera (Kannala-Brandt with four coefficients, OpenCV's cv::fisheye
// model without skew). Parameters: fx, fy, cx, cy, k1, k2, k3, k4. With theta the angle between
// the ray and the optical axis:
//   theta_d = theta (1 + k1 theta^2 + k2 theta^4 + k3 theta^6 + k4 theta^8)
//   u = fx theta_d x / r + cx,  v = fy theta_d y / r + cy,  r = sqrt(x^2 + y^2)
// theta = atan2(r, z), so points beyond 90 degrees (z < 0) project too, up to theta_max: the
// first angle in (0, pi] where theta_d stops increasing (the model is invertible below it).
// For z > 0 this equals OpenCV's theta = atan(r / z). unproject(uv, depth) returns the point
// with camera z == depth, so a ray beyond 90 degrees needs a negative depth.
#include <array>
#include <cmath>
#include <initializer_list>
#include <numbers>
#include <optional>
#include <span>

#include "mvp/camera/camera_model.hpp"
#include "mvp/camera/pinhole.hpp"
#include "mvp/core/error.hpp"
#include "mvp/core/tolerance.hpp"
#include "mvp/core/types.hpp"

namespace mvp {

template <class Scalar_>
class Fisheye {
 public:
  using Scalar = Scalar_;
  using Vec2 = mvp::Vec2<Scalar>;
  using Vec3 = mvp::Vec3<Scalar>;
  static constexpr std::string_view name = "fisheye";
  static constexpr int num_params = 8;  // fx fy cx cy k1 k2 k3 k4
  static constexpr int max_iterations = 50;

  Fisheye(Scalar fx, Scalar fy, Scalar cx, Scalar cy, std::span<const Scalar> k)
      : fx_(fx), fy_(fy), cx_(cx), cy_(cy) {
    detail::check_intrinsics("Fisheye", fx, fy, cx, cy);
    if (k.size() != 4)
      detail::fail("Fisheye: ", k.size(), " distortion coefficients (need exactly 4: k1 k2 k3 k4)");
    for (std::size_t i = 0; i < 4; ++i) {
      if (!std::isfinite(k[i]))
        detail::fail("Fisheye: distortion coefficient k", i + 1, " = ", k[i], " is not finite");
      k_[i] = k[i];
    }
    theta_max_ = find_theta_max();
    if (!(theta_max_ >= Scalar(0.1)))
      detail::fail("Fisheye: theta_d(theta) stops increasing at theta = ", theta_max_,
                   " rad; the coefficients do not describe an invertible lens");
    theta_d_max_ = theta_d(theta_max_);
  }
  Fisheye(Scalar fx, Scalar fy, Scalar cx, Scalar cy, std::initializer_list<Scalar> k)
      : Fisheye(fx, fy, cx, cy, std::span<const Scalar>(k.begin(), k.size())) {}

  std::optional<Vec2> project(const Vec3& p_cam) const {
    const Scalar x = p_cam.x(), y = p_cam.y(), z = p_cam.z();
    if (!std::isfinite(x) || !std::isfinite(y) || !std::isfinite(z)) return std::nullopt;
    const Scalar r = std::hypot(x, y);
    if (r == 0 && !(z > 0)) return std::nullopt;  // on the axis behind, or the origin
    const Scalar theta = std::atan2(r, z);
    if (theta > theta_max_) return std::nullopt;
    // theta_d / r is finite for r > 0; on the axis (r = 0, z > 0) the point is the centre.
    const Scalar scale = r > 0 ? theta_d(theta) / r : Scalar(0);
    return Vec2(fx_ * x * scale + cx_, fy_ * y * scale + cy_);
  }

  std::optional<Vec3> unproject(const Vec2& uv, Scalar depth) const {
    if (!std::isfinite(depth) || depth == 0) return std::nullopt;
    const Scalar mx = (uv.x() - cx_) / fx_, my = (uv.y() - cy_) / fy_;
    if (!std::isfinite(mx) || !std::isfinite(my)) return std::nullopt;
    const Scalar td = std::hypot(mx, my);
    const auto theta = solve_theta(td);
    if (!theta) return std::nullopt;
    const Scalar c = std::cos(*theta);
    const Scalar scale = depth / c;  // distance along the unit ray
    if (!(scale > 0) || !std::isfinite(scale)) return std::nullopt;
    const Scalar s = std::sin(*theta);
    const Scalar ux = td > 0 ? s * mx / td : Scalar(0), uy = td > 0 ? s * my / td : Scalar(0);
    return Vec3(ux * scale, uy * scale, depth);
  }

  // theta_d(theta), the published polynomial.
  Scalar theta_d(Scalar theta) const {
    const Scalar t2 = theta * theta;
    return theta * (1 + t2 * (k_[0] + t2 * (k_[1] + t2 * (k_[2] + t2 * k_[3]))));
  }
  Scalar theta_max() const { return theta_max_; }
  Scalar fx() const { return fx_; }
  Scalar fy() const { return fy_; }
  Scalar cx() const { return cx_; }
  Scalar cy() const { return cy_; }
  const std::array<Scalar, 4>& coeffs() const { return k_; }

  template <class Scalar2>
  Fisheye<Scalar2> cast() const {
    return Fisheye<Scalar2>(Scalar2(fx_), Scalar2(fy_), Scalar2(cx_), Scalar2(cy_),
                            {Scalar2(k_[0]), Scalar2(k_[1]), Scalar2(k_[2]), Scalar2(k_[3])});
  }

 private:
  Scalar slope(Scalar theta) const {
    const Scalar t2 = theta * theta;
    return 1 + t2 * (3 * k_[0] + t2 * (5 * k_[1] + t2 * (7 * k_[2] + t2 * 9 * k_[3])));
  }

  Scalar find_theta_max() const {
    constexpr int steps = 10000;
    const double pi = std::numbers::pi;
    for (int i = 1; i <= steps; ++i) {
      const double t = pi * i / steps, t2 = t * t;
      const double s =
          1 + t2 * (3 * double(k_[0]) +
                    t2 * (5 * double(k_[1]) + t2 * (7 * double(k_[2]) + t2 * 9 * double(k_[3]))));
      if (!(s > 0)) return Scalar(pi * (i - 1) / steps);
    }
    return Scalar(pi);
  }

  // The theta in [0, theta_max] with theta_d(theta) == td: safeguarded Newton (bisection keeps
  // the bracket, theta_d is increasing on it).
  std::optional<Scalar> solve_theta(Scalar td) const {
    if (td == 0) return Scalar(0);
    if (!(td <= theta_d_max_)) return std::nullopt;
    Scalar lo = 0, hi = theta_max_, theta = std::min(td, theta_max_);
    const Scalar tol = Tolerance<Scalar>::undistort;
    for (int it = 0; it < max_iterations; ++it) {
      const Scalar f = theta_d(theta) - td;
      if (std::abs(f) <= tol * (1 + td)) return theta;
      if (f > 0)
        hi = theta;
      else
        lo = theta;
      Scalar next = theta - f / slope(theta);
      if (!(next > lo && next < hi)) next = (lo + hi) / 2;
      theta = next;
    }
    return std::nullopt;
  }

  Scalar fx_, fy_, cx_, cy_;
  std::array<Scalar, 4> k_{};
  Scalar theta_max_ = 0, theta_d_max_ = 0;
};

using Fisheyef = Fisheye<float>;
using Fisheyed = Fisheye<double>;
static_assert(CameraModel<Fisheyef>);
static_assert(CameraModel<Fisheyed>);

}  // namespace mvp
