// One library version's COCO RLE decoding, for scripts/bench-pooling-ab.sh with
// MVP_AB_VARIANT=coco_rle: compiled once per version with that version's include directory and
// its namespace renamed, both linked into one binary (see pooling_variant.cpp for why).
// The input is the nuScenes frame's 79 derived masks as column-major counts, written by
// bench/ab/coco_rle_masks.py into the file MVP_AB_RLE names (the script does this first).
//   decode: counts -> InstanceMask for all masks of the sweep, scratch reused;
//   decode_string: the same from pycocotools' compressed strings (decompress, then decode).
#include <benchmark/benchmark.h>

#include <cstdint>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "mvp/core/error.hpp"
#include "mvp/io/coco_rle.hpp"

#ifndef MVP_AB_TAG
#error "define MVP_AB_TAG, the version's name in the benchmark names"
#endif

namespace {

struct Masks {
  std::vector<mvp::io::CocoRle> rle;
  std::vector<std::string> strings;  // coco_rle_compress of each
};

const Masks& masks() {
  static const Masks m = [] {
    const char* path = std::getenv("MVP_AB_RLE");
    if (path == nullptr) throw mvp::Error("MVP_AB_RLE: not set (bench/ab/coco_rle_masks.py)");
    std::ifstream in(path);
    if (!in) throw mvp::Error(std::string("MVP_AB_RLE: cannot read '") + path + "'");
    Masks out;
    for (std::string line; std::getline(in, line);) {
      std::istringstream s(line);
      mvp::io::CocoRle r;
      std::size_t n = 0;
      s >> r.size.height >> r.size.width >> n;
      r.counts.resize(n);
      for (auto& c : r.counts) s >> c;
      if (!s) throw mvp::Error(std::string("MVP_AB_RLE: malformed line in '") + path + "'");
      out.strings.push_back(mvp::io::coco_rle_compress(r.counts, "bench"));
      out.rle.push_back(std::move(r));
    }
    if (out.rle.empty()) throw mvp::Error(std::string("MVP_AB_RLE: no masks in '") + path + "'");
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
