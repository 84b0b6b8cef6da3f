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
    "       felds track flash INPUT [--fps F] [--t0 T] [--exposure T] [--json]\n\n"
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
    "{frame, t_s, onset_s, sigma_s, frames_lit, lift} (nulls without a flash).\n"
    "docs/tracking.md.\n";

const struct cli_command cli_track_command = {"track", run,
                                              "the probe and the flash in a camera's frames",
                                              help_text};

enum { OPT_FPS = OPT_FIRST_COMMAND_OPTION, OPT_T0, OPT_RADIUS, OPT_ROI, OPT_SCORE, OPT_EXPOSURE };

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

static int run(int argc, char **argv)
{
    static const struct cli_subcommand subs[] = {{"detect", detect}, {"flash", flash}};
    return cli_dispatch(&cli_track_command, subs, 2, argc, argv);
}
