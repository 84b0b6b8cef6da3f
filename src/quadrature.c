/* felds — Gauss–Legendre rules. */
#include "felds/quadrature.h"
#include "felds/constants.h"

#include <math.h>
#include <threads.h>

/* P_n(t) and P_n'(t) by the three-term recurrence. */
static double legendre(int n, double t, double *derivative)
{
    double p0 = 1.0, p1 = t;
    for (int k = 2; k <= n; k++) {
        double p2 = ((2.0 * k - 1.0) * t * p1 - (k - 1.0) * p0) / k;
        p0 = p1;
        p1 = p2;
    }
    *derivative = n * (t * p1 - p0) / (t * t - 1.0);
    return p1;
}

void felds_gauss_legendre(int n, double *x, double *w)
{
    for (int i = 0; i < (n + 1) / 2; i++) {
        /* Tricomi's estimate of the i-th largest root, then Newton */
        double t = cos(FELDS_PI * (i + 0.75) / (n + 0.5)), dp;
        for (int it = 0; it < 100; it++) {
            double dt = legendre(n, t, &dp) / dp;
            t -= dt;
            if (fabs(dt) < 1e-16)
                break;
        }
        legendre(n, t, &dp);
        x[i] = t;
        x[n - 1 - i] = -t;
        w[i] = w[n - 1 - i] = 2.0 / ((1.0 - t * t) * dp * dp);
    }
    if (n % 2 == 1)
        x[n / 2] = 0.0;
}

static const int orders[FELDS_GL_RULES] = {8, 16, 32, 64};
static double nodes[8 + 16 + 32 + 64], weights[8 + 16 + 32 + 64];
static struct felds_gl_rule rules[FELDS_GL_RULES];
static once_flag rules_once = ONCE_FLAG_INIT;

static void build_rules(void)
{
    int offset = 0;
    for (int i = 0; i < FELDS_GL_RULES; i++) {
        felds_gauss_legendre(orders[i], nodes + offset, weights + offset);
        rules[i] = (struct felds_gl_rule){orders[i], nodes + offset, weights + offset};
        offset += orders[i];
    }
}

const struct felds_gl_rule *felds_gl_rule(int index)
{
    call_once(&rules_once, build_rules);
    if (index < 0)
        index = 0;
    if (index >= FELDS_GL_RULES)
        index = FELDS_GL_RULES - 1;
    return &rules[index];
}
