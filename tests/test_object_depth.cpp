// ObjectDepth (completion/object.hpp) and the generator's occlusion step on scenes built point
// by point, float and double: hidden lidar points are never used, bled border samples take the
// object's depth, masks whose support is only background get nothing and are counted; and on
// the synthetic scene's pedestrian in front of a wall, with the lidar above the camera.
#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <iterator>
#include <limits>
#include <numeric>
#include <set>
#include <string>
#include <vector>

#include "mvp/completion/strategies.hpp"
#include "mvp/core/random.hpp"
#include "mvp/generator/generator.hpp"
#include "mvp/sampling/given.hpp"
#include "mvp/sampling/uniform.hpp"
#include "mvp/sim/scene.hpp"
#include "support/mask_oracles.hpp"
#include "support/synthetic.hpp"

namespace {

// A forward camera (640 x 480, f = 500) and a cloud whose points are placed by their pixel and
// camera depth, so that each case says exactly what the camera sees.
template <class S>
struct PixelScene {
  mvp::test::PlaneScene geometry;  // camera only
  mvp::Camera<mvp::Pinhole<S>> camera = geometry.camera<S>();
  std::vector<float> cloud;  // x y z intensity
  std::vector<double> depth;

  int add(double u, double v, double z) {
    const mvp::Vec3<S> p_cam(S((u - geometry.cx) / geometry.fx * z),
                             S((v - geometry.cy) / geometry.fy * z), S(z));
    const mvp::Vec3<S> p = camera.cam_from_lidar.inverse() * p_cam;
    cloud.insert(cloud.end(), {float(p.x()), float(p.y()), float(p.z()), 0.5f});
    depth.push_back(z);
    return int(depth.size()) - 1;
  }
  // Points every `step` pixels over [u0, u1) x [v0, v1) at depth z; returns their indices.
  std::set<int> add_grid(int u0, int u1, int v0, int v1, int step, double z) {
    std::set<int> ids;
    for (int v = v0; v < v1; v += step)
      for (int u = u0; u < u1; u += step) ids.insert(add(u + 0.5, v + 0.5, z));
    return ids;
  }
  mvp::PointCloudView view() const {
    return mvp::PointCloudView::interleaved(cloud.data(), cloud.size() / 4, 4);
  }
  mvp::ImageSize size() const { return {geometry.width, geometry.height}; }
};

mvp::Detection detection_of(mvp::InstanceMask mask) {
  mvp::Detection d;
  d.camera = 0;
  d.class_id = 0;
  d.score = 0.9f;
  d.mask = std::move(mask);
  return d;
}

template <class S, class Strategy>
mvp::GeneratorOutput<S> run_given(const PixelScene<S>& scene, std::span<const mvp::Detection> dets,
                                  const mvp::GivenSamples<S>& samples, Strategy strategy = {}) {
  const mvp::VirtualPointGenerator<mvp::Pinhole<S>, mvp::GivenSampler<S>, Strategy> gen(
      mvp::GivenSampler<S>(samples), strategy, {});
  typename decltype(gen)::Workspace ws;
  mvp::GeneratorOutput<S> out;
  gen.generate(scene.view(), std::span(&scene.camera, 1), dets, ws, out);
  return out;
}

// Samples of detection 0 at the centres of the given pixels.
template <class S>
mvp::GivenSamples<S> samples_at(const std::vector<std::pair<int, int>>& pixels) {
  std::vector<int> det;
  std::vector<S> u, v;
  for (const auto& [x, y] : pixels) {
    det.push_back(0);
    u.push_back(S(x + 0.5));
    v.push_back(S(y + 0.5));
  }
  return mvp::GivenSamples<S>::from_rows(det, u, v, 1);
}

// The occlusion step switched off (no point is ever nearer by a billion metres).
mvp::ObjectNearest without_occlusion() {
  mvp::ObjectNearest s;
  s.occlusion.margin_m = 1e9;
  return s;
}

}  // namespace

