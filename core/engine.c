/* Runtime start-up and the solve: see engine.h. The only malloc of the runtime is the
 * block in engine_start; everything else is carved from the arena over it. */
#include "engine.h"

#include "dimmer.h"
#include "sop.h"
#include "sopn.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static uint64_t need(uint64_t bytes) { return bytes + 15; } /* arena_need at align 16 */

lux_status engine_sizes_for(const lpv_info *info, engine_sizes *sz)
{
    return engine_sizes_with(info, 0, 0, sz);
}

static int info_lowrank(const lpv_info *info) { return info->s_form == LUX_S_LOWRANK; }

/* Columns the cold guess's normal equations take. */
static uint32_t guess_cols(const lpv_info *info)
{
    return info->nlum < ENGINE_GUESS_MAX ? info->nlum : ENGINE_GUESS_MAX;
}

/* The sizes with a free-set bound of kmax (a low-rank venue; a dense one is unbounded). */
static lux_status sizes_k(const lpv_info *info, int no_solver, uint64_t resv, uint32_t kmax,
                          engine_sizes *sz)
{
    memset(sz, 0, sizeof *sz);
    uint64_t m = (uint64_t)info->nchannels * info->ncaches, n = info->nlum;
    if (info->ncaches == 0 || info->nlum == 0 || m > 0x7fffffff || n > 0x7fffffff ||
        m * n > (1ull << 40))
        return LUX_ERANGE;
    int lr = info_lowrank(info);
    sz->nfree_max = lr && kmax < n ? kmax : (uint32_t)n;
    sz->load = info->load_bytes;
    if (resv > (1ull << 40))
        return LUX_ERANGE;
    sz->resv = resv; /* alignment included (the caller's need()) */
    if (no_solver) { /* the venue and the command's own blocks only */
        sz->nfree_max = 0;
        uint64_t after = info->persist_bytes + sz->resv;
        sz->total = after > sz->load ? after : sz->load;
        return sz->total > (uint64_t)SIZE_MAX / 2 ? LUX_ERANGE : LUX_OK;
    }
    /* a low-rank venue: no A (S stays in its factors), the solver's QR bounded */
    sz->solver = nnls_workspace_bytes_free((int)m, (int)n, (int)sz->nfree_max);
    if (sz->solver == 0)
        return LUX_ERANGE;
    /* a low-rank venue: Uᵀ U and a k x k scratch (before e->scr) for the column norms */
    uint64_t kk = lr ? (uint64_t)info->s_rank * info->s_rank : 0;
    if (kk > (1ull << 32))
        return LUX_ERANGE;
    sz->problem = (lr ? 2 * need(kk * sizeof(double)) : need(m * n * sizeof(double))) +
                  6 * need(m * sizeof(double)) + 6 * need(n * sizeof(double));
    if (lr && info->s_rank > 0) { /* the cold start's guess (cold_guess) */
        uint64_t g = guess_cols(info), k = info->s_rank;
        size_t gw = nnls_workspace_bytes((int)g, (int)g);
        if (gw == 0)
            return LUX_ERANGE;
        sz->problem += 3 * need(g * g * sizeof(double)) + need(2 * k * g * sizeof(double)) +
                       3 * need(g * sizeof(double)) + 2 * need(g * sizeof(int)) + gw;
        /* the factored Gram kept across solves (sopn_state), 64-aligned */
        sz->problem += sopn_state_bytes((size_t)m, (size_t)n, (size_t)k) + 63;
    }
    sz->targets = tgt_set_bytes(info->ncaches, info->nchannels) +
                  tgt_history_bytes(info->ncaches, info->nchannels) +
                  need(tgt_text_bytes(info->ncaches));
    if (info->ngpoints > 0 && !lr) { /* core/gsolve works on a dense A */
        sz->grid = gsolve_bytes(info->nchannels, info->ngpoints, info->nlum);
        if (sz->grid == 0)
            return LUX_ERANGE;
    }
    /* lpv_load gives its scratch back, so what follows it reuses that space: the peak
     * is the larger of loading and of the venue plus everything else */
    uint64_t rest = sz->solver + sz->problem + sz->targets + sz->resv + sz->grid;
    uint64_t after = info->persist_bytes + rest;
    sz->total = after > sz->load ? after : sz->load;
    if (sz->total > (uint64_t)SIZE_MAX / 2)
        return LUX_ERANGE;
    return LUX_OK;
}

