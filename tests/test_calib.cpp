// calib.json loader: the five real frames, and every malformed input naming the file and the
// field path.
#include <doctest/doctest.h>

#include <cmath>
#include <map>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "mvp/io/calib.hpp"
#include "support/data.hpp"

namespace {

// A small valid calib.json, assembled from named pieces so a test can replace one of them.
struct CalibText {
  std::string dataset = R"("nuscenes")";
  std::string lidar_file = R"("lidar.bin")";
  std::string dtype = R"("float32_le")";
  std::string num_fields = "5";
  std::string fields = R"(["x", "y", "z", "intensity", "ring"])";
  std::string num_points = "34688";
  std::string ego_from_lidar = "[[0, 1, 0, 0.9], [-1, 0, 0, 0], [0, 0, 1, 1.8], [0, 0, 0, 1]]";
  std::string file = R"("CAM_A.jpg")";
  std::string width = "1600";
  std::string height = "900";
  std::string K = "[[1266.4, 0, 816.3], [0, 1266.4, 491.5], [0, 0, 1]]";
  std::string T = "[[1, 0, 0, 0.1], [0, 0, -1, -0.3], [0, 1, 0, -0.5], [0, 0, 0, 1]]";
  std::string timestamp = "1532402927612460";

  std::string text() const {
    return R"({"dataset": )" + dataset + R"(, "lidar": {"file": )" + lidar_file + R"(, "dtype": )" +
           dtype + R"(, "num_fields": )" + num_fields + R"(, "fields": )" + fields +
           R"(, "num_points": )" + num_points + R"(, "T_ego_from_lidar": )" + ego_from_lidar +
           R"(}, "cameras": {"CAM_A": {"file": )" + file + R"(, "width": )" + width +
           R"(, "height": )" + height + R"(, "K": )" + K + R"(, "T_cam_from_lidar": )" + T +
           R"(, "timestamp_us": )" + timestamp +
           R"(}, "CAM_B": {"file": "b.jpg", "width": 640, "height": 480, "K": )"
           R"([[500, 0, 320], [0, 500, 240], [0, 0, 1]], "T_cam_from_lidar": )"
           R"([[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]}}})";
  }
};

std::string error_of(const std::string& text) {
  try {
    (void)mvp::io::parse_calib_json(text, "frame/calib.json");
  } catch (const mvp::Error& e) {
    return e.what();
  }
  return "";
}

// The message names the file, then the field path, then what is wrong.
void check_error(const std::string& text, const std::string& path_and_what) {
  const std::string msg = error_of(text);
  CAPTURE(msg);
  CHECK(msg.rfind("frame/calib.json: ", 0) == 0);
  CHECK(msg.find(path_and_what) != std::string::npos);
}

}  // namespace

TEST_CASE("parse_calib_json reads a valid file") {
  const auto calib = mvp::io::parse_calib_json(CalibText{}.text(), "frame/calib.json");
  CHECK(calib.dataset == "nuscenes");
  CHECK(calib.lidar.file == "lidar.bin");
  CHECK(calib.lidar.num_fields == 5);
  CHECK(calib.lidar.fields == std::vector<std::string>{"x", "y", "z", "intensity", "ring"});
  CHECK(calib.lidar.num_points == 34688);
  CHECK_FALSE(calib.lidar.timestamp_us.has_value());
  REQUIRE(calib.lidar.ego_from_lidar.has_value());
  CHECK(calib.lidar.ego_from_lidar->translation().z() == 1.8);
  CHECK(calib.lidar.ego_from_lidar->rotation()(1, 0) == -1);
  CHECK_FALSE(calib.lidar.global_from_ego.has_value());
  REQUIRE(calib.cameras.size() == 2);
  const auto& a = calib.cameras[0];
  CHECK(a.name == "CAM_A");
  CHECK(a.file == "CAM_A.jpg");
  CHECK(a.size == mvp::ImageSize{1600, 900});
  CHECK(a.K(0, 0) == 1266.4);
  CHECK(a.K(0, 2) == 816.3);
  CHECK(a.K(1, 2) == 491.5);
  CHECK(a.K(2, 2) == 1);
  CHECK(a.cam_from_lidar.translation() == mvp::Vec3d(0.1, -0.3, -0.5));
  CHECK(a.cam_from_lidar.rotation()(1, 2) == -1);
  CHECK(a.timestamp_us == 1532402927612460);
  CHECK_FALSE(a.ego_from_cam.has_value());
  CHECK(calib.cameras[1].name == "CAM_B");  // file order
  CHECK(calib.cameras[1].size == mvp::ImageSize{640, 480});
  CHECK_FALSE(calib.cameras[1].timestamp_us.has_value());
}

