#define _POSIX_C_SOURCE 200809L
/* felds CLI — `felds table make|import`: force tables for the flight simulation. */
#include "cli.h"
#include "json.h"
#include "felds/fem.h"
#include "progress.h"

#include <math.h>
#include <stdio.h>
#include <string.h>
#include <time.h>

static int run(int argc, char **argv);

static const char help_text[] =
    "usage: felds table make [FILE] [--x-range X0:X1] [--z-range Z0:Z1] [--step S]\n"
    "                        [--model multipole|dipole] [--tolerance T] [--threads N]\n"
    "                        [--mesh M] --out TABLE.csv [--json]\n"
    "       felds table import (TABLE.csv | --matrices X,Y,FX,FY) [--length-unit U]\n"
    "                        [--force-unit U] [--scale K] --out TABLE.csv [--json]\n\n"
    "make    samples the force on the experiment's probe (FILE, default the built-in one) in\n"
    "        the plane through the magnet's axis: x lateral, z along the axis, pole face at\n"
    "        z = 0. Default: x from -50 mm to 50 mm and z from R + 1 mm to R + 101 mm (R the\n"
    "        probe radius) at 1 mm, the thesis's 10 cm x 10 cm grid. The exact multipole\n"
    "        force by default; a grid point where the sphere would reach the winding is\n"
    "        refused (exit 2). A pot-core magnet (magnet.model: pot-core) goes through the\n"
    "        FEM: its own field map acting on the sphere's multipole response, each row\n"
    "        scaled by the ratio of the FEM force with the probe in place to that on the\n"
    "        axis (10 FEM solves, reported; --mesh coarse|normal|fine or a size). docs/fem.md\n"
    "import  reads a table made elsewhere: a long CSV whose header names x, z, fx and fz\n"
    "        with units (x_mm, fz_N, ...), or the thesis's MATLAB/ANSYS layout of four\n"
    "        matrices (X along the axis, Y lateral, FX, FY), checks that it is a complete\n"
    "        regular grid, applies --scale (the thesis's +33 %: 1.33) and writes felds' CSV.\n\n"
    "options:\n"
    "  --x-range X0:X1, --z-range Z0:Z1, --step S   the grid (lengths take units)\n"
    "  --model multipole|dipole   force model (default multipole)\n"
    "  --tolerance T              bound on the first neglected multipole term (default 1e-10)\n"
    "  --threads N                OpenMP threads (default: all cores); results do not depend\n"
    "                             on it\n"
    "  --matrices X,Y,FX,FY       the four matrix files\n"
    "  --length-unit U, --force-unit U   units of the matrices (default m and N)\n"
    "  --scale K                  multiply every force by K on import\n"
    "  --out TABLE.csv            the table written: x_m,z_m,fx_N,fz_N[,truncation]\n"
    "  --json                     print one JSON object with the grid and timings\n"
    "Outside a table's rectangle felds takes the force as 0 (docs/force-tables.md).\n";

const struct cli_command cli_table_command = {"table", run, "make or import force tables",
                                              help_text};

enum {
    OPT_XR = OPT_FIRST_COMMAND_OPTION,
    OPT_ZR,
    OPT_STEP,
    OPT_MODEL,
    OPT_TOL,
    OPT_THREADS,
    OPT_MESH,
    OPT_MATRICES,
    OPT_LUNIT,
    OPT_FUNIT,
    OPT_SCALE
};

struct table_args {
    struct cli_common co;
    const char *file, *xr, *zr, *step, *model, *tol, *threads, *matrices, *lunit, *funit, *scale,
        *mesh;
};

static int parse(int argc, char **argv, struct table_args *a)
{
    static const struct option options[] = {{"x-range", required_argument, NULL, OPT_XR},
                                            {"z-range", required_argument, NULL, OPT_ZR},
                                            {"step", required_argument, NULL, OPT_STEP},
                                            {"model", required_argument, NULL, OPT_MODEL},
                                            {"tolerance", required_argument, NULL, OPT_TOL},
                                            {"threads", required_argument, NULL, OPT_THREADS},
                                            {"mesh", required_argument, NULL, OPT_MESH},
                                            {"matrices", required_argument, NULL, OPT_MATRICES},
                                            {"length-unit", required_argument, NULL, OPT_LUNIT},
                                            {"force-unit", required_argument, NULL, OPT_FUNIT},
                                            {"scale", required_argument, NULL, OPT_SCALE},
                                            CLI_COMMON_OPTIONS,
                                            {0, 0, 0, 0}};
    const char **slot[] = {&a->xr,      &a->zr,   &a->step,     &a->model, &a->tol,
                           &a->threads, &a->mesh, &a->matrices, &a->lunit, &a->funit,
                           &a->scale};
    int c, code;
    cli_options_begin();
    while ((code = cli_next_option(argc, argv, options, &cli_table_command, &a->co, &c)) ==
           CLI_OPTION)
        *slot[c - OPT_XR] = optarg;
    if (code != CLI_DONE)
        return code;
    if (cli_experiment_argument(&cli_table_command, argc, argv, &a->file))
        return 2;
    if (!a->co.out_dir)
        return cli_usage(&cli_table_command, "--out TABLE.csv is required");
    return -1;
}

