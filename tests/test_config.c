/* Experiment files: the built-in default against the thesis, the YAML round trip, --set,
 * and every kind of bad input with the line and key it must name. */
#include "felds_test.h"

#include "felds/config.h"
#include "felds/constants.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* A small valid experiment; tests break one thing in it at a time. */
static const char minimal[] = "felds: 1\n"
                              "environment:\n"
                              "  duration: 4.74 s\n"
                              "magnet:\n"
                              "  model: coil\n"
                              "  coil:\n"
                              "    r_inner: 20 mm\n"
                              "    r_outer: 35 mm\n"
                              "    turns: 1100\n"
                              "    wire_diameter: 0.6 mm\n"
                              "  supply:\n"
                              "    voltage: 12 V\n"
                              "probe:\n"
                              "  model: sphere\n"
                              "  radius: 25 mm\n"
                              "  mass: 150 g\n"
                              "gun:\n"
                              "  distance: 34 cm\n"
                              "tether:\n"
                              "  length: 55 cm\n";

/* Loads text (and finishes it); returns the status and leaves the error in *err. */
static int load(const char *text, struct felds_config *cfg, struct felds_error *err)
{
    felds_error_clear(err);
    int st = felds_config_load_string(cfg, text, strlen(text), "exp.yaml", err);
    return st == FELDS_OK ? felds_config_finish(cfg, err) : st;
}

/* minimal with the line that starts with `find` replaced by `replace` ("" drops it). */
static char *edited(const char *find, const char *replace)
{
    static char buf[4096];
    const char *at = strstr(minimal, find);
    if (!at)
        fail_msg("no '%s' in the minimal experiment", find);
    const char *eol = strchr(at, '\n') + 1;
    snprintf(buf, sizeof buf, "%.*s%s%s", (int)(at - minimal), minimal, replace, eol);
    return buf;
}

static void expect_error(const char *text, int status, int line, const char *key, const char *words)
{
    struct felds_config cfg;
    struct felds_error err;
    int st = load(text, &cfg, &err);
    char msg[1024];
    felds_error_format(&err, msg, sizeof msg);
    if (st != status)
        fail_msg("status %d (%s), expected %d; message: %s", st, felds_status_text(st), status,
                 msg);
    if (line >= 0 && err.line != line)
        fail_msg("line %d, expected %d; message: %s", err.line, line, msg);
    if (key && strcmp(err.key, key) != 0)
        fail_msg("key '%s', expected '%s'; message: %s", err.key, key, msg);
    if (words && !strstr(msg, words))
        fail_msg("message '%s' lacks '%s'", msg, words);
}

