/* felds — magnetic fields of air-core coils.
 *
 * So far: the closed-form field on the axis of a thick coil of uniform current density
 * (docs/coil-design.md derives it). Pure functions, SI units, nothing allocated.
 */
#ifndef FELDS_FIELD_H
#define FELDS_FIELD_H

/* B_z (T) on the axis of a thick coil of turns × current ampere-turns spread uniformly over
 * r_inner <= r <= r_outer, |z| <= length/2, at height z (m) above the coil's centre:
 * B_z = mu0 J / 2 [F(z + L/2) - F(z - L/2)], F(u) = u ln((b + sqrt(b^2 + u^2)) /
 * (a + sqrt(a^2 + u^2))), J = N I / ((b - a) L). Requires 0 <= r_inner < r_outer, length > 0;
 * returns NaN otherwise. */
double felds_thick_coil_axial_field(double r_inner, double r_outer, double length, double turns,
                                    double current, double z);

#endif
