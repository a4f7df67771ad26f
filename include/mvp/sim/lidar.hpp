#pragma once
// The spinning lidar of the synthetic scene, an HDL-32E-like sensor (nuScenes LIDAR_TOP).
//
// Frame: the nuScenes lidar frame, x right, y forward, z up, mounted at position_ego (default
// 0.94 m ahead of the ego origin, 1.84 m above the ground) with ego_from_lidar rotating lidar
// +x onto ego -y and lidar +y onto ego +x (an exact quarter turn about z).
// Rays: for azimuth column k (0..num_azimuth-1) and ring b (0..rings-1, elevations_deg[b],
// lowest first as in nuScenes' ring field), the unit direction in the lidar frame is
//   (cos e cos a, cos e sin a, sin e),  a = azimuth_offset_deg + 360 k / num_azimuth
// (a counter-clockwise from lidar +x). Every ray is cast from the lidar origin against the
// scene (raycast.hpp); a return is kept when its exact range lies in [min_range, max_range],
// otherwise dropped (no zero points for no-returns). Then Gaussian range noise
// range_noise_std * N(0, 1) is added along the ray (one Box-Muller draw per ray, hit or not, from
// SplitMix64::stream(seed, 0, 2), so the kept set and its order never depend on the noise).
// Points come in ray order: column-major over azimuth, rings inside (the order of nuScenes files).
//
// Output: float32 N x 5, interleaved x, y, z (lidar frame, metres), intensity, ring (the
// lidar.bin layout of nuScenes), plus per point the surface it hit (raycast.hpp ids).
// Intensity = floor(255 * reflectivity * |cos incidence|), in 0..255 like nuScenes.
#include <cmath>
#include <cstdint>
#include <numbers>
#include <span>
#include <vector>

#include "mvp/camera/rigid.hpp"
#include "mvp/core/error.hpp"
#include "mvp/core/point_cloud.hpp"
#include "mvp/core/random.hpp"
#include "mvp/core/types.hpp"
#include "mvp/sim/object_classes.hpp"
#include "mvp/sim/raycast.hpp"

namespace mvp::sim {

// The 32 HDL-32E elevations, -30.67 to +10.67 degrees in equal steps, lowest first.
inline std::vector<double> hdl32e_elevations_deg() {
  std::vector<double> e(32);
  for (int b = 0; b < 32; ++b) e[static_cast<std::size_t>(b)] = -30.67 + 41.34 * b / 31.0;
  return e;
}

struct LidarConfig {
  std::vector<double> elevations_deg = hdl32e_elevations_deg();  // one per ring, degrees
  int num_azimuth = 1084;         // columns per revolution (32 x 1084 = 34,688 rays)
  double azimuth_offset_deg = 0;  // azimuth of column 0
  double min_range = 1.0;         // metres
  double max_range = 100.0;       // metres
  double range_noise_std = 0.02;  // metres (HDL-32E: +-2 cm)
  Vec3d position_ego{0.94, 0.0, 1.84};

  std::size_t num_rays() const {
    return elevations_deg.size() * static_cast<std::size_t>(num_azimuth);
  }

  void validate() const {
    if (elevations_deg.empty()) mvp::detail::fail("LidarConfig: elevations_deg is empty");
    for (std::size_t b = 0; b < elevations_deg.size(); ++b)
      if (!(std::abs(elevations_deg[b]) < 90))
        mvp::detail::fail("LidarConfig: elevations_deg[", b, "] = ", elevations_deg[b],
                          " (need (-90, 90))");
    if (num_azimuth < 1 || num_azimuth > (1 << 20))
      mvp::detail::fail("LidarConfig: num_azimuth = ", num_azimuth, " (need 1..1048576)");
    if (!std::isfinite(azimuth_offset_deg))
      mvp::detail::fail("LidarConfig: azimuth_offset_deg = ", azimuth_offset_deg, " is not finite");
    if (!(min_range >= 0) || !(max_range > min_range) || !std::isfinite(max_range))
      mvp::detail::fail("LidarConfig: range [", min_range, ", ", max_range,
                        "] (need 0 <= min_range < max_range, finite)");
    if (!(range_noise_std >= 0) || !std::isfinite(range_noise_std))
      mvp::detail::fail("LidarConfig: range_noise_std = ", range_noise_std, " (need finite >= 0)");
    if (!position_ego.allFinite() || !(position_ego.z() > 0))
      mvp::detail::fail("LidarConfig: position_ego = (", position_ego.x(), ", ", position_ego.y(),
                        ", ", position_ego.z(), ") (need finite, above the ground)");
  }
};

template <class Scalar>
Rigid3<Scalar> ego_from_lidar(const LidarConfig& config) {
  Mat3<Scalar> r;
  r << 0, 1, 0, -1, 0, 0, 0, 0, 1;  // columns: lidar x, y, z axes in the ego frame
  return Rigid3<Scalar>::unchecked(r, config.position_ego.cast<Scalar>());
}

struct LidarScan {
  static constexpr std::size_t num_fields = 5;  // x y z intensity ring
  std::vector<float> points;                    // N x 5, row-major
  std::vector<std::int32_t> surface;            // N surface ids (raycast.hpp)
  std::size_t num_rays = 0;                     // rays cast, hit or not

