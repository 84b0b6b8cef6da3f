/* felds — force tables: the force on the probe sampled on a regular grid in the plane
 * through the magnet's axis, made by felds or imported, and interpolated for the flight.
 *
 * The grid is x (lateral; for an axisymmetric table the distance from the axis) by z (along
 * the axis, the pole face at z = 0). Interpolation is bicubic (cubic Hermite with
 * finite-difference slopes in each direction: C1). Between the pole face (z = 0) and the
 * table's first row the first row's force holds (a table cannot reach the face where the
 * sphere would touch the winding); everywhere else outside the rectangle (its edges taken to
 * within rounding) the force is 0, never extrapolated. A table owns its arrays: release it
 * with felds_force_table_free.
 */
#ifndef FELDS_TABLE_H
#define FELDS_TABLE_H

#include "felds/export.h"

#include "felds/probe.h"
#include "felds/status.h"

FELDS_BEGIN_DECLS

struct felds_force_table {
    int nx, nz;
    double x0, x1, z0, z1; /* m, the grid's first and last coordinates */
    double *fx, *fz;       /* N, row-major: value (ix, iz) at [iz * nx + ix] */
    double *truncation;    /* per point, the multipole series' truncation estimate, or NULL */
    double scale;          /* multiplies every force on evaluation (1 by default) */
    int axisymmetric; /* 1: x is the distance from the axis (a table across the axis is read at
                         x >= 0) and F_x the radial force */
    int far_tail;          /* 1: above the last row the force falls off as z^-7 (below) */
    /* m; 0 for an even grid in x and z. When > 0 the nodes are even in asinh(x / x_map) and
     * in log(1 + (z - z0) / z_map): fine near the axis and the face where the force changes
     * over millimetres, coarse far off where it changes over its distance. A mapped
     * axisymmetric table starts at x = 0 and mirrors itself there (F_x odd, F_z even). */
    double x_map, z_map;
    /* a checked table's largest interpolation error between its nodes over its tolerance
     * (<= 1: met; felds_force_table_make_adaptive), NaN when unchecked */
    double error_ratio;
    /* felds' own: the mapped extents that every evaluation divides by, worked out once for
     * the grid above when felds makes or reads the table (and again at each evaluation when
     * the grid has been changed since) */
    struct felds_table_mapped {
        double x0, x1, x_map, z0, z1, z_map, u0, u_span, v_span;
    } mapped;
    /* felds' own, owned by the table: each cell's interpolant as polynomial coefficients, or
     * NULL (felds_force_table_prepare) */
    double *cells;
};

/* Allocates an nx × nz table (nx, nz >= 2) with zero forces, scale 1. */
int felds_force_table_alloc(struct felds_force_table *t, int nx, int nz, struct felds_error *err);
void felds_force_table_free(struct felds_force_table *t);

/* Progress callback for long work: fraction done in [0, 1]. */
typedef void (*felds_progress_fn)(double fraction, void *user);

/* A regular grid of probe centres in the plane y = 0: x0..x1 (nx points) across the axis,
 * z0..z1 (nz points) above the face. */
struct felds_grid {
    double x0, x1;
    int nx;
    double z0, z1;
    int nz;
    double x_map, z_map; /* 0: even spacing; > 0: mapped as a table's (above) */
};

/* The grid x0..x1 by z0..z1 at spacing step (nx, nz from it; x1, z1 moved down onto the last
 * whole step). */
struct felds_grid felds_grid_step(double x0, double x1, double z0, double z1, double step);

/* The flight's default grid (the thesis's: 10 cm across and from a 1 mm gap to 10 cm above
 * it, for a probe of radius r) at spacing step. */
struct felds_grid felds_grid_default(double r, double step);

/* How a table is sampled: the force model, the multipole series' relative tolerance, OpenMP
 * threads (0: all) and a progress callback (may be NULL). */
struct felds_table_options {
    enum felds_force_model model;
    double tolerance;
    int threads;
    felds_progress_fn progress;
    void *user;
};

/* Samples the force of sphere s in the field of the sources on grid g. For coaxial sources
 * along z the table is axisymmetric and x < 0 is mirrored from x > 0. The result does not
 * depend on the thread count. FELDS_ERR_RANGE, naming the point, if the sphere reaches a
 * winding anywhere on the grid. t is the caller's to free. */
int felds_force_table_make(struct felds_force_table *t, const struct felds_source *src, int n,
                           const struct felds_sphere *s, const struct felds_grid *g,
                           const struct felds_table_options *o, struct felds_error *err);

/* What felds_force_table_make_adaptive aims at, and what it reached (the error over the
 * tolerance is the table's error_ratio). */
