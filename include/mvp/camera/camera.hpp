#pragma once
// Camera<Model>: one camera of a rig for one sweep: its model (intrinsics + distortion), its
// pose cam_from_lidar (for a moving rig, the motion-compensated transform of rigid.hpp) and the
// image size in pixels. Every camera of one rig has the same model type; a rig that mixes
// models uses Camera<AnyModel<Scalar>> (any_model.hpp).
#include <string>

#include "mvp/camera/camera_model.hpp"
#include "mvp/camera/rigid.hpp"
#include "mvp/core/error.hpp"
#include "mvp/core/types.hpp"

namespace mvp {

template <CameraModel Model_>
struct Camera {
  using Model = Model_;
  using Scalar = typename Model::Scalar;

  Camera(Model model_, Rigid3<Scalar> cam_from_lidar_, ImageSize size_)
      : model(std::move(model_)), cam_from_lidar(cam_from_lidar_), size(size_) {
    if (size.width <= 0 || size.height <= 0)
      detail::fail("Camera: image size ", size.width, "x", size.height, " (must be positive)");
    // Pixel coordinates are floored into int and packed into 32-bit cell keys downstream.
    if (size.width > (1 << 15) || size.height > (1 << 15))
      detail::fail("Camera: image size ", size.width, "x", size.height,
                   " exceeds the supported 32768x32768");
  }

  Model model;
  Rigid3<Scalar> cam_from_lidar;
  ImageSize size;
};

}  // namespace mvp
