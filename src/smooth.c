/* felds — smoothing by local least squares in time, derivatives, and eq. 5.2's friction. */
#include "felds/smooth.h"
#include "internal.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#define MAX_ORDER 6
#define PATH_EXTENT 1e3 /* m: farther than any docking felds simulates begins */

int felds_path_read(const char *path, double **t, double **xyz, long *n, struct felds_error *err)
{
    static const char *const names[4] = {"t_s", "x_m", "y_m", "z_m"};
    int col[4];
    struct felds_numbers m;
    *t = *xyz = NULL, *n = 0;
    int st = felds_read_named_columns(path, 4, names, col, &m, err);
    if (st != FELDS_OK)
        return st;
    *t = malloc(sizeof **t * (size_t)m.rows), *xyz = malloc(sizeof **xyz * 3 * (size_t)m.rows);
    if (!*t || !*xyz) {
        free(*t), free(*xyz), free(m.v);
        *t = *xyz = NULL;
        return felds_error_set(err, FELDS_ERR_NOMEM, "out of memory");
    }
    for (long i = 0; i < m.rows && st == FELDS_OK; i++) {
        const double *row = m.v + (size_t)i * m.cols;
        (*t)[i] = row[col[0]];
        for (int k = 0; k < 3; k++)
            (*xyz)[3 * i + k] = row[col[1 + k]];
        /* what triangulate refuses, every reader of paths refuses: a sample out of order or
         * twice, and a place no experiment of felds's reaches (z = 1e6 m was fitted) */
        const double *p = *xyz + 3 * i;
        if (i > 0 && !((*t)[i] > (*t)[i - 1]))
            st = felds_error_set(err, FELDS_ERR_INVALID, "row %ld: the times must increase", i + 1);
        else if (!(fabs(p[0]) <= PATH_EXTENT && fabs(p[1]) <= PATH_EXTENT &&
                   fabs(p[2]) <= PATH_EXTENT))
            st = felds_error_set(err, FELDS_ERR_RANGE,
                                 "row %ld: (%g, %g, %g) m is beyond %g m from the pole face", i + 1,
                                 p[0], p[1], p[2], PATH_EXTENT);
    }
    free(m.v);
    if (st != FELDS_OK) {
        felds_error_locate(err, path, 0, NULL);
        free(*t), free(*xyz);
        *t = *xyz = NULL;
        return st;
    }
    *n = m.rows;
    return FELDS_OK;
}

/* Solves the (m x m) system a c = b by Gaussian elimination with partial pivoting (a and b
 * are overwritten); -1 when singular. */
static int solve(double a[MAX_ORDER + 1][MAX_ORDER + 1], double *b, int m)
{
    for (int k = 0; k < m; k++) {
        int p = k;
        for (int i = k + 1; i < m; i++)
            if (fabs(a[i][k]) > fabs(a[p][k]))
                p = i;
        if (!(fabs(a[p][k]) > 1e-300))
            return -1;
        if (p != k) {
            for (int j = 0; j < m; j++) {
                double s = a[k][j];
                a[k][j] = a[p][j], a[p][j] = s;
            }
            double s = b[k];
            b[k] = b[p], b[p] = s;
        }
        for (int i = k + 1; i < m; i++) {
            double f = a[i][k] / a[k][k];
            for (int j = k; j < m; j++)
                a[i][j] -= f * a[k][j];
            b[i] -= f * b[k];
        }
    }
    for (int k = m - 1; k >= 0; k--) {
        for (int j = k + 1; j < m; j++)
            b[k] -= a[k][j] * b[j];
        b[k] /= a[k][k];
    }
    return 0;
}

/* The window of w samples about i, shifted inwards at the ends: [*a, *a + w). */
static long window_start(long i, long n, int w)
{
    long a = i - w / 2;
    if (a + w > n)
        a = n - w;
    return a < 0 ? 0 : a;
}

/* The polynomial of `order` through x over sample i's window, by least squares in
 * tau = (t - t_i) / scale; its value and first two derivatives at t_i (per second). */
static int local_fit(const double *t, const double *x, long n, int dim, int k, long i, int w,
                     int order, double out[3])
{
    long a = window_start(i, n, w), b = a + w > n ? n : a + w;
    double scale = fmax(t[b - 1] - t[i], t[i] - t[a]);
    if (!(scale > 0))
        return -1;
    int m = order + 1;
    double N[MAX_ORDER + 1][MAX_ORDER + 1] = {{0}}, r[MAX_ORDER + 1] = {0};
    for (long j = a; j < b; j++) {
        double tau = (t[j] - t[i]) / scale, p[MAX_ORDER + 1];
        p[0] = 1;
        for (int q = 1; q < m; q++)
            p[q] = p[q - 1] * tau;
        for (int q = 0; q < m; q++) {
            r[q] += p[q] * x[j * dim + k];
            for (int s = 0; s < m; s++)
                N[q][s] += p[q] * p[s];
        }
    }
    if (solve(N, r, m) != 0)
        return -1;
    out[0] = r[0];
    out[1] = m > 1 ? r[1] / scale : 0;
    out[2] = m > 2 ? 2 * r[2] / (scale * scale) : 0;
    return 0;
}

