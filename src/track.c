/* felds — the probe in a frame: gradient Hough votes, sub-pixel edges along rays, a robust
 * circle fit; and a tracker (docs/tracking.md). */
#include "felds/track.h"
#include "felds/constants.h"
#include "internal.h"

#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>
#include <threads.h>

void felds_detect_options_default(struct felds_detect_options *opt)
{
    memset(opt, 0, sizeof *opt);
    opt->min_score = 0.6;
}

/* |(x, y)| where neither can overflow: hypot's care costs more than the rest of a fit */
static inline double length(double x, double y)
{
    return sqrt(x * x + y * y);
}

/* The region searched, and the image it lies in. */
struct region {
    const unsigned char *px;
    int width, height;   /* the image */
    int x0, y0, w, h;    /* the region */
    double r_min, r_max; /* px */
    int cell;            /* px of an accumulator cell */
    long min_votes;      /* a centre's 3 x 3 cells' votes, at least */
};

static int region_of(const struct felds_detect_options *opt, int width, int height,
                     struct region *g, struct felds_error *err)
{
    if (width < 8 || height < 8)
        return felds_error_set(err, FELDS_ERR_INVALID, "a frame of %d x %d pixels is too small",
                               width, height);
    int x0 = opt->roi[0], y0 = opt->roi[1], x1 = opt->roi[2], y1 = opt->roi[3];
    if (x0 == 0 && y0 == 0 && x1 == 0 && y1 == 0)
        x1 = width, y1 = height;
    x0 = x0 < 0 ? 0 : x0, y0 = y0 < 0 ? 0 : y0;
    x1 = x1 > width ? width : x1, y1 = y1 > height ? height : y1;
    double r_min = opt->r_min > 0 ? opt->r_min : 8;
    double r_max = opt->r_max > 0 ? opt->r_max : 0.25 * (width < height ? width : height);
    if (!(r_min >= 2) || !(r_max > r_min) || !(r_max <= 0.5 * (width > height ? width : height)))
        return felds_error_set(err, FELDS_ERR_INVALID,
                               "the radii must satisfy 2 <= min < max <= half the frame, not "
                               "%g to %g px", r_min, r_max);
    if (!(opt->min_score > 0 && opt->min_score <= 1) || !(opt->edge >= 0))
        return felds_error_set(err, FELDS_ERR_INVALID,
                               "the score must lie in (0, 1] and the edge contrast be >= 0");
    int cell = opt->cell ? opt->cell : 2;
    long votes = opt->min_votes ? opt->min_votes : 8;
    if (cell < 1 || cell > 8 || votes < 1)
        return felds_error_set(err, FELDS_ERR_INVALID,
                               "the accumulator's cells must be 1 to 8 px and the votes >= 1");
    *g = (struct region){NULL, width, height, x0, y0, x1 - x0, y1 - y0, r_min, r_max, cell, votes};
    return FELDS_OK;
}

/* Sobel over the region: gx, gy as 8 times the gradient in grey levels per pixel (0 on the
 * frame's border). */
static void gradient(const struct region *g, short *gx, short *gy)
{
    for (int y = 0; y < g->h; y++) {
        int iy = g->y0 + y;
        short *ox = gx + (size_t)y * g->w, *oy = gy + (size_t)y * g->w;
        memset(ox, 0, sizeof *ox * g->w), memset(oy, 0, sizeof *oy * g->w);
        if (iy == 0 || iy + 1 >= g->height)
            continue;
        const unsigned char *up = g->px + (size_t)(iy - 1) * g->width;
        const unsigned char *mid = up + g->width, *down = mid + g->width;
        int xa = g->x0 == 0 ? 1 : 0, xb = g->x0 + g->w >= g->width ? g->w - 1 : g->w;
        for (int x = xa; x < xb; x++) {
            int ix = g->x0 + x;
            int a = up[ix - 1], b = up[ix], c = up[ix + 1];
            int d = mid[ix - 1], f = mid[ix + 1];
            int p = down[ix - 1], q = down[ix], r = down[ix + 1];
            int sx = (c + 2 * f + r) - (a + 2 * d + p), sy = (p + 2 * q + r) - (a + 2 * b + c);
            ox[x] = (short)sx, oy[x] = (short)sy;
        }
    }
}

/* The bar an edge must pass (grey levels per px): a third of the region's 99th percentile of
 * the gradient, at least three times its median (the texture and the noise), from every
 * third pixel's cheap magnitude (|gx| + |gy|) / 8 into four histograms (so that pixels of
 * the same magnitude do not wait on each other's counts). */
#define HIST_BINS 512
static double edge_bar(const short *gx, const short *gy, size_t size)
{
    long four[4][HIST_BINS];
    memset(four, 0, sizeof four);
    for (size_t i = 0; i < size; i += 3) {
        int m = (abs(gx[i]) + abs(gy[i])) >> 3;
        four[i & 3][m < HIST_BINS ? m : HIST_BINS - 1]++;
    }
    long hist[HIST_BINS], n = 0, seen = 0, median = -1, p99 = -1;
    for (int b = 0; b < HIST_BINS; b++)
        n += hist[b] = four[0][b] + four[1][b] + four[2][b] + four[3][b];
    for (int b = 0; b < HIST_BINS && p99 < 0; b++) {
        seen += hist[b];
        if (median < 0 && 2 * seen >= n)
            median = b;
        if (100 * seen >= 99 * n)
            p99 = b;
    }
    return fmax(fmax(p99 / 3.0, 3.0 * median), 2.0);
}


/* An edge pixel of the region, with its gradient's direction. */
struct edgel {
    float x, y, dx, dy; /* region pixels; unit vector */
};

static inline int magnitude2(const short *gx, const short *gy, size_t i)
{
    return gx[i] * gx[i] + gy[i] * gy[i];
}

/* The edge pixels: their gradient passes the bar and is the largest of their neighbours
 * across the edge (so that an edge votes once, not with every pixel its blur spreads
 * over). Returns how many, at most cap, or -1 out of memory. */
static long edgels(const struct region *g, const short *gx, const short *gy, double bar,
                   struct edgel *out, long cap)
{
    long n = 0;
    double bar8 = 8 * bar;
    int bar2 = bar8 * bar8 > 2e9 ? 2000000000 : (int)(bar8 * bar8);
    /* a row's magnitudes first, in a loop the compiler vectorises: most pixels are under the
     * bar, and only those over it are looked at again */
    int *row = malloc(sizeof *row * (size_t)g->w);
    if (!row)
        return -1;
    for (int y = 1; y + 1 < g->h && n < cap; y++) {
        const short *rx = gx + (size_t)y * g->w, *ry = gy + (size_t)y * g->w;
        for (int x = 0; x < g->w; x++)
            row[x] = rx[x] * rx[x] + ry[x] * ry[x];
        for (int x = 1; x + 1 < g->w; x++) {
            if (row[x] < bar2)
                continue;
            size_t i = (size_t)y * g->w + x;
            int m2 = row[x];
            int ax = abs(gx[i]), ay = abs(gy[i]);
            long step; /* to the neighbour across the edge, the gradient in 45 degree steps */
            if (2 * ax < ay)
                step = g->w;
            else if (2 * ay < ax)
                step = 1;
            else
                step = (gx[i] < 0) == (gy[i] < 0) ? g->w + 1 : g->w - 1;
            if (m2 < magnitude2(gx, gy, i + step) || m2 <= magnitude2(gx, gy, i - step))
                continue;
            if (n == cap)
                break;
            float inv = 1.0f / sqrtf((float)m2);
            out[n++] = (struct edgel){(float)x, (float)y, gx[i] * inv, gy[i] * inv};
        }
    }
    free(row);
    return n;
}

/* How many steps of d from c stay within [0, size): c + j d for j < the returned count. */
static int steps_inside(double c, double d, int size, int steps)
{
    double j = d > 0 ? (size - 0.01 - c) / d : d < 0 ? (c - 0.01) / -d : INFINITY; /* (a margin for the fixed point's drift) */
    if (c < 0 || c >= size)
        return 0;
    return j + 1 < steps ? (int)j + 1 : steps;
}

/* Each edge pixel votes for centres along its gradient, both ways (the probe may be lighter
 * or darker than what is behind it), at every radius looked for: in 16.16 fixed point,
 * within the accumulator worked out before the walk. */
static void vote(const struct region *g, const struct edgel *e, long n, unsigned *acc, int aw,
                 int ah)
{
    int cell = g->cell, steps = (int)((g->r_max - g->r_min) / cell) + 1; /* a cell a step */
    for (long k = 0; k < n; k++) {
        double dx = e[k].dx, dy = e[k].dy;
        for (int s = -1; s <= 1; s += 2) { /* cell j holds centres in [j - 1/2, j + 1/2) */
            double cx = (e[k].x + 0.5 * cell + s * g->r_min * dx) / cell;
            double cy = (e[k].y + 0.5 * cell + s * g->r_min * dy) / cell;
            int m = steps_inside(cx, s * dx, aw, steps);
            m = steps_inside(cy, s * dy, ah, m);
            int32_t fx = (int32_t)(cx * 65536), fy = (int32_t)(cy * 65536);
            int32_t sx = (int32_t)(s * dx * 65536), sy = (int32_t)(s * dy * 65536);
            for (int j = 0; j < m; j++, fx += sx, fy += sy)
                acc[(size_t)(fy >> 16) * aw + (size_t)(fx >> 16)]++;
        }
    }
}

/* The accumulator's 3 x 3 sums (box_sums) into box, by rows then columns (a candidate scans
 * them once each, up to CANDIDATES times): 0 on the border and where the cell itself has no
 * vote, which is never a centre. */
static void box_sums(const unsigned *acc, int aw, int ah, unsigned *rows, unsigned *box)
{
    for (int y = 0; y < ah; y++) {
        const unsigned *a = acc + (size_t)y * aw;
        unsigned *r = rows + (size_t)y * aw;
        r[0] = r[aw - 1] = 0;
        for (int x = 1; x + 1 < aw; x++)
            r[x] = a[x - 1] + a[x] + a[x + 1];
    }
    memset(box, 0, sizeof *box * (size_t)aw * ah);
    for (int y = 1; y + 1 < ah; y++) {
        const unsigned *up = rows + (size_t)(y - 1) * aw, *mid = up + aw, *down = mid + aw;
        const unsigned *a = acc + (size_t)y * aw;
        unsigned *b = box + (size_t)y * aw;
        for (int x = 1; x + 1 < aw; x++)
            b[x] = a[x] ? up[x] + mid[x] + down[x] : 0;
    }
}