static void test_default_is_felds_2014(void **state)
{
    (void)state;
    struct felds_config c;
    struct felds_error err;
    assert_int_equal(felds_config_default(&c, &err), FELDS_OK);
    assert_int_equal(c.magnet.model, FELDS_MAGNET_POT_CORE); /* as flown */
    assert_rel(c.magnet.coil.r_inner, 0.020, 1e-15); /* Table 2.1 */
    assert_rel(c.magnet.coil.r_outer, 0.035, 1e-15);
    assert_int_equal(c.magnet.coil.turns, 1100);
    assert_rel(c.magnet.coil.wire_diameter, 0.6e-3, 1e-15);
    assert_rel(c.magnet.supply.voltage, 12, 0);
    assert_true(isnan(c.magnet.supply.current));
    /* derived: 1100 turns of 0.6 mm wire in square packing over a 15 mm build = 26.4 mm */
    assert_rel(c.magnet.coil.length, 1100 * 0.36e-6 / 0.015, 1e-12);
    assert_rel(c.probe.radius, 0.025, 1e-15); /* 5 cm sphere, 3 mm shell */
    assert_rel(c.probe.shell, 0.003, 1e-15);
    assert_rel(c.probe.mass, 0.218, 1e-15); /* weighed, §5.3.1 */
    assert_rel(c.gun.friction, 0.1, 1e-15);  /* §3.4.3 */
    assert_rel(c.gun.distance, 0.34, 1e-15);
    assert_rel(c.tether.length, 0.55, 1e-15);
    assert_rel(c.environment.duration, 4.74, 1e-15);
    assert_rel(c.environment.air_density, 1.225, 1e-15);
    assert_int_equal(c.n_cameras, 4);
    assert_rel(c.cameras[0].fps, 1000, 0);
    assert_int_equal(c.cameras[2].width, 1280);
    /* Table 4.1 */
    static const double s_mm[] = {21, 12, 12, 12, 12}, d_cm[] = {34, 34, 34, 34, 41};
    static const double psi[] = {0, 0, 0, 2.5, 2.5};
    static const int r[] = {1, 1, 1, 1, 2}, y[] = {1, 1, 1, 0, 0};
    assert_int_equal(c.n_drops, 5);
    for (int i = 0; i < 5; i++) {
        char name[8];
        snprintf(name, sizeof name, "drop%d", i + 1);
        const struct felds_drop *d = felds_config_find_drop(&c, name);
        assert_non_null(d);
        assert_rel(d->compression, 1e-3 * s_mm[i], 1e-14);
        assert_rel(d->distance, 1e-2 * d_cm[i], 1e-14);
        assert_rel(d->misalignment, psi[i] * FELDS_PI / 180, 1e-14);
        assert_int_equal(d->release, r[i]);
        assert_int_equal(d->docked, y[i]);
        assert_int_equal(d->jammed, i >= 3); /* §4.1 */
    }
    /* the tether's friction found from each drop's video (§5.1.2-5.1.6, §5.2.1) */
    static const double axial_mN[] = {10, 6, 3, 6, 6}, lateral_mN[] = {0.5, 0.8, 0.1, 0, 0};
    static const double window_s[] = {0.4, 1.0, 0.45, 1.5, 1.0};
    for (int i = 0; i < 5; i++) {
        const struct felds_drop *d = &c.drops[i];
        assert_rel(d->tether_friction, 1e-3 * axial_mN[i], 1e-14);
        assert_rel(d->lateral_friction, 1e-3 * lateral_mN[i], 1e-14);
        assert_rel(d->friction_time, window_s[i], 1e-14);
    }
    assert_rel(felds_config_find_drop(&c, "drop1")->load_cell_rate, 4950, 0);
    assert_null(felds_config_find_drop(&c, "drop6"));
}

/* Every scalar and entry must survive show → load. */
/* The built-in experiment's text with `from` replaced by `to`, loaded and finished. */
static void load_edited(const char *from, const char *to, struct felds_config *cfg)
{
    const char *text = felds_config_builtin_yaml(), *at = strstr(text, from);
    assert_non_null(at);
    size_t n = strlen(text) + strlen(to) + 1;
    char *edited = malloc(n);
    assert_non_null(edited);
    snprintf(edited, n, "%.*s%s%s", (int)(at - text), text, to, at + strlen(from));
    struct felds_error err;
    assert_int_equal(felds_config_load_string(cfg, edited, strlen(edited), "edited.yaml", &err),
                     FELDS_OK);
    free(edited);
    assert_int_equal(felds_config_finish(cfg, &err), FELDS_OK);
}

/* A value derived from others follows an override of them exactly as an edit of the file:
 * the coil's length from its turns, the load cells' stiffness from their rating. A value
 * given is kept. */
