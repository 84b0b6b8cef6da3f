/* felds — the SEC's lumped model: modes and frequency response. */
#include "felds/sec.h"
#include "felds/constants.h"
#include "felds/flight.h"

#include <complex.h>
#include <gsl/gsl_complex_math.h>
#include <gsl/gsl_eigen.h>
#include <gsl/gsl_linalg.h>
#include <gsl/gsl_errno.h>
#include <gsl/gsl_odeiv2.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static int need(struct felds_error *err, const char *key)
{
    felds_error_set(err, FELDS_ERR_MISSING, "required for the SEC");
    felds_error_locate(err, NULL, 0, key);
    return FELDS_ERR_MISSING;
}

/* One damper's dashpot from its damping ratio on the magnet's mass (eq. 3.1): a property
 * of the rubber, the same whether the probe is docked or not. */
static double damper_dashpot(const struct felds_sec *s)
{
    return 2.0 * s->dampers.damping_ratio * sqrt(s->magnet_mass * s->dampers.stiffness);
}

int felds_sec_model_from_config(const struct felds_config *cfg, int with_probe,
                                struct felds_sec_model *out, struct felds_error *err)
{
    const struct felds_sec *s = &cfg->sec;
    if (isnan(s->structure_mass))
        return need(err, "sec.structure_mass");
    if (isnan(s->magnet_mass))
        return need(err, "sec.magnet_mass");
    if (s->load_cells.count < 1 || isnan(s->load_cells.stiffness))
        return need(err,
                    s->load_cells.count < 1 ? "sec.load_cells.count" : "sec.load_cells.stiffness");
    if (s->dampers.count < 1 || isnan(s->dampers.stiffness) || isnan(s->dampers.damping_ratio))
        return need(err, s->dampers.count < 1          ? "sec.dampers.count"
                         : isnan(s->dampers.stiffness) ? "sec.dampers.stiffness"
                                                       : "sec.dampers.damping_ratio");
    memset(out, 0, sizeof *out);
    out->n = 2;
    out->m[0] = s->structure_mass;
    out->m[1] = s->magnet_mass + (with_probe ? cfg->probe.mass : 0.0);
    double kc = s->load_cells.count * s->load_cells.stiffness;
    double kd = s->dampers.count * s->dampers.stiffness;
    double cd = s->dampers.count * damper_dashpot(s);
    out->k[0][0] = kc + kd, out->k[0][1] = out->k[1][0] = -kd, out->k[1][1] = kd;
    out->c[0][0] = cd, out->c[0][1] = out->c[1][0] = -cd, out->c[1][1] = cd;
    out->cell_stiffness = kc;
    return FELDS_OK;
}

/* The magnet's length, for its default inertia: the pot core's height, else the coil's. */
static double magnet_length(const struct felds_config *cfg)
{
    return cfg->magnet.model == FELDS_MAGNET_POT_CORE && !isnan(cfg->magnet.core.height)
               ? cfg->magnet.core.height
               : cfg->magnet.coil.length;
}

/* The docked probe's centre above the magnet's middle: half the magnet and a probe radius. */
static double probe_height(const struct felds_config *cfg)
{
    double length = magnet_length(cfg);
    return 0.5 * (isnan(length) ? 0 : length) + cfg->probe.radius;
}

/* The plate's and the magnet's moments of inertia about a diameter through their centres. */
static void inertias(const struct felds_config *cfg, double *plate, double *magnet)
{
    const struct felds_sec *s = &cfg->sec;
    double rc = s->load_cells.radius, a = felds_flight_face_radius(cfg), length = magnet_length(cfg);
    *plate = isnan(s->structure_inertia) ? s->structure_mass * rc * rc / 4 : s->structure_inertia;
    *magnet = isnan(s->magnet_inertia)
                  ? s->magnet_mass * (3 * a * a + (isnan(length) ? 0 : length * length)) / 12
                  : s->magnet_inertia;
}


int felds_sec_rocking_from_config(const struct felds_config *cfg, int with_probe,
                                  struct felds_sec_model *out, struct felds_error *err)
{
    int st = felds_sec_model_from_config(cfg, with_probe, out, err);
    if (st != FELDS_OK)
        return st;
    const struct felds_sec *s = &cfg->sec;
    if (isnan(s->load_cells.radius))
        return need(err, "sec.load_cells.radius");
    if (isnan(s->dampers.radius))
        return need(err, "sec.dampers.radius");
    double rc = s->load_cells.radius, rd = s->dampers.radius, i1, i2;
    inertias(cfg, &i1, &i2);
    if (with_probe) { /* on the face, its centre a radius beyond it */
        double d = probe_height(cfg);
        i2 += cfg->probe.mass * d * d;
    }
    double kc = 0.5 * s->load_cells.count * s->load_cells.stiffness * rc * rc;
    double kd = 0.5 * s->dampers.count * s->dampers.stiffness * rd * rd;
    double cd = 0.5 * s->dampers.count * damper_dashpot(s) * rd * rd;
    out->m[0] = i1, out->m[1] = i2;
    out->k[0][0] = kc + kd, out->k[0][1] = out->k[1][0] = -kd, out->k[1][1] = kd;
    out->c[0][0] = cd, out->c[0][1] = out->c[1][0] = -cd, out->c[1][1] = cd;
    out->cell_stiffness = kc;
    return FELDS_OK;
}

struct mode {
    double f, xi, tilt;
};

static int by_frequency(const void *a, const void *b)
{
    double fa = ((const struct mode *)a)->f, fb = ((const struct mode *)b)->f;
    return (fa > fb) - (fa < fb);
}

/* ---- the two rigid bodies ---------------------------------------------------------------- */

typedef double body_matrix[FELDS_SEC_BODY_DOF][FELDS_SEC_BODY_DOF];

/* Body b (0 the plate, 1 the magnet) gains a mass m with its centre at p and a moment of
 * inertia j about any horizontal axis through that centre: the kinetic energy of
 * m (u' + s'.p)^2 / 2 + j |s'|^2 / 2. */
static void add_mass(struct felds_sec_body *out, int b, double m, const double p[2], double j)
{
    const double w[3] = {1, p[0], p[1]};
    for (int i = 0; i < 3; i++) {
        for (int k = 0; k < 3; k++)
            out->M[3 * b + i][3 * b + k] += m * w[i] * w[k] + (i == k && i > 0 ? j : 0);
        out->load[3 * b + i] += m * w[i];
    }
}

/* A spring (or dashpot) k along z at p between body b0 (-1: the fixed platform) and b1:
 * its stretch is (u1 + s1.p) - (u0 + s0.p). */
