#define _POSIX_C_SOURCE 200809L
/* felds CLI — `felds field` and `felds force`: fields of loops and coils, and forces on the
 * probe, at given points. */
#include "cli.h"
#include "json.h"
#include "points.h"
#include "felds/fieldmap.h"
#include "felds/reach.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static int run_field(int argc, char **argv);
static int run_force(int argc, char **argv);
static int run_reach(int argc, char **argv);

#define SOURCE_HELP                                                                                \
    "source (default: the magnet of FILE or of the built-in experiment, pole face at z = 0:\n"     \
    "a coil exact, a pot core's field by the FEM and its force through the flight's table):\n"     \
    "  --loop RADIUS            a circular loop in the plane z = 0, centred at the origin\n"       \
    "  --coil R_IN,R_OUT,LENGTH a thick coil centred at the origin, axis z\n"                      \
    "  --turns N                the coil's turns (default 1)\n"                                    \
    "  --current I              current per turn (required with --loop or --coil)\n"               \
    "  --set key=value          override an experiment value; repeatable\n"                        \
    "  --json                   print one JSON object, SI units\n"

/* The points of felds field and felds force. */
#define POINTS_HELP                                                                                \
    "  --at X,Y,Z               a point (repeatable; components take units: 0,0,5cm)\n"            \
    "  --points FILE.csv        many points: lines x,y,z (m), or a header naming x, y, z with\n"   \
    "                           their units (x_mm,y_mm,z_mm); - reads stdin\n"                     \
    "  --out FILE.csv           with --points: the results as CSV (x_m,y_m,z_m, then the\n"        \
    "                           field's or force's columns, 17 digits), JSON {points, file}\n"

static const char field_help[] =
    "usage: felds field [FILE] [--loop R | --coil A,B,L --turns N] [--current I]\n"
    "                   (--at X,Y,Z ... | --points FILE.csv [--out FILE.csv]) [--json]\n\n"
    "The magnetic field B (T) and H (A/m) at the given points, exact for loops and coils "
    "(docs/magnetics.md).\n\n" SOURCE_HELP POINTS_HELP
    "\nJSON: {\"points\":[{\"at\":[x,y,z],\"B\":[Bx,By,Bz],\"H\":[Hx,Hy,Hz]}, ...]}\n";

static const char force_help[] =
    "usage: felds force [FILE] [source] [probe] [--model multipole|dipole]\n"
    "                   (--at X,Y,Z ... | --points FILE.csv [--out FILE.csv]) [--json]\n\n"
    "The force (N) on the probe centred at each point: an iron sphere's exact linear force\n"
    "from the multipole expansion of the field about its centre (default), the thesis's\n"
    "point-dipole model (--model dipole), or an active dipole's force and torque.\n"
    "A point where the sphere reaches a winding is refused (exit 2): the expansion does not\n"
    "converge there.\n\n" SOURCE_HELP POINTS_HELP
    "\nprobe (default: the probe of FILE or of the built-in experiment):\n"
    "  --sphere RADIUS          a soft-iron sphere\n"
    "  --shell T                its shell thickness (default 0: solid)\n"
    "  --mu-r MU                its relative permeability (default 1000)\n"
    "  --saturation JS          its saturation polarisation (default 2 T)\n"
    "  --dipole M               an active dipole of moment M (A m^2), aligned with the field\n"
    "  --moment-axis X,Y,Z      fix the dipole's direction instead (adds the torque)\n"
    "  --model multipole|dipole force model for the sphere (default multipole)\n"
    "\nJSON: {\"points\":[{\"at\":[...],\"F\":[Fx,Fy,Fz],\"saturated\":false,\"order\":L}, ...]}\n"
    "(\"torque\":[...] instead of saturated/order for a dipole probe)\n";

static const char reach_help[] =
    "usage: felds reach [FILE] [source] [probe] [--threshold F] [--extent R,Z] [--step S]\n"
    "                   [--out DIR] [--json]\n\n"
    "Where the magnetic force on the probe exceeds a threshold (default 15 mN, the launcher's\n"
    "perturbation of thesis §6.1.2): the reach along the axis (the gap from the pole face,\n"
    "found by bisection to 1 nm), and the contour |F| = threshold in the r-z plane (like\n"
    "Fig. 6.6). Writes to DIR (default felds-out): reach_axis.csv (gap_m, z_m, bz_T, f_N and,\n"
    "for a sphere, f_dipole_model_N), reach_axis.png, reach_contour.csv (r0_m, z0_m, r1_m, z1_m\n"
    "segments) and reach_contour.png.\n\n" SOURCE_HELP
    "\nprobe and model: as for felds force (--sphere, --shell, --mu-r, --dipole M, --model)\n"
    "  --threshold F            force threshold (default 15 mN)\n"
    "  --extent R,Z             the contour's grid: radius and height from the face\n"
    "                           (default 80 mm, 150 mm)\n"
    "  --step S                 its spacing (default 2 mm)\n"
    "  --out DIR                output directory\n"
    "\nJSON: "
    "{\"threshold\",\"axial_reach\",\"axial_reach_z\",\"lateral_reach\",\"lateral_reach_at_edge\",\n"
    "\"contour_segments\",\"files\"}; axial_reach is the gap (m) from the face to the probe's surface (null if the\n"
    "force is below the threshold everywhere).\n";

const struct cli_command cli_reach_command = {
    "reach", run_reach, "where the force exceeds a threshold (Fig. 6.6)", reach_help};

