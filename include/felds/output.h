/* felds — output files that appear whole or not at all, and CSV tables.
 *
 * Every file felds writes goes to a temporary name beside its destination and is renamed
 * into place once complete, so that a crash or an interruption never leaves a partial file.
 * A destination that is a symbolic link is written through it: the link stays and its
 * target (made if the link dangles) gets the new file. A destination that exists but is not
 * a regular file (/dev/null, a terminal, a pipe) is never replaced: the content is gathered
 * in a temporary file in $TMPDIR (else /tmp) and copied into it on commit.
 * struct felds_outfile and struct felds_csv are caller-owned; after open, exactly one of
 * commit or abort must be called, which closes everything they hold.
 */
#ifndef FELDS_OUTPUT_H
#define FELDS_OUTPUT_H

#include "felds/export.h"

#include <stdio.h>

#include "felds/status.h"

FELDS_BEGIN_DECLS

#define FELDS_PATH_MAX 4096

struct felds_outfile {
    char path[FELDS_PATH_MAX]; /* destination */
    char temp[FELDS_PATH_MAX]; /* where the content is written until commit */
    FILE *fp;                  /* open on temp after felds_outfile_open; may be closed early
                                  (set to NULL) by a writer that reopens temp by name */
    int special;               /* 1: path is a device, pipe or socket, written on commit */
};

/* Creates the temporary file beside path (through its links) and opens it for writing in
 * of->fp. FELDS_ERR_INVALID for a directory or a path too long; FELDS_ERR_IO when the file
 * cannot be made. */
int felds_outfile_open(struct felds_outfile *of, const char *path, struct felds_error *err);

/* Flushes and closes the file (if still open) and renames it to its destination. On failure
 * the temporary file is removed. */
int felds_outfile_commit(struct felds_outfile *of, struct felds_error *err);

/* Closes and removes the temporary file; the destination is untouched. */
void felds_outfile_abort(struct felds_outfile *of);

/* Removes every temporary file felds has open for writing (the outputs then fail to commit).
 * Async-signal-safe: for a handler of SIGINT or SIGTERM, before the process ends. */
void felds_output_remove_temporaries(void);

/* Creates directory path and its missing parents (an existing directory is fine). */
int felds_output_mkdir(const char *path, struct felds_error *err);

/* Joins dir and name into buf of size n ("dir/name"); FELDS_ERR_INVALID if it does not fit. */
int felds_output_join(char *buf, size_t n, const char *dir, const char *name,
                      struct felds_error *err);

struct felds_csv {
    struct felds_outfile file;
    int ncols;
};

/* Starts a CSV table with a header row of ncols column names, each carrying its unit as a
 * suffix by convention ("t_s", "z_m", "bz_T"). */
int felds_csv_open(struct felds_csv *csv, const char *path, const char *const *columns, int ncols,
                   struct felds_error *err);

/* Appends one row of ncols values (%.12g; NaN is written as an empty field). */
int felds_csv_row(struct felds_csv *csv, const double *values);

/* Commit or abort, as for felds_outfile. */
int felds_csv_commit(struct felds_csv *csv, struct felds_error *err);
void felds_csv_abort(struct felds_csv *csv);

/* Writes a whole table: nrows rows of ncols values, row-major in data. */
int felds_csv_write(const char *path, const char *const *columns, int ncols, int nrows,
                    const double *data, struct felds_error *err);

FELDS_END_DECLS

#endif
