/* felds — a simulated drop's recordings: cameras, load cells, trajectory. */
#define _POSIX_C_SOURCE 200809L /* opendir, unlink, rmdir */
#include "felds/synth.h"
#include "felds/camera.h"
#include "felds/felds.h"
#include "felds/loadcell.h"
#include "felds/media.h"
#include "felds/render.h"
#include "felds/sec.h"

#include <dirent.h>
#include <errno.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <threads.h>
#include <unistd.h>

#include "internal.h"

#define TRAJECTORY_DT 2e-4 /* s between the flight's samples; the renderer interpolates */
#define AFTER_FLIGHT 0.2   /* s recorded after the flight ends */
#define BATCH 16           /* frames rendered at once, then written in order */

void felds_synth_options_default(struct felds_synth_options *opt)
{
    memset(opt, 0, sizeof *opt);
    opt->video = FELDS_SYNTH_MKV;
    opt->duration = NAN;
    opt->last_frame = -1;
    opt->seed = 1;
}

/* An MKV is lossless HuffYUV: FFV1's files are a fifth smaller, but it writes and reads
 * them ten and five times as slowly, and a drop's recording is some 1.4 GB of pixels. */
static enum felds_video_codec video_codec(enum felds_synth_video video)
{
    return video == FELDS_SYNTH_MKV ? FELDS_VIDEO_FFVHUFF : FELDS_VIDEO_H264;
}

static int join(char *buf, const char *dir, const char *name, struct felds_error *err)
{
    return felds_output_join(buf, FELDS_PATH_MAX, dir, name, err);
}

/* ---- the flight ----------------------------------------------------------------------------- */

static int write_trajectory(const char *dir, const struct felds_trajectory *tr, double t0,
                            struct felds_error *err)
{
    static const char *const cols[] = {"t_s", "x_m", "y_m", "z_m", "vx_m_s", "vy_m_s", "vz_m_s"};
    char path[FELDS_PATH_MAX];
    struct felds_csv csv;
    int st = join(path, dir, "trajectory.csv", err);
    if (st == FELDS_OK)
        st = felds_csv_open(&csv, path, cols, 7, err);
    for (int i = 0; st == FELDS_OK && i < tr->n; i++) {
        double row[7];
        memcpy(row, tr->rows + (size_t)i * FELDS_TRAJECTORY_COLUMNS, sizeof row);
        row[0] += t0;
        st = felds_csv_row(&csv, row);
        if (st != FELDS_OK) {
            felds_csv_abort(&csv);
            return felds_fail_file(err, path, st, "cannot write");
        }
    }
    return st == FELDS_OK ? felds_csv_commit(&csv, err) : st;
}

/* ---- the load cells ------------------------------------------------------------------------- */

struct cell_samples {
    double *t, *f; /* f: `cells` forces a sample */
    long n, cap;
    int cells;
};

static void keep_sample(double t, const double *force, int cells, void *user)
{
    struct cell_samples *s = user;
    if (s->n >= s->cap)
        return;
    s->t[s->n] = t;
    for (int k = 0; k < s->cells; k++)
        s->f[s->n * s->cells + k] = k < cells ? force[k] : NAN;
    s->n++;
}

/* A standard normal deviate from a hash (Box-Muller), for the cells' noise. */
static double normal_from(uint64_t h)
{
    h = (h ^ (h >> 30)) * 0xbf58476d1ce4e5b9ULL;
    h = (h ^ (h >> 27)) * 0x94d049bb133111ebULL;
    h ^= h >> 31;
    double u1 = ((double)(h >> 11) + 0.5) * 0x1p-53;
    double u2 = (double)(h & 0x7ff) / 2048.0;
    return sqrt(-2 * log(u1)) * cos(2 * 3.14159265358979323846 * u2);
}

