// mvp.Detection and the conversion of masks given from Python: bool/uint8 arrays, COCO RLE
// dicts as pycocotools writes them, and label images with a value.
#include <pybind11/stl.h>

#include <cmath>
#include <limits>
#include <string>

#include "module.hpp"
#include "mvp/core/error.hpp"
#include "mvp/io/coco_rle.hpp"

namespace mvp::python {
namespace {

std::string type_name(py::handle h) {
  return std::string(py::str(py::type::handle_of(h).attr("__name__")));
}

// A non-negative int that fits int32 (sizes, indices).
bool is_integer(py::handle value) {
  return PyIndex_Check(value.ptr()) && !PyBool_Check(value.ptr());  // ints, numpy integers
}

int index_arg(py::handle value, const std::string& what) {
  if (!is_integer(value)) throw py::type_error(what + ": expected an int, got " + type_name(value));
  const auto index = py::reinterpret_steal<py::object>(PyNumber_Index(value.ptr()));
  if (!index) throw py::error_already_set();
  int overflow = 0;
  long long v = PyLong_AsLongLongAndOverflow(index.ptr(), &overflow);
  if (overflow) v = overflow > 0 ? std::numeric_limits<long long>::max() : -1;
  if (v < 0 || v > std::numeric_limits<std::int32_t>::max())
    detail::fail(what, " = ", v, " (must be 0..", std::numeric_limits<std::int32_t>::max(), ")");
  return static_cast<int>(v);
}

float score_arg(py::handle value, const std::string& what) {
  if (!py::isinstance<py::float_>(value) && !py::isinstance<py::int_>(value) &&
      !py::hasattr(value, "__float__"))
    throw py::type_error(what + ": expected a number, got " + type_name(value));
  const double s = value.cast<double>();
  if (!std::isfinite(s)) detail::fail(what, " = ", s, " (must be finite)");
  return static_cast<float>(s);
}

MaskSource rle_source(const py::dict& rle, const std::string& what) {
  MaskSource s;
  if (!rle.contains("size") || !rle.contains("counts"))
    detail::fail(what, ": a COCO RLE dict needs 'size' ([height, width]) and 'counts'");
  const py::object size = rle["size"];
  if (!py::isinstance<py::sequence>(size) || py::len(size) != 2)
    detail::fail(what, "['size']: expected [height, width], got ", std::string(py::repr(size)));
  const auto hw = py::reinterpret_borrow<py::sequence>(size);
  s.size = {index_arg(hw[1], what + "['size'][1]"), index_arg(hw[0], what + "['size'][0]")};
  const py::object counts = rle["counts"];
  if (py::isinstance<py::bytes>(counts) || py::isinstance<py::str>(counts)) {
    s.kind = MaskSource::Kind::rle_string;
    s.counts_string = py::isinstance<py::bytes>(counts) ? std::string(counts.cast<py::bytes>())
                                                        : counts.cast<std::string>();
  } else if (py::isinstance<py::sequence>(counts) || py::isinstance<py::array>(counts)) {
    s.kind = MaskSource::Kind::rle_counts;
    const auto a = py::array::ensure(counts);
    if (!a || a.ndim() != 1 || (a.size() > 0 && a.dtype().kind() != 'i' && a.dtype().kind() != 'u'))
      detail::fail(what, "['counts']: expected a string, bytes or a list of integers");
    const auto ints =
        py::array_t<std::int64_t, py::array::c_style | py::array::forcecast>::ensure(a);
    s.counts.assign(ints.data(), ints.data() + ints.size());
  } else {
    detail::fail(what, "['counts']: expected a string, bytes or a list of integers, got ",
                 type_name(counts));
  }
  return s;
}

MaskSource binary_source(py::handle mask, const std::string& what, std::vector<py::object>& keep) {
  py::array a = py::array::ensure(mask);
  if (!a)
    throw py::type_error(what + ": expected a bool or uint8 array [H, W] or a COCO RLE dict, got " +
                         type_name(mask));
  if (a.ndim() != 2)
    detail::fail(what, ": ", a.ndim(), "-d array, expected [H, W] (the camera's full image)");
  const bool byte =
      a.dtype().equal(py::dtype::of<bool>()) || a.dtype().equal(py::dtype::of<std::uint8_t>());
  if (!byte)
    throw py::type_error(what + ": dtype " + std::string(py::str(a.dtype())) +
                         ", expected bool or uint8 (nonzero = in the mask)");
  // Rows read in place when pixels are contiguous within a row; otherwise one C-order copy.
  if (!(a.shape(1) <= 1 || a.strides(1) == 1) || !(a.shape(0) <= 1 || a.strides(0) >= a.shape(1)))
    a = py::array_t<std::uint8_t, py::array::c_style | py::array::forcecast>::ensure(a);
  MaskSource s;
  s.kind = MaskSource::Kind::binary;
  s.size = {static_cast<int>(a.shape(1)), static_cast<int>(a.shape(0))};
  if (a.shape(0) > std::numeric_limits<std::int32_t>::max() ||
      a.shape(1) > std::numeric_limits<std::int32_t>::max())
    detail::fail(what, ": array too large");
  s.data = static_cast<const std::uint8_t*>(a.data());
  s.row_stride = a.shape(0) > 1 ? static_cast<std::size_t>(a.strides(0))
                                : static_cast<std::size_t>(a.shape(1));
  keep.push_back(std::move(a));
  return s;
}

Detection make_detection(py::handle camera, py::handle class_id, py::handle score, py::handle mask,
                         py::handle labels, py::handle value) {
  std::vector<py::object> keep;
  const MaskSource source = mask_source(mask, labels, value, "Detection.mask", keep);
  Detection d;
  d.camera = index_arg(camera, "Detection.camera");
  d.class_id = index_arg(class_id, "Detection.class_id");
  d.score = score_arg(score, "Detection.score");
  io::CocoRleScratch scratch;
  d.mask = build_mask(source, scratch, "Detection.mask");
  return d;
}

const char* const detection_doc =
    "A 2D detection: camera (index into the generator's cameras), class_id (index into the\n"
    "class list), score (the detector's confidence, finite; the one-hot feature's last value)\n"
    "and its instance mask at the camera's full image resolution, given as exactly one of\n"
    "  mask=array          bool or uint8 [H, W], nonzero pixels are the mask (any strides);\n"
    "  mask=dict           COCO RLE as pycocotools writes it: {'size': [H, W], 'counts':\n"
    "                      bytes or str (compressed) or a list of ints (uncompressed)};\n"
    "  labels=, value=     an integer label image [H, W] and the value of this instance.\n"
    "The mask is converted once, when the Detection is made, into mvp's run-length form; a\n"
    "Detection is immutable and may be reused across sweeps and threads. Raises mvp.Error (a\n"
    "ValueError) for a corrupt RLE or a negative camera or class, TypeError for a wrong dtype.";

}  // namespace

MaskSource mask_source(py::handle mask, py::handle labels, py::handle value,
                       std::string_view what_v, std::vector<py::object>& keep) {
  const std::string what(what_v);
  if (!labels.is_none()) {
    if (!mask.is_none()) detail::fail(what, ": give either mask or labels and value, not both");
    if (value.is_none()) detail::fail(what, ": labels needs the instance's value");
    const py::array a = py::array::ensure(labels);
    if (!a || (a.dtype().kind() != 'u' && a.dtype().kind() != 'i'))
      throw py::type_error(what + ": labels must be an integer array [H, W]");
    if (!is_integer(value)) throw py::type_error(what + ": value must be an int");
    return binary_source(py::module_::import("numpy").attr("equal")(a, value), what, keep);
  }
  if (mask.is_none())
    detail::fail(what, ": missing (an array, a COCO RLE dict, or labels and value)");
  if (py::isinstance<py::dict>(mask))
    return rle_source(py::reinterpret_borrow<py::dict>(mask), what);
  return binary_source(mask, what, keep);
}

InstanceMask build_mask(const MaskSource& s, io::CocoRleScratch& scratch, std::string_view what) {
  switch (s.kind) {
    case MaskSource::Kind::binary:
      return InstanceMask::from_binary(s.data, s.size, s.row_stride);
    case MaskSource::Kind::rle_string:
      return io::coco_rle_decode({s.size, io::coco_rle_decompress(s.counts_string, what)}, what,
                                 scratch);
    case MaskSource::Kind::rle_counts:
      return io::coco_rle_decode({s.size, s.counts}, what, scratch);
  }
  detail::fail(what, ": unknown mask kind");
}

std::vector<PendingDetection> pending_detections(py::handle detections,
                                                 std::vector<py::object>& keep) {
  if (!py::isinstance<py::sequence>(detections) || py::isinstance<py::str>(detections) ||
      py::isinstance<py::dict>(detections))
    throw py::type_error("detections: expected a list of mvp.Detection or dicts, got " +
                         type_name(detections));
  const auto seq = py::reinterpret_borrow<py::sequence>(detections);
  std::vector<PendingDetection> out(py::len(seq));
  for (std::size_t i = 0; i < out.size(); ++i) {
    py::object item = seq[i];
    PendingDetection& p = out[i];
    if (py::isinstance<Detection>(item)) {
      p.ready = &item.cast<const Detection&>();
      keep.push_back(std::move(item));
      continue;
    }
    const std::string what = "detections[" + std::to_string(i) + "]";
    if (!py::isinstance<py::dict>(item))
      throw py::type_error(what + ": expected mvp.Detection or a dict, got " + type_name(item));
    const auto d = py::reinterpret_borrow<py::dict>(item);
    const auto get = [&](const char* key) -> py::handle {
      PyObject* v = PyDict_GetItemString(d.ptr(), key);  // borrowed from d, which is kept
      return py::handle(v ? v : Py_None);
    };
    const py::handle camera = get("camera");
    const py::handle cls = d.contains("class_id") ? get("class_id") : get("category_id");
    if (camera.is_none()) detail::fail(what, ": missing 'camera'");
    if (cls.is_none()) detail::fail(what, ": missing 'class_id' (or 'category_id')");
    p.camera = index_arg(camera, what + "['camera']");
    p.class_id = index_arg(cls, what + "['class_id']");
    p.score = get("score").is_none() ? 1.f : score_arg(get("score"), what + "['score']");
    const py::handle mask = d.contains("mask") ? get("mask") : get("segmentation");
    p.mask = mask_source(mask, get("labels"), get("value"), what + ".mask", keep);
    keep.push_back(std::move(item));
  }
  return out;
}

void build_detections(const std::vector<PendingDetection>& pending, io::CocoRleScratch& scratch,
                      std::vector<Detection>& out) {
  out.resize(pending.size());
  for (std::size_t i = 0; i < pending.size(); ++i) {
    const PendingDetection& p = pending[i];
    if (p.ready) {
      out[i] = *p.ready;  // reuses out[i]'s storage
      continue;
    }
    out[i].camera = p.camera;
    out[i].class_id = p.class_id;
    out[i].score = p.score;
    out[i].mask = build_mask(p.mask, scratch, detail::concat("detections[", i, "].mask"));
  }
}

py::object wrap_detection(Detection detection) {
  return py::cast(std::move(detection));
}

void register_detections(py::module_& m) {
  py::class_<Detection> cls(m, "Detection", detection_doc);
  cls.def(py::init(&make_detection), py::arg("camera"), py::arg("class_id"), py::arg("score") = 1.0,
          py::arg("mask") = py::none(), py::arg("labels") = py::none(),
          py::arg("value") = py::none(),
          "Detection(camera, class_id, score=1.0, mask=None, labels=None, value=None)");
  cls.def_readonly("camera", &Detection::camera);
  cls.def_readonly("class_id", &Detection::class_id);
  cls.def_readonly("score", &Detection::score);
  cls.def_property_readonly(
      "size",
      [](const Detection& d) {
        return py::make_tuple(d.mask.image_size().width, d.mask.image_size().height);
      },
      "(width, height) of the mask's image");
  cls.def_property_readonly(
      "num_pixels", [](const Detection& d) { return d.mask.num_pixels(); }, "pixels in the mask");
  cls.def_property_readonly(
      "box",
      [](const Detection& d) {
        const PixelBox b = d.mask.box();
        return py::make_tuple(b.x0, b.y0, b.x1, b.y1);
      },
      "tight bounding box (x0, y0, x1, y1) of the mask pixels, half-open: x0 <= x < x1");
  cls.def(
      "to_array",
      [](const Detection& d) {
        const ImageSize s = d.mask.image_size();
        py::array_t<bool> a({s.height, s.width});
        bool* p = a.mutable_data();
        std::fill(p, p + a.size(), false);
        d.mask.for_each_pixel([&](int x, int y) {
          p[static_cast<std::size_t>(y) * static_cast<std::size_t>(s.width) +
            static_cast<std::size_t>(x)] = true;
        });
        return a;
      },
      "The mask as a bool array [H, W].");
  cls.def(
      "to_rle",
      [](const Detection& d) {
        io::CocoRleScratch scratch;
        const io::CocoRle rle = io::coco_rle_encode(d.mask, scratch);
        py::dict out;
        out["size"] = py::make_tuple(rle.size.height, rle.size.width);
        out["counts"] = py::bytes(io::coco_rle_compress(rle.counts, "Detection.to_rle"));
        return out;
      },
      "The mask as COCO RLE, as pycocotools.mask.encode gives it: {'size': [H, W], 'counts':\n"
      "bytes} (decode counts to str for JSON).");
  cls.def("__repr__", [](const Detection& d) {
    return detail::concat("mvp.Detection(camera=", d.camera, ", class_id=", d.class_id,
                          ", score=", d.score, ", ", d.mask.num_pixels(), " pixels)");
  });
}

}  // namespace mvp::python
