/* Detection on frames as real cameras make them: blurred by the optics (Gaussian) and by the
 * motion (a streak), noisy, on a sloping or textured wall, the probe flat or shaded, cut by
 * the frame's edge, and frames without it. The frames are drawn by a renderer of this file's
 * own (not src/render.c): a disc's coverage by sub-pixels, the motion as the mean of discs
 * along the streak, a separable Gaussian kernel, Box-Muller noise, rounding to 8 bits. The
 * truth is the disc's centre (mid-exposure under motion). */
#define _POSIX_C_SOURCE 200809L /* mkdtemp */
#include "felds_test.h"

#include "felds/track.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static const double PI = 3.14159265358979323846;

struct frame_spec {
    int w, h;
    double u, v, r;          /* the disc (px); under motion its mid-exposure centre */
    double inside, wall;     /* grey levels: the disc (its mean when shaded) and the wall */
    double shade;            /* 0: flat; else the Lambertian term's grey levels */
    double slope;            /* grey levels per px of the wall's gradient, across the frame */
    double texture;          /* grey levels of the wall's pattern */
    double blur;             /* px, the Gaussian's sigma */
    double streak, angle;    /* px the disc moves during the exposure, and which way (rad) */
    double noise;            /* grey levels rms */
    int present;             /* 0: the wall alone */
    int others;              /* circles drawn on the wall that are not the probe */
    struct {
        double u, v, r, line, value; /* a ring of that line's width, or a disc (line 0) */
    } other[4];
};

static double uniform(unsigned long long *s)
{
    *s = *s * 6364136223846793005ull + 1442695040888963407ull;
    return ((*s >> 11) + 0.5) / 9007199254740992.0;
}

static double gauss(unsigned long long *s)
{
    return sqrt(-2 * log(uniform(s))) * cos(2 * PI * uniform(s));
}

static double wall_at(const struct frame_spec *f, double x, double y)
{
    for (int k = 0; k < f->others; k++) {
        double d = hypot(x - f->other[k].u, y - f->other[k].v), r = f->other[k].r;
        if (f->other[k].line > 0 ? fabs(d - r) < 0.5 * f->other[k].line : d < r)
            return f->other[k].value;
    }
    double pattern = sin(x / 7.3 + 1.1) * sin(y / 11.9) + 0.5 * sin((x + 2 * y) / 3.1);
    return f->wall + f->slope * (x - 0.5 * f->w) + f->texture * pattern;
}

/* 1 when pixel (x, y) lies near the edge of a circle that is not the probe. */
static int near_other(const struct frame_spec *f, int x, int y)
{
    for (int k = 0; k < f->others; k++)
        if (fabs(hypot(x - f->other[k].u, y - f->other[k].v) - f->other[k].r) <
            0.5 * f->other[k].line + 2)
            return 1;
    return 0;
}

/* The disc's grey level at (x, y) inside it, centre (cu, cv): flat, or lit from the upper
 * left as a sphere is (its mean then about `inside`). */
static double disc_at(const struct frame_spec *f, double x, double y, double cu, double cv)
{
    if (f->shade == 0)
        return f->inside;
    double nx = (x - cu) / f->r, ny = (y - cv) / f->r, q = 1 - nx * nx - ny * ny;
    double nz = q > 0 ? sqrt(q) : 0, lit = -0.35 * nx - 0.45 * ny + 0.82 * nz;
    return f->inside + f->shade * (lit - 0.55);
}

/* One pixel's value without blur or noise: 4 x 4 sub-pixels, each the mean over the streak's
 * positions. */
static double pixel(const struct frame_spec *f, int x, int y)
{
    int steps = f->streak > 0 ? (int)ceil(2 * f->streak) + 1 : 1;
    double du = cos(f->angle), dv = sin(f->angle), sum = 0;
    for (int j = 0; j < 4; j++)
        for (int i = 0; i < 4; i++) {
            double sx = x - 0.375 + 0.25 * i, sy = y - 0.375 + 0.25 * j;
            double wall = wall_at(f, sx, sy), mean = 0;
            for (int k = 0; k < steps; k++) {
                double s = steps > 1 ? f->streak * ((double)k / (steps - 1) - 0.5) : 0;
                double cu = f->u + s * du, cv = f->v + s * dv;
                double ex = sx - cu, ey = sy - cv;
                mean += f->present && ex * ex + ey * ey < f->r * f->r ? disc_at(f, sx, sy, cu, cv)
                                                                      : wall;
            }
            sum += mean / steps;
        }
    return sum / 16;
}

