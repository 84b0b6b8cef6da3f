/* felds — axisymmetric nonlinear magnetostatic FEM (docs/fem.md): the materials, the fields
 * and forces on a solution, the models and tables; the meshing and solving, which need Gmsh
 * and CHOLMOD, are in the FEM module (mod_fem.c), loaded on the first solve. */
#include "felds/fem.h"
#include "felds/cache.h"
#include "felds/felds.h"
#include "felds/constants.h"
#include "felds/magnet.h"
#include "felds/output.h"
#include "felds/probe.h"
#include "felds/series.h"
#include "felds/table.h"

#include "felds/module.h"

#include "fem_element.h"
#include "internal.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>


/* ---- magnetisation curves ----------------------------------------------------------------- */

void felds_bh_linear(struct felds_bh *m, double mu_r)
{
    memset(m, 0, sizeof *m);
    m->mu_r = mu_r;
}

/* Fritsch–Carlson slopes: monotone data give a monotone interpolant. */
static void monotone_slopes(const double *x, const double *y, int n, double *d)
{
    for (int k = 0; k < n; k++) {
        double left = k > 0 ? (y[k] - y[k - 1]) / (x[k] - x[k - 1]) : NAN;
        double right = k < n - 1 ? (y[k + 1] - y[k]) / (x[k + 1] - x[k]) : NAN;
        if (k == 0)
            d[k] = right;
        else if (k == n - 1)
            d[k] = left;
        else if (left * right <= 0)
            d[k] = 0;
        else { /* weighted harmonic mean (Fritsch–Butland) */
            double h0 = x[k] - x[k - 1], h1 = x[k + 1] - x[k];
            double w0 = 2 * h1 + h0, w1 = h1 + 2 * h0;
            d[k] = (w0 + w1) / (w0 / left + w1 / right);
        }
    }
}

int felds_bh_table(struct felds_bh *m, const double *h, const double *b, int n,
                   struct felds_error *err)
{
    memset(m, 0, sizeof *m);
    if (n < 2 || h[0] != 0 || b[0] != 0)
        return felds_error_set(err, FELDS_ERR_INVALID, "a B-H curve starts at (0 A/m, 0 T) and "
                                                       "has at least two points");
    for (int k = 1; k < n; k++)
        if (!(h[k] > h[k - 1]) || !(b[k] > b[k - 1]))
            return felds_error_set(err, FELDS_ERR_INVALID,
                                   "B-H point %d: H and B must both increase", k + 1);
    m->b = malloc(3 * (size_t)n * sizeof *m->b);
    if (!m->b)
        return felds_error_set(err, FELDS_ERR_NOMEM, "out of memory");
    m->h = m->b + n, m->slope = m->h + n, m->n = n;
    memcpy(m->b, b, (size_t)n * sizeof *b);
    memcpy(m->h, h, (size_t)n * sizeof *h);
    monotone_slopes(m->b, m->h, n, m->slope);
    m->mu_r = b[1] / (FELDS_MU0 * h[1]); /* the initial permeability, for reports */
    return FELDS_OK;
}

/* Soft iron: the Modelica Standard Library's fit for pure iron RFe80 (Magnequench
 * catalogue), mu_r(B) = 1 + (mu_i - 1 + c_a x) / (1 + c_b x + x^n), x = B / B_max, sampled
 * to 2.3 T. */
static int soft_iron(struct felds_bh *m, struct felds_error *err)
{
    enum { N = 47 };
    double b[N], h[N];
    for (int k = 0; k < N; k++) {
        b[k] = 0.05 * k;
        double x = b[k] / 1.27;
        double mu_r = 1 + (123 - 1 + 44410 * x) / (1 + 6.4 * x + pow(x, 10));
        h[k] = b[k] / (FELDS_MU0 * mu_r);
    }
    return felds_bh_table(m, h, b, N, err);
}

/* Grey cast iron: the polarisation J(H) of the Modelica Standard Library's SSEE "CastIron"
 * characteristic (0-20 kA/m), continued by its exponential approach to J_sat = 1.27765 T
 * (H_par = 9901 A/m); B = mu0 H + J. */
