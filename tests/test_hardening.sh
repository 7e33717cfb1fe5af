#!/bin/bash
# test_hardening.sh: inputs that once crashed, hung or were caught too late.
#   bash test_hardening.sh MORPHO_BINARY SOURCE_DIR
#
# - a source whose period is tiny beside the longest one (the corner count
#   overflowed), a duration of 1e308 and a delay of 1e300: exit 2 at load,
#   located at the source's waveform, nothing written; so is a period of 1e-300 s,
#   and a pressure of 1e300 Pa (or -2e8 Pa) in a trapezoid or a list of points;
# - a scene that is a device (/dev/zero) or larger than the input cap: exit 2;
# - --out naming a regular file, a folder that cannot be made (/proc/..., also
#   for root), and a 5000-character scene name: exit 2 before the run (nothing
#   on stdout, nothing created, the check's probe removed);
# - a scene path of 3000 or 6000 characters: the message shows "..." and the
#   path's last 200 characters, and keeps its ", expected ...";
# - a curve CSV or a scene that starts with a UTF-8 byte-order mark loads, and so
#   does a curve whose lines end in a lone CR (its errors still name the line);
# - runs whose solver fails (CVODE, IDA, ARKODE flags) exit 1: under the CI's
#   AddressSanitizer build (detect_leaks=1) a leak on that path is reported
#   on stderr, and every case here fails on a sanitizer report;
# - -h works on every command; `reproduce --only optimize` and `optimise`
#   are both accepted (checked with --results on a file: exit 2 before any part);
# - misspelt shapes, node ids, types and settings get a "did you mean".
set -u

MORPHO=${1:?usage: test_hardening.sh MORPHO SOURCE_DIR}
SRC=${2:?usage: test_hardening.sh MORPHO SOURCE_DIR}
. "$SRC/tests/harness.sh"
harness_begin hardening
cp "$SRC/tests/data/issue-config4.json" base.json || exit 1

# expect_exit NAME STATUS NEEDLE ARGS...: exit STATUS, stderr contains NEEDLE, nothing on stdout, no out-NAME
expect_exit() {
  case_name=$1
  local want=$2 needle=$3
  shift 3
  run "$@"
  if [ "$rc" -eq "$want" ]; then ok; else bad "exit status $rc, expected $want (stderr: $(head -c 600 stderr.txt))"; fi
  if grep -q -F -- "$needle" stderr.txt; then ok; else bad "stderr lacks '$needle': $(head -c 600 stderr.txt)"; fi
  if [ "$want" -ne 2 ] || [ ! -s stdout.txt ]; then ok; else bad "stdout not empty: $(head -c 300 stdout.txt)"; fi
  if [ ! -e "out-$case_name" ]; then ok; else bad "out-$case_name was created"; fi
  # a sanitizer build reports leaks and errors on stderr (LeakSanitizer keeps a nonzero exit status)
  if ! grep -q "Sanitizer" stderr.txt; then ok; else bad "sanitizer report: $(grep -m 3 -E "Sanitizer|leaked" stderr.txt)"; fi
}

# ---- times and periods the engine cannot represent ---------------------------------
sed -e 's/^\(    {"id": "supply".*}}\)$/\1,\n    {"id": "fast", "waveform": {"shape": "trapezoid", "low": 0, "high": 1e3, "rise": 1e-9, "hold": 1e-9, "fall": 1e-9}}/' base.json >ratio.json
line=$(grep -n '"id": "fast"' ratio.json | cut -d: -f1)
expect_exit ratio 2 "ratio.json:$line:" simulate ratio.json --out out-ratio
if [[ "$msg" == *"sources[1].waveform: "*"corners"*", expected at most"* ]]; then ok; else bad "message: $msg"; fi

sed -e 's/"fall": 5.0/"fall": 1e308/' base.json >fall.json
expect_exit fall 2 "fall.json:6:" simulate fall.json --out out-fall
if [[ "$msg" == *"sources[0].waveform: "*"duration 1e+308 s, expected"* ]]; then ok; else bad "message: $msg"; fi

sed -e 's/"rest": 0.0}/"rest": 0.0, "delay": 1e300}/' base.json >delay.json
expect_exit delay 2 "delay.json:6:" simulate delay.json --out out-delay
# periods below MO_WAVEFORM_MIN_PERIOD (CVODE's stop time fell behind its start: exit 1)
sed -e 's/"rise": 1.0, "hold": 12.0, "fall": 5.0/"rise": 1e-300, "hold": 1e-300, "fall": 1e-300/' base.json >tiny-trap.json
expect_exit tiny-trap 2 "tiny-trap.json:6:34: sources[0].waveform: period 3e-300 s, expected" simulate tiny-trap.json --out out-tiny-trap
sed -e 's/{"shape": "trapezoid".*}}$/{"shape": "points", "points": [[0, 0], [1e-300, 3e5]]}}/' base.json >tiny-points.json
expect_exit tiny-points 2 "tiny-points.json:6:34: sources[0].waveform: period 1e-300 s, expected" simulate tiny-points.json --out out-tiny-points
# pressures beyond MO_PRESSURE_MAX (physics/limits.h) (a high of 1e300 Pa warned, then every method failed: exit 1)
sed -e 's/"high": 3.0e5/"high": 1e300/' base.json >huge-high.json
expect_exit huge-high 2 "huge-high.json:6:34: sources[0].waveform: pressure 1e+300 Pa at t = 1 s, expected |p| <= 1e+08 Pa" simulate huge-high.json --out out-huge-high
sed -e 's/{"shape": "trapezoid".*}}$/{"shape": "points", "points": [[0, 0], [1, -2e8], [2, 0]]}}/' base.json >huge-points.json
expect_exit huge-points 2 "huge-points.json:6:34: sources[0].waveform: pressure -2e+08 Pa at t = 1 s, expected" simulate huge-points.json --out out-huge-points

