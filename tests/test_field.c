/* Thick-coil axial field against independent references: a numerical integral of loop
 * fields over the winding (GSL), Ampère's law along the axis, the thin-sheet limit and the
 * far-field dipole. */
#include "felds_test.h"

#include "felds/constants.h"
#include "felds/field.h"

#include <gsl/gsl_errno.h>
#include <gsl/gsl_integration.h>

static const double a = 0.020, b = 0.035, len = 0.0264, n = 1100, cur = 1.0625737898465166;

/* On-axis field of one loop: mu0 I R^2 / (2 (R^2 + z^2)^(3/2)). */
static double loop_bz(double radius, double current, double z)
{
    double s = radius * radius + z * z;
    return FELDS_MU0 * current * radius * radius / (2.0 * s * sqrt(s));
}

/* The winding as a grid of loops: Gauss-Legendre in r and in z over the cross-section. */
static double integrated_bz(double z)
{
    enum { ORDER = 64 }; /* a tabulated order: GSL computes others less accurately */
    gsl_integration_glfixed_table *t = gsl_integration_glfixed_table_alloc(ORDER);
    double j = n * cur / ((b - a) * len), sum = 0;
    for (int i = 0; i < ORDER; i++) {
        double r, wr, zz, wz;
        gsl_integration_glfixed_point(a, b, (size_t)i, &r, &wr, t);
        for (int k = 0; k < ORDER; k++) {
            gsl_integration_glfixed_point(-len / 2, len / 2, (size_t)k, &zz, &wz, t);
            sum += wr * wz * loop_bz(r, j, z - zz);
        }
    }
    gsl_integration_glfixed_table_free(t);
    return sum;
}

static void test_against_integrated_loops(void **state)
{
    (void)state;
    const double zs[] = {0.0, 0.005, -0.0132, 0.0132, 0.05, -0.2, 0.34};
    for (size_t i = 0; i < sizeof zs / sizeof zs[0]; i++)
        assert_rel(felds_thick_coil_axial_field(a, b, len, n, cur, zs[i]), integrated_bz(zs[i]),
                   1e-12); /* the closed form's difference loses ~ log10(|z| / L) digits */
}

static double bz_for_gsl(double z, void *p)
{
    (void)p;
    return felds_thick_coil_axial_field(a, b, len, n, cur, z);
}

/* Ampère: the line integral of B along the whole axis is mu0 N I. The field is even in z;
 * beyond Z the dipole tail mu0 m / (4 pi Z^2) is added in closed form. */
static void test_ampere_along_axis(void **state)
{
    (void)state;
    gsl_set_error_handler_off();
    gsl_integration_workspace *w = gsl_integration_workspace_alloc(1000);
    gsl_function f = {bz_for_gsl, NULL};
    const double edges[] = {0, 0.0132, 0.1, 1, 10, 100};
    double total = 0;
    for (int i = 0; i + 1 < 6; i++) {
        double part, abserr;
        assert_int_equal(gsl_integration_qag(&f, edges[i], edges[i + 1],
                                             1e-13 * FELDS_MU0 * n * cur, 1e-11, 1000,
                                             GSL_INTEG_GAUSS61, w, &part, &abserr),
                         0);
        total += 2 * part;
    }
    gsl_integration_workspace_free(w);
    double m = n * cur * FELDS_PI * (a * a + a * b + b * b) / 3.0, zmax = edges[5];
    total += 2 * FELDS_MU0 * m / (4 * FELDS_PI * zmax * zmax);
    assert_rel(total, FELDS_MU0 * n * cur, 1e-10);
}

static void test_thin_sheet_limit(void **state)
{
    (void)state;
    /* b -> a: a current sheet, mu0 n I / 2 [cos at both ends] */
    double r = 0.03, t = 1e-7, z = 0.01, h = len / 2;
    double sheet =
        0.5 * FELDS_MU0 * (n / len) * cur * ((z + h) / hypot(r, z + h) - (z - h) / hypot(r, z - h));
    assert_rel(felds_thick_coil_axial_field(r, r + t, len, n, cur, z), sheet, 1e-5);
}

