/* Load-cell recordings: LabVIEW files written and read back (decimal point and comma), the
 * text of other rigs, and malformed files refused with the line and column. */
#define _POSIX_C_SOURCE 200809L
#define FELDS_TEST_SCRATCH "loadcell"
#include "felds_test.h"

#include "felds/constants.h"
#include "felds/loadcell.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>


static const char *file_with(const char *name, const char *text)
{
    static char path[128];
    snprintf(path, sizeof path, "%s/%s", felds_test_dir, name);
    FILE *f = fopen(path, "w");
    assert_non_null(f);
    fputs(text, f);
    fclose(f);
    return path;
}

static void round_trip(int decimal_comma)
{
    enum { N = 500, C = 3 };
    double t[N], v[N * C];
    for (int i = 0; i < N; i++) {
        t[i] = i / 4950.0;
        for (int k = 0; k < C; k++)
            v[i * C + k] = 1.2345678 * sin(0.01 * i + k) - 0.5 * k;
    }
    struct felds_loadcell_recording rec = {.channels = C, .n = N, .t = t, .v = v};
    for (int k = 0; k < C; k++) {
        snprintf(rec.name[k], sizeof rec.name[k], "Cell %d", k + 1);
        strcpy(rec.unit[k], "V");
    }
    char path[128];
    snprintf(path, sizeof path, "%s/cells%d.lvm", felds_test_dir, decimal_comma);
    assert_int_equal(felds_loadcell_write_lvm(path, &rec, decimal_comma, "2014/11/18 10:00:00",
                                              NULL),
                     FELDS_OK);
    struct felds_loadcell_recording back;
    struct felds_error err;
    assert_int_equal(felds_loadcell_read(path, NULL, &back, &err), FELDS_OK);
    assert_int_equal(back.channels, C);
    assert_int_equal(back.n, N);
    for (int i = 0; i < N; i++) {
        assert_rel(back.t[i], t[i], 1e-9);
        for (int k = 0; k < C; k++)
            assert_abs(back.v[i * C + k], v[i * C + k], 1e-6); /* 7 digits */
    }
    assert_string_equal(back.name[2], "Cell 3 (V)");
    assert_string_equal(back.unit[0], "V");
    felds_loadcell_recording_free(&back);
}

static void test_lvm_round_trip(void **state)
{
    (void)state;
    round_trip(0);
    round_trip(1);
}

static void test_other_rigs(void **state)
{
    (void)state;
    struct felds_loadcell_recording rec;
    struct felds_error err;
    /* semicolons, decimal commas, a header with units */
    const char *path = file_with("semi.csv", "rig 7, exported\ntime_s;F1 [N];F2 [N]\n"
                                             "0,000;1,5;-2,25\n0,001;1,75;-2,5\n0,002;2;-3\n");
    assert_int_equal(felds_loadcell_read(path, NULL, &rec, &err), FELDS_OK);
    assert_int_equal(rec.channels, 2);
    assert_int_equal(rec.n, 3);
    assert_abs(rec.t[1], 0.001, 1e-15);
    assert_abs(rec.v[1 * 2 + 1], -2.5, 1e-15);
    assert_string_equal(rec.unit[0], "N");
    felds_loadcell_recording_free(&rec);
    /* commas between numbers with decimal points */
    path = file_with("comma.csv", "t_s,cell_kg\n0.0,0.25\n0.5,0.5\n1.0,1e-3\n");
    assert_int_equal(felds_loadcell_read(path, NULL, &rec, &err), FELDS_OK);
    assert_int_equal(rec.channels, 1);
    assert_abs(rec.v[2], 1e-3, 1e-18);
    assert_string_equal(rec.unit[0], "kg");
    felds_loadcell_recording_free(&rec);
    /* spaces, no time column: the rate gives it */
    path = file_with("spaces.txt", "  1.0   2.0\n  3.0   4.0\n");
    struct felds_loadcell_read_options opt = {.decimal_comma = -1, .rate = 100};
    assert_int_equal(felds_loadcell_read(path, &opt, &rec, &err), FELDS_OK);
    assert_int_equal(rec.channels, 2);
    assert_abs(rec.t[1], 0.01, 1e-15);
    felds_loadcell_recording_free(&rec);
}

