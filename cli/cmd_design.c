/* felds CLI — `felds design optimise`: the design that docks most reliably within limits. */
#define _POSIX_C_SOURCE 200809L
#include "cli.h"
#include "json.h"
#include "progress.h"

#include <errno.h>
#include <math.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static int run(int argc, char **argv);

static const char help_text[] =
    "usage: felds design optimise [FILE] --vary key=LO:HI ... [--dist key=normal:M:SD|\n"
    "                             uniform:LO:HI ...] [--maximise FIG | --minimise FIG]\n"
    "                             [--constraint 'FIG<=LIMIT' ...] [--runs N]\n"
    "                             [--search-runs N] [--seed S] [--starts K]\n"
    "                             [--evaluations M] [--xtol X]\n"
    "                             [--algorithm cobyla|bobyqa|subplex] [--checkpoint FILE]\n"
    "                             [--pareto OBJECTIVE,COST [--pareto-points K]]\n"
    "                             [--threads N] [--rtol R] [--exact] [--out DIR] [--json]\n\n"
    "Varies experiment keys of FILE (default: the built-in experiment) between bounds (SI\n"
    "numbers or quantities: --vary magnet.coil.r_inner=15mm:40mm; counts are rounded) to\n"
    "maximise or minimise a figure of the design within limits on others. Figures:\n"
    "  p_docked, p_docked_lower  the capture probability over --runs flights drawn from the\n"
    "                 --dist laws (felds montecarlo's, in SI numbers; every candidate the\n"
    "                 same draws), and its Wilson 95 % lower end; without --dist the\n"
    "                 nominal flight's 0 or 1\n"
    "  reach, holding_force      the axial gap out to which the pull is >= 15 mN; the pull\n"
    "                 at a 1 mm gap\n"
    "  impact_speed, launch_speed, t_contact   the nominal flight's\n"
    "  magnet.power, magnet.current, magnet.copper_mass, magnet.iron_mass, magnet.mass,\n"
    "  probe.mass\n"
    "Default: --maximise p_docked. A limit is FIG<=LIMIT or FIG>=LIMIT, LIMIT with units\n"
    "('magnet.power<=13W', 'reach>=4cm').\n"
    "NLopt's local search (cobyla, the default; bobyqa and subplex take the limits through\n"
    "an augmented Lagrangian) runs from --starts K points (default 4: the experiment's own\n"
    "values, then Halton points of the box), each for at most --evaluations M candidates\n"
    "(default 60) or until its steps are below --xtol of each range (1e-3), on\n"
    "--search-runs flights (default a quarter of --runs, 1000); the best is then searched\n"
    "again on all --runs, and its p_docked measured once more on fresh draws (--seed S+1)\n"
    "for an interval that its choice did not bias. Ctrl-C stops after the candidate in\n"
    "flight (exit 130) with the best so far written; --checkpoint FILE records every\n"
    "candidate, and the same command resumes from it. Under mpirun -np P each candidate's\n"
    "flights are shared among the processes.\n"
    "Writes into DIR (default felds-out): design_best.yaml (the experiment with the best\n"
    "keys, for felds fly, campaign, montecarlo), design_history.csv (every candidate: search,\n"
    "runs, keys, figures, feasible, refused) and design_history.png (the objective by\n"
    "candidate). JSON: {objective:{figure, maximise, value, fresh, ci95}, keys:{KEY:value},\n"
    "figures:{...}, constraints:[{constraint, value, met, active}], found, candidates,\n"
    "files}.\n"
    "--pareto OBJECTIVE,COST traces the trade-off: the best OBJECTIVE (maximised unless\n"
    "--minimise names it) with COST, a figure kept low, at most each of K levels (default\n"
    "6) from its least within the limits to its value at the best: design_pareto.csv,\n"
    "design_pareto.png, design_best.yaml; JSON {objective, cost, front:[{feasible, cost,\n"
    "objective, keys}], files}. docs/design-optimiser.md.\n";

enum { FRONT_MAX = 64 }; /* --pareto-points */

static const struct cli_subcommand subs[] = {{"optimise", run}};

static int dispatch(int argc, char **argv)
{
    return cli_dispatch(&cli_design_command, subs, 1, argc, argv);
}

