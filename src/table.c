/* felds — force tables: sampling, interpolation, CSV and matrix files. */
#define _POSIX_C_SOURCE 200809L
#include "felds/table.h"
#include "felds/output.h"
#include "felds/surrogate.h"
#include "felds/units.h"
#include "internal.h"

#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#ifdef _OPENMP
#include <omp.h>
#endif

int felds_force_table_alloc(struct felds_force_table *t, int nx, int nz, struct felds_error *err)
{
    memset(t, 0, sizeof *t);
    if (nx < 2 || nz < 2 || nx > 100000 || nz > 100000)
        return felds_error_set(err, FELDS_ERR_INVALID, "a table needs 2 to 100000 points a side");
    size_t count = (size_t)nx * (size_t)nz;
    t->fx = calloc(count, sizeof *t->fx);
    t->fz = calloc(count, sizeof *t->fz);
    if (!t->fx || !t->fz) {
        felds_force_table_free(t);
        return felds_error_set(err, FELDS_ERR_NOMEM, "no memory for a %d x %d table", nx, nz);
    }
    t->nx = nx;
    t->nz = nz;
    t->scale = 1.0;
    t->error_ratio = NAN;
    return FELDS_OK;
}

void felds_force_table_free(struct felds_force_table *t)
{
    free(t->fx);
    free(t->fz);
    free(t->truncation);
    free(t->cells);
    t->fx = t->fz = t->truncation = t->cells = NULL;
    t->nx = t->nz = 0;
}

static double grid(double a, double b, int n, int i)
{
    return n > 1 ? a + (b - a) * i / (n - 1) : a;
}

/* A mapped table's coordinates (felds/table.h): u = asinh(x / a) across, v = log(1 + d / a)
 * for the distance d from the first row; x and d themselves when a = 0. */
static double to_u(double x, double a)
{
    return a > 0 ? asinh(x / a) : x;
}

static double to_v(double d, double a)
{
    return a > 0 ? log1p(d / a) : d;
}

/* Node i of n across x0..x1, and along z0..z1. */
static double node_x(double x0, double x1, int n, double a, int i)
{
    if (!(a > 0))
        return grid(x0, x1, n, i);
    return i == n - 1 ? x1 : a * sinh(grid(to_u(x0, a), to_u(x1, a), n, i));
}

static double node_z(double z0, double z1, int n, double a, int i)
{
    if (!(a > 0))
        return grid(z0, z1, n, i);
    return i == n - 1 ? z1 : z0 + a * expm1(grid(0, to_v(z1 - z0, a), n, i));
}

/* Records t's mapped extents, which every evaluation divides by, for its grid as it is now:
 * done by each felds function that makes or reads a table. */
static void remember_map(struct felds_force_table *t)
{
    struct felds_table_mapped *m = &t->mapped;
    m->x0 = t->x0, m->x1 = t->x1, m->x_map = t->x_map;
    m->z0 = t->z0, m->z1 = t->z1, m->z_map = t->z_map;
    m->u0 = to_u(t->x0, t->x_map);
    m->u_span = to_u(t->x1, t->x_map) - m->u0;
    m->v_span = to_v(t->z1 - t->z0, t->z_map);
}

/* t's mapped extents: the remembered ones while its grid is the one they were worked out
 * for, else worked out now (a table whose grid was set by hand). */
static struct felds_table_mapped mapped_extents(const struct felds_force_table *t)
{
    const struct felds_table_mapped *m = &t->mapped;
    if (m->x0 == t->x0 && m->x1 == t->x1 && m->x_map == t->x_map && m->z0 == t->z0 &&
        m->z1 == t->z1 && m->z_map == t->z_map)
        return *m;
    struct felds_force_table copy = *t;
    remember_map(&copy);
    return copy.mapped;
}

/* Where x and z fall on the table's grid, in node spacings from its first node. */
static double grid_x(const struct felds_force_table *t, const struct felds_table_mapped *m,
                     double x)
{
    return (to_u(x, t->x_map) - m->u0) / m->u_span * (t->nx - 1);
}

static double grid_z(const struct felds_force_table *t, const struct felds_table_mapped *m,
                     double z)
{
    return to_v(z - t->z0, t->z_map) / m->v_span * (t->nz - 1);
}

/* ---- making --------------------------------------------------------------------------------- */

struct felds_grid felds_grid_step(double x0, double x1, double z0, double z1, double step)
{
    int nx = (int)floor((x1 - x0) / step + 1e-9) + 1, nz = (int)floor((z1 - z0) / step + 1e-9) + 1;
    return (struct felds_grid){x0, x0 + (nx - 1) * step, nx, z0, z0 + (nz - 1) * step, nz, 0, 0};
}

struct felds_grid felds_grid_default(double r, double step)
{
    return felds_grid_step(-0.05, 0.05, r + 0.001, r + 0.101, step);
}