static int write_cell_truth(const char *dir, const struct felds_sec_drop *sd,
                            const struct felds_sec_result *res, const struct felds_cell_chain *ch,
                            const struct felds_config *cfg, int cells, struct felds_error *err)
{
    char path[FELDS_PATH_MAX];
    int st = join(path, dir, "loadcells_truth.json", err);
    struct felds_outfile of;
    if (st == FELDS_OK)
        st = felds_outfile_open(&of, path, err);
    if (st != FELDS_OK)
        return st;
    struct felds_sec_model m;
    double freq[FELDS_SEC_MAX_DOF], xi[FELDS_SEC_MAX_DOF];
    int modes = felds_sec_model_from_config(cfg, !isnan(sd->t_impact), &m, err) == FELDS_OK &&
                felds_sec_modes(&m, freq, xi, err) == FELDS_OK;
    FILE *f = of.fp;
    fprintf(f, "{\"cells\":%d,\"sample_rate_hz\":%.17g,\"t_release_s\":%.17g,", cells,
            sd->sample_rate, sd->t_release);
    if (isnan(sd->t_impact))
        fputs("\"t_impact_s\":null,\"impact_speed_m_s\":null,", f);
    else
        fprintf(f, "\"t_impact_s\":%.17g,\"impact_speed_m_s\":%.17g,", sd->t_impact,
                sd->impact_speed);
    fprintf(f, "\"t_deceleration_s\":%.17g,\"preload_n\":%.17g,\"peak_cell_force_n\":%.17g,"
               "\"damping_time_s\":%.17g,\"volts_per_newton\":%.17g,\"lsb_v\":%.17g,"
               "\"noise_v\":%.17g",
            sd->t_end, res->preload, res->peak_cell_force, res->damping_time,
            cfg->load_cells.amplifier_range / ch->full_scale, ch->lsb, cfg->load_cells.noise);
    if (modes) {
        fputs(",\"frequencies_hz\":[", f);
        for (int i = 0; i < m.n; i++)
            fprintf(f, "%s%.17g", i ? "," : "", freq[i]);
        fputs("],\"damping_ratios\":[", f);
        for (int i = 0; i < m.n; i++)
            fprintf(f, "%s%.17g", i ? "," : "", xi[i]);
        fputc(']', f);
    }
    fputs("}\n", f);
    return felds_outfile_commit(&of, err);
}

/* The cells' forces through the drop (felds_sec_simulate), each with its own noise through
 * the measurement chain, as the capsule's LabVIEW wrote them; the noiseless force beside. */
static int record_cells(const struct felds_config *cfg, const struct felds_drop *drop,
                        const char *dir, const struct felds_synth_options *opt,
                        struct felds_synth_result *out, struct felds_error *err)
{
    struct felds_sec_drop sd;
    int st = felds_sec_drop_for(cfg, drop, &sd, err);
    if (st == FELDS_OK)
        st = felds_sec_impact_from_flight(cfg, &sd, err);
    if (st != FELDS_OK)
        return st;
    out->t_impact = sd.t_impact;
    long count = (long)((sd.t_end + sd.deceleration_time) * sd.sample_rate) + 2;
    int cells = cfg->sec.load_cells.count > 0 ? cfg->sec.load_cells.count : 3;
    if (cells > FELDS_LOADCELL_MAX_CHANNELS)
        cells = FELDS_LOADCELL_MAX_CHANNELS;
    struct cell_samples s = {malloc(sizeof(double) * (size_t)count),
                             malloc(sizeof(double) * (size_t)count * cells), 0, count, cells};
    struct felds_loadcell_recording rec = {.channels = cells};
    struct felds_cell_chain chain;
    struct felds_sec_result res;
    st = s.t && s.f ? felds_cell_chain_from_config(cfg, &chain, err)
                    : felds_error_set(err, FELDS_ERR_NOMEM, "out of memory for the load cells");
    if (st == FELDS_OK)
        st = felds_sec_simulate(cfg, &sd, keep_sample, &s, &res, err);
    if (st == FELDS_OK) {
        rec.n = s.n;
        rec.t = s.t;
        rec.v = malloc(sizeof(double) * (size_t)s.n * cells);
        if (!rec.v)
            st = felds_error_set(err, FELDS_ERR_NOMEM, "out of memory for the load cells");
    }
    double noise_n = cfg->load_cells.noise * chain.full_scale / cfg->load_cells.amplifier_range;
    for (long i = 0; st == FELDS_OK && i < s.n; i++)
        for (int k = 0; k < cells; k++) {
            uint64_t key = opt->seed * 0x9e3779b97f4a7c15ULL + (uint64_t)i * 16 + (uint64_t)k;
            size_t at = (size_t)i * cells + k;
            rec.v[at] = felds_cell_record(cfg, &chain, s.f[at] + noise_n * normal_from(key));
        }
    /* the truth: cell 1's force as cell_force_N (as before there was more than one), the
     * others' as cell_K_force_N */
    char names[FELDS_LOADCELL_MAX_CHANNELS + 1][24];
    const char *cols[FELDS_LOADCELL_MAX_CHANNELS + 1] = {"t_s"};
    for (int k = 0; k < cells; k++) {
        snprintf(rec.name[k], sizeof rec.name[k], "Cell %d", k + 1);
        snprintf(rec.unit[k], sizeof rec.unit[k], "V");
        if (k == 0)
            snprintf(names[k + 1], sizeof names[k + 1], "cell_force_N");
        else
            snprintf(names[k + 1], sizeof names[k + 1], "cell_%d_force_N", k + 1);
        cols[k + 1] = names[k + 1];
    }
    char path[FELDS_PATH_MAX];
    if (st == FELDS_OK && (st = join(path, dir, "loadcells.txt", err)) == FELDS_OK)
        st = felds_loadcell_write_lvm(path, &rec, opt->decimal_comma, "2014/11/18 10:00:00", err);
    double *rows = st == FELDS_OK ? malloc(sizeof(double) * (cells + 1) * (size_t)s.n) : NULL;
    if (st == FELDS_OK && !rows)
        st = felds_error_set(err, FELDS_ERR_NOMEM, "out of memory for the load cells");
    for (long i = 0; rows && i < s.n; i++) {
        rows[(cells + 1) * i] = s.t[i];
        memcpy(rows + (cells + 1) * i + 1, s.f + i * cells, sizeof(double) * cells);
    }
    if (st == FELDS_OK && (st = join(path, dir, "loadcells_truth.csv", err)) == FELDS_OK)
        st = felds_csv_write(path, cols, cells + 1, (int)s.n, rows, err);
    if (st == FELDS_OK)
        st = write_cell_truth(dir, &sd, &res, &chain, cfg, cells, err);
    out->loadcell_samples = s.n;
    free(rows);
    free(rec.v);
    free(s.t);
    free(s.f);
    return st;
}

