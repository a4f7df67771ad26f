// One templated suite over every depth strategy and sampler of the policy lists
// (completion/strategies.hpp, sampling/samplers.hpp), float and double, each queried through
// ImageGrid and through a brute-force PixelIndex (support/brute_index.hpp): on a synthetic tilted
// plane seen through a lidar-like scan pattern, each strategy must reach a stated depth error,
// and both indexes must give the same points.
#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "mvp/completion/strategies.hpp"
#include "mvp/generator/generator.hpp"
#include "mvp/sampling/samplers.hpp"
#include "support/brute_index.hpp"
#include "support/synthetic.hpp"

namespace {

// Error bounds, relative to the true depth, that each strategy must reach on the tilted plane
// (depth ~8..16 m across the mask, scan rows 6 px apart, points 3 px apart with jitter).
// Nearest copies the depth of a point up to ~4 px away: its error is the plane's depth
// gradient times that distance (measured: mean 8e-4, max 2.9e-3). IDW of 1/z over 4
// neighbours roughly halves it (measured: mean 3.5e-4, max 1.5e-3). Bilinear interpolation of
// 1/z is exact on a plane; what is left is the float32 storage of the lidar points (~1e-7
// relative; measured mean 3e-8, max 9e-8 in float and double alike).
struct Bounds {
  double mean_rel;
  double max_rel;
};

template <class Strategy>
Bounds bounds_for() {
  if constexpr (std::is_same_v<Strategy, mvp::BilinearDepth> ||
                std::is_same_v<Strategy, mvp::ForegroundBilinear>)
    return {1e-6, 1e-5};
  if constexpr (std::is_same_v<Strategy, mvp::KnnInverseDistance>) return {6e-4, 2.5e-3};
  return {1.5e-3, 5e-3};  // nearest and foreground (no background on a single plane)
}

template <class Strategy>
Strategy make_strategy() {
  return mvp::make_depth_strategy<Strategy>({});  // the tool's defaults
}

template <class S, class Sm, class Sc, template <class> class Idx>
struct Case {
  using Strategy = S;
  using Sampler = Sm;
  using Scalar = Sc;
  using Index = Idx<Sc>;
};

// The product of the lists, as the std::tuple of cases that doctest's TEST_CASE_TEMPLATE_APPLY
// takes (Sampler void: the test picks its own).
template <class S, class Sampler>
using CasesOf =
    std::tuple<Case<S, Sampler, float, mvp::ImageGrid>, Case<S, Sampler, double, mvp::ImageGrid>,
               Case<S, Sampler, float, mvp::test::BruteForceIndex>,
               Case<S, Sampler, double, mvp::test::BruteForceIndex>>;
template <class S, class... Samplers>
auto cases_of_strategy(mvp::TypeList<Samplers...>) {
  return std::tuple_cat(CasesOf<S, Samplers>{}...);
}
template <class SamplerList, class... Ss>
auto all_cases(mvp::TypeList<Ss...>) {
  return std::tuple_cat(cases_of_strategy<Ss>(SamplerList{})...);
}
using StrategySamplerCases = decltype(all_cases<mvp::MaskSamplers>(mvp::DepthStrategies{}));
using StrategyCases = decltype(all_cases<mvp::TypeList<void>>(mvp::DepthStrategies{}));

template <class C>
using GeneratorOf =
    mvp::VirtualPointGenerator<mvp::Pinhole<typename C::Scalar>, typename C::Sampler,
                               typename C::Strategy, mvp::AllMasks, mvp::StandardPixels,
                               typename C::Index>;

}  // namespace

