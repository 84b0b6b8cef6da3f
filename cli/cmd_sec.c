/* felds CLI — `felds sec modes`: the SEC target's modes and frequency response. */
#include "cli.h"
#include "json.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static int run(int argc, char **argv);

static const char help_text[] =
    "usage: felds sec modes [FILE] [--with-probe] [--out DIR] [--format png|svg|pdf] [--json]\n"
    "       felds sec simulate [FILE] [--drop NAME] [--impact-speed V] [--holding-force F]\n"
    "                          [--out DIR] [--format F] [--json]\n\n"
    "simulate: the whole drop as the load cells see it (§3.1.3, Fig. 3.5, Fig. 4.4): 1 g\n"
    "preload, release into microgravity at 2.0 s, the probe's impact, the end of\n"
    "microgravity (release + environment.duration) and 0.3 s of the 50 g deceleration, the\n"
    "cells on their end stops. The impact comes from the experiment's flight (felds fly, with\n"
    "the drop's values), launched at the release: its first contact's time and speed, none\n"
    "when the probe never arrives; the magnet's pull on the docked probe is the flight's force\n"
    "at a 1 mm gap. With both --impact-speed and --holding-force no flight is flown and the\n"
    "impact is at 4.3 s (Fig. 4.4). With the cells' and dampers' radii the SEC also rocks:\n"
    "started by a magnet off the axis (sec.magnet_offset) at the release and by an impact off\n"
    "the axis. Writes sec_drop.csv (t_s, cell_force_N, deflection_percent, recorded_V,\n"
    "recorded_g of cell 1, then cell_2_force_N, ...) and sec_drop.png. JSON: {preload,\n"
    "peak_cell_force, peak_deflection_percent, damping_time, bounce_gap, t_impact,\n"
    "impact_speed, holding_force (null without an impact), resolution_g,\n"
    "rocking_frequencies_hz (docked), rocking_release_hz, rocking_impact_hz (found in the\n"
    "cells), cells:[{angle_deg, peak_force, rocking_amplitude_release,\n"
    "rocking_phase_release_deg, rocking_amplitude_impact, rocking_phase_impact_deg}],\n"
    "frequencies_hz, damping_ratios (axial, with the docked probe), files}.\n\n"
    "modes:\n"
    "The SEC's lumped model (thesis §3.1, eq. 3.4, Fig. 3.1: the plate on the load cells, the\n"
    "magnet on the dampers): natural frequencies and damping ratios, ascending, of the SEC\n"
    "alone or with the docked probe added to the magnet; and the force in the load cells per\n"
    "unit force on the magnet from 0 to 300 Hz (like Fig. 3.6): sec_frf.csv (f_Hz,\n"
    "magnitude, phase_rad) and sec_frf.png in DIR (default felds-out). With the cells' and\n"
    "dampers' radii (sec.load_cells.radius, sec.dampers.radius) also the six modes of the\n"
    "plate and the magnet as rigid bodies that heave and tilt (§5.3), the magnet's centre of\n"
    "mass sec.magnet_offset off the axis; the rocking modes are those that are mostly tilt.\n"
    "JSON: {\"frequencies_hz\":[...],\"damping_ratios\":[...],\"rocking_frequencies_hz\":[...],\n"
    "\"rocking_damping_ratios\":[...],\"body_frequencies_hz\":[6],\"body_damping_ratios\":[6],\n"
    "\"body_tilt_shares\":[6] (each null without the radii),\"files\":[...]}. docs/sec.md.\n";

const struct cli_command cli_sec_command = {"sec", run, "modes and response of the SEC target",
                                            help_text};

/* A mode is the SEC's rocking when tilt carries most of its kinetic energy. */
#define ROCKING 0.5

enum {
    OPT_PROBE = OPT_FIRST_COMMAND_OPTION,
    OPT_FORMAT,
    OPT_DROP,
    OPT_SPEED,
    OPT_HOLD,
    FRF_POINTS = 601
};