static void refused(const char *name, const char *text, int status, int line, const char *key)
{
    struct felds_loadcell_recording rec;
    struct felds_error err;
    const char *path = file_with(name, text);
    assert_int_equal(felds_loadcell_read(path, NULL, &rec, &err), status);
    assert_int_equal(err.line, line);
    if (key)
        assert_string_equal(err.key, key);
    assert_null(rec.t);
}

static void test_malformed(void **state)
{
    (void)state;
    refused("ragged.txt", "t\tF\n0\t1\n1\t2\t3\n", FELDS_ERR_SYNTAX, 3, NULL);
    refused("word.txt", "t\tF\n0\t1\n1\tabc\n", FELDS_ERR_SYNTAX, 3, "column 2");
    refused("back.txt", "t\tF\n0\t1\n2\t2\n1\t3\n", FELDS_ERR_INVALID, 4, "column 1");
    refused("empty.txt", "", FELDS_ERR_INVALID, 0, NULL);
    refused("words.txt", "time force\nnone here\n", FELDS_ERR_INVALID, 0, NULL);
    /* a bad value in the first row is that row's error, not the header (which the NaN row
     * once replaced, its newtons then read as volts) */
    refused("nan.csv", "t_s,F_N\n0,nan\n0.001,1\n0.002,1\n", FELDS_ERR_SYNTAX, 2, "column 2");
    refused("huge.csv", "t_s,F_N\n0,1e999\n0.001,1\n0.002,1\n", FELDS_ERR_SYNTAX, 2, "column 2");
    /* the time's unit is read from its name, or refused */
    refused("kg.csv", "t_kg,F_N\n0,1\n1,1\n", FELDS_ERR_UNIT, 1, "column 1");
    struct felds_loadcell_recording rec;
    struct felds_error err;
    const char *path = file_with("ms.csv", "t_ms,F_N\n0,1\n2,1.5\n4,2\n");
    assert_int_equal(felds_loadcell_read(path, NULL, &rec, &err), FELDS_OK);
    assert_abs(rec.t[2], 0.004, 1e-18);
    assert_string_equal(rec.unit[0], "N");
    felds_loadcell_recording_free(&rec);
    path = file_with("paren.csv", "Time (ms);Cell (N)\n0;1\n1;1.5\n");
    assert_int_equal(felds_loadcell_read(path, NULL, &rec, &err), FELDS_OK);
    assert_abs(rec.t[1], 0.001, 1e-18);
    felds_loadcell_recording_free(&rec);
    /* a spreadsheet's UTF-8 byte-order mark is no part of the header's first name */
    path = file_with("bom.csv", "\xef\xbb\xbft_ms,F_N\n0,1\n2,1.5\n");
    assert_int_equal(felds_loadcell_read(path, NULL, &rec, &err), FELDS_OK);
    assert_abs(rec.t[1], 0.002, 1e-18);
    assert_string_equal(rec.unit[0], "N");
    felds_loadcell_recording_free(&rec);
    /* a folder is refused as bad input, not as a failing disk */
    assert_int_equal(felds_loadcell_read(felds_test_dir, NULL, &rec, &err), FELDS_ERR_INVALID);
    /* a line of more values than felds splits off, before any row (it once read past them) */
    refused("wide.csv", ",,,+,,La,,,,,,,,,,,,,,,,,,,,\n", FELDS_ERR_INVALID, 0, NULL);
    /* two samples over 2 s are read, but are too few to analyse (their intervals were NaN) */
    path = file_with("two.txt", "1.0 2.0\n3.0 40\n");
    assert_int_equal(felds_loadcell_read(path, NULL, &rec, &err), FELDS_OK);
    struct felds_loadcell_analysis a;
    assert_int_equal(felds_loadcell_analyse(&rec, NULL, &a, &err), FELDS_ERR_INVALID);
    assert_non_null(strstr(err.message, "16 samples"));
    felds_loadcell_recording_free(&rec);
}

/* A drop of known content: a 8.8 N preload per cell released at 2.00013 s into a 24.85 Hz
 * decay (damping ratio 0.05); at 4.30117 s an impact starts a 30 Hz decay (0.02) and a
 * weaker 24 Hz one, the latter out of phase in the third cell (the SEC rocking); from 6.74 s
 * the cells sit at their rated 29.4 N; 3 mN of noise. */