const struct cli_command cli_design_command = {
    "design", dispatch, "the design that captures most reliably within limits", help_text};

enum {
    OPT_VARY = OPT_FIRST_COMMAND_OPTION,
    OPT_DIST,
    OPT_MAXIMISE,
    OPT_MINIMISE,
    OPT_CONSTRAINT,
    OPT_RUNS,
    OPT_SEARCH_RUNS,
    OPT_SEED,
    OPT_STARTS,
    OPT_EVALUATIONS,
    OPT_XTOL,
    OPT_ALGORITHM,
    OPT_CHECKPOINT,
    OPT_THREADS,
    OPT_RTOL,
    OPT_PARETO,
    OPT_PARETO_POINTS
};

struct args {
    struct cli_common co;
    const char *file, *checkpoint;
    struct felds_design_problem p;
    int objective_given;
    const char *pareto;              /* --pareto OBJECTIVE,COST */
    enum felds_design_figure cost;   /* its cost */
    int pareto_points;
};

static int parse_item(struct args *a, int c, const char *text)
{
    struct felds_design_problem *p = &a->p;
    struct felds_error err;
    felds_error_clear(&err);
    const char *opt = c == OPT_VARY ? "vary" : c == OPT_DIST ? "dist" : "constraint";
    int st = FELDS_OK;
    if (c == OPT_VARY) {
        if (p->nvars == FELDS_DESIGN_MAX_VARIABLES)
            return cli_usage(&cli_design_command, "at most %d --vary", p->nvars);
        st = felds_design_variable_parse(text, &p->vars[p->nvars++], &err);
    } else if (c == OPT_DIST) {
        if (p->dispersion.naxes == FELDS_STUDY_MAX_AXES)
            return cli_usage(&cli_design_command, "at most %d --dist", FELDS_STUDY_MAX_AXES);
        st = felds_study_axis_parse(text, 1, &p->dispersion.axes[p->dispersion.naxes++], &err);
    } else {
        if (p->nconstraints == FELDS_DESIGN_MAX_CONSTRAINTS)
            return cli_usage(&cli_design_command, "at most %d --constraint", p->nconstraints);
        st = felds_design_constraint_parse(text, &p->constraints[p->nconstraints++], &err);
    }
    if (st == FELDS_OK)
        return 0;
    return cli_usage(&cli_design_command, "--%s: %s%s%s", opt, err.key, err.key[0] ? ": " : "",
                     err.message);
}

static int parse_objective(struct args *a, int maximise, const char *text)
{
    struct felds_error err;
    felds_error_clear(&err);
    if (a->objective_given)
        return cli_usage(&cli_design_command, "give one --maximise or --minimise");
    a->objective_given = 1;
    a->p.maximise = maximise;
    if (felds_design_figure_parse(text, &a->p.objective, &err) != FELDS_OK)
        return cli_usage(&cli_design_command, "--%s: %s", maximise ? "maximise" : "minimise",
                         err.message);
    return 0;
}

static int parse_number(int c, const char *text, struct felds_design_problem *p)
{
    int n;
    switch (c) {
    case OPT_RUNS:
    case OPT_SEARCH_RUNS:
        if (cli_count(c == OPT_RUNS ? "runs" : "search-runs", text, &n))
            return 2;
        *(c == OPT_RUNS ? &p->dispersion.runs : &p->search_runs) = n;
        return 0;
    case OPT_STARTS:
        return cli_count("starts", text, &p->starts);
    case OPT_EVALUATIONS:
        if (cli_count("evaluations", text, &p->max_evaluations))
            return 2;
        return p->max_evaluations < 2
                   ? cli_usage(&cli_design_command, "--evaluations: at least 2")
                   : 0;
    case OPT_THREADS:
        return cli_count("threads", text, &p->dispersion.threads);
    case OPT_RTOL:
        return cli_tolerance(text, &p->dispersion.rtol);
    case OPT_XTOL:
        if (cli_quantity("xtol", text, "", &p->xtol))
            return 2;
        return p->xtol > 0 && p->xtol < 1
                   ? 0
                   : cli_usage(&cli_design_command, "--xtol: between 0 and 1, not %s", text);
    default: { /* OPT_SEED */
        char *end;
        errno = 0;
        p->dispersion.seed = strtoull(text, &end, 10);
        if (*end || end == text || errno == ERANGE || text[strspn(text, " ")] == '-')
            return cli_usage(&cli_design_command, "--seed takes a whole number, not '%s'",
                             text);
        return 0;
    }
    }
}