int felds_force_table_make(struct felds_force_table *t, const struct felds_source *src, int n,
                           const struct felds_sphere *s, const struct felds_grid *g,
                           const struct felds_table_options *o, struct felds_error *err)
{
    const double x0 = g->x0, x1 = g->x1, z0 = g->z0, z1 = g->z1, tol = o->tolerance;
    const int nx = g->nx, nz = g->nz, threads = o->threads;
    const enum felds_force_model model = o->model;
    const felds_progress_fn progress = o->progress;
    void *const user = o->user;
    if (!(x1 > x0) || !(z1 > z0) || nx < 2 || nz < 2)
        return felds_error_set(err, FELDS_ERR_INVALID, "the table's ranges must be increasing");
    int st = felds_force_table_alloc(t, nx, nz, err);
    if (st != FELDS_OK)
        return st;
    t->truncation = calloc((size_t)nx * (size_t)nz, sizeof *t->truncation);
    if (!t->truncation) {
        felds_force_table_free(t);
        return felds_error_set(err, FELDS_ERR_NOMEM, "no memory for the table");
    }
    t->x0 = x0, t->x1 = x1, t->z0 = z0, t->z1 = z1;
    t->x_map = g->x_map > 0 ? g->x_map : 0, t->z_map = g->z_map > 0 ? g->z_map : 0;
    remember_map(t);
    double origin[3], axis[3];
    int symmetric = felds_sources_coaxial(src, n, origin, axis) && fabs(axis[2]) == 1.0 &&
                    origin[0] == 0.0 && origin[1] == 0.0;
    /* a table across the axis of a symmetric source is one too: a probe off the axis in any
     * direction reads it at its distance from the axis */
    int mirror = symmetric && fabs(x0 + x1) <= 1e-12 * (x1 - x0);
    t->axisymmetric = symmetric && (x0 >= 0.0 || mirror);

    /* refuse the grid before any work if the sphere reaches a winding anywhere on it */
    for (int iz = 0; iz < nz; iz++)
        for (int ix = 0; ix < nx; ix++) {
            double p[3] = {node_x(x0, x1, nx, g->x_map, ix), 0.0,
                           node_z(z0, z1, nz, g->z_map, iz)};
            double d = felds_source_distance(src, n, p);
            if (!(d > s->radius)) {
                felds_force_table_free(t);
                felds_error_set(err, FELDS_ERR_RANGE,
                                "the sphere (radius %g m) reaches a winding %g m from its "
                                "centre: the multipole expansion does not converge there",
                                s->radius, d);
                char where[FELDS_ERROR_KEY_MAX];
                snprintf(where, sizeof where, "point x=%g m, z=%g m", p[0], p[2]);
                felds_error_locate(err, NULL, 0, where);
                return FELDS_ERR_RANGE;
            }
        }

    /* one axisymmetric source: sample its field through a Chebyshev stand-in over the
     * region the probe's surface sweeps (tolerance well below the series') */
    struct felds_source fast;
    struct felds_surrogate *sur = NULL;
    if (n == 1 && (src[0].kind == FELDS_SOURCE_LOOP || src[0].kind == FELDS_SOURCE_COIL) &&
        !src[0].surrogate && symmetric) {
        double rho = fmax(fabs(x0), fabs(x1)) + s->radius, zc = src[0].centre[2];
        double sign = src[0].axis[2] > 0 ? 1.0 : -1.0;
        double za = sign * (z0 - s->radius - zc), zb = sign * (z1 + s->radius - zc);
        if (felds_surrogate_build(&src[0], rho, fmin(za, zb), fmax(za, zb),
                                  fmax(1e-13, fmin(1e-11, tol > 0 ? 1e-2 * tol : 1e-13)), &sur,
                                  NULL) == FELDS_OK) {
            fast = src[0];
            fast.surrogate = sur;
            src = &fast;
        }
    }

    /* with a symmetric source, x < 0 mirrors x > 0 when the grid is symmetric about 0 */
    int first_failure = -1, done = 0;
    struct felds_error first_err = {0};
    long total = (long)nx * nz;
#ifdef _OPENMP
    /* a clause, not omp_set_num_threads: the caller's own thread count stays as it was */
    int team = threads > 0 ? threads : omp_get_max_threads();
#pragma omp parallel for schedule(dynamic, 4) num_threads(team)
#endif
    for (long k = 0; k < total; k++) {
        int ix = (int)(k % nx), iz = (int)(k / nx);
        if (mirror && 2 * ix < nx - 1)
            continue; /* filled from its mirror image below */
        double p[3] = {node_x(x0, x1, nx, g->x_map, ix), 0.0, node_z(z0, z1, nz, g->z_map, iz)};
        struct felds_force_result r;
        struct felds_error e = {0};
        int pst = felds_sphere_force(src, n, s, p, model, tol, &r, &e);
        size_t at = (size_t)iz * (size_t)nx + (size_t)ix;
        t->fx[at] = r.force[0];
        t->fz[at] = r.force[2];
        t->truncation[at] = r.truncation;
#ifdef _OPENMP
#pragma omp critical
#endif
        {
            if (pst != FELDS_OK && (first_failure < 0 || k < first_failure)) {
                first_failure = (int)k;
                first_err = e;
                snprintf(first_err.key, sizeof first_err.key, "point x=%g m, z=%g m", p[0], p[2]);
            }
            done++;
#ifdef _OPENMP
            if (progress && omp_get_thread_num() == 0)
#else
            if (progress)
#endif
                progress((double)done / (mirror ? (total + nz) / 2 : total), user);
        }
    }
    (void)threads;
    felds_surrogate_free(sur);
    if (first_failure >= 0) {
        felds_force_table_free(t);
        if (err)
            *err = first_err;
        return first_err.status ? first_err.status : FELDS_ERR_RANGE;
    }
    if (mirror)
        for (int iz = 0; iz < nz; iz++) {
            if (nx % 2) /* on the axis the force is along it: no rounding's worth of push off */
                t->fx[(size_t)iz * nx + nx / 2] = 0.0;
            for (int ix = 0; 2 * ix < nx - 1; ix++) {
                size_t to = (size_t)iz * nx + ix, from = (size_t)iz * nx + (nx - 1 - ix);
                t->fx[to] = -t->fx[from];
                t->fz[to] = t->fz[from];
                t->truncation[to] = t->truncation[from];
            }
        }
    return FELDS_OK;
}

/* ---- making with error control ----------------------------------------------------------- */

/* The force of sphere s at the m points (x, 0, z) of p, on every thread: fx, fz. The first
 * failure in point order is the one reported, whatever the thread count. */
static int sample(const struct felds_source *src, int n, const struct felds_sphere *s,
                  const double (*p)[2], long m, const struct felds_table_options *o, double *fx,
                  double *fz, struct felds_error *err)
{
    long first_failure = -1;
    struct felds_error first_err = {0};
#ifdef _OPENMP
    int team = o->threads > 0 ? o->threads : omp_get_max_threads();
#pragma omp parallel for schedule(dynamic, 4) num_threads(team)
#endif
    for (long k = 0; k < m; k++) {
        double q[3] = {p[k][0], 0.0, p[k][1]};
        struct felds_force_result r;
        struct felds_error e = {0};
        int st = felds_sphere_force(src, n, s, q, o->model, o->tolerance, &r, &e);
        fx[k] = r.force[0], fz[k] = r.force[2];
        if (st != FELDS_OK) {
#ifdef _OPENMP
#pragma omp critical
#endif
            if (first_failure < 0 || k < first_failure) {
                first_failure = k, first_err = e;
                snprintf(first_err.key, sizeof first_err.key, "point x=%g m, z=%g m", q[0], q[2]);
            }
        }
    }
    if (first_failure < 0)
        return FELDS_OK;
    if (err)
        *err = first_err;
    return first_err.status ? first_err.status : FELDS_ERR_RANGE;
}

/* A cell is settled when its checks and its neighbours' all come within SETTLED of the
 * tolerance: finer levels then take their new nodes there from the level that checked it
 * (interpolated) and do not check it again, so that the exact forces go where the table is
 * still short of its tolerance. */
#define SETTLED 0.25
/* points of a Halton sequence at which the finished table is checked once more: they look
 * at settled cells, whose interpolated nodes no finer level looked at */
#define VERIFY_POINTS 64

/* One level of the refinement: its nodes as a table, and per cell (row-major, (nx - 1)
 * (nz - 1) of them) 1 while it is checked, 0 once settled. */
struct level {
    struct felds_force_table t;
    unsigned char *open;
};

