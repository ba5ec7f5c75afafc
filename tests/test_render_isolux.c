/* Iso-lux pictures (render/isolux.h with rnd's RND_ISOLUX) against closed-form light: in
 * the box fixture (isotropic sources, E = I cos / d^2), the colour of a pixel well inside
 * a face maps back to the lux band of the closed-form illuminance at the surface point a
 * CPU ray through that pixel hits; the legend holds every band's colour; the scale's steps
 * are the hand-worked ones; a grid plan's bands follow its values. */
#include <stdio.h>
#include <stdlib.h>

#include "../render/isolux.h"
#include "../render/rnd.h"
#include "harness.h"
#include "box_fixture.h"

#define W 320u
#define H 240u

static const float LPOS[6] = {2.0f, 2.6f, 2.4f, 2.6f, 3.2f, 1.6f};

TEST(scale_steps)
{
    static const struct { double emax, step; int bands; } c[] = {
        {322.6, 50, 7}, {1.0, 0.1, 10}, {2600, 500, 6}, {99, 10, 10}, {101, 20, 6},
        {0, 1, 2}, {0.03, 0.005, 6}};
    for (size_t k = 0; k < sizeof c / sizeof c[0]; k++) {
        iso_scale s;
        iso_scale_auto(&s, c[k].emax);
        CHECK_REL(s.step, c[k].step, 1e-9);
        CHECK_EQ_INT(s.nbands, c[k].bands);
    }
    iso_scale s = {50, 7};
    CHECK_EQ_INT(iso_band(&s, 49.9), 0);
    CHECK_EQ_INT(iso_band(&s, 50), 1);
    CHECK_EQ_INT(iso_band(&s, 299), 5);
    CHECK_EQ_INT(iso_band(&s, 1e6), 6);
    CHECK_EQ_INT(iso_band(&s, -3), 0);
    for (int n = 2; n <= ISO_MAX_BANDS; n++) /* colours map back to their band */
        for (int k = 0; k < n; k++) {
            uint8_t rgb[3];
            iso_band_rgb(k, n, rgb);
            CHECK_EQ_INT(iso_rgb_band(rgb, n), k);
        }
}

TEST(render_bands_match_closed_form)
{
    lux_venue V;
    fx_build(&V, 16, 1.6f, 2, LPOS, 400.0f);
    float *illum = calloc(V.ncaches, sizeof *illum);
    for (uint32_t i = 0; i < V.ncaches; i++) /* levels 1 and 0.5 */
        illum[i] = V.S[i] + 0.5f * V.S[V.ncaches + i];
    size_t rb = rnd_workspace_bytes(W, H, V.ncaches);
    void *mem = malloc(rb);
    rnd_ctx *R = NULL;
    lux_diag d = {0};
    lux_status st = rnd_open(&R, W, H, V.ncaches, mem, rb, &d);
    if (st == LUX_OK)
        st = rnd_set_venue(R, &V, &d);
    view_cam cam;
    static const float eye[3] = {2.0f, 2.2f, 7.0f}, target[3] = {1.8f, 1.2f, 0.5f};
    if (st == LUX_OK)
        st = view_setup(&cam, eye, target, 55.0f, 1, W, H, &d);
    rnd_frame f = {.mode = RND_ISOLUX, .illum = illum};
    if (st == LUX_OK)
        st = rnd_render(R, &cam, &f, &d);
    CHECK_EQ_INT(st, LUX_OK);
    if (st != LUX_OK) {
        fprintf(stderr, "render: %s\n", d.msg);
    } else {
        double emax = 0;
        for (size_t i = 0; i < (size_t)W * H; i++)
            emax = rnd_mask(R)[i] && rnd_lum(R)[i] > emax ? rnd_lum(R)[i] : emax;
        iso_scale s;
        iso_scale_auto(&s, emax);
        CHECK(s.nbands >= 4);
        iso_paint(rnd_rgb(R), W, H, rnd_lum(R), rnd_mask(R), &s);
        iso_legend(rnd_rgb(R), W, H, &s, "illuminance, lx");
        int checked = 0, lines = 0, wrong = 0;
        for (uint32_t y = 2; y < H - 2; y += 2)
            for (uint32_t x = 2; x < W - 2; x += 2) {
                if (x > W / 2 && y > H / 3)
                    continue; /* the legend's corner */
                double dir[3], t;
                float hit[3], n[3];
                view_ray(&cam, x + 0.5, y + 0.5, dir);
                int fc = fx_raycast(cam.eye, dir, &t, hit);
                if (fc < 0)
                    continue;
                fx_normal(&fx_faces[fc], n);
                double mind = 1e9;
                for (int k = 0; k < 3; k++)
                    if (n[k] == 0)
                        mind = fmin(mind, fmin(hit[k], FX_L - hit[k]));
                if (mind < 0.6)
                    continue; /* near an edge: caches are one-sided there */
                double e = fx_closed_E(&V.lum[0], hit, n) + 0.5 * fx_closed_E(&V.lum[1], hit, n);
                /* skip pixels whose band is not certain: the closed form here or at the
                 * right or lower neighbour, give or take the 3 % the cache interpolation
                 * may differ by, falls in another band (so the pixel may be an iso-line) */
                int unsure = 0;
                for (int q = 0; q < 3; q++) {
                    float h2[3];
                    double en = e;
                    if (q > 0) {
                        view_ray(&cam, x + 0.5 + (q == 1), y + 0.5 + (q == 2), dir);
                        if (fx_raycast(cam.eye, dir, &t, h2) != fc) {
                            unsure = 1;
                            break;
                        }
                        en = fx_closed_E(&V.lum[0], h2, n) + 0.5 * fx_closed_E(&V.lum[1], h2, n);
                    }
                    unsure |= iso_band(&s, 0.97 * en) != iso_band(&s, e) ||
                              iso_band(&s, 1.03 * en) != iso_band(&s, e);
                }
                const uint8_t *px = rnd_rgb(R) + 3 * ((size_t)y * W + x);
                lines += px[0] == 12 && px[1] == 12 && px[2] == 12;
                if (unsure)
                    continue;
                CHECK_REL(rnd_lum(R)[(size_t)y * W + x], e, 0.03);
                int b = iso_rgb_band(px, s.nbands);
                if (b != iso_band(&s, e) && wrong++ < 5)
                    fprintf(stderr, "pixel %u,%u: colour %d,%d,%d is band %d, closed form "
                                    "%.1f lx is band %d\n", x, y, px[0], px[1], px[2], b, e,
                            iso_band(&s, e));
                checked++;
            }
        CHECK(checked > 300);
        CHECK_EQ_INT(wrong, 0);
        CHECK(lines > 0);
        /* the legend (lower right) shows every band's colour */
        for (int k = 0; k < s.nbands; k++) {
            uint8_t c[3];
            iso_band_rgb(k, s.nbands, c);
            int found = 0;
            for (uint32_t y = H / 3; y < H && !found; y++)
                for (uint32_t x = W / 2; x < W && !found; x++)
                    found = memcmp(rnd_rgb(R) + 3 * ((size_t)y * W + x), c, 3) == 0;
            CHECK(found);
        }
        if (getenv("ISO_PNG")) {
            lux_diag d2 = {0};
            rnd_write(R, getenv("ISO_PNG"), &d2);
        }
        fprintf(stderr, "isolux: %d pixels in the right band of %g lx steps\n", checked, s.step);
    }
    rnd_close(R);
    free(mem);
    free(illum);
    fx_free(&V);
}

