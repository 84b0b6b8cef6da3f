/* Images as cameras and their software export them, written by this file: BMP and PGM byte by
 * byte, PNG and TIFF through libpng and libtiff's own writers. Each reads back to the values
 * written, at the depth written; a folder of 12-bit frames in 16-bit TIFFs keeps its 12 bits'
 * contrast in 8 bits; a damaged file is refused, never read as something. */
#define _POSIX_C_SOURCE 200809L
#define FELDS_TEST_SCRATCH "image"
#include "felds_test.h"

#include "felds/media.h"

#include <png.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <tiffio.h>

enum { W = 37, H = 23 }; /* odd sizes: BMP rows padded, TIFF strips uneven */

/* A 12-bit picture: a ramp and a grain, every value different from its neighbours. */
static unsigned value12(int u, int v)
{
    return (unsigned)(u * 97 + v * 173 + (u * v) % 41) % 4096;
}

static void path_of(char *path, size_t n, const char *name)
{
    snprintf(path, n, "%s/%s", felds_test_dir, name);
}

static void put_le(FILE *f, unsigned long v, int bytes)
{
    for (int i = 0; i < bytes; i++)
        fputc((int)(v >> 8 * i & 0xFF), f);
}

/* A BMP of bpp bits (8: a grey palette; 24; 32 as bit fields), bottom-up or top-down. */
static void write_bmp(const char *path, int bpp, int top_down)
{
    FILE *f = fopen(path, "wb");
    int stride = (W * bpp + 31) / 32 * 4, palette = bpp == 8 ? 256 * 4 : 0;
    int fields = bpp == 32 ? 12 : 0;
    unsigned long offset = 14 + 40 + fields + palette;
    fputs("BM", f);
    put_le(f, offset + (unsigned long)stride * H, 4), put_le(f, 0, 4), put_le(f, offset, 4);
    put_le(f, 40, 4), put_le(f, W, 4), put_le(f, top_down ? (unsigned long)-H : H, 4);
    put_le(f, 1, 2), put_le(f, (unsigned long)bpp, 2), put_le(f, bpp == 32 ? 3 : 0, 4);
    put_le(f, (unsigned long)stride * H, 4), put_le(f, 2835, 4), put_le(f, 2835, 4);
    put_le(f, 0, 4), put_le(f, 0, 4);
    if (bpp == 32) /* red, green, blue masks: the bytes as B, G, R, X */
        put_le(f, 0xFF0000, 4), put_le(f, 0xFF00, 4), put_le(f, 0xFF, 4);
    for (int i = 0; i < palette / 4; i++)
        put_le(f, (unsigned long)i * 0x010101, 4);
    for (int r = 0; r < H; r++) {
        int v = top_down ? r : H - 1 - r;
        for (int u = 0; u < W; u++) {
            int g = (int)(value12(u, v) >> 4);
            if (bpp == 8)
                fputc(g, f);
            else /* grey as equal channels: its luma is itself */
                for (int k = 0; k < bpp / 8; k++)
                    fputc(k == 3 ? 0 : g, f);
        }
        for (int p = W * bpp / 8; p < stride; p++)
            fputc(0, f);
    }
    fclose(f);
}

/* A 16-bit PGM of maximum 4095 (big-endian samples, as Netpbm writes them). */
static void write_pgm16(const char *path)
{
    FILE *f = fopen(path, "wb");
    fprintf(f, "P5\n# twelve bits\n%d %d\n4095\n", W, H);
    for (int v = 0; v < H; v++)
        for (int u = 0; u < W; u++)
            fputc((int)(value12(u, v) >> 8), f), fputc((int)(value12(u, v) & 0xFF), f);
    fclose(f);
}

/* A 16-bit grey PNG, the 12-bit values scaled to 16 as the standard asks, sBIT 12. */
static void write_png16(const char *path)
{
    FILE *f = fopen(path, "wb");
    png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, NULL, NULL, NULL);
    png_infop info = png_create_info_struct(png);
    png_init_io(png, f);
    png_set_IHDR(png, info, W, H, 16, PNG_COLOR_TYPE_GRAY, PNG_INTERLACE_NONE,
                 PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
    png_color_8 sig = {0, 0, 0, 12, 0};
    png_set_sBIT(png, info, &sig);
    png_write_info(png, info);
    unsigned char row[2 * W];
    for (int v = 0; v < H; v++) {
        for (int u = 0; u < W; u++) {
            unsigned s = value12(u, v) << 4 | value12(u, v) >> 8;
            row[2 * u] = (unsigned char)(s >> 8), row[2 * u + 1] = (unsigned char)(s & 0xFF);
        }
        png_write_row(png, row);
    }
    png_write_end(png, info);
    png_destroy_write_struct(&png, &info);
    fclose(f);
}

