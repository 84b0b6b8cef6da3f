/* felds CLI — a progress bar with ETA on stderr, shown only when stderr is a terminal, the
 * work has run for over a second, and --quiet was not given. */
#ifndef FELDS_CLI_PROGRESS_H
#define FELDS_CLI_PROGRESS_H

struct progress {
    int enabled, shown;
    double start, last;
    const char *label;
};

void progress_start(struct progress *p, const char *label, int quiet);
/* fraction in [0, 1]. */
void progress_update(struct progress *p, double fraction);
void progress_finish(struct progress *p);

#endif
