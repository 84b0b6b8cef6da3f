/* felds — helpers the library's modules share. */
#define _POSIX_C_SOURCE 200809L
#include "internal.h"

#include <time.h>

unsigned long long felds_fnv1a(unsigned long long h, const void *data, size_t n)
{
    const unsigned char *c = data;
    for (size_t i = 0; i < n; i++)
        h = (h ^ c[i]) * 1099511628211ULL;
    return h;
}

double felds_seconds_now(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return t.tv_sec + 1e-9 * t.tv_nsec;
}
