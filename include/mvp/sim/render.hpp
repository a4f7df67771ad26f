#pragma once
// Exact per-pixel rendering of the synthetic scene for one pinhole camera: a label image
// (0 = ground, walls or sky; object id + 1 = that object is the nearest surface) and a depth
// image (camera-frame z of the nearest surface, metres; +inf for sky), both sampled at the pixel
// centres (x + 0.5, y + 0.5) of mvp::StandardPixels.
//
// Pixel (x, y) is the camera ray d = pixel_ray(model, x + 0.5, y + 0.5) = (x', y', 1), cast with
// SensorRays (raycast.hpp), so t is the camera depth and Scene::depth_at gives the same value
// for the same coordinate. Cost: the ground is evaluated for every pixel (one division each);
// each solid is tested only on the pixels of its projected bounding box (its corners clipped to
// z >= near_plane and projected, grown by one pixel against rounding), in the order ground, then
// solids by id, keeping a surface only when strictly nearer, which is the order and tie rule of
// SensorRays::cast. Occlusion is thus exact: a pixel shows the nearest surface along its ray.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <optional>
#include <vector>

#include "mvp/camera/camera.hpp"
#include "mvp/camera/pinhole.hpp"
#include "mvp/camera/pixel_convention.hpp"
#include "mvp/core/error.hpp"
#include "mvp/core/mask.hpp"
#include "mvp/core/types.hpp"
#include "mvp/sim/box.hpp"
#include "mvp/sim/image.hpp"
#include "mvp/sim/raycast.hpp"

