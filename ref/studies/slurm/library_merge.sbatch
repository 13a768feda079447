#!/bin/bash
# The merge job of a sharded `lfm library` (submit_library.sh submits it after the job array):
#
#   sbatch --dependency=afterok:ARRAY ref/studies/slurm/library_merge.sbatch LFM OUT N
#
# runs `LFM library merge OUT/shards/0 ... OUT/shards/(N-1) --out OUT`. The paths arrive as
# arguments and are used only as quoted words ("$LFM", "${dirs[@]}"), never as a command
# string a shell evaluates: an OUT holding ', $(...), spaces or a newline stays one path
# (issue 30; tests/slurm_test.cpp submits such an OUT on a real cluster).
#SBATCH --job-name=lfm-library-merge
set -euo pipefail

if [ $# -ne 3 ] || ! [ "$3" -ge 1 ] 2>/dev/null; then
  echo "library_merge.sbatch: usage: sbatch library_merge.sbatch LFM OUT N (N >= 1 shards)" >&2
  exit 2
fi
LFM=$1 OUT=$2 n=$3
dirs=()
for ((i = 0; i < n; i++)); do dirs+=("$OUT/shards/$i"); done
exec "$LFM" library merge "${dirs[@]}" --out "$OUT"
