#!/usr/bin/env bash
# Installs what mvp needs to build, test and benchmark, from Debian 12's packages (as root).
# Set MVP_WITH_PCL=1 to also install PCL for the voxel-pooling comparison benchmark, and
# MVP_WITH_TORCH=1 for PyTorch (570 MB; only examples/python/torch_dataset.py needs it, and its
# test is reported as skipped without it).
set -euo pipefail
export DEBIAN_FRONTEND=noninteractive
packages=(cmake g++ make libeigen3-dev doctest-dev libbenchmark-dev nlohmann-json3-dev
          libstb-dev zlib1g-dev libnanoflann-dev python3-numpy
          pybind11-dev python3-pybind11 python3-dev python3-pytest python3-matplotlib)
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
