/* Painting for luxpaint solve: see lp_solve_paint.h. */
#include "lp_solve_paint.h"

#include <stdio.h>
#include <string.h>

#include "../core/interp.h"
#include "../core/paint.h"
#include "../render/rnd.h"
#include "../render/rpaint.h"
#include "../core/photo.h"


int lp_solve_targets_paint(const char *path, lp_paint_scan *sc)
{
    memset(sc, 0, sizeof *sc);
    FILE *f = fopen(path, "r");
    if (f == NULL)
        return 0;
    char line[1024];
    int in_paint = 0;
    while (fgets(line, sizeof line, f) != NULL) {
        const char *s = line;
        while (*s == ' ' || *s == '\t')
            s++;
        if (*s == '[') {
            in_paint = strncmp(s, "[paint", 6) == 0;
            sc->sections += in_paint;
            continue;
        }
        if (!in_paint)
            continue;
        if (strncmp(s, "png", 3) == 0) {
            sc->image = 1;
        } else if (strncmp(s, "stroke", 6) == 0 && (s = strchr(s, '=')) != NULL) {
            /* X, Y, R, L groups separated by ';': the third number is the radius */
            for (s++; *s != '\0';) {
                double x, y, r;
                if (sscanf(s, " %lf , %lf , %lf", &x, &y, &r) == 3 && r > sc->max_radius)
                    sc->max_radius = r;
                const char *semi = strchr(s, ';');
                if (semi == NULL)
                    break;
                s = semi + 1;
            }
        }
    }
    fclose(f);
    return sc->sections;
}

struct solve_paint {
    rnd_ctx *rnd;
    int rnd_open;
    rpaint_ctx rp;
    paint_work work;
    interp_grid grid;
    paint_opts opts;
    paint_state st;
    paint_env env;
    cfg_paint_glue glue;
    char dir[4096];
};

int lp_solve_can_paint(void) { return 1; }

/* The grid has at most 4 n + 64 cells (core/interp.h): start (cells + 1) and items (n). */
static uint64_t grid_bound(uint32_t n) { return 4ull * (4ull * n + 65) + 4ull * n + 64; }

/* G-buffer rows held at once: the widest stroke's span, the whole view for an image. */
static uint32_t rows_for(const lp_paint_scan *sc)
{
    double rows = 2 * sc->max_radius + 3;
    return sc->image || !(rows < ENGINE_RENDER_H) ? ENGINE_RENDER_H : (uint32_t)rows;
}

uint64_t lp_solve_paint_bytes(const lpv_info *info, void *u)
{
    const lp_paint_scan *sc = u;
    uint64_t n = info->ncaches;
    return arena_need(sizeof(solve_paint), 16) +
           arena_need(rnd_gbuffer_workspace_bytes(ENGINE_RENDER_W, ENGINE_RENDER_H,
                                                  info->ncaches), 16) +
           arena_need(rpaint_bytes(ENGINE_RENDER_W, rows_for(sc), sc->image), 16) +
           arena_need((size_t)grid_bound(info->ncaches), 16) +
           arena_need(paint_workspace_bytes(info->ncaches, PAINT_MAX_SAMPLES), 16) +
           2 * arena_need((size_t)n * sizeof(float), 16) + arena_need((size_t)n, 16);
}

