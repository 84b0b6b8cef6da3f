/* felds CLI — `felds fit`: the flight fitted to a measured path. */
#define _POSIX_C_SOURCE 200809L
#include "cli.h"
#include "json.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static int run(int argc, char **argv);

static const char help_text[] =
    "usage: felds fit [FILE] [--drop NAME] [--set key=value ...] --trajectory PATH.csv\n"
    "                 --free NAME,... [--launch-time T] [--window T0:T1] [--knots K]\n"
    "                 [--sigma M] [--white] [--rtol R] [--out DIR] [--format png|svg|pdf]\n"
    "                 [--json]\n\n"
    "Fits the flight of FILE (default: the built-in experiment; --drop and --set as in\n"
    "felds fly) to a measured path (t_s,x_m,y_m,z_m, as felds track triangulate writes it\n"
    "or felds synth's trajectory.csv) by nonlinear least squares on the positions\n"
    "(Levenberg-Marquardt), thesis §5.1.4-5.1.6. The values freed start from the\n"
    "experiment's:\n"
    "  scale              the magnetic force's scale (magnet.force_scale)\n"
    "  friction, friction_time, lateral_friction   the tether's (tether.*)\n"
    "  speed, tilt_x, tilt_y   the launch speed and its angles from -z towards x and y\n"
    "  offset_x, offset_y  the launch point off the axis\n"
    "  launch_time        the launch on the path's clock (start: --launch-time)\n"
    "  jam_start, jam_mu, jam_form_time   a jammed tether's (tether.jam.*)\n"
    "  friction_curve     the axial friction in time: K values (--knots, 6), linear\n"
    "                     between, evenly from the launch to the last point (Fig. 5.26)\n"
    "  --launch-time T  the launch on the path's clock (default: the path's first time)\n"
    "  --window T0:T1   fit the points from T0 to T1 only (default: all from the launch)\n"
    "  --sigma M        a coordinate's error when known (default: from the residuals)\n"
    "  --white          the residuals taken as independent (default: the errors grown by\n"
    "                   sqrt((1+rho)/(1-rho)) for their correlation rho along the path)\n"
    "  --rtol R         the flight's tolerance (default 1e-10)\n"
    "Standard errors from the covariance, scaled by the residuals (or --sigma); a value\n"
    "the path cannot pin down is reported as not identifiable.\n"
    "--out DIR: fit.csv (t_s, x_m..z_m measured, fit_x_m..fit_z_m, fit_vx_m_s..fit_vz_m_s,\n"
    "vz_m_s measured by Savitzky-Golay), fit_position, fit_velocity and fit_residual\n"
    "figures (Fig. 5.13-5.15, 5.19). JSON: {parameters:{NAME:{value, stderr, initial,\n"
    "identifiable}}, correlation, rms_residual_m, rms_initial_m, residual_correlation,\n"
    "error_inflation, converged, iterations, points, outcome, t_contact, impact_speed,\n"
    "warnings}. docs/fit.md.\n";

const struct cli_command cli_fit_command = {"fit", run,
                                            "the flight fitted to a measured path", help_text};

enum {
    OPT_DROP = OPT_FIRST_COMMAND_OPTION,
    OPT_TRAJECTORY,
    OPT_FREE,
    OPT_LAUNCH,
    OPT_WINDOW,
    OPT_KNOTS,
    OPT_SIGMA,
    OPT_RTOL,
    OPT_FORMAT,
    OPT_WHITE
};

int cli_fit_free(const struct cli_command *cmd, const char *text, unsigned *free_mask)
{
    char buf[512];
    if (snprintf(buf, sizeof buf, "%s", text) >= (int)sizeof buf)
        return cli_usage(cmd, "--free: too long");
    for (char *save = NULL, *name = strtok_r(buf, ",", &save); name;
         name = strtok_r(NULL, ",", &save)) {
        int k = felds_fit_kind_of(name);
        if (k < 0)
            return cli_usage(cmd, "--free: '%s' is not a value felds fit knows (felds fit --help)",
                             name);
        if (*free_mask & (1u << k))
            return cli_usage(cmd, "--free: '%s' is given twice", name);
        *free_mask |= 1u << k;
    }
    return 0;
}