/* One pass of the Gaussian kernel k (2 reach + 1 weights) along lines of n samples, `step`
 * apart, that start `next` apart: out from in, the ends held. */
static void blur_pass(const double *in, double *out, int lines, int n, int step, int next,
                      const double *k, int reach)
{
    for (int l = 0; l < lines; l++)
        for (int x = 0; x < n; x++) {
            double s = 0;
            for (int i = -reach; i <= reach; i++) {
                int xi = x + i < 0 ? 0 : x + i >= n ? n - 1 : x + i;
                s += k[i + reach] * in[(size_t)l * next + (size_t)xi * step];
            }
            out[(size_t)l * next + (size_t)x * step] = s;
        }
}

/* A separable Gaussian over the image, its edges held. */
static void blur(double *img, int w, int h, double sigma)
{
    if (sigma <= 0)
        return;
    int reach = (int)ceil(4 * sigma);
    double *k = malloc(sizeof *k * (2 * reach + 1)), *tmp = malloc(sizeof *tmp * w * h), sum = 0;
    for (int i = -reach; i <= reach; i++)
        sum += k[i + reach] = exp(-0.5 * i * i / (sigma * sigma));
    for (int i = 0; i <= 2 * reach; i++)
        k[i] /= sum;
    blur_pass(img, tmp, h, w, 1, w, k, reach); /* along the rows */
    blur_pass(tmp, img, w, h, w, 1, k, reach); /* along the columns */
    free(k), free(tmp);
}

/* The frame's grey levels (of 8 bits: 0..255) with their noise, into img (w x h). Pixels far
 * from the disc's reach are the wall's centre sample alone (the pattern is smooth on the
 * scale of a pixel). */
static void draw_levels(const struct frame_spec *f, double *img, unsigned long long seed)
{
    double reach = f->r + 0.5 * f->streak + 2;
    for (int y = 0; y < f->h; y++)
        for (int x = 0; x < f->w; x++) {
            double ex = x - f->u, ey = y - f->v, d = sqrt(ex * ex + ey * ey);
            int near = f->present && d < reach && d > f->r - 0.5 * f->streak - 2;
            double inside = f->present && d <= f->r - 0.5 * f->streak - 2;
            img[y * f->w + x] = near || near_other(f, x, y) ? pixel(f, x, y)
                                : inside ? disc_at(f, x, y, f->u, f->v)
                                         : wall_at(f, x, y);
        }
    blur(img, f->w, f->h, f->blur);
    for (int i = 0; i < f->w * f->h; i++)
        img[i] += f->noise * gauss(&seed);
}

/* The frame drawn into px (w x h bytes). */
static void draw(const struct frame_spec *f, unsigned char *px, unsigned long long seed)
{
    double *img = malloc(sizeof *img * f->w * f->h);
    draw_levels(f, img, seed);
    for (int i = 0; i < f->w * f->h; i++)
        px[i] = (unsigned char)(img[i] < 0 ? 0 : img[i] > 255 ? 255 : lround(img[i]));
    free(img);
}

struct tally {
    int frames, found, wrong, missed, partial;
    double err2, worst, rms_worst, sigma2;
};

/* Draws `frames` frames of the case, each probe somewhere else at another sub-pixel position
 * and radius in [r_lo, r_hi], searched for radii in [0.75 r_lo, 1.3 r_hi]; a detection within
 * 2 px and 10 % of the radius is the probe, any other is wrong. cut > 0 puts the probe over
 * the left or top edge by that share of its radius. */
