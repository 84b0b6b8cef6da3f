/* felds — Dormand–Prince 5(4) with dense output and events. */
#include "felds/ode.h"

#include <math.h>
#include <string.h>

/* The Butcher tableau of DOPRI5 and its dense-output weights (Hairer & Wanner's dopri5). */
static const double c2 = 1.0 / 5, c3 = 3.0 / 10, c4 = 4.0 / 5, c5 = 8.0 / 9;
static const double a21 = 1.0 / 5, a31 = 3.0 / 40, a32 = 9.0 / 40, a41 = 44.0 / 45,
                    a42 = -56.0 / 15, a43 = 32.0 / 9, a51 = 19372.0 / 6561, a52 = -25360.0 / 2187,
                    a53 = 64448.0 / 6561, a54 = -212.0 / 729, a61 = 9017.0 / 3168,
                    a62 = -355.0 / 33, a63 = 46732.0 / 5247, a64 = 49.0 / 176,
                    a65 = -5103.0 / 18656, a71 = 35.0 / 384, a73 = 500.0 / 1113, a74 = 125.0 / 192,
                    a75 = -2187.0 / 6784, a76 = 11.0 / 84;
static const double e1 = 71.0 / 57600, e3 = -71.0 / 16695, e4 = 71.0 / 1920, e5 = -17253.0 / 339200,
                    e6 = 22.0 / 525, e7 = -1.0 / 40;
static const double d1 = -12715105075.0 / 11282082432, d3 = 87487479700.0 / 32700410799,
                    d4 = -10690763975.0 / 1880347072, d5 = 701980252875.0 / 199316789632,
                    d6 = -1453857185.0 / 822651844, d7 = 69997945.0 / 29380423;

void felds_ode_dense_eval(const struct felds_ode_dense *d, double t, double *y)
{
    double h = d->t1 - d->t0, s = h != 0 ? (t - d->t0) / h : 0.0, s1 = 1.0 - s;
    for (int i = 0; i < d->n; i++)
        y[i] =
            d->r[0][i] + s * (d->r[1][i] + s1 * (d->r[2][i] + s * (d->r[3][i] + s1 * d->r[4][i])));
}

struct stages {
    double k[7][FELDS_ODE_MAX_DIM];
};

/* The scales of the controlled components' errors: atol + rtol times the larger of each one's
 * sizes at the step's ends, where a component's size is its block's length
 * (felds_ode_options.block) or its own. */
static void error_scales(const struct felds_ode_options *o, const double *y, const double *y1,
                         double *scale)
{
    if (o->block <= 1) {
        for (int i = 0; i < o->controlled; i++)
            scale[i] = o->atol + o->rtol * fmax(fabs(y[i]), fabs(y1[i]));
        return;
    }
    for (int first = 0; first < o->controlled; first += o->block) {
        double s0 = 0, s1 = 0;
        for (int k = first; k < first + o->block; k++)
            s0 += y[k] * y[k], s1 += y1[k] * y1[k];
        for (int k = first; k < first + o->block; k++)
            scale[k] = o->atol + o->rtol * sqrt(fmax(s0, s1));
    }
}

