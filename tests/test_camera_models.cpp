// Camera models: round trips over every case of every model of mvp::CameraModels (one templated
// body each, float and double), distortion values against the published formulas written out
// by hand, domain limits (fold radius, theta_max) and parameter validation.
#include <doctest/doctest.h>

#include <array>
#include <cmath>
#include <functional>
#include <limits>
#include <numbers>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include "mvp/camera/fisheye.hpp"
#include "mvp/camera/models.hpp"
#include "mvp/camera/opencv.hpp"
#include "mvp/camera/pinhole.hpp"
#include "support/list_cases.hpp"

// Every member of every model compiles for both precisions.
template class mvp::Pinhole<float>;
template class mvp::Pinhole<double>;
template class mvp::OpenCvRadTan<float>;
template class mvp::OpenCvRadTan<double>;
template class mvp::Fisheye<float>;
template class mvp::Fisheye<double>;

namespace {

constexpr double pi = std::numbers::pi;

// Test-side tolerances per precision. Float: pixel coordinates near 1600 have a float spacing
// of 1.2e-4 px and iterative undistortion stops at 1e-6 in normalized coordinates (~1e-3 px at
// f = 1266), so 1e-2 px; a wrong formula is off by whole pixels. Double: 1e-6 px.
template <class S>
struct TestTol;
template <>
struct TestTol<float> {
  static constexpr double px = 1e-2;
  static constexpr double rel = 2e-5;  // 3D error relative to the point's range
};
template <>
struct TestTol<double> {
  static constexpr double px = 1e-6;
  static constexpr double rel = 1e-9;
};

std::string message_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const mvp::Error& e) {
    return e.what();
  }
  return "";
}

// ---------------------------------------------------------------------------------------------
// Model cases for the templated round trip. Each names a model, an image whose every pixel
// lies inside the model's valid domain, and the largest off-axis angle of 3D test points.

template <class S>
struct PinholeCase {
  using Scalar = S;
  using Model = mvp::Pinhole<S>;
  static Model make() { return Model(S(1266.4), S(1260.1), S(816.3), S(491.5)); }
  static constexpr mvp::ImageSize size{1600, 900};
  static constexpr double max_angle_deg = 60;
  static constexpr bool sees_behind = false;
  static constexpr bool perspective = true;
};

template <class S>
struct OpenCv4Case {
  using Scalar = S;
  using Model = mvp::OpenCvRadTan<S>;
  static Model make() {
    return Model(S(1266.4), S(1266.4), S(816.3), S(491.5),
                 {S(-0.1), S(0.02), S(0.001), S(-0.0005)});
  }
  static constexpr mvp::ImageSize size{1600, 900};
  static constexpr double max_angle_deg = 45;
  static constexpr bool sees_behind = false;
  static constexpr bool perspective = true;
};

template <class S>
struct OpenCv5Case {
  using Scalar = S;
  using Model = mvp::OpenCvRadTan<S>;
  static Model make() {
    return Model(S(700), S(705), S(640), S(360),
                 {S(-0.28), S(0.07), S(0.0002), S(-0.0001), S(0.01)});
  }
  static constexpr mvp::ImageSize size{1280, 720};
  static constexpr double max_angle_deg = 55;
  static constexpr bool sees_behind = false;
  static constexpr bool perspective = true;
};

// Rational model (k4..k6); its radial mapping folds at r = 1.57 (57.5 degrees).
template <class S>
struct OpenCv8Case {
  using Scalar = S;
  using Model = mvp::OpenCvRadTan<S>;
  static Model make() {
    return Model(S(1266.4), S(1266.4), S(816.3), S(491.5),
                 {S(0.5), S(-0.1), S(0.001), S(0.0005), S(0.01), S(0.8), S(-0.05), S(0.02)});
  }
  static constexpr mvp::ImageSize size{1600, 900};
  static constexpr double max_angle_deg = 45;
  static constexpr bool sees_behind = false;
  static constexpr bool perspective = true;
};

// theta_max = pi for these coefficients; the image corners are at 1.31 rad.
template <class S>
struct FisheyeCase {
  using Scalar = S;
  using Model = mvp::Fisheye<S>;
  static Model make() {
    return Model(S(700), S(700), S(800), S(450), {S(-0.01), S(0.005), S(-0.001), S(0.0002)});
  }
  static constexpr mvp::ImageSize size{1600, 900};
  static constexpr double max_angle_deg = 85;
  static constexpr bool sees_behind = false;
  static constexpr bool perspective = false;
};

// A lens that sees beyond 90 degrees: theta_d(theta) = theta (1 + 0.01 theta^2 - 0.002 theta^4
// - 0.0002 theta^8) increases up to theta_max = 2.18 rad (125 degrees), theta_d = 1.963. The
// image corners (800 px from the centre, theta_d = 1.905) see points with z < 0 (114 degrees).
template <class S>
struct FisheyeWideCase {
  using Scalar = S;
  using Model = mvp::Fisheye<S>;
  static constexpr double f = 420, k1 = 0.01, k2 = -0.002, k3 = 0, k4 = -0.0002;
  static Model make() { return Model(S(f), S(f), S(640), S(480), {S(k1), S(k2), S(k3), S(k4)}); }
  static constexpr mvp::ImageSize size{1280, 960};
  static constexpr double max_angle_deg = 120;
  static constexpr bool sees_behind = true;
  static constexpr bool perspective = false;
};