/* A level's check points: halfway between neighbouring nodes along x ((nx - 1) nz of them,
 * k = iz (nx - 1) + ix), then along z (nx (nz - 1), k = mx + iz nx + ix); per point the
 * exact force, the table's error and its ratio to the tolerance, NaN where not checked. */
struct checks {
    long m, mx;
    double *fx, *fz, *error, *ratio;
};

static void level_free(struct level *lv)
{
    felds_force_table_free(&lv->t);
    free(lv->open);
    lv->open = NULL;
}

static void checks_free(struct checks *c)
{
    free(c->fx), free(c->fz), free(c->error), free(c->ratio);
    memset(c, 0, sizeof *c);
}

/* Node i of t's grid along x and along z, in metres. */
static double table_x(const struct felds_force_table *t, int n, int i)
{
    return node_x(t->x0, t->x1, n, t->x_map, i);
}

static double table_z(const struct felds_force_table *t, int n, int i)
{
    return node_z(t->z0, t->z1, n, t->z_map, i);
}

/* Check point k of t: a node of the grid with 2n - 1 nodes in the checked direction. */
static void check_point(const struct felds_force_table *t, const struct checks *c, long k,
                        double p[2])
{
    const int nx = t->nx, nz = t->nz;
    if (k < c->mx) {
        p[0] = table_x(t, 2 * nx - 1, 2 * (int)(k % (nx - 1)) + 1);
        p[1] = table_z(t, nz, (int)(k / (nx - 1)));
    } else {
        k -= c->mx;
        p[0] = table_x(t, nx, (int)(k % nx));
        p[1] = table_z(t, 2 * nz - 1, 2 * (int)(k / nx) + 1);
    }
}

/* Does check point k of t lie on the edge of an open cell? */
static int check_is_open(const struct felds_force_table *t, const struct checks *c,
                         const unsigned char *open, long k)
{
    const int nx = t->nx, nz = t->nz, cx = nx - 1;
    if (k < c->mx) {
        int ix = (int)(k % cx), iz = (int)(k / cx);
        return (iz > 0 && open[(iz - 1) * cx + ix]) || (iz < nz - 1 && open[iz * cx + ix]);
    }
    k -= c->mx;
    int ix = (int)(k % nx), iz = (int)(k / nx);
    return (ix > 0 && open[iz * cx + ix - 1]) || (ix < nx - 1 && open[iz * cx + ix]);
}

/* The exact forces at the m points p, and the table's error there against them (in N and as
 * a ratio to the tolerance): into error[k] and ratio[k]. */
static int exact_and_error(const struct felds_source *src, int n, const struct felds_sphere *s,
                           const struct felds_force_table *t, const double (*p)[2], long m,
                           const struct felds_table_options *o, struct felds_table_accuracy *acc,
                           double *fx, double *fz, double *error, double *ratio,
                           struct felds_error *err)
{
    int st = sample(src, n, s, p, m, o, fx, fz, err);
    acc->evaluations += m;
    for (long k = 0; st == FELDS_OK && k < m; k++) {
        double f[3], q[3] = {p[k][0], 0.0, p[k][1]};
        felds_force_table_eval(t, q, f);
        error[k] = hypot(f[0] - fx[k], f[2] - fz[k]);
        ratio[k] = error[k] / fmax(acc->rtol * hypot(fx[k], fz[k]), acc->atol);
    }
    return st;
}

/* Checks the level at the check points of its open cells; the largest ratio along x and
 * along z into worst. */
static int check_level(const struct felds_source *src, int n, const struct felds_sphere *s,
                       const struct level *lv, const struct felds_table_options *o,
                       struct felds_table_accuracy *acc, struct checks *c, double worst[2],
                       struct felds_error *err)
{
    const struct felds_force_table *t = &lv->t;
    c->mx = (long)(t->nx - 1) * t->nz;
    c->m = c->mx + (long)t->nx * (t->nz - 1);
    const size_t m = (size_t)c->m;
    c->fx = malloc(m * sizeof *c->fx), c->fz = malloc(m * sizeof *c->fz);
    c->error = malloc(m * sizeof *c->error), c->ratio = malloc(m * sizeof *c->ratio);
    double(*p)[2] = malloc(m * sizeof *p), *v = malloc(4 * m * sizeof *v);
    long *at = malloc(m * sizeof *at), used = 0;
    int st = FELDS_OK;
    if (!c->fx || !c->fz || !c->error || !c->ratio || !p || !v || !at)
        st = felds_error_set(err, FELDS_ERR_NOMEM, "no memory to check the table");
    for (long k = 0; st == FELDS_OK && k < c->m; k++) {
        c->fx[k] = c->fz[k] = c->error[k] = c->ratio[k] = NAN;
        if (check_is_open(t, c, lv->open, k))
            check_point(t, c, k, p[used]), at[used++] = k;
    }
    if (st == FELDS_OK)
        st = exact_and_error(src, n, s, t, (const double(*)[2])p, used, o, acc, v, v + used,
                             v + 2 * used, v + 3 * used, err);
    worst[0] = worst[1] = 0;
    for (long j = 0; st == FELDS_OK && j < used; j++) {
        long k = at[j];
        c->fx[k] = v[j], c->fz[k] = v[used + j];
        c->error[k] = v[2 * used + j], c->ratio[k] = v[3 * used + j];
        worst[k >= c->mx] = fmax(worst[k >= c->mx], c->ratio[k]);
    }
    free(p), free(v), free(at);
    return st;
}

/* The cells left open at the next level: those within one cell of a cell with a check that
 * misses `settle` of the tolerance (every cell when settle is 0). */
static void next_open(const struct level *lv, const struct checks *c, double settle,
                      unsigned char *next)
{
    const int nx = lv->t.nx, cx = nx - 1, cz = lv->t.nz - 1;
    unsigned char *hot = next + (size_t)cx * cz; /* scratch: the second half of next */
    for (int iz = 0; iz < cz; iz++)
        for (int ix = 0; ix < cx; ix++) {
            /* its four edges' checks (NaN where settled: fmax passes over them) */
            double r =
                fmax(fmax(c->ratio[iz * cx + ix], c->ratio[(iz + 1) * cx + ix]),
                     fmax(c->ratio[c->mx + iz * nx + ix], c->ratio[c->mx + iz * nx + ix + 1]));
            hot[iz * cx + ix] = !(settle > 0) || r > settle;
        }
    for (int iz = 0; iz < cz; iz++)
        for (int ix = 0; ix < cx; ix++) {
            int any = 0;
            for (int jz = iz - 1; jz <= iz + 1; jz++)
                for (int jx = ix - 1; jx <= ix + 1; jx++)
                    any |= jz >= 0 && jz < cz && jx >= 0 && jx < cx && hot[jz * cx + jx];
            next[iz * cx + ix] = (unsigned char)any;
        }
}

