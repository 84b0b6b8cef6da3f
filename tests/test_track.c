/* Tracking: the probe found in rendered frames against the camera's own silhouette of it
 * (its centroid and the radius of its area), nothing found where it is not, the tracker's
 * window, the flash's frame and onset, and the PGM/PPM reader. */
#define _POSIX_C_SOURCE 200809L
#define FELDS_TEST_SCRATCH "track"
#include "felds_test.h"

#include "felds/calib.h"
#include "felds/camera.h"
#include "felds/config.h"
#include "felds/constants.h"
#include "felds/smooth.h"
#include "felds/media.h"
#include "felds/render.h"
#include "felds/track.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* A small deterministic noise: the sum of three uniform deviates, rms 1/2 (Irwin-Hall). */
static double noise(unsigned *state)
{
    double s = 0;
    for (int i = 0; i < 3; i++) {
        *state = *state * 1664525u + 1013904223u;
        s += (*state >> 8) / 16777216.0 - 0.5;
    }
    return s;
}

enum { ROWS = 41 };

/* A probe on a straight path: 0.3 m/s up towards the magnet, a little aside. */
struct path {
    double rows[ROWS][FELDS_TRAJECTORY_COLUMNS];
    struct felds_trajectory tr;
    struct felds_scene scene;
};

static void straight_path(struct path *p, double z0, unsigned long long seed)
{
    memset(p, 0, sizeof *p);
    for (int i = 0; i < ROWS; i++) {
        double t = 0.005 * i, *r = p->rows[i];
        r[0] = t, r[1] = 0.004 + 0.01 * t, r[2] = -0.003, r[3] = z0 - 0.3 * t;
        r[4] = 0.01, r[5] = 0, r[6] = -0.3;
    }
    p->tr = (struct felds_trajectory){.dt = 0.005, .n = ROWS, .cap = ROWS, .rows = &p->rows[0][0]};
    p->scene = (struct felds_scene){.path = &p->tr, .probe_radius = 0.025, .face_radius = 0.04,
                                    .magnet_length = 0.03, .seed = seed};
}

/* A Photron-like camera at distance d from the axis, looking at height z. */
static struct felds_camera_spec camera_at(double d, double z, double read_noise)
{
    struct felds_camera_spec cam = {.width = 512, .height = 512, .fps = 1000, .exposure = 5e-4,
                                    .fx = 1000, .fy = 1000, .cx = 258.3, .cy = 252.9,
                                    .k1 = -0.02, .read_noise = read_noise, .gain = 30};
    strcpy(cam.name, "test");
    double pos[3] = {d, 0.01, z}, target[3] = {0, 0, z};
    assert_int_equal(felds_camera_look_at(&cam, pos, target, 0, NULL), FELDS_OK);
    return cam;
}

struct errors {
    double centre2, radius2, du, dv;
    int n, missed, tracked;
};

/* Tracks `frames` frames of the path and sets each detection against the silhouette. */
static void track_path(const struct felds_camera_spec *cam, const struct path *p, int frames,
                       double r_min, double r_max, struct errors *e)
{
    struct felds_render_view *view;
    assert_int_equal(felds_render_view_create(cam, &p->scene, &view, NULL), FELDS_OK);
    unsigned char *px = malloc((size_t)cam->width * cam->height);
    struct felds_detect_options opt;
    felds_detect_options_default(&opt);
    opt.r_min = r_min, opt.r_max = r_max;
    struct felds_tracker tr;
    felds_tracker_init(&tr, &opt);
    memset(e, 0, sizeof *e);
    for (int k = 0; k < frames; k++) {
        assert_int_equal(felds_render_frame(view, &p->scene, 0, k, px, NULL), FELDS_OK);
        double t = cam->start + k / cam->fps, centre[3];
        felds_scene_probe(&p->scene, t, centre);
        struct felds_sphere_image im;
        assert_int_equal(felds_camera_sphere(cam, centre, p->scene.probe_radius, &im), 0);
        struct felds_circle c;
        int got = felds_tracker_frame(&tr, px, cam->width, cam->height, t, &c, NULL);
        assert_true(got >= 0);
        if (!got) {
            e->missed++;
            continue;
        }
        double du = c.u - im.area_u, dv = c.v - im.area_v, dr = c.radius - im.radius;
        e->centre2 += du * du + dv * dv, e->radius2 += dr * dr, e->n++;
        e->du += du, e->dv += dv;
    }
    e->tracked = (int)tr.tracked;
    free(px);
    felds_render_view_free(view);
}

/* A 30-60 px probe at the renders' grey levels of noise (1.2 to 4 DN): the centre within
 * 0.1 px rms, the radius within 0.3 px, every frame found, all but the first in the
 * tracking window. */
