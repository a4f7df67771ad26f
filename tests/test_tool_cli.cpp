// The mvp tool end to end: outputs on real frames and the demo scene (read back by the C++ .npy
// reader and by numpy), agreement with the library called directly, and every error case.
#include <doctest/doctest.h>

#include <algorithm>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "app/frame.hpp"
#include "app/image_io.hpp"
#include "mvp/completion/object.hpp"
#include "mvp/generator/generator.hpp"
#include "mvp/generator/layout.hpp"
#include "mvp/generator/parity.hpp"
#include "mvp/io/npy.hpp"
#include "mvp/sampling/uniform.hpp"
#include "support/data.hpp"
#include "support/files.hpp"
#include "support/run_tool.hpp"

namespace fs = std::filesystem;
using mvp::test::copy_frame;
using mvp::test::files_in;
using mvp::test::run_tool;
using mvp::test::TempDir;

namespace {

// numpy's view of the outputs (tests/check_outputs.py); fails if numpy is missing.
void check_with_numpy(const fs::path& out, int k, std::size_t fields, std::size_t points,
                      std::size_t cameras) {
  REQUIRE_MESSAGE(std::system("/usr/bin/python3 -c 'import numpy' 2>/dev/null") == 0,
                  "numpy is missing: apt-get install -y python3-numpy (CI installs it)");
  std::string cmd("/usr/bin/python3 " MVP_TESTS_DIR "/check_outputs.py ");
  for (const std::string& a :
       {mvp::test::shell_quote(out.string()), std::to_string(k), std::to_string(fields),
        std::to_string(points), std::to_string(cameras)})
    cmd.append(a).append(" ");
  cmd.append("2>&1");
  CHECK_MESSAGE(std::system(cmd.c_str()) == 0, cmd);
}

}  // namespace

// With --threads 3 against the library on one thread: the same bits (GeneratorConfig::threads).
TEST_CASE("mvp generate on the nuScenes frame agrees with the library called directly") {
  const TempDir tmp("tool_nus");
  const fs::path out = tmp / "out";
  const auto r = run_tool({"generate", "--frame", mvp::test::nuscenes_frame().string(), "--out",
                           out.string(), "--seed", "5", "--threads", "3"});
  INFO(r.output);
  REQUIRE(r.status == 0);
  CHECK(files_in(out) == std::vector<std::string>{".mvp-output-set", "painted_index.npy",
                                                  "painted_points.npy", "summary.json",
                                                  "virtual_meta.npy", "virtual_points.npy"});
  CHECK(files_in(tmp.path()) == std::vector<std::string>{"out"});  // nothing beside it
  const auto v = mvp::io::read_npy<float>(out / "virtual_points.npy");
  const auto meta = mvp::io::read_npy<std::int32_t>(out / "virtual_meta.npy");
  const auto p = mvp::io::read_npy<float>(out / "painted_points.npy");
  const auto idx = mvp::io::read_npy<std::int64_t>(out / "painted_index.npy");
  REQUIRE(v.shape.size() == 2);
  CHECK(v.shape[1] == 14);
  CHECK(meta.shape == std::vector<std::size_t>{v.shape[0], 3});
  CHECK(p.shape == std::vector<std::size_t>{idx.shape[0], 5 + 11});  // all 5 nuScenes fields

  // The same run through the library.
  const auto frame = mvp::tools::load_frame(mvp::test::nuscenes_frame());
  const auto set = mvp::tools::load_derived_masks(frame, mvp::ClassList());
  const auto cams = mvp::tools::pinhole_cameras<float>(frame.calib);
  mvp::GeneratorConfig config;
  config.seed = 5;
  const mvp::VirtualPointGenerator<mvp::Pinholef, mvp::UniformSampler, mvp::ObjectNearest> gen(
      mvp::UniformSampler(50, false), mvp::ObjectNearest(), config);
  mvp::GeneratorWorkspace<float> ws;
  mvp::GeneratorOutput<float> lib;
  gen.generate(frame.cloud.view(), cams, set.detections, ws, lib);
  std::vector<float> rows;
  mvp::virtual_rows(lib, rows);
  CHECK(rows == v.data);
  REQUIRE(meta.data.size() == 3 * lib.virtual_points.size());
  for (std::size_t i = 0; i < lib.virtual_points.size(); ++i) {
    CHECK(meta.data[3 * i] == lib.virtual_points[i].camera);
    CHECK(meta.data[3 * i + 1] == lib.virtual_points[i].detection);
    CHECK(meta.data[3 * i + 2] == lib.virtual_points[i].source);
  }
  mvp::painted_rows(lib, frame.cloud.view(), 5, rows);
  CHECK(rows == p.data);
  CHECK(std::equal(idx.data.begin(), idx.data.end(), lib.painted_index.begin(),
                   lib.painted_index.end()));
  CHECK(!lib.virtual_points.empty());

  const auto summary = nlohmann::json::parse(mvp::test::slurp(out / "summary.json"));
  CHECK(summary["parameters"]["seed"] == 5);
  CHECK(summary["parameters"]["threads"] == 3);
  CHECK(summary["parameters"]["depth"] == "object");  // the default
  CHECK(summary["parameters"]["mask_border_px"].is_null());
  CHECK(summary["totals"]["frustum_hidden"] == lib.totals.frustum_hidden);
  CHECK(lib.totals.frustum_hidden > 0);
  CHECK(summary["totals"]["virtual_points"] == lib.virtual_points.size());
  CHECK(summary["cameras"].size() == 6);
  CHECK(summary["cameras"][0]["name"] == "CAM_FRONT");
  CHECK(summary["cameras"][0]["in_image"] == 3067);  // the README's verified count
  CHECK(summary["detections"].size() == set.detections.size());
  CHECK(summary["skipped_detections"]["unknown_class"] == 1);  // the "ignore" box
  for (const char* t : {"load", "generate", "write"}) CHECK(summary["timings_s"][t] >= 0);
  check_with_numpy(out, 10, 5, frame.cloud.size(), 6);
}

