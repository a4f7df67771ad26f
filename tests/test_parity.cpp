// Parity: the parity preset (ReferencePixels, FirstOwner, Nearest on integer pixels, max paint
// merge) with Given samples equals an independent brute-force implementation of the reference
// rules (tianweiy/MVP virtual_gen.py, as written down in DESIGN.md), written here in double
// from the rules alone.
#include <doctest/doctest.h>

#include <Eigen/Geometry>
#include <Eigen/LU>
#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include "mvp/generator/layout.hpp"
#include "mvp/generator/parity.hpp"
#include "mvp/sampling/given.hpp"
#include "support/reference_rules.hpp"

namespace {

using namespace mvp::test;

// A random scene whose projections all stay at least `margin` pixels away from integer pixel
// boundaries, so that float rounding cannot move a projection to another pixel.
ParityScene random_scene(std::uint32_t seed, double margin) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> uni(0, 1);
  ParityScene s;
  const int num_cams = 3;
  for (int c = 0; c < num_cams; ++c) {
    RefCamera cam;
    cam.width = 160 + 40 * c;
    cam.height = 120 + 20 * c;
    cam.fx = 100 + 40 * uni(rng);
    cam.fy = cam.fx * (0.9 + 0.2 * uni(rng));
    cam.cx = cam.width / 2.0 + 10 * (uni(rng) - 0.5);
    cam.cy = cam.height / 2.0 + 10 * (uni(rng) - 0.5);
    // Camera c looks along lidar yaw 50 * c degrees (overlapping fields of view).
    const double yaw = (50.0 * c) * M_PI / 180;
    Eigen::Matrix3d lidar_from_cam_r;
    const Eigen::Vector3d fwd(std::cos(yaw), std::sin(yaw), 0),
        right(std::sin(yaw), -std::cos(yaw), 0), down(0, 0, -1);
    lidar_from_cam_r.col(0) = right;
    lidar_from_cam_r.col(1) = down;
    lidar_from_cam_r.col(2) = fwd;
    Eigen::Matrix4d lidar_from_cam = Eigen::Matrix4d::Identity();
    lidar_from_cam.topLeftCorner<3, 3>() = lidar_from_cam_r;
    lidar_from_cam.topRightCorner<3, 1>() = Eigen::Vector3d(0.5 * uni(rng), 0.3 * uni(rng), 0.2);
    cam.cam_from_lidar = lidar_from_cam.inverse();
    s.cams.push_back(cam);
  }
  auto near_boundary = [&](const Eigen::Vector3d& p) {
    for (const RefCamera& cam : s.cams) {
      const Eigen::Vector4d q = cam.cam_from_lidar * Eigen::Vector4d(p.x(), p.y(), p.z(), 1);
      if (std::abs(q.z()) < 1e-2) return true;
      if (q.z() <= 0) continue;
      const double u = cam.fx * q.x() / q.z() + cam.cx, v = cam.fy * q.y() / q.z() + cam.cy;
      if (std::abs(u - std::round(u)) < margin || std::abs(v - std::round(v)) < margin) return true;
    }
    return false;
  };
  while (s.cloud.size() < 4 * 6000) {
    // Points at 1..40 m all around, most in front of the cameras.
    const double az = (uni(rng) * 200 - 60) * M_PI / 180, r = 1 + 39 * uni(rng);
    const Eigen::Vector3d p(r * std::cos(az), r * std::sin(az), -1.5 + 3 * uni(rng));
    if (near_boundary(p)) continue;
    s.cloud.insert(s.cloud.end(), {float(p.x()), float(p.y()), float(p.z()), float(uni(rng))});
    if (near_boundary(Eigen::Vector3d(s.cloud[s.cloud.size() - 4], s.cloud[s.cloud.size() - 3],
                                      s.cloud[s.cloud.size() - 2])))
      s.cloud.resize(s.cloud.size() - 4);  // the float32-rounded point moved too close
  }
  // Duplicates and non-finite points.
  for (int i = 0; i < 50; ++i)
    for (int f = 0; f < 4; ++f) s.cloud.push_back(s.cloud[std::size_t(4 * (i * 37) + f)]);
  const float nan = std::numeric_limits<float>::quiet_NaN(),
              inf = std::numeric_limits<float>::infinity();
  s.cloud.insert(s.cloud.end(), {nan, 1, 1, 0, 1, inf, 1, 0, 5, 0, -inf, 0});

  // Masks: rectangles and ellipses, overlapping; a 1-pixel mask; a mask with no points (tiny,
  // in a corner); detections in score order per camera, cameras interleaved in the list.
  for (int c = 0; c < num_cams; ++c) {
    const RefCamera& cam = s.cams[std::size_t(c)];
    const int count = 2 + int(uni(rng) * 5);
    for (int m = 0; m < count + 2; ++m) {
      RefDetection d;
      d.camera = c;
      d.class_id = int(uni(rng) * 10);
      d.score = float(1.0 - 0.1 * m - 0.01 * c);
      d.dense.assign(std::size_t(cam.width) * std::size_t(cam.height), 0);
      if (m == count) {
        d.dense[std::size_t(cam.height / 2) * std::size_t(cam.width) + std::size_t(cam.width / 2)] =
            1;
      } else if (m == count + 1) {
        d.dense[std::size_t(cam.width) + 1] = 1;  // pixel (1, 1)
      } else {
        const double x0 = uni(rng) * cam.width, y0 = uni(rng) * cam.height;
        const double rx = 5 + uni(rng) * cam.width / 3, ry = 5 + uni(rng) * cam.height / 3;
        const bool ellipse = m % 2 == 1;
        for (int y = 0; y < cam.height; ++y)
          for (int x = 0; x < cam.width; ++x) {
            const double dx = (x - x0) / rx, dy = (y - y0) / ry;
            const bool in =
                ellipse ? dx * dx + dy * dy <= 1 : std::abs(dx) <= 1 && std::abs(dy) <= 1;
            d.dense[std::size_t(y) * std::size_t(cam.width) + std::size_t(x)] = in;
          }
      }
      std::vector<std::pair<int, int>> pixels;
      for (int y = 0; y < cam.height; ++y)
        for (int x = 0; x < cam.width; ++x)
          if (d.dense[std::size_t(y) * std::size_t(cam.width) + std::size_t(x)])
            pixels.push_back({x, y});
      if (pixels.empty()) continue;
      for (int k = 0; k < 30; ++k)
        d.samples.push_back(pixels[std::size_t(uni(rng) * double(pixels.size())) % pixels.size()]);
      s.dets.push_back(std::move(d));
    }
  }
  // Interleave cameras in the list (stable per camera), so the output's camera-major order is
  // exercised.
  std::stable_sort(s.dets.begin(), s.dets.end(),
                   [](const RefDetection& a, const RefDetection& b) { return a.score > b.score; });
  return s;
}

}  // namespace

TEST_CASE_TEMPLATE("parity preset equals a brute-force reference on random scenes", Scalar, float,
                   double) {
  const double tol_abs = std::is_same_v<Scalar, float> ? 2e-4 : 1e-9;
  const double tol_rel = std::is_same_v<Scalar, float> ? 2e-6 : 1e-12;
  for (std::uint32_t seed : {1u, 2u, 3u, 4u, 5u}) {
    CAPTURE(seed);
    const auto out = check_parity<Scalar>(random_scene(seed, 1e-3), tol_abs, tol_rel);
    // The scenes exercise what they should.
    CHECK(out.totals.non_finite_points == 3);
    CHECK(out.totals.empty_frustums > 0);
    CHECK(!out.virtual_points.empty());
    CHECK(!out.painted_index.empty());
  }
}
