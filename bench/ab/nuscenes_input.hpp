#pragma once
// The nuScenes frame of data/ for the A/B variants (bench/ab/*_variant.cpp), read with the
// version's own headers (this file is compiled inside each version's renamed namespace):
//   frame():  calib.json and lidar.bin of MVP_DATA_DIR (default data/); pinhole_cameras();
//   masks():  its 78 derived masks as COCO RLE counts, from the file MVP_AB_RLE names, which
//             bench/ab/coco_rle_masks.py writes from the label PNGs (scripts/bench-pooling-ab.sh
//             runs it for the variants that need it).
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "mvp/camera/camera.hpp"
#include "mvp/camera/models.hpp"
#include "mvp/core/error.hpp"
#include "mvp/io/calib.hpp"
#include "mvp/io/coco_rle.hpp"
#include "mvp/io/lidar_bin.hpp"

// Internal linkage: each version's object file has its own copy (the names below are the same
// in both, their types are not).
namespace {
namespace ab_input {

struct Frame {
  mvp::io::FrameCalib calib;
  std::vector<float> xyzir;
  std::size_t n = 0, fields = 0;
};

inline const Frame& frame() {
  static const Frame f = [] {
    const char* env = std::getenv("MVP_DATA_DIR");
    const std::filesystem::path dir =
        std::filesystem::path(env ? env : "data") / "nuscenes" / "ca9a282c9e77460f8360f564131a8af5";
    Frame out;
    out.calib = mvp::io::read_calib_json((dir / "calib.json").string());
    auto cloud = mvp::io::read_lidar_bin((dir / out.calib.lidar.file).string(),
                                         out.calib.lidar.num_fields, out.calib.lidar.num_points);
    out.n = cloud.size();
    out.fields = out.calib.lidar.num_fields;
    out.xyzir = std::move(cloud.data);
    return out;
  }();
  return f;
}

// The frame's cameras as pinholes (K, the calibrated pose, the image size).
template <class S>
std::vector<mvp::Camera<mvp::Pinhole<S>>> pinhole_cameras() {
  std::vector<mvp::Camera<mvp::Pinhole<S>>> cams;
  for (const auto& c : frame().calib.cameras)
    cams.emplace_back(mvp::Pinhole<S>(S(c.K(0, 0)), S(c.K(1, 1)), S(c.K(0, 2)), S(c.K(1, 2))),
                      c.cam_from_lidar.template cast<S>(), c.size);
  return cams;
}

struct Mask {
  int camera = 0;  // index into frame().calib.cameras
  int class_id = 0;
  mvp::io::CocoRle rle;
};

inline const std::vector<Mask>& masks() {
  static const std::vector<Mask> m = [] {
    const char* path = std::getenv("MVP_AB_RLE");
    if (path == nullptr) throw mvp::Error("MVP_AB_RLE: not set (bench/ab/coco_rle_masks.py)");
    std::ifstream in(path);
    if (!in) throw mvp::Error(std::string("MVP_AB_RLE: cannot read '") + path + "'");
    const auto& cameras = frame().calib.cameras;
    std::vector<Mask> out;
    for (std::string line; std::getline(in, line);) {
      std::istringstream s(line);
      std::string camera;
      Mask mask;
      std::size_t n = 0;
      s >> camera >> mask.class_id >> mask.rle.size.height >> mask.rle.size.width >> n;
      mask.rle.counts.resize(n);
      for (auto& c : mask.rle.counts) s >> c;
      mask.camera = -1;
      for (std::size_t c = 0; c < cameras.size(); ++c)
        if (cameras[c].name == camera) mask.camera = static_cast<int>(c);
      if (!s || mask.camera < 0)
        throw mvp::Error(std::string("MVP_AB_RLE: malformed line in '") + path + "'");
      out.push_back(std::move(mask));
    }
    if (out.empty()) throw mvp::Error(std::string("MVP_AB_RLE: no masks in '") + path + "'");
    return out;
  }();
  return m;
}

}  // namespace ab_input
}  // namespace