static int parse_algorithm(const char *text, enum felds_design_algorithm *alg)
{
    for (int i = FELDS_DESIGN_COBYLA; i <= FELDS_DESIGN_SUBPLEX; i++)
        if (strcmp(text, felds_design_algorithm_name(i)) == 0) {
            *alg = i;
            return 0;
        }
    return cli_usage(&cli_design_command, "--algorithm: cobyla, bobyqa or subplex, not '%s'",
                     text);
}

/* --pareto OBJECTIVE,COST: the objective (maximised unless --minimise names it) against a
 * cost kept low. */
static int parse_pareto(struct args *a)
{
    char objective[64];
    const char *comma = strchr(a->pareto, ',');
    if (!comma || (size_t)(comma - a->pareto) >= sizeof objective)
        return cli_usage(&cli_design_command, "--pareto: expected OBJECTIVE,COST, got '%s'",
                         a->pareto);
    snprintf(objective, sizeof objective, "%.*s", (int)(comma - a->pareto), a->pareto);
    struct felds_error err;
    felds_error_clear(&err);
    enum felds_design_figure f;
    if (felds_design_figure_parse(objective, &f, &err) != FELDS_OK ||
        felds_design_figure_parse(comma + 1, &a->cost, &err) != FELDS_OK)
        return cli_usage(&cli_design_command, "--pareto: %s", err.message);
    if (a->objective_given && f != a->p.objective)
        return cli_usage(&cli_design_command, "--pareto's objective is not --%s's",
                         a->p.maximise ? "maximise" : "minimise");
    if (f == a->cost)
        return cli_usage(&cli_design_command, "--pareto: the cost must differ from the "
                         "objective");
    if (a->checkpoint)
        return cli_usage(&cli_design_command, "--pareto keeps no --checkpoint");
    if (a->p.nconstraints == FELDS_DESIGN_MAX_CONSTRAINTS)
        return cli_usage(&cli_design_command, "--pareto needs room for one more limit "
                         "(at most %d --constraint)", FELDS_DESIGN_MAX_CONSTRAINTS - 1);
    a->p.objective = f;
    if (!a->objective_given)
        a->p.maximise = 1;
    return 0;
}

static int parse(int argc, char **argv, struct args *a)
{
    static const struct option options[] = {
        {"vary", required_argument, NULL, OPT_VARY},
        {"dist", required_argument, NULL, OPT_DIST},
        {"maximise", required_argument, NULL, OPT_MAXIMISE},
        {"minimise", required_argument, NULL, OPT_MINIMISE},
        {"constraint", required_argument, NULL, OPT_CONSTRAINT},
        {"runs", required_argument, NULL, OPT_RUNS},
        {"search-runs", required_argument, NULL, OPT_SEARCH_RUNS},
        {"seed", required_argument, NULL, OPT_SEED},
        {"starts", required_argument, NULL, OPT_STARTS},
        {"evaluations", required_argument, NULL, OPT_EVALUATIONS},
        {"xtol", required_argument, NULL, OPT_XTOL},
        {"algorithm", required_argument, NULL, OPT_ALGORITHM},
        {"checkpoint", required_argument, NULL, OPT_CHECKPOINT},
        {"threads", required_argument, NULL, OPT_THREADS},
        {"rtol", required_argument, NULL, OPT_RTOL},
        {"pareto", required_argument, NULL, OPT_PARETO},
        {"pareto-points", required_argument, NULL, OPT_PARETO_POINTS},
        CLI_EXACT_OPTION,
        CLI_COMMON_OPTIONS,
        {0, 0, 0, 0}};
    int c, code;
    felds_design_problem_default(&a->p);
    a->co.out_dir = "felds-out";
    a->pareto_points = 6;
    cli_options_begin();
    while ((code = cli_next_option(argc, argv, options, &cli_design_command, &a->co, &c)) ==
           CLI_OPTION) {
        int bad = 0;
        if (c == OPT_VARY || c == OPT_DIST || c == OPT_CONSTRAINT)
            bad = parse_item(a, c, optarg);
        else if (c == OPT_MAXIMISE || c == OPT_MINIMISE)
            bad = parse_objective(a, c == OPT_MAXIMISE, optarg);
        else if (c == OPT_ALGORITHM)
            bad = parse_algorithm(optarg, &a->p.algorithm);
        else if (c == OPT_CHECKPOINT)
            a->checkpoint = optarg;
        else if (c == OPT_PARETO)
            a->pareto = optarg;
        else if (c == OPT_PARETO_POINTS)
            bad = cli_count("pareto-points", optarg, &a->pareto_points) ||
                  (a->pareto_points < 2 || a->pareto_points > FRONT_MAX
                       ? cli_usage(&cli_design_command, "--pareto-points: 2 to %d", FRONT_MAX)
                       : 0);
        else
            bad = parse_number(c, optarg, &a->p);
        if (bad)
            return bad;
    }
    if (code != CLI_DONE)
        return code;
    if (cli_experiment_argument(&cli_design_command, argc, argv, &a->file))
        return 2;
    if (a->p.nvars == 0)
        return cli_usage(&cli_design_command, "give at least one --vary key=LO:HI");
    if (a->pareto && parse_pareto(a))
        return 2;
    if (a->p.search_runs > a->p.dispersion.runs)
        return cli_usage(&cli_design_command, "--search-runs: at most --runs (%ld)",
                         a->p.dispersion.runs);
    return -1;
}

