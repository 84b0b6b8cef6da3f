/* felds — a recorded drop analysed, and a campaign's report (felds/report.h; docs/report.md). */
#define _POSIX_C_SOURCE 200809L
#include "felds/report.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "felds/calib.h"
#include "felds/camera.h"
#include "felds/contour.h"
#include "felds/felds.h"
#include "felds/flight.h"
#include "felds/media.h"
#include "felds/output.h"
#include "felds/plot.h"
#include "felds/recordings.h"
#include "felds/sec.h"
#include "felds/track.h"

#define HELD_AT_FACE 5e-3 /* m: a path that ends this close to the face docked */

/* ---- the load cells ------------------------------------------------------------------------- */

static int analyse_cells(const struct felds_config *cfg, const char *path,
                         struct felds_drop_analysis *out, struct felds_error *err)
{
    if (!path[0])
        return FELDS_OK;
    struct felds_cell_chain chain;
    struct felds_loadcell_recording rec = {0};
    struct felds_loadcell_options opt;
    felds_loadcell_options_default(&opt);
    opt.probe_mass = cfg->probe.mass;
    opt.cell_stiffness = cfg->sec.load_cells.stiffness;
    int st = felds_cell_chain_from_config(cfg, &chain, err);
    if (st == FELDS_OK)
        st = felds_loadcell_read(path, NULL, &rec, err);
    if (st == FELDS_OK)
        st = felds_loadcell_to_newtons(&rec, chain.full_scale / cfg->load_cells.amplifier_range,
                                       err);
    if (st == FELDS_OK && (st = felds_loadcell_analyse(&rec, &opt, &out->cells, err)) == FELDS_OK) {
        const struct felds_loadcell_analysis *a = &out->cells;
        out->has_cells = 1;
        out->cells_start = rec.t[0], out->cells_samples = rec.n;
        out->t_release = a->release.found ? a->release.t : NAN;
        out->t_impact = a->impact.found ? a->impact.t : NAN;
        out->impact_speed_cells = a->energy.found && a->impact.found ? a->energy.impact_speed
                                                                      : NAN;
    }
    if (st != FELDS_OK && err && !err->source[0])
        felds_error_locate(err, path, 0, NULL);
    felds_loadcell_recording_free(&rec);
    return st;
}

/* ---- the cameras ---------------------------------------------------------------------------- */

/* The camera from its target (a CSV), or its calibration as a camera.yaml (.yaml, .yml). */
static int calibrated(const struct felds_camera *c, const char *path,
                      struct felds_camera_spec *cam, double *rms, struct felds_error *err)
{
    *rms = NAN;
    memset(cam, 0, sizeof *cam);
    const char *dot = strrchr(path, '.');
    if (dot && (strcmp(dot, ".yaml") == 0 || strcmp(dot, ".yml") == 0))
        return felds_camera_read_yaml(path, cam, err);
    struct felds_calib_point *points = NULL;
    int n = 0;
    struct felds_calib_result r;
    int st = felds_calib_points_read(path, &points, &n, err);
    if (st == FELDS_OK)
        st = felds_calibrate(points, n, c->width, c->height, FELDS_LENS_K1K2, cam, &r, err);
    if (st == FELDS_OK)
        *rms = r.rms_px;
    else if (err && !err->source[0])
        felds_error_locate(err, path, 0, NULL);
    free(points);
    return st;
}

/* The radii the probe can have in this camera, from the nearest and farthest points of
 * its flight along the axis. */
static void probe_radii(const struct felds_config *cfg, const struct felds_camera_spec *cam,
                        struct felds_detect_options *opt)
{
    const double R = cfg->probe.radius, top = cfg->gun.distance + 2 * R;
    double near = INFINITY, far = 0;
    for (int i = 0; i <= 20; i++) {
        const double *c = cam->position, z = R + (top - R) * i / 20.0;
        double d = sqrt(c[0] * c[0] + c[1] * c[1] + (z - c[2]) * (z - c[2]));
        near = fmin(near, d), far = fmax(far, d);
    }
    double limit = 0.45 * (cam->width < cam->height ? cam->width : cam->height);
    opt->r_min = fmax(2.5, 0.7 * cam->fx * R / far);
    opt->r_max = fmin(limit, fmax(opt->r_min + 2, 1.3 * cam->fx * R / fmax(near - R, R)));
}

/* The probe in every frame, and each frame's mean for the flash. */
struct footage {
    struct felds_detection *det;
    long n, frames;
    double *level, *t;
    int height;   /* the frames' rows */
    double *rows; /* frames x height, each row's mean (a rolling shutter's; NULL else) */
};

static void footage_free(struct footage *f)
{
    free(f->det), free(f->level), free(f->t), free(f->rows);
    memset(f, 0, sizeof *f);
}

static int grow(void **p, long *cap, long need, size_t size)
{
    if (need <= *cap)
        return FELDS_OK;
    long c = *cap ? 2 * *cap : 1024;
    while (c < need)
        c *= 2;
    void *q = realloc(*p, (size_t)c * size);
    if (!q)
        return FELDS_ERR_NOMEM;
    *p = q, *cap = c;
    return FELDS_OK;
}

#define IDLE_STRIDE 8 /* frames: while the probe is away, one in this many is searched */

static int add_detection(struct footage *f, long *cap, long frame, double t,
                         const struct felds_circle *c)
{
    if (grow((void **)&f->det, cap, f->n + 1, sizeof *f->det))
        return FELDS_ERR_NOMEM;
    f->det[f->n++] = (struct felds_detection){frame, t, c->u, c->v, c->radius, c->score};
    return FELDS_OK;
}

static int by_frame(const void *a, const void *b)
{
    const struct felds_detection *x = a, *y = b;
    return (x->frame > y->frame) - (x->frame < y->frame);
}

