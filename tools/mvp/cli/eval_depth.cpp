// `mvp eval-depth`: the argv front-end of app/evaluate.hpp.
#include <cstdio>
#include <cstdlib>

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
      {"scene-seed", "S", "with --demo: the synthetic scene's seed (default 0)"},
      {"dilate", "PX", "with --demo: grow the exact masks by PX pixels (segmentation that bleeds)"},
      {"erode", "PX",
       "with --demo: then shrink them by PX pixels (segmentation that misses the rim)"},
      {"shift", "DX,DY", "with --demo: then move them by DX pixels right and DY down (misaligned)"},
      {"strategies", "LIST", "comma-separated depth strategies (default: all)"},
      mask_border_spec(),
      {"seed", "S", "seed of the hidden-point draw (default 0)"},
      {"hide", "FRACTION", "share of each object's points hidden (default 0.8)"},
      {"min-points", "N", "objects need at least N lidar points in view (default 15)"},
      {"out", "FILE", "also write the report as JSON"},
  };
  return specs;
}

// "DX,DY": two integers in [-64, 64].
sim::PixelShift parse_shift(const std::string& text) {
  const std::vector<std::string> parts = split_list(text);
  int v[2] = {0, 0};
  bool ok = parts.size() == 2;
  for (std::size_t i = 0; ok && i < 2; ++i) {
    char* end = nullptr;
    const long x = std::strtol(parts[i].c_str(), &end, 10);
    ok = *end == '\0' && x >= -64 && x <= 64;
    v[i] = int(x);
  }
  if (!ok) detail::fail("--shift: '", text, "' (expected DX,DY: two integers in [-64, 64])");
  return {v[0], v[1]};
}

}  // namespace

int cli_eval_depth(int argc, char** argv) {
  const Args args(argc, argv, 2, eval_options());
  if (args.help()) {
    std::fputs(usage("eval-depth",
                     "Measures depth completion like the paper: hide 80% of each object's lidar "
                     "points, generate virtual points at their pixels from the rest, and report "
                     "the bidirectional chamfer distance (metres) per strategy; then, with "
                     "ordinary sampling, the distance of every virtual point to its own "
                     "object's 3D box, the recall and the dropped samples.",
                     eval_options())
                   .c_str(),
               stdout);
    return 0;
  }
  EvaluateOptions o;
  EvalSettings& st = o.settings;
  if (const auto s = args.get("strategies")) {
    st.strategies = split_list(*s);
    if (st.strategies.empty()) detail::fail("--strategies: no strategy names in '", *s, "'");
  }
  st.seed = args.uint64_or("seed", 0);
  st.hide_fraction = args.number_or("hide", 0.8);
  st.min_points = std::size_t(args.integer_or("min-points", 15, 1, 1000000));
  st.mask_border_px = mask_border_option(args);
  o.demo = args.flag("demo");
  o.scene_seed = args.uint64_or("scene-seed", 0);
  if (const auto f = args.get("frame")) o.frame_dir = *f;
  o.mask_dilation_px = int(args.integer_or("dilate", 0, 0, 64));
  o.mask_erosion_px = int(args.integer_or("erode", 0, 0, 64));
  if (const auto s = args.get("shift")) o.mask_shift_px = parse_shift(*s);
  if (const auto out = args.get("out")) o.out = *out;
  return run_eval_depth(o);
}

}  // namespace mvp::tools
