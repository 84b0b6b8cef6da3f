/* felds CLI — `felds coil design`: a round-wire coil from its electrical specification. */
#include "cli.h"
#include "felds/reach.h"
#include "json.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

static int run(int argc, char **argv);

static const char help_text[] =
    "usage: felds coil design [FILE] [options]\n"
    "       felds coil compare [FILE] [--geometry R_IN,R_OUT ...] [--out DIR]\n"
    "                          [--json]\n\n"
    "compare: coils of the given winding radii with the electrical specification of FILE's\n"
    "coil (same resistance, voltage, current and power; thesis §6.1.2, Fig. 6.5), each with\n"
    "its face at z = 0: their axial field and the exact force on FILE's probe along the axis,\n"
    "with the reach at 15 mN (the launcher's perturbation). Default geometries: 20-35, 35-50 and\n"
    "50-65 mm (the thesis's same width at three radii). Writes coil_compare.csv,\n"
    "coil_compare_field.png and coil_compare_force.png to DIR (default felds-out).\n\n"
    "design:\n"
    "Designs a round-wire coil from its electrical specification (thesis §2.1, Table 2.1):\n"
    "turns, winding length, layers, wire length, resistance, current, power, copper mass and\n"
    "current density. Unset options come from the magnet coil of FILE (default: the built-in\n"
    "FELDs 2014 magnet, 12 V, 0.6 mm wire, 20-35 mm, 1100 turns).\n\n"
    "options (quantities take units: 20mm, \"0.6 mm\", 12V; a bare number is SI):\n"
    "  --voltage V          supply voltage across the coil\n"
    "  --current I          impose the current instead (the voltage then follows)\n"
    "  --wire-diameter d    conductor diameter, with its unit (0.6mm: a bare number is refused)\n"
    "  --r-inner a          inner winding radius\n"
    "  --r-outer b          outer winding radius\n"
    "  --turns N            number of turns (the winding length follows)\n"
    "  --length L           winding length (the turns follow, rounded down)\n"
    "  --resistivity rho    conductor resistivity (default 1.68e-8 Ohm m, copper at 20 degC)\n"
    "  --fill f             copper area / winding window area (default pi/4 = 0.785:\n"
    "                       layer-wound round wire, square packing)\n"
    "  --keep-electrical FROM\n"
    "                       re-design for the given geometry with the resistance and voltage\n"
    "                       of the coil of experiment file FROM ('default': the built-in one),\n"
    "                       so current and power stay the same (thesis §6.1.2)\n"
    "  --set key=value      override an experiment value; repeatable\n"
    "  --json               print one JSON object (SI units)\n"
    "  --help               this text\n\n"
    "JSON keys: turns, length, layers, turns_per_layer, mean_turn_length, wire_length,\n"
    "wire_area, resistance, voltage, current, power, copper_mass, current_density,\n"
    "wire_current_density, centre_field; with --keep-electrical also kept_from.\n"
    "Model and its departures from the thesis: docs/coil-design.md.\n";

const struct cli_command cli_coil_command = {"coil", run,
                                             "design or compare coils of one electrical "
                                             "specification",
                                             help_text};

enum {
    OPT_VOLTAGE = OPT_FIRST_COMMAND_OPTION,
    OPT_CURRENT,
    OPT_WIRE,
    OPT_RIN,
    OPT_ROUT,
    OPT_TURNS,
    OPT_LENGTH,
    OPT_RESISTIVITY,
    OPT_FILL,
    OPT_KEEP
};

struct coil_args {
    struct cli_common co;
    const char *file, *keep_from;
    const char *text[OPT_KEEP - OPT_VOLTAGE]; /* option texts, NULL when not given */
};

static const struct {
    const char *name, *unit;
    size_t offset; /* into struct felds_coil_spec; turns is handled apart */
} quantity_options[] = {
    {"voltage", "V", offsetof(struct felds_coil_spec, voltage)},
    {"current", "A", offsetof(struct felds_coil_spec, current)},
    {"wire-diameter", "m", offsetof(struct felds_coil_spec, wire_diameter)},
    {"r-inner", "m", offsetof(struct felds_coil_spec, r_inner)},
    {"r-outer", "m", offsetof(struct felds_coil_spec, r_outer)},
    {"turns", NULL, 0},
    {"length", "m", offsetof(struct felds_coil_spec, length)},
    {"resistivity", "Ohm m", offsetof(struct felds_coil_spec, resistivity)},
    {"fill", "", offsetof(struct felds_coil_spec, fill)},
};