/* ---- the cameras ----------------------------------------------------------------------------- */

/* One camera's clip: its frames' numbers on its own count, and where they go. */
struct clip {
    const struct felds_camera_spec *cam;
    const double *look_at; /* m, what it looks at */
    int index;
    long first, n;
    char dir[FELDS_PATH_MAX];
    struct felds_video_writer *video;
    struct felds_csv truth;
};

static void clip_frames(const struct felds_camera_spec *cam, double t0, double t1,
                        const struct felds_synth_options *opt, long *first, long *n)
{
    long a = (long)ceil((t0 - cam->start) * cam->fps - 1e-9);
    long b = (long)floor((t1 - cam->start) * cam->fps + 1e-9) + 1; /* one past the last */
    if (a < 0)
        a = 0;
    long lo = a + opt->first_frame, hi = opt->last_frame >= 0 ? a + opt->last_frame : b;
    if (hi > b)
        hi = b;
    *first = lo;
    *n = hi > lo ? hi - lo : 0;
}

static int truth_row(struct clip *c, const struct felds_scene *scene, long i, long *visible)
{
    long k = c->first + i;
    double t = c->cam->start + k / c->cam->fps, centre[3];
    felds_scene_probe(scene, t, centre);
    struct felds_sphere_image im;
    if (felds_camera_sphere(c->cam, centre, scene->probe_radius, &im) != 0)
        return FELDS_OK;
    if (!(im.u >= -0.5 && im.u <= c->cam->width - 0.5 && im.v >= -0.5 &&
          im.v <= c->cam->height - 0.5))
        return FELDS_OK;
    (*visible)++;
    double row[8] = {(double)i, t, im.u, im.v, im.radius, centre[0], centre[1], centre[2]};
    return felds_csv_row(&c->truth, row);
}

/* What a calibration would measure: a target at known points of a 5 x 5 x 5 grid around
 * what the camera looks at (half a metre for a camera 2 m off), seen with 0.3 px of noise;
 * the points in front of the magnet's face that the image holds, 5 % in from its edges. */