TEST_CASE("parse_calib_json: malformed JSON names the file") {
  for (const std::string text : {"", "{", R"({"lidar": })", R"({"a": 1,})", "[1, 2",
                                 R"({"lidar": {"num_fields": 1e999}})"}) {
    CAPTURE(text);
    check_error(text, "malformed JSON");
  }
}

TEST_CASE("parse_calib_json: a missing field names its path") {
  const std::map<std::string, std::string> cases = {
      {"lidar", R"({"cameras": {}})"},
      {"lidar.file", R"({"lidar": {"num_fields": 4}})"},
      {"lidar.num_fields", R"({"lidar": {"file": "a.bin"}})"},
      {"cameras", R"({"lidar": {"file": "a.bin", "num_fields": 4}})"},
  };
  for (const auto& [path, text] : cases) check_error(text, path + ": missing");

  // Remove one camera field at a time from the valid text.
  for (const std::string key : {"file", "width", "height", "K", "T_cam_from_lidar"}) {
    CAPTURE(key);
    std::string text = CalibText{}.text();
    const std::size_t at = text.find("\"" + key + "\": ", text.find("CAM_A"));
    REQUIRE(at != std::string::npos);
    text.replace(at, key.size() + 4, "\"unused_" + key + "\": ");
    check_error(text, "cameras.CAM_A." + key + ": missing");
  }
}

TEST_CASE("parse_calib_json: a non-rigid transform names its path and the problem") {
  CalibText c;
  c.T = "[[2, 0, 0, 0.1], [0, 0, -2, -0.3], [0, 2, 0, -0.5], [0, 0, 0, 1]]";  // scale 2
  check_error(c.text(), "cameras.CAM_A.T_cam_from_lidar: rotation is not orthonormal");
  c.T = "[[1, 0.05, 0, 0.1], [0, 0, -1, -0.3], [0, 1, 0, -0.5], [0, 0, 0, 1]]";  // shear
  check_error(c.text(), "cameras.CAM_A.T_cam_from_lidar: rotation is not orthonormal");
  c.T = "[[-1, 0, 0, 0.1], [0, 0, -1, -0.3], [0, 1, 0, -0.5], [0, 0, 0, 1]]";  // reflection
  check_error(c.text(), "cameras.CAM_A.T_cam_from_lidar: rotation has determinant -1");
  c.T = "[[1, 0, 0, 0.1], [0, 0, -1, -0.3], [0, 1, 0, -0.5], [0, 0, 1, 1]]";  // projective
  check_error(c.text(), "cameras.CAM_A.T_cam_from_lidar: last row element (3,2)");
  c = CalibText{};
  c.ego_from_lidar = "[[0, 1, 0, 0.9], [-1, 0, 0, 0], [0, 0, 1.5, 1.8], [0, 0, 0, 1]]";
  check_error(c.text(), "lidar.T_ego_from_lidar: rotation is not orthonormal");
}

TEST_CASE("parse_calib_json: a matrix of the wrong shape names its path") {
  CalibText c;
  c.K = "[[1266.4, 0, 816.3], [0, 1266.4, 491.5]]";
  check_error(c.text(), "cameras.CAM_A.K: expected a 3x3 nested list");
  c.K = "[1266.4, 0, 816.3, 0, 1266.4, 491.5, 0, 0, 1]";
  check_error(c.text(), "cameras.CAM_A.K: expected a 3x3 nested list");
  c.K = "1266.4";
  check_error(c.text(), "cameras.CAM_A.K: expected a 3x3 nested list");
  c.K = "[[1266.4, 0, 816.3], [0, 1266.4, 491.5, 7], [0, 0, 1]]";
  check_error(c.text(), "cameras.CAM_A.K[1]: expected a list of 3 numbers");
  c.K = "[[1266.4, 0, 816.3], 5, [0, 0, 1]]";
  check_error(c.text(), "cameras.CAM_A.K[1]: expected a list of 3 numbers");
  c = CalibText{};
  c.T = "[[1, 0, 0, 0.1], [0, 0, -1, -0.3], [0, 1, 0, -0.5]]";
  check_error(c.text(), "cameras.CAM_A.T_cam_from_lidar: expected a 4x4 nested list");
}

