#!/usr/bin/env bash
# tests/fuzz/run.sh BUILD SECONDS [HARNESS...]: fuzz each harness (default:
# all) for SECONDS on a working corpus seeded from problems/ and tests/data,
# with its dictionary.  A crash leaves its input in BUILD/fuzz-work/NAME/ and
# fails the script: minimise it and add it to tests/fuzz/regressions/NAME/.
# Prints the count of inputs each harness ran.
set -euo pipefail
src=$(cd "$(dirname "$0")/../.." && pwd)
build=${1:?usage: run.sh BUILD SECONDS [HARNESS...]}
secs=${2:?usage: run.sh BUILD SECONDS [HARNESS...]}
shift 2
harnesses=("$@")
((${#harnesses[@]})) || harnesses=(scene curve problem simulate)
export ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=1:abort_on_error=1}
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}
export MORPHO_SOURCE=$src
status=0
for h in "${harnesses[@]}"; do
  case $h in
    curve) seeds=("$src/problems/actuators" "$src/tests/data"); dict=$src/tests/fuzz/curve.dict ;;
    *) seeds=("$src/problems" "$src/tests/data"); dict=$src/tests/fuzz/scene.dict ;;
  esac
  work=$build/fuzz-work/$h
  mkdir -p "$work/corpus" "$work/crashes"
  log=$work/log
  # -timeout: the largest valid scenes (10^6 generated elements, load/pattern.h)
  # take tens of seconds each under ASan (3.5 s for 3.5e5 elements without it),
  # so a hang is an input running 120 s; -rss_limit_mb: within the machine's memory
  if (cd "$work" && "$build/tests/fuzz/fuzz_$h" -max_total_time="$secs" -timeout=120 -rss_limit_mb=4096 \
      -dict="$dict" -artifact_prefix="$work/crashes/" -print_final_stats=1 \
      "$work/corpus" "${seeds[@]}" "$src/tests/fuzz/regressions/$h") >"$log" 2>&1; then
    runs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log" | tail -1)
    echo "fuzz $h: ${runs:-?} inputs in ${secs} s, no crash"
  else
    echo "fuzz $h: FAILED, input in $work/crashes/:" >&2
    grep -E "ERROR|SUMMARY|runtime error|Test unit written" "$log" | head -20 >&2
    status=1
  fi
done
exit $status
