/* Example: design the built-in FELDs magnet coil with libfelds and print its numbers.
 * Build against an installed felds: cc coil_design.c $(pkg-config --cflags --libs felds) */
#include <felds/felds.h>
#include <stdio.h>

int main(void)
{
    struct felds_config cfg;
    struct felds_error err;
    char msg[1024];
    if (felds_config_default(&cfg, &err) != FELDS_OK) {
        fprintf(stderr, "%s\n", felds_error_format(&err, msg, sizeof msg));
        return 1;
    }
    struct felds_coil_spec spec;
    struct felds_coil_design coil;
    felds_coil_spec_from_config(&cfg, &spec);
    if (felds_coil_design(&spec, &coil, &err) != FELDS_OK) {
        fprintf(stderr, "%s\n", felds_error_format(&err, msg, sizeof msg));
        return 1;
    }
    double b0 = felds_thick_coil_axial_field(spec.r_inner, spec.r_outer, coil.length, coil.turns,
                                             coil.current, 0.0);
    printf("%d turns, %.1f m of wire, %.3f Ohm, %.3f A, %.2f W, %.2f mT at the centre\n",
           coil.turns, coil.wire_length, coil.resistance, coil.current, coil.power, 1e3 * b0);
    return 0;
}
