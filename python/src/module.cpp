// The mvp Python module: `import mvp` (python/mvp/__init__.py re-exports this extension,
// mvp._core). docs/PYTHON.md is the user's guide; module.hpp states the conventions.
#include <pybind11/stl.h>

#include <cctype>
#include <string>

#include "module.hpp"
#include "mvp/camera/models.hpp"
#include "mvp/core/error.hpp"
#include "mvp/core/type_list.hpp"
#include "mvp/sampling/samplers.hpp"
#include "mvp/version.hpp"

namespace mvp::python {

std::string python_spelling(std::string message) {
  std::string out;
  out.reserve(message.size());
  for (std::size_t i = 0; i < message.size(); ++i) {
    const bool option = message.compare(i, 2, "--") == 0 && i + 2 < message.size() &&
                        std::islower(static_cast<unsigned char>(message[i + 2]));
    if (!option) {
      out += message[i];
      continue;
    }
    for (i += 2; i < message.size() &&
                 (std::islower(static_cast<unsigned char>(message[i])) || message[i] == '-');
         ++i)
      out += message[i] == '-' ? '_' : message[i];
    --i;
  }
  return out;
}

namespace {

[[noreturn]] void type_error(const std::string& message) {
  throw py::type_error(message);
}

std::string shape_text(const py::array& a) {
  std::string s = "(";
  for (py::ssize_t d = 0; d < a.ndim(); ++d) s += (d ? ", " : "") + std::to_string(a.shape(d));
  return s + (a.ndim() == 1 ? ",)" : ")");
}

// Strides (in floats) PointCloudView can read in place, or false.
bool float_strides(const py::array& a, std::size_t& point_stride, std::size_t& field_stride) {
  constexpr py::ssize_t item = sizeof(float);
  const py::ssize_t n = a.shape(0), s0 = a.strides(0), s1 = a.strides(1);
  if (n == 0) {  // nothing is read (numpy gives empty arrays zero strides)
    point_stride = static_cast<std::size_t>(a.shape(1));
    field_stride = 1;
    return true;
  }
  if (reinterpret_cast<std::uintptr_t>(a.data()) % alignof(float) != 0) return false;
  // A dimension of extent 1 may carry any stride; it is never stepped along.
  const py::ssize_t rows = n > 1 ? s0 : a.shape(1) * item, cols = a.shape(1) > 1 ? s1 : item;
  if (rows <= 0 || cols <= 0 || rows % item != 0 || cols % item != 0) return false;
  point_stride = static_cast<std::size_t>(rows / item);
  field_stride = static_cast<std::size_t>(cols / item);
  return true;
}

}  // namespace

CloudInput cloud_input(py::handle points, std::string_view name, bool copy) {
  const std::string what(name);
  // np.asarray: the array itself, or a view of a tensor or buffer; a new array only for
  // sequences (whose float64 dtype is then refused below unless copy is set).
  py::array a = py::array::ensure(points);
  if (!a)
    type_error(what + ": expected a float32 array [N, F], got " +
               std::string(py::str(py::type::handle_of(points).attr("__name__"))));
  const bool is_float = a.dtype().equal(py::dtype::of<float>());  // native float32
  if (!is_float && !copy)
    type_error(what + ": dtype " + std::string(py::str(a.dtype())) +
               ", expected float32 (read in place); pass copy=True to convert once");
  if (a.ndim() != 2)
    detail::fail(what, ": shape ", shape_text(a),
                 ", expected [N, F] (one point per row, F >= 3: x, y, z, ...)");
  if (a.shape(1) < 3)
    detail::fail(what, ": shape ", shape_text(a), ": fewer than 3 fields (need x, y, z first)");
  CloudInput in;
  std::size_t point_stride = 0, field_stride = 0;
  if (!is_float || !float_strides(a, point_stride, field_stride)) {
    if (!copy)
      type_error(what + ": strides (" + std::to_string(a.strides(0)) + ", " +
                 std::to_string(a.strides(1)) +
                 ") bytes cannot be read in place (they must be positive multiples of 4); pass "
                 "copy=True to convert once");
    a = py::array_t<float, py::array::c_style | py::array::forcecast>::ensure(a);
    if (!a) type_error(what + ": cannot be converted to float32");
    in.copied = true;
    float_strides(a, point_stride, field_stride);
  }
  in.view =
      PointCloudView(static_cast<const float*>(a.data()), static_cast<std::size_t>(a.shape(0)),
                     static_cast<std::size_t>(a.shape(1)), point_stride, field_stride);
  in.keep = std::move(a);
  return in;
}

}  // namespace mvp::python

namespace {

template <class List>
pybind11::tuple names_of() {
  pybind11::list names;
  for (const std::string_view n : mvp::type_names<List>()) names.append(std::string(n));
  return pybind11::tuple(names);
}

}  // namespace

PYBIND11_MODULE(_core, m) {
  namespace py = pybind11;
  using namespace mvp::python;
  m.doc() =
      "mvp: multimodal virtual points (Yin, Zhou, Kraehenbuehl, NeurIPS 2021) for Python.\n\n"
      "Cameras (Camera, motion_compensated), frames (load_frame, demo_scene), virtual point\n"
      "generation (Generator, Detection) and voxel pooling (voxelize). Arrays in are read in\n"
      "place where numpy can view them; arrays out own the C++ buffers; generate() and\n"
      "voxelize() release the GIL. See docs/PYTHON.md.";
  m.attr("__version__") = std::string(mvp::version_string);
  // mvp::Error (bad configuration or input; the message names the field and the value).
  py::register_exception<mvp::Error>(m, "Error", PyExc_ValueError);
  // The policy lists (core/type_list.hpp): the names that Camera, Generator and voxelize take.
  m.attr("depth_strategies") = py::tuple(py::cast(mvp::tools::depth_strategy_names()));
  m.attr("samplers") = names_of<mvp::MaskSamplers>();
  m.attr("camera_models") = names_of<mvp::CameraModels<float>>();
  m.def(
      "point_layout",
      [](const py::object& points, bool copy) {
        const CloudInput in = cloud_input(points, "points", copy);
        py::dict d;
        d["address"] = reinterpret_cast<std::uintptr_t>(in.view.data());
        d["num_points"] = in.view.size();
        d["num_fields"] = in.view.num_fields();
        d["point_stride"] = in.view.point_stride();
        d["field_stride"] = in.view.field_stride();
        d["copied"] = in.copied;
        return d;
      },
      py::arg("points"), py::arg("copy") = false,
      "How generate() and voxelize() read `points`: a dict with the address of the first float,\n"
      "num_points, num_fields, point_stride and field_stride (in floats) and copied (False when\n"
      "the array is read in place). Raises as generate() would for an array it cannot read.");
  register_cameras(m);
  register_detections(m);
  register_frames(m);
  register_generator(m);
  register_voxelize(m);
}
