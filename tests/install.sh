#!/usr/bin/env bash
# `cmake --install` into a scratch prefix, then build the example against the installed
# library with pkg-config alone, and run it and the installed CLI.
set -u
build=$1
src=$2
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fail() { echo "install: $*"; echo "0 passed, 1 failed"; exit 1; }

cmake --install "$build" --prefix "$tmp/prefix" >"$tmp/log" 2>&1 || { cat "$tmp/log"; fail "cmake --install"; }
pc=$(find "$tmp/prefix" -name felds.pc | head -1)
[ -n "$pc" ] || fail "no felds.pc installed"
# felds.pc records the configured prefix; point pkg-config at the scratch one.
export PKG_CONFIG_PATH=$(dirname "$pc")
flags=$(pkg-config --define-variable=prefix="$tmp/prefix" --cflags --libs felds) || fail "pkg-config"
libdir=$(dirname "$(find "$tmp/prefix" -name 'libfelds.so' | head -1)")
includedir="$tmp/prefix/include"
cc -std=c11 -Wall -Wextra -Werror "$src/examples/coil_design.c" -I"$includedir" -L"$libdir" -lfelds \
   -o "$tmp/example" || fail "the example does not build against the installed headers"
LD_LIBRARY_PATH="$libdir" "$tmp/example" | grep -q "1100 turns" || fail "the example does not run"
LD_LIBRARY_PATH="$libdir" "$tmp/prefix/bin/felds" --version | grep -q '^felds ' || fail "installed CLI"
# a figure loads the figures module from the installed felds-modules/
if LD_LIBRARY_PATH="$libdir" "$tmp/prefix/bin/felds" --version | grep -q 'figures yes'; then
  LD_LIBRARY_PATH="$libdir" "$tmp/prefix/bin/felds" coil compare --out "$tmp/cmp" >/dev/null 2>&1
  [ -s "$tmp/cmp/coil_compare_field.png" ] || fail "the installed CLI cannot draw a figure"
fi
[ -f "$tmp/prefix/include/felds/felds.h" ] || fail "headers not installed"
echo "pkg-config flags: $flags"
echo "install: 1 passed, 0 failed"
