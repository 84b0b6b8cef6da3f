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
    assert_rel(alone.c[1][1], 3 * 2 * cfg.sec.dampers.damping_ratio * sqrt(2.28 * 25000), 1e-14);
    assert_rel(docked.c[1][1], alone.c[1][1], 1e-15); /* the rubber is the same when docked */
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

/* The two rigid bodies: with the magnet on the axis they decouple into the axial model's
 * heave and the rocking model's tilt, each rocking mode twice; off the axis the first heave
 * mode tilts too and the rocking about the other axis stays as it was. */
static void test_body_modes(void **state)
{
    (void)state;
    struct felds_config cfg;
    struct felds_error err;
    assert_int_equal(felds_config_default(&cfg, &err), FELDS_OK);
    assert_int_equal(felds_config_finish(&cfg, &err), FELDS_OK);
    static const double on_axis[2] = {0, 0};
    for (int docked = 0; docked < 2; docked++) {
        cfg.sec.magnet_offset[0] = cfg.sec.magnet_offset[1] = 0;
        struct felds_sec_body b;
        struct felds_sec_model axial, rock;
        double f[6], xi[6], tilt[6], fa[2], xa[2], fr[2], xr[2];
        assert_int_equal(felds_sec_body_from_config(&cfg, docked, on_axis, &b, &err), FELDS_OK);
        assert_true(b.tilting && b.cells == 3);
        assert_int_equal(felds_sec_body_modes(&b, f, xi, tilt, &err), FELDS_OK);
        assert_int_equal(felds_sec_model_from_config(&cfg, docked, &axial, &err), FELDS_OK);
        assert_int_equal(felds_sec_rocking_from_config(&cfg, docked, &rock, &err), FELDS_OK);
        assert_int_equal(felds_sec_modes(&axial, fa, xa, &err), FELDS_OK);
        assert_int_equal(felds_sec_modes(&rock, fr, xr, &err), FELDS_OK);
        /* ascending: heave 1, rocking 1 twice, heave 2, rocking 2 twice (the built-in SEC) */
        const double want[6] = {fa[0], fr[0], fr[0], fa[1], fr[1], fr[1]};
        const double want_xi[6] = {xa[0], xr[0], xr[0], xa[1], xr[1], xr[1]};
        const int tilts[6] = {0, 1, 1, 0, 1, 1};
        for (int i = 0; i < 6; i++) {
            assert_rel(f[i], want[i], 1e-9);
            assert_rel(xi[i], want_xi[i], 1e-8);
            assert_abs(tilt[i], tilts[i], 1e-9);
        }
        /* 3 mm off along x: the rocking about x (y untouched) keeps its frequency */
        cfg.sec.magnet_offset[0] = 3e-3;
        double g[6], gx[6], gt[6];
        assert_int_equal(felds_sec_body_from_config(&cfg, docked, on_axis, &b, &err), FELDS_OK);
        assert_int_equal(felds_sec_body_modes(&b, g, gx, gt, &err), FELDS_OK);
        assert_true(g[0] < f[0] && gt[0] > 0.01 && gt[0] < 0.5); /* heave, tilting a little */
        int kept = 0;
        for (int i = 0; i < 6; i++)
            kept += fabs(g[i] - fr[0]) < 1e-9 * fr[0];
        assert_int_equal(kept, 1);
    }
    /* a magnet whose centre of mass is beyond the dampers is refused by its key */
    struct felds_sec_body b;
    cfg.sec.magnet_offset[0] = 0.05;
    assert_int_equal(felds_sec_body_from_config(&cfg, 0, on_axis, &b, &err), FELDS_ERR_RANGE);
    assert_string_equal(err.key, "sec.magnet_offset.x");
    /* without the radii the bodies only heave, and have no tilting modes to give */
    cfg.sec.magnet_offset[0] = 0;
    cfg.sec.load_cells.radius = NAN;
    double f[6], xi[6], tilt[6];
    assert_int_equal(felds_sec_body_from_config(&cfg, 0, on_axis, &b, &err), FELDS_OK);
    assert_false(b.tilting);
    assert_int_equal(felds_sec_body_modes(&b, f, xi, tilt, &err), FELDS_ERR_INVALID);
}

/* The cells' forces sample by sample, and what they add up to: the impulse sum F dt, and
 * the moment impulse sum F x dt, sum F y dt; the first sample kept. */
struct cell_sums {
    double dt, impulse, moment[2], first[FELDS_SEC_MAX_CELLS], worst_pattern;
    double (*at)[2];
    int n;
};

