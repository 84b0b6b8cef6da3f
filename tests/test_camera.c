/* Cameras and the renderer: the projection against P and a hand-built pinhole, the lens
 * round trip, the sphere's image against its closed form, and a rendered probe's coverage
 * centroid and area against the camera's own prediction of its silhouette. */
#include "felds_test.h"

#include "felds/camera.h"
#include "felds/constants.h"
#include "felds/render.h"

#include <stdlib.h>
#include <string.h>

static struct felds_camera_spec test_camera(double k1)
{
    struct felds_camera_spec cam = {.width = 256, .height = 256, .fps = 1000, .exposure = 1e-3,
                                    .fx = 600, .fy = 603, .cx = 127.3, .cy = 128.9, .k1 = k1,
                                    .read_noise = 0, .gain = 1e12};
    strcpy(cam.name, "test");
    double pos[3] = {0.4, 0.05, 0.12}, target[3] = {0, 0, 0.1};
    assert_int_equal(felds_camera_look_at(&cam, pos, target, 0.1, NULL), FELDS_OK);
    return cam;
}

static void test_projection_matches_P(void **state)
{
    (void)state;
    struct felds_camera_spec cam = test_camera(0);
    double P[3][4];
    felds_camera_matrix(&cam, P);
    const double X[3] = {0.02, -0.03, 0.15};
    double uv[2], h[3];
    assert_true(felds_camera_project(&cam, X, uv) > 0);
    for (int i = 0; i < 3; i++)
        h[i] = P[i][0] * X[0] + P[i][1] * X[1] + P[i][2] * X[2] + P[i][3];
    assert_abs(h[0] / h[2], uv[0], 1e-9);
    assert_abs(h[1] / h[2], uv[1], 1e-9);
    /* the target is seen on the line of sight, rolled about it: at the principal point */
    const double target[3] = {0, 0, 0.1};
    assert_true(felds_camera_project(&cam, target, uv) > 0);
    assert_abs(uv[0], cam.cx, 1e-9);
    assert_abs(uv[1], cam.cy, 1e-9);
}

static void test_image_up_is_the_magnet(void **state)
{
    (void)state;
    struct felds_camera_spec cam = {.fx = 500, .fy = 500, .cx = 100, .cy = 100};
    double pos[3] = {0.5, 0, 0.1}, target[3] = {0, 0, 0.1}, above[3] = {0, 0, 0.05};
    double right[3] = {0, 0.05, 0.1}, uv[2];
    assert_int_equal(felds_camera_look_at(&cam, pos, target, 0, NULL), FELDS_OK);
    felds_camera_project(&cam, above, uv); /* towards the magnet: up the image */
    assert_abs(uv[0], 100, 1e-9);
    assert_abs(uv[1], 100 - 500 * 0.05 / 0.5, 1e-9);
    felds_camera_project(&cam, right, uv); /* upside down, looking at -x: +y is to the left */
    assert_abs(uv[0], 100 - 500 * 0.05 / 0.5, 1e-9);
    assert_int_equal(felds_camera_look_at(&cam, pos, pos, 0, NULL), FELDS_ERR_INVALID);
}

static void test_lens_round_trip(void **state)
{
    (void)state;
    struct felds_camera_spec cam = test_camera(-0.18);
    cam.k2 = 0.03, cam.p1 = 4e-4, cam.p2 = -3e-4;
    for (double x = -1.1; x <= 1.1; x += 0.1)
        for (double y = -0.8; y <= 0.8; y += 0.1) {
            double xd, yd, bx, by;
            felds_camera_distort(&cam, x, y, &xd, &yd);
            assert_int_equal(felds_camera_undistort(&cam, xd, yd, &bx, &by), 0);
            assert_abs(bx, x, 1e-11);
            assert_abs(by, y, 1e-11);
        }
    /* a ray through a pixel projects back onto it */
    double d[3], X[3], uv[2];
    felds_camera_ray(&cam, 17.25, 240.5, d);
    for (int i = 0; i < 3; i++)
        X[i] = cam.position[i] + 0.37 * d[i];
    felds_camera_project(&cam, X, uv);
    assert_abs(uv[0], 17.25, 1e-8);
    assert_abs(uv[1], 240.5, 1e-8);
}

/* On the optical axis the silhouette is a circle of radius f tan(asin(r / d)). */
static void test_sphere_on_axis(void **state)
{
    (void)state;
    struct felds_camera_spec cam = test_camera(0);
    cam.fy = cam.fx;
    double d = 0.3, r = 0.025, c[3];
    for (int i = 0; i < 3; i++)
        c[i] = cam.position[i] + d * cam.R[2][i];
    struct felds_sphere_image im;
    assert_int_equal(felds_camera_sphere(&cam, c, r, &im), 0);
    double expected = cam.fx * r / sqrt(d * d - r * r);
    assert_rel(im.radius, expected, 2e-5);
    assert_abs(im.r_min, expected, 1e-3);
    assert_abs(im.r_max, expected, 1e-3);
    assert_abs(im.area_u, cam.cx, 1e-9);
    assert_abs(im.u, cam.cx, 1e-9);
    /* a camera inside the sphere sees no silhouette */
    assert_int_equal(felds_camera_sphere(&cam, cam.position, r, &im), -1);
}

