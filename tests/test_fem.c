/* The FEM against closed forms and the exact magnetics: the air-core coil's field, an iron
 * sphere in a uniform field (3 mu/(mu + 2) B0 inside), the exact multipole force on a sphere
 * near the coil, the open boundary (doubling the domain), and nonlinear iron that
 * converges and saturates. */
#include "felds_test.h"

#include "felds/constants.h"
#include "felds/fem.h"
#include "felds/field.h"
#include "felds/probe.h"

#include <math.h>
#include <threads.h>

/* The FELDs coil (Table 2.1): 20-35 mm, 26.4 mm long, 1100 turns at 1.0626 A. */
static struct felds_fem_problem felds_coil(double size)
{
    struct felds_fem_problem p = {0};
    p.coil_r_inner = 0.02, p.coil_r_outer = 0.035, p.coil_length = 0.0264;
    p.ampere_turns = 1100 * 1.0626, p.element_size = size;
    return p;
}

static void exact_coil(struct felds_source *src)
{
    felds_source_coil(src, 0.02, 0.035, 0.0264, 1100, 1.0626);
    const double centre[3] = {0, 0, -0.0132}, axis[3] = {0, 0, 1};
    felds_source_place(src, centre, axis);
}

static struct felds_fem_solution solve(const struct felds_fem_problem *p)
{
    struct felds_fem_solution s;
    struct felds_error err;
    felds_error_clear(&err);
    if (felds_fem_solve(p, &s, &err) != FELDS_OK)
        fail_msg("%s", err.message);
    return s;
}

static void test_air_coil_field(void **state)
{
    (void)state;
    struct felds_fem_problem p = felds_coil(5e-4);
    struct felds_fem_solution s = solve(&p);
    assert_int_equal(s.newton_iterations, 1);
    struct felds_source src;
    exact_coil(&src);
    /* the centre, the face, and points off the axis out to 6 cm */
    const double at[][2] = {{0, -0.0132}, {0, 0}, {0, 0.02}, {0.01, 0.01}, {0.015, 0.03},
                            {0.03, 0.06}};
    for (size_t i = 0; i < sizeof at / sizeof at[0]; i++) {
        double B[2], p3[3] = {at[i][0], 0, at[i][1]}, e[3];
        struct felds_error err;
        assert_int_equal(felds_fem_field(&s, at[i][0], at[i][1], B, NULL, NULL, &err), FELDS_OK);
        felds_field(&src, 1, p3, e);
        assert_true(fabs(B[1] - e[2]) < 1e-3 * hypot(e[0], e[2]));
        assert_true(fabs(B[0] - e[0]) < 1e-3 * hypot(e[0], e[2]));
    }
    felds_fem_free(&s);
}

static void test_sphere_in_uniform_field(void **state)
{
    (void)state;
    const double mu[] = {10, 1000};
    for (int k = 0; k < 2; k++) {
        struct felds_bh iron;
        felds_bh_linear(&iron, mu[k]);
        struct felds_fem_problem p = {0};
        p.has_sphere = 1, p.sphere_radius = 0.025, p.sphere = &iron;
        p.uniform_bz = 0.01, p.element_size = 1e-3, p.domain_radius = 0.5;
        struct felds_fem_solution s = solve(&p);
        const double inside[][2] = {{0, 0}, {0.01, 0.005}, {0.02, -0.01}, {0, 0.02}};
        for (int i = 0; i < 4; i++) {
            double B[2], H[2];
            struct felds_error err;
            assert_int_equal(felds_fem_field(&s, inside[i][0], inside[i][1], B, H, NULL, &err), FELDS_OK);
            assert_rel(B[1], 3 * mu[k] / (mu[k] + 2) * 0.01, 1e-3);
            assert_rel(H[1], 3 / (mu[k] + 2) * 0.01 / (4e-7 * FELDS_PI), 1e-3); /* H = B / mu */
            assert_true(fabs(B[0]) < 1e-5);
        }
        assert_true(fabs(felds_fem_force(&s)) < 1e-6); /* no gradient, no force */
        double B[2], flux;
        struct felds_error err;
        assert_int_equal(felds_fem_field(&s, 0.01, 0, B, NULL, &flux, &err), FELDS_OK);
        assert_rel(flux, 0.5 * B[1] * 0.01 * 0.01, 1e-3); /* r A = B r^2 / 2 in a uniform B */
        felds_fem_free(&s);
    }
}

static double exact_force(double gap)
{
    struct felds_source src;
    exact_coil(&src);
    struct felds_probe_spec ps = {0};
    ps.sphere.radius = 0.025, ps.sphere.mu_r = 1000;
    ps.model = FELDS_FORCE_MULTIPOLE, ps.tolerance = 1e-10;
    double at[3] = {0, 0, gap + 0.025}, f[3];
    struct felds_error err;
    assert_int_equal(felds_probe_force(&src, 1, &ps, at, f, &err), FELDS_OK);
    return f[2];
}

/* The 25 mm iron sphere at 1 and 5 mm from the coil's face: the weighted stress tensor
 * against the exact multipole force, and the open boundary: doubling the domain changes the
 * force by under 0.3 %. */
static void test_force_near_coil(void **state)
{
    (void)state;
    struct felds_bh iron;
    felds_bh_linear(&iron, 1000);
    const double gaps[] = {0.001, 0.005};
    for (int k = 0; k < 2; k++) {
        struct felds_fem_problem p = felds_coil(1e-3);
        p.has_sphere = 1, p.sphere_radius = 0.025, p.sphere_z = gaps[k] + 0.025;
        p.sphere = &iron;
        struct felds_fem_solution s = solve(&p);
        double f = felds_fem_force(&s);
        felds_fem_free(&s);
        assert_rel(f, exact_force(gaps[k]), 5e-3);
        p.domain_radius = 2 * 10 * (p.sphere_z + p.sphere_radius); /* twice the default */
        s = solve(&p);
        assert_rel(felds_fem_force(&s), f, 3e-3);
        felds_fem_free(&s);
    }
}

