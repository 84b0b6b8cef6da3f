/* felds — the probe's flight. */
#include "felds/flight.h"
#include "felds/cache.h"
#include "felds/felds.h"
#include "felds/constants.h"
#include "felds/launcher.h"
#include "felds/magnet.h"
#include "felds/ode.h"
#include "felds/output.h"
#include "felds/surrogate.h"

#include <limits.h>
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>
#include <threads.h>

#include "internal.h"

static const char *const outcome_names[] = {"docked", "escaped", "miss",
                                            "stall",  "taut",    "timeout"};

const char *felds_outcome_name(enum felds_outcome o)
{
    return (int)o >= 0 && o <= FELDS_TIMEOUT ? outcome_names[o] : "unknown";
}

/* The launch speed: gun.speed, else the spring's for gun.compression. */
static int launch_speed(const struct felds_config *cfg, double *speed, struct felds_error *err)
{
    if (!isnan(cfg->gun.speed)) {
        *speed = cfg->gun.speed;
        return FELDS_OK;
    }
    if (isnan(cfg->gun.compression) || isnan(cfg->gun.spring.stiffness)) {
        felds_error_set(err, FELDS_ERR_MISSING,
                        "required: gun.speed, or gun.compression with gun.spring.stiffness");
        felds_error_locate(err, NULL, 0, "gun.speed");
        return FELDS_ERR_MISSING;
    }
    struct felds_launch l = {cfg->gun.spring.stiffness,
                             cfg->probe.mass,
                             cfg->gun.ring_mass,
                             isnan(cfg->gun.spring.mass) ? 0.0 : cfg->gun.spring.mass,
                             cfg->gun.friction,
                             cfg->environment.gravity > 0 ? cfg->environment.gravity : 0.0,
                             0.0};
    return felds_launch_speed(&l, cfg->gun.compression, speed, err);
}

/* ---- what flights share ---------------------------------------------------------------------- */

enum { KEY_MAX = 1024 };

/* m: below this gap the force is taken at it (the series converges there, a table starts) */
#define FACE_CLEARANCE 1e-4

/* A context holds things made once each, under the lock, by the first flight that asks, and
 * lent to every later one that asks with the same key (a text of what it depends on): up to
 * KEPT of them, kept until the context is freed or trimmed, since flights may still hold the
 * older ones. Past KEPT (a study whose every run has its own magnet) a flight makes its own,
 * freed with it. */
enum { SLOT_TABLE, SLOT_SERIES, SLOT_STANDIN, KEPT = 16 };

struct thing {
    int slot;
    long used; /* when it was last lent, on the context's clock */
    char key[KEY_MAX];
    union {
        struct felds_force_table table;
        struct felds_series series;
        struct felds_surrogate *standin;
    } is;
};

struct felds_flight_shared {
    mtx_t lock;
    struct thing *things[KEPT]; /* the newest last */
    int count;
    long clock;
};

int felds_flight_shared_create(struct felds_flight_shared **out, struct felds_error *err)
{
    *out = calloc(1, sizeof **out);
    if (!*out)
        return felds_error_set(err, FELDS_ERR_NOMEM, "out of memory");
    if (mtx_init(&(*out)->lock, mtx_plain) != thrd_success) {
        free(*out);
        *out = NULL;
        return felds_error_set(err, FELDS_ERR_NOMEM, "cannot make a lock");
    }
    return FELDS_OK;
}

static void thing_free(struct thing *t)
{
    if (t->slot == SLOT_TABLE)
        felds_force_table_free(&t->is.table);
    else if (t->slot == SLOT_SERIES)
        felds_series_free(&t->is.series);
    else
        felds_surrogate_free(t->is.standin);
    free(t);
}

void felds_flight_shared_free(struct felds_flight_shared *shared)
{
    if (!shared)
        return;
    for (int i = 0; i < shared->count; i++)
        thing_free(shared->things[i]);
    mtx_destroy(&shared->lock);
    free(shared);
}

void felds_flight_shared_trim(struct felds_flight_shared *shared, int keep)
{
    if (!shared)
        return;
    mtx_lock(&shared->lock);
    while (shared->count > (keep > 0 ? keep : 0)) {
        int last = 0; /* the least recently lent goes first */
        for (int i = 1; i < shared->count; i++)
            if (shared->things[i]->used < shared->things[last]->used)
                last = i;
        thing_free(shared->things[last]);
        memmove(&shared->things[last], &shared->things[last + 1],
                (size_t)(shared->count - last - 1) * sizeof shared->things[0]);
        shared->count--;
    }
    mtx_unlock(&shared->lock);
}

/* Makes a context's thing (where `thing` points) from `how`. */
typedef int (*make_fn)(void *thing, const void *how, struct felds_error *err);

static struct thing *find(const struct felds_flight_shared *ctx, int slot, const char *key)
{
    for (int i = ctx->count - 1; i >= 0; i--) /* a study asks for its newest again and again */
        if (ctx->things[i]->slot == slot && strcmp(ctx->things[i]->key, key) == 0)
            return ctx->things[i];
    return NULL;
}

/* A new thing of ctx, made from how (ctx has room for it). */
static struct thing *add(struct felds_flight_shared *ctx, int slot, const char *key,
                         make_fn make, const void *how, int *st, struct felds_error *err)
{
    struct thing *t = calloc(1, sizeof *t);
    if (!t) {
        *st = felds_error_set(err, FELDS_ERR_NOMEM, "out of memory");
        return NULL;
    }
    t->slot = slot;
    snprintf(t->key, KEY_MAX, "%s", key);
    if ((*st = make(&t->is, how, err)) != FELDS_OK) {
        free(t);
        return NULL;
    }
    ctx->things[ctx->count++] = t;
    return t;
}