static int parse(int argc, char **argv, struct coil_args *a)
{
    static const struct option options[] = {
        {"voltage", required_argument, NULL, OPT_VOLTAGE},
        {"current", required_argument, NULL, OPT_CURRENT},
        {"wire-diameter", required_argument, NULL, OPT_WIRE},
        {"r-inner", required_argument, NULL, OPT_RIN},
        {"r-outer", required_argument, NULL, OPT_ROUT},
        {"turns", required_argument, NULL, OPT_TURNS},
        {"length", required_argument, NULL, OPT_LENGTH},
        {"resistivity", required_argument, NULL, OPT_RESISTIVITY},
        {"fill", required_argument, NULL, OPT_FILL},
        {"keep-electrical", required_argument, NULL, OPT_KEEP},
        CLI_COMMON_OPTIONS,
        {0, 0, 0, 0}};
    int c, code;
    cli_options_begin();
    while ((code = cli_next_option(argc, argv, options, &cli_coil_command, &a->co, &c)) ==
           CLI_OPTION) {
        if (c == OPT_KEEP) {
            a->keep_from = optarg;
        } else {
            a->text[c - OPT_VOLTAGE] = optarg;
        }
    }
    if (code != CLI_DONE)
        return code;
    if (cli_experiment_argument(&cli_coil_command, argc, argv, &a->file))
        return 2;
    return -1;
}

/* Applies the options given on the command line over spec. */
static int apply_options(const struct coil_args *a, struct felds_coil_spec *spec)
{
    if (a->text[OPT_LENGTH - OPT_VOLTAGE] && a->text[OPT_TURNS - OPT_VOLTAGE])
        return cli_usage(&cli_coil_command, "give --turns or --length, not both (each sets the "
                                             "other)");
    for (size_t i = 0; i < sizeof quantity_options / sizeof quantity_options[0]; i++) {
        const char *text = a->text[i];
        if (!text)
            continue;
        if (!quantity_options[i].unit) {
            if (cli_count("turns", text, &spec->turns))
                return 2;
            continue;
        }
        double *dst = (double *)((char *)spec + quantity_options[i].offset);
        if (cli_quantity(quantity_options[i].name, text, quantity_options[i].unit, dst))
            return 2;
    }
    if (a->text[OPT_LENGTH - OPT_VOLTAGE])
        spec->turns = 0; /* the length decides the turns */
    if (a->text[OPT_VOLTAGE - OPT_VOLTAGE] && !a->text[OPT_CURRENT - OPT_VOLTAGE])
        spec->current = NAN; /* a voltage given here drives the coil */
    return 0;
}

static int design_error(struct felds_error *err)
{
    if (err->key[0]) {
        char key[FELDS_ERROR_KEY_MAX];
        key[0] = key[1] = '-';
        for (size_t i = 0; i + 3 < sizeof key; i++)
            if ((key[i + 2] = err->key[i] == '_' ? '-' : err->key[i]) == '\0')
                break;
        key[sizeof key - 1] = '\0';
        memcpy(err->key, key, sizeof key);
    }
    return cli_report(err);
}

static void print_json(const struct felds_coil_design *d, double centre_field,
                       const struct felds_coil_design *from)
{
    struct json j;
    json_init(&j, stdout);
    json_object_begin(&j, NULL);
    json_int(&j, "turns", d->turns);
    json_number(&j, "length", d->length);
    json_number(&j, "layers", d->layers);
    json_number(&j, "turns_per_layer", d->turns_per_layer);
    json_number(&j, "mean_turn_length", d->mean_turn_length);
    json_number(&j, "wire_length", d->wire_length);
    json_number(&j, "wire_area", d->wire_area);
    json_number(&j, "resistance", d->resistance);
    json_number(&j, "voltage", d->voltage);
    json_number(&j, "current", d->current);
    json_number(&j, "power", d->power);
    json_number(&j, "copper_mass", d->copper_mass);
    json_number(&j, "current_density", d->current_density);
    json_number(&j, "wire_current_density", d->wire_current_density);
    json_number(&j, "centre_field", centre_field);
    if (from) {
        json_object_begin(&j, "kept_from");
        json_int(&j, "turns", from->turns);
        json_number(&j, "resistance", from->resistance);
        json_number(&j, "voltage", from->voltage);
        json_number(&j, "current", from->current);
        json_number(&j, "power", from->power);
        json_object_end(&j);
    }
    json_object_end(&j);
}