/* Sizes for a budget: a low-rank venue gets the largest free-set bound (up to min(m, n,
 * ENGINE_FREE_MAX)) whose total fits, at least ENGINE_FREE_MIN (then it may not fit: the
 * caller says so). */
static lux_status sizes_fit(const lpv_info *info, int no_solver, uint64_t resv,
                            uint64_t budget, engine_sizes *sz)
{
    uint32_t m = info->nchannels * info->ncaches, hi = info->nlum < m ? info->nlum : m;
    if (info_lowrank(info) && hi > ENGINE_FREE_MAX)
        hi = ENGINE_FREE_MAX;
    lux_status s = sizes_k(info, no_solver, resv, hi, sz);
    if (s != LUX_OK || no_solver || !info_lowrank(info) || sz->total <= budget ||
        hi <= ENGINE_FREE_MIN)
        return s;
    uint32_t lo = ENGINE_FREE_MIN; /* lo fits or is the floor; hi does not fit */
    while (hi - lo > 1) {
        uint32_t mid = lo + (hi - lo) / 2;
        if ((s = sizes_k(info, no_solver, resv, mid, sz)) != LUX_OK)
            return s;
        if (sz->total <= budget)
            lo = mid;
        else
            hi = mid;
    }
    return sizes_k(info, no_solver, resv, lo, sz);
}

static uint64_t info_budget(const lpv_info *info)
{
    return info->memory_budget != 0 ? info->memory_budget : ENGINE_BUDGET_DEFAULT;
}

uint64_t engine_budget_of(const lpv_info *info) { return info_budget(info); }

lux_status engine_sizes_with(const lpv_info *info, int no_solver, uint64_t resv,
                             engine_sizes *sz)
{
    return sizes_fit(info, no_solver, resv > 0 ? need(resv) : 0, info_budget(info), sz);
}

void *engine_block(const lux_engine *e, const char *name, size_t *bytes)
{
    for (int i = 0; i < e->nresv; i++)
        if (strcmp(e->resv[i].name, name) == 0) {
            if (bytes != NULL)
                *bytes = (size_t)e->resv[i].bytes;
            return e->resv[i].p;
        }
    if (bytes != NULL)
        *bytes = 0;
    return NULL;
}

lux_painter *engine_painter(const lux_engine *e)
{
    return engine_block(e, ENGINE_PAINTER, NULL); /* painter_init put it first */
}

/* env over the engine's painter (its workspace and grid); NULL without one. */
static lux_painter *painter_env(const lux_engine *e, const paint_env *env, paint_env *pe,
                                lux_diag *d)
{
    lux_painter *p = engine_painter(e);
    if (p == NULL) {
        lux_diag_set(d, LUX_EINVAL, 0, NULL, "no painter was reserved");
        return NULL;
    }
    if (env != NULL) {
        *pe = *env;
        pe->work = &p->work;
        pe->grid = &p->grid;
    }
    return p;
}

lux_status engine_paint_section(lux_engine *e, const paint_env *env, const paint_section *sec,
                                paint_state *st, lux_diag *d)
{
    paint_env pe;
    lux_painter *p = painter_env(e, env, &pe, d);
    if (p == NULL)
        return LUX_EINVAL;
    return paint_apply(&pe, &e->venue, sec, st != NULL ? st : &p->st, d);
}

lux_status engine_paint(lux_engine *e, const paint_env *env, lux_diag *d)
{
    lux_painter *p = painter_env(e, NULL, NULL, d);
    if (p == NULL)
        return LUX_EINVAL;
    const paint_list *l = &p->list;
    if (l->sec == NULL || l->nsec == 0) /* nothing kept: nothing to paint */
        return LUX_OK;
    for (uint32_t k = 0; k < l->nsec; k++) { /* in file order, as every section paints */
        const paint_section *sec = &l->sec[k];
        lux_diag pd;
        memset(&pd, 0, sizeof pd);
        lux_status s = engine_paint_section(e, env, sec, NULL, &pd);
        if (s != LUX_OK)
            return lux_diag_set(d, s, pd.line > 0 ? pd.line : sec->line, NULL,
                                "paint '%s': %s", sec->name,
                                pd.msg[0] != '\0' ? pd.msg : lux_strerror(s));
    }
    return paint_commit(&p->st, l, &e->targets, d);
}

