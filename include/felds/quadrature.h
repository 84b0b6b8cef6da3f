/* felds — Gauss–Legendre quadrature rules. */
#ifndef FELDS_QUADRATURE_H
#define FELDS_QUADRATURE_H

#include "felds/export.h"

FELDS_BEGIN_DECLS

/* Nodes x[i] and weights w[i] (i < n) of the n-point Gauss–Legendre rule on [-1, 1], n >= 1,
 * found by Newton's method on the Legendre recurrence (accurate to a few ulp). The caller
 * owns x and w. */
void felds_gauss_legendre(int n, double *x, double *w);

/* The shared rule of order FELDS_GL_ORDERS[i] (8, 16, 32, 64), computed on first use
 * (thread-safe); pointers to static storage. */
#define FELDS_GL_RULES 4
struct felds_gl_rule {
    int n;
    const double *x, *w;
};
const struct felds_gl_rule *felds_gl_rule(int index);

FELDS_END_DECLS

#endif