/* One trial step from (t, y) of size h: y1, and (with o) the error estimate's norm. */
static int trial(felds_ode_rhs f, int n, double t, const double *y, double h, struct stages *s,
                 double *y1, const struct felds_ode_options *o, double *norm, void *user)
{
    double w[FELDS_ODE_MAX_DIM] = {0};
    const double(*k)[FELDS_ODE_MAX_DIM] = (const double(*)[FELDS_ODE_MAX_DIM])s->k;
#define STAGE(idx, c, expr)                                                                        \
    do {                                                                                           \
        for (int i = 0; i < n; i++)                                                                \
            w[i] = y[i] + h * (expr);                                                              \
        if (f(t + (c)*h, w, s->k[idx], user))                                                      \
            return 1;                                                                              \
    } while (0)
    STAGE(1, c2, a21 * k[0][i]);
    STAGE(2, c3, a31 * k[0][i] + a32 * k[1][i]);
    STAGE(3, c4, a41 * k[0][i] + a42 * k[1][i] + a43 * k[2][i]);
    STAGE(4, c5, a51 * k[0][i] + a52 * k[1][i] + a53 * k[2][i] + a54 * k[3][i]);
    STAGE(5, 1.0, a61 * k[0][i] + a62 * k[1][i] + a63 * k[2][i] + a64 * k[3][i] + a65 * k[4][i]);
#undef STAGE
    for (int i = 0; i < n; i++)
        y1[i] = y[i] +
                h * (a71 * k[0][i] + a73 * k[2][i] + a74 * k[3][i] + a75 * k[4][i] + a76 * k[5][i]);
    if (f(t + h, y1, s->k[6], user))
        return 1;
    if (!o)
        return 0;
    double sum = 0, sc[FELDS_ODE_MAX_DIM];
    error_scales(o, y, y1, sc);
    for (int i = 0; i < o->controlled; i++) {
        double e = h * (e1 * k[0][i] + e3 * k[2][i] + e4 * k[3][i] + e5 * k[4][i] + e6 * k[5][i] +
                        e7 * k[6][i]);
        sum += (e / sc[i]) * (e / sc[i]);
    }
    *norm = sqrt(sum / o->controlled);
    return 0;
}

/* Hairer's dopri5 step control: beta 0.04 on the last accepted error, the exponent 1/5 less
 * 0.75 beta on this one, and a safety factor of 0.9. */
#define PI_BETA 0.04
#define PI_EXPONENT (0.2 - 0.75 * PI_BETA)
#define SAFETY 0.9

static void make_dense(int n, double t, double h, const double *y, const double *y1,
                       const struct stages *s, struct felds_ode_dense *d)
{
    d->n = n, d->t0 = t, d->t1 = d->t_stop = t + h;
    for (int i = 0; i < n; i++) {
        double dy = y1[i] - y[i], b = h * s->k[0][i] - dy;
        d->r[0][i] = y[i];
        d->r[1][i] = dy;
        d->r[2][i] = b;
        d->r[3][i] = dy - h * s->k[6][i] - b;
        d->r[4][i] = h * (d1 * s->k[0][i] + d3 * s->k[2][i] + d4 * s->k[3][i] + d5 * s->k[4][i] +
                          d6 * s->k[5][i] + d7 * s->k[6][i]);
    }
}

/* The earliest event in the step: its index and time (Illinois regula falsi on the dense
 * output), or -1. */
static int locate(const struct felds_ode_options *o, const struct felds_ode_dense *d,
                  const double *g0, const double *g1, void *user, double *te)
{
    int which = -1;
    double best = d->t1, span = d->t1 - d->t0;
    for (int e = 0; e < o->nevents; e++) {
        int dir = o->direction ? o->direction[e] : 0;
        int rising = g0[e] < 0 && g1[e] >= 0, falling = g0[e] > 0 && g1[e] <= 0;
        if (!((rising && dir >= 0) || (falling && dir <= 0)))
            continue;
        double a = d->t0, b = d->t1, ga = g0[e], gb = g1[e], y[FELDS_ODE_MAX_DIM];
        int side = 0;
        for (int it = 0; it < 200 && fabs(b - a) > 1e-13 * fabs(span); it++) {
            double m = b - gb * (b - a) / (gb - ga);
            felds_ode_dense_eval(d, m, y);
            double gm = o->events[e](m, y, user);
            if ((gm > 0) == (gb > 0)) {
                b = m, gb = gm;
                if (side == -1)
                    ga *= 0.5;
                side = -1;
            } else {
                a = m, ga = gm;
                if (side == 1)
                    gb *= 0.5;
                side = 1;
            }
            if (gm == 0)
                a = b = m;
        }
        /* b is the first point with the new sign */
        if (which < 0 || (span > 0 ? b < best : b > best))
            which = e, best = b;
    }
    *te = best;
    return which;
}

/* g at the end of one step from (t, y) to te; the step's dense output in *d. */
static double event_after_step(felds_ode_rhs f, int n, double t, const double *y, double te,
                               felds_ode_event g, void *user, struct stages *s,
                               struct felds_ode_dense *d)
{
    double y1[FELDS_ODE_MAX_DIM];
    struct stages k = *s; /* keeps k[0], the derivative at t */
    if (trial(f, n, t, y, te - t, &k, y1, NULL, NULL, user))
        return NAN;
    make_dense(n, t, te - t, y, y1, &k, d);
    return g(te, y1, user);
}

