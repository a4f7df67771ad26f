// Batch projection of one nuScenes-like sweep (34,688 points) into 6 cameras of 1600x900, for
// every camera model of mvp::CameraModels and both precisions, through one templated body
// (BM_project_sweep/<model>/<scalar>). Items are point-camera
// projections (N points x 6 cameras per iteration).
//
// The sweep and the rig are the real nuScenes frame of data/ when it is present
// (MVP_DATA_DIR or the environment variable of that name), otherwise a deterministic synthetic
// HDL-32E-like sweep and a nuScenes-like rig; the label "real" / "synthetic" says which.
#include <benchmark/benchmark.h>

#include <Eigen/Geometry>

#include <array>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <numbers>
#include <random>
#include <span>
#include <string>
#include <vector>

#include "mvp/camera/camera.hpp"
#include "mvp/camera/models.hpp"
#include "mvp/camera/projection.hpp"
#include "mvp/camera/rigid.hpp"

#if __has_include(<nlohmann/json.hpp>)
#include "mvp/io/calib.hpp"
#include "mvp/io/lidar_bin.hpp"
#define MVP_BENCH_HAVE_IO 1
#endif

namespace {

// One camera of the rig, in double: intrinsics of a pinhole, pose and size.
struct RigCamera {
  double fx, fy, cx, cy;
  mvp::Rigid3d cam_from_lidar;
  mvp::ImageSize size;
};

struct Sweep {
  std::vector<float> xyzir;  // x y z intensity ring, interleaved (lidar frame, metres)
  std::size_t num_points = 0;
  std::vector<RigCamera> rig;
  std::string source;
};

// HDL-32E-like: 32 beams from -30.67 to +10.67 degrees, 1084 azimuth steps per revolution,
// returns from a ground plane 1.84 m below the sensor or a ring of walls 8..48 m away.
Sweep synthetic_sweep() {
  Sweep s;
  s.source = "synthetic";
  constexpr int beams = 32, steps = 1084;
  const double pi = std::numbers::pi, deg = pi / 180;
  std::mt19937 rng(7);
  std::normal_distribution<double> noise(0, 0.02);
  for (int b = 0; b < beams; ++b) {
    const double elev = (-30.67 + (41.34 * b) / (beams - 1)) * deg;
    for (int a = 0; a < steps; ++a) {
      const double az = 2 * pi * a / steps;
      const double wall = 8 + 40 * (0.5 + 0.5 * std::sin(3 * az) * std::cos(5 * az));
      const double ground = elev < 0 ? 1.84 / std::tan(-elev) : 1e9;
      const double horiz = std::min(wall, ground) + noise(rng);
      const double z = std::min(wall, ground) == ground ? -1.84 : horiz * std::tan(elev);
      s.xyzir.insert(s.xyzir.end(), {float(horiz * std::cos(az)), float(horiz * std::sin(az)),
                                     float(z), float((a * 7 + b * 13) % 256), float(b)});
    }
  }
  s.num_points = std::size_t(beams) * steps;
  // Six cameras looking along lidar yaw 90 (front, lidar y forward), 35, -20, -90, 160, 145
  // degrees, nuScenes' 1266 px focal length (65 degrees horizontal FOV), 1.5 m up.
  for (const double yaw : {90.0, 35.0, -20.0, -90.0, 160.0, 145.0}) {
    const double y = yaw * deg;
    const mvp::Vec3d forward(std::cos(y), std::sin(y), 0), right(std::sin(y), -std::cos(y), 0);
    mvp::Mat3d R;
    R.row(0) = right.transpose();
    R.row(1) = forward.cross(right).transpose();
    R.row(2) = forward.transpose();
    s.rig.push_back({1266.4,
                     1266.4,
                     816.3,
                     491.5,
                     mvp::Rigid3d(R, -(R * mvp::Vec3d(0.5 * std::cos(y), 0.5 * std::sin(y), 0.3))),
                     {1600, 900}});
  }
  return s;
}

Sweep load_sweep() {
#ifdef MVP_BENCH_HAVE_IO
  const char* env = std::getenv("MVP_DATA_DIR");
  const std::filesystem::path frame = std::filesystem::path(env ? env : MVP_DATA_DIR) / "nuscenes" /
                                      "ca9a282c9e77460f8360f564131a8af5";
  if (std::filesystem::exists(frame / "calib.json") &&
      std::filesystem::exists(frame / "lidar.bin")) {
    const auto calib = mvp::io::read_calib_json((frame / "calib.json").string());
    auto cloud = mvp::io::read_lidar_bin((frame / calib.lidar.file).string(),
                                         calib.lidar.num_fields, calib.lidar.num_points);
    Sweep s;
    s.source = "real";
    s.num_points = cloud.size();
    s.xyzir = std::move(cloud.data);
    for (const auto& c : calib.cameras)
      s.rig.push_back({c.K(0, 0), c.K(1, 1), c.K(0, 2), c.K(1, 2), c.cam_from_lidar, c.size});
    if (s.rig.size() == 6 && calib.lidar.num_fields == 5) return s;
  }
#endif
  return synthetic_sweep();
}

const Sweep& sweep() {
  static const Sweep s = load_sweep();
  return s;
}

// The distortion each listed model gets on the rig's intrinsics: none, mild radial-tangential
// (5 coefficients, a typical calibrated automotive lens), an equidistant fisheye with small k.
// Undefined for a model without an entry: a model added to the list needs one.
template <class Model>
struct BenchDistortion;
template <class S>
struct BenchDistortion<mvp::Pinhole<S>> {
  static constexpr std::array<double, 0> coeffs{};
};
template <class S>
struct BenchDistortion<mvp::OpenCvRadTan<S>> {
  static constexpr std::array<double, 5> coeffs{-0.12, 0.03, 0.0005, -0.0004, 0.002};
};
template <class S>
struct BenchDistortion<mvp::Fisheye<S>> {
  static constexpr std::array<double, 4> coeffs{-0.01, 0.004, -0.001, 0.0001};
};

// By the constructor that every listed model has (camera/camera_model.hpp).
template <class Model>
Model make_model(const RigCamera& c) {
  using S = typename Model::Scalar;
  std::vector<S> k;
  for (const double x : BenchDistortion<Model>::coeffs) k.push_back(S(x));
  return Model(S(c.fx), S(c.fy), S(c.cx), S(c.cy), std::span<const S>(k));
}

template <class Model, class Convention>
void BM_project_sweep(benchmark::State& state) {
  using S = typename Model::Scalar;
  const Sweep& s = sweep();
  std::vector<mvp::Camera<Model>> cams;
  for (const RigCamera& c : s.rig)
    cams.emplace_back(make_model<Model>(c), c.cam_from_lidar.cast<S>(), c.size);
  const auto view = mvp::PointCloudView::interleaved(s.xyzir.data(), s.num_points, 5);
  std::vector<mvp::ProjectionBuffer<S>> bufs(cams.size());
  for (auto& b : bufs) b.reserve(s.num_points);  // steady state: no allocation in the loop
  for (auto _ : state) {
    benchmark::DoNotOptimize(mvp::project_points<Convention>(view, cams, bufs));
    benchmark::ClobberMemory();
  }
  std::size_t kept = 0;
  for (const auto& b : bufs) kept += b.size();
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(s.num_points) *
                          static_cast<std::int64_t>(cams.size()));
  state.counters["points"] = double(s.num_points);
  state.counters["kept"] = double(kept);
  state.SetLabel(s.source);
}