/* LabVIEW's layouts, written here by hand as LabVIEW writes them (not by felds's writer):
 * X_Columns Multi (a time column before every channel), No (the time from the segment's X0
 * and Delta_X), a second segment, and what felds does not read refused with its line. */
static const char lvm_head[] =
    "LabVIEW Measurement\t\nWriter_Version\t2\nReader_Version\t2\nSeparator\tTab\n"
    "Decimal_Separator\t.\nMulti_Headings\tNo\nX_Columns\t%s\nTime_Pref\tRelative\n"
    "Operator\trig\nDate\t2014/11/18\nTime\t10:12:00\n***End_of_Header***\t\n\t\n";
static const char lvm_segment[] =
    "Channels\t3\t\t\nSamples\t3\t3\t3\nDate\t2014/11/18\t2014/11/18\t2014/11/18\n"
    "X_Dimension\tTime\tTime\tTime\nX0\t%s\t%s\t%s\nDelta_X\t0.001\t0.001\t0.001\n"
    "***End_of_Header***\t\t\t\n";

static const char *lvm_file(const char *name, const char *x_columns, const char *names,
                            const char *rows, const char *more)
{
    static char text[8192];
    int n = snprintf(text, sizeof text, lvm_head, x_columns);
    n += snprintf(text + n, sizeof text - (size_t)n, lvm_segment, "5.0E-1", "5.0E-1", "5.0E-1");
    snprintf(text + n, sizeof text - (size_t)n, "%s\n%s%s", names, rows, more ? more : "");
    return file_with(name, text);
}

static void test_lvm_layouts(void **state)
{
    (void)state;
    struct felds_loadcell_recording rec;
    struct felds_error err;
    const char *path = lvm_file("multi.lvm", "Multi",
                                "X_Value\tCell 1 (V)\tX_Value\tCell 2 (V)\tX_Value\tCell 3 (N)\tComment",
                                "0.5\t1.0\t0.5\t2.0\t0.5\t3.0\t\n0.501\t1.1\t0.501\t2.1\t0.501\t3.1\t\n"
                                "0.502\t1.2\t0.502\t2.2\t0.502\t3.2\t\n", NULL);
    assert_int_equal(felds_loadcell_read(path, NULL, &rec, &err), FELDS_OK);
    assert_int_equal(rec.channels, 3); /* it read 5: the X columns as cells */
    assert_int_equal(rec.n, 3);
    assert_abs(rec.t[2], 0.502, 1e-15);
    assert_abs(rec.v[2 * 3 + 1], 2.2, 1e-15);
    assert_abs(rec.v[2 * 3 + 2], 3.2, 1e-15);
    assert_string_equal(rec.name[2], "Cell 3 (N)");
    assert_string_equal(rec.unit[2], "N");
    felds_loadcell_recording_free(&rec);
    /* No: no time column; the time from the segment's X0 and Delta_X */
    path = lvm_file("no.lvm", "No", "Cell 1 (V)\tCell 2 (V)\tCell 3 (V)\tComment",
                    "1.0\t2.0\t3.0\t\n1.1\t2.1\t3.1\t\n1.2\t2.2\t3.2\t\n", NULL);
    assert_int_equal(felds_loadcell_read(path, NULL, &rec, &err), FELDS_OK);
    assert_int_equal(rec.channels, 3);
    assert_abs(rec.t[0], 0.5, 1e-15);
    assert_abs(rec.t[2], 0.502, 1e-15);
    assert_abs(rec.v[1 * 3 + 2], 3.1, 1e-15);
    assert_string_equal(rec.name[0], "Cell 1 (V)");
    felds_loadcell_recording_free(&rec);
    /* One, in two segments: the second's header passed over, its rows read on */
    char more[1024];
    snprintf(more, sizeof more, lvm_segment, "5.03E-1", "5.03E-1", "5.03E-1");
    strcat(more, "X_Value\tCell 1\tCell 2\tCell 3\tComment\n0.503\t1.3\t2.3\t3.3\t\n");
    path = lvm_file("segments.lvm", "One", "X_Value\tCell 1\tCell 2\tCell 3\tComment",
                    "0.5\t1.0\t2.0\t3.0\t\n0.501\t1.1\t2.1\t3.1\t\n0.502\t1.2\t2.2\t3.2\t\n", more);
    assert_int_equal(felds_loadcell_read(path, NULL, &rec, &err), FELDS_OK);
    assert_int_equal(rec.n, 4);
    assert_abs(rec.t[3], 0.503, 1e-15);
    assert_abs(rec.v[3 * 3], 1.3, 1e-15);
    felds_loadcell_recording_free(&rec);
    /* refused, never guessed: an X_Columns felds does not know, channels on other clocks */
    path = lvm_file("bogus.lvm", "Some", "X_Value\tCell 1\tComment", "0.5\t1\t\n0.501\t2\t\n", NULL);
    assert_int_equal(felds_loadcell_read(path, NULL, &rec, &err), FELDS_ERR_SYNTAX);
    assert_int_equal(err.line, 7);
    path = lvm_file("clocks.lvm", "Multi", "X_Value\tCell 1\tX_Value\tCell 2\tComment",
                    "0.5\t1.0\t0.6\t2.0\t\n0.501\t1.1\t0.601\t2.1\t\n", NULL);
    assert_int_equal(felds_loadcell_read(path, NULL, &rec, &err), FELDS_ERR_INVALID);
    assert_non_null(strstr(err.message, "one clock"));
}

