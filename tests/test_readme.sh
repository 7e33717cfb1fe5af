#!/bin/bash
# test_readme.sh: what the README tells a new user, checked on the tool.
#   bash test_readme.sh MORPHO_BINARY SOURCE_DIR
#
# - `simulate` names every file it wrote (README, "Command line": the
#   kymograph of an array, the phase map of a carpet): each file of the
#   output folder is on its "wrote" line;
# - a carpet of one row (the hand-written "carpet" block takes any rows x
#   cols) gets a phase map without a gnuplot warning (gnuplot's image needs
#   2 x 2 cells; checked when gnuplot is installed);
# - --step with an adaptive method says that it is not used (it was silently
#   ignored);
# - an algorithm that cannot run the search (GN_MLSL_LDS with constraints,
#   LN_BOBYQA with one variable) is bad input, exit 2 before the search,
#   located at the block's "algorithm" (file:line:col) or at --algorithm's
#   argv position, and nothing is written;
# - optimum.json names a constraint's (bound - value) / |bound| its
#   violation (it was "value", beside the metric and its bound);
# - `bench scale --max-n 16` (no exponent can be fitted) does not call its
#   exponent goal met;
# - "mass_balance" under "periodic": "shoot" agrees as under cycling (no
#   mass-balance warning on Fig. 4).
set -u

MORPHO=${1:?usage: test_readme.sh MORPHO SOURCE_DIR}
SRC=${2:?usage: test_readme.sh MORPHO SOURCE_DIR}
. "$SRC/tests/harness.sh"
harness_begin readme

