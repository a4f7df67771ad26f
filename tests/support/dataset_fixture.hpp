#pragma once
// Datasets in the layouts `mvp dataset` reads, made at test (or benchmark) time:
//
// make_sim_nuscenes: nuScenes v1.0 tables and files from the synthetic scene (mvp::sim), with
//   several scenes; in each, a static world (objects and walls in the global frame) and an ego
//   vehicle driving an arc (speed and yaw rate configurable), key frames at 2 Hz, LIDAR_TOP at
//   20 Hz (with timestamp jitter), six cameras at 12 Hz, each channel with its own phase, every
//   sensor record with its own ego pose; a radar channel whose records the runner must drop.
//   Each lidar sweep is ray-cast and each camera image rendered at its own timestamp from the
//   ego pose of that instant, so a wrong image or a missing motion compensation puts virtual
//   points off their objects. Detections: the exact masks of the rendered images as COCO RLE
//   JSON, one file per image (DET/<image path>.json). truth.json holds every object's box in the
//   global frame.
// make_real_nuscenes: the real nuScenes frame of data/ wrapped into v1.0 tables (one scene, one
//   sample, its key frames), with its derived masks as the detections.
// make_kitti: the four KITTI frames of data/ as training/{velodyne,calib,image_2}, detections
//   from their derived masks.
//
// Everything is a function of the config (tokens from SplitMix64). Sizes are kept small by
// default so that tests stay fast; the benchmark asks for the full 1600 x 900 rig.
#include <Eigen/Geometry>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "app/frame.hpp"
#include "mvp/core/random.hpp"
#include "mvp/io/calib.hpp"
#include "mvp/io/coco_rle.hpp"
#include "mvp/sim/camera_rig.hpp"
#include "mvp/sim/detections.hpp"
#include "mvp/sim/layout.hpp"
#include "mvp/sim/lidar.hpp"
#include "mvp/sim/object_classes.hpp"
#include "mvp/sim/render.hpp"

namespace mvp::test {

namespace fixture_detail {

namespace fs = std::filesystem;
using Json = nlohmann::ordered_json;

inline void write_text(const fs::path& p, const std::string& text) {
  fs::create_directories(p.parent_path());
  std::ofstream out(p, std::ios::binary);
  out << text;
  if (!out) throw std::runtime_error("cannot write " + p.string());
}

inline void write_floats(const fs::path& p, const float* data, std::size_t n) {
  fs::create_directories(p.parent_path());
  std::ofstream out(p, std::ios::binary);
  out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(n * sizeof(float)));
  if (!out) throw std::runtime_error("cannot write " + p.string());
}

// 32 hex digits from a deterministic stream.
class TokenMaker {
 public:
  explicit TokenMaker(std::uint64_t seed) : rng_(SplitMix64::stream(seed, 0, 99)) {}
  std::string next() {
    char buf[33];
    std::snprintf(buf, sizeof buf, "%016llx%016llx", static_cast<unsigned long long>(rng_.next()),
                  static_cast<unsigned long long>(rng_.next()));
    return buf;
  }

 private:
  SplitMix64 rng_;
};

// nuScenes' [w, x, y, z] of a rotation matrix (w >= 0).
inline Json quaternion(const Mat3d& r) {
  Eigen::Quaterniond q(r);
  q.normalize();
  if (q.w() < 0) q.coeffs() *= -1;
  return {q.w(), q.x(), q.y(), q.z()};
}

inline Json vec3(const Vec3d& v) {
  return {v.x(), v.y(), v.z()};
}

inline Json matrix3(const Mat3d& m) {
  Json rows = Json::array();
  for (int r = 0; r < 3; ++r) rows.push_back({m(r, 0), m(r, 1), m(r, 2)});
  return rows;
}

struct Tables {
  Json sensor = Json::array(), calibrated_sensor = Json::array(), scene = Json::array(),
       sample = Json::array(), sample_data = Json::array(), ego_pose = Json::array(),
       log = Json::array();

