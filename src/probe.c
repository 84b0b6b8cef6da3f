/* felds — forces on iron spheres and active dipoles. */
#include "felds/probe.h"
#include "felds/config.h"
#include "felds/constants.h"
#include "felds/quadrature.h"

#include <gsl/gsl_sf_legendre.h>
#include <math.h>
#include <stdatomic.h>
#include <stdlib.h>
#include <string.h>
#include <threads.h>

#define LMAX_AXIS 120 /* the axial series is cheap: sum far */
#define LMAX_OFF 60   /* the projection costs (L+1)(2L+2) field evaluations */

double felds_sphere_response(const struct felds_sphere *s, int l)
{
    double mu = s->mu_r, beta = s->shell > 0 ? (s->radius - s->shell) / s->radius : 0.0;
    double bl = pow(beta, 2 * l + 1);
    double a = l * mu + l + 1.0, b = (l + 1.0) * mu + l;
    return l * (mu - 1.0) * b * (1.0 - bl) / (a * b - l * (l + 1.0) * (mu - 1.0) * (mu - 1.0) * bl);
}

double felds_sphere_iron_field(const struct felds_sphere *s, double h0)
{
    double mu = s->mu_r, beta = s->shell > 0 ? (s->radius - s->shell) / s->radius : 0.0;
    double b3 = beta * beta * beta;
    /* the shell's potential (B r + C / r^2) cos(theta), C = B (mu - 1) Ri^3 / (2 mu + 1) */
    double coef = 3.0 * h0 / ((mu + 2.0) - 2.0 * (mu - 1.0) * (mu - 1.0) * b3 / (2.0 * mu + 1.0));
    double hmax = beta > 0 ? coef * 3.0 * mu / (2.0 * mu + 1.0) : coef;
    return FELDS_MU0 * mu * fabs(hmax);
}

static double norm3(const double v[3])
{
    return sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
}

/* The degree that makes (R/d)^(2L) < tol, within [2, lmax]. */
static int series_order(double ratio, double tol, int lmax)
{
    int l = (int)ceil(log(tol) / (2.0 * log(ratio))) + 1;
    return l < 2 ? 2 : (l > lmax ? lmax : l);
}

/* On the axis: c_l = -h_(l-1)/l with h the Taylor coefficients of H_axis, and
 * F = 4 pi mu0 sum (l+1) K_l R^(2l+1) c_l c_(l+1) along the axis. */
static int axial_force(const struct felds_source *src, int n, const struct felds_sphere *s,
                       const double c[3], const double axis[3], int order, double f[3])
{
    double t[LMAX_AXIS + 2];
    int st = felds_axial_taylor(src, n, c, order, t);
    if (st != FELDS_OK)
        return st;
    double sum = 0.0, rpow = s->radius * s->radius * s->radius;
    for (int l = 1; l < order; l++) {
        double cl = -t[l - 1] / (FELDS_MU0 * l), cl1 = -t[l] / (FELDS_MU0 * (l + 1));
        sum += (l + 1) * felds_sphere_response(s, l) * rpow * cl * cl1;
        rpow *= s->radius * s->radius;
    }
    for (int k = 0; k < 3; k++)
        f[k] = 4.0 * FELDS_PI * FELDS_MU0 * sum * axis[k];
    return FELDS_OK;
}

/* Anywhere: with A_lm = ∫ H_r Y_lm and P_k,lm = ∫ H_k Y_lm over the unit sphere (field
 * sampled on the sphere's surface, real orthonormal Y_lm), the energy's gradient is
 * F_k = mu0 R^2 sum_l (2l+1)/l K_l sum_m A_lm P_k,lm. Gauss–Legendre in cos(theta) with
 * L+1 nodes and 2L+2 angles in phi integrate the products exactly up to degree 2L+1, so the
 * aliasing error is of the truncation's order.
 *
 * The sums run in a frame (e1, e2, e3) of the caller's choice. With `mirror` set the field is
 * known to be even under e2 -> -e2 (coaxial sources, centre in the e1-e3 plane): half the
 * ring is sampled, H_r, H_1, H_3 keep only cos(m phi) terms, H_2 only sin(m phi), and F_2 = 0. */
struct frame {
    double e[3][3]; /* rows: the frame's unit vectors in global coordinates */
    int mirror;
};

enum { QR, Q1, Q2, Q3, NQ }; /* H_r and the three frame components of H */

