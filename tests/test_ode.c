/* The Dormand–Prince integrator against closed forms: decay, the harmonic oscillator's energy
 * over many periods, the dense output between steps, event times of a falling body and at a
 * jump of the right-hand side, errors measured per vector, and integration backwards. */
#include "felds_test.h"

#include "felds/ode.h"

#include <string.h>

static int decay(double t, const double *y, double *dy, void *p)
{
    (void)t, (void)p;
    dy[0] = -y[0];
    return 0;
}

static int oscillator(double t, const double *y, double *dy, void *p)
{
    (void)t;
    double w = *(const double *)p;
    dy[0] = y[1];
    dy[1] = -w * w * y[0];
    return 0;
}

static int falling(double t, const double *y, double *dy, void *p)
{
    (void)t, (void)p;
    dy[0] = y[1];
    dy[1] = -9.81;
    return 0;
}

static double ground(double t, const double *y, void *p)
{
    (void)t, (void)p;
    return y[0];
}

static double apex(double t, const double *y, void *p)
{
    (void)t, (void)p;
    return y[1];
}

static void test_decay(void **state)
{
    (void)state;
    double y[1] = {1.0};
    struct felds_ode_options o = {.rtol = 1e-11, .atol = 1e-14};
    struct felds_ode_result r;
    assert_int_equal(felds_ode_solve(decay, 1, 0.0, y, 3.0, &o, NULL, &r, NULL), FELDS_OK);
    assert_rel(y[0], exp(-3.0), 1e-10);
    assert_rel(r.t, 3.0, 0);
    assert_int_equal(r.event, -1);
    /* and back again */
    assert_int_equal(felds_ode_solve(decay, 1, 3.0, y, 0.0, &o, NULL, &r, NULL), FELDS_OK);
    assert_rel(y[0], 1.0, 1e-9);
}

/* y' = -y / (1 + t)^2, y(0) = 1: y = exp(1/(1 + t) - 1), undefined (NaN) beyond |y| = 10 as
 * a model far out of its range is: a first step long enough to leave it must shrink, not
 * repeat for ever. */
static int decay_near(double t, const double *y, double *dy, void *p)
{
    (void)p;
    dy[0] = fabs(y[0]) > 10 ? NAN : -y[0] / ((1 + t) * (1 + t));
    return 0;
}

static void test_non_finite_error_shrinks_the_step(void **state)
{
    (void)state;
    double y[1] = {1.0};
    struct felds_ode_options o = {.rtol = 1e-9, .max_steps = 20000};
    struct felds_ode_result r;
    assert_int_equal(felds_ode_solve(decay_near, 1, 0.0, y, 1e7, &o, NULL, &r, NULL), FELDS_OK);
    assert_rel(y[0], exp(1 / (1 + 1e7) - 1), 1e-8);
    assert_rel(r.t, 1e7, 0);
    double bad[1] = {NAN};
    struct felds_error err;
    assert_int_equal(felds_ode_solve(decay, 1, 0.0, bad, 1.0, &o, NULL, &r, &err),
                     FELDS_ERR_NUMERIC);
    assert_non_null(strstr(err.message, "not finite"));
}

static void test_oscillator_energy(void **state)
{
    (void)state;
    double w = 2 * 3.14159265358979323846, y[2] = {1.0, 0.0};
    struct felds_ode_options o = {.rtol = 1e-11, .atol = 1e-14};
    struct felds_ode_result r;
    assert_int_equal(felds_ode_solve(oscillator, 2, 0.0, y, 100.0, &o, &w, &r, NULL), FELDS_OK);
    assert_abs(0.5 * y[1] * y[1] / (w * w) + 0.5 * y[0] * y[0], 0.5, 1e-8);
    assert_abs(y[0], 1.0, 1e-7); /* 100 whole periods */
}

struct sampler {
    double worst;
    double w;
};

static void check_dense(const struct felds_ode_dense *d, void *user)
{
    struct sampler *s = user;
    for (int k = 1; k < 4; k++) {
        double t = d->t0 + 0.25 * k * (d->t1 - d->t0), y[2];
        felds_ode_dense_eval(d, t, y);
        s->worst = fmax(s->worst, fabs(y[0] - cos(s->w * t)));
    }
}

static int oscillator_sampler(double t, const double *y, double *dy, void *p)
{
    return oscillator(t, y, dy, &((struct sampler *)p)->w);
}

static void test_dense_output(void **state)
{
    (void)state;
    struct sampler s = {0, 2.0};
    double y[2] = {1.0, 0.0};
    struct felds_ode_options o = {.rtol = 1e-10, .atol = 1e-13, .on_step = check_dense};
    struct felds_ode_result r;
    assert_int_equal(felds_ode_solve(oscillator_sampler, 2, 0.0, y, 10.0, &o, &s, &r, NULL),
                     FELDS_OK);
    assert_true(r.steps > 10);
    assert_true(s.worst < 1e-8);
}