static int grey_cast_iron(struct felds_bh *m, struct felds_error *err)
{
    static const double hd[] = {0,    200,  400,  700,  800,   1000,  1250,  1400,
                                1550, 1750, 2000, 3000, 4000,  5000,  6000,  7000,
                                8500, 1e4,  1.2e4, 1.4e4, 1.65e4, 2e4};
    static const double jd[] = {0,       0.03975, 0.08648, 0.18946, 0.23053, 0.31286,
                                0.40582, 0.45346, 0.49471, 0.54053, 0.58552, 0.68911,
                                0.74949, 0.79929, 0.84394, 0.88449, 0.93858, 0.98555,
                                1.03870, 1.08274, 1.12733, 1.17451};
    enum { NT = sizeof hd / sizeof hd[0], NX = 8 };
    static const double extra[NX] = {2.5e4, 3e4, 4e4, 6e4, 1e5, 2e5, 5e5, 1e6};
    double h[NT + NX], b[NT + NX];
    for (int k = 0; k < NT; k++)
        h[k] = hd[k], b[k] = FELDS_MU0 * hd[k] + jd[k];
    for (int k = 0; k < NX; k++) {
        double j = jd[NT - 1] + (1.27765 - jd[NT - 1]) * (1 - exp(-(extra[k] - 2e4) / 9901.06));
        h[NT + k] = extra[k], b[NT + k] = FELDS_MU0 * extra[k] + j;
    }
    return felds_bh_table(m, h, b, NT + NX, err);
}

int felds_bh_saturating(struct felds_bh *m, double mu_r, double js, struct felds_error *err)
{
    enum { N = 64 };
    double h[N], b[N], chi = (mu_r - 1) * FELDS_MU0;
    h[0] = b[0] = 0;
    for (int k = 1; k < N; k++) { /* H from far below to far above the knee J_s / chi */
        h[k] = js / chi * pow(10, -3 + 6.0 * (k - 1) / (N - 2));
        b[k] = FELDS_MU0 * h[k] + 2 * js / FELDS_PI * atan(FELDS_PI * chi * h[k] / (2 * js));
    }
    return felds_bh_table(m, h, b, N, err);
}

int felds_bh_read_csv(struct felds_bh *m, const char *path, struct felds_error *err)
{
    struct felds_series t;
    memset(m, 0, sizeof *m);
    int st = felds_series_read_csv(&t, path, "H", "A/m", "B", "T", err);
    if (st != FELDS_OK)
        return st;
    int origin = !(t.x[0] == 0 && t.y[0] == 0), n = t.n + origin;
    double *h = malloc(2 * (size_t)n * sizeof *h), *b = h + n;
    if (!h) {
        felds_series_free(&t);
        return felds_error_set(err, FELDS_ERR_NOMEM, "out of memory");
    }
    h[0] = b[0] = 0;
    memcpy(h + origin, t.x, (size_t)t.n * sizeof *h);
    memcpy(b + origin, t.y, (size_t)t.n * sizeof *b);
    st = h[0] < 0 || b[0] < 0 ? felds_error_set(err, FELDS_ERR_INVALID, "H and B must be >= 0")
                              : felds_bh_table(m, h, b, n, err);
    if (st != FELDS_OK && err && !err->key[0]) /* err may be NULL */
        felds_error_locate(err, path, 0, NULL);
    free(h);
    felds_series_free(&t);
    return st;
}

int felds_bh_builtin(struct felds_bh *m, const char *name, struct felds_error *err)
{
    if (!strcmp(name, "soft-iron"))
        return soft_iron(m, err);
    if (!strcmp(name, "grey-cast-iron"))
        return grey_cast_iron(m, err);
    memset(m, 0, sizeof *m);
    return felds_error_set(err, FELDS_ERR_INVALID,
                           "unknown material '%s' (soft-iron, grey-cast-iron)", name);
}


double felds_bh_h(const struct felds_bh *m, double b)
{
    double h, dh;
    bh_eval(m, b, &h, &dh);
    return h;
}


void felds_bh_free(struct felds_bh *m)
{
    free(m->b);
    memset(m, 0, sizeof *m);
}


/* ---- point location ------------------------------------------------------------------------- */

