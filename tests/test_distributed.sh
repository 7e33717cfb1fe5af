#!/usr/bin/env bash
# test_distributed.sh: sweeps and searches across layouts (ranks x threads),
# killed and resumed from the journal, and the journal's refusals (issue 8).
#   bash test_distributed.sh MORPHO SOURCE_DIR
# The MPI parts run when the tool was built with MPI (MORPHO_MPI=ON in the
# environment, set by tests/CMakeLists.txt) and mpirun is there; they are
# skipped, and said to be, otherwise.
set -u
MORPHO=$1
SRC=$2
WORK=$(mktemp -d "${TMPDIR:-/tmp}/morpho-dist.XXXXXX")
trap 'rm -rf "$WORK"' EXIT
cd "$WORK" || exit 1

fails=0
checks=0
bad() { fails=$((fails + 1)); echo "FAIL: $*" >&2; }
ok() { checks=$((checks + 1)); }

MPIRUN=()
if [ "${MORPHO_MPI:-OFF}" = "ON" ] && command -v mpirun > /dev/null; then
  # Open MPI never frees what MPI_Init and its dlopen'ed plugins allocate
  # (LeakSanitizer reports some 120 KB in 3350 blocks, most in unnamed
  # plugin modules that no suppression can name), so the ranks run without
  # the leak check; everything else of the sanitizer build still applies.
  MPIRUN=(env "ASAN_OPTIONS=${ASAN_OPTIONS:-}:detect_leaks=0" mpirun --oversubscribe -n 2)
  [ "$(id -u)" = 0 ] && MPIRUN+=(--allow-run-as-root)
else
  echo "MPI not built (MORPHO_MPI=${MORPHO_MPI:-OFF}) or no mpirun: the 2-rank layouts are skipped"
fi

# scenes: a small S5 grid, a grid with failing points, a small waveform search
python3 - "$SRC" <<'PY'
import json, sys
src = sys.argv[1]
s = json.load(open(src + '/problems/figS5-sweep-2d.json'))
s['sweep']['reference']['scene'] = src + '/problems/fig3-config1.json'
s['sweep']['variables'][0]['n'] = 5
s['sweep']['variables'][1]['n'] = 4
json.dump(s, open('small.json', 'w'), indent=1)
s['sweep']['variables'][1]['n'] = 5                       # another scene: refused by --resume
json.dump(s, open('other.json', 'w'), indent=1)
s['sweep']['variables'][0]['n'] = 3                       # max_steps 20 fails (too much work)
s['sweep']['variables'][1] = {"name": "max_steps", "path": "simulate.max_steps", "values": [20, 100000]}
json.dump(s, open('failing.json', 'w'), indent=1)
s = json.load(open(src + '/problems/figS5-sweep-2d.json'))
s['sweep']['reference']['scene'] = src + '/problems/fig3-config1.json'
s['sweep']['variables'][0]['n'] = 16
s['sweep']['variables'][1]['n'] = 16
json.dump(s, open('long.json', 'w'), indent=1)
PY

