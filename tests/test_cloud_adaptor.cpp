// PointCloudAdaptor (core/cloud_adaptor.hpp) and the Eigen adaptors (adaptors/eigen.hpp): an
// adaptor written by a user from the contract alone, float containers shown in place (the view
// points into the container), double ones copied and rounded as static_cast<float> does, a
// reused buffer that allocates nothing once warm, and the generator and the pooling fed through
// adaptors giving exactly what they give on the same points as a plain float array.
#include <doctest/doctest.h>

#include <Eigen/Core>
#include <cstdint>
#include <random>
#include <vector>

#include "mvp/adaptors/eigen.hpp"
#include "mvp/completion/nearest.hpp"
#include "mvp/core/cloud_adaptor.hpp"
#include "mvp/generator/generator.hpp"
#include "mvp/pooling/mean.hpp"
#include "mvp/sampling/uniform.hpp"
#include "support/allocation_counter.hpp"
#include "support/invariants.hpp"
#include "support/synthetic.hpp"

namespace {

// A detector's own point type, adapted from the contract alone: double coordinates, a 16-bit
// intensity and a ring number, so the adaptor copies (it has no view()).
struct LidarReturn {
  double x, y, z;
  std::uint16_t intensity;
  std::uint8_t ring;
};
using Returns = std::vector<LidarReturn>;

}  // namespace

template <>
struct mvp::PointCloudAdaptor<Returns> {
  static constexpr std::size_t num_fields = 5;  // x y z intensity ring
  static std::size_t size(const Returns& c) { return c.size(); }
  static void copy_point(const Returns& c, std::size_t i, float* row) {
    const LidarReturn& p = c[i];
    row[0] = float(p.x);
    row[1] = float(p.y);
    row[2] = float(p.z);
    row[3] = float(p.intensity);
    row[4] = float(p.ring);
  }
};

static_assert(mvp::AdaptedCloud<Returns> && !mvp::InPlaceCloud<Returns>);
static_assert(!mvp::AdaptedCloud<std::vector<float>>);            // no adaptor: not a cloud to mvp
static_assert(mvp::AdaptedCloud<std::vector<Eigen::Vector3i>> &&  // integers: copied
              !mvp::InPlaceCloud<std::vector<Eigen::Vector3i>>);

namespace {

// n points with distinct values per field: field f of point i = value(i, f).
float value(std::size_t i, std::size_t f) {
  return float(i) * 0.25f + float(f) * 1000.f + 0.125f;
}

// Every field of every point of the view equals `expected(i, f)`.
template <class Expected>
void check_view(const mvp::PointCloudView& v, std::size_t n, std::size_t fields,
                Expected&& expected) {
  REQUIRE(v.size() == n);
  REQUIRE(v.num_fields() == fields);
  std::size_t wrong = 0;
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t f = 0; f < fields; ++f) wrong += v.field(i, f) != expected(i, f);
  CHECK(wrong == 0);
}

}  // namespace

TEST_CASE("a user's copying adaptor: all fields through the buffer, in order") {
  Returns returns;
  for (std::size_t i = 0; i < 50; ++i)
    returns.push_back({double(value(i, 0)) + 1e-9, double(value(i, 1)), double(value(i, 2)),
                       std::uint16_t(i * 3), std::uint8_t(i % 32)});
  std::vector<float> buffer;
  const mvp::PointCloudView v = mvp::as_point_cloud(returns, buffer);
  CHECK(v.data() == buffer.data());
  check_view(v, 50, 5, [&](std::size_t i, std::size_t f) {
    const LidarReturn& p = returns[i];
    const double fields[] = {p.x, p.y, p.z, double(p.intensity), double(p.ring)};
    return float(fields[f]);
  });
  // Empty clouds give empty views.
  CHECK(mvp::as_point_cloud(Returns{}, buffer).empty());
}

TEST_CASE("Eigen float containers are shown in place, with every field") {
  const std::size_t n = 37;
  std::vector<Eigen::Vector3f> v3(n);
  std::vector<Eigen::Vector4f> v4(n);
  Eigen::Matrix3Xf cols(3, n);
  Eigen::MatrixX4f rows_col_major(n, 4);
  Eigen::Matrix<float, Eigen::Dynamic, 5, Eigen::RowMajor> rows(n, 5);
  for (std::size_t i = 0; i < n; ++i) {
    const auto p = Eigen::Index(i);
    for (int f = 0; f < 5; ++f) {
      const float x = value(i, std::size_t(f));
      if (f < 3) v3[i][f] = cols(f, p) = x;
      if (f < 4) v4[i][f] = rows_col_major(p, f) = x;
      rows(p, f) = x;
    }
  }
  std::vector<float> buffer;
  SUBCASE("std::vector<Vector3f>") {
    const auto v = mvp::as_point_cloud(v3);
    CHECK(v.data() == v3.front().data());
    check_view(v, n, 3, value);
    CHECK(mvp::as_point_cloud(v3, buffer).data() == v3.front().data());
  }
  SUBCASE("std::vector<Vector4f>") {
    CHECK(mvp::as_point_cloud(v4).data() == v4.front().data());
    check_view(mvp::as_point_cloud(v4, buffer), n, 4, value);
  }
  SUBCASE("Matrix3Xf: a point per column") {
    CHECK(mvp::as_point_cloud(cols).data() == cols.data());
    check_view(mvp::as_point_cloud(cols, buffer), n, 3, value);
  }
  SUBCASE("MatrixX4f (column-major) and N x 5 row-major: a point per row") {
    const auto v = mvp::as_point_cloud(rows_col_major);
    CHECK(v.data() == rows_col_major.data());
    CHECK(v.field_stride() == n);  // structure of arrays, no copy
    check_view(v, n, 4, value);
    check_view(mvp::as_point_cloud(rows, buffer), n, 5, value);
  }
  CHECK(buffer.empty());  // nothing was copied
  // Empty containers.
  CHECK(mvp::as_point_cloud(std::vector<Eigen::Vector3f>{}).empty());
  CHECK(mvp::as_point_cloud(Eigen::MatrixX3f(0, 3)).empty());
}

