/* felds — axisymmetric nonlinear magnetostatic FEM (docs/fem.md). */
#include "felds/fem.h"
#include "felds/constants.h"
#include "felds/magnet.h"
#include "felds/output.h"
#include "felds/probe.h"
#include "felds/series.h"
#include "felds/table.h"

#include "internal.h"

#ifdef FELDS_HAVE_FEM
#include <cholmod.h>
#include <gmshc.h>
#endif
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <threads.h>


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
    if (st != FELDS_OK && !err->key[0])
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

/* The interval k with b[k] <= x < b[k+1] (x within the table). */
static int interval(const double *b, int n, double x)
{
    int lo = 0, hi = n - 1;
    while (hi - lo > 1) {
        int mid = (lo + hi) / 2;
        if (b[mid] <= x)
            lo = mid;
        else
            hi = mid;
    }
    return lo;
}

/* H and dH/dB at b. */
static void bh_eval(const struct felds_bh *m, double b, double *h, double *dh)
{
    if (m->n == 0) {
        *dh = 1 / (FELDS_MU0 * m->mu_r);
        *h = b * *dh;
        return;
    }
    const int n = m->n;
    if (b >= m->b[n - 1]) {
        *dh = 1 / FELDS_MU0;
        *h = m->h[n - 1] + (b - m->b[n - 1]) / FELDS_MU0;
        return;
    }
    int k = interval(m->b, n, b);
    double dx = m->b[k + 1] - m->b[k], t = (b - m->b[k]) / dx;
    double y0 = m->h[k], y1 = m->h[k + 1], d0 = m->slope[k] * dx, d1 = m->slope[k + 1] * dx;
    double t2 = t * t, t3 = t2 * t;
    *h = (2 * t3 - 3 * t2 + 1) * y0 + (t3 - 2 * t2 + t) * d0 + (-2 * t3 + 3 * t2) * y1 +
         (t3 - t2) * d1;
    *dh = ((6 * t2 - 6 * t) * y0 + (3 * t2 - 4 * t + 1) * d0 + (-6 * t2 + 6 * t) * y1 +
           (3 * t2 - 2 * t) * d1) /
          dx;
}

double felds_bh_h(const struct felds_bh *m, double b)
{
    double h, dh;
    bh_eval(m, b, &h, &dh);
    return h;
}

/* The reluctivity nu = H/B at |B|^2 = b2 and its derivative d nu / d(b2), which Newton's
 * method needs: d nu / d(B^2) = (H' B - H) / (2 B^3). */
static void reluctivity(const struct felds_bh *m, double b2, double *nu, double *dnu)
{
    if (m->n == 0) {
        *nu = 1 / (FELDS_MU0 * m->mu_r), *dnu = 0;
        return;
    }
    double b = sqrt(b2);
    if (b < 1e-9 * m->b[1]) { /* the initial slope */
        *nu = m->slope[0], *dnu = 0;
        return;
    }
    double h, dh;
    bh_eval(m, b, &h, &dh);
    *nu = h / b;
    *dnu = (dh * b - h) / (2 * b2 * b);
}

void felds_bh_free(struct felds_bh *m)
{
    free(m->b);
    memset(m, 0, sizeof *m);
}

#ifdef FELDS_HAVE_FEM /* the mesher, and what only meshing and solving need */

/* ---- geometry and mesh ---------------------------------------------------------------------- */

static double extent(const struct felds_fem_problem *p)
{
    double e = fmax(p->coil_r_outer, p->coil_length);
    if (p->has_core)
        e = fmax(e, fmax(p->core_radius, p->core_height));
    if (p->has_sphere)
        e = fmax(e, fmax(p->sphere_z + p->sphere_radius, p->sphere_radius));
    return e;
}

/* The largest model, in elements across, that the FEM takes. */
#define FEM_MAX_SPAN 2000

static double domain_radius(const struct felds_fem_problem *p)
{
    return p->domain_radius > 0 ? p->domain_radius : 10 * extent(p);
}

/* The gap between the probe and the magnet (or 0 without either). */
static double probe_gap(const struct felds_fem_problem *p)
{
    if (!p->has_sphere || (!p->has_core && p->coil_length <= 0))
        return 0;
    return p->sphere_z - p->sphere_radius;
}

static int region_at(const struct felds_fem_problem *p, double r, double z)
{
    if (p->has_sphere) {
        double d = hypot(r, z - p->sphere_z);
        if (d < p->sphere_radius)
            return p->sphere_shell > 0 && d < p->sphere_radius - p->sphere_shell
                       ? FELDS_FEM_AIR
                       : FELDS_FEM_PROBE;
    }
    if (p->coil_length > 0 && r > p->coil_r_inner && r < p->coil_r_outer && z < 0 &&
        z > -p->coil_length)
        return FELDS_FEM_COIL;
    if (p->has_core && r < p->core_radius && z < 0 && z > -p->core_height) {
        if (!p->core_pole && r < p->coil_r_inner && z > -p->coil_length)
            return FELDS_FEM_AIR;
        return FELDS_FEM_CORE;
    }
    return FELDS_FEM_AIR;
}

/* Releases what an OCC boolean operation returns. */
static void free_boolean(int *out, int **map, size_t *n_map, size_t nn_map)
{
    gmshFree(out);
    for (size_t i = 0; i < nn_map; i++)
        gmshFree(map[i]);
    gmshFree(map);
    gmshFree(n_map);
}