static int parse_range(const char *name, const char *text, double *lo, double *hi)
{
    char buf[128];
    snprintf(buf, sizeof buf, "%s", text);
    char *colon = strchr(buf, ':');
    if (!colon) {
        fprintf(stderr, "felds: error: --%s: expected LO:HI, got '%s'\n", name, text);
        return 2;
    }
    *colon = '\0';
    if (cli_quantity(name, buf, "m", lo) || cli_quantity(name, colon + 1, "m", hi))
        return 2;
    if (!(*hi > *lo)) {
        fprintf(stderr, "felds: error: --%s: HI must be > LO\n", name);
        return 2;
    }
    return 0;
}

static double seconds_since(const struct timespec *t0)
{
    struct timespec t1;
    clock_gettime(CLOCK_MONOTONIC, &t1);
    return (double)(t1.tv_sec - t0->tv_sec) + 1e-9 * (double)(t1.tv_nsec - t0->tv_nsec);
}

static void show_progress(double fraction, void *user)
{
    progress_update(user, fraction);
}

/* The pot core's check on the axis: FEM with the probe against the combined method. */
static void axis_json(struct json *j, const struct felds_fem_axis_check *axis)
{
    json_array_begin(j, "axis_checks");
    for (int k = 0; k < FELDS_FEM_AXIS_CHECKS; k++) {
        json_object_begin(j, NULL);
        json_number(j, "gap", axis[k].gap);
        json_number(j, "fem", axis[k].fem);
        json_number(j, "combined", axis[k].combined);
        json_number(j, "ratio", axis[k].fem / axis[k].combined);
        json_object_end(j);
    }
    json_array_end(j);
}

static void report(const struct table_args *a, const struct felds_force_table *t, double secs,
                   const struct felds_fem_axis_check *axis)
{
    double fmax = 0, edge = 0, tmax = 0;
    for (int iz = 0; iz < t->nz; iz++)
        for (int ix = 0; ix < t->nx; ix++) {
            size_t k = (size_t)iz * t->nx + ix;
            double f = hypot(t->fx[k], t->fz[k]) * t->scale;
            fmax = fmax > f ? fmax : f;
            if (ix == 0 || iz == 0 || ix == t->nx - 1 || iz == t->nz - 1)
                edge = edge > f ? edge : f;
            if (t->truncation && t->truncation[k] > tmax)
                tmax = t->truncation[k];
        }
    if (a->co.json) {
        struct json j;
        json_init(&j, stdout);
        json_object_begin(&j, NULL);
        json_string(&j, "file", a->co.out_dir);
        json_int(&j, "nx", t->nx);
        json_int(&j, "nz", t->nz);
        json_numbers(&j, "x_range", (double[]){t->x0, t->x1}, 2);
        json_numbers(&j, "z_range", (double[]){t->z0, t->z1}, 2);
        json_bool(&j, "axisymmetric", t->axisymmetric);
        json_number(&j, "max_force", fmax);
        json_number(&j, "max_edge_force", edge);
        if (t->truncation)
            json_number(&j, "max_truncation", tmax);
        json_number(&j, "seconds", secs);
        if (axis)
            axis_json(&j, axis);
        json_object_end(&j);
        return;
    }
    for (int k = 0; axis && k < FELDS_FEM_AXIS_CHECKS; k++)
        printf("on the axis at %6.2f mm: FEM %.5g N, field map + multipole %.5g N, ratio %.4f\n",
               1e3 * axis[k].gap, axis[k].fem, axis[k].combined, axis[k].fem / axis[k].combined);
    printf("%s: %d x %d points, x %.4g..%.4g m, z %.4g..%.4g m%s\n", a->co.out_dir, t->nx, t->nz,
           t->x0, t->x1, t->z0, t->z1, t->axisymmetric ? " (axisymmetric)" : "");
    printf("largest force %.4g N; on the table's edge %.3g N (%.2g %% of it: beyond the edge "
           "felds takes 0)\n",
           fmax, edge, fmax > 0 ? 100 * edge / fmax : 0);
    if (t->truncation)
        printf("multipole series truncated at <= %.2g relative; %.3f s\n", tmax, secs);
}

