/* felds — calibration by the DLT and Levenberg-Marquardt, and triangulation. */
#include "felds/calib.h"
#include "felds/track.h"
#include "internal.h"

#include <gsl/gsl_blas.h>
#include <gsl/gsl_linalg.h>
#include <gsl/gsl_multifit_nlinear.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

int felds_calib_points_read(const char *path, struct felds_calib_point **points, int *n,
                            struct felds_error *err)
{
    static const char *const names[5] = {"x_m", "y_m", "z_m", "u_px", "v_px"};
    int col[5];
    struct felds_numbers m;
    *points = NULL, *n = 0;
    int st = felds_read_named_columns(path, 5, names, col, &m, err);
    if (st != FELDS_OK)
        return st;
    struct felds_calib_point *p = malloc(sizeof *p * (size_t)m.rows);
    if (!p) {
        free(m.v);
        return felds_error_set(err, FELDS_ERR_NOMEM, "out of memory");
    }
    for (int i = 0; i < m.rows; i++) {
        const double *row = m.v + (size_t)i * m.cols;
        p[i] = (struct felds_calib_point){{row[col[0]], row[col[1]], row[col[2]]}, row[col[3]],
                                          row[col[4]]};
    }
    free(m.v);
    *points = p, *n = m.rows;
    return FELDS_OK;
}

/* ---- rotations ----------------------------------------------------------------------------- */

/* R from the rotation vector w (axis times angle, Rodrigues' formula). */
static void rotation_of(const double w[3], double R[3][3])
{
    double th = sqrt(felds_dot3(w, w));
    double k[3] = {0, 0, 0};
    if (th > 0)
        k[0] = w[0] / th, k[1] = w[1] / th, k[2] = w[2] / th;
    double c = cos(th), s = sin(th), v = 1 - c;
    R[0][0] = c + k[0] * k[0] * v, R[0][1] = k[0] * k[1] * v - k[2] * s;
    R[0][2] = k[0] * k[2] * v + k[1] * s;
    R[1][0] = k[1] * k[0] * v + k[2] * s, R[1][1] = c + k[1] * k[1] * v;
    R[1][2] = k[1] * k[2] * v - k[0] * s;
    R[2][0] = k[2] * k[0] * v - k[1] * s, R[2][1] = k[2] * k[1] * v + k[0] * s;
    R[2][2] = c + k[2] * k[2] * v;
}

/* The rotation vector of R (the inverse of rotation_of), through its quaternion. */
static void vector_of(const double R[3][3], double w[3])
{
    double q[4]; /* w, x, y, z by the largest of the four, for stability */
    double tr = R[0][0] + R[1][1] + R[2][2];
    if (tr > 0) {
        double s = 2 * sqrt(1 + tr);
        q[0] = s / 4, q[1] = (R[2][1] - R[1][2]) / s, q[2] = (R[0][2] - R[2][0]) / s;
        q[3] = (R[1][0] - R[0][1]) / s;
    } else if (R[0][0] > R[1][1] && R[0][0] > R[2][2]) {
        double s = 2 * sqrt(1 + R[0][0] - R[1][1] - R[2][2]);
        q[0] = (R[2][1] - R[1][2]) / s, q[1] = s / 4, q[2] = (R[0][1] + R[1][0]) / s;
        q[3] = (R[0][2] + R[2][0]) / s;
    } else if (R[1][1] > R[2][2]) {
        double s = 2 * sqrt(1 + R[1][1] - R[0][0] - R[2][2]);
        q[0] = (R[0][2] - R[2][0]) / s, q[1] = (R[0][1] + R[1][0]) / s, q[2] = s / 4;
        q[3] = (R[1][2] + R[2][1]) / s;
    } else {
        double s = 2 * sqrt(1 + R[2][2] - R[0][0] - R[1][1]);
        q[0] = (R[1][0] - R[0][1]) / s, q[1] = (R[0][2] + R[2][0]) / s;
        q[2] = (R[1][2] + R[2][1]) / s, q[3] = s / 4;
    }
    if (q[0] < 0)
        for (int i = 0; i < 4; i++)
            q[i] = -q[i];
    double sn = sqrt(q[1] * q[1] + q[2] * q[2] + q[3] * q[3]), th = 2 * atan2(sn, q[0]);
    for (int i = 0; i < 3; i++)
        w[i] = sn > 0 ? q[i + 1] / sn * th : 0;
}

