/* felds CLI — `felds track`: the probe and the flash in a camera's video or frames. */
#include "cli.h"
#include "json.h"
#include "progress.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

static int run(int argc, char **argv);

static const char help_text[] =
    "usage: felds track detect INPUT [--fps F] [--t0 T] [--radius R_MIN:R_MAX]\n"
    "                          [--roi X0:Y0:X1:Y1] [--min-score S] [--accumulator C]\n"
    "                          [--votes V] [--preview K] [--readout T] --out FILE.csv\n"
    "       felds track flash INPUT [--fps F] [--t0 T] [--exposure T [--readout T]]\n"
    "       felds track calibrate POINTS.csv --size WxH [--lens none|k1|k1k2|full] --out CAM.yaml\n"
    "       felds track triangulate --camera A.yaml --detections A.csv --camera B.yaml\n"
    "                               --detections B.csv [...] [--sigma PX] [--probe-radius R]\n"
    "                               --out TRAJ.csv\n"
    "       felds track smooth TRAJ.csv --method moving|repeated|savgol --window N [--passes K]\n"
    "                          [--order P] --out SMOOTH.csv\n"
    "       felds track friction TRAJ.csv --from T0 --to T1 --mass M [--axis x|y|z]\n"
    "                            [--method M --window N --passes K --order P]\n"
    "       felds track lateral TRAJ.csv [--min-lateral D] [--out FIG.png]\n"
    "Each takes --json.\n\n"
    "INPUT: a video (MP4/H.264, MKV, AVI, ...), a folder of PNG, TIFF, BMP, PGM or PPM frames\n"
    "(8 or 16 bits) in name order, or a TIFF of many pages; frame k at T0 + k/F with --fps,\n"
    "else at the video's time stamps plus T0. Pixel (0, 0) is the centre of the top-left one,\n"
    "u right, v down. --readout T: a rolling shutter's time from the first row to the last\n"
    "(row v is exposed T v / (rows - 1) after row 0, whose time a frame's is).\n"
    "detect: the probe in every frame by a gradient Hough transform, sub-pixel edges (sharp\n"
    "or blurred) and a robust circle fit, tracked in a window where the last frames put it.\n"
    "No row where the circle's score (the share of its edge within the frame found) is under\n"
    "--min-score (0.6); accumulator cells of C px (2), a centre needs V votes (8). FILE.csv:\n"
    "frame,t_s (with --readout, the centre's row's),u_px,v_px,radius_px,score,partial (1: cut\n"
    "by the frame's edge),sigma_px (the centre's standard error from the fit); --preview K:\n"
    "FILE_preview.png, frame K with its circle. JSON {frames, detected, searched, tracked,\n"
    "fps_processed, file, preview}.\n"
    "flash: the LED flash's first lit frame and, with --exposure, its onset within it; with\n"
    "--readout (a rolling shutter's time from the first row to the last), from the first\n"
    "lit frame's rows. JSON {frame, t_s, onset_s, sigma_s, frames_lit, lift}.\n"
    "calibrate: a camera from 6+ known points not in a plane (x_m,y_m,z_m,u_px,v_px): the\n"
    "DLT, then Levenberg-Marquardt with the lens (default k1k2); writes camera.yaml. JSON\n"
    "{rms_px, dlt_rms_px, points, iterations, P, K, distortion, position_m, file}.\n"
    "triangulate: the 3-D path from 2+ calibrated cameras and their detections on one clock,\n"
    "paired by time (cameras that saw the probe then, else the others interpolated);\n"
    "--probe-radius: each detection moved from its silhouette's centre to the image of\n"
    "the sphere's (off the axis they differ by ~(R/d)^2 of the distance).\n"
    "TRAJ.csv: t_s,x_m,y_m,z_m,err_m,rms_px,cameras (bit i: the i-th --camera), and\n"
    "TRAJ_path.png. JSON {points, median_err_m, file, figure}.\n"
    "smooth: by least squares in time over N samples (steps even or not): moving (a line),\n"
    "repeated (K times), savgol (order P). SMOOTH.csv adds vx..vz_m_s, ax..az_m_s2; with\n"
    "SMOOTH_position, _velocity and _acceleration.png.\n"
    "friction (eq. 5.2): on one axis over [T0, T1], the smoothed deceleration's time average\n"
    "and sample average (default repeated, 3 samples, 11 passes) and the parabola through the\n"
    "raw positions with its standard error; force = M x that. JSON {accel_time_avg,\n"
    "accel_point_avg, accel_fit, accel_fit_err, force, force_err, samples}.\n"
    "lateral: the displacement across the axis against z (Fig. 5.20) and where the path\n"
    "bends (two lines where they fit best; none within --min-lateral, 1 mm, of the start or\n"
    "within 10 times the path's own noise).\n"
    "JSON {points, found, bend_height_m, slope_before,\n"
    "slope_after, rms_m, max_lateral_m, figure}.\n"
    "docs/tracking.md.\n";

const struct cli_command cli_track_command = {"track", run,
                                              "the probe and the flash in a camera's frames",
                                              help_text};

enum {
    OPT_FPS = OPT_FIRST_COMMAND_OPTION,
    OPT_T0,
    OPT_RADIUS,
    OPT_ROI,
    OPT_SCORE,
    OPT_EXPOSURE,
    OPT_READOUT,
    OPT_SIZE,
    OPT_LENS,
    OPT_CAMERA,
    OPT_DETECTIONS,
    OPT_SIGMA,
    OPT_PROBE_RADIUS,
    OPT_METHOD,
    OPT_WINDOW,
    OPT_PASSES,
    OPT_ORDER,
    OPT_FROM,
    OPT_TO,
    OPT_MASS,
    OPT_AXIS,
    OPT_PREVIEW,
    OPT_MIN_LATERAL,
    OPT_CELL,
    OPT_VOTES
};

