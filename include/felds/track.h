/* felds — finding the probe in a camera's frames (thesis §4.3.2, §5.1.1; docs/tracking.md):
 * a circle Hough transform that votes along the gradient, then the circle refined to
 * sub-pixel edge points by a robust least-squares fit, and a tracker that looks where the
 * previous frames say the probe will be.
 *
 * Pixels: 8-bit grey, row-major, width x height, the top row first; the centre of the
 * top-left pixel is (u, v) = (0, 0), u to the right and v down (OpenCV's convention).
 */
#ifndef FELDS_TRACK_H
#define FELDS_TRACK_H

#include "felds/export.h"

#include "felds/status.h"

FELDS_BEGIN_DECLS

struct felds_detect_options {
    double r_min, r_max; /* px, the radii looked for; 0: 8 px to a quarter of the image */
    int roi[4];          /* x0, y0, x1, y1 (pixels, x1 and y1 excluded); all 0: the frame */
    double min_score;    /* 0-1: the share of the circle's edge that must be found (0.6) */
    double edge;         /* grey levels per px of edge contrast that vote; 0: from the frame */
    int cell;            /* pixels voted on (half pixels in a half-resolution search) of an
                            accumulator cell, 1-8; 0: 2 */
    long min_votes;      /* votes a centre needs (3 x 3 cells); 0: 8 */
};

void felds_detect_options_default(struct felds_detect_options *opt);

/* A detection: the circle (px) with its score (the share of its perimeter within the frame
 * where an edge was found on it), the rms distance of those edge points from it, their mean
 * contrast (grey levels per px: the edge's steepest slope) and how many there were; the
 * centre's standard error from the fit (px, each coordinate: rms sqrt(2 / edges) for edges
 * all round, more for an arc); partial when part of the circle lies outside the frame. */
struct felds_circle {
    double u, v, radius;
    double score, rms, contrast;
    int edges;
    int partial;
    double sigma;
};

/* The most convincing circle in the image's region of interest (of the vote's peaks that
 * pass, the one with the largest score times contrast): 1 with *out set, 0 when none
 * reaches min_score (the probe absent, hidden, smeared or mostly out of the image), or a
 * negative status (FELDS_ERR_INVALID for options that make no sense, FELDS_ERR_NOMEM). The
 * work memory is allocated and freed by the call. */
int felds_detect_circle(const unsigned char *pixels, int width, int height,
                        const struct felds_detect_options *opt, struct felds_circle *out,
                        struct felds_error *err);

/* A detection as felds track detect writes it (frame,t_s,u_px,v_px,radius_px,score). */
struct felds_detection {
    long frame;
    double t, u, v, radius, score;
};

/* A detections file into *out (malloc'd, the caller's to free), *n rows, in time order
 * (FELDS_ERR_SYNTAX naming the file when the times go back). Comma, semicolon or tab
 * separated; frame, u_px and v_px are needed, t_s, radius_px and score are NaN where the
 * file has none (felds_detections_time then times the rows by their frames). */
int felds_detections_read(const char *path, struct felds_detection **out, long *n,
                          struct felds_error *err);

/* The rows without a time (NaN) timed start + frame / fps (s, Hz: the camera's);
 * FELDS_ERR_INVALID when there is one and fps is not > 0. */
int felds_detections_time(struct felds_detection *d, long n, double start, double fps,
                          struct felds_error *err);

/* A tracker: after two detections it predicts the next centre at constant velocity and
 * searches only a window around it for radii near the last one's; when that finds nothing
 * it searches the whole frame again, but takes nothing farther from the prediction than
 * twice the window's reach (a circle the probe cannot have reached). A probe not found for
 * more than FELDS_TRACKER_COAST frames in a row is lost, and the next frame searches afresh.
 * Plain data: zero it (or felds_tracker_init) to start. */
#define FELDS_TRACKER_COAST 5
struct felds_tracker {
    struct felds_detect_options opt; /* the whole-frame search */
    int have;                        /* 0, 1 or 2 previous detections */
    double t[2], u[2], v[2], r[2];   /* the last two, newest first */
    long searched, tracked;          /* frames searched whole, found in the window */
    int missed;                      /* frames in a row without the tracked probe */
};

void felds_tracker_init(struct felds_tracker *tr, const struct felds_detect_options *opt);

/* The frame at time t (s). Returns as felds_detect_circle. */
int felds_tracker_frame(struct felds_tracker *tr, const unsigned char *pixels, int width,
                        int height, double t, struct felds_circle *out, struct felds_error *err);

/* The LED flash that synchronises the cameras (§4.2.2, §5.1.1), from each frame's mean grey
 * level: the frames that stand out from the dark ones' median (those below halfway from the
 * darkest to the brightest) by 6 times their frame-to-frame spread and one grey level. Part
 * of the first lit frame's exposure is lit when the flash begins within it: with the
 * exposure known (s, > 0) the onset is placed there, from the first frame's share of the
 * full lift, when that share falls short of 1 by more than twice its uncertainty; a first
 * frame lit whole, as far as the share tells, puts it between the last exposure's end and
 * that margin into this one. Without the exposure the onset is the first lit frame's time. */
struct felds_flash_found {
    int found;
    long frame;       /* the first lit frame */
    long frames;      /* how many in a row */
    double t;         /* s, that frame's time */
    double onset;     /* s, when the flash began */
    double sigma;     /* s, the onset's uncertainty */
    double lift;      /* grey levels the flash adds to a frame lit whole */
};

int felds_flash_find(const double *level, const double *t, long n, double exposure,
                     struct felds_flash_found *out, struct felds_error *err);

/* The flash's onset in a camera whose rows are exposed one after another (a rolling
 * shutter): row r's exposure (`exposure` s long) starts readout * r / (rows - 1) s after row
 * 0's, frames come `period` s apart, and a frame's time is row 0's mid-exposure. The first
 * lit frame's rows then show the flash in part where it began within their exposure: from
 * rows, each of the clip's `frames` frames' `height` row means one after another, those of
 * the frame before the flash, the first lit one (fl->frame, found by felds_flash_find) and
 * the next, lit whole, each row's share of its lift, and where it is lit in part, the onset;
 * fl takes their median as its onset and their spread over the root of their number as its
 * sigma. Where no row is lit in part (an
 * exposure shorter than a few rows' steps), the onset lies between the last dark row's
 * exposure end and the first lit one's; where every row is lit whole, between the frame
 * before's last row's end and this one's first row's start. Returns 1 with fl's onset and
 * sigma set, 0 with fl as it was where no row is lit by half or those three frames are not
 * there (no flash found, it lights the first frame or a single one), FELDS_ERR_INVALID for
 * fewer than 2 rows or readout, exposure or period not > 0. */
int felds_flash_rows(const double *rows, long frames, int height, double readout,
                     double exposure, double period, struct felds_flash_found *fl,
                     struct felds_error *err);

/* The mean grey level of a frame, and of each of its rows (into rows[height]). */
double felds_frame_mean(const unsigned char *pixels, int width, int height);
void felds_frame_rows(const unsigned char *pixels, int width, int height, double *rows);

FELDS_END_DECLS

#endif
