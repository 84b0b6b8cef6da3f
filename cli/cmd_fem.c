/* felds CLI — `felds fem field|force`: the pot-core (or bare-coil) magnet by the axisymmetric
 * FEM, its field anywhere and the axial force on the probe against the gap. */
#define _POSIX_C_SOURCE 200809L
#include "cli.h"
#include "json.h"
#include "felds/fem.h"
#include "felds/output.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static int run(int argc, char **argv);

static const char help_text[] =
    "usage: felds fem field [FILE] --at X,Y,Z [--at ...] [--mesh M] [--json]\n"
    "       felds fem force [FILE] --gap G [--gap ...] [--mesh M] [--out CURVE.csv] [--json]\n\n"
    "The magnet of FILE (default the built-in experiment; magnet.model pot-core or coil) by\n"
    "the axisymmetric finite-element solver: second-order triangles, nonlinear iron by\n"
    "Newton's method, an open boundary. docs/fem.md.\n"
    "field  B of the magnet alone at each point (lengths take units, e.g. 0,0,10mm).\n"
    "       JSON {points:[{at:[x,y,z], B:[Bx,By,Bz]}], nodes, newton_iterations,\n"
    "       iron_mass, copper_mass}.\n"
    "force  the axial force on the probe (a sphere on the axis) with its surface G from the\n"
    "       face, one solve per gap; Fz < 0 is attraction. JSON {points:[{gap, F:[0,0,Fz],\n"
    "       nodes, newton_iterations}], iron_mass, copper_mass}; --out writes gap_m,fz_N.\n"
    "  --mesh M   coarse (2 mm elements near the magnet), normal (1 mm, the default), fine\n"
    "             (0.5 mm), or an element size; the gap is always resolved finer\n";

const struct cli_command cli_fem_command = {"fem", run, "iron-core magnet by FEM: field, forces",
                                            help_text};

enum { OPT_AT = OPT_FIRST_COMMAND_OPTION, OPT_GAP, OPT_MESH, MAX_POINTS = 256 };

struct request {
    struct cli_common co;
    const char *file;
    double element_size;
    int n;
    double v[MAX_POINTS][3]; /* field: x, y, z; force: the gap */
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
    if (q->n == 0)
        return cli_usage(&cli_fem_command, field ? "give at least one --at" : "give --gap");
    return -1;
}

/* The experiment as a FEM model, the probe at gap (NaN: none). */
static int model(const struct request *q, double gap, struct felds_fem_model *m)
{
    static struct felds_config cfg;
    int code = cli_load_experiment(q->file, &q->co, &cfg);
    if (code != 0)
        return code;
    if (cfg.magnet.model != FELDS_MAGNET_POT_CORE && cfg.magnet.model != FELDS_MAGNET_COIL)
        return cli_usage(&cli_fem_command, "magnet.model must be pot-core or coil");
    if (!isnan(gap) && cfg.probe.model != FELDS_PROBE_SPHERE)
        return cli_usage(&cli_fem_command, "the probe must be a sphere (probe.model: sphere)");
    struct felds_error err;
    felds_error_clear(&err);
    if (felds_fem_model_from_config(&cfg, gap, q->element_size, m, &err) != FELDS_OK)
        return cli_report(&err);
    return 0;
}

static void masses_json(struct json *j, const struct felds_fem_model *m)
{
    json_number(j, "iron_mass", m->iron_mass);
    json_number(j, "copper_mass", m->copper_mass);
}

