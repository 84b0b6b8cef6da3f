/* felds — images and videos: the calls, which load the media module (mod_media.c: libpng and
 * FFmpeg) on first use. */
#define _POSIX_C_SOURCE 200809L /* opendir, strdup */
#include "felds/media.h"
#include "felds/module.h"
#include "felds/output.h"

#include <ctype.h>
#include <dirent.h>
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

static felds_module_fn entry(const char *symbol, struct felds_error *err)
{
#ifdef FELDS_HAVE_MEDIA
    return felds_module_function("media", symbol, err);
#else
    (void)symbol;
    felds_error_set(err, FELDS_ERR_UNSUPPORTED,
                    "felds was built without images and videos (libpng, FFmpeg: -DFELDS_MEDIA=ON)");
    return NULL;
#endif
}

/* The module's function SYMBOL as type T, or return FELDS_ERR_UNSUPPORTED. */
#define ENTRY(T, name, symbol)                                                                     \
    T *name = (T *)entry(symbol, err);                                                             \
    if (!name)                                                                                     \
    return FELDS_ERR_UNSUPPORTED

typedef int png_write_fn(const char *, const unsigned char *, int, int, struct felds_error *);
typedef int png_read_fn(const char *, unsigned char **, int *, int *, struct felds_error *);
typedef int can_encode_fn(enum felds_video_codec);
typedef int writer_open_fn(const char *, enum felds_video_codec, int, int, double,
                           struct felds_video_writer **, struct felds_error *);
typedef int writer_frame_fn(struct felds_video_writer *, const unsigned char *,
                            struct felds_error *);
typedef int writer_close_fn(struct felds_video_writer *, int, struct felds_error *);
typedef int reader_open_fn(const char *, struct felds_video_reader **, struct felds_video_info *,
                           struct felds_error *);
typedef int reader_frame_fn(struct felds_video_reader *, unsigned char *, double *,
                            struct felds_error *);
typedef void reader_close_fn(struct felds_video_reader *);

int felds_png_write(const char *path, const unsigned char *pixels, int width, int height,
                    struct felds_error *err)
{
    ENTRY(png_write_fn, write, "felds_media_module_png_write");
    return write(path, pixels, width, height, err);
}

int felds_png_read(const char *path, unsigned char **pixels, int *width, int *height,
                   struct felds_error *err)
{
    *pixels = NULL;
    ENTRY(png_read_fn, read, "felds_media_module_png_read");
    return read(path, pixels, width, height, err);
}

int felds_video_can_encode(enum felds_video_codec codec)
{
    struct felds_error ignored;
    can_encode_fn *can = (can_encode_fn *)entry("felds_media_module_can_encode", &ignored);
    return can ? can(codec) : 0;
}

int felds_video_writer_open(const char *path, enum felds_video_codec codec, int width, int height,
                            double fps, struct felds_video_writer **out, struct felds_error *err)
{
    *out = NULL;
    if (width < 1 || height < 1 || !(fps > 0))
        return felds_error_set(err, FELDS_ERR_INVALID, "a video needs a size and a frame rate");
    ENTRY(writer_open_fn, open, "felds_media_module_writer_open");
    return open(path, codec, width, height, fps, out, err);
}

int felds_video_writer_frame(struct felds_video_writer *w, const unsigned char *pixels,
                             struct felds_error *err)
{
    ENTRY(writer_frame_fn, frame, "felds_media_module_writer_frame");
    return frame(w, pixels, err);
}

int felds_video_writer_close(struct felds_video_writer *w, int commit, struct felds_error *err)
{
    if (!w)
        return FELDS_OK;
    ENTRY(writer_close_fn, close, "felds_media_module_writer_close");
    return close(w, commit, err);
}

int felds_video_reader_open(const char *path, struct felds_video_reader **out,
                            struct felds_video_info *info, struct felds_error *err)
{
    *out = NULL;
    ENTRY(reader_open_fn, open, "felds_media_module_reader_open");
    return open(path, out, info, err);
}

int felds_video_reader_frame(struct felds_video_reader *r, unsigned char *pixels, double *t,
                             struct felds_error *err)
{
    ENTRY(reader_frame_fn, frame, "felds_media_module_reader_frame");
    return frame(r, pixels, t, err);
}

void felds_video_reader_close(struct felds_video_reader *r)
{
    struct felds_error ignored;
    reader_close_fn *close =
        r ? (reader_close_fn *)entry("felds_media_module_reader_close", &ignored) : NULL;
    if (close)
        close(r);
}

/* ---- PGM and PPM ------------------------------------------------------------------------- */