/* Fourier channels: which H component (QR, Q1, Q2, Q3) times cos or sin(m phi). Mirrored,
 * only H_r, H_1, H_3 with cos survive and enter F_1, F_3; otherwise all eight. */
static const int channel_q[8] = {QR, Q1, Q2, Q3, QR, Q1, Q2, Q3};
static const int mirror_q[3] = {QR, Q1, Q3};

/* The rings' Gauss–Legendre nodes and the weighted real harmonics on them depend on the
 * order alone: computed once per order on first use, then shared read-only by all threads. */
struct rings {
    double x[LMAX_OFF + 1];
    double cos_phi[2 * LMAX_OFF + 2], sin_phi[2 * LMAX_OFF + 2];
    double *cos_m, *sin_m; /* np rows of order + 1: cos(m phi_j), sin(m phi_j) */
    double *y; /* nt rows of nlm values: Y_lm(theta_i) (sqrt 2 for m > 0) w_i 2 pi / np */
};

static _Atomic(struct rings *) ring_cache[LMAX_OFF + 1];
static mtx_t ring_lock;
static once_flag ring_once = ONCE_FLAG_INIT;

static void ring_lock_init(void)
{
    mtx_init(&ring_lock, mtx_plain);
}

static struct rings *build_rings(int order)
{
    int nt = order + 1, np = 2 * order + 2;
    size_t nlm = (size_t)(order + 1) * (order + 2) / 2;
    struct rings *r = calloc(1, sizeof *r);
    double *y = r ? malloc(sizeof *y * nlm * nt) : NULL;
    double wt[LMAX_OFF + 1], ylm[(LMAX_OFF + 1) * (LMAX_OFF + 2) / 2 + 2 * LMAX_OFF + 4];
    if (!y) {
        free(r);
        return NULL;
    }
    r->cos_m = malloc(sizeof *r->cos_m * (size_t)np * (order + 1));
    r->sin_m = malloc(sizeof *r->sin_m * (size_t)np * (order + 1));
    if (!r->cos_m || !r->sin_m) {
        free(r->cos_m);
        free(r->sin_m);
        free(y);
        free(r);
        return NULL;
    }
    felds_gauss_legendre(nt, r->x, wt);
    for (int j = 0; j < np; j++) {
        r->cos_phi[j] = cos(2.0 * FELDS_PI * j / np), r->sin_phi[j] = sin(2.0 * FELDS_PI * j / np);
        for (int m = 0; m <= order; m++) {
            r->cos_m[j * (order + 1) + m] = cos(2.0 * FELDS_PI * m * j / np);
            r->sin_m[j * (order + 1) + m] = sin(2.0 * FELDS_PI * m * j / np);
        }
    }
    for (int i = 0; i < nt; i++) {
        gsl_sf_legendre_array_e(GSL_SF_LEGENDRE_SPHARM, (size_t)order, r->x[i], -1.0, ylm);
        double w = wt[i] * 2.0 * FELDS_PI / np;
        for (int l = 0; l <= order; l++) {
            size_t base = gsl_sf_legendre_array_index((size_t)l, 0);
            for (int m = 0; m <= l; m++)
                y[i * nlm + base + m] = ylm[base + m] * (m > 0 ? sqrt(2.0) : 1.0) * w;
        }
    }
    r->y = y;
    return r;
}

static const struct rings *rings_for(int order)
{
    struct rings *r = atomic_load(&ring_cache[order]);
    if (r)
        return r;
    call_once(&ring_once, ring_lock_init);
    mtx_lock(&ring_lock);
    r = atomic_load(&ring_cache[order]);
    if (!r) {
        r = build_rings(order);
        atomic_store(&ring_cache[order], r);
    }
    mtx_unlock(&ring_lock);
    return r;
}

