/* felds — forces on the probe: a soft-iron sphere (solid or hollow) or an active dipole, in
 * the field of any felds_source set.
 *
 * The sphere's force is the exact linear one: the source's scalar potential is expanded
 * about the sphere's centre in solid harmonics, each degree l is answered by the sphere's
 * response K_l (Jones, Electromechanics of Particles, 1995), and the force is minus the
 * gradient of the interaction energy U = -(mu0/2) sum_lm (2l+1) K_l R^(2l+1) a_lm^2
 * (docs/magnetics.md derives it). On the common axis of coaxial loops and coils the
 * expansion comes from the axial field's Taylor series; elsewhere from projecting the field
 * on the sphere's surface onto spherical harmonics. The point-dipole model of the thesis is
 * there for comparison. Pure functions, nothing allocated, thread-safe.
 */
#ifndef FELDS_PROBE_H
#define FELDS_PROBE_H

#include "felds/export.h"

#include "felds/config.h"
#include "felds/field.h"
#include "felds/status.h"

FELDS_BEGIN_DECLS

struct felds_sphere {
    double radius;     /* m */
    double shell;      /* m, shell thickness; 0 = solid */
    double mu_r;       /* relative permeability, >= 1 */
    double saturation; /* T, saturation polarisation J_s = mu0 M_s of the iron; 0 = none */
};

/* K_l = the degree-l response: an applied potential a r^l Y_lm is answered outside the
 * sphere by -K_l a R^(2l+1) r^-(l+1) Y_lm. Solid: l (mu - 1) / (l mu + l + 1); hollow with
 * beta = (R - shell)/R: l (mu-1) ((l+1) mu + l) (1 - beta^(2l+1)) /
 * [(l mu + l + 1)((l+1) mu + l) - l (l+1) (mu-1)^2 beta^(2l+1)]. */
double felds_sphere_response(const struct felds_sphere *s, int l);

/* The largest |B| in the iron of a sphere in a uniform applied field H0 (A/m), from the
 * exact l = 1 solution (solid: mu0 mu 3 H0/(mu+2); hollow: at the cavity's equator). */
double felds_sphere_iron_field(const struct felds_sphere *s, double h0);

enum felds_force_model {
    FELDS_FORCE_MULTIPOLE, /* exact linear force */
    FELDS_FORCE_DIPOLE     /* F = V chi_eff grad(B^2) / (2 mu0), chi_eff = 3 K_1 */
};

struct felds_force_result {
    double force[3];   /* N */
    int saturated;     /* 1 when the linear iron field would exceed the saturation */
    double iron_field; /* T, the l = 1 estimate of the largest |B| in the iron */
    int order;         /* multipole degree summed to (1 for the dipole model) */
    double truncation; /* relative size of the first neglected term, (R/d)^(2 order) */
    int on_axis;       /* 1 when the axial-series path was used */
};

/* The default bound on the first neglected multipole term, relative. */
#define FELDS_SERIES_TOLERANCE 1e-14

/* The force on sphere s centred at c, summing the multipole series until its terms fall
 * below tol (relative; 0 takes FELDS_SERIES_TOLERANCE) or the degree reaches 120 on the axis,
 * 60 off it. FELDS_ERR_RANGE (with a message) when the sphere reaches a current-carrying
 * point: the expansion does not converge there. When saturated, force is the
 * saturation-limited estimate J_s/mu0 V_iron grad|B| (docs/magnetics.md). */
int felds_sphere_force(const struct felds_source *src, int n, const struct felds_sphere *s,
                       const double c[3], enum felds_force_model model, double tol,
                       struct felds_force_result *out, struct felds_error *err);

/* An active dipole probe (coil or permanent magnet, m = N i S) at p: with aligned set, m
 * follows the local field (|m| = moment, F = |m| grad|B|, no torque); otherwise m is the
 * fixed vector moment[0..2] (F = grad(m.B), torque m x B). */
int felds_dipole_force(const struct felds_source *src, int n, const double moment[3], int aligned,
                       const double p[3], double force[3], double torque[3],
                       struct felds_error *err);

/* Either probe: an iron sphere with its force model, or an active dipole. Plain data. */
struct felds_probe_spec {
    int dipole; /* 0: sphere, 1: active dipole */
    struct felds_sphere sphere;
    enum felds_force_model model;
    double tolerance; /* series tolerance for the sphere; 0 = default */
    double moment[3]; /* dipole: A m^2 (its direction unless aligned) */
    int aligned;      /* dipole: m follows the field */
};

/* The force on either probe at p (torque dropped). */
int felds_probe_force(const struct felds_source *src, int n, const struct felds_probe_spec *p,
                      const double at[3], double force[3], struct felds_error *err);

/* The reach along the axis (z, m): the largest z in [z_start, z_limit] on the line x = y = 0
 * where |F| still reaches threshold, found by stepping out from z_start by 2 % and bisecting
 * to 1e-9 m. NaN when |F| is below threshold already at z_start; z_limit when it never falls
 * below it. */
int felds_axial_reach(const struct felds_source *src, int n, const struct felds_probe_spec *p,
                      double threshold, double z_start, double z_limit, double *z_reach,
                      struct felds_error *err);

/* The Jacobian jacobian[i][j] = dB_i/dx_j at p by 5-point central differences, step 1e-3 of
 * the distance to the nearest current (relative error ~1e-10). Used by the dipole models. */
void felds_field_gradient(const struct felds_source *src, int n, const double p[3],
                          double jacobian[3][3]);

/* The probe of a finished experiment as a sphere (probe.model: sphere).
 * FELDS_ERR_INVALID for a dipole probe. */
int felds_sphere_from_config(const struct felds_config *cfg, struct felds_sphere *out,
                             struct felds_error *err);

FELDS_END_DECLS

#endif