/* The next header number of a PNM file, past white space and # comments; -1 if none. */
static long pnm_number(FILE *f)
{
    int c = fgetc(f);
    while (c == '#' || isspace(c)) {
        if (c == '#')
            while (c != '\n' && c != EOF)
                c = fgetc(f);
        c = fgetc(f);
    }
    long v = 0;
    int digits = 0;
    while (c != EOF && isdigit(c) && v < 1000000)
        v = 10 * v + (c - '0'), digits++, c = fgetc(f);
    return digits && (c == EOF || isspace(c)) ? v : -1; /* one white space ends it */
}

int felds_pnm_read(const char *path, unsigned char **pixels, int *width, int *height,
                   struct felds_error *err)
{
    *pixels = NULL;
    FILE *f = fopen(path, "rb");
    if (!f)
        return felds_error_set(err, FELDS_ERR_NOFILE, "%s: %s", path, strerror(errno));
    char magic[2] = {0, 0};
    int colour = fread(magic, 1, 2, f) == 2 && magic[0] == 'P' && magic[1] == '6';
    long w = -1, h = -1, max = -1;
    if (magic[0] == 'P' && (magic[1] == '5' || magic[1] == '6'))
        w = pnm_number(f), h = pnm_number(f), max = pnm_number(f);
    int st = FELDS_OK;
    if (!(w > 0 && h > 0 && w <= FELDS_MEDIA_MAX_SIZE && h <= FELDS_MEDIA_MAX_SIZE &&
          max > 0 && max <= 255))
        st = felds_error_set(err, FELDS_ERR_SYNTAX,
                             "%s: not an 8-bit binary PGM (P5) or PPM (P6) of at most %d pixels "
                             "across", path, FELDS_MEDIA_MAX_SIZE);
    size_t n = st == FELDS_OK ? (size_t)w * (size_t)h : 0, bytes = n * (colour ? 3 : 1);
    unsigned char *raw = st == FELDS_OK ? malloc(bytes) : NULL, *out = raw && colour ? malloc(n) : raw;
    if (st == FELDS_OK && (!raw || !out))
        st = felds_error_set(err, FELDS_ERR_NOMEM, "%s: out of memory", path);
    if (st == FELDS_OK && fread(raw, 1, bytes, f) != bytes)
        st = felds_error_set(err, FELDS_ERR_SYNTAX, "%s: the image ends early", path);
    fclose(f);
    for (size_t i = 0; st == FELDS_OK && colour && i < n; i++) /* Rec. 601 luma */
        out[i] = (unsigned char)((299 * raw[3 * i] + 587 * raw[3 * i + 1] + 114 * raw[3 * i + 2] +
                                  500) / 1000);
    if (st == FELDS_OK && max != 255)
        for (size_t i = 0; i < n; i++)
            out[i] = (unsigned char)((out[i] * 255 + max / 2) / max);
    if (colour || st != FELDS_OK)
        free(raw);
    if (st != FELDS_OK) {
        if (out != raw)
            free(out);
        return st;
    }
    *pixels = out, *width = (int)w, *height = (int)h;
    return FELDS_OK;
}

/* ---- a camera's frames --------------------------------------------------------------------- */

struct felds_frames {
    double fps, t0;
    long index;
    /* a video */
    struct felds_video_reader *video;
    unsigned char *frame;
    int width, height;
    /* or a folder's images */
    char dir[FELDS_PATH_MAX];
    char **names;
    long count;
};

static int image_name(const char *name)
{
    size_t n = strlen(name);
    static const char *const ends[] = {".png", ".pgm", ".ppm", ".PNG", ".PGM", ".PPM"};
    for (int i = 0; i < 6; i++)
        if (n > 4 && strcmp(name + n - 4, ends[i]) == 0)
            return 1;
    return 0;
}

static int by_name(const void *a, const void *b)
{
    return strcmp(*(char *const *)a, *(char *const *)b);
}

/* The folder's image i into *px. */
static int read_image(const struct felds_frames *f, long i, unsigned char **px, int *w, int *h,
                      struct felds_error *err)
{
    char path[FELDS_PATH_MAX];
    int len = snprintf(path, sizeof path, "%s/%s", f->dir, f->names[i]);
    if (len < 0 || (size_t)len >= sizeof path)
        return felds_error_set(err, FELDS_ERR_INVALID, "%s: the path is too long", f->names[i]);
    size_t n = strlen(path);
    return n > 4 && (strcmp(path + n - 4, ".png") == 0 || strcmp(path + n - 4, ".PNG") == 0)
               ? felds_png_read(path, px, w, h, err)
               : felds_pnm_read(path, px, w, h, err);
}

