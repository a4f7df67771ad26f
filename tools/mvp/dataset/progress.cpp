#include "dataset/progress.hpp"

#include <unistd.h>

#include <cmath>

namespace mvp::tools {

Progress::Progress(std::string label, std::size_t total, double interval_s, std::FILE* out)
    : label_(std::move(label)),
      total_(total),
      interval_s_(interval_s),
      out_(out),
      terminal_(::isatty(::fileno(out)) != 0),
      start_(std::chrono::steady_clock::now()),
      last_(start_) {}

std::string Progress::clock(double seconds) {
  if (!std::isfinite(seconds) || seconds < 0) return "-";
  const auto s = static_cast<long long>(std::llround(seconds));
  char buf[32];
  std::snprintf(buf, sizeof buf, "%lld:%02lld:%02lld", s / 3600, (s / 60) % 60, s % 60);
  return buf;
}

void Progress::update(std::size_t done, std::size_t failed) {
  const auto now = std::chrono::steady_clock::now();
  const double since = std::chrono::duration<double>(now - last_).count();
  const double due = terminal_ ? 0.25 : interval_s_;
  if (due <= 0 || since < due) return;
  last_ = now;
  print(done, failed, false);
}

void Progress::finish(std::size_t done, std::size_t failed) {
  if (!terminal_ && interval_s_ <= 0) return;
  print(done, failed, true);
}

void Progress::print(std::size_t done, std::size_t failed, bool last) {
  const double elapsed =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  const double rate = elapsed > 0 ? double(done) / elapsed : 0;
  const double eta = rate > 0 ? double(total_ - done) / rate : NAN;
  std::fprintf(out_, "%s%s %zu/%zu sweeps, %zu failed, %.1f/s, %s %s%s", terminal_ ? "\r" : "",
               label_.c_str(), done, total_, failed, rate, last ? "took" : "ETA",
               clock(last ? elapsed : eta).c_str(), terminal_ && !last ? "   " : "\n");
  std::fflush(out_);
}

}  // namespace mvp::tools