const struct cli_command cli_field_command = {
    "field", run_field, "magnetic field of a loop, coil or magnet", field_help};
const struct cli_command cli_force_command = {
    "force", run_force, "force on the probe (iron sphere or dipole)", force_help};

enum {
    OPT_LOOP = OPT_FIRST_COMMAND_OPTION,
    OPT_COIL,
    OPT_TURNS,
    OPT_CURRENT,
    OPT_AT,
    OPT_SPHERE,
    OPT_SHELL,
    OPT_MU,
    OPT_SATURATION,
    OPT_DIPOLE,
    OPT_AXIS,
    OPT_MODEL,
    OPT_THRESHOLD,
    OPT_EXTENT,
    OPT_STEP,
    OPT_MAP,
    OPT_POINTS
};

struct magnet_args {
    struct cli_common co;
    const struct cli_command *cmd;
    const char *file, *loop, *coil, *turns, *current;
    const char *sphere, *shell, *mu, *saturation, *dipole, *axis, *model;
    const char *threshold, *extent, *step, *points;
    int map;
    double (*at)[3];
    int nat;
};

/* Parses "X,Y,Z" (each a length) into v. */
static int parse_triple(const char *name, const char *text, const char *unit, double v[3])
{
    char buf[256];
    snprintf(buf, sizeof buf, "%s", text);
    char *save = NULL, *part = strtok_r(buf, ",", &save);
    for (int k = 0; k < 3; k++, part = strtok_r(NULL, ",", &save)) {
        if (!part) {
            fprintf(stderr, "felds: error: --%s: expected X,Y,Z, got '%s'\n", name, text);
            return 2;
        }
        if (cli_quantity(name, part, unit, &v[k]))
            return 2;
    }
    if (part) {
        fprintf(stderr, "felds: error: --%s: expected three components, got '%s'\n", name, text);
        return 2;
    }
    return 0;
}

static int parse(int argc, char **argv, struct magnet_args *a)
{
    static const struct option options[] = {{"loop", required_argument, NULL, OPT_LOOP},
                                            {"coil", required_argument, NULL, OPT_COIL},
                                            {"turns", required_argument, NULL, OPT_TURNS},
                                            {"current", required_argument, NULL, OPT_CURRENT},
                                            {"at", required_argument, NULL, OPT_AT},
                                            {"sphere", required_argument, NULL, OPT_SPHERE},
                                            {"shell", required_argument, NULL, OPT_SHELL},
                                            {"mu-r", required_argument, NULL, OPT_MU},
                                            {"saturation", required_argument, NULL, OPT_SATURATION},
                                            {"dipole", required_argument, NULL, OPT_DIPOLE},
                                            {"moment-axis", required_argument, NULL, OPT_AXIS},
                                            {"model", required_argument, NULL, OPT_MODEL},
                                            {"threshold", required_argument, NULL, OPT_THRESHOLD},
                                            {"extent", required_argument, NULL, OPT_EXTENT},
                                            {"step", required_argument, NULL, OPT_STEP},
                                            {"map", no_argument, NULL, OPT_MAP},
                                            {"points", required_argument, NULL, OPT_POINTS},
                                            CLI_COMMON_OPTIONS,
                                            {0, 0, 0, 0}};
    int c, code;
    cli_options_begin();
    while ((code = cli_next_option(argc, argv, options, a->cmd, &a->co, &c)) == CLI_OPTION) {
        /* which options each command takes */
        int allowed = c != OPT_MAP && c != OPT_POINTS && c != OPT_AT; /* reach: no points */
        if (a->cmd == &cli_force_command)
            allowed = c <= OPT_MODEL || c == OPT_POINTS;
        else if (a->cmd == &cli_field_command)
            allowed = (c < OPT_SPHERE || c > OPT_MODEL) && c != OPT_THRESHOLD;
        if (!allowed) {
            const char *name = "?";
            for (const struct option *o = options; o->name; o++)
                if (o->val == c)
                    name = o->name;
            return cli_usage(a->cmd, "option '--%s' does not go with felds %s", name,
                             a->cmd->name);
        }
        switch (c) {
        case OPT_LOOP:
            a->loop = optarg;
            break;
        case OPT_COIL:
            a->coil = optarg;
            break;
        case OPT_TURNS:
            a->turns = optarg;
            break;
        case OPT_CURRENT:
            a->current = optarg;
            break;
        case OPT_SPHERE:
            a->sphere = optarg;
            break;
        case OPT_SHELL:
            a->shell = optarg;
            break;
        case OPT_MU:
            a->mu = optarg;
            break;
        case OPT_SATURATION:
            a->saturation = optarg;
            break;
        case OPT_DIPOLE:
            a->dipole = optarg;
            break;
        case OPT_AXIS:
            a->axis = optarg;
            break;
        case OPT_MODEL:
            a->model = optarg;
            break;
        case OPT_THRESHOLD:
            a->threshold = optarg;
            break;
        case OPT_EXTENT:
            a->extent = optarg;
            break;
        case OPT_STEP:
            a->step = optarg;
            break;
        case OPT_MAP:
            a->map = 1;
            break;
        case OPT_POINTS:
            a->points = optarg;
            break;
        case OPT_AT: {
            double(*grown)[3] = realloc(a->at, sizeof *a->at * (size_t)(a->nat + 1));
            if (!grown)
                return cli_usage(NULL, "out of memory");
            a->at = grown;
            if (parse_triple("at", optarg, "m", a->at[a->nat]))
                return 2;
            a->nat++;
            break;
        }
        }
    }
    if (code != CLI_DONE)
        return code;
    if (cli_experiment_argument(a->cmd, argc, argv, &a->file))
        return 2;
    if ((a->extent || a->step) && a->cmd == &cli_field_command && !a->map)
        return cli_usage(a->cmd, "--extent and --step go with --map");
    if (a->points && a->map)
        return cli_usage(a->cmd, "give --points or --map, not both");
    if (a->points && (code = cli_read_points(a->points, &a->at, &a->nat)) != 0)
        return code;
    if (a->co.out_dir && !a->points && !a->map && a->cmd != &cli_reach_command)
        return cli_usage(a->cmd, "--out goes with --points (a CSV file)%s",
                         a->cmd == &cli_field_command ? " or --map (a folder)" : "");
    if (a->nat == 0 && a->cmd != &cli_reach_command && !a->map)
        return cli_usage(a->cmd, "give at least one point with --at X,Y,Z");
    if (a->loop && a->coil)
        return cli_usage(a->cmd, "give --loop or --coil, not both");
    if (a->sphere && a->dipole)
        return cli_usage(a->cmd, "give --sphere or --dipole, not both");
    return -1;
}

