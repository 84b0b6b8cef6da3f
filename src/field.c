/* felds — exact magnetic fields of loops, thick coils and polylines. */
#include "felds/field.h"
#include "felds/constants.h"
#include "felds/elliptic.h"
#include "felds/quadrature.h"
#include "felds/surrogate.h"

#include <complex.h>
#include <float.h>
#include <math.h>
#include <string.h>

#include "internal.h"

/* ---- the loop ---------------------------------------------------------------------------- */

/* With D+ = (a + rho)^2 + z^2, D- = (a - rho)^2 + z^2, q = sqrt(D-/D+), k^2 = 4 a rho / D+:
 *   B_rho = mu0 I a z / (pi sqrt(D+) D-) cel(q, 1, 1, -q^2)
 *   B_z   = mu0 I a   / (pi sqrt(D+) D-) cel(q, 1, a - rho, (a + rho) q^2)
 * (from the textbook K/E forms by cel's linearity in c and s). Bulirsch's first step is done
 * here in closed form, c1 = c0 + s0 and s1 = 2 (s0 + q c0), where the differences that lose
 * precision near the axis become the exact k^2 (docs/magnetics.md). */
void felds_loop_field_cyl(double a, double current, double rho, double z, double *b_rho,
                          double *b_z)
{
    double dp = (a + rho) * (a + rho) + z * z, dm = (a - rho) * (a - rho) + z * z;
    if (dm == 0.0 || a <= 0.0) {
        *b_rho = *b_z = 0.0;
        return;
    }
    double idp = 1.0 / dp, sidp = sqrt(idp);
    double q = sqrt(dm * idp), k2 = 4.0 * a * rho * idp, inv = 1.0 / (1.0 + q);
    double pre = FELDS_MU0 / FELDS_PI * current * a * sidp / dm, cr, cz;
    felds_cel_continued2(q, k2, 2.0 * q * k2 * inv, a * (1.0 + q * q) - rho * k2,
                         2.0 * q * (a * (1.0 + q) - rho * k2 * inv), &cr, &cz);
    *b_rho = pre * z * cr;
    *b_z = pre * cz;
}

enum { LANES = 4 };

/* One block of up to LANES points: the loop formula above, lane by lane, with the iteration
 * of felds_cel_continued2 run for all lanes until the slowest has converged (a converged lane
 * stays at its fixed point to rounding). */
static void loop_block(double a, double current, int n, const double *rho, const double *z,
                       double *b_rho, double *b_z)
{
    double qc[LANES], e[LANES], em[LANES], g[LANES], a1[LANES], b1[LANES], a2[LANES], b2[LANES],
        pre[LANES], zz[LANES];
    int live[LANES];
    for (int l = 0; l < LANES; l++) {
        double r = l < n ? rho[l] : 0.0, h = l < n ? z[l] : 1.0;
        double dp = (a + r) * (a + r) + h * h, dm = (a - r) * (a - r) + h * h;
        live[l] = l < n && dm > 0.0 && a > 0.0;
        if (!live[l])
            dm = dp = 1.0, r = 0.0; /* a harmless stand-in, dropped below */
        double q = sqrt(dm / dp), k2 = 4.0 * a * r / dp, inv = 1.0 / (1.0 + q);
        pre[l] = FELDS_MU0 * current * a / (FELDS_PI * sqrt(dp) * dm);
        zz[l] = h;
        qc[l] = q, e[l] = q, em[l] = 1.0 + q, g[l] = 1.0;
        a1[l] = k2, b1[l] = 2.0 * q * k2 * inv;
        a2[l] = a * (1.0 + q * q) - r * k2, b2[l] = 2.0 * q * (a * (1.0 + q) - r * k2 * inv);
    }
    for (;;) {
        int running = 0;
        for (int l = 0; l < LANES; l++)
            running |= fabs(g[l] - qc[l]) > g[l] * 1.5e-8;
        if (!running)
            break;
#pragma omp simd
        for (int l = 0; l < LANES; l++) {
            double inv = 1.0 / em[l];
            qc[l] = 2.0 * sqrt(e[l]);
            e[l] = qc[l] * em[l];
            double f1 = a1[l], f2 = a2[l];
            a1[l] += b1[l] * inv;
            a2[l] += b2[l] * inv;
            b1[l] = 2.0 * (b1[l] + f1 * qc[l]);
            b2[l] = 2.0 * (b2[l] + f2 * qc[l]);
            g[l] = em[l];
            em[l] += qc[l];
        }
    }
    for (int l = 0; l < n && l < LANES; l++) {
        double den = 1.5707963267948966 / (2.0 * em[l] * em[l]);
        b_rho[l] = live[l] ? pre[l] * zz[l] * (b1[l] + a1[l] * em[l]) * den : 0.0;
        b_z[l] = live[l] ? pre[l] * (b2[l] + a2[l] * em[l]) * den : 0.0;
    }
}

