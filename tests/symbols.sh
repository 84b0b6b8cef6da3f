#!/usr/bin/env bash
# libfelds exports exactly its documented API: every exported symbol starts with felds_ (or is
# the toolchain's own _*) and is declared in a public header (include/felds/*.h).
# Usage: tests/symbols.sh path/to/libfelds.so path/to/source-tree
set -u
lib=$1
src=$2
exported=$(nm -D --defined-only "$lib" | awk 'NF >= 3 {print $3}')
bad=$(printf '%s\n' "$exported" | grep -v -E '^(felds_|FELDS_|_)' || true)
count=$(printf '%s\n' "$exported" | grep -c '^felds_')
undocumented=""
for sym in $(printf '%s\n' "$exported" | grep '^felds_'); do
  grep -q -w -- "$sym" "$src"/include/felds/*.h || undocumented="$undocumented $sym"
done
if [ -n "$bad" ]; then
  echo "exported without the felds_ prefix:"; echo "$bad"
  echo "0 passed, 1 failed"
  exit 1
fi
if [ -n "$undocumented" ]; then
  echo "exported but in no public header:$undocumented"; echo "0 passed, 1 failed"; exit 1
fi
if [ "$count" -lt 10 ]; then
  echo "only $count felds_ symbols exported: is this the library?"; echo "0 passed, 1 failed"; exit 1
fi
echo "$count exported symbols, all prefixed felds_ and declared in include/felds/"
echo "1 passed, 0 failed"