/* ---- the pot core: its field by the FEM, its force through the flight's table ------------ */

/* The experiment's pot core (when no --loop or --coil replaces it), and what stands for it
 * while a command runs: the FEM's solution for the magnet alone (its field), the flight,
 * which holds the FEM's force table (made once, then read from the cache). */
static struct felds_fem_solution pot_core_fem;
static int pot_core_solved;
static struct felds_flight pot_core_flight;
static int pot_core_flown;

static int uses_pot_core(const struct magnet_args *a, const struct felds_config *cfg)
{
    return !a->loop && !a->coil && cfg->magnet.model == FELDS_MAGNET_POT_CORE;
}

static int pot_core_field(const struct felds_config *cfg, struct felds_source *src)
{
    struct felds_error err;
    felds_error_clear(&err);
    struct felds_fem_model m;
    int st = felds_fem_model_from_config(cfg, NAN, 1e-3, &m, &err);
    if (st == FELDS_OK)
        st = felds_fem_solve_cached(&m.problem, &pot_core_fem, &err);
    felds_fem_model_free(&m);
    if (st != FELDS_OK)
        return cli_report(&err);
    pot_core_solved = 1;
    felds_source_map(src, felds_fem_map_field, &pot_core_fem, 0);
    return 0;
}

static const struct felds_force_table *pot_core_table(const struct felds_config *cfg, int *code)
{
    struct felds_error err;
    felds_error_clear(&err);
    if (felds_flight_from_config(cfg, NULL, &pot_core_flight, &err) != FELDS_OK) {
        *code = cli_report(&err);
        return NULL;
    }
    pot_core_flown = 1;
    if (!pot_core_flight.table)
        *code = cli_usage(NULL, "the pot core has no current: no force to show");
    return pot_core_flight.table;
}

/* Whichever of them the command made. */
static int pot_core_release(int code)
{
    if (pot_core_solved)
        felds_fem_free(&pot_core_fem);
    if (pot_core_flown)
        felds_flight_free(&pot_core_flight);
    pot_core_solved = pot_core_flown = 0;
    return code;
}

/* A pot core's forces are tabulated for the experiment's own probe. */
static int pot_core_probe_options(const struct magnet_args *a)
{
    if (a->sphere || a->shell || a->mu || a->saturation || a->dipole || a->axis || a->model)
        return cli_usage(a->cmd, "the pot core's forces are the FEM's for the experiment's own "
                                 "probe: change it with --set probe.*, or use --set "
                                 "magnet.model=coil for the bare coil");
    return 0;
}

/* The force at each point through the pot core's table: the points must lie in it. */
static int pot_core_forces(const struct magnet_args *a, const struct felds_config *cfg,
                           double (*f)[3])
{
    int code = pot_core_probe_options(a);
    const struct felds_force_table *t = code ? NULL : pot_core_table(cfg, &code);
    for (int i = 0; t && i < a->nat; i++) {
        const double *p = a->at[i];
        if (!felds_force_table_covers(t, p))
            return cli_usage(a->cmd,
                             "--at %g,%g,%g: outside the pot core's force table (up to %g m "
                             "from the axis, %g to %g m above the face)",
                             p[0], p[1], p[2], t->x1, t->z0, t->z1);
        felds_force_table_eval(t, p, f[i]);
    }
    return code;
}

