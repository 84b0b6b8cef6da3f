/* The flight against closed forms and independent integrals: a friction stall, pure drag,
 * the work–energy theorem with the exact axial force, the launcher's speed, and each
 * outcome in a constructed case. */
#define _POSIX_C_SOURCE 200809L
#include "felds_test.h"

#include "felds/constants.h"
#include "felds/flight.h"
#include "felds/launcher.h"
#include "felds/table.h"

#include <gsl/gsl_errno.h>
#include <gsl/gsl_integration.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

static struct felds_config cfg;

/* the bare coil and a 150 g probe with no tether friction, that the tests then set */
static const char *const base[] = {"magnet.model=coil", "probe.mass=150g", "tether.friction=0",
                                   "tether.friction_time=1e9", "tether.lateral_friction=0", NULL};

static struct felds_flight setup(const char *const *sets)
{
    struct felds_error err;
    felds_error_clear(&err);
    if (felds_config_default(&cfg, &err) != FELDS_OK)
        fail_msg("%s", err.message);
    for (int i = 0; base[i]; i++)
        if (felds_config_set(&cfg, base[i], &err) != FELDS_OK)
            fail_msg("%s: %s", base[i], err.message);
    for (int i = 0; sets[i]; i++)
        if (felds_config_set(&cfg, sets[i], &err) != FELDS_OK)
            fail_msg("%s: %s", sets[i], err.message);
    if (felds_config_finish(&cfg, &err) != FELDS_OK)
        fail_msg("%s: %s", err.key, err.message);
    struct felds_flight f;
    if (felds_flight_from_config(&cfg, NULL, &f, &err) != FELDS_OK)
        fail_msg("%s: %s", err.key, err.message);
    return f;
}

static struct felds_flight_result fly(const struct felds_flight *f)
{
    struct felds_flight_result r;
    struct felds_error err;
    felds_error_clear(&err);
    if (felds_fly(f, 1e-11, NULL, NULL, &r, &err) != FELDS_OK)
        fail_msg("%s", err.message);
    return r;
}

static void test_friction_stall(void **state)
{
    (void)state;
    const char *sets[] = {"magnet.supply.current=0", "environment.air_density=0", "gun.speed=0.2",
                          "tether.friction=0.05", NULL};
    struct felds_flight f = setup(sets);
    struct felds_flight_result r = fly(&f);
    assert_int_equal(r.outcome, FELDS_STALL);
    assert_rel(r.t_end, 0.150 * 0.2 / 0.05, 1e-9); /* m v0 / F */
    /* it stops m v0^2 / (2 F) short of its start, at rest */
    assert_abs(r.position[2], f.position[2] - 0.150 * 0.04 / (2 * 0.05), 1e-11);
    assert_abs(r.velocity[2], 0, 1e-10);
    assert_abs(r.energy_error, 0, 1e-9);
    felds_flight_free(&f);
}

/* m dv/dt = -(F0 + c v): v = (v0 + F0/c) exp(-t/tau) - F0/c with tau = m/c, so it stops at
 * t = tau ln(1 + c v0/F0), after m v0/c - (F0/c) t */
static void test_viscous_friction_stall(void **state)
{
    (void)state;
    const char *sets[] = {"magnet.supply.current=0", "environment.air_density=0", "gun.speed=0.2",
                          "tether.friction=0.05", "tether.viscous_friction=0.5", NULL};
    struct felds_flight f = setup(sets);
    struct felds_flight_result r = fly(&f);
    double m = 0.150, v0 = 0.2, F0 = 0.05, c = 0.5, t_stop = m / c * log(1 + c * v0 / F0);
    assert_int_equal(r.outcome, FELDS_STALL);
    assert_rel(r.t_end, t_stop, 1e-9);
    assert_abs(r.position[2], f.position[2] - (m * v0 / c - F0 / c * t_stop), 1e-11);
    assert_abs(r.energy_error, 0, 1e-9);
    felds_flight_free(&f);
}

