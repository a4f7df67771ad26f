// Hostile input through the whole tool (issue 11, docs/RELIABILITY.md): each case gets one line
// of error naming the file or field, a non-zero exit, nothing written outside --out (no output
// set, no staging directory, no lock file, no picture anywhere else), and bounded memory (the
// tool runs under RLIMIT_AS, and its peak RSS is checked). Then the output set under SIGKILL at
// random instants and under concurrent runs, and the camera models of calib.json end to end.
#include <doctest/doctest.h>
#include <zlib.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <random>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "app/image_io.hpp"
#include "mvp/core/error.hpp"
#include "mvp/io/npy.hpp"
#include "support/data.hpp"
#include "support/files.hpp"
#include "support/processes.hpp"
#include "support/run_tool.hpp"

namespace fs = std::filesystem;
using mvp::test::files_in;
using mvp::test::TempDir;
using Json = nlohmann::ordered_json;

namespace {

constexpr long long kAddressSpace = 2LL << 30;  // RLIMIT_AS of the tool in these tests
// Its peak memory: AddressSanitizer's shadow memory and its 256 MB quarantine of freed blocks
// come on top under the sanitizer build. Before the fixes these cases took 3 to 9.5 GB.
constexpr long kMaxRssKb = (mvp::test::address_sanitizer ? 1500 : 600) * 1024;

// A writable copy of KITTI 000008 and a place for outputs, with helpers to run the tool on it.
struct Sandbox {
  TempDir tmp{"hostile"};
  fs::path frame = mvp::test::copy_frame(mvp::test::kitti_frame("000008"), tmp / "frame");
  fs::path outs = tmp / "outs";  // holds only what the tool writes
  fs::path out = outs / "out";

  Json calib() const { return Json::parse(mvp::test::slurp(frame / "calib.json")); }
  void set_calib(const Json& j) const { mvp::test::put(frame / "calib.json", j.dump(1)); }
  std::vector<std::string> generate(std::vector<std::string> extra = {}) const {
    std::vector<std::string> a{mvp::test::tool_path(), "generate", "--frame",
                               frame.string(),         "--out",    out.string()};
    a.insert(a.end(), extra.begin(), extra.end());
    return a;
  }

  // Runs argv and checks the refusal: exit != 0, one line containing `needle`, no output set,
  // nothing else written anywhere in the sandbox, bounded memory.
  void expect_refused(const std::vector<std::string>& argv, const std::string& needle) const {
    CAPTURE(needle);
    const auto before = tree();
    const auto r = mvp::test::run_child(argv, kAddressSpace);
    INFO(r.output);
    CHECK(r.signal == 0);
    CHECK(r.exit_code == 1);
    CHECK(r.output.find(needle) != std::string::npos);
    CHECK(std::count(r.output.begin(), r.output.end(), '\n') == 1);
    CHECK_FALSE(fs::exists(out));
    CHECK(tree() == before);
    CHECK(r.max_rss_kb < kMaxRssKb);
  }

  // Every path in the sandbox.
  std::vector<std::string> tree() const {
    std::vector<std::string> paths;
    for (const auto& e : fs::recursive_directory_iterator(tmp.path()))
      paths.push_back(e.path().string());
    std::sort(paths.begin(), paths.end());
    return paths;
  }
};

// A valid all-zero 8-bit grey PNG of w x h pixels, deflated row by row (the issue's bomb: 32000 x
// 32000 is about 1 MB and decodes to 1 GB).
void write_zero_png(const fs::path& path, std::uint32_t w, std::uint32_t h) {
  auto be32 = [](std::string& s, std::uint32_t v) {
    for (int k = 24; k >= 0; k -= 8) s.push_back(char((v >> k) & 0xff));
  };
  auto chunk = [&](std::string& png, const char* type, const std::string& data) {
    be32(png, std::uint32_t(data.size()));
    std::string body = std::string(type, 4) + data;
    png += body;
    be32(png,
         std::uint32_t(crc32(0, reinterpret_cast<const Bytef*>(body.data()), uInt(body.size()))));
  };
  std::string ihdr;
  be32(ihdr, w);
  be32(ihdr, h);
  ihdr += std::string{8, 0, 0, 0, 0};
  z_stream z{};
  REQUIRE(deflateInit(&z, 9) == Z_OK);
  std::vector<unsigned char> row(w + 1, 0), buf(1 << 16);
  std::string idat;
  for (std::uint32_t y = 0; y <= h; ++y) {
    z.next_in = row.data();
    z.avail_in = y < h ? uInt(row.size()) : 0;
    const int flush = y < h ? Z_NO_FLUSH : Z_FINISH;
    do {
      z.next_out = buf.data();
      z.avail_out = uInt(buf.size());
      deflate(&z, flush);
      idat.append(reinterpret_cast<char*>(buf.data()), buf.size() - z.avail_out);
    } while (z.avail_out == 0);
  }
  deflateEnd(&z);
  std::string png("\x89PNG\r\n\x1a\n", 8);
  chunk(png, "IHDR", ihdr);
  chunk(png, "IDAT", idat);
  chunk(png, "IEND", "");
  mvp::test::put(path, png);
}

std::string detections_json(const std::string& camera, long long h, long long w,
                            const std::string& counts) {
  return mvp::detail::concat(R"([{"camera": ")", camera,
                             R"(", "category": "car", "score": 0.9, "segmentation": {"size": [)", h,
                             ", ", w, R"(], "counts": )", counts, "}}]");
}

}  // namespace

