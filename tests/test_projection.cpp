// Batch projection (mvp::project_points): against a brute-force per-point loop on random clouds
// with bad points, on exact image borders under both pixel conventions, over every
// PointCloudView layout, with buffers reused across sweeps, and its error cases.
#include <doctest/doctest.h>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <cmath>
#include <limits>
#include <numbers>
#include <random>
#include <string>
#include <vector>

#include "mvp/camera/camera.hpp"
#include "mvp/camera/fisheye.hpp"
#include "mvp/camera/opencv.hpp"
#include "mvp/camera/pinhole.hpp"
#include "mvp/camera/projection.hpp"
#include "mvp/camera/rigid.hpp"

template class mvp::ProjectionBuffer<float>;
template class mvp::ProjectionBuffer<double>;
template struct mvp::Camera<mvp::Pinhole<float>>;
template struct mvp::Camera<mvp::Pinhole<double>>;
template struct mvp::Camera<mvp::OpenCvRadTan<float>>;
template struct mvp::Camera<mvp::OpenCvRadTan<double>>;
template struct mvp::Camera<mvp::Fisheye<float>>;
template struct mvp::Camera<mvp::Fisheye<double>>;
template class mvp::Rigid3<float>;
template class mvp::Rigid3<double>;

namespace {

using Xyz = std::array<float, 3>;

// Model factories: a plain pinhole, a distorted OpenCV camera (5 coefficients) and a fisheye
// that sees beyond 90 degrees (its model accepts points with z < 0, which the projection must
// still drop for depth <= 0).
template <class S>
struct PinholeRig {
  using Model = mvp::Pinhole<S>;
  static Model make() { return Model(S(1266.4), S(1266.4), S(816.3), S(491.5)); }
};
template <class S>
struct OpenCvRig {
  using Model = mvp::OpenCvRadTan<S>;
  static Model make() {
    return Model(S(1266.4), S(1266.4), S(816.3), S(491.5),
                 {S(-0.12), S(0.03), S(0.001), S(-0.0008), S(0.002)});
  }
};
template <class S>
struct FisheyeRig {
  using Model = mvp::Fisheye<S>;
  static Model make() {
    return Model(S(400), S(400), S(800), S(450), {S(0.01), S(-0.002), S(0), S(-0.0002)});
  }
};

// Lidar frame x right, y forward, z up (nuScenes LIDAR_TOP); camera x right, y down, z forward.
// The camera looks along lidar yaw `yaw` (0 = +x), tilted by `pitch` (rad), from `origin`.
template <class S>
mvp::Rigid3<S> cam_from_lidar(double yaw, double pitch, const mvp::Vec3d& origin) {
  const mvp::Vec3d forward(std::cos(yaw) * std::cos(pitch), std::sin(yaw) * std::cos(pitch),
                           std::sin(pitch));
  const mvp::Vec3d right(std::sin(yaw), -std::cos(yaw), 0);
  const mvp::Vec3d down = forward.cross(right);
  mvp::Mat3d R;
  R.row(0) = right.transpose();
  R.row(1) = down.transpose();
  R.row(2) = forward.transpose();
  return mvp::Rigid3<S>((R).cast<S>(), (-(R * origin)).cast<S>());
}

template <class Rig>
std::vector<mvp::Camera<typename Rig::Model>> make_rig() {
  using S = typename Rig::Model::Scalar;
  std::vector<mvp::Camera<typename Rig::Model>> cams;
  const double deg = std::numbers::pi / 180;
  cams.emplace_back(Rig::make(), cam_from_lidar<S>(90 * deg, 0, {0.0, 1.0, 1.5}),
                    mvp::ImageSize{1600, 900});
  cams.emplace_back(Rig::make(), cam_from_lidar<S>(35 * deg, -2 * deg, {0.5, 0.6, 1.5}),
                    mvp::ImageSize{1600, 900});
  cams.emplace_back(Rig::make(), cam_from_lidar<S>(-90 * deg, 3 * deg, {0.0, -1.0, 1.5}),
                    mvp::ImageSize{1280, 720});
  return cams;
}

// A random cloud around the sensor with the bad points a real sweep may hold: NaN and inf in
// any coordinate, huge finite values, the origin, points behind every camera.
std::vector<Xyz> random_cloud(unsigned seed, std::size_t n) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> xy(-60, 60), z(-4, 6), unit(0, 1);
  std::uniform_int_distribution<int> field(0, 2);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const float inf = std::numeric_limits<float>::infinity();
  std::vector<Xyz> pts(n);
  for (Xyz& p : pts) {
    p = {xy(rng), xy(rng), z(rng)};
    const float kind = unit(rng);
    if (kind < 0.03f)
      p[static_cast<std::size_t>(field(rng))] = nan;
    else if (kind < 0.05f)
      p[static_cast<std::size_t>(field(rng))] = inf;
    else if (kind < 0.06f)
      p[static_cast<std::size_t>(field(rng))] = -inf;
    else if (kind < 0.07f)
      p[static_cast<std::size_t>(field(rng))] = 1e30f;
    else if (kind < 0.075f)
      p = {0, 0, 0};
    else if (kind < 0.2f)
      p = {xy(rng) * 0.05f, xy(rng) * 0.05f, z(rng) * 0.2f};  // close
  }
  return pts;
}

