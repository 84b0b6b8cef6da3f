/* felds CLI — `felds sweep` and `felds montecarlo`: many flights over a grid of values or
 * random draws. */
#define _POSIX_C_SOURCE 200809L
#include "cli.h"
#include "json.h"
#include "progress.h"
#include "felds/plot.h"
#include "felds/study.h"

#include <errno.h>
#include <math.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static int run_sweep(int argc, char **argv);
static int run_montecarlo(int argc, char **argv);

static const char sweep_help[] =
    "usage: felds sweep [FILE] --vary key=START:STOP:COUNT ... [--out RESULTS.csv]\n"
    "                   [--paths FIGURE.png|svg|pdf] [--threads N] [--rtol R] [--exact]\n"
    "                   [--json]\n\n"
    "One flight (felds fly) for every combination of the varied experiment values (SI\n"
    "numbers; COUNT points from START to STOP), e.g. --vary gun.distance=0.1:0.7:7\n"
    "--vary probe.mass=0.1:0.5:3 for the design study of §2.2.1 (Fig. 2.4). Writes a CSV row\n"
    "per flight: the varied values, outcome, t_contact_s, impact_speed_m_s, launch_speed_m_s,\n"
    "max_lateral_m, t_end_s (default sweep.csv). JSON: {flights, outcomes:{...}, file}.\n"
    "  --paths FIGURE  every flight's path (distance from the axis against height above the\n"
    "                  face) with the face's edge, as in Fig. 2.4 (at most 200 flights)\n"
    "  --threads N     OpenMP threads (default: all cores); the CSV does not change\n"
    "  --rtol R        integrator tolerance (default 1e-8)\n"
    "  --exact         off the axis, a coil's force from the multipole series at every\n"
    "                  step, not the error-controlled table (magnet.flight_force: exact)\n";

static const char montecarlo_help[] =
    "usage: felds montecarlo [FILE] --runs N [--seed S] --dist key=normal:MEAN:SD|uniform:LO:HI\n"
    "                        ... [--threads N] [--checkpoint FILE] [--rtol R] [--exact]\n"
    "                        [--out RUNS.csv] [--json]\n\n"
    "The capture probability: N flights with the experiment values drawn from the given\n"
    "distributions (SI numbers). Run i draws its numbers from a generator seeded by (S, i)\n"
    "alone, so results do not depend on how the runs are split. The 95 % interval is\n"
    "Wilson's. JSON: {runs, docked, p_docked, ci95:[lo,hi], outcomes:{...}}; --out writes\n"
    "one CSV row per run.\n"
    "  --threads N         OpenMP threads (default: all cores); the result does not change\n"
    "  --rtol R            integrator tolerance (default 1e-6: impact speeds to ~1e-5 on the\n"
    "                      axis, within 3e-4 off it)\n"
    "  --exact             off the axis, a coil's force from the multipole series at\n"
    "                      every step, not the error-controlled table\n"
    "  --checkpoint FILE   record the finished runs about every quarter second; run the\n"
    "                      same command again to resume after an interruption (Ctrl-C\n"
    "                      stops cleanly, exit 130) or a kill\n"
    "Under mpirun -np P the runs are shared among the processes (run i to process i mod P)\n"
    "and process 0 reports and keeps the checkpoint; the answer is the same as with one\n"
    "process.\n";

const struct cli_command cli_sweep_command = {
    "sweep", run_sweep, "flights over a grid of experiment values", sweep_help};
const struct cli_command cli_montecarlo_command = {
    "montecarlo", run_montecarlo, "capture probability by Monte Carlo", montecarlo_help};

enum {
    OPT_VARY = OPT_FIRST_COMMAND_OPTION,
    OPT_RUNS,
    OPT_SEED,
    OPT_DIST,
    OPT_THREADS,
    OPT_CHECKPOINT,
    OPT_PATHS,
    OPT_RTOL
};

struct batch {
    struct cli_common co;
    const struct cli_command *cmd;
    const char *file;
    struct felds_study study;
    const char *checkpoint;
    const char *paths; /* --paths FIGURE */
};

static int parse_axis(struct batch *b, const char *text, int dist)
{
    if (b->study.naxes == FELDS_STUDY_MAX_AXES)
        return cli_usage(b->cmd, "at most %d varied keys", FELDS_STUDY_MAX_AXES);
    struct felds_error err;
    felds_error_clear(&err);
    if (felds_study_axis_parse(text, dist, &b->study.axes[b->study.naxes], &err) != FELDS_OK)
        return cli_usage(b->cmd, "--%s: %s", dist ? "dist" : "vary", err.message);
    b->study.naxes++;
    return 0;
}