static void barycentric(const struct felds_fem_solution *s, const int *el, double r, double z,
                        double L[3])
{
    double r0 = s->r[el[0]], z0 = s->z[el[0]], r1 = s->r[el[1]], z1 = s->z[el[1]],
           r2 = s->r[el[2]], z2 = s->z[el[2]];
    double det = (r1 - r0) * (z2 - z0) - (r2 - r0) * (z1 - z0);
    L[1] = ((r - r0) * (z2 - z0) - (r2 - r0) * (z - z0)) / det;
    L[2] = ((r1 - r0) * (z - z0) - (r - r0) * (z1 - z0)) / det;
    L[0] = 1 - L[1] - L[2];
}



/* The element holding (r, z) and its barycentric coordinates, or -1. */
static int locate(const struct felds_fem_solution *s, double r, double z, double L[3])
{
    if (r < 0 || r > s->grid_r1 || z < s->grid_z0 || z > s->grid_z1)
        return -1;
    int c = cell_of(s, z, s->grid_z0, s->grid_z1) * s->grid_n + cell_of(s, r, 0, s->grid_r1);
    int best = -1;
    double best_min = -INFINITY;
    for (int k = s->cell_start[c]; k < s->cell_start[c + 1]; k++) {
        int e = s->cell_elements[k];
        double l[3];
        barycentric(s, s->element + 6 * e, r, z, l);
        double m = fmin(l[0], fmin(l[1], l[2]));
        if (m > best_min)
            best_min = m, best = e, memcpy(L, l, sizeof l);
    }
    return best_min > -1e-9 ? best : -1;
}

/* ---- elements ------------------------------------------------------------------------------- */

/* B at barycentric L of element e; for a point on the axis, the limit A/r -> dA/dr. */
static void element_field(const struct felds_fem_solution *s, int e, const double L[3],
                          double B[2])
{
    const int *el = s->element + 6 * e;
    double gL[3][2], N[6], dN[6][2], r = 0, a = 0, dadr = 0, dadz = 0;
    corner_gradients(s, el, gL);
    shape(L, gL, N, dN);
    for (int k = 0; k < 3; k++)
        r += L[k] * s->r[el[k]];
    for (int k = 0; k < 6; k++) {
        a += N[k] * s->a[el[k]];
        dadr += dN[k][0] * s->a[el[k]];
        dadz += dN[k][1] * s->a[el[k]];
    }
    B[0] = -dadz;
    B[1] = dadr + (r > 1e-12 ? a / r : dadr);
}


int felds_fem_field(const struct felds_fem_solution *s, double r, double z, double B[2],
                    double H[2], double *flux, struct felds_error *err)
{
    double L[3], rho = fabs(r);
    int e = locate(s, rho, z, L);
    if (e < 0)
        return felds_error_set(err, FELDS_ERR_RANGE, "(%g m, %g m) is outside the mesh", r, z);
    element_field(s, e, L, B);
    if (H) {
        const struct felds_bh *m = material(&s->problem, s->region[e]);
        double nu = 1 / FELDS_MU0, dnu;
        if (m)
            reluctivity(m, B[0] * B[0] + B[1] * B[1], &nu, &dnu);
        H[0] = nu * B[0], H[1] = nu * B[1];
    }
    if (flux) {
        double N[6], dN[6][2], gL[3][2], a = 0;
        corner_gradients(s, s->element + 6 * e, gL);
        shape(L, gL, N, dN);
        for (int k = 0; k < 6; k++)
            a += N[k] * s->a[s->element[6 * e + k]];
        *flux = rho * a;
    }
    if (r < 0) {
        B[0] = -B[0];
        if (H)
            H[0] = -H[0];
    }
    return FELDS_OK;
}

void felds_fem_map_field(const void *solution, const double p[3], double b[3])
{
    const struct felds_fem_solution *s = solution;
    double rho = hypot(p[0], p[1]), L[3], B[2] = {0, 0};
    int e = locate(s, rho, p[2], L);
    if (e >= 0)
        element_field(s, e, L, B);
    b[0] = rho > 0 ? B[0] * p[0] / rho : 0;
    b[1] = rho > 0 ? B[0] * p[1] / rho : 0;
    b[2] = B[1];
}



typedef int fem_solve_fn(const struct felds_fem_problem *, struct felds_fem_solution *,
                         struct felds_error *);