lux_status engine_stroke(lux_engine *e, const paint_gbuf *gb, const paint_stroke *s,
                         const paint_opts *o, paint_state *st, paint_result *res, lux_diag *d)
{
    lux_painter *p = painter_env(e, NULL, NULL, d);
    if (p == NULL)
        return LUX_EINVAL;
    return paint_stroke_apply(&p->work, &p->grid, gb, s, o, st != NULL ? st : &p->st, res, d);
}

void engine_fmt_mib(uint64_t bytes, char *buf, size_t cap)
{
    double mib = (double)bytes / (1024.0 * 1024.0);
    snprintf(buf, cap, mib >= 100 ? "%.0f" : "%.3g", mib);
}

static lux_status take(lux_arena *a, size_t count, size_t size, void *out)
{
    return arena_array(a, count, size, (void **)out);
}

/* S is there in the form the header said. */
static int s_present(const lux_venue *v, uint32_t form)
{
    if (v->s_form != form)
        return 0;
    if (form != LUX_S_LOWRANK)
        return v->S != NULL;
    return v->sd_ptr != NULL && (v->s_rank == 0 || (v->sb_U != NULL && v->sb_C != NULL));
}

/* The solver's parts: A (or the low-rank operator), the problem arrays, the workspaces,
 * the cold guess, the targets, the grid solve. */
static lux_status take_solver(lux_engine *e, lux_diag *d)
{
    lux_status s;
    lux_venue *v = &e->venue;
    size_t m = (size_t)e->m, n = (size_t)e->n;
    size_t kk = e->lowrank ? (size_t)v->s_rank * v->s_rank : 0;
    if (e->lowrank) {
        if ((s = take(&e->arena, kk, sizeof(double), &e->gu)) != LUX_OK)
            return s;
        sopn_operator_gram(&e->opctx, v, e->gu, &e->op);
        if (v->s_rank > 0) { /* the factored Gram the hooks and the guess keep up to date */
            void *mem;
            if ((s = arena_alloc(&e->arena, sopn_state_bytes(m, n, v->s_rank), 64, &mem)) !=
                LUX_OK)
                return s;
            e->gst_mem = mem;
            sopn_operator_state(&e->opctx, v, e->gu, &e->gst, &e->op);
        }
    } else if ((s = take(&e->arena, m * n, sizeof(double), &e->A)) != LUX_OK) {
        return s;
    }
    if ((s = take(&e->arena, m, sizeof(double), &e->b)) != LUX_OK ||
        (s = take(&e->arena, m, sizeof(double), &e->w)) != LUX_OK ||
        (s = take(&e->arena, m, sizeof(double), &e->light)) != LUX_OK ||
        (s = take(&e->arena, m, sizeof(double), &e->base)) != LUX_OK ||
        (s = take(&e->arena, n, sizeof(double), &e->u)) != LUX_OK ||
        (s = take(&e->arena, n, sizeof(double), &e->x)) != LUX_OK ||
        (s = take(&e->arena, n, sizeof(double), &e->xq)) != LUX_OK ||
        (s = take(&e->arena, n, sizeof(double), &e->x0)) != LUX_OK ||
        (s = take(&e->arena, kk + m, sizeof(double), &e->kscr)) != LUX_OK ||
        (s = take(&e->arena, n, sizeof(double), &e->dx)) != LUX_OK ||
        (s = take(&e->arena, m, sizeof(double), &e->w_prev)) != LUX_OK ||
        (s = take(&e->arena, n, sizeof(double), &e->u_prev)) != LUX_OK)
        return s;
    e->scr = e->kscr + kk;
    for (size_t i = 0; e->A != NULL && i < m * n; i++)
        e->A[i] = (double)v->S[i];
    if (e->lowrank) /* the m k² / 2 part of every solve's column norms, once */
        sopn_gram(v, e->gu, e->scr, m);
    if (e->gst_mem != NULL) /* P = Uᵀ Sd, once */
        sopn_state_init(&e->gst, v, e->gst_mem);
    for (size_t j = 0; j < n; j++)
        e->u[j] = 1.0;
    if ((s = nnls_workspace_init_free(&e->ws, &e->arena, e->m, e->n,
                                      (int)e->need.nfree_max)) != LUX_OK)
        return s;
    if (e->lowrank && v->s_rank > 0) {
        size_t g = guess_cols(&e->info);
        e->gn = (int)g;
        if ((s = take(&e->arena, g * g, sizeof(double), &e->gG)) != LUX_OK ||
            (s = take(&e->arena, g * g, sizeof(double), &e->gK)) != LUX_OK ||
            (s = take(&e->arena, g * g, sizeof(double), &e->gA)) != LUX_OK ||
            (s = take(&e->arena, 2 * v->s_rank * g, sizeof(double), &e->gscr)) != LUX_OK ||
            (s = take(&e->arena, g, sizeof(double), &e->gb)) != LUX_OK ||
            (s = take(&e->arena, g, sizeof(double), &e->gx)) != LUX_OK ||
            (s = take(&e->arena, g, sizeof(double), &e->gup)) != LUX_OK ||
            (s = take(&e->arena, g, sizeof(int), &e->gj)) != LUX_OK ||
            (s = take(&e->arena, g, sizeof(int), &e->gfrom)) != LUX_OK ||
            (s = nnls_workspace_init(&e->gws, &e->arena, (int)g, (int)g)) != LUX_OK)
            return s;
    }
    if ((s = tgt_set_init(&e->targets, &e->arena, v->ncaches, v->nchannels)) != LUX_OK ||
        (s = tgt_history_init(&e->history, &e->arena, v->ncaches, v->nchannels)) != LUX_OK)
        return s;
    e->text_cap = tgt_text_bytes(v->ncaches);
    if ((s = take(&e->arena, e->text_cap, 1, &e->text)) != LUX_OK)
        return s;
    if (e->need.grid > 0 && v->ngpoints > 0 && !e->lowrank) {
        if (v->ngpoints != e->info.ngpoints)
            return lux_diag_set(d, LUX_EFORMAT, 0, "header",
                                "grid points in the header do not match the loaded venue");
        if ((s = gsolve_init(&e->grid, &e->arena, v)) != LUX_OK)
            return s;
        e->has_grid = 1;
    }
    return LUX_OK;
}

