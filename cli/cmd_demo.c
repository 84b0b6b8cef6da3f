/* felds CLI — `felds demo`: the main job on an experiment, stage by stage, from the magnet's
 * design to the report of a drop recorded, analysed and fitted. */
#define _DEFAULT_SOURCE /* mkdtemp, d_type */
#define _XOPEN_SOURCE 700 /* nftw */
#include "cli.h"
#include "felds/reach.h"
#include "json.h"
#include "progress.h"
#include "felds/fem.h"

#include <dirent.h>
#include <ftw.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

static int run(int argc, char **argv);

static const char help_text[] =
    "usage: felds demo [FILE] [--out DIR] [--quick] [--lossless] [--format png|svg|pdf]\n"
    "                  [--set key=value ...] [--json] [--quiet]\n\n"
    "Runs felds' main job on the experiment FILE (default: the built-in FELDs 2014 set-up)\n"
    "and writes its results to DIR (default felds-out):\n"
    "  1. coil design of the magnet's coil (thesis Table 2.1): coil_design.json\n"
    "  2. the coil's field along its axis, air core, closed form:\n"
    "     coil_axial_field.csv (z_m, bz_T, hz_A_m) and coil_axial_field.png\n"
    "  3. the bare coil's exact multipole force on the probe along the axis against the\n"
    "     thesis's point-dipole model, and the reach at 15 mN: probe_axial_force.csv (gap_m,\n"
    "     f_N, f_dipole_model_N) and probe_axial_force.png\n"
    "  4. the probe's flight to docking through the experiment's magnet (felds fly; a pot\n"
    "     core's force table made by the FEM, or read from the cache): flight.csv (t_s, z_m,\n"
    "     vz_m_s), flight.png\n"
    "  5. the SEC through the drop with that impact (felds sec simulate): sec_drop.csv\n"
    "     (t_s, cell_force_N) and sec_drop.png\n"
    "  6. the coil in its iron pot core (magnet.core.*) by the FEM (felds fem, coarse mesh):\n"
    "     the force at 1 and 5 mm against the bare coil's, the masses, fem_map.png (|B| and\n"
    "     flux lines) and fem_axis.png (B and mu0 H along the axis) with their CSV\n"
    "  7. the experiment's first drop recorded by its cameras and load cells (felds synth\n"
    "     drop): recording/, the videos H.264 as the cameras write them (lossless FFVHuff\n"
    "     with --lossless)\n"
    "  8. that recording analysed and the flight fitted to it (felds report): the outcome,\n"
    "     the impact, the force scale found\n"
    "  9. the report: index.html (one page, every figure), results.csv, DROP/\n"
    "z is in the magnet frame: the pole face is z = 0, the winding fills -length <= z <= 0.\n\n"
    "options:\n"
    "  --out DIR          output directory (created if missing)\n"
    "  --quick            stages 1-6 only: no recording, analysis or report\n"
    "  --lossless         record the videos lossless (FFVHuff, some 800 MB) instead of H.264\n"
    "  --format F         figure format: png (default), svg or pdf\n"
    "  --set key=value    override an experiment value; repeatable\n"
    "  --json             print one JSON object with the results and the files written\n"
    "  --quiet            no progress bar\n"
    "  --help             this text\n";

const struct cli_command cli_demo_command = {"demo", run,
                                             "run the main job on an experiment "
                                             "(default: FELDs 2014)",
                                             help_text};

enum { OPT_FORMAT = OPT_FIRST_COMMAND_OPTION, OPT_QUICK, OPT_LOSSLESS };
enum { AXIAL_POINTS = 401 };

struct demo {
    struct cli_common co;
    const char *file, *format;
    struct felds_config cfg;
    struct felds_coil_design coil;
    double centre_field;
    double reach, force_1mm, dipole_ratio_1mm; /* stage 3 */
    struct felds_flight_result flight;         /* stage 4 */
    struct felds_sec_result sec;               /* stage 5 */
    double sec_freq[FELDS_SEC_MAX_DOF];
    struct { /* stage 6 */
        double force_1mm, force_5mm, face_field, iron_mass, copper_mass;
        int newton_iterations;
    } pot;
    struct felds_config pot_cfg;  /* the experiment with magnet.model: pot-core */
    struct felds_config coil_cfg; /* and with magnet.model: coil, the bare coil of stage 3 */
    double holding_force;         /* N, the flight's magnet on the probe at a 1 mm gap */
    double capture_gap;           /* m, where the flight's magnet pulls 15 mN along the axis */
    struct felds_synth_result recording;   /* stage 7 */
    struct felds_drop_analysis analysis;   /* stage 8 */
    int quick, lossless, has_pot, flown, simulated, pot_solved, analysed;
    struct felds_report_figure design[6]; /* the figures of stages 2-6, for the page */
    char captions[6][160], figure_files[6][32], figure_csvs[6][32];
    int ndesign;
    const char *dir; /* where the files go once every stage has run */
    char files[24][FELDS_PATH_MAX];
    int nfiles;
};

