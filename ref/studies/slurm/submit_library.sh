#!/bin/bash
# Submits `lfm library` to Slurm: a job array of N shards (library.sbatch) and a merge job that
# starts when every shard succeeded (README "Model library"):
#
#   ref/studies/slurm/submit_library.sh [--shards N] [--wait] [--partition P] LFM MESHES OUT [lfm library options]
#
# N defaults to the number of meshes in MESHES (one mesh per task; at most that many). OUT ends
# up as a local run's OUT (library.md, library.csv, times.md, charts, results.json), with
# OUT/shards/I (each task's own outputs) and OUT/logs (Slurm's output of every job). Prints
# the two job ids. --wait: returns when the merge job ended, with its exit status (a failed
# shard cancels the merge: --kill-on-invalid-dep).
#
# Every path reaches the jobs as an argument of a script file (library.sbatch,
# library_merge.sbatch), never inside a command string (--wrap) that a shell would evaluate:
# LFM, MESHES and OUT may hold ', $(...), spaces or newlines (issue 30).
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
shards="" wait="" partition=()
while [ $# -gt 0 ]; do
  case "$1" in
    --shards) shards=$2; shift 2 ;;
    --wait) wait=1; shift ;;
    --partition) partition=(--partition "$2"); shift 2 ;;
    *) break ;;
  esac
done
if [ $# -lt 3 ]; then
  echo "submit_library.sh: usage: submit_library.sh [--shards N] [--wait] [--partition P] LFM MESHES OUT [options]" >&2
  exit 2
fi
LFM=$(realpath "$1") MESHES=$(realpath "$2") OUT=$(realpath -m "$3")
shift 3
if [ -z "$shards" ]; then
  shards=$(find "$MESHES" -maxdepth 1 -type f \( -iname '*.obj' -o -iname '*.off' -o -iname '*.ply' -o -iname '*.stl' \) | wc -l)
fi
if ! [ "$shards" -ge 1 ] 2>/dev/null; then
  echo "submit_library.sh: --shards: expected an integer >= 1 (MESHES holds no mesh?), got '$shards'" >&2
  exit 2
fi
mkdir -p "$OUT/logs"
# Slurm expands %x patterns in --output: a % of OUT itself is written %% to stay a %.
logs="${OUT//\%/%%}/logs"
array=$(sbatch --parsable "${partition[@]}" --array=0-$((shards - 1)) --output="$logs/shard-%a.out" \
  "$here/library.sbatch" "$LFM" "$MESHES" "$OUT" "$@")
array=${array%%;*}
merge_args=(--parsable "${partition[@]}" --job-name=lfm-library-merge --dependency="afterok:$array"
  --kill-on-invalid-dep=yes --output="$logs/merge.out")
[ -n "$wait" ] && merge_args+=(--wait)
echo "array job $array ($shards shards)"
set +e
merge=$(sbatch "${merge_args[@]}" "$here/library_merge.sbatch" "$LFM" "$OUT" "$shards")
status=$?
set -e
merge=${merge%%;*}
echo "merge job $merge"
# sbatch --wait exits 0 also when the merge never ran (a failed shard made its dependency
# impossible and Slurm cancelled it): the job's own state says whether it completed.
if [ -n "$wait" ] && [ "$status" -eq 0 ]; then
  state=$(scontrol show job "$merge" 2>/dev/null | grep -o 'JobState=[A-Z_]*' || true)
  if [ -n "$state" ] && [ "$state" != JobState=COMPLETED ]; then
    echo "submit_library.sh: the merge job $merge ended ${state#JobState=}, not COMPLETED (a shard failed? see $OUT/logs)" >&2
    status=1
  fi
fi
exit $status
