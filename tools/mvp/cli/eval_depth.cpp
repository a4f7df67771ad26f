// `mvp eval-depth`: the argv front-end of app/evaluate.hpp.
#include <cstdio>

#include "app/evaluate.hpp"
#include "cli/args.hpp"
#include "cli/commands.hpp"
#include "mvp/core/error.hpp"

namespace mvp::tools {
namespace {

const std::vector<OptionSpec>& eval_options() {
  static const std::vector<OptionSpec> specs = {
      {"frame", "DIR", "frame directory with boxes.txt and masks_derived/"},
      {"demo", "", "evaluate on the built-in synthetic scene instead (also against exact depth)"},
      {"dilate", "PX", "with --demo: grow the exact masks by PX pixels (segmentation that bleeds)"},
      {"strategies", "LIST", "comma-separated depth strategies (default: all)"},
      {"seed", "S", "seed of the hidden-point draw (default 0)"},
      {"hide", "FRACTION", "share of each object's points hidden (default 0.8)"},
      {"min-points", "N", "objects need at least N lidar points in view (default 15)"},
      {"out", "FILE", "also write the report as JSON"},
  };
  return specs;
}

}  // namespace

int cli_eval_depth(int argc, char** argv) {
  const Args args(argc, argv, 2, eval_options());
  if (args.help()) {
    std::fputs(usage("eval-depth",
                     "Measures depth completion like the paper: hide 80% of each object's lidar "
                     "points, generate virtual points at their pixels from the rest, and report "
                     "the bidirectional chamfer distance (metres) per strategy.",
                     eval_options())
                   .c_str(),
               stdout);
    return 0;
  }
  EvaluateOptions o;
  EvalSettings& st = o.settings;
  if (const auto s = args.get("strategies")) st.strategies = split_list(*s);
  st.seed = args.uint64_or("seed", 0);
  st.hide_fraction = args.number_or("hide", 0.8);
  st.min_points = std::size_t(args.integer_or("min-points", 15, 1, 1000000));
  o.demo = args.flag("demo");
  if (const auto f = args.get("frame")) o.frame_dir = *f;
  o.mask_dilation_px = int(args.integer_or("dilate", 0, 0, 64));
  if (const auto out = args.get("out")) o.out = *out;
  return run_eval_depth(o);
}

}  // namespace mvp::tools