/* A design figure written in the staging folder, named for the report's page. */
static void design_figure(struct demo *d, const char *figure, const char *csv,
                          const char *caption_format, ...)
{
    if (d->ndesign == (int)(sizeof d->design / sizeof *d->design))
        return;
    int i = d->ndesign++;
    snprintf(d->figure_files[i], sizeof d->figure_files[i], "%s.%s", figure, d->format);
    snprintf(d->figure_csvs[i], sizeof d->figure_csvs[i], "%s", csv);
    va_list ap;
    va_start(ap, caption_format);
    vsnprintf(d->captions[i], sizeof d->captions[i], caption_format, ap);
    va_end(ap);
    d->design[i] = (struct felds_report_figure){d->figure_files[i], d->captions[i],
                                                d->figure_csvs[i]};
}

static int parse(int argc, char **argv, struct demo *d)
{
    static const struct option options[] = {{"format", required_argument, NULL, OPT_FORMAT},
                                            {"quick", no_argument, NULL, OPT_QUICK},
                                            {"lossless", no_argument, NULL, OPT_LOSSLESS},
                                            CLI_COMMON_OPTIONS,
                                            {0, 0, 0, 0}};
    int c, code;
    cli_options_begin();
    d->co.out_dir = "felds-out";
    d->format = "png";
    while ((code = cli_next_option(argc, argv, options, &cli_demo_command, &d->co, &c)) ==
           CLI_OPTION) {
        if (c == OPT_FORMAT)
            d->format = optarg;
        else if (c == OPT_QUICK)
            d->quick = 1;
        else
            d->lossless = 1;
    }
    if (code != CLI_DONE)
        return code;
    if (cli_check_format(&cli_demo_command, d->format))
        return 2;
    if (cli_experiment_argument(&cli_demo_command, argc, argv, &d->file))
        return 2;
    return -1;
}

/* Joins the output directory and name into the next slot of d->files. */
static const char *out_path(struct demo *d, const char *name, struct felds_error *err)
{
    if (d->nfiles == (int)(sizeof d->files / sizeof *d->files)) {
        felds_error_set(err, FELDS_ERR_INVALID, "the demo writes more files than it lists");
        return NULL;
    }
    char *slot = d->files[d->nfiles];
    if (felds_output_join(slot, FELDS_PATH_MAX, d->co.out_dir, name, err) != FELDS_OK)
        return NULL;
    d->nfiles++;
    return slot;
}

static void write_design_json(FILE *out, const struct felds_coil_design *c, double b0)
{
    struct json j;
    json_init(&j, out);
    json_object_begin(&j, NULL);
    json_int(&j, "turns", c->turns);
    json_number(&j, "length", c->length);
    json_number(&j, "wire_length", c->wire_length);
    json_number(&j, "resistance", c->resistance);
    json_number(&j, "voltage", c->voltage);
    json_number(&j, "current", c->current);
    json_number(&j, "power", c->power);
    json_number(&j, "copper_mass", c->copper_mass);
    json_number(&j, "current_density", c->current_density);
    json_number(&j, "centre_field", b0);
    json_object_end(&j);
}

static int stage_coil_design(struct demo *d, struct felds_error *err)
{
    struct felds_coil_spec spec;
    felds_coil_spec_from_config(&d->cfg, &spec);
    int st = felds_coil_design(&spec, &d->coil, err);
    if (st != FELDS_OK)
        return st;
    const struct felds_coil_geometry *g = &d->cfg.magnet.coil;
    d->centre_field = felds_thick_coil_axial_field(g->r_inner, g->r_outer, d->coil.length,
                                                   d->coil.turns, d->coil.current, 0.0);
    const char *path = out_path(d, "coil_design.json", err);
    struct felds_outfile of;
    if (!path || (st = felds_outfile_open(&of, path, err)) != FELDS_OK)
        return path ? st : FELDS_ERR_INVALID;
    write_design_json(of.fp, &d->coil, d->centre_field);
    return felds_outfile_commit(&of, err);
}

