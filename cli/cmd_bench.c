/* felds CLI — `felds bench ...`: benchmarks that print figures. Speed is measured here,
 * never in tests. */
#define _DEFAULT_SOURCE /* wait4, for a child's resident set; nftw */
#define _XOPEN_SOURCE 700
#include "cli.h"
#include "felds/cache.h"
#include "json.h"
#include "felds/fem.h"

#include <fcntl.h>
#include <ftw.h>
#include <math.h>
#include <spawn.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>
#ifdef _OPENMP
#include <omp.h>
#endif

static int run(int argc, char **argv);

static const char help_text[] =
    "usage: felds bench field [--json]\n"
    "       felds bench flight [--rtol R] [--lateral] [--json]\n"
    "       felds bench fem [--json]\n"
    "       felds bench startup [--json]\n"
    "       felds bench synth [--video mkv|mp4|png] [--json]\n"
    "       felds bench loadcell [--json]\n"
    "       felds bench track [--json]\n"
    "       felds bench design [--runs N] [--json]\n\n"
    "flight on one core: drop 1 of the built-in experiment with its bare coil flown through\n"
    "       the 101 x 101 force table of its probe and coil (felds table make's default grid,\n"
    "       made first), repeated, at tolerance R (default 1e-6, felds montecarlo's):\n"
    "       trajectories per second and steps per trajectory. JSON keys: trajectories_per_s,\n"
    "       steps_per_trajectory, rtol, impact_speed, table_s, outcome.\n"
    "       --lateral: a Monte Carlo of 20 000 flights of the built-in drop 1 (its pot core's\n"
    "       table from the cache) with the launch speed and lateral velocity ratio drawn, on\n"
    "       every thread. JSON keys: runs, seconds, flights_per_s, million_s, p_docked.\n"
    "fem    on one core: the FELDs pot core (grey cast iron) with the probe at a 5 mm gap,\n"
    "       normal mesh: nodes, Newton iterations, the seconds for meshing and for the\n"
    "       solve (assembly, factorisations, Newton), and the force. JSON keys: nodes,\n"
    "       newton_iterations, mesh_s, solve_s, force.\n"
    "field  on one core: loop field evaluations per second (points spread around a 30 mm\n"
    "       loop, in batches of 256), thick-coil evaluations per second (the FELDs coil, points "
    "off the\n"
    "       winding within 10 cm), and the seconds for the 101 x 101 exact multipole force\n"
    "       table of the FELDs probe on the FELDs coil (felds table make's default grid).\n"
    "       JSON keys: loop_evals_per_s, coil_evals_per_s, table_101x101_s, table_points.\n"
    "startup the whole process of felds --version, felds config check (the built-in experiment\n"
    "       as a file) and felds field (the bare coil at one point), 200 runs each: the mean\n"
    "       wall-clock milliseconds from spawn to exit, and the largest resident set (MiB).\n"
    "       JSON keys: per command (version, config_check, field) ms and max_rss_mib.\n"
    "synth  on every thread: drop 1 of the built-in experiment recorded whole (felds synth\n"
    "       drop: its four cameras from the release to 0.2 s after the docking, the load\n"
    "       cells), into a scratch folder under $TMPDIR that is removed after: the seconds,\n"
    "       frames, megapixels per second and megabytes written. JSON keys: video, seconds,\n"
    "       frames, megapixels_per_s, megabytes, threads.\n"
    "loadcell on one core: felds loadcell analyse's analysis of 10^7 samples of three cells\n"
    "       (half an hour at 4950 S/s, made in memory: a drop, then quiet, then the\n"
    "       deceleration). JSON keys: samples, channels, seconds, samples_per_s, events_found.\n"
    "track on one core: felds track detect's search on 200 frames of the built-in Photron 1\n"
    "       (512 x 512, rendered into memory first, the probe rising through the view), radii\n"
    "       20-80 px: the whole frame each time, then the tracker; then the same frames\n"
    "       blurred by a Gaussian of 1.5 px. JSON keys: frames, width, height, fps_full_frame,\n"
    "       fps_tracking, found_full_frame, found_tracking, blurred:{sigma_px, the same}.\n"
    "design on every thread, without the cache: docs/design-optimiser.md's six-key air-coil\n"
    "       design of FELDs (13 W, 2.25 kg) with N Monte Carlo runs a candidate (10^4). JSON\n"
    "       keys: keys, runs, candidates, seconds, s_per_candidate, p_docked, fresh.\n";

const struct cli_command cli_bench_command = {"bench", run, "benchmarks (figures, not tests)",
                                              help_text};

