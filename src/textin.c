/* felds — reading numbers and CSV headers from text files, for the readers of tables and
 * series. */
#define _POSIX_C_SOURCE 200809L
#include "felds/units.h"
#include "internal.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

FILE *felds_open_input(const char *path, struct felds_error *err)
{
    FILE *f = fopen(path, "r");
    struct stat sb;
    if (!f) {
        felds_error_set(err, FELDS_ERR_NOFILE, "cannot open: %s", strerror(errno));
        felds_error_locate(err, path, 0, NULL);
        return NULL;
    }
    if (fstat(fileno(f), &sb) == 0 && S_ISDIR(sb.st_mode)) { /* fopen takes a folder */
        fclose(f);
        felds_error_set(err, FELDS_ERR_INVALID, "is a folder, not a file");
        felds_error_locate(err, path, 0, NULL);
        return NULL;
    }
    /* a UTF-8 byte-order mark, as spreadsheet programs write it, is not part of the text */
    unsigned char bom[3];
    if (S_ISREG(sb.st_mode) &&
        !(fread(bom, 1, 3, f) == 3 && bom[0] == 0xEF && bom[1] == 0xBB && bom[2] == 0xBF))
        rewind(f);
    return f;
}

/* Reads the rest of f from line lineno + 1 on; closes f. */
/* felds_read_numbers, where decimal_comma takes "1,5" for 1.5 (a file whose columns a tab
 * or a semicolon parts, as a spreadsheet set to a decimal comma writes it). */
static int read_numbers(FILE *f, const char *path, int lineno, int decimal_comma,
                        struct felds_numbers *m, struct felds_error *err)
{
    memset(m, 0, sizeof *m);
    static _Thread_local char line[1 << 16];
    int st = FELDS_OK;
    while (st == FELDS_OK && fgets(line, sizeof line, f)) {
        lineno++;
        int count = 0;
        char *p = line;
        for (char *c = line; decimal_comma && *c; c++)
            if (*c == ',')
                *c = '.';
        for (;;) {
            while (*p == ' ' || *p == '\t' || *p == ',' || *p == ';' || *p == '\r' || *p == '\n')
                p++;
            if (!*p || *p == '#' || *p == '%')
                break;
            char *end;
            double v = strtod(p, &end);
            if (end == p || !isfinite(v)) {
                felds_error_set(err, FELDS_ERR_SYNTAX, "not a finite number: '%.20s'", p);
                felds_error_locate(err, path, lineno, NULL);
                st = FELDS_ERR_SYNTAX;
                break;
            }
            if (m->n == m->cap) {
                double *nv = realloc(m->v, sizeof *nv * (m->cap = 2 * m->cap + 1024));
                if (!nv) {
                    st = felds_error_set(err, FELDS_ERR_NOMEM, "out of memory");
                    break;
                }
                m->v = nv;
            }
            m->v[m->n++] = v;
            count++;
            p = end;
        }
        if (count == 0 || st != FELDS_OK)
            continue;
        if (m->rows == 0)
            m->cols = count;
        else if (count != m->cols) {
            felds_error_set(err, FELDS_ERR_SYNTAX, "row has %d numbers, the first row %d", count,
                            m->cols);
            felds_error_locate(err, path, lineno, NULL);
            st = FELDS_ERR_SYNTAX;
        }
        m->rows++;
    }
    fclose(f);
    if (st == FELDS_OK && m->rows < 2) {
        felds_error_set(err, FELDS_ERR_SYNTAX, "a table needs at least 2 rows");
        felds_error_locate(err, path, 0, NULL);
        st = FELDS_ERR_SYNTAX;
    }
    if (st != FELDS_OK)
        free(m->v), m->v = NULL;
    return st;
}

int felds_read_numbers(FILE *f, const char *path, int lineno, struct felds_numbers *m,
                       struct felds_error *err)
{
    return read_numbers(f, path, lineno, 0, m, err);
}

int felds_fail_file(struct felds_error *err, const char *path, int status, const char *msg)
{
    felds_error_set(err, status, "%s", msg);
    felds_error_locate(err, path, 0, NULL);
    return status;
}

