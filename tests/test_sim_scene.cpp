// The synthetic scene: determinism, layout, lidar, rendering and masks, each against an oracle
// written here from the documented conventions (docs/SIM.md), not with the code under test.
#include <doctest/doctest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <map>
#include <numbers>
#include <string>
#include <utility>
#include <vector>

#include "mvp/camera/projection.hpp"
#include "mvp/core/detection.hpp"
#include "mvp/sim/scene.hpp"

template struct mvp::sim::OrientedBox<float>;
template struct mvp::sim::OrientedBox<double>;
template class mvp::sim::SensorRays<float>;
template class mvp::sim::SensorRays<double>;
template struct mvp::sim::Layout<float>;
template struct mvp::sim::Layout<double>;
template struct mvp::sim::Scene<float>;
template struct mvp::sim::Scene<double>;
template struct mvp::sim::Image<float>;

namespace {

using mvp::Vec3d;
using mvp::sim::OrientedBox;
constexpr double inf = std::numeric_limits<double>::infinity();
constexpr double pi = std::numbers::pi;

mvp::sim::SceneConfig config_of(std::uint64_t seed, mvp::ImageSize size = {800, 450},
                                double noise = 0.0) {
  mvp::sim::SceneConfig c;
  c.seed = seed;
  c.rig.image_size = size;
  c.lidar.range_noise_std = noise;
  return c;
}

template <class S>
std::string error_of(const mvp::sim::SceneConfig& c) {
  try {
    (void)mvp::sim::make_scene<S>(c);
  } catch (const mvp::Error& e) {
    return e.what();
  }
  return "";
}

// --- Oracles ------------------------------------------------------------------------------

// Box-local coordinates, the boxes.txt formula: d = p - c, lx = d.x cos + d.y sin,
// ly = -d.x sin + d.y cos, lz = d.z.
Vec3d local_of(const OrientedBox<double>& b, const Vec3d& p) {
  const Vec3d d = p - b.centre;
  return {d.x() * std::cos(b.yaw) + d.y() * std::sin(b.yaw),
          -d.x() * std::sin(b.yaw) + d.y() * std::cos(b.yaw), d.z()};
}
Vec3d local_dir(const OrientedBox<double>& b, const Vec3d& d) {
  return {d.x() * std::cos(b.yaw) + d.y() * std::sin(b.yaw),
          -d.x() * std::sin(b.yaw) + d.y() * std::cos(b.yaw), d.z()};
}

// Nearest t > 0 where o + t d crosses one of the six face rectangles of b (+inf if none).
double oracle_box_t(const OrientedBox<double>& b, const Vec3d& o, const Vec3d& d) {
  const Vec3d ol = local_of(b, o), dl = local_dir(b, d);
  const Vec3d h(b.length / 2, b.width / 2, b.height / 2);
  double best = inf;
  for (int k = 0; k < 3; ++k) {
    if (dl[k] == 0) continue;
    for (const double side : {-h[k], h[k]}) {
      const double t = (side - ol[k]) / dl[k];
      if (!(t > 0)) continue;
      const Vec3d p = ol + t * dl;
      bool on_face = true;
      for (int j = 0; j < 3; ++j)
        if (j != k && std::abs(p[j]) > h[j] * (1 + 1e-12)) on_face = false;
      if (on_face) best = std::min(best, t);
    }
  }
  return best;
}

struct OracleHit {
  double t = inf;
  int surface = -2;       // -1 ground, >= 0 solid index
  double second_t = inf;  // the next surface's t, to recognise near-ties
};

// Nearest surface over the ground z = 0 and the solids (ego frame, double).
OracleHit oracle_cast(const std::vector<OrientedBox<double>>& solids, const Vec3d& o,
                      const Vec3d& d) {
  OracleHit h;
  const auto offer = [&](double t, int s) {
    if (t < h.t) {
      h.second_t = h.t;
      h.t = t;
      h.surface = s;
    } else if (t < h.second_t) {
      h.second_t = t;
    }
  };
  if (d.z() < 0) offer(-o.z() / d.z(), -1);
  for (std::size_t s = 0; s < solids.size(); ++s)
    offer(oracle_box_t(solids[s], o, d), static_cast<int>(s));
  return h;
}

// The documented lidar mounting: lidar x = ego -y, lidar y = ego +x, z up.
mvp::Mat3d documented_ego_from_lidar_rotation() {
  mvp::Mat3d r;
  r << 0, 1, 0, -1, 0, 0, 0, 0, 1;
  return r;
}

template <class S>
std::vector<OrientedBox<double>> solids_of(const mvp::sim::Scene<S>& scene) {
  std::vector<OrientedBox<double>> out;
  for (const auto& o : scene.layout.objects) out.push_back(o.box.template cast<double>());
  for (const auto& w : scene.layout.walls) out.push_back(w.template cast<double>());
  return out;
}

// ego_from_cam of camera c, from the camera's public pose only.
template <class S>
mvp::Rigid3d ego_from_cam_of(const mvp::sim::Scene<S>& scene, std::size_t c) {
  return scene.ego_from_lidar.template cast<double>() *
         scene.cameras[c].cam_from_lidar.template cast<double>().inverse();
}

// Camera ray of continuous pixel (u, v) in the ego frame, t = camera depth.
template <class S>
std::pair<Vec3d, Vec3d> oracle_pixel_ray(const mvp::sim::Scene<S>& scene, std::size_t c, double u,
                                         double v) {
  const auto& m = scene.cameras[c].model;
  const Vec3d d_cam((u - double(m.cx())) / double(m.fx()), (v - double(m.cy())) / double(m.fy()),
                    1.0);
  const mvp::Rigid3d ego_from_cam = ego_from_cam_of(scene, c);
  return {ego_from_cam.translation(), ego_from_cam.rotation() * d_cam};
}

// Footprint corners (counter-clockwise) of a box grown by `margin`.
std::array<mvp::Vec2d, 4> footprint(const OrientedBox<double>& b, double margin) {
  const double hx = b.length / 2 + margin, hy = b.width / 2 + margin;
  const double c = std::cos(b.yaw), s = std::sin(b.yaw);
  std::array<mvp::Vec2d, 4> out;
  const double sx[4] = {1, -1, -1, 1}, sy[4] = {1, 1, -1, -1};
  for (int k = 0; k < 4; ++k)
    out[static_cast<std::size_t>(k)] = mvp::Vec2d(b.centre.x() + c * sx[k] * hx - s * sy[k] * hy,
                                                  b.centre.y() + s * sx[k] * hx + c * sy[k] * hy);
  return out;
}

double cross(const mvp::Vec2d& a, const mvp::Vec2d& b) {
  return a.x() * b.y() - a.y() * b.x();
}

bool in_convex(const std::array<mvp::Vec2d, 4>& poly, const mvp::Vec2d& p) {
  for (std::size_t k = 0; k < 4; ++k)
    if (cross(poly[(k + 1) % 4] - poly[k], p - poly[k]) < 0) return false;
  return true;
}

bool segments_cross(const mvp::Vec2d& a, const mvp::Vec2d& b, const mvp::Vec2d& c,
                    const mvp::Vec2d& d) {
  const double d1 = cross(b - a, c - a), d2 = cross(b - a, d - a);
  const double d3 = cross(d - c, a - c), d4 = cross(d - c, b - c);
  return ((d1 > 0) != (d2 > 0)) && ((d3 > 0) != (d4 > 0));
}

// Two convex quadrilaterals intersect iff a corner of one lies in the other or edges cross.
bool oracle_overlap(const std::array<mvp::Vec2d, 4>& p, const std::array<mvp::Vec2d, 4>& q) {
  for (const auto& a : p)
    if (in_convex(q, a)) return true;
  for (const auto& a : q)
    if (in_convex(p, a)) return true;
  for (std::size_t i = 0; i < 4; ++i)
    for (std::size_t j = 0; j < 4; ++j)
      if (segments_cross(p[i], p[(i + 1) % 4], q[j], q[(j + 1) % 4])) return true;
  return false;
}

// The lidar ray of (column k, ring b) in the lidar frame, from the documented formula.
Vec3d lidar_ray(const mvp::sim::LidarConfig& c, int k, int b) {
  const double e = c.elevations_deg[static_cast<std::size_t>(b)] * pi / 180;
  const double a = (c.azimuth_offset_deg + 360.0 * k / c.num_azimuth) * pi / 180;
  return {std::cos(e) * std::cos(a), std::cos(e) * std::sin(a), std::sin(e)};
}

// Column of a lidar-frame point: its azimuth on the documented grid.
int column_of(const mvp::sim::LidarConfig& c, const Vec3d& p) {
  const double a = std::atan2(p.y(), p.x()) * 180 / pi - c.azimuth_offset_deg;
  const double step = 360.0 / c.num_azimuth;
  const auto k = static_cast<int>(std::lround(a / step));
  return ((k % c.num_azimuth) + c.num_azimuth) % c.num_azimuth;
}

// Relative agreement that also accepts two +inf (sky).
bool near(double a, double b, double rel) {
  if (std::isinf(a) || std::isinf(b)) return a == b;
  return std::abs(a - b) <= rel * std::abs(b);
}

template <class S>
bool same_scene(const mvp::sim::Scene<S>& a, const mvp::sim::Scene<S>& b) {
  if (a.lidar.points != b.lidar.points || a.lidar.surface != b.lidar.surface) return false;
  if (a.detections.size() != b.detections.size()) return false;
  for (std::size_t i = 0; i < a.detections.size(); ++i) {
    const auto &p = a.detections[i], &q = b.detections[i];
    if (p.camera != q.camera || p.class_id != q.class_id || p.score != q.score ||
        !(p.mask == q.mask))
      return false;
  }
  for (std::size_t c = 0; c < a.images.size(); ++c) {
    if (!(a.images[c].labels == b.images[c].labels)) return false;
    // Bitwise, +inf included.
    if (a.images[c].depth.pixels != b.images[c].depth.pixels) return false;
  }
  return true;
}

}  // namespace

