/* felds CLI — `felds sweep` and `felds montecarlo`: many flights over a grid of values or
 * random draws. */
#define _POSIX_C_SOURCE 200809L
#include "cli.h"
#include "json.h"
#include "progress.h"
#include "felds/ode.h"
#include "felds/plot.h"

#include <limits.h>
#include <math.h>
#include <signal.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>
#ifdef _OPENMP
#include <omp.h>
#endif
#ifdef FELDS_HAVE_MPI
#include <mpi.h>
#endif

static int run_sweep(int argc, char **argv);
static int run_montecarlo(int argc, char **argv);
struct processes;
static int montecarlo(int argc, char **argv, struct processes *procs);

static const char sweep_help[] =
    "usage: felds sweep [FILE] --vary key=START:STOP:COUNT ... [--out RESULTS.csv]\n"
    "                   [--paths FIGURE.png|svg|pdf] [--rtol R] [--json]\n\n"
    "One flight (felds fly) for every combination of the varied experiment values (SI\n"
    "numbers; COUNT points from START to STOP), e.g. --vary gun.distance=0.1:0.7:7\n"
    "--vary probe.mass=0.1:0.5:3 for the design study of §2.2.1 (Fig. 2.4). Writes a CSV row\n"
    "per flight: the varied values, outcome, t_contact_s, impact_speed_m_s, launch_speed_m_s,\n"
    "max_lateral_m, t_end_s (default sweep.csv). JSON: {flights, outcomes:{...}, file}.\n"
    "  --paths FIGURE  every flight's path (distance from the axis against height above the\n"
    "                  face) with the face's edge, as in Fig. 2.4 (at most 200 flights)\n"
    "  --rtol R        integrator tolerance (default 1e-8)\n";

static const char montecarlo_help[] =
    "usage: felds montecarlo [FILE] --runs N [--seed S] --dist key=normal:MEAN:SD|uniform:LO:HI\n"
    "                        ... [--threads N] [--checkpoint FILE] [--rtol R] [--out RUNS.csv]\n"
    "                        [--json]\n\n"
    "The capture probability: N flights with the experiment values drawn from the given\n"
    "distributions (SI numbers). Run i draws its numbers from a generator seeded by (S, i)\n"
    "alone, so results do not depend on how the runs are split. The 95 % interval is\n"
    "Wilson's. JSON: {runs, docked, p_docked, ci95:[lo,hi], outcomes:{...}}; --out writes\n"
    "one CSV row per run.\n"
    "  --threads N         OpenMP threads (default: all cores); the result does not change\n"
    "  --rtol R            integrator tolerance (default 1e-6: impact speeds to ~1e-6)\n"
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
    OPT_RTOL,
    MAX_AXES = 8,
    MAX_PATHS = 200
};

struct axis {
    char key[FELDS_ERROR_KEY_MAX];
    double a, b; /* sweep: start, stop; montecarlo: mean, sd or lo, hi */
    int count;   /* sweep points */
    int normal;  /* montecarlo: 1 normal, 0 uniform */
};

/* "key=A:B:C" into the axis; three numbers for a sweep, or a distribution name and two. */
static int parse_axis(const struct cli_command *cmd, const char *text, int dist, struct axis *ax)
{
    const char *eq = strchr(text, '=');
    if (!eq || eq == text || (size_t)(eq - text) >= sizeof ax->key)
        return cli_usage(cmd, "expected key=..., got '%s'", text);
    memcpy(ax->key, text, (size_t)(eq - text));
    ax->key[eq - text] = '\0';
    char name[16];
    if (dist) {
        if (sscanf(eq + 1, "%15[a-z]:%lf:%lf", name, &ax->a, &ax->b) != 3 ||
            (strcmp(name, "normal") && strcmp(name, "uniform")))
            return cli_usage(cmd, "expected key=normal:MEAN:SD or key=uniform:LO:HI, got '%s'",
                             text);
        ax->normal = strcmp(name, "normal") == 0;
        if (!(ax->b >= 0) || (!ax->normal && !(ax->b >= ax->a)))
            return cli_usage(cmd, "'%s': SD must be >= 0 and HI >= LO", text);
        return 0;
    }
    if (sscanf(eq + 1, "%lf:%lf:%d", &ax->a, &ax->b, &ax->count) != 3 || ax->count < 1 ||
        ax->count > 10000)
        return cli_usage(cmd, "expected key=START:STOP:COUNT (COUNT 1..10000), got '%s'", text);
    return 0;
}

