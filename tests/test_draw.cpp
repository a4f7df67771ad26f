// Pictures of the mvp tool (tools/mvp/draw.hpp) and their drawing primitives (raster.hpp).
// Primitives are checked against brute-force per-pixel oracles written here (coverage from the
// distance between pixel centre and the ideal shape), over several fixed seeds, including
// shapes far outside the image (run under -fsanitize=address,undefined to catch stray
// writes). Pictures are checked on a synthetic one-camera frame whose projections and
// bird's-eye pixels are worked out by hand in the comments below.
#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <limits>
#include <set>
#include <string>
#include <vector>

#include "app/image_io.hpp"
#include "mvp/core/random.hpp"
#include "render/draw.hpp"
#include "render/raster.hpp"
#include "support/files.hpp"

namespace fs = std::filesystem;
using mvp::tools::Image8;
using mvp::tools::Rgb;

namespace {

using mvp::test::TempDir;

double uniform(mvp::SplitMix64& rng, double lo, double hi) {
  return lo + (hi - lo) * double(rng.next() >> 11) * 0x1.0p-53;
}

int sum(Rgb c) {
  return c.r + c.g + c.b;
}

// Distance from (px, py) to the segment a-b, in double.
double seg_dist(double px, double py, double ax, double ay, double bx, double by) {
  const double dx = bx - ax, dy = by - ay, len2 = dx * dx + dy * dy;
  const double t = len2 > 0 ? std::clamp(((px - ax) * dx + (py - ay) * dy) / len2, 0.0, 1.0) : 0;
  return std::hypot(px - (ax + t * dx), py - (ay + t * dy));
}

// Every pixel must be changed iff the oracle distance d(x, y) from its centre to the ideal
// shape is below half_width + 0.5; pixels within 1e-3 of that edge may go either way.
template <class Dist>
void check_against_oracle(const Image8& before, const Image8& after, double half_width,
                          Dist&& dist) {
  int changed = 0, expected = 0;
  for (int y = 0; y < after.height; ++y)
    for (int x = 0; x < after.width; ++x) {
      const double d = dist(x + 0.5, y + 0.5);
      const bool is_changed =
          mvp::tools::pixel_at(before, x, y) != mvp::tools::pixel_at(after, x, y);
      changed += is_changed;
      if (d < half_width + 0.5 - 1e-3) {
        // Coverage of at least ~0.002 of a full-contrast colour changes the byte.
        if (d < half_width + 0.5 - 0.01) {
          CAPTURE(x);
          CAPTURE(y);
          CHECK(is_changed);
          ++expected;
        }
      } else if (d > half_width + 0.5 + 1e-3) {
        CAPTURE(x);
        CAPTURE(y);
        CHECK_FALSE(is_changed);
      }
    }
  CHECK(changed >= expected);
}

constexpr Rgb kBlack{0, 0, 0};
constexpr Rgb kRed{255, 0, 0};

}  // namespace

// ------------------------------------------------------------------------- primitives

TEST_CASE("canvas, conversion to RGB and pixel access") {
  using namespace mvp::tools;
  const Image8 c = make_canvas(5, 3, Rgb{1, 2, 3});
  CHECK(c.channels == 3);
  CHECK(c.pixels.size() == 45);
  CHECK(pixel_at(c, 4, 2) == Rgb{1, 2, 3});
  CHECK_THROWS_AS(pixel_at(c, 5, 0), mvp::Error);
  CHECK_THROWS_AS(pixel_at(c, 0, -1), mvp::Error);
  CHECK_THROWS_AS(make_canvas(0, 3, Rgb{}), mvp::Error);

  // Grey is replicated, alpha dropped, brightness scales and rounds half up.
  Image8 grey{2, 1, 1, {255, 3}};
  const Image8 g = to_rgb(grey, 0.6f);
  CHECK(pixel_at(g, 0, 0) == Rgb{153, 153, 153});
  CHECK(pixel_at(g, 1, 0) == Rgb{2, 2, 2});  // 1.8
  Image8 rgba{1, 1, 4, {10, 20, 30, 0}};
  CHECK(pixel_at(to_rgb(rgba), 0, 0) == Rgb{10, 20, 30});
  Image8 grey_alpha{1, 1, 2, {50, 7}};
  CHECK(pixel_at(to_rgb(grey_alpha, 0.5f), 0, 0) == Rgb{25, 25, 25});
  CHECK_THROWS_AS(to_rgb(grey, 1.5f), mvp::Error);
  Image8 bad{2, 2, 3, {1, 2, 3}};
  CHECK_THROWS_AS(to_rgb(bad), mvp::Error);
  CHECK_THROWS_AS(mvp::tools::fill_disc(bad, 1, 1, 1, kRed), mvp::Error);
}