struct felds_table_accuracy {
    double rtol, atol; /* the tolerance at a point: max(rtol |F|, atol), F the exact force */
    long max_points;   /* the table may not grow past this many nodes (0: 4 000 000) */
    double max_error;   /* out: N, the largest |F_table - F| at the check points */
    long evaluations;   /* out: exact forces computed, nodes and checks */
    /* out: the largest |F_table - F| over the tolerance at 64 points of none of the levels'
     * grids (inside cells, where up to the sum of its edges' errors is to be expected) */
    double verified_ratio;
};

/* An axisymmetric table of sphere s in the field of sources coaxial with z (through the
 * origin) over 0 <= x <= x1, z0 <= z <= z1, mapped (x_map, z_map > 0), made with error
 * control: from 17 x 17 nodes the table is checked against the exact force halfway between
 * neighbouring nodes along x and along z, and the direction that misses the tolerance is
 * refined (2n - 1 nodes, so the old nodes stay) until every check point meets it. Cells
 * whose checks (and their neighbours') come within a quarter of the tolerance are settled:
 * finer levels interpolate their new nodes there and do not check them again; 64 points
 * inside cells check the finished table, which is made again with every cell checked when
 * they find more than twice the tolerance (docs/force-tables.md). far_tail
 * is set (above z1 the z^-7 fall-off). FELDS_ERR_NUMERIC when the tolerance would need more
 * than acc->max_points nodes; as felds_force_table_make otherwise. Deterministic for any
 * thread count. t is the caller's to free. */
int felds_force_table_make_adaptive(struct felds_force_table *t, const struct felds_source *src,
                                    int n, const struct felds_sphere *s, double x1, double z0,
                                    double z1, double x_map, double z_map,
                                    const struct felds_table_options *o,
                                    struct felds_table_accuracy *acc, struct felds_error *err);

/* The interpolated force at p (scaled; 0 outside the table). With far_tail, a point above
 * the last row (and within the table's x range) gets the force at (x, z1) times (z1 / z)^7:
 * an induced dipole's pull in a dipole's field, which a magnet's is far away, so that a table
 * of the near field does not end in a step (felds sets it on the FEM's flight tables). */
void felds_force_table_eval(const struct felds_force_table *t, const double p[3], double f[3]);

/* 1 when p lies on the table's grid (for an axisymmetric table, its distance from the axis),
 * its edges taken to within rounding (a part in 1e12 of the grid's extent), where
 * felds_force_table_eval reads the edge's force; 0 outside. */
int felds_force_table_covers(const struct felds_force_table *t, const double p[3]);

/* Works out each cell's interpolant once, as the coefficients of a polynomial in the cell, so
 * that felds_force_table_eval then costs a quarter as much (the same forces to rounding; a
 * flight prepares its table). It reads fx and fz as they are: prepare again after changing
 * them. The coefficients take (nx - 1)(nz - 1) 256 bytes, which the table owns and
 * felds_force_table_free frees. */
int felds_force_table_prepare(struct felds_force_table *t, struct felds_error *err);

/* Saves t exactly (binary, this machine's byte order) with the key it was made from, for the
 * cache; written whole or not at all. */
int felds_force_table_save(const struct felds_force_table *t, const char *key, const char *path,
                           struct felds_error *err);

/* Loads what felds_force_table_save wrote under the same key into t (the caller's to free).
 * FELDS_ERR_NOFILE when there is no such file; FELDS_ERR_INVALID when it holds another key
 * or is not whole. */
int felds_force_table_load(struct felds_force_table *t, const char *key, const char *path,
                           struct felds_error *err);

/* Writes the long CSV x_m,z_m,fx_N,fz_N (unscaled; plus truncation when known). */
int felds_force_table_write_csv(const struct felds_force_table *t, const char *path,
                                struct felds_error *err);

/* Reads a long CSV of x, z, fx, fz: a header row names the columns with their units
 * (x_m or x_mm or x_cm; fx_N or fx_mN), rows in any order, on a complete regular grid.
 * axisymmetric is set when x >= 0 throughout. */
int felds_force_table_read_csv(struct felds_force_table *t, const char *path,
                               struct felds_error *err);

/* Reads the thesis's MATLAB/ANSYS layout: four matrices in text files (numbers separated by
 * commas, spaces or tabs, one row per line) X, Y, FX, FY, with X along the axis (the
 * magnet at X = 0) and Y lateral, as meshgrid produces them; lengths in length_unit metres
 * and forces in force_unit newtons. */
int felds_force_table_read_matrices(struct felds_force_table *t, const char *const paths[4],
                                    double length_unit, double force_unit, struct felds_error *err);


FELDS_END_DECLS

#endif