/* ctx's thing of the slot and key, made first if ctx has none yet; NULL when it cannot be
 * made (*st says why) or ctx is full (*st FELDS_OK). */
static const void *lend(struct felds_flight_shared *ctx, int slot, const char *key, make_fn make,
                        const void *how, int *st, struct felds_error *err)
{
    mtx_lock(&ctx->lock);
    *st = FELDS_OK;
    struct thing *t = find(ctx, slot, key);
    if (!t && ctx->count < KEPT)
        t = add(ctx, slot, key, make, how, st, err);
    if (t)
        t->used = ++ctx->clock;
    mtx_unlock(&ctx->lock);
    return t ? &t->is : NULL;
}

/* The thing from shared, else from the flight's own context (made when it first needs one). */
static const void *borrow(struct felds_flight_shared *shared, struct felds_flight *f, int slot,
                          const char *key, make_fn make, const void *how, int *st,
                          struct felds_error *err)
{
    const void *lent = shared ? lend(shared, slot, key, make, how, st, err) : NULL;
    if (lent || (shared && *st != FELDS_OK))
        return lent;
    if (!f->own && (*st = felds_flight_shared_create(&f->own, err)) != FELDS_OK)
        return NULL;
    return lend(f->own, slot, key, make, how, st, err);
}

/* ---- the magnet's force table ----------------------------------------------------------------- */

struct table_how {
    const struct felds_magnet_type *type;
    const struct felds_config *cfg;
    const char *key;
};

/* A flight's table with its cells worked out, which every flight that borrows it reads
 * (without them, when there is no memory for them, it is read from its nodes: slower). */
static int prepared(struct felds_force_table *t)
{
    if (t->nx > 0)
        felds_force_table_prepare(t, NULL);
    return FELDS_OK;
}

/* A table that is made, not read, comes from the on-disk cache when it holds one of the same
 * key (felds' version included: a new release may make it differently), and goes there after
 * it is made. The cache is a convenience: when it cannot be written the table still is. */
static int make_table(void *table, const void *how, struct felds_error *err)
{
    const struct table_how *h = how;
    char path[FELDS_PATH_MAX], key[KEY_MAX + 64];
    snprintf(key, sizeof key, "felds %s | %s", felds_version(), h->key);
    int cached = h->type->make_table && felds_cache_path("table", key, path, sizeof path, NULL) ==
                                            FELDS_OK;
    if (cached && felds_force_table_load(table, key, path, NULL) == FELDS_OK)
        return prepared(table);
    int st = h->type->flight_table(h->cfg, table, err);
    struct felds_force_table *t = table;
    if (st == FELDS_OK && cached && t->nx > 0)
        felds_force_table_save(t, key, path, NULL);
    return st == FELDS_OK ? prepared(t) : st;
}

/* The last table key worked out on this thread, and what it came from (the key of a magnet
 * type reads only the magnet, the probe and the experiment's folder): a study's runs share
 * their magnet, and printing some twenty numbers in %a for each was a twentieth of a
 * lateral flight. */
static _Thread_local struct {
    struct felds_magnet magnet;
    struct felds_probe probe;
    char source[sizeof ((struct felds_config *)0)->source];
    char key[KEY_MAX];
    int valid;
} last_key;

static int magnet_table_key(const struct felds_config *cfg, const struct felds_magnet_type *type,
                            char key[KEY_MAX], struct felds_error *err)
{
    if (last_key.valid && memcmp(&last_key.magnet, &cfg->magnet, sizeof cfg->magnet) == 0 &&
        memcmp(&last_key.probe, &cfg->probe, sizeof cfg->probe) == 0 &&
        strcmp(last_key.source, cfg->source) == 0) {
        memcpy(key, last_key.key, KEY_MAX);
        return FELDS_OK;
    }
    size_t used = (size_t)snprintf(key, KEY_MAX, "%s ", type->name);
    int st = type->table_key(cfg, key + used, KEY_MAX - used, err);
    if (st == FELDS_OK) {
        last_key.magnet = cfg->magnet, last_key.probe = cfg->probe;
        memcpy(last_key.source, cfg->source, sizeof last_key.source);
        memcpy(last_key.key, key, KEY_MAX);
        last_key.valid = 1;
    }
    return st;
}

/* The magnet's forces: the table its type gives a flight, or the coil as a source. */
static int setup_magnet(const struct felds_config *cfg, struct felds_flight_shared *shared,
                        struct felds_flight *f, struct felds_error *err)
{
    const struct felds_magnet_type *type = felds_magnet_type_of(cfg);
    if (!type)
        return felds_error_set(err, FELDS_ERR_MISSING, "magnet.model: required");
    int st;
    if (!type->flight_table) {
        double current;
        if ((st = felds_source_from_config(cfg, &f->magnet, &current, err)) != FELDS_OK)
            return st;
        f->has_magnet = current != 0.0;
        return FELDS_OK;
    }
    char key[KEY_MAX];
    if ((st = magnet_table_key(cfg, type, key, err)) != FELDS_OK)
        return st;
    const struct table_how how = {type, cfg, key};
    const struct felds_force_table *t = borrow(shared, f, SLOT_TABLE, key, make_table, &how, &st,
                                               err);
    f->table = t && t->nx > 0 ? t : NULL; /* an empty table: no field */
    f->has_magnet = f->table != NULL;
    if (cfg->magnet.model == FELDS_MAGNET_TABLE)
        f->force_scale *= cfg->magnet.table.scale;
    return st;
}

