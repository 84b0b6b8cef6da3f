/* felds — the design optimiser: NLopt's local searches over experiment keys, each candidate
 * scored by its masses, its nominal flight and a Monte Carlo on common random numbers. */
#define _POSIX_C_SOURCE 200809L /* fdopen, ftruncate */
#include "felds/design.h"
#include "felds/coil.h"
#include "felds/constants.h"
#include "felds/magnet.h"
#include "felds/reach.h"
#include "felds/units.h"

#include "internal.h"

#include <fcntl.h>
#include <math.h>
#include <nlopt.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

/* ---- figures, keys and limits ---------------------------------------------------------- */

static const struct {
    const char *name, *unit;
} figures[FELDS_FIGURE_COUNT] = {
    {"p_docked", ""},          {"p_docked_lower", ""},     {"reach", "m"},
    {"holding_force", "N"},    {"impact_speed", "m/s"},    {"launch_speed", "m/s"},
    {"t_contact", "s"},        {"magnet.power", "W"},      {"magnet.current", "A"},
    {"magnet.copper_mass", "kg"}, {"magnet.iron_mass", "kg"}, {"magnet.mass", "kg"},
    {"probe.mass", "kg"},
};

const char *felds_design_figure_name(enum felds_design_figure f)
{
    return (unsigned)f < FELDS_FIGURE_COUNT ? figures[f].name : "?";
}

const char *felds_design_figure_unit(enum felds_design_figure f)
{
    return (unsigned)f < FELDS_FIGURE_COUNT ? figures[f].unit : "";
}

int felds_design_figure_parse(const char *name, enum felds_design_figure *f,
                              struct felds_error *err)
{
    char list[512] = "";
    for (int i = 0; i < FELDS_FIGURE_COUNT; i++) {
        if (strcmp(name, figures[i].name) == 0) {
            *f = (enum felds_design_figure)i;
            return FELDS_OK;
        }
        strcat(list, i ? ", " : "");
        strcat(list, figures[i].name);
    }
    return felds_error_set(err, FELDS_ERR_INVALID, "'%s' is no figure of a design (%s)", name,
                           list);
}

const char *felds_design_algorithm_name(enum felds_design_algorithm a)
{
    return a == FELDS_DESIGN_BOBYQA ? "bobyqa" : a == FELDS_DESIGN_SUBPLEX ? "subplex" : "cobyla";
}

int felds_design_variable_parse(const char *text, struct felds_design_variable *v,
                                struct felds_error *err)
{
    memset(v, 0, sizeof *v);
    const char *eq = strchr(text, '='), *colon = eq ? strchr(eq, ':') : NULL;
    if (!eq || !colon || eq == text || (size_t)(eq - text) >= sizeof v->key)
        return felds_error_set(err, FELDS_ERR_INVALID, "expected key=LO:HI, got '%s'", text);
    memcpy(v->key, text, (size_t)(eq - text));
    const char *unit;
    int st = felds_config_key_unit(v->key, &unit, &v->whole, err);
    char lo[64], hi[64];
    if (st == FELDS_OK && ((size_t)(colon - eq) > sizeof lo || strlen(colon) > sizeof hi))
        st = felds_error_set(err, FELDS_ERR_INVALID, "'%s': bounds too long", text);
    if (st != FELDS_OK)
        return st;
    snprintf(lo, sizeof lo, "%.*s", (int)(colon - eq - 1), eq + 1);
    snprintf(hi, sizeof hi, "%s", colon + 1);
    if ((st = felds_quantity_parse(lo, unit, &v->lo, err)) != FELDS_OK ||
        (st = felds_quantity_parse(hi, unit, &v->hi, err)) != FELDS_OK)
        return st;
    if (!(v->hi > v->lo))
        return felds_error_set(err, FELDS_ERR_INVALID, "'%s': HI must be above LO", text);
    return FELDS_OK;
}

int felds_design_constraint_parse(const char *text, struct felds_design_constraint *c,
                                  struct felds_error *err)
{
    memset(c, 0, sizeof *c);
    const char *op = strstr(text, "<=");
    c->upper = op != NULL;
    if (!op)
        op = strstr(text, ">=");
    char name[64];
    if (!op || op == text || (size_t)(op - text) >= sizeof name)
        return felds_error_set(err, FELDS_ERR_INVALID,
                               "expected figure<=LIMIT or figure>=LIMIT, got '%s'", text);
    snprintf(name, sizeof name, "%.*s", (int)(op - text), text);
    int st = felds_design_figure_parse(name, &c->figure, err);
    if (st == FELDS_OK)
        st = felds_quantity_parse(op + 2, felds_design_figure_unit(c->figure), &c->limit, err);
    return st;
}

void felds_design_problem_default(struct felds_design_problem *p)
{
    memset(p, 0, sizeof *p);
    p->dispersion.runs = 1000;
    p->dispersion.seed = 1;
    p->dispersion.rtol = 1e-6;
    p->objective = FELDS_FIGURE_P_DOCKED;
    p->maximise = 1;
    p->algorithm = FELDS_DESIGN_COBYLA;
    p->starts = 4;
    p->max_evaluations = 60;
    p->xtol = 1e-3;
}

