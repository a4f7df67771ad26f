#pragma once
// `mvp eval-depth` as a typed entry point (the argv front-end is cli/eval_depth.cpp).
#include <cstdint>
#include <filesystem>
#include <optional>
#include <vector>

#include "app/eval_depth.hpp"
#include "app/frame.hpp"
#include "mvp/sim/detections.hpp"

namespace mvp::tools {

struct EvaluateOptions {
  std::optional<std::filesystem::path> frame_dir;  // a frame with boxes.txt, or ...
  bool demo = false;                               // ... the synthetic scene (exactly one)
  std::uint64_t scene_seed = 0;                    // with demo: the scene's seed
  int mask_dilation_px = 0;                        // with demo: grow the exact masks,
  int mask_erosion_px = 0;                         // then shrink them,
  sim::PixelShift mask_shift_px;                   // then move them
  EvalSettings settings;
  std::optional<std::filesystem::path> out;  // also write the report as JSON
};

// Objects of a frame: every 3D box, its points (the inclusive point-in-box test of
// data/README.md) and its derived masks (matched by box id).
std::vector<EvalObject> frame_objects(const Frame& frame, const DetectionSet& set);

// Runs the evaluations (the hidden-points protocol, the distance of virtual points to their
// object's box, and on the demo the error against exact depth), prints the report; returns the
// exit code.
int run_eval_depth(const EvaluateOptions& options);

}  // namespace mvp::tools