// --- Configuration ----------------------------------------------------------------------

TEST_CASE("sim classes are the nuScenes classes of ClassList, in order") {
  const auto names = mvp::ClassList::nuscenes();
  REQUIRE(names.size() == mvp::sim::class_specs.size());
  for (std::size_t k = 0; k < names.size(); ++k) CHECK(mvp::sim::class_specs[k].name == names[k]);
}

TEST_CASE_TEMPLATE("SceneConfig rejects bad fields, naming them", S, float, double) {
  auto c = config_of(0, {64, 36});
  SUBCASE("objects") {
    c.layout.num_objects = -1;
    CHECK(error_of<S>(c).find("num_objects = -1") != std::string::npos);
  }
  SUBCASE("distances") {
    c.layout.min_distance = 30;
    c.layout.max_distance = 10;
    CHECK(error_of<S>(c).find("distance range") != std::string::npos);
  }
  SUBCASE("lidar range") {
    c.lidar.max_range = 0.5;
    CHECK(error_of<S>(c).find("LidarConfig: range") != std::string::npos);
  }
  SUBCASE("elevation") {
    c.lidar.elevations_deg = {95};
    CHECK(error_of<S>(c).find("elevations_deg[0] = 95") != std::string::npos);
  }
  SUBCASE("noise") {
    c.lidar.range_noise_std = -1;
    CHECK(error_of<S>(c).find("range_noise_std = -1") != std::string::npos);
  }
  SUBCASE("image") {
    c.rig.image_size = {0, 10};
    CHECK(error_of<S>(c).find("image_size = 0x10") != std::string::npos);
  }
  SUBCASE("fov") {
    c.rig.cameras[2].hfov_deg = 180;
    CHECK(error_of<S>(c).find("CAM_BACK_RIGHT) hfov_deg = 180") != std::string::npos);
  }
  SUBCASE("dilation") {
    c.detection.mask_dilation_px = -2;
    CHECK(error_of<S>(c).find("mask_dilation_px = -2") != std::string::npos);
  }
  SUBCASE("erosion") {
    c.detection.mask_erosion_px = 65;
    CHECK(error_of<S>(c).find("mask_erosion_px = 65") != std::string::npos);
  }
  SUBCASE("shift") {
    c.detection.mask_shift_px = {3, -70};
    CHECK(error_of<S>(c).find("mask_shift_px = (3, -70)") != std::string::npos);
  }
  SUBCASE("class id of a given layout") {
    mvp::sim::Layout<double> layout;
    layout.objects.push_back({OrientedBox<double>{Vec3d(10, 0, 1), 1, 1, 2, 0}, 10, false});
    try {
      (void)mvp::sim::make_scene<S>(c, layout);
      FAIL("no error");
    } catch (const mvp::Error& e) {
      CHECK(std::string(e.what()).find("class id 10") != std::string::npos);
    }
  }
}