TEST_CASE("blending and mixing round to nearest") {
  using namespace mvp::tools;
  Image8 img = make_canvas(3, 3, Rgb{100, 100, 100});
  blend_pixel(img, 1, 1, Rgb{200, 0, 50}, 0.25f);
  // 100 + 0.25 * 100 = 125; 100 - 25 = 75; 100 - 12.5 = 87.5 -> 88.
  CHECK(pixel_at(img, 1, 1) == Rgb{125, 75, 88});
  blend_pixel(img, 0, 0, Rgb{9, 8, 7}, 3.0f);  // alpha >= 1 replaces
  CHECK(pixel_at(img, 0, 0) == Rgb{9, 8, 7});
  const Image8 before = img;
  blend_pixel(img, -1, 0, kRed);
  blend_pixel(img, 0, 3, kRed);
  blend_pixel(img, 2, 2, kRed, 0.0f);
  blend_pixel(img, 2, 2, kRed, std::numeric_limits<float>::quiet_NaN());
  CHECK(img.pixels == before.pixels);
  CHECK(mix(Rgb{0, 100, 255}, Rgb{255, 0, 255}, 0.5f) == Rgb{128, 50, 255});
  CHECK(mix(Rgb{0, 0, 0}, Rgb{255, 255, 255}, -1.0f) == Rgb{0, 0, 0});
  CHECK(mix(Rgb{0, 0, 0}, Rgb{255, 255, 255}, 2.0f) == Rgb{255, 255, 255});
}

TEST_CASE("fill_rect clips to the image") {
  using namespace mvp::tools;
  Image8 img = make_canvas(6, 4, kBlack);
  fill_rect(img, -100, 2, 3, 1000, kRed);
  for (int y = 0; y < 4; ++y)
    for (int x = 0; x < 6; ++x) CHECK((pixel_at(img, x, y) == kRed) == (x < 3 && y >= 2));
  Image8 before = img;
  fill_rect(img, 7, 0, 9, 4, kRed);  // right of the image
  fill_rect(img, 2, 2, 2, 4, kRed);  // empty
  CHECK(img.pixels == before.pixels);
}

TEST_CASE("clip_segment (Liang-Barsky) keeps exactly the part inside") {
  using mvp::tools::clip_segment;
  float x0 = -10, y0 = 5, x1 = 10, y1 = 5;
  REQUIRE(clip_segment(x0, y0, x1, y1, 0, 0, 8, 8));
  CHECK(x0 == doctest::Approx(0));
  CHECK(x1 == doctest::Approx(8));
  CHECK(y0 == doctest::Approx(5));
  CHECK(y1 == doctest::Approx(5));
  x0 = 1, y0 = 1, x1 = 2, y1 = 3;  // inside: unchanged
  REQUIRE(clip_segment(x0, y0, x1, y1, 0, 0, 8, 8));
  CHECK((x0 == 1 && y0 == 1 && x1 == 2 && y1 == 3));
  x0 = -1, y0 = 9, x1 = 9, y1 = 19;  // above the top-left corner, never inside
  CHECK_FALSE(clip_segment(x0, y0, x1, y1, 0, 0, 8, 8));
  x0 = 9, y0 = 1, x1 = 9, y1 = 7;  // vertical, right of the box
  CHECK_FALSE(clip_segment(x0, y0, x1, y1, 0, 0, 8, 8));
  x0 = std::numeric_limits<float>::quiet_NaN(), y0 = 1, x1 = 2, y1 = 2;
  CHECK_FALSE(clip_segment(x0, y0, x1, y1, 0, 0, 8, 8));
  x0 = -std::numeric_limits<float>::infinity(), y0 = 1, x1 = 2, y1 = 2;
  CHECK_FALSE(clip_segment(x0, y0, x1, y1, 0, 0, 8, 8));

  // Property: points sampled on the segment lie inside the box exactly when they lie on the
  // clipped part (up to a small tolerance at the ends); clipped ends are on the original line.
  for (std::uint64_t seed : {1u, 2u, 3u, 4u, 5u}) {
    mvp::SplitMix64 rng(seed);
    for (int trial = 0; trial < 300; ++trial) {
      const float a0 = float(uniform(rng, -20, 30)), b0 = float(uniform(rng, -20, 30));
      const float a1 = float(uniform(rng, -20, 30)), b1 = float(uniform(rng, -20, 30));
      float c0 = a0, d0 = b0, c1 = a1, d1 = b1;
      const bool any = clip_segment(c0, d0, c1, d1, 0, 0, 10, 7);
      const double len = std::hypot(double(a1 - a0), double(b1 - b0));
      if (len < 1e-3) continue;
      // Parameters of the clipped ends along the original segment.
      const double dx = double(a1 - a0), dy = double(b1 - b0);
      const auto param = [&](float x, float y) {
        return ((double(x) - a0) * dx + (double(y) - b0) * dy) / (len * len);
      };
      const double t0 = any ? param(c0, d0) : 2, t1 = any ? param(c1, d1) : -2;
      if (any) {
        CHECK(seg_dist(c0, d0, a0, b0, a1, b1) < 1e-3);
        CHECK(seg_dist(c1, d1, a0, b0, a1, b1) < 1e-3);
        CHECK(c0 >= -1e-3f);
        CHECK(c1 <= 10 + 1e-3f);
        CHECK(std::min(d0, d1) >= -1e-3f);
        CHECK(std::max(d0, d1) <= 7 + 1e-3f);
      }
      for (int k = 0; k <= 50; ++k) {
        const double t = k / 50.0;
        const double x = a0 + t * dx, y = b0 + t * dy;
        const bool inside = x >= 0 && x <= 10 && y >= 0 && y <= 7;
        const double margin = 1e-3 / len;
        if (inside) CHECK((t >= t0 - margin && t <= t1 + margin));
        if (t > t0 + margin && t < t1 - margin)
          CHECK((x >= -1e-3 && x <= 10 + 1e-3 && y >= -1e-3 && y <= 7 + 1e-3));
      }
    }
  }
}

