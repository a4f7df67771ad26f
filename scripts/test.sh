#!/usr/bin/env bash
# Installs the dependencies, builds mvp and runs the test suite. The real-frame tests read the
# repository's data/ (or $MVP_DATA_DIR) and fail if it is missing.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install-deps.sh
bash scripts/build.sh
ctest --test-dir build --output-on-failure -j"$(nproc)"
