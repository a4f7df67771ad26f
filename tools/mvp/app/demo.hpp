#pragma once
// `mvp demo` as a typed entry point (the argv front-end is cli/demo.cpp).
#include <filesystem>

#include "app/demo_scene.hpp"
#include "app/pipeline.hpp"

namespace mvp::tools {

struct DemoRunOptions {
  std::filesystem::path out_dir = "demo_output";
  PipelineOptions pipeline;  // pipeline.seed also seeds the scene
  int mask_dilation_px = 0;  // grow the exact masks to imitate bleeding segmentation
};

// Builds the synthetic scene, generates, writes the outputs with pictures and prints a report;
// returns the exit code.
int run_demo(const DemoRunOptions& options);

}  // namespace mvp::tools
