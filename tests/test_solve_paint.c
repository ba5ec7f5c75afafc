/* [paint] sections through the real painter into targets: the parser keeps them
 * (config/targets.c), the engine's painter (core/engine.h engine_paint, each section
 * through engine_paint_section) relights them. The G-buffer comes from geometry instead
 * of the GPU: the
 * fixture's floor seen straight from above, pixel (x, y) at world (4 (x + .5) / 64,
 * 4 (y + .5) / 64, 0). Truths: the painted caches lie under the stroke where it was put
 * (x and y not swapped or scaled), are fresh (importance 1) and carry the painter's new
 * light as their targets; a relative png path starts at the targets file's folder; the
 * painter's errors come back naming the section's line. */
#include "harness.h"
#include "venue_fixture.h"
#include "../config/targets.h"
#include "../core/arena.h"
#include "../core/engine.h"
#include "../core/targets.h"

#include "../core/interp.h"
#include "../core/paint.h"

#define GW 64u

static float gpos[4 * GW * GW], gnrm[4 * GW * GW], grho[4 * GW * GW];
static uint8_t gimg[4 * GW * GW];
static char last_image[1024];

static lux_status top_down_gbuf(void *ctx, const lux_venue *v, const lux_view *view,
                                uint32_t y0, uint32_t rows, paint_gbuf *out, lux_diag *d)
{
    (void)ctx, (void)view, (void)d, (void)y0, (void)rows; /* all rows, always */
    for (uint32_t y = 0; y < GW; y++)
        for (uint32_t x = 0; x < GW; x++) {
            size_t i = 4 * ((size_t)y * GW + x);
            float wx = 4.0f * ((float)x + 0.5f) / GW, wy = 4.0f * ((float)y + 0.5f) / GW;
            float rho = v->surfaces[wx < 2 ? 0 : 1].rho[0];
            gpos[i] = wx, gpos[i + 1] = wy, gpos[i + 2] = 0, gpos[i + 3] = 1;
            gnrm[i] = 0, gnrm[i + 1] = 0, gnrm[i + 2] = 1, gnrm[i + 3] = 0;
            grho[i] = grho[i + 1] = grho[i + 2] = rho, grho[i + 3] = 0;
        }
    *out = (paint_gbuf){.w = GW, .h = GW, .pos = gpos, .nrm = gnrm, .rho = grho, .y0 = 0,
                        .rows = 0};
    return LUX_OK;
}

static lux_status grey_image(void *ctx, const char *path, uint32_t w, uint32_t h,
                             const uint8_t **rgba, lux_diag *d)
{
    (void)ctx, (void)d;
    snprintf(last_image, sizeof last_image, "%s", path);
    for (size_t i = 0; i < (size_t)w * h; i++) {
        gimg[4 * i] = gimg[4 * i + 1] = gimg[4 * i + 2] = 128;
        gimg[4 * i + 3] = (i % w) < 16 ? 255 : 0; /* the left quarter is painted */
    }
    *rgba = gimg;
    return LUX_OK;
}

/* What solve and serve do with a targets file: parse into the engine's painter, then
 * paint. */
static lux_status paint_file(lux_engine *e, const paint_env *env, const char *text,
                             cfg_targets_result *res, lux_diag *d)
{
    lux_status s = cfg_targets_parse(text, &e->venue, &e->targets, res,
                                     &engine_painter(e)->list, d);
    return s != LUX_OK ? s : engine_paint(e, env, d);
}

/* The second method: core/paint's parts by hand, over a grid, workspace and state the
 * caller built: parse, every section through paint_apply in file order, then
 * paint_commit. */
static lux_status paint_by_hand(const paint_env *env, const char *text, const lux_venue *v,
                                tgt_set *t, cfg_targets_result *res, paint_list *l,
                                paint_state *st, lux_diag *d)
{
    lux_status s = cfg_targets_parse(text, v, t, res, l, d);
    for (uint32_t k = 0; s == LUX_OK && k < l->nsec; k++)
        s = paint_apply(env, v, &l->sec[k], st, d);
    return s != LUX_OK ? s : paint_commit(st, l, t, d);
}

