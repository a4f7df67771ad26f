// mvp eval-depth: depth-completion accuracy by the paper's hidden-points protocol.
#include <cstdio>
#include <sstream>

#include "args.hpp"
#include "commands.hpp"
#include "demo_scene.hpp"
#include "eval_depth.hpp"
#include "frame.hpp"
#include "mvp/core/error.hpp"
#include "mvp/io/atomic_file.hpp"
#include "outputs.hpp"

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

std::vector<std::string> split_list(const std::string& s) {
  std::vector<std::string> out;
  std::stringstream ss(s);
  std::string item;
  while (std::getline(ss, item, ','))
    if (!item.empty()) out.push_back(item);
  return out;
}

OrderedJson stats_json(const DepthErrorStats& d) {
  return {{"count", d.count},           {"mae_m", d.mae},
          {"rmse_m", d.rmse},           {"median_m", d.median},
          {"within_0_1m", d.within_01}, {"within_0_5m", d.within_05}};
}

OrderedJson report_json(const EvalReport& r) {
  OrderedJson j = {{"objects_total", r.objects_total},
                   {"objects_selected", r.objects_selected},
                   {"points_in_view", r.points_in_view},
                   {"hidden_points", r.hidden_points},
                   {"samples", r.samples}};
  OrderedJson scores = OrderedJson::array();
  for (const StrategyScore& s : r.scores)
    scores.push_back({{"strategy", s.strategy},
                      {"objects", s.objects},
                      {"objects_without_virtual", s.objects_without_virtual},
                      {"virtual_points", s.virtual_points},
                      {"chamfer_mean_m", s.chamfer_mean},
                      {"chamfer_median_m", s.chamfer_median},
                      {"virtual_to_hidden_m", s.virtual_to_hidden},
                      {"hidden_to_virtual_m", s.hidden_to_virtual},
                      {"depth_error", stats_json(s.depth)}});
  j["strategies"] = scores;
  return j;
}

void print_report(const std::string& title, const EvalReport& r) {
  std::printf("%s: %zu of %zu objects with >= min points in view, %zu hidden points, %zu samples\n",
              title.c_str(), r.objects_selected, r.objects_total, r.hidden_points, r.samples);
  std::printf("  %-19s %7s %10s %10s %9s %9s %11s\n", "strategy", "objects", "chamfer_m",
              "median_m", "v->h_m", "h->v_m", "depth_mae_m");
  for (const StrategyScore& s : r.scores)
    std::printf("  %-19s %7zu %10.3f %10.3f %9.3f %9.3f %11.3f\n", s.strategy.c_str(), s.objects,
                s.chamfer_mean, s.chamfer_median, s.virtual_to_hidden, s.hidden_to_virtual,
                s.depth.mae);
}

}  // namespace

// Objects of a frame: every 3D box, its points (the README's inclusive point-in-box test) and
// its derived masks (matched by box id).
std::vector<EvalObject> frame_objects(const Frame& frame, const DetectionSet& set) {
  std::vector<EvalObject> objects;
  const PointCloudView cloud = frame.cloud.view();
  for (const Box3& b : frame.boxes) {
    EvalObject o;
    o.label = detail::concat("box ", b.id, " (", b.class_name, ")");
    for (std::size_t d = 0; d < set.sources.size(); ++d)
      if (set.sources[d].box_id == b.id) o.detections.push_back(int(d));
    if (o.detections.empty()) continue;
    for (std::size_t i = 0; i < cloud.size(); ++i) {
      const Vec3f p = cloud.xyz(i);
      if (b.contains(p.x(), p.y(), p.z())) o.points.push_back(PointIndex(i));
    }
    objects.push_back(std::move(o));
  }
  return objects;
}

int cmd_eval_depth(int argc, char** argv) {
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
  EvalSettings st;
  if (const auto s = args.get("strategies")) st.strategies = split_list(*s);
  for (const std::string& name : st.strategies) {
    PipelineOptions po;
    po.depth = name;
    validate(po);
  }
  st.seed = args.uint64_or("seed", 0);
  st.hide_fraction = args.number_or("hide", 0.8);
  if (!(st.hide_fraction > 0 && st.hide_fraction < 1))
    detail::fail("--hide: ", st.hide_fraction, " (must be in (0, 1))");
  st.min_points = std::size_t(args.integer_or("min-points", 15, 1, 1000000));
  const bool demo = args.flag("demo");
  if (demo == bool(args.get("frame"))) detail::fail("give exactly one of --frame DIR and --demo");

  OrderedJson out = {{"command", "eval-depth"},
                     {"seed", st.seed},
                     {"hide_fraction", st.hide_fraction},
                     {"min_points", st.min_points}};
  if (demo) {
    DemoOptions dopt;
    dopt.mask_dilation_px = int(args.integer_or("dilate", 0, 0, 64));
    const DemoScene scene = make_demo_scene(dopt);
    const auto report = evaluate_hidden_points(scene.cloud_view(), scene.cameras, scene.detections,
                                               scene.objects, st);
    print_report("demo scene", report);
    out["source"] = "demo";
    out["mask_dilation_px"] = dopt.mask_dilation_px;
    out["hidden_points"] = report_json(report);
    // Against the exact rendered depth, with ordinary uniform sampling.
    OrderedJson exact = OrderedJson::array();
    std::printf("  exact depth, uniform samples:\n  %-19s %7s %9s %9s %9s %9s\n", "strategy",
                "points", "mae_m", "rmse_m", "<=0.1m", "<=0.5m");
    for (const std::string& name : st.strategies) {
      const DepthErrorStats e = exact_depth_error(scene, name, st.seed);
      std::printf("  %-19s %7zu %9.3f %9.3f %8.1f%% %8.1f%%\n", name.c_str(), e.count, e.mae,
                  e.rmse, 100 * e.within_01, 100 * e.within_05);
      OrderedJson j = stats_json(e);
      j["strategy"] = name;
      exact.push_back(j);
    }
    out["exact_depth"] = exact;
  } else {
    const Frame frame = load_frame(args.required("frame"));
    if (frame.boxes.empty())
      detail::fail((frame.dir / "boxes.txt").string(), ": eval-depth needs 3D boxes");
    const DetectionSet set = load_derived_masks(frame, ClassList());
    const auto cameras = pinhole_cameras<float>(frame.calib);
    const auto objects = frame_objects(frame, set);
    const auto report =
        evaluate_hidden_points(frame.cloud.view(), cameras, set.detections, objects, st);
    print_report(frame.dir.string(), report);
    out["source"] = frame.dir.string();
    out["hidden_points"] = report_json(report);
  }
  if (const auto path = args.get("out")) io::write_file(*path, out.dump(1) + "\n");
  return 0;
}

}  // namespace mvp::tools
