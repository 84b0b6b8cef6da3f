/* felds — the media module: PNG through libpng, TIFF through libtiff, video through FFmpeg's
 * libraries (loaded on demand by media.c, felds/module.h). */
#include "felds/media.h"
#include "felds/output.h"

#include <libavcodec/avcodec.h>
#include <libavformat/avformat.h>
#include <libavutil/imgutils.h>
#include <libavutil/opt.h>
#include <libswscale/swscale.h>
#include <math.h>
#include <png.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <tiffio.h>

FELDS_BEGIN_DECLS
int felds_media_module_png_write(const char *path, const unsigned char *pixels, int width,
                                 int height, struct felds_error *err);
int felds_media_module_png_read(const char *path, struct felds_image *out,
                                struct felds_error *err);
int felds_media_module_tiff_read(const char *path, struct felds_image *out,
                                 struct felds_error *err);
int felds_media_module_tiff_page(const char *path, long page, struct felds_image *out,
                                 long *pages, struct felds_error *err);
int felds_media_module_can_encode(enum felds_video_codec codec);
int felds_media_module_writer_open(const char *path, enum felds_video_codec codec, int width,
                                   int height, double fps, struct felds_video_writer **out,
                                   struct felds_error *err);
int felds_media_module_writer_frame(struct felds_video_writer *w, const unsigned char *pixels,
                                    struct felds_error *err);
int felds_media_module_writer_close(struct felds_video_writer *w, int commit,
                                    struct felds_error *err);
int felds_media_module_reader_open(const char *path, struct felds_video_reader **out,
                                   struct felds_video_info *info, struct felds_error *err);
int felds_media_module_reader_frame(struct felds_video_reader *r, unsigned char *pixels,
                                    double *t, struct felds_error *err);
void felds_media_module_reader_close(struct felds_video_reader *r);
FELDS_END_DECLS

static int fail(struct felds_error *err, int status, const char *path, const char *what)
{
    felds_error_set(err, status, "%s", what);
    felds_error_locate(err, path, 0, NULL);
    return status;
}

/* ---- PNG ------------------------------------------------------------------------------------ */

static void png_error_to_jump(png_structp png, png_const_charp message)
{
    (void)message;
    png_longjmp(png, 1);
}

static void png_warning_ignored(png_structp png, png_const_charp message)
{
    (void)png, (void)message;
}