/* ---- one candidate ---------------------------------------------------------------------- */

static double key_value(const struct felds_design_variable *v, double x)
{
    return v->whole ? round(x) : x;
}

/* base with the keys set, not finished (a Monte Carlo's base) */
static int set_keys(const struct felds_config *base, const struct felds_design_problem *p,
                    const double *x, struct felds_config *out, struct felds_error *err)
{
    *out = *base;
    for (int i = 0; i < p->nvars; i++) {
        int st = felds_config_set_number(out, p->vars[i].key, key_value(&p->vars[i], x[i]), err);
        if (st != FELDS_OK)
            return st;
    }
    return FELDS_OK;
}

int felds_design_configure(const struct felds_config *base, const struct felds_design_problem *p,
                           const double *x, struct felds_config *out, struct felds_error *err)
{
    int st = set_keys(base, p, x, out, err);
    return st == FELDS_OK ? felds_config_finish(out, err) : st;
}

/* The magnet's power, current and masses, and the probe's mass. */
static void static_figures(const struct felds_config *cfg, double *fig)
{
    fig[FELDS_FIGURE_PROBE_MASS] = cfg->probe.mass;
    double copper, iron, current;
    if (felds_magnet_masses(cfg, &copper, &iron, NULL) == FELDS_OK) {
        fig[FELDS_FIGURE_COPPER_MASS] = copper, fig[FELDS_FIGURE_IRON_MASS] = iron;
        fig[FELDS_FIGURE_MAGNET_MASS] = copper + iron;
    }
    struct felds_coil_spec spec;
    struct felds_coil_design d;
    felds_coil_spec_from_config(cfg, &spec);
    if (felds_magnet_current(cfg, &current, NULL) == FELDS_OK) {
        fig[FELDS_FIGURE_CURRENT] = current;
        if (felds_coil_design(&spec, &d, NULL) == FELDS_OK)
            fig[FELDS_FIGURE_POWER] = current * current * d.resistance;
    }
}

/* The nominal flight's figures and the magnet's reach; *docked its outcome. */
static int flight_figures(const struct felds_config *cfg, double rtol,
                          struct felds_flight_shared *shared, double *fig, int *docked,
                          struct felds_error *err)
{
    struct felds_flight f;
    int st = felds_flight_from_config(cfg, shared, &f, err);
    if (st != FELDS_OK)
        return st;
    struct felds_flight_result r;
    st = felds_fly(&f, rtol, NULL, NULL, &r, err);
    const double p1[3] = {0, 0, f.radius + 1e-3}, still[3] = {0, 0, 0};
    struct felds_flight_forces at_1mm;
    if (st == FELDS_OK && (st = felds_flight_force(&f, 0, p1, still, &at_1mm, err)) == FELDS_OK) {
        fig[FELDS_FIGURE_HOLDING_FORCE] = -at_1mm.magnetic[2];
        fig[FELDS_FIGURE_REACH] = felds_flight_capture_gap(&f, FELDS_PERTURBATION_FORCE);
        fig[FELDS_FIGURE_IMPACT_SPEED] = r.impact_speed;
        fig[FELDS_FIGURE_LAUNCH_SPEED] = r.launch_speed;
        fig[FELDS_FIGURE_T_CONTACT] = r.t_contact;
        *docked = r.outcome == FELDS_DOCKED;
    }
    felds_flight_free(&f);
    return st;
}

/* The Monte Carlo's docked count on every process. */
static int capture_count(const struct felds_config *unfinished, const struct felds_design_problem *p,
                         long runs, unsigned long long seed, struct felds_flight_shared *shared,
                         const struct felds_design_hooks *h, long *docked,
                         struct felds_error *err)
{
    struct felds_study s = p->dispersion;
    s.runs = runs, s.seed = seed;
    struct felds_study_hooks sh = {0};
    sh.stop = h ? h->stop : NULL;
    sh.shared = shared;
    struct felds_study_tally t;
    const struct felds_study_processes *procs = h ? h->processes : NULL;
    int st = felds_study_run(unfinished, &s, 1, NULL, procs, &sh, &t, err);
    int count = (int)t.count[FELDS_DOCKED];
    if (st == FELDS_OK && procs && procs->share)
        procs->share(&count, procs->user);
    *docked = count;
    return st;
}

static int meets(const struct felds_design_constraint *c, const double *fig)
{
    double v = fig[c->figure];
    return c->upper ? v <= c->limit : v >= c->limit; /* NaN meets nothing */
}

