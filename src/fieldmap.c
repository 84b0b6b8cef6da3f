/* felds — field maps of a magnet in the x-z plane. */
#include "felds/fieldmap.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

void felds_field_map_free(struct felds_field_map *map)
{
    free(map->table), free(map->b), free(map->psi), free(map->ux), free(map->uz);
    map->table = map->b = map->psi = map->ux = map->uz = NULL;
}

/* psi(x) = integral from the axis of |x'| B_z dx' along one row (which holds |x| B_z on
 * entry), mirrored for x < 0. */
static void flux_function(double *line, int nx, double step)
{
    double acc = 0;
    int mid = nx / 2;
    double left = line[mid];
    line[mid] = 0;
    for (int ix = mid + 1; ix < nx; ix++) {
        double here = line[ix];
        acc += 0.5 * step * (left + here);
        left = here;
        line[ix] = acc;
    }
    for (int ix = 0; ix < mid; ix++)
        line[ix] = line[nx - 1 - ix];
}

/* The force's direction at p where the sphere, centred there, clears the sources and the
 * face (the expansion converges); NaN elsewhere. */
static int force_direction(const struct felds_source *src, int n,
                           const struct felds_probe_spec *probe, const double p[3], double *ux,
                           double *uz, struct felds_error *err)
{
    *ux = *uz = NAN;
    if (felds_source_distance(src, n, p) <= 1.05 * probe->sphere.radius ||
        p[2] <= probe->sphere.radius)
        return FELDS_OK;
    double f[3];
    int st = felds_probe_force(src, n, probe, p, f, err);
    double m = hypot(f[0], f[2]); /* the direction only: |F| spans decades */
    if (st == FELDS_OK && m > 0)
        *ux = f[0] / m, *uz = f[2] / m;
    return st;
}

int felds_field_map_compute(const struct felds_source *src, int n,
                            const struct felds_sphere *sphere,
                            const struct felds_field_map_spec *spec, struct felds_field_map *map,
                            struct felds_error *err)
{
    memset(map, 0, sizeof *map);
    double step = spec->step;
    double x0 = -spec->extent_x, z0 = -spec->depth - 0.03, z1 = spec->extent_z;
    if (!(step > 0) || !(spec->extent_x > 0) || !(z1 > z0) ||
        2 * spec->extent_x / step * ((z1 - z0) / step) > 4e6)
        return felds_error_set(err, FELDS_ERR_INVALID, "the extent and step give no usable grid");
    int nx = (int)floor(2 * spec->extent_x / step + 1e-9) + 1;
    int nz = (int)floor((z1 - z0) / step + 1e-9) + 1;
    if (nx < 3 || nz < 3)
        return felds_error_set(err, FELDS_ERR_INVALID, "the extent and step give no usable grid");
    size_t np = (size_t)nx * nz;
    *map = (struct felds_field_map){nx, nz, (int)ceil(0.01 / step), x0, z0, step,
                                    malloc(sizeof(double) * 5 * np), malloc(sizeof(double) * np),
                                    malloc(sizeof(double) * np), malloc(sizeof(double) * np),
                                    malloc(sizeof(double) * np)};
    if (!map->table || !map->b || !map->psi || !map->ux || !map->uz) {
        felds_field_map_free(map);
        return felds_error_set(err, FELDS_ERR_NOMEM, "out of memory");
    }
    struct felds_probe_spec probe = {.model = FELDS_FORCE_MULTIPOLE, .tolerance = 1e-6};
    if (sphere)
        probe.sphere = *sphere;
    int st = FELDS_OK;
    for (int iz = 0; st == FELDS_OK && iz < nz; iz++) {
        double z = z0 + iz * step;
        for (int ix = 0; st == FELDS_OK && ix < nx; ix++) {
            double x = x0 + ix * step, p[3] = {x, 0, z}, bb[3];
            size_t k = (size_t)iz * nx + ix;
            felds_field(src, n, p, bb);
            map->b[k] = sqrt(bb[0] * bb[0] + bb[1] * bb[1] + bb[2] * bb[2]);
            double *row = map->table + 5 * k;
            row[0] = x, row[1] = z, row[2] = bb[0], row[3] = bb[2], row[4] = map->b[k];
            map->psi[k] = bb[2] * fabs(x);
            map->ux[k] = map->uz[k] = NAN;
            if (sphere && ix % map->arrow_step == 0 && iz % map->arrow_step == 0)
                st = force_direction(src, n, &probe, p, &map->ux[k], &map->uz[k], err);
        }
        flux_function(map->psi + (size_t)iz * nx, nx, step);
    }
    if (st != FELDS_OK)
        felds_field_map_free(map);
    return st;
}