int felds_fem_solve(const struct felds_fem_problem *p, struct felds_fem_solution *s,
                    struct felds_error *err)
{
    memset(s, 0, sizeof *s);
#ifdef FELDS_HAVE_FEM
    fem_solve_fn *solve =
        (fem_solve_fn *)felds_module_function("fem", "felds_fem_module_solve", err);
    return solve ? solve(p, s, err) : FELDS_ERR_UNSUPPORTED;
#else
    (void)p;
    return felds_error_set(err, FELDS_ERR_UNSUPPORTED,
                           "felds was built without the FEM (Gmsh and CHOLMOD: -DFELDS_FEM=ON)");
#endif
}

/* ---- solutions in the on-disk cache ------------------------------------------------------- */

/* The text of everything a solution depends on: felds' version, the problem's numbers and
 * its curves (by a hash of their points). */
static unsigned long long curve_hash(const struct felds_bh *m)
{
    unsigned long long h = FELDS_FNV1A_START;
    if (!m)
        return h;
    h = felds_fnv1a(h, &m->mu_r, sizeof m->mu_r);
    h = felds_fnv1a(h, &m->n, sizeof m->n);
    if (m->n > 0) {
        h = felds_fnv1a(h, m->b, sizeof *m->b * (size_t)m->n);
        h = felds_fnv1a(h, m->h, sizeof *m->h * (size_t)m->n);
    }
    return h;
}

static void solution_key(const struct felds_fem_problem *p, char *key, size_t n)
{
    snprintf(key, n,
             "felds %s | fem %a %a %a %a | %d %d %a %a %016llx | %d %a %a %a %016llx | %a %a %a",
             felds_version(), p->coil_r_inner, p->coil_r_outer, p->coil_length, p->ampere_turns,
             p->has_core, p->core_pole, p->core_radius, p->core_height,
             p->has_core ? curve_hash(p->core) : 0ULL, p->has_sphere, p->sphere_radius,
             p->sphere_shell, p->sphere_z, p->has_sphere ? curve_hash(p->sphere) : 0ULL,
             p->uniform_bz, p->element_size, p->domain_radius);
}

static const char solution_tag[8] = "FELDSFS2";

struct solution_header {
    int n_nodes, n_elements, newton_iterations, grid_n, cell_entries;
    double residual, force_band, grid_r1, grid_z0, grid_z1;
};

static int write_block(FILE *f, const void *v, size_t size, size_t n)
{
    return fwrite(v, size, n, f) == n;
}

static int solution_save(const struct felds_fem_solution *s, const char *key, const char *path)
{
    const size_t cells = (size_t)s->grid_n * s->grid_n + 1;
    struct solution_header h = {.n_nodes = s->n_nodes,
                                .n_elements = s->n_elements,
                                .newton_iterations = s->newton_iterations,
                                .grid_n = s->grid_n,
                                .cell_entries = s->cell_start[cells - 1],
                                .residual = s->residual,
                                .force_band = s->force_band,
                                .grid_r1 = s->grid_r1,
                                .grid_z0 = s->grid_z0,
                                .grid_z1 = s->grid_z1};
    struct felds_outfile of;
    if (felds_outfile_open(&of, path, NULL) != FELDS_OK)
        return FELDS_ERR_IO;
    const size_t nn = (size_t)s->n_nodes, ne = (size_t)s->n_elements;
    int ok = felds_cache_entry_write_key(of.fp, solution_tag, key) &&
             write_block(of.fp, &h, sizeof h, 1) &&
             write_block(of.fp, s->r, sizeof *s->r, nn) &&
             write_block(of.fp, s->z, sizeof *s->z, nn) &&
             write_block(of.fp, s->a, sizeof *s->a, nn) &&
             write_block(of.fp, s->element, sizeof *s->element, 6 * ne) &&
             write_block(of.fp, s->region, sizeof *s->region, ne) &&
             write_block(of.fp, s->cell_start, sizeof *s->cell_start, cells) &&
             write_block(of.fp, s->cell_elements, sizeof *s->cell_elements,
                         (size_t)h.cell_entries);
    if (!ok) {
        felds_outfile_abort(&of);
        return FELDS_ERR_IO;
    }
    return felds_outfile_commit(&of, NULL);
}

