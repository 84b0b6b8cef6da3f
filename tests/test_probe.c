/* Forces on iron spheres and dipoles: the response K_l against the boundary-value problem
 * solved numerically, the two expansion paths against each other, the dipole limit, the
 * dipole-dipole force, symmetry, validity and saturation. */
#include "felds_test.h"

#include "felds/constants.h"
#include "felds/probe.h"

#include <gsl/gsl_linalg.h>
#include <string.h>

static const double mu0 = FELDS_MU0;

/* Degree l, sphere (R, inner radius Ri, mu): unknowns A (cavity), B, C (shell), D (outside)
 * for an applied potential r^l P_l; continuity of the potential and of mu dPhi/dr at Ri, R.
 * Returns K_l = -D / R^(2l+1). */
static double response_by_boundary_values(int l, double r, double ri, double mu)
{
    double m[16], rhs[4] = {0, 0, pow(r, l), l * pow(r, l - 1)};
    double a = pow(ri, l), ad = l * pow(ri, l - 1), c = pow(ri, -l - 1),
           cd = -(l + 1) * pow(ri, -l - 2);
    double b = pow(r, l), bd = l * pow(r, l - 1), e = pow(r, -l - 1),
           ed = -(l + 1) * pow(r, -l - 2);
    double rows[4][4] = {
        {a, -a, -c, 0},              /* Phi at Ri: A Ri^l = B Ri^l + C Ri^-(l+1) */
        {ad, -mu * ad, -mu * cd, 0}, /* mu dPhi/dr at Ri */
        {0, b, e, -e},               /* Phi at R: shell = r^l + D r^-(l+1) */
        {0, mu * bd, mu * ed, -ed},  /* mu dPhi/dr at R */
    };
    memcpy(m, rows, sizeof m);
    gsl_matrix_view mv = gsl_matrix_view_array(m, 4, 4);
    gsl_vector_view bv = gsl_vector_view_array(rhs, 4);
    gsl_vector *x = gsl_vector_alloc(4);
    gsl_permutation *p = gsl_permutation_alloc(4);
    int s;
    gsl_linalg_LU_decomp(&mv.matrix, p, &s);
    gsl_linalg_LU_solve(&mv.matrix, p, &bv.vector, x);
    double d = gsl_vector_get(x, 3);
    gsl_vector_free(x);
    gsl_permutation_free(p);
    return -d / pow(r, 2 * l + 1);
}

static void test_response(void **state)
{
    (void)state;
    const double mus[] = {1.0, 2.0, 100.0, 1000.0, 1e5};
    for (size_t i = 0; i < sizeof mus / sizeof mus[0]; i++)
        for (int l = 1; l <= 6; l++) {
            struct felds_sphere solid = {0.025, 0, mus[i], 0}, hollow = {0.025, 0.003, mus[i], 0};
            assert_rel(felds_sphere_response(&solid, l), l * (mus[i] - 1) / (l * mus[i] + l + 1),
                       1e-15);
            double bvp = response_by_boundary_values(l, 0.025, 0.022, mus[i]);
            assert_abs(felds_sphere_response(&hollow, l), bvp, 1e-12 * (1 + fabs(bvp)));
        }
    /* a solid sphere's uniform interior field 3 mu H0/(mu + 2), times mu0 */
    struct felds_sphere s = {0.02, 0, 500, 0};
    assert_rel(felds_sphere_iron_field(&s, 1000.0), mu0 * 500 * 3 * 1000.0 / 502, 1e-14);
}

static void felds_coil(struct felds_source *s)
{
    felds_source_coil(s, 0.02, 0.035, 0.0264, 1100, 1.0626);
}

/* The same sources, but not recognised as coaxial: a tilted loop without current. */
static void general_path(const struct felds_source *coil, struct felds_source two[2])
{
    two[0] = *coil;
    felds_source_loop(&two[1], 0.01, 0.0);
    const double c[3] = {5, 0, 0}, ax[3] = {1, 0, 0};
    felds_source_place(&two[1], c, ax);
}

