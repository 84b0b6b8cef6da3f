/* felds — frames of a drop as a camera records them. */
#include "felds/render.h"

#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "internal.h"

#define WALL_RADIUS 0.6       /* m, the capsule's wall around the axis, behind everything */
#define TETHER_HALF_WIDTH 5e-4 /* m */
#define TETHER_DN 25.0
#define FLASH_SPOT_DN 230.0   /* the LED's peak over the scene */
#define FLASH_GLOW_DN 20.0    /* how much the LED lifts the whole image */
#define FLASH_RADIUS 4e-3     /* m, the LED's glowing size */
#define SAMPLES 16            /* per edge pixel: a 4 x 4 grid, each at its own instant */

/* The light, towards it: from the side and a little from the launcher. */
static const double light[3] = {0.7682212795973759, 0.3841106397986879, 0.5121475197315839};

/* ---- the probe's path --------------------------------------------------------------------- */

void felds_scene_probe(const struct felds_scene *scene, double t, double centre[3])
{
    const struct felds_trajectory *tr = scene->path;
    const int C = FELDS_TRAJECTORY_COLUMNS;
    double tf = t - scene->launch_time;
    if (tr->n == 0)
        return;
    const double *first = tr->rows, *last = tr->rows + (size_t)(tr->n - 1) * C;
    if (tf <= first[0] || tr->n == 1) {
        memcpy(centre, first + 1, 3 * sizeof(double));
        return;
    }
    if (tf >= last[0]) {
        memcpy(centre, last + 1, 3 * sizeof(double));
        return;
    }
    /* The rows are dt apart: the interval is found at once. */
    long i = (long)((tf - first[0]) / tr->dt);
    if (i > tr->n - 2)
        i = tr->n - 2;
    while (i > 0 && tr->rows[(size_t)i * C] > tf)
        i--;
    while (i < tr->n - 2 && tr->rows[(size_t)(i + 1) * C] <= tf)
        i++;
    const double *a = tr->rows + (size_t)i * C, *b = a + C;
    double h = b[0] - a[0], s = (tf - a[0]) / h, s2 = s * s, s3 = s2 * s;
    double h00 = 2 * s3 - 3 * s2 + 1, h10 = s3 - 2 * s2 + s, h01 = -2 * s3 + 3 * s2,
           h11 = s3 - s2;
    for (int k = 0; k < 3; k++)
        centre[k] = h00 * a[1 + k] + h10 * h * a[4 + k] + h01 * b[1 + k] + h11 * h * b[4 + k];
}

void felds_scene_from_config(const struct felds_config *cfg, const struct felds_flight *flight,
                             const struct felds_trajectory *path, double launch_time,
                             unsigned long long seed, struct felds_scene *out)
{
    memset(out, 0, sizeof *out);
    out->path = path;
    out->launch_time = launch_time;
    out->probe_radius = cfg->probe.radius;
    out->face_radius = felds_flight_face_radius(cfg);
    double length = cfg->magnet.model == FELDS_MAGNET_POT_CORE ? cfg->magnet.core.height
                                                               : cfg->magnet.coil.length;
    out->magnet_length = isnan(length) ? 0.03 : length;
    out->tether = 1;
    memcpy(out->anchor, flight->anchor, sizeof out->anchor);
    out->has_flash = !isnan(cfg->flash.time) && !isnan(cfg->flash.duration);
    if (out->has_flash) {
        out->flash = cfg->flash;
        for (int k = 0; k < 3; k++)
            if (isnan(out->flash.position[k]))
                out->has_flash = 0;
    }
    out->seed = seed;
}

/* ---- hashing, for the texture and the noise ------------------------------------------------ */

static uint64_t mix64(uint64_t z)
{
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    return z ^ (z >> 31);
}

/* The wall's texture: value noise on a lattice of random values, found through a shuffled
 * index table as in Perlin's noise (it repeats every 256 cells, a metre at the finest). */
