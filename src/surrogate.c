/* felds — Chebyshev stand-ins for axisymmetric source fields. */
#include "felds/surrogate.h"
#include "felds/constants.h"

#include <math.h>
#include <stdatomic.h>
#include <stdlib.h>
#include <string.h>
#ifdef _OPENMP
#include <omp.h>
#endif

#define ORDER 14 /* Chebyshev points per direction in a patch */
#define MAX_DEPTH 10
#define MAX_PATCHES 20000 /* beyond this, patches are left exact rather than refined */
#define TOL_FLOOR 1e-13   /* what the coefficients' rounding allows */

struct patch {
    double r0, r1, z0, z1;
    int child; /* index of the first of four children, or -1 for a leaf */
    int coef;  /* leaf: offset of its 2 ORDER^2 coefficients, or -1 when kept exact */
};

struct felds_surrogate {
    struct felds_source source; /* a copy, with no surrogate of its own */
    double r0, r1, z0, z1;      /* the region */
    int nr, nz;                 /* root patches */
    struct patch *patches;
    int npatches, cap_patches;
    double *coef;
    int ncoef, cap_coef;
    int exact;
    /* a root's tree built on its own (build_in_parallel): the patches all trees have made
     * together, and 1 once they would pass MAX_PATCHES (then the build is made serially) */
    atomic_int *made, *over;
};

static int grow(void **p, int *cap, int need, size_t size)
{
    if (need <= *cap)
        return 1;
    int n = *cap ? *cap : 64;
    while (n < need)
        n *= 2;
    void *q = realloc(*p, (size_t)n * size);
    if (!q)
        return 0;
    *p = q;
    *cap = n;
    return 1;
}

static void exact_field(const struct felds_source *s, double rho, double z, double *br, double *bz)
{
    if (s->kind == FELDS_SOURCE_LOOP)
        felds_loop_field_cyl(s->radius, s->current, rho, z, br, bz);
    else
        felds_coil_field_cyl(s->r_inner, s->r_outer, s->length, s->turns, s->current, rho, z, br,
                             bz);
}

/* Does the patch touch the winding (or the loop's wire), where the field is not smooth? */
static int touches_winding(const struct felds_source *s, const struct patch *p)
{
    double a, b, h;
    if (s->kind == FELDS_SOURCE_LOOP)
        a = b = s->radius, h = 0;
    else
        a = s->r_inner, b = s->r_outer, h = 0.5 * s->length;
    double m = 1e-9 * (1.0 + b + h);
    return p->r1 >= a - m && p->r0 <= b + m && p->z1 >= -h - m && p->z0 <= h + m;
}

static double node(int k)
{
    return cos(FELDS_PI * (k + 0.5) / ORDER);
}

/* Fits a patch: values at the Chebyshev points, coefficients by the discrete cosine sums. */
static int fit(struct felds_surrogate *sur, struct patch *p, double tol)
{
    double v[2][ORDER][ORDER], t[ORDER][ORDER], scale = 0;
    for (int i = 0; i < ORDER; i++)
        for (int k = 0; k < ORDER; k++)
            t[i][k] = cos(i * FELDS_PI * (k + 0.5) / ORDER);
    for (int k = 0; k < ORDER; k++)
        for (int l = 0; l < ORDER; l++) {
            double r = 0.5 * (p->r0 + p->r1) + 0.5 * (p->r1 - p->r0) * node(k);
            double z = 0.5 * (p->z0 + p->z1) + 0.5 * (p->z1 - p->z0) * node(l);
            exact_field(&sur->source, r, z, &v[0][k][l], &v[1][k][l]);
            scale = fmax(scale, hypot(v[0][k][l], v[1][k][l]));
        }
    if (!grow((void **)&sur->coef, &sur->cap_coef, sur->ncoef + 2 * ORDER * ORDER,
              sizeof *sur->coef))
        return -1;
    double *c = sur->coef + sur->ncoef, tail = 0;
    for (int q = 0; q < 2; q++)
        for (int i = 0; i < ORDER; i++)
            for (int j = 0; j < ORDER; j++) {
                double sum = 0;
                for (int k = 0; k < ORDER; k++) {
                    double row = 0;
                    for (int l = 0; l < ORDER; l++)
                        row += v[q][k][l] * t[j][l];
                    sum += row * t[i][k];
                }
                sum *= (i ? 2.0 : 1.0) * (j ? 2.0 : 1.0) / (ORDER * ORDER);
                c[(q * ORDER + j) * ORDER + i] = sum; /* by j, then i: see evaluate */
                if (i >= ORDER - 2 || j >= ORDER - 2)
                    tail = fmax(tail, fabs(sum));
            }
    if (!(tail <= tol * scale))
        return 0;
    p->coef = sur->ncoef;
    sur->ncoef += 2 * ORDER * ORDER;
    return 1;
}