/* Gmsh keeps global state: solves from several threads at once (a Monte Carlo that varies a
 * magnet key) must each get the answer of a solve alone. */
struct threaded_solve {
    struct felds_fem_problem p;
    double force;
    int status;
};

static int solve_in_thread(void *arg)
{
    struct threaded_solve *t = arg;
    struct felds_fem_solution s;
    t->status = felds_fem_solve(&t->p, &s, NULL);
    if (t->status == FELDS_OK) {
        t->force = felds_fem_force(&s);
        felds_fem_free(&s);
    }
    return 0;
}

static void test_solves_from_threads(void **state)
{
    (void)state;
    struct felds_bh iron;
    felds_bh_linear(&iron, 1000);
    enum { N = 4 };
    struct threaded_solve t[N];
    thrd_t th[N];
    for (int i = 0; i < N; i++) {
        t[i].p = felds_coil(4e-3);
        t[i].p.has_sphere = 1, t[i].p.sphere_radius = 0.025;
        t[i].p.sphere_z = 0.025 + (i % 2 ? 0.005 : 0.002), t[i].p.sphere = &iron;
    }
    struct threaded_solve alone[2] = {t[0], t[1]};
    solve_in_thread(&alone[0]);
    solve_in_thread(&alone[1]);
    for (int i = 0; i < N; i++)
        assert_int_equal(thrd_create(&th[i], solve_in_thread, &t[i]), thrd_success);
    for (int i = 0; i < N; i++)
        thrd_join(th[i], NULL);
    for (int i = 0; i < N; i++) {
        assert_int_equal(t[i].status, FELDS_OK);
        assert_true(t[i].force == alone[i % 2].force);
    }
}

/* The FELDs pot core in grey cast iron: Newton converges; at twenty times the current the
 * iron saturates, so the force grows far less than the 400 times of linear iron. */
static void test_nonlinear_pot_core(void **state)
{
    (void)state;
    struct felds_bh cast, probe;
    struct felds_error err;
    assert_int_equal(felds_bh_builtin(&cast, "grey-cast-iron", &err), FELDS_OK);
    felds_bh_linear(&probe, 1000);
    struct felds_fem_problem p = felds_coil(1e-3);
    p.has_core = 1, p.core_pole = 1, p.core_radius = 0.05, p.core_height = 0.04, p.core = &cast;
    p.has_sphere = 1, p.sphere_radius = 0.025, p.sphere_z = 0.005 + 0.025, p.sphere = &probe;
    struct felds_fem_solution s = solve(&p);
    assert_true(s.newton_iterations > 1 && s.residual < 1e-9);
    double f1 = felds_fem_force(&s);
    felds_fem_free(&s);
    p.ampere_turns *= 20;
    s = solve(&p);
    assert_true(s.residual < 1e-9);
    double f20 = felds_fem_force(&s);
    felds_fem_free(&s);
    assert_true(f1 < exact_force(0.005)); /* the iron pulls harder than the bare coil */
    assert_true(f20 / f1 > 20 && f20 / f1 < 300);
    felds_bh_free(&cast);
}

/* The built-in curves pass through their source points, and an out-of-order table is
 * refused. */
static void test_bh_curves(void **state)
{
    (void)state;
    struct felds_bh m;
    struct felds_error err;
    assert_int_equal(felds_bh_builtin(&m, "grey-cast-iron", &err), FELDS_OK);
    assert_rel(felds_bh_h(&m, 4e-7 * FELDS_PI * 5000 + 0.79929), 5000, 1e-9);
    felds_bh_free(&m);
    assert_int_equal(felds_bh_builtin(&m, "soft-iron", &err), FELDS_OK);
    double x = 1.0 / 1.27, mu_r = 1 + (122 + 44410 * x) / (1 + 6.4 * x + pow(x, 10));
    assert_rel(felds_bh_h(&m, 1.0), 1.0 / (4e-7 * FELDS_PI * mu_r), 1e-9);
    felds_bh_free(&m);
    /* the probe's law keeps its initial permeability and saturates at J_s */
    assert_int_equal(felds_bh_saturating(&m, 1000, 2.0, &err), FELDS_OK);
    double mu0 = 4e-7 * FELDS_PI, knee = 2.0 / (999 * mu0);
    double b_low = 1e-4 * 2.0, b_high = 2.0 + mu0 * 1e3 * knee; /* far below, far above */
    assert_rel(felds_bh_h(&m, b_low), b_low / (1000 * mu0), 1e-3);
    double h_high = felds_bh_h(&m, b_high);
    assert_rel(b_high - mu0 * h_high, 2.0, 2e-3); /* J = B - mu0 H -> J_s */
    felds_bh_free(&m);
    const double h[] = {0, 100, 50}, b[] = {0, 0.5, 1};
    assert_int_equal(felds_bh_table(&m, h, b, 3, &err), FELDS_ERR_INVALID);
    assert_int_equal(felds_bh_builtin(&m, "brass", &err), FELDS_ERR_INVALID);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_bh_curves),
        cmocka_unit_test(test_air_coil_field),
        cmocka_unit_test(test_sphere_in_uniform_field),
        cmocka_unit_test(test_force_near_coil),
        cmocka_unit_test(test_solves_from_threads),
        cmocka_unit_test(test_nonlinear_pot_core),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
