#!/bin/bash
# test_readme.sh: what the README tells a new user, checked on the tool.
#   bash test_readme.sh MORPHO_BINARY SOURCE_DIR
#
# - `simulate` names every file it wrote (README, "Command line": the
#   kymograph of an array, the phase map of a carpet): each file of the
#   output folder is on its "wrote" line;
# - a carpet of one row (the hand-written "carpet" block takes any rows x
#   cols) gets a phase map without a gnuplot warning (gnuplot's image needs
#   2 x 2 cells; checked when gnuplot is installed).
set -u

MORPHO=${1:?usage: test_readme.sh MORPHO SOURCE_DIR}
SRC=${2:?usage: test_readme.sh MORPHO SOURCE_DIR}
case $MORPHO in /*) ;; *) MORPHO=$PWD/$MORPHO ;; esac

TMP=$(mktemp -d "${TMPDIR:-/tmp}/morpho-readme.XXXXXX") || exit 1
trap 'rm -rf "$TMP"' EXIT
cd "$TMP" || exit 1

checks=0
fails=0
ok() { checks=$((checks + 1)); }
bad() {
  checks=$((checks + 1))
  fails=$((fails + 1))
  echo "FAIL [$case_name]: $*" >&2
}
run() {
  "$MORPHO" "$@" >stdout.txt 2>stderr.txt
  rc=$?
  msg=$(head -n 1 stderr.txt)
}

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

echo "$checks checks, $fails failed"
[ "$fails" -eq 0 ]
