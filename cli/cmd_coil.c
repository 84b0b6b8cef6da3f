/* felds CLI — `felds coil design`: a round-wire coil from its electrical specification. */
#include "cli.h"
#include "json.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

static int run(int argc, char **argv);

static const char help_text[] =
    "usage: felds coil design [FILE] [options]\n\n"
    "Designs a round-wire coil from its electrical specification (thesis §2.1, Table 2.1):\n"
    "turns, winding length, layers, wire length, resistance, current, power, copper mass and\n"
    "current density. Unset options come from the magnet coil of FILE (default: the built-in\n"
    "FELDs 2014 magnet, 12 V, 0.6 mm wire, 20-35 mm, 1100 turns).\n\n"
    "options (quantities take units: 20mm, \"0.6 mm\", 12V; a bare number is SI):\n"
    "  --voltage V          supply voltage across the coil\n"
    "  --current I          impose the current instead (the voltage then follows)\n"
    "  --wire-diameter d    conductor diameter\n"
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
                                             "design a coil from its electrical "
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
    optind = 1;
    opterr = 0;
    while ((c = getopt_long(argc, argv, "", options, NULL)) != -1) {
        if (c == '?')
            return cli_bad_option(&cli_coil_command, argv);
        if (cli_common_option(&a->co, c, optarg, &cli_coil_command, &code)) {
            if (code >= 0)
                return code;
        } else if (c == OPT_KEEP) {
            a->keep_from = optarg;
        } else {
            a->text[c - OPT_VOLTAGE] = optarg;
        }
    }
    if (optind < argc)
        a->file = argv[optind++];
    if (optind < argc)
        return cli_usage(&cli_coil_command, "unexpected argument '%s'", argv[optind]);
    return -1;
}

/* Applies the options given on the command line over spec. */
static int apply_options(const struct coil_args *a, struct felds_coil_spec *spec)
{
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
    if (a->text[OPT_LENGTH - OPT_VOLTAGE] && !a->text[OPT_TURNS - OPT_VOLTAGE])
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
    int code = cli_load_experiment(strcmp(from, "default") == 0 ? NULL : from, &none, &cfg);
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
    if ((code = cli_load_experiment(a.file, &a.co, &cfg)) != 0)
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

static int run(int argc, char **argv)
{
    if (argc < 2 || strcmp(argv[1], "--help") == 0) {
        cli_print_help(&cli_coil_command);
        return argc < 2 ? 2 : 0;
    }
    if (strcmp(argv[1], "design") == 0)
        return design(argc - 1, argv + 1);
    return cli_usage(&cli_coil_command, "unknown coil command '%s'", argv[1]);
}
