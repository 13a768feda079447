#!/bin/bash
# One shard of `lfm library` as a task of a Slurm job array (README "Model library"):
#
#   sbatch --array=0-$((N-1)) ref/studies/slurm/library.sbatch LFM MESHES OUT [lfm library options]
#
# Task i of the N tasks runs `LFM library --meshes MESHES --shard i/N --out OUT/shards/i ...`
# with as many threads as Slurm gave it (--cpus-per-task, default 1); the shards' folders are
# merged afterwards by `LFM library merge OUT/shards/* --out OUT` (submit_library.sh submits
# that as a job that waits for the array). MESHES and OUT must be visible from every node
# (a shared file system); each task's temporary files go to TMPDIR (node-local if set).
#SBATCH --job-name=lfm-library
#SBATCH --cpus-per-task=1
set -euo pipefail

if [ $# -lt 3 ]; then
  echo "library.sbatch: usage: sbatch --array=0-(N-1) library.sbatch LFM MESHES OUT [options]" >&2
  exit 2
fi
LFM=$1 MESHES=$2 OUT=$3
shift 3
if [ -z "${SLURM_ARRAY_TASK_ID:-}" ]; then
  echo "library.sbatch: not a job array task (submit with sbatch --array=0-(N-1))" >&2
  exit 2
fi
i=$SLURM_ARRAY_TASK_ID
n=${SLURM_ARRAY_TASK_COUNT:-$((SLURM_ARRAY_TASK_MAX + 1))}
threads=(--threads "${SLURM_CPUS_PER_TASK:-1}")
for a in "$@"; do
  [ "$a" = "--threads" ] && threads=()
done
mkdir -p "$OUT/shards"
exec "$LFM" library --meshes "$MESHES" --shard "$i/$n" --out "$OUT/shards/$i" "${threads[@]}" "$@"