static void add_spring(body_matrix K, int b0, int b1, double k, const double p[2])
{
    const double w[3] = {1, p[0], p[1]};
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++) {
            double kk = k * w[i] * w[j];
            K[3 * b1 + i][3 * b1 + j] += kk;
            if (b0 < 0)
                continue;
            K[3 * b0 + i][3 * b0 + j] += kk;
            K[3 * b0 + i][3 * b1 + j] -= kk;
            K[3 * b1 + i][3 * b0 + j] -= kk;
        }
}

static int body_range(const struct felds_config *cfg, struct felds_error *err, const char *key,
                      const char *what)
{
    felds_error_set(err, FELDS_ERR_RANGE, "%s", what);
    felds_error_locate(err, cfg->source, 0, key);
    return FELDS_ERR_RANGE;
}

int felds_sec_body_from_config(const struct felds_config *cfg, int with_probe,
                               const double probe_at[2], struct felds_sec_body *out,
                               struct felds_error *err)
{
    struct felds_sec_model axial;
    int st = felds_sec_model_from_config(cfg, 0, &axial, err);
    if (st != FELDS_OK)
        return st;
    const struct felds_sec *s = &cfg->sec;
    int n = s->load_cells.count, nd = s->dampers.count;
    if (n > FELDS_SEC_MAX_CELLS)
        return body_range(cfg, err, "sec.load_cells.count", "at most 64 load cells");
    memset(out, 0, sizeof *out);
    out->tilting =
        !isnan(s->load_cells.radius) && !isnan(s->dampers.radius) && n >= 3 && nd >= 3;
    double rc = out->tilting ? s->load_cells.radius : 0, rd = out->tilting ? s->dampers.radius : 0;
    const double *offset = s->magnet_offset;
    if (out->tilting && !(hypot(offset[0], offset[1]) < rd))
        return body_range(cfg, err, "sec.magnet_offset.x",
                          "the magnet's centre of mass must lie inside the dampers' circle");
    double i1, i2;
    inertias(cfg, &i1, &i2);
    static const double axis[2] = {0, 0};
    add_mass(out, 0, s->structure_mass, axis, out->tilting ? i1 : 0);
    add_mass(out, 1, s->magnet_mass, offset, out->tilting ? i2 : 0);
    if (with_probe) {
        double h = probe_height(cfg);
        add_mass(out, 1, cfg->probe.mass, probe_at, cfg->probe.mass * h * h);
    }
    out->cells = n;
    out->cell_stiffness = s->load_cells.stiffness;
    double cd = damper_dashpot(s);
    for (int k = 0; k < n; k++) {
        double a = 2 * FELDS_PI * k / n;
        out->cell_at[k][0] = rc * cos(a), out->cell_at[k][1] = rc * sin(a);
        add_spring(out->K, -1, 0, s->load_cells.stiffness, out->cell_at[k]);
    }
    for (int k = 0; k < nd; k++) {
        double a = 2 * FELDS_PI * (k + 0.5) / nd, q[2] = {rd * cos(a), rd * sin(a)};
        add_spring(out->K, 0, 1, s->dampers.stiffness, q);
        add_spring(out->C, 0, 1, cd, q);
    }
    return FELDS_OK;
}

/* M^-1, or without tilt the heave's 1/m alone (the slopes held by whatever holds them). */
static int body_inverse(const struct felds_sec_body *b, body_matrix inv)
{
    memset(inv, 0, sizeof(body_matrix));
    if (!b->tilting) {
        inv[0][0] = 1 / b->M[0][0], inv[3][3] = 1 / b->M[3][3];
        return FELDS_OK;
    }
    int n = FELDS_SEC_BODY_DOF, sign, st = FELDS_ERR_NOMEM;
    gsl_matrix *m = gsl_matrix_alloc((size_t)n, (size_t)n), *r = gsl_matrix_alloc((size_t)n, (size_t)n);
    gsl_permutation *p = gsl_permutation_alloc((size_t)n);
    if (m && r && p) {
        for (int i = 0; i < n; i++)
            for (int j = 0; j < n; j++)
                gsl_matrix_set(m, (size_t)i, (size_t)j, b->M[i][j]);
        st = gsl_linalg_LU_decomp(m, p, &sign) || gsl_linalg_LU_invert(m, p, r) ? FELDS_ERR_NUMERIC
                                                                                 : FELDS_OK;
        for (int i = 0; st == FELDS_OK && i < n; i++)
            for (int j = 0; j < n; j++)
                inv[i][j] = gsl_matrix_get(r, (size_t)i, (size_t)j);
    }
    gsl_matrix_free(m);
    gsl_matrix_free(r);
    gsl_permutation_free(p);
    return st;
}

int felds_sec_body_modes(const struct felds_sec_body *body, double freq[FELDS_SEC_BODY_DOF],
                         double xi[FELDS_SEC_BODY_DOF], double tilt[FELDS_SEC_BODY_DOF],
                         struct felds_error *err)
{
    enum { N = FELDS_SEC_BODY_DOF, N2 = 2 * FELDS_SEC_BODY_DOF };
    if (!body->tilting)
        return felds_error_set(err, FELDS_ERR_INVALID,
                               "the SEC tilts only with the cells' and dampers' radii "
                               "(sec.load_cells.radius, sec.dampers.radius) and three or more "
                               "of each");
    body_matrix inv;
    if (body_inverse(body, inv) != FELDS_OK)
        return felds_error_set(err, FELDS_ERR_NUMERIC, "the SEC's mass matrix is singular");
    gsl_matrix *a = gsl_matrix_calloc(N2, N2);
    gsl_vector_complex *eval = gsl_vector_complex_alloc(N2);
    gsl_matrix_complex *evec = gsl_matrix_complex_alloc(N2, N2);
    gsl_eigen_nonsymmv_workspace *w = gsl_eigen_nonsymmv_alloc(N2);
    int st = a && eval && evec && w ? FELDS_OK : FELDS_ERR_NOMEM;
    for (int i = 0; st == FELDS_OK && i < N; i++) { /* q'' = -M^-1 (K q + C q') */
        gsl_matrix_set(a, (size_t)i, (size_t)(N + i), 1.0);
        for (int j = 0; j < N; j++) {
            double kk = 0, cc = 0;
            for (int l = 0; l < N; l++)
                kk += inv[i][l] * body->K[l][j], cc += inv[i][l] * body->C[l][j];
            gsl_matrix_set(a, (size_t)(N + i), (size_t)j, -kk);
            gsl_matrix_set(a, (size_t)(N + i), (size_t)(N + j), -cc);
        }
    }
    if (st == FELDS_OK && gsl_eigen_nonsymmv(a, eval, evec, w) != 0)
        st = felds_error_set(err, FELDS_ERR_NUMERIC, "the eigenvalue solver failed");
    struct mode modes[N2];
    int count = 0;
    for (int i = 0; st == FELDS_OK && i < N2; i++) {
        gsl_complex l = gsl_vector_complex_get(eval, (size_t)i);
        if (!(GSL_IMAG(l) > 0) || count == N)
            continue; /* each oscillating mode once */
        double mag = gsl_complex_abs(l), all = 0, tilted = 0;
        for (int k = 0; k < N; k++) { /* kinetic energy by the diagonal masses */
            double e = body->M[k][k] * gsl_complex_abs2(gsl_matrix_complex_get(evec, (size_t)k, (size_t)i));
            all += e;
            tilted += k % 3 ? e : 0;
        }
        modes[count++] = (struct mode){mag / (2.0 * FELDS_PI), -GSL_REAL(l) / mag, tilted / all};
    }
    if (st == FELDS_OK && count != N)
        st = felds_error_set(err, FELDS_ERR_NUMERIC,
                             "a mode is overdamped: the SEC has no %d oscillating modes", N);
    if (st == FELDS_OK) {
        qsort(modes, (size_t)count, sizeof modes[0], by_frequency);
        for (int i = 0; i < N; i++)
            freq[i] = modes[i].f, xi[i] = modes[i].xi, tilt[i] = modes[i].tilt;
    }
    gsl_matrix_free(a);
    gsl_vector_complex_free(eval);
    gsl_matrix_complex_free(evec);
    gsl_eigen_nonsymmv_free(w);
    return st;
}