int felds_media_module_png_write(const char *path, const unsigned char *pixels, int width,
                                 int height, struct felds_error *err)
{
    struct felds_outfile of;
    int st = felds_outfile_open(&of, path, err);
    if (st != FELDS_OK)
        return st;
    png_structp png =
        png_create_write_struct(PNG_LIBPNG_VER_STRING, NULL, png_error_to_jump, png_warning_ignored);
    png_infop info = png ? png_create_info_struct(png) : NULL;
    if (!info || setjmp(png_jmpbuf(png))) {
        png_destroy_write_struct(&png, &info);
        felds_outfile_abort(&of);
        return fail(err, FELDS_ERR_IO, path, "cannot write the PNG");
    }
    png_init_io(png, of.fp);
    /* Noise does not compress: the fastest level loses almost nothing. */
    png_set_compression_level(png, 1);
    png_set_filter(png, 0, PNG_FILTER_SUB);
    png_set_IHDR(png, info, (png_uint_32)width, (png_uint_32)height, 8, PNG_COLOR_TYPE_GRAY,
                 PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
    png_write_info(png, info);
    for (int v = 0; v < height; v++)
        png_write_row(png, pixels + (size_t)v * width);
    png_write_end(png, info);
    png_destroy_write_struct(&png, &info);
    return felds_outfile_commit(&of, err);
}

/* The grey of n pixels of c channels (1 grey, 2 grey and alpha, 3 RGB, 4 RGBA) of 8 or 16
 * bits (host order) into out: Rec. 601 luma for colour. */
static void grey_of(const void *row, int depth, int c, size_t n, unsigned short *out)
{
    const unsigned char *b = row;
    const unsigned short *w = row;
    for (size_t i = 0; i < n; i++) {
        unsigned s[3];
        for (int k = 0; k < (c >= 3 ? 3 : 1); k++)
            s[k] = depth == 16 ? w[i * c + k] : b[i * c + k];
        out[i] = (unsigned short)(c >= 3 ? (299 * s[0] + 587 * s[1] + 114 * s[2] + 500) / 1000
                                         : s[0]);
    }
}

static int image_alloc(struct felds_image *im, const char *path, unsigned long w,
                       unsigned long h, struct felds_error *err)
{
    if (!(w > 0 && h > 0 && w <= FELDS_MEDIA_MAX_SIZE && h <= FELDS_MEDIA_MAX_SIZE))
        return fail(err, FELDS_ERR_SYNTAX, path, "not an image of 1 to 16384 pixels across");
    im->width = (int)w, im->height = (int)h;
    im->pixels = malloc(sizeof *im->pixels * w * h);
    return im->pixels ? FELDS_OK : felds_error_set(err, FELDS_ERR_NOMEM, "out of memory");
}

struct png_read {
    png_structp png;
    png_infop info;
    FILE *fp;
    unsigned char *raw;
    png_bytep *rows;
};

/* libpng's rows as grey: palettes expanded, grey of 1 to 4 bits widened to 8, alpha dropped,
 * 16 bits in host order (the standard scales them to 16 bits whatever sBIT says), every pass
 * of an interlaced image. */
static int png_rows(struct png_read *r, const char *path, struct felds_image *out,
                    struct felds_error *err)
{
    png_init_io(r->png, r->fp);
    png_read_info(r->png, r->info);
    png_uint_32 w = png_get_image_width(r->png, r->info), h = png_get_image_height(r->png, r->info);
    int type = png_get_color_type(r->png, r->info), depth = png_get_bit_depth(r->png, r->info);
    if (type == PNG_COLOR_TYPE_PALETTE)
        png_set_palette_to_rgb(r->png);
    if (type == PNG_COLOR_TYPE_GRAY && depth < 8)
        png_set_expand_gray_1_2_4_to_8(r->png);
    if (type & PNG_COLOR_MASK_ALPHA)
        png_set_strip_alpha(r->png);
    if (depth == 16)
        png_set_swap(r->png);
    png_set_interlace_handling(r->png);
    png_read_update_info(r->png, r->info);
    int c = png_get_channels(r->png, r->info);
    out->depth = out->bits = depth == 16 ? 16 : 8;
    int st = image_alloc(out, path, w, h, err);
    if (st != FELDS_OK)
        return st;
    size_t stride = png_get_rowbytes(r->png, r->info);
    r->raw = malloc(stride * h);
    r->rows = malloc(sizeof *r->rows * h);
    if (!r->raw || !r->rows)
        return felds_error_set(err, FELDS_ERR_NOMEM, "out of memory");
    for (png_uint_32 v = 0; v < h; v++)
        r->rows[v] = r->raw + stride * v;
    png_read_image(r->png, r->rows);
    for (png_uint_32 v = 0; v < h; v++)
        grey_of(r->rows[v], out->depth, c, w, out->pixels + (size_t)v * w);
    return FELDS_OK;
}

int felds_media_module_png_read(const char *path, struct felds_image *out,
                                struct felds_error *err)
{
    memset(out, 0, sizeof *out);
    struct png_read r = {NULL, NULL, fopen(path, "rb"), NULL, NULL};
    if (!r.fp)
        return fail(err, FELDS_ERR_NOFILE, path, "cannot open the PNG");
    r.png = png_create_read_struct(PNG_LIBPNG_VER_STRING, NULL, png_error_to_jump,
                                   png_warning_ignored);
    r.info = r.png ? png_create_info_struct(r.png) : NULL;
    int st;
    if (!r.info)
        st = felds_error_set(err, FELDS_ERR_NOMEM, "out of memory for a PNG");
    else if (setjmp(png_jmpbuf(r.png)))
        st = fail(err, FELDS_ERR_SYNTAX, path, "a damaged PNG");
    else
        st = png_rows(&r, path, out, err);
    png_destroy_read_struct(&r.png, &r.info, NULL);
    fclose(r.fp);
    free(r.raw), free(r.rows);
    if (st != FELDS_OK) {
        free(out->pixels);
        memset(out, 0, sizeof *out);
    }
    return st;
}

/* ---- TIFF ----------------------------------------------------------------------------------- */

/* libtiff's first message, kept for the error (libtiff would print it). */
static int tiff_message(TIFF *tif, void *user, const char *module, const char *fmt, va_list ap)
{
    (void)tif, (void)module;
    char *kept = user;
    if (!kept[0])
        vsnprintf(kept, 256, fmt, ap);
    return 1;
}

static int tiff_warning(TIFF *tif, void *user, const char *module, const char *fmt, va_list ap)
{
    (void)tif, (void)user, (void)module, (void)fmt, (void)ap;
    return 1;
}

/* Grey or RGB of 8 or 16 bits in contiguous strips, row by row at full depth. */
static int tiff_scanlines(TIFF *tif, int depth, int c, int white_is_zero, struct felds_image *out)
{
    void *row = _TIFFmalloc(TIFFScanlineSize(tif));
    if (!row)
        return FELDS_ERR_NOMEM;
    int st = FELDS_OK;
    size_t w = (size_t)out->width;
    for (int v = 0; v < out->height && st == FELDS_OK; v++) {
        unsigned short *dst = out->pixels + (size_t)v * w;
        if (TIFFReadScanline(tif, row, (uint32_t)v, 0) < 0)
            st = FELDS_ERR_SYNTAX;
        else
            grey_of(row, depth, c, w, dst);
        for (size_t u = 0; white_is_zero && u < w; u++)
            dst[u] = (unsigned short)((depth == 16 ? 65535 : 255) - dst[u]);
    }
    _TIFFfree(row);
    return st;
}

/* Anything else libtiff decodes (palettes, YCbCr, tiles, 1 to 8 bits), as 8-bit RGBA. */
static int tiff_rgba(TIFF *tif, struct felds_image *out)
{
    size_t n = (size_t)out->width * out->height;
    uint32_t *rgba = _TIFFmalloc((tmsize_t)(n * sizeof *rgba));
    if (!rgba)
        return FELDS_ERR_NOMEM;
    int st = TIFFReadRGBAImageOriented(tif, (uint32_t)out->width, (uint32_t)out->height, rgba,
                                       ORIENTATION_TOPLEFT, 0) ? FELDS_OK : FELDS_ERR_SYNTAX;
    for (size_t i = 0; st == FELDS_OK && i < n; i++)
        out->pixels[i] = (unsigned short)((299 * TIFFGetR(rgba[i]) + 587 * TIFFGetG(rgba[i]) +
                                           114 * TIFFGetB(rgba[i]) + 500) / 1000);
    _TIFFfree(rgba);
    out->depth = out->bits = 8;
    return st;
}

static int tiff_image(TIFF *tif, const char *path, struct felds_image *out,
                      struct felds_error *err)
{
    uint32_t w = 0, h = 0;
    uint16_t depth = 1, c = 1, photometric = PHOTOMETRIC_MINISBLACK, planar = PLANARCONFIG_CONTIG,
             format = SAMPLEFORMAT_UINT;
    TIFFGetField(tif, TIFFTAG_IMAGEWIDTH, &w);
    TIFFGetField(tif, TIFFTAG_IMAGELENGTH, &h);
    TIFFGetFieldDefaulted(tif, TIFFTAG_BITSPERSAMPLE, &depth);
    TIFFGetFieldDefaulted(tif, TIFFTAG_SAMPLESPERPIXEL, &c);
    TIFFGetField(tif, TIFFTAG_PHOTOMETRIC, &photometric);
    TIFFGetFieldDefaulted(tif, TIFFTAG_PLANARCONFIG, &planar);
    TIFFGetFieldDefaulted(tif, TIFFTAG_SAMPLEFORMAT, &format);
    int st = image_alloc(out, path, w, h, err);
    if (st != FELDS_OK)
        return st;
    int grey = photometric == PHOTOMETRIC_MINISBLACK || photometric == PHOTOMETRIC_MINISWHITE;
    int plain = format == SAMPLEFORMAT_UINT && !TIFFIsTiled(tif) && planar == PLANARCONFIG_CONTIG &&
                (depth == 8 || depth == 16) &&
                ((grey && c <= 2) || (photometric == PHOTOMETRIC_RGB && c >= 3 && c <= 4));
    if (plain) {
        out->depth = depth, out->bits = depth == 16 ? 0 : 8; /* 16 bits: the scale unstated */
        st = tiff_scanlines(tif, depth, c, photometric == PHOTOMETRIC_MINISWHITE, out);
    } else if (depth <= 8 && format == SAMPLEFORMAT_UINT) {
        st = tiff_rgba(tif, out);
    } else {
        return fail(err, FELDS_ERR_UNSUPPORTED, path,
                    "a TIFF of 16 bits in tiles or planes, or of other than whole-number samples: "
                    "save it as 8 or 16-bit grey or RGB in strips");
    }
    return st == FELDS_ERR_NOMEM ? felds_error_set(err, st, "out of memory") : st;
}

int felds_media_module_tiff_read(const char *path, struct felds_image *out,
                                 struct felds_error *err)
{
    return felds_media_module_tiff_page(path, 0, out, NULL, err);
}

/* Page `page` of a TIFF (a stack of frames, as some high-speed cameras export them; page 0
 * of any TIFF), and with pages the stack's count. */
int felds_media_module_tiff_page(const char *path, long page, struct felds_image *out,
                                 long *pages, struct felds_error *err)
{
    memset(out, 0, sizeof *out);
    char message[256] = "";
    TIFFOpenOptions *opts = TIFFOpenOptionsAlloc();
    if (!opts)
        return felds_error_set(err, FELDS_ERR_NOMEM, "out of memory");
    TIFFOpenOptionsSetErrorHandlerExtR(opts, tiff_message, message);
    TIFFOpenOptionsSetWarningHandlerExtR(opts, tiff_warning, NULL);
    TIFFOpenOptionsSetMaxSingleMemAlloc(opts, (tmsize_t)1 << 31);
    TIFF *tif = TIFFOpenExt(path, "r", opts);
    TIFFOpenOptionsFree(opts);
    if (tif && pages)
        *pages = TIFFNumberOfDirectories(tif);
    int st = !tif ? FELDS_ERR_SYNTAX
             : page < 0 || page > 65535 || !TIFFSetDirectory(tif, (tdir_t)page)
                 ? felds_error_set(err, FELDS_ERR_INVALID, "%s: no page %ld", path, page)
                 : tiff_image(tif, path, out, err);
    if (tif)
        TIFFClose(tif);
    if (st == FELDS_ERR_SYNTAX) {
        char what[300];
        snprintf(what, sizeof what, "a damaged TIFF%s%s", message[0] ? ": " : "", message);
        fail(err, st, path, what);
    }
    if (st != FELDS_OK) {
        free(out->pixels);
        memset(out, 0, sizeof *out);
    }
    return st;
}

/* ---- video out ------------------------------------------------------------------------------ */

struct felds_video_writer {
    struct felds_outfile file;
    AVFormatContext *format;
    AVCodecContext *codec;
    AVStream *stream;
    AVFrame *frame;
    AVPacket *packet;
    long n;
    int header_written;
};

static const AVCodec *encoder_for(enum felds_video_codec codec)
{
    return codec == FELDS_VIDEO_FFV1      ? avcodec_find_encoder(AV_CODEC_ID_FFV1)
           : codec == FELDS_VIDEO_FFVHUFF ? avcodec_find_encoder(AV_CODEC_ID_FFVHUFF)
                                          : avcodec_find_encoder_by_name("libx264");
}

int felds_media_module_can_encode(enum felds_video_codec codec)
{
    return encoder_for(codec) != NULL;
}

static void writer_free(struct felds_video_writer *w)
{
    av_frame_free(&w->frame);
    av_packet_free(&w->packet);
    avcodec_free_context(&w->codec);
    if (w->format) {
        if (w->format->pb)
            avio_closep(&w->format->pb);
        avformat_free_context(w->format);
    }
    free(w);
}

/* FFmpeg's error averr as status: FELDS_ERR_IO writing, FELDS_ERR_SYNTAX for a video that
 * cannot be read (the input's fault). */
static int av_fail(struct felds_error *err, int status, const char *path, const char *what,
                   int averr)
{
    char text[AV_ERROR_MAX_STRING_SIZE] = "";
    av_strerror(averr, text, sizeof text);
    felds_error_set(err, status, "%s: %s", what, text);
    felds_error_locate(err, path, 0, NULL);
    return status;
}

static int setup_encoder(struct felds_video_writer *w, const AVCodec *enc,
                         enum felds_video_codec codec, int width, int height, double fps)
{
    AVCodecContext *c = w->codec;
    c->width = width, c->height = height;
    c->time_base = av_d2q(1 / fps, 1 << 20);
    c->framerate = av_d2q(fps, 1 << 20);
    c->gop_size = codec == FELDS_VIDEO_H264 ? 50 : 1;
    c->thread_count = 0;
    AVDictionary *opts = NULL;
    if (codec == FELDS_VIDEO_FFV1) {
        c->pix_fmt = AV_PIX_FMT_GRAY8;
        av_dict_set(&opts, "level", "3", 0);
        av_dict_set(&opts, "slices", "4", 0);
        av_dict_set(&opts, "slicecrc", "1", 0);
    } else if (codec == FELDS_VIDEO_FFVHUFF) {
        c->pix_fmt = AV_PIX_FMT_GRAY8;
    } else { /* the grey levels go into the luma as they are: full range, and marked so */
        c->pix_fmt = AV_PIX_FMT_YUV420P;
        c->color_range = AVCOL_RANGE_JPEG;
        av_dict_set(&opts, "preset", "veryfast", 0);
        av_dict_set(&opts, "crf", "18", 0); /* as a camera writes it (a GoPro's bit rate) */
    }
    if (w->format->oformat->flags & AVFMT_GLOBALHEADER)
        c->flags |= AV_CODEC_FLAG_GLOBAL_HEADER;
    int r = avcodec_open2(c, enc, &opts);
    av_dict_free(&opts);
    return r;
}

int felds_media_module_writer_open(const char *path, enum felds_video_codec codec, int width,
                                   int height, double fps, struct felds_video_writer **out,
                                   struct felds_error *err)
{
    *out = NULL;
    const AVCodec *enc = encoder_for(codec);
    if (!enc)
        return fail(err, FELDS_ERR_UNSUPPORTED, path,
                    codec == FELDS_VIDEO_FFV1      ? "FFmpeg has no FFV1 encoder"
                    : codec == FELDS_VIDEO_FFVHUFF ? "FFmpeg has no FFVHuff encoder"
                                                   : "FFmpeg has no H.264 encoder (libx264)");
    if (codec == FELDS_VIDEO_H264 && (width % 2 || height % 2))
        return fail(err, FELDS_ERR_INVALID, path, "H.264 needs an even width and height");
    av_log_set_level(AV_LOG_QUIET); /* its errors come back as statuses */
    struct felds_video_writer *w = calloc(1, sizeof *w);
    if (!w)
        return felds_error_set(err, FELDS_ERR_NOMEM, "out of memory for a video");
    int st = felds_outfile_open(&w->file, path, err);
    if (st != FELDS_OK) {
        free(w);
        return st;
    }
    fclose(w->file.fp); /* FFmpeg writes the temporary file by its name */
    w->file.fp = NULL;
    const char *container = codec == FELDS_VIDEO_H264 ? "mp4" : "matroska";
    int r = avformat_alloc_output_context2(&w->format, NULL, container, w->file.temp);
    if (r >= 0 && !(w->codec = avcodec_alloc_context3(enc)))
        r = AVERROR(ENOMEM);
    if (r >= 0 && !(w->stream = avformat_new_stream(w->format, NULL)))
        r = AVERROR(ENOMEM);
    if (r >= 0)
        r = setup_encoder(w, enc, codec, width, height, fps);
    if (r >= 0)
        r = avcodec_parameters_from_context(w->stream->codecpar, w->codec);
    if (r >= 0) {
        w->stream->time_base = w->codec->time_base;
        w->stream->avg_frame_rate = w->codec->framerate;
        r = avio_open(&w->format->pb, w->file.temp, AVIO_FLAG_WRITE);
    }
    if (r >= 0)
        r = avformat_write_header(w->format, NULL);
    if (r >= 0) {
        w->header_written = 1;
        w->frame = av_frame_alloc();
        w->packet = av_packet_alloc();
        if (!w->frame || !w->packet)
            r = AVERROR(ENOMEM);
    }
    if (r >= 0) {
        w->frame->format = w->codec->pix_fmt;
        w->frame->width = width, w->frame->height = height;
        r = av_frame_get_buffer(w->frame, 0);
    }
    if (r < 0) {
        felds_outfile_abort(&w->file);
        writer_free(w);
        return av_fail(err, FELDS_ERR_IO, path, "cannot start the video", r);
    }
    *out = w;
    return FELDS_OK;
}

/* Hands the encoder a frame (NULL: the end) and writes every packet it gives back. */
static int encode(struct felds_video_writer *w, AVFrame *frame)
{
    int r = avcodec_send_frame(w->codec, frame);
    while (r >= 0) {
        r = avcodec_receive_packet(w->codec, w->packet);
        if (r == AVERROR(EAGAIN) || r == AVERROR_EOF)
            return 0;
        if (r < 0)
            break;
        av_packet_rescale_ts(w->packet, w->codec->time_base, w->stream->time_base);
        w->packet->stream_index = w->stream->index;
        r = av_interleaved_write_frame(w->format, w->packet);
    }
    return r;
}

int felds_media_module_writer_frame(struct felds_video_writer *w, const unsigned char *pixels,
                                    struct felds_error *err)
{
    AVFrame *f = w->frame;
    int r = av_frame_make_writable(f);
    if (r >= 0) {
        for (int v = 0; v < f->height; v++)
            memcpy(f->data[0] + (size_t)v * f->linesize[0], pixels + (size_t)v * f->width,
                   (size_t)f->width);
        if (f->format == AV_PIX_FMT_YUV420P) /* grey: no colour */
            for (int p = 1; p <= 2; p++)
                for (int v = 0; v < f->height / 2; v++)
                    memset(f->data[p] + (size_t)v * f->linesize[p], 128, (size_t)f->width / 2);
        f->pts = w->n++;
        r = encode(w, f);
    }
    return r < 0 ? av_fail(err, FELDS_ERR_IO, w->file.path, "cannot encode a frame", r) : FELDS_OK;
}

int felds_media_module_writer_close(struct felds_video_writer *w, int commit,
                                    struct felds_error *err)
{
    int r = 0, st = FELDS_OK;
    if (commit) {
        r = encode(w, NULL);
        if (r >= 0)
            r = av_write_trailer(w->format);
        if (r < 0)
            st = av_fail(err, FELDS_ERR_IO, w->file.path, "cannot finish the video", r);
    }
    if (w->format->pb)
        avio_closep(&w->format->pb);
    if (commit && st == FELDS_OK)
        st = felds_outfile_commit(&w->file, err);
    else
        felds_outfile_abort(&w->file);
    writer_free(w);
    return st;
}

/* ---- video in ------------------------------------------------------------------------------- */

struct felds_video_reader {
    char path[FELDS_PATH_MAX];
    AVFormatContext *format;
    AVCodecContext *codec;
    AVFrame *frame;
    AVPacket *packet;
    struct SwsContext *sws;
    int stream, flushing;
    int width, height; /* of every frame handed out */
    int64_t first_pts;
    double time_base;
};

void felds_media_module_reader_close(struct felds_video_reader *r)
{
    if (!r)
        return;
    sws_freeContext(r->sws);
    av_frame_free(&r->frame);
    av_packet_free(&r->packet);
    avcodec_free_context(&r->codec);
    avformat_close_input(&r->format);
    free(r);
}

int felds_media_module_reader_open(const char *path, struct felds_video_reader **out,
                                   struct felds_video_info *info, struct felds_error *err)
{
    *out = NULL;
    struct felds_video_reader *r = calloc(1, sizeof *r);
    if (!r)
        return felds_error_set(err, FELDS_ERR_NOMEM, "out of memory for a video");
    snprintf(r->path, sizeof r->path, "%s", path);
    av_log_set_level(AV_LOG_QUIET); /* its errors come back as statuses */
    const AVCodec *dec = NULL;
    int e = avformat_open_input(&r->format, path, NULL, NULL);
    if (e >= 0)
        e = avformat_find_stream_info(r->format, NULL);
    if (e >= 0)
        e = r->stream = av_find_best_stream(r->format, AVMEDIA_TYPE_VIDEO, -1, -1, &dec, 0);
    if (e >= 0 && !(r->codec = avcodec_alloc_context3(dec)))
        e = AVERROR(ENOMEM);
    if (e >= 0)
        e = avcodec_parameters_to_context(r->codec, r->format->streams[r->stream]->codecpar);
    if (e >= 0) { /* decode on every core: frames (H.264) or slices (FFV1) in parallel */
        r->codec->thread_count = 0;
        r->codec->thread_type = FF_THREAD_FRAME | FF_THREAD_SLICE;
        e = avcodec_open2(r->codec, dec, NULL);
    }
    if (e >= 0 && (!(r->frame = av_frame_alloc()) || !(r->packet = av_packet_alloc())))
        e = AVERROR(ENOMEM);
    if (e < 0) {
        felds_media_module_reader_close(r);
        return av_fail(err, FELDS_ERR_SYNTAX, path, "cannot read the video", e);
    }
    AVStream *s = r->format->streams[r->stream];
    r->time_base = av_q2d(s->time_base);
    r->first_pts = AV_NOPTS_VALUE;
    memset(info, 0, sizeof *info);
    info->width = r->width = r->codec->width;
    info->height = r->height = r->codec->height;
    AVRational rate = av_guess_frame_rate(r->format, s, NULL);
    info->fps = rate.num > 0 && rate.den > 0 ? av_q2d(rate) : 0;
    info->frames = s->nb_frames > 0 ? (long)s->nb_frames : -1;
    snprintf(info->codec, sizeof info->codec, "%s", dec->name);
    *out = r;
    return FELDS_OK;
}

/* The decoder's next frame in r->frame: 1, or 0 at the end, or an AVERROR. */
static int decode_next(struct felds_video_reader *r)
{
    for (;;) {
        int e = avcodec_receive_frame(r->codec, r->frame);
        if (e >= 0)
            return 1;
        if (e == AVERROR_EOF)
            return 0;
        if (e != AVERROR(EAGAIN))
            return e;
        if (r->flushing)
            return 0;
        e = av_read_frame(r->format, r->packet);
        if (e == AVERROR_EOF) {
            r->flushing = 1;
            avcodec_send_packet(r->codec, NULL);
            continue;
        }
        if (e < 0)
            return e;
        if (r->packet->stream_index == r->stream)
            e = avcodec_send_packet(r->codec, r->packet);
        av_packet_unref(r->packet);
        if (e < 0 && e != AVERROR(EAGAIN))
            return e;
    }
}

/* 1 when the frame's luma is in the limited (video) range, 16-235: a YUV frame not marked
 * full range (H.264 and H.265 from cameras, unless their stream says otherwise); grey
 * formats and the yuvj ones are full range. */
static int limited_range(const AVFrame *f, const AVPixFmtDescriptor *d)
{
    return d->nb_components >= 3 && f->color_range != AVCOL_RANGE_JPEG &&
           strncmp(d->name, "yuvj", 4) != 0;
}

/* 8-bit luma planes are the grey image, limited range expanded to full (so that an edge's
 * contrast and the flash's lift are the scene's, whatever the camera wrote); anything else
 * goes through swscale. */
static int to_grey(struct felds_video_reader *r, unsigned char *pixels)
{
    AVFrame *f = r->frame;
    const AVPixFmtDescriptor *d = av_pix_fmt_desc_get(f->format);
    int luma = d && !(d->flags & (AV_PIX_FMT_FLAG_RGB | AV_PIX_FMT_FLAG_PAL)) &&
               (d->flags & AV_PIX_FMT_FLAG_PLANAR || d->nb_components == 1) &&
               d->comp[0].depth == 8 && d->comp[0].step == 1;
    if (luma) {
        for (int v = 0; v < f->height; v++)
            memcpy(pixels + (size_t)v * f->width, f->data[0] + (size_t)v * f->linesize[0],
                   (size_t)f->width);
        if (limited_range(f, d)) {
            unsigned char full[256];
            for (int y = 0; y < 256; y++) {
                long g = lround((y - 16) * 255.0 / 219.0);
                full[y] = (unsigned char)(g < 0 ? 0 : g > 255 ? 255 : g);
            }
            for (size_t i = 0; i < (size_t)f->width * f->height; i++)
                pixels[i] = full[pixels[i]];
        }
        return 0;
    }
    r->sws = sws_getCachedContext(r->sws, f->width, f->height, f->format, f->width, f->height,
                                  AV_PIX_FMT_GRAY8, SWS_POINT, NULL, NULL, NULL);
    if (!r->sws)
        return AVERROR(EINVAL);
    uint8_t *dst[4] = {pixels};
    int stride[4] = {f->width};
    sws_scale(r->sws, (const uint8_t *const *)f->data, f->linesize, 0, f->height, dst, stride);
    return 0;
}

int felds_media_module_reader_frame(struct felds_video_reader *r, unsigned char *pixels,
                                    double *t, struct felds_error *err)
{
    int e = decode_next(r);
    if (e == 1) {
        int64_t pts = r->frame->best_effort_timestamp;
        if (r->first_pts == AV_NOPTS_VALUE)
            r->first_pts = pts;
        *t = pts == AV_NOPTS_VALUE ? NAN : (double)(pts - r->first_pts) * r->time_base;
        e = r->frame->width == r->width && r->frame->height == r->height ? to_grey(r, pixels)
                                                                         : AVERROR_INVALIDDATA;
        av_frame_unref(r->frame);
        if (e >= 0)
            return 1;
    }
    if (e == 0)
        return 0;
    return av_fail(err, FELDS_ERR_SYNTAX, r->path, "cannot decode a frame", e);
}
