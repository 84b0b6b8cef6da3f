/* felds fuzzing — what every target shares: libFuzzer's entry point, and the input as a
 * file for the readers that take a path. Targets are built by scripts/fuzz.sh (clang,
 * libFuzzer) and, in every build, replayed over their corpora by fuzz/replay.c (ctest). */
#ifndef FELDS_FUZZ_H
#define FELDS_FUZZ_H

#include <stddef.h>
#include <stdint.h>

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

/* The input written to a file of this process's own (overwritten each time); its path, or
 * NULL when it cannot be written. */
const char *fuzz_input_file(const uint8_t *data, size_t size, const char *suffix);

#endif
