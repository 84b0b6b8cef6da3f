/* felds — load-cell recordings: the capsule's LabVIEW measurement files and the delimited text
 * files of similar rigs, written, read and analysed (docs/sensors.md, docs/loadcell.md).
 *
 * A recording is n samples of one to FELDS_LOADCELL_MAX_CHANNELS channels at times t. Written
 * as LabVIEW's measurement format (.lvm: a file header, a segment header, then tab-separated
 * rows of time and channels), with a decimal point or, as an Italian-locale LabVIEW writes,
 * a decimal comma. Read from that format or from any text table: header lines, then rows
 * separated by tabs, commas, semicolons or spaces, with a decimal point or comma (detected),
 * a time column or a given rate.
 */
#ifndef FELDS_LOADCELL_H
#define FELDS_LOADCELL_H

#include "felds/export.h"

#include "felds/dsp.h"
#include "felds/status.h"

FELDS_BEGIN_DECLS

#define FELDS_LOADCELL_MAX_CHANNELS 16
#define FELDS_LOADCELL_NAME_MAX 48
/* the fewest samples felds_loadcell_analyse takes: a spectrum and a baseline need some */
#define FELDS_LOADCELL_MIN_SAMPLES 16

struct felds_loadcell_recording {
    int channels;
    long n;
    double *t; /* n times (s), strictly increasing */
    double *v; /* n x channels values, row-major */
    char name[FELDS_LOADCELL_MAX_CHANNELS][FELDS_LOADCELL_NAME_MAX]; /* as the header says */
    char unit[FELDS_LOADCELL_MAX_CHANNELS][16]; /* "V", "N", "kg", or "" when not said */
};

/* Frees what a recording holds (t and v) and empties it. */
void felds_loadcell_recording_free(struct felds_loadcell_recording *rec);

/* Writes rec as a LabVIEW measurement file: one X column (the time), the channels named
 * name[k] (with their unit in parentheses), values to 7 significant digits. decimal_comma:
 * 1 writes "0,0123" (the separator stays the tab). date_time: the header's recording time
 * ("2014/11/18 10:12:00"), or NULL. */
int felds_loadcell_write_lvm(const char *path, const struct felds_loadcell_recording *rec,
                             int decimal_comma, const char *date_time, struct felds_error *err);

struct felds_loadcell_read_options {
    int decimal_comma; /* 1: the decimal separator is a comma; 0: a point; -1: detect */
    double rate;       /* Hz: no time column, sample k at k / rate; 0: the first column is time */
};

/* Reads a recording (LabVIEW measurement file or delimited text; opt NULL: the decimal
 * separator detected, the first column the time). Errors name the file,
 * line and column: FELDS_ERR_SYNTAX for a non-numeric cell or a ragged row,
 * FELDS_ERR_INVALID for time that does not increase or a file without samples. On success
 * rec's arrays are malloc'd and the caller's (felds_loadcell_recording_free). */
int felds_loadcell_read(const char *path, const struct felds_loadcell_read_options *opt,
                        struct felds_loadcell_recording *rec, struct felds_error *err);

/* Converts every channel to newtons by its unit: "V" times newtons_per_volt (the chain's:
 * capacity g0 / amplifier_range), "mV" the same per mV, "kg" and "g" times g0, "N" and "mN"
 * as they are; a channel without a unit is taken to be in volts. FELDS_ERR_UNIT naming the
 * channel for any other unit. */
int felds_loadcell_to_newtons(struct felds_loadcell_recording *rec, double newtons_per_volt,
                              struct felds_error *err);

/* ---- analysis (thesis §4.3.1, §5.3) ---- */

/* An event's time (s, on the recording's clock) and its standard uncertainty; found 0: the
 * recording does not show it (never invented). */
struct felds_loadcell_event {
    int found;
    double t, sigma;
};

/* A decay fitted to the envelope of an interval; where another component rings within 40 %
 * of the strongest one's frequency, both fitted together as damped sinusoids, which the
 * envelope of one band cannot keep apart. */
struct felds_loadcell_damping {
    int found;
    double from, to;      /* s, the interval fitted */
    double frequency;     /* Hz, the interval's strongest component (of two fitted together,
                             the one of the larger amplitude at the fit's start) */
    double amplitude;     /* of the envelope at `from` */
    double rate;          /* 1/s, of the envelope's amplitude exp(-rate (t - from)) */
    double rate_error;    /* 1/s */
    double ratio;         /* rate / sqrt(rate^2 + (2 pi frequency)^2) */
    double time_5pct, time_1pct; /* s: ln 20 / rate, ln 100 / rate */
    double near_frequency, near_rate; /* Hz, 1/s: the close component fitted with it (NaN:
                                         none) */
};

