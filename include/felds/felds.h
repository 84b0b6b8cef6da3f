/* felds — electromagnetic soft docking in microgravity: the whole public API.
 *
 * Conventions (docs/design.md): SI units inside; functions return FELDS_OK (0) or a negative
 * status and fill a struct felds_error; the magnet's pole face is the plane z = 0, its axis
 * the z axis, the magnet body at z < 0 and the probe flying towards -z. GSL's errors come
 * back as statuses: loading libfelds turns GSL's aborting error handler off.
 */
#ifndef FELDS_FELDS_H
#define FELDS_FELDS_H

#include "felds/export.h"

#include "felds/cache.h"
#include "felds/calib.h"
#include "felds/camera.h"
#include "felds/campaign.h"
#include "felds/coil.h"
#include "felds/config.h"
#include "felds/contour.h"
#include "felds/constants.h"
#include "felds/design.h"
#include "felds/elliptic.h"
#include "felds/fem.h"
#include "felds/field.h"
#include "felds/fieldmap.h"
#include "felds/fit.h"
#include "felds/flight.h"
#include "felds/format.h"
#include "felds/impact.h"
#include "felds/launcher.h"
#include "felds/loadcell.h"
#include "felds/magnet.h"
#include "felds/media.h"
#include "felds/module.h"
#include "felds/ode.h"
#include "felds/output.h"
#include "felds/plot.h"
#include "felds/probe.h"
#include "felds/quadrature.h"
#include "felds/reach.h"
#include "felds/report.h"
#include "felds/render.h"
#include "felds/sec.h"
#include "felds/series.h"
#include "felds/smooth.h"
#include "felds/table.h"
#include "felds/status.h"
#include "felds/study.h"
#include "felds/surrogate.h"
#include "felds/synth.h"
#include "felds/track.h"
#include "felds/units.h"

FELDS_BEGIN_DECLS

/* The library's version, "MAJOR.MINOR.PATCH" (static storage). */
const char *felds_version(void);

/* 1 when this libfelds was built with the optional part named ("fem": Gmsh and CHOLMOD;
 * "plot": PLplot; "media": libpng and FFmpeg; "openmp"), else 0. */
int felds_built_with(const char *part);

FELDS_END_DECLS

#endif