// --- Determinism ---------------------------------------------------------------------------

TEST_CASE_TEMPLATE("same seed gives the identical scene, another seed another", S, float, double) {
  for (const std::uint64_t seed : {0ull, 7ull}) {
    const auto c = config_of(seed, {400, 225}, 0.02);
    const auto a = mvp::sim::make_scene<S>(c), b = mvp::sim::make_scene<S>(c);
    CHECK(same_scene(a, b));
    const auto other = mvp::sim::make_scene<S>(config_of(seed + 1, {400, 225}, 0.02));
    CHECK_FALSE(same_scene(a, other));
    CHECK(a.layout.objects[0].box.centre != other.layout.objects[0].box.centre);
  }
}

TEST_CASE("float and double scenes share the layout and almost all lidar returns") {
  const auto c = config_of(3, {400, 225});
  const auto f = mvp::sim::make_scene<float>(c);
  const auto d = mvp::sim::make_scene<double>(c);
  REQUIRE(f.num_objects() == d.num_objects());
  for (std::size_t i = 0; i < f.num_objects(); ++i) {
    CHECK(f.layout.objects[i].class_id == d.layout.objects[i].class_id);
    CHECK((f.layout.objects[i].box.centre.template cast<double>() - d.layout.objects[i].box.centre)
              .norm() < 1e-5);
  }
  // Rays that graze an edge may hit in one precision and miss in the other.
  const double n_f = double(f.lidar.size()), n_d = double(d.lidar.size());
  CHECK(std::abs(n_f - n_d) <= 0.001 * n_d);
}

// --- Layout --------------------------------------------------------------------------------

TEST_CASE("layout: sizes, ranges, no overlaps, nothing behind a wall") {
  for (const std::uint64_t seed : {0ull, 1ull, 2ull, 3ull}) {
    const mvp::sim::LayoutConfig config;
    const Vec3d lidar = mvp::sim::LidarConfig{}.position_ego;
    const auto layout = mvp::sim::make_layout(config, seed, lidar);
    CHECK(layout.objects.size() == static_cast<std::size_t>(config.num_objects));
    CHECK(layout.walls.size() == static_cast<std::size_t>(config.num_walls));
    std::vector<std::array<mvp::Vec2d, 4>> feet;
    std::vector<OrientedBox<double>> boxes;
    for (const auto& o : layout.objects) {
      REQUIRE(o.class_id >= 0);
      REQUIRE(o.class_id < mvp::sim::num_classes);
      const auto& spec = mvp::sim::class_specs[static_cast<std::size_t>(o.class_id)];
      const double j = config.size_jitter + 1e-12;
      CHECK(std::abs(o.box.length / spec.length - 1) <= j);
      CHECK(std::abs(o.box.width / spec.width - 1) <= j);
      CHECK(std::abs(o.box.height / spec.height - 1) <= j);
      CHECK(o.box.centre.z() == doctest::Approx(o.box.height / 2));
      const double r = std::hypot(o.box.centre.x() - lidar.x(), o.box.centre.y() - lidar.y());
      CHECK(r >= config.min_distance);
      CHECK(r <= config.max_distance);
      boxes.push_back(o.box);
    }
    for (const auto& w : layout.walls) boxes.push_back(w);
    for (const auto& b : boxes) feet.push_back(footprint(b, config.min_gap / 2 - 1e-9));
    const auto ego = footprint(config.ego_box, config.min_gap / 2 - 1e-9);
    for (std::size_t i = 0; i < feet.size(); ++i) {
      CHECK_FALSE(oracle_overlap(feet[i], ego));
      for (std::size_t k = 0; k < i; ++k) CHECK_FALSE(oracle_overlap(feet[i], feet[k]));
    }
    // Objects of step 3 are not hidden behind a wall: sample the segment lidar -> centre.
    std::size_t near_wall = 0;
    for (const auto& o : layout.objects) {
      if (o.near_wall) {
        ++near_wall;
        continue;
      }
      for (int s = 1; s < 400; ++s) {
        const Vec3d p = lidar + (o.box.centre - lidar) * (s / 400.0);
        for (const auto& w : layout.walls) {
          const Vec3d l = local_of(w, p);
          CHECK_FALSE((std::abs(l.x()) < w.length / 2 && std::abs(l.y()) < w.width / 2 &&
                       std::abs(l.z()) < w.height / 2));
        }
      }
    }
    CHECK(near_wall >= layout.walls.size());  // at least one in front of each wall
  }
}

TEST_CASE("footprints_overlap agrees with a polygon intersection oracle") {
  mvp::SplitMix64 rng(11);
  const auto u = [&](double lo, double hi) { return lo + (hi - lo) * rng.uniform01(); };
  int overlaps = 0;
  for (int i = 0; i < 5000; ++i) {
    const OrientedBox<double> a{Vec3d(u(-3, 3), u(-3, 3), 0), u(0.3, 4), u(0.3, 4), 1, u(-4, 4)};
    const OrientedBox<double> b{Vec3d(u(-3, 3), u(-3, 3), 0), u(0.3, 4), u(0.3, 4), 1, u(-4, 4)};
    const double margin = i % 2 ? 0.0 : 0.25;
    const bool want = oracle_overlap(footprint(a, margin), footprint(b, margin));
    CHECK(mvp::sim::footprints_overlap(a, b, margin) == want);
    overlaps += want;
  }
  CHECK(overlaps > 500);  // both outcomes are exercised
  CHECK(overlaps < 4500);
}

TEST_CASE_TEMPLATE("box_lidar: the lidar-frame box has the transformed corners", S, float, double) {
  const auto scene = mvp::sim::make_scene<S>(config_of(5, {64, 36}));
  const mvp::Mat3d r = documented_ego_from_lidar_rotation();
  const Vec3d t = mvp::sim::LidarConfig{}.position_ego;
  const double tol = std::is_same_v<S, float> ? 1e-4 : 1e-9;
  for (std::size_t o = 0; o < scene.num_objects(); ++o) {
    const auto corners_ego = scene.layout.objects[o].box.template cast<double>().corners();
    const auto corners_lidar = scene.box_lidar(o).template cast<double>().corners();
    for (std::size_t k = 0; k < 8; ++k)
      CHECK((r.transpose() * (corners_ego[k] - t) - corners_lidar[k]).norm() < tol);
  }
}

// --- Lidar ---------------------------------------------------------------------------------