/* A TIFF of the picture: grey of 16 bits holding 0..4095 as a 12-bit camera writes it, grey of
 * 8 bits white-is-zero, RGB of 8 bits, or grey of 8 bits in 16 x 16 tiles. */
enum tiff_kind { TIFF_GREY16, TIFF_WHITE8, TIFF_RGB8, TIFF_TILED8 };

static void write_tiff(const char *path, enum tiff_kind kind)
{
    TIFF *t = TIFFOpen(path, "w");
    int depth = kind == TIFF_GREY16 ? 16 : 8, c = kind == TIFF_RGB8 ? 3 : 1;
    TIFFSetField(t, TIFFTAG_IMAGEWIDTH, W);
    TIFFSetField(t, TIFFTAG_IMAGELENGTH, H);
    TIFFSetField(t, TIFFTAG_BITSPERSAMPLE, depth);
    TIFFSetField(t, TIFFTAG_SAMPLESPERPIXEL, c);
    TIFFSetField(t, TIFFTAG_PLANARCONFIG, PLANARCONFIG_CONTIG);
    TIFFSetField(t, TIFFTAG_PHOTOMETRIC, kind == TIFF_RGB8     ? PHOTOMETRIC_RGB
                                         : kind == TIFF_WHITE8 ? PHOTOMETRIC_MINISWHITE
                                                               : PHOTOMETRIC_MINISBLACK);
    TIFFSetField(t, TIFFTAG_COMPRESSION, kind == TIFF_RGB8 ? COMPRESSION_LZW : COMPRESSION_NONE);
    unsigned char line[3 * 2 * W];
    if (kind == TIFF_TILED8) {
        TIFFSetField(t, TIFFTAG_TILEWIDTH, 16);
        TIFFSetField(t, TIFFTAG_TILELENGTH, 16);
        unsigned char tile[16 * 16];
        for (int y0 = 0; y0 < H; y0 += 16)
            for (int x0 = 0; x0 < W; x0 += 16) {
                for (int j = 0; j < 16; j++)
                    for (int i = 0; i < 16; i++)
                        tile[16 * j + i] = x0 + i < W && y0 + j < H
                                               ? (unsigned char)(value12(x0 + i, y0 + j) >> 4) : 0;
                TIFFWriteTile(t, tile, (uint32_t)x0, (uint32_t)y0, 0, 0);
            }
    } else {
        TIFFSetField(t, TIFFTAG_ROWSPERSTRIP, 5);
        for (int v = 0; v < H; v++) {
            for (int u = 0; u < W; u++) {
                unsigned s = value12(u, v);
                if (depth == 16)
                    memcpy(line + 2 * u, &(unsigned short){(unsigned short)s}, 2);
                else
                    for (int k = 0; k < c; k++)
                        line[c * u + k] = (unsigned char)(kind == TIFF_WHITE8 ? 255 - (s >> 4)
                                                                              : s >> 4);
            }
            TIFFWriteScanline(t, line, (uint32_t)v, 0);
        }
    }
    TIFFClose(t);
}

/* The image at `name` read back: its size, depth, full scale, and every sample `shift` bits
 * below the 12-bit picture (shift < 0: above it). */
static void check_read(const char *name, int depth, int bits, int shift)
{
    char path[256];
    path_of(path, sizeof path, name);
    struct felds_image im;
    struct felds_error err = {0};
    int st = felds_image_read(path, &im, &err);
    if (st != FELDS_OK)
        printf("# %s: %s\n", name, err.message);
    assert_int_equal(st, FELDS_OK);
    assert_int_equal(im.width, W);
    assert_int_equal(im.height, H);
    assert_int_equal(im.depth, depth);
    assert_int_equal(im.bits, bits);
    int wrong = 0;
    for (int v = 0; v < H; v++)
        for (int u = 0; u < W; u++) {
            unsigned s = value12(u, v);
            unsigned want = shift >= 0 ? s >> shift : (s << -shift | s >> (12 + shift));
            wrong += im.pixels[v * W + u] != want;
        }
    assert_int_equal(wrong, 0);
    felds_image_free(&im);
}

