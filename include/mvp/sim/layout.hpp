#pragma once
// The layout of the synthetic scene: where the objects and the walls stand, in the ego frame
// (x forward, y left, z up, the ground is z = 0). Drawn from a seed with mvp::SplitMix64 only,
// so the same seed gives the same layout with every standard library (std::cos/sin/sqrt/hypot
// are the only library calls).
//
// Order of construction (each step keeps every footprint min_gap metres clear of those placed
// before, and of the ego vehicle's footprint):
//   1. num_walls walls (building facades), wall i at an azimuth drawn in the i-th of num_walls
//      equal sectors around the lidar, its facade wall_min_distance..wall_max_distance from the
//      lidar and roughly facing it (yaw within +-20 degrees of perpendicular to the line of
//      sight), 10-30 m long, 3-10 m deep, 4-12 m high.
//   2. objects_per_wall objects in front of each wall's facade (0.5-4 m gap), of the classes
//      with a wall_frequency (pedestrians, cars, bicycles, cones, barriers): a pedestrian in
//      front of a wall is where an imperfect mask or a parallax-shifted lidar point "bleeds"
//      from the object onto the background, which depth-completion strategies must handle.
//   3. The remaining objects up to num_objects, class by frequency, centre at a horizontal
//      distance from the lidar in [min_distance, max_distance] with uniform density per square
//      metre, azimuth uniform all around, yaw uniform; never with a wall between the lidar and
//      the box centre (such an object would be hidden from every sensor).
// Sizes are the class means scaled by 1 + size_jitter * U(-1, 1) per dimension; boxes stand on
// the ground (centre z = height / 2). A box that cannot be placed within max_attempts draws is
// skipped, so a crowded configuration yields fewer objects than asked (layout.objects.size()).
// Object ids are indices into layout.objects.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <numbers>
#include <vector>

#include "mvp/core/error.hpp"
#include "mvp/core/random.hpp"
#include "mvp/core/types.hpp"
#include "mvp/sim/box.hpp"
#include "mvp/sim/object_classes.hpp"
#include "mvp/sim/raycast.hpp"

namespace mvp::sim {

struct LayoutConfig {
  int num_objects = 100;      // total objects, including those in front of walls (~80 masks)
  double min_distance = 5.0;  // metres, horizontal, lidar to box centre
  double max_distance = 60.0;
  int num_walls = 6;
  int objects_per_wall = 2;
  double wall_min_distance = 25.0;  // metres, lidar to facade
  double wall_max_distance = 55.0;
  double min_gap = 0.5;      // metres between any two footprints
  double size_jitter = 0.1;  // relative size variation per dimension
  int max_attempts = 200;    // draws per box before it is skipped
  // The ego vehicle's footprint (ego frame), kept clear of every box.
  OrientedBox<double> ego_box{Vec3d(1.4, 0.0, 0.8), 4.8, 1.9, 1.6, 0.0};

  void validate() const {
    if (num_objects < 0 || num_objects > 65534)
      mvp::detail::fail("LayoutConfig: num_objects = ", num_objects, " (need 0..65534)");
    if (!(min_distance >= 0) || !(max_distance > min_distance))
      mvp::detail::fail("LayoutConfig: distance range [", min_distance, ", ", max_distance,
                        "] (need 0 <= min_distance < max_distance)");
    if (num_walls < 0) mvp::detail::fail("LayoutConfig: num_walls = ", num_walls, " (need >= 0)");
    if (objects_per_wall < 0)
      mvp::detail::fail("LayoutConfig: objects_per_wall = ", objects_per_wall, " (need >= 0)");
    if (!(wall_min_distance > 0) || !(wall_max_distance >= wall_min_distance))
      mvp::detail::fail("LayoutConfig: wall distance range [", wall_min_distance, ", ",
                        wall_max_distance, "] (need 0 < wall_min_distance <= wall_max_distance)");
    if (!(min_gap >= 0)) mvp::detail::fail("LayoutConfig: min_gap = ", min_gap, " (need >= 0)");
    if (!(size_jitter >= 0 && size_jitter < 1))
      mvp::detail::fail("LayoutConfig: size_jitter = ", size_jitter, " (need [0, 1))");
    if (max_attempts < 1)
      mvp::detail::fail("LayoutConfig: max_attempts = ", max_attempts, " (need >= 1)");
  }
};

template <class Scalar>
struct SceneObject {
  OrientedBox<Scalar> box;  // ego frame
  int class_id = 0;         // index into class_specs
  bool near_wall = false;   // placed in front of a wall (step 2)

