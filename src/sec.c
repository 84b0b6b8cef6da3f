/* felds — the SEC's lumped model: modes and frequency response. */
#include "felds/sec.h"
#include "felds/constants.h"

#include <complex.h>
#include <gsl/gsl_eigen.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

static int need(struct felds_error *err, const char *key)
{
    felds_error_set(err, FELDS_ERR_MISSING, "required for the SEC");
    felds_error_locate(err, NULL, 0, key);
    return FELDS_ERR_MISSING;
}

int felds_sec_model_build(const struct felds_config *cfg, int with_probe,
                          struct felds_sec_model *out, struct felds_error *err)
{
    const struct felds_sec *s = &cfg->sec;
    if (isnan(s->structure_mass))
        return need(err, "sec.structure_mass");
    if (isnan(s->magnet_mass))
        return need(err, "sec.magnet_mass");
    if (s->load_cells.count < 1 || isnan(s->load_cells.stiffness))
        return need(err,
                    s->load_cells.count < 1 ? "sec.load_cells.count" : "sec.load_cells.stiffness");
    if (s->dampers.count < 1 || isnan(s->dampers.stiffness) || isnan(s->dampers.damping_ratio))
        return need(err, s->dampers.count < 1          ? "sec.dampers.count"
                         : isnan(s->dampers.stiffness) ? "sec.dampers.stiffness"
                                                       : "sec.dampers.damping_ratio");
    memset(out, 0, sizeof *out);
    out->n = 2;
    out->m[0] = s->structure_mass;
    out->m[1] = s->magnet_mass + (with_probe ? cfg->probe.mass : 0.0);
    double kc = s->load_cells.count * s->load_cells.stiffness;
    double kd = s->dampers.count * s->dampers.stiffness;
    double cd =
        s->dampers.count * 2.0 * s->dampers.damping_ratio * sqrt(out->m[1] * s->dampers.stiffness);
    out->k[0][0] = kc + kd, out->k[0][1] = out->k[1][0] = -kd, out->k[1][1] = kd;
    out->c[0][0] = cd, out->c[0][1] = out->c[1][0] = -cd, out->c[1][1] = cd;
    out->cell_stiffness = kc;
    return FELDS_OK;
}

struct mode {
    double f, xi;
};

static int by_frequency(const void *a, const void *b)
{
    double fa = ((const struct mode *)a)->f, fb = ((const struct mode *)b)->f;
    return (fa > fb) - (fa < fb);
}

int felds_sec_modes(const struct felds_sec_model *model, double *freq, double *xi,
                    struct felds_error *err)
{
    int n = model->n, n2 = 2 * n;
    if (n < 1 || n > FELDS_SEC_MAX_DOF)
        return felds_error_set(err, FELDS_ERR_INVALID, "1 to %d degrees of freedom",
                               FELDS_SEC_MAX_DOF);
    gsl_matrix *a = gsl_matrix_calloc((size_t)n2, (size_t)n2);
    gsl_vector_complex *eval = gsl_vector_complex_alloc((size_t)n2);
    gsl_eigen_nonsymm_workspace *w = gsl_eigen_nonsymm_alloc((size_t)n2);
    int st = a && eval && w ? FELDS_OK : FELDS_ERR_NOMEM;
    if (st == FELDS_OK) {
        /* y = (x, v): v' = -M^-1 (K x + C v) */
        for (int i = 0; i < n; i++) {
            gsl_matrix_set(a, (size_t)i, (size_t)(n + i), 1.0);
            for (int j = 0; j < n; j++) {
                gsl_matrix_set(a, (size_t)(n + i), (size_t)j, -model->k[i][j] / model->m[i]);
                gsl_matrix_set(a, (size_t)(n + i), (size_t)(n + j), -model->c[i][j] / model->m[i]);
            }
        }
        if (gsl_eigen_nonsymm(a, eval, w) != 0)
            st = felds_error_set(err, FELDS_ERR_NUMERIC, "the eigenvalue solver failed");
    }
    struct mode modes[2 * FELDS_SEC_MAX_DOF];
    int count = 0;
    for (int i = 0; st == FELDS_OK && i < n2; i++) {
        gsl_complex l = gsl_vector_complex_get(eval, (size_t)i);
        double re = GSL_REAL(l), im = GSL_IMAG(l);
        if (im < 0)
            continue; /* each oscillating mode once */
        double mag = hypot(re, im);
        modes[count++] = (struct mode){mag / (2.0 * FELDS_PI), mag > 0 ? -re / mag : 1.0};
    }
    if (st == FELDS_OK && count != n)
        st = felds_error_set(err, FELDS_ERR_NUMERIC,
                             "a mode is overdamped: the model has no %d oscillating modes", n);
    if (st == FELDS_OK) {
        qsort(modes, (size_t)count, sizeof modes[0], by_frequency);
        for (int i = 0; i < n; i++)
            freq[i] = modes[i].f, xi[i] = modes[i].xi;
    }
    gsl_matrix_free(a);
    gsl_vector_complex_free(eval);
    gsl_eigen_nonsymm_free(w);
    return st;
}

