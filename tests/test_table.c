/* Force tables: samples equal direct forces, thread-count independence, interpolation
 * accuracy and C1 continuity, prepared cells against the nodes, file round trips (felds CSV, CSV in other units, MATLAB-style
 * matrices), bad grids, and zero outside. */
#define _POSIX_C_SOURCE 200809L
#include "felds_test.h"

#include "felds/table.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

static struct felds_source coil;
static const struct felds_sphere sphere = {0.025, 0.003, 1000, 2.0};
static char dir[64];

static int setup(void **state)
{
    (void)state;
    felds_source_coil(&coil, 0.02, 0.035, 0.0264, 1100, 1.0626);
    const double c[3] = {0, 0, -0.0132}, ax[3] = {0, 0, 1};
    felds_source_place(&coil, c, ax);
    snprintf(dir, sizeof dir, "/tmp/felds-table-XXXXXX");
    return mkdtemp(dir) ? 0 : -1;
}

static int teardown(void **state)
{
    (void)state;
    char cmd[128];
    snprintf(cmd, sizeof cmd, "rm -rf %s", dir);
    return system(cmd);
}

static void make(struct felds_force_table *t, double x0, double x1, int nx, double z0, double z1,
                 int nz, int threads)
{
    struct felds_error err;
    felds_error_clear(&err);
    const struct felds_grid g = {x0, x1, nx, z0, z1, nz, 0, 0};
    const struct felds_table_options o = {FELDS_FORCE_MULTIPOLE, 1e-12, threads, NULL, NULL};
    int st = felds_force_table_make(t, &coil, 1, &sphere, &g, &o, &err);
    if (st != FELDS_OK)
        fail_msg("make: %s (%s)", err.message, err.key);
}

static void test_samples_and_threads(void **state)
{
    (void)state;
    struct felds_force_table a, b;
    make(&a, -0.02, 0.02, 9, 0.04, 0.08, 5, 1);
    make(&b, -0.02, 0.02, 9, 0.04, 0.08, 5, 2);
    /* across the axis of a coaxial coil: read at the distance from the axis, in any direction */
    assert_true(a.axisymmetric);
    double px[3] = {0.011, 0, 0.055}, py[3] = {0, 0.011, 0.055}, fxp[3], fyp[3];
    felds_force_table_eval(&a, px, fxp);
    felds_force_table_eval(&a, py, fyp);
    assert_true(fxp[0] < 0 && fxp[1] == 0 && fyp[0] == 0);
    assert_rel(fyp[1], fxp[0], 1e-12);
    assert_rel(fyp[2], fxp[2], 1e-12);
    for (int iz = 0; iz < 5; iz++)
        for (int ix = 0; ix < 9; ix++) {
            size_t k = (size_t)iz * 9 + ix;
            double p[3] = {-0.02 + 0.005 * ix, 0, 0.04 + 0.01 * iz};
            struct felds_force_result r;
            felds_sphere_force(&coil, 1, &sphere, p, FELDS_FORCE_MULTIPOLE, 1e-12, &r, NULL);
            assert_rel(a.fx[k], r.force[0], 1e-13);
            assert_rel(a.fz[k], r.force[2], 1e-13);
            assert_memory_equal(&a.fz[k], &b.fz[k], sizeof(double)); /* bit-identical */
            assert_memory_equal(&a.fx[k], &b.fx[k], sizeof(double));
        }
    /* mirror symmetry: Fx odd, Fz even */
    assert_rel(a.fx[0], -a.fx[8], 1e-15);
    assert_rel(a.fz[0], a.fz[8], 1e-15);
    felds_force_table_free(&a);
    felds_force_table_free(&b);
}

/* felds_force_table_prepare's cells give the nodes' interpolant to rounding, everywhere: in
 * cells at the edges, by the axis (mirrored when mapped), below the first row, in the far
 * tail, outside; and the unprepared reading is left as it was. */
