/* felds — a fast stand-in for the field of one loop or coil over a region of its r-z plane:
 * piecewise 2-D Chebyshev interpolants on a quadtree of patches, each refined until its
 * highest coefficients fall below tol of the patch's largest |B|. Patches that overlap the
 * winding (where the field is not smooth) are left to the exact formulas. Attach it to the
 * source (felds_source.surrogate) and felds_field uses it; everything else about the source
 * (distance, axis, Taylor series) stays exact.
 *
 * Built once, read-only after: safe to share between threads. Owned by the caller: release
 * with felds_surrogate_free, after every source that points to it is done.
 */
#ifndef FELDS_SURROGATE_H
#define FELDS_SURROGATE_H

#include "felds/export.h"

#include "felds/field.h"
#include "felds/status.h"

FELDS_BEGIN_DECLS

struct felds_surrogate;

/* Builds the stand-in of loop or coil s (its own surrogate pointer is ignored) over
 * 0 <= rho <= rho_max, z_min <= z <= z_max in the source's frame (z along its axis from its
 * centre). tol: relative, at least 1e-13 (what the coefficients' rounding allows). On every
 * OpenMP thread, the same stand-in for any thread count. *out is the caller's to free with
 * felds_surrogate_free. */
int felds_surrogate_build(const struct felds_source *s, double rho_max, double z_min, double z_max,
                          double tol, struct felds_surrogate **out, struct felds_error *err);

void felds_surrogate_free(struct felds_surrogate *sur);

/* B_rho, B_z at (rho, z) in the source's frame; returns 0 (and leaves them) where the point is
 * outside the region or in a patch kept exact. */
int felds_surrogate_eval(const struct felds_surrogate *sur, double rho, double z, double *b_rho,
                         double *b_z);

/* The number of interpolating patches and of patches kept exact (for reports). */
void felds_surrogate_stats(const struct felds_surrogate *sur, int *patches, int *exact);

FELDS_END_DECLS

#endif
