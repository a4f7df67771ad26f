// mvp demo: the whole pipeline on the built-in synthetic scene (no data needed).
#include <chrono>
#include <cstdio>
#include <filesystem>

#include "args.hpp"
#include "commands.hpp"
#include "demo_scene.hpp"
#include "draw.hpp"
#include "mvp/core/error.hpp"
#include "outputs.hpp"
#include "pipeline.hpp"

namespace mvp::tools {
namespace {

const std::vector<OptionSpec>& demo_options() {
  static const std::vector<OptionSpec> specs = {
      {"out", "DIR", "output directory (default demo_output), created if missing"},
      {"seed", "S", "seed of the scene and of the sampling (default 0)"},
      {"depth", "NAME",
       "depth completion: foreground (default), nearest, knn_idw, bilinear, foreground_bilinear"},
      {"sampler", "NAME", "mask sampler: uniform (default), stratified"},
      {"points-per-mask", "N", "virtual points sampled per mask (default 50)"},
      {"dilate", "PX", "grow the exact masks by PX pixels to imitate bleeding segmentation"},
  };
  return specs;
}

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace

int cmd_demo(int argc, char** argv) {
  const Args args(argc, argv, 2, demo_options());
  if (args.help()) {
    std::fputs(usage("demo",
                     "Builds the synthetic scene (a ray-cast 32-beam lidar sweep, six 1600x900 "
                     "cameras with exact instance masks and depth, objects of all ten classes at "
                     "5-60 m), generates virtual points for it and writes the same outputs as "
                     "`mvp generate` plus pictures.",
                     demo_options())
                   .c_str(),
               stdout);
    return 0;
  }
  const std::filesystem::path out_dir = args.get_or("out", "demo_output");
  PipelineOptions po;
  po.depth = args.get_or("depth", "foreground");
  po.sampler = args.get_or("sampler", "uniform");
  po.points_per_mask = int(args.integer_or("points-per-mask", 50, 1, 1000000));
  po.seed = args.uint64_or("seed", 0);
  DemoOptions dopt;
  dopt.seed = po.seed;
  dopt.mask_dilation_px = int(args.integer_or("dilate", 0, 0, 64));
  validate(po);

  const auto t_load = std::chrono::steady_clock::now();
  const DemoScene demo = make_demo_scene(dopt);
  const double scene_s = seconds_since(t_load);
  PipelineResult result;
  run_pipeline(po, demo.cloud_view(), demo.cameras, demo.detections, nullptr, result);
  const DepthErrorStats exact = exact_depth_error(demo, po.depth, po.seed);

  const auto t_write = std::chrono::steady_clock::now();
  const bool created = prepare_output_dir(out_dir);
  try {
    io::OutputTransaction tx;
    const PointCloudView cloud = demo.cloud_view();
    stage_point_arrays(tx, out_dir, result.out, cloud, cloud.num_fields());
    const ClassList classes;
    PictureInputs pics{{},      demo.calib, cloud,     demo.cameras, demo.detections,
                       classes, result.out, demo.boxes};
    PictureOptions picture_options;
    picture_options.bev_up = BevUp::plus_y;  // the scene's lidar frame is nuScenes-like: y forward
    stage_pictures(tx, out_dir, pics, picture_options);
    OrderedJson params = {{"command", "demo"},
                          {"scene_seed", dopt.seed},
                          {"mask_dilation_px", dopt.mask_dilation_px},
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
    tx.write_file(out_dir / "summary.json", summary.dump(1) + "\n");
    tx.commit();
  } catch (...) {
    if (created) {
      std::error_code ec;
      std::filesystem::remove(out_dir, ec);
    }
    throw;
  }
  std::printf(
      "mvp demo: %zu lidar points, %zu masks in %zu cameras -> %zu virtual points (%s), "
      "%zu painted points\n"
      "  depth error against the exact scene: MAE %.3f m, RMSE %.3f m, %.1f%% within 0.1 m\n"
      "  wrote %s (virtual_points.npy, painted_points.npy, summary.json, pictures)\n",
      demo.cloud_view().size(), demo.detections.size(), demo.cameras.size(),
      result.out.virtual_points.size(), result.depth.c_str(), result.out.painted_index.size(),
      exact.mae, exact.rmse, 100 * exact.within_01, out_dir.string().c_str());
  return 0;
}

}  // namespace mvp::tools