struct texture {
    unsigned char perm[512];
    float value[256];
};

static void texture_init(struct texture *tx, uint64_t seed)
{
    for (int i = 0; i < 256; i++) {
        tx->perm[i] = (unsigned char)i;
        tx->value[i] = (float)((double)(mix64(seed + (uint64_t)i) >> 11) * 0x1p-53);
    }
    for (int i = 255; i > 0; i--) { /* Fisher-Yates */
        int j = (int)(mix64(seed ^ (0x9e3779b97f4a7c15ULL * (uint64_t)(i + 1000))) % (uint64_t)(i + 1));
        unsigned char t = tx->perm[i];
        tx->perm[i] = tx->perm[j], tx->perm[j] = t;
    }
    memcpy(tx->perm + 256, tx->perm, 256);
}

static double lattice(const struct texture *tx, int64_t i, int64_t j, int64_t k)
{
    return tx->value[tx->perm[tx->perm[tx->perm[i & 255] + (j & 255)] + (k & 255)]];
}

static double smooth(double s)
{
    return s * s * (3 - 2 * s);
}

/* Smooth value noise in [0, 1) at p, features about 1 apart: the lattice's values blended
 * along each axis in turn. */
static double value_noise(const struct texture *tx, const double p[3])
{
    double fx = floor(p[0]), fy = floor(p[1]), fz = floor(p[2]);
    int64_t i = (int64_t)fx, j = (int64_t)fy, k = (int64_t)fz;
    double sx = smooth(p[0] - fx), sy = smooth(p[1] - fy), sz = smooth(p[2] - fz);
    double c[2][2];
    for (int b = 0; b < 2; b++)
        for (int a = 0; a < 2; a++) {
            double lo = lattice(tx, i, j + a, k + b), hi = lattice(tx, i + 1, j + a, k + b);
            c[b][a] = lo + (hi - lo) * sx;
        }
    double near = c[0][0] + (c[0][1] - c[0][0]) * sy, far = c[1][0] + (c[1][1] - c[1][0]) * sy;
    return near + (far - near) * sz;
}

/* The wall at point p: mottled panels with dark seams, in DN. */
static double wall(const struct texture *tx, const double p[3])
{
    static const double scale[3] = {0.04, 0.012, 0.004}, weight[3] = {0.5, 0.3, 0.2};
    double n = 0;
    for (int o = 0; o < 3; o++) {
        /* each octave shifted, so that their lattices do not line up */
        double q[3] = {p[0] / scale[o] + 37.1 * o, p[1] / scale[o] + 11.7 * o, p[2] / scale[o]};
        n += weight[o] * value_noise(tx, q);
    }
    /* 19 panels around, 0.2 m high: the seams are where the panels meet. */
    double around = atan2(p[1], p[0]) / (2 * 3.14159265358979323846) * 19;
    double ps = fabs(around - floor(around + 0.5)) * (2 * 3.14159265358979323846 * WALL_RADIUS / 19);
    double pz = fabs(p[2] / 0.2 - floor(p[2] / 0.2 + 0.5)) * 0.2;
    double seam = fmin(ps, pz) < 0.002 ? 0.45 : 1.0;
    return (70 + 90 * n) * seam;
}

/* ---- the still scene ----------------------------------------------------------------------- */

struct felds_render_view {
    struct felds_camera_spec cam;
    int w, h;
    float *corner; /* (w + 1) (h + 1) unit rays of the pixels' corners */
    float *still;  /* w h DN of the wall and the magnet */
};

