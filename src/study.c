/* felds — studies: sweeps and Monte Carlo runs in batches that threads and processes share.
 *
 * A batch's runs are dealt out by index (run i to process i mod P) and among each process's
 * threads; after each batch process 0 gathers the results in run order, counts them, hands
 * them to the caller and appends them to the checkpoint. So memory does not grow with the
 * number of runs, and a checkpoint is a journal that a kill can cut only in its last line. */
#define _POSIX_C_SOURCE 200809L
#include "felds/study.h"
#include "felds/output.h"
#include "internal.h"

#include <ctype.h>
#include <errno.h>
#include <fcntl.h>
#include <gsl/gsl_cdf.h>
#include <gsl/gsl_randist.h>
#include <gsl/gsl_rng.h>
#include <limits.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>
#ifdef _OPENMP
#include <omp.h>
#endif

/* ---- the runs' values ------------------------------------------------------------------------ */

int felds_study_axis_parse(const char *text, int draws, struct felds_study_axis *ax,
                           struct felds_error *err)
{
    memset(ax, 0, sizeof *ax);
    const char *eq = strchr(text, '=');
    if (!eq || eq == text || (size_t)(eq - text) >= sizeof ax->key)
        return felds_error_set(err, FELDS_ERR_INVALID, "expected key=..., got '%s'", text);
    memcpy(ax->key, text, (size_t)(eq - text));
    ax->key[eq - text] = '\0';
    if (draws) {
        char name[16];
        int used = 0;
        if (sscanf(eq + 1, "%15[a-z]:%lf:%lf%n", name, &ax->a, &ax->b, &used) != 3 ||
            eq[1 + used] || (strcmp(name, "normal") && strcmp(name, "uniform")))
            return felds_error_set(err, FELDS_ERR_INVALID,
                                   "expected key=normal:MEAN:SD or key=uniform:LO:HI, got '%s'",
                                   text);
        ax->law = strcmp(name, "normal") == 0 ? FELDS_LAW_NORMAL : FELDS_LAW_UNIFORM;
        if (!isfinite(ax->a) || !(ax->b >= 0) || !isfinite(ax->b) ||
            (ax->law == FELDS_LAW_UNIFORM && !(ax->b >= ax->a)))
            return felds_error_set(err, FELDS_ERR_INVALID, "'%s': SD must be >= 0 and HI >= LO",
                                   text);
        return FELDS_OK;
    }
    int used = 0;
    ax->law = FELDS_LAW_GRID;
    /* the count read as a long and checked before it narrows: %d would wrap 4294967298 to 2 */
    if (sscanf(eq + 1, "%lf:%lf:%n", &ax->a, &ax->b, &used) != 2 || used == 0 ||
        !isdigit((unsigned char)eq[1 + used]) || !isfinite(ax->a) || !isfinite(ax->b))
        return felds_error_set(err, FELDS_ERR_INVALID,
                               "expected key=START:STOP:COUNT (COUNT 1..10000), got '%s'", text);
    char *end;
    errno = 0;
    long count = strtol(eq + 1 + used, &end, 10);
    if (*end || errno || count < 1 || count > 10000)
        return felds_error_set(err, FELDS_ERR_INVALID,
                               "expected key=START:STOP:COUNT (COUNT 1..10000), got '%s'", text);
    ax->count = (int)count;
    return FELDS_OK;
}

int felds_sweep_size(const struct felds_study *s, long *n, struct felds_error *err)
{
    long total = 1;
    for (int i = 0; i < s->naxes; i++) {
        if (s->axes[i].count < 1 || total > FELDS_SWEEP_MAX_FLIGHTS / s->axes[i].count)
            return felds_error_set(err, FELDS_ERR_RANGE,
                                   "a sweep has at most %ld flights", FELDS_SWEEP_MAX_FLIGHTS);
        total *= s->axes[i].count;
    }
    *n = total;
    return FELDS_OK;
}

void felds_sweep_values(const struct felds_study *s, long i, double *v)
{
    for (int k = s->naxes - 1; k >= 0; k--) {
        const struct felds_study_axis *ax = &s->axes[k];
        int idx = (int)(i % ax->count);
        i /= ax->count;
        v[k] = ax->count > 1 ? ax->a + (ax->b - ax->a) * idx / (ax->count - 1) : ax->a;
    }
}

/* Run i's generator seed: a 64-bit mix of the study's seed, plus the index, so that runs
 * below 2^32 never share a seed (GSL's taus2 takes 32 bits of it). */