static void print_text(const struct felds_coil_design *d, double centre_field,
                       const struct felds_coil_design *from)
{
    if (from)
        printf("same resistance and voltage as the coil of %d turns (%.4g Ohm, %.4g V):\n",
               from->turns, from->resistance, from->voltage);
    printf("turns              %d\n", d->turns);
    printf("winding length     %.2f mm\n", 1e3 * d->length);
    printf("layers             %.1f (%.1f turns each)\n", d->layers, d->turns_per_layer);
    printf("mean turn length   %.1f mm\n", 1e3 * d->mean_turn_length);
    printf("wire length        %.1f m\n", d->wire_length);
    printf("resistance         %.3f Ohm\n", d->resistance);
    printf("voltage            %.3f V\n", d->voltage);
    printf("current            %.4f A\n", d->current);
    printf("power              %.2f W\n", d->power);
    printf("copper mass        %.1f g\n", 1e3 * d->copper_mass);
    printf("current density    %.3f A/mm^2 in the window, %.3f A/mm^2 in the wire\n",
           1e-6 * d->current_density, 1e-6 * d->wire_current_density);
    printf("field at centre    %.3f mT (air core)\n", 1e3 * centre_field);
}

/* The design of the coil of experiment FROM ("default" is the built-in one). */
static int design_from(const char *from, struct felds_coil_design *d)
{
    struct cli_common none = {0};
    struct felds_config cfg;
    int code = cli_load_experiment(strcmp(from, "default") == 0 ? NULL : from, NULL, &none, &cfg);
    if (code)
        return code;
    struct felds_coil_spec spec;
    struct felds_error err;
    felds_error_clear(&err);
    felds_coil_spec_from_config(&cfg, &spec);
    return felds_coil_design(&spec, d, &err) == FELDS_OK ? 0 : design_error(&err);
}

static int design(int argc, char **argv)
{
    struct coil_args a = {0};
    int code = parse(argc, argv, &a);
    if (code >= 0)
        return code;
    struct felds_config cfg;
    if ((code = cli_load_experiment(a.file, NULL, &a.co, &cfg)) != 0)
        return code;
    struct felds_coil_spec spec;
    felds_coil_spec_from_config(&cfg, &spec);
    if ((code = apply_options(&a, &spec)) != 0)
        return code;

    struct felds_coil_design d, from;
    struct felds_error err;
    felds_error_clear(&err);
    if (a.keep_from) {
        if ((code = design_from(a.keep_from, &from)) != 0)
            return code;
        if (!a.text[OPT_WIRE - OPT_VOLTAGE])
            spec.wire_diameter = sqrt(4.0 * from.wire_area / FELDS_PI);
        if (felds_coil_redesign(&from, &spec, &d, &err) != FELDS_OK)
            return design_error(&err);
    } else if (felds_coil_design(&spec, &d, &err) != FELDS_OK) {
        return design_error(&err);
    }
    double b0 =
        felds_thick_coil_axial_field(spec.r_inner, spec.r_outer, d.length, d.turns, d.current, 0.0);
    if (a.co.json)
        print_json(&d, b0, a.keep_from ? &from : NULL);
    else
        print_text(&d, b0, a.keep_from ? &from : NULL);
    return 0;
}

/* ---- compare ------------------------------------------------------------------------------ */

enum { MAX_GEOMETRIES = 8, CURVE_POINTS = 150 };

struct compared {
    double r_inner, r_outer;
    struct felds_coil_design d;
    struct felds_source src;
    double gap_mm[CURVE_POINTS], bz_mt[CURVE_POINTS], f_mn[CURVE_POINTS];
    double reach;
    char label[48];
};