// The brute-force oracle: one point at a time through Rigid3 and the model, the in-image test
// written out here.
template <class Convention, class M>
struct Oracle {
  using S = typename M::Scalar;
  std::vector<mvp::ProjectedPoint<S>> kept;
  mvp::CameraProjectionStats stats;
  std::size_t non_finite = 0;
  std::size_t near_border = 0;  // kept or dropped within 1e-3 px of an image border

  Oracle(const std::vector<Xyz>& pts, const mvp::Camera<M>& cam) {
    const double first = Convention::first;
    const double w = cam.size.width, h = cam.size.height;
    for (std::size_t i = 0; i < pts.size(); ++i) {
      const auto [x, y, z] = pts[i];
      if (!std::isfinite(x) || !std::isfinite(y) || !std::isfinite(z)) {
        ++non_finite;
        continue;
      }
      const mvp::Vec3<S> p_cam = cam.cam_from_lidar * mvp::Vec3f(x, y, z);
      const auto uv = cam.model.project(p_cam);
      // Depth z <= 0 counts as rejected for every model (fisheye could project it).
      if (!uv || !(p_cam.z() > 0)) {
        ++stats.rejected_by_model;
        continue;
      }
      const double u = double(uv->x()), v = double(uv->y());
      const bool in = p_cam.z() > 0 && u >= first && u < w && v >= first && v < h;
      const double border =
          std::min({std::abs(u - first), std::abs(u - w), std::abs(v - first), std::abs(v - h)});
      near_border += border < 1e-3;
      if (in)
        kept.push_back({static_cast<mvp::PointIndex>(i), uv->x(), uv->y(), p_cam.z()});
      else
        ++stats.outside_image;
    }
    stats.in_image = kept.size();
  }
};

template <class S>
void check_equal(const mvp::ProjectionBuffer<S>& got,
                 const std::vector<mvp::ProjectedPoint<S>>& want) {
  REQUIRE(got.size() == want.size());
  CHECK(got.points().size() == want.size());
  for (std::size_t k = 0; k < want.size(); ++k) {
    CAPTURE(k);
    CHECK(got[k].index == want[k].index);
    CHECK(got[k].u == want[k].u);
    CHECK(got[k].v == want[k].v);
    CHECK(got[k].depth == want[k].depth);
  }
}

void check_stats(const mvp::CameraProjectionStats& got, const mvp::CameraProjectionStats& want) {
  CHECK(got.in_image == want.in_image);
  CHECK(got.rejected_by_model == want.rejected_by_model);
  CHECK(got.outside_image == want.outside_image);
}