static int modes(int argc, char **argv)
{
    static const struct option options[] = {{"with-probe", no_argument, NULL, OPT_PROBE},
                                            {"format", required_argument, NULL, OPT_FORMAT},
                                            CLI_COMMON_OPTIONS,
                                            {0, 0, 0, 0}};
    struct cli_common co = {.out_dir = "felds-out"};
    const char *format = "png";
    int with_probe = 0, c, code;
    cli_options_begin();
    while ((code = cli_next_option(argc, argv, options, &cli_sec_command, &co, &c)) == CLI_OPTION) {
        if (c == OPT_PROBE) {
            with_probe = 1;
        } else {
            format = optarg;
        }
    }
    if (code != CLI_DONE)
        return code;
    if (cli_check_format(&cli_sec_command, format))
        return 2;
    const char *file;
    if (cli_experiment_argument(&cli_sec_command, argc, argv, &file))
        return 2;
    struct felds_config cfg;
    if ((code = cli_load_experiment(file, NULL, &co, &cfg)) != 0)
        return code;
    struct felds_sec_model m;
    struct felds_error err;
    felds_error_clear(&err);
    double freq[FELDS_SEC_MAX_DOF], xi[FELDS_SEC_MAX_DOF];
    if (felds_sec_model_from_config(&cfg, with_probe, &m, &err) != FELDS_OK ||
        felds_sec_modes(&m, freq, xi, &err) != FELDS_OK)
        return cli_report(&err);
    static double rows[FRF_POINTS][3], f[FRF_POINTS], mag[FRF_POINTS];
    for (int i = 0; i < FRF_POINTS; i++) {
        rows[i][0] = f[i] = 0.5 * i;
        felds_sec_transmissibility(&m, 1, f[i], &rows[i][1], &rows[i][2]);
        mag[i] = rows[i][1];
    }
    char csv[FELDS_PATH_MAX], fig[FELDS_PATH_MAX], name[32];
    snprintf(name, sizeof name, "sec_frf.%s", format);
    if ((code = cli_make_out_dir(co.out_dir)) != 0)
        return code;
    static const char *const cols[] = {"f_Hz", "magnitude", "phase_rad"};
    struct felds_plot_series s = {f, mag, FRF_POINTS,
                                  with_probe ? "SEC with the docked probe" : "SEC alone", 0};
    struct felds_plot plot = {.title = "Load-cell force per unit force on the magnet",
                              .xlabel = "frequency (Hz)",
                              .ylabel = "|F_cells / F|",
                              .series = &s,
                              .nseries = 1,
                              .markers = freq,
                              .nmarkers = m.n,
                              .logy = 1};
    if (felds_output_join(csv, sizeof csv, co.out_dir, "sec_frf.csv", &err) ||
        felds_output_join(fig, sizeof fig, co.out_dir, name, &err) ||
        felds_csv_write(csv, cols, 3, FRF_POINTS, &rows[0][0], &err) ||
        felds_plot_write(&plot, fig, &err))
        return cli_report(&err);
    /* the two rigid bodies, when the experiment says where the cells and dampers stand: the
     * docked probe on the axis */
    static const double on_axis[2] = {0, 0};
    struct felds_sec_body body;
    double bfreq[FELDS_SEC_BODY_DOF], bxi[FELDS_SEC_BODY_DOF], tilt[FELDS_SEC_BODY_DOF];
    double rfreq[FELDS_SEC_BODY_DOF], rxi[FELDS_SEC_BODY_DOF];
    int nrock = 0;
    struct felds_error berr;
    int bodies = felds_sec_body_from_config(&cfg, with_probe, on_axis, &body, &berr) == FELDS_OK &&
                 felds_sec_body_modes(&body, bfreq, bxi, tilt, &berr) == FELDS_OK;
    for (int i = 0; bodies && i < FELDS_SEC_BODY_DOF; i++)
        if (tilt[i] > ROCKING)
            rfreq[nrock] = bfreq[i], rxi[nrock++] = bxi[i];
    if (co.json) {
        struct json j;
        json_init(&j, stdout);
        json_object_begin(&j, NULL);
        json_numbers(&j, "frequencies_hz", freq, m.n);
        json_numbers(&j, "damping_ratios", xi, m.n);
        if (bodies) {
            json_numbers(&j, "rocking_frequencies_hz", rfreq, nrock);
            json_numbers(&j, "rocking_damping_ratios", rxi, nrock);
            json_numbers(&j, "body_frequencies_hz", bfreq, FELDS_SEC_BODY_DOF);
            json_numbers(&j, "body_damping_ratios", bxi, FELDS_SEC_BODY_DOF);
            json_numbers(&j, "body_tilt_shares", tilt, FELDS_SEC_BODY_DOF);
        } else {
            static const char *const none[] = {"rocking_frequencies_hz", "rocking_damping_ratios",
                                               "body_frequencies_hz", "body_damping_ratios",
                                               "body_tilt_shares"};
            for (int i = 0; i < 5; i++)
                json_null(&j, none[i]);
        }
        json_array_begin(&j, "files");
        json_string(&j, NULL, csv);
        json_string(&j, NULL, fig);
        json_array_end(&j);
        json_object_end(&j);
        return 0;
    }
    for (int i = 0; i < m.n; i++)
        printf("mode %d: %8.3f Hz, damping ratio %.4f\n", i + 1, freq[i], xi[i]);
    if (bodies)
        printf("as two rigid bodies that also tilt (the magnet %.1f mm off the axis):\n",
               1e3 * hypot(cfg.sec.magnet_offset[0], cfg.sec.magnet_offset[1]));
    for (int i = 0; bodies && i < FELDS_SEC_BODY_DOF; i++)
        printf("  %8.3f Hz, damping ratio %.4f, %s (%.0f %% tilt)\n", bfreq[i], bxi[i],
               tilt[i] > ROCKING ? "rocking" : "heave", 100 * tilt[i]);
    printf("wrote:\n  %s\n  %s\n", csv, fig);
    return 0;
}

