/* felds CLI — `felds fem field|force`: the pot-core (or bare-coil) magnet by the axisymmetric
 * FEM, its field anywhere and the axial force on the probe against the gap. */
#define _POSIX_C_SOURCE 200809L
#include "cli.h"
#include "json.h"
#include "points.h"
#include "felds/constants.h"
#include "felds/fem.h"
#include "felds/output.h"
#include "felds/plot.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static int run(int argc, char **argv);

static const char help_text[] =
    "usage: felds fem field [FILE] [--at X,Y,Z ...] [--mesh M] [--out DIR] [--json]\n"
    "       felds fem field [FILE] --points FILE.csv [--out FILE.csv] [--mesh M] [--json]\n"
    "       felds fem force [FILE] --gap G [--gap ...] [--mesh M] [--out DIR] [--json]\n\n"
    "The magnet of FILE (default the built-in experiment; magnet.model pot-core or coil) by\n"
    "the axisymmetric finite-element solver: second-order triangles, nonlinear iron by\n"
    "Newton's method, an open boundary. docs/fem.md.\n"
    "field  B of the magnet alone at each point (lengths take units, e.g. 0,0,10mm).\n"
    "       JSON {points:[{at:[x,y,z], B:[Bx,By,Bz]}], nodes, newton_iterations,\n"
    "       iron_mass, copper_mass}. --out DIR draws fem_map.png (|B| and flux lines, as\n"
    "       Fig. 6.2) and fem_axis.png (B and mu0 H along the axis, as Fig. 6.1), with\n"
    "       fem_map.csv and fem_axis.csv. --points FILE.csv (- for stdin) takes many points\n"
    "       as felds field does; with --out FILE.csv they go to a CSV x_m,y_m,z_m,bx_T,by_T,\n"
    "       bz_T (17 digits) and --json prints {points, file, nodes, newton_iterations}.\n"
    "force  the axial force on the probe (a sphere on the axis) with its surface G from the\n"
    "       face, one solve per gap; Fz < 0 is attraction. JSON {points:[{gap, F:[0,0,Fz],\n"
    "       nodes, newton_iterations}], iron_mass, copper_mass}. --out DIR draws the\n"
    "       force-gap curve fem_force.png with fem_force.csv.\n"
    "  --mesh M   coarse (2 mm elements near the magnet), normal (1 mm, the default), fine\n"
    "             (0.5 mm), or an element size; the gap is always resolved finer\n";

const struct cli_command cli_fem_command = {"fem", run, "iron-core magnet by FEM: field, forces",
                                            help_text};

enum { OPT_AT = OPT_FIRST_COMMAND_OPTION, OPT_GAP, OPT_MESH, OPT_POINTS, MAX_POINTS = 256 };

struct request {
    struct cli_common co;
    const char *file;
    double element_size;
    int n;
    double v[MAX_POINTS][3]; /* field: x, y, z; force: the gap */
    const char *points;      /* field: --points FILE, read into `many` (nmany of them) */
    double (*many)[3];
    int nmany;
};

static int parse_point(const char *text, double p[3])
{
    char buf[256];
    snprintf(buf, sizeof buf, "%s", text);
    char *save = NULL, *part = strtok_r(buf, ",", &save);
    for (int k = 0; k < 3; k++, part = strtok_r(NULL, ",", &save))
        if (!part || cli_quantity("at", part, "m", &p[k]))
            return part ? 2 : cli_usage(&cli_fem_command, "--at takes X,Y,Z, got '%s'", text);
    if (part)
        return cli_usage(&cli_fem_command, "--at takes X,Y,Z, got '%s'", text);
    return 0;
}

