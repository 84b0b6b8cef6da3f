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
    "                          [--roi X0:Y0:X1:Y1] [--min-score S] --out FILE.csv [--json]\n"
    "       felds track flash INPUT [--fps F] [--t0 T] [--exposure T] [--json]\n"
    "       felds track calibrate POINTS.csv --size WxH [--lens none|k1|k1k2|full]\n"
    "                             --out CAMERA.yaml [--json]\n"
    "       felds track triangulate --camera A.yaml --detections A.csv --camera B.yaml\n"
    "                               --detections B.csv [...] [--sigma PX] --out TRAJ.csv\n"
    "                               [--json]\n"
    "       felds track smooth TRAJ.csv --method moving|repeated|savgol --window N\n"
    "                          [--passes K] [--order P] --out SMOOTH.csv [--json]\n"
    "       felds track friction TRAJ.csv --from T0 --to T1 --mass M [--axis x|y|z]\n"
    "                            [--method ... --window N --passes K --order P] [--json]\n\n"
    "INPUT is a video (any format FFmpeg reads: MP4/H.264, MKV, AVI) or a folder of PNG, PGM\n"
    "or PPM frames in the order of their names. Frame k is at T0 + k / F with --fps, else at\n"
    "the video's own time stamps plus T0 (a folder needs --fps). Pixels: the centre of the\n"
    "top-left pixel is (0, 0), u to the right, v down.\n\n"
    "detect: the probe in every frame (thesis §4.3.2): a circle Hough transform along the\n"
    "gradient, the circle refined to sub-pixel edge points by a robust least-squares fit, and\n"
    "tracking (a window where the last frames say it will be, else the whole frame again).\n"
    "--radius in pixels (default 8 to a quarter of the frame), --roi where to look first,\n"
    "--min-score the share of the circle's edge that must be found (default 0.6): a probe\n"
    "hidden, smeared or mostly out of the frame gets no detection. Writes FILE.csv\n"
    "(frame,t_s,u_px,v_px,radius_px,score, one row per detection). JSON: {frames, detected,\n"
    "searched, tracked, fps_processed, file}.\n\n"
    "flash: the LED flash that synchronises the cameras (§5.1.1): the first frame it lights\n"
    "and, with the camera's --exposure, when it began within that frame's exposure. JSON:\n"
    "{frame, t_s, onset_s, sigma_s, frames_lit, lift} (nulls without a flash).\n\n"
    "calibrate: a camera from 6 or more known points not in one plane (POINTS.csv:\n"
    "x_m,y_m,z_m,u_px,v_px, as felds synth writes calibration.csv): the direct linear\n"
    "transform, then Levenberg-Marquardt with the lens's distortion (--lens, default k1k2).\n"
    "Writes CAMERA.yaml (felds synth's camera.yaml format). JSON: {rms_px, dlt_rms_px,\n"
    "points, iterations, P, K, distortion, position_m, file}.\n\n"
    "triangulate: the probe's path from two or more calibrated cameras, each with its\n"
    "detections (felds track detect's CSV, times on one clock: --t0 from the flash), paired\n"
    "by time: at every time a camera saw it, the cameras that saw it then, or when fewer\n"
    "than two did, the others interpolated between their frames. --sigma: the detections'\n"
    "pixel error for err_m (default 0.1). Writes TRAJ.csv (t_s,x_m,y_m,z_m,err_m,rms_px,\n"
    "cameras: bit i for the i-th --camera). JSON: {points, median_err_m, file}.\n\n"
    "smooth: the path (t_s,x_m,y_m,z_m) smoothed and differentiated, its steps even or not:\n"
    "moving (the straight line through a window of N samples: the moving average on even\n"
    "steps), repeated (that, K times over: the thesis's 3 samples 11 times), savgol\n"
    "(Savitzky-Golay, a polynomial of order P through the window, its derivatives its\n"
    "own). Writes SMOOTH.csv (t_s,x_m,y_m,z_m,vx_m_s,vy_m_s,vz_m_s,ax_m_s2,ay_m_s2,ax_m_s2).\n"
    "friction (eq. 5.2): over [T0, T1] on one axis (default z), the time average of the\n"
    "smoothed deceleration (v_end - v_start) / dt and the average of its samples (default\n"
    "smoothing: repeated, 3 samples, 11 passes), and the parabola fitted to the raw\n"
    "positions with its standard error; force = M x the fit. JSON: {accel_time_avg,\n"
    "accel_point_avg, accel_fit, accel_fit_err, force, force_err, samples}.\n"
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
    OPT_SIZE,
    OPT_LENS,
    OPT_CAMERA,
    OPT_DETECTIONS,
    OPT_SIGMA,
    OPT_METHOD,
    OPT_WINDOW,
    OPT_PASSES,
    OPT_ORDER,
    OPT_FROM,
    OPT_TO,
    OPT_MASS,
    OPT_AXIS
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

static int detect(int argc, char **argv)
{
    static const struct option options[] = {{"fps", required_argument, NULL, OPT_FPS},
                                            {"t0", required_argument, NULL, OPT_T0},
                                            {"radius", required_argument, NULL, OPT_RADIUS},
                                            {"roi", required_argument, NULL, OPT_ROI},
                                            {"min-score", required_argument, NULL, OPT_SCORE},
                                            CLI_COMMON_OPTIONS,
                                            {0, 0, 0, 0}};
    struct cli_common co = {0};
    struct timing tm = {0, 0};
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
    static const char *const cols[] = {"frame", "t_s", "u_px", "v_px", "radius_px", "score"};
    struct felds_csv csv;
    int st = felds_csv_open(&csv, co.out_dir, cols, 6, &err);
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
            double row[6] = {(double)n, t, circle.u, circle.v, circle.radius, circle.score};
            st = felds_csv_row(&csv, row);
            if (st != FELDS_OK)
                st = felds_error_set(&err, st, "%s: cannot write", co.out_dir);
            found++;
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
    if (st == FELDS_OK)
        st = felds_csv_commit(&csv, &err);
    else
        felds_csv_abort(&csv);
    if (st != FELDS_OK)
        return cli_report(&err);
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
        json_object_end(&j);
        return 0;
    }
    printf("%ld frames (%d x %d), the probe in %ld: %ld found in the tracking window, %ld "
           "searched whole; %.0f frames/s\nwrote %s\n",
           n, info.width, info.height, found, tr.tracked, tr.searched, fps, co.out_dir);
    return 0;
}