/* "A:B" (or "A:B:C:D") into n numbers. */
static int parse_list(const char *name, const char *text, double *v, int n)
{
    const char *p = text;
    for (int i = 0; i < n; i++) {
        char *end;
        v[i] = strtod(p, &end);
        if (end == p || !isfinite(v[i]) || (i + 1 < n ? *end != ':' : *end != '\0'))
            return cli_usage(&cli_track_command, "--%s: %d numbers separated by ':' (got '%s')",
                             name, n, text);
        p = end + 1;
    }
    return 0;
}

/* The options both sub-commands read: the input's timing. */
struct timing {
    double fps, t0;
};

static int timing_option(int c, struct timing *tm)
{
    if (c == OPT_FPS)
        return cli_quantity("fps", optarg, "Hz", &tm->fps) ||
               (!(tm->fps > 0) && cli_usage(&cli_track_command, "--fps must be > 0"));
    return cli_quantity("t0", optarg, "s", &tm->t0);
}

static int open_input(int argc, char **argv, const struct timing *tm, struct felds_frames **f,
                      struct felds_video_info *info, struct felds_error *err)
{
    if (optind != argc - 1)
        return cli_usage(&cli_track_command, "%s needs one INPUT (a video or a folder of frames)",
                         argv[0]);
    if (felds_frames_open(argv[optind], tm->fps, tm->t0, f, info, err) != FELDS_OK)
        return cli_report(err);
    return 0;
}

static double now(void)
{
    struct timespec ts;
    timespec_get(&ts, TIME_UTC);
    return ts.tv_sec + 1e-9 * ts.tv_nsec;
}

/* The file beside `path` with its extension replaced by `suffix` ("a/b.csv" + "_x.png"). */
static int sibling(const char *path, const char *suffix, char *out, size_t size)
{
    const char *dot = strrchr(path, '.'), *slash = strrchr(path, '/');
    size_t stem = dot && (!slash || dot > slash) ? (size_t)(dot - path) : strlen(path);
    int n = snprintf(out, size, "%.*s%s", (int)stem, path, suffix);
    return n < 0 || (size_t)n >= size ? -1 : 0;
}

/* A figure of up to three series against x, written beside `csv`; 0 when written, 1 when
 * felds has no figures, else an error status. */
static int figure_beside(const char *csv, const char *suffix, const char *title,
                         const char *xlabel, const char *ylabel, const double *x,
                         const double *const *y, const char *const *labels, int nseries, long n,
                         char *written, size_t size, struct felds_error *err)
{
    struct felds_plot_series series[3];
    for (int k = 0; k < nseries; k++)
        series[k] = (struct felds_plot_series){x, y[k], (int)n, labels[k], 0};
    struct felds_plot plot = {.title = title, .xlabel = xlabel, .ylabel = ylabel,
                              .series = series, .nseries = nseries};
    if (sibling(csv, suffix, written, size) != 0)
        return felds_error_set(err, FELDS_ERR_INVALID, "%s: the path is too long", csv);
    int st = felds_plot_write(&plot, written, err);
    return st == FELDS_ERR_UNSUPPORTED ? 1 : st;
}

/* Draws circle c into the frame: its edge and a cross at its centre, white on dark and
 * black on light. */
static void draw_circle(unsigned char *px, int w, int h, const struct felds_circle *c)
{
    int steps = (int)(2 * FELDS_PI * c->radius * 2) + 8;
    for (int i = 0; i < steps; i++) {
        double a = 2 * FELDS_PI * i / steps;
        int x = (int)lround(c->u + c->radius * cos(a)), y = (int)lround(c->v + c->radius * sin(a));
        if (x >= 0 && y >= 0 && x < w && y < h)
            px[(size_t)y * w + x] = px[(size_t)y * w + x] < 128 ? 255 : 0;
    }
    for (int d = -4; d <= 4; d++) {
        int x = (int)lround(c->u), y = (int)lround(c->v);
        if (x + d >= 0 && x + d < w && y >= 0 && y < h)
            px[(size_t)y * w + x + d] = 255;
        if (y + d >= 0 && y + d < h && x >= 0 && x < w)
            px[(size_t)(y + d) * w + x] = 255;
    }
}

/* The preview: the frame as a PNG beside the CSV, the circle drawn in it. */
static int write_preview(const char *csv, const unsigned char *px, int w, int h,
                         const struct felds_circle *c, char *path, size_t size,
                         struct felds_error *err)
{
    unsigned char *copy = malloc((size_t)w * h);
    if (!copy)
        return felds_error_set(err, FELDS_ERR_NOMEM, "out of memory");
    memcpy(copy, px, (size_t)w * h);
    if (c)
        draw_circle(copy, w, h, c);
    int st = sibling(csv, "_preview.png", path, size) == 0
                 ? felds_png_write(path, copy, w, h, err)
                 : felds_error_set(err, FELDS_ERR_INVALID, "%s: the path is too long", csv);
    free(copy);
    return st;
}

