/* felds — the cameras in 3-D (thesis §4.3.2, §5.1.1; docs/tracking.md): calibration from
 * known points by the direct linear transform, refined with the lens's distortion by
 * Levenberg-Marquardt; and triangulation of a point seen by two or more calibrated cameras.
 * The camera model is felds_camera_spec's (felds/camera.h). Plain data; nothing kept.
 */
#ifndef FELDS_CALIB_H
#define FELDS_CALIB_H

#include "felds/export.h"

#include "felds/camera.h"
#include "felds/status.h"

FELDS_BEGIN_DECLS

/* A known point of a calibration target (m, the experiment's frame) and its pixel. */
struct felds_calib_point {
    double X[3];
    double u, v;
};

/* A calibration target's CSV (x_m,y_m,z_m,u_px,v_px with a header, other columns ignored)
 * into *points (malloc'd, the caller's to free), *n of them. Errors name the file and
 * line. */
int felds_calib_points_read(const char *path, struct felds_calib_point **points, int *n,
                            struct felds_error *err);

/* Which distortion coefficients the refinement frees (the others stay 0). */
enum felds_calib_lens {
    FELDS_LENS_NONE,   /* the pinhole alone */
    FELDS_LENS_K1,     /* k1 */
    FELDS_LENS_K1K2,   /* k1, k2 (the default) */
    FELDS_LENS_FULL    /* k1, k2, p1, p2, k3 */
};

struct felds_calib_result {
    double dlt_rms_px; /* the reprojection rms of the linear solution */
    double rms_px;     /* after the refinement */
    int points, iterations;
};

/* Calibrates a camera of width x height pixels from n >= 6 points not all in one plane:
 * the DLT on Hartley-normalised coordinates (SVD), P split into K [R | t] (no skew), then
 * every parameter refined together (GSL's multifit_nlinear, Levenberg-Marquardt) on the
 * pixels' residuals. *cam gets the size, K, the distortion, R, t and the position; its name
 * and timing are left as they were. FELDS_ERR_INVALID for too few points or a target whose
 * points lie in a plane or a line; FELDS_ERR_NUMERIC when the fit fails. */
int felds_calibrate(const struct felds_calib_point *points, int n, int width, int height,
                    enum felds_calib_lens lens, struct felds_camera_spec *cam,
                    struct felds_calib_result *out, struct felds_error *err);

/* The point (m) that n >= 2 cameras see at pixels uv[i]: the linear solution from the
 * undistorted pixels, then Gauss-Newton on the pixels' residuals. *error_m is the position's
 * standard error for pixels good to sigma_px each (at least the residuals' rms); *rms_px the
 * residuals' rms. FELDS_ERR_NUMERIC when the rays are parallel or the point is behind a
 * camera. */
int felds_triangulate(const struct felds_camera_spec *cams, const double (*uv)[2], int n,
                      double sigma_px, double X[3], double *error_m, double *rms_px,
                      struct felds_error *err);

/* A trajectory point from the cameras' detections (felds/track.h). */
struct felds_track_point {
    double t, X[3]; /* s, m */
    double error_m, rms_px;
    unsigned cameras; /* bit i: camera i took part */
};

struct felds_detection;

/* The probe's path from ncams cameras' detections (each in time order): at every time one
 * of them saw it, the cameras with a detection then (to 1 us), or, when fewer than two have,
 * those whose detections on either side (at most 2.5 of its frame periods apart) interpolate
 * to it; points seen by fewer than two are left out. With sphere_radius > 0 (m) the
 * detections are a sphere's silhouettes, whose centres are not the images of its centre:
 * each is moved by its silhouette's offset (felds_camera_sphere) at the point first found,
 * and the point found again. *out is malloc'd (the caller frees), *n points in time order.
 * ncams at most 16. Detections that cannot be their camera's (a centre outside its image by
 * more than the probe's radius, or a frame rate 2 % off the camera's fps when it has one)
 * are refused (FELDS_ERR_INVALID). */
int felds_triangulate_tracks(const struct felds_camera_spec *cams,
                             const struct felds_detection *const *detections,
                             const long *counts, int ncams, double sigma_px,
                             double sphere_radius, struct felds_track_point **out, long *n,
                             struct felds_error *err);

FELDS_END_DECLS

#endif
