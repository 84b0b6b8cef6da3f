/* Coil design against values derived by hand and against the thesis's own numbers. */
#include "felds_test.h"

#include "felds/coil.h"
#include "felds/constants.h"

#include <string.h>

static struct felds_coil_spec table_2_1(void)
{
    struct felds_coil_spec s;
    felds_coil_spec_init(&s);
    s.voltage = 12;
    s.wire_diameter = 0.6e-3;
    s.r_inner = 0.020;
    s.r_outer = 0.035;
    s.turns = 1100;
    return s;
}

/* By hand: R = rho N pi (a + b) / (pi d^2 / 4) = 4 rho N (a + b) / d^2
 *            = 4 * 1.68e-8 * 1100 * 0.055 / 3.6e-7 = 11.293333... Ohm;
 * L = N d^2 / (b - a) at fill pi/4 = 1100 * 3.6e-7 / 0.015 = 26.4 mm. */
static void test_table_2_1_by_hand(void **state)
{
    (void)state;
    struct felds_coil_spec s = table_2_1();
    struct felds_coil_design d;
    assert_int_equal(felds_coil_design(&s, &d, NULL), FELDS_OK);
    assert_int_equal(d.turns, 1100);
    assert_rel(d.length, 0.0264, 1e-13);
    assert_rel(d.layers, 25.0, 1e-13);
    assert_rel(d.turns_per_layer, 44.0, 1e-13);
    assert_rel(d.mean_turn_length, 0.055 * FELDS_PI, 1e-15);
    assert_rel(d.wire_length, 1100 * 0.055 * FELDS_PI, 1e-15);
    assert_rel(d.resistance, 4 * 1.68e-8 * 1100 * 0.055 / 3.6e-7, 1e-13);
    assert_rel(d.current, 12 / 11.293333333333333, 1e-13);
    assert_rel(d.power, 144 / 11.293333333333333, 1e-13);
    assert_rel(d.copper_mass, 8960 * FELDS_PI * 0.09e-6 * 1100 * 0.055 * FELDS_PI, 1e-13);
    assert_rel(d.current_density, 1100 * d.current / (0.015 * 0.0264), 1e-13);
}

/* The thesis's numbers: Table 2.1 (hypothesized: 1.1 A, 13 W, 180 m) and Fig. 2.1 (the 9 W
 * industrial magnet: 12 V, 690 mA, 1520 turns of 0.512 mm, 15.6-28.6 mm, 212 m). */
static void test_thesis_numbers(void **state)
{
    (void)state;
    struct felds_coil_spec s = table_2_1();
    struct felds_coil_design d;
    assert_int_equal(felds_coil_design(&s, &d, NULL), FELDS_OK);
    assert_rel(d.current, 1.1, 0.04);
    assert_rel(d.power, 13.0, 0.03);
    assert_rel(d.wire_length, 180.0, 0.06); /* the thesis's winding stops short: see docs */

    s.wire_diameter = 0.512e-3;
    s.r_inner = 0.0156;
    s.r_outer = 0.0286;
    s.turns = 1520;
    assert_int_equal(felds_coil_design(&s, &d, NULL), FELDS_OK);
    assert_rel(d.wire_length, 212.0, 0.01);
    assert_rel(d.current, 0.690, 0.015);
    assert_rel(d.power, 12 * 0.690, 0.015);
}

static void test_length_gives_turns(void **state)
{
    (void)state;
    struct felds_coil_spec s = table_2_1();
    struct felds_coil_design d;
    s.turns = 0;
    s.length = 0.0264 + 1e-9;
    assert_int_equal(felds_coil_design(&s, &d, NULL), FELDS_OK);
    assert_int_equal(d.turns, 1100);
    s.length = 0.0264 - 1e-7; /* a whisker short of 1100 turns: rounds down */
    assert_int_equal(felds_coil_design(&s, &d, NULL), FELDS_OK);
    assert_int_equal(d.turns, 1099);
    s.fill = 0.5 * s.fill; /* half the copper per window: half the turns */
    s.length = 0.0264;
    assert_int_equal(felds_coil_design(&s, &d, NULL), FELDS_OK);
    assert_int_equal(d.turns, 550);
}

static void test_imposed_current(void **state)
{
    (void)state;
    struct felds_coil_spec s = table_2_1();
    struct felds_coil_design d;
    s.current = 1.1;
    assert_int_equal(felds_coil_design(&s, &d, NULL), FELDS_OK);
    assert_rel(d.current, 1.1, 0);
    assert_rel(d.voltage, 1.1 * d.resistance, 1e-15);
    assert_rel(d.power, 1.21 * d.resistance, 1e-15);
}

/* §6.1.2: same resistance and voltage for a new geometry. */
static void test_keep_electrical(void **state)
{
    (void)state;
    struct felds_coil_spec s = table_2_1();
    struct felds_coil_design from, to;
    assert_int_equal(felds_coil_design(&s, &from, NULL), FELDS_OK);
    s.r_inner = 0.035;
    s.r_outer = 0.050;
    assert_int_equal(felds_coil_redesign(&from, &s, &to, NULL), FELDS_OK);
    /* same wire, same length of wire: N' = N (20 + 35) / (35 + 50) = 711.76 -> 712 */
    assert_int_equal(to.turns, 712);
    assert_rel(to.resistance, from.resistance, 0.5 / 712);
    assert_rel(to.current, from.current, 0.5 / 712);
    assert_rel(to.power, from.power, 0.5 / 712);
    assert_rel(to.voltage, 12, 0);
    /* a thicker wire needs (d'/d)^2 times the length for the same resistance */
    s.r_inner = 0.020;
    s.r_outer = 0.035;
    s.wire_diameter = 0.849e-3;
    assert_int_equal(felds_coil_redesign(&from, &s, &to, NULL), FELDS_OK);
    assert_rel(to.turns, 1100 * (0.849 / 0.6) * (0.849 / 0.6), 0.5 / 2200);
}

static void test_bad_specs(void **state)
{
    (void)state;
    static const char *const keys[] = {"r_outer", "wire_diameter", "fill",
                                       "voltage", "length",        "r_inner"};
    struct felds_coil_spec s[6];
    for (int i = 0; i < 6; i++)
        s[i] = table_2_1();
    s[0].r_outer = s[0].r_inner;
    s[1].wire_diameter = 0.02;
    s[2].fill = 0.95;
    s[3].voltage = -12;
    s[4].turns = 0, s[4].length = 0;
    s[5].r_inner = NAN;
    for (int i = 0; i < 6; i++) {
        struct felds_coil_design d;
        struct felds_error err;
        felds_error_clear(&err);
        int st = felds_coil_design(&s[i], &d, &err);
        assert_true(st == FELDS_ERR_RANGE || st == FELDS_ERR_INVALID);
        assert_string_equal(err.key, keys[i]);
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_table_2_1_by_hand),  cmocka_unit_test(test_thesis_numbers),
        cmocka_unit_test(test_length_gives_turns), cmocka_unit_test(test_imposed_current),
        cmocka_unit_test(test_keep_electrical),    cmocka_unit_test(test_bad_specs),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