/* A clip's frames kept for going back: the probe found after frames that were not searched
 * is looked for in them, backwards, until it is gone. */
struct recent {
    unsigned char *px;
    double t[IDLE_STRIDE];
    long frame[IDLE_STRIDE];
    int count;
    size_t size;
};

static int backfill(const struct recent *r, const struct felds_detect_options *opt, int width,
                    int height, struct footage *f, long *cap, struct felds_error *err)
{
    for (int k = r->count - 1; k >= 0; k--) {
        struct felds_circle c;
        int hit = felds_detect_circle(r->px + (size_t)k * r->size, width, height, opt, &c, err);
        if (hit <= 0)
            return hit;
        if (add_detection(f, cap, r->frame[k], r->t[k], &c) != FELDS_OK)
            return felds_error_set(err, FELDS_ERR_NOMEM, "out of memory");
    }
    return FELDS_OK;
}

/* The probe in every frame (tracked while it is in sight; while it is not, one frame in
 * IDLE_STRIDE searched, and the ones between looked at once it is found), and each frame's
 * mean for the flash. */
static int film(const char *media, double fps, int rolling,
                const struct felds_detect_options *opt, struct footage *f,
                struct felds_error *err)
{
    struct felds_frames *frames;
    struct felds_video_info info;
    int st = felds_frames_open(media, fps, 0.0, &frames, &info, err);
    if (st != FELDS_OK)
        return st;
    struct felds_tracker tr;
    felds_tracker_init(&tr, opt);
    struct recent recent = {NULL, {0}, {0}, 0, (size_t)info.width * (size_t)info.height};
    recent.px = malloc(recent.size * IDLE_STRIDE);
    long level_cap = 0, det_cap = 0, rows_cap = 0;
    f->height = info.height;
    const unsigned char *px;
    double t;
    int got = 0;
    if (!recent.px)
        st = felds_error_set(err, FELDS_ERR_NOMEM, "out of memory");
    while (st == FELDS_OK && (got = felds_frames_next(frames, &px, &t, err)) == 1) {
        long t_cap = level_cap, k = f->frames++;
        if (grow((void **)&f->level, &level_cap, f->frames, sizeof *f->level) ||
            grow((void **)&f->t, &t_cap, f->frames, sizeof *f->t) ||
            (rolling && grow((void **)&f->rows, &rows_cap, f->frames,
                             sizeof *f->rows * (size_t)info.height))) {
            st = felds_error_set(err, FELDS_ERR_NOMEM, "out of memory");
            break;
        }
        if (rolling)
            felds_frame_rows(px, info.width, info.height, f->rows + (size_t)k * info.height);
        f->level[k] = felds_frame_mean(px, info.width, info.height), f->t[k] = t;
        if (tr.have == 0 && k % IDLE_STRIDE != 0 && recent.count < IDLE_STRIDE) {
            memcpy(recent.px + recent.size * (size_t)recent.count, px, recent.size);
            recent.t[recent.count] = t, recent.frame[recent.count++] = k;
            continue;
        }
        struct felds_circle circle;
        int was_idle = tr.have == 0, hit = felds_tracker_frame(&tr, px, info.width, info.height,
                                                                t, &circle, err);
        if (hit < 0) {
            st = hit;
        } else if (hit) {
            if (was_idle)
                st = backfill(&recent, opt, info.width, info.height, f, &det_cap, err);
            if (st == FELDS_OK && add_detection(f, &det_cap, k, t, &circle) != FELDS_OK)
                st = felds_error_set(err, FELDS_ERR_NOMEM, "out of memory");
        }
        recent.count = 0;
    }
    if (st == FELDS_OK && got < 0)
        st = got;
    felds_frames_close(frames);
    free(recent.px);
    if (st == FELDS_OK && f->n > 1)
        qsort(f->det, (size_t)f->n, sizeof *f->det, by_frame);
    return st;
}

/* One camera: calibrated, filmed, put on the recording's clock by its flash or the offset
 * given; left out with the reason when it cannot be. */
static int analyse_camera(const struct felds_config *cfg, int index,
                          const struct felds_recorded_camera *rc, struct felds_camera_spec *cam,
                          struct footage *f, struct felds_drop_camera *info,
                          struct felds_error *err)
{
    const struct felds_camera *c = &cfg->cameras[index];
    memset(info, 0, sizeof *info);
    snprintf(info->name, sizeof info->name, "%s", c->name);
    info->offset = NAN;
    if (!rc->clip[0]) {
        snprintf(info->left_out, sizeof info->left_out, "no clip");
        return FELDS_OK;
    }
    if (!rc->calibration[0]) {
        snprintf(info->left_out, sizeof info->left_out,
                 "no calibration (a target or a camera.yaml)");
        return FELDS_OK;
    }
    int st = calibrated(c, rc->calibration, cam, &info->calibration_rms_px, err);
    if (st != FELDS_OK)
        return st;
    struct felds_detect_options opt;
    felds_detect_options_default(&opt);
    probe_radii(cfg, cam, &opt);
    const int rolling = c->readout > 0 && c->height > 1;
    if ((st = film(rc->clip, rc->fps > 0 ? rc->fps : c->fps, rolling, &opt, f, err)) != FELDS_OK)
        return st;
    info->frames = f->frames, info->detected = f->n;
    struct felds_flash_found fl;
    info->flash_found = f->frames >= 3 &&
                        felds_flash_find(f->level, f->t, f->frames, c->exposure, &fl, NULL) ==
                            FELDS_OK && fl.found;
    if (rolling) { /* the rows' own times: the flash's onset from them, each probe's row's */
        if (info->flash_found && c->exposure > 0)
            felds_flash_rows(f->rows, f->frames, f->height, c->readout, c->exposure,
                             f->t[1] - f->t[0], &fl, NULL);
        for (long i = 0; i < f->n; i++)
            f->det[i].t += c->readout * f->det[i].v / (f->height - 1);
    }
    if (!isnan(rc->clock_offset)) { /* given: it holds, the flash or not */
        info->clock_given = 1;
        info->offset = rc->clock_offset, info->flash_sigma = rc->clock_sigma;
    } else if (info->flash_found) {
        info->offset = cfg->flash.time - fl.onset, info->flash_sigma = fl.sigma;
    } else {
        snprintf(info->left_out, sizeof info->left_out,
                 "no flash in the clip and no clock_offset given");
        return FELDS_OK;
    }
    for (long i = 0; i < f->n; i++)
        f->det[i].t += info->offset;
    info->used = f->n >= 2;
    if (!info->used)
        snprintf(info->left_out, sizeof info->left_out, "the probe found in %ld frames", f->n);
    return FELDS_OK;
}