/* A deviate of rms 1: the sum of twelve uniform ones less 6, from a small LCG. */
static double noise12(unsigned *seed)
{
    double sum = 0;
    for (int q = 0; q < 12; q++) {
        *seed = *seed * 1664525u + 1013904223u;
        sum += (*seed >> 8) / 16777216.0 - 0.5;
    }
    return sum;
}

static void test_analysis_of_a_known_drop(void **state)
{
    (void)state;
    enum { C = 3 };
    const double rate = 4950, tr = 2.00013, ti = 4.30117, td = 6.74, P = 8.8;
    const double w1 = 2 * FELDS_PI * 24.85, z1 = 0.05, w2 = 2 * FELDS_PI * 30, z2 = 0.02,
                 w3 = 2 * FELDS_PI * 24.0;
    long n = (long)(7.0 * rate);
    struct felds_loadcell_recording rec = {.channels = C, .n = n};
    rec.t = malloc(sizeof(double) * n);
    rec.v = malloc(sizeof(double) * n * C);
    unsigned seed = 7;
    for (long i = 0; i < n; i++) {
        double t = rec.t[i] = i / rate;
        for (int k = 0; k < C; k++) {
            double f = P;
            if (t >= tr) {
                double u = t - tr, s1 = z1 * w1 / sqrt(1 - z1 * z1);
                f = P * exp(-s1 * u) * cos(w1 * u);
            }
            if (t >= ti) {
                double u = t - ti, s2 = z2 * w2 / sqrt(1 - z2 * z2);
                f += 3 * exp(-s2 * u) * sin(w2 * u) + (k == 2 ? -1 : 1) * exp(-2 * u) * sin(w3 * u);
            }
            if (t >= td)
                f = 29.4;
            f += 0.003 * noise12(&seed);
            rec.v[i * C + k] = f;
            strcpy(rec.unit[k], "N");
        }
    }
    struct felds_loadcell_options opt;
    felds_loadcell_options_default(&opt);
    opt.cell_stiffness = 73550, opt.probe_mass = 0.218;
    struct felds_loadcell_analysis a;
    assert_int_equal(felds_loadcell_analyse(&rec, &opt, &a, NULL), FELDS_OK);
    assert_rel(a.rate, rate, 1e-9);
    assert_true(a.release.found && a.impact.found && a.deceleration.found);
    assert_abs(a.release.t, tr, 2 / rate);
    assert_abs(a.impact.t, ti, 2 / rate);
    assert_abs(a.deceleration.t, td, 2 / rate);
    assert_true(a.release.sigma < 2 / rate);
    /* the window from release to impact: its resolution and the 24.85 Hz peak */
    assert_rel(a.spectrum.resolution, 1 / (ti - tr), 0.01);
    assert_true(a.spectrum.npeaks >= 1);
    assert_abs(a.spectrum.peaks[0].frequency, 24.85, 0.1 * a.spectrum.resolution);
    assert_true(a.after_release.found && a.after_impact.found);
    assert_rel(a.after_release.ratio, z1, 0.03);
    assert_abs(a.after_release.frequency, 24.85, 0.05);
    assert_rel(a.after_impact.ratio, z2, 0.05);
    assert_rel(a.after_release.time_5pct, log(20) / (z1 * w1 / sqrt(1 - z1 * z1)), 0.03);
    for (int k = 0; k < C; k++) {
        assert_rel(a.channel[k].preload, P, 1e-3);
        assert_rel(a.channel[k].after_release.ratio, z1, 0.05);
    }
    /* the 30 Hz primary and the 24 Hz secondary, out of phase in the third cell */
    assert_true(a.beats.found);
    assert_abs(a.beats.primary, 30, 0.2);
    assert_abs(a.beats.secondary, 24, 0.3);
    assert_int_equal(a.beats.in_phase, 0);
    assert_abs(fabs(a.channel[2].secondary_phase), FELDS_PI, 0.2);
    assert_true(a.rocking_impact.found); /* and so do the cells' own spectra */
    assert_abs(a.rocking_impact.frequency, 24, 0.3);
    assert_abs(fabs(a.rocking_impact.phase[0]), FELDS_PI, 0.2);
    assert_abs(a.channel[1].secondary_phase, 0, 0.2);
    /* eq. 5.3-5.4 with three cells: U = 3/2 k (P/k)^2, v = sqrt(2 U / m) */
    double U = 1.5 * P * P / 73550;
    assert_true(a.energy.found);
    assert_rel(a.energy.energy, U, 1e-3);
    assert_rel(a.energy.impact_speed, sqrt(2 * U / 0.218), 1e-3);
    felds_loadcell_analysis_free(&a);
    /* without the preload there is no release, and no impact looked for: none invented */
    for (long i = 0; i < (long)(2.2 * rate); i++)
        for (int k = 0; k < C; k++)
            rec.v[i * C + k] = 0.003 * sin(i * 0.37 + k);
    assert_int_equal(felds_loadcell_analyse(&rec, &opt, &a, NULL), FELDS_OK);
    assert_false(a.release.found);
    assert_false(a.impact.found);
    assert_false(a.energy.found);
    felds_loadcell_analysis_free(&a);
    /* uneven sampling is refused */
    rec.t[100] += 0.5 / rate;
    struct felds_error err;
    assert_int_equal(felds_loadcell_analyse(&rec, &opt, &a, &err), FELDS_ERR_INVALID);
    free(rec.t), free(rec.v);
}

