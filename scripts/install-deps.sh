#!/usr/bin/env bash
# Installs what mvp needs to build, test and benchmark, from Debian 12's packages (as root).
# Set MVP_WITH_PCL=1 to also install PCL for the voxel-pooling comparison benchmark.
set -euo pipefail
export DEBIAN_FRONTEND=noninteractive
packages=(cmake g++ make libeigen3-dev doctest-dev libbenchmark-dev nlohmann-json3-dev
          libstb-dev zlib1g-dev libnanoflann-dev python3-numpy)
if [ "${MVP_WITH_PCL:-0}" = 1 ]; then packages+=(libpcl-dev); fi
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  apt-get install -y --no-install-recommends "${missing[@]}" ||
    { apt-get update && apt-get install -y --no-install-recommends "${missing[@]}"; }
fi