/* ---- the renderer -------------------------------------------------------------------------- */

struct still_probe {
    double row[FELDS_TRAJECTORY_COLUMNS];
    struct felds_trajectory tr;
    struct felds_scene scene;
};

static void place_probe(struct still_probe *p, const double at[3], unsigned long long seed)
{
    memset(p, 0, sizeof *p);
    memcpy(p->row + 1, at, 3 * sizeof(double));
    p->tr = (struct felds_trajectory){.dt = 1e-3, .n = 1, .cap = 1, .rows = p->row};
    p->scene = (struct felds_scene){.path = &p->tr, .probe_radius = 0.02, .face_radius = 0.04,
                                    .magnet_length = 0.03, .seed = seed};
}

static unsigned char *render(const struct felds_camera_spec *cam, const double at[3],
                             unsigned long long seed)
{
    struct still_probe p;
    place_probe(&p, at, seed);
    struct felds_render_view *view;
    assert_int_equal(felds_render_view_create(cam, &p.scene, &view, NULL), FELDS_OK);
    unsigned char *px = malloc((size_t)cam->width * cam->height);
    assert_int_equal(felds_render_frame(view, &p.scene, 0, 0, px, NULL), FELDS_OK);
    felds_render_view_free(view);
    return px;
}

/* The probe's coverage of each pixel from renders whose walls differ (seeds 1 to 4), each
 * against the same wall without the probe: I = c S + (1 - c) B, so that for two walls a, b
 * I_a - I_b = (1 - c) (B_a - B_b); each pixel takes the pair of walls that differ most there.
 * Gives the coverage's centroid and the radius of its area. */
static void rendered_disc(const struct felds_camera_spec *cam, const double at[3], double *cu,
                          double *cv, double *radius)
{
    enum { WALLS = 4 };
    const double away[3] = {3, 0, 0.1}; /* behind the lens: not drawn */
    unsigned char *b[WALLS], *in[WALLS];
    for (int w = 0; w < WALLS; w++)
        b[w] = render(cam, away, w + 1), in[w] = render(cam, at, w + 1);
    double sum = 0, su = 0, sv = 0;
    for (int v = 0; v < cam->height; v++)
        for (int u = 0; u < cam->width; u++) {
            size_t k = (size_t)v * cam->width + u;
            double db = 0, di = 0, c;
            int changed = 0;
            for (int x = 0; x < WALLS; x++) {
                changed |= in[x][k] != b[x][k];
                for (int y = x + 1; y < WALLS; y++)
                    if (fabs((double)b[x][k] - b[y][k]) > fabs(db))
                        db = (double)b[x][k] - b[y][k], di = (double)in[x][k] - in[y][k];
            }
            if (fabs(db) >= 10)
                c = fmin(1, fmax(0, 1 - di / db));
            else /* the walls look alike here: covered when any render changed */
                c = changed;
            sum += c, su += c * u, sv += c * v;
        }
    *cu = su / sum, *cv = sv / sum, *radius = sqrt(sum / FELDS_PI);
    for (int w = 0; w < WALLS; w++)
        free(b[w]), free(in[w]);
}

static void test_rendered_probe_matches_its_image(void **state)
{
    (void)state;
    struct felds_camera_spec cam = test_camera(-0.05);
    const double at[3] = {0.01, 0.004, 0.1};
    double cu, cv, radius;
    rendered_disc(&cam, at, &cu, &cv, &radius);
    struct felds_sphere_image im;
    assert_int_equal(felds_camera_sphere(&cam, at, 0.02, &im), 0);
    assert_abs(cu, im.area_u, 0.1);
    assert_abs(cv, im.area_v, 0.1);
    assert_abs(radius, im.radius, 0.15);
}

/* Without distortion the exported matrix projects the probe's centre onto the rendered disc's
 * centre (near the axis, where perspective moves the disc's centre by 0.05 px). */
static void test_matrix_lands_on_the_rendered_centre(void **state)
{
    (void)state;
    struct felds_camera_spec cam = test_camera(0);
    const double at[3] = {0.01, 0.004, 0.1};
    double cu, cv, radius, P[3][4], h[3];
    rendered_disc(&cam, at, &cu, &cv, &radius);
    felds_camera_matrix(&cam, P);
    for (int i = 0; i < 3; i++)
        h[i] = P[i][0] * at[0] + P[i][1] * at[1] + P[i][2] * at[2] + P[i][3];
    assert_abs(h[0] / h[2], cu, 0.12);
    assert_abs(h[1] / h[2], cv, 0.12);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_projection_matches_P),
        cmocka_unit_test(test_image_up_is_the_magnet),
        cmocka_unit_test(test_lens_round_trip),
        cmocka_unit_test(test_sphere_on_axis),
        cmocka_unit_test(test_rendered_probe_matches_its_image),
        cmocka_unit_test(test_matrix_lands_on_the_rendered_centre),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
