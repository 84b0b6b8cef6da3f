/* felds — x–y figures with PLplot. */
#define _POSIX_C_SOURCE 200809L
#include "felds/plot.h"
#include "felds/output.h"

#include <math.h>
#include <plplot.h>
#include <string.h>
#include <sys/stat.h>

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

static void data_range(const struct felds_plot *p, double *x0, double *x1, double *y0, double *y1)
{
    *x0 = *y0 = INFINITY;
    *x1 = *y1 = -INFINITY;
    for (int s = 0; s < p->nseries; s++)
        for (int i = 0; i < p->series[s].n; i++) {
            double x = p->series[s].x[i], y = p->series[s].y[i];
            if (!isfinite(x) || !isfinite(y))
                continue;
            *x0 = fmin(*x0, x), *x1 = fmax(*x1, x);
            *y0 = fmin(*y0, y), *y1 = fmax(*y1, y);
        }
    double pad = 0.05 * (*y1 - *y0);
    if (!(pad > 0))
        pad = fabs(*y0) > 0 ? 0.1 * fabs(*y0) : 1.0;
    *y0 -= pad, *y1 += pad;
    if (!(*x1 > *x0))
        *x0 -= 1.0, *x1 += 1.0;
}

static void draw_legend(const struct felds_plot *p)
{
    enum { MAXS = 16 };
    int n = p->nseries < MAXS ? p->nseries : MAXS;
    PLINT opt[MAXS], tcol[MAXS], lcol[MAXS], lsty[MAXS];
    PLFLT lwid[MAXS];
    const char *text[MAXS];
    int labelled = 0;
    for (int s = 0; s < n; s++) {
        opt[s] = PL_LEGEND_LINE;
        tcol[s] = 15;
        lcol[s] = 1 + s % NPALETTE;
        lsty[s] = p->series[s].dashed ? 2 : 1;
        lwid[s] = 2.0;
        text[s] = p->series[s].label ? p->series[s].label : "";
        labelled |= p->series[s].label != NULL;
    }
    if (!labelled)
        return;
    PLFLT w, h;
    pllegend(&w, &h, PL_LEGEND_BACKGROUND | PL_LEGEND_BOUNDING_BOX,
             PL_POSITION_TOP | PL_POSITION_RIGHT | PL_POSITION_INSIDE, 0.02, 0.02, 0.1, 0, 15, 1, 0,
             0, n, opt, 1.0, 0.8, 2.0, 1.0, tcol, text, NULL, NULL, NULL, NULL, lcol, lsty, lwid,
             NULL, NULL, NULL, NULL);
}

static void draw(const struct felds_plot *p)
{
    double x0, x1, y0, y1;
    data_range(p, &x0, &x1, &y0, &y1);
    plscol0(0, 255, 255, 255);
    plscol0(15, 0, 0, 0);
    for (int i = 0; i < NPALETTE; i++)
        plscol0(1 + i, palette[i][0], palette[i][1], palette[i][2]);
    plsetopt("geometry", "1000x700");
    plinit();
    pladv(0);
    plvsta();
    plwind(x0, x1, y0, y1);
    plcol0(15);
    plwidth(1.0);
    plbox("bcnstg", 0, 0, "bcnstvg", 0, 0);
    pllab(p->xlabel ? p->xlabel : "", p->ylabel ? p->ylabel : "", p->title ? p->title : "");
    for (int m = 0; m < p->nmarkers; m++) {
        PLFLT mx[2] = {p->markers[m], p->markers[m]}, my[2] = {y0, y1};
        pllsty(3);
        plline(2, mx, my);
    }
    plwidth(2.0);
    for (int s = 0; s < p->nseries; s++) {
        plcol0(1 + s % NPALETTE);
        pllsty(p->series[s].dashed ? 2 : 1);
        plline(p->series[s].n, (PLFLT *)p->series[s].x, (PLFLT *)p->series[s].y);
    }
    pllsty(1);
    plwidth(1.0);
    draw_legend(p);
}

int felds_plot_write(const struct felds_plot *plot, const char *path, struct felds_error *err)
{
    const char *dev = device_for(path);
    if (!dev) {
        felds_error_set(err, FELDS_ERR_INVALID, "figures are .png, .svg or .pdf");
        felds_error_locate(err, path, 0, NULL);
        return FELDS_ERR_INVALID;
    }
    int points = 0;
    for (int s = 0; s < plot->nseries; s++)
        points += plot->series[s].n;
    if (plot->nseries < 1 || points < 2)
        return felds_error_set(err, FELDS_ERR_INVALID, "a figure needs at least two points");

    struct felds_outfile of;
    int st = felds_outfile_open(&of, path, err);
    if (st != FELDS_OK)
        return st;
    fclose(of.fp); /* PLplot opens the temporary file by name */
    of.fp = NULL;

    PLINT stream;
    plmkstrm(&stream);
    if (stream < 0) {
        felds_outfile_abort(&of);
        return felds_error_set(err, FELDS_ERR_PLOT, "PLplot has no free stream");
    }
    plsdev(dev);
    plsfnam(of.temp);
    draw(plot);
    plend1();

    struct stat sb;
    if (stat(of.temp, &sb) != 0 || sb.st_size == 0) {
        felds_outfile_abort(&of);
        felds_error_set(err, FELDS_ERR_PLOT,
                        "PLplot wrote nothing (is plplot-driver-cairo "
                        "installed?)");
        felds_error_locate(err, path, 0, NULL);
        return FELDS_ERR_PLOT;
    }
    return felds_outfile_commit(&of, err);
}
