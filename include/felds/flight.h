/* felds — the probe's flight from the GUN to the magnet (thesis §2.2, §5.1): a rigid sphere
 * in 3-D under the magnetic force, quadratic air drag (eq. 5.1), gravity along +z and the
 * tether's friction while it deploys, integrated by Dormand–Prince 5(4) with events.
 * docs/flight.md gives the model and the outcomes.
 */
#ifndef FELDS_FLIGHT_H
#define FELDS_FLIGHT_H

#include "felds/export.h"

#include "felds/config.h"
#include "felds/export.h"
#include "felds/field.h"
#include "felds/ode.h"
#include "felds/probe.h"
#include "felds/sec.h"
#include "felds/status.h"
#include "felds/series.h"
#include "felds/table.h"

FELDS_BEGIN_DECLS

enum felds_outcome {
    FELDS_DOCKED,  /* stays in the magnetic well after contact */
    FELDS_ESCAPED, /* bounces off and leaves */
    FELDS_MISS,    /* reaches the face plane outside the face */
    FELDS_STALL,   /* stops and turns back before contact, or is held by the tether's friction
                      at the top of a bounce */
    FELDS_TAUT,    /* the tether runs out */
    FELDS_TIMEOUT  /* microgravity ends first */
};

/* "docked", "escaped", ... (static storage). */
const char *felds_outcome_name(enum felds_outcome o);

/* What many flights share: the force tables read from their files, made by the FEM for a
 * pot core or made with error control for a coil flown off the axis, the tether's friction
 * series, and the coil's stand-ins for exact flights off the axis. The first flight that
 * needs one makes it here; the others with the same inputs (compared by value) borrow it.
 * Each is kept until the context is freed or trimmed, so one context serves flights of
 * different experiments too (a design's candidates). Thread-safe: flights may be set up from several
 * threads at once, and the context makes one thing at a time (the FEM, through Gmsh, can only
 * run one at a time anyway). Created by felds_flight_shared_create and owned by the caller,
 * who frees it with felds_flight_shared_free after the last flight that borrows from it. */
struct felds_flight_shared;
int felds_flight_shared_create(struct felds_flight_shared **out, struct felds_error *err);
void felds_flight_shared_free(struct felds_flight_shared *shared);
/* Frees all but the `keep` things of shared that were lent last, for one context that serves
 * a long run of experiments (a design's candidates); no flight may be borrowing the others.
 * A context keeps at most 16 things: past that a flight makes its own, freed with it. */
void felds_flight_shared_trim(struct felds_flight_shared *shared, int keep);

/* Everything the flight needs, in SI; felds_flight_from_config fills it from an experiment. */
struct felds_flight {
    struct felds_source magnet; /* no field when the current is 0 */
    int has_magnet;
    const struct felds_force_table *table; /* when set, the forces come from here */
    double force_scale; /* the magnetic force times this (magnet.table.scale; a fit's scale) */
    struct felds_probe_spec probe;
    double mass, radius; /* kg, m */
    double face_radius;  /* m */
    double position[3], velocity[3];
    double gravity; /* m/s^2 along +z */
    double air_density, drag_coefficient;
    double axial_friction, lateral_friction;        /* N, while the tether deploys */
    double friction_time; /* s after launch that axial_friction acts (INFINITY: all flight) */
    double viscous_friction;                        /* N s/m, added to the axial one per m/s */
    const struct felds_series *friction_in_time;    /* replaces axial_friction when set */
    struct felds_flight_jam {                       /* the tether's jam, when active */
        int active;
        double start, form_time; /* s after launch; s to the full wrap */
        double mu, wrap, tension; /* the capstan: tension e^(mu theta), theta -> wrap */
    } jam;
    double anchor[3], tether_length;                /* the tether's fixed end */
    double tether_stiffness, tether_damping; /* past its length; stiffness 0: it stops dead */
    double restitution;                      /* of a bounce on a fixed face ... */
    int sec_impact; /* ... or 1: the probe meets the SEC's recoiling magnet (felds_sec_contact) */
    struct felds_sec_model sec;                   /* the SEC without the probe */
    double contact_stiffness, contact_damping; /* N/m, N s/m (sec.contact) */
    double duration;                         /* s */
    double escape_gap; /* m: a bounce that carries the probe this far escapes */
    struct felds_flight_shared *own; /* private: what this flight made for itself alone */
};

/* The radius of the magnet's face (m): magnet.face_radius, else the pot core's radius, else
 * the coil's outer radius. */
double felds_flight_face_radius(const struct felds_config *cfg);