/* ---- the tether's friction in time ------------------------------------------------------------ */

/* The friction against time since launch (the stalled drops, thesis Fig. 5.26) of file path. */
static int read_friction(void *series, const void *path, struct felds_error *err)
{
    struct felds_series *s = series;
    int st = felds_series_read_csv(s, path, "t", "s", "friction", "N", err);
    for (int i = 0; st == FELDS_OK && i < s->n; i++)
        if (s->y[i] < 0) {
            felds_error_set(err, FELDS_ERR_RANGE, "row %d: friction must be >= 0", i + 1);
            felds_error_locate(err, path, 0, NULL);
            felds_series_free(s);
            st = FELDS_ERR_RANGE;
        }
    return st;
}

static int setup_friction(const struct felds_config *cfg, struct felds_flight_shared *shared,
                          struct felds_flight *f, struct felds_error *err)
{
    char path[FELDS_PATH_MAX];
    if (felds_config_path(cfg, cfg->tether.friction_table, path, sizeof path) != FELDS_OK ||
        strlen(path) >= KEY_MAX)
        return felds_error_set(err, FELDS_ERR_INVALID, "tether.friction_table: path too long");
    int st;
    f->friction_in_time = borrow(shared, f, SLOT_SERIES, path, read_friction, path, &st, err);
    return st;
}

/* ---- the coil's stand-in off the axis --------------------------------------------------------- */

/* Off the axis the field on the probe's surface comes from a Chebyshev stand-in of the coil
 * over the region the flight can reach: out to the tether's half length (or what the launch
 * speed covers in the time), from the coil's centre to above the launch point. */
struct standin_how {
    const struct felds_source *coil;
    double rho, h, z1;
};

static int build_standin(void *standin, const void *how, struct felds_error *err)
{
    const struct standin_how *r = how;
    return felds_surrogate_build(r->coil, r->rho, r->h, r->z1, 1e-12, standin, err);
}

static void setup_standin(struct felds_flight_shared *shared, struct felds_flight *f)
{
    const struct felds_source *m = &f->magnet;
    double reach = sqrt(felds_dot3(f->velocity, f->velocity)) * f->duration + f->radius;
    double h = 0.5 * m->length, top = f->position[2] + f->radius - m->centre[2];
    const struct standin_how how = {m, fmin(reach, 0.5 * f->tether_length) + 2.0 * f->radius, h,
                                    fmax(top, h + 2.0 * f->radius)};
    char key[KEY_MAX];
    snprintf(key, sizeof key, "coil %a %a %a %a %a %a %a %a | %a %a %a", m->r_inner, m->r_outer,
             m->length, m->turns, m->current, m->centre[0], m->centre[1], m->centre[2], how.rho,
             how.h, how.z1);
    int st;
    struct felds_surrogate *const *sur = borrow(shared, f, SLOT_STANDIN, key, build_standin, &how,
                                                &st, NULL);
    f->magnet.surrogate = sur ? *sur : NULL; /* none to be had: the field is computed exactly */
}

/* ---- the coil's force table off the axis -------------------------------------------------- */

/* Off the axis a coil's force on a sphere comes from a table in (r, z) with error control
 * (felds_force_table_make_adaptive) over a region every flight of the experiment stays in:
 * out to and up to the larger of the tether's length and the launch height, rounded up to a
 * power of two centimetres so that flights launched from nearby share it; mapped fine within
 * some coil radius of the axis and a quarter of the probe's radius of the face. Made once per
 * process, and kept in the on-disk cache. */
struct coil_table_how {
    const struct felds_source *coil;
    const struct felds_sphere *sphere;
    double extent, rtol, atol;
    char key[KEY_MAX];
};

static int make_coil_table(void *table, const void *how, struct felds_error *err)
{
    const struct coil_table_how *h = how;
    char path[FELDS_PATH_MAX];
    int cached = felds_cache_path("table", h->key, path, sizeof path, NULL) == FELDS_OK;
    if (cached && felds_force_table_load(table, h->key, path, NULL) == FELDS_OK)
        return prepared(table);
    /* the series to a hundredth of the table's tolerance: finer would not show in it */
    const struct felds_table_options o = {FELDS_FORCE_MULTIPOLE, 1e-2 * fmax(h->rtol, 1e-6), 0,
                                          NULL, NULL};
    struct felds_table_accuracy acc = {h->rtol, h->atol, 0, 0, 0, 0};
    const double R = h->sphere->radius;
    int st = felds_force_table_make_adaptive(table, h->coil, 1, h->sphere, h->extent,
                                             R + FACE_CLEARANCE, h->extent,
                                             0.6 * h->coil->r_outer, 0.25 * R, &o, &acc, err);
    if (st == FELDS_OK && cached)
        felds_force_table_save(table, h->key, path, NULL);
    return st == FELDS_OK ? prepared(table) : st;
}