int felds_sec_modes(const struct felds_sec_model *model, double *freq, double *xi,
                    struct felds_error *err)
{
    int n = model->n, n2 = 2 * n;
    if (n < 1 || n > FELDS_SEC_MAX_DOF)
        return felds_error_set(err, FELDS_ERR_INVALID, "1 to %d degrees of freedom",
                               FELDS_SEC_MAX_DOF);
    gsl_matrix *a = gsl_matrix_calloc((size_t)n2, (size_t)n2);
    gsl_vector_complex *eval = gsl_vector_complex_alloc((size_t)n2);
    gsl_eigen_nonsymm_workspace *w = gsl_eigen_nonsymm_alloc((size_t)n2);
    int st = a && eval && w ? FELDS_OK : FELDS_ERR_NOMEM;
    if (st == FELDS_OK) {
        /* y = (x, v): v' = -M^-1 (K x + C v) */
        for (int i = 0; i < n; i++) {
            gsl_matrix_set(a, (size_t)i, (size_t)(n + i), 1.0);
            for (int j = 0; j < n; j++) {
                gsl_matrix_set(a, (size_t)(n + i), (size_t)j, -model->k[i][j] / model->m[i]);
                gsl_matrix_set(a, (size_t)(n + i), (size_t)(n + j), -model->c[i][j] / model->m[i]);
            }
        }
        if (gsl_eigen_nonsymm(a, eval, w) != 0)
            st = felds_error_set(err, FELDS_ERR_NUMERIC, "the eigenvalue solver failed");
    }
    struct mode modes[2 * FELDS_SEC_MAX_DOF];
    int count = 0;
    for (int i = 0; st == FELDS_OK && i < n2; i++) {
        gsl_complex l = gsl_vector_complex_get(eval, (size_t)i);
        double re = GSL_REAL(l), im = GSL_IMAG(l);
        if (im < 0)
            continue; /* each oscillating mode once */
        double mag = hypot(re, im);
        modes[count++] = (struct mode){mag / (2.0 * FELDS_PI), mag > 0 ? -re / mag : 1.0, 0};
    }
    if (st == FELDS_OK && count != n)
        st = felds_error_set(err, FELDS_ERR_NUMERIC,
                             "a mode is overdamped: the model has no %d oscillating modes", n);
    if (st == FELDS_OK) {
        qsort(modes, (size_t)count, sizeof modes[0], by_frequency);
        for (int i = 0; i < n; i++)
            freq[i] = modes[i].f, xi[i] = modes[i].xi;
    }
    gsl_matrix_free(a);
    gsl_vector_complex_free(eval);
    gsl_eigen_nonsymm_free(w);
    return st;
}

void felds_sec_transmissibility(const struct felds_sec_model *model, int in, double f,
                                double *magnitude, double *phase)
{
    int n = model->n;
    double w = 2.0 * FELDS_PI * f;
    double complex a[FELDS_SEC_MAX_DOF][FELDS_SEC_MAX_DOF + 1];
    for (int i = 0; i < n; i++) {
        for (int j = 0; j < n; j++)
            a[i][j] = model->k[i][j] + I * w * model->c[i][j] - (i == j ? w * w * model->m[i] : 0);
        a[i][n] = i == in ? 1.0 : 0.0;
    }
    /* Gauss–Jordan with partial pivoting on the small complex system */
    for (int col = 0; col < n; col++) {
        int piv = col;
        for (int r = col + 1; r < n; r++)
            if (cabs(a[r][col]) > cabs(a[piv][col]))
                piv = r;
        for (int j = 0; j <= n; j++) {
            double complex t = a[col][j];
            a[col][j] = a[piv][j];
            a[piv][j] = t;
        }
        for (int r = 0; r < n; r++) {
            if (r == col)
                continue;
            double complex factor = a[r][col] / a[col][col];
            for (int j = col; j <= n; j++)
                a[r][j] -= factor * a[col][j];
        }
    }
    double complex t = model->cell_stiffness * a[0][n] / a[0][0];
    *magnitude = cabs(t);
    *phase = carg(t);
}

int felds_cell_chain_from_config(const struct felds_config *cfg, struct felds_cell_chain *out,
                                 struct felds_error *err)
{
    const struct felds_load_cells *lc = &cfg->load_cells;
    const char *missing = isnan(lc->excitation)                 ? "load_cells.excitation"
                          : isnan(lc->sensitivity)              ? "load_cells.sensitivity"
                          : isnan(lc->amplifier_range)          ? "load_cells.amplifier_range"
                          : lc->adc_bits < 1                    ? "load_cells.adc_bits"
                          : isnan(cfg->sec.load_cells.capacity) ? "sec.load_cells.capacity"
                                                                : NULL;
    if (missing)
        return need(err, missing);
    double signal = lc->sensitivity * lc->excitation; /* V at the rated load */
    out->gain = lc->amplifier_range / signal;
    out->lsb = 2.0 * lc->amplifier_range / ldexp(1.0, lc->adc_bits);
    out->resolution = cfg->sec.load_cells.capacity * out->lsb / lc->amplifier_range;
    out->full_scale = cfg->sec.load_cells.capacity * FELDS_G0;
    return FELDS_OK;
}

