// The generator on every real frame of data/ with its derived masks: the masks load as
// their tables say, the output invariants hold for every strategy, parity mode makes tau points
// per mask with points, seeds behave, and on the nuScenes frame the parity preset equals the
// brute-force reference rules.
#include <doctest/doctest.h>

#include <fstream>
#include <random>
#include <sstream>

#include "app/frame.hpp"
#include "mvp/completion/bilinear.hpp"
#include "mvp/completion/foreground.hpp"
#include "mvp/completion/knn_idw.hpp"
#include "mvp/completion/nearest.hpp"
#include "mvp/completion/object.hpp"
#include "mvp/generator/generator.hpp"
#include "mvp/generator/parity.hpp"
#include "mvp/sampling/stratified.hpp"
#include "mvp/sampling/uniform.hpp"
#include "support/data.hpp"
#include "support/invariants.hpp"
#include "support/reference_rules.hpp"

namespace {

struct TableRow {
  long value, box, pixels, u_min, v_min, u_max, v_max;
  std::string cls;
};

std::vector<TableRow> read_table(const std::filesystem::path& txt) {
  std::ifstream in(txt);
  REQUIRE(in);
  std::vector<TableRow> rows;
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream is(line);
    TableRow r;
    const bool ok = bool(is >> r.value >> r.box >> r.cls >> r.pixels >> r.u_min >> r.v_min >>
                         r.u_max >> r.v_max);
    REQUIRE(ok);
    rows.push_back(r);
  }
  return rows;
}

template <class Gen>
mvp::GeneratorOutput<float> run(const Gen& gen, const mvp::tools::Frame& f,
                                const std::vector<mvp::Camera<mvp::Pinholef>>& cams,
                                const std::vector<mvp::Detection>& dets) {
  mvp::GeneratorWorkspace<float> ws;
  mvp::GeneratorOutput<float> out;
  gen.generate(f.cloud.view(), cams, dets, ws, out);
  return out;
}

}  // namespace

TEST_CASE("derived masks load exactly as their tables describe them") {
  for (const auto& dir : mvp::test::all_frames()) {
    CAPTURE(dir.string());
    const auto frame = mvp::tools::load_frame(dir);
    const auto set = mvp::tools::load_derived_masks(frame, mvp::ClassList());
    std::size_t rows = 0;
    for (std::size_t c = 0; c < frame.calib.cameras.size(); ++c) {
      const auto table = read_table(dir / "masks_derived" / (frame.calib.cameras[c].name + ".txt"));
      rows += table.size();
      for (const TableRow& r : table) {
        const auto it = std::find_if(set.sources.begin(), set.sources.end(), [&](const auto& s) {
          return s.box_id == r.box &&
                 s.label.rfind(frame.calib.cameras[c].name + " ", 0) == 0;  // this camera's
        });
        if (it == set.sources.end()) continue;  // a skipped class
        const mvp::Detection& d = set.detections[std::size_t(it - set.sources.begin())];
        CHECK(d.camera == int(c));
        CHECK(d.mask.num_pixels() == std::size_t(r.pixels));
        CHECK(d.mask.box() ==
              mvp::PixelBox{int(r.u_min), int(r.v_min), int(r.u_max) + 1, int(r.v_max) + 1});
      }
    }
    CHECK(set.detections.size() + set.skipped_unknown_class + set.skipped_empty == rows);
    CHECK(!set.detections.empty());
  }
}