static int stage_axial_field(struct demo *d, struct progress *pg, struct felds_error *err)
{
    const struct felds_coil_geometry *g = &d->cfg.magnet.coil;
    const double length = d->coil.length, z0 = -length - 0.05, z1 = 0.15;
    double rows[AXIAL_POINTS][3], zmm[AXIAL_POINTS], bmt[AXIAL_POINTS];
    for (int i = 0; i < AXIAL_POINTS; i++) {
        double z = z0 + (z1 - z0) * i / (AXIAL_POINTS - 1);
        double b = felds_thick_coil_axial_field(g->r_inner, g->r_outer, length, d->coil.turns,
                                                d->coil.current, z + 0.5 * length);
        rows[i][0] = z, rows[i][1] = b, rows[i][2] = b / FELDS_MU0;
        zmm[i] = 1e3 * z, bmt[i] = 1e3 * b;
        progress_update(pg, 0.3 * (i + 1) / AXIAL_POINTS);
    }
    static const char *const columns[] = {"z_m", "bz_T", "hz_A_m"};
    const char *csv = out_path(d, "coil_axial_field.csv", err);
    int st =
        csv ? felds_csv_write(csv, columns, 3, AXIAL_POINTS, &rows[0][0], err) : FELDS_ERR_INVALID;
    if (st != FELDS_OK)
        return st;

    char name[64], title[160];
    snprintf(name, sizeof name, "coil_axial_field.%s", d->format);
    snprintf(title, sizeof title, "Air-core coil on its axis: %d turns, %.3g A, %.3g W",
             d->coil.turns, d->coil.current, d->coil.power);
    struct felds_plot_series s = {zmm, bmt, AXIAL_POINTS, "B_z, closed form", 0};
    double faces[2] = {-1e3 * length, 0.0};
    struct felds_plot plot = {.title = title,
                              .xlabel = "z (mm), pole face at 0, winding at z < 0",
                              .ylabel = "B_z (mT)",
                              .series = &s,
                              .nseries = 1,
                              .markers = faces,
                              .nmarkers = 2};
    const char *png = out_path(d, name, err);
    st = png ? felds_plot_write(&plot, png, err) : FELDS_ERR_INVALID;
    if (st == FELDS_OK)
        design_figure(d, "coil_axial_field", "coil_axial_field.csv",
                      "The coil's field on its axis without iron (closed form): %.2f mT at "
                      "its centre",
                      1e3 * d->centre_field);
    progress_update(pg, 1.0);
    return st;
}

enum { FORCE_POINTS = 150 };

static int stage_probe_force(struct demo *d, struct progress *pg, struct felds_error *err)
{
    struct felds_source src;
    struct felds_probe_spec exact = {.model = FELDS_FORCE_MULTIPOLE};
    double current;
    int st = felds_source_from_config(&d->coil_cfg, &src, &current, err);
    if (st == FELDS_OK)
        st = felds_sphere_from_config(&d->coil_cfg, &exact.sphere, err);
    if (st != FELDS_OK)
        return st;
    double r = exact.sphere.radius, p[FORCE_POINTS][FELDS_PROFILE_COLUMNS], rows[FORCE_POINTS][3];
    double gap_mm[FORCE_POINTS], fm[FORCE_POINTS], fd[FORCE_POINTS];
    st = felds_axial_profile(&src, 1, &exact, r, 1e-3, 1e-3 * FORCE_POINTS, FORCE_POINTS, 0, p,
                             err);
    for (int i = 0; st == FELDS_OK && i < FORCE_POINTS; i++) { /* the CSV has F_z, signed */
        rows[i][0] = p[i][0], rows[i][1] = -p[i][3], rows[i][2] = -p[i][4];
        gap_mm[i] = 1e3 * p[i][0], fm[i] = 1e3 * p[i][3], fd[i] = 1e3 * p[i][4];
    }
    progress_update(pg, 0.9);
    if (st == FELDS_OK)
        st = felds_reach_gap(&src, 1, &exact, FELDS_PERTURBATION_FORCE, r, &d->reach, err);
    if (st != FELDS_OK)
        return st;
    d->force_1mm = rows[0][1];
    d->dipole_ratio_1mm = rows[0][2] / rows[0][1];
    static const char *const cols[] = {"gap_m", "f_N", "f_dipole_model_N"};
    const char *csv = out_path(d, "probe_axial_force.csv", err);
    st = csv ? felds_csv_write(csv, cols, 3, FORCE_POINTS, &rows[0][0], err) : FELDS_ERR_INVALID;
    if (st != FELDS_OK)
        return st;
    char name[64];
    snprintf(name, sizeof name, "probe_axial_force.%s", d->format);
    struct felds_plot_series series[2] = {{gap_mm, fm, FORCE_POINTS, "multipole (exact)", 0},
                                          {gap_mm, fd, FORCE_POINTS, "point-dipole model", 1}};
    double threshold = 1e3 * FELDS_PERTURBATION_FORCE;
    struct felds_plot plot = {.title = "Attraction on the probe along the axis",
                              .xlabel = "gap from the pole face (mm)",
                              .ylabel = "attractive force (mN)",
                              .series = series,
                              .nseries = 2,
                              .hlines = &threshold,
                              .nhlines = 1,
                              .logy = 1};
    const char *png = out_path(d, name, err);
    st = png ? felds_plot_write(&plot, png, err) : FELDS_ERR_INVALID;
    if (st == FELDS_OK)
        design_figure(d, "probe_axial_force", "probe_axial_force.csv",
                      "The bare coil's pull on the probe along the axis, exact against the "
                      "point-dipole model (%.0f %% of it at 1 mm); 15 mN at a %.1f mm gap",
                      100 * d->dipole_ratio_1mm, 1e3 * d->reach);
    progress_update(pg, 1.0);
    return st;
}

