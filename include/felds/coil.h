/* felds — round-wire coil design from an electrical specification (thesis §2.1, §6.1.2).
 *
 * A coil of round wire fills the winding window r_inner..r_outer × length with copper
 * fraction `fill`. Every turn has the mean length 2π (r_inner + r_outer)/2, so the wire
 * length, resistance, current and power follow from the turns alone; the winding length
 * follows from the turns, the wire and the fill (or the turns from the length).
 * docs/coil-design.md derives the model and compares it with the thesis. Plain data, no
 * allocation.
 */
#ifndef FELDS_COIL_H
#define FELDS_COIL_H

#include "felds/export.h"

#include "felds/config.h"
#include "felds/status.h"

FELDS_BEGIN_DECLS

struct felds_coil_spec {
    double voltage;       /* V across the coil (used when current is NaN) */
    double current;       /* A imposed by a current supply, or NaN */
    double wire_diameter; /* m, conductor diameter */
    double r_inner;       /* m, >= 0 */
    double r_outer;       /* m, > r_inner */
    int turns;            /* > 0, or 0 to derive the turns from length */
    double length;        /* m, winding length; used when turns == 0 */
    double resistivity;   /* Ohm m */
    double fill;          /* copper area / window area, (0, pi/(2 sqrt 3)] */
    double density;       /* kg/m^3 of the conductor */
};

struct felds_coil_design {
    int turns;
    double length;               /* m, winding length */
    double layers;               /* radial build / wire pitch */
    double turns_per_layer;      /* length / wire pitch */
    double mean_turn_length;     /* m */
    double wire_length;          /* m */
    double wire_area;            /* m^2, conductor cross-section */
    double resistance;           /* Ohm */
    double voltage;              /* V across the coil */
    double current;              /* A */
    double power;                /* W */
    double copper_mass;          /* kg */
    double current_density;      /* A/m^2 over the winding window, N I / ((b - a) L) */
    double wire_current_density; /* A/m^2 in the conductor */
};

/* Fills spec with the defaults: copper at 20 °C, fill pi/4 (layer-wound, square packing),
 * current NaN, everything else 0. */
void felds_coil_spec_init(struct felds_coil_spec *spec);

/* The spec of an experiment's magnet coil (magnet.coil and magnet.supply; the turns are
 * taken, the length is not). cfg must be finished. */
void felds_coil_spec_from_config(const struct felds_config *cfg, struct felds_coil_spec *spec);

/* Designs the coil. Returns FELDS_OK, or FELDS_ERR_INVALID/FELDS_ERR_RANGE with a message
 * naming the option at fault (voltage, wire_diameter, r_inner, r_outer, turns, length,
 * resistivity, fill) in err->key. */
int felds_coil_design(const struct felds_coil_spec *spec, struct felds_coil_design *out,
                      struct felds_error *err);

/* The §6.1.2 coil generator: a coil for the geometry and wire of `to` with the resistance
 * (and so, at the voltage of `from`, the current and power) of the coil `from`. The wire
 * length follows from R A / rho, the turns from the wire length and the new mean turn
 * (rounded to whole turns, so the resistance differs by under half a turn's), the winding
 * length from the fill. to->turns and to->length are ignored; to->voltage and to->current
 * are replaced by from's. */
int felds_coil_redesign(const struct felds_coil_design *from, const struct felds_coil_spec *to,
                        struct felds_coil_design *out, struct felds_error *err);

FELDS_END_DECLS

#endif