/* ---- what it writes ---------------------------------------------------------------------- */

static void csv_number(FILE *fp, double v)
{
    if (!isnan(v))
        fprintf(fp, "%.12g", v);
}

static int write_history(const char *path, const struct felds_design_problem *p,
                         const struct felds_design_result *r, struct felds_error *err)
{
    struct felds_outfile of;
    int st = felds_outfile_open(&of, path, err);
    if (st != FELDS_OK)
        return st;
    fputs("candidate,search,runs", of.fp);
    for (int i = 0; i < p->nvars; i++)
        fprintf(of.fp, ",%s", p->vars[i].key);
    for (int f = 0; f < FELDS_FIGURE_COUNT; f++)
        fprintf(of.fp, ",%s", felds_design_figure_name(f));
    fputs(",feasible,refused\n", of.fp);
    for (int k = 0; k < r->nhistory; k++) {
        const struct felds_design_candidate *c = &r->history[k];
        fprintf(of.fp, "%d,%d,%ld", k + 1, c->search, c->runs);
        for (int i = 0; i < p->nvars; i++)
            fputc(',', of.fp), csv_number(of.fp, c->x[i]);
        for (int f = 0; f < FELDS_FIGURE_COUNT; f++)
            fputc(',', of.fp), csv_number(of.fp, c->figure[f]);
        fprintf(of.fp, ",%d,\"", c->feasible);
        for (const char *s = c->refused; *s; s++) /* CSV quotes doubled */
            fputs(*s == '"' ? "\"\"" : (char[2]){*s, 0}, of.fp);
        fputs("\"\n", of.fp);
    }
    return felds_outfile_commit(&of, err);
}

/* The objective of every feasible candidate in the order scored, and the best so far. */
static int draw_history(const char *path, const struct felds_design_problem *p,
                        const struct felds_design_result *r, struct felds_error *err)
{
    int n = r->nhistory;
    double *buf = malloc(sizeof *buf * 4 * (size_t)(n + 1));
    if (!buf)
        return felds_error_set(err, FELDS_ERR_NOMEM, "out of memory");
    double *fx = buf, *fy = buf + n, *bx = buf + 2 * n, *by = buf + 3 * n;
    int nf = 0;
    for (int k = 0; k < n; k++) {
        const struct felds_design_candidate *c = &r->history[k];
        double v = c->figure[p->objective];
        if (!c->feasible)
            continue;
        fx[nf] = k + 1, fy[nf] = v;
        bx[nf] = k + 1;
        by[nf] = nf && (p->maximise ? by[nf - 1] > v : by[nf - 1] < v) ? by[nf - 1] : v;
        nf++;
    }
    struct felds_plot_series s[2] = {{fx, fy, nf, "feasible candidates", 0},
                                     {bx, by, nf, "best so far", 1}};
    char title[160], ylabel[96];
    snprintf(title, sizeof title, "Design search: %s %s", p->maximise ? "maximise" : "minimise",
             felds_design_figure_name(p->objective));
    const char *unit = felds_design_figure_unit(p->objective);
    snprintf(ylabel, sizeof ylabel, "%s%s%s%s", felds_design_figure_name(p->objective),
             unit[0] ? " (" : "", unit, unit[0] ? ")" : "");
    struct felds_plot plot = {
        .title = title, .xlabel = "candidate", .ylabel = ylabel, .series = s, .nseries = 2};
    int st = felds_plot_write(&plot, path, err);
    free(buf);
    return st;
}

