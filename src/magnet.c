/* felds — the experiment's magnet and probe as sources and force models. */
#include "felds/magnet.h"
#include "felds/coil.h"

#include <math.h>

int felds_magnet_current(const struct felds_config *cfg, double *current, struct felds_error *err)
{
    const struct felds_magnet *m = &cfg->magnet;
    if (m->model != FELDS_MAGNET_COIL && m->model != FELDS_MAGNET_POT_CORE)
        return felds_error_set(err, FELDS_ERR_INVALID,
                               "magnet.model table is a force table, not a field source");
    *current = m->supply.current;
    if (isnan(*current)) {
        struct felds_coil_spec spec;
        struct felds_coil_design d;
        felds_coil_spec_from_config(cfg, &spec);
        int st = felds_coil_design(&spec, &d, err);
        if (st != FELDS_OK)
            return st;
        *current = d.current;
    }
    return FELDS_OK;
}

int felds_source_from_config(const struct felds_config *cfg, struct felds_source *out, double *current,
                        struct felds_error *err)
{
    const struct felds_magnet *m = &cfg->magnet;
    if (m->model == FELDS_MAGNET_POT_CORE)
        return felds_error_set(err, FELDS_ERR_INVALID,
                               "magnet.model pot-core has no closed-form field: felds fem "
                               "gives its field and forces, felds table make its force table");
    double i;
    int st = felds_magnet_current(cfg, &i, err);
    if (st != FELDS_OK)
        return st;
    felds_source_coil(out, m->coil.r_inner, m->coil.r_outer, m->coil.length, m->coil.turns, i);
    const double centre[3] = {0, 0, -0.5 * m->coil.length}, axis[3] = {0, 0, 1};
    felds_source_place(out, centre, axis);
    *current = i;
    return FELDS_OK;
}