/* ---- simulate ---------------------------------------------------------------------------- */

struct recording {
    const struct felds_config *cfg;
    struct felds_cell_chain chain;
    double *rows;  /* ncols a sample: cell 1's five columns, then the other cells' forces */
    double *t, *f; /* f: `cells` forces a sample */
    int n, cap, cells, ncols;
};

static void record(double t, const double *force, int cells, void *user)
{
    struct recording *r = user;
    if (r->n >= r->cap)
        return;
    double v = felds_cell_record(r->cfg, &r->chain, force[0]);
    double *row = r->rows + (size_t)r->n * r->ncols;
    row[0] = t, row[1] = force[0];
    row[2] = 100.0 * force[0] / r->chain.full_scale;
    row[3] = v;
    row[4] = 1e3 * v / r->cfg->load_cells.amplifier_range * r->cfg->sec.load_cells.capacity;
    r->t[r->n] = t;
    for (int k = 0; k < r->cells; k++) {
        double fk = k < cells ? force[k] : NAN;
        r->f[(size_t)r->n * r->cells + k] = fk;
        if (k > 0)
            row[4 + k] = fk;
    }
    r->n++;
}

/* Each cell's rocking over [t0, t1): its force less the cells' mean (which is the heave
 * alone, the cells being evenly spaced). The frequency is the most prominent peak of the
 * most rocking cell's spectrum near one of the model's rocking modes (a magnet off the axis
 * tilts in the heave too, so the heave's frequency is there as well); each cell's
 * rocking as its largest value and its phase there, from the first rocking cell's (degrees
 * in (-180, 180]).
 * NaN where the window is too short, and the phase NaN where the amplitude is rounding
 * against `scale` (N). */
struct cell_rocking {
    double frequency;
    double amplitude[FELDS_SEC_MAX_CELLS], phase_deg[FELDS_SEC_MAX_CELLS];
};

