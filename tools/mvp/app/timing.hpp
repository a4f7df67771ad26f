#pragma once
// Wall-clock seconds for the tool's reports and summaries.
#include <chrono>

namespace mvp::tools {

inline double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace mvp::tools