/* A half-disk of radius rad centred on the axis at z0, as an OCC surface tag. */
static int half_disk(double z0, double rad, int *ierr)
{
    int disk[2] = {2, gmshModelOccAddDisk(0, z0, 0, rad, rad, -1, ierr)};
    int rect[2] = {2, gmshModelOccAddRectangle(0, z0 - rad, 0, rad, 2 * rad, -1, 0, ierr)};
    int *out = NULL, **map = NULL;
    size_t n_out = 0, *n_map = NULL, nn_map = 0;
    gmshModelOccIntersect(disk, 2, rect, 2, &out, &n_out, &map, &n_map, &nn_map, -1, 1, 1, ierr);
    int tag = n_out >= 2 ? out[1] : -1;
    free_boolean(out, map, n_map, nn_map);
    return tag;
}

/* Appends a surface to the (dim, tag) list of n; returns the new count. */
static int add_surface(int *tags, int n, int tag)
{
    tags[2 * n] = 2, tags[2 * n + 1] = tag;
    return n + 1;
}

static int add_rectangle(int *tags, int n, double r0, double z0, double dr, double dz, int *ierr)
{
    if (dr <= 0 || dz <= 0)
        return n;
    return add_surface(tags, n, gmshModelOccAddRectangle(r0, z0, 0, dr, dz, -1, 0, ierr));
}

/* The regions' shapes, fragmented so that the mesh conforms to every interface. */
static void build_geometry(const struct felds_fem_problem *p, int *ierr)
{
    int tools[2 * 8], n = 0;
    if (p->has_core) {
        n = add_rectangle(tools, n, 0, -p->core_height, p->core_radius, p->core_height, ierr);
        if (!p->core_pole)
            n = add_rectangle(tools, n, 0, -p->coil_length, p->coil_r_inner, p->coil_length, ierr);
    }
    if (p->coil_length > 0)
        n = add_rectangle(tools, n, p->coil_r_inner, -p->coil_length,
                          p->coil_r_outer - p->coil_r_inner, p->coil_length, ierr);
    if (p->has_sphere)
        n = add_surface(tools, n, half_disk(p->sphere_z, p->sphere_radius, ierr));
    if (p->has_sphere && p->sphere_shell > 0)
        n = add_surface(tools, n, half_disk(p->sphere_z, p->sphere_radius - p->sphere_shell, ierr));
    int domain[2] = {2, half_disk(0, domain_radius(p), ierr)};
    int *out = NULL, **map = NULL;
    size_t n_out = 0, *n_map = NULL, nn_map = 0;
    gmshModelOccFragment(domain, 2, tools, 2 * (size_t)n, &out, &n_out, &map, &n_map, &nn_map, -1,
                         1, 1, ierr);
    free_boolean(out, map, n_map, nn_map);
    gmshModelOccSynchronize(ierr);
}

/* How fast elements grow with the distance from the magnet and the probe. */
static const double size_growth = 0.04;

/* Element sizes: `size` near the magnet and the probe, finer in the gap and in the probe's
 * force shell, growing with the distance to the far boundary. */
static void size_field(const struct felds_fem_problem *p, double size, double band, int *ierr)
{
    int *curves = NULL;
    size_t n = 0;
    gmshModelGetEntities(&curves, &n, 1, ierr);
    double *list = malloc((n / 2 + 1) * sizeof *list);
    size_t m = 0;
    double R = domain_radius(p);
    for (size_t i = 0; list && i < n; i += 2) {
        double x0, y0, z0, x1, y1, z1;
        gmshModelGetBoundingBox(1, curves[i + 1], &x0, &y0, &z0, &x1, &y1, &z1, ierr);
        if (x1 < 0.9 * R && hypot(x1, fmax(fabs(y0), fabs(y1))) < 0.9 * R)
            list[m++] = curves[i + 1]; /* not the far semicircle */
    }
    gmshFree(curves);
    int near = gmshModelMeshFieldAdd("Distance", -1, ierr);
    gmshModelMeshFieldSetNumbers(near, "CurvesList", list, m, ierr);
    gmshModelMeshFieldSetNumber(near, "Sampling", 200, ierr);
    int grow = gmshModelMeshFieldAdd("Threshold", -1, ierr);
    gmshModelMeshFieldSetNumber(grow, "InField", near, ierr);
    gmshModelMeshFieldSetNumber(grow, "SizeMin", size, ierr);
    gmshModelMeshFieldSetNumber(grow, "SizeMax", size + size_growth * R, ierr);
    gmshModelMeshFieldSetNumber(grow, "DistMin", 2 * size, ierr);
    gmshModelMeshFieldSetNumber(grow, "DistMax", R, ierr);
    double fields[2] = {grow, 0};
    int nf = 1;
    if (p->has_sphere) { /* the probe's shell, and with it the gap */
        double fine = fmin(size, band / 3);
        int lo = gmshModelMeshFieldAdd("Ball", -1, ierr);
        gmshModelMeshFieldSetNumber(lo, "Radius", p->sphere_radius + band, ierr);
        gmshModelMeshFieldSetNumber(lo, "Thickness", band, ierr);
        gmshModelMeshFieldSetNumber(lo, "XCenter", 0, ierr);
        gmshModelMeshFieldSetNumber(lo, "YCenter", p->sphere_z, ierr);
        gmshModelMeshFieldSetNumber(lo, "VIn", fine, ierr);
        gmshModelMeshFieldSetNumber(lo, "VOut", 1e22, ierr);
        int hole = gmshModelMeshFieldAdd("Ball", -1, ierr); /* not inside the probe */
        gmshModelMeshFieldSetNumber(hole, "Radius", fmax(0, p->sphere_radius - band), ierr);
        gmshModelMeshFieldSetNumber(hole, "XCenter", 0, ierr);
        gmshModelMeshFieldSetNumber(hole, "YCenter", p->sphere_z, ierr);
        gmshModelMeshFieldSetNumber(hole, "VIn", 1e22, ierr);
        gmshModelMeshFieldSetNumber(hole, "VOut", fine, ierr);
        double pair[2] = {lo, hole};
        int shell = gmshModelMeshFieldAdd("Max", -1, ierr);
        gmshModelMeshFieldSetNumbers(shell, "FieldsList", pair, 2, ierr);
        fields[1] = shell, nf = 2;
    }
    int all = gmshModelMeshFieldAdd("Min", -1, ierr);
    gmshModelMeshFieldSetNumbers(all, "FieldsList", fields, (size_t)nf, ierr);
    gmshModelMeshFieldSetAsBackgroundMesh(all, ierr);
    free(list);
}