/* A flight's path sampled every 5 ms from the integrator's dense output: distance from the
 * axis and height of its lowest point above the face, in mm. */
enum { PATH_POINTS = 2000 };
struct path {
    double r[PATH_POINTS], z[PATH_POINTS];
    int n;
    double next, face_radius, probe_radius;
};

static void record(const void *dense, void *user)
{
    const struct felds_ode_dense *d = dense;
    struct path *p = user;
    for (; p->next <= d->t_stop && p->n < PATH_POINTS; p->next += 5e-3, p->n++) {
        double y[FELDS_ODE_MAX_DIM];
        felds_ode_dense_eval(d, p->next, y);
        p->r[p->n] = 1e3 * hypot(y[0], y[1]);
        p->z[p->n] = 1e3 * (y[2] - p->probe_radius);
    }
}

/* base with the axes' values v applied, finished into cfg; errors name the assignment. */
static int configure(const struct felds_config *base, const struct axis *axes, const double *v,
                     int n, struct felds_config *cfg, struct felds_error *err)
{
    *cfg = *base; /* each flight its own copy: threads may share base */
    for (int i = 0; i < n; i++) {
        char set[FELDS_ERROR_KEY_MAX + 40];
        snprintf(set, sizeof set, "%s=%.17g", axes[i].key, v[i]);
        int st = felds_config_set(cfg, set, err);
        if (st != FELDS_OK)
            return st;
    }
    return felds_config_finish(cfg, err);
}

/* The flight for the values v, set up once so that every other flight borrows the files it
 * read (force table, friction series) instead of reading them again. */
static int load_files(const struct felds_config *base, const struct axis *axes, const double *v,
                      int n, struct felds_flight *loaded, struct felds_error *err)
{
    static struct felds_config cfg;
    int st = configure(base, axes, v, n, &cfg, err);
    return st == FELDS_OK ? felds_flight_setup(&cfg, loaded, err) : st;
}

/* One flight of base with the axes' values, borrowing loaded's files, its path into path
 * unless NULL. */
static int fly_with(const struct felds_config *base, const struct felds_flight *loaded,
                    const struct axis *axes, const double *v, int n, double rtol,
                    struct felds_flight_result *r, struct path *path, struct felds_error *err)
{
    struct felds_config cfg;
    struct felds_flight f;
    int st = configure(base, axes, v, n, &cfg, err);
    if (st == FELDS_OK)
        st = felds_flight_setup_sharing(&cfg, loaded, &f, err);
    if (st == FELDS_OK) {
        if (path)
            path->n = 0, path->next = 0, path->face_radius = f.face_radius,
            path->probe_radius = f.radius;
        st = felds_fly(&f, rtol, path ? record : NULL, path, r, err);
        felds_flight_free(&f);
    }
    return st;
}

struct output {
    struct felds_outfile of;
    int open;
};

/* A CSV number, or an empty field for NaN (no contact). */
static void field(FILE *fp, double v, const char *after)
{
    if (isnan(v))
        fputs(after, fp);
    else
        fprintf(fp, "%.12g%s", v, after);
}

static void row(struct output *o, const double *v, int n, const struct felds_flight_result *r)
{
    if (!o->open)
        return;
    for (int i = 0; i < n; i++)
        field(o->of.fp, v[i], ",");
    fprintf(o->of.fp, "%s,", felds_outcome_name(r->outcome));
    field(o->of.fp, r->t_contact, ",");
    field(o->of.fp, r->impact_speed, ",");
    field(o->of.fp, r->launch_speed, ",");
    field(o->of.fp, r->max_lateral, ",");
    field(o->of.fp, r->t_end, "\n");
}