void felds_loop_field_cyl_batch(double a, double current, int n, const double *rho, const double *z,
                                double *b_rho, double *b_z)
{
    for (int i = 0; i < n; i += LANES)
        loop_block(a, current, n - i < LANES ? n - i : LANES, rho + i, z + i, b_rho + i, b_z + i);
}

/* A_phi = (mu0 I / (pi k)) sqrt(a/rho) [(1 - k^2/2) K - E] = mu0 I a / (pi sqrt(D+))
 * cel(q, 1, -1, 1), whose first step gives c1 = 0, s1 = 2 (1 - q) = 2 k^2 / (1 + q). */
double felds_loop_vector_potential(double a, double current, double rho, double z)
{
    double dp = (a + rho) * (a + rho) + z * z, dm = (a - rho) * (a - rho) + z * z;
    if (dm == 0.0 || a <= 0.0)
        return 0.0;
    double q = sqrt(dm / dp), k2 = 4.0 * a * rho / dp;
    return FELDS_MU0 * current * a / (FELDS_PI * sqrt(dp)) *
           felds_cel_continued(q, 0.0, 2.0 * k2 / (1.0 + q));
}

/* ---- far from a winding: the exterior multipole series ------------------------------------ */

/* Outside the sphere of radius R = sqrt(b^2 + h^2) that holds a winding (radii a <= b, half
 * length h, surface current k = N I / L per unit length), the field is a sum of odd
 * multipoles whose coefficients follow from the on-axis closed form. There, with
 * F(u) = u [asinh(b/u) - asinh(a/u)] / (b - a) = sum_n c_n E_n u^(-2n) / (2n + 1),
 * c_n = (-1)^n (2n)! / (4^n n!^2) and E_n = (b^(2n+1) - a^(2n+1)) / (b - a), the on-axis
 * B_z = (mu0 k / 2) [F(z + h) - F(z - h)] = (mu0 k / 2) sum_N g_N R^(2N+1) z^(-(2N+1)) for
 * z > R, where the binomial series of (z +- h)^(-2n) leaves only odd powers of h:
 *   g_N = -2 sum_(n=1..N) c_n E_n / (2n + 1) C(2N, 2N + 1 - 2n) h^(2N+1-2n)
 * (lengths in units of R, so that nothing overflows). Each term is the closed form's
 * difference without its cancellation, which costs the direct forms (z/R)^3 of their digits. */
enum { FAR_TERMS = 200 };

struct far_series {
    double radius;      /* R */
    double scale;       /* mu0 k / 2 */
    double g[FAR_TERMS + 1];
    int terms;
};

/* The series for a winding, to `terms` (<= FAR_TERMS) terms. The terms' rounding errors, up
 * to 2^N of the unit in g_N, are outweighed by q^(2N) wherever q < 0.7. */
static void far_series_init(struct far_series *fs, double a, double b, double h, double k,
                            int terms)
{
    double big_r = hypot(b, h);
    fs->radius = big_r, fs->scale = 0.5 * FELDS_MU0 * k, fs->terms = terms;
    a /= big_r, b /= big_r, h /= big_r;
    double cn[FAR_TERMS + 1], en[FAR_TERMS + 1], apow = a; /* apow = a^(2n-1) */
    cn[0] = en[0] = 1.0;
    for (int n = 1; n <= fs->terms; n++) {
        cn[n] = -cn[n - 1] * (2.0 * n - 1) / (2.0 * n);
        en[n] = b * b * en[n - 1] + apow * (a + b); /* positive terms, also for a = b */
        apow *= a * a;
    }
    for (int big_n = 1; big_n <= fs->terms; big_n++) {
        /* binom = C(2N, k) h^k for k = 2N + 1 - 2n, from n = N (k = 1) down to n = 1 */
        double sum = 0.0, binom = 2.0 * big_n * h;
        for (int n = big_n; n >= 1; n--) {
            sum += cn[n] * en[n] / (2.0 * n + 1) * binom;
            int kk = 2 * big_n + 1 - 2 * n; /* the next k is kk + 2 */
            binom *= h * h * (2.0 * big_n - kk) * (2.0 * big_n - kk - 1) / ((kk + 1.0) * (kk + 2.0));
        }
        fs->g[big_n] = -2.0 * sum;
    }
}