TEST_CASE("camera names are validated on load: no path traversal through --draw or masks") {
  Sandbox s;
  for (const std::string& bad :
       std::vector<std::string>{std::string("../../escaped"), (s.tmp / "abs").string(),
                                std::string(""), std::string(".."), std::string("a/b"),
                                std::string(200, 'c'), std::string("nul\0x", 5)}) {
    CAPTURE(bad);
    Json j = s.calib();
    Json cams;
    cams[bad] = j["cameras"]["image_2"];
    j["cameras"] = cams;
    s.set_calib(j);
    s.expect_refused(s.generate({"--draw"}), "calib.json: cameras: camera name '");
  }
  // A detection's camera is checked the same way before it is looked up.
  Sandbox d;
  mvp::test::put(d.tmp / "d.json", detections_json("../../escaped", 375, 1242, "[465750]"));
  d.expect_refused(d.generate({"--draw", "--detections", (d.tmp / "d.json").string()}),
                   "d.json[0].camera: '../../escaped' is not a valid name");
  // File paths in calib.json stay inside the frame.
  Sandbox f;
  Json j = f.calib();
  j["cameras"]["image_2"]["file"] = "/dev/zero";
  f.set_calib(j);
  f.expect_refused(f.generate({"--draw"}), "cameras.image_2.file: '/dev/zero' is absolute");
  j["cameras"]["image_2"]["file"] = "../../etc/passwd";
  f.set_calib(j);
  f.expect_refused(f.generate(), "cameras.image_2.file: '../../etc/passwd' leaves the frame");
  j = f.calib();
  j["lidar"]["file"] = "../lidar.bin";
  f.set_calib(j);
  f.expect_refused(f.generate(), "lidar.file: '../lidar.bin' leaves the frame directory");
}

TEST_CASE("sizes are checked before decoding: the mask bomb and huge cameras") {
  Sandbox s;
  // The issue's bomb: 32000 x 32000 zeros. Refused from its header, in bounded memory.
  write_zero_png(s.frame / "masks_derived" / "image_2.png", 32000, 32000);
  CHECK(fs::file_size(s.frame / "masks_derived" / "image_2.png") < 2000000);
  const auto t0 = std::chrono::steady_clock::now();
  s.expect_refused(s.generate(),
                   "image_2.png: mask image is 32000x32000, camera image_2 is 1242x375");
  CHECK(std::chrono::steady_clock::now() - t0 < std::chrono::seconds(20));  // was 45 s

  // A camera of 32768 x 32768: refused on load, beyond the documented pixel limit.
  Sandbox c;
  Json j = c.calib();
  j["cameras"]["image_2"]["width"] = 32768;
  j["cameras"]["image_2"]["height"] = 32768;
  c.set_calib(j);
  c.expect_refused(c.generate({"--draw"}),
                   "calib.json: cameras.image_2: 32768x32768 = 1073741824 pixels exceed the limit "
                   "of 67108864");
}