static int open_output(struct output *o, const char *path, const struct axis *axes, int n,
                       struct felds_error *err)
{
    int st = felds_outfile_open(&o->of, path, err);
    if (st != FELDS_OK)
        return st;
    o->open = 1;
    for (int i = 0; i < n; i++)
        fprintf(o->of.fp, "%s,", axes[i].key);
    fputs("outcome,t_contact_s,impact_speed_m_s,launch_speed_m_s,max_lateral_m,t_end_s\n",
          o->of.fp);
    return FELDS_OK;
}

static void outcomes_json(struct json *j, const int *count)
{
    json_object_begin(j, "outcomes");
    for (int o = 0; o <= FELDS_TIMEOUT; o++)
        json_int(j, felds_outcome_name(o), count[o]);
    json_object_end(j);
}

struct batch {
    struct cli_common co;
    const struct cli_command *cmd;
    const char *file;
    struct axis axes[MAX_AXES];
    int naxes, runs, threads;
    unsigned long long seed;
    const char *checkpoint;
    const char *paths; /* --paths FIGURE */
    double rtol;       /* the integrator's relative tolerance */
};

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
                                            CLI_COMMON_OPTIONS,
                                            {0, 0, 0, 0}};
    int c, code;
    b->rtol = dist ? 1e-6 : 1e-8;
    cli_options_begin();
    while ((code = cli_next_option(argc, argv, options, b->cmd, &b->co, &c)) == CLI_OPTION) {
        int sweep_only = c == OPT_VARY || c == OPT_PATHS;
        if ((sweep_only && dist) || (!sweep_only && !dist)) {
            const struct option *o = options;
            while (o->val != c)
                o++;
            return cli_usage(b->cmd, "option '--%s' does not go with felds %s", o->name,
                             b->cmd->name);
        }
        if (c == OPT_RUNS) {
            if (cli_count("runs", optarg, &b->runs))
                return 2;
        } else if (c == OPT_THREADS) {
            if (cli_count("threads", optarg, &b->threads))
                return 2;
        } else if (c == OPT_RTOL) {
            if (cli_tolerance(optarg, &b->rtol))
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
            b->seed = strtoull(optarg, &end, 10);
            if (*end || end == optarg)
                return cli_usage(b->cmd, "--seed takes a whole number");
        } else {
            if (b->naxes == MAX_AXES)
                return cli_usage(b->cmd, "at most %d varied keys", MAX_AXES);
            if ((code = parse_axis(b->cmd, optarg, dist, &b->axes[b->naxes])) != 0)
                return code;
            b->naxes++;
        }
    }
    if (code != CLI_DONE)
        return code;
    if (cli_experiment_argument(b->cmd, argc, argv, &b->file))
        return 2;
    if (b->naxes == 0)
        return cli_usage(b->cmd, dist ? "give at least one --dist" : "give at least one --vary");
    if (dist && b->runs < 1)
        return cli_usage(b->cmd, "give --runs N");
    return -1;
}

static int draw_paths(const char *figure, const struct path *paths, int n,
                      struct felds_error *err)
{
    struct felds_plot_series *series = calloc((size_t)n, sizeof *series);
    if (!series)
        return felds_error_set(err, FELDS_ERR_NOMEM, "out of memory");
    for (int i = 0; i < n; i++)
        series[i] = (struct felds_plot_series){paths[i].r, paths[i].z, paths[i].n, NULL, 0};
    double edge = 1e3 * paths[0].face_radius;
    struct felds_plot plot = {.title = "Sweep: the probe's paths and the face's edge",
                              .xlabel = "distance from the axis (mm)",
                              .ylabel = "height above the face (mm)",
                              .series = series,
                              .nseries = n,
                              .markers = &edge,
                              .nmarkers = 1};
    int st = felds_plot_write(&plot, figure, err);
    free(series);
    return st;
}

