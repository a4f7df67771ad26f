#pragma once
// What the dataset runner processes, independent of the dataset: a list of sweeps sorted by
// token (the order shards split), and for each, on demand, everything needed to process it
// (the lidar file, and per camera its intrinsics, motion-compensated cam_from_lidar, image size
// and detections file). Sources: nuScenes as it lies on disk (ROOT/VERSION tables) and KITTI
// object (ROOT/training with velodyne/, calib/, image_2/).
//
// The per-sweep details are built when a worker asks for them (job()), not kept for the whole
// dataset: a 10-sweep nuScenes train+val plan is 330,000 sweeps, and six cameras each would
// cost hundreds of megabytes. job() is const and thread-safe; a bad record of one sweep (a
// camera without intrinsics, an unreadable KITTI calibration) throws there and fails that sweep
// only.
#include <cstdint>
#include <filesystem>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "mvp/camera/rigid.hpp"
#include "mvp/core/types.hpp"

namespace mvp::tools {

enum class OutputFormat { pkl, npy };  // the reference's *.pkl.npy, or generate's .npy set

struct SweepCamera {
  std::string name;                  // channel ("CAM_FRONT") or "image_2"
  std::string image;                 // image path relative to the root (for messages)
  std::filesystem::path detections;  // DET/<image>.json
  ImageSize size;                    // {0, 0}: read from `image_file` when needed (KITTI)
  std::filesystem::path image_file;  // for a size not known from the tables
  Mat3d K = Mat3d::Identity();
  Rigid3d cam_from_lidar;
};

struct SweepJob {
  std::string token;
  std::string lidar;  // relative to the root, as the dataset names it
  std::filesystem::path lidar_file;
  std::size_t lidar_fields = 4;
  bool key_frame = true;
  std::vector<SweepCamera> cameras;
  std::size_t missing_cameras = 0;  // cameras the dataset has no image of for this sweep
};

class SweepSource {
 public:
  virtual ~SweepSource() = default;
  virtual std::string dataset() const = 0;  // "nuscenes", "kitti"
  // Sweeps, sorted by token.
  virtual std::size_t size() const = 0;
  virtual std::string token(std::size_t i) const = 0;
  // The lidar file relative to the root, and the output relative to OUT: the reference's
  // <dir>_VIRTUAL/<file>.pkl.npy (KITTI: velodyne_virtual/<id>.bin.pkl.npy), or for the npy
  // format a directory <dir>_VIRTUAL/<file>/.
  virtual std::string lidar(std::size_t i) const = 0;
  virtual std::string output(std::size_t i, OutputFormat format) const = 0;
  virtual SweepJob job(std::size_t i) const = 0;
  // What the plan holds (records read and kept, sweeps, key frames), for reports.
  virtual nlohmann::ordered_json summary() const = 0;
};

struct NuScenesSourceOptions {
  std::filesystem::path root;  // holds VERSION/, samples/, sweeps/
  std::string version = "v1.0-trainval";
  std::filesystem::path detections;  // mirrors the image tree
  int sweeps = 10;
  std::vector<std::string> scenes;  // names; empty: all
};

struct KittiSourceOptions {
  std::filesystem::path root;        // ROOT/training: velodyne/, calib/, image_2/
  std::filesystem::path detections;  // DET/image_2/<id>.png.json
};

std::unique_ptr<SweepSource> make_nuscenes_source(const NuScenesSourceOptions& options);
std::unique_ptr<SweepSource> make_kitti_source(const KittiSourceOptions& options);

// A dataset's relative file name checked before it is joined to a directory: non-empty,
// relative, no "." or ".." component, no empty component, no backslash or control character.
// Throws mvp::Error naming `what` otherwise.
void check_relative_path(const std::string& path, const std::string& what);

}  // namespace mvp::tools
