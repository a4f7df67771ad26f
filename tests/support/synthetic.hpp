#pragma once
// Small synthetic scenes for generator tests, built from first principles (no mvp code beyond
// the data types): a camera looking at planes, with lidar-like scan rows.
#include <Eigen/Geometry>
#include <cmath>
#include <cstdint>
#include <random>
#include <vector>

#include "mvp/camera/camera.hpp"
#include "mvp/camera/pinhole.hpp"
#include "mvp/camera/rigid.hpp"
#include "mvp/core/detection.hpp"
#include "mvp/core/mask.hpp"

namespace mvp::test {

// A plane in the camera frame: n . p = d (n unit, d > 0 in front of the camera).
struct Plane {
  Eigen::Vector3d n;
  double d;
  // Depth (camera z) where the ray through normalized coordinates (x, y) meets the plane.
  double depth_at_normalized(double x, double y) const {
    return d / (n.x() * x + n.y() * y + n.z());
  }
};

// Camera looking along lidar +x (lidar: x forward, y left, z up; camera: x right, y down,
// z forward), so cam_from_lidar maps (x, y, z)_lidar -> (-y, -z, x)_cam, then `offset`.
inline Eigen::Matrix4d forward_cam_from_lidar(const Eigen::Vector3d& offset = {0, 0, 0}) {
  Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
  m.topLeftCorner<3, 3>() << 0, -1, 0, 0, 0, -1, 1, 0, 0;
  m.topRightCorner<3, 1>() = offset;
  return m;
}

struct PlaneScene {
  double fx = 500, fy = 500, cx = 320, cy = 240;
  int width = 640, height = 480;
  Eigen::Matrix4d cam_from_lidar = forward_cam_from_lidar({0.1, -0.2, 0.3});
  std::vector<float> cloud;  // x y z intensity, lidar frame
  std::vector<Plane> planes;
  std::vector<int> plane_of_point;

  // Lidar-like sampling: scan rows every `row_step` pixels, a point every `col_step` pixels
  // with jitter, on the nearest plane along each ray (planes with depth > 0).
  void scan(double row_step, double col_step, std::uint32_t seed, int u0 = 0, int u1 = -1,
            int v0 = 0, int v1 = -1) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> jitter(-0.3, 0.3);
    if (u1 < 0) u1 = width;
    if (v1 < 0) v1 = height;
    const Eigen::Matrix4d lidar_from_cam = cam_from_lidar.inverse();
    for (double v = v0 + row_step / 2; v < v1; v += row_step)
      for (double u = u0 + col_step / 2; u < u1; u += col_step) {
        const double uu = u + jitter(rng) * col_step, vv = v + jitter(rng);
        const double x = (uu - cx) / fx, y = (vv - cy) / fy;
        double best = INFINITY;
        int which = -1;
        for (std::size_t p = 0; p < planes.size(); ++p) {
          const double z = planes[p].depth_at_normalized(x, y);
          if (z > 0 && z < best) best = z, which = static_cast<int>(p);
        }
        if (which < 0) continue;
        const Eigen::Vector4d p_cam(x * best, y * best, best, 1);
        const Eigen::Vector4d p_lidar = lidar_from_cam * p_cam;
        cloud.insert(cloud.end(),
                     {float(p_lidar.x()), float(p_lidar.y()), float(p_lidar.z()), 0.5f});
        plane_of_point.push_back(which);
      }
  }

  // Exact depth at continuous pixel (u, v): nearest plane in front.
  double depth_at(double u, double v) const {
    const double x = (u - cx) / fx, y = (v - cy) / fy;
    double best = INFINITY;
    for (const Plane& p : planes) {
      const double z = p.depth_at_normalized(x, y);
      if (z > 0 && z < best) best = z;
    }
    return best;
  }

  template <class Scalar>
  Camera<Pinhole<Scalar>> camera() const {
    return Camera<Pinhole<Scalar>>(Pinhole<Scalar>(Scalar(fx), Scalar(fy), Scalar(cx), Scalar(cy)),
                                   Rigid3<Scalar>::from_matrix(cam_from_lidar.cast<Scalar>()),
                                   ImageSize{width, height});
  }
};

// A rectangular mask [x0, x1) x [y0, y1).
inline InstanceMask rect_mask(ImageSize size, int x0, int y0, int x1, int y1) {
  MaskBuilder b(size);
  for (int y = y0; y < y1; ++y) b.add_run(y, x0, x1);
  return std::move(b).build();
}

}  // namespace mvp::test
