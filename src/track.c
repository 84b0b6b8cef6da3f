/* felds — the probe in a frame: gradient Hough votes, sub-pixel edges along rays, a robust
 * circle fit; and a tracker (docs/tracking.md). */
#include "felds/track.h"
#include "felds/constants.h"
#include "internal.h"

#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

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
 * wall outside it does not level off. The samples beyond the reach, as far again as half
 * the widest edge, are taken only for an edge wider than the reach's margin shows. */
static double ray_edge(const struct region *g, double u, double v, double a, double r,
                       double reach, double bar, double *strength, int *glow)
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
    *strength = top;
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
        /* solve a step = -g by Cholesky on the 3 x 3 */
        double l00 = sqrt(a[0][0]);
        if (!(l00 > 0))
            return;
        double l10 = a[1][0] / l00, l20 = a[2][0] / l00;
        double l11 = sqrt(a[1][1] - l10 * l10);
        if (!(l11 > 0))
            return;
        double l21 = (a[2][1] - l20 * l10) / l11;
        double l22 = sqrt(a[2][2] - l20 * l20 - l21 * l21);
        if (!(l22 > 0))
            return;
        double z0 = -g[0] / l00, z1 = (-g[1] - l10 * z0) / l11, z2 = (-g[2] - l20 * z0 - l21 * z1) / l22;
        double s2 = z2 / l22, s1 = (z1 - l21 * s2) / l11, s0 = (z0 - l10 * s1 - l20 * s2) / l00;
        c[0] += s0, c[1] += s1, c[2] += s2;
        if (fabs(s0) + fabs(s1) + fabs(s2) < 1e-9)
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

/* The circle refined from a first guess c: edge points on rays about it, fitted, outliers
 * (the tether, the magnet, a seam behind) dropped by their distance from the fit, twice
 * over from the refined centre. Rays that leave the frame are not counted against the score
 * (a probe cut by the frame's edge is partial), but half the rays must stay within it.
 * Returns 0 with out filled, -1 when too little was found. */
#define MAX_RAYS 1440
#define ON_CIRCLE 1.0 /* px from the fit within which a ray's edge is on the circle */
static int refine(const struct region *g, double bar, double c[3], struct felds_circle *out)
{
    double x[MAX_RAYS], y[MAX_RAYS], w[MAX_RAYS], e[MAX_RAYS],
        sorted[MAX_RAYS];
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
            double a = 2 * FELDS_PI * (i + 0.5) / n, strength = 0;
            int glowing = 0;
            double rho = ray_edge(g, c[0], c[1], a, c[2], reach, bar, &strength, &glowing);
            use[i] = found_on[i] = !isnan(rho);
            glow[i] = use[i] && glowing;
            outside += strength < 0;
            if (use[i]) /* weighed by the edge's contrast squared: its error goes as 1 / it */
                x[i] = c[0] + rho * cos(a), y[i] = c[1] + rho * sin(a),
                w[i] = strength * strength, found++;
        }
        if (found < 8 || kasa(x, y, w, use, n, c) != 0)
            return -1;
        for (int round = 0; round < 3; round++) {
            geometric(x, y, w, use, n, c);
            int m = 0;
            for (int i = 0; i < n; i++)
                if (use[i])
                    e[i] = fabs(length(x[i] - c[0], y[i] - c[1]) - c[2]), sorted[m++] = e[i];
            if (m < 8)
                return -1;
            cut = fmax(3 * 1.4826 * kth_smallest(sorted, m, m / 2), 0.25);
            for (int i = 0; i < n; i++)
                use[i] = use[i] && e[i] <= cut;
        }
        geometric(x, y, w, use, n, c);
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
    /* the centre's error from the points' spread: var(u) = rms^2 / sum cos^2 of their
     * directions (N / 2 all round; an arc's fewer directions across it give more) */
    double cc = 0, ss = 0, rms = sqrt(sum2 / kept);
    for (int i = 0; i < n; i++)
        if (use[i]) {
            double du = x[i] - c[0], dv = y[i] - c[1], d2 = du * du + dv * dv;
            if (d2 > 0)
                cc += du * du / d2, ss += dv * dv / d2;
        }
    *out = (struct felds_circle){c[0], c[1], c[2], (double)on / (n - outside), rms,
                                 contrast / kept, kept, outside > 0,
                                 rms / sqrt(fmax(fmin(cc, ss), 1))};
    return 0;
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