TEST_CASE("parse_calib_json: a value of the wrong type names its path") {
  CalibText c;
  c.K = R"([[1266.4, 0, 816.3], [0, 1266.4, 491.5], [0, 0, "1"]])";
  check_error(c.text(), R"(cameras.CAM_A.K[2][2]: expected a number, got "1")");
  c.K = "[[null, 0, 816.3], [0, 1266.4, 491.5], [0, 0, 1]]";
  check_error(c.text(), "cameras.CAM_A.K[0][0]: expected a number, got null");
  c.K = "[[1266.4, true, 816.3], [0, 1266.4, 491.5], [0, 0, 1]]";
  check_error(c.text(), "cameras.CAM_A.K[0][1]: expected a number, got true");
  c = CalibText{};
  c.T = "[[1, 0, 0, [0.1]], [0, 0, -1, -0.3], [0, 1, 0, -0.5], [0, 0, 0, 1]]";
  check_error(c.text(), "cameras.CAM_A.T_cam_from_lidar[0][3]: expected a number, got [0.1]");
  c = CalibText{};
  c.width = "1600.5";
  check_error(c.text(), "cameras.CAM_A.width: expected an integer, got 1600.5");
  c.width = R"("1600")";
  check_error(c.text(), R"(cameras.CAM_A.width: expected an integer, got "1600")");
  c = CalibText{};
  c.file = "3";
  check_error(c.text(), "cameras.CAM_A.file: expected a string, got 3");
  c = CalibText{};
  c.num_fields = "4.0";
  check_error(c.text(), "lidar.num_fields: expected an integer");
  c = CalibText{};
  c.timestamp = R"("soon")";
  check_error(c.text(), "cameras.CAM_A.timestamp_us: expected an integer");
  c = CalibText{};
  c.dataset = "7";
  check_error(c.text(), "dataset: expected a string, got 7");
  c = CalibText{};
  c.fields = R"(["x", "y", "z", 4, "ring"])";
  check_error(c.text(), "lidar.fields[3]: expected a string, got 4");
}

TEST_CASE("parse_calib_json: out-of-range values name their path and value") {
  CalibText c;
  c.width = "0";
  check_error(c.text(), "cameras.CAM_A.width: 0 (need 1..32768)");
  c.width = "40000";
  check_error(c.text(), "cameras.CAM_A.width: 40000 (need 1..32768)");
  c = CalibText{};
  c.height = "-5";
  check_error(c.text(), "cameras.CAM_A.height: -5 (need 1..32768)");
  c = CalibText{};
  c.num_fields = "2";
  check_error(c.text(), "lidar.num_fields: 2 (need 3..64)");
  c = CalibText{};
  c.fields = R"(["x", "y", "z", "intensity"])";
  check_error(c.text(), "lidar.fields: expected a list of 5 names");
  c = CalibText{};
  c.num_points = "-1";
  check_error(c.text(), "lidar.num_points: negative");
  c = CalibText{};
  c.dtype = R"("float64_le")";
  check_error(c.text(), "lidar.dtype: 'float64_le' (only float32_le)");
  check_error(R"({"lidar": {"file": "a.bin", "num_fields": 4}, "cameras": {}})",
              "cameras: expected a non-empty object");
  check_error(R"({"lidar": {"file": "a.bin", "num_fields": 4}, "cameras": {"A": 3}})",
              "cameras.A: expected an object");
}

TEST_CASE("read_calib_json: a missing file names the path") {
  std::string msg;
  try {
    (void)mvp::io::read_calib_json("/nonexistent/mvp/calib.json");
  } catch (const mvp::Error& e) {
    msg = e.what();
  }
  CHECK(msg.find("/nonexistent/mvp/calib.json: cannot open") != std::string::npos);
}

