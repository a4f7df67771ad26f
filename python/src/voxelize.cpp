// mvp.voxelize: the voxel pooling policies of include/mvp/pooling (docs/POOLING.md) on numpy
// clouds, in float32 (bit-identical voxel assignment to the reference's float32 arithmetic),
// with the layouts of spconv's PointToVoxel and mmcv's Voxelization.
#include <pybind11/stl.h>

#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "module.hpp"
#include "mvp/core/error.hpp"
#include "mvp/core/type_list.hpp"
#include "mvp/pooling/dynamic.hpp"
#include "mvp/pooling/hard.hpp"
#include "mvp/pooling/mean.hpp"
#include "mvp/pooling/split.hpp"

namespace mvp::python {
namespace {

using S = float;
// The modes voxelize() takes, by their policies' names.
using PoolingModes = TypeList<MeanPooling<S>, SplitPooling<S>, HardPooling<S>, DynamicPooling<S>,
                              CenterPointSplit<S>>;

// Names of the enums of voxel_grid.hpp and hard.hpp, in declaration order.
constexpr std::pair<const char*, VoxelOrder> voxel_orders[] = {
    {"sorted", VoxelOrder::sorted},
    {"first_seen", VoxelOrder::first_seen},
    {"first_seen_det3d", VoxelOrder::first_seen_det3d}};
constexpr std::pair<const char*, Boundary> boundaries[] = {{"half_open", Boundary::half_open},
                                                           {"closed", Boundary::closed}};

template <class T, std::size_t N>
T by_name(const std::pair<const char*, T> (&table)[N], const std::string& name, const char* what) {
  std::string known;
  for (const auto& [n, v] : table) {
    if (name == n) return v;
    known += (known.empty() ? "" : ", ") + std::string(n);
  }
  detail::fail(what, ": unknown value '", name, "' (", known, ")");
}

template <std::size_t N>
std::array<S, N> floats_arg(py::handle value, const char* what) {
  const auto a = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(value);
  if (!a || a.ndim() != 1 || a.size() != static_cast<py::ssize_t>(N))
    detail::fail(what, ": expected ", N, " numbers");
  std::array<S, N> out;
  for (std::size_t i = 0; i < N; ++i) out[i] = static_cast<S>(a.data()[i]);
  return out;
}

// A preset: a grid and the policy parameters of a reference configuration.
struct Preset {
  std::string mode;
  VoxelGrid<S> grid;
  HardPooling<S> hard;
};
std::optional<Preset> preset_of(const std::optional<std::string>& name) {
  if (!name) return std::nullopt;
  if (*name == "centerpoint")
    return Preset{std::string(CenterPointSplit<S>::name), VoxelGrid<S>::centerpoint_nuscenes(), {}};
  if (*name == "pointpillars")
    return Preset{std::string(HardPooling<S>::name), VoxelGrid<S>::pointpillars_nuscenes(),
                  HardPooling<S>::pointpillars_nuscenes()};
  detail::fail("preset: unknown preset '", *name, "' (centerpoint, pointpillars)");
}

py::dict stats_dict(const VoxelStats& s) {
  py::dict d;
  d["num_points"] = s.num_points;
  d["non_finite"] = s.non_finite;
  d["out_of_range"] = s.out_of_range;
  d["rejected"] = s.rejected;
  d["num_voxels"] = s.num_voxels;
  d["dropped_voxels"] = s.dropped_voxels;
  d["dropped_points"] = s.dropped_points;
  return d;
}

// Output buffers, recycled: when numpy frees an array of voxelize(), its vector goes back to
// the recycler of its mode and field, and the next call takes it, already sized, so that the
// library's resize neither allocates nor zero-fills (what a C++ caller gets by reusing its
// outputs; a training loop drops each sample's arrays before the next). Two vectors are kept
// per field at most, so memory stays bounded by twice the largest output.
template <class T>
class Recycler {
 public:
  std::vector<T> take() {
    const std::lock_guard<std::mutex> lock(mutex_);
    if (kept_.empty()) return {};
    std::vector<T> v = std::move(kept_.back());
    kept_.pop_back();
    return v;
  }
  void give(std::vector<T>&& v) {
    const std::lock_guard<std::mutex> lock(mutex_);
    if (kept_.size() < 2) kept_.push_back(std::move(v));
  }

