/* felds — the flight fitted to a measured path (felds/fit.h; docs/fit.md). */
#include "felds/fit.h"

#include <gsl/gsl_multifit_nlinear.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "felds/ode.h"
#include "felds/output.h"
#include "felds/plot.h"
#include "felds/series.h"
#include "felds/smooth.h"

static const char *const kind_names[FELDS_FIT_KINDS] = {
    "scale",    "friction", "lateral_friction", "friction_time", "speed",
    "tilt_x",   "tilt_y",   "offset_x",         "offset_y",      "launch_time",
    "jam_start", "jam_mu",  "jam_form_time",    "friction_curve"};

/* The size of a change that matters, per kind: the fit works on value / typical, and the
 * Jacobian's differences step a small part of it. */
static const double typical_of[FELDS_FIT_KINDS] = {1.0,  1e-3, 1e-4, 0.1,  0.01, 0.01, 0.01,
                                                   1e-3, 1e-3, 1e-3, 0.1,  0.1,  0.1,  1e-3};
#define DIFF_STEP 1e-4     /* of a typical change, for the central differences */
#define FAILED_RESIDUAL 1.0 /* m: a trial whose flight fails is far off */
#define CORRELATED 0.999
#define MAX_CORRELATION 0.999 /* of the residuals: the errors at most 45 times the white ones */
#define MAX_VALUES (FELDS_FIT_KINDS + 64)

const char *felds_fit_kind_name(int kind)
{
    return kind >= 0 && kind < FELDS_FIT_KINDS ? kind_names[kind] : "?";
}

int felds_fit_kind_of(const char *name)
{
    for (int k = 0; k < FELDS_FIT_KINDS; k++)
        if (strcmp(name, kind_names[k]) == 0)
            return k;
    return -1;
}

/* ---- the model: a flight with the fitted values in it ---------------------------------------- */

struct model {
    const struct felds_flight *base;
    double rtol, sigma;
    int count;
    const struct felds_fit_value *values; /* kinds and knot times */
    double *typical;                      /* count */
    long n;
    const double *t, *xyz; /* the points fitted, on the path's clock */
    double launch_time;    /* when not fitted */
    double *knot_x, *knot_y;
    double *pos, *vel; /* n x 3: the flight at the points */
    struct felds_flight_result flight;
};

/* The launch's speed and its two angles, from a velocity and back. */
static void launch_of(const double v[3], double *speed, double *tilt_x, double *tilt_y)
{
    *speed = sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
    *tilt_x = atan2(v[0], -v[2]);
    *tilt_y = atan2(v[1], -v[2]);
}

static void launch_velocity(double speed, double tilt_x, double tilt_y, double v[3])
{
    double d[3] = {tan(tilt_x), tan(tilt_y), -1.0};
    double norm = sqrt(d[0] * d[0] + d[1] * d[1] + 1.0);
    for (int k = 0; k < 3; k++)
        v[k] = speed * d[k] / norm;
}

/* f = the base flight with the values x (SI) in; returns the launch on the path's clock. */
static double apply(const struct model *m, const double *x, struct felds_flight *f,
                    struct felds_series *curve)
{
    *f = *m->base;
    f->own = NULL; /* borrowed, never freed here */
    double speed, tilt_x, tilt_y, launch = m->launch_time;
    launch_of(m->base->velocity, &speed, &tilt_x, &tilt_y);
    int knots = 0;
    for (int i = 0; i < m->count; i++) {
        const double v = x[i];
        switch (m->values[i].kind) {
        case FELDS_FIT_SCALE: f->force_scale = v; break;
        case FELDS_FIT_FRICTION: f->axial_friction = v; break;
        case FELDS_FIT_LATERAL_FRICTION: f->lateral_friction = v; break;
        case FELDS_FIT_FRICTION_TIME: f->friction_time = v; break;
        case FELDS_FIT_SPEED: speed = v; break;
        case FELDS_FIT_TILT_X: tilt_x = v; break;
        case FELDS_FIT_TILT_Y: tilt_y = v; break;
        case FELDS_FIT_OFFSET_X: f->position[0] = f->anchor[0] = v; break;
        case FELDS_FIT_OFFSET_Y: f->position[1] = f->anchor[1] = v; break;
        case FELDS_FIT_LAUNCH_TIME: launch = v; break;
        case FELDS_FIT_JAM_START: f->jam.start = v; break;
        case FELDS_FIT_JAM_MU: f->jam.mu = v; break;
        case FELDS_FIT_JAM_FORM_TIME: f->jam.form_time = v; break;
        case FELDS_FIT_FRICTION_CURVE: m->knot_y[knots++] = v; break;
        }
    }
    launch_velocity(speed, tilt_x, tilt_y, f->velocity);
    if (knots) {
        *curve = (struct felds_series){m->knot_x, m->knot_y, knots};
        f->friction_in_time = curve;
    }
    return launch;
}

