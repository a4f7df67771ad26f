// The policy lists (core/type_list.hpp) and AnyModel (camera/any_model.hpp): names come from the
// lists in order and choose by name; AnyModel projects and unprojects exactly as the model it
// holds; a rig of AnyModel cameras projects, and generates, camera by camera, exactly as the
// concrete models do over that camera alone.
#include <doctest/doctest.h>

#include <algorithm>
#include <map>
#include <random>
#include <string>
#include <vector>

#include "mvp/camera/any_model.hpp"
#include "mvp/camera/projection.hpp"
#include "mvp/completion/strategies.hpp"
#include "mvp/core/type_list.hpp"
#include "mvp/generator/generator.hpp"
#include "mvp/sampling/samplers.hpp"
#include "support/files.hpp"
#include "support/synthetic.hpp"

template class mvp::AnyModel<float>;
template class mvp::AnyModel<double>;

namespace {

struct A {
  static constexpr std::string_view name = "a";
};
struct B {
  static constexpr std::string_view name = "b";
};

// One camera of each model, looking along lidar +x (camera z), 640x480.
template <class S>
std::vector<mvp::Camera<mvp::AnyModel<S>>> mixed_rig() {
  mvp::Mat3<S> R;
  R << 0, -1, 0, 0, 0, -1, 1, 0, 0;
  const mvp::Rigid3<S> front(R, mvp::Vec3<S>(S(0.1), S(-0.2), S(0.3)));
  mvp::Mat3<S> yaw;  // the same camera turned by 30 degrees about lidar z
  const S c = std::cos(S(0.5236)), s = std::sin(S(0.5236));
  yaw << c, -s, 0, s, c, 0, 0, 0, 1;
  const mvp::Rigid3<S> left(R * yaw.transpose(), mvp::Vec3<S>::Zero());
  const mvp::ImageSize size{640, 480};
  std::vector<mvp::Camera<mvp::AnyModel<S>>> rig;
  rig.emplace_back(mvp::Pinhole<S>(400, 410, 320, 240), front, size);
  rig.emplace_back(mvp::OpenCvRadTan<S>(400, 400, 321, 239, {S(-0.1), S(0.02), S(1e-3), S(-1e-3)}),
                   left, size);
  rig.emplace_back(mvp::Fisheye<S>(300, 300, 320, 240, {S(0.02), S(-0.01), S(0.002), S(0)}),
                   left.inverse() * front, size);
  return rig;
}

}  // namespace

TEST_CASE("type lists: names in order, choice by name, joined names") {
  using L = mvp::TypeList<A, B>;
  static_assert(L::size == 2);
  static_assert(mvp::type_names<L>()[0] == "a" && mvp::type_names<L>()[1] == "b");
  CHECK(mvp::joined_names<L>() == "a, b");
  CHECK(mvp::joined_names<L>(" | ") == "a | b");
  std::string seen;
  mvp::for_each_type<L>([&]<class T>() { seen += T::name; });
  CHECK(seen == "ab");
  std::string chosen;
  CHECK(mvp::visit_by_name<L>("b", [&]<class T>() { chosen = T::name; }));
  CHECK(chosen == "b");
  CHECK_FALSE(mvp::visit_by_name<L>("c", [&]<class T>() { chosen = "wrong"; }));
  CHECK(chosen == "b");
}

// Names that users type (--depth, --sampler, calib.json "model"): unique, snake_case, and the
// ones released so far still there, so that adding a policy needs no edit here.
template <class List>
void check_names(std::initializer_list<std::string_view> released) {
  const auto names = mvp::type_names<List>();
  for (std::size_t i = 0; i < names.size(); ++i) {
    CAPTURE(names[i]);
    CHECK(!names[i].empty());
    CHECK(names[i].find_first_not_of("abcdefghijklmnopqrstuvwxyz0123456789_") == names[i].npos);
    for (std::size_t j = 0; j < i; ++j) CHECK(names[j] != names[i]);
  }
  for (const std::string_view name : released) {
    CAPTURE(name);
    CHECK(std::find(names.begin(), names.end(), name) != names.end());
  }
}

TEST_CASE("the policy lists name the tool's choices") {
  check_names<mvp::DepthStrategies>(
      {"nearest", "knn_idw", "bilinear", "foreground", "foreground_bilinear", "object"});
  check_names<mvp::MaskSamplers>({"uniform", "stratified"});
  check_names<mvp::CameraModels<float>>({"pinhole", "opencv", "fisheye"});
  CHECK(mvp::type_names<mvp::CameraModels<double>>() ==
        mvp::type_names<mvp::CameraModels<float>>());
  // Foreground's name is built from its inner strategy's.
  static_assert(mvp::Foreground<mvp::KnnInverseDistance>::name == "foreground_knn_idw");
  // Shared options reach every strategy that has them, through wrappers too.
  const auto fg = mvp::make_depth_strategy<mvp::ForegroundBilinear>({.max_pixel_distance = 7});
  CHECK(fg.inner.max_pixel_distance == 7);
  CHECK(mvp::make_depth_strategy<mvp::NearestDepth>({.max_pixel_distance = 3}).max_pixel_distance ==
        3);
  CHECK(mvp::test::error_message([] {
          (void)mvp::make_depth_strategy<mvp::NearestDepth>({.max_pixel_distance = -1});
        }).find("max_pixel_distance = -1") != std::string::npos);
  const auto st = mvp::make_sampler<mvp::StratifiedSampler>({.count = 9, .pad = true});
  CHECK(st.count == 9);
  CHECK(st.pad);
}

