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
    "impact is at 4.3 s (Fig. 4.4). Writes sec_drop.csv (t_s, cell_force_N,\n"
    "deflection_percent, recorded_V, recorded_g) and sec_drop.png. JSON: {preload,\n"
    "peak_cell_force, peak_deflection_percent, damping_time, bounce_gap, t_impact,\n"
    "impact_speed, holding_force (null without an impact), resolution_g, frequencies_hz,\n"
    "damping_ratios (with the docked probe), files}.\n\n"
    "modes:\n"
    "The SEC's lumped model (thesis §3.1, eq. 3.4, Fig. 3.1: the plate on the load cells, the\n"
    "magnet on the dampers): natural frequencies and damping ratios, ascending, of the SEC\n"
    "alone or with the docked probe added to the magnet; and the force in the load cells per\n"
    "unit force on the magnet from 0 to 300 Hz (like Fig. 3.6): sec_frf.csv (f_Hz,\n"
    "magnitude, phase_rad) and sec_frf.png in DIR (default felds-out). With the cells' and\n"
    "dampers' radii (sec.load_cells.radius, sec.dampers.radius) also the rocking of the plate\n"
    "and the magnet as rigid bodies about a horizontal axis (§5.3), each mode twice.\n"
    "JSON: {\"frequencies_hz\":[...],\"damping_ratios\":[...],\"rocking_frequencies_hz\":[...]\n"
    "(null without the radii),\"rocking_damping_ratios\":[...],\"files\":[...]}. docs/sec.md.\n";

const struct cli_command cli_sec_command = {"sec", run, "modes and response of the SEC target",
                                            help_text};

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
    /* the rocking, when the experiment says where the cells and dampers stand */
    struct felds_sec_model rock;
    double rfreq[FELDS_SEC_MAX_DOF], rxi[FELDS_SEC_MAX_DOF];
    struct felds_error rerr;
    int rocking = felds_sec_rocking_from_config(&cfg, with_probe, &rock, &rerr) == FELDS_OK &&
                  felds_sec_modes(&rock, rfreq, rxi, &rerr) == FELDS_OK;
    if (co.json) {
        struct json j;
        json_init(&j, stdout);
        json_object_begin(&j, NULL);
        json_numbers(&j, "frequencies_hz", freq, m.n);
        json_numbers(&j, "damping_ratios", xi, m.n);
        if (rocking) {
            json_numbers(&j, "rocking_frequencies_hz", rfreq, rock.n);
            json_numbers(&j, "rocking_damping_ratios", rxi, rock.n);
        } else {
            json_null(&j, "rocking_frequencies_hz");
            json_null(&j, "rocking_damping_ratios");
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
    for (int i = 0; rocking && i < rock.n; i++)
        printf("rocking %d: %6.3f Hz, damping ratio %.4f (twice: about any horizontal axis)\n",
               i + 1, rfreq[i], rxi[i]);
    printf("wrote:\n  %s\n  %s\n", csv, fig);
    return 0;
}

/* ---- simulate ---------------------------------------------------------------------------- */

struct recording {
    const struct felds_config *cfg;
    struct felds_cell_chain chain;
    double (*rows)[5];
    double *t, *f;
    int n, cap;
};

static void record(double t, double force, void *user)
{
    struct recording *r = user;
    if (r->n >= r->cap)
        return;
    double v = felds_cell_record(r->cfg, &r->chain, force);
    double *row = r->rows[r->n];
    row[0] = t, row[1] = force;
    row[2] = 100.0 * force / r->chain.full_scale;
    row[3] = v;
    row[4] = 1e3 * v / r->cfg->load_cells.amplifier_range * r->cfg->sec.load_cells.capacity;
    r->t[r->n] = t, r->f[r->n] = force;
    r->n++;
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
    static double(*rows)[5], *ts, *fs;
    free(rows), free(ts), free(fs);
    rows = malloc(sizeof *rows * (size_t)rec.cap);
    ts = malloc(sizeof *ts * (size_t)rec.cap), fs = malloc(sizeof *fs * (size_t)rec.cap);
    rec.rows = rows, rec.t = ts, rec.f = fs;
    struct felds_sec_result res;
    int st = rows && ts && fs ? felds_cell_chain_from_config(&cfg, &rec.chain, &err)
                              : felds_error_set(&err, FELDS_ERR_NOMEM, "out of memory");
    if (st == FELDS_OK)
        st = felds_sec_simulate(&cfg, &drop, record, &rec, &res, &err);
    char csv[FELDS_PATH_MAX], fig[FELDS_PATH_MAX], name[32];
    snprintf(name, sizeof name, "sec_drop.%s", format);
    static const char *const cols[] = {"t_s", "cell_force_N", "deflection_percent", "recorded_V",
                                       "recorded_g"};
    struct felds_plot_series s = {ts, fs, rec.n, "one load cell", 0};
    int arrives = !isnan(drop.t_impact);
    double marks[3] = {drop.t_release, arrives ? drop.t_impact : drop.t_end, drop.t_end};
    struct felds_plot plot = {
        .title = arrives ? "Load-cell force through the drop (release, impact, end)"
                         : "Load-cell force through the drop (release, end; no impact)",
        .xlabel = "time (s)",
        .ylabel = "force on one cell (N)",
        .series = &s,
        .nseries = 1,
        .markers = marks,
        .nmarkers = arrives ? 3 : 2};
    if (st == FELDS_OK && (code = cli_make_out_dir(co.out_dir)) != 0)
        return code;
    if (st == FELDS_OK && (felds_output_join(csv, sizeof csv, co.out_dir, "sec_drop.csv", &err) ||
                           felds_output_join(fig, sizeof fig, co.out_dir, name, &err) ||
                           felds_csv_write(csv, cols, 5, rec.n, &rows[0][0], &err) ||
                           felds_plot_write(&plot, fig, &err)))
        st = err.status;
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
    printf("recorded with a step of %.3f g\nwrote:\n  %s\n  %s\n", 1e3 * rec.chain.resolution, csv,
           fig);
    return 0;
}

static int run(int argc, char **argv)
{
    static const struct cli_subcommand subs[] = {{"modes", modes}, {"simulate", simulate}};
    return cli_dispatch(&cli_sec_command, subs, 2, argc, argv);
}