// Projects `pts` (interleaved x y z intensity) and compares every camera with the oracle.
template <class Convention, class M>
void check_against_oracle(const std::vector<Xyz>& pts, const std::vector<mvp::Camera<M>>& cams,
                          std::vector<mvp::ProjectionBuffer<typename M::Scalar>>& bufs) {
  std::vector<float> xyzi;
  for (const Xyz& p : pts) xyzi.insert(xyzi.end(), {p[0], p[1], p[2], 7.f});
  const auto view = mvp::PointCloudView::interleaved(xyzi.data(), pts.size(), 4);
  const std::size_t bad = mvp::project_points<Convention>(view, cams, bufs);
  REQUIRE(bufs.size() == cams.size());
  for (std::size_t c = 0; c < cams.size(); ++c) {
    CAPTURE(c);
    const Oracle<Convention, M> want(pts, cams[c]);
    // A different rounding order (FMA) could move a point across a border; the fixed seeds
    // here have none within 1e-3 px, so the comparison below is exact.
    CHECK(want.near_border == 0);
    CHECK(bad == want.non_finite);
    check_equal(bufs[c], want.kept);
    check_stats(bufs[c].stats(), want.stats);
    CHECK(bufs[c].stats().in_image + bufs[c].stats().rejected_by_model +
              bufs[c].stats().outside_image + bad ==
          pts.size());
  }
}

}  // namespace

#define MVP_RIGS                                                                                 \
  PinholeRig<float>, PinholeRig<double>, OpenCvRig<float>, OpenCvRig<double>, FisheyeRig<float>, \
      FisheyeRig<double>

TEST_CASE_TEMPLATE("project_points equals a per-point loop on random clouds with bad points", Rig,
                   MVP_RIGS) {
  using M = typename Rig::Model;
  using S = typename M::Scalar;
  const auto cams = make_rig<Rig>();
  for (const unsigned seed : {1u, 2u, 3u}) {
    CAPTURE(seed);
    const auto pts = random_cloud(seed, 6000);
    std::vector<mvp::ProjectionBuffer<S>> bufs;
    check_against_oracle<mvp::StandardPixels>(pts, cams, bufs);
    check_against_oracle<mvp::ReferencePixels>(pts, cams, bufs);
    // The oracle must have something to compare: every camera keeps points, and the cloud
    // holds all the kinds of rejected points.
    mvp::project_points(mvp::PointCloudView::from_cols(Eigen::Map<const Eigen::Matrix3Xf>(
                            pts[0].data(), 3, static_cast<Eigen::Index>(pts.size()))),
                        cams, bufs);
    for (const auto& b : bufs) {
      CHECK(b.size() > 100);
      // The wide fisheye sees nearly everything in front of it; the others miss a lot.
      CHECK(b.stats().outside_image > (std::is_same_v<M, mvp::Fisheye<S>> ? 10u : 100u));
      CHECK(b.stats().rejected_by_model > 1000);  // behind the camera
    }
  }
}

// project_points works on blocks of 8 lanes inside stretches of 256 points (PointBlock): every
// length around those sizes, bad points included, must equal the per-point oracle bit for bit,
// and the lanes past the sweep's end must never be kept.
TEST_CASE_TEMPLATE("project_points equals a per-point loop for every length around its blocks", Rig,
                   MVP_RIGS) {
  using S = typename Rig::Model::Scalar;
  const auto cams = make_rig<Rig>();
  const auto all = random_cloud(31, 1100);
  std::vector<mvp::ProjectionBuffer<S>> bufs;
  std::size_t kept = 0;
  for (const std::size_t n :
       {1u, 2u, 7u, 8u, 9u, 15u, 17u, 255u, 256u, 257u, 263u, 511u, 513u, 1033u, 1100u}) {
    CAPTURE(n);
    const std::vector<Xyz> pts(all.begin(), all.begin() + static_cast<long>(n));
    check_against_oracle<mvp::StandardPixels>(pts, cams, bufs);
    check_against_oracle<mvp::ReferencePixels>(pts, cams, bufs);
    for (const auto& b : bufs) kept += b.size();
  }
  CHECK(kept > 1000);  // the comparison had projections to compare
}

