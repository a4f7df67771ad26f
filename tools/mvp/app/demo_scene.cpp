#include "app/demo_scene.hpp"

#include <cmath>

#include "app/pipeline.hpp"
#include "mvp/core/error.hpp"

namespace mvp::tools {

DemoScene make_demo_scene(const DemoOptions& options) {
  sim::SceneConfig config;
  config.seed = options.seed;
  config.detection.mask_dilation_px = options.mask_dilation_px;
  config.detection.mask_erosion_px = options.mask_erosion_px;
  config.detection.mask_shift_px = options.mask_shift_px;
  DemoScene d{sim::make_scene<float>(config), {}, {}, {}, {}, {}, {}};
  for (const auto& c : d.scene.cameras) d.cameras.emplace_back(c.model, c.cam_from_lidar, c.size);
  d.detections = d.scene.detections;
  const ClassList classes;
  for (std::size_t i = 0; i < d.detections.size(); ++i) {
    const int object = d.scene.detection_truth[i].object_id;
    const int cls = d.detections[i].class_id;
    d.sources.push_back({detail::concat(d.scene.camera_names[std::size_t(d.detections[i].camera)],
                                        " object ", object),
                         object, classes.name(cls)});
  }
  d.objects.resize(d.scene.num_objects());
  for (std::size_t o = 0; o < d.objects.size(); ++o)
    d.objects[o].label =
        detail::concat("object ", o, " (", classes.name(d.scene.layout.objects[o].class_id), ")");
  for (std::size_t i = 0; i < d.scene.point_object.size(); ++i)
    if (d.scene.point_object[i] >= 0)
      d.objects[std::size_t(d.scene.point_object[i])].points.push_back(PointIndex(i));
  for (std::size_t i = 0; i < d.detections.size(); ++i)
    if (const int o = d.scene.detection_truth[i].object_id; o >= 0)
      d.objects[std::size_t(o)].detections.push_back(int(i));
  for (std::size_t o = 0; o < d.scene.num_objects(); ++o) {
    const auto b = d.scene.box_lidar(o);
    Box3 box;
    box.id = int(o);
    box.class_name = classes.name(d.scene.layout.objects[o].class_id);
    box.x = b.centre.x();
    box.y = b.centre.y();
    box.z = b.centre.z();
    box.l = b.length;
    box.w = b.width;
    box.h = b.height;
    box.yaw = b.yaw;
    d.boxes.push_back(box);
  }
  d.calib.dataset = "demo";
  for (std::size_t c = 0; c < d.cameras.size(); ++c) {
    io::CameraCalib cc;
    cc.name = d.scene.camera_names[c];
    cc.size = d.cameras[c].size;
    cc.cam_from_lidar = d.cameras[c].cam_from_lidar.cast<double>();
    const auto& m = d.scene.cameras[c].model;
    cc.K << m.fx(), 0, m.cx(), 0, m.fy(), m.cy(), 0, 0, 1;
    d.calib.cameras.push_back(cc);
  }
  return d;
}

std::vector<const Box3*> DemoScene::detection_boxes() const {
  std::vector<const Box3*> out;
  for (const sim::DetectionTruth& t : scene.detection_truth)
    out.push_back(t.object_id >= 0 ? &boxes[std::size_t(t.object_id)] : nullptr);
  return out;
}

DepthErrorStats exact_depth_error(const DemoScene& demo, const PipelineOptions& options) {
  PipelineResult r;
  run_pipeline(options, demo.cloud_view(), demo.cameras, demo.detections, nullptr, r);
  std::vector<double> errors;
  errors.reserve(r.out.virtual_points.size());
  for (const auto& vp : r.out.virtual_points) {
    const float truth = demo.scene.depth_at(std::size_t(vp.camera), vp.uv.x(), vp.uv.y());
    if (std::isfinite(truth)) errors.push_back(std::abs(double(vp.depth) - double(truth)));
  }
  return depth_error_stats(std::move(errors));
}

}  // namespace mvp::tools