static void rocking_of_cells(const struct recording *r, double rate, double t0, double t1,
                             const double *modes, int nmodes, double scale,
                             struct cell_rocking *out)
{
    long i0 = 0, i1;
    while (i0 < r->n && r->t[i0] < t0)
        i0++;
    for (i1 = i0; i1 < r->n && r->t[i1] < t1;)
        i1++;
    out->frequency = NAN;
    for (int k = 0; k < r->cells; k++)
        out->amplitude[k] = out->phase_deg[k] = NAN;
    long n = i1 - i0;
    if (!(t1 > t0) || n < (long)(0.2 * rate) || r->cells < 3)
        return;
    double *x = malloc(sizeof(double) * (size_t)n * r->cells); /* cell by cell */
    if (!x)
        return;
    int most = 0;
    for (int k = 0; k < r->cells; k++) {
        for (long i = 0; i < n; i++) {
            const double *fi = r->f + (size_t)(i0 + i) * r->cells;
            double mean = 0;
            for (int j = 0; j < r->cells; j++)
                mean += fi[j] / r->cells;
            x[k * n + i] = fi[k] - mean;
        }
        out->amplitude[k] = 0;
        for (long i = 0; i < n; i++) /* a tone's amplitude would be the decayed middle's */
            out->amplitude[k] = fmax(out->amplitude[k], fabs(x[k * n + i]));
        most = out->amplitude[k] > out->amplitude[most] ? k : most;
    }
    struct felds_spectrum sp;
    struct felds_spectrum_options so = {felds_window_hann, 0, 0, 4};
    struct felds_peak peaks[8];
    if (out->amplitude[most] > 1e-9 * scale &&
        felds_spectrum_compute(x + most * n, n, 1, rate, &so, &sp, NULL) == FELDS_OK) {
        int np = felds_spectrum_peaks(&sp, 2, 0.5 * rate, 6, peaks, 8);
        double near = fmax(1.0, 3 * sp.resolution);
        for (int p = 0; p < np && isnan(out->frequency); p++) /* most prominent first */
            for (int m = 0; m < nmodes; m++)
                if (fabs(peaks[p].frequency - modes[m]) < near)
                    out->frequency = peaks[p].frequency;
        felds_spectrum_free(&sp);
    }
    double first = NAN; /* the first rocking cell's phase */
    for (int k = 0; k < r->cells && !isnan(out->frequency); k++) {
        double phase, amplitude;
        if (!(out->amplitude[k] > 1e-9 * scale))
            continue;
        felds_tone(x + k * n, n, 1, rate, out->frequency, NULL, &amplitude, &phase);
        if (isnan(first))
            first = phase;
        out->phase_deg[k] = remainder(phase - first, 2 * FELDS_PI) * 180 / FELDS_PI;
    }
    free(x);
}

/* The SEC's rocking modes (tilt more than half their energy), alone or with the probe
 * docked at `at`, ascending; 0 without tilt. */
static int rocking_frequencies(const struct felds_config *cfg, int docked, const double at[2],
                               double *out)
{
    struct felds_sec_body body;
    struct felds_error err;
    double freq[FELDS_SEC_BODY_DOF], xi[FELDS_SEC_BODY_DOF], tilt[FELDS_SEC_BODY_DOF];
    if (felds_sec_body_from_config(cfg, docked, at, &body, &err) != FELDS_OK ||
        felds_sec_body_modes(&body, freq, xi, tilt, &err) != FELDS_OK)
        return 0;
    int n = 0;
    for (int i = 0; i < FELDS_SEC_BODY_DOF; i++)
        if (tilt[i] > ROCKING)
            out[n++] = freq[i];
    return n;
}

/* The impact speed from the experiment's flight (felds fly), and the pull at a 1 mm gap.
 * A flight without contact leaves the speed 0: no probe arrives. */
