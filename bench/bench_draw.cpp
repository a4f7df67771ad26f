// The pictures of the mvp tool (tools/mvp/draw.cpp) on the nuScenes frame of data/
// (MVP_DATA_DIR or the environment variable of that name): reading a camera JPEG, drawing one
// camera picture with and without its image, the bird's-eye view, all seven pictures, PNG
// encoding of one finished 1600x900 picture, and stage_pictures + commit with 1 or 2 threads.
// The fixture (frame, derived masks, generator output with the tool's default strategy) is built
// once, outside the timing. Results: docs/BENCHMARKS.md.
#include <benchmark/benchmark.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <string>

#include "app/frame.hpp"
#include "app/image_io.hpp"
#include "app/pipeline.hpp"
#include "render/draw.hpp"

using namespace mvp;
using namespace mvp::tools;

namespace {

// A scratch directory for the written pictures, removed at exit.
struct Scratch {
  std::filesystem::path dir =
      std::filesystem::temp_directory_path() / ("mvp_bench_draw_" + std::to_string(::getpid()));
  Scratch() { std::filesystem::create_directories(dir); }
  ~Scratch() {
    std::error_code ec;
    std::filesystem::remove_all(dir, ec);
  }
};
const Scratch& scratch() {
  static const Scratch s;
  return s;
}

struct Fixture {
  Frame frame;
  ClassList classes;
  DetectionSet set;
  std::vector<RigCamera> cams;
  PipelineResult res;
  explicit Fixture(const std::filesystem::path& dir) : frame(load_frame(dir)) {
    set = load_derived_masks(frame, classes, 1.0f);
    cams = rig_cameras<float>(frame.calib);
    PipelineOptions po;
    run_pipeline(po, frame.cloud.view(), cams, set.detections, nullptr, res);
  }
  PictureInputs in(bool images = true) const {
    return {images ? frame.dir : std::filesystem::path(),
            frame.calib,
            frame.cloud.view(),
            cams,
            set.detections,
            classes,
            res.out,
            frame.boxes};
  }
};
const Fixture& nus() {
  const char* env = std::getenv("MVP_DATA_DIR");
  static const Fixture f(std::filesystem::path(env ? env : MVP_DATA_DIR) / "nuscenes" /
                         "ca9a282c9e77460f8360f564131a8af5");
  return f;
}

void BM_CameraPicture_Image(benchmark::State& st) {
  const auto& f = nus();
  const auto in = f.in(true);
  for (auto _ : st) benchmark::DoNotOptimize(draw_camera_picture(in, 0));
}
void BM_CameraPicture_Canvas(benchmark::State& st) {
  const auto& f = nus();
  const auto in = f.in(false);
  for (auto _ : st) benchmark::DoNotOptimize(draw_camera_picture(in, 0));
}
void BM_ReadJpeg(benchmark::State& st) {
  const auto& f = nus();
  for (auto _ : st)
    benchmark::DoNotOptimize(read_image(f.frame.dir / f.frame.calib.cameras[0].file, 3));
}
void BM_BevPicture(benchmark::State& st) {
  const auto& f = nus();
  const auto in = f.in(true);
  for (auto _ : st) benchmark::DoNotOptimize(draw_bev_picture(in));
}
void BM_AllPictures_DrawOnly(benchmark::State& st) {
  const auto& f = nus();
  const auto in = f.in(true);
  for (auto _ : st) {
    for (std::size_t c = 0; c < f.cams.size(); ++c)
      benchmark::DoNotOptimize(draw_camera_picture(in, c));
    benchmark::DoNotOptimize(draw_bev_picture(in));
  }
}
void BM_StagePictures(benchmark::State& st) {
  const auto& f = nus();
  const auto in = f.in(true);
  PictureOptions o;
  o.threads = int(st.range(0));
  for (auto _ : st) {
    io::OutputTransaction tx;
    stage_pictures(tx, scratch().dir, in, o);
    tx.commit();
  }
}
// PNG encoding (zlib) of one finished 1600x900 picture, through an atomic file.
void BM_EncodePng(benchmark::State& st) {
  const auto& f = nus();
  const Image8 img = draw_camera_picture(f.in(true), 0);
  for (auto _ : st) {
    io::AtomicFile out(scratch().dir / "encode.png");
    write_png(out, img);
    out.discard();
  }
}

}  // namespace

BENCHMARK(BM_ReadJpeg)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_CameraPicture_Canvas)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_CameraPicture_Image)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_BevPicture)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_AllPictures_DrawOnly)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_EncodePng)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_StagePictures)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_MAIN();