/* ---- stages 4 and 5: the flight and the SEC's response ---------------------------------- */

static int stage_flight(struct demo *d, struct felds_error *err)
{
    struct felds_flight f;
    struct felds_trajectory tr;
    felds_trajectory_init(&tr, NULL, 1e-3);
    int st = felds_flight_from_config(&d->cfg, NULL, &f, err);
    if (st != FELDS_OK)
        return st;
    st = felds_fly(&f, 1e-9, felds_trajectory_step, &tr, &d->flight, err);
    struct felds_flight_forces at_1mm;
    const double p1[3] = {0, 0, f.radius + 1e-3}, still[3] = {0, 0, 0};
    if (st == FELDS_OK && (st = felds_flight_force(&f, 0, p1, still, &at_1mm, err)) == FELDS_OK)
        d->holding_force = -at_1mm.magnetic[2];
    if (st == FELDS_OK)
        d->capture_gap = felds_flight_capture_gap(&f, FELDS_PERTURBATION_FORCE);
    felds_flight_free(&f);
    double *t = st == FELDS_OK ? malloc(sizeof *t * 6 * (size_t)(tr.n + 1)) : NULL;
    if (st == FELDS_OK && (!t || tr.truncated))
        st = felds_error_set(err, FELDS_ERR_NOMEM, "out of memory");
    if (st != FELDS_OK) {
        felds_trajectory_free(&tr);
        free(t);
        return st;
    }
    d->flown = 1;
    double *z = t + tr.n, *v = z + tr.n, *rows = v + tr.n;
    for (int i = 0; i < tr.n; i++) {
        const double *row = tr.rows + (size_t)i * FELDS_TRAJECTORY_COLUMNS;
        t[i] = row[0], z[i] = 1e3 * row[3], v[i] = -1e3 * row[6];
        rows[3 * i] = row[0], rows[3 * i + 1] = row[3], rows[3 * i + 2] = row[6];
    }
    static const char *const cols[] = {"t_s", "z_m", "vz_m_s"};
    const char *csv = out_path(d, "flight.csv", err);
    st = csv ? felds_csv_write(csv, cols, 3, tr.n, rows, err) : FELDS_ERR_INVALID;
    char name[64], title[128];
    snprintf(name, sizeof name, "flight.%s", d->format);
    snprintf(title, sizeof title, "Flight: %s, first contact at %.3g m/s",
             felds_outcome_name(d->flight.outcome), d->flight.impact_speed);
    struct felds_plot_series series[2] = {{t, z, tr.n, "height of the centre (mm)", 0},
                                          {t, v, tr.n, "approach speed (mm/s)", 1}};
    struct felds_plot plot = {
        .title = title, .xlabel = "time (s)", .ylabel = "mm, mm/s", .series = series, .nseries = 2};
    const char *png = st == FELDS_OK ? out_path(d, name, err) : NULL;
    if (st == FELDS_OK)
        st = png ? felds_plot_write(&plot, png, err) : FELDS_ERR_INVALID;
    if (st == FELDS_OK)
        design_figure(d, "flight", "flight.csv",
                      "The flight through the experiment's magnet: %s after %.2f s, launched "
                      "at %.3f m/s, first contact at %.3f m/s",
                      felds_outcome_name(d->flight.outcome), d->flight.t_end,
                      d->flight.launch_speed, d->flight.impact_speed);
    felds_trajectory_free(&tr);
    free(t);
    return st;
}

struct cell_track {
    int n, cap;
    double *t, *f;
};

static void cell_sample(double t, const double *f, int cells, void *user)
{
    (void)cells;
    struct cell_track *c = user;
    if (c->n < c->cap)
        c->t[c->n] = t, c->f[c->n] = f[0], c->n++;
}