TEST_CASE_TEMPLATE("lidar: the documented mounting, ring order and field ranges", S, float,
                   double) {
  const auto scene = mvp::sim::make_scene<S>(config_of(1, {64, 36}));
  CHECK((scene.ego_from_lidar.rotation().template cast<double>() -
         documented_ego_from_lidar_rotation())
            .cwiseAbs()
            .maxCoeff() == 0);
  const auto& cfg = scene.config.lidar;
  REQUIRE(cfg.elevations_deg.size() == 32);
  CHECK(cfg.elevations_deg.front() == doctest::Approx(-30.67));
  CHECK(cfg.elevations_deg.back() == doctest::Approx(10.67));
  const auto cloud = scene.cloud();
  REQUIRE(cloud.num_fields() == 5);
  int last_column = -1, last_ring = -1;
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    const float intensity = cloud.field(i, 3), ring = cloud.field(i, 4);
    CHECK(intensity >= 0);
    CHECK(intensity <= 255);
    CHECK(intensity == std::floor(intensity));
    REQUIRE(ring == std::floor(ring));
    const int b = static_cast<int>(ring);
    REQUIRE(b >= 0);
    REQUIRE(b < 32);
    const Vec3d p = cloud.xyz(i).template cast<double>();
    const double elevation = std::atan2(p.z(), std::hypot(p.x(), p.y())) * 180 / pi;
    CHECK(elevation ==
          doctest::Approx(cfg.elevations_deg[static_cast<std::size_t>(b)]).epsilon(1e-4));
    const double range = p.norm();
    CHECK(range >= cfg.min_range);
    CHECK(range <= cfg.max_range + 1e-3);
    // Ray order: by column, then ring.
    const int k = column_of(cfg, p);
    CHECK((k > last_column || (k == last_column && b > last_ring)));
    last_column = k;
    last_ring = b;
  }
}

TEST_CASE_TEMPLATE("lidar: every point lies on the surface it is recorded to hit", S, float,
                   double) {
  for (const std::uint64_t seed : {0ull, 4ull}) {
    const auto scene = mvp::sim::make_scene<S>(config_of(seed, {64, 36}));
    const auto solids = solids_of(scene);
    const mvp::Mat3d r = documented_ego_from_lidar_rotation();
    const Vec3d t = scene.config.lidar.position_ego;
    const auto cloud = scene.cloud();
    // float32 coordinates at <= 100 m: ~4 um rounding; float casting adds ~1e-5 relative.
    const double tol = std::is_same_v<S, float> ? 2e-3 : 1e-4;
    std::size_t ground = 0, objects = 0, walls = 0;
    for (std::size_t i = 0; i < cloud.size(); ++i) {
      const Vec3d p = r * cloud.xyz(i).template cast<double>() + t;
      const int s = scene.lidar.surface[i];
      CHECK(scene.point_object[i] ==
            (s >= 0 && static_cast<std::size_t>(s) < scene.num_objects() ? s : -1));
      if (s == -1) {
        CHECK(std::abs(p.z()) < tol);
        ++ground;
        continue;
      }
      REQUIRE(s >= 0);
      REQUIRE(static_cast<std::size_t>(s) < solids.size());
      const auto& b = solids[static_cast<std::size_t>(s)];
      const Vec3d l = local_of(b, p), h(b.length / 2, b.width / 2, b.height / 2);
      const Vec3d gap = h - l.cwiseAbs();  // >= 0 inside; 0 on a face
      CHECK(gap.minCoeff() > -tol);
      CHECK(gap.minCoeff() < tol);
      ++(static_cast<std::size_t>(s) < scene.num_objects() ? objects : walls);
    }
    CHECK(ground > 10000);
    CHECK(objects > 2000);
    CHECK(walls > 1000);
  }
}

TEST_CASE_TEMPLATE("lidar: each ray's return is the nearest surface of a brute-force oracle", S,
                   float, double) {
  const auto scene = mvp::sim::make_scene<S>(config_of(2, {64, 36}));
  const auto& cfg = scene.config.lidar;
  const auto solids = solids_of(scene);
  const mvp::Mat3d r = documented_ego_from_lidar_rotation();
  const auto cloud = scene.cloud();
  std::map<std::pair<int, int>, std::size_t> point_of_ray;  // (column, ring) -> point
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    const auto key = std::make_pair(column_of(cfg, cloud.xyz(i).template cast<double>()),
                                    static_cast<int>(cloud.field(i, 4)));
    CHECK(point_of_ray.count(key) == 0);
    point_of_ray[key] = i;
  }
  const double tol = std::is_same_v<S, float> ? 2e-3 : 1e-4;
  std::size_t checked = 0, near_ties = 0;
  for (int k = 0; k < cfg.num_azimuth; k += 3) {
    for (int b = 0; b < 32; ++b) {
      const Vec3d d = r * lidar_ray(cfg, k, b);
      const OracleHit want = oracle_cast(solids, cfg.position_ego, d);
      const bool in_range = want.t >= cfg.min_range && want.t <= cfg.max_range;
      // A ray within float precision of an edge or of the range limits may go either way.
      if (want.second_t - want.t < tol || std::abs(want.t - cfg.min_range) < tol ||
          std::abs(want.t - cfg.max_range) < tol) {
        ++near_ties;
        continue;
      }
      const auto it = point_of_ray.find({k, b});
      REQUIRE((it != point_of_ray.end()) == in_range);
      if (!in_range) continue;
      ++checked;
      CHECK(scene.lidar.surface[it->second] == want.surface);
      // float32 coordinates: ~1e-7 relative; float ray casting adds a few 1e-7.
      CHECK(near(cloud.xyz(it->second).template cast<double>().norm(), want.t, 2e-6));
    }
  }
  CHECK(checked > 8000);
  CHECK(near_ties < 20);
}

TEST_CASE_TEMPLATE("lidar: point count of the default sweep", S, float, double) {
  // 32 x 1084 = 34,688 rays; the rings below about -1.3 degrees reach the ground within 100 m
  // (23 of 32), the upper rings return only from objects and walls. Measured 28.1k to 29.4k on
  // seeds 0..3; the band leaves room for other layouts, not for a lost ring (-1084).
  for (const std::uint64_t seed : {0ull, 1ull, 2ull}) {
    const auto scene = mvp::sim::make_scene<S>(config_of(seed, {64, 36}, 0.02));
    CHECK(scene.lidar.num_rays == 34688);
    CHECK(scene.lidar.size() >= 26000);
    CHECK(scene.lidar.size() <= 32000);
  }
}