static unsigned long run_seed(unsigned long long seed, long i)
{
    unsigned long long z = seed + 0x9e3779b97f4a7c15ULL;
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    z ^= z >> 31;
    return (unsigned long)((z + (unsigned long long)i) & 0xffffffffULL);
}

void felds_montecarlo_draw(const struct felds_study *s, long i, double *v)
{
    gsl_rng *r = gsl_rng_alloc(gsl_rng_taus2);
    if (!r) { /* out of memory: no draw can be made; NaN fails the run's configuration */
        for (int k = 0; k < s->naxes; k++)
            v[k] = NAN;
        return;
    }
    gsl_rng_set(r, run_seed(s->seed, i));
    for (int k = 0; k < s->naxes; k++) {
        const struct felds_study_axis *ax = &s->axes[k];
        v[k] = ax->law == FELDS_LAW_NORMAL ? ax->a + gsl_ran_gaussian(r, ax->b)
                                           : gsl_ran_flat(r, ax->a, ax->b);
    }
    gsl_rng_free(r);
}

/* cfg (the base experiment, or an earlier run's of the same study) with run values v. */
static int configure_run(const struct felds_study *s, const double *v, struct felds_config *cfg,
                         struct felds_error *err)
{
    for (int i = 0; i < s->naxes; i++) {
        if (!isfinite(v[i]))
            return felds_error_set(err, FELDS_ERR_NOMEM, "no value could be drawn");
        int st = felds_config_set_number(cfg, s->axes[i].key, v[i], err);
        if (st != FELDS_OK)
            return st;
    }
    return felds_config_finish(cfg, err);
}

int felds_study_configure(const struct felds_config *base, const struct felds_study *s,
                          const double *v, struct felds_config *cfg, struct felds_error *err)
{
    *cfg = *base;
    return configure_run(s, v, cfg, err);
}

void felds_wilson_interval(long k, long n, double level, double ci[2])
{
    if (n <= 0) {
        ci[0] = 0, ci[1] = 1;
        return;
    }
    double z = gsl_cdf_ugaussian_Pinv(0.5 + 0.5 * level), z2 = z * z, p = (double)k / n;
    double centre = (p + z2 / (2.0 * n)) / (1 + z2 / n);
    double half = z * sqrt(p * (1 - p) / n + z2 / (4.0 * n * n)) / (1 + z2 / n);
    /* at k = 0 and k = n the bound is exactly 0 or 1; rounding would leave it an ulp off */
    ci[0] = k == 0 ? 0.0 : fmax(0.0, centre - half);
    ci[1] = k == n ? 1.0 : fmin(1.0, centre + half);
}

/* ---- records and the checkpoint journal ------------------------------------------------------- */

enum { R_OUTCOME, R_CONTACT, R_IMPACT, R_LAUNCH, R_LATERAL, R_END };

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

struct study {
    const struct felds_config *base;
    const struct felds_study *s;
    int monte_carlo;
    long total;
    const struct felds_study_hooks *hooks;
    struct felds_study_tally *tally;
};

static void values_of(const struct study *st, long i, double *v)
{
    if (st->monte_carlo)
        felds_montecarlo_draw(st->s, i, v);
    else
        felds_sweep_values(st->s, i, v);
}

/* One finished run into the tally and to the caller. */
static void tally_add(struct study *st, long i, const double *rec)
{
    struct felds_flight_result r;
    from_record(rec, &r);
    st->tally->count[r.outcome]++;
    if (st->hooks && st->hooks->on_run) {
        double v[FELDS_STUDY_MAX_AXES];
        values_of(st, i, v); /* a function of the index alone */
        st->hooks->on_run(i, v, &r, st->hooks->user);
    }
}

/* What a checkpoint must match: the runs' definition (FNV-1a over the study and the
 * experiment as felds writes it). */
static int run_signature(const struct study *st, unsigned long long *sig, struct felds_error *err)
{
    char *yaml = NULL, buf[512];
    int status = felds_config_to_yaml(st->base, &yaml, err);
    if (status != FELDS_OK)
        return status;
    const struct felds_study *s = st->s;
    snprintf(buf, sizeof buf, "%llu %ld %.17g", s->seed, s->runs, s->rtol);
    unsigned long long h = felds_fnv1a(FELDS_FNV1A_START, buf, strlen(buf));
    for (int k = 0; k < s->naxes; k++) {
        snprintf(buf, sizeof buf, "%s %d %.17g %.17g", s->axes[k].key,
                 s->axes[k].law == FELDS_LAW_NORMAL, s->axes[k].a, s->axes[k].b);
        h = felds_fnv1a(h, buf, strlen(buf));
    }
    *sig = felds_fnv1a(h, yaml, strlen(yaml));
    felds_config_yaml_free(yaml);
    return FELDS_OK;
}

