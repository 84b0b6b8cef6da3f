/* felds — signal processing: windows, spectra (FFTW), peaks, envelopes, decays, tones. */
#include "felds/dsp.h"
#include "felds/constants.h"

#include <complex.h>
#include <fftw3.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <threads.h>

/* ---- windows -------------------------------------------------------------------------------- */

static double rectangular(double x)
{
    (void)x;
    return 1;
}

static double hann(double x)
{
    return 0.5 - 0.5 * cos(2 * FELDS_PI * x);
}

/* The flat-top window of MATLAB's flattopwin (HFT: 0.01 dB scalloping), for amplitudes. */
static double flattop(double x)
{
    double c = 2 * FELDS_PI * x;
    return 0.21557895 - 0.41663158 * cos(c) + 0.277263158 * cos(2 * c) -
           0.083578947 * cos(3 * c) + 0.006947368 * cos(4 * c);
}

static const struct felds_window_type windows[] = {
    {"rectangular", rectangular}, {"hann", hann}, {"flattop", flattop}};
const struct felds_window_type *const felds_window_rectangular = &windows[0];
const struct felds_window_type *const felds_window_hann = &windows[1];
const struct felds_window_type *const felds_window_flattop = &windows[2];

const struct felds_window_type *felds_window_by_name(const char *name)
{
    for (size_t i = 0; i < sizeof windows / sizeof windows[0]; i++)
        if (strcmp(windows[i].name, name) == 0)
            return &windows[i];
    return NULL;
}

/* ---- FFTW's planner is not thread-safe: plans are made and destroyed under one lock ---------- */

static once_flag planner_once = ONCE_FLAG_INIT;
static mtx_t planner_lock;

static void planner_init(void)
{
    mtx_init(&planner_lock, mtx_plain);
}

static void lock_planner(void)
{
    call_once(&planner_once, planner_init);
    mtx_lock(&planner_lock);
}

/* ---- spectra -------------------------------------------------------------------------------- */

static long power_of_two_at_least(long n)
{
    long p = 1;
    while (p < n)
        p *= 2;
    return p;
}

int felds_spectrum_compute(const double *x, long n, long stride, double rate,
                           const struct felds_spectrum_options *opt, struct felds_spectrum *out,
                           struct felds_error *err)
{
    memset(out, 0, sizeof *out);
    static const struct felds_spectrum_options defaults = {NULL, 0, 0.5, 1};
    if (!opt)
        opt = &defaults;
    const struct felds_window_type *w = opt->window ? opt->window : felds_window_hann;
    long seg = opt->segment > 0 && opt->segment < n ? opt->segment : n;
    if (n < 8 || seg < 8 || !(rate > 0) || stride < 1)
        return felds_error_set(err, FELDS_ERR_INVALID, "a spectrum needs at least 8 samples");
    if (!(opt->overlap >= 0 && opt->overlap < 1) || opt->zero_pad < 1 || opt->zero_pad > 64)
        return felds_error_set(err, FELDS_ERR_INVALID,
                               "overlap must be in [0, 1) and zero padding from 1 to 64");
    long nfft = power_of_two_at_least(seg * opt->zero_pad);
    long step = (long)(seg * (1 - opt->overlap));
    if (step < 1)
        step = 1;
    double *in = fftw_malloc(sizeof(double) * (size_t)nfft), *weight = malloc(sizeof(double) * seg);
    fftw_complex *spec = fftw_malloc(sizeof(fftw_complex) * (size_t)(nfft / 2 + 1));
    out->bins = nfft / 2 + 1;
    out->amplitude = calloc((size_t)out->bins, sizeof(double));
    if (!in || !weight || !spec || !out->amplitude) {
        fftw_free(in), fftw_free(spec), free(weight);
        felds_spectrum_free(out);
        return felds_error_set(err, FELDS_ERR_NOMEM, "out of memory for a spectrum");
    }
    lock_planner();
    fftw_plan plan = fftw_plan_dft_r2c_1d((int)nfft, in, spec, FFTW_ESTIMATE);
    mtx_unlock(&planner_lock);
    double gain = 0;
    for (long i = 0; i < seg; i++)
        gain += weight[i] = w->weight((double)i / seg);
    for (long start = 0; start + seg <= n; start += step) {
        double mean = 0;
        for (long i = 0; i < seg; i++)
            mean += x[(start + i) * stride];
        mean /= seg;
        for (long i = 0; i < seg; i++)
            in[i] = (x[(start + i) * stride] - mean) * weight[i];
        memset(in + seg, 0, sizeof(double) * (size_t)(nfft - seg));
        fftw_execute(plan);
        for (long k = 0; k < out->bins; k++)
            out->amplitude[k] += creal(spec[k]) * creal(spec[k]) + cimag(spec[k]) * cimag(spec[k]);
        out->segments++;
    }
    for (long k = 0; k < out->bins; k++)
        out->amplitude[k] = sqrt(out->amplitude[k] / out->segments) * (k ? 2 : 1) / gain;
    out->df = rate / nfft;
    out->resolution = rate / seg;
    lock_planner();
    fftw_destroy_plan(plan);
    mtx_unlock(&planner_lock);
    fftw_free(in), fftw_free(spec), free(weight);
    return FELDS_OK;
}

