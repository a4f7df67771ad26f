// PointCloudView: field addressing in every supported layout, and validation of its strides.
#include <doctest/doctest.h>

#include <Eigen/Core>
#include <cstddef>
#include <limits>
#include <string>
#include <vector>

#include "mvp/core/point_cloud.hpp"

namespace {

// Field f of point i in the test clouds below: a value that names both.
float value(std::size_t i, std::size_t f) {
  return float(i) * 10.f + float(f);
}

void check_fields(const mvp::PointCloudView& view, std::size_t n, std::size_t fields) {
  REQUIRE(view.size() == n);
  REQUIRE(view.num_fields() == fields);
  CHECK(view.empty() == (n == 0));
  for (std::size_t i = 0; i < n; ++i) {
    CAPTURE(i);
    for (std::size_t f = 0; f < fields; ++f) CHECK(view.field(i, f) == value(i, f));
    const mvp::Vec3f p = view.xyz(i);
    CHECK(p.x() == value(i, 0));
    CHECK(p.y() == value(i, 1));
    CHECK(p.z() == value(i, 2));
  }
}

std::string message_of(const float* data, std::size_t n, std::size_t fields, std::size_t ps,
                       std::size_t fs) {
  try {
    (void)mvp::PointCloudView(data, n, fields, ps, fs);
  } catch (const mvp::Error& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST_CASE("PointCloudView addresses every layout") {
  constexpr std::size_t n = 7;
  SUBCASE("interleaved N x F") {
    std::vector<float> d;
    for (std::size_t i = 0; i < n; ++i)
      for (std::size_t f = 0; f < 5; ++f) d.push_back(value(i, f));
    const auto view = mvp::PointCloudView::interleaved(d.data(), n, 5);
    CHECK(view.point_stride() == 5);
    CHECK(view.field_stride() == 1);
    CHECK(view.data() == d.data());
    check_fields(view, n, 5);
  }
  SUBCASE("padded records") {
    std::vector<float> d(n * 8, std::numeric_limits<float>::quiet_NaN());
    for (std::size_t i = 0; i < n; ++i)
      for (std::size_t f = 0; f < 4; ++f) d[i * 8 + f] = value(i, f);
    check_fields(mvp::PointCloudView(d.data(), n, 4, 8), n, 4);
  }
  SUBCASE("column-major N x F (structure of arrays)") {
    std::vector<float> d(n * 4);
    for (std::size_t i = 0; i < n; ++i)
      for (std::size_t f = 0; f < 4; ++f) d[f * n + i] = value(i, f);
    check_fields(mvp::PointCloudView(d.data(), n, 4, 1, n), n, 4);
  }
  SUBCASE("Eigen matrices and maps") {
    Eigen::MatrixXf col(n, 4);
    Eigen::Matrix<float, Eigen::Dynamic, 4, Eigen::RowMajor> row(n, 4);
    Eigen::Matrix3Xf cols(3, n);
    Eigen::Matrix<float, 4, Eigen::Dynamic, Eigen::RowMajor> cols_row_major(4, n);
    for (std::size_t i = 0; i < n; ++i) {
      for (std::size_t f = 0; f < 4; ++f) {
        const auto r = static_cast<Eigen::Index>(i), c = static_cast<Eigen::Index>(f);
        col(r, c) = row(r, c) = cols_row_major(c, r) = value(i, f);
        if (f < 3) cols(c, r) = value(i, f);
      }
    }
    const auto from_col = mvp::PointCloudView::from_rows(col);
    CHECK(from_col.point_stride() == 1);
    CHECK(from_col.field_stride() == n);
    check_fields(from_col, n, 4);
    check_fields(mvp::PointCloudView::from_rows(row), n, 4);
    const Eigen::Map<const Eigen::Matrix<float, Eigen::Dynamic, 4, Eigen::RowMajor>> map(
        row.data(), static_cast<Eigen::Index>(n), 4);
    check_fields(mvp::PointCloudView::from_rows(map), n, 4);
    check_fields(mvp::PointCloudView::from_rows(row.leftCols<3>()), n, 3);
    check_fields(mvp::PointCloudView::from_rows(col.middleRows(0, 5)), 5, 4);
    const auto from_cols = mvp::PointCloudView::from_cols(cols);
    CHECK(from_cols.point_stride() == 3);
    CHECK(from_cols.field_stride() == 1);
    check_fields(from_cols, n, 3);
    check_fields(mvp::PointCloudView::from_cols(cols_row_major), n, 4);
  }
  SUBCASE("a single point and an empty view") {
    const std::vector<float> d = {value(0, 0), value(0, 1), value(0, 2)};
    check_fields(mvp::PointCloudView::interleaved(d.data(), 1, 3), 1, 3);
    check_fields(mvp::PointCloudView(), 0, 3);
    check_fields(mvp::PointCloudView::interleaved(nullptr, 0, 4), 0, 4);
    // Empty Eigen matrices: a column-major N x F one with N = 0 has column stride 0.
    check_fields(mvp::PointCloudView::from_rows(Eigen::MatrixX3f(0, 3)), 0, 3);
    check_fields(mvp::PointCloudView::from_rows(Eigen::MatrixXf(0, 5)), 0, 5);
    check_fields(mvp::PointCloudView::from_cols(
                     Eigen::Matrix<float, 4, Eigen::Dynamic, Eigen::RowMajor>(4, 0)),
                 0, 4);
    CHECK_THROWS_AS(mvp::PointCloudView::from_rows(Eigen::MatrixXf(0, 2)), mvp::Error);
  }
}

TEST_CASE("PointCloudView rejects impossible layouts, naming the field") {
  const std::vector<float> d(64, 0.f);
  CHECK(message_of(d.data(), 4, 2, 2, 1).find("num_fields = 2") != std::string::npos);
  CHECK(message_of(nullptr, 4, 3, 3, 1).find("data is null for num_points = 4") !=
        std::string::npos);
  CHECK(message_of(d.data(), 4, 3, 3, 0).find("field_stride = 0") != std::string::npos);
  CHECK(message_of(d.data(), 4, 3, 0, 4).find("point_stride = 0") != std::string::npos);
  CHECK(message_of(d.data(), 4, 4, 3, 1).find("point_stride = 3 < num_fields = 4") !=
        std::string::npos);
  const std::size_t too_many = std::size_t(std::numeric_limits<mvp::PointIndex>::max()) + 1;
  CHECK(message_of(d.data(), too_many, 3, 3, 1).find("32-bit") != std::string::npos);
  // Valid corner cases: one point needs no point stride; structure of arrays has stride 1.
  CHECK(message_of(d.data(), 1, 3, 0, 1).empty());
  CHECK(message_of(d.data(), 4, 3, 1, 4).empty());
  CHECK(message_of(nullptr, 0, 3, 3, 1).empty());
}