/* The ray through (u + du, v + dv) of pixel (u, v), du, dv in [-0.5, 0.5], from its corners. */
static void pixel_ray(const struct felds_render_view *vw, int u, int v, double du, double dv,
                      double d[3])
{
    const float *c00 = vw->corner + 3 * ((size_t)v * (vw->w + 1) + u), *c10 = c00 + 3;
    const float *c01 = c00 + 3 * (vw->w + 1), *c11 = c01 + 3;
    double a = du + 0.5, b = dv + 0.5;
    for (int k = 0; k < 3; k++)
        d[k] = (1 - b) * ((1 - a) * c00[k] + a * c10[k]) + b * ((1 - a) * c01[k] + a * c11[k]);
}

/* The distance along d (not unit) from o to the magnet (its face or its side), or INFINITY;
 * the surface's normal in n. */
static double hit_magnet(const struct felds_scene *sc, const double o[3], const double d[3],
                         double n[3])
{
    double best = INFINITY, a = sc->face_radius;
    if (o[2] > 0 && d[2] < 0) {
        double t = -o[2] / d[2], x = o[0] + t * d[0], y = o[1] + t * d[1];
        if (x * x + y * y <= a * a)
            best = t, n[0] = 0, n[1] = 0, n[2] = 1;
    }
    double A = d[0] * d[0] + d[1] * d[1], B = o[0] * d[0] + o[1] * d[1],
           C = o[0] * o[0] + o[1] * o[1] - a * a, disc = B * B - A * C;
    if (A > 0 && disc >= 0) {
        double t = (-B - sqrt(disc)) / A, z = o[2] + t * d[2];
        if (t > 0 && t < best && z <= 0 && z >= -sc->magnet_length) {
            best = t;
            n[0] = (o[0] + t * d[0]) / a, n[1] = (o[1] + t * d[1]) / a, n[2] = 0;
        }
    }
    return best;
}

static double still_sample(const struct felds_render_view *vw, const struct felds_scene *sc,
                           const struct texture *tx, const double d[3])
{
    const double *o = vw->cam.position;
    double n[3] = {0, 0, 1};
    if (isfinite(hit_magnet(sc, o, d, n))) {
        double diffuse = fmax(0, felds_dot3(n, light));
        return 35 + 80 * diffuse;
    }
    /* The wall: o + t d at WALL_RADIUS from the axis (the cameras stand inside it). */
    double A = d[0] * d[0] + d[1] * d[1], B = o[0] * d[0] + o[1] * d[1],
           C = o[0] * o[0] + o[1] * o[1] - WALL_RADIUS * WALL_RADIUS;
    if (!(A > 1e-12))
        return 60;
    double t = (-B + sqrt(fmax(0, B * B - A * C))) / A;
    double p[3] = {o[0] + t * d[0], o[1] + t * d[1], o[2] + t * d[2]};
    return wall(tx, p);
}

static void make_corners(struct felds_render_view *vw)
{
#pragma omp parallel for schedule(static)
    for (int v = 0; v <= vw->h; v++)
        for (int u = 0; u <= vw->w; u++) {
            double d[3];
            felds_camera_ray(&vw->cam, u - 0.5, v - 0.5, d);
            float *c = vw->corner + 3 * ((size_t)v * (vw->w + 1) + u);
            c[0] = (float)d[0], c[1] = (float)d[1], c[2] = (float)d[2];
        }
}

static void make_still(struct felds_render_view *vw, const struct felds_scene *sc)
{
    struct texture tx;
    texture_init(&tx, sc->seed);
#pragma omp parallel for schedule(static)
    for (int v = 0; v < vw->h; v++)
        for (int u = 0; u < vw->w; u++) {
            double sum = 0;
            for (int i = 0; i < 2; i++)
                for (int j = 0; j < 2; j++) {
                    double d[3];
                    pixel_ray(vw, u, v, i ? 0.25 : -0.25, j ? 0.25 : -0.25, d);
                    sum += still_sample(vw, sc, &tx, d);
                }
            vw->still[(size_t)v * vw->w + u] = (float)(sum / 4);
        }
}