int felds_design_evaluate(const struct felds_config *base, const struct felds_design_problem *p,
                          const double *x, long runs, unsigned long long seed,
                          struct felds_flight_shared *shared,
                          const struct felds_design_hooks *hooks,
                          struct felds_design_candidate *out, struct felds_error *err)
{
    memset(out, 0, sizeof *out);
    for (int i = 0; i < FELDS_FIGURE_COUNT; i++)
        out->figure[i] = NAN;
    for (int i = 0; i < p->nvars; i++)
        out->x[i] = key_value(&p->vars[i], x[i]);
    struct felds_config *unfinished = malloc(2 * sizeof *unfinished), *cfg = unfinished + 1;
    if (!unfinished)
        return felds_error_set(err, FELDS_ERR_NOMEM, "out of memory");
    struct felds_error why = {0};
    int st = set_keys(base, p, out->x, unfinished, &why);
    if (st == FELDS_OK) {
        *cfg = *unfinished;
        st = felds_config_finish(cfg, &why);
    }
    int docked = 0;
    long k = 0, n = 1;
    if (st == FELDS_OK) {
        static_figures(cfg, out->figure);
        st = flight_figures(cfg, p->dispersion.rtol, shared, out->figure, &docked, &why);
        k = docked;
    }
    if (st == FELDS_OK && p->dispersion.naxes > 0) {
        st = capture_count(unfinished, p, runs, seed, shared, hooks, &k, &why);
        n = out->runs = runs;
    }
    free(unfinished);
    /* The experiment's refusal, or a flight the integrator could not finish, marks the
     * candidate (the search goes on elsewhere); anything else is an error. */
    if (st != FELDS_OK) {
        if (!felds_status_is_input_error(st) && st != FELDS_ERR_NUMERIC) {
            if (err)
                *err = why;
            return st;
        }
        snprintf(out->refused, sizeof out->refused, "%.60s%s%.180s", why.key,
                 why.key[0] ? ": " : "", why.message);
        return FELDS_OK;
    }
    double ci[2];
    felds_wilson_interval(k, n, 0.95, ci);
    out->figure[FELDS_FIGURE_P_DOCKED] = (double)k / n;
    out->figure[FELDS_FIGURE_P_DOCKED_LOWER] = ci[0];
    out->feasible = !isnan(out->figure[p->objective]);
    for (int i = 0; i < p->nconstraints; i++)
        out->feasible &= meets(&p->constraints[i], out->figure);
    return FELDS_OK;
}

/* ---- the journal: candidates scored, replayed on a resumed run -------------------------- */

/* The problem and the experiment as one signature, so that a journal is replayed only into
 * the optimisation that wrote it. */
static int problem_signature(const struct felds_config *base, const struct felds_design_problem *p,
                             unsigned long long *sig, struct felds_error *err)
{
    char *yaml;
    int st = felds_config_to_yaml(base, &yaml, err);
    if (st != FELDS_OK)
        return st;
    unsigned long long h = felds_fnv1a(FELDS_FNV1A_START, yaml, strlen(yaml));
    felds_config_yaml_free(yaml);
    char text[256];
    for (int i = 0; i < p->nvars; i++) {
        int n = snprintf(text, sizeof text, "%s %a %a;", p->vars[i].key, p->vars[i].lo,
                         p->vars[i].hi);
        h = felds_fnv1a(h, text, (size_t)n);
    }
    const struct felds_study *d = &p->dispersion;
    for (int i = 0; i < d->naxes; i++) {
        int n = snprintf(text, sizeof text, "%s %d %a %a;", d->axes[i].key, (int)d->axes[i].law,
                         d->axes[i].a, d->axes[i].b);
        h = felds_fnv1a(h, text, (size_t)n);
    }
    for (int i = 0; i < p->nconstraints; i++) {
        int n = snprintf(text, sizeof text, "%d %d %a;", (int)p->constraints[i].figure,
                         p->constraints[i].upper, p->constraints[i].limit);
        h = felds_fnv1a(h, text, (size_t)n);
    }
    int n = snprintf(text, sizeof text, "%ld %ld %llu %a %d %d %d %d %d %a", d->runs,
                     p->search_runs, d->seed, d->rtol, (int)p->objective, p->maximise,
                     (int)p->algorithm, p->starts, p->max_evaluations, p->xtol);
    *sig = felds_fnv1a(h, text, (size_t)n);
    return FELDS_OK;
}

/* A journal line's check: the FNV-1a of its text before the check, as the Monte Carlo's
 * checkpoint has it, so that an edited, repeated or missing line is found. */
static unsigned journal_check(const char *text, size_t n)
{
    return (unsigned)(felds_fnv1a(FELDS_FNV1A_START, text, n) & 0xffffffffu);
}

/* Candidate `index` as a line: its number, the search, the figures (hexadecimal floats: exact
 * on reading back), why it was refused, and the check. */
static void journal_write(FILE *f, int index, const struct felds_design_candidate *c, int nvars)
{
    char line[2048];
    int n = snprintf(line, sizeof line, "%d %d %d %ld", index, c->search, c->feasible, c->runs);
    for (int i = 0; i < nvars; i++)
        n += snprintf(line + n, sizeof line - (size_t)n, " %a", c->x[i]);
    for (int i = 0; i < FELDS_FIGURE_COUNT; i++)
        n += snprintf(line + n, sizeof line - (size_t)n, " %a", c->figure[i]);
    n += snprintf(line + n, sizeof line - (size_t)n, " |%s|", c->refused);
    fprintf(f, "%s%08x\n", line, journal_check(line, (size_t)n));
    fflush(f);
}

