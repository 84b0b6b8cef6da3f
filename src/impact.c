#define _POSIX_C_SOURCE 200809L
/* felds — impact and contact constants. */
#include "felds/impact.h"
#include "felds/constants.h"

#include <gsl/gsl_statistics_double.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "internal.h"

int felds_contact_from_drop(double h0, double h, double dt, double mass, struct felds_contact *out,
                            struct felds_error *err)
{
    if (!(h0 > 0) || !(h > 0) || !(h < h0))
        return felds_error_set(err, FELDS_ERR_RANGE, "the bounce height must be in (0, h0)");
    if (!(dt > 0) || !(mass > 0) || !isfinite(dt) || !isfinite(mass) || !isfinite(h0))
        return felds_error_set(err, FELDS_ERR_RANGE, "the contact time and mass must be > 0");
    double l = log(h / h0), xi = fabs(l) / sqrt(4.0 * FELDS_PI * FELDS_PI + l * l);
    out->xi = xi;
    out->stiffness = FELDS_PI * FELDS_PI * mass / (dt * dt * (1.0 - xi * xi));
    out->damping = 2.0 * xi * sqrt(out->stiffness * mass);
    out->restitution = sqrt(h / h0);
    return FELDS_OK;
}

void felds_impact_inelastic(double mp, double me, double v0, double *v_both)
{
    *v_both = mp * v0 / (mp + me);
}

void felds_impact_elastic(double mp, double me, double v0, double *v_probe, double *v_magnet)
{
    *v_probe = (mp - me) * v0 / (mp + me);
    *v_magnet = 2.0 * mp * v0 / (mp + me);
}

int felds_brinell_contact(double hb, double radius, double mass, double speed,
                          struct felds_brinell *out, struct felds_error *err)
{
    if (!(hb > 0) || !(radius > 0) || !(mass > 0) || !(speed >= 0) || !isfinite(hb * radius))
        return felds_error_set(err, FELDS_ERR_RANGE,
                               "the Brinell contact needs HB, radius and mass > 0, speed >= 0");
    double pressure = hb * FELDS_G0 * 1e6; /* kgf/mm^2 to Pa */
    out->stiffness = 2.0 * FELDS_PI * radius * pressure;
    out->contact_time = FELDS_PI * sqrt(mass / out->stiffness);
    out->peak_force = speed * sqrt(out->stiffness * mass);
    return FELDS_OK;
}

/* ---- many drops from a CSV file --------------------------------------------------------------- */

enum { DROP_COLUMNS = 4, MAX_DROPS = 100000 };
static const char *const drop_columns[DROP_COLUMNS] = {"h0_m", "h_m", "contact_time_s", "mass_kg"};

static int file_error(struct felds_error *err, const char *path, int line, const char *what,
                      const char *name)
{
    felds_error_set(err, FELDS_ERR_SYNTAX, what, name);
    felds_error_locate(err, path, line, NULL);
    return FELDS_ERR_SYNTAX;
}

/* Which value each of the header's columns is (order[i] = index in drop_columns). */
static int drop_header(char *line, const char *path, int *order, struct felds_error *err)
{
    int seen[DROP_COLUMNS] = {0}, n = 0;
    line[strcspn(line, "\r\n")] = '\0';
    for (char *save = NULL, *name = strtok_r(line, ",", &save); name;
         name = strtok_r(NULL, ",", &save)) {
        name += strspn(name, " ");
        int k = 0;
        while (k < DROP_COLUMNS && strcmp(name, drop_columns[k]) != 0)
            k++;
        if (k == DROP_COLUMNS || n == DROP_COLUMNS)
            return file_error(err, path, 1,
                              "unknown column '%s' (the columns are h0_m, h_m, contact_time_s, "
                              "mass_kg)", name);
        if (seen[k]++)
            return file_error(err, path, 1, "column '%s' appears twice", name);
        order[n++] = k;
    }
    for (int k = 0; k < DROP_COLUMNS; k++)
        if (!seen[k])
            return file_error(err, path, 1, "column '%s' is missing", drop_columns[k]);
    return FELDS_OK;
}

/* One row's values in drop_columns' order; 0 for a blank line. */
static int drop_row(const char *line, const int *order, double *v)
{
    double x[DROP_COLUMNS];
    int used = 0;
    if (strspn(line, " \t\r\n") == strlen(line))
        return 0;
    if (sscanf(line, "%lf ,%lf ,%lf ,%lf%n", &x[0], &x[1], &x[2], &x[3], &used) != 4 ||
        strspn(line + used, " \t\r\n") != strlen(line + used))
        return -1;
    for (int i = 0; i < DROP_COLUMNS; i++)
        v[order[i]] = x[i];
    return 1;
}

static int read_drops(FILE *f, const char *path, double *xi, double *k, double *c, int *n,
                      struct felds_error *err)
{
    char line[1024];
    int order[DROP_COLUMNS], lineno = 1;
    if (!fgets(line, sizeof line, f))
        return file_error(err, path, 1, "%s", "empty: expected the header h0_m,h_m,contact_time_s,mass_kg");
    int st = drop_header(line, path, order, err);
    while (st == FELDS_OK && fgets(line, sizeof line, f)) {
        double v[DROP_COLUMNS];
        int got = drop_row(line, order, v);
        lineno++;
        if (got < 0)
            return file_error(err, path, lineno, "%s", "expected four numbers");
        if (got == 0)
            continue;
        if (*n == MAX_DROPS)
            return file_error(err, path, lineno, "%s", "more than 100000 drops");
        struct felds_contact ct;
        if ((st = felds_contact_from_drop(v[0], v[1], v[2], v[3], &ct, err)) != FELDS_OK) {
            felds_error_locate(err, path, lineno, NULL);
            return st;
        }
        xi[*n] = ct.xi, k[*n] = ct.stiffness, c[*n] = ct.damping;
        ++*n;
    }
    return st;
}

int felds_contact_from_measurements(const char *path, struct felds_contact_stats *out,
                                    struct felds_error *err)
{
    memset(out, 0, sizeof *out);
    FILE *f = felds_open_input(path, err);
    if (!f)
        return err ? err->status : FELDS_ERR_NOFILE;
    double *v = malloc(sizeof *v * 3 * MAX_DROPS);
    int n = 0, st = v ? read_drops(f, path, v, v + MAX_DROPS, v + 2 * MAX_DROPS, &n, err)
                      : felds_error_set(err, FELDS_ERR_NOMEM, "out of memory");
    fclose(f);
    if (st == FELDS_OK && n == 0)
        st = file_error(err, path, 0, "%s", "no drops");
    for (int q = 0; st == FELDS_OK && q < 3; q++) {
        const double *x = v + (size_t)q * MAX_DROPS;
        out->mean[q] = gsl_stats_mean(x, 1, (size_t)n);
        out->sd[q] = n > 1 ? gsl_stats_sd_m(x, 1, (size_t)n, out->mean[q]) : 0.0;
    }
    out->drops = n;
    free(v);
    return st;
}
