#pragma once
// The built-in synthetic driving scene: one lidar sweep, a six-camera rig, exact instance masks
// and exact per-pixel depth, all from one seed. It needs no data, so the tool's `mvp demo`, the
// benchmarks and the tests run anywhere. docs/SIM.md describes the scene.
//
//   const auto scene = mvp::sim::make_scene<float>(mvp::sim::SceneConfig{});
//   scene.lidar.view()          the sweep, float32 N x 5 (x y z intensity ring, lidar frame)
//   scene.cameras               mvp::Camera<mvp::Pinhole<Scalar>> with cam_from_lidar
//   scene.detections            mvp::Detection per visible object and camera
//   scene.depth_at(c, u, v)     exact camera depth at any continuous pixel of camera c
//
// Frames: ego (x forward, y left, z up, ground z = 0; the layout and the ray casting live
// here), lidar (nuScenes: x right, y forward, z up; the cloud, box_lidar), camera
// (x right, y down, z forward). Transforms are b_from_a.
//
// Determinism: the scene is a function of the config alone (mvp::SplitMix64 streams of
// config.seed: 1 layout, 2 range noise, 16 + camera scores); sin, cos, tan, sqrt, hypot, exp, log
// are the only library functions involved. make_scene allocates everything it returns; it is a
// fixture generator, not a per-sweep hot path.
#include <cmath>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "mvp/camera/camera.hpp"
#include "mvp/camera/pinhole.hpp"
#include "mvp/camera/rigid.hpp"
#include "mvp/core/detection.hpp"
#include "mvp/core/error.hpp"
#include "mvp/core/point_cloud.hpp"
#include "mvp/core/types.hpp"
#include "mvp/sim/box.hpp"
#include "mvp/sim/camera_rig.hpp"
#include "mvp/sim/detections.hpp"
#include "mvp/sim/layout.hpp"
#include "mvp/sim/lidar.hpp"
#include "mvp/sim/object_classes.hpp"
#include "mvp/sim/raycast.hpp"
#include "mvp/sim/render.hpp"

namespace mvp::sim {

struct SceneConfig {
  std::uint64_t seed = 0;
  LayoutConfig layout;
  LidarConfig lidar;
  CameraRigConfig rig;
  DetectionConfig detection;

  void validate() const {
    layout.validate();
    lidar.validate();
    rig.validate();
    detection.validate();
  }
};

template <class Scalar>
struct Scene {
  using Vec3 = mvp::Vec3<Scalar>;

  SceneConfig config;
  Layout<Scalar> layout;  // ego frame; object id = index into layout.objects
  Rigid3<Scalar> ego_from_lidar;

  LidarScan lidar;                         // the sweep, with lidar.surface per point
  std::vector<std::int32_t> point_object;  // per point: object id, or -1 (ground or wall)

  std::vector<Camera<Pinhole<Scalar>>> cameras;  // rig order (config.rig.cameras)
  std::vector<std::string> camera_names;
  std::vector<CameraImages> images;  // per camera
  // All detections, camera by camera (each camera's in descending score), and what each is.
  std::vector<Detection> detections;
  std::vector<DetectionTruth> detection_truth;

  // The scene seen from each camera (ego_from_cam), the caster behind images and depth_at.
  std::vector<SensorRays<Scalar>> camera_rays;

  std::size_t num_objects() const { return layout.objects.size(); }
  PointCloudView cloud() const { return lidar.view(); }
  // Object id of a surface id (-1 for the ground, walls and no surface).
  std::int32_t object_of(std::int32_t surface) const {
    return surface >= 0 && static_cast<std::size_t>(surface) < num_objects() ? surface : -1;
  }
  // Box of an object in the lidar frame (the frame of boxes.txt).
  OrientedBox<Scalar> box_lidar(std::size_t object) const {
    return transform_box(ego_from_lidar.inverse(), layout.objects.at(object).box);
  }

  // The nearest surface along the ray of continuous pixel (u, v) of camera c (hit.t is the
  // camera depth). For a pixel centre (x + 0.5, y + 0.5) this is what images[c] holds.
  RayHit<Scalar> cast_pixel(std::size_t c, Scalar u, Scalar v) const {
    return camera_rays.at(c).cast(pixel_ray(cameras.at(c).model, u, v));
  }
  // Exact ground-truth depth (camera z, metres) at continuous pixel (u, v); +inf for sky.
  Scalar depth_at(std::size_t c, Scalar u, Scalar v) const { return cast_pixel(c, u, v).t; }
  // Label (0 background, object id + 1) at continuous pixel (u, v).
  int label_at(std::size_t c, Scalar u, Scalar v) const {
    return object_of(cast_pixel(c, u, v).surface) + 1;
  }
};

// A scene from a given layout (ego frame, double). The config's layout part is not used.
template <class Scalar>
Scene<Scalar> make_scene(const SceneConfig& config, const Layout<double>& layout) {
  config.validate();
  if (layout.objects.size() > 65534)
    mvp::detail::fail("make_scene: ", layout.objects.size(),
                      " objects (labels are 16-bit: <= 65534)");
  for (std::size_t i = 0; i < layout.objects.size(); ++i)
    if (layout.objects[i].class_id < 0 || layout.objects[i].class_id >= num_classes)
      mvp::detail::fail("make_scene: object ", i, " has class id ", layout.objects[i].class_id,
                        " (need 0..", num_classes - 1, ")");
  Scene<Scalar> scene;
  scene.config = config;
  scene.layout = layout.template cast<Scalar>();
  scene.ego_from_lidar = ego_from_lidar<Scalar>(config.lidar);
  const std::vector<OrientedBox<Scalar>> solids = scene.layout.solids();
  const std::size_t num_objects = scene.layout.objects.size();

  std::vector<double> reflectivity;
  std::vector<int> object_class;
  for (const auto& o : scene.layout.objects) {
    reflectivity.push_back(class_specs[static_cast<std::size_t>(o.class_id)].reflectivity);
    object_class.push_back(o.class_id);
  }
  reflectivity.resize(solids.size(), wall_reflectivity);

  const SensorRays<Scalar> lidar_rays(solids, scene.ego_from_lidar);
  scene.lidar = scan_lidar(lidar_rays, config.lidar, reflectivity, config.seed);
  scene.point_object.reserve(scene.lidar.size());
  for (const std::int32_t s : scene.lidar.surface) scene.point_object.push_back(scene.object_of(s));

  std::vector<Scalar> depth_workspace;
  for (std::size_t c = 0; c < config.rig.cameras.size(); ++c) {
    const CameraSpec& spec = config.rig.cameras[c];
    scene.cameras.push_back(make_camera<Scalar>(spec, config.rig.image_size, scene.ego_from_lidar));
    scene.camera_names.push_back(spec.name);
    scene.camera_rays.emplace_back(solids, ego_from_camera<Scalar>(spec));
    CameraImages& images = scene.images.emplace_back();
    render_camera(scene.cameras.back(), scene.camera_rays.back(), num_objects, images,
                  depth_workspace);
    detect_objects(images.labels, static_cast<int>(c), object_class, config.detection, config.seed,
                   scene.detections, scene.detection_truth);
  }
  return scene;
}

// The scene of config.seed: make_layout around the lidar, then make_scene.
template <class Scalar>
Scene<Scalar> make_scene(const SceneConfig& config) {
  config.validate();
  return make_scene<Scalar>(config,
                            make_layout(config.layout, config.seed, config.lidar.position_ego));
}

}  // namespace mvp::sim
