#pragma once
// The paper's depth-accuracy protocol (Section 5, "Depth Estimation Accuracy"): objects with at
// least 15 lidar points in view; a random 80% of each object's points are hidden; virtual points
// are generated at the hidden points' pixels (GivenSampler) from everything else in the mask's
// frustum; the virtual points are compared with the hidden points by the bidirectional chamfer
// distance (metres), per object, then mean and median over objects, per depth strategy.
//
// An object's points "in view" are its lidar points that project (StandardPixels, z > 0) into at
// least one of its masks. Hidden points are drawn per object with SplitMix64::stream(seed,
// object, 1) (a partial Fisher-Yates shuffle); the same hidden sets serve every strategy. Each
// hidden point is sampled once in every camera where it falls inside the object's mask, at
// its continuous projection. Besides the chamfer distance, every virtual point is compared
// with the hidden point it was sampled from: the camera-depth error |z_virtual - z_hidden|.
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "app/pipeline.hpp"
#include "mvp/camera/camera.hpp"
#include "mvp/core/detection.hpp"
#include "mvp/core/point_cloud.hpp"

namespace mvp::tools {

struct EvalObject {
  std::string label;               // e.g. "box 17 (car)"
  std::vector<PointIndex> points;  // the object's lidar points (e.g. inside its 3D box)
  std::vector<int> detections;     // its masks (indices into the detection list)
};

struct EvalSettings {
  std::vector<std::string> strategies = depth_strategy_names();
  std::uint64_t seed = 0;
  double hide_fraction = 0.8;
  std::size_t min_points = 15;
  std::optional<int> mask_border_px =
      std::nullopt;  // the strategies' option (unset: their default)
  // The options every evaluation runs a strategy with.
  PipelineOptions pipeline(const std::string& strategy) const {
    PipelineOptions po;
    po.depth = strategy;
    po.seed = seed;
    po.mask_border_px = mask_border_px;
    return po;
  }
};

struct DepthErrorStats {
  std::size_t count = 0;
  double mae = 0, rmse = 0, median = 0;
  double within_01 = 0, within_05 = 0;  // share of |error| <= 0.1 m and <= 0.5 m
};

DepthErrorStats depth_error_stats(std::vector<double> abs_errors);
// The median (the mean of the two middle values for an even count; 0 for none).
double median_of(std::vector<double> values);

struct StrategyScore {
  std::string strategy;
  std::size_t objects = 0;                  // objects with at least one virtual point
  std::size_t objects_without_virtual = 0;  // selected objects that got none
  std::size_t virtual_points = 0;
  double chamfer_mean = 0;       // mean over objects of (v->h + h->v) / 2
  double chamfer_median = 0;     // median over objects of the same
  double virtual_to_hidden = 0;  // mean over objects of the directed mean v -> h
  double hidden_to_virtual = 0;  // mean over objects of the directed mean h -> v
  DepthErrorStats depth;         // |z_virtual - z_hidden| per virtual point
};

struct EvalReport {
  std::size_t objects_total = 0, objects_selected = 0;
  std::size_t points_in_view = 0;  // of the selected objects
  std::size_t hidden_points = 0, samples = 0;
  std::vector<StrategyScore> scores;
};

EvalReport evaluate_hidden_points(const PointCloudView& cloud, std::span<const RigCamera> cameras,
                                  std::span<const Detection> detections,
                                  std::span<const EvalObject> objects,
                                  const EvalSettings& settings);

}  // namespace mvp::tools
