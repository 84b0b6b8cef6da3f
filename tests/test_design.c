/* Tests of the design optimiser: a problem whose optimum a fine grid finds, the figures
 * against the modules that compute them independently, common random numbers, refused
 * candidates, and an interrupted optimisation resumed from its journal. */
#define _POSIX_C_SOURCE 200809L
#define FELDS_TEST_SCRATCH "felds-design"
#include "felds/felds.h"
#include "felds_test.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

static struct felds_config base;

static void load(const char *const *sets)
{
    struct felds_error err = {0};
    if (felds_config_default(&base, &err) != FELDS_OK)
        fail_msg("%s", err.message);
    for (int i = 0; sets[i]; i++)
        if (felds_config_set(&base, sets[i], &err) != FELDS_OK)
            fail_msg("%s: %s", sets[i], err.message);
}

static void vary(struct felds_design_problem *p, const char *text)
{
    struct felds_error err = {0};
    if (felds_design_variable_parse(text, &p->vars[p->nvars++], &err) != FELDS_OK)
        fail_msg("%s: %s", text, err.message);
}

static void limit(struct felds_design_problem *p, const char *text)
{
    struct felds_error err = {0};
    if (felds_design_constraint_parse(text, &p->constraints[p->nconstraints++], &err) !=
        FELDS_OK)
        fail_msg("%s: %s", text, err.message);
}

static struct felds_design_candidate score(const struct felds_design_problem *p, const double *x)
{
    struct felds_design_candidate c;
    struct felds_error err = {0};
    if (felds_design_evaluate(&base, p, x, p->dispersion.runs, p->dispersion.seed, NULL, NULL,
                              &c, &err) != FELDS_OK)
        fail_msg("%s", err.message);
    return c;
}

/* The coil's farthest reach over its outer radius and turns within 13 W, from starts
 * starts. */
static void coil_reach_problem(struct felds_design_problem *p, const char *outer,
                               const char *turns, int starts)
{
    felds_design_problem_default(p);
    vary(p, outer);
    vary(p, turns);
    limit(p, "magnet.power<=13W");
    p->objective = FELDS_FIGURE_REACH;
    p->starts = starts;
}

/* The coil's turns at 12 V that draw 13 W through 0.6 mm wire over mean radius (a + b)/2:
 * R = 4 rho N (a + b) / d^2 = V^2 / P. */
static double turns_at_13W(double a, double b)
{
    return ceil(12.0 * 12.0 * 0.6e-3 * 0.6e-3 / (4 * 1.68e-8 * 13 * (a + b)));
}

/* The coil of a given power (and with it, at a given wire and voltage, a given copper mass):
 * how large should it be to reach farthest? Small, it is long and its turns lie deep behind
 * the face; large, its ampere-turns V d^2 / (4 rho (a + b)) fall. A grid along the power's
 * limit (which binds: fewer turns draw more) finds the best outer radius; every start of
 * the optimiser, over outer radius and turns with the limit on the power, must find it. */
static void test_known_optimum(void **state)
{
    (void)state;
    const char *sets[] = {"magnet.model=coil", "magnet.coil.r_inner=5mm", NULL};
    load(sets);
    struct felds_design_problem p;
    coil_reach_problem(&p, "magnet.coil.r_outer=10mm:90mm", "magnet.coil.turns=300:5000", 1);

    double grid_best = 0, grid_b = NAN;
    for (double b = 0.040; b <= 0.080 + 1e-12; b += 0.0005) {
        double x[2] = {b, turns_at_13W(0.005, b)};
        struct felds_design_candidate c = score(&p, x);
        assert_true(c.feasible);
        if (c.figure[FELDS_FIGURE_REACH] > grid_best)
            grid_best = c.figure[FELDS_FIGURE_REACH], grid_b = b;
    }
    assert_true(grid_b > 0.045 && grid_b < 0.075); /* inside: a true trade-off */

    const char *starts[][2] = {{"magnet.coil.r_outer=20mm", "magnet.coil.turns=3000"},
                               {"magnet.coil.r_outer=50mm", "magnet.coil.turns=1000"},
                               {"magnet.coil.r_outer=85mm", "magnet.coil.turns=400"}};
    for (int s = 0; s < 3; s++) {
        const char *own[] = {"magnet.model=coil", "magnet.coil.r_inner=5mm", starts[s][0],
                             starts[s][1], NULL};
        load(own);
        struct felds_design_result r;
        struct felds_error err = {0};
        if (felds_design_optimise(&base, &p, NULL, NULL, &r, &err) != FELDS_OK)
            fail_msg("%s", err.message);
        assert_true(r.found);
        /* the grid's resolution: its best is within 3e-6 m of its neighbours' */
        assert_true(r.best.figure[FELDS_FIGURE_REACH] > grid_best - 5e-6);
        assert_abs(r.best.x[0], grid_b, 0.0015);
        assert_true(r.best.figure[FELDS_FIGURE_POWER] <= 13 && r.active[0]);
        felds_design_result_free(&r);
    }
}

