/* felds — the magnet's reach along the axis and in the r-z plane. */
#include "felds/reach.h"
#include "felds/table.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

/* The centre's height of the axial reach, searched from a 0.1 mm gap out to 10 m. */
static int reach_z(const struct felds_source *src, int n, const struct felds_probe_spec *probe,
                   double threshold, double offset, double *z, struct felds_error *err)
{
    return felds_axial_reach(src, n, probe, threshold, offset + 1e-4, 10.0, z, err);
}

int felds_reach_gap(const struct felds_source *src, int n, const struct felds_probe_spec *probe,
                    double threshold, double offset, double *gap, struct felds_error *err)
{
    double z;
    int st = reach_z(src, n, probe, threshold, offset, &z, err);
    *gap = z - offset;
    return st;
}

void felds_reach_spec_default(struct felds_reach_spec *spec)
{
    spec->threshold = FELDS_PERTURBATION_FORCE;
    spec->extent_r = 0.08, spec->extent_z = 0.15, spec->step = 0.002;
}

int felds_axial_profile(const struct felds_source *src, int n, const struct felds_probe_spec *probe,
                        double offset, double g0, double g1, int count, int log_spacing,
                        double (*rows)[FELDS_PROFILE_COLUMNS], struct felds_error *err)
{
    struct felds_probe_spec dipole_model = *probe;
    dipole_model.model = FELDS_FORCE_DIPOLE;
    for (int i = 0; i < count; i++) {
        double u = count > 1 ? (double)i / (count - 1) : 0;
        double g = log_spacing ? g0 * pow(g1 / g0, u) : g0 + (g1 - g0) * u;
        double at[3] = {0, 0, g + offset}, face[3] = {0, 0, g}, b[3], f[3],
               f2[3] = {NAN, NAN, NAN};
        felds_field(src, n, face, b);
        int st = felds_probe_force(src, n, probe, at, f, err);
        if (st == FELDS_OK && !probe->dipole)
            st = felds_probe_force(src, n, &dipole_model, at, f2, err);
        if (st != FELDS_OK)
            return st;
        double *row = rows[i];
        row[0] = g, row[1] = at[2], row[2] = b[2], row[3] = -f[2], row[4] = -f2[2];
    }
    return FELDS_OK;
}

/* |F| on the r-z grid of probe centres from a 1 mm gap: through a force table for a sphere
 * (threads), point by point for a dipole. */
static int force_magnitudes(const struct felds_source *src, int n,
                            const struct felds_probe_spec *probe, double step, int nr, double z0,
                            int nz, double *mag, struct felds_error *err)
{
    if (!probe->dipole) {
        struct felds_force_table t;
        const struct felds_grid g = {0, (nr - 1) * step, nr, z0, z0 + (nz - 1) * step, nz, 0, 0};
        const struct felds_table_options o = {probe->model, 1e-8, 0, NULL, NULL};
        int st = felds_force_table_make(&t, src, n, &probe->sphere, &g, &o, err);
        if (st != FELDS_OK)
            return st;
        for (size_t k = 0; k < (size_t)nr * nz; k++)
            mag[k] = hypot(t.fx[k], t.fz[k]);
        felds_force_table_free(&t);
        return FELDS_OK;
    }
    for (int iz = 0; iz < nz; iz++)
        for (int ir = 0; ir < nr; ir++) {
            double at[3] = {ir * step, 0, z0 + iz * step}, f[3];
            int st = felds_probe_force(src, n, probe, at, f, err);
            if (st != FELDS_OK)
                return st;
            mag[(size_t)iz * nr + ir] = sqrt(f[0] * f[0] + f[1] * f[1] + f[2] * f[2]);
        }
    return FELDS_OK;
}

static int contour(const struct felds_source *src, int n, const struct felds_probe_spec *probe,
                   const struct felds_reach_spec *spec, struct felds_reach *r,
                   struct felds_error *err)
{
    double step = spec->step;
    int nr = (int)floor(spec->extent_r / step + 1e-9) + 1;
    double z0 = r->offset + 1e-3, z1 = r->offset + spec->extent_z;
    int nz = (int)floor((z1 - z0) / step + 1e-9) + 1;
    if (nr < 2 || nz < 2 || (double)nr * nz > 1e8)
        return felds_error_set(err, FELDS_ERR_INVALID, "the extent and step give no usable grid");
    double *mag = malloc(sizeof *mag * (size_t)nr * nz);
    if (!mag)
        return felds_error_set(err, FELDS_ERR_NOMEM, "out of memory");
    double r1 = (nr - 1) * step;
    int st = force_magnitudes(src, n, probe, step, nr, z0, nz, mag, err);
    if (st == FELDS_OK)
        st = felds_contour(mag, nr, nz, 0, r1, z0, z0 + (nz - 1) * step, spec->threshold,
                           &r->segments, &r->nsegments, err);
    free(mag);
    for (int i = 0; st == FELDS_OK && i < r->nsegments; i++)
        r->lateral = fmax(r->lateral, fmax(r->segments[i].x[0], r->segments[i].x[1]));
    r->lateral_at_edge = r->nsegments > 0 && r->lateral >= r1 - 1e-12;
    return st;
}