TEST_CASE("invariants hold on every real frame for every strategy") {
  for (const auto& dir : mvp::test::all_frames()) {
    CAPTURE(dir.string());
    const auto frame = mvp::tools::load_frame(dir);
    const auto dets = mvp::tools::load_derived_masks(frame, mvp::ClassList()).detections;
    const auto cams = mvp::tools::pinhole_cameras<float>(frame.calib);
    const auto cloud = frame.cloud.view();
    using M = mvp::Pinholef;
    const mvp::test::InvariantOptions nearest{.nearest = true};
    const mvp::test::InvariantOptions other{};
    mvp::test::check_invariants<mvp::StandardPixels, M>(
        cloud, cams, dets,
        run(mvp::VirtualPointGenerator<M, mvp::UniformSampler, mvp::NearestDepth>(), frame, cams,
            dets),
        nearest);
    mvp::test::check_invariants<mvp::StandardPixels, M>(
        cloud, cams, dets,
        run(mvp::VirtualPointGenerator<M, mvp::StratifiedSampler, mvp::KnnInverseDistance>(), frame,
            cams, dets),
        other);
    mvp::test::check_invariants<mvp::StandardPixels, M>(
        cloud, cams, dets,
        run(mvp::VirtualPointGenerator<M, mvp::UniformSampler, mvp::BilinearDepth>(), frame, cams,
            dets),
        other);
    mvp::test::check_invariants<mvp::StandardPixels, M>(
        cloud, cams, dets,
        run(mvp::VirtualPointGenerator<M, mvp::UniformSampler, mvp::ForegroundNearest>(), frame,
            cams, dets),
        nearest);
    mvp::test::check_invariants<mvp::StandardPixels, M>(
        cloud, cams, dets,
        run(mvp::VirtualPointGenerator<M, mvp::UniformSampler, mvp::ObjectNearest>(), frame, cams,
            dets),
        nearest);
    // Parity mode: tau virtual points per mask that owns points, first-owner frustums.
    const auto parity = run(mvp::make_parity_generator<M>(1), frame, cams, dets);
    mvp::test::check_invariants<mvp::ReferencePixels, M>(
        cloud, cams, dets, parity, {.nearest = true, .first_owner = true, .padded_count = 50});
    std::size_t with_points = 0;
    for (const auto& st : parity.detection_stats) with_points += st.frustum_points > 0;
    CHECK(parity.virtual_points.size() == 50 * with_points);
    // Same seed, same output; another seed, other samples.
    const auto again = run(mvp::make_parity_generator<M>(1), frame, cams, dets);
    const auto other_seed = run(mvp::make_parity_generator<M>(2), frame, cams, dets);
    REQUIRE(again.virtual_points.size() == parity.virtual_points.size());
    std::size_t same = 0, differ = 0;
    for (std::size_t i = 0; i < parity.virtual_points.size(); ++i) {
      same += parity.virtual_points[i].p_lidar == again.virtual_points[i].p_lidar;
      differ += parity.virtual_points[i].uv != other_seed.virtual_points[i].uv;
    }
    CHECK(same == parity.virtual_points.size());
    CHECK(differ > parity.virtual_points.size() / 2);
  }
}

TEST_CASE("parity on the nuScenes frame equals the brute-force reference rules") {
  const auto frame = mvp::tools::load_frame(mvp::test::nuscenes_frame());
  const auto set = mvp::tools::load_derived_masks(frame, mvp::ClassList());
  mvp::test::ParityScene s;
  // The reference reads x y z intensity (its read_file keeps 4 of the 5 fields).
  const auto view = frame.cloud.view();
  for (std::size_t i = 0; i < view.size(); ++i)
    for (std::size_t f = 0; f < 4; ++f) s.cloud.push_back(view.field(i, f));
  for (const auto& c : frame.calib.cameras)
    s.cams.push_back({c.K(0, 0), c.K(1, 1), c.K(0, 2), c.K(1, 2), c.size.width, c.size.height,
                      c.cam_from_lidar.matrix()});
  std::mt19937 rng(11);
  for (const auto& d : set.detections) {
    mvp::test::RefDetection r;
    r.camera = d.camera;
    r.class_id = d.class_id;
    r.score = d.score;
    const auto size = d.mask.image_size();
    r.dense.assign(std::size_t(size.width) * std::size_t(size.height), 0);
    std::vector<std::pair<int, int>> pixels;
    d.mask.for_each_pixel([&](int x, int y) {
      r.dense[std::size_t(y) * std::size_t(size.width) + std::size_t(x)] = 1;
      pixels.push_back({x, y});
    });
    for (int k = 0; k < 50; ++k) r.samples.push_back(pixels[rng() % pixels.size()]);
    s.dets.push_back(std::move(r));
  }
  const auto out = mvp::test::check_parity<double>(s, 1e-9, 1e-12);
  CHECK(out.virtual_points.size() > 1000);
  CHECK(out.painted_index.size() > 500);
}