/* B_rho and B_z at (rho, z), r >= R, from the series: the scalar potential's degree l = 2N - 1
 * term that gives the on-axis g_N gives B_r = s g_N q^(2N+1) P_l(cos t) and
 * B_t = s g_N / (2N) q^(2N+1) sin t P_l'(cos t), with q = R / r and s = mu0 k / 2. */
static void far_series_field(const struct far_series *fs, double rho, double z, double *b_rho,
                             double *b_z)
{
    double r = hypot(rho, z), x = z / r, y = rho / r, q = fs->radius / r;
    double p_prev = 1.0, p = x, dp_prev = 0.0, dp = 1.0; /* P_l, P_l' at l = 1 */
    double qpow = q * q * q, br = 0.0, bt = 0.0;
    for (int big_n = 1; big_n <= fs->terms; big_n++) {
        int l = 2 * big_n - 1;
        br += fs->g[big_n] * qpow * p;
        bt += fs->g[big_n] / (2.0 * big_n) * qpow * dp;
        qpow *= q * q;
        for (int step = 0; step < 2; step++, l++) { /* to degree l + 2 */
            double p_next = ((2.0 * l + 1) * x * p - l * p_prev) / (l + 1.0);
            double dp_next = dp_prev + (2.0 * l + 1) * p;
            p_prev = p, p = p_next, dp_prev = dp, dp = dp_next;
        }
    }
    br *= fs->scale, bt *= fs->scale * y;
    *b_rho = br * y + bt * x;
    *b_z = br * x - bt * y;
}

/* Far enough that the series beats the direct forms: r >= 1.5 R, where 51 terms reach 1e-18
 * and the direct forms still hold 1e-13 (docs/magnetics.md). */
#define FAR_RATIO 1.5

/* The winding's field at (rho, z) by the series when the point is far enough; returns 0 (and
 * leaves the outputs alone) when it is not. */
static int winding_far_field(double a, double b, double h, double k, double rho, double z,
                             double *b_rho, double *b_z)
{
    double r = hypot(rho, z), big_r = hypot(b, h);
    if (!(r >= FAR_RATIO * big_r))
        return 0;
    int terms = (int)ceil(18.0 * log(10.0) / (2.0 * log(r / big_r))); /* q^(2N) < 1e-18 */
    struct far_series fs;
    far_series_init(&fs, a, b, h, k, terms < 2 ? 2 : terms);
    far_series_field(&fs, rho, z, b_rho, b_z);
    return 1;
}

/* The number of terms after which q^(2N+1) C(2N + k, k), the series' share in the Taylor
 * coefficient of order k, has passed its peak and fallen below 1e-18 of it; 0 when that
 * takes more than FAR_TERMS. */
static int far_taylor_terms(double q, int order)
{
    double log_term = 0.0, log_peak = 0.0;
    for (int n = 1; n < FAR_TERMS; n++) {
        log_term += log(q * q * (2.0 * n + order + 1) * (2.0 * n + order + 2) /
                        ((2.0 * n + 1) * (2.0 * n + 2)));
        log_peak = fmax(log_peak, log_term);
        if (log_term < log_peak - 18.0 * log(10.0))
            return n + 1;
    }
    return 0;
}

/* The Taylor coefficients t[0..order] of the winding's on-axis B_z about z0 by the series,
 * where |z0| >= FAR_RATIO R and it converges within FAR_TERMS terms; returns 0 otherwise.
 * For z0 > 0 each term's (z0 + s)^(-m), m = 2N + 1, has the coefficients (-1)^j
 * C(m + j - 1, j) z0^(-m-j); B_z is even, so for z0 < 0 the signs drop. */
