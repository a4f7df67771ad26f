#include "app/frame.hpp"

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <map>
#include <nlohmann/json.hpp>
#include <numeric>
#include <sstream>

#include "app/image_io.hpp"
#include "app/mask_table.hpp"
#include "mvp/core/error.hpp"
#include "mvp/core/mask_builders.hpp"
#include "mvp/io/coco_rle.hpp"
#include "mvp/io/coco_rle_json.hpp"
#include "mvp/io/json.hpp"
#include "mvp/io/read_file.hpp"

namespace mvp::tools {

namespace {
// The point in the box's local frame (x along the heading, z up, origin at the centre).
Eigen::Vector3d box_local(const Box3& b, double px, double py, double pz) {
  const double dx = px - b.x, dy = py - b.y, dz = pz - b.z;
  const double c = std::cos(b.yaw), s = std::sin(b.yaw);
  return {dx * c + dy * s, -dx * s + dy * c, dz};
}
}  // namespace

bool Box3::contains(double px, double py, double pz) const {
  const Eigen::Vector3d p = box_local(*this, px, py, pz);
  return std::abs(p.x()) <= l / 2 && std::abs(p.y()) <= w / 2 && std::abs(p.z()) <= h / 2;
}

double Box3::distance(double px, double py, double pz) const {
  const Eigen::Vector3d p = box_local(*this, px, py, pz);
  // Per axis, how far the point lies beyond the face (0 between the two faces).
  const Eigen::Vector3d beyond = (p.cwiseAbs() - Eigen::Vector3d(l / 2, w / 2, h / 2)).cwiseMax(0);
  return beyond.norm();
}

namespace {

std::vector<Box3> read_boxes(const std::filesystem::path& path) {
  std::istringstream in(io::read_file(path, io::FileLimits::text, "boxes file"));
  std::vector<Box3> boxes;
  std::string line;
  for (int line_no = 1; std::getline(in, line); ++line_no) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream is(line);
    Box3 b;
    if (!(is >> b.id >> b.class_name >> b.x >> b.y >> b.z >> b.l >> b.w >> b.h >> b.yaw))
      detail::fail(path.string(), ":", line_no, ": expected 'id class x y z l w h yaw ...'");
    if (!(is >> b.num_lidar_pts)) b.num_lidar_pts = -1;
    if (b.id != static_cast<int>(boxes.size()))
      detail::fail(path.string(), ":", line_no, ": box id ", b.id, " (ids must be 0, 1, 2, ...)");
    for (double v : {b.x, b.y, b.z, b.l, b.w, b.h, b.yaw})
      if (!std::isfinite(v)) detail::fail(path.string(), ":", line_no, ": non-finite value");
    boxes.push_back(b);
  }
  return boxes;
}

}  // namespace

void order_detections(DetectionSet& set) {
  std::vector<std::size_t> idx(set.detections.size());
  std::iota(idx.begin(), idx.end(), std::size_t{0});
  std::stable_sort(idx.begin(), idx.end(), [&](std::size_t a, std::size_t b) {
    const Detection &da = set.detections[a], &db = set.detections[b];
    if (da.camera != db.camera) return da.camera < db.camera;
    return da.score > db.score;
  });
  DetectionSet sorted;
  sorted.skipped_unknown_class = set.skipped_unknown_class;
  sorted.skipped_classes = set.skipped_classes;
  sorted.skipped_empty = set.skipped_empty;
  sorted.skipped_low_score = set.skipped_low_score;
  for (std::size_t i : idx) {
    sorted.detections.push_back(std::move(set.detections[i]));
    sorted.sources.push_back(std::move(set.sources[i]));
  }
  set = std::move(sorted);
}

namespace {

void note_skipped_class(DetectionSet& set, const std::string& name) {
  set.skipped_unknown_class++;
  if (std::find(set.skipped_classes.begin(), set.skipped_classes.end(), name) ==
      set.skipped_classes.end()) {
    set.skipped_classes.push_back(name);
    std::sort(set.skipped_classes.begin(), set.skipped_classes.end());
  }
}

}  // namespace

