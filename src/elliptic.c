/* felds — Bulirsch's cel. */
#include "felds/elliptic.h"

#include <math.h>

#define HALF_PI 1.57079632679489661923
/* Gauss's transformation converges quadratically: once two successive means agree to
 * sqrt(epsilon), the result is exact to epsilon. */
#define CEL_TOLERANCE 1.5e-8

/* The iteration proper, from a state (a, b, p, em, e, g). */
static double iterate(double qc, double a, double b, double p, double em, double e, double g)
{
    while (fabs(g - qc) > g * CEL_TOLERANCE) {
        qc = 2.0 * sqrt(e);
        e = qc * em;
        double f = a;
        a += b / p;
        g = e / p;
        b = 2.0 * (b + f * g);
        p += g;
        g = em;
        em += qc;
    }
    return HALF_PI * (b + a * em) / (em * (em + p));
}

double felds_cel(double kc, double p, double c, double s)
{
    if (kc == 0.0)
        return NAN;
    double qc = fabs(kc), a = c, b = s, e = qc, em = 1.0;
    if (p > 0.0) {
        p = sqrt(p);
        b /= p;
    } else {
        double f = qc * qc, q = 1.0 - f, g = 1.0 - p;
        f -= p;
        q *= b - a * p;
        p = sqrt(f / g);
        a = (a - b) / g;
        b = -q / (g * g * p) + a * p;
    }
    /* first step, then the common iteration */
    double f = a;
    a += b / p;
    double g = e / p;
    b = 2.0 * (b + f * g);
    p += g;
    g = em;
    em += qc;
    return iterate(qc, a, b, p, em, e, g);
}

/* After the first step of cel(kc, 1, c, s), p equals em and stays equal to it (p + e/p =
 * em + qc whenever e = qc em), so each step needs one square root and one division, which
 * the processor overlaps, instead of a chain of two divisions. */
double felds_cel_continued(double kc, double c1, double s1)
{
    double r, unused;
    felds_cel_continued2(kc, c1, s1, 0.0, 0.0, &r, &unused);
    return r;
}

void felds_cel_continued2(double kc, double c1, double s1, double c2, double s2, double *r1,
                          double *r2)
{
    double qc = fabs(kc), em = 1.0 + qc, e = qc, g = 1.0;
    double a1 = c1, b1 = s1, a2 = c2, b2 = s2;
    while (fabs(g - qc) > g * CEL_TOLERANCE) {
        double inv = 1.0 / em;
        qc = 2.0 * sqrt(e);
        e = qc * em;
        double f1 = a1, f2 = a2;
        a1 += b1 * inv;
        a2 += b2 * inv;
        b1 = 2.0 * (b1 + f1 * qc);
        b2 = 2.0 * (b2 + f2 * qc);
        g = em;
        em += qc;
    }
    double den = HALF_PI / (2.0 * em * em);
    *r1 = (b1 + a1 * em) * den;
    *r2 = (b2 + a2 * em) * den;
}