/* The strongest 3 x 3 sum (box_sums) away from the centres already tried: its votes, or 0
 * when none has min_votes. */
static long best_centre(const struct region *g, const unsigned *box, int aw, int ah,
                        const double (*tried)[2], int ntried, double *u, double *v)
{
    long best = 0;
    int bx = -1, by = -1;
    double keep_off = g->r_min * g->r_min;
    for (int y = 1; y + 1 < ah; y++)
        for (int x = 1; x + 1 < aw; x++) {
            long sum = box[(size_t)y * aw + x];
            if (sum <= best)
                continue;
            int near = 0;
            for (int k = 0; k < ntried && !near; k++) {
                double du = g->x0 + g->cell * x - tried[k][0];
                double dv = g->y0 + g->cell * y - tried[k][1];
                near = du * du + dv * dv < keep_off;
            }
            if (!near)
                best = sum, bx = x, by = y;
        }
    if (bx < 0 || best < g->min_votes)
        return 0;
    *u = g->x0 + g->cell * bx, *v = g->y0 + g->cell * by;
    return best;
}

/* The radius about (u, v) that most edge pixels pointing at it agree on. */
static double best_radius(const struct region *g, const struct edgel *e, long n, double u,
                          double v)
{
    int nb = (int)(g->r_max + 2);
    double *hist = calloc((size_t)nb + 2, sizeof *hist);
    if (!hist)
        return NAN;
    for (long k = 0; k < n; k++) {
        double du = g->x0 + e[k].x - u, dv = g->y0 + e[k].y - v, d = length(du, dv);
        if (d < g->r_min || d > g->r_max || fabs(du * e[k].dx + dv * e[k].dy) < 0.92 * d)
            continue; /* not on a circle about (u, v) */
        int b = (int)d;
        double f = d - b;
        hist[b] += 1 - f, hist[b + 1] += f;
    }
    int best = -1;
    double top = 0;
    for (int b = 1; b + 1 < nb; b++) {
        double s = hist[b - 1] + hist[b] + hist[b + 1];
        if (s > top)
            top = s, best = b;
    }
    free(hist);
    return best < 0 ? NAN : best;
}

/* The image between pixel centres (bilinear); NaN outside the frame. */
static double sample(const struct region *g, double u, double v)
{
    if (!(u >= 0 && v >= 0 && u <= g->width - 1 && v <= g->height - 1))
        return NAN;
    int x = (int)u, y = (int)v;
    x = x >= g->width - 1 ? g->width - 2 : x, y = y >= g->height - 1 ? g->height - 2 : y;
    double fx = u - x, fy = v - y;
    const unsigned char *p = g->px + (size_t)y * g->width + x;
    return (1 - fy) * ((1 - fx) * p[0] + fx * p[1]) + fy * ((1 - fx) * p[g->width] + fx * p[g->width + 1]);
}

#define RAY_STEP 0.5 /* px between a ray's samples */
/* The widest edge taken (px, full width at half the derivative's peak): a step blurred by a
 * Gaussian of sigma 8.5 px (2.355 sigma: optics, focus, compression, the ray's own
 * smoothing), or moved 20 px during the exposure, along the motion. */
#define WIDEST_EDGE 20.0

/* Where |d| falls to half its peak at best, walking by step (-1 or +1) from it: the distance
 * (px, interpolated), or NaN when it stays above half within the samples [lo, hi). */
static double half_width(const double *d, int best, int step, int lo, int hi)
{
    double half = 0.5 * fabs(d[best]);
    for (int i = best + step; i >= lo && i < hi; i += step)
        if (fabs(d[i]) < half) {
            double a = fabs(d[i - step]), b = fabs(d[i]);
            return (fabs((double)(i - best)) - (a - half) / (a - b)) * RAY_STEP;
        }
    return NAN;
}

/* The edge's place (samples from best), given where its derivative d (valid in [lo, hi))
 * falls to half the peak on either side (left, right: px). On a sharp edge (2 px wide or
 * less), the parabola through the three samples about the peak, which the neighbourhood (a
 * shaded probe's slope inside) does not reach. On a blurred one, whose peak is flat and
 * noisy (and under motion a plateau as long as the streak), the derivative's centroid over
 * a window that is moved until it is centred on its own centroid (a mean shift, from the
 * half-maximum points' middle): half the edge's width either side, or less where the
 * derivative loses its sign or falls below a tenth of the peak on either side, so that the
 * window stays symmetric and a shaded side's slope does not pull it. */
#define BLURRED_EDGE 2.0
static double place(const double *d, int best, double left, double right, int lo, int hi)
{
    if (left + right <= BLURRED_EDGE) {
        double y0 = fabs(d[best - 1]), y1 = fabs(d[best]), y2 = fabs(d[best + 1]);
        double den = y0 - 2 * y1 + y2;
        return den < 0 ? 0.5 * (y0 - y2) / den : 0;
    }
    double tenth = 0.1 * d[best];
    int a = best, b = best; /* where it keeps its sign and a tenth of its peak */
    while (a - 1 >= lo && d[a - 1] / tenth > 1)
        a--;
    while (b + 1 < hi && d[b + 1] / tenth > 1)
        b++;
    double pos = best + 0.5 * (right - left) / RAY_STEP;
    double widest = 0.5 * (left + right) / RAY_STEP;
    for (int it = 0; it < 6; it++) {
        double side = (pos - a < b - pos ? pos - a : b - pos) + 0.5;
        double half = widest < side ? widest : side, sum = 0, moment = 0;
        int i0 = (int)ceil(pos - half - 0.5), i1 = (int)floor(pos + half + 0.5);
        for (int i = i0 < a ? a : i0; i <= (i1 > b ? b : i1); i++) {
            double w = half + 0.5 - fabs(i - pos); /* 1 inside, a share at the ends */
            w = w > 1 ? 1 : w;
            sum += w * d[i], moment += w * d[i] * i;
        }
        if (!(sum / tenth > 0))
            break;
        double next = moment / sum;
        if (fabs(next - pos) < 1e-3) {
            pos = next;
            break;
        }
        pos = next;
    }
    return pos - best;
}

/* A ray's samples: the image every RAY_STEP from r0 (bilinear), smoothed by [1 2 1]/4, and
 * its derivative, filled as far as they are needed. */
enum { MAX_SAMPLES = 320 };
struct ray {
    const struct region *g;
    double u, v, c, s, r0;
    double prof[MAX_SAMPLES], smooth[MAX_SAMPLES], d[MAX_SAMPLES];
};

/* The derivative at samples [i0, i1) (from the image's samples [i0 - 2, i1 + 2)). */
static void ray_fill(struct ray *ry, int i0, int i1)
{
    for (int i = i0 - 2; i < i1 + 2; i++) {
        double rho = ry->r0 + i * RAY_STEP;
        ry->prof[i] = sample(ry->g, ry->u + rho * ry->c, ry->v + rho * ry->s);
    }
    for (int i = i0 - 1; i < i1 + 1; i++)
        ry->smooth[i] = 0.25 * (ry->prof[i - 1] + 2 * ry->prof[i] + ry->prof[i + 1]);
    for (int i = i0; i < i1; i++)
        ry->d[i] = (ry->smooth[i + 1] - ry->smooth[i - 1]) / (2 * RAY_STEP);
}

/* Along the ray from (u, v) at angle a, the edge nearest radius r within +-reach: where the
 * smoothed profile's derivative peaks, if it passes the bar, placed by its width. Returns the
 * radius there, or NaN (with *strength -1 when the ray leaves the frame); *glow when the
 * wall outside it does not level off; *width_out the derivative's width at half its peak.
 * The samples beyond the reach, as far again as half the widest edge, are taken only for an
 * edge wider than the reach's margin shows. */
static double ray_edge(const struct region *g, double u, double v, double a, double r,
                       double reach, double bar, double *strength, int *glow, double *width_out)
{
    struct ray ry; /* on the stack: a thread-local costs a look-up on every access */
    int k = (int)ceil(reach / RAY_STEP), extra = (int)ceil(0.5 * WIDEST_EDGE / RAY_STEP) + 1;
    if (2 * (k + extra) + 5 > MAX_SAMPLES)
        k = (MAX_SAMPLES - 5) / 2 - extra;
    int n = 2 * (k + extra) + 5, lo = extra + 2, hi = n - extra - 2;
    ry.g = g, ry.u = u, ry.v = v, ry.c = cos(a), ry.s = sin(a);
    ry.r0 = r - (k + extra + 2) * RAY_STEP;
    const double *d = ry.d;
    ray_fill(&ry, lo - 2, hi + 2);
    for (int i = lo - 1; i <= hi; i++)
        if (isnan(d[i])) {
            *strength = -1; /* the ray leaves the frame */
            return NAN;
        }
    int best = -1;
    double top = 0;
    for (int i = lo; i < hi; i++)
        if (fabs(d[i]) > top)
            top = fabs(d[i]), best = i;
    if (best < lo + 1 || best > hi - 2 || top < bar)
        return NAN; /* none, or at the window's end: not this edge */
    /* an edge, however blurred: its derivative's peak at most WIDEST_EDGE wide (where the
     * frame ends a side is not measured and counts as wide) */
    double left = half_width(d, best, -1, lo - 2, hi + 2);
    double right = half_width(d, best, 1, lo - 2, hi + 2);
    int wide = isnan(left) || isnan(right);
    if (wide) { /* measured on the samples beyond */
        ray_fill(&ry, 2, lo - 2), ray_fill(&ry, hi + 2, n - 2);
        left = half_width(d, best, -1, 2, n - 2), right = half_width(d, best, 1, 2, n - 2);
    }
    if (!(left + right <= WIDEST_EDGE))
        return NAN;
    double width = left + right;
    double rho = r + (best - k - extra - 2 +
                      place(d, best, left, right, wide ? 2 : lo - 2, wide ? n - 2 : hi + 2)) *
                         RAY_STEP;
    double c = ry.c, s = ry.s, eu = u + rho * c, ev = v + rho * s;
    /* outside a blurred step the wall is level again within the edge's width, where a
     * glow's light goes on falling: from one width out to two it changes by less than a
     * fifth of the edge's own change (its derivative's peak times its width). A textured
     * wall fails that here and there, a glow all round: the circle decides (refine). */
    *glow = 0;
    if (width > BLURRED_EDGE) {
        double near = sample(g, eu + width * c, ev + width * s);
        double far = sample(g, eu + 2 * width * c, ev + 2 * width * s);
        *glow = !(fabs(far - near) <= 0.2 * top * width);
    }
    /* a circle's edge crosses its ray square on: the change along the edge must be small
     * beside the change across it (a line that the ray meets aslant is not the probe) */
    double along = 0.5 * (sample(g, eu - s, ev + c) - sample(g, eu + s, ev - c));
    if (!(fabs(along) <= 0.45 * top))
        return NAN;
    *strength = top, *width_out = width;
    return rho;
}

