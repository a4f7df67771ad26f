// mvp eval-depth on frames whose answer is known by construction.
#include <doctest/doctest.h>

#include <Eigen/Geometry>
#include <array>
#include <cmath>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <vector>

#include "app/frame.hpp"
#include "app/image_io.hpp"
#include "mvp/completion/strategies.hpp"
#include "support/files.hpp"
#include "support/run_tool.hpp"

namespace fs = std::filesystem;

namespace {

// A one-camera frame: a 2 m x 1.5 m box face at `depth` metres straight ahead (fronto-parallel,
// or tilted about the vertical by `tilt` radians), densely covered by lidar points on that
// face only, its mask = exactly the face's pixels. Lidar frame x forward, y left, z up.
void write_plane_frame(const fs::path& dir, double depth, double tilt) {
  fs::create_directories(dir / "masks_derived");
  const int w = 320, h = 240;
  const double f = 300, cx = 160, cy = 120;
  // Points on the face: lidar x = depth + y * tan(tilt) (tilt turns the face about z).
  std::vector<float> cloud;
  for (double y = -1.0; y <= 1.0; y += 0.05)
    for (double z = -0.75; z <= 0.75; z += 0.05)
      cloud.insert(cloud.end(), {float(depth + y * std::tan(tilt)), float(y), float(z), 0.3f});
  {
    std::ofstream out(dir / "lidar.bin", std::ios::binary);
    out.write(reinterpret_cast<const char*>(cloud.data()), std::streamsize(cloud.size() * 4));
  }
  // The face's mask: pixels whose ray meets the face within its extent.
  mvp::tools::Image8 labels{w, h, 1, std::vector<std::uint8_t>(std::size_t(w * h), 0)};
  int pixels = 0;
  for (int v = 0; v < h; ++v)
    for (int u = 0; u < w; ++u) {
      // Camera ray (x right, y down, z forward) = lidar (-y, -z, x).
      const double dx = (u + 0.5 - cx) / f, dy = (v + 0.5 - cy) / f;
      // Lidar ray (1, -dx, -dy) * t meets x = depth + y tan(tilt): t = depth / (1 + dx tan).
      const double t = depth / (1 + dx * std::tan(tilt));
      const double y = -dx * t, z = -dy * t;
      if (std::abs(y) <= 0.98 && std::abs(z) <= 0.73) {
        labels.pixels[std::size_t(v * w + u)] = 1;
        ++pixels;
      }
    }
  mvp::tools::write_png(dir / "masks_derived" / "cam.png", labels);
  mvp::test::put(dir / "masks_derived" / "cam.txt",
                 "# mask_value box_id class visible_pixels ...\n1 0 car " + std::to_string(pixels) +
                     " 0 0 0 0 10 0\n");
  mvp::test::put(dir / "boxes.txt",
                 "# id class x y z l w h yaw\n0 car " + std::to_string(depth) + " 0 0 " +
                     std::to_string(0.2 + 2.2 * std::abs(std::tan(tilt))) + " 2.1 1.6 0\n");
  nlohmann::json calib = {
      {"dataset", "synthetic"},
      {"lidar", {{"file", "lidar.bin"}, {"num_fields", 4}, {"num_points", cloud.size() / 4}}},
      {"cameras",
       {{"cam",
         {{"file", "cam.png"},
          {"width", w},
          {"height", h},
          {"K", {{f, 0, cx}, {0, f, cy}, {0, 0, 1}}},
          {"T_cam_from_lidar", {{0, -1, 0, 0}, {0, 0, -1, 0}, {1, 0, 0, 0}, {0, 0, 0, 1}}}}}}}};
  mvp::test::put(dir / "calib.json", calib.dump(1));
}

nlohmann::json eval(const fs::path& frame, const fs::path& report) {
  const auto r = mvp::test::run_tool(
      {"eval-depth", "--frame", frame.string(), "--out", report.string(), "--seed", "3"});
  INFO(r.output);
  REQUIRE(r.status == 0);
  return nlohmann::json::parse(mvp::test::slurp(report));
}

}  // namespace

TEST_CASE("eval-depth: on a fronto-parallel plane every strategy is exact") {
  const mvp::test::TempDir tmp("eval_plane");
  write_plane_frame(tmp / "frame", 10, 0);
  const auto j = eval(tmp / "frame", tmp / "report.json");
  const auto& hp = j["hidden_points"];
  CHECK(hp["objects_selected"] == 1);
  const int n = 41 * 31;  // lidar points on the face; those near its rim project outside the mask
  const long in_view = hp["points_in_view"].get<long>();
  CHECK(in_view > n * 8 / 10);
  CHECK(in_view <= n);
  CHECK(hp["hidden_points"] == std::lround(0.8 * double(in_view)));
  REQUIRE(hp["strategies"].size() == mvp::DepthStrategies::size);  // the default set: all
  for (const auto& s : hp["strategies"]) {
    CAPTURE(s["strategy"].get<std::string>());
    CHECK(s["objects"] == 1);
    CHECK(s["chamfer_mean_m"].get<double>() < 1e-4);
    CHECK(s["depth_error"]["mae_m"].get<double>() < 1e-4);
    CHECK(s["virtual_points"].get<int>() > 900);
  }
  // Ordinary sampling: every virtual point lies on the face, inside the 0.2 m thick box.
  CHECK(j["box_distance"]["masks"] == 1);
  CHECK(j["box_distance"]["masks_with_object_points"] == 1);
  REQUIRE(j["box_distance"]["strategies"].size() == 6);
  for (const auto& s : j["box_distance"]["strategies"]) {
    CAPTURE(s["strategy"].get<std::string>());
    CHECK(s["masks"] == 1);
    CHECK(s["masks_with_virtual"] == 1);
    CHECK(s["recall"] == 1.0);
    CHECK(s["virtual_points"] == 50);
    CHECK(s["points_per_mask"] == 50.0);
    CHECK(s["samples"] == 50);
    CHECK(s["dropped_no_depth"] == 0);
    CHECK(s["mean_m"].get<double>() < 1e-6);
    CHECK(s["within_0_3m"] == 1.0);
    CHECK(s["beyond_1m"] == 0.0);
  }
}