/* The source from --loop/--coil, or the experiment's magnet. */
static int make_source(const struct magnet_args *a, const struct felds_config *cfg,
                       struct felds_source *src)
{
    struct felds_error err;
    felds_error_clear(&err);
    if (!a->loop && !a->coil) {
        double current;
        if (a->turns || a->current)
            return cli_usage(a->cmd, "--turns and --current go with --loop or --coil");
        if (uses_pot_core(a, cfg))
            return a->cmd == &cli_field_command ? pot_core_field(cfg, src) : 0;
        return felds_source_from_config(cfg, src, &current, &err) == FELDS_OK ? 0
                                                                              : cli_report(&err);
    }
    double current, turns = 1;
    if (!a->current)
        return cli_usage(a->cmd, "--current is required with --loop or --coil");
    if (cli_quantity("current", a->current, "A", &current))
        return 2;
    if (a->turns) {
        int n;
        if (cli_count("turns", a->turns, &n))
            return 2;
        turns = n;
    }
    if (a->loop) {
        double r;
        if (cli_quantity("loop", a->loop, "m", &r))
            return 2;
        felds_source_loop(src, r, current * turns);
    } else {
        double g[3];
        if (parse_triple("coil", a->coil, "m", g))
            return 2;
        felds_source_coil(src, g[0], g[1], g[2], turns, current);
    }
    if (felds_source_check(src, &err) != FELDS_OK) {
        felds_error_locate(&err, NULL, 0, a->loop ? "--loop" : "--coil");
        return cli_report(&err);
    }
    return 0;
}

static int prepare(int argc, char **argv, struct magnet_args *a, struct felds_config *cfg,
                   struct felds_source *src)
{
    int code = parse(argc, argv, a);
    if (code >= 0)
        return code;
    if ((code = cli_load_experiment(a->file, NULL, &a->co, cfg)) != 0)
        return code;
    return make_source(a, cfg, src);
}

static int field_map(struct magnet_args *a, const struct felds_config *cfg,
                     const struct felds_source *src);

/* A summary of a CSV written for --points. */
static void points_report(const struct magnet_args *a)
{
    if (a->co.json) {
        struct json j;
        json_init(&j, stdout);
        json_object_begin(&j, NULL);
        json_int(&j, "points", a->nat);
        json_string(&j, "file", a->co.out_dir);
        json_object_end(&j);
    } else {
        printf("%d points: wrote %s\n", a->nat, a->co.out_dir);
    }
}

/* 0 when the result at point i is finite; else the point named, exit 2: no NaN or infinity
 * reaches an output that the user did not ask for. */
static int finite_result(const struct magnet_args *a, int i, const double v[3], const char *what)
{
    if (isfinite(v[0]) && isfinite(v[1]) && isfinite(v[2]))
        return 0;
    if (a->points)
        return cli_usage(a->cmd, "%s: point %d (%g,%g,%g): the %s is not finite there", a->points,
                         i + 1, a->at[i][0], a->at[i][1], a->at[i][2], what);
    return cli_usage(a->cmd, "--at %g,%g,%g: the %s is not finite there", a->at[i][0],
                     a->at[i][1], a->at[i][2], what);
}

/* B and H at every point of --points into the CSV --out. */
static int field_points_file(const struct magnet_args *a, const double (*fields)[3])
{
    double *values = malloc(sizeof *values * 6 * (size_t)a->nat);
    if (!values)
        return cli_usage(NULL, "out of memory");
    for (int i = 0; i < a->nat; i++)
        for (int k = 0; k < 3; k++) {
            values[6 * (size_t)i + k] = fields[i][k];
            values[6 * (size_t)i + 3 + k] = fields[i][k] / FELDS_MU0;
        }
    static const char *const cols[] = {"bx_T", "by_T", "bz_T", "hx_A_m", "hy_A_m", "hz_A_m"};
    int code = cli_write_points(a->co.out_dir, cols, 6, (const double(*)[3])a->at, values, a->nat);
    free(values);
    if (code == 0)
        points_report(a);
    return code;
}

static int field_body(int argc, char **argv)
{
    struct magnet_args a = {.cmd = &cli_field_command};
    struct felds_config cfg;
    struct felds_source src;
    int code = prepare(argc, argv, &a, &cfg, &src);
    if (code >= 0 && code != 0) {
        free(a.at);
        return code;
    }
    if (a.map) {
        code = field_map(&a, &cfg, &src);
        free(a.at);
        return code;
    }
    double(*fields)[3] = calloc((size_t)a.nat, sizeof *fields);
    code = fields ? 0 : cli_usage(NULL, "out of memory");
    for (int i = 0; i < a.nat && code == 0; i++) {
        felds_field(&src, 1, a.at[i], fields[i]);
        code = finite_result(&a, i, fields[i], "field");
    }
    if (code != 0 || (a.points && a.co.out_dir)) {
        if (code == 0)
            code = field_points_file(&a, (const double(*)[3])fields);
        free(fields), free(a.at);
        return code;
    }
    struct json j;
    json_init(&j, stdout);
    if (a.co.json) {
        json_object_begin(&j, NULL);
        json_array_begin(&j, "points");
    } else {
        printf("%12s %12s %12s %24s %24s %24s\n", "x (m)", "y (m)", "z (m)", "Bx (T)", "By (T)",
               "Bz (T)");
    }
    for (int i = 0; i < a.nat; i++) {
        double *b = fields[i], h[3];
        for (int k = 0; k < 3; k++)
            h[k] = b[k] / FELDS_MU0;
        if (a.co.json) {
            json_object_begin(&j, NULL);
            json_numbers(&j, "at", a.at[i], 3);
            json_numbers(&j, "B", b, 3);
            json_numbers(&j, "H", h, 3);
            json_object_end(&j);
        } else {
            printf("%12.6g %12.6g %12.6g %24.17g %24.17g %24.17g\n", a.at[i][0], a.at[i][1],
                   a.at[i][2], b[0], b[1], b[2]);
        }
    }
    if (a.co.json) {
        json_array_end(&j);
        json_object_end(&j);
    }
    free(fields), free(a.at);
    return 0;
}