static void test_sub_pixel_accuracy(void **state)
{
    (void)state;
    const double distance[3] = {0.42, 0.55, 0.8}, noise[3] = {1.2, 2.5, 4.0};
    for (int i = 0; i < 3; i++) {
        struct felds_camera_spec cam = camera_at(distance[i], 0.06, noise[i]);
        struct path p;
        straight_path(&p, 0.1, 7 + i);
        struct errors e;
        track_path(&cam, &p, 40, 20, 80, &e);
        double rms = sqrt(e.centre2 / e.n), rr = sqrt(e.radius2 / e.n);
        printf("# %.2f m, noise %.1f DN: centre %.3f px rms (bias %.3f, %.3f), radius %.3f px "
               "rms, %d tracked\n",
               distance[i], noise[i], rms, e.du / e.n, e.dv / e.n, rr, e.tracked);
        assert_int_equal(e.missed, 0);
        assert_true(rms <= 0.1);
        assert_true(rr <= 0.3);
        assert_true(e.tracked >= 38);
    }
}

/* An image felds did not render: a disc drawn here, each pixel covered by the share of its
 * 16 x 16 sub-pixels inside it, darker or lighter than a wall that slopes across the frame,
 * with a line through the wall and noise. The disc's centre comes back within 0.03 px and
 * its radius within 0.03 px, at any sub-pixel position. */
static void test_drawn_disc(void **state)
{
    (void)state;
    enum { W = 320, H = 240 };
    static unsigned char px[W * H];
    unsigned st = 17;
    const double centres[4][3] = {{150.3, 121.7, 40.2}, {101.55, 88.05, 25.7},
                                  {210.9, 140.45, 55.1}, {160, 120, 33.33}};
    for (int c = 0; c < 4; c++) {
        double cu = centres[c][0], cv = centres[c][1], r = centres[c][2];
        double inside = c % 2 ? 40 : 200; /* darker, then lighter than the wall */
        for (int y = 0; y < H; y++)
            for (int x = 0; x < W; x++) {
                double wall = 110 + 0.1 * x - 0.05 * y + (abs(x - 60) < 2 ? -50 : 0), cover = 0;
                for (int j = 0; j < 16; j++)
                    for (int i = 0; i < 16; i++) {
                        double du = x - 0.5 + (i + 0.5) / 16 - cu, dv = y - 0.5 + (j + 0.5) / 16 - cv;
                        cover += du * du + dv * dv < r * r;
                    }
                cover /= 256;
                double value = cover * inside + (1 - cover) * wall + 2 * noise(&st);
                px[y * W + x] = (unsigned char)fmax(0, fmin(255, lround(value)));
            }
        struct felds_detect_options opt;
        felds_detect_options_default(&opt);
        opt.r_min = 15, opt.r_max = 70;
        struct felds_circle got;
        assert_int_equal(felds_detect_circle(px, W, H, &opt, &got, NULL), 1);
        printf("# drawn disc %d: centre off by %.4f, %.4f px, radius by %.4f px\n", c,
               got.u - cu, got.v - cv, got.radius - r);
        assert_abs(got.u, cu, 0.03);
        assert_abs(got.v, cv, 0.03);
        assert_abs(got.radius, r, 0.03);
        assert_true(got.score > 0.9);
    }
}

/* No probe in the frame (it is far below the view): no detection, however the wall's seams
 * and the magnet's edges line up, and however round and bright the LED flash in view is. */
static void test_nothing_where_nothing_is(void **state)
{
    (void)state;
    struct felds_config cfg; /* the built-in Photron 2, which sees the LED near its corner */
    assert_int_equal(felds_config_default(&cfg, NULL), FELDS_OK);
    assert_int_equal(felds_config_finish(&cfg, NULL), FELDS_OK);
    struct felds_camera_spec cam;
    assert_int_equal(felds_camera_from_config(&cfg, 1, &cam, NULL), FELDS_OK);
    cam.start = 0;
    struct path p;
    straight_path(&p, 0.9, 3);
    p.scene.has_flash = 1;
    p.scene.flash = cfg.flash;
    p.scene.flash.time = 0.005;
    double spot[2];
    assert_true(felds_camera_project(&cam, p.scene.flash.position, spot) > 0);
    assert_true(spot[0] > 50 && spot[0] < 460 && spot[1] > 50 && spot[1] < 460);
    struct errors e;
    track_path(&cam, &p, 30, 16, 80, &e);
    assert_int_equal(e.n, 0);
    assert_int_equal(e.missed, 30);
    /* and options that make no sense are refused */
    unsigned char px[64 * 64] = {0};
    struct felds_detect_options opt;
    felds_detect_options_default(&opt);
    struct felds_circle c;
    opt.r_min = 10, opt.r_max = 5;
    assert_int_equal(felds_detect_circle(px, 64, 64, &opt, &c, NULL), FELDS_ERR_INVALID);
    opt.r_max = 20, opt.min_score = 0;
    assert_int_equal(felds_detect_circle(px, 64, 64, &opt, &c, NULL), FELDS_ERR_INVALID);
}

