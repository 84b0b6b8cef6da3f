/* felds — experiment files: schema, YAML loading, overrides, checks and YAML output.
 *
 * One table describes every key (path, kind, SI unit, display unit, flags, default); loading,
 * --set, defaults, range checks and output all walk it, so a new key is one line here and
 * one line in docs/experiment-files.md.
 */
#define _POSIX_C_SOURCE 200809L
#include "felds/config.h"
#include "felds/constants.h"
#include "felds/units.h"

#include <errno.h>
#include <limits.h>
#include <math.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <threads.h>
#include <yaml.h>

enum kind { K_QUANTITY, K_INT, K_BOOL, K_ENUM, K_PATH };

enum {
    F_POSITIVE = 1, /* > 0 */
    F_NONNEG = 2,   /* >= 0 */
    F_DEFAULT = 4,  /* absent: takes .def */
};

struct field {
    const char *key;
    enum kind kind;
    const char *unit; /* SI unit, for the dimension check */
    const char *show; /* unit written by felds_config_to_yaml; "" = bare SI number */
    size_t offset;
    unsigned flags;
    double def;
    const char *const *names; /* K_ENUM: index = enum value */
};

static const char *const magnet_models[] = {NULL, "coil", "pot-core", "table", NULL};
static const char *const probe_models[] = {NULL, "sphere", "dipole", NULL};
static const char *const core_materials[] = {NULL,    "linear", "soft-iron", "grey-cast-iron",
                                             "table", NULL};
static const char *const releases[] = {NULL, "spring", "thread", NULL};
static const char *const flight_forces[] = {NULL, "table", "exact", NULL};

#define CF(member) offsetof(struct felds_config, member)
#define Q(key, member, unit, show, flags, def)                                                     \
    {                                                                                              \
        key, K_QUANTITY, unit, show, CF(member), flags, def, NULL                                  \
    }
#define I(key, member, flags, def)                                                                 \
    {                                                                                              \
        key, K_INT, "", "", CF(member), flags, def, NULL                                           \
    }
#define E(key, member, names)                                                                      \
    {                                                                                              \
        key, K_ENUM, "", "", CF(member), 0, 0, names                                               \
    }

static const struct field fields[] = {
    I("felds", version, 0, 0),
    Q("environment.gravity", environment.gravity, "m/s^2", "m/s^2", F_DEFAULT, 0.0),
    Q("environment.duration", environment.duration, "s", "s", F_POSITIVE, 0),
    Q("environment.air_density", environment.air_density, "kg/m^3", "kg/m^3", F_NONNEG | F_DEFAULT,
      1.225),
    E("magnet.model", magnet.model, magnet_models),
    Q("magnet.coil.r_inner", magnet.coil.r_inner, "m", "mm", F_NONNEG, 0),
    Q("magnet.coil.r_outer", magnet.coil.r_outer, "m", "mm", F_POSITIVE, 0),
    Q("magnet.coil.length", magnet.coil.length, "m", "mm", F_POSITIVE, 0),
    I("magnet.coil.turns", magnet.coil.turns, F_POSITIVE, 0),
    Q("magnet.coil.wire_diameter", magnet.coil.wire_diameter, "m", "mm", F_POSITIVE, 0),
    Q("magnet.coil.fill", magnet.coil.fill, "", "", F_POSITIVE | F_DEFAULT, 0.785398163397448),
    Q("magnet.coil.resistivity", magnet.coil.resistivity, "Ohm m", "Ohm m", F_POSITIVE | F_DEFAULT,
      1.68e-8),
    Q("magnet.supply.voltage", magnet.supply.voltage, "V", "V", F_POSITIVE, 0),
    Q("magnet.supply.current", magnet.supply.current, "A", "A", F_NONNEG, 0),
    Q("magnet.face_radius", magnet.face_radius, "m", "mm", F_POSITIVE, 0),
    Q("magnet.core.radius", magnet.core.radius, "m", "mm", F_POSITIVE, 0),
    Q("magnet.core.height", magnet.core.height, "m", "mm", F_POSITIVE, 0),
    {"magnet.core.pole", K_BOOL, "", "", CF(magnet.core.pole), 0, 0, NULL},
    E("magnet.core.material", magnet.core.material, core_materials),
    Q("magnet.core.mu_r", magnet.core.mu_r, "", "", F_POSITIVE, 0),
    Q("magnet.core.density", magnet.core.density, "kg/m^3", "kg/m^3", F_POSITIVE, 0),
    {"magnet.core.bh_table", K_PATH, "", "", CF(magnet.core.bh_table), 0, 0, NULL},
    {"magnet.table.file", K_PATH, "", "", CF(magnet.table.file), 0, 0, NULL},
    Q("magnet.table.scale", magnet.table.scale, "", "", F_POSITIVE | F_DEFAULT, 1.0),
    Q("magnet.force_scale", magnet.force_scale, "", "", F_POSITIVE | F_DEFAULT, 1.0),
    E("magnet.flight_force", magnet.flight_force, flight_forces),
    Q("magnet.flight_table.rtol", magnet.flight_table.rtol, "", "", F_POSITIVE | F_DEFAULT, 1e-4),
    Q("magnet.flight_table.atol", magnet.flight_table.atol, "N", "uN", F_POSITIVE | F_DEFAULT,
      1e-6),
    E("probe.model", probe.model, probe_models),
    Q("probe.radius", probe.radius, "m", "mm", F_POSITIVE, 0),
    Q("probe.shell", probe.shell, "m", "mm", F_NONNEG | F_DEFAULT, 0.0),
    Q("probe.mass", probe.mass, "kg", "g", F_POSITIVE, 0),
    Q("probe.mu_r", probe.mu_r, "", "", F_POSITIVE | F_DEFAULT, 1000.0),
    Q("probe.moment", probe.moment, "A m^2", "A m^2", F_POSITIVE, 0),
    Q("probe.saturation", probe.saturation, "T", "T", F_POSITIVE | F_DEFAULT, 2.0),
    Q("probe.drag_coefficient", probe.drag_coefficient, "", "", F_NONNEG | F_DEFAULT, 0.5),
    {"probe.bh_table", K_PATH, "", "", CF(probe.bh_table), 0, 0, NULL},
    Q("gun.distance", gun.distance, "m", "cm", F_POSITIVE, 0),
    Q("gun.compression", gun.compression, "m", "mm", F_NONNEG, 0),
    Q("gun.misalignment", gun.misalignment, "rad", "deg", F_DEFAULT, 0.0),
    Q("gun.speed", gun.speed, "m/s", "m/s", F_NONNEG, 0),
    Q("gun.lateral_velocity_ratio", gun.lateral_velocity_ratio, "", "", F_DEFAULT, 0.0),
    Q("gun.offset_x", gun.offset[0], "m", "mm", F_DEFAULT, 0.0),
    Q("gun.offset_y", gun.offset[1], "m", "mm", F_DEFAULT, 0.0),
    Q("gun.ring_mass", gun.ring_mass, "kg", "g", F_NONNEG | F_DEFAULT, 0.0),
    Q("gun.friction", gun.friction, "N", "mN", F_NONNEG | F_DEFAULT, 0.0),
    E("gun.release", gun.release, releases),
    Q("gun.spring.stiffness", gun.spring.stiffness, "N/m", "N/m", F_POSITIVE, 0),
    Q("gun.spring.mass", gun.spring.mass, "kg", "g", F_NONNEG, 0),
    Q("tether.length", tether.length, "m", "cm", F_POSITIVE, 0),
    Q("tether.friction", tether.friction, "N", "mN", F_NONNEG | F_DEFAULT, 0.0),
    Q("tether.friction_time", tether.friction_time, "s", "s", F_NONNEG, 0),
    Q("tether.lateral_friction", tether.lateral_friction, "N", "mN", F_NONNEG | F_DEFAULT, 0.0),
    {"tether.friction_table", K_PATH, "", "", CF(tether.friction_table), 0, 0, NULL},
    Q("tether.stiffness", tether.stiffness, "N/m", "N/m", F_POSITIVE, 0),
    Q("tether.damping", tether.damping, "N s/m", "N s/m", F_NONNEG | F_DEFAULT, 0.0),
    Q("tether.viscous_friction", tether.viscous_friction, "N s/m", "N s/m", F_NONNEG | F_DEFAULT, 0.0),
    {"tether.jam.active", K_BOOL, "", "", CF(tether.jam.active), 0, 0, NULL},
    Q("tether.jam.mu", tether.jam.mu, "", "", F_NONNEG | F_DEFAULT, 0.0),
    Q("tether.jam.wrap", tether.jam.wrap, "rad", "deg", F_NONNEG | F_DEFAULT, 0.0),
    Q("tether.jam.tension", tether.jam.tension, "N", "mN", F_NONNEG, 0),
    Q("tether.jam.spring.time", tether.jam.spring.time, "s", "s", F_NONNEG, 0),
    Q("tether.jam.spring.form_time", tether.jam.spring.form_time, "s", "s", F_NONNEG | F_DEFAULT, 0.0),
    Q("tether.jam.thread.time", tether.jam.thread.time, "s", "s", F_NONNEG, 0),
    Q("tether.jam.thread.form_time", tether.jam.thread.form_time, "s", "s", F_NONNEG | F_DEFAULT, 0.0),
    Q("sec.structure_mass", sec.structure_mass, "kg", "g", F_POSITIVE, 0),
    Q("sec.magnet_mass", sec.magnet_mass, "kg", "g", F_POSITIVE, 0),
    Q("sec.structure_inertia", sec.structure_inertia, "kg m^2", "kg m^2", F_POSITIVE, 0),
    Q("sec.magnet_inertia", sec.magnet_inertia, "kg m^2", "kg m^2", F_POSITIVE, 0),
    Q("sec.magnet_offset.x", sec.magnet_offset[0], "m", "mm", F_DEFAULT, 0),
    Q("sec.magnet_offset.y", sec.magnet_offset[1], "m", "mm", F_DEFAULT, 0),
    I("sec.load_cells.count", sec.load_cells.count, F_POSITIVE, 0),
    Q("sec.load_cells.capacity", sec.load_cells.capacity, "kg", "kg", F_POSITIVE, 0),
    Q("sec.load_cells.deflection", sec.load_cells.deflection, "m", "mm", F_POSITIVE, 0),
    Q("sec.load_cells.stiffness", sec.load_cells.stiffness, "N/m", "N/m", F_POSITIVE, 0),
    Q("sec.load_cells.radius", sec.load_cells.radius, "m", "mm", F_POSITIVE, 0),
    I("sec.dampers.count", sec.dampers.count, F_POSITIVE, 0),
    Q("sec.dampers.stiffness", sec.dampers.stiffness, "N/m", "N/m", F_POSITIVE, 0),
    Q("sec.dampers.damping_ratio", sec.dampers.damping_ratio, "", "", F_NONNEG, 0),
    Q("sec.dampers.radius", sec.dampers.radius, "m", "mm", F_POSITIVE, 0),
    Q("sec.contact.stiffness", sec.contact.stiffness, "N/m", "N/m", F_POSITIVE, 0),
    Q("sec.contact.damping", sec.contact.damping, "N s/m", "N s/m", F_NONNEG, 0),
    Q("load_cells.excitation", load_cells.excitation, "V", "V", F_POSITIVE, 0),
    Q("load_cells.sensitivity", load_cells.sensitivity, "", "mV/V", F_POSITIVE, 0),
    Q("load_cells.amplifier_range", load_cells.amplifier_range, "V", "V", F_POSITIVE, 0),
    I("load_cells.adc_bits", load_cells.adc_bits, F_POSITIVE, 0),
    Q("load_cells.sample_rate", load_cells.sample_rate, "Hz", "Hz", F_POSITIVE, 0),
    Q("load_cells.noise", load_cells.noise, "V", "mV", F_NONNEG | F_DEFAULT, 1e-3),
    Q("flash.time", flash.time, "s", "s", 0, 0),
    Q("flash.duration", flash.duration, "s", "ms", F_POSITIVE, 0),
    Q("flash.x", flash.position[0], "m", "cm", 0, 0),
    Q("flash.y", flash.position[1], "m", "cm", 0, 0),
    Q("flash.z", flash.position[2], "m", "cm", 0, 0),
};
#undef Q
#undef I
#undef E