// A pixel of the grid sees beyond 90 degrees iff its radius exceeds theta_d(pi/2), computed here
// from the published polynomial (not by the model).
template <class Case>
bool expected_behind(double u, double v) {
  if constexpr (!Case::sees_behind) {
    (void)u, (void)v;
    return false;
  } else {
    const double t = pi / 2, t2 = t * t;
    const double td_90 = t * (1 + Case::k1 * t2 + Case::k2 * t2 * t2 + Case::k3 * t2 * t2 * t2 +
                              Case::k4 * t2 * t2 * t2 * t2);
    return std::hypot(u - 640, v - 480) / Case::f > td_90;
  }
}

// Pixels on a 9 x 7 grid over [0, W] x [0, H] (corners and edges included) plus pixels one
// pixel inside each corner.
std::vector<std::array<double, 2>> pixel_grid(mvp::ImageSize size) {
  std::vector<std::array<double, 2>> px;
  const double w = size.width, h = size.height;
  for (int j = 0; j <= 6; ++j)
    for (int i = 0; i <= 8; ++i) px.push_back({w * i / 8, h * j / 6});
  for (const double u : {1.0, w - 1})
    for (const double v : {1.0, h - 1}) px.push_back({u, v});
  return px;
}

constexpr std::array<double, 9> depths = {0.5, 1, 2, 5, 10, 20, 35, 50, 100};

}  // namespace

// The cases of each model of the list mvp::CameraModels<S> (camera/models.hpp). The primary
// template is undefined: a model added to the list without cases here is a compile error
// naming it, and the templated tests below run over every case of every listed model.
template <class Model>
struct CasesFor;
template <class S>
struct CasesFor<mvp::Pinhole<S>> {
  using type = mvp::TypeList<PinholeCase<S>>;
};
template <class S>
struct CasesFor<mvp::OpenCvRadTan<S>> {
  using type = mvp::TypeList<OpenCv4Case<S>, OpenCv5Case<S>, OpenCv8Case<S>>;
};
template <class S>
struct CasesFor<mvp::Fisheye<S>> {
  using type = mvp::TypeList<FisheyeCase<S>, FisheyeWideCase<S>>;
};
using ModelCases =
    mvp::test::ListCases<CasesFor, mvp::CameraModels<float>, mvp::CameraModels<double>>;
static_assert(std::tuple_size_v<ModelCases> >= 2 * mvp::CameraModels<float>::size);

TEST_CASE_TEMPLATE_DEFINE("project(unproject(uv, d)) == uv over the whole image and 0.5..100 m",
                          Case, round_trip_pixels) {
  using S = typename Case::Scalar;
  using Vec2 = mvp::Vec2<S>;
  const auto model = Case::make();
  std::size_t behind = 0, expected_behind_count = 0;
  for (const auto& [u, v] : pixel_grid(Case::size)) {
    const Vec2 uv(static_cast<S>(u), static_cast<S>(v));
    for (const double d : depths) {
      CAPTURE(u);
      CAPTURE(v);
      CAPTURE(d);
      const bool want_behind = expected_behind<Case>(u, v);
      expected_behind_count += want_behind;
      const S depth = want_behind ? S(-d) : S(d);
      const auto p = model.unproject(uv, depth);
      REQUIRE(p.has_value());
      // The ray has exactly one point at |z| = d: the other sign must fail.
      CHECK_FALSE(model.unproject(uv, -depth).has_value());
      behind += p->z() < 0;
      CHECK(p->z() == depth);
      const auto back = model.project(*p);
      REQUIRE(back.has_value());
      CHECK(std::abs(double(back->x()) - u) <= TestTol<S>::px);
      CHECK(std::abs(double(back->y()) - v) <= TestTol<S>::px);
      // And unproject(project(p)) == p, relative to the range.
      const auto again = model.unproject(*back, p->z());
      REQUIRE(again.has_value());
      CHECK(double((*again - *p).norm()) <= TestTol<S>::rel * double(p->norm()));
    }
  }
  CHECK(behind == expected_behind_count);
  if (Case::sees_behind) CHECK(behind > 0);
}
TEST_CASE_TEMPLATE_APPLY(round_trip_pixels, ModelCases);