TEST(paint_sections_become_targets)
{
    static fx_venue f;
    fx_build(&f, 8, 6, 1);
    uint32_t n = f.v.ncaches;
    lux_engine e;
    lux_diag d;
    memset(&d, 0, sizeof d);
    engine_opts eo = {.painter = 1};
    CHECK_EQ_INT(engine_start_venue(&e, &f.v, &eo, &d), LUX_OK);
    lux_painter *pt = engine_painter(&e);
    CHECK(pt != NULL);
    const tgt_set *t = &e.targets;
    const float *E = pt->st.E; /* dark, importance v, nothing painted (painter_reset) */
    paint_opts o = paint_default_opts();
    CHECK(o.base_importance == TGT_V_DEFAULT && o.history == TGT_DELTA_DEFAULT);
    o.max_samples = 1024;
    paint_env env = {top_down_gbuf, grey_image, NULL, NULL, NULL, o, "/some/dir"};
    cfg_targets_result res;

    /* a stroke at pixel (12, 48), radius 6: world (0.78, 3.03), radius 0.375 m */
    lux_status s = paint_file(&e, &env, "[paint a]\nview = front\nstroke = 12, 48, 6, 20\n",
                              &res, &d);
    CHECK(s == LUX_OK);
    if (s != LUX_OK)
        fprintf(stderr, "line %d: %s\n", d.line, d.msg);
    CHECK(res.npaint == 1 && t->npainted > 0);
    double cx = 4.0 * 12.5 / GW, cy = 4.0 * 48.5 / GW, rw = 4.0 * 6 / GW;
    int near_centre = 0;
    for (uint32_t c = 0; c < n; c++) {
        if (!t->painted[c])
            continue;
        const lux_cache *ca = &f.caches[c];
        double dist = hypot(ca->p[0] - cx, ca->p[1] - cy);
        CHECK(ca->p[2] == 0 && dist <= rw + ca->r + 1e-6); /* reaches the stroke */
        CHECK_NEAR(t->importance[c], 1, 1e-6);                /* fresh */
        CHECK_NEAR(t->lux[c], E[c], 1e-3);                    /* the painter's new light */
        if (dist < 0.3) {
            near_centre++;
            double lum = ca->rho[0] * t->lux[c] / 3.14159265358979;
            CHECK(lum > 0 && lum <= 20 * 1.01); /* towards 20 cd/m2, held by similarity */
        }
    }
    CHECK(near_centre > 0);

    /* an image: its relative path starts at the targets' folder; it needs an exposure */
    s = paint_file(&e, &env, "[target s]\nsurface = cyc\nilluminance = 1\n"
                   "[paint b]\nview = front\npng = p.png\n",
                   &res, &d);
    CHECK(s == LUX_EINVAL && d.line == 4 && strstr(d.msg, "exposure") != NULL);
    s = paint_file(&e, &env, "[paint b]\nview = front\npng = p.png\nexposure = 0\n", &res,
                   &d);
    CHECK(strcmp(last_image, "/some/dir/p.png") == 0);
    CHECK(s == LUX_OK);
    /* an unknown view is the painter's error, at the section */
    s = paint_file(&e, &env, "\n[paint c]\nview = nowhere\nstroke = 1, 1, 2, 3\n", &res, &d);
    CHECK(s != LUX_OK && d.line == 2);
    engine_stop(&e);
    fx_free(&f);
}

/* The engine's painter (engine_opts.painter, engine_paint: what luxpaint solve calls) on
 * a targets file's sections gives exactly the targets of core/paint's paint_apply over
 * each section then paint_commit, over a grid, workspace and state built by hand the same
 * way (grid owners, the default sample cap and options): the same arithmetic, so equal
 * bit for bit. */
