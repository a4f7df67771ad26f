// mvp.Generator: virtual point generation for one sweep at a time, through the tool's
// run_pipeline (app/pipeline.hpp), so that the policies are chosen by the same names and the
// same code as `mvp generate`, and the arrays are those of its .npy files (generator/layout.hpp).
#include <pybind11/stl.h>

#include <cmath>
#include <limits>
#include <mutex>
#include <optional>
#include <string>

#include "module.hpp"
#include "mvp/completion/nearest.hpp"
#include "mvp/core/error.hpp"
#include "mvp/generator/layout.hpp"

namespace mvp::python {
namespace {

// DetectionStats counts, in the order of the SweepArrays::det arrays.
constexpr const char* detection_stat_names[] = {
    "mask_pixels", "frustum_points", "frustum_removed", "frustum_hidden",
    "samples",     "virtual_points", "no_neighbor",     "unproject_failed"};

// The arrays of one sweep, computed without the GIL and adopted by numpy after.
struct SweepArrays {
  Buffer<float> virtual_rows, real_rows, uv, depth;
  Buffer<std::int32_t> meta;
  Buffer<std::int64_t> real_index;
  std::size_t virtual_cols = 0, real_cols = 0;
  std::vector<std::int64_t> det[std::size(detection_stat_names)];
  std::vector<bool> empty_frustum;
  std::vector<std::int64_t> cam[3];  // in_image, rejected_by_model, outside_image
  SweepStats totals;
  double seconds = 0;
};

void fill_arrays(const GeneratorOutput<float>& out, const PointCloudView& cloud,
                 std::size_t painted_fields, SweepArrays& a) {
  a.virtual_cols = virtual_rows(out, a.virtual_rows);
  virtual_meta_rows(out, a.meta);
  a.real_cols = painted_rows(out, cloud, painted_fields, a.real_rows);
  a.real_index.resize(out.painted_index.size());
  std::copy(out.painted_index.begin(), out.painted_index.end(), a.real_index.begin());
  const std::size_t m = out.virtual_points.size();
  a.uv.resize(2 * m);
  a.depth.resize(m);
  for (std::size_t i = 0; i < m; ++i) {
    a.uv[2 * i] = out.virtual_points[i].uv.x();
    a.uv[2 * i + 1] = out.virtual_points[i].uv.y();
    a.depth[i] = out.virtual_points[i].depth;
  }
  for (const DetectionStats& s : out.detection_stats) {
    const std::size_t v[std::size(detection_stat_names)] = {
        s.mask_pixels, s.frustum_points, s.frustum_removed, s.frustum_hidden,
        s.samples,     s.virtual_points, s.no_neighbor,     s.unproject_failed};
    for (std::size_t k = 0; k < std::size(detection_stat_names); ++k)
      a.det[k].push_back(static_cast<std::int64_t>(v[k]));
    a.empty_frustum.push_back(s.empty_frustum);
  }
  for (const CameraProjectionStats& s : out.camera_stats) {
    a.cam[0].push_back(static_cast<std::int64_t>(s.in_image));
    a.cam[1].push_back(static_cast<std::int64_t>(s.rejected_by_model));
    a.cam[2].push_back(static_cast<std::int64_t>(s.outside_image));
  }
  a.totals = out.totals;
}

py::dict totals_dict(const SweepStats& t) {
  py::dict d;
  d["input_points"] = t.input_points;
  d["non_finite_points"] = t.non_finite_points;
  d["projections"] = t.projections;
  d["detections"] = t.detections;
  d["empty_frustums"] = t.empty_frustums;
  d["frustum_points"] = t.frustum_points;
  d["frustum_removed"] = t.frustum_removed;
  d["frustum_hidden"] = t.frustum_hidden;
  d["samples"] = t.samples;
  d["virtual_points"] = t.virtual_points;
  d["no_neighbor"] = t.no_neighbor;
  d["unproject_failed"] = t.unproject_failed;
  d["painted_points"] = t.painted_points;
  return d;
}

py::array_t<std::int64_t> int_array(std::vector<std::int64_t>& v) {
  return adopt(std::move(v), {static_cast<py::ssize_t>(v.size())});
}

class PyGenerator {
 public:
  PyGenerator(const py::object& cameras, const std::optional<std::string>& depth,
              const std::string& sampler, int points_per_mask, std::uint64_t seed, bool parity,
              const std::optional<std::vector<std::string>>& classes, bool pad,
              double max_pixel_distance, unsigned threads)
      : cameras_(rig_cameras_of(cameras)),
        camera_objects_(py::list(py::reinterpret_borrow<py::sequence>(cameras))),
        classes_(classes ? ClassList(*classes) : ClassList()) {
    if (cameras_.empty()) detail::fail("Generator: cameras is empty (need at least one)");
    options_.depth = depth ? *depth : parity ? std::string(NearestDepth::name) : options_.depth;
    options_.sampler = sampler;
    options_.points_per_mask = points_per_mask;
    options_.pad = pad;
    options_.seed = seed;
    options_.parity = parity;
    options_.num_classes = classes_.size();
    options_.max_pixel_distance = max_pixel_distance;
    options_.threads = threads;
    try {
      tools::validate(options_);
    } catch (const Error& e) {
      throw Error(python_spelling("Generator: " + std::string(e.what())));
    }
  }

