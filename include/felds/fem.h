/* felds — axisymmetric nonlinear magnetostatics by finite elements: an iron pot-core magnet
 * (or the bare coil) and the iron probe on its axis, in the r–z half-plane.
 *
 * Unknown: the vector potential A_phi on second-order triangles (Gmsh's mesher), with
 * B = curl(A phi^), A = 0 on the axis and an asymptotic (dipole) condition on a far
 * semicircle; nonlinear iron by Newton's method on a monotone B–H curve; sparse Cholesky
 * (CHOLMOD) for every linear solve; the force on the probe by the weighted Maxwell stress
 * tensor. docs/fem.md gives the formulation, the checks and the limits.
 *
 * Frame: r >= 0 the distance from the axis, z along it; the pole face is z = 0 with the
 * magnet's body at z < 0.
 */
#ifndef FELDS_FEM_H
#define FELDS_FEM_H

#include "felds/export.h"

#include "felds/config.h"
#include "felds/fieldmap.h"
#include "felds/field.h"
#include "felds/status.h"
#include "felds/table.h"

FELDS_BEGIN_DECLS

/* A magnetisation curve: linear (n == 0, relative permeability mu_r), or H(B) through the
 * points (b[k], h[k]), b[0] = h[0] = 0, interpolated by monotone cubics (Fritsch–Carlson)
 * and continued with the slope of vacuum beyond the last point. The arrays belong to the
 * curve: felds_bh_free releases them. */
struct felds_bh {
    double mu_r;
    int n;
    double *b, *h, *slope; /* T, A/m, dH/dB at the points */
};

/* A linear material. */
void felds_bh_linear(struct felds_bh *m, double mu_r);

/* The curve through n >= 2 points (h[k] A/m, b[k] T), both strictly increasing from
 * (0, 0); FELDS_ERR_INVALID if not. Copies the points. */
int felds_bh_table(struct felds_bh *m, const double *h, const double *b, int n,
                   struct felds_error *err);

/* A soft magnetic material of initial relative permeability mu_r whose polarisation
 * saturates at js (T): J = (2 js / pi) atan(pi (mu_r - 1) mu0 H / (2 js)), B = mu0 H + J;
 * tabulated over six decades of H around the knee. */
int felds_bh_saturating(struct felds_bh *m, double mu_r, double js, struct felds_error *err);

/* A measured curve from a CSV whose header names the columns H and B with their units
 * (H_A/m or H_kA/m, B_T or B_mT; other columns are ignored), H increasing; (0, 0) is added
 * when the table does not start there. Errors name the file and row. */
int felds_bh_read_csv(struct felds_bh *m, const char *path, struct felds_error *err);

/* The built-in curves by name: "soft-iron" and "grey-cast-iron" (their sources in
 * docs/fem.md). FELDS_ERR_INVALID for another name. */
int felds_bh_builtin(struct felds_bh *m, const char *name, struct felds_error *err);

/* H (A/m) at flux density b >= 0 (T). */
double felds_bh_h(const struct felds_bh *m, double b);

void felds_bh_free(struct felds_bh *m);

/* What to solve. Lengths in m. The curves are borrowed and must outlive the solution. */
struct felds_fem_problem {
    /* the coil's winding: r_inner..r_outer, z from -length to 0, carrying ampere_turns
     * (A, N I) spread evenly; ampere_turns 0 and length 0 for no coil */
    double coil_r_inner, coil_r_outer, coil_length, ampere_turns;
    /* the pot core: the cylinder r < core_radius, -core_height < z < 0 less the coil's slot;
     * without its pole (core_pole 0) also less r < coil_r_inner, -coil_length < z < 0 */
    int has_core, core_pole;
    double core_radius, core_height;
    const struct felds_bh *core;
    /* the probe: a sphere of radius sphere_radius centred on the axis at z = sphere_z, solid
     * or a shell of thickness sphere_shell (0: solid) */
    int has_sphere;
    double sphere_radius, sphere_shell, sphere_z;
    const struct felds_bh *sphere;
    /* a uniform applied field B along z (T): the outer boundary then holds A = B r / 2
     * instead of the open-boundary condition (the analytic checks use it) */
    double uniform_bz;
    double element_size;  /* near the magnet and the probe; the gap is resolved finer */
    double domain_radius; /* the far semicircle; 0: ten times the model's extent */
};

/* The solved field. Owned by the caller after felds_fem_solve; felds_fem_free releases it. */
struct felds_fem_solution {
    struct felds_fem_problem problem; /* a copy (the curves still borrowed) */
    int n_nodes, n_elements;
    double *r, *z;          /* node coordinates */
    int *element;           /* 6 node indices per element: corners, then mid-edges 01 12 20 */
    unsigned char *region;  /* per element: FELDS_FEM_AIR, _COIL, _CORE, _PROBE */
    double *a;              /* A_phi at the nodes, T m */
    int newton_iterations;  /* 1 when every material is linear */
    double residual;        /* final residual norm relative to the first */
    double mesh_s, solve_s; /* wall-clock seconds for meshing, and for assembly and solves */
    double force_band;      /* m, the weighted stress tensor's shell around the probe */
    /* point location: a grid of cells listing the elements that overlap them */
    int grid_n;
    double grid_r1, grid_z0, grid_z1;
    int *cell_start, *cell_elements;
};

