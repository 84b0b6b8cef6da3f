/* felds — a camera: pinhole, lens distortion, pose, and what a sphere looks like through it. */
#include "felds/camera.h"
#include "felds/constants.h"
#include "felds/output.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "yamlin.h"

#include "internal.h"

static int normalise3(double a[3])
{
    double n = sqrt(felds_dot3(a, a));
    if (!(n > 0))
        return -1;
    a[0] /= n, a[1] /= n, a[2] /= n;
    return 0;
}

int felds_camera_look_at(struct felds_camera_spec *cam, const double position[3],
                         const double target[3], double roll, struct felds_error *err)
{
    double forward[3] = {target[0] - position[0], target[1] - position[1],
                         target[2] - position[2]};
    if (normalise3(forward) != 0)
        return felds_error_set(err, FELDS_ERR_INVALID, "the camera looks at its own position");
    /* The image's v runs down, away from the magnet: +z, or -x when looking along z. */
    double hint[3] = {0, 0, 1};
    if (fabs(forward[2]) > 0.999)
        hint[0] = -1, hint[2] = 0;
    double down[3], right[3];
    double along = felds_dot3(hint, forward);
    for (int i = 0; i < 3; i++)
        down[i] = hint[i] - along * forward[i];
    normalise3(down);
    felds_cross3(down, forward, right);
    double c = cos(roll), s = sin(roll);
    for (int i = 0; i < 3; i++) {
        cam->R[0][i] = c * right[i] + s * down[i];
        cam->R[1][i] = -s * right[i] + c * down[i];
        cam->R[2][i] = forward[i];
    }
    for (int i = 0; i < 3; i++) {
        cam->position[i] = position[i];
        cam->t[i] = -felds_dot3(cam->R[i], position);
    }
    return FELDS_OK;
}

void felds_camera_distort(const struct felds_camera_spec *cam, double x, double y, double *xd,
                          double *yd)
{
    double r2 = x * x + y * y;
    double radial = 1 + r2 * (cam->k1 + r2 * (cam->k2 + r2 * cam->k3));
    *xd = x * radial + 2 * cam->p1 * x * y + cam->p2 * (r2 + 2 * x * x);
    *yd = y * radial + cam->p1 * (r2 + 2 * y * y) + 2 * cam->p2 * x * y;
}

int felds_camera_undistort(const struct felds_camera_spec *cam, double xd, double yd, double *x,
                           double *y)
{
    double px = xd, py = yd;
    for (int it = 0; it < 50; it++) {
        double r2 = px * px + py * py;
        double radial = 1 + r2 * (cam->k1 + r2 * (cam->k2 + r2 * cam->k3));
        double dradial = cam->k1 + r2 * (2 * cam->k2 + 3 * r2 * cam->k3); /* d radial / d r2 */
        double fx, fy;
        felds_camera_distort(cam, px, py, &fx, &fy);
        fx -= xd, fy -= yd;
        double a = radial + 2 * px * px * dradial + 2 * cam->p1 * py + 6 * cam->p2 * px;
        double b = 2 * px * py * dradial + 2 * cam->p1 * px + 2 * cam->p2 * py;
        double d = radial + 2 * py * py * dradial + 6 * cam->p1 * py + 2 * cam->p2 * px;
        double det = a * d - b * b;
        if (!(fabs(det) > 1e-300))
            break;
        double dx = (d * fx - b * fy) / det, dy = (a * fy - b * fx) / det;
        px -= dx, py -= dy;
        if (fabs(dx) + fabs(dy) < 1e-12 * (1 + fabs(px) + fabs(py))) {
            *x = px, *y = py;
            return 0;
        }
    }
    *x = px, *y = py;
    return -1;
}

double felds_camera_project(const struct felds_camera_spec *cam, const double X[3], double uv[2])
{
    double c[3];
    for (int i = 0; i < 3; i++)
        c[i] = felds_dot3(cam->R[i], X) + cam->t[i];
    if (!(c[2] > 0))
        return c[2];
    double xd, yd;
    felds_camera_distort(cam, c[0] / c[2], c[1] / c[2], &xd, &yd);
    uv[0] = cam->fx * xd + cam->cx;
    uv[1] = cam->fy * yd + cam->cy;
    return c[2];
}