int felds_render_view_create(const struct felds_camera_spec *cam, const struct felds_scene *scene,
                             struct felds_render_view **out, struct felds_error *err)
{
    *out = NULL;
    struct felds_render_view *vw = calloc(1, sizeof *vw);
    if (!vw)
        return felds_error_set(err, FELDS_ERR_NOMEM, "out of memory for a camera's view");
    vw->cam = *cam;
    vw->w = cam->width, vw->h = cam->height;
    vw->corner = malloc(3 * sizeof(float) * (size_t)(vw->w + 1) * (vw->h + 1));
    vw->still = malloc(sizeof(float) * (size_t)vw->w * vw->h);
    if (!vw->corner || !vw->still) {
        felds_render_view_free(vw);
        return felds_error_set(err, FELDS_ERR_NOMEM, "out of memory for a camera's view");
    }
    make_corners(vw);
    make_still(vw, scene);
    *out = vw;
    return FELDS_OK;
}

void felds_render_view_free(struct felds_render_view *view)
{
    if (!view)
        return;
    free(view->corner);
    free(view->still);
    free(view);
}

/* ---- one frame ------------------------------------------------------------------------------ */

/* What moves in a frame, worked out once for all its pixels. */
struct frame_state {
    double t, exposure;
    double centre[SAMPLES][3];  /* the probe at each sample's instant */
    int sphere;                 /* 1: the probe may be in view */
    int su0, su1, sv0, sv1;     /* its pixel box */
    double seg[2][2];           /* the path of its image's centroid over the exposure ... */
    double r_in, r_out;         /* ... and the radii within which every pixel is inside it
                                   at every instant, beyond which none is */
    int tether, tu0, tu1, tv0, tv1;
    double tether_a[3], tether_b[3];
    double flash_on;            /* the LED's share of the exposure */
    double flash_uv[2], flash_sigma;
};

static void clip_box(const struct felds_render_view *vw, double u0, double u1, double v0,
                     double v1, int *a0, int *a1, int *b0, int *b1)
{
    *a0 = (int)fmax(0, floor(u0)), *a1 = (int)fmin(vw->w - 1, ceil(u1));
    *b0 = (int)fmax(0, floor(v0)), *b1 = (int)fmin(vw->h - 1, ceil(v1));
}

static void plan_sphere(const struct felds_render_view *vw, const struct felds_scene *sc,
                        struct frame_state *fs)
{
    const struct felds_camera_spec *cam = &vw->cam;
    double R = sc->probe_radius, u0 = INFINITY, u1 = -INFINITY, v0 = INFINITY, v1 = -INFINITY;
    fs->r_in = INFINITY, fs->r_out = 0;
    /* The exposure is short: the image moves along a line from its first instant's to its
     * last's, and changes its size and shape on the way by less than the margins. */
    for (int end = 0; end < 2; end++) {
        struct felds_sphere_image im;
        const double *c = fs->centre[end ? SAMPLES - 1 : 0];
        double to_lens[3] = {c[0] - cam->position[0], c[1] - cam->position[1],
                             c[2] - cam->position[2]};
        if (!(sqrt(felds_dot3(to_lens, to_lens)) > 1.05 * R) ||
            felds_camera_sphere(cam, c, R, &im) != 0)
            return; /* a probe at the lens or beside it is not drawn */
        fs->seg[end][0] = im.area_u, fs->seg[end][1] = im.area_v;
        fs->r_in = fmin(fs->r_in, im.r_min), fs->r_out = fmax(fs->r_out, im.r_max);
        u0 = fmin(u0, im.area_u), u1 = fmax(u1, im.area_u);
        v0 = fmin(v0, im.area_v), v1 = fmax(v1, im.area_v);
    }
    fs->r_in -= 1.5, fs->r_out += 1.5;
    clip_box(vw, u0 - fs->r_out, u1 + fs->r_out, v0 - fs->r_out, v1 + fs->r_out, &fs->su0,
             &fs->su1, &fs->sv0, &fs->sv1);
    fs->sphere = fs->su0 <= fs->su1 && fs->sv0 <= fs->sv1;
}