static int stage_sec(struct demo *d, struct felds_error *err)
{
    struct felds_sec_model m;
    double xi[FELDS_SEC_MAX_DOF];
    int st = felds_sec_model_from_config(&d->cfg, 1, &m, err);
    if (st == FELDS_OK)
        st = felds_sec_modes(&m, d->sec_freq, xi, err);
    if (st != FELDS_OK)
        return st;
    struct felds_sec_drop drop;
    felds_sec_drop_from_config(&d->cfg, &drop);
    drop.impact_speed = isnan(d->flight.impact_speed) ? 0 : d->flight.impact_speed;
    drop.holding_force = d->holding_force;
    static double t[200000], f[200000], rows[200000][2];
    struct cell_track ct = {0, 200000, t, f};
    if ((st = felds_sec_simulate(&d->cfg, &drop, cell_sample, &ct, &d->sec, err)) != FELDS_OK)
        return st;
    d->simulated = 1;
    for (int i = 0; i < ct.n; i++)
        rows[i][0] = t[i], rows[i][1] = f[i];
    static const char *const cols[] = {"t_s", "cell_force_N"};
    const char *csv = out_path(d, "sec_drop.csv", err);
    st = csv ? felds_csv_write(csv, cols, 2, ct.n, &rows[0][0], err) : FELDS_ERR_INVALID;
    if (st != FELDS_OK)
        return st;
    char name[64];
    snprintf(name, sizeof name, "sec_drop.%s", d->format);
    struct felds_plot_series s = {t, f, ct.n, "one load cell", 0};
    double marks[3] = {drop.t_release, drop.t_impact, drop.t_end};
    struct felds_plot plot = {.title = "The drop through one load cell (release, impact, end)",
                              .xlabel = "time (s)",
                              .ylabel = "force (N)",
                              .series = &s,
                              .nseries = 1,
                              .markers = marks,
                              .nmarkers = 3};
    const char *png = out_path(d, name, err);
    st = png ? felds_plot_write(&plot, png, err) : FELDS_ERR_INVALID;
    if (st == FELDS_OK)
        design_figure(d, "sec_drop", "sec_drop.csv",
                      "The SEC through the drop, one load cell: first mode %.1f Hz, %.2f N in "
                      "1 g, the release's ringing gone in %.2f s",
                      d->sec_freq[0], d->sec.preload, d->sec.damping_time);
    return st;
}

/* ---- stage 6: the pot core by the FEM ---------------------------------------------------- */

/* The axial force on the probe at gap through the pot core (coarse mesh). */
/* The experiment as a pot core when it describes one (magnet.core.radius and height), checked
 * before anything is written. */
static int pot_experiment(struct demo *d, struct felds_error *err)
{
    d->coil_cfg = d->cfg;
    int st = felds_config_set(&d->coil_cfg, "magnet.model=coil", err);
    if (st != FELDS_OK || (st = felds_config_finish(&d->coil_cfg, err)) != FELDS_OK)
        return st;
    const struct felds_core *c = &d->cfg.magnet.core;
    d->has_pot = !isnan(c->radius) && !isnan(c->height) && d->cfg.probe.model == FELDS_PROBE_SPHERE;
    if (!d->has_pot)
        return FELDS_OK;
    d->pot_cfg = d->cfg;
    st = felds_config_set(&d->pot_cfg, "magnet.model=pot-core", err);
    return st == FELDS_OK ? felds_config_finish(&d->pot_cfg, err) : st;
}

static int stage_pot_core(struct demo *d, struct progress *pg, struct felds_error *err)
{
    const struct felds_config *cfg = &d->pot_cfg;
    struct felds_fem_axial_force at1 = {0}, at5 = {0};
    int st = felds_fem_axial_force(cfg, 0.001, 2e-3, &at1, err);
    d->pot.force_1mm = at1.fz, d->pot.newton_iterations = at1.newton_iterations;
    progress_update(pg, 0.4);
    if (st == FELDS_OK)
        st = felds_fem_axial_force(cfg, 0.005, 2e-3, &at5, err);
    d->pot.force_5mm = at5.fz;
    progress_update(pg, 0.7);
    static struct felds_fem_model m;
    struct felds_fem_solution s;
    if (st == FELDS_OK && (st = felds_fem_model_from_config(cfg, NAN, 2e-3, &m, err)) == FELDS_OK) {
        d->pot.iron_mass = m.iron_mass, d->pot.copper_mass = m.copper_mass;
        if ((st = felds_fem_solve(&m.problem, &s, err)) == FELDS_OK) {
            double B[2];
            st = felds_fem_field(&s, 0, 0, B, NULL, NULL, err);
            d->pot.face_field = B[1];
            if (st == FELDS_OK)
                st = cli_fem_figures(&s, d->co.out_dir, d->format, err);
            felds_fem_free(&s);
        }
        felds_fem_model_free(&m);
    }
    static const char *const names[] = {"fem_map.csv", "fem_map", "fem_axis.csv", "fem_axis"};
    for (int i = 0; st == FELDS_OK && i < 4; i++) {
        char name[32];
        snprintf(name, sizeof name, i % 2 ? "%s.%s" : "%s", names[i], d->format);
        if (!out_path(d, name, err))
            st = FELDS_ERR_INVALID;
    }
    d->pot_solved = st == FELDS_OK;
    if (d->pot_solved) {
        design_figure(d, "fem_map", "fem_map.csv",
                      "The pot core by the FEM: |B| and flux lines; %.2f N on the probe at a "
                      "1 mm gap, %.2f N at 5 mm",
                      -d->pot.force_1mm, -d->pot.force_5mm);
        design_figure(d, "fem_axis", "fem_axis.csv",
                      "The pot core's B and mu0 H along the axis: %.1f mT at the face",
                      1e3 * d->pot.face_field);
    }
    progress_update(pg, 1.0);
    return st;
}