int felds_camera_ray(const struct felds_camera_spec *cam, double u, double v, double dir[3])
{
    double x, y;
    int st = felds_camera_undistort(cam, (u - cam->cx) / cam->fx, (v - cam->cy) / cam->fy, &x, &y);
    double c[3] = {x, y, 1};
    for (int i = 0; i < 3; i++)
        dir[i] = cam->R[0][i] * c[0] + cam->R[1][i] * c[1] + cam->R[2][i] * c[2];
    normalise3(dir);
    return st;
}

void felds_camera_matrix(const struct felds_camera_spec *cam, double P[3][4])
{
    const double K[3][3] = {{cam->fx, 0, cam->cx}, {0, cam->fy, cam->cy}, {0, 0, 1}};
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 4; j++) {
            P[i][j] = 0;
            for (int k = 0; k < 3; k++)
                P[i][j] += K[i][k] * (j < 3 ? cam->R[k][j] : cam->t[k]);
        }
}

int felds_camera_sphere(const struct felds_camera_spec *cam, const double centre[3], double r,
                        struct felds_sphere_image *out)
{
    enum { N = 720 }; /* the polygon's area is then short of the curve's by 1e-5 */
    double w[3] = {centre[0] - cam->position[0], centre[1] - cam->position[1],
                   centre[2] - cam->position[2]};
    double d = sqrt(felds_dot3(w, w));
    if (!(d > r))
        return -1;
    normalise3(w);
    double e1[3], e2[3], helper[3] = {fabs(w[0]) < 0.9 ? 1 : 0, fabs(w[0]) < 0.9 ? 0 : 1, 0};
    felds_cross3(w, helper, e1);
    normalise3(e1);
    felds_cross3(w, e1, e2);
    double sin_a = r / d, cos_a = sqrt(1 - sin_a * sin_a), reach = sqrt(d * d - r * r);
    double uv[N][2];
    for (int k = 0; k < N; k++) {
        double phi = 2 * FELDS_PI * k / N, p[3];
        for (int i = 0; i < 3; i++)
            p[i] = cam->position[i] +
                   reach * (cos_a * w[i] + sin_a * (cos(phi) * e1[i] + sin(phi) * e2[i]));
        if (!(felds_camera_project(cam, p, uv[k]) > 0))
            return -1;
    }
    double area = 0, cu = 0, cv = 0;
    for (int k = 0; k < N; k++) {
        const double *a = uv[k], *b = uv[(k + 1) % N];
        double cr = a[0] * b[1] - b[0] * a[1];
        area += cr, cu += (a[0] + b[0]) * cr, cv += (a[1] + b[1]) * cr;
    }
    area *= 0.5;
    double c[2];
    if (!(felds_camera_project(cam, centre, c) > 0) || area == 0)
        return -1;
    out->u = c[0], out->v = c[1];
    out->area_u = cu / (6 * area);
    out->area_v = cv / (6 * area);
    out->radius = sqrt(fabs(area) / FELDS_PI);
    out->r_min = INFINITY, out->r_max = 0;
    for (int k = 0; k < N; k++) {
        double r = hypot(uv[k][0] - out->area_u, uv[k][1] - out->area_v);
        out->r_min = fmin(out->r_min, r), out->r_max = fmax(out->r_max, r);
    }
    return 0;
}

/* ---- from the experiment ---------------------------------------------------------------- */

static double or_default(double v, double def)
{
    return isnan(v) ? def : v;
}

/* The radius, in normalised image units, of the image's farthest corner. */
static double corner_radius(const struct felds_camera_spec *cam)
{
    double best = 0;
    for (int k = 0; k < 4; k++) {
        double u = (k & 1) ? cam->width - 0.5 : -0.5, v = (k & 2) ? cam->height - 0.5 : -0.5;
        best = fmax(best, hypot((u - cam->cx) / cam->fx, (v - cam->cy) / cam->fy));
    }
    return best;
}

/* 1 when the lens's distorted radius keeps growing with the radius until it reaches the
 * image's corners (a lens that folds would show one point twice). */
static int lens_unfolds(const struct felds_camera_spec *cam)
{
    double target = corner_radius(cam), prev = 0;
    for (int i = 1; i <= 20000; i++) {
        double r = 1e-3 * i, r2 = r * r;
        double radial = r * (1 + r2 * (cam->k1 + r2 * (cam->k2 + r2 * cam->k3)));
        if (!(radial > prev))
            return 0;
        if (radial >= target)
            return 1;
        prev = radial;
    }
    return 0;
}