static void plan_tether(const struct felds_render_view *vw, const struct felds_scene *sc,
                        struct frame_state *fs)
{
    const double *c = fs->centre[SAMPLES / 2], *an = sc->anchor;
    double d[3] = {an[0] - c[0], an[1] - c[1], an[2] - c[2]}, len = sqrt(felds_dot3(d, d));
    if (!sc->tether || !(len > sc->probe_radius))
        return;
    double u0 = INFINITY, u1 = -INFINITY, v0 = INFINITY, v1 = -INFINITY;
    for (int k = 0; k < 3; k++) {
        fs->tether_a[k] = c[k] + sc->probe_radius * d[k] / len;
        fs->tether_b[k] = an[k];
    }
    for (int i = 0; i <= 16; i++) { /* the lens bends the line: its box from points along it */
        double p[3], uv[2];
        for (int k = 0; k < 3; k++)
            p[k] = fs->tether_a[k] + (fs->tether_b[k] - fs->tether_a[k]) * i / 16.0;
        if (!(felds_camera_project(&vw->cam, p, uv) > 0))
            return;
        u0 = fmin(u0, uv[0]), u1 = fmax(u1, uv[0]), v0 = fmin(v0, uv[1]), v1 = fmax(v1, uv[1]);
    }
    clip_box(vw, u0 - 3, u1 + 3, v0 - 3, v1 + 3, &fs->tu0, &fs->tu1, &fs->tv0, &fs->tv1);
    fs->tether = fs->tu0 <= fs->tu1 && fs->tv0 <= fs->tv1;
}

static void plan_flash(const struct felds_render_view *vw, const struct felds_scene *sc,
                       struct frame_state *fs)
{
    if (!sc->has_flash)
        return;
    double open = fs->t - 0.5 * fs->exposure, close = fs->t + 0.5 * fs->exposure;
    double on = fmin(close, sc->flash.time + sc->flash.duration) - fmax(open, sc->flash.time);
    double depth = felds_camera_project(&vw->cam, sc->flash.position, fs->flash_uv);
    if (!(on > 0) || !(depth > 0))
        return;
    fs->flash_on = on / fs->exposure;
    fs->flash_sigma = fmax(0.8, vw->cam.fx * FLASH_RADIUS / depth);
}

static void plan_frame(const struct felds_render_view *vw, const struct felds_scene *sc, long frame,
                       struct frame_state *fs)
{
    memset(fs, 0, sizeof *fs);
    fs->t = vw->cam.start + frame / vw->cam.fps;
    fs->exposure = vw->cam.exposure;
    for (int k = 0; k < SAMPLES; k++)
        felds_scene_probe(sc, fs->t + fs->exposure * ((k + 0.5) / SAMPLES - 0.5), fs->centre[k]);
    plan_sphere(vw, sc, fs);
    plan_tether(vw, sc, fs);
    plan_flash(vw, sc, fs);
}

/* The distance from ray (o, d unit) to segment [a, b], and the ray's length to there. */
static double ray_segment(const double o[3], const double d[3], const double a[3],
                          const double b[3], double *along)
{
    double e[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]}, w[3] = {a[0] - o[0], a[1] - o[1],
                                                                     a[2] - o[2]};
    double ee = felds_dot3(e, e), de = felds_dot3(d, e), dw = felds_dot3(d, w), ew = felds_dot3(e, w);
    double den = ee - de * de, s = den > 1e-18 ? (de * dw - ew) / den : 0;
    s = fmin(1, fmax(0, s));
    double p[3] = {a[0] + s * e[0], a[1] + s * e[1], a[2] + s * e[2]};
    double t = felds_dot3(d, p) - felds_dot3(d, o), q[3];
    for (int k = 0; k < 3; k++)
        q[k] = o[k] + t * d[k] - p[k];
    *along = t;
    return sqrt(felds_dot3(q, q));
}