TEST_CASE_TEMPLATE("AnyModel equals the model it holds, bit for bit", S, float, double) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> xy(-4, 4), z(0.5, 30);
  for (const auto& cam : mixed_rig<S>()) {
    CAPTURE(cam.model.model_name());
    cam.model.visit([&](const auto& model) {
      for (int i = 0; i < 2000; ++i) {
        const mvp::Vec3<S> p(S(xy(rng)), S(xy(rng)), S(z(rng)));
        const auto a = cam.model.project(p), b = model.project(p);
        REQUIRE(a.has_value() == b.has_value());
        if (!a) continue;
        CHECK(*a == *b);
        const auto ua = cam.model.unproject(*a, p.z()), ub = model.unproject(*b, p.z());
        REQUIRE(ua.has_value() == ub.has_value());
        if (ua) CHECK(*ua == *ub);
      }
    });
    // cast keeps the held model.
    const auto other = cam.model.template cast<double>();
    CHECK(other.model_name() == cam.model.model_name());
  }
}

TEST_CASE("AnyModel::from_name builds the named model or names what is wrong") {
  const std::vector<double> none, four{0.1, 0.01, 0, 0}, three{1, 2, 3};
  CHECK(mvp::AnyModeld::from_name("pinhole", 500, 500, 320, 240, none).model_name() == "pinhole");
  CHECK(mvp::AnyModeld::from_name("opencv", 500, 500, 320, 240, four).model_name() == "opencv");
  CHECK(mvp::AnyModeld::from_name("fisheye", 500, 500, 320, 240, four).model_name() == "fisheye");
  const std::string unknown =
      mvp::test::error_message([&] { mvp::AnyModeld::from_name("kb8", 1, 1, 0, 0, none); });
  CHECK(unknown.find("'kb8'") != std::string::npos);
  CHECK(unknown.find("pinhole, opencv, fisheye") != std::string::npos);
  CHECK(mvp::test::error_message([&] {
          mvp::AnyModeld::from_name("opencv", 500, 500, 320, 240, three);
        }).find("3 distortion coefficients") != std::string::npos);
  CHECK(mvp::test::error_message([&] {
          mvp::AnyModeld::from_name("pinhole", 500, 500, 320, 240, four);
        }).find("a pinhole takes none") != std::string::npos);
}

TEST_CASE_TEMPLATE("a mixed rig projects camera by camera exactly as the concrete models", S, float,
                   double) {
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<float> u(-40, 40);
  std::vector<float> pts;
  for (int i = 0; i < 5000; ++i) pts.insert(pts.end(), {u(rng), u(rng), u(rng) / 8, 1});
  const auto cloud = mvp::PointCloudView::interleaved(pts.data(), pts.size() / 4, 4);
  const auto rig = mixed_rig<S>();
  std::vector<mvp::ProjectionBuffer<S>> mixed;
  mvp::project_points(cloud, rig, mixed);
  for (std::size_t c = 0; c < rig.size(); ++c) {
    rig[c].model.visit([&](const auto& model) {
      using M = std::decay_t<decltype(model)>;
      const std::vector<mvp::Camera<M>> one{{model, rig[c].cam_from_lidar, rig[c].size}};
      std::vector<mvp::ProjectionBuffer<S>> single;
      mvp::project_points(cloud, one, single);
      REQUIRE(single[0].size() == mixed[c].size());
      CHECK(single[0].size() > 20);  // every camera sees part of the cloud
      for (std::size_t i = 0; i < single[0].size(); ++i) {
        CHECK(single[0][i].index == mixed[c][i].index);
        CHECK(single[0][i].u == mixed[c][i].u);
        CHECK(single[0][i].v == mixed[c][i].v);
        CHECK(single[0][i].depth == mixed[c][i].depth);
      }
    });
  }
}

