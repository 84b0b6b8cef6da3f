/* felds CLI — `felds fly`: one flight of the probe from the GUN to the magnet. */
#define _POSIX_C_SOURCE 200809L
#include "cli.h"
#include "json.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static int run(int argc, char **argv);

static const char help_text[] =
    "usage: felds fly [FILE] [--drop NAME] [--set key=value ...] [--trajectory FILE.csv]\n"
    "                 [--out DIR] [--format png|svg|pdf] [--rtol R] [--exact] [--json]\n\n"
    "The probe's flight (thesis §2.2, §5.1): launched gun.distance from the pole face at\n"
    "gun.speed, or at the launcher's speed for gun.compression (docs/launcher.md), tilted by\n"
    "gun.misalignment, with gun.lateral_velocity_ratio sideways; under the magnetic force,\n"
    "quadratic air drag, gravity along +z and the tether's friction while it pays out. A\n"
    "coil's force is exact on the axis; off it, it comes from an (r, z) table made with error\n"
    "control (1e-4 of the force or 1 uN: magnet.flight_table.*) and kept in the cache.\n"
    "--drop takes a drop of Table 4.1 (its parameters, over the file's; --set over both) and\n"
    "says when the outcome differs from the drop's recorded one (felds campaign: all drops).\n"
    "Outcome: docked, escaped, miss, stall, taut or timeout (docs/flight.md).\n\n"
    "  --trajectory FILE.csv  t, position, velocity, acceleration and each force, every ms\n"
    "  --out DIR              also flight_z.png (height and speed against time) and\n"
    "                         flight_path.png (the x-z path with the magnet's face)\n"
    "  --rtol R               integrator tolerance (default 1e-9)\n"
    "  --exact                off the axis, a coil's force from the multipole series at\n"
    "                         every step, not the table (magnet.flight_force: exact)\n"
    "JSON: {outcome, recorded_docked (with --drop, when recorded), t_end, t_contact,\n"
    "impact_speed, contact_point, launch_speed, max_lateral, energy_error, bounces, and\n"
    "force_table: {nodes: [NR, NZ], error_ratio} when a coil's table was made}.\n";

const struct cli_command cli_fly_command = {"fly", run, "the probe's flight to docking", help_text};

enum { OPT_DROP = OPT_FIRST_COMMAND_OPTION, OPT_TRAJECTORY, OPT_FORMAT, OPT_RTOL };

static int figures(const struct felds_trajectory *s, const struct felds_flight *f,
                   const char *dir, const char *format, struct felds_error *err)
{
    double *t = malloc(sizeof *t * 4 * (size_t)(s->n + 1));
    if (!t)
        return felds_error_set(err, FELDS_ERR_NOMEM, "out of memory");
    double *zmm = t + s->n, *vmm = zmm + s->n, *xmm = vmm + s->n;
    for (int i = 0; i < s->n; i++) {
        const double *row = s->rows + (size_t)i * FELDS_TRAJECTORY_COLUMNS;
        t[i] = row[0], zmm[i] = 1e3 * row[3], xmm[i] = 1e3 * row[1], vmm[i] = 1e3 * -row[6];
    }
    char a[FELDS_PATH_MAX], b[FELDS_PATH_MAX], na[32], nb[32];
    snprintf(na, sizeof na, "flight_z.%s", format);
    snprintf(nb, sizeof nb, "flight_path.%s", format);
    struct felds_plot_series zs[2] = {{t, zmm, s->n, "height of the centre (mm)", 0},
                                      {t, vmm, s->n, "approach speed (mm/s)", 1}};
    struct felds_plot pz = {.title = "Flight: height above the face and approach speed",
                            .xlabel = "time (s)",
                            .ylabel = "mm, mm/s",
                            .series = zs,
                            .nseries = 2};
    double fx[2] = {-1e3 * f->face_radius, 1e3 * f->face_radius}, fz[2] = {0, 0};
    struct felds_plot_series path[2] = {{xmm, zmm, s->n, "probe centre", 0},
                                        {fx, fz, 2, "pole face", 0}};
    struct felds_plot pp = {.title = "Flight path in the x-z plane",
                            .xlabel = "x (mm)",
                            .ylabel = "z (mm)",
                            .series = path,
                            .nseries = 2,
                            .equal_axes = 1};
    int st = felds_output_join(a, sizeof a, dir, na, err);
    if (st == FELDS_OK)
        st = felds_output_join(b, sizeof b, dir, nb, err);
    if (st == FELDS_OK)
        st = felds_plot_write(&pz, a, err);
    if (st == FELDS_OK)
        st = felds_plot_write(&pp, b, err);
    free(t);
    return st;
}