void felds_spectrum_free(struct felds_spectrum *s)
{
    free(s->amplitude);
    s->amplitude = NULL;
    s->bins = 0;
}

/* ---- peaks ---------------------------------------------------------------------------------- */

static double decibels(double a)
{
    return 20 * log10(a > 1e-300 ? a : 1e-300);
}

/* The lowest level between peak k and the first higher point walking by dir (or the band's
 * end at stop). */
static double base_level(const double *db, long k, long stop, int dir)
{
    double low = db[k];
    for (long j = k + dir; dir < 0 ? j >= stop : j <= stop; j += dir) {
        if (db[j] > db[k])
            break;
        low = fmin(low, db[j]);
    }
    return low;
}

static int by_prominence(const void *a, const void *b)
{
    double pa = ((const struct felds_peak *)a)->prominence,
           pb = ((const struct felds_peak *)b)->prominence;
    return (pa < pb) - (pa > pb);
}

/* The finest bin near coarse bin k (within half a coarse step) where the amplitude peaks. */
static long fine_top(const struct felds_spectrum *s, long k, long step)
{
    long best = k;
    for (long j = k - step / 2; j <= k + step / 2; j++)
        if (j >= 1 && j < s->bins - 1 && s->amplitude[j] > s->amplitude[best])
            best = j;
    return best;
}

int felds_spectrum_peaks(const struct felds_spectrum *s, double f_min, double f_max,
                         double min_prominence, struct felds_peak *peaks, int max)
{
    /* Peaks and their prominence are found every resolution (on the bins of the unpadded
     * transform), where a window's side lobes do not stand out as peaks of their own; each is
     * then placed on the padded bins. */
    long step = (long)floor(s->resolution / s->df + 0.5);
    step = step < 1 ? 1 : step;
    long lo = (long)ceil(f_min / s->df / step), hi = (long)floor(f_max / s->df / step);
    long coarse_n = (s->bins - 1) / step + 1;
    lo = lo < 1 ? 1 : lo;
    hi = hi > coarse_n - 2 ? coarse_n - 2 : hi;
    if (hi < lo || max < 1)
        return 0;
    double *db = malloc(sizeof(double) * (size_t)coarse_n);
    int found = 0, cap = 16;
    struct felds_peak *all = db ? malloc(sizeof *all * (size_t)cap) : NULL;
    for (long c = 0; db && c < coarse_n; c++) {
        double top = 0; /* the largest fine amplitude this coarse bin stands for */
        for (long j = c * step - step / 2; j <= c * step + step / 2; j++)
            if (j >= 0 && j < s->bins)
                top = fmax(top, s->amplitude[j]);
        db[c] = decibels(top);
    }
    for (long c = lo; all && c <= hi; c++) {
        if (!(db[c] > db[c - 1] && db[c] >= db[c + 1]))
            continue;
        double prominence = db[c] - fmax(base_level(db, c, lo - 1, -1), base_level(db, c, hi + 1, +1));
        if (prominence < min_prominence)
            continue;
        long k = fine_top(s, c * step, step);
        /* a parabola through the log amplitudes of the three bins */
        double a = log(fmax(s->amplitude[k - 1], 1e-300)), b = log(fmax(s->amplitude[k], 1e-300)),
               cc = log(fmax(s->amplitude[k + 1], 1e-300));
        double den = a - 2 * b + cc, d = den < 0 ? 0.5 * (a - cc) / den : 0;
        struct felds_peak p = {(k + d) * s->df, exp(b - 0.25 * (a - cc) * d), prominence};
        if (found == cap) {
            struct felds_peak *grown = realloc(all, sizeof *all * (size_t)(cap *= 2));
            if (!grown)
                break;
            all = grown;
        }
        all[found++] = p;
    }
    int n = 0;
    if (all) {
        qsort(all, (size_t)found, sizeof *all, by_prominence);
        n = found < max ? found : max;
        memcpy(peaks, all, sizeof *all * (size_t)n);
    }
    free(all);
    free(db);
    return n;
}

