#pragma once
// OrientedBox<Scalar>: a box with a yaw, the shape of every solid of the synthetic scene (objects
// and walls). The conventions are those of data/ boxes.txt: `centre` is the geometric
// centre; length, width, height are the extents along the box's local x (heading), y and z;
// yaw is the rotation about the frame's +z, counter-clockwise from its +x, so the heading is
// (cos yaw, sin yaw, 0). A point p is in the box iff its local coordinates
//   l = Rz(-yaw) (p - centre)
// satisfy |l.x| <= length/2, |l.y| <= width/2, |l.z| <= height/2. Boxes carry no pitch or roll.
#include <Eigen/Core>
#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>

#include "mvp/camera/rigid.hpp"
#include "mvp/core/error.hpp"
#include "mvp/core/tolerance.hpp"
#include "mvp/core/types.hpp"

namespace mvp::sim {

template <class Scalar>
struct OrientedBox {
  using Vec3 = mvp::Vec3<Scalar>;

  Vec3 centre = Vec3::Zero();  // metres
  Scalar length = 0, width = 0, height = 0;
  Scalar yaw = 0;  // radians

  Vec3 half_extents() const { return Vec3(length / 2, width / 2, height / 2); }

  // Rz(-yaw): the rotation local_from_frame.
  Mat3<Scalar> local_from_frame_rotation() const {
    const Scalar c = std::cos(yaw), s = std::sin(yaw);
    Mat3<Scalar> r;
    r << c, s, 0, -s, c, 0, 0, 0, 1;
    return r;
  }

  Vec3 to_local(const Vec3& p) const { return local_from_frame_rotation() * (p - centre); }

  // Inclusive point-in-box test, the box grown by `margin` metres on every side.
  bool contains(const Vec3& p, Scalar margin = 0) const {
    const Vec3 l = to_local(p), h = half_extents();
    return std::abs(l.x()) <= h.x() + margin && std::abs(l.y()) <= h.y() + margin &&
           std::abs(l.z()) <= h.z() + margin;
  }

  // Corners c + Rz(yaw) (sx l/2, sy w/2, sz h/2) in the order of boxes.txt:
  // 0:(+,+,-) 1:(+,-,-) 2:(-,-,-) 3:(-,+,-) 4:(+,+,+) 5:(+,-,+) 6:(-,-,+) 7:(-,+,+).
  std::array<Vec3, 8> corners() const {
    static constexpr int sx[4] = {1, 1, -1, -1}, sy[4] = {1, -1, -1, 1};
    const Mat3<Scalar> frame_from_local = local_from_frame_rotation().transpose();
    const Vec3 h = half_extents();
    std::array<Vec3, 8> out;
    for (int k = 0; k < 8; ++k) {
      const Vec3 l(Scalar(sx[k % 4]) * h.x(), Scalar(sy[k % 4]) * h.y(), k < 4 ? -h.z() : h.z());
      out[static_cast<std::size_t>(k)] = frame_from_local * l + centre;
    }
    return out;
  }

  template <class Scalar2>
  OrientedBox<Scalar2> cast() const {
    return {centre.template cast<Scalar2>(), Scalar2(length), Scalar2(width), Scalar2(height),
            Scalar2(yaw)};
  }
};

// The 12 edges of a box as pairs of corner indices (corners() order).
inline constexpr std::array<std::array<int, 2>, 12> box_edges = {{{0, 1},
                                                                  {1, 2},
                                                                  {2, 3},
                                                                  {3, 0},
                                                                  {4, 5},
                                                                  {5, 6},
                                                                  {6, 7},
                                                                  {7, 4},
                                                                  {0, 4},
                                                                  {1, 5},
                                                                  {2, 6},
                                                                  {3, 7}}};

// The box of frame a seen in frame b. b_from_a must rotate about z only (the rigs of the scene
// keep every z axis vertical); throws mvp::Error otherwise. The yaw is wrapped to (-pi, pi].
template <class Scalar>
OrientedBox<Scalar> transform_box(const Rigid3<Scalar>& b_from_a, const OrientedBox<Scalar>& a) {
  const Mat3<Scalar>& r = b_from_a.rotation();
  const Scalar tilt = std::max({std::abs(r(2, 0)), std::abs(r(2, 1)), std::abs(r(0, 2)),
                                std::abs(r(1, 2)), std::abs(r(2, 2) - 1)});
  if (!(tilt <= Tolerance<Scalar>::rigid))
    mvp::detail::fail("transform_box: b_from_a is not a rotation about z (max tilt entry ", tilt,
                      ")");
  OrientedBox<Scalar> b = a;
  b.centre = b_from_a * a.centre;
  b.yaw = std::remainder(a.yaw + std::atan2(r(1, 0), r(0, 0)), Scalar(2 * std::numbers::pi));
  return b;
}

// Whether the footprints (z ignored) of two boxes overlap once each is grown by `margin` metres
// on every side: the separating axis test over the four edge normals of the two rectangles.
template <class Scalar>
bool footprints_overlap(const OrientedBox<Scalar>& a, const OrientedBox<Scalar>& b, Scalar margin) {
  const Scalar ca = std::cos(a.yaw), sa = std::sin(a.yaw), cb = std::cos(b.yaw),
               sb = std::sin(b.yaw);
  const Vec2<Scalar> axes[4] = {{ca, sa}, {-sa, ca}, {cb, sb}, {-sb, cb}};
  const Vec2<Scalar> d(b.centre.x() - a.centre.x(), b.centre.y() - a.centre.y());
  const Scalar ahx = a.length / 2 + margin, ahy = a.width / 2 + margin;
  const Scalar bhx = b.length / 2 + margin, bhy = b.width / 2 + margin;
  for (const Vec2<Scalar>& n : axes) {
    // Projected half widths of each rectangle onto n.
    const Scalar ra = ahx * std::abs(n.dot(axes[0])) + ahy * std::abs(n.dot(axes[1]));
    const Scalar rb = bhx * std::abs(n.dot(axes[2])) + bhy * std::abs(n.dot(axes[3]));
    if (std::abs(n.dot(d)) > ra + rb) return false;
  }
  return true;
}

}  // namespace mvp::sim