/* The second-order triangles of the meshed model, into s (nodes, elements, regions). */
static int read_mesh(struct felds_fem_solution *s, struct felds_error *err)
{
    int ierr = 0;
    size_t *tags = NULL, n_tags = 0, n_coord = 0, n_par = 0;
    double *coord = NULL, *par = NULL;
    gmshModelMeshGetNodes(&tags, &n_tags, &coord, &n_coord, &par, &n_par, -1, -1, 0, 0, &ierr);
    size_t max_tag = 0;
    for (size_t i = 0; i < n_tags; i++)
        max_tag = tags[i] > max_tag ? tags[i] : max_tag;
    int *index = malloc((max_tag + 1) * sizeof *index);
    s->r = malloc(n_tags * sizeof *s->r), s->z = malloc(n_tags * sizeof *s->z);
    s->a = calloc(n_tags, sizeof *s->a);
    int *types = NULL;
    size_t n_types = 0, **etags = NULL, *n_etags = NULL, nn_etags = 0, **enodes = NULL,
           *n_enodes = NULL, nn_enodes = 0;
    gmshModelMeshGetElements(&types, &n_types, &etags, &n_etags, &nn_etags, &enodes, &n_enodes,
                             &nn_enodes, 2, -1, &ierr);
    int st = ierr || !index || !s->r || !s->z || !s->a ? FELDS_ERR_NOMEM : FELDS_OK;
    for (size_t i = 0; st == FELDS_OK && i < n_tags; i++) {
        index[tags[i]] = (int)i;
        s->r[i] = fmax(0, coord[3 * i]), s->z[i] = coord[3 * i + 1];
    }
    s->n_nodes = (int)n_tags;
    size_t n_el = 0;
    for (size_t t = 0; t < n_types; t++)
        if (types[t] == 9)
            n_el += n_etags[t];
    s->element = malloc(6 * (n_el + 1) * sizeof *s->element);
    s->region = malloc(n_el + 1);
    if (!s->element || !s->region)
        st = FELDS_ERR_NOMEM;
    s->n_elements = 0;
    for (size_t t = 0; st == FELDS_OK && t < n_types; t++) {
        if (types[t] != 9)
            continue;
        for (size_t e = 0; e < n_etags[t]; e++) {
            int *el = s->element + 6 * s->n_elements;
            double cr = 0, cz = 0;
            for (int k = 0; k < 6; k++)
                el[k] = index[enodes[t][6 * e + k]];
            for (int k = 0; k < 3; k++)
                cr += s->r[el[k]] / 3, cz += s->z[el[k]] / 3;
            double area = (s->r[el[1]] - s->r[el[0]]) * (s->z[el[2]] - s->z[el[0]]) -
                          (s->r[el[2]] - s->r[el[0]]) * (s->z[el[1]] - s->z[el[0]]);
            if (area < 0) { /* counter-clockwise in (r, z) */
                int c = el[1];
                el[1] = el[2], el[2] = c, c = el[3], el[3] = el[5], el[5] = c;
            }
            s->region[s->n_elements++] = (unsigned char)region_at(&s->problem, cr, cz);
        }
    }
    for (size_t t = 0; t < n_types; t++)
        gmshFree(etags[t]), gmshFree(enodes[t]);
    gmshFree(types), gmshFree(etags), gmshFree(n_etags), gmshFree(enodes), gmshFree(n_enodes);
    gmshFree(tags), gmshFree(coord), gmshFree(par);
    free(index);
    if (st == FELDS_OK && s->n_elements == 0)
        return felds_error_set(err, FELDS_ERR_NUMERIC, "the mesher made no elements");
    return st == FELDS_OK ? FELDS_OK : felds_error_set(err, st, "out of memory for the mesh");
}

/* Gmsh keeps global state: one mesh at a time in the process, whichever thread asks. The
 * rest of a solve (assembly, CHOLMOD) is the caller's own and runs in parallel. */
static once_flag gmsh_once = ONCE_FLAG_INIT;
static mtx_t gmsh_lock;

static void gmsh_lock_init(void)
{
    mtx_init(&gmsh_lock, mtx_plain);
}