Frame load_frame(const std::filesystem::path& dir) {
  if (!std::filesystem::is_directory(dir)) detail::fail(dir.string(), ": not a frame directory");
  Frame f;
  f.dir = dir;
  f.calib = io::read_calib_json((dir / "calib.json").string());
  f.cloud = io::read_lidar_bin((dir / f.calib.lidar.file).string(), f.calib.lidar.num_fields,
                               f.calib.lidar.num_points);
  if (std::filesystem::exists(dir / "boxes.txt")) f.boxes = read_boxes(dir / "boxes.txt");
  return f;
}

std::optional<int> map_class(const std::string& name, const ClassList& classes) {
  if (const auto id = classes.find(name)) return id;
  static const std::map<std::string, std::string> kitti = {{"Car", "car"},
                                                           {"Van", "car"},
                                                           {"Truck", "truck"},
                                                           {"Tram", "bus"},
                                                           {"Pedestrian", "pedestrian"},
                                                           {"Person_sitting", "pedestrian"},
                                                           {"Cyclist", "bicycle"}};
  const auto it = kitti.find(name);
  if (it == kitti.end()) return std::nullopt;
  return classes.find(it->second);
}

DetectionSet load_derived_masks(const Frame& frame, const ClassList& classes, float score) {
  DetectionSet set;
  for (std::size_t c = 0; c < frame.calib.cameras.size(); ++c) {
    const io::CameraCalib& cam = frame.calib.cameras[c];
    const auto png = frame.dir / "masks_derived" / (cam.name + ".png");
    const auto txt = frame.dir / "masks_derived" / (cam.name + ".txt");
    // The header first: a mask of the wrong size is refused before it is decoded.
    const EncodedImage encoded = read_encoded_image(png);
    if (encoded.info.size() != cam.size)
      detail::fail(png.string(), ": mask image is ", encoded.info.width, "x", encoded.info.height,
                   ", camera ", cam.name, " is ", cam.size.width, "x", cam.size.height);
    const Image16 labels = decode_label_image(encoded);
    auto masks = masks_from_label_image(labels.pixels.data(), labels.size(),
                                        static_cast<std::size_t>(labels.width));
    std::map<std::uint32_t, std::size_t> by_label;
    for (std::size_t i = 0; i < masks.size(); ++i) by_label[masks[i].label] = i;

    const auto rows =
        parse_mask_table(io::read_file(txt, io::FileLimits::text, "mask table"), txt.string());
    for (const MaskTableRow& row : rows) {
      const int line_no = row.line;
      const long long value = row.mask_value, box = row.box_id, pixels = row.visible_pixels;
      const std::string& cls = row.class_name;
      const auto it = by_label.find(std::uint32_t(value));
      const std::size_t have = it == by_label.end() ? 0 : masks[it->second].mask.num_pixels();
      if (static_cast<long long>(have) != pixels)
        detail::fail(txt.string(), ":", line_no, ": visible_pixels = ", pixels, " but ",
                     png.filename().string(), " has ", have, " pixels of value ", value);
      if (have == 0) {
        set.skipped_empty++;
        continue;
      }
      const auto id = map_class(cls, classes);
      if (!id) {
        note_skipped_class(set, cls);
        continue;
      }
      Detection d;
      d.camera = static_cast<int>(c);
      d.class_id = *id;
      d.score = score;
      d.mask = std::move(masks[it->second].mask);
      set.detections.push_back(std::move(d));
      set.sources.push_back({detail::concat(cam.name, " mask ", value, " (box ", box, ")"),
                             static_cast<int>(box), cls});
    }
  }
  order_detections(set);
  return set;
}

