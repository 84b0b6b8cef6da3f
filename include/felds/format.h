/* felds — numbers as text for the CSV files, both ways: the shortest decimal that reads back
 * (strtod) as exactly the same double, e.g. 0.068038 rather than printf's
 * 0.068038000000000001, six times faster than "%.17g"; and strtod's reading, exact and
 * faster for the usual decimals. */
#ifndef FELDS_FORMAT_H
#define FELDS_FORMAT_H

#include "felds/export.h"

FELDS_BEGIN_DECLS

/* Room for any double's text and its terminating NUL. */
#define FELDS_FORMAT_MAX 32

/* Writes x into out (caller's, FELDS_FORMAT_MAX chars): plain digits from 1e-5 to below
 * 1e17, else d.ddde±x; "nan", "inf", "-inf"; -0 as "-0". Returns the length. Thread-safe. */
int felds_format_double(double x, char out[FELDS_FORMAT_MAX]);

/* strtod's value and end for s, faster for the usual decimals (up to 15 significant digits,
 * exponent within +-22: exact by one division or product); everything else by strtod
 * itself, which sets errno on overflow as usual. Thread-safe. */
double felds_parse_double(const char *s, char **end);

FELDS_END_DECLS

#endif
