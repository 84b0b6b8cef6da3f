/* Fields against independent references: GSL's elliptic integrals and the textbook K/E
 * forms, Magpylib's documented values, closed-form axial fields, Maxwell's equations by
 * finite differences, dipole far fields, the coaxial-loop force from the mutual inductance,
 * and sums of loops for sheets and coils. */
#include "felds_test.h"

#include "felds/constants.h"
#include "felds/elliptic.h"
#include "felds/field.h"
#include "felds/quadrature.h"
#include "felds/surrogate.h"

#include <gsl/gsl_deriv.h>
#include <gsl/gsl_integration.h>
#include <gsl/gsl_sf_ellint.h>
#ifdef _OPENMP
#include <omp.h>
#endif

static const double mu0 = FELDS_MU0;

static void test_cel_against_gsl(void **state)
{
    (void)state;
    const double ks[] = {0.0, 0.1, 0.5, 0.9, 0.999, 0.999999};
    for (size_t i = 0; i < sizeof ks / sizeof ks[0]; i++) {
        double k = ks[i], kc = sqrt(1 - k * k);
        assert_rel(felds_cel(kc, 1, 1, 1), gsl_sf_ellint_Kcomp(k, GSL_PREC_DOUBLE), 1e-14);
        assert_rel(felds_cel(kc, 1, 1, kc * kc), gsl_sf_ellint_Ecomp(k, GSL_PREC_DOUBLE), 1e-14);
        /* GSL's Pi(k, n) integrates 1/((1 + n sin^2) ...): p = 1 + n, also p < 1 */
        const double ns[] = {-0.7, -0.2, 0.3, 2.0};
        for (int j = 0; j < 4; j++)
            assert_rel(felds_cel(kc, 1 + ns[j], 1, 1),
                       gsl_sf_ellint_Pcomp(k, ns[j], GSL_PREC_DOUBLE), 1e-13);
    }
    assert_true(isnan(felds_cel(0, 1, 1, 1)));
    /* the continued form is the same integral */
    double kc = 0.37, c0 = 0.8, s0 = -0.3;
    assert_rel(felds_cel_continued(kc, c0 + s0, 2 * (s0 + kc * c0)), felds_cel(kc, 1, c0, s0),
               1e-15);
}

static void test_gauss_legendre(void **state)
{
    (void)state;
    double x[64], w[64];
    for (int n = 1; n <= 64; n *= 2) {
        felds_gauss_legendre(n, x, w);
        /* exact for polynomials up to degree 2n - 1: integrate x^k on [-1, 1] */
        for (int k = 0; k <= 2 * n - 1; k += 1) {
            double sum = 0;
            for (int i = 0; i < n; i++)
                sum += w[i] * pow(x[i], k);
            assert_abs(sum, k % 2 ? 0.0 : 2.0 / (k + 1), 1e-14);
        }
    }
}

/* The textbook loop field in K and E (GSL), accurate away from the axis. */
static void loop_ke(double a, double i, double r, double z, double *br, double *bz)
{
    double dp = (a + r) * (a + r) + z * z, dm = (a - r) * (a - r) + z * z, k = sqrt(4 * a * r / dp);
    double kk = gsl_sf_ellint_Kcomp(k, GSL_PREC_DOUBLE),
           e = gsl_sf_ellint_Ecomp(k, GSL_PREC_DOUBLE);
    *bz = mu0 * i / (2 * FELDS_PI * sqrt(dp)) * (kk + (a * a - r * r - z * z) / dm * e);
    *br = mu0 * i / (2 * FELDS_PI) * z / (r * sqrt(dp)) * (-kk + (a * a + r * r + z * z) / dm * e);
}