enum { JOURNAL_END, JOURNAL_LINE, JOURNAL_DAMAGED };

/* Line `index` of the journal into c: JOURNAL_LINE; JOURNAL_END at its end or on a last line
 * cut by a kill mid-write; JOURNAL_DAMAGED for a line that is not candidate `index` as felds
 * wrote it. */
static int journal_read(FILE *f, int index, struct felds_design_candidate *c, int nvars)
{
    char line[2048];
    if (!fgets(line, sizeof line, f))
        return JOURNAL_END;
    if (!strchr(line, '\n'))
        return fgetc(f) == EOF ? JOURNAL_END : JOURNAL_DAMAGED;
    memset(c, 0, sizeof *c);
    char *last = strrchr(line, '|'), *end;
    unsigned check;
    if (!last || sscanf(last + 1, "%8x", &check) != 1 ||
        journal_check(line, (size_t)(last + 1 - line)) != check)
        return JOURNAL_DAMAGED;
    if (strtol(line, &end, 10) != index)
        return JOURNAL_DAMAGED;
    c->search = (int)strtol(end, &end, 10);
    c->feasible = (int)strtol(end, &end, 10);
    c->runs = strtol(end, &end, 10);
    for (int i = 0; i < nvars; i++)
        c->x[i] = strtod(end, &end);
    for (int i = 0; i < FELDS_FIGURE_COUNT; i++)
        c->figure[i] = strtod(end, &end);
    char *bar = strstr(end, " |");
    if (!bar || bar + 1 >= last)
        return JOURNAL_DAMAGED;
    *last = '\0';
    snprintf(c->refused, sizeof c->refused, "%s", bar + 2);
    return JOURNAL_LINE;
}

/* ---- the searches ----------------------------------------------------------------------- */

struct search {
    const struct felds_config *base;
    const struct felds_design_problem *p;
    const struct felds_design_hooks *h;
    struct felds_flight_shared *shared;
    struct felds_design_result *r;
    int capacity;
    int search;               /* the current search's number */
    long runs;                /* its Monte Carlo's runs */
    int budget;               /* evaluations in all, for the progress */
    unsigned long long seed;  /* its Monte Carlo's */
    int best;                 /* the best feasible candidate so far in the history, or -1 */
    FILE *journal;
    struct felds_design_candidate *replay; /* read back from the journal */
    int nreplay;
    int status; /* the first error, which stops NLopt */
    struct felds_error *err;
    nlopt_opt opt;
};

static double objective_of(const struct felds_design_problem *p,
                           const struct felds_design_candidate *c)
{
    return c->figure[p->objective];
}

static int better(const struct felds_design_problem *p, const struct felds_design_candidate *a,
                  const struct felds_design_candidate *b)
{
    if (!b)
        return 1;
    double fa = objective_of(p, a), fb = objective_of(p, b);
    return p->maximise ? fa > fb : fa < fb;
}

static void to_keys(const struct felds_design_problem *p, const double *u, double *x)
{
    for (int i = 0; i < p->nvars; i++)
        x[i] = p->vars[i].lo + u[i] * (p->vars[i].hi - p->vars[i].lo);
}

static int same_point(const struct felds_design_problem *p, const double *a, const double *b)
{
    for (int i = 0; i < p->nvars; i++)
        if (a[i] != b[i])
            return 0;
    return 1;
}

static int record(struct search *s, const struct felds_design_candidate *c)
{
    struct felds_design_result *r = s->r;
    if (r->nhistory == s->capacity) {
        int cap = s->capacity ? 2 * s->capacity : 64;
        void *grown = realloc(r->history, sizeof *r->history * (size_t)cap);
        if (!grown)
            return felds_error_set(s->err, FELDS_ERR_NOMEM, "out of memory");
        r->history = grown, s->capacity = cap;
    }
    r->history[r->nhistory++] = *c;
    return FELDS_OK;
}

/* The candidate at u in the current search: one already scored there on the same runs (NLopt
 * asks for the objective and each constraint at the same point), one read back from the
 * journal, or a new one scored now. NULL after an error, which stops the search. */