struct sampler {
    const struct model *m;
    double launch;
    long next;
};

/* The flight at the points its step covers (dense output, times since the launch). */
static void sample(const struct felds_ode_dense *d, void *user)
{
    struct sampler *s = user;
    const struct model *m = s->m;
    while (s->next < m->n && m->t[s->next] - s->launch <= d->t_stop) {
        double y[FELDS_ODE_MAX_DIM];
        felds_ode_dense_eval(d, fmax(m->t[s->next] - s->launch, d->t0), y);
        memcpy(m->pos + 3 * s->next, y, 3 * sizeof *y);
        memcpy(m->vel + 3 * s->next, y + 3, 3 * sizeof *y);
        s->next++;
    }
}

/* Flies the model with values x, filling pos and vel at every point. */
static int simulate(struct model *m, const double *x, struct felds_error *err)
{
    struct felds_flight f;
    struct felds_series curve;
    struct sampler s = {m, apply(m, x, &f, &curve), 0};
    /* before the launch: its straight line */
    while (s.next < m->n && m->t[s.next] < s.launch) {
        for (int k = 0; k < 3; k++) {
            m->pos[3 * s.next + k] = f.position[k] + f.velocity[k] * (m->t[s.next] - s.launch);
            m->vel[3 * s.next + k] = f.velocity[k];
        }
        s.next++;
    }
    int st = felds_fly(&f, m->rtol, sample, &s, &m->flight, err);
    if (st != FELDS_OK)
        return st;
    for (; s.next < m->n; s.next++) /* after its end: where it ended */
        for (int k = 0; k < 3; k++) {
            m->pos[3 * s.next + k] = m->flight.position[k];
            m->vel[3 * s.next + k] = 0.0;
        }
    return FELDS_OK;
}

/* ---- GSL's callbacks, on the scaled values u = x / typical ----------------------------------- */

static void unscale(const struct model *m, const gsl_vector *u, double *x)
{
    for (int i = 0; i < m->count; i++)
        x[i] = gsl_vector_get(u, (size_t)i) * m->typical[i];
}

static void residuals_of(const struct model *m, gsl_vector *r)
{
    for (long i = 0; i < 3 * m->n; i++)
        gsl_vector_set(r, (size_t)i, m->pos[i] - m->xyz[i]);
}

static int residuals(const gsl_vector *u, void *user, gsl_vector *r)
{
    struct model *m = user;
    double x[MAX_VALUES];
    unscale(m, u, x);
    if (simulate(m, x, NULL) != FELDS_OK) {
        gsl_vector_set_all(r, FAILED_RESIDUAL);
        return GSL_SUCCESS;
    }
    residuals_of(m, r);
    return GSL_SUCCESS;
}

