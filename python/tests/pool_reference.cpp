// The C++ library's voxel pooling on .npy files, with no Python binding in between: the oracle
// that test_voxelize.py compares mvp.voxelize with (the same policy, grid and parameters,
// spelled out here in C++).
//
// usage: mvp_pool_reference MODE POINTS.npy VIRTUAL.npy|- OUT_DIR
//            x_min y_min z_min x_max y_max z_max size_x size_y size_z CLOSED(0|1)
//            MAX_POINTS MAX_VOXELS ORDER(0 sorted | 1 first_seen | 2 first_seen_det3d)
// MODE: mean, split, hard, dynamic, split_centerpoint. Writes the output arrays (coords.npy,
// features.npy, num_points.npy, num_real.npy, num_virtual.npy, voxels.npy, point_voxel.npy as
// the mode has them) and stats.npy (int64: num_points, non_finite, out_of_range, rejected,
// num_voxels, dropped_voxels, dropped_points).
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include "mvp/core/error.hpp"
#include "mvp/io/npy.hpp"
#include "mvp/pooling/dynamic.hpp"
#include "mvp/pooling/hard.hpp"
#include "mvp/pooling/mean.hpp"
#include "mvp/pooling/split.hpp"

namespace {

using S = float;
namespace fs = std::filesystem;

struct Cloud {
  mvp::io::NpyArray<float> array;
  mvp::PointCloudView view() const {
    if (array.shape.size() != 2) mvp::detail::fail("expected a 2-d float32 array");
    return mvp::PointCloudView::interleaved(array.data.data(), array.shape[0], array.shape[1]);
  }
};

template <class T>
void write(const fs::path& dir, const char* name, const std::vector<T>& v,
           std::vector<std::size_t> shape) {
  mvp::io::write_npy(dir / name, shape, v);
}

void write_stats(const fs::path& dir, const mvp::VoxelStats& s) {
  const std::vector<std::int64_t> v{std::int64_t(s.num_points),    std::int64_t(s.non_finite),
                                    std::int64_t(s.out_of_range),  std::int64_t(s.rejected),
                                    std::int64_t(s.num_voxels),    std::int64_t(s.dropped_voxels),
                                    std::int64_t(s.dropped_points)};
  write(dir, "stats.npy", v, {v.size()});
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 18) {
    std::fprintf(stderr, "usage: see the comment at the top of pool_reference.cpp\n");
    return 2;
  }
  try {
    const std::string mode = argv[1];
    const Cloud points{mvp::io::read_npy<float>(argv[2])};
    const std::string virtual_path = argv[3];
    const fs::path out = argv[4];
    float a[9];
    for (int i = 0; i < 9; ++i) a[i] = std::stof(argv[5 + i]);
    const mvp::VoxelGrid<S> grid(
        {a[0], a[1], a[2]}, {a[3], a[4], a[5]}, {a[6], a[7], a[8]},
        std::stoi(argv[14]) ? mvp::Boundary::closed : mvp::Boundary::half_open);
    const std::size_t max_points = std::stoul(argv[15]), max_voxels = std::stoul(argv[16]);
    const int order = std::stoi(argv[17]);
    mvp::VoxelWorkspace ws;
    const auto m3 = [](std::size_t m) { return std::vector<std::size_t>{m, 3}; };
    if (mode == "mean") {
      mvp::MeanVoxels<S> o;
      write_stats(out, mvp::MeanPooling<S>{}.pool(grid, points.view(), o, ws));
      write(out, "features.npy", o.features, {o.num_voxels, o.num_channels});
      write(out, "coords.npy", o.coords, m3(o.num_voxels));
      write(out, "num_points.npy", o.num_points, {o.num_voxels});
    } else if (mode == "split" || mode == "split_centerpoint") {
      mvp::SplitVoxels<S> o;
      if (mode == "split") {
        const Cloud virt{mvp::io::read_npy<float>(virtual_path)};
        write_stats(out, mvp::SplitPooling<S>{}.pool(grid, points.view(), virt.view(), o, ws));
      } else {
        write_stats(out, mvp::CenterPointSplit<S>{}.pool(grid, points.view(), o, ws));
      }
      write(out, "features.npy", o.features, {o.num_voxels, o.num_channels});
      write(out, "coords.npy", o.coords, m3(o.num_voxels));
      write(out, "num_real.npy", o.num_real, {o.num_voxels});
      write(out, "num_virtual.npy", o.num_virtual, {o.num_voxels});
    } else if (mode == "hard") {
      const mvp::VoxelOrder orders[] = {mvp::VoxelOrder::sorted, mvp::VoxelOrder::first_seen,
                                        mvp::VoxelOrder::first_seen_det3d};
      mvp::HardVoxels<S> o;
      const mvp::HardPooling<S> hard{max_points, max_voxels, orders[order]};
      write_stats(out, hard.pool(grid, points.view(), o, ws));
      write(out, "voxels.npy", o.voxels, {o.num_voxels, o.max_points, o.num_channels});
      write(out, "coords.npy", o.coords, m3(o.num_voxels));
      write(out, "num_points.npy", o.num_points, {o.num_voxels});
    } else if (mode == "dynamic") {
      mvp::DynamicVoxels o;
      write_stats(out, mvp::DynamicPooling<S>{}.pool(grid, points.view(), o, ws));
      write(out, "point_voxel.npy", o.point_voxel, {o.point_voxel.size()});
      write(out, "coords.npy", o.coords, m3(o.num_voxels));
      write(out, "num_points.npy", o.num_points, {o.num_voxels});
    } else {
      mvp::detail::fail("unknown mode ", mode);
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "mvp_pool_reference: %s\n", e.what());
    return 1;
  }
  return 0;
}
