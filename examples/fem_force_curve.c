/* Example: the force-gap curve of the FELDs iron pot-core magnet on its probe by felds' own
 * axisymmetric FEM (coarse mesh), against the bare coil's exact multipole force.
 * Build against an installed felds: cc fem_force_curve.c $(pkg-config --cflags --libs felds) */
#include <felds/felds.h>
#include <stdio.h>

static int fail(const struct felds_error *err)
{
    char msg[1024];
    fprintf(stderr, "%s\n", felds_error_format(err, msg, sizeof msg));
    return 1;
}

int main(void)
{
    struct felds_config coil, pot;
    struct felds_error err;
    if (felds_config_default(&pot, &err) != FELDS_OK) /* the pot core, as flown */
        return fail(&err);
    coil = pot;
    if (felds_config_set(&coil, "magnet.model=coil", &err) != FELDS_OK ||
        felds_config_finish(&coil, &err) != FELDS_OK)
        return fail(&err);
    struct felds_source src;
    struct felds_sphere probe;
    double current;
    if (felds_source_from_config(&coil, &src, &current, &err) != FELDS_OK ||
        felds_sphere_from_config(&coil, &probe, &err) != FELDS_OK)
        return fail(&err);
    static const double gaps[] = {0.001, 0.005, 0.02};
    printf("gap_mm  pot_core_N  bare_coil_N\n");
    for (int i = 0; i < 3; i++) {
        struct felds_fem_axial_force f;
        struct felds_force_result bare;
        double at[3] = {0, 0, probe.radius + gaps[i]};
        if (felds_fem_axial_force(&pot, gaps[i], 2e-3, &f, &err) != FELDS_OK ||
            felds_sphere_force(&src, 1, &probe, at, FELDS_FORCE_MULTIPOLE, 1e-10, &bare, &err) !=
                FELDS_OK)
            return fail(&err);
        printf("%6.1f  %10.4f  %11.4f\n", 1e3 * gaps[i], f.fz, bare.force[2]);
        if (!(f.fz < bare.force[2])) /* the iron core pulls harder than the bare coil */
            return 1;
    }
    return 0;
}