/* A whole entry of this key, with indices that stay inside their arrays, or nothing. */
static int solution_load(struct felds_fem_solution *s, const struct felds_fem_problem *p,
                         const char *key, const char *path)
{
    memset(s, 0, sizeof *s);
    FILE *f = fopen(path, "rb");
    if (!f)
        return FELDS_ERR_NOFILE;
    struct solution_header h;
    int ok = felds_cache_entry_has_key(f, solution_tag, key) && fread(&h, sizeof h, 1, f) == 1 &&
             h.n_nodes > 0 && h.n_elements > 0 && h.grid_n > 0 && h.grid_n < 100000 &&
             h.cell_entries >= 0;
    const size_t nn = ok ? (size_t)h.n_nodes : 0, ne = ok ? (size_t)h.n_elements : 0;
    const size_t cells = ok ? (size_t)h.grid_n * h.grid_n + 1 : 0;
    ok = ok && (s->r = felds_cache_entry_read(f, sizeof *s->r, nn)) &&
         (s->z = felds_cache_entry_read(f, sizeof *s->z, nn)) &&
         (s->a = felds_cache_entry_read(f, sizeof *s->a, nn)) &&
         (s->element = felds_cache_entry_read(f, sizeof *s->element, 6 * ne)) &&
         (s->region = felds_cache_entry_read(f, sizeof *s->region, ne)) &&
         (s->cell_start = felds_cache_entry_read(f, sizeof *s->cell_start, cells)) &&
         (s->cell_elements =
              felds_cache_entry_read(f, sizeof *s->cell_elements, (size_t)h.cell_entries)) &&
         fgetc(f) == EOF;
    fclose(f);
    for (size_t k = 0; ok && k < 6 * ne; k++)
        ok = s->element[k] >= 0 && (size_t)s->element[k] < nn;
    for (size_t c = 0; ok && c < cells; c++)
        ok = s->cell_start[c] >= 0 && s->cell_start[c] <= h.cell_entries &&
             (c == 0 || s->cell_start[c] >= s->cell_start[c - 1]);
    for (int k = 0; ok && k < h.cell_entries; k++)
        ok = s->cell_elements[k] >= 0 && (size_t)s->cell_elements[k] < ne;
    if (!ok) {
        felds_fem_free(s);
        return FELDS_ERR_INVALID;
    }
    s->problem = *p;
    s->n_nodes = h.n_nodes, s->n_elements = h.n_elements;
    s->newton_iterations = h.newton_iterations, s->residual = h.residual;
    s->force_band = h.force_band, s->grid_n = h.grid_n;
    s->grid_r1 = h.grid_r1, s->grid_z0 = h.grid_z0, s->grid_z1 = h.grid_z1;
    return FELDS_OK;
}

int felds_fem_solve_cached(const struct felds_fem_problem *p, struct felds_fem_solution *s,
                           struct felds_error *err)
{
    char key[1024], path[FELDS_PATH_MAX];
    solution_key(p, key, sizeof key);
    int cached = felds_cache_path("fem", key, path, sizeof path, NULL) == FELDS_OK;
    if (cached && solution_load(s, p, key, path) == FELDS_OK)
        return FELDS_OK;
    int st = felds_fem_solve(p, s, err);
    if (st == FELDS_OK && cached)
        solution_save(s, key, path); /* a convenience: a failure to keep it costs nothing */
    return st;
}

/* ---- the field on the figures' grids ------------------------------------------------------- */