#define NFIELDS (sizeof fields / sizeof fields[0])
_Static_assert(NFIELDS <= FELDS_CONFIG_MAX_FIELDS, "raise FELDS_CONFIG_MAX_FIELDS");

/* The named collections: drops and cameras. Their fields are offsets into one entry. */
#define DF(member) offsetof(struct felds_drop, member)
#define KF(member) offsetof(struct felds_camera, member)
static const struct field drop_fields[] = {
    {"compression", K_QUANTITY, "m", "mm", DF(compression), F_NONNEG, 0, NULL},
    {"distance", K_QUANTITY, "m", "cm", DF(distance), F_POSITIVE, 0, NULL},
    {"misalignment", K_QUANTITY, "rad", "deg", DF(misalignment), F_DEFAULT, 0.0, NULL},
    {"release", K_INT, "", "", DF(release), F_POSITIVE, 0, NULL},
    {"jammed", K_BOOL, "", "", DF(jammed), 0, 0, NULL},
    {"tether_friction", K_QUANTITY, "N", "mN", DF(tether_friction), F_NONNEG, 0, NULL},
    {"lateral_friction", K_QUANTITY, "N", "mN", DF(lateral_friction), F_NONNEG, 0, NULL},
    {"friction_time", K_QUANTITY, "s", "s", DF(friction_time), F_NONNEG, 0, NULL},
    {"load_cell_rate", K_QUANTITY, "Hz", "Hz", DF(load_cell_rate), F_POSITIVE, 0, NULL},
    {"docked", K_BOOL, "", "", DF(docked), 0, 0, NULL},
    {"recorded_launch_speed", K_QUANTITY, "m/s", "m/s", DF(recorded_launch_speed), F_POSITIVE, 0,
     NULL},
    {"recorded_bend", K_QUANTITY, "m", "cm", DF(recorded_bend), F_POSITIVE, 0, NULL},
    {"recordings", K_PATH, "", "", DF(recordings), 0, 0, NULL},
};
#define KQ(key, member, unit, show, flags) {key, K_QUANTITY, unit, show, KF(member), flags, 0, NULL}
static const struct field camera_fields[] = {
    KQ("fps", fps, "Hz", "", F_POSITIVE),
    {"width", K_INT, "", "", KF(width), F_POSITIVE, 0, NULL},
    {"height", K_INT, "", "", KF(height), F_POSITIVE, 0, NULL},
    KQ("x", position[0], "m", "cm", 0),
    KQ("y", position[1], "m", "cm", 0),
    KQ("z", position[2], "m", "cm", 0),
    KQ("look_x", look_at[0], "m", "cm", 0),
    KQ("look_y", look_at[1], "m", "cm", 0),
    KQ("look_z", look_at[2], "m", "cm", 0),
    KQ("roll", roll, "rad", "deg", 0),
    KQ("focal_length", focal_length, "", "", F_POSITIVE),
    KQ("aspect", aspect, "", "", F_POSITIVE),
    KQ("cx", cx, "", "", 0),
    KQ("cy", cy, "", "", 0),
    KQ("k1", k1, "", "", 0),
    KQ("k2", k2, "", "", 0),
    KQ("k3", k3, "", "", 0),
    KQ("p1", p1, "", "", 0),
    KQ("p2", p2, "", "", 0),
    KQ("exposure", exposure, "s", "ms", F_POSITIVE),
    KQ("readout", readout, "s", "ms", F_NONNEG),
    KQ("start", start, "s", "s", 0),
    KQ("read_noise", read_noise, "", "", F_NONNEG),
    KQ("gain", gain, "", "", F_POSITIVE),
};
#undef KQ
#undef DF
#undef KF

struct collection {
    const char *key;
    const struct field *fields;
    size_t nfields;
    size_t entry_size, count_offset, array_offset, name_offset, line_offset;
    int max;
};

static const struct collection collections[] = {
    {"cameras", camera_fields, sizeof camera_fields / sizeof camera_fields[0],
     sizeof(struct felds_camera), CF(n_cameras), CF(cameras), offsetof(struct felds_camera, name),
     offsetof(struct felds_camera, line), FELDS_MAX_CAMERAS},
    {"drops", drop_fields, sizeof drop_fields / sizeof drop_fields[0], sizeof(struct felds_drop),
     CF(n_drops), CF(drops), offsetof(struct felds_drop, name), offsetof(struct felds_drop, line),
     FELDS_MAX_DROPS},
};
#define NCOLLECTIONS (sizeof collections / sizeof collections[0])
_Static_assert(sizeof drop_fields / sizeof drop_fields[0] <= FELDS_ENTRY_MAX_FIELDS, "entry");
_Static_assert(sizeof camera_fields / sizeof camera_fields[0] <= FELDS_ENTRY_MAX_FIELDS, "entry");

/* ---- access to a field's storage --------------------------------------------------------- */

static double *dbl(void *base, const struct field *f)
{
    return (double *)((char *)base + f->offset);
}

static int *integer(void *base, const struct field *f)
{
    return (int *)((char *)base + f->offset);
}

static char *text_of(void *base, const struct field *f)
{
    return (char *)base + f->offset;
}

static int is_unset(const void *base, const struct field *f)
{
    if (f->kind == K_PATH)
        return text_of((void *)base, f)[0] == '\0';
    if (f->kind == K_QUANTITY)
        return isnan(*dbl((void *)base, f));
    if (f->kind == K_BOOL)
        return *integer((void *)base, f) < 0;
    if (f->kind == K_ENUM) /* value 0 names nothing */
        return *integer((void *)base, f) == 0;
    return *integer((void *)base, f) == FELDS_UNSET_COUNT;
}

static void unset(void *base, const struct field *f)
{
    if (f->kind == K_PATH)
        text_of(base, f)[0] = '\0';
    else if (f->kind == K_QUANTITY)
        *dbl(base, f) = NAN;
    else
        *integer(base, f) = f->kind == K_BOOL ? -1 : f->kind == K_INT ? FELDS_UNSET_COUNT : 0;
}

static const struct field *find_in(const struct field *table, size_t n, const char *key)
{
    for (size_t i = 0; i < n; i++)
        if (strcmp(table[i].key, key) == 0)
            return &table[i];
    return NULL;
}

/* The experiment's keys by their hash, worked out once: a study finishes every run's
 * experiment, which looks keys up by name, and the comparisons would show. */
enum { KEY_SLOTS = 1024 };
_Static_assert(NFIELDS < KEY_SLOTS / 2, "raise KEY_SLOTS");
static short key_slots[KEY_SLOTS]; /* field index + 1, 0 for an empty slot */
static once_flag key_slots_once = ONCE_FLAG_INIT;

static size_t key_hash(const char *key)
{
    size_t h = 2166136261u; /* FNV-1a */
    for (const unsigned char *c = (const unsigned char *)key; *c; c++)
        h = (h ^ *c) * 16777619u;
    return h % KEY_SLOTS;
}

static void hash_keys(void)
{
    for (size_t i = 0; i < NFIELDS; i++) {
        size_t s = key_hash(fields[i].key);
        while (key_slots[s])
            s = (s + 1) % KEY_SLOTS;
        key_slots[s] = (short)(i + 1);
    }
}

static const struct field *find_field(const struct field *table, size_t n, const char *key)
{
    if (table != fields)
        return find_in(table, n, key);
    call_once(&key_slots_once, hash_keys);
    for (size_t s = key_hash(key); key_slots[s]; s = (s + 1) % KEY_SLOTS)
        if (strcmp(fields[key_slots[s] - 1].key, key) == 0)
            return &fields[key_slots[s] - 1];
    return NULL;
}