/* Why value i is not identifiable. */
static void warning_of(const struct felds_fit_result *r, int i, char *buf, size_t n)
{
    const struct felds_fit_value *v = &r->values[i];
    if (v->correlated_with >= 0)
        snprintf(buf, n, "%s is not identifiable from this path: correlated with %s by %.4f",
                 v->name, r->values[v->correlated_with].name,
                 r->correlation[(size_t)i * (size_t)r->count + (size_t)v->correlated_with]);
    else
        snprintf(buf, n, "%s is not identifiable from this path: %s", v->name,
                 isnan(v->error) ? "the flight does not depend on it there"
                                 : "its standard error exceeds what it could be");
}

static void print_json(const struct felds_fit_result *r)
{
    struct json j;
    json_init(&j, stdout);
    json_object_begin(&j, NULL);
    json_object_begin(&j, "parameters");
    for (int i = 0; i < r->count; i++) {
        const struct felds_fit_value *v = &r->values[i];
        json_object_begin(&j, v->name);
        json_number(&j, "value", v->value);
        json_number(&j, "stderr", v->error);
        json_number(&j, "initial", v->initial);
        if (v->kind == FELDS_FIT_FRICTION_CURVE)
            json_number(&j, "time_s", v->knot_time);
        json_bool(&j, "identifiable", v->identifiable);
        json_object_end(&j);
    }
    json_object_end(&j);
    json_array_begin(&j, "correlation");
    for (int i = 0; i < r->count; i++)
        json_numbers(&j, NULL, r->correlation + (size_t)i * (size_t)r->count, r->count);
    json_array_end(&j);
    json_number(&j, "rms_residual_m", r->rms_residual);
    json_number(&j, "rms_initial_m", r->rms_initial);
    json_number(&j, "residual_correlation", r->residual_correlation);
    json_number(&j, "error_inflation", r->error_inflation);
    json_bool(&j, "converged", r->converged);
    json_int(&j, "iterations", r->iterations);
    json_int(&j, "points", r->points);
    json_string(&j, "outcome", felds_outcome_name(r->flight.outcome));
    json_number(&j, "t_contact", r->flight.t_contact);
    json_number(&j, "impact_speed", r->flight.impact_speed);
    json_array_begin(&j, "warnings");
    for (int i = 0; i < r->count; i++)
        if (!r->values[i].identifiable) {
            char w[256];
            warning_of(r, i, w, sizeof w);
            json_string(&j, NULL, w);
        }
    json_array_end(&j);
    json_object_end(&j);
}

static void print_text(const struct felds_fit_result *r)
{
    printf("%-18s %14s %12s %14s\n", "value", "fitted", "std. error", "start");
    for (int i = 0; i < r->count; i++) {
        const struct felds_fit_value *v = &r->values[i];
        printf("%-18s %14.6g %12.3g %14.6g%s\n", v->name, v->value, v->error, v->initial,
               v->identifiable ? "" : "  (not identifiable)");
    }
    printf("rms residual %.4g mm (from %.4g mm) over %ld points, %d iterations%s\n",
           1e3 * r->rms_residual, 1e3 * r->rms_initial, r->points, r->iterations,
           r->converged ? "" : ", not converged");
    if (r->error_inflation > 1)
        printf("the residuals' correlation along the path %.3f: the errors grown %.3g times\n",
               r->residual_correlation, r->error_inflation);
    printf("fitted flight: %s", felds_outcome_name(r->flight.outcome));
    if (!isnan(r->flight.t_contact))
        printf(", first contact %.4f s after the launch at %.4f m/s", r->flight.t_contact,
               r->flight.impact_speed);
    printf("\n");
}

/* ---- the command ----------------------------------------------------------------------------- */

struct fit_args {
    const char *drop, *trajectory, *format;
    struct felds_fit_options opt;
    int launch_given;
};