# run LAYOUT OUT ARGS...: LAYOUT is RxT (ranks x threads)
run() {
  local layout=$1 out=$2
  shift 2
  local ranks=${layout%x*} threads=${layout#*x}
  if [ "$ranks" = 1 ]; then
    "$MORPHO" "$@" --out "$out" --threads "$threads" --quiet
  else
    "${MPIRUN[@]}" "$MORPHO" "$@" --out "$out" --threads "$threads" --quiet
  fi
}
LAYOUTS="1x1 1x2"
[ ${#MPIRUN[@]} -gt 0 ] && LAYOUTS="1x1 1x2 2x1 2x2"
no_timings() { grep -v '"wall_s"\|"threads"' "$1"; }

# 1. the same files whatever the layout: a sweep and a multistart
for L in $LAYOUTS; do
  run "$L" "sw-$L" sweep small.json || bad "sweep $L failed"
  run "$L" "op-$L" optimize "$SRC/problems/opt-waveform-area.json" --starts 1 --max-evals 8 || bad "optimize $L failed"
  run "$L" "fl-$L" sweep failing.json || bad "sweep of failing points $L did not complete"
done
for L in $LAYOUTS; do
  [ "$L" = 1x1 ] && continue
  cmp -s sw-1x1/sweep.csv "sw-$L/sweep.csv" && ok || bad "sweep.csv of $L differs from 1x1"
  cmp -s fl-1x1/sweep.csv "fl-$L/sweep.csv" && ok || bad "sweep.csv with failures of $L differs from 1x1"
  for f in history.csv best-scene.json; do
    cmp -s "op-1x1/$f" "op-$L/$f" && ok || bad "$f of $L differs from 1x1"
  done
  cmp -s <(no_timings op-1x1/optimum.json) <(no_timings "op-$L/optimum.json") && ok || bad "optimum.json of $L differs from 1x1"
done
# the summary line says what ran: ranks x threads under mpirun
if [ ${#MPIRUN[@]} -gt 0 ]; then
  "${MPIRUN[@]}" "$MORPHO" sweep small.json --out sw-layout --threads 1 > layout.txt 2>&1
  grep -q "s on 2 ranks x 1 thread$" layout.txt && ok || bad "the 2x1 sweep's line: $(grep ' s on ' layout.txt)"
  # bad input that only one rank sees (rank 1's scene is missing, as on a node without the
  # file): every rank stops with exit 2, rank 0 prints rank 1's message once, nothing written;
  # before, rank 1 left alone and rank 0 waited for it for ever (the timeout fails the check)
  one=("${MPIRUN[@]}") # the same launcher with -n 1 per program
  for i in "${!one[@]}"; do [ "${one[$i]}" = "-n" ] && one[$((i + 1))]=1; done
  timeout 120 "${one[@]}" "$MORPHO" sweep small.json --out sw-one-bad --quiet : -n 1 "$MORPHO" sweep missing.json \
    --out sw-one-bad --quiet > one-bad.txt 2>&1
  rc=$?
  [ "$rc" = 2 ] && ok || bad "bad input on rank 1 only: exit $rc, expected 2 ($(head -c 300 one-bad.txt))"
  [ "$(grep -c 'missing.json' one-bad.txt)" = 1 ] && ok || bad "bad input on rank 1 only: $(head -c 300 one-bad.txt)"
  [ ! -e sw-one-bad ] && ok || bad "bad input on rank 1 only: sw-one-bad was written"
fi
# 2. a simulation that fails is a counted, failed point, on whichever rank ran it
for L in $LAYOUTS; do
  n=$(awk -F, 'NR > 1 && $7 == 0 && /too much work/' "fl-$L/sweep.csv" | wc -l)
  [ "$n" = 3 ] && ok || bad "$L: expected 3 failed points (max_steps 20) in sweep.csv, found $n"
done

# 3. killed part-way (SIGKILL), its last line cut, resumed: the files of an uninterrupted run
run 1x2 full sweep long.json || bad "uninterrupted long sweep failed"
lines() { [ -f "$1" ] && wc -l < "$1" || echo 0; }
kill_and_resume() { # NAME RESUME_LAYOUT
  local name=$1 layout=$2
  "$MORPHO" sweep long.json --out "$name" --threads 1 --quiet &
  local pid=$!
  for _ in $(seq 1 600); do
    [ "$(lines "$name/journal.txt")" -ge 40 ] && break
    sleep 0.05
  done
  kill -KILL "$pid" 2> /dev/null
  wait "$pid" 2> /dev/null
  local done_before
  done_before=$(($(lines "$name/journal.txt") - 1))
  if [ "$done_before" -lt 39 ] || [ "$done_before" -ge 256 ]; then
    bad "$name: the kill was not part-way ($done_before of 256 points journaled)"
    return
  fi
  [ -f "$name/sweep.csv" ] && bad "$name: a killed run wrote sweep.csv"
  # a line cut in the middle, as a kill during a write leaves it
  tail -n 1 "$name/journal.txt" | head -c 40 >> "$name/journal.txt"
  run "$layout" "$name" sweep long.json --resume || bad "$name: resume ($layout) failed"
  cmp -s full/sweep.csv "$name/sweep.csv" && ok || bad "$name: resumed sweep.csv differs from the uninterrupted run"
  # every point once: the journaled ones skipped, the cut line dropped
  local n
  n=$(($(lines "$name/journal.txt") - 1))
  [ "$n" = 256 ] && ok || bad "$name: journal has $n task lines after the resume, expected 256"
  tail -c 1 "$name/journal.txt" | od -c | grep -q '\\n' && ok || bad "$name: journal does not end with a full line"
}
kill_and_resume killed-1 1x2
[ ${#MPIRUN[@]} -gt 0 ] && kill_and_resume killed-2 2x2

# 4. a journal of another scene is refused with exit status 2, nothing written
cp sw-1x1/sweep.csv before.csv
"$MORPHO" sweep other.json --out sw-1x1 --resume --quiet 2> refused.txt
rc=$?
[ $rc = 2 ] && ok || bad "a journal of another scene: exit status $rc, expected 2"
grep -q "journal.txt:1:1: the journal is of another scene" refused.txt && ok || bad "no clear message: $(cat refused.txt)"
cmp -s before.csv sw-1x1/sweep.csv && ok || bad "the refused run changed sweep.csv"
"$MORPHO" optimize "$SRC/problems/opt-waveform-area.json" --starts 2 --max-evals 8 --out op-1x1 --resume --quiet 2> refused2.txt
rc=$?
[ $rc = 2 ] && grep -q "other settings" refused2.txt && ok || bad "a journal of other settings (--starts): exit $rc, $(cat refused2.txt)"
# resuming a finished search recomputes nothing and writes the same files
run 1x1 op-1x1 optimize "$SRC/problems/opt-waveform-area.json" --starts 1 --max-evals 8 --resume || bad "resume of a finished search failed"
cmp -s op-1x2/history.csv op-1x1/history.csv && ok || bad "resumed finished search: history.csv differs"

# 5. a rank that dies stops the run with a message, no hang
if [ ${#MPIRUN[@]} -gt 0 ]; then
  "${MPIRUN[@]}" "$MORPHO" sweep long.json --out dead --threads 1 --quiet 2> dead.txt &
  mpid=$!
  victim=""
  for _ in $(seq 1 400); do
    for p in $(pgrep -P "$mpid"); do
      tr '\0' '\n' < "/proc/$p/environ" 2> /dev/null | grep -qx 'OMPI_COMM_WORLD_RANK=1' && victim=$p
    done
    [ -n "$victim" ] && [ "$(lines dead/journal.txt)" -ge 20 ] && break
    sleep 0.05
  done
  if [ -z "$victim" ]; then
    bad "could not find rank 1 of the run"
    kill -KILL "$mpid" 2> /dev/null
  else
    kill -KILL "$victim"
    for _ in $(seq 1 600); do
      kill -0 "$mpid" 2> /dev/null || break
      sleep 0.05
    done
    if kill -0 "$mpid" 2> /dev/null; then
      bad "the run still hangs 30 s after rank 1 died"
      kill -KILL "$mpid"
    fi
  fi
  wait "$mpid"
  rc=$?
  [ $rc != 0 ] && ok || bad "a run that lost a rank exited with 0"
  grep -q "stopped by the MPI launcher.*--resume" dead.txt && ok || bad "no clear message after a rank died: $(head -c 600 dead.txt)"
  run 2x1 dead sweep long.json --resume || bad "resume after a dead rank failed"
  cmp -s full/sweep.csv dead/sweep.csv && ok || bad "resumed after a dead rank: sweep.csv differs"
fi

echo "$checks passed, $fails failed"
[ $fails -eq 0 ]
