/* felds fuzzing — the Monte Carlo checkpoint: the input as the records after a valid header
 * (the signature of a fixed four-run study, made on the first call), then the study resumed
 * from it. Its flights end after a millisecond, so inputs that leave runs to fly stay cheap. */
#define _POSIX_C_SOURCE 200809L
#include "fuzz.h"
#include "felds/config.h"
#include "felds/study.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

static struct felds_config cfg;
static struct felds_study study;
static char header[128], path[128];
static const struct felds_study_processes one = {0, 1, NULL, NULL, NULL};

static void remove_checkpoint(void)
{
    unlink(path);
}

/* The study and its header: a fresh checkpoint's first line. */
static int set_up(void)
{
    struct felds_error err;
    felds_error_clear(&err);
    if (felds_config_default(&cfg, &err) || felds_config_set(&cfg, "magnet.model=coil", &err) ||
        felds_config_set(&cfg, "environment.duration=1 ms", &err) ||
        felds_config_finish(&cfg, &err) ||
        felds_study_axis_parse("gun.speed=uniform:0.2:0.3", 1, &study.axes[0], &err))
        return -1;
    study.naxes = 1, study.runs = 4, study.seed = 1, study.rtol = 1e-6, study.threads = 1;
    snprintf(path, sizeof path, "/tmp/felds-fuzz-checkpoint-%ld", (long)getpid());
    atexit(remove_checkpoint);
    unlink(path);
    struct felds_study_tally t;
    if (felds_study_run(&cfg, &study, 1, path, &one, NULL, &t, &err) != FELDS_OK)
        return -1;
    FILE *f = fopen(path, "r");
    int ok = f && fgets(header, sizeof header, f);
    if (f)
        fclose(f);
    return ok ? 0 : -1;
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    static int ready = -2;
    if (ready == -2)
        ready = set_up();
    if (ready != 0)
        return 0;
    FILE *f = fopen(path, "wb");
    if (!f)
        return 0;
    fputs(header, f);
    fwrite(data, 1, size, f);
    fclose(f);
    struct felds_study_tally t;
    struct felds_error err;
    felds_error_clear(&err);
    felds_study_run(&cfg, &study, 1, path, &one, NULL, &t, &err);
    return 0;
}