/* ---- the direct linear transform ----------------------------------------------------------- */

/* The normalising similarity of n points of dim coordinates (stride apart): the centroid to
 * the origin and the mean distance to sqrt(dim). T is (dim + 1) x (dim + 1), row-major. */
static void normaliser(const double *p, int n, int stride, int dim, double *T)
{
    double c[3] = {0, 0, 0}, d = 0;
    for (int i = 0; i < n; i++)
        for (int k = 0; k < dim; k++)
            c[k] += p[i * stride + k] / n;
    for (int i = 0; i < n; i++) {
        double s = 0;
        for (int k = 0; k < dim; k++)
            s += (p[i * stride + k] - c[k]) * (p[i * stride + k] - c[k]);
        d += sqrt(s) / n;
    }
    double f = d > 0 ? sqrt((double)dim) / d : 1;
    int m = dim + 1;
    memset(T, 0, sizeof(double) * m * m);
    for (int k = 0; k < dim; k++)
        T[k * m + k] = f, T[k * m + dim] = -f * c[k];
    T[dim * m + dim] = 1;
}

/* P by the DLT on normalised points; the smallest singular value's ratio to the next tells
 * whether the target pins P down (a plane does not). */
static int dlt(const struct felds_calib_point *pts, int n, double P[3][4], struct felds_error *err)
{
    double *X = malloc(sizeof(double) * 3 * n), *x = malloc(sizeof(double) * 2 * n);
    gsl_matrix *A = gsl_matrix_calloc((size_t)2 * n, 12), *V = gsl_matrix_alloc(12, 12);
    gsl_vector *S = gsl_vector_alloc(12), *work = gsl_vector_alloc(12);
    int st = X && x && A && V && S && work ? FELDS_OK
                                           : felds_error_set(err, FELDS_ERR_NOMEM, "out of memory");
    double T3[16], T2[9];
    if (st == FELDS_OK) {
        for (int i = 0; i < n; i++) {
            memcpy(X + 3 * i, pts[i].X, sizeof(double) * 3);
            x[2 * i] = pts[i].u, x[2 * i + 1] = pts[i].v;
        }
        normaliser(X, n, 3, 3, T3);
        normaliser(x, n, 2, 2, T2);
        for (int i = 0; i < n; i++) {
            double h[4], u, v;
            for (int r = 0; r < 4; r++)
                h[r] = T3[r * 4 + 0] * X[3 * i] + T3[r * 4 + 1] * X[3 * i + 1] +
                       T3[r * 4 + 2] * X[3 * i + 2] + T3[r * 4 + 3];
            u = T2[0] * x[2 * i] + T2[2], v = T2[4] * x[2 * i + 1] + T2[5];
            for (int k = 0; k < 4; k++) {
                gsl_matrix_set(A, (size_t)2 * i, (size_t)k, h[k]);
                gsl_matrix_set(A, (size_t)2 * i, (size_t)8 + k, -u * h[k]);
                gsl_matrix_set(A, (size_t)2 * i + 1, (size_t)4 + k, h[k]);
                gsl_matrix_set(A, (size_t)2 * i + 1, (size_t)8 + k, -v * h[k]);
            }
        }
        if (gsl_linalg_SV_decomp(A, V, S, work) != 0)
            st = felds_error_set(err, FELDS_ERR_NUMERIC, "the DLT's SVD failed");
    }
    /* a plane or a line leaves more than one P: a second singular value near zero */
    if (st == FELDS_OK && !(gsl_vector_get(S, 10) > 1e-6 * gsl_vector_get(S, 0)))
        st = felds_error_set(err, FELDS_ERR_INVALID,
                             "the calibration points lie in a plane or a line: a target "
                             "needs depth");
    if (st == FELDS_OK) { /* P = T2^-1 Pn T3 */
        double Pn[3][4], T2i[3][3] = {{1 / T2[0], 0, -T2[2] / T2[0]},
                                      {0, 1 / T2[4], -T2[5] / T2[4]},
                                      {0, 0, 1}};
        for (int r = 0; r < 3; r++)
            for (int c = 0; c < 4; c++)
                Pn[r][c] = gsl_matrix_get(V, (size_t)(4 * r + c), 11);
        for (int r = 0; r < 3; r++)
            for (int c = 0; c < 4; c++) {
                double s = 0;
                for (int a = 0; a < 3; a++)
                    for (int b = 0; b < 4; b++)
                        s += T2i[r][a] * Pn[a][b] * T3[b * 4 + c];
                P[r][c] = s;
            }
    }
    free(X), free(x);
    gsl_matrix_free(A), gsl_matrix_free(V);
    gsl_vector_free(S), gsl_vector_free(work);
    return st;
}

