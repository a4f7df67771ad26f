#include "app/evaluate.hpp"

#include <cstdio>

#include "app/box_distance.hpp"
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

// The box-distance evaluation, printed and as JSON.
OrderedJson box_distance_report(const PointCloudView& cloud, std::span<const RigCamera> cameras,
                                std::span<const Detection> detections,
                                std::span<const Box3* const> box_of, const EvalSettings& st) {
  const PipelineOptions base = st.pipeline(PipelineOptions{}.depth);
  const BoxDistanceReport report =
      evaluate_box_distance(cloud, cameras, detections, box_of, st.strategies, base);
  std::printf(
      "  distance of virtual points to their own object's box (uniform, %d per mask; %zu masks, "
      "%zu holding a point of their box):\n"
      "  %-19s %7s %7s %7s %7s %7s %6s %7s %8s %7s\n",
      base.points_per_mask, report.masks, report.masks_with_object_points, "strategy", "points",
      "mean_m", "med_m", "<=0.3m", ">1m", "masks", "recall", "pts/mask", "dropped");
  OrderedJson j = OrderedJson::array();
  for (const BoxDistanceScore& s : report.scores) {
    std::printf("  %-19s %7zu %7.3f %7.3f %6.1f%% %6.1f%% %6zu %6.1f%% %8.1f %7zu\n",
                s.strategy.c_str(), s.virtual_points, s.mean_m, s.median_m, 100 * s.within_0_3m,
                100 * s.beyond_1m, s.masks, 100 * s.recall(), s.points_per_mask(),
                s.dropped_no_depth + s.dropped_unproject);
    j.push_back({{"strategy", s.strategy},
                 {"virtual_points", s.virtual_points},
                 {"mean_m", s.mean_m},
                 {"median_m", s.median_m},
                 {"within_0_3m", s.within_0_3m},
                 {"beyond_1m", s.beyond_1m},
                 {"masks", s.masks},
                 {"masks_with_virtual", s.masks_with_virtual},
                 {"masks_empty_frustum", s.masks_empty_frustum},
                 {"recall", s.recall()},
                 {"points_per_mask", s.points_per_mask()},
                 {"samples", s.samples},
                 {"dropped_no_depth", s.dropped_no_depth},
                 {"dropped_unproject", s.dropped_unproject},
                 {"frustum_removed", s.frustum_removed},
                 {"frustum_hidden", s.frustum_hidden}});
  }
  return {{"masks", report.masks},
          {"masks_with_object_points", report.masks_with_object_points},
          {"strategies", j}};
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
  if (st.strategies.empty()) detail::fail("--strategies: no strategies to evaluate");
  for (std::size_t i = 0; i < st.strategies.size(); ++i)
    for (std::size_t j = 0; j < i; ++j)
      if (st.strategies[i] == st.strategies[j])
        detail::fail("--strategies: '", st.strategies[i], "' appears twice");
  for (const std::string& name : st.strategies) validate(st.pipeline(name));
  if (!(st.hide_fraction > 0 && st.hide_fraction < 1))
    detail::fail("--hide: ", st.hide_fraction, " (must be in (0, 1))");
  if (o.demo == bool(o.frame_dir)) detail::fail("give exactly one of --frame DIR and --demo");

  OrderedJson out = {{"command", "eval-depth"},
                     {"seed", st.seed},
                     {"hide_fraction", st.hide_fraction},
                     {"min_points", st.min_points},
                     {"mask_border_px",
                      st.mask_border_px ? OrderedJson(*st.mask_border_px) : OrderedJson(nullptr)}};
  if (o.demo) {
    DemoOptions dopt;
    dopt.seed = o.scene_seed;
    dopt.mask_dilation_px = o.mask_dilation_px;
    dopt.mask_erosion_px = o.mask_erosion_px;
    dopt.mask_shift_px = o.mask_shift_px;
    const DemoScene scene = make_demo_scene(dopt);
    const auto report = evaluate_hidden_points(scene.cloud_view(), scene.cameras, scene.detections,
                                               scene.objects, st);
    print_report("demo scene", report);
    out["source"] = "demo";
    out["scene_seed"] = dopt.seed;
    out["mask_dilation_px"] = dopt.mask_dilation_px;
    out["mask_erosion_px"] = dopt.mask_erosion_px;
    out["mask_shift_px"] = {dopt.mask_shift_px.dx, dopt.mask_shift_px.dy};
    out["hidden_points"] = report_json(report);
    out["box_distance"] = box_distance_report(scene.cloud_view(), scene.cameras, scene.detections,
                                              scene.detection_boxes(), st);
    // Against the exact rendered depth, with ordinary uniform sampling.
    OrderedJson exact = OrderedJson::array();
    std::printf("  exact depth, uniform samples:\n  %-19s %7s %9s %9s %9s %9s\n", "strategy",
                "points", "mae_m", "rmse_m", "<=0.1m", "<=0.5m");
    for (const std::string& name : st.strategies) {
      const DepthErrorStats e = exact_depth_error(scene, st.pipeline(name));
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
    std::vector<const Box3*> box_of;
    for (const DetectionSource& src : set.sources)
      box_of.push_back(src.box_id >= 0 && std::size_t(src.box_id) < frame.boxes.size()
                           ? &frame.boxes[std::size_t(src.box_id)]
                           : nullptr);
    out["box_distance"] =
        box_distance_report(frame.cloud.view(), cameras, set.detections, box_of, st);
  }
  if (o.out) io::write_file(*o.out, out.dump(1) + "\n");
  return 0;
}

}  // namespace mvp::tools