/* A circle through points (x, y) by Kasa's algebraic fit: x^2 + y^2 + D x + E y + F = 0. */
static int kasa(const double *x, const double *y, const double *w, const unsigned char *use,
                int n, double c[3])
{
    double s[3][3] = {{0}}, b[3] = {0};
    int m = 0;
    for (int i = 0; i < n; i++) {
        if (!use[i])
            continue;
        double row[3] = {x[i], y[i], 1}, z = -(x[i] * x[i] + y[i] * y[i]);
        for (int p = 0; p < 3; p++) {
            b[p] += w[i] * row[p] * z;
            for (int q = 0; q < 3; q++)
                s[p][q] += w[i] * row[p] * row[q];
        }
        m++;
    }
    if (m < 5)
        return -1;
    /* Cramer's rule on the 3 x 3 normal equations */
    double det = s[0][0] * (s[1][1] * s[2][2] - s[1][2] * s[2][1]) -
                 s[0][1] * (s[1][0] * s[2][2] - s[1][2] * s[2][0]) +
                 s[0][2] * (s[1][0] * s[2][1] - s[1][1] * s[2][0]);
    if (!(fabs(det) > 0))
        return -1;
    double sol[3];
    for (int k = 0; k < 3; k++) {
        double t[3][3];
        memcpy(t, s, sizeof t);
        for (int p = 0; p < 3; p++)
            t[p][k] = b[p];
        sol[k] = (t[0][0] * (t[1][1] * t[2][2] - t[1][2] * t[2][1]) -
                  t[0][1] * (t[1][0] * t[2][2] - t[1][2] * t[2][0]) +
                  t[0][2] * (t[1][0] * t[2][1] - t[1][1] * t[2][0])) /
                 det;
    }
    c[0] = -sol[0] / 2, c[1] = -sol[1] / 2;
    double r2 = c[0] * c[0] + c[1] * c[1] - sol[2];
    if (!(r2 > 0))
        return -1;
    c[2] = sqrt(r2);
    return 0;
}

/* The Cholesky factor of the n x n symmetric positive definite a, in its lower triangle;
 * -1 when a is not positive definite. */
static int cholesky(int n, double *a)
{
    for (int j = 0; j < n; j++) {
        double d = a[j * n + j];
        for (int k = 0; k < j; k++)
            d -= a[j * n + k] * a[j * n + k];
        if (!(d > 0))
            return -1;
        a[j * n + j] = sqrt(d);
        for (int i = j + 1; i < n; i++) {
            double s = a[i * n + j];
            for (int k = 0; k < j; k++)
                s -= a[i * n + k] * a[j * n + k];
            a[i * n + j] = s / a[j * n + j];
        }
    }
    return 0;
}

/* x from l l^T x = b, l the factor cholesky left. */
static void cholesky_apply(int n, const double *l, const double *b, double *x)
{
    for (int i = 0; i < n; i++) {
        double s = b[i];
        for (int k = 0; k < i; k++)
            s -= l[i * n + k] * x[k];
        x[i] = s / l[i * n + i];
    }
    for (int i = n - 1; i >= 0; i--) {
        double s = x[i];
        for (int k = i + 1; k < n; k++)
            s -= l[k * n + i] * x[k];
        x[i] = s / l[i * n + i];
    }
}

static int cholesky_solve(int n, double *a, const double *b, double *x)
{
    if (cholesky(n, a) != 0)
        return -1;
    cholesky_apply(n, a, b, x);
    return 0;
}

/* Gauss-Newton on the geometric distances |p - c| - R of the points in use. */
static void geometric(const double *x, const double *y, const double *w,
                      const unsigned char *use, int n, double c[3])
{
    for (int it = 0; it < 8; it++) {
        double a[3][3] = {{0}}, g[3] = {0};
        for (int i = 0; i < n; i++) {
            if (!use[i])
                continue;
            double dx = x[i] - c[0], dy = y[i] - c[1], d = length(dx, dy);
            if (!(d > 0))
                continue;
            double j[3] = {-dx / d, -dy / d, -1}, e = d - c[2];
            for (int p = 0; p < 3; p++) {
                g[p] += w[i] * j[p] * e;
                for (int q = 0; q < 3; q++)
                    a[p][q] += w[i] * j[p] * j[q];
            }
        }
        double minus_g[3] = {-g[0], -g[1], -g[2]}, step[3];
        if (cholesky_solve(3, &a[0][0], minus_g, step) != 0)
            return;
        c[0] += step[0], c[1] += step[1], c[2] += step[2];
        if (fabs(step[0]) + fabs(step[1]) + fabs(step[2]) < 1e-9)
            return;
    }
}

