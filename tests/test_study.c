/* Studies: Wilson's interval against hand values, the sweep's grid order, the Monte Carlo's
 * draws against their laws' moments, the typed setter and the drop's precedence, and a small
 * study flown on one thread and on two with the same tally (and the same runs, in order). */
#include "felds_test.h"

#include "felds/config.h"
#include "felds/study.h"

#include <string.h>

static void test_wilson_interval(void **state)
{
    (void)state;
    double ci[2];
    /* k = 5 of n = 10 at 95 %: centre 0.5, half-width z sqrt(1/40 + z^2/400) / (1 + z^2/10) */
    double z = 1.959963984540054, half = z * sqrt(0.025 + z * z / 400) / (1 + z * z / 10);
    felds_wilson_interval(5, 10, 0.95, ci);
    assert_rel(ci[0], 0.5 - half, 1e-14);
    assert_rel(ci[1], 0.5 + half, 1e-14);
    assert_rel(ci[0], 0.2365931, 1e-6); /* the textbook figure */
    felds_wilson_interval(10, 10, 0.95, ci);
    assert_abs(ci[1], 1.0, 0);
    assert_rel(ci[0], 1 / (1 + z * z / 10), 1e-14);
    felds_wilson_interval(40, 40, 0.95, ci); /* all of them: the upper bound is 1 exactly */
    assert_abs(ci[1], 1.0, 0);
    felds_wilson_interval(0, 40, 0.95, ci);
    assert_abs(ci[0], 0.0, 0);
    assert_rel(ci[1], (z * z / 40) / (1 + z * z / 40), 1e-14);
}

static void test_axes_and_grid(void **state)
{
    (void)state;
    struct felds_study s = {0};
    assert_int_equal(felds_study_axis_parse("gun.distance=0.1:0.3:3", 0, &s.axes[0], NULL),
                     FELDS_OK);
    assert_int_equal(felds_study_axis_parse("probe.mass=0.1:0.2:2", 0, &s.axes[1], NULL),
                     FELDS_OK);
    s.naxes = 2;
    long n;
    assert_int_equal(felds_sweep_size(&s, &n, NULL), FELDS_OK);
    assert_int_equal(n, 6);
    double v[2];
    felds_sweep_values(&s, 3, v); /* the last axis varies fastest: (1, 1) */
    assert_rel(v[0], 0.2, 1e-15);
    assert_rel(v[1], 0.2, 1e-15);
    struct felds_study_axis bad;
    assert_int_equal(felds_study_axis_parse("gun.distance=0.1:0.3:3x", 0, &bad, NULL),
                     FELDS_ERR_INVALID);
    assert_int_equal(felds_study_axis_parse("gun.speed=normal:0.3:-1", 1, &bad, NULL),
                     FELDS_ERR_INVALID);
    for (int i = 0; i < 5; i++) /* 8192^5 flights must not overflow into a small count */
        s.axes[i] = (struct felds_study_axis){"gun.distance", FELDS_LAW_GRID, 0.1, 0.3, 8192};
    s.naxes = 5;
    assert_int_equal(felds_sweep_size(&s, &n, NULL), FELDS_ERR_RANGE);
}

static void test_draws(void **state)
{
    (void)state;
    struct felds_study s = {.naxes = 2, .seed = 42};
    assert_int_equal(felds_study_axis_parse("gun.speed=normal:0.3:0.01", 1, &s.axes[0], NULL),
                     FELDS_OK);
    assert_int_equal(felds_study_axis_parse("probe.mass=uniform:0.1:0.3", 1, &s.axes[1], NULL),
                     FELDS_OK);
    enum { N = 20000 };
    double sum[2] = {0}, sq[2] = {0}, v[2], w[2];
    for (int i = 0; i < N; i++) {
        felds_montecarlo_draw(&s, i, v);
        for (int k = 0; k < 2; k++)
            sum[k] += v[k], sq[k] += v[k] * v[k];
        assert_true(v[1] >= 0.1 && v[1] <= 0.3);
    }
    double m0 = sum[0] / N, m1 = sum[1] / N;
    assert_abs(m0, 0.3, 5 * 0.01 / sqrt(N));                    /* 5 sigma of the mean */
    assert_rel(sqrt(sq[0] / N - m0 * m0), 0.01, 5 / sqrt(2.0 * N)); /* and of the sd */
    assert_abs(m1, 0.2, 5 * 0.2 / sqrt(12.0 * N));
    felds_montecarlo_draw(&s, 17, v); /* a function of the index alone */
    felds_montecarlo_draw(&s, 18, w);
    felds_montecarlo_draw(&s, 17, w);
    assert_true(v[0] == w[0] && v[1] == w[1]);
}

