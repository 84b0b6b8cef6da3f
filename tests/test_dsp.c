/* Signal processing against signals of known content: sinusoids' frequencies and amplitudes
 * through each window, Welch averaging, prominence, the envelope and decay of a damped
 * sinusoid, a tone's phase. */
#include "felds_test.h"

#include "felds/constants.h"
#include "felds/dsp.h"

#include <stdlib.h>

static double *sines(long n, double rate, const double *f, const double *a, const double *ph,
                     int k, double noise)
{
    double *x = malloc(sizeof(double) * (size_t)n);
    unsigned s = 12345;
    for (long i = 0; i < n; i++) {
        double t = i / rate;
        x[i] = 0.3; /* an offset, which each segment's mean removes */
        for (int j = 0; j < k; j++)
            x[i] += a[j] * cos(2 * FELDS_PI * f[j] * t + ph[j]);
        for (int u = 0; u < 12; u++) { /* a normal deviate of sd noise (twelve uniforms) */
            s = s * 1664525u + 1013904223u;
            x[i] += noise * ((s >> 8) / 16777216.0 - 0.5);
        }
    }
    return x;
}

/* Two components off the bins (24.3 and 30.7 Hz, 1.5 s at 4950 Hz: bins of 0.67 Hz before
 * padding): the rectangular and Hann windows place both within a tenth of the resolution;
 * the flat-top window, whose top is flat to 0.01 dB over a resolution, within a third, but
 * gives their amplitudes to 0.1 % (Hann to 2 %, rectangular to 10 %). */
static void test_peaks_between_bins(void **state)
{
    (void)state;
    const double f[2] = {24.3, 30.7}, a[2] = {2.0, 0.8}, ph[2] = {0.4, -1.1}, rate = 4950;
    long n = (long)(1.5 * rate);
    double *x = sines(n, rate, f, a, ph, 2, 0.01);
    const struct felds_window_type *w[3] = {felds_window_rectangular, felds_window_hann,
                                            felds_window_flattop};
    const double amp_tol[3] = {0.1, 0.02, 0.001}, f_tol[3] = {0.1, 0.1, 0.34};
    for (int i = 0; i < 3; i++) {
        struct felds_spectrum_options opt = {w[i], 0, 0, 8};
        struct felds_spectrum s;
        assert_int_equal(felds_spectrum_compute(x, n, 1, rate, &opt, &s, NULL), FELDS_OK);
        assert_rel(s.resolution, 1 / 1.5, 1e-3);
        struct felds_peak p[4];
        int found = felds_spectrum_peaks(&s, 5, 100, 10, p, 4);
        assert_true(found >= 2);
        assert_abs(p[0].frequency, f[0], f_tol[i] * s.resolution);
        assert_abs(p[1].frequency, f[1], f_tol[i] * s.resolution);
        assert_rel(p[0].amplitude, a[0], amp_tol[i]);
        assert_rel(p[1].amplitude, a[1], amp_tol[i]);
        assert_true(p[0].prominence > p[1].prominence);
        felds_spectrum_free(&s);
    }
    assert_ptr_equal(felds_window_by_name("flattop"), felds_window_flattop);
    assert_null(felds_window_by_name("kaiser"));
    free(x);
}

/* Welch's averaging: 8 s of a tone in strong noise in 1 s segments: the tone's amplitude
 * stands, the noise floor's scatter shrinks. */
static void test_welch(void **state)
{
    (void)state;
    const double f[1] = {50}, a[1] = {1}, ph[1] = {0}, rate = 1000;
    long n = 8000;
    double *x = sines(n, rate, f, a, ph, 1, 3);
    struct felds_spectrum_options opt = {felds_window_hann, 1000, 0.5, 1};
    struct felds_spectrum s;
    assert_int_equal(felds_spectrum_compute(x, n, 1, rate, &opt, &s, NULL), FELDS_OK);
    assert_int_equal(s.segments, 15);
    assert_rel(s.resolution, 1.0, 1e-12);
    struct felds_peak p;
    assert_int_equal(felds_spectrum_peaks(&s, 10, 400, 6, &p, 1), 1);
    assert_abs(p.frequency, 50, 0.1);
    assert_rel(p.amplitude, 1, 0.15); /* the noise adds to the averaged power */
    felds_spectrum_free(&s);
    struct felds_spectrum_options bad = {NULL, 0, 1.0, 1};
    assert_int_equal(felds_spectrum_compute(x, 4, 1, rate, NULL, &s, NULL), FELDS_ERR_INVALID);
    assert_int_equal(felds_spectrum_compute(x, n, 1, rate, &bad, &s, NULL), FELDS_ERR_INVALID);
    free(x);
}

/* The envelope of A e^(-r t) cos(w t) is A e^(-r t), and the fit gives r back. */
static void test_envelope_and_decay(void **state)
{
    (void)state;
    const double rate = 2000, r = 3.2, A = 5, w = 2 * FELDS_PI * 24;
    long n = 4000;
    double *x = malloc(sizeof(double) * n), *t = malloc(sizeof(double) * n),
           *env = malloc(sizeof(double) * n);
    for (long i = 0; i < n; i++) {
        t[i] = i / rate;
        x[i] = A * exp(-r * t[i]) * cos(w * t[i] + 0.3);
    }
    assert_int_equal(felds_envelope(x, n, 1, rate, 0, INFINITY, env, NULL), FELDS_OK);
    for (long i = n / 10; i < 9 * n / 10; i++)
        assert_abs(env[i], A * exp(-r * t[i]), 0.005 * A); /* the transform's ends show a little */
    struct felds_decay d;
    assert_int_equal(felds_decay_fit(t + n / 10, env + n / 10, 8 * n / 10, 0, &d, NULL), FELDS_OK);
    assert_rel(d.rate, r, 0.01);
    assert_rel(d.amplitude, A, 0.02);
    assert_int_equal(felds_decay_fit(t, env, n, 1e9, &d, NULL), FELDS_ERR_NUMERIC);
    free(x), free(t), free(env);
}

/* A tone's amplitude and phase, and a half-period shift that turns the phase by pi. */
static void test_tone(void **state)
{
    (void)state;
    const double f[2] = {30.3, 24.0}, a[2] = {0.5, 2}, ph[2] = {1.0, 0}, rate = 1000;
    long n = 3000;
    double *x = sines(n, rate, f, a, ph, 2, 0);
    double amp, phase;
    felds_tone(x, n, 1, rate, f[0], NULL, &amp, &phase);
    assert_rel(amp, 0.5, 0.01);
    assert_abs(phase, 1.0, 0.01);
    const double ph2[2] = {1.0 + FELDS_PI, 0};
    double *y = sines(n, rate, f, a, ph2, 2, 0);
    double amp2, phase2;
    felds_tone(y, n, 1, rate, f[0], NULL, &amp2, &phase2);
    assert_abs(fabs(remainder(phase2 - phase, 2 * FELDS_PI)), FELDS_PI, 0.01);
    free(x), free(y);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_peaks_between_bins),
        cmocka_unit_test(test_welch),
        cmocka_unit_test(test_envelope_and_decay),
        cmocka_unit_test(test_tone),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