/* The finer level: the old nodes, the check points' exact forces where they were checked,
 * the new cell centres' exact forces in open cells, and everywhere else the old level's
 * interpolated force (settled: within its tolerance there). */
static int refine_level(const struct felds_source *src, int n, const struct felds_sphere *s,
                        const struct level *lv, const struct checks *c, const unsigned char *next,
                        int grow_x, int grow_z, const struct felds_table_options *o,
                        struct felds_table_accuracy *acc, struct level *fine,
                        struct felds_error *err)
{
    const struct felds_force_table *t = &lv->t;
    const int nx = grow_x ? 2 * t->nx - 1 : t->nx, nz = grow_z ? 2 * t->nz - 1 : t->nz;
    int st = felds_force_table_alloc(&fine->t, nx, nz, err);
    if (st != FELDS_OK)
        return st;
    struct felds_force_table *f = &fine->t;
    f->x0 = t->x0, f->x1 = t->x1, f->z0 = t->z0, f->z1 = t->z1;
    f->x_map = t->x_map, f->z_map = t->z_map, f->axisymmetric = 1;
    remember_map(f);
    const size_t nodes = (size_t)nx * nz, cells = (size_t)(nx - 1) * (nz - 1);
    fine->open = malloc(cells);
    double(*p)[2] = malloc(nodes * sizeof *p), *v = malloc(2 * nodes * sizeof *v);
    long *at = malloc(nodes * sizeof *at), used = 0;
    if (!fine->open || !p || !v || !at)
        st = felds_error_set(err, FELDS_ERR_NOMEM, "no memory to refine the table");
    for (int fz = 0; st == FELDS_OK && fz < nz; fz++)
        for (int fx = 0; fx < nx; fx++) {
            int ix = grow_x ? fx / 2 : fx, iz = grow_z ? fz / 2 : fz;
            int odd_x = grow_x && fx % 2, odd_z = grow_z && fz % 2;
            size_t to = (size_t)fz * nx + fx;
            long k = odd_x && !odd_z   ? (long)iz * (t->nx - 1) + ix
                     : odd_z && !odd_x ? c->mx + (long)iz * t->nx + ix
                                       : -1;
            double q[3] = {table_x(f, nx, fx), 0.0, table_z(f, nz, fz)}, g[3];
            if (!odd_x && !odd_z) {
                f->fx[to] = t->fx[(size_t)iz * t->nx + ix],
                f->fz[to] = t->fz[(size_t)iz * t->nx + ix];
            } else if (k >= 0 && !isnan(c->fx[k])) {
                f->fx[to] = c->fx[k], f->fz[to] = c->fz[k];
            } else if (k < 0 && next[iz * (t->nx - 1) + ix]) {
                p[used][0] = q[0], p[used][1] = q[2], at[used++] = (long)to;
            } else {
                felds_force_table_eval(t, q, g);
                f->fx[to] = g[0], f->fz[to] = g[2];
            }
        }
    if (st == FELDS_OK) {
        st = sample(src, n, s, (const double(*)[2])p, used, o, v, v + used, err);
        acc->evaluations += used;
    }
    for (long j = 0; st == FELDS_OK && j < used; j++)
        f->fx[at[j]] = v[j], f->fz[at[j]] = v[used + j];
    for (int fz = 0; st == FELDS_OK && fz < nz - 1; fz++)
        for (int fx = 0; fx < nx - 1; fx++)
            fine->open[fz * (nx - 1) + fx] =
                next[(grow_z ? fz / 2 : fz) * (t->nx - 1) + (grow_x ? fx / 2 : fx)];
    free(p), free(v), free(at);
    if (st != FELDS_OK)
        level_free(fine);
    return st;
}

/* The first level: 17 x 17 nodes, all computed, every cell open. */
static int first_level(const struct felds_source *src, int n, const struct felds_sphere *s,
                       double x1, double z0, double z1, double x_map, double z_map,
                       const struct felds_table_options *o, struct felds_table_accuracy *acc,
                       struct level *lv, struct felds_error *err)
{
    enum { N = 17 };
    int st = felds_force_table_alloc(&lv->t, N, N, err);
    if (st != FELDS_OK)
        return st;
    struct felds_force_table *t = &lv->t;
    t->x0 = 0, t->x1 = x1, t->z0 = z0, t->z1 = z1, t->x_map = x_map, t->z_map = z_map;
    remember_map(t);
    t->axisymmetric = 1;
    double p[N * N][2];
    for (int k = 0; k < N * N; k++)
        p[k][0] = table_x(t, N, k % N), p[k][1] = table_z(t, N, k / N);
    lv->open = malloc((N - 1) * (N - 1));
    if (!lv->open)
        st = felds_error_set(err, FELDS_ERR_NOMEM, "no memory for the table");
    else
        memset(lv->open, 1, (N - 1) * (N - 1));
    if (st == FELDS_OK) {
        st = sample(src, n, s, (const double(*)[2])p, N * N, o, t->fx, t->fz, err);
        acc->evaluations += N * N;
    }
    if (st != FELDS_OK)
        level_free(lv);
    return st;
}

/* The finished table's largest error ratio at points it was not made from, spread like its
 * nodes (a Halton sequence, even in the mapped coordinates): into acc->verified_ratio. */
static int verify(const struct felds_source *src, int n, const struct felds_sphere *s,
                  const struct felds_force_table *t, const struct felds_table_options *o,
                  struct felds_table_accuracy *acc, struct felds_error *err)
{
    enum { M = VERIFY_POINTS };
    double p[M][2], fx[M], fz[M], e[M], r[M];
    for (int k = 0; k < M; k++) {
        double u = 0, v = 0;
        for (int i = k + 1, b = 2; i > 0; i /= 2, b *= 2)
            u += (double)(i % 2) / b;
        for (int i = k + 1, b = 3; i > 0; i /= 3, b *= 3)
            v += (double)(i % 3) / b;
        p[k][0] = t->x_map * sinh(u * t->mapped.u_span);
        p[k][1] = t->z0 + t->z_map * expm1(v * t->mapped.v_span);
    }
    int st = exact_and_error(src, n, s, t, (const double(*)[2])p, M, o, acc, fx, fz, e, r, err);
    acc->verified_ratio = 0;
    for (int k = 0; st == FELDS_OK && k < M; k++)
        acc->verified_ratio = fmax(acc->verified_ratio, r[k]);
    return st;
}

