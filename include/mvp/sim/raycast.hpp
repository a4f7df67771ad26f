#pragma once
// Ray casting against the synthetic scene: the ground plane z = 0 of the ego frame and a list of
// solids (OrientedBox, in the ego frame). This is the only intersection code of mvp::sim: the
// lidar, the camera renderer and the exact ground truth (Scene::depth_at) all go through
// SensorRays, so that they agree on every surface.
//
// A SensorRays is the scene seen from one sensor origin: for each solid it holds the rotation
// local_from_sensor and the sensor origin in the solid's local frame, so casting a ray costs one
// 3x3 product and one slab test per solid. Rays are o + t d with o the sensor origin and d a
// sensor-frame direction that need not be unit: t is in units of |d|. A lidar casts unit
// directions (t = range in metres); a camera casts d = (x/z, y/z, 1) (t = camera depth z).
//
// Surface ids: ground_surface (-1) for the ground, 0..n-1 for the solids in list order (the
// scene puts its objects first, then its walls), no_surface (-2) when the ray hits nothing.
// Ties: cast() takes the ground first, then the solids in list order, and keeps a later
// surface only when it is strictly nearer, so equal distances go to the earlier surface.
// Only surfaces in front of the origin count (t > 0); a solid that contains the origin is
// invisible from it (never the case in a generated scene).
#include <Eigen/Core>
#include <cmath>
#include <cstdint>
#include <limits>
#include <span>
#include <vector>

#include "mvp/camera/rigid.hpp"
#include "mvp/core/types.hpp"
#include "mvp/sim/box.hpp"

namespace mvp::sim {

inline constexpr std::int32_t ground_surface = -1;
inline constexpr std::int32_t no_surface = -2;

template <class Scalar>
struct RayHit {
  Scalar t = std::numeric_limits<Scalar>::infinity();  // ray parameter of the hit, +inf if none
  std::int32_t surface = no_surface;
  Scalar cos_incidence = 0;  // |cos| of the angle between the ray and the surface normal
  bool hit() const { return surface != no_surface; }
};

template <class Scalar>
class SensorRays {
 public:
  using Vec3 = mvp::Vec3<Scalar>;
  using Mat3 = mvp::Mat3<Scalar>;

  SensorRays(std::span<const OrientedBox<Scalar>> solids_ego, const Rigid3<Scalar>& ego_from_sensor)
      : ego_from_sensor_(ego_from_sensor) {
    const Mat3& r = ego_from_sensor.rotation();
    const Vec3& o = ego_from_sensor.translation();
    ground_row_ = r.row(2).transpose();
    origin_height_ = o.z();
    boxes_.assign(solids_ego.begin(), solids_ego.end());
    solids_.reserve(solids_ego.size());
    for (const OrientedBox<Scalar>& box : solids_ego) {
      const Mat3 local_from_ego = box.local_from_frame_rotation();
      solids_.push_back(
          {local_from_ego * r, local_from_ego * (o - box.centre), box.half_extents()});
    }
  }

  std::size_t num_solids() const { return solids_.size(); }
  const Rigid3<Scalar>& ego_from_sensor() const { return ego_from_sensor_; }

  // t of the ground hit (+inf when d does not point down or the origin is not above z = 0).
  Scalar cast_ground(const Vec3& d_sensor, Scalar* cos_incidence = nullptr) const {
    const Scalar dz = ground_row_.x() * d_sensor.x() + ground_row_.y() * d_sensor.y() +
                      ground_row_.z() * d_sensor.z();
    if (!(dz < 0) || !(origin_height_ > 0)) return std::numeric_limits<Scalar>::infinity();
    if (cos_incidence) *cos_incidence = -dz / d_sensor.norm();
    return origin_height_ / -dz;
  }

  // t of the entry into solid s (+inf when the ray misses it or starts inside it): the slab
  // test in the solid's local frame.
  Scalar cast_solid(std::size_t s, const Vec3& d_sensor, Scalar* cos_incidence = nullptr) const {
    const Solid& solid = solids_[s];
    const Mat3& m = solid.local_from_sensor;
    // Written out (not m * d) so that every caller evaluates the same expression.
    const Vec3 d(m(0, 0) * d_sensor.x() + m(0, 1) * d_sensor.y() + m(0, 2) * d_sensor.z(),
                 m(1, 0) * d_sensor.x() + m(1, 1) * d_sensor.y() + m(1, 2) * d_sensor.z(),
                 m(2, 0) * d_sensor.x() + m(2, 1) * d_sensor.y() + m(2, 2) * d_sensor.z());
    const Vec3& o = solid.origin_local;
    const Vec3& h = solid.half;
    constexpr Scalar inf = std::numeric_limits<Scalar>::infinity();
    Scalar t_near = -inf, t_far = inf;
    int axis = -1;
    for (int k = 0; k < 3; ++k) {
      if (d[k] != 0) {
        const Scalar inv = Scalar(1) / d[k];
        Scalar t0 = (-h[k] - o[k]) * inv, t1 = (h[k] - o[k]) * inv;
        if (t0 > t1) std::swap(t0, t1);
        if (t0 > t_near) {
          t_near = t0;
          axis = k;
        }
        if (t1 < t_far) t_far = t1;
      } else if (o[k] < -h[k] || o[k] > h[k]) {
        return inf;  // parallel to this slab and outside it
      }
    }
    if (!(t_near <= t_far) || !(t_near > 0)) return inf;  // also rejects NaN directions
    if (cos_incidence) *cos_incidence = std::abs(d[axis]) / d.norm();
    return t_near;
  }

  // The nearest surface along d (ground first, then solids in order; ties keep the earlier).
  RayHit<Scalar> cast(const Vec3& d_sensor) const {
    RayHit<Scalar> best;
    Scalar cos_inc = 0;
    const Scalar t_ground = cast_ground(d_sensor, &cos_inc);
    if (t_ground < best.t) best = {t_ground, ground_surface, cos_inc};
    for (std::size_t s = 0; s < solids_.size(); ++s) {
      const Scalar t = cast_solid(s, d_sensor, &cos_inc);
      if (t < best.t) best = {t, static_cast<std::int32_t>(s), cos_inc};
    }
    return best;
  }

  // Solid s as given, in the ego frame.
  const OrientedBox<Scalar>& solid_ego(std::size_t s) const { return boxes_[s]; }

 private:
  struct Solid {
    Mat3 local_from_sensor;
    Vec3 origin_local;  // the sensor origin in the solid's local frame
    Vec3 half;          // half extents, metres
  };
  Rigid3<Scalar> ego_from_sensor_;
  std::vector<OrientedBox<Scalar>> boxes_;
  std::vector<Solid> solids_;
  Vec3 ground_row_;  // row 2 of the rotation ego_from_sensor: d_ego.z = ground_row_ . d_sensor
  Scalar origin_height_ = 0;  // z of the sensor origin in the ego frame, metres
};

}  // namespace mvp::sim