static int detect(int argc, char **argv)
{
    static const struct option options[] = {{"fps", required_argument, NULL, OPT_FPS},
                                            {"t0", required_argument, NULL, OPT_T0},
                                            {"radius", required_argument, NULL, OPT_RADIUS},
                                            {"roi", required_argument, NULL, OPT_ROI},
                                            {"min-score", required_argument, NULL, OPT_SCORE},
                                            {"preview", required_argument, NULL, OPT_PREVIEW},
                                            {"accumulator", required_argument, NULL, OPT_CELL},
                                            {"votes", required_argument, NULL, OPT_VOTES},
                                            {"readout", required_argument, NULL, OPT_READOUT},
                                            CLI_COMMON_OPTIONS,
                                            {0, 0, 0, 0}};
    struct cli_common co = {0};
    struct timing tm = {0, 0};
    int preview = -1;
    double readout = 0;
    struct felds_detect_options opt;
    felds_detect_options_default(&opt);
    int c, code, bad = 0;
    cli_options_begin();
    while ((code = cli_next_option(argc, argv, options, &cli_track_command, &co, &c)) ==
           CLI_OPTION) {
        double v[4] = {0, 0, 0, 0};
        if (c == OPT_FPS || c == OPT_T0) {
            bad = timing_option(c, &tm);
        } else if (c == OPT_RADIUS) {
            bad = parse_list("radius", optarg, v, 2);
            opt.r_min = v[0], opt.r_max = v[1];
        } else if (c == OPT_ROI) {
            bad = parse_list("roi", optarg, v, 4);
            for (int i = 0; i < 4 && !bad; i++)
                opt.roi[i] = (int)fmax(-1e6, fmin(1e6, v[i]));
            bad = bad || (!(v[2] > v[0] && v[3] > v[1]) &&
                          cli_usage(&cli_track_command, "--roi: X1 > X0 and Y1 > Y0"));
        } else if (c == OPT_CELL || c == OPT_VOTES) {
            int k;
            bad = cli_count(c == OPT_CELL ? "accumulator" : "votes", optarg, &k);
            if (c == OPT_CELL)
                opt.cell = k;
            else
                opt.min_votes = k;
        } else if (c == OPT_READOUT) {
            bad = cli_quantity("readout", optarg, "s", &readout);
        } else if (c == OPT_PREVIEW) {
            bad = parse_list("preview", optarg, v, 1) ||
                  ((!(v[0] >= 0 && v[0] < 1e9) || v[0] != floor(v[0])) &&
                   cli_usage(&cli_track_command, "--preview takes a frame number"));
            preview = (int)v[0];
        } else {
            bad = parse_list("min-score", optarg, &opt.min_score, 1);
        }
        if (bad)
            return 2;
    }
    if (code != CLI_DONE)
        return code;
    if (!co.out_dir)
        return cli_usage(&cli_track_command, "detect needs --out FILE.csv");
    struct felds_error err;
    felds_error_clear(&err);
    struct felds_frames *frames;
    struct felds_video_info info;
    if ((code = open_input(argc, argv, &tm, &frames, &info, &err)) != 0)
        return code;
    struct felds_tracker tr;
    felds_tracker_init(&tr, &opt);
    static const char *const cols[] = {"frame", "t_s",     "u_px",    "v_px",
                                       "radius_px", "score", "partial", "sigma_px"};
    struct felds_csv csv;
    char preview_path[FELDS_PATH_MAX] = "";
    unsigned char *shot = NULL;
    struct felds_circle shot_circle;
    int shot_hit = 0;
    int st = felds_csv_open(&csv, co.out_dir, cols, 8, &err);
    struct progress bar;
    progress_start(&bar, "detect", co.quiet || co.json);
    long n = 0, found = 0;
    double start = now();
    const unsigned char *px;
    double t;
    int got;
    while (st == FELDS_OK && (got = felds_frames_next(frames, &px, &t, &err)) == 1) {
        struct felds_circle circle;
        int hit = felds_tracker_frame(&tr, px, info.width, info.height, t, &circle, &err);
        if (hit < 0) {
            st = hit;
            break;
        }
        if (hit) {
            /* a rolling shutter exposed the centre's row after row 0 */
            double row_time = t + readout * circle.v / (info.height > 1 ? info.height - 1 : 1);
            double row[8] = {(double)n, row_time, circle.u, circle.v, circle.radius,
                             circle.score, (double)circle.partial, circle.sigma};
            st = felds_csv_row(&csv, row);
            if (st != FELDS_OK)
                st = felds_error_set(&err, st, "%s: cannot write", co.out_dir);
            found++;
        }
        if (n == preview && st == FELDS_OK) { /* kept for the end: nothing half done */
            shot = malloc((size_t)info.width * info.height);
            if (!shot)
                st = felds_error_set(&err, FELDS_ERR_NOMEM, "out of memory");
            else
                memcpy(shot, px, (size_t)info.width * info.height), shot_circle = circle,
                    shot_hit = hit;
        }
        n++;
        if (info.frames > 0)
            progress_update(&bar, (double)n / info.frames);
    }
    if (st == FELDS_OK && got < 0)
        st = got;
    double elapsed = now() - start;
    progress_finish(&bar);
    felds_frames_close(frames);
    if (st == FELDS_OK && preview >= 0 && !shot)
        st = felds_error_set(&err, FELDS_ERR_INVALID, "--preview %d: the input has %ld frames",
                             preview, n);
    if (st == FELDS_OK && shot)
        st = write_preview(co.out_dir, shot, info.width, info.height,
                           shot_hit ? &shot_circle : NULL, preview_path, sizeof preview_path,
                           &err);
    free(shot);
    if (st == FELDS_OK)
        st = felds_csv_commit(&csv, &err);
    else
        felds_csv_abort(&csv);
    if (st != FELDS_OK) {
        if (preview_path[0])
            remove(preview_path);
        return cli_report(&err);
    }
    double fps = elapsed > 0 ? n / elapsed : NAN;
    if (co.json) {
        struct json j;
        json_init(&j, stdout);
        json_object_begin(&j, NULL);
        json_int(&j, "frames", n);
        json_int(&j, "detected", found);
        json_int(&j, "searched", tr.searched);
        json_int(&j, "tracked", tr.tracked);
        json_number(&j, "fps_processed", fps);
        json_string(&j, "file", co.out_dir);
        if (preview_path[0])
            json_string(&j, "preview", preview_path);
        json_object_end(&j);
        return 0;
    }
    printf("%ld frames (%d x %d), the probe in %ld: %ld found in the tracking window, %ld "
           "searched whole; %.0f frames/s\nwrote %s\n",
           n, info.width, info.height, found, tr.tracked, tr.searched, fps, co.out_dir);
    if (preview_path[0])
        printf("  %s\n", preview_path);
    return 0;
}

