/* felds — the figures module: x–y figures and maps drawn by PLplot (loaded on demand by
 * plot.c, felds/module.h). */
#define _POSIX_C_SOURCE 200809L
#include "felds/plot.h"
#include "felds/output.h"

#include <math.h>
#include <plplot.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

static const char *device_for(const char *path)
{
    const char *dot = strrchr(path, '.');
    if (!dot)
        return NULL;
    if (strcmp(dot, ".png") == 0)
        return "pngcairo";
    if (strcmp(dot, ".svg") == 0)
        return "svgcairo";
    if (strcmp(dot, ".pdf") == 0)
        return "pdfcairo";
    return NULL;
}

/* A colour-blind-safe palette (Okabe & Ito) for the series. */
static const int palette[][3] = {{0, 114, 178},   {213, 94, 0},  {0, 158, 115},
                                 {204, 121, 167}, {230, 159, 0}, {86, 180, 233}};
#define NPALETTE (int)(sizeof palette / sizeof palette[0])

/* The value drawn for y: log10 on a log axis (NaN for y <= 0, which is then skipped). */
static double shown(const struct felds_plot *p, double y)
{
    return p->logy ? (y > 0 ? log10(y) : NAN) : y;
}

/* lo..hi made a range PLplot can draw: 0..1 when nothing finite was seen, and at least a
 * millionth of its magnitude wide (PLplot ends the process on a narrower one: a constant
 * record, a magnet without current). */
static void drawable_range(double *lo, double *hi)
{
    if (!isfinite(*lo) || !isfinite(*hi) || *hi < *lo) {
        *lo = 0.0, *hi = 1.0;
        return;
    }
    double need = fmax(1e-6 * fmax(fabs(*lo), fabs(*hi)), 1e-300);
    if (*hi - *lo < need) {
        double mid = 0.5 * (*lo + *hi);
        *lo = mid - need, *hi = mid + need;
    }
}

static void data_range(const struct felds_plot *p, double *x0, double *x1, double *y0, double *y1)
{
    *x0 = *y0 = INFINITY;
    *x1 = *y1 = -INFINITY;
    for (int s = 0; s < p->nseries; s++)
        for (int i = 0; i < p->series[s].n; i++) {
            double x = p->series[s].x[i], y = shown(p, p->series[s].y[i]);
            if (!isfinite(x) || !isfinite(y))
                continue;
            *x0 = fmin(*x0, x), *x1 = fmax(*x1, x);
            *y0 = fmin(*y0, y), *y1 = fmax(*y1, y);
        }
    for (int i = 0; i < p->nsegments; i++)
        for (int k = 0; k < 2; k++) {
            *x0 = fmin(*x0, p->segments[i].x[k]), *x1 = fmax(*x1, p->segments[i].x[k]);
            double y = shown(p, p->segments[i].z[k]);
            if (isfinite(y))
                *y0 = fmin(*y0, y), *y1 = fmax(*y1, y);
        }
    if (p->equal_axes) {
        double pad = 0.02 * fmax(*x1 - *x0, *y1 - *y0);
        *x0 -= pad, *x1 += pad, *y0 -= pad, *y1 += pad;
        drawable_range(x0, x1);
        drawable_range(y0, y1);
        return;
    }
    double pad = 0.05 * (*y1 - *y0);
    if (!(pad > 0))
        pad = fabs(*y0) > 0 ? 0.1 * fabs(*y0) : 1.0;
    *y0 -= pad, *y1 += pad;
    if (!(*x1 > *x0))
        *x0 -= 1.0, *x1 += 1.0;
    drawable_range(x0, x1);
    drawable_range(y0, y1);
}

static void draw_legend(const struct felds_plot *p)
{
    enum { MAXS = 16 };
    int n = 0, labelled = 0;
    PLINT opt[MAXS], tcol[MAXS], lcol[MAXS], lsty[MAXS];
    PLFLT lwid[MAXS];
    const char *text[MAXS];
    for (int s = 0; s <= p->nseries && n < MAXS; s++) {
        int segments = s == p->nseries;
        if (segments && !(p->nsegments > 0 && p->segments_label))
            break;
        const char *label = segments ? p->segments_label : p->series[s].label;
        opt[n] = PL_LEGEND_LINE;
        tcol[n] = 15;
        lcol[n] = 1 + s % NPALETTE;
        lsty[n] = !segments && p->series[s].dashed ? 2 : 1;
        lwid[n] = 2.0;
        text[n] = label ? label : "";
        labelled |= label != NULL;
        n++;
    }
    if (!labelled)
        return;
    PLFLT w, h;
    pllegend(&w, &h, PL_LEGEND_BACKGROUND | PL_LEGEND_BOUNDING_BOX,
             PL_POSITION_TOP | PL_POSITION_RIGHT | PL_POSITION_INSIDE, 0.02, 0.02, 0.1, 0, 15, 1, 0,
             0, n, opt, 1.0, 0.8, 2.0, 1.0, tcol, text, NULL, NULL, NULL, NULL, lcol, lsty, lwid,
             NULL, NULL, NULL, NULL);
}