static int compare_curves(struct compared *c, const struct felds_sphere *sphere,
                          struct felds_error *err)
{
    felds_source_coil(&c->src, c->r_inner, c->r_outer, c->d.length, c->d.turns, c->d.current);
    const double centre[3] = {0, 0, -0.5 * c->d.length}, axis[3] = {0, 0, 1};
    felds_source_place(&c->src, centre, axis);
    struct felds_probe_spec probe = {.sphere = *sphere, .model = FELDS_FORCE_MULTIPOLE};
    double p[CURVE_POINTS][FELDS_PROFILE_COLUMNS];
    int st = felds_axial_profile(&c->src, 1, &probe, sphere->radius, 1e-3, 1e-3 * CURVE_POINTS,
                                 CURVE_POINTS, 0, p, err);
    if (st != FELDS_OK)
        return st;
    for (int i = 0; i < CURVE_POINTS; i++) /* the figures in mm, mT and mN */
        c->gap_mm[i] = 1e3 * p[i][0], c->bz_mt[i] = 1e3 * p[i][2], c->f_mn[i] = 1e3 * p[i][3];
    return felds_reach_gap(&c->src, 1, &probe, FELDS_PERTURBATION_FORCE, sphere->radius,
                           &c->reach, err);
}

static int compare_files(const char *dir, struct compared *c, int n, char files[3][FELDS_PATH_MAX],
                         struct felds_error *err)
{
    static double rows[MAX_GEOMETRIES * CURVE_POINTS][5];
    for (int k = 0; k < n; k++)
        for (int i = 0; i < CURVE_POINTS; i++) {
            double *row = rows[k * CURVE_POINTS + i];
            row[0] = k, row[1] = c[k].r_inner, row[2] = 1e-3 * c[k].gap_mm[i];
            row[3] = 1e-3 * c[k].bz_mt[i], row[4] = -1e-3 * c[k].f_mn[i];
        }
    static const char *const cols[] = {"coil", "r_inner_m", "z_m", "bz_T", "fz_N"};
    static const char *const names[3] = {"coil_compare.csv", "coil_compare_field.png",
                                         "coil_compare_force.png"};
    for (int f = 0; f < 3; f++)
        if (felds_output_join(files[f], FELDS_PATH_MAX, dir, names[f], err) != FELDS_OK)
            return FELDS_ERR_INVALID;
    int st = felds_csv_write(files[0], cols, 5, n * CURVE_POINTS, &rows[0][0], err);
    struct felds_plot_series field[MAX_GEOMETRIES], force[MAX_GEOMETRIES];
    for (int k = 0; k < n; k++) {
        field[k] = (struct felds_plot_series){c[k].gap_mm, c[k].bz_mt, CURVE_POINTS, c[k].label, 0};
        force[k] = (struct felds_plot_series){c[k].gap_mm, c[k].f_mn, CURVE_POINTS, c[k].label, 0};
    }
    struct felds_plot pf = {.title = "Same electrical specification: field on the axis",
                            .xlabel = "distance from the face (mm)",
                            .ylabel = "B_z (mT)",
                            .series = field,
                            .nseries = n};
    double threshold = 1e3 * FELDS_PERTURBATION_FORCE;
    struct felds_plot pm = {.title = "Same electrical specification: force on the probe",
                            .xlabel = "gap from the face (mm)",
                            .ylabel = "attractive force (mN)",
                            .series = force,
                            .nseries = n,
                            .hlines = &threshold,
                            .nhlines = 1,
                            .logy = 1};
    if (st == FELDS_OK)
        st = felds_plot_write(&pf, files[1], err);
    if (st == FELDS_OK)
        st = felds_plot_write(&pm, files[2], err);
    return st;
}