enum { FELDS_FEM_AIR, FELDS_FEM_COIL, FELDS_FEM_CORE, FELDS_FEM_PROBE };

/* Meshes and solves. Not thread-safe (Gmsh holds global state). FELDS_ERR_INVALID for a
 * geometry that cannot be meshed, FELDS_ERR_RANGE for a probe closer than 0.05 mm to the
 * face (the mesh resolves the gap), FELDS_ERR_NUMERIC when Newton's method does not
 * converge. */
int felds_fem_solve(const struct felds_fem_problem *p, struct felds_fem_solution *s,
                    struct felds_error *err);

/* felds_fem_solve through the on-disk cache (felds/cache.h): a problem solved before by this
 * felds, with the same numbers and curves, is read back (its mesh_s and solve_s then 0),
 * and what is solved is kept. As felds_fem_solve when the cache is off. */
int felds_fem_solve_cached(const struct felds_fem_problem *p, struct felds_fem_solution *s,
                           struct felds_error *err);

/* At (r, z): B (T; [0] radial, [1] axial), H (A/m, from the material there; may be NULL) and
 * the flux function r A_phi (T m^2: the flux through the circle of radius r is 2 pi r A_phi;
 * may be NULL). FELDS_ERR_RANGE outside the mesh. */
int felds_fem_field(const struct felds_fem_solution *s, double r, double z, double B[2],
                    double H[2], double *flux, struct felds_error *err);

/* The axial force on the probe (N; < 0 towards the magnet) by the weighted Maxwell stress
 * tensor over a shell of air around it. */
double felds_fem_force(const struct felds_fem_solution *s);

void felds_fem_free(struct felds_fem_solution *s);

/* A felds_field_map_fn over a solution (user: the struct felds_fem_solution): B in 3-D from
 * the axisymmetric field, 0 outside the mesh. Thread-safe. */
void felds_fem_map_field(const void *solution, const double p[3], double b[3]);

/* A problem from an experiment (magnet.model pot-core or coil; the probe a sphere at `gap`
 * from the face, or none when gap is NaN), with the curves it needs, and the magnet's iron
 * and copper masses. Owns its curves: felds_fem_model_free releases them. */
struct felds_fem_model {
    struct felds_fem_problem problem;
    struct felds_bh core, probe;
    double iron_mass, copper_mass; /* kg */
};

int felds_fem_model_from_config(const struct felds_config *cfg, double gap, double element_size,
                                struct felds_fem_model *m, struct felds_error *err);
void felds_fem_model_free(struct felds_fem_model *m);

/* The solved field on the figures' grids: the x-z map over the magnet and 8 cm in front of it
 * at 1 mm (|B|, the flux function r A_phi as map->psi, the force's direction left NaN; the
 * map's arrays are freed with felds_field_map_free), and B_z, H_z at n points along the axis
 * from below the magnet to 10 cm above the face (rows of z_m, bz_T, hz_A_m; the caller's). */
int felds_fem_field_map(const struct felds_fem_solution *s, struct felds_field_map *map,
                        struct felds_error *err);
int felds_fem_axis_profile(const struct felds_fem_solution *s, int n, double (*rows)[3],
                           struct felds_error *err);

/* The axial force on the probe of a finished experiment (magnet.model: pot-core, or a coil)
 * at gap (m) from the face: one model, one solve. Also reports the mesh's nodes, Newton's
 * iterations and the model's masses. */
struct felds_fem_axial_force {
    double fz; /* N */
    int nodes, newton_iterations;
    double iron_mass, copper_mass; /* kg */
};
int felds_fem_axial_force(const struct felds_config *cfg, double gap, double element_size,
                          struct felds_fem_axial_force *out, struct felds_error *err);

/* On the axis, the force on the probe by the FEM with the probe in place against the force
 * from the magnet's own FEM field and the sphere's multipole response (the method of the
 * off-axis table points). */
enum { FELDS_FEM_AXIS_CHECKS = 10 };
struct felds_fem_axis_check {
    double gap, fem, combined; /* m, N, N */
};

/* The force table of the experiment's pot-core magnet on its probe over grid g (as
 * felds_force_table_make): everywhere the magnet's FEM field (solved once,
 * elements of element_size) acting on the sphere's exact multipole response, each row
 * multiplied by the ratio of the two forces on the axis at its gap. That ratio comes from
 * FELDS_FEM_AXIS_CHECKS FEM solves with the probe in place at gaps spread geometrically over
 * the table's, interpolated in log(gap); they are returned in `axis`. It carries what the
 * free-space response leaves out: the core's own answer to the magnetised probe. t is the
 * caller's to free. */
int felds_fem_force_table(const struct felds_config *cfg, double element_size,
                          const struct felds_grid *g, int threads, struct felds_force_table *t,
                          struct felds_fem_axis_check axis[FELDS_FEM_AXIS_CHECKS],
                          struct felds_error *err);

FELDS_END_DECLS

#endif