/* A drop through a two-mass SEC integrated here (the plate of 0.41 kg on cells of 220.6 kN/m
 * in all, damping ratio 0.02; the magnet of 2.28 kg on dampers of 75 kN/m, 0.011): 1 g until
 * the release at tr, then microgravity, the probe's impulse J on the magnet at ti, the cells
 * on their end stops at td. Each cell carries a third, with 1 mV of noise at 2.94 N/V and
 * the steps of a 16-bit +-10 V converter. */
struct sec_drop {
    double rate, tr, ti, td, J;
    double rise; /* s: 0, the deceleration a step in the cells' force at td; else the
                    capsule's deceleration rising to 30 g over this time from td, on both
                    masses, until the cells reach their end stops (29.4 N each) */
};

/* The capsule's deceleration at t (m/s^2, towards the cells, as gravity was). */
static double capsule_deceleration(const struct sec_drop *sd, double t)
{
    return sd->rise > 0 && t > sd->td ? 30 * FELDS_G0 * fmin(1, (t - sd->td) / sd->rise) : 0;
}

static void sec_derivative(const double q[4], double a, double d[4])
{
    const double m1 = 0.41, m2 = 2.28, kc = 220650, kd = 75000;
    const double cc = 2 * 0.02 * sqrt(kc * m1), cd = 2 * 0.011 * sqrt(kd * m2);
    double damper = kd * (q[2] - q[0]) + cd * (q[3] - q[1]);
    d[0] = q[1], d[1] = (-kc * q[0] - cc * q[1] + damper) / m1 + a;
    d[2] = q[3], d[3] = -damper / m2 + a;
}