TEST_CASE_TEMPLATE("a lidar point visible to the lidar but hidden from the camera is never used", S,
                   float, double) {
  // An object at 10 m fills [200, 300) x [150, 250) with points every 6 px (rows 150, 156, ...).
  // The lidar, above the camera, saw over the object's top: a background point at 30 m lands at
  // (250, 152), inside the object's exact mask, 4 px above the object's second row.
  PixelScene<S> scene;
  const std::set<int> object = scene.add_grid(200, 300, 156, 250, 6, 10.0);
  const int hidden = scene.add(250.5, 152.5, 30.0);
  const std::vector<mvp::Detection> dets = {
      detection_of(mvp::test::rect_mask(scene.size(), 200, 150, 300, 250))};
  // Samples around the hidden point, where nearest would copy it.
  const auto samples = samples_at<S>({{250, 152}, {249, 151}, {251, 153}, {250, 150}});
  const auto near = run_given<S, mvp::NearestDepth>(scene, dets, samples);
  const auto obj = run_given<S, mvp::ObjectNearest>(scene, dets, samples);
  REQUIRE(near.virtual_points.size() == 4);
  REQUIRE(obj.virtual_points.size() == 4);
  for (const auto& vp : near.virtual_points) CHECK(vp.source == hidden);  // the failure
  for (const auto& vp : obj.virtual_points) {
    CHECK(vp.source != hidden);
    CHECK(object.count(vp.source) == 1);
    CHECK(std::abs(double(vp.depth) - 10.0) < 1e-4);
  }
  const auto& st = obj.detection_stats[0];
  CHECK(st.frustum_hidden == 1);  // counted as hidden, nothing else is
  CHECK(st.frustum_points == object.size() + 1);
  CHECK(st.frustum_removed >= st.frustum_hidden);
  CHECK(obj.totals.frustum_hidden == 1);
  // Other strategies never run the step.
  CHECK(near.totals.frustum_hidden == 0);
}

TEST_CASE_TEMPLATE("a bled border sample takes the object's depth, whatever bleeds in", S, float,
                   double) {
  // The object at 10 m, [200, 300) x [150, 250), points every 4 px; around it a wall at 25 m
  // and, touching its left side, an occluder at 6 m (columns 180..200). The mask is the object
  // grown by 3 px, as a segmentation that bleeds: its border band holds wall and occluder points.
  PixelScene<S> scene;
  const std::set<int> object = scene.add_grid(200, 300, 150, 250, 4, 10.0);
  scene.add_grid(300, 340, 110, 290, 4, 25.0);  // wall, right
  scene.add_grid(180, 300, 110, 150, 4, 25.0);  // wall, above
  scene.add_grid(180, 300, 250, 290, 4, 25.0);  // wall, below
  scene.add_grid(180, 200, 150, 250, 4, 6.0);   // occluder, left (at 180, 184, ..., 196)
  scene.add_grid(197, 198, 150, 250, 4, 6.0);   // ... its rim at 197, inside the grown mask
  const std::vector<mvp::Detection> dets = {
      detection_of(mvp::test::rect_mask(scene.size(), 197, 147, 303, 253))};
  // Samples in the band, outside the object: the left, right, top and bottom strips.
  std::vector<std::pair<int, int>> band;
  for (int y = 150; y < 250; y += 10) band.insert(band.end(), {{197, y}, {198, y}, {301, y}});
  for (int x = 200; x < 300; x += 10) band.insert(band.end(), {{x, 148}, {x, 251}});
  const auto samples = samples_at<S>(band);

  const auto fg = run_given<S, mvp::ForegroundNearest>(scene, dets, samples);
  std::size_t fg_wrong = 0;
  for (const auto& vp : fg.virtual_points) fg_wrong += std::abs(double(vp.depth) - 10.0) > 1;
  CHECK(fg_wrong > band.size() / 4);  // the foreground filter takes the occluder for the object

  for (const mvp::ObjectNearest& strategy : {mvp::ObjectNearest{}, without_occlusion()}) {
    const auto obj = run_given<S>(scene, dets, samples, strategy);
    REQUIRE(obj.virtual_points.size() == band.size());
    for (const auto& vp : obj.virtual_points) {
      CAPTURE(vp.uv.x());
      CAPTURE(vp.uv.y());
      CHECK(object.count(vp.source) == 1);
      CHECK(std::abs(double(vp.depth) - 10.0) < 1e-4);
    }
  }
}

