/* Painting for luxpaint solve: see lp_solve_paint.h. */
#include "lp_solve_paint.h"

#include <stdio.h>
#include <string.h>

#include "../core/interp.h"
#include "../core/paint.h"
#include "../render/rnd.h"
#include "../render/rpaint.h"
#include "../core/photo.h"
#include "lp_util.h"


int lp_solve_targets_paint(const char *path, lp_paint_scan *sc)
{
    memset(sc, 0, sizeof *sc);
    paint_list count = {0};
    lux_diag d;
    memset(&d, 0, sizeof d);
    /* errors are the parse's to report, after start-up, in file order with the venue's
       checks; a section counted up to one still reserves the painter, so the parse
       reaches it with the arrays it needs */
    (void)cfg_targets_scan(path, &count, &d);
    sc->sections = (int)count.nsec;
    sc->max_radius = count.max_radius;
    sc->image = count.nimages > 0;
    return sc->sections;
}

struct solve_paint { /* the render side; the core side is the engine's painter */
    rnd_ctx *rnd;
    int rnd_open;
    rpaint_ctx rp;
    paint_env env;
    char dir[4096];
};

int lp_solve_can_paint(void) { return 1; }

/* G-buffer rows held at once: the widest stroke's span, the whole view for an image. */
static uint32_t rows_for(const lp_paint_scan *sc)
{
    double rows = 2 * sc->max_radius + 3;
    return sc->image || !(rows < ENGINE_RENDER_H) ? ENGINE_RENDER_H : (uint32_t)rows;
}

engine_resv lp_solve_paint_resv(const lpv_info *info, const lp_paint_scan *sc)
{
    uint64_t bytes = arena_need(sizeof(solve_paint), 16) +
           arena_need(rnd_gbuffer_workspace_bytes(ENGINE_RENDER_W, ENGINE_RENDER_H,
                                                  info->ncaches), 16) +
           arena_need(rpaint_bytes(ENGINE_RENDER_W, rows_for(sc), sc->image), 16);
    return (engine_resv){LP_SOLVE_PAINT_BLOCK, bytes, NULL};
}

int lp_solve_paint_open(solve_paint **out, lux_engine *e, const lp_paint_scan *sc,
                        int use_base, const char *targets_path, paint_list **list)
{
    *out = NULL;
    *list = NULL;
    const lux_venue *v = &e->venue;
    uint32_t n = v->ncaches, rows = rows_for(sc);
    lux_diag d;
    memset(&d, 0, sizeof d);
    size_t bytes;
    void *blk = engine_block(e, LP_SOLVE_PAINT_BLOCK, &bytes);
    if (blk == NULL) {
        fprintf(stderr, "luxpaint solve: painting memory was not reserved\n");
        return LUX_EXIT_BUDGET;
    }
    /* the painter itself is the first part of its block */
    lux_arena a;
    arena_init(&a, blk, bytes, 0);
    void *spmem;
    if (arena_alloc(&a, sizeof(solve_paint), 16, &spmem) != LUX_OK) {
        fprintf(stderr, "luxpaint solve: painting memory was not reserved\n");
        return LUX_EXIT_BUDGET;
    }
    solve_paint *sp = spmem;
    memset(sp, 0, sizeof *sp);
    *out = sp;
    lux_painter *pt = engine_painter(e);
    size_t pb = rpaint_bytes(ENGINE_RENDER_W, rows, sc->image);
    size_t rb = rnd_gbuffer_workspace_bytes(ENGINE_RENDER_W, ENGINE_RENDER_H, n);
    void *pmem, *rmem;
    lux_status s = pt == NULL ? LUX_EINVAL : LUX_OK;
    if (s == LUX_OK && (s = arena_alloc(&a, rb, 16, &rmem)) == LUX_OK)
        s = arena_alloc(&a, pb, 16, &pmem);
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
    /* the painter starts from the current light (photometric), importance v everywhere;
       the thesis' v and delta (core/targets.h) */
    painter_reset(pt, v, use_base ? e->base : NULL);
    sp->env = rpaint_env(&sp->rp, &pt->work, &pt->grid, NULL);
    snprintf(sp->dir, sizeof sp->dir, "%s", targets_path);
    char *slash = strrchr(sp->dir, '/');
    if (slash != NULL)
        *slash = '\0';
    else
        sp->dir[0] = '\0';
    sp->env.dir = sp->dir; /* png = paths start at the targets file's folder */
    *list = &pt->list;
    return 0;
}

int lp_solve_paint_run(solve_paint *sp, lux_engine *e, const char *targets_path)
{
    if (sp == NULL || engine_painter(e) == NULL || engine_painter(e)->list.nsec == 0)
        return 0;
    lux_diag d;
    memset(&d, 0, sizeof d);
    lux_status s = engine_paint(e, &sp->env, &d);
    if (s != LUX_OK)
        return lp_report_diag(targets_path, &d, s);
    return 0;
}

void lp_solve_paint_close(solve_paint *sp)
{
    if (sp != NULL && sp->rnd_open) {
        rnd_close(sp->rnd);
        sp->rnd_open = 0;
    }
}

