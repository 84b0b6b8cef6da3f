/* felds — an adaptive Dormand–Prince 5(4) integrator with dense output and event location,
 * for the flight and the structure (Hairer, Nørsett & Wanner, Solving ODEs I, §II.5-6).
 *
 * Steps are controlled on the embedded 4th-order error in the mixed norm
 * sqrt(mean((err_i / (atol + rtol max(|y0_i|, |y1_i|)))^2)) <= 1 (with |y_i| the length of
 * component i's vector when the components come in blocks); each accepted step offers
 * Shampine's continuous 5th-order extension to the caller, and sign changes of event
 * functions are located on it to 1e-13 of the step. Up to FELDS_ODE_MAX_DIM equations.
 * Nothing is allocated; the caller owns every array.
 */
#ifndef FELDS_ODE_H
#define FELDS_ODE_H

#include "felds/export.h"

#include "felds/status.h"

FELDS_BEGIN_DECLS

#define FELDS_ODE_MAX_DIM 16
#define FELDS_ODE_MAX_EVENTS 8

/* dy/dt = f(t, y); return 0, or nonzero to stop (reported as FELDS_ERR_NUMERIC). */
typedef int (*felds_ode_rhs)(double t, const double *y, double *dydt, void *user);
/* An event happens where g(t, y) changes sign (in the direction asked for). */
typedef double (*felds_ode_event)(double t, const double *y, void *user);

/* One accepted step, with the interpolant over [t0, t1]; the solution is valid up to t_stop
 * (t1, or the event that ended the integration inside the step). */
struct felds_ode_dense {
    int n;
    double t0, t1, t_stop;
    double r[5][FELDS_ODE_MAX_DIM];
};

/* y at t in [d->t0, d->t1] from the dense output. */
void felds_ode_dense_eval(const struct felds_ode_dense *d, double t, double *y);

typedef void (*felds_ode_step_fn)(const struct felds_ode_dense *d, void *user);

struct felds_ode_options {
    double rtol, atol; /* defaults 1e-9, 1e-12 when 0 */
    double h0;         /* first step; 0: chosen from the scales */
    double hmax;       /* largest step; 0: none */
    long max_steps;    /* 0: 10^7 */
    /* events[i] with direction[i]: +1 only rising, -1 only falling, 0 both */
    const felds_ode_event *events;
    const int *direction;
    int nevents;
    /* bit i set: the right-hand side is the same on either side of event i, which is then
     * located on the step's interpolant alone (else refined on steps that end at it) */
    unsigned smooth;
    felds_ode_step_fn on_step; /* may be NULL */
    /* the first this many components set the step (the rest, e.g. a diagnostic integral,
     * ride along without a say); 0: all */
    int controlled;
    /* > 1: the controlled components are vectors of this many (a position, a velocity), and
     * each one's error is measured against its vector's length, not its own size: a lateral
     * speed of 1e-6 m/s beside an axial 0.2 m/s needs no 1e-12 of absolute accuracy; 0 or
     * 1: each against its own */
    int block;
};

struct felds_ode_result {
    double t;  /* where the integration stopped */
    int event; /* index of the event that stopped it, or -1 (t_end reached) */
    long steps, rejected, evaluations;
};

/* Integrates n equations from (t0, y) towards t_end (either direction); y holds the state at
 * result->t on return. */
int felds_ode_solve(felds_ode_rhs f, int n, double t0, double *y, double t_end,
                    const struct felds_ode_options *opt, void *user,
                    struct felds_ode_result *result, struct felds_error *err);

FELDS_END_DECLS

#endif