/* Refines level by level until every check meets the tolerance (see next_open for settle). */
static int refine_to_tolerance(const struct felds_source *src, int n, const struct felds_sphere *s,
                               double x1, double z0, double z1, double x_map, double z_map,
                               double settle, const struct felds_table_options *o,
                               struct felds_table_accuracy *acc, struct felds_force_table *out,
                               struct felds_error *err)
{
    const long limit = acc->max_points > 0 ? acc->max_points : 4000000;
    struct level lv = {0};
    struct checks c = {0};
    double settled_error = 0, settled_ratio = 0, worst[2];
    int st = first_level(src, n, s, x1, z0, z1, x_map, z_map, o, acc, &lv, err);
    while (st == FELDS_OK &&
           (st = check_level(src, n, s, &lv, o, acc, &c, worst, err)) == FELDS_OK) {
        const struct felds_force_table *t = &lv.t;
        if (worst[0] <= 1 && worst[1] <= 1) {
            for (long k = 0; k < c.m; k++)
                settled_error = fmax(settled_error, c.error[k]);
            settled_ratio = fmax(settled_ratio, fmax(worst[0], worst[1]));
            break;
        }
        int grow_x = worst[0] > 1, grow_z = worst[1] > 1;
        double nodes = (double)(grow_x ? 2 * t->nx - 1 : t->nx) * (grow_z ? 2 * t->nz - 1 : t->nz);
        if (nodes > (double)limit) {
            st = felds_error_set(err, FELDS_ERR_NUMERIC,
                                 "the force table would need more than %ld nodes for its "
                                 "tolerance (at %d x %d its error is %.3g times it)",
                                 limit, t->nx, t->nz, fmax(worst[0], worst[1]));
            break;
        }
        unsigned char *next = malloc(2 * (size_t)(t->nx - 1) * (t->nz - 1));
        if (!next) {
            st = felds_error_set(err, FELDS_ERR_NOMEM, "no memory to refine the table");
            break;
        }
        next_open(&lv, &c, settle, next);
        for (long k = 0; k < c.m; k++) /* checked here for the last time */
            if (!isnan(c.error[k]) && !check_is_open(t, &c, next, k))
                settled_error = fmax(settled_error, c.error[k]),
                settled_ratio = fmax(settled_ratio, c.ratio[k]);
        struct level fine = {0};
        st = refine_level(src, n, s, &lv, &c, next, grow_x, grow_z, o, acc, &fine, err);
        free(next);
        checks_free(&c);
        level_free(&lv);
        lv = fine;
    }
    checks_free(&c);
    if (st == FELDS_OK)
        st = verify(src, n, s, &lv.t, o, acc, err);
    free(lv.open);
    if (st != FELDS_OK) {
        felds_force_table_free(&lv.t);
        return st;
    }
    *out = lv.t;
    out->error_ratio = settled_ratio;
    acc->max_error = settled_error;
    return FELDS_OK;
}

int felds_force_table_make_adaptive(struct felds_force_table *t, const struct felds_source *src,
                                    int n, const struct felds_sphere *s, double x1, double z0,
                                    double z1, double x_map, double z_map,
                                    const struct felds_table_options *o,
                                    struct felds_table_accuracy *acc, struct felds_error *err)
{
    memset(t, 0, sizeof *t);
    double origin[3], axis[3];
    if (!felds_sources_coaxial(src, n, origin, axis) || fabs(axis[2]) != 1.0 || origin[0] != 0 ||
        origin[1] != 0)
        return felds_error_set(err, FELDS_ERR_INVALID,
                               "an adaptive table needs sources on the z axis");
    if (!(x1 > 0) || !(z1 > z0) || !(x_map > 0) || !(z_map > 0) || !(acc->rtol >= 0) ||
        !(acc->atol >= 0) || !(acc->rtol > 0 || acc->atol > 0))
        return felds_error_set(err, FELDS_ERR_INVALID,
                               "an adaptive table needs x1 > 0, z1 > z0, maps > 0 and a "
                               "tolerance > 0");
    acc->evaluations = 0;
    /* one stand-in of the source's field over the whole region serves every level */
    struct felds_source fast = src[0];
    struct felds_surrogate *sur = NULL;
    if (n == 1 && (src[0].kind == FELDS_SOURCE_LOOP || src[0].kind == FELDS_SOURCE_COIL) &&
        !src[0].surrogate) {
        double sign = src[0].axis[2] > 0 ? 1.0 : -1.0, zc = src[0].centre[2];
        double za = sign * (z0 - s->radius - zc), zb = sign * (z1 + s->radius - zc);
        if (felds_surrogate_build(&src[0], x1 + s->radius, fmin(za, zb), fmax(za, zb),
                                  fmax(1e-13, 1e-2 * o->tolerance), &sur, NULL) == FELDS_OK)
            fast.surrogate = sur, src = &fast;
    }
    int st = refine_to_tolerance(src, n, s, x1, z0, z1, x_map, z_map, SETTLED, o, acc, t, err);
    if (st == FELDS_OK && !(acc->verified_ratio <= 2)) {
        /* more than its edges' checks allow inside a cell (at most their sum): a settled cell
         * was not as smooth as its checks said, so check every cell instead */
        felds_force_table_free(t);
        st = refine_to_tolerance(src, n, s, x1, z0, z1, x_map, z_map, 0, o, acc, t, err);
    }
    felds_surrogate_free(sur);
    if (st != FELDS_OK)
        return st;
    t->far_tail = 1;
    return FELDS_OK;
}

/* ---- interpolation ------------------------------------------------------------------------ */

/* The weights of p0..p3 in the cubic Hermite interpolant on [p1, p2] at u in [0, 1], with
 * Catmull-Rom slopes (p2 - p0)/2 and (p3 - p1)/2 (C1 across cells). */
static void hermite_weights(double u, double w[4])
{
    double u2 = u * u, u3 = u2 * u;
    double h00 = 2 * u3 - 3 * u2 + 1, h10 = u3 - 2 * u2 + u, h01 = -2 * u3 + 3 * u2,
           h11 = u3 - u2;
    w[0] = -0.5 * h10;
    w[1] = h00 - 0.5 * h11;
    w[2] = h01 + 0.5 * h10;
    w[3] = 0.5 * h11;
}

/* The grid indices i-1..i+2 around cell i of n and their weights, the linear extension past
 * the edges (so that edge slopes are one-sided) folded in: v(-1) = 2 v(0) - v(1) and
 * v(n) = 2 v(n-1) - v(n-2). */
static void fold_edges(int i, int n, double w[4], int idx[4])
{
    for (int k = 0; k < 4; k++)
        idx[k] = i - 1 + k;
    if (idx[0] < 0) {
        w[1] += 2 * w[0], w[2] -= w[0], w[0] = 0, idx[0] = 0;
    }
    if (idx[3] >= n) {
        w[2] += 2 * w[3], w[1] -= w[3], w[3] = 0, idx[3] = n - 1;
    }
}