TEST_CASE("--draw downscales a huge camera to the picture limit, in bounded memory") {
  Sandbox s;
  Json j = s.calib();
  auto& cam = j["cameras"]["image_2"];
  cam["width"] = 8192;  // 64 Mi pixels: the largest camera allowed
  cam["height"] = 8192;
  cam["file"] = "no_such_image.png";  // pictures fall back to a canvas
  s.set_calib(j);
  // One 100 x 50 mask at (4000, 4000), column-major: 4000 columns of zeros, then 100 columns
  // with 50 ones each, then zeros from (x = 4099, y = 4050) to the end.
  std::ostringstream counts;
  counts << "[" << 4000LL * 8192 + 4000;
  for (int c = 0; c < 100; ++c) counts << ", 50" << (c < 99 ? ", 8142" : "");
  counts << ", " << 8192LL * 8192 - (4099LL * 8192 + 4050) << "]";
  mvp::test::put(s.tmp / "d.json", detections_json("image_2", 8192, 8192, counts.str()));
  const auto r = mvp::test::run_child(
      s.generate({"--draw", "--detections", (s.tmp / "d.json").string()}), kAddressSpace);
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  CHECK(r.max_rss_kb < kMaxRssKb);
  const auto info = mvp::tools::read_image_info(s.out / "image_2.png");
  CHECK(info.width == 4096);  // sqrt(2^24 / 2^26) = 1/2
  CHECK(info.height == 4096);
}

TEST_CASE("only regular files are read, and every error names the file") {
  Sandbox s;
  // The camera image is /dev/zero through a link inside the frame.
  fs::remove(s.frame / "image_2.png");
  fs::create_symlink("/dev/zero", s.frame / "image_2.png");
  s.expect_refused(s.generate({"--draw"}),
                   "image_2.png: is a character device, not a regular file (image file)");
  // A directory where the camera image should be.
  fs::remove(s.frame / "image_2.png");
  fs::create_directory(s.frame / "image_2.png");
  s.expect_refused(s.generate({"--draw"}),
                   "image_2.png: is a directory, not a regular file (image file)");
  // --samples /dev/zero, --detections a directory, calib.json a FIFO-free directory.
  s.expect_refused(s.generate({"--samples", "/dev/zero"}),
                   "/dev/zero: is a character device, not a regular file (.npy file)");
  s.expect_refused(
      s.generate({"--detections", s.tmp.path().string()}),
      s.tmp.path().string() + ": is a directory, not a regular file (detections file)");
  fs::remove(s.frame / "lidar.bin");
  fs::create_symlink("/dev/zero", s.frame / "lidar.bin");
  s.expect_refused(s.generate(),
                   "lidar.bin: is a character device, not a regular file (lidar file)");
  fs::remove(s.frame / "calib.json");
  fs::create_directory(s.frame / "calib.json");
  s.expect_refused(s.generate(),
                   "calib.json: is a directory, not a regular file (calibration file)");
}