TEST_CASE_TEMPLATE("an object whose support is only background gets no virtual points, counted", S,
                   float, double) {
  PixelScene<S> scene;
  // A wall at 20 m over the whole view, points every 2 px.
  scene.add_grid(0, 640, 0, 480, 2, 20.0);
  // (a) A pole 6 px wide that the lidar missed: its mask's frustum is wall points, all within
  //     3 px of its edges, i.e. only what bleeds in from around it.
  // (b) A billboard-sized mask on the same wall: interior support, so it gets its points.
  // (c) A mask whose only points are background hidden from the camera behind a nearer
  //     surface just below the mask (at 8 m, rows 402..410): the occlusion step removes them.
  scene.add_grid(100, 160, 402, 412, 2, 8.0);
  const std::vector<mvp::Detection> dets = {
      detection_of(mvp::test::rect_mask(scene.size(), 300, 100, 306, 300)),
      detection_of(mvp::test::rect_mask(scene.size(), 400, 100, 500, 200)),
      detection_of(mvp::test::rect_mask(scene.size(), 110, 396, 150, 401))};
  const mvp::VirtualPointGenerator<mvp::Pinhole<S>, mvp::UniformSampler, mvp::ObjectNearest> gen(
      mvp::UniformSampler(40, false), {}, {});
  typename decltype(gen)::Workspace ws;
  mvp::GeneratorOutput<S> out;
  gen.generate(scene.view(), std::span(&scene.camera, 1), dets, ws, out);
  const auto &pole = out.detection_stats[0], &board = out.detection_stats[1],
             &behind = out.detection_stats[2];
  CHECK(pole.frustum_points > 100);
  CHECK(pole.empty_frustum);
  CHECK(pole.frustum_removed == pole.frustum_points);
  CHECK(pole.virtual_points == 0);
  CHECK(board.virtual_points == 40);
  CHECK(behind.frustum_points > 10);
  CHECK(behind.empty_frustum);
  CHECK(behind.frustum_hidden == behind.frustum_points);
  CHECK(behind.virtual_points == 0);
  CHECK(out.totals.empty_frustums == 2);
  for (const auto& vp : out.virtual_points) CHECK(vp.detection == 1);
  // Nearest gives both the wall's depth.
  const mvp::VirtualPointGenerator<mvp::Pinhole<S>, mvp::UniformSampler, mvp::NearestDepth> near(
      mvp::UniformSampler(40, false), {}, {});
  typename decltype(near)::Workspace ws2;
  mvp::GeneratorOutput<S> out2;
  near.generate(scene.view(), std::span(&scene.camera, 1), dets, ws2, out2);
  CHECK(out2.detection_stats[0].virtual_points == 40);
  CHECK(out2.detection_stats[2].virtual_points == 40);
}

