#!/usr/bin/env bash
# install.sh: morpho as a library that people install and embed.
#
# A copy of the source tree is built and installed into a fresh prefix; the
# copy and its build are then moved away, so nothing of a source tree is
# left to find.  From the prefix alone:
#   1. a C program built with `pkg-config --cflags --libs morpho`,
#   2. a C++ project that uses find_package(morpho),
#   3. the installed Python package (and its installed example, without a scene argument), and
#   4. the installed morpho tool
# simulate configuration 4 (its scene copied beside them, without its
# actuators/ folder: the shipped NM-low curve must come from share/morpho)
# and must print the committed swept area (tests/answers, within 1e-4
# relative, the tolerance of test_regression.c).  The shared library must export nothing but
# the mo_ API, and no file of the install may name the source tree.  Neither the tool nor
# the library may load MPI; with the MPI module installed (lib/morpho/morpho-mpi.so) and
# mpirun present, the installed tool also runs a 2 x 2-point S5 sweep on 2 ranks.
# usage: bash install.sh STEP WORK SOURCE_DIR, STEP one of
#   setup      copy, build, install into WORK/prefix, move the copy away, check
#              the exports and that no installed file names the source tree
#   pkgconfig | cmake | python | tool   one consumer (a CTest test each)
#   cleanup    remove WORK
set -euo pipefail
step=$1 work=$2 src=$3
unset MORPHO_ACTUATORS MORPHO_DATA_DIR MORPHO_LIBRARY
fail() { echo "FAIL: $*" >&2; exit 1; }
prefix=$work/prefix

setup() {
  rm -rf "$work"
  mkdir -p "$work/tree" "$work/run"
  tar -C "$src" --exclude='./build*' --exclude='./.git' -cf - . | tar -C "$work/tree" -xf -
  cmake -S "$work/tree" -B "$work/build" -DCMAKE_BUILD_TYPE=Release -DMORPHO_BUILD_TESTS=OFF >"$work/configure.log" 2>&1 ||
    { cat "$work/configure.log"; fail "configure"; }
  cmake --build "$work/build" -j "$(nproc)" >"$work/build.log" 2>&1 || { cat "$work/build.log"; fail "build"; }
  cmake --install "$work/build" --prefix "$prefix" >"$work/install.log" 2>&1 || { cat "$work/install.log"; fail "install"; }
  cp "$work/tree/problems/fig3-config4.json" "$work/tree/problems/fig3-config1.json" "$work/run/"
  python3 -c 'import json, sys; s = json.load(open(sys.argv[1])); v = s["sweep"]["variables"]; v[0]["n"] = 2; v[1]["n"] = 2
json.dump(s, open(sys.argv[2], "w"))' "$work/tree/problems/figS5-sweep-2d.json" "$work/run/sweep-small.json"
  mv "$work/tree" "$work/tree-moved-away"
  rm -rf "$work/build"
  [ ! -e "$work/tree" ] || fail "the source copy is still there"
  local libdir
  libdir=$(dirname "$(find "$prefix" -name 'libmorpho.so' | head -1)")
  [ -f "$libdir/libmorpho.so" ] || fail "libmorpho.so not installed"
  [ -f "$libdir/libmorpho.a" ] || fail "libmorpho.a not installed"
  [ -f "$prefix/include/morpho/morpho.h" ] || fail "headers not installed"
  [ -f "$prefix/share/morpho/actuators/NM-low.csv" ] || fail "curves not installed"
  [ -x "$prefix/bin/morpho" ] || fail "tool not installed"
  local bad
  bad=$(nm -D --defined-only "$libdir/libmorpho.so" | awk '{print $3}' | grep -v '^mo_' || true)
  [ -z "$bad" ] || fail "libmorpho.so exports more than mo_: $bad"
  echo "libmorpho.so exports $(nm -D --defined-only "$libdir/libmorpho.so" | wc -l) symbols, all mo_"
  if grep -rl --binary-files=text "$work/tree" "$prefix" >/dev/null 2>&1; then
    fail "installed files name the source tree: $(grep -rl --binary-files=text "$work/tree" "$prefix")"
  fi
  echo "$libdir" >"$work/libdir"
}

