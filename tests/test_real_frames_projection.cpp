// Real frames: the points each camera sees (count and median depth) equal the verified table
// of data/README.md, and the nuScenes motion-compensated cam_from_lidar is the chain
// lidar -> ego(t_lidar) -> global -> ego(t_cam) -> camera.
#include <doctest/doctest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "mvp/camera/camera.hpp"
#include "mvp/camera/pinhole.hpp"
#include "mvp/camera/projection.hpp"
#include "mvp/camera/rigid.hpp"
#include "mvp/io/calib.hpp"
#include "mvp/io/lidar_bin.hpp"
#include "support/data.hpp"

namespace {

struct Verified {
  std::size_t in_image;
  double median_depth_m;
};

// data/README.md, "Verification": points with z > 0 inside the image (0 <= u < W,
// 0 <= v < H) and their median depth.
const std::map<std::string, Verified>& readme_table() {
  static const std::map<std::string, Verified> table = {
      {"000000/image_2", {20285, 11.7}}, {"000001/image_2", {18630, 12.5}},
      {"000002/image_2", {20210, 8.2}},  {"000008/image_2", {17238, 10.0}},
      {"CAM_FRONT", {3067, 10.4}},       {"CAM_FRONT_RIGHT", {3079, 13.8}},
      {"CAM_BACK_RIGHT", {3379, 16.0}},  {"CAM_BACK", {4826, 10.2}},
      {"CAM_BACK_LEFT", {4097, 8.8}},    {"CAM_FRONT_LEFT", {3704, 12.1}},
  };
  return table;
}

template <class S>
double median_depth(const mvp::ProjectionBuffer<S>& buf) {
  std::vector<double> d;
  for (const auto& p : buf.points()) d.push_back(double(p.depth));
  std::sort(d.begin(), d.end());
  const std::size_t n = d.size();
  return n % 2 ? d[n / 2] : (d[n / 2 - 1] + d[n / 2]) / 2;
}

// Rotation angle of R_a^T R_b (accurate near zero, unlike acos of the trace).
double angle_between(const mvp::Mat3d& a, const mvp::Mat3d& b) {
  return Eigen::AngleAxisd(Eigen::Quaterniond(a.transpose() * b).normalized()).angle();
}

// A real frame's sweep and its cameras as pinholes of precision S.
template <class S>
struct PinholeFrame {
  mvp::io::FrameCalib calib;
  mvp::io::LidarCloud lidar;
  std::vector<mvp::Camera<mvp::Pinhole<S>>> cams;
  explicit PinholeFrame(const std::filesystem::path& frame)
      : calib(mvp::io::read_calib_json((frame / "calib.json").string())),
        lidar(mvp::io::read_lidar_bin((frame / calib.lidar.file).string(), calib.lidar.num_fields,
                                      calib.lidar.num_points)) {
    for (const auto& c : calib.cameras)
      cams.emplace_back(mvp::Pinhole<S>::from_K(c.K.cast<S>()), c.cam_from_lidar.cast<S>(), c.size);
  }
};

}  // namespace

TEST_CASE_TEMPLATE("every camera of every real frame sees the README's points", S, float, double) {
  std::size_t checked = 0;
  for (const auto& frame : mvp::test::all_frames()) {
    CAPTURE(frame.string());
    const PinholeFrame<S> f(frame);
    const auto& [calib, lidar, cams] = f;
    std::vector<std::string> keys;
    for (const auto& c : calib.cameras)
      keys.push_back(calib.dataset == "kitti" ? frame.filename().string() + "/" + c.name : c.name);
    std::vector<mvp::ProjectionBuffer<S>> bufs;
    CHECK(mvp::project_points<mvp::StandardPixels>(lidar.view(), cams, bufs) == 0);
    for (std::size_t c = 0; c < cams.size(); ++c) {
      CAPTURE(keys[c]);
      const auto it = readme_table().find(keys[c]);
      REQUIRE(it != readme_table().end());
      CHECK(bufs[c].size() == it->second.in_image);
      CHECK(std::abs(median_depth(bufs[c]) - it->second.median_depth_m) <= 0.1);
      for (const auto& p : bufs[c].points()) {
        REQUIRE(p.depth > 0);
        REQUIRE((p.u >= 0 && p.u < S(cams[c].size.width)));
        REQUIRE((p.v >= 0 && p.v < S(cams[c].size.height)));
      }
      ++checked;
    }
  }
  CHECK(checked == readme_table().size());
}

