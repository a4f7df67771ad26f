// Throwaway Google Benchmark for the pictures (not committed).
#include <benchmark/benchmark.h>
#include <zlib.h>
#include <cstring>
#include "draw.hpp"
#include "frame.hpp"
#include "image_io.hpp"
#include "pipeline.hpp"
using namespace mvp;
using namespace mvp::tools;

struct Fixture {
  Frame frame;
  ClassList classes;
  DetectionSet set;
  std::vector<Camera<Pinholef>> cams;
  PipelineResult res;
  explicit Fixture(const char* dir) : frame(load_frame(dir)) {
    set = load_derived_masks(frame, classes, 1.0f);
    cams = pinhole_cameras<float>(frame.calib);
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
  static Fixture f("/work/shared/data/nuscenes/ca9a282c9e77460f8360f564131a8af5");
  return f;
}

static void BM_CameraPicture_Image(benchmark::State& st) {
  const auto& f = nus();
  const auto in = f.in(true);
  for (auto _ : st) benchmark::DoNotOptimize(draw_camera_picture(in, 0));
}
static void BM_CameraPicture_Canvas(benchmark::State& st) {
  const auto& f = nus();
  const auto in = f.in(false);
  for (auto _ : st) benchmark::DoNotOptimize(draw_camera_picture(in, 0));
}
static void BM_ReadJpeg(benchmark::State& st) {
  const auto& f = nus();
  for (auto _ : st)
    benchmark::DoNotOptimize(read_image(f.frame.dir / f.frame.calib.cameras[0].file, 3));
}
static void BM_BevPicture(benchmark::State& st) {
  const auto& f = nus();
  const auto in = f.in(true);
  for (auto _ : st) benchmark::DoNotOptimize(draw_bev_picture(in));
}
static void BM_AllPictures_DrawOnly(benchmark::State& st) {
  const auto& f = nus();
  const auto in = f.in(true);
  for (auto _ : st) {
    for (std::size_t c = 0; c < f.cams.size(); ++c)
      benchmark::DoNotOptimize(draw_camera_picture(in, c));
    benchmark::DoNotOptimize(draw_bev_picture(in));
  }
}
static void BM_StagePictures(benchmark::State& st) {
  const auto& f = nus();
  const auto in = f.in(true);
  PictureOptions o;
  o.threads = int(st.range(0));
  std::filesystem::create_directories("/tmp/drawdev/bench_out");
  for (auto _ : st) {
    io::OutputTransaction tx;
    stage_pictures(tx, "/tmp/drawdev/bench_out", in, o);
    tx.commit();
  }
}
// Encoders of one finished 1600x900 picture.
static void BM_EncodePng_Stb(benchmark::State& st) {
  const auto& f = nus();
  const Image8 img = draw_camera_picture(f.in(true), 0);
  for (auto _ : st) {
    io::AtomicFile out("/tmp/drawdev/enc.png");
    write_png(out, img);
    out.discard();
  }
}
static std::string zlib_png(const Image8& img, int level) {
  const int w = img.width, h = img.height, ch = img.channels;
  const size_t row = size_t(w) * ch;
  std::string raw;
  raw.resize((row + 1) * h);
  for (int y = 0; y < h; ++y) {  // filter 'sub'
    char* d = &raw[(row + 1) * y];
    d[0] = 1;
    const uint8_t* s = &img.pixels[row * y];
    for (size_t i = 0; i < row; ++i) d[1 + i] = char(s[i] - (i >= size_t(ch) ? s[i - ch] : 0));
  }
  uLongf n = compressBound(raw.size());
  std::string z(n, '\0');
  compress2((Bytef*)z.data(), &n, (const Bytef*)raw.data(), raw.size(), level);
  z.resize(n);
  std::string out = "\x89PNG\r\n\x1a\n";
  auto be = [](std::string& s, uint32_t v) {
    for (int k = 3; k >= 0; --k) s += char((v >> (8 * k)) & 255);
  };
  auto chunk = [&](const char* type, const std::string& data) {
    be(out, uint32_t(data.size()));
    std::string td = std::string(type, 4) + data;
    out += td;
    be(out, uint32_t(crc32(0, (const Bytef*)td.data(), uInt(td.size()))));
  };
  std::string ihdr;
  be(ihdr, w);
  be(ihdr, h);
  ihdr += char(8);
  ihdr += char(2);
  ihdr += char(0);
  ihdr += char(0);
  ihdr += char(0);
  chunk("IHDR", ihdr);
  chunk("IDAT", z);
  chunk("IEND", "");
  return out;
}
static void BM_EncodePng_Zlib(benchmark::State& st) {
  const auto& f = nus();
  const Image8 img = draw_camera_picture(f.in(true), 0);
  size_t bytes = 0;
  for (auto _ : st) {
    auto s = zlib_png(img, int(st.range(0)));
    bytes = s.size();
    benchmark::DoNotOptimize(s);
  }
  st.counters["bytes"] = double(bytes);
  // sanity: decodes to the same pixels
  io::write_file("/tmp/drawdev/zlib.png", zlib_png(img, int(st.range(0))));
  if (read_image("/tmp/drawdev/zlib.png").pixels != img.pixels)
    st.SkipWithError("zlib PNG mismatch");
}
BENCHMARK(BM_ReadJpeg)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_CameraPicture_Canvas)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_CameraPicture_Image)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_BevPicture)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_AllPictures_DrawOnly)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_EncodePng_Stb)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_EncodePng_Zlib)->Arg(1)->Arg(6)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_StagePictures)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_MAIN();
