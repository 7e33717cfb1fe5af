#!/bin/bash
# test_bad_input.sh: the command-line tool's bad-input contract.
#   bash test_bad_input.sh MORPHO_BINARY SOURCE_DIR
#
# `morpho simulate SCENE.json --out DIR` on bad input must exit with status
# 2, print exactly one line on stderr of the form
#     file:line:col: path: what is wrong, what was expected
# (right file, line and JSON path), print nothing on stdout and write
# nothing (DIR must not exist afterwards).  Each case is a one-edit variant
# of tests/data/issue-config4.json (the scene text of the issue).  Command-line errors must exit
# 2 and name argv[N] and the option.  --version/--help exit 0, and a valid
# run writes summary.json and timeseries.csv and no temporary files.
set -u

MORPHO=${1:?usage: test_bad_input.sh MORPHO SOURCE_DIR}
SRC=${2:?usage: test_bad_input.sh MORPHO SOURCE_DIR}
export MORPHO_ACTUATORS=${MORPHO_ACTUATORS:-$SRC/problems/actuators}
. "$SRC/tests/harness.sh"
harness_begin bad-input
cp "$SRC/tests/data/issue-config4.json" base.json || exit 1

# line number of the first line of FILE containing the fixed string S
line_of() { grep -n -F -- "$2" "$1" | head -n 1 | cut -d: -f1; }

# make a variant: variant NAME SED-SCRIPT [BASE]  (writes NAME.json from BASE, default base.json)
variant() {
  sed -e "$2" "${3:-base.json}" >"$1.json"
  if cmp -s "${3:-base.json}" "$1.json"; then
    case_name=$1
    bad "the edit did not change the scene (sed script '$2')"
  fi
}

# column (1-based) of the first occurrence of the fixed string T on line L
# of FILE (the scenes are ASCII, so bytes are characters)
col_of() { awk -v l="$2" -v t="$3" 'NR == l { print index($0, t); exit }' "$1"; }

