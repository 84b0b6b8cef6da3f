/* felds CLI — `felds loadcell analyse`: a load-cell recording's events, spectrum, damping,
 * beats and energy. */
#include "cli.h"
#include "json.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static int run(int argc, char **argv);

static const char help_text[] =
    "usage: felds loadcell analyse RECORDING [--experiment FILE] [--rate HZ] [--decimal-comma]\n"
    "                              [--window T0:T1] [--taper rectangular|hann|flattop]\n"
    "                              [--zero-pad K] [--segment T] [--out DIR] [--json]\n\n"
    "Reads a load-cell recording (LabVIEW's measurement format, or text with header lines and\n"
    "tab, comma, semicolon or space separated columns, a decimal point or comma, detected;\n"
    "--decimal-comma says so; --rate HZ when there is no time column), converts volts to\n"
    "newtons through the measurement chain of the experiment (load_cells.*,\n"
    "sec.load_cells.capacity; the built-in one, or --experiment FILE and --set), and finds:\n"
    "  the release (the 1 g preload's step), the impact (the jump in the cells' acceleration,\n"
    "  or a slow probe's bend away from the ringing's extrapolation) and the deceleration (the\n"
    "  cells held at their largest force), each with its uncertainty, or null when the\n"
    "  recording does not show it;\n"
    "  the spectrum of the cells' sum over --window (default: release to impact, as Fig. 4.5)\n"
    "  with --taper (default rectangular), --zero-pad K (default 4), Welch segments of\n"
    "  --segment T seconds (default: the whole window); its resolution and peaks, sub-bin,\n"
    "  most prominent first;\n"
    "  the decay of the envelope (Hilbert) after the release and after the impact: rate,\n"
    "  damping ratio, time to 5 % and 1 %, for the sum and per cell;\n"
    "  the rocking after the release and after the impact, cell by cell: in each cell's force\n"
    "  less its share of the heave, the strongest component, with each cell's amplitude and\n"
    "  phase (a rocking balanced across the cells, which the sum cancels, shows there);\n"
    "  the two strongest components after the impact (the sum's, and the rocking), their\n"
    "  beat, and the secondary's phase in each cell against the first (out of phase: the\n"
    "  SEC rocks, §5.3);\n"
    "  the elastic energy of the preload's deflection and the probe speed it implies (eq.\n"
    "  5.3-5.4, with sec.load_cells.stiffness and probe.mass).\n"
    "--out DIR writes loadcell_sum.csv (t_s, force_N), loadcell_spectrum.csv (f_Hz,\n"
    "amplitude_N) and their figures (loadcell_series.png with the events, loadcell_spectrum.png\n"
    "with the peaks), and loadcell_envelope.png (the decay after the release and its fit).\n"
    "JSON: {sample_rate, noise_n, events:{release, impact, deceleration: {t,\n"
    "sigma} or null}, spectrum:{from_s, to_s, resolution_hz, peaks_hz, peak_amplitudes,\n"
    "prominences_db}, damping:{ratio, rate, time_5pct, time_1pct, frequency_hz,\n"
    "near_frequency_hz, near_rate (a component within 40 % fitted with it, or null),\n"
    "after_impact}, beats, rocking:{after_release, after_impact: {from_s, to_s,\n"
    "frequency_hz, amplitudes_n, phases_deg} or null}, energy, cells:[{preload_n, damping,\n"
    "secondary_amplitude_n, secondary_phase_rad, peaks_hz, peak_amplitudes, prominences_db\n"
    "(the cell's own spectrum over the same window: a rocking that the sum cancels shows\n"
    "here)}]}. docs/loadcell.md.\n";

const struct cli_command cli_loadcell_command = {
    "loadcell", run, "load-cell recordings: events, spectra, damping, energy", help_text};

enum { OPT_EXPERIMENT = OPT_FIRST_COMMAND_OPTION, OPT_RATE, OPT_COMMA, OPT_WINDOW, OPT_TAPER,
       OPT_PAD, OPT_SEGMENT };

/* peaks_hz, peak_amplitudes, prominences_db: most prominent first */
static void json_peaks(struct json *j, const struct felds_peak *p, int n)
{
    double f[FELDS_LOADCELL_MAX_PEAKS], amp[FELDS_LOADCELL_MAX_PEAKS], prom[FELDS_LOADCELL_MAX_PEAKS];
    for (int i = 0; i < n; i++)
        f[i] = p[i].frequency, amp[i] = p[i].amplitude, prom[i] = p[i].prominence;
    json_numbers(j, "peaks_hz", f, n);
    json_numbers(j, "peak_amplitudes", amp, n);
    json_numbers(j, "prominences_db", prom, n);
}

