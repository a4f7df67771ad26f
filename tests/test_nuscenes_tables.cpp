// The nuScenes readers (io/json_records.hpp, io/nuscenes_tables.hpp, io/nuscenes_sweeps.hpp,
// camera/quaternion.hpp) on small tables written here by hand: values and transforms against
// independently built ones, the scene and modality filters, the reference's sweep and camera
// rules on a timeline whose answers are worked out by hand, and an error naming the file,
// record and field for each kind of broken table.
#include <doctest/doctest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "mvp/camera/quaternion.hpp"
#include "mvp/io/json_records.hpp"
#include "mvp/io/nuscenes_sweeps.hpp"
#include "mvp/io/nuscenes_tables.hpp"
#include "support/files.hpp"

namespace fs = std::filesystem;
namespace nu = mvp::io::nuscenes;
using nlohmann::json;

namespace {

using mvp::test::error_message;
using mvp::test::TempDir;

// Token number n as 32 hex digits.
std::string tok(int n) {
  char buf[33];
  std::snprintf(buf, sizeof buf, "%032x", n);
  return buf;
}

json quat(const Eigen::Quaterniond& q) {
  return {q.w(), q.x(), q.y(), q.z()};
}

// A small dataset: sensors LIDAR_TOP, CAM_FRONT, CAM_BACK, RADAR_FRONT; two scenes.
// Scene A (token 100): samples 200 (t = 1.0 s) and 201 (t = 1.5 s). Lidar at 20 Hz from
// t = 0.60 s: records 1000 + k at 0.60 + 0.05 k, key frames k = 8 (t = 1.0, sample 200) and
// k = 18 (t = 1.5, sample 201). CAM_FRONT at 12 Hz from 0.62 s: 2000 + j at 0.62 + j / 12
// (rounded to us), key frames: the image nearest each sample time. CAM_BACK is missing in
// sample 201. Scene B (token 101): sample 202, one lidar key frame 1100, one CAM_FRONT 2100.
struct Dataset {
  json sensor = json::array(), calibrated = json::array(), scene = json::array(),
       sample = json::array(), sample_data = json::array(), ego_pose = json::array();
  std::vector<std::int64_t> lidar_t, front_t;

  static std::int64_t us(double s) { return std::llround(s * 1e6); }

  void add_sd(int token, int sample_tok, int calib, std::int64_t t, bool key, int prev,
              const std::string& file, int w, int h) {
    sample_data.push_back({{"token", tok(token)},
                           {"sample_token", tok(sample_tok)},
                           {"ego_pose_token", tok(token + 50000)},
                           {"calibrated_sensor_token", tok(calib)},
                           {"timestamp", t},
                           {"fileformat", w ? "jpg" : "pcd"},
                           {"is_key_frame", key},
                           {"height", h},
                           {"width", w},
                           {"filename", file},
                           {"prev", prev ? tok(prev) : ""},
                           {"next", ""}});
    // The ego drives along global x at 10 m/s, 400 m from the origin, turning slowly.
    const double s = double(t) * 1e-6;
    const Eigen::Quaterniond q(Eigen::AngleAxisd(0.1 * s, Eigen::Vector3d::UnitZ()));
    ego_pose.push_back({{"token", tok(token + 50000)},
                        {"timestamp", t},
                        {"rotation", quat(q)},
                        {"translation", {400 + 10 * s, 1200, 0}}});
  }