/* The command's named blocks, in order, 16-aligned. */
static lux_status take_resv(lux_engine *e)
{
    lux_status s = LUX_OK;
    for (int i = 0; i < e->nresv && s == LUX_OK; i++)
        s = arena_alloc(&e->arena, (size_t)(e->resv[i].bytes ? e->resv[i].bytes : 1), 16,
                        &e->resv[i].p);
    return s;
}

/* Everything after the block exists: load (path NULL: e->venue is the caller's), the
 * solver's parts (unless no_solver), the command's blocks, seal. */
static lux_status start_in_block(lux_engine *e, const char *path, int no_solver, int paint,
                                 lux_diag *d)
{
    lux_status s = path ? lpv_load(path, &e->arena, &e->venue, d) : LUX_OK;
    if (s != LUX_OK)
        return s;
    lux_venue *v = &e->venue;
    if (v->ncaches != e->info.ncaches || v->nlum != e->info.nlum ||
        v->nchannels != e->info.nchannels || !s_present(v, e->info.s_form))
        return lux_diag_set(d, LUX_EFORMAT, 0, "header",
                            "counts in the header do not match the loaded venue");
    e->lowrank = v->s_form == LUX_S_LOWRANK;
    if (e->lowrank && v->s_rank != e->info.s_rank)
        return lux_diag_set(d, LUX_EFORMAT, 0, "header",
                            "rank in the header does not match the loaded venue");
    if (!no_solver && (s = take_solver(e, d)) != LUX_OK)
        return s == LUX_EFORMAT ? s : lux_diag_set(d, s, 0, NULL, "arena exhausted during "
                                                   "start-up (%s)", lux_strerror(s));
    if ((s = take_resv(e)) != LUX_OK)
        goto oom;
    size_t pb;
    void *pm = paint ? engine_block(e, ENGINE_PAINTER, &pb) : NULL;
    lux_painter *pt;
    if (pm != NULL && (s = painter_init(&pt, v, pm, pb)) != LUX_OK)
        return lux_diag_set(d, s, 0, NULL, "the painter: %s", lux_strerror(s));
    arena_seal(&e->arena);
    return LUX_OK;
oom:
    return lux_diag_set(d, s, 0, NULL, "arena exhausted during start-up (%s)", lux_strerror(s));
}

/* The budget message's figures: the total and the budget in MiB, one decimal from 1 MiB
 * up ("256.0"), three significant digits below ("0.000977"); a part (total 0) from 1 MiB
 * up as MiB, below as KiB or bytes. */
