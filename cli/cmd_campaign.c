/* felds CLI — `felds campaign`: every drop of the experiment flown, side by side with what
 * was recorded. */
#define _POSIX_C_SOURCE 200809L
#include "cli.h"
#include "json.h"
#include "progress.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static int run(int argc, char **argv);

static const char help_text[] =
    "usage: felds campaign [FILE] [--set key=value ...] [--out DIR] [--format png|svg|pdf]\n"
    "                      [--exact] [--json] [--quiet]\n\n"
    "Flies every drop of FILE (default: the built-in FELDs 2014 campaign, Table 4.1) and\n"
    "sets each against what its recordings showed: drop, parameters (compression S,\n"
    "distance D, misalignment psi, release R, whether the tether jammed, its friction and\n"
    "the time it acted), then simulated against recorded for the outcome (docked or not),\n"
    "the launch speed and the bend (the gap where the magnet's pull on the path reaches\n"
    "15 mN, where thesis §5.1.6 saw the path bend towards the axis), with the difference;\n"
    "and what the model adds (time and speed of the first contact, offset from the axis,\n"
    "stall time). A recorded value is a drop's docked, recorded_launch_speed and\n"
    "recorded_bend; the built-in file carries the thesis's. --set applies to every drop, over\n"
    "its own values (file < drop < --set). docs/campaign.md.\n\n"
    "Writes to DIR (default felds-out): campaign.csv (one row per drop) and per drop\n"
    "campaign_NAME.csv (t_s, gap_m, vz_m_s, tether_friction_N, magnetic_force_N) with\n"
    "campaign_NAME.png (the gap and the tether's friction against time: Fig. 5.26, 5.29).\n"
    "JSON: {drops:[{drop, parameters:{...}, simulated:{outcome, launch_speed, bend,\n"
    "t_contact, impact_speed, contact_offset, t_end}, recorded:{docked, launch_speed, bend},\n"
    "difference:{launch_speed, bend}, agrees}], agreeing, recorded, files}.\n"
    "  --exact  off the axis, a coil's force from the multipole series at every step, not the\n"
    "           error-controlled table (magnet.flight_force: exact)\n";

const struct cli_command cli_campaign_command = {
    "campaign", run, "every drop flown against its recordings (Table 4.1)", help_text};

enum { OPT_FORMAT = OPT_FIRST_COMMAND_OPTION };

struct drop_row {
    const struct felds_drop *drop; /* in base */
    struct felds_config cfg;       /* the experiment with the drop applied */
    struct felds_drop_result r;
};

struct campaign {
    struct cli_common co;
    const char *file, *format;
    struct felds_config base;
    struct drop_row rows[FELDS_MAX_DROPS];
    int n;
    int recorded, agreeing; /* drops with a recorded outcome, and of them those as recorded */
    char files[2 * FELDS_MAX_DROPS + 1][FELDS_PATH_MAX];
    int nfiles;
};

static const char *add_file(struct campaign *c, const char *name, struct felds_error *err)
{
    char *slot = c->files[c->nfiles];
    if (felds_output_join(slot, FELDS_PATH_MAX, c->co.out_dir, name, err) != FELDS_OK)
        return NULL;
    c->nfiles++;
    return slot;
}

/* Table 4.1's R: 1 for the torsion spring, 2 for the thread. */
static int release_type(const struct felds_config *k)
{
    return k->gun.release == FELDS_RELEASE_THREAD ? 2 : 1;
}

static const char *recorded_outcome(int docked)
{
    return docked < 0 ? "-" : docked ? "docked" : "not docked";
}

/* ---- one drop's files -------------------------------------------------------------------- */

/* The trajectory's gap, speed, tether friction and magnetic pull; the figure of the gap and
 * the friction against time. */