static int field_index(const struct field *f)
{
    return (int)(f - fields);
}

/* A path is a section when some key lies below it ("magnet.coil"). */
static int is_section(const char *path)
{
    size_t n = strlen(path);
    for (size_t i = 0; i < NFIELDS; i++)
        if (strncmp(fields[i].key, path, n) == 0 && fields[i].key[n] == '.')
            return 1;
    return 0;
}

static const struct collection *find_collection(const char *key)
{
    for (size_t i = 0; i < NCOLLECTIONS; i++)
        if (strcmp(collections[i].key, key) == 0)
            return &collections[i];
    return NULL;
}

static int *entry_count(struct felds_config *cfg, const struct collection *c)
{
    return (int *)((char *)cfg + c->count_offset);
}

static void *entry_at(struct felds_config *cfg, const struct collection *c, int i)
{
    return (char *)cfg + c->array_offset + (size_t)i * c->entry_size;
}

static char *entry_name(void *entry, const struct collection *c)
{
    return (char *)entry + c->name_offset;
}

static unsigned int *entry_lines(void *entry, const struct collection *c)
{
    return (unsigned int *)((char *)entry + c->line_offset);
}

/* ---- init, names --------------------------------------------------------------------------- */

void felds_config_init(struct felds_config *cfg)
{
    memset(cfg, 0, sizeof *cfg);
    for (size_t i = 0; i < NFIELDS; i++)
        unset(cfg, &fields[i]);
}

const char *felds_magnet_model_name(enum felds_magnet_model m)
{
    return (m > FELDS_MAGNET_UNSET && m <= FELDS_MAGNET_TABLE) ? magnet_models[m] : NULL;
}

const char *felds_core_material_name(enum felds_core_material m)
{
    return (m > FELDS_CORE_UNSET && m <= FELDS_CORE_TABLE) ? core_materials[m] : NULL;
}

const char *felds_release_name(enum felds_release r)
{
    return (r > FELDS_RELEASE_UNSET && r <= FELDS_RELEASE_THREAD) ? releases[r] : NULL;
}

const char *felds_probe_model_name(enum felds_probe_model m)
{
    return (m > FELDS_PROBE_UNSET && m <= FELDS_PROBE_DIPOLE) ? probe_models[m] : NULL;
}

/* ---- scalar assignment ------------------------------------------------------------------- */

static int parse_int(const char *text, int *out, struct felds_error *err)
{
    char *end;
    errno = 0;
    long v = strtol(text, &end, 10);
    while (*end == ' ')
        end++;
    if (end == text || *end || errno == ERANGE || v < INT_MIN || v > INT_MAX)
        return felds_error_set(err, FELDS_ERR_TYPE, "expected a whole number, got '%s'", text);
    *out = (int)v;
    return FELDS_OK;
}

static int parse_bool(const char *text, int *out, struct felds_error *err)
{
    static const char *const yes[] = {"true", "True", "TRUE", "yes", "Yes", "on", "On"};
    static const char *const no[] = {"false", "False", "FALSE", "no", "No", "off", "Off"};
    for (size_t i = 0; i < sizeof yes / sizeof yes[0]; i++) {
        if (strcmp(text, yes[i]) == 0)
            return *out = 1, FELDS_OK;
        if (strcmp(text, no[i]) == 0)
            return *out = 0, FELDS_OK;
    }
    return felds_error_set(err, FELDS_ERR_TYPE, "expected true or false, got '%s'", text);
}

static int parse_enum(const char *text, const char *const *names, int *out, struct felds_error *err)
{
    char list[128] = "";
    for (int i = 1; names[i]; i++) {
        if (strcmp(text, names[i]) == 0)
            return *out = i, FELDS_OK;
        strncat(list, i > 1 ? ", " : "", sizeof list - strlen(list) - 1);
        strncat(list, names[i], sizeof list - strlen(list) - 1);
    }
    return felds_error_set(err, FELDS_ERR_TYPE, "must be one of %s, not '%s'", list, text);
}

static int assign(void *base, const struct field *f, const char *text, struct felds_error *err)
{
    switch (f->kind) {
    case K_QUANTITY:
        return felds_quantity_parse(text, f->unit, dbl(base, f), err);
    case K_INT:
        return parse_int(text, integer(base, f), err);
    case K_BOOL:
        return parse_bool(text, integer(base, f), err);
    case K_ENUM:
        return parse_enum(text, f->names, integer(base, f), err);
    case K_PATH:
        if (strlen(text) >= FELDS_CONFIG_PATH_MAX)
            return felds_error_set(err, FELDS_ERR_RANGE, "the path is longer than %d bytes",
                                   FELDS_CONFIG_PATH_MAX - 1);
        snprintf(text_of(base, f), FELDS_CONFIG_PATH_MAX, "%s", text);
        return FELDS_OK;
    }
    return FELDS_ERR_INVALID;
}

/* ---- named entries ------------------------------------------------------------------------- */

static int valid_entry_name(const char *name)
{
    size_t n = strlen(name);
    if (n == 0 || n >= FELDS_NAME_MAX)
        return 0;
    for (const char *p = name; *p; p++)
        if (!((*p >= 'a' && *p <= 'z') || (*p >= 'A' && *p <= 'Z') || (*p >= '0' && *p <= '9') ||
              *p == '_' || *p == '-'))
            return 0;
    return 1;
}

/* Finds the entry called name in collection c, adding it when create is set. */
static void *find_entry(struct felds_config *cfg, const struct collection *c, const char *name,
                        int create, struct felds_error *err)
{
    int *n = entry_count(cfg, c);
    for (int i = 0; i < *n; i++)
        if (strcmp(entry_name(entry_at(cfg, c, i), c), name) == 0)
            return entry_at(cfg, c, i);
    if (!create)
        return NULL;
    if (!valid_entry_name(name)) {
        felds_error_set(err, FELDS_ERR_INVALID,
                        "entry name '%s' must be 1-%d letters, digits, '_' or '-'", name,
                        FELDS_NAME_MAX - 1);
        return NULL;
    }
    if (*n >= c->max) {
        felds_error_set(err, FELDS_ERR_RANGE, "at most %d entries", c->max);
        return NULL;
    }
    void *e = entry_at(cfg, c, (*n)++);
    memset(e, 0, c->entry_size);
    snprintf(entry_name(e, c), FELDS_NAME_MAX, "%s", name);
    for (size_t i = 0; i < c->nfields; i++)
        unset(e, &c->fields[i]);
    return e;
}

/* ---- YAML loading -------------------------------------------------------------------------- */

struct loader {
    struct felds_config *cfg;
    yaml_document_t *doc;
    const char *source;
    struct felds_error *err;
};

static int node_line(const yaml_node_t *node)
{
    return (int)node->start_mark.line + 1;
}

static int fail_at(struct loader *ld, const yaml_node_t *node, const char *key, int status,
                   const char *fmt, const char *arg)
{
    felds_error_set(ld->err, status, fmt, arg);
    felds_error_locate(ld->err, ld->source, node ? node_line(node) : 0, key);
    return status;
}

static const char *scalar_text(const yaml_node_t *node)
{
    return (const char *)node->data.scalar.value;
}

static int is_null_scalar(const yaml_node_t *node)
{
    if (node->data.scalar.style != YAML_PLAIN_SCALAR_STYLE)
        return 0;
    const char *s = scalar_text(node);
    return s[0] == '\0' || strcmp(s, "~") == 0 || strcmp(s, "null") == 0 ||
           strcmp(s, "Null") == 0 || strcmp(s, "NULL") == 0;
}

typedef int (*pair_fn)(struct loader *ld, const char *path, yaml_node_t *key, yaml_node_t *value,
                       void *ctx);

/* Calls fn for every pair of a mapping node, with "prefix.key" as path; refuses non-scalar
 * and duplicate keys. */
static int each_pair(struct loader *ld, yaml_node_t *map, const char *prefix, pair_fn fn, void *ctx)
{
    for (yaml_node_pair_t *p = map->data.mapping.pairs.start; p < map->data.mapping.pairs.top;
         p++) {
        yaml_node_t *k = yaml_document_get_node(ld->doc, p->key);
        yaml_node_t *v = yaml_document_get_node(ld->doc, p->value);
        if (k->type != YAML_SCALAR_NODE)
            return fail_at(ld, k, prefix, FELDS_ERR_SYNTAX, "keys must be plain names%s", "");
        /* a dotted key would stand beside the nested one and silently win over it */
        if (strchr(scalar_text(k), '.'))
            return fail_at(ld, k, scalar_text(k), FELDS_ERR_SYNTAX,
                           "a dotted key in a file; write it nested, one section a line%s", "");
        for (yaml_node_pair_t *q = map->data.mapping.pairs.start; q < p; q++) {
            yaml_node_t *k2 = yaml_document_get_node(ld->doc, q->key);
            if (k2->type == YAML_SCALAR_NODE && strcmp(scalar_text(k2), scalar_text(k)) == 0) {
                char first[16];
                snprintf(first, sizeof first, "%d", node_line(k2));
                return fail_at(ld, k, scalar_text(k), FELDS_ERR_SYNTAX,
                               "duplicate key (first on line %s)", first);
            }
        }
        char path[FELDS_ERROR_KEY_MAX];
        if (snprintf(path, sizeof path, "%s%s%s", prefix, prefix[0] ? "." : "", scalar_text(k)) >=
            (int)sizeof path)
            return fail_at(ld, k, prefix, FELDS_ERR_UNKNOWN_KEY, "key is too long%s", "");
        int st = fn(ld, path, k, v, ctx);
        if (st != FELDS_OK)
            return st;
    }
    return FELDS_OK;
}