/* 7-9: the first drop recorded by the experiment's sensors, the recording analysed as felds
 * report does (the flight fitted to its path), and the report's page. */
static int stage_recording(struct demo *d, struct progress *pg, struct felds_error *err)
{
    static struct felds_config drop_cfg;
    const struct felds_drop *drop = &d->cfg.drops[0];
    if (cli_load_experiment(d->file, drop->name, &d->co, &drop_cfg) != 0)
        return felds_error_set(err, FELDS_ERR_INVALID, "%s: its values do not load", drop->name);
    const char *rec = out_path(d, "recording", err);
    if (!rec)
        return FELDS_ERR_INVALID;
    struct felds_synth_options o;
    felds_synth_options_default(&o);
    o.video = d->lossless ? FELDS_SYNTH_MKV : FELDS_SYNTH_MP4; /* as the cameras write it */
    progress_update(pg, 0.8);
    int st = felds_synth_drop(&drop_cfg, drop, rec, &o, &d->recording, err);
    if (st != FELDS_OK)
        return st;
    progress_update(pg, 0.9);
    if ((st = felds_drop_analyse(&drop_cfg, rec, NULL, &d->analysis, err)) != FELDS_OK)
        return st;
    d->analysed = 1;
    snprintf(d->analysis.name, sizeof d->analysis.name, "%s", drop->name);
    const int index = 0;
    if ((st = felds_report_write(&d->cfg, &d->analysis, &index, 1, d->design, d->ndesign,
                                 d->co.out_dir, err)) !=
        FELDS_OK)
        return st;
    const char *written[] = {"index.html", "results.csv", drop->name};
    for (size_t i = 0; i < sizeof written / sizeof *written; i++)
        if (!out_path(d, written[i], err))
            return FELDS_ERR_INVALID;
    return FELDS_OK;
}