  Dataset() {
    sensor = json::array({{{"token", tok(1)}, {"channel", "LIDAR_TOP"}, {"modality", "lidar"}},
                          {{"token", tok(2)}, {"channel", "CAM_FRONT"}, {"modality", "camera"}},
                          {{"token", tok(3)}, {"channel", "CAM_BACK"}, {"modality", "camera"}},
                          {{"token", tok(4)}, {"channel", "RADAR_FRONT"}, {"modality", "radar"}}});
    const Eigen::Quaterniond lidar_q(Eigen::AngleAxisd(-M_PI / 2, Eigen::Vector3d::UnitZ()));
    // Camera: z forward along ego x, x right (ego -y), y down (ego -z).
    Eigen::Matrix3d cam_r;
    cam_r << 0, 0, 1, -1, 0, 0, 0, -1, 0;
    const Eigen::Quaterniond cam_q(cam_r);
    calibrated =
        json::array({{{"token", tok(11)},
                      {"sensor_token", tok(1)},
                      {"translation", {0.94, 0, 1.84}},
                      {"rotation", quat(lidar_q)},
                      {"camera_intrinsic", json::array()}},
                     {{"token", tok(12)},
                      {"sensor_token", tok(2)},
                      {"translation", {1.7, 0, 1.5}},
                      {"rotation", quat(cam_q)},
                      {"camera_intrinsic", {{1266.4, 0, 816.3}, {0, 1266.4, 491.5}, {0, 0, 1}}}},
                     {{"token", tok(13)},
                      {"sensor_token", tok(3)},
                      {"translation", {0, 0, 1.5}},
                      {"rotation", quat(cam_q)},
                      {"camera_intrinsic", {{800, 0, 800}, {0, 800, 450}, {0, 0, 1}}}},
                     {{"token", tok(14)},
                      {"sensor_token", tok(4)},
                      {"translation", {3, 0, 0.5}},
                      {"rotation", {1, 0, 0, 0}},
                      {"camera_intrinsic", json::array()}}});
    scene = json::array({{{"token", tok(100)}, {"name", "scene-A"}, {"nbr_samples", 2}},
                         {{"token", tok(101)}, {"name", "scene-B"}, {"nbr_samples", 1}}});
    sample = json::array({{{"token", tok(200)},
                           {"timestamp", us(1.0)},
                           {"scene_token", tok(100)},
                           {"prev", ""},
                           {"next", tok(201)}},
                          {{"token", tok(201)},
                           {"timestamp", us(1.5)},
                           {"scene_token", tok(100)},
                           {"prev", tok(200)},
                           {"next", ""}},
                          {{"token", tok(202)},
                           {"timestamp", us(9.0)},
                           {"scene_token", tok(101)},
                           {"prev", ""},
                           {"next", ""}}});
    for (int k = 0; k <= 18; ++k) {
      const std::int64_t t = us(0.60 + 0.05 * k);
      lidar_t.push_back(t);
      add_sd(1000 + k, k <= 8 ? 200 : 201, 11, t, k == 8 || k == 18, k ? 999 + k : 0,
             (k == 8 || k == 18 ? "samples/LIDAR_TOP/l" : "sweeps/LIDAR_TOP/l") +
                 std::to_string(k) + ".pcd.bin",
             0, 0);
    }
    // CAM_FRONT at 12 Hz: nearest to 1.0 s is j = 5 (1.0367 s; j = 4 is 0.9533 s); nearest
    // to 1.5 s is j = 11 (1.5367 s; j = 10 is 1.4533 s).
    for (int j = 0; j <= 11; ++j) {
      const std::int64_t t = us(0.62 + j / 12.0);
      front_t.push_back(t);
      add_sd(2000 + j, j <= 5 ? 200 : 201, 12, t, j == 5 || j == 11, j ? 1999 + j : 0,
             "samples/CAM_FRONT/f" + std::to_string(j) + ".jpg", 1600, 900);
    }
    add_sd(3000, 200, 13, us(1.01), true, 0, "samples/CAM_BACK/b0.jpg", 1600, 900);
    add_sd(4000, 200, 14, us(1.0), true, 0, "samples/RADAR_FRONT/r0.pcd", 0, 0);
    add_sd(1100, 202, 11, us(9.0), true, 0, "samples/LIDAR_TOP/lb.pcd.bin", 0, 0);
    add_sd(2100, 202, 12, us(9.01), true, 0, "samples/CAM_FRONT/fb.jpg", 1600, 900);
  }

  fs::path write(const fs::path& root) const {
    const fs::path dir = root / "v1.0-test";
    fs::create_directories(dir);
    mvp::test::put(dir / "sensor.json", sensor.dump(1));
    mvp::test::put(dir / "calibrated_sensor.json", calibrated.dump(1));
    mvp::test::put(dir / "scene.json", scene.dump(1));
    mvp::test::put(dir / "sample.json", sample.dump(1));
    mvp::test::put(dir / "sample_data.json", sample_data.dump(1));
    mvp::test::put(dir / "ego_pose.json", ego_pose.dump(1));
    return dir;
  }
};

std::uint32_t sd(const nu::Tables& t, int token) {
  return t.find_sample_data(*nu::Token::from_hex(tok(token)));
}

}  // namespace