static void expect_prepared_same(struct felds_force_table *t, double xmax, double zlo,
                                 double zhi)
{
    enum { POINTS = 2000 };
    static double before[POINTS][3];
    double p[POINTS][3];
    unsigned seed = 777;
    for (int k = 0; k < POINTS; k++) {
        for (int c = 0; c < 3; c++) {
            seed = seed * 1664525u + 1013904223u;
            p[k][c] = (seed >> 8) / 16777216.0;
        }
        p[k][0] = (2 * p[k][0] - 1) * 1.05 * xmax;
        p[k][1] = k % 3 ? 0 : (2 * p[k][1] - 1) * 0.5 * xmax;
        p[k][2] = zlo + p[k][2] * (zhi - zlo);
        felds_force_table_eval(t, p[k], before[k]);
    }
    struct felds_error err;
    assert_int_equal(felds_force_table_prepare(t, &err), FELDS_OK);
    assert_non_null(t->cells);
    double worst = 0;
    for (int k = 0; k < POINTS; k++) {
        double f[3];
        felds_force_table_eval(t, p[k], f);
        double size = fabs(before[k][0]) + fabs(before[k][1]) + fabs(before[k][2]);
        for (int c = 0; c < 3; c++) {
            if (size == 0)
                assert_true(f[c] == 0);
            else
                worst = fmax(worst, fabs(f[c] - before[k][c]) / size);
        }
    }
    if (!(worst < 1e-12))
        fail_msg("prepared cells differ from the nodes' interpolant by %g", worst);
}

static void test_interpolation(void **state)
{
    (void)state;
    struct felds_force_table t;
    make(&t, 0.0, 0.04, 41, 0.04, 0.1, 61, 0);
    assert_true(t.axisymmetric);
    /* off-grid points against direct forces: the 1 mm grid interpolates to ~1e-4 */
    const double pts[][3] = {{0.0105, 0, 0.0555}, {0.0, 0.0203, 0.0701}, {0.03, 0.01, 0.0833}};
    for (int i = 0; i < 3; i++) {
        double f[3];
        struct felds_force_result r;
        felds_force_table_eval(&t, pts[i], f);
        felds_sphere_force(&coil, 1, &sphere, pts[i], FELDS_FORCE_MULTIPOLE, 1e-12, &r, NULL);
        double scale =
            sqrt(r.force[0] * r.force[0] + r.force[1] * r.force[1] + r.force[2] * r.force[2]);
        for (int k = 0; k < 3; k++)
            assert_abs(f[k], r.force[k], 2e-4 * scale);
    }
    /* C1 across a cell boundary at x = 0.02: values and slopes agree from both sides */
    double h = 1e-7, l[3], c[3], r[3];
    const double pl[3] = {0.02 - h, 0, 0.0655}, pc[3] = {0.02, 0, 0.0655},
                 pr[3] = {0.02 + h, 0, 0.0655};
    felds_force_table_eval(&t, pl, l);
    felds_force_table_eval(&t, pc, c);
    felds_force_table_eval(&t, pr, r);
    double left = (c[2] - l[2]) / h, right = (r[2] - c[2]) / h;
    assert_abs(left, right, 1e-4 * fabs(left) + 1e-9);
    /* outside: zero; the scale multiplies */
    double unscaled = c[2], o[3];
    const double out[3] = {0, 0, 0.5}, below[3] = {0.01, 0, 0.02}, first[3] = {0.01, 0, 0.04};
    felds_force_table_eval(&t, out, o);
    assert_abs(o[0] + o[1] + o[2], 0, 0);
    double b[3], f0[3]; /* between the face and the first row (z0 = 40 mm) the row holds */
    felds_force_table_eval(&t, below, b);
    felds_force_table_eval(&t, first, f0);
    assert_rel(b[2], f0[2], 1e-15);
    /* an edge given in other units (100 mm, 0.1 m) lies on the grid to within rounding: the
     * edge's force, not 0; a micrometre out is outside */
    const double top[3] = {0.01, 0, 0.1}, top_rounded[3] = {0.01, 0, nextafter(0.1, 1) + 1e-17},
                 top_out[3] = {0.01, 0, 0.100001};
    double e[3], er[3];
    felds_force_table_eval(&t, top, e);
    felds_force_table_eval(&t, top_rounded, er);
    assert_true(e[2] != 0 && er[2] == e[2]);
    assert_true(felds_force_table_covers(&t, top_rounded) && !felds_force_table_covers(&t, top_out));
    felds_force_table_eval(&t, top_out, er);
    assert_true(er[2] == 0);
    t.scale = 1.33;
    felds_force_table_eval(&t, pc, r);
    assert_rel(r[2], 1.33 * unscaled, 1e-15);
    /* a grid changed by hand after felds made the table is read as it is now: stretched
     * twice across, the same forces at twice the distance from the axis */
    t.scale = 1;
    const double twice[3] = {0.04, 0, 0.0655};
    t.x1 *= 2;
    felds_force_table_eval(&t, twice, r);
    assert_rel(r[0], c[0], 1e-14);
    assert_rel(r[2], c[2], 1e-14);
    t.x1 /= 2;
    expect_prepared_same(&t, 0.04, 0.02, 0.12);
    felds_force_table_free(&t);
    assert_null(t.cells);
}