int felds_fem_field_map(const struct felds_fem_solution *s, struct felds_field_map *map,
                        struct felds_error *err)
{
    const struct felds_fem_problem *p = &s->problem;
    double reach = (p->has_core ? p->core_radius : p->coil_r_outer) + 0.04;
    double depth = (p->has_core ? p->core_height : p->coil_length) + 0.01, step = 1e-3;
    int nx = 2 * (int)ceil(reach / step) + 1, nz = (int)ceil((depth + 0.08) / step) + 1;
    size_t n = (size_t)nx * nz;
    *map = (struct felds_field_map){nx, nz, 0, -(nx / 2) * step, -depth, step,
                                    malloc(5 * n * sizeof(double)), malloc(n * sizeof(double)),
                                    malloc(n * sizeof(double)), malloc(n * sizeof(double)),
                                    malloc(n * sizeof(double))};
    int st = map->table && map->b && map->psi && map->ux && map->uz
                 ? FELDS_OK
                 : felds_error_set(err, FELDS_ERR_NOMEM, "out of memory");
    for (size_t k = 0; st == FELDS_OK && k < n; k++) {
        double x = map->x0 + (double)(k % nx) * step, z = map->z0 + (double)(k / nx) * step, B[2];
        st = felds_fem_field(s, x, z, B, NULL, &map->psi[k], err);
        map->b[k] = hypot(B[0], B[1]);
        double row[5] = {x, z, B[0], B[1], map->b[k]};
        memcpy(map->table + 5 * k, row, sizeof row);
        map->ux[k] = map->uz[k] = NAN;
    }
    if (st != FELDS_OK)
        felds_field_map_free(map);
    return st;
}

int felds_fem_axis_profile(const struct felds_fem_solution *s, int n, double (*rows)[3],
                           struct felds_error *err)
{
    const struct felds_fem_problem *p = &s->problem;
    double depth = (p->has_core ? p->core_height : p->coil_length) + 0.005;
    for (int k = 0; k < n; k++) {
        double z = -depth + (0.1 + depth) * k / (n > 1 ? n - 1 : 1), B[2], H[2];
        int st = felds_fem_field(s, 0, z, B, H, NULL, err);
        if (st != FELDS_OK)
            return st;
        rows[k][0] = z, rows[k][1] = B[1], rows[k][2] = H[1];
    }
    return FELDS_OK;
}

/* ---- force ---------------------------------------------------------------------------------- */

/* The weight of the stress tensor: 1 on and inside the probe, falling linearly to 0 across a
 * shell of thickness `band` of the air around it. */
static double weight(const struct felds_fem_solution *s, int node)
{
    const struct felds_fem_problem *p = &s->problem;
    double d = hypot(s->r[node], s->z[node] - p->sphere_z) - p->sphere_radius;
    return d <= 0 ? 1 : d >= s->force_band ? 0 : 1 - d / s->force_band;
}

double felds_fem_force(const struct felds_fem_solution *s)
{
    if (!s->problem.has_sphere)
        return 0;
    double fz = 0;
    for (int e = 0; e < s->n_elements; e++) {
        if (s->region[e] != FELDS_FEM_AIR)
            continue;
        const int *el = s->element + 6 * e;
        double g[6], gmin = 1, gmax = 0;
        for (int k = 0; k < 6; k++)
            g[k] = weight(s, el[k]), gmin = fmin(gmin, g[k]), gmax = fmax(gmax, g[k]);
        if (gmax == gmin)
            continue; /* no gradient of the weight here */
        double gL[3][2];
        double area = corner_gradients(s, el, gL);
        for (int q = 0; q < 6; q++) {
            double N[6], dN[6][2], dg[2] = {0, 0}, B[2], r = 0;
            shape(quad_L[q], gL, N, dN);
            for (int k = 0; k < 3; k++)
                r += quad_L[q][k] * s->r[el[k]];
            for (int k = 0; k < 6; k++)
                dg[0] += g[k] * dN[k][0], dg[1] += g[k] * dN[k][1];
            element_field(s, e, quad_L[q], B);
            /* T_zr = nu0 B_z B_r, T_zz = nu0 (B_z^2 - B_r^2) / 2; F = -integral T . grad g */
            double tzr = B[1] * B[0] / FELDS_MU0;
            double tzz = 0.5 * (B[1] * B[1] - B[0] * B[0]) / FELDS_MU0;
            fz -= 2 * FELDS_PI * quad_w[q] * area * r * (tzr * dg[0] + tzz * dg[1]);
        }
    }
    return fz;
}

void felds_fem_free(struct felds_fem_solution *s)
{
    free(s->r), free(s->z), free(s->element), free(s->region), free(s->a);
    free(s->cell_start), free(s->cell_elements);
    memset(s, 0, sizeof *s);
}

/* ---- from an experiment --------------------------------------------------------------------- */