/* A friction table rising as k t: m dv/dt = -k t, so it stops at t = sqrt(2 m v0 / k) after
 * v0 t - k t^3 / (6 m) */
static void test_friction_in_time_stall(void **state)
{
    (void)state;
    char path[] = "/tmp/felds-friction-XXXXXX";
    int fd = mkstemp(path);
    assert_true(fd >= 0);
    FILE *csv = fdopen(fd, "w");
    fputs("t_ms,friction_mN\n0,0\n10000,1000\n", csv); /* k = 0.1 N/s */
    fclose(csv);
    char set[300];
    snprintf(set, sizeof set, "tether.friction_table=%s", path);
    const char *sets[] = {"magnet.supply.current=0", "environment.air_density=0", "gun.speed=0.2",
                          "tether.friction=5", set, NULL}; /* the table replaces 5 N */
    struct felds_flight f = setup(sets);
    struct felds_flight_result r = fly(&f);
    felds_flight_free(&f);
    remove(path);
    double m = 0.150, v0 = 0.2, k = 0.1, t_stop = sqrt(2 * m * v0 / k);
    assert_int_equal(r.outcome, FELDS_STALL);
    assert_rel(r.t_end, t_stop, 1e-9);
    assert_abs(r.position[2], f.position[2] - (v0 * t_stop - k * pow(t_stop, 3) / (6 * m)), 1e-11);
}

/* An elastic tether of stiffness k, no other force: the probe runs its length L at v0, then
 * a quarter period of m, k later stops v0 sqrt(m/k) beyond it; energy is kept throughout */
static void test_elastic_tether(void **state)
{
    (void)state;
    const char *sets[] = {"magnet.supply.current=0", "environment.air_density=0", "gun.speed=0.2",
                          "tether.length=0.2", "tether.stiffness=10", NULL};
    struct felds_flight f = setup(sets);
    struct felds_flight_result r = fly(&f);
    double m = 0.150, v0 = 0.2, k = 10, L = 0.2;
    assert_int_equal(r.outcome, FELDS_TAUT);
    assert_rel(r.t_end, L / v0 + 0.5 * FELDS_PI * sqrt(m / k), 1e-9);
    assert_abs(f.position[2] - r.position[2], L + v0 * sqrt(m / k), 1e-10);
    assert_abs(r.energy_error, 0, 1e-9);
    felds_flight_free(&f);
}

static void test_drag_only(void **state)
{
    (void)state;
    const char *sets[] = {"magnet.supply.current=0", "gun.speed=0.3", "tether.friction=0", NULL};
    struct felds_flight f = setup(sets);
    struct felds_flight_result r = fly(&f);
    double beta = 0.5 * 1.225 * 0.5 * FELDS_PI * 0.025 * 0.025 / 0.150, d = 0.34;
    assert_int_equal(r.outcome, FELDS_ESCAPED); /* no field: the contact ends in a bounce */
    assert_rel(r.t_contact, (exp(beta * d) - 1) / (beta * 0.3), 1e-9);
    assert_rel(r.impact_speed, 0.3 * exp(-beta * d), 1e-9);
    felds_flight_free(&f);
}

static double axial_force(double z, void *p)
{
    const struct felds_flight *f = p;
    double at[3] = {0, 0, z}, v[3] = {0, 0, 0};
    struct felds_flight_forces fo;
    felds_flight_force(f, 0.0, at, v, &fo, NULL);
    return fo.magnetic[2];
}