static int write_calibration(const struct felds_camera_spec *cam, const double look_at[3],
                             const char *dir, unsigned long long seed, struct felds_error *err)
{
    static const char *const cols[] = {"x_m", "y_m", "z_m", "u_px", "v_px"};
    double reach = 0.25 * sqrt(pow(look_at[0] - cam->position[0], 2) +
                               pow(look_at[1] - cam->position[1], 2) +
                               pow(look_at[2] - cam->position[2], 2));
    char path[FELDS_PATH_MAX];
    struct felds_csv csv;
    int st = join(path, dir, "calibration.csv", err);
    if (st == FELDS_OK)
        st = felds_csv_open(&csv, path, cols, 5, err);
    uint64_t key = seed * 0xa0761d6478bd642fULL + 0x5f;
    for (int i = 0; st == FELDS_OK && i < 125; i++) {
        double X[3] = {look_at[0] + reach * (i % 5 - 2) / 2, look_at[1] + reach * (i / 5 % 5 - 2) / 2,
                       look_at[2] + reach * (i / 25 - 2) / 2},
               uv[2];
        if (X[2] < 0 || !(felds_camera_project(cam, X, uv) > 0) || uv[0] < 0.05 * cam->width ||
            uv[0] > 0.95 * cam->width || uv[1] < 0.05 * cam->height || uv[1] > 0.95 * cam->height)
            continue;
        double row[5] = {X[0], X[1], X[2], uv[0] + 0.3 * normal_from(key + 2 * (uint64_t)i),
                         uv[1] + 0.3 * normal_from(key + 2 * (uint64_t)i + 1)};
        st = felds_csv_row(&csv, row);
        if (st != FELDS_OK) {
            felds_csv_abort(&csv);
            return felds_fail_file(err, path, st, "cannot write");
        }
    }
    return st == FELDS_OK ? felds_csv_commit(&csv, err) : st;
}

/* An earlier recording's media in a camera's folder gone (video.mkv, video.mp4, and the PNG
 * frames felds wrote into frames/), so that a new one replaces it whole instead of lying
 * beside it. Files of anyone else's are left. */
static int clear_media(const char *dir, struct felds_error *err)
{
    char path[FELDS_PATH_MAX];
    static const char *const videos[] = {"video.mkv", "video.mp4"};
    for (int i = 0; i < 2; i++) {
        int st = join(path, dir, videos[i], err);
        if (st != FELDS_OK)
            return st;
        if (unlink(path) != 0 && errno != ENOENT)
            return felds_error_set(err, FELDS_ERR_IO, "%s: cannot remove: %s", path,
                                   strerror(errno));
    }
    char frames[FELDS_PATH_MAX];
    int st = join(frames, dir, "frames", err);
    DIR *d = st == FELDS_OK ? opendir(frames) : NULL;
    if (!d)
        return st;
    for (struct dirent *e; st == FELDS_OK && (e = readdir(d)) != NULL;) {
        const char *n = e->d_name; /* felds's own: six digits and .png */
        if (strlen(n) != 10 || strspn(n, "0123456789") != 6 || strcmp(n + 6, ".png") != 0)
            continue;
        if ((st = join(path, frames, n, err)) == FELDS_OK && unlink(path) != 0)
            st = felds_error_set(err, FELDS_ERR_IO, "%s: cannot remove: %s", path,
                                 strerror(errno));
    }
    closedir(d);
    if (st == FELDS_OK)
        rmdir(frames); /* kept when it holds other files */
    return st;
}

static int open_clip(struct clip *c, const char *cameras_dir, const struct felds_synth_options *opt,
                     struct felds_synth_camera *res, struct felds_error *err)
{
    static const char *const cols[] = {"frame", "t_s", "u_px", "v_px", "radius_px",
                                       "x_m", "y_m", "z_m"};
    char path[FELDS_PATH_MAX];
    int st = join(c->dir, cameras_dir, c->cam->name, err);
    if (st == FELDS_OK)
        st = felds_output_mkdir(c->dir, err);
    if (st == FELDS_OK)
        st = clear_media(c->dir, err);
    if (st == FELDS_OK && (st = join(path, c->dir, "camera.yaml", err)) == FELDS_OK)
        st = felds_camera_write_yaml(c->cam, path, err);
    if (st == FELDS_OK)
        st = write_calibration(c->cam, c->look_at, c->dir, opt->seed, err);
    if (st != FELDS_OK)
        return st;
    static const char *const media[] = {"video.mkv", "video.mp4", "frames"};
    st = join(res->media, c->dir, media[opt->video], err);
    if (st == FELDS_OK && opt->video == FELDS_SYNTH_PNG)
        st = felds_output_mkdir(res->media, err);
    else if (st == FELDS_OK)
        st = felds_video_writer_open(res->media, video_codec(opt->video), c->cam->width,
                                     c->cam->height, c->cam->fps, &c->video, err);
    if (st == FELDS_OK && (st = join(path, c->dir, "truth.csv", err)) == FELDS_OK) {
        st = felds_csv_open(&c->truth, path, cols, 8, err);
        if (st != FELDS_OK) {
            felds_video_writer_close(c->video, 0, NULL);
            c->video = NULL;
        }
    }
    return st;
}

