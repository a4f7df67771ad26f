#pragma once
// Loader for raw lidar .bin files: little-endian float32, num_fields values per point, point
// after point, no header (KITTI velodyne, nuScenes LIDAR_TOP .pcd.bin).
#include <bit>
#include <cstdint>
#include <cstring>
#include <string>
#include <vector>

#include "mvp/core/error.hpp"
#include "mvp/core/point_cloud.hpp"
#include "mvp/io/read_file.hpp"

namespace mvp::io {

struct LidarCloud {
  std::vector<float> data;  // num_points * num_fields, interleaved
  std::size_t num_fields = 0;
  std::size_t size() const { return num_fields == 0 ? 0 : data.size() / num_fields; }
  PointCloudView view() const {
    return PointCloudView::interleaved(data.data(), size(), num_fields);
  }
};

// Reads `path` into `cloud`, reusing its storage (a loop over a dataset allocates nothing once
// the largest sweep has been seen). Throws mvp::Error naming the file if it cannot be read, is
// not a regular file of at most FileLimits::lidar bytes (read_file.hpp), if its size is not a
// multiple of 4 * num_fields bytes, or if expected_points >= 0 and the count differs.
inline void read_lidar_bin(const std::string& path, std::size_t num_fields, LidarCloud& cloud,
                           long long expected_points = -1) {
  static_assert(std::endian::native == std::endian::little, "mvp reads little-endian files");
  if (num_fields < 3) mvp::detail::fail(path, ": num_fields = ", num_fields, " (need >= 3)");
  RegularFile in(path, FileLimits::lidar, "lidar file");
  const std::uint64_t bytes = in.size();
  const std::size_t record = 4 * num_fields;
  if (bytes % record != 0)
    mvp::detail::fail(path, ": size ", bytes, " bytes is not a multiple of ", record,
                      " (4 bytes x ", num_fields, " fields); truncated or wrong num_fields");
  cloud.num_fields = num_fields;
  cloud.data.resize(static_cast<std::size_t>(bytes / 4));
  in.read_all(cloud.data.data());
  if (expected_points >= 0 && static_cast<long long>(cloud.size()) != expected_points)
    mvp::detail::fail(path, ": holds ", cloud.size(), " points but num_points = ", expected_points);
}

inline LidarCloud read_lidar_bin(const std::string& path, std::size_t num_fields,
                                 long long expected_points = -1) {
  LidarCloud cloud;
  read_lidar_bin(path, num_fields, cloud, expected_points);
  return cloud;
}

}  // namespace mvp::io