double felds_cell_record(const struct felds_config *cfg, const struct felds_cell_chain *chain,
                         double f)
{
    double range = cfg->load_cells.amplifier_range;
    double v = f / chain->full_scale * range;
    v = fmax(-range, fmin(range - chain->lsb, v));
    return chain->lsb * floor(v / chain->lsb + 0.5);
}

/* ---- an impact on the recoiling SEC -------------------------------------------------------- */

/* Between its corners (the touch, the push letting go, the parting) the impact is a linear
 * system with a constant load, y' = A y on y = (u1, u2, v1, v2, x3, v3, 1): the plate and
 * the magnet on their springs, the probe's surface x3, and a 1 that carries the pull. Its
 * flow over a step is the matrix exponential, exact to rounding: a contact costs some
 * hundred 7 x 7 products instead of an integration. */
enum { NS = 7 };
typedef double sec_matrix[NS][NS];

struct contact {
    const struct felds_sec_model *m;
    double m3, k3, c3, hold;
};

/* A for the probe off the face, or touching it (the contact's spring and dashpot, eq. 3.5,
 * taken without the clamp to pushing only: the caller switches where the push lets go). */
static void system_matrix(const struct contact *c, int touching, sec_matrix A)
{
    const struct felds_sec_model *m = c->m;
    memset(A, 0, sizeof(sec_matrix));
    A[0][2] = A[1][3] = A[4][5] = 1;
    for (int i = 0; i < 2; i++)
        for (int j = 0; j < 2; j++) {
            A[2 + i][j] = -m->k[i][j] / m->m[i];
            A[2 + i][2 + j] = -m->c[i][j] / m->m[i];
        }
    A[3][6] = c->hold / m->m[1]; /* the pull draws the magnet towards the probe, +z ... */
    A[5][6] = -c->hold / c->m3;  /* ... and the probe towards the magnet */
    if (!touching)
        return;
    /* the push k3 (u2 - x3) + c3 (v2 - v3): on the magnet -z, on the probe +z */
    const double col[4] = {1, 4, 3, 5}, sign[4] = {1, -1, 1, -1};
    for (int k = 0; k < 4; k++) {
        double g = (k < 2 ? c->k3 : c->c3) * sign[k];
        A[3][(int)col[k]] -= g / m->m[1];
        A[5][(int)col[k]] += g / c->m3;
    }
}

static void multiply(sec_matrix a, sec_matrix b, sec_matrix out)
{
    sec_matrix r;
    for (int i = 0; i < NS; i++)
        for (int j = 0; j < NS; j++) {
            double sum = 0;
            for (int k = 0; k < NS; k++)
                sum += a[i][k] * b[k][j];
            r[i][j] = sum;
        }
    memcpy(out, r, sizeof r);
}

static void apply(sec_matrix a, double y[NS])
{
    double r[NS];
    for (int i = 0; i < NS; i++) {
        r[i] = 0;
        for (int k = 0; k < NS; k++)
            r[i] += a[i][k] * y[k];
    }
    memcpy(y, r, sizeof r);
}

/* A frequency above every one of A's: the square root of its largest stiffness row plus its
 * largest damping row (positions are columns 0, 1, 4; velocities 2, 3, 5). */
static double top_rate(sec_matrix A)
{
    static const int pos[3] = {0, 1, 4}, vel[3] = {2, 3, 5};
    double kk = 0, cc = 0;
    for (int r = 0; r < 3; r++) {
        double sk = 0, sc = 0;
        for (int k = 0; k < 3; k++)
            sk += fabs(A[vel[r]][pos[k]]), sc += fabs(A[vel[r]][vel[k]]);
        kk = fmax(kk, sk), cc = fmax(cc, sc);
    }
    return sqrt(kk) + cc + 1;
}

/* E = e^(A t): the Taylor series at t / 2^s, where the rate times the step is at most 1/4,
 * then squared s times. */
static void exponential(sec_matrix A, double t, sec_matrix E)
{
    int s = 0;
    for (double r = top_rate(A) * fabs(t); r > 0.25; r *= 0.5)
        s++;
    double tau = ldexp(t, -s);
    sec_matrix term;
    memset(E, 0, sizeof(sec_matrix));
    for (int i = 0; i < NS; i++)
        E[i][i] = 1;
    memcpy(term, E, sizeof term);
    for (int k = 1; k <= 20; k++) {
        sec_matrix At;
        for (int i = 0; i < NS; i++)
            for (int j = 0; j < NS; j++)
                At[i][j] = A[i][j] * tau / k;
        multiply(term, At, term);
        for (int i = 0; i < NS; i++)
            for (int j = 0; j < NS; j++)
                E[i][j] += term[i][j];
    }
    for (int i = 0; i < s; i++)
        multiply(E, E, E);
}

/* The contact law's spring and dashpot before the clamp to pushing only: the push lets go
 * where this falls through 0. */
static double unclamped_push(const struct contact *c, const double y[NS])
{
    return c->k3 * (y[1] - y[4]) + c->c3 * (y[3] - y[5]);
}

/* The series of e^(A x) y in x: T[k] = A^k y / k!. Within one step (a tenth of the contact:
 * the rate times x below 0.4) TERMS terms are exact to rounding. */
enum { TERMS = 16 };

/* out = A y for a system matrix (system_matrix's): the positions' rows are the velocities
 * themselves and the constant's row is 0, so only the velocities' rows are sums: the same
 * numbers as apply, in less than half the work. */
static void apply_system(sec_matrix A, const double y[NS], double out[NS])
{
    static const int sums[3] = {2, 3, 5};
    out[0] = y[2], out[1] = y[3], out[4] = y[5], out[6] = 0;
    for (int r = 0; r < 3; r++) {
        const double *row = A[sums[r]];
        double sum = 0;
        for (int k = 0; k < NS; k++)
            sum += row[k] * y[k];
        out[sums[r]] = sum;
    }
}

static void taylor(sec_matrix A, const double y[NS], double T[TERMS][NS])
{
    memcpy(T[0], y, sizeof T[0]);
    for (int k = 1; k < TERMS; k++) {
        apply_system(A, T[k - 1], T[k]);
        for (int i = 0; i < NS; i++)
            T[k][i] /= k;
    }
}

static void taylor_at(double T[TERMS][NS], double x, double y[NS])
{
    for (int i = 0; i < NS; i++) {
        double sum = T[TERMS - 1][i];
        for (int k = TERMS - 2; k >= 0; k--)
            sum = sum * x + T[k][i];
        y[i] = sum;
    }
}

/* y <- e^(A t) y, for t within one step. */
static void flow(sec_matrix A, double t, double y[NS])
{
    double T[TERMS][NS];
    taylor(A, y, T);
    taylor_at(T, t, y);
}

