#pragma once
// The generator's options on the command line, shared by the commands that generate
// (`generate`, `dataset`): their specs (for help and parsing) and their parsing into
// PipelineOptions and a ClassList.
#include <vector>

#include "app/pipeline.hpp"
#include "cli/args.hpp"
#include "mvp/core/detection.hpp"

namespace mvp::tools {

// --depth, --sampler, --points-per-mask, --pad, --seed, --parity, --classes,
// --max-pixel-distance.
std::vector<OptionSpec> pipeline_option_specs();

// Reads them (the parity preset defaults --depth to nearest); seed and sweep are left to the
// caller where the command has more to say.
PipelineOptions pipeline_options(const Args& args);
ClassList class_list(const Args& args);

}  // namespace mvp::tools