static void projected_force(const struct felds_source *src, int n, const struct felds_sphere *s,
                            const double c[3], int order, const struct frame *fr, double f[3])
{
    int nt = order + 1, np = 2 * order + 2, nphi = fr->mirror ? np / 2 + 1 : np;
    int nch = fr->mirror ? 3 : 8, nm = order + 1;
    const int *qof = fr->mirror ? mirror_q : channel_q;
    const struct rings *rg = rings_for(order);
    if (!rg) {
        f[0] = f[1] = f[2] = NAN;
        return;
    }
    enum { NLM = (LMAX_OFF + 1) * (LMAX_OFF + 2) / 2 };
    size_t nlm = (size_t)(order + 1) * (order + 2) / 2;
    double four[8][LMAX_OFF + 1], acc[8][NLM];
    for (int ch = 0; ch < nch; ch++)
        memset(acc[ch], 0, sizeof(double) * nlm);
    for (int i = 0; i < nt; i++) {
        double ct = rg->x[i], st = sqrt(fmax(0.0, 1.0 - ct * ct));
        for (int ch = 0; ch < nch; ch++)
            memset(four[ch], 0, sizeof(double) * (size_t)nm);
        for (int j = 0; j < nphi; j++) {
            double cp = rg->cos_phi[j], sp = rg->sin_phi[j];
            /* on a mirrored half ring the inner angles stand for two */
            double wphi = fr->mirror && j > 0 && j < np / 2 ? 2.0 : 1.0;
            double u[3] = {st * cp, st * sp, ct}, p[3], b[3], h[NQ];
            for (int k = 0; k < 3; k++)
                p[k] = c[k] +
                       s->radius * (u[0] * fr->e[0][k] + u[1] * fr->e[1][k] + u[2] * fr->e[2][k]);
            felds_field(src, n, p, b);
            for (int q = 0; q < 3; q++)
                h[Q1 + q] = wphi * (b[0] * fr->e[q][0] + b[1] * fr->e[q][1] + b[2] * fr->e[q][2]) /
                            FELDS_MU0;
            h[QR] = u[0] * h[Q1] + u[1] * h[Q2] + u[2] * h[Q3];
            const double *cm = rg->cos_m + (size_t)j * nm, *sm = rg->sin_m + (size_t)j * nm;
            if (fr->mirror) {
                double hr = h[QR], h1 = h[Q1], h3 = h[Q3];
                for (int m = 0; m < nm; m++) {
                    four[0][m] += hr * cm[m];
                    four[1][m] += h1 * cm[m];
                    four[2][m] += h3 * cm[m];
                }
                continue;
            }
            for (int ch = 0; ch < 4; ch++) {
                double hq = h[qof[ch]];
                for (int m = 0; m < nm; m++)
                    four[ch][m] += hq * cm[m], four[ch + 4][m] += hq * sm[m];
            }
        }
        const double *y = rg->y + (size_t)i * nlm;
        for (int l = 0; l <= order; l++) {
            size_t base = gsl_sf_legendre_array_index((size_t)l, 0);
            for (int m = 0; m <= l; m++)
                for (int ch = 0; ch < nch; ch++)
                    acc[ch][base + m] += y[base + m] * four[ch][m];
        }
    }
    double local[3] = {0, 0, 0};
    for (int l = 1; l <= order; l++) {
        double kl = (2.0 * l + 1.0) / l * felds_sphere_response(s, l);
        size_t base = gsl_sf_legendre_array_index((size_t)l, 0);
        for (int m = 0; m <= l; m++) {
            size_t idx = base + m;
            if (fr->mirror) {
                local[0] += kl * acc[0][idx] * acc[1][idx];
                local[2] += kl * acc[0][idx] * acc[2][idx];
                continue;
            }
            for (int k = 0; k < 3; k++)
                local[k] += kl * (acc[0][idx] * acc[1 + k][idx] + acc[4][idx] * acc[5 + k][idx]);
        }
    }
    for (int k = 0; k < 3; k++)
        f[k] = FELDS_MU0 * s->radius * s->radius *
               (local[0] * fr->e[0][k] + local[1] * fr->e[1][k] + local[2] * fr->e[2][k]);
}

/* The frame for the projection: the sources' axis as e3 and the centre's radial direction as
 * e1 when they are coaxial (then mirrored), else the global axes. */