  py::dict generate(const py::object& points, const py::object& detections, std::uint64_t sweep,
                    const py::object& samples, bool copy) {
    // With the GIL: read every Python input.
    const CloudInput cloud = cloud_input(points, "points", copy);
    std::vector<py::object> keep;
    const std::vector<PendingDetection> pending = pending_detections(detections, keep);
    std::optional<std::vector<std::int32_t>> sample_rows;
    if (!samples.is_none()) {
      const auto a =
          py::array_t<std::int32_t, py::array::c_style | py::array::forcecast>::ensure(samples);
      if (!a || a.ndim() != 2 || a.shape(1) != 3)
        detail::fail("samples: expected int32 [S, 3] rows (detection index, u, v)");
      sample_rows.emplace(a.data(), a.data() + a.size());
    }
    // Without it: decode masks, generate, lay out the arrays.
    SweepArrays arrays;
    {
      py::gil_scoped_release release;
      const Lease scratch(*this);
      build_detections(pending, scratch->rle, scratch->detections);
      tools::PipelineOptions po = options_;
      po.sweep = sweep;
      std::optional<GivenSamples<float>> given;
      if (sample_rows) {
        try {
          given = tools::given_samples_from_rows(po, *sample_rows, scratch->detections, cameras_);
        } catch (const Error& e) {
          detail::fail("samples: ", e.what());
        }
      }
      tools::run_pipeline(po, cloud.view, cameras_, scratch->detections, given ? &*given : nullptr,
                          scratch->result, &scratch->workspace);
      fill_arrays(scratch->result.out, cloud.view,
                  tools::painted_fields(po, cloud.view.num_fields()), arrays);
      arrays.seconds = scratch->result.seconds;
    }
    // With it again: hand the buffers to numpy.
    const auto m = static_cast<py::ssize_t>(arrays.meta.size() / 3);
    const auto p = static_cast<py::ssize_t>(arrays.real_index.size());
    py::dict out;
    out["virtual_points"] =
        adopt(std::move(arrays.virtual_rows), {m, static_cast<py::ssize_t>(arrays.virtual_cols)});
    out["virtual_meta"] = adopt(std::move(arrays.meta), {m, 3});
    out["real_points"] =
        adopt(std::move(arrays.real_rows), {p, static_cast<py::ssize_t>(arrays.real_cols)});
    out["real_points_indice"] = adopt(std::move(arrays.real_index), {p});
    out["virtual_uv"] = adopt(std::move(arrays.uv), {m, 2});
    out["virtual_depth"] = adopt(std::move(arrays.depth), {m});
    py::dict stats = totals_dict(arrays.totals);
    py::dict per_detection;
    for (std::size_t k = 0; k < std::size(detection_stat_names); ++k)
      per_detection[detection_stat_names[k]] = int_array(arrays.det[k]);
    py::array_t<bool> empty(static_cast<py::ssize_t>(arrays.empty_frustum.size()));
    for (std::size_t i = 0; i < arrays.empty_frustum.size(); ++i)
      empty.mutable_data()[i] = arrays.empty_frustum[i];
    per_detection["empty_frustum"] = empty;
    py::dict per_camera;
    per_camera["in_image"] = int_array(arrays.cam[0]);
    per_camera["rejected_by_model"] = int_array(arrays.cam[1]);
    per_camera["outside_image"] = int_array(arrays.cam[2]);
    stats["per_detection"] = per_detection;
    stats["per_camera"] = per_camera;
    stats["seconds"] = arrays.seconds;
    out["stats"] = stats;
    return out;
  }