static int write_best(const char *path, const struct felds_config *base,
                      const struct felds_design_problem *p,
                      const struct felds_design_candidate *best, struct felds_error *err)
{
    struct felds_config *cfg = malloc(sizeof *cfg);
    char *yaml = NULL;
    int st = cfg ? felds_design_configure(base, p, best->x, cfg, err)
                 : felds_error_set(err, FELDS_ERR_NOMEM, "out of memory");
    if (st == FELDS_OK)
        st = felds_config_to_yaml(cfg, &yaml, err);
    free(cfg);
    struct felds_outfile of;
    if (st == FELDS_OK && (st = felds_outfile_open(&of, path, err)) == FELDS_OK) {
        fprintf(of.fp, "# felds design optimise: the best design found (%s %s = %.6g)\n",
                p->maximise ? "maximise" : "minimise", felds_design_figure_name(p->objective),
                best->figure[p->objective]);
        fputs(yaml, of.fp);
        st = felds_outfile_commit(&of, err);
    }
    felds_config_yaml_free(yaml);
    return st;
}

/* ---- what it prints ---------------------------------------------------------------------- */

static void constraint_text(const struct felds_design_constraint *c, char *out, size_t n)
{
    snprintf(out, n, "%s%s%.6g%s%s", felds_design_figure_name(c->figure), c->upper ? "<=" : ">=",
             c->limit, felds_design_figure_unit(c->figure)[0] ? " " : "",
             felds_design_figure_unit(c->figure));
}

static void print_json(const struct args *a, const struct felds_design_result *r,
                       char files[][FELDS_PATH_MAX], int nfiles)
{
    const struct felds_design_problem *p = &a->p;
    struct json j;
    json_init(&j, stdout);
    json_object_begin(&j, NULL);
    json_bool(&j, "found", r->found);
    json_object_begin(&j, "objective");
    json_string(&j, "figure", felds_design_figure_name(p->objective));
    json_bool(&j, "maximise", p->maximise);
    json_number(&j, "value", r->found ? r->best.figure[p->objective] : NAN);
    json_number(&j, "fresh", r->p_fresh);
    json_numbers(&j, "ci95", r->ci95, 2);
    json_object_end(&j);
    json_object_begin(&j, "keys");
    for (int i = 0; i < p->nvars; i++)
        json_number(&j, p->vars[i].key, r->found ? r->best.x[i] : NAN);
    json_object_end(&j);
    json_object_begin(&j, "figures");
    for (int f = 0; f < FELDS_FIGURE_COUNT; f++)
        json_number(&j, felds_design_figure_name(f), r->found ? r->best.figure[f] : NAN);
    json_object_end(&j);
    json_array_begin(&j, "constraints");
    for (int k = 0; k < p->nconstraints; k++) {
        char text[128];
        constraint_text(&p->constraints[k], text, sizeof text);
        json_object_begin(&j, NULL);
        json_string(&j, "constraint", text);
        json_number(&j, "value", r->found ? r->best.figure[p->constraints[k].figure] : NAN);
        json_bool(&j, "met", r->found);
        json_bool(&j, "active", r->active[k]);
        json_object_end(&j);
    }
    json_array_end(&j);
    json_int(&j, "candidates", r->nhistory);
    json_array_begin(&j, "files");
    for (int i = 0; i < nfiles; i++)
        json_string(&j, NULL, files[i]);
    json_array_end(&j);
    json_object_end(&j);
}