TEST_CASE_TEMPLATE_DEFINE("every strategy reaches its stated error on a tilted plane", C,
                          tilted_plane) {
  using Scalar = typename C::Scalar;
  using Strategy = typename C::Strategy;
  using Sampler = typename C::Sampler;
  mvp::test::PlaneScene scene;
  // Plane tilted about the camera's y axis: depth grows to the right (8 m to 16 m).
  const Eigen::Vector3d n = Eigen::Vector3d(-0.45, 0.1, 1).normalized();
  scene.planes.push_back({n, 11.0 * n.z()});
  scene.scan(6, 3, 7);
  const auto camera = scene.camera<Scalar>();
  const mvp::ImageSize size{scene.width, scene.height};

  std::vector<mvp::Detection> dets(1);
  dets[0].camera = 0;
  dets[0].class_id = 3;
  dets[0].score = 0.8f;
  dets[0].mask = mvp::test::rect_mask(size, 40, 30, 600, 450);

  using Gen = GeneratorOf<C>;
  const Gen gen(Sampler(400), make_strategy<Strategy>(), mvp::GeneratorConfig{});
  typename Gen::Workspace ws;
  mvp::GeneratorOutput<Scalar> out;
  const auto cloud =
      mvp::PointCloudView::interleaved(scene.cloud.data(), scene.cloud.size() / 4, 4);
  gen.generate(cloud, std::span(&camera, 1), dets, ws, out);

  REQUIRE(out.virtual_points.size() == 400);
  double sum = 0, worst = 0;
  for (const auto& vp : out.virtual_points) {
    const double truth = scene.depth_at(double(vp.uv.x()), double(vp.uv.y()));
    const double rel = std::abs(double(vp.depth) - truth) / truth;
    sum += rel;
    worst = std::max(worst, rel);
    // The virtual point lies on the sample's ray at the estimated depth.
    const mvp::Vec3<Scalar> p_cam = camera.cam_from_lidar * vp.p_lidar;
    const auto uv = camera.model.project(p_cam);
    REQUIRE(uv);
    CHECK(std::abs(double(uv->x() - vp.uv.x())) < 1e-3);
    CHECK(std::abs(double(uv->y() - vp.uv.y())) < 1e-3);
  }
  const double mean = sum / double(out.virtual_points.size());
  const Bounds b = bounds_for<Strategy>();
  INFO(Strategy::name, " / ", Sampler::name, ": mean rel error ", mean, ", max ", worst);
  CHECK(mean <= b.mean_rel);
  CHECK(worst <= b.max_rel);
  // Nearest must not be exact here, or the plane would not test interpolation at all.
  if constexpr (std::is_same_v<Strategy, mvp::NearestDepth>) CHECK(mean > 1e-4);
}
TEST_CASE_TEMPLATE_APPLY(tilted_plane, StrategySamplerCases);

namespace {

template <class Strategy, class Scalar, class Index = mvp::ImageGrid<Scalar>>
mvp::GeneratorOutput<Scalar> run_single_mask(const mvp::test::PlaneScene& scene,
                                             const mvp::InstanceMask& mask, Strategy strategy,
                                             int samples, std::size_t* removed = nullptr) {
  const auto camera = scene.camera<Scalar>();
  std::vector<mvp::Detection> dets(1);
  dets[0].camera = 0;
  dets[0].class_id = 7;
  dets[0].score = 0.9f;
  dets[0].mask = mask;
  using Gen = mvp::VirtualPointGenerator<mvp::Pinhole<Scalar>, mvp::UniformSampler, Strategy,
                                         mvp::AllMasks, mvp::StandardPixels, Index>;
  const Gen gen(mvp::UniformSampler(samples, false), strategy, mvp::GeneratorConfig{});
  typename Gen::Workspace ws;
  mvp::GeneratorOutput<Scalar> out;
  const auto cloud =
      mvp::PointCloudView::interleaved(scene.cloud.data(), scene.cloud.size() / 4, 4);
  gen.generate(cloud, std::span(&camera, 1), dets, ws, out);
  if (removed) *removed = out.detection_stats[0].frustum_removed;
  return out;
}

}  // namespace

TEST_CASE_TEMPLATE_DEFINE("every strategy is exact on a fronto-parallel plane", C,
                          fronto_parallel) {
  using Scalar = typename C::Scalar;
  mvp::test::PlaneScene scene;
  scene.planes.push_back({Eigen::Vector3d(0, 0, 1), 12.5});
  scene.scan(5, 2, 11);
  const auto out = run_single_mask<typename C::Strategy, Scalar, typename C::Index>(
      scene, mvp::test::rect_mask({scene.width, scene.height}, 100, 80, 500, 400),
      make_strategy<typename C::Strategy>(), 300);
  REQUIRE(out.virtual_points.size() == 300);
  for (const auto& vp : out.virtual_points) CHECK(std::abs(double(vp.depth) - 12.5) < 2e-5);
}
TEST_CASE_TEMPLATE_APPLY(fronto_parallel, StrategyCases);