static int fmt_part(char *buf, size_t cap, const char *name, uint64_t bytes, int total)
{
    double mib = (double)bytes / (1024.0 * 1024.0);
    if (total || mib >= 1)
        return snprintf(buf, cap, mib >= 1 ? "%s%.1f MiB" : "%s%.3g MiB", name, mib);
    if (bytes >= 1024)
        return snprintf(buf, cap, "%s%.1f KiB", name, (double)bytes / 1024.0);
    return snprintf(buf, cap, "%s%llu B", name, (unsigned long long)bytes);
}

/* "needs X MiB, budget is Y MiB (venue A MiB, solver B MiB, NAME C MiB, ...; raise ...)" */
static lux_status over_budget(const lux_engine *e, int no_solver, lux_diag *d)
{
    char msg[512], *p = msg;
    size_t cap = sizeof msg;
    int k;
#define PART(name, bytes, total)                                                           \
    do {                                                                                   \
        k = fmt_part(p, cap, name, bytes, total);                                          \
        if (k < 0 || (size_t)k >= cap)                                                     \
            goto done;                                                                     \
        p += k, cap -= (size_t)k;                                                          \
    } while (0)
    PART("needs ", e->need.total, 1);
    PART(", budget is ", e->budget, 1);
    const char *sep = " (";
    if (e->need.load > 0) { /* engine_start_plain has no venue */
        PART(" (venue ", e->need.load, 0);
        sep = ", ";
    }
    if (!no_solver)
        PART(", solver ", e->need.solver + e->need.problem + e->need.targets + e->need.grid, 0);
    for (int i = 0; i < e->nresv; i++) {
        char name[64];
        snprintf(name, sizeof name, "%s%s ", sep, e->resv[i].name);
        PART(name, need(e->resv[i].bytes), 0);
        sep = ", ";
    }
#undef PART
    snprintf(p, cap, e->need.load == 0 ? ")" : no_solver ? "; raise memory = in venue.ini)"
                               : "; raise memory = in venue.ini or pass --memory)");
done:
    return lux_diag_set(d, LUX_EBUDGET, 0, NULL, "%s", msg);
}

/* The command's named blocks from opt->reserve into e->resv; their sum (alignment
 * included) in *bytes. */
static lux_status ask_reservations(lux_engine *e, const engine_opts *opt, uint64_t *bytes,
                                   lux_diag *d)
{
    *bytes = 0;
    if (opt == NULL)
        return LUX_OK;
    int n = opt->reserve != NULL ? opt->reserve(&e->info, e->resv, opt->reserve_u) : 0;
    if (n < 0 || n > ENGINE_RESV_MAX)
        return lux_diag_set(d, LUX_ERANGE, 0, "header", "venue too large for this command "
                            "(%u caches x %u channels x %u luminaires)",
                            e->info.ncaches, e->info.nchannels, e->info.nlum);
    e->nresv = n;
    if (opt->painter) {
        if (n >= ENGINE_RESV_MAX)
            return lux_diag_set(d, LUX_ERANGE, 0, NULL, "too many reservations");
        e->resv[e->nresv++] = (engine_resv){ENGINE_PAINTER, painter_bytes(e->info.ncaches),
                                            NULL};
        n = e->nresv;
    }
    for (int i = 0; i < n; i++) {
        if (e->resv[i].bytes > (1ull << 40))
            return lux_diag_set(d, LUX_ERANGE, 0, "header", "%s: %llu bytes is too large",
                                e->resv[i].name, (unsigned long long)e->resv[i].bytes);
        e->resv[i].p = NULL;
        *bytes += need(e->resv[i].bytes ? e->resv[i].bytes : 1);
    }
    return LUX_OK;
}

/* Size for e->info within the budget, check, allocate, start (path NULL: e->venue is
 * already the caller's). */
