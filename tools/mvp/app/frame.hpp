#pragma once
// Loading of one frame directory of the layout in data/ (calib.json, lidar.bin,
// boxes.txt, masks_derived/<camera>.png + .txt) and of COCO-style detection results, into the
// library's types. Every error throws mvp::Error naming the file and the field.
#include <cstdint>
#include <filesystem>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "mvp/camera/any_model.hpp"
#include "mvp/camera/camera.hpp"
#include "mvp/camera/pinhole.hpp"
#include "mvp/core/detection.hpp"
#include "mvp/io/calib.hpp"
#include "mvp/io/coco_rle.hpp"
#include "mvp/io/lidar_bin.hpp"

namespace mvp::tools {

// A 3D box of boxes.txt, in the lidar frame: geometric centre, size along heading / width /
// height, yaw about lidar +z.
struct Box3 {
  int id = 0;
  std::string class_name;
  double x = 0, y = 0, z = 0, l = 0, w = 0, h = 0, yaw = 0;
  long long num_lidar_pts = -1;
  bool contains(double px, double py, double pz) const;  // the README's inclusive test
  // Euclidean distance (metres) from the point to the box, 0 inside it or on its surface.
  double distance(double px, double py, double pz) const;
};

struct Frame {
  std::filesystem::path dir;
  io::FrameCalib calib;
  io::LidarCloud cloud;
  std::vector<Box3> boxes;  // empty when the frame has no boxes.txt
};

// Reads calib.json, the lidar file it names (checking num_points) and boxes.txt if present.
Frame load_frame(const std::filesystem::path& dir);

// One camera of a rig: the model named `model` (camera/models.hpp) with K's fx, fy, cx, cy and
// the model's distortion coefficients, cam_from_lidar and the image size, all converted to
// Scalar as the tool converts calib.json's. Throws mvp::Error for a K with skew or a coefficient
// count the model does not take.
template <class Scalar>
Camera<AnyModel<Scalar>> rig_camera(std::string_view model, const Mat3d& K,
                                    std::span<const double> distortion,
                                    const Rigid3d& cam_from_lidar, ImageSize size) {
  const Pinhole<Scalar> k = Pinhole<Scalar>::from_K(K.cast<Scalar>());  // checks K's shape
  const std::vector<Scalar> coeffs(distortion.begin(), distortion.end());
  return {AnyModel<Scalar>::from_name(model, k.fx(), k.fy(), k.cx(), k.cy(), coeffs),
          cam_from_lidar.cast<Scalar>(), size};
}

// The rig's cameras in calib order: each camera's model ("model", default pinhole) with K's
// fx, fy, cx, cy and its "distortion" coefficients, T_cam_from_lidar and the image size
// (rig_camera). Throws mvp::Error naming the camera.
template <class Scalar>
std::vector<Camera<AnyModel<Scalar>>> rig_cameras(const io::FrameCalib& calib) {
  std::vector<Camera<AnyModel<Scalar>>> cams;
  for (const io::CameraCalib& c : calib.cameras) {
    try {
      cams.push_back(rig_camera<Scalar>(c.model, c.K, c.distortion, c.cam_from_lidar, c.size));
    } catch (const Error& e) {
      detail::fail("calib.json: cameras.", c.name, " (model ", c.model, "): ", e.what());
    }
  }
  return cams;
}

// The same for a rig of pinhole cameras only (benchmarks of the monomorphic path); throws
// mvp::Error naming a camera of another model.
template <class Scalar>
std::vector<Camera<Pinhole<Scalar>>> pinhole_cameras(const io::FrameCalib& calib) {
  std::vector<Camera<Pinhole<Scalar>>> cams;
  for (const Camera<AnyModel<Scalar>>& c : rig_cameras<Scalar>(calib)) {
    const auto* pinhole = c.model.template get_if<Pinhole<Scalar>>();
    if (!pinhole)
      detail::fail("calib.json: camera ", cams.size(), " has model ", c.model.model_name(),
                   ", not pinhole");
    cams.emplace_back(*pinhole, c.cam_from_lidar, c.size);
  }
  return cams;
}

// Detections with where they came from, for summaries and pictures.
struct DetectionSource {
  std::string label;  // e.g. "CAM_FRONT mask 3 (box 17)" or "detections.json[12]"
  int box_id = -1;    // derived masks: the box id in boxes.txt
  std::string class_name;
};

struct DetectionSet {
  std::vector<Detection> detections;  // grouped by camera (calib order), then by descending score
  std::vector<DetectionSource> sources;
  std::size_t skipped_unknown_class = 0;     // masks whose class is not in the class list
  std::vector<std::string> skipped_classes;  // their class names (unique, sorted)
  std::size_t skipped_empty = 0;             // masks without pixels
  std::size_t skipped_low_score = 0;         // below --min-score
};

// Maps a dataset class name onto the class list: the name itself if listed, else the KITTI
// table (Car, Van -> car; Truck -> truck; Tram -> bus; Pedestrian, Person_sitting ->
// pedestrian; Cyclist -> bicycle), else nullopt (skipped and counted by the loaders).
std::optional<int> map_class(const std::string& name, const ClassList& classes);

// masks_derived/<camera>.png and .txt of every camera; score `score` for each mask (the
// derived masks have none).
DetectionSet load_derived_masks(const Frame& frame, const ClassList& classes, float score = 1.0f);

// COCO-style results (a JSON list as detectron2 writes them): each entry names its camera by
// "camera" (calib camera name) or "file_name" (the camera's image file), its class by
// "category_id" (index into the class list) or "category"/"class_name" (a name, mapped with
// map_class), a "score" and "segmentation": {"size": [h, w], "counts": string or list}.
// Entries with score < min_score are dropped and counted. Detections are ordered by camera,
// then by descending score (stable), the order the reference's FirstOwner rule expects.
DetectionSet load_coco_detections(const std::filesystem::path& path, const Frame& frame,
                                  const ClassList& classes, float min_score = 0.0f);

// The entries of one image's COCO-style results (a parsed JSON list, as detectron2 writes them
// per image), all of camera `camera` with image size `size`: read as load_coco_detections
// reads its entries, except that the camera comes from the caller (the dataset runner knows it
// from the file's path; an entry's own "camera" or "file_name" is not consulted). `label`
// names the file in errors. Appends to `set` unordered; call order_detections at the end.
void append_coco_entries(const nlohmann::json& list, const std::string& label, int camera,
                         ImageSize size, const ClassList& classes, float min_score,
                         DetectionSet& set, io::CocoRleScratch& scratch);

// Sorts a set by camera, then descending score, keeping file order among equals (the order
// the reference's FirstOwner rule expects).
void order_detections(DetectionSet& set);

}  // namespace mvp::tools