namespace {

// One detection entry whose camera is known: score, class and mask, then the drop rules.
void append_coco_entry(const nlohmann::json& e, const std::string& where, int camera,
                       ImageSize size, const ClassList& classes, float min_score, DetectionSet& set,
                       io::CocoRleScratch& scratch) {
  // Score.
  if (!e.contains("score") || !e["score"].is_number())
    detail::fail(where, ".score: expected a number");
  const double score = e["score"].get<double>();
  if (!std::isfinite(score)) detail::fail(where, ".score: not finite");
  // Class.
  std::optional<int> class_id;
  std::string class_name;
  if (e.contains("category_id")) {
    if (!e["category_id"].is_number_integer())
      detail::fail(where, ".category_id: expected an integer");
    const long long id = e["category_id"].get<long long>();
    if (id < 0 || id >= classes.size())
      detail::fail(where, ".category_id: ", id, " outside the class list [0, ", classes.size(),
                   ")");
    class_id = static_cast<int>(id);
    class_name = classes.name(*class_id);
  } else {
    const char* key = e.contains("category") ? "category" : "class_name";
    if (!e.contains(key) || !e[key].is_string())
      detail::fail(where, ": needs 'category_id' or a class name in 'category' / 'class_name'");
    class_name = e[key].get<std::string>();
    class_id = map_class(class_name, classes);
  }
  // Mask.
  if (!e.contains("segmentation")) detail::fail(where, ".segmentation: missing");
  const std::string sw = where + ".segmentation";
  const io::CocoRle rle = io::coco_rle_from_json(e["segmentation"], sw);
  InstanceMask mask = io::coco_rle_decode(rle, size, sw, scratch);
  if (score < min_score) {
    set.skipped_low_score++;
    return;
  }
  if (!class_id) {
    note_skipped_class(set, class_name);
    return;
  }
  if (mask.empty()) {
    set.skipped_empty++;
    return;
  }
  Detection d;
  d.camera = camera;
  d.class_id = *class_id;
  d.score = static_cast<float>(score);
  d.mask = std::move(mask);
  set.detections.push_back(std::move(d));
  set.sources.push_back({where, -1, class_name});
}

}  // namespace

void append_coco_entries(const nlohmann::json& list, const std::string& label, int camera,
                         ImageSize size, const ClassList& classes, float min_score,
                         DetectionSet& set, io::CocoRleScratch& scratch) {
  if (!list.is_array()) detail::fail(label, ": expected a JSON list of detections");
  for (std::size_t i = 0; i < list.size(); ++i) {
    const nlohmann::json& e = list[i];
    const std::string where = detail::concat(label, "[", i, "]");
    if (!e.is_object()) detail::fail(where, ": expected an object");
    append_coco_entry(e, where, camera, size, classes, min_score, set, scratch);
  }
}

DetectionSet load_coco_detections(const std::filesystem::path& path, const Frame& frame,
                                  const ClassList& classes, float min_score) {
  const auto root = io::parse_json_strict<nlohmann::json>(
      io::read_file(path, io::FileLimits::json, "detections file"), path.string());
  if (!root.is_array()) detail::fail(path.string(), ": expected a JSON list of detections");
  DetectionSet set;
  io::CocoRleScratch scratch;
  for (std::size_t i = 0; i < root.size(); ++i) {
    const nlohmann::json& e = root[i];
    const std::string where = detail::concat(path.filename().string(), "[", i, "]");
    if (!e.is_object()) detail::fail(where, ": expected an object");
    // Camera.
    int camera = -1;
    if (e.contains("camera")) {
      if (!e["camera"].is_string()) detail::fail(where, ".camera: expected a string");
      const std::string name = e["camera"];
      if (const std::string problem = io::portable_name_problem(name); !problem.empty())
        detail::fail(where, ".camera: ", problem);
      for (std::size_t c = 0; c < frame.calib.cameras.size(); ++c)
        if (frame.calib.cameras[c].name == name) camera = static_cast<int>(c);
      if (camera < 0) detail::fail(where, ".camera: unknown camera '", name, "'");
    } else if (e.contains("file_name")) {
      if (!e["file_name"].is_string()) detail::fail(where, ".file_name: expected a string");
      const std::string name = std::filesystem::path(e["file_name"].get<std::string>()).filename();
      for (std::size_t c = 0; c < frame.calib.cameras.size(); ++c)
        if (std::filesystem::path(frame.calib.cameras[c].file).filename() == name)
          camera = static_cast<int>(c);
      if (camera < 0) detail::fail(where, ".file_name: no camera has image '", name, "'");
    } else {
      detail::fail(where, ": needs 'camera' or 'file_name'");
    }
    append_coco_entry(e, where, camera, frame.calib.cameras[static_cast<std::size_t>(camera)].size,
                      classes, min_score, set, scratch);
  }
  order_detections(set);
  return set;
}

}  // namespace mvp::tools