static int parse(int argc, char **argv, int field, struct request *q)
{
    static const struct option options[] = {{"at", required_argument, NULL, OPT_AT},
                                            {"gap", required_argument, NULL, OPT_GAP},
                                            {"mesh", required_argument, NULL, OPT_MESH},
                                            {"points", required_argument, NULL, OPT_POINTS},
                                            CLI_COMMON_OPTIONS,
                                            {0, 0, 0, 0}};
    int c, code;
    q->element_size = 1e-3;
    cli_options_begin();
    while ((code = cli_next_option(argc, argv, options, &cli_fem_command, &q->co, &c)) ==
           CLI_OPTION) {
        if (c == OPT_MESH) {
            if ((code = cli_mesh_size(optarg, &q->element_size)) != 0)
                return code;
            continue;
        }
        if (c == OPT_POINTS && !field)
            return cli_usage(&cli_fem_command,
                             "option '--points' does not go with felds fem force");
        if (c == OPT_POINTS) {
            q->points = optarg;
            continue;
        }
        if ((c == OPT_AT) != field)
            return cli_usage(&cli_fem_command, "option '--%s' does not go with felds fem %s",
                             c == OPT_AT ? "at" : "gap", field ? "field" : "force");
        if (q->n == MAX_POINTS)
            return cli_usage(&cli_fem_command, "at most %d points", MAX_POINTS);
        if (field ? parse_point(optarg, q->v[q->n]) : cli_quantity("gap", optarg, "m", q->v[q->n]))
            return 2;
        if (!field && !(q->v[q->n][0] > 0))
            return cli_usage(&cli_fem_command, "--gap must be > 0");
        q->n++;
    }
    if (code != CLI_DONE)
        return code;
    if (cli_experiment_argument(&cli_fem_command, argc, argv, &q->file))
        return 2;
    if (q->points && q->n > 0)
        return cli_usage(&cli_fem_command, "give --at or --points, not both");
    if (q->points && (code = cli_read_points(q->points, &q->many, &q->nmany)) != 0)
        return code;
    if (q->n == 0 && !q->points && !(field && q->co.out_dir))
        return cli_usage(&cli_fem_command, field ? "give --at, --points or --out" : "give --gap");
    return -1;
}

/* The experiment, checked for the FEM (a coil or pot-core magnet; a sphere when `probe`). */
static int experiment(const struct request *q, int probe, struct felds_config *cfg)
{
    int code = cli_load_experiment(q->file, NULL, &q->co, cfg);
    if (code != 0)
        return code;
    if (cfg->magnet.model != FELDS_MAGNET_POT_CORE && cfg->magnet.model != FELDS_MAGNET_COIL)
        return cli_usage(&cli_fem_command, "magnet.model must be pot-core or coil");
    if (probe && cfg->probe.model != FELDS_PROBE_SPHERE)
        return cli_usage(&cli_fem_command, "the probe must be a sphere (probe.model: sphere)");
    return 0;
}

static void masses_json(struct json *j, double iron, double copper)
{
    json_number(j, "iron_mass", iron);
    json_number(j, "copper_mass", copper);
}

/* The |B| map with flux lines over the magnet and the space in front of it (1 mm grid). */
static int map_figure(const struct felds_fem_solution *s, const char *dir,
                      const char *format, struct felds_error *err)
{
    struct felds_field_map m;
    int st = felds_fem_field_map(s, &m, err);
    if (st != FELDS_OK)
        return st;
    char csv[FELDS_PATH_MAX], png[FELDS_PATH_MAX], name[32];
    snprintf(name, sizeof name, "fem_map.%s", format);
    if (st == FELDS_OK && !(st = felds_output_join(csv, sizeof csv, dir, "fem_map.csv", err)) &&
        !(st = felds_output_join(png, sizeof png, dir, name, err))) {
        static const char *const cols[] = {"x_m", "z_m", "bx_T", "bz_T", "b_T"};
        struct felds_plot_map map = {.title = "FEM: |B| and flux lines (the magnet alone)",
                                     .xlabel = "x (mm)",
                                     .zlabel = "z (mm), pole face at 0",
                                     .colour_label = "|B| (T)",
                                     .nx = m.nx,
                                     .nz = m.nz,
                                     .x0 = 1e3 * m.x0,
                                     .x1 = 1e3 * (m.x0 + (m.nx - 1) * m.step),
                                     .z0 = 1e3 * m.z0,
                                     .z1 = 1e3 * (m.z0 + (m.nz - 1) * m.step),
                                     .values = m.b,
                                     .log_colour = 1,
                                     .lines = m.psi,
                                     .nlevels = 24};
        if (!(st = felds_csv_write(csv, cols, 5, m.nx * m.nz, m.table, err)))
            st = felds_plot_map_write(&map, png, err);
    }
    felds_field_map_free(&m);
    return st;
}