TEST_CASE_TEMPLATE("the depth model keeps the nearest cluster of heavy interior weight", S, float,
                   double) {
  // A 60 x 60 mask. 12 object points deep inside at 15 m (weight 5 each: 60); in the 3 px
  // border band 30 background points at 40 m and 8 occluder points at 5 m (weight 0); deep
  // inside, 2 points of a pole at 12 m (10) and 15 points of background at 30 m (75). The
  // object wins: the pole is too light (< half of 75), the background is heavier but behind.
  // Neither the nearest, nor the largest, nor the heaviest cluster is the object.
  PixelScene<S> scene;
  const std::set<int> object = scene.add_grid(270, 310, 220, 250, 10, 15.0);
  for (int x = 250; x < 310; x += 2) scene.add(x + 0.5, 200.5, 40.0);  // top band, row 200
  for (int y = 210; y < 250; y += 5) scene.add(251.5, y + 0.5, 5.0);   // left band, column 251
  scene.add(262.5, 230.5, 12.0);
  scene.add(262.5, 240.5, 12.0);
  for (const int y : {208, 212, 250})
    for (int x = 258; x < 300; x += 10) scene.add(x + 0.5, y + 0.5, 30.0);
  const mvp::InstanceMask mask = mvp::test::rect_mask(scene.size(), 250, 200, 310, 260);
  mvp::FrustumBuffers<S> f;
  mvp::CompletionScratch<S> scratch;
  for (std::size_t i = 0; i < scene.depth.size(); ++i) {
    const mvp::Vec3<S> p_cam = scene.camera.cam_from_lidar * scene.view().xyz(i).template cast<S>();
    f.uv.emplace_back(scene.geometry.fx * p_cam.x() / p_cam.z() + scene.geometry.cx,
                      scene.geometry.fy * p_cam.y() / p_cam.z() + scene.geometry.cy);
    f.depth.push_back(p_cam.z());
    f.index.push_back(mvp::PointIndex(i));
  }
  const std::size_t n = f.size();
  const mvp::ObjectDepthModel model;
  const std::size_t removed = model.apply(f, mask, scratch);
  CHECK(removed == n - object.size());
  REQUIRE(f.size() == object.size());
  for (std::size_t i = 0; i < f.size(); ++i) {
    CHECK(object.count(f.index[i]) == 1);
    if (i > 0) CHECK(f.index[i] > f.index[i - 1]);  // order kept
  }
  // Weights: 0 in the border band, up to max_weight inside.
  CHECK(model.weight(mask, mvp::Vec2<S>(S(251.5), S(230.5))) == 0);
  CHECK(model.weight(mask, mvp::Vec2<S>(S(253.5), S(230.5))) == 1);  // 4 px in
  CHECK(model.weight(mask, mvp::Vec2<S>(S(280.5), S(230.5))) == model.max_weight);
  // min_points: the object's cluster has 12 points; asking for 13 leaves the mask nothing.
  mvp::ObjectDepthModel strict;
  strict.min_points = 13;
  mvp::FrustumBuffers<S> g = f;  // the 12 object points
  CHECK(strict.apply(g, mask, scratch) == 12);
  CHECK(g.size() == 0);
  strict.min_points = 12;
  g = f;
  CHECK(strict.apply(g, mask, scratch) == 0);
  CHECK(g.size() == 12);
}

TEST_CASE("make_depth_strategy passes the mask border to the depth model, validated") {
  const auto s = mvp::make_depth_strategy<mvp::ObjectNearest>({.mask_border_px = 0});
  CHECK(s.model.border_px == 0);
  CHECK(mvp::make_depth_strategy<mvp::ObjectNearest>({}).model.border_px == 3);
  try {
    (void)mvp::make_depth_strategy<mvp::ObjectNearest>({.mask_border_px = -2});
    FAIL("no error");
  } catch (const mvp::Error& e) {
    CHECK(std::string(e.what()).find("border_px = -2") != std::string::npos);
  }
  mvp::ObjectDepthModel m;
  m.gap_m = -1;
  CHECK_THROWS_AS(m.validate(), mvp::Error);
  CHECK_THROWS_AS(mvp::ObjectNearest(mvp::OcclusionTest{.cell_px = 0}, {}, {}), mvp::Error);
}