/* Every camera, each on a thread of its own (decoding and tracking a clip is sequential);
 * the first camera's error, in the experiment's order, is the one reported. */
static int analyse_cameras(const struct felds_config *cfg, const struct felds_recordings *rec,
                           struct felds_camera_spec *cams, struct footage *f,
                           struct felds_drop_camera *info, struct felds_error *err)
{
    int status[FELDS_MAX_CAMERAS];
    struct felds_error errs[FELDS_MAX_CAMERAS];
#pragma omp parallel for schedule(dynamic, 1)
    for (int i = 0; i < cfg->n_cameras; i++) {
        felds_error_clear(&errs[i]);
        status[i] = analyse_camera(cfg, i, &rec->cameras[i], &cams[i], &f[i], &info[i], &errs[i]);
    }
    for (int i = 0; i < cfg->n_cameras; i++)
        if (status[i] != FELDS_OK) {
            if (err)
                *err = errs[i];
            return status[i];
        }
    return FELDS_OK;
}

/* ---- the drop ------------------------------------------------------------------------------- */

static int triangulate(const struct felds_camera_spec *cams, struct footage *f,
                       const struct felds_drop_camera *info, int ncams, double sigma_px,
                       double radius, struct felds_drop_analysis *out, struct felds_error *err)
{
    const struct felds_detection *det[FELDS_MAX_CAMERAS];
    struct felds_camera_spec used[FELDS_MAX_CAMERAS];
    long counts[FELDS_MAX_CAMERAS];
    int k = 0;
    for (int i = 0; i < ncams; i++)
        if (info[i].used)
            used[k] = cams[i], det[k] = f[i].det, counts[k++] = f[i].n;
    if (k < 2)
        return FELDS_OK;
    struct felds_track_point *p = NULL;
    long n = 0;
    int st = felds_triangulate_tracks(used, det, counts, k, sigma_px, radius, &p, &n, err);
    if (st == FELDS_OK && n > 0) {
        out->t = malloc(sizeof *out->t * (size_t)n);
        out->xyz = malloc(sizeof *out->xyz * 3 * (size_t)n);
        if (!out->t || !out->xyz)
            st = felds_error_set(err, FELDS_ERR_NOMEM, "out of memory");
        for (long i = 0; st == FELDS_OK && i < n; i++) {
            out->t[i] = p[i].t;
            memcpy(out->xyz + 3 * i, p[i].X, sizeof p[i].X);
        }
        if (st == FELDS_OK)
            out->points = n;
    }
    free(p);
    return st;
}

/* The fit's options: the values asked for (by default scale, friction and speed; a jammed
 * drop's friction, speed and jam start) less those the path could not pin down. */
static struct felds_fit_options fit_options(const struct felds_config *cfg,
                                            const struct felds_drop_analysis_options *o,
                                            const struct felds_drop_analysis *a)
{
    unsigned free_ = o->free;
    if (!free_)
        free_ = cfg->tether.jam.active == 1
                    ? 1u << FELDS_FIT_FRICTION | 1u << FELDS_FIT_SPEED | 1u << FELDS_FIT_JAM_START
                    : 1u << FELDS_FIT_SCALE | 1u << FELDS_FIT_FRICTION | 1u << FELDS_FIT_SPEED;
    struct felds_fit_options fo = {.free = free_ & ~a->fixed, .launch_time = a->t_release,
                                   .t_first = NAN, .t_last = NAN};
    if (isnan(fo.launch_time))
        fo.launch_time = a->t[0];
    return fo;
}

/* The flight f (the drop's, off the axis) fitted to the path. */
static int fit_flight(const struct felds_config *cfg, const struct felds_drop_analysis_options *o,
                      const struct felds_flight *f, struct felds_drop_analysis *out,
                      struct felds_error *err)
{
    struct felds_fit_options fo = fit_options(cfg, o, out);
    int st = FELDS_OK;
    /* what the path cannot pin down is fixed at the experiment's value, and the rest fitted
     * again: a value that runs away drags the others with it */
    for (int pass = 0; pass < 3 && fo.free; pass++) {
        felds_fit_result_free(&out->fit);
        st = felds_fit_flight(f, out->t, out->xyz, out->points, &fo, &out->fit, err);
        if (st != FELDS_OK)
            break;
        unsigned lost = 0;
        for (int i = 0; i < out->fit.count; i++)
            if (!out->fit.values[i].identifiable)
                lost |= 1u << out->fit.values[i].kind;
        if (!lost || lost == fo.free)
            break;
        fo.free &= ~lost, out->fixed |= lost;
    }
    if (st == FELDS_ERR_INVALID) /* too short a path to fit: the drop is still reported */
        return FELDS_OK;
    out->fitted = st == FELDS_OK;
    return st;
}

/* The cameras' clocks in the fitted values: each camera's clock is set by the flash to
 * within flash_sigma (a GoPro's 10 ms frames to some 2 ms), and a clock that is off moves
 * its part of the path along it. Each camera's clock is moved by its sigma, the path
 * triangulated and fitted again, and the values' changes added to their errors in
 * quadrature (as clock_error). */