int felds_reach_compute(const struct felds_source *src, int n, const struct felds_probe_spec *probe,
                        const struct felds_reach_spec *spec, struct felds_reach *r,
                        struct felds_error *err)
{
    memset(r, 0, sizeof *r);
    if (!(spec->threshold > 0) || !(spec->step > 0) || !(spec->extent_r > 0) ||
        !(spec->extent_z > 0.001))
        return felds_error_set(err, FELDS_ERR_INVALID,
                               "the threshold, step and extent must be > 0 (height > 1 mm)");
    r->offset = probe->dipole ? 0.0 : probe->sphere.radius;
    r->axis = malloc(sizeof *r->axis * FELDS_REACH_AXIS_POINTS);
    if (!r->axis)
        return felds_error_set(err, FELDS_ERR_NOMEM, "out of memory");
    int st = reach_z(src, n, probe, spec->threshold, r->offset, &r->axial_z, err);
    r->axial_gap = r->axial_z - r->offset;
    if (st == FELDS_OK)
        st = felds_axial_profile(src, n, probe, r->offset, 1e-3, spec->extent_z,
                                 FELDS_REACH_AXIS_POINTS, 1, r->axis, err);
    if (st == FELDS_OK)
        st = contour(src, n, probe, spec, r, err);
    if (st != FELDS_OK)
        felds_reach_free(r);
    return st;
}

/* ---- from a force table ------------------------------------------------------------------ */

static double table_pull(const struct felds_force_table *t, double z)
{
    double p[3] = {0, 0, z}, f[3];
    felds_force_table_eval(t, p, f);
    return -f[2];
}

/* The highest centre on the axis where the table's pull reaches threshold: scanned down from
 * the table's top in 0.1 mm steps, then bisected to 1 nm; NaN when it never does. */
static double table_reach_z(const struct felds_force_table *t, double threshold)
{
    double hi = t->z1;
    if (table_pull(t, hi) >= threshold)
        return hi; /* at the table's edge already */
    for (double lo = hi - 1e-4; lo >= t->z0 - 1e-12; hi = lo, lo -= 1e-4)
        if (table_pull(t, fmax(lo, t->z0)) >= threshold) {
            lo = fmax(lo, t->z0);
            while (hi - lo > 1e-9) {
                double mid = 0.5 * (lo + hi);
                *(table_pull(t, mid) >= threshold ? &lo : &hi) = mid;
            }
            return lo;
        }
    return NAN;
}

int felds_reach_from_table(const struct felds_force_table *t, double offset,
                           const struct felds_reach_spec *spec, struct felds_reach *r,
                           struct felds_error *err)
{
    memset(r, 0, sizeof *r);
    double extent_r = fmin(spec->extent_r, t->x1), top = fmin(offset + spec->extent_z, t->z1);
    double z0 = fmax(offset + 1e-3, t->z0);
    int nr = (int)floor(extent_r / spec->step + 1e-9) + 1;
    int nz = (int)floor((top - z0) / spec->step + 1e-9) + 1;
    if (!(spec->threshold > 0) || !(spec->step > 0) || nr < 2 || nz < 2 ||
        (double)nr * nz > 1e8)
        return felds_error_set(err, FELDS_ERR_INVALID,
                               "the threshold, step and extent give no usable grid in the table");
    r->offset = offset;
    r->axial_z = table_reach_z(t, spec->threshold);
    r->axial_gap = r->axial_z - offset;
    r->axis = malloc(sizeof *r->axis * FELDS_REACH_AXIS_POINTS);
    double *mag = malloc(sizeof *mag * (size_t)nr * nz);
    int st = r->axis && mag ? FELDS_OK : felds_error_set(err, FELDS_ERR_NOMEM, "out of memory");
    for (int i = 0; st == FELDS_OK && i < FELDS_REACH_AXIS_POINTS; i++) {
        double g = 1e-3 * pow((top - offset) / 1e-3, (double)i / (FELDS_REACH_AXIS_POINTS - 1));
        double *row = r->axis[i];
        row[0] = g, row[1] = g + offset, row[2] = NAN, row[3] = table_pull(t, g + offset);
        row[4] = NAN;
    }
    for (int iz = 0; st == FELDS_OK && iz < nz; iz++)
        for (int ir = 0; ir < nr; ir++) {
            double p[3] = {ir * spec->step, 0, z0 + iz * spec->step}, f[3];
            felds_force_table_eval(t, p, f);
            mag[(size_t)iz * nr + ir] = sqrt(f[0] * f[0] + f[1] * f[1] + f[2] * f[2]);
        }
    double r1 = (nr - 1) * spec->step;
    if (st == FELDS_OK)
        st = felds_contour(mag, nr, nz, 0, r1, z0, z0 + (nz - 1) * spec->step, spec->threshold,
                           &r->segments, &r->nsegments, err);
    free(mag);
    for (int i = 0; st == FELDS_OK && i < r->nsegments; i++)
        r->lateral = fmax(r->lateral, fmax(r->segments[i].x[0], r->segments[i].x[1]));
    r->lateral_at_edge = r->nsegments > 0 && r->lateral >= r1 - 1e-12;
    if (st != FELDS_OK)
        felds_reach_free(r);
    return st;
}

void felds_reach_free(struct felds_reach *r)
{
    free(r->axis);
    felds_contour_free(r->segments);
    r->axis = NULL, r->segments = NULL, r->nsegments = 0;
}