static void print_text(const struct args *a, const struct felds_design_result *r,
                       char files[][FELDS_PATH_MAX], int nfiles)
{
    const struct felds_design_problem *p = &a->p;
    const char *name = felds_design_figure_name(p->objective);
    if (!r->found) {
        printf("no candidate of %d met every limit\n", r->nhistory);
        for (int k = 0; k < r->nhistory; k++)
            if (r->history[k].refused[0]) {
                printf("  the first refused: %s\n", r->history[k].refused);
                break;
            }
    } else {
        printf("best of %d candidates: %s = %.6g", r->nhistory, name,
               r->best.figure[p->objective]);
        if (!isnan(r->p_fresh))
            printf("; p_docked on fresh draws %.4f (95 %% interval %.4f..%.4f)", r->p_fresh,
                   r->ci95[0], r->ci95[1]);
        printf("\n");
        for (int i = 0; i < p->nvars; i++)
            printf("  %-32s %.6g\n", p->vars[i].key, r->best.x[i]);
        for (int k = 0; k < p->nconstraints; k++) {
            char text[128];
            constraint_text(&p->constraints[k], text, sizeof text);
            printf("  limit %-26s %.6g%s\n", text, r->best.figure[p->constraints[k].figure],
                   r->active[k] ? " (active)" : "");
        }
    }
    for (int i = 0; i < nfiles; i++)
        printf("%s %s\n", i ? "     " : "wrote", files[i]);
}

/* ---- the run ----------------------------------------------------------------------------- */

static volatile sig_atomic_t interrupted;

static void on_sigint(int sig)
{
    (void)sig;
    interrupted = 1;
}

struct watch {
    struct progress pg;
    const struct felds_design_problem *p;
    char label[96];
};

static void on_candidate(const struct felds_design_candidate *c,
                         const struct felds_design_candidate *best, void *user)
{
    struct watch *w = user;
    (void)c;
    if (best)
        snprintf(w->label, sizeof w->label, "design, best %s %.4g",
                 felds_design_figure_name(w->p->objective), best->figure[w->p->objective]);
}

static void on_progress(double fraction, void *user)
{
    progress_update(&((struct watch *)user)->pg, fraction);
}

/* design_history.csv, design_history.png (left out by a felds without figures, or with
 * fewer than two feasible candidates to draw) and, when a design met the limits,
 * design_best.yaml; files[0..*nfiles) the paths written. */
static int write_outputs(const struct args *a, const struct felds_config *base,
                         const struct felds_design_result *r, char files[][FELDS_PATH_MAX],
                         int *nfiles, struct felds_error *err)
{
    static const char *const names[] = {"design_history.csv", "design_history.png",
                                        "design_best.yaml"};
    int st = felds_output_mkdir(a->co.out_dir, err), feasible = 0;
    for (int k = 0; k < r->nhistory; k++)
        feasible += r->history[k].feasible;
    for (int i = 0; st == FELDS_OK && i < (r->found ? 3 : 2); i++) {
        if (i == 1 && feasible < 2)
            continue;
        char *path = files[*nfiles];
        st = felds_output_join(path, FELDS_PATH_MAX, a->co.out_dir, names[i], err);
        if (st == FELDS_OK)
            st = i == 0   ? write_history(path, &a->p, r, err)
                 : i == 1 ? draw_history(path, &a->p, r, err)
                          : write_best(path, base, &a->p, &r->best, err);
        if (st == FELDS_OK)
            ++*nfiles;
        else if (st == FELDS_ERR_UNSUPPORTED && i == 1)
            st = FELDS_OK;
    }
    return st;
}

/* ---- the trade-off front (--pareto) ------------------------------------------------------ */

static int write_front(const char *path, const struct args *a,
                       const struct felds_design_candidate *front, struct felds_error *err)
{
    struct felds_outfile of;
    int st = felds_outfile_open(&of, path, err);
    if (st != FELDS_OK)
        return st;
    fprintf(of.fp, "point,%s,%s", felds_design_figure_name(a->cost),
            felds_design_figure_name(a->p.objective));
    for (int i = 0; i < a->p.nvars; i++)
        fprintf(of.fp, ",%s", a->p.vars[i].key);
    fputs(",feasible\n", of.fp);
    for (int k = 0; k < a->pareto_points; k++) {
        const struct felds_design_candidate *c = &front[k];
        fprintf(of.fp, "%d,", k + 1);
        if (c->feasible)
            fprintf(of.fp, "%.12g,%.12g", c->figure[a->cost], c->figure[a->p.objective]);
        else
            fputc(',', of.fp);
        for (int i = 0; i < a->p.nvars; i++) {
            fputc(',', of.fp);
            if (c->feasible)
                fprintf(of.fp, "%.12g", c->x[i]);
        }
        fprintf(of.fp, ",%d\n", c->feasible);
    }
    return felds_outfile_commit(&of, err);
}