static int run_field(int argc, char **argv)
{
    return pot_core_release(field_body(argc, argv));
}

/* The probe from the options, else from the experiment. */
static int make_probe(const struct magnet_args *a, const struct felds_config *cfg,
                      struct felds_sphere *sphere, double moment[3], int *dipole, int *aligned)
{
    *dipole = a->dipole != NULL || (!a->sphere && cfg->probe.model == FELDS_PROBE_DIPOLE);
    *aligned = !a->axis;
    if (*dipole) {
        double m = cfg->probe.moment, axis[3] = {0, 0, 1};
        if (a->dipole && cli_quantity("dipole", a->dipole, "A m^2", &m))
            return 2;
        if (a->axis && parse_triple("moment-axis", a->axis, "", axis))
            return 2;
        double n = sqrt(axis[0] * axis[0] + axis[1] * axis[1] + axis[2] * axis[2]);
        if (!(n > 0))
            return cli_usage(a->cmd, "--moment-axis must not be zero");
        for (int k = 0; k < 3; k++)
            moment[k] = m * axis[k] / n;
        return 0;
    }
    struct felds_error err;
    felds_error_clear(&err);
    if (felds_sphere_from_config(cfg, sphere, &err) != FELDS_OK && !a->sphere)
        return cli_report(&err);
    if (a->sphere) {
        sphere->shell = 0;
        sphere->mu_r = 1000;
        sphere->saturation = 2.0;
        if (cli_quantity("sphere", a->sphere, "m", &sphere->radius))
            return 2;
    }
    if ((a->shell && cli_quantity("shell", a->shell, "m", &sphere->shell)) ||
        (a->mu && cli_quantity("mu-r", a->mu, "", &sphere->mu_r)) ||
        (a->saturation && cli_quantity("saturation", a->saturation, "T", &sphere->saturation)))
        return 2;
    if (!(sphere->radius > 0) || !(sphere->shell >= 0) || sphere->shell >= sphere->radius)
        return cli_usage(a->cmd, "the sphere needs a radius > 0 and 0 <= shell < radius");
    if (!(sphere->mu_r >= 1 && sphere->mu_r <= FELDS_MU_R_MAX))
        return cli_usage(a->cmd, "--mu-r must be between 1 and %g for soft iron", FELDS_MU_R_MAX);
    return 0;
}

static int parse_model(const struct magnet_args *a, enum felds_force_model *model)
{
    *model = FELDS_FORCE_MULTIPOLE;
    if (!a->model || strcmp(a->model, "multipole") == 0)
        return 0;
    if (strcmp(a->model, "dipole") == 0) {
        *model = FELDS_FORCE_DIPOLE;
        return 0;
    }
    return cli_usage(a->cmd, "--model must be multipole or dipole, not '%s'", a->model);
}

static void point_json(struct json *j, const double at[3], const double f[3],
                       const struct felds_force_result *r, const double torque[3])
{
    json_object_begin(j, NULL);
    json_numbers(j, "at", at, 3);
    json_numbers(j, "F", f, 3);
    if (torque) {
        json_numbers(j, "torque", torque, 3);
    } else {
        json_bool(j, "saturated", r->saturated);
        json_int(j, "order", r->order);
        json_number(j, "iron_field", r->iron_field);
    }
    json_object_end(j);
}

/* The force (and a dipole's torque) at every point of --points into the CSV --out. */
static int force_points_file(const struct magnet_args *a, double (*f)[3],
                             double (*torque)[3])
{
    int nc = torque ? 6 : 3;
    double *values = malloc(sizeof *values * (size_t)nc * (size_t)a->nat);
    if (!values)
        return cli_usage(NULL, "out of memory");
    for (int i = 0; i < a->nat; i++)
        for (int k = 0; k < 3; k++) {
            values[(size_t)i * nc + k] = f[i][k];
            if (torque)
                values[(size_t)i * nc + 3 + k] = torque[i][k];
        }
    static const char *const cols[] = {"fx_N", "fy_N", "fz_N", "tx_N_m", "ty_N_m", "tz_N_m"};
    int code = cli_write_points(a->co.out_dir, cols, nc, (const double(*)[3])a->at, values, a->nat);
    free(values);
    if (code == 0)
        points_report(a);
    return code;
}

