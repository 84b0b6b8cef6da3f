/* felds fuzzing — the input as a file, for the readers that take a path. */
#define _POSIX_C_SOURCE 200809L
#include "fuzz.h"

#include <stdio.h>
#include <stdlib.h>
#include <unistd.h>

static char path[128];

static void remove_input(void)
{
    unlink(path);
}

const char *fuzz_input_file(const uint8_t *data, size_t size, const char *suffix)
{
    /* in memory where there is a tmpfs: the readers open the file several times an input */
    const char *dir = access("/dev/shm", W_OK) == 0 ? "/dev/shm" : "/tmp";
    if (!path[0])
        atexit(remove_input);
    snprintf(path, sizeof path, "%s/felds-fuzz-%ld%s", dir, (long)getpid(), suffix);
    FILE *f = fopen(path, "wb");
    if (!f)
        return NULL;
    int ok = fwrite(data, 1, size, f) == size;
    ok &= fclose(f) == 0;
    return ok ? path : NULL;
}
