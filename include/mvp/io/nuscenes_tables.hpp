#pragma once
// The nuScenes v1.0 tables a virtual-point run needs, read without the devkit: sensor,
// calibrated_sensor, scene, sample, sample_data and ego_pose from ROOT/VERSION/*.json (schema:
// github.com/nutonomy/nuscenes-devkit docs/schema_nuscenes.md). The big tables (v1.0-trainval's
// sample_data.json and ego_pose.json hold about 2.6 million records each) are streamed
// (json_records.hpp) and only what a run uses is kept, compactly:
//   * sample_data of the kept modalities (default lidar and camera; radar is dropped) in the
//     selected scenes (default all), with tokens as 128-bit numbers and file names in one
//     arena;
//   * the ego poses those records point to (7 numbers each), nothing else of ego_pose.json.
// What is kept and dropped is counted (TableStats) so that a run can report it.
//
// Conventions: a token is 32 lowercase hexadecimal digits ("" = none, for prev/next at a
// scene's ends); rotations are unit quaternions [w, x, y, z] (camera/quaternion.hpp), so a
// calibrated_sensor is ego_from_sensor and an ego_pose is global_from_ego; timestamps are
// microseconds; camera_intrinsic is the 3x3 K (row-major). A sample's key frame of a channel is
// the sample_data with that sample_token, is_key_frame true and that channel (the devkit's
// sample['data'][channel]).
//
// Errors (a missing table, a malformed record, a token that is not 32 hex digits, a quaternion
// that is not of unit norm, a sample_data whose sample, calibrated sensor, ego pose or prev is
// not in the tables, an unknown scene name) throw mvp::Error naming the file, the record and the
// field. Needs nlohmann_json (mvp::io).
#include <algorithm>
#include <array>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "mvp/camera/quaternion.hpp"
#include "mvp/camera/rigid.hpp"
#include "mvp/core/error.hpp"
#include "mvp/core/types.hpp"
#include "mvp/io/json_records.hpp"

namespace mvp::io::nuscenes {

// A record identifier: 32 hexadecimal digits as two 64-bit halves; `set` is false for "".
struct Token {
  std::uint64_t hi = 0, lo = 0;
  bool set = false;

  // 32 lowercase hexadecimal digits; nullopt for anything else (including "").
  static std::optional<Token> from_hex(std::string_view s) {
    if (s.size() != 32) return std::nullopt;
    Token t;
    for (std::size_t i = 0; i < 32; ++i) {
      const char c = s[i];
      int v = -1;
      if (c >= '0' && c <= '9') v = c - '0';
      if (c >= 'a' && c <= 'f') v = c - 'a' + 10;
      if (v < 0) return std::nullopt;
      std::uint64_t& half = i < 16 ? t.hi : t.lo;
      half = (half << 4) | static_cast<std::uint64_t>(v);
    }
    t.set = true;
    return t;
  }

  // Parses field `key` of record `r`; "" gives an unset token when `allow_empty`.
  static Token parse(const JsonRecord& r, std::string_view key, bool allow_empty = false) {
    const std::string& s = r.string(key);
    if (s.empty()) {
      if (!allow_empty) r.fail(key, "empty token");
      return Token();
    }
    const auto t = from_hex(s);
    if (!t) r.fail(key, "'", s, "' is not a token (32 lowercase hexadecimal digits)");
    return *t;
  }

  std::string str() const {
    if (!set) return {};
    static constexpr char digits[] = "0123456789abcdef";
    std::string s(32, '0');
    for (int i = 0; i < 16; ++i) {
      s[static_cast<std::size_t>(15 - i)] = digits[(hi >> (4 * i)) & 15];
      s[static_cast<std::size_t>(31 - i)] = digits[(lo >> (4 * i)) & 15];
    }
    return s;
  }

