// mvp.load_frame (a frame directory, read by the tool's own loaders: exactly what
// `mvp generate --frame DIR` uses) and mvp.demo_scene (the synthetic scene of `mvp demo`, with
// exact depth).
#include <pybind11/stl.h>
#include <pybind11/stl/filesystem.h>

#include <optional>
#include <string>

#include "app/demo_scene.hpp"
#include "app/frame.hpp"
#include "module.hpp"

namespace mvp::python {
namespace {

using FloatArray = py::array_t<float, py::array::c_style | py::array::forcecast>;

// The arrays of a frame view its C++ storage; the Python frame object is their base.
py::array_t<float> cloud_array(const PointCloudView& v, py::handle owner) {
  constexpr auto item = static_cast<py::ssize_t>(sizeof(float));
  return py::array_t<float>(
      {static_cast<py::ssize_t>(v.size()), static_cast<py::ssize_t>(v.num_fields())},
      {static_cast<py::ssize_t>(v.point_stride()) * item,
       static_cast<py::ssize_t>(v.field_stride()) * item},
      v.data(), owner);
}

py::array_t<double> box_array(const std::vector<tools::Box3>& boxes) {
  std::vector<double> rows;
  for (const tools::Box3& b : boxes) rows.insert(rows.end(), {b.x, b.y, b.z, b.l, b.w, b.h, b.yaw});
  return adopt(std::move(rows), {static_cast<py::ssize_t>(boxes.size()), 7});
}

std::vector<std::string> box_classes(const std::vector<tools::Box3>& boxes) {
  std::vector<std::string> names;
  for (const tools::Box3& b : boxes) names.push_back(b.class_name);
  return names;
}

py::list camera_list(const io::FrameCalib& calib, const std::vector<tools::RigCamera>& cameras) {
  py::list out;
  for (std::size_t c = 0; c < cameras.size(); ++c) {
    const io::CameraCalib& cc = calib.cameras[c];
    out.append(wrap_camera(
        PyCamera{cameras[c], cc.model, cc.K, cc.distortion, cc.cam_from_lidar.matrix()}));
  }
  return out;
}

py::list detection_list(std::vector<Detection>& detections) {
  py::list out;
  for (Detection& d : detections) out.append(wrap_detection(std::move(d)));
  return out;
}

std::vector<std::string> source_labels(const std::vector<tools::DetectionSource>& sources) {
  std::vector<std::string> labels;
  for (const auto& s : sources) labels.push_back(s.label);
  return labels;
}

// What the loaders return, as Python sees it.
struct PyFrame {
  tools::Frame frame;  // the cloud the points view, calibration, boxes
  py::list cameras;
  py::list detections;
  std::vector<std::string> camera_names, sources, classes;
  py::dict skipped;
};

struct PyDemo {
  tools::DemoScene demo;
  py::list cameras;
  py::list detections;
  std::vector<std::string> camera_names, classes;
};

std::vector<std::string> camera_names(const io::FrameCalib& calib) {
  std::vector<std::string> names;
  for (const auto& c : calib.cameras) names.push_back(c.name);
  return names;
}

std::unique_ptr<PyFrame> load(const std::filesystem::path& dir,
                              const std::optional<std::filesystem::path>& detections,
                              const std::optional<std::vector<std::string>>& class_names,
                              double min_score, double mask_score) {
  auto f = std::make_unique<PyFrame>();
  const ClassList classes = class_names ? ClassList(*class_names) : ClassList();
  tools::DetectionSet set;
  std::vector<tools::RigCamera> cameras;
  {
    py::gil_scoped_release release;  // file reading and mask decoding
    f->frame = tools::load_frame(dir);
    set = detections ? tools::load_coco_detections(*detections, f->frame, classes, float(min_score))
                     : tools::load_derived_masks(f->frame, classes, float(mask_score));
    cameras = tools::rig_cameras<float>(f->frame.calib);
  }
  f->cameras = camera_list(f->frame.calib, cameras);
  f->camera_names = camera_names(f->frame.calib);
  f->sources = source_labels(set.sources);
  f->detections = detection_list(set.detections);
  f->classes = classes.names();
  f->skipped["unknown_class"] = set.skipped_unknown_class;
  f->skipped["unknown_class_names"] = set.skipped_classes;
  f->skipped["empty_mask"] = set.skipped_empty;
  f->skipped["low_score"] = set.skipped_low_score;
  return f;
}

std::unique_ptr<PyDemo> demo_scene(std::uint64_t seed, int mask_dilation_px) {
  auto d = std::make_unique<PyDemo>();
  {
    py::gil_scoped_release release;
    tools::DemoOptions options;
    options.seed = seed;
    options.mask_dilation_px = mask_dilation_px;
    d->demo = tools::make_demo_scene(options);
  }
  d->cameras = camera_list(d->demo.calib, d->demo.cameras);
  d->camera_names = camera_names(d->demo.calib);
  std::vector<Detection> detections = d->demo.detections;
  d->detections = detection_list(detections);
  d->classes = ClassList().names();
  return d;
}

}  // namespace

void register_frames(py::module_& m) {
  py::class_<PyFrame>(m, "Frame",
                      "One frame directory as `mvp generate --frame DIR` reads it (load_frame).")
      .def_property_readonly(
          "points",
          [](py::object self) {
            return cloud_array(self.cast<PyFrame&>().frame.cloud.view(), self);
          },
          "float32 [N, F]: the lidar points, fields as `fields` (a view of the frame's storage)")
      .def_property_readonly("fields", [](const PyFrame& f) { return f.frame.calib.lidar.fields; })
      .def_readonly("cameras", &PyFrame::cameras, "list of Camera, in calib.json order")
      .def_readonly("camera_names", &PyFrame::camera_names)
      .def_readonly("detections", &PyFrame::detections,
                    "list of Detection: grouped by camera, then by descending score")
      .def_readonly("sources", &PyFrame::sources, "where each detection came from")
      .def_readonly("classes", &PyFrame::classes, "the class list that class ids index")
      .def_readonly("skipped", &PyFrame::skipped,
                    "detections left out while loading: unknown_class (with "
                    "unknown_class_names), empty_mask, low_score")
      .def_property_readonly("dir", [](const PyFrame& f) { return f.frame.dir; })
      .def_property_readonly("dataset", [](const PyFrame& f) { return f.frame.calib.dataset; })
      .def_property_readonly(
          "boxes", [](const PyFrame& f) { return box_array(f.frame.boxes); },
          "float64 [B, 7] from boxes.txt: x y z (centre, lidar frame) l w h yaw (about +z)")
      .def_property_readonly("box_classes",
                             [](const PyFrame& f) { return box_classes(f.frame.boxes); })
      .def("__repr__", [](const PyFrame& f) {
        return "mvp.Frame('" + f.frame.dir.string() + "', " + std::to_string(f.frame.cloud.size()) +
               " points, " + std::to_string(f.cameras.size()) + " cameras, " +
               std::to_string(f.detections.size()) + " detections)";
      });

  m.def("load_frame", &load, py::arg("dir"), py::arg("detections") = py::none(),
        py::arg("classes") = py::none(), py::arg("min_score") = 0.0, py::arg("mask_score") = 1.0,
        "Loads the frame directory `dir` (the layout of data/: calib.json, lidar.bin,\n"
        "masks_derived/, boxes.txt; docs/FORMATS.md) with the tool's loaders: the points,\n"
        "cameras and detections that `mvp generate --frame dir` uses.\n\n"
        "detections: a COCO RLE results JSON (as --detections) instead of masks_derived/;\n"
        "classes: the class list (default the 10 nuScenes classes); min_score: with\n"
        "detections, drop those below it; mask_score: the score of derived masks, which have\n"
        "none. Raises mvp.Error naming the file and the field for malformed input.");

  py::class_<PyDemo>(m, "DemoScene",
                     "The synthetic scene of `mvp demo` (docs/SIM.md): a ray-cast 32-beam sweep,\n"
                     "six 1600x900 pinhole cameras, exact masks and exact depth.")
      .def_property_readonly(
          "points",
          [](py::object self) { return cloud_array(self.cast<PyDemo&>().demo.cloud_view(), self); },
          "float32 [N, 5]: x y z intensity ring")
      .def_readonly("cameras", &PyDemo::cameras)
      .def_readonly("camera_names", &PyDemo::camera_names)
      .def_readonly("detections", &PyDemo::detections)
      .def_readonly("classes", &PyDemo::classes)
      .def_property_readonly(
          "point_object",
          [](const PyDemo& d) {
            std::vector<std::int32_t> ids = d.demo.scene.point_object;
            return adopt(std::move(ids), {static_cast<py::ssize_t>(ids.size())});
          },
          "int32 [N]: per point, the id of the object it hit, or -1 (ground, walls)")
      .def_property_readonly("boxes", [](const PyDemo& d) { return box_array(d.demo.boxes); })
      .def_property_readonly("box_classes",
                             [](const PyDemo& d) { return box_classes(d.demo.boxes); })
      .def(
          "depth_at",
          [](const PyDemo& d, int camera, const FloatArray& u, const FloatArray& v) {
            if (camera < 0 || std::size_t(camera) >= d.demo.cameras.size())
              detail::fail("depth_at: camera ", camera, " outside [0, ", d.demo.cameras.size(),
                           ")");
            if (u.size() != v.size())
              detail::fail("depth_at: ", u.size(), " u but ", v.size(), " v values");
            std::vector<float> depth(static_cast<std::size_t>(u.size()));
            {
              py::gil_scoped_release release;
              for (std::size_t i = 0; i < depth.size(); ++i)
                depth[i] = d.demo.scene.depth_at(std::size_t(camera), u.data()[i], v.data()[i]);
            }
            return adopt(std::move(depth),
                         std::vector<py::ssize_t>(u.shape(), u.shape() + u.ndim()));
          },
          py::arg("camera"), py::arg("u"), py::arg("v"),
          "Exact camera depth (metres) at continuous pixels (u, v) of a camera; inf for sky.");

  m.def("demo_scene", &demo_scene, py::arg("seed") = 0, py::arg("mask_dilation_px") = 0,
        "The synthetic scene of `mvp demo` and `mvp eval-depth --demo`; mask_dilation_px grows\n"
        "the exact masks to imitate a segmentation that bleeds over object edges.");
}

}  // namespace mvp::python
