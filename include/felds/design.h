/* felds — the design optimiser: experiment keys varied within bounds to maximise or minimise
 * one figure of the design (the capture probability under the Monte Carlo's dispersions,
 * the reach, the impact speed, ...) with limits on others (the magnet's power and masses,
 * ...), by NLopt's derivative-free local optimisers from several starts.
 * docs/design-optimiser.md describes it.
 *
 * Every candidate's Monte Carlo draws the same random numbers (run i from (seed, i), as in
 * felds/study.h): two candidates differ by their design alone, and the objective is a
 * deterministic function of the keys that a derivative-free search can follow. The search
 * runs on fewer draws; the best candidate is then searched again from where it is with all
 * of them, and the winner's capture probability is measured once more on fresh draws, so
 * that its interval is not flattered by the draws it was chosen on.
 *
 * Structs are plain data owned by the caller; a result's history is malloc'd and released
 * by felds_design_result_free.
 */
#ifndef FELDS_DESIGN_H
#define FELDS_DESIGN_H

#include <signal.h>

#include "felds/config.h"
#include "felds/export.h"
#include "felds/status.h"
#include "felds/study.h"

FELDS_BEGIN_DECLS

#define FELDS_DESIGN_MAX_VARIABLES 8
#define FELDS_DESIGN_MAX_CONSTRAINTS 8

/* What a candidate is judged by. The capture probability is the Monte Carlo's; the flight's
 * figures are the nominal flight's (the experiment without dispersions); the rest follow
 * from the experiment's values. */
enum felds_design_figure {
    FELDS_FIGURE_P_DOCKED,       /* the docked share of the Monte Carlo's runs */
    FELDS_FIGURE_P_DOCKED_LOWER, /* its Wilson 95 % interval's lower end */
    FELDS_FIGURE_REACH,          /* m: the gap on the axis out to which the pull is >= 15 mN */
    FELDS_FIGURE_HOLDING_FORCE,  /* N: the pull at a 1 mm gap on the axis */
    FELDS_FIGURE_IMPACT_SPEED,   /* m/s at the first contact (NaN without one) */
    FELDS_FIGURE_LAUNCH_SPEED,   /* m/s */
    FELDS_FIGURE_T_CONTACT,      /* s from launch to the first contact (NaN without one) */
    FELDS_FIGURE_POWER,          /* W: the coil's I^2 R (NaN for a force table) */
    FELDS_FIGURE_CURRENT,        /* A */
    FELDS_FIGURE_COPPER_MASS,    /* kg: felds_magnet_masses */
    FELDS_FIGURE_IRON_MASS,      /* kg */
    FELDS_FIGURE_MAGNET_MASS,    /* kg: copper and iron */
    FELDS_FIGURE_PROBE_MASS,     /* kg: probe.mass */
    FELDS_FIGURE_COUNT
};

/* The figure's name as the CLI and the outputs spell it ("p_docked", "magnet.power"), and its
 * SI unit ("" for a probability): static storage. */
const char *felds_design_figure_name(enum felds_design_figure f);
const char *felds_design_figure_unit(enum felds_design_figure f);
/* The figure called name; FELDS_ERR_INVALID, listing the names, for another. */
int felds_design_figure_parse(const char *name, enum felds_design_figure *f,
                              struct felds_error *err);

/* A varied key (felds_config_key_unit: a top-level number) between lo and hi in SI; whole:
 * a count, its candidates rounded to whole numbers. */
struct felds_design_variable {
    char key[FELDS_ERROR_KEY_MAX];
    double lo, hi;
    int whole;
};

/* Parses "key=LO:HI" (SI numbers, or quantities in the key's unit: "20mm:40mm") into v. */
int felds_design_variable_parse(const char *text, struct felds_design_variable *v,
                                struct felds_error *err);

/* figure <= limit (upper) or figure >= limit. */
struct felds_design_constraint {
    enum felds_design_figure figure;
    int upper;
    double limit;
};

/* Parses "figure<=LIMIT" or "figure>=LIMIT" (LIMIT an SI number or a quantity in the
 * figure's unit: "magnet.power<=13W") into c. */
int felds_design_constraint_parse(const char *text, struct felds_design_constraint *c,
                                  struct felds_error *err);

enum felds_design_algorithm {
    FELDS_DESIGN_COBYLA, /* linear models of objective and constraints (the default) */
    FELDS_DESIGN_BOBYQA, /* quadratic models; constraints through an augmented Lagrangian */
    FELDS_DESIGN_SUBPLEX /* Nelder-Mead on subspaces, robust to a rough objective; ditto */
};
const char *felds_design_algorithm_name(enum felds_design_algorithm a);

