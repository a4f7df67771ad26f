// The generator: edge cases, invariants, determinism, threads and the no-allocation guarantee.
#include <doctest/doctest.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <map>
#include <new>
#include <random>
#include <thread>
#include <vector>

#include "mvp/completion/bilinear.hpp"
#include "mvp/completion/foreground.hpp"
#include "mvp/completion/knn_idw.hpp"
#include "mvp/completion/nearest.hpp"
#include "mvp/completion/object.hpp"
#include "mvp/generator/generator.hpp"
#include "mvp/generator/parity.hpp"
#include "mvp/sampling/stratified.hpp"
#include "mvp/sampling/uniform.hpp"
#include "support/allocation_counter.hpp"
#include "support/invariants.hpp"
#include "support/synthetic.hpp"

template class mvp::VirtualPointGenerator<mvp::Pinhole<float>, mvp::UniformSampler,
                                          mvp::NearestDepth>;
template class mvp::VirtualPointGenerator<mvp::Pinhole<double>, mvp::StratifiedSampler,
                                          mvp::BilinearDepth, mvp::FirstOwner>;
template class mvp::VirtualPointGenerator<mvp::Pinhole<float>, mvp::UniformSampler,
                                          mvp::KnnInverseDistance, mvp::AllMasks,
                                          mvp::ReferencePixels>;
template class mvp::VirtualPointGenerator<mvp::Pinhole<double>, mvp::UniformSampler,
                                          mvp::ForegroundNearest>;
template class mvp::VirtualPointGenerator<mvp::Pinhole<float>, mvp::UniformSampler,
                                          mvp::ObjectNearest, mvp::FirstOwner>;

namespace {

using mvp::test::rect_mask;
using mvp::test::same_output;

mvp::Detection detection(int camera, int class_id, float score, mvp::InstanceMask mask) {
  mvp::Detection d;
  d.camera = camera;
  d.class_id = class_id;
  d.score = score;
  d.mask = std::move(mask);
  return d;
}

// Two planes (8 m and 14 m) scanned over the whole image.
mvp::test::PlaneScene two_plane_scene() {
  mvp::test::PlaneScene s;
  s.planes.push_back({Eigen::Vector3d(0.2, 0, 1).normalized(), 8});
  s.scan(5, 2, 21);
  return s;
}

template <class Scalar, class Gen>
mvp::GeneratorOutput<Scalar> run(const Gen& gen, const mvp::test::PlaneScene& scene,
                                 const std::vector<float>& cloud,
                                 const std::vector<mvp::Detection>& dets) {
  const auto cam = scene.camera<Scalar>();
  mvp::GeneratorWorkspace<Scalar> ws;
  mvp::GeneratorOutput<Scalar> out;
  gen.generate(mvp::PointCloudView::interleaved(cloud.data(), cloud.size() / 4, 4),
               std::span(&cam, 1), dets, ws, out);
  return out;
}

}  // namespace