static void test_far_field_dipole(void **state)
{
    (void)state;
    /* m = N I pi <r^2>, <r^2> = (a^2 + a b + b^2) / 3 over the radial build */
    double m = n * cur * FELDS_PI * (a * a + a * b + b * b) / 3.0, z = 20.0;
    assert_rel(felds_thick_coil_axial_field(a, b, len, n, cur, z),
               FELDS_MU0 * m / (2 * FELDS_PI * z * z * z), 1e-5);
    /* odd symmetry of the sheet integral makes the field even in z */
    assert_rel(felds_thick_coil_axial_field(a, b, len, n, cur, -0.07),
               felds_thick_coil_axial_field(a, b, len, n, cur, 0.07), 1e-15);
}

/* Against the closed form evaluated with 50 digits (mpmath): near, where the closed form
 * holds, and far, where its two end terms cancel and felds sums the far-field series
 * instead: 3e-12 at 12 cm, 8e-10 at 10 m and 1e-3 at 1 km before it; now 1e-12 anywhere,
 * either side of the switch to the series (at 1.5 R = 5.61 cm, R = sqrt(b^2 + (L/2)^2)), and a
 * million metres away the dipole's field, which the coil's then is to 1e-15. */
static void test_precision_at_any_distance(void **state)
{
    (void)state;
    static const struct {
        double z, b;
    } ref[] = {{0, 0.02442802604477189656215723},       {0.05, 0.003191906413501745364716625},
               {0.0482, 0.003474241527194452012190104},  {0.0656, 0.001632310021176096317476899},
               {0.0658, 0.001619488600232103923087408},
               {0.1182, 0.0003226378454279455353861246}, {0.1882, 8.318530872948754764601078e-5},
               {0.3, 2.086458788663408442817631e-5},   {1, 5.686328195763507822060472e-7},
               {10, 5.691534084181214958227916e-10},   {100, 5.691586167595285888554405e-13},
               {1000, 5.691586688431878431631567e-16}, {-10, 5.691534084181214958227916e-10}};
    for (size_t i = 0; i < sizeof ref / sizeof ref[0]; i++)
        assert_rel(felds_thick_coil_axial_field(a, b, len, n, cur, ref[i].z), ref[i].b, 1e-12);
    double m = n * cur * FELDS_PI * (a * a + a * b + b * b) / 3.0, far = 1e6;
    assert_rel(felds_thick_coil_axial_field(a, b, len, n, cur, far),
               FELDS_MU0 * m / (2 * FELDS_PI * far * far * far), 1e-12);
}

/* Off the axis, against the coils' loops integrated over the winding with 50 digits (mpmath,
 * tests/reference/coil_far_field.py), on both sides of the switch to the exterior multipole
 * series at 1.5 R (R = sqrt(b^2 + (L/2)^2)): at 1.3 R and 1.7 R, 1.5 R at 60 degrees, 3 R on
 * the axis, for a thick, a thin-walled, a long and a flat solid winding (one ampere-turn). */