# ---- inputs that should not be read ----------------------------------------------------
expect_exit devzero 2 "not a regular file" simulate /dev/zero --out out-devzero
truncate -s 65M big.json
expect_exit big 2 "expected at most" simulate big.json --out out-big

# ---- output paths checked before the run ------------------------------------------------
echo keep >afile
expect_exit outfile 2 "--out: afile exists and is not a folder" simulate base.json --out afile
if [ "$(cat afile)" = keep ]; then ok; else bad "afile was changed"; fi
# a folder that cannot be made, even by root for whom access() says writable (/proc): bad
# input before the run, one located line, nothing written (it failed after the run, exit 1)
if [ -d /proc/self ]; then
  expect_exit proc 2 "--out: " simulate base.json --out /proc/morpho-out
  if [[ "$msg" == *"/proc"*", expected a folder the outputs can go in" ]]; then ok; else bad "message: $msg"; fi
  if [ "$(wc -l <stderr.txt)" -eq 1 ]; then ok; else bad "$(wc -l <stderr.txt) lines on stderr, expected 1"; fi
  if [ ! -e /proc/morpho-out ]; then ok; else bad "/proc/morpho-out exists"; fi
fi
# the check's probe leaves nothing behind: a run refused for its scene creates no folder
sed -e 's/"length": 0.010}/"length": -1}/' base.json >probe.json
expect_exit probe 2 "probe.json:" simulate probe.json --out out-probe/sub
mkdir existing
expect_exit probe-existing 2 "probe.json:" simulate probe.json --out existing
if [ -z "$(ls -A existing)" ]; then ok; else bad "existing/ holds $(ls -A existing)"; fi
rmdir existing
name=$(printf 'n%.0s' $(seq 5000))
sed -e "s/\"name\": \"fig3-config4\"/\"name\": \"$name\"/" base.json >longname.json
expect_exit longname 2 "longname.json:2:" simulate longname.json
if [[ "$msg" == *": name: "*"has 5000 characters, expected at most"* ]]; then ok; else bad "message: ${msg:0:300}"; fi
if [ ! -e results ]; then ok; else bad "results/ was created"; fi

# ---- long paths in messages keep their end and the message its ", expected ..." ----------------
case_name=long-path
comp=$(printf 'd%.0s' $(seq 200))
deep=.
for _ in $(seq 15); do deep=$deep/$comp; done # a 3000-character folder
mkdir -p "$deep"
sed -e 's/"length": 0.010}/"length": -1}/' base.json >"$deep/bad.json"
run simulate "$deep/bad.json" --out out-long-path
if [ "$rc" -eq 2 ]; then ok; else bad "exit status $rc, expected 2"; fi
if [[ "$msg" =~ ^\.\.\.d*/bad\.json:[0-9]+:[0-9]+:\ restrictors\[1\]\.length:\ .*,\ expected\  ]]; then ok; else bad "message: ${msg:0:300}"; fi
if [ "${#msg}" -lt 600 ]; then ok; else bad "message of ${#msg} characters"; fi
# a curve file's row error there is located in the curve file (its path shown alike)
printf 'dv[ml],p[kPa],kappa[1/m]\n0,0,0\n0.1,5O,1\n0.2,100,2\n' >"$deep/bad.csv"
sed -e 's/{"id": "tip", "type": "NM-low"}/{"id": "tip", "curve": "bad.csv"}/' base.json >"$deep/badcurve.json"
run simulate "$deep/badcurve.json" --out out-long-path
if [ "$rc" -eq 2 ]; then ok; else bad "exit status $rc, expected 2"; fi
if [[ "$msg" =~ ^\.\.\.d*/bad\.csv:3:5:\ p\[kPa\]:\ .*,\ expected\  ]]; then ok; else bad "message: ${msg:0:300}"; fi
long=$deep/$deep/nosuch.json # 6000 characters: too long to open
run simulate "$long" --out out-long-path
if [ "$rc" -eq 2 ]; then ok; else bad "exit status $rc, expected 2"; fi
if [[ "$msg" == "..."*"/nosuch.json: cannot open scene file ("*"), expected a readable file" ]]; then ok; else bad "message: ${msg:0:300}"; fi
rm -rf "./$comp"