/* (1/2) m v^2 = (1/2) m v0^2 + the work of the exact force from launch to contact */
static void test_work_energy(void **state)
{
    (void)state;
    const char *sets[] = {"environment.air_density=0", "gun.speed=0.25", NULL};
    struct felds_flight f = setup(sets);
    struct felds_flight_result r = fly(&f);
    gsl_set_error_handler_off();
    gsl_integration_workspace *w = gsl_integration_workspace_alloc(200);
    gsl_function fn = {axial_force, &f};
    double work, abserr;
    assert_int_equal(gsl_integration_qag(&fn, f.radius, f.position[2], 0, 1e-10, 200,
                                         GSL_INTEG_GAUSS31, w, &work, &abserr),
                     0);
    gsl_integration_workspace_free(w);
    work = -work; /* the force points along -z, the motion too */
    assert_rel(r.impact_speed, sqrt(0.25 * 0.25 + 2 * work / f.mass), 1e-8);
    assert_true(r.outcome == FELDS_DOCKED);
    /* a contact that keeps nothing ends the flight there: the integrated work then balances
     * the kinetic energy to the integrator's accuracy */
    f.restitution = 0, f.sec_impact = 0;
    struct felds_flight_result once = fly(&f);
    assert_int_equal(once.bounces, 0);
    assert_true(once.energy_error <= 1e-9);
    felds_flight_free(&f);
}

/* the launcher's energy balance sets the launch speed when gun.compression is given */
static void test_launch_from_compression(void **state)
{
    (void)state;
    const char *sets[] = {"gun.compression=21mm", "gun.ring_mass=50g", "gun.friction=20mN", NULL};
    struct felds_flight f = setup(sets);
    struct felds_launch l = {35, 0.150, 0.050, 0.008185, 0.020, 0, 0};
    double v;
    felds_launch_speed(&l, 0.021, &v, NULL);
    assert_rel(-f.velocity[2], v, 1e-14);
    felds_flight_free(&f);
}

static void test_outcomes(void **state)
{
    (void)state;
    const char *miss[] = {"gun.speed=0.3", "gun.misalignment=20 deg", NULL};
    struct felds_flight f = setup(miss);
    assert_int_equal(fly(&f).outcome, FELDS_MISS);
    const char *taut[] = {"gun.speed=0.3", "tether.length=20 cm", NULL};
    felds_flight_free(&f);
    f = setup(taut);
    assert_int_equal(fly(&f).outcome, FELDS_TAUT);
    const char *late[] = {"gun.speed=0.05", "environment.duration=1 s", NULL};
    felds_flight_free(&f);
    f = setup(late);
    struct felds_flight_result r = fly(&f);
    assert_int_equal(r.outcome, FELDS_TIMEOUT);
    assert_rel(r.t_end, 1.0, 1e-12);
    const char *dock[] = {"gun.speed=0.3", NULL};
    felds_flight_free(&f);
    f = setup(dock);
    r = fly(&f);
    assert_int_equal(r.outcome, FELDS_DOCKED);
    assert_true(r.bounces > 0);
    assert_string_equal(felds_outcome_name(FELDS_TAUT), "taut");
    felds_flight_free(&f);
}

/* A bounce whose top the tether's friction holds: the pull there does not exceed the
 * friction, so the probe stays (a stall after a bounce) instead of hovering there for ten
 * million steps. */
static void test_bounce_held_by_friction(void **state)
{
    (void)state;
    const char *sets[] = {"gun.speed=0.42793563501909371", "tether.friction=6.4111335179768501 mN",
                          NULL};
    struct felds_flight f = setup(sets);
    f.sec_impact = 0, f.restitution = 0.5; /* a fixed face, as the speed was found for */
    struct felds_flight_result r;
    struct felds_error err;
    if (felds_fly(&f, 1e-6, NULL, NULL, &r, &err) != FELDS_OK)
        fail_msg("%s", err.message);
    assert_int_equal(r.outcome, FELDS_STALL);
    assert_int_equal(r.bounces, 1);
    assert_true(r.steps < 1000);
    assert_abs(r.velocity[2], 0, 1e-8); /* at rest at the top */
    struct felds_flight_forces fo;
    const double still[3] = {0, 0, 0};
    assert_int_equal(felds_flight_force(&f, r.t_end, r.position, still, &fo, &err), FELDS_OK);
    double pull = -(fo.magnetic[2] + fo.gravity[2]);
    assert_true(pull > 0 && pull <= 6.4111335179768501e-3);
    felds_flight_free(&f);
}

/* The capstan law of a jammed tether: T0 e^(mu theta), theta growing linearly to the full
 * wrap over the form time; before the jam the deployment friction for its window, then none. */
