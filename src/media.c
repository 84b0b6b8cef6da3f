/* felds — images and videos: the calls, which load the media module (mod_media.c: libpng,
 * libtiff and FFmpeg) on first use; BMP and PNM read here. */
#define _POSIX_C_SOURCE 200809L /* opendir, strdup, strcasecmp */
#include "felds/media.h"
#include "felds/module.h"
#include "felds/output.h"

#include <ctype.h>
#include <dirent.h>
#include <errno.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>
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
typedef int image_read_fn(const char *, struct felds_image *, struct felds_error *);
typedef int tiff_page_fn(const char *, long, struct felds_image *, long *, struct felds_error *);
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

/* ---- images ------------------------------------------------------------------------------ */

static int image_alloc(struct felds_image *im, const char *path, long w, long h, int depth,
                       struct felds_error *err)
{
    if (!(w > 0 && h > 0 && w <= FELDS_MEDIA_MAX_SIZE && h <= FELDS_MEDIA_MAX_SIZE))
        return felds_error_set(err, FELDS_ERR_SYNTAX, "%s: not an image of 1 to %d pixels across",
                               path, FELDS_MEDIA_MAX_SIZE);
    im->width = (int)w, im->height = (int)h, im->depth = im->bits = depth;
    im->pixels = malloc(sizeof *im->pixels * (size_t)w * (size_t)h);
    return im->pixels ? FELDS_OK : felds_error_set(err, FELDS_ERR_NOMEM, "%s: out of memory", path);
}

static unsigned short luma(unsigned r, unsigned g, unsigned b)
{
    return (unsigned short)((299 * r + 587 * g + 114 * b + 500) / 1000);
}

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

/* A binary PGM or PPM of 8 or 16 bits (big-endian, as Netpbm writes them). A maximum of 2^b - 1
 * is b significant bits; any other is rescaled to the full 8 or 16. */
static int pnm_read(FILE *f, const char *path, struct felds_image *out, struct felds_error *err)
{
    char magic[2] = {0, 0};
    int colour = fread(magic, 1, 2, f) == 2 && magic[0] == 'P' && magic[1] == '6';
    long w = -1, h = -1, max = -1;
    if (magic[0] == 'P' && (magic[1] == '5' || magic[1] == '6'))
        w = pnm_number(f), h = pnm_number(f), max = pnm_number(f);
    if (!(w > 0 && h > 0 && max > 0 && max <= 65535))
        return felds_error_set(err, FELDS_ERR_SYNTAX, "%s: not a binary PGM (P5) or PPM (P6)",
                               path);
    int depth = max > 255 ? 16 : 8, st = image_alloc(out, path, w, h, depth, err);
    if (st != FELDS_OK)
        return st;
    int c = colour ? 3 : 1, bytes = depth / 8, bits = 0;
    while (bits < 16 && (1L << bits) - 1 < max)
        bits++;
    int keep = (1L << bits) - 1 == max && bits >= 8; /* b significant bits as they are */
    out->bits = keep ? bits : depth;
    long full = depth == 16 ? 65535 : 255;
    size_t n = (size_t)w * (size_t)h;
    unsigned char sample[6];
    for (size_t i = 0; i < n; i++) {
        if (fread(sample, (size_t)bytes, (size_t)c, f) != (size_t)c)
            return felds_error_set(err, FELDS_ERR_SYNTAX, "%s: the image ends early", path);
        unsigned s[3];
        for (int k = 0; k < c; k++)
            s[k] = bytes == 2 ? (unsigned)sample[2 * k] << 8 | sample[2 * k + 1] : sample[k];
        long v = c == 3 ? luma(s[0], s[1], s[2]) : s[0];
        if (v > max)
            v = max;
        out->pixels[i] = (unsigned short)(keep ? v : (v * full + max / 2) / max);
    }
    return FELDS_OK;
}

/* Little-endian numbers of a BMP header. */
static unsigned long le(const unsigned char *b, int n)
{
    unsigned long v = 0;
    for (int i = n - 1; i >= 0; i--)
        v = v << 8 | b[i];
    return v;
}

/* A channel of a bit-field pixel, scaled to 0..255. */
static unsigned field_value(unsigned long pixel, unsigned long mask)
{
    if (!mask)
        return 0;
    int shift = 0;
    while (!(mask >> shift & 1))
        shift++;
    unsigned long top = mask >> shift;
    return (unsigned)(((pixel & mask) >> shift) * 255 / top);
}

