// One library version's COCO RLE decoding, for scripts/bench-pooling-ab.sh with
// MVP_AB_VARIANT=coco_rle: compiled once per version with that version's include directory and
// its namespace renamed, both linked into one binary (see pooling_variant.cpp for why).
// The input is the nuScenes frame's 78 derived masks as column-major counts
// (bench/ab/nuscenes_input.hpp).
//   decode: counts -> InstanceMask for all masks of the sweep, scratch reused;
//   decode_string: the same from pycocotools' compressed strings (decompress, then decode).
#include <benchmark/benchmark.h>

#include <cstdint>
#include <string>
#include <vector>

#include "mvp/io/coco_rle.hpp"
#include "nuscenes_input.hpp"

#ifndef MVP_AB_TAG
#error "define MVP_AB_TAG, the version's name in the benchmark names"
#endif

namespace {

// The masks, and their compressed strings (coco_rle_compress of each).
struct Masks {
  std::vector<mvp::io::CocoRle> rle;
  std::vector<std::string> strings;
};

const Masks& masks() {
  static const Masks m = [] {
    Masks out;
    for (const auto& mask : ab_input::masks()) {
      out.rle.push_back(mask.rle);
      out.strings.push_back(mvp::io::coco_rle_compress(mask.rle.counts, "bench"));
    }
    return out;
  }();
  return m;
}

void decode(benchmark::State& state) {
  const Masks& m = masks();
  mvp::io::CocoRleScratch scratch;
  std::int64_t pixels = 0;
  for (const auto& r : m.rle)
    pixels += static_cast<std::int64_t>(mvp::io::coco_rle_decode(r, "bench", scratch).num_pixels());
  for (auto _ : state)
    for (const auto& r : m.rle)
      benchmark::DoNotOptimize(mvp::io::coco_rle_decode(r, "bench", scratch));
  state.counters["pixels"] = static_cast<double>(pixels);
}

void decode_string(benchmark::State& state) {
  const Masks& m = masks();
  mvp::io::CocoRleScratch scratch;
  for (auto _ : state)
    for (std::size_t i = 0; i < m.rle.size(); ++i) {
      mvp::io::CocoRle r{m.rle[i].size, mvp::io::coco_rle_decompress(m.strings[i], "bench")};
      benchmark::DoNotOptimize(mvp::io::coco_rle_decode(r, "bench", scratch));
    }
}

const int registered = [] {
  const std::string tag = std::string("/") + MVP_AB_TAG;
  benchmark::RegisterBenchmark(("coco_rle/decode" + tag).c_str(), decode)
      ->Unit(benchmark::kMicrosecond);
  benchmark::RegisterBenchmark(("coco_rle/decode_string" + tag).c_str(), decode_string)
      ->Unit(benchmark::kMicrosecond);
  return 0;
}();

}  // namespace