static int compare_doubles(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

/* The k-th smallest of x[0, n) (x reordered): Hoare's selection, linear on average where a
 * sort is n log n (the fit's median residual, three times a candidate). */
static double kth_smallest(double *x, int n, int k)
{
    int lo = 0, hi = n - 1;
    while (lo < hi) {
        double pivot = x[lo + (hi - lo) / 2];
        int i = lo, j = hi;
        while (i <= j) {
            while (x[i] < pivot)
                i++;
            while (x[j] > pivot)
                j--;
            if (i <= j) {
                double t = x[i];
                x[i++] = x[j], x[j--] = t;
            }
        }
        if (k <= j)
            hi = j;
        else if (k >= i)
            lo = i;
        else
            break;
    }
    return x[k];
}

#define MAX_RAYS 1440

/* The circle c through the points in use, fitted geometrically three times over with the
 * points further from it than 3 robust sigmas (and 0.25 px) dropped, then once more: the
 * last cut in *cut. -1 when fewer than 8 points remain. */
static int fit_robust(const double *x, const double *y, const double *w, unsigned char *use,
                      int n, double c[3], double *cut)
{
    double e[MAX_RAYS], sorted[MAX_RAYS];
    for (int round = 0; round < 3; round++) {
        geometric(x, y, w, use, n, c);
        int m = 0;
        for (int i = 0; i < n; i++)
            if (use[i])
                e[i] = fabs(length(x[i] - c[0], y[i] - c[1]) - c[2]), sorted[m++] = e[i];
        if (m < 8)
            return -1;
        *cut = fmax(3 * 1.4826 * kth_smallest(sorted, m, m / 2), 0.25);
        for (int i = 0; i < n; i++)
            use[i] = use[i] && e[i] <= *cut;
    }
    geometric(x, y, w, use, n, c);
    return 0;
}

/* The centre's standard error in each coordinate from the points' spread about the circle
 * c: var(u) = rms^2 / sum cos^2 of their directions (N / 2 all round; an arc's fewer
 * directions across it give more). */
static double centre_sigma(const double *x, const double *y, const unsigned char *use, int n,
                           const double c[3], double rms)
{
    double cc = 0, ss = 0;
    for (int i = 0; i < n; i++)
        if (use[i]) {
            double du = x[i] - c[0], dv = y[i] - c[1], d2 = du * du + dv * dv;
            if (d2 > 0)
                cc += du * du / d2, ss += dv * dv / d2;
        }
    return rms / sqrt(fmax(fmin(cc, ss), 1));
}

/* The circle refined from a first guess c: edge points on rays about it, fitted, outliers
 * (the tether, the magnet, a seam behind) dropped by their distance from the fit, twice
 * over from the refined centre. Rays that leave the frame are not counted against the score
 * (a probe cut by the frame's edge is partial), but half the rays must stay within it.
 * Returns 0 with out filled, -1 when too little was found. */
#define ON_CIRCLE 1.0 /* px from the fit within which a ray's edge is on the circle */
static int refine(const struct region *g, double bar, double c[3], struct felds_circle *out)
{
    double x[MAX_RAYS], y[MAX_RAYS], w[MAX_RAYS];
    unsigned char use[MAX_RAYS], glow[MAX_RAYS], found_on[MAX_RAYS];
    int n = 0, kept = 0, outside = 0;
    double cut = 0;
    for (int pass = 0; pass < 2; pass++) {
        if (!(c[2] > 0 && c[2] < 2.0 * (g->width + g->height)))
            return -1; /* a fit gone astray on something that is no circle */
        double rays = 2 * FELDS_PI * c[2] / 1.5;
        n = rays < 32 ? 32 : rays > MAX_RAYS ? MAX_RAYS : (int)rays;
        /* the first pass from the vote's centre, the second from the fit's, known closely */
        double reach = pass == 0 ? fmax(3.0, 0.15 * c[2]) + 2.0 : fmax(2.5, 0.05 * c[2]);
        int found = 0;
        outside = 0;
        for (int i = 0; i < n; i++) {
            double a = 2 * FELDS_PI * (i + 0.5) / n, strength = 0, width;
            int glowing = 0;
            double rho =
                ray_edge(g, c[0], c[1], a, c[2], reach, bar, &strength, &glowing, &width);
            use[i] = found_on[i] = !isnan(rho);
            glow[i] = use[i] && glowing;
            outside += strength < 0;
            if (use[i]) /* weighed by the edge's contrast squared: its error goes as 1 / it */
                x[i] = c[0] + rho * cos(a), y[i] = c[1] + rho * sin(a),
                w[i] = strength * strength, found++;
        }
        if (found < 8 || kasa(x, y, w, use, n, c) != 0 || fit_robust(x, y, w, use, n, c, &cut))
            return -1;
    }
    double sum2 = 0, contrast = 0;
    int glowing = 0, on = 0;
    for (int i = 0; i < n; i++) {
        double r = found_on[i] ? length(x[i] - c[0], y[i] - c[1]) - c[2] : INFINITY;
        /* the score counts every edge on the circle: the fit's cut drops the blurred weak
         * edges that a shaded side pulls a little off it, which are the probe's all the same */
        on += fabs(r) <= fmax(cut, ON_CIRCLE);
        if (use[i])
            sum2 += r * r, contrast += sqrt(w[i]), kept++, glowing += glow[i];
    }
    /* less than half the edge within the frame, or the glow of a light all round */
    if (kept < 8 || 2 * outside > n || 2 * glowing > kept)
        return -1;
    double rms = sqrt(sum2 / kept);
    *out = (struct felds_circle){c[0], c[1], c[2], (double)on / (n - outside), rms,
                                 contrast / kept, kept, outside > 0,
                                 centre_sigma(x, y, use, n, c, rms)};
    return 0;
}

/* ---- a shaded sphere's limb ------------------------------------------------------------- */

/* A diffuse sphere darkens toward its limb: its normal's z is about sqrt(2 t / R) at t px
 * inside it, so its brightness rises from the limb as the root of the depth, and its edge
 * blurred by sigma is a step plus a blurred root. With u = (rho - R) / sigma along a ray:
 * the step Q(u) (the normal tail) and the root sqrt(sigma) H(u) with
 * H(u) = int_0^inf sqrt(s) phi(u + s) ds. H has no closed form in libm; it, Q and phi are
 * tabulated once with their derivatives and read by cubic Hermite interpolation, several
 * times faster than erfc and exp (s = x^2 takes the root's kink out of H's integrand). */
#define LIMB_U0 -40.0
#define LIMB_U1 8.0
#define LIMB_DU 0.05
enum { LIMB_TABLE = 961, LIMB_STEPS = 400 }; /* (U1 - U0) / DU + 1 */
struct limb_point {
    double q, phi, h, dh; /* Q, phi, H and H' at a point */
};
static struct limb_point limb_tab[LIMB_TABLE];
static once_flag limb_once = ONCE_FLAG_INIT;

static inline double normal_pdf(double u)
{
    return 0.3989422804014327 * exp(-0.5 * u * u);
}

static void limb_table(void)
{
    for (int i = 0; i < LIMB_TABLE; i++) {
        double u = LIMB_U0 + i * LIMB_DU, top = sqrt(fmax(0, -u) + 9), dx = top / LIMB_STEPS;
        double h = 0, dh = 0;
        for (int j = 0; j <= LIMB_STEPS; j++) { /* Simpson's rule */
            double x = j * dx, s = u + x * x, f = 2 * x * x * normal_pdf(s);
            double wgt = j == 0 || j == LIMB_STEPS ? 1 : j % 2 ? 4 : 2;
            h += wgt * f, dh -= wgt * f * s;
        }
        limb_tab[i].q = 0.5 * erfc(u * 0.7071067811865476), limb_tab[i].phi = normal_pdf(u);
        limb_tab[i].h = h * dx / 3, limb_tab[i].dh = dh * dx / 3;
    }
}

/* The step, the normal density and the root at u (beyond the table, their asymptotes: 1,
 * 0 and the root below it; 0 above). */
static struct limb_point limb_at(double u)
{
    if (u <= LIMB_U0) {
        double r = sqrt(-u);
        return (struct limb_point){1, 0, r * (1 - 0.125 / (u * u)), -0.5 / r};
    }
    if (u >= LIMB_U1)
        return (struct limb_point){0, 0, 0, 0};
    double f = (u - LIMB_U0) / LIMB_DU;
    int i = (int)f;
    i = i >= LIMB_TABLE - 1 ? LIMB_TABLE - 2 : i;
    double t = f - i, t2 = t * t, t3 = t2 * t;
    double h00 = 2 * t3 - 3 * t2 + 1, h10 = (t3 - 2 * t2 + t) * LIMB_DU, h01 = 1 - h00,
           h11 = (t3 - t2) * LIMB_DU;
    double d00 = (6 * t2 - 6 * t) / LIMB_DU, d10 = 3 * t2 - 4 * t + 1, d11 = 3 * t2 - 2 * t;
    const double u0 = LIMB_U0 + i * LIMB_DU, u1 = u0 + LIMB_DU;
    const struct limb_point *a = &limb_tab[i], *b = &limb_tab[i + 1];
    struct limb_point p;
    p.q = h00 * a->q - h10 * a->phi + h01 * b->q - h11 * b->phi;
    p.phi = h00 * a->phi - h10 * u0 * a->phi + h01 * b->phi - h11 * u1 * b->phi;
    p.h = h00 * a->h + h10 * a->dh + h01 * b->h + h11 * b->dh;
    p.dh = d00 * (a->h - b->h) + d10 * a->dh + d11 * b->dh;
    return p;
}

/* The limb model's parameters: the wall's level and slope, the step, the root, the edge's
 * radius and the blur; a mask of the free ones. */
enum { LIMB_LEVEL, LIMB_SLOPE, LIMB_STEP, LIMB_ROOT, LIMB_R, LIMB_SIGMA, LIMB_PARAMS };
#define LIMB_LINEAR (1u << LIMB_LEVEL | 1u << LIMB_SLOPE | 1u << LIMB_STEP | 1u << LIMB_ROOT)
#define LIMB_ALL ((1u << LIMB_PARAMS) - 1)
#define LIMB_OWN_LINEAR (1u << LIMB_LEVEL | 1u << LIMB_SLOPE | 1u << LIMB_STEP)
enum { LIMB_MAX_SAMPLES = 128 };

/* The model at the samples rho[0, n) (x their offsets from the first place): its residuals
 * from y and their sum of squares; with jac, the Jacobian's rows. */
static double limb_residuals(const double *p, const double *rho, const double *x,
                             const double *y, int n, double *res, double *jac)
{
    double sigma = p[LIMB_SIGMA], rs = sqrt(sigma), sum = 0;
    for (int i = 0; i < n; i++) {
        double u = (rho[i] - p[LIMB_R]) / sigma;
        struct limb_point lp = limb_at(u);
        double q = lp.q, phi = lp.phi, h = lp.h, dh = lp.dh;
        double m = p[LIMB_LEVEL] + p[LIMB_SLOPE] * x[i] + p[LIMB_STEP] * q + p[LIMB_ROOT] * rs * h;
        res[i] = y[i] - m, sum += res[i] * res[i];
        if (!jac)
            continue;
        double *j = jac + (size_t)i * LIMB_PARAMS;
        j[LIMB_LEVEL] = 1, j[LIMB_SLOPE] = x[i], j[LIMB_STEP] = q, j[LIMB_ROOT] = rs * h;
        j[LIMB_R] = p[LIMB_STEP] * phi / sigma - p[LIMB_ROOT] * dh / rs;
        j[LIMB_SIGMA] = p[LIMB_STEP] * u * phi / sigma + p[LIMB_ROOT] * (h - 2 * u * dh) / (2 * rs);
    }
    return sum;
}

/* The damped Gauss-Newton step of the free parameters (lambda on the diagonal's share):
 * step[k] for each free k, 0 for the others. */
static int limb_step(const double *jac, const double *res, int n, unsigned free, double lambda,
                     double *step)
{
    int col[LIMB_PARAMS], m = 0;
    for (int k = 0; k < LIMB_PARAMS; k++)
        if (free & 1u << k)
            col[m++] = k;
    double a[LIMB_PARAMS * LIMB_PARAMS] = {0}, g[LIMB_PARAMS] = {0}, x[LIMB_PARAMS];
    for (int i = 0; i < n; i++) {
        const double *j = jac + (size_t)i * LIMB_PARAMS;
        for (int p = 0; p < m; p++) {
            g[p] += j[col[p]] * res[i];
            for (int q = 0; q <= p; q++)
                a[p * m + q] += j[col[p]] * j[col[q]];
        }
    }
    for (int p = 0; p < m; p++) {
        for (int q = 0; q < p; q++)
            a[q * m + p] = a[p * m + q];
        a[p * m + p] *= 1 + lambda;
    }
    if (cholesky_solve(m, a, g, x) != 0)
        return -1;
    memset(step, 0, sizeof *step * LIMB_PARAMS);
    for (int p = 0; p < m; p++)
        step[col[p]] = x[p];
    return 0;
}

/* The image's samples along the ray from (u, v) at angle a within 3 sigma + 3 px of rho0
 * (sigma from the edge's width at half its derivative's peak): their radii rho, offsets x
 * from rho0 and values y. Their count, or 0 when one is off the frame. */
static int limb_samples(const struct region *g, double u, double v, double a, double rho0,
                        double width, double *rho, double *x, double *y)
{
    double sigma = fmax(width / 2.3548, 0.5), half = 3 * sigma + 3, c = cos(a), s = sin(a);
    double step = sigma < 1 ? RAY_STEP : 1.0; /* a wide edge is sampled well enough by pixels */
    int n = 2 * (int)ceil(half / step) + 1;
    n = n > LIMB_MAX_SAMPLES ? LIMB_MAX_SAMPLES - 1 : n;
    for (int i = 0; i < n; i++) {
        x[i] = (i - n / 2) * step, rho[i] = rho0 + x[i];
        y[i] = sample(g, u + rho[i] * c, v + rho[i] * s);
        if (isnan(y[i]))
            return 0;
    }
    return n;
}

/* The edge along the ray from (u, v) at angle a by the limb's model, fitted to the image's
 * samples about rho0 (the edge's first place; width its derivative's width at half its
 * peak): the free linear parameters at rho0 first, then every free one by up to
 * `iterations` steps of Levenberg-Marquardt; p holds the fixed ones' values and returns the
 * fit. The radius, or NaN where a sample is off the frame or the fit leaves the edge. */
static double limb_edge(const struct region *g, double u, double v, double a, double rho0,
                        double width, unsigned free, int iterations, double p[LIMB_PARAMS])
{
    double rho[LIMB_MAX_SAMPLES], x[LIMB_MAX_SAMPLES], y[LIMB_MAX_SAMPLES],
        res[LIMB_MAX_SAMPLES], jac[LIMB_MAX_SAMPLES * LIMB_PARAMS];
    int n = limb_samples(g, u, v, a, rho0, width, rho, x, y);
    if (n == 0)
        return NAN;
    double step[LIMB_PARAMS], half = x[n - 1];
    p[LIMB_R] = rho0;
    if (free & 1u << LIMB_SIGMA)
        p[LIMB_SIGMA] = fmax(width / 2.3548, 0.5);
    for (int k = 0; k < LIMB_PARAMS; k++)
        if (free & LIMB_LINEAR & 1u << k)
            p[k] = 0;
    limb_residuals(p, rho, x, y, n, res, jac);
    if (limb_step(jac, res, n, free & LIMB_LINEAR, 1e-9, step) != 0)
        return NAN;
    for (int k = 0; k < LIMB_PARAMS; k++)
        p[k] += step[k];
    double lambda = 1e-3, ssr = limb_residuals(p, rho, x, y, n, res, jac);
    for (int it = 0; it < iterations; it++) {
        if (limb_step(jac, res, n, free, lambda, step) != 0)
            return NAN;
        double trial[LIMB_PARAMS];
        for (int k = 0; k < LIMB_PARAMS; k++)
            trial[k] = p[k] + step[k];
        double t = trial[LIMB_SIGMA] > 0.2 ? limb_residuals(trial, rho, x, y, n, res, NULL)
                                           : INFINITY;
        if (t < ssr) {
            memcpy(p, trial, sizeof trial);
            ssr = limb_residuals(p, rho, x, y, n, res, jac);
            lambda = fmax(lambda / 3, 1e-9);
            if (fabs(step[LIMB_R]) < 1e-4)
                break;
        } else {
            lambda *= 4;
        }
    }
    if (!(fabs(p[LIMB_R] - rho0) < fmax(1.0, 0.5 * width) && p[LIMB_SIGMA] < 2 * half &&
          fabs(p[LIMB_STEP]) > 0))
        return NAN;
    return p[LIMB_R];
}

/* How far the root must stand out of its own scatter round the circle for the disc to be
 * taken as shaded: below that the model would add its noise and remove no bias. */
#define LIMB_SIGNIFICANT 4.0
#define LIMB_FLAT 1.5 /* and below this, a sample of the rays shows a flat disc */
#define LIMB_WIDE 2.0 /* px: a blur from which a sample of the rays may not tell */
#define LIMB_ALONE 32 /* about as many rays fitted alone */
#define LIMB_RAY_SPACING 3.0 /* px round the circle between rays */
#define LIMB_CONVERGED 1e-3 /* px: the largest step of an edge when the fit has converged */
#define LIMB_JOINT_STEPS 5 /* at most: the edges move by hundredths of a pixel after that */

/* The limb's fit round the circle: each ray's own parameters (the wall's level and slope,
 * the step, the edge's radius) and the parameters all rays share: the root as a periodic
 * piecewise-linear function of the angle on up to LIMB_NODES nodes (it is about constant
 * on a sphere's lit side and falls to nothing where the light is cut off), and the blur as
 * a mean and a second harmonic (a streak blurs along the motion). */
enum { LIMB_OWN = 4, LIMB_NODES = 12, LIMB_SHARED = LIMB_NODES + 3, LIMB_TOUCH = 5 };
static const int limb_own[LIMB_OWN] = {LIMB_LEVEL, LIMB_SLOPE, LIMB_STEP, LIMB_R};

/* A ray of the limb's fit: its angle, its edge's first place and width, its contrast
 * squared (the circle's weight), the shared parameters' weights at its angle and the five
 * it touches, the model's parameters, and in the joint fit what its own parameters need of
 * the shared ones' step (H^-1 G and H^-1 g). */
struct limb_ray {
    double t, first, width, weight;
    double basis[LIMB_SHARED];
    int touch[LIMB_TOUCH];
    double p[LIMB_PARAMS], kept[LIMB_PARAMS], ssr;
    double hg[LIMB_OWN][LIMB_TOUCH], hr[LIMB_OWN];
    int use;
};

/* The shared parameters' weights at the ray's angle, for `nodes` nodes of the root. */
static void limb_basis(struct limb_ray *r, int nodes)
{
    memset(r->basis, 0, sizeof r->basis);
    double f = r->t / (2 * FELDS_PI) * nodes;
    int k = (int)f % nodes;
    f -= floor(f);
    r->basis[k] = 1 - f, r->basis[(k + 1) % nodes] = f;
    r->basis[nodes] = 1, r->basis[nodes + 1] = cos(2 * r->t), r->basis[nodes + 2] = sin(2 * r->t);
    const int touch[LIMB_TOUCH] = {k, (k + 1) % nodes, nodes, nodes + 1, nodes + 2};
    memcpy(r->touch, touch, sizeof touch);
}

static double limb_combine(const double *coef, const double *basis, int count)
{
    double v = 0;
    for (int k = 0; k < count; k++)
        v += coef[k] * basis[k];
    return v;
}

/* The ray's root and blur from the shared parameters s. */
static void limb_shared_at(struct limb_ray *r, const double *s, int nodes)
{
    r->p[LIMB_ROOT] = limb_combine(s, r->basis, nodes);
    r->p[LIMB_SIGMA] = fmax(limb_combine(s + nodes, r->basis + nodes, 3), 0.3);
}

/* The `count` shared parameters from basis[first...] fitted to the rays' own fits of
 * parameter `which`, weighed by their contrast, twice more without the values further from
 * the fit than 3 robust sigmas (a ray's fit alone goes astray now and then); *spread the
 * standard error of their weighted mean. -1 when they are not determined. */
static int limb_shared_fit(const struct limb_ray *rays, int n, int which, int first, int count,
                           double *coef, double *spread)
{
    double e[MAX_RAYS], sorted[MAX_RAYS], cut = INFINITY;
    for (int round = 0; round < 3; round++) {
        double a[LIMB_SHARED * LIMB_SHARED] = {0}, b[LIMB_SHARED] = {0}, sw = 0, swe = 0;
        int m = 0;
        for (int i = 0; i < n; i++) {
            const struct limb_ray *r = &rays[i];
            if (!r->use || !(round == 0 || fabs(e[i]) <= cut))
                continue;
            const double *row = r->basis + first;
            for (int p = 0; p < count; p++) {
                b[p] += r->weight * row[p] * r->p[which];
                for (int q = 0; q < count; q++)
                    a[count * p + q] += r->weight * row[p] * row[q];
            }
            m++;
        }
        if (m < 2 * count || cholesky_solve(count, a, b, coef) != 0)
            return -1;
        int kept = 0;
        for (int i = 0; i < n; i++) {
            const struct limb_ray *r = &rays[i];
            if (!r->use)
                continue;
            int in = round == 0 || fabs(e[i]) <= cut;
            e[i] = r->p[which] - limb_combine(coef, r->basis + first, count);
            if (in)
                sorted[kept++] = fabs(e[i]), sw += r->weight, swe += r->weight * e[i] * e[i];
        }
        *spread = sqrt(swe / sw / (kept - count));
        cut = 3 * 1.4826 * kth_smallest(sorted, kept, kept / 2);
    }
    return 0;
}

/* The sum of squares of every ray in use at the shared s and the rays' own parameters; with
 * a and b, the shared parameters' normal equations with the rays' own eliminated (the Schur
 * complement, as bundle adjustment does; the rays' own damped by lambda), and each ray's
 * hg and hr for the step back. */
static double limb_joint_pass(const struct region *g, const double c[2], struct limb_ray *rays,
                              int n, int nodes, const double *s, double lambda, double *a,
                              double *b, long *samples)
{
    enum { J = LIMB_OWN + LIMB_TOUCH };
    double rho[LIMB_MAX_SAMPLES], x[LIMB_MAX_SAMPLES], y[LIMB_MAX_SAMPLES],
        res[LIMB_MAX_SAMPLES], jac[LIMB_MAX_SAMPLES * LIMB_PARAMS], total = 0;
    const int ns = nodes + 3;
    if (a)
        memset(a, 0, sizeof *a * ns * ns), memset(b, 0, sizeof *b * ns), *samples = 0;
    for (int k = 0; k < n; k++) {
        struct limb_ray *r = &rays[k];
        if (!r->use)
            continue;
        limb_shared_at(r, s, nodes);
        int m = limb_samples(g, c[0], c[1], r->t, r->first, r->width, rho, x, y);
        r->ssr = limb_residuals(r->p, rho, x, y, m, res, a ? jac : NULL);
        total += r->ssr;
        if (!a)
            continue;
        *samples += m;
        /* the normal equations of the ray's own parameters and the five shared ones it
         * touches (two nodes of the root, the blur's three), upper triangle */
        double mm[J * J] = {0}, v[J] = {0};
        for (int i = 0; i < m; i++) {
            const double *jr = jac + (size_t)i * LIMB_PARAMS;
            double jc[J];
            for (int p = 0; p < LIMB_OWN; p++)
                jc[p] = jr[limb_own[p]];
            for (int q = 0; q < LIMB_TOUCH; q++)
                jc[LIMB_OWN + q] = (q < 2 ? jr[LIMB_ROOT] : jr[LIMB_SIGMA]) * r->basis[r->touch[q]];
            for (int p = 0; p < J; p++) {
                v[p] += jc[p] * res[i];
                for (int q = p; q < J; q++)
                    mm[p * J + q] += jc[p] * jc[q];
            }
        }
        double h[LIMB_OWN * LIMB_OWN];
        for (int p = 0; p < LIMB_OWN; p++)
            for (int q = 0; q < LIMB_OWN; q++)
                h[p * LIMB_OWN + q] = p <= q ? mm[p * J + q] : mm[q * J + p];
        for (int p = 0; p < LIMB_OWN; p++)
            h[p * LIMB_OWN + p] *= 1 + lambda;
        if (cholesky(LIMB_OWN, h) != 0) {
            r->use = 0;
            continue;
        }
        cholesky_apply(LIMB_OWN, h, v, r->hr);
        for (int q = 0; q < LIMB_TOUCH; q++) {
            double col[LIMB_OWN], out[LIMB_OWN];
            for (int p = 0; p < LIMB_OWN; p++)
                col[p] = mm[p * J + LIMB_OWN + q];
            cholesky_apply(LIMB_OWN, h, col, out);
            for (int p = 0; p < LIMB_OWN; p++)
                r->hg[p][q] = out[p];
        }
        for (int p = 0; p < LIMB_TOUCH; p++) {
            int sp = r->touch[p];
            double bp = v[LIMB_OWN + p];
            for (int o = 0; o < LIMB_OWN; o++)
                bp -= mm[o * J + LIMB_OWN + p] * r->hr[o];
            b[sp] += bp;
            for (int q = 0; q < LIMB_TOUCH; q++) {
                int sq = r->touch[q];
                double e = p <= q ? mm[(LIMB_OWN + p) * J + LIMB_OWN + q]
                                  : mm[(LIMB_OWN + q) * J + LIMB_OWN + p];
                for (int o = 0; o < LIMB_OWN; o++)
                    e -= mm[o * J + LIMB_OWN + p] * r->hg[o][q];
                a[sp * ns + sq] += e;
            }
        }
    }
    return total;
}

/* Every ray's own parameters and the shared ones s fitted together, least squares
 * (Levenberg-Marquardt on the shared ones, each ray's own following them): the rays' own
 * fits, alone, leave the blur and the root low under noise (the model is nonlinear in
 * them), and that bias would follow the step's contrast round the circle into the centre.
 * a returns the shared ones' normal equations with the rays' own eliminated, noise2 the
 * residuals' mean square. -1 when the normal equations fail. */
static int limb_joint(const struct region *g, const double c[2], struct limb_ray *rays, int n,
                      int nodes, double *s, double *a, double *noise2)
{
    const int ns = nodes + 3;
    double b[LIMB_SHARED], lambda = 1e-3;
    long samples = 0;
    double ssr = limb_joint_pass(g, c, rays, n, nodes, s, lambda, a, b, &samples);
    for (int it = 0; it < LIMB_JOINT_STEPS; it++) {
        double damped[LIMB_SHARED * LIMB_SHARED], step[LIMB_SHARED], trial[LIMB_SHARED];
        memcpy(damped, a, sizeof *a * ns * ns);
        double trace = 0;
        for (int p = 0; p < ns; p++)
            trace += a[p * ns + p];
        /* a node no ray reaches (the probe cut by the frame's edge) stays where it is */
        for (int p = 0; p < ns; p++)
            damped[p * ns + p] = damped[p * ns + p] * (1 + lambda) + 1e-9 * trace / ns;
        if (cholesky_solve(ns, damped, b, step) != 0)
            return -1;
        double moved = 0;
        for (int p = 0; p < ns; p++)
            trial[p] = s[p] + step[p];
        for (int k = 0; k < n; k++) {
            struct limb_ray *r = &rays[k];
            if (!r->use)
                continue;
            memcpy(r->kept, r->p, sizeof r->p);
            for (int o = 0; o < LIMB_OWN; o++) {
                double d = r->hr[o];
                for (int q = 0; q < LIMB_TOUCH; q++)
                    d -= r->hg[o][q] * step[r->touch[q]];
                r->p[limb_own[o]] += d;
                if (limb_own[o] == LIMB_R)
                    moved = fmax(moved, fabs(d));
            }
            /* a ray whose edge wanders off its first place has lost it (a faint or reversed
             * stretch of the limb): it leaves the fit, which goes on with the others */
            if (!(fabs(r->p[LIMB_R] - r->first) < fmax(1.0, 0.5 * r->width)))
                r->use = 0, ssr -= r->ssr;
        }
        /* the step's normal equations are made with its sum of squares: an accepted step,
         * as most are, costs one pass over the rays */
        double t = limb_joint_pass(g, c, rays, n, nodes, trial, lambda / 3, a, b, &samples);
        if (t < ssr) {
            memcpy(s, trial, sizeof *s * ns), lambda = fmax(lambda / 3, 1e-9);
            double gain = ssr - t;
            ssr = t;
            /* converged when the edges stand still or chi-square gains under a hundredth */
            if (moved < LIMB_CONVERGED || gain < 0.01 * t / samples)
                break;
        } else {
            for (int k = 0; k < n; k++)
                if (rays[k].use)
                    memcpy(rays[k].p, rays[k].kept, sizeof rays[k].p);
            lambda *= 4;
            ssr = limb_joint_pass(g, c, rays, n, nodes, s, lambda, a, b, &samples);
        }
    }
    *noise2 = ssr / (double)samples;
    return 0;
}


/* The centre's variance (the larger coordinate's) from the shared parameters' own error:
 * every edge moves with them (by -hg[R] per unit of each, as the joint fit eliminated it),
 * and the circle's fit, weighed by w over the rays in use, carries that into the centre;
 * a and noise2 as limb_joint returns them. 0 when it cannot be had. */
static double limb_shared_variance(const struct limb_ray *rays, const unsigned char *use,
                                   const double *w, int n, int nodes, const double *a,
                                   double noise2)
{
    const int ns = nodes + 3;
    double jtj[9] = {0}, jd[LIMB_SHARED][3] = {{0}}, l[LIMB_SHARED * LIMB_SHARED];
    for (int i = 0; i < n; i++) {
        if (!use[i])
            continue;
        const struct limb_ray *r = &rays[i];
        double row[3] = {cos(r->t), sin(r->t), 1};
        for (int p = 0; p < 3; p++) {
            for (int q = 0; q < 3; q++)
                jtj[3 * p + q] += w[i] * row[p] * row[q];
            for (int k = 0; k < LIMB_TOUCH; k++)
                jd[r->touch[k]][p] -= w[i] * row[p] * r->hg[3][k];
        }
    }
    memcpy(l, a, sizeof *a * ns * ns);
    if (cholesky(3, jtj) != 0 || cholesky(ns, l) != 0)
        return 0;
    double m[2][LIMB_SHARED], worst = 0; /* the centre's response to each shared parameter */
    for (int q = 0; q < ns; q++) {
        double out[3];
        cholesky_apply(3, jtj, jd[q], out);
        m[0][q] = out[0], m[1][q] = out[1];
    }
    for (int d = 0; d < 2; d++) { /* m a^-1 m^T = |l^-1 m^T|^2 */
        double z[LIMB_SHARED], sum = 0;
        for (int i = 0; i < ns; i++) {
            double t = m[d][i];
            for (int k = 0; k < i; k++)
                t -= l[i * ns + k] * z[k];
            z[i] = t / l[i * ns + i], sum += z[i] * z[i];
        }
        worst = fmax(worst, noise2 * sum);
    }
    return worst;
}

/* Whether the rays' edges (first placed) show a shaded sphere's root: a sample of them
 * fitted alone tells a shaded disc from a flat one and starts the shared parameters (the
 * root's mean at every node, the blur's harmonics); where it cannot tell a widely blurred
 * edge, all of them. 1 with shared filled, 0 for a flat disc. */
static int limb_start(const struct region *g, const double c[3], struct limb_ray *rays, int n,
                      int nodes, double *shared)
{
    int m = 0, stride = n / LIMB_ALONE > 1 ? n / LIMB_ALONE : 1;
    double mean = 0, root_error = INFINITY, blur_error;
    for (int round = 0; round < 2 && !(fabs(mean) > LIMB_SIGNIFICANT * root_error); round++) {
        for (int i = 0; i < n; i++) {
            struct limb_ray *r = &rays[i];
            if (!isnan(r->first) && (i % stride == 0) == (round == 0) &&
                !isnan(limb_edge(g, c[0], c[1], r->t, r->first, r->width, LIMB_ALL, 8, r->p)))
                r->use = 1, m++;
        }
        double blur_mean;
        if (m < 16 || limb_shared_fit(rays, n, LIMB_ROOT, nodes, 1, &mean, &root_error) ||
            limb_shared_fit(rays, n, LIMB_SIGMA, nodes, 1, &blur_mean, &blur_error) ||
            fabs(mean) < LIMB_FLAT * root_error || blur_mean < LIMB_WIDE || stride == 1)
            break;
    }
    if (!(fabs(mean) > LIMB_SIGNIFICANT * root_error) ||
        limb_shared_fit(rays, n, LIMB_SIGMA, nodes, 3, shared + nodes, &blur_error))
        return 0;
    for (int k = 0; k < nodes; k++) /* the joint fit finds how it changes round the circle */
        shared[k] = mean;
    return 1;
}

/* The circle found (out) placed again by the limb's model where the probe is shaded as a
 * sphere is: a blurred limb's root pulls the derivative's peak inward by an amount that
 * follows the shading round the circle, and so moves the centre. Fitted ray by ray, the
 * root, the step and the edge's place are nearly interchangeable under noise; but the root
 * is the sphere's own (about the shading's depth times sqrt(2 / R), changing slowly round
 * the circle) and the blur the optics'. So: a sample of the rays fitted alone, which also
 * tells a shaded disc from a flat one (limb_start); then all the rays and the shared
 * parameters fitted together. A flat disc keeps the circle as it was; so does a lack of
 * memory. The score and contrast stay the first fit's. */
static void limb_refine(const struct region *g, double bar, struct felds_circle *out)
{
    double c[3] = {out->u, out->v, out->radius};
    double count = 2 * FELDS_PI * c[2] / LIMB_RAY_SPACING, reach = fmax(2.5, 0.05 * c[2]);
    int n = count < 32 ? 32 : count > MAX_RAYS ? MAX_RAYS : (int)count;
    int nodes = n / 8 < LIMB_NODES ? n / 8 : LIMB_NODES;
    struct limb_ray *rays = malloc(sizeof *rays * (size_t)n);
    double *x = malloc(sizeof *x * 3 * (size_t)n), *y = x ? x + n : NULL, *w = x ? y + n : NULL;
    unsigned char *use = malloc((size_t)n);
    if (!rays || !x || !use)
        goto done;
    call_once(&limb_once, limb_table);
    for (int i = 0; i < n; i++) {
        struct limb_ray *r = &rays[i];
        double strength = 0;
        int glowing = 0;
        r->t = 2 * FELDS_PI * (i + 0.5) / n;
        limb_basis(r, nodes);
        r->first = ray_edge(g, c[0], c[1], r->t, c[2], reach, bar, &strength, &glowing,
                            &r->width);
        r->weight = w[i] = strength * strength;
        r->use = 0;
    }
    double shared[LIMB_SHARED];
    if (!limb_start(g, c, rays, n, nodes, shared))
        goto done;
    for (int i = 0; i < n; i++) { /* every ray's own linear parameters at its first place */
        struct limb_ray *r = &rays[i];
        limb_shared_at(r, shared, nodes);
        r->use = !isnan(r->first) && !isnan(limb_edge(g, c[0], c[1], r->t, r->first, r->width,
                                                      LIMB_OWN_LINEAR, 0, r->p));
    }
    double a[LIMB_SHARED * LIMB_SHARED], noise2;
    if (limb_joint(g, c, rays, n, nodes, shared, a, &noise2))
        goto done;
    for (int i = 0; i < n; i++) {
        const struct limb_ray *r = &rays[i];
        double rho = r->p[LIMB_R];
        use[i] = r->use && fabs(rho - r->first) < fmax(1.0, 0.5 * r->width);
        if (use[i])
            x[i] = c[0] + rho * cos(r->t), y[i] = c[1] + rho * sin(r->t);
    }
    double cut;
    if (fit_robust(x, y, w, use, n, c, &cut) != 0 || !(length(c[0] - out->u, c[1] - out->v) < 1))
        goto done;
    double sum2 = 0;
    int kept = 0;
    for (int i = 0; i < n; i++)
        if (use[i]) {
            double r = length(x[i] - c[0], y[i] - c[1]) - c[2];
            sum2 += r * r, kept++;
        }
    out->u = c[0], out->v = c[1], out->radius = c[2], out->edges = kept;
    out->rms = sqrt(sum2 / kept), out->sigma = centre_sigma(x, y, use, n, c, out->rms);
    out->sigma = sqrt(out->sigma * out->sigma + limb_shared_variance(rays, use, w, n, nodes, a,
                                                                     noise2));
done:
    free(rays), free(x), free(use);
}

/* How many of the votes' peaks are refined before there is no probe: a wide-angle lens
 * bends the wall's seams into arcs that can out-vote a small probe. */
#define CANDIDATES 8

/* Large regions are searched at half the resolution, for radii of 16 px and more: the votes
 * (the search's cost) fall fourfold, and the refinement works on the full image anyway. */
#define COARSE_MIN_RADIUS 16
#define COARSE_MIN_PIXELS (128 * 128)

/* The votes over a region (the searched one, or it at half the resolution), and the peaks
 * taken from them so far. */
struct votes {
    struct region g; /* where the votes were cast */
    int scale;       /* 1, or 2 at half the resolution */
    double x0, y0;   /* the searched region's corner in the image */
    unsigned char *half;
    unsigned *acc, *box; /* the votes, and their 3 x 3 sums */
    int aw, ah;
    struct edgel *e;
    long ne;
    double bar; /* the edges' bar, per pixel of the image */
    double tried[CANDIDATES][2];
    int k;
};

/* The region at half resolution (2 x 2 means), as an image of its own. */
static unsigned char *halved(const struct region *g, int *hw, int *hh)
{
    *hw = g->w / 2, *hh = g->h / 2;
    unsigned char *h = malloc((size_t)*hw * *hh);
    for (int y = 0; h && y < *hh; y++) {
        const unsigned char *r0 = g->px + (size_t)(g->y0 + 2 * y) * g->width + g->x0;
        const unsigned char *r1 = r0 + g->width;
        for (int x = 0; x < *hw; x++)
            h[(size_t)y * *hw + x] =
                (unsigned char)((r0[2 * x] + r0[2 * x + 1] + r1[2 * x] + r1[2 * x + 1] + 2) / 4);
    }
    return h;
}

static void votes_free(struct votes *v)
{
    free(v->half), free(v->acc), free(v->box), free(v->e);
}

/* Casts the votes over g; FELDS_ERR_NOMEM when out of memory. */
static int votes_cast(const struct region *g, double edge, struct votes *v)
{
    memset(v, 0, sizeof *v);
    v->g = *g, v->scale = 1;
    if (g->r_min >= COARSE_MIN_RADIUS && (long)g->w * g->h >= COARSE_MIN_PIXELS) {
        int hw, hh;
        if (!(v->half = halved(g, &hw, &hh)))
            return FELDS_ERR_NOMEM;
        /* cells of as many half pixels, and the votes of edges half as long */
        v->g = (struct region){v->half, hw, hh, 0, 0, hw, hh, 0.5 * g->r_min, 0.5 * g->r_max,
                               g->cell, (g->min_votes + 1) / 2};
        v->scale = 2, v->x0 = g->x0, v->y0 = g->y0;
    }
    const struct region *r = &v->g;
    size_t n = (size_t)r->w * r->h;
    v->aw = (r->w + r->cell - 1) / r->cell, v->ah = (r->h + r->cell - 1) / r->cell;
    long cap = (long)(n / 4 + 64);
    short *gx = malloc(sizeof *gx * n), *gy = malloc(sizeof *gy * n);
    v->acc = calloc((size_t)v->aw * v->ah, sizeof *v->acc);
    v->box = malloc(sizeof *v->box * (size_t)v->aw * v->ah);
    v->e = malloc(sizeof *v->e * (size_t)cap);
    int st = gx && gy && v->acc && v->box && v->e ? FELDS_OK : FELDS_ERR_NOMEM;
    if (st == FELDS_OK) {
        gradient(r, gx, gy);
        double bar = edge > 0 ? edge : edge_bar(gx, gy, n);
        v->ne = edgels(r, gx, gy, bar, v->e, cap);
        if (v->ne < 0)
            st = FELDS_ERR_NOMEM, v->ne = 0;
        vote(r, v->e, v->ne, v->acc, v->aw, v->ah);
        unsigned *rows = malloc(sizeof *rows * (size_t)v->aw * v->ah);
        if (rows)
            box_sums(v->acc, v->aw, v->ah, rows, v->box);
        else
            st = FELDS_ERR_NOMEM;
        free(rows);
        /* a half pixel's gradient is twice a pixel's */
        v->bar = edge > 0 ? edge : bar / v->scale;
    }
    free(gx), free(gy);
    return st;
}

/* The next strongest peak as a circle (u, v, r in the image's pixels): its votes, or 0 when
 * there is none left. */
static long votes_next(struct votes *v, double c[3])
{
    while (v->k < CANDIDATES) {
        long votes = best_centre(&v->g, v->box, v->aw, v->ah, (const double(*)[2])v->tried,
                                 v->k, &c[0], &c[1]);
        if (!votes)
            return 0;
        v->tried[v->k][0] = c[0], v->tried[v->k][1] = c[1];
        v->k++;
        c[2] = best_radius(&v->g, v->e, v->ne, c[0], c[1]);
        if (isnan(c[2]))
            continue;
        if (v->scale == 2) /* half pixel (X, Y) spans pixels 2X and 2X + 1 */
            c[0] = v->x0 + 2 * c[0] + 0.5, c[1] = v->y0 + 2 * c[1] + 0.5, c[2] *= 2;
        return votes;
    }
    return 0;
}

int felds_detect_circle(const unsigned char *pixels, int width, int height,
                        const struct felds_detect_options *opt, struct felds_circle *out,
                        struct felds_error *err)
{
    struct region g = {NULL, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0};
    int st = region_of(opt, width, height, &g, err);
    if (st != FELDS_OK)
        return st;
    g.px = pixels;
    if (g.w < 3 || g.h < 3)
        return 0;
    struct votes v;
    if (votes_cast(&g, opt->edge, &v) != FELDS_OK) {
        votes_free(&v);
        return felds_error_set(err, FELDS_ERR_NOMEM, "out of memory for a %d x %d frame", g.w,
                               g.h);
    }
    /* the peaks in the votes' order; of those that pass, the one whose edge stands out most
     * (a ring or a faint disc on the wall can out-vote the probe, not out-contrast it), among
     * the peaks with half the first passing one's votes or more */
    int found = 0;
    long votes, first = 0;
    double c[3], quality = 0;
    while ((votes = votes_next(&v, c)) > 0 && !(found && 2 * votes < first)) {
        struct felds_circle got;
        if (refine(&g, v.bar, c, &got) != 0)
            continue;
        if (!(got.score >= opt->min_score && got.radius >= 0.9 * g.r_min &&
              got.radius <= 1.1 * g.r_max && got.u >= -0.5 && got.v >= -0.5 &&
              got.u <= width - 0.5 && got.v <= height - 0.5))
            continue;
        if (!found)
            first = votes;
        if (got.score * got.contrast > quality)
            *out = got, quality = got.score * got.contrast;
        found = 1;
    }
    votes_free(&v);
    if (found)
        limb_refine(&g, v.bar, out);
    return found;
}

int felds_detections_read(const char *path, struct felds_detection **out, long *n,
                          struct felds_error *err)
{
    static const char *const names[6] = {"frame", "t_s?", "u_px", "v_px", "radius_px?",
                                         "score?"};
    int col[6];
    struct felds_numbers m;
    *out = NULL, *n = 0;
    int st = felds_read_named_columns(path, 6, names, col, &m, err);
    if (st != FELDS_OK)
        return st;
    struct felds_detection *d = malloc(sizeof *d * (size_t)m.rows);
    if (!d) {
        free(m.v);
        return felds_error_set(err, FELDS_ERR_NOMEM, "out of memory");
    }
    for (int i = 0; i < m.rows; i++) {
        const double *row = m.v + (size_t)i * m.cols;
        double frame = row[col[0]];
        if (!(frame >= 0 && frame <= 1e15 && frame == floor(frame))) {
            free(m.v), free(d);
            felds_error_set(err, FELDS_ERR_SYNTAX, "a frame is a whole number >= 0 (row %d: %g)",
                            i + 1, frame);
            felds_error_locate(err, path, i + 2, "frame");
            return FELDS_ERR_SYNTAX;
        }
        d[i] = (struct felds_detection){(long)frame, col[1] >= 0 ? row[col[1]] : NAN,
                                        row[col[2]], row[col[3]],
                                        col[4] >= 0 ? row[col[4]] : NAN,
                                        col[5] >= 0 ? row[col[5]] : NAN};
        /* in time order: by the times, or without them by the frames */
        int back = i > 0 && (col[1] >= 0 ? !(d[i].t > d[i - 1].t) : d[i].frame <= d[i - 1].frame);
        if (back) {
            free(m.v), free(d);
            felds_error_set(err, FELDS_ERR_SYNTAX, "the %s must increase (row %d)",
                            col[1] >= 0 ? "times" : "frames", i + 1);
            felds_error_locate(err, path, i + 2, col[1] >= 0 ? "t_s" : "frame");
            return FELDS_ERR_SYNTAX;
        }
    }
    free(m.v);
    *out = d, *n = m.rows;
    return FELDS_OK;
}

int felds_detections_time(struct felds_detection *d, long n, double start, double fps,
                          struct felds_error *err)
{
    for (long i = 0; i < n; i++) {
        if (!isnan(d[i].t))
            continue;
        if (!(fps > 0))
            return felds_error_set(err, FELDS_ERR_INVALID, "detections without t_s need the "
                                   "camera's frame rate");
        d[i].t = start + d[i].frame / fps;
    }
    return FELDS_OK;
}

void felds_tracker_init(struct felds_tracker *tr, const struct felds_detect_options *opt)
{
    memset(tr, 0, sizeof *tr);
    tr->opt = *opt;
}

/* Where the last detections put the probe at t, and how far it may stray from there. */
static void predict(const struct felds_tracker *tr, double t, double *u, double *v,
                    double *margin)
{
    *u = tr->u[0], *v = tr->v[0];
    *margin = 0.3 * tr->r[0] + 4;
    if (tr->have < 2 || !(tr->t[0] > tr->t[1]))
        return;
    double f = (t - tr->t[0]) / (tr->t[0] - tr->t[1]);
    double du = tr->u[0] - tr->u[1], dv = tr->v[0] - tr->v[1];
    *u += f * du, *v += f * dv;
    *margin += 0.5 * fabs(f) * hypot(du, dv);
}

int felds_tracker_frame(struct felds_tracker *tr, const unsigned char *pixels, int width,
                        int height, double t, struct felds_circle *out, struct felds_error *err)
{
    int got = 0;
    double u = 0, v = 0, jump = INFINITY;
    if (tr->have > 0) {
        double margin;
        predict(tr, t, &u, &v, &margin);
        struct felds_detect_options w = tr->opt;
        double reach = 1.15 * tr->r[0] + margin;
        jump = 2 * reach; /* further than the probe can have moved since it was last seen */
        w.r_min = fmax(2, 0.85 * tr->r[0]), w.r_max = fmax(w.r_min + 2, 1.15 * tr->r[0]);
        w.roi[0] = (int)floor(u - reach), w.roi[1] = (int)floor(v - reach);
        w.roi[2] = (int)ceil(u + reach) + 1, w.roi[3] = (int)ceil(v + reach) + 1;
        if (w.roi[2] > w.roi[0] && w.roi[3] > w.roi[1] && w.roi[2] > 0 && w.roi[3] > 0 &&
            w.roi[0] < width && w.roi[1] < height) {
            if (w.r_max > 0.5 * (width > height ? width : height))
                w.r_max = 0.5 * (width > height ? width : height);
            got = felds_detect_circle(pixels, width, height, &w, out, err);
            if (got < 0)
                return got;
            tr->tracked += got;
        }
    }
    if (!got) {
        got = felds_detect_circle(pixels, width, height, &tr->opt, out, err);
        if (got < 0)
            return got;
        tr->searched++;
        /* a circle the probe cannot have reached is something else on the wall */
        if (got && hypot(out->u - u, out->v - v) > jump)
            got = 0;
    }
    if (!got) {
        /* the probe hidden for a few frames keeps its track; then it is lost, and the next
         * frame searches afresh */
        if (tr->have > 0 && ++tr->missed > FELDS_TRACKER_COAST)
            tr->have = 0, tr->missed = 0;
        return 0;
    }
    tr->t[1] = tr->t[0], tr->u[1] = tr->u[0], tr->v[1] = tr->v[0], tr->r[1] = tr->r[0];
    tr->t[0] = t, tr->u[0] = out->u, tr->v[0] = out->v, tr->r[0] = out->radius;
    tr->have = tr->have < 2 ? tr->have + 1 : 2;
    tr->missed = 0;
    return 1;
}

/* ---- the flash ------------------------------------------------------------------------------ */

double felds_frame_mean(const unsigned char *pixels, int width, int height)
{
    size_t n = (size_t)width * height;
    unsigned long long sum = 0;
    for (size_t i = 0; i < n; i++)
        sum += pixels[i];
    return n ? (double)sum / n : NAN;
}

static double median_of(double *x, long n)
{
    qsort(x, (size_t)n, sizeof *x, compare_doubles);
    return n % 2 ? x[n / 2] : 0.5 * (x[n / 2 - 1] + x[n / 2]);
}

int felds_flash_find(const double *level, const double *t, long n, double exposure,
                     struct felds_flash_found *out, struct felds_error *err)
{
    memset(out, 0, sizeof *out);
    if (n < 3)
        return felds_error_set(err, FELDS_ERR_INVALID, "a flash needs a clip of 3 frames or more");
    double *w = malloc(sizeof *w * (size_t)n);
    if (!w)
        return felds_error_set(err, FELDS_ERR_NOMEM, "out of memory");
    /* the frames the flash leaves dark: those below halfway from the darkest to the
     * brightest (most of a clip, or at least those before the flash) */
    double lo = level[0], hi = level[0];
    for (long i = 1; i < n; i++)
        lo = fmin(lo, level[i]), hi = fmax(hi, level[i]);
    long m = 0, pairs = 0;
    for (long i = 0; i < n; i++)
        if (level[i] <= 0.5 * (lo + hi))
            w[m++] = level[i];
    double base = median_of(w, m);
    for (long i = 0; i + 1 < n; i++) /* the frame-to-frame spread of the dark ones: the noise */
        if (level[i] <= 0.5 * (lo + hi) && level[i + 1] <= 0.5 * (lo + hi))
            w[pairs++] = fabs(level[i + 1] - level[i]);
    double spread = pairs > 0 ? 1.4826 * median_of(w, pairs) / sqrt(2.0) : 0;
    double bar = base + fmax(6 * spread, 1.0);
    long k0 = 0;
    while (k0 < n && !(level[k0] > bar))
        k0++;
    if (k0 == n) {
        free(w);
        return FELDS_OK;
    }
    long k1 = k0;
    while (k1 < n && level[k1] > bar)
        k1++;
    m = 0; /* the lift of the frames lit whole: those within the run */
    for (long i = k0 + 1; i + 1 < k1; i++)
        w[m++] = level[i] - base;
    double lift = m > 0 ? median_of(w, m) : fmax(level[k0], level[k1 - 1]) - base;
    free(w);
    double share = fmin(1, fmax(0, (level[k0] - base) / lift));
    *out = (struct felds_flash_found){1, k0, k1 - k0, t[k0], t[k0], NAN, lift};
    if (!(exposure > 0))
        return FELDS_OK;
    double start = t[k0] - 0.5 * exposure; /* the first lit frame's exposure opens */
    /* the share's uncertainty: the noise, and the clipping of the brightest pixels, which
     * lifts a frame lit whole by a little less than its share says (0.3 % of the exposure
     * on felds' renders) */
    double sigma_share = hypot(spread / lift, 0.005);
    if (1 - share > 2 * sigma_share || k0 == 0) { /* lit in part: the flash began within */
        out->onset = start + (1 - share) * exposure;
        out->sigma = exposure * sigma_share;
    } else { /* lit whole, as far as the share tells: from the last exposure's end on */
        double dark = t[k0 - 1] + 0.5 * exposure, late = start + 2 * sigma_share * exposure;
        out->onset = 0.5 * (dark + late);
        out->sigma = fmax(late - dark, 0) / sqrt(12.0);
    }
    return FELDS_OK;
}

void felds_frame_rows(const unsigned char *pixels, int width, int height, double *rows)
{
    for (int y = 0; y < height; y++) {
        unsigned long sum = 0;
        for (int x = 0; x < width; x++)
            sum += pixels[(size_t)y * width + x];
        rows[y] = width ? (double)sum / width : NAN;
    }
}

/* A row lit in part: its share of the lift between these, away from both ends by more than
 * the noise can take it. */
#define ROW_PART_LO 0.1
#define ROW_PART_HI 0.9
#define ROW_PART_MIN 3 /* rows lit in part that the exposure must span to be read by them */

int felds_flash_rows(const double *frame_rows, long frames, int rows, double readout,
                     double exposure, double period, struct felds_flash_found *fl,
                     struct felds_error *err)
{
    if (rows < 2 || !(readout > 0) || !(exposure > 0) || !(period > 0))
        return felds_error_set(err, FELDS_ERR_INVALID,
                               "a rolling shutter needs 2 rows or more and a readout, exposure "
                               "and frame period > 0");
    if (!fl->found || fl->frame < 1 || fl->frames < 2 || fl->frame + 1 >= frames)
        return 0; /* no frame before the flash, or none lit whole after the first */
    const double *before = frame_rows + (size_t)rows * (size_t)(fl->frame - 1);
    const double *first = before + rows, *whole = first + rows;
    double *share = malloc(sizeof *share * 2 * (size_t)rows), *onset = share + rows;
    if (!share)
        return felds_error_set(err, FELDS_ERR_NOMEM, "out of memory");
    const double step = readout / (rows - 1), close = fl->t + 0.5 * exposure; /* row 0's end */
    int partial = 0, dark = 0;
    for (int r = 0; r < rows; r++) {
        double lift = whole[r] - before[r];
        share[r] = lift > 0 ? (first[r] - before[r]) / lift : NAN;
        if (share[r] > ROW_PART_LO && share[r] < ROW_PART_HI) /* lit for share of it */
            onset[partial++] = close + r * step - share[r] * exposure;
        dark += share[r] < 0.5;
    }
    /* the line between the rows above it, lit less than half, and those below, lit more:
     * where the fewest rows fall on its wrong side */
    int line = 0, wrong = dark, best = dark;
    for (int r = 0; r < rows; r++) {
        wrong += share[r] >= 0.5 ? 1 : share[r] < 0.5 ? -1 : 0;
        if (wrong < best)
            best = wrong, line = r + 1;
    }
    int st = line < rows;
    if (st && line == 0) { /* lit whole: after the frame before closed its last row */
        double a = close - period + readout, b = close - exposure;
        fl->onset = 0.5 * (a + b), fl->sigma = fabs(b - a) / sqrt(12.0);
    } else if (st && exposure >= ROW_PART_MIN * step && partial >= ROW_PART_MIN) {
        double mid = median_of(onset, partial);
        for (int i = 0; i < partial; i++)
            onset[i] = fabs(onset[i] - mid);
        double spread = 1.4826 * median_of(onset, partial);
        fl->onset = mid, fl->sigma = fmax(spread, 0.5 * step) / sqrt((double)partial);
    } else if (st) { /* an exposure shorter than a few rows' steps: a sharp line */
        fl->onset = close + (line - 0.5) * step, fl->sigma = step / sqrt(12.0);
    }
    free(share);
    return st;
}