static void test_each_format_reads_back(void **state)
{
    (void)state;
    char path[256];
    path_of(path, sizeof path, "grey8.bmp"), write_bmp(path, 8, 0);
    path_of(path, sizeof path, "bgr24.bmp"), write_bmp(path, 24, 1);
    path_of(path, sizeof path, "bgrx32.bmp"), write_bmp(path, 32, 0);
    path_of(path, sizeof path, "grey12.pgm"), write_pgm16(path);
    path_of(path, sizeof path, "grey16.png"), write_png16(path);
    path_of(path, sizeof path, "grey16.tif"), write_tiff(path, TIFF_GREY16);
    path_of(path, sizeof path, "white8.tif"), write_tiff(path, TIFF_WHITE8);
    path_of(path, sizeof path, "rgb8.tif"), write_tiff(path, TIFF_RGB8);
    path_of(path, sizeof path, "tiled8.tif"), write_tiff(path, TIFF_TILED8);
    check_read("grey8.bmp", 8, 8, 4);
    check_read("bgr24.bmp", 8, 8, 4);
    check_read("bgrx32.bmp", 8, 8, 4);
    check_read("grey12.pgm", 16, 12, 0);
    check_read("grey16.png", 16, 16, -4);
    check_read("grey16.tif", 16, 0, 0);
    check_read("rgb8.tif", 8, 8, 4);
    check_read("tiled8.tif", 8, 8, 4);
    /* white-is-zero: written as 255 - s, read as s again */
    check_read("white8.tif", 8, 8, 4);
    /* as 8 bits: the 16-bit TIFF by the bits it uses (12), the PNG by its 16 */
    const char *names[] = {"grey16.tif", "grey16.png", "grey12.pgm"};
    for (int i = 0; i < 3; i++) {
        path_of(path, sizeof path, names[i]);
        unsigned char *px;
        int w, h, wrong = 0;
        assert_int_equal(felds_image_read8(path, &px, &w, &h, NULL), FELDS_OK);
        for (int k = 0; k < W * H; k++) {
            unsigned s = value12(k % W, k / W), want = (s + 8) >> 4;
            wrong += abs((int)px[k] - (int)(want > 255 ? 255 : want)) > (i == 1);
        }
        free(px);
        assert_int_equal(wrong, 0);
    }
}

/* A folder of 16-bit TIFFs from a 12-bit camera, dark at first and then lit: every frame on
 * the same scale (the lit frames' 12 bits), not each on its own. */
static void test_folder_of_twelve_bit_tiffs(void **state)
{
    (void)state;
    char dir[256], path[300];
    path_of(dir, sizeof dir, "tiffs");
    mkdir(dir, 0755);
    for (int k = 0; k < 12; k++) {
        snprintf(path, sizeof path, "%s/f%03d.tif", dir, k);
        TIFF *t = TIFFOpen(path, "w");
        TIFFSetField(t, TIFFTAG_IMAGEWIDTH, W);
        TIFFSetField(t, TIFFTAG_IMAGELENGTH, H);
        TIFFSetField(t, TIFFTAG_BITSPERSAMPLE, 16);
        TIFFSetField(t, TIFFTAG_SAMPLESPERPIXEL, 1);
        TIFFSetField(t, TIFFTAG_PHOTOMETRIC, PHOTOMETRIC_MINISBLACK);
        unsigned short line[W];
        for (int v = 0; v < H; v++) {
            for (int u = 0; u < W; u++) /* frames 0-3 at a tenth of the light */
                line[u] = (unsigned short)(k < 4 ? value12(u, v) / 10 : value12(u, v));
            TIFFWriteScanline(t, line, (uint32_t)v, 0);
        }
        TIFFClose(t);
    }
    struct felds_frames *fr;
    struct felds_video_info info;
    assert_int_equal(felds_frames_open(dir, 100, 0, &fr, &info, NULL), FELDS_OK);
    assert_int_equal(info.frames, 12);
    const unsigned char *px;
    double t;
    int k = 0, wrong = 0;
    while (felds_frames_next(fr, &px, &t, NULL) == 1) {
        for (int i = 0; i < W * H; i++) {
            unsigned s = value12(i % W, i / W), lit = k < 4 ? s / 10 : s;
            wrong += px[i] != ((lit + 8) >> 4 > 255 ? 255 : (lit + 8) >> 4);
        }
        k++;
    }
    felds_frames_close(fr);
    assert_int_equal(k, 12);
    assert_int_equal(wrong, 0);
}

/* The same frames as the pages of one TIFF (a stack, as some high-speed cameras export a
 * clip): read in their order at the frame rate given, on one scale; without a frame rate,
 * refused; a page of another size, refused with its number. */
