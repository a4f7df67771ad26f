#pragma once
// Invariants every generator output must satisfy, checked against the inputs by brute force,
// and the equality of two outputs. Shared by the generator tests.
#include <doctest/doctest.h>

#include <cmath>
#include <set>
#include <span>
#include <vector>

#include "mvp/camera/camera.hpp"
#include "mvp/camera/pixel_convention.hpp"
#include "mvp/core/detection.hpp"
#include "mvp/core/point_cloud.hpp"
#include "mvp/generator/output.hpp"

namespace mvp::test {

struct InvariantOptions {
  bool nearest = false;         // depth copied from the source point
  bool first_owner = false;     // frustum policy of the run
  bool samples_in_mask = true;  // samplers that pick mask pixels (not Given)
  int padded_count = -1;        // parity mode: tau virtual points per mask with points
};

// In-image test and integer pixel under convention C, recomputed here in double.
template <class C>
bool brute_in_image(double u, double v, ImageSize s) {
  return u >= C::first && u < s.width && v >= C::first && v < s.height;
}

template <class C, class Model>
void check_invariants(const PointCloudView& cloud, std::span<const Camera<Model>> cams,
                      std::span<const Detection> dets,
                      const GeneratorOutput<typename Model::Scalar>& out,
                      const InvariantOptions& opt) {
  using Scalar = typename Model::Scalar;
  const double px_tol = std::is_same_v<Scalar, float> ? 2e-2 : 1e-6;
  // Brute-force frustum membership: which detections contain each point's pixel.
  std::vector<std::vector<int>> members(dets.size());
  std::vector<std::vector<double>> member_depth(dets.size());
  std::set<PointIndex> painted;
  for (std::size_t c = 0; c < cams.size(); ++c) {
    for (std::size_t i = 0; i < cloud.size(); ++i) {
      const Vec3f p = cloud.xyz(i);
      if (!p.allFinite()) continue;
      const Vec3<Scalar> p_cam = cams[c].cam_from_lidar * p.cast<Scalar>();
      const auto uv = cams[c].model.project(p_cam);
      if (!uv || !(p_cam.z() > 0)) continue;
      if (!brute_in_image<C>(double(uv->x()), double(uv->y()), cams[c].size)) continue;
      const int x = int(std::floor(uv->x())), y = int(std::floor(uv->y()));
      for (std::size_t d = 0; d < dets.size(); ++d) {
        if (dets[d].camera != int(c) || !dets[d].mask.contains(x, y)) continue;
        members[d].push_back(int(i));
        member_depth[d].push_back(double(p_cam.z()));
        painted.insert(PointIndex(i));
        if (opt.first_owner) break;
      }
    }
  }
  // Painted points are exactly the points projecting inside a mask.
  REQUIRE(out.painted_index.size() == painted.size());
  CHECK(std::equal(painted.begin(), painted.end(), out.painted_index.begin()));

  std::vector<std::size_t> per_det(dets.size(), 0);
  for (const auto& vp : out.virtual_points) {
    const Detection& d = dets[std::size_t(vp.detection)];
    REQUIRE(vp.camera == d.camera);
    per_det[std::size_t(vp.detection)]++;
    const auto& cam = cams[std::size_t(vp.camera)];
    // Re-projects to the pixel it was sampled from ...
    const auto uv = cam.model.project(cam.cam_from_lidar * vp.p_lidar);
    REQUIRE(uv);
    CHECK(std::abs(double(uv->x() - vp.uv.x())) < px_tol);
    CHECK(std::abs(double(uv->y() - vp.uv.y())) < px_tol);
    // ... which lies inside its mask.
    if (opt.samples_in_mask)
      CHECK(d.mask.contains(int(std::floor(vp.uv.x())), int(std::floor(vp.uv.y()))));
    // The depth source is a frustum point; with Nearest its depth is that point's camera z.
    const auto& m = members[std::size_t(vp.detection)];
    const auto it = std::find(m.begin(), m.end(), vp.source);
    REQUIRE(it != m.end());
    if (opt.nearest) {
      const double z = member_depth[std::size_t(vp.detection)][std::size_t(it - m.begin())];
      CHECK(std::abs(double(vp.depth) - z) <= 1e-6 * z);
    }
  }
  for (std::size_t d = 0; d < dets.size(); ++d) {
    const auto& st = out.detection_stats[d];
    CHECK(st.frustum_points == members[d].size());
    CHECK(st.virtual_points == per_det[d]);
    CHECK(st.empty_frustum == (st.frustum_points == st.frustum_removed));
    if (opt.padded_count >= 0 && !members[d].empty())
      CHECK(per_det[d] == std::size_t(opt.padded_count));
    if (members[d].empty()) CHECK(per_det[d] == 0);
  }
}

// The same virtual points (position, pixel, source, detection, camera), features and painting.
template <class Scalar>
bool same_output(const GeneratorOutput<Scalar>& a, const GeneratorOutput<Scalar>& b) {
  if (a.virtual_points.size() != b.virtual_points.size()) return false;
  for (std::size_t i = 0; i < a.virtual_points.size(); ++i) {
    const auto &p = a.virtual_points[i], &q = b.virtual_points[i];
    if (p.p_lidar != q.p_lidar || p.uv != q.uv || p.source != q.source ||
        p.detection != q.detection || p.camera != q.camera)
      return false;
  }
  return a.virtual_features == b.virtual_features && a.painted_index == b.painted_index &&
         a.painted_features == b.painted_features;
}

}  // namespace mvp::test