TEST_CASE_TEMPLATE("the occlusion step changes neither painting nor other strategies", S, float,
                   double) {
  mvp::sim::SceneConfig config;
  config.rig.image_size = {800, 450};
  config.detection.mask_dilation_px = 2;
  const auto scene = mvp::sim::make_scene<S>(config);
  auto run = [&]<class C>() {
    const mvp::VirtualPointGenerator<mvp::Pinhole<S>, mvp::UniformSampler, C> gen(
        mvp::UniformSampler(20, false), C{}, {});
    typename decltype(gen)::Workspace ws;
    mvp::GeneratorOutput<S> out;
    gen.generate(scene.cloud(), scene.cameras, scene.detections, ws, out);
    gen.generate(scene.cloud(), scene.cameras, scene.detections, ws, out);  // warm: the same
    return out;
  };
  const auto near = run.template operator()<mvp::NearestDepth>();
  const auto obj = run.template operator()<mvp::ObjectNearest>();
  CHECK(near.painted_index == obj.painted_index);
  CHECK(near.painted_features == obj.painted_features);
  CHECK(obj.totals.frustum_hidden > 0);
  CHECK(obj.totals.frustum_hidden <= obj.totals.frustum_removed);
  for (std::size_t d = 0; d < scene.detections.size(); ++d) {
    const auto &a = near.detection_stats[d], &b = obj.detection_stats[d];
    CHECK(a.frustum_points == b.frustum_points);  // gathered alike, hidden ones counted
    CHECK(b.empty_frustum == (b.frustum_points == b.frustum_removed));
  }
}

TEST_CASE_TEMPLATE("on the synthetic scene, a pedestrian before a wall gets no wall depth", S,
                   float, double) {
  // The layout of test_sim_scene's bleed case: a pedestrian 8 m ahead, a wall 20 m ahead; the
  // lidar (1.84 m) sees wall points over the head that project into the pedestrian's mask of
  // the lower FRONT camera (1.51 m). Masks exact and grown by 3 px.
  using Vec3d = Eigen::Vector3d;
  mvp::sim::Layout<double> layout;
  layout.objects.push_back(
      {mvp::sim::OrientedBox<double>{Vec3d(8, 0.3, 0.885), 0.73, 0.67, 1.77, 0}, 7, false});
  layout.walls.push_back(
      mvp::sim::OrientedBox<double>{Vec3d(25, 0, 5), 30, 10, 10, std::numbers::pi / 2});
  for (const int dilation : {0, 3}) {
    CAPTURE(dilation);
    mvp::sim::SceneConfig config;
    config.detection.mask_dilation_px = dilation;
    const auto scene = mvp::sim::make_scene<S>(config, layout);
    REQUIRE(!scene.detections.empty());
    const auto box = scene.box_lidar(0);
    auto run = [&]<class C>() {
      const mvp::VirtualPointGenerator<mvp::Pinhole<S>, mvp::UniformSampler, C> gen(
          mvp::UniformSampler(300, false), C{}, {});
      typename decltype(gen)::Workspace ws;
      mvp::GeneratorOutput<S> out;
      gen.generate(scene.cloud(), scene.cameras, scene.detections, ws, out);
      const std::int32_t wall_surface = 1;  // surface ids: objects 0..n-1, then the walls
      std::size_t wall = 0, far = 0, n = 0;
      for (const auto& vp : out.virtual_points) {
        if (vp.detection != 0) continue;
        ++n;
        wall += scene.lidar.surface[std::size_t(vp.source)] == wall_surface;
        far += !box.contains(vp.p_lidar, S(1));  // farther than 1 m along some box axis
      }
      return std::array<std::size_t, 3>{n, wall, far};
    };
    const auto near = run.template operator()<mvp::NearestDepth>();
    const auto obj = run.template operator()<mvp::ObjectNearest>();
    CHECK(near[1] > 0);  // nearest copies the wall's depth into the pedestrian
    CHECK(near[2] > 0);
    CHECK(obj[0] > 100);
    CHECK(obj[1] == 0);  // no source on the wall
    CHECK(obj[2] == 0);  // every virtual point within 1 m of its box
  }
}