TEST_CASE_TEMPLATE("lidar: range noise is seeded, Gaussian and along the ray", S, float, double) {
  const double sigma = 0.02;
  const auto exact = mvp::sim::make_scene<S>(config_of(6, {64, 36}, 0.0));
  const auto noisy = mvp::sim::make_scene<S>(config_of(6, {64, 36}, sigma));
  REQUIRE(exact.lidar.size() == noisy.lidar.size());
  CHECK(exact.lidar.surface == noisy.lidar.surface);
  double sum = 0, sum2 = 0, worst = 0;
  const auto a = exact.cloud(), b = noisy.cloud();
  for (std::size_t i = 0; i < a.size(); ++i) {
    const Vec3d p = a.xyz(i).template cast<double>(), q = b.xyz(i).template cast<double>();
    CHECK((p.normalized() - q.normalized()).norm() < 1e-6);  // same ray
    CHECK(a.field(i, 4) == b.field(i, 4));
    const double e = q.norm() - p.norm();
    sum += e;
    sum2 += e * e;
    worst = std::max(worst, std::abs(e));
  }
  const double n = double(a.size()), mean = sum / n, sd = std::sqrt(sum2 / n - mean * mean);
  // ~29k draws: the mean's standard error is 1.2e-4 m, the sd's 0.4 %.
  CHECK(std::abs(mean) < 6e-4);
  CHECK(std::abs(sd / sigma - 1) < 0.03);  // (doctest::Approx would add an absolute 0.03)
  CHECK(worst < 6 * sigma);
}

// --- Rendering -----------------------------------------------------------------------------

TEST_CASE_TEMPLATE("render: label and depth images equal an independent ray cast", S, float,
                   double) {
  const auto scene = mvp::sim::make_scene<S>(config_of(0, {800, 450}));
  const auto solids = solids_of(scene);
  // Depth is stored as float32; float rays add ~1e-6 relative, more at grazing ground pixels.
  const double tol = std::is_same_v<S, float> ? 2e-4 : 2e-6;
  mvp::SplitMix64 rng(99);
  std::size_t sky = 0, objects = 0, checked = 0, near_ties = 0;
  for (std::size_t c = 0; c < scene.cameras.size(); ++c) {
    const auto& img = scene.images[c];
    const mvp::ImageSize size = scene.cameras[c].size;
    REQUIRE(img.labels.size == size);
    REQUIRE(img.depth.size == size);
    for (int i = 0; i < 3000; ++i) {
      const int x = static_cast<int>(rng.uniform_below(static_cast<std::uint32_t>(size.width)));
      const int y = static_cast<int>(rng.uniform_below(static_cast<std::uint32_t>(size.height)));
      const auto [o, d] = oracle_pixel_ray(scene, c, x + 0.5, y + 0.5);
      const OracleHit want = oracle_cast(solids, o, d);
      const double got = img.depth(x, y);
      // depth_at at the pixel centre is what the image holds (same ray, same caster).
      const S at = scene.depth_at(c, S(x) + S(0.5), S(y) + S(0.5));
      CHECK(near(static_cast<float>(at), got, 1e-6));
      if (want.surface == -2) {
        CHECK(got == inf);
        ++sky;
        continue;
      }
      CHECK(near(got, want.t, tol));
      if (want.second_t - want.t < tol * want.t) {
        ++near_ties;
        continue;
      }
      const int want_label =
          want.surface >= 0 && static_cast<std::size_t>(want.surface) < scene.num_objects()
              ? want.surface + 1
              : 0;
      CHECK(int(img.labels(x, y)) == want_label);
      CHECK(scene.label_at(c, S(x) + S(0.5), S(y) + S(0.5)) == want_label);
      objects += want_label > 0;
      ++checked;
    }
  }
  MESSAGE("sky ", sky, ", checked ", checked, " (objects ", objects, "), near ties ", near_ties);
  CHECK(sky > 1000);      // the upper part of every image
  CHECK(objects > 300);   // the objects take a few percent of the pixels
  CHECK(near_ties < 10);  // pixels within float precision of an edge
  CHECK(checked > 9000);
}

TEST_CASE_TEMPLATE("render: lidar points land on pixels of their own surface and depth", S, float,
                   double) {
  const auto scene = mvp::sim::make_scene<S>(config_of(1, {1600, 900}));
  std::vector<mvp::ProjectionBuffer<S>> buffers;
  mvp::project_points(scene.cloud(), scene.cameras, buffers);
  const double tol = std::is_same_v<S, float> ? 2e-3 : 1e-4;  // metres, as for the points
  std::size_t projected = 0, visible = 0, same_label = 0, object_points = 0, own_object = 0,
              depth_checked = 0, depth_ok = 0;
  for (std::size_t c = 0; c < scene.cameras.size(); ++c) {
    const auto& img = scene.images[c];
    const mvp::ImageSize size = scene.cameras[c].size;
    for (const auto& p : buffers[c].points()) {
      ++projected;
      const double z = p.depth;
      const double exact = scene.depth_at(c, p.u, p.v);
      // The point is a surface point on the camera ray of (u, v): the first surface along
      // that ray can be nearer (occlusion) but never farther.
      CHECK(exact <= z * (1 + 1e-5) + tol);
      if (std::abs(exact - z) > tol + 1e-5 * z) continue;  // occluded for the camera
      ++visible;
      const int x = mvp::pixel_of(p.u), y = mvp::pixel_of(p.v);
      const int label = scene.point_object[static_cast<std::size_t>(p.index)] + 1;
      const bool match = img.labels(x, y) == label;
      same_label += match;
      if (label > 0) {
        ++object_points;
        own_object += match;
      }
      // Depth at the pixel centre vs the point's depth: on a plane, 1/depth is affine in
      // (u, v), so the two differ by at most half the inverse-depth steps to the neighbours.
      if (!match || x < 1 || y < 1 || x + 1 >= size.width || y + 1 >= size.height) continue;
      const double inv_d = 1 / double(img.depth(x, y));
      double gx = 0, gy = 0;
      for (const int s : {-1, 1}) {
        gx = std::max(gx, std::abs(1 / double(img.depth(x + s, y)) - inv_d));
        gy = std::max(gy, std::abs(1 / double(img.depth(x, y + s)) - inv_d));
      }
      ++depth_checked;
      depth_ok += std::abs(1 / z - inv_d) <= 0.5 * (gx + gy) * 1.01 + 1e-6 * inv_d;
    }
  }
  MESSAGE("projected ", projected, ", visible ", visible, ", label match ", same_label,
          ", object points on own label ", own_object, "/", object_points, ", depth ", depth_ok,
          "/", depth_checked);
  // Measured on this seed: 96.8 % visible, 99.94 % label match, 99.85 % of object points on
  // their own object, 100 % depth agreement. The lidar sits 0.3-1.7 m from each camera, so a
  // few percent of its points are hidden from the camera (parallax: e.g. the ground behind a
  // low object, seen from the higher lidar).
  CHECK(visible > 0.93 * double(projected));
  // A visible point's pixel centre is <= 0.71 px away: only points within a pixel of a
  // silhouette may fall on a neighbouring surface's pixel.
  CHECK(same_label > 0.995 * double(visible));
  CHECK(own_object > 0.99 * double(object_points));
  // May fail only where the neighbourhood spans two faces (box edges, sky).
  CHECK(depth_ok > 0.995 * double(depth_checked));
}