TEST_CASE_TEMPLATE("edge cases", Scalar, float, double) {
  const auto scene = two_plane_scene();
  const mvp::ImageSize size{scene.width, scene.height};
  using Gen =
      mvp::VirtualPointGenerator<mvp::Pinhole<Scalar>, mvp::UniformSampler, mvp::NearestDepth>;
  const Gen gen(mvp::UniformSampler(50, true), {}, {});

  SUBCASE("empty cloud") {
    const std::vector<float> none;
    const auto out =
        run<Scalar>(gen, scene, none, {detection(0, 1, 0.5f, rect_mask(size, 10, 10, 50, 50))});
    CHECK(out.virtual_points.empty());
    CHECK(out.painted_index.empty());
    CHECK(out.totals.empty_frustums == 1);
    CHECK(out.detection_stats[0].empty_frustum);
    CHECK(out.detection_stats[0].mask_pixels == 1600);
  }
  SUBCASE("no detections") {
    const auto out = run<Scalar>(gen, scene, scene.cloud, {});
    CHECK(out.virtual_points.empty());
    CHECK(out.painted_index.empty());
    CHECK(out.totals.projections == scene.cloud.size() / 4);
    CHECK(out.detection_stats.empty());
  }
  SUBCASE("a 1-pixel mask on a lidar point is padded to tau copies") {
    const auto cam = scene.camera<Scalar>();
    const auto uv = cam.model.project(
        cam.cam_from_lidar *
        mvp::Vec3f(scene.cloud[0], scene.cloud[1], scene.cloud[2]).cast<Scalar>());
    REQUIRE(uv);
    const int x = int(std::floor(uv->x())), y = int(std::floor(uv->y()));
    const auto out = run<Scalar>(gen, scene, scene.cloud,
                                 {detection(0, 2, 0.7f, rect_mask(size, x, y, x + 1, y + 1))});
    REQUIRE(out.virtual_points.size() == 50);
    for (const auto& vp : out.virtual_points) {
      CHECK(vp.uv == out.virtual_points[0].uv);
      CHECK(vp.source == 0);  // the point in that pixel (lowest index if several)
    }
    const Gen no_pad(mvp::UniformSampler(50, false), {}, {});
    CHECK(run<Scalar>(no_pad, scene, scene.cloud,
                      {detection(0, 2, 0.7f, rect_mask(size, x, y, x + 1, y + 1))})
              .virtual_points.size() == 1);
  }
  SUBCASE("a mask with no lidar point makes nothing and is counted") {
    std::vector<float> cloud;  // points only in the left half of the image
    for (std::size_t i = 0; i < scene.cloud.size() / 4; ++i) {
      const auto cam = scene.camera<Scalar>();
      const auto uv = cam.model.project(cam.cam_from_lidar * mvp::Vec3f(scene.cloud[4 * i],
                                                                        scene.cloud[4 * i + 1],
                                                                        scene.cloud[4 * i + 2])
                                                                 .cast<Scalar>());
      if (uv && uv->x() < Scalar(300))
        cloud.insert(cloud.end(), &scene.cloud[4 * i], &scene.cloud[4 * i + 4]);
    }
    const auto out = run<Scalar>(gen, scene, cloud,
                                 {detection(0, 0, 0.9f, rect_mask(size, 400, 100, 500, 200)),
                                  detection(0, 1, 0.8f, rect_mask(size, 100, 100, 200, 200))});
    CHECK(out.detection_stats[0].empty_frustum);
    CHECK(out.detection_stats[0].samples == 0);
    CHECK(out.detection_stats[1].virtual_points == 50);
    CHECK(out.totals.empty_frustums == 1);
    CHECK(out.virtual_points.size() == 50);
  }
  SUBCASE("all points behind the camera") {
    std::vector<float> cloud = scene.cloud;
    for (std::size_t i = 0; i < cloud.size(); i += 4) cloud[i] = -cloud[i];  // lidar x -> behind
    const auto out =
        run<Scalar>(gen, scene, cloud, {detection(0, 0, 0.9f, rect_mask(size, 0, 0, 640, 480))});
    CHECK(out.totals.projections == 0);
    CHECK(out.camera_stats[0].rejected_by_model == cloud.size() / 4);
    CHECK(out.virtual_points.empty());
    CHECK(out.totals.empty_frustums == 1);
  }
  SUBCASE("NaN and inf points are skipped and counted; results are otherwise unchanged") {
    std::vector<float> cloud = scene.cloud;
    const float nan = std::numeric_limits<float>::quiet_NaN();
    const float inf = std::numeric_limits<float>::infinity();
    cloud.insert(cloud.end(), {nan, 0, 0, 0, 5, inf, 0, 0, 5, 0, -inf, 0});
    const std::vector<mvp::Detection> dets{
        detection(0, 3, 0.6f, rect_mask(size, 100, 100, 300, 300))};
    const auto a = run<Scalar>(gen, scene, scene.cloud, dets);
    const auto b = run<Scalar>(gen, scene, cloud, dets);
    CHECK(b.totals.non_finite_points == 3);
    CHECK(b.totals.input_points == a.totals.input_points + 3);
    CHECK(same_output(a, b));
  }
  SUBCASE("duplicate points: the lowest index is the depth source") {
    std::vector<float> cloud = scene.cloud;
    cloud.insert(cloud.end(), scene.cloud.begin(), scene.cloud.end());  // every point twice
    const std::vector<mvp::Detection> dets{
        detection(0, 3, 0.6f, rect_mask(size, 100, 100, 300, 300))};
    const auto a = run<Scalar>(gen, scene, scene.cloud, dets);
    const auto b = run<Scalar>(gen, scene, cloud, dets);
    CHECK(same_output(a, b) == false);  // painted set differs: the duplicates are painted too
    REQUIRE(a.virtual_points.size() == b.virtual_points.size());
    for (std::size_t i = 0; i < a.virtual_points.size(); ++i)
      CHECK(a.virtual_points[i].source == b.virtual_points[i].source);
    CHECK(b.painted_index.size() == 2 * a.painted_index.size());
  }
  SUBCASE("overlapping masks: AllMasks shares points, FirstOwner gives them to the first") {
    const std::vector<mvp::Detection> dets{
        detection(0, 0, 0.9f, rect_mask(size, 100, 100, 300, 300)),
        detection(0, 7, 0.5f, rect_mask(size, 200, 200, 400, 400))};
    const auto all = run<Scalar>(gen, scene, scene.cloud, dets);
    using First = mvp::VirtualPointGenerator<mvp::Pinhole<Scalar>, mvp::UniformSampler,
                                             mvp::NearestDepth, mvp::FirstOwner>;
    const auto first =
        run<Scalar>(First(mvp::UniformSampler(50, true), {}, {}), scene, scene.cloud, dets);
    const auto pts = [](const auto& o, int d) {
      return o.detection_stats[std::size_t(d)].frustum_points;
    };
    CHECK(pts(all, 0) == pts(first, 0));
    CHECK(pts(all, 1) > pts(first, 1));
    CHECK(all.painted_index == first.painted_index);
    // Painting merges by element-wise max: the shared points carry both classes.
    std::size_t both = 0;
    for (std::size_t i = 0; i < all.painted_index.size(); ++i) {
      const auto f = all.painted_feature(i);
      both += f[0] == 1 && f[7] == 1;
      CHECK(f[10] == (f[0] == 1 ? 0.9f : 0.5f));
    }
    CHECK(both > 0);
    const auto cam = scene.camera<Scalar>();
    const auto cloud =
        mvp::PointCloudView::interleaved(scene.cloud.data(), scene.cloud.size() / 4, 4);
    mvp::test::check_invariants<mvp::StandardPixels, mvp::Pinhole<Scalar>>(
        cloud, std::span(&cam, 1), dets, all, {.nearest = true, .first_owner = false});
    mvp::test::check_invariants<mvp::StandardPixels, mvp::Pinhole<Scalar>>(
        cloud, std::span(&cam, 1), dets, first, {.nearest = true, .first_owner = true});
  }
}