/* The flight of a finished experiment: launched from its surface gun.distance above the face
 * at gun.speed, or at the launcher's speed for gun.compression (felds_launch_speed), tilted by
 * gun.misalignment in the x-z plane, with the lateral velocity ratio along y. A pot-core
 * magnet's forces come from a force table the FEM makes here (felds_fem_force_table: 51 x 51
 * points at 2 mm, coarse mesh; some seconds); a coil flown off the axis gets an (r, z) table
 * made with error control (felds_force_table_make_adaptive, magnet.flight_table.*; a few
 * seconds), or with magnet.flight_force: exact a Chebyshev stand-in of its field over the
 * flight's region (10^-12 of the field; ~0.2 s). Tables go through the on-disk cache. What
 * it reads or makes comes from shared (NULL: the flight keeps its own). Release with
 * felds_flight_free. */
int felds_flight_from_config(const struct felds_config *cfg, struct felds_flight_shared *shared,
                             struct felds_flight *f, struct felds_error *err);

/* felds_flight_from_config for a flight whose launch the caller will move off the axis (a
 * fit of its launch): a coil's table or stand-in is made even when the experiment's own launch
 * is on the axis, where felds_flight_from_config would leave it out. */
int felds_flight_from_config_off_axis(const struct felds_config *cfg,
                                      struct felds_flight_shared *shared, struct felds_flight *f,
                                      struct felds_error *err);

/* The tether's axial friction at time t after launch (N, >= 0, before the viscous part): the
 * friction series when there is one; else axial_friction until friction_time; from a jam's
 * start the capstan's tension e^(mu theta(t)), theta growing linearly from 0 to wrap over
 * form_time (at once when form_time is 0). */
double felds_flight_axial_friction(const struct felds_flight *f, double t);

/* Releases what the flight made for itself (not what it borrows from a shared context). */
void felds_flight_free(struct felds_flight *f);

struct felds_flight_result {
    enum felds_outcome outcome;
    double t_end;
    double t_contact;    /* s, NaN if none */
    double impact_speed; /* m/s at the first contact, NaN if none */
    double contact_point[3];
    double launch_speed;
    double max_lateral;  /* m, the largest distance from the axis */
    double energy_error; /* |change of kinetic energy - work of all forces| / scale, up to the
                            first contact (or the end without one) */
    int bounces;
    long steps;
    double position[3], velocity[3]; /* the state at t_end */
};

/* Called with each accepted step's dense output (t, state (x, y, z, vx, vy, vz) by
 * felds_ode_dense_eval). May be NULL. */
typedef felds_ode_step_fn felds_flight_step_fn;

int felds_fly(const struct felds_flight *f, double rtol, felds_flight_step_fn on_step, void *user,
              struct felds_flight_result *out, struct felds_error *err);

/* The forces on the probe at (p, v), N, part by part. */
struct felds_flight_forces {
    double magnetic[3], drag[3], gravity[3], tether[3], total[3];
};

int felds_flight_force(const struct felds_flight *f, double t, const double p[3], const double v[3],
                       struct felds_flight_forces *out, struct felds_error *err);

/* The gap (m) between the face and the probe's surface, on the axis, out to which the
 * flight's magnet pulls the probe with at least threshold (N; FELDS_PERTURBATION_FORCE is the
 * thesis's 15 mN): bisection between 1 mm and 30 cm on the flight's own force (its table or
 * source, with its force_scale), taking the pull as falling with the gap. NaN when it is
 * below the threshold at 1 mm or above it at 30 cm. */
double felds_flight_capture_gap(const struct felds_flight *f, double threshold);

/* A flight's trajectory sampled at a fixed interval from the integrator's dense output: pass
 * felds_trajectory_step as felds_fly's on_step and the trajectory as its user pointer. Each row
 * has FELDS_TRAJECTORY_COLUMNS values, named by felds_trajectory_columns: t, position,
 * velocity, acceleration and the forces part by part (magnetic, drag, gravity, tether). The
 * accelerations and forces are filled when a flight is given, NaN otherwise (positions and
 * velocities are then all it costs). rows is allocated as the flight goes and owned by the
 * trajectory: felds_trajectory_free releases it. When memory runs out, sampling stops and
 * `truncated` is set. */
#define FELDS_TRAJECTORY_COLUMNS 22
struct felds_trajectory {
    const struct felds_flight *flight; /* NULL: no forces */
    double dt, next;                   /* s: the interval, the next sample's time */
    int n, cap, truncated;
    double *rows; /* n rows of FELDS_TRAJECTORY_COLUMNS */
};
extern const char *const felds_trajectory_columns[FELDS_TRAJECTORY_COLUMNS];

/* Starts an empty trajectory sampled every dt seconds from t = 0 (rows NULL). */
void felds_trajectory_init(struct felds_trajectory *tr, const struct felds_flight *flight,
                           double dt);
void felds_trajectory_step(const struct felds_ode_dense *d, void *trajectory);
void felds_trajectory_free(struct felds_trajectory *tr);

FELDS_END_DECLS

#endif