  void write(const fs::path& dir) const {
    write_text(dir / "sensor.json", sensor.dump(1));
    write_text(dir / "calibrated_sensor.json", calibrated_sensor.dump(1));
    write_text(dir / "scene.json", scene.dump(1));
    write_text(dir / "sample.json", sample.dump(1));
    write_text(dir / "sample_data.json", sample_data.dump(1));
    write_text(dir / "ego_pose.json", ego_pose.dump(1));
    write_text(dir / "log.json", log.dump(1));
  }
};

// One entry of a detections file: class by name or, with `by_id`, by index; compressed RLE.
inline Json detection_entry(const Detection& d, const std::string& class_name, bool by_id,
                            io::CocoRleScratch& scratch) {
  const io::CocoRle rle = io::coco_rle_encode(d.mask, scratch);
  Json e;
  if (by_id)
    e["category_id"] = d.class_id;
  else
    e["category"] = class_name;
  e["score"] = d.score;
  e["segmentation"] = {{"size", {rle.size.height, rle.size.width}},
                       {"counts", io::coco_rle_compress(rle.counts, "fixture")}};
  return e;
}

// A detections file of the synthetic scene: the class alternates between "category" (a name)
// and "category_id", as both spellings are accepted.
inline std::string detections_json(const std::vector<Detection>& dets,
                                   const std::vector<std::string>& class_names,
                                   io::CocoRleScratch& scratch) {
  Json list = Json::array();
  for (std::size_t i = 0; i < dets.size(); ++i)
    list.push_back(detection_entry(dets[i], class_names[static_cast<std::size_t>(dets[i].class_id)],
                                   i % 2 == 1, scratch));
  return list.dump();
}

// The derived masks of a data/ frame as a detections file per camera, classes by the dataset's
// names (mapped as `mvp generate` maps them), score 1 as generate gives derived masks.
inline std::vector<std::string> derived_detections_json(const std::filesystem::path& frame_dir,
                                                        std::size_t num_cameras,
                                                        io::CocoRleScratch& scratch) {
  const tools::Frame frame = tools::load_frame(frame_dir);
  const tools::DetectionSet set = tools::load_derived_masks(frame, ClassList(), 1.0f);
  std::vector<Json> lists(num_cameras, Json::array());
  for (std::size_t i = 0; i < set.detections.size(); ++i)
    lists.at(static_cast<std::size_t>(set.detections[i].camera))
        .push_back(detection_entry(set.detections[i], set.sources[i].class_name, false, scratch));
  std::vector<std::string> out;
  for (const Json& l : lists) out.push_back(l.dump());
  return out;
}

}  // namespace fixture_detail

struct SimNuScenesConfig {
  std::uint64_t seed = 0;
  int scenes = 2;
  int samples_per_scene = 2;       // key frames at 2 Hz
  int lead_sweeps = 9;             // lidar sweeps before the first key frame
  ImageSize image_size{640, 360};  // keeps the nuScenes fields of view
  int objects = 50;
  int lidar_columns = 542;  // 32 rings x columns rays (1084: the 34,688 of an HDL-32E)
  double speed = 15;        // m/s
  double yaw_rate = 0.3;    // rad/s
  std::string version = "v1.0-sim";
};

struct SimNuScenes {
  std::filesystem::path root, detections;
  std::string version;
  std::size_t lidar_sweeps = 0, key_frames = 0, images = 0, detections_written = 0;
};

// The ego pose of the fixture's drive: an arc in the global plane starting at `start`.
struct Drive {
  Vec3d start{600, 1600, 0};
  double heading = 0.4, speed = 15, yaw_rate = 0.3;
  Rigid3d global_from_ego(double t) const {
    const double th = heading + yaw_rate * t, r = speed / yaw_rate;
    const Vec3d p = start + Vec3d(r * (std::sin(th) - std::sin(heading)),
                                  -r * (std::cos(th) - std::cos(heading)), 0);
    return Rigid3d(Eigen::AngleAxisd(th, Vec3d::UnitZ()).toRotationMatrix(), p);
  }
};

