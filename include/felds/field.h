/* felds — exact magnetic fields of loops, thick coils and polylines, placed anywhere.
 *
 * Loops and coils are computed in their own cylindrical frame (axis z, centre at the
 * origin) with Bulirsch's cel in forms that keep full double precision on and near the
 * axis, near the wire and far away (docs/magnetics.md). A struct felds_source places one
 * source in space; fields of several sources superpose. All functions are pure and
 * thread-safe; nothing is allocated. B in tesla; divide by FELDS_MU0 for H in A/m.
 */
#ifndef FELDS_FIELD_H
#define FELDS_FIELD_H

#include "felds/export.h"

#include "felds/status.h"

FELDS_BEGIN_DECLS

struct felds_surrogate;

/* A circular loop of radius a (m) carrying current (A), in the plane z = 0 around the origin:
 * B_rho and B_z at (rho >= 0, z). On the wire itself (rho == a, z == 0) the field is
 * infinite; felds returns 0 there, as Magpylib does. */
void felds_loop_field_cyl(double a, double current, double rho, double z, double *b_rho,
                          double *b_z);

/* The same for n points at once (rho[i], z[i]) -> (b_rho[i], b_z[i]): the points go through
 * Bulirsch's iteration side by side, four at a time, which vector units run in parallel.
 * The results equal felds_loop_field_cyl's to rounding. */
void felds_loop_field_cyl_batch(double a, double current, int n, const double *rho, const double *z,
                                double *b_rho, double *b_z);

/* The loop's vector potential A_phi (T m) at (rho, z); 0 on the wire. */
double felds_loop_vector_potential(double a, double current, double rho, double z);

/* A current sheet (ideal thin solenoid) of radius a, from z = -half_length to +half_length,
 * with surface current density k (A/m) (Derby & Olbert, Am. J. Phys. 78:229, 2010). */
void felds_sheet_field_cyl(double a, double half_length, double k, double rho, double z,
                           double *b_rho, double *b_z);

/* A thick coil of turns × current spread uniformly over r_inner <= r <= r_outer,
 * |z| <= length/2: nested sheets integrated over r by Gauss–Legendre panels whose order
 * follows the distance to the integrand's singularities, to ~1e-13 relative everywhere
 * (inside the winding too); from 1.5 R on (R = sqrt(r_outer^2 + (length/2)^2)) the exterior
 * multipole series, where the sheets' end terms would cancel. Sheets, the axial closed form
 * below and felds_axial_taylor take the same series there. */
void felds_coil_field_cyl(double r_inner, double r_outer, double length, double turns,
                          double current, double rho, double z, double *b_rho, double *b_z);

/* The closed-form B_z on the axis of the thick coil at height z above its centre:
 * (mu0 J / 2) [F(z + L/2) - F(z - L/2)], F(u) = u [asinh(b/|u|) - asinh(a/|u|)],
 * J = N I / ((b - a) L). NaN for an impossible geometry. */
double felds_thick_coil_axial_field(double r_inner, double r_outer, double length, double turns,
                                    double current, double z);

/* Biot–Savart for straight segments (thesis eq. 6.1, integrated exactly per segment): the
 * field at p of current flowing along vertices v[0] -> v[1] -> ... -> v[n-1]. Points on a
 * segment get no contribution from it. */
void felds_polyline_field(const double (*v)[3], int n, double current, const double p[3],
                          double b[3]);

enum felds_source_kind {
    FELDS_SOURCE_LOOP,
    FELDS_SOURCE_COIL,
    FELDS_SOURCE_POLYLINE,
    FELDS_SOURCE_MAP /* a field given by a function, e.g. a FEM solution (felds/fem.h) */
};

/* A map source's field at p (global frame), T. */
typedef void (*felds_field_map_fn)(const void *user, const double p[3], double b[3]);

/* One source placed in space. Loops and coils sit at `centre` with their axis along the
 * unit vector `axis`; a polyline's vertices are in the global frame already and are not
 * owned (they must outlive the source). Plain data: copy with `=`. */
struct felds_source {
    enum felds_source_kind kind;
    double centre[3], axis[3];
    double radius;                   /* loop */
    double r_inner, r_outer, length; /* coil */
    double turns;                    /* coil: N; loop: 1 */
    double current;                  /* A per turn */
    const double (*vertices)[3];     /* polyline */
    int nvertices;
    /* Optional fast stand-in for a loop's or coil's field (felds/surrogate.h), not owned;
     * NULL computes exactly. */
    const struct felds_surrogate *surrogate;
    /* map: the field function and its data (not owned), axisymmetric about the z axis, its
     * sources (currents, iron) all at z <= map_top */
    felds_field_map_fn map;
    const void *map_user;
    double map_top;
};

/* Sources at the origin with their axis along +z. */
void felds_source_loop(struct felds_source *s, double radius, double current);
void felds_source_coil(struct felds_source *s, double r_inner, double r_outer, double length,
                       double turns, double current);
void felds_source_polyline(struct felds_source *s, const double (*vertices)[3], int n,
                           double current);
/* A field map symmetric about the z axis whose sources lie at z <= top. It has no Taylor
 * series on the axis, so forces on spheres come from the field on their surface. */
void felds_source_map(struct felds_source *s, felds_field_map_fn map, const void *user,
                      double top);

/* Moves a loop or coil: centre, and axis (normalised here). FELDS_ERR_INVALID for a zero or
 * non-finite axis. */
int felds_source_place(struct felds_source *s, const double centre[3], const double axis[3]);

/* Checks a source's numbers (radii, length, turns, finite current, >= 2 vertices). */
int felds_source_check(const struct felds_source *s, struct felds_error *err);

/* B (T) at p from n sources, superposed. */
void felds_field(const struct felds_source *src, int n, const double p[3], double b[3]);

/* Distance (m) from p to the nearest current-carrying point of the sources (0 inside a
 * winding). */
double felds_source_distance(const struct felds_source *src, int n, const double p[3]);

/* When every source is a loop or coil on one common axis, stores a point of it in origin
 * and its direction in axis and returns 1; else returns 0. */
int felds_sources_coaxial(const struct felds_source *src, int n, double origin[3], double axis[3]);

/* Taylor coefficients t[0..order] of B along the common axis of coaxial sources, about the
 * point p on that axis: B_axis(p + s axis) = sum t_k s^k (T/m^k). From Gegenbauer
 * recurrences for loops and their integral over coils; exact to rounding while p is off
 * the windings. FELDS_ERR_INVALID if the sources are not coaxial or p is not on the axis. */
int felds_axial_taylor(const struct felds_source *src, int n, const double p[3], int order,
                       double *t);

FELDS_END_DECLS

#endif
