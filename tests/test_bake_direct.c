/* Shadow-map visibility (render/direct.c, the runtime's) against Embree's (the bake's) at
 * the caches of a shared interior: the Cornell box with its two blocks, lit by a point
 * under the ceiling and a spot from a corner. For every cache a luminaire lights (lum_sample
 * > 0), rdir_visible at the cache and an Embree occlusion ray from the cache (offset
 * along its normal as the bake does) to the luminaire must agree for >= 99 % of pairs. */
#define _XOPEN_SOURCE 700 /* realpath */
#include <stdio.h>
#include <stdlib.h>
#include <unistd.h>

#include "../cli/lb_venue.h" /* bake_venue: venue.ini -> bake */
#include "../bake/rt.h"
#include "../render/direct.h"
#include "../render/rnd.h"
#include "harness.h"

TEST(shadow_maps_agree_with_embree_at_the_caches)
{
    const char *sh = th_shared();
    char rel[4096], model[4096], ini[4096], dir[1024];
    if (sh == NULL)
        SKIP("shared interiors absent");
    snprintf(rel, sizeof rel, "%s/scenes/cornell-box-original/cornell_box.obj", sh);
    if (realpath(rel, model) == NULL)
        SKIP("cornell-box-original absent");
    th_scratch(dir, sizeof dir, "bake_direct");
    snprintf(ini, sizeof ini, "%s/cornell.ini", dir);
    FILE *f = fopen(ini, "w");
    CHECK(f != NULL);
    if (f == NULL)
        return;
    fprintf(f, "[venue]\nmodel = %s\nunit = mm\nup = y\nmemory = 256M\n"
               "[bake]\nspacing = 0.04\nrays = 8\nbounces = 0\n"
               "[luminaire TOP]\ntype = isotropic\nposition = 0.278, 0.50, 0.279\n"
               "intensity = 100\n"
               "[luminaire CORNER]\ntype = spot\nposition = 0.05, 0.50, 0.05\n"
               "aim = 0.3, 0, 0.3\nintensity = 500\nbeam = 50\nfield = 80\n", model);
    fclose(f);
    bake_params p;
    memset(&p, 0, sizeof p);
    p.bounces = -2;
    bake_result res;
    lux_diag d = {0};
    lux_status st = bake_venue(ini, &p, &res, &d);
    unlink(ini);
    if (st != LUX_OK) {
        fprintf(stderr, "bake: %s\n", d.msg);
        bake_result_free(&res);
        CHECK(0);
        return;
    }
    const lux_venue *v = &res.v;
    size_t rb = rnd_gbuffer_workspace_bytes(16, 16, v->ncaches);
    size_t db = rdir_fixed_bytes(v->nlum, 16, 16) + (size_t)7 * 1024 * 1024 * 4;
    void *rm = malloc(rb), *dm = malloc(db);
    rnd_ctx *R = NULL;
    rdir_ctx D;
    lux_rt rt;
    memset(&rt, 0, sizeof rt);
    int gl = rm && dm && rnd_open_gbuffer(&R, 16, 16, v->ncaches, rm, rb, &d) == LUX_OK;
    if (gl && rnd_set_venue(R, v, &d) == LUX_OK && rdir_open(&D, R, NULL, dm, db, &d) == LUX_OK &&
        rt_embree_create(res.mesh.verts, res.mesh.nverts, res.mesh.tris, res.mesh.ntris, &rt,
                         &d) == LUX_OK) {
        size_t pairs = 0, agree = 0, shadowed = 0;
        for (uint32_t i = 0; i < v->ncaches; i++) {
            const lux_cache *c = &v->caches[i];
            double x[3] = {c->p[0], c->p[1], c->p[2]}, n[3] = {c->n[0], c->n[1], c->n[2]};
            float org[3];
            for (int k = 0; k < 3; k++)
                org[k] = c->p[k] + 1e-4f * c->n[k];
            for (uint32_t j = 0; j < v->nlum; j++) {
                double from[3], lux = 0;
                lum_sample(&res.lm[j], 0, 1, x, n, from, &lux);
                if (!(lux > 0))
                    continue;
                float to[3] = {(float)from[0], (float)from[1], (float)from[2]};
                int emb = !rt_occluded(&rt, org, to), map = rdir_visible(&D, j, x, n);
                pairs++;
                agree += emb == map;
                if (emb != map && getenv("LUX_VERBOSE"))
                    printf("cache %u lum %u embree %d map %d at %.3f %.3f %.3f n %.0f %.0f %.0f\n", i, j, emb, map, x[0], x[1], x[2], n[0], n[1], n[2]);
                shadowed += !emb;
            }
        }
        printf("cornell: %u caches, %zu pairs lit, %zu shadowed by Embree, agreement %.4f "
               "(maps %u x %u)\n", v->ncaches, pairs, shadowed, (double)agree / (double)pairs,
               D.nlayers, D.res);
        CHECK(pairs > 1000 && shadowed > 50);
        CHECK(agree >= 0.99 * (double)pairs);
    } else {
        fprintf(stderr, "set-up: %s\n", d.msg);
        CHECK(0);
    }
    rt_destroy(&rt);
    if (gl)
        rnd_close(R);
    free(rm);
    free(dm);
    bake_result_free(&res);
}

int main(void)
{
    RUN(shadow_maps_agree_with_embree_at_the_caches);
    return TEST_DONE();
}
