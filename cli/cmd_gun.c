/* felds CLI — `felds gun spring|compression|velocity` and `felds impact contact`: the
 * launcher's spring and energy balance, and contact constants from drop tests. */
#define _POSIX_C_SOURCE 200809L
#include "cli.h"
#include "json.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static int run_gun(int argc, char **argv);
static int run_impact(int argc, char **argv);

static const char gun_help[] =
    "usage: felds gun spring --wire-diameter d --mean-diameter D --active-turns i\n"
    "                        [--shear-modulus G] [--density rho] [--json]\n"
    "       felds gun compression [FILE] --velocity V [launch options] [--json]\n"
    "       felds gun velocity [FILE] --compression x [launch options] [--json]\n\n"
    "spring       stiffness G d^4/(8 D^3 i) (thesis eq. 2.1), mass rho (i+1.5) pi D pi d^2/4\n"
    "             (eq. 3.27) and solid length (i+1.5) d; G default 79.3 GPa (spring steel),\n"
    "             rho default 8300 kg/m^3 (the thesis's)\n"
    "compression  the compression that launches the probe at V, and the share of the spring's\n"
    "             energy friction takes (eq. 3.19, 3.26; 1 g ground tests eq. 3.20-3.23);\n"
    "             with --out DIR also the energy diagram gun_energy.csv|png (Fig. 3.10's idea)\n"
    "velocity     the launch speed for a compression\n"
    "             (the diameters d and D take their unit, 1.2mm: a bare number is refused)\n\n"
    "launch options (default: FILE's gun and probe, else the built-in experiment):\n"
    "  --stiffness k       spring stiffness          --probe-mass m   probe mass\n"
    "  --ring-mass mr      pushing ring              --spring-mass ms spring mass\n"
    "  --friction F        guide friction over the stroke\n"
    "  --gravity g --distance h   a 1 g ground test: the probe must climb h after the stroke\n"
    "JSON: spring {stiffness, mass, solid_length}; compression {compression,\n"
    "friction_loss_fraction}; velocity {velocity}. docs/launcher.md.\n";

static const char impact_help[] =
    "usage: felds impact contact --h0 H0 --h H (--contact-time DT | --frames N --fps F)\n"
    "                            --mass M [--json]\n"
    "       felds impact contact --measurements FILE.csv [--json]\n"
    "       felds impact brinell --hb HB --radius R --mass M --velocity V [--json]\n\n"
    "brinell: the design-phase contact of §2.3 (Table 2.3): a plastic contact of mean pressure\n"
    "HB (kgf/mm^2) is a linear spring k = 2 pi R HB g0 1e6; contact time pi sqrt(m/k) and peak\n"
    "force v sqrt(k m). JSON {stiffness, contact_time, peak_force}.\n\n"
    "contact:\n"
    "Contact constants of a linear spring-dashpot contact from drop tests (thesis §3.3, with\n"
    "its eq. 3.11-3.12 corrected): xi = |ln(h/h0)| / sqrt(4 pi^2 + ln^2(h/h0)),\n"
    "k = pi^2 m / (dt^2 (1 - xi^2)), c = 2 xi sqrt(k m). --measurements averages many drops: a\n"
    "CSV with columns h0_m, h_m, contact_time_s, mass_kg (units in the names as usual) gives\n"
    "means and standard deviations.\n"
    "JSON: {xi, k, c, restitution} (with --measurements: {drops, xi, k, c, xi_sd, k_sd, c_sd}).\n"
    "docs/impact.md.\n";

const struct cli_command cli_gun_command = {
    "gun", run_gun, "launcher spring, compression and launch speed", gun_help};
const struct cli_command cli_impact_command = {"impact", run_impact,
                                               "contact constants from drop tests", impact_help};

enum {
    OPT_WIRE = OPT_FIRST_COMMAND_OPTION,
    OPT_MEAN,
    OPT_TURNS,
    OPT_SHEAR,
    OPT_DENSITY,
    OPT_STIFFNESS,
    OPT_VELOCITY,
    OPT_COMPRESSION,
    OPT_PROBE_MASS,
    OPT_RING_MASS,
    OPT_SPRING_MASS,
    OPT_FRICTION,
    OPT_GRAVITY,
    OPT_DISTANCE,
    OPT_H0,
    OPT_H,
    OPT_DT,
    OPT_FRAMES,
    OPT_FPS,
    OPT_MASS,
    OPT_HB,
    OPT_RADIUS,
    OPT_MEASUREMENTS,
    OPT_LAST
};