static double bicubic(const double *v, int nx, const int ix[4], const int iz[4],
                      const double wx[4], const double wz[4])
{
    double sum = 0;
    for (int j = 0; j < 4; j++) {
        const double *p = v + (size_t)iz[j] * nx;
        sum += wz[j] * (wx[0] * p[ix[0]] + wx[1] * p[ix[1]] + wx[2] * p[ix[2]] + wx[3] * p[ix[3]]);
    }
    return sum;
}

/* The weights of hermite_weights as cubics in u: W[k][a] is weight k's coefficient of u^a. */
static const double hermite_cubics[4][4] = {
    {0, -0.5, 1, -0.5}, {1, 0, -2.5, 1.5}, {0, 0.5, 2, -1.5}, {0, 0, -0.5, 0.5}};

/* Cell i's weights as cubics, with the axis's mirror (odd: F_x) and the edges folded in as
 * felds_force_table_eval folds them; idx: the nodes they weigh. */
static void cell_cubics(int i, int n, int mirrored, int odd, double W[4][4], int idx[4])
{
    for (int a = 0; a < 4; a++) {
        double w[4];
        for (int k = 0; k < 4; k++)
            w[k] = hermite_cubics[k][a];
        if (mirrored && i == 0) {
            w[2] += odd ? -w[0] : w[0];
            w[0] = 0;
        }
        fold_edges(i, n, w, idx);
        for (int k = 0; k < 4; k++)
            W[k][a] = w[k];
    }
}

/* c[a][b]: the coefficient of u^a v^b in the interpolant of `values` in the cell whose weights
 * (Wx, Wz) and nodes (jx, jz) are given. */
static void cell_coefficients(const double *values, int nx, const double Wx[4][4],
                              const int jx[4], const double Wz[4][4], const int jz[4],
                              double *c)
{
    for (int a = 0; a < 4; a++)
        for (int b = 0; b < 4; b++) {
            double sum = 0;
            for (int l = 0; l < 4; l++) {
                const double *row = values + (size_t)jz[l] * nx;
                double inner = 0;
                for (int k = 0; k < 4; k++)
                    inner += Wx[k][a] * row[jx[k]];
                sum += Wz[l][b] * inner;
            }
            c[4 * a + b] = sum;
        }
}

int felds_force_table_prepare(struct felds_force_table *t, struct felds_error *err)
{
    free(t->cells);
    t->cells = NULL;
    if (t->nx < 2 || t->nz < 2 || !t->fx || !t->fz)
        return felds_error_set(err, FELDS_ERR_INVALID, "no table to prepare");
    size_t ncells = (size_t)(t->nx - 1) * (size_t)(t->nz - 1);
    double *cells = ncells < SIZE_MAX / 256 ? malloc(ncells * 32 * sizeof *cells) : NULL;
    if (!cells)
        return felds_error_set(err, FELDS_ERR_NOMEM, "no memory for the table's cells");
    int mirrored = t->x_map > 0 && t->axisymmetric;
    for (int iz = 0; iz < t->nz - 1; iz++) {
        double Wz[4][4];
        int jz[4];
        cell_cubics(iz, t->nz, 0, 0, Wz, jz);
        for (int ix = 0; ix < t->nx - 1; ix++) {
            double Wx[4][4], Wx_odd[4][4];
            int jx[4];
            cell_cubics(ix, t->nx, mirrored, 0, Wx, jx);
            cell_cubics(ix, t->nx, mirrored, 1, Wx_odd, jx);
            double *c = cells + 32 * ((size_t)iz * (t->nx - 1) + ix);
            cell_coefficients(t->fx, t->nx, (const double(*)[4])Wx_odd, jx,
                              (const double(*)[4])Wz, jz, c);
            cell_coefficients(t->fz, t->nx, (const double(*)[4])Wx, jx, (const double(*)[4])Wz,
                              jz, c + 16);
        }
    }
    t->cells = cells;
    return FELDS_OK;
}

/* The polynomial with coefficients c[a][b] at (u, v). */
static double cell_polynomial(const double *c, double u, double v)
{
    double sum = 0;
    for (int a = 3; a >= 0; a--)
        sum = sum * u + (((c[4 * a + 3] * v + c[4 * a + 2]) * v + c[4 * a + 1]) * v + c[4 * a]);
    return sum;
}

/* The interpolant in cell (ix, iz) at (gx, gz) from the nodes themselves. */
static void interpolate_in_cell(const struct felds_force_table *t, double gx, double gz, int ix,
                                int iz, double scale, double *fx, double *fz)
{
    double wx[4], wz[4], wx_odd[4];
    int jx[4], jz[4];
    hermite_weights(gx - ix, wx);
    hermite_weights(gz - iz, wz);
    memcpy(wx_odd, wx, sizeof wx);
    if (t->x_map > 0 && t->axisymmetric && ix == 0) {
        /* the axis mirrors the table: F_z(-x) = F_z(x), F_x(-x) = -F_x(x) */
        wx[2] += wx[0], wx_odd[2] -= wx_odd[0];
        wx[0] = wx_odd[0] = 0;
    }
    fold_edges(ix, t->nx, wx, jx);
    fold_edges(ix, t->nx, wx_odd, jx);
    fold_edges(iz, t->nz, wz, jz);
    *fx = scale * bicubic(t->fx, t->nx, jx, jz, wx_odd, wz);
    *fz = scale * bicubic(t->fz, t->nx, jx, jz, wx, wz);
}

/* Moves (x, z) onto the table's rectangle when it lies outside by no more than rounding
 * (26 mm read as 0.026000000000000002 m against an edge at 0.026) and returns 1; returns 0
 * when it lies farther out. */
static int snap_onto_edges(const struct felds_force_table *t, double *x, double *z)
{
    double slack = 1e-12 * ((t->x1 - t->x0) + (t->z1 - t->z0));
    if (!(*x >= t->x0 - slack && *x <= t->x1 + slack && *z >= t->z0 - slack &&
          *z <= t->z1 + slack))
        return 0;
    *x = fmin(fmax(*x, t->x0), t->x1);
    *z = fmin(fmax(*z, t->z0), t->z1);
    return 1;
}

int felds_force_table_covers(const struct felds_force_table *t, const double p[3])
{
    double x = t->axisymmetric ? hypot(p[0], p[1]) : p[0], z = p[2];
    return (x >= t->x0 && x <= t->x1 && z >= t->z0 && z <= t->z1) || snap_onto_edges(t, &x, &z);
}