TEST_CASE("mvp generate --parity on KITTI writes the reference's 14/15 columns") {
  const TempDir tmp("tool_kitti");
  const fs::path out = tmp / "out";
  const auto r = run_tool({"generate", "--frame", mvp::test::kitti_frame("000008").string(),
                           "--out", out.string(), "--parity", "--draw"});
  INFO(r.output);
  REQUIRE(r.status == 0);
  const auto v = mvp::io::read_npy<float>(out / "virtual_points.npy");
  const auto p = mvp::io::read_npy<float>(out / "painted_points.npy");
  CHECK(v.shape[1] == 14);
  CHECK(p.shape[1] == 15);
  const auto summary = nlohmann::json::parse(mvp::test::slurp(out / "summary.json"));
  std::size_t with_points = 0;
  for (const auto& d : summary["detections"]) with_points += d["frustum_points"].get<int>() > 0;
  CHECK(with_points == 6);  // six cars, each with lidar points in its mask
  CHECK(v.shape[0] == 50 * with_points);
  CHECK(summary["parameters"]["pixel_convention"] == "reference");
  CHECK(summary["parameters"]["frustum"] == "first_owner");
  CHECK(fs::exists(out / "image_2.png"));
  CHECK(fs::exists(out / "bev.png"));
  const auto img = mvp::tools::read_image(out / "image_2.png");
  CHECK(img.width == 1242);
  CHECK(img.height == 375);
  check_with_numpy(out, 10, 4, 17238, 1);
}

TEST_CASE("mvp demo writes outputs and pictures") {
  const TempDir tmp("tool_demo");
  const fs::path out = tmp / "demo";
  const auto r = run_tool({"demo", "--out", out.string()});
  INFO(r.output);
  REQUIRE(r.status == 0);
  const auto names = files_in(out);
  for (const char* f :
       {"virtual_points.npy", "virtual_meta.npy", "painted_points.npy", "painted_index.npy",
        "summary.json", "bev.png", "CAM_FRONT.png", "CAM_BACK.png"})
    CHECK_MESSAGE(std::find(names.begin(), names.end(), f) != names.end(), f);
  const auto summary = nlohmann::json::parse(mvp::test::slurp(out / "summary.json"));
  CHECK(summary["totals"]["virtual_points"].get<int>() > 2000);
  // The default strategy (object) on exact masks: measured MAE 0.05 m (foreground: 0.25 m).
  CHECK(summary["exact_depth_error"]["mae_m"].get<double>() < 0.15);
  check_with_numpy(out, 10, 5, summary["totals"]["input_points"].get<std::size_t>(), 6);
}