static void report(const struct demo *d)
{
    if (d->co.json) {
        struct json j;
        json_init(&j, stdout);
        json_object_begin(&j, NULL);
        json_string(&j, "experiment", d->file ? d->file : "builtin:felds2014");
        json_object_begin(&j, "coil");
        json_int(&j, "turns", d->coil.turns);
        json_number(&j, "length", d->coil.length);
        json_number(&j, "wire_length", d->coil.wire_length);
        json_number(&j, "resistance", d->coil.resistance);
        json_number(&j, "current", d->coil.current);
        json_number(&j, "power", d->coil.power);
        json_number(&j, "copper_mass", d->coil.copper_mass);
        json_number(&j, "centre_field", d->centre_field);
        json_object_end(&j);
        json_object_begin(&j, "probe");
        json_number(&j, "force_at_1mm", d->force_1mm);
        json_number(&j, "dipole_model_ratio_at_1mm", d->dipole_ratio_1mm);
        json_number(&j, "reach_15mN", d->reach);
        json_object_end(&j);
        if (d->flown) {
            json_object_begin(&j, "flight");
            json_string(&j, "outcome", felds_outcome_name(d->flight.outcome));
            json_number(&j, "launch_speed", d->flight.launch_speed);
            json_number(&j, "impact_speed", d->flight.impact_speed);
            json_number(&j, "t_contact", d->flight.t_contact);
            json_int(&j, "bounces", d->flight.bounces);
            json_object_end(&j);
        }
        if (d->simulated) {
            json_object_begin(&j, "sec");
            json_number(&j, "first_mode_hz", d->sec_freq[0]);
            json_number(&j, "preload", d->sec.preload);
            json_number(&j, "damping_time", d->sec.damping_time);
            json_object_end(&j);
        }
        if (d->pot_solved) {
            json_object_begin(&j, "pot_core");
            json_number(&j, "force_at_1mm", d->pot.force_1mm);
            json_number(&j, "force_at_5mm", d->pot.force_5mm);
            json_number(&j, "face_field", d->pot.face_field);
            json_number(&j, "iron_mass", d->pot.iron_mass);
            json_number(&j, "copper_mass", d->pot.copper_mass);
            json_int(&j, "newton_iterations", d->pot.newton_iterations);
            json_object_end(&j);
        }
        if (d->flown)
            json_number(&j, "capture_gap_15mN", d->capture_gap);
        if (d->analysed) {
            const struct felds_drop_analysis *a = &d->analysis;
            double e, scale = felds_fit_value_of(&a->fit, FELDS_FIT_SCALE, &e);
            json_object_begin(&j, "recording");
            json_string(&j, "drop", a->name);
            json_bool(&j, "docked", a->docked);
            json_number(&j, "t_release", a->t_release);
            json_number(&j, "t_impact", a->t_impact);
            json_number(&j, "impact_speed_cells", a->impact_speed_cells);
            json_number(&j, "impact_speed_fit", a->fitted ? a->fit.flight.impact_speed : NAN);
            json_int(&j, "points", a->points);
            json_number(&j, "force_scale", scale);
            json_number(&j, "force_scale_stderr", e);
            json_object_end(&j);
        }
        json_array_begin(&j, "files");
        for (int i = 0; i < d->nfiles; i++)
            json_string(&j, NULL, d->files[i]);
        json_array_end(&j);
        json_object_end(&j);
        return;
    }
    printf("felds demo: %s\n\n", d->file ? d->file : "built-in FELDs 2014 experiment");
    printf("1. coil design: %d turns of %.3g mm wire, %.1f mm long, %.1f m of wire\n",
           d->coil.turns, 1e3 * d->cfg.magnet.coil.wire_diameter, 1e3 * d->coil.length,
           d->coil.wire_length);
    printf("   %.3f Ohm at %.3g V: %.3f A, %.2f W; copper %.0f g\n", d->coil.resistance,
           d->coil.voltage, d->coil.current, d->coil.power, 1e3 * d->coil.copper_mass);
    printf("2. axial field (air core): %.3f mT at the coil's centre\n", 1e3 * d->centre_field);
    if (d->force_1mm != 0)
        printf("3. the bare coil's force on the probe: %.1f mN at a 1 mm gap (the point-dipole "
               "model gives "
               "%.0f %% of it);\n   15 mN is reached at a %.1f mm gap\n",
               -1e3 * d->force_1mm, 100 * d->dipole_ratio_1mm, 1e3 * d->reach);
    if (d->flown)
        printf("4. flight: %s after %.2f s; launched at %.3f m/s, first contact at %.3f m/s, "
               "%d bounces\n",
               felds_outcome_name(d->flight.outcome), d->flight.t_end, d->flight.launch_speed,
               d->flight.impact_speed, d->flight.bounces);
    if (d->simulated)
        printf("5. SEC: first mode %.1f Hz; %.2f N per load cell in 1 g, release ringing gone in "
               "%.2f s\n",
               d->sec_freq[0], d->sec.preload, d->sec.damping_time);
    if (d->pot_solved) {
        printf("6. pot core (FEM, %s): %.2f N at a 1 mm gap",
               felds_core_material_name(d->pot_cfg.magnet.core.material), -d->pot.force_1mm);
        if (d->force_1mm != 0)
            printf(" (%.0f times the bare coil's)", d->pot.force_1mm / d->force_1mm);
        printf(",\n   %.2f N at 5 mm; %.1f mT on the axis at the face; iron %.2f kg, copper "
               "%.2f kg\n",
               -d->pot.force_5mm, 1e3 * d->pot.face_field, d->pot.iron_mass,
               d->pot.copper_mass);
    }
    if (d->flown && !isnan(d->capture_gap))
        printf("   the magnet pulls 15 mN up to a %.1f mm gap along the axis\n",
               1e3 * d->capture_gap);
    if (d->analysed) {
        const struct felds_drop_analysis *a = &d->analysis;
        double e, scale = felds_fit_value_of(&a->fit, FELDS_FIT_SCALE, &e);
        int cams = 0;
        for (int i = 0; i < a->ncameras; i++)
            cams += a->cameras[i].used;
        printf("7. %s recorded: %d cameras, the load cells at %.0f Hz\n", a->name,
               d->recording.n_cameras, a->cells.rate);
        printf("8. analysed: %s; release at %.4f s and impact at %.4f s on the load cells;\n",
               a->docked ? "docked" : "not docked", a->t_release, a->t_impact);
        printf("   %ld points in 3-D from %d cameras", a->points, cams);
        if (!isnan(scale))
            printf(", fitted force scale %.4f +- %.4f", scale, e);
        if (a->fitted)
            printf(",\n   the fitted flight meets the face at %.3f m/s",
                   a->fit.flight.impact_speed);
        printf("\n9. report: %s/index.html\n", d->dir);
    }
    printf("\n");
    printf("wrote:\n");
    for (int i = 0; i < d->nfiles; i++)
        printf("  %s\n", d->files[i]);
}

/* ---- the folder, whole or not at all ------------------------------------------------------- */

/* The demo is made in a folder beside DIR, and its files are moved into DIR only once every
 * stage has run: a failure leaves DIR as it was, never half new and half stale. */
