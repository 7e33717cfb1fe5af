#!/bin/bash
# test_checks.sh: the plausibility checks (engine/check.h) from the command line.
#   bash test_checks.sh MORPHO_BINARY SOURCE_DIR
#
# Each check triggers on a crafted one-edit variant of tests/data/issue-config4.json
# (configuration 4 of the paper, laminar law: Re ~1e4, the issue's scene):
# a bore of 0.17 (mm read as m), a waveform high of 3.0 (bar read as Pa),
# a tube of 200 m, an initial volume of 10 ml, the laminar law beyond
# Re 2300; and the topology warnings on a three-actuator scene (cilium
# segments not joined, a source connected to nothing, two identical
# restrictors in parallel).  Every warning reaches stderr (with --quiet too)
# and summary.json with its code and element; --strict and
# "simulate": {"strict": true} exit 1; a run without its periodic state
# exits 1 unless allowed.  problems/fig4-metachrony.json stays quiet.
set -u

MORPHO=${1:?usage: test_checks.sh MORPHO SOURCE_DIR}
SRC=${2:?usage: test_checks.sh MORPHO SOURCE_DIR}
export MORPHO_ACTUATORS=${MORPHO_ACTUATORS:-$SRC/problems/actuators}
. "$SRC/tests/harness.sh"
harness_begin checks
cp "$SRC/tests/data/issue-config4.json" base.json || exit 1

variant() {
  sed -e "$2" "${3:-base.json}" >"$1.json"
  if cmp -s "${3:-base.json}" "$1.json"; then bad "the edit did not change the scene (sed script '$2')"; fi
}

# expect_warning NAME CODE ELEMENT NEEDLE [RC]: `simulate NAME.json --quiet` exits RC (default 0),
# prints the warning CODE on stderr naming ELEMENT and NEEDLE, and lists it in summary.json.
expect_warning() {
  case_name=$1
  local code=$2 element=$3 needle=$4 want=${5:-0}
  run simulate "$1.json" --out "out-$1" --quiet --samples 200
  if [ "$rc" -eq "$want" ]; then ok; else bad "exit status $rc, expected $want (stderr: $(cat stderr.txt))"; fi
  local named="'$element'"
  [ -n "$element" ] || named="$needle" # a warning about the scene names no element
  if grep -F -- "[$code]" stderr.txt | grep -F -- "$named" | grep -qF -- "$needle"; then ok; else
    bad "no warning [$code] naming '$element' and '$needle' on stderr: $(cat stderr.txt)"
  fi
  if [ ! -s stdout.txt ]; then ok; else bad "--quiet printed on stdout: $(cat stdout.txt)"; fi
  local sum="out-$1/summary.json"
  if grep -A1 -F "\"code\": \"$code\"" "$sum" 2>/dev/null | grep -qF "\"element\": \"$element\""; then ok; else
    bad "summary.json lists no $code warning for '$element'"
  fi
}

# ---- plausibility -------------------------------------------------------------------
variant bore 's/"diameter": 1.7e-4/"diameter": 0.17/'
expect_warning bore bore-size r1 "0.17 m"
expect_warning bore flow-regime r1 "laminar"
# 5 um: a scene may give it (load/spec.h: from 1 um), but slip bends the tube laws (below 10 um)
variant bore-fine 's/"diameter": 1.7e-4/"diameter": 5e-6/; s/"max_cycles": 20/"max_cycles": 20, "allow_unconverged": true/'
expect_warning bore-fine bore-size r1 "5e-06 m is outside 1e-05 to 0.05 m"
variant high 's/"high": 3.0e5/"high": 3.0/'
expect_warning high pressure-low base "3 Pa"
expect_warning high pressure-low tip "first snap"
# (a 200 m tube is too slow to reach its periodic state in 20 cycles: allowed here)
variant tube 's/"length": 0.010/"length": 200/; s/"max_cycles": 20/"max_cycles": 20, "allow_unconverged": true/'
expect_warning tube tube-length r1 "200 m"
# 10 ml: far outside the 1.75 ml table, within the ten ranges beyond which a start is bad input (1 m^3,
# test_bad_input's v0-far)
variant volume 's/"id": "tip"/"id": "tip", "initial_volume": 1e-5/'
expect_warning volume volume-far tip "initial_volume"
# configuration 4 under the laminar law: Re ~1.02e4 through the needle
expect_warning base flow-regime r1 "1.021e+04"

# ---- no periodic state: exit 1 by default, a warning when allowed ------------------------
variant short 's/"max_cycles": 20/"max_cycles": 1/'
case_name=unconverged
run simulate short.json --out out-short --quiet --samples 200
if [ "$rc" -eq 1 ]; then ok; else bad "exit status $rc, expected 1 (stderr: $(cat stderr.txt))"; fi
if grep -q "no periodic steady state" stderr.txt; then ok; else bad "stderr does not say why: $(cat stderr.txt)"; fi
if [ -s out-short/summary.json ]; then ok; else bad "the outputs of an unconverged run were not written"; fi
expect_warning short not-periodic "" "after 1 cycle" 1
variant short-allowed 's/"max_cycles": 20/"max_cycles": 1, "allow_unconverged": true/'
expect_warning short-allowed not-periodic "" "after 1 cycle" 0
# configuration 4 cannot reach periodic_tol 1e-12 at rtol 1e-7: cycling's residual stalls between 1e-10
# and 1e-8, and the warning says that more cycles will not lower it (engine/periodic.h, the trend);
# auto tightens the tolerances there (twice, to rtol 1e-9), and the warning says so
variant noise 's/"periodic_tol": 1e-6/"periodic_tol": 1e-12, "periodic": "cycle", "allow_unconverged": true/'
expect_warning noise not-periodic "" "more cycles will not lower it; tighten simulate.rtol" 0
variant noise-auto 's/"periodic_tol": 1e-6/"periodic_tol": 1e-12, "allow_unconverged": true/'
expect_warning noise-auto not-periodic "" "auto tightened the tolerances 2 times, to rtol 1e-09" 0
case_name=unconverged-flag
run simulate short.json --out out-short2 --quiet --samples 200 --allow-unconverged
if [ "$rc" -eq 0 ]; then ok; else bad "exit status $rc with --allow-unconverged, expected 0"; fi