/* Central differences: the flight's adaptive steps make GSL's forward ones too coarse. */
static int jacobian(const gsl_vector *u, void *user, gsl_matrix *J)
{
    struct model *m = user;
    const size_t rows = (size_t)(3 * m->n);
    gsl_vector *plus = gsl_vector_alloc(rows), *minus = gsl_vector_alloc(rows);
    gsl_vector *v = gsl_vector_alloc(u->size);
    if (!plus || !minus || !v) {
        gsl_vector_free(plus), gsl_vector_free(minus), gsl_vector_free(v);
        return GSL_ENOMEM;
    }
    for (size_t j = 0; j < u->size; j++) {
        gsl_vector_memcpy(v, u);
        gsl_vector_set(v, j, gsl_vector_get(u, j) + DIFF_STEP);
        residuals(v, m, plus);
        gsl_vector_set(v, j, gsl_vector_get(u, j) - DIFF_STEP);
        residuals(v, m, minus);
        for (size_t i = 0; i < rows; i++)
            gsl_matrix_set(J, i, j,
                           (gsl_vector_get(plus, i) - gsl_vector_get(minus, i)) / (2 * DIFF_STEP));
    }
    gsl_vector_free(plus), gsl_vector_free(minus), gsl_vector_free(v);
    return GSL_SUCCESS;
}

/* ---- setting up ------------------------------------------------------------------------------ */

static int check_kinds(const struct felds_flight *base, const struct felds_fit_options *opt,
                       struct felds_error *err)
{
    unsigned jam = FELDS_FIT_JAM_VALUES;
    unsigned friction = jam | 1u << FELDS_FIT_FRICTION | 1u << FELDS_FIT_FRICTION_TIME;
    if (!(opt->free & ((1u << FELDS_FIT_KINDS) - 1)))
        return felds_error_set(err, FELDS_ERR_INVALID, "a fit needs a value to fit");
    if ((opt->free & jam) && !base->jam.active)
        return felds_error_set(err, FELDS_ERR_INVALID, "the jam's values need a tether that "
                               "jams (tether.jam.active, a drop's jammed)");
    if ((opt->free & 1u << FELDS_FIT_FRICTION_CURVE) && (opt->free & friction))
        return felds_error_set(err, FELDS_ERR_INVALID, "friction_curve replaces the friction's "
                               "other values: fit it alone of them");
    if ((opt->free & 1u << FELDS_FIT_FRICTION_TIME) && !isfinite(base->friction_time))
        return felds_error_set(err, FELDS_ERR_INVALID, "friction_time: the friction acts all "
                               "flight; give tether.friction_time a start");
    if ((opt->free & 1u << FELDS_FIT_FRICTION_CURVE) && base->friction_in_time)
        return felds_error_set(err, FELDS_ERR_INVALID, "friction_curve: the flight's friction "
                               "comes from tether.friction_table already");
    return FELDS_OK;
}

/* A value's start in the base flight. */
static double initial_of(const struct felds_flight *b, int kind, double knot_time,
                         double launch_time)
{
    double speed, tilt_x, tilt_y;
    launch_of(b->velocity, &speed, &tilt_x, &tilt_y);
    switch (kind) {
    case FELDS_FIT_SCALE: return b->force_scale;
    case FELDS_FIT_FRICTION: return b->axial_friction;
    case FELDS_FIT_LATERAL_FRICTION: return b->lateral_friction;
    case FELDS_FIT_FRICTION_TIME: return b->friction_time;
    case FELDS_FIT_SPEED: return speed;
    case FELDS_FIT_TILT_X: return tilt_x;
    case FELDS_FIT_TILT_Y: return tilt_y;
    case FELDS_FIT_OFFSET_X: return b->position[0];
    case FELDS_FIT_OFFSET_Y: return b->position[1];
    case FELDS_FIT_LAUNCH_TIME: return launch_time;
    case FELDS_FIT_JAM_START: return b->jam.start;
    case FELDS_FIT_JAM_MU: return b->jam.mu;
    case FELDS_FIT_JAM_FORM_TIME: return b->jam.form_time;
    default: return felds_flight_axial_friction(b, knot_time);
    }
}