static const struct {
    const char *name, *unit;
} option_units[OPT_LAST - OPT_WIRE] = {
    {"wire-diameter", "m"},
    {"mean-diameter", "m"},
    {"active-turns", ""},
    {"shear-modulus", "Pa"},
    {"density", "kg/m^3"},
    {"stiffness", "N/m"},
    {"velocity", "m/s"},
    {"compression", "m"},
    {"probe-mass", "kg"},
    {"ring-mass", "kg"},
    {"spring-mass", "kg"},
    {"friction", "N"},
    {"gravity", "m/s^2"},
    {"distance", "m"},
    {"h0", "m"},
    {"h", "m"},
    {"contact-time", "s"},
    {"frames", ""},
    {"fps", "Hz"},
    {"mass", "kg"},
    {"hb", ""},
    {"radius", "m"},
    {"measurements", NULL},
};

struct args {
    struct cli_common co;
    const struct cli_command *cmd;
    const char *file, *measurements;
    double value[OPT_LAST - OPT_WIRE];
    int given[OPT_LAST - OPT_WIRE];
};

#define GIVEN(a, opt) ((a)->given[(opt)-OPT_WIRE])
#define VALUE(a, opt) ((a)->value[(opt)-OPT_WIRE])

static int parse(int argc, char **argv, struct args *a)
{
    static const struct option common[] = {CLI_COMMON_OPTIONS, {0, 0, 0, 0}};
    static struct option options[OPT_LAST - OPT_WIRE + sizeof common / sizeof common[0]];
    int n = OPT_LAST - OPT_WIRE;
    for (int i = 0; i < n; i++)
        options[i] = (struct option){option_units[i].name, required_argument, NULL, OPT_WIRE + i};
    memcpy(options + n, common, sizeof common);
    int c, code;
    cli_options_begin();
    while ((code = cli_next_option(argc, argv, options, a->cmd, &a->co, &c)) == CLI_OPTION) {
        int k = c - OPT_WIRE;
        if (c == OPT_MEASUREMENTS) {
            a->measurements = optarg;
        } else if (cli_quantity(option_units[k].name, optarg, option_units[k].unit, &a->value[k])) {
            return 2;
        }
        a->given[k] = 1;
    }
    if (code != CLI_DONE)
        return code;
    if (cli_experiment_argument(a->cmd, argc, argv, &a->file))
        return 2;
    return -1;
}

static int spring(int argc, char **argv)
{
    struct args a = {.cmd = &cli_gun_command};
    int code = parse(argc, argv, &a);
    if (code >= 0)
        return code;
    if (!GIVEN(&a, OPT_WIRE) || !GIVEN(&a, OPT_MEAN) || !GIVEN(&a, OPT_TURNS))
        return cli_usage(a.cmd, "gun spring needs --wire-diameter, --mean-diameter and "
                                "--active-turns");
    struct felds_spring_geometry g = {VALUE(&a, OPT_WIRE), VALUE(&a, OPT_MEAN),
                                      VALUE(&a, OPT_TURNS),
                                      GIVEN(&a, OPT_SHEAR) ? VALUE(&a, OPT_SHEAR) : 79.3e9,
                                      GIVEN(&a, OPT_DENSITY) ? VALUE(&a, OPT_DENSITY) : 8300.0};
    struct felds_spring_properties p;
    struct felds_error err;
    felds_error_clear(&err);
    if (felds_spring_properties(&g, &p, &err) != FELDS_OK)
        return cli_report(&err);
    if (a.co.json) {
        struct json j;
        json_init(&j, stdout);
        json_object_begin(&j, NULL);
        json_number(&j, "stiffness", p.stiffness);
        json_number(&j, "mass", p.mass);
        json_number(&j, "solid_length", p.solid_length);
        json_object_end(&j);
    } else {
        printf("stiffness %.4g N/m, mass %.4g g, solid length %.4g mm\n", p.stiffness, 1e3 * p.mass,
               1e3 * p.solid_length);
    }
    return 0;
}

/* The launch from the options over the experiment's gun and probe. */
static int launch_from(struct args *a, struct felds_launch *l)
{
    struct felds_config cfg;
    int code = cli_load_experiment(a->file, NULL, &a->co, &cfg);
    if (code)
        return code;
    *l = (struct felds_launch){cfg.gun.spring.stiffness,
                               cfg.probe.mass,
                               cfg.gun.ring_mass,
                               isnan(cfg.gun.spring.mass) ? 0.0 : cfg.gun.spring.mass,
                               cfg.gun.friction,
                               0.0,
                               0.0};
    const struct {
        int opt;
        double *slot;
    } map[] = {{OPT_STIFFNESS, &l->stiffness}, {OPT_PROBE_MASS, &l->probe_mass},
               {OPT_RING_MASS, &l->ring_mass}, {OPT_SPRING_MASS, &l->spring_mass},
               {OPT_FRICTION, &l->friction},   {OPT_GRAVITY, &l->gravity},
               {OPT_DISTANCE, &l->height}};
    for (size_t i = 0; i < sizeof map / sizeof map[0]; i++)
        if (GIVEN(a, map[i].opt))
            *map[i].slot = VALUE(a, map[i].opt);
    if (isnan(l->stiffness))
        return cli_usage(a->cmd, "give --stiffness (or gun.spring.stiffness in FILE)");
    return 0;
}