/* What a corner is: the push letting go, or the surfaces parting (compression 0); linear in
 * the state. */
static double corner_value(const struct contact *c, int parting, const double y[NS])
{
    return parting ? y[1] - y[4] : unclamped_push(c, y);
}

static double polynomial(const double *a, int n, double x)
{
    double sum = a[n - 1];
    for (int k = n - 2; k >= 0; k--)
        sum = sum * x + a[k];
    return sum;
}

/* y moves on to the corner within the step h from it, where corner_value falls from > 0
 * to <= 0: a root of the series of corner_value along the flow (the value is linear in the
 * state, so its series is the states' series' values), found by the Illinois variant of
 * false position to 1e-15 of the step; the time taken. */
static double to_corner(const struct contact *c, int parting, sec_matrix A, double y[NS],
                        double h)
{
    double T[TERMS][NS], v[TERMS];
    taylor(A, y, T);
    for (int k = 0; k < TERMS; k++)
        v[k] = corner_value(c, parting, T[k]);
    double a = 0, b = h;
    double fa = v[0], fb = polynomial(v, TERMS, h);
    int side = 0;
    double last = -1;
    for (int k = 0; k < 100 && b - a > 1e-15 * h; k++) {
        double x = fa != fb ? b - fb * (b - a) / (fb - fa) : 0.5 * (a + b);
        if (!(x > a && x < b))
            x = 0.5 * (a + b);
        if (fabs(x - last) <= 1e-15 * h)
            break; /* converged: the estimates stand still */
        last = x;
        double fx = polynomial(v, TERMS, x);
        if (fx > 0) {
            a = x, fa = fx;
            if (side == -1)
                fb *= 0.5;
            side = -1;
        } else {
            b = x, fb = fx;
            if (side == 1)
                fa *= 0.5;
            side = 1;
        }
    }
    taylor_at(T, b, y);
    return b;
}

/* The flow over one step h, touching and apart, for a pull of 0 and of 1 N: the flow is
 * affine in the pull (it enters through the constant 1 alone), so any pull's is a blend of
 * the two. Kept per thread for the last model, probe, contact and step, which a flight's
 * contacts share: its many contacts then take no exponential. */
struct step_flows {
    double key[15];
    sec_matrix flow[2][2]; /* [touching][pull of 0 or 1 N] */
};
static _Thread_local struct step_flows cached;

static void step_flows(const struct contact *c, double h, sec_matrix touching,
                       sec_matrix apart, sec_matrix step_touching, sec_matrix step_apart)
{
    const struct felds_sec_model *m = c->m;
    double key[15] = {m->m[0],    m->m[1],    m->k[0][0], m->k[0][1], m->k[1][0],
                      m->k[1][1], m->c[0][0], m->c[0][1], m->c[1][0], m->c[1][1],
                      c->m3,      c->k3,      c->c3,      h,          1};
    if (memcmp(key, cached.key, sizeof key) != 0) {
        for (int pull = 0; pull < 2; pull++) {
            struct contact unit = *c;
            unit.hold = pull;
            for (int t = 0; t < 2; t++) {
                sec_matrix A;
                system_matrix(&unit, t, A);
                exponential(A, h, cached.flow[t][pull]);
            }
        }
        memcpy(cached.key, key, sizeof key);
    }
    sec_matrix *out[2] = {(sec_matrix *)step_apart, (sec_matrix *)step_touching};
    for (int t = 0; t < 2; t++) {
        memcpy(*out[t], cached.flow[t][0], sizeof(sec_matrix));
        for (int i = 0; i < NS; i++)
            (*out[t])[i][NS - 1] += c->hold * (cached.flow[t][1][i][NS - 1] -
                                               cached.flow[t][0][i][NS - 1]);
    }
    system_matrix(c, 1, touching);
    system_matrix(c, 0, apart);
}

/* From the touch (state y) for at most dt in steps h, until the probe has come off the face:
 * 1 if it did (*elapsed the time), 0 if it stayed on. */
static int contact_run(const struct contact *c, double y[NS], double dt, double h,
                       double *elapsed)
{
    sec_matrix touching, apart, step_touching, step_apart;
    step_flows(c, h, touching, apart, step_touching, step_apart);
    int pushing = unclamped_push(c, y) > 0;
    double t = 0;
    while (t < dt) {
        double next[NS];
        memcpy(next, y, sizeof next);
        apply(pushing ? step_touching : step_apart, next);
        if (pushing && unclamped_push(c, next) <= 0) {
            t += to_corner(c, 0, touching, y, h); /* no step straddles the kink */
            pushing = 0;
            continue;
        }
        if (!pushing && next[1] - next[4] <= 0 && next[5] >= next[3]) {
            *elapsed = t + to_corner(c, 1, apart, y, h); /* the parting itself */
            return 1;
        }
        memcpy(y, next, sizeof next);
        t += h;
        if (!pushing && y[1] - y[4] > 0 && unclamped_push(c, y) > 0)
            pushing = 1; /* the pull closed them again before they parted */
    }
    *elapsed = t;
    return 0;
}

/* A probe still on the face after this many contact half periods stays there: a free bounce
 * lasts one, and the pull cannot let it go later with speed to spare. */
#define STUCK_PERIODS 3

int felds_sec_contact(const struct felds_sec_model *model, double m3, double k3, double c3,
                      double hold, struct felds_sec_state *s, double *v3, double *duration,
                      int *stuck, struct felds_error *err)
{
    if (!(m3 > 0) || !(k3 > 0) || !(c3 >= 0) || !(hold >= 0))
        return felds_error_set(err, FELDS_ERR_INVALID,
                               "the impact needs a probe mass and contact stiffness > 0, and no "
                               "negative damping or pull");
    const struct contact c = {model, m3, k3, c3, hold};
    double mu = m3 * model->m[1] / (m3 + model->m[1]);
    double period = FELDS_PI * sqrt(mu / k3); /* the contact's half period, undamped */
    double y[NS] = {s->u[0], s->u[1], s->v[0], s->v[1], s->u[1], *v3, 1};
    /* the flows are exact: the step only sets how finely the corners are looked for */
    *stuck = !contact_run(&c, y, STUCK_PERIODS * period, period / 10, duration);
    s->u[0] = y[0], s->u[1] = y[1], s->v[0] = y[2], s->v[1] = y[3];
    *v3 = *stuck ? y[3] : y[5];
    return FELDS_OK;
}

/* The free SEC's flow (no probe: only the pull's reaction on the magnet) over the powers of
 * two of a base step, for a pull of 0 and of 1 N (affine in the pull, as the step flows),
 * kept per thread for the last model: a free interval of any length is then the base step's
 * remainder by the series and one product with a vector per bit of its count of steps. */
