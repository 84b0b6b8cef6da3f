/* The SEC model: 2-DOF modes against the closed form, proportional damping exactly, statics,
 * and the model built from the experiment. */
#include "felds_test.h"

#include "felds/constants.h"
#include "felds/sec.h"

#include <string.h>

static struct felds_sec_model two_dof(double alpha)
{
    struct felds_sec_model m = {.n = 2, .m = {0.41, 2.28}};
    double k1 = 3 * 73550.0, k2 = 3 * 25000.0;
    m.k[0][0] = k1 + k2, m.k[0][1] = m.k[1][0] = -k2, m.k[1][1] = k2;
    for (int i = 0; i < 2; i++)
        for (int j = 0; j < 2; j++)
            m.c[i][j] = alpha * m.k[i][j];
    m.cell_stiffness = k1;
    return m;
}

/* det(K - w^2 M) = 0: m1 m2 w^4 - (m1 K22 + m2 K11) w^2 + det K = 0 */
static void closed_form(const struct felds_sec_model *m, double w[2])
{
    double a = m->m[0] * m->m[1], b = -(m->m[0] * m->k[1][1] + m->m[1] * m->k[0][0]);
    double c = m->k[0][0] * m->k[1][1] - m->k[0][1] * m->k[1][0];
    double d = sqrt(b * b - 4 * a * c);
    w[0] = sqrt((-b - d) / (2 * a));
    w[1] = sqrt((-b + d) / (2 * a));
}

static void test_undamped_modes(void **state)
{
    (void)state;
    struct felds_sec_model m = two_dof(0);
    double f[2], xi[2], w[2];
    assert_int_equal(felds_sec_modes(&m, f, xi, NULL), FELDS_OK);
    closed_form(&m, w);
    for (int i = 0; i < 2; i++) {
        assert_rel(2 * FELDS_PI * f[i], w[i], 1e-12);
        assert_abs(xi[i], 0, 1e-12);
    }
    assert_true(f[0] < f[1]);
}

/* C = alpha K keeps the undamped mode shapes: xi_i = alpha w_i / 2 and |lambda_i| = w_i */
static void test_proportional_damping(void **state)
{
    (void)state;
    const double alpha = 2e-4;
    struct felds_sec_model m = two_dof(alpha);
    double f[2], xi[2], w[2];
    assert_int_equal(felds_sec_modes(&m, f, xi, NULL), FELDS_OK);
    closed_form(&m, w);
    for (int i = 0; i < 2; i++) {
        assert_rel(2 * FELDS_PI * f[i], w[i], 1e-11);
        assert_rel(xi[i], alpha * w[i] / 2, 1e-10);
    }
}

static void test_statics_and_resonance(void **state)
{
    (void)state;
    struct felds_sec_model m = two_dof(2e-4);
    double mag, phase, f[2], xi[2];
    felds_sec_transmissibility(&m, 1, 0.0, &mag, &phase);
    assert_rel(mag, 1.0, 1e-14); /* all the force goes through the cells */
    assert_abs(phase, 0, 1e-14);
    felds_sec_modes(&m, f, xi, NULL);
    double at_mode, below;
    felds_sec_transmissibility(&m, 1, f[0], &at_mode, &phase);
    felds_sec_transmissibility(&m, 1, 0.5 * f[0], &below, &phase);
    assert_true(at_mode > 3 * below);
}

