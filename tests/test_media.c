/* Images and videos through the media module, and a synthetic drop read back: frames that
 * decode to what was encoded, the flash in the frame it lit in every camera, the load-cell
 * file that reads back to the simulated forces. */
#define _POSIX_C_SOURCE 200809L
#define FELDS_TEST_SCRATCH "media"
#include "felds_test.h"

#include "felds/camera.h"
#include "felds/config.h"
#include "felds/loadcell.h"
#include "felds/media.h"
#include "felds/sec.h"
#include "felds/synth.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>


enum { W = 96, H = 64, FRAMES = 12 };

/* A smooth picture with some grain, different in every frame. */
static void picture(unsigned char *px, int frame)
{
    for (int v = 0; v < H; v++)
        for (int u = 0; u < W; u++) {
            unsigned h = (unsigned)(u * 7919 + v * 104729 + frame * 1299709) * 2654435761u;
            double x = 120 + 60 * sin(0.07 * u + 0.2 * frame) * cos(0.05 * v) + (h >> 29);
            px[v * W + u] = (unsigned char)x;
        }
}

static void test_png_round_trip(void **state)
{
    (void)state;
    unsigned char px[W * H], *back;
    picture(px, 3);
    char path[128];
    snprintf(path, sizeof path, "%s/frame.png", felds_test_dir);
    assert_int_equal(felds_png_write(path, px, W, H, NULL), FELDS_OK);
    int w, h;
    assert_int_equal(felds_image_read8(path, &back, &w, &h, NULL), FELDS_OK);
    assert_int_equal(w, W);
    assert_int_equal(h, H);
    assert_memory_equal(back, px, sizeof px);
    free(back);
}

/* Writes FRAMES pictures and reads them back: the largest and mean absolute differences. */
static void video_round_trip(enum felds_video_codec codec, const char *name, double fps,
                             int *max_err, double *mean_err)
{
    char path[128];
    snprintf(path, sizeof path, "%s/%s", felds_test_dir, name);
    struct felds_video_writer *w;
    unsigned char px[W * H], back[W * H];
    assert_int_equal(felds_video_writer_open(path, codec, W, H, fps, &w, NULL), FELDS_OK);
    for (int f = 0; f < FRAMES; f++) {
        picture(px, f);
        assert_int_equal(felds_video_writer_frame(w, px, NULL), FELDS_OK);
    }
    assert_int_equal(felds_video_writer_close(w, 1, NULL), FELDS_OK);
    struct felds_video_reader *r;
    struct felds_video_info info;
    assert_int_equal(felds_video_reader_open(path, &r, &info, NULL), FELDS_OK);
    assert_int_equal(info.width, W);
    assert_int_equal(info.height, H);
    assert_rel(info.fps, fps, 1e-6);
    *max_err = 0;
    double sum = 0;
    int f = 0;
    double t;
    while (felds_video_reader_frame(r, back, &t, NULL) == 1) {
        assert_abs(t, f / fps, 1.01e-3); /* Matroska keeps milliseconds */
        picture(px, f++);
        for (int i = 0; i < W * H; i++) {
            int d = abs((int)back[i] - px[i]);
            *max_err = d > *max_err ? d : *max_err;
            sum += d;
        }
    }
    assert_int_equal(f, FRAMES);
    *mean_err = sum / (FRAMES * W * H);
    felds_video_reader_close(r);
}

static void test_ffv1_and_ffvhuff_are_lossless(void **state)
{
    (void)state;
    int max_err;
    double mean_err;
    video_round_trip(FELDS_VIDEO_FFV1, "clip.mkv", 1000, &max_err, &mean_err);
    assert_int_equal(max_err, 0);
    video_round_trip(FELDS_VIDEO_FFVHUFF, "clip-huff.mkv", 1000, &max_err, &mean_err);
    assert_int_equal(max_err, 0);
}

static void test_h264_within_its_error(void **state)
{
    (void)state;
    if (!felds_video_can_encode(FELDS_VIDEO_H264))
        skip();
    int max_err;
    double mean_err;
    video_round_trip(FELDS_VIDEO_H264, "clip.mp4", 100, &max_err, &mean_err);
    printf("# H.264: mean error %.3f DN, largest %d DN\n", mean_err, max_err);
    assert_true(mean_err < 3); /* CRF 18, a camera's quality: 2.2 DN on this noisy picture */
    assert_true(max_err < 24);
}