TEST_CASE("lines, discs and rings match brute-force coverage, also across the borders") {
  using namespace mvp::tools;
  for (std::uint64_t seed : {11u, 12u, 13u, 14u}) {
    mvp::SplitMix64 rng(seed);
    for (int trial = 0; trial < 40; ++trial) {
      const Image8 before = make_canvas(23, 17, Rgb{10, 20, 30});
      const double x0 = uniform(rng, -15, 38), y0 = uniform(rng, -15, 32);
      const double x1 = uniform(rng, -15, 38), y1 = uniform(rng, -15, 32);
      const double w = uniform(rng, 0.5, 5), r = uniform(rng, 0.3, 12);
      CAPTURE(seed);
      CAPTURE(trial);
      Image8 line = before;
      draw_line(line, float(x0), float(y0), float(x1), float(y1), float(w), kRed);
      check_against_oracle(before, line, w / 2,
                           [&](double px, double py) { return seg_dist(px, py, x0, y0, x1, y1); });
      Image8 disc = before;
      fill_disc(disc, float(x0), float(y0), float(r), kRed);
      check_against_oracle(before, disc, r,
                           [&](double px, double py) { return std::hypot(px - x0, py - y0); });
      Image8 ring = before;
      draw_ring(ring, float(x0), float(y0), float(r), float(w), kRed);
      check_against_oracle(before, ring, w / 2, [&](double px, double py) {
        return std::abs(std::hypot(px - x0, py - y0) - r);
      });
    }
  }
  // Shapes far away, huge or not finite draw nothing (and touch no memory outside).
  const Image8 before = make_canvas(8, 8, kBlack);
  Image8 img = before;
  const float inf = std::numeric_limits<float>::infinity();
  const float nan = std::numeric_limits<float>::quiet_NaN();
  draw_line(img, -1e30f, -1e30f, -1e30f, 1e30f, 3, kRed);
  draw_line(img, nan, 0, 4, 4, 3, kRed);
  draw_line(img, -inf, 0, 4, 4, 3, kRed);
  draw_line(img, 1, 1, 5, 5, nan, kRed);
  fill_disc(img, 1e30f, 4, 2, kRed);
  fill_disc(img, nan, 4, 2, kRed);
  fill_disc(img, 4, 4, inf, kRed);
  draw_ring(img, -1e9f, -1e9f, 5, 1, kRed);
  draw_ring(img, 4, 4, nan, 1, kRed);
  CHECK(img.pixels == before.pixels);
  // A line from far outside to far outside through the image is drawn across it.
  draw_line(img, -1e7f, 4.5f, 1e7f, 4.5f, 1, kRed);
  for (int x = 0; x < 8; ++x) CHECK(pixel_at(img, x, 4).r > 0);
  // A huge disc covers everything; a disc at the corner only its quarter.
  Image8 big = before;
  fill_disc(big, 4, 4, 1e6f, kRed);
  for (int y = 0; y < 8; ++y)
    for (int x = 0; x < 8; ++x) CHECK(pixel_at(big, x, y) == kRed);
  Image8 corner = before;
  fill_disc(corner, 0, 0, 2, kRed);
  CHECK(pixel_at(corner, 0, 0) == kRed);
  CHECK(pixel_at(corner, 3, 3) == kBlack);
}

TEST_CASE("colour map: near-warm anchors, clamping, linear in between") {
  using mvp::tools::colour_map;
  // The anchors as documented (t = k / 8): deep red (near) ... indigo (far).
  const Rgb anchors[9] = {{200, 16, 8},   {245, 72, 16},  {252, 150, 30},
                          {240, 220, 40}, {160, 245, 60}, {60, 230, 130},
                          {30, 200, 220}, {50, 130, 250}, {110, 70, 230}};
  for (int k = 0; k <= 8; ++k) {
    CHECK(colour_map(float(k) / 8.0f) == anchors[k]);
    CHECK(mvp::tools::colour_map_anchors()[static_cast<std::size_t>(k)] == anchors[k]);
  }
  CHECK(colour_map(-3.0f) == anchors[0]);
  CHECK(colour_map(7.0f) == anchors[8]);
  CHECK(colour_map(std::numeric_limits<float>::quiet_NaN()) == anchors[8]);
  // Half-way between anchors 2 and 3: (246, 185, 35).
  CHECK(colour_map(2.5f / 8.0f) == Rgb{246, 185, 35});
  // Near is warm: red dominates at t = 0, blue at t = 1.
  CHECK(colour_map(0).r > colour_map(0).b);
  CHECK(colour_map(1).b > colour_map(1).r);
}

