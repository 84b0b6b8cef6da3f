/* felds — the FEM module: meshing by Gmsh, assembly, and Newton's method on CHOLMOD's sparse
 * Cholesky factorisation (docs/fem.md). Loaded on demand by fem.c (felds/module.h), so that
 * only a solve loads Gmsh and CHOLMOD. */
#include "felds/fem.h"
#include "felds/constants.h"
#include "felds/status.h"

#include "fem_element.h"
#include "internal.h"

#include <cholmod.h>
#include <gmshc.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <threads.h>

FELDS_BEGIN_DECLS
int felds_fem_module_solve(const struct felds_fem_problem *p, struct felds_fem_solution *s,
                           struct felds_error *err);
FELDS_END_DECLS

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

int felds_fem_module_solve(const struct felds_fem_problem *p, struct felds_fem_solution *s,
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