static int load_scalar(struct loader *ld, void *base, const struct field *f, const char *path,
                       yaml_node_t *v, unsigned int *line)
{
    if (v->type != YAML_SCALAR_NODE)
        return fail_at(ld, v, path, FELDS_ERR_TYPE, "must be a single value, not a %s",
                       v->type == YAML_MAPPING_NODE ? "mapping" : "list");
    if (is_null_scalar(v))
        return fail_at(ld, v, path, FELDS_ERR_MISSING, "has no value%s", "");
    int st = assign(base, f, scalar_text(v), ld->err);
    if (st != FELDS_OK) {
        felds_error_locate(ld->err, ld->source, node_line(v), path);
        return st;
    }
    *line = (unsigned int)node_line(v);
    return FELDS_OK;
}

struct entry_ctx {
    const struct collection *c;
    void *entry;
};

static int load_entry_pair(struct loader *ld, const char *path, yaml_node_t *k, yaml_node_t *v,
                           void *ctx)
{
    struct entry_ctx *ec = ctx;
    const struct field *f = find_field(ec->c->fields, ec->c->nfields, scalar_text(k));
    if (!f)
        return fail_at(ld, k, path, FELDS_ERR_UNKNOWN_KEY, "unknown key%s", "");
    return load_scalar(ld, ec->entry, f, path, v,
                       &entry_lines(ec->entry, ec->c)[f - ec->c->fields]);
}

static int load_collection_pair(struct loader *ld, const char *path, yaml_node_t *k, yaml_node_t *v,
                                void *ctx)
{
    const struct collection *c = ctx;
    if (find_entry(ld->cfg, c, scalar_text(k), 0, NULL))
        return fail_at(ld, k, path, FELDS_ERR_SYNTAX, "duplicate entry%s", "");
    struct entry_ctx ec = {c, find_entry(ld->cfg, c, scalar_text(k), 1, ld->err)};
    if (!ec.entry) {
        felds_error_locate(ld->err, ld->source, node_line(k), path);
        return ld->err ? ld->err->status : FELDS_ERR_INVALID;
    }
    if (v->type != YAML_MAPPING_NODE)
        return fail_at(ld, v, path, FELDS_ERR_TYPE, "must be a mapping of keys%s", "");
    return each_pair(ld, v, path, load_entry_pair, &ec);
}

static int load_pair(struct loader *ld, const char *path, yaml_node_t *k, yaml_node_t *v, void *ctx)
{
    (void)ctx;
    const struct field *f = find_field(fields, NFIELDS, path);
    if (f)
        return load_scalar(ld, ld->cfg, f, path, v, &ld->cfg->line[field_index(f)]);
    const struct collection *c = find_collection(path);
    if (c || is_section(path)) {
        if (v->type == YAML_SCALAR_NODE && is_null_scalar(v))
            return FELDS_OK; /* an empty section */
        if (v->type != YAML_MAPPING_NODE)
            return fail_at(ld, v, path, FELDS_ERR_TYPE, "must be a section (a mapping)%s", "");
        return c ? each_pair(ld, v, path, load_collection_pair, (void *)c)
                 : each_pair(ld, v, path, load_pair, NULL);
    }
    return fail_at(ld, k, path, FELDS_ERR_UNKNOWN_KEY, "unknown key%s", "");
}

static int load_document(struct loader *ld)
{
    yaml_node_t *root = yaml_document_get_root_node(ld->doc);
    if (!root)
        return fail_at(ld, NULL, NULL, FELDS_ERR_MISSING, "the file is empty%s", "");
    if (root->type != YAML_MAPPING_NODE)
        return fail_at(ld, root, NULL, FELDS_ERR_SYNTAX,
                       "an experiment file is a mapping of sections%s", "");
    int st = each_pair(ld, root, "", load_pair, NULL);
    if (st != FELDS_OK)
        return st;
    const struct field *v = &fields[0];
    if (is_unset(ld->cfg, v))
        return fail_at(ld, NULL, "felds", FELDS_ERR_MISSING,
                       "required: the schema version, felds: %s", "1");
    if (ld->cfg->version != FELDS_CONFIG_VERSION) {
        felds_error_set(ld->err, FELDS_ERR_RANGE, "unsupported schema version %d (this is %d)",
                        ld->cfg->version, FELDS_CONFIG_VERSION);
        felds_error_locate(ld->err, ld->source, ld->cfg->line[0], "felds");
        return FELDS_ERR_RANGE;
    }
    return FELDS_OK;
}

int felds_config_load_string(struct felds_config *cfg, const char *yaml, unsigned long len,
                             const char *source, struct felds_error *err)
{
    felds_config_init(cfg);
    snprintf(cfg->source, sizeof cfg->source, "%s", source ? source : "");
    yaml_parser_t parser;
    yaml_document_t doc;
    if (!yaml_parser_initialize(&parser))
        return felds_error_set(err, FELDS_ERR_NOMEM, "cannot start the YAML parser");
    yaml_parser_set_input_string(&parser, (const unsigned char *)yaml, len);
    if (!yaml_parser_load(&parser, &doc)) {
        const yaml_mark_t *m = parser.problem ? &parser.problem_mark : &parser.context_mark;
        felds_error_set(err, FELDS_ERR_SYNTAX, "YAML syntax error: %s%s%s",
                        parser.problem ? parser.problem : "malformed document",
                        parser.context ? " " : "", parser.context ? parser.context : "");
        felds_error_locate(err, cfg->source, (int)m->line + 1, NULL);
        yaml_parser_delete(&parser);
        return FELDS_ERR_SYNTAX;
    }
    struct loader ld = {cfg, &doc, cfg->source, err};
    int st = load_document(&ld);
    yaml_document_delete(&doc);
    /* a second document would be ignored: refuse it */
    if (st == FELDS_OK && yaml_parser_load(&parser, &doc)) {
        yaml_node_t *second = yaml_document_get_root_node(&doc);
        if (second)
            st = fail_at(&ld, second, NULL, FELDS_ERR_SYNTAX,
                         "a second YAML document; an experiment file holds one%s", "");
        yaml_document_delete(&doc);
    }
    yaml_parser_delete(&parser);
    return st;
}

int felds_config_load_file(struct felds_config *cfg, const char *path, struct felds_error *err)
{
    felds_config_init(cfg);
    FILE *f = fopen(path, "rb");
    if (!f) {
        felds_error_set(err, FELDS_ERR_NOFILE, "cannot open: %s", strerror(errno));
        felds_error_locate(err, path, 0, NULL);
        return FELDS_ERR_NOFILE;
    }
    char *buf = NULL;
    size_t len = 0, cap = 0;
    int st = FELDS_OK;
    for (;;) {
        if (len + 4096 > cap) {
            char *nb = realloc(buf, cap = 2 * cap + 8192);
            if (!nb) {
                st = felds_error_set(err, FELDS_ERR_NOMEM, "out of memory reading the file");
                break;
            }
            buf = nb;
        }
        size_t got = fread(buf + len, 1, cap - len, f);
        len += got;
        if (got == 0) {
            if (ferror(f))
                st = felds_error_set(err, FELDS_ERR_NOFILE, "cannot read: %s", strerror(errno));
            break;
        }
    }
    fclose(f);
    if (st == FELDS_OK)
        st = felds_config_load_string(cfg, buf, len, path, err);
    else
        felds_error_locate(err, path, 0, NULL);
    free(buf);
    return st;
}

int felds_config_default(struct felds_config *cfg, struct felds_error *err)
{
    const char *text = felds_config_builtin_yaml();
    int st = felds_config_load_string(cfg, text, strlen(text), "", err);
    if (st == FELDS_OK)
        st = felds_config_finish(cfg, err);
    return st;
}

/* ---- overrides ----------------------------------------------------------------------------- */

static int set_fail(struct felds_error *err, const char *source, const char *key, int status,
                    const char *fmt, const char *arg)
{
    felds_error_set(err, status, fmt, arg);
    felds_error_locate(err, source, 0, key);
    return status;
}

/* Where key lives: the struct holding it (cfg, or a drop or camera, added when new) and its
 * field; its line slot (cfg's or the entry's) in *line. Errors are located at source. */
static int resolve(struct felds_config *cfg, const char *key, const char *source, void **base,
                   const struct field **field, unsigned int **line, struct felds_error *err)
{
    const struct field *f = find_field(fields, NFIELDS, key);
    if (f) {
        *base = cfg, *field = f, *line = &cfg->line[field_index(f)];
        return FELDS_OK;
    }
    for (size_t i = 0; i < NCOLLECTIONS; i++) {
        const struct collection *c = &collections[i];
        size_t n = strlen(c->key);
        if (strncmp(key, c->key, n) != 0 || key[n] != '.')
            continue;
        char name[FELDS_NAME_MAX + 1];
        const char *dot = strchr(key + n + 1, '.');
        if (!dot || (size_t)(dot - (key + n + 1)) > FELDS_NAME_MAX)
            return set_fail(err, source, key, FELDS_ERR_UNKNOWN_KEY, "expected %s.NAME.key",
                            c->key);
        memcpy(name, key + n + 1, (size_t)(dot - (key + n + 1)));
        name[dot - (key + n + 1)] = '\0';
        const struct field *ef = find_field(c->fields, c->nfields, dot + 1);
        if (!ef)
            return set_fail(err, source, key, FELDS_ERR_UNKNOWN_KEY, "unknown key%s", "");
        void *e = find_entry(cfg, c, name, 1, err);
        if (!e) {
            felds_error_locate(err, source, 0, key);
            return err ? err->status : FELDS_ERR_INVALID;
        }
        *base = e, *field = ef, *line = &entry_lines(e, c)[ef - c->fields];
        return FELDS_OK;
    }
    if (is_section(key) || find_collection(key))
        return set_fail(err, source, key, FELDS_ERR_TYPE, "is a section; set one of its keys%s",
                        "");
    return set_fail(err, source, key, FELDS_ERR_UNKNOWN_KEY, "unknown key%s", "");
}