static void test_axis_series_against_projection(void **state)
{
    (void)state;
    struct felds_source coil, two[2];
    felds_coil(&coil);
    general_path(&coil, two);
    const struct felds_sphere spheres[] = {
        {0.025, 0, 1000, 0}, {0.025, 0.003, 1000, 0}, {0.01, 0, 50, 0}};
    const double zs[] = {0.045, 0.06, 0.1, 0.25};
    for (int k = 0; k < 3; k++)
        for (int i = 0; i < 4; i++) {
            double c[3] = {0, 0, zs[i]};
            struct felds_force_result a, b;
            assert_int_equal(
                felds_sphere_force(&coil, 1, &spheres[k], c, FELDS_FORCE_MULTIPOLE, 0, &a, NULL),
                FELDS_OK);
            assert_int_equal(
                felds_sphere_force(two, 2, &spheres[k], c, FELDS_FORCE_MULTIPOLE, 0, &b, NULL),
                FELDS_OK);
            assert_true(a.on_axis);
            assert_false(b.on_axis);
            assert_true(a.force[2] < 0); /* attraction towards the coil */
            assert_rel(b.force[2], a.force[2], 1e-10);
            assert_abs(b.force[0], 0, 1e-10 * fabs(a.force[2]));
        }
}

/* Off the axis: the mirrored half-ring path against the full sphere, and F rotates with the
 * point. */
static void test_off_axis(void **state)
{
    (void)state;
    struct felds_source coil, two[2];
    felds_coil(&coil);
    general_path(&coil, two);
    struct felds_sphere s = {0.025, 0.003, 1000, 0};
    double c[3] = {0.02, 0, 0.05}, r[3] = {0, 0.02, 0.05};
    struct felds_force_result a, b, rot;
    assert_int_equal(felds_sphere_force(&coil, 1, &s, c, FELDS_FORCE_MULTIPOLE, 0, &a, NULL), 0);
    assert_int_equal(felds_sphere_force(two, 2, &s, c, FELDS_FORCE_MULTIPOLE, 0, &b, NULL), 0);
    assert_int_equal(felds_sphere_force(&coil, 1, &s, r, FELDS_FORCE_MULTIPOLE, 0, &rot, NULL), 0);
    for (int k = 0; k < 3; k++)
        assert_abs(b.force[k], a.force[k], 1e-10 * fabs(a.force[2]));
    assert_abs(a.force[1], 0, 1e-14);
    assert_true(a.force[0] < 0); /* pulled in towards the axis at this height */
    assert_rel(rot.force[1], a.force[0], 1e-12);
    assert_rel(rot.force[2], a.force[2], 1e-12);
}

/* The l = 1 term is the point-dipole force 4 pi mu0 K_1 R^3 H H' on the axis; the dipole
 * model (finite-difference gradient) must give it, and the full series tends to it far away. */
static void test_dipole_limit(void **state)
{
    (void)state;
    struct felds_source coil;
    felds_coil(&coil);
    struct felds_sphere s = {0.025, 0, 1000, 0};
    const double zs[] = {0.05, 0.1, 0.4, 1.0};
    double previous = 0;
    for (int i = 0; i < 4; i++) {
        double c[3] = {0, 0, zs[i]}, t[2];
        felds_axial_taylor(&coil, 1, c, 1, t);
        double k1r3 = felds_sphere_response(&s, 1) * pow(s.radius, 3);
        double expected = 4 * FELDS_PI * mu0 * k1r3 * (t[0] / mu0) * (t[1] / mu0);
        struct felds_force_result dip, mp;
        felds_sphere_force(&coil, 1, &s, c, FELDS_FORCE_DIPOLE, 0, &dip, NULL);
        felds_sphere_force(&coil, 1, &s, c, FELDS_FORCE_MULTIPOLE, 0, &mp, NULL);
        assert_rel(dip.force[2], expected, 1e-8);
        double ratio = dip.force[2] / mp.force[2];
        assert_true(ratio > previous && ratio < 1.0);
        previous = ratio;
        if (i == 3)
            assert_rel(ratio, 1.0, 2e-3);
    }
    /* the thesis-era model is about 0.6 of the true force for a 25 mm sphere 45 mm from the
     * coil's centre */
    double c[3] = {0, 0, 0.045};
    struct felds_force_result dip, mp;
    felds_sphere_force(&coil, 1, &s, c, FELDS_FORCE_DIPOLE, 0, &dip, NULL);
    felds_sphere_force(&coil, 1, &s, c, FELDS_FORCE_MULTIPOLE, 0, &mp, NULL);
    assert_true(dip.force[2] / mp.force[2] > 0.55 && dip.force[2] / mp.force[2] < 0.7);
}

