#!/usr/bin/env bash
# The `mvp dataset` benchmarks of docs/BENCHMARKS.md ("mvp dataset"): end-to-end throughput
# on a generated nuScenes layout of 2,000 sweeps (34,688 rays, six 1600 x 900 cameras, ~80
# RLE detections per sweep), with the page cache warm; and the peak memory of planning
# v1.0-trainval-sized tables (2.66 million sample_data records). Not a test: it takes minutes.
#
#   bash bench/dataset/run.sh [BUILD_DIR] [WORK_DIR] [JOBS]
#
# BUILD_DIR (default build) must hold tools/mvp and tests/mvp_dataset_fixture (Release).
# WORK_DIR (default /tmp/mvp_dataset_bench) receives about 4 GB.
set -euo pipefail
build=${1:-build}
work=${2:-/tmp/mvp_dataset_bench}
jobs=${3:-2}
here=$(cd "$(dirname "$0")" && pwd)
mvp="$build/tools/mvp"
mkdir -p "$work"
echo "machine: $(lscpu | sed -n 's/^Model name: *//p'), $(nproc) CPUs; load: $(cut -d' ' -f1-3 /proc/loadavg)"

# 1. Throughput. 10 scenes x (9 lead sweeps + 19 x 10 + 1) = 2,000 lidar sweeps.
fixture="$work/nuscenes"
if [ ! -f "$fixture/v1.0-sim/sample_data.json" ]; then
  "$build/tests/mvp_dataset_fixture" nuscenes-sim "$fixture" --scenes 10 --samples 20 \
    --width 1600 --height 900 --objects 100 --columns 1084
fi
find "$fixture" -type f -print0 | xargs -0 cat > /dev/null  # warm the page cache
for durability in batch file; do
  for run in 1 2 3; do
    rm -rf "$work/out"
    echo "--- durability $durability, run $run, load $(cut -d' ' -f1-3 /proc/loadavg)"
    /usr/bin/time -f "wall %e s, user %U s, sys %S s, peak %M KB" \
      "$mvp" dataset nuscenes --root "$fixture" --version v1.0-sim --detections "$fixture/detections" \
      --out "$work/out" --jobs "$jobs" --durability "$durability" --progress-interval 0
  done
done
"$mvp" dataset verify --out "$work/out" --quick

# 2. Peak memory of reading and planning trainval-sized tables (a dry run reads only them).
tables="$work/trainval"
if [ ! -f "$tables/v1.0-trainval/sample_data.json" ]; then
  /usr/bin/python3 "$here/make_trainval_tables.py" "$tables"
fi
ls -l "$tables/v1.0-trainval"
/usr/bin/time -f "wall %e s, peak %M KB" \
  "$mvp" dataset nuscenes --root "$tables" --version v1.0-trainval --detections /nonexistent \
  --out "$work/dry" --sweeps 10 --dry-run
echo "load after: $(cut -d' ' -f1-3 /proc/loadavg)"
