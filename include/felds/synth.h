/* felds — a simulated drop turned into the recordings a real one leaves: every camera's
 * frames (a video or PNG files) with the truth per frame, the load cells' measurement file
 * with its truth, and the flight's trajectory (docs/sensors.md).
 *
 * The recording's clock is the load cells': the release into microgravity at 2 s
 * (FELDS_ZARM_RELEASE_TIME), when the launcher fires. Each camera's frame k is exposed about
 * start + k / fps. What is written, under the output folder:
 *   cameras/NAME/video.mkv | video.mp4 | frames/NNNNNN.png, camera.yaml, truth.csv
 *   loadcells.txt (LabVIEW's measurement format), loadcells_truth.csv, loadcells_truth.json,
 *   trajectory.csv
 * and beside the clips each camera's calibration.csv (x_m, y_m, z_m, u_px, v_px: a target at
 * known points, seen with 0.3 px of noise).
 */
#ifndef FELDS_SYNTH_H
#define FELDS_SYNTH_H

#include "felds/export.h"

#include "felds/config.h"
#include "felds/flight.h"
#include "felds/output.h"
#include "felds/status.h"

FELDS_BEGIN_DECLS

#define FELDS_SYNTH_MAX_FRAMES 1000000L /* per camera: fps x environment.duration, at most */

enum felds_synth_video { FELDS_SYNTH_MKV, FELDS_SYNTH_MP4, FELDS_SYNTH_PNG };

struct felds_synth_options {
    enum felds_synth_video video;
    double duration;        /* s of recording from the release; NaN: to 0.2 s after the flight
                               ends, within the microgravity */
    long first_frame;       /* of each camera's clip, frames [first_frame, last_frame) ... */
    long last_frame;        /* ... (last_frame < 0: to the clip's end) */
    unsigned long long seed; /* of the noise */
    int decimal_comma;      /* 1: the load-cell file as an Italian-locale LabVIEW writes it */
    void (*progress)(double fraction, void *user); /* after each batch of frames; may be NULL */
    /* Called once the input is checked, before anything is written, with the output folder
     * (made): e.g. to lock it. Nonzero stops the run with FELDS_ERR_INVALID. May be NULL. */
    int (*ready)(const char *out_dir, void *user);
    void *user; /* for progress and ready */
};

/* The options' defaults: MKV, the whole flight, every frame, seed 1, decimal point. */
void felds_synth_options_default(struct felds_synth_options *opt);

struct felds_synth_camera {
    char name[FELDS_NAME_MAX];
    long frames;          /* written */
    long first;           /* the clip's first frame's number on the camera's own count */
    double t_first;       /* s, its mid-exposure on the recording's clock */
    long probe_frames;    /* frames with the probe's centre in view (rows of truth.csv) */
    char media[FELDS_PATH_MAX]; /* the video file or the frames' folder */
};

struct felds_synth_result {
    struct felds_flight_result flight;
    double t_release, t_impact; /* s on the recording's clock; t_impact NaN without one */
    double flash_time;          /* s, NaN without a flash */
    long loadcell_samples;
    int n_cameras;
    struct felds_synth_camera camera[FELDS_MAX_CAMERAS];
};

/* Records the drop of a finished experiment (cfg; drop: its entry, for its load-cell rate,
 * or NULL) into out_dir (made when missing; files in it are replaced). Frames are rendered
 * on every thread; the output is the same for any number of them. */
int felds_synth_drop(const struct felds_config *cfg, const struct felds_drop *drop,
                     const char *out_dir, const struct felds_synth_options *opt,
                     struct felds_synth_result *out, struct felds_error *err);

/* Records every drop of an experiment as felds_synth_drop would, each into out_dir/NAME, and
 * writes out_dir/campaign.yaml: the experiment with each drop's `recordings` naming its
 * folder (relative, so the folder can move). base is as loaded, not finished: each drop is
 * applied to a copy, then the nsets assignments (felds_config_set: file < drop < sets), then
 * it is finished. results: base->n_drops entries (the caller's), or NULL. Every drop's
 * experiment is checked before anything is written. */
int felds_synth_campaign(const struct felds_config *base, const char *const *sets, int nsets,
                         const char *out_dir, const struct felds_synth_options *opt,
                         struct felds_synth_result *results, struct felds_error *err);

FELDS_END_DECLS

#endif
