#!/bin/bash
# test_optimize_cli.sh: `morpho optimize` and `morpho sweep` from the command line.
#   bash test_optimize_cli.sh MORPHO_BINARY SOURCE_DIR
#
# 1. Bad optimize/sweep blocks (unknown path, a path that is not a numeric
#    field, empty bounds, min > max, unknown objective, an objective whose
#    block the scene lacks, a carpet target, constraint metric,
#    algorithm, a sweep variable without n) exit 2 with one located line
#    `file:line:col: path: ...` naming the block's element, and write nothing.
# 2. Ctrl-C: SIGINT sent to a running search stops it cleanly: exit 130 and
#    a complete optimum.json with "interrupted": true and the best design so
#    far, plus history.csv and best-scene.json, and no temporary files.
# 3. A normal search and a sweep write their files.
set -u
MORPHO=${1:?usage: test_optimize_cli.sh MORPHO SOURCE_DIR}
SRC=${2:?usage}
case $MORPHO in /*) ;; *) MORPHO=$PWD/$MORPHO ;; esac
export MORPHO_ACTUATORS=${MORPHO_ACTUATORS:-$SRC/problems/actuators}
TMP=$(mktemp -d "${TMPDIR:-/tmp}/morpho-opt-cli.XXXXXX") || exit 1
trap 'rm -rf "$TMP"' EXIT
cd "$TMP" || exit 1
cp "$SRC/tests/data/opt-small.json" small.json
cp "$SRC/tests/data/sweep-grid.json" grid.json
cp "$SRC/tests/data/opt-carpet.json" carpet.json

checks=0
fails=0
bad() { fails=$((fails + 1)); echo "FAIL [$name]: $*" >&2; }
check() { checks=$((checks + 1)); if ! eval "$1"; then bad "$2"; fi; }

# expect_bad NAME COMMAND FILE EDIT NEEDLE_PATH NEEDLE_TEXT
expect_bad() {
  name=$1
  local cmd=$2 base=$3 edit=$4 path=$5 text=$6
  sed -e "$edit" "$base" >"$name.json"
  if cmp -s "$base" "$name.json"; then bad "the edit did not change the scene"; return; fi
  "$MORPHO" "$cmd" "$name.json" --out "out-$name" --quiet >stdout.txt 2>stderr.txt
  local rc=$?
  local msg
  msg=$(head -n 1 stderr.txt)
  check "[ $rc -eq 2 ]" "exit status $rc, expected 2 ($msg)"
  check "[ \$(wc -l <stderr.txt) -eq 1 ]" "stderr has $(wc -l <stderr.txt) lines, expected 1"
  check "echo \"\$msg\" | grep -Eq '^$name\\.json:[0-9]+:[0-9]+: '" "message does not start with $name.json:line:col: ($msg)"
  check "echo \"\$msg\" | grep -Fq -- '$path'" "message does not name '$path': $msg"
  check "echo \"\$msg\" | grep -Fq -- '$text'" "message does not say '$text': $msg"
  check "echo \"\$msg\" | grep -Eqv ':0:0: '" "message has no location: $msg"
  check "[ ! -e out-$name ]" "out-$name was written"
}

expect_bad unknown-path optimize small.json 's/"restrictors\[1\].diameter"/"restrictors[7].diameter"/' \
  'optimize.variables[2].path' 'unknown path'
expect_bad unknown-key optimize small.json 's/"restrictors\[1\].diameter"/"restrictors[1].diamter"/' \
  'optimize.variables[2]' 'diamter'
expect_bad not-numeric optimize small.json 's/"sources\[0\].waveform.rise"/"actuators[0].id"/' \
  'optimize.variables[1].path' 'not a number'
expect_bad empty-bounds optimize small.json 's/"min": 0.2, "max": 4.0/"min": 1.0, "max": 1.0/' \
  'optimize.variables[1].max' 'min < max'
expect_bad min-above-max optimize small.json 's/"min": 0.2, "max": 4.0/"min": 5.0, "max": 4.0/' \
  'optimize.variables[1].max' 'min < max'
expect_bad log-nonpositive optimize small.json 's/"min": 8e-5, "max": 5e-4, "scale": "log"/"min": 0, "max": 5e-4, "scale": "log"/' \
  'optimize.variables[2].min' 'min > 0'
expect_bad objective optimize small.json 's/"objective": "swept_area"/"objective": "area"/' \
  'optimize.objective' 'unknown objective'
expect_bad phase-on-cilium optimize small.json 's/"objective": "swept_area"/"objective": "phase"/' \
  'optimize.objective' 'array'
expect_bad carpet-on-cilium optimize small.json 's/"objective": "swept_area"/"objective": "carpet_area"/' \
  'optimize.objective' 'needs a "carpet" block in the scene (or a carpet pattern)'
expect_bad carpet-target-key optimize carpet.json 's/"carpet_row_phase_rad"/"phase_inflation_rad"/' \
  'optimize.targets' 'phase_inflation_rad'
expect_bad carpet-target-text optimize carpet.json 's/"carpet_row_phase_rad": 0.04737/"carpet_row_phase_rad": "fast"/' \
  'optimize.targets.carpet_row_phase_rad' 'not a number'
expect_bad algorithm optimize small.json 's/"seed": 7/"seed": 7, "algorithm": "LN_FAST"/' \
  'optimize.algorithm' 'unknown algorithm'
expect_bad constraint optimize small.json 's/"seed": 7/"seed": 7, "constraints": [{"metric": "beauty", ">=": 1}]/' \
  'optimize.constraints[0].metric' 'unknown metric'
expect_bad empty-values optimize small.json 's/"values": \["NM-low", "M"\]/"values": []/' \
  'optimize.variables[0].values' 'non-empty'
# a categorical value given twice was searched twice, as two combinations
expect_bad values-twice optimize small.json 's/"values": \["NM-low", "M"\]/"values": ["M", "M"]/' \
  'optimize.variables[0].values[1]' 'repeats optimize.variables[0].values[0]'
expect_bad bad-type-value optimize small.json 's/"values": \["NM-low", "M"\]/"values": ["NM-low", "XL"]/' \
  'optimize.variables[0]' 'XL'
expect_bad strategy optimize small.json 's/"seed": 7/"seed": 7, "strategy": "bandit"/' \
  'optimize.strategy' '"race" or "fixed"'
expect_bad conductance-keep optimize small.json 's/{"name": "bore", "path": "restrictors\[1\].diameter", "min": 8e-5, "max": 5e-4, "scale": "log"}/{"name": "G", "conductance": "restrictors[1]", "min": 1e-13, "max": 1e-9, "keep": "width"}/' \
  'optimize.variables[2].keep' '"length" or "diameter"'
expect_bad conductance-darcy optimize small.json 's/"law": "laminar"/"law": "darcy"/;s/{"name": "bore", "path": "restrictors\[1\].diameter", "min": 8e-5, "max": 5e-4, "scale": "log"}/{"name": "G", "conductance": "restrictors[1]", "min": 1e-13, "max": 1e-9, "keep": "length"}/' \
  'optimize.variables[2].conductance' 'laminar'
# the block's seed is an integer in [0, 4294967295], as --seed (below)
expect_bad seed-fraction optimize small.json 's/"seed": 7/"seed": 7.5/' 'optimize.seed' 'expected an integer in [0, 4294967295]'
expect_bad seed-big optimize small.json 's/"seed": 7/"seed": 4294967296/' 'optimize.seed' 'is 4294967296, expected an integer in [0, 4294967295]'
expect_bad starts-fraction optimize small.json 's/"starts": 3/"starts": 2.5/' 'optimize.starts' 'expected an integer'
expect_bad sweep-no-n sweep grid.json 's/"max": 1e-3, "n": 4,/"max": 1e-3,/' \
  'sweep.variables[0]' 'missing'
expect_bad sweep-three sweep grid.json 's/"metrics"/"variables2"/' \
  'sweep.variables2' 'unknown key'
# two variables of one name: one column of sweep.csv and history.csv each, one entry of the
# design (optimum.json kept the last): bad input at the second name
expect_bad name-twice optimize small.json 's/"name": "rise"/"name": "bore"/' 'optimize.variables[2].name' 'also names variable 1'
expect_bad sweep-name-twice sweep grid.json 's/"name": "rise"/"name": "bore"/' 'sweep.variables[1].name' 'also names variable 0'
# the fixed period's value and source are located where they are written
pos_of() { awk -v t="$2" 'index($0, t) { print NR ":" index($0, t); exit }' "$1"; }
expect_bad period-value optimize small.json 's/"value": 18.0/"value": -18.0/' 'optimize.period.value' 'positive'
check "head -n 1 stderr.txt | grep -Fq 'period-value.json:$(pos_of period-value.json -18.0): optimize.period.value: '" \
  "not located at the value: $(head -n 1 stderr.txt)"
expect_bad period-source optimize small.json 's/"source": "supply"/"source": "base"/' 'optimize.period.source' 'no source'
check "head -n 1 stderr.txt | grep -Fq 'period-source.json:$(pos_of period-source.json '"base"}'): optimize.period.source: '" \
  "not located at the source: $(head -n 1 stderr.txt)"
# bad input met during the run (a sweep's reference scene, a scene for bench precision) is
# reported at its place, with no "morpho sweep: " before it
sed -e 's/"length": 0.010}/"length": -1}/' grid.json >ref-bad.json
sed -e 's/"metrics": \["swept_area_m2", "cycles"\]/"metrics": ["swept_area_m2", "cycles"], "reference": {"scene": "ref-bad.json", "metric": "swept_area_m2"}/' \
  grid.json >ref-scene.json
for run in "sweep ref-scene.json" "bench precision ref-bad.json"; do
  name="$run"
  # shellcheck disable=SC2086
  "$MORPHO" $run --out out-ref-bad >stdout.txt 2>stderr.txt
  rc=$?
  check "[ $rc -eq 2 ]" "exit status $rc, expected 2 ($(head -n 1 stderr.txt))"
  check "[ \$(wc -l <stderr.txt) -eq 1 ]" "stderr has $(wc -l <stderr.txt) lines, expected 1"
  check "head -n 1 stderr.txt | grep -Fq 'ref-bad.json:$(pos_of ref-bad.json '-1}'): restrictors[1].length: '" \
    "not at the bad scene's place: $(head -n 1 stderr.txt)"
  check "[ ! -e out-ref-bad ]" "out-ref-bad was written"
done
# both ends of a search's range must be values the scene takes (a categorical variable at its
# first value): bad input at the bound, not a region of penalised designs
expect_bad opt-min-invalid optimize small.json 's/"min": 8e-5, "max": 5e-4, "scale": "log"/"min": -1e-4, "max": 5e-4/' \
  'optimize.variables[2].min' 'is outside what the scene takes: restrictors[1].diameter: is -0.0001, expected a bore from 1e-06 to 1 m'
check "head -n 1 stderr.txt | grep -Fq 'opt-min-invalid.json:$(pos_of opt-min-invalid.json -1e-4): '" "not at the min: $(head -n 1 stderr.txt)"
# both ends of a sweep's range must be values the scene takes: bad input at the bound, not a
# column of failed points
expect_bad sweep-min-invalid sweep grid.json 's/"min": 1e-4, "max": 1e-3, "n": 4, "scale": "log"/"min": -1e-4, "max": 1e-3, "n": 4/' \
  'sweep.variables[0].min' 'is outside what the scene takes: restrictors[1].diameter: is -0.0001, expected a bore from 1e-06 to 1 m'
check "head -n 1 stderr.txt | grep -Fq 'sweep-min-invalid.json:$(pos_of sweep-min-invalid.json -1e-4): '" "not at the min: $(head -n 1 stderr.txt)"
expect_bad sweep-max-invalid sweep grid.json 's/"min": 0.5, "max": 2.0, "n": 3/"min": 0.5, "max": 1e308, "n": 3/' \
  'sweep.variables[1].max' 'is outside what the scene takes: sources[0].waveform: '
check "head -n 1 stderr.txt | grep -Fq 'sweep-max-invalid.json:$(pos_of sweep-max-invalid.json 1e308): '" "not at the max: $(head -n 1 stderr.txt)"
expect_bad no-block sweep small.json 's/"optimize"/"sweep"/;s/"objective": "swept_area",//' \
  'sweep' ''

# --seed takes the block's range: its top is a search, one past it bad input at its argv position
name=seed-top
check "\"$MORPHO\" optimize small.json --seed 4294967295 --starts 1 --max-evals 2 --out out-seed-top --quiet" "--seed 4294967295 refused"
check "grep -q '\"seed\": 4294967295' out-seed-top/optimum.json" "optimum.json does not say seed 4294967295"
name=seed-over
"$MORPHO" optimize small.json --seed 4294967296 --out out-seed-over --quiet >stdout.txt 2>stderr.txt
rc=$?
check "[ $rc -eq 2 ]" "exit status $rc, expected 2"
check "grep -Fq 'argv[3]: --seed: 4294967296 is out of range, expected an integer in [0, 4294967295]' stderr.txt" "$(cat stderr.txt)"
check "[ ! -e out-seed-over ]" "out-seed-over was written"

# --- Ctrl-C --------------------------------------------------------------------
name=sigint
"$MORPHO" optimize small.json --out out-sigint --quiet --starts 40 --max-evals 100000 --threads 2 >stdout.txt 2>stderr.txt &
pid=$!
sleep 2
kill -INT $pid
wait $pid
rc=$?
check "[ $rc -eq 130 ]" "exit status $rc after SIGINT, expected 130 ($(head -n 2 stderr.txt))"
check "[ -s out-sigint/optimum.json ]" "no optimum.json after SIGINT"
check "grep -q '\"interrupted\": true' out-sigint/optimum.json" "optimum.json does not say interrupted"
check "grep -q '\"best\"' out-sigint/optimum.json" "optimum.json has no best design"
check "tail -c 2 out-sigint/optimum.json | grep -q '}'" "optimum.json is not complete"
check "[ -s out-sigint/history.csv ] && [ -s out-sigint/best-scene.json ]" "history.csv or best-scene.json missing"
check "[ -z \"\$(ls -A out-sigint | grep '^\\.')\" ]" "temporary files left: $(ls -A out-sigint)"
check "\"$MORPHO\" simulate out-sigint/best-scene.json --out out-best --quiet" "best-scene.json does not simulate"

# --- normal runs ---------------------------------------------------------------
name=run
check "\"$MORPHO\" optimize small.json --out out-run --quiet --threads 2" "optimize failed"
for f in optimum.json history.csv best-scene.json; do
  check "[ -s out-run/$f ]" "out-run/$f missing"
done
check "grep -q '\"interrupted\": false' out-run/optimum.json" "a normal run says interrupted"
for f in optimum.json history.csv best-scene.json; do # the three files are one set (base/outset.h)
  check "grep -q '\"name\": \"$f\"' out-run/manifest.json" "out-run/manifest.json does not list $f"
done
# the wrote line names every file of the set (the journal is not one)
"$MORPHO" optimize small.json --out out-run --threads 2 --resume >stdout.txt 2>stderr.txt
for f in optimum.json history.csv best-scene.json manifest.json; do
  check "grep '^wrote ' stdout.txt | grep -Fq 'out-run/$f'" "the wrote line does not name out-run/$f: $(grep wrote stdout.txt)"
done
# resuming a finished search reports the journal's best, not "no feasible design yet"
check "grep -q 'progress: .*; best swept area (mm^2) [0-9.]* after [1-9][0-9]* evaluations' stderr.txt" \
  "the resumed search's progress does not report its best: $(grep progress stderr.txt | tail -n 1)"
check "\"$MORPHO\" sweep grid.json --out out-grid --quiet" "sweep failed"
check "[ \$(wc -l <out-grid/sweep.csv) -eq 13 ]" "sweep.csv has $(wc -l <out-grid/sweep.csv) lines, expected 13"
# "cycles" in the block's metrics is one column, not a second beside the status columns
check "[ \$(head -n 1 out-grid/sweep.csv | tr , '\\n' | grep -cx cycles) -eq 1 ]" "sweep.csv's header: $(head -n 1 out-grid/sweep.csv)"
"$MORPHO" sweep grid.json --out out-grid >stdout.txt 2>stderr.txt
for f in sweep.csv manifest.json; do
  check "grep '^wrote ' stdout.txt | grep -Fq 'out-grid/$f'" "the wrote line does not name out-grid/$f: $(grep wrote stdout.txt)"
done
check "\"$MORPHO\" optimize --help | grep -q 'usage: morpho optimize'" "optimize --help"
check "\"$MORPHO\" sweep --help | grep -q 'usage: morpho sweep'" "sweep --help"

echo "$((checks - fails)) passed, $fails failed"
[ $fails -eq 0 ]
