/* felds fuzzing — the tracking's readers and the detector: the same bytes as a camera.yaml,
 * a calibration target, a detections CSV, a path, a PGM/PPM, and as a frame to search. */
#include "fuzz.h"
#include "felds/calib.h"
#include "felds/media.h"
#include "felds/smooth.h"
#include "felds/track.h"

#include <stdlib.h>

/* The bytes as a square grey frame, as large as they fill (at least 16 x 16). */
static void search_frame(const uint8_t *data, size_t size)
{
    int side = 16;
    while ((size_t)(side + 1) * (side + 1) <= size && side < 256)
        side++;
    if ((size_t)side * side > size)
        return;
    struct felds_detect_options opt;
    felds_detect_options_default(&opt);
    opt.r_min = 3, opt.r_max = side / 2;
    struct felds_circle c;
    felds_detect_circle(data, side, side, &opt, &c, NULL);
}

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
    unsigned char *px;
    int w, h;
    if (felds_pnm_read(path, &px, &w, &h, NULL) == FELDS_OK)
        free(px);
    search_frame(data, size);
    return 0;
}