static int drop_files(struct campaign *c, const struct drop_row *row,
                      const struct felds_trajectory *tr, double radius, struct felds_error *err)
{
    int n = tr->n;
    double *rows = malloc(sizeof *rows * 8 * (size_t)(n + 1));
    if (!rows)
        return felds_error_set(err, FELDS_ERR_NOMEM, "out of memory");
    /* the CSV's five columns, then the figure's time, gap (cm) and friction (mN) */
    double *times = rows + 5 * (size_t)n, *gap_cm = times + n, *fric_mn = gap_cm + n;
    for (int i = 0; i < n; i++) {
        const double *src = tr->rows + (size_t)i * FELDS_TRAJECTORY_COLUMNS;
        double *dst = rows + 5 * (size_t)i, friction = fabs(src[21]);
        dst[0] = src[0], dst[1] = src[3] - radius, dst[2] = src[6], dst[3] = friction;
        dst[4] = -src[12];
        times[i] = src[0], gap_cm[i] = 1e2 * dst[1], fric_mn[i] = 1e3 * friction;
    }
    char name[FELDS_NAME_MAX + 32];
    snprintf(name, sizeof name, "campaign_%s.csv", row->drop->name);
    static const char *const names[] = {"t_s", "gap_m", "vz_m_s", "tether_friction_N",
                                        "magnetic_force_N"};
    const char *csv = add_file(c, name, err);
    int st = csv ? felds_csv_write(csv, names, 5, n, rows, err) : FELDS_ERR_INVALID;
    char title[160];
    const struct felds_drop *d = row->drop;
    snprintf(title, sizeof title, "%s: %s (recorded: %s)", d->name,
             felds_outcome_name(row->r.flight.outcome), recorded_outcome(d->docked));
    struct felds_plot_series series[2] = {{times, gap_cm, n, "gap to the face (cm)", 0},
                                          {times, fric_mn, n, "tether friction (mN)", 1}};
    struct felds_plot plot = {.title = title,
                              .xlabel = "time after launch (s)",
                              .ylabel = "cm, mN",
                              .series = series,
                              .nseries = 2};
    snprintf(name, sizeof name, "campaign_%s.%s", d->name, c->format);
    const char *png = st == FELDS_OK ? add_file(c, name, err) : NULL;
    if (st == FELDS_OK)
        st = png ? felds_plot_write(&plot, png, err) : FELDS_ERR_INVALID;
    free(rows);
    return st;
}

/* ---- the table ---------------------------------------------------------------------------- */

static int write_table(struct campaign *c, struct felds_error *err)
{
    const char *path = add_file(c, "campaign.csv", err);
    struct felds_outfile of;
    int st = path ? felds_outfile_open(&of, path, err) : FELDS_ERR_INVALID;
    if (st != FELDS_OK)
        return st;
    fprintf(of.fp, "drop,compression_m,distance_m,misalignment_rad,release,jammed,"
                   "tether_friction_N,friction_time_s,lateral_friction_N,outcome,"
                   "recorded_outcome,launch_speed_m_s,recorded_launch_speed_m_s,bend_m,"
                   "recorded_bend_m,t_contact_s,impact_speed_m_s,contact_offset_m,t_end_s\n");
    for (int i = 0; i < c->n; i++) {
        const struct drop_row *row = &c->rows[i];
        const struct felds_config *k = &row->cfg;
        const struct felds_flight_result *f = &row->r.flight;
        const struct felds_drop *d = row->drop;
        double v[] = {k->gun.compression,
                      k->gun.distance,
                      k->gun.misalignment,
                      release_type(k),
                      k->tether.jam.active == 1,
                      k->tether.friction,
                      k->tether.friction_time,
                      k->tether.lateral_friction};
        fprintf(of.fp, "%s", d->name);
        for (size_t j = 0; j < sizeof v / sizeof v[0]; j++)
            isnan(v[j]) ? fputs(",", of.fp) : fprintf(of.fp, ",%.12g", v[j]);
        fprintf(of.fp, ",%s,%s", felds_outcome_name(f->outcome), recorded_outcome(d->docked));
        double w[] = {f->launch_speed, d->recorded_launch_speed, row->r.bend, d->recorded_bend,
                      f->t_contact,    f->impact_speed,          row->r.contact_offset,
                      f->t_end};
        for (size_t j = 0; j < sizeof w / sizeof w[0]; j++)
            isnan(w[j]) ? fputs(",", of.fp) : fprintf(of.fp, ",%.12g", w[j]);
        fputc('\n', of.fp);
    }
    return felds_outfile_commit(&of, err);
}

/* A number in a text column, or "-" when there is none. */
static void cell(double v, double scale, const char *fmt, int width)
{
    char buf[32];
    if (isnan(v))
        snprintf(buf, sizeof buf, "-");
    else
        snprintf(buf, sizeof buf, fmt, v * scale);
    printf(" %*s", width, buf);
}