static struct tally run_case(const char *name, struct frame_spec f, double r_lo, double r_hi,
                             int frames, double cut, unsigned long long seed)
{
    struct tally t = {0};
    unsigned char *px = malloc((size_t)f.w * f.h);
    struct felds_detect_options opt;
    felds_detect_options_default(&opt);
    opt.r_min = 0.75 * r_lo, opt.r_max = fmin(1.3 * r_hi, 0.5 * (f.w > f.h ? f.w : f.h));
    for (int k = 0; k < frames; k++) {
        f.r = r_lo + (r_hi - r_lo) * uniform(&seed);
        double margin = f.r + 0.5 * f.streak + 3;
        f.u = margin + (f.w - 2 * margin) * uniform(&seed);
        f.v = margin + (f.h - 2 * margin) * uniform(&seed);
        if (cut > 0) {
            if (k % 2)
                f.u = (1 - cut) * f.r;
            else
                f.v = (1 - cut) * f.r;
        }
        f.angle = 2 * PI * uniform(&seed);
        draw(&f, px, seed + 17 * k);
        struct felds_circle c;
        int got = felds_detect_circle(px, f.w, f.h, &opt, &c, NULL);
        assert_true(got >= 0);
        t.frames++;
        if (!got) {
            t.missed += f.present;
            continue;
        }
        double e = hypot(c.u - f.u, c.v - f.v);
        if (!f.present || e > 2 || fabs(c.radius - f.r) > 0.1 * f.r) {
            t.wrong++;
            continue;
        }
        t.found++, t.err2 += e * e, t.worst = fmax(t.worst, e);
        t.rms_worst = fmax(t.rms_worst, c.rms);
        t.sigma2 += 2 * c.sigma * c.sigma; /* of the centre's distance: two coordinates */
        t.partial += c.partial;
    }
    free(px);
    printf("# %-28s found %3d of %3d, wrong %d, centre %.3f px rms (worst %.3f; its sigma %.3f)\n",
           name, t.found, f.present ? t.frames : 0, t.wrong, t.found ? sqrt(t.err2 / t.found) : 0,
           t.worst, t.found ? sqrt(t.sigma2 / t.found) : 0);
    return t;
}

static double rms(const struct tally *t)
{
    return t->found ? sqrt(t->err2 / t->found) : INFINITY;
}

static const struct frame_spec base = {.w = 512, .h = 512, .inside = 190, .wall = 70,
                                       .present = 1};

/* Optics' blur up to sigma 3 px on flat and shaded probes of 15-150 px, 1-5 DN of noise: every
 * probe found, none wrongly; the centre within 0.15 px rms up to sigma 1.5 px and 0.3 px at
 * 3, flat or shaded (a shaded sphere's limb, blurred, pulls the edge inward unevenly: the
 * limb's model takes that out); its error within a factor 2 of the sigma the fit gives on
 * a flat probe, 2.5 on a shaded one (whose sigma holds the shared root's and blur's error). */
static void test_blur(void **state)
{
    (void)state;
    const double sigma[] = {0.5, 1.0, 1.5, 2.0, 3.0};
    int bad = 0;
    for (int i = 0; i < 5; i++)
        for (int shaded = 0; shaded < 2; shaded++) {
            struct frame_spec f = base;
            f.blur = sigma[i], f.noise = 1 + i, f.shade = shaded ? 80 : 0;
            char name[64];
            snprintf(name, sizeof name, "blur %.1f px, %s, small", sigma[i],
                     shaded ? "shaded" : "flat");
            struct tally small = run_case(name, f, 15, 50, 12, 0, 100 + i);
            snprintf(name, sizeof name, "blur %.1f px, %s, large", sigma[i],
                     shaded ? "shaded" : "flat");
            struct tally large = run_case(name, f, 50, 150, 8, 0, 200 + i);
            double bound = sigma[i] <= 1.5 ? 0.15 : 0.3;
            bad += small.found < small.frames || large.found < large.frames ||
                   small.wrong + large.wrong > 0 || rms(&small) > bound || rms(&large) > bound;
            for (int z = 0; z < 2; z++) {
                const struct tally *t = z ? &large : &small;
                double ratio = rms(t) / sqrt(t->sigma2 / t->found);
                bad += !(ratio > 0.5 && ratio < (shaded ? 2.5 : 2));
            }
        }
    assert_int_equal(bad, 0);
}

/* A shaded probe whose limb crosses the wall's level (wall 125, limb 100 to 192), as a sphere
 * lit from one side stands against a grey wall: its edge is strong on the lit side, fades
 * out on two arcs and comes back reversed on the dark side. Blurred, the faint parts are
 * placed a little off the circle by the shading beside them; they are the probe's edge all
 * the same, and counted for it (11 of 12 found and 1 taken for a smaller circle inside the
 * lit side at 0.7 px, where only counting the fit's inliers found 5 and took 7 wrongly).
 * The limb's model places them: the centre within 0.15 px rms up to sigma 1.5 px (without
 * it, 0.20 and 0.48 px). */