static int parse(int argc, char **argv, struct cli_common *co, struct fit_args *a)
{
    static const struct option options[] = {{"drop", required_argument, NULL, OPT_DROP},
                                            {"trajectory", required_argument, NULL, OPT_TRAJECTORY},
                                            {"free", required_argument, NULL, OPT_FREE},
                                            {"launch-time", required_argument, NULL, OPT_LAUNCH},
                                            {"window", required_argument, NULL, OPT_WINDOW},
                                            {"knots", required_argument, NULL, OPT_KNOTS},
                                            {"sigma", required_argument, NULL, OPT_SIGMA},
                                            {"rtol", required_argument, NULL, OPT_RTOL},
                                            {"format", required_argument, NULL, OPT_FORMAT},
                                            {"white", no_argument, NULL, OPT_WHITE},
                                            CLI_COMMON_OPTIONS,
                                            {0, 0, 0, 0}};
    int c, code, bad = 0;
    cli_options_begin();
    while ((code = cli_next_option(argc, argv, options, &cli_fit_command, co, &c)) == CLI_OPTION) {
        switch (c) {
        case OPT_DROP: a->drop = optarg; break;
        case OPT_TRAJECTORY: a->trajectory = optarg; break;
        case OPT_FREE: bad = cli_fit_free(&cli_fit_command, optarg, &a->opt.free); break;
        case OPT_LAUNCH:
            bad = cli_quantity("launch-time", optarg, "s", &a->opt.launch_time);
            a->launch_given = 1;
            break;
        case OPT_WINDOW: {
            double w[2];
            if (!(bad = cli_window(&cli_fit_command, optarg, w)))
                a->opt.t_first = w[0], a->opt.t_last = w[1];
            break;
        }
        case OPT_KNOTS: bad = cli_count("knots", optarg, &a->opt.knots); break;
        case OPT_SIGMA:
            bad = cli_quantity("sigma", optarg, "m", &a->opt.sigma);
            if (!bad && !(a->opt.sigma > 0))
                bad = cli_usage(&cli_fit_command, "--sigma must be > 0");
            break;
        case OPT_RTOL: bad = cli_tolerance(optarg, &a->opt.rtol); break;
        case OPT_WHITE: a->opt.white = 1; break;
        default: a->format = optarg; break;
        }
        if (bad)
            return 2;
    }
    if (code != CLI_DONE)
        return code;
    if (!a->trajectory)
        return cli_usage(&cli_fit_command, "fit needs --trajectory PATH.csv");
    if (!a->opt.free)
        return cli_usage(&cli_fit_command, "fit needs --free NAME,... (felds fit --help)");
    return cli_check_format(&cli_fit_command, a->format);
}

static int fit(const struct felds_config *cfg, struct fit_args *a, struct felds_fit_result *r,
               struct felds_error *err)
{
    double *t = NULL, *xyz = NULL;
    long n = 0;
    int st = felds_path_read(a->trajectory, &t, &xyz, &n, err);
    if (st == FELDS_OK && !a->launch_given)
        a->opt.launch_time = t[0];
    /* a coil flown on the axis has no table off it, which the launch's lateral values need */
    const unsigned lateral = 1u << FELDS_FIT_TILT_X | 1u << FELDS_FIT_TILT_Y |
                             1u << FELDS_FIT_OFFSET_X | 1u << FELDS_FIT_OFFSET_Y;
    struct felds_flight f;
    if (st == FELDS_OK)
        st = a->opt.free & lateral ? felds_flight_from_config_off_axis(cfg, NULL, &f, err)
                                   : felds_flight_from_config(cfg, NULL, &f, err);
    if (st == FELDS_OK) {
        st = felds_fit_flight(&f, t, xyz, n, &a->opt, r, err);
        felds_flight_free(&f);
    }
    free(t), free(xyz);
    return st;
}

static int run(int argc, char **argv)
{
    struct cli_common co = {0};
    struct fit_args a = {.format = "png", .opt = {.t_first = NAN, .t_last = NAN}};
    int code = parse(argc, argv, &co, &a);
    if (code)
        return code;
    const char *file;
    if (cli_experiment_argument(&cli_fit_command, argc, argv, &file))
        return 2;
    static struct felds_config cfg;
    if ((code = cli_load_experiment(file, a.drop, &co, &cfg)) != 0)
        return code;
    struct felds_error err;
    felds_error_clear(&err);
    struct felds_fit_result r = {0};
    if (fit(&cfg, &a, &r, &err) != FELDS_OK)
        return cli_report(&err);
    if (co.out_dir && (code = cli_make_out_dir(co.out_dir)) != 0) {
        felds_fit_result_free(&r);
        return code;
    }
    if (co.out_dir && felds_fit_write(&r, co.out_dir, a.format, &err) != FELDS_OK) {
        felds_fit_result_free(&r);
        return cli_report(&err);
    }
    for (int i = 0; i < r.count && !co.json; i++)
        if (!r.values[i].identifiable) {
            char w[256];
            warning_of(&r, i, w, sizeof w);
            fprintf(stderr, "felds: warning: %s\n", w);
        }
    if (co.json)
        print_json(&r);
    else if (!co.quiet)
        print_text(&r);
    felds_fit_result_free(&r);
    return 0;
}
