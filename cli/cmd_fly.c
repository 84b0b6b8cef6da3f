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
    "                 [--out DIR] [--format png|svg|pdf] [--rtol R] [--json]\n\n"
    "The probe's flight (thesis §2.2, §5.1): launched gun.distance from the pole face at\n"
    "gun.speed, or at the launcher's speed for gun.compression (docs/launcher.md), tilted by\n"
    "gun.misalignment, with gun.lateral_velocity_ratio sideways; under the exact magnetic\n"
    "force, quadratic air drag, gravity along +z and the tether's friction while it pays out.\n"
    "--drop takes a drop of Table 4.1 (its compression, distance and misalignment).\n"
    "Outcome: docked, escaped, miss, stall, taut or timeout (docs/flight.md).\n\n"
    "  --trajectory FILE.csv  t, position, velocity, acceleration and each force, every ms\n"
    "  --out DIR              also flight_z.png (height and speed against time) and\n"
    "                         flight_path.png (the x-z path with the magnet's face)\n"
    "  --rtol R               integrator tolerance (default 1e-9)\n"
    "JSON: {outcome, t_end, t_contact, impact_speed, contact_point, launch_speed, max_lateral,\n"
    "energy_error, bounces}.\n";

const struct cli_command cli_fly_command = {"fly", run, "the probe's flight to docking", help_text};

enum { OPT_DROP = OPT_FIRST_COMMAND_OPTION, OPT_TRAJECTORY, OPT_FORMAT, OPT_RTOL };

#define SAMPLE_DT 1e-3
#define MAX_SAMPLES 20000

struct samples {
    const struct felds_flight *f;
    int n;
    double next;
    double row[MAX_SAMPLES][22];
};

static void sample(const void *dense, void *user)
{
    const struct felds_ode_dense *d = dense;
    struct samples *s = user;
    while (s->next <= d->t_stop + 1e-15 && s->n < MAX_SAMPLES) {
        double y[FELDS_ODE_MAX_DIM];
        felds_ode_dense_eval(d, s->next, y);
        struct felds_flight_forces fo;
        double *row = s->row[s->n];
        if (felds_flight_force(s->f, s->next, y, y + 3, &fo, NULL) != FELDS_OK)
            memset(&fo, 0, sizeof fo);
        row[0] = s->next;
        for (int k = 0; k < 3; k++) {
            row[1 + k] = y[k], row[4 + k] = y[3 + k];
            row[7 + k] = fo.total[k] / s->f->mass;
            row[10 + k] = fo.magnetic[k], row[13 + k] = fo.drag[k];
            row[16 + k] = fo.gravity[k], row[19 + k] = fo.tether[k];
        }
        s->n++;
        s->next += SAMPLE_DT;
    }
}

static int figures(const struct samples *s, const struct felds_flight *f, const char *dir,
                   const char *format, struct felds_error *err)
{
    static double t[MAX_SAMPLES], zmm[MAX_SAMPLES], vmm[MAX_SAMPLES], xmm[MAX_SAMPLES];
    for (int i = 0; i < s->n; i++) {
        t[i] = s->row[i][0], zmm[i] = 1e3 * s->row[i][3], xmm[i] = 1e3 * s->row[i][1];
        vmm[i] = 1e3 * -s->row[i][6];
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
    if (felds_output_join(a, sizeof a, dir, na, err) ||
        felds_output_join(b, sizeof b, dir, nb, err))
        return FELDS_ERR_INVALID;
    int st = felds_plot_write(&pz, a, err);
    return st == FELDS_OK ? felds_plot_write(&pp, b, err) : st;
}

static int run(int argc, char **argv)
{
    static const struct option options[] = {{"drop", required_argument, NULL, OPT_DROP},
                                            {"trajectory", required_argument, NULL, OPT_TRAJECTORY},
                                            {"format", required_argument, NULL, OPT_FORMAT},
                                            {"rtol", required_argument, NULL, OPT_RTOL},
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
    if ((code = cli_load_experiment(file, &co, &cfg)) != 0)
        return code;
    if (drop) {
        const struct felds_drop *d = felds_config_find_drop(&cfg, drop);
        if (!d)
            return cli_usage(&cli_fly_command, "no drop '%s' in the experiment", drop);
        if (!isnan(d->compression))
            cfg.gun.compression = d->compression, cfg.gun.speed = NAN;
        if (!isnan(d->distance))
            cfg.gun.distance = d->distance;
        cfg.gun.misalignment = d->misalignment;
    }
    struct felds_flight f;
    struct felds_error err;
    felds_error_clear(&err);
    if (felds_flight_setup(&cfg, &f, &err) != FELDS_OK)
        return cli_report(&err);
    static struct samples s;
    s.f = &f, s.n = 0, s.next = 0;
    struct felds_flight_result r;
    int st = felds_fly(&f, rtol, trajectory || co.out_dir ? sample : NULL, &s, &r, &err);
    felds_flight_free(&f);
    if (st != FELDS_OK)
        return cli_report(&err);
    if (trajectory) {
        static const char *const cols[] = {
            "t_s",       "x_m",         "y_m",         "z_m",        "vx_m_s",    "vy_m_s",
            "vz_m_s",    "ax_m_s2",     "ay_m_s2",     "az_m_s2",    "fmag_x_N",  "fmag_y_N",
            "fmag_z_N",  "fdrag_x_N",   "fdrag_y_N",   "fdrag_z_N",  "fgrav_x_N", "fgrav_y_N",
            "fgrav_z_N", "ftether_x_N", "ftether_y_N", "ftether_z_N"};
        if (felds_csv_write(trajectory, cols, 22, s.n, &s.row[0][0], &err) != FELDS_OK)
            return cli_report(&err);
    }
    if (co.out_dir && ((code = cli_make_out_dir(co.out_dir)) != 0 ||
                       figures(&s, &f, co.out_dir, format, &err) != FELDS_OK))
        return code ? code : cli_report(&err);
    if (co.json) {
        struct json j;
        json_init(&j, stdout);
        json_object_begin(&j, NULL);
        json_string(&j, "outcome", felds_outcome_name(r.outcome));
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
    return 0;
}