TEST_CASE("class palette: 10 distinct saturated colours that cycle") {
  using mvp::tools::class_colour;
  std::set<std::tuple<int, int, int>> seen;
  for (int id = 0; id < 10; ++id) {
    const Rgb c = class_colour(id);
    seen.insert({c.r, c.g, c.b});
    CHECK(c != mvp::tools::kNoClassColour);
    CHECK(std::max({c.r, c.g, c.b}) - std::min({c.r, c.g, c.b}) > 60);  // not grey
    CHECK(class_colour(id + 10) == c);
    CHECK(class_colour(id + 30) == c);
  }
  CHECK(seen.size() == 10);
  CHECK(class_colour(-1) == mvp::tools::kNoClassColour);
  CHECK(mvp::tools::text_colour_on(Rgb{255, 225, 25}) == Rgb{0, 0, 0});
  CHECK(mvp::tools::text_colour_on(Rgb{0, 0, 120}) == Rgb{255, 255, 255});
}

TEST_CASE("bitmap font: glyph shapes, sizes, clipping") {
  using namespace mvp::tools;
  CHECK(text_width("", 3) == 0);
  CHECK(text_width("abc", 1) == 17);  // 3 glyphs on an advance of 6, the last 5 wide
  CHECK(text_width("abc", 2) == 34);
  CHECK(text_height(2) == 18);
  // '|' is the middle column of the 7 rows above the baseline; '_' the bottom row of the cell
  // below the baseline (row 7).
  Image8 img = make_canvas(12, 9, kBlack);
  CHECK(draw_text(img, 0, 0, "|_", kRed, 1) == 11);
  for (int y = 0; y < 9; ++y)
    for (int x = 0; x < 12; ++x) {
      const bool bar = x == 2 && y < 7, under = x >= 6 && x <= 10 && y == 7;
      CAPTURE(x);
      CAPTURE(y);
      CHECK((pixel_at(img, x, y) == kRed) == (bar || under));
    }
  // Scale 3: each font pixel is a 3x3 block.
  Image8 big = make_canvas(15, 27, kBlack);
  draw_text(big, 0, 0, "|", kRed, 3);
  for (int y = 0; y < 27; ++y)
    for (int x = 0; x < 15; ++x)
      CHECK((pixel_at(big, x, y) == kRed) == (x >= 6 && x < 9 && y < 21));
  // Characters outside printable ASCII are drawn as '?'.
  Image8 q1 = make_canvas(6, 9, kBlack), q2 = q1;
  draw_text(q1, 0, 0, "?", kRed, 1);
  draw_text(q2, 0, 0, "\x01", kRed, 1);
  CHECK(q1.pixels == q2.pixels);
  CHECK(q1.pixels != make_canvas(6, 9, kBlack).pixels);
  // Text partly or wholly outside is clipped.
  Image8 clip = make_canvas(10, 10, kBlack);
  draw_text(clip, -7, -4, "Hello, world", kRed, 2);
  draw_text(clip, 8, 8, "WWW", kRed, 4);
  draw_text(clip, -1000000, 5, "x", kRed, 1);
  CHECK(clip.pixels.size() == 300);
}

// ------------------------------------------------------------------------- pictures

namespace {

// One pinhole camera, 320x240, fx = fy = 200, (cx, cy) = (160, 120), looking along lidar +x
// with the KITTI axes (camera x = -lidar y, camera y = -lidar z, camera z = lidar x), so a
// lidar point (x, y, z) projects to u = 160 - 200 y / x, v = 120 - 200 z / x, depth x.
struct Scene {
  static constexpr int W = 320, H = 240;
  mvp::io::FrameCalib calib;
  std::vector<float> points;  // x y z intensity
  std::vector<mvp::tools::RigCamera> cameras;
  std::vector<mvp::Detection> detections;
  mvp::ClassList classes;
  mvp::GeneratorOutput<float> out;
  std::vector<mvp::tools::Box3> boxes;
  fs::path frame_dir;