TEST_CASE_TEMPLATE("order_by_depth sorts by depth, ties by index, as the comparison does", S, float,
                   double) {
  // The float path sorts integer keys made of the depth's bits: against a stable sort by <
  // (equal depths keep their index order), with negative depths, -0 and +0 (equal under <),
  // infinities and many ties.
  mvp::SplitMix64 rng(21);
  std::vector<std::uint32_t> order;
  std::vector<std::uint64_t> keys;
  const S specials[] = {
      S(0),        -S(0),        S(-1.5), S(1e-30), -S(1e-30),
      S(INFINITY), -S(INFINITY), S(3),    S(3),     std::numeric_limits<S>::denorm_min()};
  for (int trial = 0; trial < 200; ++trial) {
    const std::size_t n = rng.uniform_below(120);
    std::vector<S> depth(n);
    for (S& z : depth) {
      const auto pick = rng.uniform_below(4);
      z = pick == 0   ? specials[rng.uniform_below(std::size(specials))]
          : pick == 1 ? S(int(rng.uniform_below(5)))  // ties
                      : S(-50 + 100 * rng.uniform01());
    }
    std::vector<std::uint32_t> want(n);
    std::iota(want.begin(), want.end(), 0u);
    std::stable_sort(want.begin(), want.end(),
                     [&](std::uint32_t a, std::uint32_t b) { return depth[a] < depth[b]; });
    mvp::detail::order_by_depth(std::span<const S>(depth), order, keys);
    CAPTURE(trial);
    CHECK(order == want);
  }
}

namespace {

// ObjectDepthModel::apply read from its definition (object.hpp): the point indices it keeps,
// in order.
template <class S>
std::vector<mvp::PointIndex> reference_keep(const mvp::FrustumBuffers<S>& f,
                                            const mvp::InstanceMask& mask,
                                            const mvp::ObjectDepthModel& m) {
  const std::size_t n = f.size();
  std::vector<std::size_t> by_depth(n);
  std::iota(by_depth.begin(), by_depth.end(), std::size_t{0});
  std::stable_sort(by_depth.begin(), by_depth.end(),
                   [&](std::size_t a, std::size_t b) { return f.depth[a] < f.depth[b]; });
  std::vector<int> w(n);
  for (std::size_t i = 0; i < n; ++i)
    w[i] = std::max(
        0, mvp::test::brute_inset([&](int x, int y) { return mask.contains(x, y); },
                                  mask.image_size(), int(std::floor(f.uv[i].x())),
                                  int(std::floor(f.uv[i].y())), m.border_px + m.max_weight) -
               m.border_px);
  // Clusters of the sorted depths: a new one where the gap exceeds gap_m + gap_rel z.
  std::vector<std::vector<std::size_t>> clusters;
  for (std::size_t k = 0; k < n; ++k) {
    const std::size_t i = by_depth[k];
    if (k == 0 || double(f.depth[i]) - double(f.depth[by_depth[k - 1]]) >
                      m.gap_m + m.gap_rel * double(f.depth[by_depth[k - 1]]))
      clusters.emplace_back();
    clusters.back().push_back(i);
  }
  const auto weight_of = [&](const std::vector<std::size_t>& c) {
    double sum = 0;
    for (const std::size_t i : c) sum += w[i];
    return sum;
  };
  double total = 0, heaviest = 0;
  for (const auto& c : clusters) {
    total += weight_of(c);
    heaviest = std::max(heaviest, weight_of(c));
  }
  if (n == 0) return {};
  if (total == 0) return {};
  std::vector<std::size_t> keep;
  if (clusters.size() == 1) {
    keep = clusters[0];
  } else {
    for (const auto& c : clusters)
      if (weight_of(c) >= m.min_weight_share * heaviest) {
        keep = c;
        break;
      }
  }
  if (keep.size() < m.min_points) return {};
  std::sort(keep.begin(), keep.end());
  std::vector<mvp::PointIndex> out;
  for (const std::size_t i : keep) out.push_back(f.index[i]);
  return out;
}

}  // namespace

