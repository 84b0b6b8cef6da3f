/* The report's table against an analysis made up here: every column of results.csv holds the
 * field it names (each field a value no other has, so that a swapped column shows), the page's
 * two results tables show them in their headings' order, and the design's figures come ahead
 * of the results. Read back with a parser of the test's own. */
#define _POSIX_C_SOURCE 200809L
#include "felds_test.h"

#include "felds/config.h"
#include "felds/fit.h"
#include "felds/report.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

static struct felds_config cfg;

static void load_builtin(void)
{
    struct felds_error err;
    felds_error_clear(&err);
    if (felds_config_default(&cfg, &err) != FELDS_OK || felds_config_finish(&cfg, &err) != FELDS_OK)
        fail_msg("%s", err.message);
}

/* An analysis whose every reported field is a value of its own; its path of 17 points
 * (t, x, y, z) = (2 + i/100, i/1000, -i/1000, 0.3 - i/100). */
static double path_t[17], path_xyz[3 * 17];
static void made_up(struct felds_drop_analysis *a, struct felds_fit_value values[3])
{
    memset(a, 0, sizeof *a);
    snprintf(a->name, sizeof a->name, "%s", cfg.drops[1].name);
    a->t_release = 2.125, a->t_impact = 3.625, a->impact_speed_cells = 0.4375;
    a->docked = 1, a->points = 17, a->t = path_t, a->xyz = path_xyz;
    for (int i = 0; i < 17; i++)
        path_t[i] = 2 + i / 100.0, path_xyz[3 * i] = i / 1000.0, path_xyz[3 * i + 1] = -i / 1000.0,
        path_xyz[3 * i + 2] = 0.3 - i / 100.0;
    a->ncameras = 3;
    a->cameras[0].used = 1, a->cameras[2].used = 1; /* two used */
    snprintf(a->cameras[0].name, sizeof a->cameras[0].name, "photron_1");
    snprintf(a->cameras[1].name, sizeof a->cameras[1].name, "gopro_1");
    snprintf(a->cameras[2].name, sizeof a->cameras[2].name, "photron_2");
    a->bend.found = 1, a->bend.height = 0.0317;
    a->simulated.flight.outcome = FELDS_DOCKED;
    a->simulated.flight.launch_speed = 0.2265, a->simulated.flight.impact_speed = 0.9755;
    values[0] = (struct felds_fit_value){.kind = FELDS_FIT_SPEED, .value = 0.2213, .error = 0.0011};
    values[1] = (struct felds_fit_value){.kind = FELDS_FIT_SCALE, .value = 0.987, .error = 0.0093};
    values[2] =
        (struct felds_fit_value){.kind = FELDS_FIT_FRICTION, .value = 0.0107, .error = 0.00097};
    a->fit.count = 3, a->fit.values = values;
}

/* The k-th comma-separated field of line into out (empty where the line has two commas in a
 * row: a value not known); 0 when the line has fewer fields. */
static int field(const char *line, int k, char *out, size_t size)
{
    for (int i = 0; i < k; i++) {
        line = strpbrk(line, ",\n");
        if (!line || *line == '\n')
            return 0;
        line++;
    }
    size_t n = strcspn(line, ",\n");
    snprintf(out, size, "%.*s", (int)(n < size ? n : size - 1), line);
    return 1;
}

/* The value in column `name` of the CSV row (NaN where it is empty); fails the test when the
 * header has no such column. */
static double column(const char *header, const char *row, const char *name)
{
    char h[64], r[64];
    for (int k = 0; field(header, k, h, sizeof h); k++)
        if (strcmp(h, name) == 0) {
            if (!field(row, k, r, sizeof r))
                fail_msg("the row ends before %s", name);
            return r[0] ? strtod(r, NULL) : NAN;
        }
    fail_msg("no column %s", name);
    return 0;
}

static char *slurp(const char *path)
{
    FILE *f = fopen(path, "rb");
    assert_non_null(f);
    static char text[1 << 20];
    size_t n = fread(text, 1, sizeof text - 1, f);
    fclose(f);
    text[n] = 0;
    return text;
}

