// The occlusion step (completion/occlusion.hpp): CameraDepthBuffer against a brute-force
// reading of its definition, float and double, built from all projections or from a subset;
// the generator's hidden counts against the same reading over every projection of a camera;
// OcclusionTest validation.
#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include "mvp/completion/object.hpp"
#include "mvp/completion/occlusion.hpp"
#include "mvp/core/error.hpp"
#include "mvp/core/random.hpp"
#include "mvp/generator/generator.hpp"
#include "mvp/sampling/uniform.hpp"
#include "mvp/sim/scene.hpp"

namespace {

// The definition, point by point: (u, v, z) is hidden iff a projection q whose cell
// (floor(q.u / cell), floor(q.v / cell)) lies in the window's cell range and inside the built
// region's cell range has q.depth < z - margin_m - margin_rel z (computed in double, rounded to
// S).
template <class S>
bool brute_hidden(const std::vector<mvp::ProjectedPoint<S>>& pts, const mvp::OcclusionTest& t,
                  mvp::ImageSize size, mvp::PixelBox region, S u, S v, S z) {
  const auto cell = [&](double px) { return long(std::floor(px / t.cell_px)); };
  const long rx0 = cell(std::max<double>(0, region.x0 - t.side_px));
  const long ry0 = cell(std::max<double>(0, region.y0 - t.above_px));
  const long rx1 = cell(std::min<double>(size.width, region.x1 + t.side_px));
  const long ry1 = cell(std::min<double>(size.height, region.y1 + t.below_px));
  const long x0 = std::max(rx0, cell(double(u) - t.side_px));
  const long x1 = std::min(rx1, cell(double(u) + t.side_px));
  const long y0 = std::max(ry0, cell(double(v) - t.above_px));
  const long y1 = std::min(ry1, cell(double(v) + t.below_px));
  const S limit = S(double(z) - t.margin_m - t.margin_rel * double(z));
  for (const auto& q : pts) {
    const long cx = cell(double(q.u)), cy = cell(double(q.v));
    if (cx >= x0 && cx <= x1 && cy >= y0 && cy <= y1 && q.depth < limit) return true;
  }
  return false;
}

}  // namespace

TEST_CASE_TEMPLATE("CameraDepthBuffer::hidden follows its definition", S, float, double) {
  const mvp::ImageSize size{320, 200};
  mvp::SplitMix64 rng(11);
  auto uniform = [&](double lo, double hi) { return S(lo + (hi - lo) * rng.uniform01()); };
  mvp::CameraDepthBuffer<S> buffer;  // reused across trials, as the generator does
  for (int trial = 0; trial < 40; ++trial) {
    mvp::OcclusionTest t;
    t.cell_px = 1 + double(rng.uniform_below(8));
    t.side_px = double(rng.uniform_below(12));
    t.above_px = double(rng.uniform_below(6));
    t.below_px = double(rng.uniform_below(24));
    t.margin_m = 0.5 * double(rng.uniform_below(3));
    t.margin_rel = 0.05 * double(rng.uniform_below(3));
    std::vector<mvp::ProjectedPoint<S>> pts;
    const int n = 1 + int(rng.uniform_below(300));
    for (int i = 0; i < n; ++i)
      pts.push_back(
          {i, uniform(0, size.width - 1e-3), uniform(0, size.height - 1e-3), uniform(1, 40)});
    // build() takes any projections: a few left of or above the image (negative cells, where
    // truncation is not floor) must not count.
    for (int i = 0; i < 6; ++i)
      pts.push_back({n + i, uniform(-9, 0) - S(0.001), uniform(-3, size.height), uniform(0.5, 2)});
    const int x0 = int(rng.uniform_below(300)), y0 = int(rng.uniform_below(180));
    const mvp::PixelBox region{x0, y0, x0 + 1 + int(rng.uniform_below(120)),
                               y0 + 1 + int(rng.uniform_below(80))};
    buffer.build(pts, size, region, t);
    int hidden = 0;
    for (int q = 0; q < 200; ++q) {
      // Queries in the region, where the generator asks.
      const S u = uniform(region.x0, std::min(region.x1, size.width) - 1e-3);
      const S v = uniform(region.y0, std::min(region.y1, size.height) - 1e-3);
      const S z = uniform(1, 45);
      const bool want = brute_hidden(pts, t, size, region, u, v, z);
      CAPTURE(trial);
      CAPTURE(q);
      CHECK(buffer.hidden(u, v, z) == want);
      hidden += want;
    }
    if (trial == 0) CHECK(hidden > 0);
  }
}