TEST_CASE_TEMPLATE_DEFINE("unproject(project(p), p.z) == p for points at 0.5..100 m", Case,
                          round_trip_points) {
  using S = typename Case::Scalar;
  using Vec3 = mvp::Vec3<S>;
  const auto model = Case::make();
  for (const unsigned seed : {1u, 2u, 3u}) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> angle(0, Case::max_angle_deg * pi / 180);
    std::uniform_real_distribution<double> azimuth(-pi, pi);
    std::size_t behind = 0;
    for (int i = 0; i < 300; ++i) {
      const double theta = angle(rng), phi = azimuth(rng);
      const double d = depths[static_cast<std::size_t>(i) % depths.size()];
      // The point at distance d along the ray (theta, phi); z < 0 beyond 90 degrees.
      const Vec3 p(S(d * std::sin(theta) * std::cos(phi)), S(d * std::sin(theta) * std::sin(phi)),
                   S(d * std::cos(theta)));
      CAPTURE(seed);
      CAPTURE(theta);
      CAPTURE(d);
      behind += p.z() < 0;
      const auto uv = model.project(p);
      REQUIRE(uv.has_value());
      const auto back = model.unproject(*uv, p.z());
      REQUIRE(back.has_value());
      CHECK(back->z() == p.z());
      // The direction is recovered to the angular tolerance; the point itself, found at the
      // given z, is off by that angle times d / |cos theta| (ill-conditioned near 90 degrees,
      // where a ray barely changes z).
      CHECK(double((back->normalized() - p.normalized()).norm()) <= TestTol<S>::rel);
      if (std::abs(std::cos(theta)) > 0.02)
        CHECK(double((*back - p).norm()) <=
              TestTol<S>::rel * d / std::min(1.0, std::abs(std::cos(theta))));
    }
    CHECK((behind > 0) == Case::sees_behind);
  }
}
TEST_CASE_TEMPLATE_APPLY(round_trip_points, ModelCases);

TEST_CASE_TEMPLATE_DEFINE("every model rejects non-finite input and (perspective ones) z <= 0",
                          Case, rejects_bad_input) {
  using S = typename Case::Scalar;
  using Vec2 = mvp::Vec2<S>;
  using Vec3 = mvp::Vec3<S>;
  const auto model = Case::make();
  const S nan = std::numeric_limits<S>::quiet_NaN(), inf = std::numeric_limits<S>::infinity();
  for (const Vec3& p : {Vec3(nan, 0, 1), Vec3(0, nan, 1), Vec3(0, 0, nan), Vec3(inf, 0, 1),
                        Vec3(0, -inf, 1), Vec3(0, 0, inf), Vec3(0, 0, 0), Vec3(0, 0, -1)})
    CHECK_FALSE(model.project(p).has_value());
  if (Case::perspective) CHECK_FALSE(model.project(Vec3(S(0.1), S(0.1), S(-1))).has_value());
  const Vec2 centre(S(Case::size.width / 2), S(Case::size.height / 2));
  CHECK_FALSE(model.unproject(Vec2(nan, 10), S(1)).has_value());
  CHECK_FALSE(model.unproject(Vec2(10, inf), S(1)).has_value());
  CHECK_FALSE(model.unproject(centre, nan).has_value());
  CHECK_FALSE(model.unproject(centre, inf).has_value());
  CHECK_FALSE(model.unproject(centre, S(0)).has_value());
  CHECK_FALSE(model.unproject(centre, S(-1)).has_value());  // the centre ray is always in front
}
TEST_CASE_TEMPLATE_APPLY(rejects_bad_input, ModelCases);

TEST_CASE_TEMPLATE_DEFINE("cast<>() keeps every parameter", Case, cast_keeps_parameters) {
  using S = typename Case::Scalar;
  using Other = std::conditional_t<std::is_same_v<S, float>, double, float>;
  const auto model = Case::make();
  const auto other = model.template cast<Other>();
  // S -> Other -> S: exact for float -> double -> float, rounded to float for the other way.
  const auto back = other.template cast<S>();
  const auto via = [](S x) { return S(Other(x)); };
  CHECK(back.fx() == via(model.fx()));
  CHECK(back.fy() == via(model.fy()));
  CHECK(back.cx() == via(model.cx()));
  CHECK(back.cy() == via(model.cy()));
  CHECK(other.fx() == Other(model.fx()));
  CHECK(other.cy() == Other(model.cy()));
  const mvp::Vec3<S> p(S(0.3), S(-0.2), S(2));
  const auto a = model.project(p), b = other.project(p.template cast<Other>());
  REQUIRE(a.has_value());
  REQUIRE(b.has_value());
  CHECK(std::abs(double(a->x()) - double(b->x())) <= TestTol<float>::px);
  CHECK(std::abs(double(a->y()) - double(b->y())) <= TestTol<float>::px);
  if constexpr (!std::is_same_v<typename Case::Model, mvp::Pinhole<S>>) {
    for (std::size_t i = 0; i < model.coeffs().size(); ++i)
      CHECK(back.coeffs()[i] == via(model.coeffs()[i]));
  }
  if constexpr (std::is_same_v<typename Case::Model, mvp::OpenCvRadTan<S>>)
    CHECK(back.num_coeffs() == model.num_coeffs());
}
TEST_CASE_TEMPLATE_APPLY(cast_keeps_parameters, ModelCases);

// ---------------------------------------------------------------------------------------------
// Published formulas, written out term by term in double (OpenCV's camera-calibration docs for
// the radial-tangential / rational model, cv::fisheye for the equidistant model).

