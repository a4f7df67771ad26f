#pragma once
// The camera rig of the synthetic scene: level pinhole cameras around the roof, by default the
// six nuScenes channels with their nuScenes mounting (positions rounded from the calibration of
// data/nuscenes, yaws rounded to 0, -55, -110, 180, 110, 55 degrees).
//
// Camera frame: x right, y down, z forward (the optical axis), the OpenCV convention of mvp.
// A camera with yaw psi (counter-clockwise about ego +z from ego +x) looks along
// (cos psi, sin psi, 0); its x axis is (sin psi, -cos psi, 0) and its y axis is (0, 0, -1).
// Intrinsics: fx = fy = (W / 2) / tan(hfov / 2), cx = W / 2, cy = H / 2, no distortion, so the
// optical axis meets the image at the corner shared by the four centre pixels. Changing
// image_size keeps each camera's field of view (a 800x450 image sees what a 1600x900 one sees).
// The default hfov is 64.6 degrees (nuScenes fx = 1266 at 1600 px), 89.4 for CAM_BACK (fx = 809).
#include <cmath>
#include <numbers>
#include <string>
#include <vector>

#include "mvp/camera/camera.hpp"
#include "mvp/camera/pinhole.hpp"
#include "mvp/camera/rigid.hpp"
#include "mvp/core/error.hpp"
#include "mvp/core/types.hpp"

namespace mvp::sim {

struct CameraSpec {
  std::string name;
  double yaw_deg = 0;                     // optical axis azimuth in the ego frame
  Vec3d position_ego = Vec3d(0, 0, 1.5);  // metres
  double hfov_deg = 64.6;                 // horizontal field of view
};

inline std::vector<CameraSpec> nuscenes_like_rig() {
  return {
      {"CAM_FRONT", 0.0, Vec3d(1.70, 0.00, 1.51), 64.6},
      {"CAM_FRONT_RIGHT", -55.0, Vec3d(1.55, -0.49, 1.50), 64.6},
      {"CAM_BACK_RIGHT", -110.0, Vec3d(1.01, -0.48, 1.56), 64.6},
      {"CAM_BACK", 180.0, Vec3d(0.03, 0.00, 1.58), 89.4},
      {"CAM_BACK_LEFT", 110.0, Vec3d(1.04, 0.48, 1.59), 64.6},
      {"CAM_FRONT_LEFT", 55.0, Vec3d(1.52, 0.49, 1.51), 64.6},
  };
}

struct CameraRigConfig {
  ImageSize image_size{1600, 900};
  std::vector<CameraSpec> cameras = nuscenes_like_rig();

  void validate() const {
    if (image_size.width <= 0 || image_size.height <= 0 || image_size.width > (1 << 15) ||
        image_size.height > (1 << 15))
      mvp::detail::fail("CameraRigConfig: image_size = ", image_size.width, "x", image_size.height,
                        " (need 1..32768 each)");
    for (std::size_t c = 0; c < cameras.size(); ++c) {
      const CameraSpec& s = cameras[c];
      if (!(s.hfov_deg > 0 && s.hfov_deg < 180))
        mvp::detail::fail("CameraRigConfig: cameras[", c, "] (", s.name,
                          ") hfov_deg = ", s.hfov_deg, " (need (0, 180))");
      if (!std::isfinite(s.yaw_deg))
        mvp::detail::fail("CameraRigConfig: cameras[", c, "] (", s.name, ") yaw_deg = ", s.yaw_deg,
                          " is not finite");
      if (!s.position_ego.allFinite() || !(s.position_ego.z() > 0))
        mvp::detail::fail("CameraRigConfig: cameras[", c, "] (", s.name,
                          ") position_ego must be finite and above the ground");
    }
  }
};

// The pose ego_from_cam of a level camera.
template <class Scalar>
Rigid3<Scalar> ego_from_camera(const CameraSpec& spec) {
  const double psi = spec.yaw_deg * std::numbers::pi / 180.0;
  const double c = std::cos(psi), s = std::sin(psi);
  Mat3d r;
  r.col(0) = Vec3d(s, -c, 0);  // camera x: right
  r.col(1) = Vec3d(0, 0, -1);  // camera y: down
  r.col(2) = Vec3d(c, s, 0);   // camera z: forward
  return Rigid3<Scalar>::unchecked(r.cast<Scalar>(), spec.position_ego.cast<Scalar>());
}

template <class Scalar>
Pinhole<Scalar> pinhole_of(const CameraSpec& spec, ImageSize size) {
  const double f = 0.5 * size.width / std::tan(0.5 * spec.hfov_deg * std::numbers::pi / 180.0);
  return Pinhole<Scalar>(Scalar(f), Scalar(f), Scalar(0.5 * size.width), Scalar(0.5 * size.height));
}

// Camera c of the rig, with cam_from_lidar = ego_from_cam^-1 * ego_from_lidar.
template <class Scalar>
Camera<Pinhole<Scalar>> make_camera(const CameraSpec& spec, ImageSize size,
                                    const Rigid3<Scalar>& ego_from_lidar) {
  return Camera<Pinhole<Scalar>>(pinhole_of<Scalar>(spec, size),
                                 ego_from_camera<Scalar>(spec).inverse() * ego_from_lidar, size);
}

}  // namespace mvp::sim