inline SimNuScenes make_sim_nuscenes(const std::filesystem::path& root,
                                     const SimNuScenesConfig& cfg) {
  namespace fd = fixture_detail;
  using fd::Json;
  namespace fs = std::filesystem;
  SimNuScenes out;
  out.root = root;
  out.detections = root / "detections";
  out.version = cfg.version;
  fd::TokenMaker tokens(cfg.seed);
  fd::Tables t;

  sim::LidarConfig lidar_cfg;
  lidar_cfg.num_azimuth = cfg.lidar_columns;
  const Rigid3d ego_from_lidar = sim::ego_from_lidar<double>(lidar_cfg);
  const std::vector<sim::CameraSpec> rig = sim::nuscenes_like_rig();
  std::vector<std::string> class_names;
  for (const auto& c : sim::class_specs) class_names.emplace_back(c.name);

  // Sensors and their calibration (one per channel for all scenes).
  struct Channel {
    std::string name, modality, calib;
  };
  std::vector<Channel> channels = {{"LIDAR_TOP", "lidar", ""}};
  for (const auto& c : rig) channels.push_back({c.name, "camera", ""});
  channels.push_back({"RADAR_FRONT", "radar", ""});
  for (std::size_t k = 0; k < channels.size(); ++k) {
    const std::string sensor = tokens.next();
    channels[k].calib = tokens.next();
    t.sensor.push_back(
        {{"token", sensor}, {"channel", channels[k].name}, {"modality", channels[k].modality}});
    Json c = {{"token", channels[k].calib}, {"sensor_token", sensor}};
    if (channels[k].modality == "lidar") {
      c["translation"] = fd::vec3(ego_from_lidar.translation());
      c["rotation"] = fd::quaternion(ego_from_lidar.rotation());
      c["camera_intrinsic"] = Json::array();
    } else if (channels[k].modality == "camera") {
      const sim::CameraSpec& spec = rig[k - 1];
      const Rigid3d ego_from_cam = sim::ego_from_camera<double>(spec);
      c["translation"] = fd::vec3(ego_from_cam.translation());
      c["rotation"] = fd::quaternion(ego_from_cam.rotation());
      const auto pin = sim::pinhole_of<double>(spec, cfg.image_size);
      Mat3d K;
      K << pin.fx(), 0, pin.cx(), 0, pin.fy(), pin.cy(), 0, 0, 1;
      c["camera_intrinsic"] = fd::matrix3(K);
    } else {
      c["translation"] = {3.4, 0, 0.5};
      c["rotation"] = {1, 0, 0, 0};
      c["camera_intrinsic"] = Json::array();
    }
    t.calibrated_sensor.push_back(c);
  }

  Json truth_scenes = Json::array();
  io::CocoRleScratch scratch;
  std::vector<float> depth_ws;
  for (int s = 0; s < cfg.scenes; ++s) {
    const std::int64_t t0 = 1532402927000000LL + std::int64_t{s} * 60000000LL;
    const std::string scene_token = tokens.next(), log_token = tokens.next();
    const std::string log_name = "n00" + std::to_string(s) + "-2026-01-01-00-00-00+0000";
    Drive drive;
    drive.speed = cfg.speed;
    drive.yaw_rate = cfg.yaw_rate;
    drive.heading = 0.4 + 0.7 * s;
    drive.start = Vec3d(600 + 300 * s, 1600 - 200 * s, 0);

    // Lidar times: 20 Hz with a deterministic jitter of up to 0.3 ms.
    const int n_lidar = cfg.lead_sweeps + (cfg.samples_per_scene - 1) * 10 + 1;
    std::vector<std::int64_t> lidar_t(static_cast<std::size_t>(n_lidar));
    for (int k = 0; k < n_lidar; ++k)
      lidar_t[static_cast<std::size_t>(k)] = t0 + 50000LL * k + ((k * 37) % 7 - 3) * 100;
    const auto seconds = [&](std::int64_t us) { return double(us - t0) * 1e-6; };
    // The world: a layout drawn around the ego at the middle of the scene, fixed in the global
    // frame.
    const double t_mid = seconds(lidar_t[static_cast<std::size_t>(n_lidar / 2)]);
    sim::LayoutConfig layout_cfg;
    layout_cfg.num_objects = cfg.objects;
    const sim::Layout<double> layout_ego = sim::make_layout(
        layout_cfg, cfg.seed * 1000 + static_cast<std::uint64_t>(s), lidar_cfg.position_ego);
    const Rigid3d global_from_mid = drive.global_from_ego(t_mid);
    std::vector<sim::OrientedBox<double>> objects_global, walls_global;
    std::vector<int> object_class;
    std::vector<double> reflectivity;
    Json truth_objects = Json::array();
    for (const auto& o : layout_ego.objects) {
      objects_global.push_back(sim::transform_box(global_from_mid, o.box));
      object_class.push_back(o.class_id);
      reflectivity.push_back(sim::class_specs[static_cast<std::size_t>(o.class_id)].reflectivity);
      const auto& b = objects_global.back();
      truth_objects.push_back({{"class_id", o.class_id},
                               {"centre", fd::vec3(b.centre)},
                               {"length", b.length},
                               {"width", b.width},
                               {"height", b.height},
                               {"yaw", b.yaw}});
    }
    for (const auto& w : layout_ego.walls)
      walls_global.push_back(sim::transform_box(global_from_mid, w));
    reflectivity.resize(objects_global.size() + walls_global.size(), sim::wall_reflectivity);
    const auto solids_at = [&](std::int64_t us) {
      const Rigid3d ego_from_global = drive.global_from_ego(seconds(us)).inverse();
      std::vector<sim::OrientedBox<float>> solids;
      for (const auto& b : objects_global)
        solids.push_back(sim::transform_box(ego_from_global, b).cast<float>());
      for (const auto& b : walls_global)
        solids.push_back(sim::transform_box(ego_from_global, b).cast<float>());
      return solids;
    };

    // Samples at the key lidar sweeps.
    std::vector<std::string> sample_tokens;
    std::vector<std::int64_t> sample_t;
    for (int k = 0; k < cfg.samples_per_scene; ++k) {
      sample_tokens.push_back(tokens.next());
      sample_t.push_back(lidar_t[static_cast<std::size_t>(cfg.lead_sweeps + 10 * k)]);
    }
    for (int k = 0; k < cfg.samples_per_scene; ++k)
      t.sample.push_back(
          {{"token", sample_tokens[static_cast<std::size_t>(k)]},
           {"timestamp", sample_t[static_cast<std::size_t>(k)]},
           {"prev", k ? sample_tokens[static_cast<std::size_t>(k - 1)] : ""},
           {"next",
            k + 1 < cfg.samples_per_scene ? sample_tokens[static_cast<std::size_t>(k + 1)] : ""},
           {"scene_token", scene_token}});
    // The sample a non-key record belongs to: the next key frame (the last one at the end).
    const auto sample_of = [&](std::int64_t us) {
      for (std::size_t k = 0; k < sample_t.size(); ++k)
        if (us <= sample_t[k]) return sample_tokens[k];
      return sample_tokens.back();
    };
    t.scene.push_back({{"token", scene_token},
                       {"log_token", log_token},
                       {"nbr_samples", cfg.samples_per_scene},
                       {"first_sample_token", sample_tokens.front()},
                       {"last_sample_token", sample_tokens.back()},
                       {"name", "scene-" + std::to_string(1000 + s)},
                       {"description", "synthetic drive"}});
    t.log.push_back({{"token", log_token},
                     {"logfile", log_name},
                     {"vehicle", "sim"},
                     {"date_captured", "2026-01-01"},
                     {"location", "synthetic"}});
    truth_scenes.push_back(
        {{"name", "scene-" + std::to_string(1000 + s)}, {"objects", truth_objects}});

    // A sample_data record with its own ego pose.
    const auto add_record = [&](const Channel& ch, std::int64_t us, const std::string& token,
                                const std::string& prev, const std::string& next, bool key,
                                const std::string& sample, const std::string& filename, int w,
                                int h) {
      const std::string pose = tokens.next();
      const Rigid3d g = drive.global_from_ego(seconds(us));
      t.ego_pose.push_back({{"token", pose},
                            {"timestamp", us},
                            {"rotation", fd::quaternion(g.rotation())},
                            {"translation", fd::vec3(g.translation())}});
      t.sample_data.push_back({{"token", token},
                               {"sample_token", sample},
                               {"ego_pose_token", pose},
                               {"calibrated_sensor_token", ch.calib},
                               {"timestamp", us},
                               {"fileformat", ch.modality == "camera" ? "jpg" : "pcd"},
                               {"is_key_frame", key},
                               {"height", h},
                               {"width", w},
                               {"filename", filename},
                               {"prev", prev},
                               {"next", next}});
    };
    const auto file_name = [&](const std::string& channel, bool key, std::int64_t us,
                               const char* ext) {
      return std::string(key ? "samples/" : "sweeps/") + channel + "/" + log_name + "__" + channel +
             "__" + std::to_string(us) + ext;
    };

    // Lidar.
    std::vector<std::string> lidar_tokens(static_cast<std::size_t>(n_lidar));
    for (auto& tk : lidar_tokens) tk = tokens.next();
    for (int k = 0; k < n_lidar; ++k) {
      const auto ku = static_cast<std::size_t>(k);
      const bool key = k >= cfg.lead_sweeps && (k - cfg.lead_sweeps) % 10 == 0;
      const std::string file = file_name("LIDAR_TOP", key, lidar_t[ku], ".pcd.bin");
      const std::string sample =
          key ? sample_tokens[static_cast<std::size_t>((k - cfg.lead_sweeps) / 10)]
              : sample_of(lidar_t[ku]);
      add_record(channels[0], lidar_t[ku], lidar_tokens[ku], k ? lidar_tokens[ku - 1] : "",
                 k + 1 < n_lidar ? lidar_tokens[ku + 1] : "", key, sample, file, 0, 0);
      const auto solids = solids_at(lidar_t[ku]);
      const sim::SensorRays<float> rays(solids, ego_from_lidar.cast<float>());
      const sim::LidarScan scan = sim::scan_lidar(
          rays, lidar_cfg, reflectivity, cfg.seed * 7919 + static_cast<std::uint64_t>(k + 100 * s));
      fd::write_floats(root / file, scan.points.data(), scan.points.size());
      out.lidar_sweeps++;
      out.key_frames += key;
    }

    // Cameras at 12 Hz, each channel with its own phase, covering the lidar span.
    const std::int64_t first = lidar_t.front() - 60000, last = lidar_t.back() + 45000;
    for (std::size_t c = 0; c < rig.size(); ++c) {
      const Channel& ch = channels[c + 1];
      std::vector<std::int64_t> times;
      for (std::int64_t us = first + 3000 + 7000 * static_cast<std::int64_t>(c); us <= last;
           us += 83333)
        times.push_back(us);
      // Key frames: per sample, the image nearest the sample time.
      std::vector<int> key_of(times.size(), -1);
      for (std::size_t k = 0; k < sample_t.size(); ++k) {
        std::size_t best = 0;
        for (std::size_t j = 1; j < times.size(); ++j)
          if (std::llabs(times[j] - sample_t[k]) < std::llabs(times[best] - sample_t[k])) best = j;
        key_of[best] = static_cast<int>(k);
      }
      std::vector<std::string> cam_tokens(times.size());
      for (auto& tk : cam_tokens) tk = tokens.next();
      const sim::CameraSpec& spec = rig[c];
      const auto camera =
          sim::make_camera<float>(spec, cfg.image_size, ego_from_lidar.cast<float>());
      for (std::size_t j = 0; j < times.size(); ++j) {
        const bool key = key_of[j] >= 0;
        const std::string file = file_name(ch.name, key, times[j], ".jpg");
        add_record(ch, times[j], cam_tokens[j], j ? cam_tokens[j - 1] : "",
                   j + 1 < times.size() ? cam_tokens[j + 1] : "", key,
                   key ? sample_tokens[static_cast<std::size_t>(key_of[j])] : sample_of(times[j]),
                   file, cfg.image_size.width, cfg.image_size.height);
        const auto solids = solids_at(times[j]);
        const sim::SensorRays<float> rays(solids, sim::ego_from_camera<float>(spec));
        sim::CameraImages images;
        sim::render_camera(camera, rays, objects_global.size(), images, depth_ws);
        std::vector<Detection> dets;
        std::vector<sim::DetectionTruth> truth;
        sim::detect_objects(images.labels, 0, object_class, sim::DetectionConfig{}, cfg.seed, dets,
                            truth);
        fd::write_text(out.detections / (file + ".json"),
                       fd::detections_json(dets, class_names, scratch));
        out.images++;
        out.detections_written += dets.size();
      }
    }
    // Radar: a few records the runner must drop (their files do not exist).
    std::string prev;
    for (int k = 0; k < 5; ++k) {
      const std::string tk = tokens.next();
      const std::int64_t us = lidar_t.front() + 77000LL * k;
      add_record(channels.back(), us, tk, prev, "", false, sample_of(us),
                 file_name("RADAR_FRONT", false, us, ".pcd"), 0, 0);
      prev = tk;
    }
  }
  t.write(root / cfg.version);
  fd::write_text(root / "truth.json",
                 Json({{"frame", "global"}, {"scenes", truth_scenes}}).dump(1));
  return out;
}