namespace {

struct RadTanParams {
  double fx, fy, cx, cy;
  double k1, k2, p1, p2, k3, k4, k5, k6;
};

std::array<double, 2> opencv_by_hand(const RadTanParams& c, double X, double Y, double Z) {
  const double xp = X / Z;
  const double yp = Y / Z;
  const double r2 = xp * xp + yp * yp;
  const double r4 = r2 * r2;
  const double r6 = r4 * r2;
  const double num = 1 + c.k1 * r2 + c.k2 * r4 + c.k3 * r6;
  const double den = 1 + c.k4 * r2 + c.k5 * r4 + c.k6 * r6;
  const double xpp = xp * num / den + 2 * c.p1 * xp * yp + c.p2 * (r2 + 2 * xp * xp);
  const double ypp = yp * num / den + c.p1 * (r2 + 2 * yp * yp) + 2 * c.p2 * xp * yp;
  return {c.fx * xpp + c.cx, c.fy * ypp + c.cy};
}

struct FisheyeParams {
  double fx, fy, cx, cy, k1, k2, k3, k4;
};

// cv::fisheye: a = x/z, b = y/z, r = sqrt(a^2 + b^2), theta = atan(r), theta_d = theta (1 + k1
// theta^2 + k2 theta^4 + k3 theta^6 + k4 theta^8), x' = (theta_d / r) a, u = fx x' + cx (alpha =
// 0). For z <= 0, where OpenCV stops, theta is the angle to the optical axis, pi - atan(r/|z|).
std::array<double, 2> fisheye_by_hand(const FisheyeParams& c, double X, double Y, double Z) {
  const double rho = std::sqrt(X * X + Y * Y);
  const double theta = Z > 0 ? std::atan(rho / Z) : pi - std::atan(rho / -Z);
  const double t2 = theta * theta;
  const double t4 = t2 * t2;
  const double t6 = t4 * t2;
  const double t8 = t4 * t4;
  const double theta_d = theta * (1 + c.k1 * t2 + c.k2 * t4 + c.k3 * t6 + c.k4 * t8);
  // x' = theta_d / r * (X / Z) = theta_d * X / rho (the sign of Z cancels).
  return {c.fx * theta_d * X / rho + c.cx, c.fy * theta_d * Y / rho + c.cy};
}

template <class S>
mvp::OpenCvRadTan<S> make_opencv(const RadTanParams& c, int num_coeffs) {
  const std::array<S, 8> all = {S(c.k1), S(c.k2), S(c.p1), S(c.p2),
                                S(c.k3), S(c.k4), S(c.k5), S(c.k6)};
  return mvp::OpenCvRadTan<S>(S(c.fx), S(c.fy), S(c.cx), S(c.cy),
                              std::span<const S>(all.data(), static_cast<std::size_t>(num_coeffs)));
}

}  // namespace

TEST_CASE_TEMPLATE("OpenCvRadTan matches literal values worked out by hand", S, float, double) {
  // fx = fy = 100, c = 0, point (0.3, -0.2, 1): r^2 = 0.13.
  const auto uv_of = [](std::initializer_list<S> k) {
    const mvp::OpenCvRadTan<S> m(S(100), S(100), S(0), S(0), k);
    const auto uv = m.project(mvp::Vec3<S>(S(0.3), S(-0.2), S(1)));
    REQUIRE(uv.has_value());
    return std::array<double, 2>{double(uv->x()), double(uv->y())};
  };
  const double tol = std::is_same_v<S, float> ? 1e-4 : 1e-10;
  // k1 = 0.1: radial = 1.013 -> (30.39, -20.26).
  auto uv = uv_of({S(0.1), S(0), S(0), S(0)});
  CHECK(std::abs(uv[0] - 30.39) < tol);
  CHECK(std::abs(uv[1] + 20.26) < tol);
  // p1 = 0.01: x'' = 0.3 + 2 p1 x y = 0.2988, y'' = -0.2 + p1 (r^2 + 2 y^2) = -0.1979.
  uv = uv_of({S(0), S(0), S(0.01), S(0)});
  CHECK(std::abs(uv[0] - 29.88) < tol);
  CHECK(std::abs(uv[1] + 19.79) < tol);
  // p2 = 0.01: x'' = 0.3 + p2 (r^2 + 2 x^2) = 0.3031, y'' = -0.2 + 2 p2 x y = -0.2012.
  uv = uv_of({S(0), S(0), S(0), S(0.01)});
  CHECK(std::abs(uv[0] - 30.31) < tol);
  CHECK(std::abs(uv[1] + 20.12) < tol);
  // k3 = 1: radial = 1 + 0.13^3 = 1.002197.
  uv = uv_of({S(0), S(0), S(0), S(0), S(1)});
  CHECK(std::abs(uv[0] - 30.06591) < tol);
  CHECK(std::abs(uv[1] + 20.04394) < tol);
  // k4 = 1 (denominator): radial = 1 / 1.13.
  uv = uv_of({S(0), S(0), S(0), S(0), S(0), S(1), S(0), S(0)});
  CHECK(std::abs(uv[0] - 30 / 1.13) < tol);
  CHECK(std::abs(uv[1] + 20 / 1.13) < tol);
}