static int compare(int argc, char **argv)
{
    static const struct option options[] = {
        {"geometry", required_argument, NULL, OPT_VOLTAGE}, CLI_COMMON_OPTIONS, {0, 0, 0, 0}};
    struct cli_common co = {.out_dir = "felds-out"};
    static struct compared c[MAX_GEOMETRIES];
    int n = 0, opt, code;
    cli_options_begin();
    while ((code = cli_next_option(argc, argv, options, &cli_coil_command, &co, &opt)) ==
           CLI_OPTION) {
        char buf[128], *comma;
        snprintf(buf, sizeof buf, "%s", optarg);
        if (n == MAX_GEOMETRIES || !(comma = strchr(buf, ',')))
            return cli_usage(&cli_coil_command, "--geometry R_IN,R_OUT, at most %d of them",
                             MAX_GEOMETRIES);
        *comma = '\0';
        if (cli_quantity("geometry", buf, "m", &c[n].r_inner) ||
            cli_quantity("geometry", comma + 1, "m", &c[n].r_outer))
            return 2;
        n++;
    }
    if (code != CLI_DONE)
        return code;
    const char *file;
    if (cli_experiment_argument(&cli_coil_command, argc, argv, &file))
        return 2;
    if (n == 0) {
        const double defaults[3][2] = {{0.020, 0.035}, {0.035, 0.050}, {0.050, 0.065}};
        for (n = 0; n < 3; n++)
            c[n].r_inner = defaults[n][0], c[n].r_outer = defaults[n][1];
    }
    struct felds_config cfg;
    if ((code = cli_load_experiment(file, NULL, &co, &cfg)) != 0)
        return code;
    struct felds_coil_spec spec;
    struct felds_coil_design from;
    struct felds_sphere sphere;
    struct felds_error err;
    felds_error_clear(&err);
    felds_coil_spec_from_config(&cfg, &spec);
    if (felds_coil_design(&spec, &from, &err) != FELDS_OK)
        return design_error(&err);
    if (felds_sphere_from_config(&cfg, &sphere, &err) != FELDS_OK)
        return cli_report(&err);
    for (int k = 0; k < n; k++) {
        spec.r_inner = c[k].r_inner, spec.r_outer = c[k].r_outer;
        if (felds_coil_redesign(&from, &spec, &c[k].d, &err) != FELDS_OK)
            return design_error(&err);
        snprintf(c[k].label, sizeof c[k].label, "%.0f-%.0f mm, %d turns", 1e3 * c[k].r_inner,
                 1e3 * c[k].r_outer, c[k].d.turns);
        if (compare_curves(&c[k], &sphere, &err) != FELDS_OK)
            return cli_report(&err);
    }
    char files[3][FELDS_PATH_MAX];
    if ((code = cli_make_out_dir(co.out_dir)) != 0)
        return code;
    if (compare_files(co.out_dir, c, n, files, &err) != FELDS_OK)
        return cli_report(&err);
    if (co.json) {
        struct json j;
        json_init(&j, stdout);
        json_object_begin(&j, NULL);
        json_array_begin(&j, "coils");
        for (int k = 0; k < n; k++) {
            json_object_begin(&j, NULL);
            json_number(&j, "r_inner", c[k].r_inner);
            json_number(&j, "r_outer", c[k].r_outer);
            json_int(&j, "turns", c[k].d.turns);
            json_number(&j, "length", c[k].d.length);
            json_number(&j, "resistance", c[k].d.resistance);
            json_number(&j, "current", c[k].d.current);
            json_number(&j, "power", c[k].d.power);
            json_number(&j, "face_field", 1e-3 * c[k].bz_mt[0]);
            json_number(&j, "axial_reach", c[k].reach);
            json_object_end(&j);
        }
        json_array_end(&j);
        json_array_begin(&j, "files");
        for (int f = 0; f < 3; f++)
            json_string(&j, NULL, files[f]);
        json_array_end(&j);
        json_object_end(&j);
        return 0;
    }
    printf("%-24s %8s %9s %9s %12s %14s\n", "coil", "length", "current", "power", "field@1mm",
           "reach@15mN");
    for (int k = 0; k < n; k++)
        printf("%-24s %6.1f mm %7.4f A %7.2f W %9.3f mT %11.2f mm\n", c[k].label,
               1e3 * c[k].d.length, c[k].d.current, c[k].d.power, c[k].bz_mt[0],
               1e3 * (c[k].reach));
    printf("wrote:\n  %s\n  %s\n  %s\n", files[0], files[1], files[2]);
    return 0;
}

static int run(int argc, char **argv)
{
    static const struct cli_subcommand subs[] = {{"design", design}, {"compare", compare}};
    return cli_dispatch(&cli_coil_command, subs, 2, argc, argv);
}