static int write_frame(struct clip *c, long i, const unsigned char *pixels,
                       struct felds_error *err)
{
    if (c->video)
        return felds_video_writer_frame(c->video, pixels, err);
    char name[32], path[FELDS_PATH_MAX];
    snprintf(name, sizeof name, "frames/%06ld.png", i);
    int st = join(path, c->dir, name, err);
    return st == FELDS_OK ? felds_png_write(path, pixels, c->cam->width, c->cam->height, err) : st;
}

/* The video's encoder runs on a thread of its own, a batch behind the renderer: while it
 * encodes one batch the other threads render the next. */
struct encoder {
    struct clip *clip;
    size_t size; /* bytes per frame */
    unsigned char *buf[2];
    int count[2];  /* > 0: full, waiting to be encoded */
    int quit, status;
    struct felds_error err;
    mtx_t lock;
    cnd_t changed;
};

static int encode_batches(void *arg)
{
    struct encoder *e = arg;
    for (int slot = 0;; slot ^= 1) {
        mtx_lock(&e->lock);
        while (e->count[slot] == 0 && !e->quit)
            cnd_wait(&e->changed, &e->lock);
        int m = e->count[slot];
        mtx_unlock(&e->lock);
        if (m == 0)
            return 0;
        for (int j = 0; j < m && e->status == FELDS_OK; j++)
            e->status = felds_video_writer_frame(e->clip->video, e->buf[slot] + e->size * j,
                                                 &e->err);
        mtx_lock(&e->lock);
        e->count[slot] = 0;
        cnd_broadcast(&e->changed);
        mtx_unlock(&e->lock);
    }
}

/* Renders frames [b, b + m) of the clip into buf on every thread (and writes PNG files). */
static int render_batch(struct clip *c, const struct felds_render_view *view,
                        const struct felds_scene *scene, long b, int m, unsigned char *buf,
                        size_t size, struct felds_error *err)
{
    int failed = 0;
    struct felds_error first_err;
    felds_error_clear(&first_err);
#pragma omp parallel for schedule(dynamic)
    for (int j = 0; j < m; j++) {
        struct felds_error e;
        felds_error_clear(&e);
        int s = felds_render_frame(view, scene, c->index, c->first + b + j, buf + size * j, &e);
        if (s == FELDS_OK && !c->video)
            s = write_frame(c, b + j, buf + size * j, &e);
        if (s != FELDS_OK) {
#pragma omp critical
            if (!failed++)
                first_err = e;
        }
    }
    if (!failed)
        return FELDS_OK;
    *err = first_err;
    return first_err.status;
}