static int winding_far_taylor(double a, double b, double h, double k, double z0, int order,
                              double *t)
{
    double big_r = hypot(b, h), u = fabs(z0), q = big_r / u;
    int terms = u >= FAR_RATIO * big_r ? far_taylor_terms(q, order) : 0;
    if (terms == 0)
        return 0;
    struct far_series fs;
    far_series_init(&fs, a, b, h, k, terms);
    memset(t, 0, sizeof(double) * (size_t)(order + 1));
    double qpow = q * q * q;
    for (int n = 1; n <= terms; n++, qpow *= q * q) {
        double w = fs.g[n] * qpow; /* times C(2N + j, j), built up in j */
        for (int j = 0; j <= order; j++) {
            t[j] += w;
            w *= (2.0 * n + j + 1) / (j + 1.0);
        }
    }
    double step = (z0 > 0 ? -1.0 : 1.0) / u, factor = fs.scale;
    for (int j = 0; j <= order; j++, factor *= step)
        t[j] *= factor;
    return 1;
}

/* ---- the current sheet --------------------------------------------------------------------- */

/* One end's terms of Derby & Olbert's sheet: alpha cel(kc, 1, 1, -1) and
 * beta cel(kc, gamma^2, 1, gamma). */
static void sheet_end(double a, double rho, double zz, double *t_rho, double *t_z)
{
    double d = zz * zz + (a + rho) * (a + rho), sd = sqrt(d);
    double kc = sqrt((zz * zz + (a - rho) * (a - rho)) / d), k2 = 4.0 * a * rho / d;
    double gamma = (a - rho) / (a + rho);
    *t_rho = (a / sd) * felds_cel_continued(kc, 0.0, -2.0 * k2 / (1.0 + kc));
    *t_z = (zz / sd) * felds_cel(kc, gamma * gamma, 1.0, gamma);
}

void felds_sheet_field_cyl(double a, double half_length, double k, double rho, double z,
                           double *b_rho, double *b_z)
{
    if (winding_far_field(a, a, half_length, k, rho, z, b_rho, b_z))
        return;
    double rp, zp, rm, zm;
    sheet_end(a, rho, z + half_length, &rp, &zp);
    sheet_end(a, rho, z - half_length, &rm, &zm);
    double b0 = FELDS_MU0 * k / FELDS_PI;
    *b_rho = b0 * (rp - rm);
    *b_z = b0 * a / (a + rho) * (zp - zm);
}

/* ---- integration over the radius ---------------------------------------------------------- */

/* The integrands over r are analytic but near the points `sing` of the complex r plane
 * (where the field point would sit on a sheet's edge) and, when `jump` is set, discontinuous
 * at r = rho (the field point is level with the winding). */
struct radial {
    double complex sing[2];
    double rho;
    int jump;
    void (*f)(double r, void *ctx, double *out);
    void *ctx;
    int dim;
};

/* The Bernstein-ellipse parameter of point s for the panel centred at m, half-width w:
 * Gauss–Legendre of order n errs by about param^(-2n). */
static double bernstein(double complex s, double m, double w)
{
    double complex u = (s - m) / w;
    double complex r = u + csqrt(u - 1.0) * csqrt(u + 1.0);
    double p = cabs(r);
    return p >= 1.0 ? p : 1.0 / p;
}

static void radial_panel(const struct radial *rd, double lo, double hi, int depth, double *acc)
{
    double m = 0.5 * (lo + hi), w = 0.5 * (hi - lo);
    if (rd->jump && rd->rho > lo + 1e-15 * w && rd->rho < hi - 1e-15 * w && depth < 40) {
        radial_panel(rd, lo, rd->rho, depth + 1, acc);
        radial_panel(rd, rd->rho, hi, depth + 1, acc);
        return;
    }
    double param = INFINITY;
    for (int i = 0; i < 2; i++)
        param = fmin(param, bernstein(rd->sing[i], m, w));
    /* order for ~1e-15: param^(-2n) < 1e-15 */
    double need = param > 1.0 ? 17.3 / log(param) : INFINITY;
    int rule = need <= 8 ? 0 : need <= 16 ? 1 : need <= 32 ? 2 : need <= 64 ? 3 : -1;
    /* a point on the winding's edge is a true singularity: stop bisecting once the panel is
     * too thin to matter (its share of the integral falls with its width) */
    if (rule < 0 && depth < 40 && w > 1e-12 * fabs(m)) {
        radial_panel(rd, lo, m, depth + 1, acc);
        radial_panel(rd, m, hi, depth + 1, acc);
        return;
    }
    const struct felds_gl_rule *gl = felds_gl_rule(rule < 0 ? FELDS_GL_RULES - 1 : rule);
    double out[128];
    for (int i = 0; i < gl->n; i++) {
        rd->f(m + w * gl->x[i], rd->ctx, out);
        for (int d = 0; d < rd->dim; d++)
            acc[d] += w * gl->w[i] * out[d];
    }
}

