#pragma once
// KITTI object-detection calibration files (training/calib/NNNNNN.txt): lines "KEY: v v v ...",
// row-major. Used: P2 (3x4, the left colour camera's projection in rectified coordinates),
// R0_rect (3x3, camera 0 to rectified) and Tr_velo_to_cam (3x4, velodyne to camera 0); the
// tracking benchmark's spellings R_rect and Tr_velo_cam are accepted too. Other keys (P0, P1,
// P3, Tr_imu_to_velo) are ignored.
//
// The camera is that of data/README.md: K = P2[:, 0:3] (no skew, last row 0 0 1),
// t2 = K^-1 P2[:, 3] (the baseline to camera 2, about +6 cm along x) and
//   cam_from_velo = [I | t2] * R0_rect * Tr_velo_to_cam,
// so K * cam_from_velo[0:3] = P2 * R0_rect * Tr_velo_to_cam exactly and depth is camera-2 z.
// Errors (a missing key, a wrong count of numbers, a non-finite value, a K with skew, a
// non-rigid R0_rect or Tr_velo_to_cam) throw mvp::Error naming the file and the key.
#include <Eigen/Core>
#include <Eigen/LU>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <optional>
#include <sstream>
#include <string>
#include <string_view>
#include <vector>

#include "mvp/camera/rigid.hpp"
#include "mvp/core/error.hpp"
#include "mvp/core/types.hpp"
#include "mvp/io/read_file.hpp"

namespace mvp::io {

struct KittiCalib {
  Eigen::Matrix<double, 3, 4> P2;
  Mat3d R0_rect;
  Eigen::Matrix<double, 3, 4> Tr_velo_to_cam;
  Mat3d K;                // P2[:, 0:3]
  Rigid3d cam_from_velo;  // lidar (velodyne) -> rectified camera 2
};

namespace detail {

// The numbers of line `key` (or of `alias`), exactly `count` of them.
inline std::vector<double> kitti_values(std::string_view text, const std::string& source,
                                        std::string_view key, std::string_view alias,
                                        std::size_t count) {
  std::optional<std::vector<double>> found;
  std::size_t begin = 0;
  int line_no = 0;
  while (begin < text.size()) {
    std::size_t end = text.find('\n', begin);
    if (end == std::string_view::npos) end = text.size();
    std::string_view line = text.substr(begin, end - begin);
    begin = end + 1;
    ++line_no;
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    const std::size_t colon = line.find(':');
    if (colon == std::string_view::npos) continue;
    const std::string_view name = line.substr(0, colon);
    if (name != key && name != alias) continue;
    if (found) mvp::detail::fail(source, ":", line_no, ": ", name, " given twice");
    std::vector<double> v;
    std::istringstream is{std::string(line.substr(colon + 1))};
    std::string word;
    while (is >> word) {
      char* stop = nullptr;
      const double x = std::strtod(word.c_str(), &stop);
      if (*stop != '\0' || !std::isfinite(x))
        mvp::detail::fail(source, ":", line_no, ": ", name, ": '", word,
                          "' is not a finite number");
      v.push_back(x);
    }
    if (v.size() != count)
      mvp::detail::fail(source, ":", line_no, ": ", name, ": ", v.size(), " numbers (expected ",
                        count, ")");
    found = std::move(v);
  }
  if (!found) mvp::detail::fail(source, ": ", key, ": missing");
  return *found;
}

template <int R, int C>
Eigen::Matrix<double, R, C> kitti_matrix(const std::vector<double>& v) {
  Eigen::Matrix<double, R, C> m;
  for (int r = 0; r < R; ++r)
    for (int c = 0; c < C; ++c) m(r, c) = v[static_cast<std::size_t>(r * C + c)];
  return m;
}

}  // namespace detail

inline KittiCalib parse_kitti_calib(std::string_view text, const std::string& source) {
  KittiCalib k;
  k.P2 = detail::kitti_matrix<3, 4>(detail::kitti_values(text, source, "P2", "P2", 12));
  k.R0_rect =
      detail::kitti_matrix<3, 3>(detail::kitti_values(text, source, "R0_rect", "R_rect", 9));
  k.Tr_velo_to_cam = detail::kitti_matrix<3, 4>(
      detail::kitti_values(text, source, "Tr_velo_to_cam", "Tr_velo_cam", 12));
  k.K = k.P2.leftCols<3>();
  if (k.K(0, 1) != 0 || k.K(1, 0) != 0 || k.K(2, 0) != 0 || k.K(2, 1) != 0 || k.K(2, 2) != 1 ||
      !(k.K(0, 0) > 0) || !(k.K(1, 1) > 0))
    mvp::detail::fail(source,
                      ": P2: the left 3x3 block is not a pinhole K (fx, fy > 0, no skew, "
                      "last row 0 0 1)");
  const Vec3d t2 = k.K.inverse() * k.P2.col(3);
  try {
    const Rigid3d rect = Rigid3d(k.R0_rect, Vec3d::Zero(), "R0_rect");
    const Rigid3d velo =
        Rigid3d(k.Tr_velo_to_cam.leftCols<3>(), k.Tr_velo_to_cam.col(3), "Tr_velo_to_cam");
    k.cam_from_velo = Rigid3d(Mat3d::Identity(), t2, "P2 baseline") * rect * velo;
  } catch (const Error& e) {
    mvp::detail::fail(source, ": ", e.what());
  }
  return k;
}

inline KittiCalib read_kitti_calib(const std::filesystem::path& path) {
  return parse_kitti_calib(read_file(path, FileLimits::text, "KITTI calibration file"),
                           path.string());
}

}  // namespace mvp::io