static int flash(int argc, char **argv)
{
    static const struct option options[] = {{"fps", required_argument, NULL, OPT_FPS},
                                            {"t0", required_argument, NULL, OPT_T0},
                                            {"exposure", required_argument, NULL, OPT_EXPOSURE},
                                            {"readout", required_argument, NULL, OPT_READOUT},
                                            CLI_COMMON_OPTIONS,
                                            {0, 0, 0, 0}};
    struct cli_common co = {0};
    struct timing tm = {0, 0};
    double exposure = 0, readout = 0;
    int c, code, bad = 0;
    cli_options_begin();
    while ((code = cli_next_option(argc, argv, options, &cli_track_command, &co, &c)) ==
           CLI_OPTION) {
        if (c == OPT_EXPOSURE) /* > 0, as the values' table checks */
            bad = cli_quantity("exposure", optarg, "s", &exposure);
        else if (c == OPT_READOUT)
            bad = cli_quantity("readout", optarg, "s", &readout);
        else
            bad = timing_option(c, &tm);
        if (bad)
            return 2;
    }
    if (code != CLI_DONE)
        return code;
    struct felds_error err;
    felds_error_clear(&err);
    struct felds_frames *frames;
    struct felds_video_info info;
    if (readout > 0 && !(exposure > 0))
        return cli_usage(&cli_track_command, "--readout needs --exposure");
    if ((code = open_input(argc, argv, &tm, &frames, &info, &err)) != 0)
        return code;
    long n = 0, cap = 0;
    double *level = NULL, *ts = NULL, *rows = NULL, t;
    const unsigned char *px;
    int got, st = FELDS_OK;
    const size_t height = readout > 0 ? (size_t)info.height : 0; /* each frame's rows' means */
    while ((got = felds_frames_next(frames, &px, &t, &err)) == 1) {
        if (n == cap) {
            cap = cap ? 2 * cap : 1024;
            double *l = realloc(level, sizeof *l * (size_t)cap), *tt = l ? realloc(ts, sizeof *tt * (size_t)cap) : NULL;
            double *r = tt ? realloc(rows, sizeof *r * (size_t)cap * (height ? height : 1)) : NULL;
            level = l ? l : level, ts = tt ? tt : ts, rows = r ? r : rows;
            if (!l || !tt || !r) {
                st = felds_error_set(&err, FELDS_ERR_NOMEM, "out of memory");
                break;
            }
        }
        if (height)
            felds_frame_rows(px, info.width, info.height, rows + height * (size_t)n);
        level[n] = felds_frame_mean(px, info.width, info.height), ts[n++] = t;
    }
    felds_frames_close(frames);
    if (st == FELDS_OK && got < 0)
        st = got;
    struct felds_flash_found fl;
    if (st == FELDS_OK)
        st = felds_flash_find(level, ts, n, exposure, &fl, &err);
    if (st == FELDS_OK && height && /* a rolling shutter's: the onset by the rows */
        felds_flash_rows(rows, n, info.height, readout, exposure, ts[1] - ts[0], &fl, &err) < 0)
        st = FELDS_ERR_INVALID;
    free(level), free(ts), free(rows);
    if (st != FELDS_OK)
        return cli_report(&err);
    if (co.json) {
        struct json j;
        json_init(&j, stdout);
        json_object_begin(&j, NULL);
        if (fl.found) {
            json_int(&j, "frame", fl.frame);
            json_int(&j, "frames_lit", fl.frames);
        } else {
            json_null(&j, "frame");
            json_null(&j, "frames_lit");
        }
        json_number(&j, "t_s", fl.found ? fl.t : NAN);
        json_number(&j, "onset_s", fl.found ? fl.onset : NAN);
        json_number(&j, "sigma_s", fl.found ? fl.sigma : NAN);
        json_number(&j, "lift", fl.found ? fl.lift : NAN);
        json_object_end(&j);
        return 0;
    }
    if (!fl.found) {
        printf("no flash in the %ld frames\n", n);
        return 0;
    }
    printf("the flash lights %ld frames from frame %ld (t = %.6f s) by %.1f grey levels",
           fl.frames, fl.frame, fl.t, fl.lift);
    if (!isnan(fl.sigma))
        printf("; it began at %.6f s +- %.2g s", fl.onset, fl.sigma);
    printf("\n");
    return 0;
}

static void json_matrix(struct json *j, const char *key, const double *m, int rows, int cols)
{
    json_array_begin(j, key);
    for (int r = 0; r < rows; r++)
        json_numbers(j, NULL, m + r * cols, cols);
    json_array_end(j);
}

