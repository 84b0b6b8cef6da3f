/* The flight fitted to paths of known truth: a flight flown with other values and sampled
 * with noise of known size gives them back within their standard errors, and those errors
 * are the scatter's over many noises; a value the path cannot show is flagged; a friction
 * curve and the launch on the path's clock come back from noiseless paths; bad requests are refused. */
#define _POSIX_C_SOURCE 200809L
#include "felds_test.h"

#include "felds/config.h"
#include "felds/constants.h"
#include "felds/fit.h"
#include "felds/flight.h"
#include "felds/ode.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static struct felds_config cfg;

/* The bare coil (exact on the axis, a table off it) and drop 1's launch and tether. */
static struct felds_flight setup(const char *const *sets, int off_axis)
{
    static const char *const base[] = {"magnet.model=coil", "gun.speed=0.2",
                                       "tether.friction=10mN", "tether.friction_time=0.4s",
                                       NULL};
    struct felds_error err;
    felds_error_clear(&err);
    if (felds_config_default(&cfg, &err) != FELDS_OK)
        fail_msg("%s", err.message);
    for (int i = 0; base[i]; i++)
        if (felds_config_set(&cfg, base[i], &err) != FELDS_OK)
            fail_msg("%s: %s", base[i], err.message);
    for (int i = 0; sets && sets[i]; i++)
        if (felds_config_set(&cfg, sets[i], &err) != FELDS_OK)
            fail_msg("%s: %s", sets[i], err.message);
    if (felds_config_finish(&cfg, &err) != FELDS_OK)
        fail_msg("%s: %s", err.key, err.message);
    struct felds_flight f;
    if ((off_axis ? felds_flight_from_config_off_axis(&cfg, NULL, &f, &err)
                  : felds_flight_from_config(&cfg, NULL, &f, &err)) != FELDS_OK)
        fail_msg("%s: %s", err.key, err.message);
    return f;
}

/* Gaussian noise by Box-Muller on a small deterministic generator. */
static double gauss(unsigned long long *s)
{
    *s = *s * 6364136223846793005ull + 1442695040888963407ull;
    double u1 = ((*s >> 11) + 0.5) / 9007199254740992.0;
    *s = *s * 6364136223846793005ull + 1442695040888963407ull;
    double u2 = ((*s >> 11) + 0.5) / 9007199254740992.0;
    return sqrt(-2 * log(u1)) * cos(2 * FELDS_PI * u2);
}

/* A flight's path sampled every ms from `launch` on the path's clock, with noise. */
struct path {
    long n;
    double t[4000], xyz[3 * 4000];
    double launch, sigma;
    unsigned long long seed;
};

static void sample(const struct felds_ode_dense *d, void *user)
{
    struct path *p = user;
    while (p->n < 4000 && 1e-3 * p->n <= d->t_stop) {
        double y[FELDS_ODE_MAX_DIM];
        felds_ode_dense_eval(d, 1e-3 * p->n, y);
        p->t[p->n] = p->launch + 1e-3 * p->n;
        for (int k = 0; k < 3; k++)
            p->xyz[3 * p->n + k] = y[k] + p->sigma * gauss(&p->seed);
        p->n++;
    }
}

static void fly_path(const struct felds_flight *truth, struct path *p)
{
    struct felds_flight_result r;
    struct felds_error err;
    p->n = 0;
    if (felds_fly(truth, 1e-11, sample, p, &r, &err) != FELDS_OK)
        fail_msg("%s", err.message);
}

static struct felds_fit_result fit(const struct felds_flight *model, const struct path *p,
                                   unsigned free, double launch)
{
    struct felds_fit_options o = {.free = free, .launch_time = launch, .t_first = NAN,
                                  .t_last = NAN};
    struct felds_fit_result r;
    struct felds_error err;
    felds_error_clear(&err);
    if (felds_fit_flight(model, p->t, p->xyz, p->n, &o, &r, &err) != FELDS_OK)
        fail_msg("%s", err.message);
    return r;
}