static int parse(int argc, char **argv, struct batch *b, int dist)
{
    static const struct option options[] = {{"vary", required_argument, NULL, OPT_VARY},
                                            {"runs", required_argument, NULL, OPT_RUNS},
                                            {"seed", required_argument, NULL, OPT_SEED},
                                            {"dist", required_argument, NULL, OPT_DIST},
                                            {"threads", required_argument, NULL, OPT_THREADS},
                                            {"checkpoint", required_argument, NULL, OPT_CHECKPOINT},
                                            {"paths", required_argument, NULL, OPT_PATHS},
                                            {"rtol", required_argument, NULL, OPT_RTOL},
                                            CLI_EXACT_OPTION,
                                            CLI_COMMON_OPTIONS,
                                            {0, 0, 0, 0}};
    int c, code, runs = 0;
    b->study.rtol = dist ? 1e-6 : 1e-8;
    cli_options_begin();
    while ((code = cli_next_option(argc, argv, options, b->cmd, &b->co, &c)) == CLI_OPTION) {
        int mc_only = c == OPT_RUNS || c == OPT_SEED || c == OPT_DIST || c == OPT_CHECKPOINT;
        int sweep_only = c == OPT_VARY || c == OPT_PATHS;
        if ((sweep_only && dist) || (mc_only && !dist)) {
            const struct option *o = options;
            while (o->val != c)
                o++;
            return cli_usage(b->cmd, "option '--%s' does not go with felds %s", o->name,
                             b->cmd->name);
        }
        if (c == OPT_RUNS) {
            if (cli_count("runs", optarg, &runs))
                return 2;
        } else if (c == OPT_THREADS) {
            if (cli_count("threads", optarg, &b->study.threads))
                return 2;
        } else if (c == OPT_RTOL) {
            if (cli_tolerance(optarg, &b->study.rtol))
                return 2;
        } else if (c == OPT_CHECKPOINT) {
            b->checkpoint = optarg;
        } else if (c == OPT_PATHS) {
            const char *dot = strrchr(optarg, '.');
            if (!dot || (strcmp(dot, ".png") && strcmp(dot, ".svg") && strcmp(dot, ".pdf")))
                return cli_usage(b->cmd, "--paths names a .png, .svg or .pdf figure");
            b->paths = optarg;
        } else if (c == OPT_SEED) {
            char *end;
            errno = 0;
            b->study.seed = strtoull(optarg, &end, 10);
            if (*end || end == optarg || errno == ERANGE || optarg[strspn(optarg, " ")] == '-')
                return cli_usage(b->cmd, "--seed takes a whole number from 0 to %llu, not '%s'",
                                 (unsigned long long)-1, optarg);
        } else if ((code = parse_axis(b, optarg, dist)) != 0) {
            return code;
        }
    }
    if (code != CLI_DONE)
        return code;
    if (cli_experiment_argument(b->cmd, argc, argv, &b->file))
        return 2;
    if (b->study.naxes == 0)
        return cli_usage(b->cmd, dist ? "give at least one --dist" : "give at least one --vary");
    if (dist && runs < 1)
        return cli_usage(b->cmd, "give --runs N");
    b->study.runs = runs;
    return -1;
}

/* ---- what the runs write and print ----------------------------------------------------------- */

struct output {
    struct felds_outfile of;
    int open, naxes;
};

/* A CSV number, or an empty field for NaN (no contact). */
static void csv_field(FILE *fp, double v, const char *after)
{
    if (isnan(v))
        fputs(after, fp);
    else
        fprintf(fp, "%.12g%s", v, after);
}

struct hooks {
    struct output out;
    struct progress pg;
};

static void on_run(long i, const double *v, const struct felds_flight_result *r, void *user)
{
    struct output *o = &((struct hooks *)user)->out;
    (void)i;
    if (!o->open)
        return;
    for (int k = 0; k < o->naxes; k++)
        csv_field(o->of.fp, v[k], ",");
    fprintf(o->of.fp, "%s,", felds_outcome_name(r->outcome));
    csv_field(o->of.fp, r->t_contact, ",");
    csv_field(o->of.fp, r->impact_speed, ",");
    csv_field(o->of.fp, r->launch_speed, ",");
    csv_field(o->of.fp, r->max_lateral, ",");
    csv_field(o->of.fp, r->t_end, "\n");
}