static void test_jam_capstan(void **state)
{
    (void)state;
    const char *sets[] = {"tether.friction=6 mN",      "tether.friction_time=0.5 s",
                          "tether.jam.active=true",    "tether.jam.mu=0.25",
                          "tether.jam.wrap=2 rad",     "tether.jam.spring.time=1.2 s",
                          "tether.jam.spring.form_time=0.4 s", "tether.jam.tension=4 mN", NULL};
    struct felds_flight f = setup(sets);
    assert_rel(felds_flight_axial_friction(&f, 0.3), 6e-3, 1e-15);
    assert_true(felds_flight_axial_friction(&f, 0.7) == 0.0); /* after its window */
    assert_rel(felds_flight_axial_friction(&f, 1.2), 4e-3, 1e-15); /* theta = 0: T0 */
    assert_rel(felds_flight_axial_friction(&f, 1.3), 4e-3 * exp(0.25 * 2 * 0.25), 1e-14);
    assert_rel(felds_flight_axial_friction(&f, 5.0), 4e-3 * exp(0.25 * 2), 1e-14);
    /* a thread release jams at its own time */
    const char *thread[] = {"gun.release=thread", "tether.jam.active=true",
                            "tether.jam.thread.time=0.8 s", "tether.jam.wrap=3 rad",
                            "tether.jam.thread.form_time=0", "tether.jam.mu=0.2",
                            "tether.friction=5 mN", NULL};
    felds_flight_free(&f);
    f = setup(thread);
    assert_rel(felds_flight_axial_friction(&f, 0.79), 5e-3, 1e-15);
    assert_rel(felds_flight_axial_friction(&f, 0.8), 5e-3 * exp(0.6), 1e-14); /* at once */
    felds_flight_free(&f);
}

/* Friction for a window only: the probe slows by F T / m over it, then coasts: with no field
 * or drag its arrival time is known in closed form. */
static void test_friction_window(void **state)
{
    (void)state;
    const char *sets[] = {"magnet.supply.current=0", "environment.air_density=0",
                          "gun.speed=0.2", "tether.friction=0.03", "tether.friction_time=0.5",
                          "gun.distance=0.3", NULL};
    struct felds_flight f = setup(sets);
    struct felds_flight_result r = fly(&f);
    double a = 0.03 / 0.150, v1 = 0.2 - a * 0.5, s1 = 0.2 * 0.5 - 0.5 * a * 0.25;
    assert_int_equal(r.outcome, FELDS_ESCAPED); /* no field: it bounces away */
    assert_rel(r.t_contact, 0.5 + (0.3 - s1) / v1, 1e-9);
    assert_rel(r.impact_speed, v1, 1e-9);
    /* the energy check is made up to the first contact, also when a bounce follows */
    assert_true(r.energy_error < 1e-9);
    felds_flight_free(&f);
}

/* Drop 1 as flown but with the bare coil: the probe hits the SEC's magnet, which recoils on
 * its dampers, bounces and comes back under the pull to stay (the thesis saw drop 1 bounce
 * then dock, §4.1); with a weak pull the same bounce carries it away. */
static void test_bounce_then_dock(void **state)
{
    (void)state;
    const char *sets[] = {"tether.friction=10 mN", "tether.friction_time=0.4 s", NULL};
    struct felds_flight f = setup(sets);
    assert_true(f.sec_impact);
    struct felds_flight_result r = fly(&f);
    assert_int_equal(r.outcome, FELDS_DOCKED);
    assert_true(r.bounces >= 2 && r.t_end > r.t_contact);
    assert_true(r.energy_error < 1e-9); /* checked up to the first contact */
    felds_flight_free(&f);
    const char *weak[] = {"magnet.supply.voltage=2 V", NULL};
    f = setup(weak);
    r = fly(&f);
    assert_int_equal(r.outcome, FELDS_ESCAPED);
    assert_int_equal(r.bounces, 1);
    felds_flight_free(&f);
}

