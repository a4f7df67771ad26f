#pragma once
// The reference implementation's rules (tianweiy/MVP virtual_gen.py, as DESIGN.md states them),
// written from the rules alone, brute force, in double: the oracle of the parity tests.
#include <Eigen/Core>
#include <Eigen/LU>
#include <cmath>
#include <cstdint>
#include <limits>
#include <utility>
#include <vector>

#include <doctest/doctest.h>

#include "mvp/generator/layout.hpp"
#include "mvp/generator/parity.hpp"
#include "mvp/sampling/given.hpp"

namespace mvp::test {

struct RefCamera {
  double fx, fy, cx, cy;
  int width, height;
  Eigen::Matrix4d cam_from_lidar;
};

struct RefDetection {
  int camera, class_id;
  float score;
  std::vector<std::uint8_t> dense;           // height x width, row-major
  std::vector<std::pair<int, int>> samples;  // integer pixels (x, y)
};

struct RefVirtual {
  Eigen::Vector3d p_lidar;
  int camera, detection, source;
};

struct RefResult {
  std::vector<RefVirtual> virtual_points;
  std::vector<int> painted;                  // ascending
  std::vector<std::vector<float>> features;  // per painted point, K + 1
};

// The reference rules, brute force.
inline RefResult reference(const std::vector<float>& cloud, std::size_t fields,
                           const std::vector<RefCamera>& cams,
                           const std::vector<RefDetection>& dets, int K) {
  const std::size_t n = cloud.size() / fields;
  RefResult r;
  std::vector<std::vector<float>> label(n);  // element-wise max over cameras
  // owner[c][i] = owning detection of point i in camera c (-1 none); pix/z alongside.
  std::vector<std::vector<int>> owner(cams.size(), std::vector<int>(n, -1));
  std::vector<std::vector<std::pair<int, int>>> pix(cams.size(),
                                                    std::vector<std::pair<int, int>>(n));
  std::vector<std::vector<double>> depth(cams.size(), std::vector<double>(n));
  for (std::size_t c = 0; c < cams.size(); ++c) {
    const RefCamera& cam = cams[c];
    for (std::size_t i = 0; i < n; ++i) {
      const Eigen::Vector4d p(cloud[i * fields], cloud[i * fields + 1], cloud[i * fields + 2], 1);
      if (!p.allFinite()) continue;
      const Eigen::Vector4d q = cam.cam_from_lidar * p;
      if (!(q.z() > 0)) continue;
      const double u = cam.fx * q.x() / q.z() + cam.cx, v = cam.fy * q.y() / q.z() + cam.cy;
      const double px = std::floor(u), py = std::floor(v);
      if (!(px > 0 && px < cam.width && py > 0 && py < cam.height)) continue;
      const int x = int(px), y = int(py);
      for (std::size_t d = 0; d < dets.size(); ++d) {  // list order: the first owns it
        if (dets[d].camera != int(c)) continue;
        if (!dets[d].dense[std::size_t(y) * std::size_t(cam.width) + std::size_t(x)]) continue;
        owner[c][i] = int(d);
        pix[c][i] = {x, y};
        depth[c][i] = q.z();
        std::vector<float> f(std::size_t(K) + 1, 0.f);
        f[std::size_t(dets[d].class_id)] = 1;
        f[std::size_t(K)] = dets[d].score;
        if (label[i].empty()) label[i] = f;
        for (std::size_t k = 0; k <= std::size_t(K); ++k) label[i][k] = std::max(label[i][k], f[k]);
        break;
      }
    }
  }
  for (std::size_t i = 0; i < n; ++i)
    if (!label[i].empty()) {
      r.painted.push_back(int(i));
      r.features.push_back(label[i]);
    }
  for (std::size_t c = 0; c < cams.size(); ++c) {
    const RefCamera& cam = cams[c];
    const Eigen::Matrix4d lidar_from_cam = cam.cam_from_lidar.inverse();
    for (std::size_t d = 0; d < dets.size(); ++d) {
      if (dets[d].camera != int(c)) continue;
      for (const auto& [sx, sy] : dets[d].samples) {
        long best = -1;
        double best_sq = std::numeric_limits<double>::infinity();
        for (std::size_t i = 0; i < n; ++i) {
          if (owner[c][i] != int(d)) continue;
          const double dx = pix[c][i].first - sx, dy = pix[c][i].second - sy;
          const double sq = dx * dx + dy * dy;
          if (sq < best_sq) best_sq = sq, best = long(i);  // strict: lowest index wins ties
        }
        if (best < 0) continue;  // the mask owns no point
        const double z = depth[c][std::size_t(best)];
        const Eigen::Vector4d p_cam((sx - cam.cx) / cam.fx * z, (sy - cam.cy) / cam.fy * z, z, 1);
        r.virtual_points.push_back({(lidar_from_cam * p_cam).head<3>(), int(c), int(d), int(best)});
      }
    }
  }
  return r;
}

// A scene in the oracle's terms: cloud x y z intensity (4 floats per point), cameras,
// detections with dense masks and integer sample pixels, in list order.
struct ParityScene {
  std::vector<float> cloud;  // x y z intensity
  std::vector<RefCamera> cams;
  std::vector<RefDetection> dets;
};

// Runs the parity preset with Given samples on `s` and checks it against reference() point by
// point: same virtual points in the same order with the same depth source (xyz within
// tol_abs + tol_rel * |p|), the same painted indices and features, and the 14/15-column
// layouts. Returns the generator's output for further checks.
template <class Scalar>
mvp::GeneratorOutput<Scalar> check_parity(const ParityScene& s, double tol_abs, double tol_rel) {
  using Model = mvp::Pinhole<Scalar>;
  std::vector<mvp::Camera<Model>> cams;
  for (const RefCamera& c : s.cams)
    cams.emplace_back(Model(Scalar(c.fx), Scalar(c.fy), Scalar(c.cx), Scalar(c.cy)),
                      mvp::Rigid3<Scalar>::from_matrix(c.cam_from_lidar.cast<Scalar>()),
                      mvp::ImageSize{c.width, c.height});
  std::vector<mvp::Detection> dets;
  std::vector<int> det_of;
  std::vector<Scalar> us, vs;
  for (std::size_t d = 0; d < s.dets.size(); ++d) {
    const RefDetection& r = s.dets[d];
    const RefCamera& c = s.cams[std::size_t(r.camera)];
    mvp::Detection det;
    det.camera = r.camera;
    det.class_id = r.class_id;
    det.score = r.score;
    det.mask =
        mvp::InstanceMask::from_binary(r.dense.data(), {c.width, c.height}, std::size_t(c.width));
    dets.push_back(std::move(det));
    for (const auto& [x, y] : r.samples) {
      det_of.push_back(int(d));
      us.push_back(Scalar(x));
      vs.push_back(Scalar(y));
    }
  }
  const auto given = mvp::GivenSamples<Scalar>::from_rows(det_of, us, vs, dets.size());
  const auto gen = mvp::make_parity_generator_with<Model>(mvp::GivenSampler<Scalar>(given));
  mvp::GeneratorWorkspace<Scalar> ws;
  mvp::GeneratorOutput<Scalar> out;
  const auto cloud = mvp::PointCloudView::interleaved(s.cloud.data(), s.cloud.size() / 4, 4);
  gen.generate(cloud, std::span<const mvp::Camera<Model>>(cams), dets, ws, out);

  const RefResult ref = reference(s.cloud, 4, s.cams, s.dets, 10);
  REQUIRE(out.virtual_points.size() == ref.virtual_points.size());
  for (std::size_t i = 0; i < ref.virtual_points.size(); ++i) {
    const auto& a = out.virtual_points[i];
    const auto& b = ref.virtual_points[i];
    REQUIRE(a.camera == b.camera);
    REQUIRE(a.detection == b.detection);
    REQUIRE(a.source == b.source);
    const double err = (a.p_lidar.template cast<double>() - b.p_lidar).norm();
    CHECK(err <= tol_abs + tol_rel * b.p_lidar.norm());
  }
  REQUIRE(out.painted_index.size() == ref.painted.size());
  for (std::size_t i = 0; i < ref.painted.size(); ++i) {
    REQUIRE(out.painted_index[i] == ref.painted[i]);
    const auto f = out.painted_feature(i);
    for (std::size_t k = 0; k < 11; ++k) REQUIRE(f[k] == ref.features[i][k]);
  }
  // The 14- and 15-column layouts.
  std::vector<float> rows;
  CHECK(mvp::virtual_rows(out, rows) == 14);
  CHECK(rows.size() == 14 * ref.virtual_points.size());
  for (std::size_t i = 0; i < ref.virtual_points.size(); ++i) {
    const auto& b = ref.virtual_points[i];
    CHECK(std::abs(rows[14 * i] - b.p_lidar.x()) <= tol_abs + tol_rel * b.p_lidar.norm() + 1e-5);
    const RefDetection& d = s.dets[std::size_t(b.detection)];
    for (int k = 0; k < 10; ++k) CHECK(rows[14 * i + 3 + std::size_t(k)] == float(k == d.class_id));
    CHECK(rows[14 * i + 13] == d.score);
  }
  CHECK(mvp::painted_rows(out, cloud, 4, rows) == 15);
  for (std::size_t i = 0; i < ref.painted.size(); ++i)
    for (std::size_t f = 0; f < 4; ++f)
      CHECK(rows[15 * i + f] == s.cloud[4 * std::size_t(ref.painted[i]) + f]);
  return out;
}

}  // namespace mvp::test