/* The flash at 20.3 ms lights frame 20 (mid-exposure 20 ms, open 19.75-20.25 ms)? No: it
 * begins after that exposure closes, in the dark gap, so frame 21 is the first, lit whole,
 * and the onset is placed in the gap; a flash at 20.1 ms lights 30 % of frame 20's exposure,
 * and the onset comes back to within a few microseconds. */
/* Frame levels made here, not rendered: 100 fps, 4 ms exposures (the dark gaps 6 ms), the
 * flash lifting a frame by 80 DN times the share of its exposure that it lights, 0.2 DN of
 * noise. A flash 70 us into frame 20's exposure (1.75 % of it dark) is placed within a
 * few microseconds, not in the gap before; one in the gap is placed there, the truth within
 * 3 sigma either way. */
static void test_flash_in_part_of_an_exposure(void **state)
{
    (void)state;
    const double fps = 100, exposure = 4e-3;
    const double onsets[3] = {0.2 - 2e-3 + 70e-6, 0.2 - 2e-3 - 3.1e-3, 0.2 - 2e-3 + 1.3e-3};
    for (int c = 0; c < 3; c++) {
        double level[60], t[60];
        unsigned long long seed = 99 + c;
        for (int k = 0; k < 60; k++) {
            t[k] = k / fps;
            double lit = (t[k] + 0.5 * exposure - onsets[c]) / exposure;
            lit = lit < 0 ? 0 : lit > 1 ? 1 : lit;
            double n = 0;
            for (int q = 0; q < 12; q++) {
                seed = seed * 6364136223846793005ull + 1442695040888963407ull;
                n += (seed >> 11) / 9007199254740992.0 - 0.5;
            }
            level[k] = 40 + 80 * (k < 45 ? lit : 0) + 0.2 * n;
        }
        struct felds_flash_found f;
        assert_int_equal(felds_flash_find(level, t, 60, exposure, &f, NULL), FELDS_OK);
        printf("# flash at %.6f s: onset %.6f +- %.6f s\n", onsets[c], f.onset, f.sigma);
        assert_true(f.found);
        assert_true(fabs(f.onset - onsets[c]) <= 3 * f.sigma);
        if (c != 1)
            assert_abs(f.onset, onsets[c], 20e-6);
    }
}

/* A rolling shutter's frames made here, row by row: 720 rows read out over 8 ms, 4 ms
 * exposures at 100 fps, the flash lifting each row by 20-40 DN (not evenly: the LED lights
 * the scene unevenly) times the share of its exposure that it lights, 1 DN of noise in a
 * row's mean. Frame 20 is the first lit; its rows' shares put the onset within its
 * exposure to microseconds, where the frame's mean share alone (as a global shutter's)
 * is some 3 ms off. An exposure of 5 us, shorter than a row's step, leaves a sharp line
 * between dark and lit rows, which places it to within the step; a flash in the gap
 * between one frame's last row and the next's first (1 ms exposures) leaves every row lit
 * whole, and is placed in that gap of 1 ms (as a global shutter's would be in one of 9 ms). */
