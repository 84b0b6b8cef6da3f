/* felds — load-cell recordings: the capsule's LabVIEW measurement files and the delimited text
 * files of similar rigs, written and read (docs/sensors.md).
 *
 * A recording is n samples of one to FELDS_LOADCELL_MAX_CHANNELS channels at times t. Written
 * as LabVIEW's measurement format (.lvm: a file header, a segment header, then tab-separated
 * rows of time and channels), with a decimal point or, as an Italian-locale LabVIEW writes,
 * a decimal comma. Read from that format or from any text table: header lines, then rows
 * separated by tabs, commas, semicolons or spaces, with a decimal point or comma (detected),
 * a time column or a given rate.
 */
#ifndef FELDS_LOADCELL_H
#define FELDS_LOADCELL_H

#include "felds/export.h"

#include "felds/status.h"

FELDS_BEGIN_DECLS

#define FELDS_LOADCELL_MAX_CHANNELS 16
#define FELDS_LOADCELL_NAME_MAX 48

struct felds_loadcell_recording {
    int channels;
    long n;
    double *t; /* n times (s), strictly increasing */
    double *v; /* n x channels values, row-major */
    char name[FELDS_LOADCELL_MAX_CHANNELS][FELDS_LOADCELL_NAME_MAX]; /* as the header says */
    char unit[FELDS_LOADCELL_MAX_CHANNELS][16]; /* "V", "N", "kg", or "" when not said */
};

/* Frees what a recording holds (t and v) and empties it. */
void felds_loadcell_recording_free(struct felds_loadcell_recording *rec);

/* Writes rec as a LabVIEW measurement file: one X column (the time), the channels named
 * name[k] (with their unit in parentheses), values to 7 significant digits. decimal_comma:
 * 1 writes "0,0123" (the separator stays the tab). date_time: the header's recording time
 * ("2014/11/18 10:12:00"), or NULL. */
int felds_loadcell_write_lvm(const char *path, const struct felds_loadcell_recording *rec,
                             int decimal_comma, const char *date_time, struct felds_error *err);

struct felds_loadcell_read_options {
    int decimal_comma; /* 1: the decimal separator is a comma; 0: a point; -1: detect */
    double rate;       /* Hz: no time column, sample k at k / rate; 0: the first column is time */
};

/* Reads a recording (LabVIEW measurement file or delimited text). Errors name the file,
 * line and column: FELDS_ERR_SYNTAX for a non-numeric cell or a ragged row,
 * FELDS_ERR_INVALID for time that does not increase or a file without samples. On success
 * rec's arrays are malloc'd and the caller's (felds_loadcell_recording_free). */
int felds_loadcell_read(const char *path, const struct felds_loadcell_read_options *opt,
                        struct felds_loadcell_recording *rec, struct felds_error *err);

FELDS_END_DECLS

#endif