static void test_csv_round_trip_and_units(void **state)
{
    (void)state;
    struct felds_force_table t, back;
    make(&t, 0.0, 0.02, 5, 0.05, 0.07, 3, 0);
    char path[128];
    snprintf(path, sizeof path, "%s/t.csv", dir);
    assert_int_equal(felds_force_table_write_csv(&t, path, NULL), FELDS_OK);
    assert_int_equal(felds_force_table_read_csv(&back, path, NULL), FELDS_OK);
    assert_int_equal(back.nx, 5);
    assert_int_equal(back.nz, 3);
    assert_true(back.axisymmetric);
    for (int k = 0; k < 15; k++)
        assert_rel(back.fz[k], t.fz[k], 1e-11);
    felds_force_table_free(&back);

    /* the same in mm and mN, rows shuffled, columns in another order */
    snprintf(path, sizeof path, "%s/mm.csv", dir);
    FILE *f = fopen(path, "w");
    fprintf(f, "fz_mN,z_mm,x_mm,fx_mN\n");
    for (int k = 14; k >= 0; k--)
        fprintf(f, "%.15g,%.15g,%.15g,%.15g\n", 1e3 * t.fz[k], 50.0 + 10.0 * (k / 5), 5.0 * (k % 5),
                1e3 * t.fx[k]);
    fclose(f);
    assert_int_equal(felds_force_table_read_csv(&back, path, NULL), FELDS_OK);
    assert_rel(back.z1, 0.07, 1e-15);
    for (int k = 0; k < 15; k++) {
        assert_rel(back.fz[k], t.fz[k], 1e-13);
        assert_rel(back.fx[k] + 1e-30, t.fx[k] + 1e-30, 1e-13);
    }
    felds_force_table_free(&back);
    felds_force_table_free(&t);
}

static void write_matrix(const char *name, int rows, int cols, double (*value)(int, int))
{
    char path[128];
    snprintf(path, sizeof path, "%s/%s", dir, name);
    FILE *f = fopen(path, "w");
    for (int r = 0; r < rows; r++) {
        for (int c = 0; c < cols; c++)
            fprintf(f, "%s%.10g", c ? "," : "", value(r, c));
        fputc('\n', f);
    }
    fclose(f);
}