TEST_CASE_TEMPLATE("project_points with a pinhole matches u = fx X / Z + cx computed in double", S,
                   float, double) {
  const auto cams = make_rig<PinholeRig<S>>();
  const auto pts = random_cloud(7, 6000);
  std::vector<float> xyz;
  for (const Xyz& p : pts) xyz.insert(xyz.end(), p.begin(), p.end());
  std::vector<mvp::ProjectionBuffer<S>> bufs;
  mvp::project_points(mvp::PointCloudView::interleaved(xyz.data(), pts.size(), 3), cams, bufs);
  const double tol_px = std::is_same_v<S, float> ? 2e-3 : 1e-8;
  for (std::size_t c = 0; c < cams.size(); ++c) {
    const mvp::Mat3d R = cams[c].cam_from_lidar.rotation().template cast<double>();
    const mvp::Vec3d t = cams[c].cam_from_lidar.translation().template cast<double>();
    const double W = cams[c].size.width, H = cams[c].size.height;
    std::vector<mvp::PointIndex> want;
    std::size_t ambiguous = 0;
    for (std::size_t i = 0; i < pts.size(); ++i) {
      const double px = pts[i][0], py = pts[i][1], pz = pts[i][2];
      if (!std::isfinite(px) || !std::isfinite(py) || !std::isfinite(pz)) continue;
      double X = t(0), Y = t(1), Z = t(2);
      for (int k = 0; k < 3; ++k) {
        X += R(0, k) * pts[i][static_cast<std::size_t>(k)];
        Y += R(1, k) * pts[i][static_cast<std::size_t>(k)];
        Z += R(2, k) * pts[i][static_cast<std::size_t>(k)];
      }
      if (!(Z > 0)) continue;
      const double u = 1266.4 * X / Z + 816.3, v = 1266.4 * Y / Z + 491.5;
      const double border = std::min({std::abs(u), std::abs(u - W), std::abs(v), std::abs(v - H)});
      if (border < 0.01) {
        ++ambiguous;
        continue;
      }
      if (u >= 0 && u < W && v >= 0 && v < H) want.push_back(static_cast<mvp::PointIndex>(i));
    }
    CHECK(ambiguous == 0);
    REQUIRE(bufs[c].size() == want.size());
    for (std::size_t k = 0; k < want.size(); ++k) {
      const auto& q = bufs[c][k];
      REQUIRE(q.index == want[k]);
      const auto& p = pts[static_cast<std::size_t>(q.index)];
      const mvp::Vec3d p_cam = R * mvp::Vec3d(p[0], p[1], p[2]) + t;
      CHECK(std::abs(double(q.u) - (1266.4 * p_cam.x() / p_cam.z() + 816.3)) <= tol_px);
      CHECK(std::abs(double(q.v) - (1266.4 * p_cam.y() / p_cam.z() + 491.5)) <= tol_px);
      CHECK(std::abs(double(q.depth) - p_cam.z()) <= tol_px * 1e-2 * (1 + p_cam.z()));
    }
  }
}

