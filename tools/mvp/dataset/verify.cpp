// run_dataset_verify: every planned output exists, matches its manifest record and loads.
#include <algorithm>
#include <cstdio>
#include <map>
#include <set>
#include <system_error>

#include "dataset/dataset.hpp"
#include "mvp/core/error.hpp"
#include "mvp/io/npy.hpp"
#include "mvp/io/npy_dict.hpp"

namespace mvp::tools {

namespace fs = std::filesystem;

namespace {

// The reference's dict: virtual_points f4 [M, 3 + K + 1], real_points f4 [P, 4 + K + 1],
// real_points_indice i8 [P] ascending in [0, points).
void check_pkl(const fs::path& path, std::size_t feature_size, std::size_t points) {
  const auto d = io::read_npy_dict(path);
  const auto fail = [&](auto&&... what) { detail::fail(path.string(), ": ", what...); };
  if (d.size() != 3 || d[0].name != "virtual_points" || d[1].name != "real_points" ||
      d[2].name != "real_points_indice")
    fail("keys are not virtual_points, real_points, real_points_indice");
  const io::NpyDictArray &v = d[0], &r = d[1], &idx = d[2];
  if (v.dtype != io::NpyDtype::float32 || v.shape.size() != 2 || v.shape[1] != 3 + feature_size)
    fail("virtual_points is not float32 [M, ", 3 + feature_size, "]");
  if (r.dtype != io::NpyDtype::float32 || r.shape.size() != 2 || r.shape[1] != 4 + feature_size)
    fail("real_points is not float32 [P, ", 4 + feature_size, "]");
  if (idx.dtype != io::NpyDtype::int64 || idx.shape.size() != 1 || idx.shape[0] != r.shape[0])
    fail("real_points_indice is not int64 [P] with P = ", r.shape[0]);
  const auto values = idx.values<std::int64_t>();
  for (std::size_t i = 0; i < values.size(); ++i)
    if (values[i] < 0 || static_cast<std::size_t>(values[i]) >= points ||
        (i > 0 && values[i] <= values[i - 1]))
      fail("real_points_indice[", i, "] = ", values[i], " (must ascend within [0, ", points, "))");
}

void check_npy_set(const fs::path& dir, std::size_t feature_size) {
  const auto v = io::read_npy_header(dir / "virtual_points.npy");
  if (v.dtype != io::NpyDtype::float32 || v.shape.size() != 2 || v.shape[1] != 3 + feature_size)
    detail::fail((dir / "virtual_points.npy").string(), ": not float32 [M, ", 3 + feature_size,
                 "]");
  const auto meta = io::read_npy_header(dir / "virtual_meta.npy");
  if (meta.shape.empty() || meta.shape[0] != v.shape[0])
    detail::fail((dir / "virtual_meta.npy").string(), ": rows differ from virtual_points");
  const auto p = io::read_npy_header(dir / "painted_points.npy");
  const auto i = io::read_npy_header(dir / "painted_index.npy");
  if (p.shape.empty() || i.shape.size() != 1 || i.shape[0] != p.shape[0])
    detail::fail((dir / "painted_index.npy").string(), ": rows differ from painted_points");
  const ManifestJson summary =
      ManifestJson::parse(io::read_file(dir / "summary.json", io::FileLimits::json, "summary"));
  if (!summary.contains("totals"))
    detail::fail((dir / "summary.json").string(), ": not a summary (no totals)");
}

}  // namespace

int run_dataset_verify(const VerifyOptions& o) {
  const fs::path manifest_dir = o.out / "manifest";
  if (!fs::is_directory(manifest_dir))
    detail::fail(o.out.string(), ": no manifest/ directory (not the output of `mvp dataset`)");
  std::vector<fs::path> plans;
  for (const auto& e : fs::directory_iterator(manifest_dir)) {
    const std::string name = e.path().filename().string();
    if (name.size() > 10 && name.ends_with(".plan.json")) plans.push_back(e.path());
  }
  std::sort(plans.begin(), plans.end());
  if (plans.empty()) detail::fail(manifest_dir.string(), ": no *.plan.json (no run has started)");

  std::size_t expected = 0, good = 0;
  std::vector<std::string> problems;
  std::map<int, std::set<int>> shards_seen;  // count -> indices
  std::optional<ManifestJson> config;
  for (const fs::path& plan_path : plans) {
    const ManifestPlan plan = ManifestPlan::read(plan_path);
    shards_seen[plan.shard.count].insert(plan.shard.index);
    if (!config) config = plan.config;
    if (*config != plan.config)
      problems.push_back(plan_path.string() + ": made with other options than " +
                         plans.front().string() + " (" + config_difference(*config, plan.config) +
                         ")");
    const std::string stem = plan_path.filename().string().substr(
        0, plan_path.filename().string().size() - std::string(".plan.json").size());
    const ManifestState state = read_manifest(manifest_dir / (stem + ".jsonl"));
    const std::size_t features = plan.config.at("classes").size() + 1;
    const bool pkl = plan.config.at("format") == "pkl";
    for (const ManifestPlan::Entry& e : plan.sweeps) {
      ++expected;
      const auto it = state.latest.find(e.token);
      const std::string what = e.token + " " + e.lidar + " -> " + e.output;
      if (it == state.latest.end()) {
        problems.push_back("missing (never processed): " + what);
        continue;
      }
      const ManifestRecord& r = it->second;
      if (!r.done()) {
        problems.push_back("failed: " + what + ": " + r.error);
        continue;
      }
      const fs::path path = o.out / e.output;
      try {
        std::error_code ec;
        std::uintmax_t bytes = 0;
        if (pkl) {
          bytes = fs::file_size(path, ec);
          if (ec) detail::fail(path.string(), ": missing (", ec.message(), ")");
        } else {
          if (!fs::is_directory(path)) detail::fail(path.string(), ": missing directory");
          for (const auto& f : fs::directory_iterator(path))
            if (f.is_regular_file() && f.path().filename().string().front() != '.')
              bytes += f.file_size();
        }
        if (bytes != r.bytes)
          detail::fail(path.string(), ": ", bytes, " bytes, the manifest records ", r.bytes);
        if (!o.quick) {
          if (pkl)
            check_pkl(path, features, r.counts.value("points", std::size_t{0}));
          else
            check_npy_set(path, features);
        }
        ++good;
      } catch (const std::exception& ex) {
        problems.push_back("bad output: " + what + ": " + ex.what());
      }
    }
  }
  for (const auto& [count, indices] : shards_seen)
    for (int i = 0; i < count; ++i)
      if (!indices.count(i))
        problems.push_back("shard " + std::to_string(i) + "/" + std::to_string(count) +
                           " has never started (no manifest/shard-" + std::to_string(i) + "-of-" +
                           std::to_string(count) + ".plan.json)");

  std::printf("mvp dataset verify: %zu of %zu planned outputs good (%s), %zu problems -> %s\n",
              good, expected, o.quick ? "sizes checked" : "each loaded and checked",
              problems.size(), o.out.string().c_str());
  for (std::size_t k = 0; k < problems.size() && k < 50; ++k)
    std::printf("  %s\n", problems[k].c_str());
  if (problems.size() > 50) std::printf("  ... and %zu more\n", problems.size() - 50);
  return problems.empty() ? 0 : 1;
}

}  // namespace mvp::tools