static int missing(struct felds_error *err, const struct felds_config *cfg,
                   const struct felds_camera *c, const char *key)
{
    char full[FELDS_ERROR_KEY_MAX];
    snprintf(full, sizeof full, "cameras.%s.%s", c->name, key);
    felds_error_set(err, FELDS_ERR_MISSING, "a camera needs its position, look_at and focal length");
    felds_error_locate(err, cfg->source, 0, full);
    return FELDS_ERR_MISSING;
}

int felds_camera_from_config(const struct felds_config *cfg, int index,
                             struct felds_camera_spec *out, struct felds_error *err)
{
    if (index < 0 || index >= cfg->n_cameras)
        return felds_error_set(err, FELDS_ERR_INVALID, "no camera %d", index);
    const struct felds_camera *c = &cfg->cameras[index];
    static const char *const position_keys[] = {"x", "y", "z"};
    static const char *const look_keys[] = {"look_x", "look_y", "look_z"};
    for (int i = 0; i < 3; i++) {
        if (isnan(c->position[i]))
            return missing(err, cfg, c, position_keys[i]);
        if (isnan(c->look_at[i]))
            return missing(err, cfg, c, look_keys[i]);
    }
    if (isnan(c->focal_length))
        return missing(err, cfg, c, "focal_length");
    const char *bad = c->width > FELDS_CAMERA_MAX_SIZE    ? "width"
                      : c->height > FELDS_CAMERA_MAX_SIZE ? "height"
                      : c->exposure > 1 / c->fps          ? "exposure"
                                                          : NULL;
    if (bad) {
        char full[FELDS_ERROR_KEY_MAX];
        snprintf(full, sizeof full, "cameras.%s.%s", c->name, bad);
        if (bad[0] == 'e')
            felds_error_set(err, FELDS_ERR_RANGE, "the exposure cannot outlast the frame (%g s)",
                            1 / c->fps);
        else
            felds_error_set(err, FELDS_ERR_RANGE, "must be <= %d pixels", FELDS_CAMERA_MAX_SIZE);
        felds_error_locate(err, cfg->source, 0, full);
        return FELDS_ERR_RANGE;
    }
    memset(out, 0, sizeof *out);
    snprintf(out->name, sizeof out->name, "%s", c->name);
    out->width = c->width, out->height = c->height, out->fps = c->fps;
    out->exposure = or_default(c->exposure, 0.5 / c->fps);
    out->start = or_default(c->start, 0);
    out->fx = c->focal_length;
    out->fy = c->focal_length * or_default(c->aspect, 1);
    out->cx = or_default(c->cx, 0.5 * (c->width - 1));
    out->cy = or_default(c->cy, 0.5 * (c->height - 1));
    out->k1 = or_default(c->k1, 0), out->k2 = or_default(c->k2, 0), out->k3 = or_default(c->k3, 0);
    out->p1 = or_default(c->p1, 0), out->p2 = or_default(c->p2, 0);
    out->read_noise = or_default(c->read_noise, 1);
    out->gain = or_default(c->gain, 4);
    char key[FELDS_ERROR_KEY_MAX];
    snprintf(key, sizeof key, "cameras.%s", c->name);
    int st = felds_camera_look_at(out, c->position, c->look_at, or_default(c->roll, 0), err);
    if (st == FELDS_OK && !lens_unfolds(out))
        st = felds_error_set(err, FELDS_ERR_INVALID,
                             "the lens distortion (k1, k2, k3) folds the image before its corners");
    if (st != FELDS_OK)
        felds_error_locate(err, cfg->source, c->line[0], key);
    return st;
}

/* ---- camera.yaml -------------------------------------------------------------------------- */

static void yaml_row(FILE *f, const double *v, int n)
{
    fputc('[', f);
    for (int i = 0; i < n; i++)
        fprintf(f, "%s%.17g", i ? ", " : "", v[i]);
    fputc(']', f);
}

static void yaml_matrix(FILE *f, const char *key, const double *m, int rows, int cols)
{
    fprintf(f, "%s:\n", key);
    for (int i = 0; i < rows; i++) {
        fputs("  - ", f);
        yaml_row(f, m + i * cols, cols);
        fputc('\n', f);
    }
}

