/* The launcher and the impact: the thesis's spring of §3.4.4 by hand, energy balances,
 * the §3.4.3 compressions, the restitution identity, a simulated drop test recovered, and
 * momentum and energy in the impact formulas. */
#include "felds_test.h"

#include "felds/constants.h"
#include "felds/impact.h"
#include "felds/launcher.h"

#include <gsl/gsl_errno.h>
#include <gsl/gsl_odeiv2.h>

static void test_spring_of_3_4_4(void **state)
{
    (void)state;
    /* D = 50 mm, i = 6.5, d = 1.6 mm: "80 N/m" and "21 g" with rho = 8300 kg/m^3 */
    struct felds_spring_geometry g = {1.6e-3, 0.05, 6.5, 79.3e9, 8300};
    struct felds_spring_properties p;
    assert_int_equal(felds_spring_properties(&g, &p, NULL), FELDS_OK);
    assert_rel(p.stiffness, 79.3e9 * pow(1.6e-3, 4) / (8 * pow(0.05, 3) * 6.5), 1e-14);
    assert_rel(p.stiffness, 80.0, 0.005);
    assert_rel(p.mass, 8300 * 8.0 * FELDS_PI * 0.05 * FELDS_PI * 0.64e-6, 1e-14);
    assert_rel(p.mass, 0.021, 0.005);
    assert_rel(p.solid_length, 8.0 * 1.6e-3, 1e-15);
    g.active_turns = 0;
    assert_int_equal(felds_spring_properties(&g, &p, NULL), FELDS_ERR_RANGE);
}

static void test_energy_balance(void **state)
{
    (void)state;
    /* no friction, microgravity: (1/2) k x^2 = (1/2) (mr + mp + ms/3) v^2 */
    struct felds_launch l = {35, 0.15, 0.05, 0.008185, 0, 0, 0};
    double x, loss, v;
    assert_int_equal(felds_launch_compression(&l, 0.233, &x, &loss, NULL), FELDS_OK);
    double m = 0.15 + 0.05 + 0.008185 / 3;
    assert_rel(0.5 * 35 * x * x, 0.5 * m * 0.233 * 0.233, 1e-14);
    assert_abs(loss, 0, 0);
    assert_int_equal(felds_launch_speed(&l, x, &v, NULL), FELDS_OK);
    assert_rel(v, 0.233, 1e-14);
    /* 1 g with friction: eq. 3.23 with v_g^2 = v^2 + 2 g h */
    l.friction = 0.1, l.gravity = 9.81, l.height = 0.3;
    assert_int_equal(felds_launch_compression(&l, 0.233, &x, &loss, NULL), FELDS_OK);
    double mg = 0.15 + 0.05 + 0.008185 / 2;
    assert_rel(0.5 * 35 * x * x,
               0.5 * m * (0.233 * 0.233 + 2 * 9.81 * 0.3) + 0.1 * x + mg * 9.81 * x, 1e-13);
    assert_int_equal(felds_launch_speed(&l, x, &v, NULL), FELDS_OK);
    assert_rel(v, 0.233, 1e-12);
    /* the energy diagram's curves cross at that compression, and not at half of it */
    double spring, needed;
    felds_launch_energy(&l, 0.233, x, &spring, &needed);
    assert_rel(spring, needed, 1e-13);
    assert_rel(needed, 0.5 * m * (0.233 * 0.233 + 2 * 9.81 * 0.3) + (0.1 + mg * 9.81) * x, 1e-14);
    felds_launch_energy(&l, 0.233, 0.5 * x, &spring, &needed);
    assert_true(spring < needed);
    /* a spring that cannot beat the friction launches nothing */
    assert_int_equal(felds_launch_speed(&l, 1e-3, &v, NULL), FELDS_OK);
    assert_abs(v, 0, 0);
}

/* §3.4.3: 0.1 N of friction, 0.233 m/s; the ring masses are those each result implies */
static void test_thesis_compressions(void **state)
{
    (void)state;
    struct felds_launch stiff = {35, 0.150, 0.3135, 0.008185, 0.1, 0, 0};
    struct felds_launch soft = {17, 0.150, 0.2898, 0.005845, 0.1, 0, 0};
    double x, loss;
    felds_launch_compression(&stiff, 0.233, &x, &loss, NULL);
    assert_abs(x, 0.0299, 5e-5);
    assert_abs(loss, 0.19, 0.005);
    felds_launch_compression(&soft, 0.233, &x, &loss, NULL);
    assert_abs(x, 0.0439, 5e-5);
    assert_abs(loss, 0.27, 0.005);
    /* incline: 8.5 degrees gives mu = 0.15 */
    assert_abs(felds_friction_from_incline(8.5 * FELDS_PI / 180), 0.15, 0.001); /* 0.1495 */
    assert_rel(felds_spring_side_friction(0.15, 35, 0.03, 0.1), 0.15 * 35 * 0.03 * sin(0.1), 1e-15);
}

/* A spring-dashpot contact integrated in time from x = 0, v = v0 until x returns to 0. */
struct oscillator {
    double m, k, c;
};