struct felds_design_problem {
    struct felds_design_variable vars[FELDS_DESIGN_MAX_VARIABLES];
    int nvars;
    /* The Monte Carlo's dispersions (axes of FELDS_LAW_NORMAL or _UNIFORM), its runs, seed,
     * rtol (also the nominal flight's) and threads. Without axes the capture probability is
     * the nominal flight's outcome, 0 or 1. */
    struct felds_study dispersion;
    long search_runs; /* the runs of the starts' searches (<= dispersion.runs; 0: a quarter) */
    enum felds_design_figure objective;
    int maximise;
    struct felds_design_constraint constraints[FELDS_DESIGN_MAX_CONSTRAINTS];
    int nconstraints;
    enum felds_design_algorithm algorithm;
    int starts;          /* local searches: the experiment's own values first, then Halton
                            points of the box */
    int max_evaluations; /* per search */
    double xtol;         /* the searches stop on steps below xtol of each key's range */
};

/* The defaults: COBYLA, 4 starts of at most 60 evaluations, xtol 1e-3, maximise p_docked,
 * 1000 runs (250 in the searches), seed 1, rtol 1e-6; no keys, dispersions or limits. */
void felds_design_problem_default(struct felds_design_problem *p);

/* A candidate design and what it scored. */
struct felds_design_candidate {
    double x[FELDS_DESIGN_MAX_VARIABLES]; /* SI, the keys' values (whole for counts) */
    double figure[FELDS_FIGURE_COUNT];    /* NaN where the design has none */
    long runs;                            /* the Monte Carlo's (0 without dispersions) */
    int search;   /* 0..starts-1, starts: the search again with all runs, -1: fresh draws */
    int feasible; /* every limit met, and the experiment accepted */
    char refused[FELDS_ERROR_MESSAGE_MAX]; /* why the experiment refused it, or the flight
                                              that failed ("": neither) */
};

struct felds_design_result {
    struct felds_design_candidate best; /* the best feasible candidate (with all runs) */
    int found;                          /* 0: no candidate met every limit */
    double p_fresh, ci95[2]; /* the best's capture probability on fresh draws (seed + 1) and
                                its Wilson interval; NaN without dispersions */
    int active[FELDS_DESIGN_MAX_CONSTRAINTS]; /* 1: the best is within 1 % of that limit */
    struct felds_design_candidate *history;   /* every candidate in order (malloc'd) */
    int nhistory;
};

/* What an optimisation tells its caller; every member may be NULL. on_candidate sees each
 * candidate as it is scored and the best so far (NULL before a feasible one); progress gets
 * the fraction of the evaluations budgeted; a nonzero *stop ends the search after the
 * candidate in flight (FELDS_ERR_INTERRUPTED, the result holding the best so far).
 * processes spread each candidate's Monte Carlo (felds_study_processes: every process runs
 * the same search; share must be given). */
struct felds_design_hooks {
    void (*on_candidate)(const struct felds_design_candidate *c,
                         const struct felds_design_candidate *best, void *user);
    void (*progress)(double fraction, void *user);
    const volatile sig_atomic_t *stop;
    const struct felds_study_processes *processes;
    void *user;
};

/* base (as loaded, not finished) with the problem's keys set to x (whole ones rounded) and
 * finished into out; an error names the key. out may not alias base. */
int felds_design_configure(const struct felds_config *base, const struct felds_design_problem *p,
                           const double *x, struct felds_config *out, struct felds_error *err);

/* Scores the design x with runs Monte Carlo runs of seed (the problem's dispersion otherwise):
 * a candidate the experiment refuses is infeasible with its reason, not an error. shared is
 * the flights' context (felds_flight_shared_create; may be NULL). An error is a flight that
 * failed, or an interruption. */
int felds_design_evaluate(const struct felds_config *base, const struct felds_design_problem *p,
                          const double *x, long runs, unsigned long long seed,
                          struct felds_flight_shared *shared,
                          const struct felds_design_hooks *hooks,
                          struct felds_design_candidate *out, struct felds_error *err);

/* Runs the optimisation. With checkpoint (a path, or NULL), every candidate scored is
 * appended to a journal, and a later call with the same problem and experiment replays it
 * and goes on from where it stopped (a journal of another problem is an input error).
 * FELDS_OK with the result complete (found 0 when nothing met the limits), or
 * FELDS_ERR_INTERRUPTED with the best so far, or an error; the result's history is to be
 * freed in every case. */
int felds_design_optimise(const struct felds_config *base, const struct felds_design_problem *p,
                          const char *checkpoint, const struct felds_design_hooks *hooks,
                          struct felds_design_result *r, struct felds_error *err);

void felds_design_result_free(struct felds_design_result *r);

/* The trade-off between the objective and a cost to keep low (magnet.mass, magnet.power,
 * ...): the objective's best (felds_design_optimise) and the cost's least value within the
 * limits (the cost minimised) bound the cost; at count levels evenly between them, the
 * objective is optimised again with the cost at most that level (the last level is the
 * objective's best itself). front: count candidates (the caller's), each the best at its
 * level, feasible 0 where none met the limits (all of them when the problem has no design
 * that meets its limits). count + 1 optimisations in all, without a checkpoint; hooks as
 * for felds_design_optimise, the progress over the whole front. */
int felds_design_pareto(const struct felds_config *base, const struct felds_design_problem *p,
                        enum felds_design_figure cost, int count,
                        const struct felds_design_hooks *hooks,
                        struct felds_design_candidate *front, struct felds_error *err);

FELDS_END_DECLS

#endif
