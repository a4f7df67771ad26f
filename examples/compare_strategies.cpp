// compare_strategies: benchmark comparisons of depth-completion strategies, written as a user
// would write them. Every depth strategy of mvp::DepthStrategies and both samplers of
// mvp::MaskSamplers are instantiated over float and double at compile time (one generator type
// per combination, no run-time switch) and run on the synthetic demo scene (mvp::sim: a
// ray-cast 32-beam lidar, six 1600x900 cameras, exact instance masks and exact depth), once
// with its exact masks and once with masks grown by 4 pixels, as a segmentation that bleeds over
// the outline gives. One table: per combination the error of the virtual points' camera depth
// against the scene's exact depth at their pixels (over all of them, and over those whose pixel
// shows the mask's own object: a grown mask's extra pixels show the background, behind the
// object that a virtual point should lie on), and the time per sweep (median of the repeats, one
// thread, warm workspace).
//
//   build/examples/compare_strategies [--repeats N] [--seed S] [--grow PX]
//
// Exit status 0 when every combination made virtual points; the tests run it with --repeats 1.
#include <mvp/mvp.hpp>
#include <mvp/sim/scene.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <string_view>
#include <type_traits>
#include <utility>
#include <vector>

namespace {

struct Options {
  int repeats = 9;  // timed sweeps per combination
  std::uint64_t seed = 0;
  int grow_px = 4;  // growth of the "grown" masks, pixels (Chebyshev)
};

struct Row {
  std::string_view strategy, sampler, scalar, masks;
  std::size_t points = 0;      // virtual points with a finite exact depth at their pixel
  double mae = 0, median = 0;  // |depth - exact depth|, metres
  double within_10cm = 0;      // share of points with |error| <= 0.1 m
  double object_mae = 0;       // the same MAE over the points whose pixel shows the mask's object
  double ms_per_sweep = 0;
};

// The cameras of the scene in the precision of the generator.
template <class Scalar>
std::vector<mvp::Camera<mvp::Pinhole<Scalar>>> cameras_in(const mvp::sim::Scene<float>& scene) {
  std::vector<mvp::Camera<mvp::Pinhole<Scalar>>> out;
  for (const auto& c : scene.cameras)
    out.emplace_back(c.model.template cast<Scalar>(), c.cam_from_lidar.template cast<Scalar>(),
                     c.size);
  return out;
}

template <class Scalar, class Sampler, class Strategy>
Row run(const mvp::sim::Scene<float>& scene, const std::vector<mvp::Detection>& detections,
        std::string_view masks, const Options& options) {
  // The tool's defaults for both policies: 50 samples per mask, no padding, no distance limit.
  const mvp::VirtualPointGenerator<mvp::Pinhole<Scalar>, Sampler, Strategy> generator(
      mvp::make_sampler<Sampler>({.count = 50, .pad = false}),
      mvp::make_depth_strategy<Strategy>({}), mvp::GeneratorConfig{.seed = options.seed});
  const auto cameras = cameras_in<Scalar>(scene);
  mvp::GeneratorWorkspace<Scalar> workspace;
  mvp::GeneratorOutput<Scalar> out;
  generator.generate(scene.cloud(), cameras, detections, workspace, out);  // warm-up

  std::vector<double> ms;
  for (int r = 0; r < options.repeats; ++r) {
    const auto t0 = std::chrono::steady_clock::now();
    generator.generate(scene.cloud(), cameras, detections, workspace, out);
    ms.push_back(
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
  }
  std::sort(ms.begin(), ms.end());

  std::vector<double> errors;
  double object_sum = 0;
  std::size_t object_points = 0;
  for (const auto& vp : out.virtual_points) {
    // The samplers pick pixel centres, where the scene's rendered images hold the exact depth
    // and the label (scene.depth_at and label_at cast the same rays).
    const auto& images = scene.images[std::size_t(vp.camera)];
    const int x = int(std::floor(vp.uv.x())), y = int(std::floor(vp.uv.y()));
    const float exact = images.depth(x, y);
    if (!std::isfinite(exact)) continue;
    const double e = std::abs(double(vp.depth) - double(exact));
    errors.push_back(e);
    // A grown mask's extra pixels show the background, where a virtual point at the object's
    // depth (what the detector wants) errs by the gap behind the object.
    if (images.labels(x, y) == scene.detection_truth[std::size_t(vp.detection)].object_id + 1)
      object_sum += e, ++object_points;
  }
  std::sort(errors.begin(), errors.end());
  Row row{Strategy::name, Sampler::name, std::is_same_v<Scalar, float> ? "float" : "double", masks};
  row.points = errors.size();
  if (!errors.empty()) {
    double sum = 0;
    for (double e : errors) sum += e;
    row.mae = sum / double(errors.size());
    row.median = errors[errors.size() / 2];
    row.within_10cm = double(std::upper_bound(errors.begin(), errors.end(), 0.1) - errors.begin()) /
                      double(errors.size());
  }
  row.object_mae = object_points ? object_sum / double(object_points) : 0;
  row.ms_per_sweep = ms.empty() ? 0 : ms[ms.size() / 2];
  return row;
}

Options parse(int argc, char** argv) {
  Options o;
  for (int i = 1; i < argc; ++i) {
    const std::string_view arg = argv[i];
    const bool has_value = i + 1 < argc;
    if (arg == "--repeats" && has_value) {
      o.repeats = std::atoi(argv[++i]);
    } else if (arg == "--seed" && has_value) {
      o.seed = std::strtoull(argv[++i], nullptr, 10);
    } else if (arg == "--grow" && has_value) {
      o.grow_px = std::atoi(argv[++i]);
    } else {
      std::fprintf(stderr, "usage: %s [--repeats N] [--seed S] [--grow PX]\n", argv[0]);
      std::exit(2);
    }
  }
  if (o.repeats < 1 || o.grow_px < 1) {
    std::fprintf(stderr, "--repeats and --grow must be >= 1\n");
    std::exit(2);
  }
  return o;
}

}  // namespace

int main(int argc, char** argv) {
  const Options options = parse(argc, argv);
  mvp::sim::SceneConfig config;
  config.seed = options.seed;
  const auto scene = mvp::sim::make_scene<float>(config);
  std::vector<mvp::Detection> grown = scene.detections;
  for (mvp::Detection& d : grown) d.mask = mvp::sim::dilate_mask(d.mask, options.grow_px);
  const std::string grown_name = "grown " + std::to_string(options.grow_px) + " px";
  struct MaskSet {
    const std::vector<mvp::Detection>* detections;
    std::string_view name;
  };
  const MaskSet mask_sets[] = {{&scene.detections, "exact"}, {&grown, grown_name}};

  // The whole product of the lists, each combination its own generator type.
  std::vector<Row> rows;
  mvp::for_each_type<mvp::DepthStrategies>([&]<class Strategy>() {
    mvp::for_each_type<mvp::MaskSamplers>([&]<class Sampler>() {
      for (const MaskSet& m : mask_sets) {
        rows.push_back(run<float, Sampler, Strategy>(scene, *m.detections, m.name, options));
        rows.push_back(run<double, Sampler, Strategy>(scene, *m.detections, m.name, options));
      }
    });
  });

  std::printf(
      "demo scene (seed %llu): %zu lidar points, %zu masks in 6 cameras; 50 samples per "
      "mask, %d timed sweeps each\n\n",
      static_cast<unsigned long long>(options.seed), scene.cloud().size(), scene.detections.size(),
      options.repeats);
  std::printf("%-20s %-10s %-6s %-12s %7s %9s %9s %8s %12s %9s\n", "strategy", "sampler", "scalar",
              "masks", "points", "MAE m", "median m", "<=10cm", "object MAE m", "ms/sweep");
  bool ok = true;
  for (const Row& r : rows) {
    std::printf("%-20.*s %-10.*s %-6.*s %-12.*s %7zu %9.4f %9.4f %7.1f%% %12.4f %9.3f\n",
                int(r.strategy.size()), r.strategy.data(), int(r.sampler.size()), r.sampler.data(),
                int(r.scalar.size()), r.scalar.data(), int(r.masks.size()), r.masks.data(),
                r.points, r.mae, r.median, 100 * r.within_10cm, r.object_mae, r.ms_per_sweep);
    ok = ok && r.points > 0;
  }
  return ok ? 0 : 1;
}