TEST(engine_paint_is_the_painter)
{
    static fx_venue f;
    fx_build(&f, 8, 6, 1);
    uint32_t n = f.v.ncaches;
    lux_engine e;
    lux_diag d = {0};
    engine_opts eo = {.painter = 1};
    CHECK_EQ_INT(engine_start_venue(&e, &f.v, &eo, &d), LUX_OK);
    lux_painter *pt = engine_painter(&e);
    CHECK(pt != NULL && e.arena.sealed);
    engine_opts none = {0};
    lux_engine e0;
    CHECK_EQ_INT(engine_start_venue(&e0, &f.v, &none, &d), LUX_OK);
    CHECK(engine_painter(&e0) == NULL && e0.need.total < e.need.total);
    const char *text = "[target s]\nsurface = cyc\nilluminance = 3\n"
                       "[paint a]\nview = front\nstroke = 12, 48, 6, 20\nstroke = 40, 20, 5, 8\n"
                       "[paint b]\nview = front\nstroke = 30, 30, 9, 12\n";
    cfg_targets_result res;
    paint_env env = {top_down_gbuf, grey_image, NULL, NULL, NULL, paint_default_opts(), ""};
    lux_status s = cfg_targets_parse(text, &e.venue, &e.targets, &res, &pt->list, &d);
    if (s == LUX_OK)
        s = engine_paint(&e, &env, &d);
    CHECK_EQ_INT(s, LUX_OK);
    CHECK(res.npaint == 2 && e.targets.npainted > 0);
    /* the second method: the painter's parts by hand */
    static unsigned char block[1 << 22];
    lux_arena a;
    arena_init(&a, block, sizeof block, 0);
    tgt_set t;
    CHECK(tgt_set_init(&t, &a, n, 1) == LUX_OK);
    size_t gb = interp_grid_bytes(f.caches, n), wb = paint_workspace_bytes(n, PAINT_MAX_SAMPLES);
    size_t lb = paint_list_bytes(n);
    void *gmem, *wmem, *lmem;
    interp_grid grid;
    paint_work work;
    paint_list l;
    CHECK(arena_alloc(&a, gb, 16, &gmem) == LUX_OK && arena_alloc(&a, wb, 16, &wmem) == LUX_OK &&
          arena_alloc(&a, lb, 16, &lmem) == LUX_OK);
    CHECK(interp_grid_build(&grid, f.caches, n, gmem, gb) == LUX_OK &&
          interp_grid_owners(&grid, &f.v) == LUX_OK &&
          paint_work_init(&work, n, PAINT_MAX_SAMPLES, wmem, wb) == LUX_OK &&
          paint_list_init(&l, n, lmem, lb) == LUX_OK);
    static float E[FX_MAX_CACHES], imp[FX_MAX_CACHES];
    static uint8_t painted[FX_MAX_CACHES];
    for (uint32_t c = 0; c < n; c++)
        E[c] = 0, imp[c] = (float)TGT_V_DEFAULT, painted[c] = 0;
    paint_state st = {n, E, imp, painted};
    paint_env env2 = env;
    env2.work = &work, env2.grid = &grid;
    CHECK_EQ_INT(paint_by_hand(&env2, text, &f.v, &t, &res, &l, &st, &d), LUX_OK);
    int same = t.npainted == e.targets.npainted;
    for (uint32_t c = 0; c < n; c++)
        same &= t.painted[c] == e.targets.painted[c] && t.lux[c] == e.targets.lux[c] &&
                t.importance[c] == e.targets.importance[c] && E[c] == pt->st.E[c];
    CHECK(same);
    engine_stop(&e0);
    engine_stop(&e);
    fx_free(&f);
}

int main(void)
{
    RUN(paint_sections_become_targets);
    RUN(engine_paint_is_the_painter);
    return TEST_DONE();
}