static void choose_frame(const struct felds_source *src, int n, const double c[3], struct frame *fr)
{
    double origin[3], axis[3];
    memset(fr, 0, sizeof *fr);
    fr->e[0][0] = fr->e[1][1] = fr->e[2][2] = 1.0;
    if (!felds_sources_coaxial(src, n, origin, axis))
        return;
    double d[3] = {c[0] - origin[0], c[1] - origin[1], c[2] - origin[2]};
    double z = d[0] * axis[0] + d[1] * axis[1] + d[2] * axis[2], r[3];
    for (int k = 0; k < 3; k++)
        r[k] = d[k] - z * axis[k];
    double rho = norm3(r);
    if (!(rho > 0))
        return;
    for (int k = 0; k < 3; k++)
        fr->e[0][k] = r[k] / rho, fr->e[2][k] = axis[k];
    fr->e[1][0] = axis[1] * fr->e[0][2] - axis[2] * fr->e[0][1];
    fr->e[1][1] = axis[2] * fr->e[0][0] - axis[0] * fr->e[0][2];
    fr->e[1][2] = axis[0] * fr->e[0][1] - axis[1] * fr->e[0][0];
    fr->mirror = 1;
}

void felds_field_gradient(const struct felds_source *src, int n, const double p[3],
                          double jacobian[3][3])
{
    double d = felds_source_distance(src, n, p);
    double h = 1e-3 * (isfinite(d) && d > 0 ? d : 1.0);
    for (int j = 0; j < 3; j++) {
        double b[4][3], q[3];
        static const double steps[4] = {-2, -1, 1, 2};
        for (int s = 0; s < 4; s++) {
            memcpy(q, p, sizeof q);
            q[j] += steps[s] * h;
            felds_field(src, n, q, b[s]);
        }
        for (int i = 0; i < 3; i++)
            jacobian[i][j] = (b[0][i] - 8.0 * b[1][i] + 8.0 * b[2][i] - b[3][i]) / (12.0 * h);
    }
}

/* grad |B| = J^T B / |B| and grad(B^2) = 2 J^T B. */
static void gradient_of_magnitude(double jac[3][3], const double b[3], double g[3])
{
    double nb = norm3(b);
    for (int j = 0; j < 3; j++)
        g[j] = nb > 0 ? (jac[0][j] * b[0] + jac[1][j] * b[1] + jac[2][j] * b[2]) / nb : 0.0;
}

static double sphere_volume(const struct felds_sphere *s)
{
    double ri = s->radius - s->shell;
    return 4.0 / 3.0 * FELDS_PI *
           (s->radius * s->radius * s->radius - (s->shell > 0 ? ri * ri * ri : 0.0));
}

int felds_sphere_force(const struct felds_source *src, int n, const struct felds_sphere *s,
                       const double c[3], enum felds_force_model model, double tol,
                       struct felds_force_result *out, struct felds_error *err)
{
    memset(out, 0, sizeof *out);
    if (!(tol > 0))
        tol = FELDS_SERIES_TOLERANCE;
    if (!(s->radius > 0) || !(s->shell >= 0) || s->shell >= s->radius || !(s->mu_r >= 1))
        return felds_error_set(err, FELDS_ERR_RANGE,
                               "a sphere needs radius > 0, 0 <= shell < radius, mu_r >= 1");
    double d = felds_source_distance(src, n, c);
    if (!(d > s->radius))
        return felds_error_set(err, FELDS_ERR_RANGE,
                               "the sphere (radius %g m) reaches a winding %g m from its "
                               "centre: the multipole expansion does not converge there",
                               s->radius, d);
    double b[3], jac[3][3], g[3];
    felds_field(src, n, c, b);
    out->iron_field = felds_sphere_iron_field(s, norm3(b) / FELDS_MU0);
    out->saturated = s->saturation > 0 && out->iron_field > s->saturation;
    if (out->saturated || model == FELDS_FORCE_DIPOLE) {
        felds_field_gradient(src, n, c, jac);
        gradient_of_magnitude(jac, b, g);
    }
    double ratio = s->radius / d, origin[3], axis[3];
    if (out->saturated) {
        /* a saturated sphere acts as a dipole of fixed size along the field */
        double m = s->saturation / FELDS_MU0 * sphere_volume(s);
        for (int k = 0; k < 3; k++)
            out->force[k] = m * g[k];
        out->order = 1;
        out->truncation = ratio * ratio;
        return FELDS_OK;
    }
    if (model == FELDS_FORCE_DIPOLE) {
        double chi_v = 3.0 * felds_sphere_response(s, 1) * 4.0 / 3.0 * FELDS_PI * s->radius *
                       s->radius * s->radius;
        double nb = norm3(b);
        for (int k = 0; k < 3; k++)
            out->force[k] = chi_v * nb * g[k] / FELDS_MU0; /* V chi grad(B^2)/(2 mu0) */
        out->order = 1;
        out->truncation = ratio * ratio;
        return FELDS_OK;
    }
    if (felds_sources_coaxial(src, n, origin, axis)) {
        out->order = series_order(ratio, tol, LMAX_AXIS);
        if (axial_force(src, n, s, c, axis, out->order, out->force) == FELDS_OK) {
            out->on_axis = 1;
            out->truncation = pow(ratio, 2 * out->order);
            return FELDS_OK;
        }
    }
    struct frame fr;
    choose_frame(src, n, c, &fr);
    out->order = series_order(ratio, tol, LMAX_OFF);
    out->truncation = pow(ratio, 2 * out->order);
    projected_force(src, n, s, c, out->order, &fr, out->force);
    return FELDS_OK;
}