  // Numeric order = the order of the token strings.
  friend auto operator<=>(const Token&, const Token&) = default;
  friend bool operator==(const Token&, const Token&) = default;
};

inline constexpr std::uint32_t none = 0xFFFFFFFFu;

struct Sensor {
  Token token;
  std::string channel;   // "LIDAR_TOP", "CAM_FRONT", ...
  std::string modality;  // "lidar", "camera", "radar"
};

struct CalibratedSensor {
  Token token;
  std::uint32_t sensor = none;  // index into Tables::sensors
  Rigid3d ego_from_sensor;
  std::optional<Mat3d> intrinsic;  // cameras: K
};

struct Scene {
  Token token;
  std::string name;  // "scene-0061"
};

struct Sample {
  Token token;
  std::uint32_t scene = none;  // index into Tables::scenes
  std::int64_t timestamp_us = 0;
};

struct SampleData {
  Token token;
  std::int64_t timestamp_us = 0;
  std::uint32_t sample = none;             // index into Tables::samples
  std::uint32_t calibrated_sensor = none;  // index into Tables::calibrated_sensors
  std::uint32_t ego_pose = none;           // index into Tables::ego_poses
  std::uint32_t prev = none;               // index into Tables::sample_data, none at the start
  std::uint32_t filename_offset = 0;       // into Tables::filenames
  std::uint16_t filename_size = 0;
  std::uint16_t width = 0, height = 0;  // image size; 0 for lidar
  bool key_frame = false;
};

struct EgoPose {
  Token token;
  std::int64_t timestamp_us = 0;
  std::array<double, 4> rotation{};  // w x y z, of unit norm (checked)
  Vec3d translation = Vec3d::Zero();
  Rigid3d global_from_ego() const {
    return rigid_from_quaternion(rotation[0], rotation[1], rotation[2], rotation[3], translation,
                                 "ego_pose");
  }
};

// What a load keeps.
struct TableFilter {
  std::vector<std::string> scenes;                            // names; empty: all scenes
  std::vector<std::string> modalities = {"lidar", "camera"};  // sample_data kept
};

struct TableStats {
  std::size_t sample_data_read = 0, sample_data_kept = 0;
  std::size_t ego_poses_read = 0, ego_poses_kept = 0;
};

class Tables {
 public:
  std::filesystem::path dir;  // ROOT/VERSION
  std::vector<Sensor> sensors;
  std::vector<CalibratedSensor> calibrated_sensors;
  std::vector<Scene> scenes;            // all scenes of the table
  std::vector<Sample> samples;          // of the selected scenes
  std::vector<SampleData> sample_data;  // kept records, in file order
  std::vector<EgoPose> ego_poses;       // those the kept sample_data use
  std::string filenames;                // arena of sample_data file names
  TableStats stats;

  std::string_view filename(const SampleData& sd) const {
    return std::string_view(filenames).substr(sd.filename_offset, sd.filename_size);
  }
  const Sensor& sensor_of(const SampleData& sd) const {
    return sensors[calibrated_sensors[sd.calibrated_sensor].sensor];
  }
  const CalibratedSensor& calibration_of(const SampleData& sd) const {
    return calibrated_sensors[sd.calibrated_sensor];
  }
  const EgoPose& ego_pose_of(const SampleData& sd) const { return ego_poses[sd.ego_pose]; }

  // Index of a sensor by channel name, or none.
  std::uint32_t sensor_index(std::string_view channel) const {
    for (std::size_t i = 0; i < sensors.size(); ++i)
      if (sensors[i].channel == channel) return static_cast<std::uint32_t>(i);
    return none;
  }
  // Index of a sample_data record by token, or none.
  std::uint32_t find_sample_data(const Token& t) const { return lookup(sample_data_index_, t); }
  // The key frame of `sensor` in sample `sample` (sample['data'][channel]), or none.
  std::uint32_t key_frame(std::uint32_t sample, std::uint32_t sensor) const {
    const auto it = std::lower_bound(key_frames_.begin(), key_frames_.end(),
                                     KeyFrame{sample, sensor, 0}, KeyFrame::less);
    if (it == key_frames_.end() || it->sample != sample || it->sensor != sensor) return none;
    return it->sample_data;
  }