TEST_CASE_TEMPLATE("OpenCvRadTan (4, 5, 8 coefficients) matches the published formula", S, float,
                   double) {
  const RadTanParams c{1266.4, 1259.8,  816.3,  491.5, -0.31,  0.12,
                       0.0013, -0.0021, -0.025, 0.05,  -0.012, 0.004};
  for (const int n : {4, 5, 8}) {
    RadTanParams used = c;
    if (n < 8) used.k4 = used.k5 = used.k6 = 0;
    if (n < 5) used.k3 = 0;
    const auto model = make_opencv<S>(used, n);
    std::mt19937 rng(static_cast<unsigned>(10 + n));
    std::uniform_real_distribution<double> xy(-0.6, 0.6), z(0.5, 80);
    for (int i = 0; i < 200; ++i) {
      const double Z = z(rng), X = xy(rng) * Z, Y = xy(rng) * Z;
      // The point as the model sees it (rounded to S), then the formula in double.
      const S Xs = S(X), Ys = S(Y), Zs = S(Z);
      const auto want = opencv_by_hand(used, double(Xs), double(Ys), double(Zs));
      const auto got = model.project(mvp::Vec3<S>(Xs, Ys, Zs));
      CAPTURE(n);
      REQUIRE(got.has_value());
      CHECK(std::abs(double(got->x()) - want[0]) <= TestTol<S>::px);
      CHECK(std::abs(double(got->y()) - want[1]) <= TestTol<S>::px);
    }
  }
}

TEST_CASE_TEMPLATE("Fisheye matches cv::fisheye's formula, and its extension beyond 90 degrees", S,
                   float, double) {
  SUBCASE("literal values") {
    // Equidistant (k = 0), f = 100: theta_d = theta. (1, 0, 1): theta = pi/4 -> u = 25 pi.
    const mvp::Fisheye<S> eq(S(100), S(100), S(0), S(0), {S(0), S(0), S(0), S(0)});
    const double tol = std::is_same_v<S, float> ? 1e-4 : 1e-10;
    auto uv = eq.project(mvp::Vec3<S>(S(1), S(0), S(1)));
    REQUIRE(uv.has_value());
    CHECK(std::abs(double(uv->x()) - 25 * pi) < tol);
    CHECK(std::abs(double(uv->y())) < tol);
    // (0, -1, -1): 135 degrees -> v = -75 pi.
    uv = eq.project(mvp::Vec3<S>(S(0), S(-1), S(-1)));
    REQUIRE(uv.has_value());
    CHECK(std::abs(double(uv->x())) < tol);
    CHECK(std::abs(double(uv->y()) + 75 * pi) < tol);
    // k1 = 0.1, (1, 0, 1): theta_d = pi/4 (1 + 0.1 pi^2 / 16).
    const mvp::Fisheye<S> k1(S(100), S(100), S(0), S(0), {S(0.1), S(0), S(0), S(0)});
    uv = k1.project(mvp::Vec3<S>(S(1), S(0), S(1)));
    REQUIRE(uv.has_value());
    CHECK(std::abs(double(uv->x()) - 25 * pi * (1 + 0.1 * pi * pi / 16)) < tol);
  }
  SUBCASE("random points, forward and backward") {
    const FisheyeParams c{420.5, 418.25, 641.5, 479.75, 0.01, -0.002, 0.0003, -0.0002};
    const mvp::Fisheye<S> model(S(c.fx), S(c.fy), S(c.cx), S(c.cy),
                                {S(c.k1), S(c.k2), S(c.k3), S(c.k4)});
    std::mt19937 rng(21);
    std::uniform_real_distribution<double> xy(-3, 3), z(-1.5, 10), s(0.5, 50);
    // theta_d(theta) of these coefficients increases up to theta_max = 2.2462 rad (found
    // numerically outside the test); rays beyond it must be rejected.
    const double theta_max = 2.2462;
    CHECK(std::abs(double(model.theta_max()) - theta_max) < 1e-3);
    std::size_t behind = 0, beyond = 0;
    for (int i = 0; i < 400; ++i) {
      const double scale = s(rng);
      const S X = S(xy(rng) * scale), Y = S(xy(rng) * scale), Z = S(z(rng) * scale);
      const double theta = std::atan2(std::hypot(double(X), double(Y)), double(Z));
      const auto got = model.project(mvp::Vec3<S>(X, Y, Z));
      CAPTURE(theta);
      if (std::abs(theta - theta_max) < 1e-2) continue;
      if (theta > theta_max) {
        ++beyond;
        CHECK_FALSE(got.has_value());
        continue;
      }
      behind += Z < 0;
      const auto want = fisheye_by_hand(c, double(X), double(Y), double(Z));
      REQUIRE(got.has_value());
      CHECK(std::abs(double(got->x()) - want[0]) <= TestTol<S>::px);
      CHECK(std::abs(double(got->y()) - want[1]) <= TestTol<S>::px);
    }
    CHECK(behind > 10);
    CHECK(beyond > 0);
  }
}