static int setup_coil_table(const struct felds_config *cfg, struct felds_flight_shared *shared,
                            struct felds_flight *f, struct felds_error *err)
{
    const struct felds_source *m = &f->magnet;
    const struct felds_sphere *p = &f->probe.sphere;
    double need = fmax(fmax(f->tether_length, f->position[2] + f->radius), 0.1);
    struct coil_table_how how = {m, p, 0.01 * exp2(ceil(log2(need / 0.01))),
                                 cfg->magnet.flight_table.rtol, cfg->magnet.flight_table.atol,
                                 ""};
    snprintf(how.key, sizeof how.key,
             "felds %s | coil-table 2 %a %a %a %a %a %a | %a %a %a %a | %a %a %a", felds_version(),
             m->r_inner, m->r_outer, m->length, m->turns, m->current, m->centre[2], p->radius,
             p->shell, p->mu_r, p->saturation, how.extent, how.rtol, how.atol);
    int st;
    const struct felds_force_table *t =
        borrow(shared, f, SLOT_TABLE, how.key, make_coil_table, &how, &st, err);
    f->table = t;
    return st;
}

/* A coil's force off the axis: its table, or with magnet.flight_force: exact (and for a dipole
 * probe) the series on the stand-in. On the axis (unless the flight may be moved off it later)
 * the axial field's series serves. */
static int setup_off_axis(const struct felds_config *cfg, struct felds_flight_shared *shared,
                          int may_leave, struct felds_flight *f, struct felds_error *err)
{
    int exact = cfg->magnet.flight_force == FELDS_FLIGHT_FORCE_EXACT;
    if (exact && f->table)
        return felds_error_set(err, FELDS_ERR_INVALID,
                               "magnet.flight_force: exact is for a coil: this magnet's forces "
                               "come from a table");
    if (!f->has_magnet || f->table || f->magnet.kind != FELDS_SOURCE_COIL ||
        (!may_leave && f->velocity[0] == 0 && f->velocity[1] == 0 && f->position[0] == 0 &&
         f->position[1] == 0))
        return FELDS_OK;
    if (exact || f->probe.dipole) {
        setup_standin(shared, f);
        return FELDS_OK;
    }
    return setup_coil_table(cfg, shared, f, err);
}

/* ---- the flight -------------------------------------------------------------------------------- */

double felds_flight_face_radius(const struct felds_config *cfg)
{
    const struct felds_magnet *m = &cfg->magnet;
    return !isnan(m->face_radius)               ? m->face_radius
           : m->model == FELDS_MAGNET_POT_CORE ? m->core.radius
                                                : m->coil.r_outer;
}

static int setup_probe(const struct felds_config *cfg, struct felds_flight *f,
                       struct felds_error *err)
{
    if (cfg->probe.model == FELDS_PROBE_DIPOLE) {
        f->probe.dipole = 1;
        f->probe.aligned = 1;
        f->probe.moment[2] = cfg->probe.moment;
    } else {
        int st = felds_sphere_from_config(cfg, &f->probe.sphere, err);
        if (st != FELDS_OK)
            return st;
    }
    f->probe.model = FELDS_FORCE_MULTIPOLE;
    f->probe.tolerance = 1e-8;
    f->mass = cfg->probe.mass;
    f->radius = cfg->probe.radius;
    return FELDS_OK;
}

static int setup_launch(const struct felds_config *cfg, struct felds_flight *f,
                        struct felds_error *err)
{
    double speed;
    int st = launch_speed(cfg, &speed, err);
    if (st != FELDS_OK)
        return st;
    double psi = cfg->gun.misalignment;
    f->position[0] = cfg->gun.offset[0];
    f->position[1] = cfg->gun.offset[1];
    f->position[2] = cfg->gun.distance + f->radius;
    f->velocity[0] = speed * sin(psi);
    f->velocity[1] = speed * cfg->gun.lateral_velocity_ratio;
    f->velocity[2] = -speed * cos(psi);
    memcpy(f->anchor, f->position, sizeof f->anchor);
    return FELDS_OK;
}

static void setup_environment(const struct felds_config *cfg, struct felds_flight *f)
{
    f->face_radius = felds_flight_face_radius(cfg);
    f->tether_length = cfg->tether.length;
    f->tether_stiffness = isnan(cfg->tether.stiffness) ? 0.0 : cfg->tether.stiffness;
    f->tether_damping = cfg->tether.damping;
    f->gravity = cfg->environment.gravity;
    f->air_density = cfg->environment.air_density;
    f->drag_coefficient = cfg->probe.drag_coefficient;
    f->axial_friction = cfg->tether.friction;
    f->friction_time = isnan(cfg->tether.friction_time) ? INFINITY : cfg->tether.friction_time;
    f->lateral_friction = cfg->tether.lateral_friction;
    const struct felds_jam *jam = &cfg->tether.jam;
    if (jam->active == 1) {
        const struct felds_jam_onset *on =
            cfg->gun.release == FELDS_RELEASE_THREAD ? &jam->thread : &jam->spring;
        f->jam = (struct felds_flight_jam){1,         on->time, on->form_time, jam->mu, jam->wrap,
                                           isnan(jam->tension) ? cfg->tether.friction
                                                               : jam->tension};
    }
    f->viscous_friction = cfg->tether.viscous_friction;
    f->duration = cfg->environment.duration;
    f->escape_gap = 0.1;
    f->restitution = 0.5;
    const struct felds_sec_contact *c = &cfg->sec.contact;
    if (!isnan(c->stiffness) && !isnan(c->damping)) {
        double xi = c->damping / (2.0 * sqrt(c->stiffness * f->mass));
        f->restitution = xi < 1 ? exp(-FELDS_PI * xi / sqrt(1.0 - xi * xi)) : 0.0;
        /* with the SEC described, the face is its magnet, which recoils */
        f->sec_impact = felds_sec_model_from_config(cfg, 0, &f->sec, NULL) == FELDS_OK;
        f->contact_stiffness = c->stiffness, f->contact_damping = c->damping;
    }
}