TEST_CASE_TEMPLATE("paint merge by highest score", Scalar, float, double) {
  const auto scene = two_plane_scene();
  const mvp::ImageSize size{scene.width, scene.height};
  mvp::GeneratorConfig config;
  config.paint_merge = mvp::PaintMerge::highest_score;
  using Gen =
      mvp::VirtualPointGenerator<mvp::Pinhole<Scalar>, mvp::UniformSampler, mvp::NearestDepth>;
  const std::vector<mvp::Detection> dets{
      detection(0, 0, 0.4f, rect_mask(size, 100, 100, 300, 300)),
      detection(0, 7, 0.9f, rect_mask(size, 200, 200, 400, 400))};
  const auto out = run<Scalar>(Gen(mvp::UniformSampler(), {}, config), scene, scene.cloud, dets);
  std::size_t shared = 0;
  for (std::size_t i = 0; i < out.painted_index.size(); ++i) {
    const auto f = out.painted_feature(i);
    CHECK(f[0] + f[7] == 1);  // exactly one class
    if (f[7] == 1) CHECK(f[10] == 0.9f);
    if (f[0] == 1) CHECK(f[10] == 0.4f);
    const auto cam = scene.camera<Scalar>();
    const auto p = static_cast<std::size_t>(out.painted_index[i]);
    const auto uv = cam.model.project(cam.cam_from_lidar * mvp::Vec3f(scene.cloud[4 * p],
                                                                      scene.cloud[4 * p + 1],
                                                                      scene.cloud[4 * p + 2])
                                                               .cast<Scalar>());
    const bool in_both =
        dets[0].mask.contains(int(std::floor(uv->x())), int(std::floor(uv->y()))) &&
        dets[1].mask.contains(int(std::floor(uv->x())), int(std::floor(uv->y())));
    if (in_both) {
      ++shared;
      CHECK(f[7] == 1);
    }
  }
  CHECK(shared > 0);
}