static int rhs(double t, const double y[], double dydt[], void *p)
{
    (void)t;
    const struct oscillator *o = p;
    dydt[0] = y[1];
    dydt[1] = -(o->k * y[0] + o->c * y[1]) / o->m;
    return GSL_SUCCESS;
}

static void test_drop_test_round_trip(void **state)
{
    (void)state;
    struct oscillator o = {0.032, 2.5e6, 12.0};
    gsl_odeiv2_system sys = {rhs, NULL, 2, &o};
    gsl_odeiv2_driver *d =
        gsl_odeiv2_driver_alloc_y_new(&sys, gsl_odeiv2_step_rk8pd, 1e-9, 1e-13, 0);
    double h0 = 0.1, v0 = sqrt(2 * 9.81 * h0), y[2] = {0, v0}, t = 0, dt = 1e-7;
    double prev[2], tprev = 0;
    while (1) { /* step until x crosses 0 going back, then bisect the crossing */
        prev[0] = y[0], prev[1] = y[1], tprev = t;
        gsl_odeiv2_driver_apply(d, &t, t + dt, y);
        if (y[0] < 0 && t > dt)
            break;
    }
    double lo = tprev, hi = t, ylo[2] = {prev[0], prev[1]};
    for (int i = 0; i < 60; i++) {
        double mid = 0.5 * (lo + hi), tt = lo, yy[2] = {ylo[0], ylo[1]};
        gsl_odeiv2_driver_reset(d);
        gsl_odeiv2_driver_apply(d, &tt, mid, yy);
        if (yy[0] > 0)
            lo = mid, ylo[0] = yy[0], ylo[1] = yy[1];
        else
            hi = mid;
    }
    gsl_odeiv2_driver_free(d);
    double contact = lo, vout = -ylo[1], h = vout * vout / (2 * 9.81);
    struct felds_contact c;
    assert_int_equal(felds_contact_from_drop(h0, h, contact, o.m, &c, NULL), FELDS_OK);
    assert_rel(c.stiffness, o.k, 1e-8);
    assert_rel(c.damping, o.c, 1e-7);
    assert_rel(c.xi, o.c / (2 * sqrt(o.k * o.m)), 1e-7);
    /* the restitution identity */
    assert_rel(exp(-FELDS_PI * c.xi / sqrt(1 - c.xi * c.xi)), sqrt(h / h0), 1e-12);
    assert_int_equal(felds_contact_from_drop(0.1, 0.2, 1e-4, 0.03, &c, NULL), FELDS_ERR_RANGE);
}

static void test_impact_conservation(void **state)
{
    (void)state;
    double mp = 0.15, me = 2.28, v0 = 2.0, v, vp, ve;
    felds_impact_inelastic(mp, me, v0, &v);
    assert_rel((mp + me) * v, mp * v0, 1e-15);
    felds_impact_elastic(mp, me, v0, &vp, &ve);
    assert_rel(mp * vp + me * ve, mp * v0, 1e-14);
    assert_rel(mp * vp * vp + me * ve * ve, mp * v0 * v0, 1e-14);
    assert_true(vp < 0); /* the light probe bounces back */
}

/* Table 2.3's contact times for HB 120, 150, 170, 200 (0.231, 0.207, 0.194, 0.179 ms, the
 * same at every distance) scale as HB^(-1/2), as a plastic contact's linear stiffness
 * 2 pi R HB g0 makes them; and the peak force grows with the speed, the time not. */
static void test_brinell_contact(void **state)
{
    (void)state;
    const double hb[4] = {120, 150, 170, 200}, times[4] = {0.231e-3, 0.207e-3, 0.194e-3, 0.179e-3};
    struct felds_brinell ref, b;
    assert_int_equal(felds_brinell_contact(hb[0], 0.025, 0.2, 1.0, &ref, NULL), FELDS_OK);
    for (int i = 1; i < 4; i++) {
        assert_int_equal(felds_brinell_contact(hb[i], 0.025, 0.2, 1.0, &b, NULL), FELDS_OK);
        assert_rel(b.contact_time / ref.contact_time, times[i] / times[0], 0.01);
    }
    assert_rel(ref.stiffness, 2 * FELDS_PI * 0.025 * 120 * FELDS_G0 * 1e6, 1e-15);
    struct felds_brinell fast;
    felds_brinell_contact(120, 0.025, 0.2, 2.0, &fast, NULL);
    assert_rel(fast.contact_time, ref.contact_time, 1e-15);
    assert_rel(fast.peak_force, 2 * ref.peak_force, 1e-15);
    /* momentum: the half-sine force pulse (peak F, duration T) reverses m v: F T 2/pi = 2 m v */
    assert_rel(ref.peak_force * ref.contact_time * 2 / FELDS_PI, 2 * 0.2 * 1.0, 1e-14);
    assert_int_equal(felds_brinell_contact(0, 0.025, 0.2, 1.0, &b, NULL), FELDS_ERR_RANGE);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_spring_of_3_4_4),     cmocka_unit_test(test_energy_balance),
        cmocka_unit_test(test_thesis_compressions), cmocka_unit_test(test_drop_test_round_trip),
        cmocka_unit_test(test_impact_conservation), cmocka_unit_test(test_brinell_contact),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