static int film(struct clip *c, const struct felds_render_view *view,
                const struct felds_scene *scene, const struct felds_synth_options *opt,
                long *done, long total, struct felds_synth_camera *res, struct felds_error *err)
{
    struct encoder e = {.clip = c, .size = (size_t)c->cam->width * c->cam->height};
    e.buf[0] = malloc(e.size * BATCH * 2);
    e.buf[1] = e.buf[0] ? e.buf[0] + e.size * BATCH : NULL;
    if (!e.buf[0])
        return felds_error_set(err, FELDS_ERR_NOMEM, "out of memory for the frames");
    felds_error_clear(&e.err);
    thrd_t thread;
    int threaded = c->video && mtx_init(&e.lock, mtx_plain) == thrd_success;
    if (threaded && cnd_init(&e.changed) != thrd_success) {
        mtx_destroy(&e.lock);
        threaded = 0;
    }
    if (threaded && thrd_create(&thread, encode_batches, &e) != thrd_success) {
        cnd_destroy(&e.changed);
        mtx_destroy(&e.lock);
        threaded = 0;
    }
    int st = FELDS_OK, slot = 0;
    for (long b = 0; st == FELDS_OK && b < c->n; b += BATCH, slot ^= 1) {
        int m = (int)(c->n - b < BATCH ? c->n - b : BATCH);
        if (threaded) { /* wait until the encoder is done with this slot */
            mtx_lock(&e.lock);
            while (e.count[slot] != 0)
                cnd_wait(&e.changed, &e.lock);
            st = e.status;
            mtx_unlock(&e.lock);
            if (st != FELDS_OK)
                break;
        }
        st = render_batch(c, view, scene, b, m, e.buf[slot], e.size, err);
        for (int j = 0; st == FELDS_OK && j < m; j++)
            st = truth_row(c, scene, b + j, &res->probe_frames);
        if (st == FELDS_OK && threaded) {
            mtx_lock(&e.lock);
            e.count[slot] = m;
            cnd_broadcast(&e.changed);
            mtx_unlock(&e.lock);
        }
        for (int j = 0; st == FELDS_OK && !threaded && c->video && j < m; j++)
            st = felds_video_writer_frame(c->video, e.buf[slot] + e.size * j, err);
        *done += m;
        if (opt->progress)
            opt->progress(total > 0 ? (double)*done / total : 1, opt->user);
    }
    if (threaded) {
        mtx_lock(&e.lock);
        e.quit = 1;
        cnd_broadcast(&e.changed);
        mtx_unlock(&e.lock);
        thrd_join(thread, NULL);
        cnd_destroy(&e.changed);
        mtx_destroy(&e.lock);
        if (st == FELDS_OK && e.status != FELDS_OK) {
            *err = e.err;
            st = e.status;
        }
    }
    free(e.buf[0]);
    return st;
}

static int close_clip(struct clip *c, int commit, struct felds_error *err)
{
    int st = felds_video_writer_close(c->video, commit, err);
    c->video = NULL;
    if (commit && st == FELDS_OK)
        return felds_csv_commit(&c->truth, err);
    felds_csv_abort(&c->truth);
    return st;
}

static int record_cameras(const struct felds_config *cfg, const struct felds_scene *scene,
                          const char *dir, double t0, double t1,
                          const struct felds_synth_options *opt, struct felds_synth_result *out,
                          struct felds_error *err)
{
    char cameras_dir[FELDS_PATH_MAX];
    int st = join(cameras_dir, dir, "cameras", err);
    if (st == FELDS_OK && cfg->n_cameras > 0)
        st = felds_output_mkdir(cameras_dir, err);
    struct felds_camera_spec cams[FELDS_MAX_CAMERAS];
    struct clip clips[FELDS_MAX_CAMERAS];
    long total = 0, done = 0;
    for (int i = 0; st == FELDS_OK && i < cfg->n_cameras; i++) {
        st = felds_camera_from_config(cfg, i, &cams[i], err);
        clips[i] = (struct clip){.cam = &cams[i], .look_at = cfg->cameras[i].look_at, .index = i};
        clip_frames(&cams[i], t0, t1, opt, &clips[i].first, &clips[i].n);
        total += clips[i].n;
    }
    for (int i = 0; st == FELDS_OK && i < cfg->n_cameras; i++) {
        struct felds_synth_camera *res = &out->camera[i];
        struct clip *c = &clips[i];
        memcpy(res->name, cams[i].name, sizeof res->name);
        res->first = c->first, res->frames = c->n;
        res->t_first = cams[i].start + c->first / cams[i].fps;
        struct felds_render_view *view = NULL;
        st = open_clip(c, cameras_dir, opt, res, err);
        if (st != FELDS_OK)
            break;
        st = felds_render_view_create(&cams[i], scene, &view, err);
        if (st == FELDS_OK)
            st = film(c, view, scene, opt, &done, total, res, err);
        felds_render_view_free(view);
        int closed = close_clip(c, st == FELDS_OK, err);
        if (st == FELDS_OK)
            st = closed;
        out->n_cameras = i + 1;
    }
    return st;
}

/* ---- the drop -------------------------------------------------------------------------------- */