static int read_curve(const struct felds_config *cfg, const char *file, struct felds_bh *m,
                      struct felds_error *err)
{
    char path[FELDS_PATH_MAX];
    if (felds_config_path(cfg, file, path, sizeof path) != FELDS_OK)
        return felds_error_set(err, FELDS_ERR_INVALID, "%s: path too long", file);
    return felds_bh_read_csv(m, path, err);
}

static int core_curve(const struct felds_config *cfg, struct felds_bh *m, struct felds_error *err)
{
    const struct felds_core *c = &cfg->magnet.core;
    if (c->material == FELDS_CORE_LINEAR) {
        felds_bh_linear(m, c->mu_r);
        return FELDS_OK;
    }
    if (c->material == FELDS_CORE_TABLE)
        return read_curve(cfg, c->bh_table, m, err);
    return felds_bh_builtin(m, felds_core_material_name(c->material), err);
}

static int probe_curve(const struct felds_config *cfg, struct felds_bh *m, struct felds_error *err)
{
    const struct felds_probe *p = &cfg->probe;
    if (p->bh_table[0])
        return read_curve(cfg, p->bh_table, m, err);
    if (p->saturation > 0 && !isnan(p->saturation))
        return felds_bh_saturating(m, p->mu_r, p->saturation, err);
    felds_bh_linear(m, p->mu_r);
    return FELDS_OK;
}

int felds_fem_model_from_config(const struct felds_config *cfg, double gap, double element_size,
                                struct felds_fem_model *m, struct felds_error *err)
{
    memset(m, 0, sizeof *m);
    struct felds_fem_problem *p = &m->problem;
    const struct felds_coil_geometry *g = &cfg->magnet.coil;
    double current;
    int st = felds_magnet_current(cfg, &current, err);
    if (st != FELDS_OK)
        return st;
    p->coil_r_inner = g->r_inner, p->coil_r_outer = g->r_outer, p->coil_length = g->length;
    p->ampere_turns = g->turns * current;
    p->element_size = element_size;
    if ((st = felds_magnet_masses(cfg, &m->copper_mass, &m->iron_mass, err)) != FELDS_OK)
        return st;
    if (cfg->magnet.model == FELDS_MAGNET_POT_CORE) {
        const struct felds_core *c = &cfg->magnet.core;
        p->has_core = 1, p->core_pole = c->pole != 0;
        p->core_radius = c->radius, p->core_height = c->height;
        if ((st = core_curve(cfg, &m->core, err)) != FELDS_OK)
            return st;
        p->core = &m->core;
    }
    if (!isnan(gap)) {
        p->has_sphere = 1;
        p->sphere_radius = cfg->probe.radius;
        p->sphere_shell = isnan(cfg->probe.shell) ? 0 : cfg->probe.shell;
        p->sphere_z = gap + cfg->probe.radius;
        st = probe_curve(cfg, &m->probe, err);
        p->sphere = &m->probe;
    }
    if (st != FELDS_OK)
        felds_fem_model_free(m);
    return st;
}

void felds_fem_model_free(struct felds_fem_model *m)
{
    felds_bh_free(&m->core);
    felds_bh_free(&m->probe);
    memset(m, 0, sizeof *m);
}

/* ---- force tables for the flight ---------------------------------------------------------- */

/* The axial force on the probe at `gap` by the FEM with the probe in place. */
static int fem_axial_force(const struct felds_config *cfg, double gap, double element_size,
                           double *fz, struct felds_error *err)
{
    struct felds_fem_model m;
    struct felds_fem_solution s;
    int st = felds_fem_model_from_config(cfg, gap, element_size, &m, err);
    if (st == FELDS_OK && (st = felds_fem_solve_cached(&m.problem, &s, err)) == FELDS_OK) {
        *fz = felds_fem_force(&s);
        felds_fem_free(&s);
    }
    felds_fem_model_free(&m);
    return st;
}

/* The FEM-to-combined ratio at gap, interpolated linearly in log(gap) between the checks and
 * held beyond them. */
static double axis_ratio(const struct felds_fem_axis_check *a, double gap)
{
    const int n = FELDS_FEM_AXIS_CHECKS;
    if (gap <= a[0].gap)
        return a[0].fem / a[0].combined;
    for (int k = 0; k + 1 < n; k++)
        if (gap <= a[k + 1].gap) {
            double t = log(gap / a[k].gap) / log(a[k + 1].gap / a[k].gap);
            return (1 - t) * a[k].fem / a[k].combined + t * a[k + 1].fem / a[k + 1].combined;
        }
    return a[n - 1].fem / a[n - 1].combined;
}