static int force_body(int argc, char **argv)
{
    struct magnet_args a = {.cmd = &cli_force_command};
    struct felds_config cfg;
    struct felds_source src;
    struct felds_sphere sphere = {0};
    double moment[3];
    int dipole, aligned, code = prepare(argc, argv, &a, &cfg, &src);
    if (code == -1 || code == 0)
        code = make_probe(&a, &cfg, &sphere, moment, &dipole, &aligned);
    enum felds_force_model model = FELDS_FORCE_MULTIPOLE;
    if (code == 0)
        code = parse_model(&a, &model);
    if (code != 0) {
        free(a.at);
        return code;
    }
    /* all points are computed before anything is printed: one bad point, one message */
    double(*f)[3] = calloc((size_t)a.nat, sizeof *f), (*tq)[3] = calloc((size_t)a.nat, sizeof *tq);
    struct felds_force_result *res = calloc((size_t)a.nat, sizeof *res);
    struct felds_error err;
    felds_error_clear(&err);
    if (f && tq && res && uses_pot_core(&a, &cfg)) {
        code = pot_core_forces(&a, &cfg, f);
        dipole = 0;
        for (int i = 0; i < a.nat; i++)
            res[i].iron_field = NAN; /* the FEM's: not the series' */
    }
    for (int i = 0; f && tq && res && !uses_pot_core(&a, &cfg) && i < a.nat && code == 0; i++) {
        int st = dipole ? felds_dipole_force(&src, 1, moment, aligned, a.at[i], f[i], tq[i], &err)
                        : felds_sphere_force(&src, 1, &sphere, a.at[i], model, 0, &res[i], &err);
        if (st != FELDS_OK) {
            char where[FELDS_ERROR_KEY_MAX];
            if (a.points)
                snprintf(where, sizeof where, "%s: point %d (%g,%g,%g)", a.points, i + 1,
                         a.at[i][0], a.at[i][1], a.at[i][2]);
            else
                snprintf(where, sizeof where, "--at %g,%g,%g", a.at[i][0], a.at[i][1],
                         a.at[i][2]);
            felds_error_locate(&err, NULL, 0, where);
            code = cli_report(&err);
        } else if (!dipole) {
            memcpy(f[i], res[i].force, sizeof f[i]);
        }
    }
    if (!f || !tq || !res)
        code = cli_usage(NULL, "out of memory");
    for (int i = 0; code == 0 && i < a.nat; i++)
        if ((code = finite_result(&a, i, f[i], "force")) == 0 && dipole)
            code = finite_result(&a, i, tq[i], "torque");
    if (code == 0 && a.points && a.co.out_dir) {
        code = force_points_file(&a, f, dipole ? tq : NULL);
        free(f), free(tq), free(res), free(a.at);
        return code;
    }
    if (code == 0) {
        struct json j;
        json_init(&j, stdout);
        if (a.co.json) {
            json_object_begin(&j, NULL);
            json_array_begin(&j, "points");
        } else {
            printf("%12s %12s %12s %24s %24s %24s %s\n", "x (m)", "y (m)", "z (m)", "Fx (N)",
                   "Fy (N)", "Fz (N)", dipole ? "" : "saturated");
        }
        for (int i = 0; i < a.nat; i++) {
            if (a.co.json)
                point_json(&j, a.at[i], f[i], &res[i], dipole ? tq[i] : NULL);
            else
                printf("%12.6g %12.6g %12.6g %24.17g %24.17g %24.17g %s\n", a.at[i][0], a.at[i][1],
                       a.at[i][2], f[i][0], f[i][1], f[i][2],
                       dipole ? "" : (res[i].saturated ? "yes" : "no"));
        }
        if (a.co.json) {
            json_array_end(&j);
            json_object_end(&j);
        }
    }
    free(f);
    free(tq);
    free(res);
    free(a.at);
    return code;
}

static int run_force(int argc, char **argv)
{
    return pot_core_release(force_body(argc, argv));
}

/* ---- reach ------------------------------------------------------------------------------- */

struct reach_files {
    char path[4][FELDS_PATH_MAX];
    int n;
};

static const char *reach_path(struct reach_files *files, const char *dir, const char *name,
                              struct felds_error *err)
{
    char *slot = files->path[files->n];
    if (felds_output_join(slot, FELDS_PATH_MAX, dir, name, err) != FELDS_OK)
        return NULL;
    files->n++;
    return slot;
}

/* The attraction on the axis: CSV and figure. */
static int reach_axis_files(const struct felds_reach *r, const struct felds_reach_spec *spec,
                            const char *label, int dipole_model, const char *dir,
                            struct reach_files *files, struct felds_error *err)
{
    static double gap_mm[FELDS_REACH_AXIS_POINTS], fm[FELDS_REACH_AXIS_POINTS],
        fd[FELDS_REACH_AXIS_POINTS];
    for (int i = 0; i < FELDS_REACH_AXIS_POINTS; i++)
        gap_mm[i] = 1e3 * r->axis[i][0], fm[i] = 1e3 * r->axis[i][3], fd[i] = 1e3 * r->axis[i][4];
    static const char *const cols[] = {"gap_m", "z_m", "bz_T", "f_N", "f_dipole_model_N"};
    const char *csv = reach_path(files, dir, "reach_axis.csv", err);
    /* a dipole probe has no dipole model, a table no field: those columns stay empty (NaN) */
    int st = csv ? felds_csv_write(csv, cols, FELDS_PROFILE_COLUMNS, FELDS_REACH_AXIS_POINTS,
                                   &r->axis[0][0], err)
                 : FELDS_ERR_INVALID;
    if (st != FELDS_OK)
        return st;
    struct felds_plot_series series[2] = {
        {gap_mm, fm, FELDS_REACH_AXIS_POINTS, label, 0},
        {gap_mm, fd, FELDS_REACH_AXIS_POINTS, "point-dipole model", 1}};
    double line = 1e3 * spec->threshold;
    char title[128];
    snprintf(title, sizeof title, "Attraction on the axis; threshold %.3g mN", line);
    struct felds_plot plot = {.title = title,
                              .xlabel = "gap from the pole face (mm)",
                              .ylabel = "attractive force (mN)",
                              .series = series,
                              .nseries = dipole_model ? 2 : 1,
                              .hlines = &line,
                              .nhlines = 1,
                              .logy = 1};
    const char *png = reach_path(files, dir, "reach_axis.png", err);
    return png ? felds_plot_write(&plot, png, err) : FELDS_ERR_INVALID;
}