struct bmp_layout {
    long width, height; /* height < 0: the top row first */
    int bpp, palette_entry;
    unsigned long offset, masks[3];
    unsigned short palette[256];
};

/* The headers of a BMP file (every version: core, info, V4, V5). */
static int bmp_header(FILE *f, const char *path, struct bmp_layout *b, struct felds_error *err)
{
    unsigned char h[14 + 124 + 12];
    memset(h, 0, sizeof h);
    if (fread(h, 1, 18, f) != 18)
        return felds_error_set(err, FELDS_ERR_SYNTAX, "%s: not a BMP", path);
    unsigned long info = le(h + 14, 4);
    if (info < 12 || info > 124 || fread(h + 18, 1, info - 4, f) != info - 4)
        return felds_error_set(err, FELDS_ERR_SYNTAX, "%s: not a BMP header", path);
    b->offset = le(h + 10, 4);
    unsigned long compression = 0;
    if (info == 12) {
        b->width = (long)le(h + 18, 2), b->height = (long)le(h + 20, 2);
        b->bpp = (int)le(h + 24, 2), b->palette_entry = 3;
    } else {
        b->width = (long)(int32_t)le(h + 18, 4), b->height = (long)(int32_t)le(h + 22, 4);
        b->bpp = (int)le(h + 28, 2), compression = le(h + 30, 4), b->palette_entry = 4;
    }
    if (compression == 3 && info == 40 && fread(h + 54, 1, 12, f) != 12) /* masks after */
        return felds_error_set(err, FELDS_ERR_SYNTAX, "%s: the BMP ends early", path);
    int fields = compression == 3 || compression == 6;
    if (!(compression == 0 || fields) ||
        !(b->bpp == 1 || b->bpp == 4 || b->bpp == 8 || b->bpp == 16 || b->bpp == 24 ||
          b->bpp == 32) || (fields && b->bpp != 16 && b->bpp != 32))
        return felds_error_set(err, FELDS_ERR_UNSUPPORTED, "%s: a BMP of %d bits compressed as %lu:"
                               " only uncompressed or bit-field BMPs are read", path, b->bpp,
                               compression);
    static const unsigned long m16[3] = {0x7C00, 0x3E0, 0x1F}, m32[3] = {0xFF0000, 0xFF00, 0xFF};
    for (int k = 0; k < 3; k++)
        b->masks[k] = fields ? le(h + 54 + 4 * k, 4) : b->bpp == 16 ? m16[k] : m32[k];
    if (b->bpp <= 8) { /* the palette follows the headers */
        unsigned char e[4];
        for (int i = 0; i < 1 << b->bpp; i++)
            b->palette[i] = fread(e, 1, (size_t)b->palette_entry, f) == (size_t)b->palette_entry
                                ? luma(e[2], e[1], e[0]) : 0;
    }
    return FELDS_OK;
}

static int bmp_read(FILE *f, const char *path, struct felds_image *out, struct felds_error *err)
{
    struct bmp_layout b = {0};
    int st = bmp_header(f, path, &b, err);
    long h = b.height < 0 ? -b.height : b.height;
    if (st == FELDS_OK)
        st = image_alloc(out, path, b.width, h, 8, err);
    if (st != FELDS_OK)
        return st;
    size_t stride = ((size_t)b.width * (size_t)b.bpp + 31) / 32 * 4;
    unsigned char *row = malloc(stride);
    if (!row)
        return felds_error_set(err, FELDS_ERR_NOMEM, "%s: out of memory", path);
    if (fseek(f, (long)b.offset, SEEK_SET) != 0)
        st = felds_error_set(err, FELDS_ERR_SYNTAX, "%s: the BMP ends early", path);
    for (long r = 0; st == FELDS_OK && r < h; r++) {
        if (fread(row, 1, stride, f) != stride) {
            st = felds_error_set(err, FELDS_ERR_SYNTAX, "%s: the BMP ends early", path);
            break;
        }
        unsigned short *dst = out->pixels + (size_t)(b.height < 0 ? r : h - 1 - r) * b.width;
        for (long u = 0; u < b.width; u++) {
            if (b.bpp <= 8) {
                int per = 8 / b.bpp, byte = row[u / per];
                int index = byte >> (8 - b.bpp * (u % per + 1)) & ((1 << b.bpp) - 1);
                dst[u] = b.palette[index];
            } else if (b.bpp == 24) {
                dst[u] = luma(row[3 * u + 2], row[3 * u + 1], row[3 * u]);
            } else {
                unsigned long p = le(row + u * (b.bpp / 8), b.bpp / 8);
                dst[u] = luma(field_value(p, b.masks[0]), field_value(p, b.masks[1]),
                              field_value(p, b.masks[2]));
            }
        }
    }
    free(row);
    return st;
}

