/* felds — the experiment's magnet as a source, and what differs between magnet models. */
#include "felds/magnet.h"
#include "felds/coil.h"
#include "felds/constants.h"

#include "felds/output.h"
#include "felds/probe.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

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

int felds_magnet_masses(const struct felds_config *cfg, double *copper, double *iron,
                        struct felds_error *err)
{
    const struct felds_magnet *m = &cfg->magnet;
    if (m->model != FELDS_MAGNET_COIL && m->model != FELDS_MAGNET_POT_CORE)
        return felds_error_set(err, FELDS_ERR_INVALID,
                               "magnet.model table is a force table: its masses are not known");
    const struct felds_coil_geometry *g = &m->coil;
    double slot = FELDS_PI * (g->r_outer * g->r_outer - g->r_inner * g->r_inner) * g->length;
    *copper = FELDS_COPPER_DENSITY * g->fill * slot;
    *iron = 0;
    if (m->model == FELDS_MAGNET_POT_CORE) {
        const struct felds_core *c = &m->core;
        double bore = c->pole ? 0 : FELDS_PI * g->r_inner * g->r_inner * g->length;
        *iron = c->density * (FELDS_PI * c->radius * c->radius * c->height - slot - bore);
    }
    return FELDS_OK;
}

int felds_source_from_config(const struct felds_config *cfg, struct felds_source *out,
                             double *current, struct felds_error *err)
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

/* ---- the models --------------------------------------------------------------------------------- */

static int coil_make_table(const struct felds_config *cfg, const struct felds_grid *g,
                           const struct felds_table_options *o, double element_size,
                           struct felds_force_table *t,
                           struct felds_fem_axis_check axis[FELDS_FEM_AXIS_CHECKS],
                           struct felds_error *err)
{
    (void)element_size, (void)axis;
    struct felds_source src;
    struct felds_sphere sphere;
    double current;
    int st = felds_source_from_config(cfg, &src, &current, err);
    if (st == FELDS_OK)
        st = felds_sphere_from_config(cfg, &sphere, err);
    return st == FELDS_OK ? felds_force_table_make(t, &src, 1, &sphere, g, o, err) : st;
}

/* A pot core's table depends on the magnet and the probe's shape and iron (not its mass or
 * drag, which studies may vary). */
static int pot_core_key(const struct felds_config *cfg, char *key, size_t n,
                        struct felds_error *err)
{
    const struct felds_magnet *m = &cfg->magnet;
    const struct felds_coil_geometry *c = &m->coil;
    const struct felds_core *k = &m->core;
    const struct felds_probe *p = &cfg->probe;
    int used = snprintf(key, n,
                        "pot-core %a %a %a %d %a %a %a %a %a %a | %a %a %d %d %a %a %s | %d %a %a "
                        "%a %a %s",
                        c->r_inner, c->r_outer, c->length, c->turns, c->wire_diameter, c->fill,
                        c->resistivity, m->supply.voltage, m->supply.current, m->face_radius,
                        k->radius, k->height, k->pole, (int)k->material, k->mu_r, k->density,
                        k->bh_table, (int)p->model, p->radius, p->shell, p->mu_r, p->saturation,
                        p->bh_table);
    return used >= 0 && (size_t)used < n
               ? FELDS_OK
               : felds_error_set(err, FELDS_ERR_INVALID, "the magnet's file names are too long");
}

/* The FELDs grid of the thesis (10 cm by 10 cm from a 1 mm gap) at 2 mm on the coarse mesh:
 * within 0.05 % of the fine one (docs/fem.md); no table without a current. */
static int pot_core_flight_table(const struct felds_config *cfg, struct felds_force_table *t,
                                 struct felds_error *err)
{
    memset(t, 0, sizeof *t);
    double current;
    int st = felds_magnet_current(cfg, &current, err);
    if (st != FELDS_OK || current == 0)
        return st;
    struct felds_fem_axis_check axis[FELDS_FEM_AXIS_CHECKS];
    const struct felds_grid g = felds_grid_default(cfg->probe.radius, 2e-3);
    st = felds_fem_force_table(cfg, 2e-3, &g, 0, t, axis, err);
    t->far_tail = 1; /* the flight starts above the table: no step at its top */
    return st;
}

static int pot_core_make_table(const struct felds_config *cfg, const struct felds_grid *g,
                               const struct felds_table_options *o, double element_size,
                               struct felds_force_table *t,
                               struct felds_fem_axis_check axis[FELDS_FEM_AXIS_CHECKS],
                               struct felds_error *err)
{
    struct felds_fem_axis_check ignored[FELDS_FEM_AXIS_CHECKS];
    return felds_fem_force_table(cfg, element_size, g, o->threads, t, axis ? axis : ignored, err);
}

/* A table magnet's table is its file, resolved against the experiment's folder. */
static int table_key(const struct felds_config *cfg, char *key, size_t n, struct felds_error *err)
{
    char path[FELDS_PATH_MAX];
    if (felds_config_path(cfg, cfg->magnet.table.file, path, sizeof path) != FELDS_OK ||
        (size_t)snprintf(key, n, "%s", path) >= n)
        return felds_error_set(err, FELDS_ERR_INVALID, "magnet.table.file: path too long");
    return FELDS_OK;
}

static int table_flight_table(const struct felds_config *cfg, struct felds_force_table *t,
                              struct felds_error *err)
{
    char path[FELDS_PATH_MAX];
    int st = table_key(cfg, path, sizeof path, err);
    return st == FELDS_OK ? felds_force_table_read_csv(t, path, err) : st;
}

static const struct felds_magnet_type types[] = {
    [FELDS_MAGNET_COIL] = {"coil", NULL, NULL, coil_make_table},
    [FELDS_MAGNET_POT_CORE] = {"pot-core", pot_core_key, pot_core_flight_table,
                               pot_core_make_table},
    [FELDS_MAGNET_TABLE] = {"table", table_key, table_flight_table, NULL},
};

const struct felds_magnet_type *felds_magnet_type_of(const struct felds_config *cfg)
{
    int m = (int)cfg->magnet.model;
    return m > 0 && m < (int)(sizeof types / sizeof types[0]) ? &types[m] : NULL;
}