#define FELDS_LOADCELL_MAX_PEAKS 8

struct felds_loadcell_channel {
    double preload;  /* N, before the release (0 without one) */
    struct felds_loadcell_damping after_release, after_impact;
    double secondary_amplitude; /* N, of the secondary component after the impact */
    double secondary_phase;     /* rad, relative to the first channel's, in (-pi, pi] */
    int npeaks;                 /* of this cell's spectrum over the sum's window: a rocking */
    struct felds_peak peaks[FELDS_LOADCELL_MAX_PEAKS]; /* that the sum cancels shows here */
};

struct felds_loadcell_options {
    double window[2]; /* s, the spectrum's interval; NaN: from the release to the impact */
    const struct felds_window_type *window_type; /* NULL: rectangular, as Fig. 4.5 */
    int zero_pad;     /* >= 1 (default 4) */
    double segment;   /* s per Welch segment; 0: the whole window */
    double f_min, f_max; /* Hz, where peaks are looked for (default 2 Hz to half the rate) */
    double probe_mass;     /* kg, for the energy of eq. 5.4; NaN: not worked out */
    double cell_stiffness; /* N/m of one cell, for eq. 5.3; NaN: not worked out */
};

/* The defaults above. */
void felds_loadcell_options_default(struct felds_loadcell_options *opt);

/* A rocking, decided cell by cell: in each cell's force less its share of the heave (its
 * regression on the cells' sum, which a balanced rocking leaves untouched), the strongest
 * component of their combined spectrum, when it stands 10 times above the noise; each
 * cell's amplitude of it and phase relative to the cell that rocks most. */
struct felds_loadcell_rocking {
    int found;
    double from, to;  /* s, the interval */
    double frequency; /* Hz */
    double amplitude[FELDS_LOADCELL_MAX_CHANNELS]; /* N */
    double phase[FELDS_LOADCELL_MAX_CHANNELS];     /* rad, in (-pi, pi] */
};

struct felds_loadcell_analysis {
    double rate;  /* Hz */
    double noise; /* N rms of the sum of the channels, from the first differences */
    struct felds_loadcell_event release, impact, deceleration;
    struct {
        double from, to, resolution; /* s, s, Hz */
        int npeaks;
        struct felds_peak peaks[FELDS_LOADCELL_MAX_PEAKS]; /* most prominent first */
    } spectrum; /* of the sum of the channels */
    struct felds_loadcell_damping after_release, after_impact; /* of the sum */
    struct {
        int found;
        double primary, secondary; /* Hz: the sum's strongest component after the impact and
                                      the cells' rocking (else the sum's next, within an
                                      octave) */
        double period;             /* s, of their beat */
        int in_phase;              /* 1: the secondary component in phase in every channel,
                                      0: out of phase in some (rocking), -1: neither */
    } beats;
    /* after the release (to the impact, or 3 s) and after the impact */
    struct felds_loadcell_rocking rocking_release, rocking_impact;
    struct {
        int found;
        double deflection;   /* m, the static deflection of one cell under its preload */
        double energy;       /* J, 1/2 k dx^2 for all the cells (eq. 5.3) */
        double impact_speed; /* m/s, the probe's speed that carries that energy (eq. 5.4) */
    } energy;
    int channels;
    struct felds_loadcell_channel channel[FELDS_LOADCELL_MAX_CHANNELS];
    /* For figures, owned by the analysis (felds_loadcell_analysis_free): the channels' sum
     * (N, one per sample of the recording) and its spectrum over spectrum.from to .to. */
    double *sum;
    struct felds_spectrum sum_spectrum;
};

/* Analyses a recording in newtons (felds_loadcell_to_newtons), sampled at a constant rate:
 * the release (the preload's step), the impact (the jump in the cells' acceleration), the
 * deceleration (the cells held at their largest force), the spectrum of the sum, the decays
 * after the release and after the impact per channel and for the sum, the beat and the
 * secondary component's phase between the channels, and the energy of eq. 5.3-5.4.
 * FELDS_ERR_INVALID for a recording that is not uniformly sampled (steps within 1 %) or too
 * short (0.5 s, FELDS_LOADCELL_MIN_SAMPLES). docs/loadcell.md gives the methods. */
int felds_loadcell_analyse(const struct felds_loadcell_recording *rec,
                           const struct felds_loadcell_options *opt,
                           struct felds_loadcell_analysis *out, struct felds_error *err);
void felds_loadcell_analysis_free(struct felds_loadcell_analysis *a);

FELDS_END_DECLS

#endif
