// Lidar .bin loader: byte-exact round trip of a written file, the real frames, and every
// error (truncated size, missing file, point-count mismatch) naming the file.
#include <doctest/doctest.h>
#include <unistd.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "mvp/io/lidar_bin.hpp"
#include "support/data.hpp"

namespace {

// A file in the temp directory, unique per process and name, removed on scope exit.
class TempFile {
 public:
  explicit TempFile(const std::string& name)
      : path_(std::filesystem::temp_directory_path() /
              ("mvp_test_lidar_" + std::to_string(::getpid()) + "_" + name)) {}
  ~TempFile() { std::filesystem::remove(path_); }
  TempFile(const TempFile&) = delete;
  TempFile& operator=(const TempFile&) = delete;
  std::string path() const { return path_.string(); }
  void write(const void* data, std::size_t bytes) const {
    std::ofstream out(path_, std::ios::binary | std::ios::trunc);
    out.write(static_cast<const char*>(data), static_cast<std::streamsize>(bytes));
    REQUIRE(out.good());
  }

 private:
  std::filesystem::path path_;
};

std::string message_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const mvp::Error& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST_CASE("read_lidar_bin round-trips a written file bit for bit") {
  for (const std::size_t fields : {3u, 4u, 5u}) {
    CAPTURE(fields);
    std::mt19937 rng(static_cast<unsigned>(fields));
    std::uniform_real_distribution<float> u(-80, 80);
    std::vector<float> data(1000 * fields);
    for (float& x : data) x = u(rng);
    // Values a careless loader would mangle.
    data[0] = std::numeric_limits<float>::quiet_NaN();
    data[1] = -0.0f;
    data[2] = std::numeric_limits<float>::denorm_min();
    data[3] = std::numeric_limits<float>::infinity();
    const TempFile file("roundtrip_" + std::to_string(fields) + ".bin");
    file.write(data.data(), data.size() * sizeof(float));

    const auto cloud = mvp::io::read_lidar_bin(file.path(), fields, 1000);
    CHECK(cloud.num_fields == fields);
    REQUIRE(cloud.size() == 1000);
    REQUIRE(cloud.data.size() == data.size());
    CHECK(std::memcmp(cloud.data.data(), data.data(), data.size() * sizeof(float)) == 0);
    const auto view = cloud.view();
    CHECK(view.size() == 1000);
    CHECK(view.num_fields() == fields);
    CHECK(view.field(999, fields - 1) == data[999 * fields + fields - 1]);
    CHECK(view.xyz(500).y() == data[500 * fields + 1]);
    // Without an expected count the file decides.
    CHECK(mvp::io::read_lidar_bin(file.path(), fields).size() == 1000);
  }
}

TEST_CASE("read_lidar_bin loads the real frames") {
  // Counts from data/README.md; first and last points read independently (numpy).
  const auto kitti =
      mvp::io::read_lidar_bin((mvp::test::kitti_frame("000000") / "lidar.bin").string(), 4, 115384);
  REQUIRE(kitti.size() == 115384);
  CHECK(kitti.view().xyz(0).x() == doctest::Approx(18.324));
  CHECK(kitti.view().xyz(0).z() == doctest::Approx(0.829));
  CHECK(kitti.view().field(115383, 1) == doctest::Approx(-1.474));
  const auto nus =
      mvp::io::read_lidar_bin((mvp::test::nuscenes_frame() / "lidar.bin").string(), 5, 34688);
  REQUIRE(nus.size() == 34688);
  CHECK(nus.view().field(0, 3) == 4.f);       // intensity
  CHECK(nus.view().field(34687, 4) == 31.f);  // ring
  CHECK(nus.view().xyz(34687).x() == doctest::Approx(-14.113669));
  // Read with the wrong field count the file size still divides (34688 * 20 = 43360 * 16);
  // only the expected point count catches it.
  const std::string msg = message_of([] {
    (void)mvp::io::read_lidar_bin((mvp::test::nuscenes_frame() / "lidar.bin").string(), 4, 34688);
  });
  CHECK(msg.find("lidar.bin") != std::string::npos);
  CHECK(msg.find("holds 43360 points but num_points = 34688") != std::string::npos);
}

TEST_CASE("read_lidar_bin rejects bad files, naming the file and the size") {
  SUBCASE("size not a multiple of 4 * num_fields") {
    const std::vector<float> data(41, 1.f);  // 164 bytes: 10.25 records of 16 bytes
    const TempFile file("truncated.bin");
    file.write(data.data(), data.size() * sizeof(float));
    const std::string msg = message_of([&] { (void)mvp::io::read_lidar_bin(file.path(), 4); });
    CHECK(msg.find(file.path()) != std::string::npos);
    CHECK(msg.find("size 164 bytes is not a multiple of 16") != std::string::npos);
    // A byte count that is not even whole floats.
    file.write(data.data(), 161);
    CHECK(message_of([&] {
            (void)mvp::io::read_lidar_bin(file.path(), 4);
          }).find("size 161 bytes") != std::string::npos);
    // Read as 3 fields the record is 12 bytes; 164 bytes do not divide either.
    CHECK(message_of([&] {
            (void)mvp::io::read_lidar_bin(file.path(), 3);
          }).find("not a multiple of 12") != std::string::npos);
  }
  SUBCASE("missing file") {
    const std::string path = "/nonexistent/mvp/lidar.bin";
    const std::string msg = message_of([&] { (void)mvp::io::read_lidar_bin(path, 4); });
    CHECK(msg.find(path) != std::string::npos);
    CHECK(msg.find("cannot open") != std::string::npos);
  }
  SUBCASE("a directory") {
    const std::string path = std::filesystem::temp_directory_path().string();
    const std::string msg = message_of([&] { (void)mvp::io::read_lidar_bin(path, 4); });
    CHECK(msg.find(path) != std::string::npos);
    CHECK(msg.find("directory") != std::string::npos);
  }
  SUBCASE("num_points mismatch") {
    const std::vector<float> data(40, 1.f);
    const TempFile file("count.bin");
    file.write(data.data(), data.size() * sizeof(float));
    CHECK(mvp::io::read_lidar_bin(file.path(), 4, 10).size() == 10);
    for (const long long want : {0LL, 9LL, 11LL}) {
      const std::string msg =
          message_of([&] { (void)mvp::io::read_lidar_bin(file.path(), 4, want); });
      CHECK(msg.find(file.path()) != std::string::npos);
      CHECK(msg.find("holds 10 points but num_points = " + std::to_string(want)) !=
            std::string::npos);
    }
  }
  SUBCASE("num_fields < 3") {
    CHECK(message_of([] { (void)mvp::io::read_lidar_bin("x.bin", 2); }).find("num_fields = 2") !=
          std::string::npos);
  }
  SUBCASE("an empty file is an empty cloud") {
    const TempFile file("empty.bin");
    file.write(nullptr, 0);
    const auto cloud = mvp::io::read_lidar_bin(file.path(), 4, 0);
    CHECK(cloud.size() == 0);
    CHECK(cloud.view().empty());
    CHECK(message_of([&] {
            (void)mvp::io::read_lidar_bin(file.path(), 4, 1);
          }).find("holds 0 points") != std::string::npos);
  }
}