TEST_CASE("--samples places the virtual points at the given pixels") {
  const TempDir tmp("tool_samples");
  // Three samples of detection 0 (the first car of KITTI 000008) at its mask's box centre.
  const auto frame = mvp::tools::load_frame(mvp::test::kitti_frame("000008"));
  const auto set = mvp::tools::load_derived_masks(frame, mvp::ClassList());
  const auto box = set.detections[0].mask.box();
  const int u = (box.x0 + box.x1) / 2, v = (box.y0 + box.y1) / 2;
  const std::vector<std::int32_t> rows{0, u, v, 0, u + 1, v, 0, u, v + 2};
  mvp::io::write_npy(tmp / "samples.npy", {3, 3}, rows);
  const auto r =
      run_tool({"generate", "--frame", frame.dir.string(), "--out", (tmp / "out").string(),
                "--samples", (tmp / "samples.npy").string(), "--depth", "bilinear"});
  INFO(r.output);
  REQUIRE(r.status == 0);
  const auto v3 = mvp::io::read_npy<float>(tmp / "out" / "virtual_points.npy");
  REQUIRE(v3.shape[0] == 3);
  const auto cams = mvp::tools::rig_cameras<float>(frame.calib);
  for (std::size_t i = 0; i < 3; ++i) {
    const mvp::Vec3f p(v3.data[14 * i], v3.data[14 * i + 1], v3.data[14 * i + 2]);
    const auto uv = cams[0].model.project(cams[0].cam_from_lidar * p);
    REQUIRE(uv);
    CHECK(std::abs(uv->x() - (float(rows[3 * i + 1]) + 0.5f)) < 1e-2f);  // pixel centre
    CHECK(std::abs(uv->y() - (float(rows[3 * i + 2]) + 0.5f)) < 1e-2f);
  }
}

TEST_CASE("--mask-border reaches the object strategy and is recorded; bad values are named") {
  const TempDir tmp("tool_border");
  // On the demo's exact masks a border of 0 keeps the thin masks that the default band drops.
  auto demo = [&](const std::vector<std::string>& extra) {
    const fs::path out = tmp / ("demo" + std::to_string(extra.size()));
    std::vector<std::string> args{"demo", "--out", out.string()};
    args.insert(args.end(), extra.begin(), extra.end());
    const auto r = run_tool(args);
    INFO(r.output);
    REQUIRE(r.status == 0);
    return nlohmann::json::parse(mvp::test::slurp(out / "summary.json"));
  };
  const auto def = demo({}), zero = demo({"--mask-border", "0"});
  CHECK(def["parameters"]["depth"] == "object");
  CHECK(def["parameters"]["mask_border_px"].is_null());
  CHECK(zero["parameters"]["mask_border_px"] == 0);
  CHECK(zero["totals"]["empty_frustums"].get<int>() < def["totals"]["empty_frustums"].get<int>());
  CHECK(zero["totals"]["virtual_points"].get<int>() > def["totals"]["virtual_points"].get<int>());
  const auto bad = run_tool({"generate", "--frame", mvp::test::nuscenes_frame().string(), "--out",
                             (tmp / "bad").string(), "--mask-border", "-1"});
  CHECK(bad.status != 0);
  CHECK(bad.output.find("--mask-border: -1") != std::string::npos);
  CHECK(!fs::exists(tmp / "bad"));
  const auto gen = run_tool({"generate", "--frame", mvp::test::kitti_frame("000008").string(),
                             "--out", (tmp / "gen").string(), "--mask-border", "2"});
  INFO(gen.output);
  REQUIRE(gen.status == 0);
  const auto summary = nlohmann::json::parse(mvp::test::slurp(tmp / "gen" / "summary.json"));
  CHECK(summary["parameters"]["mask_border_px"] == 2);
}

