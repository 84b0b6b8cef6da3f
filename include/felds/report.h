/* felds — a recorded drop analysed, and a campaign's report (thesis §5.1-5.3, Table 4.1;
 * docs/report.md). Per drop: its load cells (the release, the impact, eq. 5.4's speed), its
 * cameras put on the load cells' clock by the LED flash, calibrated from their targets and
 * tracking the probe, the path in 3-D, where it bends, the flight fitted to it and the
 * outcome. Across drops: the results table and one self-contained page with every figure.
 */
#ifndef FELDS_REPORT_H
#define FELDS_REPORT_H

#include "felds/export.h"

#include "felds/campaign.h"
#include "felds/config.h"
#include "felds/fit.h"
#include "felds/loadcell.h"
#include "felds/smooth.h"
#include "felds/status.h"

FELDS_BEGIN_DECLS

struct felds_drop_analysis_options {
    unsigned free;   /* the fit's values (felds/fit.h bits); 0: scale, friction and speed, or
                        for a drop whose tether jammed friction, speed and jam_start. Those the
                        path cannot pin down are fixed, and the others fitted again */
    double sigma_px; /* a detection's error for the triangulation (0: 0.3 px) */
};

/* What one camera gave. */
struct felds_drop_camera {
    char name[FELDS_NAME_MAX];
    int used;                  /* 1: calibrated, on the clock and seeing the probe */
    long frames, detected;
    int flash_found;
    int clock_given;           /* 1: the offset is the recordings file's clock_offset */
    double offset;             /* s: its clock's time on the recording's (flash.time - onset,
                                  or as given); NaN when off the clock */
    double flash_sigma;        /* s: the offset's standard error */
    double calibration_rms_px; /* NaN: calibrated from camera.yaml, not a target */
    char left_out[96];         /* why it is not used ("" when it is) */
};

/* A drop analysed. Its arrays are owned by it: felds_drop_analysis_free. */
struct felds_drop_analysis {
    char name[FELDS_NAME_MAX]; /* the caller's to fill: felds_drop_analyse leaves it empty */
    int has_cells;                       /* loadcells.txt was there */
    struct felds_loadcell_analysis cells; /* when has_cells */
    double cells_start;                  /* s, the recording's first sample */
    long cells_samples;
    double t_release, t_impact;          /* s on the recording's clock (NaN: not found) */
    double impact_speed_cells;           /* m/s, eq. 5.4 (NaN: not found) */
    int ncameras;
    struct felds_drop_camera cameras[FELDS_MAX_CAMERAS];
    long points;      /* of the path in 3-D */
    double *t, *xyz;  /* points, points x 3 (m, on the recording's clock) */
    struct felds_bend bend;
    int fitted;                  /* 1: fit holds the flight fitted to the path */
    struct felds_fit_result fit;
    unsigned fixed; /* the values (felds/fit.h bits) that the path could not pin down, left at
                       the experiment's and the others fitted again */
    int docked; /* the recordings' outcome: 1 docked (an impact on the cells, and the probe held
                   at the face if the cameras saw the end), 0 not, -1 unknown (no load cells,
                   and a path that ends away from the face) */
    struct felds_drop_result simulated; /* the model's flight of the drop (felds campaign's) */
};

/* Analyses the recordings at `recordings` (a folder in felds synth drop's layout, or a
 * recordings file that names them: felds/recordings.h) of the experiment cfg (finished, with
 * the drop's values): every camera of cfg with a clip and a calibration, put on the clock by
 * its flash or the offset given; each camera left out says why (left_out).
 * FELDS_ERR_NOFILE when there are neither load cells nor clips; errors of the files name
 * them. */
int felds_drop_analyse(const struct felds_config *cfg, const char *recordings,
                       const struct felds_drop_analysis_options *opt,
                       struct felds_drop_analysis *out, struct felds_error *err);
void felds_drop_analysis_free(struct felds_drop_analysis *a);

/* A figure already in the report's folder that the page shows ahead of the recordings (the
 * demo's design: the coil's field, the force, the flight, the SEC, the FEM map): file and csv
 * are names in that folder (csv NULL: none); a PNG or SVG is inlined, another format linked.
 * The strings stay the caller's. */
struct felds_report_figure {
    const char *file, *caption, *csv;
};

/* The report of a campaign's n drops analysed (cfg: the campaign's experiment, finished;
 * drops[i] analysed with drop cfg->drops[index[i]]'s values) in the folder dir, which must
 * exist: per drop dir/NAME/ with path.csv, fit.csv and its figures, cells.png; across drops
 * results.csv (the table, with the model's flight beside what the recordings show) and, for
 * two drops fitted or more, friction.png (friction against launch speed) and scale.png (the
 * force scale per drop); and dir/index.html, one page with them all (the figures inlined: it needs no other file),
 * each figure with a link to the CSV behind it, after the ndesign figures of design (NULL
 * when 0) under "The design". */
int felds_report_write(const struct felds_config *cfg, const struct felds_drop_analysis *drops,
                       const int *index, int n, const struct felds_report_figure *design,
                       int ndesign, const char *dir, struct felds_error *err);

FELDS_END_DECLS

#endif
