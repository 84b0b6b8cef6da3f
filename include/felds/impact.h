/* felds — the probe's impact on the magnet (thesis §3.1, §3.3; docs/impact.md).
 *
 * A linear spring–dashpot contact (mass m, stiffness k, damping c, damping ratio
 * xi = c / (2 sqrt(k m))) that lasts half a damped period has restitution
 * e = exp(-pi xi / sqrt(1 - xi^2)), and a ball dropped from h0 bounces to h = e^2 h0. The
 * thesis's eq. 3.11-3.12 carry sign slips; felds uses the corrected forms. Pure functions.
 */
#ifndef FELDS_IMPACT_H
#define FELDS_IMPACT_H

#include "felds/export.h"

#include "felds/status.h"

FELDS_BEGIN_DECLS

struct felds_contact {
    double xi;          /* damping ratio */
    double stiffness;   /* k, N/m */
    double damping;     /* c, N s/m */
    double restitution; /* e */
};

/* Contact constants from one drop test: drop height h0, first-bounce height h (0 < h < h0),
 * contact duration dt and the ball's mass m:
 * xi = |ln(h/h0)| / sqrt(4 pi^2 + ln^2(h/h0)), k = pi^2 m / (dt^2 (1 - xi^2)),
 * c = 2 xi sqrt(k m). */
int felds_contact_from_drop(double h0, double h, double dt, double mass, struct felds_contact *out,
                            struct felds_error *err);

/* Contact constants from many drop tests: the mean and sample standard deviation of xi, k
 * and c over the drops of a CSV file whose header names the columns h0_m, h_m,
 * contact_time_s and mass_kg (in any order; an unknown or repeated column is refused). Errors
 * name the file and line. */
struct felds_contact_stats {
    int drops;
    double mean[3], sd[3]; /* xi, k (N/m), c (N s/m); sd 0 for one drop */
};
int felds_contact_from_measurements(const char *path, struct felds_contact_stats *out,
                                    struct felds_error *err);

/* Velocities after a head-on impact of the probe (mass mp, speed v0) on the resting magnet
 * (mass me): perfectly inelastic, both move at mp v0 / (mp + me) (eq. 3.2); elastic, the probe
 * at (mp - me) v0 / (mp + me) and the magnet at 2 mp v0 / (mp + me) (eq. 3.3, written there
 * with the masses' order slipped for the probe). */
void felds_impact_inelastic(double mp, double me, double v0, double *v_both);
void felds_impact_elastic(double mp, double me, double v0, double *v_probe, double *v_magnet);

/* The design-phase contact of §2.3 (Table 2.3): a sphere of radius R pressed into a face of
 * Brinell hardness HB (kgf/mm^2, the mean contact pressure) deforms it plastically over the
 * cap area pi a^2 = 2 pi R delta, so the contact force grows linearly, F = 2 pi R p delta with
 * p = HB g0 10^6 Pa: a spring of stiffness k = 2 pi R p. A probe of mass m at speed v then
 * stays in contact for half a period, pi sqrt(m/k), independent of v, with peak force
 * v sqrt(k m) — the behaviour of Table 2.3, whose times scale as HB^(-1/2). */
struct felds_brinell {
    double stiffness;    /* N/m */
    double contact_time; /* s */
    double peak_force;   /* N */
};

int felds_brinell_contact(double hb, double radius, double mass, double speed,
                          struct felds_brinell *out, struct felds_error *err);

FELDS_END_DECLS

#endif