static void json_event(struct json *j, const char *key, const struct felds_loadcell_event *e)
{
    if (!e->found) {
        json_null(j, key);
        return;
    }
    json_object_begin(j, key);
    json_number(j, "t", e->t);
    json_number(j, "sigma", e->sigma);
    json_object_end(j);
}

static void json_damping(struct json *j, const struct felds_loadcell_damping *d)
{
    json_number(j, "ratio", d->found ? d->ratio : NAN);
    json_number(j, "amplitude_n", d->found ? d->amplitude : NAN);
    json_number(j, "rate", d->found ? d->rate : NAN);
    json_number(j, "rate_error", d->found ? d->rate_error : NAN);
    json_number(j, "time_5pct", d->found ? d->time_5pct : NAN);
    json_number(j, "time_1pct", d->found ? d->time_1pct : NAN);
    json_number(j, "frequency_hz", d->found ? d->frequency : NAN);
    json_number(j, "from_s", d->found ? d->from : NAN);
    json_number(j, "to_s", d->found ? d->to : NAN);
    json_number(j, "near_frequency_hz", d->found ? d->near_frequency : NAN);
    json_number(j, "near_rate", d->found ? d->near_rate : NAN);
}

static void json_dampings(struct json *j, const struct felds_loadcell_damping *release,
                          const struct felds_loadcell_damping *impact)
{
    json_object_begin(j, "damping");
    json_damping(j, release);
    json_object_begin(j, "after_impact");
    json_damping(j, impact);
    json_object_end(j);
    json_object_end(j);
}

static void print_json(const struct felds_loadcell_analysis *a)
{
    struct json j;
    json_init(&j, stdout);
    json_object_begin(&j, NULL);
    json_number(&j, "sample_rate", a->rate);
    json_number(&j, "noise_n", a->noise);
    json_object_begin(&j, "events");
    json_event(&j, "release", &a->release);
    json_event(&j, "impact", &a->impact);
    json_event(&j, "deceleration", &a->deceleration);
    json_object_end(&j);
    json_object_begin(&j, "spectrum");
    json_number(&j, "from_s", a->spectrum.from);
    json_number(&j, "to_s", a->spectrum.to);
    json_number(&j, "resolution_hz", a->spectrum.resolution);
    json_peaks(&j, a->spectrum.peaks, a->spectrum.npeaks);
    json_object_end(&j);
    json_dampings(&j, &a->after_release, &a->after_impact);
    if (a->beats.found) {
        json_object_begin(&j, "beats");
        json_number(&j, "primary_hz", a->beats.primary);
        json_number(&j, "secondary_hz", a->beats.secondary);
        json_number(&j, "period_s", a->beats.period);
        if (a->beats.in_phase < 0)
            json_null(&j, "in_phase");
        else
            json_bool(&j, "in_phase", a->beats.in_phase);
        json_object_end(&j);
    } else {
        json_null(&j, "beats");
    }
    json_object_begin(&j, "rocking");
    const struct felds_loadcell_rocking *rk[2] = {&a->rocking_release, &a->rocking_impact};
    static const char *const rk_names[2] = {"after_release", "after_impact"};
    for (int i = 0; i < 2; i++) {
        if (!rk[i]->found) {
            json_null(&j, rk_names[i]);
            continue;
        }
        json_object_begin(&j, rk_names[i]);
        json_number(&j, "from_s", rk[i]->from);
        json_number(&j, "to_s", rk[i]->to);
        json_number(&j, "frequency_hz", rk[i]->frequency);
        double deg[FELDS_LOADCELL_MAX_CHANNELS];
        for (int k = 0; k < a->channels; k++)
            deg[k] = rk[i]->phase[k] * 180 / FELDS_PI;
        json_numbers(&j, "amplitudes_n", rk[i]->amplitude, a->channels);
        json_numbers(&j, "phases_deg", deg, a->channels);
        json_object_end(&j);
    }
    json_object_end(&j);
    if (a->energy.found) {
        json_object_begin(&j, "energy");
        json_number(&j, "deflection_m", a->energy.deflection);
        json_number(&j, "elastic_energy_j", a->energy.energy);
        json_number(&j, "impact_speed_m_s", a->energy.impact_speed);
        json_object_end(&j);
    } else {
        json_null(&j, "energy");
    }
    json_array_begin(&j, "cells");
    for (int k = 0; k < a->channels; k++) {
        const struct felds_loadcell_channel *c = &a->channel[k];
        json_object_begin(&j, NULL);
        json_number(&j, "preload_n", c->preload);
        json_dampings(&j, &c->after_release, &c->after_impact);
        json_number(&j, "secondary_amplitude_n", a->beats.found ? c->secondary_amplitude : NAN);
        json_number(&j, "secondary_phase_rad", a->beats.found ? c->secondary_phase : NAN);
        json_peaks(&j, c->peaks, c->npeaks);
        json_object_end(&j);
    }
    json_array_end(&j);
    json_object_end(&j);
}