/* The values to fit, in the kinds' order, the friction curve's knots last. */
static int list_values(const struct felds_flight *base, const struct felds_fit_options *opt,
                       double span, struct felds_fit_value *v)
{
    int count = 0, knots = opt->knots > 0 ? opt->knots : 6;
    for (int k = 0; k < FELDS_FIT_KINDS; k++) {
        if (!(opt->free & 1u << k))
            continue;
        for (int j = 0; j < (k == FELDS_FIT_FRICTION_CURVE ? knots : 1); j++, count++) {
            if (!v)
                continue;
            struct felds_fit_value *x = &v[count];
            x->kind = k;
            x->knot_time = k == FELDS_FIT_FRICTION_CURVE ? span * j / (knots - 1) : NAN;
            if (k == FELDS_FIT_FRICTION_CURVE)
                snprintf(x->name, sizeof x->name, "friction_%d", j + 1);
            else
                snprintf(x->name, sizeof x->name, "%s", kind_names[k]);
            x->initial = initial_of(base, k, x->knot_time, opt->launch_time);
            x->correlated_with = -1;
        }
    }
    return count;
}

/* The result's arrays in one allocation: values, correlation, t, measured, fitted, velocity. */
static int result_alloc(struct felds_fit_result *r, int count, long n)
{
    size_t doubles = (size_t)count * (size_t)count + (size_t)n * 10;
    char *block = calloc(1, sizeof *r->values * (size_t)count + sizeof(double) * doubles);
    if (!block)
        return FELDS_ERR_NOMEM;
    r->values = (struct felds_fit_value *)block;
    r->correlation = (double *)(block + sizeof *r->values * (size_t)count);
    r->t = r->correlation + (size_t)count * (size_t)count;
    r->measured = r->t + n;
    r->fitted = r->measured + 3 * n;
    r->fitted_velocity = r->fitted + 3 * n;
    r->count = count, r->points = n;
    return FELDS_OK;
}

static double rms_of(const struct model *m)
{
    double s = 0;
    for (long i = 0; i < 3 * m->n; i++)
        s += (m->pos[i] - m->xyz[i]) * (m->pos[i] - m->xyz[i]);
    return sqrt(s / (3.0 * (double)m->n));
}

/* The residuals' correlation from one point to the next (each coordinate's about its mean,
 * pooled): a bias that changes slowly along the path (the cameras', the detector's) is not
 * noise, and the points it runs through count for less than their number. */
static double residual_correlation(const struct model *m)
{
    double lag = 0, var = 0;
    for (int k = 0; k < 3; k++) {
        double mean = 0;
        for (long i = 0; i < m->n; i++)
            mean += m->pos[3 * i + k] - m->xyz[3 * i + k];
        mean /= (double)m->n;
        for (long i = 0; i < m->n; i++) {
            double d = m->pos[3 * i + k] - m->xyz[3 * i + k] - mean;
            var += d * d;
            if (i > 0)
                lag += d * (m->pos[3 * (i - 1) + k] - m->xyz[3 * (i - 1) + k] - mean);
        }
    }
    return var > 0 ? lag / var : 0.0;
}

/* Standard errors and correlations from the scaled Jacobian at the solution; unless the
 * residuals are taken as independent, the variance is inflated by (1 + rho) / (1 - rho) for
 * their correlation rho from point to point (an AR(1) series' effective number of points). */
static int uncertainties(const struct model *m, const gsl_matrix *J, int white,
                         struct felds_fit_result *r)
{
    const size_t p = (size_t)m->count;
    gsl_matrix *cov = gsl_matrix_alloc(p, p);
    if (!cov)
        return FELDS_ERR_NOMEM;
    gsl_multifit_nlinear_covar(J, 1e-8, cov);
    double dof = 3.0 * (double)m->n - (double)p;
    double s2 = m->sigma > 0 ? m->sigma * m->sigma
                             : r->rms_residual * r->rms_residual * 3.0 * (double)m->n / dof;
    double rho = fmin(residual_correlation(m), MAX_CORRELATION);
    r->residual_correlation = rho;
    r->error_inflation = white || rho <= 0 ? 1.0 : sqrt((1 + rho) / (1 - rho));
    s2 *= r->error_inflation * r->error_inflation;
    for (size_t i = 0; i < p; i++) {
        double cii = gsl_matrix_get(cov, i, i);
        struct felds_fit_value *v = &r->values[i];
        v->error = cii > 0 ? sqrt(cii * s2) * m->typical[i] : NAN;
        /* the path does not pin it down: more uncertain than its start is large, or than a
         * change that matters (a value that runs away is judged by where it started) */
        v->identifiable = cii > 0 && v->error <= fmax(fabs(v->initial), typical_of[v->kind]);
        for (size_t j = 0; j < p; j++) {
            double cjj = gsl_matrix_get(cov, j, j);
            double rho = cii > 0 && cjj > 0 ? gsl_matrix_get(cov, i, j) / sqrt(cii * cjj) : NAN;
            r->correlation[i * p + j] = i == j ? 1.0 : rho;
            if (i != j && fabs(rho) > CORRELATED) {
                v->identifiable = 0;
                if (v->correlated_with < 0)
                    v->correlated_with = (int)j;
            }
        }
    }
    gsl_matrix_free(cov);
    return FELDS_OK;
}