static void test_loop_field(void **state)
{
    (void)state;
    const double pts[][2] = {{0.5, 0.3}, {1.5, -0.7}, {0.99, 0.01}, {3, 4}, {0.2, -2}, {20, 0.1}};
    for (size_t i = 0; i < sizeof pts / sizeof pts[0]; i++) {
        double br, bz, br2, bz2;
        felds_loop_field_cyl(1.0, 2.0, pts[i][0], pts[i][1], &br, &bz);
        loop_ke(1.0, 2.0, pts[i][0], pts[i][1], &br2, &bz2);
        assert_rel(br, br2, 1e-13);
        assert_rel(bz, bz2, 1e-13);
    }
    /* on the axis: mu0 I a^2 / (2 (a^2 + z^2)^(3/2)) */
    double br, bz;
    felds_loop_field_cyl(0.03, 1.5, 0.0, 0.04, &br, &bz);
    assert_rel(bz, mu0 * 1.5 * 9e-4 / (2 * pow(9e-4 + 16e-4, 1.5)), 1e-15);
    assert_abs(br, 0.0, 0.0);
    /* near the axis B_rho = -(rho/2) dB_z/dz = (3/4) mu0 I a^2 z rho / (a^2+z^2)^(5/2), where
     * the K/E form has lost all its digits */
    for (double rho = 1e-3; rho >= 1e-12; rho /= 100) {
        felds_loop_field_cyl(1.0, 1.0, rho, 0.5, &br, &bz);
        assert_rel(br, 0.75 * mu0 * 0.5 * rho / pow(1.25, 2.5), rho < 1e-5 ? 1e-13 : 1e-5);
    }
    /* Magpylib's documented values (current_circle_Hfield docstring): loops of radius 1 and
     * 2 with currents 1 and 3 at (r, z) = (1, 1) and (1, 2): H = (0.091, 0.077), (0.094, 0.226) */
    felds_loop_field_cyl(1, 1, 1, 1, &br, &bz);
    assert_abs(br / mu0, 0.091, 5e-4);
    assert_abs(bz / mu0, 0.077, 5e-4);
    felds_loop_field_cyl(2, 3, 1, 2, &br, &bz);
    assert_abs(br / mu0, 0.094, 5e-4);
    assert_abs(bz / mu0, 0.226, 5e-4);
    /* the batched form gives the same, including a point on the wire and a short block */
    double rs[7] = {0.5, 1.5, 0.99, 3, 0.2, 1e-9, 1.0}, zs[7] = {0.3, -0.7, 0.01, 4, -2, 0.5, 0};
    double bbr[7], bbz[7];
    felds_loop_field_cyl_batch(1.0, 2.0, 7, rs, zs, bbr, bbz);
    for (int i = 0; i < 7; i++) {
        felds_loop_field_cyl(1.0, 2.0, rs[i], zs[i], &br, &bz);
        assert_abs(bbr[i], br, 1e-14 * (fabs(br) + fabs(bz)));
        assert_abs(bbz[i], bz, 1e-14 * (fabs(br) + fabs(bz)));
    }
    /* on the wire: defined as 0 */
    felds_loop_field_cyl(1, 1, 1, 0, &br, &bz);
    assert_abs(br, 0, 0);
    assert_abs(bz, 0, 0);
}

/* B = curl A for the loop's vector potential, by central differences. */
static void test_loop_vector_potential(void **state)
{
    (void)state;
    const double a = 0.03, cur = 2.0, r = 0.02, z = 0.015, h = 1e-6;
    double br, bz;
    felds_loop_field_cyl(a, cur, r, z, &br, &bz);
    double dadz = (felds_loop_vector_potential(a, cur, r, z + h) -
                   felds_loop_vector_potential(a, cur, r, z - h)) /
                  (2 * h);
    double drad = ((r + h) * felds_loop_vector_potential(a, cur, r + h, z) -
                   (r - h) * felds_loop_vector_potential(a, cur, r - h, z)) /
                  (2 * h);
    assert_rel(-dadz, br, 1e-7);
    assert_rel(drad / r, bz, 1e-7);
}

