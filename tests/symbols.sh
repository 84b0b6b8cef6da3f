#!/usr/bin/env bash
# Every symbol libfelds exports must start with felds_ (or be the toolchain's own _*).
set -u
lib=$1
bad=$(nm -D --defined-only "$lib" | awk 'NF >= 3 {print $3}' | grep -v -E '^(felds_|FELDS_|_)' || true)
count=$(nm -D --defined-only "$lib" | awk 'NF >= 3 && $3 ~ /^felds_/' | wc -l)
if [ -n "$bad" ]; then
  echo "exported without the felds_ prefix:"; echo "$bad"
  echo "0 passed, 1 failed"
  exit 1
fi
if [ "$count" -lt 10 ]; then
  echo "only $count felds_ symbols exported: is this the library?"; echo "0 passed, 1 failed"; exit 1
fi
echo "$count exported symbols, all prefixed felds_"
