/* felds — where a drop's recordings are (docs/report.md#recordings). By default the layout
 * that felds synth drop writes in a folder (docs/sensors.md): loadcells.txt, and per camera
 * cameras/NAME/ with video.mkv, video.mp4 or frames/, and calibration.csv or camera.yaml.
 * Or a recordings file (YAML) that names them where a campaign keeps them:
 *
 *     loadcells: lc/drop1.lvm            # paths relative to this file
 *     cameras:
 *       photron1:
 *         clip: photron1/C001H001S0001   # a video, or a folder of images
 *         fps: 500 Hz                    # a folder's rate (else the experiment camera's)
 *         calibration: targets/photron1.csv   # a target, or a camera.yaml
 *       gopro1:
 *         clip: GOPR0042.MP4
 *         calibration: gopro1.yaml
 *         clock_offset: 12.3 ms          # its clock on the recording's, for a camera that
 *         clock_sigma: 1 ms              # does not see the flash (else found by the flash)
 *
 * What the file does not name keeps the default name in the file's own folder. */
#ifndef FELDS_RECORDINGS_H
#define FELDS_RECORDINGS_H

#include "felds/export.h"

#include "felds/config.h"
#include "felds/status.h"

FELDS_BEGIN_DECLS

#define FELDS_RECORDING_PATH_MAX 1024

struct felds_recorded_camera {
    char name[FELDS_NAME_MAX];
    char clip[FELDS_RECORDING_PATH_MAX];        /* "" when there is none */
    char calibration[FELDS_RECORDING_PATH_MAX]; /* a target (.csv) or a camera.yaml; "" none */
    double fps;          /* Hz: the clip's rate as given (0: the experiment camera's) */
    double clock_offset; /* s: the camera's clock on the recording's (NaN: by the flash) */
    double clock_sigma;  /* s: its standard error (0 when not given) */
};

struct felds_recordings {
    char loadcells[FELDS_RECORDING_PATH_MAX]; /* "" when there is none */
    int ncameras;                             /* as the experiment's, in its order */
    struct felds_recorded_camera cameras[FELDS_MAX_CAMERAS];
};

/* Where the recordings at path (a folder, or a recordings file) are, for the experiment
 * cfg's cameras. Files named by a recordings file must exist; a default that does not is
 * left "". FELDS_ERR_NOFILE for a path that is not there; a recordings file's errors name
 * its line and key (an unknown key, a camera not of the experiment, a quantity of the wrong
 * dimension, a file named that is not there). */
int felds_recordings_find(const struct felds_config *cfg, const char *path,
                          struct felds_recordings *out, struct felds_error *err);

FELDS_END_DECLS

#endif
