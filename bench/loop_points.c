/* felds benchmark — the job Magpylib's users write in Python (np.loadtxt, getB of a loop,
 * np.savetxt with its default "%.18e"), as a C program on libfelds: the yardstick for
 * `felds field --points`, which does the same and writes H and the points too.
 * Usage: loop_points POINTS.csv OUT.csv   (a header line, then x,y,z in m; loop radius 30 mm,
 * 1 A). Prints the seconds from start to the closed output. */
#define _POSIX_C_SOURCE 200809L
#include "felds/field.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

static double now(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

int main(int argc, char **argv)
{
    if (argc != 3) {
        fprintf(stderr, "usage: loop_points POINTS.csv OUT.csv\n");
        return 2;
    }
    double t0 = now();
    FILE *in = fopen(argv[1], "r");
    if (!in) {
        perror(argv[1]);
        return 1;
    }
    size_t n = 0, cap = 1024;
    double(*p)[3] = malloc(cap * sizeof *p);
    char line[256];
    if (!p || !fgets(line, sizeof line, in)) /* the header */
        return 1;
    while (fgets(line, sizeof line, in)) {
        if (n == cap && !(p = realloc(p, (cap *= 2) * sizeof *p)))
            return 1;
        char *s = line;
        for (int k = 0; k < 3; k++)
            p[n][k] = strtod(s, &s), s += *s == ',';
        n++;
    }
    fclose(in);
    struct felds_source loop;
    felds_source_loop(&loop, 0.03, 1.0);
    FILE *out = fopen(argv[2], "w");
    if (!out) {
        perror(argv[2]);
        return 1;
    }
    for (size_t i = 0; i < n; i++) {
        double b[3];
        felds_field(&loop, 1, p[i], b);
        fprintf(out, "%.18e,%.18e,%.18e\n", b[0], b[1], b[2]);
    }
    if (fclose(out) != 0)
        return 1;
    free(p);
    printf("%.3f\n", now() - t0);
    return 0;
}