/* P = K [R | t]: K upper triangular with a positive diagonal from M M^T = K K^T (M the left
 * 3 x 3, its sign chosen so that det M > 0 and points lie in front), R = K^-1 M. */
static int split_projection(double P[3][4], struct felds_camera_spec *cam)
{
    double M[3][3];
    for (int r = 0; r < 3; r++)
        for (int c = 0; c < 3; c++)
            M[r][c] = P[r][c];
    double det = M[0][0] * (M[1][1] * M[2][2] - M[1][2] * M[2][1]) -
                 M[0][1] * (M[1][0] * M[2][2] - M[1][2] * M[2][0]) +
                 M[0][2] * (M[1][0] * M[2][1] - M[1][1] * M[2][0]);
    if (!(fabs(det) > 0))
        return -1;
    double sign = det > 0 ? 1 : -1;
    for (int r = 0; r < 3; r++)
        for (int c = 0; c < 4; c++)
            P[r][c] *= sign;
    /* S = M M^T; K K^T = S with K upper: Cholesky of the reversed S */
    double S[3][3];
    for (int r = 0; r < 3; r++)
        for (int c = 0; c < 3; c++)
            S[r][c] = P[r][0] * P[c][0] + P[r][1] * P[c][1] + P[r][2] * P[c][2];
    double k22 = sqrt(S[2][2]);
    double k12 = S[1][2] / k22, k02 = S[0][2] / k22;
    double k11 = sqrt(S[1][1] - k12 * k12);
    double k01 = (S[0][1] - k02 * k12) / k11;
    double k00 = sqrt(S[0][0] - k01 * k01 - k02 * k02);
    if (!(k00 > 0 && k11 > 0 && k22 > 0))
        return -1;
    double K[3][3] = {{k00, k01, k02}, {0, k11, k12}, {0, 0, k22}};
    /* K^-1 (upper triangular) applied to P's columns */
    double Ki[3][3] = {{1 / k00, -k01 / (k00 * k11), (k01 * k12 - k02 * k11) / (k00 * k11 * k22)},
                       {0, 1 / k11, -k12 / (k11 * k22)},
                       {0, 0, 1 / k22}};
    for (int r = 0; r < 3; r++) {
        for (int c = 0; c < 3; c++)
            cam->R[r][c] = Ki[r][0] * P[0][c] + Ki[r][1] * P[1][c] + Ki[r][2] * P[2][c];
        cam->t[r] = Ki[r][0] * P[0][3] + Ki[r][1] * P[1][3] + Ki[r][2] * P[2][3];
    }
    cam->fx = K[0][0] / k22, cam->fy = K[1][1] / k22;
    cam->cx = K[0][2] / k22, cam->cy = K[1][2] / k22; /* the skew K[0][1] is left out */
    return 0;
}

/* ---- the refinement ------------------------------------------------------------------------ */

/* The parameters: fx, fy, cx, cy, the rotation vector, t, then the free distortion terms. */
enum { CORE = 10 };

struct fit {
    const struct felds_calib_point *pts;
    int n;
    enum felds_calib_lens lens;
    struct felds_camera_spec cam; /* a template for the size */
};

static int lens_terms(enum felds_calib_lens lens)
{
    return lens == FELDS_LENS_NONE ? 0 : lens == FELDS_LENS_K1 ? 1 : lens == FELDS_LENS_K1K2 ? 2 : 5;
}

