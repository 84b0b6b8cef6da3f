/* felds — images and videos: 8-bit grey frames to PNG files (libpng) and video files (FFmpeg's
 * libraries); images of 8 and 16 bits from PNG, TIFF (libtiff), BMP and PNM files. The work is done by the media module (felds/module.h), loaded on first
 * use, so that nothing else loads FFmpeg; without it the calls return FELDS_ERR_UNSUPPORTED.
 *
 * Frames are row-major, width x height bytes, the top row first. Files are written to a
 * temporary name and renamed when complete (felds/output.h).
 */
#ifndef FELDS_MEDIA_H
#define FELDS_MEDIA_H

#include "felds/export.h"

#include "felds/status.h"

FELDS_BEGIN_DECLS

#define FELDS_MEDIA_MAX_SIZE 16384 /* pixels across an image read, at most */

/* Writes a grey PNG. */
int felds_png_write(const char *path, const unsigned char *pixels, int width, int height,
                    struct felds_error *err);

/* A grey image as read from a file: its samples widened to 16 bits. */
struct felds_image {
    unsigned short *pixels; /* width x height, the top row first (malloc'd: felds_image_free) */
    int width, height;
    int depth; /* the file's bits a sample: 8 or 16 */
    int bits;  /* the samples' full scale, 2^bits - 1, where the file states it: 8 for an 8-bit
                * file, 16 for a 16-bit PNG (the standard scales samples of any precision to
                * the depth), b for a PNM of maximum 2^b - 1; 0 for a 16-bit TIFF, whose 12-bit
                * cameras often write 0..4095 and say nothing */
};

/* Reads an image of any of these, told apart by their first bytes: PNG (any colour type, 1 to
 * 16 bits), TIFF (grey or RGB of 8 or 16 bits in strips; anything else libtiff decodes, as 8
 * bits), BMP (1, 4, 8 bits with a palette; 16, 24, 32 bits; uncompressed or bit fields) and
 * binary PGM or PPM (P5, P6, 8 or 16 bits). Colour becomes its Rec. 601 luma, alpha is dropped.
 * PNG and TIFF need the media module; BMP and PNM do not. FELDS_ERR_SYNTAX naming the file for
 * anything else or damaged. On failure out holds no pixels. */
int felds_image_read(const char *path, struct felds_image *out, struct felds_error *err);
void felds_image_free(struct felds_image *image);

/* The bit length of the largest sample (at least 8): a 12-bit camera's image in a 16-bit TIFF
 * gives 12 (or less, for a dark image). */
int felds_image_used_bits(const struct felds_image *image);

/* The image as 8 bits (width x height bytes into out): the top 8 of `bits` bits of each
 * sample, rounded, and 255 where a sample exceeds 2^bits - 1. */
void felds_image_to_8(const struct felds_image *image, int bits, unsigned char *out);

/* felds_image_read as 8 bits by the image's own full scale (its stated bits, else
 * felds_image_used_bits) into *pixels (malloc'd, the caller's to free). */
int felds_image_read8(const char *path, unsigned char **pixels, int *width, int *height,
                      struct felds_error *err);

enum felds_video_codec {
    FELDS_VIDEO_FFV1,    /* lossless FFV1 in Matroska (.mkv): the smallest lossless files */
    FELDS_VIDEO_H264,    /* H.264 (libx264, CRF 18: as a camera writes it) in MP4 (.mp4) */
    FELDS_VIDEO_FFVHUFF  /* lossless HuffYUV (FFmpeg's FFVHuff) in Matroska (.mkv): about ten
                          * times as fast as FFV1 to write and five to read, a fifth larger */
};

/* 1 when the codec's encoder is there (libx264 is a separate part of FFmpeg). */
int felds_video_can_encode(enum felds_video_codec codec);

/* A video being written: frames at a constant rate fps. Owned by the caller: exactly one
 * felds_video_writer_close, which commits the file (commit 1) or removes it (commit 0). */
struct felds_video_writer;
int felds_video_writer_open(const char *path, enum felds_video_codec codec, int width, int height,
                            double fps, struct felds_video_writer **out, struct felds_error *err);
int felds_video_writer_frame(struct felds_video_writer *w, const unsigned char *pixels,
                             struct felds_error *err);
int felds_video_writer_close(struct felds_video_writer *w, int commit, struct felds_error *err);

/* A video being read, frame by frame, as 8-bit grey (the luma plane). Owned by the caller:
 * felds_video_reader_close. */
struct felds_video_info {
    int width, height;
    double fps;     /* the stream's average frame rate (0 when the container does not say) */
    long frames;    /* the stream's frame count when the container knows it, else -1 */
    char codec[32]; /* the decoder's name */
};
struct felds_video_reader;
int felds_video_reader_open(const char *path, struct felds_video_reader **out,
                            struct felds_video_info *info, struct felds_error *err);

/* The next frame into pixels (width x height bytes) and its time (s, from the stream's first
 * frame, by the container's time stamps). 1: a frame; 0: the end; < 0: an error. */
int felds_video_reader_frame(struct felds_video_reader *r, unsigned char *pixels, double *t,
                             struct felds_error *err);
void felds_video_reader_close(struct felds_video_reader *r);

/* A camera's frames, one by one, from a video file, a folder of images (PNG, TIFF, BMP, PGM
 * or PPM, in the order of their names, all of one size) or a TIFF's pages (a stack, in their
 * order). Images that do not state their full scale (16-bit TIFFs) are read by the largest
 * felds_image_used_bits of up to nine of them spread over the sequence (the first, the last
 * and seven between), the same for every frame, so that a 12-bit camera's frames keep their
 * contrast in 8 bits. fps > 0 times frame k at t0 + k / fps; fps = 0 takes a video's own
 * time stamps (plus t0) and is refused for images, which have none. Owned by the caller:
 * felds_frames_close. */
struct felds_frames;
int felds_frames_open(const char *path, double fps, double t0, struct felds_frames **out,
                      struct felds_video_info *info, struct felds_error *err);

/* The next frame: 1 with *pixels (width x height bytes, the source's: valid until the next
 * call) and its time, 0 at the end, < 0 an error (an image of another size, a damaged
 * file). */
int felds_frames_next(struct felds_frames *f, const unsigned char **pixels, double *t,
                      struct felds_error *err);
void felds_frames_close(struct felds_frames *f);

FELDS_END_DECLS

#endif
