/* The render, measure and paint commands end to end on a venue written with lpv_write:
 * the luminance a pixel shows in the .pfm (before tone mapping) agrees with what
 * `luxpaint measure` reports at the surface point a CPU ray cast through that pixel hits,
 * and with the closed-form point-source luminance; `paint` appends exactly the strokes
 * it was given; bad views, sizes and paint images exit 2. Runs $LUXPAINT (skips when
 * the runner did not set it). */
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <sys/wait.h>

#include "../core/lpv.h"
#include "../core/view.h"
#include "../render/png.h"
#include "harness.h"
#include "box_fixture.h"

#define W 96u
#define H 72u
#define PI 3.14159265358979323846

static const char *LP, *TMP;
static char VENUE[512], LOOK[512];
static lux_venue V;
static lux_view VIEWS[2];
static const float LPOS[6] = {2.0f, 2.6f, 2.4f, 2.6f, 3.2f, 1.6f};

/* Run a luxpaint command line (arguments after the program), output into buf; exit code. */
static int run(char *buf, size_t cap, const char *fmt, ...) __attribute__((format(printf, 3, 4)));
static int run(char *buf, size_t cap, const char *fmt, ...)
{
    char args[2048];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(args, sizeof args, fmt, ap);
    va_end(ap);
    return th_run(LP, buf, cap, args);
}

static double value_of(const char *out, const char *key)
{
    const char *p = strstr(out, key);
    return p ? strtod(p + strlen(key), NULL) : NAN;
}

static int setup(void)
{
    LP = getenv("LUXPAINT");
    TMP = getenv("LUX_TMP");
    if (LP == NULL || TMP == NULL)
        return 0;
    fx_build(&V, 16, 1.6f, 2, LPOS, 400.0f);
    VIEWS[0] = (lux_view){.name = "front", .eye = {2.0f, 2.2f, 7.0f},
                          .target = {1.8f, 1.2f, 0.5f}, .fov_deg = 55, .width = W,
                          .height = H};
    VIEWS[1] = VIEWS[0];
    strcpy(VIEWS[1].name, "fixed");
    VIEWS[1].has_exposure = 1;
    VIEWS[1].exposure_ev = 4;
    V.views = VIEWS;
    V.nviews = 2;
    snprintf(VENUE, sizeof VENUE, "%s/box.lpv", TMP);
    snprintf(LOOK, sizeof LOOK, "%s/box-look.ini", TMP);
    lux_diag d = {0};
    if (lpv_write(VENUE, &V, NULL, NULL, &d) != LUX_OK) {
        fprintf(stderr, "lpv_write: %s\n", d.msg);
        return 0;
    }
    FILE *f = fopen(LOOK, "w");
    fprintf(f, "[look]\nP1 = 1\nP2 = 0.5\n");
    fclose(f);
    return 1;
}

static int ready;