/* ---- the thick coil ------------------------------------------------------------------------- */

struct coil_point {
    double half, rho, z;
};

static void sheet_integrand(double r, void *ctx, double *out)
{
    const struct coil_point *cp = ctx;
    felds_sheet_field_cyl(r, cp->half, 1.0, cp->rho, cp->z, &out[0], &out[1]);
}

void felds_coil_field_cyl(double r_inner, double r_outer, double length, double turns,
                          double current, double rho, double z, double *b_rho, double *b_z)
{
    if (winding_far_field(r_inner, r_outer, 0.5 * length, turns * current / length, rho, z, b_rho,
                          b_z))
        return;
    struct coil_point cp = {0.5 * length, rho, z};
    struct radial rd = {{rho + I * fabs(z - cp.half), rho + I * fabs(z + cp.half)},
                        rho,
                        fabs(z) < cp.half,
                        sheet_integrand,
                        &cp,
                        2};
    double acc[2] = {0, 0};
    radial_panel(&rd, r_inner, r_outer, 0, acc);
    double j = turns * current / ((r_outer - r_inner) * length);
    *b_rho = j * acc[0];
    *b_z = j * acc[1];
}

/* u [asinh(b/|u|) - asinh(a/|u|)]: the radial integral of a sheet's on-axis field; odd in u. */
static double radial_integral(double a, double b, double u)
{
    if (u == 0.0)
        return 0.0;
    double au = fabs(u);
    return u * (asinh(b / au) - asinh(a / au));
}

double felds_thick_coil_axial_field(double r_inner, double r_outer, double length, double turns,
                                    double current, double z)
{
    if (!(r_inner >= 0) || !(r_outer > r_inner) || !(length > 0))
        return NAN;
    double h = 0.5 * length, b_rho, b_z;
    if (winding_far_field(r_inner, r_outer, h, turns * current / length, 0.0, z, &b_rho, &b_z))
        return b_z;
    double j = turns * current / ((r_outer - r_inner) * length);
    return 0.5 * FELDS_MU0 * j *
           (radial_integral(r_inner, r_outer, z + h) - radial_integral(r_inner, r_outer, z - h));
}

/* ---- polylines ------------------------------------------------------------------------------- */

/* t / sqrt(d^2 + t^2) at the segment's two ends, differenced without cancellation: when
 * both ends lie on one side of the foot of the perpendicular the difference is rewritten
 * as d^2 (t2 - t1)(t2 + t1) / (s1 s2 (t2 s1 + t1 s2)). */
static double end_difference(double d, double t1, double t2)
{
    double s1 = sqrt(d * d + t1 * t1), s2 = sqrt(d * d + t2 * t2);
    if (t1 * t2 <= 0)
        return t2 / s2 - t1 / s1;
    return d * d * (t2 - t1) * (t2 + t1) / (s1 * s2 * (t2 * s1 + t1 * s2));
}

/* Each straight segment: B = mu0 I / (4 pi d) [t2/s2 - t1/s1] (u x rho_hat), with u the
 * segment's direction, d the distance from its line and t1, t2 the ends' positions along it
 * measured from the foot of the perpendicular. */
void felds_polyline_field(const double (*v)[3], int n, double current, const double p[3],
                          double b[3])
{
    b[0] = b[1] = b[2] = 0.0;
    for (int i = 0; i + 1 < n; i++) {
        double l[3], a[3], perp[3], dir[3];
        for (int k = 0; k < 3; k++)
            l[k] = v[i + 1][k] - v[i][k], a[k] = p[k] - v[i][k];
        double len = sqrt(felds_dot3(l, l));
        if (!(len > 0))
            continue;
        for (int k = 0; k < 3; k++)
            l[k] /= len;
        double along = felds_dot3(a, l);
        for (int k = 0; k < 3; k++)
            perp[k] = a[k] - along * l[k];
        double d = sqrt(felds_dot3(perp, perp));
        if (!(d > 1e-15 * len))
            continue; /* on the segment's line: no field from it */
        felds_cross3(l, perp, dir);
        double f =
            FELDS_MU0 * current / (4.0 * FELDS_PI * d * d) * end_difference(d, -along, len - along);
        for (int k = 0; k < 3; k++)
            b[k] += f * dir[k];
    }
}

