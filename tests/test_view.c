/* Views: known points land on the pixels geometry says they should (pixel centres at
 * +0.5, origin top-left, y down, vertical fov), rays invert projection, bad views fail. */
#include "../core/view.h"
#include "harness.h"

TEST(target_projects_to_the_image_centre_and_fov_is_vertical)
{
    view_cam c;
    const float eye[3] = {0, 1.5f, 10}, target[3] = {0, 1.5f, 0};
    CHECK_EQ_INT(view_setup(&c, eye, target, 60.0f, 1, 200, 100, NULL), LUX_OK);
    double p[3] = {0, 1.5, 0}, px, py, z;
    CHECK(view_project(&c, p, &px, &py, &z));
    CHECK_NEAR(px, 100.0, 1e-9);
    CHECK_NEAR(py, 50.0, 1e-9);
    CHECK_NEAR(z, 10.0, 1e-9);
    /* a point at the top edge of a 60 degree vertical fov: 10 tan 30 above the axis */
    double top[3] = {0, 1.5 + 10 * tan(3.14159265358979323846 / 6), 0};
    CHECK(view_project(&c, top, &px, &py, &z));
    CHECK_NEAR(py, 0.0, 1e-9);
    CHECK_NEAR(px, 100.0, 1e-9);
    /* horizontally the half-width is aspect * tan(30): +x is to the right */
    double right[3] = {2 * 10 * tan(3.14159265358979323846 / 6), 1.5, 0};
    CHECK(view_project(&c, right, &px, &py, &z));
    CHECK_NEAR(px, 200.0, 1e-9);
    /* the centre of pixel (0, 0) is half a pixel in from the corner */
    double h = 10 * tan(3.14159265358979323846 / 6), pxs = 2 * h / 100; /* metres per pixel at the target */
    double corner[3] = {-2 * h + 0.5 * pxs, 1.5 + h - 0.5 * pxs, 0};
    CHECK(view_project(&c, corner, &px, &py, &z));
    CHECK_NEAR(px, 0.5, 1e-9);
    CHECK_NEAR(py, 0.5, 1e-9);
    double behind[3] = {0, 1.5, 11};
    CHECK(!view_project(&c, behind, &px, &py, &z));
}

TEST(z_up_venue_keeps_z_up_in_the_image)
{
    view_cam c;
    const float eye[3] = {0, -10, 2}, target[3] = {0, 0, 2};
    CHECK_EQ_INT(view_setup(&c, eye, target, 40.0f, 2, 64, 64, NULL), LUX_OK);
    double hi[3] = {0, 0, 3}, px, py, z;
    CHECK(view_project(&c, hi, &px, &py, &z));
    CHECK(py < 32.0);
    double rt[3] = {1, 0, 2};
    CHECK(view_project(&c, rt, &px, &py, &z));
    CHECK(px > 32.0);
    /* straight down the up axis still gives a frame */
    const float top[3] = {0, 0, 10}, floor0[3] = {0, 0, 0};
    CHECK_EQ_INT(view_setup(&c, top, floor0, 40.0f, 2, 64, 64, NULL), LUX_OK);
    CHECK_NEAR(c.up[0] * c.up[0] + c.up[1] * c.up[1] + c.up[2] * c.up[2], 1.0, 1e-12);
}

TEST(ray_through_a_projected_point_passes_through_it)
{
    view_cam c;
    const float eye[3] = {1, 2, 3}, target[3] = {-2, 0.5f, -4};
    CHECK_EQ_INT(view_setup(&c, eye, target, 75.0f, 1, 320, 240, NULL), LUX_OK);
    const double pts[3][3] = {{-1, 1, -2}, {0.3, 0.1, -1}, {-3, 2, -6}};
    for (int i = 0; i < 3; i++) {
        double px, py, z, dir[3];
        CHECK(view_project(&c, pts[i], &px, &py, &z));
        view_ray(&c, px, py, dir);
        double r[3] = {pts[i][0] - c.eye[0], pts[i][1] - c.eye[1], pts[i][2] - c.eye[2]};
        double len = sqrt(r[0] * r[0] + r[1] * r[1] + r[2] * r[2]);
        for (int k = 0; k < 3; k++)
            CHECK_NEAR(dir[k], r[k] / len, 1e-12);
    }
}