static void test_flash_rolling_shutter(void **state)
{
    (void)state;
    enum { ROWS = 720, FRAMES = 40 };
    const double fps = 100, readout = 8e-3, frame = 20 / fps;
    const struct {
        double exposure, onset, sigma; /* the sigma at most */
    } cases[3] = {{4e-3, frame - 2e-3 + 2.3e-3, 30e-6}, {5e-6, frame + 3.1e-3, 10e-6},
                  {1e-3, frame - 1e-3, 0.5e-3}};
    static double rows[FRAMES][ROWS];
    for (int c = 0; c < 3; c++) {
        const double e = cases[c].exposure, step = readout / (ROWS - 1);
        double level[FRAMES], t[FRAMES];
        unsigned long long seed = 7 + c;
        for (int k = 0; k < FRAMES; k++) {
            t[k] = k / fps, level[k] = 0;
            for (int r = 0; r < ROWS; r++) {
                double close = t[k] + 0.5 * e + r * step; /* the row's exposure ends */
                double lit = (close - cases[c].onset) / e;
                lit = lit < 0 ? 0 : lit > 1 ? 1 : lit;
                double n = 0;
                for (int q = 0; q < 12; q++) {
                    seed = seed * 6364136223846793005ull + 1442695040888963407ull;
                    n += (seed >> 11) / 9007199254740992.0 - 0.5;
                }
                rows[k][r] = 50 + (30 + 10 * sin(r / 40.0)) * (k < 30 ? lit : 0) + n;
                level[k] += rows[k][r] / ROWS;
            }
        }
        struct felds_flash_found f;
        assert_int_equal(felds_flash_find(level, t, FRAMES, e, &f, NULL), FELDS_OK);
        assert_true(f.found);
        double global = f.onset;
        long k = f.frame;
        int told = felds_flash_rows(&rows[0][0], FRAMES, ROWS, readout, e, 1 / fps, &f, NULL);
        printf("# rolling shutter, flash at %.6f s, exposure %.0f us: frame %ld, onset %.6f +- "
               "%.6f s (the frame's mean share: %.6f s)\n",
               cases[c].onset, 1e6 * e, k, f.onset, f.sigma, global);
        assert_int_equal(told, 1);
        assert_true(fabs(f.onset - cases[c].onset) <= 3 * f.sigma);
        assert_true(f.sigma <= cases[c].sigma);
    }
    double r[3][2] = {{10, 10}, {11, 11}, {40, 40}}; /* before, first, whole */
    struct felds_flash_found f = {.found = 1, .frame = 1, .frames = 2, .onset = 1.5,
                                  .sigma = 0.25};
    assert_int_equal(felds_flash_rows(&r[0][0], 3, 1, readout, 4e-3, 0.01, &f, NULL),
                     FELDS_ERR_INVALID);
    assert_int_equal(felds_flash_rows(&r[0][0], 3, 2, 0, 4e-3, 0.01, &f, NULL), FELDS_ERR_INVALID);
    /* no row lit by half, or the flash in the first frame: nothing to tell */
    assert_int_equal(felds_flash_rows(&r[0][0], 3, 2, readout, 4e-3, 0.01, &f, NULL), 0);
    f.frame = 0;
    assert_int_equal(felds_flash_rows(&r[0][0], 3, 2, readout, 4e-3, 0.01, &f, NULL), 0);
    assert_true(f.onset == 1.5 && f.sigma == 0.25);
}

static void test_flash(void **state)
{
    (void)state;
    const double when[2] = {0.0203, 0.0201};
    const long first[2] = {21, 20};
    for (int w = 0; w < 2; w++) {
        struct felds_camera_spec cam = camera_at(0.42, 0.06, 1.2);
        struct path p;
        straight_path(&p, 0.1, 5);
        p.scene.has_flash = 1;
        p.scene.flash = (struct felds_flash){when[w], 0.015, {0.1, 0.2, 0.05}};
        struct felds_render_view *view;
        assert_int_equal(felds_render_view_create(&cam, &p.scene, &view, NULL), FELDS_OK);
        unsigned char *px = malloc((size_t)cam.width * cam.height);
        double level[60], t[60];
        for (int k = 0; k < 60; k++) {
            assert_int_equal(felds_render_frame(view, &p.scene, 0, k, px, NULL), FELDS_OK);
            level[k] = felds_frame_mean(px, cam.width, cam.height);
            t[k] = k / cam.fps;
        }
        free(px);
        felds_render_view_free(view);
        struct felds_flash_found f;
        assert_int_equal(felds_flash_find(level, t, 60, cam.exposure, &f, NULL), FELDS_OK);
        assert_true(f.found);
        assert_int_equal(f.frame, first[w]);
        assert_int_equal(f.frames, 15 + (w == 1));
        if (w == 0)
            assert_true(f.onset > 0.02025 && f.onset < 0.02075);
        else
            assert_abs(f.onset, when[w], 5e-6);
        /* a clip without a flash has none */
        for (int k = 0; k < 60; k++)
            level[k] = 100 + 0.01 * (k % 3);
        assert_int_equal(felds_flash_find(level, t, 60, cam.exposure, &f, NULL), FELDS_OK);
        assert_false(f.found);
    }
}

