/* felds — the launcher (GUN): a helical spring that pushes the ring and the probe, with
 * friction in its guides (thesis §2.4, §3.4; docs/launcher.md derives the model).
 *
 * The spring's moving mass counts a third in its kinetic energy (its velocity grows linearly
 * along it, eq. 3.17-3.18) and a half in its potential energy in 1 g (eq. 3.22). Friction is a
 * constant force over the stroke. Pure functions; SI units.
 */
#ifndef FELDS_LAUNCHER_H
#define FELDS_LAUNCHER_H

#include "felds/export.h"

#include "felds/status.h"

FELDS_BEGIN_DECLS

struct felds_spring_geometry {
    double wire_diameter; /* d, m */
    double mean_diameter; /* D, m */
    double active_turns;  /* i */
    double shear_modulus; /* G, Pa (spring steel: 79.3 GPa) */
    double density;       /* kg/m^3 (thesis: 8300) */
};

struct felds_spring_properties {
    double stiffness;    /* N/m, G d^4 / (8 D^3 i) (eq. 2.1) */
    double mass;         /* kg, rho (i + 1.5) pi D pi d^2 / 4 (eq. 3.27) */
    double solid_length; /* m, (i + 1.5) d: every turn touching */
};

/* Stiffness, mass and solid length; FELDS_ERR_RANGE for non-positive inputs. */
int felds_spring_properties(const struct felds_spring_geometry *g,
                            struct felds_spring_properties *out, struct felds_error *err);

struct felds_launch {
    double stiffness;   /* k, N/m */
    double probe_mass;  /* kg */
    double ring_mass;   /* kg */
    double spring_mass; /* kg */
    double friction;    /* N, constant over the stroke */
    double gravity;     /* m/s^2 against the launch (0 in microgravity) */
    double height;      /* m the probe climbs after the stroke in 1 g (eq. 3.20) */
};

/* The compression x that gives the probe speed v at the end (after climbing `height` in 1 g):
 * (1/2) k x^2 = (1/2) M v_g^2 + F x + M_g g x, with M = m_r + m_p + m_s/3,
 * M_g = m_r + m_p + m_s/2 and v_g^2 = v^2 + 2 g h (eq. 3.19, 3.23, 3.26); and the share of
 * the spring's energy that friction takes, 2 F / (k x). */
int felds_launch_compression(const struct felds_launch *l, double speed, double *compression,
                             double *friction_loss, struct felds_error *err);

/* The launch speed for compression x (after the climb in 1 g): 0 when the spring cannot beat
 * friction (and gravity). */
int felds_launch_speed(const struct felds_launch *l, double compression, double *speed,
                       struct felds_error *err);

/* The energy balance of Fig. 3.10 at compression x for launch speed v: the spring's energy
 * k x^2 / 2, and the energy the launch needs, M v_g^2 / 2 + (F + M_g g) x (as for
 * felds_launch_compression); they are equal at the compression to use. J. */
void felds_launch_energy(const struct felds_launch *l, double speed, double compression,
                         double *spring, double *needed);

/* Friction from bench tests: the incline angle at which the ring starts to slide,
 * mu = tan(theta) (eq. 3.25), and the guide friction mu k x sin(theta) of a spring pushing at
 * angle theta to the guides (eq. 3.24). */
double felds_friction_from_incline(double angle);
double felds_spring_side_friction(double mu, double stiffness, double compression, double angle);

FELDS_END_DECLS

#endif
