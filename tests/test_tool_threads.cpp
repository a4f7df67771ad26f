// GeneratorConfig::threads: several cameras in parallel give, bit for bit, the output and
// every statistic of one thread, for every strategy, on random synthetic scenes (float and
// double) and on every real frame of data/; a warm threaded workspace allocates nothing; and
// HelperThreads (core/helper_threads.hpp) runs every part once and passes exceptions on.
#include <doctest/doctest.h>

#include <atomic>
#include <stdexcept>
#include <vector>

#include "app/frame.hpp"
#include "mvp/completion/foreground.hpp"
#include "mvp/completion/knn_idw.hpp"
#include "mvp/completion/nearest.hpp"
#include "mvp/completion/object.hpp"
#include "mvp/core/helper_threads.hpp"
#include "mvp/generator/generator.hpp"
#include "mvp/generator/parity.hpp"
#include "mvp/sampling/uniform.hpp"
#include "mvp/sim/scene.hpp"
#include "support/allocation_counter.hpp"
#include "support/data.hpp"
#include "support/invariants.hpp"

namespace {

template <class Scalar>
void check_identical(const mvp::GeneratorOutput<Scalar>& a, const mvp::GeneratorOutput<Scalar>& b) {
  CHECK(mvp::test::same_output(a, b));
  REQUIRE(a.virtual_points.size() == b.virtual_points.size());
  std::size_t differ = 0;  // same_output leaves these two fields out
  for (std::size_t i = 0; i < a.virtual_points.size(); ++i)
    differ += a.virtual_points[i].depth != b.virtual_points[i].depth ||
              a.virtual_points[i].pixel_distance != b.virtual_points[i].pixel_distance;
  CHECK(differ == 0);
  CHECK(a.detection_stats == b.detection_stats);
  CHECK(a.camera_stats == b.camera_stats);
  CHECK(a.totals == b.totals);
}

// Runs `gen` (built with `config`) with 1 thread and with 2, 3 and 8 threads, the threaded
// runs twice on one warm workspace, and checks each against the single-threaded output.
template <class Gen, class Camera>
void check_threads(mvp::GeneratorConfig config, const mvp::PointCloudView& cloud,
                   const std::vector<Camera>& cams, const std::vector<mvp::Detection>& dets,
                   auto make) {
  using Scalar = typename Gen::Scalar;
  config.threads = 1;
  const Gen serial_gen = make(config);
  typename Gen::Workspace ws;
  mvp::GeneratorOutput<Scalar> serial;
  serial_gen.generate(cloud, cams, dets, ws, serial, 3);
  REQUIRE(serial.virtual_points.size() > 0);
  for (const unsigned threads : {2u, 3u, 8u}) {
    CAPTURE(threads);
    config.threads = threads;
    const Gen gen = make(config);
    typename Gen::Workspace tws;
    mvp::GeneratorOutput<Scalar> out;
    for (int r = 0; r < 2; ++r) {
      gen.generate(cloud, cams, dets, tws, out, 3);
      check_identical(serial, out);
    }
    // The same workspace back on one thread after threaded sweeps.
    serial_gen.generate(cloud, cams, dets, tws, out, 3);
    check_identical(serial, out);
  }
}

template <class Model, class Camera>
void check_all_strategies(const mvp::PointCloudView& cloud, const std::vector<Camera>& cams,
                          const std::vector<mvp::Detection>& dets, int num_classes) {
  mvp::GeneratorConfig config;
  config.num_classes = num_classes;
  config.seed = 11;
  auto plain = [](auto tag) {
    using Gen = typename decltype(tag)::type;
    return [](mvp::GeneratorConfig c) { return Gen({}, {}, c); };
  };
  {
    using Gen = mvp::VirtualPointGenerator<Model, mvp::UniformSampler, mvp::NearestDepth>;
    check_threads<Gen>(config, cloud, cams, dets, plain(std::type_identity<Gen>{}));
  }
  {
    using Gen = mvp::VirtualPointGenerator<Model, mvp::UniformSampler, mvp::ForegroundNearest>;
    check_threads<Gen>(config, cloud, cams, dets, plain(std::type_identity<Gen>{}));
  }
  {
    using Gen = mvp::VirtualPointGenerator<Model, mvp::UniformSampler, mvp::ObjectNearest>;
    check_threads<Gen>(config, cloud, cams, dets, plain(std::type_identity<Gen>{}));
  }
  {
    using Gen = mvp::VirtualPointGenerator<Model, mvp::UniformSampler, mvp::KnnInverseDistance,
                                           mvp::FirstOwner>;
    check_threads<Gen>(config, cloud, cams, dets, plain(std::type_identity<Gen>{}));
  }
  {
    using Gen = mvp::ParityGenerator<Model>;
    check_threads<Gen>(config, cloud, cams, dets, [](mvp::GeneratorConfig c) {
      mvp::GeneratorConfig pc = mvp::parity_config(c.seed);
      pc.num_classes = c.num_classes;
      pc.threads = c.threads;
      return Gen(mvp::UniformSampler(50, true), mvp::NearestDepth{}, pc);
    });
  }
}

}  // namespace