/* Central differences for uneven steps h1 = t_i - t_{i-1}, h2 = t_{i+1} - t_i (one-sided
 * ones of the same order at the ends). */
static void differences(const double *t, const double *p, long n, int dim, double *vel,
                        double *acc)
{
    for (long i = 0; i < n; i++) {
        long c = i == 0 ? 1 : i == n - 1 ? n - 2 : i; /* the three samples' middle */
        double h1 = t[c] - t[c - 1], h2 = t[c + 1] - t[c], d = t[i] - t[c];
        for (int k = 0; k < dim; k++) {
            double x0 = p[(c - 1) * dim + k], x1 = p[c * dim + k], x2 = p[(c + 1) * dim + k];
            /* the parabola through the three, differentiated at t_i */
            double a2 = 2 * (h1 * x2 - (h1 + h2) * x1 + h2 * x0) / (h1 * h2 * (h1 + h2));
            double v1 = (h1 * h1 * x2 - h2 * h2 * x0 - (h1 * h1 - h2 * h2) * x1) /
                        (h1 * h2 * (h1 + h2));
            if (vel)
                vel[i * dim + k] = v1 + a2 * d;
            if (acc)
                acc[i * dim + k] = a2;
        }
    }
}

int felds_smooth(const double *t, const double *x, long n, int dim,
                 const struct felds_smooth_options *opt, double *pos, double *vel, double *acc,
                 struct felds_error *err)
{
    int w = opt->window, order = opt->method == FELDS_SMOOTH_SAVGOL ? opt->order : 1;
    int passes = opt->method == FELDS_SMOOTH_REPEATED ? opt->passes : 1;
    if (dim < 1 || w < 3 || w % 2 == 0 || passes < 1 || passes > 10000 || order < 1 ||
        order > MAX_ORDER || order >= w)
        return felds_error_set(err, FELDS_ERR_INVALID,
                               "the window must be odd and >= 3, the passes >= 1 and the order "
                               "1 to %d and below the window",
                               MAX_ORDER);
    if (n < w)
        return felds_error_set(err, FELDS_ERR_INVALID, "%ld samples are fewer than the window's %d",
                               n, w);
    for (long i = 1; i < n; i++)
        if (!(t[i] > t[i - 1]))
            return felds_error_set(err, FELDS_ERR_INVALID,
                                   "sample %ld: the times must increase", i + 1);
    size_t size = sizeof(double) * (size_t)n * dim;
    double *cur = malloc(size), *next = malloc(size);
    if (!cur || !next) {
        free(cur), free(next);
        return felds_error_set(err, FELDS_ERR_NOMEM, "out of memory");
    }
    memcpy(cur, x, size);
    int st = FELDS_OK;
    for (int p = 0; p < passes && st == FELDS_OK; p++) {
        for (long i = 0; i < n && st == FELDS_OK; i++)
            for (int k = 0; k < dim; k++) {
                double f[3];
                if (local_fit(t, cur, n, dim, k, i, w, order, f) != 0) {
                    st = felds_error_set(err, FELDS_ERR_NUMERIC,
                                         "the window about sample %ld cannot be fitted", i + 1);
                    break;
                }
                next[i * dim + k] = f[0];
                if (opt->method == FELDS_SMOOTH_SAVGOL) {
                    if (vel)
                        vel[i * dim + k] = f[1];
                    if (acc)
                        acc[i * dim + k] = f[2];
                }
            }
        double *s = cur;
        cur = next, next = s;
    }
    if (st == FELDS_OK) {
        if (pos)
            memcpy(pos, cur, size);
        if (opt->method != FELDS_SMOOTH_SAVGOL)
            differences(t, cur, n, dim, vel, acc);
    }
    free(cur), free(next);
    return st;
}