  const tools::PipelineOptions& options() const { return options_; }
  const py::list& cameras() const { return camera_objects_; }
  const ClassList& classes() const { return classes_; }

 private:
  // The scratch one call uses: a warm workspace, output and mask decoder, taken from a pool so
  // that calls from several threads each have their own and repeated calls allocate little.
  struct Scratch {
    tools::PipelineWorkspace workspace;
    tools::PipelineResult result;
    io::CocoRleScratch rle;
    std::vector<Detection> detections;
  };
  class Lease {
   public:
    explicit Lease(PyGenerator& g) : g_(g) {
      const std::lock_guard<std::mutex> lock(g_.mutex_);
      if (g_.free_.empty()) {
        s_ = std::make_unique<Scratch>();
      } else {
        s_ = std::move(g_.free_.back());
        g_.free_.pop_back();
      }
    }
    ~Lease() {
      const std::lock_guard<std::mutex> lock(g_.mutex_);
      g_.free_.push_back(std::move(s_));
    }
    Lease(const Lease&) = delete;
    Lease& operator=(const Lease&) = delete;
    Scratch* operator->() const { return s_.get(); }

   private:
    PyGenerator& g_;
    std::unique_ptr<Scratch> s_;
  };

  tools::PipelineOptions options_;
  std::vector<tools::RigCamera> cameras_;
  py::list camera_objects_;
  ClassList classes_;
  std::mutex mutex_;
  std::vector<std::unique_ptr<Scratch>> free_;
};

std::string generator_doc() {
  const tools::PipelineOptions defaults;
  return detail::concat(
      "Virtual points for one sweep at a time: the paper's Algorithm 1 with the policies\n"
      "chosen by name, exactly as `mvp generate` runs them (same names, same code, same\n"
      "output arrays bit for bit for the same options and seed).\n\n"
      "Generator(cameras, depth=None, sampler='",
      defaults.sampler, "', points_per_mask=", defaults.points_per_mask,
      ", seed=0, parity=False,\n"
      "          classes=None, pad=False, max_pixel_distance=inf, threads=1)\n\n"
      "cameras             list of Camera (a detection's camera indexes it)\n"
      "depth               depth completion: one of ",
      tools::depth_strategy_list(), "\n                    (default '", defaults.depth,
      "'; with parity=True '", NearestDepth::name,
      "', the only one parity allows)\n"
      "sampler             mask sampler: one of ",
      tools::sampler_list(),
      " (ignored with parity or given samples)\n"
      "points_per_mask     samples per mask (tau), 1..1000000\n"
      "seed                random seed; detection d of sweep s samples from its own stream\n"
      "                    (seed, d, s), so results do not depend on threads or order\n"
      "parity              reproduce the reference implementation: first-owner frustums,\n"
      "                    the reference's pixel rule, padded uniform samples, nearest depth,\n"
      "                    real_points with x y z intensity only\n"
      "classes             class names in id order (default the 10 nuScenes classes); sets\n"
      "                    K, the one-hot width of the outputs\n"
      "pad                 pad masks with fewer pixels than points_per_mask (as the reference)\n"
      "max_pixel_distance  no virtual point for a sample whose depth source is farther (pixels)\n"
      "threads             threads per call, parallel over cameras (1..256); the output is the\n"
      "                    same for every count\n\n"
      "A Generator is immutable and may be shared by threads: generate() releases the GIL and\n"
      "each concurrent call takes its own warm workspace from the generator's pool. Raises\n"
      "mvp.Error (a ValueError) for an unknown name or a value out of range.");
}

}  // namespace

void register_generator(py::module_& m) {
  const tools::PipelineOptions defaults;
  static const std::string doc = generator_doc();
  py::class_<PyGenerator>(m, "Generator", doc.c_str())
      .def(py::init<const py::object&, const std::optional<std::string>&, const std::string&, int,
                    std::uint64_t, bool, const std::optional<std::vector<std::string>>&, bool,
                    double, unsigned>(),
           py::arg("cameras"), py::arg("depth") = py::none(), py::arg("sampler") = defaults.sampler,
           py::arg("points_per_mask") = defaults.points_per_mask, py::arg("seed") = 0,
           py::arg("parity") = false, py::arg("classes") = py::none(), py::arg("pad") = false,
           py::arg("max_pixel_distance") = std::numeric_limits<double>::infinity(),
           py::arg("threads") = 1, "See help(mvp.Generator): every argument is explained there.")
      .def("generate", &PyGenerator::generate, py::arg("points"), py::arg("detections"),
           py::arg("sweep") = 0, py::arg("samples") = py::none(), py::arg("copy") = false,
           "generate(points, detections, sweep=0, samples=None, copy=False) -> dict\n\n"
           "points      float32 [N, F >= 3], x y z (lidar frame, metres) then any fields; read\n"
           "            in place with any positive strides; another dtype or layout raises\n"
           "            TypeError unless copy=True (then converted once)\n"
           "detections  list of Detection, or of dicts {'camera', 'class_id' (or\n"
           "            'category_id'), 'score' (default 1), and 'mask' (or 'segmentation'):\n"
           "            a bool/uint8 [H, W] array or a COCO RLE dict, or 'labels' and\n"
           "            'value'}; used in the order given (parity's first-owner rule takes the\n"
           "            first mask: sort by descending score as the reference does)\n"
           "sweep       selects the random streams (the sweep's index in a dataset run)\n"
           "samples     int32 [S, 3] rows (detection index, u, v) of integer pixels instead of\n"
           "            sampling (as `mvp generate --samples`)\n\n"
           "Returns a dict of arrays that own their memory (torch.from_numpy makes no copy):\n"
           "virtual_points      float32 [M, 3 + K + 1]  x y z (lidar frame), one-hot(K), score\n"
           "virtual_meta        int32 [M, 3]  camera, detection index, source lidar point\n"
           "real_points         float32 [P, F' + K + 1]  painted points: F' fields of the\n"
           "                    point (all F; parity: x y z intensity), one-hot(K), score\n"
           "real_points_indice  int64 [P]  index of each painted point, ascending\n"
           "virtual_uv          float32 [M, 2]  the sample's pixel in its camera\n"
           "virtual_depth       float32 [M]  its camera depth (metres)\n"
           "stats               dict: the sweep's counts (input_points, non_finite_points,\n"
           "                    projections, samples, virtual_points, no_neighbor, ...),\n"
           "                    per_detection and per_camera arrays of counts, and seconds\n"
           "                    (the C++ generation time)\n"
           "The first four are `mvp generate`'s virtual_points.npy, virtual_meta.npy,\n"
           "painted_points.npy and painted_index.npy. The GIL is released while it runs.")
      .def_property_readonly("cameras", &PyGenerator::cameras)
      .def_property_readonly("depth", [](const PyGenerator& g) { return g.options().depth; })
      .def_property_readonly("sampler", [](const PyGenerator& g) { return g.options().sampler; })
      .def_property_readonly("points_per_mask",
                             [](const PyGenerator& g) { return g.options().points_per_mask; })
      .def_property_readonly("seed", [](const PyGenerator& g) { return g.options().seed; })
      .def_property_readonly("parity", [](const PyGenerator& g) { return g.options().parity; })
      .def_property_readonly("pad", [](const PyGenerator& g) { return g.options().pad; })
      .def_property_readonly("max_pixel_distance",
                             [](const PyGenerator& g) { return g.options().max_pixel_distance; })
      .def_property_readonly("threads", [](const PyGenerator& g) { return g.options().threads; })
      .def_property_readonly("classes", [](const PyGenerator& g) { return g.classes().names(); })
      .def("__repr__", [](const PyGenerator& g) {
        const auto& o = g.options();
        return detail::concat("mvp.Generator(", py::len(g.cameras()), " cameras, depth='", o.depth,
                              "', sampler='", o.sampler, "', points_per_mask=", o.points_per_mask,
                              ", seed=", o.seed, o.parity ? ", parity=True" : "", ")");
      });
}

}  // namespace mvp::python