TEST_CASE("inputs that were accepted silently are errors now") {
  Sandbox s;
  SUBCASE("a duplicate camera key") {
    std::string text = mvp::test::slurp(s.frame / "calib.json");
    const auto at = text.find("\"image_2\"");
    REQUIRE(at != std::string::npos);
    const Json cam = s.calib()["cameras"]["image_2"];
    text.insert(at, mvp::detail::concat("\"image_2\": ", cam.dump(), ", "));
    mvp::test::put(s.frame / "calib.json", text);
    s.expect_refused(s.generate(), "calib.json: cameras: duplicate key 'image_2'");
  }
  SUBCASE("RLE size values beyond int (2^32 + 375 wrapped to 375)") {
    mvp::test::put(s.tmp / "d.json",
                   detections_json("image_2", (1LL << 32) + 375, 1242, "[465750]"));
    s.expect_refused(s.generate({"--detections", (s.tmp / "d.json").string()}),
                     "d.json[0].segmentation.size[0]: 4294967671 (need an integer in 0..2^31-1)");
    mvp::test::put(s.tmp / "d.json",
                   detections_json("image_2", 375, 1242, "[18446744073709551615]"));
    s.expect_refused(s.generate({"--detections", (s.tmp / "d.json").string()}),
                     "d.json[0].segmentation.counts[0]: 18446744073709551615 (need an integer)");
    mvp::test::put(s.tmp / "d.json", detections_json("image_2", 375, 1242, "[0, 0, 465750]"));
    CHECK(
        mvp::test::run_child(s.generate({"--detections", (s.tmp / "d.json").string()})).exit_code ==
        0);  // zero-length runs are valid
    fs::remove_all(s.out);
    // Duplicate keys inside a detection.
    mvp::test::put(s.tmp / "d.json",
                   R"([{"camera": "image_2", "camera": "image_2", "category": "car", "score": 1,
                        "segmentation": {"size": [375, 1242], "counts": [465750]}}])");
    s.expect_refused(s.generate({"--detections", (s.tmp / "d.json").string()}),
                     "d.json: [0]: duplicate key 'camera'");
  }
  SUBCASE("--samples pixels outside the image") {
    for (const auto& [u, v] :
         {std::pair<int, int>{2147483647, -2147483647 - 1}, {1242, 0}, {0, 375}, {-1, 10}}) {
      mvp::io::write_npy(s.tmp / "s.npy", {1, 3}, std::vector<std::int32_t>{0, u, v});
      s.expect_refused(s.generate({"--samples", (s.tmp / "s.npy").string()}),
                       mvp::detail::concat("s.npy: row 0: pixel (", u, ", ", v,
                                           ") is outside the image of detection 0 (1242x375)"));
    }
    mvp::io::write_npy(s.tmp / "s.npy", {1, 3}, std::vector<std::int32_t>{0, 1241, 374});
    CHECK(mvp::test::run_child(s.generate({"--samples", (s.tmp / "s.npy").string()})).exit_code ==
          0);
  }
  SUBCASE("eval-depth --strategies with no names, or a name twice") {
    const std::string tool = mvp::test::tool_path(), frame = s.frame.string();
    s.expect_refused({tool, "eval-depth", "--frame", frame, "--strategies", ","},
                     "--strategies: no strategy names in ','");
    s.expect_refused({tool, "eval-depth", "--frame", frame, "--strategies", "nearest,nearest"},
                     "--strategies: 'nearest' appears twice");
  }
  SUBCASE("calib.json camera models: unknown names and coefficient counts that do not fit") {
    Json j = s.calib();
    j["cameras"]["image_2"]["model"] = "kannala";
    s.set_calib(j);
    s.expect_refused(s.generate(),
                     "calib.json: cameras.image_2.model: 'kannala' is unknown (pinhole, opencv, "
                     "fisheye)");
    j["cameras"]["image_2"]["model"] = "opencv";
    j["cameras"]["image_2"]["distortion"] = {0.1, 0.01, 0.001};
    s.set_calib(j);
    s.expect_refused(s.generate({"--draw"}), "cameras.image_2 (model opencv): ");
    j["cameras"]["image_2"]["model"] = "fisheye";
    s.set_calib(j);
    s.expect_refused(s.generate(), "3 distortion coefficients (need exactly 4");
    j["cameras"]["image_2"]["model"] = "pinhole";
    s.set_calib(j);
    s.expect_refused(s.generate(), "cameras.image_2 (model pinhole): ");
    j["cameras"]["image_2"]["distortion"] = {0.1, "x"};
    s.set_calib(j);
    s.expect_refused(s.generate(), "cameras.image_2.distortion[1]: expected a number");
  }
}

TEST_CASE("opencv and fisheye cameras of calib.json work end to end, pictures included") {
  Sandbox s;
  const auto pinhole = mvp::test::run_child(s.generate({"--seed", "4"}));
  REQUIRE(pinhole.exit_code == 0);
  const auto v_pinhole = mvp::io::read_npy<float>(s.out / "virtual_points.npy");
  for (const auto& [model, coefficients] :
       {std::pair<std::string, std::vector<double>>{"opencv", {-0.05, 0.01, 0.0005, -0.0005, 0.0}},
        {"fisheye", {0.01, -0.002, 0.0, 0.0}}}) {
    CAPTURE(model);
    Json j = s.calib();
    j["cameras"]["image_2"]["model"] = model;
    j["cameras"]["image_2"]["distortion"] = coefficients;
    s.set_calib(j);
    const auto r = mvp::test::run_child(s.generate({"--seed", "4", "--draw"}));
    INFO(r.output);
    REQUIRE(r.exit_code == 0);
    const auto summary = Json::parse(mvp::test::slurp(s.out / "summary.json"));
    CHECK(summary["totals"]["virtual_points"].get<int>() > 0);
    CHECK(mvp::tools::read_image_info(s.out / "image_2.png").width == 1242);
    // The model changes where points project, so the points differ from the pinhole run.
    const auto v = mvp::io::read_npy<float>(s.out / "virtual_points.npy");
    CHECK(v.data != v_pinhole.data);
    j["cameras"]["image_2"].erase("model");
    j["cameras"]["image_2"].erase("distortion");
    s.set_calib(j);
  }
}

TEST_CASE("a run without --draw leaves no pictures of an earlier --draw run") {
  Sandbox s;
  REQUIRE(mvp::test::run_child(s.generate({"--draw"})).exit_code == 0);
  CHECK(fs::exists(s.out / "bev.png"));
  REQUIRE(mvp::test::run_child(s.generate()).exit_code == 0);
  CHECK(files_in(s.out) == std::vector<std::string>{".mvp-output-set", "painted_index.npy",
                                                    "painted_points.npy", "summary.json",
                                                    "virtual_meta.npy", "virtual_points.npy"});
  CHECK(files_in(s.outs) == std::vector<std::string>{"out"});
}