int felds_friction(const double *t, const double *x, const double *vel, const double *acc,
                   long n, double t0, double t1, double mass, struct felds_friction *out,
                   struct felds_error *err)
{
    memset(out, 0, sizeof *out);
    if (!(t1 > t0) || !(mass > 0))
        return felds_error_set(err, FELDS_ERR_INVALID, "the interval must end after it starts, "
                               "and the mass be > 0");
    long a = 0, b;
    while (a < n && t[a] < t0)
        a++;
    for (b = a; b < n && t[b] <= t1;)
        b++;
    long m = b - a;
    if (m < 4)
        return felds_error_set(err, FELDS_ERR_INVALID,
                               "%ld samples between %g and %g s: at least 4 are needed", m, t0, t1);
    out->samples = m;
    out->accel_time_avg = (vel[b - 1] - vel[a]) / (t[b - 1] - t[a]);
    for (long i = a; i < b; i++)
        out->accel_point_avg += acc[i] / m;
    /* the parabola x = c0 + c1 tau + c2 tau^2 / 2 through the raw positions */
    double tm = 0.5 * (t[a] + t[b - 1]), s = 0.5 * (t[b - 1] - t[a]);
    double N[MAX_ORDER + 1][MAX_ORDER + 1] = {{0}}, r[MAX_ORDER + 1] = {0};
    for (long i = a; i < b; i++) {
        double tau = (t[i] - tm) / s, p[3] = {1, tau, 0.5 * tau * tau};
        for (int q = 0; q < 3; q++) {
            r[q] += p[q] * x[i];
            for (int k = 0; k < 3; k++)
                N[q][k] += p[q] * p[k];
        }
    }
    double Nc[MAX_ORDER + 1][MAX_ORDER + 1], e2[MAX_ORDER + 1] = {0, 0, 1};
    memcpy(Nc, N, sizeof N);
    if (solve(N, r, 3) != 0 || solve(Nc, e2, 3) != 0) /* e2 becomes the third column of N^-1 */
        return felds_error_set(err, FELDS_ERR_NUMERIC, "the parabola cannot be fitted");
    double sse = 0;
    for (long i = a; i < b; i++) {
        double tau = (t[i] - tm) / s, e = x[i] - (r[0] + r[1] * tau + 0.5 * r[2] * tau * tau);
        sse += e * e;
    }
    double var = sse / (m - 3);
    out->accel_fit = r[2] / (s * s);
    out->accel_fit_err = sqrt(var * e2[2]) / (s * s);
    out->force = mass * out->accel_fit;
    out->force_err = mass * out->accel_fit_err;
    return FELDS_OK;
}

/* Sums for the least-squares line of d against z over a run of samples. */
struct line_sums {
    double n, z, d, zz, zd, dd;
};

static void line_add(struct line_sums *s, double z, double d, double sign)
{
    s->n += sign, s->z += sign * z, s->d += sign * d;
    s->zz += sign * z * z, s->zd += sign * z * d, s->dd += sign * d * d;
}

/* The line's slope, intercept and squares left. */
static double line_fit(const struct line_sums *s, double *slope, double *intercept)
{
    double szz = s->zz - s->z * s->z / s->n, szd = s->zd - s->z * s->d / s->n;
    double sdd = s->dd - s->d * s->d / s->n;
    *slope = szz > 0 ? szd / szz : 0;
    *intercept = (s->d - *slope * s->z) / s->n;
    return fmax(0, sdd - *slope * szd);
}

/* The path's own noise across the axis (m, each coordinate): the rms of the second
 * differences of x and y over sqrt(6), which a smooth path's curvature hardly reaches. */
static double path_noise(const double *xyz, long n)
{
    double s2 = 0;
    for (long i = 1; i + 1 < n; i++)
        for (int c = 0; c < 2; c++) {
            double dd = xyz[3 * (i + 1) + c] - 2 * xyz[3 * i + c] + xyz[3 * (i - 1) + c];
            s2 += dd * dd;
        }
    return n > 2 ? sqrt(s2 / (2.0 * (n - 2)) / 6) : 0;
}

int felds_path_bend(const double *xyz, long n, double min_lateral, struct felds_bend *out,
                    struct felds_error *err)
{
    memset(out, 0, sizeof *out);
    if (n < 6)
        return felds_error_set(err, FELDS_ERR_INVALID, "a bend needs 6 points or more, not %ld", n);
    double *d = malloc(sizeof *d * (size_t)n);
    if (!d)
        return felds_error_set(err, FELDS_ERR_NOMEM, "out of memory");
    struct line_sums all = {0}, before = {0}, after;
    for (long i = 0; i < n; i++) {
        d[i] = hypot(xyz[3 * i] - xyz[0], xyz[3 * i + 1] - xyz[1]);
        out->max_lateral = fmax(out->max_lateral, d[i]);
        line_add(&all, xyz[3 * i + 2], d[i], 1);
    }
    double a, b, one = line_fit(&all, &a, &b), best = INFINITY;
    after = all;
    for (long k = 1; k < n; k++) { /* samples [0, k) before, [k, n) after */
        line_add(&before, xyz[3 * (k - 1) + 2], d[k - 1], 1);
        line_add(&after, xyz[3 * (k - 1) + 2], d[k - 1], -1);
        if (k < 3 || n - k < 3)
            continue;
        double a1, b1, a2, b2, sse = line_fit(&before, &a1, &b1) + line_fit(&after, &a2, &b2);
        if (sse < best) {
            best = sse, out->at = k, out->slope_before = a1, out->slope_after = a2;
            double zk = xyz[3 * k + 2], meet = a1 != a2 ? (b2 - b1) / (a1 - a2) : zk;
            double lo = fmin(xyz[3 * (k - 1) + 2], zk), hi = fmax(xyz[3 * (k - 1) + 2], zk);
            out->height = meet >= lo - (hi - lo) && meet <= hi + (hi - lo) ? meet : zk;
        }
    }
    free(d);
    out->rms = sqrt(best / n);
    /* the two lines' two more parameters must earn their keep: F(2, n - 4) over 10 */
    out->found = n > 4 && best > 0 ? (one - best) / 2 / (best / (n - 4)) > 10 : one > 0;
    out->found = out->found && out->max_lateral >= fmax(min_lateral, 10 * path_noise(xyz, n));
    return FELDS_OK;
}