/* The points fitted: from the launch (or t_first) to t_last. */
static void window(const double *t, long n, const struct felds_fit_options *opt, long *first,
                   long *count)
{
    double from = isnan(opt->t_first) ? opt->launch_time : opt->t_first;
    double to = isnan(opt->t_last) ? INFINITY : opt->t_last;
    long a = 0;
    while (a < n && t[a] < from)
        a++;
    long b = a;
    while (b < n && t[b] <= to)
        b++;
    *first = a, *count = b - a;
}

static int solve(struct model *m, struct felds_fit_result *r, const struct felds_fit_options *opt,
                 struct felds_error *err)
{
    const size_t p = (size_t)m->count, rows = (size_t)(3 * m->n);
    gsl_multifit_nlinear_parameters fp = gsl_multifit_nlinear_default_parameters();
    gsl_multifit_nlinear_workspace *w = gsl_multifit_nlinear_alloc(gsl_multifit_nlinear_trust,
                                                                   &fp, rows, p);
    gsl_vector *u = gsl_vector_alloc(p);
    if (!w || !u) {
        gsl_multifit_nlinear_free(w), gsl_vector_free(u);
        return felds_error_set(err, FELDS_ERR_NOMEM, "out of memory");
    }
    for (size_t i = 0; i < p; i++)
        gsl_vector_set(u, i, r->values[i].initial / m->typical[i]);
    gsl_multifit_nlinear_fdf fdf = {residuals, jacobian, NULL, rows, p, m, 0, 0, 0};
    gsl_multifit_nlinear_init(u, &fdf, w);
    int info, iterations = opt->max_iterations > 0 ? opt->max_iterations : 100;
    int status = gsl_multifit_nlinear_driver((size_t)iterations, 1e-10, 1e-10, 1e-12, NULL, NULL,
                                             &info, w);
    double x[MAX_VALUES];
    unscale(m, w->x, x);
    int st = simulate(m, x, err);
    if (st == FELDS_OK) {
        r->iterations = (int)gsl_multifit_nlinear_niter(w);
        r->converged = status == GSL_SUCCESS;
        r->rms_residual = rms_of(m);
        for (size_t i = 0; i < p; i++)
            r->values[i].value = x[i];
        st = uncertainties(m, gsl_multifit_nlinear_jac(w), opt->white, r);
        if (st != FELDS_OK)
            felds_error_set(err, st, "out of memory");
    }
    gsl_multifit_nlinear_free(w), gsl_vector_free(u);
    return st;
}

