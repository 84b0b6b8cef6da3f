/* felds CLI — progress bar. */
#define _POSIX_C_SOURCE 200809L
#include "progress.h"

#include <stdio.h>
#include <time.h>
#include <unistd.h>

static double now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

void progress_start(struct progress *p, const char *label, int quiet)
{
    p->enabled = !quiet && isatty(STDERR_FILENO);
    p->shown = 0;
    p->start = p->last = now();
    p->label = label;
}

void progress_update(struct progress *p, double fraction)
{
    if (!p->enabled)
        return;
    double t = now();
    if (t - p->start < 1.0 || t - p->last < 0.1)
        return;
    p->last = t;
    p->shown = 1;
    if (fraction < 0)
        fraction = 0;
    if (fraction > 1)
        fraction = 1;
    int width = 30, filled = (int)(fraction * width + 0.5);
    double eta = fraction > 0 ? (t - p->start) * (1 - fraction) / fraction : 0;
    fprintf(stderr, "\r%s [%.*s%*s] %3.0f%%  ETA %.0f s ", p->label, filled,
            "##############################", width - filled, "", 100 * fraction, eta);
    fflush(stderr);
}

void progress_finish(struct progress *p)
{
    if (p->enabled && p->shown)
        fprintf(stderr, "\r%*s\r", 70, "");
}
