/* felds — marching squares. */
#include "felds/contour.h"

#include <stdlib.h>

/* Where the line crosses the edge between corner values a and b (0..1 from a). */
static double crossing(double a, double b, double level)
{
    return (level - a) / (b - a);
}

int felds_contour(const double *v, int nx, int nz, double x0, double x1, double z0, double z1,
                  double level, struct felds_segment **out, int *count, struct felds_error *err)
{
    *out = NULL;
    *count = 0;
    if (nx < 2 || nz < 2)
        return felds_error_set(err, FELDS_ERR_INVALID, "a contour needs a 2 x 2 grid at least");
    double dx = (x1 - x0) / (nx - 1), dz = (z1 - z0) / (nz - 1);
    int cap = 0;
    for (int iz = 0; iz + 1 < nz; iz++)
        for (int ix = 0; ix + 1 < nx; ix++) {
            /* corners counter-clockwise from (ix, iz); edges 0 bottom, 1 right, 2 top, 3 left */
            double c[4] = {v[iz * nx + ix], v[iz * nx + ix + 1], v[(iz + 1) * nx + ix + 1],
                           v[(iz + 1) * nx + ix]};
            int mask = 0;
            for (int k = 0; k < 4; k++)
                mask |= (c[k] >= level) << k;
            if (mask == 0 || mask == 15)
                continue;
            double px[4], pz[4], bx = x0 + ix * dx, bz = z0 + iz * dz;
            px[0] = bx + dx * crossing(c[0], c[1], level), pz[0] = bz;
            px[1] = bx + dx, pz[1] = bz + dz * crossing(c[1], c[2], level);
            px[2] = bx + dx * crossing(c[3], c[2], level), pz[2] = bz + dz;
            px[3] = bx, pz[3] = bz + dz * crossing(c[0], c[3], level);
            int edges[4], ne = 0;
            for (int k = 0; k < 4; k++)
                if (((mask >> k) & 1) != ((mask >> ((k + 1) % 4)) & 1))
                    edges[ne++] = k; /* edge k joins corners k and k+1 */
            if (ne == 4) {
                /* a saddle: when corner 0 is on the centre's side, the line cuts off corners
                 * 1 (edges 0, 1) and 3 (edges 2, 3); otherwise corners 0 (3, 0) and 2 (1, 2) */
                double mean = 0.25 * (c[0] + c[1] + c[2] + c[3]);
                if (((mask & 1) != 0) != (mean >= level))
                    edges[0] = 3, edges[1] = 0, edges[2] = 1, edges[3] = 2;
            }
            for (int s = 0; s + 1 < ne; s += 2) {
                if (*count == cap) {
                    struct felds_segment *grown =
                        realloc(*out, sizeof **out * (size_t)(cap = 2 * cap + 64));
                    if (!grown) {
                        free(*out);
                        *out = NULL;
                        *count = 0;
                        return felds_error_set(err, FELDS_ERR_NOMEM, "out of memory");
                    }
                    *out = grown;
                }
                struct felds_segment *seg = &(*out)[(*count)++];
                seg->x[0] = px[edges[s]], seg->z[0] = pz[edges[s]];
                seg->x[1] = px[edges[s + 1]], seg->z[1] = pz[edges[s + 1]];
            }
        }
    return FELDS_OK;
}

void felds_contour_free(struct felds_segment *segments)
{
    free(segments);
}