static void test_derived_follow_overrides(void **state)
{
    (void)state;
    struct felds_config set, edited;
    assert_int_equal(felds_config_default(&set, NULL), FELDS_OK);
    double length_1100 = set.magnet.coil.length;
    assert_int_equal(felds_config_set(&set, "magnet.coil.turns=900", NULL), FELDS_OK);
    assert_int_equal(felds_config_set_number(&set, "sec.load_cells.capacity", 6, NULL), FELDS_OK);
    assert_int_equal(felds_config_finish(&set, NULL), FELDS_OK);
    load_edited("turns: 1100", "turns: 900", &edited);
    assert_rel(set.magnet.coil.length, edited.magnet.coil.length, 1e-15);
    assert_rel(set.magnet.coil.length, 900.0 / 1100 * length_1100, 1e-14);
    load_edited("capacity: 3 kg", "capacity: 6 kg", &edited);
    assert_rel(set.sec.load_cells.stiffness, edited.sec.load_cells.stiffness, 1e-15);
    assert_rel(set.sec.load_cells.stiffness, 6 * FELDS_G0 / 0.4e-3, 1e-14);
    /* a length given stays, whatever the turns */
    assert_int_equal(felds_config_set(&set, "magnet.coil.length=30 mm", NULL), FELDS_OK);
    assert_int_equal(felds_config_set(&set, "magnet.coil.turns=1100", NULL), FELDS_OK);
    assert_int_equal(felds_config_finish(&set, NULL), FELDS_OK);
    assert_rel(set.magnet.coil.length, 0.03, 1e-15);
    /* in the pot core a longer coil than the core is refused */
    assert_int_equal(felds_config_set(&set, "magnet.coil.length=45 mm", NULL), FELDS_OK);
    assert_int_equal(felds_config_finish(&set, NULL), FELDS_ERR_RANGE);
}

/* The names of the enum values are the words of the experiment file, and each reads back. */
static void test_model_names(void **state)
{
    (void)state;
    assert_string_equal(felds_magnet_model_name(FELDS_MAGNET_POT_CORE), "pot-core");
    assert_string_equal(felds_probe_model_name(FELDS_PROBE_DIPOLE), "dipole");
    assert_string_equal(felds_core_material_name(FELDS_CORE_GREY_CAST_IRON), "grey-cast-iron");
    assert_null(felds_magnet_model_name(FELDS_MAGNET_UNSET));
    struct felds_config cfg;
    assert_int_equal(felds_config_default(&cfg, NULL), FELDS_OK);
    for (int m = FELDS_MAGNET_COIL; m <= FELDS_MAGNET_TABLE; m++) {
        char set[64];
        snprintf(set, sizeof set, "magnet.model=%s", felds_magnet_model_name(m));
        assert_int_equal(felds_config_set(&cfg, set, NULL), FELDS_OK);
        assert_int_equal(cfg.magnet.model, m);
    }
}

static void test_yaml_round_trip(void **state)
{
    (void)state;
    struct felds_config a, b;
    struct felds_error err;
    assert_int_equal(felds_config_default(&a, &err), FELDS_OK);
    assert_int_equal(felds_config_set(&a, "magnet.supply.current=1.1 A", &err), FELDS_OK);
    assert_int_equal(felds_config_finish(&a, &err), FELDS_OK);
    char *yaml;
    assert_int_equal(felds_config_to_yaml(&a, &yaml, &err), FELDS_OK);
    int st = load(yaml, &b, &err);
    if (st != FELDS_OK)
        fail_msg("reloading: %s\n%s", err.message, yaml);
    felds_config_yaml_free(yaml);
    const double *pa = (const double *)&a.environment, *pb = (const double *)&b.environment;
    for (size_t i = 0; i < sizeof a.environment / sizeof(double); i++)
        assert_rel(pb[i], pa[i], 1e-14);
    assert_rel(b.magnet.coil.length, a.magnet.coil.length, 1e-14);
    assert_rel(b.magnet.coil.fill, a.magnet.coil.fill, 1e-14);
    assert_rel(b.magnet.coil.resistivity, a.magnet.coil.resistivity, 1e-14);
    assert_rel(b.magnet.supply.current, 1.1, 1e-14);
    assert_rel(b.probe.shell, a.probe.shell, 1e-14);
    assert_rel(b.probe.mu_r, a.probe.mu_r, 1e-14);
    assert_rel(b.gun.misalignment, a.gun.misalignment, 1e-14);
    assert_rel(b.gun.spring.stiffness, a.gun.spring.stiffness, 1e-14);
    assert_rel(b.gun.spring.mass, a.gun.spring.mass, 1e-14);
    assert_rel(b.sec.magnet_mass, a.sec.magnet_mass, 1e-14);
    assert_rel(b.load_cells.sensitivity, a.load_cells.sensitivity, 1e-14);
    assert_int_equal(b.load_cells.adc_bits, a.load_cells.adc_bits);
    assert_int_equal(b.n_drops, a.n_drops);
    assert_int_equal(b.n_cameras, a.n_cameras);
    for (int i = 0; i < a.n_drops; i++) {
        assert_string_equal(b.drops[i].name, a.drops[i].name);
        assert_rel(b.drops[i].misalignment, a.drops[i].misalignment, 1e-14);
        assert_rel(b.drops[i].compression, a.drops[i].compression, 1e-14);
        assert_int_equal(b.drops[i].docked, a.drops[i].docked);
    }
}

