#!/usr/bin/env bash
# Mutation testing by hand-written one-token mutants (issue 30): each line of the list puts one
# small bug into the source (a flipped comparison, an off-by-one bound, a dropped rounding
# term), builds only the targets the line names, runs only the test executables it names, and
# restores the file. A mutant is KILLED when a test fails (or times out), SURVIVED when every
# test passes: a bug the tests would not see.
#
#   tests/mutants/run_mutants.sh [--build DIR] [--list FILE] [--only 1,5,7] [--jobs J]
#                                [--timeout S] [--no-baseline] [--results FILE]
#
# The list (default tests/mutants/mutants.txt), one mutant a line, '#' comments:
#   FILE|PATTERN|REPLACEMENT|TARGETS
# FILE relative to the repository root; PATTERN a literal string that must occur exactly once
# in FILE (else the mutant is STALE: the code moved, fix the line); REPLACEMENT the literal
# text put in its place; TARGETS the test executables to build and run, each NAME or
# NAME=FILTER (doctest -tc=FILTER), either followed by @VAR=VALUE to run that test with the
# variable in its environment, plus `lfm` when a test runs the program. No field may hold a
# '|'.
#
# The build folder must be configured already (cmake -S . -B build ...). Files are changed
# in place and restored from a copy (uncommitted edits survive; an interrupt restores too),
# then the targets are rebuilt from the restored sources. --only runs the given 1-based
# mutants; --no-baseline skips the first run of their tests on the unchanged source (which
# must pass: a test that already fails would "kill" every mutant). Exit status: 0 when no
# mutant survived, 1 when one did, 2 for a usage error, 3 when the baseline fails.
set -euo pipefail
root=$(cd "$(dirname "$0")/../.." && pwd)
build=$root/build list=$root/tests/mutants/mutants.txt only="" jobs=2 timeout=900 baseline=1 results=""
while [ $# -gt 0 ]; do
  case "$1" in
    --build) build=$(realpath "$2"); shift 2 ;;
    --list) list=$(realpath "$2"); shift 2 ;;
    --only) only=",$2,"; shift 2 ;;
    --jobs) jobs=$2; shift 2 ;;
    --timeout) timeout=$2; shift 2 ;;
    --no-baseline) baseline=""; shift ;;
    --results) results=$(realpath -m "$2"); shift 2 ;;
    -h|--help) sed -n '2,25p' "$0"; exit 0 ;;
    *) echo "run_mutants.sh: unknown option '$1' (see --help)" >&2; exit 2 ;;
  esac
done
[ -f "$build/CMakeCache.txt" ] || { echo "run_mutants.sh: $build is not a configured build folder (cmake -S . -B build first)" >&2; exit 2; }
[ -f "$list" ] || { echo "run_mutants.sh: no list $list" >&2; exit 2; }
cd "$root"
logs=$(mktemp -d "${TMPDIR:-/tmp}/lfm-mutants.XXXXXX")
backup="$logs/original"
current=""
restore() {
  if [ -n "$current" ]; then
    cat "$backup" > "$root/$current"  # new mtime: make rebuilds from the restored text
    current=""
  fi
}
trap 'restore' EXIT
trap 'restore; exit 130' INT
trap 'restore; exit 143' TERM

# build TARGET...: builds the executables (names before any '=').
build_targets() {
  local t=() w
  for w in "$@"; do t+=(--target "${w%%=*}"); done
  cmake --build "$build" -j"$jobs" "${t[@]}"
}
# run_tests TARGET...: 0 when every named test executable passes.
run_tests() {
  local w name filter var
  for w in "$@"; do
    var=""
    [[ "$w" == *@* ]] && var=${w#*@} && w=${w%%@*}
    name=${w%%=*}
    [ "$name" = lfm ] && continue
    filter=""
    [ "$w" != "$name" ] && filter=${w#*=}
    (cd "$build" && env ${var:+"$var"} timeout "$timeout" "$build/tests/$name" ${filter:+"-tc=$filter"}) || return 1
  done
}

mapfile -t lines < <(grep -v '^\s*\(#\|$\)' "$list")
if [ -n "$baseline" ]; then
  all=() i=0
  for l in "${lines[@]}"; do
    i=$((i + 1))
    [ -n "$only" ] && [[ "$only" != *",$i,"* ]] && continue
    IFS='|' read -r _ _ _ t <<< "$l"
    read -ra w <<< "$t"
    all+=("${w[@]}")
  done
  mapfile -t all < <(printf '%s\n' "${all[@]}" | sort -u)
  echo "baseline: building and running ${all[*]}"
  build_targets "${all[@]}" > "$logs/baseline.log" 2>&1 || { echo "baseline build failed: $logs/baseline.log" >&2; exit 3; }
  run_tests "${all[@]}" >> "$logs/baseline.log" 2>&1 || { echo "baseline tests fail on the unchanged source: $logs/baseline.log" >&2; exit 3; }
fi

killed=0 survived=0 invalid=0 n=0 touched=()
report="| # | verdict | file | mutant | tests |\n|---|---|---|---|---|\n"
for l in "${lines[@]}"; do
  n=$((n + 1))
  [ -n "$only" ] && [[ "$only" != *",$n,"* ]] && continue
  IFS='|' read -r file pattern replacement targets <<< "$l"
  read -ra tw <<< "$targets"
  verdict=""
  cp "$file" "$backup"
  if ! python3 - "$file" "$pattern" "$replacement" <<'PY'
import sys
path, pattern, replacement = sys.argv[1:4]
text = open(path, encoding="utf-8").read()
if text.count(pattern) != 1:
    sys.exit(1)
open(path, "w", encoding="utf-8").write(text.replace(pattern, replacement))
PY
  then
    verdict=STALE
  else
    current=$file
    touched+=("${tw[@]}")
    if ! build_targets "${tw[@]}" > "$logs/$n.log" 2>&1; then
      verdict=BUILD-FAILED
    elif run_tests "${tw[@]}" >> "$logs/$n.log" 2>&1; then
      verdict=SURVIVED
    else
      verdict=KILLED
    fi
    restore
  fi
  case $verdict in
    KILLED) killed=$((killed + 1)) ;;
    SURVIVED) survived=$((survived + 1)) ;;
    *) invalid=$((invalid + 1)) ;;
  esac
  printf '%3d %-12s %s: %s -> %s  [%s]\n' "$n" "$verdict" "$file" "$pattern" "$replacement" "$targets"
  report+="| $n | $verdict | \`$file\` | \`${pattern//|/\\|}\` → \`${replacement//|/\\|}\` | ${targets} |\n"
done

valid=$((killed + survived))
score="killed $killed of $valid mutants"
[ "$valid" -gt 0 ] && score+=" ($((100 * killed / valid))%)"
[ "$invalid" -gt 0 ] && score+="; $invalid stale or not building (not counted)"
echo "score: $score; logs in $logs"
if [ -n "$results" ]; then printf "%b\nScore: %s.\n" "$report" "$score" > "$results"; fi
if [ ${#touched[@]} -gt 0 ]; then
  mapfile -t touched < <(printf '%s\n' "${touched[@]}" | sort -u)
  echo "rebuilding ${touched[*]} from the restored sources"
  build_targets "${touched[@]}" > "$logs/restore.log" 2>&1 || echo "rebuild failed: $logs/restore.log" >&2
fi
[ "$survived" -eq 0 ]