int felds_fit_flight(const struct felds_flight *base, const double *t, const double *xyz, long n,
                     const struct felds_fit_options *opt, struct felds_fit_result *out,
                     struct felds_error *err)
{
    memset(out, 0, sizeof *out);
    int st = check_kinds(base, opt, err);
    if (st != FELDS_OK)
        return st;
    if (opt->knots < 0 || opt->knots == 1 || opt->knots > 64)
        return felds_error_set(err, FELDS_ERR_INVALID, "the friction curve takes 2 to 64 knots, "
                               "not %d", opt->knots);
    long first, count;
    window(t, n, opt, &first, &count);
    int values = list_values(base, opt, 0, NULL);
    if (3 * count <= values)
        return felds_error_set(err, FELDS_ERR_INVALID, "%ld points after the launch are too "
                               "few to fit %d values", count, values);
    if ((st = result_alloc(out, values, count)) != FELDS_OK)
        return felds_error_set(err, st, "out of memory");
    memcpy(out->t, t + first, sizeof *t * (size_t)count);
    memcpy(out->measured, xyz + 3 * first, sizeof *xyz * 3 * (size_t)count);
    list_values(base, opt, out->t[count - 1] - opt->launch_time, out->values);
    double typical[MAX_VALUES], knot_x[64], knot_y[64];
    int knots = 0;
    for (int i = 0; i < values; i++) {
        typical[i] = fmax(fabs(out->values[i].initial), typical_of[out->values[i].kind]);
        if (out->values[i].kind == FELDS_FIT_FRICTION_CURVE)
            knot_x[knots++] = out->values[i].knot_time;
    }
    struct model m = {base,     opt->rtol > 0 ? opt->rtol : 1e-10, opt->sigma, values,
                      out->values, typical, count, out->t, out->measured, opt->launch_time,
                      knot_x,   knot_y,  out->fitted, out->fitted_velocity, {0}};
    double x0[MAX_VALUES];
    for (int i = 0; i < values; i++)
        x0[i] = out->values[i].initial;
    if ((st = simulate(&m, x0, err)) != FELDS_OK) {
        felds_fit_result_free(out);
        return st;
    }
    out->rms_initial = rms_of(&m);
    if ((st = solve(&m, out, opt, err)) != FELDS_OK) {
        felds_fit_result_free(out);
        return st;
    }
    out->flight = m.flight;
    return FELDS_OK;
}

void felds_fit_result_free(struct felds_fit_result *r)
{
    free(r->values);
    memset(r, 0, sizeof *r);
}

double felds_fit_value_of(const struct felds_fit_result *r, int kind, double *error)
{
    for (int i = 0; i < r->count; i++)
        if (r->values[i].kind == kind) {
            *error = r->values[i].error;
            return r->values[i].value;
        }
    *error = NAN;
    return NAN;
}

/* ---- output ---------------------------------------------------------------------------------- */

/* The measured velocity, by Savitzky-Golay over 21 samples (NaN for fewer than 5 points). */
static int measured_velocity(const struct felds_fit_result *r, double *vel,
                             struct felds_error *err)
{
    long window = r->points >= 21 ? 21 : (r->points - 1) / 2 * 2 + 1;
    if (window < 5) {
        for (long i = 0; i < 3 * r->points; i++)
            vel[i] = NAN;
        return FELDS_OK;
    }
    const struct felds_smooth_options so = {FELDS_SMOOTH_SAVGOL, (int)window, 1, 2};
    return felds_smooth(r->t, r->measured, r->points, 3, &so, NULL, vel, NULL, err);
}

static const char *const csv_columns[] = {"t_s",        "x_m",        "y_m",        "z_m",
                                          "fit_x_m",    "fit_y_m",    "fit_z_m",    "fit_vx_m_s",
                                          "fit_vy_m_s", "fit_vz_m_s", "vz_m_s"};
enum { CSV_COLUMNS = sizeof csv_columns / sizeof *csv_columns };

static int write_figure(const char *dir, const char *name, const char *format,
                        const struct felds_plot *p, struct felds_error *err)
{
    char file[64], path[FELDS_PATH_MAX];
    snprintf(file, sizeof file, "%s.%s", name, format);
    int st = felds_output_join(path, sizeof path, dir, file, err);
    return st == FELDS_OK ? felds_plot_write(p, path, err) : st;
}

