/* felds — the flight fitted to a measured path (thesis §5.1.4-5.1.6, §5.2; docs/fit.md):
 * the values of the model that are least known (the magnetic force's scale, the tether's
 * friction, the launch, the jam) chosen so that the flight follows what the cameras saw, by
 * nonlinear least squares on the positions (GSL's multifit_nlinear, Levenberg-Marquardt),
 * with standard errors from the covariance scaled by the residuals and grown for their
 * correlation along the path. Plain data in, a result
 * the caller frees out; nothing kept.
 */
#ifndef FELDS_FIT_H
#define FELDS_FIT_H

#include "felds/export.h"

#include "felds/flight.h"
#include "felds/status.h"

FELDS_BEGIN_DECLS

/* What may be fitted, each a value of struct felds_flight. */
enum felds_fit_kind {
    FELDS_FIT_SCALE,            /* force_scale: the magnetic force's scale (magnet.force_scale
                                   times a table magnet's magnet.table.scale) */
    FELDS_FIT_FRICTION,         /* axial_friction, N */
    FELDS_FIT_LATERAL_FRICTION, /* lateral_friction, N */
    FELDS_FIT_FRICTION_TIME,    /* friction_time, s after the launch */
    FELDS_FIT_SPEED,            /* the launch speed, m/s */
    FELDS_FIT_TILT_X,           /* the launch's angle from -z towards +x, rad */
    FELDS_FIT_TILT_Y,           /* ... towards +y, rad */
    FELDS_FIT_OFFSET_X,         /* the launch point off the axis (and the tether's anchor), m */
    FELDS_FIT_OFFSET_Y,
    FELDS_FIT_LAUNCH_TIME,      /* s on the path's clock */
    FELDS_FIT_JAM_START,        /* jam.start, s after the launch */
    FELDS_FIT_JAM_MU,           /* jam.mu */
    FELDS_FIT_JAM_FORM_TIME,    /* jam.form_time, s */
    FELDS_FIT_FRICTION_CURVE,   /* the axial friction in time: `knots` values, linear between */
    FELDS_FIT_KINDS
};

/* The jam's values, which need a tether that jams. */
#define FELDS_FIT_JAM_VALUES                                                                       \
    (1u << FELDS_FIT_JAM_START | 1u << FELDS_FIT_JAM_MU | 1u << FELDS_FIT_JAM_FORM_TIME)

/* "scale", "friction", "lateral_friction", "friction_time", "speed", "tilt_x", "tilt_y",
 * "offset_x", "offset_y", "launch_time", "jam_start", "jam_mu", "jam_form_time",
 * "friction_curve" (static storage); felds_fit_kind_of gives the kind of a name, or -1. */
const char *felds_fit_kind_name(int kind);
int felds_fit_kind_of(const char *name);

struct felds_fit_options {
    unsigned free;          /* bits 1u << FELDS_FIT_*: the values fitted, at least one */
    int knots;              /* of the friction curve, >= 2 (0: 6), evenly from the launch to the
                               last point fitted */
    double launch_time;     /* s on the path's clock: the launch (where the fit starts, when
                               free) */
    double t_first, t_last; /* s on the path's clock: the points fitted (NaN: from the launch,
                               to the end) */
    double sigma;           /* m, a coordinate's error when known; 0: from the residuals */
    int white;              /* 1: the residuals taken as independent; 0: the standard errors
                               grown for their correlation from point to point */
    double rtol;            /* the flight's tolerance (0: 1e-10) */
    int max_iterations;     /* 0: 100 */
};

/* One fitted value, in SI. A value is not identifiable when the path does not pin it down:
 * its column of the Jacobian is (numerically) a combination of the others' (error is then
 * NaN), its standard error exceeds both its start and a change that would matter (a scale of
 * 1, 1 mN of friction, 0.1 mN lateral, 10 mm/s, 10 mrad, 1 mm, 1 ms, 0.1 s, 0.1 of mu), or it is
 * correlated by more than 0.999 with another (correlated_with: that one's index, else -1). */
struct felds_fit_value {
    char name[24]; /* the kind's name; the friction curve's values are friction_1, ... */
    int kind;
    double initial, value, error; /* error: the standard error */
    /* the part of error that the cameras' clocks bring (felds_drop_analyse; 0 for a path
     * fitted alone): error is the fit's own and this in quadrature */
    double clock_error;
    double knot_time;             /* s after the launch, for the friction curve's values */
    int identifiable, correlated_with;
};

/* The fit. Every array is owned by the result: felds_fit_result_free. */
struct felds_fit_result {
    int count;                      /* values fitted */
    struct felds_fit_value *values; /* count */
    double *correlation;            /* count x count, row by row */
    long points;                    /* path points fitted */
    double *t;                      /* points: their times on the path's clock */
    double *measured, *fitted;      /* points x 3: the path's positions, the flight's there */
    double *fitted_velocity;        /* points x 3 */
    double rms_initial, rms_residual; /* m, over the coordinates, before and after */
    double residual_correlation;      /* from one point to the next, pooled over x, y, z */
    double error_inflation;           /* sqrt((1 + rho) / (1 - rho)), or 1 */
    int iterations, converged;
    struct felds_flight_result flight; /* the fitted flight's outcome, impact, ... */
};

/* Fits the flight base (felds_flight_from_config's, or felds_flight_from_config_off_axis's
 * when a coil's launch is fitted off the axis; not changed) to the n points xyz (n x 3,
 * m, the experiment's frame) seen at times t (s, increasing, on the path's clock; the launch
 * at opt->launch_time). The values fitted start from base's. Before the launch the flight is
 * taken as the launch's straight line, after its end as where it ended. FELDS_ERR_INVALID for
 * no value or one the flight does not have (a jam's, when the tether does not jam), values
 * that exclude each other (the friction curve with the friction's other values), or fewer
 * points than values; FELDS_ERR_NUMERIC when the starting flight fails. */
int felds_fit_flight(const struct felds_flight *base, const double *t, const double *xyz, long n,
                     const struct felds_fit_options *opt, struct felds_fit_result *out,
                     struct felds_error *err);

void felds_fit_result_free(struct felds_fit_result *r);

/* The fitted value of a kind (its first, for the friction curve) and its standard error into
 * *error; NaN for both when the result does not hold it. */
double felds_fit_value_of(const struct felds_fit_result *r, int kind, double *error);

/* Writes into the folder dir (which must exist): fit.csv (t_s, the measured x_m..z_m, the
 * fitted fit_x_m..fit_z_m and fit_vx_m_s..fit_vz_m_s, and the measured vz_m_s by
 * Savitzky-Golay over 21 points), and the figures fit_position, fit_velocity and fit_residual
 * in format (png, svg or pdf). */
int felds_fit_write(const struct felds_fit_result *r, const char *dir, const char *format,
                    struct felds_error *err);

FELDS_END_DECLS

#endif
