#include "app/outputs.hpp"

#include "mvp/core/error.hpp"
#include "mvp/generator/layout.hpp"
#include "mvp/io/npy.hpp"
#include "mvp/version.hpp"

namespace mvp::tools {

void stage_point_arrays(io::OutputTransaction& tx, const std::filesystem::path& dir,
                        const GeneratorOutput<float>& out, const PointCloudView& cloud,
                        std::size_t painted_fields) {
  std::vector<float> rows;
  const std::size_t m = out.virtual_points.size();
  const std::size_t vcols = virtual_rows(out, rows);
  io::write_npy(tx.stage(dir / "virtual_points.npy"), {m, vcols}, rows);

  std::vector<std::int32_t> meta;
  io::write_npy(tx.stage(dir / "virtual_meta.npy"), {m, virtual_meta_rows(out, meta)}, meta);

  const std::size_t p = out.painted_index.size();
  const std::size_t pcols = painted_rows(out, cloud, painted_fields, rows);
  io::write_npy(tx.stage(dir / "painted_points.npy"), {p, pcols}, rows);
  std::vector<std::int64_t> index(out.painted_index.begin(), out.painted_index.end());
  io::write_npy(tx.stage(dir / "painted_index.npy"), {p}, index);
}

OrderedJson make_summary(const OrderedJson& parameters, const PipelineResult& r,
                         const std::vector<std::string>& camera_names,
                         const std::vector<Detection>& detections,
                         const std::vector<DetectionSource>& sources, const ClassList& classes,
                         const DetectionSet* loading) {
  const GeneratorOutput<float>& out = r.out;
  OrderedJson s;
  s["format_version"] = output_format_version;
  s["mvp_version"] = version_string;
  OrderedJson p = parameters;
  p["depth"] = r.depth;
  p["sampler"] = r.sampler;
  p["frustum"] = r.frustum;
  p["pixel_convention"] = r.convention;
  p["classes"] = classes.names();
  s["parameters"] = p;

  const SweepStats& t = out.totals;
  s["totals"] = {{"input_points", t.input_points},
                 {"non_finite_points", t.non_finite_points},
                 {"projections", t.projections},
                 {"detections", t.detections},
                 {"empty_frustums", t.empty_frustums},
                 {"frustum_points", t.frustum_points},
                 {"frustum_removed", t.frustum_removed},
                 {"frustum_hidden", t.frustum_hidden},
                 {"samples", t.samples},
                 {"virtual_points", t.virtual_points},
                 {"no_neighbor", t.no_neighbor},
                 {"unproject_failed", t.unproject_failed},
                 {"painted_points", t.painted_points}};
  if (loading)
    s["skipped_detections"] = {{"unknown_class", loading->skipped_unknown_class},
                               {"unknown_class_names", loading->skipped_classes},
                               {"empty_mask", loading->skipped_empty},
                               {"low_score", loading->skipped_low_score}};

  std::vector<std::size_t> cam_dets(camera_names.size(), 0), cam_virtual(camera_names.size(), 0);
  for (const Detection& d : detections) cam_dets[static_cast<std::size_t>(d.camera)]++;
  for (const auto& vp : out.virtual_points) cam_virtual[static_cast<std::size_t>(vp.camera)]++;
  OrderedJson cams = OrderedJson::array();
  for (std::size_t c = 0; c < camera_names.size(); ++c) {
    const CameraProjectionStats& cs = out.camera_stats[c];
    cams.push_back({{"index", c},
                    {"name", camera_names[c]},
                    {"in_image", cs.in_image},
                    {"rejected_by_model", cs.rejected_by_model},
                    {"outside_image", cs.outside_image},
                    {"detections", cam_dets[c]},
                    {"virtual_points", cam_virtual[c]}});
  }
  s["cameras"] = cams;

  OrderedJson dets = OrderedJson::array();
  for (std::size_t i = 0; i < detections.size(); ++i) {
    const Detection& d = detections[i];
    const DetectionStats& ds = out.detection_stats[i];
    OrderedJson j = {{"index", i},
                     {"camera", d.camera},
                     {"class", classes.name(d.class_id)},
                     {"class_id", d.class_id},
                     {"score", d.score},
                     {"source", i < sources.size() ? sources[i].label : std::string()},
                     {"mask_pixels", ds.mask_pixels},
                     {"frustum_points", ds.frustum_points},
                     {"frustum_removed", ds.frustum_removed},
                     {"frustum_hidden", ds.frustum_hidden},
                     {"samples", ds.samples},
                     {"virtual_points", ds.virtual_points},
                     {"no_neighbor", ds.no_neighbor},
                     {"unproject_failed", ds.unproject_failed},
                     {"empty_frustum", ds.empty_frustum}};
    dets.push_back(j);
  }
  s["detections"] = dets;
  return s;
}

io::OutputSet open_output_set(const std::filesystem::path& dir) {
  io::OutputSetOptions options;
  options.legacy_markers = {"summary.json"};
  return io::OutputSet(dir, std::move(options));
}

}  // namespace mvp::tools
