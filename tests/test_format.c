/* Shortest round-trip number text: every double reads back exactly, against the C library's
 * strtod; the text is the shortest "%.Ng" that reads back but for under 1 % (Grisu2 is longer
 * where the shortest lies on the rounding interval's very edge); fixed texts by hand. */
#include "felds_test.h"

#include "felds/format.h"

#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static const char *text(double x)
{
    static char b[FELDS_FORMAT_MAX];
    int n = felds_format_double(x, b);
    assert_int_equal(n, (int)strlen(b));
    return b;
}

static void test_by_hand(void **state)
{
    (void)state;
    assert_string_equal(text(0.0), "0");
    assert_string_equal(text(-0.0), "-0");
    assert_string_equal(text(0.068038), "0.068038");
    assert_string_equal(text(0.1), "0.1");
    assert_string_equal(text(-3.5), "-3.5");
    assert_string_equal(text(2.0 / 3), "0.6666666666666666");
    assert_string_equal(text(1e-5), "0.00001");
    assert_string_equal(text(9.9999e-6), "9.9999e-6");
    assert_string_equal(text(1e16), "10000000000000000");
    assert_string_equal(text(1e17), "1e17");
    assert_string_equal(text(5e-324), "5e-324");
    assert_string_equal(text(1.7976931348623157e308), "1.7976931348623157e308");
    assert_string_equal(text(2.2250738585072014e-308), "2.2250738585072014e-308");
    assert_string_equal(text(NAN), "nan");
    assert_string_equal(text(-INFINITY), "-inf");
}

/* Significant digits in s (leading zeros, sign, point and exponent aside). */
static int significant(const char *s)
{
    while (*s == '-' || *s == '0' || *s == '.')
        s++;
    int n = 0, zeros = 0;
    for (; *s && *s != 'e'; s++)
        if (*s >= '0' && *s <= '9')
            zeros = *s == '0' ? zeros + 1 : 0, n++;
    return n - zeros;
}

static void test_round_trip(void **state)
{
    (void)state;
    uint64_t s = 88172645463325252ULL;
    int longer = 0, sampled = 0;
    for (long i = 0; i < 2000000; i++) {
        s ^= s << 13, s ^= s >> 7, s ^= s << 17; /* xorshift64: every exponent and sign */
        double x, y;
        memcpy(&x, &s, sizeof x);
        if (!isfinite(x))
            continue;
        const char *t = text(x);
        y = strtod(t, NULL);
        if (memcmp(&x, &y, sizeof x) != 0)
            fail_msg("%a printed as %s reads back as %a", x, t, y);
        if (i % 50 == 0) {
            char r[40];
            int p = 1;
            while (snprintf(r, sizeof r, "%.*g", p, x), strtod(r, NULL) != x)
                p++;
            int n = significant(t);
            if (n < p || n > 17) /* longer only where the shortest lies on the interval's edge */
                fail_msg("%a as %s: %d digits where the shortest has %d", x, t, n, p);
            longer += n > p, sampled++;
        }
    }
    assert_true(longer < sampled / 100); /* Grisu2: shortest for > 99 % */
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_by_hand),
        cmocka_unit_test(test_round_trip),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