  explicit Scene(const std::string& dataset = "kitti") {
    mvp::Mat3d R;
    R << 0, -1, 0, 0, 0, -1, 1, 0, 0;
    mvp::Mat3d K;
    K << 200, 0, 160, 0, 200, 120, 0, 0, 1;
    calib.dataset = dataset;
    mvp::io::CameraCalib cam;
    cam.name = "CAM_TEST";
    cam.file = "cam_test.png";
    cam.size = {W, H};
    cam.K = K;
    cam.cam_from_lidar = mvp::Rigid3d(R, mvp::Vec3d::Zero());
    calib.cameras.push_back(cam);
    cameras = mvp::tools::rig_cameras<float>(calib);

    points = {// 0: depth 12.5 m at (u, v) = (100.5, 60.5): pixel (100, 60), colour_map(0.25).
              12.5f, 3.71875f, 3.71875f, 0,
              // 1: depth 37.5 m at the same pixel, drawn under point 0 (farther).
              37.5f, 11.15625f, 11.15625f, 0,
              // 2: painted as car; camera pixel (280, 120); bird's-eye view below.
              10.05f, -6.05f, 0, 0,
              // 3: behind the camera; only in the bird's-eye view.
              -5.05f, -2.05f, 0, 0};

    // Detection 0: pedestrian (class 7), score 0.9, the rectangle [200, 260) x [80, 140).
    // Detection 1: car (class 0), score 0.5, the rectangle [40, 70) x [150, 180).
    detections.push_back(rect_detection(7, 0.9f, 200, 80, 260, 140));
    detections.push_back(rect_detection(0, 0.5f, 40, 150, 70, 180));

    out.num_classes = classes.size();
    const std::size_t fs = out.feature_size();
    // Virtual point 0: camera 0, detection 0, at uv (230.5, 110.5); in the lidar frame at
    // (8.05, 4.05, 0). Virtual point 1: a camera index that does not exist and a detection
    // index that does not exist: skipped in camera pictures, class 8 (traffic_cone) from its
    // feature in the bird's-eye view, at (-10.05, 8.05, 0).
    out.virtual_points.push_back(
        {mvp::Vec3f(8.05f, 4.05f, 0), mvp::Vec2f(230.5f, 110.5f), 8.05f, 0.0f, 0, 0, 0});
    out.virtual_points.push_back(
        {mvp::Vec3f(-10.05f, 8.05f, 0), mvp::Vec2f(100.5f, 60.5f), 3.0f, 0.0f, 0, 3, 99});
    out.virtual_features.assign(2 * fs, 0.0f);
    out.virtual_features[7] = 1;
    out.virtual_features[fs + 8] = 1;
    out.virtual_features[fs - 1] = 0.9f;
    out.virtual_features[2 * fs - 1] = 0.9f;
    out.painted_index = {2};
    out.painted_features.assign(fs, 0.0f);
    out.painted_features[0] = 1;  // car
    out.painted_features[fs - 1] = 0.5f;

    // A KITTI "Car" 4 m x 2 m at (5, -5), heading +x: front edge at x = 7, rear edge at x = 3.
    mvp::tools::Box3 box;
    box.class_name = "Car";
    box.x = 5;
    box.y = -5;
    box.z = 0;
    box.l = 4;
    box.w = 2;
    box.h = 1.5;
    boxes.push_back(box);
  }

  static mvp::Detection rect_detection(int class_id, float score, int x0, int y0, int x1, int y1) {
    mvp::MaskBuilder b({W, H});
    for (int y = y0; y < y1; ++y) b.add_run(y, x0, x1);
    mvp::Detection d;
    d.camera = 0;
    d.class_id = class_id;
    d.score = score;
    d.mask = std::move(b).build();
    return d;
  }

  mvp::PointCloudView cloud() const {
    return mvp::PointCloudView::interleaved(points.data(), points.size() / 4, 4);
  }
  mvp::tools::PictureInputs inputs() const {
    return {frame_dir, calib, cloud(), cameras, detections, classes, out, boxes};
  }
};

// Bird's-eye options of the tests: 400 px for +-20 m, 10 px per metre, centre (200, 200).
mvp::tools::PictureOptions bev_options() {
  mvp::tools::PictureOptions o;
  o.bev_size_px = 400;
  o.bev_range_m = 20;
  return o;
}

void write_uniform_png(const fs::path& path, int w, int h, int channels,
                       std::vector<std::uint8_t> value) {
  Image8 img{w, h, channels, {}};
  for (int i = 0; i < w * h; ++i) img.pixels.insert(img.pixels.end(), value.begin(), value.end());
  mvp::tools::write_png(path, img);
}

bool near_colour(Rgb a, Rgb b, int tol) {
  return std::abs(a.r - b.r) <= tol && std::abs(a.g - b.g) <= tol && std::abs(a.b - b.b) <= tol;
}

}  // namespace

