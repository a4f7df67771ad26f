#pragma once
// A 2D detection: the camera it was seen in, its class, its score and its instance mask; and
// the class list that maps class ids to names and sizes the one-hot semantic feature.
#include <algorithm>
#include <cmath>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "mvp/core/error.hpp"
#include "mvp/core/mask.hpp"
#include "mvp/core/types.hpp"

namespace mvp {

struct Detection {
  int camera = 0;     // index into the rig's cameras
  int class_id = 0;   // index into the ClassList
  float score = 1;    // detector confidence, finite (usually in [0, 1])
  InstanceMask mask;  // at the camera's full image resolution
};

// Class names in id order. The default is the 10 nuScenes detection classes of the reference
// (ids 0..9), which fixes the one-hot layout of the 14-/15-column outputs.
class ClassList {
 public:
  ClassList() : ClassList(nuscenes()) {}
  explicit ClassList(std::vector<std::string> names) : names_(std::move(names)) {
    if (names_.empty()) detail::fail("ClassList: no classes");
    for (std::size_t i = 0; i < names_.size(); ++i) {
      if (names_[i].empty()) detail::fail("ClassList: class ", i, " has an empty name");
      for (std::size_t j = 0; j < i; ++j)
        if (names_[j] == names_[i])
          detail::fail("ClassList: class name '", names_[i], "' appears twice (ids ", j, " and ", i,
                       ")");
    }
  }
  static std::vector<std::string> nuscenes() {
    return {"car",     "truck",      "trailer",    "bus",          "construction_vehicle",
            "bicycle", "motorcycle", "pedestrian", "traffic_cone", "barrier"};
  }

  int size() const { return static_cast<int>(names_.size()); }
  const std::string& name(int id) const { return names_.at(static_cast<std::size_t>(id)); }
  const std::vector<std::string>& names() const { return names_; }
  std::optional<int> find(std::string_view name) const {
    const auto it = std::find(names_.begin(), names_.end(), name);
    if (it == names_.end()) return std::nullopt;
    return static_cast<int>(it - names_.begin());
  }

 private:
  std::vector<std::string> names_;
};

// Throws mvp::Error naming the first invalid detection: camera index outside
// [0, num_cameras), mask size different from that camera's image size (size_of(camera)), class
// id outside [0, num_classes), non-finite score.
template <class SizeOf>
void validate_detections(std::span<const Detection> detections, std::size_t num_cameras,
                         SizeOf&& size_of, int num_classes) {
  for (std::size_t i = 0; i < detections.size(); ++i) {
    const Detection& d = detections[i];
    if (d.camera < 0 || static_cast<std::size_t>(d.camera) >= num_cameras)
      detail::fail("detection ", i, ": camera index ", d.camera, " outside [0, ", num_cameras, ")");
    const ImageSize want = size_of(static_cast<std::size_t>(d.camera));
    const ImageSize got = d.mask.image_size();
    if (got != want)
      detail::fail("detection ", i, " (camera ", d.camera, "): mask size ", got.width, "x",
                   got.height, " differs from the camera's image size ", want.width, "x",
                   want.height);
    if (d.class_id < 0 || d.class_id >= num_classes)
      detail::fail("detection ", i, " (camera ", d.camera, "): class id ", d.class_id,
                   " outside the class list [0, ", num_classes, ")");
    if (!std::isfinite(d.score))
      detail::fail("detection ", i, " (camera ", d.camera, "): score ", d.score, " is not finite");
  }
}

inline void validate_detections(std::span<const Detection> detections,
                                std::span<const ImageSize> camera_sizes, int num_classes) {
  validate_detections(
      detections, camera_sizes.size(), [&](std::size_t c) { return camera_sizes[c]; }, num_classes);
}

}  // namespace mvp
