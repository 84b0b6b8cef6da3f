#!/usr/bin/env bash
# Builds felds with warnings as errors and runs the whole test suite, then again under
# AddressSanitizer and UndefinedBehaviorSanitizer, then builds it without its optional parts
# (FEM, figures, MPI, media) and runs what remains; between, felds demo --quick runs under
# valgrind.
# Exits non-zero on any failure.
# Run scripts/setup.sh first (the README's second command does).
set -euo pipefail
cd "$(dirname "$0")/.."
jobs=$(nproc)

cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DFELDS_WERROR=ON >/dev/null
cmake --build build
ctest --test-dir build --output-on-failure -j "$jobs"

# felds demo's design stages under valgrind memcheck (the recording's, which would take an
# hour there, run under the sanitizers in tests/cli/report.sh): no error and no definite
# leak of felds's own (tests/valgrind.supp holds the loader's and fontconfig's); the FEM's
# solutions come from the cache, which a first plain run fills
demo_out=$(mktemp -d)
XDG_CACHE_HOME="$PWD/build/test-cache" build/felds demo --quick --out "$demo_out" >/dev/null
XDG_CACHE_HOME="$PWD/build/test-cache" valgrind -q --error-exitcode=99 --leak-check=full \
  --errors-for-leak-kinds=definite --show-leak-kinds=definite \
  --suppressions="$PWD/tests/valgrind.supp" build/felds demo --quick --out "$demo_out" >/dev/null
rm -rf "$demo_out"
echo "felds demo --quick under valgrind: no error, no definite leak"

cmake -S . -B build-sanitize -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DFELDS_WERROR=ON \
      -DFELDS_SANITIZE=ON -DFELDS_MPI=OFF >/dev/null
cmake --build build-sanitize
ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=halt_on_error=1:print_stacktrace=1 \
  LSAN_OPTIONS=suppressions="$PWD/tests/lsan.supp":print_suppressions=0 \
  ctest --test-dir build-sanitize --output-on-failure -j "$jobs"

cmake -S . -B build-minimal -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DFELDS_WERROR=ON \
      -DFELDS_FEM=OFF -DFELDS_PLOT=OFF -DFELDS_MPI=OFF -DFELDS_MEDIA=OFF >/dev/null
cmake --build build-minimal
ctest --test-dir build-minimal --output-on-failure -j "$jobs"