TEST(pfm_luminance_agrees_with_measure_and_the_closed_form)
{
    if (!ready)
        SKIP("LUXPAINT or LUX_TMP not set, or no venue");
    char out[8192], pfm[600];
    snprintf(pfm, sizeof pfm, "%s/box.pfm", TMP);
    CHECK_EQ_INT(run(out, sizeof out, "render %s --look %s --view front -o %s", VENUE, LOOK, pfm),
                 0);
    CHECK(strstr(out, "width 96") != NULL);
    float *L = malloc((size_t)W * H * sizeof(float));
    CHECK_EQ_INT(pfm_read(pfm, W, H, L, NULL), LUX_OK);
    view_cam cam;
    view_of(&cam, &V, &VIEWS[0], 0, 0, NULL);
    /* pixels well inside faces, spread over the image */
    static const int px[][2] = {{48, 36}, {20, 60}, {75, 62}, {10, 30}, {85, 25}, {48, 8}};
    int compared = 0;
    for (size_t k = 0; k < sizeof px / sizeof px[0]; k++) {
        double dir[3], t;
        float hit[3], n[3];
        view_ray(&cam, px[k][0] + 0.5, px[k][1] + 0.5, dir);
        int f = fx_raycast(cam.eye, dir, &t, hit);
        CHECK(f >= 0);
        if (f < 0)
            continue;
        fx_normal(&fx_faces[f], n);
        int rc = run(out, sizeof out, "measure %s --look %s --at %.9g,%.9g,%.9g --normal %g,%g,%g",
                     VENUE, LOOK, (double)hit[0], (double)hit[1], (double)hit[2], (double)n[0],
                     (double)n[1], (double)n[2]);
        CHECK_EQ_INT(rc, 0);
        double Lm = value_of(out, "luminance_cdm2 "), Em = value_of(out, "illuminance_lux ");
        double Lp = L[(size_t)px[k][1] * W + (size_t)px[k][0]];
        CHECK_REL(Lp, Lm, 2e-3);
        CHECK_REL(Lm, fx_faces[f].rho * Em / PI, 1e-5);
        double Ec = fx_closed_E(&V.lum[0], hit, n) + 0.5 * fx_closed_E(&V.lum[1], hit, n);
        CHECK_REL(Em, Ec, 0.04);
        compared++;
    }
    CHECK_EQ_INT(compared, 6);
    /* --probe reports the G-buffer point of a pixel: the ray-cast point */
    double dir[3], t;
    float hit[3];
    view_ray(&cam, 40.5, 30.5, dir);
    CHECK(fx_raycast(cam.eye, dir, &t, hit) >= 0);
    CHECK_EQ_INT(run(out, sizeof out, "render %s --look %s --view front --probe 40,30 -o %s",
                     VENUE, LOOK, pfm), 0);
    const char *pp = strstr(out, "probe_point ");
    float q[3] = {0, 0, 0};
    CHECK(pp != NULL && sscanf(pp, "probe_point %f,%f,%f", &q[0], &q[1], &q[2]) == 3);
    for (int k = 0; k < 3; k++)
        CHECK_NEAR(q[k], hit[k], 1e-4);
    CHECK_REL(value_of(out, "probe_luminance_cdm2 "), L[(size_t)30 * W + 40], 1e-5);
    free(L);
}

TEST(measure_refuses_points_away_from_every_cache)
{
    if (!ready)
        SKIP("LUXPAINT or LUX_TMP not set, or no venue");
    char out[4096];
    CHECK_EQ_INT(run(out, sizeof out, "measure %s --look %s --at 2,2,2 --normal 0,1,0", VENUE,
                     LOOK), 2);
    CHECK(strstr(out, "farther than one cache radius") != NULL);
    CHECK_EQ_INT(run(out, sizeof out, "measure %s --look %s --at 2,0,2 --normal 0,0,0", VENUE,
                     LOOK), 2);
    CHECK_EQ_INT(run(out, sizeof out, "measure %s --at 2,0,2 --normal 0,1,0", VENUE), 1);
}

TEST(bad_views_sizes_and_modes_exit_as_designed)
{
    if (!ready)
        SKIP("LUXPAINT or LUX_TMP not set, or no venue");
    char out[4096], png[600];
    snprintf(png, sizeof png, "%s/box-bad.png", TMP);
    remove(png);
    CHECK_EQ_INT(run(out, sizeof out, "render %s --view balcony -o %s", VENUE, png), 2);
    CHECK(strstr(out, "balcony") != NULL);
    CHECK_EQ_INT(run(out, sizeof out, "render %s --size 0x72 -o %s", VENUE, png), 2);
    CHECK_EQ_INT(run(out, sizeof out, "render %s --size 96x0 -o %s", VENUE, png), 2);
    CHECK_EQ_INT(run(out, sizeof out, "render %s --mode sepia -o %s", VENUE, png), 1);
    CHECK_EQ_INT(run(out, sizeof out, "render %s --mode error -o %s", VENUE, png), 1);
    FILE *f = fopen(png, "r");
    CHECK(f == NULL); /* no partial output */
    if (f)
        fclose(f);
    /* the other modes, from an explicit eye, with a fixed exposure */
    const char *modes[] = {"lit", "caches", "albedo"};
    for (int i = 0; i < 3; i++)
        CHECK_EQ_INT(run(out, sizeof out,
                         "render %s --eye 2,1.5,6 --target 2,1,0 --fov 60 --size 64x48 "
                         "--mode %s --exposure 5 -o %s",
                         VENUE, modes[i], png),
                     0);
    CHECK(strstr(out, "renderer ") != NULL);
    CHECK_EQ_INT(run(out, sizeof out, "render %s --view fixed -o %s", VENUE, png), 0);
    CHECK(strstr(out, "exposure_ev 4") != NULL);
}