/* B_z and mu0 H_z along the axis, through the core and out to 10 cm. */
static int axis_figure(const struct felds_fem_solution *s, const char *dir,
                      const char *format, struct felds_error *err)
{
    enum { N = 1001 };
    static double z[N], bz[N], mh[N], rows[N][3];
    int st = felds_fem_axis_profile(s, N, rows, err);
    for (int k = 0; st == FELDS_OK && k < N; k++) /* the figure in mm and mT */
        z[k] = 1e3 * rows[k][0], bz[k] = 1e3 * rows[k][1], mh[k] = 1e3 * FELDS_MU0 * rows[k][2];
    char csv[FELDS_PATH_MAX], png[FELDS_PATH_MAX], name[32];
    snprintf(name, sizeof name, "fem_axis.%s", format);
    if (st == FELDS_OK && !(st = felds_output_join(csv, sizeof csv, dir, "fem_axis.csv", err)) &&
        !(st = felds_output_join(png, sizeof png, dir, name, err))) {
        static const char *const cols[] = {"z_m", "bz_T", "hz_A_m"};
        const struct felds_plot_series series[] = {{z, bz, N, "B_z", 0},
                                                   {z, mh, N, "mu0 H_z", 1}};
        const double face = 0;
        const struct felds_plot plot = {.title = "FEM: along the axis (H vanishes in the iron)",
                                        .xlabel = "z (mm), pole face at 0",
                                        .ylabel = "B_z, mu0 H_z (mT)",
                                        .series = series,
                                        .nseries = 2,
                                        .markers = &face,
                                        .nmarkers = 1};
        if (!(st = felds_csv_write(csv, cols, 3, N, &rows[0][0], err)))
            st = felds_plot_write(&plot, png, err);
    }
    return st;
}

int cli_fem_figures(const struct felds_fem_solution *s, const char *dir, const char *format,
                    struct felds_error *err)
{
    int st = felds_output_mkdir(dir, err);
    if (st == FELDS_OK)
        st = map_figure(s, dir, format, err);
    return st == FELDS_OK ? axis_figure(s, dir, format, err) : st;
}

static struct request field_request;

static int field_body(int argc, char **argv)
{
    struct request *const rq = &field_request, q = *rq;
    int code = parse(argc, argv, 1, &q);
    rq->many = q.many; /* for field() to free */
    if (code >= 0)
        return code;
    static struct felds_config cfg;
    static struct felds_fem_model m;
    if ((code = experiment(&q, 0, &cfg)) != 0)
        return code;
    struct felds_fem_solution s;
    struct felds_error err;
    felds_error_clear(&err);
    if (felds_fem_model_from_config(&cfg, NAN, q.element_size, &m, &err) != FELDS_OK)
        return cli_report(&err);
    int st = felds_fem_solve_cached(&m.problem, &s, &err), n = q.points ? q.nmany : q.n;
    const double(*at)[3] = q.points ? (const double(*)[3])q.many : (const double(*)[3])q.v;
    double(*B)[3] = malloc(sizeof *B * (size_t)(n + 1));
    if (st == FELDS_OK && !B)
        st = felds_error_set(&err, FELDS_ERR_NOMEM, "out of memory");
    for (int i = 0; st == FELDS_OK && i < n; i++) {
        const double *p = at[i];
        double rho = hypot(p[0], p[1]), b[2];
        st = felds_fem_field(&s, rho, p[2], b, NULL, NULL, &err);
        B[i][0] = rho > 0 ? b[0] * p[0] / rho : 0, B[i][1] = rho > 0 ? b[0] * p[1] / rho : 0;
        B[i][2] = b[1];
    }
    if (st == FELDS_OK && q.co.out_dir && !q.points)
        st = cli_fem_figures(&s, q.co.out_dir, "png", &err);
    if (st != FELDS_OK) {
        free(B);
        felds_fem_free(&s);
        felds_fem_model_free(&m);
        return cli_report(&err);
    }
    if (q.points && q.co.out_dir) {
        static const char *const cols[] = {"bx_T", "by_T", "bz_T"};
        code = cli_write_points(q.co.out_dir, cols, 3, at, &B[0][0], n);
        if (code == 0 && q.co.json) {
            struct json j;
            json_init(&j, stdout);
            json_object_begin(&j, NULL);
            json_int(&j, "points", n);
            json_string(&j, "file", q.co.out_dir);
            json_int(&j, "nodes", s.n_nodes);
            json_int(&j, "newton_iterations", s.newton_iterations);
            json_object_end(&j);
        } else if (code == 0) {
            printf("%d points: wrote %s\n", n, q.co.out_dir);
        }
        free(B);
        felds_fem_free(&s);
        felds_fem_model_free(&m);
        return code;
    }
    if (q.co.json) {
        struct json j;
        json_init(&j, stdout);
        json_object_begin(&j, NULL);
        json_array_begin(&j, "points");
        for (int i = 0; i < n; i++) {
            json_object_begin(&j, NULL);
            json_numbers(&j, "at", at[i], 3);
            json_numbers(&j, "B", B[i], 3);
            json_object_end(&j);
        }
        json_array_end(&j);
        json_int(&j, "nodes", s.n_nodes);
        json_int(&j, "newton_iterations", s.newton_iterations);
        masses_json(&j, m.iron_mass, m.copper_mass);
        json_object_end(&j);
    } else {
        for (int i = 0; i < n; i++)
            printf("at (%g, %g, %g) m: B = (%.17g, %.17g, %.17g) T\n", at[i][0], at[i][1],
                   at[i][2], B[i][0], B[i][1], B[i][2]);
        printf("%d nodes, %d Newton iterations; iron %.3f kg, copper %.3f kg\n", s.n_nodes,
               s.newton_iterations, m.iron_mass, m.copper_mass);
    }
    free(B);
    felds_fem_free(&s);
    felds_fem_model_free(&m);
    return 0;
}