TEST_CASE_TEMPLATE("threads give the single-threaded output on random synthetic scenes", Scalar,
                   float, double) {
  for (const std::uint64_t seed : {1u, 2u, 3u}) {
    CAPTURE(seed);
    mvp::sim::SceneConfig config;
    config.seed = seed;
    config.rig.image_size = {400, 225};  // smaller images, same fields of view
    const auto scene = mvp::sim::make_scene<Scalar>(config);
    REQUIRE(scene.cameras.size() == 6);
    REQUIRE(scene.detections.size() > 6);
    check_all_strategies<mvp::Pinhole<Scalar>>(scene.cloud(), scene.cameras, scene.detections,
                                               mvp::sim::num_classes);
  }
}

TEST_CASE("threads give the single-threaded output on every real frame") {
  for (const auto& dir : mvp::test::all_frames()) {
    CAPTURE(dir.string());
    const auto frame = mvp::tools::load_frame(dir);
    const auto dets = mvp::tools::load_derived_masks(frame, mvp::ClassList()).detections;
    REQUIRE(!dets.empty());
    const auto cams = mvp::tools::pinhole_cameras<float>(frame.calib);
    check_all_strategies<mvp::Pinholef>(frame.cloud.view(), cams, dets, 10);
  }
}

TEST_CASE("a warm threaded workspace allocates nothing") {
  const auto scene = mvp::sim::make_scene<float>(mvp::sim::SceneConfig{});
  mvp::GeneratorConfig config;
  config.threads = 2;
  const mvp::VirtualPointGenerator<mvp::Pinholef, mvp::UniformSampler, mvp::ObjectNearest> gen(
      {}, {}, config);
  mvp::GeneratorWorkspace<float> ws;
  mvp::GeneratorOutput<float> out;
  gen.generate(scene.cloud(), scene.cameras, scene.detections, ws, out);  // warm-up
  const std::size_t before = mvp::test::allocations();
  for (int r = 0; r < 5; ++r) gen.generate(scene.cloud(), scene.cameras, scene.detections, ws, out);
  CHECK(mvp::test::allocations() == before);
  CHECK(out.virtual_points.size() > 100);
}

TEST_CASE("HelperThreads runs each part once per job, and rethrows the lowest part's error") {
  for (const std::size_t helpers : {0u, 1u, 3u}) {
    CAPTURE(helpers);
    mvp::HelperThreads pool(helpers);
    CHECK(pool.threads() == helpers + 1);
    std::vector<std::atomic<int>> runs(helpers + 1);
    for (int job = 0; job < 200; ++job)
      pool.run([&](std::size_t t) { runs[t].fetch_add(1, std::memory_order_relaxed); });
    for (const auto& r : runs) CHECK(r.load() == 200);

    std::atomic<int> finished{0};
    auto failing = [&](std::size_t t) {
      if (t == helpers) throw std::runtime_error("part " + std::to_string(t));
      finished.fetch_add(1);
    };
    CHECK_THROWS_WITH(pool.run(failing), ("part " + std::to_string(helpers)).c_str());
    CHECK(finished.load() == static_cast<int>(helpers));  // the others ran to the end
    // The pool works on after an exception, and the barrier holds every part.
    mvp::PartBarrier barrier(helpers + 1);
    std::atomic<std::size_t> before{0}, after_min{1000};
    pool.run([&](std::size_t) {
      before.fetch_add(1);
      barrier.arrive_and_wait();
      std::size_t seen = before.load(), cur = after_min.load();
      while (seen < cur && !after_min.compare_exchange_weak(cur, seen)) {
      }
    });
    CHECK(after_min.load() == helpers + 1);  // nobody passed the barrier early
  }
}