int felds_camera_write_yaml(const struct felds_camera_spec *cam, const char *path,
                            struct felds_error *err)
{
    struct felds_outfile of;
    int st = felds_outfile_open(&of, path, err);
    if (st != FELDS_OK)
        return st;
    FILE *f = of.fp;
    double K[3][3] = {{cam->fx, 0, cam->cx}, {0, cam->fy, cam->cy}, {0, 0, 1}}, P[3][4];
    felds_camera_matrix(cam, P);
    fprintf(f, "# felds camera: pinhole with Brown-Conrady distortion (docs/sensors.md).\n"
               "# X_c = R X + t; (x, y) = X_c/Z_c distorted; u = fx x_d + cx, v = fy y_d + cy;\n"
               "# the centre of the top-left pixel is (0, 0). P = K [R | t] without distortion.\n");
    fprintf(f, "name: %s\nwidth: %d\nheight: %d\nfps: %.17g\nexposure_s: %.17g\n",
            cam->name, cam->width, cam->height, cam->fps, cam->exposure);
    yaml_matrix(f, "K", &K[0][0], 3, 3);
    fprintf(f, "distortion: {k1: %.17g, k2: %.17g, p1: %.17g, p2: %.17g, k3: %.17g}\n", cam->k1,
            cam->k2, cam->p1, cam->p2, cam->k3);
    yaml_matrix(f, "R", &cam->R[0][0], 3, 3);
    fputs("t_m: ", f);
    yaml_row(f, cam->t, 3);
    fputs("\nposition_m: ", f);
    yaml_row(f, cam->position, 3);
    fputc('\n', f);
    yaml_matrix(f, "P", &P[0][0], 3, 4);
    fprintf(f, "read_noise_dn: %.17g\ngain_e_per_dn: %.17g\n", cam->read_noise, cam->gain);
    if (ferror(f)) {
        felds_outfile_abort(&of);
        felds_error_set(err, FELDS_ERR_IO, "cannot write");
        felds_error_locate(err, path, 0, NULL);
        return FELDS_ERR_IO;
    }
    return felds_outfile_commit(&of, err);
}

/* ---- camera.yaml back ------------------------------------------------------------------------ */

/* A sequence of n numbers (or a matrix's rows of n numbers each, rows > 1). */
static int yaml_numbers(struct felds_yaml_in *in, yaml_node_t *node, const char *key, int rows,
                        int n, double *out)
{
    if (!node)
        return felds_yaml_fail(in, NULL, key, FELDS_ERR_MISSING, "required in a camera.yaml");
    if (node->type != YAML_SEQUENCE_NODE ||
        node->data.sequence.items.top - node->data.sequence.items.start != (rows > 1 ? rows : n))
        return felds_yaml_fail(in, node, key, FELDS_ERR_SYNTAX,
                         rows > 1 ? "a matrix of the wrong shape" : "a list of the wrong length");
    for (int r = 0; r < (rows > 1 ? rows : 1); r++) {
        yaml_node_t *row = rows > 1 ? yaml_document_get_node(&in->doc,
                                                             node->data.sequence.items.start[r])
                                    : node;
        if (rows > 1) {
            int st = yaml_numbers(in, row, key, 1, n, out + r * n);
            if (st != FELDS_OK)
                return st;
            continue;
        }
        for (int i = 0; i < n; i++) {
            int st = felds_yaml_number(in, yaml_document_get_node(&in->doc, row->data.sequence.items.start[i]),
                                 key, &out[i]);
            if (st != FELDS_OK)
                return st;
        }
    }
    return FELDS_OK;
}