/* Draws one series as runs of finite points (a log axis leaves gaps at y <= 0). */
static void draw_series(const struct felds_plot *p, const struct felds_plot_series *s)
{
    enum { CHUNK = 512 };
    PLFLT x[CHUNK], y[CHUNK];
    int n = 0;
    for (int i = 0; i < s->n; i++) {
        double yi = shown(p, s->y[i]);
        int good = isfinite(yi) && isfinite(s->x[i]);
        if (good)
            x[n] = s->x[i], y[n] = yi, n++;
        if (!good || n == CHUNK) {
            if (n > 1)
                plline(n, x, y);
            /* a full chunk goes on from its last point; a gap starts afresh */
            n = good ? 1 : 0;
            if (good)
                x[0] = x[CHUNK - 1], y[0] = y[CHUNK - 1];
        }
    }
    if (n > 1)
        plline(n, x, y);
}

static void set_palette(void)
{
    plscol0(0, 255, 255, 255);
    plscol0(14, 160, 160, 160);
    plscol0(15, 0, 0, 0);
    for (int i = 0; i < NPALETTE; i++)
        plscol0(1 + i, palette[i][0], palette[i][1], palette[i][2]);
}

static void draw(const struct felds_plot *p)
{
    double x0, x1, y0, y1;
    data_range(p, &x0, &x1, &y0, &y1);
    set_palette();
    plsetopt("geometry", "1000x700");
    plinit();
    pladv(0);
    if (p->equal_axes)
        plvasp((y1 - y0) / (x1 - x0));
    else
        plvsta();
    plwind(x0, x1, y0, y1);
    plcol0(14);
    plbox("g", 0, 0, p->logy ? "gl" : "g", 0, 0);
    plcol0(15);
    plbox("bcnst", 0, 0, p->logy ? "bcnstvl" : "bcnstv", 0, 0);
    pllab(p->xlabel ? p->xlabel : "", p->ylabel ? p->ylabel : "", p->title ? p->title : "");
    pllsty(3);
    for (int m = 0; m < p->nmarkers; m++) {
        PLFLT mx[2] = {p->markers[m], p->markers[m]}, my[2] = {y0, y1};
        plline(2, mx, my);
    }
    for (int m = 0; m < p->nhlines; m++) {
        PLFLT mx[2] = {x0, x1}, my[2] = {shown(p, p->hlines[m]), shown(p, p->hlines[m])};
        if (isfinite(my[0]))
            plline(2, mx, my);
    }
    plwidth(2.0);
    for (int s = 0; s < p->nseries; s++) {
        plcol0(1 + s % NPALETTE);
        pllsty(p->series[s].dashed ? 2 : 1);
        draw_series(p, &p->series[s]);
    }
    pllsty(1);
    plcol0(1 + p->nseries % NPALETTE);
    for (int i = 0; i < p->nsegments; i++) {
        PLFLT sx[2] = {p->segments[i].x[0], p->segments[i].x[1]};
        PLFLT sy[2] = {shown(p, p->segments[i].z[0]), shown(p, p->segments[i].z[1])};
        if (isfinite(sy[0]) && isfinite(sy[1]))
            plline(2, sx, sy);
    }
    plwidth(1.0);
    draw_legend(p);
}

/* Opens a PLplot stream on a temporary file beside path. */
/* The figure being drawn, whose temporary file goes if PLplot ends the process (plexit: a
 * range felds did not foresee) instead of returning. One at a time: PLplot's streams are
 * global state. */
static char drawing[FELDS_PATH_MAX + 32];

static int remove_drawing(const char *message)
{
    (void)message;
    if (drawing[0])
        unlink(drawing);
    return 0;
}

static int begin(const char *path, struct felds_outfile *of, struct felds_error *err)
{
    const char *dev = device_for(path);
    if (!dev) {
        felds_error_set(err, FELDS_ERR_INVALID, "figures are .png, .svg or .pdf");
        felds_error_locate(err, path, 0, NULL);
        return FELDS_ERR_INVALID;
    }
    int st = felds_outfile_open(of, path, err);
    if (st != FELDS_OK)
        return st;
    fclose(of->fp); /* PLplot opens the temporary file by name */
    of->fp = NULL;
    PLINT stream;
    plmkstrm(&stream);
    if (stream < 0) {
        felds_outfile_abort(of);
        return felds_error_set(err, FELDS_ERR_PLOT, "PLplot has no free stream");
    }
    plsdev(dev);
    plsfnam(of->temp);
    snprintf(drawing, sizeof drawing, "%s", of->temp);
    plsexit(remove_drawing);
    return FELDS_OK;
}