// Baseline: the same work (pinhole, float, StandardPixels, same outputs) hand-written as one
// fused loop over P = K [R | t] (the README's P_img_from_lidar form) with no optional and no
// model abstraction: how much the generic path costs over the simplest direct code.
void BM_baseline_fused_pinhole_float(benchmark::State& state) {
  const Sweep& s = sweep();
  std::vector<Eigen::Matrix<float, 3, 4>> P;
  for (const RigCamera& c : s.rig) {
    mvp::Mat3d K;
    K << c.fx, 0, c.cx, 0, c.fy, c.cy, 0, 0, 1;
    P.push_back((K * c.cam_from_lidar.matrix().topRows<3>()).cast<float>());
  }
  std::vector<std::vector<mvp::ProjectedPoint<float>>> out(
      s.rig.size(), std::vector<mvp::ProjectedPoint<float>>(s.num_points));
  std::vector<std::size_t> counts(s.rig.size());
  const float* base = s.xyzir.data();
  for (auto _ : state) {
    for (std::size_t c = 0; c < P.size(); ++c) {
      // A local copy: the stores to dst could otherwise alias P's floats and force reloads.
      const Eigen::Matrix<float, 3, 4> m = P[c];
      const float w_img = float(s.rig[c].size.width), h_img = float(s.rig[c].size.height);
      mvp::ProjectedPoint<float>* dst = out[c].data();
      std::size_t count = 0;
      for (std::size_t i = 0; i < s.num_points; ++i) {
        const float x = base[5 * i], y = base[5 * i + 1], z = base[5 * i + 2];
        if (!((x * 0.f + y * 0.f + z * 0.f) == 0.f)) continue;
        const float w = m(2, 0) * x + m(2, 1) * y + m(2, 2) * z + m(2, 3);
        if (!(w > 0)) continue;  // behind the camera: most points of every camera
        const float inv_w = 1.f / w;
        const float u = (m(0, 0) * x + m(0, 1) * y + m(0, 2) * z + m(0, 3)) * inv_w;
        const float v = (m(1, 0) * x + m(1, 1) * y + m(1, 2) * z + m(1, 3)) * inv_w;
        dst[count] = {static_cast<mvp::PointIndex>(i), u, v, w};
        count += static_cast<std::size_t>((u >= 0) & (u < w_img) & (v >= 0) & (v < h_img));
      }
      counts[c] = count;
    }
    benchmark::DoNotOptimize(counts.data());
    benchmark::ClobberMemory();
  }
  std::size_t kept = 0;
  for (const std::size_t k : counts) kept += k;
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(s.num_points) *
                          static_cast<std::int64_t>(s.rig.size()));
  state.counters["points"] = double(s.num_points);
  state.counters["kept"] = double(kept);
  state.SetLabel(s.source);
}