/* The values of the sweep's k-th flight (the last axis varies fastest). */
static void sweep_values(const struct batch *b, long k, double *v)
{
    for (int i = b->naxes - 1; i >= 0; i--) {
        const struct axis *ax = &b->axes[i];
        int idx = (int)(k % ax->count);
        k /= ax->count;
        v[i] = ax->count > 1 ? ax->a + (ax->b - ax->a) * idx / (ax->count - 1) : ax->a;
    }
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
    if ((code = cli_load_experiment(b.file, &b.co, &cfg)) != 0)
        return code;
    long total = 1;
    for (int i = 0; i < b.naxes; i++)
        total *= b.axes[i].count;
    if (total > 1000000)
        return cli_usage(b.cmd, "%ld flights is too many for one sweep", total);
    if (b.paths && total > MAX_PATHS)
        return cli_usage(b.cmd, "--paths draws at most %d flights, not %ld", MAX_PATHS, total);
    struct path *paths = b.paths ? calloc((size_t)total, sizeof *paths) : NULL;
    if (b.paths && !paths)
        return cli_usage(NULL, "out of memory for %ld paths", total);
    struct felds_error err;
    felds_error_clear(&err);
    struct output out = {0};
    const char *path = b.co.out_dir ? b.co.out_dir : "sweep.csv";
    if (open_output(&out, path, b.axes, b.naxes, &err) != FELDS_OK)
        return cli_report(&err);
    int count[FELDS_TIMEOUT + 1] = {0};
    struct progress pg;
    progress_start(&pg, "sweep", b.co.quiet || b.co.json);
    double v[MAX_AXES];
    static struct felds_flight loaded;
    sweep_values(&b, 0, v);
    int st = load_files(&cfg, b.axes, v, b.naxes, &loaded, &err);
    for (long k = 0; k < total && st == FELDS_OK; k++) {
        struct felds_flight_result r;
        sweep_values(&b, k, v);
        st = fly_with(&cfg, &loaded, b.axes, v, b.naxes, b.rtol, &r, paths ? &paths[k] : NULL,
                      &err);
        if (st == FELDS_OK) {
            count[r.outcome]++;
            row(&out, v, b.naxes, &r);
            progress_update(&pg, (double)(k + 1) / total);
        }
    }
    felds_flight_free(&loaded);
    progress_finish(&pg);
    if (st != FELDS_OK) {
        felds_outfile_abort(&out.of);
        free(paths);
        return cli_report(&err);
    }
    st = felds_outfile_commit(&out.of, &err);
    if (st == FELDS_OK && paths)
        st = draw_paths(b.paths, paths, (int)total, &err);
    free(paths);
    if (st != FELDS_OK)
        return cli_report(&err);
    if (b.co.json) {
        struct json j;
        json_init(&j, stdout);
        json_object_begin(&j, NULL);
        json_int(&j, "flights", total);
        outcomes_json(&j, count);
        json_string(&j, "file", path);
        json_object_end(&j);
    } else {
        printf("%ld flights:", total);
        for (int o = 0; o <= FELDS_TIMEOUT; o++)
            if (count[o])
                printf(" %d %s", count[o], felds_outcome_name(o));
        printf("\nwrote %s\n", path);
    }
    return 0;
}

/* splitmix64: a generator for run i seeded by (seed, i) alone */
static uint64_t mix(uint64_t *s)
{
    uint64_t z = (*s += 0x9e3779b97f4a7c15ULL);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    return z ^ (z >> 31);
}

static double uniform01(uint64_t *s)
{
    return ((mix(s) >> 11) + 0.5) / 9007199254740992.0; /* in (0, 1) */
}

/* ---- the Monte Carlo runs, in batches that threads and processes share ----------------------
 *
 * A batch's runs are dealt out by index (run i to process i mod P under mpirun, P = 1
 * without) and among each process's threads; after each batch process 0 gathers the results
 * in run order, counts them, writes their CSV rows and appends them to the checkpoint. So
 * memory does not grow with the number of runs, and a checkpoint is a journal that a kill can
 * cut only in its last line. */