/* The checkpoint: a header line with the signature, then one line per finished run in run
 * order: its index, the record (hexadecimal floats: exact on reading back) and a checksum of
 * the line, so that a deleted, repeated or edited line is found. Only a last line without its
 * newline (cut by a kill) is dropped; any other damage is refused. */
static const char checkpoint_header[] = "felds-montecarlo-checkpoint 3 %llx\n";

static unsigned line_check(const char *text, size_t n)
{
    return (unsigned)(felds_fnv1a(FELDS_FNV1A_START, text, n) & 0xffffffffu);
}

/* Line `line` as run `index`'s record: 1, or 0 when it is not that. */
static int checkpoint_line(const char *line, long index, double *rec)
{
    long i;
    int outcome, body = 0, used = 0;
    unsigned check;
    if (sscanf(line, "%ld %d %la %la %la %la %la%n %x%n", &i, &outcome, &rec[R_CONTACT],
               &rec[R_IMPACT], &rec[R_LAUNCH], &rec[R_LATERAL], &rec[R_END], &body, &check,
               &used) != 8 ||
        i != index || outcome < 0 || outcome > FELDS_TIMEOUT || line[used] != '\n' ||
        line_check(line, (size_t)body) != check)
        return 0;
    rec[R_OUTCOME] = outcome;
    return 1;
}

static int checkpoint_fail(struct felds_error *err, const char *path, int status, const char *what)
{
    felds_error_set(err, status, "%s", what);
    felds_error_locate(err, path, 0, NULL);
    return status;
}

/* Tallies the runs the checkpoint f holds into *done, and cuts off a last line cut by a
 * kill; f is left at its end. */
static int checkpoint_resume(struct study *st, const char *path, FILE *f, unsigned long long sig,
                             long *done, struct felds_error *err)
{
    char line[512];
    unsigned long long found;
    if (!fgets(line, sizeof line, f) || sscanf(line, checkpoint_header, &found) != 1 ||
        found != sig)
        return checkpoint_fail(err, path, FELDS_ERR_INVALID,
                               "the checkpoint of other runs or of another felds (or damaged); "
                               "remove it to start afresh");
    long good = ftell(f);
    double rec[FELDS_STUDY_RECORD];
    int damaged = 0;
    while (fgets(line, sizeof line, f)) {
        if (*done < st->total && checkpoint_line(line, *done, rec)) {
            tally_add(st, (*done)++, rec);
            good = ftell(f);
            continue;
        }
        /* not the next run's record: only a last line cut short may be so */
        damaged = strchr(line, '\n') != NULL || fgets(line, sizeof line, f) != NULL;
        break;
    }
    if (damaged) {
        char what[96];
        snprintf(what, sizeof what, "damaged after run %ld; remove it to start afresh", *done);
        return checkpoint_fail(err, path, FELDS_ERR_INVALID, what);
    }
    if (fflush(f) != 0 || ftruncate(fileno(f), good) != 0 || fseek(f, good, SEEK_SET) != 0)
        return checkpoint_fail(err, path, FELDS_ERR_IO, "cannot be written");
    return FELDS_OK;
}

/* Opens the checkpoint, locked for this run alone, after tallying the runs it holds into
 * *done (0 for a new one); *journal is left open at its end for appending. */
