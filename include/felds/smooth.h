/* felds — a measured path smoothed and differentiated (thesis §5.1.3, §5.1.6, eq. 5.2;
 * docs/tracking.md), at times that need not be evenly spaced (the 100 fps cameras' frames
 * before the 1000 fps ones'). Plain functions on the caller's arrays; nothing kept.
 */
#ifndef FELDS_SMOOTH_H
#define FELDS_SMOOTH_H

#include "felds/export.h"

#include "felds/status.h"

FELDS_BEGIN_DECLS

/* A path's CSV (t_s,x_m,y_m,z_m with a header; other columns ignored, as felds track
 * triangulate writes it) into *t (n) and *xyz (n x 3), malloc'd, the caller's to free. Times
 * must increase and every point lie within 1 km of the pole face, else the row is named
 * (FELDS_ERR_INVALID, FELDS_ERR_RANGE) and nothing is returned. */
int felds_path_read(const char *path, double **t, double **xyz, long *n, struct felds_error *err);

enum felds_smooth_method {
    FELDS_SMOOTH_MOVING,   /* a window of `window` samples: its straight line through them */
    FELDS_SMOOTH_REPEATED, /* the same, `passes` times over (the thesis's 3 samples, 11 times) */
    FELDS_SMOOTH_SAVGOL    /* Savitzky-Golay: a polynomial of `order` through the window */
};

struct felds_smooth_options {
    enum felds_smooth_method method;
    int window; /* samples, odd, >= 3 */
    int passes; /* >= 1, for FELDS_SMOOTH_REPEATED */
    int order;  /* 1-6 and below the window, for FELDS_SMOOTH_SAVGOL */
};

/* The n samples x (dim values each, one after another) at times t (s, increasing) smoothed
 * into pos, with the velocity and acceleration into vel and acc (each n x dim; any may be
 * NULL). The windows are the `window` samples about each one (shifted inwards at the ends),
 * fitted by least squares in time, so a window over uneven steps is not biased: on even
 * steps the moving line is the moving average. Savitzky-Golay's derivatives are its
 * polynomial's; the others' are central differences for uneven steps of the smoothed path.
 * FELDS_ERR_INVALID for options that do not fit or times that do not increase. */
int felds_smooth(const double *t, const double *x, long n, int dim,
                 const struct felds_smooth_options *opt, double *pos, double *vel, double *acc,
                 struct felds_error *err);

/* Friction from a deceleration over [t0, t1] (eq. 5.2): the time average (v_end - v_start)
 * / (t_end - t_start) and the average of the samples' accelerations, from the smoothed
 * velocity and acceleration of one coordinate; and, from the raw positions x, the
 * acceleration of the parabola through them by least squares with its standard error from
 * the residuals (the noise's). force = mass x that acceleration. */
struct felds_friction {
    double accel_time_avg, accel_point_avg; /* m/s^2, eq. 5.2 */
    double accel_fit, accel_fit_err;        /* m/s^2 */
    double force, force_err;                /* N */
    long samples;
};

int felds_friction(const double *t, const double *x, const double *vel, const double *acc,
                   long n, double t0, double t1, double mass, struct felds_friction *out,
                   struct felds_error *err);

/* The lateral displacement against height (Fig. 5.20) and where the path bends: d_i, the
 * distance across the axis from the first point, against z_i, fitted by two straight lines
 * split at the sample that leaves the least squares (three samples a side at least). A bend
 * is `found` when the two lines' extra parameters pay: the F statistic of their squares
 * against one line's, F(2, n - 4), over 10, and the path moves across the axis by more than
 * min_lateral (m) and 10 times its own noise (the rms of the second differences of x and y
 * over sqrt 6): a displacement within the noise (the first point's noise alone puts every
 * distance off zero) shows no bend. Slopes are lateral per axial metre. */
struct felds_bend {
    int found;
    long at;                          /* the first sample after the bend */
    double height;                    /* m, z where the lines meet (or the split's) */
    double slope_before, slope_after; /* d(lateral) / dz on either side */
    double rms;                       /* m, of the two lines */
    double max_lateral;               /* m */
};

#define FELDS_BEND_MIN_LATERAL 1e-3 /* m: the default floor of felds track lateral, report */
int felds_path_bend(const double *xyz, long n, double min_lateral, struct felds_bend *out,
                    struct felds_error *err);

FELDS_END_DECLS

#endif