static void print_event(const char *name, const struct felds_loadcell_event *e)
{
    if (e->found)
        printf("%-13s %.5f s +- %.2g s\n", name, e->t, e->sigma);
    else
        printf("%-13s not in the recording\n", name);
}

static void print_peaks(const struct felds_peak *p, int n)
{
    for (int i = 0; i < n && i < 4; i++)
        printf(" %.2f Hz (%.0f dB)", p[i].frequency, p[i].prominence);
    printf("\n");
}

static void print_text(const struct felds_loadcell_analysis *a)
{
    printf("%d cells at %.6g Hz, noise %.3g N rms on their sum\n", a->channels, a->rate, a->noise);
    print_event("release", &a->release);
    print_event("impact", &a->impact);
    print_event("deceleration", &a->deceleration);
    printf("spectrum %.3f-%.3f s (resolution %.3g Hz):", a->spectrum.from, a->spectrum.to,
           a->spectrum.resolution);
    print_peaks(a->spectrum.peaks, a->spectrum.npeaks);
    for (int k = 0; k < a->channels; k++) {
        printf("  cell %d:", k + 1);
        print_peaks(a->channel[k].peaks, a->channel[k].npeaks);
    }
    const struct felds_loadcell_damping *d[2] = {&a->after_release, &a->after_impact};
    const char *names[2] = {"after release", "after impact"};
    for (int i = 0; i < 2; i++) {
        if (!d[i]->found)
            continue;
        printf("%-13s %.2f Hz, damping ratio %.4f, 5 %% in %.3f s, 1 %% in %.3f s\n", names[i],
               d[i]->frequency, d[i]->ratio, d[i]->time_5pct, d[i]->time_1pct);
        if (!isnan(d[i]->near_frequency))
            printf("%-13s and %.2f Hz beside it, fitted with it: %.3f /s\n", "",
                   d[i]->near_frequency, d[i]->near_rate);
    }
    if (a->beats.found)
        printf("beats: %.2f and %.2f Hz (period %.3f s), the secondary %s\n", a->beats.primary,
               a->beats.secondary, a->beats.period,
               a->beats.in_phase == 1   ? "in phase in every cell"
               : a->beats.in_phase == 0 ? "out of phase between cells (rocking)"
                                        : "neither in nor out of phase");
    const struct felds_loadcell_rocking *rk[2] = {&a->rocking_release, &a->rocking_impact};
    for (int i = 0; i < 2; i++) {
        printf("rocking %-13s", names[i]);
        if (!rk[i]->found) {
            printf(" none\n");
            continue;
        }
        printf(" %.2f Hz, cells at", rk[i]->frequency);
        for (int k = 0; k < a->channels; k++)
            printf(" %.3g N %.0f deg%s", rk[i]->amplitude[k], rk[i]->phase[k] * 180 / FELDS_PI,
                   k + 1 < a->channels ? "," : "\n");
    }
    if (a->energy.found)
        printf("energy (eq. 5.3-5.4): %.3g m deflection, %.3g J, a probe at %.3f m/s\n",
               a->energy.deflection, a->energy.energy, a->energy.impact_speed);
}