TEST_CASE("camera picture: depth colours, z-order, mask outlines, virtual points, labels") {
  using namespace mvp::tools;
  const Scene scene;
  const Image8 img = draw_camera_picture(scene.inputs(), 0);
  REQUIRE(img.width == Scene::W);
  REQUIRE(img.height == Scene::H);
  REQUIRE(img.channels == 3);
  const Rgb background = pixel_at(img, 10, 100);  // nothing is drawn there

  // The nearer of the two points on pixel (100, 60) wins: 12.5 m of the 50 m range is
  // t = 0.25, the anchor (252, 150, 30); the 37.5 m point would be (30, 200, 220).
  CHECK(pixel_at(img, 100, 60) == Rgb{252, 150, 30});
  // Its disc reaches the neighbours, and not 3 pixels away.
  CHECK(pixel_at(img, 101, 60) != background);
  CHECK(pixel_at(img, 103, 60) == background);

  // Mask outlines: 2 px wide, inside the mask, in the class colour (pedestrian, car).
  const Rgb pedestrian = class_colour(7), car = class_colour(0);
  for (const auto& [x, y] : std::vector<std::pair<int, int>>{
           {200, 110}, {201, 110}, {258, 110}, {259, 110}, {230, 80}, {230, 81}, {230, 139}})
    CHECK(pixel_at(img, x, y) == pedestrian);
  CHECK(pixel_at(img, 40, 165) == car);
  CHECK(pixel_at(img, 69, 179) == car);
  CHECK(pixel_at(img, 202, 110) != pedestrian);  // the interior is only tinted
  CHECK(pixel_at(img, 199, 110) == background);  // outside the mask
  CHECK(pixel_at(img, 210, 100) != background);  // tinted

  // The virtual point of camera 0 is a ring in its detection's class colour around
  // (230.5, 110.5): its centre is not painted, some pixel within 4 px is.
  CHECK(pixel_at(img, 230, 110) != pedestrian);
  bool ring = false;
  for (int y = 106; y <= 114; ++y)
    for (int x = 226; x <= 234; ++x) ring = ring || pixel_at(img, x, y) == pedestrian;
  CHECK(ring);

  // Labels: the pedestrian's above its box (rows 69..79 from x = 200, black text on the light
  // class colour); the car's above its box at x = 40 (white text on the darker blue).
  int black = 0, car_white = 0;
  for (int y = 69; y < 80; ++y)
    for (int x = 200; x < 290; ++x) black += pixel_at(img, x, y) == Rgb{0, 0, 0};
  for (int y = 139; y < 150; ++y)
    for (int x = 40; x < 100; ++x) car_white += pixel_at(img, x, y) == Rgb{255, 255, 255};
  CHECK(black > 20);
  CHECK(car_white > 10);

  // The picture does not depend on the points' order in the cloud.
  Scene swapped;
  std::swap_ranges(swapped.points.begin(), swapped.points.begin() + 4, swapped.points.begin() + 4);
  const Image8 img2 = draw_camera_picture(swapped.inputs(), 0);
  CHECK(pixel_at(img2, 100, 60) == Rgb{252, 150, 30});
}

TEST_CASE("camera picture: the image file, dimmed, or a canvas; broken files throw") {
  using namespace mvp::tools;
  TempDir dir("image");
  Scene scene;
  const Image8 canvas = draw_camera_picture(scene.inputs(), 0);

  scene.frame_dir = dir.path();  // no cam_test.png there: the same canvas
  CHECK(draw_camera_picture(scene.inputs(), 0).pixels == canvas.pixels);

  write_uniform_png(dir.path() / "cam_test.png", Scene::W, Scene::H, 3, {200, 100, 50});
  const Image8 photo = draw_camera_picture(scene.inputs(), 0);
  CHECK(pixel_at(photo, 10, 100) == Rgb{120, 60, 30});  // 60 % brightness
  CHECK(pixel_at(photo, 100, 60) == Rgb{252, 150, 30});
  PictureOptions bright;
  bright.brightness = 1.0f;
  CHECK(pixel_at(draw_camera_picture(scene.inputs(), 0, bright), 10, 100) == Rgb{200, 100, 50});

  write_uniform_png(dir.path() / "cam_test.png", Scene::W, Scene::H, 1, {100});
  CHECK(pixel_at(draw_camera_picture(scene.inputs(), 0), 10, 100) == Rgb{60, 60, 60});

  write_uniform_png(dir.path() / "cam_test.png", 100, 50, 3, {1, 2, 3});
  CHECK_THROWS_WITH_AS(draw_camera_picture(scene.inputs(), 0),
                       doctest::Contains("cam_test.png: image is 100x50, calib.json says 320x240"),
                       mvp::Error);

  mvp::test::put(dir / "cam_test.png", "not an image at all");
  CHECK_THROWS_WITH_AS(draw_camera_picture(scene.inputs(), 0), doctest::Contains("cam_test.png"),
                       mvp::Error);
  // The same error through stage_pictures, drawn on worker threads.
  mvp::io::OutputTransaction tx;
  PictureOptions threaded;
  threaded.threads = 4;
  CHECK_THROWS_WITH_AS(stage_pictures(tx, dir.path(), scene.inputs(), threaded),
                       doctest::Contains("cam_test.png"), mvp::Error);
}