static void test_events(void **state)
{
    (void)state;
    /* thrown up at 3 m/s from 1 m: apex at t = 3/9.81, ground at (3 + sqrt(9 + 2 g)) / g */
    felds_ode_event events[2] = {apex, ground};
    int direction[2] = {-1, -1};
    struct felds_ode_options o = {.events = events, .direction = direction, .nevents = 2};
    struct felds_ode_result r;
    double y[2] = {1.0, 3.0};
    assert_int_equal(felds_ode_solve(falling, 2, 0.0, y, 10.0, &o, NULL, &r, NULL), FELDS_OK);
    assert_int_equal(r.event, 0);
    assert_abs(r.t, 3.0 / 9.81, 1e-11);
    assert_abs(y[1], 0.0, 1e-10);
    assert_int_equal(felds_ode_solve(falling, 2, r.t, y, 10.0,
                                     &(struct felds_ode_options){.events = events + 1,
                                                                 .direction = direction + 1,
                                                                 .nevents = 1},
                                     NULL, &r, NULL),
                     FELDS_OK);
    assert_int_equal(r.event, 0);
    assert_abs(r.t, (3.0 + sqrt(9.0 + 2 * 9.81)) / 9.81, 1e-11);
    assert_abs(y[0], 0.0, 1e-10);
    /* an event in the wrong direction is ignored */
    int rising = 1;
    double z[2] = {1.0, 3.0};
    struct felds_ode_options up = {.events = events + 1, .direction = &rising, .nevents = 1};
    assert_int_equal(felds_ode_solve(falling, 2, 0.0, z, 1.0, &up, NULL, &r, NULL), FELDS_OK);
    assert_int_equal(r.event, -1);
    assert_int_equal(felds_ode_solve(falling, 0, 0.0, z, 1.0, &up, NULL, &r, NULL),
                     FELDS_ERR_INVALID);
}

/* A ramp whose slope jumps a hundredfold where it crosses 1/2 (friction letting go as a probe
 * stops): the crossing is found at t = 1/2 itself, on steps that end there, not on the
 * interpolant of a step whose stages saw the other side. */
static int kinked(double t, const double *y, double *dy, void *p)
{
    (void)t, (void)p;
    dy[0] = y[0] < 0.5 ? 1.0 : 100.0;
    return 0;
}

static double half(double t, const double *y, void *p)
{
    (void)t, (void)p;
    return y[0] - 0.5;
}

static void test_event_at_a_jump(void **state)
{
    (void)state;
    felds_ode_event events[1] = {half};
    struct felds_ode_options o = {.rtol = 1e-9, .events = events, .nevents = 1, .h0 = 0.3};
    struct felds_ode_result r;
    double y[1] = {0.0};
    assert_int_equal(felds_ode_solve(kinked, 1, 0.0, y, 2.0, &o, NULL, &r, NULL), FELDS_OK);
    assert_int_equal(r.event, 0);
    assert_abs(r.t, 0.5, 1e-13);
    assert_abs(y[0], 0.5, 1e-13);
}

/* Two oscillators in one vector, one a billion times smaller and three times faster: with its
 * error measured against the vector's length (block) it costs no steps, and the large one
 * stays as accurate; measured against its own size, it sets the steps. */
static int two_oscillators(double t, const double *y, double *dy, void *p)
{
    (void)t, (void)p;
    dy[0] = y[2], dy[1] = y[3], dy[2] = -y[0], dy[3] = -9 * y[1];
    return 0;
}

static void test_error_per_vector(void **state)
{
    (void)state;
    struct felds_ode_result own, vector;
    double a[4] = {1, 1e-9, 0, 0}, b[4] = {1, 1e-9, 0, 0};
    struct felds_ode_options o = {.rtol = 1e-7, .atol = 1e-20};
    assert_int_equal(felds_ode_solve(two_oscillators, 4, 0, a, 10, &o, NULL, &own, NULL),
                     FELDS_OK);
    o.block = 2;
    assert_int_equal(felds_ode_solve(two_oscillators, 4, 0, b, 10, &o, NULL, &vector, NULL),
                     FELDS_OK);
    if (!(vector.steps < 0.5 * own.steps))
        fail_msg("%ld steps per vector against %ld per component", vector.steps, own.steps);
    assert_abs(b[0], cos(10.0), 1e-5);
    assert_abs(b[1], 1e-9 * cos(30.0), 1e-13);
    o.controlled = 3;
    assert_int_equal(felds_ode_solve(two_oscillators, 4, 0, b, 10, &o, NULL, &vector, NULL),
                     FELDS_ERR_INVALID);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_decay),
        cmocka_unit_test(test_non_finite_error_shrinks_the_step),
        cmocka_unit_test(test_oscillator_energy),
        cmocka_unit_test(test_dense_output),
        cmocka_unit_test(test_events),
        cmocka_unit_test(test_event_at_a_jump),
        cmocka_unit_test(test_error_per_vector),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