static void to_camera(const gsl_vector *p, const struct fit *f, struct felds_camera_spec *cam)
{
    *cam = f->cam;
    cam->fx = gsl_vector_get(p, 0), cam->fy = gsl_vector_get(p, 1);
    cam->cx = gsl_vector_get(p, 2), cam->cy = gsl_vector_get(p, 3);
    double w[3] = {gsl_vector_get(p, 4), gsl_vector_get(p, 5), gsl_vector_get(p, 6)};
    rotation_of(w, cam->R);
    for (int i = 0; i < 3; i++)
        cam->t[i] = gsl_vector_get(p, 7 + (size_t)i);
    double *terms[5] = {&cam->k1, &cam->k2, &cam->p1, &cam->p2, &cam->k3};
    for (int i = 0; i < 5; i++)
        *terms[i] = i < lens_terms(f->lens) ? gsl_vector_get(p, CORE + (size_t)i) : 0;
}

static void from_camera(const struct felds_camera_spec *cam, enum felds_calib_lens lens,
                        gsl_vector *p)
{
    gsl_vector_set(p, 0, cam->fx), gsl_vector_set(p, 1, cam->fy);
    gsl_vector_set(p, 2, cam->cx), gsl_vector_set(p, 3, cam->cy);
    double w[3];
    vector_of(cam->R, w);
    for (int i = 0; i < 3; i++)
        gsl_vector_set(p, 4 + (size_t)i, w[i]), gsl_vector_set(p, 7 + (size_t)i, cam->t[i]);
    const double terms[5] = {cam->k1, cam->k2, cam->p1, cam->p2, cam->k3};
    for (int i = 0; i < lens_terms(lens); i++)
        gsl_vector_set(p, CORE + (size_t)i, terms[i]);
}

static int residuals(const gsl_vector *p, void *data, gsl_vector *r)
{
    const struct fit *f = data;
    struct felds_camera_spec cam;
    to_camera(p, f, &cam);
    for (int i = 0; i < f->n; i++) {
        double uv[2];
        if (!(felds_camera_project(&cam, f->pts[i].X, uv) > 0))
            uv[0] = uv[1] = 1e6; /* behind the camera: far off */
        gsl_vector_set(r, (size_t)2 * i, uv[0] - f->pts[i].u);
        gsl_vector_set(r, (size_t)2 * i + 1, uv[1] - f->pts[i].v);
    }
    return GSL_SUCCESS;
}

static double rms_of(const struct felds_camera_spec *cam, const struct felds_calib_point *pts,
                     int n)
{
    double s = 0;
    for (int i = 0; i < n; i++) {
        double uv[2];
        if (!(felds_camera_project(cam, pts[i].X, uv) > 0))
            return INFINITY;
        s += (uv[0] - pts[i].u) * (uv[0] - pts[i].u) + (uv[1] - pts[i].v) * (uv[1] - pts[i].v);
    }
    return sqrt(s / n);
}

static void set_position(struct felds_camera_spec *cam)
{
    for (int i = 0; i < 3; i++) /* C = -R^T t */
        cam->position[i] =
            -(cam->R[0][i] * cam->t[0] + cam->R[1][i] * cam->t[1] + cam->R[2][i] * cam->t[2]);
}

/* A fit that a lens and a sensor could have made: a finite residual, finite and positive
 * focal lengths, finite distortion with k1 within the +-1 an experiment's camera takes. A
 * degenerate set of points (not seen by one camera, or coplanar) ends elsewhere: rms
 * infinite, fx 0, fy negative. */
static int a_camera(const struct felds_camera_spec *c, double rms)
{
    const double terms[4] = {c->k2, c->k3, c->p1, c->p2};
    for (int i = 0; i < 4; i++)
        if (!isfinite(terms[i]))
            return 0;
    return isfinite(rms) && c->fx > 0 && c->fy > 0 && isfinite(c->fx) && isfinite(c->fy) &&
           isfinite(c->cx) && isfinite(c->cy) && fabs(c->k1) <= 1;
}