static int from_config(const struct felds_config *cfg, struct felds_flight_shared *shared,
                       int may_leave, struct felds_flight *f, struct felds_error *err)
{
    memset(f, 0, sizeof *f);
    f->force_scale = cfg->magnet.force_scale;
    int st = setup_magnet(cfg, shared, f, err);
    if (st == FELDS_OK)
        st = setup_probe(cfg, f, err);
    if (st == FELDS_OK)
        st = setup_launch(cfg, f, err);
    if (st == FELDS_OK)
        setup_environment(cfg, f);
    if (st == FELDS_OK && cfg->tether.friction_table[0])
        st = setup_friction(cfg, shared, f, err);
    if (st == FELDS_OK)
        st = setup_off_axis(cfg, shared, may_leave, f, err);
    if (st != FELDS_OK)
        felds_flight_free(f);
    return st;
}

int felds_flight_from_config(const struct felds_config *cfg, struct felds_flight_shared *shared,
                             struct felds_flight *f, struct felds_error *err)
{
    return from_config(cfg, shared, 0, f, err);
}

int felds_flight_from_config_off_axis(const struct felds_config *cfg,
                                      struct felds_flight_shared *shared, struct felds_flight *f,
                                      struct felds_error *err)
{
    return from_config(cfg, shared, 1, f, err);
}

void felds_flight_free(struct felds_flight *f)
{
    felds_flight_shared_free(f->own);
    f->own = NULL;
    f->table = NULL;
    f->friction_in_time = NULL;
    f->magnet.surrogate = NULL;
}

static inline double axial_friction(const struct felds_flight *f, double t)
{
    if (f->friction_in_time)
        return felds_series_eval(f->friction_in_time, t);
    const struct felds_flight_jam *j = &f->jam;
    if (j->active && t >= j->start) {
        double formed = j->form_time > 0 ? fmin(1.0, (t - j->start) / j->form_time) : 1.0;
        return j->tension * exp(j->mu * j->wrap * formed);
    }
    return t < f->friction_time ? f->axial_friction : 0.0;
}

double felds_flight_axial_friction(const struct felds_flight *f, double t)
{
    return axial_friction(f, t);
}

#define LATERAL_SLIP 1e-4 /* m/s */

/* Coulomb friction sideways, eased in below LATERAL_SLIP, as the friction per unit of lateral
 * speed: a probe flown along the axis, whose lateral speed is rounding, is not kicked about by
 * it (the integrator would crawl). The easing (15u - 10u^3 + 3u^5)/8 of u = speed/LATERAL_SLIP
 * meets full friction with two derivatives: a kink there, where the speed passes through 0 as
 * the pull turns the probe back towards the axis, would refuse the steps across it. */
static double lateral_easing(const double v[3])
{
    double u2 = (v[0] * v[0] + v[1] * v[1]) / (LATERAL_SLIP * LATERAL_SLIP);
    return u2 >= 1 ? 1.0 / sqrt(u2 * LATERAL_SLIP * LATERAL_SLIP)
                   : (15 - 10 * u2 + 3 * u2 * u2) / (8 * LATERAL_SLIP);
}

int felds_flight_force(const struct felds_flight *f, double t, const double p[3], const double v[3],
                       struct felds_flight_forces *out, struct felds_error *err)
{
    /* trial stages may peek past the contact plane: take the force there from just above it
     * (0.1 mm for the series, which converges there), so that a step which would jump the
     * whole well sees it and is refused */
    double q[3] = {p[0], p[1], fmax(p[2], f->radius + FACE_CLEARANCE)};
    double *mag = out->magnetic;
    if (f->table) {
        felds_force_table_eval(f->table, q, mag);
    } else if (f->has_magnet) {
        int st = felds_probe_force(&f->magnet, 1, &f->probe, q, mag, err);
        if (st != FELDS_OK)
            return st;
    } else {
        mag[0] = mag[1] = mag[2] = 0.0;
    }
    double speed = sqrt(felds_dot3(v, v)), drag = 0.5 * f->air_density * f->drag_coefficient * FELDS_PI *
                                           f->radius * f->radius * speed;
    double d[3] = {p[0] - f->anchor[0], p[1] - f->anchor[1], p[2] - f->anchor[2]};
    /* the tether pays out while the probe moves away from its anchor (at the anchor itself,
     * whichever way it moves) and until it has run out */
    double reach = sqrt(felds_dot3(d, d)), outward = felds_dot3(d, v);
    int deploying = (outward > 0 || reach < 1e-9) && reach < f->tether_length;
    double *tether = out->tether;
    tether[0] = tether[1] = tether[2] = 0.0;
    if (deploying) {
        if (v[2] != 0)
            tether[2] = -copysign(axial_friction(f, t) + f->viscous_friction * fabs(v[2]), v[2]);
        double per_speed = f->lateral_friction * lateral_easing(v);
        tether[0] = -per_speed * v[0];
        tether[1] = -per_speed * v[1];
    }
    if (reach > f->tether_length && f->tether_stiffness > 0) {
        /* a stretched elastic tether pulls towards its anchor; a rope never pushes */
        double tension = fmax(0.0, f->tether_stiffness * (reach - f->tether_length) +
                                       f->tether_damping * (outward / reach));
        for (int k = 0; k < 3; k++)
            tether[k] -= tension * d[k] / reach;
    }
    out->gravity[0] = out->gravity[1] = 0.0;
    out->gravity[2] = f->mass * f->gravity;
    for (int k = 0; k < 3; k++) {
        mag[k] *= f->force_scale;
        out->drag[k] = -drag * v[k];
        out->total[k] = mag[k] + out->drag[k] + out->gravity[k] + tether[k];
    }
    return FELDS_OK;
}

