#pragma once
// Loader for the frame calibration file calib.json of the layout in data/ (KITTI and
// nuScenes): lidar file description, and per camera the image size, intrinsics K (3x3),
// T_cam_from_lidar (4x4, motion-compensated for nuScenes) and, where present, the nuScenes
// sensor and ego-pose transforms. Matrices are row-major nested lists. Every transform passes
// Rigid3's validation; any missing or malformed field throws mvp::Error naming the file and
// the field path (for example "calib.json: cameras.CAM_FRONT.K[2][2]: expected a number").
// Hostile input is refused on load: duplicate keys (io/json.hpp), camera names that are not
// portable names (they become file names: io/file_name.hpp), file paths that are absolute or
// leave the frame directory, and camera sizes beyond max_camera_pixels. Needs nlohmann_json
// (target mvp::io).
#include <cmath>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "mvp/camera/models.hpp"
#include "mvp/camera/rigid.hpp"
#include "mvp/core/error.hpp"
#include "mvp/core/type_list.hpp"
#include "mvp/core/types.hpp"
#include "mvp/io/file_name.hpp"
#include "mvp/io/json.hpp"
#include "mvp/io/read_file.hpp"

namespace mvp::io {

// Camera images: each side 1..32768 pixels (Camera's limit) and at most 2^26 pixels (64 Mi, for
// example 8192 x 8192), so that decoding an image or a mask of the camera's size is bounded
// (2^26 RGB pixels are 192 MiB).
inline constexpr long long max_camera_side = 32768;
inline constexpr long long max_camera_pixels = 1LL << 26;

struct CameraCalib {
  std::string name;  // "image_2", "CAM_FRONT", ...
  std::string file;  // image file relative to the frame directory
  ImageSize size;
  Mat3d K;
  // The camera model (camera/models.hpp: "pinhole", "opencv", "fisheye"; "pinhole" when the
  // file has no "model") and its distortion coefficients in the model's (OpenCV's) order:
  // opencv k1 k2 p1 p2 [k3 [k4 k5 k6]], fisheye k1 k2 k3 k4, pinhole none.
  std::string model = "pinhole";
  std::vector<double> distortion;
  Rigid3d cam_from_lidar;
  std::optional<std::int64_t> timestamp_us;
  std::optional<Rigid3d> ego_from_cam;
  std::optional<Rigid3d> global_from_ego_at_cam;  // nuScenes: derived ego pose at camera time
};

struct LidarCalib {
  std::string file;
  std::size_t num_fields = 0;
  std::vector<std::string> fields;
  long long num_points = -1;
  std::optional<std::int64_t> timestamp_us;
  std::optional<Rigid3d> ego_from_lidar;
  std::optional<Rigid3d> global_from_ego;  // ego pose at lidar time
};

struct FrameCalib {
  std::string dataset;  // "kitti" or "nuscenes"
  LidarCalib lidar;
  std::vector<CameraCalib> cameras;  // in file order
};

namespace detail {

using Json = nlohmann::ordered_json;

class JsonReader {
 public:
  explicit JsonReader(std::string source) : source_(std::move(source)) {}

  [[noreturn]] void fail(const std::string& path, const std::string& what) const {
    mvp::detail::fail(source_, ": ", path.empty() ? "(top level)" : path, ": ", what);
  }
  const Json& member(const Json& obj, const std::string& path, const std::string& key) const {
    if (!obj.is_object()) fail(path, "expected an object");
    const auto it = obj.find(key);
    if (it == obj.end()) fail(join(path, key), "missing");
    return *it;
  }
  const Json* optional_member(const Json& obj, const std::string& key) const {
    const auto it = obj.find(key);
    return it == obj.end() ? nullptr : &*it;
  }
  double number(const Json& v, const std::string& path) const {
    if (!v.is_number()) fail(path, "expected a number, got " + v.dump());
    const double d = v.get<double>();
    if (!std::isfinite(d)) fail(path, "not finite");
    return d;
  }
  long long integer(const Json& v, const std::string& path) const {
    if (!v.is_number_integer()) fail(path, "expected an integer, got " + v.dump());
    return v.get<long long>();
  }
  std::string string(const Json& v, const std::string& path) const {
    if (!v.is_string()) fail(path, "expected a string, got " + v.dump());
    return v.get<std::string>();
  }
  // A file path relative to the frame directory (io/file_name.hpp).
  std::string relative_path(const Json& v, const std::string& path) const {
    std::string s = string(v, path);
    if (const std::string problem = relative_data_path_problem(s); !problem.empty())
      fail(path, problem);
    return s;
  }
  template <int R, int C>
  Eigen::Matrix<double, R, C> matrix(const Json& v, const std::string& path) const {
    if (!v.is_array() || v.size() != R)
      fail(path, "expected a " + std::to_string(R) + "x" + std::to_string(C) + " nested list");
    Eigen::Matrix<double, R, C> m;
    for (int r = 0; r < R; ++r) {
      const Json& row = v[static_cast<std::size_t>(r)];
      const std::string rp = path + "[" + std::to_string(r) + "]";
      if (!row.is_array() || row.size() != C)
        fail(rp, "expected a list of " + std::to_string(C) + " numbers");
      for (int c = 0; c < C; ++c)
        m(r, c) = number(row[static_cast<std::size_t>(c)], rp + "[" + std::to_string(c) + "]");
    }
    return m;
  }
  Rigid3d rigid(const Json& v, const std::string& path) const {
    const Mat4d m = matrix<4, 4>(v, path);
    try {
      return Rigid3d::from_matrix(m, path);
    } catch (const Error& e) {
      mvp::detail::fail(source_, ": ", e.what());
    }
  }
  std::optional<Rigid3d> optional_rigid(const Json& obj, const std::string& path,
                                        const std::string& key) const {
    const Json* v = optional_member(obj, key);
    if (!v) return std::nullopt;
    return rigid(*v, join(path, key));
  }
  static std::string join(const std::string& path, const std::string& key) {
    return path.empty() ? key : path + "." + key;
  }