#define BIT(k) (1u << FELDS_FIT_##k)

/* Drop 1 as the thesis found it: the pull 1.33 times the model's, 6 mN of friction, launched
 * 2 mrad aside from 1 mm off the axis, seen to 0.1 mm. */
static void test_recovers_truth(void **state)
{
    (void)state;
    const char *truth_sets[] = {"magnet.force_scale=1.33", "tether.friction=6mN",
                                "gun.speed=0.21", "gun.misalignment=2mrad", "gun.offset_x=1mm",
                                NULL};
    struct felds_flight truth = setup(truth_sets, 0), model = setup(NULL, 1);
    static struct path p;
    const unsigned free = BIT(SCALE) | BIT(FRICTION) | BIT(SPEED) | BIT(TILT_X) | BIT(OFFSET_X);
    const double expected[5] = {1.33, 6e-3, 0.21, 2e-3, 1e-3};
    enum { SEEDS = 8 };
    double chi2[5] = {0};
    for (int s = 0; s < SEEDS; s++) {
        p.sigma = 1e-4, p.seed = 17 + 1000 * (unsigned long long)s, p.launch = 0;
        fly_path(&truth, &p);
        struct felds_fit_result r = fit(&model, &p, free, 0.0);
        assert_int_equal(r.count, 5);
        assert_true(r.converged);
        assert_rel(r.rms_residual, 1e-4, 0.05); /* the noise, no more */
        for (int i = 0; i < 5; i++) {
            const struct felds_fit_value *v = &r.values[i];
            assert_true(v->identifiable);
            double z = (v->value - expected[i]) / v->error;
            if (fabs(z) > 4)
                fail_msg("%s = %.8g, truth %.8g, %.1f standard errors off", v->name, v->value,
                         expected[i], z);
            chi2[i] += z * z;
        }
        assert_int_equal(r.flight.outcome, FELDS_DOCKED);
        felds_fit_result_free(&r);
    }
    /* the standard errors are the scatter's: the mean square of 8 z's lies between
     * chi^2(8)/8's 0.5 % and 99 % points, 0.17 and 2.5 */
    for (int i = 0; i < 5; i++)
        if (!(chi2[i] / SEEDS > 0.17 && chi2[i] / SEEDS < 2.5))
            fail_msg("value %d: mean z^2 = %.3g over %d noises", i, chi2[i] / SEEDS, SEEDS);
    felds_flight_free(&truth), felds_flight_free(&model);
}

/* Along the axis the lateral friction never acts: the fit must say so, not make it up. */
static void test_flags_what_the_path_cannot_show(void **state)
{
    (void)state;
    struct felds_flight model = setup(NULL, 0);
    static struct path p;
    p.sigma = 0, p.launch = 0;
    fly_path(&model, &p);
    struct felds_fit_result r = fit(&model, &p, BIT(SCALE) | BIT(LATERAL_FRICTION), 0.0);
    assert_string_equal(r.values[1].name, "lateral_friction");
    assert_false(r.values[1].identifiable);
    assert_true(isnan(r.values[1].error));
    assert_true(r.values[0].identifiable);
    assert_rel(r.values[0].value, 1.0, 1e-7);
    felds_fit_result_free(&r);
    felds_flight_free(&model);
}

/* A friction that changes in time, as a stalled drop's (Fig. 5.26), flown as a curve of the
 * fit's own kind, comes back at its knots from a constant start (from the experiment's
 * 10 mN for 0.4 s and none after, the fit ends in another minimum, 34 um off). */
