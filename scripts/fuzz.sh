#!/usr/bin/env bash
# Fuzzes felds's readers with libFuzzer: the experiment loader, the quantity and unit parsers,
# the CSV readers (force tables, B-H curves, friction series, contact measurements), the
# Monte Carlo checkpoint, the load-cell files, the tracking's files, images and the detector.
# Installs clang and its fuzzer runtime if missing, builds them in build-fuzz/ (clang,
# AddressSanitizer and UndefinedBehaviorSanitizer, the optional parts left out), and runs each
# for SECONDS (default 60), from its seed corpus in fuzz/corpus/NAME; new inputs go to
# build-fuzz/corpus/NAME, crashes to build-fuzz/crashes/. Prints each target's executions.
# Usage: scripts/fuzz.sh [SECONDS] [TARGET ...]
#   (targets: config quantity tables checkpoint loadcell tracking image detect)
set -euo pipefail
cd "$(dirname "$0")/.."
seconds=${1:-60}
shift || true
targets=("$@")
[ ${#targets[@]} -gt 0 ] || targets=(config quantity tables checkpoint loadcell tracking image detect)

missing=()
for p in clang libclang-rt-14-dev; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  sudo=""
  [ "$(id -u)" -eq 0 ] || sudo="sudo"
  $sudo apt-get update -q
  DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -q --no-install-recommends "${missing[@]}"
fi

CC=clang cmake -S . -B build-fuzz -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DFELDS_FUZZ=ON \
  -DFELDS_FEM=OFF -DFELDS_PLOT=OFF -DFELDS_MPI=OFF >/dev/null
cmake --build build-fuzz --target "${targets[@]/#/fuzz_}" >/dev/null
mkdir -p build-fuzz/crashes
status=0
for t in "${targets[@]}"; do
  mkdir -p "build-fuzz/corpus/$t"
  log="build-fuzz/fuzz-$t.log"
  # the load-cell reader's layouts are all in a file's first kilobytes; a whole drop's file
  # (90 KB) costs twenty times as much an execution for no new path
  limit=()
  [ "$t" != loadcell ] || limit=(-max_len=8192)
  if ! build-fuzz/fuzz/fuzz_"$t" "${limit[@]}" -max_total_time="$seconds" -print_final_stats=1 -timeout=10 \
         -rss_limit_mb=4096 -artifact_prefix="build-fuzz/crashes/$t-" \
         "build-fuzz/corpus/$t" "fuzz/corpus/$t" >"$log" 2>&1; then
    status=1
    echo "$t: FAILED (see $log and build-fuzz/crashes/)"
  fi
  runs=$(grep -o 'stat::number_of_executed_units: *[0-9]*' "$log" | grep -o '[0-9]*$' || echo 0)
  echo "$t: $runs executions in $seconds s"
done
exit $status
