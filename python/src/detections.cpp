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

// Interned keys of the dicts generate() reads: a lookup hashes nothing and allocates nothing.
struct Keys {
  py::str camera{"camera"}, class_id{"class_id"}, category_id{"category_id"}, score{"score"},
      mask{"mask"}, segmentation{"segmentation"}, labels{"labels"}, value{"value"}, size{"size"},
      counts{"counts"};
};
const Keys& keys() {
  static const Keys* k = new Keys;  // created with the GIL at import; never destroyed
  return *k;
}
// d[key] borrowed from d (which the caller keeps), or None.
py::handle get(const py::dict& d, const py::str& key) {
  PyObject* v = PyDict_GetItemWithError(d.ptr(), key.ptr());
  if (!v && PyErr_Occurred()) throw py::error_already_set();
  return py::handle(v ? v : Py_None);
}

bool is_integer(py::handle value) {
  return PyIndex_Check(value.ptr()) && !PyBool_Check(value.ptr());  // ints, numpy integers
}

// A non-negative int that fits int32 (sizes, indices).
int index_arg(py::handle value, const Where& where) {
  if (!is_integer(value))
    throw py::type_error(where.str() + ": expected an int, got " + type_name(value));
  const auto index = py::reinterpret_steal<py::object>(PyNumber_Index(value.ptr()));
  if (!index) throw py::error_already_set();
  int overflow = 0;
  long long v = PyLong_AsLongLongAndOverflow(index.ptr(), &overflow);
  if (overflow) v = overflow > 0 ? std::numeric_limits<long long>::max() : -1;
  if (v < 0 || v > std::numeric_limits<std::int32_t>::max())
    detail::fail(where.str(), " = ", v, " (must be 0..", std::numeric_limits<std::int32_t>::max(),
                 ")");
  return static_cast<int>(v);
}

float score_arg(py::handle value, const Where& where) {
  const double s = PyFloat_AsDouble(value.ptr());  // floats, ints, numpy scalars
  if (s == -1.0 && PyErr_Occurred()) {
    PyErr_Clear();
    throw py::type_error(where.str() + ": expected a number, got " + type_name(value));
  }
  if (!std::isfinite(s)) detail::fail(where.str(), " = ", s, " (must be finite)");
  return static_cast<float>(s);
}

MaskSource rle_source(const py::dict& rle, const Where& where) {
  const Keys& k = keys();
  MaskSource s;
  const py::handle size = get(rle, k.size), counts = get(rle, k.counts);
  if (size.is_none() || counts.is_none())
    detail::fail(where.str(), ": a COCO RLE dict needs 'size' ([height, width]) and 'counts'");
  const Where at_size{&where, "['size']"};
  if (!PySequence_Check(size.ptr()) || py::len(size) != 2)
    detail::fail(at_size.str(), ": expected [height, width], got ", std::string(py::repr(size)));
  const auto hw = py::reinterpret_borrow<py::sequence>(size);
  s.size = {index_arg(hw[1], {&at_size, "", 1}), index_arg(hw[0], {&at_size, "", 0})};
  if (PyBytes_Check(counts.ptr())) {
    s.kind = MaskSource::Kind::rle_string;
    s.counts_string.assign(PyBytes_AS_STRING(counts.ptr()),
                           static_cast<std::size_t>(PyBytes_GET_SIZE(counts.ptr())));
  } else if (PyUnicode_Check(counts.ptr())) {
    s.kind = MaskSource::Kind::rle_string;
    Py_ssize_t n = 0;
    const char* text = PyUnicode_AsUTF8AndSize(counts.ptr(), &n);
    if (!text) throw py::error_already_set();
    s.counts_string.assign(text, static_cast<std::size_t>(n));
  } else if (py::isinstance<py::sequence>(counts) || py::isinstance<py::array>(counts)) {
    s.kind = MaskSource::Kind::rle_counts;
    const auto a = py::array::ensure(counts);
    if (!a || a.ndim() != 1 || (a.size() > 0 && a.dtype().kind() != 'i' && a.dtype().kind() != 'u'))
      detail::fail(where.str(), "['counts']: expected a string, bytes or a list of integers");
    const auto ints =
        py::array_t<std::int64_t, py::array::c_style | py::array::forcecast>::ensure(a);
    s.counts.assign(ints.data(), ints.data() + ints.size());
  } else {
    detail::fail(where.str(), "['counts']: expected a string, bytes or a list of integers, got ",
                 type_name(counts));
  }
  return s;
}