static void draw_tether(const struct felds_render_view *vw, const struct frame_state *fs, int v,
                        float *row)
{
    if (!fs->tether || v < fs->tv0 || v > fs->tv1)
        return;
    const double *o = vw->cam.position;
    double pixel_angle = 1.0 / vw->cam.fx;
    for (int u = fs->tu0; u <= fs->tu1; u++) {
        double d[3], along;
        pixel_ray(vw, u, v, 0, 0, d);
        double n = sqrt(felds_dot3(d, d));
        d[0] /= n, d[1] /= n, d[2] /= n;
        double dist = ray_segment(o, d, fs->tether_a, fs->tether_b, &along);
        if (!(along > 0))
            continue;
        double fp = pixel_angle * along, hw = TETHER_HALF_WIDTH;
        double cover = (fmin(hw, dist + 0.5 * fp) - fmax(-hw, dist - 0.5 * fp)) / fp;
        if (cover > 0)
            row[u] = (float)(row[u] * (1 - cover) + TETHER_DN * cover);
    }
}

/* The probe's shade where ray (o, d) meets it at sample k, or -1 where it misses. */
static double probe_sample(const struct felds_scene *sc, const struct frame_state *fs, int k,
                           const double o[3], const double d[3])
{
    const double *c = fs->centre[k];
    double R = sc->probe_radius, oc[3] = {o[0] - c[0], o[1] - c[1], o[2] - c[2]};
    double a = felds_dot3(d, d), b = felds_dot3(d, oc), cc = felds_dot3(oc, oc) - R * R, disc = b * b - a * cc;
    if (disc < 0)
        return -1;
    double t = (-b - sqrt(disc)) / a;
    if (!(t > 0))
        return -1;
    double n[3], view[3], len = sqrt(a), half[3];
    for (int i = 0; i < 3; i++) {
        n[i] = (o[i] + t * d[i] - c[i]) / R;
        view[i] = -d[i] / len;
        half[i] = view[i] + light[i];
    }
    double hl = sqrt(felds_dot3(half, half)), diffuse = fmax(0, felds_dot3(n, light));
    double h = hl > 0 ? fmax(0, felds_dot3(n, half) / hl) : 0, h2 = h * h, h4 = h2 * h2, h8 = h4 * h4;
    double spec = h8 * h8 * h8 * h8 * h8; /* the highlight: h^40 */
    return 25 + 170 * diffuse + 55 * spec;
}

static double dist_to_segment(double u, double v, const double a[2], const double b[2])
{
    double ex = b[0] - a[0], ey = b[1] - a[1], l2 = ex * ex + ey * ey;
    double s = l2 > 0 ? fmin(1, fmax(0, ((u - a[0]) * ex + (v - a[1]) * ey) / l2)) : 0;
    return hypot(u - a[0] - s * ex, v - a[1] - s * ey);
}

static double seg_length(const struct frame_state *fs)
{
    return hypot(fs->seg[1][0] - fs->seg[0][0], fs->seg[1][1] - fs->seg[0][1]);
}

static void draw_probe(const struct felds_render_view *vw, const struct felds_scene *sc,
                       const struct frame_state *fs, int v, float *row)
{
    if (!fs->sphere || v < fs->sv0 || v > fs->sv1)
        return;
    const double *o = vw->cam.position;
    for (int u = fs->su0; u <= fs->su1; u++) {
        double dist = dist_to_segment(u, v, fs->seg[0], fs->seg[1]);
        if (dist > fs->r_out)
            continue;
        /* Inside the image at every instant: four samples shade it; at the edge, sixteen. The
         * segment's ends are the image's at the first and last instants: a pixel within r_in
         * of the segment is inside at every instant only when the segment is short. */
        int step = dist < fs->r_in - seg_length(fs) ? 2 : 1, n = 0;
        double sum = 0;
        for (int i = 0; i < 4; i += step)
            for (int j = 0; j < 4; j += step) {
                double d[3];
                int k = 4 * i + j, instant = (7 * k) % SAMPLES;
                pixel_ray(vw, u, v, (i + 0.5 * step) / 4 - 0.5, (j + 0.5 * step) / 4 - 0.5, d);
                double s = probe_sample(sc, fs, instant, o, d);
                sum += s >= 0 ? s : row[u];
                n++;
            }
        row[u] = (float)(sum / n);
    }
}