/* PGM and PPM: the grey bytes as they are, colour by Rec. 601, anything else refused. */
static void test_pnm(void **state)
{
    (void)state;
    char path[192];
    snprintf(path, sizeof path, "%s/a.pgm", felds_test_dir);
    FILE *f = fopen(path, "wb");
    fputs("P5\n# a comment\n3 2\n255\n", f);
    fwrite("\x00\x10\x20\x30\x40\xff", 1, 6, f);
    fclose(f);
    unsigned char *px;
    int w, h;
    assert_int_equal(felds_image_read8(path, &px, &w, &h, NULL), FELDS_OK);
    assert_int_equal(w, 3);
    assert_int_equal(h, 2);
    assert_int_equal(px[1], 0x10);
    assert_int_equal(px[5], 0xff);
    free(px);
    snprintf(path, sizeof path, "%s/b.ppm", felds_test_dir);
    f = fopen(path, "wb");
    fputs("P6 1 1 255\n", f);
    fwrite("\xff\x00\x00", 1, 3, f);
    fclose(f);
    assert_int_equal(felds_image_read8(path, &px, &w, &h, NULL), FELDS_OK);
    assert_int_equal(px[0], 76); /* 0.299 of 255 */
    free(px);
    f = fopen(path, "wb");
    fputs("P6 2 2 255\n\x01\x02", f); /* ends early */
    fclose(f);
    struct felds_error err;
    assert_int_equal(felds_image_read8(path, &px, &w, &h, &err), FELDS_ERR_SYNTAX);
    assert_non_null(strstr(err.message, "ends early"));
    f = fopen(path, "wb");
    fputs("P2 1 1 255\n0\n", f); /* text, not binary */
    fclose(f);
    assert_int_equal(felds_image_read8(path, &px, &w, &h, &err), FELDS_ERR_SYNTAX);
}

/* A target of 5 x 5 x 5 points about the probe's volume, seen by cam (with noise of rms
 * sigma px). Returns how many are in front of it and in the image. */
static int target(const struct felds_camera_spec *cam, double sigma, struct felds_calib_point *p)
{
    int n = 0;
    unsigned st = 42;
    for (int i = 0; i < 5; i++)
        for (int j = 0; j < 5; j++)
            for (int k = 0; k < 5; k++) {
                double X[3] = {-0.06 + 0.03 * i, -0.06 + 0.03 * j, 0.01 + 0.025 * k}, uv[2];
                if (!(felds_camera_project(cam, X, uv) > 0) || uv[0] < 0 || uv[1] < 0 ||
                    uv[0] > cam->width - 1 || uv[1] > cam->height - 1)
                    continue;
                p[n] = (struct felds_calib_point){{X[0], X[1], X[2]}, uv[0] + 2 * sigma * noise(&st),
                                                  uv[1] + 2 * sigma * noise(&st)};
                n++;
            }
    return n;
}

/* Exact points give the camera back exactly; points with 0.3 px of noise on each coordinate
 * reproject to about 0.3 sqrt 2 px a point and the camera comes within a fraction of a pixel
 * over the probe's volume; a flat target is refused. */
static void test_calibration(void **state)
{
    (void)state;
    struct felds_camera_spec truth = camera_at(0.42, 0.06, 1.2);
    truth.k2 = 0.01;
    struct felds_calib_point p[125];
    int n = target(&truth, 0, p);
    assert_true(n >= 40);
    struct felds_camera_spec cam = {0};
    struct felds_calib_result r;
    assert_int_equal(felds_calibrate(p, n, 512, 512, FELDS_LENS_K1K2, &cam, &r, NULL), FELDS_OK);
    assert_true(r.rms_px < 1e-6);
    assert_rel(cam.fx, truth.fx, 1e-7);
    assert_rel(cam.k1, truth.k1, 1e-4);
    for (int i = 0; i < 3; i++)
        assert_abs(cam.position[i], truth.position[i], 1e-8);
    n = target(&truth, 0.3, p);
    assert_int_equal(felds_calibrate(p, n, 512, 512, FELDS_LENS_K1K2, &cam, &r, NULL), FELDS_OK);
    printf("# calibration with 0.3 px of noise: rms %.3f px (the DLT's %.3f)\n", r.rms_px,
           r.dlt_rms_px);
    assert_true(r.rms_px > 0.3 && r.rms_px < 0.45 && r.rms_px <= r.dlt_rms_px);
    double worst = 0;
    for (int i = 0; i < n; i++) {
        double a[2], b[2];
        felds_camera_project(&truth, p[i].X, a);
        felds_camera_project(&cam, p[i].X, b);
        worst = fmax(worst, hypot(a[0] - b[0], a[1] - b[1]));
    }
    assert_true(worst < 0.25);
    /* a plane's points leave the camera undetermined */
    for (int i = 0; i < n; i++)
        p[i].X[2] = 0.05;
    struct felds_error err;
    assert_int_equal(felds_calibrate(p, n, 512, 512, FELDS_LENS_K1K2, &cam, &r, &err),
                     FELDS_ERR_INVALID);
    assert_int_equal(felds_calibrate(p, 5, 512, 512, FELDS_LENS_K1K2, &cam, &r, &err),
                     FELDS_ERR_INVALID);
}

/* Two cameras at 90 degrees: an exact point comes back to 1e-9 m; with 0.1 px of noise it
 * stays within a few of its standard errors; the camera survives its camera.yaml. */