MaskSource binary_source(py::handle mask, const Where& where, std::vector<py::object>& keep) {
  py::array a = py::array::ensure(mask);
  if (!a)
    throw py::type_error(where.str() +
                         ": expected a bool or uint8 array [H, W] or a COCO RLE dict, got " +
                         type_name(mask));
  if (a.ndim() != 2)
    detail::fail(where.str(), ": ", a.ndim(),
                 "-d array, expected [H, W] (the camera's full image)");
  const bool byte =
      a.dtype().equal(py::dtype::of<bool>()) || a.dtype().equal(py::dtype::of<std::uint8_t>());
  if (!byte)
    throw py::type_error(where.str() + ": dtype " + std::string(py::str(a.dtype())) +
                         ", expected bool or uint8 (nonzero = in the mask)");
  // Rows read in place when pixels are contiguous within a row; otherwise one C-order copy.
  if (!(a.shape(1) <= 1 || a.strides(1) == 1) || !(a.shape(0) <= 1 || a.strides(0) >= a.shape(1)))
    a = py::array_t<std::uint8_t, py::array::c_style | py::array::forcecast>::ensure(a);
  MaskSource s;
  s.kind = MaskSource::Kind::binary;
  if (a.shape(0) > std::numeric_limits<std::int32_t>::max() ||
      a.shape(1) > std::numeric_limits<std::int32_t>::max())
    detail::fail(where.str(), ": array too large");
  s.size = {static_cast<int>(a.shape(1)), static_cast<int>(a.shape(0))};
  s.data = static_cast<const std::uint8_t*>(a.data());
  s.row_stride = a.shape(0) > 1 ? static_cast<std::size_t>(a.strides(0))
                                : static_cast<std::size_t>(a.shape(1));
  keep.push_back(std::move(a));
  return s;
}

Detection make_detection(const py::object& camera, const py::object& class_id,
                         const py::object& score, const py::object& mask, const py::object& labels,
                         const py::object& value) {
  std::vector<py::object> keep;
  const MaskSource source = mask_source(mask, labels, value, {nullptr, "Detection.mask"}, keep);
  Detection d;
  d.camera = index_arg(camera, {nullptr, "Detection.camera"});
  d.class_id = index_arg(class_id, {nullptr, "Detection.class_id"});
  d.score = score_arg(score, {nullptr, "Detection.score"});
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

std::string Where::str() const {
  std::string s = parent ? parent->str() : std::string();
  s += part;
  if (index >= 0) s += "[" + std::to_string(index) + "]";
  return s;
}

MaskSource mask_source(py::handle mask, py::handle labels, py::handle value, const Where& where,
                       std::vector<py::object>& keep) {
  if (!labels.is_none()) {
    if (!mask.is_none())
      detail::fail(where.str(), ": give either mask or labels and value, not both");
    if (value.is_none()) detail::fail(where.str(), ": labels needs the instance's value");
    const py::array a = py::array::ensure(labels);
    if (!a || (a.dtype().kind() != 'u' && a.dtype().kind() != 'i'))
      throw py::type_error(where.str() + ": labels must be an integer array [H, W]");
    if (!is_integer(value)) throw py::type_error(where.str() + ": value must be an int");
    return binary_source(py::module_::import("numpy").attr("equal")(a, value), where, keep);
  }
  if (mask.is_none())
    detail::fail(where.str(), ": missing (an array, a COCO RLE dict, or labels and value)");
  if (PyDict_Check(mask.ptr())) return rle_source(py::reinterpret_borrow<py::dict>(mask), where);
  return binary_source(mask, where, keep);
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
  if (!PySequence_Check(detections.ptr()) || PyUnicode_Check(detections.ptr()) ||
      PyDict_Check(detections.ptr()))
    throw py::type_error("detections: expected a list of mvp.Detection or dicts, got " +
                         type_name(detections));
  const auto seq = py::reinterpret_borrow<py::sequence>(detections);
  const Keys& k = keys();
  const auto* detection_type = py::detail::get_type_info(typeid(Detection));
  std::vector<PendingDetection> out(py::len(seq));
  keep.reserve(keep.size() + out.size());
  for (std::size_t i = 0; i < out.size(); ++i) {
    py::object item = seq[i];
    PendingDetection& p = out[i];
    if (PyObject_TypeCheck(item.ptr(), detection_type->type)) {
      p.ready = &item.cast<const Detection&>();
      keep.push_back(std::move(item));
      continue;
    }
    const Where at{nullptr, "detections", static_cast<long>(i)};
    if (!PyDict_Check(item.ptr()))
      throw py::type_error(at.str() + ": expected mvp.Detection or a dict, got " + type_name(item));
    const auto d = py::reinterpret_borrow<py::dict>(item);
    const py::handle camera = get(d, k.camera);
    py::handle cls = get(d, k.class_id);
    if (cls.is_none()) cls = get(d, k.category_id);
    if (camera.is_none()) detail::fail(at.str(), ": missing 'camera'");
    if (cls.is_none()) detail::fail(at.str(), ": missing 'class_id' (or 'category_id')");
    p.camera = index_arg(camera, {&at, "['camera']"});
    p.class_id = index_arg(cls, {&at, "['class_id']"});
    const py::handle score = get(d, k.score);
    p.score = score.is_none() ? 1.f : score_arg(score, {&at, "['score']"});
    py::handle mask = get(d, k.mask);
    if (mask.is_none()) mask = get(d, k.segmentation);
    p.mask = mask_source(mask, get(d, k.labels), get(d, k.value), {&at, ".mask"}, keep);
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
  keys();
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