int felds_image_read(const char *path, struct felds_image *out, struct felds_error *err)
{
    memset(out, 0, sizeof *out);
    FILE *f = fopen(path, "rb");
    if (!f)
        return felds_error_set(err, FELDS_ERR_NOFILE, "%s: %s", path, strerror(errno));
    unsigned char magic[4] = {0, 0, 0, 0};
    size_t got = fread(magic, 1, 4, f);
    rewind(f);
    int st;
    if (got >= 2 && magic[0] == 'B' && magic[1] == 'M') {
        st = bmp_read(f, path, out, err);
    } else if (got >= 2 && magic[0] == 'P' && (magic[1] == '5' || magic[1] == '6')) {
        st = pnm_read(f, path, out, err);
    } else if (got == 4 && (memcmp(magic, "\x89PNG", 4) == 0 || memcmp(magic, "II*", 4) == 0 ||
                            memcmp(magic, "MM\0*", 4) == 0)) {
        fclose(f), f = NULL;
        ENTRY(image_read_fn, read, magic[0] == 0x89 ? "felds_media_module_png_read"
                                                    : "felds_media_module_tiff_read");
        st = read(path, out, err);
    } else {
        st = felds_error_set(err, FELDS_ERR_SYNTAX, "%s: not a PNG, TIFF, BMP, PGM or PPM image",
                             path);
    }
    if (f)
        fclose(f);
    if (st != FELDS_OK)
        felds_image_free(out);
    return st;
}

void felds_image_free(struct felds_image *image)
{
    free(image->pixels);
    memset(image, 0, sizeof *image);
}

int felds_image_used_bits(const struct felds_image *image)
{
    unsigned max = 0;
    for (size_t i = 0, n = (size_t)image->width * image->height; i < n; i++)
        if (image->pixels[i] > max)
            max = image->pixels[i];
    int bits = 8;
    while (bits < 16 && max >> bits)
        bits++;
    return bits;
}

void felds_image_to_8(const struct felds_image *image, int bits, unsigned char *out)
{
    int shift = bits > 8 ? bits - 8 : 0;
    unsigned half = shift ? 1u << (shift - 1) : 0;
    for (size_t i = 0, n = (size_t)image->width * image->height; i < n; i++) {
        unsigned v = (image->pixels[i] + half) >> shift;
        out[i] = (unsigned char)(v > 255 ? 255 : v);
    }
}

/* The full scale an image is read by alone: what it states, else what it uses. */
static int own_bits(const struct felds_image *image)
{
    return image->bits ? image->bits : felds_image_used_bits(image);
}

int felds_image_read8(const char *path, unsigned char **pixels, int *width, int *height,
                      struct felds_error *err)
{
    *pixels = NULL;
    struct felds_image im;
    int st = felds_image_read(path, &im, err);
    if (st != FELDS_OK)
        return st;
    *pixels = malloc((size_t)im.width * im.height);
    if (!*pixels) {
        felds_image_free(&im);
        return felds_error_set(err, FELDS_ERR_NOMEM, "%s: out of memory", path);
    }
    felds_image_to_8(&im, own_bits(&im), *pixels);
    *width = im.width, *height = im.height;
    felds_image_free(&im);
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
    /* or a folder's images, or a TIFF's pages (stack: dir is the file) */
    char dir[FELDS_PATH_MAX];
    char **names;
    long count;
    int stack;
    int bits; /* the images' full scale, 2^bits - 1, for all of them alike */
};

static int image_name(const char *name)
{
    const char *dot = strrchr(name, '.');
    static const char *const ends[] = {".png", ".tif", ".tiff", ".bmp", ".pgm", ".ppm"};
    for (size_t i = 0; dot && i < sizeof ends / sizeof *ends; i++)
        if (strcasecmp(dot, ends[i]) == 0)
            return 1;
    return 0;
}

static int by_name(const void *a, const void *b)
{
    return strcmp(*(char *const *)a, *(char *const *)b);
}