static void sec_drop_record(const struct sec_drop *sd, struct felds_loadcell_recording *rec)
{
    const double m1 = 0.41, m2 = 2.28, kc = 220650, kd = 75000, cc = 2 * 0.02 * sqrt(kc * m1);
    long n = (long)(7.0 * sd->rate);
    *rec = (struct felds_loadcell_recording){.channels = 3, .n = n};
    rec->t = malloc(sizeof(double) * n);
    rec->v = malloc(sizeof(double) * n * 3);
    /* the cells' compression and the magnet's travel towards them, in 1 g */
    double q[4] = {(m1 + m2) * FELDS_G0 / kc, 0, (m1 + m2) * FELDS_G0 / kc + m2 * FELDS_G0 / kd, 0};
    const int sub = 16;
    double h = 1 / (sd->rate * sub);
    int hit = 0;
    unsigned seed = 11;
    for (long i = 0; i < n; i++) {
        double t = rec->t[i] = i / sd->rate;
        double sum = t < sd->tr ? (m1 + m2) * FELDS_G0 : kc * q[0] + cc * q[1];
        if ((t >= sd->td && !(sd->rise > 0)) || sum > 3 * 29.4)
            sum = 3 * 29.4; /* the end stops */
        for (int k = 0; k < 3; k++) {
            double noise = noise12(&seed);
            double volts = (sum / 3) / 2.94 + 1e-3 * noise, step = 20.0 / 65536;
            rec->v[i * 3 + k] = 2.94 * step * round(volts / step);
            strcpy(rec->unit[k], "N");
        }
        for (int j = 0; j < sub && t >= sd->tr; j++) { /* RK4 to the next sample */
            double tj = t + j * h;
            if (!hit && tj + h > sd->ti)
                q[3] += sd->J / m2, hit = 1;
            double k1[4], k2[4], k3[4], k4[4], y[4];
            double a0 = capsule_deceleration(sd, tj), ah = capsule_deceleration(sd, tj + h / 2),
                   a1 = capsule_deceleration(sd, tj + h);
            sec_derivative(q, a0, k1);
            for (int m = 0; m < 4; m++)
                y[m] = q[m] + 0.5 * h * k1[m];
            sec_derivative(y, ah, k2);
            for (int m = 0; m < 4; m++)
                y[m] = q[m] + 0.5 * h * k2[m];
            sec_derivative(y, ah, k3);
            for (int m = 0; m < 4; m++)
                y[m] = q[m] + h * k3[m];
            sec_derivative(y, a1, k4);
            for (int m = 0; m < 4; m++)
                q[m] += h / 6 * (k1[m] + 2 * k2[m] + 2 * k3[m] + k4[m]);
        }
    }
}

/* Slow impacts, 0.05-1 m/s at 4950 Hz and 0.05-0.3 m/s at 1000 Hz (the 218 g probe,
 * restitution 0.5): found within 2 ms of the impulse, the truth within 3 sigma. */
static void test_slow_impacts(void **state)
{
    (void)state;
    const double speeds[] = {0.05, 0.1, 0.3, 0.5, 1.0, 0.05, 0.1, 0.3};
    for (int s = 0; s < 8; s++) {
        struct sec_drop sd = {s < 5 ? 4950 : 1000, 2.00013, 4.30117 + 0.37e-4 * s, 6.74,
                              0.218 * speeds[s] * 1.5, 0};
        struct felds_loadcell_recording rec;
        sec_drop_record(&sd, &rec);
        struct felds_loadcell_analysis a;
        assert_int_equal(felds_loadcell_analyse(&rec, NULL, &a, NULL), FELDS_OK);
        printf("# %.0f Hz, %.2f m/s: impact %s at %.5f s +- %.5f (truth %.5f: %+.2f ms)\n",
               sd.rate, speeds[s], a.impact.found ? "found" : "not found", a.impact.t,
               a.impact.sigma, sd.ti, 1e3 * (a.impact.t - sd.ti));
        assert_true(a.release.found);
        assert_abs(a.release.t, sd.tr, 2 / sd.rate);
        assert_true(a.impact.found);
        assert_abs(a.impact.t, sd.ti, 2e-3);
        assert_true(fabs(a.impact.t - sd.ti) <= 3 * a.impact.sigma);
        felds_loadcell_analysis_free(&a);
        felds_loadcell_recording_free(&rec);
    }
    /* a probe that never arrives: the release's ringing alone, and no impact made up */
    struct sec_drop none = {4950, 2.00013, 9, 6.74, 0, 0};
    struct felds_loadcell_recording rec;
    sec_drop_record(&none, &rec);
    struct felds_loadcell_analysis a;
    assert_int_equal(felds_loadcell_analyse(&rec, NULL, &a, NULL), FELDS_OK);
    assert_true(a.release.found && a.deceleration.found);
    assert_false(a.impact.found);
    felds_loadcell_analysis_free(&a);
    felds_loadcell_recording_free(&rec);
}

