#!/usr/bin/env bash
# Runs every fuzz target (or the ones named) RUNS times, one at a time under nice (10), from the
# committed corpus, and prints the README's table row of each: runs, corpus files and bytes,
# findings fixed (the inputs in ref/fuzz/regressions/NAME). Needs the libFuzzer build:
#   CXX=clang++ cmake -S . -B build-fuzz -DLFM_FUZZ=ON -DLFM_BUILD_TESTS=OFF
#   cmake --build build-fuzz -j2 --target lfm_fuzz_programs
#   ref/fuzz/run_fuzzers.sh build-fuzz 1000000 [NAME...]
# LFM_FUZZ_SECONDS=S also stops each target after S seconds (-max_total_time): a target that
# does not reach RUNS in that time gets its real count in the row.
# With LFM_FUZZ_MERGE=1 the corpus is then minimized (-merge=1) over the committed inputs and
# what this run found, trimmed (below) and written back to ref/fuzz/corpus/NAME. A finding stops the script
# with exit 1; its input is in $LFM_FUZZ_WORK (default: a temporary folder, kept then).
# Exit 2: usage.
set -uo pipefail
[ $# -ge 2 ] || { echo "usage: $0 BUILD_FUZZ RUNS [NAME...]" >&2; exit 2; }
BUILD=$(realpath "$1")
RUNS=$2
shift 2
HERE=$(cd "$(dirname "$0")" && pwd)
TARGETS=("$@")
if [ ${#TARGETS[@]} -eq 0 ]; then
  TARGETS=(mesh_obj mesh_off mesh_ply calibration case_json bundle_manifest lfr lfmat matrix_text kit_manifest
           draw_list draw_list_file)
fi
WORK=${LFM_FUZZ_WORK:-$(mktemp -d)}
mkdir -p "$WORK"
# Any undefined behaviour, any allocation above 512 MB (the inputs are at most a few hundred
# kilobytes: such an allocation is a count sized before it was checked), any input taking more
# than 20 s, and any leak are findings.
export UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
for t in "${TARGETS[@]}"; do
  program="$BUILD/lfm_fuzz_$t"
  [ -x "$program" ] || { echo "$program: not built (cmake --build $1 --target lfm_fuzz_programs)" >&2; exit 2; }
  rm -rf "$WORK/$t" && mkdir -p "$WORK/$t" "$WORK/artifacts"
  cp "$HERE/corpus/$t"/* "$WORK/$t/"
  limit=()
  [ -n "${LFM_FUZZ_SECONDS:-}" ] && limit=(-max_total_time="$LFM_FUZZ_SECONDS")
  nice -n 10 "$program" -runs="$RUNS" "${limit[@]}" -malloc_limit_mb=512 -rss_limit_mb=2048 -timeout=20 \
    -artifact_prefix="$WORK/artifacts/$t-" -print_final_stats=1 "$WORK/$t" > "$WORK/$t.log" 2>&1
  rc=$?
  runs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$WORK/$t.log" | tail -n 1)
  if [ $rc -ne 0 ]; then
    echo "$t: a finding after ${runs:-?} runs (exit $rc): $(ls "$WORK/artifacts" | grep "^$t-" | head -n 1); log $WORK/$t.log" >&2
    exit 1
  fi
  if [ "${LFM_FUZZ_MERGE:-0}" = 1 ]; then
    rm -rf "$WORK/$t.merged" && mkdir -p "$WORK/$t.merged"
    nice -n 19 "$program" -merge=1 "$WORK/$t.merged" "$HERE/corpus/$t" "$WORK/$t" > "$WORK/$t.merge.log" 2>&1 ||
      { echo "$t: merge failed, log $WORK/$t.merge.log" >&2; exit 1; }
    rm -rf "$HERE/corpus/$t" && mv "$WORK/$t.merged" "$HERE/corpus/$t"
    # Committed small: the seeds (LFM_FUZZ_SEEDS/NAME, from make_seeds.sh), then the smallest
    # merged inputs while the target's corpus stays within LFM_FUZZ_KEEP_BYTES (64 KB).
    python3 "$HERE/trim_corpus.py" "$HERE/corpus/$t" "${LFM_FUZZ_SEEDS:-}/$t" "${LFM_FUZZ_KEEP_BYTES:-65536}"
  fi
  files=$(find "$HERE/corpus/$t" -type f | wc -l)
  bytes=$(find "$HERE/corpus/$t" -type f -printf '%s\n' | awk '{s += $1} END {print s + 0}')
  fixed=$(find "$HERE/regressions/$t" -type f 2>/dev/null | wc -l)
  printf '| `%s` | %s | %s | %s | %s |\n' "$t" "$runs" "$files" "$bytes" "$fixed"
done
[ -n "${LFM_FUZZ_WORK:-}" ] || rm -rf "$WORK"
