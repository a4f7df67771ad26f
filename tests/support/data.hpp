#pragma once
// Access to the real frames in data/ (the repository's sample data) for tests. A test that needs
// them and cannot find them fails loudly (never skips): MVP_DATA_DIR is set by CMake and may be
// overridden with the environment variable of the same name.
#include <doctest/doctest.h>

#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

namespace mvp::test {

inline std::filesystem::path data_dir() {
  const char* env = std::getenv("MVP_DATA_DIR");
  const std::filesystem::path dir = env ? env : MVP_DATA_DIR;
  if (!std::filesystem::is_directory(dir / "kitti") ||
      !std::filesystem::is_directory(dir / "nuscenes"))
    FAIL("test data not found at '" << dir.string()
                                    << "' (expected kitti/ and nuscenes/; set MVP_DATA_DIR)");
  return dir;
}

inline std::filesystem::path nuscenes_frame() {
  return data_dir() / "nuscenes" / "ca9a282c9e77460f8360f564131a8af5";
}
inline std::filesystem::path kitti_frame(const std::string& id) {
  return data_dir() / "kitti" / id;
}

// Every frame directory, KITTI first.
inline std::vector<std::filesystem::path> all_frames() {
  return {kitti_frame("000000"), kitti_frame("000001"), kitti_frame("000002"),
          kitti_frame("000008"), nuscenes_frame()};
}

}  // namespace mvp::test
