#include "dataset/source.hpp"

#include <algorithm>
#include <system_error>

#include "mvp/core/error.hpp"
#include "mvp/io/kitti_calib.hpp"
#include "mvp/io/nuscenes_sweeps.hpp"
#include "mvp/io/nuscenes_tables.hpp"

namespace mvp::tools {

namespace fs = std::filesystem;
namespace nu = io::nuscenes;

void check_relative_path(const std::string& path, const std::string& what) {
  if (path.empty()) detail::fail(what, ": empty file name");
  if (path.front() == '/') detail::fail(what, ": '", path, "' is absolute (must be relative)");
  for (const char c : path)
    if (c == '\\' || static_cast<unsigned char>(c) < 0x20)
      detail::fail(what, ": '", path, "' has a backslash or a control character");
  std::size_t begin = 0;
  while (begin <= path.size()) {
    std::size_t end = path.find('/', begin);
    if (end == std::string::npos) end = path.size();
    const std::string_view part = std::string_view(path).substr(begin, end - begin);
    if (part.empty() || part == "." || part == "..")
      detail::fail(what, ": '", path, "' has an empty, '.' or '..' component");
    begin = end + 1;
  }
}

namespace {

// "samples/LIDAR_TOP/x.pcd.bin" -> "samples/LIDAR_TOP_VIRTUAL/x.pcd.bin.pkl.npy" (the
// reference's tokens[-2] + "_VIRTUAL", tokens[-1] + ".pkl.npy"), or the npy set's directory.
std::string virtual_output(const std::string& lidar, const std::string& suffix,
                           OutputFormat format) {
  const std::size_t slash = lidar.rfind('/');
  const std::string dir = slash == std::string::npos ? std::string() : lidar.substr(0, slash);
  const std::string name = slash == std::string::npos ? lidar : lidar.substr(slash + 1);
  std::string out = dir.empty() ? "VIRTUAL" : dir + suffix;
  out += '/';
  out += name;
  if (format == OutputFormat::pkl) out += ".pkl.npy";
  return out;
}

class NuScenesSource final : public SweepSource {
 public:
  explicit NuScenesSource(const NuScenesSourceOptions& o) : options_(o) {
    if (!fs::is_directory(o.root))
      detail::fail("--root: '", o.root.string(), "' is not a directory");
    nu::TableFilter filter;
    filter.scenes = o.scenes;
    tables_ = nu::read_tables(o.root / o.version, filter);
    nu::SweepPlanOptions po;
    po.sweeps = o.sweeps;
    plan_ = nu::plan_sweeps(tables_, po);
    for (std::size_t i = 0; i < plan_.sweeps.size(); ++i)
      check_relative_path(lidar(i), "sample_data " + token(i) + " filename");
  }

  std::string dataset() const override { return "nuscenes"; }
  std::size_t size() const override { return plan_.sweeps.size(); }
  std::string token(std::size_t i) const override {
    return tables_.sample_data[plan_.sweeps[i].lidar].token.str();
  }
  std::string lidar(std::size_t i) const override {
    return std::string(tables_.filename(tables_.sample_data[plan_.sweeps[i].lidar]));
  }
  std::string output(std::size_t i, OutputFormat format) const override {
    return virtual_output(lidar(i), "_VIRTUAL", format);
  }

  SweepJob job(std::size_t i) const override {
    const nu::PlannedSweep& p = plan_.sweeps[i];
    SweepJob j;
    j.token = token(i);
    j.lidar = lidar(i);
    j.lidar_file = options_.root / j.lidar;
    j.lidar_fields = 5;  // x y z intensity ring
    j.key_frame = p.key_frame;
    for (std::size_t c = 0; c < p.cameras.size(); ++c) {
      const std::uint32_t image = p.cameras[c];
      if (image == nu::none) {
        j.missing_cameras++;
        continue;
      }
      const nu::SampleData& sd = tables_.sample_data[image];
      const std::string where = "sample_data " + sd.token.str();
      SweepCamera cam;
      cam.name = tables_.sensor_of(sd).channel;
      cam.image = std::string(tables_.filename(sd));
      check_relative_path(cam.image, where + " filename");
      cam.detections = options_.detections / (cam.image + ".json");
      if (sd.width == 0 || sd.height == 0)
        detail::fail(where, " (", cam.image, "): image size ", sd.width, "x", sd.height,
                     " (width and height must be set for a camera)");
      cam.size = {sd.width, sd.height};
      const auto& K = tables_.calibration_of(sd).intrinsic;
      if (!K)
        detail::fail(where, " (", cam.name, "): calibrated_sensor ",
                     tables_.calibration_of(sd).token.str(), " has no camera_intrinsic");
      cam.K = *K;
      cam.cam_from_lidar = nu::cam_from_lidar(tables_, p.lidar, image);
      j.cameras.push_back(std::move(cam));
    }
    return j;
  }