# every file in folder $1 is named on stdout's "wrote" line
wrote_all() {
  local line f
  line=$(grep "wrote " stdout.txt)
  for f in "$1"/*; do
    if [[ "$line" == *"$f"* ]]; then ok; else bad "$f was written but not named: $line"; fi
  done
}

# ---- a two-actuator array, fed in a chain, and a one-row carpet of its two cilia -------------
cat >row.json <<'EOF'
{
  "name": "row",
  "sources": [{"id": "s", "waveform": {"shape": "trapezoid", "high": 3e5, "rise": 1, "hold": 12, "fall": 5}}],
  "actuators": [{"id": "b1", "type": "NM-low"}, {"id": "t1", "type": "NM-low"},
                {"id": "b2", "type": "NM-low"}, {"id": "t2", "type": "NM-low"}],
  "restrictors": [{"from": "s", "to": "b1", "law": "regime", "diameter": 8e-4, "length": 0.1},
                  {"from": "b1", "to": "b2", "law": "regime", "diameter": 8e-4, "length": 0.1},
                  {"from": "b1", "to": "t1", "law": "regime", "diameter": 1.7e-4, "length": 0.01},
                  {"from": "b2", "to": "t2", "law": "regime", "diameter": 1.7e-4, "length": 0.01}],
  "array": {"actuators": ["b1", "b2"], "spacing": 0.05},
  "simulate": {"samples": 50}
}
EOF
sed -e 's/"array": /"carpet": {"rows": 1, "cols": 2, "cilia": [["b1", "t1"], ["b2", "t2"]], "spacing": 0.05},\n  "array": /' \
  -e 's/"name": "row"/"name": "row-carpet"/' row.json >row-carpet.json

case_name=array-wrote
run simulate row.json --out out-array
if [ "$rc" -eq 0 ]; then ok; else bad "exit status $rc (stderr: $(head -c 600 stderr.txt))"; fi
if [ -f out-array/kymograph.csv ]; then ok; else bad "no kymograph.csv"; fi
wrote_all out-array

case_name=carpet-wrote
run simulate row-carpet.json --out out-carpet
if [ "$rc" -eq 0 ]; then ok; else bad "exit status $rc (stderr: $(head -c 600 stderr.txt))"; fi
if [ -f out-carpet/phase-map.csv ]; then ok; else bad "no phase-map.csv"; fi
wrote_all out-carpet
if command -v gnuplot >/dev/null 2>&1; then
  case_name=carpet-one-row-plot
  if [ -s out-carpet/phase-map.png ]; then ok; else bad "no phase-map.png"; fi
  if ! grep -q gnuplot stderr.txt; then ok; else bad "gnuplot complained: $(grep -m 2 gnuplot stderr.txt)"; fi
fi

# ---- --step is for the fixed-step methods: an adaptive one says it does not use it -------------------
case_name=step-adaptive
run simulate row.json --out out-step --step 1e-3 --method cvode-bdf --quiet
if [ "$rc" -eq 0 ]; then ok; else bad "exit status $rc (stderr: $(head -c 600 stderr.txt))"; fi
if grep -q -F -- "simulate.fixed_step 0.001 s is not used: method cvode-bdf is adaptive" stderr.txt; then ok; else bad "no notice: $(cat stderr.txt)"; fi
if grep -q -F -- "step-unused" out-step/summary.json; then ok; else bad "summary.json has no step-unused warning"; fi
case_name=step-fixed
run simulate row.json --out out-step --step 1e-2 --method rk4 --quiet
if [ "$rc" -eq 0 ]; then ok; else bad "exit status $rc (stderr: $(head -c 600 stderr.txt))"; fi
if ! grep -q -F -- "fixed_step" stderr.txt; then ok; else bad "$(cat stderr.txt)"; fi

# ---- algorithms that cannot run the block's search ---------------------------------------------
cat >opt.json <<'EOF'
{
  "name": "opt",
  "sources": [{"id": "supply", "waveform": {"shape": "trapezoid", "high": 3e5, "rise": 1, "hold": 12, "fall": 5}}],
  "actuators": [{"id": "base", "type": "NM-low"}, {"id": "tip", "type": "NM-low"}],
  "restrictors": [{"from": "supply", "to": "base", "law": "none"},
                  {"from": "base", "to": "tip", "law": "laminar", "diameter": 1.7e-4, "length": 0.01}],
  "cilium": {"segments": ["base", "tip"]},
  "optimize": {
    "objective": "swept_area",
    "variables": [{"name": "rise_s", "path": "sources[0].waveform.rise", "min": 0.5, "max": 2}],
    "constraints": [{"metric": "swept_area_m2", ">=": 1e-6}],
    "algorithm": "GN_MLSL_LDS",
    "max_evals": 2
  }
}
EOF
# expect_bad NAME NEEDLE ARGS...: exit 2, stderr's first line contains NEEDLE, nothing written
expect_bad() {
  case_name=$1
  local needle=$2
  shift 2
  run "$@" --out "out-$case_name"
  if [ "$rc" -eq 2 ]; then ok; else bad "exit status $rc, expected 2 (stderr: $(head -c 600 stderr.txt))"; fi
  if [[ "$msg" == *"$needle"* ]]; then ok; else bad "message lacks '$needle': $msg"; fi
  if [ ! -e "out-$case_name" ]; then ok; else bad "out-$case_name was created"; fi
}
line=$(grep -n '"algorithm"' opt.json | cut -d: -f1)
expect_bad mlsl-block "opt.json:$line:18: optimize.algorithm: GN_MLSL_LDS does not take constraints" optimize opt.json
sed -e 's/"algorithm": "GN_MLSL_LDS"/"algorithm": "LN_COBYLA"/' opt.json >cobyla.json
expect_bad mlsl-option "morpho optimize: argv[3]: --algorithm: GN_MLSL_LDS does not take constraints" \
  optimize cobyla.json --algorithm GN_MLSL_LDS
sed -e 's/"algorithm": "GN_MLSL_LDS"/"algorithm": "LN_BOBYQA"/' opt.json >bobyqa.json
expect_bad bobyqa-block "bobyqa.json:$line:18: optimize.algorithm: LN_BOBYQA needs at least 2 continuous variables" \
  optimize bobyqa.json
expect_bad bobyqa-option "morpho optimize: argv[3]: --algorithm: LN_BOBYQA needs at least 2 continuous variables" \
  optimize cobyla.json --algorithm=LN_BOBYQA

# ---- optimum.json: a constraint's entry is its violation, not the metric's value -------------------
case_name=constraint-violation
run optimize cobyla.json --out out-cons --quiet
if [ "$rc" -eq 0 ]; then ok; else bad "exit status $rc (stderr: $(head -c 600 stderr.txt))"; fi
if /usr/bin/env python3 - out-cons/optimum.json <<'PY' 2>stderr.txt; then ok; else bad "$(cat stderr.txt)"; fi
import json, sys
e = json.load(open(sys.argv[1]))["best"]["evaluation"]
c = e["constraints"][0]
assert "value" not in c, "a field 'value' that is not the metric's value: %s" % c
want = (c[">="] - e["swept_area_m2"]) / abs(c[">="])
assert abs(c["violation"] - want) <= 1e-9 * abs(want), "violation %r, expected %r" % (c["violation"], want)
assert c["satisfied"] == (c["violation"] <= 1e-6), c
PY

# ---- `bench scale --max-n N` too small for the fit: its goal is not assessed, not "met" -------------
case_name=scale-small
run bench scale --max-n 16 --out out-scale
if [ "$rc" -eq 0 ]; then ok; else bad "exit status $rc (stderr: $(head -c 600 stderr.txt))"; fi
goal=$(grep "time per cycle exponent <= 1.15" out-scale/scale.md)
if [[ "$goal" == *"not assessed"* ]]; then ok; else bad "exponent goal from no fit: $goal"; fi

# ---- "mass_balance" with "periodic": "shoot" ------------------------------------------------------
# Shooting sets the state (its iterates, the recorded cycle): the balance covers what was integrated
# from there on, and agrees as it does when cycling (it read 0.57 of the volume scale on Fig. 4).
for p in cycle shoot; do
  case_name=mass-balance-$p
  sed -e "s/\"name\": \"fig4-metachrony\",/\"name\": \"mb-$p\", \"simulate\": {\"mass_balance\": true, \"periodic\": \"$p\"},/" \
    "$SRC/problems/fig4-metachrony.json" >"mb-$p.json"
  run simulate "mb-$p.json" --out "out-mb-$p" --quiet
  if [ "$rc" -eq 0 ]; then ok; else bad "exit status $rc (stderr: $(head -c 600 stderr.txt))"; fi
  if grep -q '"mass_balance"' "out-mb-$p/summary.json" 2>/dev/null; then ok; else bad "no mass_balance block in summary.json"; fi
  if ! grep -q "mass-balance" stderr.txt; then ok; else bad "$(grep -m 1 mass-balance stderr.txt)"; fi
done

harness_end
