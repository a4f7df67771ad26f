#include "app/generate.hpp"

#include <chrono>
#include <cstdio>

#include "app/frame.hpp"
#include "app/outputs.hpp"
#include "app/timing.hpp"
#include "mvp/core/error.hpp"
#include "mvp/io/npy.hpp"
#include "render/draw.hpp"

namespace mvp::tools {
namespace {

GivenSamples<float> read_samples(const std::filesystem::path& path, const PipelineOptions& po,
                                 std::size_t num_detections) {
  const auto a = io::read_npy<std::int32_t>(path);
  if (a.shape.size() != 2 || a.shape[1] != 3)
    detail::fail(path.string(), ": shape ",
                 a.shape.size() == 2 ? std::to_string(a.shape[0]) + "x" + std::to_string(a.shape[1])
                                     : std::to_string(a.shape.size()) + "-d",
                 " (expected int32 [S, 3]: detection index, u, v)");
  try {
    return given_samples_from_rows(po, a.data, num_detections);
  } catch (const Error& e) {
    detail::fail(path.string(), ": ", e.what());
  }
}

}  // namespace

int run_generate(const GenerateOptions& o) {
  PipelineOptions po = o.pipeline;
  po.num_classes = o.classes.size();  // the class list decides the one-hot width
  validate(po);                       // fail on bad options before any work

  const auto t_load = std::chrono::steady_clock::now();
  const Frame frame = load_frame(o.frame_dir);
  DetectionSet set = o.detections
                         ? load_coco_detections(*o.detections, frame, o.classes, float(o.min_score))
                         : load_derived_masks(frame, o.classes, float(o.mask_score));
  std::optional<GivenSamples<float>> given;
  if (o.samples) given = read_samples(*o.samples, po, set.detections.size());
  const auto cameras = rig_cameras<float>(frame.calib);
  const PointCloudView cloud = frame.cloud.view();
  const double load_s = seconds_since(t_load);

  PipelineResult result;
  run_pipeline(po, cloud, cameras, set.detections, given ? &*given : nullptr, result);

  const auto t_write = std::chrono::steady_clock::now();
  const bool created = prepare_output_dir(o.out_dir);
  try {
    io::OutputTransaction tx;
    const std::size_t painted = painted_fields(po, cloud.num_fields());
    stage_point_arrays(tx, o.out_dir, result.out, cloud, painted);
    std::vector<std::string> camera_names;
    for (const auto& c : frame.calib.cameras) camera_names.push_back(c.name);
    if (o.draw) {
      PictureInputs pics{frame.dir,      frame.calib, cloud,      cameras,
                         set.detections, o.classes,   result.out, frame.boxes};
      stage_pictures(tx, o.out_dir, pics);
    }
    OrderedJson params = {
        {"command", "generate"},
        {"frame", o.frame_dir.string()},
        {"detections", o.detections ? o.detections->string() : std::string("masks_derived")},
        {"samples", o.samples ? o.samples->string() : std::string()},
        {"points_per_mask", po.points_per_mask},
        {"pad", po.parity || po.pad},
        {"seed", po.seed},
        {"sweep", po.sweep},
        {"parity", po.parity},
        {"min_score", o.min_score},
        {"mask_score", o.mask_score},
        {"max_pixel_distance", std::isfinite(po.max_pixel_distance)
                                   ? OrderedJson(po.max_pixel_distance)
                                   : OrderedJson(nullptr)},
        {"painted_fields", painted},
        {"draw", o.draw}};
    OrderedJson summary =
        make_summary(params, result, camera_names, set.detections, set.sources, o.classes, &set);
    summary["timings_s"] = {
        {"load", load_s}, {"generate", result.seconds}, {"write", seconds_since(t_write)}};
    tx.write_file(o.out_dir / "summary.json", summary.dump(1) + "\n");
    tx.commit();
  } catch (...) {
    if (created) {
      std::error_code ec;
      std::filesystem::remove(o.out_dir, ec);  // only succeeds if we left it empty
    }
    throw;
  }
  std::printf(
      "mvp generate: %zu virtual points, %zu painted points from %zu detections in %zu "
      "cameras -> %s (load %.1f ms, generate %.2f ms, write %.1f ms)\n",
      result.out.virtual_points.size(), result.out.painted_index.size(), set.detections.size(),
      cameras.size(), o.out_dir.string().c_str(), 1e3 * load_s, 1e3 * result.seconds,
      1e3 * seconds_since(t_write));
  return 0;
}

}  // namespace mvp::tools