/* A saved experiment holds what was given, each number bit for bit, and what was derived only
 * as a comment: read back it is the same experiment, and edited it derives again. */
static void test_saved_file_stays_true(void **state)
{
    (void)state;
    struct felds_config a, b;
    struct felds_error err;
    assert_int_equal(felds_config_default(&a, &err), FELDS_OK);
    /* values that no 15-digit decimal in their shown unit reads back as */
    assert_int_equal(felds_config_set_number(&a, "gun.distance", 0.1 + 0.2, &err), FELDS_OK);
    assert_int_equal(felds_config_set_number(&a, "probe.mass", 0.2180000000000001, &err), FELDS_OK);
    assert_int_equal(felds_config_set_number(&a, "magnet.coil.r_outer", nextafter(0.035, 1), &err),
                     FELDS_OK);
    assert_int_equal(felds_config_finish(&a, &err), FELDS_OK);
    char *yaml, *again;
    assert_int_equal(felds_config_to_yaml(&a, &yaml, &err), FELDS_OK);
    assert_non_null(strstr(yaml, "    # length: "));
    assert_null(strstr(yaml, "\n    length: "));
    int st = load(yaml, &b, &err);
    if (st != FELDS_OK)
        fail_msg("reloading: %s\n%s", err.message, yaml);
    assert_true(b.gun.distance == a.gun.distance);
    assert_true(b.probe.mass == a.probe.mass);
    assert_true(b.magnet.coil.r_outer == a.magnet.coil.r_outer);
    assert_true(b.magnet.coil.length == a.magnet.coil.length);
    assert_true(b.magnet.coil.fill == a.magnet.coil.fill);
    assert_int_equal(felds_config_to_yaml(&b, &again, &err), FELDS_OK);
    assert_string_equal(again, yaml); /* every written value, the same digits */
    felds_config_yaml_free(again);
    /* edited, the saved file derives the winding's length from the new turns */
    assert_int_equal(felds_config_set(&b, "magnet.coil.turns=1210", &err), FELDS_OK);
    assert_int_equal(felds_config_finish(&b, &err), FELDS_OK);
    assert_rel(b.magnet.coil.length, 1.1 * a.magnet.coil.length, 1e-15);
    felds_config_yaml_free(yaml);
}

/* Keys whose unit says nothing of their range have bounds, and each door meets them: an
 * override of a camera's value is blamed on --set, not on the file's line. */