static const struct felds_design_candidate *candidate_at(struct search *s, const double *u)
{
    const struct felds_design_problem *p = s->p;
    double x[FELDS_DESIGN_MAX_VARIABLES];
    to_keys(p, u, x);
    for (int i = 0; i < p->nvars; i++)
        x[i] = key_value(&p->vars[i], x[i]);
    struct felds_design_result *r = s->r;
    for (int i = r->nhistory - 1; i >= 0; i--)
        if (r->history[i].search == s->search && same_point(p, r->history[i].x, x))
            return &r->history[i];
    if (s->status != FELDS_OK)
        return NULL;
    struct felds_design_candidate c;
    long runs = p->dispersion.naxes ? s->runs : 0;
    if (r->nhistory < s->nreplay) {
        c = s->replay[r->nhistory];
        if (c.search != s->search || c.runs != runs || !same_point(p, c.x, x)) {
            s->status = felds_error_set(s->err, FELDS_ERR_INVALID,
                                        "the checkpoint's candidate %d is not this "
                                        "optimisation's: remove it to start afresh",
                                        r->nhistory + 1);
            return NULL;
        }
    } else {
        if (s->h && s->h->stop && *s->h->stop) {
            s->status = felds_error_set(s->err, FELDS_ERR_INTERRUPTED, "interrupted after %d "
                                        "candidates", r->nhistory);
            return NULL;
        }
        int st = felds_design_evaluate(s->base, p, x, s->runs, s->seed, s->shared,
                                       s->h, &c, s->err);
        /* the tables of the magnets tried last stay (a search over the launcher keeps its
         * one), the rest go: a long search over the magnet would keep hundreds */
        felds_flight_shared_trim(s->shared, 4);
        if (st != FELDS_OK) {
            s->status = st;
            return NULL;
        }
        c.search = s->search;
        if (s->journal)
            journal_write(s->journal, r->nhistory + 1, &c, p->nvars);
    }
    if ((s->status = record(s, &c)) != FELDS_OK)
        return NULL;
    const struct felds_design_candidate *now = &r->history[r->nhistory - 1];
    if (now->feasible && now->search >= 0 &&
        (s->best < 0 || better(p, now, &r->history[s->best])))
        s->best = r->nhistory - 1;
    if (s->h && s->h->on_candidate)
        s->h->on_candidate(now, s->best < 0 ? NULL : &r->history[s->best], s->h->user);
    if (s->h && s->h->progress)
        s->h->progress(fmin(1.0, (double)r->nhistory / s->budget), s->h->user);
    return now;
}

/* NLopt's objective: the candidate's figure; a candidate the experiment refused, or without
 * the figure, scores the worst value seen, so that the search turns back from it. */
static double objective(unsigned n, const double *u, double *grad, void *data)
{
    struct search *s = data;
    (void)n, (void)grad;
    const struct felds_design_candidate *c = candidate_at(s, u);
    if (!c) {
        nlopt_force_stop(s->opt);
        return 0;
    }
    double v = objective_of(s->p, c);
    if (!isnan(v) && !c->refused[0])
        return v;
    double worst = NAN;
    for (int i = 0; i < s->r->nhistory; i++) {
        double w = objective_of(s->p, &s->r->history[i]);
        if (!isnan(w) && (isnan(worst) || (s->p->maximise ? w < worst : w > worst)))
            worst = w;
    }
    return isnan(worst) ? 0 : worst;
}

struct limit {
    struct search *s;
    int k;
};

/* NLopt's constraint k, <= 0 when met: the excess over the limit relative to it. */
static double limit_excess(unsigned n, const double *u, double *grad, void *data)
{
    const struct limit *l = data;
    (void)n, (void)grad;
    const struct felds_design_candidate *c = candidate_at(l->s, u);
    if (!c) {
        nlopt_force_stop(l->s->opt);
        return 0;
    }
    const struct felds_design_constraint *lim = &l->s->p->constraints[l->k];
    double v = c->figure[lim->figure], scale = lim->limit != 0 ? fabs(lim->limit) : 1;
    if (isnan(v) || c->refused[0])
        return 1;
    return (lim->upper ? v - lim->limit : lim->limit - v) / scale;
}

static nlopt_algorithm local_algorithm(const struct felds_design_problem *p)
{
    if (p->algorithm == FELDS_DESIGN_SUBPLEX)
        return NLOPT_LN_SBPLX;
    if (p->algorithm == FELDS_DESIGN_BOBYQA && p->nvars > 1) /* NLopt's needs two keys */
        return NLOPT_LN_BOBYQA;
    return NLOPT_LN_COBYLA;
}

/* One local search from u (in the unit box) with initial steps of step. */
static int run_search(struct search *s, double *u, double step)
{
    const struct felds_design_problem *p = s->p;
    const unsigned n = (unsigned)p->nvars;
    nlopt_algorithm alg = local_algorithm(p);
    int lagrangian = p->nconstraints > 0 && alg != NLOPT_LN_COBYLA;
    nlopt_opt opt = nlopt_create(lagrangian ? NLOPT_AUGLAG : alg, n), local = NULL;
    if (opt && lagrangian && (local = nlopt_create(alg, n)) != NULL) {
        nlopt_set_xtol_abs1(local, p->xtol);
        nlopt_set_initial_step1(local, step);
        nlopt_set_local_optimizer(opt, local);
    }
    if (!opt || (lagrangian && !local)) {
        nlopt_destroy(opt);
        return felds_error_set(s->err, FELDS_ERR_NOMEM, "out of memory");
    }
    s->opt = opt;
    struct limit limits[FELDS_DESIGN_MAX_CONSTRAINTS];
    nlopt_set_lower_bounds1(opt, 0);
    nlopt_set_upper_bounds1(opt, 1);
    if (p->maximise)
        nlopt_set_max_objective(opt, objective, s);
    else
        nlopt_set_min_objective(opt, objective, s);
    for (int k = 0; k < p->nconstraints; k++) {
        limits[k] = (struct limit){s, k};
        nlopt_add_inequality_constraint(opt, limit_excess, &limits[k], 1e-9);
    }
    nlopt_set_xtol_abs1(opt, p->xtol);
    nlopt_set_maxeval(opt, p->max_evaluations);
    nlopt_set_initial_step1(opt, step);
    double best;
    nlopt_optimize(opt, u, &best); /* the history, not NLopt's answer, says what was found */
    nlopt_destroy(local);
    nlopt_destroy(opt);
    s->opt = NULL;
    return s->status;
}