 private:
  std::mutex mutex_;
  std::vector<std::vector<T>> kept_;
};

// One recycler per mode P and field I; never destroyed (arrays may outlive the module's
// teardown).
template <class P, int I, class T>
Recycler<T>& recycler() {
  static auto* r = new Recycler<T>;
  return *r;
}

// A numpy array owning `v` (no copy), whose vector goes to `r` when the array is freed.
template <class T>
py::array_t<T> adopt_recycled(std::vector<T>&& v, std::vector<py::ssize_t> shape, Recycler<T>& r) {
  struct Holder {
    std::vector<T> values;
    Recycler<T>* recycler;
  };
  auto holder = std::make_unique<Holder>(Holder{std::move(v), &r});
  const T* data = holder->values.data();
  py::capsule base(holder.get(), [](void* p) {
    auto* h = static_cast<Holder*>(p);
    h->recycler->give(std::move(h->values));
    delete h;
  });
  holder.release();
  return py::array_t<T>(std::move(shape), data, base);
}

// f<I>(key, vector, shape) for every output vector of mode P: the dict key and the array shape
// it is returned with (meaningful once the pooling has run).
template <class P, class F>
void for_each_output(typename P::Output& out, F&& f) {
  using Shape = std::vector<py::ssize_t>;
  const auto m = static_cast<py::ssize_t>(out.num_voxels);
  f.template operator()<0>("coords", out.coords, Shape{m, 3});
  if constexpr (std::is_same_v<P, HardPooling<S>>) {
    f.template operator()<1>("voxels", out.voxels,
                             Shape{m, static_cast<py::ssize_t>(out.max_points),
                                   static_cast<py::ssize_t>(out.num_channels)});
    f.template operator()<2>("num_points", out.num_points, Shape{m});
  } else if constexpr (std::is_same_v<P, DynamicPooling<S>>) {
    f.template operator()<1>("point_voxel", out.point_voxel,
                             Shape{static_cast<py::ssize_t>(out.point_voxel.size())});
    f.template operator()<2>("num_points", out.num_points, Shape{m});
  } else {
    f.template operator()<1>("features", out.features,
                             Shape{m, static_cast<py::ssize_t>(out.num_channels)});
    if constexpr (std::is_same_v<P, MeanPooling<S>>) {
      f.template operator()<2>("num_points", out.num_points, Shape{m});
    } else {
      f.template operator()<2>("num_real", out.num_real, Shape{m});
      f.template operator()<3>("num_virtual", out.num_virtual, Shape{m});
    }
  }
}

struct Request {
  VoxelGrid<S> grid;
  HardPooling<S> hard;
  PointCloudView cloud, virtual_cloud;
  bool has_virtual = false;
};

template <class P>
py::dict run(const P& policy, const Request& r) {
  typename P::Output out;
  for_each_output<P>(out, [&]<int I, class T>(const char*, std::vector<T>& v, const auto&) {
    v = recycler<P, I, T>().take();
  });
  VoxelStats stats;
  {
    py::gil_scoped_release release;
    // One workspace per thread, reused by every call on it: it only grows, to about 20 bytes
    // per point of the largest cloud the thread has pooled (pooling/common.hpp).
    thread_local VoxelWorkspace ws;
    if constexpr (TwoCloudPooling<P>)
      stats = policy.pool(r.grid, r.cloud, r.virtual_cloud, out, ws);
    else
      stats = policy.pool(r.grid, r.cloud, out, ws);
  }
  py::dict d;
  for_each_output<P>(out, [&]<int I, class T>(const char* key, std::vector<T>& v, auto shape) {
    d[key] = adopt_recycled(std::move(v), std::move(shape), recycler<P, I, T>());
  });
  if constexpr (std::is_same_v<typename P::Output, SplitVoxels<S>>)
    d["real_channels"] = out.real_channels;
  d["stats"] = stats_dict(stats);
  return d;
}

py::dict voxelize(const py::object& points, const py::object& voxel_size,
                  const py::object& point_range, const std::optional<std::string>& mode_arg,
                  const py::object& virtual_points, std::optional<std::size_t> max_points,
                  std::optional<std::size_t> max_voxels, const std::optional<std::string>& order,
                  const std::optional<std::string>& boundary,
                  const std::optional<std::string>& preset_name, bool copy) {
  const std::optional<Preset> preset = preset_of(preset_name);
  std::string mode = mode_arg ? *mode_arg
                     : preset ? preset->mode
                              : std::string(MeanPooling<S>::name);
  if (preset && mode_arg && *mode_arg != preset->mode &&
      !(preset->mode == CenterPointSplit<S>::name && *mode_arg == SplitPooling<S>::name))
    detail::fail("mode: '", *mode_arg, "' does not go with preset='", *preset_name, "' (",
                 preset->mode, ")");
  if (preset && preset->mode == CenterPointSplit<S>::name) mode = preset->mode;

  // The grid: the preset's, or voxel_size and point_range, either of which replaces the preset's.
  if (!preset && (voxel_size.is_none() || point_range.is_none()))
    detail::fail("voxelize: needs voxel_size and point_range (or a preset)");
  const VoxelGrid<S> base = preset ? preset->grid : VoxelGrid<S>::pointpillars_nuscenes();
  Vec3<S> lo = base.range_min(), hi = base.range_max(), size = base.voxel_size();
  if (!voxel_size.is_none()) {
    const auto v = floats_arg<3>(voxel_size, "voxel_size");
    size = {v[0], v[1], v[2]};
  }
  if (!point_range.is_none()) {
    const auto r = floats_arg<6>(point_range, "point_range");
    lo = {r[0], r[1], r[2]};
    hi = {r[3], r[4], r[5]};
  }
  const Boundary rule = boundary ? by_name(boundaries, *boundary, "boundary")
                        : preset ? preset->grid.boundary()
                                 : Boundary::half_open;
  Request r{
      VoxelGrid<S>(lo, hi, size, rule), preset ? preset->hard : HardPooling<S>{}, {}, {}, false};

  if (mode != HardPooling<S>::name) {
    if (max_points) detail::fail("max_points: only mode='hard' takes it");
    if (max_voxels) detail::fail("max_voxels: only mode='hard' takes it");
    if (order) detail::fail("order: only mode='hard' takes it");
  }
  if (max_points) r.hard.max_points = *max_points;
  if (max_voxels) r.hard.max_voxels = *max_voxels;
  if (order) r.hard.order = by_name(voxel_orders, *order, "order");

  const CloudInput cloud = cloud_input(points, "points", copy);
  r.cloud = cloud.view;
  CloudInput virt;
  if (!virtual_points.is_none()) {
    if (mode != SplitPooling<S>::name)
      detail::fail("virtual: only mode='split' pools a second cloud (mode is '", mode, "')");
    virt = cloud_input(virtual_points, "virtual", copy);
    r.virtual_cloud = virt.view;
    r.has_virtual = true;
  } else if (mode == SplitPooling<S>::name) {
    detail::fail(
        "virtual: mode='split' needs the virtual (or painted) cloud; pass an empty "
        "[0, G] array for none");
  }

  std::optional<py::dict> result;
  const bool known = visit_by_name<PoolingModes>(mode, [&]<class P>() {
    if constexpr (std::is_same_v<P, HardPooling<S>>)
      result = run(r.hard, r);
    else
      result = run(P{}, r);
  });
  if (!known) detail::fail("mode: unknown mode '", mode, "' (", joined_names<PoolingModes>(), ")");
  return *result;
}

}  // namespace

void register_voxelize(py::module_& m) {
  m.attr("voxel_modes") = [] {
    py::list names;
    for (const std::string_view n : type_names<PoolingModes>()) names.append(std::string(n));
    return py::tuple(names);
  }();
  static const std::string doc = detail::concat(
      "voxelize(points, voxel_size=None, point_range=None, mode=None, virtual=None,\n"
      "         max_points=None, max_voxels=None, order=None, boundary=None, preset=None,\n"
      "         copy=False) -> dict\n\n"
      "Voxel pooling of a float32 [N, F >= 3] cloud (x y z first, lidar frame, metres; read in\n"
      "place as generate() reads points) on the grid voxel_size (x, y, z) and point_range\n"
      "(x_min, y_min, z_min, x_max, y_max, z_max), the spconv/mmcv conventions. Coordinates\n"
      "are int32 (z, y, x) rows. mode (default mean) is one of ",
      joined_names<PoolingModes>(),
      ":\n"
      "  mean     features [M, F] (mean of every field), coords [M, 3], num_points [M]\n"
      "  split    the paper's split voxelization of points (real, F fields) and virtual\n"
      "           (G fields): features [M, F + G] = mean of each kind, zeros where a voxel\n"
      "           has none; coords; num_real, num_virtual [M]; real_channels = F\n"
      "  hard     spconv PointToVoxel / mmcv Voxelization: voxels [M, max_points, F] (zero\n"
      "           past num_points), coords [M, 3], num_points [M]; M <= max_voxels (default\n"
      "           35 and 20000, mmcv's); order: sorted (default, by z, y, x), first_seen\n"
      "           (mmcv), first_seen_det3d (det3d's points_to_voxel, the reference's)\n"
      "  dynamic  point_voxel [N] (voxel index of each point, -1 if outside or non-finite),\n"
      "           coords [M, 3], num_points [M]: torch.unique(coords, dim=0,\n"
      "           return_inverse=True, return_counts=True)\n"
      "  split_centerpoint  one 16-field cloud in the reference's layout (real, painted and\n"
      "           virtual rows told apart by field 14) -> CenterPoint's 21 channels\n"
      "Voxels of mean, split and dynamic come sorted by (z, y, x); inside a voxel points keep\n"
      "their input order. boundary: half_open (default, min <= p < max) or closed (the\n"
      "CenterPoint encoder's min <= p <= max).\n\n"
      "preset='centerpoint': split_centerpoint on CenterPoint's nuScenes grid ([-54, -54, -5]\n"
      "to [54, 54, 3] m, 0.075 x 0.075 x 0.2 m, closed): the 21 channels of\n"
      "DynamicVoxelEncoder(virtual=True). preset='pointpillars': hard on the PointPillars\n"
      "grid (+-51.2 m, 0.2 x 0.2 x 8 m pillars), 20 points, 30000 pillars, first_seen_det3d.\n"
      "Arguments given replace the preset's.\n\n"
      "Returns a dict of arrays that own their memory, and stats (num_points, non_finite,\n"
      "out_of_range, rejected, num_voxels, dropped_voxels, dropped_points). The GIL is\n"
      "released while it runs; each thread keeps one workspace (about 20 bytes per point of\n"
      "the largest cloud it pooled). Raises mvp.Error (a ValueError) for a bad grid or\n"
      "argument, TypeError for a cloud it cannot read (see copy in generate()).");
  m.def("voxelize", &voxelize, py::arg("points"), py::arg("voxel_size") = py::none(),
        py::arg("point_range") = py::none(), py::arg("mode") = py::none(),
        py::arg("virtual") = py::none(), py::arg("max_points") = py::none(),
        py::arg("max_voxels") = py::none(), py::arg("order") = py::none(),
        py::arg("boundary") = py::none(), py::arg("preset") = py::none(), py::arg("copy") = false,
        doc.c_str());
}

}  // namespace mvp::python