// The real nuScenes frame of data/ as a v1.0 dataset: ROOT/v1.0-mini tables, the lidar file
// under its original name, detections from its derived masks (DET/samples/CAM_X/<name>.json,
// classes by name, score 1 as `mvp generate` gives derived masks).
inline void make_real_nuscenes(const std::filesystem::path& root,
                               const std::filesystem::path& frame_dir,
                               const std::filesystem::path& detections) {
  namespace fd = fixture_detail;
  using fd::Json;
  namespace fs = std::filesystem;
  const Json calib = Json::parse(std::ifstream(frame_dir / "calib.json"));
  const io::FrameCalib fc = io::read_calib_json((frame_dir / "calib.json").string());
  fd::TokenMaker tokens(4242);
  fd::Tables t;
  const std::string sample = calib.at("sample_token"), scene = tokens.next(), log = tokens.next();
  const std::int64_t t_lidar = *fc.lidar.timestamp_us;
  t.scene.push_back({{"token", scene},
                     {"log_token", log},
                     {"nbr_samples", 1},
                     {"first_sample_token", sample},
                     {"last_sample_token", sample},
                     {"name", "scene-0061"},
                     {"description", "data/ frame"}});
  t.log.push_back({{"token", log}, {"logfile", "n015-2018-07-24-11-22-45+0800"}});
  t.sample.push_back({{"token", sample},
                      {"timestamp", t_lidar},
                      {"prev", ""},
                      {"next", ""},
                      {"scene_token", scene}});
  const auto add = [&](const std::string& channel, const std::string& modality,
                       const std::string& sd_token, const Rigid3d& ego_from_sensor,
                       const Rigid3d& global_from_ego, std::int64_t us, const std::string& file,
                       const Mat3d* K, int w, int h) {
    const std::string sensor = tokens.next(), cs = tokens.next(), pose = tokens.next();
    t.sensor.push_back({{"token", sensor}, {"channel", channel}, {"modality", modality}});
    t.calibrated_sensor.push_back({{"token", cs},
                                   {"sensor_token", sensor},
                                   {"translation", fd::vec3(ego_from_sensor.translation())},
                                   {"rotation", fd::quaternion(ego_from_sensor.rotation())},
                                   {"camera_intrinsic", K ? fd::matrix3(*K) : Json::array()}});
    t.ego_pose.push_back({{"token", pose},
                          {"timestamp", us},
                          {"rotation", fd::quaternion(global_from_ego.rotation())},
                          {"translation", fd::vec3(global_from_ego.translation())}});
    t.sample_data.push_back({{"token", sd_token},
                             {"sample_token", sample},
                             {"ego_pose_token", pose},
                             {"calibrated_sensor_token", cs},
                             {"timestamp", us},
                             {"fileformat", K ? "jpg" : "pcd"},
                             {"is_key_frame", true},
                             {"height", h},
                             {"width", w},
                             {"filename", file},
                             {"prev", ""},
                             {"next", ""}});
  };
  const std::string lidar_file =
      "samples/LIDAR_TOP/" + calib["lidar"]["original_name"].get<std::string>();
  add("LIDAR_TOP", "lidar", tokens.next(), *fc.lidar.ego_from_lidar, *fc.lidar.global_from_ego,
      t_lidar, lidar_file, nullptr, 0, 0);
  fs::create_directories((root / lidar_file).parent_path());
  fs::copy_file(frame_dir / fc.lidar.file, root / lidar_file, fs::copy_options::overwrite_existing);

  // Detections from the derived masks, per camera, in the loader's order.
  io::CocoRleScratch scratch;
  const std::vector<std::string> dets =
      fd::derived_detections_json(frame_dir, fc.cameras.size(), scratch);
  for (std::size_t c = 0; c < fc.cameras.size(); ++c) {
    const io::CameraCalib& cam = fc.cameras[c];
    const std::string file = "samples/" + cam.name + "/" +
                             calib["cameras"][cam.name]["original_name"].get<std::string>();
    add(cam.name, "camera", calib["cameras"][cam.name]["sample_data_token"], *cam.ego_from_cam,
        *cam.global_from_ego_at_cam, *cam.timestamp_us, file, &cam.K, cam.size.width,
        cam.size.height);
    fd::write_text(detections / (file + ".json"), dets[c]);
  }
  t.write(root / "v1.0-mini");
}