static void test_every_column_holds_its_field(void **state)
{
    (void)state;
    load_builtin();
    struct felds_drop_analysis a;
    struct felds_fit_value values[3];
    made_up(&a, values);
    char dir[] = "/tmp/felds-test-report-XXXXXX";
    assert_non_null(mkdtemp(dir));
    struct felds_error err;
    felds_error_clear(&err);
    const int index = 1;
    /* a design figure that is not there is left out; a PDF's would be linked */
    const struct felds_report_figure design[2] = {{"absent.png", "not made", NULL},
                                                  {"design.pdf", "the design", "design.csv"}};
    char path[4096];
    snprintf(path, sizeof path, "%s/design.pdf", dir);
    FILE *pdf = fopen(path, "w");
    assert_non_null(pdf);
    fputs("%PDF-1.4\n", pdf);
    fclose(pdf);
    if (felds_report_write(&cfg, &a, &index, 1, design, 2, dir, &err) != FELDS_OK)
        fail_msg("%s", err.message);

    snprintf(path, sizeof path, "%s/results.csv", dir);
    char *text = slurp(path), *nl = strchr(text, '\n');
    assert_non_null(nl);
    *nl = 0;
    const char *header = text, *row = nl + 1;
    const struct felds_drop *d = &cfg.drops[1];
    const struct {
        const char *name;
        double value;
    } expect[] = {{"drop_index", 2},
                  {"compression_m", d->compression},
                  {"distance_m", d->distance},
                  {"misalignment_rad", d->misalignment},
                  {"release", d->release},
                  {"jammed", d->jammed == 1},
                  {"recorded_docked", d->docked},
                  {"docked", 1},
                  {"t_release_s", 2.125},
                  {"t_impact_s", 3.625},
                  {"impact_speed_cells_m_s", 0.4375},
                  {"launch_speed_m_s", 0.2213},
                  {"launch_speed_err_m_s", 0.0011},
                  {"scale", 0.987},
                  {"scale_err", 0.0093},
                  {"friction_N", 0.0107},
                  {"friction_err_N", 0.00097},
                  {"bend_height_m", 0.0317},
                  {"points", 17},
                  {"cameras", 2},
                  {"simulated_docked", 1},
                  {"simulated_launch_speed_m_s", 0.2265},
                  {"simulated_impact_speed_m_s", 0.9755}};
    for (size_t i = 0; i < sizeof expect / sizeof *expect; i++) {
        double got = column(header, row, expect[i].name);
        if (!(fabs(got - expect[i].value) <= 1e-9 * fmax(1, fabs(expect[i].value))))
            fail_msg("%s: %.9g for %.9g", expect[i].name, got, expect[i].value);
    }
    assert_true(isnan(column(header, row, "impact_speed_fit_m_s"))); /* nothing fitted */

    snprintf(path, sizeof path, "%s/%s/path.csv", dir, a.name);
    text = slurp(path), nl = strchr(text, '\n');
    assert_non_null(nl);
    *nl = 0;
    assert_string_equal(text, "t_s,x_m,y_m,z_m");
    for (int i = 0, k = 0; i < 17; i++) { /* row i after the header */
        char *line = nl + 1;
        for (int skip = 0; skip < i; skip++)
            line = strchr(line, '\n') + 1;
        const char *cols[] = {"t_s", "x_m", "y_m", "z_m"};
        const double want[] = {path_t[i], path_xyz[3 * i], path_xyz[3 * i + 1],
                               path_xyz[3 * i + 2]};
        for (k = 0; k < 4; k++)
            if (!(fabs(column("t_s,x_m,y_m,z_m", line, cols[k]) - want[k]) < 1e-12))
                fail_msg("path.csv row %d, %s", i, cols[k]);
    }

    snprintf(path, sizeof path, "%s/index.html", dir);
    const char *page = slurp(path);
    /* the tables' cells in their headings' order: release, impact, points, cameras, bend (mm);
     * then launch speed (mm/s), the force scale, the friction (mN) */
    assert_non_null(strstr(page, "<td>2.1250</td><td>3.6250</td><td>17</td><td>2</td><td>32</td>"));
    assert_non_null(strstr(page, "<td>221.30 ± 1.10</td><td>0.9870 ± 0.0093</td>"
                                 "<td>10.700 ± 0.970</td>"));
    assert_non_null(strstr(page, "<td>gopro_1</td>"));
    const char *design_at = strstr(page, "<h2>The design</h2>"), *results_at =
                                                                     strstr(page, "<h2>Results</h2>");
    assert_non_null(design_at);
    assert_non_null(results_at);
    assert_true(design_at < results_at);
    const char *link = strstr(page, "<a href=\"design.pdf\">the design</a>");
    assert_non_null(link);
    assert_true(link < results_at);
    assert_null(strstr(page, "not made"));
    assert_null(strstr(page, "friction.png")); /* one drop: no campaign figures */

    const char *files[] = {"results.csv", "index.html", "design.pdf"};
    for (size_t i = 0; i < sizeof files / sizeof *files; i++) {
        snprintf(path, sizeof path, "%s/%s", dir, files[i]);
        remove(path);
    }
    snprintf(path, sizeof path, "%s/%s/path.csv", dir, a.name);
    remove(path);
    snprintf(path, sizeof path, "%s/%s", dir, a.name);
    rmdir(path);
    rmdir(dir);
}

int main(void)
{
    const struct CMUnitTest tests[] = {cmocka_unit_test(test_every_column_holds_its_field)};
    return cmocka_run_group_tests(tests, NULL, NULL);
}