static void test_bounds(void **state)
{
    (void)state;
    static const char *const bad[][2] = {
        {"magnet.flight_table.rtol=1e-300", "magnet.flight_table.rtol"},
        {"magnet.flight_table.atol=1e-300 N", "magnet.flight_table.atol"},
        {"probe.drag_coefficient=1e30", "probe.drag_coefficient"},
        {"magnet.force_scale=1e300", "magnet.force_scale"},
        {"magnet.table.scale=1e9", "magnet.table.scale"},
        {"load_cells.sample_rate=1e7 Hz", "load_cells.sample_rate"},
        {"cameras.photron_1.k1=-2", "cameras.photron_1.k1"},
        {"cameras.gopro_1.p2=1.5", "cameras.gopro_1.p2"},
        {"cameras.photron_1.width=20000", "cameras.photron_1.width"},
        {"cameras.photron_1.fps=1e9 Hz", "cameras.photron_1.fps"},
        {"cameras.photron_1.exposure=5 ms", "cameras.photron_1.exposure"},
        {"probe.mu_r=1e200", "probe.mu_r"},
    };
    for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
        struct felds_config c;
        struct felds_error err;
        assert_int_equal(felds_config_default(&c, &err), FELDS_OK);
        assert_int_equal(felds_config_set(&c, bad[i][0], &err), FELDS_OK);
        assert_int_equal(felds_config_finish(&c, &err), FELDS_ERR_RANGE);
        assert_string_equal(err.key, bad[i][1]);
        assert_string_equal(err.source, "--set");
        assert_int_equal(err.line, 0);
    }
}

static void test_minimal_and_defaults(void **state)
{
    (void)state;
    struct felds_config c;
    struct felds_error err;
    assert_int_equal(load(minimal, &c, &err), FELDS_OK);
    assert_rel(c.magnet.coil.fill, FELDS_PI / 4, 1e-15);
    assert_rel(c.magnet.coil.resistivity, 1.68e-8, 1e-15);
    assert_rel(c.probe.shell, 0, 0);
    assert_rel(c.environment.gravity, 0, 0);
    assert_int_equal(c.n_drops, 0);
    assert_true(isnan(c.gun.compression)); /* optional, not set */
}

static void test_set_overrides(void **state)
{
    (void)state;
    struct felds_config c;
    struct felds_error err;
    assert_int_equal(felds_config_default(&c, &err), FELDS_OK);
    assert_int_equal(felds_config_set(&c, "gun.distance=41 cm", &err), FELDS_OK);
    assert_int_equal(felds_config_set(&c, "probe.model=dipole", &err), FELDS_OK);
    assert_int_equal(felds_config_set(&c, "probe.moment=0.8 A m^2", &err), FELDS_OK);
    assert_int_equal(felds_config_set(&c, "drops.drop6.distance=50cm", &err), FELDS_OK);
    assert_int_equal(felds_config_set(&c, "drops.drop1.docked=false", &err), FELDS_OK);
    assert_int_equal(felds_config_finish(&c, &err), FELDS_OK);
    assert_rel(c.gun.distance, 0.41, 1e-15);
    assert_int_equal(c.probe.model, FELDS_PROBE_DIPOLE);
    assert_int_equal(c.n_drops, 6);
    assert_rel(felds_config_find_drop(&c, "drop6")->distance, 0.5, 1e-15);
    assert_int_equal(felds_config_find_drop(&c, "drop1")->docked, 0);

    struct {
        const char *set;
        int status;
        const char *key;
    } bad[] = {
        {"probe.mass", FELDS_ERR_INVALID, ""},
        {"probe.mas=1 kg", FELDS_ERR_UNKNOWN_KEY, "probe.mas"},
        {"probe.mass=1 m", FELDS_ERR_UNIT, "probe.mass"},
        {"probe.mass=", FELDS_ERR_MISSING, "probe.mass"},
        {"probe=1", FELDS_ERR_TYPE, "probe"},
        {"magnet.model=solenoid", FELDS_ERR_TYPE, "magnet.model"},
        {"drops.drop1.speed=1", FELDS_ERR_UNKNOWN_KEY, "drops.drop1.speed"},
        {"drops.bad name.distance=1", FELDS_ERR_INVALID, "drops.bad name.distance"},
    };
    for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
        felds_error_clear(&err);
        int st = felds_config_set(&c, bad[i].set, &err);
        if (st != bad[i].status || strcmp(err.key, bad[i].key) || strcmp(err.source, "--set"))
            fail_msg("--set %s: status %d key '%s' source '%s': %s", bad[i].set, st, err.key,
                     err.source, err.message);
    }
    /* A range error from --set is found by finish and says so. */
    assert_int_equal(felds_config_set(&c, "probe.mass=-1 g", &err), FELDS_OK);
    assert_int_equal(felds_config_finish(&c, &err), FELDS_ERR_RANGE);
    assert_string_equal(err.key, "probe.mass");
    assert_string_equal(err.source, "--set");
}

