// The Python module against the C++ library, in one process: this Google Benchmark embeds the
// interpreter (pybind11/embed.h), imports the built module (build/python) and times the same
// work through both, interleaved, so that the ratios do not depend on the machine's phase.
//
//   generate  the nuScenes frame of data/ (34,688 points, 6 cameras, its 78 derived masks)
//             given as COCO RLE (pycocotools' compressed counts): decoding the masks, then
//             virtual points with the defaults (foreground depth, 50 uniform samples per mask).
//             cpp_*: the C++ a user would write for it (io::coco_rle_decode, then
//             tools::run_pipeline, the code the module runs, with a warm workspace);
//             cpp_generate_rows_*: and the flat arrays the module returns
//             (generator/layout.hpp: virtual_rows, virtual_meta_rows, painted_rows).
//             py_*: mvp.Generator.generate(points, detections) from Python, the result dict
//             (arrays that own their buffers) dropped after each call.
//             *_masks: the masks decoded once beforehand (mvp.Detection objects in Python).
//   split     voxelize("split") of the pooling benchmark's 340k real + 30k virtual points
//             (bench/pooling_inputs.hpp, CenterPoint grid, half-open): cpp_split is
//             bench_pooling's Split<float> (warm outputs), cpp_split_fresh the same with new
//             outputs per call (what the module hands to numpy), py_split mvp.voxelize.
// Threads(2): two threads calling concurrently (Python: one Generator shared, the GIL
// released inside the calls); items/s counts sweeps (or clouds) over all threads.
#include <benchmark/benchmark.h>
#include <pybind11/embed.h>
#include <pybind11/numpy.h>

#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include "app/frame.hpp"
#include "app/pipeline.hpp"
#include "mvp/generator/layout.hpp"
#include "mvp/io/coco_rle.hpp"
#include "mvp/pooling/split.hpp"
#include "pooling_inputs.hpp"

namespace py = pybind11;

