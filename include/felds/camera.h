/* felds — a camera: the pinhole model with Brown-Conrady lens distortion (OpenCV's), its pose
 * in the experiment's frame, its timing and noise (docs/sensors.md). Plain data; nothing
 * allocated.
 *
 * Frames: the camera looks along +z_c with x_c to the right of the image and y_c down it.
 * A point X of the experiment's frame is at X_c = R X + t; its normalised image point is
 * (x, y) = (X_c / Z_c, Y_c / Z_c), distorted to (x_d, y_d), and its pixel is
 * u = fx x_d + cx, v = fy y_d + cy, with the centre of the top-left pixel at (0, 0), u to the
 * right and v down.
 */
#ifndef FELDS_CAMERA_H
#define FELDS_CAMERA_H

#include "felds/export.h"

#include "felds/config.h"
#include "felds/status.h"

FELDS_BEGIN_DECLS

#define FELDS_CAMERA_MAX_SIZE 16384 /* pixels across, at most */

struct felds_camera_spec {
    char name[FELDS_NAME_MAX];
    int width, height;      /* pixels */
    double fps;             /* Hz */
    double exposure;        /* s */
    double start;           /* s, frame 0's mid-exposure on the recording's clock */
    double fx, fy, cx, cy;  /* px */
    double k1, k2, k3;      /* radial distortion */
    double p1, p2;          /* tangential distortion */
    double R[3][3], t[3];   /* world to camera: X_c = R X + t (t in m) */
    double position[3];     /* m, the centre of projection in the experiment's frame */
    double read_noise;      /* DN rms */
    double gain;            /* electrons per DN */
};

/* The camera cfg->cameras[index] of an experiment. Defaults: the principal point at the
 * image's centre ((width - 1) / 2, (height - 1) / 2), aspect 1, no distortion, no roll, the
 * exposure half the frame period, start 0, read noise 1 DN, gain 4 e-/DN. FELDS_ERR_MISSING
 * naming the key when the position, look_at or focal length is unset; FELDS_ERR_RANGE for an
 * image wider or taller than FELDS_CAMERA_MAX_SIZE or an exposure longer than the frame
 * period; FELDS_ERR_INVALID when
 * the camera looks at its own position or its lens folds the image (the distorted radius
 * must grow with the radius out to the image's corners). */
int felds_camera_from_config(const struct felds_config *cfg, int index,
                             struct felds_camera_spec *out, struct felds_error *err);

/* Turns cam to look from position to target, the image's up towards -z of the experiment
 * (the magnet; +x when looking along z), rolled by roll (rad) about the line of sight.
 * FELDS_ERR_INVALID when target is position. */
int felds_camera_look_at(struct felds_camera_spec *cam, const double position[3],
                         const double target[3], double roll, struct felds_error *err);

/* The lens: normalised undistorted (x, y) to distorted (xd, yd), and back (by Newton's
 * method; 0 when it converged to 1e-12, else -1). */
void felds_camera_distort(const struct felds_camera_spec *cam, double x, double y, double *xd,
                          double *yd);
int felds_camera_undistort(const struct felds_camera_spec *cam, double xd, double yd, double *x,
                           double *y);

/* The pixel (uv) of a point X (m, experiment's frame); returns its depth Z_c (m), <= 0 when
 * the point is behind the camera (uv is then not set). */
double felds_camera_project(const struct felds_camera_spec *cam, const double X[3], double uv[2]);

/* The ray through pixel (u, v): a unit direction in the experiment's frame. */
int felds_camera_ray(const struct felds_camera_spec *cam, double u, double v, double dir[3]);

/* The 3 x 4 projection matrix P = K [R | t] of the distortion-free camera:
 * (u, v) = (P X)_{0,1} / (P X)_2 for the undistorted pixel. */
void felds_camera_matrix(const struct felds_camera_spec *cam, double P[3][4]);

/* How a sphere of radius r (m) at centre looks: the pixel of its centre (u, v), and its
 * silhouette (the circle where the lines of sight touch it, projected through the lens) as
 * the radius of a disc of the same area, the area's centroid, and how far the silhouette
 * strays from that disc. Returns 0, or -1 when the
 * camera is inside the sphere or the sphere is not wholly in front of it. */
struct felds_sphere_image {
    double u, v;           /* px, the centre's projection */
    double radius;         /* px, sqrt(area / pi) */
    double area_u, area_v; /* px, the silhouette's centroid */
    double r_min, r_max;   /* px, the silhouette's nearest and farthest from its centroid */
};
int felds_camera_sphere(const struct felds_camera_spec *cam, const double centre[3], double r,
                        struct felds_sphere_image *out);

/* Writes cam as camera.yaml (docs/sensors.md: size, timing, K, distortion, R, t, position,
 * P), atomically. */
int felds_camera_write_yaml(const struct felds_camera_spec *cam, const char *path,
                            struct felds_error *err);

/* Reads a camera.yaml (felds_camera_write_yaml's, or felds track calibrate's) into *cam:
 * width, height, K, R and t_m are needed; name, fps, exposure_s, distortion, read_noise_dn
 * and gain_e_per_dn are taken when there; the position follows from R and t. Errors name
 * the file, line and key: FELDS_ERR_NOFILE, FELDS_ERR_SYNTAX, FELDS_ERR_MISSING,
 * FELDS_ERR_INVALID (a K with skew, an R that is not a rotation). */
int felds_camera_read_yaml(const char *path, struct felds_camera_spec *cam,
                           struct felds_error *err);

FELDS_END_DECLS

#endif