/* A value set after the file (--set, a drop, a study's draw): from no line of it, given all
 * the same, and no longer derived. line is the key's slot in cfg's or an entry's lines. */
static void mark_overridden(struct felds_config *cfg, unsigned int *line)
{
    *line = 0;
    if (line >= cfg->line && line < cfg->line + FELDS_CONFIG_MAX_FIELDS) {
        cfg->derived[line - cfg->line] = 0;
        cfg->overridden[line - cfg->line] = 1;
    }
}

int felds_config_set(struct felds_config *cfg, const char *assignment, struct felds_error *err)
{
    char key[FELDS_ERROR_KEY_MAX];
    const char *eq = strchr(assignment, '=');
    if (!eq || eq == assignment || (size_t)(eq - assignment) >= sizeof key)
        return set_fail(err, "--set", "", FELDS_ERR_INVALID, "expected key.path=value, got '%s'",
                        assignment);
    memcpy(key, assignment, (size_t)(eq - assignment));
    key[eq - assignment] = '\0';
    const char *value = eq + 1;
    while (*value == ' ')
        value++;
    if (!*value)
        return set_fail(err, "--set", key, FELDS_ERR_MISSING, "has no value%s", "");
    void *base;
    const struct field *f;
    unsigned int *line;
    int st = resolve(cfg, key, "--set", &base, &f, &line, err);
    if (st == FELDS_OK && (st = assign(base, f, value, err)) != FELDS_OK)
        felds_error_locate(err, "--set", 0, key);
    if (st == FELDS_OK && line)
        mark_overridden(cfg, line);
    return st;
}

int felds_config_set_number(struct felds_config *cfg, const char *key, double value,
                            struct felds_error *err)
{
    void *base;
    const struct field *f;
    unsigned int *line;
    int st = resolve(cfg, key, "", &base, &f, &line, err);
    if (st != FELDS_OK)
        return st;
    if (f->kind == K_QUANTITY) {
        *dbl(base, f) = value;
    } else if (f->kind == K_INT || f->kind == K_BOOL) {
        if (!(value == floor(value)) || fabs(value) > INT_MAX ||
            (f->kind == K_BOOL && value != 0 && value != 1))
            return set_fail(err, "", key, FELDS_ERR_TYPE, "takes a whole number, not %s",
                            f->kind == K_BOOL ? "anything but 0 or 1" : "a fraction");
        *integer(base, f) = (int)value;
    } else {
        return set_fail(err, "", key, FELDS_ERR_TYPE, "is not a number%s", "");
    }
    if (line)
        mark_overridden(cfg, line);
    return FELDS_OK;
}

/* A top-level key's field, or an error naming the key: the getters do not reach into the
 * collections, whose entries they would have to make. */
static const struct field *number_field(const char *key, struct felds_error *err)
{
    const struct field *f = find_field(fields, NFIELDS, key);
    if (!f) {
        int entry = strncmp(key, "drops.", 6) == 0 || strncmp(key, "cameras.", 8) == 0;
        set_fail(err, "", key, FELDS_ERR_UNKNOWN_KEY, "%s",
                 entry ? "is a drop's or a camera's: only the experiment's own keys here"
                       : "unknown key");
        return NULL;
    }
    if (f->kind != K_QUANTITY && f->kind != K_INT && f->kind != K_BOOL) {
        set_fail(err, "", key, FELDS_ERR_TYPE, "is not a number%s", "");
        return NULL;
    }
    return f;
}

int felds_config_key_unit(const char *key, const char **unit, int *whole,
                          struct felds_error *err)
{
    const struct field *f = number_field(key, err);
    if (!f)
        return err ? err->status : FELDS_ERR_UNKNOWN_KEY;
    *unit = f->kind == K_QUANTITY ? f->unit : "";
    *whole = f->kind != K_QUANTITY;
    return FELDS_OK;
}

int felds_config_get_number(const struct felds_config *cfg, const char *key, double *value,
                            struct felds_error *err)
{
    const struct field *f = number_field(key, err);
    if (!f)
        return err ? err->status : FELDS_ERR_UNKNOWN_KEY;
    void *base = (void *)cfg; /* read only */
    *value = f->kind == K_QUANTITY ? *dbl(base, f) : (double)*integer(base, f);
    return FELDS_OK;
}

/* ---- defaults, derived values and checks ---------------------------------------------------- */

struct checker {
    struct felds_config *cfg;
    struct felds_error *err;
};

/* Reports a problem with key, at the line it came from; a value without a line came from
 * --set (the defaults are valid). */
static int bad(struct checker *ck, const char *key, int status, const char *fmt, double a)
{
    const struct field *f = find_field(fields, NFIELDS, key);
    int line = f ? ck->cfg->line[field_index(f)] : 0;
    felds_error_set(ck->err, status, fmt, a);
    felds_error_locate(ck->err, line ? ck->cfg->source : "--set", line, key);
    return status;
}

/* key checked against `other` ("must be > OTHER (a)"): when the file gave key and an override
 * gave other, the override broke it, and the error is the override's, naming the file's key
 * and line. */
static int bad_against(struct checker *ck, const char *key, const char *other, const char *fmt,
                       double a)
{
    int st = bad(ck, key, FELDS_ERR_RANGE, fmt, a);
    const struct field *f = find_field(fields, NFIELDS, other);
    struct felds_error *e = ck->err;
    if (f && e && e->line > 0 && ck->cfg->overridden[field_index(f)]) {
        char message[FELDS_ERROR_MESSAGE_MAX], where[144];
        if (e->source[0])
            snprintf(where, sizeof where, "%.120s:%d", e->source, e->line);
        else
            snprintf(where, sizeof where, "the built-in experiment's line %d", e->line);
        snprintf(message, sizeof message, "makes %.60s (%.140s) fail: %.150s", key, where,
                 e->message);
        memcpy(e->message, message, sizeof message);
        felds_error_locate(e, "--set", 0, other);
    }
    return st;
}

static int require(struct checker *ck, const char *key, const char *why)
{
    const struct field *f = find_field(fields, NFIELDS, key);
    if (!is_unset(ck->cfg, f))
        return FELDS_OK;
    felds_error_set(ck->err, FELDS_ERR_MISSING, "required%s%s", why[0] ? " " : "", why);
    felds_error_locate(ck->err, ck->cfg->source[0] ? ck->cfg->source : NULL, 0, key);
    return FELDS_ERR_MISSING;
}

/* What felds' solvers take, by unit: beyond it a value is a slip of the keyboard (a 1e308 m
 * radius, a 1e-300 g mass, 1e300 m/s) that would overflow, underflow or stall a solver far
 * from the key; it is refused here, with the key. min applies to values other than 0. */
static const struct {
    const char *unit;
    double max, min;
} plausible[] = {{"m", 1e4, 1e-9},       {"kg", 1e6, 1e-9},      {"m/s", 1e4, 0},
                 {"m/s^2", 1e4, 0},      {"s", 1e10, 1e-12},      {"A", 1e6, 0},
                 {"V", 1e6, 0},          {"N", 1e6, 0},          {"N/m", 1e12, 0},
                 {"N s/m", 1e9, 0},      {"Hz", 1e10, 0},        {"kg/m^3", 1e5, 1e-6},
                 {"rad", 1e3, 0},        {"T", 100, 0},          {"Ohm m", 1e3, 1e-12},
                 {"A m^2", 1e6, 0}};

enum { PLAUSIBLE = sizeof plausible / sizeof plausible[0] };

static size_t plausible_row_by_name(const char *unit)
{
    size_t row = 0;
    while (row < PLAUSIBLE && strcmp(unit, plausible[row].unit) != 0)
        row++;
    return row;
}

/* Every field's unit's plausible[] row, by the unit's address, worked out once: a study checks
 * every key of every run's experiment, and comparing the names would show. */
enum { UNIT_SLOTS = 256 };
static struct {
    const char *unit;
    size_t row;
} unit_rows[UNIT_SLOTS];
static once_flag unit_rows_once = ONCE_FLAG_INIT;
static size_t units_known;

static size_t unit_slot(const char *unit)
{
    return (size_t)((uintptr_t)unit >> 3) % UNIT_SLOTS;
}

static void remember_units(const struct field *f, size_t n)
{
    for (size_t i = 0; i < n && units_known < UNIT_SLOTS / 2; i++) {
        if (f[i].kind != K_QUANTITY)
            continue;
        size_t s = unit_slot(f[i].unit);
        while (unit_rows[s].unit && unit_rows[s].unit != f[i].unit)
            s = (s + 1) % UNIT_SLOTS;
        if (!unit_rows[s].unit) {
            unit_rows[s].unit = f[i].unit, unit_rows[s].row = plausible_row_by_name(f[i].unit);
            units_known++;
        }
    }
}

static void know_units(void)
{
    remember_units(fields, NFIELDS);
    for (size_t c = 0; c < NCOLLECTIONS; c++)
        remember_units(collections[c].fields, collections[c].nfields);
}

/* The plausible[] row of a unit (PLAUSIBLE for none). */
static size_t plausible_row(const char *unit)
{
    call_once(&unit_rows_once, know_units);
    for (size_t s = unit_slot(unit); unit_rows[s].unit; s = (s + 1) % UNIT_SLOTS)
        if (unit_rows[s].unit == unit)
            return unit_rows[s].row;
    return plausible_row_by_name(unit);
}

static const char *implausible(const struct field *f, double v, char *msg, size_t n)
{
    size_t i = plausible_row(f->unit);
    if (i == PLAUSIBLE)
        return NULL;
    if (fabs(v) > plausible[i].max)
        snprintf(msg, n, "%g %s is beyond what felds takes (at most %g %s)", v, f->unit,
                 plausible[i].max, f->unit);
    else if (v != 0 && fabs(v) < plausible[i].min)
        snprintf(msg, n, "%g %s is below what felds takes (at least %g %s, or 0)", v, f->unit,
                 plausible[i].min, f->unit);
    else
        return NULL;
    return msg;
}