 private:
  std::string source_;
};

}  // namespace detail

// Parses calib.json text; `source` names the file in error messages.
inline FrameCalib parse_calib_json(const std::string& text, const std::string& source) {
  const auto root = parse_json_strict<detail::Json>(text, source);
  const detail::JsonReader rd(source);
  FrameCalib calib;
  if (const auto* ds = rd.optional_member(root, "dataset"))
    calib.dataset = rd.string(*ds, "dataset");

  const auto& lidar = rd.member(root, "", "lidar");
  calib.lidar.file = rd.relative_path(rd.member(lidar, "lidar", "file"), "lidar.file");
  if (const auto* dt = rd.optional_member(lidar, "dtype")) {
    const std::string dtype = rd.string(*dt, "lidar.dtype");
    if (dtype != "float32_le") rd.fail("lidar.dtype", "'" + dtype + "' (only float32_le)");
  }
  const long long nf = rd.integer(rd.member(lidar, "lidar", "num_fields"), "lidar.num_fields");
  if (nf < 3 || nf > 64) rd.fail("lidar.num_fields", std::to_string(nf) + " (need 3..64)");
  calib.lidar.num_fields = static_cast<std::size_t>(nf);
  if (const auto* f = rd.optional_member(lidar, "fields")) {
    if (!f->is_array() || f->size() != calib.lidar.num_fields)
      rd.fail("lidar.fields", "expected a list of " + std::to_string(nf) + " names");
    for (std::size_t i = 0; i < f->size(); ++i)
      calib.lidar.fields.push_back(rd.string((*f)[i], "lidar.fields[" + std::to_string(i) + "]"));
  }
  if (const auto* np = rd.optional_member(lidar, "num_points")) {
    calib.lidar.num_points = rd.integer(*np, "lidar.num_points");
    if (calib.lidar.num_points < 0) rd.fail("lidar.num_points", "negative");
  }
  if (const auto* ts = rd.optional_member(lidar, "timestamp_us"))
    calib.lidar.timestamp_us = rd.integer(*ts, "lidar.timestamp_us");
  calib.lidar.ego_from_lidar = rd.optional_rigid(lidar, "lidar", "T_ego_from_lidar");
  calib.lidar.global_from_ego = rd.optional_rigid(lidar, "lidar", "T_global_from_ego");

  const auto& cams = rd.member(root, "", "cameras");
  if (!cams.is_object() || cams.empty()) rd.fail("cameras", "expected a non-empty object");
  for (const auto& [name, cam] : cams.items()) {
    if (const std::string problem = portable_name_problem(name); !problem.empty())
      rd.fail("cameras", "camera name " + problem);
    const std::string p = "cameras." + name;
    CameraCalib c;
    c.name = name;
    c.file = rd.relative_path(rd.member(cam, p, "file"), p + ".file");
    const long long w = rd.integer(rd.member(cam, p, "width"), p + ".width");
    const long long h = rd.integer(rd.member(cam, p, "height"), p + ".height");
    const std::string side = " (need 1.." + std::to_string(max_camera_side) + ")";
    if (w <= 0 || w > max_camera_side) rd.fail(p + ".width", std::to_string(w) + side);
    if (h <= 0 || h > max_camera_side) rd.fail(p + ".height", std::to_string(h) + side);
    if (w * h > max_camera_pixels)
      rd.fail(p, std::to_string(w) + "x" + std::to_string(h) + " = " + std::to_string(w * h) +
                     " pixels exceed the limit of " + std::to_string(max_camera_pixels));
    c.size = {static_cast<int>(w), static_cast<int>(h)};
    c.K = rd.matrix<3, 3>(rd.member(cam, p, "K"), p + ".K");
    if (const auto* m = rd.optional_member(cam, "model")) {
      c.model = rd.string(*m, p + ".model");
      if (!visit_by_name<CameraModels<double>>(c.model, []<class>() {}))
        rd.fail(p + ".model",
                "'" + c.model + "' is unknown (" + joined_names<CameraModels<double>>() + ")");
    }
    if (const auto* d = rd.optional_member(cam, "distortion")) {
      if (!d->is_array()) rd.fail(p + ".distortion", "expected a list of numbers");
      for (std::size_t i = 0; i < d->size(); ++i)
        c.distortion.push_back(rd.number((*d)[i], p + ".distortion[" + std::to_string(i) + "]"));
    }
    c.cam_from_lidar = rd.rigid(rd.member(cam, p, "T_cam_from_lidar"), p + ".T_cam_from_lidar");
    if (const auto* ts = rd.optional_member(cam, "timestamp_us"))
      c.timestamp_us = rd.integer(*ts, p + ".timestamp_us");
    c.ego_from_cam = rd.optional_rigid(cam, p, "T_ego_from_cam");
    c.global_from_ego_at_cam = rd.optional_rigid(cam, p, "T_global_from_ego_at_cam_time_derived");
    calib.cameras.push_back(std::move(c));
  }
  return calib;
}

// Reads `path` (a regular file of at most FileLimits::json bytes) and parses it.
inline FrameCalib read_calib_json(const std::string& path) {
  return parse_calib_json(read_file(path, FileLimits::json, "calibration file"), path);
}

}  // namespace mvp::io