/* Batches of about a quarter of a second of work: short enough for Ctrl-C and a kill to lose
 * little, long enough that the processes seldom wait for each other. */
enum { MIN_BATCH = 16, MAX_BATCH = 16384 };

static double seconds_now(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return t.tv_sec + 1e-9 * t.tv_nsec;
}

/* The next batch's size from the last one's, which took `took` seconds. */
static int next_batch(int size, double took)
{
    double want = took > 0 ? size * 0.25 / took : 4.0 * size;
    want = fmin(want, 4.0 * size); /* grow gradually: the first runs may be quick */
    return want < MIN_BATCH ? MIN_BATCH : want > MAX_BATCH ? MAX_BATCH : (int)want;
}

/* What a run reports, as the processes exchange and the checkpoint records it. */
enum { R_OUTCOME, R_CONTACT, R_IMPACT, R_LAUNCH, R_LATERAL, R_END, RECORD };

static void to_record(const struct felds_flight_result *r, double *rec)
{
    rec[R_OUTCOME] = r->outcome, rec[R_CONTACT] = r->t_contact, rec[R_IMPACT] = r->impact_speed;
    rec[R_LAUNCH] = r->launch_speed, rec[R_LATERAL] = r->max_lateral, rec[R_END] = r->t_end;
}

static void from_record(const double *rec, struct felds_flight_result *r)
{
    memset(r, 0, sizeof *r);
    r->outcome = (enum felds_outcome)rec[R_OUTCOME];
    r->t_contact = rec[R_CONTACT], r->impact_speed = rec[R_IMPACT];
    r->launch_speed = rec[R_LAUNCH], r->max_lateral = rec[R_LATERAL], r->t_end = rec[R_END];
}

static volatile sig_atomic_t interrupted;

static void on_sigint(int sig)
{
    (void)sig;
    interrupted = 1;
}

static void draw(const struct batch *b, int i, double *v)
{
    uint64_t state = b->seed * 0x100000001b3ULL ^ (uint64_t)i * 0x9e3779b97f4a7c15ULL;
    for (int k = 0; k < b->naxes; k++) {
        const struct axis *ax = &b->axes[k];
        if (ax->normal) { /* Box–Muller */
            double u1 = uniform01(&state), u2 = uniform01(&state);
            v[k] = ax->a + ax->b * sqrt(-2.0 * log(u1)) * cos(2.0 * 3.14159265358979323846 * u2);
        } else {
            v[k] = ax->a + (ax->b - ax->a) * uniform01(&state);
        }
    }
}

/* The tally of the runs so far on process 0: outcome counts and the CSV rows. */
struct tally {
    const struct batch *b;
    int count[FELDS_TIMEOUT + 1];
    struct output out;
};

static void tally_add(struct tally *t, int i, const double *rec)
{
    double v[MAX_AXES];
    struct felds_flight_result r;
    from_record(rec, &r);
    draw(t->b, i, v); /* the draw is a function of seed and index alone */
    t->count[r.outcome]++;
    row(&t->out, v, t->b->naxes, &r);
}

/* What a checkpoint must match: the runs' definition (FNV-1a over the spec and the
 * experiment as felds writes it). */
static uint64_t run_signature(const struct batch *b, const struct felds_config *cfg)
{
    uint64_t h = 1469598103934665603ULL;
    char *yaml = NULL, buf[512];
    felds_config_to_yaml(cfg, &yaml, NULL);
    for (int k = -1; k < b->naxes; k++) {
        const char *text = buf;
        if (k < 0)
            snprintf(buf, sizeof buf, "%llu %d %.17g", b->seed, b->runs, b->rtol);
        else
            snprintf(buf, sizeof buf, "%s %d %.17g %.17g", b->axes[k].key, b->axes[k].normal,
                     b->axes[k].a, b->axes[k].b);
        for (const char *c = text; *c; c++)
            h = (h ^ (unsigned char)*c) * 1099511628211ULL;
    }
    for (const char *c = yaml ? yaml : ""; *c; c++)
        h = (h ^ (unsigned char)*c) * 1099511628211ULL;
    free(yaml);
    return h;
}