/* The threshold contour: CSV of segments and figure (in mm). */
static int reach_contour_files(const struct felds_reach *r, const struct felds_reach_spec *spec,
                               double face_radius, const char *dir, struct reach_files *files,
                               struct felds_error *err)
{
    int n = r->nsegments;
    struct felds_segment *mm = malloc(sizeof *mm * (size_t)(n + 1));
    double *rows = malloc(sizeof *rows * 4 * (size_t)(n + 1));
    int st = mm && rows ? FELDS_OK : felds_error_set(err, FELDS_ERR_NOMEM, "out of memory");
    for (int i = 0; st == FELDS_OK && i < n; i++) {
        const struct felds_segment *g = &r->segments[i];
        rows[4 * i] = g->x[0], rows[4 * i + 1] = g->z[0];
        rows[4 * i + 2] = g->x[1], rows[4 * i + 3] = g->z[1];
        for (int k = 0; k < 2; k++)
            mm[i].x[k] = 1e3 * g->x[k], mm[i].z[k] = 1e3 * g->z[k];
    }
    static const char *const cols[] = {"r0_m", "z0_m", "r1_m", "z1_m"};
    const char *csv = st == FELDS_OK ? reach_path(files, dir, "reach_contour.csv", err) : NULL;
    if (st == FELDS_OK)
        st = csv ? felds_csv_write(csv, cols, 4, n, rows, err) : FELDS_ERR_INVALID;
    free(rows);
    double face_r[2] = {0, 1e3 * face_radius}, face_z[2] = {0, 0};
    struct felds_plot_series face = {face_r, face_z, 2, "pole face", 0};
    char title[128];
    snprintf(title, sizeof title, "Probe centres where |F| = %.3g mN", 1e3 * spec->threshold);
    struct felds_plot plot = {.title = title,
                              .xlabel = "distance from the axis (mm)",
                              .ylabel = "height of the probe's centre above the face (mm)",
                              .series = &face,
                              .nseries = 1,
                              .segments = mm,
                              .nsegments = n,
                              .segments_label = "|F| = threshold",
                              .equal_axes = 1};
    const char *png = st == FELDS_OK ? reach_path(files, dir, "reach_contour.png", err) : NULL;
    if (st == FELDS_OK)
        st = png ? felds_plot_write(&plot, png, err) : FELDS_ERR_INVALID;
    free(mm);
    return st;
}

static void reach_report(const struct felds_reach *r, const struct felds_reach_spec *spec,
                         const struct reach_files *files, int json)
{
    if (r->lateral_at_edge)
        fprintf(stderr, "felds: warning: the contour meets the grid's edge at %.1f mm from the "
                        "axis: the lateral reach is larger (widen --extent)\n",
                1e3 * r->lateral);
    if (json) {
        struct json j;
        json_init(&j, stdout);
        json_object_begin(&j, NULL);
        json_number(&j, "threshold", spec->threshold);
        json_number(&j, "axial_reach", r->axial_gap);
        json_number(&j, "axial_reach_z", r->axial_z);
        json_number(&j, "lateral_reach", r->lateral);
        json_bool(&j, "lateral_reach_at_edge", r->lateral_at_edge);
        json_int(&j, "contour_segments", r->nsegments);
        json_array_begin(&j, "files");
        for (int i = 0; i < files->n; i++)
            json_string(&j, NULL, files->path[i]);
        json_array_end(&j);
        json_object_end(&j);
        return;
    }
    if (isnan(r->axial_gap))
        printf("the force stays below %.3g mN on the whole axis\n", 1e3 * spec->threshold);
    else
        printf("|F| >= %.3g mN up to a gap of %.2f mm on the axis (probe centre at z = %.2f "
               "mm)\n",
               1e3 * spec->threshold, 1e3 * r->axial_gap, 1e3 * r->axial_z);
    printf("contour: %d segments, reaching %s%.1f mm from the axis\nwrote:\n", r->nsegments,
           r->lateral_at_edge ? "beyond " : "", 1e3 * r->lateral);
    for (int i = 0; i < files->n; i++)
        printf("  %s\n", files->path[i]);
}