  template <class Scalar2>
  SceneObject<Scalar2> cast() const {
    return {box.template cast<Scalar2>(), class_id, near_wall};
  }
};

template <class Scalar>
struct Layout {
  std::vector<SceneObject<Scalar>> objects;
  std::vector<OrientedBox<Scalar>> walls;  // ego frame

  // Objects then walls: the solid list of SensorRays (surface id = index).
  std::vector<OrientedBox<Scalar>> solids() const {
    std::vector<OrientedBox<Scalar>> out;
    out.reserve(objects.size() + walls.size());
    for (const auto& o : objects) out.push_back(o.box);
    out.insert(out.end(), walls.begin(), walls.end());
    return out;
  }

  template <class Scalar2>
  Layout<Scalar2> cast() const {
    Layout<Scalar2> out;
    for (const auto& o : objects) out.objects.push_back(o.template cast<Scalar2>());
    for (const auto& w : walls) out.walls.push_back(w.template cast<Scalar2>());
    return out;
  }
};

namespace detail {

inline double uniform(SplitMix64& rng, double lo, double hi) {
  return lo + (hi - lo) * rng.uniform01();
}

// A class id drawn with probability proportional to the chosen weight of class_specs.
template <class Weight>
int draw_class(SplitMix64& rng, Weight weight) {
  double total = 0;
  for (const ClassSpec& c : class_specs) total += weight(c);
  double u = rng.uniform01() * total;
  for (int k = 0; k < num_classes; ++k) {
    const double w = weight(class_specs[static_cast<std::size_t>(k)]);
    if (w > 0 && u < w) return k;
    u -= w;
  }
  for (int k = num_classes - 1; k >= 0; --k)  // rounding left u >= 0: the last class with weight
    if (weight(class_specs[static_cast<std::size_t>(k)]) > 0) return k;
  return 0;
}

// Both footprints grow by min_gap / 2, so they end up min_gap apart.
inline bool fits(const OrientedBox<double>& box, const std::vector<OrientedBox<double>>& placed,
                 const LayoutConfig& config) {
  if (footprints_overlap(box, config.ego_box, config.min_gap / 2)) return false;
  for (const OrientedBox<double>& other : placed)
    if (footprints_overlap(box, other, config.min_gap / 2)) return false;
  return true;
}

inline OrientedBox<double> sized_box(SplitMix64& rng, int class_id, const LayoutConfig& config) {
  const ClassSpec& spec = class_specs[static_cast<std::size_t>(class_id)];
  const double j = config.size_jitter;
  OrientedBox<double> box;
  box.length = spec.length * (1 + uniform(rng, -j, j));
  box.width = spec.width * (1 + uniform(rng, -j, j));
  box.height = spec.height * (1 + uniform(rng, -j, j));
  box.yaw = uniform(rng, -std::numbers::pi, std::numbers::pi);
  return box;
}

}  // namespace detail

// Draws a layout. `sensor_ego` is the lidar position in the ego frame (distances are
// horizontal distances from it). Throws mvp::Error for an invalid config.
inline Layout<double> make_layout(const LayoutConfig& config, std::uint64_t seed,
                                  const Vec3d& sensor_ego) {
  config.validate();
  using detail::uniform;
  constexpr double pi = std::numbers::pi;
  SplitMix64 rng = SplitMix64::stream(seed, 0, 1);
  Layout<double> layout;
  std::vector<OrientedBox<double>> placed;  // every footprint so far, walls included
  const auto add_object = [&](const OrientedBox<double>& box, int class_id, bool near_wall) {
    layout.objects.push_back({box, class_id, near_wall});
    placed.push_back(box);
  };

  // 1. Walls.
  for (int i = 0; i < config.num_walls; ++i) {
    for (int attempt = 0; attempt < config.max_attempts; ++attempt) {
      const double azimuth = 2 * pi * (i + rng.uniform01()) / config.num_walls;
      const double facade = uniform(rng, config.wall_min_distance, config.wall_max_distance);
      OrientedBox<double> wall;
      wall.length = uniform(rng, 10, 30);
      wall.width = uniform(rng, 3, 10);
      wall.height = uniform(rng, 4, 12);
      wall.yaw = azimuth + pi / 2 + uniform(rng, -pi / 9, pi / 9);
      // The facade (local +-y face) at `facade` metres along the line of sight.
      const double r = facade + wall.width / 2;
      wall.centre = Vec3d(sensor_ego.x() + r * std::cos(azimuth),
                          sensor_ego.y() + r * std::sin(azimuth), wall.height / 2);
      if (!detail::fits(wall, placed, config)) continue;
      layout.walls.push_back(wall);
      placed.push_back(wall);
      break;
    }
  }

  const auto in_range = [&](const OrientedBox<double>& box) {
    const double dist =
        std::hypot(box.centre.x() - sensor_ego.x(), box.centre.y() - sensor_ego.y());
    return dist >= config.min_distance && dist <= config.max_distance;
  };

  // 2. Objects in front of the facades.
  for (const OrientedBox<double>& wall : layout.walls) {
    // Unit normal of the facade that faces the lidar.
    Vec2d n(-std::sin(wall.yaw), std::cos(wall.yaw));
    const Vec2d to_sensor(sensor_ego.x() - wall.centre.x(), sensor_ego.y() - wall.centre.y());
    if (n.dot(to_sensor) < 0) n = -n;
    const Vec2d along(std::cos(wall.yaw), std::sin(wall.yaw));
    for (int k = 0; k < config.objects_per_wall; ++k) {
      if (static_cast<int>(layout.objects.size()) >= config.num_objects) break;
      for (int attempt = 0; attempt < config.max_attempts; ++attempt) {
        const int class_id =
            detail::draw_class(rng, [](const ClassSpec& c) { return c.wall_frequency; });
        OrientedBox<double> box = detail::sized_box(rng, class_id, config);
        const double offset = uniform(rng, -0.5, 0.5) * std::max(0.0, wall.length - 2.0);
        const double gap = uniform(rng, 0.5, 4.0) + std::hypot(box.length, box.width) / 2;
        const Vec2d xy =
            Vec2d(wall.centre.x(), wall.centre.y()) + along * offset + n * (wall.width / 2 + gap);
        box.centre = Vec3d(xy.x(), xy.y(), box.height / 2);
        if (!in_range(box) || !detail::fits(box, placed, config)) continue;
        add_object(box, class_id, true);
        break;
      }
    }
  }

  // A wall between the lidar and a box centre hides the box from every sensor of the rig.
  const SensorRays<double> from_sensor(layout.walls,
                                       Rigid3d::unchecked(Mat3d::Identity(), sensor_ego));
  const auto behind_wall = [&](const OrientedBox<double>& box) {
    const Vec3d d = box.centre - sensor_ego;  // t = 1 at the box centre
    for (std::size_t w = 0; w < layout.walls.size(); ++w)
      if (from_sensor.cast_solid(w, d) < 1) return true;
    return false;
  };

  // 3. The other objects, all around, none behind a wall.
  const int remaining = config.num_objects - static_cast<int>(layout.objects.size());
  for (int k = 0; k < remaining; ++k) {
    for (int attempt = 0; attempt < config.max_attempts; ++attempt) {
      const int class_id = detail::draw_class(rng, [](const ClassSpec& c) { return c.frequency; });
      OrientedBox<double> box = detail::sized_box(rng, class_id, config);
      // Uniform over the annulus (constant density per square metre).
      const double dist = std::sqrt(uniform(rng, config.min_distance * config.min_distance,
                                            config.max_distance * config.max_distance));
      const double azimuth = uniform(rng, -pi, pi);
      box.centre = Vec3d(sensor_ego.x() + dist * std::cos(azimuth),
                         sensor_ego.y() + dist * std::sin(azimuth), box.height / 2);
      if (!detail::fits(box, placed, config) || behind_wall(box)) continue;
      add_object(box, class_id, false);
      break;
    }
  }
  return layout;
}

}  // namespace mvp::sim