int lp_solve_paint_open(solve_paint **out, lux_engine *e, const lp_paint_scan *sc,
                        int use_base, const char *targets_path, cfg_paint_hook *hook)
{
    *out = NULL;
    const lux_venue *v = &e->venue;
    uint32_t n = v->ncaches, rows = rows_for(sc);
    lux_diag d;
    memset(&d, 0, sizeof d);
    if (e->extra == NULL) {
        fprintf(stderr, "luxpaint solve: painting memory was not reserved\n");
        return LUX_EXIT_BUDGET;
    }
    /* the painter itself is the first block of the engine's reserved part */
    lux_arena a;
    arena_init(&a, e->extra, e->extra_bytes, 0);
    void *spmem;
    if (arena_alloc(&a, sizeof(solve_paint), 16, &spmem) != LUX_OK) {
        fprintf(stderr, "luxpaint solve: painting memory was not reserved\n");
        return LUX_EXIT_BUDGET;
    }
    solve_paint *sp = spmem;
    memset(sp, 0, sizeof *sp);
    *out = sp;
    size_t gb = interp_grid_bytes(v->caches, n), wb = paint_workspace_bytes(n, PAINT_MAX_SAMPLES);
    size_t pb = rpaint_bytes(ENGINE_RENDER_W, rows, sc->image);
    size_t rb = rnd_gbuffer_workspace_bytes(ENGINE_RENDER_W, ENGINE_RENDER_H, n);
    void *gmem, *wmem, *pmem, *rmem;
    lux_status s = LUX_OK;
    if (gb == 0 || gb > grid_bound(n))
        s = LUX_ERANGE;
    if (s == LUX_OK && (s = arena_alloc(&a, rb, 16, &rmem)) == LUX_OK &&
        (s = arena_alloc(&a, gb, 16, &gmem)) == LUX_OK &&
        (s = interp_grid_build(&sp->grid, v->caches, n, gmem, gb)) == LUX_OK &&
        (s = interp_grid_owners(&sp->grid, v)) == LUX_OK &&
        (s = arena_alloc(&a, wb, 16, &wmem)) == LUX_OK &&
        (s = paint_work_init(&sp->work, n, PAINT_MAX_SAMPLES, wmem, wb)) == LUX_OK &&
        (s = arena_alloc(&a, pb, 16, &pmem)) == LUX_OK &&
        (s = arena_array(&a, n, sizeof(float), (void **)&sp->st.E)) == LUX_OK &&
        (s = arena_array(&a, n, sizeof(float), (void **)&sp->st.importance)) == LUX_OK)
        s = arena_array(&a, n, 1, (void **)&sp->st.painted);
    if (s != LUX_OK) {
        fprintf(stderr, "luxpaint solve: painting buffers: %s\n", lux_strerror(s));
        return lux_exit_code(s);
    }
    if ((s = rnd_open_gbuffer(&sp->rnd, ENGINE_RENDER_W, ENGINE_RENDER_H, n, rmem, rb, &d)) !=
        LUX_OK) {
        fprintf(stderr, "luxpaint solve: cannot paint: %s\n", d.msg);
        return lux_exit_code(s);
    }
    sp->rnd_open = 1;
    if ((s = rpaint_init(&sp->rp, sp->rnd, ENGINE_RENDER_W, rows, sc->image, pmem, pb, &d)) !=
        LUX_OK) {
        fprintf(stderr, "luxpaint solve: cannot paint: %s\n", d.msg);
        return lux_exit_code(s);
    }
    /* the painter starts from the current light (photometric), importance v everywhere */
    static const double luma[3] = {LUX_LUMA_R, LUX_LUMA_G, LUX_LUMA_B};
    for (uint32_t c = 0; c < n; c++) {
        double y = 0;
        for (uint32_t k = 0; use_base && k < v->nchannels; k++)
            y += (v->nchannels == 3 ? luma[k] : 1.0) * e->base[(size_t)k * n + c];
        sp->st.E[c] = (float)y;
        sp->st.importance[c] = (float)TGT_V_DEFAULT;
        sp->st.painted[c] = 0;
    }
    sp->st.ncaches = n;
    sp->opts = paint_default_opts();
    sp->opts.base_importance = TGT_V_DEFAULT; /* the thesis' v and delta, as solve uses */
    sp->opts.history = TGT_DELTA_DEFAULT;
    sp->env = rpaint_env(&sp->rp, &sp->work, &sp->grid, &sp->opts);
    snprintf(sp->dir, sizeof sp->dir, "%s", targets_path);
    char *slash = strrchr(sp->dir, '/');
    if (slash != NULL)
        *slash = '\0';
    else
        sp->dir[0] = '\0';
    sp->glue = (cfg_paint_glue){&sp->env, &sp->st, sp->dir};
    *hook = (cfg_paint_hook){cfg_paint_env_apply, &sp->glue};
    return 0;
}

void lp_solve_paint_close(solve_paint *sp)
{
    if (sp != NULL && sp->rnd_open) {
        rnd_close(sp->rnd);
        sp->rnd_open = 0;
    }
}