# ---- a sweep's table is committed with a manifest, like simulate's files -------------------
case_name=sweep-set
run sweep "$SRC/tests/data/sweep-grid.json" --out out-sweep-set --threads 1 --quiet
if [ "$rc" -eq 0 ]; then ok; else bad "exit status $rc (stderr: $(cat stderr.txt))"; fi
if grep -q '"name": "sweep.csv"' out-sweep-set/manifest.json 2>/dev/null; then ok; else bad "no manifest.json listing sweep.csv"; fi
if [ -z "$(find out-sweep-set -name '.sweep.csv.*')" ]; then ok; else bad "a temporary was left"; fi

# ---- a curve with a UTF-8 byte-order mark ------------------------------------------------
printf '\xef\xbb\xbf' >bom.csv
cat "$SRC/problems/actuators/M.csv" >>bom.csv
sed -e 's/{"id": "tip", "type": "NM-low"}/{"id": "tip", "curve": "bom.csv"}/' base.json >bom.json
case_name=bom
run simulate bom.json --out out-bom --samples 200 --quiet
if [ "$rc" -eq 0 ]; then ok; else bad "exit status $rc (stderr: $(cat stderr.txt))"; fi
if [ -s out-bom/manifest.json ]; then ok; else bad "no manifest.json written"; fi

# ---- a scene with a byte-order mark, a curve with classic Mac OS line ends (a lone CR) ----------
printf '\xef\xbb\xbf' >bom-scene.json
cat base.json >>bom-scene.json
case_name=bom-scene
run simulate bom-scene.json --out out-bom-scene --samples 200 --quiet
if [ "$rc" -eq 0 ]; then ok; else bad "exit status $rc (stderr: $(cat stderr.txt))"; fi
tr '\n' '\r' <"$SRC/problems/actuators/M.csv" >cr.csv
sed -e 's/{"id": "tip", "type": "NM-low"}/{"id": "tip", "curve": "cr.csv"}/' base.json >cr.json
case_name=cr-curve
run simulate cr.json --out out-cr --samples 200 --quiet
if [ "$rc" -eq 0 ]; then ok; else bad "exit status $rc (stderr: $(cat -A stderr.txt | head -c 600))"; fi
# ... whose errors are still located by line
sed -e 's/^0\.080,/0.080,x/' "$SRC/problems/actuators/M.csv" | tr '\n' '\r' >cr-bad.csv
sed -e 's/{"id": "tip", "type": "NM-low"}/{"id": "tip", "curve": "cr-bad.csv"}/' base.json >cr-bad.json
want=$(grep -n '^0\.080,' "$SRC/problems/actuators/M.csv" | cut -d: -f1)
expect_exit cr-bad 2 "cr-bad.csv:$want:7: " simulate cr-bad.json --out out-cr-bad

# ---- failing solver runs free what they allocated (checked by LeakSanitizer in CI) ---------
# (a step budget of 5 per cycle: each solver stops with "too much work")
sed -e 's/"simulate": {"max_cycles": 20,/"simulate": {"max_steps": 5, "max_cycles": 20,/' base.json >fail.json
for m in cvode-bdf ida arkode-dirk arkode-erk; do
  expect_exit "fail-$m" 1 "method $m: " simulate fail.json --method "$m" --out "out-fail-$m"
done

# ---- "did you mean" for misspelt names --------------------------------------------------------
sed -e 's/"shape": "trapezoid"/"shape": "trapezod"/' base.json >typo-shape.json
expect_exit typo-shape 2 "did you mean 'trapezoid'?" simulate typo-shape.json --out out-typo-shape
sed -e 's/{"from": "supply", "to": "base"/{"from": "suply", "to": "base"/' base.json >typo-node.json
expect_exit typo-node 2 "did you mean 'supply'?" simulate typo-node.json --out out-typo-node
sed -e 's/{"id": "tip", "type": "NM-low"}/{"id": "tip", "type": "NM-lo"}/' base.json >typo-type.json
expect_exit typo-type 2 "did you mean 'NM-low'?" simulate typo-type.json --out out-typo-type
sed -e 's/"periodic_tol": 1e-6}/"periodic_tol": 1e-6, "linear_solver": "dens"}/' base.json >typo-solver.json
expect_exit typo-solver 2 "did you mean 'dense'?" simulate typo-solver.json --out out-typo-solver
sed -e 's/"segments": \["base", "tip"\]/"segments": ["base", "tipp"]/' base.json >typo-segment.json
expect_exit typo-segment 2 "did you mean 'tip'?" simulate typo-segment.json --out out-typo-segment

# ---- -h on every command --------------------------------------------------------------------
for c in simulate optimize sweep bench fidelity reproduce "bench precision" "bench nvector" "bench process"; do
  case_name="$c -h"
  # shellcheck disable=SC2086
  run $c -h
  if [ "$rc" -eq 0 ] && [ -s stdout.txt ]; then ok; else bad "exit status $rc, stdout $(wc -c <stdout.txt) bytes"; fi
done

# ---- reproduce: both spellings of the optimiser's part, --results checked first ---------------
for p in optimize optimise; do
  expect_exit "only-$p" 2 "--results: afile exists and is not a folder" reproduce --problems "$SRC/problems" --results afile --only "$p"
done

harness_end