static int checkpoint_open(struct study *st, const char *path, FILE **journal, long *done,
                           struct felds_error *err)
{
    unsigned long long sig;
    int status = run_signature(st, &sig, err);
    if (status != FELDS_OK)
        return status;
    int fd = open(path, O_RDWR | O_CREAT, 0644);
    if (fd < 0)
        return checkpoint_fail(err, path, FELDS_ERR_IO, "cannot be opened");
    struct flock whole = {.l_type = F_WRLCK, .l_whence = SEEK_SET, .l_start = 0, .l_len = 0};
    if (fcntl(fd, F_SETLK, &whole) != 0) {
        close(fd);
        return checkpoint_fail(err, path, FELDS_ERR_INVALID,
                               "in use by another run (each run needs its own checkpoint)");
    }
    FILE *f = fdopen(fd, "r+");
    if (!f) {
        close(fd);
        return checkpoint_fail(err, path, FELDS_ERR_IO, "cannot be opened");
    }
    struct stat sb;
    if (fstat(fd, &sb) == 0 && sb.st_size == 0) { /* a new one */
        if (fprintf(f, checkpoint_header, sig) < 0 || fflush(f) != 0 || fsync(fd) != 0)
            status = checkpoint_fail(err, path, FELDS_ERR_IO, "cannot be written");
    } else {
        status = checkpoint_resume(st, path, f, sig, done, err);
    }
    if (status != FELDS_OK) {
        fclose(f);
        return status;
    }
    *journal = f; /* closing it lets the lock go */
    return FELDS_OK;
}

static int checkpoint_append(FILE *fp, long first, const double *rec, int n)
{
    for (int i = 0; i < n; i++, rec += FELDS_STUDY_RECORD) {
        char line[256];
        int len = snprintf(line, sizeof line, "%ld %d %a %a %a %a %a", first + i,
                           (int)rec[R_OUTCOME], rec[R_CONTACT], rec[R_IMPACT], rec[R_LAUNCH],
                           rec[R_LATERAL], rec[R_END]);
        fprintf(fp, "%s %08x\n", line, line_check(line, (size_t)len));
    }
    return fflush(fp) == 0 && !ferror(fp);
}

/* ---- flying the batches ---------------------------------------------------------------------- */

/* Batches of about a quarter of a second of work: short enough for an interruption or a kill
 * to lose little, long enough that the processes seldom wait for each other. */
enum { MIN_BATCH = 16, MAX_BATCH = FELDS_STUDY_MAX_BATCH };

static int next_batch(int size, double took)
{
    double want = took > 0 ? size * 0.25 / took : 4.0 * size;
    want = fmin(want, 4.0 * size); /* grow gradually: the first runs may be quick */
    return want < MIN_BATCH ? MIN_BATCH : want > MAX_BATCH ? MAX_BATCH : (int)want;
}

/* An experiment the run's values made impossible is the options' doing, not a --set's: the
 * error names --vary or --dist, the run and its values. */
static void blame_run(const struct study *st, long i, const double *v, struct felds_error *err)
{
    if (!err)
        return;
    snprintf(err->source, sizeof err->source, "%s", st->monte_carlo ? "--dist" : "--vary");
    err->line = 0;
    if (err->status == FELDS_ERR_UNKNOWN_KEY || err->status == FELDS_ERR_TYPE)
        return; /* the option's key itself, whatever the run */
    char message[FELDS_ERROR_MESSAGE_MAX];
    int used = snprintf(message, sizeof message, "run %ld (", i + 1); /* counted from 1 */
    for (int k = 0; k < st->s->naxes && used < (int)sizeof message; k++)
        used += snprintf(message + used, sizeof message - (size_t)used, "%s%s = %g",
                         k ? ", " : "", st->s->axes[k].key, v[k]);
    if (used < (int)sizeof message)
        snprintf(message + used, sizeof message - (size_t)used, "): %.*s",
                 (int)(sizeof message - (size_t)used), err->message);
    memcpy(err->message, message, sizeof message);
}

/* One run of the study in cfg, the thread's experiment: the base, or the thread's last run's,
 * which differs from the base in the values every run sets again (the copy of the whole
 * experiment was a fortieth of a lateral flight); after a run refused, the base again, as a
 * half-finished experiment would not finish as a fresh one. It borrows what `shared` holds;
 * its path into path unless NULL. */
static int fly_run(const struct study *st, struct felds_config *cfg,
                   struct felds_flight_shared *shared, long i, struct felds_trajectory *path,
                   struct felds_flight_result *r, struct felds_error *err)
{
    double v[FELDS_STUDY_MAX_AXES];
    struct felds_flight f;
    values_of(st, i, v);
    int status = configure_run(st->s, v, cfg, err);
    if (status != FELDS_OK) {
        blame_run(st, i, v, err);
        *cfg = *st->base;
    }
    if (status == FELDS_OK)
        status = felds_flight_from_config(cfg, shared, &f, err);
    if (status != FELDS_OK)
        return status;
    if (path)
        felds_trajectory_init(path, NULL, 5e-3);
    status = felds_fly(&f, st->s->rtol, path ? felds_trajectory_step : NULL, path, r, err);
    felds_flight_free(&f);
    return status;
}

