#pragma once
// `mvp generate` as a typed entry point: every option of the command line as a field, so that
// the argv front-end (cli/generate.cpp), tests and other commands call the same code.
#include <filesystem>
#include <optional>
#include <string>

#include "app/pipeline.hpp"
#include "mvp/core/detection.hpp"

namespace mvp::tools {

struct GenerateOptions {
  std::filesystem::path frame_dir;                  // calib.json, lidar.bin, masks_derived/
  std::filesystem::path out_dir;                    // created if missing
  std::optional<std::filesystem::path> detections;  // COCO RLE JSON instead of masks_derived/
  std::optional<std::filesystem::path> samples;     // int32 [S, 3] (detection, u, v) .npy
  PipelineOptions pipeline;  // strategy, sampler, seed, parity, ... (num_classes: from classes)
  ClassList classes;
  double min_score = 0;   // with detections: drop detections below it
  double mask_score = 1;  // score of the derived masks, which have none
  bool draw = false;      // also write pictures
};

// Generates, writes the outputs (docs/FORMATS.md) and prints a one-line report; returns the
// exit code. Throws mvp::Error for bad options or input.
int run_generate(const GenerateOptions& options);

}  // namespace mvp::tools
