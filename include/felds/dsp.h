/* felds — signal processing for recordings: window functions (a type table), amplitude
 * spectra with Welch averaging and zero padding (FFTW), peaks with sub-bin interpolation
 * ranked by prominence, the envelope by the Hilbert transform, the fit of an exponential
 * decay, and one tone's amplitude and phase (docs/loadcell.md).
 *
 * Signals are n samples at a constant rate, read every `stride` doubles (stride 1: a plain
 * array; stride C: one channel of a row-major table of C channels). Spectra are one-sided
 * and scaled so that a sinusoid of amplitude A shows as A at its frequency.
 */
#ifndef FELDS_DSP_H
#define FELDS_DSP_H

#include "felds/export.h"

#include "felds/status.h"

FELDS_BEGIN_DECLS

/* A window function w(x) on x in [0, 1] (periodic: w(0) is the start of a period). */
struct felds_window_type {
    const char *name;
    double (*weight)(double x);
};
extern const struct felds_window_type *const felds_window_rectangular;
extern const struct felds_window_type *const felds_window_hann;
extern const struct felds_window_type *const felds_window_flattop;

/* The window called name ("rectangular", "hann", "flattop"), or NULL. */
const struct felds_window_type *felds_window_by_name(const char *name);

struct felds_spectrum_options {
    const struct felds_window_type *window; /* NULL: Hann */
    long segment;   /* samples per Welch segment; 0: the whole signal, one segment */
    double overlap; /* of the segments, in [0, 1): 0.5 is usual */
    int zero_pad;   /* >= 1: the transform is the power of 2 at least zero_pad x segment */
};

struct felds_spectrum {
    long bins;         /* amplitude[k] at k df, k = 0 .. bins - 1 */
    double df;         /* Hz between bins */
    double resolution; /* Hz: 1 / the segment's duration, what zero padding does not refine */
    int segments;      /* averaged */
    double *amplitude; /* malloc'd: felds_spectrum_free */
};

/* The spectrum of x (n samples every stride doubles at rate Hz), each segment's mean
 * removed. FELDS_ERR_INVALID for fewer than 8 samples or a bad option. */
int felds_spectrum_compute(const double *x, long n, long stride, double rate,
                           const struct felds_spectrum_options *opt, struct felds_spectrum *out,
                           struct felds_error *err);
void felds_spectrum_free(struct felds_spectrum *s);

struct felds_peak {
    double frequency;  /* Hz, between bins by a parabola through the log amplitude */
    double amplitude;  /* at that frequency */
    double prominence; /* dB above the higher of the lowest points between it and a higher peak
                          (or the band's end) on either side */
};

/* The peaks of s in [f_min, f_max] with at least min_prominence dB, most prominent first: up
 * to max into peaks; returns how many. Peaks and prominences are found on bins one
 * resolution apart (where a window's side lobes do not stand out), then placed on the
 * padded bins. */
int felds_spectrum_peaks(const struct felds_spectrum *s, double f_min, double f_max,
                         double min_prominence, struct felds_peak *peaks, int max);

/* The envelope of x: |x + i H[x]|, the magnitude of its analytic signal (x's mean removed),
 * of what x holds between f_lo and f_hi (Hz; the band's edges fall off over a tenth of its
 * width), or of all of it with f_lo = 0 and f_hi = INFINITY; rate in Hz. */
int felds_envelope(const double *x, long n, long stride, double rate, double f_lo, double f_hi,
                   double *envelope, struct felds_error *err);

/* y = A exp(-rate t) fitted by least squares to ln y where y > floor. */
struct felds_decay {
    double amplitude, rate; /* -, 1/s */
    double rate_error;      /* 1/s, the standard error from the residuals */
    long points;
};
int felds_decay_fit(const double *t, const double *y, long n, double floor,
                    struct felds_decay *out, struct felds_error *err);

/* The amplitude and phase (rad, of cos(2 pi f t + phase), t from the first sample) of the
 * component of x at frequency f, through window w (NULL: Hann). */
void felds_tone(const double *x, long n, long stride, double rate, double f,
                const struct felds_window_type *w, double *amplitude, double *phase);

FELDS_END_DECLS

#endif