static int stage_folder(const char *dir, char *staging, size_t n)
{
    size_t len = strlen(dir);
    while (len > 1 && dir[len - 1] == '/')
        len--;
    if (snprintf(staging, n, "%.*s.tmp.XXXXXX", (int)len, dir) >= (int)n || !mkdtemp(staging)) {
        fprintf(stderr, "felds: error: %s: cannot make a folder beside it\n", dir);
        return 1;
    }
    return 0;
}

/* Moves (or, with to NULL, removes) every file of folder `from`, then the folder itself. */
static int remove_entry(const char *path, const struct stat *sb, int flag, struct FTW *ftw)
{
    (void)sb, (void)flag, (void)ftw;
    return remove(path);
}

/* A file, or a folder with all it holds (the demo's own, of an earlier run). */
static int remove_tree(const char *path)
{
    return nftw(path, remove_entry, 16, FTW_DEPTH | FTW_PHYS);
}

static int empty_folder(const char *from, const char *to)
{
    DIR *d = opendir(from);
    struct dirent *e;
    int failed = !d;
    while (d && (e = readdir(d))) {
        if (strcmp(e->d_name, ".") == 0 || strcmp(e->d_name, "..") == 0)
            continue;
        char a[FELDS_PATH_MAX], b[FELDS_PATH_MAX];
        snprintf(a, sizeof a, "%s/%s", from, e->d_name);
        if (to) {
            snprintf(b, sizeof b, "%s/%s", to, e->d_name);
            if (e->d_type == DT_DIR && access(b, F_OK) == 0)
                remove_tree(b); /* a folder is not renamed over one that holds files */
            failed |= rename(a, b) != 0;
        } else {
            remove_tree(a);
        }
    }
    if (d)
        closedir(d);
    failed |= rmdir(from) != 0;
    return failed;
}

/* The files' names as they are once moved from the staging folder into dir. */
static void rename_files(struct demo *d, const char *staging, const char *dir)
{
    size_t n = strlen(staging);
    for (int i = 0; i < d->nfiles; i++)
        if (strncmp(d->files[i], staging, n) == 0) {
            char moved[FELDS_PATH_MAX];
            snprintf(moved, sizeof moved, "%s%s", dir, d->files[i] + n);
            memcpy(d->files[i], moved, sizeof moved);
        }
}

static int run(int argc, char **argv)
{
    static struct demo d; /* large: keep it off the stack */
    memset(&d, 0, sizeof d);
    int code = parse(argc, argv, &d);
    if (code >= 0)
        return code;
    if ((code = cli_load_experiment(d.file, NULL, &d.co, &d.cfg)) != 0)
        return code;
    if (d.cfg.magnet.model == FELDS_MAGNET_TABLE)
        return cli_usage(&cli_demo_command, "the demo needs a coil magnet (magnet.model: coil; "
                                            "its pot core, magnet.core.*, goes to the FEM)");
    struct felds_error err;
    felds_error_clear(&err);
    if (pot_experiment(&d, &err) != FELDS_OK)
        return cli_report(&err);
    if ((code = cli_make_out_dir(d.co.out_dir)) != 0)
        return code;
    char staging[FELDS_PATH_MAX];
    const char *dir = d.dir = d.co.out_dir;
    if (stage_folder(dir, staging, sizeof staging))
        return 1;
    d.co.out_dir = staging;
    struct progress pg;
    progress_start(&pg, "demo", d.co.quiet || d.co.json);
    int st = stage_coil_design(&d, &err);
    if (st == FELDS_OK)
        st = stage_axial_field(&d, &pg, &err);
    if (st == FELDS_OK && d.cfg.probe.model == FELDS_PROBE_SPHERE)
        st = stage_probe_force(&d, &pg, &err);
    if (st == FELDS_OK && d.force_1mm != 0)
        st = stage_flight(&d, &err);
    if (st == FELDS_OK && d.flown && !isnan(d.cfg.sec.dampers.stiffness))
        st = stage_sec(&d, &err);
    if (st == FELDS_OK && d.has_pot)
        st = stage_pot_core(&d, &pg, &err);
    if (st == FELDS_OK && !d.quick && d.flown && d.cfg.n_drops > 0 && d.cfg.n_cameras >= 2 &&
        felds_video_can_encode(d.lossless ? FELDS_VIDEO_FFVHUFF : FELDS_VIDEO_H264))
        st = stage_recording(&d, &pg, &err);
    progress_finish(&pg);
    if (st != FELDS_OK) {
        felds_drop_analysis_free(&d.analysis);
        empty_folder(staging, NULL);
        return cli_report(&err);
    }
    if (empty_folder(staging, dir)) {
        fprintf(stderr, "felds: error: %s: cannot move the demo's files into it\n", dir);
        return 1;
    }
    rename_files(&d, staging, dir);
    report(&d);
    felds_drop_analysis_free(&d.analysis);
    return 0;
}