TEST_CASE("read_calib_json loads all five real frames") {
  // Values read from the files with Python's json module.
  struct Want {
    std::string frame, camera;
    mvp::ImageSize size;
    double fx, cy, tx;
    long long num_points;
  };
  const std::vector<Want> first_camera = {
      {"000000", "image_2", {1224, 370}, 707.0493, 180.5066, 0.0380949461338, 115384},
      {"000001", "image_2", {1242, 375}, 721.5377, 172.854, 0.0570524478595, 120268},
      {"000002", "image_2", {1242, 375}, 721.5377, 172.854, 0.0570524478595, 126891},
      {"000008", "image_2", {1242, 375}, 721.5377, 172.854, 0.0570524480342, 17238},
  };
  for (const Want& w : first_camera) {
    CAPTURE(w.frame);
    const auto calib =
        mvp::io::read_calib_json((mvp::test::kitti_frame(w.frame) / "calib.json").string());
    CHECK(calib.dataset == "kitti");
    CHECK(calib.lidar.num_fields == 4);
    CHECK(calib.lidar.num_points == w.num_points);
    CHECK_FALSE(calib.lidar.ego_from_lidar.has_value());
    REQUIRE(calib.cameras.size() == 1);
    const auto& cam = calib.cameras[0];
    CHECK(cam.name == w.camera);
    CHECK(cam.file == "image_2.png");
    CHECK(cam.size == w.size);
    CHECK(cam.K(0, 0) == w.fx);
    CHECK(cam.K(1, 2) == w.cy);
    CHECK(cam.cam_from_lidar.translation().x() == w.tx);
    CHECK_FALSE(cam.ego_from_cam.has_value());
  }

  const auto nus = mvp::io::read_calib_json((mvp::test::nuscenes_frame() / "calib.json").string());
  CHECK(nus.dataset == "nuscenes");
  CHECK(nus.lidar.num_fields == 5);
  CHECK(nus.lidar.num_points == 34688);
  CHECK(nus.lidar.timestamp_us == 1532402927647951);
  CHECK(nus.lidar.ego_from_lidar.has_value());
  REQUIRE(nus.lidar.global_from_ego.has_value());
  CHECK(nus.lidar.global_from_ego->translation().x() == 411.303924561);
  const std::vector<Want> cams = {
      {"", "CAM_FRONT", {1600, 900}, 1266.41720305, 491.507065793, 0.0168730504811, 0},
      {"", "CAM_FRONT_RIGHT", {1600, 900}, 1260.8474446, 495.334426874, 0.0173675250262, 0},
      {"", "CAM_BACK_RIGHT", {1600, 900}, 1259.51374058, 501.195798849, 0.0596768707037, 0},
      {"", "CAM_BACK", {1600, 900}, 809.220990568, 481.778423845, -0.00299491477199, 0},
      {"", "CAM_BACK_LEFT", {1600, 900}, 1256.74148121, 492.775746515, -0.236176639795, 0},
      {"", "CAM_FRONT_LEFT", {1600, 900}, 1272.59794706, 479.751653864, 0.136727020144, 0},
  };
  const std::vector<long long> timestamps = {1532402927612460, 1532402927620339, 1532402927627893,
                                             1532402927637525, 1532402927647423, 1532402927604844};
  REQUIRE(nus.cameras.size() == cams.size());
  for (std::size_t c = 0; c < cams.size(); ++c) {
    const auto& cam = nus.cameras[c];
    CAPTURE(cam.name);
    CHECK(cam.name == cams[c].camera);
    CHECK(cam.file == cams[c].camera + ".jpg");
    CHECK(cam.size == cams[c].size);
    CHECK(cam.K(0, 0) == cams[c].fx);
    CHECK(cam.K(1, 2) == cams[c].cy);
    CHECK(cam.cam_from_lidar.translation().x() == cams[c].tx);
    CHECK(cam.timestamp_us == timestamps[c]);
    CHECK(cam.ego_from_cam.has_value());
    CHECK(cam.global_from_ego_at_cam.has_value());
  }
}

TEST_CASE("parse_calib_json: hostile names, paths and sizes are refused on load") {
  // Camera names become file names (pictures, masks_derived/<name>.png): portable names only.
  for (const std::string& bad : std::vector<std::string>{
           "../../escaped", "/abs/name", "", ".", "..", "a/b", "a b", std::string(65, 'x')}) {
    CAPTURE(bad);
    std::string text = CalibText{}.text();
    text.replace(text.find("\"CAM_A\""), 7, nlohmann::json(bad).dump());
    check_error(text, "cameras: camera name '" + bad + "' is not a valid name");
  }
  std::string ok = CalibText{}.text();
  ok.replace(ok.find("\"CAM_A\""), 7, R"("cam-0.left_")");
  CHECK(mvp::io::parse_calib_json(ok, "f").cameras[0].name == "cam-0.left_");
  // File paths stay inside the frame directory.
  CalibText c;
  c.file = R"("/dev/zero")";
  check_error(c.text(), "cameras.CAM_A.file: '/dev/zero' is absolute");
  c.file = R"("imgs/../../x.jpg")";
  check_error(c.text(), "cameras.CAM_A.file: 'imgs/../../x.jpg' leaves the frame directory");
  c.file = R"("")";
  check_error(c.text(), "cameras.CAM_A.file: empty path");
  c = CalibText{};
  c.lidar_file = R"("../lidar.bin")";
  check_error(c.text(), "lidar.file: '../lidar.bin' leaves the frame directory");
  c.lidar_file = R"("sweeps/LIDAR_TOP/a+b.bin")";
  CHECK(mvp::io::parse_calib_json(c.text(), "f").lidar.file == "sweeps/LIDAR_TOP/a+b.bin");
  // At most max_camera_pixels (2^26) pixels.
  c = CalibText{};
  c.width = "32768";
  c.height = "32768";
  check_error(c.text(),
              "cameras.CAM_A: 32768x32768 = 1073741824 pixels exceed the limit of 67108864");
  c.width = "8192";
  c.height = "8192";
  CHECK(mvp::io::parse_calib_json(c.text(), "f").cameras[0].size == mvp::ImageSize{8192, 8192});
  // A duplicate camera is an error, not a silent replacement.
  std::string dup = CalibText{}.text();
  dup.replace(dup.find("\"CAM_B\""), 7, "\"CAM_A\"");
  check_error(dup, "cameras: duplicate key 'CAM_A'");
}
