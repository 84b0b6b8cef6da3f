/* felds — helpers the library's modules share; not part of the public API (hidden, and not
 * installed). */
#ifndef FELDS_INTERNAL_H
#define FELDS_INTERNAL_H

#include <stddef.h>

/* FNV-1a, for signatures of what a result depends on: start from FELDS_FNV1A_START. */
#define FELDS_FNV1A_START 1469598103934665603ULL
unsigned long long felds_fnv1a(unsigned long long h, const void *data, size_t n);

/* Seconds on the monotonic clock, for timings and batch sizes. */
double felds_seconds_now(void);

#endif
