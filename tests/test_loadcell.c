/* Load-cell recordings: LabVIEW files written and read back (decimal point and comma), the
 * text of other rigs, and malformed files refused with the line and column. */
#define _POSIX_C_SOURCE 200809L
#include "felds_test.h"

#include "felds/loadcell.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

static char dir[64];

static int make_dir(void **state)
{
    (void)state;
    strcpy(dir, "/tmp/felds-test-loadcell-XXXXXX");
    return mkdtemp(dir) ? 0 : -1;
}

static int remove_dir(void **state)
{
    (void)state;
    char cmd[128];
    snprintf(cmd, sizeof cmd, "rm -rf '%s'", dir);
    return system(cmd);
}

static const char *file_with(const char *name, const char *text)
{
    static char path[128];
    snprintf(path, sizeof path, "%s/%s", dir, name);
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
    snprintf(path, sizeof path, "%s/cells%d.lvm", dir, decimal_comma);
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
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_lvm_round_trip),
        cmocka_unit_test(test_other_rigs),
        cmocka_unit_test(test_malformed),
    };
    return cmocka_run_group_tests(tests, make_dir, remove_dir);
}
