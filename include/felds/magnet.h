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
#include "felds/fem.h"
#include "felds/field.h"
#include "felds/table.h"

FELDS_BEGIN_DECLS

/* The coil current of a finished experiment (coil or pot-core): magnet.supply.current, or
 * the supply voltage over the winding's resistance. FELDS_ERR_INVALID for a force table. */
int felds_magnet_current(const struct felds_config *cfg, double *current, struct felds_error *err);

/* The masses (kg) of a finished experiment's coil or pot-core magnet: the winding's copper
 * (its window times magnet.coil.fill at FELDS_COPPER_DENSITY) and a pot core's iron (the
 * cylinder less the winding's slot and, without a pole, the bore; 0 for an air coil).
 * FELDS_ERR_INVALID for a force table. */
int felds_magnet_masses(const struct felds_config *cfg, double *copper, double *iron,
                        struct felds_error *err);

/* The coil of a finished experiment as a placed source; *current gets the current used (A).
 * FELDS_ERR_INVALID for magnet models that are no closed-form source (a pot core's field
 * comes from the FEM; table magnets are force tables). */
int felds_source_from_config(const struct felds_config *cfg, struct felds_source *out,
                             double *current, struct felds_error *err);

/* What differs between magnet models (magnet.model), one entry per model in the manner of
 * GSL's types: adding a model is one entry in magnet.c. Static storage. */
struct felds_magnet_type {
    const char *name; /* as in files: "coil", "pot-core", "table" */
    /* A flight's table for a finished experiment: what it depends on as text (at most n
     * bytes, for flights to share it), and the table itself: made on felds_grid_default or
     * read, left empty (nx 0) when there is no field. NULL when the flight takes the force
     * from the source (felds_source_from_config) instead. */
    int (*table_key)(const struct felds_config *cfg, char *key, size_t n, struct felds_error *err);
    int (*flight_table)(const struct felds_config *cfg, struct felds_force_table *t,
                        struct felds_error *err);
    /* The force table of the experiment's probe on grid g (felds table make); the FEM's
     * elements are of element_size and its axis checks go to axis (may be NULL). NULL for a
     * model whose table is imported, not made. */
    int (*make_table)(const struct felds_config *cfg, const struct felds_grid *g,
                      const struct felds_table_options *o, double element_size,
                      struct felds_force_table *t,
                      struct felds_fem_axis_check axis[FELDS_FEM_AXIS_CHECKS],
                      struct felds_error *err);
};

/* The type of cfg's magnet.model; NULL when unset. */
const struct felds_magnet_type *felds_magnet_type_of(const struct felds_config *cfg);

FELDS_END_DECLS

#endif
