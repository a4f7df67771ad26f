#!/usr/bin/env bash
# Builds the libFuzzer targets of fuzz/ with Debian's clang (clang-14, libclang-rt-14-dev) in
# ./build-fuzz and runs each on its seed corpus (fuzz/corpus/<target>) for a bounded number of
# inputs:
#   bash scripts/fuzz.sh [RUNS]     RUNS inputs per target (default $MVP_FUZZ_RUNS or 200000)
# New inputs that reach new code go to build-fuzz/corpus/<target> (the seeds in the repository
# stay as they are); a finding stops with the crashing input saved as build-fuzz/crash-*.
# Prints one line per target: runs, coverage, corpus size, time. docs/RELIABILITY.md records
# the runs and what they found.
set -euo pipefail
cd "$(dirname "$0")/.."
runs=${1:-${MVP_FUZZ_RUNS:-200000}}
cmake -S . -B build-fuzz -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_COMPILER=clang++ \
  -DMVP_BUILD_FUZZERS=ON -DMVP_BUILD_TESTS=OFF -DMVP_BUILD_BENCHMARKS=OFF \
  -DMVP_BUILD_EXAMPLES=OFF -DMVP_BUILD_PYTHON=OFF -DMVP_INSTALL=OFF > /dev/null
cmake --build build-fuzz -j"$(nproc)"
export ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1
for target in calib npy coco_rle mask_table image_header; do
  work=build-fuzz/corpus/$target
  mkdir -p "$work"
  flags=(-runs="$runs" -max_len=4096 -timeout=10 -rss_limit_mb=2048 -print_final_stats=1
         -artifact_prefix=build-fuzz/crash-"$target"-)
  case $target in calib | coco_rle) flags+=(-dict=fuzz/calib.dict) ;; esac
  start=$SECONDS
  log=build-fuzz/fuzz_$target.log
  if ! build-fuzz/fuzz/fuzz_$target "${flags[@]}" "$work" "fuzz/corpus/$target" > "$log" 2>&1; then
    tail -40 "$log"
    echo "fuzz_$target: FINDING (input saved as build-fuzz/crash-$target-*)" >&2
    exit 1
  fi
  printf 'fuzz_%-13s %s runs, %s, corpus %s files, %d s\n' "$target" \
    "$(grep -o 'stat::number_of_executed_units: [0-9]*' "$log" | grep -o '[0-9]*$')" \
    "$(grep -o 'cov: [0-9]* ft: [0-9]*' "$log" | tail -1)" \
    "$(find "$work" -type f | wc -l)" "$((SECONDS - start))"
done
