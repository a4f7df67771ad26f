#pragma once
// What the generator produces for one sweep: virtual points, painted real points and
// statistics. Caller-owned and reused: vectors are cleared, never shrunk, so a warm output does
// not allocate.
#include <cstdint>
#include <span>
#include <vector>

#include "mvp/camera/projection.hpp"
#include "mvp/core/types.hpp"

namespace mvp {

template <class Scalar>
struct VirtualPoint {
  Vec3<Scalar> p_lidar;   // metres, in the sweep's lidar frame
  Vec2<Scalar> uv;        // the sample's pixel coordinate in its camera
  Scalar depth;           // camera-frame z, metres
  Scalar pixel_distance;  // pixels from the sample to its depth source
  PointIndex source;      // the input point the depth came from
  std::int32_t camera;
  std::int32_t detection;  // index into the caller's detection list
};

// Why samples and masks produced no virtual point, and what was seen.
struct DetectionStats {
  std::size_t mask_pixels = 0;
  std::size_t frustum_points = 0;   // projections inside the mask (after the frustum policy)
  std::size_t frustum_removed = 0;  // removed by the depth strategy (e.g. background)
  std::size_t frustum_hidden = 0;   // ... of which hidden from the camera (occlusion step)
  std::size_t samples = 0;          // pixels sampled
  std::size_t virtual_points = 0;
  std::size_t no_neighbor = 0;  // samples without a usable neighbour in range
  std::size_t unproject_failed = 0;
  bool empty_frustum = false;  // no lidar point left in the mask: nothing generated
  friend bool operator==(const DetectionStats&, const DetectionStats&) = default;
};

struct SweepStats {
  std::size_t input_points = 0;
  std::size_t non_finite_points = 0;
  std::size_t projections = 0;  // in-image projections over all cameras
  std::size_t detections = 0;
  std::size_t empty_frustums = 0;  // detections that produced nothing for lack of points
  std::size_t frustum_points = 0;
  std::size_t frustum_removed = 0;
  std::size_t frustum_hidden = 0;
  std::size_t samples = 0;
  std::size_t virtual_points = 0;
  std::size_t no_neighbor = 0;
  std::size_t unproject_failed = 0;
  std::size_t painted_points = 0;
  friend bool operator==(const SweepStats&, const SweepStats&) = default;
};

template <class Scalar>
struct GeneratorOutput {
  int num_classes = 0;  // K; features have K + 1 values: one-hot(class), score

  std::vector<VirtualPoint<Scalar>> virtual_points;  // camera by camera, then detection order
  std::vector<float> virtual_features;               // virtual_points.size() x (K + 1)

  std::vector<PointIndex> painted_index;  // ascending input indices of painted points
  std::vector<float> painted_features;    // painted_index.size() x (K + 1)

  std::vector<DetectionStats> detection_stats;  // one per input detection
  std::vector<CameraProjectionStats> camera_stats;
  SweepStats totals;

  std::size_t feature_size() const { return static_cast<std::size_t>(num_classes) + 1; }
  std::span<const float> virtual_feature(std::size_t i) const {
    return std::span<const float>(virtual_features).subspan(i * feature_size(), feature_size());
  }
  std::span<const float> painted_feature(std::size_t i) const {
    return std::span<const float>(painted_features).subspan(i * feature_size(), feature_size());
  }
};

}  // namespace mvp