/* A design's figures against what computes them apart: the coil's power by hand (docs/
 * coil-design.md: 12.75 W), its copper from the wire, its reach from the multipole force
 * (felds_reach_gap), the probe's mass from the file. */
static void test_figures(void **state)
{
    (void)state;
    const char *sets[] = {"magnet.model=coil", NULL};
    load(sets);
    struct felds_design_problem p;
    felds_design_problem_default(&p);
    vary(&p, "gun.distance=0.1:0.5");
    double x[1] = {0.34};
    struct felds_design_candidate c = score(&p, x);
    assert_true(c.feasible);
    assert_rel(c.figure[FELDS_FIGURE_POWER], 12.0 * 12.0 / 11.293, 2e-4);
    double wire = 1100 * FELDS_PI * (0.020 + 0.035), area = FELDS_PI * 0.6e-3 * 0.6e-3 / 4;
    assert_rel(c.figure[FELDS_FIGURE_COPPER_MASS], FELDS_COPPER_DENSITY * wire * area, 1e-9);
    assert_abs(c.figure[FELDS_FIGURE_IRON_MASS], 0, 0);
    assert_rel(c.figure[FELDS_FIGURE_PROBE_MASS], base.probe.mass, 0);

    struct felds_config cfg;
    struct felds_error err = {0};
    assert_int_equal(felds_design_configure(&base, &p, x, &cfg, &err), FELDS_OK);
    struct felds_source src;
    struct felds_probe_spec probe = {.model = FELDS_FORCE_MULTIPOLE};
    double current, gap;
    assert_int_equal(felds_source_from_config(&cfg, &src, &current, &err), FELDS_OK);
    assert_int_equal(felds_sphere_from_config(&cfg, &probe.sphere, &err), FELDS_OK);
    assert_int_equal(felds_reach_gap(&src, 1, &probe, FELDS_PERTURBATION_FORCE,
                                     cfg.probe.radius, &gap, &err),
                     FELDS_OK);
    assert_rel(c.figure[FELDS_FIGURE_REACH], gap, 1e-6);
    assert_true(c.figure[FELDS_FIGURE_P_DOCKED] == 1 && c.runs == 0); /* the nominal flight */
}

/* Every candidate's Monte Carlo draws the same numbers: the same design scores the same,
 * and the score is felds montecarlo's on that design. */
