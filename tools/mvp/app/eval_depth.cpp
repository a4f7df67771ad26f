#include "app/eval_depth.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "app/pipeline.hpp"
#include "mvp/camera/pixel_convention.hpp"
#include "mvp/core/error.hpp"
#include "mvp/core/random.hpp"

namespace mvp::tools {

double median_of(std::vector<double> v) {
  if (v.empty()) return 0;
  const std::size_t mid = v.size() / 2;
  std::nth_element(v.begin(), v.begin() + static_cast<long>(mid), v.end());
  const double hi = v[mid];
  if (v.size() % 2 == 1) return hi;
  return (*std::max_element(v.begin(), v.begin() + static_cast<long>(mid)) + hi) / 2;
}

namespace {

// Mean over a of the distance to the nearest b (brute force: objects hold < 10^4 points).
double directed_mean(const std::vector<Vec3f>& a, const std::vector<Vec3f>& b) {
  double sum = 0;
  for (const Vec3f& p : a) {
    float best = std::numeric_limits<float>::infinity();
    for (const Vec3f& q : b) best = std::min(best, (p - q).squaredNorm());
    sum += std::sqrt(double(best));
  }
  return sum / double(a.size());
}

struct Projection {
  bool ok = false;
  float u = 0, v = 0, z = 0;
};

Projection project(const RigCamera& cam, const Vec3f& p) {
  const Vec3f p_cam = cam.cam_from_lidar * p;
  const auto uv = cam.model.project(p_cam);
  Projection r;
  if (!uv || !(p_cam.z() > 0) || !in_image<StandardPixels>(uv->x(), uv->y(), cam.size)) return r;
  return {true, uv->x(), uv->y(), p_cam.z()};
}

}  // namespace

DepthErrorStats depth_error_stats(std::vector<double> e) {
  DepthErrorStats s;
  s.count = e.size();
  if (e.empty()) return s;
  double sum = 0, sq = 0;
  std::size_t w01 = 0, w05 = 0;
  for (double x : e) {
    sum += x;
    sq += x * x;
    w01 += x <= 0.1;
    w05 += x <= 0.5;
  }
  const double n = double(e.size());
  s.mae = sum / n;
  s.rmse = std::sqrt(sq / n);
  s.within_01 = double(w01) / n;
  s.within_05 = double(w05) / n;
  s.median = median_of(std::move(e));
  return s;
}

EvalReport evaluate_hidden_points(const PointCloudView& cloud, std::span<const RigCamera> cameras,
                                  std::span<const Detection> detections,
                                  std::span<const EvalObject> objects, const EvalSettings& st) {
  if (!(st.hide_fraction > 0 && st.hide_fraction < 1))
    detail::fail("eval-depth: hide fraction ", st.hide_fraction, " (must be in (0, 1))");
  EvalReport report;
  report.objects_total = objects.size();
  const std::size_t n = cloud.size();
  std::vector<char> hidden(n, 0);
  // Per selected object: its hidden points; per sample: (detection, hidden point, depth).
  std::vector<std::vector<PointIndex>> hidden_of(objects.size());
  struct Sample {
    int detection;
    PointIndex point;
    float u, v, z;
  };
  std::vector<Sample> samples;
  for (std::size_t o = 0; o < objects.size(); ++o) {
    const EvalObject& obj = objects[o];
    std::vector<PointIndex> in_view;
    for (const PointIndex p : obj.points) {
      if (p < 0 || std::size_t(p) >= n)
        detail::fail("eval-depth: object ", obj.label, ": point index ", p, " outside the cloud");
      const Vec3f xyz = cloud.xyz(std::size_t(p));
      if (!xyz.allFinite()) continue;
      bool seen = false;
      for (const int d : obj.detections) {
        const Detection& det = detections[std::size_t(d)];
        const Projection pr = project(cameras[std::size_t(det.camera)], xyz);
        if (pr.ok && det.mask.contains(pixel_of(pr.u), pixel_of(pr.v))) seen = true;
      }
      if (seen) in_view.push_back(p);
    }
    if (in_view.size() < st.min_points) continue;
    report.objects_selected++;
    report.points_in_view += in_view.size();
    // Partial Fisher-Yates: the first k of a seeded shuffle are hidden.
    SplitMix64 rng = SplitMix64::stream(st.seed, o, 1);
    const auto k = static_cast<std::size_t>(std::lround(st.hide_fraction * double(in_view.size())));
    for (std::size_t i = 0; i < k; ++i) {
      const std::size_t j = i + rng.uniform_below(static_cast<std::uint32_t>(in_view.size() - i));
      std::swap(in_view[i], in_view[j]);
    }
    in_view.resize(k);
    std::sort(in_view.begin(), in_view.end());
    for (const PointIndex p : in_view) {
      hidden[std::size_t(p)] = 1;
      const Vec3f xyz = cloud.xyz(std::size_t(p));
      for (const int d : obj.detections) {
        const Detection& det = detections[std::size_t(d)];
        const Projection pr = project(cameras[std::size_t(det.camera)], xyz);
        if (pr.ok && det.mask.contains(pixel_of(pr.u), pixel_of(pr.v)))
          samples.push_back({d, p, pr.u, pr.v, pr.z});
      }
    }
    report.hidden_points += in_view.size();
    hidden_of[o] = std::move(in_view);
  }
  report.samples = samples.size();

  // The cloud without the hidden points (indices remapped back afterwards).
  std::vector<float> kept;
  kept.reserve(n * cloud.num_fields());
  for (std::size_t i = 0; i < n; ++i) {
    if (hidden[i]) continue;
    for (std::size_t f = 0; f < cloud.num_fields(); ++f) kept.push_back(cloud.field(i, f));
  }
  const PointCloudView reduced = PointCloudView::interleaved(
      kept.data(), kept.size() / cloud.num_fields(), cloud.num_fields());

  std::vector<int> det_rows;
  std::vector<float> us, vs;
  for (const Sample& s : samples) {
    det_rows.push_back(s.detection);
    us.push_back(s.u);
    vs.push_back(s.v);
  }
  const auto given = GivenSamples<float>::from_rows(det_rows, us, vs, detections.size());
  // GivenSamples keeps each detection's rows in order: sample_of[d][i] is the i-th row of d.
  std::vector<std::vector<std::size_t>> sample_of(detections.size());
  for (std::size_t i = 0; i < samples.size(); ++i)
    sample_of[std::size_t(samples[i].detection)].push_back(i);
  std::vector<int> object_of(detections.size(), -1);
  for (std::size_t o = 0; o < objects.size(); ++o)
    for (const int d : objects[o].detections) object_of[std::size_t(d)] = int(o);

  for (const std::string& name : st.strategies) {
    const PipelineOptions po = st.pipeline(name);
    PipelineResult r;
    run_pipeline(po, reduced, cameras, detections, &given, r);
    StrategyScore score;
    score.strategy = name;
    score.virtual_points = r.out.virtual_points.size();
    // Virtual points per object, and each one's sample (the i-th virtual point of detection d
    // comes from its i-th sample, unless samples were dropped: match by pixel).
    std::vector<std::vector<Vec3f>> virt(objects.size());
    std::vector<double> depth_errors;
    std::vector<std::size_t> next(detections.size(), 0);
    for (const auto& vp : r.out.virtual_points) {
      const auto d = std::size_t(vp.detection);
      auto& cursor = next[d];
      while (cursor < sample_of[d].size() && (samples[sample_of[d][cursor]].u != vp.uv.x() ||
                                              samples[sample_of[d][cursor]].v != vp.uv.y()))
        ++cursor;
      if (cursor < sample_of[d].size())
        depth_errors.push_back(
            std::abs(double(vp.depth) - double(samples[sample_of[d][cursor++]].z)));
      if (object_of[d] >= 0) virt[std::size_t(object_of[d])].push_back(vp.p_lidar);
    }
    std::vector<double> per_object;
    double sum_v2h = 0, sum_h2v = 0;
    for (std::size_t o = 0; o < objects.size(); ++o) {
      if (hidden_of[o].empty()) continue;
      if (virt[o].empty()) {
        score.objects_without_virtual++;
        continue;
      }
      std::vector<Vec3f> h;
      for (const PointIndex p : hidden_of[o]) h.push_back(cloud.xyz(std::size_t(p)));
      const double v2h = directed_mean(virt[o], h), h2v = directed_mean(h, virt[o]);
      sum_v2h += v2h;
      sum_h2v += h2v;
      per_object.push_back((v2h + h2v) / 2);
    }
    score.objects = per_object.size();
    if (!per_object.empty()) {
      const double k = double(per_object.size());
      score.virtual_to_hidden = sum_v2h / k;
      score.hidden_to_virtual = sum_h2v / k;
      double sum = 0;
      for (double c : per_object) sum += c;
      score.chamfer_mean = sum / k;
      score.chamfer_median = median_of(per_object);
    }
    score.depth = depth_error_stats(std::move(depth_errors));
    report.scores.push_back(std::move(score));
  }
  return report;
}

}  // namespace mvp::tools
