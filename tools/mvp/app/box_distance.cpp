#include "app/box_distance.hpp"

#include <algorithm>

#include "app/eval_depth.hpp"
#include "mvp/camera/pixel_convention.hpp"
#include "mvp/core/error.hpp"

namespace mvp::tools {

namespace {

// Whether some lidar point inside the box projects (StandardPixels) into the mask.
bool mask_holds_box_point(const PointCloudView& cloud, const RigCamera& camera,
                          const InstanceMask& mask, const Box3& box) {
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    const Vec3f p = cloud.xyz(i);
    if (!p.allFinite() || !box.contains(p.x(), p.y(), p.z())) continue;
    const Vec3f p_cam = camera.cam_from_lidar * p;
    if (!(p_cam.z() > 0)) continue;
    const auto uv = camera.model.project(p_cam);
    if (uv && in_image<StandardPixels>(uv->x(), uv->y(), camera.size) &&
        mask.contains(pixel_of(uv->x()), pixel_of(uv->y())))
      return true;
  }
  return false;
}

}  // namespace

BoxDistanceReport evaluate_box_distance(const PointCloudView& cloud,
                                        std::span<const RigCamera> cameras,
                                        std::span<const Detection> detections,
                                        std::span<const Box3* const> box_of,
                                        std::span<const std::string> strategies,
                                        const PipelineOptions& base) {
  if (box_of.size() != detections.size())
    detail::fail("evaluate_box_distance: ", box_of.size(), " boxes for ", detections.size(),
                 " detections");
  BoxDistanceReport report;
  for (std::size_t d = 0; d < detections.size(); ++d) {
    if (!box_of[d]) continue;
    report.masks++;
    const Detection& det = detections[d];
    report.masks_with_object_points +=
        mask_holds_box_point(cloud, cameras[std::size_t(det.camera)], det.mask, *box_of[d]);
  }
  std::vector<BoxDistanceScore>& scores = report.scores;
  for (const std::string& name : strategies) {
    PipelineOptions po = base;
    po.depth = name;
    PipelineResult r;
    run_pipeline(po, cloud, cameras, detections, nullptr, r);
    BoxDistanceScore s;
    s.strategy = name;
    for (std::size_t d = 0; d < detections.size(); ++d) {
      if (!box_of[d]) continue;
      const DetectionStats& ds = r.out.detection_stats[d];
      s.masks++;
      s.masks_with_virtual += ds.virtual_points > 0;
      s.masks_empty_frustum += ds.empty_frustum;
      s.samples += ds.samples;
      s.dropped_no_depth += ds.no_neighbor;
      s.dropped_unproject += ds.unproject_failed;
      s.frustum_removed += ds.frustum_removed;
      s.frustum_hidden += ds.frustum_hidden;
    }
    std::vector<double> dist;
    for (const auto& vp : r.out.virtual_points) {
      const Box3* box = box_of[std::size_t(vp.detection)];
      if (!box) continue;
      dist.push_back(box->distance(vp.p_lidar.x(), vp.p_lidar.y(), vp.p_lidar.z()));
    }
    s.virtual_points = dist.size();
    if (!dist.empty()) {
      double sum = 0;
      std::size_t near = 0, far = 0;
      for (const double x : dist) {
        sum += x;
        near += x <= 0.3;
        far += x > 1.0;
      }
      const double n = double(dist.size());
      s.mean_m = sum / n;
      s.within_0_3m = double(near) / n;
      s.beyond_1m = double(far) / n;
      s.median_m = median_of(std::move(dist));
    }
    scores.push_back(std::move(s));
  }
  return report;
}

}  // namespace mvp::tools