static void test_triangulation(void **state)
{
    (void)state;
    struct felds_camera_spec cams[2] = {camera_at(0.42, 0.06, 1.2), camera_at(0.42, 0.06, 1.2)};
    double pos[3] = {0.01, 0.4, 0.06}, target_at[3] = {0, 0, 0.06};
    assert_int_equal(felds_camera_look_at(&cams[1], pos, target_at, 0, NULL), FELDS_OK);
    cams[1].k1 = 0.03;
    char path[192];
    snprintf(path, sizeof path, "%s/cam.yaml", felds_test_dir);
    assert_int_equal(felds_camera_write_yaml(&cams[1], path, NULL), FELDS_OK);
    struct felds_camera_spec back;
    assert_int_equal(felds_camera_read_yaml(path, &back, NULL), FELDS_OK);
    assert_rel(back.fx, cams[1].fx, 1e-15);
    assert_rel(back.k1, cams[1].k1, 1e-15);
    for (int i = 0; i < 3; i++)
        assert_abs(back.position[i], cams[1].position[i], 1e-15);
    /* a key felds does not know, a second document or a lens no fit gives is refused */
    static const struct {
        const char *append;
        int status;
    } bad[] = {{"colour: red\n", FELDS_ERR_UNKNOWN_KEY},
               {"---\nname: other\n", FELDS_ERR_SYNTAX}};
    for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
        assert_int_equal(felds_camera_write_yaml(&cams[1], path, NULL), FELDS_OK);
        FILE *f = fopen(path, "a");
        fputs(bad[i].append, f);
        fclose(f);
        struct felds_error err;
        assert_int_equal(felds_camera_read_yaml(path, &back, &err), bad[i].status);
        assert_true(err.line > 1);
    }
    cams[1].k1 = -50;
    assert_int_equal(felds_camera_write_yaml(&cams[1], path, NULL), FELDS_OK);
    struct felds_error err;
    assert_int_equal(felds_camera_read_yaml(path, &back, &err), FELDS_ERR_RANGE);
    assert_string_equal(err.key, "distortion.k1");
    cams[1].k1 = 0.03;
    const double X[3] = {0.004, -0.007, 0.05};
    double uv[2][2], got[3], e, rms;
    for (int c = 0; c < 2; c++)
        assert_true(felds_camera_project(&cams[c], X, uv[c]) > 0);
    assert_int_equal(felds_triangulate(cams, (const double(*)[2])uv, 2, 0.1, got, &e, &rms, NULL),
                     FELDS_OK);
    for (int k = 0; k < 3; k++)
        assert_abs(got[k], X[k], 1e-9);
    assert_true(e > 1e-5 && e < 1e-4); /* 0.1 px at 1000 px over 0.4 m: about 0.04 mm */
    unsigned st = 9;
    double worst = 0;
    for (int trial = 0; trial < 50; trial++) {
        double noisy[2][2];
        for (int c = 0; c < 2; c++)
            for (int k = 0; k < 2; k++)
                noisy[c][k] = uv[c][k] + 0.2 * noise(&st);
        assert_int_equal(felds_triangulate(cams, (const double(*)[2])noisy, 2, 0.1, got, &e, &rms,
                                           NULL),
                         FELDS_OK);
        double d = sqrt((got[0] - X[0]) * (got[0] - X[0]) + (got[1] - X[1]) * (got[1] - X[1]) +
                        (got[2] - X[2]) * (got[2] - X[2]));
        worst = fmax(worst, d / e);
    }
    assert_true(worst < 4);
    /* one camera is not enough */
    assert_int_equal(felds_triangulate(cams, (const double(*)[2])uv, 1, 0.1, got, &e, &rms, NULL),
                     FELDS_ERR_INVALID);
}

/* A sphere's silhouettes, as the detector finds their centres, seen from two cameras (one
 * with a wide-angle lens) off their optical axes: the path through them is the sphere's
 * centre when triangulated as a sphere's, and a fifth of a millimetre off when taken for
 * points. */