TEST_CASE_TEMPLATE("CameraDepthBuffer from the projections in a box's reach answers as from all", S,
                   float, double) {
  // OcclusionTest::reach: a buffer built from the projections in the reach of a box answers,
  // for every query at a pixel of the box, as the definition over all projections.
  const mvp::ImageSize size{320, 200};
  mvp::SplitMix64 rng(12);
  auto uniform = [&](double lo, double hi) { return S(lo + (hi - lo) * rng.uniform01()); };
  mvp::CameraDepthBuffer<S> buffer;
  std::size_t left_out = 0;
  for (int trial = 0; trial < 60; ++trial) {
    mvp::OcclusionTest t;
    t.cell_px = 1 + double(rng.uniform_below(6)) + (trial % 3 == 0 ? 0.5 : 0.0);
    t.side_px = double(rng.uniform_below(12)) + (trial % 2 == 0 ? 0.25 : 0.0);
    t.above_px = double(rng.uniform_below(6));
    t.below_px = double(rng.uniform_below(24));
    t.margin_m = 0.5 * double(rng.uniform_below(3));
    t.margin_rel = 0.05 * double(rng.uniform_below(3));
    const int x0 = int(rng.uniform_below(280)), y0 = int(rng.uniform_below(170));
    const mvp::PixelBox box{x0, y0, std::min(size.width, x0 + 1 + int(rng.uniform_below(60))),
                            std::min(size.height, y0 + 1 + int(rng.uniform_below(40)))};
    const mvp::PixelBox reach = t.reach(box, size);
    // Dense near the reach's edges, where a reach one pixel too small loses a projection.
    std::vector<mvp::ProjectedPoint<S>> pts;
    std::vector<std::uint32_t> inside;
    for (int i = 0; i < 1500; ++i) {
      const S u = uniform(std::max(0, reach.x0 - 6), std::min(size.width, reach.x1 + 6) - 1e-3);
      const S v = uniform(std::max(0, reach.y0 - 6), std::min(size.height, reach.y1 + 6) - 1e-3);
      pts.push_back({i, u, v, uniform(1, 40)});
      if (reach.contains(int(std::floor(u)), int(std::floor(v))))
        inside.push_back(std::uint32_t(i));
    }
    left_out += pts.size() - inside.size();
    buffer.build(pts, inside, size, box, t);
    for (int q = 0; q < 300; ++q) {
      const S u = uniform(box.x0, box.x1 - 1e-3), v = uniform(box.y0, box.y1 - 1e-3);
      const S z = uniform(1, 45);
      CAPTURE(trial);
      CAPTURE(q);
      CHECK(buffer.hidden(u, v, z) == brute_hidden(pts, t, size, box, u, v, z));
    }
  }
  CHECK(left_out > 0);
}

