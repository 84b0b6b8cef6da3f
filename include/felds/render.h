/* felds — what a camera records of a drop: 8-bit grey frames of the probe flying towards the
 * magnet in front of the capsule's wall (docs/sensors.md).
 *
 * The probe is a shaded sphere (diffuse and a highlight) with anti-aliased edges and the
 * motion blur of its exposure; the tether is a thin dark line from the probe to its anchor;
 * the magnet is a cylinder below its face (z = 0); the wall behind is a fixed texture. An LED
 * flash shows as a bright spot and lifts the whole image while it is on. Shot noise (from the
 * camera's gain) and read noise are added, and the result is rounded to 8 bits. Every pixel's
 * noise is drawn from a hash of (seed, camera, frame, pixel), so frames come out the same
 * whatever the number of threads and whichever frames are rendered.
 */
#ifndef FELDS_RENDER_H
#define FELDS_RENDER_H

#include "felds/export.h"

#include "felds/camera.h"
#include "felds/config.h"
#include "felds/flight.h"
#include "felds/status.h"

FELDS_BEGIN_DECLS

/* What is in front of the cameras. The trajectory is borrowed (its rows' t, position and
 * velocity; t on the flight's clock, from 0 at the launch); before its first row the probe
 * is where it starts, after its last where it ends. */
struct felds_scene {
    const struct felds_trajectory *path;
    double launch_time;    /* s: the flight's t = 0 on the recording's clock */
    double probe_radius;   /* m */
    double face_radius;    /* m, the magnet's */
    double magnet_length;  /* m, the magnet's body below its face */
    int tether;            /* 1: draw the tether from the probe to anchor */
    double anchor[3];      /* m */
    int has_flash;
    struct felds_flash flash;
    unsigned long long seed;
};

/* The probe's centre (m) at time t on the recording's clock (cubic Hermite between samples). */
void felds_scene_probe(const struct felds_scene *scene, double t, double centre[3]);

/* The scene of a finished experiment's flight: the probe, the magnet and the tether's anchor
 * from cfg, the flash from cfg->flash when its time is set. path is borrowed. */
void felds_scene_from_config(const struct felds_config *cfg, const struct felds_flight *flight,
                             const struct felds_trajectory *path, double launch_time,
                             unsigned long long seed, struct felds_scene *out);

/* One camera's view of a scene's still parts (the wall and the magnet, super-sampled) and
 * the rays of its pixels' corners, made once and shared by every frame; read-only after
 * creation, so threads may render frames from one view at once. Owned by the caller:
 * felds_render_view_free. */
struct felds_render_view;
int felds_render_view_create(const struct felds_camera_spec *cam, const struct felds_scene *scene,
                             struct felds_render_view **out, struct felds_error *err);
void felds_render_view_free(struct felds_render_view *view);

/* The camera's frame number `frame` (mid-exposure at cam->start + frame / fps) into pixels
 * (width x height bytes, row-major, the caller's). camera_index keys the noise. */
int felds_render_frame(const struct felds_render_view *view, const struct felds_scene *scene,
                       int camera_index, long frame, unsigned char *pixels,
                       struct felds_error *err);

FELDS_END_DECLS

#endif