/* Closes the stream and puts the file in place. */
/* 1 when the file ends as a whole PNG (its IEND chunk), SVG (</svg>) or PDF (%%EOF) does:
 * PLplot reports no write errors, so a full disk would otherwise leave half a figure. */
static int ends_whole(const char *path, const char *device)
{
    static const unsigned char png_end[] = {0, 0, 0, 0, 'I', 'E', 'N', 'D', 0xae, 0x42, 0x60,
                                            0x82};
    unsigned char tail[32] = {0};
    FILE *f = fopen(path, "rb");
    if (!f)
        return 0;
    long n = fseek(f, -(long)sizeof tail, SEEK_END) == 0 ? (long)sizeof tail : 0;
    if (n == 0)
        rewind(f);
    size_t got = fread(tail, 1, sizeof tail, f);
    fclose(f);
    if (strcmp(device, "pngcairo") == 0)
        return got >= sizeof png_end &&
               memcmp(tail + got - sizeof png_end, png_end, sizeof png_end) == 0;
    const char *mark = strcmp(device, "svgcairo") == 0 ? "</svg>" : "%%EOF";
    size_t m = strlen(mark);
    for (size_t i = 0; i + m <= got; i++)
        if (memcmp(tail + i, mark, m) == 0)
            return 1;
    return 0;
}

static int finish(const char *path, struct felds_outfile *of, struct felds_error *err)
{
    plend1();
    drawing[0] = '\0';
    struct stat sb;
    if (stat(of->temp, &sb) == 0 && sb.st_size > 0 && !ends_whole(of->temp, device_for(path))) {
        felds_outfile_abort(of);
        felds_error_set(err, FELDS_ERR_IO, "the figure was not written whole (is the disk full?)");
        felds_error_locate(err, path, 0, NULL);
        return FELDS_ERR_IO;
    }
    if (stat(of->temp, &sb) != 0 || sb.st_size == 0) {
        felds_outfile_abort(of);
        felds_error_set(err, FELDS_ERR_PLOT,
                        "PLplot wrote nothing (is plplot-driver-cairo "
                        "installed?)");
        felds_error_locate(err, path, 0, NULL);
        return FELDS_ERR_PLOT;
    }
    return felds_outfile_commit(of, err);
}

static void draw_arrows(const struct felds_plot_map *m, double scale)
{
    double dx = (m->x1 - m->x0) / (m->nx - 1), dz = (m->z1 - m->z0) / (m->nz - 1);
    int step = m->arrow_step > 0 ? m->arrow_step : 1;
    plcol0(15);
    for (int iz = 0; iz < m->nz; iz += step)
        for (int ix = 0; ix < m->nx; ix += step) {
            size_t k = (size_t)iz * m->nx + ix;
            double x = m->x0 + ix * dx, z = m->z0 + iz * dz;
            double u = scale * m->ux[k], w = scale * m->uz[k];
            if (!isfinite(u) || !isfinite(w) || (u == 0 && w == 0))
                continue;
            PLFLT lx[2] = {x, x + u}, lz[2] = {z, z + w};
            plline(2, lx, lz);
            /* a head of two strokes at 25 degrees, a quarter of the shaft long */
            double c = cos(0.436), s = sin(0.436);
            for (int side = -1; side <= 1; side += 2) {
                PLFLT hx[2] = {x + u, x + u - 0.25 * (c * u - side * s * w)};
                PLFLT hz[2] = {z + w, z + w - 0.25 * (side * s * u + c * w)};
                plline(2, hx, hz);
            }
        }
}

FELDS_BEGIN_DECLS
int felds_plot_module_map_write(const struct felds_plot_map *m, const char *path,
                                struct felds_error *err);
int felds_plot_module_write(const struct felds_plot *plot, const char *path,
                            struct felds_error *err);
FELDS_END_DECLS