// Pinhole f = 64, c = (32, 16), image 64 x 32, camera = lidar frame: u = 64 x / z + 32 and
// v = 64 y / z + 16 are exact for the dyadic coordinates below, so points land exactly on the
// borders u = 0, 1, W and v = 0, 1, H and a 2^-16 px step either side.
TEST_CASE_TEMPLATE("project_points keeps exactly the documented border pixels", S, float, double) {
  const double e = std::ldexp(1.0, -16);
  const std::vector<double> us = {-e, 0, e, 0.5, 1 - e, 1, 1 + e, 31.25, 64 - e, 64, 64 + e};
  const std::vector<double> vs = {-e, 0, e, 1 - e, 1, 1 + e, 17.5, 32 - e, 32, 32 + e};
  std::vector<float> xyz;
  struct Want {
    double u, v, z;
  };
  std::vector<Want> placed;
  for (const double z : {1.0, 2.0, 0.0, -1.0}) {
    for (const double u : us) {
      for (const double v : vs) {
        const double x = (u - 32) / 64 * z, y = (v - 16) / 64 * z;
        REQUIRE(double(float(x)) == x);  // exactly representable
        REQUIRE(double(float(y)) == y);
        xyz.insert(xyz.end(), {float(x), float(y), float(z)});
        placed.push_back({u, v, z});
      }
    }
  }
  const mvp::Camera<mvp::Pinhole<S>> cam(mvp::Pinhole<S>(S(64), S(64), S(32), S(16)),
                                         mvp::Rigid3<S>(), mvp::ImageSize{64, 32});
  std::vector<mvp::ProjectionBuffer<S>> bufs(1);
  const auto view = mvp::PointCloudView::interleaved(xyz.data(), placed.size(), 3);

  // StandardPixels: 0 <= u < W, 0 <= v < H. ReferencePixels (tianweiy/MVP): pixel floor(u),
  // kept iff 0 < floor(u) < W and 0 < floor(v) < H.
  const auto standard = [](const Want& w) {
    return w.z > 0 && w.u >= 0 && w.u < 64 && w.v >= 0 && w.v < 32;
  };
  const auto reference = [](const Want& w) {
    const double fu = std::floor(w.u), fv = std::floor(w.v);
    return w.z > 0 && fu > 0 && fu < 64 && fv > 0 && fv < 32;
  };
  for (const bool ref : {false, true}) {
    CAPTURE(ref);
    if (ref)
      mvp::project_points<mvp::ReferencePixels>(view, std::span(&cam, 1), std::span(bufs));
    else
      mvp::project_points<mvp::StandardPixels>(view, std::span(&cam, 1), std::span(bufs));
    std::size_t k = 0, behind = 0;
    for (std::size_t i = 0; i < placed.size(); ++i) {
      behind += !(placed[i].z > 0);
      if (!(ref ? reference(placed[i]) : standard(placed[i]))) continue;
      CAPTURE(placed[i].u);
      CAPTURE(placed[i].v);
      REQUIRE(k < bufs[0].size());
      CHECK(bufs[0][k].index == static_cast<mvp::PointIndex>(i));
      CHECK(double(bufs[0][k].u) == placed[i].u);
      CHECK(double(bufs[0][k].v) == placed[i].v);
      CHECK(double(bufs[0][k].depth) == placed[i].z);
      ++k;
    }
    CHECK(bufs[0].size() == k);
    // For each of the 2 positive depths: standard keeps u in {0, e, 0.5, 1-e, 1, 1+e, 31.25,
    // 64-e} (8) and v in {0, e, 1-e, 1, 1+e, 17.5, 32-e} (7); reference keeps u in {1, 1+e,
    // 31.25, 64-e} (4) and v in {1, 1+e, 17.5, 32-e} (4).
    CHECK(k == (ref ? 2u * 4 * 4 : 2u * 8 * 7));
    CHECK(bufs[0].stats().in_image == k);
    CHECK(bufs[0].stats().rejected_by_model == behind);  // z = 0 and z < 0
    CHECK(bufs[0].stats().outside_image == placed.size() - behind - k);
  }
}