static void test_sphere_silhouettes(void **state)
{
    (void)state;
    struct felds_camera_spec cams[2] = {camera_at(0.42, 0.06, 1.2), camera_at(0.42, 0.06, 1.2)};
    double pos[3] = {0.01, 0.4, 0.2}, target_at[3] = {0, 0, 0.2};
    assert_int_equal(felds_camera_look_at(&cams[1], pos, target_at, 0, NULL), FELDS_OK);
    cams[1].k1 = -0.18, cams[1].k2 = 0.03;
    for (int c = 0; c < 2; c++) /* sensors large enough for the path, far off their axes */
        cams[c].width = cams[c].height = 2048, cams[c].cx += 768, cams[c].cy += 768;
    enum { N = 5 };
    struct felds_detection det[2][N];
    double X[N][3];
    for (int i = 0; i < N; i++) {
        X[i][0] = 0.003, X[i][1] = -0.004, X[i][2] = 0.03 + 0.07 * i;
        for (int c = 0; c < 2; c++) {
            struct felds_sphere_image s;
            assert_int_equal(felds_camera_sphere(&cams[c], X[i], 0.025, &s), 0);
            det[c][i] = (struct felds_detection){10 * i, 0.01 * i, s.area_u, s.area_v, s.radius,
                                                 1}; /* every tenth frame of 1000 fps */
        }
    }
    const struct felds_detection *d[2] = {det[0], det[1]};
    const long counts[2] = {N, N};
    for (int as_sphere = 0; as_sphere < 2; as_sphere++) {
        struct felds_track_point *p;
        long n;
        assert_int_equal(felds_triangulate_tracks(cams, d, counts, 2, 0.1, as_sphere ? 0.025 : 0,
                                                  &p, &n, NULL),
                         FELDS_OK);
        assert_int_equal(n, N);
        double worst = 0;
        for (int i = 0; i < N; i++)
            for (int k = 0; k < 3; k++)
                worst = fmax(worst, fabs(p[i].X[k] - X[i][k]));
        if (as_sphere)
            assert_true(worst < 2e-6);
        else
            assert_true(worst > 1e-4);
        free(p);
    }
}

/* On uneven steps (10 ms, then 1 ms: the two camera pairs) a parabola comes through
 * Savitzky-Golay of order 2 exactly, with its velocity and acceleration, and a line through
 * the moving line exactly; on even steps the repeated moving line is the repeated moving
 * average. */
static void test_smoothing(void **state)
{
    (void)state;
    enum { N = 80 };
    double t[N], x[N], pos[N], vel[N], acc[N];
    for (int i = 0; i < N; i++) {
        t[i] = i < 40 ? 0.01 * i : 0.39 + 0.001 * (i - 39);
        x[i] = 0.1 + 0.2 * t[i] - 0.5 * 0.05 * t[i] * t[i];
    }
    struct felds_smooth_options sg = {FELDS_SMOOTH_SAVGOL, 9, 1, 2};
    assert_int_equal(felds_smooth(t, x, N, 1, &sg, pos, vel, acc, NULL), FELDS_OK);
    for (int i = 0; i < N; i++) {
        assert_abs(pos[i], x[i], 1e-12);
        assert_abs(vel[i], 0.2 - 0.05 * t[i], 1e-9);
        assert_abs(acc[i], -0.05, 1e-6);
    }
    struct felds_smooth_options mv = {FELDS_SMOOTH_MOVING, 7, 1, 0};
    for (int i = 0; i < N; i++)
        x[i] = 0.3 - 0.1 * t[i];
    assert_int_equal(felds_smooth(t, x, N, 1, &mv, pos, vel, acc, NULL), FELDS_OK);
    for (int i = 0; i < N; i++) {
        assert_abs(pos[i], x[i], 1e-12);
        assert_abs(vel[i], -0.1, 1e-9);
    }
    /* even steps: 3 samples, 11 times, against the averages by hand (away from the ends) */
    double y[N], a[N], b[N];
    unsigned st = 5;
    for (int i = 0; i < N; i++)
        t[i] = 0.001 * i, y[i] = a[i] = noise(&st);
    struct felds_smooth_options rep = {FELDS_SMOOTH_REPEATED, 3, 11, 0};
    assert_int_equal(felds_smooth(t, y, N, 1, &rep, pos, NULL, NULL, NULL), FELDS_OK);
    for (int p = 0; p < 11; p++) {
        for (int i = 1; i + 1 < N; i++)
            b[i] = (a[i - 1] + a[i] + a[i + 1]) / 3;
        b[0] = a[0], b[N - 1] = a[N - 1]; /* (the ends differ; not compared) */
        memcpy(a, b, sizeof a);
    }
    for (int i = 12; i + 12 < N; i++)
        assert_abs(pos[i], a[i], 1e-12);
    struct felds_smooth_options bad = {FELDS_SMOOTH_SAVGOL, 4, 1, 2};
    assert_int_equal(felds_smooth(t, y, N, 1, &bad, pos, vel, acc, NULL), FELDS_ERR_INVALID);
    t[5] = t[4];
    assert_int_equal(felds_smooth(t, y, N, 1, &sg, pos, vel, acc, NULL), FELDS_ERR_INVALID);
}

/* A probe decelerated by 0.05 m/s^2 (11 mN on 218 g), its positions noisy by 10 um rms:
 * the parabola's acceleration within three of its standard errors, eq. 5.2's two averages
 * (away from the ends, where the smoothing is one-sided) within 0.015 m/s^2 of it: they
 * differentiate the noise, so at 0.1 mm they would scatter by 0.04 m/s^2. */
