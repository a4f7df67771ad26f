#pragma once
// The record of a dataset run in OUT/manifest/ (docs/DATASET.md):
//   <shard>.plan.json  the shard's expected sweeps (token, lidar file, output) and the options
//                      that decide the outputs; written atomically at the start of every run.
//   <shard>.jsonl      append-only: a "run" line when a run starts, one line per sweep (token,
//                      lidar, output, status ok / skipped / failed with its error, bytes, the
//                      camera images used, counts, times), an "end" line when it finishes. A line
//                      is appended only once the output it describes is durable (batch: after
//                      syncfs), so the file is the commit record that resume and verify trust.
// <shard> is "shard-I-of-N" (0-based I; "shard-0-of-1" without --shard). A run holds an
// exclusive flock on its .jsonl, so two runs of one shard into one OUT cannot interleave. A
// torn last line (a run killed while appending) is ignored on reading and cut off before the
// next append.
#include <cstdint>
#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <utility>
#include <vector>

namespace mvp::tools {

using ManifestJson = nlohmann::ordered_json;

struct ShardSpec {
  int index = 0, count = 1;
  // "I/N" with 0 <= I < N; throws mvp::Error naming --shard otherwise.
  static ShardSpec parse(const std::string& text);
  std::string name() const;  // "shard-I-of-N"
  // The shard's part [begin, end) of n sorted sweeps: contiguous, floor(I n / N) to
  // floor((I + 1) n / N), so the N shards cover every sweep exactly once.
  std::pair<std::size_t, std::size_t> range(std::size_t n) const;
};

struct ManifestRecord {
  std::string token, lidar, output;
  std::string status;  // "ok", "skipped" (ok in an earlier run), "failed"
  std::string error;
  std::uint64_t bytes = 0;  // output size (the npy format: all files of the set)
  ManifestJson images = ManifestJson::object();  // camera name -> the image used
  ManifestJson counts = ManifestJson::object();
  ManifestJson seconds = ManifestJson::object();      // wall time per phase, and total
  ManifestJson cpu_seconds = ManifestJson::object();  // the worker thread's CPU time

  ManifestJson to_json() const;
  static ManifestRecord from_json(const ManifestJson& j);
  bool done() const { return status == "ok" || status == "skipped"; }
};

struct ManifestState {
  std::vector<ManifestJson> runs;                // the "run" lines, in order
  std::map<std::string, ManifestRecord> latest;  // per token, its last record
  std::size_t lines = 0;                         // complete lines
  bool torn_tail = false;                        // the file ends inside a line
};

// Reads a .jsonl (a missing file is an empty state). Throws mvp::Error naming the file and the
// line for a complete line that is not a manifest record.
ManifestState read_manifest(const std::filesystem::path& path);

class ManifestWriter {
 public:
  // Opens `path` for appending (creating it), takes the lock and cuts a torn last line.
  explicit ManifestWriter(const std::filesystem::path& path);
  ~ManifestWriter();
  ManifestWriter(const ManifestWriter&) = delete;
  ManifestWriter& operator=(const ManifestWriter&) = delete;

  // Appends one JSON line each; with `sync`, fdatasync()s the file afterwards.
  void append(const std::vector<ManifestJson>& lines, bool sync);
  const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
  int fd_ = -1;
};

// The plan file: what a shard is expected to produce.
struct ManifestPlan {
  std::string dataset;
  ManifestJson config;  // the options that decide the outputs
  ShardSpec shard;
  std::size_t total = 0;  // sweeps of the whole dataset plan (all shards)
  struct Entry {
    std::string token, lidar, output;
  };
  std::vector<Entry> sweeps;

  void write(const std::filesystem::path& path) const;  // atomically
  static ManifestPlan read(const std::filesystem::path& path);
};

// The keys whose values differ between two configs, "key: a != b" each, for an error message.
std::string config_difference(const ManifestJson& a, const ManifestJson& b);

}  // namespace mvp::tools