static int field(int argc, char **argv)
{
    static struct request q;
    memset(&q, 0, sizeof q);
    int code = parse(argc, argv, 1, &q);
    if (code >= 0)
        return code;
    static struct felds_fem_model m;
    if ((code = model(&q, NAN, &m)) != 0)
        return code;
    struct felds_fem_solution s;
    struct felds_error err;
    felds_error_clear(&err);
    int st = felds_fem_solve(&m.problem, &s, &err);
    double B[MAX_POINTS][3];
    for (int i = 0; st == FELDS_OK && i < q.n; i++) {
        const double *p = q.v[i];
        double rho = hypot(p[0], p[1]), b[2];
        st = felds_fem_field(&s, rho, p[2], b, &err);
        B[i][0] = rho > 0 ? b[0] * p[0] / rho : 0, B[i][1] = rho > 0 ? b[0] * p[1] / rho : 0;
        B[i][2] = b[1];
    }
    if (st != FELDS_OK) {
        felds_fem_free(&s);
        felds_fem_model_free(&m);
        return cli_report(&err);
    }
    if (q.co.json) {
        struct json j;
        json_init(&j, stdout);
        json_object_begin(&j, NULL);
        json_array_begin(&j, "points");
        for (int i = 0; i < q.n; i++) {
            json_object_begin(&j, NULL);
            json_numbers(&j, "at", q.v[i], 3);
            json_numbers(&j, "B", B[i], 3);
            json_object_end(&j);
        }
        json_array_end(&j);
        json_int(&j, "nodes", s.n_nodes);
        json_int(&j, "newton_iterations", s.newton_iterations);
        masses_json(&j, &m);
        json_object_end(&j);
    } else {
        for (int i = 0; i < q.n; i++)
            printf("at (%g, %g, %g) m: B = (%.6g, %.6g, %.6g) T\n", q.v[i][0], q.v[i][1],
                   q.v[i][2], B[i][0], B[i][1], B[i][2]);
        printf("%d nodes, %d Newton iterations; iron %.3f kg, copper %.3f kg\n", s.n_nodes,
               s.newton_iterations, m.iron_mass, m.copper_mass);
    }
    felds_fem_free(&s);
    felds_fem_model_free(&m);
    return 0;
}

struct force_point {
    double fz;
    int nodes, iterations;
};

static int write_curve(const char *path, const struct request *q, const struct force_point *f,
                       struct felds_error *err)
{
    struct felds_outfile of;
    int st = felds_outfile_open(&of, path, err);
    if (st != FELDS_OK)
        return st;
    fputs("gap_m,fz_N\n", of.fp);
    for (int i = 0; i < q->n; i++)
        fprintf(of.fp, "%.9g,%.9g\n", q->v[i][0], f[i].fz);
    return felds_outfile_commit(&of, err);
}

static int force(int argc, char **argv)
{
    static struct request q;
    memset(&q, 0, sizeof q);
    int code = parse(argc, argv, 0, &q);
    if (code >= 0)
        return code;
    static struct force_point f[MAX_POINTS];
    static struct felds_fem_model m;
    struct felds_error err;
    felds_error_clear(&err);
    for (int i = 0; i < q.n; i++) {
        if ((code = model(&q, q.v[i][0], &m)) != 0)
            return code;
        struct felds_fem_solution s;
        int st = felds_fem_solve(&m.problem, &s, &err);
        if (st != FELDS_OK) {
            felds_fem_model_free(&m);
            return cli_report(&err);
        }
        f[i] = (struct force_point){felds_fem_force(&s), s.n_nodes, s.newton_iterations};
        felds_fem_free(&s);
        if (i < q.n - 1)
            felds_fem_model_free(&m);
    }
    if (q.co.out_dir && write_curve(q.co.out_dir, &q, f, &err) != FELDS_OK) {
        felds_fem_model_free(&m);
        return cli_report(&err);
    }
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
            json_int(&j, "newton_iterations", f[i].iterations);
            json_object_end(&j);
        }
        json_array_end(&j);
        masses_json(&j, &m);
        json_object_end(&j);
    } else {
        for (int i = 0; i < q.n; i++)
            printf("gap %g mm: Fz = %.6g N (%d nodes, %d Newton iterations)\n", 1e3 * q.v[i][0],
                   f[i].fz, f[i].nodes, f[i].iterations);
        printf("iron %.3f kg, copper %.3f kg\n", m.iron_mass, m.copper_mass);
    }
    felds_fem_model_free(&m);
    return 0;
}

static int run(int argc, char **argv)
{
    static const struct cli_subcommand subs[] = {{"field", field}, {"force", force}};
    return cli_dispatch(&cli_fem_command, subs, 2, argc, argv);
}