TEST_CASE_TEMPLATE("render: each camera sees an object on its optical axis at the image centre", S,
                   float, double) {
  auto config = config_of(0, {1600, 900});
  mvp::sim::Layout<double> layout;
  for (const auto& cam : config.rig.cameras) {
    const double psi = cam.yaw_deg * pi / 180;
    const Vec3d axis(std::cos(psi), std::sin(psi), 0);
    // A 2 x 2 x 3 m box squarely facing the camera, its front face 19 m ahead.
    OrientedBox<double> box{cam.position_ego + 20 * axis, 2, 2, 3, psi};
    box.centre.z() = 1.5;
    layout.objects.push_back({box, 0, false});
  }
  for (const auto& cam : config.rig.cameras) {
    // A cone 20 m ahead and 4 m to the camera's right (forward x up = right).
    const double psi = cam.yaw_deg * pi / 180;
    const Vec3d axis(std::cos(psi), std::sin(psi), 0), right(std::sin(psi), -std::cos(psi), 0);
    OrientedBox<double> cone{cam.position_ego + 20 * axis + 4 * right, 0.4, 0.4, 1, 0};
    cone.centre.z() = 0.5;
    layout.objects.push_back({cone, 8, false});
  }
  const auto scene = mvp::sim::make_scene<S>(config, layout);
  REQUIRE(scene.cameras.size() == 6);
  CHECK(scene.camera_names[0] == "CAM_FRONT");
  CHECK(scene.camera_names[3] == "CAM_BACK");
  for (std::size_t c = 0; c < 6; ++c) {
    const auto& img = scene.images[c];
    // The optical axis meets the image at (800, 450), the corner of four centre pixels.
    for (const auto& [x, y] : {std::pair{799, 449}, {800, 449}, {799, 450}, {800, 450}}) {
      CHECK(int(img.labels(x, y)) == int(c) + 1);
      CHECK(img.depth(x, y) == doctest::Approx(19.0).epsilon(1e-5));
    }
    // The silhouette is symmetric about the centre column.
    const mvp::Detection* det = nullptr;
    for (std::size_t i = 0; i < scene.detections.size(); ++i)
      if (scene.detections[i].camera == int(c) &&
          scene.detection_truth[i].object_id == static_cast<std::int32_t>(c))
        det = &scene.detections[i];
    REQUIRE(det != nullptr);
    CHECK(det->mask.box().x0 + det->mask.box().x1 == 1600);
    // The cone to the right is right of the centre column, below the horizon row.
    std::size_t cone_pixels = 0;
    for (int y = 0; y < 900; ++y)
      for (int x = 0; x < 1600; ++x)
        if (img.labels(x, y) == c + 7) {
          ++cone_pixels;
          CHECK(x > 800);
          CHECK(y > 450);
        }
    CHECK(cone_pixels > 100);
    // The pose itself: a proper rotation with y down and z along the yaw.
    const mvp::Mat3d r = ego_from_cam_of(scene, c).rotation();
    const double psi = config.rig.cameras[c].yaw_deg * pi / 180;
    CHECK((r.col(2) - Vec3d(std::cos(psi), std::sin(psi), 0)).norm() < 1e-6);
    CHECK((r.col(1) - Vec3d(0, 0, -1)).norm() < 1e-6);
    CHECK(r.determinant() == doctest::Approx(1.0));
    // The camera opposite does not see it.
    const auto& back = scene.images[(c + 3) % 6].labels.pixels;
    CHECK(std::count(back.begin(), back.end(), std::uint16_t(c + 1)) == 0);
  }
  // The FRONT object in the lidar frame (x right, y forward): straight ahead of the lidar.
  const auto front = scene.box_lidar(0).template cast<double>();
  const double tol = std::is_same_v<S, float> ? 1e-5 : 1e-12;
  CHECK(std::abs(front.centre.x()) < tol);
  CHECK(front.centre.y() == doctest::Approx(21.70 - 0.94));
  CHECK(front.centre.z() == doctest::Approx(1.5 - 1.84));
  CHECK(std::abs(std::remainder(front.yaw - pi / 2, 2 * pi)) < tol);
}

// --- Detections ----------------------------------------------------------------------------

TEST_CASE_TEMPLATE("detections: masks are the label image regions, scores in (0.3, 1)", S, float,
                   double) {
  for (const std::uint64_t seed : {0ull, 1ull}) {
    auto config = config_of(seed, {400, 225});
    config.detection.min_mask_pixels = 8;
    const auto scene = mvp::sim::make_scene<S>(config);
    REQUIRE(scene.detections.size() == scene.detection_truth.size());
    int last_camera = -1;
    float last_score = 2;
    for (std::size_t c = 0; c < scene.cameras.size(); ++c) {
      const auto& labels = scene.images[c].labels;
      std::vector<std::size_t> area(scene.num_objects() + 1, 0);
      for (const auto v : labels.pixels) ++area[v];
      std::vector<bool> detected(scene.num_objects(), false);
      for (std::size_t i = 0; i < scene.detections.size(); ++i) {
        const auto& det = scene.detections[i];
        if (det.camera != int(c)) continue;
        const auto object = scene.detection_truth[i].object_id;
        REQUIRE(object >= 0);
        REQUIRE(static_cast<std::size_t>(object) < scene.num_objects());
        detected[static_cast<std::size_t>(object)] = true;
        CHECK(det.class_id == scene.layout.objects[static_cast<std::size_t>(object)].class_id);
        CHECK(det.score > 0.3f);
        CHECK(det.score < 1.0f);
        CHECK(det.mask.image_size() == labels.size);
        CHECK(det.mask.num_pixels() == area[static_cast<std::size_t>(object) + 1]);
        CHECK(scene.detection_truth[i].visible_pixels == det.mask.num_pixels());
        std::size_t mismatches = 0;
        for (int y = 0; y < labels.size.height; ++y)
          for (int x = 0; x < labels.size.width; ++x)
            mismatches += det.mask.contains(x, y) != (labels(x, y) == object + 1);
        CHECK(mismatches == 0);
        // Camera by camera, descending score.
        CHECK(det.camera >= last_camera);
        if (det.camera == last_camera) CHECK(det.score <= last_score);
        last_camera = det.camera;
        last_score = det.score;
      }
      // Every object with enough visible pixels is detected, no other.
      for (std::size_t o = 0; o < scene.num_objects(); ++o)
        CHECK(detected[o] == (area[o + 1] >= 8));
    }
  }
}