TEST_CASE_TEMPLATE("Pinhole matches u = fx x / z + cx", S, float, double) {
  const mvp::Pinhole<S> m(S(721.5377), S(721.5377), S(609.5593), S(172.854));
  std::mt19937 rng(31);
  std::uniform_real_distribution<double> xy(-1, 1), z(0.5, 100);
  for (int i = 0; i < 200; ++i) {
    const S Z = S(z(rng)), X = S(xy(rng) * Z), Y = S(xy(rng) * Z);
    const auto got = m.project(mvp::Vec3<S>(X, Y, Z));
    REQUIRE(got.has_value());
    CHECK(std::abs(double(got->x()) - (721.5377 * double(X) / double(Z) + 609.5593)) <=
          TestTol<S>::px);
    CHECK(std::abs(double(got->y()) - (721.5377 * double(Y) / double(Z) + 172.854)) <=
          TestTol<S>::px);
    const auto p = m.unproject(*got, Z);
    REQUIRE(p.has_value());
    CHECK(std::abs(double(p->x()) - double(X)) <= TestTol<S>::rel * double(Z) * 2);
  }
}

// ---------------------------------------------------------------------------------------------
// Domain limits: a folding polynomial must not map far-away rays into the image, and pixels
// beyond the fold have no ray.

TEST_CASE_TEMPLATE("OpenCvRadTan: strong barrel distortion folds; beyond it nothing converges", S,
                   float, double) {
  // k1 = -0.5: r_d = r (1 - 0.5 r^2) increases up to r = sqrt(2/3) = 0.8165, r_d = 0.5443,
  // and falls back to 0 at r = sqrt(2) (54.7 degrees).
  const mvp::OpenCvRadTan<S> m(S(1000), S(1000), S(800), S(450), {S(-0.5), S(0), S(0), S(0)});
  const double r_fold = std::sqrt(2.0 / 3.0), rd_fold = r_fold * (1 - 0.5 * r_fold * r_fold);
  CHECK(std::abs(std::sqrt(double(m.max_r2())) - r_fold) < 2e-3);  // scanned in steps of 1e-3

  // Just inside the fold: projects and round-trips.
  const mvp::Vec3<S> inside(S(0.8), S(0), S(1));
  const auto uv_in = m.project(inside);
  REQUIRE(uv_in.has_value());
  CHECK(std::abs(double(uv_in->x()) - (800 + 1000 * 0.8 * (1 - 0.5 * 0.64))) <= TestTol<S>::px);
  const auto back = m.unproject(*uv_in, S(1));
  REQUIRE(back.has_value());
  CHECK(std::abs(double(back->x()) - 0.8) < (std::is_same_v<S, float> ? 1e-3 : 1e-8));

  // Beyond the fold the polynomial maps rays back into the image: r = 1.0 -> r_d = 0.5 (u = 1300),
  // r = 1.3 -> r_d = 0.20 (u = 1001), r = 1.5 -> r_d = -0.19 (u = 613, on the other side).
  for (const double r : {0.83, 1.0, 1.3, 1.5}) {
    CAPTURE(r);
    const double rd = r * (1 - 0.5 * r * r);
    const double u = 800 + 1000 * rd;
    REQUIRE((u >= 0 && u < 1600));  // would land in the image
    CHECK_FALSE(m.project(mvp::Vec3<S>(S(r * 10), S(0), S(10))).has_value());
    CHECK_FALSE(m.project(mvp::Vec3<S>(S(0), S(-r * 2), S(2))).has_value());
  }

  CHECK_FALSE(m.project(mvp::Vec3<S>(S(30), S(0), S(10))).has_value());

  // A pixel beyond the folded radius has no ray: unproject reports failure.
  for (const double rd : {rd_fold + 0.01, 0.6, 0.8}) {
    CAPTURE(rd);
    CHECK_FALSE(m.unproject(mvp::Vec2<S>(S(800 + 1000 * rd), S(450)), S(5)).has_value());
    CHECK_FALSE(m.unproject(mvp::Vec2<S>(S(800 - 700 * rd), S(450 + 700 * rd)), S(5)).has_value());
  }
  // undistort() directly as well.
  CHECK_FALSE(m.undistort(mvp::Vec2<S>(S(0.6), S(0))).has_value());
  const auto und = m.undistort(mvp::Vec2<S>(S(0.5), S(0)));
  REQUIRE(und.has_value());
  // r (1 - 0.5 r^2) = 0.5, i.e. (r - 1)(r^2 + r - 1) = 0: r = (sqrt(5) - 1) / 2 below the fold
  // (r = 1 is the solution beyond it).
  CHECK(std::abs(double(und->x()) - (std::sqrt(5.0) - 1) / 2) <
        (std::is_same_v<S, float> ? 1e-5 : 1e-10));
}