TEST_CASE("errors: one line naming the file and field, non-zero exit, no partial output") {
  const TempDir tmp("tool_errors");
  const fs::path frame = copy_frame(mvp::test::kitti_frame("000008"), tmp / "frame");
  const fs::path out = tmp / "outs" / "out";  // outs/ holds nothing else
  auto expect_error = [&](std::vector<std::string> args, const std::string& needle) {
    CAPTURE(needle);
    const auto r = run_tool(args);
    INFO(r.output);
    CHECK(r.status != 0);
    CHECK(r.output.find(needle) != std::string::npos);
    CHECK(std::count(r.output.begin(), r.output.end(), '\n') == 1);  // one line
    CHECK(files_in(out).empty());  // nothing written, not even temporaries
    // Nor beside it (staging directory, lock file, a parent it created).
    CHECK(files_in(out.parent_path()) ==
          (fs::exists(out) ? std::vector<std::string>{"out"} : std::vector<std::string>{}));
  };
  const std::vector<std::string> base{"generate", "--frame", frame.string(), "--out", out.string()};
  auto with = [&](std::vector<std::string> extra) {
    std::vector<std::string> a = base;
    a.insert(a.end(), extra.begin(), extra.end());
    return a;
  };

  SUBCASE("missing frame directory") {
    expect_error({"generate", "--frame", (tmp / "nope").string(), "--out", out.string()},
                 (tmp / "nope").string() + ": not a frame directory");
    CHECK(!fs::exists(out));
  }
  SUBCASE("missing lidar file") {
    fs::remove(frame / "lidar.bin");
    expect_error(base, "lidar.bin: cannot open lidar file");
  }
  SUBCASE("truncated lidar.bin") {
    fs::resize_file(frame / "lidar.bin", fs::file_size(frame / "lidar.bin") - 3);
    expect_error(base, "lidar.bin: size 275805 bytes is not a multiple of 16");
  }
  SUBCASE("lidar.bin with fewer points than calib.json says") {
    fs::resize_file(frame / "lidar.bin", fs::file_size(frame / "lidar.bin") - 16);
    expect_error(base, "holds 17237 points but num_points = 17238");
  }
  SUBCASE("malformed calib.json") {
    mvp::test::put(frame / "calib.json", "{\"lidar\": ");
    expect_error(base, "calib.json: malformed JSON");
  }
  SUBCASE("calib.json with a bad field") {
    auto j = nlohmann::json::parse(mvp::test::slurp(frame / "calib.json"));
    j["cameras"]["image_2"]["K"] = {{1, 0, 0}, {0, 1, 0}};
    mvp::test::put(frame / "calib.json", j.dump());
    expect_error(base, "calib.json: cameras.image_2.K: expected a 3x3 nested list");
  }
  SUBCASE("non-rigid T_cam_from_lidar") {
    auto j = nlohmann::json::parse(mvp::test::slurp(frame / "calib.json"));
    j["cameras"]["image_2"]["T_cam_from_lidar"][0][0] = 2.0;
    mvp::test::put(frame / "calib.json", j.dump());
    expect_error(base, "cameras.image_2.T_cam_from_lidar: rotation is not orthonormal");
  }
  SUBCASE("mask PNG of the wrong size") {
    mvp::tools::Image8 small{10, 10, 1, std::vector<std::uint8_t>(100, 0)};
    mvp::tools::write_png(frame / "masks_derived" / "image_2.png", small);
    expect_error(base, "image_2.png: mask image is 10x10, camera image_2 is 1242x375");
  }
  SUBCASE("mask table that disagrees with the PNG") {
    mvp::test::put(frame / "masks_derived" / "image_2.txt", "1 0 Car 12 0 0 1 1 5.0 3\n");
    expect_error(base, "image_2.txt:1: visible_pixels = 12 but image_2.png has");
  }
  SUBCASE("unknown strategy, sampler, bad numbers") {
    expect_error(with({"--depth", "magic"}), "--depth: unknown strategy 'magic'");
    expect_error(with({"--sampler", "poisson"}), "--sampler: unknown sampler 'poisson'");
    expect_error(with({"--points-per-mask", "0"}), "--points-per-mask: 0 outside [1, 1000000]");
    expect_error(with({"--seed", "-3"}), "--seed: '-3' is not a non-negative 64-bit integer");
    expect_error(with({"--parity", "--depth", "bilinear"}), "--parity reproduces the reference");
    expect_error(with({"--bogus"}), "unknown option --bogus");
    expect_error(with({"--classes", "car,car"}), "class name 'car' appears twice");
  }
  SUBCASE("bad detections JSON") {
    mvp::test::put(tmp / "d.json", "[{\"camera\": \"image_2\"");
    expect_error(with({"--detections", (tmp / "d.json").string()}), "d.json: malformed JSON");
    mvp::test::put(tmp / "d.json",
                   R"([{"camera": "image_2", "category_id": 12, "score": 0.9,
                        "segmentation": {"size": [375, 1242], "counts": [0, 465750]}}])");
    expect_error(with({"--detections", (tmp / "d.json").string()}),
                 "d.json[0].category_id: 12 outside the class list [0, 10)");
    mvp::test::put(tmp / "d.json",
                   R"([{"camera": "image_2", "category": "car", "score": 0.9,
                        "segmentation": {"size": [375, 1242], "counts": [5, 7]}}])");
    expect_error(with({"--detections", (tmp / "d.json").string()}),
                 "d.json[0].segmentation: counts sum to 12");
    mvp::test::put(tmp / "d.json",
                   R"([{"camera": "image_3", "category": "car", "score": 0.9,
                        "segmentation": {"size": [375, 1242], "counts": [465750]}}])");
    expect_error(with({"--detections", (tmp / "d.json").string()}),
                 "d.json[0].camera: unknown camera 'image_3'");
    mvp::test::put(tmp / "d.json",
                   R"([{"camera": "image_2", "category": "car", "score": 0.9,
                        "segmentation": {"size": [370, 1242], "counts": [459540]}}])");
    expect_error(with({"--detections", (tmp / "d.json").string()}),
                 "d.json[0].segmentation: size = [370, 1242]");
  }
  SUBCASE("bad samples file") {
    mvp::io::write_npy(tmp / "s.npy", {2, 2}, std::vector<std::int32_t>{0, 1, 2, 3});
    expect_error(with({"--samples", (tmp / "s.npy").string()}), "s.npy: shape 2x2");
    mvp::io::write_npy(tmp / "s.npy", {1, 3}, std::vector<std::int32_t>{99, 1, 2});
    expect_error(with({"--samples", (tmp / "s.npy").string()}),
                 "s.npy: GivenSamples: row 0: detection index 99");
  }
  SUBCASE("an existing output directory is left as it was") {
    fs::create_directories(out);
    mvp::test::put(out / "keep.txt", "x");
    const auto r = run_tool(with({"--depth", "magic"}));
    CHECK(r.status != 0);
    CHECK(files_in(out) == std::vector<std::string>{"keep.txt"});
    // ... and a directory of other files is never replaced, even by a run that would succeed.
    const auto r2 = run_tool(base);
    CHECK(r2.status != 0);
    CHECK(r2.output.find("out: is a non-empty directory that is not an mvp output set") !=
          std::string::npos);
    CHECK(files_in(out) == std::vector<std::string>{"keep.txt"});
    CHECK(files_in(out.parent_path()) == std::vector<std::string>{"out"});
  }
}

