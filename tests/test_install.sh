#!/usr/bin/env bash
# test_install.sh: morpho as a library that people install and embed.
#
# A copy of the source tree is built and installed into a fresh prefix; the
# copy and its build are then moved away, so nothing of a source tree is
# left to find.  From the prefix alone:
#   1. a C program built with `pkg-config --cflags --libs morpho`,
#   2. a C++ project that uses find_package(morpho),
#   3. the installed Python package, and
#   4. the installed morpho tool
# simulate configuration 4 (its scene copied beside them, without its
# actuators/ folder: the shipped NM-low curve must come from share/morpho)
# and must print the committed swept area (tests/answers, within 1e-4
# relative, the tolerance of test_regression.c), all four the same value to
# the last digit printed (one build of the same code).  The shared library must export nothing but
# the mo_ API, and no file of the install may name the source tree.
# usage: bash test_install.sh MORPHO SOURCE_DIR
set -euo pipefail
src=$2
unset MORPHO_ACTUATORS MORPHO_DATA_DIR MORPHO_LIBRARY
tmp=$(mktemp -d "${TMPDIR:-/tmp}/morpho-install.XXXXXX")
trap 'rm -rf "$tmp"' EXIT
fail() { echo "FAIL: $*" >&2; exit 1; }

# the committed answer
want=$(sed -n 's/.*"swept_area_m2": *\([0-9.eE+-]*\).*/\1/p' "$src/tests/answers/fig3-config4.json")
[ -n "$want" ] || fail "no swept_area_m2 in tests/answers/fig3-config4.json"

echo "== copy, build and install into $tmp/prefix"
mkdir -p "$tmp/tree"
tar -C "$src" --exclude='./build*' --exclude='./.git' -cf - . | tar -C "$tmp/tree" -xf -
cmake -S "$tmp/tree" -B "$tmp/build" -DCMAKE_BUILD_TYPE=Release -DMORPHO_BUILD_TESTS=OFF >"$tmp/configure.log" 2>&1 ||
  { cat "$tmp/configure.log"; fail "configure"; }
cmake --build "$tmp/build" -j "$(nproc)" >"$tmp/build.log" 2>&1 || { cat "$tmp/build.log"; fail "build"; }
cmake --install "$tmp/build" --prefix "$tmp/prefix" >"$tmp/install.log" 2>&1 || { cat "$tmp/install.log"; fail "install"; }
mkdir -p "$tmp/work"
cp "$tmp/tree/problems/fig3-config4.json" "$tmp/work/"
mv "$tmp/tree" "$tmp/tree-moved-away"
rm -rf "$tmp/build"
[ ! -e "$tmp/tree" ] || fail "the source copy is still there"

prefix=$tmp/prefix
libdir=$(dirname "$(find "$prefix" -name 'libmorpho.so' | head -1)")
[ -f "$libdir/libmorpho.so" ] || fail "libmorpho.so not installed"
[ -f "$libdir/libmorpho.a" ] || fail "libmorpho.a not installed"
[ -f "$prefix/include/morpho/morpho.h" ] || fail "headers not installed"
[ -f "$prefix/share/morpho/actuators/NM-low.csv" ] || fail "curves not installed"
[ -x "$prefix/bin/morpho" ] || fail "tool not installed"

echo "== exports: the mo_ API only"
bad=$(nm -D --defined-only "$libdir/libmorpho.so" | awk '{print $3}' | grep -v '^mo_' || true)
[ -z "$bad" ] || fail "libmorpho.so exports more than mo_: $bad"
echo "$(nm -D --defined-only "$libdir/libmorpho.so" | wc -l) symbols"
if grep -rl --binary-files=text "$tmp/tree" "$prefix" >/dev/null 2>&1; then
  fail "installed files name the source tree: $(grep -rl --binary-files=text "$tmp/tree" "$prefix")"
fi

first=""
check() { # label, output line
  local got
  got=$(echo "$2" | sed -n 's/.*swept area \([0-9.eE+-]*\).*/\1/p')
  [ -n "$got" ] || fail "$1 printed no swept area: $2"
  awk -v g="$got" -v w="$want" 'BEGIN { d = g - w; if (d < 0) d = -d; exit !(d <= 1e-4 * w) }' ||
    fail "$1: swept area $got, expected $want within 1e-4"
  [ -z "$first" ] && first=$got
  awk -v g="$got" -v f="$first" 'BEGIN { exit !(g == f) }' || fail "$1: swept area $got differs from the first consumer's $first"
  echo "$1: $got (committed $want)"
}
cd "$tmp/work"
export LD_LIBRARY_PATH=$libdir

echo "== 1. pkg-config"
export PKG_CONFIG_PATH=$libdir/pkgconfig
cc -std=c11 -Wall -Werror "$src/tests/install/consumer.c" $(pkg-config --cflags --libs morpho) -o consumer-pc
check pkg-config "$(./consumer-pc fig3-config4.json)"

echo "== 2. find_package(morpho), from C++"
cmake -S "$src/tests/install/cmake" -B cmake-build -DCMAKE_PREFIX_PATH="$prefix" >cmake.log 2>&1 || { cat cmake.log; fail "consumer configure"; }
cmake --build cmake-build >>cmake.log 2>&1 || { cat cmake.log; fail "consumer build"; }
check find_package "$(./cmake-build/consumer fig3-config4.json)"

echo "== 3. the installed Python package"
pydir=$(dirname "$(find "$prefix" -path '*/morpho/__init__.py' | head -1)")
py=/usr/bin/python3
[ -x "$py" ] || py=python3
check python "$(PYTHONPATH=$(dirname "$pydir") "$py" -c 'import morpho; r = morpho.simulate("fig3-config4.json"); print("swept area %.12g" % r.metrics["swept_area_m2"])')"

echo "== 4. the installed tool"
"$prefix/bin/morpho" simulate fig3-config4.json --out out --quiet
check tool "$(sed -n 's/.*"swept_area_m2": *\([0-9.eE+-]*\).*/swept area \1/p' out/summary.json | head -1)"
echo "ok"