/* ---- sources in space ------------------------------------------------------------------------ */

static void source_init(struct felds_source *s, enum felds_source_kind kind)
{
    memset(s, 0, sizeof *s);
    s->kind = kind;
    s->axis[2] = 1.0;
    s->turns = 1.0;
}

void felds_source_loop(struct felds_source *s, double radius, double current)
{
    source_init(s, FELDS_SOURCE_LOOP);
    s->radius = radius;
    s->current = current;
}

void felds_source_coil(struct felds_source *s, double r_inner, double r_outer, double length,
                       double turns, double current)
{
    source_init(s, FELDS_SOURCE_COIL);
    s->r_inner = r_inner;
    s->r_outer = r_outer;
    s->length = length;
    s->turns = turns;
    s->current = current;
}

void felds_source_polyline(struct felds_source *s, const double (*vertices)[3], int n,
                           double current)
{
    source_init(s, FELDS_SOURCE_POLYLINE);
    s->vertices = vertices;
    s->nvertices = n;
    s->current = current;
}

void felds_source_map(struct felds_source *s, felds_field_map_fn map, const void *user,
                      double top)
{
    source_init(s, FELDS_SOURCE_MAP);
    s->map = map;
    s->map_user = user;
    s->map_top = top;
}

int felds_source_place(struct felds_source *s, const double centre[3], const double axis[3])
{
    double n = sqrt(felds_dot3(axis, axis));
    if (!(n > 0) || !isfinite(n) || !isfinite(felds_dot3(centre, centre)))
        return FELDS_ERR_INVALID;
    for (int k = 0; k < 3; k++)
        s->centre[k] = centre[k], s->axis[k] = axis[k] / n;
    return FELDS_OK;
}

int felds_source_check(const struct felds_source *s, struct felds_error *err)
{
    if (!isfinite(s->current))
        return felds_error_set(err, FELDS_ERR_RANGE, "the current must be finite");
    switch (s->kind) {
    case FELDS_SOURCE_LOOP:
        if (!(s->radius > 0) || !isfinite(s->radius))
            return felds_error_set(err, FELDS_ERR_RANGE, "the loop radius must be > 0");
        return FELDS_OK;
    case FELDS_SOURCE_COIL:
        if (!(s->r_inner >= 0) || !(s->r_outer > s->r_inner) || !isfinite(s->r_outer))
            return felds_error_set(err, FELDS_ERR_RANGE, "a coil needs 0 <= r_inner < r_outer");
        if (!(s->length > 0) || !isfinite(s->length))
            return felds_error_set(err, FELDS_ERR_RANGE, "the coil length must be > 0");
        if (!(s->turns > 0) || !isfinite(s->turns))
            return felds_error_set(err, FELDS_ERR_RANGE, "the turns must be > 0");
        return FELDS_OK;
    case FELDS_SOURCE_POLYLINE:
        if (s->nvertices < 2 || !s->vertices)
            return felds_error_set(err, FELDS_ERR_INVALID, "a polyline needs two vertices");
        return FELDS_OK;
    case FELDS_SOURCE_MAP:
        if (!s->map)
            return felds_error_set(err, FELDS_ERR_INVALID, "a field map needs its function");
        return FELDS_OK;
    }
    return felds_error_set(err, FELDS_ERR_INVALID, "unknown source kind");
}

/* p in the source's frame: height z along its axis and the radial unit vector (zero on the
 * axis). Returns rho. */
static double local(const struct felds_source *s, const double p[3], double *z, double e[3])
{
    double d[3] = {p[0] - s->centre[0], p[1] - s->centre[1], p[2] - s->centre[2]};
    *z = felds_dot3(d, s->axis);
    for (int k = 0; k < 3; k++)
        e[k] = d[k] - *z * s->axis[k];
    double rho2 = felds_dot3(e, e);
    /* beyond 1e154 m the squares overflow: the slower hypot keeps rho finite */
    double rho = rho2 <= DBL_MAX ? sqrt(rho2) : hypot(hypot(e[0], e[1]), e[2]);
    for (int k = 0; k < 3; k++)
        e[k] = rho > 0 ? e[k] / rho : 0.0;
    return rho;
}

