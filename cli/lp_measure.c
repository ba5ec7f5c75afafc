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
#include "../core/looks.h"
#include "../core/parse.h"
#include "../render/direct_start.h"
#include "../render/rnd.h"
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

/* Measure's blocks: levels, light, per-cache values, the cache grid, a small G-buffer
 * renderer and the per-pixel direct light's maps. */
static int measure_reserve(const lpv_info *in, engine_resv *r, void *u)
{
    (void)u;
    size_t n = in->ncaches, m = (size_t)in->nchannels * n;
    r[0] = (engine_resv){"levels", (in->nlum + 1) * sizeof(double), NULL};
    r[1] = (engine_resv){"light", (m + 1) * sizeof(float), NULL};
    r[2] = (engine_resv){"values", (n * 6 + 1) * sizeof(float), NULL};
    r[3] = (engine_resv){"cache grid", (5 * n + 65) * 4, NULL};
    r[4] = (engine_resv){"renderer", rnd_gbuffer_workspace_bytes(MEASURE_SIDE, MEASURE_SIDE,
                                                                 in->ncaches), NULL};
    size_t used = 0;
    for (int k = 0; k < 5; k++)
        used += arena_need((size_t)r[k].bytes, 16);
    r[5] = (engine_resv){"direct", rdir_start_bytes(in, MEASURE_SIDE, MEASURE_SIDE, used), NULL};
    return 6;
}

/* The direct part at x: shadow maps for the lit luminaires through a small G-buffer
 * context, then rdir_point. 0 with rgb set; 1 when the venue has no split or the maps do
 * not fit (rgb zero: all light from the caches); else an exit status. */
static int direct_at(const lux_engine *e, const char *path, const double *levels,
                     const float x[3], const float n[3], double rgb[3])
{
    rgb[0] = rgb[1] = rgb[2] = 0;
    const lux_venue *v = &e->venue;
    if (!looks_has_split(v))
        return 1;
    rnd_ctx *R = NULL;
    rdir_ctx D;
    lux_diag d = {0};
    size_t rb, db;
    void *rmem = engine_block(e, "renderer", &rb), *dmem = engine_block(e, "direct", &db);
    lux_status s = rnd_open_gbuffer(&R, MEASURE_SIDE, MEASURE_SIDE, v->ncaches, rmem, rb, &d);
    if (s == LUX_OK)
        s = rnd_set_venue(R, v, &d);
    if (s != LUX_OK) {
        rnd_close(R);
        fprintf(stderr, "luxpaint measure: %s\n", d.msg);
        return lux_exit_code(s);
    }
    int rc = rdir_start(&D, R, v, path, levels, dmem, db);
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
    if (parse_vec3f(at, x) != LUX_OK) {
        fprintf(stderr, "luxpaint measure: --at '%s' is not X,Y,Z\n", at);
        return LUX_EXIT_INPUT;
    }
    if (parse_vec3f(normal, n) != LUX_OK) {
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

    lux_engine e;
    engine_opts eo = {.no_solver = 1, .reserve = measure_reserve};
    if ((rc = lp_start(&e, venue, &eo)) != 0)
        return rc;
    const lux_venue *v = &e.venue;
    uint32_t nc = v->ncaches, ch = v->nchannels;
    double *levels = engine_block(&e, "levels", NULL);
    float *E = engine_block(&e, "light", NULL), *vals = engine_block(&e, "values", NULL);
    size_t gbytes = interp_grid_bytes(v->caches, nc);
    size_t gcap;
    void *gmem = engine_block(&e, "cache grid", &gcap);
    interp_grid g;
    if (gbytes == 0 || gbytes > gcap ||
        interp_grid_build(&g, v->caches, nc, gmem, gbytes) != LUX_OK) {
        fprintf(stderr, "%s: no memory for the cache grid\n", venue);
        engine_stop(&e);
        return LUX_EXIT_BUDGET;
    }
    if ((rc = lp_levels(v, look, 0.0, levels)) != 0) {
        engine_stop(&e);
        return rc;
    }
    double Ed[3];
    int split = direct_at(&e, venue, levels, x, n, Ed);
    if (split > 1) {
        engine_stop(&e);
        return split;
    }
    if (split == 0)
        looks_light_bounced(v, levels, E);
    else
        looks_light(v, levels, E);
    looks_point pt;
    lux_diag d = {0};
    interp_grid_owners(&g, v);
    if (looks_at(v, &g, E, vals, x, n, Ed, &pt, &d) != LUX_OK) {
        fprintf(stderr, "luxpaint measure: %s\n", d.msg);
        engine_stop(&e);
        return LUX_EXIT_INPUT;
    }
    printf("illuminance_lux %.6g\nluminance_cdm2 %.6g\n", pt.illuminance, pt.luminance);
    if (ch == 3)
        printf("illuminance_rgb %.6g %.6g %.6g\n", pt.rgb[0], pt.rgb[1], pt.rgb[2]);
    printf("direct_lux %.6g\nbounced_lux %.6g\n", pt.direct, pt.bounced);
    engine_stop(&e);
    return 0;
}