# ---- strict ---------------------------------------------------------------------------
case_name=strict-flag
run simulate base.json --out out-strict --quiet --samples 200 --strict
if [ "$rc" -eq 1 ]; then ok; else bad "exit status $rc with --strict and a warning, expected 1"; fi
if grep -q "strict" stderr.txt && grep -q "\[flow-regime\]" stderr.txt; then ok; else bad "stderr: $(cat stderr.txt)"; fi
variant strict-key 's/"max_cycles": 20/"max_cycles": 20, "strict": true/'
case_name=strict-key
run simulate strict-key.json --out out-strict2 --quiet --samples 200
if [ "$rc" -eq 1 ]; then ok; else bad "exit status $rc with \"strict\": true and a warning, expected 1"; fi
variant strict-clean 's/"laminar"/"regime"/' strict-key.json
case_name=strict-clean
run simulate strict-clean.json --out out-strict3 --quiet --samples 200
if [ "$rc" -eq 0 ] && [ ! -s stderr.txt ]; then ok; else bad "strict run without warnings: status $rc, stderr $(cat stderr.txt)"; fi

# ---- topology -----------------------------------------------------------------------------
cat >topology.json <<'EOF'
{
  "name": "topology",
  "sources": [
    {"id": "supply", "waveform": {"shape": "trapezoid", "low": 0, "high": 3.0e5, "rise": 1.0, "hold": 12.0, "fall": 5.0, "rest": 0.0}},
    {"id": "spare", "waveform": {"shape": "trapezoid", "low": 0, "high": 3.0e5, "rise": 1.0, "hold": 12.0, "fall": 5.0, "rest": 0.0}}
  ],
  "actuators": [{"id": "base", "type": "NM-low"}, {"id": "mid", "type": "NM-low"}, {"id": "tip", "type": "NM-low"}],
  "restrictors": [
    {"id": "feed", "from": "supply", "to": "base", "law": "laminar", "diameter": 2e-4, "length": 0.1},
    {"id": "m1", "from": "base", "to": "mid", "law": "laminar", "diameter": 2e-4, "length": 0.1},
    {"id": "m2", "from": "mid", "to": "base", "law": "laminar", "diameter": 2e-4, "length": 0.1},
    {"id": "t1", "from": "mid", "to": "tip", "law": "laminar", "diameter": 2e-4, "length": 0.1}
  ],
  "cilium": {"segments": ["base", "tip"], "segment_length": 0.040},
  "simulate": {"max_cycles": 20, "periodic_tol": 1e-6}
}
EOF
expect_warning topology segments-apart tip "not joined"
expect_warning topology source-unconnected spare "connected to nothing"
expect_warning topology parallel-restrictors m2 "'m1' and 'm2'"

# ---- searches count warnings per design and name variables on a bound ----------------------
case_name=sweep-warnings
run sweep "$SRC/tests/data/sweep-grid.json" --out out-sweep --quiet
if [ "$rc" -eq 0 ]; then ok; else bad "sweep exit status $rc"; fi
if head -n 1 out-sweep/sweep.csv | grep -q ',converged,warnings,warning_codes,message$'; then ok; else bad "sweep.csv header: $(head -n 1 out-sweep/sweep.csv)"; fi
# the grid's laminar needle is beyond Re 2300 at every point: warnings 1, code flow-regime
if [ "$(grep -c ',1,1,1,flow-regime,$' out-sweep/sweep.csv)" -eq 12 ]; then ok; else bad "sweep.csv rows: $(sed -n 2,3p out-sweep/sweep.csv)"; fi
if grep -q "12 of 12 points have warnings" stderr.txt; then ok; else bad "sweep stderr: $(cat stderr.txt)"; fi
case_name=optimize-bounds
run optimize "$SRC/tests/data/opt-small.json" --out out-opt --quiet
if [ "$rc" -eq 0 ]; then ok; else bad "optimize exit status $rc"; fi
if grep -q "variable bore ends on its lower bound" stderr.txt; then ok; else bad "no bound warning on stderr: $(cat stderr.txt)"; fi
if grep -q '"on_bounds"' out-opt/optimum.json && grep -q '"warning_count"' out-opt/optimum.json; then ok; else bad "optimum.json lacks on_bounds / warning_count"; fi

# ---- quiet on the paper's array -------------------------------------------------------------
case_name=fig4-quiet
run simulate "$SRC/problems/fig4-metachrony.json" --out out-fig4 --quiet --strict
if [ "$rc" -eq 0 ]; then ok; else bad "exit status $rc, expected 0 (stderr: $(cat stderr.txt))"; fi
if [ ! -s stderr.txt ]; then ok; else bad "warnings on fig4-metachrony: $(cat stderr.txt)"; fi
if grep -q '"warnings": \[\]' out-fig4/summary.json; then ok; else bad "summary.json of fig4 lists warnings"; fi

harness_end