/* The bounds of keys whose unit says nothing of their range (dimensionless, or a rate or a
 * tolerance that would make the work endless): "cameras.k1" for an entry's field. */
static const struct bound {
    const char *key;
    double lo, hi;
    const char *why;
} bounds[] = {
    {"magnet.flight_table.rtol", 1e-10, 0.5, "a table's tolerance below 1e-10 never ends"},
    {"magnet.flight_table.atol", 1e-12, 1, "a table's tolerance below 1e-12 N never ends"},
    {"magnet.force_scale", 1e-6, 100, "a scale of the computed force"},
    {"magnet.table.scale", 1e-6, 100, "a scale of the table's force"},
    {"probe.drag_coefficient", 0, 10, "a sphere's is about 0.5"},
    {"load_cells.sample_rate", 1, 1e5, "load cells ring below 100 Hz; 1e7 Hz took 8 GB"},
    {"cameras.fps", 1e-3, 1e6, "the fastest cameras film about 1e6 frames a second"},
    {"cameras.width", 1, 16384, "pixels"},
    {"cameras.height", 1, 16384, "pixels"},
    {"cameras.aspect", 0.1, 10, "a pixel's height over its width"},
    {"cameras.k1", -1, 1, "a lens's radial distortion"},
    {"cameras.k2", -100, 100, "a lens's radial distortion"},
    {"cameras.k3", -100, 100, "a lens's radial distortion"},
    {"cameras.p1", -1, 1, "a lens's tangential distortion"},
    {"cameras.p2", -1, 1, "a lens's tangential distortion"},
    {"cameras.gain", 1e-3, 1e3, "grey levels per electron"},
    {"cameras.read_noise", 0, 1e3, "grey levels"},
};
enum { NBOUNDS = sizeof bounds / sizeof bounds[0] };

/* Each field's bound (its index in bounds[], or -1), worked out once: a study checks every
 * run's experiment. */
static signed char plain_bound[NFIELDS], entry_bound[NCOLLECTIONS][FELDS_ENTRY_MAX_FIELDS];
static once_flag bounds_once = ONCE_FLAG_INIT;

static void find_bounds(void)
{
    memset(plain_bound, -1, sizeof plain_bound);
    memset(entry_bound, -1, sizeof entry_bound);
    for (int b = 0; b < NBOUNDS; b++) {
        for (size_t i = 0; i < NFIELDS; i++)
            if (strcmp(fields[i].key, bounds[b].key) == 0)
                plain_bound[i] = (signed char)b;
        for (size_t c = 0; c < NCOLLECTIONS; c++) {
            size_t n = strlen(collections[c].key);
            if (strncmp(bounds[b].key, collections[c].key, n) || bounds[b].key[n] != '.')
                continue;
            for (size_t i = 0; i < collections[c].nfields; i++)
                if (strcmp(collections[c].fields[i].key, bounds[b].key + n + 1) == 0)
                    entry_bound[c][i] = (signed char)b;
        }
    }
}

/* A value against its flags and its bound (bounds[bound], -1 for none); an entry's field (of
 * collection col_key, entry entry_name) is named in full only when it fails: the check runs
 * for every flight of a study. */
static int check_flags(void *base, const struct field *f, int bound, const char *col_key,
                       const char *entry_name, unsigned int line, struct checker *ck)
{
    if (is_unset(base, f) || f->kind == K_PATH)
        return FELDS_OK;
    double v = f->kind == K_QUANTITY ? *dbl(base, f) : (double)*integer(base, f);
    const char *msg = NULL;
    char text[200];
    if ((f->flags & F_POSITIVE) && !(v > 0))
        msg = "must be > 0";
    else if ((f->flags & F_NONNEG) && !(v >= 0))
        msg = "must be >= 0";
    else if (bound >= 0 && !(v >= bounds[bound].lo && v <= bounds[bound].hi)) {
        snprintf(text, sizeof text, "must be between %g and %g (%s; got %g)", bounds[bound].lo,
                 bounds[bound].hi, bounds[bound].why, v);
        msg = text;
    } else if (f->kind == K_QUANTITY)
        msg = implausible(f, v, text, sizeof text);
    if (!msg)
        return FELDS_OK;
    char key[FELDS_ERROR_KEY_MAX];
    if (col_key)
        snprintf(key, sizeof key, "%s.%s.%s", col_key, entry_name, f->key);
    else
        snprintf(key, sizeof key, "%s", f->key);
    felds_error_set(ck->err, FELDS_ERR_RANGE, "%s", msg);
    felds_error_locate(ck->err, line ? ck->cfg->source : "--set", line, key);
    return FELDS_ERR_RANGE;
}

static void fill_defaults(void *base, const struct field *table, size_t n)
{
    for (size_t i = 0; i < n; i++)
        if ((table[i].flags & F_DEFAULT) && is_unset(base, &table[i]))
            *dbl(base, &table[i]) = table[i].def;
}

static int check_exposures(struct checker *ck);

static int check_ranges(struct checker *ck)
{
    call_once(&bounds_once, find_bounds);
    for (size_t i = 0; i < NFIELDS; i++) {
        int st = check_flags(ck->cfg, &fields[i], plain_bound[i], NULL, NULL, ck->cfg->line[i], ck);
        if (st != FELDS_OK)
            return st;
    }
    for (size_t c = 0; c < NCOLLECTIONS; c++) {
        const struct collection *col = &collections[c];
        for (int e = 0; e < *entry_count(ck->cfg, col); e++) {
            void *entry = entry_at(ck->cfg, col, e);
            for (size_t i = 0; i < col->nfields; i++) {
                int st = check_flags(entry, &col->fields[i], entry_bound[c][i], col->key,
                                     entry_name(entry, col), entry_lines(entry, col)[i], ck);
                if (st != FELDS_OK)
                    return st;
            }
        }
    }
    return check_exposures(ck);
}

/* A camera's shutter is open at most for a frame's period, and a rolling shutter reads its
 * rows within one. */
static int check_exposures(struct checker *ck)
{
    static const char *const keys[2] = {"exposure", "readout"};
    for (int e = 0; e < ck->cfg->n_cameras; e++) {
        const struct felds_camera *cam = &ck->cfg->cameras[e];
        const double value[2] = {cam->exposure, cam->readout};
        for (int k = 0; k < 2; k++) {
            if (isnan(value[k]) || isnan(cam->fps) || value[k] * cam->fps <= 1.0)
                continue;
            const struct field *f =
                find_in(camera_fields, sizeof camera_fields / sizeof camera_fields[0], keys[k]);
            char key[FELDS_ERROR_KEY_MAX];
            snprintf(key, sizeof key, "cameras.%s.%s", cam->name, keys[k]);
            unsigned int line = cam->line[f - camera_fields];
            felds_error_set(ck->err, FELDS_ERR_RANGE,
                            "must not be longer than a frame (1/fps = %g s; got %g s)",
                            1.0 / cam->fps, value[k]);
            felds_error_locate(ck->err, line ? ck->cfg->source : "--set", line, key);
            return FELDS_ERR_RANGE;
        }
    }
    return FELDS_OK;
}

/* Sets the derived value of key to v, marked as derived. */
static void derive(struct felds_config *cfg, const char *key, double v)
{
    const struct field *f = find_field(fields, NFIELDS, key);
    *dbl(cfg, f) = v;
    cfg->derived[field_index(f)] = 1;
}

/* Unsets what an earlier finish derived, so that it follows the values as they are now. */
static void forget_derived(struct felds_config *cfg)
{
    for (size_t i = 0; i < NFIELDS; i++)
        if (cfg->derived[i]) {
            unset(cfg, &fields[i]);
            cfg->derived[i] = 0;
        }
}

/* The pot core: its size (enclosing the coil), the material, and the defaults: pole on,
 * grey cast iron (the FELDs magnet's, thesis §6.1). */
static int check_core(struct checker *ck)
{
    struct felds_core *c = &ck->cfg->magnet.core;
    const struct felds_coil_geometry *g = &ck->cfg->magnet.coil;
    int st;
    if ((st = require(ck, "magnet.core.radius", "for magnet.model: pot-core")) ||
        (st = require(ck, "magnet.core.height", "for magnet.model: pot-core")))
        return st;
    if (!(c->radius > g->r_outer))
        return bad_against(ck, "magnet.core.radius", "magnet.coil.r_outer",
                           "must be > magnet.coil.r_outer (%g m)", g->r_outer);
    if (!(c->height > g->length))
        return bad_against(ck, "magnet.core.height", "magnet.coil.length",
                           "must be > magnet.coil.length (%g m)", g->length);
    if (c->pole < 0)
        c->pole = 1;
    if (c->material == FELDS_CORE_UNSET)
        c->material = c->bh_table[0]   ? FELDS_CORE_TABLE
                      : isnan(c->mu_r) ? FELDS_CORE_GREY_CAST_IRON
                                       : FELDS_CORE_LINEAR;
    if (c->bh_table[0] && c->material != FELDS_CORE_TABLE)
        return bad(ck, "magnet.core.bh_table", FELDS_ERR_INVALID,
                   "goes with magnet.core.material: table", 0);
    if ((c->material == FELDS_CORE_LINEAR &&
         (st = require(ck, "magnet.core.mu_r", "for magnet.core.material: linear"))) ||
        (c->material == FELDS_CORE_TABLE &&
         (st = require(ck, "magnet.core.bh_table", "for magnet.core.material: table"))))
        return st;
    if (isnan(c->density)) /* the material's: it follows an override of the material */
        derive(ck->cfg, "magnet.core.density",
               c->material == FELDS_CORE_GREY_CAST_IRON ? 7200 : 7874);
    return FELDS_OK;
}