#define FREE_BASE 0x1p-16 /* s: the fastest free mode times it stays below 0.1 */
#define FREE_POWERS 31    /* up to 2^14 s */
struct free_flows {
    double key[10];
    sec_matrix A[2], power[2][FREE_POWERS]; /* [pull of 0 or 1 N] */
};
static _Thread_local struct free_flows free_cached;

static void free_matrix(const struct felds_sec_model *m, double pull, sec_matrix A)
{
    const struct contact c = {m, 1, 0, 0, pull};
    system_matrix(&c, 0, A);
    A[5][6] = 0;
}

static const struct free_flows *free_flows(const struct felds_sec_model *m)
{
    double key[10] = {m->m[0],    m->m[1],    m->k[0][0], m->k[0][1], m->k[1][0],
                      m->k[1][1], m->c[0][0], m->c[0][1], m->c[1][0], m->c[1][1]};
    struct free_flows *f = &free_cached;
    if (memcmp(key, f->key, sizeof key) != 0) {
        for (int pull = 0; pull < 2; pull++) {
            free_matrix(m, pull, f->A[pull]);
            exponential(f->A[pull], FREE_BASE, f->power[pull][0]);
            for (int k = 1; k < FREE_POWERS; k++)
                multiply(f->power[pull][k - 1], f->power[pull][k - 1], f->power[pull][k]);
        }
        memcpy(f->key, key, sizeof key);
    }
    return f;
}

int felds_sec_free(const struct felds_sec_model *model, double pull, struct felds_sec_state *s,
                   double dt, struct felds_error *err)
{
    (void)err;
    if (!(dt > 0) || (pull == 0 && s->u[0] == 0 && s->u[1] == 0 && s->v[0] == 0 && s->v[1] == 0))
        return FELDS_OK; /* at rest it stays so */
    const struct free_flows *f = free_flows(model);
    double steps = floor(dt / FREE_BASE);
    if (!(steps < ldexp(1.0, FREE_POWERS)))
        return felds_error_set(err, FELDS_ERR_RANGE, "the SEC's free motion over %g s", dt);
    double y[NS] = {s->u[0], s->u[1], s->v[0], s->v[1], 0, 0, 1};
    sec_matrix A;
    free_matrix(model, pull, A);
    flow(A, dt - steps * FREE_BASE, y); /* the remainder, below one base step */
    unsigned long n = (unsigned long)steps;
    for (int k = 0; n; k++, n >>= 1) {
        if (!(n & 1))
            continue;
        const sec_matrix *p0 = &f->power[0][k], *p1 = &f->power[1][k];
        double pulled = pull * y[NS - 1];
        apply(*(sec_matrix *)p0, y);
        for (int i = 0; i < NS; i++)
            y[i] += pulled * ((*p1)[i][NS - 1] - (*p0)[i][NS - 1]);
    }
    s->u[0] = y[0], s->u[1] = y[1], s->v[0] = y[2], s->v[1] = y[3];
    return FELDS_OK;
}

/* ---- the drop timeline ------------------------------------------------------------------- */

/* The drop on the body model: y = (q, u3, q', v3), q the bodies' six coordinates (see
 * felds_sec_body), u3 and v3 the probe's along +z (down, towards the GUN) from where the
 * springs rest. The probe comes from below and meets the face at `at`: the contact is
 * compressed by p = (u1 + s1.at) - u3 > 0 and pushes the probe down, the magnet up; the
 * magnet's pull draws them together. */
enum { NQ = FELDS_SEC_BODY_DOF, SIM_U3 = NQ, SIM_V = NQ + 1, SIM_V3 = 2 * NQ + 1, SIM_N };

/* A body model's accelerations as a sparse affine map, q'' = g G + push H - sum a (q, q'):
 * M^-1 applied once at set-up, and the zeros of the symmetric arrangement skipped. */
struct flow {
    int n;
    unsigned char row[2 * NQ * NQ], col[2 * NQ * NQ]; /* col: y's index of q or q' */
    double a[2 * NQ * NQ];
    double gravity[NQ], push[NQ];
};

struct sim {
    struct felds_sec_body alone, docked; /* docked: the probe stuck at `at` */
    body_matrix inv_alone, inv_docked;
    struct flow flow_alone, flow_docked;
    double at[2];      /* m, where the probe meets the face */
    double m3, k3, c3; /* the probe and its contact; k3 = 0: stuck to the magnet */
    double g, hold;
    int probe; /* 0 before impact, 1 after */
};

static void flow_of(const struct felds_sec_body *b, body_matrix inv, const double at[2],
                    struct flow *f)
{
    const double w[NQ] = {0, 0, 0, 1, at[0], at[1]}; /* where a push on the face goes */
    f->n = 0;
    for (int i = 0; i < NQ; i++) {
        f->gravity[i] = f->push[i] = 0;
        for (int j = 0; j < NQ; j++)
            f->gravity[i] += inv[i][j] * b->load[j], f->push[i] += inv[i][j] * w[j];
        for (int j = 0; j < 2 * NQ; j++) {
            double a = 0;
            for (int l = 0; l < NQ; l++)
                a += inv[i][l] * (j < NQ ? b->K[l][j] : b->C[l][j - NQ]);
            if (a != 0)
                f->row[f->n] = (unsigned char)i, f->col[f->n] = (unsigned char)(j < NQ ? j : j + 1),
                f->a[f->n++] = a;
        }
    }
}

/* The magnet's face at the probe: its displacement (or velocity) from q (or q'). */
static double face_at(const double q[NQ], const double at[2])
{
    return q[3] + q[4] * at[0] + q[5] * at[1];
}

static int sim_rhs(double t, const double y[], double dy[], void *p)
{
    (void)t;
    const struct sim *s = p;
    int stuck = s->probe && s->k3 == 0, touching = s->probe && s->k3 > 0;
    const struct flow *f = stuck ? &s->flow_docked : &s->flow_alone;
    double push = 0;
    if (touching) {
        double pen = face_at(y, s->at) - y[SIM_U3], rate = face_at(y + SIM_V, s->at) - y[SIM_V3];
        push = s->hold - (pen > 0 ? fmax(0.0, s->k3 * pen + s->c3 * rate) : 0.0);
        dy[SIM_U3] = y[SIM_V3];
        dy[SIM_V3] = s->g - push / s->m3;
    }
    for (int i = 0; i < NQ; i++) {
        dy[i] = y[SIM_V + i];
        dy[SIM_V + i] = s->g * f->gravity[i] + push * f->push[i];
    }
    for (int k = 0; k < f->n; k++)
        dy[SIM_V + f->row[k]] -= f->a[k] * y[f->col[k]];
    if (!touching) { /* the probe rides on the face (or is not there yet) */
        dy[SIM_U3] = face_at(y + SIM_V, s->at);
        dy[SIM_V3] = face_at(dy + SIM_V, s->at);
    }
    return GSL_SUCCESS;
}

