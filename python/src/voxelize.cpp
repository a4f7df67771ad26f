// mvp.voxelize: the voxel pooling policies of include/mvp/pooling (docs/POOLING.md) on numpy
// clouds, in float32 (bit-identical voxel assignment to the reference's float32 arithmetic),
// with the layouts of spconv's PointToVoxel and mmcv's Voxelization.
#include <pybind11/stl.h>

#include <optional>
#include <string>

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

template <class T>
py::array_t<T> column(std::vector<T>&& v) {
  return adopt(std::move(v), {static_cast<py::ssize_t>(v.size())});
}
template <class T>
py::array_t<T> rows(std::vector<T>&& v, std::size_t m, std::size_t cols) {
  return adopt(std::move(v), {static_cast<py::ssize_t>(m), static_cast<py::ssize_t>(cols)});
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
  const std::size_t m = out.num_voxels;
  d["coords"] = rows(std::move(out.coords), m, 3);
  if constexpr (std::is_same_v<P, HardPooling<S>>) {
    d["voxels"] = adopt(std::move(out.voxels),
                        {static_cast<py::ssize_t>(m), static_cast<py::ssize_t>(out.max_points),
                         static_cast<py::ssize_t>(out.num_channels)});
    d["num_points"] = column(std::move(out.num_points));
  } else if constexpr (std::is_same_v<P, DynamicPooling<S>>) {
    d["point_voxel"] = column(std::move(out.point_voxel));
    d["num_points"] = column(std::move(out.num_points));
  } else {
    d["features"] = rows(std::move(out.features), m, out.num_channels);
    if constexpr (std::is_same_v<P, MeanPooling<S>>) {
      d["num_points"] = column(std::move(out.num_points));
    } else {
      d["num_real"] = column(std::move(out.num_real));
      d["num_virtual"] = column(std::move(out.num_virtual));
      d["real_channels"] = out.real_channels;
    }
  }
  d["stats"] = stats_dict(stats);
  return d;
}

py::dict voxelize(py::handle points, py::handle voxel_size, py::handle point_range,
                  const std::optional<std::string>& mode_arg, py::handle virtual_points,
                  std::optional<std::size_t> max_points, std::optional<std::size_t> max_voxels,
                  const std::optional<std::string>& order,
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
