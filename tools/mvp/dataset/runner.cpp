// run_dataset: plans the shard, resumes from its manifest, runs the workers and commits their
// records in batches (dataset.hpp, manifest.hpp, docs/DATASET.md).
#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdio>
#include <mutex>
#include <set>
#include <system_error>
#include <thread>

#include "app/timing.hpp"
#include "dataset/dataset.hpp"
#include "dataset/progress.hpp"
#include "dataset/sweep_worker.hpp"
#include "mvp/core/error.hpp"
#include "mvp/io/atomic_file.hpp"
#include "mvp/version.hpp"

namespace mvp::tools {

namespace fs = std::filesystem;

namespace {

const char* format_name(OutputFormat f) {
  return f == OutputFormat::pkl ? "pkl" : "npy";
}

// The options that decide the outputs' bytes besides the data (not the shard, jobs,
// durability, nor where ROOT and DET lie, which may move between runs): resuming into an OUT
// made with other values would mix two runs, so it is refused.
ManifestJson output_config(const DatasetOptions& o) {
  const PipelineOptions& p = o.pipeline;
  ManifestJson c = {{"dataset", o.dataset},
                    {"format", format_name(o.format)},
                    {"depth", p.depth},
                    {"sampler", p.sampler},
                    {"points_per_mask", p.points_per_mask},
                    {"pad", p.pad},
                    {"seed", p.seed},
                    {"parity", p.parity},
                    {"max_pixel_distance", std::isfinite(p.max_pixel_distance)
                                               ? ManifestJson(p.max_pixel_distance)
                                               : ManifestJson(nullptr)},
                    {"classes", o.classes.names()},
                    {"min_score", o.min_score}};
  if (o.dataset == "nuscenes") {
    c["version"] = o.version;
    c["sweeps"] = o.sweeps;
    c["scenes"] = o.scenes;
  }
  return c;
}

std::unique_ptr<SweepSource> make_source(const DatasetOptions& o) {
  if (o.dataset == "nuscenes") {
    NuScenesSourceOptions n;
    n.root = o.root;
    n.version = o.version;
    n.detections = o.detections;
    n.sweeps = o.sweeps;
    n.scenes = o.scenes;
    return make_nuscenes_source(n);
  }
  if (o.dataset == "kitti") return make_kitti_source({o.root, o.detections});
  detail::fail("dataset: unknown dataset '", o.dataset, "' (nuscenes, kitti)");
}

// Temporaries a killed run left beside the shard's outputs (".<name>.tmp-<16 hex>", the
// naming of io/atomic_file.hpp), removed before the shard runs again. Only targets of this
// shard are touched: another shard may be writing into the same directory right now.
std::size_t remove_stale_temporaries(const fs::path& out, const std::vector<std::string>& outputs,
                                     OutputFormat format) {
  std::size_t removed = 0;
  std::error_code ec;
  const auto temporary_of = [](const std::string& name, std::string& target) {
    const std::size_t at = name.rfind(".tmp-");
    if (name.size() < 2 || name[0] != '.' || at == std::string::npos || at < 2 ||
        name.size() - at != 5 + 16)
      return false;
    target = name.substr(1, at - 1);
    return true;
  };
  if (format == OutputFormat::pkl) {
    std::set<std::string> dirs, mine(outputs.begin(), outputs.end());
    for (const std::string& o : outputs) dirs.insert(fs::path(o).parent_path().string());
    for (const std::string& d : dirs) {
      for (const auto& e : fs::directory_iterator(out / d, ec)) {
        std::string target;
        if (!temporary_of(e.path().filename().string(), target)) continue;
        if (!mine.count((fs::path(d) / target).string())) continue;
        if (fs::remove(e.path(), ec)) removed++;
      }
    }
  } else {
    for (const std::string& o : outputs)
      for (const auto& e : fs::directory_iterator(out / o, ec)) {
        std::string target;
        if (temporary_of(e.path().filename().string(), target) && fs::remove(e.path(), ec))
          removed++;
      }
  }
  return removed;
}

// Flushes every file written so far on OUT's file system (one call for a whole batch).
void sync_output_filesystem(const fs::path& out) {
  const int fd = ::open(out.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (fd < 0)
    detail::fail(out.string(), ": cannot open for syncfs: ", io::detail::errno_text(errno));
  const int rc = ::syncfs(fd);
  const int err = errno;
  ::close(fd);
  if (rc != 0) detail::fail(out.string(), ": syncfs failed: ", io::detail::errno_text(err));
}

}  // namespace

int run_dataset(const DatasetOptions& options) {
  DatasetOptions o = options;
  o.pipeline.num_classes = o.classes.size();
  validate(o.pipeline);
  if (o.jobs < 0 || o.jobs > 1024) detail::fail("--jobs: ", o.jobs, " (need 1..1024)");
  if (o.jobs == 0) o.jobs = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  if (o.out.empty()) detail::fail("--out is required");
  if (!o.dry_run && !fs::is_directory(o.detections))
    detail::fail("--detections: '", o.detections.string(), "' is not a directory");

  const auto t_plan = std::chrono::steady_clock::now();
  const std::unique_ptr<SweepSource> source = make_source(o);
  const auto [begin, end] = o.shard.range(source->size());
  const std::string label = "mvp dataset " + o.dataset + " " + o.shard.name();
  ManifestPlan plan;
  plan.dataset = o.dataset;
  plan.config = output_config(o);
  plan.shard = o.shard;
  plan.total = source->size();
  std::vector<std::string> outputs;
  for (std::size_t i = begin; i < end; ++i) {
    plan.sweeps.push_back({source->token(i), source->lidar(i), source->output(i, o.format)});
    outputs.push_back(plan.sweeps.back().output);
  }
  {
    std::vector<std::string> sorted = outputs;
    std::sort(sorted.begin(), sorted.end());
    const auto dup = std::adjacent_find(sorted.begin(), sorted.end());
    if (dup != sorted.end()) detail::fail("two sweeps would write the same output '", *dup, "'");
  }
  const double plan_s = seconds_since(t_plan);
  if (o.dry_run) {
    std::printf("%s: dry run: %zu of %zu planned sweeps in this shard (planned in %.2f s)\n%s\n",
                label.c_str(), end - begin, source->size(), plan_s,
                source->summary().dump(1).c_str());
    return 0;
  }

  // The manifest: lock, earlier runs, the plan.
  const fs::path manifest_dir = o.out / "manifest";
  std::error_code ec;
  fs::create_directories(manifest_dir, ec);
  if (ec) detail::fail(manifest_dir.string(), ": cannot create (", ec.message(), ")");
  const fs::path manifest_path = manifest_dir / (o.shard.name() + ".jsonl");
  ManifestWriter manifest(manifest_path);
  const ManifestState earlier = read_manifest(manifest_path);
  for (const ManifestJson& run : earlier.runs)
    if (run.contains("config") && run.at("config") != plan.config)
      detail::fail(o.out.string(), ": holds outputs of a run with other options (",
                   config_difference(run.at("config"), plan.config),
                   "); use another --out, or remove ", o.out.string(), " to start over");
  plan.write(manifest_dir / (o.shard.name() + ".plan.json"));
  const std::size_t stale = remove_stale_temporaries(o.out, outputs, o.format);

  // Resume: sweeps whose output is complete and recorded are skipped.
  std::vector<std::size_t> todo;
  std::vector<ManifestJson> skipped;
  for (std::size_t i = begin; i < end; ++i) {
    const ManifestPlan::Entry& e = plan.sweeps[i - begin];
    const auto it = earlier.latest.find(e.token);
    if (it != earlier.latest.end() && it->second.done() && it->second.output == e.output) {
      std::uintmax_t bytes = 0;
      const fs::path p = o.out / e.output;
      if (o.format == OutputFormat::pkl) {
        bytes = fs::file_size(p, ec);
        if (ec) bytes = ~std::uintmax_t{0};
      } else {
        for (const auto& f : fs::directory_iterator(p, ec))
          if (f.is_regular_file() && f.path().filename().string().front() != '.')
            bytes += f.file_size();
      }
      if (!ec && bytes == it->second.bytes) {
        ManifestRecord r = it->second;
        r.status = "skipped";
        r.seconds = ManifestJson::object();
        r.cpu_seconds = ManifestJson::object();
        skipped.push_back(r.to_json());
        continue;
      }
    }
    todo.push_back(i);
  }
  std::set<std::string> dirs;
  for (std::size_t i : todo)
    dirs.insert((o.out / plan.sweeps[i - begin].output).parent_path().string());
  for (const std::string& d : dirs) {
    fs::create_directories(d, ec);
    if (ec) detail::fail(d, ": cannot create (", ec.message(), ")");
  }

  const SweepGenerator generator(o.pipeline);
  const bool sync = o.durability != Durability::none;
  manifest.append({ManifestJson{{"run",
                                 {{"mvp_version", version_string},
                                  {"config", plan.config},
                                  {"shard", {o.shard.index, o.shard.count}},
                                  {"jobs", o.jobs},
                                  {"durability", o.durability == Durability::file    ? "file"
                                                 : o.durability == Durability::batch ? "batch"
                                                                                     : "none"},
                                  {"sweeps", end - begin},
                                  {"to_do", todo.size()},
                                  {"skipped", skipped.size()},
                                  {"stale_temporaries_removed", stale},
                                  {"plan", source->summary()}}}}},
                  false);
  if (!skipped.empty()) manifest.append(skipped, false);

  // Workers take sweeps in token order; the main thread commits their records.
  std::mutex mutex;
  std::condition_variable cv;
  std::vector<ManifestRecord> finished;
  std::atomic<std::size_t> next{0};
  std::size_t running = static_cast<std::size_t>(o.jobs);
  SweepSeconds totals;
  const auto t_run = std::chrono::steady_clock::now();
  std::vector<std::thread> threads;
  const std::size_t jobs = std::min<std::size_t>(static_cast<std::size_t>(o.jobs),
                                                 std::max<std::size_t>(todo.size(), 1));
  running = jobs;
  for (std::size_t w = 0; w < jobs; ++w) {
    threads.emplace_back([&] {
      SweepWorker worker(o, generator, *source);
      SweepSeconds mine;
      for (std::size_t k = next++; k < todo.size(); k = next++) {
        SweepSeconds s;
        ManifestRecord r = worker.process(todo[k], s);
        mine += s;
        {
          const std::lock_guard<std::mutex> lock(mutex);
          finished.push_back(std::move(r));
        }
        cv.notify_one();
      }
      const std::lock_guard<std::mutex> lock(mutex);
      totals += mine;
      --running;
      cv.notify_one();
    });
  }

  Progress progress(label, todo.size(), o.progress_interval_s);
  std::size_t done = 0, failed = 0, ok = 0, virtual_points = 0;
  std::vector<ManifestRecord> failures;
  std::vector<ManifestRecord> pending;
  double sync_s = 0;
  auto last_commit = std::chrono::steady_clock::now();
  const auto commit = [&] {
    if (pending.empty()) return;
    const auto t0 = std::chrono::steady_clock::now();
    if (o.durability == Durability::batch) sync_output_filesystem(o.out);
    std::vector<ManifestJson> lines;
    for (const ManifestRecord& r : pending) lines.push_back(r.to_json());
    manifest.append(lines, sync);
    pending.clear();
    sync_s += seconds_since(t0);
    last_commit = std::chrono::steady_clock::now();
  };
  std::exception_ptr commit_error;
  for (;;) {
    std::vector<ManifestRecord> batch;
    bool all_done = false;
    {
      std::unique_lock<std::mutex> lock(mutex);
      cv.wait_for(lock, std::chrono::milliseconds(200),
                  [&] { return !finished.empty() || running == 0; });
      batch.swap(finished);
      all_done = running == 0 && batch.empty();
    }
    for (ManifestRecord& r : batch) {
      ++done;
      if (r.status == "failed") {
        ++failed;
        failures.push_back(r);
      } else {
        ++ok;
        virtual_points += r.counts.value("virtual_points", std::size_t{0});
      }
      pending.push_back(std::move(r));
    }
    if (!commit_error && (pending.size() >= 256 || seconds_since(last_commit) >= 1.0 || all_done)) {
      try {
        commit();
      } catch (...) {
        commit_error = std::current_exception();  // stop taking work, then report
        next = todo.size();
      }
    }
    progress.update(done, failed);
    if (all_done) break;
  }
  for (std::thread& t : threads) t.join();
  if (commit_error) std::rethrow_exception(commit_error);
  const double run_s = seconds_since(t_run);
  progress.finish(done, failed);
  manifest.append({ManifestJson{{"end",
                                 {{"ok", ok},
                                  {"skipped", skipped.size()},
                                  {"failed", failed},
                                  {"seconds", run_s},
                                  {"worker_seconds",
                                   {{"read", totals.wall.read},
                                    {"decode", totals.wall.decode},
                                    {"generate", totals.wall.generate},
                                    {"write", totals.wall.write}}},
                                  {"worker_cpu_seconds",
                                   {{"read", totals.cpu.read},
                                    {"decode", totals.cpu.decode},
                                    {"generate", totals.cpu.generate},
                                    {"write", totals.cpu.write}}},
                                  {"commit_seconds", sync_s}}}}},
                  sync);

  // Per sweep, CPU milliseconds of the workers by phase (what a sweep costs whatever the
  // machine's load), and the share of their wall time.
  const auto ms = [&](double x) { return done > 0 ? 1e3 * x / double(done) : 0.0; };
  const double cpu = totals.cpu.sum(), wall = totals.wall.sum();
  std::printf(
      "%s: %zu sweeps: %zu ok, %zu skipped, %zu failed; %zu virtual points; %.2f s with %zu "
      "jobs (%.1f sweeps/s; plan %.2f s; commits %.2f s)\n  worker CPU per sweep: read %.2f ms, "
      "decode %.2f ms, generate %.2f ms, write %.2f ms (%.2f ms; %.0f%% of their wall time) -> "
      "%s\n",
      label.c_str(), end - begin, ok, skipped.size(), failed, virtual_points, run_s, jobs,
      run_s > 0 ? double(done) / run_s : 0.0, plan_s, sync_s, ms(totals.cpu.read),
      ms(totals.cpu.decode), ms(totals.cpu.generate), ms(totals.cpu.write), ms(cpu),
      wall > 0 ? 100 * cpu / wall : 0.0, o.out.string().c_str());
  if (failed > 0) {
    std::sort(failures.begin(), failures.end(),
              [](const ManifestRecord& a, const ManifestRecord& b) { return a.token < b.token; });
    std::fprintf(stderr, "%s: %zu sweeps failed (all are in %s):\n", label.c_str(), failed,
                 manifest_path.string().c_str());
    for (std::size_t k = 0; k < failures.size() && k < 20; ++k)
      std::fprintf(stderr, "  %s %s: %s\n", failures[k].token.c_str(), failures[k].lidar.c_str(),
                   failures[k].error.c_str());
    if (failures.size() > 20) std::fprintf(stderr, "  ... and %zu more\n", failures.size() - 20);
  }
  return failed == 0 ? 0 : 1;
}

}  // namespace mvp::tools