TEST_CASE("bird's-eye view: documented mapping, classes, boxes, both datasets") {
  using namespace mvp::tools;
  const PictureOptions o = bev_options();
  const Scene kitti;
  const Image8 img = draw_bev_picture(kitti.inputs(), o);
  REQUIRE(img.width == 400);
  REQUIRE(img.height == 400);
  const Rgb background = pixel_at(img, 390, 20);

  // up = +x (KITTI): (u, v) = (200 - 10 y, 200 - 10 x).
  // Painted point (10.05, -6.05): (260.5, 99.5), pixel (260, 99), car colour (opaque).
  CHECK(pixel_at(img, 260, 99) == class_colour(0));
  CHECK(pixel_at(img, 139, 99) == background);   // where y would land mirrored
  CHECK(pixel_at(img, 300, 260) == background);  // where the up = +y rule would put it
  // Real point (-5.05, -2.05) behind the sensor: (220.5, 250.5), translucent grey.
  const Rgb real = pixel_at(img, 220, 250);
  CHECK(real.r > background.r + 50);
  CHECK(std::abs(real.r - real.b) < 30);  // grey
  CHECK(pixel_at(img, 179, 250) == background);
  CHECK(pixel_at(img, 220, 149) == background);
  // Virtual point 0 (8.05, 4.05) of the pedestrian: (159.5, 119.5), nearly opaque.
  CHECK(near_colour(pixel_at(img, 159, 119), class_colour(7), 30));
  // Virtual point 1 (-10.05, 8.05), class from its feature (traffic_cone): (119.5, 300.5).
  CHECK(near_colour(pixel_at(img, 119, 300), class_colour(8), 30));

  // The box: corners x in [3, 7], y in [-6, -4] -> u in [240, 260], v in [130, 170].
  // The rear edge (x = 3, v = 170) is in the car colour (lightened); the front edge (x = 7,
  // v = 130) is thicker and lighter still; the inside is empty.
  const Rgb rear = pixel_at(img, 250, 170), front = pixel_at(img, 250, 130);
  CHECK(rear != background);
  CHECK(rear.b > rear.r);
  CHECK(front.b > front.r);
  CHECK(sum(front) > sum(rear));
  // 1.5 px from the edge line: still lit at the front (3 px pen), only the dark halo at the
  // rear (1.5 px pen).
  CHECK(sum(pixel_at(img, 250, 131)) > sum(background) + 100);
  CHECK(sum(pixel_at(img, 250, 168)) <= sum(background));
  CHECK(pixel_at(img, 250, 150) == background);
  CHECK(pixel_at(img, 240, 150) != background);  // side edges
  CHECK(pixel_at(img, 260, 150) != background);

  // up = +y (nuScenes): (u, v) = (200 + 10 x, 200 - 10 y): the painted point at (300.5, 260.5).
  const Scene nus("nuscenes");
  const Image8 bev_nus = draw_bev_picture(nus.inputs(), o);
  CHECK(pixel_at(bev_nus, 300, 260) == class_colour(0));
  CHECK(pixel_at(bev_nus, 260, 99) == pixel_at(bev_nus, 390, 20));
  // bev_up overrides the dataset rule, both ways.
  PictureOptions up_x = o, up_y = o;
  up_x.bev_up = BevUp::plus_x;
  up_y.bev_up = BevUp::plus_y;
  CHECK(draw_bev_picture(nus.inputs(), up_x).pixels == img.pixels);
  CHECK(draw_bev_picture(kitti.inputs(), up_y).pixels == bev_nus.pixels);

  // bev_view states the same mapping.
  const BevView v = bev_view(kitti.calib, o);
  CHECK(v.px_per_m == doctest::Approx(10));
  CHECK(v.u(10.05f, -6.05f) == doctest::Approx(260.5));
  CHECK(v.v(10.05f, -6.05f) == doctest::Approx(99.5));
  const BevView vn = bev_view(nus.calib, o);
  CHECK_FALSE(vn.up_is_x);
  CHECK(vn.u(10.05f, -6.05f) == doctest::Approx(300.5));
  CHECK(vn.v(10.05f, -6.05f) == doctest::Approx(260.5));
  mvp::io::FrameCalib other;
  other.dataset = "waymo";
  CHECK(bev_view(other, o).up_is_x);
}

TEST_CASE("stage_pictures writes decodable PNGs, deterministically, at any thread count") {
  using namespace mvp::tools;
  const Scene scene;
  TempDir a("stage_a"), b("stage_b");
  PictureOptions serial = bev_options(), parallel = bev_options();
  serial.threads = 1;
  parallel.threads = 3;
  {
    mvp::io::OutputTransaction tx;
    stage_pictures(tx, a.path(), scene.inputs(), serial);
    CHECK(tx.size() == 2);
    CHECK_FALSE(fs::exists(a.path() / "bev.png"));  // nothing before commit
    tx.commit();
  }
  {
    mvp::io::OutputTransaction tx;
    stage_pictures(tx, b.path(), scene.inputs(), parallel);
    tx.commit();
  }
  std::set<std::string> names;
  for (const auto& e : fs::directory_iterator(a.path())) names.insert(e.path().filename());
  CHECK(names == std::set<std::string>{"CAM_TEST.png", "bev.png"});

  const Image8 cam = read_image(a.path() / "CAM_TEST.png");
  CHECK(cam.width == Scene::W);
  CHECK(cam.height == Scene::H);
  CHECK(cam.channels == 3);
  CHECK(cam.pixels == draw_camera_picture(scene.inputs(), 0, serial).pixels);
  const Image8 bev = read_image(a.path() / "bev.png");
  CHECK(bev.width == 400);
  CHECK(bev.height == 400);
  CHECK(bev.pixels == draw_bev_picture(scene.inputs(), serial).pixels);

  for (const char* name : {"CAM_TEST.png", "bev.png"})
    CHECK(mvp::test::slurp(a.path() / name) == mvp::test::slurp(b.path() / name));

  // The default entry point (default options) also writes both files.
  TempDir c("stage_c");
  mvp::io::OutputTransaction tx;
  stage_pictures(tx, c.path(), scene.inputs());
  tx.commit();
  CHECK(read_image(c.path() / "bev.png").width == 1000);
  CHECK(read_image(c.path() / "CAM_TEST.png").width == Scene::W);
}

