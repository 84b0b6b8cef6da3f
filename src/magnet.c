/* felds — the experiment's magnet and probe as sources and force models. */
#include "felds/magnet.h"
#include "felds/coil.h"

#include <math.h>

int felds_magnet_source(const struct felds_config *cfg, struct felds_source *out, double *current,
                        struct felds_error *err)
{
    const struct felds_magnet *m = &cfg->magnet;
    if (m->model == FELDS_MAGNET_POT_CORE)
        return felds_error_set(err, FELDS_ERR_INVALID,
                               "magnet.model pot-core needs the FEM solver, which felds does "
                               "not have yet; use magnet.model: coil for the air-core coil");
    if (m->model != FELDS_MAGNET_COIL)
        return felds_error_set(err, FELDS_ERR_INVALID,
                               "magnet.model table is a force table, not a field source");
    double i = m->supply.current;
    if (isnan(i)) {
        struct felds_coil_spec spec;
        struct felds_coil_design d;
        felds_coil_spec_from_config(cfg, &spec);
        int st = felds_coil_design(&spec, &d, err);
        if (st != FELDS_OK)
            return st;
        i = d.current;
    }
    felds_source_coil(out, m->coil.r_inner, m->coil.r_outer, m->coil.length, m->coil.turns, i);
    const double centre[3] = {0, 0, -0.5 * m->coil.length}, axis[3] = {0, 0, 1};
    felds_source_place(out, centre, axis);
    *current = i;
    return FELDS_OK;
}

int felds_probe_sphere(const struct felds_config *cfg, struct felds_sphere *out,
                       struct felds_error *err)
{
    if (cfg->probe.model != FELDS_PROBE_SPHERE)
        return felds_error_set(err, FELDS_ERR_INVALID, "the probe is not an iron sphere");
    out->radius = cfg->probe.radius;
    out->shell = cfg->probe.shell;
    out->mu_r = cfg->probe.mu_r;
    out->saturation = cfg->probe.saturation;
    return FELDS_OK;
}