/* Everything that can be wrong with the input, found before anything is written. */
static int check_inputs(const struct felds_config *cfg, const struct felds_drop *drop,
                        const struct felds_synth_options *opt, struct felds_error *err)
{
    /* beyond the microgravity there is no flight to film (and 1e4 s of frames would run for
     * hours, 1e18 s overflow the frame count) */
    if (!isnan(opt->duration) &&
        !(opt->duration > 0 && opt->duration <= cfg->environment.duration))
        return felds_error_set(err, FELDS_ERR_RANGE,
                               "the duration must be > 0 and within the microgravity "
                               "(environment.duration, %g s)",
                               cfg->environment.duration);
    if (opt->first_frame < 0 || (opt->last_frame >= 0 && opt->last_frame <= opt->first_frame))
        return felds_error_set(err, FELDS_ERR_RANGE, "frames A:B need 0 <= A < B");
    struct felds_camera_spec cam;
    for (int i = 0; i < cfg->n_cameras; i++) {
        int st = felds_camera_from_config(cfg, i, &cam, err);
        if (st != FELDS_OK)
            return st;
        /* the longest clip there can be: the whole microgravity */
        if (!(cam.fps * cfg->environment.duration <= FELDS_SYNTH_MAX_FRAMES)) {
            char key[FELDS_ERROR_KEY_MAX];
            snprintf(key, sizeof key, "cameras.%s.fps", cam.name);
            felds_error_set(err, FELDS_ERR_RANGE, "%g Hz over the drop is more than %g frames",
                            cam.fps, (double)FELDS_SYNTH_MAX_FRAMES);
            felds_error_locate(err, cfg->source, 0, key);
            return FELDS_ERR_RANGE;
        }
    }
    struct felds_cell_chain chain;
    struct felds_sec_drop sd;
    int st = felds_cell_chain_from_config(cfg, &chain, err);
    if (st == FELDS_OK)
        st = felds_sec_drop_for(cfg, drop, &sd, err);
    if (st != FELDS_OK)
        return st;
    if (cfg->n_cameras > 0 && !felds_built_with("media"))
        return felds_error_set(err, FELDS_ERR_UNSUPPORTED, "felds was built without images and "
                               "videos (libpng, FFmpeg: -DFELDS_MEDIA=ON)");
    if (cfg->n_cameras > 0 && opt->video != FELDS_SYNTH_PNG &&
        !felds_video_can_encode(video_codec(opt->video)))
        return felds_error_set(err, FELDS_ERR_UNSUPPORTED, "this felds cannot encode %s videos "
                               "(FFmpeg's libraries%s)", opt->video == FELDS_SYNTH_MKV ? "FFVHuff" : "H.264",
                               opt->video == FELDS_SYNTH_MKV ? "" : " with libx264");
    return FELDS_OK;
}

int felds_synth_drop(const struct felds_config *cfg, const struct felds_drop *drop,
                     const char *out_dir, const struct felds_synth_options *opt,
                     struct felds_synth_result *out, struct felds_error *err)
{
    struct felds_synth_options defaults;
    if (!opt) {
        felds_synth_options_default(&defaults);
        opt = &defaults;
    }
    memset(out, 0, sizeof *out);
    out->t_release = FELDS_ZARM_RELEASE_TIME;
    out->t_impact = NAN;
    out->flash_time = isnan(cfg->flash.time) ? NAN : cfg->flash.time;
    int st = check_inputs(cfg, drop, opt, err);
    struct felds_flight flight;
    if (st == FELDS_OK)
        st = felds_flight_from_config(cfg, NULL, &flight, err);
    if (st != FELDS_OK)
        return st;
    st = felds_output_mkdir(out_dir, err);
    if (st == FELDS_OK && opt->ready && opt->ready(out_dir, opt->user) != 0)
        st = felds_error_set(err, FELDS_ERR_INVALID, "the output folder was not taken");
    struct felds_trajectory tr;
    felds_trajectory_init(&tr, NULL, TRAJECTORY_DT);
    if (st == FELDS_OK)
        st = felds_fly(&flight, 1e-9, felds_trajectory_step, &tr, &out->flight, err);
    if (st == FELDS_OK && (tr.truncated || tr.n < 1))
        st = felds_error_set(err, FELDS_ERR_NOMEM, "out of memory for the trajectory");
    struct felds_scene scene;
    felds_scene_from_config(cfg, &flight, &tr, out->t_release, opt->seed, &scene);
    felds_flight_free(&flight);
    double t0 = out->t_release, t1 = t0 + (isnan(opt->duration)
                                               ? fmin(out->flight.t_end + AFTER_FLIGHT,
                                                      cfg->environment.duration)
                                               : opt->duration);
    if (st == FELDS_OK)
        st = write_trajectory(out_dir, &tr, out->t_release, err);
    if (st == FELDS_OK)
        st = record_cells(cfg, drop, out_dir, opt, out, err);
    if (st == FELDS_OK)
        st = record_cameras(cfg, &scene, out_dir, t0, t1, opt, out, err);
    felds_trajectory_free(&tr);
    return st;
}

