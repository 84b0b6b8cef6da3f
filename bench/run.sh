#!/usr/bin/env bash
# Runs every benchmark and prints its figures (one JSON object per line, named). Speed lives
# here, never in the tests. Usage: bench/run.sh [path/to/felds]   (default build/felds)
set -euo pipefail
felds=${1:-"$(dirname "$0")/../build/felds"}
for b in field flight fem; do
  printf '%s ' "$b"
  "$felds" bench "$b" --json
done
printf 'flight-rtol-1e-8 '
"$felds" bench flight --rtol 1e-8 --json