  std::size_t size() const { return surface.size(); }
  PointCloudView view() const {
    return PointCloudView::interleaved(points.data(), size(), num_fields);
  }
};

namespace detail {

// Box-Muller, cosine branch only: one standard normal from two uniforms.
inline double standard_normal(SplitMix64& rng) {
  const double u1 = 1.0 - rng.uniform01();  // (0, 1], keeps log finite
  const double u2 = rng.uniform01();
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * std::numbers::pi * u2);
}

}  // namespace detail

// Scans the scene seen by `rays` (a SensorRays built with ego_from_lidar(config)).
// solid_reflectivity[s] is the reflectivity of solid s (size rays.num_solids()). Allocates the
// returned scan.
template <class Scalar>
LidarScan scan_lidar(const SensorRays<Scalar>& rays, const LidarConfig& config,
                     std::span<const double> solid_reflectivity, std::uint64_t seed) {
  config.validate();
  if (solid_reflectivity.size() != rays.num_solids())
    mvp::detail::fail("scan_lidar: ", solid_reflectivity.size(), " reflectivities for ",
                      rays.num_solids(), " solids");
  constexpr double deg = std::numbers::pi / 180.0;
  const std::size_t rings = config.elevations_deg.size();
  std::vector<double> cos_e(rings), sin_e(rings);
  for (std::size_t b = 0; b < rings; ++b) {
    cos_e[b] = std::cos(config.elevations_deg[b] * deg);
    sin_e[b] = std::sin(config.elevations_deg[b] * deg);
  }
  SplitMix64 noise = SplitMix64::stream(seed, 0, 2);
  LidarScan scan;
  scan.num_rays = config.num_rays();
  scan.points.reserve(scan.num_rays * LidarScan::num_fields);
  scan.surface.reserve(scan.num_rays);
  const auto min_range = Scalar(config.min_range), max_range = Scalar(config.max_range);
  for (int k = 0; k < config.num_azimuth; ++k) {
    const double a = (config.azimuth_offset_deg + 360.0 * k / config.num_azimuth) * deg;
    const double ca = std::cos(a), sa = std::sin(a);
    for (std::size_t b = 0; b < rings; ++b) {
      const double n = config.range_noise_std * detail::standard_normal(noise);
      const Vec3<Scalar> d(Scalar(cos_e[b] * ca), Scalar(cos_e[b] * sa), Scalar(sin_e[b]));
      const RayHit<Scalar> hit = rays.cast(d);
      if (!(hit.t >= min_range && hit.t <= max_range)) continue;
      const double reflectivity = hit.surface == ground_surface
                                      ? ground_reflectivity
                                      : solid_reflectivity[static_cast<std::size_t>(hit.surface)];
      const Scalar range = hit.t + Scalar(n);
      const Vec3<Scalar> p_lidar = range * d;
      scan.points.insert(
          scan.points.end(),
          {float(p_lidar.x()), float(p_lidar.y()), float(p_lidar.z()),
           float(std::floor(255.0 * reflectivity * double(hit.cos_incidence))), float(b)});
      scan.surface.push_back(hit.surface);
    }
  }
  return scan;
}

}  // namespace mvp::sim