TEST(paint_appends_its_strokes_and_refuses_bad_ones)
{
    if (!ready)
        SKIP("LUXPAINT or LUX_TMP not set, or no venue");
    char out[4096], tg[600];
    snprintf(tg, sizeof tg, "%s/box-targets.ini", TMP);
    FILE *f = fopen(tg, "w");
    fprintf(f, "[target floor]\nsurface = face0\nilluminance = 100\n");
    fclose(f);
    CHECK_EQ_INT(run(out, sizeof out,
                     "paint %s --view front --stroke 48,36,6,40 --stroke 50,38,5,45 "
                     "--targets %s --look %s",
                     VENUE, tg, LOOK),
                 0);
    CHECK(strstr(out, "section front.001") != NULL);
    CHECK(value_of(out, "caches ") > 0);
    CHECK_EQ_INT(run(out, sizeof out, "paint %s --view front --stroke 20,60,4,10 --targets %s",
                     VENUE, tg),
                 0);
    CHECK(strstr(out, "section front.002") != NULL);
    char text[4096];
    f = fopen(tg, "r");
    size_t n = fread(text, 1, sizeof text - 1, f);
    text[n] = '\0';
    fclose(f);
    CHECK(strstr(text, "[target floor]\nsurface = face0\nilluminance = 100\n") == text);
    CHECK(strstr(text, "[paint front.001]\nview = front\nstroke = 48,36,6,40\n"
                       "stroke = 50,38,5,45\n") != NULL);
    CHECK(strstr(text, "[paint front.002]\nview = front\nstroke = 20,60,4,10\n") != NULL);
    /* refused: unknown view, a stroke off the image or on no surface, bad syntax; the
     * targets file stays as it was */
    CHECK_EQ_INT(run(out, sizeof out, "paint %s --view balcony --stroke 1,1,1,1 --targets %s",
                     VENUE, tg), 2);
    CHECK_EQ_INT(run(out, sizeof out, "paint %s --view front --stroke 500,1,3,1 --targets %s",
                     VENUE, tg), 2);
    CHECK_EQ_INT(run(out, sizeof out, "paint %s --view front --stroke 1,1,3 --targets %s",
                     VENUE, tg), 2);
    /* a painted image of the wrong size, and one without an exposure to read it by */
    char img[600];
    snprintf(img, sizeof img, "%s/box-paint.png", TMP);
    uint8_t rgb[3 * 10 * 10];
    memset(rgb, 128, sizeof rgb);
    unsigned char *scratch = malloc(png_scratch_bytes(96));
    png_scratch s = {scratch, png_scratch_bytes(96), 0};
    CHECK_EQ_INT(png_write_rgb(img, 10, 10, rgb, &s, NULL), LUX_OK);
    CHECK_EQ_INT(run(out, sizeof out, "paint %s --view fixed --png %s --targets %s", VENUE, img,
                     tg), 2);
    CHECK(strstr(out, "10x10") != NULL);
    uint8_t *full = malloc(3 * W * H);
    memset(full, 200, 3 * W * H);
    CHECK_EQ_INT(png_write_rgb(img, W, H, full, &s, NULL), LUX_OK);
    CHECK_EQ_INT(run(out, sizeof out, "paint %s --view front --png %s --targets %s", VENUE, img,
                     tg), 2);
    CHECK(strstr(out, "exposure") != NULL);
    CHECK_EQ_INT(run(out, sizeof out, "paint %s --view fixed --png %s --targets %s", VENUE, img,
                     tg), 0);
    f = fopen(tg, "r");
    char text2[8192];
    n = fread(text2, 1, sizeof text2 - 1, f);
    text2[n] = '\0';
    fclose(f);
    CHECK(strncmp(text2, text, strlen(text)) == 0);
    CHECK(strstr(text2 + strlen(text), "view = fixed\npng = ") != NULL);
    free(full);
    free(scratch);
}

int main(void)
{
    ready = setup();
    RUN(pfm_luminance_agrees_with_measure_and_the_closed_form);
    RUN(measure_refuses_points_away_from_every_cache);
    RUN(bad_views_sizes_and_modes_exit_as_designed);
    RUN(paint_appends_its_strokes_and_refuses_bad_ones);
    V.views = NULL;
    fx_free(&V);
    return TEST_DONE();
}