  // Builds the lookups and resolves prev links (called by read_tables).
  void index(const std::vector<Token>& prev_tokens, const std::string& source) {
    sample_data_index_ = sorted_index(sample_data, [](const SampleData& s) { return s.token; });
    for (std::size_t i = 0; i < sample_data.size(); ++i) {
      if (!prev_tokens[i].set) continue;
      const std::uint32_t p = find_sample_data(prev_tokens[i]);
      if (p == none)
        mvp::detail::fail(source, ": sample_data ", sample_data[i].token.str(), ": prev ",
                          prev_tokens[i].str(), " is not a kept sample_data record");
      sample_data[i].prev = p;
    }
    key_frames_.clear();
    for (std::size_t i = 0; i < sample_data.size(); ++i) {
      const SampleData& sd = sample_data[i];
      if (!sd.key_frame) continue;
      key_frames_.push_back({sd.sample, calibrated_sensors[sd.calibrated_sensor].sensor,
                             static_cast<std::uint32_t>(i)});
    }
    std::sort(key_frames_.begin(), key_frames_.end(), KeyFrame::less);
    for (std::size_t i = 1; i < key_frames_.size(); ++i)
      if (key_frames_[i].sample == key_frames_[i - 1].sample &&
          key_frames_[i].sensor == key_frames_[i - 1].sensor)
        mvp::detail::fail(source, ": sample ", samples[key_frames_[i].sample].token.str(),
                          " has two key frames of ", sensors[key_frames_[i].sensor].channel, ": ",
                          sample_data[key_frames_[i - 1].sample_data].token.str(), " and ",
                          sample_data[key_frames_[i].sample_data].token.str());
  }

  struct Indexed {
    Token token;
    std::uint32_t index;
  };

  template <class T, class Key>
  static std::vector<Indexed> sorted_index(const std::vector<T>& v, Key key) {
    std::vector<Indexed> out(v.size());
    for (std::size_t i = 0; i < v.size(); ++i) out[i] = {key(v[i]), static_cast<std::uint32_t>(i)};
    std::sort(out.begin(), out.end(),
              [](const Indexed& a, const Indexed& b) { return a.token < b.token; });
    return out;
  }
  static std::uint32_t lookup(const std::vector<Indexed>& idx, const Token& t) {
    const auto it = std::lower_bound(idx.begin(), idx.end(), t,
                                     [](const Indexed& a, const Token& b) { return a.token < b; });
    return it != idx.end() && it->token == t ? it->index : none;
  }

