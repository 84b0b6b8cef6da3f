/* felds — figures: x–y line plots as PNG, SVG or PDF (PLplot with its cairo driver).
 *
 * The format follows the file's extension (.png, .svg, .pdf). The file is written under a
 * temporary name and renamed when complete. PLplot keeps global state, so figures must be
 * drawn from one thread at a time. The caller owns every array; nothing is kept.
 */
#ifndef FELDS_PLOT_H
#define FELDS_PLOT_H

#include "felds/status.h"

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
};

/* Draws the plot to path. Returns FELDS_OK, FELDS_ERR_INVALID (no data, unknown extension),
 * FELDS_ERR_PLOT or FELDS_ERR_IO. */
int felds_plot_write(const struct felds_plot *plot, const char *path, struct felds_error *err);

#endif