/* The checkpoint: a header line with the signature, then one line per finished run in run
 * order (hexadecimal floats: exact on reading back). */
static const char checkpoint_header[] = "felds-montecarlo-checkpoint 2 %llx\n";

static int checkpoint_line(const char *line, double *rec)
{
    int outcome, used = 0;
    if (sscanf(line, "%d %la %la %la %la %la%n", &outcome, &rec[R_CONTACT], &rec[R_IMPACT],
               &rec[R_LAUNCH], &rec[R_LATERAL], &rec[R_END], &used) != 6 ||
        outcome < 0 || outcome > FELDS_TIMEOUT || line[used] != '\n')
        return 0;
    rec[R_OUTCOME] = outcome;
    return 1;
}

/* Opens the checkpoint for appending, after tallying the runs it holds; returns how many
 * (0 for a new one), or -1 (reported) if it belongs to other runs or cannot be written. A last
 * line cut by a kill is dropped. */
static int checkpoint_open(const char *path, uint64_t signature, struct tally *t, FILE **fp)
{
    const struct batch *b = t->b;
    FILE *f = fopen(path, "r");
    int done = 0;
    long good = 0;
    if (f) {
        char line[512];
        unsigned long long sig;
        if (!fgets(line, sizeof line, f) || sscanf(line, checkpoint_header, &sig) != 1 ||
            sig != signature) {
            fclose(f);
            cli_usage(b->cmd, "%s is the checkpoint of other runs (or damaged); remove it to "
                              "start afresh", path);
            return -1;
        }
        good = ftell(f);
        double rec[RECORD];
        while (done < b->runs && fgets(line, sizeof line, f) && checkpoint_line(line, rec)) {
            tally_add(t, done++, rec);
            good = ftell(f);
        }
        int trailing = fgets(line, sizeof line, f) != NULL;
        fclose(f);
        if (trailing) { /* only the very last line can be cut short */
            cli_usage(b->cmd, "%s: damaged after run %d; remove it to start afresh", path, done);
            return -1;
        }
        if (truncate(path, good) != 0) {
            cli_usage(NULL, "%s: cannot be written", path);
            return -1;
        }
    } else {
        struct felds_outfile of;
        struct felds_error err;
        felds_error_clear(&err);
        if (felds_outfile_open(&of, path, &err) == FELDS_OK)
            fprintf(of.fp, checkpoint_header, (unsigned long long)signature);
        if (err.status || felds_outfile_commit(&of, &err) != FELDS_OK) {
            cli_report(&err);
            return -1;
        }
    }
    if (!(*fp = fopen(path, "a"))) {
        cli_usage(NULL, "%s: cannot be written", path);
        return -1;
    }
    return done;
}

static int checkpoint_append(FILE *fp, const double *rec, int n)
{
    for (int i = 0; i < n; i++, rec += RECORD)
        fprintf(fp, "%d %a %a %a %a %a\n", (int)rec[R_OUTCOME], rec[R_CONTACT], rec[R_IMPACT],
                rec[R_LAUNCH], rec[R_LATERAL], rec[R_END]);
    return fflush(fp) == 0 && !ferror(fp);
}

struct processes {
    int rank, size, started;
};

static void processes_begin(struct processes *p)
{
    p->rank = 0, p->size = 1, p->started = 0;
#ifdef FELDS_HAVE_MPI
    const char *n = getenv("OMPI_COMM_WORLD_SIZE");
    if (!n)
        n = getenv("PMI_SIZE");
    if (n && atoi(n) > 1) {
        MPI_Init(NULL, NULL);
        MPI_Comm_rank(MPI_COMM_WORLD, &p->rank);
        MPI_Comm_size(MPI_COMM_WORLD, &p->size);
        p->started = 1;
    }
#endif
}