static void test_common_random_numbers(void **state)
{
    (void)state;
    const char *sets[] = {"magnet.model=coil", NULL};
    load(sets);
    struct felds_design_problem p;
    felds_design_problem_default(&p);
    vary(&p, "gun.distance=0.1:0.5");
    struct felds_error err = {0};
    struct felds_study *d = &p.dispersion;
    assert_int_equal(felds_study_axis_parse("gun.misalignment=normal:0:0.15", 1,
                                            &d->axes[d->naxes++], &err),
                     FELDS_OK);
    d->runs = 200;
    double x[1] = {0.30};
    struct felds_design_candidate a = score(&p, x), b = score(&p, x);
    assert_true(a.figure[FELDS_FIGURE_P_DOCKED] == b.figure[FELDS_FIGURE_P_DOCKED]);
    double p_docked = a.figure[FELDS_FIGURE_P_DOCKED];
    assert_true(p_docked > 0.05 && p_docked < 0.95); /* misses and captures both */

    struct felds_config at = base;
    assert_int_equal(felds_config_set_number(&at, "gun.distance", 0.30, &err), FELDS_OK);
    struct felds_study_tally t;
    assert_int_equal(felds_study_run(&at, d, 1, NULL, NULL, NULL, &t, &err), FELDS_OK);
    assert_true(t.p_docked == p_docked);
    double ci[2];
    felds_wilson_interval(t.count[FELDS_DOCKED], t.done, 0.95, ci);
    assert_true(a.figure[FELDS_FIGURE_P_DOCKED_LOWER] == ci[0]);
}

/* Candidates the experiment refuses (the winding's outer radius inside its inner one) are
 * marked with the reason and the search goes on around them. */
static void test_refused_candidates(void **state)
{
    (void)state;
    const char *sets[] = {"magnet.model=coil", NULL};
    load(sets);
    struct felds_design_problem p;
    felds_design_problem_default(&p);
    vary(&p, "magnet.coil.r_inner=5mm:60mm");
    p.objective = FELDS_FIGURE_REACH;
    p.starts = 2;
    double inside[1] = {0.050};
    struct felds_design_candidate c = score(&p, inside);
    assert_false(c.feasible);
    assert_non_null(strstr(c.refused, "magnet.coil.r_outer"));
    struct felds_design_result r;
    struct felds_error err = {0};
    assert_int_equal(felds_design_optimise(&base, &p, NULL, NULL, &r, &err), FELDS_OK);
    assert_true(r.found && r.best.x[0] < 0.035);
    felds_design_result_free(&r);
}

struct stopper {
    volatile sig_atomic_t stop;
    int seen, after;
};

static void stop_after(const struct felds_design_candidate *c,
                       const struct felds_design_candidate *best, void *user)
{
    struct stopper *s = user;
    (void)c, (void)best;
    if (++s->seen == s->after)
        s->stop = 1;
}

/* Interrupted after some candidates and resumed from the journal, the optimisation ends as
 * one run straight through; a journal of another problem is refused. */
static void test_resume(void **state)
{
    (void)state;
    const char *sets[] = {"magnet.model=coil", NULL};
    load(sets);
    struct felds_design_problem p;
    coil_reach_problem(&p, "magnet.coil.r_outer=40mm:80mm", "magnet.coil.turns=500:2000", 2);
    char journal[128];
    snprintf(journal, sizeof journal, "%s/journal.txt", felds_test_dir);
    struct felds_design_result whole, cut, resumed;
    struct felds_error err = {0};
    assert_int_equal(felds_design_optimise(&base, &p, NULL, NULL, &whole, &err), FELDS_OK);

    struct stopper s = {0, 0, 15};
    struct felds_design_hooks h = {stop_after, NULL, &s.stop, NULL, &s};
    assert_int_equal(felds_design_optimise(&base, &p, journal, &h, &cut, &err),
                     FELDS_ERR_INTERRUPTED);
    assert_int_equal(cut.nhistory, 15);
    s = (struct stopper){0, 0, -1};
    assert_int_equal(felds_design_optimise(&base, &p, journal, &h, &resumed, &err), FELDS_OK);
    assert_int_equal(resumed.nhistory, whole.nhistory);
    assert_memory_equal(resumed.best.x, whole.best.x, sizeof whole.best.x);
    assert_true(resumed.best.figure[FELDS_FIGURE_REACH] == whole.best.figure[FELDS_FIGURE_REACH]);

    /* a candidate edited (its figures as a hand would change them) or a line deleted is
     * found by the lines' numbers and checks, and refused */
    FILE *f = fopen(journal, "r");
    char text[1 << 16];
    size_t n = fread(text, 1, sizeof text - 1, f);
    fclose(f);
    text[n] = '\0';
    char *third = strchr(strchr(strchr(text, '\n') + 1, '\n') + 1, '\n') + 1; /* candidate 3 */
    char *fourth = strchr(third, '\n') + 1;
    char edited[1 << 16];
    memcpy(edited, text, n + 1);
    char *digit = strchr(edited + (third - text) + 8, 'p') - 1; /* a figure's last digit */
    *digit = *digit == '1' ? '2' : '1';
    for (int kind = 0; kind < 2; kind++) {
        f = fopen(journal, "w");
        if (kind == 0)
            fputs(edited, f);
        else /* candidate 3 deleted */
            fwrite(text, 1, (size_t)(third - text), f), fputs(fourth, f);
        fclose(f);
        struct felds_design_result damaged;
        assert_int_equal(felds_design_optimise(&base, &p, journal, NULL, &damaged, &err),
                         FELDS_ERR_INVALID);
        assert_non_null(strstr(err.message, "damaged after candidate 2"));
        felds_design_result_free(&damaged);
    }

    p.starts = 3; /* another problem */
    struct felds_design_result other;
    assert_int_equal(felds_design_optimise(&base, &p, journal, NULL, &other, &err),
                     FELDS_ERR_INVALID);
    assert_non_null(strstr(err.message, "another optimisation"));
    felds_design_result_free(&whole);
    felds_design_result_free(&cut);
    felds_design_result_free(&resumed);
    felds_design_result_free(&other);
}