/* div B = 0 and curl B = 0 off the currents, 4th-order central differences. */
static void maxwell_check(const struct felds_source *s, const double p[3])
{
    double j[3][3], b0[3], h = 1e-5;
    felds_field(s, 1, p, b0);
    for (int c = 0; c < 3; c++) {
        double q[3], bm2[3], bm1[3], bp1[3], bp2[3];
        static const double st[4] = {-2, -1, 1, 2};
        double *bs[4] = {bm2, bm1, bp1, bp2};
        for (int k = 0; k < 4; k++) {
            for (int d = 0; d < 3; d++)
                q[d] = p[d];
            q[c] += st[k] * h;
            felds_field(s, 1, q, bs[k]);
        }
        for (int i = 0; i < 3; i++)
            j[i][c] = (bm2[i] - 8 * bm1[i] + 8 * bp1[i] - bp2[i]) / (12 * h);
    }
    double scale =
        sqrt(b0[0] * b0[0] + b0[1] * b0[1] + b0[2] * b0[2]) / felds_source_distance(s, 1, p);
    assert_abs(j[0][0] + j[1][1] + j[2][2], 0, 1e-8 * scale);
    assert_abs(j[2][1] - j[1][2], 0, 1e-8 * scale);
    assert_abs(j[0][2] - j[2][0], 0, 1e-8 * scale);
    assert_abs(j[1][0] - j[0][1], 0, 1e-8 * scale);
}

static void test_maxwell_equations(void **state)
{
    (void)state;
    struct felds_source loop, coil;
    felds_source_loop(&loop, 0.03, 1.0);
    felds_source_coil(&coil, 0.02, 0.035, 0.0264, 1100, 1.06);
    const double pts[][3] = {{0.01, 0.005, 0.02},
                             {0.05, -0.02, -0.01},
                             {0.002, 0.001, 0.3},
                             {0.025, 0.0, 0.02},
                             {0.01, 0.0, 0.0}};
    for (size_t i = 0; i < sizeof pts / sizeof pts[0]; i++) {
        maxwell_check(&loop, pts[i]);
        maxwell_check(&coil, pts[i]);
    }
}

static void test_far_field_dipole(void **state)
{
    (void)state;
    struct felds_source coil;
    felds_source_coil(&coil, 0.02, 0.035, 0.0264, 1100, 1.06);
    double m = 1100 * 1.06 * FELDS_PI * (0.02 * 0.02 + 0.02 * 0.035 + 0.035 * 0.035) / 3;
    double p[3] = {30.0, 10.0, 20.0}, b[3], r = sqrt(1400.0);
    felds_field(&coil, 1, p, b);
    double mr = m * p[2] / r; /* m along z */
    for (int k = 0; k < 3; k++) {
        double dip = mu0 / (4 * FELDS_PI) * (3 * mr * p[k] / r - (k == 2 ? m : 0)) / (r * r * r);
        assert_rel(b[k], dip, 1e-5); /* the octupole adds ~(R/r)^2 = 3e-6 */
    }
}

/* A sheet against a fine sum of loops (Gauss–Legendre over z, an independent path). */
static void test_sheet_against_loops(void **state)
{
    (void)state;
    const double a = 0.03, h = 0.02, k = 1000,
                 pts[][2] = {{0.045, 0.031}, {0.01, 0.0}, {0.029, 0.019}, {0.2, 0.1}};
    gsl_integration_glfixed_table *t = gsl_integration_glfixed_table_alloc(512);
    for (size_t i = 0; i < sizeof pts / sizeof pts[0]; i++) {
        double br, bz, sr = 0, sz = 0;
        for (size_t n = 0; n < 512; n++) {
            double zl, wl, b1, b2;
            gsl_integration_glfixed_point(-h, h, n, &zl, &wl, t);
            felds_loop_field_cyl(a, k * wl, pts[i][0], pts[i][1] - zl, &b1, &b2);
            sr += b1, sz += b2;
        }
        felds_sheet_field_cyl(a, h, k, pts[i][0], pts[i][1], &br, &bz);
        assert_abs(br, sr, 1e-9 * (fabs(sr) + fabs(sz)));
        assert_rel(bz, sz, 1e-9);
    }
    gsl_integration_glfixed_table_free(t);
}

/* A thick coil against a 2-D Gauss–Legendre sum of loops, on and off the axis; inside the
 * winding against sheets summed by the midpoint rule on each side of the point. */
