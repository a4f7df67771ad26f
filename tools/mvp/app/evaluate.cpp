#include "app/evaluate.hpp"

#include <cstdio>

#include "app/demo_scene.hpp"
#include "app/outputs.hpp"
#include "mvp/core/error.hpp"
#include "mvp/io/atomic_file.hpp"

namespace mvp::tools {
namespace {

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

int run_eval_depth(const EvaluateOptions& o) {
  const EvalSettings& st = o.settings;
  for (const std::string& name : st.strategies) {
    PipelineOptions po;
    po.depth = name;
    validate(po);
  }
  if (!(st.hide_fraction > 0 && st.hide_fraction < 1))
    detail::fail("--hide: ", st.hide_fraction, " (must be in (0, 1))");
  if (o.demo == bool(o.frame_dir)) detail::fail("give exactly one of --frame DIR and --demo");

  OrderedJson out = {{"command", "eval-depth"},
                     {"seed", st.seed},
                     {"hide_fraction", st.hide_fraction},
                     {"min_points", st.min_points}};
  if (o.demo) {
    DemoOptions dopt;
    dopt.mask_dilation_px = o.mask_dilation_px;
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
    const Frame frame = load_frame(*o.frame_dir);
    if (frame.boxes.empty())
      detail::fail((frame.dir / "boxes.txt").string(), ": eval-depth needs 3D boxes");
    const DetectionSet set = load_derived_masks(frame, ClassList());
    const auto cameras = rig_cameras<float>(frame.calib);
    const auto objects = frame_objects(frame, set);
    const auto report =
        evaluate_hidden_points(frame.cloud.view(), cameras, set.detections, objects, st);
    print_report(frame.dir.string(), report);
    out["source"] = frame.dir.string();
    out["hidden_points"] = report_json(report);
  }
  if (o.out) io::write_file(*o.out, out.dump(1) + "\n");
  return 0;
}

}  // namespace mvp::tools
