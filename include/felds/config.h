/* felds — the experiment: one struct that every stage reads, loaded from a YAML file.
 *
 * An experiment file is YAML with `felds: 1` and the sections environment, magnet, probe,
 * gun, tether, sec, cameras, load_cells and drops (docs/experiment-files.md lists every key,
 * its unit and default). Quantities are SI numbers or strings with units ("34 cm"). The
 * FELDs 2014 drop-tower set-up is compiled in as the default.
 *
 * A struct felds_config is plain data owned by the caller: no pointers inside, copy it with
 * `=`, nothing to free. Unset optional numbers are NaN; unset counts are FELDS_UNSET_COUNT
 * (a count of 0 is a value given, and refused where a count must be positive).
 * Typical use: felds_config_load_file (or felds_config_default), felds_config_set for each
 * override, then felds_config_finish, which fills defaults, derives what follows and checks
 * the whole experiment.
 */
#ifndef FELDS_CONFIG_H
#define FELDS_CONFIG_H

#include "felds/export.h"

#include "felds/status.h"

FELDS_BEGIN_DECLS

#define FELDS_CONFIG_VERSION 1
#define FELDS_NAME_MAX 32
#define FELDS_MAX_DROPS 16
#define FELDS_MAX_CAMERAS 8
#define FELDS_CONFIG_MAX_FIELDS 96 /* scalar keys outside the named collections */
#define FELDS_CONFIG_MAX_WARNINGS 8
#define FELDS_ENTRY_MAX_FIELDS 32  /* keys of one drop or camera */
#define FELDS_CONFIG_PATH_MAX 256  /* file names inside an experiment */
#define FELDS_UNSET_COUNT (-2147483647 - 1) /* INT_MIN: a count not given */

enum felds_magnet_model {
    FELDS_MAGNET_UNSET = 0,
    FELDS_MAGNET_COIL,     /* air-core coil */
    FELDS_MAGNET_POT_CORE, /* coil in an iron pot core */
    FELDS_MAGNET_TABLE     /* imported force table */
};

enum felds_probe_model { FELDS_PROBE_UNSET = 0, FELDS_PROBE_SPHERE, FELDS_PROBE_DIPOLE };

/* How a flight takes a coil's force on a sphere off the axis (on it the axial series is exact
 * and fast): from an error-controlled (r, z) table made at set-up and cached (unset or
 * table), or from the multipole series at every step (exact). */
enum felds_flight_force { FELDS_FLIGHT_FORCE_UNSET = 0, FELDS_FLIGHT_FORCE_TABLE,
                          FELDS_FLIGHT_FORCE_EXACT };

/* The GUN's release (Table 4.1, R): what lets the tether go when the constantan wire burns. */
enum felds_release {
    FELDS_RELEASE_UNSET = 0,
    FELDS_RELEASE_SPRING, /* R = 1: a torsion spring opens the restraint */
    FELDS_RELEASE_THREAD  /* R = 2: a textile thread, burnt through */
};

enum felds_core_material {
    FELDS_CORE_UNSET = 0,
    FELDS_CORE_LINEAR,        /* magnet.core.mu_r */
    FELDS_CORE_SOFT_IRON,     /* built-in B-H curve */
    FELDS_CORE_GREY_CAST_IRON, /* built-in B-H curve */
    FELDS_CORE_TABLE           /* magnet.core.bh_table */
};

/* The iron pot core of magnet.model: pot-core (docs/fem.md). */
struct felds_core {
    double radius, height; /* m; the face is z = 0, the body z < 0 */
    int pole;              /* 1: the pole inside the coil is there; -1 unset */
    enum felds_core_material material;
    double mu_r;    /* for material: linear */
    double density; /* kg/m^3; NaN: the material's */
    char bh_table[FELDS_CONFIG_PATH_MAX]; /* material: table; relative to the experiment */
};

struct felds_environment {
    double gravity;     /* m/s^2 along +z (0 in microgravity) */
    double duration;    /* s of microgravity */
    double air_density; /* kg/m^3 */
};

struct felds_coil_geometry {
    double r_inner, r_outer; /* m, winding radii */
    double length;           /* m, winding length along the axis */
    int turns;
    double wire_diameter; /* m, conductor diameter */
    double fill;          /* copper area / winding window area */
    double resistivity;   /* Ohm m */
};

struct felds_supply {
    double voltage; /* V */
    double current; /* A; NaN = follows from voltage and resistance */
};