TEST_CASE("detections: the default scene has about 80 masks over the six cameras") {
  // Measured 62-85 (mean 77) on seeds 0..5: occlusion hides about a quarter of the 100 objects.
  for (const std::uint64_t seed : {0ull, 1ull}) {
    const auto scene = mvp::sim::make_scene<float>(config_of(seed, {1600, 900}));
    CHECK(scene.detections.size() >= 60);
    CHECK(scene.detections.size() <= 100);
    std::vector<int> per_camera(6, 0);
    for (const auto& d : scene.detections) ++per_camera[static_cast<std::size_t>(d.camera)];
    for (const int n : per_camera) CHECK(n >= 3);
  }
}

TEST_CASE("dilate_mask equals a brute-force square dilation, clipped to the image") {
  const mvp::ImageSize size{40, 30};
  mvp::SplitMix64 rng(5);
  for (int trial = 0; trial < 30; ++trial) {
    std::vector<std::uint8_t> bits(static_cast<std::size_t>(size.width * size.height), 0);
    // A few random rectangles, some touching the border.
    for (int r = 0; r < 3; ++r) {
      const int x0 = static_cast<int>(rng.uniform_below(40)),
                y0 = static_cast<int>(rng.uniform_below(30));
      const int w = 1 + static_cast<int>(rng.uniform_below(8)),
                h = 1 + static_cast<int>(rng.uniform_below(8));
      for (int y = y0; y < std::min(30, y0 + h); ++y)
        for (int x = x0; x < std::min(40, x0 + w); ++x)
          bits[static_cast<std::size_t>(y * 40 + x)] = 1;
    }
    const auto mask = mvp::InstanceMask::from_binary(bits.data(), size, 40);
    for (const int radius : {0, 1, 3}) {
      const auto grown = mvp::sim::dilate_mask(mask, radius);
      for (int y = 0; y < 30; ++y)
        for (int x = 0; x < 40; ++x) {
          bool want = false;
          for (int dy = -radius; dy <= radius; ++dy)
            for (int dx = -radius; dx <= radius; ++dx) {
              const int xs = x + dx, ys = y + dy;
              if (xs >= 0 && xs < 40 && ys >= 0 && ys < 30 &&
                  bits[static_cast<std::size_t>(ys * 40 + xs)])
                want = true;
            }
          CHECK(grown.contains(x, y) == want);
        }
    }
  }
  CHECK_THROWS_AS((void)mvp::sim::dilate_mask(mvp::InstanceMask{}, -1), mvp::Error);
}

namespace {

// A few random rectangles on a 40 x 30 bitmap, some touching the image border.
std::vector<std::uint8_t> random_rectangles(mvp::SplitMix64& rng) {
  std::vector<std::uint8_t> bits(40 * 30, 0);
  for (int r = 0; r < 3; ++r) {
    const int x0 = static_cast<int>(rng.uniform_below(40)),
              y0 = static_cast<int>(rng.uniform_below(30));
    const int w = 1 + static_cast<int>(rng.uniform_below(14)),
              h = 1 + static_cast<int>(rng.uniform_below(12));
    for (int y = y0; y < std::min(30, y0 + h); ++y)
      for (int x = x0; x < std::min(40, x0 + w); ++x)
        bits[static_cast<std::size_t>(y * 40 + x)] = 1;
  }
  return bits;
}

}  // namespace

TEST_CASE("erode_mask equals a brute-force square erosion; beyond the image counts as mask") {
  const mvp::ImageSize size{40, 30};
  mvp::SplitMix64 rng(6);
  for (int trial = 0; trial < 30; ++trial) {
    const std::vector<std::uint8_t> bits = random_rectangles(rng);
    const auto in = [&](int x, int y) {
      if (x < 0 || y < 0 || x >= 40 || y >= 30) return true;  // OpenCV's default border
      return bits[static_cast<std::size_t>(y * 40 + x)] != 0;
    };
    const auto mask = mvp::InstanceMask::from_binary(bits.data(), size, 40);
    for (const int radius : {0, 1, 2, 4}) {
      const auto eroded = mvp::sim::erode_mask(mask, radius);
      for (int y = 0; y < 30; ++y)
        for (int x = 0; x < 40; ++x) {
          bool want = in(x, y);
          for (int dy = -radius; dy <= radius; ++dy)
            for (int dx = -radius; dx <= radius; ++dx) want = want && in(x + dx, y + dy);
          CAPTURE(trial);
          CAPTURE(radius);
          CHECK(eroded.contains(x, y) == want);
        }
    }
  }
  CHECK_THROWS_AS((void)mvp::sim::erode_mask(mvp::InstanceMask{}, -1), mvp::Error);
}

TEST_CASE("shift_mask moves every pixel by the offset and clips to the image") {
  const mvp::ImageSize size{40, 30};
  mvp::SplitMix64 rng(8);
  for (int trial = 0; trial < 20; ++trial) {
    const std::vector<std::uint8_t> bits = random_rectangles(rng);
    const auto mask = mvp::InstanceMask::from_binary(bits.data(), size, 40);
    for (const mvp::sim::PixelShift shift :
         {mvp::sim::PixelShift{0, 0}, {3, 0}, {0, -2}, {-5, 4}, {45, 0}}) {
      const auto moved = mvp::sim::shift_mask(mask, shift);
      for (int y = 0; y < 30; ++y)
        for (int x = 0; x < 40; ++x) {
          const int xs = x - shift.dx, ys = y - shift.dy;
          const bool want = xs >= 0 && ys >= 0 && xs < 40 && ys < 30 &&
                            bits[static_cast<std::size_t>(ys * 40 + xs)] != 0;
          CHECK(moved.contains(x, y) == want);
        }
    }
  }
}