static int list_folder(struct felds_frames *f, const char *path, struct felds_error *err)
{
    DIR *d = opendir(path);
    if (!d)
        return felds_error_set(err, FELDS_ERR_NOFILE, "%s: %s", path, strerror(errno));
    snprintf(f->dir, sizeof f->dir, "%s", path);
    long cap = 0;
    int st = FELDS_OK;
    for (struct dirent *e; st == FELDS_OK && (e = readdir(d));) {
        if (!image_name(e->d_name))
            continue;
        if (f->count == cap) {
            cap = cap ? 2 * cap : 256;
            char **grown = realloc(f->names, sizeof *grown * (size_t)cap);
            if (!grown) {
                st = felds_error_set(err, FELDS_ERR_NOMEM, "out of memory");
                break;
            }
            f->names = grown;
        }
        if (!(f->names[f->count] = strdup(e->d_name)))
            st = felds_error_set(err, FELDS_ERR_NOMEM, "out of memory");
        else
            f->count++;
    }
    closedir(d);
    if (st == FELDS_OK && f->count == 0)
        st = felds_error_set(err, FELDS_ERR_INVALID, "%s: no PNG, PGM or PPM images", path);
    if (st == FELDS_OK)
        qsort(f->names, (size_t)f->count, sizeof *f->names, by_name);
    return st;
}

int felds_frames_open(const char *path, double fps, double t0, struct felds_frames **out,
                      struct felds_video_info *info, struct felds_error *err)
{
    *out = NULL;
    if (!(fps >= 0) || !isfinite(t0))
        return felds_error_set(err, FELDS_ERR_INVALID, "the frame rate must be >= 0");
    struct felds_frames *f = calloc(1, sizeof *f);
    if (!f)
        return felds_error_set(err, FELDS_ERR_NOMEM, "out of memory");
    f->fps = fps, f->t0 = t0;
    memset(info, 0, sizeof *info);
    struct stat sb;
    int st;
    if (stat(path, &sb) != 0) {
        st = felds_error_set(err, FELDS_ERR_NOFILE, "%s: %s", path, strerror(errno));
    } else if (S_ISDIR(sb.st_mode)) {
        st = fps > 0 ? list_folder(f, path, err)
                     : felds_error_set(err, FELDS_ERR_INVALID,
                                       "%s: a folder of images has no times: give a frame rate",
                                       path);
        if (st == FELDS_OK) /* the first image sets the size */
            st = read_image(f, 0, &f->frame, &f->width, &f->height, err);
        info->width = f->width, info->height = f->height, info->fps = fps;
        info->frames = f->count;
        snprintf(info->codec, sizeof info->codec, "images");
        f->index = -1; /* the first image is read already */
    } else {
        st = felds_video_reader_open(path, &f->video, info, err);
        if (st == FELDS_OK) {
            f->width = info->width, f->height = info->height;
            f->frame = malloc((size_t)f->width * f->height);
            if (!f->frame)
                st = felds_error_set(err, FELDS_ERR_NOMEM, "out of memory");
        }
        if (fps > 0)
            info->fps = fps;
    }
    if (st != FELDS_OK) {
        felds_frames_close(f);
        return st;
    }
    *out = f;
    return FELDS_OK;
}

int felds_frames_next(struct felds_frames *f, const unsigned char **pixels, double *t,
                      struct felds_error *err)
{
    if (f->video) {
        double stamp;
        int got = felds_video_reader_frame(f->video, f->frame, &stamp, err);
        if (got != 1)
            return got;
        *t = f->t0 + (f->fps > 0 ? f->index / f->fps : stamp);
        f->index++;
        *pixels = f->frame;
        return 1;
    }
    if (f->index == -1) { /* the first, read at the opening */
        f->index = 0;
    } else {
        if (f->index + 1 >= f->count)
            return 0;
        f->index++;
        unsigned char *px;
        int w, h, st = read_image(f, f->index, &px, &w, &h, err);
        if (st != FELDS_OK)
            return st;
        if (w != f->width || h != f->height) {
            free(px);
            return felds_error_set(err, FELDS_ERR_INVALID, "%s: %d x %d pixels, not the %d x %d "
                                   "of the first image", f->names[f->index], w, h, f->width,
                                   f->height);
        }
        free(f->frame);
        f->frame = px;
    }
    *t = f->t0 + f->index / f->fps;
    *pixels = f->frame;
    return 1;
}

void felds_frames_close(struct felds_frames *f)
{
    if (!f)
        return;
    felds_video_reader_close(f->video);
    for (long i = 0; i < f->count; i++)
        free(f->names[i]);
    free(f->names);
    free(f->frame);
    free(f);
}
