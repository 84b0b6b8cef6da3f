/* felds — a campaign: every drop of an experiment flown and set against what was recorded
 * (thesis Table 4.1, ch. 5). docs/campaign.md gives the built-in campaign's table.
 */
#ifndef FELDS_CAMPAIGN_H
#define FELDS_CAMPAIGN_H

#include "felds/export.h"

#include "felds/config.h"
#include "felds/flight.h"
#include "felds/status.h"

FELDS_BEGIN_DECLS

/* What one drop's flight gives, in the terms its recordings are read in. */
struct felds_drop_result {
    struct felds_flight_result flight;
    double bend;           /* m: the gap between the face and the probe's surface where the
                              magnet's pull along the path first reaches the launcher's
                              perturbation (FELDS_PERTURBATION_FORCE), the point from which
                              thesis §5.1.6 sees the path bend towards the axis; NaN if never */
    double contact_offset; /* m from the axis at the first contact, NaN without one */
    int agrees;            /* 1: docked or not as recorded; 0: not; -1: nothing recorded */
};

/* Flies the drop (cfg: the experiment with the drop applied and finished, e.g. by
 * felds_config_apply_drop then felds_config_finish; drop: its entry, for the recorded
 * outcome). The trajectory, sampled every dt seconds (> 0) with the forces, goes to tr when
 * it is not NULL (started here; the caller frees it with felds_trajectory_free, also on error);
 * shared as for felds_flight_from_config. */
int felds_drop_simulate(const struct felds_config *cfg, const struct felds_drop *drop,
                        struct felds_flight_shared *shared, double dt,
                        struct felds_trajectory *tr, struct felds_drop_result *out,
                        struct felds_error *err);

FELDS_END_DECLS

#endif