/* The folder's image i, or the stack's page i. */
static int read_image(const struct felds_frames *f, long i, struct felds_image *im,
                      struct felds_error *err)
{
    if (f->stack) {
        ENTRY(tiff_page_fn, page, "felds_media_module_tiff_page");
        return page(f->dir, i, im, NULL, err);
    }
    char path[FELDS_PATH_MAX];
    int len = snprintf(path, sizeof path, "%s/%s", f->dir, f->names[i]);
    if (len < 0 || (size_t)len >= sizeof path)
        return felds_error_set(err, FELDS_ERR_INVALID, "%s: the path is too long", f->names[i]);
    return felds_image_read(path, im, err);
}

/* The full scale of a folder's images, from the first and, when it states none, up to eight
 * more spread over the sequence: one scale for every frame, so that a flash or a bright frame
 * does not change the others' levels. */
static int folder_bits(const struct felds_frames *f, const struct felds_image *first, int *bits,
                       struct felds_error *err)
{
    *bits = first->bits;
    if (*bits)
        return FELDS_OK;
    *bits = felds_image_used_bits(first);
    long samples = f->count < 9 ? f->count : 9;
    for (long k = 1; k < samples; k++) {
        struct felds_image im;
        int st = read_image(f, k * (f->count - 1) / (samples - 1), &im, err);
        if (st != FELDS_OK)
            return st;
        int b = felds_image_used_bits(&im);
        *bits = b > *bits ? b : *bits;
        felds_image_free(&im);
    }
    return FELDS_OK;
}

/* The folder's image i as the frame. */
static int load_frame(struct felds_frames *f, long i, struct felds_error *err)
{
    struct felds_image im;
    int st = read_image(f, i, &im, err);
    if (st != FELDS_OK)
        return st;
    if (!f->frame) { /* the first sets the size and the scale */
        f->width = im.width, f->height = im.height;
        f->frame = malloc((size_t)im.width * im.height);
        st = f->frame ? folder_bits(f, &im, &f->bits, err)
                      : felds_error_set(err, FELDS_ERR_NOMEM, "out of memory");
    } else if (im.width != f->width || im.height != f->height) {
        char which[FELDS_PATH_MAX + 32];
        snprintf(which, sizeof which, "%s, page %ld", f->dir, i);
        st = felds_error_set(err, FELDS_ERR_INVALID, "%s: %d x %d pixels, not the %d x %d of the "
                             "first image", f->stack ? which : f->names[i], im.width, im.height,
                             f->width, f->height);
    }
    if (st == FELDS_OK)
        felds_image_to_8(&im, f->bits, f->frame);
    felds_image_free(&im);
    return st;
}

/* 1 for a file that begins as a TIFF does. */
static int is_tiff(const char *path)
{
    FILE *in = fopen(path, "rb");
    unsigned char magic[4] = {0, 0, 0, 0};
    size_t got = in ? fread(magic, 1, 4, in) : 0;
    if (in)
        fclose(in);
    return got == 4 && (memcmp(magic, "II*", 4) == 0 || memcmp(magic, "MM\0*", 4) == 0);
}

/* A TIFF's pages as the frames, in their order. */
static int tiff_stack(struct felds_frames *f, const char *path, struct felds_error *err)
{
    ENTRY(tiff_page_fn, page, "felds_media_module_tiff_page");
    struct felds_image im;
    int st = page(path, 0, &im, &f->count, err);
    felds_image_free(&im);
    snprintf(f->dir, sizeof f->dir, "%s", path);
    f->stack = 1;
    return st;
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
        st = felds_error_set(err, FELDS_ERR_INVALID, "%s: no PNG, TIFF, BMP, PGM or PPM images",
                             path);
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
    } else if (S_ISDIR(sb.st_mode) || is_tiff(path)) {
        const char *what = S_ISDIR(sb.st_mode) ? "a folder of images" : "a TIFF's pages";
        st = fps > 0 ? S_ISDIR(sb.st_mode) ? list_folder(f, path, err) : tiff_stack(f, path, err)
                     : felds_error_set(err, FELDS_ERR_INVALID,
                                       "%s: %s have no times: give a frame rate", path, what);
        if (st == FELDS_OK) /* the first image sets the size */
            st = load_frame(f, 0, err);
        info->width = f->width, info->height = f->height, info->fps = fps;
        info->frames = f->count;
        snprintf(info->codec, sizeof info->codec, "%s", f->stack ? "TIFF pages" : "images");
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
        int st = load_frame(f, f->index, err);
        if (st != FELDS_OK)
            return st;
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
    for (long i = 0; f->names && i < f->count; i++)
        free(f->names[i]);
    free(f->names);
    free(f->frame);
    free(f);
}