/* ---- integration ---------------------------------------------------------------------------- */

struct flight_run {
    const struct felds_flight *f;
    struct felds_error *err;
    int failed;
    double max_lateral;
    felds_flight_step_fn on_step;
    void *user;
    double leg_first, leg_last; /* within the leg between two of the friction's changes */
};

/* y = (x, y, z, vx, vy, vz, w), w the work done by all forces (for the energy check). The
 * friction is the leg's own even at its ends, where it changes: a stage at the break itself
 * must not see the next leg's (the step that ends there would be refused again and again). */
static int rhs(double t, const double *y, double *dy, void *p)
{
    struct flight_run *r = p;
    const struct felds_flight *f = r->f;
    struct felds_flight_forces fo;
    double inside = fmin(fmax(t, r->leg_first), r->leg_last);
    if (felds_flight_force(f, inside, y, y + 3, &fo, r->err) != FELDS_OK) {
        r->failed = 1;
        return 1;
    }
    const double *force = fo.total;
    for (int k = 0; k < 3; k++)
        dy[k] = y[3 + k], dy[3 + k] = force[k] / f->mass;
    dy[6] = felds_dot3(force, y + 3);
    return 0;
}

static double ev_contact(double t, const double *y, void *p)
{
    (void)t;
    return y[2] - ((struct flight_run *)p)->f->radius;
}

static double ev_turn(double t, const double *y, void *p)
{
    (void)t, (void)p;
    return y[5];
}

/* The top of a bounce, where the probe turns back towards the face: its speed falls to
 * APEX_SPEED, not to 0 itself, which the integrator may never step across when friction
 * switches on beyond it (it hovers within 1e-10 m/s of it). */
#define APEX_SPEED 1e-9
static double ev_apex(double t, const double *y, void *p)
{
    (void)t, (void)p;
    return y[5] - APEX_SPEED;
}

/* ev_turn off the axis: a probe that drifts away from the axis keeps its line paying out as
 * its axial speed falls to 0, so that the friction would flip with that speed's sign and
 * the integrator hover at 0 for ever; the probe has stopped when the speed is APEX_SPEED. */
static double ev_halt(double t, const double *y, void *p)
{
    (void)t, (void)p;
    return y[5] + APEX_SPEED;
}

/* At the top of a bounce the tether's friction holds the probe when the pull towards the face
 * does not exceed it: the probe would start back, the tether pay out, and the friction stop
 * it at once (Coulomb friction sticking; left to the integrator, the probe hovers at the top
 * for ever, ten million steps of 10 ns). */
static int held_by_friction(const struct felds_flight *f, double t, const double *y)
{
    struct felds_flight_forces fo;
    const double still[3] = {0, 0, 0};
    if (felds_flight_force(f, t, y, still, &fo, NULL) != FELDS_OK)
        return 0;
    return -(fo.magnetic[2] + fo.gravity[2]) <= felds_flight_axial_friction(f, t);
}

static double ev_taut(double t, const double *y, void *p)
{
    (void)t;
    const struct felds_flight *f = ((struct flight_run *)p)->f;
    double d[3] = {y[0] - f->anchor[0], y[1] - f->anchor[1], y[2] - f->anchor[2]};
    return sqrt(felds_dot3(d, d)) - f->tether_length;
}

static double ev_escape(double t, const double *y, void *p)
{
    (void)t;
    const struct felds_flight *f = ((struct flight_run *)p)->f;
    return y[2] - f->radius - f->escape_gap;
}

static void step(const struct felds_ode_dense *d, void *p)
{
    struct flight_run *r = p;
    double y[FELDS_ODE_MAX_DIM];
    felds_ode_dense_eval(d, d->t_stop, y);
    r->max_lateral = fmax(r->max_lateral, hypot(y[0], y[1]));
    if (r->on_step)
        r->on_step(d, r->user);
}

/* The SEC's magnet as the probe meets it again and again: its motion, and when and with what
 * pull the probe last parted from it. */
struct magnet_motion {
    struct felds_sec_state state;
    double parted, pull, contact_time; /* s, N, s */
};

/* The probe (state y at time t, touching the face) recoils off the SEC's magnet, which has
 * moved freely since the last parting: *rebound is the probe's speed away from the magnet
 * after the contact (0 when the pull keeps it there). The flight goes on with the face at
 * z = 0: the magnet moves by tenths of a millimetre. */
static int recoil(const struct felds_flight *f, double t, const double *y,
                  struct magnet_motion *m, double *rebound, struct felds_error *err)
{
    struct felds_flight_forces fo;
    int st = felds_flight_force(f, t, y, y + 3, &fo, err);
    if (st == FELDS_OK)
        st = felds_sec_free(&f->sec, m->pull, &m->state, t - m->parted, err);
    double v3 = y[5];
    int stuck = 0;
    m->pull = fmax(0.0, -fo.magnetic[2]);
    if (st == FELDS_OK)
        st = felds_sec_contact(&f->sec, f->mass, f->contact_stiffness, f->contact_damping, m->pull,
                               &m->state, &v3, &m->contact_time, &stuck, err);
    m->parted = t + m->contact_time;
    *rebound = stuck ? 0.0 : v3 - m->state.v[1];
    return st;
}

