/* felds — magnetic fields of air-core coils. */
#include "felds/field.h"
#include "felds/constants.h"

#include <math.h>

/* u ln((b + sqrt(b^2 + u^2)) / (a + sqrt(a^2 + u^2))), the radial integral of a current
 * sheet's on-axis field; odd in u, 0 at u = 0. asinh keeps it accurate for small |u|. */
static double radial_integral(double a, double b, double u)
{
    if (u == 0.0)
        return 0.0;
    double au = fabs(u);
    return u * (asinh(b / au) - asinh(a / au));
}

double felds_thick_coil_axial_field(double r_inner, double r_outer, double length, double turns,
                                    double current, double z)
{
    if (!(r_inner >= 0) || !(r_outer > r_inner) || !(length > 0))
        return NAN;
    double j = turns * current / ((r_outer - r_inner) * length);
    double h = 0.5 * length;
    return 0.5 * FELDS_MU0 * j *
           (radial_integral(r_inner, r_outer, z + h) - radial_integral(r_inner, r_outer, z - h));
}