/* Halton's point k (k >= 1) of the unit box: well spread starts that do not depend on a
 * generator. */
static void halton(int k, int n, double *u)
{
    static const int primes[FELDS_DESIGN_MAX_VARIABLES] = {2, 3, 5, 7, 11, 13, 17, 19};
    for (int d = 0; d < n; d++) {
        double f = 1, v = 0;
        for (int i = k; i > 0; i /= primes[d]) {
            f /= primes[d];
            v += f * (i % primes[d]);
        }
        u[d] = v;
    }
}

static int check_problem(const struct felds_design_problem *p, struct felds_error *err)
{
    if (p->nvars < 1 || p->nvars > FELDS_DESIGN_MAX_VARIABLES)
        return felds_error_set(err, FELDS_ERR_INVALID, "a design varies 1 to %d keys",
                               FELDS_DESIGN_MAX_VARIABLES);
    for (int i = 0; i < p->nvars; i++)
        if (!isfinite(p->vars[i].lo) || !isfinite(p->vars[i].hi) ||
            !(p->vars[i].hi > p->vars[i].lo))
            return felds_error_set(err, FELDS_ERR_INVALID, "%s: its bounds must be finite, "
                                   "HI above LO", p->vars[i].key);
    const char *unit;
    int whole;
    for (int i = 0; i < p->nvars; i++)
        if (felds_config_key_unit(p->vars[i].key, &unit, &whole, err) != FELDS_OK)
            return err ? err->status : FELDS_ERR_INVALID;
    for (int i = 0; i < p->dispersion.naxes; i++) /* else every candidate would be refused */
        if (felds_config_key_unit(p->dispersion.axes[i].key, &unit, &whole, err) != FELDS_OK)
            return err ? err->status : FELDS_ERR_INVALID;
    if (p->nconstraints < 0 || p->nconstraints > FELDS_DESIGN_MAX_CONSTRAINTS)
        return felds_error_set(err, FELDS_ERR_INVALID, "at most %d limits",
                               FELDS_DESIGN_MAX_CONSTRAINTS);
    if ((unsigned)p->objective >= FELDS_FIGURE_COUNT)
        return felds_error_set(err, FELDS_ERR_INVALID, "the objective is no figure");
    if (p->starts < 1 || p->max_evaluations < 2 || !(p->xtol > 0 && p->xtol < 1))
        return felds_error_set(err, FELDS_ERR_INVALID, "a design needs starts >= 1, "
                               "max_evaluations >= 2 and 0 < xtol < 1");
    if (p->dispersion.runs < 1 || p->search_runs < 0 || p->search_runs > p->dispersion.runs)
        return felds_error_set(err, FELDS_ERR_INVALID, "runs must be >= 1, and the searches' "
                               "runs from 1 to them");
    return FELDS_OK;
}

/* The experiment's own values of the keys, in the unit box (the middle for a key unset). */
static int own_point(const struct felds_config *base, const struct felds_design_problem *p,
                     double *u, struct felds_error *err)
{
    struct felds_config *cfg = malloc(sizeof *cfg);
    if (!cfg)
        return felds_error_set(err, FELDS_ERR_NOMEM, "out of memory");
    *cfg = *base;
    int st = felds_config_finish(cfg, err);
    for (int i = 0; st == FELDS_OK && i < p->nvars; i++) {
        double v;
        if ((st = felds_config_get_number(cfg, p->vars[i].key, &v, err)) != FELDS_OK)
            break;
        const struct felds_design_variable *var = &p->vars[i];
        u[i] = isfinite(v) && v != FELDS_UNSET_COUNT ? (v - var->lo) / (var->hi - var->lo) : 0.5;
        u[i] = fmin(1, fmax(0, u[i]));
    }
    free(cfg);
    return st;
}

#define JOURNAL_HEADER "felds design journal 2 %016llx %d\n"

/* Opens the journal at path (made when missing; locked, so that two optimisations cannot
 * share one) and reads what it holds into s->replay, less a last line cut by a kill, which
 * is cut off. s->journal is then open for appending. Under processes, only process 0 writes
 * it; the others read it. */