static void test_syntax_and_structure_errors(void **state)
{
    (void)state;
    expect_error("felds: 1\nprobe: [1, 2\n", FELDS_ERR_SYNTAX, -1, NULL, "YAML syntax");
    expect_error("felds: 1\nprobe:\n  radius: 1\n\tmass: 2\n", FELDS_ERR_SYNTAX, 4, NULL, NULL);
    expect_error("", FELDS_ERR_MISSING, -1, NULL, "empty");
    expect_error("- 1\n- 2\n", FELDS_ERR_SYNTAX, 1, NULL, "mapping");
    expect_error(edited("felds: 1", "felds: 2\n"), FELDS_ERR_RANGE, 1, "felds", "version");
    expect_error(edited("felds: 1", ""), FELDS_ERR_MISSING, -1, "felds", "schema version");
    expect_error("felds: 1\ngun: 5\n", FELDS_ERR_TYPE, 2, "gun", "section");
    expect_error(edited("  radius: 25 mm", "  radius: 25 mm\n  radius: 20 mm\n"), FELDS_ERR_SYNTAX,
                 16, "radius", "duplicate");
    expect_error(edited("  radius: 25 mm", "  radius: [1, 2]\n"), FELDS_ERR_TYPE, 15,
                 "probe.radius", "single value");
}

static void test_key_errors(void **state)
{
    (void)state;
    expect_error(edited("  mass: 150 g", "  mas: 150 g\n"), FELDS_ERR_UNKNOWN_KEY, 16, "probe.mas",
                 "unknown key");
    expect_error(edited("tether:", "teather:\n"), FELDS_ERR_UNKNOWN_KEY, 19, "teather", NULL);
    expect_error(edited("    turns: 1100", "    turns: many\n"), FELDS_ERR_TYPE, 9,
                 "magnet.coil.turns", "whole number");
    expect_error(edited("    turns: 1100", "    turns: 11.5\n"), FELDS_ERR_TYPE, 9, NULL, NULL);
    expect_error(edited("  model: coil", "  model: solenoid\n"), FELDS_ERR_TYPE, 5, "magnet.model",
                 "coil, pot-core, table");
    expect_error(edited("  mass: 150 g", "  mass: heavy\n"), FELDS_ERR_TYPE, 16, "probe.mass",
                 NULL);
    expect_error(edited("  mass: 150 g", "  mass: 150 cm\n"), FELDS_ERR_UNIT, 16, "probe.mass",
                 "cm");
    expect_error(edited("  mass: 150 g", "  mass: .nan\n"), FELDS_ERR_RANGE, 16, "probe.mass",
                 NULL);
    expect_error(edited("  mass: 150 g", "  mass: nan\n"), FELDS_ERR_RANGE, 16, "probe.mass",
                 "finite");
    expect_error(edited("  mass: 150 g", "  mass: inf g\n"), FELDS_ERR_RANGE, 16, "probe.mass",
                 "finite");
    expect_error(edited("  mass: 150 g", "  mass:\n"), FELDS_ERR_MISSING, 16, "probe.mass",
                 "no value");
    expect_error(edited("  radius: 25 mm", ""), FELDS_ERR_MISSING, -1, "probe.radius", "required");
    expect_error(edited("    voltage: 12 V", ""), FELDS_ERR_MISSING, -1, "magnet.supply.voltage",
                 "required");
}

