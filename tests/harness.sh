# tests/harness.sh: what the command-line shell tests share (sourced, not run).
#   . "$SRC/tests/harness.sh"; harness_begin NAME
# Before sourcing, MORPHO (the tool) and SRC (the source tree) are set.
# harness_begin makes MORPHO absolute, works in a fresh temporary folder
# (removed at exit) and starts the counts; ok and bad count one check each
# (bad names the current case_name), run captures a call of the tool
# (stdout.txt, stderr.txt, rc, msg = stderr's first line, nlines = its
# lines), and harness_end prints the counts and fails when a check failed.

harness_begin() {
  case $MORPHO in /*) ;; *) MORPHO=$PWD/$MORPHO ;; esac
  TMP=$(mktemp -d "${TMPDIR:-/tmp}/morpho-$1.XXXXXX") || exit 1
  trap 'rm -rf "$TMP"' EXIT
  cd "$TMP" || exit 1
  checks=0
  fails=0
  case_name=""
}

ok() { checks=$((checks + 1)); }

bad() {
  checks=$((checks + 1))
  fails=$((fails + 1))
  echo "FAIL [$case_name]: $*" >&2
}

run() {
  "$MORPHO" "$@" >stdout.txt 2>stderr.txt
  rc=$?
  nlines=$(wc -l <stderr.txt)
  msg=$(head -n 1 stderr.txt)
  if [ -n "${VERBOSE:-}" ]; then echo "[${case_name:-}] exit $rc: $msg"; fi
}

harness_end() {
  echo "$checks checks, $fails failed"
  [ "$fails" -eq 0 ]
}