static int journal_open(struct search *s, const char *path, unsigned long long sig)
{
    const struct felds_study_processes *procs = s->h ? s->h->processes : NULL;
    const int lead = !procs || procs->rank == 0;
    int fd = open(path, lead ? O_RDWR | O_CREAT : O_RDONLY, 0644);
    if (fd < 0 && !lead)
        return FELDS_OK; /* process 0 makes it */
    if (fd < 0)
        return felds_error_set(s->err, FELDS_ERR_IO, "%s: cannot be opened", path);
    struct flock whole = {.l_type = F_WRLCK, .l_whence = SEEK_SET, .l_start = 0, .l_len = 0};
    if (lead && fcntl(fd, F_SETLK, &whole) != 0) {
        close(fd);
        return felds_error_set(s->err, FELDS_ERR_INVALID, "%s: in use by another run (each "
                               "optimisation needs its own checkpoint)", path);
    }
    FILE *f = fdopen(fd, lead ? "r+" : "r");
    if (!f) {
        close(fd);
        return felds_error_set(s->err, FELDS_ERR_NOMEM, "out of memory");
    }
    unsigned long long theirs = 0;
    int nvars = 0, fresh = fgetc(f) == EOF, ok = fresh;
    rewind(f);
    if (!fresh)
        ok = fscanf(f, "felds design journal 2 %llx %d\n", &theirs, &nvars) == 2 &&
             theirs == sig && nvars == s->p->nvars;
    long good = ftell(f);
    struct felds_design_candidate c;
    int line = JOURNAL_END;
    while (ok && !fresh &&
           (line = journal_read(f, s->nreplay + 1, &c, s->p->nvars)) == JOURNAL_LINE) {
        void *grown = realloc(s->replay, sizeof c * (size_t)(s->nreplay + 1));
        if (!grown) {
            fclose(f);
            return felds_error_set(s->err, FELDS_ERR_NOMEM, "out of memory");
        }
        s->replay = grown;
        s->replay[s->nreplay++] = c;
        good = ftell(f);
    }
    if (!ok) {
        fclose(f);
        return felds_error_set(s->err, FELDS_ERR_INVALID, "%s: a checkpoint of another "
                               "optimisation (or not one): remove it to start afresh", path);
    }
    if (line == JOURNAL_DAMAGED) {
        fclose(f);
        return felds_error_set(s->err, FELDS_ERR_INVALID, "%s: damaged after candidate %d (a "
                               "line edited, repeated or missing): remove it to start afresh",
                               path, s->nreplay);
    }
    if (!lead) {
        fclose(f);
        return FELDS_OK;
    }
    if (fresh)
        fprintf(f, JOURNAL_HEADER, sig, s->p->nvars);
    if (fflush(f) != 0 || (!fresh && (ftruncate(fd, good) != 0 || fseek(f, good, SEEK_SET))))
    {
        fclose(f);
        return felds_error_set(s->err, FELDS_ERR_IO, "%s: cannot be written", path);
    }
    s->journal = f;
    return FELDS_OK;
}

/* The best feasible candidate of the searches from first on. */
static int best_from(const struct search *s, int first)
{
    int best = -1;
    for (int i = 0; i < s->r->nhistory; i++) {
        const struct felds_design_candidate *c = &s->r->history[i];
        if (c->search >= first && c->feasible &&
            (best < 0 || better(s->p, c, &s->r->history[best])))
            best = i;
    }
    return best;
}

static void unit_point(const struct felds_design_problem *p, const double *x, double *u)
{
    for (int i = 0; i < p->nvars; i++)
        u[i] = (x[i] - p->vars[i].lo) / (p->vars[i].hi - p->vars[i].lo);
}

/* The searches from every start on the searches' runs, then from the best again on all
 * runs; the best of those. */
static int search_all(struct search *s, long search_runs)
{
    const struct felds_design_problem *p = s->p;
    double u[FELDS_DESIGN_MAX_VARIABLES];
    int st = FELDS_OK;
    for (int k = 0; st == FELDS_OK && k < p->starts; k++) {
        s->search = k, s->runs = search_runs;
        if (k == 0)
            st = own_point(s->base, p, u, s->err);
        else
            halton(k, p->nvars, u);
        if (st == FELDS_OK)
            st = run_search(s, u, 0.25);
    }
    if (st != FELDS_OK || search_runs == p->dispersion.runs || s->best < 0)
        return st;
    unit_point(p, s->r->history[s->best].x, u);
    s->search = p->starts, s->runs = p->dispersion.runs, s->best = -1;
    return run_search(s, u, 0.05);
}