static int simulate(int argc, char **argv)
{
    static const struct option options[] = {{"drop", required_argument, NULL, OPT_DROP},
                                            {"impact-speed", required_argument, NULL, OPT_SPEED},
                                            {"holding-force", required_argument, NULL, OPT_HOLD},
                                            {"format", required_argument, NULL, OPT_FORMAT},
                                            CLI_COMMON_OPTIONS,
                                            {0, 0, 0, 0}};
    struct cli_common co = {.out_dir = "felds-out"};
    const char *format = "png", *drop_name = NULL, *speed_text = NULL, *hold_text = NULL;
    int c, code;
    cli_options_begin();
    while ((code = cli_next_option(argc, argv, options, &cli_sec_command, &co, &c)) == CLI_OPTION) {
        if (c == OPT_DROP) {
            drop_name = optarg;
        } else if (c == OPT_SPEED) {
            speed_text = optarg;
        } else if (c == OPT_HOLD) {
            hold_text = optarg;
        } else {
            format = optarg;
        }
    }
    if (code != CLI_DONE)
        return code;
    if (cli_check_format(&cli_sec_command, format))
        return 2;
    const char *file;
    if (cli_experiment_argument(&cli_sec_command, argc, argv, &file))
        return 2;
    static struct felds_config cfg;
    if ((code = cli_load_experiment(file, drop_name, &co, &cfg)) != 0)
        return code;
    struct felds_sec_drop drop;
    struct felds_error err;
    felds_error_clear(&err);
    const struct felds_drop *d = drop_name ? felds_config_find_drop(&cfg, drop_name) : NULL;
    if (felds_sec_drop_for(&cfg, d, &drop, &err) != FELDS_OK)
        return cli_report(&err);
    if ((speed_text && cli_quantity("impact-speed", speed_text, "m/s", &drop.impact_speed)) ||
        (hold_text && cli_quantity("holding-force", hold_text, "N", &drop.holding_force)))
        return 2;
    if ((isnan(drop.impact_speed) || isnan(drop.holding_force)) &&
        felds_sec_impact_from_flight(&cfg, &drop, &err) != FELDS_OK)
        return cli_report(&err);
    static struct recording rec;
    rec.cfg = &cfg;
    rec.n = 0;
    rec.cap = (int)((drop.t_end + drop.deceleration_time) * drop.sample_rate) + 2;
    rec.cells = cfg.sec.load_cells.count < 1                     ? 1
                : cfg.sec.load_cells.count > FELDS_SEC_MAX_CELLS ? FELDS_SEC_MAX_CELLS
                                                                  : cfg.sec.load_cells.count;
    rec.ncols = 4 + rec.cells;
    free(rec.rows), free(rec.t), free(rec.f);
    rec.rows = malloc(sizeof(double) * rec.ncols * (size_t)rec.cap);
    rec.t = malloc(sizeof(double) * (size_t)rec.cap);
    rec.f = malloc(sizeof(double) * rec.cells * (size_t)rec.cap);
    struct felds_sec_result res;
    int st = rec.rows && rec.t && rec.f ? felds_cell_chain_from_config(&cfg, &rec.chain, &err)
                                        : felds_error_set(&err, FELDS_ERR_NOMEM, "out of memory");
    if (st == FELDS_OK)
        st = felds_sec_simulate(&cfg, &drop, record, &rec, &res, &err);
    char csv[FELDS_PATH_MAX], fig[FELDS_PATH_MAX], name[32];
    snprintf(name, sizeof name, "sec_drop.%s", format);
    /* cell 1's columns as before there were more, then cell_K_force_N for the others */
    static char names[FELDS_SEC_MAX_CELLS][24];
    const char *cols[4 + FELDS_SEC_MAX_CELLS] = {"t_s", "cell_force_N", "deflection_percent",
                                                 "recorded_V", "recorded_g"};
    for (int k = 1; k < rec.cells; k++) {
        snprintf(names[k], sizeof names[k], "cell_%d_force_N", k + 1);
        cols[4 + k] = names[k];
    }
    enum { PLOTTED = 6 };
    struct felds_plot_series series[PLOTTED];
    static double *cell_series[PLOTTED];
    static char labels[PLOTTED][16];
    int plotted = rec.cells < PLOTTED ? rec.cells : PLOTTED;
    for (int k = 0; k < plotted; k++) {
        free(cell_series[k]);
        cell_series[k] = malloc(sizeof(double) * (size_t)(rec.n > 0 ? rec.n : 1));
        if (!cell_series[k]) {
            felds_error_set(&err, FELDS_ERR_NOMEM, "out of memory");
            return cli_report(&err);
        }
        for (int i = 0; i < rec.n; i++)
            cell_series[k][i] = rec.f[(size_t)i * rec.cells + k];
        snprintf(labels[k], sizeof labels[k], "cell %d", k + 1);
        series[k] = (struct felds_plot_series){rec.t, cell_series[k], rec.n, labels[k], 0};
    }
    int arrives = !isnan(drop.t_impact);
    double marks[3] = {drop.t_release, arrives ? drop.t_impact : drop.t_end, drop.t_end};
    struct felds_plot plot = {
        .title = arrives ? "Load-cell forces through the drop (release, impact, end)"
                         : "Load-cell forces through the drop (release, end; no impact)",
        .xlabel = "time (s)",
        .ylabel = "force on a cell (N)",
        .series = series,
        .nseries = plotted,
        .markers = marks,
        .nmarkers = arrives ? 3 : 2};
    if (st == FELDS_OK && (code = cli_make_out_dir(co.out_dir)) != 0)
        return code;
    if (st == FELDS_OK && (felds_output_join(csv, sizeof csv, co.out_dir, "sec_drop.csv", &err) ||
                           felds_output_join(fig, sizeof fig, co.out_dir, name, &err) ||
                           felds_csv_write(csv, cols, rec.ncols, rec.n, rec.rows, &err) ||
                           felds_plot_write(&plot, fig, &err)))
        st = err.status;
    /* the rocking and its pattern over the cells, after the release and after the impact,
     * below the second heave mode */
    double rock_all[FELDS_SEC_BODY_DOF], alone[FELDS_SEC_BODY_DOF], modes[4];
    int nrock = rocking_frequencies(&cfg, 1, drop.impact_at, rock_all);
    int nalone = rocking_frequencies(&cfg, 0, drop.impact_at, alone);
    /* the lower pair, the magnet's on the dampers, alone and (bouncing, the probe is on the
     * magnet only now and then) docked: the plate's on the cells is far above */
    int nmodes = nalone < 2 ? nalone : 2, ndocked = nrock < 2 ? nrock : 2;
    memcpy(modes, alone, sizeof(double) * (size_t)nmodes);
    memcpy(modes + nmodes, rock_all, sizeof(double) * (size_t)ndocked);
    double t_quiet = arrives ? drop.t_impact : drop.t_end;
    static struct cell_rocking after_release, after_impact;
    rocking_of_cells(&rec, drop.sample_rate, drop.t_release, t_quiet, modes, nmodes, res.preload,
                     &after_release);
    rocking_of_cells(&rec, drop.sample_rate, arrives ? drop.t_impact : NAN,
                     fmin(drop.t_end, drop.t_impact + 1.5), modes, nmodes + ndocked, res.preload,
                     &after_impact);
    if (st != FELDS_OK)
        return cli_report(&err);
    if (co.json) {
        struct json j;
        json_init(&j, stdout);
        json_object_begin(&j, NULL);
        json_number(&j, "preload", res.preload);
        json_number(&j, "peak_cell_force", res.peak_cell_force);
        json_number(&j, "peak_deflection_percent", 100 * res.peak_deflection);
        json_number(&j, "damping_time", res.damping_time);
        json_number(&j, "bounce_gap", res.bounce_gap);
        json_number(&j, "t_impact", drop.t_impact);
        json_number(&j, "impact_speed", arrives ? drop.impact_speed : NAN);
        json_number(&j, "holding_force", arrives ? drop.holding_force : NAN);
        json_number(&j, "resolution_g", 1e3 * rec.chain.resolution);
        if (nrock)
            json_numbers(&j, "rocking_frequencies_hz", rock_all, nrock);
        else
            json_null(&j, "rocking_frequencies_hz");
        json_number(&j, "rocking_release_hz", after_release.frequency);
        json_number(&j, "rocking_impact_hz", after_impact.frequency);
        json_array_begin(&j, "cells");
        for (int k = 0; k < rec.cells; k++) {
            double peak = 0;
            for (int i = 0; i < rec.n; i++)
                if (rec.t[i] >= drop.t_release && rec.t[i] < drop.t_end)
                    peak = fmax(peak, fabs(rec.f[(size_t)i * rec.cells + k]));
            json_object_begin(&j, NULL);
            json_number(&j, "angle_deg", 360.0 * k / rec.cells);
            json_number(&j, "peak_force", peak);
            json_number(&j, "rocking_amplitude_release", after_release.amplitude[k]);
            json_number(&j, "rocking_phase_release_deg", after_release.phase_deg[k]);
            json_number(&j, "rocking_amplitude_impact", after_impact.amplitude[k]);
            json_number(&j, "rocking_phase_impact_deg", after_impact.phase_deg[k]);
            json_object_end(&j);
        }
        json_array_end(&j);
        struct felds_sec_model m;
        double freq[FELDS_SEC_MAX_DOF], xi[FELDS_SEC_MAX_DOF];
        if (felds_sec_model_from_config(&cfg, 1, &m, &err) == FELDS_OK &&
            felds_sec_modes(&m, freq, xi, &err) == FELDS_OK) {
            json_numbers(&j, "frequencies_hz", freq, m.n); /* with the docked probe */
            json_numbers(&j, "damping_ratios", xi, m.n);
        }
        json_array_begin(&j, "files");
        json_string(&j, NULL, csv);
        json_string(&j, NULL, fig);
        json_array_end(&j);
        json_object_end(&j);
        return 0;
    }
    printf("preload %.3f N per cell in 1 g; after release the largest force is %.3f N (%.1f %% of "
           "full scale)\n",
           res.preload, res.peak_cell_force, 100 * res.peak_deflection);
    printf("the release oscillation decays below 5 %% in %.3f s; ", res.damping_time);
    if (arrives)
        printf("impact at %.3f s, %.3f m/s, pull %.3f N%s\n", drop.t_impact, drop.impact_speed,
               drop.holding_force,
               res.bounce_gap > 0 ? "" : " (the probe sticks: no sec.contact given)");
    else
        printf("no probe arrives (its flight makes no contact)\n");
    if (res.bounce_gap > 0)
        printf("the probe bounced up to %.2f mm off the face\n", 1e3 * res.bounce_gap);
    for (int w = 0; w < 2; w++) {
        const struct cell_rocking *r = w ? &after_impact : &after_release;
        if (isnan(r->frequency))
            continue;
        printf("rocking after the %s at %.2f Hz, cell by cell (N, degrees from the first):",
               w ? "impact" : "release", r->frequency);
        for (int k = 0; k < rec.cells; k++)
            if (isnan(r->phase_deg[k]))
                printf(" %.2g", r->amplitude[k]);
            else
                printf(" %.2g@%.0f", r->amplitude[k], r->phase_deg[k]);
        printf("\n");
    }
    printf("recorded with a step of %.3f g\nwrote:\n  %s\n  %s\n", 1e3 * rec.chain.resolution, csv,
           fig);
    return 0;
}

static int run(int argc, char **argv)
{
    static const struct cli_subcommand subs[] = {{"modes", modes}, {"simulate", simulate}};
    return cli_dispatch(&cli_sec_command, subs, 2, argc, argv);
}
