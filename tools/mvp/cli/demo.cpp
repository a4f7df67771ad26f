// `mvp demo`: the argv front-end of app/demo.hpp.
#include <cstdio>

#include "app/demo.hpp"
#include "cli/args.hpp"
#include "cli/commands.hpp"

namespace mvp::tools {
namespace {

const std::vector<OptionSpec>& demo_options() {
  static const std::vector<OptionSpec> specs = {
      {"out", "DIR", "output directory (default demo_output), created if missing"},
      {"seed", "S", "seed of the scene and of the sampling (default 0)"},
      {"depth", "NAME",
       "depth completion, one of " + depth_strategy_list() + " (default " +
           PipelineOptions{}.depth + "; docs/ACCURACY.md compares them)"},
      {"sampler", "NAME", "mask sampler, one of " + sampler_list() + " (default uniform)"},
      {"points-per-mask", "N", "virtual points sampled per mask (default 50)"},
      mask_border_spec(),
      {"dilate", "PX", "grow the exact masks by PX pixels to imitate bleeding segmentation"},
  };
  return specs;
}

}  // namespace

int cli_demo(int argc, char** argv) {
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
  DemoRunOptions o;
  o.out_dir = args.get_or("out", "demo_output");
  o.pipeline.depth = args.get_or("depth", PipelineOptions{}.depth);
  o.pipeline.sampler = args.get_or("sampler", "uniform");
  o.pipeline.points_per_mask = int(args.integer_or("points-per-mask", 50, 1, 1000000));
  o.pipeline.seed = args.uint64_or("seed", 0);
  o.pipeline.mask_border_px = mask_border_option(args);
  o.mask_dilation_px = int(args.integer_or("dilate", 0, 0, 64));
  return run_demo(o);
}

}  // namespace mvp::tools
