/* felds — impact and contact constants. */
#include "felds/impact.h"
#include "felds/constants.h"

#include <math.h>

int felds_contact_from_drop(double h0, double h, double dt, double mass, struct felds_contact *out,
                            struct felds_error *err)
{
    if (!(h0 > 0) || !(h > 0) || !(h < h0))
        return felds_error_set(err, FELDS_ERR_RANGE, "the bounce height must be in (0, h0)");
    if (!(dt > 0) || !(mass > 0) || !isfinite(dt) || !isfinite(mass) || !isfinite(h0))
        return felds_error_set(err, FELDS_ERR_RANGE, "the contact time and mass must be > 0");
    double l = log(h / h0), xi = fabs(l) / sqrt(4.0 * FELDS_PI * FELDS_PI + l * l);
    out->xi = xi;
    out->stiffness = FELDS_PI * FELDS_PI * mass / (dt * dt * (1.0 - xi * xi));
    out->damping = 2.0 * xi * sqrt(out->stiffness * mass);
    out->restitution = sqrt(h / h0);
    return FELDS_OK;
}

void felds_impact_inelastic(double mp, double me, double v0, double *v_both)
{
    *v_both = mp * v0 / (mp + me);
}

void felds_impact_elastic(double mp, double me, double v0, double *v_probe, double *v_magnet)
{
    *v_probe = (mp - me) * v0 / (mp + me);
    *v_magnet = 2.0 * mp * v0 / (mp + me);
}

int felds_brinell_contact(double hb, double radius, double mass, double speed,
                          struct felds_brinell *out, struct felds_error *err)
{
    if (!(hb > 0) || !(radius > 0) || !(mass > 0) || !(speed >= 0) || !isfinite(hb * radius))
        return felds_error_set(err, FELDS_ERR_RANGE,
                               "the Brinell contact needs HB, radius and mass > 0, speed >= 0");
    double pressure = hb * FELDS_G0 * 1e6; /* kgf/mm^2 to Pa */
    out->stiffness = 2.0 * FELDS_PI * radius * pressure;
    out->contact_time = FELDS_PI * sqrt(mass / out->stiffness);
    out->peak_force = speed * sqrt(out->stiffness * mass);
    return FELDS_OK;
}