TEST_CASE_TEMPLATE("project_points reads every PointCloudView layout alike", Rig, MVP_RIGS) {
  using S = typename Rig::Model::Scalar;
  const auto cams = make_rig<Rig>();
  const auto pts = random_cloud(11, 3000);
  const auto n = static_cast<Eigen::Index>(pts.size());
  const float nan = std::numeric_limits<float>::quiet_NaN();

  std::vector<mvp::ProjectionBuffer<S>> want;
  std::vector<float> interleaved;
  for (const Xyz& p : pts) interleaved.insert(interleaved.end(), {p[0], p[1], p[2], 0.5f});
  const std::size_t want_bad = mvp::project_points(
      mvp::PointCloudView::interleaved(interleaved.data(), pts.size(), 4), cams, want);
  const Oracle<mvp::StandardPixels, typename Rig::Model> oracle(pts, cams[0]);
  check_equal(want[0], oracle.kept);

  // Padded records: 4 fields in records of 7 floats, the padding NaN (must never be read).
  std::vector<float> padded;
  for (const Xyz& p : pts) padded.insert(padded.end(), {p[0], p[1], p[2], 0.5f, nan, nan, nan});
  // Column-major N x 4 (one point per row, fields contiguous per column).
  Eigen::MatrixXf col_major(n, 4);
  // Row-major N x 5 behind an Eigen::Map, and its first 3 columns as a block.
  std::vector<float> row_storage;
  for (const Xyz& p : pts) row_storage.insert(row_storage.end(), {p[0], p[1], p[2], 1.f, 2.f});
  const Eigen::Map<const Eigen::Matrix<float, Eigen::Dynamic, 5, Eigen::RowMajor>> row_major(
      row_storage.data(), n, 5);
  // 3 x N, one point per column.
  Eigen::Matrix3Xf cols(3, n);
  for (Eigen::Index i = 0; i < n; ++i) {
    const Xyz& p = pts[static_cast<std::size_t>(i)];
    col_major.row(i) << p[0], p[1], p[2], 0.5f;
    cols.col(i) << p[0], p[1], p[2];
  }

  const std::vector<std::pair<std::string, mvp::PointCloudView>> views = {
      {"padded", mvp::PointCloudView(padded.data(), pts.size(), 4, 7)},
      {"column-major MatrixXf", mvp::PointCloudView::from_rows(col_major)},
      {"row-major Map", mvp::PointCloudView::from_rows(row_major)},
      {"row-major block", mvp::PointCloudView::from_rows(row_major.leftCols<3>())},
      {"Matrix3Xf", mvp::PointCloudView::from_cols(cols)},
  };
  for (const auto& entry : views) {  // no structured binding: CAPTURE's lambda (Clang 14)
    const std::string& name = entry.first;
    const mvp::PointCloudView& view = entry.second;
    CAPTURE(name);
    REQUIRE(view.size() == pts.size());
    for (std::size_t i = 0; i < pts.size(); i += 97) {
      const mvp::Vec3f p = view.xyz(i);
      for (int k = 0; k < 3; ++k) {
        const float a = p(k), b = pts[i][static_cast<std::size_t>(k)];
        CHECK(((a == b) || (std::isnan(a) && std::isnan(b))));
      }
    }
    std::vector<mvp::ProjectionBuffer<S>> got;
    CHECK(mvp::project_points(view, cams, got) == want_bad);
    for (std::size_t c = 0; c < cams.size(); ++c) {
      CAPTURE(c);
      check_equal(got[c], std::vector<mvp::ProjectedPoint<S>>(want[c].points().begin(),
                                                              want[c].points().end()));
      check_stats(got[c].stats(), want[c].stats());
    }
  }
}

