// The PCL adaptor (adaptors/pcl.hpp), built where PCL is found: PCL clouds show x y z in place
// (the view points into the cloud, one point sizeof(PointT) bytes after the other), intensity
// comes through the copy when the type has it, a registered type of the user's with double
// coordinates and an integer intensity is copied by its registered offsets, and the generator
// gives the same output on a PCL cloud as on a plain float array of the same points.
#include <doctest/doctest.h>

#include <cstdint>
#include <random>
#include <vector>

#include "mvp/adaptors/pcl.hpp"
#include "mvp/completion/nearest.hpp"
#include "mvp/generator/generator.hpp"
#include "mvp/sampling/uniform.hpp"
#include "support/invariants.hpp"
#include "support/synthetic.hpp"

// A user's point type: double coordinates, a 16-bit intensity registered under PCL's
// "intensity" field name, with another member name.
struct UserPoint {
  double x, y, z;
  std::uint16_t strength;
  std::uint8_t ring;
};
POINT_CLOUD_REGISTER_POINT_STRUCT(
    UserPoint, (double, x, x)(double, y, y)(double, z, z)(std::uint16_t, strength,
                                                          intensity)(std::uint8_t, ring, ring))

static_assert(mvp::InPlaceCloud<pcl::PointCloud<pcl::PointXYZRGB>>);
static_assert(mvp::PointCloudAdaptor<pcl::PointCloud<pcl::PointXYZRGB>>::num_fields == 3);
static_assert(mvp::PointCloudAdaptor<pcl::PointCloud<pcl::PointXYZINormal>>::num_fields == 4);
static_assert(mvp::AdaptedCloud<pcl::PointCloud<UserPoint>> &&
              !mvp::InPlaceCloud<pcl::PointCloud<UserPoint>>);
static_assert(mvp::PointCloudAdaptor<pcl::PointCloud<UserPoint>>::num_fields == 4);

namespace {

template <class PointT>
pcl::PointCloud<PointT> random_cloud(std::size_t n, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(-50, 50);
  pcl::PointCloud<PointT> cloud;
  for (std::size_t i = 0; i < n; ++i) {
    PointT p;
    p.x = u(rng);
    p.y = u(rng);
    p.z = u(rng) / 10;
    if constexpr (pcl::traits::has_intensity_v<PointT>) p.intensity = float(i % 256);
    cloud.push_back(p);
  }
  return cloud;
}

// x y z of the view equal the cloud's; with intensity, the copy's field 3 equals it.
template <class PointT>
void check_pcl_cloud(std::size_t n) {
  const auto cloud = random_cloud<PointT>(n, unsigned(n));
  const mvp::PointCloudView v = mvp::as_point_cloud(cloud);
  REQUIRE(v.size() == n);
  CHECK(v.num_fields() == 3);
  CHECK(v.point_stride() == sizeof(PointT) / sizeof(float));
  if (n > 0) CHECK(v.data() == &cloud[0].x);
  std::vector<float> buffer;
  const mvp::PointCloudView all = mvp::as_point_cloud(cloud, buffer);
  constexpr bool intensity = pcl::traits::has_intensity_v<PointT>;
  CHECK(all.num_fields() == (intensity ? 4 : 3));
  if (n > 0) CHECK((all.data() == v.data()) == !intensity);  // copied only for intensity
  std::size_t wrong = 0;
  for (std::size_t i = 0; i < n; ++i) {
    wrong += v.xyz(i) != cloud[i].getVector3fMap();
    wrong += all.xyz(i) != cloud[i].getVector3fMap();
    if constexpr (intensity) wrong += all.field(i, 3) != cloud[i].intensity;
  }
  CHECK(wrong == 0);
}

}  // namespace

TEST_CASE("PCL point types: x y z in place, intensity copied") {
  for (std::size_t n : {0, 1, 257}) {
    CAPTURE(n);
    check_pcl_cloud<pcl::PointXYZ>(n);
    check_pcl_cloud<pcl::PointXYZI>(n);
    check_pcl_cloud<pcl::PointXYZRGB>(n);
    check_pcl_cloud<pcl::PointXYZINormal>(n);
  }
}

TEST_CASE("a registered user type is copied by its registered fields") {
  pcl::PointCloud<UserPoint> cloud;
  for (std::uint16_t i = 0; i < 40; ++i)
    cloud.push_back(
        UserPoint{0.1 * i + 1e-10, -0.3 * i, 1.5, std::uint16_t(1000 + i), std::uint8_t(i % 32)});
  std::vector<float> buffer;
  const mvp::PointCloudView v = mvp::as_point_cloud(cloud, buffer);
  REQUIRE(v.size() == 40);
  REQUIRE(v.num_fields() == 4);
  std::size_t wrong = 0;
  for (std::size_t i = 0; i < 40; ++i) {
    wrong += v.field(i, 0) != float(cloud[i].x);
    wrong += v.field(i, 1) != float(cloud[i].y);
    wrong += v.field(i, 2) != float(cloud[i].z);
    wrong += v.field(i, 3) != float(cloud[i].strength);
  }
  CHECK(wrong == 0);
}

TEST_CASE("the generator gives the same output on a PCL cloud as on the plain array") {
  mvp::test::PlaneScene scene;
  scene.planes.push_back({Eigen::Vector3d(-0.1, 0.05, 1).normalized(), 11});
  scene.scan(4, 2, 23);
  const std::size_t n = scene.cloud.size() / 4;
  pcl::PointCloud<pcl::PointXYZI> cloud;
  for (std::size_t i = 0; i < n; ++i) {
    pcl::PointXYZI p;
    p.x = scene.cloud[4 * i];
    p.y = scene.cloud[4 * i + 1];
    p.z = scene.cloud[4 * i + 2];
    p.intensity = scene.cloud[4 * i + 3];
    cloud.push_back(p);
  }
  const auto camera = scene.camera<float>();
  std::vector<mvp::Detection> detections(1);
  detections[0] = {0, 2, 0.7f, mvp::test::rect_mask({640, 480}, 250, 180, 400, 300)};
  const mvp::VirtualPointGenerator<mvp::Pinholef, mvp::UniformSampler, mvp::NearestDepth> gen(
      mvp::UniformSampler(30), {}, mvp::GeneratorConfig{.seed = 9});
  mvp::GeneratorWorkspace<float> ws;
  mvp::GeneratorOutput<float> expected, got;
  gen.generate(mvp::PointCloudView::interleaved(scene.cloud.data(), n, 4), std::span(&camera, 1),
               detections, ws, expected);
  gen.generate(mvp::as_point_cloud(cloud), std::span(&camera, 1), detections, ws, got);
  REQUIRE(expected.virtual_points.size() == 30);
  CHECK(mvp::test::same_output(expected, got));
}