static void test_off_axis_at_any_distance(void **state)
{
    (void)state;
    static const double ref[][7] = { /* a, b, L, rho, z, B_rho, B_z */
        {0.02, 0.035, 0.0264, 0.024314170765214264243, 0.042113379109256953569, 1.8204495978029773007e-6, 2.4737512576343794038e-6},
        {0.02, 0.035, 0.0264, 0.048592360510681100272, 0.028054812421401074126, 2.062895454345104386e-6, -6.6465424935113888874e-8},
        {0.02, 0.035, 0.0264, 0.06359090815517576802, 0, 0, -1.1214677696602532338e-6},
        {0.02, 0.035, 0.0264, 0.0, 0.11221924968560429651, 0.0, 3.2025147624074592196e-7},
        {0.0349, 0.035, 0.0264, 0.024314170765214264243, 0.042113379109256953569, 2.1869534924249446069e-6, 3.5789818209945219332e-6},
        {0.0349, 0.035, 0.0264, 0.048592360510681100272, 0.028054812421401074126, 3.4663501505146096259e-6, 2.6014706871520865813e-7},
        {0.0349, 0.035, 0.0264, 0.06359090815517576802, 0, 0, -1.9717592375674099295e-6},
        {0.0349, 0.035, 0.0264, 0.0, 0.11221924968560429651, 0.0, 4.8344428605228250356e-7},
        {0.005, 0.01, 0.2, 0.065324191537285786756, 0.11314481870593986682, 1.9784331911299637211e-8, 2.374744787579028332e-9},
        {0.005, 0.01, 0.2, 0.13055171389146907711, 0.075374067158406677027, 3.9640959572196435671e-9, -2.5036382984976009591e-9},
        {0.005, 0.01, 0.2, 0.17084788555905513459, 0, 0, -2.3648098906337872301e-9},
        {0.005, 0.01, 0.2, 0.0, 0.30149626863362670811, 0.0, 1.6858345440552919966e-9},
        {0.0, 0.03, 0.002, 0.019510830325744724696, 0.033793749422045491636, 1.2554234699342402392e-6, 1.7491043700734317813e-6},
        {0.0, 0.03, 0.002, 0.038992787794667874965, 0.022512496529705451573, 1.5468047649794606097e-6, 7.9746633881889688357e-8},
        {0.0, 0.03, 0.002, 0.051028325467332356898, 0, 0, -9.3288441727259284886e-7},
        {0.0, 0.03, 0.002, 0.0, 0.09004998611882180629, 0.0, 2.3472390040940825876e-7},
    };
    for (size_t i = 0; i < sizeof ref / sizeof ref[0]; i++) {
        const double *r = ref[i];
        double br, bz, size = hypot(r[5], r[6]);
        felds_coil_field_cyl(r[0], r[1], r[2], 1.0, 1.0, r[3], r[4], &br, &bz);
        assert_abs(br, r[5], 1e-13 * size);
        assert_abs(bz, r[6], 1e-13 * size);
    }
    /* either side of the switch, the direct integral and the series meet */
    double big_r = hypot(b, 0.5 * len);
    for (double angle = 0; angle < 1.6; angle += 0.25) {
        double lo[2], hi[2], r_lo = 1.5 * big_r * (1 - 4e-16),
               r_hi = 1.5 * big_r * (1 + 4e-16);
        felds_coil_field_cyl(a, b, len, n, cur, r_lo * sin(angle), r_lo * cos(angle), &lo[0], &lo[1]);
        felds_coil_field_cyl(a, b, len, n, cur, r_hi * sin(angle), r_hi * cos(angle), &hi[0], &hi[1]);
        double size = hypot(lo[0], lo[1]);
        assert_abs(hi[0], lo[0], 1e-13 * size);
        assert_abs(hi[1], lo[1], 1e-13 * size);
    }
}

static void test_invalid_geometry(void **state)
{
    (void)state;
    assert_true(isnan(felds_thick_coil_axial_field(0.03, 0.02, len, n, cur, 0)));
    assert_true(isnan(felds_thick_coil_axial_field(-0.01, 0.02, len, n, cur, 0)));
    assert_true(isnan(felds_thick_coil_axial_field(a, b, 0, n, cur, 0)));
    /* a solid coil (r_inner = 0) is valid */
    assert_true(isfinite(felds_thick_coil_axial_field(0, b, len, n, cur, 0)));
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_against_integrated_loops), cmocka_unit_test(test_ampere_along_axis),
        cmocka_unit_test(test_thin_sheet_limit),         cmocka_unit_test(test_far_field_dipole),
        cmocka_unit_test(test_invalid_geometry),
        cmocka_unit_test(test_precision_at_any_distance),
        cmocka_unit_test(test_off_axis_at_any_distance),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