 private:
  struct KeyFrame {
    std::uint32_t sample, sensor, sample_data;
    static bool less(const KeyFrame& a, const KeyFrame& b) {
      return a.sample != b.sample ? a.sample < b.sample : a.sensor < b.sensor;
    }
  };
  std::vector<Indexed> sample_data_index_;
  std::vector<KeyFrame> key_frames_;
};

namespace detail {

inline Vec3d translation_of(const JsonRecord& r) {
  const auto t = r.numbers("translation", 3);
  return Vec3d(t[0], t[1], t[2]);
}

inline std::array<double, 4> rotation_of(const JsonRecord& r) {
  const auto q = r.numbers("rotation", 4);
  std::array<double, 4> out{q[0], q[1], q[2], q[3]};
  try {
    (void)rigid_from_quaternion(q[0], q[1], q[2], q[3], Vec3d::Zero().eval(), "rotation");
  } catch (const Error& e) {
    r.fail("rotation", e.what());
  }
  return out;
}

inline std::uint16_t image_dimension(const JsonRecord& r, std::string_view key) {
  const std::int64_t v = r.integer(key);
  if (v < 0 || v > 32768) r.fail(key, v, " (need 0..32768)");
  return static_cast<std::uint16_t>(v);
}

}  // namespace detail

// Reads ROOT/VERSION (the directory holding the tables) keeping what `filter` asks for.
inline Tables read_tables(const std::filesystem::path& version_dir,
                          const TableFilter& filter = {}) {
  using Indexed = Tables::Indexed;
  if (!std::filesystem::is_directory(version_dir))
    mvp::detail::fail(version_dir.string(),
                      ": not a directory (expected ROOT/VERSION with the "
                      "nuScenes tables, for example ROOT/v1.0-trainval)");
  Tables t;
  t.dir = version_dir;
  const auto table = [&](const char* name) {
    const auto p = version_dir / name;
    if (!std::filesystem::exists(p)) mvp::detail::fail(p.string(), ": missing nuScenes table");
    return p;
  };

  read_json_records(table("sensor.json"), [&](const JsonRecord& r) {
    t.sensors.push_back({Token::parse(r, "token"), r.string("channel"), r.string("modality")});
  });
  const auto sensor_idx = Tables::sorted_index(t.sensors, [](const Sensor& s) { return s.token; });

  read_json_records(table("calibrated_sensor.json"), [&](const JsonRecord& r) {
    CalibratedSensor c;
    c.token = Token::parse(r, "token");
    c.sensor = Tables::lookup(sensor_idx, Token::parse(r, "sensor_token"));
    if (c.sensor == none) r.fail("sensor_token", "not in sensor.json");
    const auto q = detail::rotation_of(r);
    c.ego_from_sensor = rigid_from_quaternion(q[0], q[1], q[2], q[3], detail::translation_of(r),
                                              "calibrated_sensor");
    const JsonField& k = r.field("camera_intrinsic");
    if (k.kind == JsonKind::numbers && k.numbers.size() == 9) {
      Mat3d K;
      for (int i = 0; i < 9; ++i) K(i / 3, i % 3) = k.numbers[static_cast<std::size_t>(i)];
      c.intrinsic = K;
    } else if (!(k.kind == JsonKind::numbers && k.numbers.empty())) {
      r.fail("camera_intrinsic", "expected [] or a 3x3 matrix");
    }
    t.calibrated_sensors.push_back(std::move(c));
  });
  const auto calib_idx =
      Tables::sorted_index(t.calibrated_sensors, [](const CalibratedSensor& c) { return c.token; });

  read_json_records(table("scene.json"), [&](const JsonRecord& r) {
    t.scenes.push_back({Token::parse(r, "token"), r.string("name")});
  });
  std::vector<char> scene_selected(t.scenes.size(), filter.scenes.empty());
  for (const std::string& name : filter.scenes) {
    bool found = false;
    for (std::size_t i = 0; i < t.scenes.size(); ++i)
      if (t.scenes[i].name == name) scene_selected[i] = found = true;
    if (!found)
      mvp::detail::fail((version_dir / "scene.json").string(), ": no scene named '", name, "' (",
                        t.scenes.size(), " scenes, e.g. '",
                        t.scenes.empty() ? std::string() : t.scenes.front().name, "')");
  }
  const auto scene_idx = Tables::sorted_index(t.scenes, [](const Scene& s) { return s.token; });

  // Every sample's token (34k in trainval), so that a sample_data of an unselected scene is
  // dropped while one naming no sample at all is an error.
  std::vector<Indexed> all_samples;
  read_json_records(table("sample.json"), [&](const JsonRecord& r) {
    Sample s;
    s.token = Token::parse(r, "token");
    s.scene = Tables::lookup(scene_idx, Token::parse(r, "scene_token"));
    if (s.scene == none) r.fail("scene_token", "not in scene.json");
    s.timestamp_us = r.integer("timestamp");
    all_samples.push_back({s.token, 0});
    if (scene_selected[s.scene]) t.samples.push_back(s);
  });
  std::sort(all_samples.begin(), all_samples.end(),
            [](const Indexed& a, const Indexed& b) { return a.token < b.token; });
  const auto sample_idx = Tables::sorted_index(t.samples, [](const Sample& s) { return s.token; });

  std::vector<char> sensor_kept(t.sensors.size(), 0);
  for (std::size_t i = 0; i < t.sensors.size(); ++i)
    sensor_kept[i] = std::find(filter.modalities.begin(), filter.modalities.end(),
                               t.sensors[i].modality) != filter.modalities.end();
  std::vector<Token> prev_tokens, ego_tokens;
  const std::string sd_source = (version_dir / "sample_data.json").string();
  t.stats.sample_data_read = read_json_records(
      table("sample_data.json"),
      [&](const JsonRecord& r) {
        const std::uint32_t calib =
            Tables::lookup(calib_idx, Token::parse(r, "calibrated_sensor_token"));
        if (calib == none) r.fail("calibrated_sensor_token", "not in calibrated_sensor.json");
        if (!sensor_kept[t.calibrated_sensors[calib].sensor]) return;
        const Token sample_token = Token::parse(r, "sample_token");
        const std::uint32_t sample = Tables::lookup(sample_idx, sample_token);
        if (sample == none) {
          if (Tables::lookup(all_samples, sample_token) == none)
            r.fail("sample_token", sample_token.str(), " is not in sample.json");
          return;  // a sample of a scene that was not selected
        }
        SampleData sd;
        sd.token = Token::parse(r, "token");
        sd.timestamp_us = r.integer("timestamp");
        sd.sample = sample;
        sd.calibrated_sensor = calib;
        sd.key_frame = r.boolean("is_key_frame");
        sd.width = detail::image_dimension(r, "width");
        sd.height = detail::image_dimension(r, "height");
        const std::string& name = r.string("filename");
        if (name.empty() || name.size() > 0xFFFF) r.fail("filename", "empty or too long");
        if (t.filenames.size() + name.size() > 0xFFFFFFFFull)
          r.fail("filename", "the file names of the kept records exceed 4 GB");
        sd.filename_offset = static_cast<std::uint32_t>(t.filenames.size());
        sd.filename_size = static_cast<std::uint16_t>(name.size());
        t.filenames += name;
        prev_tokens.push_back(Token::parse(r, "prev", true));
        ego_tokens.push_back(Token::parse(r, "ego_pose_token"));
        t.sample_data.push_back(sd);
      },
      sd_source);
  t.stats.sample_data_kept = t.sample_data.size();

  // The ego poses of the kept records only.
  std::vector<Indexed> wanted(ego_tokens.size());
  for (std::size_t i = 0; i < ego_tokens.size(); ++i) wanted[i] = {ego_tokens[i], 0};
  std::sort(wanted.begin(), wanted.end(),
            [](const Indexed& a, const Indexed& b) { return a.token < b.token; });
  wanted.erase(std::unique(wanted.begin(), wanted.end(),
                           [](const Indexed& a, const Indexed& b) { return a.token == b.token; }),
               wanted.end());
  t.stats.ego_poses_read = read_json_records(table("ego_pose.json"), [&](const JsonRecord& r) {
    const Token token = Token::parse(r, "token");
    const auto it = std::lower_bound(wanted.begin(), wanted.end(), token,
                                     [](const Indexed& a, const Token& b) { return a.token < b; });
    if (it == wanted.end() || it->token != token) return;
    if (it->index != 0) r.fail("token", "ego pose ", token.str(), " given twice");
    EgoPose e;
    e.token = token;
    e.timestamp_us = r.integer("timestamp");
    e.rotation = detail::rotation_of(r);
    e.translation = detail::translation_of(r);
    t.ego_poses.push_back(e);
    it->index = static_cast<std::uint32_t>(t.ego_poses.size());  // 1-based while reading
  });
  t.stats.ego_poses_kept = t.ego_poses.size();
  for (std::size_t i = 0; i < t.sample_data.size(); ++i) {
    const auto it = std::lower_bound(wanted.begin(), wanted.end(), ego_tokens[i],
                                     [](const Indexed& a, const Token& b) { return a.token < b; });
    if (it->index == 0)
      mvp::detail::fail(sd_source, ": sample_data ", t.sample_data[i].token.str(),
                        ": ego_pose_token ", ego_tokens[i].str(), " is not in ego_pose.json");
    t.sample_data[i].ego_pose = it->index - 1;
  }
  t.index(prev_tokens, sd_source);
  return t;
}

}  // namespace mvp::io::nuscenes