static void test_coil_against_loops(void **state)
{
    (void)state;
    const double a = 0.02, b = 0.035, len = 0.0264, n = 1100, cur = 1.06;
    const double pts[][2] = {{0.0, 0.05}, {0.01, 0.02}, {0.05, 0.0}, {0.03, 0.03}, {0.0, -0.2}};
    gsl_integration_glfixed_table *t = gsl_integration_glfixed_table_alloc(64);
    double j = n * cur / ((b - a) * len);
    for (size_t i = 0; i < sizeof pts / sizeof pts[0]; i++) {
        double sr = 0, sz = 0, br, bz;
        for (size_t u = 0; u < 64; u++)
            for (size_t v = 0; v < 64; v++) {
                double r, wr, zl, wz, b1, b2;
                gsl_integration_glfixed_point(a, b, u, &r, &wr, t);
                gsl_integration_glfixed_point(-len / 2, len / 2, v, &zl, &wz, t);
                felds_loop_field_cyl(r, j * wr * wz, pts[i][0], pts[i][1] - zl, &b1, &b2);
                sr += b1, sz += b2;
            }
        felds_coil_field_cyl(a, b, len, n, cur, pts[i][0], pts[i][1], &br, &bz);
        assert_rel(bz, sz, 1e-9);
        assert_abs(br, sr, 1e-9 * fabs(sz) + 1e-300);
        if (pts[i][0] == 0.0)
            assert_rel(bz, felds_thick_coil_axial_field(a, b, len, n, cur, pts[i][1]), 1e-12);
    }
    gsl_integration_glfixed_table_free(t);
}

static void test_polyline(void **state)
{
    (void)state;
    /* a 2000-gon of radius a against the loop: error ~ (pi/N)^2 */
    enum { N = 2000 };
    static double v[N + 1][3];
    for (int i = 0; i <= N; i++)
        v[i][0] = 0.03 * cos(2 * FELDS_PI * i / N), v[i][1] = 0.03 * sin(2 * FELDS_PI * i / N),
        v[i][2] = 0;
    double p[3] = {0.01, 0.0, 0.02}, b[3], br, bz;
    felds_polyline_field((const double(*)[3])v, N + 1, 2.0, p, b);
    felds_loop_field_cyl(0.03, 2.0, 0.01, 0.02, &br, &bz);
    assert_rel(b[0], br, 1e-5);
    assert_rel(b[2], bz, 1e-5);
    assert_abs(b[1], 0, 1e-12 * fabs(bz));
    /* a long straight wire: mu0 I / (2 pi d) */
    const double wire[2][3] = {{0, 0, -1e4}, {0, 0, 1e4}}, q[3] = {0.1, 0, 0};
    felds_polyline_field(wire, 2, 3.0, q, b);
    assert_rel(b[1], mu0 * 3.0 / (2 * FELDS_PI * 0.1), 1e-9);
    /* on the wire: nothing from it */
    const double on[3] = {0, 0, 5};
    felds_polyline_field(wire, 2, 3.0, on, b);
    assert_abs(b[0] + b[1] + b[2], 0, 0);
}

/* A coil turned to lie along x gives the field turned with it; sources superpose. */
static void test_placement_and_superposition(void **state)
{
    (void)state;
    struct felds_source z, x[2];
    felds_source_coil(&z, 0.02, 0.035, 0.0264, 1100, 1.0);
    felds_source_coil(&x[0], 0.02, 0.035, 0.0264, 1100, 1.0);
    const double c[3] = {0.1, 0.2, 0.3}, ax[3] = {2, 0, 0};
    assert_int_equal(felds_source_place(&x[0], c, ax), FELDS_OK);
    double pz[3] = {0.01, 0.02, 0.04}, px[3] = {c[0] + 0.04, c[1] + 0.01, c[2] + 0.02};
    double bz[3], bx[3];
    felds_field(&z, 1, pz, bz);
    felds_field(x, 1, px, bx);
    /* local (x, y, z) -> global: axis z -> x, x -> y, y -> z (a right-handed cycle) */
    assert_rel(bx[0], bz[2], 1e-13);
    assert_rel(bx[1], bz[0], 1e-13);
    assert_rel(bx[2], bz[1], 1e-13);
    x[1] = x[0];
    double b2[3];
    felds_field(x, 2, px, b2);
    assert_rel(b2[0], 2 * bx[0], 1e-15);
    const double zero[3] = {0, 0, 0};
    assert_int_equal(felds_source_place(&x[0], c, zero), FELDS_ERR_INVALID);
    double o[3], a[3];
    assert_true(felds_sources_coaxial(&z, 1, o, a));
    x[1].centre[1] += 0.01;
    assert_false(felds_sources_coaxial(x, 2, o, a));
}