TEST_CASE("Eigen double containers are copied, rounded to float; a warm buffer does not allocate") {
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(-80, 80);
  std::vector<Eigen::Vector3d> v3(500);
  for (auto& p : v3) p = {u(rng), u(rng), u(rng) / 10};
  Eigen::Matrix4Xd cols = Eigen::Matrix4Xd::Zero(4, 300);
  for (Eigen::Index j = 0; j < cols.cols(); ++j) cols.col(j) << u(rng), u(rng), u(rng), double(j);

  std::vector<float> buffer;
  const auto a = mvp::as_point_cloud(v3, buffer);
  check_view(a, v3.size(), 3, [&](std::size_t i, std::size_t f) {
    return static_cast<float>(v3[i][Eigen::Index(f)]);
  });
  // The buffer has seen the largest cloud: smaller and equal ones reuse it.
  const float* storage = buffer.data();
  std::size_t before = mvp::test::allocations();
  const auto b = mvp::as_point_cloud(cols, buffer);
  std::size_t allocations = mvp::test::allocations() - before;
  check_view(b, 300, 4, [&](std::size_t i, std::size_t f) {
    return static_cast<float>(cols(Eigen::Index(f), Eigen::Index(i)));
  });
  before = mvp::test::allocations();
  const auto c = mvp::as_point_cloud(v3, buffer);  // b's view now shows c's points
  allocations += mvp::test::allocations() - before;
  CHECK(allocations == 0);
  CHECK(b.data() == storage);
  CHECK(c.data() == storage);
}

TEST_CASE_TEMPLATE("the generator and the pooling see the same points through any adaptor", S,
                   float, double) {
  mvp::test::PlaneScene scene;
  scene.planes.push_back({Eigen::Vector3d(0.1, 0.05, 1).normalized(), 9});
  scene.scan(4, 2, 17);
  const std::size_t n = scene.cloud.size() / 4;
  REQUIRE(n > 1000);
  const auto plain = mvp::PointCloudView::interleaved(scene.cloud.data(), n, 4);
  // The same points as an adapted double vector (exact: float -> double -> float), a float
  // 4 x N matrix and float vectors.
  std::vector<Eigen::Vector3d> as_double(n);
  Eigen::Matrix4Xf as_cols(4, n);
  std::vector<Eigen::Vector4f> as_vectors(n);
  for (std::size_t i = 0; i < n; ++i) {
    as_vectors[i] = Eigen::Map<const Eigen::Vector4f>(scene.cloud.data() + 4 * i);
    as_double[i] = as_vectors[i].head<3>().cast<double>();
    as_cols.col(Eigen::Index(i)) = as_vectors[i];
  }

  const auto camera = scene.camera<S>();
  std::vector<mvp::Detection> detections(2);
  detections[0] = {0, 1, 0.8f, mvp::test::rect_mask({640, 480}, 200, 150, 320, 260)};
  detections[1] = {0, 3, 0.6f, mvp::test::rect_mask({640, 480}, 300, 200, 420, 330)};
  const mvp::VirtualPointGenerator<mvp::Pinhole<S>, mvp::UniformSampler, mvp::NearestDepth> gen(
      mvp::UniformSampler(40), {}, mvp::GeneratorConfig{.seed = 3});
  mvp::GeneratorWorkspace<S> ws;
  auto run = [&](const mvp::PointCloudView& cloud) {
    mvp::GeneratorOutput<S> out;
    gen.generate(cloud, std::span(&camera, 1), detections, ws, out);
    return out;
  };
  std::vector<float> buffer;
  const auto expected = run(plain);
  REQUIRE(expected.virtual_points.size() == 80);
  CHECK(mvp::test::same_output(expected, run(mvp::as_point_cloud(as_double, buffer))));
  CHECK(mvp::test::same_output(expected, run(mvp::as_point_cloud(as_cols))));
  CHECK(mvp::test::same_output(expected, run(mvp::as_point_cloud(as_vectors))));

  // Mean pooling of all four fields: the matrix in place equals the plain array.
  const mvp::VoxelGrid<S> grid(mvp::Vec3<S>(0, -20, -5), mvp::Vec3<S>(40, 20, 5),
                               mvp::Vec3<S>(S(0.5), S(0.5), S(0.5)));
  mvp::VoxelWorkspace vws;
  mvp::MeanVoxels<S> a, b;
  const auto sa = mvp::MeanPooling<S>{}.pool(grid, plain, a, vws);
  const auto sb = mvp::MeanPooling<S>{}.pool(grid, mvp::as_point_cloud(as_cols, buffer), b, vws);
  CHECK(sa == sb);
  CHECK(a.num_voxels > 100);
  CHECK(a.features == b.features);
  CHECK(a.coords == b.coords);
  CHECK(a.num_points == b.num_points);
}