TEST_CASE_TEMPLATE("invalid detections are rejected, naming the detection", Scalar, float, double) {
  const auto scene = two_plane_scene();
  const mvp::ImageSize size{scene.width, scene.height};
  using Gen =
      mvp::VirtualPointGenerator<mvp::Pinhole<Scalar>, mvp::UniformSampler, mvp::NearestDepth>;
  const Gen gen;
  auto message = [&](mvp::Detection d) {
    try {
      run<Scalar>(gen, scene, scene.cloud, {detection(0, 0, 1, rect_mask(size, 0, 0, 5, 5)), d});
    } catch (const mvp::Error& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  CHECK(message(detection(0, 0, 1, rect_mask({320, 240}, 0, 0, 5, 5)))
            .find("detection 1 (camera 0): mask size 320x240") != std::string::npos);
  CHECK(message(detection(0, 10, 1, rect_mask(size, 0, 0, 5, 5))).find("class id 10") !=
        std::string::npos);
  CHECK(message(detection(0, -1, 1, rect_mask(size, 0, 0, 5, 5))).find("class id -1") !=
        std::string::npos);
  CHECK(
      message(detection(0, 1, std::numeric_limits<float>::quiet_NaN(), rect_mask(size, 0, 0, 5, 5)))
          .find("score nan") != std::string::npos);
  CHECK(message(detection(1, 1, 1, rect_mask(size, 0, 0, 5, 5)))
            .find("detection 1: camera index 1") != std::string::npos);
  CHECK_THROWS_AS(Gen(mvp::UniformSampler(), {}, mvp::GeneratorConfig{.num_classes = 0}),
                  mvp::Error);
}

TEST_CASE_TEMPLATE("same seed, same output; other seed, other samples", Scalar, float, double) {
  const auto scene = two_plane_scene();
  const mvp::ImageSize size{scene.width, scene.height};
  const std::vector<mvp::Detection> dets{detection(0, 0, 0.9f, rect_mask(size, 100, 100, 300, 300)),
                                         detection(0, 4, 0.5f, rect_mask(size, 350, 50, 600, 400))};
  using Gen =
      mvp::VirtualPointGenerator<mvp::Pinhole<Scalar>, mvp::UniformSampler, mvp::BilinearDepth>;
  mvp::GeneratorConfig c1, c2;
  c1.seed = 42;
  c2.seed = 43;
  const auto a = run<Scalar>(Gen({}, {}, c1), scene, scene.cloud, dets);
  const auto b = run<Scalar>(Gen({}, {}, c1), scene, scene.cloud, dets);
  const auto c = run<Scalar>(Gen({}, {}, c2), scene, scene.cloud, dets);
  CHECK(same_output(a, b));
  REQUIRE(a.virtual_points.size() == c.virtual_points.size());
  std::size_t differ = 0;
  for (std::size_t i = 0; i < a.virtual_points.size(); ++i)
    differ += a.virtual_points[i].uv != c.virtual_points[i].uv;
  CHECK(differ > a.virtual_points.size() / 2);
  CHECK(a.painted_index == c.painted_index);  // painting does not depend on the seed
  // The sweep argument selects other streams under the same seed, reproducibly.
  {
    const auto cam = scene.camera<Scalar>();
    const auto cloud =
        mvp::PointCloudView::interleaved(scene.cloud.data(), scene.cloud.size() / 4, 4);
    mvp::GeneratorWorkspace<Scalar> ws;
    mvp::GeneratorOutput<Scalar> s0, s1, s1_again;
    const Gen gen({}, {}, c1);
    gen.generate(cloud, std::span(&cam, 1), dets, ws, s0, 0);
    gen.generate(cloud, std::span(&cam, 1), dets, ws, s1, 1);
    gen.generate(cloud, std::span(&cam, 1), dets, ws, s1_again, 1);
    CHECK(same_output(s0, a));
    CHECK(same_output(s1, s1_again));
    CHECK(!same_output(s0, s1));
  }
  // A detection's samples do not depend on the other detections (per-detection streams).
  const auto solo = run<Scalar>(Gen({}, {}, c1), scene, scene.cloud, {dets[0]});
  const std::size_t n0 = a.detection_stats[0].virtual_points;
  REQUIRE(solo.virtual_points.size() == n0);
  for (std::size_t i = 0; i < n0; ++i) CHECK(solo.virtual_points[i].uv == a.virtual_points[i].uv);
}

TEST_CASE_TEMPLATE("a warm generator allocates nothing; threads with their own workspaces agree",
                   Scalar, float, double) {
  const auto scene = two_plane_scene();
  const mvp::ImageSize size{scene.width, scene.height};
  const std::vector<mvp::Detection> dets{detection(0, 0, 0.9f, rect_mask(size, 100, 100, 300, 300)),
                                         detection(0, 4, 0.5f, rect_mask(size, 250, 50, 600, 400)),
                                         detection(0, 8, 0.3f, rect_mask(size, 10, 300, 200, 470))};
  const auto cam = scene.camera<Scalar>();
  const auto cloud =
      mvp::PointCloudView::interleaved(scene.cloud.data(), scene.cloud.size() / 4, 4);
  const auto half = mvp::PointCloudView::interleaved(scene.cloud.data(), scene.cloud.size() / 8, 4);

  auto check_warm = [&](const auto& gen) {
    mvp::GeneratorWorkspace<Scalar> ws;
    mvp::GeneratorOutput<Scalar> out;
    gen.generate(cloud, std::span(&cam, 1), dets, ws, out);  // warm-up
    const std::size_t before = mvp::test::allocations();
    gen.generate(cloud, std::span(&cam, 1), dets, ws, out);
    gen.generate(half, std::span(&cam, 1), dets, ws, out);
    gen.generate(cloud, std::span(&cam, 1), dets, ws, out);
    CHECK(mvp::test::allocations() == before);
    CHECK(out.virtual_points.size() > 0);
  };
  check_warm(
      mvp::VirtualPointGenerator<mvp::Pinhole<Scalar>, mvp::UniformSampler, mvp::NearestDepth>());
  check_warm(mvp::VirtualPointGenerator<mvp::Pinhole<Scalar>, mvp::StratifiedSampler,
                                        mvp::BilinearDepth>());
  check_warm(mvp::VirtualPointGenerator<mvp::Pinhole<Scalar>, mvp::UniformSampler,
                                        mvp::KnnInverseDistance>());
  check_warm(mvp::VirtualPointGenerator<mvp::Pinhole<Scalar>, mvp::UniformSampler,
                                        mvp::ForegroundNearest>());
  check_warm(
      mvp::VirtualPointGenerator<mvp::Pinhole<Scalar>, mvp::UniformSampler, mvp::ObjectNearest>());
  check_warm(mvp::make_parity_generator<mvp::Pinhole<Scalar>>(7));

  const mvp::VirtualPointGenerator<mvp::Pinhole<Scalar>, mvp::UniformSampler, mvp::NearestDepth>
      gen;
  mvp::GeneratorWorkspace<Scalar> ws;
  mvp::GeneratorOutput<Scalar> serial;
  gen.generate(cloud, std::span(&cam, 1), dets, ws, serial);
  std::vector<mvp::GeneratorOutput<Scalar>> outs(4);
  std::vector<std::thread> threads;
  for (auto& o : outs)
    threads.emplace_back([&, po = &o] {
      mvp::GeneratorWorkspace<Scalar> local;
      for (int r = 0; r < 3; ++r) gen.generate(cloud, std::span(&cam, 1), dets, local, *po);
    });
  for (auto& t : threads) t.join();
  for (const auto& o : outs) CHECK(same_output(serial, o));
}

TEST_CASE_TEMPLATE("parity mode makes tau points per mask with points; invariants hold", Scalar,
                   float, double) {
  const auto scene = two_plane_scene();
  const mvp::ImageSize size{scene.width, scene.height};
  const std::vector<mvp::Detection> dets{
      detection(0, 0, 0.9f, rect_mask(size, 100, 100, 300, 300)),
      detection(0, 4, 0.5f, rect_mask(size, 250, 50, 600, 400)),
      detection(0, 8, 0.3f, rect_mask(size, 0, 0, 640, 1)),
      detection(0, 2, 0.2f, rect_mask(size, 600, 470, 601, 471))};
  const auto gen = mvp::make_parity_generator<mvp::Pinhole<Scalar>>(3);
  const auto out = run<Scalar>(gen, scene, scene.cloud, dets);
  const auto cam = scene.camera<Scalar>();
  const auto cloud =
      mvp::PointCloudView::interleaved(scene.cloud.data(), scene.cloud.size() / 4, 4);
  mvp::test::check_invariants<mvp::ReferencePixels, mvp::Pinhole<Scalar>>(
      cloud, std::span(&cam, 1), dets, out,
      {.nearest = true, .first_owner = true, .padded_count = 50});
  CHECK(out.detection_stats[2].empty_frustum);  // row 0 / column 0 are outside the reference image
}

// Frustums (32 px cells, candidates in cells that a mask box overlaps) and painting (slots,
// bitmap scan) against a brute force: every projection of project_points tested against every
// mask of its camera. Each detection has its own class, so under AllMasks and the max merge a
// painted point's one-hot part is exactly the set of detections whose frustums hold it; under
// FirstOwner it is the first such detection of each camera. Random blob masks with holes, some
// at the image's edges, some overlapping, an empty one and one covering the whole image, on two
// cameras (the second turned, so that a point can be in both).
template <class Scalar, class Frustum>
void check_frustums_and_painting(std::uint32_t seed, mvp::PaintMerge merge) {
  CAPTURE(seed);
  mvp::test::PlaneScene scene;
  scene.planes.push_back({Eigen::Vector3d(0.1, -0.1, 1).normalized(), 9});
  scene.scan(3, 2, seed);
  auto cam0 = scene.camera<Scalar>();
  mvp::test::PlaneScene turned = scene;
  turned.cam_from_lidar = mvp::test::forward_cam_from_lidar({0.1, -0.2, 0.3}) *
                          (Eigen::Matrix4d() << std::cos(0.3), -std::sin(0.3), 0, 0, std::sin(0.3),
                           std::cos(0.3), 0, 0, 0, 0, 1, 0, 0, 0, 0, 1)
                              .finished();
  const std::vector<mvp::Camera<mvp::Pinhole<Scalar>>> cams = {cam0, turned.camera<Scalar>()};
  const mvp::ImageSize size{scene.width, scene.height};

  std::mt19937 rng(seed);
  auto uni = [&](int lo, int hi) { return std::uniform_int_distribution<int>(lo, hi)(rng); };
  std::vector<mvp::Detection> dets;
  const int num = 24;
  for (int i = 0; i < num; ++i) {
    std::vector<std::uint8_t> px(static_cast<std::size_t>(size.width * size.height), 0);
    if (i == 5) std::fill(px.begin(), px.end(), 1);  // the whole image
    if (i != 7) {                                    // 7: empty
      for (int blob = 0; blob < uni(1, 3); ++blob) {
        const int cx = uni(-40, size.width + 40), cy = uni(-40, size.height + 40);
        const int rx = uni(3, 120), ry = uni(3, 90);
        for (int y = std::max(0, cy - ry); y < std::min(size.height, cy + ry); ++y)
          for (int x = std::max(0, cx - rx); x < std::min(size.width, cx + rx); ++x) {
            const double a = double(x - cx) / rx, b = double(y - cy) / ry;
            if (a * a + b * b < 1 && uni(0, 9) != 0)  // holes: one pixel in ten left out
              px[static_cast<std::size_t>(y * size.width + x)] = 1;
          }
      }
    }
    dets.push_back(detection(i % 2, i, 0.05f + 0.9f * float(uni(0, 100)) / 100.f,
                             mvp::InstanceMask::from_binary(px.data(), size, size.width)));
  }

  mvp::GeneratorConfig config;
  config.num_classes = num;
  config.paint_merge = merge;
  const mvp::VirtualPointGenerator<mvp::Pinhole<Scalar>, mvp::UniformSampler, mvp::NearestDepth,
                                   Frustum>
      gen(mvp::UniformSampler(5), mvp::NearestDepth{}, config);
  const auto view = mvp::PointCloudView::interleaved(scene.cloud.data(), scene.cloud.size() / 4, 4);
  mvp::GeneratorWorkspace<Scalar> ws;
  mvp::GeneratorOutput<Scalar> out;
  gen.generate(view, cams, dets, ws, out);

  // The brute force.
  std::vector<mvp::ProjectionBuffer<Scalar>> bufs;
  mvp::project_points(view, cams, bufs);
  const std::size_t K1 = num + 1;
  std::map<mvp::PointIndex, std::vector<float>> want;  // point -> feature
  std::map<mvp::PointIndex, int> best;                 // highest-score merge: best detection
  std::vector<std::size_t> frustum_points(dets.size(), 0);
  for (std::size_t c = 0; c < cams.size(); ++c)
    for (const auto& p : bufs[c].points()) {
      const int x = static_cast<int>(std::floor(p.u)), y = static_cast<int>(std::floor(p.v));
      for (std::size_t d = 0; d < dets.size(); ++d) {
        if (static_cast<std::size_t>(dets[d].camera) != c || !dets[d].mask.contains(x, y)) continue;
        frustum_points[d]++;
        auto& f = want.try_emplace(p.index, K1, 0.f).first->second;
        f[static_cast<std::size_t>(dets[d].class_id)] = 1.f;
        f[K1 - 1] = std::max(f[K1 - 1], dets[d].score);
        auto [it, fresh] = best.try_emplace(p.index, static_cast<int>(d));
        const float s = dets[static_cast<std::size_t>(it->second)].score;
        if (!fresh &&
            (dets[d].score > s || (dets[d].score == s && static_cast<int>(d) < it->second)))
          it->second = static_cast<int>(d);
        if constexpr (Frustum::exclusive) break;  // the first mask of the camera takes it
      }
    }
  for (std::size_t d = 0; d < dets.size(); ++d) {
    CAPTURE(d);
    CHECK(out.detection_stats[d].frustum_points == frustum_points[d]);
  }
  REQUIRE(out.painted_index.size() == want.size());
  REQUIRE(out.painted_features.size() == want.size() * K1);
  std::size_t k = 0;
  for (const auto& [index, feature] : want) {
    CAPTURE(index);
    REQUIRE(out.painted_index[k] == index);
    std::vector<float> expect = feature;
    if (merge == mvp::PaintMerge::highest_score) {
      const mvp::Detection& d = dets[static_cast<std::size_t>(best.at(index))];
      expect.assign(K1, 0.f);
      expect[static_cast<std::size_t>(d.class_id)] = 1.f;
      expect[K1 - 1] = d.score;
    }
    const std::vector<float> got(
        out.painted_features.begin() + static_cast<std::ptrdiff_t>(k * K1),
        out.painted_features.begin() + static_cast<std::ptrdiff_t>((k + 1) * K1));
    CHECK(got == expect);
    ++k;
  }
  // The scenes exercise what they should: overlaps, and points in both cameras.
  std::size_t multi = 0;
  for (const auto& [index, feature] : want)
    multi += std::count(feature.begin(), feature.end() - 1, 1.f) > 1;
  CHECK(multi > 0);
  CHECK(out.detection_stats[7].frustum_points == 0);
  CHECK(out.detection_stats[5].frustum_points > 0);
}

TEST_CASE_TEMPLATE("frustums and painting equal a brute force over every projection and mask",
                   Scalar, float, double) {
  for (std::uint32_t seed : {11u, 12u, 13u}) {
    check_frustums_and_painting<Scalar, mvp::AllMasks>(seed, mvp::PaintMerge::max);
    check_frustums_and_painting<Scalar, mvp::AllMasks>(seed, mvp::PaintMerge::highest_score);
    check_frustums_and_painting<Scalar, mvp::FirstOwner>(seed, mvp::PaintMerge::max);
    check_frustums_and_painting<Scalar, mvp::FirstOwner>(seed, mvp::PaintMerge::highest_score);
  }
}
