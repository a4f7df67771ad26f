#include "app/demo.hpp"

#include <chrono>
#include <cstdio>

#include "app/outputs.hpp"
#include "app/timing.hpp"
#include "mvp/core/error.hpp"
#include "render/draw.hpp"

namespace mvp::tools {

int run_demo(const DemoRunOptions& o) {
  const PipelineOptions& po = o.pipeline;
  validate(po);
  io::OutputSet set = open_output_set(o.out_dir);
  DemoOptions dopt;
  dopt.seed = po.seed;
  dopt.mask_dilation_px = o.mask_dilation_px;

  const auto t_load = std::chrono::steady_clock::now();
  const DemoScene demo = make_demo_scene(dopt);
  const double scene_s = seconds_since(t_load);
  PipelineResult result;
  run_pipeline(po, demo.cloud_view(), demo.cameras, demo.detections, nullptr, result);
  const DepthErrorStats exact = exact_depth_error(demo, po);

  const auto t_write = std::chrono::steady_clock::now();
  {
    const PointCloudView cloud = demo.cloud_view();
    stage_point_arrays(set.files(), set.staging_dir(), result.out, cloud, cloud.num_fields());
    const ClassList classes;
    PictureInputs pics{{},      demo.calib, cloud,     demo.cameras, demo.detections,
                       classes, result.out, demo.boxes};
    PictureOptions picture_options;
    picture_options.bev_up = BevUp::plus_y;  // the scene's lidar frame is nuScenes-like: y forward
    stage_pictures(set.files(), set.staging_dir(), pics, picture_options);
    OrderedJson params = {{"command", "demo"},
                          {"scene_seed", dopt.seed},
                          {"mask_dilation_px", dopt.mask_dilation_px},
                          {"mask_border_px", po.mask_border_px ? OrderedJson(*po.mask_border_px)
                                                               : OrderedJson(nullptr)},
                          {"points_per_mask", po.points_per_mask},
                          {"pad", po.pad},
                          {"seed", po.seed},
                          {"sweep", po.sweep},
                          {"parity", false},
                          {"painted_fields", cloud.num_fields()}};
    OrderedJson summary = make_summary(params, result, demo.scene.camera_names, demo.detections,
                                       demo.sources, classes, nullptr);
    summary["exact_depth_error"] = {
        {"count", exact.count},           {"mae_m", exact.mae},
        {"rmse_m", exact.rmse},           {"median_m", exact.median},
        {"within_0_1m", exact.within_01}, {"within_0_5m", exact.within_05}};
    summary["timings_s"] = {
        {"scene", scene_s}, {"generate", result.seconds}, {"write", seconds_since(t_write)}};
    set.write_file("summary.json", summary.dump(1) + "\n");
    set.commit();
  }
  std::printf(
      "mvp demo: %zu lidar points, %zu masks in %zu cameras -> %zu virtual points (%s), "
      "%zu painted points\n"
      "  depth error against the exact scene: MAE %.3f m, RMSE %.3f m, %.1f%% within 0.1 m\n"
      "  wrote %s (virtual_points.npy, painted_points.npy, summary.json, pictures)\n",
      demo.cloud_view().size(), demo.detections.size(), demo.cameras.size(),
      result.out.virtual_points.size(), result.depth.c_str(), result.out.painted_index.size(),
      exact.mae, exact.rmse, 100 * exact.within_01, o.out_dir.string().c_str());
  return 0;
}

}  // namespace mvp::tools
