/* felds — measured functions of one variable. */
#define _POSIX_C_SOURCE 200809L
#include "felds/series.h"
#include "internal.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

int felds_series_read_csv(struct felds_series *s, const char *path, const char *x_name,
                          const char *x_si, const char *y_name, const char *y_si,
                          struct felds_error *err)
{
    memset(s, 0, sizeof *s);
    FILE *f = felds_open_input(path, err);
    if (!f)
        return FELDS_ERR_NOFILE;
    char header[4096], prefix[2][64];
    if (!fgets(header, sizeof header, f)) {
        fclose(f);
        return felds_fail_file(err, path, FELDS_ERR_SYNTAX, "empty file");
    }
    header[strcspn(header, "\r\n")] = '\0';
    snprintf(prefix[0], sizeof prefix[0], "%s_", x_name);
    snprintf(prefix[1], sizeof prefix[1], "%s_", y_name);
    const char *const prefixes[2] = {prefix[0], prefix[1]}, *const si[2] = {x_si, y_si};
    int col[2];
    double scale[2];
    if (felds_header_columns(header, 2, prefixes, si, col, scale) >= 0) {
        fclose(f);
        felds_error_set(err, FELDS_ERR_SYNTAX, "the header needs columns %s%s and %s%s (or "
                        "other units of the same kind)", prefix[0], x_si, prefix[1], y_si);
        felds_error_locate(err, path, 1, NULL);
        return FELDS_ERR_SYNTAX;
    }
    struct felds_numbers m;
    int st = felds_read_numbers(f, path, 1, &m, err);
    if (st != FELDS_OK)
        return st;
    if (m.cols <= (col[0] > col[1] ? col[0] : col[1]))
        st = felds_fail_file(err, path, FELDS_ERR_SYNTAX, "rows have too few columns");
    else if (!(s->x = malloc(sizeof *s->x * 2 * (size_t)m.rows)))
        st = felds_error_set(err, FELDS_ERR_NOMEM, "out of memory");
    for (int r = 0; st == FELDS_OK && r < m.rows; r++) {
        s->x[r] = m.v[(size_t)r * m.cols + col[0]] * scale[0];
        s->x[m.rows + r] = m.v[(size_t)r * m.cols + col[1]] * scale[1];
        if (r > 0 && !(s->x[r] > s->x[r - 1])) {
            st = felds_error_set(err, FELDS_ERR_SYNTAX, "row %d: %s must increase", r + 1, x_name);
            felds_error_locate(err, path, 0, NULL);
        }
    }
    free(m.v);
    if (st != FELDS_OK) {
        felds_series_free(s);
        return st;
    }
    s->y = s->x + m.rows;
    s->n = m.rows;
    return FELDS_OK;
}

double felds_series_eval(const struct felds_series *s, double x)
{
    if (x <= s->x[0])
        return s->y[0];
    if (x >= s->x[s->n - 1])
        return s->y[s->n - 1];
    int lo = 0, hi = s->n - 1; /* bisection: x[lo] <= x < x[hi] */
    while (hi - lo > 1) {
        int mid = (lo + hi) / 2;
        if (s->x[mid] <= x)
            lo = mid;
        else
            hi = mid;
    }
    double w = (x - s->x[lo]) / (s->x[hi] - s->x[lo]);
    return s->y[lo] + w * (s->y[hi] - s->y[lo]);
}

void felds_series_free(struct felds_series *s)
{
    free(s->x);
    memset(s, 0, sizeof *s);
}