static int camera_from_yaml(struct felds_yaml_in *in, yaml_node_t *root,
                            struct felds_camera_spec *cam)
{
    memset(cam, 0, sizeof *cam);
    double w, h, K[9], t[3];
    static const char *const keys[] = {"name", "width", "height", "fps", "exposure_s", "K",
                                       "distortion", "R", "t_m", "position_m", "P",
                                       "read_noise_dn", "gain_e_per_dn", NULL};
    int st = felds_yaml_known_keys(in, root, keys, "");
    if (st != FELDS_OK)
        return st;
    if ((st = felds_yaml_number(in, felds_yaml_lookup(in, root, "width"), "width", &w)) ||
        (st = felds_yaml_number(in, felds_yaml_lookup(in, root, "height"), "height", &h)) ||
        (st = yaml_numbers(in, felds_yaml_lookup(in, root, "K"), "K", 3, 3, K)) ||
        (st = yaml_numbers(in, felds_yaml_lookup(in, root, "R"), "R", 3, 3, &cam->R[0][0])) ||
        (st = yaml_numbers(in, felds_yaml_lookup(in, root, "t_m"), "t_m", 1, 3, t)))
        return st;
    if (!(w >= 1 && w <= FELDS_CAMERA_MAX_SIZE && h >= 1 && h <= FELDS_CAMERA_MAX_SIZE) ||
        w != floor(w) || h != floor(h))
        return felds_yaml_fail(in, felds_yaml_lookup(in, root, "width"), "width", FELDS_ERR_INVALID,
                         "the size must be whole pixels, 1 to 16384");
    cam->width = (int)w, cam->height = (int)h;
    if (!(K[0] > 0 && K[4] > 0) || fabs(K[1]) > 1e-9 * K[0] || K[3] != 0 || K[6] != 0 ||
        K[7] != 0 || K[8] != 1)
        return felds_yaml_fail(in, felds_yaml_lookup(in, root, "K"), "K", FELDS_ERR_INVALID,
                         "K must be [[fx, 0, cx], [0, fy, cy], [0, 0, 1]] with fx, fy > 0");
    cam->fx = K[0], cam->cx = K[2], cam->fy = K[4], cam->cy = K[5];
    for (int i = 0; i < 3; i++) /* R R^T = I and det R = 1, to rounding */
        for (int j = 0; j < 3; j++)
            if (fabs(felds_dot3(cam->R[i], cam->R[j]) - (i == j)) > 1e-6)
                return felds_yaml_fail(in, felds_yaml_lookup(in, root, "R"), "R", FELDS_ERR_INVALID,
                                 "R is not a rotation");
    double c[3];
    felds_cross3(cam->R[0], cam->R[1], c);
    if (felds_dot3(c, cam->R[2]) < 0)
        return felds_yaml_fail(in, felds_yaml_lookup(in, root, "R"), "R", FELDS_ERR_INVALID,
                         "R is a reflection, not a rotation");
    memcpy(cam->t, t, sizeof t);
    for (int i = 0; i < 3; i++)
        cam->position[i] = -(cam->R[0][i] * t[0] + cam->R[1][i] * t[1] + cam->R[2][i] * t[2]);
    /* what may be there */
    yaml_node_t *name = felds_yaml_lookup(in, root, "name");
    if (name && name->type == YAML_SCALAR_NODE)
        snprintf(cam->name, sizeof cam->name, "%s", (const char *)name->data.scalar.value);
    struct {
        const char *key;
        double *v;
    } optional[] = {{"fps", &cam->fps}, {"exposure_s", &cam->exposure},
                    {"read_noise_dn", &cam->read_noise}, {"gain_e_per_dn", &cam->gain}};
    for (size_t i = 0; i < sizeof optional / sizeof optional[0]; i++) {
        yaml_node_t *v = felds_yaml_lookup(in, root, optional[i].key);
        if (v && (st = felds_yaml_number(in, v, optional[i].key, optional[i].v)) != FELDS_OK)
            return st;
    }
    yaml_node_t *d = felds_yaml_lookup(in, root, "distortion");
    if (d && d->type != YAML_MAPPING_NODE)
        return felds_yaml_fail(in, d, "distortion", FELDS_ERR_SYNTAX, "a mapping {k1, k2, p1, p2, k3}");
    static const char *const terms[6] = {"k1", "k2", "p1", "p2", "k3", NULL};
    static const double bound[5] = {1, 100, 1, 1, 100}; /* as an experiment's camera takes */
    double *slot[5] = {&cam->k1, &cam->k2, &cam->p1, &cam->p2, &cam->k3};
    if (d && (st = felds_yaml_known_keys(in, d, terms, "distortion")) != FELDS_OK)
        return st;
    for (int i = 0; d && i < 5; i++) {
        yaml_node_t *v = felds_yaml_lookup(in, d, terms[i]);
        char key[32];
        snprintf(key, sizeof key, "distortion.%s", terms[i]);
        if (v && (st = felds_yaml_number(in, v, key, slot[i])) != FELDS_OK)
            return st;
        if (!(fabs(*slot[i]) <= bound[i]))
            return felds_yaml_fail(in, v, key, FELDS_ERR_RANGE,
                             i == 0 ? "beyond +-1: no lens felds models distorts so"
                                    : "beyond what a lens's fit gives (+-100 for k2, k3; +-1 "
                                      "for p1, p2)");
    }
    return FELDS_OK;
}

int felds_camera_read_yaml(const char *path, struct felds_camera_spec *cam,
                           struct felds_error *err)
{
    struct felds_yaml_in in;
    yaml_node_t *root;
    int st = felds_yaml_load(path, "a camera.yaml", &in, &root, err);
    if (st != FELDS_OK)
        return st;
    st = camera_from_yaml(&in, root, cam);
    felds_yaml_free(&in);
    return st;
}
