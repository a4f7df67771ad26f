#pragma once
// Progress of a dataset run on stderr: on a terminal one line rewritten in place a few times a
// second ("1234/5000 sweeps, 3 failed, 251.3/s, ETA 0:00:15"); otherwise (a log file, a Slurm
// job) a plain line every `interval_s` seconds.
#include <chrono>
#include <cstddef>
#include <cstdio>
#include <string>

namespace mvp::tools {

class Progress {
 public:
  // `total` sweeps to do in this run (skipped ones excluded); `label` starts each line.
  Progress(std::string label, std::size_t total, double interval_s, std::FILE* out = stderr);

  // Prints when a line is due.
  void update(std::size_t done, std::size_t failed);
  // The last line (ends the terminal's in-place line).
  void finish(std::size_t done, std::size_t failed);

  // "0:01:05" for 65 s; "-" when unknown.
  static std::string clock(double seconds);

 private:
  void print(std::size_t done, std::size_t failed, bool last);

  std::string label_;
  std::size_t total_;
  double interval_s_;
  std::FILE* out_;
  bool terminal_;
  std::chrono::steady_clock::time_point start_, last_;
};

}  // namespace mvp::tools
