#pragma once
// The files `mvp generate` and `mvp demo` write (docs/FORMATS.md), staged in one io::OutputSet
// so that an output directory holds a complete result set or none, never a mix of two runs.
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "app/frame.hpp"
#include "app/pipeline.hpp"
#include "mvp/core/detection.hpp"
#include "mvp/core/point_cloud.hpp"
#include "mvp/io/output_set.hpp"

namespace mvp::tools {

using OrderedJson = nlohmann::ordered_json;

// Format version of the outputs (summary.json "format_version").
inline constexpr int output_format_version = 1;

// Stages virtual_points.npy, virtual_meta.npy, painted_points.npy and painted_index.npy in `dir`
// (painted rows carry the first `painted_fields` fields of the cloud). An OutputSet gives its
// files() and staging_dir(); `mvp dataset` gives one transaction per sweep directory.
void stage_point_arrays(io::OutputTransaction& tx, const std::filesystem::path& dir,
                        const GeneratorOutput<float>& out, const PointCloudView& cloud,
                        std::size_t painted_fields);

// The summary: parameters, counts per camera and per detection, what was dropped and why.
OrderedJson make_summary(const OrderedJson& parameters, const PipelineResult& result,
                         const std::vector<std::string>& camera_names,
                         const std::vector<Detection>& detections,
                         const std::vector<DetectionSource>& sources, const ClassList& classes,
                         const DetectionSet* loading);

// The output set of a command at `dir` (io/output_set.hpp): locked against other writers and
// checked before any work, so that a run into a foreign or busy directory fails at once. An
// existing directory with a summary.json (written before the manifest existed) counts as an
// earlier output set.
io::OutputSet open_output_set(const std::filesystem::path& dir);

}  // namespace mvp::tools
