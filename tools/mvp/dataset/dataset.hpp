#pragma once
// `mvp dataset` as typed entry points (docs/DATASET.md): virtual points for a whole nuScenes
// or KITTI dataset as it lies on disk, written as the reference's *.pkl.npy files (or the .npy
// set of `mvp generate`), sharded, resumable, on several threads; and the check of an output
// directory.
//
// Runs are deterministic: a sweep's random streams are stream(seed, detection, sweep_id(token))
// (core/random.hpp), so its output depends only on the options and the sweep, never on the
// shard, the thread count or the order of processing; the union of the N shards' outputs is the
// full run's, byte for byte, and a run killed at any point and rerun ends with the files of an
// uninterrupted run.
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "app/pipeline.hpp"
#include "dataset/manifest.hpp"
#include "dataset/source.hpp"
#include "mvp/core/detection.hpp"

namespace mvp::tools {

// When outputs become durable (docs/DATASET.md "Durability"). Every output file is written to a
// temporary and renamed into place in all three modes, so no reader ever sees a torn file.
//   file:  fsync each file (and its directory) before its manifest line: ~11 ms per sweep here.
//   batch: no fsync per file; every batch of sweeps (or every second) one syncfs() flushes the
//          outputs, then their manifest lines are appended and fdatasync()ed. After a power
//          loss an output not yet in the manifest may be empty; resume recomputes it.
//   none:  no syncs at all (scratch runs, tmpfs).
enum class Durability { file, batch, none };

struct DatasetOptions {
  std::string dataset;  // "nuscenes" or "kitti"
  std::filesystem::path root;
  std::string version = "v1.0-trainval";  // nuScenes: the tables' directory under root
  std::filesystem::path detections;
  std::filesystem::path out;
  int sweeps = 10;                  // nuScenes: key frame + sweeps - 1 earlier
  std::vector<std::string> scenes;  // nuScenes scene names; empty: all
  ShardSpec shard;
  int jobs = 0;  // worker threads; 0: the core count
  OutputFormat format = OutputFormat::pkl;
  Durability durability = Durability::batch;
  PipelineOptions pipeline;  // depth, sampler, seed, parity, ... (num_classes from classes)
  ClassList classes;
  double min_score = 0;
  bool dry_run = false;            // plan and report, write nothing
  double progress_interval_s = 5;  // without a terminal: a line this often (0: none)
};

// Runs (or resumes) the shard; returns 0 only if every sweep of it succeeded. Prints a report
// on stdout and progress on stderr. Throws mvp::Error for bad options or unreadable tables.
int run_dataset(const DatasetOptions& options);

struct VerifyOptions {
  std::filesystem::path out;
  bool quick = false;  // sizes against the manifest only, without loading each file
};

// Checks that every sweep of every shard planned in OUT/manifest has an output that exists,
// matches its manifest record and loads (the reference's dict with consistent shapes, or the
// npy set); lists what is missing or failed. Returns 0 only if all are good.
int run_dataset_verify(const VerifyOptions& options);

}  // namespace mvp::tools