/* meshgrid(X = 0:10:40 mm along the axis, Y = -10:10:10 mm): rows follow Y, columns X */
static double mx(int r, int c)
{
    (void)r;
    return 10.0 * c;
}
static double my(int r, int c)
{
    (void)c;
    return -10.0 + 10.0 * r;
}
static double mfx(int r, int c)
{
    return -0.001 * (c + 1) * (r + 1);
}
static double mfy(int r, int c)
{
    return 0.0005 * (r - 1) * c;
}

static void test_matrices(void **state)
{
    (void)state;
    write_matrix("X.txt", 3, 5, mx);
    write_matrix("Y.txt", 3, 5, my);
    write_matrix("FX.txt", 3, 5, mfx);
    write_matrix("FY.txt", 3, 5, mfy);
    char p[4][128];
    const char *paths[4] = {p[0], p[1], p[2], p[3]};
    const char *names[4] = {"X.txt", "Y.txt", "FX.txt", "FY.txt"};
    for (int i = 0; i < 4; i++)
        snprintf(p[i], sizeof p[i], "%s/%s", dir, names[i]);
    struct felds_force_table t;
    struct felds_error err;
    felds_error_clear(&err);
    int st = felds_force_table_read_matrices(&t, paths, 1e-3, 1.0, &err);
    if (st != FELDS_OK)
        fail_msg("%s", err.message);
    assert_int_equal(t.nz, 5); /* X is the axis */
    assert_int_equal(t.nx, 3);
    assert_false(t.axisymmetric);
    assert_rel(t.z1, 0.04, 1e-15);
    assert_rel(t.x0, -0.01, 1e-15);
    /* grid point (x = 10 mm: r = 2, z = 30 mm: c = 3) */
    assert_rel(t.fz[3 * 3 + 2], mfx(2, 3), 1e-15);
    assert_rel(t.fx[3 * 3 + 2], mfy(2, 3), 1e-15);
    felds_force_table_free(&t);
    /* sizes that differ are refused */
    write_matrix("FY.txt", 2, 5, mfy);
    assert_int_equal(felds_force_table_read_matrices(&t, paths, 1e-3, 1.0, NULL), FELDS_ERR_SYNTAX);
}

/* The table made with error control meets its tolerance at points it never looked at (a
 * pseudo-random scatter against the exact force), is the same for one thread and two, and
 * says so when the tolerance needs more nodes than it may have. */
