#!/usr/bin/env bash
# Installs what mvp needs from Debian 12's packages (as root):
#   bash scripts/install-deps.sh          build, test and benchmark everything
#   bash scripts/install-deps.sh demo     only what `mvp demo` needs (scripts/demo.sh)
#   bash scripts/install-deps.sh ci       everything, plus clang (fuzzing) and clang-format (.ci/run)
# Set MVP_WITH_PCL=1 to also install PCL for the voxel-pooling comparison benchmark, and
# MVP_WITH_TORCH=1 for PyTorch (570 MB; only examples/python/torch_dataset.py needs it, and its
# test is reported as skipped without it).
set -euo pipefail
export DEBIAN_FRONTEND=noninteractive
demo=(cmake g++ make libeigen3-dev nlohmann-json3-dev libstb-dev zlib1g-dev)
packages=("${demo[@]}" doctest-dev libbenchmark-dev libnanoflann-dev python3-numpy
          pybind11-dev python3-pybind11 python3-dev python3-pytest python3-matplotlib
          python3-distributed)
case "${1:-all}" in
  demo) packages=("${demo[@]}") ;;
  ci) packages+=(clang libclang-rt-14-dev clang-format git) ;;
  all) ;;
  *) echo "usage: bash scripts/install-deps.sh [demo | ci]" >&2; exit 2 ;;
esac
if [ "${MVP_WITH_PCL:-0}" = 1 ]; then packages+=(libpcl-dev); fi
if [ "${MVP_WITH_TORCH:-0}" = 1 ]; then packages+=(python3-torch); fi
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  apt-get install -y --no-install-recommends "${missing[@]}" ||
    { apt-get update && apt-get install -y --no-install-recommends "${missing[@]}"; }
fi
