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
  int mask_dilation_px = 0;  // grow the exact masks to imitate segmentation that bleeds
};

struct DemoScene {
  sim::Scene<float> scene;
  std::vector<RigCamera> cameras;  // the scene's pinhole cameras
  std::vector<Detection> detections;
  std::vector<DetectionSource> sources;
  std::vector<EvalObject> objects;  // points by the object each lidar ray hit
  std::vector<Box3> boxes;          // lidar frame, for pictures
  io::FrameCalib calib;             // camera names and sizes (no image files)
  PointCloudView cloud_view() const { return scene.cloud(); }
};

DemoScene make_demo_scene(const DemoOptions& options);

// Error of the camera depth of virtual points (ordinary uniform sampling, 50 per mask, seed)
// against the scene's exact depth at their pixels.
DepthErrorStats exact_depth_error(const DemoScene& demo, const std::string& strategy,
                                  std::uint64_t seed);

}  // namespace mvp::tools