static lux_status start_sized(lux_engine *e, const char *lpv_path, const engine_opts *opt,
                              lux_diag *d)
{
    static const engine_opts none; /* a zero-initialised struct is valid */
    if (opt == NULL)
        opt = &none;
    lux_status s;
    uint64_t resv;
    if ((s = ask_reservations(e, opt, &resv, d)) != LUX_OK)
        return s;
    e->budget = opt->budget != 0 ? opt->budget : info_budget(&e->info);
    if ((s = sizes_fit(&e->info, opt->no_solver, resv, e->budget, &e->need)) != LUX_OK)
        return lux_diag_set(d, s, 0, "header", "venue too large for this runtime (%u caches x "
                            "%u channels x %u luminaires)",
                            e->info.ncaches, e->info.nchannels, e->info.nlum);
    e->m = (int)(e->info.nchannels * e->info.ncaches);
    e->n = (int)e->info.nlum;
    if (e->need.total > e->budget && !opt->over_budget_ok)
        return over_budget(e, opt->no_solver, d);
    e->block = malloc((size_t)e->need.total);
    if (e->block == NULL)
        return lux_diag_set(d, LUX_ENOMEM, 0, NULL, "cannot allocate the %llu-byte arena",
                            (unsigned long long)e->need.total);
    arena_init(&e->arena, e->block, (size_t)e->need.total, 0);
    if (opt->fail_at > 0)
        arena_fail_at(&e->arena, opt->fail_at - 1);
    s = start_in_block(e, lpv_path, opt->no_solver, opt->painter, d);
    if (s != LUX_OK) {
        engine_stop(e);
        return s;
    }
    return LUX_OK;
}

lux_status engine_start(lux_engine *e, const char *lpv_path, const engine_opts *opt,
                        lux_diag *d)
{
    memset(e, 0, sizeof *e);
    lux_status s = lpv_probe(lpv_path, &e->info, d);
    if (s != LUX_OK)
        return s;
    return start_sized(e, lpv_path, opt, d);
}

lux_status engine_start_plain(lux_engine *e, const engine_opts *opt, lux_diag *d)
{
    static const engine_opts none;
    memset(e, 0, sizeof *e);
    if (opt == NULL)
        opt = &none;
    if (opt->painter)
        return lux_diag_set(d, LUX_EINVAL, 0, NULL, "a painter needs a venue");
    lux_status s;
    uint64_t resv;
    if ((s = ask_reservations(e, opt, &resv, d)) != LUX_OK)
        return s;
    e->need.resv = e->need.total = resv;
    e->budget = opt->budget != 0 ? opt->budget : resv;
    if (e->need.total > e->budget && !opt->over_budget_ok)
        return over_budget(e, 1, d);
    if ((e->block = malloc((size_t)resv)) == NULL)
        return lux_diag_set(d, LUX_ENOMEM, 0, NULL, "cannot allocate the %llu-byte arena",
                            (unsigned long long)resv);
    arena_init(&e->arena, e->block, (size_t)resv, 0);
    if (opt->fail_at > 0)
        arena_fail_at(&e->arena, opt->fail_at - 1);
    if ((s = take_resv(e)) != LUX_OK) {
        engine_stop(e);
        return lux_diag_set(d, s, 0, NULL, "arena exhausted during start-up (%s)",
                            lux_strerror(s));
    }
    arena_seal(&e->arena);
    return LUX_OK;
}

lux_status engine_start_venue(lux_engine *e, const lux_venue *v, const engine_opts *opt,
                              lux_diag *d)
{
    memset(e, 0, sizeof *e);
    e->venue = *v;
    e->venue.ngrids = e->venue.ngpoints = 0; /* grids come with a file's sections only */
    lpv_info *in = &e->info;
    in->version = LPV_VERSION;
    in->nsurfaces = v->nsurfaces, in->ncaches = v->ncaches, in->nlum = v->nlum;
    in->nviews = v->nviews, in->nverts = v->nverts, in->ntris = v->ntris;
    in->nchannels = v->nchannels;
    in->memory_budget = v->memory_budget;
    in->s_form = v->s_form;
    in->s_rank = v->s_form == LUX_S_LOWRANK ? v->s_rank : 0;
    return start_sized(e, NULL, opt, d);
}

void engine_stop(lux_engine *e)
{
    free(e->block);
    e->block = NULL;
    e->ws = NULL;
}

void engine_light(const lux_engine *e, const double *x, double *out)
{
    /* the solver's last apply was often of this very x (its exact pass): its light kept */
    if (e->gst_mem != NULL && sopn_state_light(&e->gst, &e->venue, x, out))
        return;
    sop_light(&e->venue, SOP_ALL, x, out);
}

double engine_quantise(const lux_luminaire *l, double level, uint32_t *reg)
{
    uint32_t scale = l->scale != 0 ? l->scale : DIMMER_DEFAULT_SCALE;
    if (scale > 65535)
        scale = 65535; /* a holding register's range, as dimmer_register clamps */
    uint16_t r = dimmer_register(l->curve, scale, level);
    if (reg != NULL)
        *reg = r;
    return dimmer_output(l->curve, (double)r / scale);
}