  nlohmann::ordered_json summary() const override {
    std::size_t key_frames = 0;
    for (const auto& p : plan_.sweeps) key_frames += p.key_frame;
    return {{"version", options_.version},
            {"scenes", options_.scenes.empty() ? tables_.scenes.size() : options_.scenes.size()},
            {"samples", plan_.samples},
            {"samples_without_lidar", plan_.samples_without_lidar},
            {"sweeps", plan_.sweeps.size()},
            {"key_frames", key_frames},
            {"missing_camera_images", plan_.missing_cameras},
            {"sample_data_read", tables_.stats.sample_data_read},
            {"sample_data_kept", tables_.stats.sample_data_kept},
            {"ego_poses_read", tables_.stats.ego_poses_read},
            {"ego_poses_kept", tables_.stats.ego_poses_kept}};
  }

 private:
  NuScenesSourceOptions options_;
  nu::Tables tables_;
  nu::SweepPlan plan_;
};

class KittiSource final : public SweepSource {
 public:
  explicit KittiSource(const KittiSourceOptions& o) : options_(o) {
    const fs::path velodyne = o.root / "velodyne";
    if (!fs::is_directory(velodyne))
      detail::fail("--root: '", o.root.string(),
                   "' has no velodyne/ directory (expected KITTI's training/ or testing/)");
    std::error_code ec;
    for (const auto& e : fs::directory_iterator(velodyne, ec)) {
      const fs::path p = e.path();
      if (p.extension() != ".bin" || p.filename().string().front() == '.') continue;
      const std::string id = p.stem().string();
      check_relative_path(id, "velodyne/" + p.filename().string());
      ids_.push_back(id);
    }
    if (ec) detail::fail(velodyne.string(), ": cannot list (", ec.message(), ")");
    std::sort(ids_.begin(), ids_.end());
  }

  std::string dataset() const override { return "kitti"; }
  std::size_t size() const override { return ids_.size(); }
  std::string token(std::size_t i) const override { return ids_[i]; }
  std::string lidar(std::size_t i) const override { return "velodyne/" + ids_[i] + ".bin"; }
  std::string output(std::size_t i, OutputFormat format) const override {
    return virtual_output(lidar(i), "_virtual", format);
  }

  SweepJob job(std::size_t i) const override {
    SweepJob j;
    j.token = ids_[i];
    j.lidar = lidar(i);
    j.lidar_file = options_.root / j.lidar;
    j.lidar_fields = 4;  // x y z reflectance
    const io::KittiCalib calib = io::read_kitti_calib(options_.root / "calib" / (ids_[i] + ".txt"));
    SweepCamera cam;
    cam.name = "image_2";
    cam.image = "image_2/" + ids_[i] + ".png";
    cam.detections = options_.detections / (cam.image + ".json");
    cam.image_file = options_.root / cam.image;
    cam.K = calib.K;
    cam.cam_from_lidar = calib.cam_from_velo;
    j.cameras.push_back(std::move(cam));
    return j;
  }

  nlohmann::ordered_json summary() const override {
    return {{"sweeps", ids_.size()}, {"key_frames", ids_.size()}};
  }

 private:
  KittiSourceOptions options_;
  std::vector<std::string> ids_;
};

}  // namespace

std::unique_ptr<SweepSource> make_nuscenes_source(const NuScenesSourceOptions& options) {
  return std::make_unique<NuScenesSource>(options);
}

std::unique_ptr<SweepSource> make_kitti_source(const KittiSourceOptions& options) {
  return std::make_unique<KittiSource>(options);
}

}  // namespace mvp::tools