static int check_coil(struct checker *ck)
{
    const struct felds_coil_geometry *g = &ck->cfg->magnet.coil;
    const struct felds_supply *s = &ck->cfg->magnet.supply;
    int st;
    if ((st = require(ck, "magnet.coil.r_inner", "")) ||
        (st = require(ck, "magnet.coil.r_outer", "")) ||
        (st = require(ck, "magnet.coil.turns", "")))
        return st;
    if (!(g->r_outer > g->r_inner))
        return bad_against(ck, "magnet.coil.r_outer", "magnet.coil.r_inner",
                           "must be > magnet.coil.r_inner (%g m)", g->r_inner);
    if (isnan(g->length) &&
        (st = require(ck, "magnet.coil.wire_diameter", "(or magnet.coil.length)")))
        return st;
    if (isnan(s->current) &&
        (st = require(ck, "magnet.supply.voltage", "(or magnet.supply.current)")))
        return st;
    if (isnan(s->current) &&
        (st = require(ck, "magnet.coil.wire_diameter", "to find the current from the voltage")))
        return st;
    if (!isnan(g->wire_diameter) && g->wire_diameter > g->r_outer - g->r_inner)
        return bad(ck, "magnet.coil.wire_diameter", FELDS_ERR_RANGE,
                   "must fit the winding's radial build (%g m)", g->r_outer - g->r_inner);
    const double hexagonal = 0.906899682117109; /* pi / (2 sqrt 3), the densest packing */
    if (g->fill > hexagonal)
        return bad(ck, "magnet.coil.fill", FELDS_ERR_RANGE,
                   "must be <= %.4f (hexagonal packing of round wire)", hexagonal);
    if (isnan(g->length)) {
        double copper = g->turns * 0.25 * FELDS_PI * g->wire_diameter * g->wire_diameter;
        derive(ck->cfg, "magnet.coil.length",
               copper / (g->fill * (g->r_outer - g->r_inner)));
    }
    return FELDS_OK;
}

static int check_probe(struct checker *ck)
{
    const struct felds_probe *p = &ck->cfg->probe;
    int st;
    if ((st = require(ck, "probe.model", "")) || (st = require(ck, "probe.radius", "")) ||
        (st = require(ck, "probe.mass", "")))
        return st;
    if (p->shell >= p->radius)
        return bad_against(ck, "probe.shell", "probe.radius",
                           "must be < probe.radius (%g m); 0 means a solid sphere", p->radius);
    if (!(p->mu_r >= 1.0 && p->mu_r <= FELDS_MU_R_MAX))
        return bad(ck, "probe.mu_r", FELDS_ERR_RANGE,
                   "must be between 1 and 1e7 (the most permeable alloys reach ~1e6; got %g)",
                   p->mu_r);
    if (p->model == FELDS_PROBE_DIPOLE)
        return require(ck, "probe.moment", "for a dipole probe");
    return FELDS_OK;
}

static int check_angles(struct checker *ck)
{
    const double right = 0.5 * FELDS_PI;
    if (!(fabs(ck->cfg->gun.misalignment) < right))
        return bad(ck, "gun.misalignment", FELDS_ERR_RANGE, "must be within +-%g deg", 90.0);
    for (int i = 0; i < ck->cfg->n_drops; i++) {
        const struct felds_drop *d = &ck->cfg->drops[i];
        if (!(fabs(d->misalignment) < right)) {
            char key[FELDS_ERROR_KEY_MAX];
            snprintf(key, sizeof key, "drops.%s.misalignment", d->name);
            felds_error_set(ck->err, FELDS_ERR_RANGE, "must be within +-90 deg");
            felds_error_locate(ck->err, ck->cfg->source, d->line[2], key);
            return FELDS_ERR_RANGE;
        }
    }
    return FELDS_OK;
}

/* The release (spring unless given), each drop's release type (1 or 2), and a jam's onset for
 * the release in use. */
static int check_release(struct checker *ck)
{
    struct felds_config *cfg = ck->cfg;
    if (cfg->gun.release == FELDS_RELEASE_UNSET)
        cfg->gun.release = FELDS_RELEASE_SPRING;
    for (int i = 0; i < cfg->n_drops; i++) {
        const struct felds_drop *d = &cfg->drops[i];
        if (d->release != FELDS_UNSET_COUNT && d->release != 1 && d->release != 2) {
            char key[FELDS_ERROR_KEY_MAX];
            snprintf(key, sizeof key, "drops.%s.release", d->name);
            felds_error_set(ck->err, FELDS_ERR_RANGE,
                            "must be 1 (torsion spring) or 2 (textile thread)");
            felds_error_locate(ck->err, cfg->source, d->line[3], key);
            return FELDS_ERR_RANGE;
        }
    }
    if (cfg->tether.jam.active != 1)
        return FELDS_OK;
    return cfg->gun.release == FELDS_RELEASE_THREAD
               ? require(ck, "tether.jam.thread.time", "for a jam with gun.release: thread")
               : require(ck, "tether.jam.spring.time", "for a jam with gun.release: spring");
}

/* ---- keys given but not used --------------------------------------------------------------- */

/* Given by the user: in their file (not the built-in one) or by an override. */
static int given(const struct felds_config *cfg, int i)
{
    return (cfg->line[i] > 0 && cfg->source[0]) || cfg->overridden[i];
}

static void warn_unused(struct felds_config *cfg, const char *key, const char *why)
{
    int i = field_index(find_field(fields, NFIELDS, key));
    if (!given(cfg, i) || cfg->n_warnings >= FELDS_CONFIG_MAX_WARNINGS)
        return;
    unsigned int line = cfg->line[i];
    char *w = cfg->warnings[cfg->n_warnings++];
    if (line)
        snprintf(w, FELDS_ERROR_MESSAGE_MAX, "%s:%u: %s: not used: %s", cfg->source, line, key,
                 why);
    else
        snprintf(w, FELDS_ERROR_MESSAGE_MAX, "--set: %s: not used: %s", key, why);
}

/* The keys a finished experiment was given but does not use: a slip a user would want to
 * hear of (the value they meant to change changes nothing). */
static void notice_unused(struct felds_config *cfg)
{
    cfg->n_warnings = 0;
    static const char *const coil_keys[] = {
        "magnet.coil.r_inner",   "magnet.coil.r_outer",       "magnet.coil.length",
        "magnet.coil.turns",     "magnet.coil.wire_diameter", "magnet.supply.voltage",
        "magnet.supply.current", "magnet.core.radius",        "magnet.core.height"};
    if (cfg->magnet.model == FELDS_MAGNET_TABLE)
        for (size_t k = 0; k < sizeof coil_keys / sizeof coil_keys[0]; k++)
            warn_unused(cfg, coil_keys[k], "magnet.model: table takes its forces from the table");
    if (cfg->magnet.model == FELDS_MAGNET_POT_CORE && cfg->magnet.core.material != FELDS_CORE_LINEAR)
        warn_unused(cfg, "magnet.core.mu_r",
                    "only magnet.core.material: linear takes it (the others have their curves)");
    if (cfg->probe.model == FELDS_PROBE_SPHERE)
        warn_unused(cfg, "probe.moment", "an iron sphere has no moment of its own (probe.model: "
                                         "dipole)");
    if (cfg->probe.model == FELDS_PROBE_DIPOLE) {
        warn_unused(cfg, "probe.shell", "a dipole probe has no iron shell");
        warn_unused(cfg, "probe.mu_r", "a dipole probe has no iron");
    }
}

int felds_config_finish(struct felds_config *cfg, struct felds_error *err)
{
    struct checker ck = {cfg, err};
    forget_derived(cfg);
    fill_defaults(cfg, fields, NFIELDS);
    for (size_t c = 0; c < NCOLLECTIONS; c++)
        for (int e = 0; e < *entry_count(cfg, &collections[c]); e++)
            fill_defaults(entry_at(cfg, &collections[c], e), collections[c].fields,
                          collections[c].nfields);
    int st;
    if ((st = check_ranges(&ck)) || (st = require(&ck, "environment.duration", "")) ||
        (st = require(&ck, "magnet.model", "")))
        return st;
    if (cfg->magnet.model != FELDS_MAGNET_TABLE && (st = check_coil(&ck)))
        return st;
    if (cfg->magnet.model == FELDS_MAGNET_POT_CORE && (st = check_core(&ck)))
        return st;
    if (cfg->magnet.model == FELDS_MAGNET_TABLE &&
        ((st = require(&ck, "magnet.table.file", "for magnet.model: table")) ||
         (st = require(&ck, "magnet.face_radius", "for magnet.model: table"))))
        return st;
    if ((st = check_probe(&ck)) || (st = require(&ck, "gun.distance", "")) ||
        (st = require(&ck, "tether.length", "")) || (st = check_angles(&ck)) ||
        (st = check_release(&ck)))
        return st;
    struct felds_sec_cells *cells = &cfg->sec.load_cells;
    if (isnan(cells->stiffness) && cells->capacity > 0 && cells->deflection > 0)
        derive(cfg, "sec.load_cells.stiffness", cells->capacity * FELDS_G0 / cells->deflection);
    if (cfg->load_cells.adc_bits > 32)
        return bad(&ck, "load_cells.adc_bits", FELDS_ERR_RANGE, "must be <= %g", 32);
    notice_unused(cfg);
    return FELDS_OK;
}

int felds_config_apply_drop_sets(struct felds_config *cfg, const char *name,
                                 const char *const *sets, int nsets, struct felds_error *err)
{
    int st = FELDS_OK;
    for (int pass = 0; pass < 2 && st == FELDS_OK; pass++) {
        if (pass == 1 && name)
            st = felds_config_apply_drop(cfg, name, err);
        for (int i = 0; st == FELDS_OK && i < nsets; i++)
            if ((strncmp(sets[i], "drops.", 6) == 0) == (pass == 0))
                st = felds_config_set(cfg, sets[i], err);
    }
    return st;
}