static void test_validity_and_saturation(void **state)
{
    (void)state;
    struct felds_source coil;
    felds_coil(&coil);
    struct felds_sphere s = {0.025, 0, 1000, 2.0};
    struct felds_force_result r;
    struct felds_error err;
    felds_error_clear(&err);
    double touching[3] = {0.0275, 0, 0.0132 + 0.02}; /* 20 mm above the winding's top */
    assert_int_equal(felds_sphere_force(&coil, 1, &s, touching, FELDS_FORCE_MULTIPOLE, 0, &r, &err),
                     FELDS_ERR_RANGE);
    assert_non_null(strstr(err.message, "does not converge"));
    /* saturated: the moment is capped, so the force grows like I, not I^2 */
    double c[3] = {0, 0, 0.05};
    struct felds_force_result weak, sat1, sat2;
    felds_sphere_force(&coil, 1, &s, c, FELDS_FORCE_MULTIPOLE, 0, &weak, NULL);
    assert_false(weak.saturated);
    coil.current = 1e4;
    felds_sphere_force(&coil, 1, &s, c, FELDS_FORCE_MULTIPOLE, 0, &sat1, NULL);
    coil.current = 2e4;
    felds_sphere_force(&coil, 1, &s, c, FELDS_FORCE_MULTIPOLE, 0, &sat2, NULL);
    assert_true(sat1.saturated && sat2.saturated);
    assert_rel(sat2.force[2] / sat1.force[2], 2.0, 1e-8);
    assert_true(fabs(sat1.force[2]) < fabs(weak.force[2]) * 1e8); /* less than I^2 scaling */
}

/* A dipole aligned on the axis of a loop far away: 3 mu0 m1 m2 / (2 pi d^4), attractive;
 * a fixed moment across the field feels m x B. */
static void test_active_dipole(void **state)
{
    (void)state;
    struct felds_source loop;
    felds_source_loop(&loop, 0.01, 2.0);
    double m_loop = 2.0 * FELDS_PI * 1e-4, m = 0.8, d = 2.0;
    double p[3] = {0, 0, d}, f[3], tq[3], b[3];
    const double up[3] = {0, 0, m}, across[3] = {m, 0, 0};
    assert_int_equal(felds_dipole_force(&loop, 1, up, 1, p, f, tq, NULL), FELDS_OK);
    assert_rel(f[2], -3 * mu0 * m * m_loop / (2 * FELDS_PI * pow(d, 4)), 1e-4);
    assert_abs(tq[0] + tq[1] + tq[2], 0, 0);
    assert_int_equal(felds_dipole_force(&loop, 1, across, 0, p, f, tq, NULL), FELDS_OK);
    felds_field(&loop, 1, p, b);
    assert_rel(tq[1], -m * b[2], 1e-12); /* (m, 0, 0) x (0, 0, Bz) = (0, -m Bz, 0) */
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_response),
        cmocka_unit_test(test_axis_series_against_projection),
        cmocka_unit_test(test_off_axis),
        cmocka_unit_test(test_dipole_limit),
        cmocka_unit_test(test_validity_and_saturation),
        cmocka_unit_test(test_active_dipole),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