static int refine(struct felds_surrogate *sur, int index, int depth, double tol)
{
    struct patch p = sur->patches[index];
    p.child = -1;
    p.coef = -1;
    int ok = 0;
    if (!touches_winding(&sur->source, &p)) {
        ok = fit(sur, &p, tol);
        if (ok < 0)
            return -1;
    }
    int split = !ok && depth < MAX_DEPTH && !(touches_winding(&sur->source, &p) && depth >= 6);
    int full = split && !sur->made && sur->npatches + 4 > MAX_PATCHES;
    if (split && sur->made && atomic_fetch_add(sur->made, 4) + 4 > MAX_PATCHES) {
        atomic_store(sur->over, 1); /* the serial build would meet its limit: it decides */
        return -2;
    }
    if (!split || full) {
        sur->exact += !ok;
        sur->patches[index] = p;
        return 0;
    }
    if (!grow((void **)&sur->patches, &sur->cap_patches, sur->npatches + 4, sizeof *sur->patches))
        return -1;
    int first = sur->npatches;
    sur->npatches += 4;
    double rm = 0.5 * (p.r0 + p.r1), zm = 0.5 * (p.z0 + p.z1);
    for (int c = 0; c < 4; c++) {
        struct patch *q = &sur->patches[first + c];
        q->r0 = c & 1 ? rm : p.r0, q->r1 = c & 1 ? p.r1 : rm;
        q->z0 = c & 2 ? zm : p.z0, q->z1 = c & 2 ? p.z1 : zm;
    }
    p.child = first;
    sur->patches[index] = p;
    for (int c = 0; c < 4; c++) {
        int st = refine(sur, first + c, depth + 1, tol);
        if (st < 0)
            return st;
    }
    return 0;
}

static void part_free(struct felds_surrogate *part)
{
    free(part->patches);
    free(part->coef);
}

/* Appends root i's tree, built on its own in part (its root first, then its patches in the
 * order the serial build appends them), to sur: the same patches and coefficients. */
static int append_tree(struct felds_surrogate *sur, int i, const struct felds_surrogate *part)
{
    int at = sur->npatches, from = sur->ncoef;
    if (!grow((void **)&sur->patches, &sur->cap_patches, at + part->npatches - 1,
              sizeof *sur->patches) ||
        !grow((void **)&sur->coef, &sur->cap_coef, from + part->ncoef, sizeof *sur->coef))
        return -1;
    for (int k = 0; k < part->npatches; k++) {
        struct patch q = part->patches[k];
        q.child = q.child >= 0 ? at + q.child - 1 : -1;
        q.coef = q.coef >= 0 ? from + q.coef : -1;
        sur->patches[k ? at + k - 1 : i] = q;
    }
    if (part->ncoef) /* none where the whole root lies in the winding */
        memcpy(sur->coef + from, part->coef, sizeof *sur->coef * (size_t)part->ncoef);
    sur->npatches += part->npatches - 1, sur->ncoef += part->ncoef, sur->exact += part->exact;
    return 0;
}

/* The roots' trees on every thread, joined in order: the serial build's stand-in, bit for
 * bit, as long as it stays within MAX_PATCHES; 1 (nothing built) when it would not, -1 out
 * of memory. */
static int build_in_parallel(struct felds_surrogate *sur, int roots, double tol)
{
    struct felds_surrogate *part = calloc((size_t)roots, sizeof *part);
    atomic_int made = roots, over = 0, failed = 0;
    if (!part)
        return -1;
#ifdef _OPENMP
#pragma omp parallel for schedule(dynamic, 1)
#endif
    for (int i = 0; i < roots; i++) {
        struct felds_surrogate *q = &part[i];
        q->source = sur->source, q->made = &made, q->over = &over;
        if (atomic_load(&over) || atomic_load(&failed))
            continue;
        if (!grow((void **)&q->patches, &q->cap_patches, 1, sizeof *q->patches)) {
            atomic_store(&failed, 1);
            continue;
        }
        q->patches[0] = sur->patches[i], q->npatches = 1;
        if (refine(q, 0, 0, tol) == -1)
            atomic_store(&failed, 1);
    }
    int st = atomic_load(&failed) ? -1 : atomic_load(&over) ? 1 : 0;
    for (int i = 0; i < roots; i++) {
        if (st == 0 && append_tree(sur, i, &part[i]) < 0)
            st = -1;
        part_free(&part[i]);
    }
    free(part);
    return st;
}