/* The static deflection in 1 g: K q = g load (without tilt, the heave's 2 x 2 alone). */
static int preload(const struct felds_sec_body *b, double g, double q[NQ])
{
    memset(q, 0, sizeof(double) * NQ);
    if (!b->tilting) {
        double det = b->K[0][0] * b->K[3][3] - b->K[0][3] * b->K[3][0];
        double f0 = b->load[0] * g, f1 = b->load[3] * g;
        q[0] = (b->K[3][3] * f0 - b->K[0][3] * f1) / det;
        q[3] = (b->K[0][0] * f1 - b->K[3][0] * f0) / det;
        return FELDS_OK;
    }
    gsl_matrix *k = gsl_matrix_alloc(NQ, NQ);
    gsl_vector *rhs = gsl_vector_alloc(NQ), *x = gsl_vector_alloc(NQ);
    gsl_permutation *p = gsl_permutation_alloc(NQ);
    int sign, st = k && rhs && x && p ? FELDS_OK : FELDS_ERR_NOMEM;
    for (int i = 0; st == FELDS_OK && i < NQ; i++) {
        gsl_vector_set(rhs, (size_t)i, g * b->load[i]);
        for (int j = 0; j < NQ; j++)
            gsl_matrix_set(k, (size_t)i, (size_t)j, b->K[i][j]);
    }
    if (st == FELDS_OK && (gsl_linalg_LU_decomp(k, p, &sign) || gsl_linalg_LU_solve(k, p, rhs, x)))
        st = FELDS_ERR_NUMERIC;
    for (int i = 0; st == FELDS_OK && i < NQ; i++)
        q[i] = gsl_vector_get(x, (size_t)i);
    gsl_matrix_free(k);
    gsl_vector_free(rhs);
    gsl_vector_free(x);
    gsl_permutation_free(p);
    return st;
}

/* The probe meets the face and sticks at once: generalised momentum shared,
 * M_docked q'+ = M_alone q'- + m3 v3 (0, 0, 0, 1, at). */
static void stick(const struct sim *s, double y[SIM_N])
{
    double p[NQ], w[NQ] = {0, 0, 0, 1, s->at[0], s->at[1]};
    for (int i = 0; i < NQ; i++) {
        p[i] = s->m3 * y[SIM_V3] * w[i];
        for (int j = 0; j < NQ; j++)
            p[i] += s->alone.M[i][j] * y[SIM_V + j];
    }
    for (int i = 0; i < NQ; i++) {
        y[SIM_V + i] = 0;
        for (int j = 0; j < NQ; j++)
            y[SIM_V + i] += s->inv_docked[i][j] * p[j];
    }
    y[SIM_V3] = face_at(y + SIM_V, s->at);
}

static int sim_setup(const struct felds_config *cfg, const struct felds_sec_drop *drop,
                     struct sim *s, struct felds_error *err)
{
    memset(s, 0, sizeof *s);
    s->at[0] = drop->impact_at[0], s->at[1] = drop->impact_at[1];
    int st = felds_sec_body_from_config(cfg, 0, s->at, &s->alone, err);
    if (st == FELDS_OK)
        st = felds_sec_body_from_config(cfg, 1, s->at, &s->docked, err);
    if (st == FELDS_OK &&
        (body_inverse(&s->alone, s->inv_alone) || body_inverse(&s->docked, s->inv_docked)))
        st = felds_error_set(err, FELDS_ERR_NUMERIC, "the SEC's mass matrix is singular");
    if (st == FELDS_OK) {
        flow_of(&s->alone, s->inv_alone, s->at, &s->flow_alone);
        flow_of(&s->docked, s->inv_docked, s->at, &s->flow_docked);
    }
    s->m3 = cfg->probe.mass;
    s->k3 = isnan(cfg->sec.contact.stiffness) ? 0.0 : cfg->sec.contact.stiffness;
    s->c3 = isnan(cfg->sec.contact.damping) ? 0.0 : cfg->sec.contact.damping;
    s->hold = drop->holding_force;
    s->g = drop->gravity;
    return st;
}

/* Cell k's force (N, positive in tension), held at the rated load by the end stops. */
static void cell_forces(const struct sim *s, const double y[SIM_N], double full, double *force)
{
    const struct felds_sec_body *b = &s->alone;
    for (int k = 0; k < b->cells; k++) {
        double f = b->cell_stiffness * (y[0] + y[1] * b->cell_at[k][0] + y[2] * b->cell_at[k][1]);
        force[k] = fmax(-full, fmin(full, f));
    }
}

/* The events fall between samples: integrate up to each, then change the model. */
static void sim_event(struct sim *s, const struct felds_sec_drop *drop, int e, double y[SIM_N])
{
    if (e == 0) {
        s->g = 0.0;
    } else if (e == 2) {
        s->g = drop->deceleration; /* braking upwards: inertia pulls down, along +z */
    } else {
        s->probe = 1;
        y[SIM_U3] = face_at(y, s->at);
        y[SIM_V3] = -drop->impact_speed; /* moving up into the magnet */
        if (s->k3 == 0)
            stick(s, y);
    }
}

int felds_sec_simulate(const struct felds_config *cfg, const struct felds_sec_drop *drop,
                       felds_sec_sample_fn sample, void *user, struct felds_sec_result *out,
                       struct felds_error *err)
{
    int arrives = !isnan(drop->t_impact);
    if (!(drop->t_release >= 0) ||
        (arrives && (!(drop->t_impact >= drop->t_release) || !(drop->t_end > drop->t_impact) ||
                     !(drop->impact_speed >= 0) || !(drop->holding_force >= 0))) ||
        !(drop->t_end > drop->t_release) || !(drop->sample_rate > 0))
        return felds_error_set(err, FELDS_ERR_INVALID,
                               "the timeline needs 0 <= release <= impact < end, a sample rate, "
                               "and no negative speed or force");
    struct sim s;
    int st = sim_setup(cfg, drop, &s, err);
    double y[SIM_N] = {0};
    if (st == FELDS_OK && preload(&s.alone, s.g, y) != FELDS_OK)
        st = felds_error_set(err, FELDS_ERR_NUMERIC, "the SEC's stiffness matrix is singular");
    if (st != FELDS_OK)
        return st;
    y[SIM_U3] = face_at(y, s.at);
    double full = cfg->sec.load_cells.capacity * FELDS_G0, force[FELDS_SEC_MAX_CELLS];
    memset(out, 0, sizeof *out);
    out->preload = s.alone.cell_stiffness * y[0];