/* A launch point off the axis: without a field or drag the probe flies straight down to the
 * face below it (inside the face: a bounce away; outside: a miss). */
static void test_launch_offset(void **state)
{
    (void)state;
    const char *inside[] = {"gun.speed=0.3", "magnet.supply.current=0", "environment.air_density=0",
                            "gun.offset_x=12 mm", "gun.offset_y=-5 mm", NULL};
    struct felds_flight f = setup(inside);
    struct felds_flight_result r = fly(&f);
    assert_int_equal(r.outcome, FELDS_ESCAPED);
    assert_true(fabs(r.contact_point[0] - 0.012) < 1e-12 && fabs(r.contact_point[1] + 0.005) < 1e-12);
    assert_rel(r.t_contact, 0.34 / 0.3, 1e-9);
    const char *outside[] = {"gun.speed=0.3", "magnet.supply.current=0", "gun.offset_y=36 mm", NULL};
    felds_flight_free(&f);
    f = setup(outside);
    assert_int_equal(fly(&f).outcome, FELDS_MISS);
    felds_flight_free(&f);
}

/* The flight through direct's force sampled on the grid x0..x1 (nx) by z0..z1 (nz), read as
 * magnet.model: table from a file beside the experiment, at tolerance rtol. */
static struct felds_flight_result table_flight(const struct felds_flight *direct, double x0,
                                               double x1, int nx, double z0, double z1, int nz,
                                               double rtol)
{
    struct felds_force_table t;
    struct felds_error err;
    felds_error_clear(&err);
    const struct felds_grid grid = {x0, x1, nx, z0, z1, nz, 0, 0};
    const struct felds_table_options o = {FELDS_FORCE_MULTIPOLE, 1e-10, 0, NULL, NULL};
    assert_int_equal(felds_force_table_make(&t, &direct->magnet, 1, &direct->probe.sphere, &grid, &o,
                                            &err),
                     FELDS_OK);
    char dir[] = "/tmp/felds-flight-XXXXXX", path[128];
    assert_non_null(mkdtemp(dir));
    snprintf(path, sizeof path, "%s/forces.csv", dir);
    assert_int_equal(felds_force_table_write_csv(&t, path, &err), FELDS_OK);
    felds_force_table_free(&t);
    /* the built-in experiment, as if read from exp.yaml beside the table */
    const char *text = felds_config_builtin_yaml();
    struct felds_config c;
    snprintf(path, sizeof path, "%s/exp.yaml", dir);
    assert_int_equal(felds_config_load_string(&c, text, strlen(text), path, &err), FELDS_OK);
    for (int i = 0; base[i]; i++)
        assert_int_equal(felds_config_set(&c, base[i], &err), FELDS_OK);
    assert_int_equal(felds_config_set(&c, "magnet.model=table", &err), FELDS_OK);
    assert_int_equal(felds_config_set(&c, "magnet.table.file=forces.csv", &err), FELDS_OK);
    assert_int_equal(felds_config_set(&c, "magnet.face_radius=35mm", &err), FELDS_OK);
    assert_int_equal(felds_config_set(&c, "environment.air_density=0", &err), FELDS_OK);
    assert_int_equal(felds_config_finish(&c, &err), FELDS_OK);
    struct felds_flight f, g, h;
    if (felds_flight_from_config(&c, NULL, &f, &err) != FELDS_OK)
        fail_msg("%s", err.message);
    assert_true(f.table != NULL);
    struct felds_flight_result r;
    if (felds_fly(&f, rtol, NULL, NULL, &r, &err) != FELDS_OK)
        fail_msg("%s", err.message);
    felds_flight_free(&f);
    /* flights of one shared context borrow the one table read (its scale is each flight's
     * own); a table of another file is the context's too, beside the first */
    struct felds_flight_shared *shared;
    assert_int_equal(felds_flight_shared_create(&shared, &err), FELDS_OK);
    struct felds_config scaled = c, other = c;
    assert_int_equal(felds_config_set(&scaled, "magnet.table.scale=1.5", &err), FELDS_OK);
    assert_int_equal(felds_config_set(&other, "magnet.table.file=./forces.csv", &err), FELDS_OK);
    assert_int_equal(felds_flight_from_config(&c, shared, &f, &err), FELDS_OK);
    assert_int_equal(felds_flight_from_config(&scaled, shared, &g, &err), FELDS_OK);
    assert_int_equal(felds_flight_from_config(&other, shared, &h, &err), FELDS_OK);
    assert_ptr_equal(f.table, g.table);
    assert_true(f.own == NULL && g.own == NULL);
    assert_true(h.table != f.table && h.own == NULL);
    struct felds_flight k;
    assert_int_equal(felds_flight_from_config(&c, shared, &k, &err), FELDS_OK);
    assert_ptr_equal(k.table, f.table);
    felds_flight_free(&k);
    struct felds_flight_forces ff, fg;
    const double at[3] = {0.01, 0, 0.04}, v[3] = {0};
    assert_int_equal(felds_flight_force(&f, 0, at, v, &ff, &err), FELDS_OK);
    assert_int_equal(felds_flight_force(&g, 0, at, v, &fg, &err), FELDS_OK);
    assert_rel(fg.magnetic[2], 1.5 * ff.magnetic[2], 1e-15);
    /* trimmed to one, it keeps the table lent last (k's, which is f's), not h's: with the
     * file gone, the one is still lent and the other cannot be read again */
    felds_flight_free(&f), felds_flight_free(&g), felds_flight_free(&h);
    felds_flight_shared_trim(shared, 1);
    snprintf(path, sizeof path, "%s/forces.csv", dir);
    assert_int_equal(remove(path), 0);
    assert_int_equal(felds_flight_from_config(&c, shared, &k, &err), FELDS_OK);
    assert_true(k.table != NULL && k.own == NULL);
    felds_flight_free(&k);
    assert_int_not_equal(felds_flight_from_config(&other, shared, &k, &err), FELDS_OK);
    felds_flight_shared_free(shared);
    char cmd[160];
    snprintf(cmd, sizeof cmd, "rm -rf %s", dir);
    assert_int_equal(system(cmd), 0);
    return r;
}