/* A 6 x 3 plane grid at 1 m with E = 100 x: along the middle row of its plan the bands
 * never decrease, and all six bands of 100 lx appear. */
TEST(plan_follows_values)
{
    lux_venue v;
    memset(&v, 0, sizeof v);
    v.up = 1;
    lux_grid g = {"desk", LUX_GRID_PLANE, 0, 18, 1.0f};
    float pos[54], nrm[54];
    double e[18];
    for (int j = 0; j < 3; j++)
        for (int i = 0; i < 6; i++) {
            int q = j * 6 + i;
            pos[3 * q] = (float)(i + 0.5), pos[3 * q + 1] = 0.8f, pos[3 * q + 2] = (float)(j + 0.5);
            nrm[3 * q] = 0, nrm[3 * q + 1] = 1, nrm[3 * q + 2] = 0;
            e[q] = 100.0 * (i + 0.5);
        }
    v.ngrids = 1, v.grids = &g, v.ngpoints = 18, v.gp_pos = pos, v.gp_nrm = nrm;
    enum { PW = 600, PH = 300 };
    static uint8_t rgb[3 * PW * PH], mask[PW * PH];
    static float lux[PW * PH];
    iso_scale s;
    iso_scale_auto(&s, 550);
    CHECK_REL(s.step, 100, 1e-9);
    iso_plan(rgb, PW, PH, lux, mask, &v, &g, e, &s, "grid desk");
    int y = -1, last = -1, bands = 0, backwards = 0;
    for (int r = 0; r < PH && y < 0; r++) /* the middle row of the plan's rectangle */
        for (int x = 0; x < PW && y < 0; x++)
            if (mask[r * PW + x]) {
                int r1 = r;
                while (r1 < PH && mask[r1 * PW + x])
                    r1++;
                y = (r + r1) / 2;
            }
    CHECK(y >= 0);
    for (int x = 0; y >= 0 && x < PW; x++) {
        if (!mask[y * PW + x])
            continue;
        int b = iso_rgb_band(rgb + 3 * (y * PW + x), s.nbands);
        if (b < 0)
            continue; /* an iso-line or a point */
        backwards += b < last;
        bands += b > last;
        last = b > last ? b : last;
    }
    CHECK_EQ_INT(backwards, 0);
    CHECK_EQ_INT(bands, 6);
}

int main(void)
{
    RUN(scale_steps);
    RUN(render_bands_match_closed_form);
    RUN(plan_follows_values);
    return TEST_DONE();
}