// The batch projection (8 lanes per block, core/lanes.hpp) against the scalar path written per
// point, Rigid3 * p and Pinhole::project, on every camera of every real frame: the same points,
// the same bits.
TEST_CASE_TEMPLATE("project_points equals the per-point scalar path on every real frame", S, float,
                   double) {
  std::size_t compared = 0;
  for (const auto& frame : mvp::test::all_frames()) {
    CAPTURE(frame.string());
    const PinholeFrame<S> f(frame);
    const auto& cams = f.cams;
    std::vector<mvp::ProjectionBuffer<S>> bufs;
    const auto view = f.lidar.view();
    REQUIRE(mvp::project_points<mvp::ReferencePixels>(view, cams, bufs) == 0);
    for (std::size_t c = 0; c < cams.size(); ++c) {
      CAPTURE(c);
      std::size_t k = 0, rejected = 0;
      for (std::size_t i = 0; i < view.size(); ++i) {
        const mvp::Vec3f p = view.xyz(i);
        const mvp::Vec3<S> p_cam =
            cams[c].cam_from_lidar * mvp::Vec3<S>(S(p.x()), S(p.y()), S(p.z()));
        const auto uv = cams[c].model.project(p_cam);
        if (!uv) {
          ++rejected;
          continue;
        }
        if (!mvp::in_image<mvp::ReferencePixels>(uv->x(), uv->y(), cams[c].size)) continue;
        REQUIRE(k < bufs[c].size());
        REQUIRE(bufs[c][k].index == static_cast<mvp::PointIndex>(i));
        REQUIRE(bufs[c][k].u == uv->x());
        REQUIRE(bufs[c][k].v == uv->y());
        REQUIRE(bufs[c][k].depth == p_cam.z());
        ++k;
      }
      CHECK(bufs[c].size() == k);
      CHECK(bufs[c].stats().rejected_by_model == rejected);
      compared += k;
    }
  }
  // The README's 98,515 in-image points of 4 KITTI frames and 6 nuScenes cameras, less the
  // ones in row or column 0 that the reference pixel rule drops.
  CHECK(compared > 98000);
}

TEST_CASE("nuScenes: the motion-compensated chain reproduces the stored T_cam_from_lidar") {
  const auto calib =
      mvp::io::read_calib_json((mvp::test::nuscenes_frame() / "calib.json").string());
  REQUIRE(calib.lidar.ego_from_lidar.has_value());
  REQUIRE(calib.lidar.global_from_ego.has_value());
  REQUIRE(calib.cameras.size() == 6);
  double max_static_gap = 0;
  for (const auto& cam : calib.cameras) {
    CAPTURE(cam.name);
    REQUIRE(cam.ego_from_cam.has_value());
    REQUIRE(cam.global_from_ego_at_cam.has_value());
    const mvp::Rigid3d computed = mvp::motion_compensated_cam_from_lidar(
        cam.ego_from_cam->inverse(), *cam.global_from_ego_at_cam, *calib.lidar.global_from_ego,
        *calib.lidar.ego_from_lidar);
    const mvp::Rigid3d& stored = cam.cam_from_lidar;
    CHECK((computed.translation() - stored.translation()).norm() < 1e-3);
    CHECK(angle_between(stored.rotation(), computed.rotation()) < 1e-5);

    // The static chain (no ego motion) is what a wrong implementation would produce; it must
    // be told apart: 9.2 m/s times 0.5 .. 43 ms is 5 mm .. 0.40 m.
    const mvp::Rigid3d fixed = cam.ego_from_cam->inverse() * *calib.lidar.ego_from_lidar;
    const double gap = (fixed.translation() - stored.translation()).norm();
    CHECK(gap > 2e-3);
    max_static_gap = std::max(max_static_gap, gap);
  }
  CHECK(max_static_gap > 0.35);
  CHECK(max_static_gap < 0.45);
}
