/* Output files: CSV content read back, nothing partial left behind, figures that are real
 * PNG/SVG/PDF files. */
#define _POSIX_C_SOURCE 200809L
#include "felds_test.h"

#include "felds/contour.h"
#include "felds/output.h"
#include "felds/plot.h"

#include <dirent.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

static char dir[256];

static int setup(void **state)
{
    (void)state;
    snprintf(dir, sizeof dir, "/tmp/felds-test-XXXXXX");
    return mkdtemp(dir) ? 0 : -1;
}

static int teardown(void **state)
{
    (void)state;
    DIR *d = opendir(dir);
    struct dirent *e;
    char path[512];
    while (d && (e = readdir(d)))
        if (e->d_name[0] != '.') {
            snprintf(path, sizeof path, "%s/%s", dir, e->d_name);
            unlink(path);
        }
    if (d)
        closedir(d);
    return rmdir(dir);
}

static int count_files(const char *part)
{
    DIR *d = opendir(dir);
    struct dirent *e;
    int n = 0;
    while (d && (e = readdir(d)))
        n += e->d_name[0] != '.' && strstr(e->d_name, part) != NULL;
    if (d)
        closedir(d);
    return n;
}

static char *slurp(const char *path, size_t *len)
{
    FILE *f = fopen(path, "rb");
    if (!f)
        return NULL;
    static char buf[1 << 20];
    *len = fread(buf, 1, sizeof buf - 1, f);
    buf[*len] = '\0';
    fclose(f);
    return buf;
}

static void test_csv_round_trip(void **state)
{
    (void)state;
    char path[512];
    assert_int_equal(felds_output_join(path, sizeof path, dir, "t.csv", NULL), FELDS_OK);
    static const char *const cols[] = {"t_s", "z_m", "vz_m_s"};
    const double data[] = {0, 0.365, -0.233, 0.001, 0.364767, NAN, 1e-300, -1.5e10, 2.0 / 3.0};
    assert_int_equal(felds_csv_write(path, cols, 3, 3, data, NULL), FELDS_OK);
    size_t len;
    char *text = slurp(path, &len);
    assert_non_null(text);
    assert_string_equal(text, "t_s,z_m,vz_m_s\n"
                              "0,0.365,-0.233\n"
                              "0.001,0.364767,\n"
                              "1e-300,-15000000000,0.666666666667\n");
    assert_int_equal(count_files(".tmp."), 0);
}

static void test_abort_leaves_destination(void **state)
{
    (void)state;
    char path[512];
    snprintf(path, sizeof path, "%s/keep.csv", dir);
    FILE *f = fopen(path, "w");
    fputs("old\n", f);
    fclose(f);
    struct felds_csv csv;
    static const char *const cols[] = {"x_m"};
    assert_int_equal(felds_csv_open(&csv, path, cols, 1, NULL), FELDS_OK);
    double v = 1;
    felds_csv_row(&csv, &v);
    assert_int_equal(count_files(".tmp."), 1); /* the content lives apart until commit */
    felds_csv_abort(&csv);
    assert_int_equal(count_files(".tmp."), 0);
    size_t len;
    assert_string_equal(slurp(path, &len), "old\n");
}

static void test_unwritable_destination(void **state)
{
    (void)state;
    struct felds_error err;
    felds_error_clear(&err);
    static const char *const cols[] = {"x_m"};
    double v = 1;
    assert_int_equal(felds_csv_write("/nonexistent-dir/x.csv", cols, 1, 1, &v, &err), FELDS_ERR_IO);
    assert_string_equal(err.source, "/nonexistent-dir/x.csv");
    assert_int_equal(felds_output_mkdir("/proc/felds", &err), FELDS_ERR_IO);
    assert_int_equal(felds_output_mkdir(dir, &err), FELDS_OK); /* existing is fine */
}

static void test_figures(void **state)
{
    (void)state;
    double x[50], y[50];
    for (int i = 0; i < 50; i++)
        x[i] = i, y[i] = sin(0.2 * i);
    struct felds_plot_series s = {x, y, 50, "sine", 0};
    double marker = 10;
    struct felds_plot p = {.title = "test",
                           .xlabel = "x (m)",
                           .ylabel = "y (T)",
                           .series = &s,
                           .nseries = 1,
                           .markers = &marker,
                           .nmarkers = 1};
    static const struct {
        const char *name, *magic;
    } kinds[] = {{"f.png", "\x89PNG"}, {"f.svg", "<?xml"}, {"f.pdf", "%PDF"}};
    for (int k = 0; k < 3; k++) {
        char path[512];
        snprintf(path, sizeof path, "%s/%s", dir, kinds[k].name);
        struct felds_error err;
        felds_error_clear(&err);
        int st = felds_plot_write(&p, path, &err);
        if (st != FELDS_OK)
            fail_msg("%s: %s", kinds[k].name, err.message);
        size_t len;
        char *text = slurp(path, &len);
        assert_non_null(text);
        assert_true(len > 1000);
        assert_memory_equal(text, kinds[k].magic, strlen(kinds[k].magic));
    }
    assert_int_equal(count_files(".tmp."), 0);
    char bad[512];
    snprintf(bad, sizeof bad, "%s/f.gif", dir);
    assert_int_equal(felds_plot_write(&p, bad, NULL), FELDS_ERR_INVALID);
    s.n = 1;
    snprintf(bad, sizeof bad, "%s/g.png", dir);
    assert_int_equal(felds_plot_write(&p, bad, NULL), FELDS_ERR_INVALID);
    assert_int_equal(count_files("g.png"), 0);
}

/* The level line r = 0.5 of r^2 on a grid: every segment end on the circle to O(h^2). */
static void test_contour_circle(void **state)
{
    (void)state;
    enum { N = 41 };
    static double v[N * N];
    for (int iz = 0; iz < N; iz++)
        for (int ix = 0; ix < N; ix++) {
            double x = -1 + 2.0 * ix / (N - 1), z = -1 + 2.0 * iz / (N - 1);
            v[iz * N + ix] = x * x + z * z;
        }
    struct felds_segment *seg;
    int count;
    assert_int_equal(felds_contour(v, N, N, -1, 1, -1, 1, 0.25, &seg, &count, NULL), FELDS_OK);
    assert_true(count > 40);
    double length = 0;
    for (int i = 0; i < count; i++) {
        for (int k = 0; k < 2; k++)
            assert_abs(hypot(seg[i].x[k], seg[i].z[k]), 0.5, 2e-3);
        length += hypot(seg[i].x[1] - seg[i].x[0], seg[i].z[1] - seg[i].z[0]);
    }
    assert_abs(length, 3.14159265358979, 5e-3); /* the circumference, pi */
    felds_contour_free(seg);
    assert_int_equal(felds_contour(v, N, N, -1, 1, -1, 1, 5.0, &seg, &count, NULL), FELDS_OK);
    assert_int_equal(count, 0);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_csv_round_trip),
        cmocka_unit_test(test_abort_leaves_destination),
        cmocka_unit_test(test_unwritable_destination),
        cmocka_unit_test(test_figures),
        cmocka_unit_test(test_contour_circle),
    };
    return cmocka_run_group_tests(tests, setup, teardown);
}