# the committed answer
want=$(sed -n 's/.*"swept_area_m2": *\([0-9.eE+-]*\).*/\1/p' "$src/tests/answers/fig3-config4.json")
[ -n "$want" ] || fail "no swept_area_m2 in tests/answers/fig3-config4.json"

check() { # label, output line: the committed area within 1e-4 (test_regression's tolerance)
  local got
  got=$(echo "$2" | sed -n 's/.*swept area \([0-9.eE+-]*\).*/\1/p')
  [ -n "$got" ] || fail "$1 printed no swept area: $2"
  awk -v g="$got" -v w="$want" 'BEGIN { d = g - w; if (d < 0) d = -d; exit !(d <= 1e-4 * w) }' ||
    fail "$1: swept area $got, expected $want within 1e-4"
  echo "$1: swept area $got (committed $want)"
}

case $step in
setup) setup; exit 0 ;;
cleanup) rm -rf "$work"; exit 0 ;;
esac

[ -f "$work/libdir" ] || fail "no install in $work (the setup test failed)"
libdir=$(cat "$work/libdir")
[ ! -e "$work/tree" ] || fail "the source copy came back"
cd "$work/run"
export LD_LIBRARY_PATH=$libdir
case $step in
pkgconfig)
  export PKG_CONFIG_PATH=$libdir/pkgconfig
  cc -std=c11 -Wall -Werror "$src/tests/install/consumer.c" $(pkg-config --cflags --libs morpho) -o consumer-pc
  check pkg-config "$(./consumer-pc fig3-config4.json)" ;;
cmake)
  cmake -S "$src/tests/install/cmake" -B cmake-build -DCMAKE_PREFIX_PATH="$prefix" >cmake.log 2>&1 || { cat cmake.log; fail "consumer configure"; }
  cmake --build cmake-build >>cmake.log 2>&1 || { cat cmake.log; fail "consumer build"; }
  check find_package "$(./cmake-build/consumer fig3-config4.json)" ;;
python)
  pydir=$(dirname "$(find "$prefix" -path '*/morpho/__init__.py' | head -1)")
  py=/usr/bin/python3
  [ -x "$py" ] || py=python3
  check python "$(PYTHONPATH=$(dirname "$pydir") "$py" -c 'import morpho; r = morpho.simulate("fig3-config4.json"); print("swept area %.12g" % r.metrics["swept_area_m2"])')"
  # the installed example as the README runs it, without a scene argument (it has no problems/ folder to find)
  example=$(PYTHONPATH=$(dirname "$pydir") "$py" "$prefix/share/morpho/examples/sweep_bore.py" -n 2 --out bore.png 2>&1) ||
    fail "the installed example: $example"
  echo "$example" | grep -q "^largest: [0-9.]* mm^2" || fail "the installed example printed no largest area: $example"
  echo "installed example: $(echo "$example" | tail -n 1)" ;;
tool)
  "$prefix/bin/morpho" simulate fig3-config4.json --out out --quiet
  check tool "$(sed -n 's/.*"swept_area_m2": *\([0-9.eE+-]*\).*/swept area \1/p' out/summary.json | head -1)"
  ! ldd "$prefix/bin/morpho" "$libdir/libmorpho.so" | grep -q libmpi || fail "the tool or the library loads MPI"
  if [ -f "$libdir/morpho/morpho-mpi.so" ] && command -v mpirun >/dev/null; then
    OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 mpirun --oversubscribe -n 2 "$prefix/bin/morpho" sweep \
      sweep-small.json --out sweep --quiet || fail "the installed tool under mpirun -n 2"
    rows=$(($(wc -l <sweep/sweep.csv) - 1))
    [ "$rows" = 4 ] || fail "the 2-rank sweep wrote $rows points, expected 4"
    echo "mpirun -n 2: the installed tool found its MPI module and swept $rows points"
  fi ;;
*) fail "unknown step $step" ;;
esac
