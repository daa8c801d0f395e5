#!/usr/bin/env bash
# Run the libFuzzer targets (tests/fuzz; docs/reliability.md) for longer than
# ctest -L fuzz does.
#
#   tools/fuzz.sh [TARGET|all] [SECONDS] [JOBS]
#
# TARGET: fuzz_command_gate, fuzz_log_reader, ... (default: all, one after the
# other); SECONDS per target (default 60); JOBS parallel fuzzing processes per
# target (default 1). Builds the fuzz preset first (clang from Debian:
# tools/quickstart.sh deps). New inputs go to build-fuzz/fuzz/TARGET/, crashes
# to build-fuzz/fuzz/crashes/TARGET/ (copy a crash into tests/fuzz/corpus/TARGET/
# with its fix, so ctest -L fuzz replays it). Prints, per target, the inputs
# executed and the coverage reached, as one line each (the last lines).
set -euo pipefail
cd "$(dirname "$0")/.."
if [[ "${1:-}" == "-h" || "${1:-}" == "--help" ]]; then
  sed -n '2,14p' "$0" | sed 's/^# \{0,1\}//'
  exit 0
fi
target=${1:-all}
seconds=${2:-60}
jobs=${3:-1}
[[ "$seconds" =~ ^[0-9]+$ ]] || { echo "fuzz.sh: SECONDS must be a whole number, got '$seconds'" >&2; exit 2; }
[[ "$jobs" =~ ^[0-9]+$ && "$jobs" -ge 1 ]] || { echo "fuzz.sh: JOBS must be a whole number >= 1, got '$jobs'" >&2; exit 2; }
command -v clang++ >/dev/null || { echo "fuzz.sh: needs clang++ (tools/quickstart.sh deps)" >&2; exit 2; }
[[ -f build-fuzz/build.ninja ]] || cmake --preset fuzz >/dev/null
cmake --build --preset fuzz
targets=()
if [[ "$target" == all ]]; then
  for f in tests/fuzz/fuzz_*.cpp; do targets+=("$(basename "$f" .cpp)"); done
else
  [[ -f "tests/fuzz/$target.cpp" ]] || { echo "fuzz.sh: no target '$target' (tests/fuzz/fuzz_*.cpp)" >&2; exit 2; }
  targets=("$target")
fi
summary=()
status=0
for t in "${targets[@]}"; do
  out=build-fuzz/fuzz/$t crashes=build-fuzz/fuzz/crashes/$t
  mkdir -p "$out" "$crashes"
  log=build-fuzz/fuzz/$t-$(date +%Y%m%d-%H%M%S).log
  echo "== $t: $seconds s, $jobs job(s); log $log"
  set +e
  if [[ "$jobs" -gt 1 ]]; then
    "build-fuzz/bin/$t" -max_total_time="$seconds" -jobs="$jobs" -workers="$jobs" -print_final_stats=1 \
      -max_len=65536 -artifact_prefix="$crashes/" "$out" "tests/fuzz/corpus/$t" >"$log" 2>&1
  else
    "build-fuzz/bin/$t" -max_total_time="$seconds" -print_final_stats=1 -max_len=65536 \
      -artifact_prefix="$crashes/" "$out" "tests/fuzz/corpus/$t" >"$log" 2>&1
  fi
  rc=$?
  set -e
  [[ "$rc" -eq 0 ]] || status=1
  logs=("$log")
  if [[ "$jobs" -gt 1 ]]; then logs=(fuzz-*.log); fi
  execs=$(cat "${logs[@]}" 2>/dev/null | sed -n 's/^stat::number_of_executed_units: *//p' | awk '{s+=$1} END{print s+0}')
  cov=$(cat "${logs[@]}" 2>/dev/null | grep -o 'cov: [0-9]*' | tail -1 | awk '{print $2}' || true)
  if [[ "$jobs" -gt 1 ]]; then mv fuzz-*.log "build-fuzz/fuzz/" 2>/dev/null || true; fi
  line="$t: $execs inputs in $seconds s, coverage $cov edges, exit $rc"
  if [[ "$rc" -ne 0 ]]; then line+=" (crash: $crashes/)"; fi
  summary+=("$line")
done
printf '%s\n' "${summary[@]}"
exit "$status"
