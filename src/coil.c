/* felds — round-wire coil design. */
#include "felds/coil.h"
#include "felds/constants.h"

#include <math.h>

void felds_coil_spec_init(struct felds_coil_spec *spec)
{
    *spec = (struct felds_coil_spec){0};
    spec->current = NAN;
    spec->resistivity = FELDS_COPPER_RESISTIVITY;
    spec->fill = 0.25 * FELDS_PI;
    spec->density = FELDS_COPPER_DENSITY;
}

void felds_coil_spec_from_config(const struct felds_config *cfg, struct felds_coil_spec *spec)
{
    const struct felds_coil_geometry *g = &cfg->magnet.coil;
    felds_coil_spec_init(spec);
    spec->voltage = cfg->magnet.supply.voltage;
    spec->current = cfg->magnet.supply.current;
    spec->wire_diameter = g->wire_diameter;
    spec->r_inner = g->r_inner;
    spec->r_outer = g->r_outer;
    spec->turns = g->turns;
    spec->length = g->length;
    spec->resistivity = g->resistivity;
    spec->fill = g->fill;
}

static int reject(struct felds_error *err, const char *key, int status, const char *msg)
{
    felds_error_set(err, status, "%s", msg);
    felds_error_locate(err, NULL, 0, key);
    return status;
}

static int check_spec(const struct felds_coil_spec *s, struct felds_error *err)
{
    const double hexagonal = FELDS_PI / (2.0 * sqrt(3.0));
    if (!(s->wire_diameter > 0) || !isfinite(s->wire_diameter))
        return reject(err, "wire_diameter", FELDS_ERR_RANGE, "must be > 0");
    if (!(s->r_inner >= 0) || !isfinite(s->r_inner))
        return reject(err, "r_inner", FELDS_ERR_RANGE, "must be >= 0");
    if (!(s->r_outer > s->r_inner) || !isfinite(s->r_outer))
        return reject(err, "r_outer", FELDS_ERR_RANGE, "must be > r_inner");
    if (s->wire_diameter > s->r_outer - s->r_inner)
        return reject(err, "wire_diameter", FELDS_ERR_RANGE,
                      "must fit the radial build r_outer - r_inner");
    if (!(s->resistivity > 0) || !isfinite(s->resistivity))
        return reject(err, "resistivity", FELDS_ERR_RANGE, "must be > 0");
    if (!(s->fill > 0) || s->fill > hexagonal)
        return reject(err, "fill", FELDS_ERR_RANGE,
                      "must be in (0, 0.9069] (0.9069: hexagonal packing)");
    if (!(s->density > 0))
        return reject(err, "density", FELDS_ERR_RANGE, "must be > 0");
    if (isnan(s->current) && (!(s->voltage > 0) || !isfinite(s->voltage)))
        return reject(err, "voltage", FELDS_ERR_RANGE, "must be > 0");
    if (!isnan(s->current) && (!(s->current > 0) || !isfinite(s->current)))
        return reject(err, "current", FELDS_ERR_RANGE, "must be > 0");
    if (s->turns < 0)
        return reject(err, "turns", FELDS_ERR_RANGE, "must be > 0");
    if (s->turns == 0 && (!(s->length > 0) || !isfinite(s->length)))
        return reject(err, "length", FELDS_ERR_INVALID, "give the turns or a length > 0");
    return FELDS_OK;
}

/* Completes a design whose turns and length are known. */
static void electrical(const struct felds_coil_spec *s, struct felds_coil_design *d)
{
    double build = s->r_outer - s->r_inner;
    /* Square packing at pitch p puts pi d^2 / 4 of copper in p^2; a fill f means
     * p = d sqrt(pi / (4 f)). */
    double pitch = s->wire_diameter * sqrt(0.25 * FELDS_PI / s->fill);
    d->layers = build / pitch;
    d->turns_per_layer = d->length / pitch;
    d->mean_turn_length = FELDS_PI * (s->r_inner + s->r_outer);
    d->wire_length = d->turns * d->mean_turn_length;
    d->wire_area = 0.25 * FELDS_PI * s->wire_diameter * s->wire_diameter;
    d->resistance = s->resistivity * d->wire_length / d->wire_area;
    if (isnan(s->current)) {
        d->voltage = s->voltage;
        d->current = s->voltage / d->resistance;
    } else {
        d->current = s->current;
        d->voltage = s->current * d->resistance;
    }
    d->power = d->current * d->current * d->resistance;
    d->copper_mass = s->density * d->wire_area * d->wire_length;
    d->current_density = d->turns * d->current / (build * d->length);
    d->wire_current_density = d->current / d->wire_area;
}

int felds_coil_design(const struct felds_coil_spec *spec, struct felds_coil_design *out,
                      struct felds_error *err)
{
    int st = check_spec(spec, err);
    if (st != FELDS_OK)
        return st;
    double window_per_turn =
        0.25 * FELDS_PI * spec->wire_diameter * spec->wire_diameter / spec->fill;
    double build = spec->r_outer - spec->r_inner;
    *out = (struct felds_coil_design){0};
    if (spec->turns > 0) {
        out->turns = spec->turns;
        out->length = spec->turns * window_per_turn / build;
    } else {
        double n = floor(spec->length * build / window_per_turn);
        if (n < 1 || n > 2e9)
            return reject(err, "length", FELDS_ERR_RANGE,
                          n < 1 ? "holds less than one turn of this wire"
                                : "holds more turns than felds counts");
        out->turns = (int)n;
        out->length = spec->length;
    }
    electrical(spec, out);
    return FELDS_OK;
}

int felds_coil_redesign(const struct felds_coil_design *from, const struct felds_coil_spec *to,
                        struct felds_coil_design *out, struct felds_error *err)
{
    if (!(from->resistance > 0) || !(from->voltage > 0))
        return reject(err, "keep-electrical", FELDS_ERR_INVALID,
                      "the coil to copy needs a resistance and a voltage");
    struct felds_coil_spec s = *to;
    s.voltage = from->voltage;
    s.current = NAN;
    s.turns = 1;
    int st = check_spec(&s, err);
    if (st != FELDS_OK)
        return st;
    double area = 0.25 * FELDS_PI * s.wire_diameter * s.wire_diameter;
    double wire_length = from->resistance * area / s.resistivity;
    double turns = round(wire_length / (FELDS_PI * (s.r_inner + s.r_outer)));
    if (turns < 1 || turns > 2e9)
        return reject(err, "r_outer", FELDS_ERR_RANGE,
                      "no whole number of turns gives that resistance here");
    s.turns = (int)turns;
    return felds_coil_design(&s, out, err);
}
