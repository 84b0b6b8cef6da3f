/* felds — helpers the library's modules share; not part of the public API (hidden, and not
 * installed). */
#ifndef FELDS_INTERNAL_H
#define FELDS_INTERNAL_H

#include <stddef.h>

/* FNV-1a, for signatures of what a result depends on: start from FELDS_FNV1A_START. */
#define FELDS_FNV1A_START 1469598103934665603ULL
unsigned long long felds_fnv1a(unsigned long long h, const void *data, size_t n);

/* Vectors of three. */
static inline double felds_dot3(const double a[3], const double b[3])
{
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}

static inline void felds_cross3(const double a[3], const double b[3], double out[3])
{
    out[0] = a[1] * b[2] - a[2] * b[1];
    out[1] = a[2] * b[0] - a[0] * b[2];
    out[2] = a[0] * b[1] - a[1] * b[0];
}

/* Seconds on the monotonic clock, for timings and batch sizes. */
double felds_seconds_now(void);

/* ---- entries of the on-disk cache (cache.c) ---- */

#include <stdio.h>

/* An entry begins with its kind's 8-character tag, 1.0 (the byte order and the format of
 * doubles), the key's length and the key; the kind's own header and arrays follow. 1 when
 * written; 1 when f's entry is of this tag and key (f then at what follows). */
int felds_cache_entry_write_key(FILE *f, const char tag[8], const char *key);
int felds_cache_entry_has_key(FILE *f, const char tag[8], const char *key);

/* n elements of size bytes read from f into a malloc'd array (the caller's), or NULL. */
void *felds_cache_entry_read(FILE *f, size_t size, size_t n);

/* ---- text input (textin.c) ---- */

struct felds_error;

/* Every number of a text file in a growing array, with the row lengths. */
struct felds_numbers {
    double *v;
    size_t n, cap;
    int rows, cols; /* cols: of the first row */
};

/* fopen for reading, past a UTF-8 byte-order mark; NULL with err naming the file (a folder
 * is refused as FELDS_ERR_INVALID). */
FILE *felds_open_input(const char *path, struct felds_error *err);

/* Reads the rest of f from line lineno + 1 on (numbers separated by spaces, tabs, commas or
 * semicolons; # and % start comments); at least 2 rows of equal length; closes f. m->v is
 * malloc'd and the caller's on success. */
int felds_read_numbers(FILE *f, const char *path, int lineno, struct felds_numbers *m,
                       struct felds_error *err);

/* Sets err to status with msg at file path; returns status. */
int felds_fail_file(struct felds_error *err, const char *path, int status, const char *msg);

/* Finds n columns named prefix[k] + a unit of si[k]'s kind in a CSV header (modified); col[k]
 * their indices and scale[k] their units; returns the first k not found, or -1. */
int felds_header_columns(char *header, int n, const char *const *prefix, const char *const *si,
                         int *col, double *scale);

/* A table with a header line, its delimiter a tab, a semicolon or a comma: the n columns
 * names[k] (col[k] their indices, the first missing one an error naming it; a name ending in
 * '?' is optional, col -1 when missing) and every row's numbers in m (as felds_read_numbers;
 * the rows as long as the header). A name "x_m" takes x in any unit of its kind ("x_mm"),
 * its numbers converted to SI; "u_px" and names without a unit are taken as written. At most
 * 64 names. */
int felds_read_named_columns(const char *path, int n, const char *const *names, int *col,
                             struct felds_numbers *m, struct felds_error *err);

#endif