static int mesh_alone(struct felds_fem_solution *s, struct felds_error *err);

static int mesh(struct felds_fem_solution *s, struct felds_error *err)
{
    call_once(&gmsh_once, gmsh_lock_init);
    mtx_lock(&gmsh_lock);
    int st = mesh_alone(s, err);
    mtx_unlock(&gmsh_lock);
    return st;
}

static int mesh_alone(struct felds_fem_solution *s, struct felds_error *err)
{
    const struct felds_fem_problem *p = &s->problem;
    int ierr = 0;
    gmshInitialize(0, NULL, 0, &ierr);
    gmshOptionSetNumber("General.Terminal", 0, &ierr);
    gmshOptionSetNumber("General.Verbosity", 0, &ierr);
    gmshModelAdd("felds", &ierr);
    build_geometry(p, &ierr);
    if (ierr) {
        gmshFinalize(&ierr);
        return felds_error_set(err, FELDS_ERR_INVALID, "the geometry cannot be built (does the "
                                                       "probe touch the magnet?)");
    }
    gmshOptionSetNumber("Mesh.MeshSizeExtendFromBoundary", 0, &ierr);
    gmshOptionSetNumber("Mesh.MeshSizeFromPoints", 0, &ierr);
    gmshOptionSetNumber("Mesh.MeshSizeFromCurvature", 0, &ierr);
    gmshOptionSetNumber("Mesh.Algorithm", 6, &ierr); /* Frontal-Delaunay */
    gmshOptionSetNumber("Mesh.SecondOrderLinear", 1, &ierr);
    gmshOptionSetNumber("General.NumThreads", 1, &ierr);
    size_field(p, p->element_size, s->force_band, &ierr);
    gmshModelMeshGenerate(2, &ierr);
    if (!ierr)
        gmshModelMeshSetOrder(2, &ierr);
    int st = ierr ? felds_error_set(err, FELDS_ERR_NUMERIC, "the mesher failed")
                  : read_mesh(s, err);
    gmshFinalize(&ierr);
    return st;
}

#endif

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

static int cell_of(const struct felds_fem_solution *s, double v, double lo, double hi)
{
    int c = (int)((v - lo) / (hi - lo) * s->grid_n);
    return c < 0 ? 0 : c >= s->grid_n ? s->grid_n - 1 : c;
}

#ifdef FELDS_HAVE_FEM
static int build_grid(struct felds_fem_solution *s)
{
    const int g = s->grid_n = (int)fmax(8, 2 * sqrt((double)s->n_elements));
    double R = domain_radius(&s->problem);
    s->grid_r1 = R, s->grid_z0 = -R, s->grid_z1 = R;
    s->cell_start = calloc((size_t)g * g + 1, sizeof *s->cell_start);
    if (!s->cell_start)
        return FELDS_ERR_NOMEM;
    for (int pass = 0; pass < 2; pass++) { /* count, then fill */
        for (int e = 0; e < s->n_elements; e++) {
            const int *el = s->element + 6 * e;
            double r0 = INFINITY, r1 = -INFINITY, z0 = INFINITY, z1 = -INFINITY;
            for (int k = 0; k < 3; k++) {
                r0 = fmin(r0, s->r[el[k]]), r1 = fmax(r1, s->r[el[k]]);
                z0 = fmin(z0, s->z[el[k]]), z1 = fmax(z1, s->z[el[k]]);
            }
            int i0 = cell_of(s, r0, 0, R), i1 = cell_of(s, r1, 0, R);
            int j0 = cell_of(s, z0, -R, R), j1 = cell_of(s, z1, -R, R);
            for (int j = j0; j <= j1; j++)
                for (int i = i0; i <= i1; i++) {
                    int c = j * g + i;
                    if (pass == 0)
                        s->cell_start[c + 1]++;
                    else
                        s->cell_elements[s->cell_start[c]++] = e;
                }
        }
        if (pass == 0) {
            for (int c = 0; c < g * g; c++)
                s->cell_start[c + 1] += s->cell_start[c];
            s->cell_elements = malloc(((size_t)s->cell_start[g * g] + 1) * sizeof(int));
            if (!s->cell_elements)
                return FELDS_ERR_NOMEM;
        } else { /* the fill advanced every start to the next cell's */
            for (int c = g * g; c > 0; c--)
                s->cell_start[c] = s->cell_start[c - 1];
            s->cell_start[0] = 0;
        }
    }
    return FELDS_OK;
}
#endif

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

/* Quadratic shape functions and their (r, z) gradients at barycentric L on a straight-sided
 * triangle whose corner gradients are gL (gL[k][0] = dL_k/dr, gL[k][1] = dL_k/dz). */
static void shape(const double L[3], double gL[3][2], double N[6], double dN[6][2])
{
    static const int edge[3][2] = {{0, 1}, {1, 2}, {2, 0}};
    for (int k = 0; k < 3; k++) {
        N[k] = L[k] * (2 * L[k] - 1);
        for (int d = 0; d < 2; d++)
            dN[k][d] = (4 * L[k] - 1) * gL[k][d];
        int a = edge[k][0], b = edge[k][1];
        N[3 + k] = 4 * L[a] * L[b];
        for (int d = 0; d < 2; d++)
            dN[3 + k][d] = 4 * (L[a] * gL[b][d] + L[b] * gL[a][d]);
    }
}