void felds_sec_transmissibility(const struct felds_sec_model *model, int in, double f,
                                double *magnitude, double *phase)
{
    int n = model->n;
    double w = 2.0 * FELDS_PI * f;
    double complex a[FELDS_SEC_MAX_DOF][FELDS_SEC_MAX_DOF + 1];
    for (int i = 0; i < n; i++) {
        for (int j = 0; j < n; j++)
            a[i][j] = model->k[i][j] + I * w * model->c[i][j] - (i == j ? w * w * model->m[i] : 0);
        a[i][n] = i == in ? 1.0 : 0.0;
    }
    /* Gauss–Jordan with partial pivoting on the small complex system */
    for (int col = 0; col < n; col++) {
        int piv = col;
        for (int r = col + 1; r < n; r++)
            if (cabs(a[r][col]) > cabs(a[piv][col]))
                piv = r;
        for (int j = 0; j <= n; j++) {
            double complex t = a[col][j];
            a[col][j] = a[piv][j];
            a[piv][j] = t;
        }
        for (int r = 0; r < n; r++) {
            if (r == col)
                continue;
            double complex factor = a[r][col] / a[col][col];
            for (int j = col; j <= n; j++)
                a[r][j] -= factor * a[col][j];
        }
    }
    double complex t = model->cell_stiffness * a[0][n] / a[0][0];
    *magnitude = cabs(t);
    *phase = carg(t);
}

int felds_cell_chain(const struct felds_config *cfg, struct felds_cell_chain *out,
                     struct felds_error *err)
{
    const struct felds_load_cells *lc = &cfg->load_cells;
    const char *missing = isnan(lc->excitation)        ? "load_cells.excitation"
                          : isnan(lc->sensitivity)     ? "load_cells.sensitivity"
                          : isnan(lc->amplifier_range) ? "load_cells.amplifier_range"
                          : lc->adc_bits < 1           ? "load_cells.adc_bits"
                          : isnan(cfg->sec.load_cells.capacity) ? "sec.load_cells.capacity"
                                                               : NULL;
    if (missing)
        return need(err, missing);
    double signal = lc->sensitivity * lc->excitation; /* V at the rated load */
    out->gain = lc->amplifier_range / signal;
    out->lsb = 2.0 * lc->amplifier_range / ldexp(1.0, lc->adc_bits);
    out->resolution = cfg->sec.load_cells.capacity * out->lsb / lc->amplifier_range;
    out->full_scale = cfg->sec.load_cells.capacity * FELDS_G0;
    return FELDS_OK;
}

double felds_cell_record(const struct felds_config *cfg, const struct felds_cell_chain *chain,
                         double f)
{
    double range = cfg->load_cells.amplifier_range;
    double v = f / chain->full_scale * range;
    v = fmax(-range, fmin(range - chain->lsb, v));
    return chain->lsb * floor(v / chain->lsb + 0.5);
}