static void print_text(const struct campaign *c)
{
    printf("felds campaign: %s\n\n", c->file ? c->file : "built-in FELDs 2014 experiment");
    printf("%-6s %4s %4s %4s %1s %3s %11s | %-8s %-10s | %-20s | %-17s | %6s %5s %6s\n", "",
           "S", "D", "psi", "R", "jam", "friction", "outcome", "", "launch (m/s)", "bend (cm)",
           "impact", "at", "offset");
    printf("%-6s %4s %4s %4s %1s %3s %11s | %-8s %-10s | %6s %6s %6s | %5s %5s %5s | %6s %5s "
           "%6s\n",
           "drop", "mm", "cm", "deg", "", "", "mN / s", "model", "recorded", "model", "rec",
           "diff", "model", "rec", "diff", "m/s", "s", "mm");
    for (int i = 0; i < c->n; i++) {
        const struct drop_row *row = &c->rows[i];
        const struct felds_config *k = &row->cfg;
        const struct felds_drop *d = row->drop;
        const struct felds_flight_result *f = &row->r.flight;
        char friction[32];
        snprintf(friction, sizeof friction, "%.1f / %s", 1e3 * k->tether.friction,
                 isnan(k->tether.friction_time) ? "all" : "");
        if (!isnan(k->tether.friction_time))
            snprintf(friction + strlen(friction), sizeof friction - strlen(friction), "%.2g",
                     k->tether.friction_time);
        printf("%-6s %4.0f %4.0f %4.1f %1d %3s %11s | %-8s %-10s |", d->name,
               1e3 * k->gun.compression, 1e2 * k->gun.distance,
               k->gun.misalignment * 180 / FELDS_PI, release_type(k),
               k->tether.jam.active == 1 ? "yes" : "no", friction, felds_outcome_name(f->outcome),
               recorded_outcome(d->docked));
        cell(f->launch_speed, 1, "%.4f", 6);
        cell(d->recorded_launch_speed, 1, "%.4f", 6);
        cell(f->launch_speed - d->recorded_launch_speed, 1, "%+.4f", 6);
        printf(" |");
        cell(row->r.bend, 1e2, "%.2f", 5);
        cell(d->recorded_bend, 1e2, "%.2f", 5);
        cell(row->r.bend - d->recorded_bend, 1e2, "%+.2f", 5);
        printf(" |");
        cell(f->impact_speed, 1, "%.3f", 6);
        cell(f->t_contact, 1, "%.2f", 5);
        cell(row->r.contact_offset, 1e3, "%.1f", 6);
        if (f->outcome == FELDS_STALL)
            printf("  stalls at %.2f s, %.1f cm from the face", f->t_end,
                   1e2 * (f->position[2] - k->probe.radius));
        printf("\n");
    }
    printf("\n%d of %d drops with a recorded outcome come out as recorded\nwrote:\n",
           c->agreeing, c->recorded);
    for (int i = 0; i < c->nfiles; i++)
        printf("  %s\n", c->files[i]);
}