/* Fig. 3.10's idea: the spring's energy against its compression, and the energy the launch
 * needs (kinetic energy plus the work against friction and weight); they cross at the
 * compression to use. */
static int energy_diagram(const struct felds_launch *l, double v, double x, const char *dir)
{
    enum { N = 200 };
    static double xs[N], spring[N], need[N], rows[N][3];
    for (int i = 0; i < N; i++) {
        double c = 2.0 * x * i / (N - 1);
        felds_launch_energy(l, v, c, &rows[i][1], &rows[i][2]);
        rows[i][0] = c, xs[i] = 1e3 * c, spring[i] = 1e3 * rows[i][1], need[i] = 1e3 * rows[i][2];
    }
    char csv[FELDS_PATH_MAX], png[FELDS_PATH_MAX];
    struct felds_error err;
    felds_error_clear(&err);
    struct felds_plot_series s[2] = {{xs, spring, N, "spring energy k x^2/2", 0},
                                     {xs, need, N, "needed: kinetic + friction (+ weight)", 1}};
    double mark = 1e3 * x;
    struct felds_plot plot = {.title = "Launcher energy: the curves cross at the compression",
                              .xlabel = "compression (mm)",
                              .ylabel = "energy (mJ)",
                              .series = s,
                              .nseries = 2,
                              .markers = &mark,
                              .nmarkers = 1};
    static const char *const cols[] = {"x_m", "spring_J", "needed_J"};
    int code = cli_make_out_dir(dir);
    if (code)
        return code;
    if (felds_output_join(csv, sizeof csv, dir, "gun_energy.csv", &err) ||
        felds_output_join(png, sizeof png, dir, "gun_energy.png", &err) ||
        felds_csv_write(csv, cols, 3, N, &rows[0][0], &err) || felds_plot_write(&plot, png, &err))
        return cli_report(&err);
    printf("wrote:\n  %s\n  %s\n", csv, png);
    return 0;
}

static int balance(int argc, char **argv, int want_compression)
{
    struct args a = {.cmd = &cli_gun_command};
    int code = parse(argc, argv, &a);
    if (code >= 0)
        return code;
    int needed = want_compression ? OPT_VELOCITY : OPT_COMPRESSION;
    if (!GIVEN(&a, needed))
        return cli_usage(a.cmd, "gun %s needs --%s", want_compression ? "compression" : "velocity",
                         option_units[needed - OPT_WIRE].name);
    struct felds_launch l;
    if ((code = launch_from(&a, &l)) != 0)
        return code;
    struct felds_error err;
    felds_error_clear(&err);
    double x, loss, v;
    int st = want_compression
                 ? felds_launch_compression(&l, VALUE(&a, OPT_VELOCITY), &x, &loss, &err)
                 : felds_launch_speed(&l, VALUE(&a, OPT_COMPRESSION), &v, &err);
    if (st != FELDS_OK)
        return cli_report(&err);
    struct json j;
    json_init(&j, stdout);
    if (want_compression && a.co.json) {
        json_object_begin(&j, NULL);
        json_number(&j, "compression", x);
        json_number(&j, "friction_loss_fraction", loss);
        json_object_end(&j);
    } else if (want_compression) {
        printf("compression %.4g mm; friction takes %.1f %% of the spring's energy\n", 1e3 * x,
               100 * loss);
        if (a.co.out_dir && (code = energy_diagram(&l, VALUE(&a, OPT_VELOCITY), x, a.co.out_dir)))
            return code;
    } else if (a.co.json) {
        json_object_begin(&j, NULL);
        json_number(&j, "velocity", v);
        json_object_end(&j);
    } else {
        printf("launch speed %.4g m/s\n", v);
    }
    return 0;
}

static int compression(int argc, char **argv)
{
    return balance(argc, argv, 1);
}

static int velocity(int argc, char **argv)
{
    return balance(argc, argv, 0);
}

static int run_gun(int argc, char **argv)
{
    static const struct cli_subcommand subs[] = {
        {"spring", spring}, {"compression", compression}, {"velocity", velocity}};
    return cli_dispatch(&cli_gun_command, subs, 3, argc, argv);
}

