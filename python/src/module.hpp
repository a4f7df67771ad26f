#pragma once
// What the parts of the mvp Python module (_core) share: numpy conversions in both directions,
// the Python-side types other parts take as arguments, and each part's registration function.
//
// Conventions of the whole module (docs/PYTHON.md):
//   * inputs are read in place where numpy can give a view (cloud_input); outputs are arrays
//     that own the C++ buffers they were computed in (adopt), never copies;
//   * the work of generate() and voxelize() runs with the GIL released: everything Python is
//     read before (with the GIL) and converted after;
//   * mvp::Error becomes mvp.Error, a subclass of ValueError, with the same message; wrong
//     dtypes and layouts raise TypeError.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <cstdint>
#include <memory>
#include <string>
#include <string_view>
#include <type_traits>
#include <utility>
#include <vector>

#include "app/pipeline.hpp"
#include "mvp/core/detection.hpp"
#include "mvp/core/point_cloud.hpp"
#include "mvp/io/coco_rle.hpp"

namespace mvp::python {

namespace py = pybind11;

// std::allocator, except that resize() leaves new elements of trivial types uninitialised:
// for the output arrays, which are written in full right after (saves a memset of each).
template <class T>
struct NoInit : std::allocator<T> {
  using value_type = T;
  template <class U>
  struct rebind {
    using other = NoInit<U>;
  };
  NoInit() = default;
  template <class U>
  NoInit(const NoInit<U>&) noexcept {}
  template <class U>
  void construct(U* p) noexcept(std::is_nothrow_default_constructible_v<U>) {
    ::new (static_cast<void*>(p)) U;
  }
  template <class U, class... Args>
  void construct(U* p, Args&&... args) {
    ::new (static_cast<void*>(p)) U(std::forward<Args>(args)...);
  }
};
template <class T>
using Buffer = std::vector<T, NoInit<T>>;

// A numpy array that owns `values` (moved into a capsule, no copy), in C order of `shape`.
// Needs the GIL.
template <class T, class Alloc>
py::array_t<T> adopt(std::vector<T, Alloc>&& values, std::vector<py::ssize_t> shape) {
  using Vector = std::vector<T, Alloc>;
  auto owner = std::make_unique<Vector>(std::move(values));
  const T* data = owner->data();
  py::capsule base(owner.get(), [](void* p) { delete static_cast<Vector*>(p); });
  owner.release();  // the capsule deletes it
  return py::array_t<T>(std::move(shape), data, base);
}

// A float32 [N, F >= 3] cloud as the C++ code reads it. Any array numpy can view without a copy
// (numpy arrays, CPU torch tensors, buffers) whose strides are positive multiples of 4 bytes
// is read in place, rows and columns strided as they are. Anything else (another dtype,
// negative or unaligned strides) raises TypeError, or with copy = true is converted once to a
// C-contiguous float32 array. A wrong shape raises ValueError. `name` names the argument in
// messages. Needs the GIL; `keep` must outlive every use of `view`.
struct CloudInput {
  py::object keep;  // the array read: the caller's, or its one converted copy
  PointCloudView view;
  bool copied = false;
};
CloudInput cloud_input(py::handle points, std::string_view name, bool copy);

// "--points-per-mask" -> "points_per_mask": the tool's option spelling in a message from shared
// validation becomes the Python keyword's.
std::string python_spelling(std::string message);

// A camera as Python sees it: the rig camera the generator runs and the values it was built
// from (kept in double, as given).
struct PyCamera {
  tools::RigCamera camera;
  std::string model;
  Mat3d K;
  std::vector<double> distortion;
  Mat4d cam_from_lidar;
};

// A mask as the caller gave it, held so that it can be decoded without the GIL: a bool or
// uint8 [H, W] array with contiguous rows, or a COCO RLE (compressed string or counts).
struct MaskSource {
  enum class Kind { binary, rle_string, rle_counts } kind = Kind::binary;
  ImageSize size;
  const std::uint8_t* data = nullptr;  // binary: pixel (x, y) at data[y * row_stride + x]
  std::size_t row_stride = 0;
  std::string counts_string;
  std::vector<std::int64_t> counts;
};

// Where an argument sits, e.g. detections[3].mask['size'][0], for messages: a chain of parts
// written out only when a message needs it (parsing a list of detections builds no string).
struct Where {
  const Where* parent = nullptr;
  const char* part = "";
  long index = -1;  // >= 0: "[index]" after part
  std::string str() const;
};

// Reads a mask argument with the GIL: `mask` (an array or an RLE dict) or `labels` with
// `value` (the pixels of a label image equal to value). Objects that must stay alive while the
// source is read are appended to `keep`. `where` names the argument in messages.
MaskSource mask_source(py::handle mask, py::handle labels, py::handle value, const Where& where,
                       std::vector<py::object>& keep);
// Decodes a mask source (no GIL needed). Throws mvp::Error naming `what` for a corrupt RLE.
InstanceMask build_mask(const MaskSource& source, io::CocoRleScratch& scratch,
                        std::string_view what);

// A detection given to Generator.generate: an mvp.Detection (read in place), or the fields of
// a dict and its mask source, decoded later without the GIL.
struct PendingDetection {
  const Detection* ready = nullptr;
  int camera = 0, class_id = 0;
  float score = 1;
  MaskSource mask;
};
// Reads a sequence of mvp.Detection objects or dicts (docs/PYTHON.md) with the GIL.
std::vector<PendingDetection> pending_detections(py::handle detections,
                                                 std::vector<py::object>& keep);
// Fills `out` (reusing its storage) from pending detections, without the GIL.
void build_detections(const std::vector<PendingDetection>& pending, io::CocoRleScratch& scratch,
                      std::vector<Detection>& out);

// Python wrappers for the C++ values, registered by module.cpp.
py::object wrap_camera(PyCamera camera);
py::object wrap_detection(Detection detection);
std::vector<tools::RigCamera> rig_cameras_of(py::handle cameras);

void register_cameras(py::module_& m);
void register_detections(py::module_& m);
void register_frames(py::module_& m);
void register_generator(py::module_& m);
void register_voxelize(py::module_& m);

}  // namespace mvp::python