static void sum_cells(double t, const double *f, int cells, void *user)
{
    (void)t;
    struct cell_sums *c = user;
    double mean = 0;
    for (int k = 0; k < cells; k++) {
        if (c->n == 0)
            c->first[k] = f[k];
        c->impulse += f[k] * c->dt;
        c->moment[0] += f[k] * c->at[k][0] * c->dt;
        c->moment[1] += f[k] * c->at[k][1] * c->dt;
        mean += f[k] / cells;
    }
    /* an impact on the x axis tilts about y only: cell k rocks as cos of its angle, so cells
     * 2 and 3 (at 120 and 240 degrees) each do minus half of cell 1 */
    double r1 = f[0] - mean;
    c->worst_pattern = fmax(c->worst_pattern, fabs(f[1] - mean + 0.5 * r1));
    c->worst_pattern = fmax(c->worst_pattern, fabs(f[2] - mean + 0.5 * r1));
    c->n++;
}

/* In 1 g the cells carry the weight and its moment about the axis (the magnet's off it);
 * after an impact off the axis on a SEC at rest in microgravity, once the motion has died
 * away, the cells have passed on the probe's momentum and its moment about the axis, and
 * the cells' pattern is the tilt's about the one axis. */
static void test_rocking_drop(void **state)
{
    (void)state;
    struct felds_config cfg;
    struct felds_error err;
    assert_int_equal(felds_config_default(&cfg, &err), FELDS_OK);
    assert_int_equal(felds_config_finish(&cfg, &err), FELDS_OK);
    struct felds_sec_body b;
    static const double on_axis[2] = {0, 0};
    assert_int_equal(felds_sec_body_from_config(&cfg, 0, on_axis, &b, &err), FELDS_OK);
    struct felds_sec_result r;
    /* statics: sum F = (m1 + m2) g, sum F x = m2 g d */
    struct felds_sec_drop still = {0.5, NAN, 1.0, FELDS_G0, NAN, NAN, 1000, 0, 0, {0, 0}};
    struct cell_sums c = {.dt = 1e-3, .at = b.cell_at};
    assert_int_equal(felds_sec_simulate(&cfg, &still, sum_cells, &c, &r, &err), FELDS_OK);
    double total = 0, moment = 0;
    for (int k = 0; k < 3; k++)
        total += c.first[k], moment += c.first[k] * b.cell_at[k][0];
    double m1 = cfg.sec.structure_mass, m2 = cfg.sec.magnet_mass, d = cfg.sec.magnet_offset[0];
    assert_true(d > 0);
    assert_rel(total, (m1 + m2) * FELDS_G0, 1e-9);
    assert_rel(moment, m2 * FELDS_G0 * d, 1e-6);
    assert_true(c.first[0] > c.first[1]); /* cell 1 stands on the side of the offset */
    /* an impact 8 mm off the axis, the probe sticking at once, the magnet on the axis */
    cfg.sec.magnet_offset[0] = 0;
    cfg.sec.contact.stiffness = cfg.sec.contact.damping = NAN;
    struct felds_sec_drop hit = {0.0, 0.0, 6.0, 0.0, 0.4, 0.0, 20000, 0, 0, {8e-3, 0}};
    struct cell_sums h = {.dt = 1.0 / 20000, .at = b.cell_at};
    assert_int_equal(felds_sec_simulate(&cfg, &hit, sum_cells, &h, &r, &err), FELDS_OK);
    double p = cfg.probe.mass * 0.4; /* moving up: compression, negative tension */
    assert_rel(-h.impulse, p, 2e-3);
    assert_rel(-h.moment[0], p * 8e-3, 2e-3);
    assert_abs(h.moment[1], 0, 1e-9 * p * 8e-3);
    assert_true(h.worst_pattern < 1e-9 * r.peak_cell_force);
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

static void accumulate(double t, const double *f, int cells, void *user)
{
    (void)t, (void)cells;
    struct impulse *i = user;
    i->sum += f[0] * i->dt;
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
    struct felds_sec_drop drop = {1.0, 1.5, 2.0, FELDS_G0, 0.4, 0.0, 1000, 0, 0, {0, 0}};
    assert_int_equal(felds_sec_simulate(&cfg, &drop, NULL, NULL, &r, &err), FELDS_OK);
    assert_rel(3 * r.preload, (0.41 + 2.28) * FELDS_G0, 1e-12);
    assert_true(r.damping_time > 0.1 && r.damping_time < 0.5);
    struct felds_sec_drop hit = {0.0, 0.0, 4.0, 0.0, 0.4, 0.0, 20000, 0, 0, {0, 0}};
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
    struct felds_sec_drop brake = {0.0, 0.0, 0.5, 0.0, 0.0, 0.0, 1000, 50 * FELDS_G0, 0.3, {0, 0}};
    assert_int_equal(felds_sec_simulate(&cfg, &brake, NULL, NULL, &r, &err), FELDS_OK);
    assert_int_equal(r.samples, 801);
    /* a probe that never arrives: the cells ring from the release only (the magnet on the
     * axis: no rocking adds to the heave) */
    cfg.sec.magnet_offset[0] = 0;
    struct felds_sec_drop none = {0.5, NAN, 1.5, FELDS_G0, NAN, NAN, 1000, 0, 0, {0, 0}};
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
        cmocka_unit_test(test_body_modes),            cmocka_unit_test(test_rocking_drop),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