namespace {

struct Rle {
  int camera, class_id;
  float score;
  mvp::ImageSize size;
  std::string counts;
};

struct Inputs {
  mvp::tools::Frame frame;
  std::vector<mvp::tools::RigCamera> cameras;
  std::vector<mvp::Detection> detections;
  std::vector<Rle> rle;
  // Python objects (created and destroyed with the GIL).
  py::object generate, points, py_rle, py_masks, voxelize, real, virt;
};

Inputs* inputs = nullptr;

mvp::PointCloudView real_view() {
  const auto& in = pooling_bench::inputs();
  return mvp::PointCloudView::interleaved(in.real.data(), pooling_bench::num_real, 5);
}
mvp::PointCloudView virtual_view() {
  const auto& in = pooling_bench::inputs();
  return mvp::PointCloudView::interleaved(in.virt.data(), pooling_bench::num_virtual, 16);
}

// A numpy view of C++ floats (the capsule base keeps numpy from copying; it owns nothing).
py::array_t<float> view_of(const mvp::PointCloudView& v) {
  return py::array_t<float>({py::ssize_t(v.size()), py::ssize_t(v.num_fields())}, v.data(),
                            py::capsule(v.data(), [](void*) {}));
}

void setup() {
  const char* env = std::getenv("MVP_DATA_DIR");
  const auto dir = std::filesystem::path(env ? env : MVP_DATA_DIR) / "nuscenes" /
                   "ca9a282c9e77460f8360f564131a8af5";
  auto* in = new Inputs;
  in->frame = mvp::tools::load_frame(dir);
  in->cameras = mvp::tools::rig_cameras<float>(in->frame.calib);
  in->detections = mvp::tools::load_derived_masks(in->frame, mvp::ClassList()).detections;
  mvp::io::CocoRleScratch scratch;
  for (const mvp::Detection& d : in->detections) {
    const auto rle = mvp::io::coco_rle_encode(d.mask, scratch);
    in->rle.push_back(
        {d.camera, d.class_id, d.score, rle.size, mvp::io::coco_rle_compress(rle.counts, "bench")});
  }
  py::module_::import("sys").attr("path").attr("insert")(0, MVP_PYTHON_DIR);
  py::module_ mvp_py = py::module_::import("mvp");
  py::object frame = mvp_py.attr("load_frame")(dir.string());
  in->points = frame.attr("points");
  in->generate = mvp_py.attr("Generator")(frame.attr("cameras")).attr("generate");
  in->py_masks = frame.attr("detections");
  py::list rle;
  for (const Rle& r : in->rle) {
    py::dict mask, d;
    mask["size"] = py::make_tuple(r.size.height, r.size.width);
    mask["counts"] = py::bytes(r.counts);
    d["camera"] = r.camera;
    d["class_id"] = r.class_id;
    d["score"] = r.score;
    d["mask"] = mask;
    rle.append(d);
  }
  in->py_rle = rle;
  in->voxelize = mvp_py.attr("voxelize");
  in->real = view_of(real_view());
  in->virt = view_of(virtual_view());
  inputs = in;
}

void decode(std::vector<mvp::Detection>& out, mvp::io::CocoRleScratch& scratch) {
  out.resize(inputs->rle.size());
  for (std::size_t i = 0; i < out.size(); ++i) {
    const Rle& r = inputs->rle[i];
    out[i].camera = r.camera;
    out[i].class_id = r.class_id;
    out[i].score = r.score;
    out[i].mask = mvp::io::coco_rle_decode(
        {r.size, mvp::io::coco_rle_decompress(r.counts, "bench")}, "bench", scratch);
  }
}

void sweeps(benchmark::State& state) {
  state.SetItemsProcessed(std::int64_t(state.iterations()));
}

// rows: also lay out the arrays the module returns (generator/layout.hpp), into reused vectors.
void BM_cpp_generate(benchmark::State& state, bool from_rle, bool rows) {
  const mvp::tools::PipelineOptions options;  // the module's defaults
  mvp::tools::PipelineWorkspace ws;
  mvp::tools::PipelineResult result;
  mvp::io::CocoRleScratch scratch;
  std::vector<mvp::Detection> decoded;
  std::vector<float> virtual_rows, painted_rows;
  std::vector<std::int32_t> meta;
  const auto cloud = inputs->frame.cloud.view();
  for (auto _ : state) {
    if (from_rle) decode(decoded, scratch);
    mvp::tools::run_pipeline(options, cloud, inputs->cameras,
                             from_rle ? decoded : inputs->detections, nullptr, result, &ws);
    if (rows) {
      mvp::virtual_rows(result.out, virtual_rows);
      mvp::virtual_meta_rows(result.out, meta);
      mvp::painted_rows(result.out, cloud, cloud.num_fields(), painted_rows);
    }
    benchmark::DoNotOptimize(result.out.virtual_points.data());
    benchmark::DoNotOptimize(virtual_rows.data());
  }
  state.counters["virtual"] = double(result.out.virtual_points.size());
  sweeps(state);
}

void BM_py_generate(benchmark::State& state, bool from_rle) {
  const py::object& detections = from_rle ? inputs->py_rle : inputs->py_masks;
  std::size_t virtual_points = 0;
  for (auto _ : state) {
    const py::gil_scoped_acquire gil;
    const py::object out = inputs->generate(inputs->points, detections);
    virtual_points = py::len(out["virtual_points"]);
  }
  state.counters["virtual"] = double(virtual_points);
  sweeps(state);
}

void BM_cpp_split(benchmark::State& state, bool fresh) {
  const auto grid = mvp::VoxelGrid<float>::centerpoint_nuscenes(mvp::Boundary::half_open);
  const auto real = real_view(), virt = virtual_view();
  mvp::VoxelWorkspace ws;
  mvp::SplitVoxels<float> warm;
  for (auto _ : state) {
    if (fresh) {
      mvp::SplitVoxels<float> out;
      benchmark::DoNotOptimize(mvp::SplitPooling<float>{}.pool(grid, real, virt, out, ws));
    } else {
      benchmark::DoNotOptimize(mvp::SplitPooling<float>{}.pool(grid, real, virt, warm, ws));
    }
  }
  sweeps(state);
}

void BM_py_split(benchmark::State& state) {
  for (auto _ : state) {
    const py::gil_scoped_acquire gil;
    const py::object out =
        inputs->voxelize(inputs->real, py::make_tuple(0.075, 0.075, 0.2),
                         py::make_tuple(-54, -54, -5, 54, 54, 3), "split", inputs->virt);
    benchmark::DoNotOptimize(out.ptr());
  }
  sweeps(state);
}

// MVP_BENCH_ITERATIONS=N fixes every benchmark's iteration count (for callgrind, whose
// instruction counts per iteration are repeatable where timings on a shared machine are not).
void configure(benchmark::internal::Benchmark* b, int threads, benchmark::TimeUnit unit) {
  b->Threads(threads)->UseRealTime()->Unit(unit);
  if (const char* n = std::getenv("MVP_BENCH_ITERATIONS")) b->Iterations(std::atoll(n));
}

void register_all() {
  for (const bool rle : {true, false}) {
    const std::string suffix = rle ? "rle" : "masks";
    for (const int threads : {1, 2}) {
      configure(benchmark::RegisterBenchmark(("cpp_generate_" + suffix).c_str(), BM_cpp_generate,
                                             rle, false),
                threads, benchmark::kMicrosecond);
      configure(benchmark::RegisterBenchmark(("cpp_generate_rows_" + suffix).c_str(),
                                             BM_cpp_generate, rle, true),
                threads, benchmark::kMicrosecond);
      configure(
          benchmark::RegisterBenchmark(("py_generate_" + suffix).c_str(), BM_py_generate, rle),
          threads, benchmark::kMicrosecond);
    }
  }
  for (const int threads : {1, 2}) {
    configure(benchmark::RegisterBenchmark("cpp_split", BM_cpp_split, false), threads,
              benchmark::kMillisecond);
    configure(benchmark::RegisterBenchmark("cpp_split_fresh", BM_cpp_split, true), threads,
              benchmark::kMillisecond);
    configure(benchmark::RegisterBenchmark("py_split", BM_py_split), threads,
              benchmark::kMillisecond);
  }
}

}  // namespace

int main(int argc, char** argv) {
  py::scoped_interpreter interpreter;
  setup();
  pooling_bench::inputs();  // built once, outside the timing
  register_all();
  benchmark::Initialize(&argc, argv);
  {
    const py::gil_scoped_release release;  // the benchmark threads take it per call
    benchmark::RunSpecifiedBenchmarks();
  }
  benchmark::Shutdown();
  delete inputs;  // Python objects go while the interpreter lives
  return 0;
}
