/* felds — the experiment's magnet as a field source.
 *
 * In the experiment frame the magnet's pole face is z = 0 and its axis the z axis: a
 * `magnet.model: coil` winding fills -length <= z <= 0 (its centre at z = -length/2). The coil
 * current is magnet.supply.current when set, else the voltage over the designed coil's
 * resistance. Plain data out; nothing allocated.
 */
#ifndef FELDS_MAGNET_H
#define FELDS_MAGNET_H

#include "felds/export.h"

#include "felds/config.h"
#include "felds/field.h"

FELDS_BEGIN_DECLS

/* The coil current of a finished experiment (coil or pot-core): magnet.supply.current, or
 * the supply voltage over the winding's resistance. FELDS_ERR_INVALID for a force table. */
int felds_magnet_current(const struct felds_config *cfg, double *current, struct felds_error *err);

/* The coil of a finished experiment as a placed source; *current gets the current used (A).
 * FELDS_ERR_INVALID for magnet models that are no closed-form source (a pot core's field
 * comes from the FEM; table magnets are force tables). */
int felds_source_from_config(const struct felds_config *cfg, struct felds_source *out, double *current,
                        struct felds_error *err);

FELDS_END_DECLS

#endif