static int clock_errors(const struct felds_config *cfg, const struct felds_drop_analysis_options *o,
                        const struct felds_flight *flight, const struct felds_camera_spec *cams,
                        struct footage *f, double sigma_px, struct felds_drop_analysis *out,
                        struct felds_error *err)
{
    const int n = out->fit.count;
    double *sum = calloc((size_t)n, sizeof *sum);
    if (!sum)
        return felds_error_set(err, FELDS_ERR_NOMEM, "out of memory");
    struct felds_fit_options fo = fit_options(cfg, o, out);
    int st = FELDS_OK;
    for (int c = 0; st == FELDS_OK && c < cfg->n_cameras; c++) {
        double shift = out->cameras[c].flash_sigma;
        if (!out->cameras[c].used || !(shift > 0))
            continue;
        for (long i = 0; i < f[c].n; i++)
            f[c].det[i].t += shift;
        struct felds_drop_analysis moved = {0};
        st = triangulate(cams, f, out->cameras, cfg->n_cameras, sigma_px, cfg->probe.radius,
                         &moved, err);
        struct felds_fit_result r = {0};
        if (st == FELDS_OK && moved.points >= 8 &&
            (st = felds_fit_flight(flight, moved.t, moved.xyz, moved.points, &fo, &r, err)) ==
                FELDS_OK)
            for (int k = 0; k < n && k < r.count; k++)
                sum[k] += pow(r.values[k].value - out->fit.values[k].value, 2);
        felds_fit_result_free(&r);
        free(moved.t), free(moved.xyz);
        for (long i = 0; i < f[c].n; i++)
            f[c].det[i].t -= shift;
    }
    for (int k = 0; st == FELDS_OK && k < n; k++) {
        struct felds_fit_value *v = &out->fit.values[k];
        v->clock_error = sqrt(sum[k]);
        v->error = hypot(v->error, v->clock_error);
    }
    free(sum);
    return st == FELDS_ERR_INVALID ? FELDS_OK : st; /* a moved path too short to fit */
}

/* Docked: the cells saw the impact, and the probe is held at the face where the cameras saw
 * the end (a path that ends before the impact leaves it to the cells). Without the cells a
 * path held at the face docked, and one that ends away from it cannot tell: a camera may have
 * stopped filming before the end (-1, unknown). */
static int docked(const struct felds_config *cfg, const struct felds_drop_analysis *a)
{
    int held = a->points && a->xyz[3 * (a->points - 1) + 2] - cfg->probe.radius < HELD_AT_FACE;
    if (!a->has_cells)
        return held ? 1 : -1;
    if (isnan(a->t_impact))
        return 0;
    return !a->points || a->t[a->points - 1] < a->t_impact || held;
}

int felds_drop_analyse(const struct felds_config *cfg, const char *recordings,
                       const struct felds_drop_analysis_options *opt,
                       struct felds_drop_analysis *out, struct felds_error *err)
{
    memset(out, 0, sizeof *out);
    out->t_release = out->t_impact = out->impact_speed_cells = NAN;
    static const struct felds_drop_analysis_options none = {0};
    if (!opt)
        opt = &none;
    struct felds_recordings *rec = malloc(sizeof *rec);
    int st = rec ? felds_recordings_find(cfg, recordings, rec, err)
                 : felds_error_set(err, FELDS_ERR_NOMEM, "out of memory");
    if (st == FELDS_OK)
        st = analyse_cells(cfg, rec->loadcells, out, err);
    struct felds_camera_spec cams[FELDS_MAX_CAMERAS];
    struct footage f[FELDS_MAX_CAMERAS];
    memset(f, 0, sizeof f);
    out->ncameras = cfg->n_cameras;
    if (st == FELDS_OK)
        st = analyse_cameras(cfg, rec, cams, f, out->cameras, err);
    free(rec);
    int seen = 0;
    for (int i = 0; i < cfg->n_cameras; i++)
        seen += out->cameras[i].frames > 0;
    if (st == FELDS_OK && !out->has_cells && !seen)
        st = felds_error_set(err, FELDS_ERR_NOFILE, "%s: no load cells and no camera's "
                             "recording there", recordings);
    const double sigma_px = opt->sigma_px > 0 ? opt->sigma_px : 0.3;
    if (st == FELDS_OK)
        st = triangulate(cams, f, out->cameras, cfg->n_cameras, sigma_px, cfg->probe.radius, out,
                         err);
    if (st == FELDS_OK && out->points >= 8)
        st = felds_path_bend(out->xyz, out->points, FELDS_BEND_MIN_LATERAL, &out->bend, err);
    /* the fit's flights and the model's one share the magnet's force table (the FEM's, when
     * the cache is off or cold) */
    struct felds_flight_shared *shared = NULL;
    if (st == FELDS_OK)
        st = felds_flight_shared_create(&shared, err);
    struct felds_flight model;
    if (st == FELDS_OK && out->points >= 8 &&
        (st = felds_flight_from_config_off_axis(cfg, shared, &model, err)) == FELDS_OK) {
        st = fit_flight(cfg, opt, &model, out, err);
        if (st == FELDS_OK && out->fitted)
            st = clock_errors(cfg, opt, &model, cams, f, sigma_px, out, err);
        felds_flight_free(&model);
    }
    for (int i = 0; i < cfg->n_cameras; i++)
        footage_free(&f[i]);
    if (st == FELDS_OK)
        st = felds_drop_simulate(cfg, NULL, shared, 1e-3, NULL, &out->simulated, err);
    felds_flight_shared_free(shared);
    if (st != FELDS_OK) {
        felds_drop_analysis_free(out);
        return st;
    }
    out->docked = docked(cfg, out);
    return FELDS_OK;
}

