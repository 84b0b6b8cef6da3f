/* felds — Bulirsch's general complete elliptic integral.
 *
 *                     pi/2
 *   cel(kc, p, c, s) = ∫  (c cos²t + s sin²t) / ((cos²t + p sin²t) sqrt(cos²t + kc² sin²t)) dt
 *                     0
 *
 * R. Bulirsch, Numer. Math. 13:305 (1969). K(k) = cel(kc, 1, 1, 1), E(k) = cel(kc, 1, 1, kc²),
 * Π(n, k) = cel(kc, 1 - n, 1, 1) with kc = sqrt(1 - k²). Pure functions.
 */
#ifndef FELDS_ELLIPTIC_H
#define FELDS_ELLIPTIC_H

#include "felds/export.h"

FELDS_BEGIN_DECLS

/* cel(kc, p, c, s) to full double precision; NaN when kc == 0 (it diverges). */
double felds_cel(double kc, double p, double c, double s);

/* cel(kc, 1, c0, s0) given c1 = c0 + s0 and s1 = 2 (s0 + kc c0), the state after Bulirsch's
 * first step for p = 1. When c0 + s0 and s0 + kc c0 are small differences that a caller can
 * form without cancellation (near a loop's axis, say), passing them keeps full relative
 * precision where cel(kc, 1, c0, s0) would lose it. kc in (0, 1]. */
double felds_cel_continued(double kc, double c1, double s1);

/* Two felds_cel_continued integrals with the same kc at once (they share Gauss's sequence):
 * *r1 for (c1, s1), *r2 for (c2, s2). */
void felds_cel_continued2(double kc, double c1, double s1, double c2, double s2, double *r1,
                          double *r2);

FELDS_END_DECLS

#endif
