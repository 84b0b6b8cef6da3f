/* felds — field maps: |B| over the x-z plane of an axisymmetric magnet, its field lines (the
 * flux function) and the direction of the exact force on the probe, for figures like the
 * thesis's Fig. 2.2. docs/magnetics.md describes it.
 */
#ifndef FELDS_FIELDMAP_H
#define FELDS_FIELDMAP_H

#include "felds/export.h"

#include "felds/field.h"
#include "felds/probe.h"
#include "felds/status.h"

FELDS_BEGIN_DECLS

/* The map's grid: x from -extent_x to extent_x, z from -depth - 30 mm (below the winding)
 * to extent_z, at spacing step; at most 4e6 points. */
struct felds_field_map_spec {
    double extent_x, extent_z, step, depth; /* m */
};

/* A map of nx by nz points, row-major (index iz * nx + ix) from (x0, z0). table holds a row
 * x_m, z_m, bx_T, bz_T, b_T per point; b is |B|; psi the flux function x A_phi on each row
 * (by the trapezoidal rule on |x| B_z from the axis, mirrored); ux, uz the unit direction of
 * the force on the probe every arrow_step points where the expansion holds (NaN elsewhere, and
 * everywhere without a probe). The arrays are malloc'd and owned by the map:
 * felds_field_map_free. */
struct felds_field_map {
    int nx, nz, arrow_step;
    double x0, z0, step;
    double *table, *b, *psi, *ux, *uz;
};

/* The map of the n sources, with force directions on sphere unless it is NULL.
 * FELDS_ERR_INVALID for a spec that gives fewer than 3 by 3 or more than 4e6 points; on any
 * error the map holds nothing to free. */
int felds_field_map_compute(const struct felds_source *src, int n,
                            const struct felds_sphere *sphere,
                            const struct felds_field_map_spec *spec, struct felds_field_map *map,
                            struct felds_error *err);
void felds_field_map_free(struct felds_field_map *map);

FELDS_END_DECLS

#endif