static int flash(int argc, char **argv)
{
    static const struct option options[] = {{"fps", required_argument, NULL, OPT_FPS},
                                            {"t0", required_argument, NULL, OPT_T0},
                                            {"exposure", required_argument, NULL, OPT_EXPOSURE},
                                            CLI_COMMON_OPTIONS,
                                            {0, 0, 0, 0}};
    struct cli_common co = {0};
    struct timing tm = {0, 0};
    double exposure = 0;
    int c, code, bad = 0;
    cli_options_begin();
    while ((code = cli_next_option(argc, argv, options, &cli_track_command, &co, &c)) ==
           CLI_OPTION) {
        if (c == OPT_EXPOSURE)
            bad = cli_quantity("exposure", optarg, "s", &exposure) ||
                  (!(exposure > 0) && cli_usage(&cli_track_command, "--exposure must be > 0"));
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
    if ((code = open_input(argc, argv, &tm, &frames, &info, &err)) != 0)
        return code;
    long n = 0, cap = 0;
    double *level = NULL, *ts = NULL, t;
    const unsigned char *px;
    int got, st = FELDS_OK;
    while ((got = felds_frames_next(frames, &px, &t, &err)) == 1) {
        if (n == cap) {
            cap = cap ? 2 * cap : 1024;
            double *l = realloc(level, sizeof *l * (size_t)cap), *tt = l ? realloc(ts, sizeof *tt * (size_t)cap) : NULL;
            level = l ? l : level, ts = tt ? tt : ts;
            if (!l || !tt) {
                st = felds_error_set(&err, FELDS_ERR_NOMEM, "out of memory");
                break;
            }
        }
        level[n] = felds_frame_mean(px, info.width, info.height), ts[n++] = t;
    }
    felds_frames_close(frames);
    if (st == FELDS_OK && got < 0)
        st = got;
    struct felds_flash_found fl;
    if (st == FELDS_OK)
        st = felds_flash_find(level, ts, n, exposure, &fl, &err);
    free(level), free(ts);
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

static int triangulate(int argc, char **argv)
{
    static const struct option options[] = {{"camera", required_argument, NULL, OPT_CAMERA},
                                            {"detections", required_argument, NULL, OPT_DETECTIONS},
                                            {"sigma", required_argument, NULL, OPT_SIGMA},
                                            CLI_COMMON_OPTIONS,
                                            {0, 0, 0, 0}};
    struct cli_common co = {0};
    const char *camera[MAX_CAMERAS], *dets[MAX_CAMERAS];
    int ncam = 0, ndet = 0, c, code;
    double sigma = 0.1;
    cli_options_begin();
    while ((code = cli_next_option(argc, argv, options, &cli_track_command, &co, &c)) ==
           CLI_OPTION) {
        if ((c == OPT_CAMERA && ncam == MAX_CAMERAS) || (c == OPT_DETECTIONS && ndet == MAX_CAMERAS))
            return cli_usage(&cli_track_command, "at most %d cameras", MAX_CAMERAS);
        if (c == OPT_CAMERA)
            camera[ncam++] = optarg;
        else if (c == OPT_DETECTIONS)
            dets[ndet++] = optarg;
        else if (parse_list("sigma", optarg, &sigma, 1) || (!(sigma > 0) && cli_usage(&cli_track_command, "--sigma must be > 0")))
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
        if ((st = felds_camera_read_yaml(camera[i], &cams[i], &err)) == FELDS_OK)
            st = felds_detections_read(dets[i], &d[i], &counts[i], &err);
    struct felds_track_point *pts = NULL;
    long n = 0;
    if (st == FELDS_OK)
        st = felds_triangulate_tracks(cams, (const struct felds_detection *const *)d, counts,
                                      ncam, sigma, &pts, &n, &err);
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
    double median = NAN;
    if (st == FELDS_OK && n > 0) { /* the median error, on a copy */
        for (long i = 0; i < n; i++)
            rows[i] = pts[i].error_m;
        for (long i = 1; i < n; i++) /* insertion sort: a path is a few thousand points */
            for (long k = i; k > 0 && rows[k - 1] > rows[k]; k--) {
                double tmp = rows[k];
                rows[k] = rows[k - 1], rows[k - 1] = tmp;
            }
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
        json_object_end(&j);
        return 0;
    }
    printf("%ld points from %d cameras, median error %.3g mm\nwrote %s\n", n, ncam, 1e3 * median,
           co.out_dir);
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
        json_object_end(&j);
    } else {
        printf("%ld samples smoothed\nwrote %s\n", n, co.out_dir);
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

static int run(int argc, char **argv)
{
    static const struct cli_subcommand subs[] = {
        {"detect", detect},           {"flash", flash},   {"calibrate", calibrate},
        {"triangulate", triangulate}, {"smooth", smooth}, {"friction", friction}};
    return cli_dispatch(&cli_track_command, subs, 6, argc, argv);
}