static int calibrate(int argc, char **argv)
{
    static const struct option options[] = {{"size", required_argument, NULL, OPT_SIZE},
                                            {"lens", required_argument, NULL, OPT_LENS},
                                            CLI_COMMON_OPTIONS,
                                            {0, 0, 0, 0}};
    static const char *const lenses[] = {"none", "k1", "k1k2", "full"};
    struct cli_common co = {0};
    enum felds_calib_lens lens = FELDS_LENS_K1K2;
    int c, code, width = 0, height = 0;
    cli_options_begin();
    while ((code = cli_next_option(argc, argv, options, &cli_track_command, &co, &c)) ==
           CLI_OPTION) {
        if (c == OPT_SIZE) {
            char tail;
            if (sscanf(optarg, "%dx%d%c", &width, &height, &tail) != 2 || width < 1 ||
                height < 1 || width > FELDS_CAMERA_MAX_SIZE || height > FELDS_CAMERA_MAX_SIZE)
                return cli_usage(&cli_track_command, "--size: WIDTHxHEIGHT in pixels (got '%s')",
                                 optarg);
        } else {
            int k = 0;
            while (k < 4 && strcmp(optarg, lenses[k]) != 0)
                k++;
            if (k == 4)
                return cli_usage(&cli_track_command, "--lens: none, k1, k1k2 or full");
            lens = (enum felds_calib_lens)k;
        }
    }
    if (code != CLI_DONE)
        return code;
    if (optind != argc - 1)
        return cli_usage(&cli_track_command, "calibrate needs one POINTS.csv");
    if (!width)
        return cli_usage(&cli_track_command, "calibrate needs --size WIDTHxHEIGHT");
    if (!co.out_dir)
        return cli_usage(&cli_track_command, "calibrate needs --out CAMERA.yaml");
    struct felds_error err;
    felds_error_clear(&err);
    struct felds_calib_point *pts;
    int n;
    if (felds_calib_points_read(argv[optind], &pts, &n, &err) != FELDS_OK)
        return cli_report(&err);
    struct felds_camera_spec cam = {.read_noise = 1, .gain = 4};
    snprintf(cam.name, sizeof cam.name, "calibrated");
    struct felds_calib_result res;
    int st = felds_calibrate(pts, n, width, height, lens, &cam, &res, &err);
    free(pts);
    if (st == FELDS_OK)
        st = felds_camera_write_yaml(&cam, co.out_dir, &err);
    if (st != FELDS_OK) {
        if (!err.source[0])
            felds_error_locate(&err, argv[optind], 0, NULL);
        return cli_report(&err);
    }
    double P[3][4], K[3][3] = {{cam.fx, 0, cam.cx}, {0, cam.fy, cam.cy}, {0, 0, 1}};
    felds_camera_matrix(&cam, P);
    if (co.json) {
        struct json j;
        json_init(&j, stdout);
        json_object_begin(&j, NULL);
        json_number(&j, "rms_px", res.rms_px);
        json_number(&j, "dlt_rms_px", res.dlt_rms_px);
        json_int(&j, "points", res.points);
        json_int(&j, "iterations", res.iterations);
        json_matrix(&j, "P", &P[0][0], 3, 4);
        json_matrix(&j, "K", &K[0][0], 3, 3);
        const double d[5] = {cam.k1, cam.k2, cam.p1, cam.p2, cam.k3};
        json_numbers(&j, "distortion", d, 5);
        json_numbers(&j, "position_m", cam.position, 3);
        json_string(&j, "file", co.out_dir);
        json_object_end(&j);
        return 0;
    }
    printf("%d points: reprojection rms %.3f px (%.3f px by the DLT alone, %d iterations)\n"
           "fx %.2f, fy %.2f, cx %.2f, cy %.2f px; k1 %.4g, k2 %.4g; the camera at (%.4f, %.4f, "
           "%.4f) m\nwrote %s\n",
           res.points, res.rms_px, res.dlt_rms_px, res.iterations, cam.fx, cam.fy, cam.cx, cam.cy,
           cam.k1, cam.k2, cam.position[0], cam.position[1], cam.position[2], co.out_dir);
    return 0;
}

#define MAX_CAMERAS 16