static void test_model_from_experiment(void **state)
{
    (void)state;
    struct felds_config cfg;
    struct felds_error err;
    assert_int_equal(felds_config_default(&cfg, &err), FELDS_OK);
    struct felds_sec_model alone, docked;
    assert_int_equal(felds_sec_model_from_config(&cfg, 0, &alone, &err), FELDS_OK);
    assert_int_equal(felds_sec_model_from_config(&cfg, 1, &docked, &err), FELDS_OK);
    assert_rel(alone.m[1], 2.28, 1e-15);
    assert_rel(docked.m[1], 2.28 + 0.218, 1e-15);
    /* 3 cells of 3 kg at 0.4 mm: 3 g0 3 / 0.0004 */
    assert_rel(alone.cell_stiffness, 3 * 3 * FELDS_G0 / 0.0004, 1e-14);
    assert_rel(alone.c[1][1], 3 * 2 * 0.05 * sqrt(2.28 * 25000), 1e-14);
    double fa[2], fd[2], xi[2];
    felds_sec_modes(&alone, fa, xi, NULL);
    felds_sec_modes(&docked, fd, xi, NULL);
    assert_true(fd[0] < fa[0]); /* the docked probe lowers the first mode */
    cfg.sec.dampers.stiffness = NAN;
    assert_int_equal(felds_sec_model_from_config(&cfg, 0, &alone, &err), FELDS_ERR_MISSING);
    assert_string_equal(err.key, "sec.dampers.stiffness");
}

/* §4.2.1: 10 V x 2 mV/V = 20 mV at 3 kg, amplified to 10 V (gain 500); a 16-bit ADC over
 * +-10 V steps by 20/65536 V = 0.305 mV ("0.31 mV"), which is 3 kg x 0.305 mV / 10 V. */
/* The rocking: n springs k at radius r tilt-stiffen by n k r^2 / 2; with the dampers made
 * rigid the plate and magnet rock as one body of their summed inertia on the cells,
 * w^2 = (3/2) k_c r_c^2 / (I1 + I2); the default inertias are a disc and a cylinder. */
static void test_rocking(void **state)
{
    (void)state;
    struct felds_config cfg;
    struct felds_error err;
    assert_int_equal(felds_config_default(&cfg, &err), FELDS_OK);
    assert_int_equal(felds_config_finish(&cfg, &err), FELDS_OK);
    struct felds_sec_model m;
    assert_int_equal(felds_sec_rocking_from_config(&cfg, 0, &m, &err), FELDS_OK);
    double rc = cfg.sec.load_cells.radius, rd = cfg.sec.dampers.radius;
    double kc = 1.5 * cfg.sec.load_cells.stiffness * rc * rc, kd = 1.5 * cfg.sec.dampers.stiffness * rd * rd;
    assert_rel(m.k[0][0], kc + kd, 1e-12);
    assert_rel(m.k[1][1], kd, 1e-12);
    assert_rel(m.m[0], cfg.sec.structure_mass * rc * rc / 4, 1e-12);
    double a = cfg.magnet.core.radius, L = cfg.magnet.core.height;
    assert_rel(m.m[1], cfg.sec.magnet_mass * (3 * a * a + L * L) / 12, 1e-12);
    /* the modes are those of the 2 x 2 problem's closed form (without damping) */
    cfg.sec.dampers.damping_ratio = 0;
    assert_int_equal(felds_sec_rocking_from_config(&cfg, 0, &m, &err), FELDS_OK);
    double f[2], xi[2], w[2];
    assert_int_equal(felds_sec_modes(&m, f, xi, &err), FELDS_OK);
    closed_form(&m, w);
    assert_rel(2 * FELDS_PI * f[0], w[0], 1e-10);
    assert_rel(2 * FELDS_PI * f[1], w[1], 1e-10);
    /* rigid dampers: one body on the cells */
    cfg.sec.dampers.stiffness = 1e13;
    cfg.sec.structure_inertia = 4e-4, cfg.sec.magnet_inertia = 1.5e-3;
    assert_int_equal(felds_sec_rocking_from_config(&cfg, 0, &m, &err), FELDS_OK);
    assert_int_equal(felds_sec_modes(&m, f, xi, &err), FELDS_OK);
    assert_rel(2 * FELDS_PI * f[0], sqrt(kc / (4e-4 + 1.5e-3)), 1e-5);
    /* the docked probe adds m d^2 to the magnet */
    struct felds_sec_model docked;
    assert_int_equal(felds_sec_rocking_from_config(&cfg, 1, &docked, &err), FELDS_OK);
    double d = 0.5 * L + cfg.probe.radius;
    assert_rel(docked.m[1], 1.5e-3 + cfg.probe.mass * d * d, 1e-12);
    /* without the radii there is no rocking model, and the key says why */
    cfg.sec.dampers.radius = NAN;
    assert_int_equal(felds_sec_rocking_from_config(&cfg, 0, &m, &err), FELDS_ERR_MISSING);
    assert_string_equal(err.key, "sec.dampers.radius");
}

