/* felds — the FEM's element maths, shared by the core (fem.c: fields and forces on a
 * solution) and the FEM module (mod_fem.c: assembly and Newton). Not installed. */
#ifndef FELDS_FEM_ELEMENT_H
#define FELDS_FEM_ELEMENT_H

#include "felds/constants.h"
#include "felds/fem.h"

#include <math.h>

/* The interval k with b[k] <= x < b[k+1] (x within the table). */
static inline int interval(const double *b, int n, double x)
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
static inline void bh_eval(const struct felds_bh *m, double b, double *h, double *dh)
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

/* The reluctivity nu = H/B at |B|^2 = b2 and its derivative d nu / d(b2), which Newton's
 * method needs: d nu / d(B^2) = (H' B - H) / (2 B^3). */
static inline void reluctivity(const struct felds_bh *m, double b2, double *nu, double *dnu)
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

static inline int cell_of(const struct felds_fem_solution *s, double v, double lo, double hi)
{
    int c = (int)((v - lo) / (hi - lo) * s->grid_n);
    return c < 0 ? 0 : c >= s->grid_n ? s->grid_n - 1 : c;
}

/* Quadratic shape functions and their (r, z) gradients at barycentric L on a straight-sided
 * triangle whose corner gradients are gL (gL[k][0] = dL_k/dr, gL[k][1] = dL_k/dz). */
static inline void shape(const double L[3], double gL[3][2], double N[6], double dN[6][2])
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
static inline double corner_gradients(const struct felds_fem_solution *s, const int *el,
                                      double gL[3][2])
{
    double r0 = s->r[el[0]], z0 = s->z[el[0]], r1 = s->r[el[1]], z1 = s->z[el[1]], r2 = s->r[el[2]],
           z2 = s->z[el[2]];
    double det = (r1 - r0) * (z2 - z0) - (r2 - r0) * (z1 - z0);
    gL[1][0] = (z2 - z0) / det, gL[1][1] = -(r2 - r0) / det;
    gL[2][0] = -(z1 - z0) / det, gL[2][1] = (r1 - r0) / det;
    gL[0][0] = -gL[1][0] - gL[2][0], gL[0][1] = -gL[1][1] - gL[2][1];
    return 0.5 * det;
}

static inline const struct felds_bh *material(const struct felds_fem_problem *p, int region)
{
    return region == FELDS_FEM_CORE ? p->core : region == FELDS_FEM_PROBE ? p->sphere : NULL;
}

/* Dunavant's 6-point rule, exact to degree 4 (weights sum to 1). */
static const double quad_L[6][3] = {{0.445948490915965, 0.445948490915965, 0.108103018168070},
                                    {0.445948490915965, 0.108103018168070, 0.445948490915965},
                                    {0.108103018168070, 0.445948490915965, 0.445948490915965},
                                    {0.091576213509771, 0.091576213509771, 0.816847572980459},
                                    {0.091576213509771, 0.816847572980459, 0.091576213509771},
                                    {0.816847572980459, 0.091576213509771, 0.091576213509771}};
static const double quad_w[6] = {0.223381589678011, 0.223381589678011, 0.223381589678011,
                                 0.109951743655322, 0.109951743655322, 0.109951743655322};

#endif