TEST_CASE_TEMPLATE_DEFINE("samples beyond max_pixel_distance make no point and are counted", C,
                          beyond_limit) {
  using Scalar = typename C::Scalar;
  using Strategy = typename C::Strategy;
  mvp::test::PlaneScene scene;
  scene.planes.push_back({Eigen::Vector3d(0, 0, 1), 10});
  // Lidar points only in the left 100 columns of the mask [100, 500).
  scene.scan(4, 2, 5, 100, 200, 80, 400);
  const Strategy strategy = mvp::make_depth_strategy<Strategy>({.max_pixel_distance = 20});
  const auto out = run_single_mask<Strategy, Scalar, typename C::Index>(
      scene, mvp::test::rect_mask({scene.width, scene.height}, 100, 80, 500, 400), strategy, 400);
  const auto& st = out.detection_stats[0];
  CHECK(st.samples == 400);
  CHECK(st.no_neighbor > 0);
  CHECK(st.virtual_points + st.no_neighbor == 400);
  CHECK(out.totals.no_neighbor == st.no_neighbor);
  for (const auto& vp : out.virtual_points) {
    CHECK(vp.uv.x() < Scalar(221));  // within 20 px of the last column of points (< 201)
    CHECK(vp.pixel_distance <= Scalar(20));
  }
}
TEST_CASE_TEMPLATE_APPLY(beyond_limit, StrategyCases);

TEST_CASE_TEMPLATE("a mask bleeding onto the background: only foreground keeps the object depth",
                   Scalar, float, double) {
  // A person-sized plane at 10 m in front of a wall at 20 m; the mask is 30% wider than the
  // person, so a third of its frustum points lie on the wall.
  mvp::test::PlaneScene scene;
  scene.planes.push_back({Eigen::Vector3d(0, 0, 1), 20});
  scene.scan(4, 2, 3);
  std::vector<float> wall = scene.cloud;
  scene.cloud.clear();
  scene.plane_of_point.clear();
  scene.planes.insert(scene.planes.begin(), {Eigen::Vector3d(0, 0, 1), 10});
  scene.scan(4, 2, 3, 280, 360, 150, 330);  // the person: columns 280..360
  scene.cloud.insert(scene.cloud.end(), wall.begin(), wall.end());
  const auto mask = mvp::test::rect_mask({scene.width, scene.height}, 265, 150, 375, 330);

  std::size_t removed = 0;
  const auto near = run_single_mask<mvp::NearestDepth, Scalar>(scene, mask, {}, 500);
  const auto fg = run_single_mask<mvp::ForegroundNearest, Scalar>(scene, mask, {}, 500, &removed);
  auto on_wall = [](const auto& out) {
    std::size_t n = 0;
    for (const auto& vp : out.virtual_points) n += vp.depth > Scalar(15);
    return n;
  };
  CHECK(on_wall(near) > 100);  // nearest copies the wall's depth into the person
  CHECK(on_wall(fg) == 0);
  CHECK(removed > 0);
  CHECK(fg.virtual_points.size() == 500);
}

TEST_CASE_TEMPLATE("ImageGrid and the brute-force index give every strategy the same points",
                   Scalar, float, double) {
  // Two planes and a jittered scan: many near-ties in pixel distance, a depth discontinuity.
  mvp::test::PlaneScene scene;
  scene.planes.push_back({Eigen::Vector3d(0, 0, 1), 20});
  scene.scan(3, 2, 5);
  std::vector<float> wall = scene.cloud;
  scene.cloud.clear();
  scene.plane_of_point.clear();
  scene.planes.insert(scene.planes.begin(), {Eigen::Vector3d(0.2, 0, 1).normalized(), 9});
  scene.scan(3, 2, 9, 250, 380, 140, 340);
  scene.cloud.insert(scene.cloud.end(), wall.begin(), wall.end());
  const auto mask = mvp::test::rect_mask({scene.width, scene.height}, 240, 130, 390, 350);
  mvp::for_each_type<mvp::DepthStrategies>([&]<class Strategy>() {
    CAPTURE(Strategy::name);
    const Strategy strategy = make_strategy<Strategy>();
    const auto grid = run_single_mask<Strategy, Scalar>(scene, mask, strategy, 300);
    const auto brute = run_single_mask<Strategy, Scalar, mvp::test::BruteForceIndex<Scalar>>(
        scene, mask, strategy, 300);
    REQUIRE(grid.virtual_points.size() == brute.virtual_points.size());
    CHECK(grid.virtual_points.size() > 0);
    for (std::size_t i = 0; i < grid.virtual_points.size(); ++i) {
      const auto &a = grid.virtual_points[i], &b = brute.virtual_points[i];
      CHECK(a.source == b.source);
      CHECK(a.depth == b.depth);
      CHECK(a.pixel_distance == b.pixel_distance);
      CHECK(a.p_lidar == b.p_lidar);
    }
  });
}