void felds_drop_analysis_free(struct felds_drop_analysis *a)
{
    if (a->has_cells)
        felds_loadcell_analysis_free(&a->cells);
    felds_fit_result_free(&a->fit);
    free(a->t), free(a->xyz);
    memset(a, 0, sizeof *a);
}

/* ---- the report ----------------------------------------------------------------------------- */

static const char *const result_columns[] = {
    "drop_index",      "compression_m",     "distance_m",     "misalignment_rad",
    "release",         "jammed",            "recorded_docked", "docked",
    "t_release_s",     "t_impact_s",        "impact_speed_cells_m_s", "launch_speed_m_s",
    "launch_speed_err_m_s", "scale",        "scale_err",      "friction_N",
    "friction_err_N",  "impact_speed_fit_m_s", "bend_height_m", "points",
    "cameras",         "simulated_docked",  "simulated_launch_speed_m_s",
    "simulated_impact_speed_m_s"};
enum { RESULT_COLUMNS = sizeof result_columns / sizeof *result_columns };

static void result_row(const struct felds_drop *d, int index, const struct felds_drop_analysis *a,
                       double *row)
{
    int cams = 0;
    for (int i = 0; i < a->ncameras; i++)
        cams += a->cameras[i].used;
    /* each value and its error apart: an initializer's expressions are not evaluated in order */
    double speed_err, scale_err, friction_err;
    double speed = felds_fit_value_of(&a->fit, FELDS_FIT_SPEED, &speed_err);
    double scale = felds_fit_value_of(&a->fit, FELDS_FIT_SCALE, &scale_err);
    double friction = felds_fit_value_of(&a->fit, FELDS_FIT_FRICTION, &friction_err);
    double v[RESULT_COLUMNS] = {
        index + 1, d->compression, d->distance, d->misalignment, d->release,
        d->jammed == 1, d->docked < 0 ? NAN : d->docked, a->docked < 0 ? NAN : a->docked,
        a->t_release, a->t_impact, a->impact_speed_cells, speed, speed_err, scale, scale_err,
        friction, friction_err, a->fitted ? a->fit.flight.impact_speed : NAN,
        a->bend.found ? a->bend.height : NAN, (double)a->points, cams,
        a->simulated.flight.outcome == FELDS_DOCKED, a->simulated.flight.launch_speed,
        a->simulated.flight.impact_speed};
    memcpy(row, v, sizeof v);
}

static int write_figure(const struct felds_plot *p, const char *dir, const char *name,
                        struct felds_error *err)
{
    char path[FELDS_PATH_MAX];
    int st = felds_output_join(path, sizeof path, dir, name, err);
    return st == FELDS_OK ? felds_plot_write(p, path, err) : st;
}

/* The cells' summed force against time (cells.csv, cells.png), the release and impact
 * marked. */
static int cells_files(const struct felds_drop_analysis *a, const char *dir,
                       struct felds_error *err)
{
    const long n = a->cells_samples;
    double *rows = malloc(sizeof *rows * 2 * (size_t)n), *t = malloc(sizeof *t * (size_t)n);
    if (!rows || !t) {
        free(rows), free(t);
        return felds_error_set(err, FELDS_ERR_NOMEM, "out of memory");
    }
    for (long i = 0; i < n; i++) {
        t[i] = a->cells_start + i / a->cells.rate;
        rows[2 * i] = t[i], rows[2 * i + 1] = a->cells.sum[i];
    }
    static const char *const cols[] = {"t_s", "force_N"};
    char path[FELDS_PATH_MAX];
    int st = felds_output_join(path, sizeof path, dir, "cells.csv", err);
    if (st == FELDS_OK)
        st = felds_csv_write(path, cols, 2, (int)n, rows, err);
    double marks[2];
    int nmarks = 0;
    if (!isnan(a->t_release))
        marks[nmarks++] = a->t_release;
    if (!isnan(a->t_impact))
        marks[nmarks++] = a->t_impact;
    struct felds_plot_series s = {t, a->cells.sum, (int)n, "the cells' force", 0};
    struct felds_plot p = {.title = "Load cells: the sum of the cells' forces (release, impact)",
                           .xlabel = "time (s)",
                           .ylabel = "N",
                           .series = &s,
                           .nseries = 1,
                           .markers = marks,
                           .nmarkers = nmarks};
    if (st == FELDS_OK)
        st = write_figure(&p, dir, "cells.png", err);
    free(rows), free(t);
    return st;
}

static int drop_files(const struct felds_drop_analysis *a, const char *dir,
                      struct felds_error *err)
{
    int st = felds_output_mkdir(dir, err);
    char path[FELDS_PATH_MAX];
    if (st == FELDS_OK && a->points > 0) {
        double *rows = malloc(sizeof *rows * 4 * (size_t)a->points);
        if (!rows)
            return felds_error_set(err, FELDS_ERR_NOMEM, "out of memory");
        for (long i = 0; i < a->points; i++) {
            rows[4 * i] = a->t[i];
            memcpy(rows + 4 * i + 1, a->xyz + 3 * i, 3 * sizeof *rows);
        }
        static const char *const cols[] = {"t_s", "x_m", "y_m", "z_m"};
        if ((st = felds_output_join(path, sizeof path, dir, "path.csv", err)) == FELDS_OK)
            st = felds_csv_write(path, cols, 4, (int)a->points, rows, err);
        free(rows);
    }
    if (st == FELDS_OK && a->fitted)
        st = felds_fit_write(&a->fit, dir, "png", err);
    if (st == FELDS_OK && a->has_cells && a->cells.sum)
        st = cells_files(a, dir, err);
    return st;
}