int felds_calibrate(const struct felds_calib_point *points, int n, int width, int height,
                    enum felds_calib_lens lens, struct felds_camera_spec *cam,
                    struct felds_calib_result *out, struct felds_error *err)
{
    memset(out, 0, sizeof *out);
    if (n < 6)
        return felds_error_set(err, FELDS_ERR_INVALID,
                               "a calibration needs 6 points or more, not %d", n);
    if (width < 1 || height < 1)
        return felds_error_set(err, FELDS_ERR_INVALID, "a calibration needs the image's size");
    double P[3][4];
    int st = dlt(points, n, P, err);
    if (st != FELDS_OK)
        return st;
    struct felds_camera_spec c = *cam;
    c.width = width, c.height = height;
    c.k1 = c.k2 = c.k3 = c.p1 = c.p2 = 0;
    if (split_projection(P, &c) != 0)
        return felds_error_set(err, FELDS_ERR_NUMERIC, "the DLT's projection does not split "
                               "into a camera");
    out->points = n;
    out->dlt_rms_px = rms_of(&c, points, n);
    size_t np = CORE + (size_t)lens_terms(lens);
    if ((size_t)2 * n < np)
        return felds_error_set(err, FELDS_ERR_INVALID, "%d points are too few for %zu "
                               "parameters", n, np);
    struct fit f = {points, n, lens, c};
    gsl_vector *p = gsl_vector_alloc(np);
    gsl_multifit_nlinear_parameters fp = gsl_multifit_nlinear_default_parameters();
    gsl_multifit_nlinear_workspace *w =
        p ? gsl_multifit_nlinear_alloc(gsl_multifit_nlinear_trust, &fp, (size_t)2 * n, np) : NULL;
    if (!w) {
        gsl_vector_free(p);
        return felds_error_set(err, FELDS_ERR_NOMEM, "out of memory");
    }
    from_camera(&c, lens, p);
    gsl_multifit_nlinear_fdf fdf = {residuals, NULL, NULL, (size_t)2 * n, np, &f, 0, 0, 0};
    int info;
    gsl_multifit_nlinear_init(p, &fdf, w);
    int status = gsl_multifit_nlinear_driver(200, 1e-12, 1e-12, 1e-12, NULL, NULL, &info, w);
    struct felds_camera_spec refined;
    to_camera(w->x, &f, &refined);
    out->iterations = (int)gsl_multifit_nlinear_niter(w);
    gsl_multifit_nlinear_free(w);
    gsl_vector_free(p);
    double rms = rms_of(&refined, points, n);
    if (status != GSL_SUCCESS && status != GSL_EMAXITER)
        return felds_error_set(err, FELDS_ERR_NUMERIC, "the calibration's fit failed (%d)",
                               status);
    if (!(rms <= out->dlt_rms_px)) /* never worse than the linear solution */
        refined = c, rms = out->dlt_rms_px;
    out->rms_px = rms;
    if (!a_camera(&refined, rms))
        return felds_error_set(err, FELDS_ERR_INVALID,
                               "the points do not make a camera (rms %g px, fx %g, fy %g, k1 %g): "
                               "are they where this camera saw them, and not all on one plane?",
                               rms, refined.fx, refined.fy, refined.k1);
    set_position(&refined);
    *cam = refined;
    return FELDS_OK;
}

/* ---- triangulation --------------------------------------------------------------------------- */

/* The linear solution: each camera's undistorted pixel gives two rows of A X = 0. */
static int linear_point(const struct felds_camera_spec *cams, const double (*uv)[2], int n,
                        double X[3])
{
    gsl_matrix *A = gsl_matrix_alloc((size_t)(2 * n < 4 ? 4 : 2 * n), 4);
    gsl_matrix *V = gsl_matrix_alloc(4, 4);
    gsl_vector *S = gsl_vector_alloc(4), *work = gsl_vector_alloc(4);
    int st = A && V && S && work ? 0 : -1;
    if (st == 0) {
        gsl_matrix_set_zero(A);
        for (int i = 0; i < n; i++) {
            double x, y, P[3][4];
            felds_camera_undistort(&cams[i], (uv[i][0] - cams[i].cx) / cams[i].fx,
                                   (uv[i][1] - cams[i].cy) / cams[i].fy, &x, &y);
            struct felds_camera_spec pin = cams[i]; /* x, y are normalised: K = I */
            pin.fx = pin.fy = 1, pin.cx = pin.cy = 0;
            felds_camera_matrix(&pin, P);
            for (int k = 0; k < 4; k++) {
                gsl_matrix_set(A, (size_t)2 * i, (size_t)k, x * P[2][k] - P[0][k]);
                gsl_matrix_set(A, (size_t)2 * i + 1, (size_t)k, y * P[2][k] - P[1][k]);
            }
        }
        st = gsl_linalg_SV_decomp(A, V, S, work) == 0 ? 0 : -1;
    }
    double h = st == 0 ? gsl_matrix_get(V, 3, 3) : 0;
    if (st == 0 && fabs(h) > 0)
        for (int k = 0; k < 3; k++)
            X[k] = gsl_matrix_get(V, (size_t)k, 3) / h;
    else
        st = -1;
    gsl_matrix_free(A), gsl_matrix_free(V);
    gsl_vector_free(S), gsl_vector_free(work);
    return st;
}