int felds_plot_module_map_write(const struct felds_plot_map *m, const char *path,
                                struct felds_error *err)
{
    if (m->nx < 2 || m->nz < 2 || !m->values)
        return felds_error_set(err, FELDS_ERR_INVALID, "a map needs a 2 x 2 grid of values");
    size_t n = (size_t)m->nx * m->nz;
    PLFLT **img;
    plAlloc2dGrid(&img, m->nx, m->nz);
    double lo = INFINITY, hi = -INFINITY;
    for (int ix = 0; ix < m->nx; ix++)
        for (int iz = 0; iz < m->nz; iz++) {
            double v = m->values[(size_t)iz * m->nx + ix];
            v = m->log_colour ? (v > 0 ? log10(v) : NAN) : v;
            img[ix][iz] = v;
            if (isfinite(v))
                lo = fmin(lo, v), hi = fmax(hi, v);
        }
    drawable_range(&lo, &hi);
    for (int ix = 0; ix < m->nx; ix++)
        for (int iz = 0; iz < m->nz; iz++)
            if (!isfinite(img[ix][iz]))
                img[ix][iz] = lo;
    struct felds_outfile of;
    int st = begin(path, &of, err);
    if (st != FELDS_OK) {
        plFree2dGrid(img, m->nx, m->nz);
        return st;
    }
    set_palette();
    plsetopt("geometry", "1000x800");
    plinit();
    pladv(0);
    plvpor(0.1, 0.82, 0.1, 0.9);
    plwind(m->x0, m->x1, m->z0, m->z1);
    plspal1("cmap1_blue_yellow.pal", 1);
    plimage((const PLFLT *const *)img, m->nx, m->nz, m->x0, m->x1, m->z0, m->z1, lo, hi, m->x0,
            m->x1, m->z0, m->z1);
    if (m->lines) {
        double llo = INFINITY, lhi = -INFINITY;
        for (size_t k = 0; k < n; k++)
            if (isfinite(m->lines[k]))
                llo = fmin(llo, m->lines[k]), lhi = fmax(lhi, m->lines[k]);
        plcol0(15);
        for (int l = 1; l <= m->nlevels && lhi > llo; l++) {
            struct felds_segment *seg;
            int count;
            double level = llo + (lhi - llo) * l / (m->nlevels + 1);
            if (felds_contour(m->lines, m->nx, m->nz, m->x0, m->x1, m->z0, m->z1, level, &seg,
                              &count, NULL) != FELDS_OK)
                continue;
            for (int i = 0; i < count; i++) {
                PLFLT sx[2] = {seg[i].x[0], seg[i].x[1]}, sz[2] = {seg[i].z[0], seg[i].z[1]};
                plline(2, sx, sz);
            }
            felds_contour_free(seg);
        }
    }
    if (m->ux && m->uz) {
        double amax = 0;
        for (size_t k = 0; k < n; k++)
            if (isfinite(m->ux[k]) && isfinite(m->uz[k]))
                amax = fmax(amax, hypot(m->ux[k], m->uz[k]));
        int step = m->arrow_step > 0 ? m->arrow_step : 1;
        double cell = step * fmin((m->x1 - m->x0) / (m->nx - 1), (m->z1 - m->z0) / (m->nz - 1));
        if (amax > 0)
            draw_arrows(m, 0.9 * cell / amax);
    }
    plcol0(15);
    plbox("bcnst", 0, 0, "bcnstv", 0, 0);
    pllab(m->xlabel ? m->xlabel : "", m->zlabel ? m->zlabel : "", m->title ? m->title : "");
    /* the colour bar */
    PLFLT w, h;
    PLINT label_opts[1] = {PL_COLORBAR_LABEL_RIGHT};
    const char *labels[1] = {m->colour_label ? m->colour_label : ""};
    const char *axis_opts[1] = {m->log_colour ? "bcvtml" : "bcvtm"};
    PLFLT ticks[1] = {0};
    PLINT subticks[1] = {0}, nvalues[1] = {2};
    PLFLT range[2] = {lo, hi};
    const PLFLT *values[1] = {range};
    plcolorbar(&w, &h, PL_COLORBAR_IMAGE, PL_POSITION_RIGHT, 0.02, 0.0, 0.04, 0.8, 0, 15, 1, 0, 0,
               0, 0, 1, label_opts, labels, 1, axis_opts, ticks, subticks, nvalues,
               (const PLFLT *const *)values);
    plFree2dGrid(img, m->nx, m->nz);
    return finish(path, &of, err);
}

int felds_plot_module_write(const struct felds_plot *plot, const char *path,
                            struct felds_error *err)
{
    int points = 0;
    for (int s = 0; s < plot->nseries; s++)
        points += plot->series[s].n;
    if (!device_for(path)) {
        felds_error_set(err, FELDS_ERR_INVALID, "figures are .png, .svg or .pdf");
        felds_error_locate(err, path, 0, NULL);
        return FELDS_ERR_INVALID;
    }
    if (plot->nseries < 1 || points < 2)
        return felds_error_set(err, FELDS_ERR_INVALID, "a figure needs at least two points");
    struct felds_outfile of;
    int st = begin(path, &of, err);
    if (st != FELDS_OK)
        return st;
    draw(plot);
    return finish(path, &of, err);
}