struct felds_magnet {
    enum felds_magnet_model model;
    struct felds_coil_geometry coil;
    struct felds_supply supply;
    double face_radius; /* m, the pole face's radius; NaN = the coil's outer radius */
    struct felds_core core;
    struct {
        char file[FELDS_CONFIG_PATH_MAX]; /* magnet.model: table; relative to the experiment */
        double scale;                     /* multiplies the table's forces */
    } table;
    double force_scale; /* multiplies the magnet's force on the flying probe (a fitted scale) */
    enum felds_flight_force flight_force;
    struct {
        double rtol, atol; /* the table's tolerance: max(rtol |F|, atol); 1e-4, 1e-6 N */
    } flight_table;
};

struct felds_probe {
    enum felds_probe_model model;
    double radius;           /* m */
    double shell;            /* m, shell thickness; 0 = solid sphere */
    double mass;             /* kg */
    double mu_r;             /* relative permeability of the iron */
    double moment;           /* A m^2, dipole probes only; NaN otherwise */
    double saturation;       /* T, saturation polarisation of the iron */
    double drag_coefficient; /* C_d of the quadratic air drag (thesis eq. 5.1: 0.5) */
    char bh_table[FELDS_CONFIG_PATH_MAX]; /* the FEM's B-H curve for the probe; "" none */
};

struct felds_spring {
    double stiffness; /* N/m */
    double mass;      /* kg */
};

struct felds_gun {
    double distance;               /* m, from the magnet face to the probe's surface at launch */
    double compression;            /* m */
    double misalignment;           /* rad */
    double speed;                  /* m/s at launch; NaN = from the spring and gun.compression */
    double lateral_velocity_ratio; /* lateral / axial launch velocity (Table 2.2) */
    double offset[2];              /* m, the launch point's x and y off the magnet's axis */
    double ring_mass;              /* kg, the ring the spring pushes */
    double friction;               /* N, guide friction over the stroke */
    enum felds_release release;    /* default: spring */
    struct felds_spring spring;
};

/* How a jam forms with one release: when the bunch starts (s after launch) and how long it
 * takes to reach its full wrap. */
struct felds_jam_onset {
    double time, form_time; /* s */
};

/* The tether bunched around the GUN's central screw (thesis §4.1, §5.2): from the onset the
 * line is drawn over the screw, and the capstan law sets the friction, T0 e^(mu theta), with
 * the wrap angle theta growing linearly to `wrap` over the onset's form_time (docs/flight.md). */
struct felds_jam {
    int active;             /* 1: this flight jams (a drop's `jammed`); 0 or -1: it does not */
    double mu;              /* the line's friction coefficient on the screw */
    double wrap;            /* rad, the final wrap angle */
    double tension;         /* N, T0, the line's back tension; NaN: tether.friction */
    struct felds_jam_onset spring, thread; /* per release */
};

struct felds_tether {
    double length;           /* m */
    double friction;         /* N, axial, against the motion while deploying */
    double friction_time;    /* s after launch that the axial friction acts; NaN: all flight */
    double lateral_friction; /* N */
    double viscous_friction; /* N s/m: axial friction grows with the payout speed */
    char friction_table[FELDS_CONFIG_PATH_MAX]; /* t, friction: replaces friction; "" none */
    double stiffness, damping; /* N/m (NaN: it stops the probe dead), N s/m past its length */
    struct felds_jam jam;
};

struct felds_sec_cells {
    int count;
    double capacity;   /* kg, rated load as a mass */
    double deflection; /* m at the rated load */
    double stiffness;  /* N/m per cell; default capacity g0 / deflection */
    double radius;     /* m, of the circle they stand on, evenly spaced (the rocking) */
};

struct felds_sec_dampers {
    int count;
    double stiffness;     /* N/m per damper */
    double damping_ratio; /* xi of c = 2 xi sqrt(m k), m the magnet's moving mass (eq. 3.1) */
    double radius;        /* m, of their circle, evenly spaced (the rocking) */
};

struct felds_sec_contact {
    double stiffness; /* k3, N/m, probe on magnet (felds impact contact) */
    double damping;   /* c3, N s/m */
};

struct felds_sec {
    double structure_mass; /* kg, plate between dampers and load cells (m1) */
    double magnet_mass;    /* kg, electromagnet and its support (m2) */
    double structure_inertia; /* kg m^2 about a diameter; default a disc to the cells */
    double magnet_inertia;    /* kg m^2 about a diameter; default the magnet's cylinder */
    double magnet_offset[2];  /* m, the magnet's centre of mass from the axis (x, y); 0 */
    struct felds_sec_cells load_cells;
    struct felds_sec_dampers dampers;
    struct felds_sec_contact contact;
};

/* The load cells' measurement chain (§4.2.1). */
struct felds_load_cells {
    double excitation;      /* V */
    double sensitivity;     /* V/V at the rated load */
    double amplifier_range; /* V, full-scale output of the amplifier */
    int adc_bits;
    double sample_rate; /* Hz */
    double noise;       /* V rms at the ADC's input */
};