TEST_CASE_TEMPLATE("ProjectionBuffer keeps its storage across sweeps", Rig, MVP_RIGS) {
  using M = typename Rig::Model;
  using S = typename M::Scalar;
  const auto cams = make_rig<Rig>();
  const auto big = random_cloud(21, 5000), same = random_cloud(22, 5000),
             small = random_cloud(23, 1200);
  std::vector<mvp::ProjectionBuffer<S>> bufs;
  check_against_oracle<mvp::StandardPixels>(big, cams, bufs);
  std::vector<std::size_t> capacity;
  std::vector<const mvp::ProjectedPoint<S>*> data;
  for (const auto& b : bufs) {
    CHECK(b.capacity() >= big.size());
    capacity.push_back(b.capacity());
    data.push_back(b.points().data());
  }
  // A sweep of equal size, then a smaller one, then an empty one: no reallocation, and the
  // results are those of the new sweep only.
  for (const auto* next : {&same, &small}) {
    check_against_oracle<mvp::StandardPixels>(*next, cams, bufs);
    for (std::size_t c = 0; c < bufs.size(); ++c) {
      CHECK(bufs[c].capacity() == capacity[c]);
      CHECK(bufs[c].points().data() == data[c]);
    }
  }
  std::vector<mvp::ProjectionBuffer<S>> spans_bufs(cams.size());
  for (auto& b : spans_bufs) b.reserve(5000);
  const auto* before = spans_bufs[1].points().data();
  std::vector<float> xyz;
  for (const Xyz& p : big) xyz.insert(xyz.end(), p.begin(), p.end());
  mvp::project_points(mvp::PointCloudView::interleaved(xyz.data(), big.size(), 3),
                      std::span<const mvp::Camera<M>>(cams),
                      std::span<mvp::ProjectionBuffer<S>>(spans_bufs));
  CHECK(spans_bufs[1].points().data() == before);  // reserve() pre-sized the first sweep
  const auto kept = Oracle<mvp::StandardPixels, M>(big, cams[1]).kept;
  check_equal(spans_bufs[1], kept);
  // The storage is left uninitialised (no zero fill); growing it, copying and moving the
  // buffer keep the projections and their statistics.
  REQUIRE(!kept.empty());
  spans_bufs[1].reserve(20000);
  CHECK(spans_bufs[1].capacity() >= 20000);
  check_equal(spans_bufs[1], kept);
  mvp::ProjectionBuffer<S> copy(spans_bufs[1]);
  check_equal(copy, kept);
  CHECK(copy.points().data() != spans_bufs[1].points().data());
  CHECK(copy.stats() == spans_bufs[1].stats());
  copy = spans_bufs[0];
  CHECK(copy.size() == spans_bufs[0].size());
  copy = spans_bufs[1];
  const mvp::ProjectionBuffer<S> moved(std::move(copy));
  check_equal(moved, kept);
  CHECK(moved.stats() == spans_bufs[1].stats());
}

TEST_CASE_TEMPLATE("project_points: buffer count, zero cameras, empty cloud", S, float, double) {
  const auto cams = make_rig<PinholeRig<S>>();
  const auto pts = random_cloud(31, 500);
  std::vector<float> xyz;
  for (const Xyz& p : pts) xyz.insert(xyz.end(), p.begin(), p.end());
  const auto view = mvp::PointCloudView::interleaved(xyz.data(), pts.size(), 3);
  const Oracle<mvp::StandardPixels, mvp::Pinhole<S>> oracle(pts, cams[0]);
  REQUIRE(oracle.non_finite > 0);

  SUBCASE("mismatched buffer count") {
    for (const std::size_t n : {0u, 2u, 4u}) {
      std::vector<mvp::ProjectionBuffer<S>> bufs(n);
      std::string msg;
      try {
        mvp::project_points(view, std::span<const mvp::Camera<mvp::Pinhole<S>>>(cams),
                            std::span<mvp::ProjectionBuffer<S>>(bufs));
      } catch (const mvp::Error& err) {
        msg = err.what();
      }
      CHECK(msg.find(std::to_string(n) + " output buffers for 3 cameras") != std::string::npos);
    }
  }
  SUBCASE("zero cameras: only counts the non-finite points") {
    const std::vector<mvp::Camera<mvp::Pinhole<S>>> none;
    std::vector<mvp::ProjectionBuffer<S>> bufs;
    CHECK(mvp::project_points(view, none, bufs) == oracle.non_finite);
    CHECK(bufs.empty());
    CHECK(mvp::project_points(view, std::span<const mvp::Camera<mvp::Pinhole<S>>>(),
                              std::span<mvp::ProjectionBuffer<S>>()) == oracle.non_finite);
  }
  SUBCASE("empty cloud clears the previous sweep") {
    std::vector<mvp::ProjectionBuffer<S>> bufs;
    mvp::project_points(view, cams, bufs);
    REQUIRE(bufs[0].size() == oracle.kept.size());
    REQUIRE(!bufs[0].empty());
    for (const mvp::PointCloudView& empty :
         {mvp::PointCloudView(), mvp::PointCloudView::interleaved(nullptr, 0, 4)}) {
      CHECK(mvp::project_points(empty, cams, bufs) == 0);
      for (const auto& b : bufs) {
        CHECK(b.empty());
        CHECK(b.points().empty());
        CHECK(b.stats().in_image == 0);
        CHECK(b.stats().rejected_by_model == 0);
        CHECK(b.stats().outside_image == 0);
      }
    }
  }
  SUBCASE("the vector overload sizes the buffers") {
    std::vector<mvp::ProjectionBuffer<S>> bufs(7);
    mvp::project_points(view, cams, bufs);
    CHECK(bufs.size() == cams.size());
    check_equal(bufs[0], oracle.kept);
  }
}

