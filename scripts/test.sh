#!/usr/bin/env bash
# Builds felds with warnings as errors and runs the whole test suite, then again under
# AddressSanitizer and UndefinedBehaviorSanitizer, then builds it without its optional parts
# (FEM, figures, MPI) and runs what remains. Exits non-zero on any failure.
# Run scripts/setup.sh first (the README's second command does).
set -euo pipefail
cd "$(dirname "$0")/.."
jobs=$(nproc)

cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DFELDS_WERROR=ON >/dev/null
cmake --build build
ctest --test-dir build --output-on-failure -j "$jobs"

cmake -S . -B build-sanitize -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DFELDS_WERROR=ON \
      -DFELDS_SANITIZE=ON -DFELDS_MPI=OFF >/dev/null
cmake --build build-sanitize
ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=halt_on_error=1:print_stacktrace=1 \
  LSAN_OPTIONS=suppressions="$PWD/tests/lsan.supp":print_suppressions=0 \
  ctest --test-dir build-sanitize --output-on-failure -j "$jobs"

cmake -S . -B build-minimal -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DFELDS_WERROR=ON \
      -DFELDS_FEM=OFF -DFELDS_PLOT=OFF -DFELDS_MPI=OFF >/dev/null
cmake --build build-minimal
ctest --test-dir build-minimal --output-on-failure -j "$jobs"