/* Position (height and distance from the axis), approach speed and residuals in time. */
static int figures(const struct felds_fit_result *r, const double *vel, const char *dir,
                   const char *format, struct felds_error *err)
{
    const long n = r->points;
    double *buf = malloc(sizeof(double) * 9 * (size_t)n);
    if (!buf)
        return felds_error_set(err, FELDS_ERR_NOMEM, "out of memory");
    double *z = buf, *zf = z + n, *lat = zf + n, *latf = lat + n, *v = latf + n, *vf = v + n;
    double *dx = vf + n, *dy = dx + n, *dz = dy + n;
    for (long i = 0; i < n; i++) {
        const double *m = r->measured + 3 * i, *f = r->fitted + 3 * i;
        z[i] = 1e3 * m[2], zf[i] = 1e3 * f[2];
        lat[i] = 1e3 * hypot(m[0], m[1]), latf[i] = 1e3 * hypot(f[0], f[1]);
        v[i] = 1e3 * -vel[3 * i + 2], vf[i] = 1e3 * -r->fitted_velocity[3 * i + 2];
        dx[i] = 1e3 * (m[0] - f[0]), dy[i] = 1e3 * (m[1] - f[1]), dz[i] = 1e3 * (m[2] - f[2]);
    }
    const int N = (int)n;
    struct felds_plot_series ps[4] = {{r->t, z, N, "height, measured", 0},
                                      {r->t, zf, N, "height, fitted", 1},
                                      {r->t, lat, N, "off the axis, measured", 0},
                                      {r->t, latf, N, "off the axis, fitted", 1}};
    struct felds_plot pp = {.title = "Measured and fitted position",
                            .xlabel = "time (s)",
                            .ylabel = "mm",
                            .series = ps,
                            .nseries = 4};
    struct felds_plot_series vs[2] = {{r->t, v, N, "measured (Savitzky-Golay)", 0},
                                      {r->t, vf, N, "fitted", 1}};
    struct felds_plot pv = {.title = "Measured and fitted approach speed",
                            .xlabel = "time (s)",
                            .ylabel = "mm/s",
                            .series = vs,
                            .nseries = 2};
    struct felds_plot_series rs[3] = {
        {r->t, dx, N, "x", 0}, {r->t, dy, N, "y", 0}, {r->t, dz, N, "z", 0}};
    struct felds_plot pr = {.title = "Residuals: measured less fitted",
                            .xlabel = "time (s)",
                            .ylabel = "mm",
                            .series = rs,
                            .nseries = 3};
    int st = write_figure(dir, "fit_position", format, &pp, err);
    if (st == FELDS_OK)
        st = write_figure(dir, "fit_velocity", format, &pv, err);
    if (st == FELDS_OK)
        st = write_figure(dir, "fit_residual", format, &pr, err);
    free(buf);
    return st;
}

static int write_csv(const struct felds_fit_result *r, const double *vel, const char *dir,
                     struct felds_error *err)
{
    double *rows = malloc(sizeof(double) * CSV_COLUMNS * (size_t)r->points);
    if (!rows)
        return felds_error_set(err, FELDS_ERR_NOMEM, "out of memory");
    for (long i = 0; i < r->points; i++) {
        double *row = rows + CSV_COLUMNS * i;
        row[0] = r->t[i];
        for (int k = 0; k < 3; k++) {
            row[1 + k] = r->measured[3 * i + k];
            row[4 + k] = r->fitted[3 * i + k];
            row[7 + k] = r->fitted_velocity[3 * i + k];
        }
        row[10] = vel[3 * i + 2];
    }
    char path[FELDS_PATH_MAX];
    int st = felds_output_join(path, sizeof path, dir, "fit.csv", err);
    if (st == FELDS_OK)
        st = felds_csv_write(path, csv_columns, CSV_COLUMNS, (int)r->points, rows, err);
    free(rows);
    return st;
}

int felds_fit_write(const struct felds_fit_result *r, const char *dir, const char *format,
                    struct felds_error *err)
{
    double *vel = malloc(sizeof *vel * 3 * (size_t)r->points);
    if (!vel)
        return felds_error_set(err, FELDS_ERR_NOMEM, "out of memory");
    int st = measured_velocity(r, vel, err);
    if (st == FELDS_OK)
        st = write_csv(r, vel, dir, err);
    if (st == FELDS_OK)
        st = figures(r, vel, dir, format, err);
    free(vel);
    return st;
}