int felds_fem_force_table(const struct felds_config *cfg, double element_size,
                          const struct felds_grid *g, int threads, struct felds_force_table *t,
                          struct felds_fem_axis_check axis[FELDS_FEM_AXIS_CHECKS],
                          struct felds_error *err)
{
    const double x0 = g->x0, x1 = g->x1, z0 = g->z0, z1 = g->z1;
    const int nx = g->nx, nz = g->nz;
    memset(t, 0, sizeof *t);
    struct felds_sphere sphere;
    int st = felds_sphere_from_config(cfg, &sphere, err);
    if (st != FELDS_OK)
        return st;
    double R = sphere.radius, gap0 = z0 - R, gap1 = z1 - R;
    if (!(gap0 > 0) || !(gap1 > gap0))
        return felds_error_set(err, FELDS_ERR_RANGE,
                               "the table's rows must keep the probe clear of the face (z > "
                               "probe radius)");
    struct felds_fem_model m;
    struct felds_fem_solution s;
    if ((st = felds_fem_model_from_config(cfg, NAN, element_size, &m, err)) != FELDS_OK)
        return st;
    /* the magnet alone, out to where the probe's surface reaches */
    m.problem.domain_radius = 10 * fmax(z1 + R, fmax(fabs(x0), fabs(x1)) + R);
    st = felds_fem_solve_cached(&m.problem, &s, err);
    felds_fem_model_free(&m);
    if (st != FELDS_OK)
        return st;
    struct felds_source map;
    felds_source_map(&map, felds_fem_map_field, &s, 0);
    const struct felds_table_options o = {FELDS_FORCE_MULTIPOLE, 1e-6, threads, NULL, NULL};
    st = felds_force_table_make(t, &map, 1, &sphere, g, &o, err);
    for (int k = 0; st == FELDS_OK && k < FELDS_FEM_AXIS_CHECKS; k++) {
        struct felds_force_result r;
        axis[k].gap = gap0 * pow(gap1 / gap0, (double)k / (FELDS_FEM_AXIS_CHECKS - 1));
        double c[3] = {0, 0, axis[k].gap + R};
        if ((st = felds_sphere_force(&map, 1, &sphere, c, FELDS_FORCE_MULTIPOLE, 1e-6, &r, err)) ==
            FELDS_OK)
            st = fem_axial_force(cfg, axis[k].gap, element_size, &axis[k].fem, err);
        axis[k].combined = r.force[2];
        if (st == FELDS_OK && !(axis[k].combined < 0 && axis[k].fem < 0))
            st = felds_error_set(err, FELDS_ERR_NUMERIC,
                                 "no attraction on the axis at a %g m gap", axis[k].gap);
    }
    felds_fem_free(&s);
    if (st != FELDS_OK) {
        felds_force_table_free(t);
        return st;
    }
    for (int iz = 0; iz < nz; iz++) {
        double ratio = axis_ratio(axis, z0 + (z1 - z0) * iz / (nz - 1) - R);
        for (int ix = 0; ix < nx; ix++)
            t->fx[(size_t)iz * nx + ix] *= ratio, t->fz[(size_t)iz * nx + ix] *= ratio;
    }
    return FELDS_OK;
}

int felds_fem_axial_force(const struct felds_config *cfg, double gap, double element_size,
                          struct felds_fem_axial_force *out, struct felds_error *err)
{
    struct felds_fem_model m;
    struct felds_fem_solution s;
    int st = felds_fem_model_from_config(cfg, gap, element_size, &m, err);
    if (st != FELDS_OK)
        return st;
    if ((st = felds_fem_solve_cached(&m.problem, &s, err)) == FELDS_OK) {
        *out = (struct felds_fem_axial_force){felds_fem_force(&s), s.n_nodes, s.newton_iterations,
                                              m.iron_mass, m.copper_mass};
        felds_fem_free(&s);
    }
    felds_fem_model_free(&m);
    return st;
}