int felds_surrogate_build(const struct felds_source *s, double rho_max, double z_min, double z_max,
                          double tol, struct felds_surrogate **out, struct felds_error *err)
{
    *out = NULL;
    if (s->kind == FELDS_SOURCE_POLYLINE)
        return felds_error_set(err, FELDS_ERR_INVALID, "a polyline is not axisymmetric");
    if (!(rho_max > 0) || !(z_max > z_min) || !(tol > 0))
        return felds_error_set(err, FELDS_ERR_INVALID, "a surrogate needs a region and tol > 0");
    struct felds_surrogate *sur = calloc(1, sizeof *sur);
    if (!sur)
        return felds_error_set(err, FELDS_ERR_NOMEM, "out of memory");
    sur->source = *s;
    sur->source.surrogate = NULL;
    tol = fmax(tol, TOL_FLOOR);
    /* root patches about as large as the winding's cross-section */
    double size =
        s->kind == FELDS_SOURCE_COIL ? fmax(s->r_outer - s->r_inner, s->length) : 0.5 * s->radius;
    sur->nr = (int)ceil(rho_max / size), sur->nz = (int)ceil((z_max - z_min) / size);
    sur->nr = sur->nr < 1 ? 1 : (sur->nr > 64 ? 64 : sur->nr);
    sur->nz = sur->nz < 1 ? 1 : (sur->nz > 64 ? 64 : sur->nz);
    sur->r0 = 0, sur->r1 = rho_max, sur->z0 = z_min, sur->z1 = z_max;
    int roots = sur->nr * sur->nz, st = FELDS_OK;
    if (!grow((void **)&sur->patches, &sur->cap_patches, roots, sizeof *sur->patches))
        st = FELDS_ERR_NOMEM;
    else
        sur->npatches = roots;
    double dr = rho_max / sur->nr, dz = (z_max - z_min) / sur->nz;
    for (int i = 0; st == FELDS_OK && i < roots; i++) {
        struct patch *p = &sur->patches[i];
        int ir = i % sur->nr, iz = i / sur->nr;
        p->r0 = ir * dr, p->r1 = (ir + 1) * dr, p->z0 = z_min + iz * dz, p->z1 = p->z0 + dz;
    }
    int parallel = st == FELDS_OK ? build_in_parallel(sur, roots, tol) : 0;
    if (parallel < 0)
        st = FELDS_ERR_NOMEM;
    for (int i = 0; st == FELDS_OK && parallel > 0 && i < roots; i++)
        if (refine(sur, i, 0, tol) < 0)
            st = FELDS_ERR_NOMEM;
    if (st != FELDS_OK) {
        felds_surrogate_free(sur);
        return felds_error_set(err, st, "out of memory building the field's stand-in");
    }
    *out = sur;
    return FELDS_OK;
}

void felds_surrogate_free(struct felds_surrogate *sur)
{
    if (!sur)
        return;
    free(sur->patches);
    free(sur->coef);
    free(sur);
}

void felds_surrogate_stats(const struct felds_surrogate *sur, int *patches, int *exact)
{
    *patches = sur->ncoef / (2 * ORDER * ORDER);
    *exact = sur->exact;
}

/* T_0..T_(ORDER-1) at x by the recurrence. */
static void chebyshev(double x, double *t)
{
    t[0] = 1.0;
    t[1] = x;
    for (int k = 2; k < ORDER; k++)
        t[k] = 2.0 * x * t[k - 1] - t[k - 2];
}

/* sum_ij c_ij T_i(x) T_j(y) for both components at once, rather than Clenshaw's dependent
 * chain. The coefficients are stored by j, then i, so that the inner sums s_i = sum_j c_ij
 * T_j(y) run across i in contiguous memory (vectorised), each still summed in the order of
 * j: the same numbers, bit for bit, as a sum row by row. */
static void evaluate(const double *c, double x, double y, double *first, double *second)
{
    double tx[ORDER], ty[ORDER], s1[ORDER] = {0}, s2[ORDER] = {0}, a = 0, b = 0;
    chebyshev(x, tx);
    chebyshev(y, ty);
    for (int j = 0; j < ORDER; j++) {
        const double *r1 = c + j * ORDER, *r2 = c + (ORDER + j) * ORDER;
        for (int i = 0; i < ORDER; i++)
            s1[i] += r1[i] * ty[j], s2[i] += r2[i] * ty[j];
    }
    for (int i = 0; i < ORDER; i++) {
        a += tx[i] * s1[i];
        b += tx[i] * s2[i];
    }
    *first = a;
    *second = b;
}

int felds_surrogate_eval(const struct felds_surrogate *sur, double rho, double z, double *b_rho,
                         double *b_z)
{
    if (!(rho >= sur->r0 && rho <= sur->r1 && z >= sur->z0 && z <= sur->z1))
        return 0;
    int ir = (int)((rho - sur->r0) / (sur->r1 - sur->r0) * sur->nr);
    int iz = (int)((z - sur->z0) / (sur->z1 - sur->z0) * sur->nz);
    ir = ir >= sur->nr ? sur->nr - 1 : ir;
    iz = iz >= sur->nz ? sur->nz - 1 : iz;
    const struct patch *p = &sur->patches[iz * sur->nr + ir];
    while (p->child >= 0) {
        double rm = 0.5 * (p->r0 + p->r1), zm = 0.5 * (p->z0 + p->z1);
        p = &sur->patches[p->child + (rho >= rm) + 2 * (z >= zm)];
    }
    if (p->coef < 0)
        return 0;
    double x = (2 * rho - p->r0 - p->r1) / (p->r1 - p->r0);
    double y = (2 * z - p->z0 - p->z1) / (p->z1 - p->z0);
    evaluate(sur->coef + p->coef, x, y, b_rho, b_z);
    return 1;
}
