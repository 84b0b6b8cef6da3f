/* felds — the SEC target structure as a lumped model (thesis §3.1, eq. 3.4-3.5, Fig. 3.1):
 * degree of freedom 0 is the plate between load cells and dampers (m1, on the load cells to
 * the fixed platform), 1 the magnet and its support (m2, on the dampers), and with the probe
 * docked its mass is added to the magnet. Plain data; nothing allocated.
 */
#ifndef FELDS_SEC_H
#define FELDS_SEC_H

#include "felds/export.h"

#include "felds/config.h"
#include "felds/constants.h"
#include "felds/status.h"

FELDS_BEGIN_DECLS

#define FELDS_SEC_MAX_DOF 3

struct felds_sec_model {
    int n;                                          /* degrees of freedom */
    double m[FELDS_SEC_MAX_DOF];                    /* kg */
    double k[FELDS_SEC_MAX_DOF][FELDS_SEC_MAX_DOF]; /* N/m */
    double c[FELDS_SEC_MAX_DOF][FELDS_SEC_MAX_DOF]; /* N s/m */
    double cell_stiffness;                          /* N/m, all cells together (dof 0) */
};

/* The 2-mass model of a finished experiment; with_probe adds probe.mass to the magnet.
 * Damper damping c = 2 xi sqrt(m k) per damper with m the magnet's mass (eq. 3.1), the
 * probe's not included: the rubber's dashpot does not change when the probe docks.
 * FELDS_ERR_MISSING naming the key when a needed sec value is unset. */
int felds_sec_model_from_config(const struct felds_config *cfg, int with_probe,
                                struct felds_sec_model *out, struct felds_error *err);

/* The SEC's rocking about a horizontal axis (the same about every one: three or more cells
 * and dampers evenly spaced on their circles): the plate (dof 0, on the cells) and the magnet
 * (dof 1, on the dampers) as rigid bodies tilting by small angles, m their moments of inertia
 * (kg m^2) and k, c the tilt stiffness and damping (N m/rad, N m s/rad) of n springs of k_i
 * at radius r: n k_i r^2 / 2. The docked probe adds m_probe d^2 to the magnet, d from the
 * magnet's middle to the probe's centre. Default inertias: the plate a thin disc to the
 * cells' radius (m r^2 / 4), the magnet a solid cylinder of the face's radius a and its
 * length L (m (3 a^2 + L^2) / 12). FELDS_ERR_MISSING naming the key when a radius is unset
 * (the axial model needs none). Modes and response through felds_sec_modes. */
int felds_sec_rocking_from_config(const struct felds_config *cfg, int with_probe,
                                  struct felds_sec_model *out, struct felds_error *err);

/* The SEC as two rigid bodies (§5.3, Fig. 5.33): the plate on the cells and the magnet with
 * its support on the dampers, each moving along the axis and tilting by small slopes about x
 * and y. q = (u0, sx0, sy0, u1, sx1, sy1): a point p = (x, y) of body b moves by u_b + s_b.p
 * along +z. Cell k stands at the cells' radius at (k-1) 360/n degrees from +x, damper k at
 * the dampers' radius half a step further on; the magnet's centre of mass is
 * sec.magnet_offset from the axis, the plate's on it. The docked probe is a point mass on the
 * face at `probe_at` (x, y), its centre a probe radius beyond the face. With both radii set
 * and three or more cells and dampers the bodies can tilt (`tilting`); otherwise the slopes
 * are held at 0 and only the heave of felds_sec_model_from_config is left. Plain data. */
#define FELDS_SEC_BODY_DOF 6
#define FELDS_SEC_MAX_CELLS 64
struct felds_sec_body {
    double M[FELDS_SEC_BODY_DOF][FELDS_SEC_BODY_DOF]; /* kg, kg m, kg m^2 */
    double K[FELDS_SEC_BODY_DOF][FELDS_SEC_BODY_DOF]; /* N/m, N, N m */
    double C[FELDS_SEC_BODY_DOF][FELDS_SEC_BODY_DOF]; /* the same per second */
    double load[FELDS_SEC_BODY_DOF]; /* generalised force per m/s^2 of gravity along +z */
    double cell_at[FELDS_SEC_MAX_CELLS][2]; /* m */
    double cell_stiffness;                  /* N/m, one cell */
    int cells, tilting;
};