static void print_json(const struct campaign *c)
{
    struct json j;
    json_init(&j, stdout);
    json_object_begin(&j, NULL);
    json_array_begin(&j, "drops");
    for (int i = 0; i < c->n; i++) {
        const struct drop_row *row = &c->rows[i];
        const struct felds_config *k = &row->cfg;
        const struct felds_drop *d = row->drop;
        const struct felds_flight_result *f = &row->r.flight;
        json_object_begin(&j, NULL);
        json_string(&j, "drop", d->name);
        json_object_begin(&j, "parameters");
        json_number(&j, "compression", k->gun.compression);
        json_number(&j, "distance", k->gun.distance);
        json_number(&j, "misalignment", k->gun.misalignment);
        json_int(&j, "release", release_type(k));
        json_bool(&j, "jammed", k->tether.jam.active == 1);
        json_number(&j, "tether_friction", k->tether.friction);
        json_number(&j, "friction_time", k->tether.friction_time);
        json_number(&j, "lateral_friction", k->tether.lateral_friction);
        json_object_end(&j);
        json_object_begin(&j, "simulated");
        json_string(&j, "outcome", felds_outcome_name(f->outcome));
        json_number(&j, "launch_speed", f->launch_speed);
        json_number(&j, "bend", row->r.bend);
        json_number(&j, "t_contact", f->t_contact);
        json_number(&j, "impact_speed", f->impact_speed);
        json_number(&j, "contact_offset", row->r.contact_offset);
        json_number(&j, "t_end", f->t_end);
        json_object_end(&j);
        json_object_begin(&j, "recorded");
        if (d->docked < 0)
            json_null(&j, "docked");
        else
            json_bool(&j, "docked", d->docked);
        json_number(&j, "launch_speed", d->recorded_launch_speed);
        json_number(&j, "bend", d->recorded_bend);
        json_object_end(&j);
        json_object_begin(&j, "difference");
        json_number(&j, "launch_speed", f->launch_speed - d->recorded_launch_speed);
        json_number(&j, "bend", row->r.bend - d->recorded_bend);
        json_object_end(&j);
        if (row->r.agrees < 0)
            json_null(&j, "agrees");
        else
            json_bool(&j, "agrees", row->r.agrees);
        json_object_end(&j);
    }
    json_array_end(&j);
    json_int(&j, "agreeing", c->agreeing);
    json_int(&j, "recorded", c->recorded);
    json_array_begin(&j, "files");
    for (int i = 0; i < c->nfiles; i++)
        json_string(&j, NULL, c->files[i]);
    json_array_end(&j);
    json_object_end(&j);
}

/* ---- running it --------------------------------------------------------------------------- */

/* Each drop's experiment, before anything is flown or written: a bad override or drop is
 * reported at once. */
static int load_drops(struct campaign *c)
{
    int code = cli_load_experiment(c->file, NULL, &c->co, &c->base);
    if (code != 0)
        return code;
    if (c->base.n_drops == 0)
        return cli_usage(&cli_campaign_command, "the experiment has no drops: nothing to fly");
    c->n = c->base.n_drops;
    for (int i = 0; i < c->n && code == 0; i++) {
        c->rows[i].drop = &c->base.drops[i];
        code = cli_load_experiment(c->file, c->base.drops[i].name, &c->co, &c->rows[i].cfg);
    }
    return code;
}

static int fly_drops(struct campaign *c, struct felds_error *err)
{
    struct felds_flight_shared *shared;
    int st = felds_flight_shared_create(&shared, err);
    struct progress pg;
    progress_start(&pg, "campaign", c->co.quiet || c->co.json);
    for (int i = 0; st == FELDS_OK && i < c->n; i++) {
        struct drop_row *row = &c->rows[i];
        struct felds_trajectory tr;
        st = felds_drop_simulate(&row->cfg, row->drop, shared, 1e-3, &tr, &row->r, err);
        if (st == FELDS_OK)
            st = drop_files(c, row, &tr, row->cfg.probe.radius, err);
        c->recorded += row->r.agrees >= 0, c->agreeing += row->r.agrees == 1;
        felds_trajectory_free(&tr);
        progress_update(&pg, (i + 1.0) / c->n);
    }
    progress_finish(&pg);
    felds_flight_shared_free(shared);
    return st == FELDS_OK ? write_table(c, err) : st;
}

static int run(int argc, char **argv)
{
    static const struct option options[] = {
        {"format", required_argument, NULL, OPT_FORMAT}, CLI_EXACT_OPTION, CLI_COMMON_OPTIONS,
        {0, 0, 0, 0}};
    static struct campaign c; /* large: keep it off the stack */
    memset(&c, 0, sizeof c);
    c.co.out_dir = "felds-out";
    c.format = "png";
    int opt, code;
    cli_options_begin();
    while ((code = cli_next_option(argc, argv, options, &cli_campaign_command, &c.co, &opt)) ==
           CLI_OPTION)
        c.format = optarg;
    if (code != CLI_DONE)
        return code;
    if (cli_check_format(&cli_campaign_command, c.format) ||
        cli_experiment_argument(&cli_campaign_command, argc, argv, &c.file))
        return 2;
    if ((code = load_drops(&c)) != 0 || (code = cli_make_out_dir(c.co.out_dir)) != 0)
        return code;
    struct felds_error err;
    felds_error_clear(&err);
    if (fly_drops(&c, &err) != FELDS_OK)
        return cli_report(&err);
    if (c.co.json)
        print_json(&c);
    else
        print_text(&c);
    return 0;
}