static void source_field(const struct felds_source *s, const double p[3], double b[3])
{
    if (s->kind == FELDS_SOURCE_MAP) {
        s->map(s->map_user, p, b);
        return;
    }
    if (s->kind == FELDS_SOURCE_POLYLINE) {
        felds_polyline_field(s->vertices, s->nvertices, s->current, p, b);
        return;
    }
    double z, e[3], br, bz;
    double rho = local(s, p, &z, e);
    int fast = s->surrogate && felds_surrogate_eval(s->surrogate, rho, z, &br, &bz);
    if (!fast && s->kind == FELDS_SOURCE_LOOP)
        felds_loop_field_cyl(s->radius, s->current, rho, z, &br, &bz);
    else if (!fast)
        felds_coil_field_cyl(s->r_inner, s->r_outer, s->length, s->turns, s->current, rho, z, &br,
                             &bz);
    for (int k = 0; k < 3; k++)
        b[k] = br * e[k] + bz * s->axis[k];
}

void felds_field(const struct felds_source *src, int n, const double p[3], double b[3])
{
    b[0] = b[1] = b[2] = 0.0;
    for (int i = 0; i < n; i++) {
        double bi[3];
        source_field(&src[i], p, bi);
        for (int k = 0; k < 3; k++)
            b[k] += bi[k];
    }
}

static double segment_distance(const double a[3], const double b[3], const double p[3])
{
    double ab[3], ap[3];
    for (int k = 0; k < 3; k++)
        ab[k] = b[k] - a[k], ap[k] = p[k] - a[k];
    double l2 = felds_dot3(ab, ab), t = l2 > 0 ? felds_dot3(ap, ab) / l2 : 0.0;
    t = fmin(1.0, fmax(0.0, t));
    double d[3];
    for (int k = 0; k < 3; k++)
        d[k] = ap[k] - t * ab[k];
    return sqrt(felds_dot3(d, d));
}

double felds_source_distance(const struct felds_source *src, int n, const double p[3])
{
    double best = INFINITY;
    for (int i = 0; i < n; i++) {
        const struct felds_source *s = &src[i];
        double d;
        if (s->kind == FELDS_SOURCE_POLYLINE) {
            d = INFINITY;
            for (int v = 0; v + 1 < s->nvertices; v++)
                d = fmin(d, segment_distance(s->vertices[v], s->vertices[v + 1], p));
        } else {
            double z, e[3], rho = local(s, p, &z, e);
            if (s->kind == FELDS_SOURCE_MAP) {
                d = fmax(0.0, z - s->map_top);
            } else if (s->kind == FELDS_SOURCE_LOOP) {
                d = hypot(rho - s->radius, z);
            } else {
                double h = 0.5 * s->length;
                double dr = rho < s->r_inner ? s->r_inner - rho
                                             : (rho > s->r_outer ? rho - s->r_outer : 0.0);
                double dz = fabs(z) > h ? fabs(z) - h : 0.0;
                d = hypot(dr, dz);
            }
        }
        best = fmin(best, d);
    }
    return best;
}

int felds_sources_coaxial(const struct felds_source *src, int n, double origin[3], double axis[3])
{
    if (n < 1)
        return 0;
    for (int i = 0; i < n; i++) {
        if (src[i].kind == FELDS_SOURCE_POLYLINE)
            return 0;
        double c[3], d[3];
        felds_cross3(src[i].axis, src[0].axis, c);
        for (int k = 0; k < 3; k++)
            d[k] = src[i].centre[k] - src[0].centre[k];
        double e[3];
        felds_cross3(d, src[0].axis, e);
        double scale = 1.0 + sqrt(felds_dot3(d, d));
        if (sqrt(felds_dot3(c, c)) > 1e-12 || sqrt(felds_dot3(e, e)) > 1e-12 * scale)
            return 0;
    }
    memcpy(origin, src[0].centre, sizeof(double) * 3);
    memcpy(axis, src[0].axis, sizeof(double) * 3);
    return 1;
}