TEST_CASE("eval-depth: the box distance is the distance to the nearest point of the box") {
  // A box turned by 30 degrees; the distance against a brute-force minimum over a dense grid of
  // the box's points (spacing 5 cm: the brute force is at most 5 cm * sqrt(3) / 2 too far).
  mvp::tools::Box3 box;
  box.x = 3;
  box.y = -1;
  box.z = 0.8;
  box.l = 4;
  box.w = 2;
  box.h = 1.6;
  box.yaw = 0.5236;
  const double c = std::cos(box.yaw), s = std::sin(box.yaw);
  const std::vector<std::array<double, 3>> queries = {
      {3, -1, 0.8}, {4.5, -0.5, 1.2}, {8, 1, 0.5}, {3, -1, 4}, {-2, -4, -1}, {3.1, 0.6, 0.8}};
  for (const auto& q : queries) {
    double brute = INFINITY;
    for (double lx = -2; lx <= 2 + 1e-9; lx += 0.05)
      for (double ly = -1; ly <= 1 + 1e-9; ly += 0.05)
        for (double lz = -0.8; lz <= 0.8 + 1e-9; lz += 0.05) {
          const double px = box.x + c * lx - s * ly, py = box.y + s * lx + c * ly, pz = box.z + lz;
          brute = std::min(brute, std::hypot(q[0] - px, q[1] - py, q[2] - pz));
        }
    const double d = box.distance(q[0], q[1], q[2]);
    CAPTURE(q[0]);
    CAPTURE(q[1]);
    CAPTURE(q[2]);
    CHECK(d <= brute + 1e-9);
    CHECK(d >= brute - 0.05);
    CHECK((d == 0) == box.contains(q[0], q[1], q[2]));
  }
  // Straight above the top face by 2 m: exactly 2.
  CHECK(box.distance(3, -1, 0.8 + 0.8 + 2) == doctest::Approx(2.0));
}

TEST_CASE("eval-depth: on a tilted plane nearest errs and bilinear stays exact") {
  const mvp::test::TempDir tmp("eval_tilt");
  write_plane_frame(tmp / "frame", 10, 0.6);
  const auto j = eval(tmp / "frame", tmp / "report.json");
  double nearest = -1, bilinear = -1;
  for (const auto& s : j["hidden_points"]["strategies"]) {
    if (s["strategy"] == "nearest") nearest = s["depth_error"]["mae_m"].get<double>();
    if (s["strategy"] == "bilinear") bilinear = s["depth_error"]["mae_m"].get<double>();
  }
  CHECK(nearest > 5e-3);
  CHECK(bilinear < 1e-3);
  CHECK(bilinear < nearest / 10);
}

TEST_CASE("eval-depth --demo --dilate grows the demo's masks, and rejects a bad width") {
  const mvp::test::TempDir tmp("eval_dilate");
  auto demo = [&](const std::string& dilate) {
    const fs::path report = tmp / ("report_" + dilate + ".json");
    const auto r = mvp::test::run_tool({"eval-depth", "--demo", "--dilate", dilate, "--strategies",
                                        "nearest", "--out", report.string()});
    INFO(r.output);
    REQUIRE(r.status == 0);
    return nlohmann::json::parse(mvp::test::slurp(report));
  };
  const auto exact = demo("0"), grown = demo("3");
  CHECK(exact["mask_dilation_px"] == 0);
  CHECK(grown["mask_dilation_px"] == 3);
  // Grown masks take in lidar points around the objects' silhouettes.
  CHECK(grown["hidden_points"]["points_in_view"].get<long>() >
        exact["hidden_points"]["points_in_view"].get<long>());

  const auto bad = mvp::test::run_tool({"eval-depth", "--demo", "--dilate", "100"});
  CHECK(bad.status != 0);
  CHECK(bad.output.find("--dilate: 100") != std::string::npos);
}

TEST_CASE("eval-depth --demo --erode and --shift change the masks; bad values are named") {
  const mvp::test::TempDir tmp("eval_erode");
  const fs::path report = tmp / "report.json";
  const auto r = mvp::test::run_tool({"eval-depth", "--demo", "--erode", "2", "--shift", "3,-1",
                                      "--strategies", "nearest,object", "--out", report.string()});
  INFO(r.output);
  REQUIRE(r.status == 0);
  const auto j = nlohmann::json::parse(mvp::test::slurp(report));
  CHECK(j["mask_erosion_px"] == 2);
  CHECK(j["mask_shift_px"] == nlohmann::json::array({3, -1}));
  const auto& bd = j["box_distance"];
  REQUIRE(bd["strategies"].size() == 2);
  // Each demo mask has its object's box: every mask is scored.
  CHECK(bd["masks"].get<int>() > 50);
  CHECK(bd["masks_with_object_points"] <= bd["masks"]);
  CHECK(bd["strategies"][0]["masks"] == bd["masks"]);
  CHECK(bd["strategies"][0]["recall"].get<double>() > 0.8);
  for (const char* bad : {"3", "3,x", "1,2,3", "70,0"}) {
    const auto b = mvp::test::run_tool({"eval-depth", "--demo", "--shift", bad});
    CHECK(b.status != 0);
    CHECK(b.output.find(std::string("--shift: '") + bad + "'") != std::string::npos);
  }
}