TEST_CASE_TEMPLATE("OpenCvRadTan::undistort returns a true inverse or nothing", S, float, double) {
  // Random targets over [-2, 2]^2 for a barrel lens, a rational lens, a KITTI-like lens and a
  // lens with extreme tangential terms (p1 = 0.3, whose mapping folds where the radial scan
  // cannot see it, so Newton fails for many targets): whatever undistort returns must map back
  // onto the target under the published formula.
  const std::vector<RadTanParams> lenses = {
      {1, 1, 0, 0, -0.5, 0, 0, 0, 0, 0, 0, 0},
      {1, 1, 0, 0, 0.5, -0.1, 0.001, 0.0005, 0.01, 0.8, -0.05, 0.02},
      {1, 1, 0, 0, -0.37, 0.2, 0.001, -0.001, -0.07, 0, 0, 0},
      {1, 1, 0, 0, 0, 0, 0.3, -0.2, 0, 0, 0, 0},
  };
  const double tol = std::is_same_v<S, float> ? 2e-5 : 1e-10;
  for (std::size_t l = 0; l < lenses.size(); ++l) {
    CAPTURE(l);
    const auto m = make_opencv<S>(lenses[l], 8);
    std::mt19937 rng(static_cast<unsigned>(40 + l));
    std::uniform_real_distribution<double> t(-2, 2);
    std::size_t solved = 0, failed = 0;
    for (int i = 0; i < 2000; ++i) {
      const mvp::Vec2<S> target(S(t(rng)), S(t(rng)));
      const auto x = m.undistort(target);
      if (!x) {
        ++failed;
        continue;
      }
      ++solved;
      const auto d = opencv_by_hand(lenses[l], double(x->x()), double(x->y()), 1.0);
      CHECK(std::abs(d[0] - double(target.x())) <= tol * (1 + std::abs(double(target.x()))));
      CHECK(std::abs(d[1] - double(target.y())) <= tol * (1 + std::abs(double(target.y()))));
      CHECK(double(x->squaredNorm()) <= double(m.max_r2()));
    }
    CHECK(solved > 100);
    CHECK(failed > 100);  // every lens here leaves part of [-2, 2]^2 unreachable
  }
}

TEST_CASE_TEMPLATE("Fisheye: beyond theta_max project and unproject fail", S, float, double) {
  // theta_max = 2.1796 rad, theta_d_max = 1.9627 (FisheyeWideCase's lens).
  const mvp::Fisheye<S> m(S(420), S(420), S(640), S(480), {S(0.01), S(-0.002), S(0), S(-0.0002)});
  CHECK(std::abs(double(m.theta_max()) - 2.1796) < 1e-3);
  // Points: at 2.1 rad projects, at 2.25 (past the fold, where theta_d falls back to 1.94, and
  // would land at 815 px from the centre) and 3 rad it must not.
  const auto at = [](double theta) {
    return mvp::Vec3<S>(S(std::sin(theta)), S(0), S(std::cos(theta)));
  };
  CHECK(m.project(at(2.1)).has_value());
  CHECK_FALSE(m.project(at(2.25)).has_value());
  CHECK_FALSE(m.project(at(3.0)).has_value());
  CHECK_FALSE(m.project(mvp::Vec3<S>(S(0), S(0), S(-1))).has_value());  // straight behind
  // Pixels beyond theta_d_max * f = 824 px from the centre have no ray at either depth sign.
  for (const double r_px : {830.0, 900.0, 2000.0}) {
    CAPTURE(r_px);
    const mvp::Vec2<S> uv(S(640 + r_px * 0.6), S(480 + r_px * 0.8));
    CHECK_FALSE(m.unproject(uv, S(1)).has_value());
    CHECK_FALSE(m.unproject(uv, S(-1)).has_value());
  }
  // A lens that is monotonic to pi sees everything except the backward axis.
  const mvp::Fisheye<S> full(S(300), S(300), S(0), S(0), {S(0), S(0), S(0), S(0)});
  CHECK(double(full.theta_max()) == doctest::Approx(pi));
  CHECK(full.project(mvp::Vec3<S>(S(0.01), S(0), S(-1))).has_value());
}

// ---------------------------------------------------------------------------------------------
// Parameter validation: mvp::Error whose message names the parameter.

TEST_CASE_TEMPLATE("constructors reject bad intrinsics, naming the parameter", S, float, double) {
  const S nan = std::numeric_limits<S>::quiet_NaN(), inf = std::numeric_limits<S>::infinity();
  struct Bad {
    S fx, fy, cx, cy;
    const char* name;
  };
  const std::vector<Bad> bad = {
      {S(0), S(500), S(1), S(1), "fx"},   {S(-1), S(500), S(1), S(1), "fx"},
      {nan, S(500), S(1), S(1), "fx"},    {inf, S(500), S(1), S(1), "fx"},
      {S(500), S(0), S(1), S(1), "fy"},   {S(500), -inf, S(1), S(1), "fy"},
      {S(500), nan, S(1), S(1), "fy"},    {S(500), S(500), nan, S(1), "cx"},
      {S(500), S(500), inf, S(1), "cx"},  {S(500), S(500), S(1), nan, "cy"},
      {S(500), S(500), S(1), -inf, "cy"},
  };
  for (const Bad& b : bad) {
    CAPTURE(b.name);
    const std::string want = std::string(b.name) + " = ";
    const std::string pin = message_of([&] { (void)mvp::Pinhole<S>(b.fx, b.fy, b.cx, b.cy); });
    CHECK(pin.find("Pinhole") != std::string::npos);
    CHECK(pin.find(want) != std::string::npos);
    const std::string ocv = message_of([&] {
      (void)mvp::OpenCvRadTan<S>(b.fx, b.fy, b.cx, b.cy, {S(0), S(0), S(0), S(0)});
    });
    CHECK(ocv.find("OpenCvRadTan") != std::string::npos);
    CHECK(ocv.find(want) != std::string::npos);
    const std::string fe = message_of([&] {
      (void)mvp::Fisheye<S>(b.fx, b.fy, b.cx, b.cy, {S(0), S(0), S(0), S(0)});
    });
    CHECK(fe.find("Fisheye") != std::string::npos);
    CHECK(fe.find(want) != std::string::npos);
  }
  CHECK(message_of([] { (void)mvp::Pinhole<S>(S(1), S(1), S(-5), S(-5)); }).empty());
}

