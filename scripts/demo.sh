#!/usr/bin/env bash
# The main job on the built-in default: installs the dependencies, builds mvp and runs
# `mvp demo`, which generates virtual points for a synthetic scene (no data needed) and writes
# the outputs and pictures to ./demo_output (or the directory given as $1).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install-deps.sh
bash scripts/build.sh
build/tools/mvp demo --out "${1:-demo_output}"