/* Taylor coefficients against derivatives of the closed-form axial field, and the series
 * summed at a distance against the field itself. */
static double axial_for_gsl(double z, void *p)
{
    (void)p;
    return felds_thick_coil_axial_field(0.02, 0.035, 0.0264, 1100, 1.06, z);
}

static void test_axial_taylor(void **state)
{
    (void)state;
    struct felds_source coil, loops[2];
    felds_source_coil(&coil, 0.02, 0.035, 0.0264, 1100, 1.06);
    double p[3] = {0, 0, 0.05}, t[41];
    assert_int_equal(felds_axial_taylor(&coil, 1, p, 40, t), FELDS_OK);
    assert_rel(t[0], axial_for_gsl(0.05, NULL), 1e-13);
    gsl_function f = {axial_for_gsl, NULL};
    double d1, e1;
    gsl_deriv_central(&f, 0.05, 1e-4, &d1, &e1);
    assert_rel(t[1], d1, 1e-7);
    for (double s = -0.02; s <= 0.02; s += 0.01) { /* radius of convergence ~ 0.054 */
        double sum = 0, pw = 1;
        for (int k = 0; k <= 40; k++, pw *= s)
            sum += t[k] * pw;
        assert_rel(sum, axial_for_gsl(0.05 + s, NULL), 1e-9);
    }
    /* two coaxial loops, one facing the other way: B_axis is the difference */
    felds_source_loop(&loops[0], 0.03, 1.0);
    felds_source_loop(&loops[1], 0.02, 1.0);
    const double c1[3] = {0, 0, -0.01}, down[3] = {0, 0, -1};
    felds_source_place(&loops[1], c1, down);
    double tl[8], b[3], q[3] = {0, 0, 0.045};
    assert_int_equal(felds_axial_taylor(loops, 2, p, 7, tl), FELDS_OK);
    double sum = 0, pw = 1;
    for (int k = 0; k <= 7; k++, pw *= -0.005)
        sum += tl[k] * pw;
    felds_field(loops, 2, q, b);
    assert_rel(sum, b[2], 1e-6);
    double off[3] = {0.01, 0, 0.05};
    assert_int_equal(felds_axial_taylor(&coil, 1, off, 5, t), FELDS_ERR_INVALID);
}

/* The force between coaxial loops: F = I1 I2 dM/dz with Maxwell's mutual inductance
 * M = mu0 sqrt(a b) [(2/k - k) K - (2/k) E], differentiated numerically; against the force
 * of loop 1's field on loop 2's current, F_z = -2 pi b I2 B_rho. */
static double mutual(double z, void *p)
{
    const double *ab = p, a = ab[0], b = ab[1];
    double k = sqrt(4 * a * b / ((a + b) * (a + b) + z * z));
    return mu0 * sqrt(a * b) *
           ((2 / k - k) * gsl_sf_ellint_Kcomp(k, GSL_PREC_DOUBLE) -
            2 / k * gsl_sf_ellint_Ecomp(k, GSL_PREC_DOUBLE));
}

static void test_coaxial_loop_force(void **state)
{
    (void)state;
    double ab[2] = {0.03, 0.02}, i1 = 2.0, i2 = 3.0, z = 0.015;
    gsl_function f = {mutual, ab};
    double dm, e;
    gsl_deriv_central(&f, z, 1e-5, &dm, &e);
    double br, bz;
    felds_loop_field_cyl(ab[0], i1, ab[1], z, &br, &bz);
    assert_rel(-2 * FELDS_PI * ab[1] * i2 * br, i1 * i2 * dm, 1e-7);
}

