#pragma once
// The object classes of the synthetic scene: the 10 nuScenes detection classes with ids 0..9 in
// the order of mvp::ClassList::nuscenes(), each with the mean box size the scene draws around,
// its share among the randomly placed objects, its share among the objects placed in front of
// walls (street furniture and people, never buses), and a lidar reflectivity in [0, 1].
//
// Sizes are typical nuScenes annotation sizes in metres (length along the heading, width,
// height); a barrier is short along its heading and wide across it, as in nuScenes.
#include <array>
#include <string_view>

namespace mvp::sim {

struct ClassSpec {
  std::string_view name;
  double length, width, height;  // mean box size, metres
  double frequency;              // relative share among randomly placed objects
  double wall_frequency;         // relative share among objects placed in front of walls
  double reflectivity;           // lidar intensity = 255 * reflectivity * |cos incidence|
};

inline constexpr int num_classes = 10;

inline constexpr std::array<ClassSpec, num_classes> class_specs = {{
    {"car", 4.63, 1.97, 1.74, 0.40, 0.20, 0.20},
    {"truck", 6.93, 2.51, 2.84, 0.07, 0.00, 0.20},
    {"trailer", 12.29, 2.90, 3.87, 0.02, 0.00, 0.20},
    {"bus", 11.19, 2.94, 3.47, 0.02, 0.00, 0.20},
    {"construction_vehicle", 6.37, 2.85, 3.19, 0.02, 0.00, 0.25},
    {"bicycle", 1.72, 0.60, 1.28, 0.03, 0.10, 0.15},
    {"motorcycle", 2.11, 0.77, 1.47, 0.03, 0.00, 0.20},
    {"pedestrian", 0.73, 0.67, 1.77, 0.20, 0.45, 0.10},
    {"traffic_cone", 0.41, 0.41, 1.07, 0.09, 0.10, 0.60},
    {"barrier", 0.48, 2.49, 0.98, 0.12, 0.15, 0.35},
}};

// Reflectivity of the background surfaces (asphalt, facades).
inline constexpr double ground_reflectivity = 0.08;
inline constexpr double wall_reflectivity = 0.15;

}  // namespace mvp::sim