/* One camera of the rig (docs/sensors.md): a pinhole with Brown-Conrady distortion, placed at
 * position and turned to look at look_at, the image's up towards the magnet (-z) and rolled
 * by roll about the line of sight. Unset values are NaN: felds_camera_from_config gives
 * their defaults. */
struct felds_camera {
    char name[FELDS_NAME_MAX];
    double fps;
    int width, height;       /* pixels */
    double position[3];      /* m */
    double look_at[3];       /* m */
    double roll;             /* rad */
    double focal_length;     /* px, along u */
    double aspect;           /* fy / fx */
    double cx, cy;           /* px, the principal point (default: the image's centre) */
    double k1, k2, k3;       /* radial distortion */
    double p1, p2;           /* tangential distortion */
    double exposure;         /* s, the shutter's open time (default half the frame period) */
    double readout;          /* s, a rolling shutter's from the first row's exposure to the
                                last's (0 or unset: a global shutter, every row at once) */
    double start;            /* s: frame 0's mid-exposure on the recording's clock */
    double read_noise;       /* DN rms */
    double gain;             /* electrons per DN (the shot noise) */
    unsigned int line[FELDS_ENTRY_MAX_FIELDS];
};

/* An LED flash that every camera sees (thesis §4.2.2): a bright spot at position, on for
 * duration from time on the recording's clock, that also lights the whole scene a little. */
struct felds_flash {
    double time, duration; /* s */
    double position[3];    /* m */
};

/* One drop of a campaign: its parameters (Table 4.1 and what the analysis of its recordings
 * found: the tether's friction, whether it jammed) and what was recorded, to set against the
 * simulation. Unset values are NaN (booleans -1): the experiment's own hold. */
struct felds_drop {
    char name[FELDS_NAME_MAX];
    double compression;      /* m */
    double distance;         /* m */
    double misalignment;     /* rad */
    int release;             /* release system type, 1 or 2 (Table 4.1) */
    int jammed;              /* 1: the tether jammed (tether.jam applies) */
    double tether_friction;  /* N, axial */
    double lateral_friction; /* N */
    double friction_time;    /* s */
    double load_cell_rate;   /* Hz */
    /* recorded */
    int docked;                   /* 1 docked, 0 not, -1 unknown */
    double recorded_launch_speed; /* m/s */
    double recorded_bend;         /* m, the gap where the path bent towards the axis */
    char recordings[FELDS_CONFIG_PATH_MAX]; /* the folder of its recordings (felds synth
                                               drop's layout, docs/sensors.md); "" none */
    unsigned int line[FELDS_ENTRY_MAX_FIELDS];
};

struct felds_config {
    int version;
    struct felds_environment environment;
    struct felds_magnet magnet;
    struct felds_probe probe;
    struct felds_gun gun;
    struct felds_tether tether;
    struct felds_sec sec;
    struct felds_load_cells load_cells;
    struct felds_flash flash;
    int n_cameras;
    struct felds_camera cameras[FELDS_MAX_CAMERAS];
    int n_drops;
    struct felds_drop drops[FELDS_MAX_DROPS];

    /* Where each value came from, for messages: the file name ("" for the default) and the
     * 1-based line of each scalar key (0 = not from the file). */
    char source[FELDS_ERROR_SOURCE_MAX];
    unsigned int line[FELDS_CONFIG_MAX_FIELDS];
    /* 1 for a value felds_config_finish derived from others (the coil's length from its
     * turns, the load cells' stiffness from their rating): the next finish derives it again,
     * so that an override of what it depends on is followed. A value given is never derived. */
    unsigned char derived[FELDS_CONFIG_MAX_FIELDS];
    unsigned char overridden[FELDS_CONFIG_MAX_FIELDS]; /* 1: set by --set or a drop */
    /* What felds_config_finish let pass but a user would want to know: keys given that this
     * experiment does not use (probe.moment for a sphere, the coil under a table magnet, a
     * pot core's mu_r with a curve of its own), each "SOURCE:LINE: key: why". */
    int n_warnings;
    char warnings[FELDS_CONFIG_MAX_WARNINGS][FELDS_ERROR_MESSAGE_MAX];
};

/* Empties cfg: every value unset. */
void felds_config_init(struct felds_config *cfg);

/* Loads the built-in FELDs 2014 experiment, finished. */
int felds_config_default(struct felds_config *cfg, struct felds_error *err);

/* Loads an experiment from a YAML file or from len bytes of YAML text (source names it in
 * messages). cfg is emptied first; call felds_config_finish after any felds_config_set. */