/* The first time after t where the tether's friction jumps or bends (its window's end, a
 * jam's start and full wrap), or the end: the integrator stops there rather than stepping
 * across it, where its error estimate would not hold. */
static double next_break(const struct felds_flight *f, double t)
{
    double breaks[3] = {f->friction_time, f->jam.active ? f->jam.start : INFINITY,
                        f->jam.active ? f->jam.start + f->jam.form_time : INFINITY};
    double next = f->duration;
    for (int k = 0; k < 3; k++)
        if (!f->friction_in_time && breaks[k] > t && breaks[k] < next)
            next = breaks[k];
    return next;
}

/* |change of kinetic energy - work of all forces| / the larger of them, for state y (with the
 * work in y[6]); NaN when nothing moves. */
static double energy_error(const struct felds_flight *f, double ke0, const double *y)
{
    double ke = 0.5 * f->mass * (y[3] * y[3] + y[4] * y[4] + y[5] * y[5]);
    double scale = fmax(ke0, fmax(ke, fabs(y[6])));
    return scale > 0 ? fabs(ke - ke0 - y[6]) / scale : NAN;
}

int felds_fly(const struct felds_flight *f, double rtol, felds_flight_step_fn on_step, void *user,
              struct felds_flight_result *out, struct felds_error *err)
{
    memset(out, 0, sizeof *out);
    out->t_contact = out->impact_speed = NAN;
    for (int k = 0; k < 3; k++)
        out->contact_point[k] = NAN;
    struct flight_run run = {f, err, 0, 0, on_step, user, 0, 0};
    double y[7] = {f->position[0],
                   f->position[1],
                   f->position[2],
                   f->velocity[0],
                   f->velocity[1],
                   f->velocity[2],
                   0.0};
    double ke0 = 0.5 * f->mass * felds_dot3(f->velocity, f->velocity), t = 0;
    out->launch_speed = sqrt(felds_dot3(f->velocity, f->velocity));
    run.max_lateral = hypot(y[0], y[1]);
    int contacted = 0, stretched = 0;
    const int off_axis = y[0] != 0 || y[1] != 0 || y[3] != 0 || y[4] != 0;
    struct magnet_motion magnet = {{{0, 0}, {0, 0}}, 0, 0, 0};
    for (;;) {
        /* before contact: touching, turning back (a stall), the tether; after a bounce:
         * touching again, the tether, getting away */
        felds_ode_event before[3] = {ev_contact, off_axis ? ev_halt : ev_turn, ev_taut};
        felds_ode_event after[5] = {ev_contact, ev_taut, ev_escape, ev_apex, ev_halt};
        int dir_before[3] = {-1, 1, 1}, dir_after[5] = {-1, 1, 1, -1, 1};
        double until = next_break(f, t);
        run.leg_first = nextafter(t, INFINITY), run.leg_last = nextafter(until, -INFINITY);
        /* a bounce's top matters only where friction can hold the probe there: not in a leg
         * without it (at a top without friction the pull, towards the face, brings it back);
         * so does, off the axis, its stop on the way back, where the pull has weakened */
        int friction = f->friction_in_time || felds_flight_axial_friction(f, run.leg_first) > 0;
        struct felds_ode_options o = {.rtol = rtol > 0 ? rtol : 1e-9,
                                      .atol = 1e-12,
                                      .events = contacted ? after : before,
                                      .direction = contacted ? dir_after : dir_before,
                                      .nevents = contacted   ? 3 + friction * (1 + off_axis)
                                                 : stretched ? 2
                                                             : 3,
                                      .on_step = step,
                                      /* after the first contact, which sets the impact
                                       * speed, the face's bounces and the escape height are
                                       * found on the interpolant: the forces are the same
                                       * on either side of them */
                                      .smooth = contacted ? 1u | 4u : 0u,
                                      .controlled = 6, /* the work only checks the energy */
                                      .block = 3};
        struct felds_ode_result r;
        int st = felds_ode_solve(rhs, 7, t, y, until, &o, &run, &r, err);
        out->steps += r.steps;
        t = r.t;
        if (st != FELDS_OK)
            return run.failed && err && err->status ? err->status : st;
        if (r.event < 0 && until < f->duration)
            continue; /* on past the friction's change */
        if (r.event < 0) {
            out->outcome = contacted ? FELDS_DOCKED : FELDS_TIMEOUT;
            break;
        }
        const felds_ode_event which = o.events[r.event];
        if (which == ev_apex) { /* held there by the tether's friction, or falls back */
            if (held_by_friction(f, t, y)) {
                out->outcome = FELDS_STALL;
                break;
            }
            continue;
        }
        if (which == ev_turn) { /* turned back by friction, or by the stretched tether */
            out->outcome = stretched ? FELDS_TAUT : FELDS_STALL;
            break;
        }
        if (which == ev_halt) { /* stopped, or about to turn back; else on */
            if (stretched || held_by_friction(f, t, y)) {
                out->outcome = stretched ? FELDS_TAUT : FELDS_STALL;
                break;
            }
            continue;
        }
        if (which == ev_taut && f->tether_stiffness > 0 && !contacted) {
            stretched = 1; /* on to the tether's full stretch, where the probe turns back */
            continue;
        }
        if (which == ev_taut) {
            out->outcome = FELDS_TAUT;
            break;
        }
        if (which == ev_escape) {
            out->outcome = FELDS_ESCAPED;
            break;
        }
        /* contact with the face plane */
        if (hypot(y[0], y[1]) > f->face_radius) {
            out->outcome = FELDS_MISS;
            break;
        }
        if (!contacted) {
            out->energy_error = energy_error(f, ke0, y);
            out->t_contact = t;
            out->impact_speed = sqrt(y[3] * y[3] + y[4] * y[4] + y[5] * y[5]);
            memcpy(out->contact_point, y, sizeof out->contact_point);
            out->contact_point[2] = 0.0; /* the point on the face */
            contacted = 1;
        }
        /* without a field nothing holds the probe: every contact ends in a bounce away */
        if (!f->has_magnet) {
            out->outcome = FELDS_ESCAPED;
            break;
        }
        double rebound;
        if (f->sec_impact) {
            if ((st = recoil(f, t, y, &magnet, &rebound, err)) != FELDS_OK)
                return st;
            t += magnet.contact_time;
        } else {
            rebound = -f->restitution * y[5];
        }
        if (rebound < 1e-3 || out->bounces >= 200) { /* settled on the face */
            out->outcome = FELDS_DOCKED;
            break;
        }
        y[5] = rebound;
        y[2] = f->radius + 1e-12; /* just clear of the face */
        out->bounces++;
    }
    /* the bounces change the kinetic energy outside the integration: after a contact the
     * check is the one made at the first */
    if (!contacted)
        out->energy_error = energy_error(f, ke0, y);
    out->t_end = t;
    out->max_lateral = run.max_lateral;
    memcpy(out->position, y, sizeof out->position);
    memcpy(out->velocity, y + 3, sizeof out->velocity);
    return FELDS_OK;
}