/* ---- a synthetic drop ------------------------------------------------------------------------ */

static struct felds_config cfg;
static struct felds_synth_result res;
static char drop_dir[128];

static int synthesise(void **state)
{
    (void)state;
    if (felds_test_make_dir(state) != 0 || felds_config_default(&cfg, NULL) != FELDS_OK ||
        felds_config_apply_drop(&cfg, "drop2", NULL) != FELDS_OK ||
        felds_config_set(&cfg, "magnet.model=coil", NULL) != FELDS_OK || /* no FEM to wait for */
        felds_config_finish(&cfg, NULL) != FELDS_OK)
        return -1;
    snprintf(drop_dir, sizeof drop_dir, "%s/drop2", felds_test_dir);
    struct felds_synth_options opt;
    felds_synth_options_default(&opt);
    opt.duration = 0.1; /* the flash, 50 ms after the release, in every camera */
    opt.decimal_comma = 1;
    return felds_synth_drop(&cfg, felds_config_find_drop(&cfg, "drop2"), drop_dir, &opt, &res,
                            NULL) == FELDS_OK ? 0 : -1;
}

/* In each camera the frames the flash lights are those whose exposure it fills for the most
 * part: their mean rises by the flash's glow (20 DN) and more, the others' not by half that. */
static void test_flash_in_every_camera(void **state)
{
    (void)state;
    assert_int_equal(res.n_cameras, 4);
    for (int c = 0; c < res.n_cameras; c++) {
        struct felds_camera_spec cam;
        assert_int_equal(felds_camera_from_config(&cfg, c, &cam, NULL), FELDS_OK);
        struct felds_video_reader *r;
        struct felds_video_info info;
        assert_int_equal(felds_video_reader_open(res.camera[c].media, &r, &info, NULL), FELDS_OK);
        long n = (long)info.width * info.height, lit = 0;
        unsigned char *px = malloc((size_t)n);
        double t, dark = NAN;
        for (long k = 0; felds_video_reader_frame(r, px, &t, NULL) == 1; k++) {
            double sum = 0;
            for (long i = 0; i < n; i++)
                sum += px[i];
            double mid = res.camera[c].t_first + k / cam.fps;
            double share = (fmin(mid + cam.exposure / 2, cfg.flash.time + cfg.flash.duration) -
                            fmax(mid - cam.exposure / 2, cfg.flash.time)) /
                           cam.exposure;
            if (k == 0) {
                assert_true(share <= 0); /* the clip starts dark */
                dark = sum / n;
            }
            if (share > 0.6) {
                assert_true(sum / n - dark > 0.6 * 20);
                lit++;
            } else if (share < 0.4) {
                assert_true(sum / n - dark < 0.4 * 20);
            }
        }
        assert_true(lit >= 1);
        free(px);
        felds_video_reader_close(r);
    }
}

/* The LabVIEW file (decimal commas) reads back to the simulated forces within the noise. */
static void test_loadcells_read_back(void **state)
{
    (void)state;
    char path[192];
    snprintf(path, sizeof path, "%s/loadcells.txt", drop_dir);
    struct felds_loadcell_recording rec;
    assert_int_equal(felds_loadcell_read(path, NULL, &rec, NULL), FELDS_OK);
    snprintf(path, sizeof path, "%s/loadcells_truth.csv", drop_dir);
    struct felds_loadcell_recording truth;
    assert_int_equal(felds_loadcell_read(path, NULL, &truth, NULL), FELDS_OK);
    assert_int_equal(rec.n, truth.n);
    assert_int_equal(rec.n, res.loadcell_samples);
    assert_int_equal(rec.channels, cfg.sec.load_cells.count);
    /* volts per newton of the chain: the range over the cell's rated load */
    double per_newton = cfg.load_cells.amplifier_range / (cfg.sec.load_cells.capacity * 9.80665);
    double sum2 = 0;
    long n = 0;
    assert_int_equal(truth.channels, rec.channels); /* each cell's force */
    for (long i = 0; i < rec.n; i++) {
        assert_rel(rec.t[i], truth.t[i], 1e-9);
        for (int k = 0; k < rec.channels; k++) {
            double f = truth.v[i * truth.channels + k];
            if (fabs(f * per_newton) >= 0.99 * cfg.load_cells.amplifier_range)
                continue; /* clipped */
            double e = rec.v[i * rec.channels + k] - f * per_newton;
            n++;
            sum2 += e * e;
        }
    }
    /* the rms difference is the noise with the quantisation's lsb^2 / 12 */
    double lsb = 2 * cfg.load_cells.amplifier_range / ldexp(1, cfg.load_cells.adc_bits);
    assert_rel(sqrt(sum2 / n), sqrt(cfg.load_cells.noise * cfg.load_cells.noise + lsb * lsb / 12),
               0.05);
    felds_loadcell_recording_free(&rec);
    felds_loadcell_recording_free(&truth);
}