/* with_probe 0: the SEC alone (probe_at ignored). FELDS_ERR_MISSING as the axial model;
 * FELDS_ERR_RANGE naming the key for more than FELDS_SEC_MAX_CELLS cells, or a magnet's
 * centre of mass outside the dampers' circle. */
int felds_sec_body_from_config(const struct felds_config *cfg, int with_probe,
                               const double probe_at[2], struct felds_sec_body *out,
                               struct felds_error *err);

/* The body model's six modes, by frequency (Hz, ascending), with damping ratios and, per
 * mode, the share of its motion's kinetic energy that is tilt (0: pure heave, 1: pure
 * rocking). FELDS_ERR_INVALID for a body that does not tilt (no radii, or fewer than three
 * cells or dampers). */
int felds_sec_body_modes(const struct felds_sec_body *body, double freq[FELDS_SEC_BODY_DOF],
                         double xi[FELDS_SEC_BODY_DOF], double tilt[FELDS_SEC_BODY_DOF],
                         struct felds_error *err);

/* Natural frequencies (Hz, ascending) and damping ratios of the model's modes, from the
 * eigenvalues lambda of the first-order system: f = |lambda| / 2 pi, xi = -Re(lambda)/|lambda|.
 * freq and xi hold model->n values. */
int felds_sec_modes(const struct felds_sec_model *model, double *freq, double *xi,
                    struct felds_error *err);

/* The force in the load cells per unit harmonic force on dof `in` at frequency f (Hz):
 * (cells' stiffness) x_0 with x = (K - w^2 M + i w C)^-1 e_in, as magnitude and phase (rad).
 * The magnitude is 1 at f = 0 (statics: all the force goes through the cells). */
void felds_sec_transmissibility(const struct felds_sec_model *model, int in, double f,
                                double *magnitude, double *phase);

/* The SEC's motion: the plate's and the magnet's displacement (m, along +z, towards the GUN
 * and the probe, from where the springs rest) and velocity (m/s). */
struct felds_sec_state {
    double u[2], v[2];
};

/* A probe of mass m3 that touches the magnet's face moving at *v3 (m/s along +z: negative
 * towards the magnet) recoils off the model's magnet through the contact law of eq. 3.5 (a
 * spring k3 and dashpot c3 that push only in compression), the magnet's pull `hold` (N, >= 0)
 * drawing the two together, the SEC's springs and dampers behind. Followed from the touch
 * to the parting by the exact flow of its linear pieces: *v3 and *s become their states then,
 * *duration the contact's time (s). When the pull keeps them together for 3 contact times the
 * probe stays: *v3 is the magnet's velocity and *stuck 1. Momentum is passed on through the
 * springs only, so a model without springs conserves it exactly. */
int felds_sec_contact(const struct felds_sec_model *model, double m3, double k3, double c3,
                      double hold, struct felds_sec_state *s, double *v3, double *duration,
                      int *stuck, struct felds_error *err);

/* The SEC for dt seconds under its springs and dampers and the magnet's pull towards a
 * probe off its face (`pull`, N along +z: the reaction of the pull on the probe). */
int felds_sec_free(const struct felds_sec_model *model, double pull, struct felds_sec_state *s,
                   double dt, struct felds_error *err);

/* The load-cell measurement chain (§4.2.1): a cell of rated load `capacity` (kg) gives
 * sensitivity × excitation volts at that load; an amplifier scales this to its full-scale
 * range, and an ADC of `bits` bits digitises plus or minus that range. */
struct felds_cell_chain {
    double gain;       /* amplifier gain, range / (sensitivity excitation) */
    double lsb;        /* V, one ADC step: 2 range / 2^bits */
    double resolution; /* kg per ADC step */
    double full_scale; /* N at the amplifier's full range */
};

int felds_cell_chain_from_config(const struct felds_config *cfg, struct felds_cell_chain *out,
                                 struct felds_error *err);

/* The ADC's reading, in volts, of a force f (N) on one cell: amplified, clipped to the range
 * and rounded to whole steps. */