static int run(int argc, char **argv)
{
    static const struct option options[] = {{"drop", required_argument, NULL, OPT_DROP},
                                            {"trajectory", required_argument, NULL, OPT_TRAJECTORY},
                                            {"format", required_argument, NULL, OPT_FORMAT},
                                            {"rtol", required_argument, NULL, OPT_RTOL},
                                            CLI_EXACT_OPTION,
                                            CLI_COMMON_OPTIONS,
                                            {0, 0, 0, 0}};
    struct cli_common co = {0};
    const char *drop = NULL, *trajectory = NULL, *format = "png", *rtol_text = NULL;
    int c, code;
    cli_options_begin();
    while ((code = cli_next_option(argc, argv, options, &cli_fly_command, &co, &c)) == CLI_OPTION) {
        if (c == OPT_DROP)
            drop = optarg;
        else if (c == OPT_TRAJECTORY)
            trajectory = optarg;
        else if (c == OPT_FORMAT)
            format = optarg;
        else
            rtol_text = optarg;
    }
    if (code != CLI_DONE)
        return code;
    if (cli_check_format(&cli_fly_command, format))
        return 2;
    const char *file;
    if (cli_experiment_argument(&cli_fly_command, argc, argv, &file))
        return 2;
    double rtol = 1e-9;
    if (rtol_text && cli_tolerance(rtol_text, &rtol))
        return 2;
    static struct felds_config cfg;
    if ((code = cli_load_experiment(file, drop, &co, &cfg)) != 0)
        return code;
    struct felds_flight f;
    struct felds_error err;
    felds_error_clear(&err);
    if (felds_flight_from_config(&cfg, NULL, &f, &err) != FELDS_OK)
        return cli_report(&err);
    /* a table made with error control (a coil off the axis): its size and the error reached */
    const int checked = f.table && !isnan(f.table->error_ratio);
    const double table_nodes[2] = {checked ? f.table->nx : 0, checked ? f.table->nz : 0};
    const double table_error = checked ? f.table->error_ratio : NAN;
    struct felds_trajectory s;
    felds_trajectory_init(&s, &f, 1e-3);
    struct felds_flight_result r;
    int st = felds_fly(&f, rtol, trajectory || co.out_dir ? felds_trajectory_step : NULL, &s, &r,
                       &err);
    if (st == FELDS_OK && s.truncated)
        st = felds_error_set(&err, FELDS_ERR_NOMEM, "out of memory for the trajectory");
    if (st == FELDS_OK && trajectory)
        st = felds_csv_write(trajectory, felds_trajectory_columns, FELDS_TRAJECTORY_COLUMNS, s.n,
                             s.rows, &err);
    if (st == FELDS_OK && co.out_dir && (code = cli_make_out_dir(co.out_dir)) == 0)
        st = figures(&s, &f, co.out_dir, format, &err);
    felds_flight_free(&f);
    felds_trajectory_free(&s);
    if (code != 0)
        return code;
    if (st != FELDS_OK)
        return cli_report(&err);
    /* a drop's recorded outcome (Table 4.1), when the model's differs */
    const struct felds_drop *d = drop ? felds_config_find_drop(&cfg, drop) : NULL;
    int recorded = d ? d->docked : -1;
    if (recorded >= 0 && (r.outcome == FELDS_DOCKED) != recorded)
        fprintf(stderr, "felds: note: %s was recorded as %s; the model gives %s\n", drop,
                recorded ? "docked" : "not docked", felds_outcome_name(r.outcome));
    if (co.json) {
        struct json j;
        json_init(&j, stdout);
        json_object_begin(&j, NULL);
        json_string(&j, "outcome", felds_outcome_name(r.outcome));
        if (recorded >= 0)
            json_bool(&j, "recorded_docked", recorded);
        json_number(&j, "t_end", r.t_end);
        json_number(&j, "t_contact", r.t_contact);
        json_number(&j, "impact_speed", r.impact_speed);
        if (isnan(r.t_contact))
            json_null(&j, "contact_point");
        else
            json_numbers(&j, "contact_point", r.contact_point, 3);
        json_number(&j, "launch_speed", r.launch_speed);
        json_number(&j, "max_lateral", r.max_lateral);
        json_number(&j, "energy_error", r.energy_error);
        json_int(&j, "bounces", r.bounces);
        if (checked) {
            json_object_begin(&j, "force_table");
            json_numbers(&j, "nodes", table_nodes, 2);
            json_number(&j, "error_ratio", table_error);
            json_object_end(&j);
        }
        json_object_end(&j);
        return 0;
    }
    printf("%s after %.3f s (launched at %.4f m/s)\n", felds_outcome_name(r.outcome), r.t_end,
           r.launch_speed);
    if (!isnan(r.t_contact))
        printf("first contact at %.4f s, %.4f m/s, %.2f mm from the axis; %d bounces\n",
               r.t_contact, r.impact_speed, 1e3 * hypot(r.contact_point[0], r.contact_point[1]),
               r.bounces);
    printf("largest distance from the axis %.2f mm\n", 1e3 * r.max_lateral);
    if (checked)
        printf("the coil's force off the axis from a %.0f x %.0f table, its error %.2g of the "
               "tolerance\n",
               table_nodes[0], table_nodes[1], table_error);
    return 0;
}