/* ---- impact ------------------------------------------------------------------------------- */

static void contact_json(const struct felds_contact *c)
{
    struct json j;
    json_init(&j, stdout);
    json_object_begin(&j, NULL);
    json_number(&j, "xi", c->xi);
    json_number(&j, "k", c->stiffness);
    json_number(&j, "c", c->damping);
    json_number(&j, "restitution", c->restitution);
    json_object_end(&j);
}

/* Many drops from a CSV: means and sample standard deviations. */
static int averaged(const struct args *a)
{
    struct felds_contact_stats s;
    struct felds_error err;
    felds_error_clear(&err);
    if (felds_contact_from_measurements(a->measurements, &s, &err) != FELDS_OK)
        return cli_report(&err);
    if (a->co.json) {
        struct json j;
        json_init(&j, stdout);
        json_object_begin(&j, NULL);
        json_int(&j, "drops", s.drops);
        json_number(&j, "xi", s.mean[0]);
        json_number(&j, "k", s.mean[1]);
        json_number(&j, "c", s.mean[2]);
        json_number(&j, "xi_sd", s.sd[0]);
        json_number(&j, "k_sd", s.sd[1]);
        json_number(&j, "c_sd", s.sd[2]);
        json_object_end(&j);
    } else {
        printf("%d drops: xi %.4g +- %.2g, k %.4g +- %.2g N/m, c %.4g +- %.2g N s/m\n", s.drops,
               s.mean[0], s.sd[0], s.mean[1], s.sd[1], s.mean[2], s.sd[2]);
    }
    return 0;
}

static int contact(int argc, char **argv)
{
    struct args a = {.cmd = &cli_impact_command};
    int code = parse(argc, argv, &a);
    if (code >= 0)
        return code;
    if (a.measurements)
        return averaged(&a);
    double dt = VALUE(&a, OPT_DT);
    if (!GIVEN(&a, OPT_DT) && GIVEN(&a, OPT_FRAMES) && GIVEN(&a, OPT_FPS))
        dt = VALUE(&a, OPT_FRAMES) / VALUE(&a, OPT_FPS);
    else if (!GIVEN(&a, OPT_DT))
        return cli_usage(a.cmd, "give --contact-time, or --frames and --fps");
    if (!GIVEN(&a, OPT_H0) || !GIVEN(&a, OPT_H) || !GIVEN(&a, OPT_MASS))
        return cli_usage(a.cmd, "impact contact needs --h0, --h and --mass");
    struct felds_contact c;
    struct felds_error err;
    felds_error_clear(&err);
    if (felds_contact_from_drop(VALUE(&a, OPT_H0), VALUE(&a, OPT_H), dt, VALUE(&a, OPT_MASS), &c,
                                &err) != FELDS_OK)
        return cli_report(&err);
    if (a.co.json)
        contact_json(&c);
    else
        printf("xi %.5g, k %.5g N/m, c %.5g N s/m, restitution %.4g\n", c.xi, c.stiffness,
               c.damping, c.restitution);
    return 0;
}

static int brinell(int argc, char **argv)
{
    struct args a = {.cmd = &cli_impact_command};
    int code = parse(argc, argv, &a);
    if (code >= 0)
        return code;
    if (!GIVEN(&a, OPT_HB) || !GIVEN(&a, OPT_RADIUS) || !GIVEN(&a, OPT_MASS) ||
        !GIVEN(&a, OPT_VELOCITY))
        return cli_usage(a.cmd, "impact brinell needs --hb, --radius, --mass and --velocity");
    struct felds_brinell b;
    struct felds_error err;
    felds_error_clear(&err);
    if (felds_brinell_contact(VALUE(&a, OPT_HB), VALUE(&a, OPT_RADIUS), VALUE(&a, OPT_MASS),
                              VALUE(&a, OPT_VELOCITY), &b, &err) != FELDS_OK)
        return cli_report(&err);
    if (a.co.json) {
        struct json j;
        json_init(&j, stdout);
        json_object_begin(&j, NULL);
        json_number(&j, "stiffness", b.stiffness);
        json_number(&j, "contact_time", b.contact_time);
        json_number(&j, "peak_force", b.peak_force);
        json_object_end(&j);
    } else {
        printf("k %.4g N/m, contact %.4g ms, peak force %.4g N\n", b.stiffness,
               1e3 * b.contact_time, b.peak_force);
    }
    return 0;
}

static int run_impact(int argc, char **argv)
{
    static const struct cli_subcommand subs[] = {{"contact", contact}, {"brinell", brinell}};
    return cli_dispatch(&cli_impact_command, subs, 2, argc, argv);
}