/* g's slope at te along the step's own interpolant d (no evaluation of the right-hand side). */
static double slope_on_interpolant(const struct felds_ode_dense *d, double te, felds_ode_event g,
                                   void *user)
{
    double delta = 1e-6 * (d->t1 - d->t0), y[FELDS_ODE_MAX_DIM];
    felds_ode_dense_eval(d, te + delta, y);
    double up = g(te + delta, y, user);
    felds_ode_dense_eval(d, te - delta, y);
    double down = g(te - delta, y, user);
    return delta != 0 ? (up - down) / (2 * delta) : NAN;
}

/* te refined by single steps from t that end at the trial te, until the next correction is
 * below 1e-14 of it: first by Newton's method with g's slope on the step's interpolant, then,
 * once trials lie on both sides of the event, by false position between the latest on each
 * side (Illinois: a side that stays is halved), which converges where g's slope jumps at the
 * event itself. Each trial is a full step, which sees the right-hand side as it is on the
 * trial's side. *d becomes the last trial's step. */
static double refine_event(felds_ode_rhs f, int n, double t, const double *y, double te,
                           felds_ode_event g, void *user, struct stages *s,
                           struct felds_ode_dense *d, long *evaluations)
{
    double slope = slope_on_interpolant(d, te, g, user);
    double lo = fmin(t, d->t1), hi = fmax(t, d->t1); /* the step that crossed it */
    struct felds_ode_dense trial_d;
    double a = te, ga = event_after_step(f, n, t, y, a, g, user, s, &trial_d);
    *evaluations += 6;
    if (!isfinite(ga))
        return te;
    *d = trial_d;
    double side[2] = {NAN, NAN}, g_side[2] = {NAN, NAN}; /* [g < 0, g > 0] */
    int last = ga > 0;
    side[last] = a, g_side[last] = ga;
    for (int it = 0; it < 16 && ga != 0; it++) {
        double c = !isnan(side[0]) && !isnan(side[1])
                       ? side[1] - g_side[1] * (side[1] - side[0]) / (g_side[1] - g_side[0])
                   : isfinite(slope) && slope != 0 ? a - ga / slope
                                                   : t + 0.999 * (a - t);
        if (!(c > lo && c < hi) || fabs(c - a) <= 1e-14 * fmax(1.0, fabs(a)))
            break;
        double gc = event_after_step(f, n, t, y, c, g, user, s, &trial_d);
        *evaluations += 6;
        if (!isfinite(gc))
            break;
        int now = gc > 0;
        if (now == last && !isnan(side[!now]))
            g_side[!now] *= 0.5;
        side[now] = c, g_side[now] = gc, last = now;
        if (isfinite(slope) && isnan(side[!now]) && gc != ga)
            slope = (gc - ga) / (c - a); /* the secant, until the event is bracketed */
        a = c, ga = gc;
        *d = trial_d;
    }
    return a;
}

