/* felds fuzzing — the tracking's readers: the same bytes as a camera.yaml, a calibration
 * target, a detections CSV and a path (images and the detector have targets of their own). */
#include "fuzz.h"
#include "felds/calib.h"
#include "felds/smooth.h"
#include "felds/track.h"

#include <stdlib.h>

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    const char *path = fuzz_input_file(data, size, ".txt");
    if (!path)
        return 0;
    struct felds_camera_spec cam;
    felds_camera_read_yaml(path, &cam, NULL);
    struct felds_calib_point *pts;
    int n;
    if (felds_calib_points_read(path, &pts, &n, NULL) == FELDS_OK) {
        struct felds_calib_result r;
        struct felds_camera_spec out = {0};
        felds_calibrate(pts, n, 512, 512, FELDS_LENS_K1K2, &out, &r, NULL);
        free(pts);
    }
    struct felds_detection *d;
    long nd;
    if (felds_detections_read(path, &d, &nd, NULL) == FELDS_OK)
        free(d);
    double *t, *xyz;
    long np;
    if (felds_path_read(path, &t, &xyz, &np, NULL) == FELDS_OK) {
        struct felds_smooth_options so = {FELDS_SMOOTH_SAVGOL, 5, 1, 2};
        double *pos = malloc(sizeof(double) * 3 * (size_t)np);
        if (pos)
            felds_smooth(t, xyz, np, 3, &so, pos, NULL, NULL, NULL);
        free(pos), free(t), free(xyz);
    }
    return 0;
}