TEST_CASE("pictures reject inconsistent inputs and bad options") {
  using namespace mvp::tools;
  Scene scene;
  PictureOptions o;
  o.max_depth_m = 0;
  CHECK_THROWS_WITH_AS(draw_camera_picture(scene.inputs(), 0, o), doctest::Contains("max_depth_m"),
                       mvp::Error);
  o = {};
  o.bev_size_px = 10;
  CHECK_THROWS_WITH_AS(draw_bev_picture(scene.inputs(), o), doctest::Contains("bev_size_px"),
                       mvp::Error);
  o = {};
  o.bev_range_m = std::numeric_limits<float>::infinity();
  CHECK_THROWS_AS(draw_bev_picture(scene.inputs(), o), mvp::Error);
  o = {};
  o.threads = -1;
  mvp::io::OutputTransaction tx;
  CHECK_THROWS_WITH_AS(stage_pictures(tx, "unused", scene.inputs(), o),
                       doctest::Contains("threads"), mvp::Error);
  CHECK_THROWS_AS(draw_camera_picture(scene.inputs(), 1), mvp::Error);

  Scene bad_class;
  bad_class.detections[1].class_id = 42;
  CHECK_THROWS_WITH_AS(draw_bev_picture(bad_class.inputs()), doctest::Contains("class id 42"),
                       mvp::Error);
  Scene no_camera;
  no_camera.cameras.clear();
  CHECK_THROWS_WITH_AS(draw_bev_picture(no_camera.inputs()), doctest::Contains("0 cameras"),
                       mvp::Error);
  Scene resized;
  resized.calib.cameras[0].size = {640, 480};
  CHECK_THROWS_WITH_AS(draw_camera_picture(resized.inputs(), 0), doctest::Contains("640x480"),
                       mvp::Error);
  // Out-of-range indices in the generator output are skipped, not UB.
  Scene odd;
  odd.out.painted_index = {-5, 1000};
  odd.out.painted_features.assign(2 * odd.out.feature_size(), 0.0f);
  odd.out.virtual_points[0].camera = -1;
  odd.detections.push_back(Scene::rect_detection(3, 0.2f, 10, 10, 10, 20));  // empty mask
  CHECK_NOTHROW(draw_camera_picture(odd.inputs(), 0));
  CHECK_NOTHROW(draw_bev_picture(odd.inputs()));
}

TEST_CASE("huge cameras: pictures downscaled to the cap, masks sampled exactly at pixel centres") {
  using namespace mvp::tools;
  PictureOptions o;
  o.max_picture_pixels = 4096;
  CHECK(picture_size({320, 240}, o) == mvp::ImageSize{73, 55});  // f = sqrt(4096 / 76800)
  CHECK(picture_size({64, 64}, o) == mvp::ImageSize{64, 64});    // at the cap: unchanged
  CHECK(picture_size({1 << 15, 1}, o) == mvp::ImageSize{4096, 1});
  CHECK(picture_size({1600, 900}, PictureOptions{}) == mvp::ImageSize{1600, 900});

  // downscale_mask against the brute-force definition, on random masks and sizes.
  mvp::SplitMix64 rng(5);
  for (int trial = 0; trial < 200; ++trial) {
    const mvp::ImageSize from{1 + int(rng.uniform_below(90)), 1 + int(rng.uniform_below(70))};
    const mvp::ImageSize to{1 + int(rng.uniform_below(std::uint32_t(from.width))),
                            1 + int(rng.uniform_below(std::uint32_t(from.height)))};
    std::vector<std::uint8_t> dense(std::size_t(from.width) * std::size_t(from.height));
    const std::uint32_t density = rng.uniform_below(4);
    for (auto& v : dense) v = rng.uniform_below(4) < density;
    const auto mask = mvp::InstanceMask::from_binary(dense.data(), from, std::size_t(from.width));
    const auto small = downscale_mask(mask, to);
    CAPTURE(trial);
    REQUIRE(small.image_size() == to);
    std::size_t expected = 0;
    for (int ty = 0; ty < to.height; ++ty)
      for (int tx = 0; tx < to.width; ++tx) {
        const int sx = int((2LL * tx + 1) * from.width / (2LL * to.width));
        const int sy = int((2LL * ty + 1) * from.height / (2LL * to.height));
        const bool in = mask.contains(sx, sy);
        expected += in;
        if (small.contains(tx, ty) != in) FAIL_CHECK("pixel " << tx << ", " << ty);
      }
    CHECK(small.num_pixels() == expected);
  }

  // A picture drawn under the cap has the picture size, deterministically.
  const Scene scene;
  const Image8 img = draw_camera_picture(scene.inputs(), 0, o);
  CHECK(img.width == 73);
  CHECK(img.height == 55);
  CHECK(draw_camera_picture(scene.inputs(), 0, o).pixels == img.pixels);
  o.max_picture_pixels = 100;
  CHECK_THROWS_WITH_AS(draw_camera_picture(scene.inputs(), 0, o),
                       doctest::Contains("max_picture_pixels = 100 (need >= 4096)"), mvp::Error);
}
