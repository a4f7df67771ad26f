#!/bin/bash
# `mvp dataset` as a Slurm job array: task I of N runs shard I/N (docs/DATASET.md).
#
#   sbatch --array=0-31 tools/mvp/dataset/slurm_array.sh nuscenes \
#       --root /data/nuscenes --detections /data/nuscenes_det --out /data/nuscenes_virtual
#   # afterwards, or to find what a failed task left:
#   mvp dataset verify --out /data/nuscenes_virtual
#
# The arguments are those of `mvp dataset` without --shard and --jobs. Shards are contiguous
# parts of the token-sorted sweeps, so the union of all tasks is exactly a single run. A task
# that is preempted, killed or requeued resumes from its shard's manifest when it runs again
# (sbatch --requeue, or resubmit only the failed indices: sbatch --array=3,17 ...). The exit
# status is non-zero when a sweep of the shard failed; the manifest names it and its error.
#
# Set MVP to the mvp executable if it is not on PATH.
#SBATCH --job-name=mvp-dataset
#SBATCH --cpus-per-task=8
#SBATCH --mem=4G
#SBATCH --time=04:00:00
#SBATCH --requeue
#SBATCH --output=mvp-dataset-%A_%a.log
set -euo pipefail
: "${SLURM_ARRAY_TASK_ID:?run this script with sbatch --array=0-(N-1)}"
: "${SLURM_ARRAY_TASK_COUNT:?run this script with sbatch --array=0-(N-1)}"
exec "${MVP:-mvp}" dataset "$@" \
  --shard "${SLURM_ARRAY_TASK_ID}/${SLURM_ARRAY_TASK_COUNT}" \
  --jobs "${SLURM_CPUS_PER_TASK:-1}" --progress-interval 60
