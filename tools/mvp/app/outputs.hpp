#pragma once
// The files `mvp generate` and `mvp demo` write (docs/FORMATS.md), staged in one
// io::OutputTransaction so that an output directory never holds a partial result set.
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "app/frame.hpp"
#include "app/pipeline.hpp"
#include "mvp/core/detection.hpp"
#include "mvp/core/point_cloud.hpp"
#include "mvp/io/atomic_file.hpp"

namespace mvp::tools {

using OrderedJson = nlohmann::ordered_json;

// Format version of the outputs (summary.json "format_version").
inline constexpr int output_format_version = 1;

// Stages virtual_points.npy, virtual_meta.npy, painted_points.npy and painted_index.npy
// (painted rows carry the first `painted_fields` fields of the cloud).
void stage_point_arrays(io::OutputTransaction& tx, const std::filesystem::path& dir,
                        const GeneratorOutput<float>& out, const PointCloudView& cloud,
                        std::size_t painted_fields);

// The summary: parameters, counts per camera and per detection, what was dropped and why.
OrderedJson make_summary(const OrderedJson& parameters, const PipelineResult& result,
                         const std::vector<std::string>& camera_names,
                         const std::vector<Detection>& detections,
                         const std::vector<DetectionSource>& sources, const ClassList& classes,
                         const DetectionSet* loading);

// Creates `dir` if needed; returns true if it was created (so a failed run can remove it).
bool prepare_output_dir(const std::filesystem::path& dir);

}  // namespace mvp::tools