/* The pixels' residuals at X and their Jacobian (by central differences, 2n x 3). */
static int point_residuals(const struct felds_camera_spec *cams, const double (*uv)[2], int n,
                           const double X[3], double *r, double (*J)[3])
{
    for (int i = 0; i < n; i++) {
        double p[2];
        if (!(felds_camera_project(&cams[i], X, p) > 0))
            return -1;
        r[2 * i] = p[0] - uv[i][0], r[2 * i + 1] = p[1] - uv[i][1];
        for (int k = 0; J && k < 3; k++) {
            double h = 1e-7, a[3], b[3], pa[2], pb[2];
            memcpy(a, X, sizeof a), memcpy(b, X, sizeof b);
            a[k] += h, b[k] -= h;
            if (!(felds_camera_project(&cams[i], a, pa) > 0) ||
                !(felds_camera_project(&cams[i], b, pb) > 0))
                return -1;
            J[2 * i][k] = (pa[0] - pb[0]) / (2 * h), J[2 * i + 1][k] = (pa[1] - pb[1]) / (2 * h);
        }
    }
    return 0;
}

/* Solves the 3 x 3 system A x = b (Cramer); returns -1 when singular, with A^-1 in inv. */
static int solve3(double A[3][3], const double b[3], double x[3], double inv[3][3])
{
    double det = A[0][0] * (A[1][1] * A[2][2] - A[1][2] * A[2][1]) -
                 A[0][1] * (A[1][0] * A[2][2] - A[1][2] * A[2][0]) +
                 A[0][2] * (A[1][0] * A[2][1] - A[1][1] * A[2][0]);
    if (!(fabs(det) > 0))
        return -1;
    for (int r = 0; r < 3; r++)
        for (int c = 0; c < 3; c++) { /* the cofactors, transposed */
            int r1 = (c + 1) % 3, r2 = (c + 2) % 3, c1 = (r + 1) % 3, c2 = (r + 2) % 3;
            inv[r][c] = (A[r1][c1] * A[r2][c2] - A[r1][c2] * A[r2][c1]) / det;
        }
    for (int r = 0; r < 3; r++)
        x[r] = inv[r][0] * b[0] + inv[r][1] * b[1] + inv[r][2] * b[2];
    return 0;
}

#define MAX_VIEWS 16

int felds_triangulate(const struct felds_camera_spec *cams, const double (*uv)[2], int n,
                      double sigma_px, double X[3], double *error_m, double *rms_px,
                      struct felds_error *err)
{
    if (n < 2 || n > MAX_VIEWS)
        return felds_error_set(err, FELDS_ERR_INVALID, "a point needs 2 to %d cameras", MAX_VIEWS);
    if (linear_point(cams, uv, n, X) != 0)
        return felds_error_set(err, FELDS_ERR_NUMERIC, "the cameras' rays do not meet");
    double r[2 * MAX_VIEWS], J[2 * MAX_VIEWS][3], N[3][3], inv[3][3];
    for (int it = 0; it < 10; it++) { /* Gauss-Newton */
        if (point_residuals(cams, uv, n, X, r, J) != 0)
            return felds_error_set(err, FELDS_ERR_NUMERIC, "the point is behind a camera");
        double g[3] = {0, 0, 0}, dx[3];
        for (int a = 0; a < 3; a++) {
            for (int b = 0; b < 3; b++) {
                N[a][b] = 0;
                for (int i = 0; i < 2 * n; i++)
                    N[a][b] += J[i][a] * J[i][b];
            }
            for (int i = 0; i < 2 * n; i++)
                g[a] -= J[i][a] * r[i];
        }
        if (solve3(N, g, dx, inv) != 0)
            return felds_error_set(err, FELDS_ERR_NUMERIC, "the cameras' rays are parallel");
        for (int k = 0; k < 3; k++)
            X[k] += dx[k];
        if (fabs(dx[0]) + fabs(dx[1]) + fabs(dx[2]) < 1e-12)
            break;
    }
    if (point_residuals(cams, uv, n, X, r, J) != 0)
        return felds_error_set(err, FELDS_ERR_NUMERIC, "the point is behind a camera");
    double s2 = 0;
    for (int i = 0; i < 2 * n; i++)
        s2 += r[i] * r[i];
    *rms_px = sqrt(s2 / (2 * n));
    for (int a = 0; a < 3; a++)
        for (int b = 0; b < 3; b++) {
            N[a][b] = 0;
            for (int i = 0; i < 2 * n; i++)
                N[a][b] += J[i][a] * J[i][b];
        }
    double zero[3] = {0, 0, 0}, ignored[3];
    if (solve3(N, zero, ignored, inv) != 0)
        return felds_error_set(err, FELDS_ERR_NUMERIC, "the cameras' rays are parallel");
    double sigma = fmax(sigma_px, *rms_px);
    *error_m = sigma * sqrt(inv[0][0] + inv[1][1] + inv[2][2]);
    return FELDS_OK;
}