int felds_config_apply_drop(struct felds_config *cfg, const char *name, struct felds_error *err)
{
    const struct felds_drop *d = felds_config_find_drop(cfg, name);
    if (!d) {
        felds_error_set(err, FELDS_ERR_INVALID, "no drop '%s' in the experiment", name);
        felds_error_locate(err, cfg->source, 0, "drops");
        return FELDS_ERR_INVALID;
    }
    if (!isnan(d->compression))
        cfg->gun.compression = d->compression, cfg->gun.speed = NAN;
    if (!isnan(d->distance))
        cfg->gun.distance = d->distance;
    if (!isnan(d->misalignment))
        cfg->gun.misalignment = d->misalignment;
    if (d->release != FELDS_UNSET_COUNT)
        cfg->gun.release = d->release == 2 ? FELDS_RELEASE_THREAD : FELDS_RELEASE_SPRING;
    if (d->jammed >= 0)
        cfg->tether.jam.active = d->jammed;
    if (!isnan(d->tether_friction))
        cfg->tether.friction = d->tether_friction;
    if (!isnan(d->lateral_friction))
        cfg->tether.lateral_friction = d->lateral_friction;
    if (!isnan(d->friction_time))
        cfg->tether.friction_time = d->friction_time;
    return FELDS_OK;
}

const struct felds_drop *felds_config_find_drop(const struct felds_config *cfg, const char *name)
{
    for (int i = 0; i < cfg->n_drops; i++)
        if (strcmp(cfg->drops[i].name, name) == 0)
            return &cfg->drops[i];
    return NULL;
}

/* ---- YAML output --------------------------------------------------------------------------- */

/* v in the key's unit for people, in the fewest digits that read back as v bit for bit; where
 * no decimal in that unit does, in the SI unit, whose 17 digits always do. */
static void write_quantity(FILE *out, double v, const struct field *f)
{
    struct felds_unit u;
    char text[64];
    const char *units[2] = {f->show, f->unit};
    for (int k = 0; k < 2; k++) {
        if (units[k][0] && felds_unit_parse(units[k], &u, NULL) != FELDS_OK)
            continue;
        double scale = units[k][0] ? u.scale : 1.0;
        for (int digits = 15; digits <= 17; digits++) {
            double back;
            snprintf(text, sizeof text, "%.*g%s%s", digits, v / scale, units[k][0] ? " " : "",
                     units[k]);
            if (felds_quantity_parse(text, f->unit, &back, NULL) == FELDS_OK && back == v) {
                fputs(text, out);
                return;
            }
        }
    }
    fprintf(out, "%.17g", v);
}

static void write_value(FILE *out, const void *base, const struct field *f)
{
    switch (f->kind) {
    case K_QUANTITY:
        write_quantity(out, *dbl((void *)base, f), f);
        break;
    case K_INT:
        fprintf(out, "%d", *integer((void *)base, f));
        break;
    case K_BOOL:
        fprintf(out, "%s", *integer((void *)base, f) ? "true" : "false");
        break;
    case K_ENUM:
        fprintf(out, "%s", f->names[*integer((void *)base, f)]);
        break;
    case K_PATH: /* double-quoted, the YAML way */
        fputc('"', out);
        for (const char *c = text_of((void *)base, f); *c; c++)
            fprintf(out, *c == '"' || *c == '\\' ? "\\%c" : "%c", *c);
        fputc('"', out);
        break;
    }
}

/* Opens the sections of key that differ from the previous key's, at the right depth. */
static void write_headers(FILE *out, const char *prev, const char *key)
{
    int depth = 0;
    const char *a = prev, *b = key;
    for (;;) {
        const char *da = strchr(a, '.'), *db = strchr(b, '.');
        if (!db)
            return;
        size_t nb = (size_t)(db - b);
        int same = da && (size_t)(da - a) == nb && strncmp(a, b, nb) == 0;
        if (!same) {
            if (depth == 0)
                fputc('\n', out);
            fprintf(out, "%*s%.*s:\n", 2 * depth, "", (int)nb, b);
            a = "";
        } else {
            a = da + 1;
        }
        b = db + 1;
        depth++;
    }
}

static void write_collection(FILE *out, const struct felds_config *cfg, const struct collection *c)
{
    int n = *(const int *)((const char *)cfg + c->count_offset);
    if (n == 0)
        return;
    fprintf(out, "\n%s:\n", c->key);
    for (int e = 0; e < n; e++) {
        const void *entry = (const char *)cfg + c->array_offset + (size_t)e * c->entry_size;
        fprintf(out, "  %s: {", (const char *)entry + c->name_offset);
        const char *sep = "";
        for (size_t i = 0; i < c->nfields; i++) {
            if (is_unset(entry, &c->fields[i]))
                continue;
            fprintf(out, "%s%s: ", sep, c->fields[i].key);
            write_value(out, entry, &c->fields[i]);
            sep = ", ";
        }
        fputs("}\n", out);
    }
}

/* The comment on line `line` of text (the part after its '#', and the comment-only lines
 * right below that continue it at the same column), or "" when it has none. */
static void source_comment(const char *text, unsigned int line, char *out, size_t n)
{
    out[0] = '\0';
    const char *p = text;
    for (unsigned int l = 1; p && l < line; l++)
        p = (p = strchr(p, '\n')) ? p + 1 : NULL;
    if (!p)
        return;
    const char *end = strchr(p, '\n');
    const char *hash = memchr(p, '#', end ? (size_t)(end - p) : strlen(p));
    if (!hash)
        return;
    size_t column = (size_t)(hash - p), used = 0;
    for (;;) {
        const char *stop = end ? end : hash + strlen(hash);
        const char *c = hash + 1;
        while (c < stop && *c == ' ')
            c++;
        used += (size_t)snprintf(out + used, used < n ? n - used : 0, "%s%.*s", used ? " " : "",
                                 (int)(stop - c), c);
        if (!end || used >= n)
            return;
        p = end + 1, end = strchr(p, '\n'); /* a continuation: blanks up to '#' at the column */
        size_t blanks = strspn(p, " ");
        if (blanks != column || p[blanks] != '#')
            return;
        hash = p + blanks;
    }
}

/* Where a value came from, for felds config show --sources. */
static void write_source(FILE *out, const struct felds_config *cfg, size_t i,
                         const char *source_text)
{
    const struct field *f = &fields[i];
    unsigned int line = cfg->line[i];
    char comment[512] = "";
    if (line && source_text)
        source_comment(source_text, line, comment, sizeof comment);
    if (line)
        fprintf(out, "  # line %u%s%s", line, comment[0] ? ": " : "", comment);
    else if (cfg->derived[i])
        fputs("  # derived", out);
    else if ((f->flags & F_DEFAULT) && f->kind == K_QUANTITY && *dbl((void *)cfg, f) == f->def)
        fputs("  # default", out);
    else
        fputs("  # a default, a drop or --set", out);
}

int felds_config_to_yaml(const struct felds_config *cfg, char **out_text, struct felds_error *err)
{
    return felds_config_to_yaml_sources(cfg, NULL, out_text, err);
}

int felds_config_to_yaml_sources(const struct felds_config *cfg, const char *source_text,
                                 char **out_text, struct felds_error *err)
{
    size_t len;
    *out_text = NULL;
    FILE *out = open_memstream(out_text, &len);
    if (!out)
        return felds_error_set(err, FELDS_ERR_NOMEM, "cannot allocate the YAML text");
    fputs("# felds experiment\n", out);
    const char *prev = "";
    for (size_t i = 0; i < NFIELDS; i++) {
        const struct field *f = &fields[i];
        if (is_unset(cfg, f))
            continue;
        write_headers(out, prev, f->key);
        const char *leaf = strrchr(f->key, '.');
        int depth = 0;
        for (const char *p = f->key; *p; p++)
            depth += *p == '.';
        /* a derived value is a comment, so that the file read back and edited derives it
         * again from what it was derived from */
        fprintf(out, "%*s%s%s: ", 2 * depth, "", cfg->derived[i] ? "# " : "",
                leaf ? leaf + 1 : f->key);
        write_value(out, cfg, f);
        if (source_text)
            write_source(out, cfg, i, source_text);
        else if (cfg->derived[i])
            fputs("  (derived)", out);
        fputc('\n', out);
        prev = f->key;
    }
    for (size_t c = 0; c < NCOLLECTIONS; c++)
        write_collection(out, cfg, &collections[c]);
    if (fclose(out) != 0 || !*out_text) {
        free(*out_text);
        *out_text = NULL;
        return felds_error_set(err, FELDS_ERR_NOMEM, "cannot write the YAML text");
    }
    return FELDS_OK;
}

void felds_config_yaml_free(char *yaml)
{
    free(yaml);
}

int felds_config_check_files(const struct felds_config *cfg, struct felds_error *err)
{
    for (size_t i = 0; i < NFIELDS; i++) {
        const struct field *f = &fields[i];
        if (f->kind != K_PATH || is_unset(cfg, f))
            continue;
        char path[FELDS_CONFIG_PATH_MAX * 2 + 2];
        FILE *fp = NULL;
        if (felds_config_path(cfg, text_of((void *)cfg, f), path, sizeof path) == FELDS_OK)
            fp = fopen(path, "r");
        if (fp) {
            fclose(fp);
            continue;
        }
        unsigned int line = cfg->line[i];
        felds_error_set(err, FELDS_ERR_NOFILE, "%s: cannot be read: %s", path, strerror(errno));
        felds_error_locate(err, line ? cfg->source : "--set", line, f->key);
        return FELDS_ERR_NOFILE;
    }
    return FELDS_OK;
}

int felds_config_path(const struct felds_config *cfg, const char *path, char *out, unsigned long n)
{
    const char *slash = strrchr(cfg->source, '/');
    int w = path[0] == '/' || !slash
                ? snprintf(out, n, "%s", path)
                : snprintf(out, n, "%.*s/%s", (int)(slash - cfg->source), cfg->source, path);
    return w >= 0 && (size_t)w < n ? FELDS_OK : FELDS_ERR_INVALID;
}
