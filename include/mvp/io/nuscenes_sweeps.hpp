#pragma once
// Which lidar sweeps of nuScenes get virtual points, with which camera images, and the
// transform between them: the rules of the reference (tianweiy/MVP with CenterPoint's
// det3d/datasets/nuscenes/nusc_common.py, _fill_trainval_infos and find_closet_camera_tokens).
//
// Sweeps: for each sample, its LIDAR_TOP key frame and up to `sweeps` - 1 earlier lidar
// sweeps along `prev` (the 10-sweep inputs of CenterPoint). A lidar record reached by several
// samples is planned once: a key frame always as its own sample's key frame, an earlier sweep
// for the first sample in time that reaches it (the nearest later key frame; the reference's
// choice, as it walks its info list in time order and skips paths it has seen).
// Cameras: a key frame uses its sample's key-frame image of each camera channel. An earlier
// sweep starts, per channel, from that sample's key-frame image, walks back at most
// `max_camera_steps` (6) `prev` steps and takes the image with the smallest
// |t_camera - t_lidar|; ties go to the first found (the one nearer the key frame).
// Transform: the motion-compensated chain camera <- ego(t_camera) <- global <- ego(t_lidar) <-
// lidar of camera/rigid.hpp, from the lidar's and the image's own ego poses, in double.
//
// The plan is sorted by the lidar sample_data token (the order shards split).
#include <algorithm>
#include <array>
#include <cstdint>
#include <cstdlib>
#include <numeric>
#include <string>
#include <string_view>
#include <vector>

#include "mvp/camera/rigid.hpp"
#include "mvp/core/error.hpp"
#include "mvp/io/nuscenes_tables.hpp"

namespace mvp::io::nuscenes {

// The reference's camera order (CenterPoint's CAM_CHANS; also the calib order of data/).
inline constexpr std::array<std::string_view, 6> reference_cameras = {
    "CAM_FRONT", "CAM_FRONT_RIGHT", "CAM_BACK_RIGHT",
    "CAM_BACK",  "CAM_BACK_LEFT",   "CAM_FRONT_LEFT"};

struct SweepPlanOptions {
  int sweeps = 10;  // per sample: the key frame and up to sweeps - 1 earlier sweeps
  std::string lidar = "LIDAR_TOP";
  std::vector<std::string> cameras{reference_cameras.begin(), reference_cameras.end()};
  int max_camera_steps = 6;  // prev steps from the key-frame image (the reference's limit)

  void validate() const {
    if (sweeps < 1 || sweeps > 1000) mvp::detail::fail("--sweeps: ", sweeps, " (need 1..1000)");
    if (max_camera_steps < 0) mvp::detail::fail("max_camera_steps: ", max_camera_steps);
  }
};

struct PlannedSweep {
  std::uint32_t lidar = none;   // index into Tables::sample_data
  std::uint32_t sample = none;  // the sample whose key-frame images start the camera choice
  bool key_frame = false;
  // Per SweepPlanOptions::cameras entry: the image's sample_data index, or none when the sample
  // has no key frame of that camera.
  std::vector<std::uint32_t> cameras;
};

struct SweepPlan {
  std::vector<PlannedSweep> sweeps;  // sorted by lidar token
  std::size_t samples = 0;           // samples considered
  std::size_t samples_without_lidar = 0;
  std::size_t missing_cameras = 0;  // (sweep, camera) pairs without an image
};

// The reference's closest-image rule from the key-frame image `key_image` (see the file
// comment); returns a sample_data index.
inline std::uint32_t closest_image(const Tables& t, std::uint32_t key_image, std::int64_t t_lidar,
                                   int max_steps) {
  std::uint32_t best = key_image, at = key_image;
  std::int64_t best_diff = std::llabs(t_lidar - t.sample_data[key_image].timestamp_us);
  for (int step = 0; step < max_steps; ++step) {
    at = t.sample_data[at].prev;
    if (at == none) break;
    const std::int64_t diff = std::llabs(t_lidar - t.sample_data[at].timestamp_us);
    if (diff < best_diff) {  // strict: ties keep the first found
      best_diff = diff;
      best = at;
    }
  }
  return best;
}

inline SweepPlan plan_sweeps(const Tables& t, const SweepPlanOptions& o = {}) {
  o.validate();
  const std::uint32_t lidar_sensor = t.sensor_index(o.lidar);
  if (lidar_sensor == none)
    mvp::detail::fail((t.dir / "sensor.json").string(), ": no sensor with channel '", o.lidar, "'");
  std::vector<std::uint32_t> camera_sensors;
  for (const std::string& c : o.cameras) {
    const std::uint32_t s = t.sensor_index(c);
    if (s == none)
      mvp::detail::fail((t.dir / "sensor.json").string(), ": no sensor with channel '", c, "'");
    camera_sensors.push_back(s);
  }

  // Samples in time order: the first to reach a sweep owns it.
  std::vector<std::uint32_t> order(t.samples.size());
  std::iota(order.begin(), order.end(), 0u);
  std::sort(order.begin(), order.end(), [&](std::uint32_t a, std::uint32_t b) {
    const Sample &sa = t.samples[a], &sb = t.samples[b];
    return sa.timestamp_us != sb.timestamp_us ? sa.timestamp_us < sb.timestamp_us
                                              : sa.token < sb.token;
  });

  SweepPlan plan;
  plan.samples = order.size();
  std::vector<std::uint32_t> owner(t.sample_data.size(), none);  // plan index per lidar record
  std::vector<std::uint32_t> key_images(camera_sensors.size());
  for (const std::uint32_t s : order) {
    const std::uint32_t key_lidar = t.key_frame(s, lidar_sensor);
    if (key_lidar == none) {
      plan.samples_without_lidar++;
      continue;
    }
    for (std::size_t c = 0; c < camera_sensors.size(); ++c)
      key_images[c] = t.key_frame(s, camera_sensors[c]);
    std::uint32_t at = key_lidar;
    for (int k = 0; k < o.sweeps && at != none; ++k, at = t.sample_data[at].prev) {
      if (owner[at] != none) continue;
      PlannedSweep p;
      p.lidar = at;
      p.sample = s;
      p.key_frame = k == 0;
      const std::int64_t t_lidar = t.sample_data[at].timestamp_us;
      for (const std::uint32_t key_image : key_images) {
        if (key_image == none) {
          plan.missing_cameras++;
          p.cameras.push_back(none);
        } else {
          p.cameras.push_back(k == 0 ? key_image
                                     : closest_image(t, key_image, t_lidar, o.max_camera_steps));
        }
      }
      owner[at] = static_cast<std::uint32_t>(plan.sweeps.size());
      plan.sweeps.push_back(std::move(p));
    }
  }
  std::sort(plan.sweeps.begin(), plan.sweeps.end(),
            [&](const PlannedSweep& a, const PlannedSweep& b) {
              return t.sample_data[a.lidar].token < t.sample_data[b.lidar].token;
            });
  return plan;
}

// cam_from_lidar of image record `camera` for lidar record `lidar` (motion-compensated).
inline Rigid3d cam_from_lidar(const Tables& t, std::uint32_t lidar, std::uint32_t camera) {
  const SampleData& l = t.sample_data[lidar];
  const SampleData& c = t.sample_data[camera];
  return motion_compensated_cam_from_lidar(
      t.calibration_of(c).ego_from_sensor.inverse(), t.ego_pose_of(c).global_from_ego(),
      t.ego_pose_of(l).global_from_ego(), t.calibration_of(l).ego_from_sensor);
}

}  // namespace mvp::io::nuscenes