static void test_measurement_chain(void **state)
{
    (void)state;
    struct felds_config cfg;
    struct felds_error err;
    assert_int_equal(felds_config_default(&cfg, &err), FELDS_OK);
    struct felds_cell_chain ch;
    assert_int_equal(felds_cell_chain_from_config(&cfg, &ch, &err), FELDS_OK);
    assert_rel(ch.gain, 500, 1e-14);
    assert_rel(ch.lsb, 20.0 / 65536, 1e-15);
    assert_abs(ch.lsb, 0.31e-3, 0.006e-3);
    assert_rel(ch.resolution, 3.0 * (20.0 / 65536) / 10.0, 1e-15);
    /* 1 kg on a cell reads 10/3 V to within half a step; beyond the range it clips */
    assert_abs(felds_cell_record(&cfg, &ch, FELDS_G0), 10.0 / 3.0, ch.lsb / 2);
    assert_rel(felds_cell_record(&cfg, &ch, -100.0), -10.0, 1e-15);
    cfg.load_cells.adc_bits = 0;
    assert_int_equal(felds_cell_chain_from_config(&cfg, &ch, &err), FELDS_ERR_MISSING);
    assert_string_equal(err.key, "load_cells.adc_bits");
}

struct impulse {
    double sum, dt;
};

static void accumulate(double t, double f, void *user)
{
    (void)t;
    struct impulse *i = user;
    i->sum += f * i->dt;
}

/* The 1 g preload carries the weight; after an impact on a SEC at rest in microgravity the
 * cells, once the motion has died away, have passed on exactly the probe's momentum. */
static void test_drop_simulation(void **state)
{
    (void)state;
    struct felds_config cfg;
    struct felds_error err;
    assert_int_equal(felds_config_default(&cfg, &err), FELDS_OK);
    struct felds_sec_result r;
    struct felds_sec_drop drop = {1.0, 1.5, 2.0, FELDS_G0, 0.4, 0.0, 1000, 0, 0};
    assert_int_equal(felds_sec_simulate(&cfg, &drop, NULL, NULL, &r, &err), FELDS_OK);
    assert_rel(3 * r.preload, (0.41 + 2.28) * FELDS_G0, 1e-12);
    assert_true(r.damping_time > 0.1 && r.damping_time < 0.5);
    struct felds_sec_drop hit = {0.0, 0.0, 4.0, 0.0, 0.4, 0.0, 20000, 0, 0};
    struct impulse imp = {0, 1.0 / 20000};
    cfg.sec.contact.stiffness = cfg.sec.contact.damping = NAN; /* the probe sticks at once */
    assert_int_equal(felds_sec_simulate(&cfg, &hit, accumulate, &imp, &r, &err), FELDS_OK);
    /* the probe moves up (-z): the cells feel it as compression, negative tension */
    assert_rel(-3 * imp.sum, 0.218 * 0.4, 2e-3);
    /* with a contact and no pull the probe bounces off */
    cfg.sec.contact.stiffness = 1e6, cfg.sec.contact.damping = 0;
    assert_int_equal(felds_sec_simulate(&cfg, &hit, NULL, NULL, &r, &err), FELDS_OK);
    assert_true(r.bounce_gap > 0.1);
    /* the deceleration drives the cells onto their end stops: the reading holds at full scale */
    struct felds_sec_drop brake = {0.0, 0.0, 0.5, 0.0, 0.0, 0.0, 1000, 50 * FELDS_G0, 0.3};
    assert_int_equal(felds_sec_simulate(&cfg, &brake, NULL, NULL, &r, &err), FELDS_OK);
    assert_int_equal(r.samples, 801);
    /* a probe that never arrives: the cells ring from the release only */
    struct felds_sec_drop none = {0.5, NAN, 1.5, FELDS_G0, NAN, NAN, 1000, 0, 0};
    assert_int_equal(felds_sec_simulate(&cfg, &none, NULL, NULL, &r, &err), FELDS_OK);
    assert_true(r.bounce_gap == 0 && r.peak_cell_force <= r.preload * (1 + 1e-12));
    hit.t_end = -1;
    assert_int_equal(felds_sec_simulate(&cfg, &hit, NULL, NULL, &r, &err), FELDS_ERR_INVALID);
}