/* The capsule's deceleration as the drop ends: rising to 30 g in 0.5, 5, 20 and 50 ms on the
 * SEC integrated here (its two masses pushed towards the cells, which reach their end stops),
 * no impact. The onset of the cells' force is found within 0.6 ms of the deceleration's
 * start, late (the release's ringing still in the cells sets the floor the rise must pass:
 * not yet within 2 sigmas, docs/loadcell.md), and before the rise's power was free it was
 * 0.13, 0.32, 0.48 and 0.50 ms late. */
static void test_deceleration_onset(void **state)
{
    (void)state;
    const double rises[] = {0.0005, 0.005, 0.02, 0.05};
    int bad = 0;
    for (int k = 0; k < 4; k++) {
        struct sec_drop sd = {4950, 2.00013, 9, 6.70031, 0, rises[k]};
        struct felds_loadcell_recording rec;
        sec_drop_record(&sd, &rec);
        struct felds_loadcell_analysis a;
        assert_int_equal(felds_loadcell_analyse(&rec, NULL, &a, NULL), FELDS_OK);
        printf("# deceleration rising in %.1f ms: onset %s at %.5f s +- %.5f (truth %.5f: "
               "%+.2f ms)\n", 1e3 * rises[k], a.deceleration.found ? "found" : "not found",
               a.deceleration.t, a.deceleration.sigma, sd.td, 1e3 * (a.deceleration.t - sd.td));
        bad += !a.deceleration.found || !(fabs(a.deceleration.t - sd.td) <= 6e-4);
        felds_loadcell_analysis_free(&a);
        felds_loadcell_recording_free(&rec);
    }
    assert_int_equal(bad, 0);
}

/* A rocking balanced across the cells (+a, +a, -2a at 30 Hz: the sum holds none of it) on
 * the release's 24.85 Hz heave, no impact: found after the release at 30 Hz, the third cell
 * half a turn from the others. Cells whose gains differ by 3 % and no rocking: none found
 * (the heave's leak into each cell is its regression on the sum, taken out). */
static void test_balanced_rocking(void **state)
{
    (void)state;
    const double rate = 4950, tr = 2.0, P = 8.8, w1 = 2 * FELDS_PI * 24.85, wr = 2 * FELDS_PI * 30;
    const double gain[2][3] = {{1, 1, 1}, {1, 1.03, 0.98}}, rock[2] = {0.5, 0};
    for (int c = 0; c < 2; c++) {
        long n = (long)(5.0 * rate);
        struct felds_loadcell_recording rec = {.channels = 3, .n = n};
        rec.t = malloc(sizeof(double) * n);
        rec.v = malloc(sizeof(double) * n * 3);
        unsigned seed = 5;
        for (long i = 0; i < n; i++) {
            double t = rec.t[i] = i / rate, u = t - tr;
            for (int k = 0; k < 3; k++) {
                double f = t < tr ? P : P * exp(-0.6 * u) * cos(w1 * u);
                if (t >= tr)
                    f += rock[c] * (k == 2 ? -2 : 1) * exp(-0.5 * u) * sin(wr * u + 0.3);
                f += 0.003 * noise12(&seed);
                rec.v[i * 3 + k] = gain[c][k] * f;
                strcpy(rec.unit[k], "N");
            }
        }
        struct felds_loadcell_analysis a;
        assert_int_equal(felds_loadcell_analyse(&rec, NULL, &a, NULL), FELDS_OK);
        assert_true(a.release.found);
        assert_false(a.impact.found);
        printf("# rocking %s: %s %.2f Hz, phases %.0f %.0f %.0f deg\n",
               c ? "none, gains apart" : "balanced",
               a.rocking_release.found ? "found at" : "none", a.rocking_release.frequency,
               a.rocking_release.phase[0] * 180 / FELDS_PI,
               a.rocking_release.phase[1] * 180 / FELDS_PI,
               a.rocking_release.phase[2] * 180 / FELDS_PI);
        if (c == 0) {
            assert_true(a.rocking_release.found);
            assert_abs(a.rocking_release.frequency, 30, 0.1);
            assert_abs(fabs(a.rocking_release.phase[0]), FELDS_PI, 0.1);
            assert_abs(fabs(a.rocking_release.phase[1]), FELDS_PI, 0.1);
            assert_abs(a.rocking_release.phase[2], 0, 1e-12);
            assert_rel(a.rocking_release.amplitude[2], 2 * a.rocking_release.amplitude[0], 0.05);
        } else {
            assert_false(a.rocking_release.found);
        }
        assert_false(a.rocking_impact.found);
        felds_loadcell_analysis_free(&a);
        free(rec.t), free(rec.v);
    }
}