/* Flies the runs [from, to) that are this process's, in its threads; their records into rec
 * (zeros for the others'); the first failure's index into *failed (INT_MAX if none) and its
 * error into err. */
static void fly_batch(const struct study *st, struct felds_flight_shared *shared,
                      const struct felds_study_processes *procs, long from, long to, double *rec,
                      int *failed, struct felds_error *err)
{
    memset(rec, 0, sizeof(double) * (size_t)((to - from) * FELDS_STUDY_RECORD));
    *failed = INT_MAX;
    struct felds_trajectory *paths = st->hooks ? st->hooks->paths : NULL;
#ifdef _OPENMP
    int threads = st->s->threads > 0 ? st->s->threads : omp_get_max_threads();
#pragma omp parallel num_threads(threads)
#endif
    {
        struct felds_config cfg = *st->base; /* the thread's (fly_run) */
#ifdef _OPENMP
#pragma omp for schedule(dynamic)
#endif
        for (long i = from; i < to; i++) {
            if (i % procs->size != procs->rank)
                continue; /* another process's run */
            struct felds_error e = {0};
            struct felds_flight_result r;
            if (fly_run(st, &cfg, shared, i, paths ? &paths[i] : NULL, &r, &e) == FELDS_OK) {
                to_record(&r, rec + (size_t)(i - from) * FELDS_STUDY_RECORD);
                continue;
            }
#ifdef _OPENMP
#pragma omp critical
#endif
            if (i < *failed) {
                *failed = (int)i;
                *err = e;
            }
        }
    }
}

static void collect(const struct felds_study_processes *p, double *rec, int n, int *failed,
                    int *stop)
{
    if (p->collect)
        p->collect(rec, n, failed, stop, p->user);
}

static void share(const struct felds_study_processes *p, int *value)
{
    if (p->share)
        p->share(value, p->user);
}

static int run_failed(int failed, struct felds_error *err)
{
    if (!err || !err->status) /* another process met it, and reports it */
        return felds_error_set(err, FELDS_ERR_NUMERIC, "%s", "");
    if (!err->key[0]) {
        char where[32];
        snprintf(where, sizeof where, "run %d", failed + 1);
        felds_error_locate(err, NULL, 0, where);
    }
    return err->status;
}

static int interrupted(const struct felds_study_hooks *h)
{
    return h && h->stop && *h->stop;
}

/* The batches from run `done` on; the shared set-up already made (or failed: *failed). */
static int fly_all(struct study *st, struct felds_flight_shared *shared,
                   const struct felds_study_processes *procs, FILE *journal, long done,
                   int failed, double *rec, struct felds_error *err)
{
    const int lead = procs->rank == 0;
    int stop = 0, written = 1, size = MIN_BATCH;
    collect(procs, rec, 0, &failed, &stop);
    while (done < st->total && failed == INT_MAX && !stop) {
        long end = done + size < st->total ? done + size : st->total;
        double start = felds_seconds_now();
        fly_batch(st, shared, procs, done, end, rec, &failed, err);
        stop = interrupted(st->hooks) || !written;
        collect(procs, rec, (int)(end - done), &failed, &stop);
        if (failed != INT_MAX)
            break;
        for (long i = done; lead && i < end; i++)
            tally_add(st, i, rec + (size_t)(i - done) * FELDS_STUDY_RECORD);
        if (journal)
            written = checkpoint_append(journal, done, rec, (int)(end - done));
        done = end;
        if (st->hooks && st->hooks->progress)
            st->hooks->progress((double)done / st->total, st->hooks->user);
        size = next_batch(size, felds_seconds_now() - start);
        share(procs, &size); /* process 0's timing sets everyone's batches */
    }
    st->tally->done = done;
    if (failed != INT_MAX)
        return run_failed(failed, err);
    if (!written)
        return felds_error_set(err, FELDS_ERR_IO, "the checkpoint cannot be written");
    if (stop)
        return felds_error_set(err, FELDS_ERR_INTERRUPTED, "interrupted after %ld of %ld runs",
                               done, st->total);
    return FELDS_OK;
}