/* A header name's unit scale for "x_mm" etc.; 0 if the unit is not of the dimension. */
static double column_unit(const char *name, const char *prefix, const char *si)
{
    size_t n = strlen(prefix);
    if (strncmp(name, prefix, n) != 0)
        return 0;
    struct felds_unit u, want;
    if (felds_unit_parse(name + n, &u, NULL) != FELDS_OK || felds_unit_parse(si, &want, NULL))
        return 0;
    return felds_unit_same_dimension(&u, &want) ? u.scale : 0;
}

/* Finds n columns named prefix[k] + a unit of si[k]'s kind in a CSV header (modified); col[k]
 * their indices and scale[k] their units; returns the first k not found, or -1. */
int felds_header_columns(char *header, int n, const char *const *prefix,
                          const char *const *si, int *col, double *scale)
{
    for (int k = 0; k < n; k++)
        col[k] = -1;
    int ncols = 0;
    for (char *save = NULL, *name = strtok_r(header, ",", &save); name;
         name = strtok_r(NULL, ",", &save), ncols++)
        for (int k = 0; k < n; k++)
            if (col[k] < 0 && (scale[k] = column_unit(name, prefix[k], si[k])) > 0)
                col[k] = ncols;
    for (int k = 0; k < n; k++)
        if (col[k] < 0)
            return k;
    return -1;
}

/* The header's delimiter: a tab, else a semicolon, else a comma (as a spreadsheet writes). */
static const char *header_delimiter(const char *header)
{
    return strchr(header, '\t') ? "\t" : strchr(header, ';') ? ";" : ",";
}

/* 1 when the header's column hdr is the one asked for as want ("x_m": x with any length
 * unit, *scale its factor to metres; "u_px", "frame": that name exactly). */
static int column_is(const char *hdr, const char *want, double *scale)
{
    *scale = 1;
    const char *us = strrchr(want, '_');
    if (!us || strcmp(us + 1, "px") == 0)
        return strcmp(hdr, want) == 0;
    char prefix[64];
    snprintf(prefix, sizeof prefix, "%.*s", (int)(us + 1 - want), want);
    return (*scale = column_unit(hdr, prefix, us + 1)) > 0;
}

int felds_read_named_columns(const char *path, int n, const char *const *names, int *col,
                             struct felds_numbers *m, struct felds_error *err)
{
    FILE *f = felds_open_input(path, err);
    if (!f)
        return FELDS_ERR_NOFILE;
    static _Thread_local char header[1 << 14];
    if (!fgets(header, sizeof header, f)) {
        fclose(f);
        return felds_fail_file(err, path, FELDS_ERR_SYNTAX, "empty: a header line is expected");
    }
    header[strcspn(header, "\r\n")] = '\0';
    double scale[64];
    for (int k = 0; k < n; k++)
        col[k] = -1, scale[k] = 1;
    int ncols = 0;
    const char *delim = header_delimiter(header);
    for (char *save = NULL, *name = strtok_r(header, delim, &save); name;
         name = strtok_r(NULL, delim, &save), ncols++) {
        while (*name == ' ')
            name++;
        size_t end = strlen(name);
        while (end > 0 && name[end - 1] == ' ')
            name[--end] = '\0';
        for (int k = 0; k < n && k < 64; k++) {
            char want[64];
            snprintf(want, sizeof want, "%.*s", (int)strcspn(names[k], "?"), names[k]);
            double sc;
            if (col[k] < 0 && column_is(name, want, &sc))
                col[k] = ncols, scale[k] = sc;
        }
    }
    for (int k = 0; k < n; k++)
        if (col[k] < 0 && !strchr(names[k], '?')) {
            fclose(f);
            felds_error_set(err, FELDS_ERR_MISSING, "no column '%s' in the header", names[k]);
            felds_error_locate(err, path, 1, NULL);
            return FELDS_ERR_MISSING;
        }
    /* parted by tabs or semicolons, a comma within a number is its decimal one */
    int st = read_numbers(f, path, 1, delim[0] != ',', m, err);
    if (st == FELDS_OK && m->cols != ncols) {
        free(m->v), m->v = NULL;
        return felds_fail_file(err, path, FELDS_ERR_SYNTAX,
                               "the rows' numbers do not match the header's columns");
    }
    for (int k = 0; st == FELDS_OK && k < n; k++) /* into SI: x_mm read as metres */
        for (int r = 0; col[k] >= 0 && scale[k] != 1 && r < m->rows; r++)
            m->v[(size_t)r * m->cols + col[k]] *= scale[k];
    return st;
}