// The floor of any projection: one read of the sweep's x, y, z (their bits XOR-ed, which the
// compiler may vectorize and reorder, unlike a float sum's dependency chain), no transform, no
// output. The sweep is warm in the cache, as in the generator's benchmark.
void BM_floor_read_sweep(benchmark::State& state) {
  const Sweep& s = sweep();
  std::vector<std::uint32_t> bits(s.xyzir.size());
  std::memcpy(bits.data(), s.xyzir.data(), bits.size() * sizeof(float));
  const std::uint32_t* base = bits.data();
  for (auto _ : state) {
    std::uint32_t acc = 0;
    for (std::size_t i = 0; i < s.num_points; ++i)
      acc ^= base[5 * i] ^ base[5 * i + 1] ^ base[5 * i + 2];
    benchmark::DoNotOptimize(acc);
  }
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(s.num_points) *
                          static_cast<std::int64_t>(s.rig.size()));
  state.SetBytesProcessed(state.iterations() *
                          static_cast<std::int64_t>(s.xyzir.size() * sizeof(float)));
  state.SetLabel(s.source);
}

}  // namespace

template <class S>
void register_models(const char* scalar) {
  mvp::for_each_type<mvp::CameraModels<S>>([&]<class M>() {
    benchmark::RegisterBenchmark(
        ("BM_project_sweep/" + std::string(M::name) + "/" + scalar).c_str(),
        BM_project_sweep<M, mvp::StandardPixels>);
  });
}

// The baseline, every listed model in both precisions (standard pixels), then pinhole float with
// the reference's pixel rule.
int main(int argc, char** argv) {
  benchmark::RegisterBenchmark("BM_floor_read_sweep", BM_floor_read_sweep);
  benchmark::RegisterBenchmark("BM_baseline_fused_pinhole_float", BM_baseline_fused_pinhole_float);
  register_models<float>("float");
  register_models<double>("double");
  benchmark::RegisterBenchmark("BM_project_sweep/pinhole/float/reference_pixels",
                               BM_project_sweep<mvp::Pinholef, mvp::ReferencePixels>);
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