static void test_set_number_and_drop(void **state)
{
    (void)state;
    struct felds_config cfg;
    assert_int_equal(felds_config_default(&cfg, NULL), FELDS_OK);
    assert_int_equal(felds_config_set_number(&cfg, "gun.distance", 0.25, NULL), FELDS_OK);
    assert_true(cfg.gun.distance == 0.25);
    assert_int_equal(felds_config_set_number(&cfg, "magnet.coil.turns", 1200, NULL), FELDS_OK);
    assert_int_equal(cfg.magnet.coil.turns, 1200);
    struct felds_error err;
    assert_int_equal(felds_config_set_number(&cfg, "magnet.coil.turns", 12.5, &err),
                     FELDS_ERR_TYPE);
    assert_string_equal(err.key, "magnet.coil.turns");
    assert_int_equal(felds_config_set_number(&cfg, "magnet.model", 1, NULL), FELDS_ERR_TYPE);
    assert_int_equal(felds_config_set_number(&cfg, "gun.nope", 1, NULL), FELDS_ERR_UNKNOWN_KEY);
    /* drop 5 of Table 4.1: 41 cm, 2.5 deg; then an override beats the drop */
    assert_int_equal(felds_config_apply_drop(&cfg, "drop5", NULL), FELDS_OK);
    assert_rel(cfg.gun.distance, 0.41, 1e-15);
    assert_rel(cfg.gun.misalignment, 2.5 * 3.14159265358979323846 / 180, 1e-15);
    assert_true(isnan(cfg.gun.speed));
    /* its thread release, its jam and its friction (the file's are drop 1's) */
    assert_int_equal(cfg.gun.release, FELDS_RELEASE_THREAD);
    assert_int_equal(cfg.tether.jam.active, 1);
    assert_rel(cfg.tether.friction, 6e-3, 1e-15);
    assert_rel(cfg.tether.friction_time, 1.0, 1e-15);
    assert_int_equal(felds_config_set(&cfg, "gun.distance=30 cm", NULL), FELDS_OK);
    assert_rel(cfg.gun.distance, 0.30, 1e-15);
    assert_int_equal(felds_config_set(&cfg, "tether.friction=2 mN", NULL), FELDS_OK);
    assert_rel(cfg.tether.friction, 2e-3, 1e-15);
    assert_int_equal(felds_config_apply_drop(&cfg, "drop9", &err), FELDS_ERR_INVALID);
}

struct seen {
    long n, order_ok;
    double launch[64], impact[64];
};

static void on_run(long i, const double *v, const struct felds_flight_result *r, void *user)
{
    struct seen *s = user;
    s->order_ok += i == s->n;
    s->launch[s->n] = v[0], s->impact[s->n++] = r->impact_speed;
}

/* The built-in drop 1 (with the bare coil) launched at a speed drawn uniformly from 0.1 to 0.8 m/s, on one thread. */
static struct felds_study launch_study(struct felds_config *cfg, long runs)
{
    assert_int_equal(felds_config_default(cfg, NULL), FELDS_OK);
    /* the bare coil: its exact force, no FEM to wait for */
    assert_int_equal(felds_config_set(cfg, "magnet.model=coil", NULL), FELDS_OK);
    assert_int_equal(felds_config_finish(cfg, NULL), FELDS_OK);
    struct felds_study s = {.naxes = 1, .runs = runs, .seed = 3, .rtol = 1e-6, .threads = 1};
    assert_int_equal(felds_study_axis_parse("gun.speed=uniform:0.1:0.8", 1, &s.axes[0], NULL),
                     FELDS_OK);
    return s;
}

static void test_threads_agree(void **state)
{
    (void)state;
    struct felds_config cfg;
    struct felds_study s = launch_study(&cfg, 40);
    struct seen one = {0}, two = {0};
    struct felds_study_hooks h1 = {on_run, NULL, NULL, NULL, &one, NULL}, h2 = h1;
    h2.user = &two;
    struct felds_study_tally t1, t2;
    assert_int_equal(felds_study_run(&cfg, &s, 1, NULL, NULL, &h1, &t1, NULL), FELDS_OK);
    s.threads = 2;
    assert_int_equal(felds_study_run(&cfg, &s, 1, NULL, NULL, &h2, &t2, NULL), FELDS_OK);
    assert_int_equal(t1.done, 40);
    assert_int_equal(one.order_ok, 40);
    assert_int_equal(two.order_ok, 40);
    assert_memory_equal(t1.count, t2.count, sizeof t1.count);
    assert_memory_equal(one.launch, two.launch, sizeof one.launch);
    assert_memory_equal(one.impact, two.impact, sizeof one.impact);
    /* fast launches escape, slow ones dock: both outcomes occur in this range */
    assert_true(t1.count[FELDS_DOCKED] > 0 && t1.count[FELDS_ESCAPED] > 0);
    assert_rel(t1.p_docked, (double)t1.count[FELDS_DOCKED] / 40, 1e-15);
}

static void test_interrupt(void **state)
{
    (void)state;
    struct felds_config cfg;
    struct felds_study s = launch_study(&cfg, 100);
    volatile sig_atomic_t stop = 1; /* set before the first batch: it alone is flown */
    struct felds_study_hooks h = {NULL, NULL, &stop, NULL, NULL, NULL};
    struct felds_study_tally t;
    assert_int_equal(felds_study_run(&cfg, &s, 1, NULL, NULL, &h, &t, NULL),
                     FELDS_ERR_INTERRUPTED);
    assert_int_equal(t.done, 16); /* the first batch's size */
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_wilson_interval),  cmocka_unit_test(test_axes_and_grid),
        cmocka_unit_test(test_draws),            cmocka_unit_test(test_set_number_and_drop),
        cmocka_unit_test(test_threads_agree),    cmocka_unit_test(test_interrupt),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