TEST_CASE("detections: erosion and shift apply after dilation, in that order") {
  auto config = config_of(2, {400, 225});
  config.detection.min_mask_pixels = 8;
  const auto exact = mvp::sim::make_scene<double>(config);
  config.detection.mask_dilation_px = 2;
  config.detection.mask_erosion_px = 1;
  config.detection.mask_shift_px = {3, -1};
  const auto changed = mvp::sim::make_scene<double>(config);
  // Every mask is exactly the composition; objects whose mask vanishes are not detected.
  std::size_t j = 0;
  for (std::size_t i = 0; i < exact.detections.size(); ++i) {
    const auto want = mvp::sim::shift_mask(
        mvp::sim::erode_mask(mvp::sim::dilate_mask(exact.detections[i].mask, 2), 1), {3, -1});
    if (want.empty()) continue;
    REQUIRE(j < changed.detections.size());
    CHECK(changed.detection_truth[j].object_id == exact.detection_truth[i].object_id);
    CHECK(changed.detections[j].mask == want);
    ++j;
  }
  CHECK(j == changed.detections.size());
  CHECK(j > 10);
  // Erosion alone can remove thin masks entirely; those objects are not detected.
  config.detection.mask_dilation_px = 0;
  config.detection.mask_shift_px = {};
  config.detection.mask_erosion_px = 3;
  const auto eroded = mvp::sim::make_scene<double>(config);
  CHECK(eroded.detections.size() < exact.detections.size());
  for (const auto& d : eroded.detections) CHECK(!d.mask.empty());
}

TEST_CASE("detections: mask_dilation_px grows every mask by exactly that dilation") {
  auto config = config_of(2, {400, 225});
  config.detection.min_mask_pixels = 8;
  const auto exact = mvp::sim::make_scene<double>(config);
  config.detection.mask_dilation_px = 2;
  const auto grown = mvp::sim::make_scene<double>(config);
  REQUIRE(exact.detections.size() == grown.detections.size());
  for (std::size_t i = 0; i < exact.detections.size(); ++i) {
    // Dilation does not change scores (visible pixels are counted before it), so the order.
    CHECK(exact.detection_truth[i].object_id == grown.detection_truth[i].object_id);
    CHECK(grown.detections[i].mask == mvp::sim::dilate_mask(exact.detections[i].mask, 2));
    CHECK(grown.detections[i].mask.num_pixels() > exact.detections[i].mask.num_pixels());
  }
}

// --- Bleed ---------------------------------------------------------------------------------

namespace {

// Lidar points of `surface_pred` surfaces whose projection falls in detection i's mask.
template <class S, class Pred>
std::size_t frustum_count(const mvp::sim::Scene<S>& scene,
                          const std::vector<mvp::ProjectionBuffer<S>>& buffers, std::size_t i,
                          Pred surface_pred) {
  const auto& det = scene.detections[i];
  std::size_t n = 0;
  for (const auto& p : buffers[static_cast<std::size_t>(det.camera)].points())
    if (det.mask.contains(mvp::pixel_of(p.u), mvp::pixel_of(p.v)) &&
        surface_pred(scene.lidar.surface[static_cast<std::size_t>(p.index)]))
      ++n;
  return n;
}

}  // namespace

TEST_CASE_TEMPLATE("bleed: a pedestrian in front of a wall has wall points in its frustum", S,
                   float, double) {
  // Pedestrian 8 m ahead, wall facade 20 m ahead. The lidar (1.84 m high) looks over the head
  // onto the wall band z ~ 1.66..2.30 m that the lower FRONT camera (1.51 m) sees hidden behind
  // the head: rings at -0.02 and +1.31 degrees hit that band, and those wall points project
  // into the pedestrian's exact mask.
  auto config = config_of(0, {1600, 900});
  mvp::sim::Layout<double> layout;
  layout.objects.push_back(
      {OrientedBox<double>{Vec3d(8, 0.3, 0.885), 0.73, 0.67, 1.77, 0}, 7, false});
  layout.walls.push_back(OrientedBox<double>{Vec3d(25, 0, 5), 30, 10, 10, pi / 2});
  const auto wall_surface = [&](std::int32_t s) { return s == 1; };
  const auto own = [&](std::int32_t s) { return s == 0; };
  std::size_t exact_wall = 0, grown_wall = 0;
  for (const int dilation : {0, 3}) {
    config.detection.mask_dilation_px = dilation;
    const auto scene = mvp::sim::make_scene<S>(config, layout);
    std::vector<mvp::ProjectionBuffer<S>> buffers;
    mvp::project_points(scene.cloud(), scene.cameras, buffers);
    REQUIRE(!scene.detections.empty());
    CHECK(scene.detections[0].camera == 0);  // only FRONT sees it
    CHECK(frustum_count(scene, buffers, 0, own) > 20);
    (dilation == 0 ? exact_wall : grown_wall) = frustum_count(scene, buffers, 0, wall_surface);
  }
  MESSAGE("wall points in the pedestrian's frustum: ", exact_wall, " exact, ", grown_wall,
          " with 3 px dilation");
  CHECK(exact_wall >= 5);
  CHECK(grown_wall > exact_wall);
}

TEST_CASE("bleed: the default scene has masks whose frustum holds background points") {
  const auto scene = mvp::sim::make_scene<float>(config_of(0, {1600, 900}));
  std::vector<mvp::ProjectionBuffer<float>> buffers;
  mvp::project_points(scene.cloud(), scene.cameras, buffers);
  const auto n = static_cast<std::int32_t>(scene.num_objects());
  std::size_t with_wall = 0, with_ground = 0;
  for (std::size_t i = 0; i < scene.detections.size(); ++i) {
    with_wall += frustum_count(scene, buffers, i, [&](std::int32_t s) { return s >= n; }) > 0;
    with_ground += frustum_count(scene, buffers, i, [](std::int32_t s) { return s == -1; }) > 0;
  }
  MESSAGE(with_wall, " of ", scene.detections.size(), " masks hold wall points, ", with_ground,
          " ground points");
  CHECK(with_wall >= 3);
  CHECK(with_ground >= 10);
}