static void test_friction_curve(void **state)
{
    (void)state;
    const char *constant[] = {"tether.friction=6mN", "tether.friction_time=10s", NULL};
    struct felds_flight truth = setup(NULL, 0), model = setup(constant, 0);
    double kx[4] = {0, 0.5, 1.0, 1.5}, ky[4] = {4e-3, 2e-3, 8e-3, 12e-3};
    struct felds_series curve = {kx, ky, 4};
    truth.friction_in_time = &curve;
    static struct path p;
    p.sigma = 0, p.launch = 0;
    fly_path(&truth, &p);
    assert_true(p.n > 1501);
    p.n = 1501; /* to the last knot */
    struct felds_fit_options o = {.free = BIT(FRICTION_CURVE), .knots = 4, .t_first = NAN,
                                  .t_last = NAN};
    struct felds_fit_result r;
    struct felds_error err;
    if (felds_fit_flight(&model, p.t, p.xyz, p.n, &o, &r, &err) != FELDS_OK)
        fail_msg("%s", err.message);
    assert_int_equal(r.count, 4);
    for (int k = 0; k < 4; k++) {
        assert_abs(r.values[k].knot_time, kx[k], 1e-12);
        assert_abs(r.values[k].value, ky[k], 1e-7);
    }
    felds_fit_result_free(&r);
    truth.friction_in_time = NULL;
    felds_flight_free(&truth), felds_flight_free(&model);
}

/* The path's clock 2 s ahead of the flight's: the launch found on it from 10 ms off. */
static void test_launch_time(void **state)
{
    (void)state;
    const char *truth_sets[] = {"magnet.force_scale=1.2", NULL};
    struct felds_flight truth = setup(truth_sets, 0), model = setup(NULL, 0);
    static struct path p;
    p.sigma = 0, p.launch = 2.0;
    fly_path(&truth, &p);
    struct felds_fit_options o = {.free = BIT(SCALE) | BIT(LAUNCH_TIME), .launch_time = 1.99,
                                  .t_first = NAN, .t_last = NAN};
    struct felds_fit_result r;
    struct felds_error err;
    if (felds_fit_flight(&model, p.t, p.xyz, p.n, &o, &r, &err) != FELDS_OK)
        fail_msg("%s", err.message);
    assert_string_equal(r.values[1].name, "launch_time");
    assert_abs(r.values[1].value, 2.0, 1e-7);
    assert_rel(r.values[0].value, 1.2, 1e-6);
    felds_fit_result_free(&r);
    felds_flight_free(&truth), felds_flight_free(&model);
}

static void test_refuses_bad_requests(void **state)
{
    (void)state;
    struct felds_flight model = setup(NULL, 0);
    static struct path p;
    p.sigma = 0, p.launch = 0;
    fly_path(&model, &p);
    struct felds_fit_result r;
    struct felds_error err;
    const struct {
        unsigned free;
        long n;
        const char *says;
    } bad[] = {{0, p.n, "a value to fit"},
               {BIT(JAM_MU), p.n, "jams"},
               {BIT(FRICTION_CURVE) | BIT(FRICTION), p.n, "replaces"},
               {BIT(SCALE) | BIT(SPEED) | BIT(FRICTION), 1, "too few"}};
    for (size_t i = 0; i < sizeof bad / sizeof *bad; i++) {
        struct felds_fit_options o = {.free = bad[i].free, .t_first = NAN, .t_last = NAN};
        felds_error_clear(&err);
        assert_int_equal(felds_fit_flight(&model, p.t, p.xyz, bad[i].n, &o, &r, &err),
                         FELDS_ERR_INVALID);
        if (!strstr(err.message, bad[i].says))
            fail_msg("'%s' does not say '%s'", err.message, bad[i].says);
    }
    assert_int_equal(felds_fit_kind_of("jam_form_time"), FELDS_FIT_JAM_FORM_TIME);
    assert_int_equal(felds_fit_kind_of("nonsense"), -1);
    felds_flight_free(&model);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_recovers_truth),
        cmocka_unit_test(test_flags_what_the_path_cannot_show),
        cmocka_unit_test(test_friction_curve),
        cmocka_unit_test(test_launch_time),
        cmocka_unit_test(test_refuses_bad_requests),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