    gsl_odeiv2_system sys = {sim_rhs, NULL, SIM_N, &s};
    /* steps well inside the second mode's period; while the probe comes and goes, 1/50 of a
     * contact, so that none is stepped over: until it has stayed on the face for 50 ms */
    double hmax_free = 1.0 / (50.0 * 150.0), hmax = hmax_free, on_face = 0;
    double hmax_contact = s.k3 > 0 ? fmin(hmax, 0.02 * FELDS_PI * sqrt(s.m3 / s.k3)) : hmax;
    gsl_odeiv2_driver *d =
        gsl_odeiv2_driver_alloc_y_new(&sys, gsl_odeiv2_step_rk8pd, 1e-6, 1e-12, 1e-10);
    if (!d)
        return felds_error_set(err, FELDS_ERR_NOMEM, "out of memory");
    gsl_odeiv2_driver_set_hmax(d, hmax);
    double t = 0, dt = 1.0 / drop->sample_rate, swing = 0, last_big = drop->t_release;
    int done[3] = {0, 0, 0}; /* released, impacted, decelerating */
    double events[3] = {drop->t_release, drop->t_impact, drop->t_end};
    double stop = drop->t_end + (drop->deceleration > 0 ? drop->deceleration_time : 0.0);
    long n = (long)floor(stop * drop->sample_rate + 1e-9);
    for (long i = 0; i <= n && st == FELDS_OK; i++) {
        double next = i * dt;
        for (int e = 0; e < 3 && st == FELDS_OK; e++) {
            if (done[e] || !(events[e] <= next) || (e == 2 && !(drop->deceleration > 0)))
                continue; /* (an impact at NaN never comes) */
            if (gsl_odeiv2_driver_apply(d, &t, events[e], y) != GSL_SUCCESS)
                st = felds_error_set(err, FELDS_ERR_NUMERIC, "the integration failed");
            done[e] = 1;
            sim_event(&s, drop, e, y);
            gsl_odeiv2_driver_reset(d);
        }
        if (st == FELDS_OK && next > t && gsl_odeiv2_driver_apply(d, &t, next, y) != GSL_SUCCESS)
            st = felds_error_set(err, FELDS_ERR_NUMERIC, "the integration failed");
        cell_forces(&s, y, full, force);
        if (sample)
            sample(next, force, s.alone.cells, user);
        out->samples++;
        double largest = 0;
        for (int k = 0; k < s.alone.cells; k++)
            largest = fmax(largest, fabs(force[k]));
        if (done[0] && next >= drop->t_release && !done[2]) {
            out->peak_cell_force = fmax(out->peak_cell_force, largest);
            out->peak_deflection = fmax(out->peak_deflection, largest / full);
        }
        if (done[0] && !done[1] && !done[2]) { /* the free decay after release */
            swing = fmax(swing, largest);
            if (largest > 0.05 * swing)
                last_big = next;
        }
        if (done[1] && s.k3 > 0 && !done[2]) /* in the deceleration nothing holds it */
            out->bounce_gap = fmax(out->bounce_gap, y[SIM_U3] - face_at(y, s.at));
        if (done[1] && s.k3 > 0) {
            on_face = face_at(y, s.at) > y[SIM_U3] ? on_face + dt : 0;
            double want = on_face >= 0.05 ? hmax_free : hmax_contact;
            if (want > hmax) {
                gsl_odeiv2_driver_set_hmax(d, hmax = want);
            } else if (want < hmax) { /* the step first: the driver refuses one above hmax */
                gsl_odeiv2_driver_reset_hstart(d, hmax = want);
                gsl_odeiv2_driver_set_hmax(d, hmax);
            }
        }
    }
    gsl_odeiv2_driver_free(d);
    out->damping_time = last_big - drop->t_release;
    return st;
}

void felds_sec_drop_from_config(const struct felds_config *cfg, struct felds_sec_drop *drop)
{
    double rate = cfg->load_cells.sample_rate;
    *drop = (struct felds_sec_drop){FELDS_ZARM_RELEASE_TIME,
                                    FELDS_ZARM_IMPACT_TIME,
                                    FELDS_ZARM_RELEASE_TIME + cfg->environment.duration,
                                    FELDS_G0,
                                    NAN,
                                    NAN,
                                    isnan(rate) ? 1000 : rate,
                                    FELDS_ZARM_DECELERATION,
                                    FELDS_ZARM_DECELERATION_TIME,
                                    {0, 0}};
}

int felds_sec_drop_for(const struct felds_config *cfg, const struct felds_drop *drop,
                       struct felds_sec_drop *out, struct felds_error *err)
{
    felds_sec_drop_from_config(cfg, out);
    char key[FELDS_ERROR_KEY_MAX] = "load_cells.sample_rate";
    if (drop && !isnan(drop->load_cell_rate)) {
        out->sample_rate = drop->load_cell_rate;
        snprintf(key, sizeof key, "drops.%s.load_cell_rate", drop->name);
    }
    double samples = (out->t_end + out->deceleration_time) * out->sample_rate + 2;
    if (samples <= FELDS_SEC_MAX_SAMPLES)
        return FELDS_OK;
    felds_error_set(err, FELDS_ERR_RANGE, "%.3g Hz gives %.3g samples over the drop (at most %g)",
                    out->sample_rate, samples, FELDS_SEC_MAX_SAMPLES);
    felds_error_locate(err, cfg->source, 0, key);
    return FELDS_ERR_RANGE;
}

int felds_sec_impact_from_flight(const struct felds_config *cfg, struct felds_sec_drop *drop,
                                 struct felds_error *err)
{
    struct felds_flight f;
    struct felds_flight_result r;
    int st = felds_flight_from_config(cfg, NULL, &f, err);
    if (st != FELDS_OK)
        return st;
    st = felds_fly(&f, 1e-9, NULL, NULL, &r, err);
    double at[3] = {0, 0, f.radius + 1e-3}, v[3] = {0, 0, 0};
    struct felds_flight_forces fo;
    if (st == FELDS_OK)
        st = felds_flight_force(&f, 0.0, at, v, &fo, err);
    felds_flight_free(&f);
    if (st != FELDS_OK)
        return st;
    drop->t_impact = drop->t_release + r.t_contact; /* NaN without a contact */
    if (!isnan(r.t_contact))
        drop->impact_at[0] = r.contact_point[0], drop->impact_at[1] = r.contact_point[1];
    if (isnan(drop->impact_speed))
        drop->impact_speed = isnan(r.impact_speed) ? 0.0 : r.impact_speed;
    if (isnan(drop->holding_force))
        drop->holding_force = -fo.magnetic[2];
    return FELDS_OK;
}
