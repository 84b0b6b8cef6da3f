/* Unit parser: conversions checked by hand, and every kind of bad quantity. */
#include "felds_test.h"

#include "felds/constants.h"
#include "felds/units.h"

#include <string.h>

static double q(const char *text, const char *unit)
{
    double v = -1;
    struct felds_error err;
    felds_error_clear(&err);
    int st = felds_quantity_parse(text, unit, &v, &err);
    if (st != FELDS_OK)
        fail_msg("'%s' as %s: %s", text, unit, err.message);
    return v;
}

static int q_status(const char *text, const char *unit, struct felds_error *err)
{
    double v;
    felds_error_clear(err);
    return felds_quantity_parse(text, unit, &v, err);
}

static void test_lengths_masses_angles(void **state)
{
    (void)state;
    assert_rel(q("34 cm", "m"), 0.34, 1e-15);
    assert_rel(q("0.6 mm", "m"), 6e-4, 1e-15);
    assert_rel(q("0.6mm", "m"), 6e-4, 1e-15);
    assert_rel(q("5 um", "m"), 5e-6, 1e-15);
    assert_rel(q("5 \xc2\xb5m", "m"), 5e-6, 1e-15); /* µm */
    assert_rel(q("150 g", "kg"), 0.150, 1e-15);
    assert_rel(q("2.2 kg", "kg"), 2.2, 1e-15);
    assert_rel(q("2.5 deg", "rad"), 2.5 * FELDS_PI / 180, 1e-15);
    assert_rel(q("-2.5 deg", "rad"), -2.5 * FELDS_PI / 180, 1e-15);
    assert_rel(q("0.1 rad", "rad"), 0.1, 1e-15);
    assert_rel(q("0.34", "m"), 0.34, 0); /* a bare number is SI */
}

static void test_derived_units(void **state)
{
    (void)state;
    assert_rel(q("9.81 m/s^2", "m/s^2"), 9.81, 1e-15);
    assert_rel(q("1 g0", "m/s^2"), 9.80665, 1e-15);
    assert_rel(q("13 W", "W"), 13, 0);
    assert_rel(q("10 mN", "N"), 0.01, 1e-15);
    assert_rel(q("35 N/m", "kg/s^2"), 35, 1e-15); /* N/m is kg s^-2 */
    assert_rel(q("1.68e-8 Ohm m", "Ohm m"), 1.68e-8, 1e-15);
    assert_rel(q("1.68e-8 \xce\xa9\xc2\xb7m", "Ohm m"), 1.68e-8, 1e-15); /* Ω·m */
    assert_rel(q("2 mV/V", ""), 2e-3, 1e-15);
    assert_rel(q("7.87 g/cm^3", "kg/m^3"), 7870, 1e-14);
    assert_rel(q("80 GPa", "Pa"), 8e10, 1e-15);
    assert_rel(q("4950 Hz", "Hz"), 4950, 0);
    assert_rel(q("4.95 kHz", "1/s"), 4950, 1e-15);
    assert_rel(q("2 min", "s"), 120, 0);
    assert_rel(q("10 G", "T"), 1e-3, 1e-15); /* gauss */
    assert_rel(q("1.2 mT", "T"), 1.2e-3, 1e-15);
    assert_rel(q("20 W/(m K)", "W/m/K"), 20, 0);
    assert_rel(q("1 m\xc2\xb2", "m^2"), 1, 0); /* m² */
    assert_rel(q("0.8 A m^2", "A m^2"), 0.8, 0);
    assert_rel(q("5 %", ""), 0.05, 1e-15);
}

static void test_wrong_dimension(void **state)
{
    (void)state;
    struct felds_error err;
    assert_int_equal(q_status("2 kg", "m", &err), FELDS_ERR_UNIT);
    assert_non_null(strstr(err.message, "kg"));
    assert_int_equal(q_status("2.5 deg", "m", &err), FELDS_ERR_UNIT);
    assert_int_equal(q_status("3 m", "rad", &err), FELDS_ERR_UNIT);
    assert_int_equal(q_status("1 g", "m/s^2", &err), FELDS_ERR_UNIT); /* gram, not g0 */
    assert_int_equal(q_status("13 W", "V", &err), FELDS_ERR_UNIT);
}

static void test_bad_numbers_and_units(void **state)
{
    (void)state;
    struct felds_error err;
    assert_int_equal(q_status("2 furlong", "m", &err), FELDS_ERR_UNIT);
    assert_non_null(strstr(err.message, "furlong"));
    assert_int_equal(q_status("abc", "m", &err), FELDS_ERR_TYPE);
    assert_int_equal(q_status("", "m", &err), FELDS_ERR_TYPE);
    assert_int_equal(q_status("cm", "m", &err), FELDS_ERR_TYPE);
    assert_int_equal(q_status("0x10", "m", &err), FELDS_ERR_TYPE);
    assert_int_equal(q_status("1.2.3 m", "m", &err), FELDS_ERR_TYPE);
    assert_int_equal(q_status("nan", "m", &err), FELDS_ERR_RANGE);
    assert_int_equal(q_status("-inf m", "m", &err), FELDS_ERR_RANGE);
    assert_int_equal(q_status("1e999 m", "m", &err), FELDS_ERR_RANGE);
    assert_int_equal(q_status("1e307 km", "m", &err), FELDS_ERR_RANGE);
    assert_int_equal(q_status("2 m^x", "m", &err), FELDS_ERR_UNIT);
    /* trailing junk: a stray parenthesis, an operator with nothing after it */
    assert_int_equal(q_status("25mm)", "m", &err), FELDS_ERR_UNIT);
    assert_int_equal(q_status("25 (mm", "m", &err), FELDS_ERR_UNIT);
    assert_int_equal(q_status("25 mm/", "m", &err), FELDS_ERR_UNIT);
    assert_int_equal(q_status("25 mm*", "m", &err), FELDS_ERR_UNIT);
    assert_rel(q("1 N/(m s)", "kg/s^2/s"), 1.0, 1e-15); /* N/(m s) = kg s^-3: balanced is fine */
}

static void test_unit_parse(void **state)
{
    (void)state;
    struct felds_unit a, b;
    assert_int_equal(felds_unit_parse("kg m/s^2", &a, NULL), FELDS_OK);
    assert_int_equal(felds_unit_parse("N", &b, NULL), FELDS_OK);
    assert_true(felds_unit_same_dimension(&a, &b));
    assert_rel(a.scale, 1.0, 0);
    assert_int_equal(felds_unit_parse("kWh", &a, NULL), FELDS_ERR_UNIT);
    assert_int_equal(felds_unit_parse("mm^3", &a, NULL), FELDS_OK);
    assert_rel(a.scale, 1e-9, 1e-15);
    assert_int_equal(a.dim[0], 3);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_lengths_masses_angles),
        cmocka_unit_test(test_derived_units),
        cmocka_unit_test(test_wrong_dimension),
        cmocka_unit_test(test_bad_numbers_and_units),
        cmocka_unit_test(test_unit_parse),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
