/* felds CLI — `felds sec modes`: the SEC target's modes and frequency response. */
#include "cli.h"
#include "json.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

static int run(int argc, char **argv);

static const char help_text[] =
    "usage: felds sec modes [FILE] [--with-probe] [--out DIR] [--format png|svg|pdf] [--json]\n\n"
    "The SEC's lumped model (thesis §3.1, eq. 3.4, Fig. 3.1: the plate on the load cells, the\n"
    "magnet on the dampers): natural frequencies and damping ratios, ascending, of the SEC\n"
    "alone or with the docked probe added to the magnet; and the force in the load cells per\n"
    "unit force on the magnet from 0 to 300 Hz (like Fig. 3.6): sec_frf.csv (f_Hz,\n"
    "magnitude, phase_rad) and sec_frf.png in DIR (default felds-out).\n"
    "JSON: {\"frequencies_hz\":[...],\"damping_ratios\":[...],\"files\":[...]}. docs/sec.md.\n";

const struct cli_command cli_sec_command = {"sec", run, "modes and response of the SEC target",
                                            help_text};

enum { OPT_PROBE = OPT_FIRST_COMMAND_OPTION, OPT_FORMAT, FRF_POINTS = 601 };

static int modes(int argc, char **argv)
{
    static const struct option options[] = {{"with-probe", no_argument, NULL, OPT_PROBE},
                                            {"format", required_argument, NULL, OPT_FORMAT},
                                            CLI_COMMON_OPTIONS,
                                            {0, 0, 0, 0}};
    struct cli_common co = {.out_dir = "felds-out"};
    const char *format = "png";
    int with_probe = 0, c, code;
    optind = 1;
    opterr = 0;
    while ((c = getopt_long(argc, argv, "", options, NULL)) != -1) {
        if (c == '?')
            return cli_bad_option(&cli_sec_command, argv);
        if (cli_common_option(&co, c, optarg, &cli_sec_command, &code)) {
            if (code >= 0)
                return code;
        } else if (c == OPT_PROBE) {
            with_probe = 1;
        } else {
            format = optarg;
        }
    }
    if (strcmp(format, "png") && strcmp(format, "svg") && strcmp(format, "pdf"))
        return cli_usage(&cli_sec_command, "--format must be png, svg or pdf");
    const char *file = optind < argc ? argv[optind++] : NULL;
    if (optind < argc)
        return cli_usage(&cli_sec_command, "unexpected argument '%s'", argv[optind]);
    struct felds_config cfg;
    if ((code = cli_load_experiment(file, &co, &cfg)) != 0)
        return code;
    struct felds_sec_model m;
    struct felds_error err;
    felds_error_clear(&err);
    double freq[FELDS_SEC_MAX_DOF], xi[FELDS_SEC_MAX_DOF];
    if (felds_sec_model_build(&cfg, with_probe, &m, &err) != FELDS_OK ||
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
    if (co.json) {
        struct json j;
        json_init(&j, stdout);
        json_object_begin(&j, NULL);
        json_numbers(&j, "frequencies_hz", freq, m.n);
        json_numbers(&j, "damping_ratios", xi, m.n);
        json_array_begin(&j, "files");
        json_string(&j, NULL, csv);
        json_string(&j, NULL, fig);
        json_array_end(&j);
        json_object_end(&j);
        return 0;
    }
    for (int i = 0; i < m.n; i++)
        printf("mode %d: %8.3f Hz, damping ratio %.4f\n", i + 1, freq[i], xi[i]);
    printf("wrote:\n  %s\n  %s\n", csv, fig);
    return 0;
}

static int run(int argc, char **argv)
{
    static const struct cli_subcommand subs[] = {{"modes", modes}};
    return cli_dispatch(&cli_sec_command, subs, 1, argc, argv);
}