int felds_ode_solve(felds_ode_rhs f, int n, double t0, double *y, double t_end,
                    const struct felds_ode_options *opt, void *user, struct felds_ode_result *res,
                    struct felds_error *err)
{
    struct felds_ode_options o = *opt;
    memset(res, 0, sizeof *res);
    res->event = -1;
    res->t = t0;
    if (n < 1 || n > FELDS_ODE_MAX_DIM || o.nevents < 0 || o.nevents > FELDS_ODE_MAX_EVENTS)
        return felds_error_set(err, FELDS_ERR_INVALID, "1 to %d equations, at most %d events",
                               FELDS_ODE_MAX_DIM, FELDS_ODE_MAX_EVENTS);
    if (!(o.rtol > 0))
        o.rtol = 1e-9;
    if (!(o.atol > 0))
        o.atol = 1e-12;
    if (o.max_steps <= 0)
        o.max_steps = 10000000;
    if (o.controlled <= 0 || o.controlled > n)
        o.controlled = n;
    if (o.block > 1 && o.controlled % o.block != 0)
        return felds_error_set(err, FELDS_ERR_INVALID, "the controlled components (%d) are not "
                               "whole blocks of %d", o.controlled, o.block);
    double dir = t_end >= t0 ? 1.0 : -1.0, t = t0, span = fabs(t_end - t0);
    if (span == 0)
        return FELDS_OK;
    for (int i = 0; i < n; i++)
        if (!isfinite(y[i]))
            return felds_error_set(err, FELDS_ERR_NUMERIC, "the initial state is not finite "
                                   "(component %d)", i);
    struct stages s;
    if (f(t, y, s.k[0], user))
        return felds_error_set(err, FELDS_ERR_NUMERIC, "the right-hand side failed");
    res->evaluations = 1;
    double h = o.h0 > 0 ? o.h0 : fmin(span, 1e-3 * span + 1e-12);
    if (o.hmax > 0)
        h = fmin(h, o.hmax);
    double g0[FELDS_ODE_MAX_EVENTS], g1[FELDS_ODE_MAX_EVENTS], y1[FELDS_ODE_MAX_DIM];
    for (int e = 0; e < o.nevents; e++)
        g0[e] = o.events[e](t, y, user);
    /* The step's control is Hairer's stabilised (PI) one of dopri5, with no growth after a
     * rejection: a probe closing on the face, its pull steepening all the way, has fewer of
     * its steps refused than with the plain one (6 % less work in a lateral Monte Carlo). */
    double previous_norm = 1e-4;
    int rejected_last = 0;
    while (dir * (t_end - t) > 0) {
        if (res->steps + res->rejected >= o.max_steps)
            return felds_error_set(err, FELDS_ERR_NUMERIC, "more than %ld steps", o.max_steps);
        if (h > fabs(t_end - t))
            h = fabs(t_end - t);
        double norm;
        if (trial(f, n, t, y, dir * h, &s, y1, &o, &norm, user))
            return felds_error_set(err, FELDS_ERR_NUMERIC, "the right-hand side failed");
        res->evaluations += 6;
        if (!(norm <= 1.0)) {
            /* a non-finite error (a step so long that the state overflows) shrinks the step
             * as much as any rejection does; it never leaves it as it was */
            res->rejected++;
            h *= isfinite(norm) ? 1.0 / fmin(5.0, pow(norm, PI_EXPONENT) / SAFETY) : 0.2;
            rejected_last = 1;
            if (h < 1e-14 * fmax(fabs(t), span))
                return felds_error_set(err, FELDS_ERR_NUMERIC, "the step size underflowed");
            continue;
        }
        double quotient = pow(norm, PI_EXPONENT) / pow(previous_norm, PI_BETA) / SAFETY;
        double factor = 1.0 / fmax(0.1, fmin(5.0, quotient)); /* from 1/5 to 10 */
        if (rejected_last)
            factor = fmin(factor, 1.0);
        previous_norm = fmax(norm, 1e-4);
        rejected_last = 0;
        struct felds_ode_dense d;
        make_dense(n, t, dir * h, y, y1, &s, &d);
        for (int e = 0; e < o.nevents; e++)
            g1[e] = o.events[e](t + dir * h, y1, user);
        double te;
        int which = o.nevents ? locate(&o, &d, g0, g1, user, &te) : -1;
        res->steps++;
        if (which >= 0) {
            /* The right-hand side may change at the event itself (friction reversing as the
             * probe stops): then stages past it spoil the step's interpolant. */
            if (!(o.smooth >> which & 1u))
                te = refine_event(f, n, t, y, te, o.events[which], user, &s, &d,
                                  &res->evaluations);
            d.t_stop = te;
            if (o.on_step)
                o.on_step(&d, user);
            felds_ode_dense_eval(&d, te, y);
            res->t = te;
            res->event = which;
            return FELDS_OK;
        }
        if (o.on_step)
            o.on_step(&d, user);
        t += dir * h;
        memcpy(y, y1, sizeof(double) * (size_t)n);
        memcpy(s.k[0], s.k[6], sizeof(double) * (size_t)n); /* first same as last */
        memcpy(g0, g1, sizeof(double) * (size_t)o.nevents);
        res->t = t;
        h *= factor;
        if (o.hmax > 0)
            h = fmin(h, o.hmax);
    }
    return FELDS_OK;
}