static double now(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

/* A deterministic scatter of n points in [-1, 1]^2 (a linear congruential sequence). */
static void scatter(unsigned *state, double *u, double *v)
{
    *state = *state * 1664525u + 1013904223u;
    *u = (*state >> 8) / 8388608.0 - 1.0;
    *state = *state * 1664525u + 1013904223u;
    *v = (*state >> 8) / 8388608.0 - 1.0;
}

static double bench_loop(void)
{
    enum { N = 4000000, BLOCK = 256 };
    static double rho[BLOCK], z[BLOCK], br[BLOCK], bz[BLOCK];
    unsigned s = 1;
    double sink = 0, t0 = now();
    for (int i = 0; i < N; i += BLOCK) {
        for (int k = 0; k < BLOCK; k++) {
            double u, v;
            scatter(&s, &u, &v);
            rho[k] = 0.06 * (u + 1.0), z[k] = 0.06 * v;
        }
        felds_loop_field_cyl_batch(0.03, 1.0, BLOCK, rho, z, br, bz);
        for (int k = 0; k < BLOCK; k++)
            sink += br[k] + bz[k];
    }
    double t = now() - t0;
    return sink == sink ? N / t : 0;
}

static double bench_coil(const struct felds_source *src)
{
    enum { N = 200000 };
    unsigned s = 2;
    int done = 0;
    double sink = 0, t0 = now();
    while (done < N) {
        double u, v, p[3], b[3];
        scatter(&s, &u, &v);
        p[0] = 0.1 * (u + 1.0) / 2, p[1] = 0, p[2] = 0.1 * v;
        if (felds_source_distance(src, 1, p) < 1e-4)
            continue;
        felds_field(src, 1, p, b);
        sink += b[2];
        done++;
    }
    double t = now() - t0;
    return sink == sink ? N / t : 0;
}

/* A benchmark that takes only the options every command takes: CLI_DONE, or the exit code. */
static int common_options_only(int argc, char **argv, struct cli_common *co)
{
    static const struct option options[] = {CLI_COMMON_OPTIONS, {0, 0, 0, 0}};
    int c, code;
    cli_options_begin();
    while ((code = cli_next_option(argc, argv, options, &cli_bench_command, co, &c)) ==
           CLI_OPTION)
        ;
    return code;
}

static int field(int argc, char **argv)
{
    struct cli_common co = {0};
    int code = common_options_only(argc, argv, &co);
    if (code != CLI_DONE)
        return code;
    struct felds_config cfg;
    struct felds_source src;
    struct felds_sphere sphere;
    struct felds_error err;
    double current;
    felds_error_clear(&err);
    /* the bare coil of the built-in magnet */
    if (felds_config_default(&cfg, &err) || felds_config_set(&cfg, "magnet.model=coil", &err) ||
        felds_config_finish(&cfg, &err) || felds_source_from_config(&cfg, &src, &current, &err) ||
        felds_sphere_from_config(&cfg, &sphere, &err))
        return cli_report(&err);
    double loops = bench_loop(), coils = bench_coil(&src);
    struct felds_force_table t;
    double r = sphere.radius, t0 = now();
    const struct felds_grid g = felds_grid_default(r, 1e-3);
    const struct felds_table_options o = {FELDS_FORCE_MULTIPOLE, 1e-10, 1, NULL, NULL};
    int st = felds_force_table_make(&t, &src, 1, &sphere, &g, &o, &err);
    double table = now() - t0;
    if (st != FELDS_OK)
        return cli_report(&err);
    felds_force_table_free(&t);
    if (co.json) {
        struct json j;
        json_init(&j, stdout);
        json_object_begin(&j, NULL);
        json_number(&j, "loop_evals_per_s", loops);
        json_number(&j, "coil_evals_per_s", coils);
        json_number(&j, "table_101x101_s", table);
        json_int(&j, "table_points", 101 * 101);
        json_object_end(&j);
    } else {
        printf("loop field      %.3g evaluations/s\n", loops);
        printf("thick coil      %.3g evaluations/s\n", coils);
        printf("force table     101 x 101 multipole, one thread: %.2f s\n", table);
    }
    return 0;
}

/* The built-in drop 1 as a Monte Carlo with lateral draws (launch speed and lateral velocity
 * ratio), through the pot core's table from the cache, on every thread: flights per second
 * and what a million would take. */
static int flight_lateral(const struct cli_common *co, double rtol)
{
    enum { RUNS = 20000 };
    struct felds_config cfg;
    struct felds_error err;
    felds_error_clear(&err);
    struct felds_study s = {.runs = RUNS, .seed = 1, .rtol = rtol};
    if (felds_config_default(&cfg, &err) ||
        felds_study_axis_parse("gun.speed=normal:0.2256:0.01", 1, &s.axes[s.naxes++], &err) ||
        felds_study_axis_parse("gun.lateral_velocity_ratio=normal:0:0.02", 1,
                               &s.axes[s.naxes++], &err))
        return cli_report(&err);
    struct felds_study_tally warm, t;
    s.runs = 16; /* the table made (or read) first, outside the timing */
    if (felds_study_run(&cfg, &s, 1, NULL, NULL, NULL, &warm, &err) != FELDS_OK)
        return cli_report(&err);
    s.runs = RUNS;
    double t0 = now();
    if (felds_study_run(&cfg, &s, 1, NULL, NULL, NULL, &t, &err) != FELDS_OK)
        return cli_report(&err);
    double secs = now() - t0;
    if (co->json) {
        struct json j;
        json_init(&j, stdout);
        json_object_begin(&j, NULL);
        json_int(&j, "runs", RUNS);
        json_number(&j, "seconds", secs);
        json_number(&j, "flights_per_s", RUNS / secs);
        json_number(&j, "million_s", 1e6 * secs / RUNS);
        json_number(&j, "p_docked", t.p_docked);
        json_object_end(&j);
    } else {
        printf("Monte Carlo of drop 1 with lateral draws: %.4g flights/s (a million in %.0f s), "
               "p_docked %.4f\n",
               RUNS / secs, 1e6 * secs / RUNS, t.p_docked);
    }
    return 0;
}

static int flight(int argc, char **argv)
{
    struct cli_common co = {0};
    enum { OPT_RTOL = OPT_FIRST_COMMAND_OPTION, OPT_LATERAL };
    static const struct option options[] = {{"rtol", required_argument, NULL, OPT_RTOL},
                                            {"lateral", no_argument, NULL, OPT_LATERAL},
                                            CLI_COMMON_OPTIONS,
                                            {0, 0, 0, 0}};
    int c, code, lateral = 0;
    double rtol = 1e-6;
    cli_options_begin();
    while ((code = cli_next_option(argc, argv, options, &cli_bench_command, &co, &c)) ==
           CLI_OPTION) {
        if (c == OPT_LATERAL)
            lateral = 1;
        else if (cli_tolerance(optarg, &rtol))
            return 2;
    }
    if (code != CLI_DONE)
        return code;
    if (lateral)
        return flight_lateral(&co, rtol);
    struct felds_config cfg;
    struct felds_flight f;
    struct felds_error err;
    felds_error_clear(&err);
    /* the bare coil's force sampled into a table, as a table magnet's flight runs */
    if (felds_config_default(&cfg, &err) || felds_config_set(&cfg, "magnet.model=coil", &err) ||
        felds_config_finish(&cfg, &err) || felds_flight_from_config(&cfg, NULL, &f, &err))
        return cli_report(&err);
    double r = f.radius, t0 = now();
    struct felds_force_table t;
    const struct felds_grid g = felds_grid_default(r, 1e-3);
    const struct felds_table_options o = {FELDS_FORCE_MULTIPOLE, 1e-10, 1, NULL, NULL};
    int st = felds_force_table_make(&t, &f.magnet, 1, &f.probe.sphere, &g, &o, &err);
    double table = now() - t0;
    if (st != FELDS_OK)
        return cli_report(&err);
    f.table = &t;
    /* the launch sits beyond the table's reach: there the force is taken as 0 */
    enum { N = 2000 };
    struct felds_flight_result res;
    long steps = 0;
    t0 = now();
    for (int i = 0; i < N && st == FELDS_OK; i++) {
        st = felds_fly(&f, rtol, NULL, NULL, &res, &err);
        steps += res.steps;
    }
    double secs = now() - t0;
    felds_flight_free(&f);
    felds_force_table_free(&t);
    if (st != FELDS_OK)
        return cli_report(&err);
    if (co.json) {
        struct json j;
        json_init(&j, stdout);
        json_object_begin(&j, NULL);
        json_number(&j, "trajectories_per_s", N / secs);
        json_number(&j, "steps_per_trajectory", (double)steps / N);
        json_number(&j, "rtol", rtol);
        json_number(&j, "impact_speed", res.impact_speed);
        json_number(&j, "table_s", table);
        json_string(&j, "outcome", felds_outcome_name(res.outcome));
        json_object_end(&j);
    } else {
        printf("flight through a force table at rtol %g: %.4g trajectories/s, %.0f steps each "
               "(%s at %.6f m/s); table made in %.2f s\n",
               rtol, N / secs, (double)steps / N, felds_outcome_name(res.outcome),
               res.impact_speed, table);
    }
    return 0;
}

static int fem(int argc, char **argv)
{
    struct cli_common co = {0};
    int code = common_options_only(argc, argv, &co);
    if (code != CLI_DONE)
        return code;
    static struct felds_config cfg;
    static struct felds_fem_model m;
    struct felds_fem_solution s;
    struct felds_error err;
    felds_error_clear(&err);
    if (felds_config_default(&cfg, &err) ||
        felds_config_set(&cfg, "magnet.model=pot-core", &err) ||
        felds_config_finish(&cfg, &err) ||
        felds_fem_model_from_config(&cfg, 0.005, 1e-3, &m, &err) ||
        felds_fem_solve(&m.problem, &s, &err)) {
        felds_fem_model_free(&m);
        return cli_report(&err);
    }
    double force = felds_fem_force(&s);
    if (co.json) {
        struct json j;
        json_init(&j, stdout);
        json_object_begin(&j, NULL);
        json_int(&j, "nodes", s.n_nodes);
        json_int(&j, "newton_iterations", s.newton_iterations);
        json_number(&j, "mesh_s", s.mesh_s);
        json_number(&j, "solve_s", s.solve_s);
        json_number(&j, "force", force);
        json_object_end(&j);
    } else {
        printf("FELDs pot core, probe at 5 mm: %d nodes, %d Newton iterations, mesh %.2f s, "
               "solve %.2f s, force %.4g N\n",
               s.n_nodes, s.newton_iterations, s.mesh_s, s.solve_s, force);
    }
    felds_fem_free(&s);
    felds_fem_model_free(&m);
    return 0;
}

/* ---- start-up -------------------------------------------------------------------------- */

extern char **environ;

/* Runs argv (argv[0] this felds) n times, one after the other: the mean wall-clock seconds
 * from spawn to exit and the largest resident set of any run (KiB); -1 when one fails. */
static int time_process(char *const argv[], int n, double *seconds, long *max_rss_kib)
{
    posix_spawn_file_actions_t quiet;
    posix_spawn_file_actions_init(&quiet);
    posix_spawn_file_actions_addopen(&quiet, 1, "/dev/null", O_WRONLY, 0);
    double t0 = now();
    *max_rss_kib = 0;
    int st = 0;
    for (int i = 0; i < n && st == 0; i++) {
        pid_t pid;
        int status;
        struct rusage ru;
        if (posix_spawn(&pid, "/proc/self/exe", &quiet, NULL, argv, environ) != 0 ||
            wait4(pid, &status, 0, &ru) != pid || !WIFEXITED(status) || WEXITSTATUS(status))
            st = -1;
        else if (ru.ru_maxrss > *max_rss_kib)
            *max_rss_kib = ru.ru_maxrss;
    }
    *seconds = (now() - t0) / n;
    posix_spawn_file_actions_destroy(&quiet);
    return st;
}

static int startup(int argc, char **argv)
{
    struct cli_common co = {0};
    int code = common_options_only(argc, argv, &co);
    if (code != CLI_DONE)
        return code;
    char file[] = "/tmp/felds-bench-XXXXXX";
    int fd = mkstemp(file);
    FILE *f = fd >= 0 ? fdopen(fd, "w") : NULL;
    if (!f || fputs(felds_config_builtin_yaml(), f) < 0 || fclose(f) != 0) {
        fprintf(stderr, "felds: bench startup: cannot write the experiment to %s\n", file);
        unlink(file);
        return 1;
    }
    char *version[] = {"felds", "--version", NULL};
    char *check[] = {"felds", "config", "check", file, NULL};
    char *field[] = {"felds", "field", "--set", "magnet.model=coil", "--at", "0,0,5cm", NULL};
    static const char *const names[3] = {"version", "config_check", "field"};
    char *const *commands[3] = {version, check, field};
    double ms[3];
    long rss[3];
    int st = 0;
    for (int k = 0; k < 3 && st == 0; k++) {
        st = time_process(commands[k], 200, &ms[k], &rss[k]);
        ms[k] *= 1e3;
    }
    unlink(file);
    if (st) {
        fprintf(stderr, "felds: bench startup: a run of felds failed\n");
        return 1;
    }
    if (co.json) {
        struct json j;
        json_init(&j, stdout);
        json_object_begin(&j, NULL);
        for (int k = 0; k < 3; k++) {
            json_object_begin(&j, names[k]);
            json_number(&j, "ms", ms[k]);
            json_number(&j, "max_rss_mib", rss[k] / 1024.0);
            json_object_end(&j);
        }
        json_object_end(&j);
    } else {
        for (int k = 0; k < 3; k++)
            printf("%-13s %.2f ms, %.1f MiB resident at most\n", names[k], ms[k],
                   rss[k] / 1024.0);
    }
    return 0;
}

static int threads(void)
{
#ifdef _OPENMP
    return omp_get_max_threads();
#else
    return 1;
#endif
}

/* The bytes under a folder, and the folder removed, for bench synth's scratch. */
static long long tree_bytes;
static int count_file(const char *path, const struct stat *sb, int type, struct FTW *ftw)
{
    (void)path, (void)ftw;
    if (type == FTW_F)
        tree_bytes += sb->st_size;
    return 0;
}
static int remove_entry(const char *path, const struct stat *sb, int type, struct FTW *ftw)
{
    (void)sb, (void)type, (void)ftw;
    return remove(path);
}

static int synth(int argc, char **argv)
{
    enum { OPT_VIDEO = OPT_FIRST_COMMAND_OPTION };
    static const struct option options[] = {{"video", required_argument, NULL, OPT_VIDEO},
                                            CLI_COMMON_OPTIONS,
                                            {0, 0, 0, 0}};
    struct cli_common co = {0};
    struct felds_synth_options opt;
    felds_synth_options_default(&opt);
    static const char *const videos[] = {"mkv", "mp4", "png"};
    int c, code;
    cli_options_begin();
    while ((code = cli_next_option(argc, argv, options, &cli_bench_command, &co, &c)) ==
           CLI_OPTION) {
        int k = 0;
        while (k < 3 && strcmp(optarg, videos[k]) != 0)
            k++;
        if (k == 3)
            return cli_usage(&cli_bench_command, "--video: mkv, mp4 or png (got '%s')", optarg);
        opt.video = (enum felds_synth_video)k;
    }
    if (code != CLI_DONE)
        return code;
    static struct felds_config cfg;
    if ((code = cli_load_experiment(NULL, "drop1", &co, &cfg)) != 0)
        return code;
    const char *tmpdir = getenv("TMPDIR");
    char dir[FELDS_PATH_MAX];
    snprintf(dir, sizeof dir, "%s/felds-bench-synth-XXXXXX", tmpdir && *tmpdir ? tmpdir : "/tmp");
    if (!mkdtemp(dir)) {
        fprintf(stderr, "felds: bench synth: cannot make a folder in %s\n", dir);
        return 1;
    }
    static struct felds_synth_result res;
    struct felds_error err;
    felds_error_clear(&err);
    double t0 = now();
    int st = felds_synth_drop(&cfg, felds_config_find_drop(&cfg, "drop1"), dir, &opt, &res, &err);
    double seconds = now() - t0;
    tree_bytes = 0;
    nftw(dir, count_file, 16, FTW_PHYS);
    nftw(dir, remove_entry, 16, FTW_DEPTH | FTW_PHYS);
    if (st != FELDS_OK)
        return cli_report(&err);
    long frames = 0;
    double pixels = 0;
    for (int i = 0; i < res.n_cameras; i++) {
        frames += res.camera[i].frames;
        pixels += (double)res.camera[i].frames * cfg.cameras[i].width * cfg.cameras[i].height;
    }
    if (co.json) {
        struct json j;
        json_init(&j, stdout);
        json_object_begin(&j, NULL);
        json_string(&j, "video", videos[opt.video]);
        json_number(&j, "seconds", seconds);
        json_int(&j, "frames", frames);
        json_number(&j, "megapixels_per_s", pixels / seconds / 1e6);
        json_number(&j, "megabytes", tree_bytes / 1e6);
        json_int(&j, "threads", threads());
        json_object_end(&j);
    } else {
        printf("drop 1 recorded whole (%s): %ld frames of %d cameras, %.1f s, %.0f Mpx/s, "
               "%.0f MB, %d threads\n",
               videos[opt.video], frames, res.n_cameras, seconds, pixels / seconds / 1e6,
               tree_bytes / 1e6, threads());
    }
    return 0;
}

/* Half an hour of three load cells at 4950 S/s: a drop (release at 2 s into a 24.85 Hz decay,
 * an impact at 4.3 s, the deceleration at 2000 s) and noise. */
static void long_recording(struct felds_loadcell_recording *rec)
{
    const double rate = 4950, w1 = 2 * FELDS_PI * 24.85, w2 = 2 * FELDS_PI * 30;
    unsigned seed = 11;
    for (long i = 0; i < rec->n; i++) {
        double t = rec->t[i] = i / rate;
        for (int k = 0; k < rec->channels; k++) {
            double f = t < 2 ? 8.8 : 8.8 * exp(-8 * (t - 2)) * cos(w1 * (t - 2));
            if (t >= 4.3)
                f += 3 * exp(-4 * (t - 4.3)) * sin(w2 * (t - 4.3));
            if (t >= 2000)
                f = 29.4;
            seed = seed * 1664525u + 1013904223u;
            rec->v[i * rec->channels + k] = f + 0.01 * ((seed >> 8) / 16777216.0 - 0.5);
        }
    }
}

static int loadcell(int argc, char **argv)
{
    struct cli_common co = {0};
    int code = common_options_only(argc, argv, &co);
    if (code != CLI_DONE)
        return code;
    struct felds_loadcell_recording rec = {.channels = 3, .n = 10000000};
    rec.t = malloc(sizeof(double) * (size_t)rec.n);
    rec.v = malloc(sizeof(double) * (size_t)rec.n * rec.channels);
    if (!rec.t || !rec.v) {
        felds_loadcell_recording_free(&rec);
        fprintf(stderr, "felds: bench loadcell: out of memory\n");
        return 1;
    }
    for (int k = 0; k < rec.channels; k++)
        strcpy(rec.unit[k], "N");
    long_recording(&rec);
    struct felds_loadcell_analysis a;
    struct felds_error err;
    felds_error_clear(&err);
    double t0 = now();
    int st = felds_loadcell_analyse(&rec, NULL, &a, &err);
    double seconds = now() - t0;
    felds_loadcell_recording_free(&rec);
    if (st != FELDS_OK)
        return cli_report(&err);
    int all = a.release.found && a.impact.found && a.deceleration.found;
    if (co.json) {
        struct json j;
        json_init(&j, stdout);
        json_object_begin(&j, NULL);
        json_int(&j, "samples", 10000000);
        json_int(&j, "channels", 3);
        json_number(&j, "seconds", seconds);
        json_number(&j, "samples_per_s", 1e7 / seconds);
        json_bool(&j, "events_found", all);
        json_object_end(&j);
    } else {
        printf("10^7 samples of 3 cells (half an hour at 4950 S/s) analysed in %.3f s on one core "
               "(%.3g samples/s); events %s\n",
               seconds, 1e7 / seconds, all ? "found" : "NOT all found");
    }
    felds_loadcell_analysis_free(&a);
    return 0;
}

/* Frames of the built-in Photron 1 (512 x 512) with the probe rising through its view at
 * 0.3 m/s, rendered into memory first, and the same frames blurred by a Gaussian of
 * TRACK_BLUR px (an optics' or a compression's softness); then the whole-frame search and
 * the tracker on each set, one core, reading and decoding left out. */
enum { TRACK_FRAMES = 200, TRACK_ROWS = 41 };
#define TRACK_BLUR 1.5

/* The frames blurred by a separable Gaussian of sigma px, the edges held. */
static void blur_frames(const unsigned char *in, unsigned char *out, int w, int h, int frames,
                        double sigma)
{
    int reach = (int)ceil(3 * sigma);
    double k[64], sum = 0;
    for (int i = -reach; i <= reach; i++)
        sum += k[i + reach] = exp(-0.5 * i * i / (sigma * sigma));
    float *tmp = malloc(sizeof *tmp * (size_t)w * h);
    for (int f = 0; tmp && f < frames; f++) {
        const unsigned char *src = in + (size_t)f * w * h;
        unsigned char *dst = out + (size_t)f * w * h;
        for (int y = 0; y < h; y++)
            for (int x = 0; x < w; x++) {
                double v = 0;
                for (int i = -reach; i <= reach; i++) {
                    int xi = x + i < 0 ? 0 : x + i >= w ? w - 1 : x + i;
                    v += k[i + reach] * src[(size_t)y * w + xi];
                }
                tmp[(size_t)y * w + x] = (float)(v / sum);
            }
        for (int y = 0; y < h; y++)
            for (int x = 0; x < w; x++) {
                double v = 0;
                for (int i = -reach; i <= reach; i++) {
                    int yi = y + i < 0 ? 0 : y + i >= h ? h - 1 : y + i;
                    v += k[i + reach] * tmp[(size_t)yi * w + x];
                }
                dst[(size_t)y * w + x] = (unsigned char)lround(v / sum);
            }
    }
    free(tmp);
}

struct track_timing {
    double fps_whole, fps_tracked;
    int found_whole, found_tracked;
};

/* The whole-frame search and the tracker over the frames, timed. */
static int time_track(const unsigned char *frames, const struct felds_camera_spec *cam,
                      struct track_timing *out, struct felds_error *err)
{
    size_t size = (size_t)cam->width * cam->height;
    struct felds_detect_options opt;
    felds_detect_options_default(&opt);
    opt.r_min = 20, opt.r_max = 80;
    struct felds_circle c;
    memset(out, 0, sizeof *out);
    double t0 = now();
    for (int k = 0; k < TRACK_FRAMES; k++) {
        int got = felds_detect_circle(frames + size * k, cam->width, cam->height, &opt, &c, err);
        if (got < 0)
            return got;
        out->found_whole += got;
    }
    out->fps_whole = TRACK_FRAMES / (now() - t0);
    struct felds_tracker tr;
    felds_tracker_init(&tr, &opt);
    t0 = now();
    for (int k = 0; k < TRACK_FRAMES; k++) {
        int got = felds_tracker_frame(&tr, frames + size * k, cam->width, cam->height,
                                      k / cam->fps, &c, err);
        if (got < 0)
            return got;
        out->found_tracked += got;
    }
    out->fps_tracked = TRACK_FRAMES / (now() - t0);
    return FELDS_OK;
}

static int track(int argc, char **argv)
{
    struct cli_common co = {0};
    int code = common_options_only(argc, argv, &co);
    if (code != CLI_DONE)
        return code;
    static struct felds_config cfg;
    if ((code = cli_load_experiment(NULL, NULL, &co, &cfg)) != 0)
        return code;
    struct felds_error err;
    felds_error_clear(&err);
    struct felds_camera_spec cam;
    if (felds_camera_from_config(&cfg, 0, &cam, &err) != FELDS_OK)
        return cli_report(&err);
    static double rows[TRACK_ROWS][FELDS_TRAJECTORY_COLUMNS];
    for (int i = 0; i < TRACK_ROWS; i++) {
        double t = 0.005 * i;
        rows[i][0] = t, rows[i][1] = 0.003, rows[i][3] = 0.12 - 0.3 * t, rows[i][6] = -0.3;
    }
    struct felds_trajectory path = {.dt = 0.005, .n = TRACK_ROWS, .cap = TRACK_ROWS,
                                    .rows = &rows[0][0]};
    struct felds_scene scene = {.path = &path, .probe_radius = cfg.probe.radius,
                                .face_radius = felds_flight_face_radius(&cfg),
                                .magnet_length = 0.03, .seed = 1};
    cam.start = 0;
    size_t size = (size_t)cam.width * cam.height;
    unsigned char *frames = malloc(size * TRACK_FRAMES), *blurred = malloc(size * TRACK_FRAMES);
    struct felds_render_view *view = NULL;
    int st = frames && blurred ? felds_render_view_create(&cam, &scene, &view, &err)
                               : felds_error_set(&err, FELDS_ERR_NOMEM, "out of memory");
    for (int k = 0; st == FELDS_OK && k < TRACK_FRAMES; k++)
        st = felds_render_frame(view, &scene, 0, k, frames + size * k, &err);
    felds_render_view_free(view);
    struct track_timing sharp, soft;
    if (st == FELDS_OK) {
        blur_frames(frames, blurred, cam.width, cam.height, TRACK_FRAMES, TRACK_BLUR);
        st = time_track(frames, &cam, &sharp, &err);
    }
    if (st == FELDS_OK)
        st = time_track(blurred, &cam, &soft, &err);
    free(frames), free(blurred);
    if (st != FELDS_OK)
        return cli_report(&err);
    if (co.json) {
        struct json j;
        json_init(&j, stdout);
        json_object_begin(&j, NULL);
        json_int(&j, "frames", TRACK_FRAMES);
        json_int(&j, "width", cam.width);
        json_int(&j, "height", cam.height);
        json_number(&j, "fps_full_frame", sharp.fps_whole);
        json_number(&j, "fps_tracking", sharp.fps_tracked);
        json_int(&j, "found_full_frame", sharp.found_whole);
        json_int(&j, "found_tracking", sharp.found_tracked);
        json_object_begin(&j, "blurred");
        json_number(&j, "sigma_px", TRACK_BLUR);
        json_number(&j, "fps_full_frame", soft.fps_whole);
        json_number(&j, "fps_tracking", soft.fps_tracked);
        json_int(&j, "found_full_frame", soft.found_whole);
        json_int(&j, "found_tracking", soft.found_tracked);
        json_object_end(&j);
        json_object_end(&j);
    } else {
        printf("%d frames of %d x %d, radii 20-80 px, one core:\n", TRACK_FRAMES, cam.width,
               cam.height);
        const struct track_timing *t[2] = {&sharp, &soft};
        for (int i = 0; i < 2; i++)
            printf("  %-22s whole frame %5.0f frames/s (probe in %d), tracked %5.0f frames/s "
                   "(in %d)\n", i ? "blurred (sigma 1.5 px):" : "as rendered:", t[i]->fps_whole,
                   t[i]->found_whole, t[i]->fps_tracked, t[i]->found_tracked);
    }
    return 0;
}

/* The FELDs study of docs/design-optimiser.md: six keys of an air coil and the launcher
 * under the thesis's limits, every table made afresh as on a first run. */
static int design(int argc, char **argv)
{
    struct cli_common co = {0};
    enum { OPT_RUNS = OPT_FIRST_COMMAND_OPTION };
    static const struct option options[] = {{"runs", required_argument, NULL, OPT_RUNS},
                                            CLI_COMMON_OPTIONS,
                                            {0, 0, 0, 0}};
    int c, code, runs = 10000;
    cli_options_begin();
    while ((code = cli_next_option(argc, argv, options, &cli_bench_command, &co, &c)) ==
           CLI_OPTION)
        if (cli_count("runs", optarg, &runs))
            return 2;
    if (code != CLI_DONE)
        return code;
    static const char *const keys[] = {
        "magnet.coil.r_inner=20mm:60mm",   "magnet.coil.r_outer=30mm:100mm",
        "magnet.coil.turns=200:3000",      "magnet.coil.wire_diameter=0.3mm:1.5mm",
        "gun.distance=25cm:45cm",          "gun.compression=10mm:40mm"};
    static const char *const dists[] = {
        "tether.friction=uniform:0.003:0.015", "tether.friction_time=uniform:0.3:4",
        "gun.lateral_velocity_ratio=uniform:0.10:0.15", "gun.misalignment=normal:0:0.02"};
    static const char *const limits[] = {"magnet.power<=13W", "magnet.mass<=2.25kg"};
    static struct felds_config cfg;
    struct felds_design_problem p;
    struct felds_error err;
    felds_error_clear(&err);
    felds_design_problem_default(&p);
    p.dispersion.runs = runs, p.starts = 2;
    int st = felds_cache_set_dir(NULL, &err);
    if (st == FELDS_OK)
        st = felds_config_default(&cfg, &err);
    if (st == FELDS_OK)
        st = felds_config_set(&cfg, "magnet.model=coil", &err);
    for (int i = 0; st == FELDS_OK && i < 6; i++)
        st = felds_design_variable_parse(keys[i], &p.vars[p.nvars++], &err);
    for (int i = 0; st == FELDS_OK && i < 4; i++)
        st = felds_study_axis_parse(dists[i], 1, &p.dispersion.axes[p.dispersion.naxes++], &err);
    for (int i = 0; st == FELDS_OK && i < 2; i++)
        st = felds_design_constraint_parse(limits[i], &p.constraints[p.nconstraints++], &err);
    struct felds_design_result r = {0};
    double t0 = now();
    if (st == FELDS_OK)
        st = felds_design_optimise(&cfg, &p, NULL, NULL, &r, &err);
    double seconds = now() - t0;
    if (st != FELDS_OK) {
        felds_design_result_free(&r);
        return cli_report(&err);
    }
    double best = r.found ? r.best.figure[FELDS_FIGURE_P_DOCKED] : NAN;
    if (co.json) {
        struct json j;
        json_init(&j, stdout);
        json_object_begin(&j, NULL);
        json_int(&j, "keys", p.nvars);
        json_int(&j, "runs", runs);
        json_int(&j, "candidates", r.nhistory);
        json_number(&j, "seconds", seconds);
        json_number(&j, "s_per_candidate", seconds / r.nhistory);
        json_number(&j, "p_docked", best);
        json_number(&j, "fresh", r.p_fresh);
        json_object_end(&j);
    } else {
        printf("a six-key design, %d runs a candidate: %d candidates in %.0f s (%.2f s each); "
               "best p_docked %.4f, %.4f on fresh draws\n",
               runs, r.nhistory, seconds, seconds / r.nhistory, best, r.p_fresh);
    }
    felds_design_result_free(&r);
    return 0;
}

static int run(int argc, char **argv)
{
    static const struct cli_subcommand subs[] = {{"field", field},     {"flight", flight},
                                                 {"fem", fem},         {"startup", startup},
                                                 {"synth", synth},     {"loadcell", loadcell},
                                                 {"track", track},     {"design", design}};
    return cli_dispatch(&cli_bench_command, subs, 8, argc, argv);
}
