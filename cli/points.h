/* felds CLI — points in bulk: --points FILE.csv (or - for stdin) in, a CSV of results out. */
#ifndef FELDS_CLI_POINTS_H
#define FELDS_CLI_POINTS_H

/* Appends the points of path ("-": stdin) to *at (malloc'd, *n of them; the caller frees).
 * Lines of x,y,z separated by commas (or tabs or spaces); a first line that is not numbers is
 * a header naming the columns x, y and z with a length unit each (x_m, y_mm, z_cm; any order,
 * other columns ignored); without one the numbers are metres. Returns 0, or the exit code
 * after reporting the file, line and column at fault (2), or running out of memory (1). */
int cli_read_points(const char *path, double (**at)[3], int *n);

/* Writes path whole or not at all: a header of the point's columns x_m,y_m,z_m and cols
 * (ncols names), then per point its coordinates and ncols values (row-major in values), every
 * number with the 17 digits that read back to the same double. Returns 0 or an exit code
 * after reporting. */
int cli_write_points(const char *path, const char *const *cols, int ncols, const double (*at)[3],
                     const double *values, int n);

#endif