TEST_CASE("Camera rejects a bad image size") {
  const mvp::Pinholef m(100, 100, 50, 50);
  for (const mvp::ImageSize s : {mvp::ImageSize{0, 10}, mvp::ImageSize{10, -1},
                                 mvp::ImageSize{40000, 10}, mvp::ImageSize{10, 32769}}) {
    std::string msg;
    try {
      (void)mvp::Camera<mvp::Pinholef>(m, mvp::Rigid3f(), s);
    } catch (const mvp::Error& e) {
      msg = e.what();
    }
    CHECK(msg.find("image size " + std::to_string(s.width) + "x" + std::to_string(s.height)) !=
          std::string::npos);
  }
  CHECK_NOTHROW((void)mvp::Camera<mvp::Pinholef>(m, mvp::Rigid3f(), {32768, 32768}));
}

TEST_CASE("a finite point whose camera-frame depth overflows float is not kept") {
  // Camera looking up 45 degrees along lidar +y: z_cam = (y + z) / sqrt(2) overflows to +inf
  // for y = z = 3e38 in float; such a point must not land on the principal point.
  const double deg = std::numbers::pi / 180;
  const std::vector<mvp::Camera<mvp::Pinholef>> pin = {
      {mvp::Pinholef(1000, 1000, 800, 450), cam_from_lidar<float>(90 * deg, 45 * deg, {0, 0, 0}),
       mvp::ImageSize{1600, 900}}};
  const std::vector<mvp::Camera<mvp::OpenCvRadTanf>> ocv = {
      {mvp::OpenCvRadTanf(1000, 1000, 800, 450, {-0.1f, 0.f, 0.f, 0.f}),
       cam_from_lidar<float>(90 * deg, 45 * deg, {0, 0, 0}), mvp::ImageSize{1600, 900}}};
  const std::vector<float> xyz = {0, 3e38f, 3e38f, 0, 10, 10};
  const auto view = mvp::PointCloudView::interleaved(xyz.data(), 2, 3);
  REQUIRE(std::isinf((pin[0].cam_from_lidar * mvp::Vec3f(0, 3e38f, 3e38f)).z()));
  std::vector<mvp::ProjectionBuffer<float>> a, b;
  CHECK(mvp::project_points(view, pin, a) == 0);
  CHECK(mvp::project_points(view, ocv, b) == 0);
  for (const auto* bufs : {&a, &b}) {
    REQUIRE(bufs->at(0).size() == 1);
    CHECK(bufs->at(0)[0].index == 1);
    CHECK(bufs->at(0).stats().rejected_by_model == 1);
  }
}