static void test_adaptive(void **state)
{
    (void)state;
    const double R = sphere.radius, z0 = R + 1e-3, top = 0.32;
    struct felds_force_table a, b;
    struct felds_error err;
    felds_error_clear(&err);
    struct felds_table_options o = {FELDS_FORCE_MULTIPOLE, 1e-9, 1, NULL, NULL};
    struct felds_table_accuracy acc = {1e-3, 1e-5, 0, 0, 0, 0};
    if (felds_force_table_make_adaptive(&a, &coil, 1, &sphere, top, z0, top, 0.021, 0.25 * R, &o,
                                        &acc, &err) != FELDS_OK)
        fail_msg("adaptive: %s", err.message);
    assert_true(a.axisymmetric && a.far_tail && a.error_ratio <= 1 && a.nx > 17);
    /* about one exact force per node: the settled cells' nodes and checks cost none */
    if (!(acc.evaluations > (long)a.nx * a.nz / 2 && acc.evaluations < 2L * a.nx * a.nz))
        fail_msg("%ld exact forces for %d x %d nodes", acc.evaluations, a.nx, a.nz);
    assert_true(acc.verified_ratio > 0 && acc.verified_ratio <= 2);
    o.threads = 2;
    assert_int_equal(felds_force_table_make_adaptive(&b, &coil, 1, &sphere, top, z0, top, 0.021,
                                                     0.25 * R, &o, &acc, &err),
                     FELDS_OK);
    assert_int_equal(a.nx, b.nx);
    assert_int_equal(a.nz, b.nz);
    assert_memory_equal(a.fz, b.fz, sizeof *a.fz * (size_t)a.nx * a.nz);
    unsigned state_ = 12345;
    double worst = 0;
    for (int k = 0; k < 200; k++) {
        state_ = state_ * 1664525u + 1013904223u;
        double u = (state_ >> 8) / 16777216.0;
        state_ = state_ * 1664525u + 1013904223u;
        double v = (state_ >> 8) / 16777216.0;
        /* spread like the nodes: dense near the axis and the face */
        double p[3] = {0.021 * sinh(u * asinh(top / 0.021)) * 0.7071, 0,
                       z0 + 0.25 * R * expm1(v * log1p((top - z0) / (0.25 * R)))};
        p[1] = p[0];
        double f[3];
        struct felds_force_result r;
        felds_force_table_eval(&a, p, f);
        assert_int_equal(felds_sphere_force(&coil, 1, &sphere, p, FELDS_FORCE_MULTIPOLE, 1e-9, &r,
                                            NULL),
                         FELDS_OK);
        double e = sqrt(pow(f[0] - r.force[0], 2) + pow(f[1] - r.force[1], 2) +
                        pow(f[2] - r.force[2], 2));
        double norm = sqrt(pow(r.force[0], 2) + pow(r.force[1], 2) + pow(r.force[2], 2));
        worst = fmax(worst, e / fmax(1e-3 * norm, 1e-5));
    }
    /* between the checked points (cell centres) the error may be a little larger */
    if (!(worst < 2))
        fail_msg("the table misses its tolerance by %g at an unchecked point", worst);
    felds_force_table_free(&b);
    acc.max_points = (long)a.nx * a.nz - 1;
    assert_int_equal(felds_force_table_make_adaptive(&b, &coil, 1, &sphere, top, z0, top, 0.021,
                                                     0.25 * R, &o, &acc, &err),
                     FELDS_ERR_NUMERIC);
    assert_non_null(strstr(err.message, "would need more than"));
    expect_prepared_same(&a, top, 0.0, 1.2 * top);
    felds_force_table_free(&a);
}

static void test_bad_inputs(void **state)
{
    (void)state;
    char path[128];
    snprintf(path, sizeof path, "%s/gap.csv", dir);
    FILE *f = fopen(path, "w");
    fputs("x_m,z_m,fx_N,fz_N\n0,0,1,1\n0.001,0,1,1\n0,0.001,1,1\n", f); /* 3 of 4 points */
    fclose(f);
    struct felds_force_table t;
    struct felds_error err;
    felds_error_clear(&err);
    assert_int_equal(felds_force_table_read_csv(&t, path, &err), FELDS_ERR_SYNTAX);
    assert_non_null(strstr(err.message, "regular"));
    f = fopen(path, "w");
    fputs("x_s,z_m,fx_N,fz_N\n", f); /* a time is no length */
    fclose(f);
    assert_int_equal(felds_force_table_read_csv(&t, path, &err), FELDS_ERR_SYNTAX);
    assert_int_equal(felds_force_table_read_csv(&t, "/nonexistent.csv", &err), FELDS_ERR_NOFILE);
    /* a grid where the sphere would reach the winding names the point */
    const struct felds_grid g = {0.0, 0.03, 4, 0.01, 0.05, 5, 0, 0};
    const struct felds_table_options o = {FELDS_FORCE_MULTIPOLE, 0, 1, NULL, NULL};
    int st = felds_force_table_make(&t, &coil, 1, &sphere, &g, &o, &err);
    assert_int_equal(st, FELDS_ERR_RANGE);
    assert_non_null(strstr(err.key, "point x="));
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_samples_and_threads),
        cmocka_unit_test(test_interpolation),
        cmocka_unit_test(test_csv_round_trip_and_units),
        cmocka_unit_test(test_matrices),
        cmocka_unit_test(test_adaptive),
        cmocka_unit_test(test_bad_inputs),
    };
    return cmocka_run_group_tests(tests, setup, teardown);
}