TEST(gl_matrix_agrees_with_the_projection)
{
    view_cam c;
    const float eye[3] = {1, 2, 3}, target[3] = {-2, 0.5f, -4};
    CHECK_EQ_INT(view_setup(&c, eye, target, 50.0f, 1, 320, 200, NULL), LUX_OK);
    float m[16];
    view_gl_matrix(&c, 0.1, 100, m);
    const double p[3] = {-1, 1, -2};
    double clip[4];
    for (int i = 0; i < 4; i++)
        clip[i] = m[i] * p[0] + m[4 + i] * p[1] + m[8 + i] * p[2] + m[12 + i];
    double px, py, z;
    CHECK(view_project(&c, p, &px, &py, &z));
    /* GL window coordinates: (ndc + 1) / 2 * size; the matrix makes window y = image y */
    CHECK_NEAR((clip[0] / clip[3] + 1) * 0.5 * 320, px, 1e-3);
    CHECK_NEAR((clip[1] / clip[3] + 1) * 0.5 * 200, py, 1e-3);
    CHECK_NEAR(clip[3], z, 1e-5);
    double zn = clip[2] / clip[3];
    CHECK(zn > -1 && zn < 1);
}

TEST(bad_views_and_sizes_are_refused)
{
    view_cam c;
    const float a[3] = {0, 0, 0}, b[3] = {0, 0, -1};
    lux_diag d = {0};
    CHECK_EQ_INT(view_setup(&c, a, a, 50.0f, 1, 10, 10, &d), LUX_EINVAL);
    CHECK_EQ_INT(view_setup(&c, a, b, 0.0f, 1, 10, 10, &d), LUX_EINVAL);
    CHECK_EQ_INT(view_setup(&c, a, b, 180.0f, 1, 10, 10, &d), LUX_EINVAL);
    CHECK_EQ_INT(view_setup(&c, a, b, 50.0f, 1, 0, 10, &d), LUX_EINVAL);
    uint32_t w, h;
    CHECK_EQ_INT(view_parse_size("1280x720", &w, &h, &d), LUX_OK);
    CHECK_EQ_INT(w, 1280);
    CHECK_EQ_INT(h, 720);
    CHECK_EQ_INT(view_parse_size("0x720", &w, &h, &d), LUX_EINVAL);
    CHECK_EQ_INT(view_parse_size("640x0", &w, &h, &d), LUX_EINVAL);
    CHECK_EQ_INT(view_parse_size("640", &w, &h, &d), LUX_EINVAL);
    CHECK_EQ_INT(view_parse_size("640x480x", &w, &h, &d), LUX_EINVAL);
    CHECK_EQ_INT(view_parse_size("-1x480", &w, &h, &d), LUX_EINVAL);
    lux_view views[1] = {{.name = "stage"}};
    lux_venue v = {.nviews = 1, .views = views};
    const lux_view *out;
    CHECK_EQ_INT(view_find(&v, "stage", &out, &d), LUX_OK);
    CHECK(out == &views[0]);
    CHECK_EQ_INT(view_find(&v, "foyer", &out, &d), LUX_EINVAL);
    CHECK(strstr(d.msg, "foyer") != NULL);
}

int main(void)
{
    RUN(target_projects_to_the_image_centre_and_fov_is_vertical);
    RUN(z_up_venue_keeps_z_up_in_the_image);
    RUN(ray_through_a_projected_point_passes_through_it);
    RUN(gl_matrix_agrees_with_the_projection);
    RUN(bad_views_and_sizes_are_refused);
    return TEST_DONE();
}