static int by_value(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

static int triangulate(int argc, char **argv)
{
    static const struct option options[] = {{"camera", required_argument, NULL, OPT_CAMERA},
                                            {"detections", required_argument, NULL, OPT_DETECTIONS},
                                            {"sigma", required_argument, NULL, OPT_SIGMA},
                                            {"probe-radius", required_argument, NULL,
                                             OPT_PROBE_RADIUS},
                                            CLI_COMMON_OPTIONS,
                                            {0, 0, 0, 0}};
    struct cli_common co = {0};
    const char *camera[MAX_CAMERAS], *dets[MAX_CAMERAS];
    int ncam = 0, ndet = 0, c, code;
    double sigma = 0.1, radius = 0;
    cli_options_begin();
    while ((code = cli_next_option(argc, argv, options, &cli_track_command, &co, &c)) ==
           CLI_OPTION) {
        if ((c == OPT_CAMERA && ncam == MAX_CAMERAS) || (c == OPT_DETECTIONS && ndet == MAX_CAMERAS))
            return cli_usage(&cli_track_command, "at most %d cameras", MAX_CAMERAS);
        if (c == OPT_CAMERA)
            camera[ncam++] = optarg;
        else if (c == OPT_DETECTIONS)
            dets[ndet++] = optarg;
        else if (c == OPT_PROBE_RADIUS) {
            if (cli_quantity("probe-radius", optarg, "m", &radius) ||
                (!(radius > 0) && cli_usage(&cli_track_command, "--probe-radius must be > 0")))
                return 2;
        } else if (parse_list("sigma", optarg, &sigma, 1) || (!(sigma > 0) && cli_usage(&cli_track_command, "--sigma must be > 0")))
            return 2;
    }
    if (code != CLI_DONE)
        return code;
    if (ncam < 2 || ncam != ndet)
        return cli_usage(&cli_track_command, "triangulate needs two or more --camera, each with "
                                             "its --detections");
    if (optind != argc)
        return cli_usage(&cli_track_command, "triangulate takes no other argument ('%s')",
                         argv[optind]);
    if (!co.out_dir)
        return cli_usage(&cli_track_command, "triangulate needs --out TRAJ.csv");
    struct felds_error err;
    felds_error_clear(&err);
    struct felds_camera_spec cams[MAX_CAMERAS];
    struct felds_detection *d[MAX_CAMERAS] = {NULL};
    long counts[MAX_CAMERAS];
    int st = FELDS_OK;
    for (int i = 0; i < ncam && st == FELDS_OK; i++)
        if ((st = felds_camera_read_yaml(camera[i], &cams[i], &err)) == FELDS_OK &&
            (st = felds_detections_read(dets[i], &d[i], &counts[i], &err)) == FELDS_OK)
            st = felds_detections_time(d[i], counts[i], cams[i].start, cams[i].fps, &err);
    struct felds_track_point *pts = NULL;
    long n = 0;
    if (st == FELDS_OK)
        st = felds_triangulate_tracks(cams, (const struct felds_detection *const *)d, counts,
                                      ncam, sigma, radius, &pts, &n, &err);
    for (int i = 0; i < ncam; i++)
        free(d[i]);
    double *rows = st == FELDS_OK ? malloc(sizeof(double) * 7 * (size_t)(n ? n : 1)) : NULL;
    if (st == FELDS_OK && !rows)
        st = felds_error_set(&err, FELDS_ERR_NOMEM, "out of memory");
    for (long i = 0; rows && i < n; i++) {
        double *r = rows + 7 * i;
        r[0] = pts[i].t, r[1] = pts[i].X[0], r[2] = pts[i].X[1], r[3] = pts[i].X[2];
        r[4] = pts[i].error_m, r[5] = pts[i].rms_px, r[6] = pts[i].cameras;
    }
    static const char *const cols[] = {"t_s", "x_m", "y_m", "z_m", "err_m", "rms_px", "cameras"};
    if (st == FELDS_OK)
        st = felds_csv_write(co.out_dir, cols, 7, (int)n, rows, &err);
    char fig[FELDS_PATH_MAX] = "";
    if (st == FELDS_OK && n > 1) { /* the path seen from the side: x and y against the height */
        double *xs = malloc(sizeof(double) * 3 * (size_t)n);
        if (!xs)
            st = felds_error_set(&err, FELDS_ERR_NOMEM, "out of memory");
        for (long i = 0; xs && i < n; i++)
            xs[i] = 1e3 * pts[i].X[2], xs[n + i] = 1e3 * pts[i].X[0], xs[2 * n + i] = 1e3 * pts[i].X[1];
        static const char *const labels[2] = {"x", "y"};
        const double *y[2] = {xs ? xs + n : NULL, xs ? xs + 2 * n : NULL};
        int got = xs ? figure_beside(co.out_dir, "_path.png", "The probe's path", "z (mm)",
                                     "lateral (mm)", xs, y, labels, 2, n, fig, sizeof fig, &err)
                     : FELDS_OK;
        if (got == 1)
            fig[0] = '\0';
        else if (got != 0 && xs)
            st = got;
        free(xs);
    }
    double median = NAN;
    if (st == FELDS_OK && n > 0) { /* the median error, on a copy */
        for (long i = 0; i < n; i++)
            rows[i] = pts[i].error_m;
        qsort(rows, (size_t)n, sizeof *rows, by_value);
        median = rows[n / 2];
    }
    free(rows);
    free(pts);
    if (st != FELDS_OK)
        return cli_report(&err);
    if (co.json) {
        struct json j;
        json_init(&j, stdout);
        json_object_begin(&j, NULL);
        json_int(&j, "points", n);
        json_number(&j, "median_err_m", median);
        json_string(&j, "file", co.out_dir);
        if (fig[0])
            json_string(&j, "figure", fig);
        json_object_end(&j);
        return 0;
    }
    printf("%ld points from %d cameras, median error %.3g mm\nwrote %s\n", n, ncam, 1e3 * median,
           co.out_dir);
    if (fig[0])
        printf("  %s\n", fig);
    return 0;
}

/* The smoothing options both smooth and friction take. */
static int smoothing_option(int c, struct felds_smooth_options *so)
{
    static const char *const methods[] = {"moving", "repeated", "savgol"};
    if (c == OPT_METHOD) {
        int k = 0;
        while (k < 3 && strcmp(optarg, methods[k]) != 0)
            k++;
        if (k == 3)
            return cli_usage(&cli_track_command, "--method: moving, repeated or savgol");
        so->method = (enum felds_smooth_method)k;
        return 0;
    }
    int *v = c == OPT_WINDOW ? &so->window : c == OPT_PASSES ? &so->passes : &so->order;
    return cli_count(c == OPT_WINDOW ? "window" : c == OPT_PASSES ? "passes" : "order", optarg, v);
}

#define SMOOTHING_OPTIONS                                                                          \
    {"method", required_argument, NULL, OPT_METHOD},                                               \
        {"window", required_argument, NULL, OPT_WINDOW},                                           \
        {"passes", required_argument, NULL, OPT_PASSES},                                           \
    {                                                                                              \
        "order", required_argument, NULL, OPT_ORDER                                                \
    }

/* The path of argv[optind] smoothed: t, raw, pos, vel, acc (n x 3 each but t), malloc'd. */
struct smoothed {
    double *t, *raw, *pos, *vel, *acc;
    long n;
};

static void smoothed_free(struct smoothed *s)
{
    free(s->t), free(s->raw), free(s->pos), free(s->vel), free(s->acc);
}

static int smooth_path(const char *file, const struct felds_smooth_options *so,
                       struct smoothed *s, struct felds_error *err)
{
    memset(s, 0, sizeof *s);
    int st = felds_path_read(file, &s->t, &s->raw, &s->n, err);
    if (st != FELDS_OK)
        return st;
    size_t size = sizeof(double) * 3 * (size_t)s->n;
    s->pos = malloc(size), s->vel = malloc(size), s->acc = malloc(size);
    if (!s->pos || !s->vel || !s->acc)
        return felds_error_set(err, FELDS_ERR_NOMEM, "out of memory");
    st = felds_smooth(s->t, s->raw, s->n, 3, so, s->pos, s->vel, s->acc, err);
    if (st != FELDS_OK && !err->source[0])
        felds_error_locate(err, file, 0, NULL);
    return st;
}

static int smooth(int argc, char **argv)
{
    static const struct option options[] = {SMOOTHING_OPTIONS, CLI_COMMON_OPTIONS, {0, 0, 0, 0}};
    struct cli_common co = {0};
    struct felds_smooth_options so = {FELDS_SMOOTH_SAVGOL, 0, 1, 2};
    int c, code;
    cli_options_begin();
    while ((code = cli_next_option(argc, argv, options, &cli_track_command, &co, &c)) ==
           CLI_OPTION)
        if (smoothing_option(c, &so))
            return 2;
    if (code != CLI_DONE)
        return code;
    if (optind != argc - 1)
        return cli_usage(&cli_track_command, "smooth needs one TRAJ.csv");
    if (!so.window)
        return cli_usage(&cli_track_command, "smooth needs --window N");
    if (!co.out_dir)
        return cli_usage(&cli_track_command, "smooth needs --out SMOOTH.csv");
    struct felds_error err;
    felds_error_clear(&err);
    struct smoothed s;
    int st = smooth_path(argv[optind], &so, &s, &err);
    double *rows = st == FELDS_OK ? malloc(sizeof(double) * 10 * (size_t)s.n) : NULL;
    if (st == FELDS_OK && !rows)
        st = felds_error_set(&err, FELDS_ERR_NOMEM, "out of memory");
    for (long i = 0; rows && i < s.n; i++) {
        double *r = rows + 10 * i;
        r[0] = s.t[i];
        for (int k = 0; k < 3; k++)
            r[1 + k] = s.pos[3 * i + k], r[4 + k] = s.vel[3 * i + k], r[7 + k] = s.acc[3 * i + k];
    }
    static const char *const cols[] = {"t_s",    "x_m",    "y_m",     "z_m",     "vx_m_s",
                                       "vy_m_s", "vz_m_s", "ax_m_s2", "ay_m_s2", "az_m_s2"};
    if (st == FELDS_OK)
        st = felds_csv_write(co.out_dir, cols, 10, (int)s.n, rows, &err);
    /* the figures: each quantity's three components against time, in mm or m/s^2 */
    static const char *const what[3][4] = {
        {"_position.png", "Position", "position (mm)", "x y z"},
        {"_velocity.png", "Velocity", "velocity (mm/s)", "vx vy vz"},
        {"_acceleration.png", "Acceleration", "acceleration (m/s^2)", "ax ay az"}};
    static const char *const labels[3][3] = {{"x", "y", "z"}, {"vx", "vy", "vz"}, {"ax", "ay", "az"}};
    char figs[3][FELDS_PATH_MAX];
    int nfigs = 0, no_figures = 0;
    for (int q = 0; q < 3 && st == FELDS_OK && rows; q++) {
        const double *src = q == 0 ? s.pos : q == 1 ? s.vel : s.acc, *y[3];
        double scale = q < 2 ? 1e3 : 1;
        for (int k = 0; k < 3; k++) { /* the rows' room, reused: one component a column */
            double *col = rows + (size_t)k * s.n;
            for (long i = 0; i < s.n; i++)
                col[i] = scale * src[3 * i + k];
            y[k] = col;
        }
        int got = figure_beside(co.out_dir, what[q][0], what[q][1], "time (s)", what[q][2], s.t,
                                y, labels[q], 3, s.n, figs[nfigs], sizeof figs[nfigs], &err);
        if (got == 1)
            no_figures = 1;
        else if (got == 0)
            nfigs++;
        else
            st = got;
    }
    free(rows);
    long n = s.n;
    smoothed_free(&s);
    if (st != FELDS_OK)
        return cli_report(&err);
    if (co.json) {
        struct json j;
        json_init(&j, stdout);
        json_object_begin(&j, NULL);
        json_int(&j, "samples", n);
        json_string(&j, "file", co.out_dir);
        json_array_begin(&j, "figures");
        for (int i = 0; i < nfigs; i++)
            json_string(&j, NULL, figs[i]);
        json_array_end(&j);
        json_object_end(&j);
    } else {
        printf("%ld samples smoothed\nwrote %s\n", n, co.out_dir);
        for (int i = 0; i < nfigs; i++)
            printf("  %s\n", figs[i]);
        if (no_figures)
            printf("(no figures: felds was built without them)\n");
    }
    return 0;
}

static int friction(int argc, char **argv)
{
    static const struct option options[] = {{"from", required_argument, NULL, OPT_FROM},
                                            {"to", required_argument, NULL, OPT_TO},
                                            {"mass", required_argument, NULL, OPT_MASS},
                                            {"axis", required_argument, NULL, OPT_AXIS},
                                            SMOOTHING_OPTIONS,
                                            CLI_COMMON_OPTIONS,
                                            {0, 0, 0, 0}};
    struct cli_common co = {0};
    struct felds_smooth_options so = {FELDS_SMOOTH_REPEATED, 3, 11, 2};
    double t0 = NAN, t1 = NAN, mass = NAN;
    int c, code, axis = 2, bad = 0;
    cli_options_begin();
    while ((code = cli_next_option(argc, argv, options, &cli_track_command, &co, &c)) ==
           CLI_OPTION) {
        if (c == OPT_FROM)
            bad = cli_quantity("from", optarg, "s", &t0);
        else if (c == OPT_TO)
            bad = cli_quantity("to", optarg, "s", &t1);
        else if (c == OPT_MASS)
            bad = cli_quantity("mass", optarg, "kg", &mass) ||
                  (!(mass > 0) && cli_usage(&cli_track_command, "--mass must be > 0"));
        else if (c == OPT_AXIS)
            bad = (strlen(optarg) != 1 || !strchr("xyz", optarg[0]))
                      ? cli_usage(&cli_track_command, "--axis: x, y or z")
                      : (axis = optarg[0] - 'x', 0);
        else
            bad = smoothing_option(c, &so);
        if (bad)
            return 2;
    }
    if (code != CLI_DONE)
        return code;
    if (optind != argc - 1)
        return cli_usage(&cli_track_command, "friction needs one TRAJ.csv");
    if (isnan(t0) || isnan(t1) || isnan(mass))
        return cli_usage(&cli_track_command, "friction needs --from, --to and --mass");
    struct felds_error err;
    felds_error_clear(&err);
    struct smoothed s;
    int st = smooth_path(argv[optind], &so, &s, &err);
    struct felds_friction fr;
    if (st == FELDS_OK) { /* the one axis, out of the three */
        for (long i = 0; i < s.n; i++)
            s.raw[i] = s.raw[3 * i + axis], s.vel[i] = s.vel[3 * i + axis],
            s.acc[i] = s.acc[3 * i + axis];
        st = felds_friction(s.t, s.raw, s.vel, s.acc, s.n, t0, t1, mass, &fr, &err);
    }
    smoothed_free(&s);
    if (st != FELDS_OK)
        return cli_report(&err);
    if (co.json) {
        struct json j;
        json_init(&j, stdout);
        json_object_begin(&j, NULL);
        json_number(&j, "accel_time_avg", fr.accel_time_avg);
        json_number(&j, "accel_point_avg", fr.accel_point_avg);
        json_number(&j, "accel_fit", fr.accel_fit);
        json_number(&j, "accel_fit_err", fr.accel_fit_err);
        json_number(&j, "force", fr.force);
        json_number(&j, "force_err", fr.force_err);
        json_int(&j, "samples", fr.samples);
        json_object_end(&j);
        return 0;
    }
    printf("%ld samples: acceleration %.4g m/s^2 (time average), %.4g m/s^2 (average of the "
           "samples), %.4g +- %.2g m/s^2 (the parabola); force %.4g +- %.2g N\n",
           fr.samples, fr.accel_time_avg, fr.accel_point_avg, fr.accel_fit, fr.accel_fit_err,
           fr.force, fr.force_err);
    return 0;
}

static int lateral(int argc, char **argv)
{
    static const struct option options[] = {{"min-lateral", required_argument, NULL, OPT_MIN_LATERAL},
                                            CLI_COMMON_OPTIONS,
                                            {0, 0, 0, 0}};
    struct cli_common co = {0};
    double floor_m = FELDS_BEND_MIN_LATERAL;
    int c, code;
    cli_options_begin();
    while ((code = cli_next_option(argc, argv, options, &cli_track_command, &co, &c)) ==
           CLI_OPTION)
        if (cli_quantity("min-lateral", optarg, "m", &floor_m) ||
            (!(floor_m >= 0) && cli_usage(&cli_track_command, "--min-lateral must be >= 0")))
            return 2;
    if (code != CLI_DONE)
        return code;
    if (optind != argc - 1)
        return cli_usage(&cli_track_command, "lateral needs one TRAJ.csv");
    struct felds_error err;
    felds_error_clear(&err);
    double *t, *xyz;
    long n;
    struct felds_bend b;
    int st = felds_path_read(argv[optind], &t, &xyz, &n, &err);
    if (st == FELDS_OK)
        st = felds_path_bend(xyz, n, floor_m, &b, &err);
    int small = st == FELDS_OK && !b.found && b.max_lateral < floor_m; /* no bend to see */
    if (st != FELDS_OK && !err.source[0])
        felds_error_locate(&err, argv[optind], 0, NULL);
    double *z = st == FELDS_OK ? malloc(sizeof(double) * 4 * (size_t)n) : NULL;
    if (st == FELDS_OK && !z)
        st = felds_error_set(&err, FELDS_ERR_NOMEM, "out of memory");
    int figure = 0;
    if (st == FELDS_OK && co.out_dir) { /* the displacement, and the two lines through it */
        double *d = z + n, *l1 = z + 2 * n, *l2 = z + 3 * n;
        double zb = b.height, db = 0;
        for (long i = 0; i < n; i++) {
            z[i] = 1e3 * xyz[3 * i + 2];
            d[i] = 1e3 * hypot(xyz[3 * i] - xyz[0], xyz[3 * i + 1] - xyz[1]);
        }
        /* the lines as drawn: through the bend's point, at their slopes */
        for (long i = 0; i < b.at; i++)
            db += (d[i] - b.slope_before * (z[i] - 1e3 * zb)) / b.at;
        for (long i = 0; i < n; i++) {
            double dz = z[i] - 1e3 * zb;
            l1[i] = i < b.at ? db + b.slope_before * dz : NAN;
            l2[i] = i >= b.at ? db + b.slope_after * dz : NAN;
        }
        struct felds_plot_series series[3] = {{z, d, (int)n, "measured", 0},
                                              {z, l1, (int)b.at, "before the bend", 1},
                                              {z + b.at, l2 + b.at, (int)(n - b.at), "after", 1}};
        struct felds_plot plot = {.title = "Lateral displacement against height (Fig. 5.20)",
                                  .xlabel = "z (mm)",
                                  .ylabel = "lateral displacement (mm)",
                                  .series = series,
                                  .nseries = b.found ? 3 : 1,
                                  .markers = b.found ? (double[]){1e3 * zb} : NULL,
                                  .nmarkers = b.found};
        st = felds_plot_write(&plot, co.out_dir, &err);
        figure = st == FELDS_OK;
    }
    free(z), free(t), free(xyz);
    if (st != FELDS_OK)
        return cli_report(&err);
    if (co.json) {
        struct json j;
        json_init(&j, stdout);
        json_object_begin(&j, NULL);
        json_int(&j, "points", n);
        json_bool(&j, "found", b.found);
        json_number(&j, "bend_height_m", b.found ? b.height : NAN);
        json_number(&j, "slope_before", b.found ? b.slope_before : NAN);
        json_number(&j, "slope_after", b.found ? b.slope_after : NAN);
        json_number(&j, "rms_m", b.rms);
        json_number(&j, "max_lateral_m", b.max_lateral);
        if (figure)
            json_string(&j, "figure", co.out_dir);
        json_object_end(&j);
        return 0;
    }
    printf("%ld points, at most %.3f mm off the first one's line\n", n, 1e3 * b.max_lateral);
    if (b.found)
        printf("the path bends at z = %.1f mm: %.4f mm across per mm along before, %.4f after\n",
               1e3 * b.height, b.slope_before, b.slope_after);
    else if (small)
        printf("no bend: the path stays within %.3g mm of where it started\n", 1e3 * floor_m);
    else
        printf("no bend: one straight line fits about as well as two, or the path moves no\n"
               "more across the axis than 10 times its own noise\n");
    if (figure)
        printf("wrote %s\n", co.out_dir);
    return 0;
}

static int run(int argc, char **argv)
{
    static const struct cli_subcommand subs[] = {
        {"detect", detect},     {"flash", flash},       {"calibrate", calibrate},
        {"triangulate", triangulate}, {"smooth", smooth}, {"friction", friction},
        {"lateral", lateral}};
    return cli_dispatch(&cli_track_command, subs, 7, argc, argv);
}
