/* Double-precision checks for cmocka (whose assert_float_equal casts to float). */
#ifndef FELDS_TEST_H
#define FELDS_TEST_H

#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

/* |actual - expected| <= rel |expected| (or <= rel when expected is 0), like gsl_test_rel. */
#define assert_rel(actual, expected, rel)                                                          \
    do {                                                                                           \
        double a_ = (actual), e_ = (expected), r_ = (rel);                                         \
        double tol_ = e_ != 0.0 ? r_ * fabs(e_) : r_;                                              \
        if (!(fabs(a_ - e_) <= tol_))                                                              \
            fail_msg("%s = %.17g, expected %.17g (relative error %.3g > %.3g)", #actual, a_, e_,   \
                     e_ != 0.0 ? fabs(a_ - e_) / fabs(e_) : fabs(a_), r_);                         \
    } while (0)

#define assert_abs(actual, expected, tol)                                                          \
    do {                                                                                           \
        double a_ = (actual), e_ = (expected), t_ = (tol);                                         \
        if (!(fabs(a_ - e_) <= t_))                                                                \
            fail_msg("%s = %.17g, expected %.17g +- %.3g", #actual, a_, e_, t_);                   \
    } while (0)

/* A scratch folder for a test group: the cmocka group setup and teardown for a test that
 * defines FELDS_TEST_SCRATCH (a name for the folder) before including this; the folder's
 * path is in felds_test_dir. mkdtemp needs _POSIX_C_SOURCE 200809L. */
#ifdef FELDS_TEST_SCRATCH
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
static char felds_test_dir[64];

static int felds_test_make_dir(void **state)
{
    (void)state;
    snprintf(felds_test_dir, sizeof felds_test_dir, "/tmp/felds-test-%s-XXXXXX",
             FELDS_TEST_SCRATCH);
    return mkdtemp(felds_test_dir) ? 0 : -1;
}

static int felds_test_remove_dir(void **state)
{
    (void)state;
    char cmd[128];
    snprintf(cmd, sizeof cmd, "rm -rf '%s'", felds_test_dir);
    return system(cmd);
}
#endif

#endif