/* The analysis finds the synthetic drop's events where the simulation put them (within two
 * samples), and the SEC's first mode, its frequency and damping, after the release. */
static void test_loadcells_analysed(void **state)
{
    (void)state;
    char path[192];
    snprintf(path, sizeof path, "%s/loadcells.txt", drop_dir);
    struct felds_loadcell_recording rec;
    struct felds_cell_chain chain;
    assert_int_equal(felds_loadcell_read(path, NULL, &rec, NULL), FELDS_OK);
    assert_int_equal(felds_cell_chain_from_config(&cfg, &chain, NULL), FELDS_OK);
    assert_int_equal(
        felds_loadcell_to_newtons(&rec, chain.full_scale / cfg.load_cells.amplifier_range, NULL),
        FELDS_OK);
    struct felds_loadcell_analysis a;
    assert_int_equal(felds_loadcell_analyse(&rec, NULL, &a, NULL), FELDS_OK);
    double step = 1 / a.rate;
    assert_true(a.release.found && a.impact.found && a.deceleration.found);
    assert_abs(a.release.t, res.t_release, 2 * step);
    assert_abs(a.impact.t, res.t_impact, 2 * step);
    assert_abs(a.deceleration.t, FELDS_ZARM_RELEASE_TIME + cfg.environment.duration, 2 * step);
    /* before the impact the SEC rings alone in its first heave mode (of the two bodies: the
     * magnet off the axis couples heave and rocking); after it, with the probe on the magnet
     * or bouncing off it, between that and the docked first mode */
    static const double on_axis[2] = {0, 0};
    struct felds_sec_body alone, docked;
    double f[FELDS_SEC_BODY_DOF], xi[FELDS_SEC_BODY_DOF], tilt[FELDS_SEC_BODY_DOF];
    double fd[FELDS_SEC_BODY_DOF], xid[FELDS_SEC_BODY_DOF], tiltd[FELDS_SEC_BODY_DOF];
    assert_int_equal(felds_sec_body_from_config(&cfg, 0, on_axis, &alone, NULL), FELDS_OK);
    assert_int_equal(felds_sec_body_modes(&alone, f, xi, tilt, NULL), FELDS_OK);
    assert_int_equal(felds_sec_body_from_config(&cfg, 1, on_axis, &docked, NULL), FELDS_OK);
    assert_int_equal(felds_sec_body_modes(&docked, fd, xid, tiltd, NULL), FELDS_OK);
    assert_true(tilt[0] < 0.5 && tiltd[0] < 0.5); /* the lowest modes heave */
    assert_true(a.after_release.found && a.after_impact.found);
    assert_abs(a.after_release.frequency, f[0], 0.1);
    assert_rel(a.after_release.ratio, xi[0], 0.05);
    assert_true(a.after_impact.frequency > fd[0] - 0.1 && a.after_impact.frequency < f[0] + 0.1);
    /* the rocking that the sum cancels is in the cells: out of phase after the impact */
    assert_true(a.beats.found && a.beats.in_phase == 0);
    felds_loadcell_analysis_free(&a);
    felds_loadcell_recording_free(&rec);
}

int main(void)
{
    const struct CMUnitTest codecs[] = {
        cmocka_unit_test(test_png_round_trip),
        cmocka_unit_test(test_ffv1_and_ffvhuff_are_lossless),
        cmocka_unit_test(test_h264_within_its_error),
    };
    const struct CMUnitTest drop[] = {
        cmocka_unit_test(test_flash_in_every_camera),
        cmocka_unit_test(test_loadcells_read_back),
        cmocka_unit_test(test_loadcells_analysed),
    };
    return cmocka_run_group_tests_name("codecs", codecs, felds_test_make_dir,
                                       felds_test_remove_dir) |
           cmocka_run_group_tests_name("synthetic drop", drop, synthesise, felds_test_remove_dir);
}
