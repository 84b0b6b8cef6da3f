/* felds — the launcher. */
#include "felds/launcher.h"
#include "felds/constants.h"

#include <math.h>

int felds_spring_properties(const struct felds_spring_geometry *g,
                            struct felds_spring_properties *out, struct felds_error *err)
{
    if (!(g->wire_diameter > 0) || !(g->mean_diameter > g->wire_diameter) ||
        !(g->active_turns > 0) || !(g->shear_modulus > 0) || !(g->density > 0))
        return felds_error_set(err, FELDS_ERR_RANGE,
                               "a spring needs d > 0, D > d, active turns > 0, G > 0, rho > 0");
    double d = g->wire_diameter, dm = g->mean_diameter, turns = g->active_turns + 1.5;
    /* eq. 2.1 writes G d^4 / (64 i (D/2)^3), the same as the textbook G d^4 / (8 D^3 i) */
    out->stiffness = g->shear_modulus * pow(d, 4) / (8.0 * pow(dm, 3) * g->active_turns);
    out->mass = g->density * turns * FELDS_PI * dm * FELDS_PI * d * d / 4.0;
    out->solid_length = turns * d;
    return FELDS_OK;
}

static int check(const struct felds_launch *l, struct felds_error *err)
{
    if (!(l->stiffness > 0) || !(l->probe_mass > 0) || !(l->ring_mass >= 0) ||
        !(l->spring_mass >= 0) || !(l->friction >= 0) || !(l->gravity >= 0) || !(l->height >= 0))
        return felds_error_set(err, FELDS_ERR_RANGE,
                               "the launch needs k > 0, a probe mass > 0 and no negative mass, "
                               "friction, gravity or height");
    return FELDS_OK;
}

static double moving_mass(const struct felds_launch *l)
{
    return l->ring_mass + l->probe_mass + l->spring_mass / 3.0;
}

/* The force that works against the stroke: friction, and in 1 g the weight of ring, probe
 * and half the spring. */
static double resisting_force(const struct felds_launch *l)
{
    return l->friction + (l->ring_mass + l->probe_mass + 0.5 * l->spring_mass) * l->gravity;
}

void felds_launch_energy(const struct felds_launch *l, double speed, double compression,
                         double *spring, double *needed)
{
    double kinetic = 0.5 * moving_mass(l) * (speed * speed + 2.0 * l->gravity * l->height);
    *spring = 0.5 * l->stiffness * compression * compression;
    *needed = kinetic + resisting_force(l) * compression;
}

int felds_launch_compression(const struct felds_launch *l, double speed, double *compression,
                             double *friction_loss, struct felds_error *err)
{
    int st = check(l, err);
    if (st != FELDS_OK)
        return st;
    if (!(speed >= 0))
        return felds_error_set(err, FELDS_ERR_RANGE, "the speed must be >= 0");
    /* (k/2) x^2 - R x - (M/2) v_g^2 = 0, the positive root, written without cancellation */
    double vg2 = speed * speed + 2.0 * l->gravity * l->height;
    double r = resisting_force(l), c = moving_mass(l) * vg2;
    double x = (r + sqrt(r * r + l->stiffness * c)) / l->stiffness;
    *compression = x;
    *friction_loss = x > 0 ? 2.0 * l->friction / (l->stiffness * x) : 0.0;
    return FELDS_OK;
}

int felds_launch_speed(const struct felds_launch *l, double compression, double *speed,
                       struct felds_error *err)
{
    int st = check(l, err);
    if (st != FELDS_OK)
        return st;
    if (!(compression >= 0))
        return felds_error_set(err, FELDS_ERR_RANGE, "the compression must be >= 0");
    double work = 0.5 * l->stiffness * compression * compression - resisting_force(l) * compression;
    double v2 = 2.0 * work / moving_mass(l) - 2.0 * l->gravity * l->height;
    *speed = v2 > 0 ? sqrt(v2) : 0.0;
    return FELDS_OK;
}

double felds_friction_from_incline(double angle)
{
    return tan(angle);
}

double felds_spring_side_friction(double mu, double stiffness, double compression, double angle)
{
    return mu * stiffness * compression * sin(angle);
}