static void test_dark_side_against_the_wall(void **state)
{
    (void)state;
    const double sigma[] = {0.7, 1.5, 3.0};
    int bad = 0;
    for (int i = 0; i < 3; i++) {
        struct frame_spec f = base;
        f.blur = sigma[i], f.noise = 2, f.shade = 80, f.wall = 125;
        char name[64];
        snprintf(name, sizeof name, "dark side, blur %.1f px", sigma[i]);
        struct tally t = run_case(name, f, 40, 80, 12, 0, 700 + i);
        bad += t.found < t.frames - 1 || t.wrong > 1 || (sigma[i] <= 1.5 && rms(&t) > 0.15);
    }
    assert_int_equal(bad, 0);
}

/* A 1280 x 720 frame, as a GoPro or a machine-vision camera films: flat and shaded probes of
 * 15-150 px at blur 1 px and 2 DN, every one found, none wrongly, the flat ones' centres
 * within 0.15 px rms. */
static void test_wide_frames(void **state)
{
    (void)state;
    for (int shaded = 0; shaded < 2; shaded++) {
        struct frame_spec f = base;
        f.w = 1280, f.h = 720, f.blur = 1.0, f.noise = 2, f.shade = shaded ? 80 : 0;
        struct tally t = run_case(shaded ? "1280 x 720, shaded" : "1280 x 720, flat", f, 15, 150,
                                  16, 0, 800 + shaded);
        assert_int_equal(t.found, t.frames);
        assert_int_equal(t.wrong, 0);
        if (!shaded)
            assert_true(rms(&t) <= 0.15);
    }
}

/* Probes cut by the frame's left or top edge by up to half their radius: found, marked
 * partial, the centre as close as on whole ones at that blur; a probe over the edge by more
 * than its radius is not taken for another. */
static void test_cut_by_the_edge(void **state)
{
    (void)state;
    const double cut[] = {0.1, 0.3, 0.5};
    for (int i = 0; i < 3; i++)
        for (int blurred = 0; blurred < 2; blurred++) {
            struct frame_spec f = base;
            f.blur = blurred ? 2.0 : 0.7, f.noise = 3;
            char name[64];
            snprintf(name, sizeof name, "cut %.0f %% of r, blur %.1f px", 100 * cut[i], f.blur);
            struct tally t = run_case(name, f, 20, 80, 10, cut[i], 300 + i);
            assert_int_equal(t.found, t.frames);
            assert_int_equal(t.partial, t.found);
            assert_int_equal(t.wrong, 0);
            assert_true(rms(&t) <= (blurred ? 0.3 : 0.15));
        }
}

/* A wall that slopes across the frame or carries a pattern, blurred and noisy: the probe
 * found on it, and nothing found on the wall alone. */
static void test_walls(void **state)
{
    (void)state;
    for (int textured = 0; textured < 2; textured++) {
        struct frame_spec f = base;
        f.blur = 1.5, f.noise = 3;
        if (textured)
            f.texture = 15;
        else
            f.slope = 0.15;
        struct tally t = run_case(textured ? "textured wall" : "sloping wall", f, 15, 100, 12, 0,
                                  400 + textured);
        assert_int_equal(t.found, t.frames);
        assert_true(rms(&t) <= 0.15);
        f.present = 0;
        t = run_case(textured ? "textured wall, no probe" : "sloping wall, no probe", f, 15, 100,
                     12, 0, 500 + textured);
        assert_int_equal(t.wrong, 0);
    }
}

/* Motion blur: the probe moves 5-15 px during the exposure (a streak along the motion) on
 * top of sigma 1 px of optics: found, its centre the mid-exposure one. */
static void test_motion(void **state)
{
    (void)state;
    const double streak[] = {5, 10, 15};
    for (int i = 0; i < 3; i++) {
        struct frame_spec f = base;
        f.blur = 1.0, f.noise = 3, f.streak = streak[i];
        char name[64];
        snprintf(name, sizeof name, "streak %.0f px, small", streak[i]);
        struct tally small = run_case(name, f, 15, 50, 10, 0, 600 + i);
        snprintf(name, sizeof name, "streak %.0f px, large", streak[i]);
        struct tally large = run_case(name, f, 50, 150, 6, 0, 700 + i);
        assert_int_equal(small.found, small.frames);
        assert_int_equal(large.found, large.frames);
        assert_true(rms(&small) <= 0.3);
        assert_true(rms(&large) <= 0.3);
    }
}