namespace mvp::sim {

struct CameraImages {
  Image<std::uint16_t> labels;  // 0 background, object id + 1
  Image<float> depth;           // camera z, metres; +inf where no surface
};

// The camera ray through continuous pixel (u, v): the point at depth 1, (x/z, y/z, 1).
template <class Scalar>
Vec3<Scalar> pixel_ray(const Pinhole<Scalar>& model, Scalar u, Scalar v) {
  const auto d = model.unproject(Vec2<Scalar>(u, v), Scalar(1));
  if (!d) return Vec3<Scalar>::Constant(std::numeric_limits<Scalar>::quiet_NaN());
  return *d;
}

namespace detail {

// Half-open pixel ranges [x0, x1) x [y0, y1) whose centres lie within one pixel of the
// projection of solid s; nullopt when the solid is behind the near plane or off the image.
template <class Scalar>
std::optional<PixelBox> solid_pixel_box(const Camera<Pinhole<Scalar>>& camera,
                                        const SensorRays<Scalar>& rays, std::size_t s) {
  constexpr Scalar near_plane = Scalar(1e-3);  // metres
  const Rigid3<Scalar> cam_from_ego = rays.ego_from_sensor().inverse();
  std::array<Vec3<Scalar>, 8> p_cam;
  const auto corners = rays.solid_ego(s).corners();
  for (std::size_t k = 0; k < 8; ++k) p_cam[k] = cam_from_ego * corners[k];
  Scalar u0 = std::numeric_limits<Scalar>::infinity(), v0 = u0, u1 = -u0, v1 = -u0;
  bool any = false;
  const auto add = [&](const Vec3<Scalar>& p) {
    const auto uv = camera.model.project(p);
    if (!uv) return;
    any = true;
    u0 = std::min(u0, uv->x());
    u1 = std::max(u1, uv->x());
    v0 = std::min(v0, uv->y());
    v1 = std::max(v1, uv->y());
  };
  // The box clipped to z >= near_plane is the hull of its corners in front and of the edge
  // crossings of the plane; a pinhole maps that hull onto the hull of the projected points.
  for (const auto& p : p_cam)
    if (p.z() >= near_plane) add(p);
  for (const auto& [a, b] : box_edges) {
    const Vec3<Scalar>& pa = p_cam[static_cast<std::size_t>(a)];
    const Vec3<Scalar>& pb = p_cam[static_cast<std::size_t>(b)];
    if ((pa.z() < near_plane) != (pb.z() < near_plane)) {
      const Scalar w = (near_plane - pa.z()) / (pb.z() - pa.z());
      Vec3<Scalar> q = pa + w * (pb - pa);
      q.z() = near_plane;
      add(q);
    }
  }
  if (!any) return std::nullopt;
  const ImageSize size = camera.size;
  // Pixel x is tested iff its centre x + 0.5 lies in [u0 - 1, u1 + 1].
  const auto lo = [](Scalar a, int n) {
    return static_cast<int>(std::clamp(std::ceil(double(a) - 1.5), 0.0, double(n)));
  };
  const auto hi = [](Scalar a, int n) {
    return static_cast<int>(std::clamp(std::floor(double(a) + 0.5) + 1.0, 0.0, double(n)));
  };
  const PixelBox box{lo(u0, size.width), lo(v0, size.height), hi(u1, size.width),
                     hi(v1, size.height)};
  if (box.empty()) return std::nullopt;
  return box;
}

}  // namespace detail

// Renders `camera` (whose pose must be that of `rays`: rays built with ego_from_cam) into `out`.
// Solids with id < num_objects are labelled id + 1, the others (walls) 0. depth_workspace holds
// the Scalar depths while rendering; both it and `out` keep their storage between calls (only
// the two per-axis ray tables, W + H values, are allocated per call).
template <class Scalar>
void render_camera(const Camera<Pinhole<Scalar>>& camera, const SensorRays<Scalar>& rays,
                   std::size_t num_objects, CameraImages& out,
                   std::vector<Scalar>& depth_workspace) {
  if (num_objects > rays.num_solids() || num_objects > 65535)
    mvp::detail::fail("render_camera: num_objects = ", num_objects, " (", rays.num_solids(),
                      " solids, labels are 16-bit)");
  const ImageSize size = camera.size;
  const auto w = static_cast<std::size_t>(size.width), h = static_cast<std::size_t>(size.height);
  // The ray of pixel (x, y) is (ray_x[x], ray_y[y], 1): a pinhole unprojects each axis alone.
  std::vector<Scalar> ray_x(w), ray_y(h);
  const Scalar c0 = pixel_coordinate<StandardPixels, Scalar>(0);
  for (int x = 0; x < size.width; ++x)
    ray_x[static_cast<std::size_t>(x)] =
        pixel_ray(camera.model, pixel_coordinate<StandardPixels, Scalar>(x), c0).x();
  for (int y = 0; y < size.height; ++y)
    ray_y[static_cast<std::size_t>(y)] =
        pixel_ray(camera.model, c0, pixel_coordinate<StandardPixels, Scalar>(y)).y();

  out.labels.size = size;
  out.labels.pixels.assign(w * h, 0);
  std::uint16_t* labels = out.labels.pixels.data();
  depth_workspace.resize(w * h);
  Scalar* depth = depth_workspace.data();
  for (std::size_t y = 0; y < h; ++y)
    for (std::size_t x = 0; x < w; ++x)
      depth[y * w + x] = rays.cast_ground(Vec3<Scalar>(ray_x[x], ray_y[y], Scalar(1)));

  for (std::size_t s = 0; s < rays.num_solids(); ++s) {
    const auto box = detail::solid_pixel_box(camera, rays, s);
    if (!box) continue;
    const auto label = static_cast<std::uint16_t>(s < num_objects ? s + 1 : 0);
    for (int yi = box->y0; yi < box->y1; ++yi) {
      const auto y = static_cast<std::size_t>(yi);
      for (int xi = box->x0; xi < box->x1; ++xi) {
        const auto x = static_cast<std::size_t>(xi);
        const Scalar t = rays.cast_solid(s, Vec3<Scalar>(ray_x[x], ray_y[y], Scalar(1)));
        if (t < depth[y * w + x]) {
          depth[y * w + x] = t;
          labels[y * w + x] = label;
        }
      }
    }
  }
  out.depth.size = size;
  out.depth.pixels.resize(w * h);
  for (std::size_t i = 0; i < w * h; ++i) out.depth.pixels[i] = static_cast<float>(depth[i]);
}

}  // namespace mvp::sim