static void test_tiff_stack(void **state)
{
    (void)state;
    char path[300];
    path_of(path, sizeof path, "stack.tif");
    for (int bad = 0; bad < 2; bad++) {
        TIFF *t = TIFFOpen(path, "w");
        for (int k = 0; k < 12; k++) {
            int h = bad && k == 7 ? H / 2 : H;
            TIFFSetField(t, TIFFTAG_IMAGEWIDTH, W);
            TIFFSetField(t, TIFFTAG_IMAGELENGTH, h);
            TIFFSetField(t, TIFFTAG_BITSPERSAMPLE, 16);
            TIFFSetField(t, TIFFTAG_SAMPLESPERPIXEL, 1);
            TIFFSetField(t, TIFFTAG_PHOTOMETRIC, PHOTOMETRIC_MINISBLACK);
            TIFFSetField(t, TIFFTAG_SUBFILETYPE, FILETYPE_PAGE);
            TIFFSetField(t, TIFFTAG_PAGENUMBER, k, 12);
            unsigned short line[W];
            for (int v = 0; v < h; v++) {
                for (int u = 0; u < W; u++)
                    line[u] = (unsigned short)(k < 4 ? value12(u, v) / 10 : value12(u, v));
                TIFFWriteScanline(t, line, (uint32_t)v, 0);
            }
            TIFFWriteDirectory(t);
        }
        TIFFClose(t);
        struct felds_frames *fr;
        struct felds_video_info info;
        struct felds_error err;
        assert_int_equal(felds_frames_open(path, 0, 0, &fr, &info, &err), FELDS_ERR_INVALID);
        assert_non_null(strstr(err.message, "give a frame rate"));
        assert_int_equal(felds_frames_open(path, 100, 0.5, &fr, &info, NULL), FELDS_OK);
        assert_int_equal(info.frames, 12);
        const unsigned char *px;
        double t0;
        int k = 0, wrong = 0, got;
        while ((got = felds_frames_next(fr, &px, &t0, &err)) == 1) {
            wrong += fabs(t0 - (0.5 + k / 100.0)) > 1e-12;
            for (int i = 0; i < W * H; i++) {
                unsigned s = value12(i % W, i / W), lit = k < 4 ? s / 10 : s;
                wrong += px[i] != ((lit + 8) >> 4 > 255 ? 255 : (lit + 8) >> 4);
            }
            k++;
        }
        felds_frames_close(fr);
        if (bad) {
            assert_int_equal(got, FELDS_ERR_INVALID);
            assert_non_null(strstr(err.message, "page 7"));
        } else {
            assert_int_equal(got, 0);
            assert_int_equal(k, 12);
        }
        assert_int_equal(wrong, 0);
    }
    remove(path);
}

/* Each format cut short, or its header's numbers wrong: refused with the file's name. */
static void test_damaged_files_refused(void **state)
{
    (void)state;
    const char *names[] = {"grey8.bmp", "bgr24.bmp", "grey12.pgm", "grey16.png", "grey16.tif",
                           "rgb8.tif"};
    char path[256], cut[300];
    for (int i = 0; i < 6; i++) {
        path_of(path, sizeof path, names[i]);
        snprintf(cut, sizeof cut, "%s.cut", path);
        FILE *in = fopen(path, "rb"), *out = fopen(cut, "wb");
        assert_non_null(in);
        char buf[400];
        size_t n = fread(buf, 1, sizeof buf, in);
        fwrite(buf, 1, n, out);
        fclose(in), fclose(out);
        struct felds_image im;
        struct felds_error err = {0};
        int st = felds_image_read(cut, &im, &err);
        printf("# %s cut at %zu bytes: %s\n", names[i], n, err.message);
        assert_int_not_equal(st, FELDS_OK);
        assert_null(im.pixels);
        assert_true(strstr(err.message, ".cut") || strstr(err.source, ".cut"));
    }
    path_of(path, sizeof path, "huge.bmp"); /* a header of 2^30 pixels across */
    FILE *f = fopen(path, "wb");
    fputs("BM", f);
    put_le(f, 54, 4), put_le(f, 0, 4), put_le(f, 54, 4), put_le(f, 40, 4);
    put_le(f, 1u << 30, 4), put_le(f, 1, 4), put_le(f, 1, 2), put_le(f, 24, 2);
    for (int i = 0; i < 6; i++)
        put_le(f, 0, 4);
    fclose(f);
    struct felds_image im;
    assert_int_equal(felds_image_read(path, &im, NULL), FELDS_ERR_SYNTAX);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_each_format_reads_back),
        cmocka_unit_test(test_folder_of_twelve_bit_tiffs),
        cmocka_unit_test(test_tiff_stack),
        cmocka_unit_test(test_damaged_files_refused),
    };
    return cmocka_run_group_tests(tests, felds_test_make_dir, felds_test_remove_dir);
}