/* The cells' sum over a fitted decay with the fitted envelope about it (like Fig. 5.31). */
static int envelope_figure(const struct felds_loadcell_recording *rec,
                           const struct felds_loadcell_analysis *a,
                           const struct felds_loadcell_damping *d, const char *dir,
                           struct felds_error *err)
{
    long i0 = 0, i1 = rec->n;
    while (i0 < rec->n && rec->t[i0] < d->from)
        i0++;
    while (i1 > i0 && rec->t[i1 - 1] > d->to)
        i1--;
    long n = i1 - i0;
    double *up = malloc(sizeof(double) * (size_t)(n > 0 ? n : 1)),
           *down = malloc(sizeof(double) * (size_t)(n > 0 ? n : 1));
    if (!up || !down) {
        free(up), free(down);
        return felds_error_set(err, FELDS_ERR_NOMEM, "out of memory for a figure");
    }
    for (long i = 0; i < n; i++) {
        up[i] = d->amplitude * exp(-d->rate * (rec->t[i0 + i] - d->from));
        down[i] = -up[i];
    }
    char title[128], path[FELDS_PATH_MAX];
    snprintf(title, sizeof title, "Decay after the release: %.2f Hz, damping ratio %.4f",
             d->frequency, d->ratio);
    struct felds_plot_series s[3] = {{rec->t + i0, a->sum + i0, (int)n, "the cells' sum", 0},
                                     {rec->t + i0, up, (int)n, "+ the fitted envelope", 1},
                                     {rec->t + i0, down, (int)n, "- the fitted envelope", 1}};
    struct felds_plot p = {.title = title, .xlabel = "time (s)", .ylabel = "force (N)",
                           .series = s, .nseries = 3};
    int st = felds_output_join(path, sizeof path, dir, "loadcell_envelope.png", err);
    if (st == FELDS_OK && n >= 2)
        st = felds_plot_write(&p, path, err);
    free(up), free(down);
    return st;
}

static int write_files(const struct felds_loadcell_recording *rec,
                       const struct felds_loadcell_analysis *a, const char *dir,
                       struct felds_error *err)
{
    char path[FELDS_PATH_MAX];
    static const char *const sum_cols[] = {"t_s", "force_N"}, *const spec_cols[] = {"f_Hz",
                                                                                    "amplitude_N"};
    const struct felds_spectrum *sp = &a->sum_spectrum;
    double *rows = malloc(sizeof(double) * 2 * (size_t)(rec->n > sp->bins ? rec->n : sp->bins));
    double *f = malloc(sizeof(double) * (size_t)(sp->bins > 0 ? sp->bins : 1));
    if (!rows || !f) {
        free(rows), free(f);
        return felds_error_set(err, FELDS_ERR_NOMEM, "out of memory for the files");
    }
    for (long i = 0; i < rec->n; i++)
        rows[2 * i] = rec->t[i], rows[2 * i + 1] = a->sum[i];
    int st = felds_output_join(path, sizeof path, dir, "loadcell_sum.csv", err);
    if (st == FELDS_OK)
        st = felds_csv_write(path, sum_cols, 2, (int)rec->n, rows, err);
    double marks[3];
    int nmarks = 0;
    const struct felds_loadcell_event *ev[3] = {&a->release, &a->impact, &a->deceleration};
    for (int i = 0; i < 3; i++)
        if (ev[i]->found)
            marks[nmarks++] = ev[i]->t;
    struct felds_plot_series s = {rec->t, a->sum, (int)rec->n, "the cells' sum", 0};
    struct felds_plot series = {.title = "Load cells through the drop (release, impact, deceleration)",
                                .xlabel = "time (s)", .ylabel = "force (N)", .series = &s,
                                .nseries = 1, .markers = marks, .nmarkers = nmarks};
    if (st == FELDS_OK && (st = felds_output_join(path, sizeof path, dir, "loadcell_series.png",
                                                  err)) == FELDS_OK)
        st = felds_plot_write(&series, path, err);
    for (long k = 0; k < sp->bins; k++)
        f[k] = k * sp->df, rows[2 * k] = f[k], rows[2 * k + 1] = sp->amplitude[k];
    if (st == FELDS_OK && sp->bins > 1 &&
        (st = felds_output_join(path, sizeof path, dir, "loadcell_spectrum.csv", err)) == FELDS_OK)
        st = felds_csv_write(path, spec_cols, 2, (int)sp->bins, rows, err);
    double peaks[FELDS_LOADCELL_MAX_PEAKS];
    for (int i = 0; i < a->spectrum.npeaks; i++)
        peaks[i] = a->spectrum.peaks[i].frequency;
    struct felds_plot_series ss = {f + 1, sp->amplitude + 1, (int)sp->bins - 1, "amplitude", 0};
    struct felds_plot spectrum = {.title = "Spectrum of the cells' sum (peaks marked)",
                                  .xlabel = "frequency (Hz)", .ylabel = "amplitude (N)",
                                  .series = &ss, .nseries = 1, .markers = peaks,
                                  .nmarkers = a->spectrum.npeaks, .logy = 1};
    if (st == FELDS_OK && sp->bins > 2 &&
        (st = felds_output_join(path, sizeof path, dir, "loadcell_spectrum.png", err)) == FELDS_OK)
        st = felds_plot_write(&spectrum, path, err);
    free(rows), free(f);
    if (st == FELDS_OK && a->after_release.found)
        st = envelope_figure(rec, a, &a->after_release, dir, err);
    return st;
}