/* ---- the trajectory sampler ------------------------------------------------------------------ */

const char *const felds_trajectory_columns[FELDS_TRAJECTORY_COLUMNS] = {
    "t_s",       "x_m",         "y_m",         "z_m",        "vx_m_s",    "vy_m_s",
    "vz_m_s",    "ax_m_s2",     "ay_m_s2",     "az_m_s2",    "fmag_x_N",  "fmag_y_N",
    "fmag_z_N",  "fdrag_x_N",   "fdrag_y_N",   "fdrag_z_N",  "fgrav_x_N", "fgrav_y_N",
    "fgrav_z_N", "ftether_x_N", "ftether_y_N", "ftether_z_N"};

void felds_trajectory_init(struct felds_trajectory *tr, const struct felds_flight *flight,
                           double dt)
{
    memset(tr, 0, sizeof *tr);
    tr->flight = flight;
    tr->dt = dt;
}

static int trajectory_grow(struct felds_trajectory *tr)
{
    if (tr->n < tr->cap)
        return 1;
    int cap = tr->cap ? 2 * tr->cap : 1024;
    double *rows = tr->cap < INT_MAX / 2
                       ? realloc(tr->rows, sizeof *rows * FELDS_TRAJECTORY_COLUMNS * (size_t)cap)
                       : NULL;
    if (!rows) {
        tr->truncated = 1;
        return 0;
    }
    tr->rows = rows, tr->cap = cap;
    return 1;
}

static void trajectory_row(const struct felds_trajectory *tr, double t, const double *y,
                           double *row)
{
    struct felds_flight_forces fo;
    int forces = tr->flight && felds_flight_force(tr->flight, t, y, y + 3, &fo, NULL) == FELDS_OK;
    row[0] = t;
    for (int k = 0; k < 3; k++) {
        row[1 + k] = y[k], row[4 + k] = y[3 + k];
        row[7 + k] = forces ? fo.total[k] / tr->flight->mass : NAN;
        row[10 + k] = forces ? fo.magnetic[k] : NAN, row[13 + k] = forces ? fo.drag[k] : NAN;
        row[16 + k] = forces ? fo.gravity[k] : NAN, row[19 + k] = forces ? fo.tether[k] : NAN;
    }
}

void felds_trajectory_step(const struct felds_ode_dense *d, void *trajectory)
{
    struct felds_trajectory *tr = trajectory;
    while (!tr->truncated && tr->next <= d->t_stop + 1e-15 && trajectory_grow(tr)) {
        double y[FELDS_ODE_MAX_DIM];
        felds_ode_dense_eval(d, tr->next, y);
        trajectory_row(tr, tr->next, y, tr->rows + (size_t)tr->n * FELDS_TRAJECTORY_COLUMNS);
        tr->n++;
        tr->next = tr->n * tr->dt; /* no drift from repeated addition */
    }
}

void felds_trajectory_free(struct felds_trajectory *tr)
{
    free(tr->rows);
    tr->rows = NULL;
    tr->n = tr->cap = 0;
}

double felds_flight_capture_gap(const struct felds_flight *f, double threshold)
{
    double lo = 1e-3, hi = 0.3;
    const double still[3] = {0, 0, 0};
    struct felds_flight_forces fo;
    for (int i = 0; i < 60; i++) {
        double mid = 0.5 * (lo + hi), p[3] = {0, 0, f->radius + mid};
        if (felds_flight_force(f, 0, p, still, &fo, NULL) != FELDS_OK)
            return NAN;
        if (-fo.magnetic[2] >= threshold)
            lo = mid;
        else
            hi = mid;
    }
    return lo > 1e-3 && hi < 0.3 ? 0.5 * (lo + hi) : NAN;
}
