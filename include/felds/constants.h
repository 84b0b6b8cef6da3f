/* felds — physical and mathematical constants (SI). */
#ifndef FELDS_CONSTANTS_H
#define FELDS_CONSTANTS_H

#define FELDS_PI 3.14159265358979323846
/* Vacuum permeability, CODATA 2018 (no longer exactly 4 pi 1e-7 since the 2019 SI). */
#define FELDS_MU0 1.25663706212e-6
/* Standard gravity, m/s^2. */
#define FELDS_G0 9.80665
/* Density of copper, kg/m^3. */
#define FELDS_COPPER_DENSITY 8960.0
/* Resistivity of annealed copper at 20 degC, Ohm m (IACS 1.7241e-8; 1.68e-8 is the value of
 * the thesis and of common tables for pure copper). */
#define FELDS_COPPER_RESISTIVITY 1.68e-8

/* The largest relative permeability felds takes: the most permeable alloys (supermalloy,
 * Metglas) reach ~1e6, and far beyond it the shell's response overflows. */
#define FELDS_MU_R_MAX 1e7

#endif