/* A tracked clip with circles on the wall 130-440 px from the probe (two dark rings, a light
 * disc, each about the probe's size): the probe moves across the frame on a curve, hidden
 * behind nothing for three frames on the way. Every frame with the probe gives it, no frame
 * gives another circle. */
static void test_tracked_among_circles(void **state)
{
    (void)state;
    struct frame_spec f = base;
    f.blur = 1.2, f.noise = 3, f.r = 30, f.others = 3;
    f.other[0].u = 430, f.other[0].v = 430, f.other[0].r = 28, f.other[0].line = 3;
    f.other[0].value = 20;
    f.other[1].u = 80, f.other[1].v = 80, f.other[1].r = 34, f.other[1].line = 2;
    f.other[1].value = 30;
    f.other[2].u = 420, f.other[2].v = 80, f.other[2].r = 40, f.other[2].value = 120;
    enum { FRAMES = 60 };
    unsigned char *px = malloc((size_t)f.w * f.h);
    struct felds_detect_options opt;
    felds_detect_options_default(&opt);
    opt.r_min = 20, opt.r_max = 45;
    struct felds_tracker tr;
    felds_tracker_init(&tr, &opt);
    int shown = 0, found = 0, wrong = 0;
    for (int k = 0; k < FRAMES; k++) {
        double s = (double)k / (FRAMES - 1);
        f.u = 110 + 300 * s, f.v = 330 - 120 * sin(3.14159 * s) + 60 * s;
        f.present = k < 30 || k > 32;
        draw(&f, px, 900 + k);
        struct felds_circle c;
        int got = felds_tracker_frame(&tr, px, f.w, f.h, 0.001 * k, &c, NULL);
        assert_true(got >= 0);
        shown += f.present;
        if (got && f.present && hypot(c.u - f.u, c.v - f.v) < 2)
            found++;
        else if (got)
            wrong++, printf("# frame %d: a circle at %.1f, %.1f (r %.1f)\n", k, c.u, c.v, c.radius);
    }
    free(px);
    printf("# tracked among circles: the probe in %d of %d frames, %d other circles\n", found,
           shown, wrong);
    assert_int_equal(found, shown);
    assert_int_equal(wrong, 0);
}

#ifdef FELDS_TEST_VIDEO
#include "felds/media.h"

#include <libavcodec/avcodec.h>
#include <libavformat/avformat.h>
#include <tiffio.h>
#include <unistd.h>

static int drain(AVCodecContext *c, AVPacket *pkt, AVFormatContext *fmt, AVStream *st)
{
    int e;
    while ((e = avcodec_receive_packet(c, pkt)) == 0) {
        pkt->duration = 1; /* a frame: without it the edit list cuts the last one */
        av_packet_rescale_ts(pkt, c->time_base, st->time_base);
        pkt->stream_index = st->index;
        if (av_interleaved_write_frame(fmt, pkt) < 0)
            return -1;
    }
    return e == AVERROR(EAGAIN) || e == AVERROR_EOF ? 0 : -1;
}

/* A clip or a folder of frames (fps 0: the video's own times) tracked against where the
 * probe was drawn in each: the frames read, and in how many the probe was found within 2 px
 * (*rms: of those); *wall, the mean grey level of pixel (10, 10). */
struct clip_tally {
    int frames, found;
    double rms, wall;
};

static struct clip_tally track_clip(const char *path, double fps, int w, int h, double r_min,
                                    double r_max, const double (*place)[2], int frames)
{
    struct felds_frames *fr;
    struct felds_video_info info;
    assert_int_equal(felds_frames_open(path, fps, 0, &fr, &info, NULL), FELDS_OK);
    struct felds_detect_options opt;
    felds_detect_options_default(&opt);
    opt.r_min = r_min, opt.r_max = r_max;
    struct felds_tracker tr;
    felds_tracker_init(&tr, &opt);
    const unsigned char *px;
    double t, err2 = 0;
    struct clip_tally out = {0};
    while (out.frames < frames && felds_frames_next(fr, &px, &t, NULL) == 1) {
        struct felds_circle c;
        out.wall += px[10 * w + 10];
        if (felds_tracker_frame(&tr, px, w, h, t, &c, NULL) == 1) {
            double d = hypot(c.u - place[out.frames][0], c.v - place[out.frames][1]);
            out.found += d < 2, err2 += d * d;
        }
        out.frames++;
    }
    felds_frames_close(fr);
    out.rms = sqrt(err2 / (out.found ? out.found : 1));
    out.wall /= out.frames ? out.frames : 1;
    return out;
}