static int open_output(struct output *o, const char *path, const struct felds_study *s,
                       struct felds_error *err)
{
    int st = felds_outfile_open(&o->of, path, err);
    if (st != FELDS_OK)
        return st;
    o->open = 1, o->naxes = s->naxes;
    for (int i = 0; i < s->naxes; i++)
        fprintf(o->of.fp, "%s,", s->axes[i].key);
    fputs("outcome,t_contact_s,impact_speed_m_s,launch_speed_m_s,max_lateral_m,t_end_s\n",
          o->of.fp);
    return FELDS_OK;
}

static void on_progress(double fraction, void *user)
{
    progress_update(&((struct hooks *)user)->pg, fraction);
}

static void outcomes_json(struct json *j, const long *count)
{
    json_object_begin(j, "outcomes");
    for (int o = 0; o <= FELDS_TIMEOUT; o++)
        json_int(j, felds_outcome_name(o), count[o]);
    json_object_end(j);
}

/* Every flight's path: distance from the axis and height of its lowest point above the face,
 * in mm, with the face's edge. */
static int draw_paths(const char *figure, struct felds_trajectory *paths, int n,
                      const struct felds_config *cfg, struct felds_error *err)
{
    double edge = 1e3 * felds_flight_face_radius(cfg), radius = cfg->probe.radius;
    size_t rows = 0;
    for (int i = 0; i < n; i++)
        rows += (size_t)paths[i].n;
    struct felds_plot_series *series = calloc((size_t)n, sizeof *series);
    double *xy = malloc(sizeof *xy * 2 * (rows + 1));
    int st = series && xy ? FELDS_OK : felds_error_set(err, FELDS_ERR_NOMEM, "out of memory");
    double *at = xy;
    for (int i = 0; st == FELDS_OK && i < n; i++) {
        double *r = at, *z = at + paths[i].n;
        for (int k = 0; k < paths[i].n; k++) {
            const double *row = paths[i].rows + (size_t)k * FELDS_TRAJECTORY_COLUMNS;
            r[k] = 1e3 * hypot(row[1], row[2]), z[k] = 1e3 * (row[3] - radius);
        }
        series[i] = (struct felds_plot_series){r, z, paths[i].n, NULL, 0};
        at += 2 * (size_t)paths[i].n;
    }
    struct felds_plot plot = {.title = "Sweep: the probe's paths and the face's edge",
                              .xlabel = "distance from the axis (mm)",
                              .ylabel = "height above the face (mm)",
                              .series = series,
                              .nseries = n,
                              .markers = &edge,
                              .nmarkers = 1};
    if (st == FELDS_OK)
        st = felds_plot_write(&plot, figure, err);
    free(series);
    free(xy);
    return st;
}

static int run_sweep(int argc, char **argv)
{
    static struct batch b;
    memset(&b, 0, sizeof b);
    b.cmd = &cli_sweep_command;
    int code = parse(argc, argv, &b, 0);
    if (code >= 0)
        return code;
    static struct felds_config cfg;
    if ((code = cli_load_experiment(b.file, NULL, &b.co, &cfg)) != 0)
        return code;
    struct felds_error err;
    felds_error_clear(&err);
    long total;
    if (felds_sweep_size(&b.study, &total, &err) != FELDS_OK)
        return cli_usage(b.cmd, "%s", err.message);
    if (b.paths && total > FELDS_SWEEP_MAX_PATHS)
        return cli_usage(b.cmd, "--paths draws at most %d flights, not %ld",
                         FELDS_SWEEP_MAX_PATHS, total);
    static struct felds_trajectory paths[FELDS_SWEEP_MAX_PATHS];
    static struct hooks h;
    memset(&h, 0, sizeof h);
    const char *path = b.co.out_dir ? b.co.out_dir : "sweep.csv";
    if (open_output(&h.out, path, &b.study, &err) != FELDS_OK)
        return cli_report(&err);
    progress_start(&h.pg, "sweep", b.co.quiet || b.co.json);
    struct felds_study_hooks hooks = {on_run, on_progress, NULL, b.paths ? paths : NULL, &h, NULL};
    struct felds_study_tally t;
    int st = felds_study_run(&cfg, &b.study, 0, NULL, NULL, &hooks, &t, &err);
    progress_finish(&h.pg);
    if (st == FELDS_OK)
        st = felds_outfile_commit(&h.out.of, &err);
    else
        felds_outfile_abort(&h.out.of);
    if (st == FELDS_OK && b.paths)
        st = draw_paths(b.paths, paths, (int)total, &cfg, &err);
    for (int i = 0; b.paths && i < total; i++)
        felds_trajectory_free(&paths[i]);
    if (st != FELDS_OK)
        return cli_report(&err);
    if (b.co.json) {
        struct json j;
        json_init(&j, stdout);
        json_object_begin(&j, NULL);
        json_int(&j, "flights", total);
        outcomes_json(&j, t.count);
        json_string(&j, "file", path);
        json_object_end(&j);
    } else {
        printf("%ld flights:", total);
        for (int o = 0; o <= FELDS_TIMEOUT; o++)
            if (t.count[o])
                printf(" %ld %s", t.count[o], felds_outcome_name(o));
        printf("\nwrote %s\n", path);
    }
    return 0;
}