int felds_study_run(const struct felds_config *base, const struct felds_study *s,
                    int monte_carlo, const char *checkpoint,
                    const struct felds_study_processes *processes,
                    const struct felds_study_hooks *hooks, struct felds_study_tally *tally,
                    struct felds_error *err)
{
    static const struct felds_study_processes alone = {0, 1, NULL, NULL, NULL};
    const struct felds_study_processes *procs = processes ? processes : &alone;
    struct study st = {base, s, monte_carlo, s->runs, hooks, tally};
    memset(tally, 0, sizeof *tally);
    if (s->naxes < 1 || s->naxes > FELDS_STUDY_MAX_AXES)
        return felds_error_set(err, FELDS_ERR_INVALID, "a study varies 1 to %d keys",
                               FELDS_STUDY_MAX_AXES);
    for (int i = 0; i < s->naxes; i++)
        if (strncmp(s->axes[i].key, "drops.", 6) == 0) /* it would be set and never flown */
            return felds_error_set(err, FELDS_ERR_INVALID,
                                   "%s: a drop's value; a study flies the experiment's own "
                                   "(gun.*, tether.*), not a drop's",
                                   s->axes[i].key);
    for (int i = 0; i < s->naxes; i++)
        for (int k = 0; k < i; k++)
            if (strcmp(s->axes[i].key, s->axes[k].key) == 0) /* the last would win unseen */
                return felds_error_set(err, FELDS_ERR_INVALID, "%s: varied twice (one --vary or --dist a key)",
                                       s->axes[i].key);
    int status = monte_carlo ? FELDS_OK : felds_sweep_size(s, &st.total, err);
    if (status == FELDS_OK && monte_carlo && (s->runs < 1 || s->runs > INT_MAX))
        status = felds_error_set(err, FELDS_ERR_RANGE, "runs must be 1 to %d", INT_MAX);
    if (status == FELDS_OK && hooks && hooks->paths && st.total > FELDS_SWEEP_MAX_PATHS)
        status = felds_error_set(err, FELDS_ERR_RANGE, "paths are kept for at most %d flights",
                                 FELDS_SWEEP_MAX_PATHS);
    if (status != FELDS_OK)
        return status;
    tally->runs = st.total;
    if (hooks && hooks->paths)
        memset(hooks->paths, 0, sizeof *hooks->paths * (size_t)st.total);

    long done = 0;
    FILE *journal = NULL;
    int refused = 0;
    if (procs->rank == 0 && checkpoint && monte_carlo)
        refused = checkpoint_open(&st, checkpoint, &journal, &done, err) != FELDS_OK;
    share(procs, &refused);
    if (refused)
        return err && err->status ? err->status
                                  : felds_error_set(err, FELDS_ERR_INVALID, "%s", "");
    int shared_done = (int)done;
    share(procs, &shared_done);
    done = shared_done;

    /* the first run to fly reads or makes what every other one borrows */
    struct felds_flight_shared *shared = hooks ? hooks->shared : NULL, *own = NULL;
    int failed = INT_MAX;
    if (!shared && felds_flight_shared_create(&own, err) != FELDS_OK)
        return err ? err->status : FELDS_ERR_NOMEM;
    if (!shared)
        shared = own;
    if (done < st.total) {
        double v[FELDS_STUDY_MAX_AXES];
        struct felds_config cfg;
        struct felds_flight first;
        values_of(&st, done, v);
        int configured = felds_study_configure(base, s, v, &cfg, err) == FELDS_OK;
        if (!configured)
            blame_run(&st, done, v, err);
        if (!configured || felds_flight_from_config(&cfg, shared, &first, err) != FELDS_OK) {
            failed = (int)done;
            if (procs->rank != 0) /* every process met it: process 0 alone reports it */
                felds_error_clear(err);
        } else {
            felds_flight_free(&first);
        }
    }
    double *rec = malloc(sizeof *rec * MAX_BATCH * FELDS_STUDY_RECORD);
    if (rec)
        status = fly_all(&st, shared, procs, journal, done, failed, rec, err);
    else
        status = felds_error_set(err, FELDS_ERR_NOMEM, "out of memory");
    free(rec);
    felds_flight_shared_free(own);
    if (journal && fclose(journal) != 0 && status == FELDS_OK)
        status = felds_error_set(err, FELDS_ERR_IO, "the checkpoint cannot be written");
    if (status == FELDS_OK || status == FELDS_ERR_INTERRUPTED) {
        tally->p_docked = tally->done ? (double)tally->count[FELDS_DOCKED] / tally->done : 0.0;
        felds_wilson_interval(tally->count[FELDS_DOCKED], tally->done, 0.95, tally->ci95);
    }
    return status;
}
