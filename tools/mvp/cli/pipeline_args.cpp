#include "cli/pipeline_args.hpp"

#include "mvp/core/error.hpp"

namespace mvp::tools {

std::vector<OptionSpec> pipeline_option_specs() {
  return {
      {"depth", "NAME",
       "depth completion, one of " + depth_strategy_list() + " (default " +
           PipelineOptions{}.depth + "; docs/ACCURACY.md compares them)"},
      {"sampler", "NAME", "mask sampler, one of " + sampler_list() + " (default uniform)"},
      {"points-per-mask", "N", "virtual points sampled per mask, tau (default 50)"},
      {"pad", "", "pad masks with fewer pixels than tau with copies of the first sample"},
      {"seed", "S", "random seed (default 0); the same seed gives identical outputs"},
      {"parity", "",
       "reproduce the reference implementation (reference pixels, first-owner frustums, padded "
       "uniform sampling, nearest depth on integer pixels, 15-column painted points)"},
      {"classes", "LIST",
       "comma-separated class names (default: the 10 nuScenes classes); masks of other classes "
       "are skipped and counted"},
      mask_border_spec(),
      {"max-pixel-distance", "PX",
       "no virtual point for a sample whose depth source is farther than PX pixels (default: no "
       "limit)"},
      {"threads", "N",
       "threads per sweep, parallel over cameras (default 1, at most 256); the output is the "
       "same for every N"},
  };
}

PipelineOptions pipeline_options(const Args& args) {
  PipelineOptions po;
  po.parity = args.flag("parity");
  // The reference preset uses nearest depth; elsewhere the default is the most accurate
  // strategy of docs/ACCURACY.md.
  po.depth = args.get_or("depth", po.parity ? "nearest" : PipelineOptions{}.depth);
  po.sampler = args.get_or("sampler", "uniform");
  po.points_per_mask = int(args.integer_or("points-per-mask", 50, 1, 1000000));
  po.pad = args.flag("pad");
  po.seed = args.uint64_or("seed", 0);
  po.max_pixel_distance = args.number_or("max-pixel-distance", po.max_pixel_distance);
  po.mask_border_px = mask_border_option(args);
  po.threads = unsigned(args.integer_or("threads", 1, 1, 256));
  if (!(po.max_pixel_distance > 0))
    detail::fail("--max-pixel-distance: ", po.max_pixel_distance, " (must be > 0)");
  return po;
}

ClassList class_list(const Args& args) {
  const auto list = args.get("classes");
  if (!list) return ClassList();
  const std::vector<std::string> names = split_list(*list);
  if (names.empty()) detail::fail("--classes: no class names in '", *list, "'");
  return ClassList(names);
}

}  // namespace mvp::tools