/* Friction against launch speed, and the force scale per drop, with their standard errors. */
static int campaign_figures(const double *rows, int n, const char *dir, struct felds_error *err)
{
    double *buf = malloc(sizeof *buf * 6 * (size_t)(n + 1));
    struct felds_segment *bars = malloc(sizeof *bars * 2 * (size_t)(n + 1));
    if (!buf || !bars) {
        free(buf), free(bars);
        return felds_error_set(err, FELDS_ERR_NOMEM, "out of memory");
    }
    double *speed = buf, *friction = speed + n, *index = friction + n, *scale = index + n;
    int nf = 0, ns = 0, nbars_f = 0;
    struct felds_segment *scale_bars = bars + n;
    int nbars_s = 0;
    for (int i = 0; i < n; i++) {
        const double *r = rows + (size_t)i * RESULT_COLUMNS;
        double v = r[11], f = r[15], fe = r[16], s = r[13], se = r[14];
        if (!isnan(v) && !isnan(f)) {
            speed[nf] = 1e3 * v, friction[nf++] = 1e3 * f;
            if (!isnan(fe))
                bars[nbars_f++] = (struct felds_segment){{1e3 * v, 1e3 * v},
                                                         {1e3 * (f - fe), 1e3 * (f + fe)}};
        }
        if (!isnan(s)) {
            index[ns] = r[0], scale[ns++] = s;
            if (!isnan(se))
                scale_bars[nbars_s++] = (struct felds_segment){{r[0], r[0]}, {s - se, s + se}};
        }
    }
    for (int i = 1; i < nf; i++) /* a line through them from the slowest */
        for (int j = i; j > 0 && speed[j] < speed[j - 1]; j--) {
            double a = speed[j], b = friction[j];
            speed[j] = speed[j - 1], friction[j] = friction[j - 1];
            speed[j - 1] = a, friction[j - 1] = b;
        }
    int st = FELDS_OK;
    if (nf > 1) {
        struct felds_plot_series s = {speed, friction, nf, "fitted tether friction", 0};
        struct felds_plot p = {.title = "The tether's friction against the launch speed",
                               .xlabel = "launch speed (mm/s)", .ylabel = "friction (mN)",
                               .series = &s, .nseries = 1, .segments = bars,
                               .nsegments = nbars_f, .segments_label = "+- 1 standard error"};
        st = write_figure(&p, dir, "friction.png", err);
    }
    if (st == FELDS_OK && ns > 1) {
        double one = 1.0;
        struct felds_plot_series s = {index, scale, ns, "fitted force scale", 0};
        struct felds_plot p = {.title = "The magnet's force scale per drop", .xlabel = "drop",
                               .ylabel = "measured pull / model's", .series = &s, .nseries = 1,
                               .hlines = &one, .nhlines = 1, .segments = scale_bars,
                               .nsegments = nbars_s, .segments_label = "+- 1 standard error"};
        st = write_figure(&p, dir, "scale.png", err);
    }
    free(buf), free(bars);
    return st;
}

/* ---- the page ------------------------------------------------------------------------------- */

