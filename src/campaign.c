/* felds — a campaign's drops. */
#include "felds/campaign.h"
#include "felds/reach.h"

#include <math.h>
#include <string.h>

/* The gap where |F_mag| along the sampled path first reaches the threshold, interpolated
 * linearly in the force between the samples around it. */
static double bend_gap(const struct felds_trajectory *tr, double radius, double threshold)
{
    double before = 0, gap_before = NAN;
    for (int i = 0; i < tr->n; i++) {
        const double *row = tr->rows + (size_t)i * FELDS_TRAJECTORY_COLUMNS;
        double f = sqrt(row[10] * row[10] + row[11] * row[11] + row[12] * row[12]);
        double gap = row[3] - radius;
        if (f >= threshold) {
            if (i == 0)
                return gap;
            return gap_before + (gap - gap_before) * (threshold - before) / (f - before);
        }
        before = f, gap_before = gap;
    }
    return NAN;
}

int felds_drop_simulate(const struct felds_config *cfg, const struct felds_drop *drop,
                        struct felds_flight_shared *shared, double dt,
                        struct felds_trajectory *tr, struct felds_drop_result *out,
                        struct felds_error *err)
{
    memset(out, 0, sizeof *out);
    out->bend = out->contact_offset = NAN;
    out->agrees = -1;
    struct felds_trajectory own;
    if (!tr)
        tr = &own;
    struct felds_flight f;
    felds_trajectory_init(tr, NULL, dt);
    if (!(dt > 0)) /* (sampling would never move on) */
        return felds_error_set(err, FELDS_ERR_INVALID, "the trajectory's interval must be > 0");
    int st = felds_flight_from_config(cfg, shared, &f, err);
    if (st != FELDS_OK)
        return st;
    tr->flight = &f;
    st = felds_fly(&f, 1e-9, felds_trajectory_step, tr, &out->flight, err);
    tr->flight = NULL; /* the flight ends here; its rows stay */
    if (st == FELDS_OK && tr->truncated)
        st = felds_error_set(err, FELDS_ERR_NOMEM, "out of memory for the trajectory");
    if (st == FELDS_OK) {
        out->bend = bend_gap(tr, f.radius, FELDS_PERTURBATION_FORCE);
        const double *c = out->flight.contact_point;
        out->contact_offset = hypot(c[0], c[1]);
        if (drop && drop->docked >= 0)
            out->agrees = (out->flight.outcome == FELDS_DOCKED) == drop->docked;
    }
    felds_flight_free(&f);
    if (tr == &own)
        felds_trajectory_free(&own);
    return st;
}