int felds_design_optimise(const struct felds_config *base, const struct felds_design_problem *p,
                          const char *checkpoint, const struct felds_design_hooks *hooks,
                          struct felds_design_result *r, struct felds_error *err)
{
    memset(r, 0, sizeof *r);
    r->p_fresh = r->ci95[0] = r->ci95[1] = NAN;
    int st = check_problem(p, err);
    if (st != FELDS_OK)
        return st;
    long search_runs = p->search_runs ? p->search_runs : (p->dispersion.runs + 3) / 4;
    int polish = p->dispersion.naxes > 0 && search_runs < p->dispersion.runs;
    struct search s = {base, p, hooks, NULL, r, 0, 0, search_runs, 0, p->dispersion.seed, -1,
                       NULL, NULL, 0, FELDS_OK, err, NULL};
    s.budget = (p->starts + polish) * p->max_evaluations + 1;
    unsigned long long sig = 0;
    if (checkpoint && (st = problem_signature(base, p, &sig, err)) == FELDS_OK)
        st = journal_open(&s, checkpoint, sig);
    if (st == FELDS_OK)
        st = felds_flight_shared_create(&s.shared, err);
    if (st == FELDS_OK)
        st = search_all(&s, polish ? search_runs : p->dispersion.runs);
    int best = best_from(&s, polish ? p->starts : 0);
    if (best >= 0) {
        r->found = 1;
        r->best = r->history[best];
    }
    if (st == FELDS_OK && r->found && p->dispersion.naxes > 0) { /* the winner on fresh draws */
        s.search = -1, s.runs = p->dispersion.runs, s.seed = p->dispersion.seed + 1;
        double u[FELDS_DESIGN_MAX_VARIABLES];
        unit_point(p, r->best.x, u);
        const struct felds_design_candidate *fresh = candidate_at(&s, u);
        if (fresh) {
            r->p_fresh = fresh->figure[FELDS_FIGURE_P_DOCKED];
            felds_wilson_interval(lround(r->p_fresh * fresh->runs), fresh->runs, 0.95, r->ci95);
        }
        st = s.status;
    }
    for (int k = 0; r->found && k < p->nconstraints; k++) {
        const struct felds_design_constraint *c = &p->constraints[k];
        r->active[k] = fabs(r->best.figure[c->figure] - c->limit) <= 0.01 * fabs(c->limit);
    }
    felds_flight_shared_free(s.shared);
    free(s.replay);
    if (s.journal && fclose(s.journal) != 0 && st == FELDS_OK)
        st = felds_error_set(err, FELDS_ERR_IO, "%s: cannot be written", checkpoint);
    return st;
}

void felds_design_result_free(struct felds_design_result *r)
{
    free(r->history);
    r->history = NULL;
    r->nhistory = 0;
}

/* ---- the trade-off front ---------------------------------------------------------------- */

struct front_watch {
    const struct felds_design_hooks *outer;
    int step, steps;
};

static void front_progress(double fraction, void *user)
{
    const struct front_watch *w = user;
    w->outer->progress((w->step + fraction) / w->steps, w->outer->user);
}

static void front_candidate(const struct felds_design_candidate *c,
                            const struct felds_design_candidate *best, void *user)
{
    const struct front_watch *w = user;
    w->outer->on_candidate(c, best, w->outer->user);
}

/* One optimisation of the front: the best into *best (feasible 0 when none). */
static int front_step(const struct felds_config *base, const struct felds_design_problem *q,
                      struct front_watch *w, struct felds_design_candidate *best,
                      struct felds_error *err)
{
    const struct felds_design_hooks *h = w->outer;
    struct felds_design_hooks inner = {h && h->on_candidate ? front_candidate : NULL,
                                       h && h->progress ? front_progress : NULL,
                                       h ? h->stop : NULL, h ? h->processes : NULL, w};
    struct felds_design_result r;
    int st = felds_design_optimise(base, q, NULL, &inner, &r, err);
    if (st == FELDS_OK && r.found)
        *best = r.best;
    else
        best->feasible = 0;
    felds_design_result_free(&r);
    w->step++;
    return st;
}

int felds_design_pareto(const struct felds_config *base, const struct felds_design_problem *p,
                        enum felds_design_figure cost, int count,
                        const struct felds_design_hooks *hooks,
                        struct felds_design_candidate *front, struct felds_error *err)
{
    if (count < 2 || (unsigned)cost >= FELDS_FIGURE_COUNT || cost == p->objective ||
        p->nconstraints >= FELDS_DESIGN_MAX_CONSTRAINTS)
        return felds_error_set(err, FELDS_ERR_INVALID, "a front needs 2 or more points, a cost "
                               "other than the objective, and room for one more limit");
    memset(front, 0, sizeof *front * (size_t)count);
    struct front_watch w = {hooks, 0, count + 1};
    struct felds_design_candidate top, least;
    int st = front_step(base, p, &w, &top, err); /* the objective's best: the costliest end */
    struct felds_design_problem q = *p;
    q.objective = cost, q.maximise = 0;
    if (st == FELDS_OK && top.feasible)
        st = front_step(base, &q, &w, &least, err); /* the cheapest design within the limits */
    if (st != FELDS_OK || !top.feasible || !least.feasible)
        return st;
    q = *p;
    struct felds_design_constraint *level = &q.constraints[q.nconstraints++];
    level->figure = cost, level->upper = 1;
    double lo = least.figure[cost], hi = top.figure[cost];
    for (int k = 0; st == FELDS_OK && k < count - 1; k++) {
        level->limit = lo + (hi - lo) * k / (count - 1);
        st = front_step(base, &q, &w, &front[k], err);
    }
    front[count - 1] = top;
    return st;
}
