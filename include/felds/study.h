/* felds — studies: many flights of one experiment, over a grid of values (a sweep) or over
 * random draws (a Monte Carlo of the capture probability), on threads and, through two
 * callbacks, on several processes; a Monte Carlo can keep a checkpoint journal and resume
 * from it. docs/flight.md describes both.
 *
 * Every run i is defined by its index alone: a sweep's values by the grid (the last axis
 * varies fastest), a Monte Carlo's by a GSL generator (taus2) seeded from (seed, i). So the
 * results are bit-identical however the runs are split among threads and processes.
 * All structs here are plain data owned by the caller; nothing to free.
 */
#ifndef FELDS_STUDY_H
#define FELDS_STUDY_H

#include <signal.h>

#include "felds/config.h"
#include "felds/export.h"
#include "felds/flight.h"
#include "felds/status.h"

FELDS_BEGIN_DECLS

#define FELDS_STUDY_MAX_AXES 8
#define FELDS_SWEEP_MAX_FLIGHTS 1000000L

enum felds_study_law {
    FELDS_LAW_GRID,    /* a sweep: count points from a to b */
    FELDS_LAW_NORMAL,  /* mean a, standard deviation b */
    FELDS_LAW_UNIFORM  /* from a to b */
};

/* One varied experiment value: its key (as for felds_config_set_number) and its law. */
struct felds_study_axis {
    char key[FELDS_ERROR_KEY_MAX];
    enum felds_study_law law;
    double a, b;
    int count; /* grid points (1..10000); unused for draws */
};

struct felds_study {
    struct felds_study_axis axes[FELDS_STUDY_MAX_AXES];
    int naxes;
    long runs;               /* a Monte Carlo's runs; a sweep's come from its grid */
    unsigned long long seed; /* a Monte Carlo's */
    double rtol;             /* the integrator's relative tolerance */
    int threads;             /* OpenMP threads for this study; 0: OpenMP's default */
};

/* Parses "key=START:STOP:COUNT" (draws 0) or "key=normal:MEAN:SD" / "key=uniform:LO:HI"
 * (draws 1) into ax. FELDS_ERR_INVALID with a message quoting text otherwise. */
int felds_study_axis_parse(const char *text, int draws, struct felds_study_axis *ax,
                                     struct felds_error *err);

/* The number of flights of a sweep (the product of its counts), checked against
 * FELDS_SWEEP_MAX_FLIGHTS before it can overflow. */
int felds_sweep_size(const struct felds_study *s, long *n, struct felds_error *err);

/* The values of run i: a sweep's grid point, or a Monte Carlo's draw. v has naxes entries. */
void felds_sweep_values(const struct felds_study *s, long i, double *v);
void felds_montecarlo_draw(const struct felds_study *s, long i, double *v);

/* base with the axes set to v (felds_config_set_number), finished into cfg. An error names
 * the key; cfg may not alias base. */
int felds_study_configure(const struct felds_config *base, const struct felds_study *s,
                                    const double *v, struct felds_config *cfg,
                                    struct felds_error *err);

/* What a run reports, as processes exchange it and the checkpoint records it; a batch holds
 * at most FELDS_STUDY_MAX_BATCH runs. */
enum { FELDS_STUDY_RECORD = 6, FELDS_STUDY_MAX_BATCH = 16384 };

/* The split among processes (NULL: one process). collect sums n records of
 * FELDS_STUDY_RECORD doubles onto process 0 (each run was flown by one process, the others
 * hold zeros) and gives every process the smallest *failed and the largest *stop; share gives
 * every process process 0's *value. Run i is flown by process i mod size. */
struct felds_study_processes {
    int rank, size;
    void (*collect)(double *records, int n, int *failed, int *stop, void *user);
    void (*share)(int *value, void *user);
    void *user;
};

/* What a study tells its caller as it goes; every member may be NULL. On process 0 only,
 * on_run sees every finished run in run order (also those read back from a checkpoint).
 * progress gets the fraction done after each batch; a nonzero *stop (e.g. set by a signal
 * handler) ends the study after the batch in flight. With paths (a sweep of at most
 * FELDS_SWEEP_MAX_PATHS flights) every flight's trajectory is sampled every 5 ms into
 * paths[i] (initialised by the study; the caller frees each with felds_trajectory_free). */
#define FELDS_SWEEP_MAX_PATHS 200
struct felds_study_hooks {
    void (*on_run)(long i, const double *values, const struct felds_flight_result *r, void *user);
    void (*progress)(double fraction, void *user);
    const volatile sig_atomic_t *stop;
    struct felds_trajectory *paths;
    void *user;
    /* Borrowed: the flights' context (tables, series) for studies that follow one another on
     * the same magnet, e.g. a design's candidates; NULL: the study makes its own. */
    struct felds_flight_shared *shared;
};

struct felds_study_tally {
    long runs, done;                /* asked for; finished (less after an interruption) */
    long count[FELDS_TIMEOUT + 1];  /* runs by outcome */
    double p_docked, ci95[2];       /* the docked share and Wilson's 95 % interval */
};

/* Wilson's score interval for k successes in n trials at the two-sided confidence level
 * (0.95: z = 1.96 from gsl_cdf_ugaussian_Pinv). */
void felds_wilson_interval(long k, long n, double level, double ci[2]);

/* Flies every run of a sweep (monte_carlo 0) or a Monte Carlo (1) of base, on threads; the
 * flights share the files the first one read (force table, friction series). With
 * checkpoint (a path, or NULL; Monte Carlo only) the finished runs are appended to a journal
 * about every quarter second, and a later call with the same study and experiment resumes
 * from it (a last line cut by a kill is flown again; other damage, or a journal of other runs,
 * is an input error). Returns FELDS_OK with the tally complete; FELDS_ERR_INTERRUPTED when
 * *stop ended it (tally->done runs recorded); or the first failed run's error, its key
 * "run N" where the flight named none. Under processes, an error met on another process
 * comes back as FELDS_ERR_NUMERIC with an empty message (that process reports it). */
int felds_study_run(const struct felds_config *base, const struct felds_study *s,
                              int monte_carlo, const char *checkpoint,
                              const struct felds_study_processes *processes,
                              const struct felds_study_hooks *hooks,
                              struct felds_study_tally *tally, struct felds_error *err);

FELDS_END_DECLS

#endif