TEST_CASE("read_json_records: fields, flattened matrices, nested values and errors") {
  TempDir dir("json_records");
  mvp::test::put(dir / "a.json",
                 R"([{"s": "x", "i": -3, "u": 18446744073709551615, "f": 2.5, "b": true, "n": null,
                      "m": [[1, 2], [3, 4.5]], "e": [], "o": {"k": [1, {"z": 2}]}, "l": ["a", 1]},
                     {"s": "y"}])");
  std::vector<std::string> seen;
  const std::size_t n =
      mvp::io::read_json_records(dir / "a.json", [&](const mvp::io::JsonRecord& r) {
        seen.push_back(r.string("s"));
        if (r.index() != 0) {
          CHECK(error_message([&] { (void)r.integer("i"); }).find("record 1: 'i': missing") !=
                std::string::npos);
          return;
        }
        CHECK(r.integer("i") == -3);
        CHECK(r.number("u") == doctest::Approx(1.8446744073709552e19));
        CHECK(r.number("f") == 2.5);
        CHECK(r.boolean("b"));
        CHECK(r.field("n").kind == mvp::io::JsonKind::null);
        const auto m = r.numbers("m", 4);
        CHECK(std::vector<double>(m.begin(), m.end()) == std::vector<double>{1, 2, 3, 4.5});
        CHECK(r.numbers("e").empty());
        CHECK(r.field("o").kind == mvp::io::JsonKind::other);
        CHECK(r.field("l").kind == mvp::io::JsonKind::other);
        const std::string msg = error_message([&] { (void)r.integer("f"); });
        CHECK(msg ==
              (dir / "a.json").string() + ": record 0: 'f': expected an integer, got a number");
        CHECK(error_message([&] { (void)r.numbers("m", 9); }).find("expected 9 numbers, got 4") !=
              std::string::npos);
      });
  CHECK(n == 2);
  CHECK(seen == std::vector<std::string>{"x", "y"});

  mvp::test::put(dir / "bad.json", R"([{"s": "x"}, {"s": ])");
  CHECK(error_message([&] {
          mvp::io::read_json_records(dir / "bad.json", [](const auto&) {});
        }).find("bad.json: malformed JSON at byte") != std::string::npos);
  mvp::test::put(dir / "obj.json", R"({"s": 1})");
  CHECK(error_message([&] {
          mvp::io::read_json_records(dir / "obj.json", [](const auto&) {});
        }).find("expected a JSON list of records") != std::string::npos);
  mvp::test::put(dir / "num.json", R"([1, 2])");
  CHECK(error_message([&] {
          mvp::io::read_json_records(dir / "num.json", [](const auto&) {});
        }).find("must hold objects") != std::string::npos);
  CHECK(error_message([&] {
          mvp::io::read_json_records(dir / "none.json", [](const auto&) {});
        }).find("none.json: cannot open") != std::string::npos);
}

TEST_CASE("rigid_from_quaternion equals Eigen's rotation, normalizes, rejects non-unit norms") {
  const Eigen::Quaterniond q =
      Eigen::Quaterniond(Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, -2, 0.5).normalized()));
  const auto r = mvp::rigid_from_quaternion(q.w(), q.x(), q.y(), q.z(), mvp::Vec3d(1, 2, 3));
  CHECK((r.rotation() - q.toRotationMatrix()).cwiseAbs().maxCoeff() < 1e-15);
  CHECK(r.translation() == mvp::Vec3d(1, 2, 3));
  // -q is the same rotation; a slightly unnormalized q is normalized first.
  const auto r2 = mvp::rigid_from_quaternion(-q.w() * 1.0005, -q.x() * 1.0005, -q.y() * 1.0005,
                                             -q.z() * 1.0005, mvp::Vec3d::Zero().eval());
  CHECK((r2.rotation() - q.toRotationMatrix()).cwiseAbs().maxCoeff() < 1e-15);
  CHECK(error_message([] {
          (void)mvp::rigid_from_quaternion(0.5, 0.0, 0.0, 0.0, mvp::Vec3d::Zero().eval(), "pose");
        }).find("pose: quaternion (w x y z) = (0.5, 0, 0, 0) has norm 0.5") != std::string::npos);
  CHECK(!error_message([] {
           (void)mvp::rigid_from_quaternion(std::nan(""), 0.0, 0.0, 0.0, mvp::Vec3d::Zero().eval());
         }).empty());
}

