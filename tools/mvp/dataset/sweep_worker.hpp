#pragma once
// One worker thread of a dataset run: reads a sweep's lidar file and detection files, decodes
// the masks, generates, and writes the output, reusing its buffers (the generator workspace and
// output, the cloud, the RLE scratch, the output rows) from sweep to sweep. A sweep that fails
// (a corrupt lidar file, a malformed detections file, an RLE of the wrong size, ...) yields a
// "failed" record with the error; nothing of it is left in OUT.
#include <string>
#include <vector>

#include "app/pipeline.hpp"
#include "dataset/dataset.hpp"
#include "dataset/manifest.hpp"
#include "dataset/source.hpp"
#include "mvp/generator/generator.hpp"
#include "mvp/io/atomic_file.hpp"
#include "mvp/io/coco_rle.hpp"
#include "mvp/io/lidar_bin.hpp"

namespace mvp::tools {

// Seconds per phase of a sweep.
struct PhaseSeconds {
  double read = 0;      // lidar file, detection files, JSON parsing
  double decode = 0;    // RLE decoding into masks (and the entries' checks), cameras
  double generate = 0;  // the generator
  double write = 0;     // output rows, pickle or npy set, rename (and fsync in file mode)
  double sum() const { return read + decode + generate + write; }
  PhaseSeconds& operator+=(const PhaseSeconds& o) {
    read += o.read;
    decode += o.decode;
    generate += o.generate;
    write += o.write;
    return *this;
  }
};

// Wall time and the worker thread's CPU time: on a shared machine the CPU time is what a sweep
// costs, the wall time also holds the waits for a core.
struct SweepSeconds {
  PhaseSeconds wall, cpu;
  SweepSeconds& operator+=(const SweepSeconds& o) {
    wall += o.wall;
    cpu += o.cpu;
    return *this;
  }
};

class SweepWorker {
 public:
  SweepWorker(const DatasetOptions& options, const SweepGenerator& generator,
              const SweepSource& source);

  // Processes sweep i of the source; never throws (a failure is the record's).
  ManifestRecord process(std::size_t i, SweepSeconds& seconds);

 private:
  void run(std::size_t i, ManifestRecord& record, SweepSeconds& seconds);

  const DatasetOptions& options_;
  const SweepGenerator& generator_;
  const SweepSource& source_;
  io::WriteMode mode_;
  PipelineWorkspace workspace_;
  PipelineResult result_;  // .out is the generator's output
  io::LidarCloud cloud_;
  io::CocoRleScratch scratch_;
  std::string text_;
  std::vector<float> virtual_rows_, real_rows_;
  std::vector<std::int64_t> index_;
};

}  // namespace mvp::tools