static int processes_end(struct processes *p, int code)
{
#ifdef FELDS_HAVE_MPI
    if (p->started)
        MPI_Finalize();
#endif
    (void)p;
    return code;
}

/* Process 0's value of *n, everywhere. */
static void share(struct processes *p, int *n)
{
#ifdef FELDS_HAVE_MPI
    if (p->started)
        MPI_Bcast(n, 1, MPI_INT, 0, MPI_COMM_WORLD);
#endif
    (void)p, (void)n;
}

/* After a batch: its n records summed onto process 0 (each run was flown by one process, the
 * others hold zeros), and everywhere the first failed run and whether any process must stop. */
static void collect(struct processes *p, double *rec, int n, int *failed, int *stop)
{
#ifdef FELDS_HAVE_MPI
    if (p->started) {
        static double all[MAX_BATCH * RECORD];
        int flags[2] = {-*failed, *stop}, any[2];
        MPI_Reduce(rec, all, n * RECORD, MPI_DOUBLE, MPI_SUM, 0, MPI_COMM_WORLD);
        MPI_Allreduce(flags, any, 2, MPI_INT, MPI_MAX, MPI_COMM_WORLD);
        memcpy(rec, all, sizeof(double) * (size_t)(n * RECORD));
        *failed = -any[0], *stop = any[1];
    }
#endif
    (void)p, (void)rec, (void)n, (void)failed, (void)stop;
}

static int run_montecarlo(int argc, char **argv)
{
    struct processes procs;
    processes_begin(&procs);
    int code = montecarlo(argc, argv, &procs);
    return processes_end(&procs, code);
}

/* Flies the runs [from, to) that are this process's, in its threads; their records into rec
 * (zeros for the others'); the first failure's index into *failed (INT_MAX if none) and its
 * error into err. */
static void fly_batch(const struct batch *b, const struct felds_config *cfg,
                      const struct felds_flight *loaded, const struct processes *procs, int from,
                      int to, double *rec, int *failed, struct felds_error *err)
{
    memset(rec, 0, sizeof(double) * (size_t)((to - from) * RECORD));
    *failed = INT_MAX;
#ifdef _OPENMP
#pragma omp parallel for schedule(dynamic)
#endif
    for (int i = from; i < to; i++) {
        if (i % procs->size != procs->rank)
            continue; /* another process's run */
        struct felds_error e = {0};
        struct felds_flight_result r;
        double v[MAX_AXES];
        draw(b, i, v);
        if (fly_with(cfg, loaded, b->axes, v, b->naxes, b->rtol, &r, NULL, &e) == FELDS_OK) {
            to_record(&r, rec + (size_t)(i - from) * RECORD);
            continue;
        }
#ifdef _OPENMP
#pragma omp critical
#endif
        if (i < *failed) {
            *failed = i;
            *err = e;
        }
    }
}

static void report(const struct batch *b, const int *count)
{
    double n = b->runs, p = count[FELDS_DOCKED] / n, z = 1.959963984540054, z2 = z * z;
    double centre = (p + z2 / (2 * n)) / (1 + z2 / n);
    double half = z * sqrt(p * (1 - p) / n + z2 / (4 * n * n)) / (1 + z2 / n);
    double ci[2] = {fmax(0.0, centre - half), fmin(1.0, centre + half)};
    if (b->co.json) {
        struct json j;
        json_init(&j, stdout);
        json_object_begin(&j, NULL);
        json_int(&j, "runs", b->runs);
        json_int(&j, "docked", count[FELDS_DOCKED]);
        json_number(&j, "p_docked", p);
        json_numbers(&j, "ci95", ci, 2);
        outcomes_json(&j, count);
        json_object_end(&j);
    } else {
        printf("%d runs: %d docked, p = %.4f (95 %% interval %.4f..%.4f)\n", b->runs,
               count[FELDS_DOCKED], p, ci[0], ci[1]);
    }
}

