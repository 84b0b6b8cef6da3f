/* felds — figures: x–y line plots as PNG, SVG or PDF (PLplot with its cairo driver).
 *
 * The format follows the file's extension (.png, .svg, .pdf). The file is written under a
 * temporary name and renamed when complete. PLplot keeps global state, so figures must be
 * drawn from one thread at a time. The caller owns every array; nothing is kept.
 */
#ifndef FELDS_PLOT_H
#define FELDS_PLOT_H

#include "felds/export.h"

#include "felds/contour.h"
#include "felds/status.h"

FELDS_BEGIN_DECLS

struct felds_plot_series {
    const double *x, *y; /* n points, in the axis units (scale SI values before) */
    int n;
    const char *label; /* legend text, or NULL for none */
    int dashed;        /* 1 draws a dashed line */
};

struct felds_plot {
    const char *title;
    const char *xlabel, *ylabel; /* with units: "z (mm)" */
    const struct felds_plot_series *series;
    int nseries;
    /* Vertical marker lines (e.g. the magnet face) at these x, or nmarkers = 0. */
    const double *markers;
    int nmarkers;
    /* Horizontal marker lines (e.g. a threshold) at these y, or nhlines = 0. */
    const double *hlines;
    int nhlines;
    /* Line pieces (contours) drawn after the series in the next colour, in axis units, or
     * nsegments = 0. */
    const struct felds_segment *segments;
    int nsegments;
    const char *segments_label; /* legend text for them, or NULL */
    int logy;                   /* 1: logarithmic y axis (values <= 0 are left out) */
    int equal_axes;             /* 1: the same scale on both axes (maps of the r-z plane) */
};

/* A colour map of values on a regular grid with level lines and arrows: the |B| map with
 * field lines and force arrows. All arrays are row-major, v[iz * nx + ix]. */
struct felds_plot_map {
    const char *title, *xlabel, *zlabel, *colour_label;
    int nx, nz;
    double x0, x1, z0, z1;
    const double *values; /* the colour */
    int log_colour;       /* colour by log10 of values */
    const double *lines;  /* draw level lines of this field (e.g. a flux function), or NULL */
    int nlevels;
    const double *ux, *uz; /* arrow field, or NULL; drawn on every `arrow_step`-th point */
    int arrow_step;
};

/* Draws the plot to path. Returns FELDS_OK, FELDS_ERR_INVALID (no data, unknown extension),
 * FELDS_ERR_PLOT or FELDS_ERR_IO. */
int felds_plot_write(const struct felds_plot *plot, const char *path, struct felds_error *err);

/* Draws the map to path (.png, .svg or .pdf). */
int felds_plot_map_write(const struct felds_plot_map *map, const char *path,
                         struct felds_error *err);

FELDS_END_DECLS

#endif