# expect_bad NAME FILE LINE PATH [NEEDLE [COLTEXT]]
#   Runs `simulate NAME.json --out out-NAME`; the message must start with
#   FILE:LINE:COL: PATH: (COL a positive integer; if COLTEXT is given, the
#   column where COLTEXT starts on that line), say ", expected", and contain
#   NEEDLE if given.
expect_bad() {
  case_name=$1
  local file=$2 line=$3 path=$4 needle=${5:-} coltext=${6:-}
  if [ -z "$line" ]; then
    bad "could not find the expected line in the test input"
    return
  fi
  run simulate "$1.json" --out "out-$1"
  if [ "$rc" -eq 2 ]; then ok; else bad "exit status $rc, expected 2 (stderr: $(cat stderr.txt))"; fi
  if [ "$nlines" -eq 1 ]; then ok; else bad "$nlines lines on stderr, expected exactly 1: $(cat stderr.txt)"; fi
  if [ ! -s stdout.txt ]; then ok; else bad "stdout not empty: $(cat stdout.txt)"; fi
  if [ ! -e "out-$1" ]; then ok; else bad "output folder out-$1 was created"; fi
  local prefix="$file:$line:"
  if [[ "$msg" == "$prefix"* ]]; then
    ok
    local rest=${msg#"$prefix"}
    local col=${rest%%:*}
    if [[ "$col" =~ ^[1-9][0-9]*$ ]]; then ok; else bad "column '$col' is not a positive integer in: $msg"; fi
    if [ -n "$coltext" ]; then
      local want
      want=$(col_of "$file" "$line" "$coltext")
      if [ "$col" = "$want" ]; then ok; else bad "column $col, expected $want (where '$coltext' starts): $msg"; fi
    fi
    rest=${rest#*: }
    if [[ "$rest" == "$path: "* ]]; then ok; else bad "path '$path' not found after file:line:col: in: $msg"; fi
  else
    bad "message does not start with '$prefix': $msg"
  fi
  if [[ "$msg" == *", expected "* ]]; then ok; else bad "message does not say ', expected ...': $msg"; fi
  if [ -n "$needle" ]; then
    if [[ "$msg" == *"$needle"* ]]; then ok; else bad "message does not mention '$needle': $msg"; fi
  fi
}

# expect_arg NAME ARGV-INDEX NEEDLE -- ARGS...
#   A command-line error: exit 2, one line naming argv[N] and NEEDLE.
expect_arg() {
  case_name=$1
  local idx=$2 needle=$3
  shift 4
  run "$@"
  if [ "$rc" -eq 2 ]; then ok; else bad "exit status $rc, expected 2 (stderr: $(cat stderr.txt))"; fi
  if [ "$nlines" -eq 1 ]; then ok; else bad "$nlines lines on stderr, expected exactly 1: $(cat stderr.txt)"; fi
  if [[ "$msg" == *"argv[$idx]"* ]]; then ok; else bad "message does not name argv[$idx]: $msg"; fi
  if [[ "$msg" == *"$needle"* ]]; then ok; else bad "message does not name '$needle': $msg"; fi
  if [ ! -e out-arg ]; then ok; else bad "output folder out-arg was created"; rm -rf out-arg; fi
}

# ---- malformed JSON: jansson's line:col --------------------------------------
# '@' inserted as line 2, column 11: `  "name": @"fig3-config4",`
variant json-token 's/"name": "fig3-config4",/"name": @"fig3-config4",/'
expect_bad json-token json-token.json 2 "(scene)" "invalid token"
if [[ "$msg" == "json-token.json:2:11: "* ]]; then ok; else bad "expected jansson's position 2:11: $msg"; fi
# a missing comma after line 2: the message points at the start of the next
# token, line 3 column 3 (`  "description"`; jansson itself says column 15,
# the token's last character)
variant json-comma 's/"name": "fig3-config4",/"name": "fig3-config4"/'
expect_bad json-comma json-comma.json 3 "(scene)"
if [[ "$msg" == "json-comma.json:3:3: "* ]]; then ok; else bad "expected the token's start 3:3: $msg"; fi
# a misspelt literal: its first character, after a two-byte UTF-8 one on the line
# (`  "name": "é", "x": tru`: the token starts at character 21, byte 22)
printf '{\n  "name": "\xc3\xa9", "x": tru\n}\n' > json-literal.json
expect_bad json-literal json-literal.json 2 "(scene)" "invalid token"
if [[ "$msg" == "json-literal.json:2:21: "* ]]; then ok; else bad "expected the token's start 2:21: $msg"; fi

# ---- scene errors -----------------------------------------------------------------
variant top-key '/"name": "fig3-config4",/a\  "colour": "red",'
expect_bad top-key top-key.json "$(line_of top-key.json '"colour"')" colour "unknown key" '"colour"'

variant res-key 's/"length": 0.010}/"length": 0.010, "diamter": 1e-4}/'
expect_bad res-key res-key.json "$(line_of res-key.json '"diamter"')" "restrictors[1].diamter" "unknown key" '"diamter"'

variant wrong-type 's/"length": 0.010/"length": "0.010"/'
expect_bad wrong-type wrong-type.json "$(line_of wrong-type.json '"0.010"')" "restrictors[1].length" "a string" '"0.010"'

variant to-unknown 's/"to": "tip"/"to": "tipp"/'
expect_bad to-unknown to-unknown.json "$(line_of to-unknown.json '"tipp"')" "restrictors[1].to" "tipp" '"tipp"'

variant self-loop 's/"from": "base", "to": "tip"/"from": "tip", "to": "tip"/'
expect_bad self-loop self-loop.json "$(line_of self-loop.json '"from": "tip"')" "restrictors[1].to" "itself" '"tip", "law"'

variant neg-diameter 's/"diameter": 1.7e-4/"diameter": -1.7e-4/'
expect_bad neg-diameter neg-diameter.json "$(line_of neg-diameter.json '-1.7e-4')" "restrictors[1].diameter" "expected a bore from 1e-06 to 1 m" '-1.7e-4'

variant zero-length 's/"length": 0.010/"length": 0/'
expect_bad zero-length zero-length.json "$(line_of zero-length.json '"length": 0}')" "restrictors[1].length" "expected a length from 1e-06 to 10000 m" '0}'
# a length of 1e-300 m passed once (its conductance, 1e290 m^3/(s Pa), is finite) and failed the solver: exit 1
variant tiny-length 's/"length": 0.010/"length": 1e-300/'
expect_bad tiny-length tiny-length.json "$(line_of tiny-length.json '1e-300')" "restrictors[1].length" "is 1e-300, expected a length" '1e-300}'

variant no-high 's/"high": 3.0e5, //'
expect_bad no-high no-high.json "$(line_of no-high.json '"waveform"')" "sources[0].waveform" "'high'" '{"shape"'

variant bad-law 's/"law": "laminar"/"law": "turbulent"/'
expect_bad bad-law bad-law.json "$(line_of bad-law.json '"turbulent"')" "restrictors[1].law" "turbulent" '"turbulent"'

variant bad-type 's/{"id": "tip", "type": "NM-low"}/{"id": "tip", "type": "NM-medium"}/'
expect_bad bad-type bad-type.json "$(line_of bad-type.json '"NM-medium"')" "actuators[1].type" "NM-medium" '"NM-medium"'

variant no-curve 's/{"id": "tip", "type": "NM-low"}/{"id": "tip", "curve": "nosuch.csv"}/'
expect_bad no-curve no-curve.json "$(line_of no-curve.json '"nosuch.csv"')" "actuators[1].curve" "nosuch.csv" '"nosuch.csv"'

# a curve file with a bad row: the message names the CSV file and its line
sed -e 's/^0\.450,170\.0,8\.53$/0.450,17O.0,8.53/' "$SRC/problems/actuators/NM-low.csv" >bad.csv
csv_line=$(line_of bad.csv '17O.0')
csv_col=$(col_of bad.csv "$csv_line" '17O.0')
variant bad-row 's/{"id": "tip", "type": "NM-low"}/{"id": "tip", "curve": "bad.csv"}/'
case_name=bad-row
run simulate bad-row.json --out out-bad-row
if [ "$rc" -eq 2 ]; then ok; else bad "exit status $rc, expected 2 (stderr: $(cat stderr.txt))"; fi
if [ "$nlines" -eq 1 ]; then ok; else bad "$nlines lines on stderr, expected exactly 1: $(cat stderr.txt)"; fi
if [ -n "$csv_line" ] && [[ "$msg" =~ ^(\./)?bad\.csv:${csv_line}:${csv_col}:\ p\[kPa\]:\ .*,\ expected\  ]]; then ok; else
  bad "expected 'bad.csv:${csv_line}:${csv_col}: p[kPa]: ..., expected ...': $msg"
fi
if [ ! -e out-bad-row ]; then ok; else bad "output folder was created"; fi

variant dup-id 's/{"id": "tip", "type": "NM-low"}/{"id": "base", "type": "NM-low"}/'
# the duplicate is the second actuator with id "base"
dup_line=$(grep -n -F '{"id": "base", "type": "NM-low"}' dup-id.json | sed -n 2p | cut -d: -f1)
expect_bad dup-id dup-id.json "$dup_line" "actuators[1].id" "duplicate" '"base"'

# two sources in one rigid group (law "none")
variant two-sources '/{"id": "supply", "waveform"/{s/}}$/}},/;p;s/"supply"/"supply2"/;s/},$/}/}
/"restrictors": \[/a\    {"from": "supply2", "to": "base", "law": "none"},'
expect_bad two-sources two-sources.json "$(line_of two-sources.json '"supply2", "waveform"')" "sources[1]" "supply2" '{"id": "supply2"'

# an actuator joined rigidly to another actuator, with no source in the group
variant rigid-nosource 's/{"id": "tip", "type": "NM-low"}/{"id": "tip", "type": "NM-low"}, {"id": "extra", "type": "NM-low"}/
s/"law": "laminar", "diameter": 1.7e-4, "length": 0.010}/&,\n    {"from": "tip", "to": "extra", "law": "none"}/'
expect_bad rigid-nosource rigid-nosource.json "$(line_of rigid-nosource.json '{"id": "tip"')" "actuators[1]" "no source" '{"id": "tip"'

# an actuator connected to nothing
variant lonely '/{"id": "tip", "type": "NM-low"}/a\    ,{"id": "lonely", "type": "NM-low"}'
expect_bad lonely lonely.json "$(line_of lonely.json '"lonely"')" "actuators[2]" "lonely" '{"id": "lonely"'

variant bad-method 's/"periodic_tol": 1e-6}/"periodic_tol": 1e-6, "method": "rk99"}/'
expect_bad bad-method bad-method.json "$(line_of bad-method.json '"rk99"')" "simulate.method" "rk99" '"rk99"'
variant bad-linsol 's/"periodic_tol": 1e-6}/"periodic_tol": 1e-6, "linear_solver": "klu"}/'
expect_bad bad-linsol bad-linsol.json "$(line_of bad-linsol.json '"klu"')" "simulate.linear_solver" "expected \"auto\", \"dense\", \"band\", \"sparse\" or \"tree\"" '"klu"'

# ---- what is recorded, and how the cycle is analysed ----------------------------------
# tolerances that cannot give an answer (the issue's rtol 5, and below 1e-14)
variant rtol-five 's/"periodic_tol": 1e-6}/"periodic_tol": 1e-6, "rtol": 5}/'
expect_bad rtol-five rtol-five.json "$(line_of rtol-five.json '"rtol": 5')" "simulate.rtol" "cannot give an answer" '5}'
variant rtol-tiny 's/"periodic_tol": 1e-6}/"periodic_tol": 1e-6, "rtol": 1e-15}/'
expect_bad rtol-tiny rtol-tiny.json "$(line_of rtol-tiny.json '"rtol": 1e-15')" "simulate.rtol" "1e-14" '1e-15'
expect_arg rtol-option 3 --rtol -- simulate base.json --rtol 0.5 --out out-arg
# atol outside rtol's range times the smallest curve volume range (1e-300 m^3 failed every method: exit 1)
variant atol-tiny 's/"periodic_tol": 1e-6}/"periodic_tol": 1e-6, "atol": 1e-300}/'
expect_bad atol-tiny atol-tiny.json "$(line_of atol-tiny.json '"atol": 1e-300')" "simulate.atol" "of the smallest curve volume range" '1e-300'
expect_arg atol-option 3 "--atol: is 1e-300 m^3" -- simulate base.json --atol 1e-300 --out out-arg
# a step bound that cannot cover the period in max_steps steps (1e-300 s: too much work, exit 1)
variant max-step-tiny 's/"periodic_tol": 1e-6}/"periodic_tol": 1e-6, "max_step": 1e-300}/'
expect_bad max-step-tiny max-step-tiny.json "$(line_of max-step-tiny.json '"max_step": 1e-300')" "simulate.max_step" "more than max_steps" '1e-300'
expect_arg step-option 5 "--step: is 1e-300 s" -- simulate base.json --method euler --step 1e-300 --out out-arg
# an initial volume where the run counts as diverged at t = 0 (1e300 m^3 failed every method, 1 m^3 the
# Fig. 4 array's: exit 1; test_checks' 10 ml is a warning)
variant v0-far 's/{"id": "tip", "type": "NM-low"}/{"id": "tip", "type": "NM-low", "initial_volume": 1e300}/'
expect_bad v0-far v0-far.json "$(line_of v0-far.json '1e300')" "actuators[1].initial_volume" "where a run has diverged" '1e300'
variant v0-litre 's/{"id": "tip", "type": "NM-low"}/{"id": "tip", "type": "NM-low", "initial_volume": 1.0}/'
expect_bad v0-litre v0-litre.json "$(line_of v0-litre.json '"initial_volume": 1.0')" "actuators[1].initial_volume" "is 1 m^3" '1.0}'
variant record-word 's/"periodic_tol": 1e-6}/"periodic_tol": 1e-6, "record": "everything"}/'
expect_bad record-word record-word.json "$(line_of record-word.json '"everything"')" "simulate.record" "everything" '"everything"'
variant record-id 's/"periodic_tol": 1e-6}/"periodic_tol": 1e-6, "record": {"actuators": ["base", "tipp"]}}/'
expect_bad record-id record-id.json "$(line_of record-id.json '"tipp"')" "simulate.record.actuators[1]" "tipp" '"tipp"'
variant record-key 's/"periodic_tol": 1e-6}/"periodic_tol": 1e-6, "record": {"actuator": "all"}}/'
expect_bad record-key record-key.json "$(line_of record-key.json '"actuator"')" "simulate.record.actuator" "unknown key" '"actuator"'
variant record-every 's/"periodic_tol": 1e-6}/"periodic_tol": 1e-6, "record": {"actuators": "all", "every": 0}}/'
expect_bad record-every record-every.json "$(line_of record-every.json '"every"')" "simulate.record.every" "0"
variant periodic-mode 's/"periodic_tol": 1e-6}/"periodic_tol": 1e-6, "periodic": "newton"}/'
expect_bad periodic-mode periodic-mode.json "$(line_of periodic-mode.json '"newton"')" "simulate.periodic" "newton" '"newton"'
variant shoot-start 's/"periodic_tol": 1e-6}/"periodic_tol": 1e-6, "periodic": "shoot", "shoot_start": "resting"}/'
expect_bad shoot-start shoot-start.json "$(line_of shoot-start.json '"resting"')" "simulate.shoot_start" "resting" '"resting"'
variant analysis-mode 's/"periodic_tol": 1e-6}/"periodic_tol": 1e-6, "analysis": "streamed"}/'
expect_bad analysis-mode analysis-mode.json "$(line_of analysis-mode.json '"streamed"')" "simulate.analysis" "streamed" '"streamed"'

# a key written with a JSON escape (\u0072 is 'r'): jansson decodes it to
# "color"; the message must still locate it (line 2), not say line 0
variant escaped-key 's/"name": "fig3-config4",/"name": "fig3-config4", "colo\\u0072": 1,/'
expect_bad escaped-key escaped-key.json 2 color "unknown key" '"colo'

# a key with a '.' or '[' in it is located where it is written, not at the member its
# path spells (the message pointed at fluid's viscosity, line 4)
variant dotted-key 's/"simulate": {/"fluid.viscosity": 1, "simulate": {/'
expect_bad dotted-key dotted-key.json "$(line_of dotted-key.json '"fluid.viscosity"')" fluid.viscosity "unknown key" '"fluid.viscosity"'
variant bracket-key 's/"simulate": {/"sources[0]": 1, "simulate": {/'
expect_bad bracket-key bracket-key.json "$(line_of bracket-key.json '"sources[0]"')" "sources[0]" "unknown key" '"sources[0]"'

# ---- errors inside patterns (load/pattern.h) --------------------------------------
# one-edit variants of tests/data/patterns.json (a chain, a tree, a carpet and
# hand-written elements), which itself runs
cp "$SRC/tests/data/patterns.json" patterns.json || exit 1
case_name=patterns-valid
run simulate patterns.json --out out-patterns --samples 50 --quiet
if [ "$rc" -eq 0 ]; then ok; else bad "the pattern scene fails: exit status $rc: $(cat stderr.txt)"; fi
rm -rf out-patterns

variant pat-type 's/"actuator": {"type": "NM-low"},$/"actuator": {"type": "NM-lo"},/' patterns.json
expect_bad pat-type pat-type.json "$(line_of pat-type.json '"NM-lo"')" "patterns[0].actuator.type" "NM-lo" '"NM-lo"'

variant pat-key 's/"law": "laminar", "diameter": 4e-4/"law": "laminar", "diamter": 4e-4/' patterns.json
expect_bad pat-key pat-key.json "$(line_of pat-key.json '"diamter"')" "patterns[1].tube.diamter" "did you mean 'diameter'" '"diamter"'

variant pat-n 's/"n": 3,/"n": -3,/' patterns.json
expect_bad pat-n pat-n.json "$(line_of pat-n.json '"n": -3')" "patterns[0].n" "[1, 1000000]" '-3'

variant pat-list 's/\[2e-4, 2e-4, 2e-4\]/[2e-4, 2e-4]/' patterns.json
expect_bad pat-list pat-list.json "$(line_of pat-list.json '[2e-4, 2e-4]')" "patterns[0].tube.diameter" "list of 3" '[2e-4'

variant pat-entry 's/\[2e-4, 2e-4, 2e-4\]/[2e-4, 0, 2e-4]/' patterns.json
expect_bad pat-entry pat-entry.json "$(line_of pat-entry.json '[2e-4, 0, 2e-4]')" "patterns[0].tube.diameter[1]" "expected a bore" '0, 2e-4]'

variant pat-from 's/"from": "c-3"/"from": "c-4"/' patterns.json
expect_bad pat-from pat-from.json "$(line_of pat-from.json '"c-4"')" "patterns[1].from" "c-4" '"c-4"'

variant pat-dup 's/{"id": "side", "type": "NM-low"}/{"id": "f-2", "type": "NM-low"}/' patterns.json
expect_bad pat-dup pat-dup.json "$(line_of pat-dup.json '"id": "f"')" "patterns[1].id" "actuators[0] (line $(line_of pat-dup.json '"f-2"')" '"f"'

variant pat-hand 's/"from": "c-2", "to": "side"/"from": "c-9", "to": "side"/' patterns.json
expect_bad pat-hand pat-hand.json "$(line_of pat-hand.json '"c-9"')" "restrictors[0].from" "c-9" '"c-9"'

variant pat-array 's/"array": {"actuators": "c",/"array": {"actuators": "cp",/' patterns.json
expect_bad pat-array pat-array.json "$(line_of pat-array.json '"actuators": "cp"')" "array.actuators" "carpet" '"cp",'

# ---- found by an adversarial pass over the loaders ----------------------------------
# a restrictor listed twice in the record overran the list of recorded flows (a heap
# overflow); an actuator listed twice was silently dropped: both are bad input now
variant record-res-dup 's/"periodic_tol": 1e-6}/"periodic_tol": 1e-6, "record": {"restrictors": ["r1", "r1", "r1"]}}/'
expect_bad record-res-dup record-res-dup.json "$(line_of record-res-dup.json '"r1", "r1"')" "simulate.record.restrictors[1]" "entry 0" '"r1", "r1"]'
variant record-act-dup 's/"periodic_tol": 1e-6}/"periodic_tol": 1e-6, "record": {"actuators": ["tip", "base", "tip"]}}/'
expect_bad record-act-dup record-act-dup.json "$(line_of record-act-dup.json '"tip", "base", "tip"')" "simulate.record.actuators[2]" "entry 0" '"tip"]'

# control characters in a key or a value (JSON escapes) must not break the one line or
# reach the terminal: they are shown as '?'
variant ctl-newline 's/"name": "fig3-config4",/"name": "fig3-config4", "a\\nb\\u001b[31m": 1,/'
expect_bad ctl-newline ctl-newline.json 2 'a?b?[31m' "unknown key" '"a'
if ! grep -q $'\x1b' stderr.txt; then ok; else bad "an escape character reached stderr"; fi
variant ctl-cr 's/{"id": "tip", "type": "NM-low"}/{"id": "tip", "type": "NM\\rlow"}/'
expect_bad ctl-cr ctl-cr.json "$(line_of ctl-cr.json 'NM\rlow')" "actuators[1].type" "'NM?low'" '"NM'

# a key of 5000 characters: the message keeps its position and its ', expected'
key=$(printf 'k%.0s' $(seq 5000))
variant long-key "s/\"name\": \"fig3-config4\",/\"name\": \"fig3-config4\", \"$key\": 1,/"
expect_bad long-key long-key.json 2 "$(printf 'k%.0s' $(seq 200))..." "unknown key" '"kkk'

# a tube whose conductance G = pi d^4 / (128 mu L) overflows: the solver failed at
# t = 0 (exit 1); bad input at the restrictor now
variant bore-huge 's/"diameter": 1.7e-4/"diameter": 1e300/'
expect_bad bore-huge bore-huge.json "$(line_of bore-huge.json '1e300')" "restrictors[1].diameter" "is 1e+300, expected a bore" '1e300'
# bore and length in range, a fluid that overflows the friction coefficient K = 8 rho f L / (pi^2 d^5)
variant dense-fluid 's/"density": 1.78/"density": 1e300/'
expect_bad dense-fluid dense-fluid.json "$(line_of dense-fluid.json '"from": "base"')" "restrictors[1]" "conductance" '{"from": "base"'
variant chain-bore 's/\[2e-4, 2e-4, 2e-4\]/[2e-4, 1e80, 2e-4]/' patterns.json
expect_bad chain-bore chain-bore.json "$(line_of chain-bore.json '1e80')" "patterns[0].tube.diameter[1]" "is 1e+80, expected a bore" '1e80'

# a curve file that cannot be read is bad input at the scene's "curve" key
variant curve-dir 's/{"id": "tip", "type": "NM-low"}/{"id": "tip", "curve": "adir.csv"}/'
mkdir -p adir.csv
expect_bad curve-dir curve-dir.json "$(line_of curve-dir.json '"adir.csv"')" "actuators[1].curve" "not a regular file" '"adir.csv"'
variant curve-big 's/{"id": "tip", "type": "NM-low"}/{"id": "tip", "curve": "big.csv"}/'
truncate -s 65M big.csv
expect_bad curve-big curve-big.json "$(line_of curve-big.json '"big.csv"')" "actuators[1].curve" "expected at most" '"big.csv"'
rm -f big.csv

# expect_csv NAME CSV-TEXT LINE COL NEEDLE: a scene whose tip reads NAME.csv (printf
# format CSV-TEXT) fails with NAME.csv:LINE:COL: ..., expected ...
expect_csv() {
  case_name=$1
  # shellcheck disable=SC2059
  printf "$2" >"$1.csv"
  sed -e "s/{\"id\": \"tip\", \"type\": \"NM-low\"}/{\"id\": \"tip\", \"curve\": \"$1.csv\"}/" base.json >"$1.json"
  run simulate "$1.json" --out "out-$1"
  if [ "$rc" -eq 2 ]; then ok; else bad "exit status $rc, expected 2 (stderr: $(cat stderr.txt))"; fi
  if [ "$nlines" -eq 1 ]; then ok; else bad "$nlines lines on stderr, expected exactly 1: $(cat -A stderr.txt)"; fi
  if [[ "$msg" =~ ^(\./)?$1\.csv:$3:$4:\ .*,\ expected\  ]]; then ok; else bad "expected '$1.csv:$3:$4: ..., expected ...': $msg"; fi
  if [[ "$msg" == *"$5"* ]]; then ok; else bad "message does not mention '$5': $msg"; fi
  if [ ! -e "out-$1" ]; then ok; else bad "output folder was created"; fi
}
# a row with a field too many points at that field; one too few just past the row's end
expect_csv csv-extra 'dv[ml],p[kPa]\n0,0\n0.1,50,junk\n0.2,100\n' 3 8 "3 fields"
expect_csv csv-comma 'dv[ml],p[kPa]\n0,0\n0.1,50,\n0.2,100\n' 3 8 "3 fields"
expect_csv csv-short 'dv[ml],p[kPa]\n0,0\n0.1\n0.2,100\n' 3 4 "1 field"
# a NUL byte (a binary file) is located
expect_csv csv-nul 'dv[ml],p[kPa]\n0,0\n0.1,5\0000\n0.2,100\n' 3 6 "NUL"
# strtod's other spellings are not decimal numbers: a hex float, inf, nan
expect_csv csv-hex 'dv[ml],p[kPa]\n0,0\n0.1,0x1p-3\n0.2,100\n' 3 5 "'0x1p-3' is not a number, expected a decimal number"
expect_csv csv-inf 'dv[ml],p[kPa]\n0,0\n0.1,inf\n0.2,100\n' 3 5 "'inf' is not a number, expected a decimal number"
expect_csv csv-nan 'dv[ml],p[kPa]\n0,0\nnan,50\n0.2,100\n' 3 1 "'nan' is not a number, expected a decimal number"
# sizes beyond physics/limits.h (a pressure of 1e300 kPa failed the solver at t = 0: exit 1)
expect_csv csv-huge-p 'dv[ml],p[kPa]\n0,0\n0.1,1e300\n0.2,100\n' 3 5 "'1e300' is 1e+303 Pa, expected at most 1e+08 Pa"
expect_csv csv-huge-v 'dv[ml],p[kPa]\n0,0\n0.1,50\n2e6,100\n' 4 1 "'2e6' is 2 m^3, expected at most 1 m^3"
expect_csv csv-huge-k 'dv[ml],p[kPa],kappa[1/m]\n0,0,0\n0.1,50,1\n0.2,100,-2e6\n' 4 9 "'-2e6' is -2e+06 1/m, expected at most 1e+06 1/m"
expect_csv csv-overflow 'dv[ml],p[kPa]\n0,0\n0.1,1e999\n0.2,100\n' 3 5 "is not finite"

# an empty scene: jansson's column 0 is shown as column 1
: >empty.json
expect_bad empty empty.json 1 "(scene)" "expected valid JSON"
if [[ "$msg" == "empty.json:1:1: "* ]]; then ok; else bad "expected empty.json:1:1: $msg"; fi

# ---- command-line errors -------------------------------------------------------
expect_arg opt-unknown 3 --bogus -- simulate base.json --bogus --out out-arg
expect_arg samples-abc 3 --samples -- simulate base.json --samples abc --out out-arg
# bench process --phases writes a simulate's outputs: only where --out says, never into results/bench
expect_arg phases-no-out 3 --out -- bench process --phases base.json
if [ ! -e results ]; then ok; else bad "bench process --phases wrote into results/"; rm -rf results; fi
expect_arg samples-eq 3 --samples -- simulate base.json --samples=abc --out out-arg
expect_arg samples-1 3 --samples -- simulate base.json --samples 1 --out out-arg
# numbers in argv are the digits alone: no space around them, no hex float, inf or nan
expect_arg samples-lead-space 3 "' 100' is not an integer" -- simulate base.json --samples ' 100' --out out-arg
expect_arg samples-trail-space 3 "'100 ' is not an integer" -- simulate base.json --samples '100 ' --out out-arg
expect_arg rtol-lead-space 3 "' 1e-6' is not a number" -- simulate base.json --rtol ' 1e-6' --out out-arg
expect_arg rtol-hex 3 "'0x1p-20' is not a number" -- simulate base.json --rtol 0x1p-20 --out out-arg
expect_arg rtol-inf 3 "'inf' is not a number" -- simulate base.json --rtol inf --out out-arg
expect_arg samples-none 5 --samples -- simulate base.json --out out-arg --samples
expect_arg rtol-neg 3 --rtol -- simulate base.json --rtol -1 --out out-arg
expect_arg method 3 --method -- simulate base.json --method nosuch --out out-arg
expect_arg no-scene 4 SCENE.json -- simulate --out out-arg
expect_arg two-scenes 3 base.json -- simulate base.json base.json --out out-arg
expect_arg command 1 frobnicate -- frobnicate
# bench process --against a program that is not there: bad input before --out is made
expect_arg against-missing 3 "--against: ./no-such-morpho: No such file or directory, expected an executable" -- bench process --against ./no-such-morpho --out out-arg
expect_arg against-not-exec 3 "--against: base.json: not executable, expected an executable" -- bench process --against base.json --out out-arg
# a benchmark's own options name it (the message said "morpho bench <word>:")
expect_arg bench-word 3 --max-n -- bench scale --max-n 0
if [[ "$msg" == "morpho bench scale: argv[3]: "* ]]; then ok; else bad "expected 'morpho bench scale: argv[3]: ': $msg"; fi

case_name=missing-scene
run simulate nosuch.json --out out-arg
if [ "$rc" -eq 2 ]; then ok; else bad "exit status $rc, expected 2"; fi
if [ "$nlines" -eq 1 ]; then ok; else bad "$nlines lines on stderr, expected 1: $(cat stderr.txt)"; fi
if [[ "$msg" == "nosuch.json: "*", expected "* ]]; then ok; else bad "message should name nosuch.json: $msg"; fi
if [ ! -e out-arg ]; then ok; else bad "output folder was created"; fi

case_name=no-args
run
if [ "$rc" -eq 2 ]; then ok; else bad "morpho without arguments: exit status $rc, expected 2"; fi

# ---- help and version ---------------------------------------------------------------
for args in "--version" "--help" "simulate --help"; do
  case_name="morpho $args"
  # shellcheck disable=SC2086
  run $args
  if [ "$rc" -eq 0 ]; then ok; else bad "exit status $rc, expected 0"; fi
  if [ -s stdout.txt ]; then ok; else bad "nothing printed on stdout"; fi
  if [ ! -s stderr.txt ]; then ok; else bad "stderr not empty: $(cat stderr.txt)"; fi
done
case_name=version
run --version
if grep -Eq '^morpho [0-9]+\.[0-9]+\.[0-9]+' stdout.txt; then ok; else bad "version line: $(cat stdout.txt)"; fi

# ---- a valid run ------------------------------------------------------------------------
case_name=valid
# base.json is configuration 4 under the laminar law beyond its range (Re ~1e4, a
# flow-regime warning, test_checks.sh); the valid run takes the regime-aware law
variant valid 's/"laminar"/"regime"/'
run simulate valid.json --out good/run --samples 200 --quiet
if [ "$rc" -eq 0 ]; then ok; else bad "exit status $rc, expected 0 (stderr: $(cat stderr.txt))"; fi
if [ ! -s stderr.txt ]; then ok; else bad "stderr not empty: $(cat stderr.txt)"; fi
if [ ! -s stdout.txt ]; then ok; else bad "--quiet printed: $(cat stdout.txt)"; fi
for f in summary.json timeseries.csv; do
  if [ -s "good/run/$f" ]; then ok; else bad "good/run/$f missing or empty"; fi
done
hidden=$(ls -A good/run 2>/dev/null | grep '^\.' || true)
if [ -z "$hidden" ]; then ok; else bad "temporary files left in the output folder: $hidden"; fi
others=$(ls -A good/run 2>/dev/null | grep -v -x -e summary.json -e timeseries.csv -e manifest.json || true)
if [ -z "$others" ]; then ok; else bad "unexpected files in the output folder: $others"; fi
if command -v jq >/dev/null 2>&1; then
  if jq -e . good/run/summary.json >/dev/null 2>&1; then ok; else bad "summary.json is not valid JSON"; fi
fi
# 200 samples over one period: a header and 200 rows (or 201 with the end point)
rows=$(grep -vc '^#' good/run/timeseries.csv 2>/dev/null || echo 0)
if [ "$rows" -ge 201 ] && [ "$rows" -le 202 ]; then ok; else bad "timeseries.csv has $rows lines, expected a header and 200 (or 201) samples"; fi
# the same run without --quiet reports what it wrote on stdout
run simulate valid.json --out good/run2 --samples 200
if [ "$rc" -eq 0 ] && grep -q 'summary.json' stdout.txt; then ok; else bad "non-quiet run: status $rc, stdout: $(cat stdout.txt)"; fi

harness_end