TEST_CASE_TEMPLATE(
    "a mixed rig generates, camera by camera, exactly what a single-model "
    "generator gives over that camera alone",
    S, float, double) {
  // A cloud around the rig and two overlapping masks per camera.
  std::mt19937_64 rng(12);
  std::uniform_real_distribution<float> xy(-30, 30), z(-2, 4);
  std::vector<float> pts;
  for (int i = 0; i < 40000; ++i) pts.insert(pts.end(), {xy(rng), xy(rng), z(rng), 0.5f});
  const auto cloud = mvp::PointCloudView::interleaved(pts.data(), pts.size() / 4, 4);
  const auto rig = mixed_rig<S>();
  std::vector<mvp::Detection> detections;
  for (int c = 0; c < int(rig.size()); ++c) {
    const mvp::ImageSize size = rig[std::size_t(c)].size;
    detections.push_back(
        {c, c, 0.9f - 0.1f * float(c), mvp::test::rect_mask(size, 60, 50, 330, 300)});
    detections.push_back({c, 5 + c, 0.5f, mvp::test::rect_mask(size, 250, 180, 600, 460)});
  }
  const mvp::GeneratorConfig config{.seed = 11, .paint_merge = mvp::PaintMerge::max};
  const mvp::UniformSampler sampler(25);
  const mvp::VirtualPointGenerator<mvp::AnyModel<S>, mvp::UniformSampler, mvp::ForegroundNearest>
      mixed_generator(sampler, {}, config);
  mvp::GeneratorWorkspace<S> ws;
  mvp::GeneratorOutput<S> mixed;
  mixed_generator.generate(cloud, rig, detections, ws, mixed);

  // Per painted point, the max over the single-camera runs of their features (the max merge).
  const std::size_t K1 = mixed.feature_size();
  std::map<mvp::PointIndex, std::vector<float>> painted;
  std::size_t compared = 0;
  for (std::size_t c = 0; c < rig.size(); ++c) {
    CAPTURE(c);
    rig[c].model.visit([&](const auto& model) {
      using M = std::decay_t<decltype(model)>;
      const std::vector<mvp::Camera<M>> one{{model, rig[c].cam_from_lidar, rig[c].size}};
      // Detection d draws from stream(seed, d): the single run keeps every detection at its
      // index; those of the other cameras become empty masks (no points, no samples).
      std::vector<mvp::Detection> own = detections;
      for (mvp::Detection& d : own) {
        if (d.camera != int(c)) d.mask = mvp::MaskBuilder(rig[c].size).build();
        d.camera = 0;
      }
      const mvp::VirtualPointGenerator<M, mvp::UniformSampler, mvp::ForegroundNearest> single(
          sampler, {}, config);
      mvp::GeneratorWorkspace<S> single_ws;
      mvp::GeneratorOutput<S> o;
      single.generate(cloud, one, own, single_ws, o);

      std::vector<mvp::VirtualPoint<S>> from_mixed;
      for (const auto& vp : mixed.virtual_points)
        if (vp.camera == int(c)) from_mixed.push_back(vp);
      REQUIRE(from_mixed.size() == o.virtual_points.size());
      CHECK(o.virtual_points.size() > 40);  // both masks of every camera make points
      for (std::size_t i = 0; i < o.virtual_points.size(); ++i) {
        const auto &a = from_mixed[i], &b = o.virtual_points[i];
        CHECK(a.p_lidar == b.p_lidar);
        CHECK(a.uv == b.uv);
        CHECK(a.depth == b.depth);
        CHECK(a.pixel_distance == b.pixel_distance);
        CHECK(a.source == b.source);
        CHECK(a.detection == b.detection);
        CHECK(b.camera == 0);
      }
      compared += o.virtual_points.size();
      CHECK(mixed.camera_stats[c].in_image == o.camera_stats[0].in_image);
      CHECK(mixed.camera_stats[c].rejected_by_model == o.camera_stats[0].rejected_by_model);
      CHECK(mixed.camera_stats[c].outside_image == o.camera_stats[0].outside_image);
      for (std::size_t d = 0; d < detections.size(); ++d) {
        if (detections[d].camera != int(c)) continue;
        const auto &a = mixed.detection_stats[d], &b = o.detection_stats[d];
        CHECK(a.frustum_points == b.frustum_points);
        CHECK(a.frustum_removed == b.frustum_removed);
        CHECK(a.samples == b.samples);
        CHECK(a.virtual_points == b.virtual_points);
        CHECK(a.no_neighbor == b.no_neighbor);
      }
      for (std::size_t i = 0; i < o.painted_index.size(); ++i) {
        auto& f = painted[o.painted_index[i]];
        f.resize(K1, 0.f);
        const auto g = o.painted_feature(i);
        for (std::size_t k = 0; k < K1; ++k) f[k] = std::max(f[k], g[k]);
      }
    });
  }
  CHECK(compared == mixed.virtual_points.size());
  REQUIRE(mixed.painted_index.size() == painted.size());
  std::size_t i = 0;
  for (const auto& [index, f] : painted) {
    CHECK(mixed.painted_index[i] == index);
    const auto g = mixed.painted_feature(i++);
    CHECK(std::equal(f.begin(), f.end(), g.begin()));
  }
}