static void test_physical_errors(void **state)
{
    (void)state;
    expect_error(edited("  mass: 150 g", "  mass: -150 g\n"), FELDS_ERR_RANGE, 16, "probe.mass",
                 "must be > 0");
    expect_error(edited("  mass: 150 g", "  mass: 0 g\n"), FELDS_ERR_RANGE, 16, NULL, "> 0");
    expect_error(edited("    r_outer: 35 mm", "    r_outer: 20 mm\n"), FELDS_ERR_RANGE, 8,
                 "magnet.coil.r_outer", "r_inner");
    expect_error(edited("    r_outer: 35 mm", "    r_outer: 10 mm\n"), FELDS_ERR_RANGE, 8,
                 "magnet.coil.r_outer", NULL);
    expect_error(edited("    wire_diameter: 0.6 mm", "    wire_diameter: 2 cm\n"), FELDS_ERR_RANGE,
                 10, "magnet.coil.wire_diameter", "build");
    expect_error(edited("  radius: 25 mm", "  radius: 25 mm\n  shell: 25 mm\n"), FELDS_ERR_RANGE,
                 16, "probe.shell", "solid");
    expect_error(edited("  radius: 25 mm", "  radius: 25 mm\n  mu_r: 0.5\n"), FELDS_ERR_RANGE, 16,
                 "probe.mu_r", NULL);
    expect_error(edited("  distance: 34 cm", "  distance: 34 cm\n  misalignment: 95 deg\n"),
                 FELDS_ERR_RANGE, 19, "gun.misalignment", "90");
    expect_error(edited("    turns: 1100", "    turns: -3\n"), FELDS_ERR_RANGE, 9,
                 "magnet.coil.turns", NULL);
    expect_error(edited("  model: sphere", "  model: dipole\n"), FELDS_ERR_MISSING, -1,
                 "probe.moment", "dipole");
    char buf[4096];
    snprintf(buf, sizeof buf, "%sdrops:\n  d1: {distance: -3 cm}\n", minimal);
    expect_error(buf, FELDS_ERR_RANGE, 22, "drops.d1.distance", NULL);
    snprintf(buf, sizeof buf, "%sdrops:\n  d1: {distance: 3 cm}\n  d1: {distance: 4 cm}\n",
             minimal);
    expect_error(buf, FELDS_ERR_SYNTAX, 23, NULL, "duplicate");
    snprintf(buf, sizeof buf, "%sdrops:\n  d1: {speed: 3}\n", minimal);
    expect_error(buf, FELDS_ERR_UNKNOWN_KEY, 22, "drops.d1.speed", NULL);
}

static void test_files(void **state)
{
    (void)state;
    struct felds_config c;
    struct felds_error err;
    felds_error_clear(&err);
    assert_int_equal(felds_config_load_file(&c, "/nonexistent/exp.yaml", &err), FELDS_ERR_NOFILE);
    assert_string_equal(err.source, "/nonexistent/exp.yaml");
    assert_int_equal(felds_config_load_file(&c, FELDS_SOURCE_DIR "/data/felds2014.yaml", &err),
                     FELDS_OK);
    assert_int_equal(felds_config_finish(&c, &err), FELDS_OK);
    assert_int_equal(c.n_drops, 5);
    assert_int_equal(felds_config_load_file(&c, FELDS_SOURCE_DIR, &err), FELDS_ERR_NOFILE);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_default_is_felds_2014),
        cmocka_unit_test(test_yaml_round_trip),
        cmocka_unit_test(test_saved_file_stays_true),
        cmocka_unit_test(test_bounds),
        cmocka_unit_test(test_model_names),
        cmocka_unit_test(test_derived_follow_overrides),
        cmocka_unit_test(test_minimal_and_defaults),
        cmocka_unit_test(test_set_overrides),
        cmocka_unit_test(test_syntax_and_structure_errors),
        cmocka_unit_test(test_key_errors),
        cmocka_unit_test(test_physical_errors),
        cmocka_unit_test(test_files),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
