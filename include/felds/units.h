/* felds — quantities with units, converted to SI once, at the edge.
 *
 * A quantity is a decimal number optionally followed by a unit expression: "34 cm",
 * "150 g", "2.5 deg", "9.81 m/s^2", "1.68e-8 Ohm m", "2 mV/V". A unit expression is a product
 * of unit symbols with an optional SI prefix (G M k c m u µ n p) and an optional integer
 * exponent (m^3, s^-1); '*', '·' or a space multiply, and every factor after a '/' divides
 * (so "W/(m K)" and "W/m/K" are the same). Angles have a dimension of their own (rad), so
 * that "2 deg" is refused where a length is expected. A bare number is taken as SI.
 * All functions are pure; nothing is allocated.
 */
#ifndef FELDS_UNITS_H
#define FELDS_UNITS_H

#include "felds/export.h"

#include "felds/status.h"

FELDS_BEGIN_DECLS

/* Base dimensions: length, mass, time, current, temperature, angle. */
#define FELDS_DIM_COUNT 6

struct felds_unit {
    double scale;                     /* SI value of one of this unit */
    signed char dim[FELDS_DIM_COUNT]; /* exponents of m, kg, s, A, K, rad */
};

/* Parses a unit expression ("mm", "kg/m^3"; "" is dimensionless) into u. Returns FELDS_OK or
 * FELDS_ERR_UNIT with a message in err. */
int felds_unit_parse(const char *text, struct felds_unit *u, struct felds_error *err);

/* 1 when a and b have the same dimension. */
int felds_unit_same_dimension(const struct felds_unit *a, const struct felds_unit *b);

/* Parses a quantity and converts it to SI in *si. expected is the unit expression whose
 * dimension the quantity must have ("m", "N/m"); a bare number is taken as already in SI.
 * Returns FELDS_OK, FELDS_ERR_TYPE (not a number), FELDS_ERR_RANGE (NaN, Inf, overflow)
 * or FELDS_ERR_UNIT (unknown unit or wrong dimension), with a message in err. */
int felds_quantity_parse(const char *text, const char *expected, double *si,
                         struct felds_error *err);

FELDS_END_DECLS

#endif