static int analyse(int argc, char **argv)
{
    static const struct option options[] = {{"experiment", required_argument, NULL, OPT_EXPERIMENT},
                                            {"rate", required_argument, NULL, OPT_RATE},
                                            {"decimal-comma", no_argument, NULL, OPT_COMMA},
                                            {"window", required_argument, NULL, OPT_WINDOW},
                                            {"taper", required_argument, NULL, OPT_TAPER},
                                            {"zero-pad", required_argument, NULL, OPT_PAD},
                                            {"segment", required_argument, NULL, OPT_SEGMENT},
                                            CLI_COMMON_OPTIONS,
                                            {0, 0, 0, 0}};
    struct cli_common co = {0};
    struct felds_loadcell_options opt;
    felds_loadcell_options_default(&opt);
    struct felds_loadcell_read_options ro = {-1, 0};
    const char *experiment = NULL;
    int c, code, bad = 0;
    cli_options_begin();
    while ((code = cli_next_option(argc, argv, options, &cli_loadcell_command, &co, &c)) ==
           CLI_OPTION) {
        if (c == OPT_EXPERIMENT)
            experiment = optarg;
        else if (c == OPT_RATE)
            bad = cli_quantity("rate", optarg, "Hz", &ro.rate) ||
                  (!(ro.rate > 0) && cli_usage(&cli_loadcell_command, "--rate must be > 0"));
        else if (c == OPT_COMMA)
            ro.decimal_comma = 1;
        else if (c == OPT_WINDOW)
            bad = cli_window(&cli_loadcell_command, optarg, opt.window);
        else if (c == OPT_TAPER)
            bad = !(opt.window_type = felds_window_by_name(optarg)) &&
                  cli_usage(&cli_loadcell_command, "--taper: rectangular, hann or flattop");
        else if (c == OPT_PAD)
            bad = cli_count("zero-pad", optarg, &opt.zero_pad) ||
                  (opt.zero_pad > 64 && cli_usage(&cli_loadcell_command, "--zero-pad: at most 64"));
        else
            bad = cli_quantity("segment", optarg, "s", &opt.segment) ||
                  (!(opt.segment > 0) &&
                   cli_usage(&cli_loadcell_command, "--segment must be > 0"));
        if (bad)
            return 2;
    }
    if (code != CLI_DONE)
        return code;
    if (optind != argc - 1)
        return cli_usage(&cli_loadcell_command, "loadcell analyse needs one RECORDING");
    const char *file = argv[optind];
    static struct felds_config cfg;
    if ((code = cli_load_experiment(experiment, NULL, &co, &cfg)) != 0)
        return code;
    opt.probe_mass = cfg.probe.mass;
    opt.cell_stiffness = cfg.sec.load_cells.stiffness;
    struct felds_error err;
    felds_error_clear(&err);
    struct felds_cell_chain chain;
    struct felds_loadcell_recording rec;
    int st = felds_cell_chain_from_config(&cfg, &chain, &err);
    if (st == FELDS_OK)
        st = felds_loadcell_read(file, &ro, &rec, &err);
    if (st != FELDS_OK)
        return cli_report(&err);
    struct felds_loadcell_analysis a;
    int analysed = 0;
    st = felds_loadcell_to_newtons(&rec, chain.full_scale / cfg.load_cells.amplifier_range, &err);
    if (st == FELDS_OK && (st = felds_loadcell_analyse(&rec, &opt, &a, &err)) == FELDS_OK)
        analysed = 1;
    code = 0;
    if (st == FELDS_OK && co.out_dir && (code = cli_make_out_dir(co.out_dir)) == 0)
        st = write_files(&rec, &a, co.out_dir, &err);
    if (st == FELDS_OK && code == 0) {
        if (co.json)
            print_json(&a);
        else
            print_text(&a);
    }
    if (analysed)
        felds_loadcell_analysis_free(&a);
    felds_loadcell_recording_free(&rec);
    if (st != FELDS_OK) {
        if (!err.source[0])
            felds_error_locate(&err, file, 0, NULL);
        return cli_report(&err);
    }
    return code;
}

static int run(int argc, char **argv)
{
    static const struct cli_subcommand subs[] = {{"analyse", analyse}};
    return cli_dispatch(&cli_loadcell_command, subs, 1, argc, argv);
}
