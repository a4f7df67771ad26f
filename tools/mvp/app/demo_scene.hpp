#pragma once
// The built-in synthetic scene of `mvp demo` and `mvp eval-depth --demo` (include/mvp/sim,
// docs/SIM.md) in the shapes the tool works with.
#include <cstdint>
#include <string>
#include <vector>

#include "app/eval_depth.hpp"
#include "app/frame.hpp"
#include "app/pipeline.hpp"
#include "mvp/sim/scene.hpp"

namespace mvp::tools {

struct DemoOptions {
  std::uint64_t seed = 0;
  int mask_dilation_px = 0;       // grow the exact masks to imitate segmentation that bleeds
  int mask_erosion_px = 0;        // then shrink them (segmentation that misses the rim)
  sim::PixelShift mask_shift_px;  // then move them (misaligned segmentation), pixels
};

struct DemoScene {
  sim::Scene<float> scene;
  std::vector<RigCamera> cameras;  // the scene's pinhole cameras
  std::vector<Detection> detections;
  std::vector<DetectionSource> sources;
  std::vector<EvalObject> objects;  // points by the object each lidar ray hit
  std::vector<Box3> boxes;          // lidar frame, one per object (box id = object id)
  io::FrameCalib calib;             // camera names and sizes (no image files)
  PointCloudView cloud_view() const { return scene.cloud(); }
  // Per detection, its object's box.
  std::vector<const Box3*> detection_boxes() const;
};

DemoScene make_demo_scene(const DemoOptions& options);

// Error of the camera depth of virtual points (generated with `options`: by default uniform
// sampling, 50 per mask) against the scene's exact depth at their pixels.
DepthErrorStats exact_depth_error(const DemoScene& demo, const PipelineOptions& options);

}  // namespace mvp::tools