/* ---- Taylor coefficients on the axis ------------------------------------------------------- */

#define TAYLOR_MAX 127

/* f_m for m = 0..order: the Taylor coefficients of (r^2 + (u + s)^2)^(-3/2) in s, that is
 * rho^(-3-m) C_m^(3/2)(-u/rho) with rho^2 = r^2 + u^2 (Gegenbauer's generating function). */
static void inverse_cube_taylor(double r, double u, int order, double *f)
{
    double rho = hypot(r, u), x = -u / rho, inv = 1.0 / rho;
    double c0 = 1.0, c1 = 3.0 * x, scale = inv * inv * inv;
    f[0] = scale * c0;
    if (order >= 1)
        f[1] = scale * inv * c1;
    scale *= inv;
    for (int m = 2; m <= order; m++) {
        double c2 = (2.0 * x * (m + 0.5) * c1 - (m + 1.0) * c0) / m;
        scale *= inv;
        f[m] = scale * c2;
        c0 = c1;
        c1 = c2;
    }
}

struct taylor_ctx {
    double u_plus, u_minus; /* from the coil's two end planes to the expansion point */
    int order;
};

/* A sheet of radius r, unit surface current: B_z = (mu0/2) [g(z + h) - g(z - h)] with
 * g(u) = u / sqrt(r^2 + u^2), whose Taylor coefficients are g_0 = g(u) and
 * g_n = r^2 f_(n-1) / n. */
static void sheet_taylor(double r, void *ctx, double *out)
{
    const struct taylor_ctx *tc = ctx;
    double fp[TAYLOR_MAX + 1], fm[TAYLOR_MAX + 1];
    inverse_cube_taylor(r, tc->u_plus, tc->order, fp);
    inverse_cube_taylor(r, tc->u_minus, tc->order, fm);
    out[0] =
        0.5 * FELDS_MU0 * (tc->u_plus / hypot(r, tc->u_plus) - tc->u_minus / hypot(r, tc->u_minus));
    for (int k = 1; k <= tc->order; k++)
        out[k] = 0.5 * FELDS_MU0 * r * r * (fp[k - 1] - fm[k - 1]) / k;
}

int felds_axial_taylor(const struct felds_source *src, int n, const double p[3], int order,
                       double *t)
{
    double origin[3], axis[3];
    if (order < 0 || order > TAYLOR_MAX || !felds_sources_coaxial(src, n, origin, axis))
        return FELDS_ERR_INVALID;
    for (int i = 0; i < n; i++)
        if (src[i].kind == FELDS_SOURCE_MAP)
            return FELDS_ERR_INVALID; /* no derivatives on the axis */
    memset(t, 0, sizeof(double) * (size_t)(order + 1));
    for (int i = 0; i < n; i++) {
        double z, e[3], rho = local(&src[i], p, &z, e);
        if (rho > 1e-12 * (1.0 + fabs(z)))
            return FELDS_ERR_INVALID;
        const struct felds_source *s = &src[i];
        /* a source facing the other way: B_axis(s) = -B_local(z - s) */
        double sign = felds_dot3(s->axis, axis) > 0 ? 1.0 : -1.0, flip = sign;
        double local_t[TAYLOR_MAX + 1] = {0};
        if (s->kind == FELDS_SOURCE_LOOP) {
            inverse_cube_taylor(s->radius, z, order, local_t);
            for (int k = 0; k <= order; k++, flip *= sign)
                t[k] += flip * 0.5 * FELDS_MU0 * s->current * s->radius * s->radius * local_t[k];
            continue;
        }
        double h = 0.5 * s->length,
               j = s->turns * s->current / ((s->r_outer - s->r_inner) * s->length);
        if (winding_far_taylor(s->r_inner, s->r_outer, h, s->turns * s->current / s->length, z,
                               order, local_t)) {
            j = 1.0; /* the series' coefficients are in tesla already */
        } else {
            struct taylor_ctx tc = {z + h, z - h, order};
            struct radial rd = {
                {I * fabs(z + h), I * fabs(z - h)}, 0.0, 0, sheet_taylor, &tc, order + 1};
            radial_panel(&rd, s->r_inner, s->r_outer, 0, local_t);
        }
        for (int k = 0; k <= order; k++, flip *= sign)
            t[k] += flip * j * local_t[k];
    }
    return FELDS_OK;
}
