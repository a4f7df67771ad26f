// `mvp generate`: the argv front-end of app/generate.hpp.
#include <cstdio>

#include "app/generate.hpp"
#include "cli/args.hpp"
#include "cli/commands.hpp"
#include "mvp/core/error.hpp"

namespace mvp::tools {
namespace {

const std::vector<OptionSpec>& generate_options() {
  static const std::vector<OptionSpec> specs = {
      {"frame", "DIR", "frame directory: calib.json, lidar.bin, masks_derived/ (required)"},
      {"out", "DIR", "output directory, created if missing (required)"},
      {"detections", "FILE",
       "COCO-style results JSON with RLE masks instead of masks_derived/ (docs/FORMATS.md)"},
      {"depth", "NAME",
       "depth completion, one of " + depth_strategy_list() +
           " (default foreground; docs/ACCURACY.md compares them)"},
      {"sampler", "NAME", "mask sampler, one of " + sampler_list() + " (default uniform)"},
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
  const std::vector<std::string> names = split_list(*list);
  if (names.empty()) detail::fail("--classes: no class names in '", *list, "'");
  return ClassList(names);
}

}  // namespace

int cli_generate(int argc, char** argv) {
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
  GenerateOptions o;
  o.frame_dir = args.required("frame");
  o.out_dir = args.required("out");
  if (const auto d = args.get("detections")) o.detections = *d;
  if (const auto s = args.get("samples")) o.samples = *s;
  PipelineOptions& po = o.pipeline;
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
  o.classes = parse_classes(args.get("classes"));
  o.min_score = args.number_or("min-score", 0);
  o.mask_score = args.number_or("mask-score", 1);
  o.draw = args.flag("draw");
  return run_generate(o);
}

}  // namespace mvp::tools
