/* luxpaint measure VENUE.lpv --look LOOK.ini --at X,Y,Z --normal NX,NY,NZ: the light of a
 * look at one surface point, interpolated from the caches with the thesis' weights
 * (core/interp.h) exactly as the preview shows it:
 *   illuminance_lux <E>      photometric illuminance
 *   luminance_cdm2 <L>       rho E / pi with the interpolated reflectance
 *   illuminance_rgb R G B    (three-channel venues)
 *   direct_lux <Ed>          the direct part, evaluated at the point from each lit
 *                            luminaire's photometry with shadow-map visibility, as the
 *                            preview's per-pixel direct light (render/direct.h)
 *   bounced_lux <Eb>         the bounced part, interpolated from the caches
 * illuminance_lux is their sum when the venue carries the split; otherwise all of the
 * light comes from the caches and direct_lux is 0.
 * A point farther than one cache radius from every cache is bad input (exit 2). */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "../core/interp.h"
#include "../core/parts.h"
#include "lp_grid.h"
#include "../render/direct.h"
#include "../render/rnd.h"
#include "lp_rt.h"
#include "lp_util.h"
#include "../core/photo.h"

static void usage(FILE *f)
{
    fprintf(f, "usage: luxpaint measure VENUE.lpv --look LOOK.ini --at X,Y,Z --normal NX,NY,NZ\n"
               "       luxpaint measure VENUE.lpv --look LOOK.ini [--grid NAME] [-o GRID.csv]\n"
               "The second form prints each calculation grid's figures (points, em_lux,\n"
               "emin_lux, emax_lux, u0, ud; every grid when --grid is omitted) and writes the\n"
               "grid's points to GRID.csv.\n"
               "Prints illuminance_lux and luminance_cdm2 (and illuminance_rgb in a colour\n"
               "venue) at a surface point, interpolated from the caches.\n");
}

#define MEASURE_SIDE 16 /* the GL context's own frame: the shadow maps need no image */

/* measure_extra stores what it reserved for the direct light in *(size_t *)u. */
static size_t measure_extra(const lpv_info *in, void *u)
{
    size_t n = in->ncaches, m = (size_t)in->nchannels * n;
    size_t b = arena_need(in->nlum * sizeof(double), 16) + arena_need(m * sizeof(float), 16) +
               arena_need(n * 6 * sizeof(float), 16) + arena_need((5 * n + 65) * 4, 16) +
               arena_need(rnd_gbuffer_workspace_bytes(MEASURE_SIDE, MEASURE_SIDE, in->ncaches),
                          16);
    *(size_t *)u = lprt_direct_bytes(in, MEASURE_SIDE, MEASURE_SIDE, b);
    return b + arena_need(*(size_t *)u, 16);
}

/* The direct part at x: shadow maps for the lit luminaires through a small G-buffer
 * context, then rdir_point. 0 with rgb set; 1 when the venue has no split or the maps do
 * not fit (rgb zero: all light from the caches); else an exit status. */
static int direct_at(lprt *r, size_t db, const double *levels, const float x[3],
                     const float n[3], double rgb[3])
{
    rgb[0] = rgb[1] = rgb[2] = 0;
    if (!lprt_has_split(&r->v))
        return 1;
    void *rmem;
    size_t rb = rnd_gbuffer_workspace_bytes(MEASURE_SIDE, MEASURE_SIDE, r->v.ncaches);
    int rc = lprt_block(r, rb, &rmem);
    if (rc != 0)
        return rc;
    rnd_ctx *R = NULL;
    rdir_ctx D;
    lux_diag d = {0};
    lux_status s = rnd_open_gbuffer(&R, MEASURE_SIDE, MEASURE_SIDE, r->v.ncaches, rmem, rb, &d);
    if (s == LUX_OK)
        s = rnd_set_venue(R, &r->v, &d);
    if (s != LUX_OK) {
        rnd_close(R);
        fprintf(stderr, "luxpaint measure: %s\n", d.msg);
        return lux_exit_code(s);
    }
    rc = lprt_direct_open(r, R, levels, db, &D);
    if (rc == 0) {
        double p[3] = {x[0], x[1], x[2]}, nn[3] = {n[0], n[1], n[2]};
        rdir_point(&D, levels, p, nn, rgb);
        rdir_close(&D);
    }
    rnd_close(R);
    return rc;
}

