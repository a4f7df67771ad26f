#!/usr/bin/env bash
# Configures and builds all of mvp (Release: library, tool, tests, benchmarks) in ./build.
set -euo pipefail
cd "$(dirname "$0")/.."
# Explicit, so that a build directory first configured by scripts/demo.sh (tests and benchmarks
# off) builds everything here; what the demo built is reused.
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release -DMVP_BUILD_TESTS=ON -DMVP_BUILD_BENCHMARKS=ON
cmake --build build -j"$(nproc)"
