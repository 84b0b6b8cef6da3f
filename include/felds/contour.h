/* felds — level lines of a function sampled on a regular grid (marching squares). */
#ifndef FELDS_CONTOUR_H
#define FELDS_CONTOUR_H

#include "felds/export.h"

#include "felds/status.h"

FELDS_BEGIN_DECLS

/* A segment of the line v = level, from (x[0], z[0]) to (x[1], z[1]). */
struct felds_segment {
    double x[2], z[2];
};

/* The segments of v = level for v sampled row-major (v[iz * nx + ix]) on x0..x1 (nx points)
 * × z0..z1 (nz points), linearly interpolated along cell edges; saddle cells are split by
 * the cell's mean. *out is allocated and owned by the caller, who releases it with
 * felds_contour_free (NULL when *count is 0). */
int felds_contour(const double *v, int nx, int nz, double x0, double x1, double z0, double z1,
                  double level, struct felds_segment **out, int *count, struct felds_error *err);
void felds_contour_free(struct felds_segment *segments);

FELDS_END_DECLS

#endif