static void draw_flash(const struct frame_state *fs, int v, float *row, int w)
{
    if (!(fs->flash_on > 0))
        return;
    double glow = FLASH_GLOW_DN * fs->flash_on, dv = v - fs->flash_uv[1];
    double s2 = 2 * fs->flash_sigma * fs->flash_sigma, reach = 4 * fs->flash_sigma;
    for (int u = 0; u < w; u++)
        row[u] += (float)glow;
    if (fabs(dv) > reach)
        return;
    int u0 = (int)fmax(0, floor(fs->flash_uv[0] - reach)),
        u1 = (int)fmin(w - 1, ceil(fs->flash_uv[0] + reach));
    for (int u = u0; u <= u1; u++) {
        double du = u - fs->flash_uv[0];
        row[u] += (float)(FLASH_SPOT_DN * fs->flash_on * exp(-(du * du + dv * dv) / s2));
    }
}

/* Shot and read noise, then 8 bits. The normal deviate is Irwin-Hall's sum of four uniforms
 * (cut at 3.5 sigma), from the pixel's own hash. */
static void expose(const float *sigma, uint64_t key, const float *row, unsigned char *out, int w)
{
    for (int u = 0; u < w; u++) {
        uint64_t h = mix64(key + (uint64_t)u);
        double g = ((double)(h & 0xffff) + (double)((h >> 16) & 0xffff) +
                    (double)((h >> 32) & 0xffff) + (double)(h >> 48)) *
                       (1.0 / 65536) -
                   2.0;
        double s = row[u] > 0 ? row[u] : 0; /* (not fmax: a call per pixel) */
        double x = s + sigma[s < 255 ? (int)s : 255] * g;
        out[u] = (unsigned char)(x <= 0 ? 0 : x >= 255 ? 255 : (int)(x + 0.5));
    }
}

int felds_render_frame(const struct felds_render_view *view, const struct felds_scene *scene,
                       int camera_index, long frame, unsigned char *pixels,
                       struct felds_error *err)
{
    float *row = malloc(sizeof(float) * (size_t)view->w);
    if (!row)
        return felds_error_set(err, FELDS_ERR_NOMEM, "out of memory for a frame");
    struct frame_state fs;
    plan_frame(view, scene, frame, &fs);
    uint64_t base = mix64(scene->seed ^ mix64(((uint64_t)camera_index << 40) ^ (uint64_t)frame));
    /* The noise's rms by the signal's whole DN (shot noise varies little within one), times
     * sqrt(3) for the Irwin-Hall deviate's variance of 1/3. */
    float sigma[256];
    for (int k = 0; k < 256; k++)
        sigma[k] = (float)(1.7320508075688772 *
                           sqrt((k + 0.5) / view->cam.gain + view->cam.read_noise * view->cam.read_noise));
    for (int v = 0; v < view->h; v++) {
        memcpy(row, view->still + (size_t)v * view->w, sizeof(float) * (size_t)view->w);
        draw_tether(view, &fs, v, row);
        draw_probe(view, scene, &fs, v, row);
        draw_flash(&fs, v, row, view->w);
        expose(sigma, base + (uint64_t)v * (uint64_t)view->w, row, pixels + (size_t)v * view->w,
               view->w);
    }
    free(row);
    return FELDS_OK;
}
