/* felds — images and videos: the calls, which load the media module (mod_media.c: libpng and
 * FFmpeg) on first use. */
#include "felds/media.h"
#include "felds/module.h"

#include <stdlib.h>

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