static int make(int argc, char **argv)
{
    struct table_args a = {0};
    int code = parse(argc, argv, &a);
    if (code >= 0)
        return code;
    struct felds_config cfg;
    if ((code = cli_load_experiment(a.file, NULL, &a.co, &cfg)) != 0)
        return code;
    struct felds_error err;
    felds_error_clear(&err);
    const struct felds_magnet_type *type = felds_magnet_type_of(&cfg);
    if (!type->make_table)
        return cli_usage(&cli_table_command, "a magnet.model: %s magnet's table is imported "
                                             "(felds table import), not made", type->name);
    struct felds_sphere sphere;
    if (felds_sphere_from_config(&cfg, &sphere, &err) != FELDS_OK)
        return cli_report(&err);
    const int fem = cfg.magnet.model == FELDS_MAGNET_POT_CORE;
    double r = sphere.radius, x0 = -0.05, x1 = 0.05, z0 = r + 0.001, z1 = r + 0.101, step = 0.001;
    double tol = 1e-10, element_size = 1e-3;
    int threads = 0;
    enum felds_force_model model = FELDS_FORCE_MULTIPOLE;
    if ((a.xr && parse_range("x-range", a.xr, &x0, &x1)) ||
        (a.zr && parse_range("z-range", a.zr, &z0, &z1)) ||
        (a.step && cli_quantity("step", a.step, "m", &step)) ||
        (a.tol && cli_quantity("tolerance", a.tol, "", &tol)) ||
        (a.threads && cli_count("threads", a.threads, &threads)) ||
        (a.mesh && cli_mesh_size(a.mesh, &element_size)))
        return 2;
    if (a.model && strcmp(a.model, "dipole") == 0)
        model = FELDS_FORCE_DIPOLE;
    else if (a.model && strcmp(a.model, "multipole") != 0)
        return cli_usage(&cli_table_command, "--model must be multipole or dipole");
    if (!(step > 0) || !(tol > 0 && tol < 1))
        return cli_usage(&cli_table_command, "--step must be > 0 and --tolerance in (0, 1)");
    const struct felds_grid g = felds_grid_step(x0, x1, z0, z1, step);
    struct progress pg;
    const struct felds_table_options o = {model, tol, threads, show_progress, &pg};
    struct felds_force_table t;
    struct timespec t0;
    progress_start(&pg, "table", a.co.quiet || a.co.json);
    clock_gettime(CLOCK_MONOTONIC, &t0);
    struct felds_fem_axis_check axis[FELDS_FEM_AXIS_CHECKS];
    int st = type->make_table(&cfg, &g, &o, element_size, &t, axis, &err);
    progress_finish(&pg);
    if (st != FELDS_OK)
        return cli_report(&err);
    double secs = seconds_since(&t0);
    st = felds_force_table_write_csv(&t, a.co.out_dir, &err);
    if (st == FELDS_OK)
        report(&a, &t, secs, fem ? axis : NULL);
    felds_force_table_free(&t);
    return st == FELDS_OK ? 0 : cli_report(&err);
}

static int import(int argc, char **argv)
{
    struct table_args a = {0};
    int code = parse(argc, argv, &a);
    if (code >= 0)
        return code;
    if (!a.file == !a.matrices)
        return cli_usage(&cli_table_command, "give a table CSV or --matrices X,Y,FX,FY");
    double lu = 1, fu = 1, scale = 1;
    char lbuf[64], fbuf[64]; /* "mm" means "1 mm" */
    snprintf(lbuf, sizeof lbuf, "1 %s", a.lunit ? a.lunit : "m");
    snprintf(fbuf, sizeof fbuf, "1 %s", a.funit ? a.funit : "N");
    if (cli_quantity("length-unit", lbuf, "m", &lu) || cli_quantity("force-unit", fbuf, "N", &fu) ||
        (a.scale && cli_quantity("scale", a.scale, "", &scale)))
        return 2;
    struct felds_force_table t;
    struct felds_error err;
    felds_error_clear(&err);
    int st;
    if (a.matrices) {
        char buf[4 * FELDS_PATH_MAX], *paths[4], *save = NULL;
        snprintf(buf, sizeof buf, "%s", a.matrices);
        int n = 0;
        for (char *p = strtok_r(buf, ",", &save); p && n < 5; p = strtok_r(NULL, ",", &save))
            if (n < 4)
                paths[n++] = p;
            else
                n++;
        if (n != 4)
            return cli_usage(&cli_table_command, "--matrices needs four files X,Y,FX,FY");
        st = felds_force_table_read_matrices(&t, (const char *const *)paths, lu, fu, &err);
    } else {
        st = felds_force_table_read_csv(&t, a.file, &err);
    }
    if (st != FELDS_OK)
        return cli_report(&err);
    for (size_t k = 0; k < (size_t)t.nx * t.nz; k++)
        t.fx[k] *= scale, t.fz[k] *= scale;
    st = felds_force_table_write_csv(&t, a.co.out_dir, &err);
    if (st == FELDS_OK)
        report(&a, &t, 0, NULL);
    felds_force_table_free(&t);
    return st == FELDS_OK ? 0 : cli_report(&err);
}

static int run(int argc, char **argv)
{
    static const struct cli_subcommand subs[] = {{"make", make}, {"import", import}};
    return cli_dispatch(&cli_table_command, subs, 2, argc, argv);
}