namespace {

// The files of an output set (manifest and the run's timings excluded: they differ between
// identical runs).
std::map<std::string, std::string> set_files(const fs::path& dir) {
  std::map<std::string, std::string> files;
  for (const auto& e : fs::directory_iterator(dir)) {
    const std::string name = e.path().filename().string();
    if (name == ".mvp-output-set") continue;
    std::string bytes = mvp::test::slurp(e.path());
    if (name == "summary.json") {
      Json j = Json::parse(bytes);
      j.erase("timings_s");
      bytes = j.dump();
    }
    files[name] = bytes;
  }
  return files;
}

}  // namespace

TEST_CASE("SIGKILL of the tool at random instants leaves the old set or the new one, whole") {
  Sandbox s;
  // References: an uninterrupted run with each seed.
  std::map<std::string, std::map<std::string, std::string>> reference;
  double run_s = 0;
  for (const std::string seed : {"1", "2"}) {
    const auto t0 = std::chrono::steady_clock::now();
    REQUIRE(mvp::test::run_child(s.generate({"--seed", seed, "--draw"})).exit_code == 0);
    run_s = std::max(run_s,
                     std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
    reference[seed] = set_files(s.out);
  }
  REQUIRE(reference["1"] != reference["2"]);
  std::mt19937 rng(11);
  int old_seen = 0, new_seen = 0;
  std::string current = "2";
  for (int i = 0; i < 12; ++i) {
    const std::string seed = current == "1" ? "2" : "1";
    mvp::test::Child child(s.generate({"--seed", seed, "--draw"}));
    const double delay = std::uniform_real_distribution<double>(0.0, 1.2 * run_s)(rng);
    std::this_thread::sleep_for(std::chrono::duration<double>(delay));
    child.kill();
    (void)child.wait();
    const auto files = set_files(s.out);
    const bool is_old = files == reference[current], is_new = files == reference[seed];
    CHECK_MESSAGE((is_old || is_new), "iteration " << i << ", killed after " << delay << " s");
    if (is_new) current = seed;
    old_seen += is_old;
    new_seen += is_new;
  }
  MESSAGE("killed runs: " << old_seen << " left the old set, " << new_seen << " the new one");
  // The next run cleans up after the killed ones: nothing but the set remains.
  REQUIRE(mvp::test::run_child(s.generate({"--seed", "1"})).exit_code == 0);
  CHECK(files_in(s.outs) == std::vector<std::string>{"out"});
}

TEST_CASE("concurrent runs into one --out: each succeeds or is refused, the set is one whole run") {
  Sandbox s;
  std::map<std::string, std::map<std::string, std::string>> reference;
  const std::vector<std::string> seeds{"1", "2", "3", "4"};
  for (const std::string& seed : seeds) {
    REQUIRE(mvp::test::run_child(s.generate({"--seed", seed})).exit_code == 0);
    reference[seed] = set_files(s.out);
  }
  // Racing into a fresh nested --out (the parents are created in the race) and over a set.
  for (const fs::path& out : {s.tmp / "race" / "a" / "b" / "out", s.out}) {
    std::vector<std::unique_ptr<mvp::test::Child>> children;
    for (const std::string& seed : seeds) {
      std::vector<std::string> argv = s.generate({"--seed", seed});
      argv[5] = out.string();
      children.push_back(std::make_unique<mvp::test::Child>(argv));
    }
    std::vector<std::string> succeeded;
    for (std::size_t i = 0; i < children.size(); ++i) {
      const auto r = children[i]->wait();
      INFO(r.output);
      if (r.exit_code == 0) {
        succeeded.push_back(seeds[i]);
      } else {
        CHECK(r.exit_code == 1);
        CHECK(r.output.find("another process is writing this output set") != std::string::npos);
      }
      CHECK(r.output.find("Success") == std::string::npos);
    }
    REQUIRE(!succeeded.empty());
    const auto files = set_files(out);
    CHECK(std::any_of(succeeded.begin(), succeeded.end(),
                      [&](const std::string& seed) { return files == reference[seed]; }));
    const auto beside = files_in(out.parent_path());
    CHECK_MESSAGE(
        beside == std::vector<std::string>{"out"},
        mvp::detail::concat(beside.size(), " entries: ", beside.front(), " ... ", beside.back()));
  }
}
