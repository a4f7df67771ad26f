#pragma once
// Virtual points measured by what a detector needs of them: a virtual point labelled with a
// detection's class helps only if it lies on that detection's object. For every strategy the
// generator runs as the tool does (uniform sampling, 50 samples per mask, the seed), and each
// virtual point of a mask with a known 3D box (the demo scene's objects, or a frame's
// boxes.txt matched by the derived mask's box id) is scored by its Euclidean distance to that
// box (0 inside it; data/README.md's box convention). Reported per strategy: the mean and
// median distance, the shares within 0.3 m and beyond 1 m, the recall (masks that get virtual
// points, points per mask) and the samples that were dropped, by reason.
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "app/frame.hpp"
#include "app/pipeline.hpp"
#include "mvp/core/detection.hpp"
#include "mvp/core/point_cloud.hpp"

namespace mvp::tools {

struct BoxDistanceScore {
  std::string strategy;
  std::size_t masks = 0;                // detections with a box
  std::size_t masks_with_virtual = 0;   // ... that got at least one virtual point
  std::size_t masks_empty_frustum = 0;  // ... whose frustum was empty after the strategy's prepare
  std::size_t samples = 0;              // samples drawn in those masks
  std::size_t virtual_points = 0;       // virtual points made in them
  std::size_t dropped_no_depth = 0;     // samples the strategy gave no depth (DetectionStats)
  std::size_t dropped_unproject = 0;    // samples whose unprojection failed
  std::size_t frustum_removed = 0;      // lidar points the strategy removed from the frustums
  std::size_t frustum_hidden = 0;       // ... of which hidden from the camera (occlusion step)
  double mean_m = 0, median_m = 0;
  double within_0_3m = 0;  // share of virtual points within 0.3 m of their box
  double beyond_1m = 0;    // share farther than 1 m
  double recall() const { return masks ? double(masks_with_virtual) / double(masks) : 0; }
  double points_per_mask() const { return masks ? double(virtual_points) / double(masks) : 0; }
};

struct BoxDistanceReport {
  std::size_t masks = 0;  // detections with a box
  // ... whose mask holds the projection of a lidar point inside their box: the most masks a
  // strategy that uses only the object's own points could serve (the recall's reference)
  std::size_t masks_with_object_points = 0;
  std::vector<BoxDistanceScore> scores;  // per strategy
};

// box_of[d]: the box of detection d, or null for a detection without one (not scored). Every
// strategy runs with `base` (its seed, points per mask, strategy options) and its own name.
BoxDistanceReport evaluate_box_distance(const PointCloudView& cloud,
                                        std::span<const RigCamera> cameras,
                                        std::span<const Detection> detections,
                                        std::span<const Box3* const> box_of,
                                        std::span<const std::string> strategies,
                                        const PipelineOptions& base);

}  // namespace mvp::tools
