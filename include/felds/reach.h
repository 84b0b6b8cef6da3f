/* felds — the magnet's reach: where the force on the probe still exceeds a threshold (by
 * default the launcher's perturbation of thesis §6.1.2), along the axis and as the contour
 * |F| = threshold in the r-z plane (Fig. 6.6). docs/magnetics.md describes it.
 */
#ifndef FELDS_REACH_H
#define FELDS_REACH_H

#include "felds/export.h"

#include "felds/contour.h"
#include "felds/field.h"
#include "felds/probe.h"
#include "felds/status.h"
#include "felds/table.h"

FELDS_BEGIN_DECLS

/* N: the launcher's perturbation (thesis §6.1.2), every reach's default threshold. */
#define FELDS_PERTURBATION_FORCE 0.015

/* The reach of a probe centred on the axis, as the gap (m) between the face and the probe's
 * surface: felds_axial_reach from a 0.1 mm gap out to 10 m. NaN when the force is below the
 * threshold already there. offset is the probe's surface below its centre (its radius; 0 for
 * a dipole). */
int felds_reach_gap(const struct felds_source *src, int n, const struct felds_probe_spec *probe,
                    double threshold, double offset, double *gap, struct felds_error *err);

/* The attraction on a probe centred on the axis at count gaps from g0 to g1 (m, between the
 * face and the probe's surface; log-spaced when log_spacing, else evenly), with offset the
 * probe's surface below its centre. Each row of rows (count of them, the caller's) holds the
 * FELDS_PROFILE_COLUMNS values gap_m, z_m (the centre), bz_T (the field on the axis at the gap
 * above the face), f_N (the attraction, -F_z, by the probe's own model) and f_dipole_model_N
 * (by the point-dipole model; NaN for a dipole probe). */
enum { FELDS_PROFILE_COLUMNS = 5 };
int felds_axial_profile(const struct felds_source *src, int n, const struct felds_probe_spec *probe,
                        double offset, double g0, double g1, int count, int log_spacing,
                        double (*rows)[FELDS_PROFILE_COLUMNS], struct felds_error *err);

struct felds_reach_spec {
    double threshold;          /* N */
    double extent_r, extent_z; /* m: the contour's grid, from the axis and above the face */
    double step;               /* m: its spacing */
};

/* The defaults: 15 mN on an 80 mm by 150 mm grid at 2 mm. */
void felds_reach_spec_default(struct felds_reach_spec *spec);

enum { FELDS_REACH_AXIS_POINTS = 200 };

/* A reach. axis holds FELDS_REACH_AXIS_POINTS rows of felds_axial_profile from a 1 mm gap
 * to extent_z, log-spaced. segments (malloc'd, nsegments of them, in m) is the
 * contour of the probe centres where |F| = threshold. Owned by the struct: felds_reach_free. */
struct felds_reach {
    double offset;          /* m: the probe's surface below its centre */
    double axial_z, axial_gap;  /* m: the centre's height and the gap; NaN when none */
    double (*axis)[FELDS_PROFILE_COLUMNS];
    struct felds_segment *segments;
    int nsegments;
    double lateral;         /* m: the contour's largest distance from the axis */
    int lateral_at_edge;    /* 1: the contour meets the grid's outer edge (enlarge extent_r) */
};

/* The reach of probe in the field of the n sources. FELDS_ERR_INVALID for a spec that gives
 * no grid; on any error r holds nothing to free. */
int felds_reach_compute(const struct felds_source *src, int n, const struct felds_probe_spec *probe,
                        const struct felds_reach_spec *spec, struct felds_reach *r,
                        struct felds_error *err);
/* The reach through a force table (an iron-core magnet's, which has no closed-form field):
 * the axial reach on the table's interpolant (to 1 nm), the profile from a 1 mm gap with no
 * field and no dipole model (NaN columns), and the contour over the part of the spec's grid
 * the table covers (lateral_at_edge when it meets the table's edge). offset as for
 * felds_reach_compute: the probe's radius. */
int felds_reach_from_table(const struct felds_force_table *t, double offset,
                           const struct felds_reach_spec *spec, struct felds_reach *r,
                           struct felds_error *err);
void felds_reach_free(struct felds_reach *r);

FELDS_END_DECLS

#endif