/* Through a force table the flight docks at the speed of the direct flight (the force beyond
 * the table's reach, which the table takes as 0, does a negligible work) — also at a loose
 * tolerance, where a step from beyond the table could otherwise jump the whole well if the
 * stages past the face saw no force (it was 4 % fast so). */
static void test_table_flight(void **state)
{
    (void)state;
    const char *sets[] = {"environment.air_density=0", NULL};
    struct felds_flight direct = setup(sets);
    struct felds_flight_result a = fly(&direct), b;
    double r = direct.radius;
    b = table_flight(&direct, 0, 0.05, 51, r + 0.0005, r + 0.1505, 151, 1e-11);
    assert_int_equal(b.outcome, FELDS_DOCKED);
    assert_rel(b.impact_speed, a.impact_speed, 1e-3);
    b = table_flight(&direct, -0.05, 0.05, 101, r + 0.001, r + 0.101, 101, 1e-6);
    assert_int_equal(b.outcome, FELDS_DOCKED);
    assert_rel(b.impact_speed, a.impact_speed, 2e-3);
    felds_flight_free(&direct);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_friction_stall),
        cmocka_unit_test(test_viscous_friction_stall),
        cmocka_unit_test(test_friction_in_time_stall),
        cmocka_unit_test(test_elastic_tether), cmocka_unit_test(test_drag_only),
        cmocka_unit_test(test_work_energy),    cmocka_unit_test(test_launch_from_compression),
        cmocka_unit_test(test_outcomes),       cmocka_unit_test(test_launch_offset),
        cmocka_unit_test(test_table_flight),
        cmocka_unit_test(test_bounce_held_by_friction),
        cmocka_unit_test(test_jam_capstan),    cmocka_unit_test(test_friction_window),
        cmocka_unit_test(test_bounce_then_dock),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