static void axis_label(enum felds_design_figure f, char *out, size_t n)
{
    const char *unit = felds_design_figure_unit(f);
    snprintf(out, n, "%s%s%s%s", felds_design_figure_name(f), unit[0] ? " (" : "", unit,
             unit[0] ? ")" : "");
}

static int draw_front(const char *path, const struct args *a,
                      const struct felds_design_candidate *front, struct felds_error *err)
{
    double x[FRONT_MAX], y[FRONT_MAX];
    int n = 0;
    for (int k = 0; k < a->pareto_points; k++)
        if (front[k].feasible)
            x[n] = front[k].figure[a->cost], y[n++] = front[k].figure[a->p.objective];
    char title[160], xlabel[96], ylabel[96];
    snprintf(title, sizeof title, "Trade-off: the best %s for each %s",
             felds_design_figure_name(a->p.objective), felds_design_figure_name(a->cost));
    axis_label(a->cost, xlabel, sizeof xlabel);
    axis_label(a->p.objective, ylabel, sizeof ylabel);
    struct felds_plot_series s = {x, y, n, "front", 0};
    struct felds_plot plot = {
        .title = title, .xlabel = xlabel, .ylabel = ylabel, .series = &s, .nseries = 1};
    return felds_plot_write(&plot, path, err);
}

static void print_front(const struct args *a, const struct felds_design_candidate *front,
                        char files[][FELDS_PATH_MAX], int nfiles)
{
    if (a->co.json) {
        struct json j;
        json_init(&j, stdout);
        json_object_begin(&j, NULL);
        json_string(&j, "objective", felds_design_figure_name(a->p.objective));
        json_string(&j, "cost", felds_design_figure_name(a->cost));
        json_array_begin(&j, "front");
        for (int k = 0; k < a->pareto_points; k++) {
            const struct felds_design_candidate *c = &front[k];
            json_object_begin(&j, NULL);
            json_bool(&j, "feasible", c->feasible);
            json_number(&j, "cost", c->feasible ? c->figure[a->cost] : NAN);
            json_number(&j, "objective", c->feasible ? c->figure[a->p.objective] : NAN);
            json_object_begin(&j, "keys");
            for (int i = 0; i < a->p.nvars; i++)
                json_number(&j, a->p.vars[i].key, c->feasible ? c->x[i] : NAN);
            json_object_end(&j);
            json_object_end(&j);
        }
        json_array_end(&j);
        json_array_begin(&j, "files");
        for (int i = 0; i < nfiles; i++)
            json_string(&j, NULL, files[i]);
        json_array_end(&j);
        json_object_end(&j);
        return;
    }
    printf("%-6s %14s %14s\n", "point", felds_design_figure_name(a->cost),
           felds_design_figure_name(a->p.objective));
    for (int k = 0; k < a->pareto_points; k++) {
        if (front[k].feasible)
            printf("%-6d %14.6g %14.6g\n", k + 1, front[k].figure[a->cost],
                   front[k].figure[a->p.objective]);
        else
            printf("%-6d %14s %14s\n", k + 1, "-", "-");
    }
    for (int i = 0; i < nfiles; i++)
        printf("%s %s\n", i ? "     " : "wrote", files[i]);
}

/* design_pareto.csv and .png (without figures, or with fewer than two points: the CSV
 * alone), and the objective's best as design_best.yaml. */