int felds_dipole_force(const struct felds_source *src, int n, const double moment[3], int aligned,
                       const double p[3], double force[3], double torque[3],
                       struct felds_error *err)
{
    if (!(felds_source_distance(src, n, p) > 0))
        return felds_error_set(err, FELDS_ERR_RANGE, "the dipole sits on a current");
    double b[3], jac[3][3];
    felds_field(src, n, p, b);
    felds_field_gradient(src, n, p, jac);
    if (aligned) {
        double g[3], m = norm3(moment);
        gradient_of_magnitude(jac, b, g);
        for (int k = 0; k < 3; k++)
            force[k] = m * g[k], torque[k] = 0.0;
        return FELDS_OK;
    }
    for (int j = 0; j < 3; j++)
        force[j] = moment[0] * jac[0][j] + moment[1] * jac[1][j] + moment[2] * jac[2][j];
    torque[0] = moment[1] * b[2] - moment[2] * b[1];
    torque[1] = moment[2] * b[0] - moment[0] * b[2];
    torque[2] = moment[0] * b[1] - moment[1] * b[0];
    return FELDS_OK;
}

int felds_probe_force(const struct felds_source *src, int n, const struct felds_probe_spec *p,
                      const double at[3], double force[3], struct felds_error *err)
{
    if (p->dipole) {
        double torque[3];
        return felds_dipole_force(src, n, p->moment, p->aligned, at, force, torque, err);
    }
    struct felds_force_result r;
    int st = felds_sphere_force(src, n, &p->sphere, at, p->model, p->tolerance, &r, err);
    memcpy(force, r.force, sizeof r.force);
    return st;
}

int felds_axial_reach(const struct felds_source *src, int n, const struct felds_probe_spec *p,
                      double threshold, double z_start, double z_limit, double *z_reach,
                      struct felds_error *err)
{
    double f[3], lo = z_start, hi = z_start, at[3] = {0, 0, z_start};
    *z_reach = NAN;
    int st = felds_probe_force(src, n, p, at, f, err);
    if (st != FELDS_OK || norm3(f) < threshold)
        return st;
    while (hi < z_limit) { /* step out until the force falls below threshold */
        lo = hi;
        hi = fmin(z_limit, hi * 1.02 + 1e-6);
        at[2] = hi;
        if ((st = felds_probe_force(src, n, p, at, f, err)) != FELDS_OK)
            return st;
        if (norm3(f) < threshold)
            break;
    }
    if (norm3(f) >= threshold) {
        *z_reach = z_limit;
        return FELDS_OK;
    }
    while (hi - lo > 1e-9) {
        double mid = 0.5 * (lo + hi);
        at[2] = mid;
        if ((st = felds_probe_force(src, n, p, at, f, err)) != FELDS_OK)
            return st;
        if (norm3(f) >= threshold)
            lo = mid;
        else
            hi = mid;
    }
    *z_reach = lo;
    return FELDS_OK;
}

int felds_sphere_from_config(const struct felds_config *cfg, struct felds_sphere *out,
                             struct felds_error *err)
{
    if (cfg->probe.model != FELDS_PROBE_SPHERE) {
        felds_error_set(err, FELDS_ERR_INVALID,
                        "must be sphere: the FEM and the force tables take an iron sphere (a "
                        "dipole probe flies with a coil)");
        felds_error_locate(err, NULL, 0, "probe.model");
        return FELDS_ERR_INVALID;
    }
    out->radius = cfg->probe.radius;
    out->shell = cfg->probe.shell;
    out->mu_r = cfg->probe.mu_r;
    out->saturation = cfg->probe.saturation;
    return FELDS_OK;
}
