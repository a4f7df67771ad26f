#!/usr/bin/env bash
# Compares the voxel pooling of the working tree with that of a git revision, in one process:
#   bash scripts/bench-pooling-ab.sh REV [Google Benchmark flags...]
# MVP_AB_VARIANT=projection compares the batch projection instead (bench/ab/projection_variant.cpp,
# the nuScenes frame of data/), into build/projection-ab; MVP_AB_VARIANT=coco_rle compares COCO RLE
# decoding (bench/ab/coco_rle_variant.cpp, the same frame's masks as counts, written first by
# bench/ab/coco_rle_masks.py), into build/coco_rle-ab; MVP_AB_VARIANT=generator the whole generator
# per strategy on that frame (bench/ab/generator_variant.cpp, same masks), into build/generator-ab.
# Builds bench/ab/pooling_variant.cpp twice (REV's include/ as namespace mvp_base, the working
# tree's as mvp_work) into build/pooling-ab/pooling_ab, runs it on CPU 0 (MVP_AB_CPU) with the
# two versions' repetitions randomly interleaved, and prints per benchmark the median of each
# version and their ratio. Why one process: docs/BENCHMARKS.md, "Voxel pooling". Needs git,
# g++, Google Benchmark and Eigen (scripts/install-deps.sh) and /usr/bin/python3.
set -euo pipefail
rev=${1:?usage: bash scripts/bench-pooling-ab.sh REV [benchmark flags...]}
shift
root=$(git -C "$(dirname "$0")" rev-parse --show-toplevel)
variant=${MVP_AB_VARIANT:-pooling}
out=$root/build/$variant-ab
rm -rf "$out/base" "$out"/*.o "$out/${variant}_ab" && mkdir -p "$out/base"
git -C "$root" archive "$rev" include | tar -x -C "$out/base"
flags=(-O3 -DNDEBUG -std=gnu++20 -isystem /usr/include/eigen3 -I"$root/bench")
c++ "${flags[@]}" -Dmvp=mvp_base -DMVP_AB_TAG='"base"' -I"$out/base/include" \
  -c "$root/bench/ab/${variant}_variant.cpp" -o "$out/base.o" &
c++ "${flags[@]}" -Dmvp=mvp_work -DMVP_AB_TAG='"work"' -I"$root/include" \
  -c "$root/bench/ab/${variant}_variant.cpp" -o "$out/work.o" &
wait %1  # separate waits: under set -e, a failed compile on the left of && would not stop us
wait %2
c++ "$out/base.o" "$out/work.o" -o "$out/${variant}_ab" -lbenchmark_main -lbenchmark -lpthread
if [ "$variant" = coco_rle ] || [ "$variant" = generator ]; then
  /usr/bin/python3 "$root/bench/ab/coco_rle_masks.py" "${MVP_DATA_DIR:-$root/data}" "$out/masks.txt"
  export MVP_AB_RLE=$out/masks.txt
fi
MVP_DATA_DIR=${MVP_DATA_DIR:-$root/data} taskset -c "${MVP_AB_CPU:-0}" "$out/${variant}_ab" --benchmark_enable_random_interleaving=true \
  --benchmark_repetitions=20 --benchmark_min_time=0.1 --benchmark_report_aggregates_only=true \
  --benchmark_out="$out/result.json" --benchmark_out_format=json "$@" >/dev/null 2>"$out/context.txt"
grep -E "^Run on|^Load Average" "$out/context.txt" || true
/usr/bin/python3 - "$out/result.json" "$rev" <<'PY'
import json, sys
runs = {}
for b in json.load(open(sys.argv[1]))["benchmarks"]:
    if b.get("aggregate_name") == "median":
        name, tag = b["run_name"].rsplit("/", 1)
        runs.setdefault(name, {})[tag] = b["real_time"]
print(f"{'benchmark':24} {sys.argv[2][:12]:>12} {'work':>8}  work/base  (median ms, CPU 0)")
for name, t in runs.items():
    if "base" in t and "work" in t:
        print(f"{name:24} {t['base']:12.3f} {t['work']:8.3f}  {t['work'] / t['base']:9.3f}")
PY
