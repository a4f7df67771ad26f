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

// Rows (detection, u, v) as given_samples_from_rows reads them.
GivenSamples<float> read_samples(const std::filesystem::path& path, const PipelineOptions& po,
                                 std::span<const Detection> detections,
                                 std::span<const RigCamera> cameras) {
  const auto a = io::read_npy<std::int32_t>(path);
  if (a.shape.size() != 2 || a.shape[1] != 3)
    detail::fail(path.string(), ": shape ",
                 a.shape.size() == 2 ? std::to_string(a.shape[0]) + "x" + std::to_string(a.shape[1])
                                     : std::to_string(a.shape.size()) + "-d",
                 " (expected int32 [S, 3]: detection index, u, v)");
  try {
    return given_samples_from_rows(po, a.data, detections, cameras);
  } catch (const Error& e) {
    detail::fail(path.string(), ": ", e.what());
  }
}

}  // namespace

int run_generate(const GenerateOptions& o) {
  PipelineOptions po = o.pipeline;
  po.num_classes = o.classes.size();                  // the class list decides the one-hot width
  validate(po);                                       // fail on bad options before any work
  io::OutputSet output = open_output_set(o.out_dir);  // ... and on a busy or foreign --out

  const auto t_load = std::chrono::steady_clock::now();
  const Frame frame = load_frame(o.frame_dir);
  DetectionSet dets =
      o.detections ? load_coco_detections(*o.detections, frame, o.classes, float(o.min_score))
                   : load_derived_masks(frame, o.classes, float(o.mask_score));
  const auto cameras = rig_cameras<float>(frame.calib);
  std::optional<GivenSamples<float>> given;
  if (o.samples) given = read_samples(*o.samples, po, dets.detections, cameras);
  const PointCloudView cloud = frame.cloud.view();
  const double load_s = seconds_since(t_load);

  PipelineResult result;
  run_pipeline(po, cloud, cameras, dets.detections, given ? &*given : nullptr, result);

  const auto t_write = std::chrono::steady_clock::now();
  {
    const std::size_t painted = painted_fields(po, cloud.num_fields());
    stage_point_arrays(output.files(), output.staging_dir(), result.out, cloud, painted);
    std::vector<std::string> camera_names;
    for (const auto& c : frame.calib.cameras) camera_names.push_back(c.name);
    if (o.draw) {
      PictureInputs pics{frame.dir,       frame.calib, cloud,      cameras,
                         dets.detections, o.classes,   result.out, frame.boxes};
      stage_pictures(output.files(), output.staging_dir(), pics);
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
        {"mask_border_px",
         po.mask_border_px ? OrderedJson(*po.mask_border_px) : OrderedJson(nullptr)},
        {"painted_fields", painted},
        {"threads", po.threads},
        {"draw", o.draw}};
    OrderedJson summary =
        make_summary(params, result, camera_names, dets.detections, dets.sources, o.classes, &dets);
    summary["timings_s"] = {
        {"load", load_s}, {"generate", result.seconds}, {"write", seconds_since(t_write)}};
    output.write_file("summary.json", summary.dump(1) + "\n");
    output.commit();
  }
  std::printf(
      "mvp generate: %zu virtual points, %zu painted points from %zu detections in %zu "
      "cameras -> %s (load %.1f ms, generate %.2f ms, write %.1f ms)\n",
      result.out.virtual_points.size(), result.out.painted_index.size(), dets.detections.size(),
      cameras.size(), o.out_dir.string().c_str(), 1e3 * load_s, 1e3 * result.seconds,
      1e3 * seconds_since(t_write));
  return 0;
}

}  // namespace mvp::tools