/* The magnet alone: its field at the points asked, its figures with --out. */
static int field(int argc, char **argv)
{
    memset(&field_request, 0, sizeof field_request);
    int code = field_body(argc, argv);
    free(field_request.many);
    field_request.many = NULL;
    return code;
}

/* The force-gap curve, fem_force.csv and fem_force.png in dir. */
static int force_figure(const char *dir, const struct request *q,
                        const struct felds_fem_axial_force *f, struct felds_error *err)
{
    char csv[FELDS_PATH_MAX], png[FELDS_PATH_MAX];
    static double gap[MAX_POINTS], pull[MAX_POINTS], rows[2 * MAX_POINTS];
    for (int i = 0; i < q->n; i++) {
        gap[i] = 1e3 * q->v[i][0], pull[i] = -f[i].fz;
        rows[2 * i] = q->v[i][0], rows[2 * i + 1] = f[i].fz;
    }
    int st = felds_output_mkdir(dir, err);
    if (st == FELDS_OK)
        st = felds_output_join(csv, sizeof csv, dir, "fem_force.csv", err);
    if (st == FELDS_OK)
        st = felds_output_join(png, sizeof png, dir, "fem_force.png", err);
    static const char *const cols[] = {"gap_m", "fz_N"};
    if (st == FELDS_OK)
        st = felds_csv_write(csv, cols, 2, q->n, rows, err);
    const struct felds_plot_series series = {gap, pull, q->n, "FEM", 0};
    const struct felds_plot plot = {.title = "FEM: attraction on the probe against the gap",
                                    .xlabel = "gap from the face (mm)",
                                    .ylabel = "-F_z (N)",
                                    .series = &series,
                                    .nseries = 1,
                                    .logy = 1};
    return st == FELDS_OK ? felds_plot_write(&plot, png, err) : st;
}

static int force(int argc, char **argv)
{
    static struct request q;
    memset(&q, 0, sizeof q);
    int code = parse(argc, argv, 0, &q);
    if (code >= 0)
        return code;
    static struct felds_config cfg;
    static struct felds_fem_axial_force f[MAX_POINTS];
    if ((code = experiment(&q, 1, &cfg)) != 0)
        return code;
    struct felds_error err;
    felds_error_clear(&err);
    int st = FELDS_OK;
    for (int i = 0; st == FELDS_OK && i < q.n; i++)
        st = felds_fem_axial_force(&cfg, q.v[i][0], q.element_size, &f[i], &err);
    if (st == FELDS_OK && q.co.out_dir)
        st = force_figure(q.co.out_dir, &q, f, &err);
    if (st != FELDS_OK)
        return cli_report(&err);
    if (q.co.json) {
        struct json j;
        json_init(&j, stdout);
        json_object_begin(&j, NULL);
        json_array_begin(&j, "points");
        for (int i = 0; i < q.n; i++) {
            double F[3] = {0, 0, f[i].fz};
            json_object_begin(&j, NULL);
            json_number(&j, "gap", q.v[i][0]);
            json_numbers(&j, "F", F, 3);
            json_int(&j, "nodes", f[i].nodes);
            json_int(&j, "newton_iterations", f[i].newton_iterations);
            json_object_end(&j);
        }
        json_array_end(&j);
        json_number(&j, "iron_mass", f[q.n - 1].iron_mass);
        json_number(&j, "copper_mass", f[q.n - 1].copper_mass);
        json_object_end(&j);
    } else {
        for (int i = 0; i < q.n; i++)
            printf("gap %g mm: Fz = %.6g N (%d nodes, %d Newton iterations)\n", 1e3 * q.v[i][0],
                   f[i].fz, f[i].nodes, f[i].newton_iterations);
        printf("iron %.3f kg, copper %.3f kg\n", f[q.n - 1].iron_mass, f[q.n - 1].copper_mass);
    }
    return 0;
}

static int run(int argc, char **argv)
{
    static const struct cli_subcommand subs[] = {{"field", field}, {"force", force}};
    return cli_dispatch(&cli_fem_command, subs, 2, argc, argv);
}