TEST_CASE_TEMPLATE("the generator's hidden counts follow the definition over all projections", S,
                   float, double) {
  // Per detection, frustum_hidden = the members (AllMasks) hidden by the definition over every
  // projection of the camera, the region being the box around the camera's masks; the
  // generator builds its z-buffer only from the projections in the masks' reach.
  mvp::sim::SceneConfig config;
  config.rig.image_size = {640, 360};
  config.detection.mask_dilation_px = 2;
  mvp::SplitMix64 rng(13);
  std::size_t hidden_total = 0;
  for (int trial = 0; trial < 6; ++trial) {
    config.seed = std::uint64_t(trial);
    const auto scene = mvp::sim::make_scene<S>(config);
    mvp::OcclusionTest t;
    // Windows of up to three of the generator's 32 px cells, so that a reach short by a cell
    // loses projections.
    t.cell_px = 1 + double(rng.uniform_below(16));
    t.side_px = double(rng.uniform_below(48));
    t.above_px = double(rng.uniform_below(24));
    t.below_px = double(rng.uniform_below(96));
    const mvp::ObjectNearest strategy(t, {}, {});
    const mvp::VirtualPointGenerator<mvp::Pinhole<S>, mvp::UniformSampler, mvp::ObjectNearest> gen(
        mvp::UniformSampler(5, false), strategy, {});
    typename decltype(gen)::Workspace ws;
    mvp::GeneratorOutput<S> out;
    gen.generate(scene.cloud(), scene.cameras, scene.detections, ws, out);

    std::vector<mvp::ProjectionBuffer<S>> proj(scene.cameras.size());
    mvp::project_points(scene.cloud(), std::span<const mvp::Camera<mvp::Pinhole<S>>>(scene.cameras),
                        std::span<mvp::ProjectionBuffer<S>>(proj));
    for (std::size_t c = 0; c < scene.cameras.size(); ++c) {
      const std::vector<mvp::ProjectedPoint<S>> all(proj[c].points().begin(),
                                                    proj[c].points().end());
      mvp::PixelBox region;
      for (const auto& d : scene.detections) {
        const mvp::PixelBox b = d.mask.box();
        if (std::size_t(d.camera) != c || b.empty()) continue;
        region = region.empty()
                     ? b
                     : mvp::PixelBox{std::min(region.x0, b.x0), std::min(region.y0, b.y0),
                                     std::max(region.x1, b.x1), std::max(region.y1, b.y1)};
      }
      for (std::size_t k = 0; k < scene.detections.size(); ++k) {
        const auto& d = scene.detections[k];
        if (std::size_t(d.camera) != c) continue;
        std::size_t hidden = 0;
        for (const auto& p : all)
          if (d.mask.contains(int(std::floor(p.u)), int(std::floor(p.v))) &&
              brute_hidden(all, t, scene.cameras[c].size, region, p.u, p.v, p.depth))
            ++hidden;
        CAPTURE(trial);
        CAPTURE(k);
        CHECK(out.detection_stats[k].frustum_hidden == hidden);
        hidden_total += hidden;
      }
    }
  }
  CHECK(hidden_total > 0);
}

TEST_CASE_TEMPLATE(
    "CameraDepthBuffer: a point is never hidden by itself, and a nearer "
    "point below it hides it",
    S, float, double) {
  const mvp::ImageSize size{100, 100};
  const mvp::OcclusionTest t;  // 4 px cells, +-8 px, 16 px below, 1 m + 10 %
  std::vector<mvp::ProjectedPoint<S>> pts = {{0, S(50.5), S(40.5), S(20)}};
  mvp::CameraDepthBuffer<S> buffer;
  buffer.build(pts, size, {0, 0, 100, 100}, t);
  CHECK(!buffer.hidden(S(50.5), S(40.5), S(20)));
  // A point at 10 m, 12 px below: hides (50.5, 40.5) at 20 m, not one at 11 m (within the
  // margin: 11 - 1 - 1.1 < 10 is false), not one 12 px below it (the window looks down only).
  pts.push_back({1, S(50.5), S(52.5), S(10)});
  buffer.build(pts, size, {0, 0, 100, 100}, t);
  CHECK(buffer.hidden(S(50.5), S(40.5), S(20)));
  CHECK(!buffer.hidden(S(50.5), S(40.5), S(11)));
  CHECK(!buffer.hidden(S(50.5), S(64.5), S(20)));
  // An empty region builds an empty buffer: nothing is hidden.
  buffer.build(pts, size, {}, t);
  CHECK(!buffer.hidden(S(50.5), S(40.5), S(20)));
}

TEST_CASE("OcclusionTest::validate names the field and the value") {
  auto message = [](mvp::OcclusionTest t) {
    try {
      t.validate();
    } catch (const mvp::Error& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  CHECK(message({}).empty());
  mvp::OcclusionTest t;
  t.cell_px = 0.5;
  CHECK(message(t).find("cell_px = 0.5") != std::string::npos);
  t = {};
  t.below_px = -1;
  CHECK(message(t).find("below_px = -1") != std::string::npos);
  t = {};
  t.margin_rel = std::nan("");
  CHECK(message(t).find("margin_rel = nan") != std::string::npos);
  t = {};
  t.side_px = INFINITY;
  CHECK(message(t).find("side_px = inf") != std::string::npos);
  t = {};
  t.below_px = 70000;  // beyond any image
  CHECK(message(t).find("below_px = 70000 (must be <= 65536)") != std::string::npos);
  t = {};
  t.side_px = 65536;
  CHECK(message(t).empty());
}
