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

#endif