/* The corner gradients and the area of element el. */
static double corner_gradients(const struct felds_fem_solution *s, const int *el, double gL[3][2])
{
    double r0 = s->r[el[0]], z0 = s->z[el[0]], r1 = s->r[el[1]], z1 = s->z[el[1]],
           r2 = s->r[el[2]], z2 = s->z[el[2]];
    double det = (r1 - r0) * (z2 - z0) - (r2 - r0) * (z1 - z0);
    gL[1][0] = (z2 - z0) / det, gL[1][1] = -(r2 - r0) / det;
    gL[2][0] = -(z1 - z0) / det, gL[2][1] = (r1 - r0) / det;
    gL[0][0] = -gL[1][0] - gL[2][0], gL[0][1] = -gL[1][1] - gL[2][1];
    return 0.5 * det;
}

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

static const struct felds_bh *material(const struct felds_fem_problem *p, int region)
{
    return region == FELDS_FEM_CORE ? p->core : region == FELDS_FEM_PROBE ? p->sphere : NULL;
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

/* Dunavant's 6-point rule, exact to degree 4 (weights sum to 1). */
static const double quad_L[6][3] = {
    {0.445948490915965, 0.445948490915965, 0.108103018168070},
    {0.445948490915965, 0.108103018168070, 0.445948490915965},
    {0.108103018168070, 0.445948490915965, 0.445948490915965},
    {0.091576213509771, 0.091576213509771, 0.816847572980459},
    {0.091576213509771, 0.816847572980459, 0.091576213509771},
    {0.816847572980459, 0.091576213509771, 0.091576213509771}};
static const double quad_w[6] = {0.223381589678011, 0.223381589678011, 0.223381589678011,
                                 0.109951743655322, 0.109951743655322, 0.109951743655322};

#ifdef FELDS_HAVE_FEM

/* Element e's tangent matrix K (6 x 6) and residual R: the weak form
 * sum_q w r [nu c_i.c_j + 2 nu' (B.c_i)(B.c_j)] - J N_i r, with c_i = curl(N_i phi^). */
static void element_system(const struct felds_fem_solution *s, int e, double current_density,
                           double K[6][6], double R[6])
{
    const int *el = s->element + 6 * e;
    const int region = s->region[e];
    const struct felds_bh *m = material(&s->problem, region);
    double gL[3][2];
    double area = corner_gradients(s, el, gL);
    double J = region == FELDS_FEM_COIL ? current_density : 0;
    memset(K, 0, 36 * sizeof(double));
    memset(R, 0, 6 * sizeof(double));
    for (int q = 0; q < 6; q++) {
        double N[6], dN[6][2], c[6][2], B[2] = {0, 0}, r = 0;
        shape(quad_L[q], gL, N, dN);
        for (int k = 0; k < 3; k++)
            r += quad_L[q][k] * s->r[el[k]];
        for (int i = 0; i < 6; i++) {
            c[i][0] = -dN[i][1];
            c[i][1] = dN[i][0] + N[i] / r;
            B[0] += s->a[el[i]] * c[i][0];
            B[1] += s->a[el[i]] * c[i][1];
        }
        double nu = 1 / FELDS_MU0, dnu = 0;
        if (m)
            reluctivity(m, B[0] * B[0] + B[1] * B[1], &nu, &dnu);
        double w = quad_w[q] * area * r, bc[6];
        for (int i = 0; i < 6; i++) {
            bc[i] = B[0] * c[i][0] + B[1] * c[i][1];
            R[i] += w * (nu * bc[i] - J * N[i]);
        }
        for (int i = 0; i < 6; i++)
            for (int j = 0; j < 6; j++)
                K[i][j] += w * (nu * (c[i][0] * c[j][0] + c[i][1] * c[j][1]) +
                                2 * dnu * bc[i] * bc[j]);
    }
}

/* ---- the outer boundary --------------------------------------------------------------------- */

/* The element edges on the far semicircle: 3 nodes each (ends, middle). */
struct boundary {
    int n, *edge;
};

static int outer_edges(const struct felds_fem_solution *s, struct boundary *b)
{
    double R = domain_radius(&s->problem);
    b->n = 0;
    b->edge = malloc(3 * (size_t)s->n_elements * sizeof *b->edge);
    if (!b->edge)
        return FELDS_ERR_NOMEM;
    static const int ends[3][3] = {{0, 1, 3}, {1, 2, 4}, {2, 0, 5}};
    for (int e = 0; e < s->n_elements; e++) {
        const int *el = s->element + 6 * e;
        for (int k = 0; k < 3; k++) {
            int a = el[ends[k][0]], c = el[ends[k][1]];
            if (hypot(s->r[a], s->z[a]) > R * (1 - 1e-9) &&
                hypot(s->r[c], s->z[c]) > R * (1 - 1e-9) && (s->r[a] > 0 || s->r[c] > 0)) {
                int *ed = b->edge + 3 * b->n++;
                ed[0] = a, ed[1] = c, ed[2] = el[ends[k][2]];
            }
        }
    }
    return FELDS_OK;
}

/* The open-boundary term nu0 / R * integral of A w r dl on edge ed (3-point Gauss). */
static void edge_system(const struct felds_fem_solution *s, const int *ed, double R, double K[3][3],
                        double Rv[3])
{
    static const double t[3] = {0.112701665379258, 0.5, 0.887298334620742};
    static const double w[3] = {5.0 / 18, 8.0 / 18, 5.0 / 18};
    double len = hypot(s->r[ed[1]] - s->r[ed[0]], s->z[ed[1]] - s->z[ed[0]]);
    memset(K, 0, 9 * sizeof(double));
    memset(Rv, 0, 3 * sizeof(double));
    for (int q = 0; q < 3; q++) {
        double N[3] = {(1 - t[q]) * (1 - 2 * t[q]), t[q] * (2 * t[q] - 1), 4 * t[q] * (1 - t[q])};
        double r = (1 - t[q]) * s->r[ed[0]] + t[q] * s->r[ed[1]], a = 0;
        for (int i = 0; i < 3; i++)
            a += N[i] * s->a[ed[i]];
        double f = w[q] * len * r / (FELDS_MU0 * R);
        for (int i = 0; i < 3; i++) {
            Rv[i] += f * a * N[i];
            for (int j = 0; j < 3; j++)
                K[i][j] += f * N[i] * N[j];
        }
    }
}

/* ---- the nonlinear solve -------------------------------------------------------------------- */

struct system {
    int n_free;
    int *dof;  /* per node: its unknown, or -1 on the axis (and the outer boundary in a
                  uniform field) */
    int *slot; /* per element entry (36 each, then 9 per boundary edge): index into the
                  matrix values, or -1 */
    cholmod_sparse *K;
    cholmod_factor *L;
    cholmod_common c;
};

/* The position of (row i, column j), i <= j, in the column-compressed upper triangle. */
static int find_slot(const cholmod_sparse *K, int i, int j)
{
    const int *p = K->p, *rows = K->i;
    int lo = p[j], hi = p[j + 1] - 1;
    while (lo <= hi) {
        int mid = (lo + hi) / 2;
        if (rows[mid] == i)
            return mid;
        if (rows[mid] < i)
            lo = mid + 1;
        else
            hi = mid - 1;
    }
    return -1;
}

static void entry_dofs(const struct system *sys, const int *nodes, int i, int j, int *a, int *b)
{
    int u = sys->dof[nodes[i]], v = sys->dof[nodes[j]];
    *a = u < v ? u : v, *b = u < v ? v : u;
}

/* The matrix pattern (upper triangle) and every element entry's slot in it. */
static int build_pattern(const struct felds_fem_solution *s, const struct boundary *bd,
                         struct system *sys)
{
    size_t n_entries = 36 * (size_t)s->n_elements + 9 * (size_t)bd->n;
    cholmod_triplet *T = cholmod_allocate_triplet(sys->n_free, sys->n_free, n_entries, 1,
                                                  CHOLMOD_REAL, &sys->c);
    sys->slot = malloc(n_entries * sizeof *sys->slot);
    if (!T || !sys->slot) {
        cholmod_free_triplet(&T, &sys->c);
        return FELDS_ERR_NOMEM;
    }
    int *ti = T->i, *tj = T->j;
    double *tx = T->x;
    size_t nz = 0;
    for (int pass = 0; pass < 2; pass++) {
        size_t k = 0;
        for (int e = 0; e < s->n_elements + bd->n; e++) {
            const int *nodes = e < s->n_elements ? s->element + 6 * e : bd->edge + 3 * (e - s->n_elements);
            int m = e < s->n_elements ? 6 : 3;
            for (int i = 0; i < m; i++)
                for (int j = 0; j < m; j++, k++) {
                    int a, b;
                    entry_dofs(sys, nodes, i, j, &a, &b);
                    if (sys->dof[nodes[i]] < 0 || sys->dof[nodes[j]] < 0) {
                        sys->slot[k] = -1;
                    } else if (pass == 0) {
                        ti[nz] = a, tj[nz] = b, tx[nz] = 1, nz++;
                    } else {
                        sys->slot[k] = find_slot(sys->K, a, b);
                    }
                }
        }
        if (pass == 0) {
            T->nnz = nz;
            sys->K = cholmod_triplet_to_sparse(T, nz, &sys->c);
            cholmod_free_triplet(&T, &sys->c);
            if (!sys->K)
                return FELDS_ERR_NOMEM;
        }
    }
    return FELDS_OK;
}

/* Assembles the tangent into sys->K and the residual (free rows) into res; returns |res|. */
static double assemble(const struct felds_fem_solution *s, const struct boundary *bd,
                       struct system *sys, double current_density, double *res)
{
    double *kx = sys->K->x;
    memset(kx, 0, sizeof(double) * ((int *)sys->K->p)[sys->n_free]);
    memset(res, 0, sizeof(double) * (size_t)sys->n_free);
    double R = domain_radius(&s->problem);
    size_t k = 0;
    for (int e = 0; e < s->n_elements + bd->n; e++) {
        double Ke[6][6], Re[6], Kb[3][3], Rb[3];
        const int *nodes;
        int m;
        if (e < s->n_elements) {
            element_system(s, e, current_density, Ke, Re);
            nodes = s->element + 6 * e, m = 6;
        } else {
            nodes = bd->edge + 3 * (e - s->n_elements), m = 3;
            edge_system(s, nodes, R, Kb, Rb);
            for (int i = 0; i < 3; i++) {
                Re[i] = Rb[i];
                for (int j = 0; j < 3; j++)
                    Ke[i][j] = Kb[i][j];
            }
        }
        for (int i = 0; i < m; i++) {
            int u = sys->dof[nodes[i]];
            if (u >= 0)
                res[u] += Re[i];
            for (int j = 0; j < m; j++, k++)
                if (sys->slot[k] >= 0 && sys->dof[nodes[i]] <= sys->dof[nodes[j]])
                    kx[sys->slot[k]] += Ke[i][j];
        }
    }
    double norm = 0;
    for (int i = 0; i < sys->n_free; i++)
        norm += res[i] * res[i];
    return sqrt(norm);
}

static int all_linear(const struct felds_fem_problem *p)
{
    return (!p->has_core || p->core->n == 0) && (!p->has_sphere || p->sphere->n == 0);
}

/* Newton's method on the residual, each step by a Cholesky factorisation of the tangent
 * (symbolic once), halving the step while it does not lower the residual. */
static int newton(struct felds_fem_solution *s, struct system *sys, const struct boundary *bd,
                  struct felds_error *err)
{
    const struct felds_fem_problem *p = &s->problem;
    double Jc = p->coil_length > 0
                    ? p->ampere_turns / ((p->coil_r_outer - p->coil_r_inner) * p->coil_length)
                    : 0;
    const int n = sys->n_free;
    cholmod_dense *rhs = cholmod_zeros(n, 1, CHOLMOD_REAL, &sys->c), *step = NULL;
    double *a0 = malloc((size_t)s->n_nodes * sizeof *a0);
    if (!rhs || !a0) {
        cholmod_free_dense(&rhs, &sys->c);
        free(a0);
        return felds_error_set(err, FELDS_ERR_NOMEM, "out of memory for the solve");
    }
    double *res = rhs->x;
    double norm = assemble(s, bd, sys, Jc, res), first = norm;
    int st = FELDS_OK, linear = all_linear(p);
    s->newton_iterations = 0;
    if (first == 0 && Jc != 0 && p->uniform_bz == 0)
        st = felds_error_set(err, FELDS_ERR_NUMERIC,
                             "the coil's current reached no element of the mesh (a model far "
                             "larger than its coil?): no field to solve for");
    sys->L = cholmod_analyze(sys->K, &sys->c);
    while (st == FELDS_OK && norm > 1e-10 * first && first > 0) {
        if (s->newton_iterations == (linear ? 1 : 60)) {
            st = felds_error_set(err, FELDS_ERR_NUMERIC,
                                 "Newton's method did not converge (residual %.2g after %d "
                                 "steps)",
                                 norm / first, s->newton_iterations);
            break;
        }
        if (!sys->L || !cholmod_factorize(sys->K, sys->L, &sys->c) ||
            sys->c.status != CHOLMOD_OK) {
            st = felds_error_set(err, FELDS_ERR_NUMERIC, "the tangent matrix is not positive "
                                                         "definite");
            break;
        }
        cholmod_free_dense(&step, &sys->c);
        step = cholmod_solve(CHOLMOD_A, sys->L, rhs, &sys->c);
        if (!step) {
            st = felds_error_set(err, FELDS_ERR_NOMEM, "out of memory for the solve");
            break;
        }
        memcpy(a0, s->a, (size_t)s->n_nodes * sizeof *a0);
        const double *d = step->x;
        double alpha = 1, trial = INFINITY;
        for (int halvings = 0; halvings < 8; halvings++, alpha *= 0.5) {
            for (int k = 0; k < s->n_nodes; k++)
                if (sys->dof[k] >= 0)
                    s->a[k] = a0[k] - alpha * d[sys->dof[k]];
            trial = assemble(s, bd, sys, Jc, res);
            if (linear || trial < norm)
                break;
        }
        norm = trial;
        s->newton_iterations++;
    }
    s->residual = first > 0 ? norm / first : 0;
    cholmod_free_dense(&step, &sys->c);
    cholmod_free_dense(&rhs, &sys->c);
    free(a0);
    return st;
}

/* The unknowns: every node but those on the axis (A = 0) and, in a uniform applied field,
 * those of the outer boundary's edges (A = B r / 2; the edges' middle nodes lie on chords,
 * inside the far radius). */
static int number_unknowns(struct felds_fem_solution *s, const struct boundary *bd,
                           struct system *sys)
{
    double axis = 1e-9 * domain_radius(&s->problem), b = s->problem.uniform_bz;
    sys->dof = malloc((size_t)s->n_nodes * sizeof *sys->dof);
    if (!sys->dof)
        return FELDS_ERR_NOMEM;
    for (int k = 0; k < s->n_nodes; k++)
        sys->dof[k] = s->r[k] < axis ? -1 : 0, s->a[k] = 0;
    for (int e = 0; b != 0 && e < 3 * bd->n; e++) {
        int k = bd->edge[e];
        sys->dof[k] = -1, s->a[k] = 0.5 * b * s->r[k];
    }
    sys->n_free = 0;
    for (int k = 0; k < s->n_nodes; k++)
        if (sys->dof[k] == 0)
            sys->dof[k] = sys->n_free++;
    return FELDS_OK;
}

static int check_problem(const struct felds_fem_problem *p, struct felds_error *err)
{
    if (!(p->element_size > 0))
        return felds_error_set(err, FELDS_ERR_INVALID, "the element size must be > 0");
    if (p->coil_length > 0 && !(p->coil_r_outer > p->coil_r_inner && p->coil_r_inner >= 0))
        return felds_error_set(err, FELDS_ERR_INVALID, "the coil needs r_outer > r_inner >= 0");
    if (p->has_core && !(p->core_radius > p->coil_r_outer && p->core_height > p->coil_length))
        return felds_error_set(err, FELDS_ERR_INVALID,
                               "the core must enclose the coil: core radius > coil r_outer and "
                               "core height > coil length");
    if (p->has_sphere && !(p->sphere_radius > 0 && p->sphere_shell < p->sphere_radius))
        return felds_error_set(err, FELDS_ERR_INVALID, "the probe needs radius > shell >= 0");
    if (p->has_sphere && (p->has_core || p->coil_length > 0) &&
        !(p->sphere_z - p->sphere_radius >= 5e-5))
        return felds_error_set(err, FELDS_ERR_RANGE,
                               "the probe must be at least 0.05 mm from the face (the mesh "
                               "resolves the gap)");
    if (p->domain_radius > 0 && p->domain_radius < 2 * extent(p))
        return felds_error_set(err, FELDS_ERR_INVALID,
                               "the domain radius must be at least twice the model's extent");
    /* beyond this the mesher runs out of precision or memory (and Gmsh aborts the process
     * with an exception that no caller can catch): refuse it before meshing */
    double span = fmax(extent(p), 0.1 * domain_radius(p)) / p->element_size;
    if (!(span <= FEM_MAX_SPAN))
        return felds_error_set(err, FELDS_ERR_RANGE,
                               "the model spans %.3g elements of %g m (the magnet and the probe "
                               "with its gap, or a tenth of the domain; at most %d): a coarser "
                               "mesh or a smaller model",
                               span, p->element_size, FEM_MAX_SPAN);
    return FELDS_OK;
}

int felds_fem_solve(const struct felds_fem_problem *p, struct felds_fem_solution *s,
                    struct felds_error *err)
{
    memset(s, 0, sizeof *s);
    int st = check_problem(p, err);
    if (st != FELDS_OK)
        return st;
    s->problem = *p;
    double gap = probe_gap(p);
    s->force_band = p->has_sphere ? (gap > 0 ? fmin(0.5 * gap, 0.25 * p->sphere_radius)
                                             : 0.25 * p->sphere_radius)
                                  : 0;
    double t0 = felds_seconds_now();
    if ((st = mesh(s, err)) != FELDS_OK) {
        felds_fem_free(s);
        return st;
    }
    s->mesh_s = felds_seconds_now() - t0;
    t0 = felds_seconds_now();
    struct system sys = {0};
    struct boundary bd = {0};
    cholmod_start(&sys.c);
    sys.c.print = 0;
    sys.c.supernodal = CHOLMOD_SIMPLICIAL;
    if (outer_edges(s, &bd) || number_unknowns(s, &bd, &sys) || build_grid(s))
        st = felds_error_set(err, FELDS_ERR_NOMEM, "out of memory for the FEM system");
    if (p->uniform_bz != 0)
        bd.n = 0; /* held, not open */
    if (st == FELDS_OK && build_pattern(s, &bd, &sys))
        st = felds_error_set(err, FELDS_ERR_NOMEM, "out of memory for the FEM system");
    if (st == FELDS_OK)
        st = newton(s, &sys, &bd, err);
    cholmod_free_factor(&sys.L, &sys.c);
    cholmod_free_sparse(&sys.K, &sys.c);
    cholmod_finish(&sys.c);
    free(sys.dof);
    free(sys.slot);
    free(bd.edge);
    s->solve_s = felds_seconds_now() - t0;
    if (st != FELDS_OK)
        felds_fem_free(s);
    return st;
}
#else
int felds_fem_solve(const struct felds_fem_problem *p, struct felds_fem_solution *s,
                    struct felds_error *err)
{
    (void)p;
    memset(s, 0, sizeof *s);
    return felds_error_set(err, FELDS_ERR_UNSUPPORTED,
                           "felds was built without the FEM (Gmsh and CHOLMOD: -DFELDS_FEM=ON)");
}
#endif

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
    double slot = FELDS_PI * (g->r_outer * g->r_outer - g->r_inner * g->r_inner) * g->length;
    m->copper_mass = 8960 * g->fill * slot;
    if (cfg->magnet.model == FELDS_MAGNET_POT_CORE) {
        const struct felds_core *c = &cfg->magnet.core;
        p->has_core = 1, p->core_pole = c->pole != 0;
        p->core_radius = c->radius, p->core_height = c->height;
        if ((st = core_curve(cfg, &m->core, err)) != FELDS_OK)
            return st;
        p->core = &m->core;
        double pole = p->core_pole ? 0 : FELDS_PI * g->r_inner * g->r_inner * g->length;
        m->iron_mass = c->density * (FELDS_PI * c->radius * c->radius * c->height - slot - pole);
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
    if (st == FELDS_OK && (st = felds_fem_solve(&m.problem, &s, err)) == FELDS_OK) {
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
    st = felds_fem_solve(&m.problem, &s, err);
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
    if ((st = felds_fem_solve(&m.problem, &s, err)) == FELDS_OK) {
        *out = (struct felds_fem_axial_force){felds_fem_force(&s), s.n_nodes, s.newton_iterations,
                                              m.iron_mass, m.copper_mass};
        felds_fem_free(&s);
    }
    felds_fem_model_free(&m);
    return st;
}