int felds_config_load_file(struct felds_config *cfg, const char *path, struct felds_error *err);
int felds_config_load_string(struct felds_config *cfg, const char *yaml, unsigned long len,
                             const char *source, struct felds_error *err);

/* Applies one override "key.path=value" (value as in a file: "34 cm", "coil", "true").
 * Keys of drops and cameras are "drops.NAME.key"; a new NAME adds an entry. */
int felds_config_set(struct felds_config *cfg, const char *assignment, struct felds_error *err);

/* Sets one number: key as for felds_config_set, value in SI (0 or 1 for a flag; a whole
 * number for a count). For studies, which vary values without writing and re-reading text.
 * FELDS_ERR_TYPE for a key that takes a name or a path. */
int felds_config_set_number(struct felds_config *cfg, const char *key, double value,
                            struct felds_error *err);

/* A top-level numeric key's SI unit (static storage; "" when dimensionless or a count) and
 * whether it takes whole numbers (a count or a flag), and its value in cfg (NaN when unset;
 * a count not given is FELDS_UNSET_COUNT). FELDS_ERR_UNKNOWN_KEY for a key that is no
 * top-level key (a drop's or a camera's included), FELDS_ERR_TYPE for one that takes a name
 * or a path. For the design optimiser, which varies and reads keys by name. */
int felds_config_key_unit(const char *key, const char **unit, int *whole,
                          struct felds_error *err);
int felds_config_get_number(const struct felds_config *cfg, const char *key, double *value,
                            struct felds_error *err);

/* Applies the drop called name (Table 4.1): each of its parameters that is given replaces the
 * experiment's (compression, distance, misalignment and release the gun's, a compression
 * unsetting gun.speed so that the launcher decides it; the frictions and friction_time the
 * tether's; jammed sets tether.jam.active). Apply it after loading the file and before
 * felds_config_set, so that an override beats the drop: file < drop < --set.
 * FELDS_ERR_INVALID if there is no such drop. */
int felds_config_apply_drop(struct felds_config *cfg, const char *name, struct felds_error *err);

/* The assignments ("key=value", not owned) and drop `name` (NULL: none) applied to cfg in the
 * order that makes every door set a drop alike: first the assignments to drops.* (they edit
 * or add the entry that the drop is applied from), then the drop, then the rest (which beat
 * the drop's values). cfg is not finished. */
int felds_config_apply_drop_sets(struct felds_config *cfg, const char *name,
                                 const char *const *sets, int nsets, struct felds_error *err);

/* Fills the documented defaults of unset optional values, derives what follows from others
 * (the coil length from turns, wire and fill), and checks required values and physical
 * ranges. Returns FELDS_OK or an input error naming the key and its line. */
int felds_config_finish(struct felds_config *cfg, struct felds_error *err);

/* Writes cfg as YAML that felds_config_load_string reads back to the same values.
 * *out is allocated and owned by the caller, who releases it with felds_config_yaml_free. */
int felds_config_to_yaml(const struct felds_config *cfg, char **out, struct felds_error *err);
void felds_config_yaml_free(char *yaml);

/* The same YAML with a comment after each value saying where it came from: "line N" of the
 * file (with the comment that line carries in source_text, the file's text or
 * felds_config_builtin_yaml()), "derived", "default", or "a default, a drop or --set" for a
 * value the file did not give. With source_text NULL: felds_config_to_yaml. */
int felds_config_to_yaml_sources(const struct felds_config *cfg, const char *source_text,
                                 char **out, struct felds_error *err);

/* A path from the experiment (magnet.table.file) resolved against the experiment file's
 * directory, into out of size n. FELDS_ERR_INVALID if it does not fit. */
int felds_config_path(const struct felds_config *cfg, const char *path, char *out, unsigned long n);

/* Checks that every file the experiment names (force table, B-H tables, friction table)
 * can be read: FELDS_ERR_NOFILE naming the first that cannot, with its key and line. */
int felds_config_check_files(const struct felds_config *cfg, struct felds_error *err);

/* The drop called name, or NULL. The pointer points into cfg. */
const struct felds_drop *felds_config_find_drop(const struct felds_config *cfg, const char *name);

/* The built-in experiment's YAML text (static storage). */
const char *felds_config_builtin_yaml(void);

/* Names of the enum values as used in files ("pot-core"); NULL for unset. */
const char *felds_magnet_model_name(enum felds_magnet_model m);
const char *felds_probe_model_name(enum felds_probe_model m);
const char *felds_core_material_name(enum felds_core_material m);
const char *felds_release_name(enum felds_release r);

FELDS_END_DECLS

#endif