/* Two close modes that ring and decay together after the release, as the SEC's heave and
 * rocking do: 24 Hz at 1.87 /s and 30 Hz at 1.2 /s, for 1.5 s. The band about the first
 * lets the second through (its rate came out 13 % low); fitted together, both rates within
 * 3 % and both frequencies within 0.1 Hz. */
static void test_close_modes(void **state)
{
    (void)state;
    const double rate = 4950, tr = 2.0, td = 3.53, w1 = 2 * FELDS_PI * 24, w2 = 2 * FELDS_PI * 30;
    const double A2 = 4, A1 = 8.8 - A2 * cos(0.7);
    long n = (long)(4.0 * rate);
    struct felds_loadcell_recording rec = {.channels = 3, .n = n};
    rec.t = malloc(sizeof(double) * n);
    rec.v = malloc(sizeof(double) * n * 3);
    unsigned seed = 3;
    for (long i = 0; i < n; i++) {
        double t = rec.t[i] = i / rate, u = t - tr;
        for (int k = 0; k < 3; k++) {
            double f = t < tr ? 8.8
                              : A1 * exp(-1.87 * u) * cos(w1 * u) +
                                    A2 * exp(-1.2 * u) * cos(w2 * u + 0.7);
            if (t >= td)
                f = 29.4;
            f += 0.003 * noise12(&seed);
            rec.v[i * 3 + k] = f;
            strcpy(rec.unit[k], "N");
        }
    }
    struct felds_loadcell_analysis a;
    assert_int_equal(felds_loadcell_analyse(&rec, NULL, &a, NULL), FELDS_OK);
    const struct felds_loadcell_damping *d = &a.after_release;
    printf("# close modes: %.3f Hz at %.4f /s (+- %.4f), %.3f Hz at %.4f /s over %.2f s\n",
           d->frequency, d->rate, d->rate_error, d->near_frequency, d->near_rate, d->to - d->from);
    assert_true(d->found);
    assert_abs(d->frequency, 24, 0.1);
    assert_rel(d->rate, 1.87, 0.03);
    assert_abs(d->near_frequency, 30, 0.1);
    assert_rel(d->near_rate, 1.2, 0.03);
    assert_rel(d->time_5pct, log(20) / 1.87, 0.03);
    felds_loadcell_analysis_free(&a);
    free(rec.t), free(rec.v);
}

/* Volts through the chain, kilograms through g0, and a unit that is none of them refused. */
static void test_to_newtons(void **state)
{
    (void)state;
    double t[2] = {0, 1}, v[6] = {1, 2, 3, 4, 5, 6};
    struct felds_loadcell_recording rec = {.channels = 3, .n = 2, .t = t, .v = v};
    strcpy(rec.unit[0], "V"), strcpy(rec.unit[1], "kg"), strcpy(rec.unit[2], "mN");
    assert_int_equal(felds_loadcell_to_newtons(&rec, 2.94, NULL), FELDS_OK);
    assert_abs(v[0], 2.94, 1e-12);
    assert_abs(v[1], 2 * FELDS_G0, 1e-12);
    assert_abs(v[5], 6e-3, 1e-15);
    strcpy(rec.unit[1], "lbf");
    struct felds_error err;
    assert_int_equal(felds_loadcell_to_newtons(&rec, 1, &err), FELDS_ERR_UNIT);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_lvm_round_trip),
        cmocka_unit_test(test_deceleration_onset),
        cmocka_unit_test(test_other_rigs),
        cmocka_unit_test(test_malformed),
        cmocka_unit_test(test_lvm_layouts),
        cmocka_unit_test(test_analysis_of_a_known_drop),
        cmocka_unit_test(test_slow_impacts),
        cmocka_unit_test(test_balanced_rocking),
        cmocka_unit_test(test_close_modes),
        cmocka_unit_test(test_to_newtons),
    };
    return cmocka_run_group_tests(tests, felds_test_make_dir, felds_test_remove_dir);
}