void felds_force_table_eval(const struct felds_force_table *t, const double p[3], double f[3])
{
    f[0] = f[1] = f[2] = 0.0;
    double rho = sqrt(p[0] * p[0] + p[1] * p[1]); /* not hypot: no overflow here, and faster */
    double x = t->axisymmetric ? rho : p[0], z = p[2];
    /* between the first row and the face (where a table cannot start: the sphere would touch
     * the winding) the first row holds; everywhere else outside, the force is 0 */
    if (z < t->z0 && z >= 0.0)
        z = t->z0;
    double tail = 1.0;
    if (t->far_tail && z > t->z1) {
        double r = t->z1 / z, r2 = r * r;
        tail = r2 * r2 * r2 * r;
        z = t->z1;
    }
    if (!(x >= t->x0 && x <= t->x1 && z >= t->z0 && z <= t->z1) && !snap_onto_edges(t, &x, &z))
        return;
    const struct felds_table_mapped m = mapped_extents(t);
    double gx = grid_x(t, &m, x), gz = grid_z(t, &m, z);
    int ix = (int)gx, iz = (int)gz;
    if (ix > t->nx - 2)
        ix = t->nx - 2;
    if (iz > t->nz - 2)
        iz = t->nz - 2;
    double fx, scale = tail * t->scale;
    if (t->cells) {
        const double *c = t->cells + 32 * ((size_t)iz * (t->nx - 1) + ix);
        fx = scale * cell_polynomial(c, gx - ix, gz - iz);
        f[2] = scale * cell_polynomial(c + 16, gx - ix, gz - iz);
    } else {
        interpolate_in_cell(t, gx, gz, ix, iz, scale, &fx, &f[2]);
    }
    if (t->axisymmetric) { /* (no -0 where the point is on a coordinate plane) */
        f[0] = p[0] != 0 ? fx * p[0] / rho : 0.0;
        f[1] = p[1] != 0 ? fx * p[1] / rho : 0.0;
    } else {
        f[0] = fx;
    }
}

/* ---- files ------------------------------------------------------------------------------------
 */

int felds_force_table_write_csv(const struct felds_force_table *t, const char *path,
                                struct felds_error *err)
{
    static const char *const cols[] = {"x_m", "z_m", "fx_N", "fz_N", "truncation"};
    struct felds_csv csv;
    int st = felds_csv_open(&csv, path, cols, t->truncation ? 5 : 4, err);
    for (int iz = 0; st == FELDS_OK && iz < t->nz; iz++)
        for (int ix = 0; st == FELDS_OK && ix < t->nx; ix++) {
            size_t k = (size_t)iz * t->nx + ix;
            double row[5] = {node_x(t->x0, t->x1, t->nx, t->x_map, ix),
                             node_z(t->z0, t->z1, t->nz, t->z_map, iz), t->fx[k], t->fz[k],
                             t->truncation ? t->truncation[k] : 0};
            st = felds_csv_row(&csv, row);
        }
    if (st != FELDS_OK) {
        felds_csv_abort(&csv);
        return st;
    }
    return felds_csv_commit(&csv, err);
}

/* ---- the cache's binary form ------------------------------------------------------------ */

static const char table_tag[8] = "FELDSTB4";

struct table_header {
    int nx, nz, axisymmetric, far_tail, has_truncation;
    double x0, x1, z0, z1, scale, x_map, z_map, error_ratio;
};

int felds_force_table_save(const struct felds_force_table *t, const char *key, const char *path,
                           struct felds_error *err)
{
    struct table_header h = {.nx = t->nx,
                             .nz = t->nz,
                             .axisymmetric = t->axisymmetric,
                             .far_tail = t->far_tail,
                             .has_truncation = t->truncation != NULL,
                             .x0 = t->x0,
                             .x1 = t->x1,
                             .z0 = t->z0,
                             .z1 = t->z1,
                             .scale = t->scale,
                             .x_map = t->x_map,
                             .z_map = t->z_map,
                             .error_ratio = t->error_ratio};
    struct felds_outfile of;
    int st = felds_outfile_open(&of, path, err);
    if (st != FELDS_OK)
        return st;
    size_t n = (size_t)t->nx * (size_t)t->nz;
    int ok = felds_cache_entry_write_key(of.fp, table_tag, key) &&
             fwrite(&h, sizeof h, 1, of.fp) == 1 && fwrite(t->fx, sizeof *t->fx, n, of.fp) == n &&
             fwrite(t->fz, sizeof *t->fz, n, of.fp) == n &&
             (!t->truncation || fwrite(t->truncation, sizeof *t->truncation, n, of.fp) == n);
    if (!ok) {
        felds_outfile_abort(&of);
        return felds_fail_file(err, path, FELDS_ERR_IO, "cannot write the table");
    }
    return felds_outfile_commit(&of, err);
}

static int read_values(FILE *f, double **v, size_t n)
{
    return (*v = felds_cache_entry_read(f, sizeof **v, n)) != NULL;
}

/* The header and key of an entry in f, checked against key. */
static int table_header_matches(FILE *f, const char *key, struct table_header *h)
{
    return felds_cache_entry_has_key(f, table_tag, key) && fread(h, sizeof *h, 1, f) == 1 &&
           h->nx >= 2 && h->nz >= 2 && (double)h->nx * h->nz <= 1e8;
}

int felds_force_table_load(struct felds_force_table *t, const char *key, const char *path,
                           struct felds_error *err)
{
    memset(t, 0, sizeof *t);
    FILE *f = fopen(path, "rb");
    if (!f)
        return felds_fail_file(err, path, FELDS_ERR_NOFILE, "no such table");
    struct table_header h;
    int ok = table_header_matches(f, key, &h);
    size_t n = ok ? (size_t)h.nx * (size_t)h.nz : 0;
    ok = ok && read_values(f, &t->fx, n) && read_values(f, &t->fz, n) &&
         (!h.has_truncation || read_values(f, &t->truncation, n)) && fgetc(f) == EOF;
    fclose(f);
    if (!ok) {
        felds_force_table_free(t);
        return felds_fail_file(err, path, FELDS_ERR_INVALID, "not a whole table of this key");
    }
    t->nx = h.nx, t->nz = h.nz, t->axisymmetric = h.axisymmetric, t->far_tail = h.far_tail;
    t->x0 = h.x0, t->x1 = h.x1, t->z0 = h.z0, t->z1 = h.z1, t->scale = h.scale;
    t->x_map = h.x_map, t->z_map = h.z_map, t->error_ratio = h.error_ratio;
    remember_map(t);
    return FELDS_OK;
}

static int read_matrix(const char *path, struct felds_numbers *m, struct felds_error *err)
{
    FILE *f = felds_open_input(path, err);
    return f ? felds_read_numbers(f, path, 0, m, err) : FELDS_ERR_NOFILE;
}

/* The sorted distinct values of v (n of them) within a relative tolerance; checks that they
 * are evenly spaced. Returns the count, or -1 if irregular. */