double felds_cell_record(const struct felds_config *cfg, const struct felds_cell_chain *chain,
                         double f);

/* A drop's timeline for the SEC (§3.1.3, Fig. 3.5, Fig. 4.4): 1 g until release, then
 * microgravity; the probe arrives at impact_speed at t_impact (NaN: it never does) and stays
 * under the magnet's pull holding_force. With sec.contact set the probe is a third mass on a
 * contact that pushes only in compression (eq. 3.5), so it can bounce; without, it sticks at
 * once, momentum conserved (the inelastic case of §3.1.1). */
struct felds_sec_drop {
    double t_release, t_impact, t_end; /* s */
    double gravity;                    /* m/s^2 before release */
    double impact_speed;               /* m/s */
    double holding_force;              /* N */
    double sample_rate;                /* Hz of the samples handed to `sample` */
    double deceleration;               /* m/s^2 from t_end on (50 g0 at ZARM), 0 for none */
    double deceleration_time;          /* s of it; the cells sit on their end stops meanwhile */
    double impact_at[2];               /* m, where the probe meets the face, from the axis */
};

/* The ZARM drop-tower timeline (thesis §3.1.3, Fig. 4.4): release into microgravity at 2 s
 * after the recording starts, the experiment's environment.duration of microgravity, then
 * 50 g0 of deceleration for 0.3 s; 1 g before release; impact at 4.3 s (Fig. 4.4's, until
 * felds_sec_impact_from_flight puts the flight's); samples at load_cells.sample_rate
 * (1000 Hz when unset). impact_speed and holding_force are left NaN for the caller. */
#define FELDS_ZARM_RELEASE_TIME 2.0
#define FELDS_ZARM_IMPACT_TIME 4.3
#define FELDS_ZARM_DECELERATION (50 * FELDS_G0)
#define FELDS_ZARM_DECELERATION_TIME 0.3
void felds_sec_drop_from_config(const struct felds_config *cfg, struct felds_sec_drop *drop);

/* The same for one drop of the campaign (drop may be NULL): sampled at its load_cell_rate
 * when it has one. FELDS_ERR_RANGE naming the rate's key when the drop would take more than
 * FELDS_SEC_MAX_SAMPLES samples (checked before it becomes a size). */
#define FELDS_SEC_MAX_SAMPLES 1e8
int felds_sec_drop_for(const struct felds_config *cfg, const struct felds_drop *drop,
                       struct felds_sec_drop *out, struct felds_error *err);

/* What the flight of a finished experiment, launched at the release, brings to the SEC:
 * t_impact becomes the release plus the flight's first contact (NaN when the probe never
 * arrives: no impact), and what drop leaves NaN of impact_speed and holding_force becomes the
 * flight's (its speed at the contact; the magnet's pull on the probe at a 1 mm gap). */
int felds_sec_impact_from_flight(const struct felds_config *cfg, struct felds_sec_drop *drop,
                                 struct felds_error *err);

struct felds_sec_result {
    double peak_cell_force; /* N on one cell, the largest |F| of any after release */
    double peak_deflection; /* of full scale, the largest after release (1 = 100 %) */
    double preload;         /* N on one cell in 1 g */
    double damping_time;    /* s after release until |F| stays below 5 % of its swing */
    double bounce_gap;      /* m, the largest gap the probe opened after impact (0: none) */
    int samples;
};

/* Called for every sample: time, the force on each of the `cells` cells (N, positive in
 * tension; held at the rated load by the end stops while it would exceed it), cell k at
 * felds_sec_body's cell_at[k]. The array is the simulation's: read it, do not keep it. */
typedef void (*felds_sec_sample_fn)(double t, const double *cell_force, int cells, void *user);

/* The drop on the body model (felds_sec_body): heave, and with the radii the rocking that a
 * magnet off the axis (sec.magnet_offset) starts at the release and an impact off the axis
 * (drop->impact_at) starts at the impact. sample may be NULL. */
int felds_sec_simulate(const struct felds_config *cfg, const struct felds_sec_drop *drop,
                       felds_sec_sample_fn sample, void *user, struct felds_sec_result *out,
                       struct felds_error *err);

FELDS_END_DECLS

#endif
