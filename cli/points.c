/* felds CLI — points in bulk. */
#define _POSIX_C_SOURCE 200809L
#include "points.h"
#include "cli.h"
#include "felds/format.h"

#include <ctype.h>
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

enum { MAX_COLUMNS = 64 };

static int bad_line(const char *path, long line, const char *msg, const char *what)
{
    fprintf(stderr, "felds: error: %s:%ld: %s%s%s\n", path, line, msg, what ? " " : "",
            what ? what : "");
    return 2;
}

/* Splits line (modified) at commas, tabs and spaces into at most MAX_COLUMNS fields. */
static int split(char *line, char **fields)
{
    int n = 0;
    for (char *p = line; *p && n < MAX_COLUMNS;) {
        while (*p == ' ' || *p == '\t')
            p++;
        if (!*p || *p == '\n' || *p == '\r')
            break;
        fields[n++] = p;
        p += strcspn(p, ", \t\r\n");
        while (*p == ' ' || *p == '\t')
            *p++ = '\0';
        if (*p == ',')
            *p++ = '\0';
        else if (*p == '\r' || *p == '\n')
            *p = '\0';
    }
    return n;
}

/* The header: which field holds x, y, z, and each one's unit in metres. */
static int read_header(const char *path, char **fields, int n, int col[3], double scale[3])
{
    static const char names[3] = {'x', 'y', 'z'};
    for (int k = 0; k < 3; k++) {
        col[k] = -1;
        for (int i = 0; i < n; i++) {
            const char *f = fields[i];
            if (tolower((unsigned char)f[0]) != names[k] || f[1] != '_')
                continue;
            struct felds_unit u, metre;
            felds_unit_parse("m", &metre, NULL);
            if (felds_unit_parse(f + 2, &u, NULL) != FELDS_OK ||
                !felds_unit_same_dimension(&u, &metre))
                return bad_line(path, 1, "the header's column is not a length:", f);
            if (col[k] >= 0)
                return bad_line(path, 1, "the header names a column twice:", f);
            col[k] = i, scale[k] = u.scale;
        }
        if (col[k] < 0)
            return bad_line(path, 1,
                            "the header needs columns x, y and z with their units (x_m, y_m, "
                            "z_m)",
                            NULL);
    }
    return 0;
}

static int is_number(const char *text, double *v)
{
    char *end;
    errno = 0;
    *v = felds_parse_double(text, &end);
    return end != text && *end == '\0' && errno != ERANGE && isfinite(*v);
}

int cli_read_points(const char *path, double (**at)[3], int *n)
{
    FILE *f = strcmp(path, "-") == 0 ? stdin : fopen(path, "r");
    if (!f) {
        fprintf(stderr, "felds: error: %s: cannot open: %s\n", path, strerror(errno));
        return 2;
    }
    char *line = NULL, *fields[MAX_COLUMNS];
    size_t cap = 0, have = (size_t)*n;
    int col[3] = {0, 1, 2}, code = 0;
    double scale[3] = {1, 1, 1};
    long lineno = 0;
    while (code == 0 && getline(&line, &cap, f) >= 0) {
        lineno++;
        int nf = split(line, fields);
        if (nf == 0)
            continue; /* a blank line */
        double v[3];
        if (lineno == 1 && !is_number(fields[0], &v[0])) {
            code = read_header(path, fields, nf, col, scale);
            continue;
        }
        for (int k = 0; k < 3 && code == 0; k++) {
            if (col[k] >= nf) {
                char where[48];
                snprintf(where, sizeof where, "(column %d)", col[k] + 1);
                code = bad_line(path, lineno, "a missing value", where);
            } else if (!is_number(fields[col[k]], &v[k]))
                code = bad_line(path, lineno, "not a finite number:", fields[col[k]]);
            v[k] *= scale[k];
        }
        if (code != 0)
            break;
        if ((size_t)*n == have) {
            have = have ? 2 * have : 1024;
            double(*grown)[3] = have <= (size_t)1 << 28 ? realloc(*at, sizeof **at * have) : NULL;
            if (!grown) {
                code = 1;
                fprintf(stderr, "felds: error: %s: out of memory for the points\n", path);
                break;
            }
            *at = grown;
        }
        memcpy((*at)[(*n)++], v, sizeof v);
    }
    if (code == 0 && ferror(f))
        code = bad_line(path, lineno, "cannot be read further", NULL);
    free(line);
    if (f != stdin)
        fclose(f);
    if (code == 0 && *n == 0) {
        fprintf(stderr, "felds: error: %s: no points in it\n", path);
        code = 2;
    }
    return code;
}

int cli_write_points(const char *path, const char *const *cols, int ncols, const double (*at)[3],
                     const double *values, int n)
{
    struct felds_outfile of;
    struct felds_error err;
    felds_error_clear(&err);
    if (felds_outfile_open(&of, path, &err) != FELDS_OK)
        return cli_report(&err);
    fputs("x_m,y_m,z_m", of.fp);
    for (int c = 0; c < ncols; c++)
        fprintf(of.fp, ",%s", cols[c]);
    fputc('\n', of.fp);
    /* each number the shortest text that reads back exactly; the rows of a block made on
     * every thread, each in its own slot, then written in order */
    enum { BLOCK = 4096 };
    const size_t slot = (size_t)(3 + ncols) * FELDS_FORMAT_MAX + 1;
    char *rows = malloc(BLOCK * slot);
    int *length = malloc(BLOCK * sizeof *length);
    if (!rows || !length) {
        free(rows), free(length);
        felds_outfile_abort(&of);
        fprintf(stderr, "felds: error: out of memory for %s\n", path);
        return 1;
    }
    for (int first = 0; first < n; first += BLOCK) {
        int count = n - first < BLOCK ? n - first : BLOCK;
#pragma omp parallel for schedule(static)
        for (int r = 0; r < count; r++) {
            int i = first + r;
            char *o = rows + (size_t)r * slot;
            for (int c = 0; c < 3 + ncols; c++) {
                o += felds_format_double(c < 3 ? at[i][c] : values[(size_t)i * ncols + c - 3], o);
                *o++ = c < 2 + ncols ? ',' : '\n';
            }
            length[r] = (int)(o - (rows + (size_t)r * slot));
        }
        for (int r = 0; r < count; r++)
            fwrite(rows + (size_t)r * slot, 1, (size_t)length[r], of.fp);
    }
    free(rows), free(length);
    return felds_outfile_commit(&of, &err) == FELDS_OK ? 0 : cli_report(&err);
}