static int regular_axis(const double *v, size_t n, size_t stride, double *lo, double *hi,
                        int expected)
{
    double mn = INFINITY, mx = -INFINITY;
    for (size_t i = 0; i < n; i++)
        mn = fmin(mn, v[i * stride]), mx = fmax(mx, v[i * stride]);
    *lo = mn, *hi = mx;
    if (expected < 2 || !(mx > mn))
        return -1;
    double step = (mx - mn) / (expected - 1);
    for (size_t i = 0; i < n; i++) {
        double g = (v[i * stride] - mn) / step;
        if (fabs(g - round(g)) > 1e-6)
            return -1;
    }
    return expected;
}


int felds_force_table_read_matrices(struct felds_force_table *t, const char *const paths[4],
                                    double length_unit, double force_unit, struct felds_error *err)
{
    struct felds_numbers m[4] = {0};
    int st = FELDS_OK;
    for (int i = 0; i < 4 && st == FELDS_OK; i++) {
        st = read_matrix(paths[i], &m[i], err);
        if (st == FELDS_OK && i > 0 && (m[i].rows != m[0].rows || m[i].cols != m[0].cols))
            st = felds_fail_file(err, paths[i], FELDS_ERR_SYNTAX, "its size differs from X's");
    }
    if (st == FELDS_OK) {
        int rows = m[0].rows, cols = m[0].cols;
        /* meshgrid: X (axial) varies along one direction only */
        int x_along_cols = fabs(m[0].v[1] - m[0].v[0]) > 0;
        int nz = x_along_cols ? cols : rows, nx = x_along_cols ? rows : cols;
        double zlo, zhi, xlo, xhi;
        if (regular_axis(m[0].v, (size_t)rows * cols, 1, &zlo, &zhi, nz) < 0 ||
            regular_axis(m[1].v, (size_t)rows * cols, 1, &xlo, &xhi, nx) < 0)
            st = felds_fail_file(err, paths[0], FELDS_ERR_SYNTAX, "X and Y are not a regular meshgrid");
        else if ((st = felds_force_table_alloc(t, nx, nz, err)) == FELDS_OK) {
            t->x0 = xlo * length_unit, t->x1 = xhi * length_unit;
            t->z0 = zlo * length_unit, t->z1 = zhi * length_unit;
            remember_map(t);
            t->axisymmetric = xlo >= 0;
            double zstep = (zhi - zlo) / (nz - 1), xstep = (xhi - xlo) / (nx - 1);
            for (int r = 0; r < rows; r++)
                for (int c = 0; c < cols; c++) {
                    size_t k = (size_t)r * cols + c;
                    int iz = (int)lround((m[0].v[k] - zlo) / zstep);
                    int ix = (int)lround((m[1].v[k] - xlo) / xstep);
                    t->fz[(size_t)iz * nx + ix] = m[2].v[k] * force_unit;
                    t->fx[(size_t)iz * nx + ix] = m[3].v[k] * force_unit;
                }
        }
    }
    for (int i = 0; i < 4; i++)
        free(m[i].v);
    return st;
}



int felds_force_table_read_csv(struct felds_force_table *t, const char *path,
                               struct felds_error *err)
{
    FILE *f = felds_open_input(path, err);
    if (!f)
        return FELDS_ERR_NOFILE;
    char header[4096];
    if (!fgets(header, sizeof header, f)) {
        fclose(f);
        return felds_fail_file(err, path, FELDS_ERR_SYNTAX, "empty file");
    }
    header[strcspn(header, "\r\n")] = '\0';
    static const char *const prefixes[4] = {"x_", "z_", "fx_", "fz_"};
    static const char *const si[4] = {"m", "m", "N", "N"};
    int col[4], need = 0;
    double scale[4];
    int missing = felds_header_columns(header, 4, prefixes, si, col, scale);
    for (int k = 0; k < 4; k++) {
        if (k == missing) {
            fclose(f);
            felds_error_set(err, FELDS_ERR_SYNTAX,
                            "the header needs x, z, fx and fz columns with units "
                            "(x_m or x_mm, fx_N or fx_mN); found none for %s",
                            prefixes[k]);
            felds_error_locate(err, path, 1, NULL);
            return FELDS_ERR_SYNTAX;
        }
        need = need > col[k] + 1 ? need : col[k] + 1;
    }
    struct felds_numbers m;
    int st = felds_read_numbers(f, path, 1, &m, err);
    if (st != FELDS_OK)
        return st;
    int rows = m.rows, cols = m.cols, nx = 0;
    if (cols < need)
        st = felds_fail_file(err, path, FELDS_ERR_SYNTAX, "rows have too few columns");
    for (int r = 0; st == FELDS_OK && r < rows; r++) /* the rows of the first z */
        nx += m.v[(size_t)r * cols + col[1]] == m.v[col[1]];
    int nz = nx > 0 ? rows / nx : 0;
    double xlo, xhi, zlo, zhi;
    if (st == FELDS_OK &&
        (nx < 2 || nz < 2 || nx * nz != rows ||
         regular_axis(m.v + col[0], (size_t)rows, (size_t)cols, &xlo, &xhi, nx) < 0 ||
         regular_axis(m.v + col[1], (size_t)rows, (size_t)cols, &zlo, &zhi, nz) < 0))
        st = felds_fail_file(err, path, FELDS_ERR_SYNTAX,
                       "the rows do not fill a complete regular x-z grid");
    char *seen = st == FELDS_OK ? calloc((size_t)rows, 1) : NULL;
    if (st == FELDS_OK && !seen)
        st = felds_error_set(err, FELDS_ERR_NOMEM, "out of memory");
    if (st == FELDS_OK && (st = felds_force_table_alloc(t, nx, nz, err)) == FELDS_OK) {
        t->x0 = xlo * scale[0], t->x1 = xhi * scale[0];
        t->z0 = zlo * scale[1], t->z1 = zhi * scale[1];
        remember_map(t);
        t->axisymmetric = xlo >= 0;
        for (int r = 0; r < rows && st == FELDS_OK; r++) {
            const double *row = m.v + (size_t)r * cols;
            int ix = (int)lround((row[col[0]] - xlo) / (xhi - xlo) * (nx - 1));
            int iz = (int)lround((row[col[1]] - zlo) / (zhi - zlo) * (nz - 1));
            size_t k = (size_t)iz * nx + ix;
            if (seen[k]++) {
                felds_force_table_free(t);
                st = felds_fail_file(err, path, FELDS_ERR_SYNTAX, "a grid point appears twice");
                break;
            }
            t->fx[k] = row[col[2]] * scale[2];
            t->fz[k] = row[col[3]] * scale[3];
        }
    }
    free(seen);
    free(m.v);
    return st;
}

