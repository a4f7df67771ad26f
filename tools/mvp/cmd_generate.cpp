// mvp generate: virtual and painted points for one frame directory.
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <sstream>

#include "args.hpp"
#include "commands.hpp"
#include "draw.hpp"
#include "frame.hpp"
#include "mvp/core/error.hpp"
#include "mvp/io/npy.hpp"
#include "outputs.hpp"
#include "pipeline.hpp"

namespace mvp::tools {
namespace {

const std::vector<OptionSpec>& generate_options() {
  static const std::vector<OptionSpec> specs = {
      {"frame", "DIR", "frame directory: calib.json, lidar.bin, masks_derived/ (required)"},
      {"out", "DIR", "output directory, created if missing (required)"},
      {"detections", "FILE",
       "COCO-style results JSON with RLE masks instead of masks_derived/ (docs/FORMATS.md)"},
      {"depth", "NAME",
       "depth completion: foreground (default), nearest (the paper's), knn_idw, bilinear, "
       "foreground_bilinear (docs/ACCURACY.md compares them)"},
      {"sampler", "NAME", "mask sampler: uniform (default), stratified"},
      {"points-per-mask", "N", "virtual points sampled per mask, tau (default 50)"},
      {"pad", "", "pad masks with fewer pixels than tau with copies of the first sample"},
      {"seed", "S", "random seed (default 0); the same seed gives identical outputs"},
      {"sweep", "N", "sweep index mixed into the random streams (default 0)"},
      {"parity", "",
       "reproduce the reference implementation (reference pixels, first-owner frustums, padded "
       "uniform sampling, nearest depth on integer pixels, 15-column painted points)"},
      {"classes", "LIST",
       "comma-separated class names (default: the 10 nuScenes classes); masks of other classes "
       "are skipped and counted"},
      {"samples", "FILE.npy",
       "int32 [S, 3] rows (detection index, u, v): use these pixels instead of sampling"},
      {"min-score", "X", "with --detections: drop detections scoring below X (default 0)"},
      {"mask-score", "X", "score given to masks_derived/ masks, which have none (default 1)"},
      {"max-pixel-distance", "PX",
       "no virtual point for a sample whose depth source is farther than PX pixels (default: no "
       "limit)"},
      {"draw", "", "also write pictures: per camera and a bird's-eye view (PNG)"},
  };
  return specs;
}

ClassList parse_classes(const std::optional<std::string>& list) {
  if (!list) return ClassList();
  std::vector<std::string> names;
  std::stringstream ss(*list);
  std::string name;
  while (std::getline(ss, name, ','))
    if (!name.empty()) names.push_back(name);
  if (names.empty()) detail::fail("--classes: no class names in '", *list, "'");
  return ClassList(names);
}

GivenSamples<float> read_samples(const std::filesystem::path& path, std::size_t num_detections,
                                 float centre) {
  const auto a = io::read_npy<std::int32_t>(path);
  if (a.shape.size() != 2 || a.shape[1] != 3)
    detail::fail(path.string(), ": shape ",
                 a.shape.size() == 2 ? std::to_string(a.shape[0]) + "x" + std::to_string(a.shape[1])
                                     : std::to_string(a.shape.size()) + "-d",
                 " (expected int32 [S, 3]: detection index, u, v)");
  const std::size_t s = a.shape[0];
  std::vector<int> det(s);
  std::vector<float> u(s), v(s);
  for (std::size_t i = 0; i < s; ++i) {
    det[i] = a.data[3 * i];
    u[i] = float(a.data[3 * i + 1]) + centre;
    v[i] = float(a.data[3 * i + 2]) + centre;
  }
  try {
    return GivenSamples<float>::from_rows(det, u, v, num_detections);
  } catch (const Error& e) {
    detail::fail(path.string(), ": ", e.what());
  }
}

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace

int cmd_generate(int argc, char** argv) {
  const Args args(argc, argv, 2, generate_options());
  if (args.help()) {
    std::fputs(
        usage("generate",
              "Generates virtual points (and painted real points) for one frame directory of "
              "the data/ layout and writes them as .npy files with a summary.json.",
              generate_options())
            .c_str(),
        stdout);
    return 0;
  }
  const std::filesystem::path frame_dir = args.required("frame");
  const std::filesystem::path out_dir = args.required("out");
  PipelineOptions po;
  po.parity = args.flag("parity");
  // The reference preset uses nearest depth; elsewhere the default is the most accurate
  // strategy of docs/ACCURACY.md.
  po.depth = args.get_or("depth", po.parity ? "nearest" : "foreground");
  po.sampler = args.get_or("sampler", "uniform");
  po.points_per_mask = int(args.integer_or("points-per-mask", 50, 1, 1000000));
  po.pad = args.flag("pad");
  po.seed = args.uint64_or("seed", 0);
  po.sweep = args.uint64_or("sweep", 0);
  po.max_pixel_distance = args.number_or("max-pixel-distance", po.max_pixel_distance);
  if (!(po.max_pixel_distance > 0))
    detail::fail("--max-pixel-distance: ", po.max_pixel_distance, " (must be > 0)");
  const ClassList classes = parse_classes(args.get("classes"));
  po.num_classes = classes.size();
  const double min_score = args.number_or("min-score", 0);
  const double mask_score = args.number_or("mask-score", 1);
  validate(po);  // fail on bad options before any work

  const auto t_load = std::chrono::steady_clock::now();
  const Frame frame = load_frame(frame_dir);
  DetectionSet set = args.get("detections") ? load_coco_detections(*args.get("detections"), frame,
                                                                   classes, float(min_score))
                                            : load_derived_masks(frame, classes, float(mask_score));
  const float centre = po.parity ? float(ReferencePixels::centre) : float(StandardPixels::centre);
  std::optional<GivenSamples<float>> given;
  if (const auto s = args.get("samples")) given = read_samples(*s, set.detections.size(), centre);
  const auto cameras = pinhole_cameras<float>(frame.calib);
  const PointCloudView cloud = frame.cloud.view();
  const double load_s = seconds_since(t_load);

  PipelineResult result;
  run_pipeline(po, cloud, cameras, set.detections, given ? &*given : nullptr, result);

  const auto t_write = std::chrono::steady_clock::now();
  const bool created = prepare_output_dir(out_dir);
  try {
    io::OutputTransaction tx;
    const std::size_t painted_fields =
        po.parity ? std::min<std::size_t>(4, cloud.num_fields()) : cloud.num_fields();
    stage_point_arrays(tx, out_dir, result.out, cloud, painted_fields);
    std::vector<std::string> camera_names;
    for (const auto& c : frame.calib.cameras) camera_names.push_back(c.name);
    if (args.flag("draw")) {
      PictureInputs pics{frame.dir,      frame.calib, cloud,      cameras,
                         set.detections, classes,     result.out, frame.boxes};
      stage_pictures(tx, out_dir, pics);
    }
    OrderedJson params = {{"command", "generate"},
                          {"frame", frame_dir.string()},
                          {"detections", args.get_or("detections", "masks_derived")},
                          {"samples", args.get_or("samples", "")},
                          {"points_per_mask", po.points_per_mask},
                          {"pad", po.parity || po.pad},
                          {"seed", po.seed},
                          {"sweep", po.sweep},
                          {"parity", po.parity},
                          {"min_score", min_score},
                          {"mask_score", mask_score},
                          {"max_pixel_distance", std::isfinite(po.max_pixel_distance)
                                                     ? OrderedJson(po.max_pixel_distance)
                                                     : OrderedJson(nullptr)},
                          {"painted_fields", painted_fields},
                          {"draw", args.flag("draw")}};
    OrderedJson summary =
        make_summary(params, result, camera_names, set.detections, set.sources, classes, &set);
    summary["timings_s"] = {
        {"load", load_s}, {"generate", result.seconds}, {"write", seconds_since(t_write)}};
    tx.write_file(out_dir / "summary.json", summary.dump(1) + "\n");
    tx.commit();
  } catch (...) {
    if (created) {
      std::error_code ec;
      std::filesystem::remove(out_dir, ec);  // only succeeds if we left it empty
    }
    throw;
  }
  std::printf(
      "mvp generate: %zu virtual points, %zu painted points from %zu detections in %zu "
      "cameras -> %s (load %.1f ms, generate %.2f ms, write %.1f ms)\n",
      result.out.virtual_points.size(), result.out.painted_index.size(), set.detections.size(),
      cameras.size(), out_dir.string().c_str(), 1e3 * load_s, 1e3 * result.seconds,
      1e3 * seconds_since(t_write));
  return 0;
}

}  // namespace mvp::tools