/* A clip written here with FFmpeg's own libraries (not felds's writer), as a camera writes
 * it: yuv420p, the luma in the limited range 16-235 and not marked otherwise, by the encoder
 * named at the given CRF. Frame k is f with the probe at place[k]. 1 when written, 0 when
 * this FFmpeg has no such encoder. */
static int write_clip(const char *path, const char *encoder, int crf, struct frame_spec f,
                      const double (*place)[2], int frames)
{
    const AVCodec *codec = avcodec_find_encoder_by_name(encoder);
    if (!codec)
        return 0;
    AVFormatContext *fmt = NULL;
    assert_true(avformat_alloc_output_context2(&fmt, NULL, NULL, path) >= 0);
    AVStream *st = avformat_new_stream(fmt, NULL);
    AVCodecContext *c = avcodec_alloc_context3(codec);
    c->width = f.w, c->height = f.h, c->pix_fmt = AV_PIX_FMT_YUV420P;
    c->time_base = (AVRational){1, 100}, c->framerate = (AVRational){100, 1}, c->gop_size = 12;
    if (fmt->oformat->flags & AVFMT_GLOBALHEADER)
        c->flags |= AV_CODEC_FLAG_GLOBAL_HEADER;
    AVDictionary *o = NULL;
    char q[16];
    snprintf(q, sizeof q, "%d", crf);
    av_dict_set(&o, "crf", q, 0);
    av_dict_set(&o, "preset", "fast", 0);
    if (strcmp(encoder, "libx265") == 0)
        av_dict_set(&o, "x265-params", "log-level=error", 0);
    assert_true(avcodec_open2(c, codec, &o) >= 0);
    av_dict_free(&o);
    assert_true(avcodec_parameters_from_context(st->codecpar, c) >= 0);
    st->time_base = c->time_base;
    assert_true(avio_open(&fmt->pb, path, AVIO_FLAG_WRITE) >= 0);
    assert_true(avformat_write_header(fmt, NULL) >= 0);
    AVFrame *frame = av_frame_alloc();
    frame->format = c->pix_fmt, frame->width = f.w, frame->height = f.h;
    assert_true(av_frame_get_buffer(frame, 0) >= 0);
    AVPacket *pkt = av_packet_alloc();
    unsigned char *px = malloc((size_t)f.w * f.h);
    for (int k = 0; k < frames; k++) {
        f.u = place[k][0], f.v = place[k][1];
        draw(&f, px, 1000 + k);
        assert_true(av_frame_make_writable(frame) >= 0);
        for (int y = 0; y < f.h; y++)
            for (int x = 0; x < f.w; x++)
                frame->data[0][y * frame->linesize[0] + x] =
                    (uint8_t)lround(16 + px[y * f.w + x] * 219.0 / 255.0);
        for (int p = 1; p <= 2; p++)
            for (int y = 0; y < f.h / 2; y++)
                memset(frame->data[p] + y * frame->linesize[p], 128, (size_t)f.w / 2);
        frame->pts = k;
        assert_true(avcodec_send_frame(c, frame) >= 0);
        assert_int_equal(drain(c, pkt, fmt, st), 0);
    }
    assert_true(avcodec_send_frame(c, NULL) >= 0);
    assert_int_equal(drain(c, pkt, fmt, st), 0);
    assert_true(av_write_trailer(fmt) >= 0);
    avio_closep(&fmt->pb);
    free(px);
    av_packet_free(&pkt), av_frame_free(&frame), avcodec_free_context(&c);
    avformat_free_context(fmt);
    return 1;
}

/* H.264 and H.265 at CRF 18 and 28, as cameras write them (limited-range luma): every probe
 * found, the centre within 0.15 px rms; the wall's level read back in full range (70, not
 * the 76 that limited range read as full would give). */