// The KITTI frames of data/ as ROOT/training/{velodyne,calib,image_2}/<id>, with detections
// DET/image_2/<id>.png.json from the derived masks. Frame 000008 has no original KITTI
// calib.txt in data/; its file is written from calib.json's original P2, R0_rect and
// Tr_velo_to_cam.
inline void make_kitti(const std::filesystem::path& training,
                       const std::filesystem::path& data_kitti,
                       const std::filesystem::path& detections) {
  namespace fd = fixture_detail;
  using fd::Json;
  namespace fs = std::filesystem;
  io::CocoRleScratch scratch;
  for (const char* id : {"000000", "000001", "000002", "000008"}) {
    const fs::path frame_dir = data_kitti / id;
    fs::create_directories(training / "velodyne");
    fs::create_directories(training / "calib");
    fs::create_directories(training / "image_2");
    fs::copy_file(frame_dir / "lidar.bin", training / "velodyne" / (std::string(id) + ".bin"),
                  fs::copy_options::overwrite_existing);
    fs::copy_file(frame_dir / "image_2.png", training / "image_2" / (std::string(id) + ".png"),
                  fs::copy_options::overwrite_existing);
    const fs::path calib_txt = training / "calib" / (std::string(id) + ".txt");
    if (fs::exists(frame_dir / "orig" / "calib.txt")) {
      fs::copy_file(frame_dir / "orig" / "calib.txt", calib_txt,
                    fs::copy_options::overwrite_existing);
    } else {
      const Json k = Json::parse(std::ifstream(frame_dir / "calib.json")).at("kitti");
      std::string text;
      for (const char* key : {"P2", "R0_rect", "Tr_velo_to_cam"}) {
        text += std::string(key) + ":";
        for (const auto& row : k.at(key))
          for (const auto& v : row) {
            char buf[40];
            std::snprintf(buf, sizeof buf, " %.17g", v.get<double>());
            text += buf;
          }
        text += "\n";
      }
      fd::write_text(calib_txt, text);
    }
    fd::write_text(detections / "image_2" / (std::string(id) + ".png.json"),
                   fd::derived_detections_json(frame_dir, 1, scratch)[0]);
  }
}

}  // namespace mvp::test