static void base64(FILE *out, const unsigned char *b, size_t n)
{
    static const char a[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    for (size_t i = 0; i < n; i += 3) {
        unsigned v = (unsigned)b[i] << 16 | (i + 1 < n ? (unsigned)b[i + 1] << 8 : 0) |
                     (i + 2 < n ? b[i + 2] : 0);
        fputc(a[v >> 18 & 63], out);
        fputc(a[v >> 12 & 63], out);
        fputc(i + 1 < n ? a[v >> 6 & 63] : '=', out);
        fputc(i + 2 < n ? a[v & 63] : '=', out);
    }
}

/* The image type a browser draws inline for the figure's name; NULL for another (a PDF). */
static const char *inline_type(const char *name)
{
    const char *dot = strrchr(name, '.');
    if (dot && strcmp(dot, ".png") == 0)
        return "image/png";
    if (dot && strcmp(dot, ".svg") == 0)
        return "image/svg+xml";
    return NULL;
}

/* The figure dir/name inlined (PNG and SVG; another format is linked), with its caption and
 * the CSV behind it (csv NULL: none); nothing when it was not made. */
static int figure(FILE *out, const char *dir, const char *sub, const char *name,
                  const char *caption, const char *csv)
{
    char folder[FELDS_PATH_MAX], path[FELDS_PATH_MAX];
    if (felds_output_join(folder, sizeof folder, dir, sub, NULL) != FELDS_OK ||
        felds_output_join(path, sizeof path, folder, name, NULL) != FELDS_OK)
        return FELDS_OK;
    const char *sep = sub[0] ? "/" : "", *type = inline_type(name);
    FILE *in = fopen(path, "rb");
    if (!in)
        return FELDS_OK;
    if (!type) {
        fclose(in);
        fprintf(out, "<p><a href=\"%s%s%s\">%s</a>", sub, sep, name, caption);
        if (csv)
            fprintf(out, " (<a href=\"%s%s%s\">%s</a>)", sub, sep, csv, csv);
        fputs("</p>\n", out);
        return FELDS_OK;
    }
    fseek(in, 0, SEEK_END);
    long size = ftell(in);
    fseek(in, 0, SEEK_SET);
    unsigned char *b = size > 0 ? malloc((size_t)size) : NULL;
    int ok = b && fread(b, 1, (size_t)size, in) == (size_t)size;
    fclose(in);
    if (ok) {
        fprintf(out, "<figure><img alt=\"%s\" src=\"data:%s;base64,", caption, type);
        base64(out, b, (size_t)size);
        fprintf(out, "\"><figcaption>%s", caption);
        if (csv)
            fprintf(out, " (<a href=\"%s%s%s\">%s</a>)", sub, sep, csv, csv);
        fputs("</figcaption></figure>\n", out);
    }
    free(b);
    return ok ? FELDS_OK : FELDS_ERR_NOMEM;
}

static void number(FILE *out, double v, const char *format)
{
    if (isnan(v))
        fputs("<td>–</td>", out);
    else {
        fputs("<td>", out);
        fprintf(out, format, v);
        fputs("</td>", out);
    }
}

static void value_with_error(FILE *out, double v, double e, double unit, const char *format)
{
    if (isnan(v)) {
        fputs("<td>–</td>", out);
        return;
    }
    fputs("<td>", out);
    fprintf(out, format, v / unit);
    if (!isnan(e)) {
        fputs(" ± ", out);
        fprintf(out, format, e / unit);
    }
    fputs("</td>", out);
}

static const char *yes_no(double v)
{
    return isnan(v) ? "–" : v != 0 ? "yes" : "no";
}

/* The results in two tables that fit a 1280 px screen: each drop's parameters and what its
 * recordings show, then the speeds, the fitted values and the model's flight. */
static void results_table(FILE *out, const struct felds_config *cfg, const int *index,
                          const double *rows, int n)
{
    fputs("<table class=\"results\"><tr><th>drop</th><th>S (mm)</th><th>D (cm)</th>"
          "<th>ψ (°)</th><th>R</th><th>jammed</th><th>docked (recorded)</th>"
          "<th>docked (recordings)</th><th>release (s)</th><th>impact (s)</th><th>points</th>"
          "<th>cameras</th><th>bend (mm)</th></tr>\n",
          out);
    for (int i = 0; i < n; i++) {
        const double *r = rows + (size_t)i * RESULT_COLUMNS;
        fprintf(out, "<tr><td>%s</td>", cfg->drops[index[i]].name);
        number(out, 1e3 * r[1], "%.0f");
        number(out, 1e2 * r[2], "%.0f");
        number(out, r[3] * 180 / 3.14159265358979, "%.1f");
        number(out, r[4], "%.0f");
        fprintf(out, "<td>%s</td><td>%s</td>", yes_no(r[5]), yes_no(r[6]));
        fprintf(out, "<td class=\"%s\">%s</td>", isnan(r[6]) || r[6] == r[7] ? "" : "differs",
                yes_no(r[7]));
        number(out, r[8], "%.4f");
        number(out, r[9], "%.4f");
        number(out, r[19], "%.0f");
        number(out, r[20], "%.0f");
        number(out, 1e3 * r[18], "%.0f");
        fputs("</tr>\n", out);
    }
    fputs("</table>\n<table class=\"results\"><tr><th>drop</th><th>launch speed (mm/s)</th>"
          "<th>force scale</th><th>friction (mN)</th><th>impact speed, fit (m/s)</th>"
          "<th>impact speed, cells (eq. 5.4, m/s)</th><th>model: docked</th>"
          "<th>model: launch speed (mm/s)</th><th>model: impact speed (m/s)</th></tr>\n",
          out);
    for (int i = 0; i < n; i++) {
        const double *r = rows + (size_t)i * RESULT_COLUMNS;
        fprintf(out, "<tr><td>%s</td>", cfg->drops[index[i]].name);
        value_with_error(out, r[11], r[12], 1e-3, "%.2f");
        value_with_error(out, r[13], r[14], 1, "%.4f");
        value_with_error(out, r[15], r[16], 1e-3, "%.3f");
        number(out, r[17], "%.3f");
        number(out, r[10], "%.3f");
        fprintf(out, "<td>%s</td>", yes_no(r[21]));
        number(out, 1e3 * r[22], "%.2f");
        number(out, r[23], "%.3f");
        fputs("</tr>\n", out);
    }
    fputs("</table>\n", out);
}

static void drop_section(FILE *out, const char *dir, const struct felds_drop_analysis *a)
{
    fprintf(out, "<h2 id=\"%s\">%s</h2>\n<table><tr><th>camera</th><th>frames</th>"
            "<th>probe found</th><th>flash</th><th>clock offset (s)</th>"
            "<th>calibration rms (px)</th><th>used</th></tr>\n",
            a->name, a->name);
    for (int i = 0; i < a->ncameras; i++) {
        const struct felds_drop_camera *c = &a->cameras[i];
        fprintf(out, "<tr><td>%s</td><td>%ld</td><td>%ld</td><td>%s</td>", c->name, c->frames,
                c->detected, !c->frames ? "&ndash;" : c->flash_found ? "found" : "not found");
        number(out, c->offset, c->clock_given ? "%.5f (given)" : "%.5f");
        number(out, c->calibration_rms_px, "%.3f");
        fprintf(out, "<td>%s%s%s</td></tr>\n", c->used ? "yes" : "no",
                c->left_out[0] ? ": " : "", c->left_out);
    }
    fputs("</table>\n", out);
    if (a->fitted) {
        const struct felds_fit_result *f = &a->fit;
        fputs("<table><tr><th>fitted</th><th>value</th><th>standard error</th>"
              "<th>of it, the clocks'</th><th>start</th><th>identifiable</th></tr>\n",
              out);
        for (int i = 0; i < f->count; i++) {
            const struct felds_fit_value *v = &f->values[i];
            fprintf(out, "<tr><td>%s</td>", v->name);
            number(out, v->value, "%.6g");
            number(out, v->error, "%.3g");
            number(out, v->clock_error, "%.3g");
            number(out, v->initial, "%.6g");
            fprintf(out, "<td>%s</td></tr>\n", v->identifiable ? "yes" : "no");
        }
        fprintf(out, "</table>\n<p>rms residual %.4g mm over %ld points (%s); the fitted "
                "flight: %s. The residuals' correlation from point to point, %.3f, grows the "
                "standard errors %.3g times.",
                1e3 * f->rms_residual, f->points, f->converged ? "converged" : "not converged",
                felds_outcome_name(f->flight.outcome), f->residual_correlation,
                f->error_inflation);
        for (int k = 0; k < FELDS_FIT_KINDS; k++)
            if (a->fixed & 1u << k)
                fprintf(out, " %s: not identifiable from this path, left at the experiment's.",
                        felds_fit_kind_name(k));
        fputs("</p>\n", out);
    } else {
        fputs("<p>No path to fit: fewer than two cameras on the clock saw the probe.</p>\n",
              out);
    }
    figure(out, dir, a->name, "fit_position.png", "Measured and fitted position", "fit.csv");
    figure(out, dir, a->name, "fit_velocity.png", "Measured and fitted approach speed",
           "fit.csv");
    figure(out, dir, a->name, "fit_residual.png", "The fit's residuals", "fit.csv");
    figure(out, dir, a->name, "cells.png", "The load cells", "cells.csv");
}

static int write_page(const struct felds_config *cfg, const struct felds_drop_analysis *drops,
                      const int *index, const double *rows, int n,
                      const struct felds_report_figure *design, int ndesign, const char *dir,
                      struct felds_error *err)
{
    char path[FELDS_PATH_MAX];
    struct felds_outfile of;
    int st = felds_output_join(path, sizeof path, dir, "index.html", err);
    if (st == FELDS_OK)
        st = felds_outfile_open(&of, path, err);
    if (st != FELDS_OK)
        return st;
    FILE *out = of.fp;
    int agree = 0, recorded = 0;
    for (int i = 0; i < n; i++)
        if (!isnan(rows[(size_t)i * RESULT_COLUMNS + 6]))
            recorded++, agree += rows[(size_t)i * RESULT_COLUMNS + 6] ==
                                 rows[(size_t)i * RESULT_COLUMNS + 7];
    fprintf(out, "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">"
            "<title>felds report</title>\n<style>body{font-family:sans-serif;max-width:72em;"
            "margin:auto;padding:1em}table{border-collapse:collapse;margin:1em 0}"
            "td,th{border:1px solid #bbb;padding:0.2em 0.5em;text-align:right}"
            "th{background:#eee}table.results{font-size:0.9em}.differs{background:#fcc}"
            "figure{display:inline-block;"
            "vertical-align:top;width:34em;margin:0.5em}img{max-width:34em}</style></head><body>\n"
            "<h1>felds report: %d drop%s</h1>\n<p>Made by felds %s from the recordings of each "
            "drop: load cells, cameras (synchronised by the flash, calibrated from their "
            "targets), the path in 3-D and the flight fitted to it. The recordings' outcome "
            "agrees with the recorded one in %d of %d drop%s.</p>\n",
            n, n == 1 ? "" : "s", felds_version(), agree, recorded, recorded == 1 ? "" : "s");
    if (ndesign > 0) {
        fputs("<h2>The design</h2>\n<p>The experiment's magnet, probe, flight and SEC as felds "
              "models them before any recording; the recordings below are then analysed and "
              "the flight fitted to them.</p>\n",
              out);
        for (int i = 0; i < ndesign; i++)
            figure(out, dir, "", design[i].file, design[i].caption, design[i].csv);
    }
    fputs("<h2>Results</h2>\n", out);
    results_table(out, cfg, index, rows, n);
    fputs("<p>The two impact speeds measure different things. The fit's is the fitted "
          "flight's speed at the first contact: the path of every camera, fitted from the "
          "release. The cells' is the thesis's eq. 5.4, the speed of a probe whose kinetic "
          "energy equals the cells' elastic energy under the 1 g preload (½ n k Δx², the "
          "static deflection from the preload measured before the release): it assumes the "
          "dampers take the impact as they took the release, and does not measure the "
          "impact itself, so it comes out nearly the same for every drop of one SEC and "
          "differs from the fit's by what that assumption misses (docs/loadcell.md). The "
          "model's columns are "
          "felds campaign's flight of each drop, beside what the recordings show. "
          "<a href=\"results.csv\">results.csv</a></p>\n",
          out);
    figure(out, dir, "", "friction.png", "The tether's friction against the launch speed",
           "results.csv");
    figure(out, dir, "", "scale.png", "The force scale per drop", "results.csv");
    for (int i = 0; i < n; i++)
        drop_section(out, dir, &drops[i]);
    /* the body says how many of its figures the browser could draw: "5/5" */
    fputs("<script>addEventListener('load',function(){var i=document.images,k=0;"
          "for(var j=0;j<i.length;j++)if(i[j].complete&&i[j].naturalWidth>0)k++;"
          "document.body.setAttribute('data-figures',k+'/'+i.length);});</script>\n"
          "</body></html>\n",
          out);
    return felds_outfile_commit(&of, err);
}

int felds_report_write(const struct felds_config *cfg, const struct felds_drop_analysis *drops,
                       const int *index, int n, const struct felds_report_figure *design,
                       int ndesign, const char *dir, struct felds_error *err)
{
    double *rows = malloc(sizeof *rows * RESULT_COLUMNS * (size_t)(n > 0 ? n : 1));
    if (!rows)
        return felds_error_set(err, FELDS_ERR_NOMEM, "out of memory");
    int st = FELDS_OK;
    for (int i = 0; st == FELDS_OK && i < n; i++) {
        result_row(&cfg->drops[index[i]], index[i], &drops[i], rows + (size_t)i * RESULT_COLUMNS);
        char sub[FELDS_PATH_MAX];
        if ((st = felds_output_join(sub, sizeof sub, dir, drops[i].name, err)) == FELDS_OK)
            st = drop_files(&drops[i], sub, err);
    }
    char path[FELDS_PATH_MAX];
    if (st == FELDS_OK && (st = felds_output_join(path, sizeof path, dir, "results.csv", err)) ==
                              FELDS_OK)
        st = felds_csv_write(path, result_columns, RESULT_COLUMNS, n, rows, err);
    if (st == FELDS_OK)
        st = campaign_figures(rows, n, dir, err);
    if (st == FELDS_OK)
        st = write_page(cfg, drops, index, rows, n, design, ndesign, dir, err);
    free(rows);
    return st;
}