static int montecarlo(int argc, char **argv, struct processes *procs)
{
    static struct batch b;
    memset(&b, 0, sizeof b);
    b.cmd = &cli_montecarlo_command;
    int code = parse(argc, argv, &b, 1);
    if (code >= 0)
        return code;
    static struct felds_config cfg;
    if ((code = cli_load_experiment(b.file, &b.co, &cfg)) != 0)
        return code;
    const int lead = procs->rank == 0; /* process 0 tallies, writes and reports */
    static struct tally t;
    memset(&t, 0, sizeof t);
    t.b = &b;
    struct felds_error err;
    felds_error_clear(&err);
    if (lead && b.co.out_dir && open_output(&t.out, b.co.out_dir, b.axes, b.naxes, &err) != FELDS_OK)
        cli_report(&err);
    FILE *journal = NULL;
    int done = err.status ? -1 : 0;
    if (lead && done == 0 && b.checkpoint)
        done = checkpoint_open(b.checkpoint, run_signature(&b, &cfg), &t, &journal);
    share(procs, &done);
    if (done < 0) {
        if (t.out.open)
            felds_outfile_abort(&t.out.of);
        return 2;
    }
#ifdef _OPENMP
    if (b.threads > 0)
        omp_set_num_threads(b.threads);
#endif
    static struct felds_flight loaded;
    static double rec[MAX_BATCH * RECORD];
    double v[MAX_AXES];
    draw(&b, done, v);
    int failed = INT_MAX, stop = 0, written = 1, size = MIN_BATCH;
    if (done < b.runs && load_files(&cfg, b.axes, v, b.naxes, &loaded, &err) != FELDS_OK)
        failed = done;
    int lead_failed = failed != INT_MAX; /* then process 0 alone reports it */
    share(procs, &lead_failed);
    if (!lead && lead_failed)
        felds_error_clear(&err);
    collect(procs, rec, 0, &failed, &stop);
    interrupted = 0;
    struct sigaction sa = {0}, old;
    sa.sa_handler = on_sigint;
    sigaction(SIGINT, &sa, &old);
    struct progress pg;
    progress_start(&pg, "montecarlo", b.co.quiet || b.co.json || !lead);
    while (done < b.runs && failed == INT_MAX && !stop) {
        int end = done + size < b.runs ? done + size : b.runs;
        double start = seconds_now();
        fly_batch(&b, &cfg, &loaded, procs, done, end, rec, &failed, &err);
        stop = interrupted || !written;
        collect(procs, rec, end - done, &failed, &stop);
        if (failed != INT_MAX)
            break;
        for (int i = done; lead && i < end; i++)
            tally_add(&t, i, rec + (size_t)(i - done) * RECORD);
        if (journal)
            written = checkpoint_append(journal, rec, end - done);
        done = end;
        progress_update(&pg, (double)done / b.runs);
        size = next_batch(size, seconds_now() - start);
        share(procs, &size); /* process 0's timing sets everyone's batches */
    }
    progress_finish(&pg);
    sigaction(SIGINT, &old, NULL);
    felds_flight_free(&loaded);
    if (journal && (fclose(journal) != 0 || !written)) {
        fprintf(stderr, "felds: error: %s: cannot be written\n", b.checkpoint);
        failed = INT_MAX, stop = 2;
    }
    if (failed != INT_MAX || stop) {
        if (t.out.open)
            felds_outfile_abort(&t.out.of);
        if (failed != INT_MAX && !err.status)
            return 1; /* another process reports its failure */
        if (failed != INT_MAX) {
            char where[64];
            snprintf(where, sizeof where, "run %d", failed);
            if (!err.key[0])
                felds_error_locate(&err, NULL, 0, where);
            return cli_report(&err);
        }
        if (stop == 2)
            return 2;
        if (lead)
            fprintf(stderr, "felds: interrupted after %d of %d runs%s\n", done, b.runs,
                    b.checkpoint ? "; the same command resumes from the checkpoint" : "");
        return 130;
    }
    if (!lead)
        return 0;
    if (t.out.open && felds_outfile_commit(&t.out.of, &err) != FELDS_OK)
        return cli_report(&err);
    report(&b, t.count);
    return 0;
}