TEST_CASE("read_tables: values, transforms, filters and statistics") {
  TempDir dir("nuscenes_tables");
  const Dataset d;
  const fs::path v = d.write(dir.path());
  const nu::Tables t = nu::read_tables(v);
  CHECK(t.sensors.size() == 4);
  CHECK(t.scenes.size() == 2);
  CHECK(t.samples.size() == 3);
  // Radar is dropped; everything else kept.
  CHECK(t.stats.sample_data_read == 19 + 12 + 1 + 1 + 2);
  CHECK(t.stats.sample_data_kept == 19 + 12 + 1 + 2);
  CHECK(t.stats.ego_poses_read == 35);
  CHECK(t.stats.ego_poses_kept == 34);

  const std::uint32_t k8 = sd(t, 1008);
  REQUIRE(k8 != nu::none);
  const nu::SampleData& l8 = t.sample_data[k8];
  CHECK(l8.key_frame);
  CHECK(t.filename(l8) == "samples/LIDAR_TOP/l8.pcd.bin");
  CHECK(t.sensor_of(l8).channel == "LIDAR_TOP");
  CHECK(l8.timestamp_us == d.lidar_t[8]);
  CHECK(t.sample_data[l8.prev].token == t.sample_data[sd(t, 1007)].token);
  CHECK(t.sample_data[sd(t, 1000)].prev == nu::none);
  CHECK(t.key_frame(l8.sample, t.sensor_index("LIDAR_TOP")) == k8);
  CHECK(t.key_frame(t.sample_data[sd(t, 1018)].sample, t.sensor_index("CAM_BACK")) == nu::none);
  CHECK(nu::Token().str().empty());
  CHECK(l8.token.str() == tok(1008));

  // Ego pose and calibration against directly built transforms.
  const double s = double(d.lidar_t[8]) * 1e-6;
  const Eigen::Matrix3d yaw =
      Eigen::AngleAxisd(0.1 * s, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  const mvp::Rigid3d g = t.ego_pose_of(l8).global_from_ego();
  CHECK((g.rotation() - yaw).cwiseAbs().maxCoeff() < 1e-14);
  CHECK((g.translation() - Eigen::Vector3d(400 + 10 * s, 1200, 0)).norm() < 1e-9);
  const auto& cam = t.calibrated_sensors[t.sample_data[sd(t, 2005)].calibrated_sensor];
  REQUIRE(cam.intrinsic);
  CHECK((*cam.intrinsic)(0, 2) == 816.3);
  CHECK((*cam.intrinsic)(1, 1) == 1266.4);
  // A point 10 m ahead of the ego is 10 m along the camera's optical axis, 1.7 m nearer.
  const Eigen::Vector3d p_cam = cam.ego_from_sensor.inverse() * Eigen::Vector3d(10, 0, 1.5);
  CHECK((p_cam - Eigen::Vector3d(0, 0, 8.3)).norm() < 1e-12);

  // Scene filter: only scene-B's records (and their ego poses) are kept.
  const nu::Tables b = nu::read_tables(v, {{"scene-B"}, {"lidar", "camera"}});
  CHECK(b.samples.size() == 1);
  CHECK(b.sample_data.size() == 2);
  CHECK(b.ego_poses.size() == 2);
  CHECK(b.stats.sample_data_read == t.stats.sample_data_read);
  // Modality filter.
  const nu::Tables l = nu::read_tables(v, {{}, {"lidar"}});
  CHECK(l.sample_data.size() == 20);
  CHECK(error_message([&] {
          (void)nu::read_tables(v, {{"scene-X"}, {"lidar"}});
        }).find("scene.json: no scene named 'scene-X'") != std::string::npos);
}

TEST_CASE("plan_sweeps: the reference's sweeps and closest images, worked out by hand") {
  TempDir dir("nuscenes_plan");
  const Dataset d;
  const nu::Tables t = nu::read_tables(d.write(dir.path()));
  nu::SweepPlanOptions o;
  o.cameras = {"CAM_FRONT", "CAM_BACK"};
  const nu::SweepPlan plan = nu::plan_sweeps(t, o);
  // Sample 200 reaches lidar 1008 (key) and 1000..1007 (8 earlier: the scene starts there);
  // sample 201 reaches 1018 and 1009..1017 (1008 is already a key frame); sample 202: 1100.
  CHECK(plan.sweeps.size() == 9 + 10 + 1);
  CHECK(plan.samples == 3);
  // Sample 201 has no CAM_BACK: 10 sweeps miss it; scene B's sample has none either.
  CHECK(plan.missing_cameras == 11);
  for (std::size_t i = 1; i < plan.sweeps.size(); ++i)
    CHECK(t.sample_data[plan.sweeps[i - 1].lidar].token <
          t.sample_data[plan.sweeps[i].lidar].token);

  const auto find = [&](int token) -> const nu::PlannedSweep& {
    const std::uint32_t idx = sd(t, token);
    for (const auto& p : plan.sweeps)
      if (p.lidar == idx) return p;
    FAIL("lidar " << token << " not planned");
    return plan.sweeps.front();
  };
  // Key frames use their sample's key images.
  CHECK(find(1008).key_frame);
  CHECK(find(1008).cameras[0] == sd(t, 2005));
  CHECK(find(1008).cameras[1] == sd(t, 3000));
  CHECK(find(1018).cameras[0] == sd(t, 2011));
  CHECK(find(1018).cameras[1] == nu::none);
  // Lidar 1017 at 1.45 s: from image 2011 (1.5367) back 6 steps to 2005; nearest is 2010
  // (1.4533 s, 3.3 ms). Lidar 1009 at 1.05 s: candidates 2011..2005, nearest 2005 (1.0367).
  CHECK(!find(1017).key_frame);
  CHECK(find(1017).cameras[0] == sd(t, 2010));
  CHECK(find(1009).cameras[0] == sd(t, 2005));
  CHECK(find(1009).sample == t.sample_data[sd(t, 1018)].sample);
  // Lidar 1000 at 0.60 s, from 2005: 6 steps reach 2000 (0.62 s), the nearest.
  CHECK(find(1000).cameras[0] == sd(t, 2000));
  CHECK(find(1000).cameras[1] == sd(t, 3000));  // CAM_BACK has no prev: the key image
  // Lidar 1004 at 0.80 s: 2002 (0.7867 s, 13.3 ms) beats 2003 (0.8700 s).
  CHECK(find(1004).cameras[0] == sd(t, 2002));

  // --sweeps 1: key frames only. With 3 sweeps: 1006..1008, 1016..1018 and 1100.
  o.sweeps = 1;
  CHECK(nu::plan_sweeps(t, o).sweeps.size() == 3);
  o.sweeps = 3;
  CHECK(nu::plan_sweeps(t, o).sweeps.size() == 7);
  // A tie goes to the first image found on the walk back: move image 2010 to 1.33 s, so that
  // lidar 1015 (1.35 s) is 20 ms from both 2010 and 2009 (1.37 s); the walk from 2011 meets
  // 2010 first.
  Dataset tie;
  tie.sample_data[19 + 10]["timestamp"] = d.lidar_t[15] - (d.front_t[9] - d.lidar_t[15]);
  TempDir dir2("nuscenes_plan_tie");
  const nu::Tables tt = nu::read_tables(tie.write(dir2.path()));
  o.sweeps = 10;
  for (const auto& p : nu::plan_sweeps(tt, o).sweeps)
    if (p.lidar == sd(tt, 1015)) CHECK(p.cameras[0] == sd(tt, 2010));
}

TEST_CASE("cam_from_lidar: the motion-compensated chain through both ego poses") {
  TempDir dir("nuscenes_chain");
  const Dataset d;
  const nu::Tables t = nu::read_tables(d.write(dir.path()));
  const std::uint32_t lidar = sd(t, 1008), image = sd(t, 2004);
  const mvp::Rigid3d c = nu::cam_from_lidar(t, lidar, image);
  // By hand: a lidar point to ego(t_lidar), to global, to ego(t_image), to the camera.
  const auto pose = [&](std::int64_t us) {
    const double s = double(us) * 1e-6;
    Eigen::Isometry3d g = Eigen::Isometry3d::Identity();
    g.linear() = Eigen::AngleAxisd(0.1 * s, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    g.translation() = Eigen::Vector3d(400 + 10 * s, 1200, 0);
    return g;
  };
  Eigen::Isometry3d ego_from_lidar = Eigen::Isometry3d::Identity();
  ego_from_lidar.linear() =
      Eigen::AngleAxisd(-M_PI / 2, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  ego_from_lidar.translation() = Eigen::Vector3d(0.94, 0, 1.84);
  Eigen::Isometry3d ego_from_cam = Eigen::Isometry3d::Identity();
  ego_from_cam.linear() << 0, 0, 1, -1, 0, 0, 0, -1, 0;
  ego_from_cam.translation() = Eigen::Vector3d(1.7, 0, 1.5);
  const Eigen::Isometry3d want =
      ego_from_cam.inverse() * pose(d.front_t[4]).inverse() * pose(d.lidar_t[8]) * ego_from_lidar;
  for (const Eigen::Vector3d& p : {Eigen::Vector3d(1, 20, 0), Eigen::Vector3d(-5, 40, 2)})
    CHECK(((c * p) - want * p).norm() < 1e-9);
  // The ego moved 0.47 m between the image and the sweep: ignoring it is off by as much.
  const mvp::Rigid3d static_chain =
      t.calibration_of(t.sample_data[image]).ego_from_sensor.inverse() *
      t.calibration_of(t.sample_data[lidar]).ego_from_sensor;
  CHECK(((static_chain * Eigen::Vector3d(1, 20, 0)) - (c * Eigen::Vector3d(1, 20, 0))).norm() >
        0.4);
}

TEST_CASE("read_tables: broken tables fail with the file, record and field") {
  TempDir dir("nuscenes_bad");
  const auto expect = [&](auto mutate, const std::string& file, const std::string& what) {
    Dataset d;
    mutate(d);
    const fs::path v = d.write(dir / std::to_string(std::rand()));
    const std::string msg = error_message([&] { (void)nu::read_tables(v); });
    INFO(msg);
    CHECK(msg.find((v / file).string()) == 0);
    CHECK(msg.find(what) != std::string::npos);
  };
  expect([](Dataset& d) { d.sample_data[3]["token"] = "xyz"; }, "sample_data.json",
         "record 3: 'token': 'xyz' is not a token");
  expect([](Dataset& d) { d.sample_data[3]["timestamp"] = "soon"; }, "sample_data.json",
         "record 3: 'timestamp': expected an integer, got a string");
  expect(
      [](Dataset& d) {
        d.ego_pose[2]["rotation"] = {2, 0, 0, 0};
      },
      "ego_pose.json",
      "record 2: 'rotation': rotation: quaternion (w x y z) = (2, 0, 0, 0) has norm 2");
  expect(
      [](Dataset& d) {
        d.calibrated[1]["translation"] = {1, 2};
      },
      "calibrated_sensor.json", "record 1: 'translation': expected 3 numbers, got 2");
  expect(
      [](Dataset& d) {
        d.calibrated[1]["camera_intrinsic"] = {1, 2, 3};
      },
      "calibrated_sensor.json", "'camera_intrinsic': expected [] or a 3x3 matrix");
  expect([](Dataset& d) { d.sample_data[5]["prev"] = tok(77); }, "sample_data.json",
         "prev " + tok(77) + " is not a kept sample_data record");
  expect([](Dataset& d) { d.sample_data[5]["sample_token"] = tok(77); }, "sample_data.json",
         "record 5: 'sample_token': " + tok(77) + " is not in sample.json");
  expect([](Dataset& d) { d.ego_pose.erase(d.ego_pose.begin() + 4); }, "sample_data.json",
         "ego_pose_token " + tok(1004 + 50000) + " is not in ego_pose.json");
  expect([](Dataset& d) { d.sample_data[7]["is_key_frame"] = true; }, "sample_data.json",
         "has two key frames of LIDAR_TOP");
  expect([](Dataset& d) { d.sample[0]["scene_token"] = tok(5); }, "sample.json",
         "'scene_token': not in scene.json");
  Dataset d;
  const fs::path v = d.write(dir / "missing");
  fs::remove(v / "ego_pose.json");
  CHECK(error_message([&] { (void)nu::read_tables(v); }) ==
        (v / "ego_pose.json").string() + ": missing nuScenes table");
  CHECK(error_message([&] { (void)nu::read_tables(dir / "nothing"); }).find("not a directory") !=
        std::string::npos);
}