/* ---- envelope, decay, tone ------------------------------------------------------------------ */

/* How much of frequency f a band [lo, hi] passes: 1 inside, a half cosine over its edges. */
static double band_gain(double f, double lo, double hi)
{
    if (isinf(hi) && lo <= 0)
        return 1;
    double edge = 0.1 * (hi - lo);
    if (f < lo - edge || f > hi + edge)
        return 0;
    if (f < lo)
        return 0.5 + 0.5 * cos(FELDS_PI * (lo - f) / edge);
    if (f > hi)
        return 0.5 + 0.5 * cos(FELDS_PI * (f - hi) / edge);
    return 1;
}

int felds_envelope(const double *x, long n, long stride, double rate, double f_lo, double f_hi,
                   double *envelope, struct felds_error *err)
{
    if (n < 2)
        return felds_error_set(err, FELDS_ERR_INVALID, "an envelope needs two samples");
    fftw_complex *z = fftw_malloc(sizeof(fftw_complex) * (size_t)n);
    if (!z)
        return felds_error_set(err, FELDS_ERR_NOMEM, "out of memory for an envelope");
    lock_planner();
    fftw_plan forward = fftw_plan_dft_1d((int)n, z, z, FFTW_FORWARD, FFTW_ESTIMATE);
    fftw_plan backward = fftw_plan_dft_1d((int)n, z, z, FFTW_BACKWARD, FFTW_ESTIMATE);
    mtx_unlock(&planner_lock);
    double mean = 0;
    for (long i = 0; i < n; i++)
        mean += x[i * stride];
    mean /= n;
    for (long i = 0; i < n; i++)
        z[i] = x[i * stride] - mean;
    fftw_execute(forward);
    /* the analytic signal: positive frequencies doubled, negative ones gone; then the band */
    for (long k = 1; k < n; k++)
        z[k] *= (2 * k < n ? 2 : 2 * k == n ? 1 : 0) * band_gain(k * rate / n, f_lo, f_hi);
    z[0] *= band_gain(0, f_lo, f_hi);
    fftw_execute(backward);
    for (long i = 0; i < n; i++)
        envelope[i] = cabs(z[i]) / n;
    lock_planner();
    fftw_destroy_plan(forward);
    fftw_destroy_plan(backward);
    mtx_unlock(&planner_lock);
    fftw_free(z);
    return FELDS_OK;
}

int felds_decay_fit(const double *t, const double *y, long n, double floor,
                    struct felds_decay *out, struct felds_error *err)
{
    double st = 0, su = 0, stt = 0, stu = 0;
    long m = 0;
    for (long i = 0; i < n; i++)
        if (y[i] > floor && y[i] > 0) {
            double u = log(y[i]);
            st += t[i], su += u, stt += t[i] * t[i], stu += t[i] * u;
            m++;
        }
    memset(out, 0, sizeof *out);
    out->points = m;
    double sxx = stt - st * st / (m ? m : 1);
    if (m < 3 || !(sxx > 0))
        return felds_error_set(err, FELDS_ERR_NUMERIC, "too few points above the floor to fit");
    double slope = (stu - st * su / m) / sxx, icpt = (su - slope * st) / m, sse = 0;
    for (long i = 0; i < n; i++)
        if (y[i] > floor && y[i] > 0) {
            double r = log(y[i]) - (icpt + slope * t[i]);
            sse += r * r;
        }
    out->amplitude = exp(icpt);
    out->rate = -slope;
    out->rate_error = sqrt(sse / (m - 2) / sxx);
    return FELDS_OK;
}

void felds_tone(const double *x, long n, long stride, double rate, double f,
                const struct felds_window_type *w, double *amplitude, double *phase)
{
    if (!w)
        w = felds_window_hann;
    double complex sum = 0, turn = cexp(-2 * FELDS_PI * I * f / rate), at = 1;
    double gain = 0, mean = 0;
    for (long i = 0; i < n; i++)
        mean += x[i * stride];
    mean /= n > 0 ? n : 1;
    for (long i = 0; i < n; i++) {
        double wi = w->weight((double)i / n);
        sum += wi * (x[i * stride] - mean) * at;
        gain += wi;
        at *= turn;
        if ((i & 1023) == 1023) /* the rotation drifts by rounding: restart it exactly */
            at = cexp(-2 * FELDS_PI * I * f * (double)(i + 1) / rate);
    }
    *amplitude = gain > 0 ? 2 * cabs(sum) / gain : 0;
    *phase = carg(sum);
}
