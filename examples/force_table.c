/* Example: a force table of the built-in FELDs coil and probe, made by libfelds on threads,
 * written as CSV, read back and checked against the exact force off the grid's nodes; then a
 * flight through it.
 * Build against an installed felds: cc force_table.c $(pkg-config --cflags --libs felds) */
#include <felds/felds.h>
#include <math.h>
#include <stdio.h>

static int fail(const struct felds_error *err)
{
    char msg[1024];
    fprintf(stderr, "%s\n", felds_error_format(err, msg, sizeof msg));
    return 1;
}

int main(void)
{
    struct felds_config cfg;
    struct felds_error err;
    struct felds_source coil;
    struct felds_sphere probe;
    double current;
    if (felds_config_default(&cfg, &err) != FELDS_OK ||
        felds_config_set(&cfg, "magnet.model=coil", &err) != FELDS_OK || /* the bare coil */
        felds_config_finish(&cfg, &err) != FELDS_OK ||
        felds_source_from_config(&cfg, &coil, &current, &err) != FELDS_OK ||
        felds_sphere_from_config(&cfg, &probe, &err) != FELDS_OK)
        return fail(&err);

    /* x from -50 to 50 mm, the probe's centre from a 1 mm gap to 10 cm above the face */
    struct felds_force_table t, back;
    double z0 = probe.radius + 1e-3;
    const struct felds_grid grid = felds_grid_default(probe.radius, 2e-3);
    const struct felds_table_options opt = {FELDS_FORCE_MULTIPOLE, 1e-8, 0, NULL, NULL};
    if (felds_force_table_make(&t, &coil, 1, &probe, &grid, &opt, &err) != FELDS_OK ||
        felds_force_table_write_csv(&t, "coil_table.csv", &err) != FELDS_OK ||
        felds_force_table_read_csv(&back, "coil_table.csv", &err) != FELDS_OK)
        return fail(&err);

    /* the bicubic interpolation between the nodes against the exact force */
    double worst = 0, at[3] = {0.0123, 0, z0 + 0.0345}, f[3];
    struct felds_force_result exact;
    felds_force_table_eval(&back, at, f);
    if (felds_sphere_force(&coil, 1, &probe, at, FELDS_FORCE_MULTIPOLE, 1e-10, &exact, &err) !=
        FELDS_OK)
        return fail(&err);
    worst = fabs(f[2] - exact.force[2]) / fabs(exact.force[2]);
    printf("table %d x %d; at (12.3, 45.0) mm: Fz %.6g N, exact %.6g N, relative error %.1e\n",
           back.nx, back.nz, f[2], exact.force[2], worst);
    felds_force_table_free(&t);
    felds_force_table_free(&back);

    /* drop 1 through the table */
    if (felds_config_set(&cfg, "magnet.model=table", &err) != FELDS_OK ||
        felds_config_set(&cfg, "magnet.table.file=coil_table.csv", &err) != FELDS_OK ||
        felds_config_set(&cfg, "magnet.face_radius=35 mm", &err) != FELDS_OK ||
        felds_config_finish(&cfg, &err) != FELDS_OK)
        return fail(&err);
    struct felds_flight fl;
    struct felds_flight_result r;
    if (felds_flight_from_config(&cfg, NULL, &fl, &err) != FELDS_OK)
        return fail(&err);
    int st = felds_fly(&fl, 1e-8, NULL, NULL, &r, &err);
    felds_flight_free(&fl);
    if (st != FELDS_OK)
        return fail(&err);
    printf("through the table: %s, contact at %.4f m/s\n", felds_outcome_name(r.outcome),
           r.impact_speed);
    return worst < 1e-3 ? 0 : 1;
}
