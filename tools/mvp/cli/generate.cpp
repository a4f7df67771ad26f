// `mvp generate`: the argv front-end of app/generate.hpp.
#include <cstdio>

#include "app/generate.hpp"
#include "cli/args.hpp"
#include "cli/commands.hpp"
#include "cli/pipeline_args.hpp"
#include "mvp/core/error.hpp"

namespace mvp::tools {
namespace {

const std::vector<OptionSpec>& generate_options() {
  static const std::vector<OptionSpec> specs = [] {
    std::vector<OptionSpec> v = {
        {"frame", "DIR", "frame directory: calib.json, lidar.bin, masks_derived/ (required)"},
        {"out", "DIR", "output directory, created if missing (required)"},
        {"detections", "FILE",
         "COCO-style results JSON with RLE masks instead of masks_derived/ (docs/FORMATS.md)"}};
    const std::vector<OptionSpec> pipeline = pipeline_option_specs();
    v.insert(v.end(), pipeline.begin(), pipeline.end());
    const std::vector<OptionSpec> rest = {
        {"sweep", "N", "sweep index mixed into the random streams (default 0)"},
        {"samples", "FILE.npy",
         "int32 [S, 3] rows (detection index, u, v): use these pixels instead of sampling"},
        {"min-score", "X", "with --detections: drop detections scoring below X (default 0)"},
        {"mask-score", "X", "score given to masks_derived/ masks, which have none (default 1)"},
        {"draw", "", "also write pictures: per camera and a bird's-eye view (PNG)"}};
    v.insert(v.end(), rest.begin(), rest.end());
    return v;
  }();
  return specs;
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
  o.pipeline = pipeline_options(args);
  o.pipeline.sweep = args.uint64_or("sweep", 0);
  o.classes = class_list(args);
  o.min_score = args.number_or("min-score", 0);
  o.mask_score = args.number_or("mask-score", 1);
  o.draw = args.flag("draw");
  return run_generate(o);
}

}  // namespace mvp::tools