static void test_parsing(void **state)
{
    (void)state;
    struct felds_design_variable v;
    struct felds_design_constraint c;
    struct felds_error err = {0};
    assert_int_equal(felds_design_variable_parse("magnet.coil.r_inner=15mm:4cm", &v, &err),
                     FELDS_OK);
    assert_rel(v.lo, 0.015, 1e-15);
    assert_rel(v.hi, 0.04, 1e-15);
    assert_false(v.whole);
    assert_int_equal(felds_design_variable_parse("magnet.coil.turns=300:5000", &v, &err),
                     FELDS_OK);
    assert_true(v.whole);
    assert_int_equal(felds_design_variable_parse("magnet.coil.r_inner=4cm:15mm", &v, &err),
                     FELDS_ERR_INVALID);
    assert_int_equal(felds_design_variable_parse("magnet.coil.r_inner=2kg:3kg", &v, &err),
                     FELDS_ERR_UNIT);
    assert_int_equal(felds_design_variable_parse("magnet.model=1:2", &v, &err), FELDS_ERR_TYPE);
    assert_int_equal(felds_design_variable_parse("magnet.coil.nothing=1:2", &v, &err),
                     FELDS_ERR_UNKNOWN_KEY);
    assert_int_equal(felds_design_constraint_parse("magnet.power<=13W", &c, &err), FELDS_OK);
    assert_true(c.upper && c.figure == FELDS_FIGURE_POWER && c.limit == 13);
    assert_int_equal(felds_design_constraint_parse("reach>=4cm", &c, &err), FELDS_OK);
    assert_true(!c.upper && c.figure == FELDS_FIGURE_REACH);
    assert_rel(c.limit, 0.04, 1e-15);
    assert_int_equal(felds_design_constraint_parse("reach>=4kg", &c, &err), FELDS_ERR_UNIT);
    assert_int_equal(felds_design_constraint_parse("speed<=1", &c, &err), FELDS_ERR_INVALID);
    assert_non_null(strstr(err.message, "p_docked"));
    assert_int_equal(felds_design_constraint_parse("reach=4cm", &c, &err), FELDS_ERR_INVALID);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_known_optimum),     cmocka_unit_test(test_figures),
        cmocka_unit_test(test_common_random_numbers), cmocka_unit_test(test_refused_candidates),
        cmocka_unit_test(test_resume),            cmocka_unit_test(test_parsing),
    };
    return cmocka_run_group_tests(tests, felds_test_make_dir, felds_test_remove_dir);
}
