/* felds — measured functions of one variable (the tether's friction in time, thesis
 * Fig. 5.26), read from CSV files whose header names the columns with their units.
 */
#ifndef FELDS_SERIES_H
#define FELDS_SERIES_H

#include "felds/export.h"

#include "felds/status.h"

FELDS_BEGIN_DECLS

/* A measured function of one variable, y(x), with x increasing: linear between the rows,
 * constant beyond the ends. The series owns x and y (one allocation): felds_series_free. */
struct felds_series {
    double *x, *y; /* SI */
    int n;
};

/* Reads a CSV whose header names the x and y columns with their units, as x_name_UNIT and
 * y_name_UNIT (t_s or t_ms, friction_N or friction_mN), converted to x_si and y_si; other
 * columns are ignored; at least 2 rows, x strictly increasing. */
int felds_series_read_csv(struct felds_series *s, const char *path, const char *x_name,
                          const char *x_si, const char *y_name, const char *y_si,
                          struct felds_error *err);
double felds_series_eval(const struct felds_series *s, double x);
void felds_series_free(struct felds_series *s);

FELDS_END_DECLS

#endif
