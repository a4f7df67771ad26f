// io/kitti_calib.hpp on the real KITTI calibration files of data/ (orig/calib.txt, the
// unchanged KITTI files): K and cam_from_velo equal the K and T_cam_from_lidar that data/'s
// calib.json records (derived independently, README "KITTI specifics"), and the projection
// identity K * T[0:3] = P2 * R0_rect * Tr_velo_to_cam holds; malformed files fail naming the
// file and the key.
#include <doctest/doctest.h>

#include <filesystem>
#include <string>

#include "mvp/io/calib.hpp"
#include "mvp/io/kitti_calib.hpp"
#include "support/data.hpp"
#include "support/files.hpp"

using mvp::test::error_message;

TEST_CASE("read_kitti_calib matches calib.json on the real KITTI frames") {
  for (const char* id : {"000000", "000001", "000002"}) {
    INFO(id);
    const auto dir = mvp::test::kitti_frame(id);
    const mvp::io::KittiCalib k = mvp::io::read_kitti_calib(dir / "orig" / "calib.txt");
    const mvp::io::FrameCalib c = mvp::io::read_calib_json((dir / "calib.json").string());
    REQUIRE(c.cameras.size() == 1);
    CHECK((k.K - c.cameras[0].K).cwiseAbs().maxCoeff() < 1e-9);
    CHECK((k.cam_from_velo.matrix() - c.cameras[0].cam_from_lidar.matrix()).cwiseAbs().maxCoeff() <
          1e-9);
    Eigen::Matrix4d r0 = Eigen::Matrix4d::Identity(), tr = Eigen::Matrix4d::Identity();
    r0.topLeftCorner<3, 3>() = k.R0_rect;
    tr.topRows<3>() = k.Tr_velo_to_cam;
    const Eigen::Matrix<double, 3, 4> p = k.P2 * r0 * tr;
    const Eigen::Matrix<double, 3, 4> kt = k.K * k.cam_from_velo.matrix().topRows<3>();
    CHECK((p - kt).cwiseAbs().maxCoeff() < 1e-9);
  }
}

TEST_CASE("parse_kitti_calib: tracking spellings, and errors naming the key") {
  const std::string good =
      "P2: 700 0 600 45 0 700 180 0.2 0 0 1 0.003\n"
      "R_rect: 1 0 0 0 1 0 0 0 1\r\n"
      "Tr_velo_cam: 0 -1 0 0 0 0 -1 -0.08 1 0 0 -0.27\n";
  const mvp::io::KittiCalib k = mvp::io::parse_kitti_calib(good, "t.txt");
  CHECK(k.K(0, 0) == 700);
  // t2 = K^-1 (45, 0.2, 0.003): z = 0.003, x = (45 - 600 * 0.003) / 700.
  CHECK(k.cam_from_velo.translation().z() == doctest::Approx(-0.27 + 0.003));
  CHECK(k.cam_from_velo.translation().x() == doctest::Approx((45 - 600 * 0.003) / 700));

  CHECK(error_message([] { (void)mvp::io::parse_kitti_calib("P2: 1 2 3\n", "a.txt"); }) ==
        "a.txt:1: P2: 3 numbers (expected 12)");
  CHECK(error_message([&] {
          (void)mvp::io::parse_kitti_calib(good.substr(0, 40 + 20), "b.txt");
        }).find("b.txt") == 0);
  CHECK(error_message([] {
          (void)mvp::io::parse_kitti_calib("P2: 700 0 600 45 0 700 180 0.2 0 0 1 0.003\n", "c.txt");
        }) == "c.txt: R0_rect: missing");
  std::string skew = good;
  skew.replace(skew.find("700 0 600"), 9, "700 5 600");
  CHECK(error_message([&] {
          (void)mvp::io::parse_kitti_calib(skew, "d.txt");
        }).find("d.txt: P2: the left 3x3 block is not a pinhole K") == 0);
  std::string scaled = good;
  scaled.replace(scaled.find("R_rect: 1"), 9, "R_rect: 2");
  CHECK(error_message([&] {
          (void)mvp::io::parse_kitti_calib(scaled, "e.txt");
        }).find("e.txt: R0_rect: rotation is not orthonormal") == 0);
  std::string nan = good;
  nan.replace(nan.find("-0.27"), 5, "nan");
  CHECK(error_message([&] { (void)mvp::io::parse_kitti_calib(nan, "f.txt"); }) ==
        "f.txt:3: Tr_velo_cam: 'nan' is not a finite number");
  CHECK(error_message([&] {
          (void)mvp::io::parse_kitti_calib(good + good, "g.txt");
        }).find("g.txt:4: P2 given twice") == 0);
  CHECK(error_message([] {
          (void)mvp::io::read_kitti_calib("/nonexistent/calib.txt");
        }).find("/nonexistent/calib.txt: cannot open") == 0);
}