/* A SEC of free masses (no springs): the impact conserves momentum, and the probe and magnet
 * part with their relative speed reversed by the restitution of a contact that only pushes,
 * for their reduced mass mu (docs/impact.md): the push k x + c x' ends at the phase
 * theta* = pi - atan(2 xi sqrt(1 - xi^2) / (1 - 2 xi^2)) of the damped oscillation, where the
 * relative speed is v e^(-xi theta* / sqrt(1 - xi^2)) (cos theta* - xi sin theta* /
 * sqrt(1 - xi^2)); after it they drift apart, x* / |x'*| more to part. */
static void test_recoiling_impact(void **state)
{
    (void)state;
    struct felds_sec_model free_masses = {.n = 2, .m = {0.41, 2.28}};
    const double m3 = 0.218, k3 = 5.6e7, c3 = 1500, v_in = -0.97;
    struct felds_sec_state s = {{0, 0}, {0, 0.01}};
    double v3 = v_in, duration;
    int stuck;
    struct felds_error err;
    assert_int_equal(felds_sec_contact(&free_masses, m3, k3, c3, 0, &s, &v3, &duration, &stuck,
                                       &err),
                     FELDS_OK);
    assert_false(stuck);
    double before = m3 * v_in + 2.28 * 0.01, after = m3 * v3 + 2.28 * s.v[1] + 0.41 * s.v[0];
    assert_abs(after, before, 1e-12);
    double mu = m3 * 2.28 / (m3 + 2.28), xi = c3 / (2 * sqrt(k3 * mu)), sq = sqrt(1 - xi * xi);
    double theta = FELDS_PI - atan(2 * xi * sq / (1 - 2 * xi * xi)), decay = exp(-xi * theta / sq);
    double e = -decay * (cos(theta) - xi / sq * sin(theta)), wd = sqrt(k3 / mu) * sq;
    assert_true(e > exp(-FELDS_PI * xi / sq)); /* more than the linear law's, which also pulls */
    assert_rel((v3 - s.v[1]) / (v_in - 0.01), -e, 1e-7);
    /* to the parting, which is found to 1e-15 of a step */
    double x_star = decay * sin(theta) / wd, t_star = theta / wd;
    assert_rel(duration, t_star + x_star / e, 1e-8);
    /* the kinetic energy lost is the contact's: (1 - e^2) of the relative motion's */
    double lost = 0.5 * mu * (v_in - 0.01) * (v_in - 0.01) * (1 - e * e);
    double ke0 = 0.5 * m3 * v_in * v_in + 0.5 * 2.28 * 0.01 * 0.01;
    double ke1 = 0.5 * m3 * v3 * v3 + 0.5 * 2.28 * s.v[1] * s.v[1];
    assert_rel(ke0 - ke1, lost, 1e-7);
    /* a pull that a slow probe cannot break away from keeps it on the face */
    struct felds_sec_state rest = {{0, 0}, {0, 0}};
    v3 = -0.01;
    assert_int_equal(felds_sec_contact(&free_masses, m3, k3, c3, 20, &rest, &v3, &duration,
                                       &stuck, &err),
                     FELDS_OK);
    assert_true(stuck);
    assert_int_equal(felds_sec_contact(&free_masses, m3, 0, c3, 0, &rest, &v3, &duration,
                                       &stuck, &err),
                     FELDS_ERR_INVALID);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_undamped_modes),        cmocka_unit_test(test_proportional_damping),
        cmocka_unit_test(test_statics_and_resonance), cmocka_unit_test(test_model_from_experiment),
        cmocka_unit_test(test_measurement_chain),     cmocka_unit_test(test_drop_simulation),
        cmocka_unit_test(test_recoiling_impact),      cmocka_unit_test(test_rocking),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
