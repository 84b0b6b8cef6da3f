#!/usr/bin/env bash
# Runs every benchmark and prints its figures (one JSON object per line, named). Speed lives
# here, never in the tests. Usage: bench/run.sh [path/to/felds]   (default build/felds)
set -euo pipefail
felds=${1:-"$(dirname "$0")/../build/felds"}
for b in field flight fem startup synth loadcell track design; do
  printf '%s ' "$b"
  "$felds" bench "$b" --json
done
printf 'flight-rtol-1e-8 '
"$felds" bench flight --rtol 1e-8 --json
printf 'flight-lateral '
"$felds" bench flight --lateral --json
# 10^5 points of a loop's field through the whole CLI process: read, compute, write the CSV
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
awk 'BEGIN { srand(1); print "x_m,y_m,z_m";
             for (i = 0; i < 100000; i++) printf "%.6f,%.6f,%.6f\n", rand() * 0.2 - 0.1, rand() * 0.2 - 0.1, rand() * 0.19 + 0.01 }' >"$tmp/points.csv"
start=$(date +%s.%N)
"$felds" field --loop 0.03 --current 1 --points "$tmp/points.csv" --out "$tmp/b.csv" >/dev/null
end=$(date +%s.%N)
# the yardstick: the same job as a C program on libfelds, written as Magpylib's users write it
# in Python (loadtxt, getB, savetxt "%.18e"), B only
yardstick=$(dirname "$felds")/bench/loop_points
c_s=null
[ -x "$yardstick" ] && c_s=$("$yardstick" "$tmp/points.csv" "$tmp/c.csv")
awk -v a="$start" -v b="$end" -v c="$c_s" 'BEGIN {
  printf "points {\"points\":100000,\"seconds\":%.3f,\"c_program_s\":%s}\n", b - a, c }'