TEST_CASE("unknown classes are skipped and counted, not errors") {
  const TempDir tmp("tool_classes");
  // KITTI 000002 holds a Misc box (not in the nuScenes list) and a Car.
  const auto r = run_tool({"generate", "--frame", mvp::test::kitti_frame("000002").string(),
                           "--out", (tmp / "out").string()});
  INFO(r.output);
  REQUIRE(r.status == 0);
  const auto summary = nlohmann::json::parse(mvp::test::slurp(tmp / "out" / "summary.json"));
  CHECK(summary["skipped_detections"]["unknown_class"] == 1);
  CHECK(summary["skipped_detections"]["unknown_class_names"] == nlohmann::json::array({"Misc"}));
  CHECK(summary["detections"].size() == 1);
  // A class list without "car" skips the car as well.
  const auto r2 = run_tool({"generate", "--frame", mvp::test::kitti_frame("000002").string(),
                            "--out", (tmp / "out2").string(), "--classes", "truck,pedestrian"});
  REQUIRE(r2.status == 0);
  const auto s2 = nlohmann::json::parse(mvp::test::slurp(tmp / "out2" / "summary.json"));
  CHECK(s2["skipped_detections"]["unknown_class"] == 2);
  CHECK(s2["detections"].size() == 0);
  const auto v = mvp::io::read_npy<float>(tmp / "out2" / "virtual_points.npy");
  CHECK(v.shape == std::vector<std::size_t>{0, 2 + 3 + 1});
}