static int write_front_outputs(const struct args *a, const struct felds_config *base,
                               const struct felds_design_candidate *front,
                               char files[][FELDS_PATH_MAX], int *nfiles,
                               struct felds_error *err)
{
    static const char *const names[] = {"design_pareto.csv", "design_pareto.png",
                                        "design_best.yaml"};
    const struct felds_design_candidate *top = &front[a->pareto_points - 1];
    int st = felds_output_mkdir(a->co.out_dir, err), feasible = 0;
    for (int k = 0; k < a->pareto_points; k++)
        feasible += front[k].feasible;
    for (int i = 0; st == FELDS_OK && i < (top->feasible ? 3 : 2); i++) {
        if (i == 1 && feasible < 2)
            continue;
        char *path = files[*nfiles];
        st = felds_output_join(path, FELDS_PATH_MAX, a->co.out_dir, names[i], err);
        if (st == FELDS_OK)
            st = i == 0   ? write_front(path, a, front, err)
                 : i == 1 ? draw_front(path, a, front, err)
                          : write_best(path, base, &a->p, top, err);
        if (st == FELDS_OK)
            ++*nfiles;
        else if (st == FELDS_ERR_UNSUPPORTED && i == 1)
            st = FELDS_OK;
    }
    return st;
}

static int optimise(int argc, char **argv, const struct cli_processes *procs)
{
    static struct args a;
    memset(&a, 0, sizeof a);
    int code = parse(argc, argv, &a);
    if (code >= 0)
        return code;
    static struct felds_config cfg;
    if ((code = cli_load_experiment(a.file, NULL, &a.co, &cfg)) != 0)
        return code;
    const int lead = procs->p.rank == 0;
    /* the folder taken before the search, as every command takes it: a search of hours would
     * otherwise end writing into another run's folder; every process learns process 0's word */
    int taken = lead ? cli_hold_out_dir(a.co.out_dir) : 0;
    if (procs->p.size > 1 && procs->p.share)
        procs->p.share(&taken, procs->p.user);
    if (taken != 0)
        return taken;
    static struct watch w;
    memset(&w, 0, sizeof w);
    w.p = &a.p;
    snprintf(w.label, sizeof w.label, "design");
    progress_start(&w.pg, w.label, a.co.quiet || a.co.json || !lead);
    interrupted = 0;
    struct sigaction sa = {0}, old;
    sa.sa_handler = on_sigint;
    sigaction(SIGINT, &sa, &old);
    struct felds_design_hooks hooks = {on_candidate, on_progress, &interrupted,
                                       procs->p.size > 1 ? &procs->p : NULL, &w};
    struct felds_design_result r = {0};
    static struct felds_design_candidate front[FRONT_MAX];
    struct felds_error err;
    felds_error_clear(&err);
    int st = a.pareto ? felds_design_pareto(&cfg, &a.p, a.cost, a.pareto_points, &hooks, front,
                                            &err)
                      : felds_design_optimise(&cfg, &a.p, a.checkpoint, &hooks, &r, &err);
    progress_finish(&w.pg);
    sigaction(SIGINT, &old, NULL);
    static char files[3][FELDS_PATH_MAX];
    int nfiles = 0;
    struct felds_error werr;
    felds_error_clear(&werr);
    int wst = FELDS_OK;
    if (lead && a.pareto && st == FELDS_OK)
        wst = write_front_outputs(&a, &cfg, front, files, &nfiles, &werr);
    else if (lead && (st == FELDS_OK || st == FELDS_ERR_INTERRUPTED) && r.nhistory > 0)
        wst = write_outputs(&a, &cfg, &r, files, &nfiles, &werr);
    if (st == FELDS_OK && wst == FELDS_OK && lead && a.pareto)
        print_front(&a, front, files, nfiles);
    else if (st == FELDS_OK && wst == FELDS_OK && lead)
        (a.co.json ? print_json : print_text)(&a, &r, files, nfiles);
    felds_design_result_free(&r);
    if (wst != FELDS_OK)
        return cli_report(&werr);
    if (st == FELDS_ERR_INTERRUPTED) {
        if (lead)
            fprintf(stderr, "felds: interrupted; the best so far is in %s%s\n", a.co.out_dir,
                    a.checkpoint ? "; the same command resumes from the checkpoint" : "");
        return 130;
    }
    if (st != FELDS_OK)
        return lead && err.message[0] ? cli_report(&err) : 1;
    return 0;
}

static int run(int argc, char **argv)
{
    struct cli_processes procs;
    int st = cli_processes_begin(&procs);
    return st ? st : cli_processes_end(&procs, optimise(argc, argv, &procs));
}