static void test_friction(void **state)
{
    (void)state;
    enum { N = 400 };
    double t[N], x[N], vel[N], acc[N];
    unsigned st = 3;
    for (int i = 0; i < N; i++) {
        t[i] = 0.001 * i;
        x[i] = 0.3 - 0.11 * t[i] + 0.5 * 0.05 * t[i] * t[i] + 2e-5 * noise(&st);
    }
    struct felds_smooth_options so = {FELDS_SMOOTH_REPEATED, 3, 11, 0};
    assert_int_equal(felds_smooth(t, x, N, 1, &so, NULL, vel, acc, NULL), FELDS_OK);
    struct felds_friction f;
    assert_int_equal(felds_friction(t, x, vel, acc, N, 0.05, 0.3505, 0.218, &f, NULL), FELDS_OK);
    printf("# friction: %.4f +- %.4f m/s^2 (time average %.4f, of the samples %.4f)\n",
           f.accel_fit, f.accel_fit_err, f.accel_time_avg, f.accel_point_avg);
    assert_int_equal(f.samples, 301);
    assert_abs(f.accel_fit, 0.05, 3 * f.accel_fit_err);
    assert_true(f.accel_fit_err > 0 && f.accel_fit_err < 0.002);
    assert_abs(f.accel_time_avg, 0.05, 0.015);
    assert_abs(f.accel_point_avg, 0.05, 0.015);
    assert_rel(f.force, 0.218 * f.accel_fit, 1e-12);
    assert_int_equal(felds_friction(t, x, vel, acc, N, 0.2, 0.2015, 0.218, &f, NULL),
                     FELDS_ERR_INVALID);
}

/* A path that drifts 2 mm over 120 mm of height, then bends to 20 mm per 1000 at 180 mm:
 * the bend is found there with both slopes; a straight path has none. */
static void test_bend(void **state)
{
    (void)state;
    enum { N = 200 };
    double xyz[3 * N];
    for (int i = 0; i < N; i++) {
        double z = 0.3 - 0.0012 * i;
        xyz[3 * i] = z > 0.18 ? 0.002 * (0.3 - z) / 0.12 : 0.002 + 0.02 * (0.18 - z);
        xyz[3 * i + 1] = 0, xyz[3 * i + 2] = z;
    }
    struct felds_bend b;
    assert_int_equal(felds_path_bend(xyz, N, 0, &b, NULL), FELDS_OK);
    assert_true(b.found);
    assert_abs(b.height, 0.18, 1e-9);
    assert_abs(b.slope_before, -0.002 / 0.12, 1e-9);
    assert_abs(b.slope_after, -0.02, 1e-9);
    assert_abs(b.max_lateral, 0.002 + 0.02 * (0.18 - (0.3 - 0.0012 * (N - 1))), 1e-12);
    unsigned st = 2;
    for (int i = 0; i < N; i++) /* straight, with noise */
        xyz[3 * i] = 0.01 * (0.3 - xyz[3 * i + 2]) + 1e-5 * noise(&st);
    assert_int_equal(felds_path_bend(xyz, N, 0, &b, NULL), FELDS_OK);
    assert_false(b.found);
    assert_int_equal(felds_path_bend(xyz, 5, 0, &b, NULL), FELDS_ERR_INVALID);
    /* 30 points straight along the axis, 0.15 mm of noise a coordinate: the distances from the
     * first point are the noise's alone, and show no bend above the path's own noise */
    int bends = 0;
    for (int trial = 0; trial < 20; trial++) {
        for (int i = 0; i < 30; i++)
            xyz[3 * i] = 3e-4 * noise(&st), xyz[3 * i + 1] = 3e-4 * noise(&st),
            xyz[3 * i + 2] = 0.3 - 0.003 * i;
        assert_int_equal(felds_path_bend(xyz, 30, 0, &b, NULL), FELDS_OK);
        bends += b.found;
    }
    assert_int_equal(bends, 0);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_sub_pixel_accuracy),
        cmocka_unit_test(test_drawn_disc),
        cmocka_unit_test(test_nothing_where_nothing_is),
        cmocka_unit_test(test_flash),
        cmocka_unit_test(test_flash_in_part_of_an_exposure),
        cmocka_unit_test(test_flash_rolling_shutter),
        cmocka_unit_test(test_pnm),
        cmocka_unit_test(test_calibration),
        cmocka_unit_test(test_triangulation),
        cmocka_unit_test(test_sphere_silhouettes),
        cmocka_unit_test(test_smoothing),
        cmocka_unit_test(test_friction),
        cmocka_unit_test(test_bend),
    };
    return cmocka_run_group_tests(tests, felds_test_make_dir, felds_test_remove_dir);
}