/* ---- paths from detections ------------------------------------------------------------------- */

static int by_time(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

/* A camera's typical frame period: the median step between its detections. */
static double frame_period(const struct felds_detection *d, long n)
{
    if (n < 2)
        return INFINITY;
    double *dt = malloc(sizeof *dt * (size_t)(n - 1));
    if (!dt)
        return INFINITY;
    for (long i = 0; i + 1 < n; i++)
        dt[i] = d[i + 1].t - d[i].t;
    qsort(dt, (size_t)(n - 1), sizeof *dt, by_time);
    double p = dt[(n - 1) / 2];
    free(dt);
    return p;
}

/* Camera c's pixel at t: 2 when a detection is there, 1 interpolated, 0 none. *at is the
 * search's place in the camera's detections, moved on as t grows. */
static int pixel_at(const struct felds_detection *d, long n, double period, double t, long *at,
                    double uv[2])
{
    while (*at + 1 < n && d[*at + 1].t <= t + 1e-6)
        (*at)++;
    if (n == 0)
        return 0;
    const struct felds_detection *a = &d[*at];
    if (fabs(a->t - t) <= 1e-6) {
        uv[0] = a->u, uv[1] = a->v;
        return 2;
    }
    if (*at + 1 >= n || a->t > t)
        return 0;
    const struct felds_detection *b = a + 1;
    if (!(b->t - a->t <= 2.5 * period))
        return 0;
    double f = (t - a->t) / (b->t - a->t);
    uv[0] = a->u + f * (b->u - a->u), uv[1] = a->v + f * (b->v - a->v);
    return 1;
}

/* The probe is a sphere: its silhouette's centre, which the detections find, is not the image
 * of its centre. Off the optical axis a sphere images as an ellipse that lies out from that
 * image, by 1 / (1 - sin^2(alpha) / cos^2(theta)) before the lens (alpha the sphere's angular
 * radius, theta its angle off the axis: a 0.4 % stretch about the principal point for the
 * probe 40 cm from a Photron, which a fit of the flight reads as a 0.7 % stronger pull), and
 * a wide-angle lens pulls it back in. Each view's pixel is moved by its silhouette's offset at
 * the point triangulated first (felds_camera_sphere), and the point triangulated again. */
static void sphere_correct(const struct felds_camera_spec *used, double (*uv)[2], int views,
                           const double X[3], double radius)
{
    for (int v = 0; v < views; v++) {
        struct felds_sphere_image s;
        if (felds_camera_sphere(&used[v], X, radius, &s) == 0)
            uv[v][0] -= s.area_u - s.u, uv[v][1] -= s.area_v - s.v;
    }
}

/* Camera c's detections could be its own: each centre within its image (a partly cut probe's
 * within its radius of it), and, when both are known, the detections' frame rate the
 * camera's. A Photron's camera paired with a GoPro's detections fails both. */
static int detections_of(const struct felds_camera_spec *cam, const struct felds_detection *d,
                         long n, int c, struct felds_error *err)
{
    for (long i = 0; i < n; i++) {
        double r = d[i].radius > 0 ? d[i].radius : 0;
        if (!(d[i].u >= -0.5 - r && d[i].u <= cam->width - 0.5 + r && d[i].v >= -0.5 - r &&
              d[i].v <= cam->height - 0.5 + r))
            return felds_error_set(err, FELDS_ERR_INVALID,
                                   "camera %d's detection at %g s, (%g, %g) px, lies outside its "
                                   "%d x %d image: are the detections this camera's?",
                                   c + 1, d[i].t, d[i].u, d[i].v, cam->width, cam->height);
    }
    long frames = n > 1 ? d[n - 1].frame - d[0].frame : 0;
    double fps = frames > 0 ? frames / (d[n - 1].t - d[0].t) : 0;
    if (cam->fps > 0 && fps > 0 && fabs(fps / cam->fps - 1) > 0.02)
        return felds_error_set(err, FELDS_ERR_INVALID,
                               "camera %d films at %g fps, its detections at %g fps: are they "
                               "this camera's?",
                               c + 1, cam->fps, fps);
    return FELDS_OK;
}

int felds_triangulate_tracks(const struct felds_camera_spec *cams,
                             const struct felds_detection *const *detections,
                             const long *counts, int ncams, double sigma_px,
                             double sphere_radius, struct felds_track_point **out, long *n,
                             struct felds_error *err)
{
    *out = NULL, *n = 0;
    if (ncams < 2 || ncams > MAX_VIEWS)
        return felds_error_set(err, FELDS_ERR_INVALID, "a path needs 2 to %d cameras", MAX_VIEWS);
    long total = 0;
    double period[MAX_VIEWS];
    for (int c = 0; c < ncams; c++) {
        int st = detections_of(&cams[c], detections[c], counts[c], c, err);
        if (st != FELDS_OK)
            return st;
        total += counts[c], period[c] = frame_period(detections[c], counts[c]);
    }
    double *times = malloc(sizeof *times * (size_t)(total ? total : 1));
    struct felds_track_point *pts = malloc(sizeof *pts * (size_t)(total ? total : 1));
    if (!times || !pts) {
        free(times), free(pts);
        return felds_error_set(err, FELDS_ERR_NOMEM, "out of memory");
    }
    long m = 0, k = 0, at[MAX_VIEWS] = {0};
    for (int c = 0; c < ncams; c++)
        for (long i = 0; i < counts[c]; i++)
            times[m++] = detections[c][i].t;
    qsort(times, (size_t)m, sizeof *times, by_time);
    int st = FELDS_OK;
    for (long i = 0; i < m && st == FELDS_OK; i++) {
        if (i > 0 && times[i] - times[i - 1] <= 1e-6)
            continue; /* one point a moment */
        double uv[MAX_VIEWS][2], uv_all[MAX_VIEWS][2];
        struct felds_camera_spec used[MAX_VIEWS];
        int kind[MAX_VIEWS], exact = 0, views = 0;
        for (int c = 0; c < ncams; c++) {
            kind[c] = pixel_at(detections[c], counts[c], period[c], times[i], &at[c], uv_all[c]);
            exact += kind[c] == 2;
        }
        unsigned mask = 0;
        for (int c = 0; c < ncams; c++)
            if (kind[c] == 2 || (exact < 2 && kind[c] == 1)) {
                used[views] = cams[c];
                uv[views][0] = uv_all[c][0], uv[views][1] = uv_all[c][1];
                views++, mask |= 1u << c;
            }
        if (views < 2)
            continue;
        struct felds_track_point *p = &pts[k];
        struct felds_error e;
        if (felds_triangulate(used, (const double(*)[2])uv, views, sigma_px, p->X, &p->error_m,
                              &p->rms_px, &e) != FELDS_OK)
            continue; /* rays that do not meet: no point */
        if (sphere_radius > 0) {
            sphere_correct(used, uv, views, p->X, sphere_radius);
            if (felds_triangulate(used, (const double(*)[2])uv, views, sigma_px, p->X,
                                  &p->error_m, &p->rms_px, &e) != FELDS_OK)
                continue;
        }
        p->t = times[i], p->cameras = mask;
        k++;
    }
    free(times);
    *out = pts, *n = k;
    return st;
}
