#!/usr/bin/env bash
# The main job on the built-in default: installs only the packages the demo needs, builds only
# the tool (target mvp_cli, in ./build) and runs `mvp demo`, which generates virtual points for
# a synthetic scene (no data needed) and writes the outputs and pictures to ./demo_output (or
# the directory given as $1). About a minute of build on 2 cores (docs/RELIABILITY.md).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install-deps.sh demo
# Tests and benchmarks off: their packages (doctest, Google Benchmark) are not installed here.
# scripts/test.sh turns them on in the same build directory and reuses what this built.
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release -DMVP_BUILD_TESTS=OFF -DMVP_BUILD_BENCHMARKS=OFF
cmake --build build -j"$(nproc)" --target mvp_cli
build/tools/mvp demo --out "${1:-demo_output}"