TEST_CASE_TEMPLATE("constructors reject bad distortion coefficients", S, float, double) {
  const std::vector<S> many = {S(0.01), S(0), S(0), S(0), S(0), S(0), S(0), S(0), S(0)};
  for (const std::size_t n : {0u, 1u, 2u, 3u, 6u, 7u, 9u}) {
    CAPTURE(n);
    const std::string msg = message_of([&] {
      (void)mvp::OpenCvRadTan<S>(S(500), S(500), S(1), S(1), std::span<const S>(many.data(), n));
    });
    CHECK(msg.find(std::to_string(n) + " distortion coefficients") != std::string::npos);
  }
  for (const std::size_t n : {4u, 5u, 8u})
    CHECK(message_of([&] {
            (void)mvp::OpenCvRadTan<S>(S(500), S(500), S(1), S(1),
                                       std::span<const S>(many.data(), n));
          }).empty());
  for (const std::size_t n : {0u, 3u, 5u, 8u}) {
    CAPTURE(n);
    const std::string msg = message_of([&] {
      (void)mvp::Fisheye<S>(S(500), S(500), S(1), S(1), std::span<const S>(many.data(), n));
    });
    CHECK(msg.find(std::to_string(n) + " distortion coefficients") != std::string::npos);
  }

  const S nan = std::numeric_limits<S>::quiet_NaN(), inf = std::numeric_limits<S>::infinity();
  const char* ocv_names[] = {"k1", "k2", "p1", "p2", "k3", "k4", "k5", "k6"};
  for (std::size_t i = 0; i < 8; ++i) {
    std::array<S, 8> k{};
    k[i] = i % 2 ? inf : nan;
    const std::string msg = message_of(
        [&] { (void)mvp::OpenCvRadTan<S>(S(500), S(500), S(1), S(1), std::span<const S>(k)); });
    CAPTURE(msg);
    CHECK(msg.find(std::string("coefficient ") + ocv_names[i] + " = ") != std::string::npos);
  }
  for (std::size_t i = 0; i < 4; ++i) {
    std::array<S, 4> k{};
    k[i] = i % 2 ? -inf : nan;
    const std::string msg = message_of(
        [&] { (void)mvp::Fisheye<S>(S(500), S(500), S(1), S(1), std::span<const S>(k)); });
    CAPTURE(msg);
    CHECK(msg.find("coefficient k" + std::to_string(i + 1) + " = ") != std::string::npos);
  }
  // Coefficients that fold within 6 degrees of the axis describe no usable lens.
  CHECK(message_of([] {
          (void)mvp::OpenCvRadTan<S>(S(500), S(500), S(1), S(1), {S(-100), S(0), S(0), S(0)});
        }).find("folds") != std::string::npos);
  CHECK(message_of([] {
          (void)mvp::Fisheye<S>(S(500), S(500), S(1), S(1), {S(-100), S(0), S(0), S(0)});
        }).find("stops increasing") != std::string::npos);
}

TEST_CASE_TEMPLATE("Pinhole::from_K reads K and rejects skew or a bad last row", S, float, double) {
  mvp::Mat3<S> K;
  K << S(1266.5), S(0), S(816.25), S(0), S(1260.5), S(491.5), S(0), S(0), S(1);
  const auto m = mvp::Pinhole<S>::from_K(K);
  CHECK(m.fx() == S(1266.5));
  CHECK(m.fy() == S(1260.5));
  CHECK(m.cx() == S(816.25));
  CHECK(m.cy() == S(491.5));
  CHECK(m.params() == std::array<S, 4>{S(1266.5), S(1260.5), S(816.25), S(491.5)});
  mvp::Mat3<S> skew = K;
  skew(0, 1) = S(0.5);
  CHECK(message_of([&] { (void)mvp::Pinhole<S>::from_K(skew); }).find("K(0,1) = 0.5") !=
        std::string::npos);
  mvp::Mat3<S> row = K;
  row(2, 2) = S(2);
  CHECK(message_of([&] { (void)mvp::Pinhole<S>::from_K(row); }).find("last row") !=
        std::string::npos);
  mvp::Mat3<S> neg = K;
  neg(0, 0) = S(-1);
  CHECK(message_of([&] { (void)mvp::Pinhole<S>::from_K(neg); }).find("fx = -1") !=
        std::string::npos);
}