static int reach_body(int argc, char **argv)
{
    struct magnet_args a = {.cmd = &cli_reach_command};
    a.co.out_dir = "felds-out";
    static struct felds_config cfg;
    struct felds_source src;
    int code = prepare(argc, argv, &a, &cfg, &src), dipole, aligned;
    struct felds_probe_spec probe = {0};
    if (code == -1 || code == 0)
        code = make_probe(&a, &cfg, &probe.sphere, probe.moment, &dipole, &aligned);
    if (code == 0)
        code = parse_model(&a, &probe.model);
    struct felds_reach_spec spec;
    felds_reach_spec_default(&spec);
    if (code == 0 &&
        ((a.threshold && cli_quantity("threshold", a.threshold, "N", &spec.threshold)) ||
         (a.step && cli_quantity("step", a.step, "m", &spec.step))))
        code = 2;
    if (code == 0 && a.extent) {
        char buf[128];
        snprintf(buf, sizeof buf, "%s,0", a.extent); /* R,Z -> R,Z,0 for parse_triple */
        double e[3];
        if (parse_triple("extent", buf, "m", e))
            code = 2;
        spec.extent_r = e[0], spec.extent_z = e[1];
    }
    free(a.at);
    if (code != 0)
        return code;
    if (!(spec.threshold > 0) || !(spec.step > 0) || !(spec.extent_r > 0) ||
        !(spec.extent_z > 0.001))
        return cli_usage(a.cmd, "--threshold, --step and --extent must be > 0");
    probe.dipole = dipole, probe.aligned = aligned;
    if ((code = cli_make_out_dir(a.co.out_dir)) != 0)
        return code;
    struct felds_error err;
    felds_error_clear(&err);
    struct felds_reach r;
    struct reach_files files = {0};
    int st, pot_core = uses_pot_core(&a, &cfg);
    if (pot_core) {
        const struct felds_force_table *t = NULL;
        if ((code = pot_core_probe_options(&a)) != 0 || !(t = pot_core_table(&cfg, &code)))
            return code;
        st = felds_reach_from_table(t, cfg.probe.radius, &spec, &r, &err);
    } else {
        st = felds_reach_compute(&src, 1, &probe, &spec, &r, &err);
    }
    const char *label = pot_core ? "FEM (the flight's force table)"
                        : dipole ? "active dipole"
                                 : "multipole (exact)";
    if (st == FELDS_OK)
        st = reach_axis_files(&r, &spec, label, !dipole && !pot_core, a.co.out_dir, &files, &err);
    if (st == FELDS_OK)
        st = reach_contour_files(&r, &spec, cfg.magnet.coil.r_outer, a.co.out_dir, &files, &err);
    if (st == FELDS_OK)
        reach_report(&r, &spec, &files, a.co.json);
    felds_reach_free(&r);
    return st == FELDS_OK ? 0 : cli_report(&err);
}

static int run_reach(int argc, char **argv)
{
    return pot_core_release(reach_body(argc, argv));
}

/* ---- field maps ------------------------------------------------------------------------------ */

static int field_map_files(const struct felds_field_map *m, int arrows, const char *csv,
                           const char *png, struct felds_error *err)
{
    static const char *const cols[] = {"x_m", "z_m", "bx_T", "bz_T", "b_T"};
    int st = felds_csv_write(csv, cols, 5, m->nx * m->nz, m->table, err);
    struct felds_plot_map map = {.title = "|B| and field lines; arrows: direction of the "
                                          "force on the probe",
                                 .xlabel = "x (mm)",
                                 .zlabel = "z (mm), pole face at 0",
                                 .colour_label = "|B| (T)",
                                 .nx = m->nx,
                                 .nz = m->nz,
                                 .x0 = 1e3 * m->x0,
                                 .x1 = 1e3 * (m->x0 + (m->nx - 1) * m->step),
                                 .z0 = 1e3 * m->z0,
                                 .z1 = 1e3 * (m->z0 + (m->nz - 1) * m->step),
                                 .values = m->b,
                                 .log_colour = 1,
                                 .lines = m->psi,
                                 .nlevels = 24,
                                 .ux = arrows ? m->ux : NULL,
                                 .uz = arrows ? m->uz : NULL,
                                 .arrow_step = m->arrow_step};
    return st == FELDS_OK ? felds_plot_map_write(&map, png, err) : st;
}

/* |B| over the x-z plane with field lines and the direction of the force on the probe. */
static int field_map(struct magnet_args *a, const struct felds_config *cfg,
                     const struct felds_source *src)
{
    struct felds_field_map_spec spec = {0.08, 0.12, 0.001, 0};
    if (a->extent) {
        char buf[128];
        double ext[3];
        snprintf(buf, sizeof buf, "%s,0", a->extent);
        if (parse_triple("extent", buf, "m", ext))
            return 2;
        spec.extent_x = ext[0], spec.extent_z = ext[1];
    }
    if (a->step && cli_quantity("step", a->step, "m", &spec.step))
        return 2;
    spec.depth = cfg->magnet.model == FELDS_MAGNET_COIL ? cfg->magnet.coil.length : 0.0;
    struct felds_sphere sphere;
    int arrows = felds_sphere_from_config(cfg, &sphere, NULL) == FELDS_OK;
    struct felds_error err;
    felds_error_clear(&err);
    struct felds_field_map m;
    int st = felds_field_map_compute(src, 1, arrows ? &sphere : NULL, &spec, &m, &err);
    if (st == FELDS_ERR_INVALID)
        return cli_usage(a->cmd, "--extent and --step give no usable grid");
    if (st != FELDS_OK)
        return cli_report(&err);
    char csv[FELDS_PATH_MAX], png[FELDS_PATH_MAX];
    const char *dir = a->co.out_dir ? a->co.out_dir : "felds-out";
    int code = cli_make_out_dir(dir);
    if (code == 0 && (felds_output_join(csv, sizeof csv, dir, "field_map.csv", &err) ||
                      felds_output_join(png, sizeof png, dir, "field_map.png", &err) ||
                      field_map_files(&m, arrows, csv, png, &err)))
        code = cli_report(&err);
    if (code == 0 && a->co.json) {
        struct json j;
        json_init(&j, stdout);
        json_object_begin(&j, NULL);
        json_int(&j, "nx", m.nx);
        json_int(&j, "nz", m.nz);
        json_array_begin(&j, "files");
        json_string(&j, NULL, csv);
        json_string(&j, NULL, png);
        json_array_end(&j);
        json_object_end(&j);
    } else if (code == 0) {
        printf("field map %d x %d: wrote\n  %s\n  %s\n", m.nx, m.nz, csv, png);
    }
    felds_field_map_free(&m);
    return code;
}
