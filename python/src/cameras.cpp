// mvp.Camera (a camera of any model of camera/models.hpp, the tool's RigCamera) and
// mvp.motion_compensated (the nuScenes lidar -> camera chain of camera/rigid.hpp).
#include <pybind11/eigen.h>
#include <pybind11/stl.h>

#include <string>

#include "app/frame.hpp"
#include "module.hpp"
#include "mvp/camera/models.hpp"
#include "mvp/camera/projection.hpp"
#include "mvp/camera/rigid.hpp"
#include "mvp/core/error.hpp"
#include "mvp/core/type_list.hpp"

namespace mvp::python {
namespace {

// A float64 R x C matrix from any array-like; ValueError naming `name` for another shape.
template <int R, int C>
Eigen::Matrix<double, R, C> matrix_arg(py::handle value, const char* name) {
  const auto a = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(value);
  if (!a)
    throw py::type_error(detail::concat(name, ": expected a ", R, "x", C, " array of numbers"));
  if (a.ndim() != 2 || a.shape(0) != R || a.shape(1) != C) {
    std::string shape;
    for (py::ssize_t d = 0; d < a.ndim(); ++d) shape += detail::concat(d ? "x" : "", a.shape(d));
    detail::fail(name, ": shape ", shape.empty() ? "()" : shape, ", expected ", R, "x", C);
  }
  Eigen::Matrix<double, R, C> m;
  for (int r = 0; r < R; ++r)
    for (int c = 0; c < C; ++c) m(r, c) = a.at(r, c);
  return m;
}

Rigid3d rigid_arg(py::handle value, const char* name) {
  return Rigid3d::from_matrix(matrix_arg<4, 4>(value, name), name);
}

ImageSize size_arg(py::handle value) {
  const auto seq = py::reinterpret_borrow<py::sequence>(value);
  if (!py::isinstance<py::sequence>(value) || py::len(seq) != 2)
    throw py::type_error("size: expected (width, height)");
  return {seq[0].cast<int>(), seq[1].cast<int>()};
}

PyCamera make_camera(const std::string& model, const py::object& K,
                     const py::object& T_cam_from_lidar, const py::object& size,
                     const std::vector<double>& distortion) {
  const Mat3d k = matrix_arg<3, 3>(K, "K");
  const Rigid3d cam_from_lidar = rigid_arg(T_cam_from_lidar, "T_cam_from_lidar");
  return PyCamera{tools::rig_camera<float>(model, k, distortion, cam_from_lidar, size_arg(size)),
                  model, k, distortion, cam_from_lidar.matrix()};
}

const char* const camera_doc =
    "One camera of a rig: a model (camera_models: pinhole, opencv, fisheye, ...), its\n"
    "intrinsics K (3x3, pixels, no skew) and distortion coefficients, its pose\n"
    "T_cam_from_lidar (4x4, rigid: maps lidar-frame points into the camera frame, x right,\n"
    "y down, z forward; for a moving rig use motion_compensated()) and its image size\n"
    "(width, height) in pixels. Pixel (0, 0) is the top-left pixel.\n\n"
    "Distortion coefficients, in OpenCV's order: pinhole none; opencv k1 k2 p1 p2 [k3\n"
    "[k4 k5 k6]] (4, 5 or 8); fisheye k1 k2 k3 k4 (Kannala-Brandt, cv::fisheye).\n"
    "The generator computes in float32; the values given are kept as given (float64).\n"
    "Raises mvp.Error (a ValueError) for a non-rigid T, a K with skew, a coefficient count\n"
    "the model does not take or a non-positive size.";

}  // namespace

py::object wrap_camera(PyCamera camera) {
  return py::cast(std::move(camera));
}

std::vector<tools::RigCamera> rig_cameras_of(py::handle cameras) {
  if (!py::isinstance<py::sequence>(cameras) || py::isinstance<py::str>(cameras))
    throw py::type_error("cameras: expected a list of mvp.Camera");
  std::vector<tools::RigCamera> out;
  for (const py::handle c : py::reinterpret_borrow<py::sequence>(cameras)) {
    if (!py::isinstance<PyCamera>(c))
      throw py::type_error("cameras[" + std::to_string(out.size()) +
                           "]: expected mvp.Camera, got " +
                           std::string(py::str(py::type::handle_of(c).attr("__name__"))));
    out.push_back(c.cast<const PyCamera&>().camera);
  }
  return out;
}

void register_cameras(py::module_& m) {
  py::class_<PyCamera> cls(m, "Camera", camera_doc);
  cls.def(py::init(&make_camera), py::arg("model"), py::arg("K"), py::arg("T_cam_from_lidar"),
          py::arg("size"), py::arg("distortion") = std::vector<double>{},
          "Camera(model, K, T_cam_from_lidar, size, distortion=()): the camera of model `model`\n"
          "(one of camera_models).");
  // One factory per listed model: Camera.pinhole(K, T_cam_from_lidar, size, distortion=()), ...
  for_each_type<CameraModels<float>>([&]<class M>() {
    const std::string name(M::name);
    cls.def_static(
        name.c_str(),
        [name](const py::object& K, const py::object& T, const py::object& size,
               const std::vector<double>& d) { return make_camera(name, K, T, size, d); },
        py::arg("K"), py::arg("T_cam_from_lidar"), py::arg("size"),
        py::arg("distortion") = std::vector<double>{},
        ("A " + name + " camera: Camera('" + name + "', K, T_cam_from_lidar, size, distortion).")
            .c_str());
  });
  cls.def_property_readonly("model", [](const PyCamera& c) { return c.model; });
  cls.def_property_readonly("K", [](const PyCamera& c) { return c.K; });
  cls.def_property_readonly("distortion", [](const PyCamera& c) { return c.distortion; });
  cls.def_property_readonly("T_cam_from_lidar", [](const PyCamera& c) { return c.cam_from_lidar; });
  cls.def_property_readonly(
      "size",
      [](const PyCamera& c) { return py::make_tuple(c.camera.size.width, c.camera.size.height); },
      "(width, height) in pixels");
  cls.def(
      "project",
      [](const PyCamera& c, const py::object& points, bool copy) {
        const CloudInput in = cloud_input(points, "points", copy);
        std::vector<ProjectionBuffer<float>> buffers(1);
        {
          py::gil_scoped_release release;
          project_points(in.view, std::span<const tools::RigCamera>(&c.camera, 1),
                         std::span<ProjectionBuffer<float>>(buffers));
        }
        const ProjectionBuffer<float>& b = buffers[0];
        std::vector<std::int32_t> index(b.size());
        std::vector<float> uv(2 * b.size()), depth(b.size());
        for (std::size_t i = 0; i < b.size(); ++i) {
          index[i] = b[i].index;
          uv[2 * i] = b[i].u;
          uv[2 * i + 1] = b[i].v;
          depth[i] = b[i].depth;
        }
        const auto k = static_cast<py::ssize_t>(b.size());
        py::dict d;
        d["index"] = adopt(std::move(index), {k});
        d["uv"] = adopt(std::move(uv), {k, 2});
        d["depth"] = adopt(std::move(depth), {k});
        return d;
      },
      py::arg("points"), py::arg("copy") = false,
      "The points of `points` (float32 [N, F >= 3], x y z in the lidar frame) that fall inside\n"
      "the image, as the generator projects them: a dict with index (int32 [K], ascending),\n"
      "uv (float32 [K, 2], continuous pixels, 0 <= u < width) and depth (float32 [K], camera z,\n"
      "metres, > 0). Non-finite points are left out.");
  cls.def("__repr__", [](const PyCamera& c) {
    return "mvp.Camera(" + c.model + ", " + std::to_string(c.camera.size.width) + "x" +
           std::to_string(c.camera.size.height) + ")";
  });

  m.def(
      "motion_compensated",
      [](const py::object& cam_from_ego, const py::object& global_from_ego_at_cam,
         const py::object& global_from_ego_at_lidar, const py::object& ego_from_lidar) {
        return motion_compensated_cam_from_lidar(
                   rigid_arg(cam_from_ego, "cam_from_ego"),
                   rigid_arg(global_from_ego_at_cam, "global_from_ego_at_cam"),
                   rigid_arg(global_from_ego_at_lidar, "global_from_ego_at_lidar"),
                   rigid_arg(ego_from_lidar, "ego_from_lidar"))
            .matrix();
      },
      py::arg("cam_from_ego"), py::arg("global_from_ego_at_cam"),
      py::arg("global_from_ego_at_lidar"), py::arg("ego_from_lidar"),
      "T_cam_from_lidar of a moving rig (nuScenes, mmdet3d's lidar2cam): lidar -> ego at the\n"
      "lidar's time -> global -> ego at the camera's time -> camera, each a 4x4 rigid\n"
      "transform (nuScenes: cam_from_ego is the inverse of the camera's calibrated_sensor,\n"
      "global_from_ego_* the ego_pose records at the two timestamps, ego_from_lidar the lidar's\n"
      "calibrated_sensor). Computed in float64 (global translations are ~1 km); returns a 4x4\n"
      "float64 array. Raises mvp.Error naming the argument that is not rigid.");
}

}  // namespace mvp::python