static void test_compressed(void **state)
{
    (void)state;
    enum { FRAMES = 24 };
    const char *const encoders[2] = {"libx264", "libx265"};
    const int crfs[2] = {18, 28};
    struct frame_spec f = base;
    f.blur = 1.0, f.noise = 2, f.r = 32;
    double place[FRAMES][2];
    for (int k = 0; k < FRAMES; k++) /* across the frame, 12.3 px a frame */
        place[k][0] = 60.2 + 12.3 * k, place[k][1] = 300.7 - 5.1 * k;
    for (int e = 0; e < 2; e++)
        for (int q = 0; q < 2; q++) {
            char path[64];
            snprintf(path, sizeof path, "/tmp/felds-test-detect-%d-%d.mp4", e, q);
            if (!write_clip(path, encoders[e], crfs[q], f, (const double(*)[2])place, FRAMES)) {
                printf("# %s: not in this FFmpeg\n", encoders[e]);
                continue;
            }
            struct clip_tally c = track_clip(path, 0, f.w, f.h, 20, 50,
                                             (const double(*)[2])place, FRAMES);
            remove(path);
            printf("# %s crf %d: the probe in %d of %d frames, centre %.3f px rms, wall %.1f\n",
                   encoders[e], crfs[q], c.found, c.frames, c.rms, c.wall);
            assert_int_equal(c.frames, FRAMES);
            assert_int_equal(c.found, FRAMES);
            assert_true(c.rms <= 0.15);
            assert_abs(c.wall, 70, 3);
        }
}

/* A 12-bit camera's dim frames as 16-bit TIFFs (0..4095, unstated, as such cameras export
 * them): the wall at 250 and the probe at 700 counts, which as the files' top 8 bits would be
 * 1 and 3 grey levels apart. Read by the 12 bits the folder uses, the probe is found in every
 * frame and its centre within 0.15 px rms. */
static void test_twelve_bit_tiffs(void **state)
{
    (void)state;
    enum { FRAMES = 16 };
    char dir[] = "/tmp/felds-test-tiff-XXXXXX", path[64];
    assert_non_null(mkdtemp(dir));
    struct frame_spec f = base;
    f.w = 320, f.h = 240, f.inside = 700, f.wall = 250, f.noise = 16, f.blur = 1.5, f.r = 28;
    double *img = malloc(sizeof *img * f.w * f.h), place[FRAMES][2];
    unsigned short *line = malloc(sizeof *line * f.w);
    for (int k = 0; k < FRAMES; k++) {
        f.u = place[k][0] = 50.3 + 13.7 * k, f.v = place[k][1] = 70.6 + 6.1 * k;
        draw_levels(&f, img, 900 + k);
        snprintf(path, sizeof path, "%s/frame%02d.tif", dir, k);
        TIFF *t = TIFFOpen(path, "w");
        TIFFSetField(t, TIFFTAG_IMAGEWIDTH, f.w);
        TIFFSetField(t, TIFFTAG_IMAGELENGTH, f.h);
        TIFFSetField(t, TIFFTAG_BITSPERSAMPLE, 16);
        TIFFSetField(t, TIFFTAG_SAMPLESPERPIXEL, 1);
        TIFFSetField(t, TIFFTAG_PHOTOMETRIC, PHOTOMETRIC_MINISBLACK);
        for (int v = 0; v < f.h; v++) {
            for (int u = 0; u < f.w; u++) {
                double x = img[v * f.w + u];
                line[u] = (unsigned short)(x < 0 ? 0 : x > 4095 ? 4095 : lround(x));
            }
            TIFFWriteScanline(t, line, (uint32_t)v, 0);
        }
        TIFFClose(t);
    }
    free(img), free(line);
    struct clip_tally c = track_clip(dir, 500, f.w, f.h, 20, 40, (const double(*)[2])place,
                                     FRAMES);
    for (int k = 0; k < FRAMES; k++) {
        snprintf(path, sizeof path, "%s/frame%02d.tif", dir, k);
        remove(path);
    }
    rmdir(dir);
    printf("# 12-bit TIFFs: the probe in %d of %d frames, centre %.3f px rms\n", c.found,
           c.frames, c.rms);
    assert_int_equal(c.frames, FRAMES);
    assert_int_equal(c.found, FRAMES);
    assert_true(c.rms <= 0.15);
}
#endif

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_blur),
        cmocka_unit_test(test_dark_side_against_the_wall),
        cmocka_unit_test(test_wide_frames),
        cmocka_unit_test(test_cut_by_the_edge),
        cmocka_unit_test(test_walls),
        cmocka_unit_test(test_motion),
        cmocka_unit_test(test_tracked_among_circles),
#ifdef FELDS_TEST_VIDEO
        cmocka_unit_test(test_compressed),
        cmocka_unit_test(test_twelve_bit_tiffs),
#endif
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