int lp_cmd_measure(int argc, char **argv)
{
    const char *venue = NULL, *look = NULL, *at = NULL, *normal = NULL, *grid = NULL,
               *csv = NULL;
    const lp_opt opts[] = {{"--look", .value = &look}, {"--at", .value = &at},
                           {"--normal", .value = &normal}, {"--grid", .value = &grid},
                           {"-o", .value = &csv}};
    int rc = lp_args("measure", argc, argv, opts, sizeof opts / sizeof opts[0], &venue, 1, usage);
    if (rc >= 0)
        return rc;
    if (venue != NULL && look != NULL && at == NULL && normal == NULL)
        return lp_measure_grids(venue, look, grid, csv); /* calculation grids */
    if (venue == NULL || look == NULL || at == NULL || normal == NULL || grid || csv)
        return lp_usage_error(usage);
    float x[3], n[3];
    if (lprt_vec3(at, x) != 0) {
        fprintf(stderr, "luxpaint measure: --at '%s' is not X,Y,Z\n", at);
        return LUX_EXIT_INPUT;
    }
    if (lprt_vec3(normal, n) != 0) {
        fprintf(stderr, "luxpaint measure: --normal '%s' is not NX,NY,NZ\n", normal);
        return LUX_EXIT_INPUT;
    }
    double len = sqrt((double)n[0] * n[0] + (double)n[1] * n[1] + (double)n[2] * n[2]);
    if (!(len > 1e-12)) {
        fprintf(stderr, "luxpaint measure: --normal must not be zero\n");
        return LUX_EXIT_INPUT;
    }
    for (int k = 0; k < 3; k++)
        n[k] = (float)(n[k] / len);

    lprt r;
    size_t direct_bytes = 0;
    rc = lprt_open(&r, venue, measure_extra, &direct_bytes);
    if (rc != 0)
        return rc;
    const lux_venue *v = &r.v;
    uint32_t nc = v->ncaches, ch = v->nchannels;
    double *levels;
    float *E, *vals;
    size_t gbytes = interp_grid_bytes(v->caches, nc);
    void *gmem;
    interp_grid g;
    lux_diag d = {0};
    if (arena_array(&r.a, v->nlum ? v->nlum : 1, sizeof *levels, (void **)&levels) != LUX_OK ||
        arena_array(&r.a, (size_t)ch * nc + 1, sizeof *E, (void **)&E) != LUX_OK ||
        arena_array(&r.a, (size_t)nc * 2 * ch + 1, sizeof *vals, (void **)&vals) != LUX_OK ||
        gbytes == 0 || arena_alloc(&r.a, gbytes, 16, &gmem) != LUX_OK ||
        interp_grid_build(&g, v->caches, nc, gmem, gbytes) != LUX_OK) {
        fprintf(stderr, "%s: no memory for the cache grid\n", venue);
        lprt_close(&r);
        return LUX_EXIT_BUDGET;
    }
    if ((rc = lprt_levels(&r, look, 0.0, levels)) != 0) {
        lprt_close(&r);
        return rc;
    }
    double Ed[3];
    int split = direct_at(&r, direct_bytes, levels, x, n, Ed);
    if (split > 1) {
        lprt_close(&r);
        return split;
    }
    arena_seal(&r.a);
    if (split == 0)
        lprt_light_bounced(v, levels, E);
    else
        lprt_light(v, levels, E);
    /* per cache: E of each channel, then reflectance of each channel */
    for (uint32_t i = 0; i < nc; i++) {
        float *o = vals + (size_t)i * 2 * ch;
        for (uint32_t c = 0; c < ch; c++) {
            o[c] = E[(size_t)c * nc + i];
            o[ch + c] = ch == 3 ? v->caches[i].rho[c]
                                : (float)lux_luma_f(v->caches[i].rho);
        }
    }
    if (!interp_covered(&g, x)) {
        fprintf(stderr, "luxpaint measure: point %g,%g,%g is farther than one cache radius "
                        "from every cache\n",
                (double)x[0], (double)x[1], (double)x[2]);
        lprt_close(&r);
        return LUX_EXIT_INPUT;
    }
    double out[6] = {0};
    /* the surface under the point, lit from the side the normal names (interp.h's rule) */
    uint32_t tri = interp_tri_at(v, x, n, NULL);
    interp_grid_owners(&g, v);
    double ws = interp_at_on(&g, tri == UINT32_MAX ? UINT32_MAX : parts_tri_key(v, tri), x, n,
                             vals, (int)(2 * ch), (int)(2 * ch), out);
    if (!(ws > 0)) {
        fprintf(stderr, "luxpaint measure: no cache near %g,%g,%g faces the normal %g,%g,%g\n",
                (double)x[0], (double)x[1], (double)x[2], (double)n[0], (double)n[1],
                (double)n[2]);
        lprt_close(&r);
        return LUX_EXIT_INPUT;
    }
    (void)d;
    static const double luma[3] = {LUX_LUMA_R, LUX_LUMA_G, LUX_LUMA_B};
    double Ey = 0, L = 0, Eb = 0, Edy = 0, tot[3];
    if (ch == 3) {
        for (int c = 0; c < 3; c++) {
            tot[c] = out[c] + Ed[c];
            Ey += luma[c] * tot[c];
            Eb += luma[c] * out[c];
            Edy += luma[c] * Ed[c];
            L += luma[c] * out[3 + c] * tot[c] / LUX_PI;
        }
    } else {
        tot[0] = out[0] + Ed[0];
        Ey = tot[0];
        Eb = out[0];
        Edy = Ed[0];
        L = out[1] * tot[0] / LUX_PI;
    }
    printf("illuminance_lux %.6g\nluminance_cdm2 %.6g\n", Ey, L);
    if (ch == 3)
        printf("illuminance_rgb %.6g %.6g %.6g\n", tot[0], tot[1], tot[2]);
    printf("direct_lux %.6g\nbounced_lux %.6g\n", Edy, Eb);
    lprt_close(&r);
    return 0;
}