TEST_CASE_TEMPLATE("ObjectDepthModel::apply follows its definition on random frustums", S, float,
                   double) {
  // Random blob masks (one or two runs a row, some touching the image edge), points in and
  // around them at depths drawn around a few surfaces, random parameters: the kept points and
  // the removed count against the definition, read with a brute-force inset (through contains()).
  // Covers the nearest cluster taken without the others' weights and the full comparison, and
  // models outside validate()'s ranges.
  const mvp::ImageSize size{120, 90};
  mvp::SplitMix64 rng(22);
  std::size_t multi = 0, kept_nearest = 0, kept_other = 0, dropped = 0;
  mvp::CompletionScratch<S> scratch;
  for (int trial = 0; trial < 600; ++trial) {
    mvp::MaskBuilder b(size);
    const int y0 = int(rng.uniform_below(60)), h = 1 + int(rng.uniform_below(30));
    int cx = int(rng.uniform_below(120)), half = 2 + int(rng.uniform_below(20));
    for (int y = y0; y < std::min(size.height, y0 + h); ++y) {
      cx = std::clamp(cx + int(rng.uniform_below(5)) - 2, 0, size.width - 1);
      half = std::clamp(half + int(rng.uniform_below(5)) - 2, 1, 40);
      const int x0 = std::max(0, cx - half), x1 = std::min(size.width, cx + half);
      if (rng.uniform_below(6) == 0 && x1 - x0 > 6) {  // a gap: two runs
        const int g = x0 + 2 + int(rng.uniform_below(std::uint32_t(x1 - x0 - 4)));
        b.add_run(y, x0, g);
        b.add_run(y, g + 1, x1);
      } else {
        b.add_run(y, x0, x1);
      }
    }
    const mvp::InstanceMask mask = std::move(b).build();
    const mvp::PixelBox box = mask.box();
    mvp::ObjectDepthModel m;
    m.gap_m = 0.2 * double(rng.uniform_below(4));
    m.gap_rel = 0.01 * double(rng.uniform_below(4));
    m.border_px = int(rng.uniform_below(4));
    m.max_weight = 1 + int(rng.uniform_below(6));
    m.min_weight_share = 0.25 * double(1 + rng.uniform_below(4));
    m.min_points = 1 + rng.uniform_below(4);
    // Now and then a model set field by field past validate() (the generator checks only its
    // occlusion test): no weight at all, or no share; apply() must still follow the definition.
    if (trial % 10 == 3) m.max_weight = 0;
    if (trial % 10 == 7) m.min_weight_share = 0;
    const int surfaces = 1 + int(rng.uniform_below(4));
    std::vector<double> depth_of(static_cast<std::size_t>(surfaces));
    for (double& z : depth_of) z = 2 + 40 * rng.uniform01();
    mvp::FrustumBuffers<S> f;
    const int n = int(rng.uniform_below(60));
    for (int i = 0; i < n; ++i) {
      const S u = S(box.x0 - 2 + (box.width() + 4) * rng.uniform01());
      const S v = S(box.y0 - 2 + (box.height() + 4) * rng.uniform01());
      const double z = depth_of[rng.uniform_below(std::uint32_t(surfaces))];
      f.uv.emplace_back(u, v);
      f.depth.push_back(S(z + 0.05 * rng.uniform01()));
      f.index.push_back(mvp::PointIndex(3 * i + 1));
    }
    const std::vector<mvp::PointIndex> want = reference_keep(f, mask, m);
    const S nearest = f.depth.empty() ? S(0) : *std::min_element(f.depth.begin(), f.depth.end());
    const std::size_t removed = m.apply(f, mask, scratch);
    CAPTURE(trial);
    CHECK(removed == std::size_t(n) - want.size());
    CHECK(std::vector<mvp::PointIndex>(f.index.begin(), f.index.end()) == want);
    CHECK(f.uv.size() == f.index.size());
    CHECK(f.depth.size() == f.index.size());
    if (surfaces > 1 && n > 0) ++multi;
    if (want.empty())
      ++dropped;
    else if (*std::min_element(f.depth.begin(), f.depth.end()) == nearest)
      ++kept_nearest;
    else
      ++kept_other;
  }
  CHECK(multi > 100);
  CHECK(dropped > 20);
  CHECK(kept_nearest > 100);
  CHECK(kept_other > 20);
}