/* The Chebyshev stand-in agrees with the exact coil field over its region, answers nothing
 * outside it, and changes felds_field only at the rounding level. */
static void test_surrogate(void **state)
{
    (void)state;
    struct felds_source coil;
    felds_source_coil(&coil, 0.02, 0.035, 0.0264, 1100, 1.06);
    struct felds_surrogate *sur;
    assert_int_equal(felds_surrogate_build(&coil, 0.08, 0.02, 0.15, 1e-12, &sur, NULL), FELDS_OK);
    int patches, exact;
    felds_surrogate_stats(sur, &patches, &exact);
    assert_true(patches > 0);
    unsigned seed = 12345;
    double worst = 0;
    for (int i = 0; i < 2000; i++) {
        seed = seed * 1664525u + 1013904223u;
        double rho = 0.08 * (seed >> 8) / 16777216.0;
        seed = seed * 1664525u + 1013904223u;
        double z = 0.02 + 0.13 * (seed >> 8) / 16777216.0, br, bz, er, ez;
        assert_true(felds_surrogate_eval(sur, rho, z, &br, &bz));
        felds_coil_field_cyl(0.02, 0.035, 0.0264, 1100, 1.06, rho, z, &er, &ez);
        worst = fmax(worst, hypot(br - er, bz - ez) / hypot(er, ez));
    }
    assert_true(worst < 1e-10);
    double br, bz;
    assert_false(felds_surrogate_eval(sur, 0.01, 0.0, &br, &bz)); /* below the region */
    assert_false(felds_surrogate_eval(sur, 0.09, 0.05, &br, &bz));
    struct felds_source fast = coil;
    fast.surrogate = sur;
    double p[3] = {0.01, 0.02, 0.06}, b1[3], b2[3];
    felds_field(&coil, 1, p, b1);
    felds_field(&fast, 1, p, b2);
    for (int k = 0; k < 3; k++)
        assert_abs(b2[k], b1[k], 1e-11 * fabs(b1[2]));
#ifdef _OPENMP
    /* the roots' trees are built on every thread and joined in order: one thread makes the
     * same stand-in, bit for bit */
    struct felds_surrogate *one;
    int threads = omp_get_max_threads();
    omp_set_num_threads(1);
    assert_int_equal(felds_surrogate_build(&coil, 0.08, 0.02, 0.15, 1e-12, &one, NULL), FELDS_OK);
    omp_set_num_threads(threads);
    int patches1, exact1;
    felds_surrogate_stats(one, &patches1, &exact1);
    assert_int_equal(patches1, patches);
    for (int i = 0; i < 500; i++) {
        double rho = 0.08 * (i + 0.5) / 500, z = 0.02 + 0.13 * ((i * 37) % 500 + 0.5) / 500;
        double b[2], b1[2];
        assert_true(felds_surrogate_eval(sur, rho, z, &b[0], &b[1]));
        assert_true(felds_surrogate_eval(one, rho, z, &b1[0], &b1[1]));
        assert_memory_equal(b, b1, sizeof b);
    }
    felds_surrogate_free(one);
#endif
    felds_surrogate_free(sur);
    struct felds_source line;
    const double v[2][3] = {{0, 0, 0}, {1, 0, 0}};
    felds_source_polyline(&line, v, 2, 1.0);
    assert_int_equal(felds_surrogate_build(&line, 1, 0, 1, 1e-12, &sur, NULL), FELDS_ERR_INVALID);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_cel_against_gsl),
        cmocka_unit_test(test_gauss_legendre),
        cmocka_unit_test(test_loop_field),
        cmocka_unit_test(test_loop_vector_potential),
        cmocka_unit_test(test_maxwell_equations),
        cmocka_unit_test(test_far_field_dipole),
        cmocka_unit_test(test_sheet_against_loops),
        cmocka_unit_test(test_coil_against_loops),
        cmocka_unit_test(test_polyline),
        cmocka_unit_test(test_placement_and_superposition),
        cmocka_unit_test(test_axial_taylor),
        cmocka_unit_test(test_coaxial_loop_force),
        cmocka_unit_test(test_surrogate),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