/* ---- a campaign ------------------------------------------------------------------------------ */

/* base with drop `name` (or none) and the assignments applied, finished, into cfg. */
static int drop_experiment(const struct felds_config *base, const char *name,
                           const char *const *sets, int nsets, struct felds_config *cfg,
                           struct felds_error *err)
{
    memcpy(cfg, base, sizeof *cfg);
    int st = felds_config_apply_drop_sets(cfg, name, sets, nsets, err);
    return st == FELDS_OK ? felds_config_finish(cfg, err) : st;
}

static int write_campaign_file(const struct felds_config *base, const char *const *sets,
                               int nsets, const char *out_dir, struct felds_config *cfg,
                               struct felds_error *err)
{
    int st = drop_experiment(base, NULL, sets, nsets, cfg, err);
    for (int i = 0; st == FELDS_OK && i < cfg->n_drops; i++)
        snprintf(cfg->drops[i].recordings, sizeof cfg->drops[i].recordings, "%s",
                 cfg->drops[i].name);
    char *yaml = NULL, path[FELDS_PATH_MAX];
    if (st == FELDS_OK)
        st = felds_config_to_yaml(cfg, &yaml, err);
    struct felds_outfile of;
    if (st == FELDS_OK && (st = join(path, out_dir, "campaign.yaml", err)) == FELDS_OK &&
        (st = felds_outfile_open(&of, path, err)) == FELDS_OK) {
        fputs("# felds synth campaign: the experiment of these recordings, one folder per drop\n", of.fp);
        fputs(yaml, of.fp);
        st = felds_outfile_commit(&of, err);
    }
    felds_config_yaml_free(yaml);
    return st;
}

int felds_synth_campaign(const struct felds_config *base, const char *const *sets, int nsets,
                         const char *out_dir, const struct felds_synth_options *opt,
                         struct felds_synth_result *results, struct felds_error *err)
{
    if (base->n_drops == 0)
        return felds_error_set(err, FELDS_ERR_INVALID, "the experiment has no drops");
    struct felds_synth_options defaults;
    if (!opt) {
        felds_synth_options_default(&defaults);
        opt = &defaults;
    }
    struct felds_config *cfg = malloc(sizeof *cfg);
    struct felds_synth_result *one = malloc(sizeof *one);
    int st = cfg && one ? FELDS_OK
                        : felds_error_set(err, FELDS_ERR_NOMEM, "out of memory for a campaign");
    for (int i = 0; st == FELDS_OK && i < base->n_drops; i++) {
        st = drop_experiment(base, base->drops[i].name, sets, nsets, cfg, err);
        if (st == FELDS_OK)
            st = check_inputs(cfg, felds_config_find_drop(cfg, base->drops[i].name), opt, err);
    }
    if (st == FELDS_OK)
        st = felds_output_mkdir(out_dir, err);
    if (st == FELDS_OK && opt->ready && opt->ready(out_dir, opt->user) != 0)
        st = felds_error_set(err, FELDS_ERR_INVALID, "the output folder was not taken");
    struct felds_synth_options each = *opt; /* the drops' folders are the campaign's */
    each.ready = NULL;
    for (int i = 0; st == FELDS_OK && i < base->n_drops; i++) {
        const char *name = base->drops[i].name;
        char dir[FELDS_PATH_MAX];
        st = drop_experiment(base, name, sets, nsets, cfg, err);
        if (st == FELDS_OK)
            st = join(dir, out_dir, name, err);
        if (st == FELDS_OK)
            st = felds_synth_drop(cfg, felds_config_find_drop(cfg, name), dir, &each,
                                  results ? &results[i] : one, err);
    }
    if (st == FELDS_OK)
        st = write_campaign_file(base, sets, nsets, out_dir, cfg, err);
    free(cfg);
    free(one);
    return st;
}