/* ---- Monte Carlo ----------------------------------------------------------------------------- */

static volatile sig_atomic_t interrupted;

static void on_sigint(int sig)
{
    (void)sig;
    interrupted = 1;
}

static void report(const struct batch *b, const struct felds_study_tally *t)
{
    if (b->co.json) {
        struct json j;
        json_init(&j, stdout);
        json_object_begin(&j, NULL);
        json_int(&j, "runs", t->runs);
        json_int(&j, "docked", t->count[FELDS_DOCKED]);
        json_number(&j, "p_docked", t->p_docked);
        json_numbers(&j, "ci95", t->ci95, 2);
        outcomes_json(&j, t->count);
        json_object_end(&j);
    } else {
        printf("%ld runs: %ld docked, p = %.4f (95 %% interval %.4f..%.4f)\n", t->runs,
               t->count[FELDS_DOCKED], t->p_docked, t->ci95[0], t->ci95[1]);
    }
}

/* The exit code for a study that failed: interrupted (130), an error reported here, or one
 * that another process reports (1). */
static int failure(const struct batch *b, const struct felds_study_tally *t, int lead, int st,
                   const struct felds_error *err)
{
    if (st == FELDS_ERR_INTERRUPTED) {
        if (lead)
            fprintf(stderr, "felds: interrupted after %ld of %ld runs%s\n", t->done, t->runs,
                    b->checkpoint ? "; the same command resumes from the checkpoint" : "");
        return 130;
    }
    if (!err->message[0])
        return felds_status_is_input_error(st) ? 2 : 1;
    if (st == FELDS_ERR_IO && b->checkpoint)
        return cli_report(err), 2;
    return cli_report(err);
}

static int montecarlo(int argc, char **argv, const struct cli_processes *procs)
{
    static struct batch b;
    memset(&b, 0, sizeof b);
    b.cmd = &cli_montecarlo_command;
    int code = parse(argc, argv, &b, 1);
    if (code >= 0)
        return code;
    static struct felds_config cfg;
    if ((code = cli_load_experiment(b.file, NULL, &b.co, &cfg)) != 0)
        return code;
    const int lead = procs->p.rank == 0; /* process 0 tallies, writes and reports */
    static struct hooks h;
    memset(&h, 0, sizeof h);
    struct felds_error err;
    felds_error_clear(&err);
    int refused = lead && b.co.out_dir && open_output(&h.out, b.co.out_dir, &b.study, &err);
    if (procs->p.share)
        procs->p.share(&refused, procs->p.user);
    if (refused)
        return lead ? cli_report(&err) : 2;
    interrupted = 0;
    struct sigaction sa = {0}, old;
    sa.sa_handler = on_sigint;
    sigaction(SIGINT, &sa, &old);
    progress_start(&h.pg, "montecarlo", b.co.quiet || b.co.json || !lead);
    struct felds_study_hooks hooks = {on_run, on_progress, &interrupted, NULL, &h, NULL};
    struct felds_study_tally t;
    int st = felds_study_run(&cfg, &b.study, 1, b.checkpoint, &procs->p, &hooks, &t, &err);
    progress_finish(&h.pg);
    sigaction(SIGINT, &old, NULL);
    if (st == FELDS_OK && h.out.open)
        st = felds_outfile_commit(&h.out.of, &err);
    else if (h.out.open)
        felds_outfile_abort(&h.out.of);
    if (st != FELDS_OK)
        return failure(&b, &t, lead, st, &err);
    if (lead)
        report(&b, &t);
    return 0;
}

static int run_montecarlo(int argc, char **argv)
{
    struct cli_processes procs;
    int st = cli_processes_begin(&procs);
    return st ? st : cli_processes_end(&procs, montecarlo(argc, argv, &procs));
}
